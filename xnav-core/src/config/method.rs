//! Method files (`experiments/methods/*.ron`): the student policies of Stage 2 and their
//! variants. The encoders, transformer size and training budget are shared by all methods and
//! live in the pipeline's `distillation` section, so methods differ only in what makes them
//! different.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::validate::{Validate, Validator};

/// The top level of a method file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum MethodFile {
    /// Behaviour cloning.
    Bc(Bc),
    /// BC Transformer.
    Bct(Bct),
    /// Diffusion Policy.
    DiffusionPolicy(DiffusionPolicy),
    /// Consistency Policy.
    ConsistencyPolicy(ConsistencyPolicy),
    /// Nav-ACT (X-Nav's student).
    NavAct(NavAct),
    /// A reference row: the privileged shortest-path controller.
    Planner(PlannerRow),
    /// A reference row: the robot group's Stage-1 expert on privileged observations.
    Expert(Reference),
    /// Another method with some fields changed.
    Variant(MethodVariant),
}

/// A method after variants are resolved: one of the five kinds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Method {
    /// Behaviour cloning.
    Bc(Bc),
    /// BC Transformer.
    Bct(Bct),
    /// Diffusion Policy.
    DiffusionPolicy(DiffusionPolicy),
    /// Consistency Policy.
    ConsistencyPolicy(ConsistencyPolicy),
    /// Nav-ACT (X-Nav's student).
    NavAct(NavAct),
    /// The privileged shortest-path controller (a reference row).
    Planner(PlannerRow),
    /// The group's Stage-1 expert (a reference row).
    Expert(Reference),
}

/// A reference row of a table (`Planner`, `Expert`): nothing is trained for it, it is shown
/// below a rule and kept out of rankings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Name in tables.
    pub display_name: String,
}

/// The Planner reference row: the privileged controller on the map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerRow {
    /// Name in tables.
    pub display_name: String,
    /// How a wheeled robot tracks its shortest path (`crate::task::pursuit`). Absent: the
    /// wheeled experts' own privileged controller (their group's `path_tracker`, else the corner
    /// chaser). Quadrupeds steer their gait prior either way.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path_tracker: Option<super::experiment::PathTracker>,
    /// Quadrupeds of these groups walk on their group's learned locomotion policy
    /// (`xnav-bench train locomotion`), which the path tracker commands; the others steer the
    /// gait prior. Absent: every quadruped steers its gait prior.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learned_locomotion: Option<LearnedLocomotion>,
}

/// The Planner row on learned locomotion (Isaac Lab's hierarchical navigation): regulated pure
/// pursuit (the row's `path_tracker`) turns the path into a velocity command within these
/// limits, and the group's locomotion policy turns the command into 12 joint targets. The trials
/// run on the locomotion section's `simulation`, the physics the policy learned on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedLocomotion {
    /// The quadruped groups that walk on their locomotion policy.
    pub groups: Vec<crate::config::robot::RobotGroup>,
    /// The fastest forward command [m/s]; within the locomotion's command range.
    pub speed: f64,
    /// The fastest yaw-rate command [rad/s].
    pub yaw_rate: f64,
    /// How fast the forward command may change [m/s²].
    pub linear_acceleration: f64,
    /// How fast the yaw-rate command may change [rad/s²].
    pub angular_acceleration: f64,
}

impl LearnedLocomotion {
    /// The commands it gives, as an expert on learned locomotion declares them.
    pub fn commands(&self) -> super::experiment::LocomotionCommands {
        super::experiment::LocomotionCommands {
            speed: self.speed,
            yaw_rate: self.yaw_rate,
            linear_acceleration: self.linear_acceleration,
            angular_acceleration: self.angular_acceleration,
        }
    }

    /// The limits the path tracker plans its commands within.
    pub fn limits(&self) -> crate::config::robot::VelocityLimits {
        self.commands().limits()
    }
}

