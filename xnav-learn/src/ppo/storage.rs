//! What a rollout collects for PPO's update.

use xnav_core::rng::Rng;
use xnav_core::task::env::EpisodeReport;

/// A rollout, step-major: `observations` and `actions` are rows of `[step][env]`.
pub struct Rollout {
    /// Observations, normalised, `[step][env][dimension]`.
    pub observations: Vec<f32>,
    /// Sampled actions, `[step][env][dimension]`.
    pub actions: Vec<f32>,
    /// Log-probability of each sampled action under the rollout's policy.
    pub log_probs: Vec<f64>,
    /// The critic's value, `[step][env]`.
    pub values: Vec<Vec<f64>>,
    /// The actor's mean, `[step][env][dimension]` (for the KL of the update).
    pub means: Vec<f32>,
    /// Rewards, `[step][env]`.
    pub rewards: Vec<Vec<f64>>,
    /// Whether the episode ended at that step, `[step][env]`.
    pub dones: Vec<Vec<bool>>,
    /// The critic's value after the last step, per environment (GAE's bootstrap).
    pub last_values: Vec<f64>,
    /// The log-std the actions were sampled with.
    pub log_std: Vec<f64>,
    /// Episodes that finished during the rollout.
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
