//! `dispatch`: each command to the function that does it.

use std::process::ExitCode;

use xnav_core::config::Project;

use crate::cli::{Cli, Command, ConfigCommand, EnvCommand, SensorCommand, TrainCommand};
use crate::error::CliError;
use crate::{benches, dataset, inspect, pipeline};

pub fn dispatch(cli: Cli) -> Result<ExitCode, CliError> {
    let project = || -> Result<Project, CliError> {
        match &cli.root {
            Some(root) => Ok(Project::at(root)),
            None => Ok(Project::discover(&std::env::current_dir().unwrap_or_default())?),
        }
    };
    match &cli.command {
        Command::Validate(args) => inspect::validate(args, cli.root.as_deref()),
        Command::List(args) => inspect::list(&project()?, args.what),
        Command::Config { command: ConfigCommand::Show(args) } => inspect::config_show(&project()?, args),
        Command::Run(args) => pipeline::run(&project()?, args),
        Command::Report(args) => pipeline::report(args),
        Command::Replicates(args) => pipeline::replicates(args),
        Command::Verify(args) => pipeline::verify(&project()?, args),
        Command::Export(args) => pipeline::export(args),
        Command::Evaluate(args) => pipeline::evaluate(&project()?, args),
        Command::Status(args) => pipeline::status(args),
        Command::RunJob(args) => pipeline::run_job(args),
        Command::Robot { command } => inspect::robot(&project()?, command),
        Command::Bench { command } => benches::bench(&project()?, command),
        Command::Task { command } => inspect::task(&project()?, command),
        Command::Train { command: TrainCommand::Expert(args) } => pipeline::train_expert(&project()?, args),
        Command::Train { command: TrainCommand::Locomotion(args) } => pipeline::train_locomotion(&project()?, args),
        Command::Train { command: TrainCommand::Policy(args) } => pipeline::train_policy(&project()?, args),
        Command::Collect(args) => pipeline::collect(&project()?, args),
        Command::Dataset { command } => dataset::dataset(command),
        Command::Env { command: EnvCommand::Render { field, radius, out } } => {
            inspect::env_render(&project()?, field, *radius, out)
        }
        Command::Env { command: EnvCommand::House { house, out } } => inspect::env_house(&project()?, house, out),
        Command::Sensor { command: SensorCommand::Render { robot, field, pipeline, out } } => {
            inspect::sensor_render(&project()?, robot, field, pipeline, out)
        }
    }
}
