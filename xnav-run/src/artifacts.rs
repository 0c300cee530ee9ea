//! What a finished job wrote. Its `job.json` records the size and a content hash of every file
//! it wrote, and the digest of the outputs it read from each job it depends on; the runner checks
//! both before reusing the job, and `xnav-bench verify` checks a whole results tree.
//!
//! The hash is FNV-1a (`xnav_core::fsutil`): it catches truncation, bit rot and edits, not
//! tampering.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use xnav_core::fsutil::{Fnv1a, file_digest, write_atomic};

use crate::error::RunError;

/// One file a job wrote, relative to the folder of its `job.json`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct ArtifactRecord {
    pub path: String,
    pub bytes: u64,
    pub hash: String,
}

/// A job's `job.json` (an evaluation's is `trials/<method>/<robot>.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct JobStatus {
    pub key: String,
    pub finished: bool,
    pub seconds: f64,
    /// Every file the finished job wrote. Empty in records written before artifacts were
    /// recorded: such a job is reused as it is and its files are recorded then.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub artifacts: Vec<ArtifactRecord>,
    /// For each job this one depends on (by id), the digest of that job's outputs when this one
    /// ran: a dependency rerun into different bytes makes this job run again.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub inputs: BTreeMap<String, String>,
    /// The runner that ran it, `host:pid` (absent in records written before runners shared a
    /// folder).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub runner: Option<String>,
    /// Why the job failed, when its last attempt did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl JobStatus {
    pub fn started(key: &str) -> Self {
        Self {
            key: key.to_string(),
            finished: false,
            seconds: 0.0,
            artifacts: Vec::new(),
            inputs: BTreeMap::new(),
            runner: None,
            error: None,
        }
    }
}

pub(crate) fn read_status(path: &Path) -> Option<JobStatus> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

pub(crate) fn write_status(path: &Path, status: &JobStatus) -> Result<(), RunError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|error| RunError::Io { path: dir.to_path_buf(), error })?;
    }
    write_atomic(path, serde_json::to_string_pretty(status).expect("serializes").as_bytes())
        .map_err(|error| RunError::Io { path: path.to_path_buf(), error })
}

/// Records `files` (paths relative to `dir`).
pub(crate) fn record(dir: &Path, files: &[String]) -> Result<Vec<ArtifactRecord>, RunError> {
    files
        .iter()
        .map(|rel| {
            let path = dir.join(rel);
            let (bytes, hash) = file_digest(&path).map_err(|error| RunError::Io { path: path.clone(), error })?;
            Ok(ArtifactRecord { path: rel.clone(), bytes, hash })
        })
        .collect()
}

/// The files under `dir`, relative to it and sorted, leaving out the job's own status, resumable
/// checkpoints and the temporary files of writes in progress.
pub(crate) fn files_under(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for entry in entries.flatten() {
            let path = entry.path();
            let name = entry.file_name().to_string_lossy().to_string();
            if name.starts_with('.')
                || name == "checkpoints"
                || (dir == root && name == "job.json")
                || crate::claims::is_claim_file(&name)
            {
                continue;
            }
            if path.is_dir() {
                walk(root, &path, out);
            } else if let Ok(rel) = path.strip_prefix(root) {
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Why a recorded file no longer is what the job wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Problem {
    Missing,
    Truncated { bytes: u64, recorded: u64 },
    Resized { bytes: u64, recorded: u64 },
    Changed,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Problem::Missing => write!(f, "is missing"),
            Problem::Truncated { bytes, recorded } => write!(f, "is truncated ({bytes} of its {recorded} bytes)"),
            Problem::Resized { bytes, recorded } => write!(f, "has {bytes} bytes, {recorded} when it was written"),
            Problem::Changed => write!(f, "changed since it was written"),
        }
    }
}

/// The recorded files of `records` that are not as recorded, checked in order.
pub(crate) fn check(dir: &Path, records: &[ArtifactRecord]) -> Vec<(String, Problem)> {
    let mut problems = Vec::new();
    for r in records {
        let path = dir.join(&r.path);
        let problem = match std::fs::metadata(&path) {
            Err(_) => Some(Problem::Missing),
            Ok(m) if m.len() < r.bytes => Some(Problem::Truncated { bytes: m.len(), recorded: r.bytes }),
            Ok(m) if m.len() != r.bytes => Some(Problem::Resized { bytes: m.len(), recorded: r.bytes }),
            Ok(_) => match file_digest(&path) {
                Ok((_, hash)) if hash == r.hash => None,
                Ok(_) => Some(Problem::Changed),
                Err(_) => Some(Problem::Missing),
            },
        };
        if let Some(p) = problem {
            problems.push((r.path.clone(), p));
        }
    }
    problems
}

/// The digest of the recorded files that other jobs read (`consumed`): what a dependent job
/// compares with the one it ran on.
pub(crate) fn outputs_digest(records: &[ArtifactRecord], consumed: &[String]) -> String {
    let mut hash = Fnv1a::new();
    for r in records.iter().filter(|r| consumed.contains(&r.path)) {
        hash.update(r.path.as_bytes());
        hash.update(b"\0");
        hash.update(r.hash.as_bytes());
        hash.update(b"\n");
    }
    hash.hex()
}

/// Recorded files a clone of the repository does not hold by design: the demonstration dataset
/// is tens of megabytes and is not committed (`.gitignore`, `results/demos/*/*.parquet`), only its
/// metadata. `run` rebuilds it deterministically, and the input digests its dependants recorded
/// check the rebuilt bytes, so its absence is not damage.
pub const NOT_COMMITTED: &[&str] = &[xnav_data::demos::DATASET_FILE];

/// Whether a recorded `file` (relative to its job's folder) is one a clone lacks by design: the
/// demonstrations' dataset, or an on-policy round's episodes (`round_<k>/episodes.parquet`, as
/// large, and read only while the rounds themselves run).
pub fn absent_by_design(file: &str) -> bool {
    NOT_COMMITTED.contains(&file)
        || file.strip_prefix("round_").and_then(|rest| rest.split_once('/')).is_some_and(|(k, name)| {
            !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()) && name == "episodes.parquet"
        })
}

