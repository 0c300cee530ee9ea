//! One optimisation step of a chunking student on a batch of observation windows and target
//! chunks, shared by every method's trainer.

use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer, decay::WeightDecayConfig};
use burn::prelude::*;

use xnav_core::config::method::ChunkLoss;

use xnav_core::rng::Rng;

use super::batch::ChunkBatch;
use super::nets::StudentModel;

/// Adam with the paper's coupled weight decay (Section V.B: weight decay 1e-3).
pub fn optimizer(weight_decay: f64) -> ModuleOptimizer {
    AdamConfig::new().with_epsilon(1e-8).with_weight_decay(Some(WeightDecayConfig::new(weight_decay as f32))).init()
}

/// One step; returns the model and the batch's loss before the step.
pub fn step<M: StudentModel>(
    model: M,
    optim: &mut ModuleOptimizer,
    batch: &ChunkBatch,
    loss: ChunkLoss,
    learning_rate: f64,
    rng: &mut Rng,
    device: &Device,
) -> (M, f64) {
    let value = model.batch_loss(batch, loss, rng, device);
    let scalar = f64::from(value.clone().into_scalar::<f32>());
    let grads = GradientsParams::from_grads(value.backward(), &model);
    (optim.step(learning_rate, model, grads).after_step(), scalar)
}
