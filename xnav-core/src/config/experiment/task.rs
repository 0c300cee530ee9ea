//! The task an expert trains on: its reward terms (eq. 3–8), the curriculum (eq. 9) and the
//! privileged height scan.

use super::*;

/// Task reward terms (eq. 4–7), shared by all robots. The constants are Table II's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TaskTerm {
    /// `c1 / (1 + (d_goal / c2)²)` in the last T_r (eq. 5, soft: dense).
    PosSoft {
        /// The weight c1.
        c1: f64,
        /// The distance scale c2 [m].
        c2: f64,
    },
    /// Same form with a small c2 (eq. 5, hard: precise).
    PosHard {
        /// The weight c1.
        c1: f64,
        /// The distance scale c2 [m].
        c2: f64,
    },
    /// `c_fwd · max(ReLU(v_x / v_max) · 1(δ_goal < σ_direct), 1(d_goal < σ_hard))` (eq. 6);
    /// `v_max` [m/s], `sigma_direct` [rad].
    Forward {
        /// The weight c_fwd.
        c_fwd: f64,
        /// The speed that earns the full reward [m/s].
        v_max: f64,
        /// The largest heading error still rewarded [rad].
        sigma_direct: f64,
    },
    /// `c1 / (1 + (‖v‖ / c2)²)` in the last T_r within σ_hard of the goal (eq. 7); c2 [m/s].
    Stand {
        /// The weight c1.
        c1: f64,
        /// The speed scale c2 [m/s].
        c2: f64,
    },
    /// `c_collide · 1(trunk/base touches an obstacle)`.
    Collide {
        /// The weight (negative: a penalty).
        c_collide: f64,
    },
    /// Not in the paper: progress shaping, `weight · (γ Φ(s′) − Φ(s)) / dt` with Φ = −(geodesic
    /// distance to the goal on the field's grid inflated by the robot's footprint). With
    /// `discount` absent γ is the PPO discount and the term is potential-based (Ng, Harada and
    /// Russell 1999: the optimal policy is unchanged). `discount: Some(1.0)` is the plain
    /// decrease in distance (Habitat's PointNav reward), which also rewards ending closer. The
    /// division by dt makes `weight` a reward per m/s of progress, so that with `scale_by_dt`
    /// an episode's sum is `weight` × metres gained.
    Progress {
        /// Reward per m/s of progress.
        weight: f64,
        /// γ of the potential; absent: PPO's discount.
        #[serde(default)]
        discount: Option<f64>,
    },
    /// Not in the paper: `weight` while the planar speed is below `min_speed` [m/s] and the goal
    /// is farther than σ_hard (Rudin et al. 2022's stall penalty: without it a discounted policy
    /// waits and then sprints). `weight` is negative.
    Stall {
        /// The weight (negative: a penalty).
        weight: f64,
        /// Below this planar speed the robot stalls [m/s].
        min_speed: f64,
    },
}

/// Regularisation reward terms (eq. 8 for quadrupeds, action rate for wheeled robots). Each
/// `weight` is the Table II constant, negative for penalties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum RegularizerTerm {
    /// `v_z²` of the trunk.
    LinVelZL2 {
        /// The weight (negative: a penalty).
        weight: f64,
    },
    /// `ω_x² + ω_y²` of the trunk.
    AngVelXyL2 {
        /// The weight (negative: a penalty).
        weight: f64,
    },
    /// `‖τ‖²` over the 12 joints.
    TorquesL2 {
        /// The weight (negative: a penalty).
        weight: f64,
    },
    /// `‖a_t − a_{t−1}‖²`.
    ActionRateL2 {
        /// The weight (negative: a penalty).
        weight: f64,
    },
    /// `‖q̈‖²` over the 12 joints.
    JointAccL2 {
        /// The weight (negative: a penalty).
        weight: f64,
    },
    /// `Σ_f (t_air,f − target)` at each touchdown; `target` [s] (0.5).
    FeetAirTime {
        /// The weight (positive: a reward for long steps).
        weight: f64,
        /// The air time that scores zero [s].
        target: f64,
    },
    /// `‖g_xy‖²` of the projected gravity.
    FlatOrientationL2 {
        /// The weight (negative: a penalty).
        weight: f64,
    },
}

/// The reward function r = r_task + r_reg (eq. 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rewards {
    /// σ_hard: within this distance the goal counts as reached [m] (0.5).
    pub goal_radius: f64,
    /// T_r: the position and stand terms act only in the last T_r of an episode [s] (1.5).
    pub activation_window: f64,
    /// The task terms (eq. 4–7).
    pub task: Vec<TaskTerm>,
    /// The quadrupeds' regularisation terms (eq. 8).
    pub quadruped_regularizers: Vec<RegularizerTerm>,
    /// The wheeled robots' regularisation terms.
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
        for (field, terms) in [
            ("quadruped_regularizers", &self.quadruped_regularizers),
            ("wheeled_regularizers", &self.wheeled_regularizers),
        ] {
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
        v.field("sigma_far", |v| {
            v.ensure(self.sigma_far > self.sigma_close, || {
                format!(
                    "σ_far ({} m) must exceed σ_close ({} m), or no level is stable",
                    self.sigma_far, self.sigma_close
                )
            })
        });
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
