//! What every student network offers the trainer and the policy, and the baselines' networks
//! (Section VI.A.1: every baseline uses the same three encoders as Nav-ACT).
//!
//! - Nav-ACT: [`super::navact::NavAct`].
//! - BCT: the same network with L_o = `context_steps` observations and a chunk of one action
//!   (one learned query), so it "predicts the next action" from the last observations; their
//!   actions are in each observation's history slice.
//! - BC: [`BcNet`], the encoders on the latest observation and an MLP head.

use burn::nn::{Linear, LinearConfig, Relu};
use burn::prelude::*;

use xnav_core::config::method::ChunkLoss;
use xnav_core::rng::Rng;

use super::batch::ChunkBatch;
use super::navact::{NavAct, NavActShape, masked_l1, masked_mse};

use crate::error::LearnError;

/// A student network as the epoch trainer optimises it and a policy evaluates it. Inputs and
/// outputs are standardised (`student::data`).
pub trait StudentModel: Module + Clone + std::fmt::Debug + Send + 'static {
    /// The masked training loss of one batch; `rng` draws whatever the method samples.
    fn batch_loss(&self, batch: &ChunkBatch, loss: ChunkLoss, rng: &mut Rng, device: &Device) -> Tensor<1>;
    /// Chunks [B, L_a, 14] for observation windows [B, L_o, ·], and the network evaluations
    /// each row took.
    fn predict(
        &self,
        laser: Tensor<3>,
        history: Tensor<3>,
        proprioception_goal: Tensor<3>,
        rng: &mut Rng,
    ) -> (Tensor<3>, usize);
    /// Readies a network for training: a distilled student loads its teacher from the teacher's
    /// policy folder, and a `fresh` one starts from the teacher's weights.
    fn prepare_training(
        self,
        _teacher: Option<&std::path::Path>,
        _fresh: bool,
        _device: &Device,
    ) -> Result<Self, LearnError> {
        Ok(self)
    }
    /// Called after every optimiser step (a consistency student moves its EMA target here).
    fn after_step(self) -> Self {
        self
    }
    /// Parameters the policy runs on (a consistency student also carries its EMA target).
    fn policy_parameters(&self) -> usize {
        self.num_params()
    }
}

/// The batch's tensors: laser, history, proprioception + goal, target, mask.
pub fn batch_tensors(batch: &ChunkBatch, device: &Device) -> [Tensor<3>; 5] {
    let t = |data: &[f32], steps: usize| {
        let width = data.len() / (batch.batch * steps);
        Tensor::<3>::from_data(TensorData::new(data.to_vec(), [batch.batch, steps, width]), device)
    };
    let (lo, la) = (batch.observation_steps, batch.chunk_length);
    [
        t(&batch.laser, lo),
        t(&batch.history, lo),
        t(&batch.proprioception_goal, lo),
        t(&batch.target, la),
        t(&batch.mask, la),
    ]
}

/// The masked loss of predicted chunks against demonstrated ones.
pub fn chunk_loss(loss: ChunkLoss, prediction: Tensor<3>, target: Tensor<3>, mask: Tensor<3>) -> Tensor<1> {
    match loss {
        ChunkLoss::Mse => masked_mse(prediction, target, mask),
        ChunkLoss::L1 => masked_l1(prediction, target, mask),
    }
}

impl StudentModel for NavAct {
    fn batch_loss(&self, batch: &ChunkBatch, loss: ChunkLoss, _rng: &mut Rng, device: &Device) -> Tensor<1> {
        let [laser, history, prop, target, mask] = batch_tensors(batch, device);
        chunk_loss(loss, self.forward(laser, history, prop), target, mask)
    }

    fn predict(
        &self,
        laser: Tensor<3>,
        history: Tensor<3>,
        proprioception_goal: Tensor<3>,
        _rng: &mut Rng,
    ) -> (Tensor<3>, usize) {
        (self.forward(laser, history, proprioception_goal), 1)
    }
}

/// BC: the three encoders on the newest observation of the window, concatenated, then an MLP
/// (ReLU) to one unified action.
#[derive(Module, Debug)]
pub struct BcNet {
    laser: Linear,
    history: Linear,
    proprioception: Linear,
    hidden: Vec<Linear>,
    head: Linear,
    activation: Relu,
}

impl BcNet {
    /// A fresh network: the encoders' outputs through `hidden` ReLU layers to one action.
    pub fn new(shape: &NavActShape, hidden: &[usize], device: &Device) -> Self {
        let mut width = shape.model_width();
        let layers = hidden
            .iter()
            .map(|&h| {
                let l = LinearConfig::new(width, h).init(device);
                width = h;
                l
            })
            .collect();
        Self {
            laser: LinearConfig::new(shape.laser, shape.laser_width).init(device),
            history: LinearConfig::new(shape.history, shape.history_width).init(device),
            proprioception: LinearConfig::new(shape.proprioception + shape.goal, shape.proprioception_width)
                .init(device),
            hidden: layers,
            head: LinearConfig::new(width, shape.actions).init(device),
            activation: Relu::new(),
        }
    }

