//! Checkpoints and the final policy artifact.
//!
//! A checkpoint is a folder `iteration_NNNNNN/` holding the networks (burnpack), the optimiser's
//! moments (burnpack) and `state.json`; `latest.json` names the newest complete one and is only
//! replaced (write, then rename) after the folder is complete, so an interruption at any moment
//! leaves the previous checkpoint usable.

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::optim::ModuleOptimizer;
use burn::optim::OptimizerRecord;
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use xnav_core::config::robot::RobotGroup;
use xnav_core::fsutil::write_atomic;

use super::model::ActorCritic;
use super::normalizer::Normalizer;

use crate::error::LearnError;

/// What fixes the shape of the networks and the meaning of their inputs and outputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyMeta {
    /// The expert's group.
    pub group: RobotGroup,
    /// Width of the (privileged) observation.
    pub observation_size: usize,
    /// Width of the robot's own action.
    pub action_size: usize,
    /// The actor's hidden layer widths.
    pub actor_hidden: Vec<usize>,
    /// The critic's hidden layer widths.
    pub critic_hidden: Vec<usize>,
    /// The actions are residuals on the scripted controller's (`experts.ppo.residual_to_controller`):
    /// the environments that run this policy add the controller's action, as they did in training.
    #[serde(default)]
    pub residual_to_controller: bool,
    /// The actions are velocity commands `[forward, yaw]` to the group's learned locomotion
    /// (`experts.groups[].learned_locomotion`): whatever runs this policy walks them with the
    /// locomotion policy it trained on.
    #[serde(default)]
    pub on_learned_locomotion: bool,
}

/// Sizes beyond any network here: a file that asks for more is damaged, not ambitious (the paper's
/// experts have 512-unit layers).
const MAX_LAYER_WIDTH: usize = 1 << 14;
const MAX_LAYERS: usize = 16;

impl PolicyMeta {
    /// Whether the sizes read from a file describe a network that can be built.
    pub fn check(&self) -> Result<(), LearnError> {
        let widths = [self.observation_size, self.action_size]
            .into_iter()
            .chain(self.actor_hidden.iter().copied())
            .chain(self.critic_hidden.iter().copied());
        if let Some(w) = widths.clone().find(|&w| w == 0 || w > MAX_LAYER_WIDTH) {
            return Err(LearnError::Invalid(format!("a layer of {w} units (each must be 1 to {MAX_LAYER_WIDTH})")));
        }
        if self.actor_hidden.len() > MAX_LAYERS || self.critic_hidden.len() > MAX_LAYERS {
            return Err(LearnError::Invalid(format!(
                "{} actor and {} critic hidden layers (at most {MAX_LAYERS})",
                self.actor_hidden.len(),
                self.critic_hidden.len()
            )));
        }
        Ok(())
    }
}

/// One training environment's place in the curriculum and in its episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvState {
    /// Its curriculum level.
    pub level: u32,
    /// Episodes it has started (the embodiment and subfield are drawn from this count).
    pub episode_count: u64,
    /// The episode in progress, replayed on resume. Absent in checkpoints written before
    /// episodes were replayed (they restarted every episode): such an environment starts anew.
    #[serde(default)]
    pub episode: Option<xnav_core::task::env::EpisodeProgress>,
}

/// Everything besides the weights that a resumed run needs to continue exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainerState {
    /// The networks' shape.
    pub meta: PolicyMeta,
    /// Iterations done.
    pub iteration: usize,
    /// Adam's rate at the checkpoint.
    pub learning_rate: f64,
    /// Environment steps so far.
    pub env_steps: u64,
    /// The observation statistics.
    pub normalizer: Normalizer,
    /// Every training environment's state.
    pub envs: Vec<EnvState>,
    /// The window of finished episodes the episode metrics are computed over, so a resumed
    /// run's `metrics.csv` continues exactly.
    #[serde(default)]
    pub recent_episodes: Vec<xnav_core::task::env::EpisodeReport>,
}

/// A checkpoint folder found on disk: where it is and what its state says.
pub struct Checkpoint {
    /// The checkpoint's folder.
    pub dir: PathBuf,
    /// Its trainer state.
    pub state: TrainerState,
}

#[derive(Serialize, Deserialize)]
struct Latest {
    folder: String,
    iteration: usize,
}

