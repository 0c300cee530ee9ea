//! Experiments (`experiments/*.ron`), the training pipeline they share
//! (`experiments/pipelines/*.ron`) and profiles of overrides (`experiments/profiles/*.ron`).
//!
//! An experiment names a pipeline (experts → demonstrations → distillation) and says what to
//! evaluate; one experiment is one table of the paper. [`Settings`] is the experiment with its
//! pipeline inlined: the value that profiles, `XNAV_…` variables and `--set` override.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::common::Range;
use super::robot::RobotGroup;
use super::validate::{Validate, Validator};

// ---------------------------------------------------------------------------------------------
// The pipeline

/// The training pipeline: simulation settings, the unified space, Stage 1 and Stage 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pipeline {
    pub description: String,
    pub simulation: Simulation,
    pub unified: UnifiedSpace,
    pub experts: Experts,
    pub demonstrations: Demonstrations,
    pub distillation: Distillation,
}

/// How articulated robots are simulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointModel {
    /// Reduced coordinates: joints cannot drift.
    Multibody,
    /// Constraint-based joints between free bodies.
    Impulse,
}

/// Physics and control rates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    /// Physics step [s] (0.005).
    pub physics_dt: f64,
    /// Physics steps per control step (4 ⇒ control at 0.02 s).
    pub decimation: u32,
    /// rapier's solver iterations per physics step; each is a substep of `physics_dt` (rapier's
    /// default is 4).
    pub solver_iterations: u32,
    pub joints: JointModel,
    /// How the legs' PD law is applied (docs/performance.md measures both).
    #[serde(default, skip_serializing_if = "is_default")]
    pub joint_pd: JointPd,
    /// Projected Gauss–Seidel iterations inside each solver iteration (rapier's default, 1).
    /// Unlike `solver_iterations` they do not move the bodies, so a multibody's mass matrix is
    /// not rebuilt for them.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub internal_pgs_iterations: u32,
    /// Position-stabilization iterations inside each solver iteration (rapier's default, 1).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub internal_stabilization_iterations: u32,
    /// Reflected rotor inertia added to every leg joint [kg·m²] (MuJoCo's `armature`; 0 here
    /// unless set). Multibody joints only.
    #[serde(default, skip_serializing_if = "is_default")]
    pub armature: f64,
    /// Build and factorise a multibody's mass matrix once per physics step and keep it through
    /// the step's `solver_iterations` substeps, instead of at every substep (the patched
    /// rapier's `multibody_mass_matrix_once_per_step`; docs/performance.md measures it). Each
    /// substep still moves the legs and computes fresh forces; rebuilding the matrix is most of
    /// a substep's cost, so substeps become cheap. Multibody joints only.
    #[serde(default, skip_serializing_if = "is_default")]
    pub mass_matrix_once_per_step: bool,
}

/// Where a quadruped's joint PD law τ = kp (q* − q) − kd q̇ lives.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointPd {
    /// rapier's position motor (`MotorModel::ForceBased`), one solver constraint per joint,
    /// clamped to the joint's torque limit inside the solver.
    #[default]
    SolverMotor,
    /// The multibody's own joint spring and damper, integrated implicitly in its mass matrix
    /// (M + dt·kd + dt²·kp on the diagonal, as MuJoCo integrates joint damping): no constraint
    /// to iterate on, so one solver iteration holds a stiff target. The torque limit bounds the
    /// spring's pull by clamping its rest angle to q ± τ_max / kp at every physics step.
    /// Multibody joints only.
    ImplicitSpring,
}

fn one() -> u32 {
    1
}

fn is_one(n: &u32) -> bool {
    *n == 1
}

fn is_default<T: Default + PartialEq>(value: &T) -> bool {
    *value == T::default()
}

impl Simulation {
    /// Control step [s]: `physics_dt × decimation`.
    pub fn control_dt(&self) -> f64 {
        self.physics_dt * f64::from(self.decimation)
    }
}

impl Validate for Simulation {
    fn validate(&self, v: &mut Validator) {
        v.positive("physics_dt", self.physics_dt, "s");
        v.count("decimation", u64::from(self.decimation), 1000, "physics steps per control step");
        v.count("solver_iterations", u64::from(self.solver_iterations), 1000, "solver iterations per physics step");
        v.count("internal_pgs_iterations", u64::from(self.internal_pgs_iterations), 1000, "PGS iterations per solver iteration");
        v.count("internal_stabilization_iterations", u64::from(self.internal_stabilization_iterations), 1000, "stabilization iterations per solver iteration");
        v.non_negative("armature", self.armature, "kg·m²");
        if self.joints == JointModel::Impulse {
            v.field("joint_pd", |v| v.ensure(self.joint_pd == JointPd::SolverMotor, || "ImplicitSpring needs `joints: Multibody`: impulse joints have no joint coordinates to spring".into()));
            v.field("armature", |v| v.ensure(self.armature == 0.0, || "armature needs `joints: Multibody`".into()));
        }
    }
}

/// The unified laser scan of Section IV.B.1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaserScan {
    /// Number of rays (128).
    pub rays: usize,
    /// Field of view [rad] (90°).
    pub fov: f64,
    /// [m]
    pub min_range: f64,
    /// [m]
    pub max_range: f64,
    /// A depth pixel is an obstacle only if its hit point stands this much above the ground
    /// beneath it, so the floor never becomes one [m].
    pub obstacle_min_height: f64,
}

/// The unified observation and action space shared by all robots (eq. 10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnifiedSpace {
    pub laser: LaserScan,
    /// Past unified actions and proprioceptions in the history (5 ⇒ 5 × (14 + 30) = 220).
    pub history_steps: usize,
    /// Adds the quadruped experts' gait phase (sin, cos of their `action_prior`'s clock; zeros
    /// for wheeled robots) to the unified observation, after the proprioception. Not in the
    /// paper, whose experts have no clock: ours act on an open-loop trot (`action_prior`), so
    /// their joint targets are a function of a phase the student cannot otherwise see.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub gait_clock: bool,
}

