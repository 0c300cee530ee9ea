//! `xnav-bench export POLICY_DIR --out DIR`: a committed expert or student written as
//! safetensors, ONNX, `config.json` and `sample.json` (`xnav_learn::export`). The policy's
//! experiment is read from the `resolved.ron` its training wrote beside it, so a policy folder
//! alone is enough.

use std::path::{Path, PathBuf};

use xnav_core::config::ResolvedExperiment;
use xnav_core::task::env::terms::unified_layout;
use xnav_learn::export::{Exported, SAMPLES, expert::export_expert, record, student::export_student};
use xnav_learn::ppo::checkpoint::ExpertPolicy;
use xnav_learn::student::consistency::CpNet;
use xnav_learn::student::diffusion::DpNet;
use xnav_learn::student::nets::BcNet;
use xnav_learn::student::policy::{NavActPolicy, StudentPolicy};

use crate::error::RunError;

/// What an export wrote.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ExportReport {
    /// The policy folder exported.
    pub policy: PathBuf,
    /// `expert` or the student's method.
    pub method: String,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// Recorded inputs in `sample.json`.
    pub samples: usize,
}

/// The experiment a policy was trained in: `resolved.ron` in its folder or the one above.
fn resolved_of(policy_dir: &Path) -> Result<ResolvedExperiment, RunError> {
    let candidates = [policy_dir.join("resolved.ron"), policy_dir.join("..").join("resolved.ron")];
    let path = candidates.iter().find(|p| p.is_file()).ok_or_else(|| {
        RunError::Usage(format!(
            "{}: no resolved.ron in the policy's folder or the one above it; export a policy that `run` or \
             `train` wrote",
            policy_dir.display()
        ))
    })?;
    crate::setup::read_resolved(path)
}

/// Exports the policy in `policy_dir` (or in its `policy/` folder, as training writes it) into
/// `out`.
pub fn export(policy_dir: &Path, out: &Path) -> Result<ExportReport, RunError> {
    let inner = policy_dir.join("policy");
    let policy_dir = if !policy_dir.join("policy.json").is_file() && inner.join("policy.json").is_file() {
        inner.as_path()
    } else {
        policy_dir
    };
    let policy_file = policy_dir.join("policy.json");
    let text =
        std::fs::read_to_string(&policy_file).map_err(|error| RunError::Io { path: policy_file.clone(), error })?;
    let format = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v.get("format").and_then(|f| f.as_str()).map(str::to_string))
        .unwrap_or_default();
    let resolved = resolved_of(policy_dir)?;
    let device = xnav_learn::device::device("flex")?;
    let (method, exported): (String, Exported) = if format.starts_with("xnav-expert-policy") {
        let policy = ExpertPolicy::load(policy_dir, &device)?;
        let samples = record::expert_observations(&resolved, policy.meta.group, SAMPLES)?;
        ("expert".into(), export_expert(&policy, &resolved.settings, &samples))
    } else if format.starts_with("xnav-student") {
        let file = xnav_learn::student::file::read_student_file(policy_dir, None)?;
        use xnav_learn::student::file::NetworkSpec;
        // A student's folder is results/policies/<profile>/<method>/policy.
        let named =
            if policy_dir.file_name().is_some_and(|n| n == "policy") { policy_dir.parent() } else { Some(policy_dir) };
        let method = named.and_then(Path::file_name).map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        let layout = unified_layout(&resolved.settings.unified);
        let steps = file.shape.observation_steps;
        let windows = record::unified_windows(&resolved, steps, SAMPLES)?;
        let exported = match file.model {
            NetworkSpec::Bc { .. } => {
                let policy = StudentPolicy::<BcNet>::load(&method, policy_dir, &layout, None, &device)?;
                export_student(&policy, &resolved.settings, &windows)?
            }
            NetworkSpec::Diffusion(_) => {
                let policy = StudentPolicy::<DpNet>::load(&method, policy_dir, &layout, None, &device)?;
                export_student(&policy, &resolved.settings, &windows)?
            }
            NetworkSpec::Consistency(_) => {
                let policy = StudentPolicy::<CpNet>::load(&method, policy_dir, &layout, None, &device)?;
                export_student(&policy, &resolved.settings, &windows)?
            }
            NetworkSpec::NavAct => export_student(
                &NavActPolicy::load(&method, policy_dir, &layout, None, &device)?,
                &resolved.settings,
                &windows,
            )?,
        };
        (method, exported)
    } else {
        return Err(RunError::Usage(format!(
            "{}: format {format:?} is neither an expert's (xnav-expert-policy-1) nor a student's (xnav-student-1)",
            policy_file.display()
        )));
    };
    let files = exported.write(out)?;
    Ok(ExportReport { policy: policy_dir.to_path_buf(), method, files, samples: SAMPLES })
}
