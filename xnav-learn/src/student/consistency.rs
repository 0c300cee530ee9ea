//! Consistency Policy (Prasad et al. 2024): a one-step student distilled from a Diffusion Policy
//! teacher with consistency trajectory model training (CTM, Kim et al. 2023).
//!
//! The student learns the jump G_θ(x_t, t, s) = (s/t) x_t + (1 − s/t) g_θ(x_t, t, s) along the
//! teacher's probability-flow ODE from any level t to any lower level s; one network evaluation
//! from σ_max to s = 0 is the one-step policy. `g_θ` is the teacher's network (the same encoders
//! and transformer denoiser, `DpNet`) with one more input, the ratio s/t, added to every action
//! token through a zero-initialised layer, so a fresh student is the teacher's denoiser at every s.
//!
//! One training step, on a batch sharing one (t, u, s) of the teacher's discretization:
//! - CTM term: ‖G_θ(x_t, t, s) − G_θ⁻(Solver_teacher(x_t, t → u), u, s)‖², θ⁻ the EMA target and
//!   the solver Heun along the discretization, so a target that ends at u = s is the teacher's
//!   own trajectory;
//! - DSM term: the EDM denoising loss of g_θ(x_σ, σ, σ), which keeps g a denoiser.
//!
//! The distance is taken at level s, not after a further jump to 0 as in CTM's feature-space
//! loss: there is no image feature network here, and at s = 0 the two coincide. Half of the steps
//! take s = 0, the jump inference uses; the rest draw s uniformly below t (xnav's choice; CTM
//! draws s uniformly).

use std::path::Path;

use burn::module::{ModuleMapper, ModuleVisitor, Param};
use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;

use xnav_core::config::method::{ChunkLoss, EdmSolver};
use xnav_core::rng::Rng;

use super::batch::ChunkBatch;
use super::diffusion::{DiffusionSettings, DpNet, column, normals};
use super::edm::{karras_sigmas, loss_weight, sample};
pub use super::file::ConsistencySettings;
use super::file::{Buildable, NetworkSpec};
use super::init::ParameterStart;
use super::navact::NavActShape;
use super::nets::{StudentModel, batch_tensors};

use crate::error::LearnError;

/// g_θ(x_t, t, s).
#[derive(Module, Debug)]
pub struct JumpNet {
    denoiser: DpNet,
    /// s/t → a token offset: a hidden layer, then a zero-initialised output layer.
    level_hidden: Linear,
    target_level: Linear,
}

impl JumpNet {
    fn new(shape: &NavActShape, settings: &DiffusionSettings, device: &Device, start: ParameterStart) -> Self {
        let d = shape.model_width();
        // Zero through the initializer, not by overwriting the weights, so they train.
        let target_level = LinearConfig::new(d, d).with_initializer(burn::nn::Initializer::Zeros).init(device);
        Self {
            denoiser: DpNet::build(shape, settings, device, start),
            level_hidden: LinearConfig::new(1, d).init(device),
            target_level,
        }
    }

    fn memory(&self, laser: Tensor<3>, history: Tensor<3>, proprioception_goal: Tensor<3>) -> Tensor<3> {
        self.denoiser.memory(laser, history, proprioception_goal)
    }

    /// g(x, t, s) for per-row levels.
    fn g(&self, memory: Tensor<3>, x: Tensor<3>, t: &[f64], s: &[f64]) -> Tensor<3> {
        let device = x.device();
        let ratio: Vec<f64> = t.iter().zip(s).map(|(t, s)| s / t).collect();
        let extra = self
            .target_level
            .forward(burn::tensor::activation::silu(self.level_hidden.forward(column(&ratio, &device))));
        self.denoiser.denoise_conditioned(memory, x, t, Some(extra))
    }

    /// G(x, t, s) = (s/t) x + (1 − s/t) g(x, t, s).
    fn jump(&self, memory: Tensor<3>, x: Tensor<3>, t: &[f64], s: &[f64]) -> Tensor<3> {
        let device = x.device();
        let ratio: Vec<f64> = t.iter().zip(s).map(|(t, s)| s / t).collect();
        let keep = column(&ratio, &device);
        let g = self.g(memory, x.clone(), t, s);
        x * keep.clone() + g * (keep.neg() + 1.0)
    }
}

