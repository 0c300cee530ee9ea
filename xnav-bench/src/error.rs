//! A command's failure: what `main` prints after `error: `.

use std::fmt;
use std::path::PathBuf;

use xnav_core::config::ConfigError;

/// A command's failure, printed line by line after `error: `.
#[derive(Debug)]
pub enum CliError {
    Config(ConfigError),
    Io { path: PathBuf, error: std::io::Error },
    Usage(String),
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Config(e) => write!(f, "{e}"),
            CliError::Io { path, error } => write!(f, "{}: {error}", path.display()),
            CliError::Usage(message) => f.write_str(message),
        }
    }
}

impl From<ConfigError> for CliError {
    fn from(e: ConfigError) -> Self {
        CliError::Config(e)
    }
}
