//! Reading one RON file strictly: syntax and type errors come from ron with their position;
//! cross-field rules come from [`Validate`] and are located with the file's [`SourceMap`].

use std::path::{Path, PathBuf};

use ron::extensions::Extensions;
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::environment::EnvironmentFile;
use super::error::{ConfigError, ConfigResult, Diagnostic, Origin};
use super::experiment::{Experiment, Pipeline, Profile};
use super::locate::{FieldPath, Position, SourceMap, top_level_name};
use super::method::MethodFile;
use super::robot::RobotFile;
use super::validate::{Issue, Validate};

/// RON options used for every config file: newtype variants are written without their inner
/// parentheses (`Quadruped(display_name: …)`, not `Quadruped((display_name: …))`), and optional
/// values without `Some` (`desired_kl: 0.01` or `desired_kl: None`).
pub fn ron_options() -> ron::Options {
    ron::Options::default()
        .with_default_extension(Extensions::UNWRAP_VARIANT_NEWTYPES)
        .with_default_extension(Extensions::IMPLICIT_SOME)
}

/// A hint for RON mistakes whose parser message does not say what to write instead.
fn hint(code: &ron::Error, text: &str, position: Position) -> Option<&'static str> {
    let offset: usize = text.lines().take(position.line.saturating_sub(1)).map(|l| l.len() + 1).sum::<usize>()
        + text
            .lines()
            .nth(position.line.saturating_sub(1))
            .map_or(0, |l| l.char_indices().nth(position.column.saturating_sub(1)).map_or(l.len(), |(i, _)| i));
    let before = text.get(..offset.min(text.len()))?.trim_end();
    let doubled = before.ends_with('(') && before[..before.len() - 1].trim_end().ends_with('(');
    (matches!(code, ron::Error::ExpectedIdentifier) && doubled).then_some(
        "inside a variant or `Some`, write the fields directly: `Variant(field: …)`, not \
         `Variant((field: …))`; optional values need no `Some` at all",
    )
}

/// Pretty RON in the same dialect, readable back with [`ron_options`].
pub fn to_ron_string<T: Serialize>(value: &T) -> String {
    let pretty = ron::ser::PrettyConfig::new()
        .struct_names(false)
        .extensions(Extensions::UNWRAP_VARIANT_NEWTYPES | Extensions::IMPLICIT_SOME)
        .indentor("  ".to_string())
        .new_line("\n".to_string());
    ron_options().to_string_pretty(value, pretty).expect("config values always serialize to RON")
}

/// The text of one config file, with the path used in messages.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The path as shown in messages (relative to the project root when inside it).
    pub display_path: PathBuf,
    /// The file's text.
    pub text: String,
    source_map: std::sync::OnceLock<SourceMap>,
}

impl SourceFile {
    /// Reads `path`; messages name it `display_path`.
    pub fn read(path: &Path, display_path: PathBuf) -> ConfigResult<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            let reason = match e.kind() {
                std::io::ErrorKind::NotFound => "no such file".to_string(),
                _ => e.to_string(),
            };
            ConfigError::in_file(display_path.clone(), None, format!("cannot read: {reason}"))
        })?;
        Ok(Self::from_text(display_path, text))
    }

    /// A file of `text`, named `display_path` in messages (tests, overrides).
    pub fn from_text(display_path: PathBuf, text: String) -> Self {
        Self { display_path, text, source_map: std::sync::OnceLock::new() }
    }

    /// Where `path` is written in this file (or its nearest written ancestor).
    pub fn origin_of(&self, path: &FieldPath) -> Origin {
        let map = self.source_map.get_or_init(|| SourceMap::new(&self.text));
        Origin::File { path: self.display_path.clone(), position: map.locate(path) }
    }

    /// The origin of a position in this file.
    pub fn origin_at(&self, position: Option<Position>) -> Origin {
        Origin::File { path: self.display_path.clone(), position }
    }

    /// Issues found by validation, located in this file.
    pub fn locate_issues(&self, issues: Vec<Issue>) -> Option<ConfigError> {
        let diagnostics: Vec<Diagnostic> = issues
            .into_iter()
            .map(|issue| Diagnostic {
                origin: self.origin_of(&issue.path),
                path: Some(issue.path),
                message: issue.message,
            })
            .collect();
        (!diagnostics.is_empty()).then_some(ConfigError { diagnostics })
    }

    /// Parses the whole file as `T`, strictly.
    pub fn parse<T: DeserializeOwned>(&self) -> ConfigResult<T> {
        ron_options().from_str(&self.text).map_err(|e| {
            let position = Position { line: e.span.start.line, column: e.span.start.col };
            let mut message = e.code.to_string();
            if let Some(hint) = hint(&e.code, &self.text, position) {
                message = format!("{message} ({hint})");
            }
            ConfigError::in_file(self.display_path.clone(), Some(position), message)
        })
    }

    /// Parses the file as `T` and checks its cross-field rules.
    pub fn parse_validated<T: DeserializeOwned + Validate>(&self) -> ConfigResult<T> {
        let value: T = self.parse()?;
        match self.locate_issues(value.issues()) {
            Some(error) => Err(error),
            None => Ok(value),
        }
    }
}

