//! `xnav-bench`: the command line of xnav. Parsing arguments and printing live here; running
//! experiments is `xnav-run`, everything below it `xnav-learn`, `xnav-data` and `xnav-core`.

mod benches;
mod cli;
mod commands;
mod dataset;
mod error;
mod inspect;
mod physics_bench;
mod pipeline;
mod requests;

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
