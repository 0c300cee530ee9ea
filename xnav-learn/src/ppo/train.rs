//! The PPO loop (Schulman et al. 2017, in the form of rsl_rl that the paper's Isaac Lab stack
//! uses): rollouts on a [`VecEnv`], GAE, clipped surrogate and clipped value loss, entropy
//! bonus, minibatch epochs, a global gradient-norm clip and the KL-adaptive learning rate.
//!
//! Every random draw of iteration `i` comes from a stream derived from (seed, group, i), and a
//! checkpoint saves each environment's episode in progress (its start and the commands applied
//! since, replayed on resume), so a run resumed from a checkpoint continues exactly as the
//! uninterrupted run would have, and taking a checkpoint disturbs nothing.

use std::path::{Path, PathBuf};

use burn::optim::ModuleOptimizer;
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;

use xnav_core::config::environment::TrainingGrid;
use xnav_core::config::experiment::{ActionPrior, Ppo, Settings};
use xnav_core::config::robot::{RobotFile, RobotGroup};
use xnav_core::rng::{Rng, derive};
use xnav_core::task::env::{Ending, EpisodeReport, NavEnv, VecEnv};
use xnav_core::task::layout::{action_size, expert_layout};

use super::checkpoint::{Checkpoint, EnvState, PolicyMeta};
use super::gae::{gae, mean_std};
use super::grad::clip_global_norm;
use super::model::{ActorCritic, entropy, log_prob, log_prob_f64};
use super::normalizer::Normalizer;

/// What one expert is trained on.
#[derive(Clone)]
pub struct ExpertSetup {
    pub settings: Settings,
    pub group: RobotGroup,
    pub template_name: String,
    pub template: RobotFile,
    pub grid: TrainingGrid,
    /// Environment-stepping threads.
    pub threads: usize,
    pub device: Device,
}

impl ExpertSetup {
    /// The PPO values of this group (the shared ones with the group's changes).
    pub fn ppo(&self) -> Ppo {
        self.settings.experts.ppo.for_group(self.group)
    }

    pub fn make_envs(&self, count: usize, seed: u64) -> Vec<NavEnv> {
        (0..count).map(|i| NavEnv::new(&self.settings, &self.grid, self.group, &self.template_name, &self.template, i, seed)).collect()
    }

    pub fn observation_size(&self) -> usize {
        expert_layout(self.group.kind(), &self.settings.experts.height_scan, self.action_prior().is_some()).size()
    }

    /// The group's declared gait prior.
    pub fn action_prior(&self) -> Option<ActionPrior> {
        self.settings.experts.action_prior(self.group)
    }

    pub fn action_size(&self) -> usize {
        action_size(self.group.kind())
    }

    fn seed(&self) -> u64 {
        derive(self.settings.seed, &["expert", self.group.snake_name()])
    }
}

/// One iteration's numbers, one row of `metrics.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationMetrics {
    pub values: Vec<(String, f64)>,
}

impl IterationMetrics {
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
}

pub struct Trainer {
    pub setup: ExpertSetup,
    pub(super) venv: VecEnv,
    pub learner: Learner,
    pub normalizer: Normalizer,
    /// Iterations done.
    pub iteration: usize,
    pub env_steps: u64,
    term_names: Vec<&'static str>,
    pub(super) raw: Vec<f32>,
    /// The most recent finished episodes (as many as there are environments): episode metrics
    /// are over this window, since with episodes of hundreds of steps most iterations end none.
    recent: std::collections::VecDeque<EpisodeReport>,
}

/// The networks and their optimiser: what PPO's update changes.
pub struct Learner {
    pub model: ActorCritic,
    optim: ModuleOptimizer,
    pub learning_rate: f64,
    /// The autodiff device.
    pub(super) device: Device,
}

