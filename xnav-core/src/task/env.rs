//! One navigation environment of an expert group (Section IV.A): a sampled embodiment in a
//! curriculum subfield, stepped at the control rate, with the privileged observation, the reward
//! terms and episode bookkeeping; and many of them stepped at once on all cores.
//!
//! Episodes last T; a timeout is distinguished from a failure (a fall: by default the trunk
//! touches the ground or tilts past 60°, `experts.terminations`). Success is ending within σ_hard of the goal. At each reset the
//! curriculum of eq. 9 moves the environment's level, the column and the embodiment are drawn
//! anew, and the world is rebuilt.

use glam::{DQuat, DVec3};

use super::curriculum::next_level;
use super::layout::expert_layout;
use super::rewards::{StepContext, step_rewards_into};
use crate::config::environment::TrainingGrid;
use crate::config::experiment::{ActionPrior, RegularizerTerm, Settings};
use crate::config::robot::{RobotFile, RobotGroup, RobotKind};
use crate::rng::{Rng, derive};
use crate::robot::model::{Actuation, RobotModel};
use crate::robot::sample::{sample_quadruped, sample_wheeled};
use crate::sim::sensors::height_scan_into;
use crate::sim::{RobotSim, new_world, scene::add_field};
use crate::world::field::{Field, training_subfield};

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Ending {
    /// Ran the full episode length (bootstrapping continues through it).
    Timeout,
    /// The robot fell.
    Fell,
    /// The simulation left physical behaviour (a non-finite state, an impossible speed, or a
    /// failure inside the physics engine): a failure, and the episode starts anew.
    Diverged,
}

impl Ending {
    /// The name trial records and reports use (`termination`).
    pub fn name(self) -> &'static str {
        match self {
            Ending::Timeout => "timeout",
            Ending::Fell => "fell",
            Ending::Diverged => "diverged",
        }
    }
}

/// A finished episode.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeReport {
    pub env: usize,
    pub level: u32,
    pub ending: Ending,
    pub success: bool,
    pub final_goal_distance: f64,
    pub steps: usize,
    pub total_return: f64,
    /// Per reward term, its sum over the episode, in the order of [`NavEnv::term_names`].
    pub term_sums: Vec<f64>,
    /// Mean forward speed toward the goal [m/s]: the start-to-goal distance covered over time.
    pub progress_speed: f64,
    /// The same speed until the goal was first reached [m/s]: the distance covered by then over
    /// the time it took (equal to `progress_speed` when the goal was never reached). A robot
    /// that arrives early and then stands still keeps the speed it travelled at.
    pub speed_to_goal: f64,
    pub collisions: usize,
    /// Planar distance the base travelled [m] (SPL's ρ).
    pub path_length: f64,
}

/// One evaluation trial (Section VI.A): a fixed robot, not a template sample, in a given field
/// from its start to its goal, for at most `max_steps` control steps; success is ending within
/// `success_radius` of the goal.
#[derive(Debug, Clone)]
pub struct TrialSetup {
    pub robot: String,
    pub model: RobotModel,
    pub field: Field,
    pub max_steps: usize,
    pub success_radius: f64,
    /// A house's walls and furniture in the field's coordinates (Table IV); `None` in an
    /// obstacle field.
    pub mesh: Option<std::sync::Arc<crate::world::mesh::TriMesh>>,
    /// The house's walls and furniture as an occupancy grid, for the privileged controller's
    /// shortest path (a field's obstacles are in `field`).
    pub walls: Option<std::sync::Arc<crate::world::paths::Occupancy>>,
    /// The robot's embodiment parameters for an expert's observation (empty for a student).
    pub embodiment: Vec<f64>,
}

/// One environment.
pub struct NavEnv {
    pub index: usize,
    group: RobotGroup,
    template_name: String,
    template: RobotFile,
    grid: TrainingGrid,
    settings: Settings,
    seed: u64,
    episode: u64,
    pub level: u32,
    sim: RobotSim,
    field: Field,
    embodiment: Vec<f64>,
    embodiment_id: u64,
    step: usize,
    last_action: Vec<f64>,
    previous_joint_velocity: Vec<f64>,
    air_time: [f64; 4],
    was_in_contact: [bool; 4],
    term_sums: Vec<f64>,
    collisions: usize,
    regularizers: Vec<RegularizerTerm>,
    start_distance: f64,
    /// The shortest path's corners, for the scripted goal-seeking controller.
    plan: Vec<(f64, f64)>,
    /// The last `history_steps` unified (action, proprioception) pairs, newest last.
    history: std::collections::VecDeque<Vec<f32>>,
    /// This step's reward per term (reused every step).
    step_terms: Vec<f64>,
    /// The last height scan, where `height_scan.every` > 1 (see [`Self::hold_height_scan_if_due`]).
    held_height_scan: Vec<f32>,
    /// Set for an evaluation trial: every episode is that trial.
    trial: Option<Box<TrialSetup>>,
    path_length: f64,
    last_planar: (f64, f64),
    /// A level the curriculum may not move (evaluation at stated levels).
    fixed_level: Option<u32>,
    /// The expert's gait prior, if its group declares one and the actions are an expert's.
    prior: Option<ActionPrior>,
    /// Geodesic distance to the goal over the episode's field, when a reward term needs it.
    potential: Option<crate::world::paths::DistanceField>,
    /// The geodesic distance at the previous step [m].
    geodesic: f64,
    /// The step this episode's clock started at (see [`Self::start_late`]) and every command
    /// applied since: with the level and the episode count, all that replays the episode
    /// exactly (a checkpoint saves them, so resuming does not restart any episode).
    episode_start_step: usize,
    episode_commands: Vec<Vec<f64>>,
    /// The first step this episode was within the success radius, and the distance then.
    arrival: Option<(usize, f64)>,
    /// The scripted controller's quadruped gains.
    gains: GoalSeekingGains,
    /// The expert's raw action is a residual on the scripted controller's
    /// (`experts.ppo.residual_to_controller`; never for a trial's student).
    residual_to_controller: bool,
}

