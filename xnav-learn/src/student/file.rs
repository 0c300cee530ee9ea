//! A student's policy file: which network it is (`NetworkSpec`, with each kind's settings), its
//! shape, standardisation and inference, read and checked; and how a network of each kind is
//! built from that description, the consistency student's teacher included.

use std::path::Path;

use burn::prelude::*;
use serde::{Deserialize, Serialize};

use xnav_core::config::method::{ChunkInference, CtmConfig};

use super::data::Normalization;
use super::diffusion::{DiffusionSettings, DpNet};
use super::navact::{NavAct, NavActShape};
use super::nets::{BcNet, StudentModel};
use crate::error::LearnError;
use crate::ppo::checkpoint::io;

/// Which network a student is, with what its kind needs beyond the shared shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum NetworkSpec {
    /// Nav-ACT, and BCT (the same network with one query).
    NavAct,
    /// BC: the MLP head's hidden widths.
    Bc {
        /// The head's hidden layer widths.
        hidden: Vec<usize>,
    },
    /// Diffusion Policy: its EDM schedule and sampler.
    Diffusion(DiffusionSettings),
    /// Consistency Policy: its teacher's diffusion settings, CTM training and jumps.
    Consistency(ConsistencySettings),
}

impl NetworkSpec {
    /// The network's name, as policy files and errors write it.
    pub fn kind(&self) -> &'static str {
        match self {
            NetworkSpec::NavAct => "NavAct",
            NetworkSpec::Bc { .. } => "Bc",
            NetworkSpec::Diffusion(_) => "DiffusionPolicy",
            NetworkSpec::Consistency(_) => "ConsistencyPolicy",
        }
    }
}

/// What the policy file of a student says about its network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudentFile {
    /// [`STUDENT_FORMAT`].
    pub format: String,
    /// The network and its settings.
    pub model: NetworkSpec,
    /// The sizes that fix its shape.
    pub shape: NavActShape,
    /// The standardisation it was trained with.
    pub normalization: Normalization,
    /// How its chunks are executed.
    pub inference: ChunkInference,
}

/// The `format` of a student's `policy.json`; another is refused.
pub const STUDENT_FORMAT: &str = "xnav-student-1";

/// What a consistency student needs beyond the shared shape: its teacher's diffusion settings
/// (the student's network is the teacher's), the CTM training settings and the jumps at
/// inference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConsistencySettings {
    /// The teacher's settings: the student starts from the teacher's network.
    pub teacher: DiffusionSettings,
    /// Consistency trajectory model training.
    pub ctm: CtmConfig,
    /// Jumps per chunk at inference (1: one step).
    pub inference_steps: usize,
}

/// A network that can be built from its policy file's description.
pub trait Buildable: StudentModel {
    /// The network's name, as [`NetworkSpec::kind`] gives it.
    const KIND: &'static str;
    /// Whether `spec` describes a network of this kind.
    fn describes(spec: &NetworkSpec) -> bool;
    /// A fresh network; `spec` describes this kind.
    fn build(spec: &NetworkSpec, shape: &NavActShape, device: &Device) -> Self;
    /// The network's structure for a saved file to fill, with nothing drawn; `spec` describes
    /// this kind.
    fn unloaded(spec: &NetworkSpec, shape: &NavActShape, device: &Device) -> Self;
    /// Ready to take training steps without a trained teacher, for timing only (a distilled
    /// student gets an untrained one of its teacher's size).
    fn with_stand_in_teacher(self, _shape: &NavActShape, _device: &Device) -> Self {
        self
    }
}

/// A fresh network of kind `M` with parameters drawn from `seed`, or why `spec` is not one.
pub fn fresh<M: Buildable>(
    spec: &NetworkSpec,
    shape: &NavActShape,
    device: &Device,
    seed: u64,
) -> Result<M, LearnError> {
    of_kind::<M>(spec)?;
    Ok(crate::device::seeded(device, seed, || M::build(spec, shape, device)))
}

/// A network of kind `M` to load a saved file into ([`crate::device::load_module`]), or why
/// `spec` is not one. It draws nothing from the device's random stream, so it neither waits
/// for a training that holds the stream (a whole epoch) nor changes what that training draws.
pub fn unloaded<M: Buildable>(spec: &NetworkSpec, shape: &NavActShape, device: &Device) -> Result<M, LearnError> {
    of_kind::<M>(spec)?;
    Ok(M::unloaded(spec, shape, device))
}

fn of_kind<M: Buildable>(spec: &NetworkSpec) -> Result<(), LearnError> {
    if M::describes(spec) {
        Ok(())
    } else {
        Err(LearnError::Invalid(format!("the network is {}, not {}", spec.kind(), M::KIND)))
    }
}

