//! Stage 1: the experts, their PPO settings, rewards, curriculum, terminations and height scan.

use super::*;

/// One expert: a group and the template its embodiments are sampled from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertSpec {
    /// The robot group it drives.
    pub group: RobotGroup,
    /// A robot template name (`template_small_quadruped`).
    pub template: String,
    /// The grid levels on which the trained expert is scored (its `summary.json`).
    pub eval_levels: Vec<u32>,
    /// A periodic joint-target pattern the expert's actions are added to (quadrupeds only;
    /// absent: the actions alone set the targets).
    #[serde(default)]
    pub action_prior: Option<ActionPrior>,
    /// How the privileged controller follows its shortest path (wheeled robots only): it drives
    /// the Planner row and is what a warm start and the imitation term copy. Absent: the
    /// original corner chaser, which drives at `min(0.8 × distance to the next corner, limit)`
    /// and stops to turn past 0.6 rad (kept for the experts trained with it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path_tracker: Option<PathTracker>,
    /// Not in the paper: a share of the training episodes whose start and goal follow the
    /// evaluation's rule instead of the grid's `start_goal` (anywhere in the field, a geodesic
    /// length in a range, the straight line blocked in a share of them), so that the expert
    /// meets during training the pairs it is tested on. Absent: every episode takes the grid's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trial_pairs: Option<TrainingPairs>,
    /// This group's observation terms in place of `experts.observations` (absent: those).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observations: Option<Vec<ObservationTerm>>,
    /// This group's training episode length T [s] in place of `experts.episode_length` (absent:
    /// that one). Not in the paper: a base drawn with a low speed limit needs longer than the
    /// paper's 8 s for the trials' longest paths.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episode_length: Option<f64>,
    /// What a wheeled expert's two outputs mean (wheeled groups only).
    #[serde(default, skip_serializing_if = "WheeledActions::is_share_of_limits")]
    pub wheeled_actions: WheeledActions,
    /// A quadruped expert that navigates on its group's learned locomotion (Isaac Lab's
    /// hierarchical navigation): its two outputs are a forward speed and a yaw rate, and the
    /// group's locomotion policy (`xnav-bench train locomotion`) turns them into the 12 joint
    /// targets the robot steps with and the demonstrations record. No gait prior is under them.
    /// Every environment of the group, a trial of any method included, then runs on the
    /// locomotion section's `simulation`, the physics that policy learned on. Absent: the
    /// expert outputs joint targets itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learned_locomotion: Option<LocomotionCommands>,
}

/// The velocity commands a navigation expert gives its group's locomotion policy: its outputs
/// are clipped to a forward speed in `[0, speed]` and a yaw rate within `±yaw_rate`; the
/// privileged controller that warm-starts it (the group's `path_tracker`) plans within the same
/// limits and these accelerations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocomotionCommands {
    /// The fastest forward command [m/s]; within the locomotion's command range.
    pub speed: f64,
    /// The fastest yaw-rate command [rad/s].
    pub yaw_rate: f64,
    /// How fast the controller's forward command may change [m/s²].
    pub linear_acceleration: f64,
    /// How fast the controller's yaw-rate command may change [rad/s²].
    pub angular_acceleration: f64,
}

impl LocomotionCommands {
    /// The limits the path tracker plans its commands within.
    pub fn limits(&self) -> crate::config::robot::VelocityLimits {
        crate::config::robot::VelocityLimits {
            linear: self.speed,
            angular: self.yaw_rate,
            linear_acceleration: self.linear_acceleration,
            angular_acceleration: self.angular_acceleration,
        }
    }

    /// Each limit is positive.
    pub(crate) fn validate(&self, v: &mut Validator) {
        for (name, value, unit) in [
            ("speed", self.speed, "m/s"),
            ("yaw_rate", self.yaw_rate, "rad/s"),
            ("linear_acceleration", self.linear_acceleration, "m/s²"),
            ("angular_acceleration", self.angular_acceleration, "rad/s²"),
        ] {
            v.positive(name, value, unit);
        }
    }
}

