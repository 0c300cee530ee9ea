//! `run --executor slurm`: the job graph submitted to Slurm. Each job that is not already done
//! becomes one batch job running `xnav-bench run-job RUN_DIR JOB` — the local runner's code
//! path, claims and all — chained to its dependencies with `--dependency=afterok`; the
//! evaluation cells go in as one job array. Scripts and logs are in `RUN_DIR/slurm/`, and
//! `slurm/submitted.json` maps each job to its Slurm id.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::json;

use xnav_core::config::ResolvedExperiment;
use xnav_core::config::experiment::Cluster;
use xnav_core::fsutil::write_atomic;

use crate::error::RunError;
use crate::jobs::{Decision, INVOCATION, Invocation, Job, JobKind, trains};

/// Everything a submission needs.
pub(crate) struct Submission<'a> {
    pub resolved: &'a ResolvedExperiment,
    pub jobs: &'a [Job],
    pub decisions: &'a [Decision],
    pub run_dir: &'a Path,
    pub invocation: &'a Invocation,
    /// Resources asked for by the caller, over the profile's.
    pub cluster: &'a Cluster,
}

/// The flags over the profile's `cluster` section.
fn resources(flags: &Cluster, profile: Option<&Cluster>) -> Cluster {
    let p = profile.cloned().unwrap_or_default();
    Cluster {
        partition: flags.partition.clone().or(p.partition),
        training_partition: flags.training_partition.clone().or(p.training_partition),
        account: flags.account.clone().or(p.account),
        gpus_per_training: flags.gpus_per_training.or(p.gpus_per_training),
        cpus_per_job: flags.cpus_per_job.or(p.cpus_per_job),
        training_time: flags.training_time.clone().or(p.training_time),
        job_time: flags.job_time.clone().or(p.job_time),
    }
}

/// One batch job: a single job of the graph, or the array of evaluation cells.
struct Batch {
    name: String,
    /// The graph's jobs it runs (one, or the array's cells in task order).
    members: Vec<usize>,
    trains: bool,
    /// A job array (the evaluation cells), one task per member.
    array: bool,
}

fn file_name(id: &str) -> String {
    id.replace('/', "_")
}