impl Validate for UnifiedSpace {
    fn validate(&self, v: &mut Validator) {
        v.field("laser", |v| {
            v.count("rays", self.laser.rays as u64, 65_536, "every ray is cast and fed to the network each step (the paper uses 128)");
            v.field("fov", |v| v.ensure(self.laser.fov > 0.0 && self.laser.fov < std::f64::consts::TAU, || format!("must lie in (0, 2π) rad, got {}", self.laser.fov)));
            v.non_negative("min_range", self.laser.min_range, "m");
            v.positive("obstacle_min_height", self.laser.obstacle_min_height, "m");
            v.field("max_range", |v| v.ensure(self.laser.max_range > self.laser.min_range, || format!("must exceed min_range ({} m), got {} m", self.laser.min_range, self.laser.max_range)));
        });
        v.count("history_steps", self.history_steps as u64, 10_000, "every step of history is stored and fed to the network");
    }
}

/// One expert: a group and the template its embodiments are sampled from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertSpec {
    pub group: RobotGroup,
    /// A robot template name (`template_small_quadruped`).
    pub template: String,
    /// The grid levels on which the trained expert is scored (its `summary.json`).
    pub eval_levels: Vec<u32>,
    /// A periodic joint-target pattern the expert's actions are added to (quadrupeds only;
    /// absent: the actions alone set the targets).
    #[serde(default)]
    pub action_prior: Option<ActionPrior>,
}

/// An open-loop gait under the quadruped expert's actions (in the spirit of policies modulating
/// trajectory generators, Iscen et al. 2018): joint targets = standing pose + action_scale ·
/// action + prior(t). Not in the paper, whose experts learn from scratch on a GPU; declared here
/// because a CPU budget of minutes cannot discover a gait from nothing. The expert sees the
/// gait's phase (sin, cos) as two more observations; the student still maps observations to the
/// final joint targets, prior included.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ActionPrior {
    /// Diagonal pairs (FL+RR, FR+RL) half a period apart. In swing the thigh moves the foot
    /// forward and the knee flexes to lift it; in stance the thigh pushes back.
    Trot {
        /// Gait frequency [Hz].
        frequency: f64,
        /// Thigh swing amplitude [rad]: Δθ_thigh = A cos φ.
        thigh_amplitude: f64,
        /// Knee flexion in swing [rad]: Δθ_calf = −A max(0, sin φ).
        calf_amplitude: f64,
    },
    /// The same diagonal trot laid out in foot space and put through each leg's inverse
    /// kinematics, so that every embodiment's feet trace the same path whatever its link
    /// lengths (a joint-space trot walks some template samples backward): in swing a foot moves
    /// forward by `stride` and lifts by up to `clearance`, in stance it slides back along the
    /// ground. The body moves at about 2 · stride · frequency.
    FootTrot {
        /// Gait frequency [Hz].
        frequency: f64,
        /// Fore–aft travel of a foot per half period [m]: Δx = −stride/2 · cos φ.
        stride: f64,
        /// Foot lift in swing [m]: Δz = clearance · max(0, sin φ).
        clearance: f64,
        /// How far ahead of the fore–aft path the lift is commanded [s] (negative: behind): the
        /// joints' PD loop lags lift and sweep by different amounts.
        #[serde(default)]
        lead: f64,
    },
}

impl ActionPrior {
    /// The prior's joint offsets at time `t` [s], canonical order (FL, FR, RL, RR × hip, thigh,
    /// calf). `knees` is each leg's knee direction, the sign of its standing calf angle (−1 for
    /// Unitree-like legs, +1 for the rear legs of ANYmal's "X" configuration): flexing a knee
    /// moves its angle further that way, so that every foot lifts in swing. A joint-space
    /// prior only: a foot-space prior's joint offsets depend on the leg's kinematics, so it
    /// gives zeros here and its feet through [`Self::foot_displacements`].
    pub fn offsets(&self, t: f64, knees: [f64; 4]) -> [f64; 12] {
        let mut q = [0.0; 12];
        match *self {
            ActionPrior::FootTrot { .. } => {}
            ActionPrior::Trot { frequency, thigh_amplitude, calf_amplitude } => {
                for (leg, offset) in [0.0, std::f64::consts::PI, std::f64::consts::PI, 0.0].into_iter().enumerate() {
                    let phase = std::f64::consts::TAU * frequency * t + offset;
                    q[3 * leg + 1] = thigh_amplitude * phase.cos();
                    q[3 * leg + 2] = knees[leg] * calf_amplitude * phase.sin().max(0.0);
                }
            }
        }
        q
    }

    /// The prior steered: each leg's thigh swing scaled by `stride` and shifted by `turn` between
    /// the sides (left legs FL, RL take `stride − turn`, right legs `stride + turn`, so a
    /// positive turn, counter-clockwise, shortens the inner side's steps). `stride = 1, turn = 0`
    /// is [`Self::offsets`]; `stride = 0, turn = 0` steps in place.
    pub fn steered_offsets(&self, t: f64, knees: [f64; 4], stride: f64, turn: f64) -> [f64; 12] {
        let mut q = self.offsets(t, knees);
        for (leg, side) in [1.0, -1.0, 1.0, -1.0].into_iter().enumerate() {
            q[3 * leg + 1] *= stride - side * turn;
        }
        q
    }

    /// A foot-space prior's displacement of each foot from where it stands, as (forward, up)
    /// [m] in the base frame, steered as [`Self::steered_offsets`] steers a joint-space one
    /// (left feet's stride scaled by `stride − turn`, right feet's by `stride + turn`); `None`
    /// for a joint-space prior.
    pub fn foot_displacements(&self, t: f64, stride: f64, turn: f64) -> Option<[(f64, f64); 4]> {
        match *self {
            ActionPrior::Trot { .. } => None,
            ActionPrior::FootTrot { frequency, stride: length, clearance, lead } => {
                let mut feet = [(0.0, 0.0); 4];
                let offsets = [0.0, std::f64::consts::PI, std::f64::consts::PI, 0.0];
                for (leg, (offset, side)) in offsets.into_iter().zip([1.0, -1.0, 1.0, -1.0]).enumerate() {
                    let phase = std::f64::consts::TAU * frequency * t + offset;
                    let lift = phase + std::f64::consts::TAU * frequency * lead;
                    feet[leg] = (-0.5 * length * (stride - side * turn) * phase.cos(), clearance * lift.sin().max(0.0));
                }
                Some(feet)
            }
        }
    }