/// One status file's check, for `verify`.
#[derive(Debug, Clone, Serialize)]
pub struct VerifiedJob {
    /// The job's `job.json`.
    pub status: PathBuf,
    /// The key the status holds.
    pub key: String,
    /// Whether the job finished.
    pub finished: bool,
    /// How many files the status records.
    pub files: usize,
    /// No file was recorded: written before artifacts were, or not finished.
    pub unrecorded: bool,
    /// Recorded files that are absent and are not committed by design ([`NOT_COMMITTED`]): not
    /// problems; `run` rebuilds them.
    pub not_committed: Vec<PathBuf>,
    /// Each recorded file that is not as written.
    pub problems: Vec<VerifiedProblem>,
}

/// One recorded file that is not as its job wrote it.
#[derive(Debug, Clone, Serialize)]
pub struct VerifiedProblem {
    /// The file, under the job's folder.
    pub file: PathBuf,
    /// Missing, or changed in size or content since the job wrote it.
    pub problem: String,
}

/// Every job status under `root` (each `job.json`, and each evaluation's `trials/<method>/<robot>.json`)
/// checked against the files it recorded, in path order.
pub(crate) fn verify_tree(root: &Path) -> Result<Vec<VerifiedJob>, RunError> {
    if !root.is_dir() {
        return Err(RunError::Usage(format!(
            "{}: not a folder (verify takes a results folder, e.g. results/ or results/table3/cpu/)",
            root.display()
        )));
    }
    fn statuses(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        let mut entries: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
        entries.sort();
        for path in entries {
            let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
            if name.starts_with('.') || name == "checkpoints" {
                continue;
            }
            if path.is_dir() {
                statuses(&path, out);
            } else if name == "job.json"
                || (path.extension().is_some_and(|e| e == "json")
                    && path.parent().and_then(Path::parent).and_then(Path::file_name).is_some_and(|n| n == "trials"))
            {
                out.push(path);
            }
        }
    }
    let mut paths = Vec::new();
    statuses(root, &mut paths);
    let mut jobs = Vec::new();
    for path in paths {
        let Some(status) = read_status(&path) else {
            jobs.push(VerifiedJob {
                status: path.clone(),
                key: String::new(),
                finished: false,
                files: 0,
                unrecorded: true,
                not_committed: Vec::new(),
                problems: vec![VerifiedProblem { file: path, problem: "is not a readable job status".into() }],
            });
            continue;
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        let (absent, problems): (Vec<_>, Vec<_>) = check(dir, &status.artifacts)
            .into_iter()
            .partition(|(file, p)| *p == Problem::Missing && absent_by_design(file));
        let not_committed = absent.into_iter().map(|(file, _)| dir.join(file)).collect();
        let problems = problems
            .into_iter()
            .map(|(file, p)| VerifiedProblem { file: dir.join(file), problem: p.to_string() })
            .collect();
        jobs.push(VerifiedJob {
            status: path.clone(),
            key: status.key.clone(),
            finished: status.finished,
            files: status.artifacts.len(),
            unrecorded: status.artifacts.is_empty(),
            not_committed,
            problems,
        });
    }
    Ok(jobs)
}

/// What [`verify`] found under a results folder.
#[derive(Debug, Serialize)]
pub struct VerifyReport {
    /// The folder checked.
    pub results: PathBuf,
    /// Job statuses found.
    pub jobs: usize,
    /// Statuses that record no files (unfinished, or written before files were recorded).
    pub jobs_unrecorded: usize,
    /// Recorded files checked, over every status.
    pub files_checked: usize,
    /// Files that are not as written.
    pub problems: usize,
    /// Recorded files absent by design (not committed, rebuilt by `run`): not problems.
    pub files_not_committed: usize,
    /// No problems.
    pub ok: bool,
    /// Each status and what was found.
    pub checked: Vec<VerifiedJob>,
}

/// Every job status under `results`, its recorded files checked against their digests.
pub fn verify(results: &Path) -> Result<VerifyReport, RunError> {
    let jobs = verify_tree(results)?;
    let problems: usize = jobs.iter().map(|j| j.problems.len()).sum();
    Ok(VerifyReport {
        results: results.to_path_buf(),
        jobs: jobs.len(),
        jobs_unrecorded: jobs.iter().filter(|j| j.unrecorded).count(),
        files_checked: jobs.iter().map(|j| j.files).sum(),
        problems,
        files_not_committed: jobs.iter().map(|j| j.not_committed.len()).sum(),
        ok: problems == 0,
        checked: jobs,
    })
}

/// Whether `checkpoints/latest.json` names a checkpoint folder that is there. A clone has the
/// pointer of a committed policy without the git-ignored folder it names: nothing to resume.
pub(crate) fn has_checkpoint_to_resume(checkpoints: &Path) -> bool {
    xnav_learn::ppo::checkpoint::pointed_checkpoint(checkpoints).is_some_and(|folder| checkpoints.join(folder).is_dir())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_dataset_and_round_episodes_are_absent_by_design() {
        assert!(absent_by_design("demonstrations.parquet"));
        assert!(absent_by_design("round_1/episodes.parquet"));
        assert!(absent_by_design("round_12/episodes.parquet"));
        for kept in
            ["round_1/episodes.json", "round_1/policy/model.bpk", "round_x/episodes.parquet", "policy/model.bpk"]
        {
            assert!(!absent_by_design(kept), "{kept}");
        }
    }

    #[test]
    fn a_truncated_flipped_or_removed_file_is_named_and_an_intact_one_is_not() {
        let dir = std::env::temp_dir().join(format!("xnav-artifacts-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("policy/checkpoints")).unwrap();
        for (name, text) in [
            ("policy/model.bpk", "0123456789"),
            ("policy/policy.json", "{}"),
            ("metrics.csv", "a,b\n"),
            ("job.json", "{}"),
            ("policy/checkpoints/x", "y"),
        ] {
            std::fs::write(dir.join(name), text).unwrap();
        }
        let files = files_under(&dir);
        // The status itself and checkpoints are not artifacts.
        assert_eq!(files, ["metrics.csv", "policy/model.bpk", "policy/policy.json"]);
        let records = record(&dir, &files).unwrap();
        assert!(check(&dir, &records).is_empty());
        let consumed = ["policy/model.bpk".to_string(), "policy/policy.json".to_string()];
        let digest = outputs_digest(&records, &consumed);

        std::fs::write(dir.join("policy/model.bpk"), "01234").unwrap();
        assert_eq!(
            check(&dir, &records),
            [("policy/model.bpk".to_string(), Problem::Truncated { bytes: 5, recorded: 10 })]
        );
        std::fs::write(dir.join("policy/model.bpk"), "0123456788").unwrap();
        assert_eq!(check(&dir, &records), [("policy/model.bpk".to_string(), Problem::Changed)]);
        assert_ne!(outputs_digest(&record(&dir, &files).unwrap(), &consumed), digest);
        std::fs::write(dir.join("policy/model.bpk"), "0123456789").unwrap();
        // What no other job reads does not move the digest.
        std::fs::write(dir.join("metrics.csv"), "a,c\n").unwrap();
        assert_eq!(outputs_digest(&record(&dir, &files).unwrap(), &consumed), digest);
        std::fs::remove_file(dir.join("policy/policy.json")).unwrap();
        assert_eq!(
            check(&dir, &records).iter().map(|(f, p)| (f.as_str(), p.to_string())).collect::<Vec<_>>(),
            [
                ("metrics.csv", "changed since it was written".to_string()),
                ("policy/policy.json", "is missing".to_string())
            ]
        );
        std::fs::remove_dir_all(dir).unwrap();
    }
}
