//! Diffusion Policy (Chi et al. 2023) in the EDM formulation (`student::edm`): a transformer
//! denoiser whose L_a action tokens (the noisy chunk, embedded with the noise level) cross-attend
//! to the observation memory built by the same three encoders as Nav-ACT. Training draws one of
//! `train_noise_levels` EDM levels per sample and weights the loss by λ(σ); inference integrates
//! the probability-flow ODE from σ_max in `inference_steps` steps of the configured solver.

use burn::module::Param;
use burn::nn::transformer::{TransformerDecoder, TransformerDecoderConfig, TransformerDecoderInput};
use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use xnav_core::config::method::{ChunkLoss, EdmSchedule, EdmSolver};
use xnav_core::rng::Rng;

use super::batch::ChunkBatch;
use super::edm::{evaluations, karras_sigmas, loss_weight, preconditioning, sample};
use super::init::{ParameterStart, normal_rows};
use super::navact::NavActShape;
use super::nets::{StudentModel, batch_tensors};

/// What a Diffusion Policy network needs beyond the shared shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiffusionSettings {
    /// The EDM noise schedule (σ range, ρ, σ_data).
    pub edm: EdmSchedule,
    /// Noise levels drawn per training sample.
    pub train_noise_levels: usize,
    /// Solver steps per chunk at inference.
    pub inference_steps: usize,
    /// Euler or Heun.
    pub solver: EdmSolver,
}

/// Diffusion Policy's network: the shared encoders as memory, noisy-chunk tokens with the noise
/// level, EDM-preconditioned denoising.
#[derive(Module, Debug)]
pub struct DpNet {
    laser: Linear,
    history: Linear,
    proprioception: Linear,
    memory_positions: Param<Tensor<2>>,
    action_in: Linear,
    action_positions: Param<Tensor<2>>,
    noise_in: Linear,
    decoder: TransformerDecoder,
    head: Linear,
    #[module(skip)]
    settings: DiffusionSettings,
}

pub(crate) fn column(values: &[f64], device: &Device) -> Tensor<3> {
    Tensor::from_data(
        TensorData::new(values.iter().map(|&v| v as f32).collect::<Vec<f32>>(), [values.len(), 1, 1]),
        device,
    )
}

pub(crate) fn normals(rng: &mut Rng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.normal() as f32).collect()
}

impl DpNet {
    /// A fresh network of `shape`.
    pub fn new(shape: &NavActShape, settings: &DiffusionSettings, device: &Device) -> Self {
        Self::build(shape, settings, device, ParameterStart::Drawn)
    }

    /// A network of `shape` for a saved file to fill; nothing is drawn.
    pub fn unloaded(shape: &NavActShape, settings: &DiffusionSettings, device: &Device) -> Self {
        Self::build(shape, settings, device, ParameterStart::Unloaded)
    }

    pub(crate) fn build(
        shape: &NavActShape,
        settings: &DiffusionSettings,
        device: &Device,
        start: ParameterStart,
    ) -> Self {
        let d = shape.model_width();
        let init = |rows: usize| normal_rows(rows, d, 0.02, start, device);
        Self {
            laser: LinearConfig::new(shape.laser, shape.laser_width).init(device),
            history: LinearConfig::new(shape.history, shape.history_width).init(device),
            proprioception: LinearConfig::new(shape.proprioception + shape.goal, shape.proprioception_width)
                .init(device),
            memory_positions: init(shape.observation_steps),
            action_in: LinearConfig::new(shape.actions, d).init(device),
            action_positions: init(shape.chunk_length),
            noise_in: LinearConfig::new(1, d).init(device),
            decoder: TransformerDecoderConfig::new(d, shape.feedforward, shape.heads, shape.layers)
                .with_dropout(shape.dropout)
                .with_norm_first(true)
                .init(device),
            head: LinearConfig::new(d, shape.actions).init(device),
            settings: settings.clone(),
        }
    }

    /// Its settings.
    pub fn settings(&self) -> &DiffusionSettings {
        &self.settings
    }

    /// The observation memory [B, L_o, d].
    pub(crate) fn memory(&self, laser: Tensor<3>, history: Tensor<3>, proprioception_goal: Tensor<3>) -> Tensor<3> {
        let steps = laser.dims()[1];
        let embedding = Tensor::cat(
            vec![
                self.laser.forward(laser),
                self.history.forward(history),
                self.proprioception.forward(proprioception_goal),
            ],
            2,
        );
        let d = embedding.dims()[2];
        embedding + self.memory_positions.val().slice([0..steps, 0..d]).unsqueeze::<3>()
    }

