//! From an experiment file to the fully resolved experiment: its pipeline inlined, overrides
//! applied, every referenced robot, environment and method loaded and checked.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::environment::EnvironmentFile;
use super::error::{ConfigError, ConfigResult, Diagnostic, Origin};
use super::experiment::{Experiment, PIPELINE_FIELDS, Pipeline, Profile, Settings};
use super::load::{SourceFile, display_path};
use super::locate::{FieldPath, Segment};
use super::method::{Method, MethodFile};
use super::overrides::{self, Override};
use super::robot::RobotFile;
use super::validate::{Issue, Validate, Validator};

/// The folders of an xnav project.
#[derive(Debug, Clone)]
pub struct Project {
    /// The folder holding robots/, environments/ and experiments/.
    pub root: PathBuf,
}

/// What a name refers to, and the folder it is looked up in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Catalog {
    /// `robots/`.
    Robots,
    /// `environments/`.
    Environments,
    /// `experiments/methods/`.
    Methods,
    /// `experiments/pipelines/`.
    Pipelines,
    /// `experiments/profiles/`.
    Profiles,
    /// `experiments/`.
    Experiments,
}

impl Catalog {
    /// The catalog's folder, relative to the project root.
    pub fn folder(self) -> &'static str {
        match self {
            Catalog::Robots => "robots",
            Catalog::Environments => "environments",
            Catalog::Methods => "experiments/methods",
            Catalog::Pipelines => "experiments/pipelines",
            Catalog::Profiles => "experiments/profiles",
            Catalog::Experiments => "experiments",
        }
    }

    /// What a message calls one of its files.
    pub fn noun(self) -> &'static str {
        match self {
            Catalog::Robots => "robot",
            Catalog::Environments => "environment",
            Catalog::Methods => "method",
            Catalog::Pipelines => "pipeline",
            Catalog::Profiles => "profile",
            Catalog::Experiments => "experiment",
        }
    }

    /// Environments are named with their subfolder (`houses/house_a`); the rest are flat.
    fn recursive(self) -> bool {
        self == Catalog::Environments
    }
}

impl Project {
    /// The nearest folder at or above `start` holding `robots/`, `environments/` and `experiments/`.
    pub fn discover(start: &Path) -> ConfigResult<Self> {
        let start = std::fs::canonicalize(start).unwrap_or_else(|_| start.to_path_buf());
        let mut dir = if start.is_file() { start.parent().map(Path::to_path_buf) } else { Some(start.clone()) };
        while let Some(d) = dir {
            if ["robots", "environments", "experiments"].iter().all(|f| d.join(f).is_dir()) {
                return Ok(Self { root: d });
            }
            dir = d.parent().map(Path::to_path_buf);
        }
        Err(ConfigError::in_file(
            start,
            None,
            "not inside an xnav project: no folder at or above it holds robots/, environments/ and \
             experiments/; run from the project or pass --root",
        ))
    }

    /// The project at `root`.
    pub fn at(root: impl Into<PathBuf>) -> Self {
        let root = root.into();
        Self { root: std::fs::canonicalize(&root).unwrap_or(root) }
    }

    /// The folder of `catalog`.
    pub fn folder(&self, catalog: Catalog) -> PathBuf {
        self.root.join(catalog.folder())
    }

    /// Names of the files in a catalog folder, sorted.
    pub fn list(&self, catalog: Catalog) -> Vec<String> {
        fn walk(dir: &Path, prefix: &str, recursive: bool, out: &mut Vec<String>) {
            let Ok(entries) = std::fs::read_dir(dir) else { return };
            for entry in entries.flatten() {
                let path = entry.path();
                let name = entry.file_name().to_string_lossy().to_string();
                if path.is_dir() {
                    if recursive {
                        walk(&path, &format!("{prefix}{name}/"), recursive, out);
                    }
                } else if let Some(stem) = name.strip_suffix(".ron") {
                    out.push(format!("{prefix}{stem}"));
                }
            }
        }
        let mut names = Vec::new();
        walk(&self.folder(catalog), "", catalog.recursive(), &mut names);
        names.sort();
        names
    }