/// Gains of the privileged controller's quadruped layer ([`NavEnv::goal_seeking_action`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalSeekingGains {
    /// Side-to-side stride difference per rad of bearing.
    pub turn: f64,
    /// The bearing [rad] at which the stride has shrunk to zero (turning on the spot).
    pub stride_cutoff: f64,
    /// Leg extension [rad of knee] per unit of tilt (the projected gravity's x or y): legs on
    /// the lower side extend, on the higher side flex.
    pub attitude: f64,
    /// Leg extension [rad of knee] per rad/s of roll or pitch rate.
    pub attitude_rate: f64,
    /// Forward shift of the feet [m] per m/s of forward speed above the stride's (a foot-space
    /// prior only).
    pub speed: f64,
    /// Leftward shift of the feet [m] per m/s of leftward speed (a foot-space prior only).
    pub side_speed: f64,
}

impl Default for GoalSeekingGains {
    fn default() -> Self {
        Self { turn: 1.5, stride_cutoff: 1.2, attitude: 0.0, attitude_rate: 0.0, speed: 0.1, side_speed: 0.0 }
    }
}

/// Where an environment stands inside its episode, enough to rebuild it exactly.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeProgress {
    pub start_step: usize,
    pub commands: Vec<Vec<f64>>,
}

impl NavEnv {
    pub fn new(settings: &Settings, grid: &TrainingGrid, group: RobotGroup, template_name: &str, template: &RobotFile, index: usize, seed: u64) -> Self {
        Self::with_trial(settings, grid, group, template_name, template, index, seed, None)
    }

    #[allow(clippy::too_many_arguments)]
    fn with_trial(settings: &Settings, grid: &TrainingGrid, group: RobotGroup, template_name: &str, template: &RobotFile, index: usize, seed: u64, trial: Option<Box<TrialSetup>>) -> Self {
        let regularizers = match group.kind() {
            RobotKind::Quadruped => settings.experts.rewards.quadruped_regularizers.clone(),
            RobotKind::Wheeled => settings.experts.rewards.wheeled_regularizers.clone(),
        };
        let (model, embodiment, embodiment_id) = match &trial {
            Some(t) => (t.model.clone(), Vec::new(), 0),
            None => embodiment(template_name, template, seed, index, 0),
        };
        let field = training_subfield(grid, settings.experts.curriculum.start_level, 0, 0, false);
        let sim = build(settings, &field, model);
        let mut env = Self {
            index,
            group,
            template_name: template_name.into(),
            template: template.clone(),
            grid: grid.clone(),
            settings: settings.clone(),
            seed,
            episode: 0,
            level: settings.experts.curriculum.start_level.min(grid.levels - 1),
            sim,
            field,
            embodiment,
            embodiment_id,
            step: 0,
            last_action: Vec::new(),
            previous_joint_velocity: Vec::new(),
            air_time: [0.0; 4],
            was_in_contact: [true; 4],
            term_sums: Vec::new(),
            collisions: 0,
            regularizers,
            start_distance: 0.0,
            plan: Vec::new(),
            history: std::collections::VecDeque::new(),
            step_terms: Vec::new(),
            held_height_scan: Vec::new(),
            fixed_level: None,
            prior: if trial.is_some() { None } else { settings.experts.action_prior(group) },
            trial,
            path_length: 0.0,
            last_planar: (0.0, 0.0),
            potential: None,
            geodesic: 0.0,
            episode_start_step: 0,
            episode_commands: Vec::new(),
            arrival: None,
            gains: GoalSeekingGains::default(),
            residual_to_controller: false,
        };
        env.residual_to_controller = env.trial.is_none() && settings.experts.ppo.for_group(group).residual_to_controller;
        env.reset();
        env
    }

    /// An environment whose every episode is `trial`; `group` gives the robot's kind (a
    /// student needs nothing else of it) and the actions are a student's (no gait prior).
    pub fn for_trial(settings: &Settings, grid: &TrainingGrid, group: RobotGroup, robot_file: &RobotFile, trial: TrialSetup, index: usize) -> Self {
        let name = trial.robot.clone();
        Self::with_trial(settings, grid, group, &name, robot_file, index, 0, Some(Box::new(trial)))
    }

    /// Makes a trial's actions an expert's (or its controller's): the group's gait prior, the
    /// residual on the controller if the expert was trained so, and `robot_file`'s embodiment
    /// parameters in the privileged observation.
    pub fn drive_as_expert(&mut self, robot_file: &RobotFile, residual_to_controller: bool) {
        self.prior = self.settings.experts.action_prior(self.group);
        self.residual_to_controller = residual_to_controller;
        let params = fixed_embodiment(robot_file, &self.sim.model);
        if let Some(trial) = self.trial.as_mut() {
            trial.embodiment = params;
        }
        self.reset();
    }

