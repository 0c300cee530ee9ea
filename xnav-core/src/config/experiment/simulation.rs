//! How robots are simulated (physics and control rates, joint models) and the unified
//! observation space every robot shares.

use super::*;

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
    /// How articulated robots are simulated.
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
        v.count(
            "internal_pgs_iterations",
            u64::from(self.internal_pgs_iterations),
            1000,
            "PGS iterations per solver iteration",
        );
        v.count(
            "internal_stabilization_iterations",
            u64::from(self.internal_stabilization_iterations),
            1000,
            "stabilization iterations per solver iteration",
        );
        v.non_negative("armature", self.armature, "kg·m²");
        if self.joints == JointModel::Impulse {
            v.field("joint_pd", |v| {
                v.ensure(self.joint_pd == JointPd::SolverMotor, || {
                    "ImplicitSpring needs `joints: Multibody`: impulse joints have no joint coordinates to spring"
                        .into()
                })
            });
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
    /// What a ray reads where the camera sees an obstacle nearer than its `near` limit.
    #[serde(default, skip_serializing_if = "TooClose::is_no_return")]
    pub too_close: TooClose,
}

/// How the laser reads a pixel whose obstacle is nearer than the camera can range.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TooClose {
    /// As if nothing were there: the maximum range, as a camera that reports too close and too
    /// far alike as invalid (a RealSense's 0). A robot pressed against a box then sees free space.
    #[default]
    NoReturn,
    /// The laser's `min_range`: too close is a detection, as ROS REP 117 has it (−Inf) and a ZED
    /// reports it, and the unified laser's 0.2 m minimum (Section IV.B.1) is where it shows.
    MinimumRange,
}

impl TooClose {
    fn is_no_return(&self) -> bool {
        *self == TooClose::NoReturn
    }
}

/// The unified observation and action space shared by all robots (eq. 10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnifiedSpace {
    /// The unified laser scan.
    pub laser: LaserScan,
    /// Past unified actions and proprioceptions in the history (5 ⇒ 5 × (14 + 30) = 220).
    pub history_steps: usize,
    /// Adds the quadruped experts' gait phase (sin, cos of their `action_prior`'s clock; zeros
    /// for wheeled robots) to the unified observation, after the proprioception. Not in the
    /// paper, whose experts have no clock: experts on an open-loop trot (`action_prior`) set joint
    /// targets that are a function of a phase the student cannot otherwise see.
    #[serde(default)]
    pub gait_clock: bool,
    /// A quadruped's unified action is its offset on top of the group's gait prior
    /// (`action_prior`), as an expert's action is, and the prior is added under a student's
    /// actions too: the student learns the steering, not the oscillator. Not in the paper, whose
    /// experts have no prior; off, a demonstration records the whole joint target (the prior
    /// folded in) and a student sets it alone.
    #[serde(default)]
    pub actions_on_gait_prior: bool,
}

impl Validate for UnifiedSpace {
    fn validate(&self, v: &mut Validator) {
        v.field("laser", |v| {
            v.count(
                "rays",
                self.laser.rays as u64,
                65_536,
                "every ray is cast and fed to the network each step (the paper uses 128)",
            );
            v.field("fov", |v| {
                v.ensure(self.laser.fov > 0.0 && self.laser.fov < std::f64::consts::TAU, || {
                    format!("must lie in (0, 2π) rad, got {}", self.laser.fov)
                })
            });
            v.non_negative("min_range", self.laser.min_range, "m");
            v.positive("obstacle_min_height", self.laser.obstacle_min_height, "m");
            v.field("max_range", |v| {
                v.ensure(self.laser.max_range > self.laser.min_range, || {
                    format!("must exceed min_range ({} m), got {} m", self.laser.min_range, self.laser.max_range)
                })
            });
        });
        v.count(
            "history_steps",
            self.history_steps as u64,
            10_000,
            "every step of history is stored and fed to the network",
        );
    }
}
