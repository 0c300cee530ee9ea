//! Training and measuring a locomotion policy (issue 45): PPO on [`WalkEnv`]s of one quadruped
//! group, through the experts' trainer, into
//!
//! ```text
//! results/locomotion/<profile>/<group>/
//!   resolved.ron      the configuration it was trained with
//!   metrics.csv       one row per iteration
//!   curves.png        the learning curves
//!   checkpoints/      resumable state (latest.json names the newest)
//!   policy/           the final policy (policy.json + model.bpk)
//!   summary.json      samples, minutes and the final walk figures
//! ```
//!
//! A resumed run restarts the episodes that were in progress at the checkpoint (the experts'
//! runs replay them), so it continues like the uninterrupted run but not bit for bit.

use std::path::{Path, PathBuf};

use serde::Serialize;

use xnav_core::config::experiment::Locomotion;
use xnav_core::config::robot::RobotGroup;
use xnav_core::fsutil::write_atomic;
use xnav_core::rng::{Rng, derive};
use xnav_core::robot::model::RobotModel;
use xnav_core::task::env::EpisodeReport;
use xnav_core::task::locomotion::{VelocityCommand, WalkEnv, observation_size};

use super::checkpoint::{Checkpoint, EnvState, ExpertPolicy, PolicyMeta, io};
use super::environment::VecEnvironment;
use super::run::{save_curves, write_metrics};
use super::setup::ExpertSetup;
use super::train::{IterationMetrics, Trainer};
use crate::error::LearnError;

/// Many walking environments stepped together on a thread pool; results in environment order,
/// whatever the thread count.
pub struct WalkEnvs {
    /// The environments, in order.
    pub envs: Vec<WalkEnv>,
    pool: rayon::ThreadPool,
    buffers: Vec<Vec<f32>>,
    observation_size: usize,
    levels: usize,
}

impl WalkEnvs {
    /// `count` training environments of `setup`'s group, drawn from `seed`.
    pub fn training(setup: &ExpertSetup, count: usize, seed: u64) -> Self {
        let envs = (0..count)
            .map(|i| {
                WalkEnv::new(&setup.settings, &setup.grid, setup.group, &setup.template_name, &setup.template, i, seed)
            })
            .collect();
        Self::of(envs, setup.threads)
    }

    /// `envs`, stepped on `threads` threads.
    pub fn of(envs: Vec<WalkEnv>, threads: usize) -> Self {
        let pool = xnav_core::numerics::thread_pool(threads).expect("a thread pool");
        let mut buffer = Vec::new();
        envs.first().expect("at least one environment").observation_into(&mut buffer);
        let observation_size = buffer.len();
        let levels = envs[0].max_level() as usize + 1;
        Self { buffers: vec![Vec::new(); envs.len()], envs, pool, observation_size, levels }
    }
}

impl VecEnvironment for WalkEnvs {
    fn len(&self) -> usize {
        self.envs.len()
    }

    fn observation_size(&self) -> usize {
        self.observation_size
    }

    fn action_size(&self) -> usize {
        12
    }

    fn term_names(&self) -> Vec<&'static str> {
        self.envs[0].term_names()
    }

    fn observations_into(&mut self, out: &mut Vec<f32>) {
        use rayon::prelude::*;
        let envs = &self.envs;
        let buffers = &mut self.buffers;
        self.pool.install(|| buffers.par_iter_mut().zip(envs.par_iter()).for_each(|(b, e)| e.observation_into(b)));
        out.clear();
        for b in &self.buffers {
            out.extend_from_slice(b);
        }
    }

    fn step(&mut self, actions: &[Vec<f64>]) -> (Vec<f64>, Vec<EpisodeReport>) {
        use rayon::prelude::*;
        let envs = &mut self.envs;
        let results: Vec<(f64, Option<EpisodeReport>)> =
            self.pool.install(|| envs.par_iter_mut().zip(actions.par_iter()).map(|(e, a)| e.step(a)).collect());
        let rewards = results.iter().map(|(r, _)| *r).collect();
        (rewards, results.into_iter().filter_map(|(_, e)| e).collect())
    }

    fn teacher_actions(&mut self) -> Vec<Vec<f64>> {
        unreachable!("the locomotion layer has no scripted teacher; its configuration has no imitation term")
    }

    fn levels(&self) -> Vec<u32> {
        self.envs.iter().map(|e| e.level).collect()
    }

    fn level_count(&self) -> usize {
        self.levels
    }

    fn desynchronize(&mut self, seed: u64, iteration: usize) {
        let mut rng = Rng::new(derive(seed, &["desynchronize-walk", &iteration.to_string()]));
        for env in &mut self.envs {
            let steps = env.steps_per_episode() as u64;
            env.start_late(rng.below(steps) as usize);
        }
    }
}