/// Consistency Policy's network: the jump G(x_t, t, s), its EMA target and the teacher it is distilled from.
#[derive(Module, Debug)]
pub struct CpNet {
    student: JumpNet,
    /// θ⁻, the EMA of the student; saved with it so a resumed run continues exactly.
    target: JumpNet,
    #[module(skip)]
    teacher: Option<DpNet>,
    #[module(skip)]
    settings: ConsistencySettings,
    #[module(skip)]
    shape: NavActShape,
}

impl CpNet {
    /// A network of `shape` on the teacher's architecture; the teacher is loaded for training.
    pub fn new(shape: &NavActShape, settings: &ConsistencySettings, device: &Device) -> Self {
        Self::build(shape, settings, device, ParameterStart::Drawn)
    }

    /// A network of `shape` for a saved file to fill; nothing is drawn.
    pub fn unloaded(shape: &NavActShape, settings: &ConsistencySettings, device: &Device) -> Self {
        Self::build(shape, settings, device, ParameterStart::Unloaded)
    }

    fn build(shape: &NavActShape, settings: &ConsistencySettings, device: &Device, start: ParameterStart) -> Self {
        Self {
            student: JumpNet::new(shape, &settings.teacher, device, start),
            target: JumpNet::new(shape, &settings.teacher, device, start),
            teacher: None,
            settings: settings.clone(),
            shape: shape.clone(),
        }
    }

    /// Its settings.
    pub fn settings(&self) -> &ConsistencySettings {
        &self.settings
    }

    /// A student of `teacher` in memory (tests and benchmarks): the teacher's weights in the
    /// student and its target.
    pub fn distilling(self, teacher: DpNet) -> Self {
        let student = JumpNet { denoiser: blend(self.student.denoiser, &teacher, 0.0), ..self.student };
        let target = JumpNet { denoiser: blend(self.target.denoiser, &teacher, 0.0), ..self.target };
        Self { student, target, teacher: Some(teacher.valid()), ..self }
    }

    /// The CTM discretization: `discretization_steps` levels from σ_max down to σ_min, then 0.
    fn grid(&self) -> Vec<f64> {
        karras_sigmas(self.settings.ctm.discretization_steps, &self.settings.teacher.edm)
    }
}

/// `into`'s parameters moved toward `from`'s, parameter by parameter in visiting order (both have
/// the same structure): into ← decay·into + (1 − decay)·from. Each module keeps its own parameter
/// ids, so the optimiser never confuses the student with its target.
fn blend<M: Module>(into: M, from: &M, decay: f64) -> M {
    struct Collect(Vec<Tensor<1>>);
    impl ModuleVisitor for Collect {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let value = param.val().detach();
            let n = value.shape().num_elements();
            self.0.push(value.reshape([n]));
        }
    }
    struct Blend {
        values: std::vec::IntoIter<Tensor<1>>,
        decay: f64,
    }
    impl ModuleMapper for Blend {
        fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let source = self.values.next().expect("modules of the same structure");
            let decay = self.decay;
            param.map(|t| {
                let grad = t.is_require_grad();
                let source = if t.is_autodiff() { source.autodiff() } else { source.inner() };
                let source = source.reshape(t.dims());
                let value = if decay == 0.0 { source } else { t.detach() * decay + source * (1.0 - decay) }.detach();
                if grad { value.require_grad() } else { value }
            })
        }
    }
    let mut collect = Collect(Vec::new());
    from.visit(&mut collect);
    into.map(&mut Blend { values: collect.0.into_iter(), decay })
}

/// A masked mean of squared errors, weighted per row.
fn masked_mean(error: Tensor<3>, mask: Tensor<3>, weights: Option<Tensor<3>>) -> Tensor<1> {
    let squared = error.powi_scalar(2) * mask.clone();
    let squared = match weights {
        Some(w) => squared * w,
        None => squared,
    };
    squared.sum() / mask.sum().clamp_min(1.0)
}

