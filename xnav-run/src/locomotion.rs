//! The locomotion layer (issue 45): one quadruped group's velocity-tracking policy trained into
//! `results/locomotion/<profile>/<group>/`, and the walk figures of a trained one on a robot or
//! on sampled embodiments of a template.

use std::path::{Path, PathBuf};

use xnav_core::config::experiment::{TrialGains, TrialStance};
use xnav_core::config::robot::{RobotFile, RobotGroup, RobotKind};
use xnav_core::config::{Project, to_ron_string};
use xnav_core::robot::model::Actuation;
use xnav_core::task::env::fixed_embodiment;
use xnav_learn::ppo::checkpoint::ExpertPolicy;
use xnav_learn::ppo::locomotion::{
    POLICY_FOLDER, WalkOutcome, WalkReport, WalkRunOptions, locomotion_of, train_locomotion, walk_dir, walk_robot,
    walk_sampled,
};
use xnav_learn::ppo::train::IterationMetrics;

use crate::error::RunError;
use crate::progress::Progress;
use crate::request::{ExperimentRequest, TrainingRequest};
use crate::setup::{all_cores, command_line, expert_setup, load_robot_model, profile_name, resolve};

/// A locomotion training call's end, and the folder it wrote.
pub struct WalkTraining {
    /// `results/locomotion/<profile>/<group>/`.
    pub out_dir: PathBuf,
    /// Finished with its summary, or paused (`stop_after`).
    pub outcome: WalkOutcome,
}

/// The exported locomotion policy of `group` for `profile` under `results`.
pub fn locomotion_policy_dir(results: &Path, profile: &str, group: RobotGroup) -> PathBuf {
    walk_dir(results, profile, group).join(POLICY_FOLDER)
}

/// `group`'s exported locomotion policy, for `who` (a row or an expert that walks on it); the
/// error names the command that trains it.
pub fn load_locomotion_policy(
    results: &Path,
    profile: &str,
    experiment: &str,
    group: RobotGroup,
    device: &burn::prelude::Device,
    who: &str,
) -> Result<ExpertPolicy, RunError> {
    let dir = locomotion_policy_dir(results, profile, group);
    ExpertPolicy::load(&dir, device).map_err(|e| {
        RunError::Usage(format!(
            "{who} walks on the {group} locomotion policy: {e}; train it with `xnav-bench train locomotion \
             {experiment} --group {group} --profile {profile}`",
            group = group.snake_name(),
        ))
    })
}

/// `setup` with its group's locomotion policy loaded, where the group's expert navigates on
/// learned locomotion (`experts.groups[].learned_locomotion`); as it was otherwise.
pub fn with_locomotion(
    mut setup: xnav_learn::ppo::setup::ExpertSetup,
    results: &Path,
    profile: &str,
    experiment: &str,
) -> Result<xnav_learn::ppo::setup::ExpertSetup, RunError> {
    if setup.settings.experts.learned_locomotion(setup.group).is_some() {
        let who = format!("the {} expert", setup.group.snake_name());
        let policy = load_locomotion_policy(results, profile, experiment, setup.group, &setup.device, &who)?;
        setup.locomotion = Some(std::sync::Arc::new(policy));
    }
    Ok(setup)
}

/// Trains (or with `run.resume` continues) `group`'s locomotion policy, with a progress bar.
pub fn train(
    project: &Project,
    experiment: &ExperimentRequest,
    group: RobotGroup,
    run: &TrainingRequest,
) -> Result<WalkTraining, RunError> {
    let resolved = resolve(project, experiment)?;
    let threads = run.threads.unwrap_or_else(all_cores);
    let setup = expert_setup(&resolved, group, threads, &run.backend)?;
    let task = locomotion_of(&setup)?;
    let profile = profile_name(&resolved);
    let results = run.results.clone().unwrap_or_else(|| project.root.join("results"));
    let out_dir = walk_dir(&results, &profile, group);
    let options = WalkRunOptions {
        out_dir: out_dir.clone(),
        resume: run.resume,
        resolved_ron: to_ron_string(&resolved),
        command: command_line(),
        stop_after: run.stop_after,
        eval_embodiments: task.eval_embodiments,
    };
    say!(
        "training the {} locomotion policy: {} envs × {} steps, {} iterations ({:.1} M samples), {} threads, into {}",
        group.snake_name(),
        task.ppo.num_envs,
        task.ppo.steps_per_env,
        task.ppo.iterations,
        (task.ppo.batch_size() * task.ppo.iterations) as f64 / 1e6,
        threads,
        project.display(&out_dir).display()
    );
    let mut bar: Option<Progress> = None;
    let mut on_iteration = |m: &IterationMetrics, total: usize| {
        let bar = bar.get_or_insert_with(|| Progress::new(format!("walk {}", group.snake_name()), total));
        let f = |n: &str| m.get(n).unwrap_or(f64::NAN);
        bar.update(
            f("iteration") as usize,
            &format!(
                "{:.0} samples/s return {:.2} lin {:.2} yaw {:.2} falls {:.0}% speed {:.2} m/s level {:.2}",
                f("samples_per_s"),
                f("mean_return"),
                f("term_tracking_lin_vel"),
                f("term_tracking_ang_vel"),
                100.0 * f("fall_rate"),
                f("mean_forward_speed_mps"),
                f("mean_level")
            ),
        );
    };
    let outcome = train_locomotion(setup, &options, &mut on_iteration)?;
    Ok(WalkTraining { out_dir, outcome })
}

