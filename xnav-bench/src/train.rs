//! `train expert`.

use std::process::ExitCode;

use xnav_core::config::{Project, to_ron_string};
use xnav_learn::ppo::run::{Outcome, RunOptions, train_expert};

use crate::cli::{Group, TrainExpertArgs};
use crate::error::CliError;
use crate::progress::Progress;
use crate::setup::{all_cores, expert_setup, group_of, resolve};

#[allow(clippy::too_many_arguments)]
pub fn bench_learn(
    project: &Project,
    experiment: &crate::cli::ExperimentArgs,
    group: Group,
    envs: usize,
    iterations: usize,
    epochs: Option<usize>,
    threads: Option<usize>,
    json: bool,
) -> Result<ExitCode, CliError> {
    use xnav_learn::ppo::train::{Learner, Rollout, Trainer};
    let resolved = resolve(project, experiment)?;
    let threads = threads.unwrap_or_else(all_cores);
    let mut setup = expert_setup(&resolved, group_of(group), threads, "flex")?;
    let ppo = setup.ppo();
    // Rollout: the simulator, observations and batched policy inference, at `envs` environments.
    setup.settings.experts.ppo = ppo.clone();
    setup.settings.experts.ppo.num_envs = envs;
    let mut trainer = Trainer::new(setup.clone());
    trainer.iterate();
    let (mut rollout_s, mut samples) = (0.0, 0.0);
    for _ in 0..iterations {
        let m = trainer.iterate();
        rollout_s += m.get("rollout_s").unwrap_or(0.0);
        samples += (ppo.steps_per_env * envs) as f64;
    }
    // Update: the configured batch (the paper's 24 576 by default) of synthetic data.
    let mut update_ppo = ppo.clone();
    update_ppo.learning_epochs = epochs.unwrap_or(ppo.learning_epochs);
    let (obs, act) = (setup.observation_size(), setup.action_size());
    let batch = Rollout::synthetic(ppo.steps_per_env, ppo.num_envs, obs, act, 7);
    let mut learner = Learner::new_seeded(obs, act, &update_ppo, &setup.device, 0);
    let mut rng = xnav_core::rng::Rng::new(1);
    let mut warm = update_ppo.clone();
    warm.learning_epochs = 1;
    learner.update(&batch, &warm, &mut rng);
    let started = std::time::Instant::now();
    learner.update(&batch, &update_ppo, &mut rng);
    let update_s = started.elapsed().as_secs_f64();
    let batch_size = ppo.batch_size();
    let report = serde_json::json!({
        "group": setup.group.snake_name(),
        "threads": threads,
        "observation_size": obs,
        "action_size": act,
        "actor_hidden": ppo.actor_hidden,
        "critic_hidden": ppo.critic_hidden,
        "rollout_envs": envs,
        "rollout_samples_per_s": samples / rollout_s.max(1e-9),
        "update_batch": batch_size,
        "update_minibatches": ppo.minibatches,
        "update_epochs": update_ppo.learning_epochs,
        "update_s": update_s,
        "update_samples_per_s": batch_size as f64 / update_s,
    });
    if json {
        println!("{report}");
    } else {
        println!(
            "{}: rollout {:.0} samples/s ({envs} envs, {threads} threads); update {:.0} samples/s (batch {batch_size}, {} minibatches, {} epochs, {:.2} s, networks {:?} / {:?})",
            setup.group.snake_name(),
            samples / rollout_s.max(1e-9),
            batch_size as f64 / update_s,
            ppo.minibatches,
            update_ppo.learning_epochs,
            update_s,
            ppo.actor_hidden,
            ppo.critic_hidden
        );
        println!(
            "compare: python3 bench/ppo_update.py --observations {obs} --actions {act} --hidden {} --batch {batch_size} --minibatches {} --epochs {} --threads {threads}",
            ppo.actor_hidden.iter().map(|h| h.to_string()).collect::<Vec<_>>().join(" "),
            ppo.minibatches,
            update_ppo.learning_epochs
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub(crate) fn expert(project: &Project, args: &TrainExpertArgs) -> Result<ExitCode, CliError> {
    let resolved = resolve(project, &args.experiment)?;
    let group = group_of(args.group);
    let settings = &resolved.settings;
    let threads = args.run.threads.unwrap_or_else(all_cores);
    let setup = expert_setup(&resolved, group, threads, &args.run.backend)?;
    let spec = settings.experts.groups.iter().find(|g| g.group == group).expect("checked by expert_setup");
    let profile = resolved.profile.clone().unwrap_or_else(|| "paper".into());
    let results = args.run.results.clone().unwrap_or_else(|| project.root.join("results"));
    let out_dir = results.join("experts").join(&profile).join(group.snake_name());
    let command = format!("xnav-bench {}", std::env::args().skip(1).collect::<Vec<_>>().join(" "));
    let options = RunOptions {
        out_dir: out_dir.clone(),
        resume: args.run.resume,
        resolved_ron: to_ron_string(&resolved),
        command,
        eval_levels: spec.eval_levels.clone(),
        eval_episodes_per_level: settings.experts.eval_episodes_per_level,
        stop_after: args.run.stop_after,
    };
    let ppo = setup.ppo();
    eprintln!(
        "training the {} expert: {} envs × {} steps, {} iterations, {} threads, into {}",
        group.snake_name(),
        ppo.num_envs,
        ppo.steps_per_env,
        ppo.iterations,
        threads,
        project.display(&out_dir).display()
    );
    let mut bar: Option<Progress> = None;
    let mut on_iteration = |m: &xnav_learn::ppo::train::IterationMetrics, total: usize| {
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
    match train_expert(setup, &options, &mut on_iteration).map_err(CliError::Usage)? {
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
                println!(
                    "{} expert: success {:.1}% on levels {:?}, forward speed {:.2} m/s, falls {:.1}%, {:.1} min, {} env steps",
                    summary.group,
                    100.0 * summary.success_rate,
                    summary.levels,
                    summary.mean_forward_speed_mps,
                    100.0 * summary.fall_rate,
                    summary.train_minutes,
                    summary.env_steps
                );
                for (expert, reference) in summary.evaluation.per_level.iter().zip(&summary.reference.per_level) {
                    println!(
                        "  level {}: expert {:.1}% (falls {:.1}%, {:.2} m/s to the goal), privileged controller {:.1}% (falls {:.1}%, {:.2} m/s)",
                        expert.level,
                        100.0 * expert.success_rate,
                        100.0 * expert.fall_rate,
                        expert.mean_speed_to_goal_mps,
                        100.0 * reference.success_rate,
                        100.0 * reference.fall_rate,
                        reference.mean_speed_to_goal_mps
                    );
                }
                println!("results in {}", project.display(&out_dir).display());
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