    /// D(x; σ) for noisy chunks `x` [B, L_a, 14] at per-row noise levels `sigmas`.
    pub fn denoise(&self, memory: Tensor<3>, x: Tensor<3>, sigmas: &[f64]) -> Tensor<3> {
        self.denoise_conditioned(memory, x, sigmas, None)
    }

    /// [`Self::denoise`] with `extra` [B, 1, d] added to every action token: how a consistency
    /// student tells the network the level it jumps to.
    pub(crate) fn denoise_conditioned(
        &self,
        memory: Tensor<3>,
        x: Tensor<3>,
        sigmas: &[f64],
        extra: Option<Tensor<3>>,
    ) -> Tensor<3> {
        let device = x.device();
        let sd = self.settings.edm.sigma_data;
        let p: Vec<_> = sigmas.iter().map(|&s| preconditioning(s, sd)).collect();
        let coefficient =
            |f: &dyn Fn(&super::edm::Preconditioning) -> f64| column(&p.iter().map(f).collect::<Vec<_>>(), &device);
        let (c_skip, c_out, c_in, c_noise) = (
            coefficient(&|p| p.c_skip),
            coefficient(&|p| p.c_out),
            coefficient(&|p| p.c_in),
            coefficient(&|p| p.c_noise),
        );
        let steps = x.dims()[1];
        let d = self.action_positions.val().dims()[1];
        let mut tokens = self.action_in.forward(x.clone() * c_in)
            + self.action_positions.val().slice([0..steps, 0..d]).unsqueeze::<3>()
            + self.noise_in.forward(c_noise);
        if let Some(extra) = extra {
            tokens = tokens + extra;
        }
        let f = self.head.forward(self.decoder.forward(TransformerDecoderInput::new(tokens, memory)));
        x * c_skip + f * c_out
    }
}

impl StudentModel for DpNet {
    /// λ(σ)-weighted, masked denoising error; the method's loss is always the squared error.
    fn batch_loss(&self, batch: &ChunkBatch, _loss: ChunkLoss, rng: &mut Rng, device: &Device) -> Tensor<1> {
        let [laser, history, prop, target, mask] = batch_tensors(batch, device);
        let levels = karras_sigmas(self.settings.train_noise_levels, &self.settings.edm);
        let sigmas: Vec<f64> =
            (0..batch.batch).map(|_| levels[rng.below(self.settings.train_noise_levels as u64) as usize]).collect();
        let dims = target.dims();
        let noise = Tensor::<3>::from_data(TensorData::new(normals(rng, dims.iter().product()), dims), device);
        let noisy = target.clone() + noise * column(&sigmas, device);
        let denoised = self.denoise(self.memory(laser, history, prop), noisy, &sigmas);
        let weights =
            column(&sigmas.iter().map(|&s| loss_weight(s, self.settings.edm.sigma_data)).collect::<Vec<_>>(), device);
        ((denoised - target).powi_scalar(2) * mask.clone() * weights).sum() / mask.sum().clamp_min(1.0)
    }

    fn predict(
        &self,
        laser: Tensor<3>,
        history: Tensor<3>,
        proprioception_goal: Tensor<3>,
        rng: &mut Rng,
    ) -> (Tensor<3>, usize) {
        let batch = laser.dims()[0];
        let dims = self.chunk_dims(batch);
        let sigma_max = self.settings.edm.sigma_max;
        let start: Vec<f64> = (0..dims.iter().product::<usize>()).map(|_| rng.normal() * sigma_max).collect();
        self.sample_from(self.memory(laser, history, proprioception_goal), start)
    }
}

impl DpNet {
    /// [B, L_a, actions].
    fn chunk_dims(&self, batch: usize) -> [usize; 3] {
        [batch, self.action_positions.val().dims()[0], self.head.weight.val().dims()[1]]
    }

    /// The chunks sampled from standard-normal `noise` [B, L_a, actions] (x_T = σ_max · noise),
    /// as an export's `noise` input gives them.
    pub fn predict_from_noise(
        &self,
        laser: Tensor<3>,
        history: Tensor<3>,
        proprioception_goal: Tensor<3>,
        noise: &[f32],
    ) -> Tensor<3> {
        let sigma_max = self.settings.edm.sigma_max;
        let start = noise.iter().map(|&z| f64::from(z) * sigma_max).collect();
        self.sample_from(self.memory(laser, history, proprioception_goal), start).0
    }

