//! A student (Nav-ACT: X-Nav, its variants, BCT; and BC): `obs` is the window of the last L_o raw
//! unified observations, oldest first; inside the graph each is standardised, split into the
//! encoders' inputs, and the predicted chunk is de-standardised into `actions` [B, L_a, 14].
//! The chunk strategy (temporal ensemble, first action, execute chunk) keeps state between
//! steps, so it runs outside the graph: `config.json` gives it and `python/xnav_policy.py`
//! implements it.

use serde_json::json;

use xnav_core::config::experiment::Settings;
use xnav_core::config::robot::RobotKind;
use xnav_core::task::env::terms::unified_layout;
use xnav_core::task::layout::{action_mask, unified_action_layout};

use super::onnx::{Attribute, Dim, Graph, Tensor};
use super::{EXPORT_FORMAT, Exported, slices_json};
use crate::error::LearnError;
use crate::student::consistency::CpNet;
use crate::student::data::InputSlices;
use crate::student::diffusion::DpNet;
use crate::student::file::{NetworkSpec, StudentFile};
use crate::student::nets::StudentModel;
use crate::student::policy::StudentPolicy;
use burn::prelude::Tensor as BurnTensor;
use xnav_core::rng::Rng;

/// A student network that can be written out: its parameters with PyTorch's names, and its
/// forward pass as ONNX nodes on the standardised encoder inputs [B, L_o, ·] → chunks [B, L_a, 14].
pub trait ExportableStudent: StudentModel {
    /// The parameters with PyTorch's names and layouts (`python/xnav_policy.py` loads them).
    fn named_tensors(&self) -> Vec<(String, Tensor)>;
    /// The forward pass as ONNX nodes; returns the standardised chunks' name. `noise` is the
    /// standard-normal input of a sampling network ([`Self::sampling`]).
    fn to_onnx(&self, g: &mut Graph, inputs: [&str; 3], steps: usize, noise: Option<&str>) -> String;
    /// `config.json`'s `network`: its type and what the loader builds it from.
    fn network_config(&self, file: &StudentFile) -> serde_json::Value;
    /// A sampling network's account of its sampler (it then takes a `noise` input); `None` for a
    /// deterministic one.
    fn sampling(&self) -> Option<serde_json::Value> {
        None
    }
    /// The standardised chunks from standard-normal `noise` [B, L_a, actions]; a deterministic
    /// network ignores it.
    fn predict_from_noise(
        &self,
        laser: BurnTensor<3>,
        history: BurnTensor<3>,
        prop: BurnTensor<3>,
        noise: &[f32],
    ) -> BurnTensor<3> {
        let _ = noise;
        self.predict(laser, history, prop, &mut Rng::new(0)).0
    }
}

impl ExportableStudent for crate::student::navact::NavAct {
    fn named_tensors(&self) -> Vec<(String, Tensor)> {
        crate::student::navact::NavAct::named_tensors(self)
    }
    fn to_onnx(&self, g: &mut Graph, inputs: [&str; 3], steps: usize, _noise: Option<&str>) -> String {
        crate::student::navact::NavAct::to_onnx(self, g, inputs, steps)
    }
    fn network_config(&self, file: &StudentFile) -> serde_json::Value {
        json!({ "type": "navact", "shape": file.shape })
    }
}

impl ExportableStudent for crate::student::nets::BcNet {
    fn named_tensors(&self) -> Vec<(String, Tensor)> {
        crate::student::nets::BcNet::named_tensors(self)
    }
    fn to_onnx(&self, g: &mut Graph, inputs: [&str; 3], steps: usize, _noise: Option<&str>) -> String {
        crate::student::nets::BcNet::to_onnx(self, g, inputs, steps)
    }
    fn network_config(&self, file: &StudentFile) -> serde_json::Value {
        let hidden = match &file.model {
            NetworkSpec::Bc { hidden } => hidden.clone(),
            _ => Vec::new(),
        };
        json!({ "type": "bc", "shape": file.shape, "hidden": hidden, "activation": "relu" })
    }
}

