//! What a caller asks for: the library's counterpart of the command line's arguments, so that
//! a program (or a test) runs an experiment without going through argv.

use std::path::PathBuf;

use xnav_core::config::experiment::Cluster;

/// Which experiment, under which profile, with which overrides.
#[derive(Debug, Clone, Default)]
pub struct ExperimentRequest {
    /// An experiment file's path, or a name in `experiments/`.
    pub experiment: String,
    /// A profile of the experiment (`smoke`, `cpu`, …); none runs the paper's values.
    pub profile: Option<String>,
    /// `FIELD=VALUE` overrides, applied after the profile.
    pub set: Vec<String>,
}

/// How one training (an expert or a student) runs.
#[derive(Debug, Clone)]
pub struct TrainingRequest {
    /// Continue from the latest checkpoint in the output folder.
    pub resume: bool,
    /// The results folder [default: `<project>/results`].
    pub results: Option<PathBuf>,
    /// Worker threads [default: all cores].
    pub threads: Option<usize>,
    /// The burn backend: `flex`, or `cuda`/`wgpu` where built with them.
    pub backend: String,
    /// Pause (resumable) after this many iterations or epochs.
    pub stop_after: Option<usize>,
}

impl Default for TrainingRequest {
    fn default() -> Self {
        Self { resume: false, results: None, threads: None, backend: "flex".into(), stop_after: None }
    }
}

/// Where a run's jobs execute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Executor {
    /// Worker threads of this process.
    #[default]
    Local,
    /// One Slurm batch job per job of the graph.
    Slurm,
}

/// A whole run of an experiment.
#[derive(Debug, Clone, Default)]
pub struct RunRequest {
    /// The experiment to run.
    pub experiment: ExperimentRequest,
    /// Plan and decide, run nothing.
    pub dry_run: bool,
    /// Jobs at once [default: 1].
    pub jobs: Option<usize>,
    /// Threads per job [default: all cores divided among the jobs].
    pub threads: Option<usize>,
    /// The results folder [default: `<project>/results`].
    pub results: Option<PathBuf>,
    /// Where the jobs execute.
    pub executor: Executor,
    /// With the Slurm executor: wait for the submitted jobs and report.
    pub wait: bool,
    /// Slurm resources over the profile's `cluster` section (a field set here wins).
    pub cluster: Cluster,
}