    /// Windows [B, L_o, ·] → [B, 1, 14], from the newest step only.
    pub fn forward(&self, laser: Tensor<3>, history: Tensor<3>, proprioception_goal: Tensor<3>) -> Tensor<3> {
        let last = |x: Tensor<3>| {
            let [b, steps, w] = x.dims();
            x.slice([0..b, steps - 1..steps, 0..w])
        };
        let mut x = Tensor::cat(
            vec![
                self.laser.forward(last(laser)),
                self.history.forward(last(history)),
                self.proprioception.forward(last(proprioception_goal)),
            ],
            2,
        );
        for layer in &self.hidden {
            x = self.activation.forward(layer.forward(x));
        }
        self.head.forward(x)
    }
}

impl BcNet {
    /// The parameters with PyTorch's names and layouts (`python/xnav_policy.py` loads them).
    pub fn named_tensors(&self) -> Vec<(String, crate::export::onnx::Tensor)> {
        use crate::export::layers::linear_tensors;
        let mut out = linear_tensors("laser", &self.laser);
        out.extend(linear_tensors("history", &self.history));
        out.extend(linear_tensors("proprioception", &self.proprioception));
        for (i, layer) in self.hidden.iter().enumerate() {
            out.extend(linear_tensors(&format!("hidden.{i}"), layer));
        }
        out.extend(linear_tensors("head", &self.head));
        out
    }

    /// [`Self::forward`] as ONNX nodes on the standardised inputs [B, `steps`, ·]: the newest
    /// step's encodings, the ReLU layers, the head; [B, 1, 14].
    pub fn to_onnx(&self, g: &mut crate::export::onnx::Graph, inputs: [&str; 3], steps: usize) -> String {
        use crate::export::layers::linear;
        use crate::export::onnx::Attribute;
        let (start, end, axis) =
            (g.ints("newest", &[steps as i64 - 1]), g.ints("end", &[steps as i64]), g.ints("axis", &[1]));
        let last = |g: &mut crate::export::onnx::Graph, x: &str| g.op("Slice", &[x, &start, &end, &axis], &[]);
        let [laser, history, proprioception_goal] = inputs.map(|x| last(g, x));
        let parts = [
            linear(g, &laser, "laser", &self.laser),
            linear(g, &history, "history", &self.history),
            linear(g, &proprioception_goal, "proprioception", &self.proprioception),
        ];
        let mut x = g.op("Concat", &[&parts[0], &parts[1], &parts[2]], &[Attribute::Int("axis", 2)]);
        for (i, layer) in self.hidden.iter().enumerate() {
            let y = linear(g, &x, &format!("hidden.{i}"), layer);
            x = g.op("Relu", &[&y], &[]);
        }
        linear(g, &x, "head", &self.head)
    }
}

impl StudentModel for BcNet {
    fn batch_loss(&self, batch: &ChunkBatch, loss: ChunkLoss, _rng: &mut Rng, device: &Device) -> Tensor<1> {
        let [laser, history, prop, target, mask] = batch_tensors(batch, device);
        chunk_loss(loss, self.forward(laser, history, prop), target, mask)
    }