    /// The gait frequency [Hz].
    pub fn frequency(&self) -> f64 {
        match *self {
            ActionPrior::Trot { frequency, .. } | ActionPrior::FootTrot { frequency, .. } => frequency,
        }
    }

    /// The phase the expert observes, as (sin, cos) of the first leg's phase.
    pub fn phase_features(&self, t: f64) -> [f64; 2] {
        match *self {
            ActionPrior::Trot { frequency, .. } | ActionPrior::FootTrot { frequency, .. } => {
                let phase = std::f64::consts::TAU * frequency * t;
                [phase.sin(), phase.cos()]
            }
        }
    }
}

/// Stage 1: PPO experts with privileged observations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experts {
    pub groups: Vec<ExpertSpec>,
    /// The training grid (an environment name).
    pub grid: String,
    /// Episode length T [s] (8).
    pub episode_length: f64,
    pub ppo: Ppo,
    pub rewards: Rewards,
    pub curriculum: Curriculum,
    pub height_scan: HeightScan,
    /// Episodes per level of an expert's final evaluation.
    pub eval_episodes_per_level: usize,
    /// What ends a quadruped's training episode, and its evaluation trial, as a fall; any one
    /// of them does. Wheeled robots do not fall. When absent: the trunk touching the ground or
    /// tilting past 60° (the paper's Isaac Lab terminations).
    #[serde(default = "default_terminations", skip_serializing_if = "is_default_terminations")]
    pub terminations: Vec<Termination>,
}

/// One condition that ends a quadruped's episode as a fall (`xnav_core::task::terminations`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Termination {
    /// The trunk (the base link) touches the ground.
    TrunkContact,
    /// The trunk's up axis leans more than `max_degrees` from the world's.
    Tilt { max_degrees: f64 },
}

pub fn default_terminations() -> Vec<Termination> {
    vec![Termination::TrunkContact, Termination::Tilt { max_degrees: 60.0 }]
}

fn is_default_terminations(terminations: &Vec<Termination>) -> bool {
    *terminations == default_terminations()
}

impl Experts {
    /// The gait prior `group`'s expert declares, if any.
    pub fn action_prior(&self, group: RobotGroup) -> Option<ActionPrior> {
        self.groups.iter().find(|g| g.group == group).and_then(|g| g.action_prior)
    }
}

impl Validate for Experts {
    fn validate(&self, v: &mut Validator) {
        v.field("groups", |v| {
            v.ensure(!self.groups.is_empty(), || "train at least one expert".into());
            for (i, g) in self.groups.iter().enumerate() {
                if self.groups[..i].iter().any(|other| other.group == g.group) {
                    v.index(i, |v| v.field("group", |v| v.error(format!("{:?} has two experts; keep one", g.group))));
                }
                v.index(i, |v| {
                    v.field("eval_levels", |v| v.ensure(!g.eval_levels.is_empty(), || "name at least one level".into()));
                    if let Some(prior) = g.action_prior {
                        v.field("action_prior", |v| {
                            v.ensure(g.group.kind() == crate::config::robot::RobotKind::Quadruped, || "only quadrupeds take a gait prior".into());
                            v.positive("frequency", prior.frequency(), "Hz");
                            if let ActionPrior::FootTrot { stride, clearance, .. } = prior {
                                v.non_negative("stride", stride, "m");
                                v.non_negative("clearance", clearance, "m");
                            }
                        });
                    }
                });
            }
        });
        v.positive("episode_length", self.episode_length, "s");
        v.field("episode_length", |v| {
            v.ensure(self.episode_length <= 3600.0, || format!("must be at most 3600 s, got {}: one episode of simulated time (the paper's last 20 s)", self.episode_length));
        });
        v.field("ppo", |v| self.ppo.validate(v));
        v.field("rewards", |v| {
            self.rewards.validate(v);
            v.field("activation_window", |v| {
                v.ensure(self.rewards.activation_window <= self.episode_length, || {
                    format!("T_r ({} s) must not exceed the episode length T ({} s)", self.rewards.activation_window, self.episode_length)
                })
            });
        });
        v.field("curriculum", |v| self.curriculum.validate(v));
        v.field("height_scan", |v| self.height_scan.validate(v));
        v.at_least_one("eval_episodes_per_level", self.eval_episodes_per_level as u64);
        v.field("terminations", |v| {
            for (i, t) in self.terminations.iter().enumerate() {
                if let Termination::Tilt { max_degrees } = *t {
                    v.index(i, |v| v.field("max_degrees", |v| v.ensure(max_degrees > 0.0 && max_degrees <= 180.0, || format!("must lie in (0, 180], got {max_degrees}"))));
                }
            }
        });
    }
}

