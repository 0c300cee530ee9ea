//! Why a run, or one of its steps, failed.

use std::path::PathBuf;

use xnav_core::config::ConfigError;
use xnav_core::model_error::ModelError;
use xnav_data::demos::DataError;
use xnav_learn::error::LearnError;

/// Why a run, or one of its steps, failed; `main` prints it line by line after `error: `.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A configuration file is wrong: positioned diagnostics.
    #[error("{0}")]
    Config(#[from] ConfigError),
    /// A file could not be read or written.
    #[error("{}: {error}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the operating system said.
        error: std::io::Error,
    },
    /// A file the runner wrote earlier (`layout.json`, `invocation.json`, `resolved.ron`) is not
    /// what it should be.
    #[error("{}: {message}", path.display())]
    RunFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// Training, a checkpoint or a policy failed (`xnav-learn`).
    #[error("{0}")]
    Learn(#[from] LearnError),
    /// A dataset, trial record or table could not be read or written (`xnav-data`).
    #[error("{0}")]
    Data(#[from] DataError),
    /// A robot or a house could not be built from its files.
    #[error("{0}")]
    Model(#[from] ModelError),
    /// One job of the run failed; the others stopped taking new work.
    #[error("job {job}: {error}")]
    Job {
        /// The job's id.
        job: String,
        /// Why it failed.
        error: Box<RunError>,
    },
    /// Slurm refused a submission, or jobs submitted to it did not finish.
    #[error("{0}")]
    Cluster(String),
    /// The request cannot be carried out as asked (a name that does not exist, a job whose
    /// inputs are missing), with what to do instead.
    #[error("{0}")]
    Usage(String),
}