impl Buildable for NavAct {
    const KIND: &'static str = "NavAct";
    fn describes(spec: &NetworkSpec) -> bool {
        matches!(spec, NetworkSpec::NavAct)
    }
    fn build(_: &NetworkSpec, shape: &NavActShape, device: &Device) -> Self {
        NavAct::new(shape, device)
    }
    fn unloaded(_: &NetworkSpec, shape: &NavActShape, device: &Device) -> Self {
        NavAct::unloaded(shape, device)
    }
}

impl Buildable for BcNet {
    const KIND: &'static str = "Bc";
    fn describes(spec: &NetworkSpec) -> bool {
        matches!(spec, NetworkSpec::Bc { .. })
    }
    fn build(spec: &NetworkSpec, shape: &NavActShape, device: &Device) -> Self {
        let NetworkSpec::Bc { hidden } = spec else { unreachable!("checked by describes") };
        BcNet::new(shape, hidden, device)
    }
    fn unloaded(spec: &NetworkSpec, shape: &NavActShape, device: &Device) -> Self {
        // Every parameter of BC's layers is initialised lazily: building it draws nothing.
        Self::build(spec, shape, device)
    }
}

impl Buildable for DpNet {
    const KIND: &'static str = "DiffusionPolicy";
    fn describes(spec: &NetworkSpec) -> bool {
        matches!(spec, NetworkSpec::Diffusion(_))
    }
    fn build(spec: &NetworkSpec, shape: &NavActShape, device: &Device) -> Self {
        let NetworkSpec::Diffusion(settings) = spec else { unreachable!("checked by describes") };
        DpNet::new(shape, settings, device)
    }
    fn unloaded(spec: &NetworkSpec, shape: &NavActShape, device: &Device) -> Self {
        let NetworkSpec::Diffusion(settings) = spec else { unreachable!("checked by describes") };
        DpNet::unloaded(shape, settings, device)
    }
}

/// A consistency student's Diffusion Policy teacher from its policy folder: it must be a
/// diffusion policy of the student's shape and diffusion settings.
pub fn load_teacher(
    dir: &Path,
    settings: &DiffusionSettings,
    shape: &NavActShape,
    device: &Device,
) -> Result<DpNet, LearnError> {
    let file = read_student_file(dir, Some(shape)).map_err(|e| LearnError::Checkpoint(format!("the teacher: {e}")))?;
    let path = dir.join("policy.json");
    match &file.model {
        NetworkSpec::Diffusion(have) if have == settings => {}
        NetworkSpec::Diffusion(have) => {
            return Err(LearnError::file(
                &path,
                format!("the teacher's diffusion settings {have:?} differ from the student's {settings:?}"),
            ));
        }
        other => {
            return Err(LearnError::file(
                &path,
                format!("the teacher is a {} network, not a DiffusionPolicy", other.kind()),
            ));
        }
    }
    let model = unloaded::<DpNet>(&file.model, shape, device)?;
    crate::device::load_module(model, &dir.join("model.bpk"))
}

/// Reads and checks `policy.json`.
pub fn read_student_file(dir: &Path, expected: Option<&NavActShape>) -> Result<StudentFile, LearnError> {
    let path = dir.join("policy.json");
    let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| io(&path, e))?;
    let format = value.get("format").and_then(|f| f.as_str()).unwrap_or("");
    if format != STUDENT_FORMAT {
        return Err(LearnError::file(
            &path,
            format!(
                "format {format:?} is not a student policy ({STUDENT_FORMAT}); is this another stage's checkpoint?"
            ),
        ));
    }
    let file: StudentFile = serde_json::from_value(value).map_err(|e| io(&path, e))?;
    file.shape.check().map_err(|e| io(&path, e))?;
    if let NetworkSpec::Bc { hidden } = &file.model
        && (hidden.len() > 16 || hidden.iter().any(|&h| h == 0 || h > 1 << 16))
    {
        return Err(io(&path, format!("a BC head of {hidden:?} (at most 16 layers of 1 to 65536 units)")));
    }
    let s = &file.shape;
    let observation = s.laser + s.history + s.proprioception + s.goal;
    file.normalization
        .observation
        .check("observation", observation)
        .and_then(|_| file.normalization.action.check("action", s.actions))
        .map_err(|e| io(&path, e))?;
    if let Some(want) = expected
        && &file.shape != want
    {
        return Err(LearnError::file(
            &path,
            format!("the checkpoint's network differs from this experiment's: {}", shape_difference(&file.shape, want)),
        ));
    }
    Ok(file)
}

/// The fields two shapes disagree on, as `field: checkpoint vs experiment`.
pub fn shape_difference(have: &NavActShape, want: &NavActShape) -> String {
    let (a, b) = (serde_json::to_value(have).expect("serializes"), serde_json::to_value(want).expect("serializes"));
    let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else { return String::new() };
    a.iter()
        .filter(|(k, v)| b.get(*k) != Some(v))
        .map(|(k, v)| format!("{k}: {v} in the checkpoint, {} here", b[k]))
        .collect::<Vec<_>>()
        .join("; ")
}