/// What a wheeled expert's network outputs: the forward and yaw command as a share of the
/// robot's limits, or in m/s and rad/s as the paper writes the wheeled action ("the target linear
/// and angular velocity"), clipped by the robot's own limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum WheeledActions {
    /// ±1 is the robot's full range (the experts trained until 2026-12-23): the same output
    /// drives a robot of twice the speed limit twice as fast.
    #[default]
    ShareOfLimits,
    /// The command itself [m/s, rad/s]; the base's limits clip it.
    Velocity,
}

impl WheeledActions {
    fn is_share_of_limits(&self) -> bool {
        *self == WheeledActions::ShareOfLimits
    }
}

/// The evaluation's start/goal rule, mixed into an expert's training episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingPairs {
    /// The share of episodes drawn by this rule; the others keep the grid's pairs.
    pub share: f64,
    /// The shortest path's length [m], planned for the episode's embodiment's circumscribed
    /// footprint (so that it can turn anywhere on the path).
    pub geodesic: Range,
    /// Where start and goal lie.
    pub placement: crate::config::environment::PairPlacement,
    /// The share of these episodes whose straight start-goal line is blocked.
    pub blocked_share: f64,
}

/// A path tracker for the privileged controller of wheeled robots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PathTracker {
    /// Regulated pure pursuit (Macenski et al. 2023; ROS 2 Nav2's
    /// `nav2_regulated_pure_pursuit_controller`) at the robot's own speed and acceleration
    /// limits, on a shortest path planned for its circumscribed radius plus a margin, replanned
    /// after backing up when it makes no progress (`crate::task::pursuit`).
    RegulatedPurePursuit(RegulatedPurePursuit),
}

/// Regulated pure pursuit's parameters; a field left out takes its default, in brackets: Nav2's
/// (`parameter_handler.cpp`) unless marked ours.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegulatedPurePursuit {
    /// The lookahead distance is the speed × this, clamped to the two below [s] (1.5).
    pub lookahead_time: f64,
    /// [m] (0.3)
    pub min_lookahead: f64,
    /// [m] (0.9)
    pub max_lookahead: f64,
    /// Beyond this bearing of the lookahead point the robot turns in place [rad] (0.785).
    pub rotate_to_heading_min_angle: f64,
    /// Below this turning radius the speed scales with the radius [m] (0.9).
    pub regulated_min_radius: f64,
    /// The regulated speed never drops below this [m/s] (0.25); capped at the robot's limit.
    pub regulated_min_speed: f64,
    /// Closer than this to an obstacle (from the footprint's edge) the speed scales with the
    /// distance [m] (0.6).
    pub cost_scaling_dist: f64,
    /// The proximity scaling's gain (1.0).
    pub cost_scaling_gain: f64,
    /// Within this path length of the goal the speed scales with it [m] (0.6).
    pub approach_dist: f64,
    /// The approach never slows below this [m/s] (0.05).
    pub min_approach_speed: f64,
    /// The robot stops this close to the goal [m] (ours: 0.25, Nav2's goal checker's default).
    pub goal_tolerance: f64,
    /// The path keeps this much more than the circumscribed radius from obstacles where it can
    /// [m] (ours: 0.1; Nav2 plans on an inflated costmap).
    pub footprint_margin: f64,
    /// Less than 0.1 m of progress along the path over this long starts a recovery [s] (ours: 3).
    pub no_progress_time: f64,
    /// The recovery backs up for this long, then replans [s] (ours: 1; Nav2's backup behaviour).
    pub backup_time: f64,
}

