//! What every command starts from: the experiment resolved, a robot file loaded, the
//! simulation settings with the command line's changes, an expert group's setup.

use std::path::{Path, PathBuf};

use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::experiment::{Pipeline, Simulation};
use xnav_core::config::robot::{RobotFile, RobotGroup};
use xnav_core::config::{Catalog, OverrideRequest, Project, ResolvedExperiment, resolve_experiment};
use xnav_core::model_error::ModelError;
use xnav_core::robot::{RobotModel, model_of};
use xnav_learn::ppo::train::ExpertSetup;

use crate::error::RunError;
use crate::request::ExperimentRequest;

/// The experiment's file: a path when one exists, else a name in experiments/.
pub fn experiment_path(project: &Project, reference: &str) -> Result<PathBuf, RunError> {
    let as_path = PathBuf::from(reference);
    if as_path.is_file() {
        return Ok(as_path);
    }
    let by_name = project.folder(Catalog::Experiments).join(format!("{reference}.ron"));
    if by_name.is_file() {
        return Ok(by_name);
    }
    Err(RunError::Usage(format!(
        "no experiment {reference:?}: neither a file nor a name in {}; known experiments: {}",
        project.display(&project.folder(Catalog::Experiments)).display(),
        project.list(Catalog::Experiments).join(", ")
    )))
}

/// The experiment of `args`, resolved with its profile and overrides; an override that a more
/// specific setting outranks is reported on stderr.
pub fn resolve(project: &Project, args: &ExperimentRequest) -> Result<ResolvedExperiment, RunError> {
    let path = experiment_path(project, &args.experiment)?;
    let request = OverrideRequest::from_process(args.profile.clone(), args.set.clone());
    let resolved = resolve_experiment(project, &path, &request)?;
    for warning in xnav_core::config::resolve::outranked_overrides(&resolved, &request) {
        say!("{warning}");
    }
    Ok(resolved)
}

/// A robot file by path or name, parsed and checked.
pub fn load_robot(project: &Project, reference: &str) -> Result<(String, RobotFile, PathBuf), RunError> {
    let path = if Path::new(reference).is_file() {
        PathBuf::from(reference)
    } else {
        project.path_of(Catalog::Robots, reference, Path::new(""))
    };
    let file = project.read(&path)?;
    let robot: RobotFile = file.parse_validated()?;
    let name = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    Ok((name, robot, dir))
}

/// A robot file by path or name, and its model (a template's nominal robot), warnings printed.
pub fn load_robot_model(project: &Project, reference: &str) -> Result<(RobotFile, RobotModel), RunError> {
    let (name, file, dir) = load_robot(project, reference)?;
    let (model, warnings) =
        model_of(&name, &file, &dir).map_err(|source| ModelError::Robot { robot: reference.to_string(), source })?;
    for w in warnings {
        say!("warning: {reference}: {w}");
    }
    Ok((file, model))
}

/// The pipeline's simulation settings with `sets` (`field=value`, the value as JSON or else a
/// bare word such as a variant name) applied and checked.
pub fn simulation_of(project: &Project, pipeline: &str, sets: &[String]) -> Result<Simulation, RunError> {
    let path = project.path_of(Catalog::Pipelines, pipeline, Path::new(""));
    let parsed: Pipeline = project.read(&path)?.parse_validated()?;
    with_simulation_sets(parsed.simulation, sets)
}

/// `settings` with `sets` (`field=value`) applied and checked.
pub fn with_simulation_sets(settings: Simulation, sets: &[String]) -> Result<Simulation, RunError> {
    if sets.is_empty() {
        return Ok(settings);
    }
    let mut value = serde_json::to_value(settings).expect("settings serialize");
    for set in sets {
        let (field, raw) = set
            .split_once('=')
            .ok_or_else(|| RunError::Usage(format!("--set {set:?}: expected FIELD=VALUE, e.g. solver_iterations=1")))?;
        let parsed = serde_json::from_str(raw).unwrap_or_else(|_| serde_json::Value::String(raw.to_string()));
        value[field.trim()] = parsed;
    }
    let settings: Simulation = serde_json::from_value(value)
        .map_err(|e| RunError::Usage(format!("--set {}: simulation: {e}", sets.join(" --set "))))?;
    let issues = xnav_core::config::Validate::issues(&settings);
    if let Some(first) = issues.first() {
        let all: Vec<String> = issues.iter().map(|i| format!("simulation.{}: {}", i.path, i.message)).collect();
        return Err(RunError::Usage(format!("--set {}: {}", first.path, all.join("; "))));
    }
    Ok(settings)
}

