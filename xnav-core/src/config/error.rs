//! Errors of config loading. Every message starts with where the problem is: a file with line
//! and column, an environment variable, or a `--set` argument.

use std::fmt;
use std::path::PathBuf;

use super::locate::{FieldPath, Position};

/// Where a value came from.
#[derive(Debug, Clone, PartialEq)]
pub enum Origin {
    /// A RON file, with the position of the value when it is known.
    File {
        /// The file, as messages show it.
        path: PathBuf,
        /// Line and column, when known.
        position: Option<Position>,
    },
    /// An `XNAV_…` environment variable.
    Env {
        /// The variable's name.
        variable: String,
    },
    /// A `--set key=value` command-line argument.
    Cli {
        /// The argument as written.
        argument: String,
    },
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::File { path, position: Some(p) } => write!(f, "{}:{p}", path.display()),
            Origin::File { path, position: None } => write!(f, "{}", path.display()),
            Origin::Env { variable } => write!(f, "environment variable {variable}"),
            Origin::Cli { argument } => write!(f, "--set {argument}"),
        }
    }
}

/// One problem, located.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Where it is: a file position, an environment variable or a `--set` argument.
    pub origin: Origin,
    /// The field the problem is about, when there is one.
    pub path: Option<FieldPath>,
    /// What is wrong, and what to do about it.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.origin)?;
        if let Some(path) = self.path.as_ref().filter(|p| !p.is_root()) {
            write!(f, "{path}: ")?;
        }
        f.write_str(&self.message)
    }
}

/// A config could not be loaded: one or more located problems.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// Each problem, in the order found.
    pub diagnostics: Vec<Diagnostic>,
}

impl ConfigError {
    /// An error of one problem.
    pub fn single(origin: Origin, path: Option<FieldPath>, message: impl Into<String>) -> Self {
        Self { diagnostics: vec![Diagnostic { origin, path, message: message.into() }] }
    }

    /// An error of one problem in file `path`, at `position` when known.
    pub fn in_file(path: impl Into<PathBuf>, position: Option<Position>, message: impl Into<String>) -> Self {
        Self::single(Origin::File { path: path.into(), position }, None, message)
    }

    /// All diagnostics of several errors, each once, in first-seen order.
    pub fn merge(errors: impl IntoIterator<Item = ConfigError>) -> Option<Self> {
        let mut diagnostics: Vec<Diagnostic> = Vec::new();
        for d in errors.into_iter().flat_map(|e| e.diagnostics) {
            if !diagnostics.contains(&d) {
                diagnostics.push(d);
            }
        }
        (!diagnostics.is_empty()).then_some(Self { diagnostics })
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.diagnostics.iter().enumerate() {
            if i > 0 {
                f.write_str("\n")?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ConfigError {}

/// A result whose error is a [`ConfigError`].
pub type ConfigResult<T> = Result<T, ConfigError>;
