//! Training one expert end to end into its results folder:
//!
//! ```text
//! results/experts/<profile>/<group>/
//!   resolved.ron      the configuration it was trained with
//!   metrics.csv       one row per iteration
//!   curves.png        the learning curves
//!   checkpoints/      resumable state (latest.json names the newest)
//!   policy/           the final policy (policy.json + model.bpk)
//!   summary.json      the final evaluation at the stated levels
//! ```

use std::path::{Path, PathBuf};

use serde::Serialize;

use xnav_core::fsutil::write_atomic;
use xnav_core::plot::{Panel, save_panels};

use super::checkpoint::{Checkpoint, ExpertPolicy, io};
use super::evaluate::{ExpertScore, evaluate, evaluate_reference};
use super::train::{ExpertSetup, IterationMetrics, Trainer};

use crate::error::LearnError;

/// How [`train_expert`] runs: where, resumed or not, evaluated how.
pub struct RunOptions {
    /// `results/experts/<profile>/<group>/`.
    pub out_dir: PathBuf,
    /// Continue from the latest checkpoint (an error when there is none).
    pub resume: bool,
    /// The resolved configuration, written beside the results.
    pub resolved_ron: String,
    /// The command that produced the results, recorded in the summary.
    pub command: String,
    /// Levels and episodes per level of the final evaluation.
    pub eval_levels: Vec<u32>,
    /// Episodes per evaluated level.
    pub eval_episodes_per_level: usize,
    /// Stop after this many iterations in this call (the run stays resumable); `None` runs to
    /// the configured count.
    pub stop_after: Option<usize>,
}

/// A finished expert's `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The group (`wheeled`, `small_quad`, `large_quad`).
    pub group: String,
    /// The command line that trained it.
    pub command: String,
    /// Iterations trained.
    pub iterations: usize,
    /// Environment steps trained on.
    pub env_steps: u64,
    /// Wall-clock minutes of training (evaluation excluded).
    pub train_minutes: f64,
    /// CPU minutes of the training process: on a dedicated machine of `threads` cores the
    /// training takes about this divided by the cores it kept busy.
    pub train_cpu_minutes: f64,
    /// The final evaluation's success rate over `levels`.
    pub success_rate: f64,
    /// The levels of the final evaluation.
    pub levels: Vec<u32>,
    /// Its mean forward speed [m/s].
    pub mean_forward_speed_mps: f64,
    /// Its mean speed toward the goal [m/s].
    pub mean_speed_to_goal_mps: f64,
    /// Its share of falls.
    pub fall_rate: f64,
    /// The final evaluation in full.
    pub evaluation: ExpertScore,
    /// The privileged scripted controller on the same episodes (`task rollout --policy
    /// goal_seeking`): what the task allows, to read the expert against.
    pub reference: ExpertScore,
    /// What the warm start from the scripted controller did, if the run had one.
    pub warm_start: Option<serde_json::Value>,
    /// The success rate of the last iteration's training episodes.
    pub final_training_success_rate: f64,
    /// The mean curriculum level of the training environments at the end.
    pub final_mean_level: f64,
    /// Environment-stepping threads.
    pub threads: usize,
    /// The burn backend.
    pub backend: String,
}

/// Outcome of [`train_expert`].
pub enum Outcome {
    /// Trained and evaluated: the summary written to `summary.json`.
    Finished(Box<Summary>),
    /// `stop_after` was reached first; `iteration` iterations are done and checkpointed.
    Paused {
        /// Iterations done.
        iteration: usize,
    },
}