/// The walk figures of the policy in `policy_dir` on `robot`: a robot file's `count` walks per
/// command, or a template's `count` sampled embodiments (of a seed training never drew), spread
/// over the levels. A quadruped walks with its group template's eq. 2 gains, as the policy trained.
pub fn walk(
    project: &Project,
    experiment: &ExperimentRequest,
    robot: &str,
    policy_dir: &Path,
    count: usize,
    threads: Option<usize>,
) -> Result<WalkReport, RunError> {
    let resolved = resolve(project, experiment)?;
    let threads = threads.unwrap_or_else(all_cores);
    let policy = ExpertPolicy::load(policy_dir, &xnav_learn::device::device("flex")?)?;
    let group = policy.meta.group;
    let mut setup = expert_setup(&resolved, group, threads, "flex")?;
    let (file, mut model) = load_robot_model(project, robot)?;
    if file.kind() != RobotKind::Quadruped {
        return Err(RunError::Usage(format!("{robot} is wheeled: the locomotion layer is for quadrupeds")));
    }
    match file {
        RobotFile::QuadrupedTemplate(t) => {
            if t.group != group {
                return Err(RunError::Usage(format!(
                    "{robot} is a {} template; the policy in {} walks {}",
                    t.group.snake_name(),
                    project.display(policy_dir).display(),
                    group.snake_name()
                )));
            }
            setup.template_name = robot.into();
            setup.template = RobotFile::QuadrupedTemplate(t);
            Ok(walk_sampled(&setup, &policy, count)?)
        }
        file => {
            let robot_group = xnav_learn::trials::worlds::group_of_model(&model);
            if robot_group != group {
                return Err(RunError::Usage(format!(
                    "{robot} is a {} robot; the policy in {} walks {}",
                    robot_group.snake_name(),
                    project.display(policy_dir).display(),
                    group.snake_name()
                )));
            }
            // As a trial simulates it (`evaluate::trial_model`).
            let mass = model.total_mass();
            if let (RobotFile::QuadrupedTemplate(t), Actuation::Legs { kp, kd, .. }) =
                (&setup.template, &mut model.actuation)
                && resolved.settings.eval.quadruped_gains == TrialGains::Eq2
            {
                (*kp, *kd) = xnav_core::robot::sample::eq2_gains(t, mass);
            }
            if let RobotFile::QuadrupedTemplate(t) = &setup.template
                && resolved.settings.eval.quadruped_stance == TrialStance::Template
            {
                xnav_core::robot::stance::stand_as_template(&mut model, t)
                    .map_err(|e| RunError::Usage(format!("{robot}: cannot stand as its group's samples stand: {e}")))?;
            }
            let embodiment = fixed_embodiment(&file, &model);
            Ok(walk_robot(&setup, &policy, &model, &embodiment, count)?)
        }
    }
}

/// The figures as lines for the terminal.
pub fn walk_lines(report: &WalkReport) -> Vec<String> {
    let mut lines = vec![format!(
        "{}: {} s walks on levels {}–{}",
        report.robots,
        report.seconds,
        report.levels.first().unwrap_or(&0),
        report.levels.last().unwrap_or(&0)
    )];
    for case in &report.cases {
        lines.push(format!(
            "  {:<8} ({:.1} m/s, {:.1} rad/s): tracking error {:.3} m/s, yaw error {:.3} rad/s, forward {:.2} m/s, \
                falls {:.1}% of {}",
            case.case,
            case.command.forward,
            case.command.yaw,
            case.tracking_error_mps,
            case.yaw_error_radps,
            case.mean_forward_speed_mps,
            100.0 * case.fall_rate,
            case.walks
        ));
    }
    lines
}