/// PPO hyperparameters. The paper gives the batch (24 576 = 4096 envs × 6 steps), 4000
/// iterations, Adam at 1e-3 and the (1024, 512, 256) MLP; the rest are rsl_rl's legged_gym
/// defaults (`legged_gym/envs/base/legged_robot_config.py`, `LeggedRobotCfgPPO`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ppo {
    /// Parallel environments, each with its own sampled embodiment.
    pub num_envs: usize,
    /// Control steps per environment per iteration; the batch is `num_envs × steps_per_env`.
    pub steps_per_env: usize,
    pub iterations: usize,
    pub learning_rate: f64,
    pub actor_hidden: Vec<usize>,
    pub critic_hidden: Vec<usize>,
    /// Discount γ.
    pub gamma: f64,
    /// GAE λ.
    pub gae_lambda: f64,
    pub clip_ratio: f64,
    /// Passes over each batch.
    pub learning_epochs: usize,
    pub minibatches: usize,
    pub value_loss_coef: f64,
    pub entropy_coef: f64,
    /// Global gradient-norm clip.
    pub max_grad_norm: f64,
    /// Target KL of the adaptive learning rate; `None` keeps the rate fixed.
    pub desired_kl: Option<f64>,
    /// The most the adaptive rate may rise to (rsl_rl: 1e-2).
    pub max_learning_rate: f64,
    /// Initial standard deviation of the Gaussian policy.
    pub init_noise_std: f64,
    /// Quadruped actions are clipped to ±this before they set joint targets (legged_gym's
    /// `clip_actions`); wheeled actions are commands normalised by the robot's limits, clipped to
    /// ±1. Without a bound, a mean beyond where the robot saturates drifts unchecked.
    pub action_clip: f64,
    /// Running mean/std normalisation of observations, saved with the checkpoint.
    pub normalize_observations: bool,
    /// Iterations between checkpoints.
    pub checkpoint_every: usize,
    /// Bootstrap a timeout with the value of the state it ended in (rsl_rl's infinite-horizon
    /// view, the paper's stack). `false` treats the episode's end as terminal: with the time
    /// left observed by actor and critic that is the exact finite-horizon target, and Rudin et
    /// al. (2022) report that dropping timeout bootstrapping stabilises this reward.
    #[serde(default = "yes")]
    pub timeout_bootstrap: bool,
    /// Clip the value loss around the rollout's values by `clip_ratio` (rsl_rl's
    /// `use_clipped_value_loss`). The clip is in return units: with returns of tens it lets the
    /// critic move by at most `clip_ratio` per update.
    #[serde(default = "yes")]
    pub clip_value_loss: bool,
    /// Not in the paper: behaviour-clone the actor (and fit the critic to the returns) on the
    /// privileged scripted controller's actions before the first PPO iteration (Pfeiffer et al.
    /// 2018). Absent: PPO starts from random networks.
    #[serde(default)]
    pub warm_start: Option<WarmStart>,
    /// Not in the paper: the actor learns a residual on the privileged scripted controller
    /// (residual policy learning, Silver et al. 2018; Johannink et al. 2019). The expert's action
    /// is the controller's (`goal_seeking`) plus the network's output, so PPO starts from the
    /// controller's behaviour on every level instead of from a clone of it, and the warm start
    /// and the imitation term pull the output toward 0 (the controller's own action). The
    /// expert still outputs the final joint targets (or wheel commands) that demonstrations
    /// record.
    #[serde(default)]
    pub residual_to_controller: bool,
    /// Per-group changes to the values above: the wheeled robots' physics costs a twentieth of
    /// a quadruped's, so a CPU profile gives them more environments for the same minutes.
    #[serde(default)]
    pub groups: std::collections::BTreeMap<RobotGroup, PpoGroup>,
}

/// What one group changes of [`Ppo`] (absent fields keep the shared value).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoGroup {
    #[serde(default)]
    pub num_envs: Option<usize>,
    #[serde(default)]
    pub steps_per_env: Option<usize>,
    #[serde(default)]
    pub iterations: Option<usize>,
    #[serde(default)]
    pub init_noise_std: Option<f64>,
    /// Train at this fixed rate, without the KL-adaptive schedule.
    #[serde(default)]
    pub fixed_learning_rate: Option<f64>,
    #[serde(default)]
    pub warm_start: Option<WarmStart>,
    #[serde(default)]
    pub residual_to_controller: Option<bool>,
}

/// A warm start from the privileged scripted controller (`goal_seeking`): it drives every
/// training environment for `steps_per_env` control steps, then the actor's mean is regressed
/// onto its actions and the critic onto its discounted returns for `epochs` passes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WarmStart {
    pub steps_per_env: usize,
    pub epochs: usize,
    pub learning_rate: f64,
    pub batch_size: usize,
    /// During PPO, the actor's mean is also pulled toward the controller's action at the states
    /// the learner itself visits (DAgger's labels, Ross et al. 2011), with this weight on the
    /// mean squared distance, decaying linearly to 0 over `imitation_iterations`. 0: PPO alone
    /// after the warm start.
    #[serde(default)]
    pub imitation_coef: f64,
    #[serde(default)]
    pub imitation_iterations: usize,
}

impl WarmStart {
    /// The imitation weight in PPO iteration `iteration` (0-based).
    pub fn imitation_coef_at(&self, iteration: usize) -> f64 {
        if self.imitation_iterations == 0 {
            return 0.0;
        }
        self.imitation_coef * (1.0 - iteration as f64 / self.imitation_iterations as f64).max(0.0)
    }
}

fn yes() -> bool {
    true
}

impl Ppo {
    /// The values `group` trains with.
    pub fn for_group(&self, group: RobotGroup) -> Ppo {
        let mut ppo = self.clone();
        if let Some(g) = self.groups.get(&group) {
            ppo.num_envs = g.num_envs.unwrap_or(ppo.num_envs);
            ppo.steps_per_env = g.steps_per_env.unwrap_or(ppo.steps_per_env);
            ppo.iterations = g.iterations.unwrap_or(ppo.iterations);
            ppo.init_noise_std = g.init_noise_std.unwrap_or(ppo.init_noise_std);
            if g.warm_start.is_some() {
                ppo.warm_start = g.warm_start;
            }
            ppo.residual_to_controller = g.residual_to_controller.unwrap_or(ppo.residual_to_controller);
            if let Some(rate) = g.fixed_learning_rate {
                ppo.learning_rate = rate;
                ppo.desired_kl = None;
            }
        }
        ppo.groups.clear();
        ppo
    }

    /// Samples per iteration.
    pub fn batch_size(&self) -> usize {
        self.num_envs * self.steps_per_env
    }
}