pub(crate) fn io(path: &Path, e: impl std::fmt::Display) -> LearnError {
    LearnError::file(path, e)
}

/// Writes a checkpoint folder `root/folder` with `contents`, then points `root/latest.json` at
/// it (`pointer`, replaced atomically), then removes the older folders named `prefix…`. An
/// interruption at any moment leaves the previous checkpoint complete and pointed at.
pub(crate) fn write_checkpoint_folder(
    root: &Path,
    folder: &str,
    prefix: &str,
    pointer: &str,
    contents: impl FnOnce(&Path) -> Result<(), LearnError>,
) -> Result<PathBuf, LearnError> {
    let dir = root.join(folder);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).map_err(|e| io(&dir, e))?;
    }
    std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
    contents(&dir)?;
    xnav_core::fsutil::write_folder_manifest(&dir).map_err(|e| io(&dir, e))?;
    let latest = root.join("latest.json");
    write_atomic(&latest, pointer.as_bytes()).map_err(|e| io(&latest, e))?;
    // The one before stays: a damaged newest checkpoint falls back to it.
    let older = checkpoint_folders(root, prefix)?;
    for name in older.iter().filter(|n| n.as_str() != folder).skip(1) {
        let _ = std::fs::remove_dir_all(root.join(name));
    }
    Ok(dir)
}

/// The names of the checkpoint folders `prefix…` under `root`, newest first (their numbers are
/// zero-padded).
fn checkpoint_folders(root: &Path, prefix: &str) -> Result<Vec<String>, LearnError> {
    let mut names: Vec<String> = std::fs::read_dir(root)
        .map_err(|e| io(root, e))?
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with(prefix))
        .collect();
    names.sort();
    names.reverse();
    Ok(names)
}

/// The folder `root/latest.json` names, if it names one (whether that folder is there or not).
pub fn pointed_checkpoint(root: &Path) -> Option<String> {
    std::fs::read_to_string(root.join("latest.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["folder"].as_str().map(str::to_string))
}

/// The newest checkpoint under `root` that is intact and that `open` accepts: the one
/// `latest.json` names, else the one before it. A checkpoint whose files differ from its
/// `files.json` is skipped, with a warning that names it.
pub(crate) fn newest_intact_checkpoint<T>(
    root: &Path,
    prefix: &str,
    open: impl Fn(&Path) -> Result<T, LearnError>,
) -> Result<Option<T>, LearnError> {
    let latest = root.join("latest.json");
    if !latest.exists() {
        return Ok(None);
    }
    let pointed = pointed_checkpoint(root);
    let mut candidates: Vec<String> = pointed.clone().into_iter().collect();
    candidates.extend(checkpoint_folders(root, prefix)?.into_iter().filter(|n| Some(n) != pointed.as_ref()));
    let mut damaged = Vec::new();
    for name in candidates {
        let dir = root.join(&name);
        match xnav_core::fsutil::check_folder_manifest(&dir).map_err(LearnError::from).and_then(|_| open(&dir)) {
            Ok(t) => {
                if !damaged.is_empty() {
                    eprintln!("warning: using checkpoint {} instead", dir.display());
                }
                return Ok(Some(t));
            }
            Err(why) => {
                eprintln!("warning: checkpoint {} is damaged ({why}); trying the one before", dir.display());
                damaged.push(why.to_string());
            }
        }
    }
    Err(LearnError::file(root, format!("no intact checkpoint ({})", damaged.join("; "))))
}

impl Checkpoint {
    /// Writes a checkpoint of iteration `iteration` under `root` and points `latest.json` at it.
    pub fn write(
        root: &Path,
        iteration: usize,
        model: &ActorCritic,
        optim: &ModuleOptimizer,
        state: TrainerState,
    ) -> Result<PathBuf, LearnError> {
        let folder = format!("iteration_{iteration:06}");
        let pointer = serde_json::to_string(&Latest { folder: folder.clone(), iteration }).expect("serializes");
        write_checkpoint_folder(root, &folder, "iteration_", &pointer, |dir| {
            let model_path = dir.join("model.bpk");
            model.clone().save_file(&model_path).map_err(|e| io(&model_path, e))?;
            let optim_path = dir.join("optimizer.bpk");
            optim.to_record().save(&optim_path).map_err(|e| io(&optim_path, e))?;
            let state_path = dir.join("state.json");
            write_atomic(&state_path, serde_json::to_string(&state).expect("serializes").as_bytes())
                .map_err(|e| io(&state_path, e))
        })
    }

    /// The newest complete checkpoint under `root`, if any.
    pub fn latest(root: &Path) -> Result<Option<Self>, LearnError> {
        newest_intact_checkpoint(root, "iteration_", |dir| {
            let state_path = dir.join("state.json");
            let text = std::fs::read_to_string(&state_path).map_err(|e| io(&state_path, e))?;
            let state: TrainerState = serde_json::from_str(&text).map_err(|e| io(&state_path, e))?;
            state
                .meta
                .check()
                .and_then(|_| state.normalizer.check(state.meta.observation_size))
                .map_err(|e| io(&state_path, e))?;
            Ok(Self { dir: dir.to_path_buf(), state })
        })
    }

    /// The checkpoint's weights, loaded into `fresh` (a network of the checkpoint's shape).
    pub fn load_model(&self, fresh: ActorCritic) -> Result<ActorCritic, LearnError> {
        let path = self.dir.join("model.bpk");
        crate::device::load_module(fresh, &path)
    }

    /// The checkpoint's optimiser state (Adam's moments), loaded into `fresh`.
    pub fn load_optimizer(&self, fresh: ModuleOptimizer) -> Result<ModuleOptimizer, LearnError> {
        let path = self.dir.join("optimizer.bpk");
        // Read into memory, not lazily from the file: the next checkpoint deletes this folder.
        let bytes = std::fs::read(&path).map_err(|e| io(&path, e))?;
        let record =
            OptimizerRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes)).map_err(|e| io(&path, e))?;
        Ok(fresh.load_record(record))
    }
}