/// The expert setup of one group of a resolved experiment.
pub fn expert_setup(
    resolved: &xnav_core::config::ResolvedExperiment,
    group: RobotGroup,
    threads: usize,
    backend: &str,
) -> Result<ExpertSetup, RunError> {
    let settings = &resolved.settings;
    let spec = settings.experts.groups.iter().find(|g| g.group == group).ok_or_else(|| {
        RunError::Usage(format!(
            "the experiment trains no {} expert (it trains: {})",
            group.snake_name(),
            settings.experts.groups.iter().map(|g| g.group.snake_name()).collect::<Vec<_>>().join(", ")
        ))
    })?;
    let EnvironmentFile::TrainingGrid(grid) = &resolved.environments[&settings.experts.grid] else {
        return Err(RunError::Usage(format!("experts.grid {:?} is not a TrainingGrid", settings.experts.grid)));
    };
    if let Some(bad) = spec.eval_levels.iter().find(|l| **l >= grid.levels) {
        return Err(RunError::Usage(format!(
            "experts.groups: eval level {bad} does not exist (the grid has levels 0..{})",
            grid.levels - 1
        )));
    }
    Ok(ExpertSetup {
        settings: settings.clone(),
        group,
        template_name: spec.template.clone(),
        template: resolved.robots[&spec.template].clone(),
        grid: grid.clone(),
        threads,
        device: xnav_learn::device::device(backend)?,
        locomotion: None,
    })
}

/// The cores this process may use.
pub fn all_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The profile a resolved experiment runs under; `paper` when none was asked for.
pub fn profile_name(resolved: &ResolvedExperiment) -> String {
    resolved.profile.clone().unwrap_or_else(|| "paper".into())
}

/// This process's command line as a user would retype it, for the records.
pub fn command_line() -> String {
    format!("xnav-bench {}", std::env::args().skip(1).collect::<Vec<_>>().join(" "))
}

/// A job whose output several experiments share.
#[derive(Debug, Clone, Copy)]
pub enum SharedJob<'a> {
    /// A group's expert.
    Expert(RobotGroup),
    /// The demonstrations.
    Demonstrations,
    /// A student method's policy.
    Policy(&'a str),
}

/// `resolved` narrowed to what a shared job's key covers, for the configuration it records
/// (`resolved.ron`, `demonstrations.json`): no evaluated robots or methods but the job's own, no
/// suite, no description, none of the overrides of `eval`. Another experiment that reuses or
/// reruns the job therefore records the same configuration, and the runner can still plan the
/// job from it to adopt its output.
pub fn narrowed_to(resolved: &ResolvedExperiment, job: SharedJob) -> ResolvedExperiment {
    let mut r = resolved.clone();
    let own: Vec<String> = match job {
        SharedJob::Policy(m) => std::iter::once(m.to_string())
            .chain(resolved.methods.get(m).and_then(|x| x.teacher()).map(str::to_string))
            .collect(),
        SharedJob::Expert(_) | SharedJob::Demonstrations => Vec::new(),
    };
    r.experiment = match job {
        SharedJob::Expert(group) => format!("expert/{}", group.snake_name()),
        SharedJob::Demonstrations => "demonstrations".into(),
        SharedJob::Policy(m) => format!("policy/{m}"),
    };
    r.settings.description = String::new();
    // The policy's own method plans its job (and its teacher's, through `methods`).
    r.settings.eval.methods = own.first().cloned().into_iter().collect();
    r.settings.eval.robots = Vec::new();
    let templates: Vec<&String> = resolved.settings.experts.groups.iter().map(|g| &g.template).collect();
    r.robots.retain(|name, _| templates.contains(&name));
    r.environments.retain(|name, _| *name == resolved.settings.experts.grid);
    r.methods.retain(|name, _| own.contains(name));
    r.shared_policies.clear();
    // A policy's on-policy rounds are a job of their own (`on_policy/<method>`).
    r.settings.distillation.on_policy_by_method.clear();
    r.overrides.retain(|o| !(o.contains(": eval.") || o.contains("--set eval.") || o.contains("XNAV_EVAL__")));
    // Unless an expert navigates on learned locomotion, nothing of these jobs reads the
    // locomotion layer (issue 45): it then stays out of what they record, so adding or tuning it
    // re-runs none of them and changes none of their outputs.
    if !resolved.settings.experts.groups.iter().any(|g| g.learned_locomotion.is_some()) {
        r.settings.locomotion = None;
        r.overrides.retain(|o| {
            !(o.contains(": locomotion.") || o.contains("--set locomotion.") || o.contains("XNAV_LOCOMOTION__"))
        });
    }
    r
}

/// The resolved experiment a run or a training wrote to `path` (`resolved.ron`).
pub fn read_resolved(path: &Path) -> Result<ResolvedExperiment, RunError> {
    let text = std::fs::read_to_string(path).map_err(|error| RunError::Io { path: path.to_path_buf(), error })?;
    xnav_core::config::ron_options()
        .from_str(&text)
        .map_err(|e| RunError::RunFile { path: path.to_path_buf(), message: format!("not a resolved experiment: {e}") })
}