impl Validate for Ppo {
    fn validate(&self, v: &mut Validator) {
        v.count("num_envs", self.num_envs as u64, 1 << 20, "every environment is a physics world in memory (the paper uses 4096)");
        v.count("steps_per_env", self.steps_per_env as u64, 1 << 20, "the rollout buffer holds num_envs × steps_per_env observations");
        v.at_least_one("iterations", self.iterations as u64);
        v.positive("learning_rate", self.learning_rate, "(step size)");
        for (name, layers) in [("actor_hidden", &self.actor_hidden), ("critic_hidden", &self.critic_hidden)] {
            v.field(name, |v| {
                v.ensure(!layers.is_empty(), || "give at least one hidden layer".into());
                for (i, &w) in layers.iter().enumerate() {
                    v.index(i, |v| v.ensure(w > 0, || "layer widths must be positive".into()));
                }
            });
        }
        v.fraction("gamma", self.gamma);
        v.fraction("gae_lambda", self.gae_lambda);
        v.positive("clip_ratio", self.clip_ratio, "(ratio)");
        v.at_least_one("learning_epochs", self.learning_epochs as u64);
        v.at_least_one("minibatches", self.minibatches as u64);
        v.field("minibatches", |v| {
            v.ensure(self.minibatches <= self.batch_size(), || format!("{} minibatches cannot split a batch of {} samples (num_envs × steps_per_env)", self.minibatches, self.batch_size()))
        });
        v.non_negative("value_loss_coef", self.value_loss_coef, "(weight)");
        v.non_negative("entropy_coef", self.entropy_coef, "(weight)");
        v.positive("max_grad_norm", self.max_grad_norm, "(norm)");
        if let Some(kl) = self.desired_kl {
            v.positive("desired_kl", kl, "(nats)");
        }
        v.positive("init_noise_std", self.init_noise_std, "(standard deviation)");
        v.positive("action_clip", self.action_clip, "(action units)");
        v.positive("max_learning_rate", self.max_learning_rate, "");
        v.at_least_one("checkpoint_every", self.checkpoint_every as u64);
        if let Some(w) = &self.warm_start {
            v.field("warm_start", |v| {
                v.at_least_one("steps_per_env", w.steps_per_env as u64);
                v.at_least_one("epochs", w.epochs as u64);
                v.at_least_one("batch_size", w.batch_size as u64);
                v.positive("learning_rate", w.learning_rate, "(step size)");
                v.non_negative("imitation_coef", w.imitation_coef, "(weight)");
            });
        }
    }
}

/// Task reward terms (eq. 4–7), shared by all robots. The constants are Table II's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TaskTerm {
    /// `c1 / (1 + (d_goal / c2)²)` in the last T_r (eq. 5, soft: dense).
    PosSoft { c1: f64, c2: f64 },
    /// Same form with a small c2 (eq. 5, hard: precise).
    PosHard { c1: f64, c2: f64 },
    /// `c_fwd · max(ReLU(v_x / v_max) · 1(δ_goal < σ_direct), 1(d_goal < σ_hard))` (eq. 6);
    /// `v_max` [m/s], `sigma_direct` [rad].
    Forward { c_fwd: f64, v_max: f64, sigma_direct: f64 },
    /// `c1 / (1 + (‖v‖ / c2)²)` in the last T_r within σ_hard of the goal (eq. 7); c2 [m/s].
    Stand { c1: f64, c2: f64 },
    /// `c_collide · 1(trunk/base touches an obstacle)`.
    Collide { c_collide: f64 },
    /// Not in the paper: progress shaping, `weight · (γ Φ(s′) − Φ(s)) / dt` with Φ = −(geodesic
    /// distance to the goal on the field's grid inflated by the robot's footprint). With
    /// `discount` absent γ is the PPO discount and the term is potential-based (Ng, Harada and
    /// Russell 1999: the optimal policy is unchanged). `discount: Some(1.0)` is the plain
    /// decrease in distance (Habitat's PointNav reward), which also rewards ending closer. The
    /// division by dt makes `weight` a reward per m/s of progress, so that with `scale_by_dt`
    /// an episode's sum is `weight` × metres gained.
    Progress {
        weight: f64,
        #[serde(default)]
        discount: Option<f64>,
    },
    /// Not in the paper: `weight` while the planar speed is below `min_speed` [m/s] and the goal
    /// is farther than σ_hard (Rudin et al. 2022's stall penalty: without it a discounted policy
    /// waits and then sprints). `weight` is negative.
    Stall { weight: f64, min_speed: f64 },
}

/// Regularisation reward terms (eq. 8 for quadrupeds, action rate for wheeled robots). Each
/// `weight` is the Table II constant, negative for penalties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum RegularizerTerm {
    /// `v_z²` of the trunk.
    LinVelZL2 { weight: f64 },
    /// `ω_x² + ω_y²` of the trunk.
    AngVelXyL2 { weight: f64 },
    /// `‖τ‖²` over the 12 joints.
    TorquesL2 { weight: f64 },
    /// `‖a_t − a_{t−1}‖²`.
    ActionRateL2 { weight: f64 },
    /// `‖q̈‖²` over the 12 joints.
    JointAccL2 { weight: f64 },
    /// `Σ_f (t_air,f − target)` at each touchdown; `target` [s] (0.5).
    FeetAirTime { weight: f64, target: f64 },
    /// `‖g_xy‖²` of the projected gravity.
    FlatOrientationL2 { weight: f64 },
}

/// The reward function r = r_task + r_reg (eq. 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rewards {
    /// σ_hard: within this distance the goal counts as reached [m] (0.5).
    pub goal_radius: f64,
    /// T_r: the position and stand terms act only in the last T_r of an episode [s] (1.5).
    pub activation_window: f64,
    pub task: Vec<TaskTerm>,
    pub quadruped_regularizers: Vec<RegularizerTerm>,
    pub wheeled_regularizers: Vec<RegularizerTerm>,
    /// Multiply every term by the control step. The paper does not say; legged_gym does.
    pub scale_by_dt: bool,
}