    fn predict(
        &self,
        laser: Tensor<3>,
        history: Tensor<3>,
        proprioception_goal: Tensor<3>,
        _rng: &mut Rng,
    ) -> (Tensor<3>, usize) {
        (self.forward(laser, history, proprioception_goal), 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::student::fit::{optimizer, step};

    fn shape(observation_steps: usize, chunk_length: usize) -> NavActShape {
        NavActShape {
            laser: 128,
            history: 220,
            proprioception: 30,
            goal: 2,
            laser_width: 16,
            history_width: 8,
            proprioception_width: 8,
            observation_steps,
            chunk_length,
            layers: 1,
            heads: 2,
            feedforward: 32,
            dropout: 0.0,
            actions: 14,
            query_init_std: 0.02,
            style: xnav_core::config::experiment::DecoderStyle::PreNorm,
        }
    }

    /// Unit-Gaussian inputs and targets; the mask is a quadruped's (the last twelve
    /// dimensions) or a wheeled robot's (the first two).
    fn batch_for(shape: &NavActShape, n: usize, seed: u64, wheeled: bool) -> ChunkBatch {
        let mut rng = Rng::new(seed);
        let mut gauss = |len: usize| -> Vec<f32> { (0..len).map(|_| rng.normal() as f32).collect() };
        let (lo, la) = (shape.observation_steps, shape.chunk_length);
        let laser = gauss(n * lo * shape.laser);
        let history = gauss(n * lo * shape.history);
        let proprioception_goal = gauss(n * lo * (shape.proprioception + shape.goal));
        let target = gauss(n * la * shape.actions);
        let mask =
            (0..n * la * shape.actions).map(|i| if (i % shape.actions < 2) == wheeled { 1.0 } else { 0.0 }).collect();
        ChunkBatch {
            batch: n,
            observation_steps: lo,
            chunk_length: la,
            laser,
            history,
            proprioception_goal,
            target,
            mask,
        }
    }

    fn batch(shape: &NavActShape, n: usize, seed: u64) -> ChunkBatch {
        batch_for(shape, n, seed, false)
    }

    /// Final loss after `steps` Adam steps on one fixed batch, and the first one.
    fn fit<M: StudentModel>(model: M, data: &ChunkBatch, steps: usize) -> (f64, f64) {
        fit_seeded(model, data, steps, 2)
    }

    fn fit_seeded<M: StudentModel>(mut model: M, data: &ChunkBatch, steps: usize, seed: u64) -> (f64, f64) {
        let device = Device::flex().autodiff();
        let mut optim = optimizer(0.0);
        let mut rng = Rng::new(seed);
        let (mut first, mut last) = (f64::NAN, f64::NAN);
        for i in 0..steps {
            let (m, loss) = step(model, &mut optim, data, ChunkLoss::Mse, 3e-3, &mut rng, &device);
            model = m;
            if i == 0 {
                first = loss;
            }
            last = loss;
        }
        (first, last)
    }

    /// A student that cannot fit eight fixed samples has broken learning: the loss must fall
    /// below a small threshold.
    #[test]
    fn navact_overfits_a_tiny_dataset() {
        let device = Device::flex().autodiff();
        let s = shape(4, 6);
        let model = crate::device::seeded(&device, 3, || NavAct::new(&s, &device));
        let (first, last) = fit_seeded(model, &batch_for(&s, 8, 5, true), 400, 1);
        assert!(first > 0.5, "targets are unit Gaussians: the first loss is about 1, got {first}");
        assert!(last < 0.05, "loss {first:.3} → {last:.4} after 400 steps");
    }

    /// ACT's decoder learns through the same parameters, and with ACT's N(0, 1) queries its
    /// chunk steps differ from the start: the queries enter every layer's attention, not the
    /// residual stream, so their scale does not swamp what the decoder reads from the memory.
    #[test]
    fn navact_with_act_s_decoder_overfits_a_tiny_dataset_and_separates_its_chunk_steps() {
        use xnav_core::config::experiment::DecoderStyle;
        let device = Device::flex().autodiff();
        let s = NavActShape { style: DecoderStyle::Act, query_init_std: 1.0, ..shape(4, 6) };
        let model = crate::device::seeded(&device, 3, || NavAct::new(&s, &device));
        let data = batch_for(&s, 8, 5, true);
        let spread = |m: &NavAct| {
            let [l, h, p, _, _] = batch_tensors(&data, &m.devices()[0]);
            let out = m.forward(l, h, p).into_data().try_to_vec::<f32>().unwrap();
            // Row 0: how far chunk step 5 lies from chunk step 0.
            (0..14).map(|k| (out[5 * 14 + k] - out[k]).powi(2)).sum::<f32>()
        };
        assert!(spread(&model) > 1e-2, "chunk steps 0 and 5 coincide at initialisation: {}", spread(&model));
        let (first, last) = fit_seeded(model, &data, 400, 1);
        assert!(first > 0.5, "targets are unit Gaussians: the first loss is about 1, got {first}");
        assert!(last < 0.05, "loss {first:.3} → {last:.4} after 400 steps");
    }

    #[test]
    fn bc_overfits_a_tiny_dataset_from_the_newest_observation() {
        let device = Device::flex().autodiff();
        let s = shape(1, 1);
        let net = crate::device::seeded(&device, 5, || BcNet::new(&s, &[64, 64], &device));
        let (first, last) = fit(net, &batch(&s, 8, 1), 300);
        assert!(first > 0.5 && last < 0.05, "BC loss {first:.3} → {last:.4}");
    }

    #[test]
    fn bct_overfits_a_tiny_dataset_from_six_observations() {
        let device = Device::flex().autodiff();
        let s = shape(6, 1);
        let net = crate::device::seeded(&device, 6, || NavAct::new(&s, &device));
        let (first, last) = fit(net, &batch(&s, 8, 2), 400);
        assert!(first > 0.5 && last < 0.05, "BCT loss {first:.3} → {last:.4}");
    }

    #[test]
    fn bc_sees_only_the_newest_observation() {
        let device = Device::flex();
        let s = shape(3, 1);
        let net = crate::device::seeded(&device, 5, || BcNet::new(&s, &[16], &device));
        let mut b = batch(&s, 2, 4);
        let out = |b: &ChunkBatch| {
            let [l, h, p, _, _] = batch_tensors(b, &device);
            net.forward(l, h, p).into_data().try_to_vec::<f32>().unwrap()
        };
        let before = out(&b);
        // Change the two older observations of every row: the prediction must not move.
        for row in 0..2 {
            for v in &mut b.laser[row * 3 * 128..row * 3 * 128 + 2 * 128] {
                *v += 1.0;
            }
        }
        assert_eq!(before, out(&b));
        b.laser[2 * 128] += 1.0;
        assert_ne!(before, out(&b));
    }
}
