//! The run's job graph as the runner and the Slurm executor share it: what a job is, what
//! the runner decides for it, and what `run` records for `run-job` to run one job elsewhere.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use xnav_core::config::robot::RobotGroup;

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum JobKind {
    Expert(RobotGroup),
    Demonstrations,
    Policy(String),
    Evaluate { method: String, robot: String },
    Report,
}

#[derive(Debug, Clone)]
pub(crate) struct Job {
    pub id: String,
    pub kind: JobKind,
    pub key: String,
    pub deps: Vec<usize>,
    /// Where the job's `job.json` lives.
    pub status_path: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum Decision {
    Reuse,
    Resume,
    Run,
}

pub(crate) fn trains(job: &Job) -> bool {
    matches!(job.kind, JobKind::Expert(_) | JobKind::Policy(_))
}

/// What `run` records so that `run-job` can run one of its jobs elsewhere (a Slurm node) with
/// the same experiment, profile, overrides and results folder.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct Invocation {
    pub project_root: PathBuf,
    pub experiment: String,
    pub profile: Option<String>,
    pub set: Vec<String>,
    pub results: PathBuf,
}

pub(crate) const INVOCATION: &str = "invocation.json";
