//! What the runner does with each job: reuse it (its `job.json` holds its key and its files
//! are as written), resume it (its key, unfinished, with a checkpoint), or run it afresh; and
//! what it records once a job has finished.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;

use xnav_core::config::ResolvedExperiment;
use xnav_data::demos::DATASET_FILE;

use crate::artifacts::{JobStatus, check, files_under, outputs_digest, read_status, record, write_status};
use crate::error::RunError;
use crate::jobs::{Decision, Job, JobKind, trains};
use crate::plan::{file_stem, plan, same_but_rounds};
use crate::students::ON_POLICY_FOLDER;

/// The resolved experiment a finished artifact of `job` was made under, if the artifact is there
/// and says (artifacts of the standalone `train expert`, `collect` and `train policy` commands).
fn artifact_config(job: &Job) -> Option<ResolvedExperiment> {
    let dir = job.status_path.parent()?;
    let text = match &job.kind {
        JobKind::Locomotion(_) | JobKind::Expert(_) | JobKind::Policy(_)
            if dir.join("policy").join("policy.json").is_file() =>
        {
            std::fs::read_to_string(dir.join("resolved.ron")).ok()?
        }
        JobKind::Demonstrations if dir.join(DATASET_FILE).is_file() => {
            let meta: Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("demonstrations.json")).ok()?).ok()?;
            meta.get("resolved_config")?.as_str()?.to_string()
        }
        _ => return None,
    };
    xnav_core::config::ron_options().from_str(&text).ok()
}

/// Marks an artifact made outside the runner as this job's finished output when the config it
/// was made under gives the job the same key.
pub(crate) fn adopt(results: &Path, profile: &str, job: &Job) -> bool {
    if read_status(&job.status_path).is_some() {
        return false;
    }
    let Some(theirs) = artifact_config(job) else { return false };
    // A locomotion policy's key follows from its own section alone; a plan of the config it was
    // trained under need not hold its job (nothing there may have walked on it).
    let same = match job.kind {
        JobKind::Locomotion(group) => crate::plan::locomotion_key(&theirs, group).as_deref() == Some(job.key.as_str()),
        _ => {
            let Ok(their_plan) = plan(&theirs, results, profile) else { return false };
            their_plan.jobs.iter().any(|j| j.id == job.id && j.key == job.key)
        }
    };
    same && write_status(&job.status_path, &JobStatus { finished: true, ..JobStatus::started(&job.key) }).is_ok()
}

/// An expert trained before its own config could be read back is adopted through the
/// demonstrations collected from it: they record the hash of the expert's policy files, and
/// the config they were collected under gives the expert the same key.
pub(crate) fn adopt_expert_through_demonstrations(results: &Path, profile: &str, job: &Job, demos: &Job) -> bool {
    let JobKind::Expert(group) = job.kind else { return false };
    if read_status(&job.status_path).is_some() {
        return false;
    }
    let Some(dir) = demos.status_path.parent() else { return false };
    let Ok(text) = std::fs::read_to_string(dir.join("demonstrations.json")) else { return false };
    let Ok(meta) = serde_json::from_str::<xnav_data::demos::DatasetMeta>(&text) else { return false };
    let Ok(theirs) = xnav_core::config::ron_options().from_str::<ResolvedExperiment>(&meta.resolved_config) else {
        return false;
    };
    let Ok(their_plan) = plan(&theirs, results, profile) else { return false };
    if !their_plan.jobs.iter().any(|j| j.id == job.id && j.key == job.key) {
        return false;
    }
    let policy = job.status_path.with_file_name("policy");
    let Ok(hash) = xnav_core::fsutil::content_hash(&[&policy.join("policy.json"), &policy.join("model.bpk")]) else {
        return false;
    };
    let recorded = meta.experts.iter().any(|e| e.expert_id == group.snake_name() && e.checkpoint_hash == hash);
    recorded && write_status(&job.status_path, &JobStatus { finished: true, ..JobStatus::started(&job.key) }).is_ok()
}

/// The files `job` writes, relative to the folder of its status file.
fn job_files(job: &Job) -> Vec<String> {
    let dir = job.status_path.parent().unwrap_or(Path::new("."));
    match &job.kind {
        // A policy's on-policy rounds are their own job's files.
        JobKind::Policy(_) => {
            files_under(dir).into_iter().filter(|f| !f.starts_with(&format!("{ON_POLICY_FOLDER}/"))).collect()
        }
        JobKind::Locomotion(_) | JobKind::Expert(_) | JobKind::OnPolicy(_) | JobKind::Demonstrations => {
            files_under(dir)
        }
        JobKind::Evaluate { method, robot } => [
            format!("{}.parquet", file_stem(robot)),
            format!("../../trajectories/{}_{}.png", file_stem(method), file_stem(robot)),
            format!("../../trajectories/{}_{}_failures.png", file_stem(method), file_stem(robot)),
        ]
        .into_iter()
        .filter(|f| dir.join(f).is_file())
        .collect(),
        // `report --paper` adds its comparison later; it is not the run's.
        JobKind::Report => files_under(dir).into_iter().filter(|f| !f.ends_with("_vs_paper.md")).collect(),
    }
}