    /// The file a reference names: `name` → `<folder>/name.ron`; a reference ending in `.ron`
    /// is a path relative to the file that wrote it (`referrer_dir`).
    pub fn path_of(&self, catalog: Catalog, reference: &str, referrer_dir: &Path) -> PathBuf {
        if reference.ends_with(".ron") {
            let p = Path::new(reference);
            if p.is_absolute() { p.to_path_buf() } else { referrer_dir.join(p) }
        } else {
            self.folder(catalog).join(format!("{reference}.ron"))
        }
    }

    /// `path` as messages show it: relative to the root when inside it.
    pub fn display(&self, path: &Path) -> PathBuf {
        display_path(path, Some(&self.root))
    }

    /// Reads a config file of the project.
    pub fn read(&self, path: &Path) -> ConfigResult<SourceFile> {
        SourceFile::read(path, self.display(path))
    }

    /// An issue for a reference that names no file, with the known names and a suggestion.
    fn unknown(&self, catalog: Catalog, reference: &str, path: &Path) -> String {
        let known = self.list(catalog);
        let suggestion = closest(reference, &known).map(|s| format!(" (did you mean {s:?}?)")).unwrap_or_default();
        format!(
            "unknown {} {reference:?}: there is no {}{suggestion}; known {}s: {}",
            catalog.noun(),
            self.display(path).display(),
            catalog.noun(),
            if known.is_empty() { "none".to_string() } else { known.join(", ") }
        )
    }
}

/// The known name nearest to `name` by edit distance, if it is close.
fn closest<'a>(name: &str, known: &'a [String]) -> Option<&'a str> {
    fn distance(a: &str, b: &str) -> usize {
        let b: Vec<char> = b.chars().collect();
        let mut row: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut prev = row[0];
            row[0] = i + 1;
            for (j, cb) in b.iter().enumerate() {
                let cur = row[j + 1];
                row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
                prev = cur;
            }
        }
        row[b.len()]
    }
    known
        .iter()
        .map(|k| (distance(name, k), k))
        .filter(|(d, k)| *d <= 2.max(k.len() / 4))
        .min()
        .map(|(_, k)| k.as_str())
}

/// Overrides on top of an experiment, in the order they apply.
#[derive(Debug, Clone, Default)]
pub struct OverrideRequest {
    /// A profile name (`smoke`) or a path to a profile file.
    pub profile: Option<String>,
    /// Environment variables (only `XNAV_…` ones are used).
    pub env: Vec<(String, String)>,
    /// `--set key.path=value` arguments.
    pub set: Vec<String>,
}

impl OverrideRequest {
    /// The profile, `XNAV_…` variables of this process, and `--set` arguments.
    pub fn from_process(profile: Option<String>, set: Vec<String>) -> Self {
        Self { profile, env: std::env::vars().collect(), set }
    }
}

/// An experiment with everything it refers to, after overrides: what a run executes. Printed by
/// `config show` and written beside a run's results; reading it back reproduces the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResolvedExperiment {
    /// The experiment's name (its file stem).
    pub experiment: String,
    /// The profile applied, if any.
    pub profile: Option<String>,
    /// Every override applied, in order.
    pub overrides: Vec<String>,
    /// The settings, every override applied.
    pub settings: Settings,
    /// Expert templates and evaluated robots, by the name the experiment uses.
    pub robots: BTreeMap<String, RobotFile>,
    /// The training grid, the evaluation suite and what it refers to.
    pub environments: BTreeMap<String, EnvironmentFile>,
    /// Evaluated methods and the methods they need (CP's teacher, an inference variant's base),
    /// variants resolved.
    pub methods: BTreeMap<String, Method>,
    /// Methods that act with another method's trained policy (a variant that changes only
    /// `inference`): method → the method whose training they share.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub shared_policies: BTreeMap<String, String>,
    /// The profile's Slurm resources, if it declares them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cluster: Option<super::experiment::Cluster>,
}

impl ResolvedExperiment {
    /// The robots in the table's columns, in order.
    pub fn evaluated_robots(&self) -> impl Iterator<Item = (&str, &RobotFile)> {
        self.settings.eval.robots.iter().map(|n| (n.as_str(), &self.robots[n]))
    }
}

/// Resolves a method by name, following variants (at most a few levels deep).
pub fn resolve_method(project: &Project, name: &str, referrer_dir: &Path) -> Result<Method, MethodProblem> {
    let mut chain: Vec<String> = Vec::new();
    resolve_method_inner(project, name, referrer_dir, &mut chain)
}

