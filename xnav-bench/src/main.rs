//! `xnav-bench`: the command line of xnav. Parsing arguments and printing live here; everything
//! else is in `xnav-core`.

mod commands;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Cross-embodiment navigation experiments, from RON files to SR/SPL tables.
#[derive(Debug, Parser)]
#[command(name = "xnav-bench", version, about, propagate_version = true)]
pub struct Cli {
    /// Project folder holding robots/, environments/ and experiments/ [default: the nearest such
    /// folder at or above the current directory]
    #[arg(long, global = true, value_name = "DIR")]
    pub root: Option<PathBuf>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run an experiment's whole pipeline and write its tables under results/
    Run(RunArgs),
    /// Check config files: syntax, types, cross-field rules and references
    Validate(ValidateArgs),
    /// List the names in a catalog folder, one per line
    List(ListArgs),
    /// Inspect resolved configuration
    Config {
        #[command(subcommand)]
        command: ConfigCommand,
    },
}

/// An experiment and the overrides applied to it.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// Experiment file (experiments/table3.ron) or name (table3)
    pub experiment: String,
    /// Named profile of overrides from experiments/profiles/ (smoke, cpu, paper) or a path to one
    #[arg(long, value_name = "PROFILE")]
    pub profile: Option<String>,
    /// Override one setting, after the profile and XNAV_… variables: key.path=value (repeatable)
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Print the plan of jobs and stop
    #[arg(long)]
    pub dry_run: bool,
    /// Worker threads [default: all cores]
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Folder that receives <experiment>/<profile>/ [default: results/ in the project]
    #[arg(long, value_name = "DIR")]
    pub results: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// RON files to check
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum ListWhat {
    Robots,
    Environments,
    Methods,
    Experiments,
    Profiles,
    Pipelines,
}

#[derive(Debug, Args)]
pub struct ListArgs {
    /// What to list
    pub what: ListWhat,
}

#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Print an experiment fully resolved (pipeline inlined, overrides applied, every referenced
    /// robot, environment and method included) as RON
    Show(ExperimentArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match commands::dispatch(cli) {
        Ok(code) => code,
        Err(error) => {
            for line in error.to_string().lines() {
                eprintln!("error: {line}");
            }
            ExitCode::FAILURE
        }
    }
}
