//! The pipeline's commands: `run`, `run-job`, `status`, `report`, `replicates`, `verify`, `train expert`,
//! `collect` and `train policy`. Each calls `xnav-run` and prints what it returns.

use std::path::PathBuf;
use std::process::ExitCode;

use xnav_core::config::Project;
use xnav_learn::ppo::run::Outcome;
use xnav_run::runner::RunOutcome;
use xnav_run::students::{PolicyRequest, PolicyTraining};

use crate::cli::{
    CollectArgs, EvaluateArgs, ExportArgs, ReplicatesArgs, ReportArgs, RunArgs, RunJobArgs, StatusArgs,
    TrainExpertArgs, TrainPolicyArgs, VerifyArgs,
};
use crate::error::CliError;

fn print_run(project: &Project, outcome: RunOutcome) -> ExitCode {
    match outcome {
        RunOutcome::Finished { markdown, run_dir, wall_s } => {
            println!("{markdown}");
            eprintln!(
                "tables, trials, trajectories and manifest in {} ({wall_s:.1} s)",
                project.display(&run_dir).display()
            );
        }
        RunOutcome::JobFinished => {}
        RunOutcome::Planned(jobs) => {
            for job in &jobs {
                let estimate = match (job.decision, job.estimate) {
                    (xnav_run::jobs::Decision::Reuse, _) => String::new(),
                    (_, Some((seconds, source))) => format!("  ~{} ({source})", minutes(seconds)),
                    (_, None) => "  ~? (never run here)".into(),
                };
                println!(
                    "{:<8} {:<36} key {}  after [{}]{estimate}",
                    format!("{:?}", job.decision).to_lowercase(),
                    job.id,
                    job.key,
                    job.after.join(", ")
                );
            }
            let pending: Vec<_> = jobs.iter().filter(|j| j.decision != xnav_run::jobs::Decision::Reuse).collect();
            let known: f64 = pending.iter().filter_map(|j| j.estimate.map(|e| e.0)).sum();
            let unknown = pending.iter().filter(|j| j.estimate.is_none()).count();
            if !pending.is_empty() {
                println!(
                    "estimated: {} of work one job after another, from the times recorded here{}",
                    minutes(known),
                    if unknown > 0 { format!(", plus {unknown} jobs never run here") } else { String::new() }
                );
            }
        }
        RunOutcome::Submitted { scripts, markdown } => {
            for (path, text) in scripts {
                println!("# {}\n{text}", path.display());
            }
            if let Some(markdown) = markdown {
                println!("{markdown}");
            }
        }
    }
    ExitCode::SUCCESS
}

pub fn run(project: &Project, args: &RunArgs) -> Result<ExitCode, CliError> {
    Ok(print_run(project, xnav_run::runner::run(project, &args.request())?))
}

/// One job of a planned run: it prints nothing but its progress (the report job writes the
/// tables).
pub fn run_job(args: &RunJobArgs) -> Result<ExitCode, CliError> {
    xnav_run::runner::run_job(&args.run_dir, &args.job, args.threads)?;
    Ok(ExitCode::SUCCESS)
}