/// The files of `job` that other jobs read.
fn consumed_outputs(job: &Job) -> Vec<String> {
    match &job.kind {
        JobKind::Locomotion(_) | JobKind::Expert(_) | JobKind::Policy(_) | JobKind::OnPolicy(_) => {
            vec!["policy/model.bpk".into(), "policy/policy.json".into()]
        }
        JobKind::Demonstrations => vec![DATASET_FILE.into()],
        JobKind::Evaluate { robot, .. } => vec![format!("{}.parquet", file_stem(robot))],
        JobKind::Report => Vec::new(),
    }
}

/// What to do with `job`, and why it runs again when it had finished.
pub fn decide(job: &Job) -> (Decision, Option<String>) {
    // On-policy rounds resume from their first round's episodes on.
    let resumable = trains(job)
        && (crate::artifacts::has_checkpoint_to_resume(&job.status_path.with_file_name("checkpoints"))
            || (matches!(job.kind, JobKind::OnPolicy(_))
                && job.status_path.with_file_name("round_1").join("episodes.parquet").is_file()));
    match read_status(&job.status_path) {
        Some(s) if s.key == job.key && s.finished => {
            let dir = job.status_path.parent().unwrap_or(Path::new("."));
            // A status written before files were recorded is trusted once, but not for an
            // output it cannot have: a fresh clone lacks the git-ignored datasets.
            let missing = if s.artifacts.is_empty() {
                consumed_outputs(job).into_iter().find(|file| !dir.join(file).is_file())
            } else {
                None
            };
            if let Some(file) = missing {
                return (Decision::Run, Some(format!("{}: {file} is missing; rerunning", job.id)));
            }
            // An on-policy round's episodes are not committed, and only the rounds read them.
            let problems: Vec<_> = check(dir, &s.artifacts)
                .into_iter()
                .filter(|(file, problem)| {
                    !(matches!(job.kind, JobKind::OnPolicy(_))
                        && *problem == crate::artifacts::Problem::Missing
                        && crate::artifacts::absent_by_design(file))
                })
                .collect();
            match problems.first() {
                None => (Decision::Reuse, None),
                // A finished job reruns from the start: resuming would keep whatever of its
                // output the last checkpoint does not rewrite.
                Some((file, problem)) => (Decision::Run, Some(format!("{}: {file} {problem}; rerunning", job.id))),
            }
        }
        // Only training keeps checkpoints to resume from (once its first is written); an
        // evaluation or report reruns.
        Some(s) if s.key == job.key && resumable => (Decision::Resume, None),
        // More (or fewer) on-policy rounds than a run had: the rounds it did are kept.
        Some(s) if matches!(job.kind, JobKind::OnPolicy(_)) && resumable && same_but_rounds(&s.key, &job.key) => {
            (Decision::Resume, Some(format!("{}: continues from the rounds done under {}", job.id, s.key)))
        }
        _ => (Decision::Run, None),
    }
}

/// Before a job of unchanged settings runs again from the start: its checkpoints would make
/// the trainer refuse to start over.
pub(crate) fn clear_for_rerun(job: &Job) -> Result<(), RunError> {
    let checkpoints = job.status_path.with_file_name("checkpoints");
    if trains(job) && read_status(&job.status_path).is_some_and(|s| s.key == job.key) && checkpoints.exists() {
        std::fs::remove_dir_all(&checkpoints).map_err(|error| RunError::Io { path: checkpoints, error })?;
    }
    Ok(())
}

/// Files of at most this size are kept while a finished job reruns (its metadata, pictures and
/// networks; not a dataset).
const KEPT_FILE_BYTES: u64 = 8 << 20;

/// What a finished shared job (an expert, the demonstrations, a policy) had written before it
/// reran under the same key, typically because a file not committed by design is missing here.
pub(crate) struct Kept {
    status_bytes: Vec<u8>,
    status: JobStatus,
    files: Vec<(std::path::PathBuf, Vec<u8>)>,
}

