//! The epoch trainer of a student: seeded shuffles, validation loss, `metrics.csv` appended
//! every epoch, `curves.png`, a checkpoint every epoch (model, optimiser, state; the pointer
//! `latest.json` replaced last), exact resume, and the final policy.
//!
//! A run's folder: `metrics.csv`, `curves.png`, `checkpoints/`, `policy/` (when finished) and
//! `resolved.ron`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::optim::{ModuleOptimizer, OptimizerRecord};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use xnav_core::config::experiment::PolicyTraining;
use xnav_core::config::method::{ChunkInference, ChunkLoss};
use xnav_core::fsutil::write_atomic;
use xnav_core::plot::{Panel, save_panels};
use xnav_core::rng::derive;
use xnav_core::task::demos::DemoSet;

use super::data::{ChunkSamples, Normalization, split_episodes};
use super::fit::{optimizer, step};
use super::navact::NavActShape;
use super::nets::{StudentModel, batch_tensors};
use super::policy::{Buildable, NetworkSpec, STUDENT_FORMAT, StudentFile, fresh, save_student, unloaded};
use crate::ppo::checkpoint::{io, write_checkpoint_folder};
use xnav_core::config::robot::RobotGroup;
use xnav_core::rng::Rng;

use crate::error::LearnError;

/// Everything a student run needs besides the data.
#[derive(Debug, Clone)]
pub struct StudentRun {
    /// The method's name (its folder under `results/policies/<profile>/`).
    pub method: String,
    /// The network and its settings.
    pub network: NetworkSpec,
    /// The sizes that fix its shape.
    pub shape: NavActShape,
    /// How its chunks are executed.
    pub inference: ChunkInference,
    /// How chunks are scored.
    pub loss: ChunkLoss,
    /// Epochs, batch, learning rate and weight decay.
    pub training: PolicyTraining,
    /// The seed of initialisation, shuffles and the validation split.
    pub seed: u64,
    /// The run's folder.
    pub out_dir: PathBuf,
    /// Continue from the latest checkpoint.
    pub resume: bool,
    /// The resolved configuration, written beside the results.
    pub resolved_ron: String,
    /// Stop, checkpointed, after this many epochs in this call.
    pub stop_after: Option<usize>,
    /// The burn device.
    pub device: Device,
    /// The teacher's policy folder, for a distilled student.
    pub teacher: Option<PathBuf>,
    /// A trained policy folder to start from, its weights and its normalisation (an on-policy
    /// round continues its student so), instead of fresh weights and a normalisation fitted to
    /// the data.
    pub warm_start: Option<PathBuf>,
}

/// One epoch's numbers, one row of `metrics.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochMetrics {
    /// The epoch (from 0).
    pub epoch: usize,
    /// Mean training loss over the epoch's batches.
    pub train_loss: f64,
    /// NaN without validation episodes.
    pub validation_loss: f64,
    /// The squared error of the action a policy would run next (the first of each predicted
    /// chunk) on the validation episodes, in standardised units: unlike the training loss (a
    /// chunk's mean, or a denoising error), comparable across methods. NaN without validation
    /// episodes, and in metrics written before it existed.
    pub validation_next_action_mse: f64,
    /// Adam's rate.
    pub learning_rate: f64,
    /// Samples trained on in the epoch.
    pub samples: usize,
    /// Training samples per second.
    pub samples_per_s: f64,
    /// Wall time of the epoch [s].
    pub wall_s: f64,
}

const METRICS_HEADER: &str =
    "epoch,train_loss,validation_loss,learning_rate,samples,samples_per_s,wall_s,validation_next_action_mse";

impl EpochMetrics {
    fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{:.1},{:.3},{}",
            self.epoch,
            self.train_loss,
            self.validation_loss,
            self.learning_rate,
            self.samples,
            self.samples_per_s,
            self.wall_s,
            self.validation_next_action_mse
        )
    }

    fn parse(line: &str) -> Option<Self> {
        let f: Vec<&str> = line.split(',').collect();
        Some(Self {
            epoch: f.first()?.parse().ok()?,
            train_loss: f.get(1)?.parse().ok()?,
            validation_loss: f.get(2)?.parse().ok()?,
            learning_rate: f.get(3)?.parse().ok()?,
            samples: f.get(4)?.parse().ok()?,
            samples_per_s: f.get(5)?.parse().ok()?,
            wall_s: f.get(6)?.parse().ok()?,
            validation_next_action_mse: f.get(7).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN),
        })
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct StudentState {
    epoch: usize,
    shape: NavActShape,
    normalization: Normalization,
    train_episodes: Vec<usize>,
    validation_episodes: Vec<usize>,
}