pub fn status(args: &StatusArgs) -> Result<ExitCode, CliError> {
    let status = xnav_run::runner::status(&args.run_dir)?;
    if args.json {
        println!("{}", serde_json::to_string(&status).expect("serializes"));
    } else {
        for r in &status.jobs {
            let slurm = r.slurm_job.as_ref().map(|id| format!(" [slurm {id}]")).unwrap_or_default();
            let log = if r.state == "failed" {
                r.log.as_ref().map(|l| format!(" (log {})", l.display())).unwrap_or_default()
            } else {
                String::new()
            };
            println!("{:<8} {:<36} {}{slurm}{log}", r.state, r.job, r.detail);
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn report(args: &ReportArgs) -> Result<ExitCode, CliError> {
    let (markdown, comparison) = xnav_run::report::report(&args.run_dir, args.partial, args.paper.as_deref())?;
    println!("{markdown}");
    if let Some(comparison) = comparison {
        println!("{comparison}");
    }
    Ok(ExitCode::SUCCESS)
}

/// Prints a table's cells over replicates of its students; writes nothing.
pub fn replicates(args: &ReplicatesArgs) -> Result<ExitCode, CliError> {
    let (layout, cells) = xnav_run::report::replicates(&args.run_dirs, args.partial)?;
    if args.json {
        #[derive(serde::Serialize)]
        struct Report<'a> {
            table: &'a str,
            runs: &'a [PathBuf],
            cells: &'a [xnav_data::replicates::ReplicateCell],
        }
        println!(
            "{}",
            serde_json::to_string(&Report { table: &layout.table, runs: &args.run_dirs, cells: &cells })
                .expect("serializes")
        );
    } else {
        let names: Vec<String> = args
            .run_dirs
            .iter()
            .map(|d| d.file_name().map_or_else(|| d.display().to_string(), |n| n.to_string_lossy().into_owned()))
            .collect();
        println!("{}", xnav_data::replicates::replicates_markdown(&layout, &names, &cells));
    }
    Ok(ExitCode::SUCCESS)
}

/// Succeeds when every recorded file under the folder is as written.
pub fn evaluate(project: &xnav_core::config::Project, args: &EvaluateArgs) -> Result<ExitCode, CliError> {
    let request = xnav_run::evaluate_policy::EvaluateRequest {
        policy: args.policy.clone(),
        robot: args.robot.clone(),
        trials: args.trials,
        suite: args.suite.clone(),
        threads: args.threads,
    };
    match xnav_run::evaluate_policy::evaluate_policy(project, &request)? {
        xnav_run::runner::RunOutcome::Finished { markdown, run_dir, wall_s } => {
            if args.json {
                println!("{}", serde_json::json!({ "run_dir": run_dir, "markdown": markdown, "wall_s": wall_s }));
            } else {
                println!("{markdown}");
                println!("trial records, tables and pictures in {}", run_dir.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        _ => Err(CliError::Usage("evaluate: the run did not finish here".into())),
    }
}

pub fn export(args: &ExportArgs) -> Result<ExitCode, CliError> {
    let report = xnav_run::export::export(&args.policy, &args.out)?;
    if args.json {
        println!("{}", serde_json::to_string(&report).expect("serializes"));
    } else {
        for file in &report.files {
            println!("wrote {}", file.display());
        }
        println!(
            "{} exported, with {} recorded inputs and xnav's outputs for them in sample.json; check them with \
             python3 python/xnav_policy.py --check {}",
            report.method,
            report.samples,
            args.out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub fn verify(project: &xnav_core::config::Project, args: &VerifyArgs) -> Result<ExitCode, CliError> {
    if let Some(count) = args.rerun {
        let scratch = std::env::temp_dir().join(format!("xnav-verify-rerun-{}", std::process::id()));
        let threads = args.threads.unwrap_or_else(xnav_run::setup::all_cores);
        let report = xnav_run::audit::rerun_cells(project, &args.results, count, args.seed, threads, &scratch)?;
        let _ = std::fs::remove_dir_all(&scratch);
        if args.json {
            println!("{}", serde_json::to_string(&report).expect("serializes"));
        } else {
            for d in &report.differences {
                println!("{} trial {}: {} committed {} rerun {}", d.cell, d.trial, d.field, d.committed, d.rerun);
            }
            for cell in &report.stale_cells {
                println!(
                    "{cell}: stale: the run's plan at HEAD does not make this committed cell (other settings, or a \
                        later run left it out)"
                );
            }
            println!(
                "reran {} cells ({}), {} trials: {} differences, {} stale cells",
                report.cells.len(),
                report.cells.join(", "),
                report.trials,
                report.differences.len(),
                report.stale_cells.len()
            );
        }
        return Ok(if report.ok { ExitCode::SUCCESS } else { ExitCode::FAILURE });
    }
    let report = xnav_run::artifacts::verify(&args.results)?;
    if args.json {
        println!("{}", serde_json::to_string(&report).expect("serializes"));
    } else {
        for job in &report.checked {
            for p in &job.problems {
                println!("{}: {}", p.file.display(), p.problem);
            }
            for file in &job.not_committed {
                println!(
                    "{}: not in this copy, and not committed by design (a large dataset); `run` rebuilds it",
                    file.display()
                );
            }
        }
        println!(
            "{} job statuses, {} files checked, {} problems{}{}",
            report.jobs,
            report.files_checked,
            report.problems,
            if report.files_not_committed > 0 {
                format!("; {} not committed by design", report.files_not_committed)
            } else {
                String::new()
            },
            if report.jobs_unrecorded > 0 {
                format!(
                    "; {} statuses record no files (unfinished, or written before files were recorded: the next `run` \
                        records them)",
                    report.jobs_unrecorded
                )
            } else {
                String::new()
            }
        );
    }
    Ok(if report.ok { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

pub fn train_expert(project: &Project, args: &TrainExpertArgs) -> Result<ExitCode, CliError> {
    let training =
        xnav_run::experts::train(project, &args.experiment.request(), args.group.into(), &args.run.request())?;
    match training.outcome {
        Outcome::Paused { iteration } => {
            eprintln!("paused at iteration {iteration}; continue with --resume");
            if args.run.json {
                println!("{}", serde_json::json!({ "paused_at_iteration": iteration }));
            }
        }
        Outcome::Finished(summary) => {
            if args.run.json {
                println!("{}", serde_json::to_string(&summary).expect("serializes"));
            } else {
                for line in xnav_run::experts::summary_lines(&summary) {
                    println!("{line}");
                }
                println!("results in {}", project.display(&training.out_dir).display());
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn train_locomotion(project: &Project, args: &TrainExpertArgs) -> Result<ExitCode, CliError> {
    let training =
        xnav_run::locomotion::train(project, &args.experiment.request(), args.group.into(), &args.run.request())?;
    match training.outcome {
        xnav_learn::ppo::locomotion::WalkOutcome::Paused { iteration } => {
            eprintln!("paused at iteration {iteration}; continue with --resume");
            if args.run.json {
                println!("{}", serde_json::json!({ "paused_at_iteration": iteration }));
            }
        }
        xnav_learn::ppo::locomotion::WalkOutcome::Finished(summary) => {
            if args.run.json {
                println!("{}", serde_json::to_string(&summary).expect("serializes"));
            } else {
                println!(
                    "{} locomotion: {} iterations, {:.2} M samples, {:.1} min",
                    summary.group,
                    summary.iterations,
                    summary.env_steps as f64 / 1e6,
                    summary.train_minutes
                );
                for line in xnav_run::locomotion::walk_lines(&summary.walk) {
                    println!("{line}");
                }
                println!("results in {}", project.display(&training.out_dir).display());
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn collect(project: &Project, args: &CollectArgs) -> Result<ExitCode, CliError> {
    let c = xnav_run::students::collect_demonstrations(
        project,
        &args.experiment.request(),
        args.results.as_deref(),
        args.threads,
    )?;
    if args.json {
        println!("{}", serde_json::to_string(&c).expect("serializes"));
    } else {
        println!(
            "{} episodes, {} steps in {:.1} min → {}",
            c.episodes,
            c.steps,
            c.wall_minutes,
            project.display(&c.dataset).display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub fn train_policy(project: &Project, args: &TrainPolicyArgs) -> Result<ExitCode, CliError> {
    let request = PolicyRequest {
        experiment: args.experiment.request(),
        method: args.method.clone(),
        dataset: args.dataset.clone(),
        eval_episodes: args.eval_episodes,
        run: args.run.request(),
    };
    match xnav_run::students::train_policy(project, &request)? {
        PolicyTraining::Paused { epoch } => {
            eprintln!("paused after epoch {epoch}; continue with --resume");
            if args.run.json {
                println!("{}", serde_json::json!({ "paused_at_epoch": epoch }));
            }
        }
        PolicyTraining::Finished { out_dir, mut summary } => {
            // Then its on-policy rounds, where the experiment gives it some.
            if xnav_run::students::has_on_policy_rounds(project, &request)? {
                let rounds = xnav_run::students::train_on_policy(project, &request)?;
                summary["on_policy"] = rounds;
            }
            if args.run.json {
                println!("{summary}");
            } else {
                println!("results in {}", project.display(&out_dir).display());
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Seconds as minutes (or hours) for an estimate.
fn minutes(seconds: f64) -> String {
    if seconds >= 5400.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else {
        format!("{:.0} min", (seconds / 60.0).max(1.0))
    }
}