impl ExportableStudent for DpNet {
    fn named_tensors(&self) -> Vec<(String, Tensor)> {
        self.named_tensors_under("")
    }
    fn to_onnx(&self, g: &mut Graph, inputs: [&str; 3], steps: usize, noise: Option<&str>) -> String {
        DpNet::to_onnx(self, g, inputs, steps, noise.expect("a sampling network has a noise input"))
    }
    fn network_config(&self, file: &StudentFile) -> serde_json::Value {
        json!({ "type": "diffusion", "shape": file.shape })
    }
    fn sampling(&self) -> Option<serde_json::Value> {
        Some(self.sampling_config())
    }
    fn predict_from_noise(
        &self,
        laser: BurnTensor<3>,
        history: BurnTensor<3>,
        prop: BurnTensor<3>,
        noise: &[f32],
    ) -> BurnTensor<3> {
        DpNet::predict_from_noise(self, laser, history, prop, noise)
    }
}

impl ExportableStudent for CpNet {
    fn named_tensors(&self) -> Vec<(String, Tensor)> {
        CpNet::named_tensors(self)
    }
    fn to_onnx(&self, g: &mut Graph, inputs: [&str; 3], steps: usize, noise: Option<&str>) -> String {
        CpNet::to_onnx(self, g, inputs, steps, noise.expect("a sampling network has a noise input"))
    }
    fn network_config(&self, file: &StudentFile) -> serde_json::Value {
        json!({ "type": "consistency", "shape": file.shape })
    }
    fn sampling(&self) -> Option<serde_json::Value> {
        Some(self.sampling_config())
    }
    fn predict_from_noise(
        &self,
        laser: BurnTensor<3>,
        history: BurnTensor<3>,
        prop: BurnTensor<3>,
        noise: &[f32],
    ) -> BurnTensor<3> {
        CpNet::predict_from_noise(self, laser, history, prop, noise)
    }
}