/// The kinds of config file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// `robots/`.
    Robot,
    /// `environments/`.
    Environment,
    /// `experiments/methods/`.
    Method,
    /// `experiments/pipelines/`.
    Pipeline,
    /// `experiments/`.
    Experiment,
    /// `experiments/profiles/`.
    Profile,
}

impl FileKind {
    /// Top-level names (enum variants or struct names) that identify each kind.
    pub const TOP_LEVEL_NAMES: [(FileKind, &'static [&'static str]); 6] = [
        (FileKind::Robot, &["QuadrupedTemplate", "WheeledTemplate", "Quadruped", "Wheeled", "Urdf"]),
        (FileKind::Environment, &["TrainingGrid", "EvalSuite", "ProceduralHouse", "MeshHouse", "HouseSuite"]),
        (
            FileKind::Method,
            &["Bc", "Bct", "DiffusionPolicy", "ConsistencyPolicy", "NavAct", "Planner", "Expert", "Variant"],
        ),
        (FileKind::Pipeline, &["Pipeline"]),
        (FileKind::Experiment, &["Experiment"]),
        (FileKind::Profile, &["Profile"]),
    ];

    /// The kind as a message names it (`robot`, `experiment`).
    pub fn noun(self) -> &'static str {
        match self {
            FileKind::Robot => "robot",
            FileKind::Environment => "environment",
            FileKind::Method => "method",
            FileKind::Pipeline => "pipeline",
            FileKind::Experiment => "experiment",
            FileKind::Profile => "profile",
        }
    }

    fn from_top_level_name(name: &str) -> Option<FileKind> {
        Self::TOP_LEVEL_NAMES.iter().find(|(_, names)| names.contains(&name)).map(|(kind, _)| *kind)
    }

    /// The kind implied by the folder a file sits in, for files whose top-level name is misspelt.
    fn from_folder(path: &Path) -> Option<FileKind> {
        let parents: Vec<String> =
            path.parent()?.components().rev().map(|c| c.as_os_str().to_string_lossy().to_string()).collect();
        match parents.first().map(String::as_str) {
            Some("methods") => return Some(FileKind::Method),
            Some("pipelines") => return Some(FileKind::Pipeline),
            Some("profiles") => return Some(FileKind::Profile),
            Some("experiments") => return Some(FileKind::Experiment),
            _ => {}
        }
        parents.iter().find_map(|p| match p.as_str() {
            "robots" => Some(FileKind::Robot),
            "environments" => Some(FileKind::Environment),
            _ => None,
        })
    }

    /// Decides what kind of file this is: by its top-level name, else by its folder.
    pub fn detect(file: &SourceFile, path: &Path) -> ConfigResult<FileKind> {
        if let Some(kind) = top_level_name(&file.text).as_deref().and_then(Self::from_top_level_name) {
            return Ok(kind);
        }
        if let Some(kind) = Self::from_folder(path) {
            return Ok(kind);
        }
        let known: Vec<&str> = Self::TOP_LEVEL_NAMES.iter().flat_map(|(_, names)| names.iter().copied()).collect();
        let found = top_level_name(&file.text).unwrap_or_else(|| "nothing".into());
        Err(ConfigError::in_file(
            file.display_path.clone(),
            Some(Position { line: 1, column: 1 }),
            format!(
                "cannot tell what kind of config this is: it starts with `{found}`, expected one of {}",
                known.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
            ),
        ))
    }
}

/// Any config file, parsed and checked on its own (references to other files are not followed).
#[derive(Debug, Clone, PartialEq)]
pub enum AnyConfig {
    /// A robot file.
    Robot(RobotFile),
    /// An environment file.
    Environment(EnvironmentFile),
    /// A method file.
    Method(MethodFile),
    /// A pipeline file.
    Pipeline(Pipeline),
    /// An experiment file.
    Experiment(Experiment),
    /// A profile file.
    Profile(Profile),
}

impl AnyConfig {
    /// Parses `file` as `kind` and validates it on its own.
    pub fn parse(file: &SourceFile, kind: FileKind) -> ConfigResult<Self> {
        Ok(match kind {
            FileKind::Robot => AnyConfig::Robot(file.parse_validated()?),
            FileKind::Environment => AnyConfig::Environment(file.parse_validated()?),
            FileKind::Method => AnyConfig::Method(file.parse_validated()?),
            FileKind::Pipeline => AnyConfig::Pipeline(file.parse_validated()?),
            FileKind::Experiment => AnyConfig::Experiment(file.parse_validated()?),
            FileKind::Profile => AnyConfig::Profile(file.parse_validated()?),
        })
    }

    /// A short description: kind and top-level variant.
    pub fn summary(&self) -> String {
        match self {
            AnyConfig::Robot(r) => format!("robot ({})", r.variant_name()),
            AnyConfig::Environment(e) => format!("environment ({})", e.variant_name()),
            AnyConfig::Method(m) => format!("method ({})", m.variant_name()),
            AnyConfig::Pipeline(_) => "pipeline".into(),
            AnyConfig::Experiment(_) => "experiment".into(),
            AnyConfig::Profile(_) => "profile".into(),
        }
    }
}

/// Where a file's path is shown relative to `root` when it lies inside it.
pub fn display_path(path: &Path, root: Option<&Path>) -> PathBuf {
    let absolute = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    match root.and_then(|r| absolute.strip_prefix(r).ok()) {
        Some(relative) => relative.to_path_buf(),
        None => path.to_path_buf(),
    }
}
