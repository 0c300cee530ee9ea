//! The interface every student method is driven through, and Nav-ACT behind it.
//!
//! A policy drives a batch of robots ("slots") at once: evaluation steps many environments side
//! by side, and one batched network evaluation per step serves every slot that needs one.

use std::collections::VecDeque;
use std::path::Path;

use burn::prelude::*;

use xnav_core::config::method::{ChunkInference, InferenceStrategy};
use xnav_core::config::robot::RobotKind;
use xnav_core::fsutil::write_atomic;
use xnav_core::task::layout::{Layout, action_mask};

use super::chunks::ChunkExecutor;
use super::consistency::CpNet;
use super::data::{InputSlices, push_inputs};
use super::diffusion::DpNet;
pub use super::file::{
    Buildable, ConsistencySettings, NetworkSpec, STUDENT_FORMAT, StudentFile, fresh, load_teacher, read_student_file,
    shape_difference, unloaded,
};
use super::navact::{NavAct, NavActShape};
use super::nets::{BcNet, StudentModel};
use crate::ppo::checkpoint::io;
use xnav_core::rng::Rng;

use crate::error::LearnError;

/// A student policy in the unified space.
pub trait Policy {
    /// The method's name (`xnav`, `bc`, …).
    fn method(&self) -> &str;
    /// Starts a new episode in every slot, one robot per slot.
    fn start(&mut self, kinds: &[RobotKind]);
    /// Starts a new episode in one slot.
    fn reset(&mut self, slot: usize);
    /// This step's unified observation of every slot → its unified 14-d action (dimensions the
    /// robot does not use are 0).
    fn act(&mut self, observations: &[Vec<f32>]) -> Vec<Vec<f32>>;
    /// Network evaluations so far, summed over slots.
    fn network_evaluations(&self) -> usize;
    /// Seeds what a sampling policy draws from now on (after `start`); nothing for the others.
    fn reseed(&mut self, _seed: u64) {}
}

/// A student network with its per-slot observation windows and chunk executors.
pub struct StudentPolicy<M: StudentModel> {
    /// The method's name.
    pub method: String,
    /// What its policy file says.
    pub file: StudentFile,
    model: M,
    device: Device,
    slices: InputSlices,
    windows: Vec<VecDeque<Vec<f32>>>,
    executors: Vec<ChunkExecutor>,
    kinds: Vec<RobotKind>,
    /// What a sampling network draws (none for Nav-ACT and BC); reseeded at `start`.
    rng: Rng,
    evaluations: usize,
}

fn strategy(inference: &ChunkInference, kind: RobotKind) -> InferenceStrategy {
    match kind {
        RobotKind::Wheeled => inference.wheeled,
        RobotKind::Quadruped => inference.quadruped,
    }
}

/// Nav-ACT's policy (X-Nav, its variants and BCT).
pub type NavActPolicy = StudentPolicy<NavAct>;

impl<M: StudentModel> StudentPolicy<M> {
    /// The policy of a trained `model` on observations laid out as `observation`.
    pub fn new(method: &str, file: StudentFile, model: M, observation: &Layout, device: &Device) -> Self {
        Self {
            method: method.into(),
            file,
            model,
            device: device.clone(),
            slices: InputSlices::of(observation),
            windows: Vec::new(),
            executors: Vec::new(),
            kinds: Vec::new(),
            rng: Rng::new(0),
            evaluations: 0,
        }
    }

    /// The de-standardised chunks the network predicts for raw observation `windows` (each
    /// `observation_steps` observations, oldest first), before any chunk strategy: [window][step
    /// of the chunk][unified action]. A sampling network draws from a fixed seed.
    pub fn predict_chunks(&self, windows: &[Vec<Vec<f32>>]) -> Vec<Vec<Vec<f32>>> {
        self.predict_chunks_with(windows, &mut |model, laser, history, prop| {
            model.predict(laser, history, prop, &mut Rng::new(0)).0
        })
    }