impl Learner {
    /// Networks initialised from `seed` (see [`crate::device::seeded`]).
    pub fn new_seeded(observations: usize, actions: usize, ppo: &Ppo, device: &Device, seed: u64) -> Self {
        let device = device.clone().autodiff();
        let model = crate::device::seeded(&device, seed, || ActorCritic::new(observations, actions, &ppo.actor_hidden, &ppo.critic_hidden, ppo.init_noise_std, &device));
        Self { model, optim: adam(), learning_rate: ppo.learning_rate, device }
    }

    /// PPO's update on one rollout: `learning_epochs` passes of `minibatches` minibatches.
    pub fn update(&mut self, r: &Rollout, ppo: &Ppo, rng: &mut Rng) -> Losses {
        let (advantages, returns) = gae(&r.rewards, &r.values, &r.dones, &r.last_values, ppo.gamma, ppo.gae_lambda);
        let advantages: Vec<f64> = advantages.into_iter().flatten().collect();
        let returns: Vec<f64> = returns.into_iter().flatten().collect();
        let old_values: Vec<f64> = r.values.iter().flatten().copied().collect();
        let (a_mean, a_std) = mean_std(advantages.iter().copied());
        let advantages: Vec<f64> = advantages.iter().map(|a| (a - a_mean) / (a_std + 1e-8)).collect();

        let batch = advantages.len();
        let obs_size = r.observations.len() / advantages.len().max(1);
        let act_size = r.log_std.len();
        let minibatch = (batch / ppo.minibatches.max(1)).max(1);
        let dev = self.device.clone();
        let old_std: Vec<f64> = r.log_std.iter().map(|s| s.exp()).collect();
        let mut losses = Losses::default();
        let mut updates = 0.0;
        let debug_kl = std::env::var_os("PPO_DEBUG_KL").is_some();
        for _ in 0..ppo.learning_epochs {
            let order = permutation(batch, rng);
            for chunk in order.chunks(minibatch) {
                if chunk.len() < minibatch {
                    continue;
                }
                let m = chunk.len();
                let gather = |src: &[f32], width: usize| -> Vec<f32> {
                    let mut out = Vec::with_capacity(m * width);
                    for &i in chunk {
                        out.extend_from_slice(&src[i * width..(i + 1) * width]);
                    }
                    out
                };
                let pick = |src: &[f64]| -> Vec<f32> { chunk.iter().map(|&i| src[i] as f32).collect() };
                let obs = Tensor::<2>::from_data(TensorData::new(gather(&r.observations, obs_size), [m, obs_size]), &dev);
                let actions = Tensor::<2>::from_data(TensorData::new(gather(&r.actions, act_size), [m, act_size]), &dev);
                let old_means = gather(&r.means, act_size);
                let old_log_prob = Tensor::<1>::from_data(TensorData::new(pick(&r.log_probs), [m]), &dev);
                let adv = Tensor::<1>::from_data(TensorData::new(pick(&advantages), [m]), &dev);
                let ret = Tensor::<1>::from_data(TensorData::new(pick(&returns), [m]), &dev);
                let old_value = Tensor::<1>::from_data(TensorData::new(pick(&old_values), [m]), &dev);

                let out = self.model.forward(obs);
                let new_log_std = to_f64(out.log_std.clone().into_data());
                let kl = {
                    let means = out.mean.clone().into_data().try_to_vec::<f32>().expect("f32 means");
                    kl_divergence(&old_means, &old_std, &means, &new_log_std, act_size)
                };
                if debug_kl {
                    eprintln!("kl {kl:.5} lr {:.6}", self.learning_rate);
                }
                if let Some(desired) = ppo.desired_kl {
                    if kl > 2.0 * desired {
                        self.learning_rate = (self.learning_rate / 1.5).max(1e-5);
                    } else if kl < desired / 2.0 && kl > 0.0 {
                        self.learning_rate = (self.learning_rate * 1.5).min(ppo.max_learning_rate);
                    }
                }
                let new_log_prob = log_prob(actions, out.mean.clone(), out.log_std.clone());
                let ratio = (new_log_prob - old_log_prob).exp();
                let clip = ppo.clip_ratio;
                let surrogate = -(adv.clone() * ratio.clone());
                let clipped = -(adv * ratio.clamp(1.0 - clip, 1.0 + clip));
                let surrogate_loss = surrogate.max_pair(clipped).mean();
                let value_loss = if ppo.clip_value_loss {
                    let value_clipped = old_value.clone() + (out.value.clone() - old_value).clamp(-clip, clip);
                    (out.value - ret.clone()).powi_scalar(2).max_pair((value_clipped - ret).powi_scalar(2)).mean()
                } else {
                    (out.value - ret).powi_scalar(2).mean()
                };
                let entropy = entropy(out.log_std);
                let mut loss = surrogate_loss.clone() + value_loss.clone().mul_scalar(ppo.value_loss_coef) - entropy.clone().mul_scalar(ppo.entropy_coef);
                if r.imitation_coef > 0.0 && !r.teacher_actions.is_empty() {
                    let teacher = Tensor::<2>::from_data(TensorData::new(gather(&r.teacher_actions, act_size), [m, act_size]), &dev);
                    let imitation = (out.mean.clone() - teacher).powi_scalar(2).mean();
                    losses.imitation += f64::from(imitation.clone().into_scalar::<f32>());
                    loss = loss + imitation.mul_scalar(r.imitation_coef);
                }
                let mut grads = GradientsParams::from_grads(loss.backward(), &self.model);
                // The actor and the critic are clipped each on its own: under one joint norm a
                // spike of the value loss shrinks the actor's gradient for a step, and Adam's
                // per-parameter scaling then takes oversized actor steps once it recovers
                // (measured here: KL above 10 within one update at a rate of 1e-5).
                let actor_norm = clip_global_norm(&self.model.actor, &mut grads, ppo.max_grad_norm);
                let critic_norm = clip_global_norm(&self.model.critic, &mut grads, ppo.max_grad_norm);
                let norm = actor_norm.hypot(critic_norm);
                if !norm.is_finite() {
                    // A non-finite gradient would poison every parameter through Adam's moments.
                    losses.skipped += 1;
                    continue;
                }
                self.model = self.optim.step(self.learning_rate, self.model.clone(), grads);

                losses.surrogate += f64::from(surrogate_loss.into_scalar::<f32>());
                losses.value += f64::from(value_loss.into_scalar::<f32>());
                losses.entropy += f64::from(entropy.into_scalar::<f32>());
                losses.kl += kl;
                losses.grad_norm += norm;
                updates += 1.0;
            }
        }
        if updates > 0.0 {
            losses.surrogate /= updates;
            losses.value /= updates;
            losses.entropy /= updates;
            losses.kl /= updates;
            losses.grad_norm /= updates;
            losses.imitation /= updates;
        }
        losses
    }
}

