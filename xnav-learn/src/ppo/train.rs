//! PPO's training loop (Schulman et al. 2017, in the form of rsl_rl that the paper's Isaac Lab
//! stack uses): rollouts on any [`VecEnvironment`], then [`Learner::update`]. The experts train
//! on [`ExpertEnvs`]; a test trains a point mass through the same loop (`point_mass`).
//!
//! Every random draw of iteration `i` comes from a stream derived from (seed, group, i), and a
//! checkpoint saves each environment's episode in progress (its start and the commands applied
//! since, replayed on resume), so a run resumed from a checkpoint continues exactly as the
//! uninterrupted run would have, and taking a checkpoint disturbs nothing.

use std::path::{Path, PathBuf};

use burn::prelude::*;

use xnav_core::config::experiment::Ppo;
use xnav_core::rng::{Rng, derive};
use xnav_core::task::env::{Ending, EpisodeReport};

pub use super::algorithm::{Learner, Losses, kl_divergence};
use super::algorithm::{adam, to_f64};
use super::checkpoint::{Checkpoint, EnvState, PolicyMeta};
pub use super::environment::{ExpertEnvs, VecEnvironment};
use super::model::{ActorCritic, log_prob_f64};
use super::normalizer::Normalizer;

pub use super::setup::ExpertSetup;
pub use super::storage::Rollout;
use crate::error::LearnError;

/// One iteration's numbers, one row of `metrics.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationMetrics {
    /// (name, value) pairs, in the order of the CSV's columns.
    pub values: Vec<(String, f64)>,
}

impl IterationMetrics {
    /// The value named `name`, if this row has it.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
}

/// PPO on the environments `E`; an expert's trainer is `Trainer<ExpertEnvs>`.
pub struct Trainer<E: VecEnvironment = ExpertEnvs> {
    /// The environments PPO learns in.
    pub env: E,
    /// The PPO values the trainer runs with.
    pub ppo: Ppo,
    /// The seed every iteration's random stream derives from.
    seed: u64,
    /// The device rollouts evaluate the policy on.
    device: Device,
    /// The networks and their optimiser.
    pub learner: Learner,
    /// The observation statistics, updated every rollout.
    pub normalizer: Normalizer,
    /// Iterations done.
    pub iteration: usize,
    /// Environment steps so far.
    pub env_steps: u64,
    term_names: Vec<&'static str>,
    pub(super) raw: Vec<f32>,
    /// The most recent finished episodes (as many as there are environments): episode metrics
    /// are over this window, since with episodes of hundreds of steps most iterations end none.
    recent: std::collections::VecDeque<EpisodeReport>,
}

impl<E: VecEnvironment> Trainer<E> {
    /// PPO with `ppo`'s values on `env`, its networks and random streams drawn from `seed`.
    pub fn with_environment(env: E, ppo: Ppo, seed: u64, device: &Device) -> Self {
        let learner = Learner::new_seeded(env.observation_size(), env.action_size(), &ppo, device, seed);
        Self::assemble(env, ppo, seed, device, learner)
    }

    fn assemble(mut env: E, ppo: Ppo, seed: u64, device: &Device, learner: Learner) -> Self {
        env.desynchronize(seed, 0);
        Self {
            normalizer: Normalizer::new(env.observation_size(), ppo.normalize_observations),
            learner,
            iteration: 0,
            env_steps: 0,
            term_names: env.term_names(),
            env,
            ppo,
            seed,
            device: device.clone(),
            raw: Vec::new(),
            recent: std::collections::VecDeque::new(),
        }
    }

    /// The networks.
    pub fn model(&self) -> &ActorCritic {
        &self.learner.model
    }

    /// The reward terms' names, in the order their sums are logged.
    pub fn term_names(&self) -> &[&'static str] {
        &self.term_names
    }

    /// Current curriculum level of every environment.
    pub fn levels(&self) -> Vec<u32> {
        self.env.levels()
    }