/// The method whose trained policy `name` acts with, if `name` is a variant that changes only
/// `inference` (followed down a chain of such variants); `None` for a method trained as itself.
pub fn shared_policy_of(project: &Project, name: &str, referrer_dir: &Path) -> Option<String> {
    let mut current = (name.to_string(), referrer_dir.to_path_buf());
    let mut shared = None;
    for _ in 0..8 {
        let path = project.path_of(Catalog::Methods, &current.0, &current.1);
        let parsed: MethodFile = project.read(&path).ok()?.parse_validated().ok()?;
        match parsed {
            MethodFile::Variant(v) if v.changes_inference_only() => {
                shared = Some(v.base.clone());
                current = (v.base, path.parent().unwrap_or(Path::new(".")).to_path_buf());
            }
            _ => break,
        }
    }
    shared
}

/// Why a method name could not be resolved.
#[derive(Debug)]
pub enum MethodProblem {
    /// The name's file does not exist (message for the referrer).
    Unknown(String),
    /// The method's own file is broken (located in that file).
    Broken(ConfigError),
}

fn resolve_method_inner(
    project: &Project,
    name: &str,
    referrer_dir: &Path,
    chain: &mut Vec<String>,
) -> Result<Method, MethodProblem> {
    let path = project.path_of(Catalog::Methods, name, referrer_dir);
    if !path.is_file() {
        return Err(MethodProblem::Unknown(project.unknown(Catalog::Methods, name, &path)));
    }
    let file = project.read(&path).map_err(MethodProblem::Broken)?;
    let parsed: MethodFile = file.parse_validated().map_err(MethodProblem::Broken)?;
    match parsed.into_method() {
        Ok(method) => Ok(method),
        Err(variant) => {
            if chain.iter().any(|n| n == name) || chain.len() > 8 {
                chain.push(name.to_string());
                return Err(MethodProblem::Broken(ConfigError::single(
                    file.origin_of(&FieldPath::from_dotted("base")),
                    None,
                    format!("variants form a cycle: {}", chain.join(" → ")),
                )));
            }
            chain.push(name.to_string());
            let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
            let base = match resolve_method_inner(project, &variant.base, &dir, chain) {
                Ok(m) => m,
                Err(MethodProblem::Unknown(message)) => {
                    return Err(MethodProblem::Broken(ConfigError::single(
                        file.origin_of(&FieldPath::from_dotted("base")),
                        None,
                        message,
                    )));
                }
                Err(broken) => return Err(broken),
            };
            let tag = format!("{}.", base.variant_name());
            let mut set = overrides::from_set_map(&variant.set, &file, &format!("variant {name}"))
                .map_err(MethodProblem::Broken)?;
            set.push(Override {
                key: "display_name".into(),
                value: figment::value::Value::from(variant.display_name.clone()),
                origin: file.origin_of(&FieldPath::from_dotted("display_name")),
                written: String::new(),
            });
            let method = overrides::apply(&base, &set, &tag).map_err(MethodProblem::Broken)?;
            let issues = method.issues();
            if !issues.is_empty() {
                let diagnostics = issues
                    .into_iter()
                    .map(|issue| Diagnostic {
                        origin: file.origin_of(&FieldPath::from_dotted("set")),
                        message: format!("after applying this variant to {:?}: {}", variant.base, issue.message),
                        path: Some(issue.path),
                    })
                    .collect();
                return Err(MethodProblem::Broken(ConfigError { diagnostics }));
            }
            Ok(method)
        }
    }
}

/// Where a more specific setting of `settings` outranks the shared one at `key`: the settings
/// that win, with their values and the key that would change them instead.
pub fn outranked_by(settings: &Settings, key: &str) -> Vec<(String, String)> {
    let mut winners = Vec::new();
    if let Some(field) = key.strip_prefix("experts.ppo.") {
        for (group, g) in &settings.experts.ppo.groups {
            let value = match field {
                "num_envs" => g.num_envs.map(|v| v.to_string()),
                "steps_per_env" => g.steps_per_env.map(|v| v.to_string()),
                "iterations" => g.iterations.map(|v| v.to_string()),
                "init_noise_std" => g.init_noise_std.map(|v| v.to_string()),
                "residual_to_controller" => g.residual_to_controller.map(|v| v.to_string()),
                "warm_start" => g.warm_start.map(|w| format!("{w:?}")),
                "learning_rate" | "desired_kl" => g.fixed_learning_rate.map(|r| format!("{r} (fixed_learning_rate)")),
                _ => None,
            };
            let winner_field =
                if matches!(field, "learning_rate" | "desired_kl") { "fixed_learning_rate" } else { field };
            if let Some(value) = value {
                winners.push((format!("experts.ppo.groups.{group:?}.{winner_field}"), value));
            }
        }
    }
    if key == "distillation.training.epochs" {
        for (method, epochs) in &settings.distillation.epochs_by_method {
            winners.push((format!("distillation.epochs_by_method.{method}"), epochs.to_string()));
        }
    }
    winners
}