/// The trained expert as demonstration collection and evaluation load it: the actor's mean
/// action (no exploration noise) on normalised privileged observations.
pub struct ExpertPolicy {
    /// The networks' shape and the group.
    pub meta: PolicyMeta,
    /// The observation statistics the policy normalises with.
    pub normalizer: Normalizer,
    model: ActorCritic,
    device: Device,
}

#[derive(Serialize, Deserialize)]
struct PolicyFile {
    format: String,
    meta: PolicyMeta,
    normalizer: Normalizer,
}

const POLICY_FORMAT: &str = "xnav-expert-policy-1";

impl ExpertPolicy {
    /// The policy of a trained `model` (its actor only is used), moved to `device`.
    pub fn new(meta: PolicyMeta, normalizer: Normalizer, model: &ActorCritic, device: &Device) -> Self {
        Self { meta, normalizer, model: model.valid(), device: device.clone() }
    }

    /// Writes `policy.json` and `model.bpk` into `dir` (each written, then renamed).
    pub fn save(&self, dir: &Path) -> Result<(), LearnError> {
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let tmp = dir.join("model.bpk.tmp");
        crate::device::with_stable_ids(self.model.clone()).save_file(&tmp).map_err(|e| io(&tmp, e))?;
        let model_path = dir.join("model.bpk");
        std::fs::rename(&tmp, &model_path).map_err(|e| io(&model_path, e))?;
        let file =
            PolicyFile { format: POLICY_FORMAT.into(), meta: self.meta.clone(), normalizer: self.normalizer.clone() };
        let path = dir.join("policy.json");
        write_atomic(&path, serde_json::to_string_pretty(&file).expect("serializes").as_bytes())
            .map_err(|e| io(&path, e))
    }

    /// Reads `policy.json` and `model.bpk` from `dir`, checking the format and the sizes.
    pub fn load(dir: &Path, device: &Device) -> Result<Self, LearnError> {
        let path = dir.join("policy.json");
        let text = std::fs::read_to_string(&path).map_err(|e| io(&path, e))?;
        let file: PolicyFile = serde_json::from_str(&text).map_err(|e| io(&path, e))?;
        if file.format != POLICY_FORMAT {
            return Err(LearnError::file(
                &path,
                format!("format {:?} is not an expert policy ({POLICY_FORMAT})", file.format),
            ));
        }
        let m = &file.meta;
        m.check().and_then(|_| file.normalizer.check(m.observation_size)).map_err(|e| io(&path, e))?;
        // Built outside `seeded`: every random layer initialises lazily and the file fills it
        // before any use, so nothing is drawn and a training that holds the stream is not
        // waited for.
        let fresh = ActorCritic::new(m.observation_size, m.action_size, &m.actor_hidden, &m.critic_hidden, 1.0, device);
        let model_path = dir.join("model.bpk");
        let model = crate::device::load_module(fresh, &model_path)?;
        Ok(Self { meta: file.meta, normalizer: file.normalizer, model, device: device.clone() })
    }

