//! `xnav-bench run` end to end on the smoke profile, with the real binary: the tables match their
//! committed snapshots; a changed method changes its rows and reruns only its own jobs; a killed
//! run continues without redoing finished jobs; and the thread count does not change a table.
//!
//! The snapshots hold the long-form table and a digest of every trial (final distance, path
//! length, steps, ending): smoke-profile students never reach a goal, so SR and SPL alone would
//! not show a change of behaviour.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Mutex, OnceLock};

use xnav_core::metrics::TrialRecord;

fn root() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xnav-runs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn xnav(project: &Path, args: &[&str]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_xnav-bench"));
    command.args(args).current_dir(project);
    for (name, _) in std::env::vars().filter(|(k, _)| k.starts_with("XNAV_")) {
        command.env_remove(name);
    }
    command
}

fn run(project: &Path, experiment: &str, results: &Path, extra: &[&str]) -> Output {
    let results = results.to_str().unwrap();
    let mut args = vec!["run", experiment, "--profile", "smoke", "--results", results];
    args.extend_from_slice(extra);
    let out = xnav(project, &args).output().expect("xnav-bench runs");
    assert!(out.status.success(), "{args:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    out
}

/// The run's long-form table and one line per trial.
fn digest(results: &Path, experiment: &str) -> String {
    let run_dir = results.join(experiment).join("smoke");
    let mut text = std::fs::read_to_string(run_dir.join("tables").join(format!("{experiment}.csv"))).unwrap();
    text.push_str("\nmethod,robot,trial,environment,success,final_distance_m,path_m,steps,termination\n");
    let mut records: Vec<TrialRecord> = Vec::new();
    for method in std::fs::read_dir(run_dir.join("trials")).unwrap() {
        for file in std::fs::read_dir(method.unwrap().path()).unwrap() {
            let path = file.unwrap().path();
            if path.extension().is_some_and(|e| e == "parquet") {
                records.extend(xnav_data::trials::read(&path).unwrap());
            }
        }
    }
    records.sort_by(|a, b| (&a.method, &a.robot, a.trial).cmp(&(&b.method, &b.robot, b.trial)));
    for r in records {
        text.push_str(&format!(
            "{},{},{},{},{},{:.4},{:.4},{},{}\n",
            r.method, r.robot, r.trial, r.environment, r.success, r.final_distance_m, r.path_m, r.steps, r.termination
        ));
    }
    text
}

fn rows_of<'a>(digest: &'a str, method: &str) -> Vec<&'a str> {
    digest
        .lines()
        .filter(|l| l.starts_with(&format!("{method},")) || l.starts_with(&format!("table3,{method},")))
        .collect()
}

/// One uninterrupted smoke run of table3 on one thread, shared by the tests that compare with it.
fn baseline() -> &'static (PathBuf, String) {
    static BASE: OnceLock<(PathBuf, String)> = OnceLock::new();
    static LOCK: Mutex<()> = Mutex::new(());
    let _guard = LOCK.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    BASE.get_or_init(|| {
        let results = scratch("baseline");
        run(&root(), "table3", &results, &["--jobs", "1", "--threads", "1"]);
        // The run records the configuration it ran under, readable back.
        let written = std::fs::read_to_string(results.join("table3/smoke/resolved.ron")).unwrap();
        let back: xnav_core::config::ResolvedExperiment = xnav_core::config::ron_options().from_str(&written).unwrap();
        assert_eq!((back.profile.as_deref(), back.settings.eval.trials_per_robot), (Some("smoke"), 4));
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(results.join("table3/smoke/manifest.json")).unwrap())
                .unwrap();
        // 2 locomotion policies, 3 experts, demonstrations, 5 policies, (5 methods + 2 reference
        // rows) × 6 robots, report.
        assert_eq!(manifest["jobs"].as_array().map(Vec::len), Some(54));
        assert!(results.join("table3/smoke/trajectories/xnav_jackal.png").is_file());
        let d = digest(&results, "table3");
        (results, d)
    })
}

#[test]
fn the_smoke_tables_match_their_snapshots() {
    let (_, table3) = baseline();
    insta::assert_snapshot!("run_table3_smoke", table3);
    // Tables IV (houses) and V (the ablation variants) share one results folder, so their
    // experts and demonstrations are trained once.
    let results = scratch("table4-5");
    run(&root(), "table5", &results, &[]);
    insta::assert_snapshot!("run_table5_smoke", digest(&results, "table5"));
    run(&root(), "table4", &results, &[]);
    insta::assert_snapshot!("run_table4_smoke", digest(&results, "table4"));
    let _ = std::fs::remove_dir_all(results);
}