    /// One PPO iteration: a rollout, then the update. Returns the iteration's metrics.
    pub fn iterate(&mut self) -> IterationMetrics {
        let seed = derive(self.seed, &["iteration", &self.iteration.to_string()]);
        let mut rng = Rng::new(seed);
        let started = std::time::Instant::now();
        let rollout = self.rollout(&mut rng);
        let rollout_s = started.elapsed().as_secs_f64();
        let started = std::time::Instant::now();
        let losses = self.learner.update(&rollout, &self.ppo, &mut rng);
        let update_s = started.elapsed().as_secs_f64();
        self.iteration += 1;
        for episode in &rollout.episodes {
            if self.recent.len() == self.env.len().max(1) {
                self.recent.pop_front();
            }
            self.recent.push_back(episode.clone());
        }
        let samples = (rollout.rewards.len() * self.env.len()) as f64;
        self.env_steps += samples as u64;
        self.metrics(&rollout, losses, samples, rollout_s, update_s)
    }

    fn rollout(&mut self, rng: &mut Rng) -> Rollout {
        let ppo = self.ppo.clone();
        let n = self.env.len();
        let obs_size = self.env.observation_size();
        let act_size = self.env.action_size();
        let policy = self.learner.model.valid();
        let device = self.device.clone();
        let log_std: Vec<f64> = to_f64(policy.log_std.val().into_data());
        let std: Vec<f64> = log_std.iter().map(|s| s.exp()).collect();
        let mut r = Rollout {
            observations: Vec::with_capacity(ppo.steps_per_env * n * obs_size),
            actions: Vec::with_capacity(ppo.steps_per_env * n * act_size),
            log_probs: Vec::new(),
            values: Vec::new(),
            means: Vec::new(),
            rewards: Vec::new(),
            dones: Vec::new(),
            last_values: Vec::new(),
            log_std: log_std.clone(),
            episodes: Vec::new(),
            teacher_actions: Vec::new(),
            imitation_coef: ppo.warm_start.map_or(0.0, |w| w.imitation_coef_at(self.iteration)),
        };
        let mut actions_f64 = vec![vec![0.0; act_size]; n];
        let mut env_mean = vec![0.0; act_size];
        for _ in 0..ppo.steps_per_env {
            let x = self.normalized_observations();
            let out = policy.forward(Tensor::from_data(TensorData::new(x.clone(), [n, obs_size]), &device));
            let mean: Vec<f32> = out.mean.into_data().try_to_vec::<f32>().expect("f32 means");
            let value = to_f64(out.value.into_data());
            for e in 0..n {
                for k in 0..act_size {
                    env_mean[k] = f64::from(mean[e * act_size + k]);
                    actions_f64[e][k] = env_mean[k] + std[k] * rng.normal();
                }
                r.log_probs.push(log_prob_f64(&actions_f64[e], &env_mean, &log_std));
                r.actions.extend(actions_f64[e].iter().map(|a| *a as f32));
            }
            if r.imitation_coef > 0.0 {
                if ppo.residual_to_controller {
                    // The controller's own action is a residual of 0.
                    r.teacher_actions.resize(r.teacher_actions.len() + n * act_size, 0.0);
                } else {
                    for a in self.env.teacher_actions() {
                        r.teacher_actions.extend(a.iter().map(|x| *x as f32));
                    }
                }
            }
            let (mut rewards, episodes) = self.env.step(&actions_f64);
            let mut dones = vec![false; n];
            for ep in &episodes {
                dones[ep.env] = true;
                if ep.ending == Ending::Timeout && ppo.timeout_bootstrap {
                    rewards[ep.env] += ppo.gamma * value[ep.env];
                }
            }
            r.observations.extend_from_slice(&x);
            r.means.extend_from_slice(&mean);
            r.values.push(value);
            r.rewards.push(rewards);
            r.dones.push(dones);
            r.episodes.extend(episodes);
        }
        let x = self.normalized_observations();
        let out = policy.forward(Tensor::from_data(TensorData::new(x, [n, obs_size]), &device));
        r.last_values = to_f64(out.value.into_data());
        r
    }

    /// This step's observations, folded into the running statistics, then normalised.
    pub(super) fn normalized_observations(&mut self) -> Vec<f32> {
        self.env.observations_into(&mut self.raw);
        if let Some(i) = self.raw.iter().position(|x| !x.is_finite()) {
            let size = self.env.observation_size();
            let slice = self.env.observation_name(i % size);
            panic!(
                "environment {} produced a non-finite observation ({} in slice {slice:?}, index {})",
                i / size,
                self.raw[i],
                i % size
            );
        }
        self.normalizer.update(&self.raw);
        let mut x = self.raw.clone();
        self.normalizer.apply(&mut x);
        x
    }

