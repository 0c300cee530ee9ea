//! What every command starts from: the experiment resolved, a robot file loaded, the
//! simulation settings with the command line's changes, an expert group's setup.

use std::path::{Path, PathBuf};

use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::experiment::{Pipeline, Simulation};
use xnav_core::config::robot::{RobotFile, RobotGroup};
use xnav_core::config::{Catalog, OverrideRequest, Project, ResolvedExperiment, resolve_experiment};
use xnav_core::robot::{RobotModel, model_of};
use xnav_learn::ppo::train::ExpertSetup;

use crate::cli::{ExperimentArgs, Group};
use crate::error::CliError;

/// The experiment's file: a path when one exists, else a name in experiments/.
pub(crate) fn experiment_path(project: &Project, reference: &str) -> Result<PathBuf, CliError> {
    let as_path = PathBuf::from(reference);
    if as_path.is_file() {
        return Ok(as_path);
    }
    let by_name = project.folder(Catalog::Experiments).join(format!("{reference}.ron"));
    if by_name.is_file() {
        return Ok(by_name);
    }
    Err(CliError::Usage(format!(
        "no experiment {reference:?}: neither a file nor a name in {}; known experiments: {}",
        project.display(&project.folder(Catalog::Experiments)).display(),
        project.list(Catalog::Experiments).join(", ")
    )))
}

pub(crate) fn resolve(project: &Project, args: &ExperimentArgs) -> Result<ResolvedExperiment, CliError> {
    let path = experiment_path(project, &args.experiment)?;
    let request = OverrideRequest::from_process(args.profile.clone(), args.set.clone());
    let resolved = resolve_experiment(project, &path, &request)?;
    for warning in xnav_core::config::resolve::outranked_overrides(&resolved, &request) {
        eprintln!("{warning}");
    }
    Ok(resolved)
}

/// A robot file by path or name, parsed and checked.
pub(crate) fn load_robot(project: &Project, reference: &str) -> Result<(String, RobotFile, PathBuf), CliError> {
    let path = if Path::new(reference).is_file() { PathBuf::from(reference) } else { project.path_of(Catalog::Robots, reference, Path::new("")) };
    let file = project.read(&path)?;
    let robot: RobotFile = file.parse_validated()?;
    let name = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    Ok((name, robot, dir))
}

/// A robot file by path or name, and its model (a template's nominal robot), warnings printed.
pub(crate) fn load_robot_model(project: &Project, reference: &str) -> Result<(RobotFile, RobotModel), CliError> {
    let (name, file, dir) = load_robot(project, reference)?;
    let (model, warnings) = model_of(&name, &file, &dir).map_err(|e| CliError::Usage(format!("{reference}: {e}")))?;
    for w in warnings {
        eprintln!("warning: {reference}: {w}");
    }
    Ok((file, model))
}

/// The pipeline's simulation settings with `sets` (`field=value`, the value as JSON or else a
/// bare word such as a variant name) applied and checked.
pub(crate) fn simulation_of(project: &Project, pipeline: &str, sets: &[String]) -> Result<Simulation, CliError> {
    let path = project.path_of(Catalog::Pipelines, pipeline, Path::new(""));
    let parsed: Pipeline = project.read(&path)?.parse_validated()?;
    with_simulation_sets(parsed.simulation, sets)
}

pub(crate) fn with_simulation_sets(settings: Simulation, sets: &[String]) -> Result<Simulation, CliError> {
    if sets.is_empty() {
        return Ok(settings);
    }
    let mut value = serde_json::to_value(settings).expect("settings serialize");
    for set in sets {
        let (field, raw) = set.split_once('=').ok_or_else(|| CliError::Usage(format!("--set {set:?}: expected FIELD=VALUE, e.g. solver_iterations=1")))?;
        let parsed = serde_json::from_str(raw).unwrap_or_else(|_| serde_json::Value::String(raw.to_string()));
        value[field.trim()] = parsed;
    }
    let settings: Simulation = serde_json::from_value(value).map_err(|e| CliError::Usage(format!("--set {}: simulation: {e}", sets.join(" --set "))))?;
    let issues = xnav_core::config::Validate::issues(&settings);
    if let Some(first) = issues.first() {
        let all: Vec<String> = issues.iter().map(|i| format!("simulation.{}: {}", i.path, i.message)).collect();
        return Err(CliError::Usage(format!("--set {}: {}", first.path, all.join("; "))));
    }
    Ok(settings)
}

pub(crate) fn group_of(group: Group) -> RobotGroup {
    match group {
        Group::Wheeled => RobotGroup::Wheeled,
        Group::SmallQuad => RobotGroup::SmallQuad,
        Group::LargeQuad => RobotGroup::LargeQuad,
    }
}

/// The expert setup of one group of a resolved experiment.
pub(crate) fn expert_setup(resolved: &xnav_core::config::ResolvedExperiment, group: RobotGroup, threads: usize, backend: &str) -> Result<ExpertSetup, CliError> {
    let settings = &resolved.settings;
    let spec = settings.experts.groups.iter().find(|g| g.group == group).ok_or_else(|| {
        CliError::Usage(format!("the experiment trains no {} expert (it trains: {})", group.snake_name(), settings.experts.groups.iter().map(|g| g.group.snake_name()).collect::<Vec<_>>().join(", ")))
    })?;
    let EnvironmentFile::TrainingGrid(grid) = &resolved.environments[&settings.experts.grid] else {
        return Err(CliError::Usage(format!("experts.grid {:?} is not a TrainingGrid", settings.experts.grid)));
    };
    if let Some(bad) = spec.eval_levels.iter().find(|l| **l >= grid.levels) {
        return Err(CliError::Usage(format!("experts.groups: eval level {bad} does not exist (the grid has levels 0..{})", grid.levels - 1)));
    }
    Ok(ExpertSetup {
        settings: settings.clone(),
        group,
        template_name: spec.template.clone(),
        template: resolved.robots[&spec.template].clone(),
        grid: grid.clone(),
        threads,
        device: xnav_learn::device::device(backend).map_err(CliError::Usage)?,
    })
}

pub(crate) fn all_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