#[test]
fn two_threads_and_two_jobs_give_the_same_tables_as_one() {
    let (_, one) = baseline();
    let results = scratch("two-threads");
    run(&root(), "table3", &results, &["--jobs", "2", "--threads", "2"]);
    assert_eq!(&digest(&results, "table3"), one);
    let _ = std::fs::remove_dir_all(results);
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

/// A copy of the project whose BC has a narrower head: only BC's rows change, and a run over the
/// baseline's results reruns only BC's policy, its evaluations and the report.
#[test]
fn a_changed_method_changes_its_rows_and_reruns_only_its_jobs() {
    let (base_results, base) = baseline();
    let project = scratch("perturbed-project");
    for folder in ["robots", "environments", "experiments"] {
        copy_dir(&root().join(folder), &project.join(folder));
    }
    let bc = project.join("experiments/methods/bc.ron");
    let text = std::fs::read_to_string(&bc).unwrap();
    assert!(text.contains("hidden: [512, 512]"));
    std::fs::write(&bc, text.replace("hidden: [512, 512]", "hidden: [64]")).unwrap();
    let results = scratch("perturbed-results");
    copy_dir(base_results, &results);
    let out = run(&project, "table3", &results, &["--jobs", "1", "--threads", "1"]);
    let log = String::from_utf8_lossy(&out.stderr);
    // 2 locomotion policies, 3 experts, the demonstrations, 4 other policies, their 24
    // evaluations and the 12 of the reference rows are reused.
    assert!(log.contains("54 jobs: 8 to run, 0 to resume, 46 finished earlier"), "{log}");
    let changed = digest(&results, "table3");
    assert_ne!(rows_of(&changed, "bc"), rows_of(base, "bc"), "BC's trials must change with its network");
    for method in ["bct", "dp", "cp", "xnav", "planner", "expert"] {
        assert_eq!(rows_of(&changed, method), rows_of(base, method), "{method} did not change");
    }
    for dir in [project, results] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// A trial record left from other settings is not reported as this run's cell: `report` stops
/// and names it, and `report --partial` leaves it out.
#[test]
fn a_cell_evaluated_under_other_settings_is_not_reported() {
    let (base_results, _) = baseline();
    let results = scratch("stale-cell");
    copy_dir(base_results, &results);
    let run_dir = results.join("table3/smoke");
    let status = run_dir.join("trials/bc/go2.json");
    let text = std::fs::read_to_string(&status).unwrap();
    let mut job: serde_json::Value = serde_json::from_str(&text).unwrap();
    job["key"] = serde_json::json!("0000000000000000");
    std::fs::write(&status, job.to_string()).unwrap();
    let dir = run_dir.to_str().unwrap();
    let out = xnav(&root(), &["report", dir]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a stale cell must not be reported: {err}");
    assert!(err.contains("trials of bc on go2 were made under other settings") && err.contains("go2.json"), "{err}");
    let out = xnav(&root(), &["report", dir, "--partial"]).output().unwrap();
    let (stdout, err) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{err}");
    assert!(err.contains("bc on go2: left out"), "{err}");
    let bc_row = stdout.lines().find(|l| l.starts_with("| BC |")).unwrap();
    assert!(bc_row.starts_with("| BC | – |"), "the stale cell is a dash: {bc_row}");
    let _ = std::fs::remove_dir_all(results);
}

/// Damaged artifacts of a finished run, one per kind of job: `verify` names each, and running
/// again reruns exactly the jobs that wrote them (their dependants get the bytes they ran on
/// back, so they are reused) and gives the undamaged run's table.
#[test]
fn a_damaged_artifact_reruns_exactly_its_job_and_gives_the_same_table() {
    let (base_results, base) = baseline();
    let results = scratch("damaged");
    copy_dir(base_results, &results);
    let verify = |results: &Path| xnav(&root(), &["verify", results.to_str().unwrap(), "--json"]).output().unwrap();
    let out = verify(&results);
    assert!(out.status.success(), "an intact run verifies: {}", String::from_utf8_lossy(&out.stdout));
    let truncate = |rel: &str| {
        let path = results.join(rel);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len().min(100)]).unwrap();
    };
    let flip = |rel: &str| {
        let path = results.join(rel);
        let mut bytes = std::fs::read(&path).unwrap();
        let middle = bytes.len() / 2;
        bytes[middle] ^= 0x01;
        std::fs::write(&path, bytes).unwrap();
    };
    truncate("experts/smoke/wheeled/policy/model.bpk");
    flip("demos/smoke/demonstrations.parquet");
    flip("policies/smoke/bc/policy/model.bpk");
    truncate("table3/smoke/trials/dp/go2.parquet");
    flip("table3/smoke/trajectories/xnav_jackal.png");
    flip("table3/smoke/tables/table3.csv");
    let out = verify(&results);
    assert!(!out.status.success());
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["problems"], 6, "{report}");
    let problems: Vec<String> = report["checked"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|j| {
            j["problems"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| format!("{} {}", p["file"].as_str().unwrap(), p["problem"].as_str().unwrap()))
        })
        .collect();
    assert!(problems.iter().any(|p| p.contains("wheeled/policy/model.bpk is truncated (100 of its")), "{problems:?}");
    assert!(
        problems.iter().any(|p| p.ends_with("demonstrations.parquet changed since it was written")),
        "{problems:?}"
    );

    let out = run(&root(), "table3", &results, &["--jobs", "1", "--threads", "1"]);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(log.contains("expert/wheeled: policy/model.bpk is truncated"), "{log}");
    let mut rerun: Vec<&str> = log
        .lines()
        .filter(|l| l.starts_with('[') && !l.ends_with(" reused"))
        .filter_map(|l| l.split_whitespace().nth(1))
        .collect();
    rerun.sort();
    assert_eq!(
        rerun,
        ["demonstrations", "evaluate/dp/go2", "evaluate/xnav/jackal", "expert/wheeled", "policy/bc", "report"],
        "{log}"
    );
    assert_eq!(&digest(&results, "table3"), base);
    assert!(verify(&results).status.success());
    let _ = std::fs::remove_dir_all(results);
}

