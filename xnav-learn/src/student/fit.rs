//! One optimisation step of a chunking student on a batch of observation windows and target
//! chunks, shared by every method's trainer.

use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer, decay::WeightDecayConfig};
use burn::prelude::*;

use xnav_core::config::method::ChunkLoss;

use xnav_core::rng::Rng;

use super::nets::StudentModel;

/// A batch, row-major: `laser` [B, L_o, laser], `history` [B, L_o, history],
/// `proprioception_goal` [B, L_o, proprioception + goal], `target` and `mask` [B, L_a, actions].
pub struct ChunkBatch {
    pub batch: usize,
    pub observation_steps: usize,
    pub chunk_length: usize,
    pub laser: Vec<f32>,
    pub history: Vec<f32>,
    pub proprioception_goal: Vec<f32>,
    pub target: Vec<f32>,
    pub mask: Vec<f32>,
}

/// Adam with the paper's coupled weight decay (Section V.B: weight decay 1e-3).
pub fn optimizer(weight_decay: f64) -> ModuleOptimizer {
    AdamConfig::new().with_epsilon(1e-8).with_weight_decay(Some(WeightDecayConfig::new(weight_decay as f32))).init()
}

/// One step; returns the model and the batch's loss before the step.
pub fn step<M: StudentModel>(model: M, optim: &mut ModuleOptimizer, batch: &ChunkBatch, loss: ChunkLoss, learning_rate: f64, rng: &mut Rng, device: &Device) -> (M, f64) {
    let value = model.batch_loss(batch, loss, rng, device);
    let scalar = f64::from(value.clone().into_scalar::<f32>());
    let grads = GradientsParams::from_grads(value.backward(), &model);
    (optim.step(learning_rate, model, grads), scalar)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::student::navact::{NavAct, NavActShape};

    fn tiny() -> NavActShape {
        NavActShape {
            laser: 128,
            history: 220,
            proprioception: 30,
            goal: 2,
            laser_width: 16,
            history_width: 8,
            proprioception_width: 8,
            observation_steps: 4,
            chunk_length: 6,
            layers: 1,
            heads: 2,
            feedforward: 32,
            dropout: 0.0,
            actions: 14,
        }
    }

    fn batch(shape: &NavActShape, n: usize, seed: u64) -> ChunkBatch {
        let mut rng = Rng::new(seed);
        let mut gauss = |len: usize| -> Vec<f32> { (0..len).map(|_| rng.normal() as f32).collect() };
        let (lo, la) = (shape.observation_steps, shape.chunk_length);
        let laser = gauss(n * lo * shape.laser);
        let history = gauss(n * lo * shape.history);
        let proprioception_goal = gauss(n * lo * (shape.proprioception + shape.goal));
        let target = gauss(n * la * shape.actions);
        // A wheeled robot's mask: only the first two action dimensions are valid.
        let mask = (0..n * la * shape.actions).map(|i| if i % shape.actions < 2 { 1.0 } else { 0.0 }).collect();
        ChunkBatch { batch: n, observation_steps: lo, chunk_length: la, laser, history, proprioception_goal, target, mask }
    }

    /// A student that cannot fit eight fixed samples has broken learning: the loss must fall
    /// below a small threshold.
    #[test]
    fn navact_overfits_a_tiny_dataset() {
        let device = Device::flex().autodiff();
        let shape = tiny();
        let mut model = crate::device::seeded(&device, 3, || NavAct::new(&shape, &device));
        let mut optim = optimizer(0.0);
        let data = batch(&shape, 8, 5);
        let (mut first, mut last) = (f64::NAN, f64::NAN);
        let mut rng = Rng::new(1);
        for i in 0..400 {
            let (m, loss) = step(model, &mut optim, &data, ChunkLoss::Mse, 3e-3, &mut rng, &device);
            model = m;
            if i == 0 {
                first = loss;
            }
            last = loss;
        }
        assert!(first > 0.5, "targets are unit Gaussians: the first loss is about 1, got {first}");
        assert!(last < 0.05, "loss {first:.3} → {last:.4} after 400 steps");
    }
}