    /// [`Self::predict_chunks`] with `predict` in place of the network's own: standardised
    /// encoder inputs [B, L_o, ·] → standardised chunks (an export feeds a sampler its noise).
    pub fn predict_chunks_with(
        &self,
        windows: &[Vec<Vec<f32>>],
        predict: &mut dyn FnMut(&M, Tensor<3>, Tensor<3>, Tensor<3>) -> Tensor<3>,
    ) -> Vec<Vec<Vec<f32>>> {
        let (lo, la, a) = (self.file.shape.observation_steps, self.file.shape.chunk_length, self.file.shape.actions);
        let (mut laser, mut history, mut prop) = (Vec::new(), Vec::new(), Vec::new());
        for window in windows {
            assert_eq!(window.len(), lo, "a window holds observation_steps observations");
            for obs in window {
                let mut x = obs.clone();
                self.file.normalization.observation.apply(&mut x);
                push_inputs(&self.slices, &x, &mut laser, &mut history, &mut prop);
            }
        }
        let n = windows.len();
        let t = |v: Vec<f32>| {
            let w = v.len() / (n * lo);
            Tensor::<3>::from_data(TensorData::new(v, [n, lo, w]), &self.device)
        };
        let out = predict(&self.model, t(laser), t(history), t(prop));
        let mut values: Vec<f32> = out.into_data().try_to_vec::<f32>().expect("f32 tensor");
        self.file.normalization.action.invert(&mut values);
        values.chunks(la * a).map(|c| c.chunks(a).map(<[f32]>::to_vec).collect()).collect()
    }

    /// The network (for saving and for benchmarks).
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Writes `policy.json` and `model.bpk` into `dir`.
    pub fn save(&self, dir: &Path) -> Result<(), LearnError> {
        save_student(dir, &self.file, &self.model)
    }

    /// Loads a student saved by [`Self::save`] for an experiment whose network shape is
    /// `expected` (`None`: whatever the file says). A file of another format, another network
    /// or another shape is rejected, naming what differs.
    pub fn load(
        method: &str,
        dir: &Path,
        observation: &Layout,
        expected: Option<&NavActShape>,
        device: &Device,
    ) -> Result<Self, LearnError>
    where
        M: Buildable,
    {
        Self::open(method, dir, read_student_file(dir, expected)?, observation, device)
    }

    /// The network of a checked policy file, read from `dir/model.bpk`.
    fn open(
        method: &str,
        dir: &Path,
        file: StudentFile,
        observation: &Layout,
        device: &Device,
    ) -> Result<Self, LearnError>
    where
        M: Buildable,
    {
        let model = unloaded::<M>(&file.model, &file.shape, device)
            .map_err(|e| LearnError::file(&dir.join("policy.json"), e))?;
        let model = crate::device::load_module(model, &dir.join("model.bpk"))?;
        Ok(Self::new(method, file, model, observation, device))
    }
}

/// Any saved student, behind the [`Policy`] interface.
pub fn load_policy(
    method: &str,
    dir: &Path,
    observation: &Layout,
    expected: Option<&NavActShape>,
    device: &Device,
) -> Result<Box<dyn Policy>, LearnError> {
    load_policy_with_inference(method, dir, observation, expected, None, device)
}

/// [`load_policy`], acting by `inference` instead of the file's own where given: an inference
/// variant runs its base's weights.
pub fn load_policy_with_inference(
    method: &str,
    dir: &Path,
    observation: &Layout,
    expected: Option<&NavActShape>,
    inference: Option<ChunkInference>,
    device: &Device,
) -> Result<Box<dyn Policy>, LearnError> {
    let mut file = read_student_file(dir, expected)?;
    if let Some(inference) = inference {
        file.inference = inference;
    }
    Ok(match file.model {
        NetworkSpec::NavAct => Box::new(StudentPolicy::<NavAct>::open(method, dir, file, observation, device)?),
        NetworkSpec::Bc { .. } => Box::new(StudentPolicy::<BcNet>::open(method, dir, file, observation, device)?),
        NetworkSpec::Diffusion(_) => Box::new(StudentPolicy::<DpNet>::open(method, dir, file, observation, device)?),
        NetworkSpec::Consistency(_) => Box::new(StudentPolicy::<CpNet>::open(method, dir, file, observation, device)?),
    })
}