impl Method {
    /// The kinds' names as RON writes them.
    pub const KINDS: [&'static str; 7] =
        ["Bc", "Bct", "DiffusionPolicy", "ConsistencyPolicy", "NavAct", "Planner", "Expert"];

    /// A reference row (Planner, Expert), not a student: nothing to train, out of rankings.
    pub fn is_reference(&self) -> bool {
        matches!(self, Method::Planner(_) | Method::Expert(_))
    }

    /// Name in tables.
    pub fn display_name(&self) -> &str {
        match self {
            Method::Bc(m) => &m.display_name,
            Method::Bct(m) => &m.display_name,
            Method::DiffusionPolicy(m) => &m.display_name,
            Method::ConsistencyPolicy(m) => &m.display_name,
            Method::NavAct(m) => &m.display_name,
            Method::Planner(m) => &m.display_name,
            Method::Expert(m) => &m.display_name,
        }
    }

    /// The kind's name as RON writes it.
    pub fn variant_name(&self) -> &'static str {
        match self {
            Method::Bc(_) => "Bc",
            Method::Bct(_) => "Bct",
            Method::DiffusionPolicy(_) => "DiffusionPolicy",
            Method::ConsistencyPolicy(_) => "ConsistencyPolicy",
            Method::NavAct(_) => "NavAct",
            Method::Planner(_) => "Planner",
            Method::Expert(_) => "Expert",
        }
    }

    /// How a chunking policy turns predicted chunks into actions; `None` for single-action
    /// methods and reference rows.
    pub fn inference(&self) -> Option<&ChunkInference> {
        match self {
            Method::DiffusionPolicy(m) => Some(&m.inference),
            Method::ConsistencyPolicy(m) => Some(&m.inference),
            Method::NavAct(m) => Some(&m.inference),
            _ => None,
        }
    }

    /// The method this one needs trained first (CP's teacher).
    pub fn teacher(&self) -> Option<&str> {
        match self {
            Method::ConsistencyPolicy(m) => Some(&m.teacher),
            _ => None,
        }
    }

    /// Actions predicted per forward pass.
    pub fn chunk_length(&self) -> usize {
        match self {
            Method::Bc(_) | Method::Bct(_) | Method::Planner(_) | Method::Expert(_) => 1,
            Method::DiffusionPolicy(m) => m.chunk_length,
            Method::ConsistencyPolicy(m) => m.chunk_length,
            Method::NavAct(m) => m.chunk_length,
        }
    }
}

impl MethodFile {
    /// The file as a resolved method, `None` for a variant.
    pub fn into_method(self) -> Result<Method, MethodVariant> {
        Ok(match self {
            MethodFile::Bc(m) => Method::Bc(m),
            MethodFile::Bct(m) => Method::Bct(m),
            MethodFile::DiffusionPolicy(m) => Method::DiffusionPolicy(m),
            MethodFile::ConsistencyPolicy(m) => Method::ConsistencyPolicy(m),
            MethodFile::NavAct(m) => Method::NavAct(m),
            MethodFile::Planner(m) => Method::Planner(m),
            MethodFile::Expert(m) => Method::Expert(m),
            MethodFile::Variant(v) => return Err(v),
        })
    }

    /// The kind's name as RON writes it.
    pub fn variant_name(&self) -> &'static str {
        match self {
            MethodFile::Variant(_) => "Variant",
            other => other.clone().into_method().map(|m| m.variant_name()).unwrap_or("Variant"),
        }
    }
}

impl Validate for MethodFile {
    fn validate(&self, v: &mut Validator) {
        match self {
            MethodFile::Variant(variant) => variant.validate(v),
            other => other.clone().into_method().expect("not a variant").validate(v),
        }
    }
}