/// How a call ended.
#[derive(Debug)]
pub enum StudentOutcome {
    /// Trained: the policy written.
    Finished {
        /// The final policy's folder.
        policy_dir: PathBuf,
        /// Every epoch's numbers.
        metrics: Vec<EpochMetrics>,
        /// The policy network's parameters.
        parameters: usize,
        /// The final network's next-action error on each group's validation episodes.
        next_action_mse_by_group: Vec<(RobotGroup, f64)>,
    },
    /// `stop_after` was reached: `epoch` epochs are done and checkpointed.
    Paused {
        /// Epochs done.
        epoch: usize,
    },
}

/// Progress within an epoch.
#[derive(Debug, Clone, Copy)]
pub struct StudentProgress {
    /// The epoch (from 0).
    pub epoch: usize,
    /// Epochs in the run.
    pub epochs: usize,
    /// The batch within the epoch (from 0).
    pub batch: usize,
    /// Batches per epoch.
    pub batches: usize,
    /// The last batch's loss.
    pub last_loss: f64,
}

fn checkpoints(run: &StudentRun) -> PathBuf {
    run.out_dir.join("checkpoints")
}

fn write_checkpoint<M: StudentModel>(
    root: &Path,
    model: &M,
    optim: &ModuleOptimizer,
    state: &StudentState,
) -> Result<(), LearnError> {
    let folder = format!("epoch_{:06}", state.epoch);
    let pointer = serde_json::json!({ "folder": folder }).to_string();
    write_checkpoint_folder(root, &folder, "epoch_", &pointer, |dir| {
        let model_path = dir.join("model.bpk");
        model.clone().save_file(&model_path).map_err(|e| io(&model_path, e))?;
        let optim_path = dir.join("optimizer.bpk");
        optim.to_record().save(&optim_path).map_err(|e| io(&optim_path, e))?;
        let state_path = dir.join("state.json");
        write_atomic(&state_path, serde_json::to_string(state).expect("serializes").as_bytes())
            .map_err(|e| io(&state_path, e))
    })
    .map(|_| ())
}

fn latest_checkpoint(root: &Path) -> Result<Option<(PathBuf, StudentState)>, LearnError> {
    crate::ppo::checkpoint::newest_intact_checkpoint(root, "epoch_", |dir| {
        let state_path = dir.join("state.json");
        let text = std::fs::read_to_string(&state_path).map_err(|e| io(&state_path, e))?;
        let state: StudentState = serde_json::from_str(&text).map_err(|e| io(&state_path, e))?;
        Ok((dir.to_path_buf(), state))
    })
}

/// The rows of a run's `metrics.csv` (none if it does not exist yet).
pub fn read_student_metrics(path: &Path) -> Vec<EpochMetrics> {
    std::fs::read_to_string(path)
        .map(|t| t.lines().skip(1).filter_map(EpochMetrics::parse).collect())
        .unwrap_or_default()
}

fn write_metrics(path: &Path, metrics: &[EpochMetrics]) -> Result<(), LearnError> {
    let mut text = String::from(METRICS_HEADER);
    text.push('\n');
    for m in metrics {
        text.push_str(&m.csv());
        text.push('\n');
    }
    write_atomic(path, text.as_bytes()).map_err(|e| io(path, e))
}

fn draw_curves(path: &Path, method: &str, metrics: &[EpochMetrics]) -> Result<(), LearnError> {
    let series = |f: &dyn Fn(&EpochMetrics) -> f64| {
        metrics.iter().map(|m| (m.epoch as f64, f(m))).filter(|(_, y)| y.is_finite()).collect::<Vec<_>>()
    };
    let panels = vec![
        Panel {
            title: format!("{method} loss"),
            x_label: "epoch".into(),
            series: vec![series(&|m| m.train_loss), series(&|m| m.validation_loss)],
            names: vec!["training".into(), "validation".into()],
        },
        Panel::single("next-action MSE (validation)", "epoch", series(&|m| m.validation_next_action_mse)),
        Panel::single("samples per second", "epoch", series(&|m| m.samples_per_s)),
    ];
    save_panels(&panels, 2, path).map_err(|e| io(path, e))
}

/// The masked loss of a model without gradients over `samples`, in batches; what the method
/// samples is drawn from a fixed seed, so the number is comparable from epoch to epoch.
pub fn evaluate_loss<M: StudentModel>(
    model: &M,
    samples: &ChunkSamples,
    loss: ChunkLoss,
    batch_size: usize,
    device: &Device,
) -> f64 {
    let (mut total, mut weight) = (0.0, 0.0);
    let mut rng = Rng::new(0);
    let all: Vec<usize> = (0..samples.len()).collect();
    for which in all.chunks(batch_size) {
        let b = samples.batch(which);
        let valid: f64 = b.mask.iter().map(|&m| f64::from(m)).sum();
        total += f64::from(model.batch_loss(&b, loss, &mut rng, device).into_scalar::<f32>()) * valid;
        weight += valid;
    }
    if weight > 0.0 { total / weight } else { f64::NAN }
}