impl Validate for Rewards {
    fn validate(&self, v: &mut Validator) {
        v.positive("goal_radius", self.goal_radius, "m");
        v.positive("activation_window", self.activation_window, "s");
        v.field("task", |v| {
            for (i, term) in self.task.iter().enumerate() {
                v.index(i, |v| match *term {
                    TaskTerm::PosSoft { c1, c2 } | TaskTerm::PosHard { c1, c2 } | TaskTerm::Stand { c1, c2 } => {
                        v.finite("c1", c1);
                        v.positive("c2", c2, "(scale)");
                    }
                    TaskTerm::Forward { c_fwd, v_max, sigma_direct } => {
                        v.finite("c_fwd", c_fwd);
                        v.positive("v_max", v_max, "m/s");
                        v.positive("sigma_direct", sigma_direct, "rad");
                    }
                    TaskTerm::Collide { c_collide } => v.finite("c_collide", c_collide),
                    TaskTerm::Progress { weight, discount } => {
                        v.finite("weight", weight);
                        if let Some(d) = discount {
                            v.fraction("discount", d);
                        }
                    }
                    TaskTerm::Stall { weight, min_speed } => {
                        v.finite("weight", weight);
                        v.non_negative("min_speed", min_speed, "m/s");
                    }
                });
                let name = std::mem::discriminant(term);
                if self.task[..i].iter().any(|t| std::mem::discriminant(t) == name) {
                    v.index(i, |v| v.error("this term appears twice; keep one"));
                }
            }
        });
        for (field, terms) in [("quadruped_regularizers", &self.quadruped_regularizers), ("wheeled_regularizers", &self.wheeled_regularizers)] {
            v.field(field, |v| {
                for (i, term) in terms.iter().enumerate() {
                    if let RegularizerTerm::FeetAirTime { target, .. } = term {
                        v.index(i, |v| v.non_negative("target", *target, "s"));
                    }
                    let name = std::mem::discriminant(term);
                    if terms[..i].iter().any(|t| std::mem::discriminant(t) == name) {
                        v.index(i, |v| v.error("this term appears twice; keep one"));
                    }
                }
            });
        }
    }
}

/// The game-inspired curriculum (eq. 9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curriculum {
    /// Promote when the episode ends within this distance of the goal [m] (0.5).
    pub sigma_close: f64,
    /// Demote when the episode ends farther than this from the goal [m] (3.0).
    pub sigma_far: f64,
    /// Level every robot starts in.
    pub start_level: u32,
    /// Where a robot goes after it succeeds on the top level. Eq. 9 keeps it there (`Stay`);
    /// legged_gym's terrain curriculum (Rudin et al. 2022) sends it to a random level, so that
    /// the easy levels stay in the training mix once the robots have climbed past them.
    #[serde(default)]
    pub after_top_level: AfterTopLevel,
}

/// What the curriculum does with a robot that succeeded on the top level.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum AfterTopLevel {
    /// Stay on the top level (eq. 9).
    #[default]
    Stay,
    /// A level drawn uniformly from all levels (legged_gym's `update_terrain_curriculum`).
    RandomLevel,
}

impl Validate for Curriculum {
    fn validate(&self, v: &mut Validator) {
        v.positive("sigma_close", self.sigma_close, "m");
        v.field("sigma_far", |v| v.ensure(self.sigma_far > self.sigma_close, || format!("σ_far ({} m) must exceed σ_close ({} m), or no level is stable", self.sigma_far, self.sigma_close)));
    }
}

/// The privileged height scan: a grid of terrain-and-obstacle heights in the robot frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeightScan {
    /// Forward extent of the grid [m].
    pub x: Range,
    /// Lateral extent of the grid [m].
    pub y: Range,
    /// Distance between grid points [m].
    pub spacing: f64,
    /// Scan every this many control steps and hold the last scan in between (1: every step, as
    /// in the paper). For wheeled robots, whose physics is cheap, the 441 rays of a scan cost
    /// as much as the step itself (docs/performance.md, "Task layer").
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub every: u32,
}

impl HeightScan {
    /// Grid points along x and y (both ends included).
    pub fn points(&self) -> (usize, usize) {
        let along = |r: &Range| ((r.max - r.min) / self.spacing + 1e-9).floor() as usize + 1;
        (along(&self.x), along(&self.y))
    }
}

impl Validate for HeightScan {
    fn validate(&self, v: &mut Validator) {
        v.field("x", |v| self.x.check(v, "m", false));
        v.field("y", |v| self.y.check(v, "m", false));
        v.positive("spacing", self.spacing, "m");
        v.field("every", |v| v.ensure(self.every >= 1, || "must be at least 1 (1: scan every step)".to_string()));
    }
}

/// Which curriculum level demonstrations are collected in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DemoLevel {
    /// The most difficult level (Section IV.B.2).
    Hardest,
    Level(u32),
}

/// Stage 2 data: successful expert episodes in the unified space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Demonstrations {
    /// Successful episodes kept per expert (4096).
    pub per_expert: usize,
    pub level: DemoLevel,
    /// Episodes an expert may run before collection stops short of `per_expert` (not in the
    /// paper; a weak expert then yields fewer demonstrations and says so instead of running on).
    pub max_episodes_per_expert: usize,
    /// Keep only successful episodes (the paper). `false` keeps every episode, marked by its
    /// `success` column: for the smoke profile, whose two-iteration experts never succeed.
    pub successful_only: bool,
    /// Standard deviation of Gaussian noise added to the expert's action (in its network's units)
    /// while it drives, the recorded action staying the noiseless one (DART, Laskey et al. 2017).
    /// The student then sees states off the expert's path labelled with the way back. 0, the
    /// paper's collection, when absent.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub action_noise: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Output widths of the three linear encoders; their sum is the transformer width d.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Encoders {
    /// Laser rays (128) → this width.
    pub laser: usize,
    /// History (220) → this width.
    pub history: usize,
    /// Proprioception (30) and goal (2) → this width.
    pub proprioception: usize,
}

impl Encoders {
    /// The step-embedding width d: the three encoder outputs concatenated.
    pub fn model_width(&self) -> usize {
        self.laser + self.history + self.proprioception
    }
}

