//! `run --executor slurm` against a real single-node Slurm cluster that the test starts itself
//! (Debian's `slurm-wlm` and `munge`; `.ci/run` installs them): the smoke table3 through
//! `sbatch`, dependency chains and a job array gives the local run's tables byte for byte. The
//! daemons are stopped by their pids when the test ends. Where they cannot start (no packages,
//! not root), the test says so and skips.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).to_path_buf()
}

fn xnav(args: &[&str]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_xnav-bench"));
    command.args(args).current_dir(root());
    for (name, _) in std::env::vars().filter(|(k, _)| k.starts_with("XNAV_")) {
        command.env_remove(name);
    }
    command
}

/// munged, slurmctld and slurmd for this host, configured under `dir`; stopped on drop.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    pids: Vec<u32>,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // Jobs first, then the daemons, newest first, by the pids they wrote.
        if self.pids.len() == 3 {
            let _ =
                Command::new("scancel").arg("--user=root").env("SLURM_CONF", &self.conf).stderr(Stdio::null()).status();
        }
        for pid in self.pids.iter().rev() {
            let _ = Command::new("kill").arg(pid.to_string()).status();
        }
        let started = Instant::now();
        while self.pids.iter().any(|pid| Path::new(&format!("/proc/{pid}")).exists())
            && started.elapsed() < Duration::from_secs(10)
        {
            std::thread::sleep(Duration::from_millis(100));
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn which(program: &str) -> bool {
    Command::new("sh")
        .arg("-c")
        .arg(format!("command -v {program}"))
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
        || ["/usr/sbin", "/usr/bin"].iter().any(|d| Path::new(d).join(program).is_file())
}

fn read_pid(path: &Path) -> Option<u32> {
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(10) {
        if let Some(pid) = std::fs::read_to_string(path).ok().and_then(|s| s.trim().parse().ok()) {
            return Some(pid);
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    None
}

/// The cluster, or why it could not start.
fn start_cluster() -> Result<Cluster, String> {
    for program in ["munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo"] {
        if !which(program) {
            return Err(format!("{program} is not installed (Debian packages slurm-wlm and munge)"));
        }
    }
    let dir = std::env::temp_dir().join(format!("xnav-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for sub in ["munge", "munge-run", "state", "spool", "log"] {
        std::fs::create_dir_all(dir.join(sub)).map_err(|e| e.to_string())?;
    }
    let mut cluster = Cluster { conf: dir.join("slurm.conf"), dir: dir.clone(), pids: Vec::new() };
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(dir.join("munge"), std::fs::Permissions::from_mode(0o700)).map_err(|e| e.to_string())?;
    let key: Vec<u8> =
        (0..1024u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8 ^ (std::process::id() as u8)).collect();
    let key_path = dir.join("munge/munge.key");
    std::fs::write(&key_path, key).map_err(|e| e.to_string())?;
    std::fs::set_permissions(&key_path, std::fs::Permissions::from_mode(0o400)).map_err(|e| e.to_string())?;
    // munged wants its key private and its socket's folder open to all.
    std::fs::set_permissions(dir.join("munge-run"), std::fs::Permissions::from_mode(0o755))
        .map_err(|e| e.to_string())?;
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).map_err(|e| e.to_string())?;
    let socket = dir.join("munge-run/socket");
    let munged = Command::new("munged")
        .arg(format!("--key-file={}", key_path.display()))
        .arg(format!("--socket={}", socket.display()))
        .arg(format!("--pid-file={}", dir.join("munge/munged.pid").display()))
        .arg(format!("--log-file={}", dir.join("munge/munged.log").display()))
        .arg(format!("--seed-file={}", dir.join("munge/seed").display()))
        .status()
        .map_err(|e| format!("munged: {e}"))?;
    if !munged.success() {
        return Err(format!(
            "munged did not start: {}",
            std::fs::read_to_string(dir.join("munge/munged.log")).unwrap_or_default()
        ));
    }
    cluster.pids.push(read_pid(&dir.join("munge/munged.pid")).ok_or("munged wrote no pid")?);
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").map_err(|e| e.to_string())?.trim().to_string();
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    // Ports of this test's own, away from a cluster the machine may run.
    let port = 20_000 + (std::process::id() % 20_000) as u16;
    let conf = format!(
        "ClusterName=xnavtest\nSlurmctldHost={host}\nSlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\n\
            AuthInfo=socket={socket}\nCredType=cred/munge\n\
         ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSelectType=select/cons_tres\n\
         SelectTypeParameters=CR_Core\nSchedulerType=sched/backfill\n\
         StateSaveLocation={dir}/state\nSlurmdSpoolDir={dir}/spool\nSlurmctldPidFile={dir}/slurmctld.pid\n\
         SlurmdPidFile={dir}/slurmd.pid\n\
         SlurmctldLogFile={dir}/log/slurmctld.log\nSlurmdLogFile={dir}/log/slurmd.log\nSlurmctldPort={port}\n\
         SlurmdPort={}\nReturnToService=2\nMpiDefault=none\n\
         JobCompType=jobcomp/none\nAccountingStorageType=accounting_storage/none\n\
         NodeName={host} CPUs={cpus} RealMemory=2000 State=UNKNOWN\nPartitionName=debug Nodes={host} Default=YES \
         MaxTime=INFINITE State=UP\n",
        port + 1,
        socket = socket.display(),
        dir = dir.display(),
    );
    std::fs::write(&cluster.conf, conf).map_err(|e| e.to_string())?;
    let daemon = |program: &str, args: &[&str]| {
        Command::new(program).args(args).arg("-f").arg(&cluster.conf).status().map_err(|e| format!("{program}: {e}"))
    };
    if !daemon("slurmctld", &["-c"])?.success() {
        return Err(format!(
            "slurmctld did not start: {}",
            std::fs::read_to_string(dir.join("log/slurmctld.log")).unwrap_or_default()
        ));
    }
    cluster.pids.push(read_pid(&dir.join("slurmctld.pid")).ok_or("slurmctld wrote no pid")?);
    if !daemon("slurmd", &[])?.success() {
        return Err(format!(
            "slurmd did not start: {}",
            std::fs::read_to_string(dir.join("log/slurmd.log")).unwrap_or_default()
        ));
    }
    cluster.pids.push(read_pid(&dir.join("slurmd.pid")).ok_or("slurmd wrote no pid")?);
    let started = Instant::now();
    loop {
        let out = Command::new("sinfo")
            .args(["-h", "-o", "%T"])
            .env("SLURM_CONF", &cluster.conf)
            .output()
            .map_err(|e| e.to_string())?;
        if String::from_utf8_lossy(&out.stdout).trim() == "idle" {
            return Ok(cluster);
        }
        if started.elapsed() > Duration::from_secs(60) {
            return Err(format!("the node never became idle: {}", String::from_utf8_lossy(&out.stdout).trim()));
        }
        std::thread::sleep(Duration::from_millis(250));
    }
}

/// The tables' bytes and every trial's outcome (not its wall time).
fn outcome(run_dir: &Path) -> (Vec<Vec<u8>>, Vec<String>) {
    let tables = ["csv", "md", "tex"]
        .iter()
        .map(|ext| std::fs::read(run_dir.join(format!("tables/table3.{ext}"))).unwrap())
        .collect();
    let mut trials = Vec::new();
    for method in std::fs::read_dir(run_dir.join("trials")).unwrap() {
        for file in std::fs::read_dir(method.unwrap().path()).unwrap() {
            let path = file.unwrap().path();
            if path.extension().is_some_and(|e| e == "parquet") {
                for r in xnav_data::trials::read(&path).unwrap() {
                    trials.push(format!(
                        "{},{},{},{},{},{:.6},{:.6},{},{}",
                        r.method,
                        r.robot,
                        r.trial,
                        r.environment,
                        r.success,
                        r.final_distance_m,
                        r.path_m,
                        r.steps,
                        r.termination
                    ));
                }
            }
        }
    }
    trials.sort();
    (tables, trials)
}

#[test]
fn the_smoke_table3_through_slurm_is_the_local_run_s() {
    let cluster = match start_cluster() {
        Ok(c) => c,
        Err(why) => {
            // Past the harness's capture, so that a skip shows in CI's log.
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED the_smoke_table3_through_slurm_is_the_local_run_s: no Slurm cluster could start here: {why}"
            );
            return;
        }
    };
    let local = cluster.dir.join("local");
    let out = xnav(&[
        "run",
        "table3",
        "--profile",
        "smoke",
        "--results",
        local.to_str().unwrap(),
        "--jobs",
        "1",
        "--threads",
        "1",
    ])
    .output()
    .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    let remote = cluster.dir.join("slurm-results");
    let submit = || {
        xnav(&[
            "run",
            "table3",
            "--profile",
            "smoke",
            "--results",
            remote.to_str().unwrap(),
            "--executor",
            "slurm",
            "--wait",
        ])
        .env("SLURM_CONF", &cluster.conf)
        .output()
        .unwrap()
    };
    let out = submit();
    let log = String::from_utf8_lossy(&out.stderr).to_string();
    let run_dir = remote.join("table3/smoke");
    assert!(out.status.success(), "{log}\n{}", status_text(&run_dir));
    assert!(log.contains("submitted evaluate") && log.contains("submitted report"), "{log}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("Table III"), "--wait prints the table");
    let status = xnav(&["status", run_dir.to_str().unwrap(), "--json"]).output().unwrap();
    let status: serde_json::Value = serde_json::from_slice(&status.stdout).unwrap();
    assert_eq!((status["done"].as_u64(), status["failed"].as_u64()), (Some(54), Some(0)), "{}", status_text(&run_dir));
    assert!(
        status["jobs"].as_array().unwrap().iter().all(|j| j["executor"] == "slurm" && j["slurm_job"].is_string()),
        "{status}"
    );
    assert_eq!(outcome(&run_dir), outcome(&local.join("table3/smoke")), "the tables through Slurm are the local run's");
    // Every job ran in a batch job of its own (an array task for the evaluations).
    let ran_in_slurm = walk(&remote)
        .into_iter()
        .filter(|p| {
            p.file_name().is_some_and(|n| {
                n == "job.json"
                    || p.parent()
                        .is_some_and(|d| d.ends_with("trials") || d.parent().is_some_and(|d| d.ends_with("trials")))
            })
        })
        .filter_map(|p| std::fs::read_to_string(p).ok())
        .filter(|t| t.contains("(slurm job "))
        .count();
    assert_eq!(ran_in_slurm, 54);

    // A cell that cannot write its trials fails; the submission names it, its error and its log.
    let trials = run_dir.join("trials/bc/go2.parquet");
    std::fs::remove_file(&trials).unwrap();
    std::fs::create_dir_all(trials.join("in-the-way")).unwrap();
    let out = submit();
    let log = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{log}");
    assert!(
        log.contains("submitted evaluate") && !log.contains("submitted policy"),
        "only the damaged cell and the report rerun: {log}"
    );
    let named = log.lines().find(|l| l.contains("  evaluate/bc/go2 (slurm job ")).unwrap_or_else(|| panic!("{log}"));
    let job_log = log
        .lines()
        .skip_while(|l| *l != named)
        .nth(1)
        .and_then(|l| l.split_once("log: "))
        .map(|(_, path)| path.trim())
        .unwrap_or_else(|| panic!("{log}"));
    assert!(
        Path::new(job_log).is_file() && std::fs::read_to_string(job_log).unwrap().contains("go2.parquet"),
        "the log {job_log} tells what failed"
    );
    assert!(log.contains("  report (slurm job "), "the report did not run: {log}");
    assert!(
        status_text(&run_dir)
            .lines()
            .any(|l| l.starts_with("failed") && l.contains("evaluate/bc/go2") && l.contains("(log ")),
        "{}",
        status_text(&run_dir)
    );
    drop(cluster);
}

fn status_text(run_dir: &Path) -> String {
    String::from_utf8_lossy(&xnav(&["status", run_dir.to_str().unwrap()]).output().unwrap().stdout).to_string()
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        if path.is_dir() {
            out.extend(walk(&path));
        } else {
            out.push(path);
        }
    }
    out
}