/// Trains (or resumes) the expert of `setup`; `progress` sees every iteration's metrics and the
/// total iteration count.
pub fn train_expert(
    setup: ExpertSetup,
    options: &RunOptions,
    progress: &mut dyn FnMut(&IterationMetrics, usize),
) -> Result<Outcome, LearnError> {
    let out = &options.out_dir;
    let checkpoints = out.join("checkpoints");
    let existing = Checkpoint::latest(&checkpoints)?;
    let metrics_path = out.join("metrics.csv");
    let (mut trainer, mut rows, (mut elapsed_before, mut cpu_before)) = match (options.resume, existing) {
        (true, Some(checkpoint)) => {
            let trainer = Trainer::resume(setup, &checkpoint).map_err(|e| LearnError::file(&checkpoint.dir, e))?;
            let rows = read_metrics(&metrics_path, trainer.iteration)?;
            // Rows written after the checkpoint belong to iterations that will run again.
            write_metrics(&metrics_path, &rows)?;
            let elapsed = rows.last().and_then(|r| r.get("elapsed_s")).unwrap_or(0.0);
            let cpu = rows.last().and_then(|r| r.get("cpu_s")).unwrap_or(0.0);
            (trainer, rows, (elapsed, cpu))
        }
        (true, None) => {
            return Err(LearnError::Checkpoint(format!("--resume: no checkpoint under {}", checkpoints.display())));
        }
        (false, Some(c)) => {
            return Err(LearnError::Checkpoint(format!(
                "{} already holds a run at iteration {}: pass --resume to continue it, or remove the folder to start \
                    over",
                out.display(),
                c.state.iteration
            )));
        }
        (false, None) => (Trainer::new(setup), Vec::new(), (0.0, 0.0)),
    };
    std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    let resolved = out.join("resolved.ron");
    write_atomic(&resolved, options.resolved_ron.as_bytes()).map_err(|e| io(&resolved, e))?;

    let ppo = trainer.setup().ppo();
    let total = ppo.iterations;
    let started = std::time::Instant::now();
    let cpu = || xnav_core::sim::bench::process_cpu_seconds().unwrap_or(f64::NAN);
    let cpu_started = cpu();
    let mut done_this_call = 0;
    let warm_start_path = out.join("warm_start.json");
    if let (0, Some(ws)) = (trainer.iteration, ppo.warm_start) {
        let report = trainer.warm_start(&ws, ppo.gamma);
        write_atomic(&warm_start_path, serde_json::to_string_pretty(&report).expect("serializes").as_bytes())
            .map_err(|e| io(&warm_start_path, e))?;
    }
    while trainer.iteration < total {
        let mut metrics = trainer.iterate();
        metrics.values.push(("elapsed_s".into(), elapsed_before + started.elapsed().as_secs_f64()));
        metrics.values.push(("cpu_s".into(), cpu_before + cpu() - cpu_started));
        progress(&metrics, total);
        append_metrics(&metrics_path, &metrics, rows.is_empty())?;
        rows.push(metrics);
        done_this_call += 1;
        let last = trainer.iteration == total;
        if trainer.iteration % ppo.checkpoint_every.max(1) == 0 || last || Some(done_this_call) == options.stop_after {
            save_curves(&out.join("curves.png"), &rows).map_err(|e| io(&out.join("curves.png"), e))?;
            trainer.checkpoint(&checkpoints)?;
        }
        if !last && Some(done_this_call) == options.stop_after {
            return Ok(Outcome::Paused { iteration: trainer.iteration });
        }
    }
    elapsed_before += started.elapsed().as_secs_f64();
    cpu_before += cpu() - cpu_started;

    let policy =
        ExpertPolicy::new(trainer.meta(), trainer.normalizer.clone(), trainer.model(), &trainer.setup().device);
    policy.save(&out.join("policy"))?;
    let score = evaluate(trainer.setup(), &policy, &options.eval_levels, options.eval_episodes_per_level);
    let reference = evaluate_reference(trainer.setup(), &options.eval_levels, options.eval_episodes_per_level);
    let last = rows.last();
    let summary = Summary {
        group: trainer.setup().group.snake_name().into(),
        command: options.command.clone(),
        iterations: trainer.iteration,
        env_steps: trainer.env_steps,
        train_minutes: elapsed_before / 60.0,
        train_cpu_minutes: cpu_before / 60.0,
        success_rate: score.success_rate,
        levels: score.levels.clone(),
        mean_forward_speed_mps: score.mean_forward_speed_mps,
        mean_speed_to_goal_mps: score.mean_speed_to_goal_mps,
        fall_rate: score.fall_rate,
        final_training_success_rate: last.and_then(|r| r.get("success_rate")).unwrap_or(f64::NAN),
        final_mean_level: last.and_then(|r| r.get("mean_level")).unwrap_or(f64::NAN),
        evaluation: score,
        reference,
        warm_start: std::fs::read_to_string(&warm_start_path).ok().and_then(|t| serde_json::from_str(&t).ok()),
        threads: trainer.setup().threads,
        backend: format!("{:?}", trainer.setup().device),
    };
    let path = out.join("summary.json");
    write_atomic(&path, serde_json::to_string_pretty(&summary).expect("serializes").as_bytes())
        .map_err(|e| io(&path, e))?;
    Ok(Outcome::Finished(Box::new(summary)))
}