/// The transformer decoder shared by the transformer-based methods.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Decoder {
    pub layers: usize,
    pub heads: usize,
    /// Width of the position-wise feed-forward layer.
    pub feedforward: usize,
    pub dropout: f64,
    /// Standard deviation of the learned query (and memory position) embeddings at
    /// initialisation. 0.02 (GPT-2's) when absent; ACT's queries are a PyTorch `nn.Embedding`,
    /// initialised N(0, 1). With pre-norm layers and small queries, the cross-attention output
    /// dominates every query's residual stream from the first layer on.
    #[serde(default = "default_query_init_std", skip_serializing_if = "is_default_query_init_std")]
    pub query_init_std: f64,
    /// How the layers use the learned queries. `PreNorm` (when absent) feeds them in
    /// once as the decoder's input to burn's pre-norm layers; `Act` is ACT's (DETR's) decoder.
    #[serde(default, skip_serializing_if = "DecoderStyle::is_pre_norm")]
    pub style: DecoderStyle,
}

/// The two ways a decoder can treat its learned queries.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum DecoderStyle {
    /// The queries are the decoder's input; pre-norm layers (burn's `norm_first`), no final norm.
    #[default]
    PreNorm,
    /// ACT's decoder (DETR's `forward_post`): the input is zeros, the queries are added to the
    /// attention queries (and the memory positions to the keys) in every layer, and each
    /// sublayer is followed by its layer norm. A chunk position cannot wash out with depth.
    Act,
}

impl DecoderStyle {
    fn is_pre_norm(&self) -> bool {
        *self == DecoderStyle::PreNorm
    }
}

fn default_query_init_std() -> f64 {
    0.02
}

fn is_default_query_init_std(x: &f64) -> bool {
    *x == 0.02
}

/// Optimisation budget of Stage 2, the same for every method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyTraining {
    pub epochs: usize,
    pub batch_size: usize,
    pub learning_rate: f64,
    /// Adam's (coupled, L2) weight decay.
    pub weight_decay: f64,
    /// Share of episodes held out to measure validation loss.
    pub validation_fraction: f64,
}

/// Stage 2: the shared encoders, decoder and training budget of every student method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Distillation {
    pub encoders: Encoders,
    pub decoder: Decoder,
    pub training: PolicyTraining,
    /// Methods (by name) that train for another number of epochs than `training.epochs`. A
    /// profile uses it where one method's step costs several times the others' (CP solves its
    /// teacher's ODE in every step) and the shared budget would not fit the machine. The
    /// experiments of one pipeline share a profile, so a name that is not among an experiment's
    /// methods is not an error there: it is not used.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub epochs_by_method: BTreeMap<String, usize>,
}

impl Distillation {
    /// What the method named `method` trains with: `epochs_by_method` folded into `training`.
    /// A method without an entry gets exactly the shared section, so adding an entry for one
    /// method changes no other method's run.
    pub fn for_method(&self, method: &str) -> Distillation {
        let mut own = Distillation { epochs_by_method: BTreeMap::new(), ..self.clone() };
        if let Some(&epochs) = self.epochs_by_method.get(method) {
            own.training.epochs = epochs;
        }
        own
    }
}

impl Validate for Distillation {
    fn validate(&self, v: &mut Validator) {
        v.field("encoders", |v| {
            v.at_least_one("laser", self.encoders.laser as u64);
            v.at_least_one("history", self.encoders.history as u64);
            v.at_least_one("proprioception", self.encoders.proprioception as u64);
        });
        v.field("decoder", |v| {
            v.at_least_one("layers", self.decoder.layers as u64);
            v.at_least_one("heads", self.decoder.heads as u64);
            v.at_least_one("feedforward", self.decoder.feedforward as u64);
            v.field("query_init_std", |v| {
                let std = self.decoder.query_init_std;
                v.ensure(std.is_finite() && std > 0.0 && std <= 10.0, || format!("must lie in (0, 10], got {std}"));
            });
            v.field("dropout", |v| v.ensure((0.0..1.0).contains(&self.decoder.dropout), || format!("must lie in [0, 1), got {}", self.decoder.dropout)));
            let width = self.encoders.model_width();
            v.field("heads", |v| {
                v.ensure(self.decoder.heads > 0 && width.is_multiple_of(self.decoder.heads), || {
                    format!(
                        "the model width d = laser + history + proprioception = {width} must split \
                         evenly into {} heads; change the encoder widths or the head count",
                        self.decoder.heads
                    )
                })
            });
        });
        v.field("epochs_by_method", |v| {
            for (method, &epochs) in &self.epochs_by_method {
                v.at_least_one(method, epochs as u64);
            }
        });
        v.field("training", |v| {
            v.at_least_one("epochs", self.training.epochs as u64);
            v.at_least_one("batch_size", self.training.batch_size as u64);
            v.positive("learning_rate", self.training.learning_rate, "(step size)");
            v.non_negative("weight_decay", self.training.weight_decay, "(coefficient)");
            v.field("validation_fraction", |v| v.ensure((0.0..0.5).contains(&self.training.validation_fraction), || format!("must lie in [0, 0.5), got {}", self.training.validation_fraction)));
        });
    }
}

impl Validate for Pipeline {
    fn validate(&self, v: &mut Validator) {
        v.field("simulation", |v| self.simulation.validate(v));
        v.field("unified", |v| {
            self.unified.validate(v);
            if self.unified.gait_clock {
                v.field("gait_clock", |v| {
                    v.ensure(self.experts.groups.iter().any(|g| g.action_prior.is_some()), || "is the phase of an expert's action_prior, and no expert group declares one".into())
                });
            }
        });
        v.field("experts", |v| {
            self.experts.validate(v);
            let control_dt = self.simulation.control_dt();
            v.field("episode_length", |v| v.ensure(self.experts.episode_length >= control_dt, || format!("the episode must last at least one control step ({control_dt} s)")));
        });
        v.field("demonstrations", |v| {
            v.at_least_one("per_expert", self.demonstrations.per_expert as u64);
            v.field("max_episodes_per_expert", |v| {
                let d = &self.demonstrations;
                v.ensure(d.max_episodes_per_expert >= d.per_expert, || format!("must be at least per_expert ({}), got {}", d.per_expert, d.max_episodes_per_expert))
            });
            v.field("action_noise", |v| {
                let noise = self.demonstrations.action_noise;
                v.ensure(noise.is_finite() && (0.0..=10.0).contains(&noise), || format!("must be in [0, 10], got {noise}"));
            });
        });
        v.field("distillation", |v| self.distillation.validate(v));
    }
}