/// A rollout, step-major: `observations` and `actions` are rows of `[step][env]`.
pub struct Rollout {
    pub observations: Vec<f32>,
    pub actions: Vec<f32>,
    pub log_probs: Vec<f64>,
    pub values: Vec<Vec<f64>>,
    pub means: Vec<f32>,
    pub rewards: Vec<Vec<f64>>,
    pub dones: Vec<Vec<bool>>,
    pub last_values: Vec<f64>,
    pub log_std: Vec<f64>,
    pub episodes: Vec<EpisodeReport>,
    /// The scripted controller's action at every rollout state (rows like `actions`), when the
    /// update imitates it; empty otherwise.
    pub teacher_actions: Vec<f32>,
    /// The weight of the imitation term in this update (0: none).
    pub imitation_coef: f64,
}

impl Rollout {
    /// Random data of a rollout's shape, for benchmarking the update alone.
    pub fn synthetic(steps: usize, envs: usize, observations: usize, actions: usize, seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let mut gauss = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.normal() as f32).collect() };
        let observations_v = gauss(steps * envs * observations);
        let actions_v = gauss(steps * envs * actions);
        let means = gauss(steps * envs * actions);
        let mut rng = Rng::new(seed ^ 1);
        Self {
            observations: observations_v,
            actions: actions_v,
            log_probs: (0..steps * envs).map(|_| -(actions as f64) * 1.4 + 0.1 * rng.normal()).collect(),
            values: (0..steps).map(|_| (0..envs).map(|_| rng.normal()).collect()).collect(),
            means,
            rewards: (0..steps).map(|_| (0..envs).map(|_| 0.1 * rng.normal()).collect()).collect(),
            dones: (0..steps).map(|_| (0..envs).map(|_| rng.unit() < 0.01).collect()).collect(),
            last_values: (0..envs).map(|_| rng.normal()).collect(),
            log_std: vec![0.0; actions],
            episodes: Vec::new(),
            teacher_actions: Vec::new(),
            imitation_coef: 0.0,
        }
    }
}