    fn metrics(&self, r: &Rollout, losses: Losses, samples: f64, rollout_s: f64, update_s: f64) -> IterationMetrics {
        let episodes = &self.recent;
        let count = episodes.len() as f64;
        let mean_of = |f: &dyn Fn(&EpisodeReport) -> f64| {
            if episodes.is_empty() { f64::NAN } else { episodes.iter().map(f).sum::<f64>() / count }
        };
        let mut values = vec![
            ("iteration".to_string(), self.iteration as f64),
            ("env_steps".into(), self.env_steps as f64),
            ("episodes_ended".into(), r.episodes.len() as f64),
            ("mean_return".into(), mean_of(&|e| e.total_return)),
            ("success_rate".into(), mean_of(&|e| f64::from(u8::from(e.success)))),
            ("fall_rate".into(), mean_of(&|e| f64::from(u8::from(e.ending == Ending::Fell)))),
            // Episodes that ended pinned against an obstacle (`xnav_core::task::failure`).
            (
                "stuck_rate".into(),
                mean_of(&|e| f64::from(u8::from(e.failure == xnav_core::task::failure::Failure::Stuck))),
            ),
            ("mean_forward_speed_mps".into(), mean_of(&|e| e.progress_speed)),
            ("mean_speed_to_goal_mps".into(), mean_of(&|e| e.speed_to_goal)),
            ("mean_episode_steps".into(), mean_of(&|e| e.steps as f64)),
            // Episodes of this iteration whose simulation blew up; they were reset.
            ("diverged_episodes".into(), r.episodes.iter().filter(|e| e.ending == Ending::Diverged).count() as f64),
        ];
        for (k, name) in self.term_names.iter().enumerate() {
            values.push((format!("term_{name}"), mean_of(&|e| e.term_sums[k])));
        }
        let levels = self.levels();
        let level_count = self.env.level_count();
        values.push(("mean_level".into(), levels.iter().map(|l| f64::from(*l)).sum::<f64>() / levels.len() as f64));
        for level in 0..level_count {
            values.push((
                format!("level_{level}_fraction"),
                levels.iter().filter(|l| **l as usize == level).count() as f64 / levels.len() as f64,
            ));
        }
        values.extend([
            ("surrogate_loss".into(), losses.surrogate),
            ("value_loss".into(), losses.value),
            ("entropy".into(), losses.entropy),
            ("kl".into(), losses.kl),
            ("grad_norm".into(), losses.grad_norm),
            ("skipped_minibatches".into(), losses.skipped as f64),
            ("imitation_loss".into(), losses.imitation),
            ("imitation_coef".into(), r.imitation_coef),
            ("learning_rate".into(), self.learner.learning_rate),
            ("noise_std".into(), r.log_std.iter().map(|s| s.exp()).sum::<f64>() / r.log_std.len() as f64),
            ("rollout_samples_per_s".into(), samples / rollout_s.max(1e-9)),
            ("update_samples_per_s".into(), samples / update_s.max(1e-9)),
            ("samples_per_s".into(), samples / (rollout_s + update_s).max(1e-9)),
            ("rollout_s".into(), rollout_s),
            ("update_s".into(), update_s),
        ]);
        IterationMetrics { values }
    }
}

impl<E: VecEnvironment> Trainer<E> {
    /// Writes a checkpoint with `meta` and the environments' `envs` states (any environment;
    /// [`Trainer::checkpoint`] is the experts' form, which also replays episodes in progress).
    pub fn checkpoint_as(&mut self, dir: &Path, meta: PolicyMeta, envs: Vec<EnvState>) -> Result<PathBuf, LearnError> {
        Checkpoint::write(
            dir,
            self.iteration,
            &self.learner.model,
            &self.learner.optim,
            super::checkpoint::TrainerState {
                meta,
                iteration: self.iteration,
                learning_rate: self.learner.learning_rate,
                env_steps: self.env_steps,
                normalizer: self.normalizer.clone(),
                envs,
                recent_episodes: self.recent.iter().cloned().collect(),
            },
        )
    }