fn shell_quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "/._-:=+,@".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The batch script of `batch`, whose dependencies are `after` (Slurm ids, or job names in a
/// dry run).
fn script(s: &Submission, r: &Cluster, batch: &Batch, after: &[String], exe: &Path) -> String {
    let logs = s.run_dir.join("slurm").join("logs");
    let array = batch.array;
    let mut lines =
        vec!["#!/bin/bash".to_string(), format!("#SBATCH --job-name=xnav-{}-{}", s.resolved.experiment, batch.name)];
    let output = if array {
        logs.join(format!("{}-%A_%a.out", batch.name))
    } else {
        logs.join(format!("{}-%j.out", batch.name))
    };
    lines.push(format!("#SBATCH --output={}", output.display()));
    let cpus = r.cpus_per_job.unwrap_or(1);
    lines.push(format!("#SBATCH --cpus-per-task={cpus}"));
    let partition =
        if batch.trains { r.training_partition.as_ref().or(r.partition.as_ref()) } else { r.partition.as_ref() };
    if let Some(p) = partition {
        lines.push(format!("#SBATCH --partition={p}"));
    }
    if let Some(a) = &r.account {
        lines.push(format!("#SBATCH --account={a}"));
    }
    let time = if batch.trains { r.training_time.as_ref().or(r.job_time.as_ref()) } else { r.job_time.as_ref() };
    if let Some(t) = time {
        lines.push(format!("#SBATCH --time={t}"));
    }
    if batch.trains
        && let Some(g) = r.gpus_per_training.filter(|&g| g > 0)
    {
        lines.push(format!("#SBATCH --gres=gpu:{g}"));
    }
    if array {
        lines.push(format!("#SBATCH --array=0-{}", batch.members.len() - 1));
    }
    if !after.is_empty() {
        lines.push(format!("#SBATCH --dependency=afterok:{}", after.join(":")));
        // A failed dependency cancels this job instead of leaving it pending for ever.
        lines.push("#SBATCH --kill-on-invalid-dep=yes".into());
    }
    lines.push("set -euo pipefail".into());
    let run_job = format!(
        "{} --root {} run-job {}",
        shell_quote(&exe.to_string_lossy()),
        shell_quote(&s.invocation.project_root.to_string_lossy()),
        shell_quote(&s.run_dir.to_string_lossy())
    );
    if array {
        lines.push(format!(
            "jobs=({})",
            batch.members.iter().map(|&i| shell_quote(&s.jobs[i].id)).collect::<Vec<_>>().join(" ")
        ));
        lines.push(format!("exec {run_job} \"${{jobs[$SLURM_ARRAY_TASK_ID]}}\" --threads {cpus}"));
    } else {
        lines.push(format!("exec {run_job} {} --threads {cpus}", shell_quote(&s.jobs[batch.members[0]].id)));
    }
    lines.join("\n") + "\n"
}

/// Submits the jobs of `s` that are not done; with `dry_run`, returns the batch scripts it
/// would submit (each with the path it would have) and submits nothing.
pub(crate) fn submit(s: &Submission, dry_run: bool) -> Result<Vec<(PathBuf, String)>, RunError> {
    let r = resources(s.cluster, s.resolved.cluster.as_ref());
    // The batch jobs, in the graph's order (dependencies first): every job to do on its own,
    // but the evaluations, which share one array placed where the first of them is.
    let mut batches: Vec<Batch> = Vec::new();
    let mut batch_of: Vec<Option<usize>> = vec![None; s.jobs.len()];
    let mut evaluations: Option<usize> = None;
    // What is not done, and what comes after it: a dependant decides at run time whether its
    // inputs changed (a finished report after a rerun cell, say) and reruns if so.
    let mut to_submit: Vec<bool> = s.decisions.iter().map(|&d| d != Decision::Reuse).collect();
    loop {
        let more: Vec<usize> =
            (0..s.jobs.len()).filter(|&i| !to_submit[i] && s.jobs[i].deps.iter().any(|&d| to_submit[d])).collect();
        if more.is_empty() {
            break;
        }
        for i in more {
            to_submit[i] = true;
        }
    }
    for (i, job) in s.jobs.iter().enumerate() {
        if !to_submit[i] {
            continue;
        }
        if matches!(job.kind, JobKind::Evaluate { .. }) {
            let b = *evaluations.get_or_insert_with(|| {
                batches.push(Batch { name: "evaluate".into(), members: Vec::new(), trains: false, array: true });
                batches.len() - 1
            });
            batches[b].members.push(i);
            batch_of[i] = Some(b);
        } else {
            batches.push(Batch { name: file_name(&job.id), members: vec![i], trains: trains(job), array: false });
            batch_of[i] = Some(batches.len() - 1);
        }
    }
    // An evaluation's dependencies may come after the array's place (a later method's policy):
    // the array waits for all of them, so it is submitted after the last.
    let deps_of = |b: usize| -> Vec<usize> {
        let mut deps: Vec<usize> = batches[b]
            .members
            .iter()
            .flat_map(|&i| s.jobs[i].deps.iter().filter_map(|&d| batch_of[d]))
            .filter(|&d| d != b)
            .collect();
        deps.sort_unstable();
        deps.dedup();
        deps
    };
    let mut order: Vec<usize> = Vec::new();
    let mut placed = vec![false; batches.len()];
    while order.len() < batches.len() {
        let next = (0..batches.len())
            .find(|&b| !placed[b] && deps_of(b).iter().all(|&d| placed[d]))
            .expect("the job graph has no cycles");
        placed[next] = true;
        order.push(next);
    }
    if batches.is_empty() {
        say!("nothing to submit: every job has finished");
        return Ok(Vec::new());
    }
    let exe = std::env::current_exe().map_err(|error| RunError::Io { path: PathBuf::from("xnav-bench"), error })?;
    let slurm_dir = s.run_dir.join("slurm");
    let mut ids: BTreeMap<usize, String> = BTreeMap::new();
    let mut submitted = Vec::new();
    let mut scripts = Vec::new();
    if !dry_run {
        let path = s.run_dir.join(INVOCATION);
        write_atomic(&path, serde_json::to_string_pretty(s.invocation).expect("serializes").as_bytes())
            .map_err(|error| RunError::Io { path: path.clone(), error })?;
        std::fs::create_dir_all(slurm_dir.join("logs"))
            .map_err(|error| RunError::Io { path: slurm_dir.join("logs"), error })?;
    }
    for &b in &order {
        let batch = &batches[b];
        let after: Vec<String> = deps_of(b)
            .iter()
            .map(|d| ids.get(d).cloned().unwrap_or_else(|| format!("<{}>", batches[*d].name)))
            .collect();
        let text = script(s, &r, batch, &after, &exe);
        let path = slurm_dir.join(format!("{}.sh", batch.name));
        if dry_run {
            scripts.push((path, text));
            ids.insert(b, format!("<{}>", batch.name));
            continue;
        }
        write_atomic(&path, text.as_bytes()).map_err(|error| RunError::Io { path: path.clone(), error })?;
        let out = Command::new("sbatch")
            .arg("--parsable")
            .arg(&path)
            .output()
            .map_err(|error| RunError::Cluster(format!("cannot run sbatch ({error}): is Slurm installed here?")))?;
        if !out.status.success() {
            return Err(RunError::Cluster(format!(
                "sbatch {} failed: {}",
                path.display(),
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        // `--parsable` prints `id` or `id;cluster`.
        let id = String::from_utf8_lossy(&out.stdout).trim().split(';').next().unwrap_or_default().to_string();
        say!(
            "submitted {:<28} as slurm job {id}{}",
            batch.name,
            if after.is_empty() { String::new() } else { format!(" after {}", after.join(", ")) }
        );
        for (task, &i) in batch.members.iter().enumerate() {
            let slurm = if batch.array { format!("{id}_{task}") } else { id.clone() };
            let log = slurm_dir.join("logs").join(format!("{}-{slurm}.out", batch.name));
            submitted.push(json!({ "job": s.jobs[i].id, "slurm_job": slurm, "script": path, "log": log }));
        }
        ids.insert(b, id);
    }
    if !dry_run {
        let path = slurm_dir.join("submitted.json");
        write_atomic(
            &path,
            serde_json::to_string_pretty(&json!({ "jobs": submitted })).expect("serializes").as_bytes(),
        )
        .map_err(|error| RunError::Io { path: path.clone(), error })?;
        say!("{} batch jobs submitted; follow them with `xnav-bench status {}`", order.len(), s.run_dir.display());
    }
    Ok(scripts)
}

/// Waits until none of the submission's batch jobs is queued or running, then checks that
/// every job of the graph finished; a failed one is named with its Slurm id, its error and its
/// log.
pub(crate) fn wait(s: &Submission) -> Result<(), RunError> {
    let submitted = submitted(s.run_dir);
    let mut ids: Vec<String> =
        submitted.values().map(|(id, _)| id.split('_').next().unwrap_or(id).to_string()).collect();
    ids.sort();
    ids.dedup();
    if !ids.is_empty() {
        say!("waiting for slurm jobs {}", ids.join(", "));
    }
    while !ids.is_empty() {
        let out = Command::new("squeue")
            .args(["-h", "-o", "%i", "-j", &ids.join(",")])
            .output()
            .map_err(|error| RunError::Cluster(format!("cannot run squeue ({error})")))?;
        // squeue fails for ids it has forgotten: those have ended.
        if !out.status.success() || String::from_utf8_lossy(&out.stdout).trim().is_empty() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_secs(2));
    }
    let mut failures = Vec::new();
    for job in s.jobs {
        let status = crate::artifacts::read_status(&job.status_path).filter(|st| st.key == job.key);
        // A batch job that started has its log; one cancelled before it started (a job it
        // needs failed) has none, whatever an earlier run left in its status.
        let ran = submitted.get(&job.id).is_none_or(|(_, log)| log.is_file());
        if ran && status.as_ref().is_some_and(|st| st.finished) {
            continue;
        }
        let (slurm, log) = submitted
            .get(&job.id)
            .map_or(("-".to_string(), "-".to_string()), |(id, log)| (id.clone(), log.display().to_string()));
        let why = match status.and_then(|st| st.error) {
            Some(error) if ran => error,
            _ => "did not run (a job it needs failed, or it was cancelled)".into(),
        };
        failures.push(format!("  {} (slurm job {slurm}): {why}\n    log: {log}", job.id));
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(RunError::Cluster(format!(
            "{} of {} jobs did not finish through Slurm:\n{}",
            failures.len(),
            s.jobs.len(),
            failures.join("\n")
        )))
    }
}

/// Each job's Slurm id and log, from a submission's record.
pub(crate) fn submitted(run_dir: &Path) -> BTreeMap<String, (String, PathBuf)> {
    let Ok(text) = std::fs::read_to_string(run_dir.join("slurm").join("submitted.json")) else {
        return BTreeMap::new();
    };
    let Ok(value) = serde_json::from_str::<serde_json::Value>(&text) else { return BTreeMap::new() };
    value["jobs"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|j| {
            Some((
                j["job"].as_str()?.to_string(),
                (j["slurm_job"].as_str()?.to_string(), PathBuf::from(j["log"].as_str()?)),
            ))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_win_over_the_profile_s_cluster_section() {
        let profile = Cluster {
            partition: Some("cpu".into()),
            gpus_per_training: Some(1),
            training_time: Some("4:00:00".into()),
            ..Cluster::default()
        };
        let flags = Cluster { partition: Some("short".into()), ..Cluster::default() };
        let r = resources(&flags, Some(&profile));
        assert_eq!(
            (r.partition.as_deref(), r.gpus_per_training, r.training_time.as_deref()),
            (Some("short"), Some(1), Some("4:00:00"))
        );
    }

    #[test]
    fn a_profile_declares_its_cluster_resources() {
        let text = r#"Profile(description: "on our cluster", set: {},
            cluster: (training_partition: Some("gpu"), gpus_per_training: Some(1), cpus_per_job: Some(8)))"#;
        let profile: xnav_core::config::experiment::Profile = xnav_core::config::ron_options().from_str(text).unwrap();
        let r = resources(&Cluster::default(), profile.cluster.as_ref());
        assert_eq!(
            (r.training_partition.as_deref(), r.gpus_per_training, r.cpus_per_job, r.partition),
            (Some("gpu"), Some(1), Some(8), None)
        );
        let typo = r#"Profile(description: "", set: {}, cluster: (gpu_per_training: Some(1)))"#;
        assert!(
            xnav_core::config::ron_options().from_str::<xnav_core::config::experiment::Profile>(typo).is_err(),
            "a misspelt resource is an error"
        );
    }

    #[test]
    fn arguments_with_spaces_are_quoted_for_the_shell() {
        assert_eq!(shell_quote("/a/b-c.ron"), "/a/b-c.ron");
        assert_eq!(shell_quote("/my runs/it's"), "'/my runs/it'\\''s'");
    }
}