impl Trainer {
    pub fn new(setup: ExpertSetup) -> Self {
        let ppo = setup.ppo();
        let learner = Learner::new_seeded(setup.observation_size(), setup.action_size(), &ppo, &setup.device, setup.seed());
        let envs = setup.make_envs(ppo.num_envs, setup.seed());
        let term_names = envs[0].term_names();
        let mut venv = VecEnv::new(envs, setup.threads);
        desynchronize(&mut venv, setup.seed(), 0);
        Self {
            normalizer: Normalizer::new(setup.observation_size(), ppo.normalize_observations),
            learner,
            iteration: 0,
            env_steps: 0,
            term_names,
            venv,
            setup,
            raw: Vec::new(),
            recent: std::collections::VecDeque::new(),
        }
    }

    /// A trainer at the state a checkpoint holds.
    pub fn resume(setup: ExpertSetup, checkpoint: &Checkpoint) -> Result<Self, String> {
        let mut trainer = Self::new(setup);
        let meta = trainer.meta();
        if checkpoint.state.meta != meta {
            return Err(format!("the checkpoint was trained with different networks or observations ({:?}) than this configuration asks for ({:?})", checkpoint.state.meta, meta));
        }
        if checkpoint.state.envs.len() != trainer.venv.len() {
            return Err(format!("the checkpoint has {} environments, this configuration {}", checkpoint.state.envs.len(), trainer.venv.len()));
        }
        let model = trainer.learner.model.clone();
        trainer.learner.model = checkpoint.load_model(model)?;
        trainer.learner.optim = checkpoint.load_optimizer(adam())?;
        trainer.normalizer = checkpoint.state.normalizer.clone();
        trainer.learner.learning_rate = checkpoint.state.learning_rate;
        trainer.iteration = checkpoint.state.iteration;
        trainer.env_steps = checkpoint.state.env_steps;
        trainer.recent = checkpoint.state.recent_episodes.iter().cloned().collect();
        let states = &checkpoint.state.envs;
        if states.iter().all(|s| s.episode.is_some()) {
            trainer.venv.restore_mid_episode(states.iter().map(|s| (s.level, s.episode_count, s.episode.clone().unwrap_or_default())).collect());
        } else {
            for (env, state) in trainer.venv.envs.iter_mut().zip(states) {
                env.restore(state.level, state.episode_count);
            }
            desynchronize(&mut trainer.venv, trainer.setup.seed(), trainer.iteration);
        }
        Ok(trainer)
    }

    pub fn meta(&self) -> PolicyMeta {
        let ppo = self.setup.ppo();
        PolicyMeta {
            group: self.setup.group,
            observation_size: self.setup.observation_size(),
            action_size: self.setup.action_size(),
            actor_hidden: ppo.actor_hidden.clone(),
            critic_hidden: ppo.critic_hidden.clone(),
            residual_to_controller: ppo.residual_to_controller,
        }
    }

    pub fn model(&self) -> &ActorCritic {
        &self.learner.model
    }