/// The masked squared error, in standardised units, of the first action of every predicted chunk
/// against the demonstrated action of that step: what a policy executes next (a first action, or
/// the newest term of a temporal ensemble). A sampling method's chunk is drawn from a fixed seed.
pub fn next_action_mse<M: StudentModel>(model: &M, samples: &ChunkSamples, batch_size: usize, device: &Device) -> f64 {
    let (mut total, mut weight) = (0.0f64, 0.0f64);
    let mut rng = Rng::new(0);
    let all: Vec<usize> = (0..samples.len()).collect();
    for which in all.chunks(batch_size) {
        let b = samples.batch(which);
        let [laser, history, prop, _, _] = batch_tensors(&b, device);
        let (chunks, _) = model.predict(laser, history, prop, &mut rng);
        let predicted: Vec<f32> = chunks.into_data().try_to_vec::<f32>().expect("f32 tensor");
        let actions = b.target.len() / (b.batch * b.chunk_length);
        let predicted_length = predicted.len() / (b.batch * actions);
        for row in 0..b.batch {
            let (p, t) = (row * predicted_length * actions, row * b.chunk_length * actions);
            for k in 0..actions {
                let m = f64::from(b.mask[t + k]);
                total += m * (f64::from(predicted[p + k]) - f64::from(b.target[t + k])).powi(2);
                weight += m;
            }
        }
    }
    if weight > 0.0 { total / weight } else { f64::NAN }
}

