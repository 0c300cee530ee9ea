//! Exclusive claims on jobs, so that any number of runners — processes on one machine, or on
//! several machines sharing the results folder — can work through one job graph without two of
//! them running the same job.
//!
//! A job's claim is the file `<status>.claim` beside its status (`job.claim` beside `job.json`,
//! `go2.claim` beside an evaluation's `go2.json`). It is taken atomically: the holder's record is
//! written to a private file first, then hard-linked to the claim's name, which fails when the
//! name exists (also on NFS, where `O_EXCL` has not always been atomic). So a claim that exists
//! is complete, and exactly one of the runners racing for it gets it.
//!
//! A claim is stale when its holder is gone: on the holder's own host, when the process it names
//! no longer runs (its pid and its start time, so a reused pid is not mistaken for it); from
//! another host, when the claim's heartbeat — its modification time, refreshed every
//! [`HEARTBEAT`] while held — is older than [`stale_after`]. A stale claim is taken over by
//! renaming it aside (one rename of a name succeeds, the others find it gone) and claiming anew.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime};

use serde::{Deserialize, Serialize};

use xnav_core::fsutil::host_name;

/// How often a runner refreshes the claims it holds.
pub const HEARTBEAT: Duration = Duration::from_secs(15);

/// A claim whose heartbeat is older than this, from another host, is stale: 8 missed
/// heartbeats, or the value of `XNAV_CLAIM_STALE_S`.
pub fn stale_after() -> Duration {
    std::env::var("XNAV_CLAIM_STALE_S")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s > 0.0)
        .map_or(HEARTBEAT * 8, Duration::from_secs_f64)
}

/// Who holds a claim.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Holder {
    pub host: String,
    pub pid: u32,
    /// The process's start time in clock ticks since boot (`/proc/<pid>/stat`, field 22), which
    /// tells a live holder from a later process that got its pid; 0 where unknown.
    #[serde(default)]
    pub process_start_ticks: u64,
    /// When the claim was taken [s since the Unix epoch].
    pub since_unix_s: f64,
}

impl Holder {
    /// This process.
    pub fn this_process() -> Self {
        let pid = std::process::id();
        Self {
            host: host_name().to_string(),
            pid,
            process_start_ticks: process_start_ticks(pid).unwrap_or(0),
            since_unix_s: unix_seconds(SystemTime::now()),
        }
    }

    /// A claim that exists but cannot be read (another runner's, being replaced).
    fn unknown() -> Self {
        Self { host: "unknown".into(), pid: 0, process_start_ticks: 0, since_unix_s: 0.0 }
    }

    /// `host:pid`, as the status and the manifest write it.
    pub fn name(&self) -> String {
        format!("{}:{}", self.host, self.pid)
    }

    /// Whether this holder is known to be gone, judged from this host.
    fn is_gone(&self, heartbeat: Option<SystemTime>, stale_after: Duration) -> bool {
        if self.host == host_name() && Path::new("/proc/self").exists() {
            return match process_start_ticks(self.pid) {
                None => true,
                Some(ticks) => self.process_start_ticks != 0 && ticks != self.process_start_ticks,
            };
        }
        heartbeat.and_then(|t| SystemTime::now().duration_since(t).ok()).is_some_and(|age| age > stale_after)
    }
}

fn process_start_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count from after it.
    let rest = &stat[stat.rfind(')')? + 1..];
    // Field 3 is the first after the name; field 22 is the 20th from there. A zombie, exited but
    // not yet reaped, is gone.
    let fields: Vec<&str> = rest.split_whitespace().collect();
    if fields.first() == Some(&"Z") {
        return None;
    }
    fields.get(19)?.parse().ok()
}

/// `2026-12-15T20:01:53Z` for seconds since the Unix epoch (days to dates by Howard Hinnant's
/// civil-from-days).
pub fn utc_time(unix_s: f64) -> String {
    let secs = unix_s.max(0.0) as i64;
    let (days, rest) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", rest / 3600, rest / 60 % 60, rest % 60)
}