/// The small files and `job.json` of `job`'s finished run under its current key, before it runs
/// again; `None` for an evaluation, the report, or a job with no such run.
pub(crate) fn keep_before_rerun(job: &Job) -> Option<Kept> {
    if !matches!(
        job.kind,
        JobKind::Locomotion(_)
            | JobKind::Expert(_)
            | JobKind::Demonstrations
            | JobKind::Policy(_)
            | JobKind::OnPolicy(_)
    ) {
        return None;
    }
    let status_bytes = std::fs::read(&job.status_path).ok()?;
    let status: JobStatus = serde_json::from_slice(&status_bytes).ok()?;
    if !(status.finished && status.key == job.key) || status.artifacts.is_empty() {
        return None;
    }
    let dir = job.status_path.parent()?;
    // Only files as they were recorded: a damaged one must not come back.
    let files = status
        .artifacts
        .iter()
        .filter(|a| a.bytes <= KEPT_FILE_BYTES && check(dir, std::slice::from_ref(a)).is_empty())
        .filter_map(|a| std::fs::read(dir.join(&a.path)).ok().map(|bytes| (dir.join(&a.path), bytes)))
        .collect();
    Some(Kept { status_bytes, status, files })
}

/// After `job` reran: when the outputs other jobs read are byte for byte those of the kept run,
/// the kept files and `job.json` are written back, so that a rerun that reproduces a committed
/// job leaves its files as they were (the command and times of this run included). Returns
/// whether it did.
pub(crate) fn restore_if_reproduced(job: &Job, kept: &Kept) -> Result<bool, RunError> {
    let Some(now) = read_status(&job.status_path) else { return Ok(false) };
    let consumed = consumed_outputs(job);
    let same = |path: &String| {
        let find = |s: &JobStatus| s.artifacts.iter().find(|a| &a.path == path).map(|a| (a.bytes, a.hash.clone()));
        find(&now).is_some_and(|n| find(&kept.status) == Some(n))
    };
    if consumed.is_empty() || !consumed.iter().all(same) {
        return Ok(false);
    }
    for (path, bytes) in &kept.files {
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|error| RunError::Io { path: parent.to_path_buf(), error })?;
        }
        xnav_core::fsutil::write_atomic(path, bytes).map_err(|error| RunError::Io { path: path.clone(), error })?;
    }
    xnav_core::fsutil::write_atomic(&job.status_path, &kept.status_bytes)
        .map_err(|error| RunError::Io { path: job.status_path.clone(), error })?;
    Ok(true)
}

/// The status of finished `job`, its files recorded, and the digest of the outputs others read.
pub(crate) fn finish(
    job: &Job,
    seconds: f64,
    inputs: BTreeMap<String, String>,
    runner: Option<String>,
) -> Result<String, RunError> {
    let dir = job.status_path.parent().unwrap_or(Path::new("."));
    let artifacts = record(dir, &job_files(job))?;
    let digest = outputs_digest(&artifacts, &consumed_outputs(job));
    write_status(
        &job.status_path,
        &JobStatus { key: job.key.clone(), finished: true, seconds, artifacts, inputs, runner, error: None },
    )?;
    Ok(digest)
}

/// The digest of a reused job's outputs; a status written before files were recorded gets them
/// (and its inputs) recorded now.
pub(crate) fn reuse(job: &Job, inputs: &BTreeMap<String, String>) -> Result<String, RunError> {
    let status = read_status(&job.status_path)
        .ok_or_else(|| RunError::RunFile { path: job.status_path.clone(), message: "unreadable".into() })?;
    if status.artifacts.is_empty() {
        return finish(job, status.seconds, inputs.clone(), status.runner);
    }
    Ok(outputs_digest(&status.artifacts, &consumed_outputs(job)))
}

/// The first dependency whose outputs are not those `job` ran on.
pub(crate) fn changed_input(job: &Job, inputs: &BTreeMap<String, String>) -> Option<String> {
    let status = read_status(&job.status_path)?;
    inputs
        .iter()
        .find(|(id, digest)| status.inputs.get(*id).is_some_and(|then| then != *digest))
        .map(|(id, _)| id.clone())
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    fn demonstrations_job(dir: &Path) -> Job {
        Job {
            id: "demonstrations".into(),
            kind: JobKind::Demonstrations,
            key: "k".into(),
            deps: Vec::new(),
            status_path: dir.join("job.json"),
        }
    }

    #[test]
    fn a_finished_status_without_recorded_files_is_not_reused_when_its_output_is_missing() {
        let dir = std::env::temp_dir().join(format!("xnav-decide-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let job = demonstrations_job(&dir);
        std::fs::write(&job.status_path, r#"{"key": "k", "finished": true, "seconds": 0.0}"#).unwrap();
        let (decision, why) = decide(&job);
        assert_eq!(decision, Decision::Run);
        assert_eq!(why.as_deref(), Some("demonstrations: demonstrations.parquet is missing; rerunning"));
        std::fs::write(dir.join("demonstrations.parquet"), b"rows").unwrap();
        assert_eq!(decide(&job), (Decision::Reuse, None));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