    /// Loads a checkpoint's networks, optimiser, statistics and counters (any environment: the
    /// caller restores its environments and then calls [`Trainer::desynchronize_envs`]).
    pub fn load_learning_state(&mut self, checkpoint: &Checkpoint) -> Result<(), LearnError> {
        let model = self.learner.model.clone();
        self.learner.model = checkpoint.load_model(model)?;
        self.learner.optim = checkpoint.load_optimizer(adam())?;
        self.normalizer = checkpoint.state.normalizer.clone();
        self.learner.learning_rate = checkpoint.state.learning_rate;
        self.iteration = checkpoint.state.iteration;
        self.env_steps = checkpoint.state.env_steps;
        self.recent = checkpoint.state.recent_episodes.iter().cloned().collect();
        Ok(())
    }

    /// Spreads the environments over their episodes again, from the trainer's seed and
    /// iteration (after they were restored at episode starts).
    pub fn desynchronize_envs(&mut self) {
        self.env.desynchronize(self.seed, self.iteration);
    }
}

impl Trainer<ExpertEnvs> {
    /// A fresh trainer for `setup`'s expert, with its seed, environments and networks.
    pub fn new(setup: ExpertSetup) -> Self {
        let ppo = setup.ppo();
        let (seed, device) = (setup.seed(), setup.device.clone());
        let learner = Learner::new_seeded(setup.observation_size(), setup.action_size(), &ppo, &device, seed);
        let env = ExpertEnvs::new(setup, ppo.num_envs, seed);
        Self::assemble(env, ppo, seed, &device, learner)
    }

    /// What the expert trains on.
    pub fn setup(&self) -> &ExpertSetup {
        &self.env.setup
    }

    /// A trainer at the state a checkpoint holds.
    pub fn resume(setup: ExpertSetup, checkpoint: &Checkpoint) -> Result<Self, LearnError> {
        let mut trainer = Self::new(setup);
        let meta = trainer.meta();
        if checkpoint.state.meta != meta {
            return Err(LearnError::Checkpoint(format!(
                "the checkpoint was trained with different networks or observations ({:?}) than this configuration \
                    asks for ({:?})",
                checkpoint.state.meta, meta
            )));
        }
        if checkpoint.state.envs.len() != trainer.env.len() {
            return Err(LearnError::Checkpoint(format!(
                "the checkpoint has {} environments, this configuration {}",
                checkpoint.state.envs.len(),
                trainer.env.len()
            )));
        }
        trainer.load_learning_state(checkpoint)?;
        let states = &checkpoint.state.envs;
        if states.iter().all(|s| s.episode.is_some()) {
            trainer.env.vec.restore_mid_episode(
                states.iter().map(|s| (s.level, s.episode_count, s.episode.clone().unwrap_or_default())).collect(),
            );
        } else {
            for (env, state) in trainer.env.vec.envs.iter_mut().zip(states) {
                env.restore(state.level, state.episode_count);
            }
            trainer.env.desynchronize(trainer.seed, trainer.iteration);
        }
        Ok(trainer)
    }

    /// The networks' shape, for the checkpoint and the policy file.
    pub fn meta(&self) -> PolicyMeta {
        let (ppo, setup) = (&self.ppo, &self.env.setup);
        PolicyMeta {
            group: setup.group,
            observation_size: setup.observation_size(),
            action_size: setup.action_size(),
            actor_hidden: ppo.actor_hidden.clone(),
            critic_hidden: ppo.critic_hidden.clone(),
            residual_to_controller: ppo.residual_to_controller,
            on_learned_locomotion: setup.locomotion.is_some(),
        }
    }

    /// Writes a checkpoint of the current state, the episodes in progress included (see the
    /// module's note on resuming); training goes on undisturbed.
    pub fn checkpoint(&mut self, dir: &Path) -> Result<PathBuf, LearnError> {
        let envs = self
            .env
            .vec
            .envs
            .iter()
            .map(|e| EnvState { level: e.level, episode_count: e.episode_count(), episode: Some(e.episode_progress()) })
            .collect();
        let meta = self.meta();
        self.checkpoint_as(dir, meta, envs)
    }
}
