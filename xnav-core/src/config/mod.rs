//! Configuration: serde mirrors of the RON files, strict loading with positioned errors,
//! cross-field validation, overrides and resolution of names into a runnable experiment.

pub mod common;
pub mod environment;
pub mod error;
pub mod experiment;
pub mod load;
pub mod locate;
pub mod method;
pub mod overrides;
pub mod resolve;
pub mod robot;
pub mod validate;

pub use error::{ConfigError, ConfigResult, Diagnostic, Origin};
pub use load::{AnyConfig, FileKind, SourceFile, ron_options, to_ron_string};
pub use resolve::{Catalog, OverrideRequest, Project, ResolvedExperiment, resolve_experiment};
pub use validate::{Issue, Validate, Validator};
