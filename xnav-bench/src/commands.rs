//! One function per command.

use std::fmt;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use xnav_core::config::{
    AnyConfig, Catalog, ConfigError, FileKind, OverrideRequest, Project, ResolvedExperiment, resolve_experiment,
    to_ron_string,
};
use xnav_core::fsutil::write_atomic;

use crate::{Cli, Command, ConfigCommand, ExperimentArgs, ListWhat, RunArgs, ValidateArgs};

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

pub fn dispatch(cli: Cli) -> Result<ExitCode, CliError> {
    let project = || -> Result<Project, CliError> {
        match &cli.root {
            Some(root) => Ok(Project::at(root)),
            None => Ok(Project::discover(&std::env::current_dir().unwrap_or_default())?),
        }
    };
    match &cli.command {
        Command::Validate(args) => validate(args, cli.root.as_deref()),
        Command::List(args) => list(&project()?, args.what),
        Command::Config { command: ConfigCommand::Show(args) } => config_show(&project()?, args),
        Command::Run(args) => run(&project()?, args),
    }
}

/// The project a file belongs to: `--root`, else the nearest project above the file.
fn project_of(file: &Path, root: Option<&Path>) -> Option<Project> {
    match root {
        Some(r) => Some(Project::at(r)),
        None => Project::discover(file).ok(),
    }
}

fn validate(args: &ValidateArgs, root: Option<&Path>) -> Result<ExitCode, CliError> {
    let mut failed = 0usize;
    for path in &args.files {
        match validate_one(path, root) {
            Ok(summary) => println!("ok  {}  {summary}", path.display()),
            Err(e) => {
                failed += 1;
                for line in e.to_string().lines() {
                    eprintln!("error: {line}");
                }
            }
        }
    }
    let total = args.files.len();
    if failed == 0 {
        println!("{total} file(s) valid");
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("{failed} of {total} file(s) invalid");
        Ok(ExitCode::FAILURE)
    }
}

/// Checks one file on its own and, for files that refer to others, that the references resolve.
fn validate_one(path: &Path, root: Option<&Path>) -> Result<String, ConfigError> {
    let project = project_of(path, root);
    let display = xnav_core::config::load::display_path(path, project.as_ref().map(|p| p.root.as_path()));
    let file = xnav_core::config::SourceFile::read(path, display)?;
    let kind = FileKind::detect(&file, path)?;
    let parsed = AnyConfig::parse(&file, kind)?;
    let mut summary = parsed.summary();
    if let Some(project) = &project {
        match &parsed {
            AnyConfig::Experiment(_) => {
                resolve_experiment(project, path, &OverrideRequest::default())?;
                summary.push_str(", references resolved");
            }
            AnyConfig::Method(_) => {
                let name = path.to_string_lossy().to_string();
                match xnav_core::config::resolve::resolve_method(project, &name, Path::new("")) {
                    Ok(_) => {}
                    Err(xnav_core::config::resolve::MethodProblem::Broken(e)) => return Err(e),
                    Err(xnav_core::config::resolve::MethodProblem::Unknown(message)) => {
                        return Err(ConfigError::in_file(file.display_path.clone(), None, message));
                    }
                }
            }
            AnyConfig::Profile(_) => {
                // A profile must apply to every experiment of the project.
                let profile = path.to_string_lossy().to_string();
                let experiments = project.list(Catalog::Experiments);
                for name in &experiments {
                    let experiment = project.folder(Catalog::Experiments).join(format!("{name}.ron"));
                    let request = OverrideRequest { profile: Some(profile.clone()), ..Default::default() };
                    resolve_experiment(project, &experiment, &request)?;
                }
                summary.push_str(&format!(", applies to {} experiment(s)", experiments.len()));
            }
            _ => {}
        }
    }
    Ok(summary)
}

fn list(project: &Project, what: ListWhat) -> Result<ExitCode, CliError> {
    let catalog = match what {
        ListWhat::Robots => Catalog::Robots,
        ListWhat::Environments => Catalog::Environments,
        ListWhat::Methods => Catalog::Methods,
        ListWhat::Experiments => Catalog::Experiments,
        ListWhat::Profiles => Catalog::Profiles,
        ListWhat::Pipelines => Catalog::Pipelines,
    };
    for name in project.list(catalog) {
        println!("{name}");
    }
    Ok(ExitCode::SUCCESS)
}

/// The experiment's file: a path when one exists, else a name in experiments/.
fn experiment_path(project: &Project, reference: &str) -> Result<PathBuf, CliError> {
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

fn resolve(project: &Project, args: &ExperimentArgs) -> Result<ResolvedExperiment, CliError> {
    let path = experiment_path(project, &args.experiment)?;
    let request = OverrideRequest::from_process(args.profile.clone(), args.set.clone());
    Ok(resolve_experiment(project, &path, &request)?)
}

fn config_show(project: &Project, args: &ExperimentArgs) -> Result<ExitCode, CliError> {
    let resolved = resolve(project, args)?;
    println!("{}", to_ron_string(&resolved));
    Ok(ExitCode::SUCCESS)
}

/// The stages of a run, in order, with how many jobs each has for this experiment.
fn plan(resolved: &ResolvedExperiment) -> Vec<(&'static str, Vec<String>)> {
    let s = &resolved.settings;
    let experts: Vec<String> = s.experts.groups.iter().map(|g| format!("expert {}", g.group.snake_name())).collect();
    let demos: Vec<String> = s.experts.groups.iter().map(|g| format!("demonstrations {}", g.group.snake_name())).collect();
    let policies: Vec<String> = resolved.methods.keys().map(|m| format!("policy {m}")).collect();
    let mut evals = Vec::new();
    for method in &s.eval.methods {
        for robot in &s.eval.robots {
            evals.push(format!("evaluate {method} on {robot} ({} trials)", s.eval.trials_per_robot));
        }
    }
    vec![
        ("train experts", experts),
        ("collect demonstrations", demos),
        ("train policies", policies),
        ("evaluate", evals),
        ("report", vec![format!("{} tables (Markdown, CSV, LaTeX)", resolved.experiment)]),
    ]
}

fn run(project: &Project, args: &RunArgs) -> Result<ExitCode, CliError> {
    if args.jobs == Some(0) {
        return Err(CliError::Usage("--jobs must be at least 1".into()));
    }
    let resolved = resolve(project, &args.experiment)?;
    let profile = resolved.profile.clone().unwrap_or_else(|| "paper".into());
    let results = args.results.clone().unwrap_or_else(|| project.root.join("results"));
    let out_dir = results.join(&resolved.experiment).join(&profile);
    let stages = plan(&resolved);

    println!("experiment {} (profile {profile}): {}", resolved.experiment, resolved.settings.description);
    for (stage, jobs) in &stages {
        println!("  {stage}: {} job(s)", jobs.len());
        if args.dry_run {
            for job in jobs {
                println!("    - {job}");
            }
        }
    }
    if args.dry_run {
        return Ok(ExitCode::SUCCESS);
    }

    let resolved_path = out_dir.join("resolved.ron");
    write_atomic(&resolved_path, to_ron_string(&resolved).as_bytes())
        .map_err(|error| CliError::Io { path: resolved_path.clone(), error })?;
    println!("resolved config written to {}", project.display(&resolved_path).display());
    println!(
        "stopped after resolving the configuration: this build of xnav-bench has no simulator, \
         learner or evaluator yet, so nothing was trained or evaluated and no table was written"
    );
    Ok(ExitCode::SUCCESS)
}