/// `metrics.csv`: a header of metric names, one row per iteration (NaN where an iteration had no
/// finished episode).
pub fn write_metrics(path: &Path, rows: &[IterationMetrics]) -> Result<(), LearnError> {
    // Every column any row has, in order of first appearance: a run resumed from a checkpoint
    // of an older version gains the newer columns, the older rows NaN there.
    let mut names: Vec<&str> = Vec::new();
    for row in rows {
        for (n, _) in &row.values {
            if !names.contains(&n.as_str()) {
                names.push(n);
            }
        }
    }
    if names.is_empty() {
        return Ok(());
    }
    let mut text = names.join(",") + "\n";
    for row in rows {
        text.push_str(&names.iter().map(|n| row.get(n).unwrap_or(f64::NAN).to_string()).collect::<Vec<_>>().join(","));
        text.push('\n');
    }
    write_atomic(path, text.as_bytes()).map_err(|e| io(path, e))
}

/// Appends one row (and the header first, for the first row) to `metrics.csv`, so a long run
/// can be watched while it trains.
fn append_metrics(path: &Path, row: &IterationMetrics, first: bool) -> Result<(), LearnError> {
    use std::io::Write;
    let header = header_line(row);
    if !first
        && std::fs::read_to_string(path)
            .ok()
            .and_then(|t| t.lines().next().map(|h| h.to_string() + "\n"))
            .is_some_and(|h| h != header)
    {
        // Rows of an older version, with other columns: rewrite the file with all of them.
        let mut rows = read_metrics(path, usize::MAX)?;
        rows.push(row.clone());
        return write_metrics(path, &rows);
    }
    let mut text = if first { header } else { String::new() };
    text.push_str(&values_line(row));
    let mut file = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| io(path, e))?;
    if first {
        file.set_len(0).map_err(|e| io(path, e))?;
    }
    file.write_all(text.as_bytes()).map_err(|e| io(path, e))
}

fn header_line(row: &IterationMetrics) -> String {
    row.values.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(",") + "\n"
}

fn values_line(row: &IterationMetrics) -> String {
    row.values.iter().map(|(_, v)| v.to_string()).collect::<Vec<_>>().join(",") + "\n"
}

/// The rows of `metrics.csv` for the first `iterations` iterations.
pub fn read_metrics(path: &Path, iterations: usize) -> Result<Vec<IterationMetrics>, LearnError> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(Vec::new()) };
    let mut lines = text.lines();
    let Some(header) = lines.next() else { return Ok(Vec::new()) };
    let names: Vec<&str> = header.split(',').collect();
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate().take(iterations) {
        let values: Result<Vec<f64>, _> = line.split(',').map(str::parse::<f64>).collect();
        let values = values
            .map_err(|e| LearnError::File { path: path.to_path_buf(), message: format!("line {}: {e}", n + 2) })?;
        rows.push(IterationMetrics { values: names.iter().map(|s| s.to_string()).zip(values).collect() });
    }
    Ok(rows)
}

/// The learning curves: return, success, level, speed and falls, the losses, and throughput.
pub fn save_curves(path: &Path, rows: &[IterationMetrics]) -> std::io::Result<()> {
    let series = |name: &str| -> Vec<(f64, f64)> {
        rows.iter().map(|r| (r.get("iteration").unwrap_or(0.0), r.get(name).unwrap_or(f64::NAN))).collect()
    };
    let mut panels: Vec<Panel> = [
        "mean_return",
        "success_rate",
        "mean_level",
        "mean_forward_speed_mps",
        "mean_speed_to_goal_mps",
        "fall_rate",
        "value_loss",
        "surrogate_loss",
        "entropy",
        "kl",
        "learning_rate",
        "noise_std",
        "samples_per_s",
    ]
    .iter()
    .map(|name| Panel::single(*name, "iteration", series(name)))
    .collect();
    if let Some(first) = rows.first() {
        for (name, _) in first.values.iter().filter(|(n, _)| n.starts_with("term_")) {
            panels.push(Panel::single(name.clone(), "iteration", series(name)));
        }
    }
    save_panels(&panels, 4, path)
}
