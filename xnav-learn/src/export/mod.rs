//! A trained policy written for use outside xnav: `model.safetensors` (PyTorch's names and
//! layouts), `model.onnx` (the normaliser inside, one output `actions`), `config.json` (what a
//! user must assemble and apply: the observation's slices, the action's meaning, the normaliser,
//! the window, the chunk strategy and the control period) and `sample.json` (64 recorded inputs
//! and xnav's own outputs for them, to check a runtime against).
//!
//! `expert`: the Stage-1 experts (an MLP on the privileged observation); `student`: Nav-ACT's
//! network (X-Nav, its variants and BCT); `record`: the sample inputs, recorded in the policy's
//! own environments; `onnx`, `safetensors` and `layers`: the formats and burn's layers in them.

pub mod expert;
pub mod layers;
pub mod onnx;
pub mod record;
pub mod safetensors;
pub mod student;

use std::path::{Path, PathBuf};

use xnav_core::fsutil::write_atomic;

use crate::error::LearnError;

/// The format of `config.json`.
pub const EXPORT_FORMAT: &str = "xnav-export-1";
/// Inputs in `sample.json`.
pub const SAMPLES: usize = 64;

/// One exported policy, ready to be written.
pub struct Exported {
    /// The parameters (and normaliser buffers) with PyTorch's names.
    pub tensors: Vec<(String, onnx::Tensor)>,
    /// The serialized ONNX model.
    pub onnx: Vec<u8>,
    /// `config.json`.
    pub config: serde_json::Value,
    /// `sample.json`.
    pub sample: serde_json::Value,
}

impl Exported {
    /// Writes the four files into `dir` (each written, then renamed); returns their paths.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, LearnError> {
        std::fs::create_dir_all(dir).map_err(|e| LearnError::file(dir, e))?;
        let metadata = [("format", "pt".to_string()), ("xnav_export", EXPORT_FORMAT.to_string())];
        let files: [(&str, Vec<u8>); 4] = [
            ("model.safetensors", safetensors::to_bytes(&self.tensors, &metadata)),
            ("model.onnx", self.onnx.clone()),
            ("config.json", serde_json::to_vec_pretty(&self.config).expect("serializes")),
            ("sample.json", serde_json::to_vec(&self.sample).expect("serializes")),
        ];
        let mut written = Vec::new();
        for (name, bytes) in files {
            let path = dir.join(name);
            write_atomic(&path, &bytes).map_err(|e| LearnError::file(&path, e))?;
            written.push(path);
        }
        Ok(written)
    }
}

/// A slice of a layout as `config.json` gives it.
fn slices_json(layout: &xnav_core::task::layout::Layout) -> serde_json::Value {
    layout.slices.iter().map(|s| serde_json::json!({ "name": s.name, "start": s.start, "len": s.len })).collect()
}