/// The student `policy` of an experiment with `settings`, with `windows` (each L_o raw unified
/// observations, oldest first) and its chunks for them.
pub fn export_student<M: ExportableStudent>(
    policy: &StudentPolicy<M>,
    settings: &Settings,
    windows: &[Vec<Vec<f32>>],
) -> Result<Exported, LearnError> {
    let file = &policy.file;
    let shape = &file.shape;
    let layout = unified_layout(&settings.unified);
    let (lo, la, width, actions) = (shape.observation_steps, shape.chunk_length, layout.size(), shape.actions);
    let slices = InputSlices::of(&layout);
    let norm = &file.normalization;
    let mut g = Graph::default();
    let obs = g.input("obs", &[Dim::Named("batch"), Dim::Fixed(lo), Dim::Fixed(width)]);
    let mean = g.constant("observation_mean", &[width], &norm.observation.mean);
    let std = g.constant("observation_std", &[width], &norm.observation.std);
    let centred = g.op("Sub", &[&obs, &mean], &[]);
    let standard = g.op("Div", &[&centred, &std], &[]);
    let slice = |g: &mut Graph, (start, len): (usize, usize)| {
        let (s, e, axis) =
            (g.ints("start", &[start as i64]), g.ints("end", &[(start + len) as i64]), g.ints("axis", &[2]));
        g.op("Slice", &[&standard, &s, &e, &axis], &[])
    };
    let laser = slice(&mut g, slices.laser);
    let history = slice(&mut g, slices.history);
    // The proprioception encoder's input: proprioception, the gait clock if any, then the goal
    // (`student::data::push_inputs`).
    let mut parts = vec![slice(&mut g, slices.proprioception)];
    if let Some(clock) = slices.gait_clock {
        parts.push(slice(&mut g, clock));
    }
    parts.push(slice(&mut g, slices.goal));
    let refs: Vec<&str> = parts.iter().map(String::as_str).collect();
    let proprioception_goal = g.op("Concat", &refs, &[Attribute::Int("axis", 2)]);
    let sampling = policy.model().sampling();
    let noise_input =
        sampling.as_ref().map(|_| g.input("noise", &[Dim::Named("batch"), Dim::Fixed(la), Dim::Fixed(actions)]));
    let chunk = policy.model().to_onnx(&mut g, [&laser, &history, &proprioception_goal], lo, noise_input.as_deref());
    let action_std = g.constant("action_std", &[actions], &norm.action.std);
    let action_mean = g.constant("action_mean", &[actions], &norm.action.mean);
    let scaled = g.op("Mul", &[&chunk, &action_std], &[]);
    let out = g.op("Add", &[&scaled, &action_mean], &[]);
    g.output(&out, "actions", &[Dim::Named("batch"), Dim::Fixed(la), Dim::Fixed(actions)]);

    let mut tensors = policy.model().named_tensors();
    for (name, values) in [
        ("observation_mean", &norm.observation.mean),
        ("observation_std", &norm.observation.std),
        ("action_mean", &norm.action.mean),
        ("action_std", &norm.action.std),
    ] {
        tensors.push((name.into(), Tensor { shape: vec![values.len()], data: values.clone() }));
    }
    let mask = |kind| action_mask(kind).into_iter().map(u8::from).collect::<Vec<u8>>();
    let mut inputs = json!({ "obs": {
        "shape": ["batch", lo, width],
        "meaning": "the last observation_steps raw unified observations, oldest first; an episode's first window is \
                    its first observation repeated",
    } });
    if sampling.is_some() {
        inputs["noise"] = json!({
            "shape": ["batch", la, actions],
            "meaning": "standard-normal draws, fresh at every prediction: the sampler starts from sigma_max * noise",
        });
    }
    let module = match policy.model().network_config(file)["type"].as_str() {
        Some("bc") => "Bc",
        Some("diffusion") => "DiffusionPolicy",
        Some("consistency") => "ConsistencyPolicy",
        _ => "NavAct",
    };
    let config = json!({
        "format": EXPORT_FORMAT,
        "method": policy.method,
        "network": policy.model().network_config(file),
        "inputs": inputs,
        "outputs": { "actions": {
            "shape": ["batch", la, actions],
            "meaning": "the predicted chunk of unified actions for this step and the next chunk_length - 1",
        } },
        "observation": {
            "slices": slices_json(&layout),
            "encoder_inputs": {
                "laser": "laser",
                "history": "history",
                "proprioception": if slices.gait_clock.is_some() {
                    json!(["proprioception", "gait_clock", "goal"])
                } else {
                    json!(["proprioception", "goal"])
                },
            },
            "laser": settings.unified.laser,
            "history_steps": settings.unified.history_steps,
        },
        "normalizer": {
            "inside_onnx": true,
            "observation": { "formula": "(obs - mean) / \
                std", "mean": norm.observation.mean, "std": norm.observation.std },
            "action": { "formula": "network_output * std + mean", "mean": norm.action.mean, "std": norm.action.std },
        },
        "action": {
            "slices": slices_json(&unified_action_layout()),
            "mask": { "wheeled": mask(RobotKind::Wheeled), "quadruped": mask(RobotKind::Quadruped) },
            "to_command": {
                "wheeled": "slice `wheeled`: [forward velocity m/s, yaw rate rad/s], velocity targets clamped to the \
                    robot's limits",
                "quadruped": "slice `quadruped`: 12 joint offsets a; targets q* = q_standing + action_scale · a in \
                              the robot file's joint order (FL, FR, RL, RR; hip, thigh, calf), held by its PD gains",
            },
            "actions_on_gait_prior": settings.unified.actions_on_gait_prior,
        },
        "window": lo,
        "chunk_length": la,
        "inference": {
            "wheeled": file.inference.wheeled,
            "quadruped": file.inference.quadruped,
            "temporal_ensemble_k": file.inference.temporal_ensemble_k,
            "executed_steps": file.inference.executed_steps,
            "strategies": {
                "FirstAction": "predict every step and apply the chunk's first action",
                "ExecuteChunk": "predict when no action is pending, then apply the chunk's first executed_steps \
                    actions",
                "TemporalEnsemble": "predict every step; apply the weighted mean of every live chunk's action for this \
                                     step, weights exp(-k i) normalised, i = 0 for the oldest chunk (eq. 12)",
            },
        },
        "sampling": sampling,
        "control_period_s": settings.simulation.control_dt(),
        "pytorch": { "module": module, "file": "python/xnav_policy.py" },
    });
    // A sampler's recorded noise: one fixed stream, so the sample is the same at every export.
    let mut rng = Rng::new(xnav_core::rng::derive(0, &["export", "noise"]));
    let noise: Vec<f32> = (0..windows.len() * la * actions).map(|_| rng.normal() as f32).collect();
    let outputs = policy.predict_chunks_with(windows, &mut |model, laser, history, prop| {
        model.predict_from_noise(laser, history, prop, &noise)
    });
    let sample = if sampling.is_some() {
        let per_window: Vec<Vec<&[f32]>> = noise.chunks(la * actions).map(|c| c.chunks(actions).collect()).collect();
        json!({ "inputs": { "obs": windows, "noise": per_window }, "actions": outputs })
    } else {
        json!({ "inputs": { "obs": windows }, "actions": outputs })
    };
    Ok(Exported { tensors, onnx: g.to_model(&format!("xnav_{}", policy.method), "xnav student"), config, sample })
}