fn unix_seconds(t: SystemTime) -> f64 {
    t.duration_since(SystemTime::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

/// The claim file of the job whose status is `status_path`.
pub fn claim_path(status_path: &Path) -> PathBuf {
    status_path.with_extension("claim")
}

/// Whether `name` is a claim or one of its temporary files (not a job's output).
pub fn is_claim_file(name: &str) -> bool {
    name.ends_with(".claim") || name.contains(".claim.")
}

/// The holder of the claim at `status_path`'s job, if there is one (stale or not).
pub fn holder(status_path: &Path) -> Option<Holder> {
    serde_json::from_str(&std::fs::read_to_string(claim_path(status_path)).ok()?).ok()
}

/// Whether the job's claim is held by a live holder.
pub fn is_held(status_path: &Path) -> Option<Holder> {
    let path = claim_path(status_path);
    let holder = holder(status_path)?;
    let heartbeat = std::fs::metadata(&path).and_then(|m| m.modified()).ok();
    (!holder.is_gone(heartbeat, stale_after())).then_some(holder)
}

/// The outcome of [`Claims::try_claim`].
#[derive(Debug)]
pub enum Attempt {
    /// This runner holds the job now; the previous holder, if it had died, is named.
    Taken { took_over_from: Option<Holder> },
    /// A live runner holds it.
    Held(Holder),
}

/// The claims this runner holds, refreshed by a heartbeat thread while they are held.
#[derive(Clone)]
pub struct Claims {
    me: Holder,
    held: Arc<Mutex<Vec<PathBuf>>>,
}

static UNIQUE: AtomicU64 = AtomicU64::new(0);

impl Claims {
    /// Claims on behalf of this process; starts the heartbeat, which ends with the process.
    pub fn new() -> Self {
        let claims = Self { me: Holder::this_process(), held: Arc::new(Mutex::new(Vec::new())) };
        let held = Arc::downgrade(&claims.held);
        std::thread::spawn(move || {
            while let Some(held) = held.upgrade() {
                let paths = held.lock().unwrap_or_else(std::sync::PoisonError::into_inner).clone();
                drop(held);
                for path in paths {
                    let _ = std::fs::File::options()
                        .append(true)
                        .open(&path)
                        .and_then(|f| f.set_modified(SystemTime::now()));
                }
                std::thread::sleep(HEARTBEAT);
            }
        });
        claims
    }

    pub fn me(&self) -> &Holder {
        &self.me
    }

    /// Tries to claim the job whose status is `status_path`, taking over a stale claim.
    pub fn try_claim(&self, status_path: &Path) -> std::io::Result<Attempt> {
        let path = claim_path(status_path);
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir)?;
        let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        let unique = || format!("{}-{}-{}", self.me.host, self.me.pid, UNIQUE.fetch_add(1, Ordering::Relaxed));
        let mut took_over_from = None;
        // Twice at most: once, and once more after taking a stale claim aside.
        for _ in 0..2 {
            let me = Holder { since_unix_s: unix_seconds(SystemTime::now()), ..self.me.clone() };
            let private = dir.join(format!(".{name}.{}", unique()));
            {
                let mut file = std::fs::File::create(&private)?;
                file.write_all(serde_json::to_string_pretty(&me).expect("serializes").as_bytes())?;
                file.sync_all()?;
            }
            let linked = std::fs::hard_link(&private, &path);
            let _ = std::fs::remove_file(&private);
            match linked {
                Ok(()) => {
                    self.held.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push(path);
                    return Ok(Attempt::Taken { took_over_from });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(e),
            }
            let heartbeat = std::fs::metadata(&path).and_then(|m| m.modified()).ok();
            let Some(current) = holder(status_path) else {
                // Released (or unreadable: a claim is written before it is linked, so not
                // half-written) since the link failed: try again.
                if path.exists() {
                    return Ok(Attempt::Held(Holder::unknown()));
                }
                continue;
            };
            if !current.is_gone(heartbeat, stale_after()) {
                return Ok(Attempt::Held(current));
            }
            let aside = dir.join(format!(".{name}.stale-{}", unique()));
            match std::fs::rename(&path, &aside) {
                Ok(()) => {
                    let _ = std::fs::remove_file(&aside);
                    took_over_from = Some(current);
                }
                // Another runner took it aside first; it claims it now.
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(e),
            }
        }
        Ok(Attempt::Held(holder(status_path).unwrap_or_else(Holder::unknown)))
    }

    /// Releases a claim this runner holds.
    pub fn release(&self, status_path: &Path) {
        let path = claim_path(status_path);
        let mut held = self.held.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(i) = held.iter().position(|p| *p == path) {
            held.swap_remove(i);
            // Only our own claim: one taken over from us (after a long stall) is someone else's.
            if holder(status_path).is_some_and(|h| h.host == self.me.host && h.pid == self.me.pid) {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
}

impl Default for Claims {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xnav-claims-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn times_are_written_in_utc() {
        assert_eq!(utc_time(0.0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_time(1_797_364_913.0), "2026-12-15T20:01:53Z");
        assert_eq!(utc_time(951_782_400.0), "2000-02-29T00:00:00Z");
    }

    #[test]
    fn one_claim_at_a_time_and_released_claims_can_be_taken_again() {
        let dir = scratch("once");
        let status = dir.join("job.json");
        let claims = Claims::new();
        assert!(matches!(claims.try_claim(&status).unwrap(), Attempt::Taken { took_over_from: None }));
        let holder = holder(&status).unwrap();
        assert_eq!((holder.host.as_str(), holder.pid), (host_name(), std::process::id()));
        // A live holder (this process) keeps it, also against another runner of this process.
        assert!(matches!(Claims::new().try_claim(&status).unwrap(), Attempt::Held(h) if h.pid == std::process::id()));
        claims.release(&status);
        assert!(!claim_path(&status).exists());
        assert!(matches!(claims.try_claim(&status).unwrap(), Attempt::Taken { .. }));
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_dead_holder_s_claim_is_taken_over() {
        let dir = scratch("dead");
        let status = dir.join("job.json");
        // A process that has exited and been reaped.
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        child.wait().unwrap();
        let dead = Holder { host: host_name().to_string(), pid, process_start_ticks: 1, since_unix_s: 0.0 };
        std::fs::write(claim_path(&status), serde_json::to_string(&dead).unwrap()).unwrap();
        assert!(is_held(&status).is_none());
        match Claims::new().try_claim(&status).unwrap() {
            Attempt::Taken { took_over_from: Some(h) } => assert_eq!(h.pid, pid),
            other => panic!("expected a takeover, got {other:?}"),
        }
        assert_eq!(holder(&status).unwrap().pid, std::process::id());
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn another_host_s_claim_is_stale_only_when_its_heartbeat_stops() {
        let dir = scratch("remote");
        let status = dir.join("job.json");
        let remote = Holder { host: "elsewhere-node-17".into(), pid: 1, process_start_ticks: 0, since_unix_s: 0.0 };
        std::fs::write(claim_path(&status), serde_json::to_string(&remote).unwrap()).unwrap();
        assert!(is_held(&status).is_some(), "a fresh heartbeat");
        assert!(matches!(Claims::new().try_claim(&status).unwrap(), Attempt::Held(_)));
        let old = SystemTime::now() - stale_after() - Duration::from_secs(5);
        std::fs::File::options().append(true).open(claim_path(&status)).unwrap().set_modified(old).unwrap();
        assert!(is_held(&status).is_none());
        assert!(matches!(Claims::new().try_claim(&status).unwrap(), Attempt::Taken { took_over_from: Some(_) }));
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn racing_threads_get_one_claim_between_them() {
        let dir = scratch("race");
        let status = dir.join("job.json");
        let taken = AtomicU64::new(0);
        std::thread::scope(|s| {
            for _ in 0..8 {
                s.spawn(|| {
                    if matches!(Claims::new().try_claim(&status).unwrap(), Attempt::Taken { .. }) {
                        taken.fetch_add(1, Ordering::Relaxed);
                    }
                });
            }
        });
        assert_eq!(taken.load(Ordering::Relaxed), 1);
        let leftovers: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(leftovers.len(), 1, "only the claim remains: {leftovers:?}");
        let _ = std::fs::remove_dir_all(dir);
    }
}