/// Writes `policy.json` and `model.bpk` into `dir` (each written, then renamed).
pub fn save_student<M: StudentModel>(dir: &Path, file: &StudentFile, model: &M) -> Result<(), LearnError> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let tmp = dir.join("model.bpk.tmp");
    crate::device::with_stable_ids(model.clone()).save_file(&tmp).map_err(|e| io(&tmp, e))?;
    let model_path = dir.join("model.bpk");
    std::fs::rename(&tmp, &model_path).map_err(|e| io(&model_path, e))?;
    let path = dir.join("policy.json");
    write_atomic(&path, serde_json::to_string_pretty(file).expect("serializes").as_bytes()).map_err(|e| io(&path, e))
}

impl<M: StudentModel> Policy for StudentPolicy<M> {
    fn method(&self) -> &str {
        &self.method
    }

    fn start(&mut self, kinds: &[RobotKind]) {
        let (la, k, executed) =
            (self.file.shape.chunk_length, self.file.inference.temporal_ensemble_k, self.file.inference.executed_steps);
        self.kinds = kinds.to_vec();
        self.windows = vec![VecDeque::new(); kinds.len()];
        self.executors = kinds
            .iter()
            .map(|&kind| ChunkExecutor::new(strategy(&self.file.inference, kind), la, k, executed))
            .collect();
        self.rng = Rng::new(0);
        self.evaluations = 0;
    }

    fn reset(&mut self, slot: usize) {
        self.windows[slot].clear();
        self.executors[slot].reset();
    }

    fn act(&mut self, observations: &[Vec<f32>]) -> Vec<Vec<f32>> {
        let lo = self.file.shape.observation_steps;
        for (window, obs) in self.windows.iter_mut().zip(observations) {
            let mut x = obs.clone();
            self.file.normalization.observation.apply(&mut x);
            // An episode's first window is its first observation repeated, as in training.
            while window.len() < lo {
                window.push_back(x.clone());
            }
            window.push_back(x);
            window.pop_front();
        }
        let needing: Vec<usize> = (0..observations.len()).filter(|&s| self.executors[s].needs_prediction()).collect();
        if !needing.is_empty() {
            let (mut laser, mut history, mut prop) = (Vec::new(), Vec::new(), Vec::new());
            for &s in &needing {
                for obs in &self.windows[s] {
                    push_inputs(&self.slices, obs, &mut laser, &mut history, &mut prop);
                }
            }
            let n = needing.len();
            let t = |v: Vec<f32>| {
                let w = v.len() / (n * lo);
                Tensor::<3>::from_data(TensorData::new(v, [n, lo, w]), &self.device)
            };
            let (out, evaluations) = self.model.predict(t(laser), t(history), t(prop), &mut self.rng);
            self.evaluations += evaluations * n;
            let mut values: Vec<f32> = out.into_data().try_to_vec::<f32>().expect("f32 tensor");
            self.file.normalization.action.invert(&mut values);
            let (la, a) = (self.file.shape.chunk_length, self.file.shape.actions);
            for (k, &s) in needing.iter().enumerate() {
                let chunk = (0..la).map(|j| values[(k * la + j) * a..(k * la + j + 1) * a].to_vec()).collect();
                self.executors[s].push(chunk);
            }
        }
        (0..observations.len())
            .map(|s| {
                let mut action = self.executors[s].act();
                for (x, used) in action.iter_mut().zip(action_mask(self.kinds[s])) {
                    if !used {
                        *x = 0.0;
                    }
                }
                action
            })
            .collect()
    }