impl StudentModel for CpNet {
    fn batch_loss(&self, batch: &ChunkBatch, _loss: ChunkLoss, rng: &mut Rng, device: &Device) -> Tensor<1> {
        let teacher = self.teacher.as_ref().expect("a consistency student trains with its teacher (prepare_training)");
        let plain = device.clone().inner();
        let [laser, history, prop, target, mask] = batch_tensors(batch, device);
        let b = batch.batch;
        let dims = target.dims();
        let n = dims.iter().product::<usize>();
        let settings = &self.settings;

        // CTM: one (t, u, s) on the grid for the whole batch.
        let grid = self.grid();
        let last = grid.len() - 1; // σ = 0
        let i = if rng.unit() < 0.5 { 0 } else { rng.below(last as u64) as usize };
        let j = if rng.unit() < 0.5 { last } else { i + 1 + rng.below((last - i) as u64) as usize };
        let k = if rng.unit() < 0.5 { j } else { i + 1 + rng.below((j - i) as u64) as usize };
        let (t, u, s) = (grid[i], grid[k], grid[j]);
        let noise = normals(rng, n);
        let clean: Vec<f32> = batch.target.clone();
        let x_t: Vec<f64> = clean.iter().zip(&noise).map(|(a, z)| f64::from(*a) + t * f64::from(*z)).collect();
        let on = |v: &[f64], dev: &Device| {
            Tensor::<3>::from_data(TensorData::new(v.iter().map(|&x| x as f32).collect::<Vec<f32>>(), dims), dev)
        };
        let teacher_memory = teacher.memory(laser.clone().inner(), history.clone().inner(), prop.clone().inner());
        let mut denoise = |x: &[f64], sigma: f64| -> Vec<f64> {
            let out = teacher.denoise(teacher_memory.clone(), on(x, &plain), &vec![sigma; b]);
            out.into_data().try_to_vec::<f32>().expect("f32").into_iter().map(f64::from).collect()
        };
        let (x_u, _) = sample(x_t.clone(), &grid[i..=k], EdmSolver::Heun, &mut denoise);
        let goal = if k == j {
            on(&x_u, &plain)
        } else {
            let frozen = self.target.valid();
            let memory = frozen.memory(laser.clone().inner(), history.clone().inner(), prop.clone().inner());
            frozen.jump(memory, on(&x_u, &plain), &vec![u; b], &vec![s; b])
        };
        let memory = self.student.memory(laser, history, prop);
        let predicted = self.student.jump(memory.clone(), on(&x_t, device), &vec![t; b], &vec![s; b]);
        let ctm = masked_mean(predicted - goal.autodiff().detach(), mask.clone(), None);

        // DSM on g(x_σ, σ, σ), at the teacher's training levels.
        let levels = karras_sigmas(settings.teacher.train_noise_levels, &settings.teacher.edm);
        let sigmas: Vec<f64> = (0..b).map(|_| levels[rng.below(levels.len() as u64 - 1) as usize]).collect();
        let noise = Tensor::<3>::from_data(TensorData::new(normals(rng, n), dims), device);
        let noisy = target.clone() + noise * column(&sigmas, device);
        let denoised = self.student.g(memory, noisy, &sigmas, &sigmas);
        let weights = column(
            &sigmas.iter().map(|&s| loss_weight(s, settings.teacher.edm.sigma_data)).collect::<Vec<_>>(),
            device,
        );
        let dsm = masked_mean(denoised - target, mask, Some(weights));
        ctm * settings.ctm.ctm_weight + dsm * settings.ctm.dsm_weight
    }

    /// `inference_steps` jumps down the EDM schedule; one jump from σ_max to 0 by default.
    fn predict(
        &self,
        laser: Tensor<3>,
        history: Tensor<3>,
        proprioception_goal: Tensor<3>,
        rng: &mut Rng,
    ) -> (Tensor<3>, usize) {
        let batch = laser.dims()[0];
        let sigma_max = self.settings.teacher.edm.sigma_max;
        let n = batch * self.shape.chunk_length * self.shape.actions;
        let start: Vec<f32> = (0..n).map(|_| (rng.normal() * sigma_max) as f32).collect();
        self.jumps_from(self.student.memory(laser, history, proprioception_goal), start)
    }

    fn prepare_training(self, teacher: Option<&Path>, fresh: bool, device: &Device) -> Result<Self, LearnError> {
        let dir = teacher.ok_or_else(|| {
            LearnError::Invalid("a consistency policy is distilled from a teacher: name its policy folder".into())
        })?;
        let plain = device.clone().inner();
        let teacher = super::file::load_teacher(dir, &self.settings.teacher, &self.shape, &plain)?;
        if fresh { Ok(self.distilling(teacher)) } else { Ok(Self { teacher: Some(teacher), ..self }) }
    }

    fn after_step(self) -> Self {
        let target = blend(self.target, &self.student, self.settings.ctm.ema_decay);
        Self { target, ..self }
    }

    fn policy_parameters(&self) -> usize {
        self.student.num_params()
    }
}

