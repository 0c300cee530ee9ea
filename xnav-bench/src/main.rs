//! `xnav-bench`: the command line of xnav. Parsing arguments and printing live here; everything
//! else is in `xnav-core`.

mod artifacts;
mod claims;
mod cli;
mod commands;
mod error;
mod jobs;
mod physics_bench;
mod progress;
mod runner;
mod setup;
mod slurm;
mod student;
mod train;

use std::process::ExitCode;

use clap::Parser;

use cli::Cli;

fn main() -> ExitCode {
    xnav_core::numerics::flush_subnormals_everywhere();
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