/// A warning for each `--set` or `XNAV_…` value that a more specific setting outranks (a
/// profile's per-group PPO values, per-method epochs), naming what wins and how to change it.
pub fn outranked_overrides(resolved: &ResolvedExperiment, request: &OverrideRequest) -> Vec<String> {
    let mut user: Vec<Override> = overrides::from_environment(request.env.clone()).unwrap_or_default();
    user.extend(request.set.iter().filter_map(|a| overrides::from_set_argument(a).ok()));
    let mut warnings = Vec::new();
    for o in &user {
        let winners = outranked_by(&resolved.settings, &o.key);
        if winners.is_empty() {
            continue;
        }
        let value = o.written.split_once('=').map_or("", |(_, v)| v);
        let list = winners.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join(", ");
        let fixes = winners.iter().map(|(k, _)| format!("--set {k}={value}")).collect::<Vec<_>>().join(" ");
        warnings.push(format!(
            "warning: {} is outranked where a more specific setting applies: {list}; to change those too, {fixes}",
            o.written
        ));
    }
    warnings
}

/// The overrides of a run, in the order they apply, with the profile's name and cluster.
struct OverrideLayers {
    layers: Vec<Override>,
    profile_name: Option<String>,
    cluster: Option<super::experiment::Cluster>,
}

/// The overrides, in order: profile, environment, command line.
fn override_layers(project: &Project, request: &OverrideRequest) -> ConfigResult<OverrideLayers> {
    let mut layers: Vec<Override> = Vec::new();
    let mut profile_name = None;
    let mut cluster = None;
    if let Some(profile) = &request.profile {
        let path = project.path_of(Catalog::Profiles, profile, &std::env::current_dir().unwrap_or_default());
        if !path.is_file() {
            return Err(ConfigError::in_file(
                project.display(&path),
                None,
                project.unknown(Catalog::Profiles, profile, &path),
            ));
        }
        let file = project.read(&path)?;
        let parsed: Profile = file.parse_validated()?;
        cluster = parsed.cluster.clone();
        layers.extend(overrides::from_set_map(&parsed.set, &file, &format!("profile {profile}"))?);
        profile_name = Some(path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default());
    }
    layers.extend(overrides::from_environment(request.env.clone())?);
    for argument in &request.set {
        layers.push(overrides::from_set_argument(argument)?);
    }

    Ok(OverrideLayers { layers, profile_name, cluster })
}

