//! `train expert`.

use std::process::ExitCode;

use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::robot::RobotGroup;
use xnav_core::config::{Project, to_ron_string};
use xnav_learn::ppo::run::{Outcome, RunOptions, train_expert};
use xnav_learn::ppo::train::ExpertSetup;

use crate::commands::{CliError, resolve};
use crate::progress::Progress;
use crate::{Group, TrainCommand, TrainExpertArgs};

pub fn train(project: &Project, command: &TrainCommand) -> Result<ExitCode, CliError> {
    match command {
        TrainCommand::Expert(args) => expert(project, args),
    }
}

pub fn group_of(group: Group) -> RobotGroup {
    match group {
        Group::Wheeled => RobotGroup::Wheeled,
        Group::SmallQuad => RobotGroup::SmallQuad,
        Group::LargeQuad => RobotGroup::LargeQuad,
    }
}

fn expert(project: &Project, args: &TrainExpertArgs) -> Result<ExitCode, CliError> {
    let resolved = resolve(project, &args.experiment)?;
    let group = group_of(args.group);
    let settings = &resolved.settings;
    let spec = settings.experts.groups.iter().find(|g| g.group == group).ok_or_else(|| {
        CliError::Usage(format!(
            "the experiment trains no {} expert (it trains: {})",
            group.snake_name(),
            settings.experts.groups.iter().map(|g| g.group.snake_name()).collect::<Vec<_>>().join(", ")
        ))
    })?;
    let EnvironmentFile::TrainingGrid(grid) = &resolved.environments[&settings.experts.grid] else {
        return Err(CliError::Usage(format!("experts.grid {:?} is not a TrainingGrid", settings.experts.grid)));
    };
    if let Some(bad) = spec.eval_levels.iter().find(|l| **l >= grid.levels) {
        return Err(CliError::Usage(format!("experts.groups: eval level {bad} does not exist (the grid has levels 0..{})", grid.levels - 1)));
    }
    let device = xnav_learn::device::device(&args.backend).map_err(CliError::Usage)?;
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let setup = ExpertSetup {
        settings: settings.clone(),
        group,
        template_name: spec.template.clone(),
        template: resolved.robots[&spec.template].clone(),
        grid: grid.clone(),
        threads,
        device,
    };
    let profile = resolved.profile.clone().unwrap_or_else(|| "paper".into());
    let results = args.results.clone().unwrap_or_else(|| project.root.join("results"));
    let out_dir = results.join("experts").join(&profile).join(group.snake_name());
    let command = format!("xnav-bench {}", std::env::args().skip(1).collect::<Vec<_>>().join(" "));
    let options = RunOptions {
        out_dir: out_dir.clone(),
        resume: args.resume,
        resolved_ron: to_ron_string(&resolved),
        command,
        eval_levels: spec.eval_levels.clone(),
        eval_episodes_per_level: settings.experts.eval_episodes_per_level,
        stop_after: args.stop_after,
    };
    let ppo = &settings.experts.ppo;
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
        bar.update(
            it,
            &format!(
                "{:.2} it/s {:.0} samples/s return {:.1} success {:.0}% level {:.2}",
                1.0 / (f("rollout_s") + f("update_s")),
                f("samples_per_s"),
                f("mean_return"),
                100.0 * f("success_rate"),
                f("mean_level")
            ),
        );
    };
    match train_expert(setup, &options, &mut on_iteration).map_err(CliError::Usage)? {
        Outcome::Paused { iteration } => {
            eprintln!("paused at iteration {iteration}; continue with --resume");
            if args.json {
                println!("{}", serde_json::json!({ "paused_at_iteration": iteration }));
            }
        }
        Outcome::Finished(summary) => {
            if args.json {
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
                println!("results in {}", project.display(&out_dir).display());
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