impl Validate for PathTracker {
    fn validate(&self, v: &mut Validator) {
        let PathTracker::RegulatedPurePursuit(p) = self;
        for (name, value, unit) in [
            ("lookahead_time", p.lookahead_time, "s"),
            ("min_lookahead", p.min_lookahead, "m"),
            ("rotate_to_heading_min_angle", p.rotate_to_heading_min_angle, "rad"),
            ("regulated_min_radius", p.regulated_min_radius, "m"),
            ("cost_scaling_dist", p.cost_scaling_dist, "m"),
            ("approach_dist", p.approach_dist, "m"),
            ("goal_tolerance", p.goal_tolerance, "m"),
            ("no_progress_time", p.no_progress_time, "s"),
        ] {
            v.positive(name, value, unit);
        }
        for (name, value, unit) in [
            ("regulated_min_speed", p.regulated_min_speed, "m/s"),
            ("cost_scaling_gain", p.cost_scaling_gain, ""),
            ("min_approach_speed", p.min_approach_speed, "m/s"),
            ("footprint_margin", p.footprint_margin, "m"),
            ("backup_time", p.backup_time, "s"),
        ] {
            v.non_negative(name, value, unit);
        }
        v.field("max_lookahead", |v| {
            v.ensure(p.max_lookahead >= p.min_lookahead, || {
                format!("must be at least min_lookahead ({} m), got {} m", p.min_lookahead, p.max_lookahead)
            })
        });
    }
}

impl Default for RegulatedPurePursuit {
    fn default() -> Self {
        Self {
            lookahead_time: 1.5,
            min_lookahead: 0.3,
            max_lookahead: 0.9,
            rotate_to_heading_min_angle: 0.785,
            regulated_min_radius: 0.9,
            regulated_min_speed: 0.25,
            cost_scaling_dist: 0.6,
            cost_scaling_gain: 1.0,
            approach_dist: 0.6,
            min_approach_speed: 0.05,
            goal_tolerance: 0.25,
            footprint_margin: 0.1,
            no_progress_time: 3.0,
            backup_time: 1.0,
        }
    }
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
    /// One expert per group.
    pub groups: Vec<ExpertSpec>,
    /// The training grid (an environment name).
    pub grid: String,
    /// Episode length T [s] (8).
    pub episode_length: f64,
    /// PPO's hyperparameters, shared, with per-group changes.
    pub ppo: Ppo,
    /// The reward terms (eq. 3–8).
    pub rewards: Rewards,
    /// The game-inspired curriculum (eq. 9).
    pub curriculum: Curriculum,
    /// The privileged height scan.
    pub height_scan: HeightScan,
    /// Episodes per level of an expert's final evaluation.
    pub eval_episodes_per_level: usize,
    /// What ends a quadruped's training episode, and its evaluation trial, as a fall; any one
    /// of them does. Wheeled robots do not fall. When absent: the trunk touching the ground or
    /// tilting past 60° (the paper's Isaac Lab terminations).
    #[serde(default = "default_terminations", skip_serializing_if = "is_default_terminations")]
    pub terminations: Vec<Termination>,
    /// The expert's privileged observation, term by term in this order; one list gives both
    /// the layout (`task::env::terms::expert_layout`) and what the environment writes. When
    /// absent: Section IV.A.1's `[a, o_prio, l_g, λ, o_embod, o_scan]`, then the gait phase.
    #[serde(default = "default_observations", skip_serializing_if = "is_default_observations")]
    pub observations: Vec<ObservationTerm>,
}

/// One part of an expert's privileged observation (Section IV.A.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObservationTerm {
    /// a: the previous action (12 joint offsets, or a forward and a yaw velocity).
    LastAction,
    /// o_prio: trunk velocity, projected gravity, joint positions (from standing) and joint
    /// velocities of a quadruped; the forward and yaw velocity of a wheeled base.
    Proprioception,
    /// l_g: the goal in the robot's heading frame (x, y) [m].
    Goal,
    /// λ: the share of the episode still left, from 1 to 0.
    TimeLeft,
    /// o_embod: the embodiment's sizes and masses.
    Embodiment,
    /// o_scan: the privileged height scan (`height_scan`).
    HeightScan,
    /// The gait prior's phase (sin, cos); only a group with an `action_prior` has it.
    GaitPhase,
    /// Not in the paper: the height scan's points as heights above the ground beneath the base
    /// (`HeightScan` measures them down from the base, so a base twice as low reads every point
    /// differently): the same numbers for robots of every height.
    HeightScanAboveGround,
    /// Not in the paper: a wheeled base's speed and acceleration limits (linear, angular,
    /// linear acceleration, angular acceleration) [m/s, rad/s, m/s², rad/s²]; quadrupeds have
    /// none.
    DriveLimits,
    /// Not in the paper: two points of the shortest path to the goal, 0.5 m and 1.5 m along it
    /// from the robot, in its heading frame (x, y each) [m], on a path planned for the robot's
    /// circumscribed footprint plus 0.1 m: the simulator's route, as privileged as the height
    /// scan, so that the expert need not find its way out of a dead end by itself.
    PathAhead,
}