/// The locomotion section of `setup`'s settings, or an error that says where it is missing.
pub fn locomotion_of(setup: &ExpertSetup) -> Result<Locomotion, LearnError> {
    let task = *setup.settings.locomotion.clone().ok_or_else(|| {
        LearnError::Invalid(format!("pipeline {:?} declares no `locomotion` section", setup.settings.pipeline))
    })?;
    if !task.groups.contains(&setup.group) {
        return Err(LearnError::Invalid(format!(
            "locomotion.groups does not name {} (it names: {})",
            setup.group.snake_name(),
            task.groups.iter().map(|g| g.snake_name()).collect::<Vec<_>>().join(", ")
        )));
    }
    Ok(task)
}

fn seed_of(setup: &ExpertSetup) -> u64 {
    derive(setup.settings.seed, &["locomotion", setup.group.snake_name()])
}

fn meta_of(group: RobotGroup, observation_size: usize, task: &Locomotion) -> PolicyMeta {
    PolicyMeta {
        group,
        observation_size,
        action_size: 12,
        actor_hidden: task.ppo.actor_hidden.clone(),
        critic_hidden: task.ppo.critic_hidden.clone(),
        residual_to_controller: false,
        on_learned_locomotion: false,
    }
}

/// `setup`'s group's locomotion policy as PPO starts it, before any training: what a test of
/// the layer above (an expert on learned locomotion) walks on without training one first.
pub fn untrained_locomotion(setup: &ExpertSetup) -> Result<ExpertPolicy, LearnError> {
    let task = locomotion_of(setup)?;
    let seed = seed_of(setup);
    let envs = WalkEnvs::training(setup, 1, seed);
    let meta = meta_of(setup.group, envs.observation_size, &task);
    let trainer = Trainer::with_environment(envs, task.ppo.clone(), seed, &setup.device);
    Ok(ExpertPolicy::new(meta, trainer.normalizer.clone(), trainer.model(), &setup.device))
}

/// How [`train_locomotion`] runs.
pub struct WalkRunOptions {
    /// `results/locomotion/<profile>/<group>/`.
    pub out_dir: PathBuf,
    /// Continue from the latest checkpoint (an error when there is none).
    pub resume: bool,
    /// The resolved configuration, written beside the results.
    pub resolved_ron: String,
    /// The command line, recorded in the summary.
    pub command: String,
    /// Stop after this many iterations in this call (the run stays resumable).
    pub stop_after: Option<usize>,
    /// Sampled embodiments of the final walk figures.
    pub eval_embodiments: usize,
}

/// A finished locomotion training's `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct WalkSummary {
    /// The group.
    pub group: String,
    /// The command line that trained it.
    pub command: String,
    /// Iterations trained.
    pub iterations: usize,
    /// Environment steps (PPO samples) trained on.
    pub env_steps: u64,
    /// Wall-clock minutes of training.
    pub train_minutes: f64,
    /// CPU minutes of the training process.
    pub train_cpu_minutes: f64,
    /// The final walk figures on sampled embodiments of a seed never trained on.
    pub walk: WalkReport,
    /// Environment-stepping threads.
    pub threads: usize,
}

/// Outcome of [`train_locomotion`].
pub enum WalkOutcome {
    /// Trained and measured.
    Finished(Box<WalkSummary>),
    /// `stop_after` came first; `iteration` iterations are done and checkpointed.
    Paused {
        /// Iterations done.
        iteration: usize,
    },
}