    /// Integrates the ODE from `start` (x_T, row-major [B, L_a, actions]).
    fn sample_from(&self, memory: Tensor<3>, start: Vec<f64>) -> (Tensor<3>, usize) {
        let device = memory.device();
        let batch = memory.dims()[0];
        let dims = self.chunk_dims(batch);
        let s = &self.settings;
        let sigmas = karras_sigmas(s.inference_steps, &s.edm);
        let mut denoise = |x: &[f64], sigma: f64| -> Vec<f64> {
            let t = Tensor::<3>::from_data(
                TensorData::new(x.iter().map(|&v| v as f32).collect::<Vec<f32>>(), dims),
                &device,
            );
            let out = self.denoise(memory.clone(), t, &vec![sigma; batch]);
            out.into_data().try_to_vec::<f32>().expect("f32").into_iter().map(f64::from).collect()
        };
        let (x, used) = sample(start, &sigmas, s.solver, &mut denoise);
        debug_assert_eq!(used, evaluations(s.solver, s.inference_steps));
        (Tensor::from_data(TensorData::new(x.into_iter().map(|v| v as f32).collect::<Vec<f32>>(), dims), &device), used)
    }
}

/// Export: the parameters in PyTorch's names and the sampler unrolled into ONNX nodes.
impl DpNet {
    /// The parameters with PyTorch's names and layouts (`python/xnav_policy.py` loads them),
    /// each under `prefix`.
    pub fn named_tensors_under(&self, prefix: &str) -> Vec<(String, crate::export::onnx::Tensor)> {
        use crate::export::layers::{decoder_tensors, linear_tensors, values};
        let mut out = linear_tensors(&format!("{prefix}laser"), &self.laser);
        out.extend(linear_tensors(&format!("{prefix}history"), &self.history));
        out.extend(linear_tensors(&format!("{prefix}proprioception"), &self.proprioception));
        out.push((format!("{prefix}memory_positions"), values(self.memory_positions.val())));
        out.extend(linear_tensors(&format!("{prefix}action_in"), &self.action_in));
        out.push((format!("{prefix}action_positions"), values(self.action_positions.val())));
        out.extend(linear_tensors(&format!("{prefix}noise_in"), &self.noise_in));
        out.extend(decoder_tensors(&format!("{prefix}decoder"), &self.decoder));
        out.extend(linear_tensors(&format!("{prefix}head"), &self.head));
        out
    }

    /// [`Self::memory`] as ONNX nodes on the standardised encoder inputs [B, `steps`, ·].
    pub(crate) fn memory_onnx(&self, g: &mut crate::export::onnx::Graph, inputs: [&str; 3], steps: usize) -> String {
        let (embedding, positions) = crate::export::layers::encoder_memory(
            g,
            inputs,
            [&self.laser, &self.history, &self.proprioception],
            self.memory_positions.val(),
            steps,
        );
        g.op("Add", &[&embedding, &positions], &[])
    }

    /// [`Self::denoise_conditioned`] as ONNX nodes at one noise level: float32 `x` [B, L_a, actions]
    /// → D(x; σ). `tag` names this level's coefficients apart from the others'.
    pub(crate) fn denoise_onnx(
        &self,
        g: &mut crate::export::onnx::Graph,
        memory: &str,
        x: &str,
        sigma: f64,
        extra: Option<&str>,
        tag: &str,
    ) -> String {
        use crate::export::layers::{linear, prenorm_decoder, values};
        let p = preconditioning(sigma, self.settings.edm.sigma_data);
        let c_in = g.constant(&format!("edm.{tag}.c_in"), &[], &[p.c_in as f32]);
        let c_skip = g.constant(&format!("edm.{tag}.c_skip"), &[], &[p.c_skip as f32]);
        let c_out = g.constant(&format!("edm.{tag}.c_out"), &[], &[p.c_out as f32]);
        let c_noise = g.constant(&format!("edm.{tag}.c_noise"), &[1, 1, 1], &[p.c_noise as f32]);
        let scaled = g.op("Mul", &[x, &c_in], &[]);
        let actions = linear(g, &scaled, "action_in", &self.action_in);
        let positions = values(self.action_positions.val());
        let positions = g.constant("action_positions", &[1, positions.shape[0], positions.shape[1]], &positions.data);
        let tokens = g.op("Add", &[&actions, &positions], &[]);
        let level = linear(g, &c_noise, "noise_in", &self.noise_in);
        let mut tokens = g.op("Add", &[&tokens, &level], &[]);
        if let Some(extra) = extra {
            tokens = g.op("Add", &[&tokens, extra], &[]);
        }
        let decoded = prenorm_decoder(g, &tokens, memory, "decoder", &self.decoder);
        let f = linear(g, &decoded, "head", &self.head);
        let skip = g.op("Mul", &[x, &c_skip], &[]);
        let out = g.op("Mul", &[&f, &c_out], &[]);
        g.op("Add", &[&skip, &out], &[])
    }