    fn network_evaluations(&self) -> usize {
        self.evaluations
    }

    fn reseed(&mut self, seed: u64) {
        self.rng = Rng::new(seed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::student::data::Normalization;
    use crate::student::data::Standardizer;
    use std::path::PathBuf;

    fn shape() -> NavActShape {
        NavActShape {
            laser: 4,
            history: 3,
            proprioception: 2,
            goal: 2,
            laser_width: 8,
            history_width: 4,
            proprioception_width: 4,
            observation_steps: 2,
            chunk_length: 3,
            layers: 1,
            heads: 2,
            feedforward: 16,
            dropout: 0.0,
            actions: 14,
            query_init_std: 0.02,
            style: xnav_core::config::experiment::DecoderStyle::PreNorm,
        }
    }

    fn layout() -> Layout {
        Layout::from_terms(&[("goal", 2), ("proprioception", 2), ("history", 3), ("laser", 4)])
    }

    fn policy(inference: ChunkInference) -> NavActPolicy {
        let device = Device::flex();
        let shape = shape();
        let model = crate::device::seeded(&device, 4, || NavAct::new(&shape, &device));
        let mut observation = Standardizer::identity(11);
        observation.mean[10] = 2.0;
        let mut action = Standardizer::identity(14);
        action.std[0] = 3.0;
        let file = StudentFile {
            format: STUDENT_FORMAT.into(),
            model: NetworkSpec::NavAct,
            shape,
            normalization: Normalization { observation, action },
            inference,
        };
        NavActPolicy::new("xnav", file, model, &layout(), &device)
    }

    fn inference(wheeled: InferenceStrategy) -> ChunkInference {
        ChunkInference {
            wheeled,
            quadruped: InferenceStrategy::FirstAction,
            temporal_ensemble_k: 0.5,
            executed_steps: 3,
        }
    }

    fn run(p: &mut NavActPolicy, steps: usize) -> Vec<Vec<f32>> {
        p.start(&[RobotKind::Wheeled, RobotKind::Quadruped]);
        (0..steps)
            .flat_map(|t| {
                p.act(&[
                    (0..11).map(|i| (i + t) as f32 * 0.1).collect(),
                    (0..11).map(|i| (i * t) as f32 * -0.05).collect(),
                ])
            })
            .collect()
    }

    #[test]
    fn a_saved_student_acts_as_the_one_in_memory() {
        let mut a = policy(inference(InferenceStrategy::TemporalEnsemble));
        let dir = std::env::temp_dir().join(format!("xnav-student-{}", std::process::id()));
        a.save(&dir).unwrap();
        let mut b = NavActPolicy::load("xnav", &dir, &layout(), Some(&shape()), &Device::flex()).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let (x, y) = (run(&mut a, 7), run(&mut b, 7));
        assert_eq!(x, y);
        // Unused dimensions are zero: the wheeled slot's joints, the quadruped slot's velocities.
        assert!(x[0][2..].iter().all(|v| *v == 0.0) && x[0][..2].iter().any(|v| *v != 0.0));
        assert!(x[1][..2].iter().all(|v| *v == 0.0));
    }

    /// A policy file of every network kind: Nav-ACT, BC, DP (Heun, 3 steps), CP (2 jumps).
    fn every_kind_of_student_file() -> Vec<StudentFile> {
        use crate::student::diffusion::DiffusionSettings;
        use xnav_core::config::method::{EdmSchedule, EdmSolver};
        let base = policy(inference(InferenceStrategy::TemporalEnsemble)).file;
        let diffusion = DiffusionSettings {
            edm: EdmSchedule { sigma_min: 0.002, sigma_max: 80.0, sigma_data: 1.0, rho: 7.0 },
            train_noise_levels: 80,
            inference_steps: 3,
            solver: EdmSolver::Heun,
        };
        let consistency = ConsistencySettings {
            teacher: diffusion.clone(),
            ctm: xnav_core::config::method::CtmConfig {
                discretization_steps: 18,
                dsm_weight: 1.0,
                ctm_weight: 1.0,
                ema_decay: 0.999,
            },
            inference_steps: 2,
        };
        [
            NetworkSpec::NavAct,
            NetworkSpec::Bc { hidden: vec![8] },
            NetworkSpec::Diffusion(diffusion),
            NetworkSpec::Consistency(consistency),
        ]
        .into_iter()
        .map(|spec| {
            let mut file = StudentFile { model: spec.clone(), ..base.clone() };
            if let NetworkSpec::Bc { .. } = spec {
                // BC predicts one action from one observation.
                (file.shape.observation_steps, file.shape.chunk_length) = (1, 1);
            }
            file
        })
        .collect()
    }

    /// A fresh network of `file`'s kind saved into `dir`, and the same network as a policy in
    /// memory.
    fn save_any_kind(file: &StudentFile, dir: &Path) -> Box<dyn Policy> {
        let spec = &file.model;
        match spec {
            NetworkSpec::NavAct => saved_and_in_memory::<NavAct>(spec, file, dir),
            NetworkSpec::Bc { .. } => saved_and_in_memory::<BcNet>(spec, file, dir),
            NetworkSpec::Diffusion(_) => saved_and_in_memory::<DpNet>(spec, file, dir),
            NetworkSpec::Consistency(_) => saved_and_in_memory::<CpNet>(spec, file, dir),
        }
    }

    /// Every network kind saved and opened again through `load_policy` acts as in memory (the
    /// diffusion policy too: its sampler's noise restarts from the same seed at `start`).
    #[test]
    fn every_kind_of_student_round_trips_through_its_policy_file() {
        let device = Device::flex();
        for (k, file) in every_kind_of_student_file().into_iter().enumerate() {
            let spec = file.model.clone();
            let dir = std::env::temp_dir().join(format!("xnav-student-kind-{k}-{}", std::process::id()));
            let mut a = save_any_kind(&file, &dir);
            let mut b = load_policy("b", &dir, &layout(), Some(&file.shape), &device).unwrap();
            let _ = std::fs::remove_dir_all(&dir);
            let obs = |t: usize| {
                vec![
                    (0..11).map(|i| (i + t) as f32 * 0.1).collect::<Vec<f32>>(),
                    (0..11).map(|i| (i * t) as f32 * -0.05).collect(),
                ]
            };
            a.start(&[RobotKind::Wheeled, RobotKind::Quadruped]);
            b.start(&[RobotKind::Wheeled, RobotKind::Quadruped]);
            for t in 0..4 {
                assert_eq!(a.act(&obs(t)), b.act(&obs(t)), "{}", spec.kind());
            }
            // Heun with 3 steps: 5 evaluations per chunk; two consistency jumps: 2; a chunk per
            // step and slot.
            let per_chunk = match spec {
                NetworkSpec::Diffusion(_) => 5,
                NetworkSpec::Consistency(_) => 2,
                _ => 1,
            };
            assert_eq!(b.network_evaluations(), 4 * 2 * per_chunk, "{}", spec.kind());
        }
    }

    /// A training holds the device's random stream for a whole epoch (`student::train`), and an
    /// evaluation beside it opens policies: opening one must neither wait for the stream nor
    /// draw from it. Every kind opens here while this thread holds the stream, and the network
    /// it is built on has no parameter drawn before the file fills it.
    #[test]
    fn every_kind_of_student_opens_while_a_training_holds_the_stream() {
        struct CountDrawn(usize);
        impl burn::module::ModuleVisitor for CountDrawn {
            fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
                self.0 += usize::from(param.is_initialized());
            }
        }
        fn drawn<M: Buildable>(file: &StudentFile) -> usize {
            let mut count = CountDrawn(0);
            unloaded::<M>(&file.model, &file.shape, &Device::flex()).unwrap().visit(&mut count);
            count.0
        }
        let files = every_kind_of_student_file();
        let dirs: Vec<PathBuf> = (0..files.len())
            .map(|k| std::env::temp_dir().join(format!("xnav-student-open-{k}-{}", std::process::id())))
            .collect();
        for (file, dir) in files.iter().zip(&dirs) {
            save_any_kind(file, dir);
            let spec = &file.model;
            let count = match spec {
                NetworkSpec::NavAct => drawn::<NavAct>(file),
                NetworkSpec::Bc { .. } => drawn::<BcNet>(file),
                NetworkSpec::Diffusion(_) => drawn::<DpNet>(file),
                NetworkSpec::Consistency(_) => drawn::<CpNet>(file),
            };
            assert_eq!(count, 0, "{} draws {count} parameters before its file is loaded", spec.kind());
        }
        let held = crate::device::hold_stream(&Device::flex(), 17);
        let (sent, opened) = std::sync::mpsc::channel();
        let (to_open, shapes): (Vec<PathBuf>, Vec<NavActShape>) =
            (dirs.clone(), files.iter().map(|f| f.shape.clone()).collect());
        std::thread::spawn(move || {
            for (dir, shape) in to_open.iter().zip(&shapes) {
                let _ = sent.send(
                    load_policy("b", dir, &layout(), Some(shape), &Device::flex())
                        .map(|p| p.method().to_string())
                        .map_err(|e| e.to_string()),
                );
            }
        });
        for file in &files {
            let got = opened.recv_timeout(std::time::Duration::from_secs(120));
            assert!(
                matches!(got, Ok(Ok(ref m)) if m == "b"),
                "{} did not open while the stream was held: {got:?}",
                file.model.kind()
            );
        }
        drop(held);
        for dir in dirs {
            let _ = std::fs::remove_dir_all(dir);
        }
    }

    /// An unloaded network has the structure of a fresh one, parameter for parameter, so a saved
    /// file fills all of it.
    #[test]
    fn an_unloaded_network_counts_the_parameters_of_a_fresh_one() {
        fn both<M: Buildable>(file: &StudentFile) -> (usize, usize) {
            let device = Device::flex();
            let fresh = fresh::<M>(&file.model, &file.shape, &device, 5).unwrap().num_params();
            (fresh, unloaded::<M>(&file.model, &file.shape, &device).unwrap().num_params())
        }
        for file in every_kind_of_student_file() {
            let (fresh, unloaded) = match &file.model {
                NetworkSpec::NavAct => both::<NavAct>(&file),
                NetworkSpec::Bc { .. } => both::<BcNet>(&file),
                NetworkSpec::Diffusion(_) => both::<DpNet>(&file),
                NetworkSpec::Consistency(_) => both::<CpNet>(&file),
            };
            assert!(fresh > 0);
            assert_eq!(unloaded, fresh, "{}", file.model.kind());
        }
    }

    /// A fresh network of kind `M` saved into `dir`, and the same network as a policy in memory.
    fn saved_and_in_memory<M: Buildable>(spec: &NetworkSpec, file: &StudentFile, dir: &Path) -> Box<dyn Policy> {
        let device = Device::flex();
        let model = fresh::<M>(spec, &file.shape, &device, 3).unwrap();
        save_student(dir, file, &model).unwrap();
        Box::new(StudentPolicy::new("a", file.clone(), model, &layout(), &device))
    }

    #[test]
    fn network_evaluations_per_action_follow_the_strategy() {
        // 12 steps, 2 slots: the quadruped slot predicts every step (12); the wheeled slot
        // predicts every step with the ensemble (12) and every third step executing chunks (4).
        let mut te = policy(inference(InferenceStrategy::TemporalEnsemble));
        run(&mut te, 12);
        assert_eq!(te.network_evaluations(), 24);
        let mut ec = policy(inference(InferenceStrategy::ExecuteChunk));
        run(&mut ec, 12);
        assert_eq!(ec.network_evaluations(), 16);
    }
}