    /// Mean actions for a batch of raw observations (rows of `observation_size`).
    pub fn act(&self, observations: &[f32]) -> Vec<Vec<f64>> {
        self.act_f32(observations).iter().map(|a| a.iter().map(|x| f64::from(*x)).collect()).collect()
    }

    /// The actor: the network [`Self::act`] evaluates after normalising.
    pub fn actor(&self) -> &super::model::Mlp {
        &self.model.actor
    }

    /// [`Self::act`] in the network's own precision.
    pub fn act_f32(&self, observations: &[f32]) -> Vec<Vec<f32>> {
        let d = self.meta.observation_size;
        let n = observations.len() / d;
        let mut x = observations.to_vec();
        self.normalizer.apply(&mut x);
        let mean = self.model.actor.forward(Tensor::from_data(TensorData::new(x, [n, d]), &self.device));
        let mean = mean.into_data().try_to_vec::<f32>().expect("f32 tensor");
        mean.chunks(self.meta.action_size).map(<[f32]>::to_vec).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_saved_policy_acts_as_the_one_in_memory() {
        let device = Device::flex();
        let meta = PolicyMeta {
            group: RobotGroup::Wheeled,
            observation_size: 5,
            action_size: 2,
            actor_hidden: vec![8],
            critic_hidden: vec![8],
            residual_to_controller: false,
            on_learned_locomotion: false,
        };
        let model = crate::device::seeded(&device, 7, || ActorCritic::new(5, 2, &[8], &[8], 1.0, &device));
        let mut normalizer = Normalizer::new(5, true);
        normalizer.update(&(0..50).map(|i| (i % 7) as f32 * 0.3 - 1.0).collect::<Vec<_>>());
        let policy = ExpertPolicy::new(meta, normalizer, &model, &device);
        let dir = std::env::temp_dir().join(format!("xnav-policy-{}", std::process::id()));
        policy.save(&dir).unwrap();
        let loaded = ExpertPolicy::load(&dir, &device).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let x: Vec<f32> = (0..15).map(|i| (i as f32 * 0.37).sin() * 2.0).collect();
        assert_eq!(policy.act(&x), loaded.act(&x));
        assert_eq!(policy.normalizer, loaded.normalizer);
    }

    /// The Expert row's evaluations and the demonstrations load experts beside student
    /// trainings, which hold the device's random stream for a whole epoch: loading must not wait.
    #[test]
    fn an_expert_loads_while_a_training_holds_the_stream() {
        let device = Device::flex();
        let meta = PolicyMeta {
            group: RobotGroup::SmallQuad,
            observation_size: 4,
            action_size: 3,
            actor_hidden: vec![8],
            critic_hidden: vec![8],
            residual_to_controller: false,
            on_learned_locomotion: false,
        };
        let model = crate::device::seeded(&device, 5, || ActorCritic::new(4, 3, &[8], &[8], 1.0, &device));
        let policy = ExpertPolicy::new(meta, Normalizer::new(4, true), &model, &device);
        let dir = std::env::temp_dir().join(format!("xnav-policy-held-{}", std::process::id()));
        policy.save(&dir).unwrap();
        let held = crate::device::hold_stream(&device, 3);
        let (sent, loaded) = std::sync::mpsc::channel();
        let from = dir.clone();
        std::thread::spawn(move || {
            let _ = sent.send(
                ExpertPolicy::load(&from, &Device::flex())
                    .map(|p| p.act(&[0.5, -0.5, 0.25, 1.0]))
                    .map_err(|e| e.to_string()),
            );
        });
        let got = loaded.recv_timeout(std::time::Duration::from_secs(60));
        drop(held);
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(got, Ok(Ok(policy.act(&[0.5, -0.5, 0.25, 1.0]))));
    }
}