impl Validate for Method {
    fn validate(&self, v: &mut Validator) {
        match self {
            Method::Bc(m) => {
                v.field("hidden", |v| {
                    v.ensure(!m.hidden.is_empty(), || "give the MLP at least one hidden layer".into());
                    for (i, &w) in m.hidden.iter().enumerate() {
                        v.index(i, |v| v.ensure(w > 0, || "layer widths must be positive".into()));
                    }
                });
            }
            Method::Bct(m) => v.at_least_one("context_steps", m.context_steps as u64),
            Method::DiffusionPolicy(m) => {
                v.at_least_one("observation_steps", m.observation_steps as u64);
                v.at_least_one("chunk_length", m.chunk_length as u64);
                v.at_least_one("train_noise_levels", m.train_noise_levels as u64);
                v.at_least_one("inference_steps", m.inference_steps as u64);
                v.field("edm", |v| m.edm.validate(v));
                v.field("inference", |v| m.inference.check(v, m.chunk_length));
            }
            Method::ConsistencyPolicy(m) => {
                v.at_least_one("observation_steps", m.observation_steps as u64);
                v.at_least_one("chunk_length", m.chunk_length as u64);
                v.at_least_one("inference_steps", m.inference_steps as u64);
                v.field("teacher", |v| v.ensure(!m.teacher.is_empty(), || "name the DP teacher".into()));
                v.field("ctm", |v| {
                    v.at_least_one("discretization_steps", m.ctm.discretization_steps as u64);
                    v.non_negative("dsm_weight", m.ctm.dsm_weight, "(weight)");
                    v.non_negative("ctm_weight", m.ctm.ctm_weight, "(weight)");
                    v.fraction("ema_decay", m.ctm.ema_decay);
                });
                v.field("inference", |v| m.inference.check(v, m.chunk_length));
            }
            Method::NavAct(m) => {
                v.at_least_one("observation_steps", m.observation_steps as u64);
                v.at_least_one("chunk_length", m.chunk_length as u64);
                v.field("inference", |v| m.inference.check(v, m.chunk_length));
            }
            Method::Planner(m) => {
                v.field("display_name", |v| v.ensure(!m.display_name.trim().is_empty(), || "name the row".into()));
                if let Some(tracker) = &m.path_tracker {
                    v.field("path_tracker", |v| tracker.validate(v));
                }
                if let Some(walking) = &m.learned_locomotion {
                    v.field("learned_locomotion", |v| {
                        v.ensure(m.path_tracker.is_some(), || "needs the row's `path_tracker` to command it".into());
                        v.field("groups", |v| {
                            v.ensure(
                                walking.groups.iter().all(|g| g.kind() == crate::config::robot::RobotKind::Quadruped),
                                || "only quadruped groups (SmallQuad, LargeQuad) walk".into(),
                            )
                        });
                        walking.commands().validate(v);
                    });
                }
            }
            Method::Expert(m) => {
                v.field("display_name", |v| v.ensure(!m.display_name.trim().is_empty(), || "name the row".into()))
            }
        }
    }
}

/// Behaviour cloning: the shared encoders and an MLP predicting the next action from the latest
/// observation only (Section VI.A.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bc {
    /// Name in tables.
    pub display_name: String,
    /// Hidden layer widths of the action head.
    pub hidden: Vec<usize>,
}

/// BC Transformer: the shared encoders and a transformer decoder over the last `context_steps`
/// observations and actions, predicting the next action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bct {
    /// Name in tables.
    pub display_name: String,
    /// Observations and actions in the context (6 in the paper).
    pub context_steps: usize,
}

/// The training objective over an action chunk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ChunkLoss {
    /// Mean squared error, eq. 11.
    Mse,
    /// Mean absolute error, as in the original ACT (ablation "X-Nav w L1").
    L1,
}

/// How a chunk-predicting policy turns chunks into the action executed at each control step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum InferenceStrategy {
    /// Predict at every step and execute the newest chunk's first action, `A_t[0]`.
    FirstAction,
    /// Predict, then execute `executed_steps` actions of the chunk open-loop ("w EC").
    ExecuteChunk,
    /// Predict at every step and average the predictions for the current step from the last
    /// `chunk_length` chunks with weights `exp(−k·age_rank)`, the oldest weighted most (eq. 12).
    TemporalEnsemble,
}

/// Inference strategy per robot kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChunkInference {
    /// How wheeled robots execute chunks.
    pub wheeled: InferenceStrategy,
    /// How quadrupeds execute chunks.
    pub quadruped: InferenceStrategy,
    /// k of eq. 12 (0.0001 in the paper).
    pub temporal_ensemble_k: f64,
    /// Actions executed open-loop per prediction by `ExecuteChunk`.
    pub executed_steps: usize,
}

impl ChunkInference {
    fn check(&self, v: &mut Validator, chunk_length: usize) {
        v.positive("temporal_ensemble_k", self.temporal_ensemble_k, "(rate)");
        v.field("executed_steps", |v| {
            v.ensure((1..=chunk_length).contains(&self.executed_steps), || {
                format!(
                    "executed_steps ({}) must lie in 1..=chunk_length ({chunk_length}): a chunk \
                     cannot execute more actions than it predicts; lower executed_steps or raise \
                     chunk_length",
                    self.executed_steps
                )
            })
        });
    }
}

/// Nav-ACT (Section IV.B.3): L_a learnable queries cross-attend to the last L_o step embeddings
/// and emit L_a unified actions in one forward pass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavAct {
    /// Name in tables.
    pub display_name: String,
    /// L_o: step embeddings in the decoder's memory (4 in the paper).
    pub observation_steps: usize,
    /// L_a: actions per chunk (6 in the paper).
    pub chunk_length: usize,
    /// How a chunk is scored against the demonstration.
    pub loss: ChunkLoss,
    /// How chunks become actions, per robot kind.
    pub inference: ChunkInference,
}