/// Loads, overrides, checks and resolves an experiment. `experiment` is a path to its file.
pub fn resolve_experiment(
    project: &Project,
    experiment_path: &Path,
    request: &OverrideRequest,
) -> ConfigResult<ResolvedExperiment> {
    let experiment_file = project.read(experiment_path)?;
    let experiment: Experiment = experiment_file.parse_validated()?;
    let experiment_dir = experiment_path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let name = experiment_path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();

    let pipeline_path = project.path_of(Catalog::Pipelines, &experiment.pipeline, &experiment_dir);
    if !pipeline_path.is_file() {
        return Err(ConfigError::single(
            experiment_file.origin_of(&FieldPath::from_dotted("pipeline")),
            Some(FieldPath::from_dotted("pipeline")),
            project.unknown(Catalog::Pipelines, &experiment.pipeline, &pipeline_path),
        ));
    }
    let pipeline_file = project.read(&pipeline_path)?;
    let pipeline: Pipeline = pipeline_file.parse_validated()?;

    let OverrideLayers { layers, profile_name, cluster } = override_layers(project, request)?;

    let composed = Settings::compose(experiment, pipeline);
    let settings = overrides::apply(&composed, &layers, "")?;

    // Blame each issue on the last override that wrote it, else on the file that wrote it.
    let blame = |issue: Issue| -> Diagnostic {
        let overridden = layers.iter().rev().find(|o| issue.path.starts_with(&o.path()));
        let origin = match overridden {
            Some(o) => o.origin.clone(),
            None => {
                let from_pipeline =
                    matches!(issue.path.0.first(), Some(Segment::Field(f)) if PIPELINE_FIELDS.contains(&f.as_str()));
                if from_pipeline {
                    pipeline_file.origin_of(&issue.path)
                } else {
                    experiment_file.origin_of(&issue.path)
                }
            }
        };
        Diagnostic { origin, path: Some(issue.path), message: issue.message }
    };
    let issues = settings.issues();
    if !issues.is_empty() {
        return Err(ConfigError { diagnostics: issues.into_iter().map(blame).collect() });
    }

    // Follow references. Problems in referenced files are located there; unknown names are
    // located where they were written.
    let mut references = Validator::new();
    let mut found = Referenced {
        project,
        robots: BTreeMap::new(),
        environments: BTreeMap::new(),
        methods: BTreeMap::new(),
        broken: Vec::new(),
    };
    let pipeline_dir = pipeline_path.parent().unwrap_or(Path::new(".")).to_path_buf();
    references.field("experts", |v| found.experts(v, &settings, &pipeline_dir));
    references.field("eval", |v| {
        v.field("suite", |v| found.eval_suite(v, &settings.eval.suite, &experiment_dir));
        v.field("robots", |v| found.eval_robots(v, &settings.eval.robots, &experiment_dir));
        v.field("methods", |v| found.eval_methods(v, &settings.eval.methods, &experiment_dir));
    });
    let shared_policies = found.shared_policies(&settings.eval.methods, &experiment_dir);
    found.teachers(&experiment_dir);
    let Referenced { robots, environments, methods, broken, .. } = found;

    let reference_errors = references.into_issues().into_iter().map(blame).collect::<Vec<_>>();
    if let Some(e) = ConfigError::merge(std::iter::once(ConfigError { diagnostics: reference_errors }).chain(broken)) {
        return Err(e);
    }

    Ok(ResolvedExperiment {
        experiment: name,
        profile: profile_name,
        overrides: layers.iter().map(|o| o.written.clone()).collect(),
        settings,
        robots,
        environments,
        methods,
        shared_policies,
        cluster,
    })
}

/// What an experiment's references resolve to (robots, environments, methods), and the problems
/// found in the files they name, each located in its own file.
struct Referenced<'a> {
    project: &'a Project,
    robots: BTreeMap<String, RobotFile>,
    environments: BTreeMap<String, EnvironmentFile>,
    methods: BTreeMap<String, Method>,
    broken: Vec<ConfigError>,
}

