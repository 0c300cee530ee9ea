//! A command's failure: what `main` prints after `error: `.

use std::path::PathBuf;

use xnav_core::config::ConfigError;

/// A command's failure, printed line by line after `error: `.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A step of the pipeline failed (`xnav-run`).
    #[error("{0}")]
    Run(#[from] xnav_run::RunError),
    #[error("{0}")]
    Config(#[from] ConfigError),
    /// A network or a policy could not be built or loaded (`xnav-learn`).
    #[error("{0}")]
    Learn(#[from] xnav_learn::error::LearnError),
    /// A dataset could not be read (`xnav-data`).
    #[error("{0}")]
    Data(#[from] xnav_data::demos::DataError),
    /// A robot or a house could not be built from its files.
    #[error("{0}")]
    Model(#[from] xnav_core::model_error::ModelError),
    /// The worker threads could not be started.
    #[error("{0}")]
    Threads(#[from] rayon::ThreadPoolBuildError),
    /// A house's mesh could not be read or put in a world.
    #[error("{0}")]
    Mesh(#[from] xnav_core::world::mesh::MeshError),
    #[error("{}: {error}", path.display())]
    Io { path: PathBuf, error: std::io::Error },
    /// The command cannot do what was asked, and says what to do instead.
    #[error("{0}")]
    Usage(String),
}