/// A clone has no demonstration dataset (it is not committed): `verify` says so without calling
/// it damage, and the folder verifies.
#[test]
fn a_results_folder_without_its_uncommitted_dataset_verifies() {
    let gitignore = std::fs::read_to_string(root().join(".gitignore")).unwrap();
    assert!(
        gitignore.lines().any(|l| l == "results/demos/*/*.parquet"),
        "the dataset `verify` expects to be absent is the one .gitignore leaves out"
    );
    let (base_results, _) = baseline();
    let results = scratch("uncommitted");
    copy_dir(base_results, &results);
    std::fs::remove_file(results.join("demos/smoke/demonstrations.parquet")).unwrap();
    let out = xnav(&root(), &["verify", results.to_str().unwrap(), "--json"]).output().unwrap();
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(out.status.success(), "{report}");
    assert_eq!((report["problems"].as_u64(), report["files_not_committed"].as_u64()), (Some(0), Some(1)), "{report}");
    let absent: Vec<&str> = report["checked"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|j| j["not_committed"].as_array().unwrap().iter().filter_map(|f| f.as_str()))
        .collect();
    assert!(absent.len() == 1 && absent[0].ends_with("demos/smoke/demonstrations.parquet"), "{absent:?}");
    let text = xnav(&root(), &["verify", results.to_str().unwrap()]).output().unwrap();
    assert!(
        String::from_utf8_lossy(&text.stdout)
            .contains("demonstrations.parquet: not in this copy, and not committed by design")
    );
    let _ = std::fs::remove_dir_all(results);
}

/// A profile that gives one method its own number of epochs plans to rerun that method's jobs
/// alone: every other method keeps the key of the shared training budget.
#[test]
fn epochs_for_one_method_replan_only_that_method() {
    let (base_results, _) = baseline();
    let results = base_results.to_str().unwrap();
    let args = [
        "run",
        "table3",
        "--profile",
        "smoke",
        "--results",
        results,
        "--dry-run",
        "--set",
        r#"distillation.epochs_by_method={"bct": 3}"#,
    ];
    let out = xnav(&root(), &args).output().unwrap();
    let log = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    assert!(log.contains("54 jobs: 8 to run, 0 to resume, 46 finished earlier"), "{log}");
    let rerun: Vec<&str> =
        log.lines().filter(|l| l.starts_with("run ")).filter_map(|l| l.split_whitespace().nth(1)).collect();
    assert!(rerun.iter().all(|job| job.contains("/bct") || *job == "report"), "{rerun:?}");
}