    /// Names of the reward terms, in the order of `term_sums`.
    pub fn term_names(&self) -> Vec<&'static str> {
        self.settings.experts.rewards.task.iter().map(|t| t.name()).chain(self.regularizers.iter().map(|r| r.name())).collect()
    }

    pub fn kind(&self) -> RobotKind {
        self.group.kind()
    }

    pub fn field(&self) -> &Field {
        &self.field
    }

    /// Forces the level of the next episodes (for inspection; training uses the curriculum).
    pub fn set_level(&mut self, level: u32) {
        self.level = level.min(self.grid.levels - 1);
        self.reset();
    }

    /// Holds the level at `level` (the curriculum no longer moves it), or releases it.
    pub fn fix_level(&mut self, level: Option<u32>) {
        self.fixed_level = level.map(|l| l.min(self.grid.levels - 1));
        if let Some(l) = self.fixed_level {
            self.level = l;
            self.reset();
        }
    }

    /// Whether actions are offsets on top of the group's gait prior (an expert's, the default)
    /// or the final joint targets alone (a student's: `false`).
    pub fn use_gait_prior(&mut self, on: bool) {
        self.prior = if on { self.settings.experts.action_prior(self.group) } else { None };
    }

    pub fn gait_prior(&self) -> Option<ActionPrior> {
        self.prior
    }

    /// Starts the current episode's clock `steps` control steps in, so that environments that
    /// began together do not all end together (legged_gym's `init_at_random_ep_len`): a batch
    /// then mixes every phase of the episode, including its final reward window.
    pub fn start_late(&mut self, steps: usize) {
        self.step = steps.min(self.episode_steps().saturating_sub(1));
        self.episode_start_step = self.step;
    }

    /// This episode so far: its starting step and the commands applied since.
    pub fn episode_progress(&self) -> EpisodeProgress {
        EpisodeProgress { start_step: self.episode_start_step, commands: self.episode_commands.clone() }
    }

    /// [`Self::restore`], then replays `progress` (the same commands on the same rebuilt world
    /// give the same state), so the environment stands exactly where it stood mid-episode.
    pub fn restore_mid_episode(&mut self, level: u32, episode_count: u64, progress: &EpisodeProgress) {
        // `restore` begins the episode after the count; this one is the count's own.
        self.restore(level, episode_count.saturating_sub(1));
        self.start_late(progress.start_step);
        for command in &progress.commands {
            let (_, ended) = self.step(command);
            debug_assert!(ended.is_none(), "a replayed episode ended early");
        }
    }

    /// Control steps in one episode.
    pub fn steps_per_episode(&self) -> usize {
        self.episode_steps()
    }

    /// Which sample of the group's template this episode's robot is (the index
    /// `robot sample` takes): the embodiment id of a demonstration.
    pub fn embodiment_id(&self) -> u64 {
        self.embodiment_id
    }

    /// How many episodes this environment has begun; with the level, all a restart needs.
    pub fn episode_count(&self) -> u64 {
        self.episode
    }

    /// Puts the environment where [`Self::episode_count`] and `level` say, then starts the next
    /// episode, exactly as an uninterrupted environment would after [`Self::reset`].
    pub fn restore(&mut self, level: u32, episode_count: u64) {
        self.level = level.min(self.grid.levels - 1);
        self.episode = episode_count;
        self.reset();
    }

    /// A new episode: a new embodiment and a new subfield at the current level.
    pub fn reset(&mut self) {
        self.episode += 1;
        if let Some(trial) = &self.trial {
            self.field = trial.field.clone();
            self.embodiment = trial.embodiment.clone();
            self.embodiment_id = 0;
            self.sim = build_with(&self.settings, &self.field, trial.model.clone(), trial.mesh.as_deref());
        } else {
            let mut rng = Rng::new(derive(self.seed, &["episode", &self.index.to_string(), &self.episode.to_string()]));
            let column = rng.below(u64::from(self.grid.columns)) as u32;
            let rough = self.group.kind() == RobotKind::Quadruped;
            let episode_seed = derive(self.seed, &["field", &self.index.to_string(), &self.episode.to_string()]);
            self.field = training_subfield(&self.grid, self.level, column, episode_seed, rough);
            let (model, params, id) = embodiment(&self.template_name, &self.template, self.seed, self.index, self.episode);
            self.embodiment = params;
            self.embodiment_id = id;
            self.sim = build(&self.settings, &self.field, model);
        }
        self.path_length = 0.0;
        self.last_planar = self.field.start;
        self.step = 0;
        let n = super::layout::action_size(self.kind());
        self.last_action = vec![0.0; n];
        self.previous_joint_velocity = self.sim.joint_state().map_or(Vec::new(), |(_, qd)| qd.to_vec());
        self.air_time = [0.0; 4];
        self.was_in_contact = [true; 4];
        self.term_sums = vec![0.0; self.term_names().len()];
        self.step_terms = vec![0.0; self.term_sums.len()];
        self.collisions = 0;
        self.start_distance = self.goal_distance();
        self.plan = Vec::new();
        self.episode_start_step = 0;
        self.episode_commands.clear();
        self.arrival = None;
        let shaped = self.settings.experts.rewards.task.iter().any(|t| matches!(t, crate::config::experiment::TaskTerm::Progress { .. }));
        self.potential = (shaped && self.trial.is_none()).then(|| {
            // Half the width, not half the length as the controller's plan takes: a robot fits
            // through a gap wider than its width, and the potential should lead it there.
            let (lo, hi) = self.sim.model.base_bounds();
            let radius = 0.5 * (hi.y - lo.y).min(hi.x - lo.x).min(1.0) + 0.05;
            crate::world::paths::DistanceField::to_goal(&self.planning_occupancy(radius), self.field.goal)
        });
        self.geodesic = self.geodesic_distance();
        let step = super::layout::unified_action_layout().size() + super::layout::unified_proprioception_size();
        self.history = std::iter::repeat_n(vec![0.0; step], self.settings.unified.history_steps).collect();
        self.hold_height_scan_if_due();
    }

    /// Pushes this step's unified action and proprioception into the history, reusing the oldest
    /// entry's buffer.
    fn record_history(&mut self, action: &[f64]) {
        let Some(mut entry) = self.history.pop_front() else { return };
        entry.iter_mut().for_each(|x| *x = 0.0);
        let offset = match self.kind() {
            RobotKind::Wheeled => 0,
            RobotKind::Quadruped => super::layout::action_size(RobotKind::Wheeled),
        };
        for (k, x) in action.iter().enumerate() {
            entry[offset + k] = *x as f32;
        }
        let actions = super::layout::unified_action_layout().size();
        self.write_unified_proprioception(&mut entry[actions..]);
        self.history.push_back(entry);
    }

    /// Writes the unified proprioception into `p` (30 slots).
    fn write_unified_proprioception(&self, p: &mut [f32]) {
        p.iter_mut().for_each(|x| *x = 0.0);
        let v = self.sim.base_linear_velocity();
        match self.kind() {
            RobotKind::Quadruped => {
                let g = self.sim.projected_gravity();
                let (q, qd) = self.sim.joint_state().expect("a quadruped has joints");
                let values = [v.x, v.y, v.z, g.x, g.y, g.z].into_iter().chain(q.iter().zip(self.standing()).map(|(a, b)| a - b)).chain(qd);
                for (slot, x) in p.iter_mut().zip(values) {
                    *slot = x as f32;
                }
            }
            RobotKind::Wheeled => {
                p[0] = v.x as f32;
                p[2] = self.sim.base_angular_velocity().z as f32;
            }
        }
    }

    /// The gait prior's joint offsets [rad] at time `t`, steered (`stride = 1, turn = 0`: the
    /// plain gait). A foot-space prior goes through this robot's leg kinematics.
    fn prior_offsets(&self, prior: &ActionPrior, t: f64, stride: f64, turn: f64) -> [f64; 12] {
        self.shifted_prior_offsets(prior, t, stride, turn, 0.0, 0.0)
    }

    /// [`Self::prior_offsets`] with every foot's path moved forward by `shift` [m] and to the
    /// left by `side_shift` [m] (a foot-space prior only).
    fn shifted_prior_offsets(&self, prior: &ActionPrior, t: f64, stride: f64, turn: f64, shift: f64, side_shift: f64) -> [f64; 12] {
        let Some(feet) = prior.foot_displacements(t, stride, turn) else {
            return prior.steered_offsets(t, self.knee_directions(), stride, turn);
        };
        let standing = self.standing();
        let mut q = standing;
        for (leg, (forward, up)) in feet.into_iter().enumerate() {
            let foot = self.sim.model.foot_position(leg, &standing);
            let target = foot + DVec3::new(forward + shift, 0.0, up);
            self.sim.model.place_foot(leg, &mut q, target);
            // The hip joint turns about the trunk's x axis: a foot `depth` below it moves
            // sideways by depth · tan(Δhip).
            let hip = self.sim.model.joints[3 * leg].origin.translation;
            let depth = (hip.z - foot.z).max(0.05);
            q[3 * leg] += (side_shift / depth).atan();
        }
        std::array::from_fn(|k| q[k] - standing[k])
    }

    /// Each leg's knee direction: the sign of its standing calf angle.
    fn knee_directions(&self) -> [f64; 4] {
        let standing = self.standing();
        std::array::from_fn(|leg| if standing[3 * leg + 2] > 0.0 { 1.0 } else { -1.0 })
    }

    fn standing(&self) -> [f64; 12] {
        match &self.sim.model.actuation {
            Actuation::Legs { standing_pose, .. } => *standing_pose,
            Actuation::Drive { .. } => [0.0; 12],
        }
    }

    /// The unified proprioception (30-d): a quadruped's own; a wheeled robot's forward velocity
    /// and yaw rate in the trunk-velocity slots 0 and 2, zeros elsewhere.
    pub fn unified_proprioception(&self) -> Vec<f32> {
        let mut p = vec![0.0f32; super::layout::unified_proprioception_size()];
        self.write_unified_proprioception(&mut p);
        p
    }

    /// The robot's action in the unified 14-d space (its mask says which dimensions it uses).
    ///
    /// It is the action that sets the final targets without a prior: with a gait prior, the
    /// prior's current offsets (in action units) are added, so a student learns the whole
    /// joint target.
    pub fn unified_action(&self, action: &[f64]) -> Vec<f32> {
        let mut a = vec![0.0f32; super::layout::unified_action_layout().size()];
        let offset = match self.kind() {
            RobotKind::Wheeled => 0,
            RobotKind::Quadruped => super::layout::action_size(RobotKind::Wheeled),
        };
        for (k, x) in self.effective_action(action).iter().enumerate() {
            a[offset + k] = *x as f32;
        }
        a
    }

    /// The command an expert's raw network output stands for: quadruped joint offsets clipped to
    /// ±`action_clip`; for wheeled robots, forward and yaw commands normalised by this robot's
    /// limits (clipped to ±1, then scaled), so every embodiment's full range is the same ±1.
    /// A residual expert's output is first added to the scripted controller's raw action.
    pub fn expert_command(&mut self, raw: &[f64]) -> Vec<f64> {
        let residual_sum;
        let raw = if self.residual_to_controller {
            residual_sum = self.goal_seeking_raw_action().iter().zip(raw).map(|(base, r)| base + r).collect::<Vec<f64>>();
            &residual_sum[..]
        } else {
            raw
        };
        match &self.sim.model.actuation {
            Actuation::Drive { limits, .. } => {
                vec![raw[0].clamp(-1.0, 1.0) * limits.linear, raw[1].clamp(-1.0, 1.0) * limits.angular]
            }
            Actuation::Legs { .. } => {
                let clip = self.settings.experts.ppo.action_clip;
                raw.iter().map(|a| a.clamp(-clip, clip)).collect()
            }
        }
    }

    /// `action` with the gait prior's current offsets folded in (in action units).
    pub fn effective_action(&self, action: &[f64]) -> Vec<f64> {
        match (&self.prior, &self.sim.model.actuation) {
            (Some(prior), Actuation::Legs { action_scale, .. }) => {
                let offsets = self.prior_offsets(prior, self.time(), 1.0, 0.0);
                action.iter().zip(offsets).map(|(a, o)| a + o / action_scale).collect()
            }
            _ => action.to_vec(),
        }
    }

    /// The student's unified observation (eq. 10): goal, unified proprioception, the history of
    /// the last unified actions and proprioceptions, and the 128-ray laser derived from this
    /// robot's depth camera. Laid out as [`super::layout::unified_layout`] says.
    pub fn unified_observation(&self) -> Vec<f32> {
        use crate::sim::sensors::{camera_pose, depth_image, depth_to_laser};
        let (gx, gy) = self.goal_in_robot_frame();
        let mut obs = vec![gx as f32, gy as f32];
        obs.extend(self.unified_proprioception());
        if self.settings.unified.gait_clock {
            // The group's clock whether or not the prior drives this robot: a student in a trial
            // sets whole joint targets, and its teacher's targets followed this phase.
            let clock = self.settings.experts.action_prior(self.group).map_or([0.0; 2], |p| p.phase_features(self.time()));
            obs.extend(clock.map(|x| x as f32));
        }
        for entry in &self.history {
            obs.extend(entry);
        }
        let camera = &self.sim.model.camera;
        let (position, rotation) = camera_pose(self.sim.base_position(), self.sim.base_rotation(), camera);
        let image = depth_image(&self.sim.world, position, rotation, camera);
        let laser = self.settings.unified.laser;
        let field = &self.field;
        obs.extend(depth_to_laser(&image, position, self.heading(), camera, &laser, laser.obstacle_min_height, &|x, y| field.terrain.height(x, y)));
        obs
    }

    /// What blocks a footprint of `radius` in this episode: a trial house's walls, else the
    /// field's obstacles.
    fn planning_occupancy(&self, radius: f64) -> crate::world::paths::Occupancy {
        match self.trial.as_ref().and_then(|t| t.walls.as_ref()) {
            Some(walls) => walls.inflated(radius),
            None => crate::world::paths::Occupancy::of_field(&self.field, radius, 0.1),
        }
    }

    /// The shortest path from the start for this robot's footprint, planned on first use.
    fn plan(&mut self) -> &[(f64, f64)] {
        if self.plan.is_empty() {
            let (lo, hi) = self.sim.model.base_bounds();
            let radius = 0.5 * (hi.y - lo.y).max(hi.x - lo.x).min(1.0) + 0.05;
            self.plan = match crate::world::paths::shortest_path(&self.planning_occupancy(radius), self.field.start, self.field.goal) {
                crate::world::paths::PathResult::Found { waypoints, .. } => waypoints,
                crate::world::paths::PathResult::Unreachable { .. } => vec![self.field.start, self.field.goal],
            };
        }
        &self.plan
    }

    fn heading(&self) -> f64 {
        let f = self.sim.base_rotation() * DVec3::X;
        f.y.atan2(f.x)
    }

    /// The geodesic distance to the goal [m] when a reward term asks for it, else 0.
    fn geodesic_distance(&self) -> f64 {
        let p = self.sim.base_position();
        self.potential.as_ref().map_or(0.0, |d| d.at(p.x, p.y))
    }

    pub fn goal_distance(&self) -> f64 {
        let p = self.sim.base_position();
        (self.field.goal.0 - p.x).hypot(self.field.goal.1 - p.y)
    }

    /// The goal in the robot's heading frame [m].
    pub fn goal_in_robot_frame(&self) -> (f64, f64) {
        self.in_robot_frame(self.field.goal)
    }

    /// A point of the field in the robot's heading frame [m].
    fn in_robot_frame(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let p = self.sim.base_position();
        let (dx, dy) = (x - p.x, y - p.y);
        let (s, c) = (-self.heading()).sin_cos();
        (c * dx - s * dy, s * dx + c * dy)
    }

    /// The privileged observation, laid out as [`expert_layout`] says.
    pub fn expert_observation(&self) -> Vec<f32> {
        let mut obs = Vec::new();
        self.expert_observation_into(&mut obs);
        obs
    }

    /// [`Self::expert_observation`] written into `obs` (cleared first), reusing its allocation.
    pub fn expert_observation_into(&self, obs: &mut Vec<f32>) {
        obs.clear();
        obs.extend(self.last_action.iter().map(|a| *a as f32));
        let v = self.sim.base_linear_velocity();
        let w = self.sim.base_angular_velocity();
        match self.kind() {
            RobotKind::Quadruped => {
                let g = self.sim.projected_gravity();
                let (q, qd) = self.sim.joint_state().expect("a quadruped has joints");
                obs.extend([v.x, v.y, v.z, g.x, g.y, g.z].map(|x| x as f32));
                let standing = self.standing();
                obs.extend(q.iter().zip(&standing).map(|(a, b)| (a - b) as f32));
                obs.extend(qd.iter().map(|x| *x as f32));
            }
            RobotKind::Wheeled => obs.extend([v.x as f32, w.z as f32]),
        }
        let (gx, gy) = self.goal_in_robot_frame();
        obs.extend([gx as f32, gy as f32]);
        let episode_steps = self.episode_steps();
        obs.push((1.0 - self.step as f64 / episode_steps as f64) as f32);
        obs.extend(self.embodiment.iter().map(|x| *x as f32));
        if self.settings.experts.height_scan.every > 1 {
            obs.extend_from_slice(&self.held_height_scan);
        } else {
            height_scan_into(&self.sim.world, self.sim.base_position(), self.heading(), &self.settings.experts.height_scan, obs);
        }
        if let Some(prior) = &self.prior {
            obs.extend(prior.phase_features(self.time()).map(|x| x as f32));
        }
        debug_assert_eq!(obs.len(), expert_layout(self.kind(), &self.settings.experts.height_scan, self.prior.is_some()).size());
    }

    /// With `height_scan.every` = N > 1, scans at steps 0, N, 2N, … of an episode into the
    /// scan that observations read until the next.
    fn hold_height_scan_if_due(&mut self) {
        let every = self.settings.experts.height_scan.every as usize;
        if every > 1 && self.step.is_multiple_of(every) {
            self.held_height_scan.clear();
            height_scan_into(&self.sim.world, self.sim.base_position(), self.heading(), &self.settings.experts.height_scan, &mut self.held_height_scan);
        }
    }

    /// Time since the episode began [s].
    fn time(&self) -> f64 {
        self.step as f64 * self.settings.simulation.control_dt()
    }

    /// T of the time-left observation: the episode's, or a trial's whole length.
    fn episode_steps(&self) -> usize {
        match &self.trial {
            Some(t) => t.max_steps.max(1),
            None => (self.settings.experts.episode_length / self.settings.simulation.control_dt()).round().max(1.0) as usize,
        }
    }

    /// Applies one action (the robot's own space: 12 joint offsets scaled by `action_scale`, or
    /// a forward and a yaw velocity), steps, and returns the reward and, if the episode ended,
    /// its report (the environment has then already been reset).
    pub fn step(&mut self, action: &[f64]) -> (f64, Option<EpisodeReport>) {
        let effective = self.effective_action(action);
        match &self.sim.model.actuation {
            Actuation::Legs { action_scale, standing_pose, .. } => {
                let mut targets = [0.0; 12];
                for k in 0..12 {
                    let mut t = standing_pose[k] + action_scale * effective.get(k).copied().unwrap_or(0.0);
                    if let Some((lo, hi)) = self.sim.model.joints[k].limits {
                        t = t.clamp(lo, hi);
                    }
                    targets[k] = t;
                }
                self.sim.set_joint_targets(&targets);
            }
            Actuation::Drive { .. } => self.sim.set_velocity_command(action.first().copied().unwrap_or(0.0), action.get(1).copied().unwrap_or(0.0)),
        }
        let stepped = self.sim.try_step();
        self.step += 1;
        if stepped.is_ok() {
            self.hold_height_scan_if_due();
        }
        if stepped.is_err() {
            // The state is not to be read: the episode ends where the robot last was.
            let (x, y) = self.last_planar;
            let distance = (self.field.goal.0 - x).hypot(self.field.goal.1 - y);
            return (0.0, Some(self.end_episode(Ending::Diverged, distance, false)));
        }
        let dt = self.sim.control_dt();

        let contacts = self.sim.foot_contacts().unwrap_or([false; 4]);
        let mut touchdown = [false; 4];
        for f in 0..4 {
            if contacts[f] && !self.was_in_contact[f] {
                touchdown[f] = true;
            }
        }
        let air_time = self.air_time;
        for (air, contact) in self.air_time.iter_mut().zip(contacts) {
            *air = if contact { 0.0 } else { *air + dt };
        }
        self.was_in_contact = contacts;

        let p = self.sim.base_position();
        self.path_length += (p.x - self.last_planar.0).hypot(p.y - self.last_planar.1);
        self.last_planar = (p.x, p.y);
        let goal_direction = (self.field.goal.1 - p.y).atan2(self.field.goal.0 - p.x);
        let heading_error = wrap(goal_direction - self.heading()).abs();
        let legs = self.kind() == RobotKind::Quadruped;
        let (joint_velocity, torques) = match self.sim.joint_state() {
            Some((_, qd)) => (qd, self.sim.joint_torques().unwrap_or([0.0; 12])),
            None => ([0.0; 12], [0.0; 12]),
        };
        let joints = if legs { 12 } else { 0 };
        let feet = if legs { 4 } else { 0 };
        let collided = self.sim.base_touches_obstacle();
        self.collisions += usize::from(collided);
        let geodesic = self.geodesic_distance();
        let ctx = StepContext {
            time: self.step as f64 * dt,
            episode_length: self.settings.experts.episode_length,
            dt,
            goal_distance: self.goal_distance(),
            geodesic_distance: geodesic,
            previous_geodesic_distance: self.geodesic,
            gamma: self.settings.experts.ppo.gamma,
            heading_error,
            linear_velocity: self.sim.base_linear_velocity(),
            angular_velocity: self.sim.base_angular_velocity(),
            projected_gravity: self.sim.projected_gravity(),
            collided,
            action,
            previous_action: &self.last_action,
            torques: &torques[..joints],
            joint_velocity: &joint_velocity[..joints],
            previous_joint_velocity: &self.previous_joint_velocity[..joints.min(self.previous_joint_velocity.len())],
            touchdown: &touchdown[..feet],
            air_time: &air_time[..feet],
        };
        let reward = step_rewards_into(&ctx, &self.settings.experts.rewards, &self.regularizers, &mut self.step_terms);
        for (sum, r) in self.term_sums.iter_mut().zip(&self.step_terms) {
            *sum += r;
        }
        self.record_history(&effective);
        for (last, a) in self.last_action.iter_mut().zip(action) {
            *last = *a;
        }
        for (previous, v) in self.previous_joint_velocity.iter_mut().zip(joint_velocity) {
            *previous = v;
        }
        self.geodesic = geodesic;
        if self.trial.is_none() {
            self.episode_commands.push(action.to_vec());
        }

        let fell = self.kind() == RobotKind::Quadruped
            && super::terminations::any_terminates(
                &self.settings.experts.terminations,
                &super::terminations::TrunkState { touches_ground: self.sim.base_touches_ground(), projected_gravity_z: self.sim.projected_gravity().z },
            );
        let (max_steps, success_radius) = match &self.trial {
            Some(t) => (t.max_steps, t.success_radius),
            None => (self.episode_steps(), self.settings.experts.rewards.goal_radius),
        };
        let timeout = self.step >= max_steps;
        let distance = self.goal_distance();
        if self.arrival.is_none() && distance < success_radius {
            self.arrival = Some((self.step - self.episode_start_step, distance));
        }
        if !(fell || timeout) {
            return (reward, None);
        }
        (reward, Some(self.end_episode(if fell { Ending::Fell } else { Ending::Timeout }, distance, !fell && distance < success_radius)))
    }

    /// The report of the episode ending now, `distance` from the goal; then the next episode's
    /// level and a reset.
    fn end_episode(&mut self, ending: Ending, distance: f64, success: bool) -> EpisodeReport {
        let dt = self.sim.control_dt();
        let travelled = self.step - self.episode_start_step;
        let (arrival_steps, arrival_distance) = self.arrival.unwrap_or((travelled, distance));
        let report = EpisodeReport {
            env: self.index,
            level: self.level,
            success,
            ending,
            final_goal_distance: distance,
            steps: self.step,
            total_return: self.term_sums.iter().sum(),
            term_sums: self.term_sums.clone(),
            progress_speed: (self.start_distance - distance) / (self.step as f64 * dt),
            speed_to_goal: (self.start_distance - arrival_distance) / (arrival_steps.max(1) as f64 * dt),
            collisions: self.collisions,
            path_length: self.path_length,
        };
        self.level = match self.fixed_level {
            Some(level) => level,
            None => {
                let draw = Rng::new(derive(self.seed, &["curriculum", &self.index.to_string(), &self.episode.to_string()])).below(u64::from(self.grid.levels));
                next_level(self.level, distance, &self.settings.experts.curriculum, self.grid.levels - 1, draw as u32)
            }
        };
        self.reset();
        report
    }

    /// A privileged scripted controller: follow the shortest path's corners, turning toward the
    /// next and driving at it (wheeled robots). A quadruped with a gait prior steers the prior
    /// the same way ([`ActionPrior::steered_offsets`]: shorter strides on the inner side, none at
    /// the goal), its action being the steered gait's offset from the plain one; without a prior
    /// it holds its stance (walking needs a learned policy).
    pub fn goal_seeking_action(&mut self) -> Vec<f64> {
        let (bearing, distance) = self.bearing_to_next_corner();
        match self.sim.model.actuation.clone() {
            Actuation::Drive { limits, .. } => {
                let turn = (2.0 * bearing).clamp(-limits.angular, limits.angular);
                let speed = if bearing.abs() < 0.6 { (0.8 * distance).min(limits.linear) } else { 0.0 };
                vec![speed, turn]
            }
            Actuation::Legs { action_scale, .. } => {
                let Some(prior) = self.prior else { return vec![0.0; 12] };
                let gains = self.gains;
                let t = self.time();
                let at_goal = self.goal_distance() < 0.5 * self.settings.experts.rewards.goal_radius;
                let turn = (gains.turn * bearing).clamp(-1.0, 1.0);
                let stride = if at_goal { 0.0 } else { (1.0 - bearing.abs() / gains.stride_cutoff).clamp(0.0, 1.0) };
                let knees = self.knee_directions();
                let plain = self.prior_offsets(&prior, t, 1.0, 0.0);
                // Raibert-style speed feedback: feet placed behind the hips when the body is slower
                // than the stride asks (the body then tips forward over them), ahead when faster.
                let wanted = if let ActionPrior::FootTrot { frequency, stride: length, .. } = prior { 2.0 * length * frequency * stride } else { 0.0 };
                let velocity = self.sim.base_linear_velocity();
                let shift = gains.speed * (velocity.x - wanted);
                let side_shift = gains.side_speed * velocity.y;
                let mut steered = self.shifted_prior_offsets(&prior, t, stride, if at_goal { 0.0 } else { turn }, shift, side_shift);
                let g = self.sim.projected_gravity();
                let w = self.sim.base_angular_velocity();
                // Roll φ ≈ −g.y and pitch θ ≈ g.x (nose down positive): the lower side's legs
                // extend. Extending a knee by δ and the thigh by −δ/2 keeps the foot under the hip.
                for (leg, (front, left)) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)].into_iter().enumerate() {
                    let extension = gains.attitude * (g.y * left + g.x * front) + gains.attitude_rate * (w.y * front - w.x * left);
                    steered[3 * leg + 2] -= knees[leg] * extension;
                    steered[3 * leg + 1] += 0.5 * knees[leg] * extension;
                }
                steered.iter().zip(plain).map(|(s, p)| (s - p) / action_scale).collect()
            }
        }
    }

    /// The bearing [rad] and distance [m] from the robot to the first corner of its shortest
    /// path that lies beyond 0.4 m (the goal when none does).
    fn bearing_to_next_corner(&mut self) -> (f64, f64) {
        let p = self.sim.base_position();
        let plan = self.plan().to_vec();
        let target = plan.iter().skip(1).find(|(x, y)| (x - p.x).hypot(y - p.y) > 0.4).copied().unwrap_or(self.field.goal);
        let (gx, gy) = self.in_robot_frame(target);
        (gy.atan2(gx), gx.hypot(gy))
    }

    /// [`Self::goal_seeking_action`] in the expert network's own units (the inverse of
    /// [`Self::expert_command`]): a wheeled robot's commands divided by its limits, a
    /// quadruped's joint offsets as they are.
    pub fn goal_seeking_raw_action(&mut self) -> Vec<f64> {
        let command = self.goal_seeking_action();
        match &self.sim.model.actuation {
            Actuation::Drive { limits, .. } => vec![command[0] / limits.linear, command[1] / limits.angular],
            Actuation::Legs { .. } => command,
        }
    }

    /// One control step of physics alone, holding the current targets: the benchmark's
    /// baseline for what the task layer adds.
    pub fn step_physics_only(&mut self) {
        self.sim.step();
    }

    pub fn model(&self) -> &RobotModel {
        &self.sim.model
    }

    /// Replaces the scripted controller's quadruped gains (for sweeps; the default is the
    /// controller the pipeline uses).
    pub fn set_goal_seeking_gains(&mut self, gains: GoalSeekingGains) {
        self.gains = gains;
    }

    pub fn projected_gravity(&self) -> DVec3 {
        self.sim.projected_gravity()
    }

    /// The base's linear velocity in its own frame [m/s].
    pub fn base_linear_velocity(&self) -> DVec3 {
        self.sim.base_linear_velocity()
    }

    /// Joint angles and velocities of a quadruped's 12 leg joints.
    pub fn joint_state(&self) -> Option<([f64; 12], [f64; 12])> {
        self.sim.joint_state()
    }

    /// This episode's embodiment parameters, as the expert observes them.
    pub fn embodiment_parameters(&self) -> &[f64] {
        &self.embodiment
    }

    pub fn base_position(&self) -> DVec3 {
        self.sim.base_position()
    }

    pub fn base_rotation(&self) -> DQuat {
        self.sim.base_rotation()
    }
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// Embodiment `episode` of environment `index`: its model, its embodiment parameters and the
/// template sample index that names it.
fn embodiment(name: &str, template: &RobotFile, seed: u64, index: usize, episode: u64) -> (RobotModel, Vec<f64>, u64) {
    let sample_index = (derive(seed, &["embodiment-index", &index.to_string(), &episode.to_string()]) >> 16) as usize;
    match template {
        RobotFile::QuadrupedTemplate(t) => {
            let (s, body) = sample_quadruped(name, t, seed, sample_index);
            let model = crate::robot::model::quadruped_from_body(name, &body);
            let params = vec![s.trunk_length, s.trunk_width, s.trunk_height, s.trunk_mass, s.thigh_radius, s.thigh_length, s.thigh_mass, s.calf_radius, s.calf_length, s.calf_mass];
            (model, params, sample_index as u64)
        }
        RobotFile::WheeledTemplate(t) => {
            let (s, body) = sample_wheeled(name, t, seed, sample_index);
            let model = crate::robot::model::wheeled_from_body(name, &body);
            (model, vec![s.base_length, s.base_width, s.base_height, s.base_mass], sample_index as u64)
        }
        _ => panic!("experts train on templates; resolution checks this"),
    }
}

