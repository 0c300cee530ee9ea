//! What an experiment evaluates and how (Section VI): suite, trials, methods, robots, gains.

use super::*;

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
    /// How an evaluated quadruped stands, which is what its joint offsets are about.
    #[serde(default)]
    pub quadruped_stance: TrialStance,
    /// When a timed-out trial (or training episode) counts as `stuck` rather than `timeout`
    /// (default: contact in the last 3 s and under 0.1 m of progress toward the goal over them).
    #[serde(default)]
    pub stuck: crate::task::failure::StuckRule,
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

/// The standing pose and joint ranges of a quadruped in a trial.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TrialStance {
    /// As the template of the robot's expert group stands its samples: its `sampled_stance`
    /// solved on the robot's own legs, within the overlap of the robot's and the template's joint
    /// ranges (`xnav_core::robot::stance`). Every training embodiment stands so; the
    /// locomotion, the experts and the demonstrations never saw another stance.
    #[default]
    Template,
    /// The robot file's own `standing_pose` and joint limits.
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
        v.count(
            "trials_per_robot",
            u64::from(self.trials_per_robot),
            10_000_000,
            "trials per method and robot (the paper runs 3000)",
        );
        v.count("max_steps", u64::from(self.max_steps), 10_000_000, "steps of one trial (the paper stops at 750)");
        v.positive("success_radius", self.success_radius, "m");
        v.field("stuck", |v| {
            v.positive("window", self.stuck.window, "s");
            v.non_negative("min_progress", self.stuck.min_progress, "m");
        });
    }
}