/// The ODE solver of the EDM sampler.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum EdmSolver {
    /// First order: one network evaluation per step.
    Euler,
    /// Heun's second order (EDM Algorithm 1): two evaluations per step, one on the last.
    Heun,
}

/// EDM noise schedule and preconditioning (Karras et al. 2022, Table 1 defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EdmSchedule {
    /// The smallest noise level σ_min.
    pub sigma_min: f64,
    /// The largest noise level σ_max.
    pub sigma_max: f64,
    /// Standard deviation of the (normalized) actions.
    pub sigma_data: f64,
    /// Exponent of the sampling schedule.
    pub rho: f64,
}

impl Validate for EdmSchedule {
    fn validate(&self, v: &mut Validator) {
        v.positive("sigma_min", self.sigma_min, "(noise level)");
        v.field("sigma_max", |v| {
            v.ensure(self.sigma_max > self.sigma_min, || {
                format!("must exceed sigma_min ({}), got {}", self.sigma_min, self.sigma_max)
            })
        });
        v.positive("sigma_data", self.sigma_data, "(standard deviation)");
        v.positive("rho", self.rho, "(exponent)");
    }
}

/// Diffusion Policy (Chi et al. 2023) with the EDM formulation and a transformer denoiser.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiffusionPolicy {
    /// Name in tables.
    pub display_name: String,
    /// L_o: observations in the denoiser's memory.
    pub observation_steps: usize,
    /// L_a: actions per chunk.
    pub chunk_length: usize,
    /// Discrete noise levels used in training (80 in the paper).
    pub train_noise_levels: usize,
    /// Sampler steps at inference (10 in the paper).
    pub inference_steps: usize,
    /// Euler or Heun.
    pub solver: EdmSolver,
    /// The noise schedule.
    pub edm: EdmSchedule,
    /// How chunks become actions, per robot kind.
    pub inference: ChunkInference,
}

/// Consistency trajectory model distillation settings (Kim et al. 2023; Prasad et al. 2024).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CtmConfig {
    /// Discretization of the teacher's trajectory.
    pub discretization_steps: usize,
    /// Weight of the denoising score-matching term.
    pub dsm_weight: f64,
    /// Weight of the trajectory-consistency term.
    pub ctm_weight: f64,
    /// EMA decay of the target network.
    pub ema_decay: f64,
}

/// Consistency Policy: a one-step student distilled from a Diffusion Policy teacher by CTM.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConsistencyPolicy {
    /// Name in tables.
    pub display_name: String,
    /// Method name of the Diffusion Policy teacher.
    pub teacher: String,
    /// L_o, equal to the teacher's.
    pub observation_steps: usize,
    /// L_a, equal to the teacher's.
    pub chunk_length: usize,
    /// Network evaluations per chunk at inference (1 in the paper).
    pub inference_steps: usize,
    /// Distillation settings.
    pub ctm: CtmConfig,
    /// How chunks become actions, per robot kind.
    pub inference: ChunkInference,
}

/// Another method with some of its fields changed (the ablation variants of Table V).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodVariant {
    /// The method this varies (a name in `experiments/methods/`).
    pub base: String,
    /// Name in tables.
    pub display_name: String,
    /// Dotted field paths of the base method and their new values; enum values are written as
    /// strings (`"loss": "L1"`).
    pub set: BTreeMap<String, ron::Value>,
}

impl MethodVariant {
    /// Whether the variant changes only how chunks are executed (`inference.…`): it acts with
    /// its base's trained weights, and a run trains the base once for both.
    pub fn changes_inference_only(&self) -> bool {
        self.set.keys().all(|k| k == "inference" || k.starts_with("inference."))
    }
}

impl Validate for MethodVariant {
    fn validate(&self, v: &mut Validator) {
        v.field("base", |v| v.ensure(!self.base.is_empty(), || "name the base method".into()));
        v.field("set", |v| {
            v.ensure(!self.set.is_empty(), || "a variant must change at least one field".into());
            for key in self.set.keys() {
                v.field(key, |v| {
                    if key == "display_name" {
                        v.error("set the variant's display_name directly, not through `set`");
                    }
                })
            }
        });
    }
}