/// The embodiment parameters an expert sees for a fixed robot, in a template sample's order
/// (trunk length, width, height, mass, then thigh and calf radius, length, mass; or a wheeled
/// base's length, width, height, mass): a primitives file's own numbers; for a URDF robot the base
/// link's extent and mass, each leg segment's mass, joint-to-joint length and collision radius
/// (0.02 m where its link has no capsule, cylinder or sphere).
pub fn fixed_embodiment(file: &RobotFile, model: &RobotModel) -> Vec<f64> {
    match file {
        RobotFile::Quadruped(q) => {
            let b = &q.body;
            vec![b.trunk.length, b.trunk.width, b.trunk.height, b.trunk.mass, b.thigh.radius, b.thigh.length, b.thigh.mass, b.calf.radius, b.calf.length, b.calf.mass]
        }
        RobotFile::Wheeled(w) => {
            let b = &w.body.base;
            vec![b.length, b.width, b.height, b.mass]
        }
        _ => {
            let (lo, hi) = model.base_bounds();
            let size = hi - lo;
            let base = vec![size.x, size.y, size.z, model.links[0].mass.mass];
            let Actuation::Legs { feet, .. } = &model.actuation else { return base };
            let radius = |link: usize| {
                model.links[link]
                    .shapes
                    .iter()
                    .find_map(|s| match s.kind {
                        crate::robot::model::ShapeKind::Capsule { radius, .. } | crate::robot::model::ShapeKind::Cylinder { radius, .. } | crate::robot::model::ShapeKind::Sphere { radius } => {
                            Some(radius)
                        }
                        crate::robot::model::ShapeKind::Box { .. } => None,
                    })
                    .unwrap_or(0.02)
            };
            let (thigh, calf) = (model.joints[1].child, model.joints[2].child);
            let thigh_length = model.joints[2].origin.translation.length();
            let calf_length = feet[0].1.length();
            let mut params = base;
            params.extend([radius(thigh), thigh_length, model.links[thigh].mass.mass, radius(calf), calf_length, model.links[calf].mass.mass]);
            params
        }
    }
}