    /// The whole sampler as ONNX nodes: x_T = σ_max · `noise`, then every solver step unrolled,
    /// the state in float64 as [`sample`] keeps it, the denoiser in float32. Returns the
    /// standardised chunks [B, L_a, actions] (float32).
    pub fn to_onnx(&self, g: &mut crate::export::onnx::Graph, inputs: [&str; 3], steps: usize, noise: &str) -> String {
        use crate::export::onnx::{Attribute, DOUBLE};
        const FLOAT: i64 = 1;
        let memory = self.memory_onnx(g, inputs, steps);
        let s = &self.settings;
        let wide = g.op("Cast", &[noise], &[Attribute::Int("to", DOUBLE)]);
        let sigma_max = g.constant_f64("edm.sigma_max", &[], &[s.edm.sigma_max]);
        let mut x = g.op("Mul", &[&wide, &sigma_max], &[]);
        let sigmas = karras_sigmas(s.inference_steps, &s.edm);
        let denoise = |g: &mut crate::export::onnx::Graph, x: &str, sigma: f64, tag: &str| {
            let narrow = g.op("Cast", &[x], &[Attribute::Int("to", FLOAT)]);
            let d = self.denoise_onnx(g, &memory, &narrow, sigma, None, tag);
            g.op("Cast", &[&d], &[Attribute::Int("to", DOUBLE)])
        };
        for (i, pair) in sigmas.windows(2).enumerate() {
            let (sigma, next) = (pair[0], pair[1]);
            let d = denoise(g, &x, sigma, &format!("step_{i}"));
            let sigma_c = g.constant_f64(&format!("edm.step_{i}.sigma"), &[], &[sigma]);
            let delta = g.constant_f64(&format!("edm.step_{i}.delta"), &[], &[next - sigma]);
            let residual = g.op("Sub", &[&x, &d], &[]);
            let slope = g.op("Div", &[&residual, &sigma_c], &[]);
            let stride = g.op("Mul", &[&delta, &slope], &[]);
            let euler = g.op("Add", &[&x, &stride], &[]);
            x = match s.solver {
                EdmSolver::Heun if next > 0.0 => {
                    let d2 = denoise(g, &euler, next, &format!("step_{i}_correction"));
                    let next_c = g.constant_f64(&format!("edm.step_{i}.next"), &[], &[next]);
                    let half = g.constant_f64(&format!("edm.step_{i}.half_delta"), &[], &[(next - sigma) * 0.5]);
                    let residual = g.op("Sub", &[&euler, &d2], &[]);
                    let slope2 = g.op("Div", &[&residual, &next_c], &[]);
                    let both = g.op("Add", &[&slope, &slope2], &[]);
                    let stride = g.op("Mul", &[&half, &both], &[]);
                    g.op("Add", &[&x, &stride], &[])
                }
                _ => euler,
            };
        }
        g.op("Cast", &[&x], &[Attribute::Int("to", FLOAT)])
    }

