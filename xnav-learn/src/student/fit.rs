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
    /// Samples B.
    pub batch: usize,
    /// Observations per sample L_o.
    pub observation_steps: usize,
    /// Actions per chunk L_a.
    pub chunk_length: usize,
    /// Laser scans, [B, L_o, laser].
    pub laser: Vec<f32>,
    /// Histories, [B, L_o, history].
    pub history: Vec<f32>,
    /// Proprioception and goal, [B, L_o, proprioception + goal].
    pub proprioception_goal: Vec<f32>,
    /// Demonstrated chunks, [B, L_a, actions].
    pub target: Vec<f32>,
    /// 1 where a target counts, 0 past an episode's end or on a dimension the robot does not use.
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
    (optim.step(learning_rate, model, grads).after_step(), scalar)
}
