//! PPO's update (Schulman et al. 2017, as rsl_rl runs it): GAE, the clipped surrogate and
//! value losses, the entropy bonus, minibatch epochs, per-network gradient-norm clipping and the
//! KL-adaptive learning rate, on one [`Rollout`].

use burn::optim::ModuleOptimizer;
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;

use xnav_core::config::experiment::Ppo;
use xnav_core::rng::Rng;

use super::gae::{gae, mean_std};
use super::grad::clip_global_norm;
use super::model::{ActorCritic, entropy, log_prob};
use super::storage::Rollout;

/// The networks and their optimiser: what PPO's update changes.
pub struct Learner {
    /// The actor, the critic and the log-std, on the autodiff device.
    pub model: ActorCritic,
    pub(super) optim: ModuleOptimizer,
    /// Adam's rate now (the KL schedule moves it).
    pub learning_rate: f64,
    /// The autodiff device.
    pub(super) device: Device,
}

impl Learner {
    /// Networks initialised from `seed` (see [`crate::device::seeded`]).
    pub fn new_seeded(observations: usize, actions: usize, ppo: &Ppo, device: &Device, seed: u64) -> Self {
        let device = device.clone().autodiff();
        let model = crate::device::seeded(&device, seed, || {
            ActorCritic::new(observations, actions, &ppo.actor_hidden, &ppo.critic_hidden, ppo.init_noise_std, &device)
        });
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
                let obs =
                    Tensor::<2>::from_data(TensorData::new(gather(&r.observations, obs_size), [m, obs_size]), &dev);
                let actions =
                    Tensor::<2>::from_data(TensorData::new(gather(&r.actions, act_size), [m, act_size]), &dev);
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
                let mut loss = surrogate_loss.clone() + value_loss.clone().mul_scalar(ppo.value_loss_coef)
                    - entropy.clone().mul_scalar(ppo.entropy_coef);
                if r.imitation_coef > 0.0 && !r.teacher_actions.is_empty() {
                    let teacher = Tensor::<2>::from_data(
                        TensorData::new(gather(&r.teacher_actions, act_size), [m, act_size]),
                        &dev,
                    );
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

/// One update's mean losses and diagnostics, over its minibatches.
#[derive(Debug, Default, Clone, Copy)]
pub struct Losses {
    pub(super) surrogate: f64,
    pub(super) value: f64,
    pub(super) entropy: f64,
    pub(super) kl: f64,
    pub(super) grad_norm: f64,
    /// Minibatches whose gradient was not finite, left out of the update.
    pub(super) skipped: usize,
    /// Mean squared distance of the actor's mean from the scripted controller's action.
    pub(super) imitation: f64,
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
pub(crate) mod learning_tests {
    use super::*;
    use crate::ppo::model::log_prob_f64;

    /// Small PPO settings for tests on toy problems (the bandit here, `point_mass`).
    pub(crate) fn bandit_ppo() -> Ppo {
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