/// The world of a field with the robot at the start, facing the goal.
fn build(settings: &Settings, field: &Field, model: RobotModel) -> RobotSim {
    build_with(settings, field, model, None)
}

/// [`build`], with a house's mesh in the world too.
fn build_with(settings: &Settings, field: &Field, model: RobotModel, mesh: Option<&crate::world::mesh::TriMesh>) -> RobotSim {
    let mut world = new_world(&settings.simulation);
    add_field(&mut world, field);
    if let Some(mesh) = mesh {
        crate::sim::scene::add_trimesh(&mut world, mesh).expect("house meshes are checked when the suite is loaded");
    }
    let yaw = (field.goal.1 - field.start.1).atan2(field.goal.0 - field.start.0);
    let ground = field.terrain.height(field.start.0, field.start.1);
    let mut sim = RobotSim::spawn(world, model.clone(), &settings.simulation, field.start.0, field.start.1, ground, yaw);
    if let Ok(targets) = <[f64; 12]>::try_from(model.nominal_q()) {
        sim.set_joint_targets(&targets);
    }
    sim
}

/// Many environments of one group, stepped on a rayon pool of `threads` threads. Each
/// environment is independent and owns its random streams, and results are gathered in
/// environment order, so they do not depend on the thread count.
pub struct VecEnv {
    pub envs: Vec<NavEnv>,
    pool: rayon::ThreadPool,
    observation_buffers: Vec<Vec<f32>>,
}