impl CpNet {
    /// The chunks from standard-normal `noise` [B, L_a, actions] (x_T = σ_max · noise), as an
    /// export's `noise` input gives them.
    pub fn predict_from_noise(
        &self,
        laser: Tensor<3>,
        history: Tensor<3>,
        proprioception_goal: Tensor<3>,
        noise: &[f32],
    ) -> Tensor<3> {
        let sigma_max = self.settings.teacher.edm.sigma_max;
        let start = noise.iter().map(|&z| (f64::from(z) * sigma_max) as f32).collect();
        self.jumps_from(self.student.memory(laser, history, proprioception_goal), start).0
    }

    /// `inference_steps` jumps down the schedule from `start` (x_T, row-major [B, L_a, actions]).
    fn jumps_from(&self, memory: Tensor<3>, start: Vec<f32>) -> (Tensor<3>, usize) {
        let batch = memory.dims()[0];
        let dims = [batch, self.shape.chunk_length, self.shape.actions];
        let mut x = Tensor::<3>::from_data(TensorData::new(start, dims), &memory.device());
        let levels = karras_sigmas(self.settings.inference_steps, &self.settings.teacher.edm);
        for pair in levels.windows(2) {
            x = self.student.jump(memory.clone(), x, &vec![pair[0]; batch], &vec![pair[1]; batch]);
        }
        (x, levels.len() - 1)
    }

    /// The student's parameters with PyTorch's names (its EMA target and teacher are training
    /// state, not the policy).
    pub fn named_tensors(&self) -> Vec<(String, crate::export::onnx::Tensor)> {
        use crate::export::layers::linear_tensors;
        let mut out = self.student.denoiser.named_tensors_under("denoiser.");
        out.extend(linear_tensors("level_hidden", &self.student.level_hidden));
        out.extend(linear_tensors("target_level", &self.student.target_level));
        out
    }

    /// The jumps as ONNX nodes, in float32 as [`Self::predict`] takes them: x_T = σ_max · `noise`,
    /// then G(x, t, s) = (s/t) x + (1 − s/t) g(x, t, s) per jump. Returns the standardised chunks.
    pub fn to_onnx(&self, g: &mut crate::export::onnx::Graph, inputs: [&str; 3], steps: usize, noise: &str) -> String {
        use crate::export::layers::{linear, silu};
        use crate::export::onnx::{Attribute, DOUBLE};
        const FLOAT: i64 = 1;
        let net = &self.student;
        let memory = net.denoiser.memory_onnx(g, inputs, steps);
        let wide = g.op("Cast", &[noise], &[Attribute::Int("to", DOUBLE)]);
        let sigma_max = g.constant_f64("edm.sigma_max", &[], &[self.settings.teacher.edm.sigma_max]);
        let start = g.op("Mul", &[&wide, &sigma_max], &[]);
        let mut x = g.op("Cast", &[&start], &[Attribute::Int("to", FLOAT)]);
        let levels = karras_sigmas(self.settings.inference_steps, &self.settings.teacher.edm);
        for (i, pair) in levels.windows(2).enumerate() {
            let (t, s) = (pair[0], pair[1]);
            let ratio = s / t;
            let r = g.constant(&format!("jump_{i}.ratio"), &[1, 1, 1], &[ratio as f32]);
            let hidden = linear(g, &r, "level_hidden", &net.level_hidden);
            let hidden = silu(g, &hidden);
            // The linear helpers name weights by prefix; the denoiser's are under `denoiser.` in
            // the safetensors file and by their own names in the graph, which is all one model.
            let extra = linear(g, &hidden, "target_level", &net.target_level);
            let jumped = net.denoiser.denoise_onnx(g, &memory, &x, t, Some(&extra), &format!("jump_{i}"));
            let keep = g.constant(&format!("jump_{i}.keep"), &[], &[ratio as f32]);
            let rest = g.constant(&format!("jump_{i}.rest"), &[], &[-(ratio as f32) + 1.0]);
            let kept = g.op("Mul", &[&x, &keep], &[]);
            let moved = g.op("Mul", &[&jumped, &rest], &[]);
            x = g.op("Add", &[&kept, &moved], &[]);
        }
        x
    }