/// Trains (or resumes) `setup`'s group's locomotion policy; `progress` sees every iteration.
pub fn train_locomotion(
    setup: ExpertSetup,
    options: &WalkRunOptions,
    progress: &mut dyn FnMut(&IterationMetrics, usize),
) -> Result<WalkOutcome, LearnError> {
    let task = locomotion_of(&setup)?;
    let out = &options.out_dir;
    let checkpoints = out.join("checkpoints");
    let existing = Checkpoint::latest(&checkpoints)?;
    let seed = seed_of(&setup);
    let ppo = task.ppo.clone();
    let envs = WalkEnvs::training(&setup, ppo.num_envs, seed);
    let meta = meta_of(setup.group, envs.observation_size, &task);
    let mut trainer = Trainer::with_environment(envs, ppo.clone(), seed, &setup.device);
    let metrics_path = out.join("metrics.csv");
    let mut rows = Vec::new();
    let (mut elapsed_before, mut cpu_before) = (0.0, 0.0);
    match (options.resume, existing) {
        (true, Some(checkpoint)) => {
            if checkpoint.state.meta != meta || checkpoint.state.envs.len() != trainer.env.len() {
                return Err(LearnError::file(
                    &checkpoint.dir,
                    "the checkpoint was trained with other networks, observations or environment count than this \
                        configuration asks for",
                ));
            }
            trainer.load_learning_state(&checkpoint)?;
            for (env, state) in trainer.env.envs.iter_mut().zip(&checkpoint.state.envs) {
                env.restore(state.level, state.episode_count);
            }
            trainer.desynchronize_envs();
            rows = super::run::read_metrics(&metrics_path, trainer.iteration)?;
            write_metrics(&metrics_path, &rows)?;
            elapsed_before = rows.last().and_then(|r| r.get("elapsed_s")).unwrap_or(0.0);
            cpu_before = rows.last().and_then(|r| r.get("cpu_s")).unwrap_or(0.0);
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
        (false, None) => {}
    }
    std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    let resolved = out.join("resolved.ron");
    write_atomic(&resolved, options.resolved_ron.as_bytes()).map_err(|e| io(&resolved, e))?;

    let total = ppo.iterations;
    let started = std::time::Instant::now();
    let cpu = || xnav_core::sim::bench::process_cpu_seconds().unwrap_or(f64::NAN);
    let cpu_started = cpu();
    let mut done_this_call = 0;
    while trainer.iteration < total {
        let mut metrics = trainer.iterate();
        metrics.values.push(("elapsed_s".into(), elapsed_before + started.elapsed().as_secs_f64()));
        metrics.values.push(("cpu_s".into(), cpu_before + cpu() - cpu_started));
        progress(&metrics, total);
        rows.push(metrics);
        write_metrics(&metrics_path, &rows)?;
        done_this_call += 1;
        let last = trainer.iteration == total;
        if trainer.iteration % ppo.checkpoint_every.max(1) == 0 || last || Some(done_this_call) == options.stop_after {
            save_curves(&out.join("curves.png"), &rows).map_err(|e| io(&out.join("curves.png"), e))?;
            let states = trainer
                .env
                .envs
                .iter()
                .map(|e| EnvState { level: e.level, episode_count: e.episode_count(), episode: None })
                .collect();
            trainer.checkpoint_as(&checkpoints, meta.clone(), states)?;
        }
        if !last && Some(done_this_call) == options.stop_after {
            return Ok(WalkOutcome::Paused { iteration: trainer.iteration });
        }
    }
    elapsed_before += started.elapsed().as_secs_f64();
    cpu_before += cpu() - cpu_started;
    let policy = ExpertPolicy::new(meta, trainer.normalizer.clone(), trainer.model(), &setup.device);
    policy.save(&out.join(POLICY_FOLDER))?;
    let walk = walk_sampled(&setup, &policy, options.eval_embodiments)?;
    let summary = WalkSummary {
        group: setup.group.snake_name().into(),
        command: options.command.clone(),
        iterations: trainer.iteration,
        env_steps: trainer.env_steps,
        train_minutes: elapsed_before / 60.0,
        train_cpu_minutes: cpu_before / 60.0,
        walk,
        threads: setup.threads,
    };
    let path = out.join("summary.json");
    write_atomic(&path, serde_json::to_string_pretty(&summary).expect("serializes").as_bytes())
        .map_err(|e| io(&path, e))?;
    Ok(WalkOutcome::Finished(Box::new(summary)))
}

/// One commanded case of a walk measurement.
#[derive(Debug, Clone, Serialize)]
pub struct WalkCase {
    /// `forward` (0.5 m/s), `turning` (0.5 m/s and 0.5 rad/s), `standing` or `fast` (1 m/s).
    pub case: String,
    /// The command [m/s, m/s, rad/s].
    pub command: VelocityCommand,
    /// Walks (robots × levels).
    pub walks: usize,
    /// Mean planar velocity error over the walks' tracked steps (after each command's first
    /// second) [m/s].
    pub tracking_error_mps: f64,
    /// Mean |yaw-rate error| [rad/s].
    pub yaw_error_radps: f64,
    /// Mean forward speed [m/s].
    pub mean_forward_speed_mps: f64,
    /// Share of the walks that fell.
    pub fall_rate: f64,
}

/// The walk figures of issue 45: each case on every robot at every level for `seconds`.
#[derive(Debug, Clone, Serialize)]
pub struct WalkReport {
    /// What walked: a robot's name, or `N sampled <group> embodiments`.
    pub robots: String,
    /// The terrain levels walked on.
    pub levels: Vec<u32>,
    /// Length of each walk [s].
    pub seconds: f64,
    /// The commanded cases.
    pub cases: Vec<WalkCase>,
}

/// The commands the figures are taken at: issue 45's two (`forward`, `turning`), standing
/// still (what a navigator commands at its goal: the error is the drift speed), and the top of
/// the forward range (`fast`: the speed a Planner may ask for).
pub fn walk_cases() -> [(&'static str, VelocityCommand); 4] {
    [
        ("forward", VelocityCommand { forward: 0.5, lateral: 0.0, yaw: 0.0 }),
        ("turning", VelocityCommand { forward: 0.5, lateral: 0.0, yaw: 0.5 }),
        ("standing", VelocityCommand { forward: 0.0, lateral: 0.0, yaw: 0.0 }),
        ("fast", VelocityCommand { forward: 1.0, lateral: 0.0, yaw: 0.0 }),
    ]
}

/// Walks `make`'s environments (one per robot) on levels 0 to the task's highest, under each
/// case's fixed command, for one episode of `task.episode_length` each, unshoved.
pub fn measure_walks(
    policy: &ExpertPolicy,
    task: &Locomotion,
    robots: String,
    threads: usize,
    make: &dyn Fn(usize) -> Vec<WalkEnv>,
) -> Result<WalkReport, LearnError> {
    let levels: Vec<u32> = (0..=task.terrain.max_level).collect();
    let mut cases = Vec::new();
    for (name, command) in walk_cases() {
        let mut envs = Vec::new();
        for (k, level) in levels.iter().enumerate() {
            for mut env in make(k) {
                env.stop_pushes();
                env.fix_level(Some(*level));
                env.fix_command(Some(command));
                envs.push(env);
            }
        }
        let mut vec = WalkEnvs::of(envs, threads);
        if policy.meta.observation_size != vec.observation_size {
            return Err(LearnError::Invalid(format!(
                "the policy observes {} values, this robot's walk {}: it was trained for another group or configuration",
                policy.meta.observation_size, vec.observation_size
            )));
        }
        let n = vec.len();
        let steps = vec.envs[0].steps_per_episode();
        let mut done: Vec<Option<(xnav_core::task::locomotion::WalkTally, bool)>> = vec![None; n];
        let mut observations = Vec::new();
        for _ in 0..steps {
            vec.observations_into(&mut observations);
            let tallies: Vec<_> = vec.envs.iter().map(WalkEnv::tally).collect();
            let actions = policy.act(&observations);
            let (_, ended) = vec.step(&actions);
            for report in ended {
                if done[report.env].is_none() {
                    let fell = report.ending != xnav_core::task::env::Ending::Timeout;
                    done[report.env] = Some((tallies[report.env], fell));
                }
            }
            if done.iter().all(Option::is_some) {
                break;
            }
        }
        for (slot, env) in done.iter_mut().zip(&vec.envs) {
            slot.get_or_insert((env.tally(), false));
        }
        let finished: Vec<_> = done.into_iter().flatten().collect();
        let tracked: f64 = finished.iter().map(|(t, _)| t.tracked_steps as f64).sum::<f64>().max(1.0);
        cases.push(WalkCase {
            case: name.into(),
            command,
            walks: n,
            tracking_error_mps: finished.iter().map(|(t, _)| t.planar_error_sum).sum::<f64>() / tracked,
            yaw_error_radps: finished.iter().map(|(t, _)| t.yaw_error_sum).sum::<f64>() / tracked,
            mean_forward_speed_mps: finished.iter().map(|(t, _)| t.forward_speed_sum).sum::<f64>() / tracked,
            fall_rate: finished.iter().filter(|(_, fell)| *fell).count() as f64 / n as f64,
        });
    }
    Ok(WalkReport { robots, levels, seconds: task.episode_length, cases })
}

/// The walk figures on `count` sampled embodiments of `setup`'s group, from a seed the
/// training never drew from.
pub fn walk_sampled(setup: &ExpertSetup, policy: &ExpertPolicy, count: usize) -> Result<WalkReport, LearnError> {
    let task = locomotion_of(setup)?;
    let seed = derive(seed_of(setup), &["walk-evaluation"]);
    let per_level = count.div_ceil(task.terrain.max_level as usize + 1).max(1);
    let make = |level: usize| -> Vec<WalkEnv> {
        (0..per_level)
            .map(|i| {
                WalkEnv::new(
                    &setup.settings,
                    &setup.grid,
                    setup.group,
                    &setup.template_name,
                    &setup.template,
                    level * per_level + i,
                    seed,
                )
            })
            .collect()
    };
    let robots = format!(
        "{} sampled {} embodiments",
        per_level * (task.terrain.max_level as usize + 1),
        setup.group.snake_name()
    );
    measure_walks(policy, &task, robots, setup.threads, &make)
}

/// The walk figures of one fixed robot (`model`, its embodiment parameters as the expert sees
/// them): `count` walks per case, spread over the levels, each on its own ground.
pub fn walk_robot(
    setup: &ExpertSetup,
    policy: &ExpertPolicy,
    model: &RobotModel,
    embodiment: &[f64],
    count: usize,
) -> Result<WalkReport, LearnError> {
    let task = locomotion_of(setup)?;
    let seed = derive(seed_of(setup), &["walk-robot", &model.name]);
    if observation_size(embodiment.len()) != policy.meta.observation_size {
        return Err(LearnError::Invalid(format!(
            "{} has {} embodiment parameters; the policy was trained on {}",
            model.name,
            embodiment.len(),
            policy.meta.observation_size.saturating_sub(observation_size(0))
        )));
    }
    let per_level = count.div_ceil(task.terrain.max_level as usize + 1).max(1);
    let make = |level: usize| -> Vec<WalkEnv> {
        (0..per_level)
            .map(|i| {
                let index = level * per_level + i;
                let (settings, grid) = (&setup.settings, &setup.grid);
                WalkEnv::for_robot(settings, grid, setup.group, model.clone(), embodiment.to_vec(), index, seed)
            })
            .collect()
    };
    measure_walks(policy, &task, model.name.clone(), setup.threads, &make)
}

/// The folder of a group's locomotion results that holds the exported policy.
pub const POLICY_FOLDER: &str = "policy";

/// Where a group's locomotion results go under `results`.
pub fn walk_dir(results: &Path, profile: &str, group: RobotGroup) -> PathBuf {
    results.join("locomotion").join(profile).join(group.snake_name())
}
