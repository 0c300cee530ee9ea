//! Why learning, or reading and writing what it made, failed.

use std::path::PathBuf;

/// Why learning, or reading and writing what it made, failed. The message says what to do
/// about it where there is something to do.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// A file (checkpoint, policy, metrics, curves) could not be read or written, or is not
    /// what it should be.
    #[error("{}: {message}", path.display())]
    File {
        /// The file or folder.
        path: PathBuf,
        /// What is wrong with it, or what reading or writing it said.
        message: String,
    },
    /// A saved run or network does not fit what is asked of it: another shape, nothing to
    /// resume, or a run already there.
    #[error("{0}")]
    Checkpoint(String),
    /// A saved folder's files differ from its `files.json`.
    #[error("{0}")]
    Manifest(#[from] xnav_core::fsutil::ManifestError),
    /// Settings, shapes or data that a network or trainer cannot work with.
    #[error("{0}")]
    Invalid(String),
    /// A trial or an episode cannot be set up or driven: no start/goal pair, a house mesh the
    /// simulator refuses, an expert asked to drive another group's robot.
    #[error("{0}")]
    Trials(String),
    /// The burn backend asked for is not compiled into this build.
    #[error("{0}")]
    Backend(String),
}

impl LearnError {
    /// A file's failure, from any error or message.
    pub fn file(path: &std::path::Path, message: impl std::fmt::Display) -> Self {
        LearnError::File { path: path.to_path_buf(), message: message.to_string() }
    }
}