    /// `config.json`'s account of the jumps the ONNX graph unrolls.
    pub fn sampling_config(&self) -> serde_json::Value {
        serde_json::json!({
            "noise_input": "noise: standard-normal draws [batch, chunk_length, actions], fresh at every prediction",
            "start": "x = float32(sigma_max * noise)",
            "sigmas": karras_sigmas(self.settings.inference_steps, &self.settings.teacher.edm),
            "edm": self.settings.teacher.edm,
            "step": "for each (t, s) of sigmas: x = (s / t) x + (1 - s / t) g(x, t, s), g the teacher's denoiser with \
                target_level(silu(level_hidden(s / t))) added to every action token",
            "network_evaluations": self.settings.inference_steps,
            "precision": "float32",
            "unrolled_in_onnx": true,
        })
    }
}

impl Buildable for CpNet {
    const KIND: &'static str = "ConsistencyPolicy";
    fn describes(spec: &NetworkSpec) -> bool {
        matches!(spec, NetworkSpec::Consistency(_))
    }
    fn build(spec: &NetworkSpec, shape: &NavActShape, device: &Device) -> Self {
        let NetworkSpec::Consistency(settings) = spec else { unreachable!("checked by describes") };
        CpNet::new(shape, settings, device)
    }
    fn unloaded(spec: &NetworkSpec, shape: &NavActShape, device: &Device) -> Self {
        let NetworkSpec::Consistency(settings) = spec else { unreachable!("checked by describes") };
        CpNet::unloaded(shape, settings, device)
    }
    fn with_stand_in_teacher(self, shape: &NavActShape, device: &Device) -> Self {
        let teacher = crate::device::seeded(device, 2, || DpNet::new(shape, &self.settings().teacher, device));
        self.distilling(teacher)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::student::diffusion::tests::{bimodal, bimodal_inputs, settings, shape, trained_bimodal_teacher};
    use crate::student::fit::{optimizer, step};
    use xnav_core::config::method::CtmConfig;
    use xnav_core::config::method::EdmSolver;

    fn ctm(ema_decay: f64) -> ConsistencySettings {
        ConsistencySettings {
            teacher: settings(EdmSolver::Heun),
            ctm: CtmConfig { discretization_steps: 18, dsm_weight: 1.0, ctm_weight: 1.0, ema_decay },
            inference_steps: 1,
        }
    }

    /// The probability-flow ODE maps each starting noise to one sample; a one-step student must
    /// reproduce the teacher's map, not merely its proportions: from the same noise, the same
    /// mode.
    #[test]
    fn the_one_step_student_matches_its_teachers_samples() {
        let teacher = trained_bimodal_teacher();
        let device = Device::flex().autodiff();
        let settings = ctm(0.99);
        let mut model = crate::device::seeded(&device, 11, || CpNet::new(&shape(1, 1), &settings, &device))
            .distilling(teacher.clone());
        let mut optim = optimizer(0.0);
        let mut rng = Rng::new(12);
        for _ in 0..1500 {
            let b = bimodal(128, &mut rng);
            model = step(model, &mut optim, &b, ChunkLoss::Mse, 2e-3, &mut rng, &device).0;
        }
        let model = model.valid();
        let n = 1000;
        let [laser, history, prop] = bimodal_inputs(n);
        // Both draw their starting noise first from the same stream: the same x_T.
        let (student, evals) = model.predict(laser.clone(), history.clone(), prop.clone(), &mut Rng::new(9));
        let (teacher, teacher_evals) = teacher.predict(laser, history, prop, &mut Rng::new(9));
        assert_eq!((evals, teacher_evals), (1, 19), "one network evaluation per chunk against Heun's 19");
        let (x, y) =
            (student.into_data().try_to_vec::<f32>().unwrap(), teacher.into_data().try_to_vec::<f32>().unwrap());
        let right = |v: &[f32]| v.iter().filter(|&&v| v > 0.0).count() as f64 / v.len() as f64;
        let agree = x.iter().zip(&y).filter(|(a, b)| (**a > 0.0) == (**b > 0.0)).count() as f64 / n as f64;
        let near = x.iter().filter(|&&v| (v.abs() - 1.0).abs() < 0.25).count() as f64 / n as f64;
        let error = x.iter().zip(&y).map(|(a, b)| (a - b).abs() as f64).sum::<f64>() / n as f64;
        assert!(agree > 0.95, "student and teacher sent {agree:.3} of the same noises to the same mode");
        assert!((right(&x) - right(&y)).abs() < 0.04, "+1 mode: student {:.3}, teacher {:.3}", right(&x), right(&y));
        assert!(near > 0.7, "{near:.3} of the one-step samples within 0.25 of a mode");
        assert!(error < 0.25, "mean |student − teacher| = {error:.3}");
    }
}