    /// `config.json`'s account of the sampler the ONNX graph unrolls.
    pub fn sampling_config(&self) -> serde_json::Value {
        let s = &self.settings;
        serde_json::json!({
            "noise_input": "noise: standard-normal draws [batch, chunk_length, actions], fresh at every prediction",
            "start": "x = sigma_max * noise",
            "sigmas": karras_sigmas(s.inference_steps, &s.edm),
            "solver": s.solver,
            "edm": s.edm,
            "denoiser": "D(x; sigma) = c_skip x + c_out F(c_in x; c_noise) with c_skip = sigma_data^2 / (sigma^2 + \
                sigma_data^2), c_out = sigma sigma_data / sqrt(sigma^2 + sigma_data^2), c_in = 1 / sqrt(sigma^2 + \
                sigma_data^2), c_noise = ln(sigma) / 4",
            "step": "for each (s, next) of sigmas: k = (x - D(x; s)) / s; e = x + (next - s) k; Heun with next > 0: \
                x = x + (next - s) / 2 (k + (e - D(e; next)) / next), else x = e",
            "network_evaluations": evaluations(s.solver, s.inference_steps),
            "precision": "x and the steps in float64, the denoiser in float32",
            "unrolled_in_onnx": true,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::student::fit::{optimizer, step};

    pub(crate) fn shape(chunk_length: usize, actions: usize) -> NavActShape {
        NavActShape {
            laser: 4,
            history: 3,
            proprioception: 2,
            goal: 1,
            laser_width: 16,
            history_width: 8,
            proprioception_width: 8,
            observation_steps: 2,
            chunk_length,
            layers: 2,
            heads: 2,
            feedforward: 64,
            dropout: 0.0,
            actions,
            query_init_std: 0.02,
            style: xnav_core::config::experiment::DecoderStyle::PreNorm,
        }
    }

    pub(crate) fn settings(solver: EdmSolver) -> DiffusionSettings {
        DiffusionSettings {
            edm: EdmSchedule { sigma_min: 0.002, sigma_max: 80.0, sigma_data: 1.0, rho: 7.0 },
            train_noise_levels: 80,
            inference_steps: 10,
            solver,
        }
    }

    /// A batch whose observations are all the same and whose one action dimension is −1 for 30%
    /// of the rows and +1 for the rest: the best deterministic regressor would predict 0.4, a
    /// generative policy must produce both modes.
    pub(crate) fn bimodal(n: usize, rng: &mut Rng) -> ChunkBatch {
        let s = shape(1, 1);
        let target: Vec<f32> = (0..n).map(|_| if rng.unit() < 0.3 { -1.0 } else { 1.0 }).collect();
        ChunkBatch {
            batch: n,
            observation_steps: 2,
            chunk_length: 1,
            laser: vec![0.5; n * 2 * s.laser],
            history: vec![0.0; n * 2 * s.history],
            proprioception_goal: vec![0.1; n * 2 * (s.proprioception + s.goal)],
            target,
            mask: vec![1.0; n],
        }
    }

    /// A diffusion policy trained on [`bimodal`] (the teacher of the consistency tests too).
    pub(crate) fn trained_bimodal_teacher() -> DpNet {
        let device = Device::flex().autodiff();
        let mut model =
            crate::device::seeded(&device, 8, || DpNet::new(&shape(1, 1), &settings(EdmSolver::Heun), &device));
        let mut optim = optimizer(0.0);
        let mut rng = Rng::new(4);
        for _ in 0..1200 {
            let b = bimodal(128, &mut rng);
            model = step(model, &mut optim, &b, ChunkLoss::Mse, 2e-3, &mut rng, &device).0;
        }
        model.valid()
    }

    /// Observation windows of `n` rows as [`bimodal`] has them.
    pub(crate) fn bimodal_inputs(n: usize) -> [Tensor<3>; 3] {
        let flex = Device::flex();
        let input = |w: usize, v: f32| Tensor::<3>::from_data(TensorData::new(vec![v; n * 2 * w], [n, 2, w]), &flex);
        [input(4, 0.5), input(3, 0.0), input(3, 0.1)]
    }

    #[test]
    fn a_trained_diffusion_policy_samples_both_modes_in_their_proportions() {
        let model = trained_bimodal_teacher();
        let n = 1000;
        let [laser, history, prop] = bimodal_inputs(n);
        let (out, evals) = model.predict(laser, history, prop, &mut Rng::new(9));
        assert_eq!(evals, 19, "Heun: 2 × 10 − 1 network evaluations per chunk");
        let x = out.into_data().try_to_vec::<f32>().unwrap();
        let right = x.iter().filter(|&&v| v > 0.0).count() as f64 / n as f64;
        let near = x.iter().filter(|&&v| (v.abs() - 1.0).abs() < 0.25).count() as f64 / n as f64;
        assert!((right - 0.7).abs() < 0.07, "{right:.3} of the samples in the +1 mode, expected 0.7");
        assert!(near > 0.8, "{near:.3} of the samples within 0.25 of a mode");
    }

    #[test]
    fn the_denoiser_is_exact_at_zero_noise_by_construction() {
        // c_skip → 1 and c_out → 0 as σ → 0: D(x; σ_min) ≈ x whatever the network says.
        let device = Device::flex();
        let model =
            crate::device::seeded(&device, 1, || DpNet::new(&shape(3, 14), &settings(EdmSolver::Euler), &device));
        let zeros = |w: usize| Tensor::<3>::zeros([2, 2, w], &device);
        let memory = model.memory(zeros(4), zeros(3), zeros(3));
        let x = {
            let _stream = crate::device::hold_stream(&device, 2);
            Tensor::<3>::random([2, 3, 14], burn::tensor::Distribution::Normal(0.0, 1.0), &device)
        };
        let d = model.denoise(memory, x.clone(), &[1e-4, 1e-4]);
        let diff: f32 = (d - x).abs().max().into_scalar::<f32>();
        assert!(diff < 1e-3, "{diff}");
    }
}
