//! Running xnav experiments: an experiment file becomes a graph of jobs (experts →
//! demonstrations → students → evaluations → report), each keyed by what it reads, reused,
//! resumed or run, locally or through Slurm, and its tables written.
//!
//! The command line (`xnav-bench`) parses argv into the requests of [`request`], calls the
//! entry points below and prints what they return. Long work shows progress on stderr.
//!
//! Entry points:
//! - [`runner::run`], [`runner::run_job`] and [`runner::status`]: a whole run, one of its jobs,
//!   and the state of each job;
//! - [`experts::train`], [`students::collect_demonstrations`] and [`students::train_policy`]:
//!   one stage, as a run's jobs call them;
//! - [`report::report`] and [`artifacts::verify`]: tables rebuilt from trial records, and a
//!   results folder checked against what its jobs recorded.

#![warn(missing_docs)]

/// `eprintln!` that leaves the progress bars intact ([`progress::say`]).
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::progress::say(&format!($($arg)*))
    };
}

pub mod artifacts;
pub mod audit;
mod claims;
pub mod decide;
pub mod error;
mod evaluate;
pub mod evaluate_policy;
pub mod experts;
pub mod export;
pub mod feasibility;
pub mod jobs;
pub mod locomotion;
pub mod plan;
mod progress;
pub mod report;
pub mod request;
pub mod runner;
pub mod setup;
mod slurm;
pub mod students;

pub use error::RunError;
pub use request::{Executor, ExperimentRequest, RunRequest, TrainingRequest};