impl Referenced<'_> {
    /// The file `reference` names in `catalog`, or `None` with the problem recorded: an unknown
    /// name in `v`, where it was written; an unreadable file in `broken`.
    fn load(&mut self, catalog: Catalog, reference: &str, dir: &Path, v: &mut Validator) -> Option<SourceFile> {
        let path = self.project.path_of(catalog, reference, dir);
        if !path.is_file() {
            v.error(self.project.unknown(catalog, reference, &path));
            return None;
        }
        match self.project.read(&path) {
            Ok(file) => Some(file),
            Err(e) => {
                self.broken.push(e);
                None
            }
        }
    }

    /// `experts.groups[*].template` (each a template of its group) and `experts.grid`.
    fn experts(&mut self, v: &mut Validator, settings: &Settings, pipeline_dir: &Path) {
        v.field("groups", |v| {
            for (i, spec) in settings.experts.groups.iter().enumerate() {
                v.index(i, |v| {
                    v.field("template", |v| {
                        let Some(file) = self.load(Catalog::Robots, &spec.template, pipeline_dir, v) else { return };
                        match file.parse_validated::<RobotFile>() {
                            Ok(robot) => {
                                match robot.template_group() {
                                    Some(group) if group == spec.group => {}
                                    Some(group) => v.error(format!(
                                        "{:?} is a template of group {group:?}, but this expert trains {:?}",
                                        spec.template, spec.group
                                    )),
                                    None => v.error(format!(
                                        "{:?} is a single {} robot, not a template; experts train on \
                                     randomized embodiments, so name a QuadrupedTemplate or WheeledTemplate",
                                        spec.template,
                                        robot.variant_name()
                                    )),
                                }
                                self.robots.insert(spec.template.clone(), robot);
                            }
                            Err(e) => self.broken.push(e),
                        }
                    })
                });
            }
        });
        v.field("grid", |v| {
            let Some(file) = self.load(Catalog::Environments, &settings.experts.grid, pipeline_dir, v) else { return };
            match file.parse_validated::<EnvironmentFile>() {
                Ok(env @ EnvironmentFile::TrainingGrid(_)) => {
                    self.environments.insert(settings.experts.grid.clone(), env);
                }
                Ok(other) => {
                    v.error(format!("{:?} is a {}, not a TrainingGrid", settings.experts.grid, other.variant_name()))
                }
                Err(e) => self.broken.push(e),
            }
        });
    }

    /// `eval.suite`: an evaluation suite, with the grid or houses it names (located in its file).
    fn eval_suite(&mut self, v: &mut Validator, suite_name: &str, experiment_dir: &Path) {
        let Some(file) = self.load(Catalog::Environments, suite_name, experiment_dir, v) else { return };
        let suite = match file.parse_validated::<EnvironmentFile>() {
            Ok(s) => s,
            Err(e) => {
                self.broken.push(e);
                return;
            }
        };
        if !suite.is_evaluation_suite() {
            v.error(format!("{suite_name:?} is a {}, not an EvalSuite or HouseSuite", suite.variant_name()));
            return;
        }
        // What the suite itself refers to is located in the suite's file.
        let suite_dir = self.project.path_of(Catalog::Environments, suite_name, experiment_dir);
        let suite_dir = suite_dir.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut inner = Validator::new();
        match &suite {
            EnvironmentFile::EvalSuite(s) => inner.field("grid", |iv| {
                let path = self.project.path_of(Catalog::Environments, &s.grid, &suite_dir);
                match self.project.read(&path).and_then(|f| f.parse_validated::<EnvironmentFile>()) {
                    Ok(grid @ EnvironmentFile::TrainingGrid(_)) => {
                        if let EnvironmentFile::TrainingGrid(g) = &grid
                            && s.levels.max >= g.levels
                        {
                            let message = format!(
                                "levels.max ({}) must be below the grid's {} levels (0..={})",
                                s.levels.max,
                                g.levels,
                                g.levels.saturating_sub(1)
                            );
                            self.broken.push(
                                file.locate_issues(vec![Issue { path: FieldPath::from_dotted("levels.max"), message }])
                                    .expect("one issue"),
                            );
                        }
                        self.environments.insert(s.grid.clone(), grid);
                    }
                    Ok(other) => iv.error(format!("{:?} is a {}, not a TrainingGrid", s.grid, other.variant_name())),
                    Err(_) if !path.is_file() => iv.error(self.project.unknown(Catalog::Environments, &s.grid, &path)),
                    Err(e) => self.broken.push(e),
                }
            }),
            EnvironmentFile::HouseSuite(s) => inner.field("houses", |iv| {
                for (i, house) in s.houses.iter().enumerate() {
                    iv.index(i, |iv| {
                        let path = self.project.path_of(Catalog::Environments, house, &suite_dir);
                        match self.project.read(&path).and_then(|f| f.parse_validated::<EnvironmentFile>()) {
                            Ok(h) if h.is_house() => {
                                self.environments.insert(house.clone(), h);
                            }
                            Ok(other) => iv.error(format!(
                                "{house:?} is a {}, not a ProceduralHouse or MeshHouse",
                                other.variant_name()
                            )),
                            Err(_) if !path.is_file() => {
                                iv.error(self.project.unknown(Catalog::Environments, house, &path))
                            }
                            Err(e) => self.broken.push(e),
                        }
                    });
                }
            }),
            _ => {}
        }
        if let Some(e) = file.locate_issues(inner.into_issues()) {
            self.broken.push(e);
        }
        self.environments.insert(suite_name.to_string(), suite);
    }

    /// `eval.robots`: concrete robots, never templates.
    fn eval_robots(&mut self, v: &mut Validator, references: &[String], experiment_dir: &Path) {
        for (i, reference) in references.iter().enumerate() {
            v.index(i, |v| {
                let Some(file) = self.load(Catalog::Robots, reference, experiment_dir, v) else { return };
                match file.parse_validated::<RobotFile>() {
                    Ok(robot) if robot.template_group().is_some() => v.error(format!(
                        "{reference:?} is a template; evaluate concrete robots (a Quadruped, Wheeled or Urdf file)"
                    )),
                    Ok(robot) => {
                        self.robots.insert(reference.clone(), robot);
                    }
                    Err(e) => self.broken.push(e),
                }
            });
        }
    }

    /// `eval.methods`.
    fn eval_methods(&mut self, v: &mut Validator, references: &[String], experiment_dir: &Path) {
        for (i, reference) in references.iter().enumerate() {
            v.index(i, |v| match resolve_method(self.project, reference, experiment_dir) {
                Ok(method) => {
                    self.methods.insert(reference.clone(), method);
                }
                Err(MethodProblem::Unknown(message)) => v.error(message),
                Err(MethodProblem::Broken(e)) => self.broken.push(e),
            });
        }
    }

    /// An inference variant acts with its base's weights: the base is trained (once) for it.
    /// Returns each variant's base.
    fn shared_policies(&mut self, methods: &[String], experiment_dir: &Path) -> BTreeMap<String, String> {
        let mut shared_policies = BTreeMap::new();
        for m in methods {
            if let Some(base) = shared_policy_of(self.project, m, experiment_dir) {
                if !self.methods.contains_key(&base) {
                    match resolve_method(self.project, &base, experiment_dir) {
                        Ok(method) => {
                            self.methods.insert(base.clone(), method);
                        }
                        Err(MethodProblem::Broken(e)) => self.broken.push(e),
                        Err(MethodProblem::Unknown(_)) => continue,
                    }
                }
                shared_policies.insert(m.clone(), base);
            }
        }
        shared_policies
    }

    /// Teachers are trained too; checks what a student needs of its teacher.
    fn teachers(&mut self, experiment_dir: &Path) {
        let students: Vec<(String, Method)> =
            self.methods.iter().filter(|(_, m)| m.teacher().is_some()).map(|(n, m)| (n.clone(), m.clone())).collect();
        for (student, method) in students {
            let teacher = method.teacher().unwrap_or_default().to_string();
            let path = self.project.path_of(Catalog::Methods, &teacher, experiment_dir);
            let student_path = self.project.path_of(Catalog::Methods, &student, experiment_dir);
            let student_file = self.project.read(&student_path).ok();
            let at_teacher = |message: String| match &student_file {
                Some(f) => ConfigError::single(f.origin_of(&FieldPath::from_dotted("teacher")), None, message),
                None => ConfigError::single(
                    Origin::File { path: self.project.display(&student_path), position: None },
                    None,
                    message,
                ),
            };
            match resolve_method(self.project, &teacher, experiment_dir) {
                Ok(Method::DiffusionPolicy(dp)) => {
                    if let Method::ConsistencyPolicy(cp) = &method
                        && (cp.chunk_length != dp.chunk_length || cp.observation_steps != dp.observation_steps)
                    {
                        self.broken.push(at_teacher(format!(
                            "the student predicts {} actions from {} steps but its teacher {teacher:?} predicts {} \
                             from {}; make chunk_length and observation_steps match",
                            cp.chunk_length, cp.observation_steps, dp.chunk_length, dp.observation_steps
                        )));
                    }
                    self.methods.insert(teacher, Method::DiffusionPolicy(dp));
                }
                Ok(other) => self.broken.push(at_teacher(format!(
                    "the teacher {teacher:?} is a {}; a Consistency Policy distils a DiffusionPolicy",
                    other.variant_name()
                ))),
                Err(MethodProblem::Unknown(_)) => {
                    self.broken.push(at_teacher(self.project.unknown(Catalog::Methods, &teacher, &path)))
                }
                Err(MethodProblem::Broken(e)) => self.broken.push(e),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::closest;

    #[test]
    fn suggests_a_close_name_and_nothing_for_a_far_one() {
        let known = vec!["anymal_b".to_string(), "go2".to_string(), "jackal".to_string()];
        assert_eq!(closest("go3", &known), Some("go2"));
        assert_eq!(closest("jackle", &known), Some("jackal"));
        assert_eq!(closest("turtlebot", &known), None);
    }
}