// ---------------------------------------------------------------------------------------------
// Experiments and settings

/// What to evaluate and how (Section VI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Evaluation {
    /// An `EvalSuite` or `HouseSuite` environment.
    pub suite: String,
    /// Table rows: method names (`experiments/methods/`).
    pub methods: Vec<String>,
    /// Table columns: robot names (`robots/`) or paths of robot files.
    pub robots: Vec<String>,
    /// Trials per method and robot, spread evenly over the suite's environments.
    pub trials_per_robot: u32,
    /// Steps of one control period before a trial ends (750 × 0.02 s).
    pub max_steps: u32,
    /// A trial succeeds when it ends within this distance of the goal [m] (0.5).
    pub success_radius: f64,
    /// Run trials whose geodesic length exceeds a robot's speed limit × the trial's duration
    /// (no robot of that speed could finish them). Off: `validate` and `run` reject them.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub allow_infeasible_trials: bool,
    /// Where an evaluated quadruped's joint PD gains come from.
    #[serde(default)]
    pub quadruped_gains: TrialGains,
}

/// The joint PD gains of a quadruped in a trial.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TrialGains {
    /// Eq. 2 with v = 1 from the template of the robot's expert group: kp_temp × m_robot / m_temp
    /// (and kd alike), the rule every training embodiment's gains follow. The experts and the
    /// demonstrations never saw other gains.
    #[default]
    Eq2,
    /// The robot file's own `pd_gains` (a vendor's values, tuned for its motors and simulator).
    RobotFile,
}

impl Validate for Evaluation {
    fn validate(&self, v: &mut Validator) {
        for (field, names) in [("methods", &self.methods), ("robots", &self.robots)] {
            v.field(field, |v| {
                v.ensure(!names.is_empty(), || format!("list at least one of the {field} to evaluate"));
                for (i, name) in names.iter().enumerate() {
                    if names[..i].contains(name) {
                        v.index(i, |v| v.error(format!("{name:?} is listed twice")));
                    }
                }
            });
        }
        v.count("trials_per_robot", u64::from(self.trials_per_robot), 10_000_000, "trials per method and robot (the paper runs 3000)");
        v.count("max_steps", u64::from(self.max_steps), 10_000_000, "steps of one trial (the paper stops at 750)");
        v.positive("success_radius", self.success_radius, "m");
    }
}

/// An experiment file: one table of the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// The table's caption.
    pub description: String,
    /// The training pipeline (`experiments/pipelines/`).
    pub pipeline: String,
    /// Root seed; every other seed is derived from it.
    pub seed: u64,
    pub eval: Evaluation,
}

impl Validate for Experiment {
    fn validate(&self, v: &mut Validator) {
        v.field("eval", |v| self.eval.validate(v));
    }
}

/// An experiment with its pipeline inlined; profiles, `XNAV_…` variables and `--set` address its
/// fields (`experts.ppo.iterations`, `eval.trials_per_robot`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    pub description: String,
    pub pipeline: String,
    pub seed: u64,
    pub simulation: Simulation,
    pub unified: UnifiedSpace,
    pub experts: Experts,
    pub demonstrations: Demonstrations,
    pub distillation: Distillation,
    pub eval: Evaluation,
}

/// Top-level fields of [`Settings`] that come from the pipeline file.
pub const PIPELINE_FIELDS: [&str; 5] = ["simulation", "unified", "experts", "demonstrations", "distillation"];

impl Settings {
    pub fn compose(experiment: Experiment, pipeline: Pipeline) -> Self {
        Self {
            description: experiment.description,
            pipeline: experiment.pipeline,
            seed: experiment.seed,
            simulation: pipeline.simulation,
            unified: pipeline.unified,
            experts: pipeline.experts,
            demonstrations: pipeline.demonstrations,
            distillation: pipeline.distillation,
            eval: experiment.eval,
        }
    }

    /// The pipeline part, with the pipeline file's description.
    pub fn pipeline_part(&self, description: String) -> Pipeline {
        Pipeline { description, simulation: self.simulation, unified: self.unified, experts: self.experts.clone(), demonstrations: self.demonstrations, distillation: self.distillation.clone() }
    }
}

impl Validate for Settings {
    fn validate(&self, v: &mut Validator) {
        self.pipeline_part(String::new()).validate(v);
        v.field("eval", |v| {
            self.eval.validate(v);
            v.field("max_steps", |v| v.ensure(self.eval.max_steps >= 1, || "a trial needs at least one step".into()));
        });
    }
}

/// A named set of overrides (`--profile smoke`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    pub description: String,
    /// Dotted [`Settings`] paths and their values; enum values are written as strings.
    pub set: BTreeMap<String, ron::Value>,
    /// Resources for `run --executor slurm`; they change where jobs run, never what they compute.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cluster: Option<Cluster>,
}

/// Slurm resources of a profile (`run --executor slurm`); command-line flags of the same names
/// take precedence.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Cluster {
    /// Partition for every job.
    pub partition: Option<String>,
    /// Partition for the training jobs (experts and policies), e.g. one of GPU nodes.
    pub training_partition: Option<String>,
    pub account: Option<String>,
    /// GPUs per training job (`--gres=gpu:N`).
    pub gpus_per_training: Option<u32>,
    /// CPUs per job (`--cpus-per-task`, and the job's stepping threads).
    pub cpus_per_job: Option<u32>,
    /// Time limit of a training job, in Slurm's format (`4:00:00`).
    pub training_time: Option<String>,
    /// Time limit of every other job.
    pub job_time: Option<String>,
}

impl Validate for Profile {
    fn validate(&self, v: &mut Validator) {
        v.field("set", |v| {
            let keys: Vec<&String> = self.set.keys().collect();
            for key in &keys {
                for other in &keys {
                    if other.len() > key.len() && other.starts_with(key.as_str()) && other[key.len()..].starts_with('.') {
                        v.field(other, |v| v.error(format!("also sets its parent {key:?}; keep one of the two")));
                    }
                }
            }
        });
    }
}