impl ObservationTerm {
    /// Every term, in declaration order.
    pub const ALL: [ObservationTerm; 10] = {
        use ObservationTerm::*;
        [
            LastAction,
            Proprioception,
            Goal,
            TimeLeft,
            Embodiment,
            HeightScan,
            GaitPhase,
            HeightScanAboveGround,
            DriveLimits,
            PathAhead,
        ]
    };

    /// The term's slice name in layouts and datasets.
    pub fn name(self) -> &'static str {
        match self {
            ObservationTerm::LastAction => "last_action",
            ObservationTerm::Proprioception => "proprioception",
            ObservationTerm::Goal => "goal",
            ObservationTerm::TimeLeft => "time_left",
            ObservationTerm::Embodiment => "embodiment",
            ObservationTerm::HeightScan => "height_scan",
            ObservationTerm::GaitPhase => "gait_phase",
            ObservationTerm::HeightScanAboveGround => "height_scan_above_ground",
            ObservationTerm::DriveLimits => "drive_limits",
            ObservationTerm::PathAhead => "path_ahead",
        }
    }
}

/// The paper's observation terms (Section IV.A.1), then the gait phase.
pub fn default_observations() -> Vec<ObservationTerm> {
    use ObservationTerm::*;
    vec![LastAction, Proprioception, Goal, TimeLeft, Embodiment, HeightScan, GaitPhase]
}

fn is_default_observations(terms: &Vec<ObservationTerm>) -> bool {
    *terms == default_observations()
}

fn check_observation_terms(v: &mut Validator, terms: &[ObservationTerm]) {
    v.ensure(!terms.is_empty(), || "name at least one term".into());
    for (i, term) in terms.iter().enumerate() {
        if terms[..i].contains(term) {
            v.index(i, |v| v.error(format!("{term:?} is listed twice; keep one")));
        }
    }
}

/// One condition that ends a quadruped's episode as a fall (`xnav_core::task::terminations`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Termination {
    /// The trunk (the base link) touches the ground.
    TrunkContact,
    /// The trunk's up axis leans more than `max_degrees` from the world's.
    Tilt {
        /// The largest lean that is not a fall [°].
        max_degrees: f64,
    },
}