impl VecEnv {
    pub fn new(envs: Vec<NavEnv>, threads: usize) -> Self {
        let pool = crate::numerics::thread_pool(threads).expect("a thread pool");
        let observation_buffers = vec![Vec::new(); envs.len()];
        Self { envs, pool, observation_buffers }
    }

    pub fn len(&self) -> usize {
        self.envs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Puts each environment at (level, episode count, episode in progress), replaying the
    /// episodes on the pool.
    pub fn restore_mid_episode(&mut self, states: Vec<(u32, u64, EpisodeProgress)>) {
        use rayon::prelude::*;
        let envs = &mut self.envs;
        self.pool.install(|| envs.par_iter_mut().zip(states.par_iter()).for_each(|(e, (level, count, progress))| e.restore_mid_episode(*level, *count, progress)));
    }

    /// Every environment's [`NavEnv::goal_seeking_raw_action`], computed on the pool (a new
    /// episode plans its shortest path on first use).
    pub fn goal_seeking_raw_actions(&mut self) -> Vec<Vec<f64>> {
        use rayon::prelude::*;
        let envs = &mut self.envs;
        self.pool.install(|| envs.par_iter_mut().map(NavEnv::goal_seeking_raw_action).collect())
    }

    /// Each environment's [`NavEnv::expert_command`] for its raw expert action (on the pool: a
    /// residual expert runs the scripted controller first).
    pub fn expert_commands(&mut self, raw: &[Vec<f64>]) -> Vec<Vec<f64>> {
        use rayon::prelude::*;
        let envs = &mut self.envs;
        self.pool.install(|| envs.par_iter_mut().zip(raw.par_iter()).map(|(env, a)| env.expert_command(a)).collect())
    }

    /// Whether the experts' raw actions are residuals on the scripted controller's.
    pub fn residual_to_controller(&self) -> bool {
        self.envs.first().is_some_and(|e| e.residual_to_controller)
    }

    /// Every environment's privileged observation, row after row, into `out` (computed on the
    /// pool: the height scan's ray casts are a large part of a wheeled robot's step).
    pub fn expert_observations_into(&mut self, out: &mut Vec<f32>) {
        use rayon::prelude::*;
        let envs = &self.envs;
        let buffers = &mut self.observation_buffers;
        self.pool.install(|| buffers.par_iter_mut().zip(envs.par_iter()).for_each(|(b, e)| e.expert_observation_into(b)));
        out.clear();
        for b in &self.observation_buffers {
            out.extend_from_slice(b);
        }
    }

    /// Every environment's unified observation (the student's, with its depth-camera laser),
    /// computed on the pool.
    pub fn unified_observations(&self) -> Vec<Vec<f32>> {
        use rayon::prelude::*;
        let envs = &self.envs;
        self.pool.install(|| envs.par_iter().map(NavEnv::unified_observation).collect())
    }

    /// Steps every environment with its action; returns rewards and finished episodes, in
    /// environment order.
    pub fn step(&mut self, actions: &[Vec<f64>]) -> (Vec<f64>, Vec<EpisodeReport>) {
        use rayon::prelude::*;
        let envs = &mut self.envs;
        let results: Vec<(f64, Option<EpisodeReport>)> = self.pool.install(|| envs.par_iter_mut().zip(actions.par_iter()).map(|(e, a)| e.step(a)).collect());
        let rewards = results.iter().map(|(r, _)| *r).collect();
        let episodes = results.into_iter().filter_map(|(_, e)| e).collect();
        (rewards, episodes)
    }
}
