//! A warm start for PPO from the privileged scripted controller (lever 3 of the experts issue;
//! Pfeiffer et al. 2018 report 5× less RL time for laser navigation this way). The controller
//! drives the training environments; the actor's mean is then regressed onto its actions and the
//! critic onto its discounted returns, so PPO's first updates start from a policy that reaches
//! goals and a critic that already ranks states, instead of from noise.

use burn::optim::GradientsParams;
use burn::prelude::*;

use xnav_core::config::experiment::WarmStart;
use xnav_core::rng::{Rng, derive};

use super::environment::ExpertEnvs;
use super::train::Trainer;

/// What the warm start did, for the log and `metrics.csv`'s first rows.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct WarmStartReport {
    /// Controller steps collected.
    pub samples: usize,
    /// Episodes the controller finished, and the share of them that reached the goal.
    pub episodes: usize,
    /// Of those episodes, the share that reached the goal.
    pub controller_success_rate: f64,
    /// Mean squared error of the actor's mean against the controller's actions, and of the
    /// critic against the returns, after the last epoch.
    pub actor_mse: f64,
    /// The critic's mean squared error against the returns after the last epoch.
    pub critic_mse: f64,
}

impl Trainer<ExpertEnvs> {
    /// Runs the warm start `ws` on this trainer's environments and networks (before the first
    /// iteration). Deterministic: the environments are seeded and minibatches are drawn from a
    /// stream of the run's seed.
    pub fn warm_start(&mut self, ws: &WarmStart, gamma: f64) -> WarmStartReport {
        let n = self.env.vec.len();
        let obs_size = self.env.setup.observation_size();
        let act_size = self.env.setup.action_size();
        let mut raw_obs: Vec<f32> = Vec::with_capacity(ws.steps_per_env * n * obs_size);
        let mut actions: Vec<f32> = Vec::with_capacity(ws.steps_per_env * n * act_size);
        let mut rewards = vec![vec![0.0; n]; ws.steps_per_env];
        let mut dones = vec![vec![false; n]; ws.steps_per_env];
        let (mut episodes, mut successes) = (0usize, 0usize);
        for t in 0..ws.steps_per_env {
            self.normalized_observations();
            raw_obs.extend_from_slice(&self.raw);
            // A residual expert's label for the controller's action is 0: the controller
            // then drives through the residual's own path.
            let raw = if self.env.vec.residual_to_controller() {
                vec![vec![0.0; act_size]; n]
            } else {
                self.env.vec.goal_seeking_raw_actions()
            };
            for a in &raw {
                actions.extend(a.iter().map(|x| *x as f32));
            }
            let commands = super::walking::joint_commands(&mut self.env.vec, &raw, self.env.setup.locomotion());
            let (r, ended) = self.env.vec.step(&commands);
            rewards[t] = r;
            for ep in ended {
                dones[t][ep.env] = true;
                episodes += 1;
                successes += usize::from(ep.success);
            }
        }
        self.env_steps += (ws.steps_per_env * n) as u64;
        // Discounted returns, cut at episode ends. The tail of the buffer has no future: its
        // returns are short, so the critic is fitted only where a full horizon was seen.
        let mut returns = vec![vec![0.0; n]; ws.steps_per_env];
        let mut running = vec![0.0; n];
        for t in (0..ws.steps_per_env).rev() {
            for e in 0..n {
                if dones[t][e] {
                    running[e] = 0.0;
                }
                running[e] = rewards[t][e] + gamma * running[e] * f64::from(u8::from(!dones[t][e]));
                returns[t][e] = running[e];
            }
        }
        let horizon = ((1.0 / (1.0 - gamma)).ceil() as usize * 3).min(ws.steps_per_env / 2);
        let mut x = raw_obs;
        self.normalizer.apply(&mut x);

        let samples = ws.steps_per_env * n;
        let fitted_steps = ws.steps_per_env - horizon;
        let device = self.learner.device.clone();
        let mut optim = super::algorithm::adam();
        let mut rng =
            Rng::new(derive(self.env.setup.settings.seed, &["warm-start", self.env.setup.group.snake_name()]));
        let (mut actor_mse, mut critic_mse) = (f64::NAN, f64::NAN);
        let batch = ws.batch_size.min(samples);
        for _ in 0..ws.epochs {
            let mut order: Vec<usize> = (0..samples).collect();
            rng.shuffle(&mut order);
            let (mut a_sum, mut c_sum, mut count) = (0.0, 0.0, 0.0);
            for chunk in order.chunks(batch) {
                let m = chunk.len();
                let mut o = Vec::with_capacity(m * obs_size);
                let mut a = Vec::with_capacity(m * act_size);
                let mut ret = Vec::with_capacity(m);
                let mut weight = Vec::with_capacity(m);
                for &i in chunk {
                    o.extend_from_slice(&x[i * obs_size..(i + 1) * obs_size]);
                    a.extend_from_slice(&actions[i * act_size..(i + 1) * act_size]);
                    let (t, e) = (i / n, i % n);
                    ret.push(returns[t][e] as f32);
                    weight.push(if t < fitted_steps { 1.0f32 } else { 0.0 });
                }
                let o = Tensor::<2>::from_data(TensorData::new(o, [m, obs_size]), &device);
                let a = Tensor::<2>::from_data(TensorData::new(a, [m, act_size]), &device);
                let ret = Tensor::<1>::from_data(TensorData::new(ret, [m]), &device);
                let weight = Tensor::<1>::from_data(TensorData::new(weight, [m]), &device);
                let out = self.learner.model.forward(o);
                let actor_loss = (out.mean - a).powi_scalar(2).mean();
                let kept = weight.clone().sum().clamp_min(1.0);
                let critic_loss = ((out.value - ret).powi_scalar(2) * weight).sum() / kept;
                let loss = actor_loss.clone() + critic_loss.clone();
                let grads = GradientsParams::from_grads(loss.backward(), &self.learner.model);
                self.learner.model = optim.step(ws.learning_rate, self.learner.model.clone(), grads);
                a_sum += f64::from(actor_loss.into_scalar::<f32>());
                c_sum += f64::from(critic_loss.into_scalar::<f32>());
                count += 1.0;
            }
            actor_mse = a_sum / count;
            critic_mse = c_sum / count;
        }
        WarmStartReport {
            samples,
            episodes,
            controller_success_rate: if episodes == 0 { f64::NAN } else { successes as f64 / episodes as f64 },
            actor_mse,
            critic_mse,
        }
    }
}