/// Trains (or continues training) a student on `set`.
pub fn train_student<M: Buildable>(
    set: &DemoSet,
    run: &StudentRun,
    progress: &mut dyn FnMut(StudentProgress),
) -> Result<StudentOutcome, LearnError> {
    if set.episodes.is_empty() {
        return Err(LearnError::Invalid(
            "the dataset holds no episodes: nothing to learn from (collect demonstrations first)".into(),
        ));
    }
    std::fs::create_dir_all(&run.out_dir).map_err(|e| io(&run.out_dir, e))?;
    let resolved = run.out_dir.join("resolved.ron");
    write_atomic(&resolved, run.resolved_ron.as_bytes()).map_err(|e| io(&resolved, e))?;
    let root = checkpoints(run);
    let device = run.device.clone().autodiff();
    let metrics_path = run.out_dir.join("metrics.csv");
    let fresh_optimizer = || optimizer(run.training.weight_decay);
    // A fresh training never reads the folder it clears: a clone holds `latest.json` without the
    // (ignored) checkpoint it names, and an earlier training's checkpoint is not this one's.
    let existing = if run.resume { latest_checkpoint(&root)? } else { None };
    let (mut model, mut optim, state, mut metrics) = match existing {
        Some((dir, state)) => {
            if state.shape != run.shape {
                return Err(LearnError::file(
                    &dir,
                    format!(
                        "the checkpoint's network differs from this experiment's: {}",
                        super::policy::shape_difference(&state.shape, &run.shape)
                    ),
                ));
            }
            let model =
                crate::device::load_module(unloaded::<M>(&run.network, &run.shape, &device)?, &dir.join("model.bpk"))?;
            let model = model.prepare_training(run.teacher.as_deref(), false, &device)?;
            let optim_path = dir.join("optimizer.bpk");
            let bytes = std::fs::read(&optim_path).map_err(|e| io(&optim_path, e))?;
            let record = OptimizerRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))
                .map_err(|e| io(&optim_path, e))?;
            let optim = fresh_optimizer().load_record(record);
            let metrics: Vec<EpochMetrics> =
                read_student_metrics(&metrics_path).into_iter().filter(|m| m.epoch <= state.epoch).collect();
            (model, optim, state, metrics)
        }
        None if run.resume => {
            return Err(LearnError::file(&root, "no checkpoint to resume from (train without --resume first)"));
        }
        None => {
            let (train, val) =
                split_episodes(set.episodes.len(), run.training.validation_fraction, derive(run.seed, &["split"]));
            let (model, normalization) = match &run.warm_start {
                Some(dir) => {
                    let file = super::policy::read_student_file(dir, Some(&run.shape))?;
                    let model = crate::device::load_module(
                        unloaded::<M>(&run.network, &run.shape, &device)?,
                        &dir.join("model.bpk"),
                    )?;
                    (model.prepare_training(run.teacher.as_deref(), false, &device)?, file.normalization)
                }
                None => (
                    fresh::<M>(&run.network, &run.shape, &device, derive(run.seed, &["init"]))?.prepare_training(
                        run.teacher.as_deref(),
                        true,
                        &device,
                    )?,
                    Normalization::fit(set, &train),
                ),
            };
            let state = StudentState {
                epoch: 0,
                shape: run.shape.clone(),
                normalization,
                train_episodes: train,
                validation_episodes: val,
            };
            if root.exists() {
                std::fs::remove_dir_all(&root).map_err(|e| io(&root, e))?;
            }
            (model, fresh_optimizer(), state, Vec::new())
        }
    };
    let train = ChunkSamples::new(
        set,
        &state.train_episodes,
        &state.normalization,
        run.shape.observation_steps,
        run.shape.chunk_length,
    );
    let val = ChunkSamples::new(
        set,
        &state.validation_episodes,
        &state.normalization,
        run.shape.observation_steps,
        run.shape.chunk_length,
    );
    let epochs = run.training.epochs;
    let batch_size = run.training.batch_size;
    let batches = train.len().div_ceil(batch_size);
    let mut epoch = state.epoch;
    let mut done_here = 0;
    while epoch < epochs {
        if run.stop_after.is_some_and(|n| done_here >= n) {
            return Ok(StudentOutcome::Paused { epoch });
        }
        let started = Instant::now();
        // Dropout draws from the device's stream: seeding it per epoch makes a resumed run draw
        // what an uninterrupted one would, and holding it for the epoch's batches keeps other
        // threads (another training, a test) from seeding or drawing in between; they wait for
        // the batches to end. Opening a policy draws nothing (`policy::unloaded`) and never waits.
        let stream = crate::device::hold_stream(&device, derive(run.seed, &["dropout", &epoch.to_string()]));
        let order = train.epoch_order(run.seed, epoch);
        let mut rng = Rng::new(derive(run.seed, &["sampling", &epoch.to_string()]));
        let (mut sum, mut count) = (0.0, 0.0);
        for (k, which) in order.chunks(batch_size).enumerate() {
            let batch = train.batch(which);
            let (m, loss) = step(model, &mut optim, &batch, run.loss, run.training.learning_rate, &mut rng, &device);
            model = m;
            sum += loss * which.len() as f64;
            count += which.len() as f64;
            progress(StudentProgress { epoch, epochs, batch: k + 1, batches, last_loss: loss });
        }
        drop(stream);
        let (validation_loss, validation_next_action_mse) = if val.is_empty() {
            (f64::NAN, f64::NAN)
        } else {
            let inference = model.valid();
            (
                evaluate_loss(&inference, &val, run.loss, batch_size, &run.device),
                next_action_mse(&inference, &val, batch_size, &run.device),
            )
        };
        epoch += 1;
        done_here += 1;
        let wall_s = started.elapsed().as_secs_f64();
        metrics.push(EpochMetrics {
            epoch,
            train_loss: sum / count.max(1.0),
            validation_loss,
            learning_rate: run.training.learning_rate,
            samples: train.len(),
            samples_per_s: train.len() as f64 / wall_s,
            wall_s,
            validation_next_action_mse,
        });
        write_metrics(&metrics_path, &metrics)?;
        draw_curves(&run.out_dir.join("curves.png"), &run.method, &metrics)?;
        write_checkpoint(&root, &model, &optim, &StudentState { epoch, ..state.clone() })?;
    }
    let policy_dir = run.out_dir.join("policy");
    let file = StudentFile {
        format: STUDENT_FORMAT.into(),
        model: run.network.clone(),
        shape: run.shape.clone(),
        normalization: state.normalization.clone(),
        inference: run.inference,
    };
    let inference_model = model.valid();
    save_student(&policy_dir, &file, &inference_model)?;
    let next_action_mse_by_group = RobotGroup::ALL
        .into_iter()
        .filter_map(|group| {
            let episodes: Vec<usize> =
                state.validation_episodes.iter().copied().filter(|&e| set.episodes[e].group == group).collect();
            let samples = ChunkSamples::new(
                set,
                &episodes,
                &state.normalization,
                run.shape.observation_steps,
                run.shape.chunk_length,
            );
            (!samples.is_empty()).then(|| (group, next_action_mse(&inference_model, &samples, batch_size, &run.device)))
        })
        .collect();
    Ok(StudentOutcome::Finished {
        policy_dir,
        metrics,
        parameters: inference_model.policy_parameters(),
        next_action_mse_by_group,
    })
}
