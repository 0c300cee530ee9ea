//! The run's job graph as the runner and the Slurm executor share it: what a job is, what
//! the runner decides for it, and what `run` records for `run-job` to run one job elsewhere.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use xnav_core::config::robot::RobotGroup;

/// What a job does.
#[derive(Debug, Clone, PartialEq)]
pub enum JobKind {
    /// Train one quadruped group's locomotion policy (the pipeline's `locomotion` section), for
    /// the experts and reference rows that walk on it.
    Locomotion(RobotGroup),
    /// Train one group's expert (Stage 1).
    Expert(RobotGroup),
    /// Collect every expert's demonstrations.
    Demonstrations,
    /// Train one method's student (Stage 2).
    Policy(String),
    /// Its on-policy rounds (`distillation.on_policy_by_method`), after its training.
    OnPolicy(String),
    /// One table cell: a method (or reference row) on one robot's trials.
    Evaluate {
        /// The method's (or reference row's) name.
        method: String,
        /// The robot's name or path.
        robot: String,
    },
    /// The tables, from every cell's trial records.
    Report,
}

/// One job of a run's graph.
#[derive(Debug, Clone)]
pub struct Job {
    /// A name unique in the run (`expert/wheeled`, `evaluate/xnav/go2`).
    pub id: String,
    /// What it does.
    pub kind: JobKind,
    /// A hash of everything the job reads: equal keys, equal outputs.
    pub key: String,
    /// The indices of the jobs it needs, in the same graph.
    pub deps: Vec<usize>,
    /// Where the job's `job.json` lives.
    pub status_path: PathBuf,
}

/// What the runner does with a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Decision {
    /// It finished under the same key and its files are as written.
    Reuse,
    /// It started under the same key and left a checkpoint.
    Resume,
    /// Anything else: it runs from the start.
    Run,
}

/// Whether `job` trains a network (and so keeps checkpoints and takes turns with others).
pub fn trains(job: &Job) -> bool {
    matches!(job.kind, JobKind::Locomotion(_) | JobKind::Expert(_) | JobKind::Policy(_) | JobKind::OnPolicy(_))
}

/// What `run` records so that `run-job` can run one of its jobs elsewhere (a Slurm node) with
/// the same experiment, profile, overrides and results folder.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Invocation {
    /// The project folder (robots/, environments/, experiments/).
    pub project_root: PathBuf,
    /// The experiment file, as an absolute path.
    pub experiment: String,
    /// The profile asked for, if any.
    pub profile: Option<String>,
    /// The `--set` overrides, in order.
    pub set: Vec<String>,
    /// The results folder, as an absolute path.
    pub results: PathBuf,
}

/// The file name of a run's [`Invocation`] in its folder.
pub const INVOCATION: &str = "invocation.json";