/// The paper's fall rules: the trunk touches the ground, or tilts past 60°.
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

    /// The evaluation-rule pairs `group`'s expert trains on, if it declares them.
    pub fn trial_pairs(&self, group: RobotGroup) -> Option<TrainingPairs> {
        self.groups.iter().find(|g| g.group == group).and_then(|g| g.trial_pairs)
    }

    /// `group`'s observation terms: its own list, or `observations`.
    pub fn observations_of(&self, group: RobotGroup) -> &[ObservationTerm] {
        self.groups
            .iter()
            .find(|g| g.group == group)
            .and_then(|g| g.observations.as_deref())
            .unwrap_or(&self.observations)
    }

    /// `group`'s training episode length T [s]: its own, or `episode_length`.
    pub fn episode_length_of(&self, group: RobotGroup) -> f64 {
        self.groups.iter().find(|g| g.group == group).and_then(|g| g.episode_length).unwrap_or(self.episode_length)
    }

    /// What `group`'s expert outputs mean for a wheeled robot.
    pub fn wheeled_actions_of(&self, group: RobotGroup) -> WheeledActions {
        self.groups.iter().find(|g| g.group == group).map_or(WheeledActions::default(), |g| g.wheeled_actions)
    }

    /// The path tracker `group`'s privileged controller uses, if it declares one.
    pub fn path_tracker(&self, group: RobotGroup) -> Option<PathTracker> {
        self.groups.iter().find(|g| g.group == group).and_then(|g| g.path_tracker)
    }

    /// The commands `group`'s expert gives its learned locomotion, if it navigates on one.
    pub fn learned_locomotion(&self, group: RobotGroup) -> Option<LocomotionCommands> {
        self.groups.iter().find(|g| g.group == group).and_then(|g| g.learned_locomotion)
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
                    v.field("eval_levels", |v| {
                        v.ensure(!g.eval_levels.is_empty(), || "name at least one level".into())
                    });
                    if let Some(prior) = g.action_prior {
                        v.field("action_prior", |v| {
                            v.ensure(g.group.kind() == crate::config::robot::RobotKind::Quadruped, || {
                                "only quadrupeds take a gait prior".into()
                            });
                            v.positive("frequency", prior.frequency(), "Hz");
                            if let ActionPrior::FootTrot { stride, clearance, .. } = prior {
                                v.non_negative("stride", stride, "m");
                                v.non_negative("clearance", clearance, "m");
                            }
                        });
                    }
                    if let Some(pairs) = g.trial_pairs {
                        v.field("trial_pairs", |v| {
                            v.field("share", |v| {
                                v.ensure((0.0..=1.0).contains(&pairs.share), || {
                                    format!("a share lies in [0, 1], got {}", pairs.share)
                                })
                            });
                            v.field("blocked_share", |v| {
                                v.ensure((0.0..=1.0).contains(&pairs.blocked_share), || {
                                    format!("a share lies in [0, 1], got {}", pairs.blocked_share)
                                })
                            });
                            v.field("geodesic", |v| pairs.geodesic.check(v, "m", true));
                        });
                    }
                    if let Some(length) = g.episode_length {
                        v.positive("episode_length", length, "s");
                        v.field("episode_length", |v| {
                            v.ensure(length <= 3600.0, || format!("must be at most 3600 s, got {length}"));
                            v.ensure(self.rewards.activation_window <= length, || {
                                format!(
                                    "T_r ({} s) must not exceed the episode length T ({length} s)",
                                    self.rewards.activation_window
                                )
                            });
                        });
                    }
                    if g.wheeled_actions != WheeledActions::ShareOfLimits {
                        v.field("wheeled_actions", |v| {
                            v.ensure(g.group.kind() == crate::config::robot::RobotKind::Wheeled, || {
                                "only wheeled experts output velocities; remove it".into()
                            })
                        });
                    }
                    if let Some(terms) = &g.observations {
                        v.field("observations", |v| check_observation_terms(v, terms));
                    }
                    if let Some(tracker) = g.path_tracker {
                        v.field("path_tracker", |v| {
                            v.ensure(
                                g.group.kind() == crate::config::robot::RobotKind::Wheeled
                                    || g.learned_locomotion.is_some(),
                                || {
                                    "only wheeled robots and quadrupeds on learned_locomotion take a path tracker \
                                     (a gait prior is steered)"
                                        .into()
                                },
                            );
                            tracker.validate(v);
                        });
                    }
                    if let Some(commands) = g.learned_locomotion {
                        v.field("learned_locomotion", |v| {
                            v.ensure(g.group.kind() == crate::config::robot::RobotKind::Quadruped, || {
                                "only quadruped groups (SmallQuad, LargeQuad) walk on a locomotion policy".into()
                            });
                            v.ensure(g.action_prior.is_none(), || {
                                "the locomotion policy sets the joint targets; remove the group's action_prior".into()
                            });
                            v.ensure(g.path_tracker.is_some(), || {
                                "needs the group's `path_tracker`, the controller that warm-starts the expert and \
                                 drives its reference scores"
                                    .into()
                            });
                            v.ensure(!self.ppo.for_group(g.group).residual_to_controller, || {
                                "the commands are not a residual: set the group's residual_to_controller to false"
                                    .into()
                            });
                            commands.validate(v);
                        });
                    }
                });
            }
        });
        v.positive("episode_length", self.episode_length, "s");
        v.field("episode_length", |v| {
            v.ensure(self.episode_length <= 3600.0, || {
                format!(
                    "must be at most 3600 s, got {}: one episode of simulated time (the paper's last 20 s)",
                    self.episode_length
                )
            });
        });
        v.field("ppo", |v| self.ppo.validate(v));
        v.field("rewards", |v| {
            self.rewards.validate(v);
            v.field("activation_window", |v| {
                v.ensure(self.rewards.activation_window <= self.episode_length, || {
                    format!(
                        "T_r ({} s) must not exceed the episode length T ({} s)",
                        self.rewards.activation_window, self.episode_length
                    )
                })
            });
        });
        v.field("curriculum", |v| self.curriculum.validate(v));
        v.field("height_scan", |v| self.height_scan.validate(v));
        v.at_least_one("eval_episodes_per_level", self.eval_episodes_per_level as u64);
        v.field("observations", |v| check_observation_terms(v, &self.observations));
        v.field("terminations", |v| {
            for (i, t) in self.terminations.iter().enumerate() {
                if let Termination::Tilt { max_degrees } = *t {
                    v.index(i, |v| {
                        v.field("max_degrees", |v| {
                            v.ensure(max_degrees > 0.0 && max_degrees <= 180.0, || {
                                format!("must lie in (0, 180], got {max_degrees}")
                            })
                        })
                    });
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
    /// PPO iterations (4000).
    pub iterations: usize,
    /// Adam's initial learning rate (1e-3).
    pub learning_rate: f64,
    /// The actor's hidden layer widths.
    pub actor_hidden: Vec<usize>,
    /// The critic's hidden layer widths.
    pub critic_hidden: Vec<usize>,
    /// Discount γ.
    pub gamma: f64,
    /// GAE λ.
    pub gae_lambda: f64,
    /// PPO's clip range ε (0.2).
    pub clip_ratio: f64,
    /// Passes over each batch.
    pub learning_epochs: usize,
    /// Minibatches per pass.
    pub minibatches: usize,
    /// Weight of the value loss.
    pub value_loss_coef: f64,
    /// Weight of the entropy bonus.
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
    /// The group's `num_envs`.
    #[serde(default)]
    pub num_envs: Option<usize>,
    /// The group's `steps_per_env`.
    #[serde(default)]
    pub steps_per_env: Option<usize>,
    /// The group's `iterations`.
    #[serde(default)]
    pub iterations: Option<usize>,
    /// The group's initial action noise (standard deviation).
    #[serde(default)]
    pub init_noise_std: Option<f64>,
    /// Train at this fixed rate, without the KL-adaptive schedule.
    #[serde(default)]
    pub fixed_learning_rate: Option<f64>,
    /// A warm start from the privileged controller.
    #[serde(default)]
    pub warm_start: Option<WarmStart>,
    /// The expert's action is a residual on the privileged controller's.
    #[serde(default)]
    pub residual_to_controller: Option<bool>,
}

/// A warm start from the privileged scripted controller (`goal_seeking`): it drives every
/// training environment for `steps_per_env` control steps, then the actor's mean is regressed
/// onto its actions and the critic onto its discounted returns for `epochs` passes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WarmStart {
    /// Control steps per environment the controller drives.
    pub steps_per_env: usize,
    /// Regression passes.
    pub epochs: usize,
    /// Adam's learning rate of the regression.
    pub learning_rate: f64,
    /// Samples per regression batch.
    pub batch_size: usize,
    /// During PPO, the actor's mean is also pulled toward the controller's action at the states
    /// the learner itself visits (DAgger's labels, Ross et al. 2011), with this weight on the
    /// mean squared distance, decaying linearly to 0 over `imitation_iterations`. 0: PPO alone
    /// after the warm start.
    #[serde(default)]
    pub imitation_coef: f64,
    /// Iterations over which `imitation_coef` decays to 0.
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
        v.count(
            "num_envs",
            self.num_envs as u64,
            1 << 20,
            "every environment is a physics world in memory (the paper uses 4096)",
        );
        v.count(
            "steps_per_env",
            self.steps_per_env as u64,
            1 << 20,
            "the rollout buffer holds num_envs × steps_per_env observations",
        );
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
            v.ensure(self.minibatches <= self.batch_size(), || {
                format!(
                    "{} minibatches cannot split a batch of {} samples (num_envs × steps_per_env)",
                    self.minibatches,
                    self.batch_size()
                )
            })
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