    pub fn term_names(&self) -> &[&'static str] {
        &self.term_names
    }

    /// Writes a checkpoint of the current state, the episodes in progress included (see the
    /// module's note on resuming); training goes on undisturbed.
    pub fn checkpoint(&mut self, dir: &Path) -> Result<PathBuf, String> {
        let envs = self.venv.envs.iter().map(|e| EnvState { level: e.level, episode_count: e.episode_count(), episode: Some(e.episode_progress()) }).collect();
        let path = Checkpoint::write(
            dir,
            self.iteration,
            &self.learner.model,
            &self.learner.optim,
            super::checkpoint::TrainerState {
                meta: self.meta(),
                iteration: self.iteration,
                learning_rate: self.learner.learning_rate,
                env_steps: self.env_steps,
                normalizer: self.normalizer.clone(),
                envs,
                recent_episodes: self.recent.iter().cloned().collect(),
            },
        )?;
        Ok(path)
    }

    /// Current curriculum level of every environment.
    pub fn levels(&self) -> Vec<u32> {
        self.venv.envs.iter().map(|e| e.level).collect()
    }

    /// One PPO iteration: a rollout, then the update. Returns the iteration's metrics.
    pub fn iterate(&mut self) -> IterationMetrics {
        let seed = derive(self.setup.seed(), &["iteration", &self.iteration.to_string()]);
        let mut rng = Rng::new(seed);
        let started = std::time::Instant::now();
        let rollout = self.rollout(&mut rng);
        let rollout_s = started.elapsed().as_secs_f64();
        let started = std::time::Instant::now();
        let ppo = self.setup.ppo();
        let losses = self.learner.update(&rollout, &ppo, &mut rng);
        let update_s = started.elapsed().as_secs_f64();
        self.iteration += 1;
        for episode in &rollout.episodes {
            if self.recent.len() == self.venv.len().max(1) {
                self.recent.pop_front();
            }
            self.recent.push_back(episode.clone());
        }
        let samples = (rollout.rewards.len() * self.venv.len()) as f64;
        self.env_steps += samples as u64;
        self.metrics(&rollout, losses, samples, rollout_s, update_s)
    }

