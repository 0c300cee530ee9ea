//! The Gaussian actor and the critic: two MLPs with ELU activations (rsl_rl's, and the paper's
//! 1024-512-256 in the paper profile) and a state-independent log standard deviation.

use burn::module::Param;
use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;

/// ELU that stays finite in backward. burn 0.22's `activation::elu` evaluates `exp(x)` for every
/// element and masks afterwards, so a pre-activation above ~88 gives `0 · ∞ = NaN` gradients
/// (seen here: a critic fitting returns of ~300 hit it within 20 iterations). Clamping first
/// keeps the exponential's argument ≤ 0.
pub fn elu(x: Tensor<2>, alpha: f64) -> Tensor<2> {
    let negative = x.clone().clamp_max(0.0);
    x.clamp_min(0.0) + negative.exp().sub_scalar(1.0).mul_scalar(alpha)
}

/// A multilayer perceptron with ELU between its layers.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    /// Layers `input → hidden… → output`.
    pub fn new(input: usize, hidden: &[usize], output: usize, device: &Device) -> Self {
        let sizes: Vec<usize> =
            std::iter::once(input).chain(hidden.iter().copied()).chain(std::iter::once(output)).collect();
        let layers = sizes.windows(2).map(|w| LinearConfig::new(w[0], w[1]).init(device)).collect();
        Self { layers }
    }

    /// Its linear layers, input first (ELU between each and the next).
    pub fn layers(&self) -> &[Linear] {
        &self.layers
    }

    /// The output for a batch of rows.
    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if i < last {
                x = elu(x, 1.0);
            }
        }
        x
    }
}

/// PPO's networks: the actor (the action's mean), the critic (the value) and a state-independent log-std.
#[derive(Module, Debug)]
pub struct ActorCritic {
    /// Observation → the action's mean.
    pub actor: Mlp,
    /// Observation → the value.
    pub critic: Mlp,
    /// The log of each action dimension's standard deviation.
    pub log_std: Param<Tensor<1>>,
}

/// What the networks say about a batch of observations.
pub struct Outputs {
    /// The action's mean, one row per observation.
    pub mean: Tensor<2>,
    /// The log-std, shared by every row.
    pub log_std: Tensor<1>,
    /// The value of each observation.
    pub value: Tensor<1>,
}

impl ActorCritic {
    /// Fresh networks; the standard deviation starts at `init_noise_std`.
    pub fn new(
        observations: usize,
        actions: usize,
        actor_hidden: &[usize],
        critic_hidden: &[usize],
        init_noise_std: f64,
        device: &Device,
    ) -> Self {
        Self {
            actor: Mlp::new(observations, actor_hidden, actions, device),
            critic: Mlp::new(observations, critic_hidden, 1, device),
            log_std: Param::from_tensor(Tensor::full([actions], init_noise_std.ln(), device)),
        }
    }

    /// Width of the action.
    pub fn actions(&self) -> usize {
        self.log_std.val().dims()[0]
    }

    /// Mean, log-std and value for a batch of observations.
    pub fn forward(&self, observations: Tensor<2>) -> Outputs {
        let n = observations.dims()[0];
        let mean = self.actor.forward(observations.clone());
        let value = self.critic.forward(observations).reshape([n]);
        Outputs { mean, log_std: self.log_std.val(), value }
    }
}

/// Log-density of `actions` under N(mean, exp(log_std)²), summed over action dimensions.
pub fn log_prob(actions: Tensor<2>, mean: Tensor<2>, log_std: Tensor<1>) -> Tensor<1> {
    let [n, d] = actions.dims();
    let log_std = log_std.reshape([1, d]);
    let z = (actions - mean) / log_std.clone().exp();
    let per_dim = z.powi_scalar(2).mul_scalar(-0.5) - log_std - 0.5 * (2.0 * std::f64::consts::PI).ln();
    per_dim.sum_dim(1).reshape([n])
}

/// Entropy of the diagonal Gaussian (the same for every observation).
pub fn entropy(log_std: Tensor<1>) -> Tensor<1> {
    (log_std + 0.5 + 0.5 * (2.0 * std::f64::consts::PI).ln()).sum()
}

/// The same log-density in plain f64, for the rollout (no tensors needed per step).
pub fn log_prob_f64(actions: &[f64], mean: &[f64], log_std: &[f64]) -> f64 {
    actions
        .iter()
        .zip(mean)
        .zip(log_std)
        .map(|((a, m), s)| {
            let z = (a - m) / s.exp();
            -0.5 * z * z - s - 0.5 * (2.0 * std::f64::consts::PI).ln()
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elu_matches_its_definition_and_has_finite_gradients_for_large_inputs() {
        let device = Device::flex().autodiff();
        let x = Tensor::<2>::from_data(TensorData::new(vec![-2.0f32, 0.0, 3.0, 200.0], [1, 4]), &device).require_grad();
        let y = elu(x.clone(), 1.0);
        let values = y.clone().into_data().try_to_vec::<f32>().unwrap();
        assert!((values[0] - ((-2.0f32).exp() - 1.0)).abs() < 1e-6);
        assert_eq!(&values[1..], &[0.0, 3.0, 200.0]);
        let grads = y.sum().backward();
        let g = x.grad(&grads).unwrap().into_data().try_to_vec::<f32>().unwrap();
        assert!(g.iter().all(|v| v.is_finite()), "{g:?}");
        assert!((g[0] - (-2.0f32).exp()).abs() < 1e-6 && g[3] == 1.0);
    }
}