/// On-policy rounds (`distillation.on_policy_by_method`) for one method are a job of their own
/// after its training: the trained policy is reused, the rounds run, and that method's cells
/// (and those of the variants that share its weights) are evaluated on the rounds' policy.
#[test]
fn on_policy_rounds_for_one_method_reuse_its_policy_and_feed_only_its_cells() {
    let (base_results, _) = baseline();
    let results = scratch("on-policy");
    copy_dir(base_results, &results);
    let trained = std::fs::read(results.join("policies/smoke/xnav/policy/model.bpk")).unwrap();
    let rounds = [
        "--set",
        r#"distillation.on_policy_by_method={"xnav": {"rounds": 2, "episodes_per_expert": 2, "expert_share": 0.5, "epochs": 1}}"#,
        "--set",
        r#"eval.methods=["xnav", "bc"]"#,
        "--set",
        r#"eval.robots=["jackal"]"#,
    ];
    // A clone lacks the demonstrations' dataset, and the rounds train on it too: it is collected
    // again (byte for byte) rather than the rounds failing for want of it.
    std::fs::remove_file(results.join("demos/smoke/demonstrations.parquet")).unwrap();
    let out = run(&root(), "table3", &results, &rounds);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    // 2 locomotion policies, 3 experts, both policies and BC's cell are reused; the
    // demonstrations, the rounds, X-Nav's cell and the report run.
    assert!(log.contains("12 jobs: 4 to run, 0 to resume, 8 finished earlier"), "{log}");
    assert!(log.contains("demonstrations: reproduced its recorded outputs byte for byte"), "{log}");
    assert!(log.contains("on_policy/xnav") && log.contains("on-policy round 2/2"), "{log}");
    let table = std::fs::read_to_string(results.join("table3/smoke/tables/table3.md")).unwrap();
    assert!(table.contains("| X-Nav + 2 on-policy rounds |") && table.contains("| BC |"), "{table}");
    let xnav = results.join("policies/smoke/xnav");
    assert_eq!(std::fs::read(xnav.join("policy/model.bpk")).unwrap(), trained, "the trained policy is left as it was");
    let served = std::fs::read(xnav.join("on_policy/policy/model.bpk")).unwrap();
    assert_eq!(served, std::fs::read(xnav.join("on_policy/round_2/policy/model.bpk")).unwrap());
    assert_ne!(served, trained);
    for round in ["round_1", "round_2"] {
        let meta = xnav_data::demos::read_meta(&xnav.join("on_policy").join(round).join("episodes.parquet")).unwrap();
        assert_eq!(meta.episodes, 6, "2 episodes for each of the 3 expert groups");
    }
    // A third round continues from the two done, and asking for two again drops it.
    let episodes = |round: &str| std::fs::read(xnav.join("on_policy").join(round).join("episodes.parquet")).unwrap();
    let (first, second) = (episodes("round_1"), episodes("round_2"));
    let with_rounds = |n: usize| {
        let mut args = rounds.map(String::from);
        args[1] = args[1].replace(r#""rounds": 2"#, &format!(r#""rounds": {n}"#));
        args
    };
    for (n, served_round) in [(3, "round_3"), (2, "round_2")] {
        let args = with_rounds(n);
        let out = run(&root(), "table3", &results, &args.iter().map(String::as_str).collect::<Vec<_>>());
        let log = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{log}");
        assert!(log.contains("12 jobs: 2 to run, 1 to resume, 9 finished earlier"), "{log}");
        assert!(log.contains("on_policy/xnav: continues from the rounds done"), "{log}");
        assert_eq!((episodes("round_1"), episodes("round_2")), (first.clone(), second.clone()));
        assert_eq!(xnav.join("on_policy/round_3").exists(), n == 3);
        let now = std::fs::read(xnav.join("on_policy/policy/model.bpk")).unwrap();
        assert_eq!(now, std::fs::read(xnav.join("on_policy").join(served_round).join("policy/model.bpk")).unwrap());
        assert_eq!(now == served, n == 2, "two rounds again serve what two rounds served");
    }
    // A clone lacks the rounds' episodes by design (.gitignore): the finished rounds are reused.
    for round in ["round_1", "round_2"] {
        std::fs::remove_file(xnav.join("on_policy").join(round).join("episodes.parquet")).unwrap();
    }
    let again = run(&root(), "table3", &results, &rounds);
    let log = String::from_utf8_lossy(&again.stderr);
    assert!(log.contains("12 jobs: 0 to run, 0 to resume, 12 finished earlier"), "{log}");
    let _ = std::fs::remove_dir_all(results);
}

/// `distillation.student_seed` trains a replicate of the students beside the first: it reuses
/// the experts and demonstrations, writes its policy and table under `smoke.student_seed_1/`,
/// leaves the first replicate's files as they were, and trains a student of its own.
#[test]
fn a_student_replicate_reuses_the_experts_and_keeps_its_own_folders() {
    let (base_results, base) = baseline();
    let results = scratch("replicate");
    copy_dir(base_results, &results);
    let first_weights = std::fs::read(results.join("policies/smoke/bc/policy/model.bpk")).unwrap();
    let only_bc_on_jackal = [
        "--set",
        "distillation.student_seed=1",
        "--set",
        r#"eval.methods=["bc"]"#,
        "--set",
        r#"eval.robots=["jackal"]"#,
    ];
    let out = run(&root(), "table3", &results, &only_bc_on_jackal);
    let log = String::from_utf8_lossy(&out.stderr);
    // 2 locomotion policies, 3 experts and the demonstrations are reused; BC's policy, its cell
    // and the report run.
    assert!(log.contains("9 jobs: 3 to run, 0 to resume, 6 finished earlier"), "{log}");
    let replicate_weights = std::fs::read(results.join("policies/smoke.student_seed_1/bc/policy/model.bpk")).unwrap();
    assert_ne!(replicate_weights, first_weights, "the replicate trains from its own seed");
    assert_eq!(std::fs::read(results.join("policies/smoke/bc/policy/model.bpk")).unwrap(), first_weights);
    assert_eq!(&digest(&results, "table3"), base, "the first replicate's table is untouched");
    let replicate_run = results.join("table3/smoke.student_seed_1");
    let table = std::fs::read_to_string(replicate_run.join("tables/table3.csv")).unwrap();
    assert!(table.lines().any(|l| l.contains("bc") && l.contains("jackal")), "{table}");
    let own = xnav_data::trials::read(&replicate_run.join("trials/bc/jackal.parquet")).unwrap();
    let first = xnav_data::trials::read(&results.join("table3/smoke/trials/bc/jackal.parquet")).unwrap();
    assert_eq!(own.len(), first.len());
    assert_ne!(own.iter().map(|r| r.path_m).collect::<Vec<_>>(), first.iter().map(|r| r.path_m).collect::<Vec<_>>());
    // `replicates` sets the two side by side: BC on Jackal, the only cell both evaluated.
    let dirs = [results.join("table3/smoke"), replicate_run.clone()];
    let out = xnav(&root(), &["replicates", dirs[0].to_str().unwrap(), dirs[1].to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cells = report["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 1, "{report}");
    assert_eq!((cells[0]["method"].as_str(), cells[0]["robot"].as_str()), (Some("bc"), Some("jackal")));
    assert_eq!(cells[0]["sr_by_replicate"].as_array().map(Vec::len), Some(2));
    assert_eq!(cells[0]["trials"].as_u64(), Some(2 * own.len() as u64));
    // The same replicate again reruns nothing.
    let again = run(&root(), "table3", &results, &[&only_bc_on_jackal[..], &["--dry-run"]].concat());
    let log = String::from_utf8_lossy(&again.stdout).to_string() + &String::from_utf8_lossy(&again.stderr);
    assert!(log.contains("9 jobs: 0 to run, 0 to resume, 9 finished earlier"), "{log}");
    // A cell still to come stops `replicates`; `--partial` leaves it out and names it.
    std::fs::remove_file(results.join("table3/smoke/trials/dp/go2.parquet")).unwrap();
    let replicates = |extra: &[&str]| {
        xnav(
            &root(),
            &[&["replicates", dirs[0].to_str().unwrap(), dirs[1].to_str().unwrap(), "--json"], extra].concat(),
        )
        .output()
        .unwrap()
    };
    let out = replicates(&[]);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && log.contains("the evaluation of dp on go2 has not run"), "{log}");
    let out = replicates(&["--partial"]);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && log.contains("dp on go2: not evaluated yet"), "{log}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["cells"].as_array().map(Vec::len), Some(1), "{report}");
    let _ = std::fs::remove_dir_all(results);
}

/// A PPO override for one group replans that group's expert (and what depends on it), not the
/// other experts.
#[test]
fn a_ppo_override_for_one_group_replans_only_that_expert() {
    let (base_results, _) = baseline();
    let results = base_results.to_str().unwrap();
    let args = [
        "run",
        "table3",
        "--profile",
        "smoke",
        "--results",
        results,
        "--dry-run",
        "--set",
        r#"experts.ppo.groups={"SmallQuad": {"iterations": 3}}"#,
    ];
    let out = xnav(&root(), &args).output().unwrap();
    let log = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{log}");
    let rerun: Vec<&str> =
        log.lines().filter(|l| l.starts_with("run ")).filter_map(|l| l.split_whitespace().nth(1)).collect();
    assert!(rerun.contains(&"expert/small_quad"), "{log}");
    assert!(!rerun.iter().any(|job| *job == "expert/wheeled" || *job == "expert/large_quad"), "{rerun:?}");
}

/// An experiment kept outside the project names a URDF robot by path, with the URDF beside it:
/// the run evaluates it (its URDF resolves relative to the robot file, not to the project).
#[test]
fn an_experiment_outside_the_project_runs_its_own_urdf_robot() {
    let (base_results, _) = baseline();
    let outside = scratch("outside-experiment");
    std::fs::create_dir_all(&outside).unwrap();
    let go2 = std::fs::read_to_string(root().join("robots/urdf/go2.ron")).unwrap();
    assert!(go2.contains("descriptions/unitree_go2/go2_description.urdf"));
    std::fs::write(
        outside.join("my_robot.ron"),
        go2.replace("descriptions/unitree_go2/go2_description.urdf", "my_robot.urdf"),
    )
    .unwrap();
    std::fs::copy(
        root().join("robots/urdf/descriptions/unitree_go2/go2_description.urdf"),
        outside.join("my_robot.urdf"),
    )
    .unwrap();
    let table3 = std::fs::read_to_string(root().join("experiments/table3.ron")).unwrap();
    let robots = r#"robots: ["go2", "a1", "anymal_b", "jackal", "dingo", "create3"]"#;
    assert!(table3.contains(robots));
    let experiment = outside.join("mine.ron");
    std::fs::write(
        &experiment,
        table3
            .replace(robots, r#"robots: ["my_robot.ron"]"#)
            .replace(r#"methods: ["bc", "bct", "dp", "cp", "xnav"]"#, r#"methods: ["bc"]"#),
    )
    .unwrap();
    // The experts, demonstrations and BC policy of the baseline are reused: only the
    // evaluation and the report run.
    let results = scratch("outside-results");
    copy_dir(base_results, &results);
    run(&root(), experiment.to_str().unwrap(), &results, &["--jobs", "1", "--threads", "1"]);
    let table = std::fs::read_to_string(results.join("mine/smoke/tables/mine.csv")).unwrap();
    assert!(table.contains("my_robot"), "{table}");
    for dir in [outside, results] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// A robot whose simulation blows up (every mass 1e-12 kg: rapier fails inside its first step)
/// does not take the run down: each of its trials ends as `diverged`, a failure, and the tables
/// are written with the diverged share.
#[test]
fn an_unstable_robot_s_trials_end_as_diverged_and_the_run_completes() {
    let outside = scratch("unstable-experiment");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::copy(root().join("tests/fixtures/unstable/unstable_quadruped.ron"), outside.join("unstable.ron")).unwrap();
    let table3 = std::fs::read_to_string(root().join("experiments/table3.ron")).unwrap();
    let robots = r#"robots: ["go2", "a1", "anymal_b", "jackal", "dingo", "create3"]"#;
    let methods = r#"methods: ["bc", "bct", "dp", "cp", "xnav", "planner", "expert"]"#;
    assert!(table3.contains(robots) && table3.contains(methods));
    let experiment = outside.join("unstable_run.ron");
    std::fs::write(
        &experiment,
        table3.replace(robots, r#"robots: ["unstable.ron"]"#).replace(methods, r#"methods: ["planner"]"#),
    )
    .unwrap();
    let results = scratch("unstable-results");
    let out = run(&root(), experiment.to_str().unwrap(), &results, &["--jobs", "1", "--threads", "1"]);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(!log.contains("panicked"), "a diverged trial is an outcome, not a crash report:\n{log}");
    let records = xnav_data::trials::read(&results.join("unstable_run/smoke/trials/planner/unstable.parquet")).unwrap();
    assert_eq!(records.len(), 4);
    assert!(
        records.iter().all(|r| r.termination == "diverged" && !r.success && r.final_distance_m.is_finite()),
        "{records:?}"
    );
    let trials = std::fs::read_to_string(results.join("unstable_run/smoke/tables/unstable_run_trials.md")).unwrap();
    assert!(trials.contains("diverged (%)") && trials.contains("| 100.0 |"), "{trials}");
    for dir in [outside, results] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// Kills a run once some jobs have finished; running again skips them and ends with the table an
/// uninterrupted run gives.
#[test]
fn a_killed_run_continues_and_gives_the_uninterrupted_table() {
    let (_, base) = baseline();
    let results = scratch("killed");
    let args = [
        "run",
        "table3",
        "--profile",
        "smoke",
        "--results",
        results.to_str().unwrap(),
        "--jobs",
        "1",
        "--threads",
        "1",
    ];
    let mut child =
        xnav(&root(), &args).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
    let finished = |path: PathBuf| std::fs::read_to_string(path).is_ok_and(|t| t.contains("\"finished\": true"));
    let marker = results.join("policies/smoke/bc/job.json");
    let started = std::time::Instant::now();
    while !finished(marker.clone()) {
        assert!(started.elapsed().as_secs() < 300, "the first policy never finished");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!results.join("table3/smoke/tables/table3.csv").exists(), "killed before the report");
    let out = run(&root(), "table3", &results, &["--jobs", "1", "--threads", "1"]);
    let log = String::from_utf8_lossy(&out.stderr);
    for job in ["expert/small_quad", "expert/large_quad", "expert/wheeled", "demonstrations", "policy/bc"] {
        assert!(log.contains(&format!("] {job} reused")), "{job} should be reused:\n{log}");
    }
    assert_eq!(&digest(&results, "table3"), base);
    let _ = std::fs::remove_dir_all(results);
}

/// Jobs the runners of a folder ran (not reused), from each runner's record under `runners/`.
fn runs_per_job(results: &Path, experiment: &str) -> std::collections::BTreeMap<String, Vec<String>> {
    let mut ran = std::collections::BTreeMap::<String, Vec<String>>::new();
    for entry in std::fs::read_dir(results.join(experiment).join("smoke").join("runners")).unwrap() {
        let record: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(entry.unwrap().path()).unwrap()).unwrap();
        for job in record["jobs"].as_array().unwrap() {
            if job["decision"] != "reuse" {
                ran.entry(job["id"].as_str().unwrap().to_string())
                    .or_default()
                    .push(record["runner"].as_str().unwrap().to_string());
            }
        }
    }
    ran
}

#[test]
fn runners_sharing_a_folder_run_each_job_once_and_give_the_single_runner_s_tables() {
    let (base_dir, base) = baseline();
    let tables = |results: &Path| -> Vec<Vec<u8>> {
        ["csv", "md", "tex"]
            .iter()
            .map(|ext| std::fs::read(results.join(format!("table3/smoke/tables/table3.{ext}"))).unwrap())
            .collect()
    };
    for runners in [2, 3] {
        let results = scratch(&format!("{runners}-runners"));
        let args = [
            "run",
            "table3",
            "--profile",
            "smoke",
            "--results",
            results.to_str().unwrap(),
            "--jobs",
            "1",
            "--threads",
            "1",
        ];
        let children: Vec<_> = (0..runners)
            .map(|_| {
                xnav(&root(), &args)
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for child in children {
            let out = child.wait_with_output().unwrap();
            assert!(out.status.success(), "a runner failed:\n{}", String::from_utf8_lossy(&out.stderr));
        }
        let ran = runs_per_job(&results, "table3");
        assert_eq!(ran.len(), 54, "every job ran: {ran:?}");
        let twice: Vec<_> = ran.iter().filter(|(_, by)| by.len() != 1).collect();
        assert!(twice.is_empty(), "jobs run by more than one runner: {twice:?}");
        let by: std::collections::BTreeSet<&String> = ran.values().flatten().collect();
        assert_eq!(by.len(), runners, "each of the {runners} runners ran jobs: {by:?}");
        assert_eq!(&digest(&results, "table3"), base);
        assert_eq!(tables(&results), tables(base_dir), "{runners} runners: the tables' bytes");
        let status =
            xnav(&root(), &["status", results.join("table3/smoke").to_str().unwrap(), "--json"]).output().unwrap();
        let status: serde_json::Value = serde_json::from_slice(&status.stdout).unwrap();
        assert_eq!(
            (status["done"].as_u64(), status["running"].as_u64(), status["queued"].as_u64()),
            (Some(54), Some(0), Some(0)),
            "{status}"
        );
        let leftover: Vec<_> = walk(&results).into_iter().filter(|p| p.to_string_lossy().contains(".claim")).collect();
        assert!(leftover.is_empty(), "claims left behind: {leftover:?}");
        let _ = std::fs::remove_dir_all(results);
    }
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

#[test]
fn a_job_whose_runner_was_killed_holding_its_claim_is_taken_over_from_its_checkpoint() {
    let (_, base) = baseline();
    let results = scratch("killed-claim");
    let args = [
        "run",
        "table3",
        "--profile",
        "smoke",
        "--results",
        results.to_str().unwrap(),
        "--jobs",
        "1",
        "--threads",
        "1",
    ];
    let mut child =
        xnav(&root(), &args).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
    // The first expert has written its last checkpoint and is evaluating, its claim held.
    let expert = results.join("experts/smoke/small_quad");
    let started = std::time::Instant::now();
    while !(expert.join("checkpoints/iteration_000002").is_dir() && expert.join("job.claim").is_file()) {
        assert!(started.elapsed().as_secs() < 300, "the first expert never reached its last checkpoint");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(expert.join("job.claim").is_file(), "the killed runner's claim stays behind");
    let out = run(&root(), "table3", &results, &["--jobs", "1", "--threads", "1"]);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(
        log.contains(&format!(
            "expert/small_quad: its runner {}:{} is gone; taking it over",
            std::fs::read_to_string("/proc/sys/kernel/hostname").map(|h| h.trim().to_string()).unwrap_or_default(),
            child.id()
        )),
        "{log}"
    );
    let ran = runs_per_job(&results, "table3");
    // Every job but the two locomotion policies, which the killed runner had finished (and, killed,
    // never recorded) before the expert.
    assert_eq!(ran.len(), 52, "{ran:?}");
    assert!(!ran.contains_key("locomotion/small_quad"), "{ran:?}");
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(results.join("table3/smoke/manifest.json")).unwrap()).unwrap();
    let expert_record = record["jobs"].as_array().unwrap().iter().find(|j| j["id"] == "expert/small_quad").unwrap();
    assert_eq!(expert_record["decision"], "resume", "continued from its checkpoint: {expert_record}");
    assert_eq!(&digest(&results, "table3"), base);
    let _ = std::fs::remove_dir_all(results);
}

/// `export` writes the four files for an expert and for Nav-ACT students, and the exported
/// networks give xnav's own outputs on the recorded inputs: onnxruntime within 1e-4 and the
/// PyTorch loader (`python/xnav_policy.py`) within 1e-5, where Python has them.
#[test]
fn exported_policies_give_xnav_s_outputs_in_onnxruntime_and_pytorch() {
    let (results, _) = baseline();
    let out = scratch("export");
    let policies = [
        ("wheeled_expert", results.join("experts/smoke/wheeled/policy")),
        ("small_quad_expert", results.join("experts/smoke/small_quad/policy")),
        ("xnav", results.join("policies/smoke/xnav")),
        ("bct", results.join("policies/smoke/bct")),
        ("bc", results.join("policies/smoke/bc")),
        ("dp", results.join("policies/smoke/dp")),
        ("cp", results.join("policies/smoke/cp")),
    ];
    for (name, dir) in &policies {
        let target = out.join(name);
        let o = xnav(&root(), &["export", dir.to_str().unwrap(), "--out", target.to_str().unwrap(), "--json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(report["files"].as_array().map(Vec::len), Some(4), "{name}");
        let config: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(target.join("config.json")).unwrap()).unwrap();
        assert_eq!(config["control_period_s"], 0.02, "{name}");
        let sample: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(target.join("sample.json")).unwrap()).unwrap();
        assert_eq!(sample["inputs"]["obs"].as_array().map(Vec::len), Some(64), "{name}");
        assert_eq!(sample["actions"].as_array().map(Vec::len), Some(64), "{name}");
        // A sampler takes its noise as an input, recorded beside the observations.
        let samples = matches!(*name, "dp" | "cp");
        assert_eq!(sample["inputs"]["noise"].as_array().map(Vec::len), samples.then_some(64), "{name}");
        assert_eq!(config["sampling"].is_object(), samples, "{name}");
        for (runtime, module) in [("--onnx", "onnxruntime"), ("", "torch")] {
            let available = Command::new("python3").args(["-c", &format!("import {module}")]).output();
            if !available.is_ok_and(|o| o.status.success()) {
                println!("SKIPPED: {name} with {module}: python3 cannot import {module}");
                continue;
            }
            let script = root().join("python/xnav_policy.py");
            let mut args = vec![script.to_str().unwrap(), "--check", target.to_str().unwrap()];
            if !runtime.is_empty() {
                args.push(runtime);
            }
            let check = Command::new("python3").args(&args).output().unwrap();
            let stdout = String::from_utf8_lossy(&check.stdout);
            assert!(check.status.success(), "{name} with {module}: {stdout}{}", String::from_utf8_lossy(&check.stderr));
            let report: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
            println!("{name} with {module}: max_abs_diff {}", report["max_abs_diff"]);
        }
    }
    let _ = std::fs::remove_dir_all(out);
}

/// A shared job that reruns only because a file not committed by design is missing here (the
/// demonstrations dataset), and reproduces its outputs byte for byte, leaves its recorded files
/// as they were; and what shared jobs record is narrowed to what their key covers.
#[test]
fn a_rerun_that_reproduces_a_shared_job_leaves_its_files_untouched() {
    let (base, _) = baseline();
    let results = scratch("reproduce");
    copy_dir(base, &results);
    let demos = results.join("demos/smoke");
    let read = |f: &str| std::fs::read(demos.join(f)).unwrap();
    let before = [read("job.json"), read("demonstrations.json")];
    std::fs::remove_file(demos.join("demonstrations.parquet")).unwrap();
    // Another experiment's run on the same demonstrations: BC with a longer training, so that a
    // policy must train and the demonstrations are collected again.
    let out = run(
        &root(),
        "table3",
        &results,
        &[
            "--set",
            r#"eval.methods=["bc"]"#,
            "--set",
            r#"eval.robots=["jackal"]"#,
            "--set",
            "distillation.epochs_by_method={\"bc\":2}",
        ],
    );
    let said = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("demonstrations: reproduced its recorded outputs byte for byte"), "{said}");
    assert!(demos.join("demonstrations.parquet").is_file());
    assert_eq!([read("job.json"), read("demonstrations.json")], before, "the demonstrations' files are as they were");
    // The recorded configurations name no evaluated robot and keep only the job's own method.
    for (file, methods) in
        [("policies/smoke/bc/resolved.ron", vec!["bc"]), ("experts/smoke/wheeled/resolved.ron", vec![])]
    {
        let text = std::fs::read_to_string(results.join(file)).unwrap();
        let r: xnav_core::config::ResolvedExperiment = xnav_core::config::ron_options().from_str(&text).unwrap();
        assert!(r.settings.eval.robots.is_empty() && r.settings.eval.methods == methods, "{file}");
        assert!(r.robots.keys().all(|k| k.starts_with("template_")), "{file}: {:?}", r.robots.keys());
    }
    let _ = std::fs::remove_dir_all(results);
}

/// `verify RUN --rerun K` evaluates committed cells again with this build: the baseline's cells
/// reproduce, and a committed record changed by hand is named, field by field, with a failing
/// exit.
#[test]
fn the_reproduction_audit_passes_the_baseline_and_names_a_changed_record() {
    let (base, _) = baseline();
    let results = scratch("audit");
    copy_dir(base, &results);
    let run_dir = results.join("table3/smoke");
    let audit = |k: &str| {
        xnav(&root(), &["verify", run_dir.to_str().unwrap(), "--rerun", k, "--seed", "3", "--json"]).output().unwrap()
    };
    let o = audit("3");
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["cells"].as_array().map(Vec::len), Some(3));
    assert_eq!(report["trials"], 12);
    // One committed trial of every cell made 1 cm longer: whichever cells the audit picks, it
    // finds them.
    for method in std::fs::read_dir(run_dir.join("trials")).unwrap() {
        for file in std::fs::read_dir(method.unwrap().path()).unwrap() {
            let path = file.unwrap().path();
            if path.extension().is_some_and(|e| e == "parquet") {
                let mut records = xnav_data::trials::read(&path).unwrap();
                records[1].path_m += 0.01;
                xnav_data::trials::write(&path, &records).unwrap();
            }
        }
    }
    let o = audit("2");
    assert!(!o.status.success());
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let differences = report["differences"].as_array().unwrap();
    assert_eq!(differences.len(), 2, "{differences:?}");
    assert!(differences.iter().all(|d| d["field"] == "path_m" && d["trial"] == 1), "{differences:?}");
    let _ = std::fs::remove_dir_all(results);
}

/// `evaluate POLICY --robot FILE` evaluates a trained student on a robot no experiment names,
/// reusing the experts, demonstrations and policy (no training, even without the dataset), and
/// writes the cell's table and trial records in a folder of its own.
#[test]
fn a_trained_student_is_evaluated_on_a_new_robot_without_retraining() {
    let (base, _) = baseline();
    let results = scratch("evaluate");
    copy_dir(base, &results);
    std::fs::remove_file(results.join("demos/smoke/demonstrations.parquet")).unwrap();
    let robot = root().join("tests/fixtures/urdf/tiny_wheeled.ron");
    let o = xnav(
        &root(),
        &[
            "evaluate",
            results.join("policies/smoke/xnav").to_str().unwrap(),
            "--robot",
            robot.to_str().unwrap(),
            "--json",
        ],
    )
    .output()
    .unwrap();
    let said = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{said}");
    for job in ["expert/wheeled", "demonstrations", "policy/xnav"] {
        assert!(said.contains(&format!("{job} reused")), "{job}: {said}");
    }
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(report["markdown"].as_str().unwrap().contains("Tiny wheeled SR"), "{report}");
    let cells: Vec<PathBuf> = std::fs::read_dir(results.join("evaluate_xnav_tiny_wheeled/smoke/trials/xnav"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
        .collect();
    assert_eq!(cells.len(), 1, "{cells:?}");
    assert_eq!(xnav_data::trials::read(&cells[0]).unwrap().len(), 4);
    assert!(!results.join("demos/smoke/demonstrations.parquet").exists(), "nothing collected again");
    let _ = std::fs::remove_dir_all(results);
}