    fn rollout(&mut self, rng: &mut Rng) -> Rollout {
        let ppo = self.setup.ppo();
        let n = self.venv.len();
        let obs_size = self.setup.observation_size();
        let act_size = self.setup.action_size();
        let policy = self.learner.model.valid();
        let device = self.setup.device.clone();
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
                    for a in self.venv.goal_seeking_raw_actions() {
                        r.teacher_actions.extend(a.iter().map(|x| *x as f32));
                    }
                }
            }
            let commands = self.venv.expert_commands(&actions_f64);
            let (mut rewards, episodes) = self.venv.step(&commands);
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
        self.venv.expert_observations_into(&mut self.raw);
        if let Some(i) = self.raw.iter().position(|x| !x.is_finite()) {
            let size = self.setup.observation_size();
            let layout = expert_layout(self.setup.group.kind(), &self.setup.settings.experts.height_scan, self.setup.action_prior().is_some());
            let slice = layout.slices.iter().find(|s| (s.start..s.start + s.len).contains(&(i % size))).map_or("?", |s| s.name);
            panic!("environment {} produced a non-finite observation ({} in slice {slice:?}, index {})", i / size, self.raw[i], i % size);
        }
        self.normalizer.update(&self.raw);
        let mut x = self.raw.clone();
        self.normalizer.apply(&mut x);
        x
    }

    fn metrics(&self, r: &Rollout, losses: Losses, samples: f64, rollout_s: f64, update_s: f64) -> IterationMetrics {
        let episodes = &self.recent;
        let count = episodes.len() as f64;
        let mean_of = |f: &dyn Fn(&EpisodeReport) -> f64| if episodes.is_empty() { f64::NAN } else { episodes.iter().map(f).sum::<f64>() / count };
        let mut values = vec![
            ("iteration".to_string(), self.iteration as f64),
            ("env_steps".into(), self.env_steps as f64),
            ("episodes_ended".into(), r.episodes.len() as f64),
            ("mean_return".into(), mean_of(&|e| e.total_return)),
            ("success_rate".into(), mean_of(&|e| f64::from(u8::from(e.success)))),
            ("fall_rate".into(), mean_of(&|e| f64::from(u8::from(e.ending == Ending::Fell)))),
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
        let level_count = self.setup.grid.levels as usize;
        values.push(("mean_level".into(), levels.iter().map(|l| f64::from(*l)).sum::<f64>() / levels.len() as f64));
        for level in 0..level_count {
            values.push((format!("level_{level}_fraction"), levels.iter().filter(|l| **l as usize == level).count() as f64 / levels.len() as f64));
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

#[derive(Debug, Default, Clone, Copy)]
pub struct Losses {
    surrogate: f64,
    value: f64,
    entropy: f64,
    kl: f64,
    grad_norm: f64,
    /// Minibatches whose gradient was not finite, left out of the update.
    skipped: usize,
    /// Mean squared distance of the actor's mean from the scripted controller's action.
    imitation: f64,
}

/// Moves every environment's clock to a random point of its episode (drawn from the seed and
/// the iteration, so a resumed run draws the same).
fn desynchronize(venv: &mut VecEnv, seed: u64, iteration: usize) {
    let mut rng = Rng::new(derive(seed, &["desynchronize", &iteration.to_string()]));
    for env in &mut venv.envs {
        let steps = env.steps_per_episode() as u64;
        env.start_late(rng.below(steps) as usize);
    }
}

pub(super) fn adam() -> ModuleOptimizer {
    // PyTorch's epsilon (burn's default is 1e-5), as rsl_rl runs it.
    AdamConfig::new().with_epsilon(1e-8).init()
}

pub(crate) fn to_f64(data: TensorData) -> Vec<f64> {
    data.try_to_vec::<f32>().expect("f32 tensor").into_iter().map(f64::from).collect()
}

/// A uniformly random permutation of 0..n.
fn permutation(n: usize, rng: &mut Rng) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    rng.shuffle(&mut order);
    order
}

/// Mean KL(old ‖ new) between diagonal Gaussians, rows of `width` means.
pub fn kl_divergence(old_means: &[f32], old_std: &[f64], new_means: &[f32], new_log_std: &[f64], width: usize) -> f64 {
    let rows = old_means.len() / width;
    let mut total = 0.0;
    for r in 0..rows {
        for k in 0..width {
            let (mo, mn) = (f64::from(old_means[r * width + k]), f64::from(new_means[r * width + k]));
            let (so, sn) = (old_std[k], new_log_std[k].exp());
            total += (sn / so + 1e-5).ln() + (so * so + (mo - mn).powi(2)) / (2.0 * sn * sn) - 0.5;
        }
    }
    total / rows.max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kl_of_identical_gaussians_is_zero_and_grows_with_the_mean_gap() {
        let same = kl_divergence(&[0.5, -1.0], &[0.3, 2.0], &[0.5, -1.0], &[0.3f64.ln(), 2.0f64.ln()], 2);
        assert!(same.abs() < 1e-4, "{same}");
        // KL of N(0,1) to N(1,1) is 1/2.
        let shifted = kl_divergence(&[0.0], &[1.0], &[1.0], &[0.0], 1);
        assert!((shifted - 0.5).abs() < 1e-4, "{shifted}");
    }

    #[test]
    fn permutation_is_a_permutation() {
        let mut rng = Rng::new(3);
        let mut p = permutation(100, &mut rng);
        p.sort_unstable();
        assert_eq!(p, (0..100).collect::<Vec<_>>());
    }
}

#[cfg(test)]
mod learning_tests {
    use super::*;

    fn bandit_ppo() -> Ppo {
        Ppo {
            num_envs: 256,
            steps_per_env: 1,
            iterations: 0,
            learning_rate: 3e-3,
            actor_hidden: vec![32],
            critic_hidden: vec![32],
            gamma: 0.99,
            gae_lambda: 0.95,
            clip_ratio: 0.2,
            learning_epochs: 4,
            minibatches: 4,
            value_loss_coef: 1.0,
            entropy_coef: 0.0,
            max_grad_norm: 1.0,
            desired_kl: Some(0.01),
            max_learning_rate: 3e-3,
            init_noise_std: 0.5,
            normalize_observations: false,
            checkpoint_every: 1,
            timeout_bootstrap: true,
            clip_value_loss: true,
            warm_start: None,
            residual_to_controller: false,
            action_clip: 10.0,
            groups: Default::default(),
        }
    }

    /// A contextual bandit: observation x ∈ [−1, 1]², reward −‖a − (x₀ + x₁, x₀ − x₁)‖².
    /// PPO's update must move the mean action onto the optimum; a sign error, a wrong
    /// log-density or misaligned rows would leave it where it started.
    #[test]
    fn ppo_learns_a_contextual_bandit() {
        let ppo = bandit_ppo();
        let device = Device::flex();
        let mut learner = Learner::new_seeded(2, 2, &ppo, &device, 11);
        let mut rng = Rng::new(11);
        let optimum = |x: &[f32]| [f64::from(x[0] + x[1]), f64::from(x[0] - x[1])];
        let error = |learner: &Learner, rng: &mut Rng| -> f64 {
            let x: Vec<f32> = (0..2 * 256).map(|_| rng.uniform(-1.0, 1.0) as f32).collect();
            let out = learner.model.valid().forward(Tensor::from_data(TensorData::new(x.clone(), [256, 2]), &device));
            let mean = to_f64(out.mean.into_data());
            (0..256)
                .map(|e| {
                    let o = optimum(&x[2 * e..2 * e + 2]);
                    (mean[2 * e] - o[0]).powi(2) + (mean[2 * e + 1] - o[1]).powi(2)
                })
                .sum::<f64>()
                / 256.0
        };
        let before = error(&learner, &mut rng);
        for _ in 0..60 {
            let n = ppo.num_envs;
            let x: Vec<f32> = (0..2 * n).map(|_| rng.uniform(-1.0, 1.0) as f32).collect();
            let policy = learner.model.valid();
            let out = policy.forward(Tensor::from_data(TensorData::new(x.clone(), [n, 2]), &device));
            let mean: Vec<f32> = out.mean.into_data().try_to_vec::<f32>().unwrap();
            let values = to_f64(out.value.into_data());
            let log_std = to_f64(policy.log_std.val().into_data());
            let (mut actions, mut log_probs, mut rewards) = (Vec::new(), Vec::new(), Vec::new());
            for e in 0..n {
                let m = [f64::from(mean[2 * e]), f64::from(mean[2 * e + 1])];
                let a = [m[0] + log_std[0].exp() * rng.normal(), m[1] + log_std[1].exp() * rng.normal()];
                let o = optimum(&x[2 * e..2 * e + 2]);
                rewards.push(-((a[0] - o[0]).powi(2) + (a[1] - o[1]).powi(2)));
                log_probs.push(log_prob_f64(&a, &m, &log_std));
                actions.extend(a.iter().map(|v| *v as f32));
            }
            let rollout = Rollout {
                observations: x,
                actions,
                log_probs,
                values: vec![values],
                means: mean,
                rewards: vec![rewards],
                dones: vec![vec![true; n]],
                last_values: vec![0.0; n],
                log_std,
                episodes: Vec::new(),
                teacher_actions: Vec::new(),
                imitation_coef: 0.0,
            };
            learner.update(&rollout, &ppo, &mut rng);
        }
        let after = error(&learner, &mut rng);
        assert!(after < 0.1 * before && after < 0.1, "squared error of the mean action {before:.3} → {after:.3}");
    }
}
