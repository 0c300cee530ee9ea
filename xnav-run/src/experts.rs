//! Stage 1: one group's expert trained, from a resolved experiment to its policy folder.

use std::path::PathBuf;

use xnav_core::config::robot::RobotGroup;
use xnav_core::config::{Project, to_ron_string};
use xnav_learn::ppo::run::{Outcome, RunOptions, Summary as ExpertSummary, train_expert};
use xnav_learn::ppo::train::IterationMetrics;

use crate::error::RunError;
use crate::progress::Progress;
use crate::request::{ExperimentRequest, TrainingRequest};
use crate::setup::{all_cores, command_line, expert_setup, profile_name, resolve};

/// A training call's end, and the folder it wrote.
pub struct ExpertTraining {
    /// `results/experts/<profile>/<group>/`.
    pub out_dir: PathBuf,
    /// Finished with its summary, or paused (`stop_after`).
    pub outcome: Outcome,
}

/// Trains (or with `run.resume` continues) `group`'s expert into
/// `results/experts/<profile>/<group>/`, with a progress bar on stderr.
pub fn train(
    project: &Project,
    experiment: &ExperimentRequest,
    group: RobotGroup,
    run: &TrainingRequest,
) -> Result<ExpertTraining, RunError> {
    let resolved = resolve(project, experiment)?;
    let settings = &resolved.settings;
    let threads = run.threads.unwrap_or_else(all_cores);
    let profile = profile_name(&resolved);
    let results = run.results.clone().unwrap_or_else(|| project.root.join("results"));
    let setup = crate::locomotion::with_locomotion(
        expert_setup(&resolved, group, threads, &run.backend)?,
        &results,
        &profile,
        &resolved.experiment,
    )?;
    let spec = settings.experts.groups.iter().find(|g| g.group == group).expect("checked by expert_setup");
    let out_dir = results.join("experts").join(&profile).join(group.snake_name());
    let options = RunOptions {
        out_dir: out_dir.clone(),
        resume: run.resume,
        resolved_ron: to_ron_string(&crate::setup::narrowed_to(&resolved, crate::setup::SharedJob::Expert(group))),
        command: command_line(),
        eval_levels: spec.eval_levels.clone(),
        eval_episodes_per_level: settings.experts.eval_episodes_per_level,
        stop_after: run.stop_after,
    };
    let ppo = setup.ppo();
    say!(
        "training the {} expert: {} envs × {} steps, {} iterations, {} threads, into {}",
        group.snake_name(),
        ppo.num_envs,
        ppo.steps_per_env,
        ppo.iterations,
        threads,
        project.display(&out_dir).display()
    );
    let mut bar: Option<Progress> = None;
    let mut on_iteration = |m: &IterationMetrics, total: usize| {
        let bar = bar.get_or_insert_with(|| Progress::new(format!("expert {}", group.snake_name()), total));
        let it = m.get("iteration").unwrap_or(0.0) as usize;
        let f = |n: &str| m.get(n).unwrap_or(f64::NAN);
        // Before any episode has ended there is no return or success to show.
        let shown = |x: f64, text: String| if x.is_finite() { text } else { "–".into() };
        let (ret, success) = (f("mean_return"), f("success_rate"));
        bar.update(
            it,
            &format!(
                "{:.2} it/s {:.0} samples/s return {} success {} level {:.2}",
                1.0 / (f("rollout_s") + f("update_s")),
                f("samples_per_s"),
                shown(ret, format!("{ret:.1}")),
                shown(success, format!("{:.0}%", 100.0 * success)),
                f("mean_level")
            ),
        );
    };
    let outcome = train_expert(setup, &options, &mut on_iteration)?;
    Ok(ExpertTraining { out_dir, outcome })
}

/// A finished expert's scores, one line for the whole and one per evaluated level.
pub fn summary_lines(summary: &ExpertSummary) -> Vec<String> {
    let mut lines = vec![format!(
        "{} expert: success {:.1}% on levels {:?}, forward speed {:.2} m/s, falls {:.1}%, {:.1} min, {} env steps",
        summary.group,
        100.0 * summary.success_rate,
        summary.levels,
        summary.mean_forward_speed_mps,
        100.0 * summary.fall_rate,
        summary.train_minutes,
        summary.env_steps
    )];
    for (expert, reference) in summary.evaluation.per_level.iter().zip(&summary.reference.per_level) {
        lines.push(format!(
            "  level {}: expert {:.1}% (falls {:.1}%, {:.2} m/s to the goal), privileged controller {:.1}% (falls \
                {:.1}%, {:.2} m/s)",
            expert.level,
            100.0 * expert.success_rate,
            100.0 * expert.fall_rate,
            expert.mean_speed_to_goal_mps,
            100.0 * reference.success_rate,
            100.0 * reference.fall_rate,
            reference.mean_speed_to_goal_mps
        ));
    }
    lines
}
