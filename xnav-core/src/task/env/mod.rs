//! One navigation environment of an expert group (Section IV.A): a sampled embodiment in a
//! curriculum subfield, stepped at the control rate, with the privileged observation, the reward
//! terms and episode bookkeeping; and many of them stepped at once on all cores.
//!
//! Episodes last T; a timeout is distinguished from a failure (a fall: by default the trunk
//! touches the ground or tilts past 60°, `experts.terminations`). Success is ending within
//! σ_hard of the goal. At each reset the curriculum of eq. 9 moves the environment's level, the
//! column and the embodiment are drawn anew, and the world is rebuilt.

use glam::{DQuat, DVec3};

use crate::config::environment::TrainingGrid;
use crate::config::experiment::{ActionPrior, ObservationTerm, RegularizerTerm, Settings};
use crate::config::robot::{RobotFile, RobotGroup, RobotKind};
use crate::rng::{Rng, derive};
use crate::robot::model::{Actuation, RobotModel};
use crate::robot::sample::{sample_quadruped, sample_wheeled};
use crate::sim::sensors::height_scan_into;
use crate::sim::{RobotSim, new_world, scene::add_field};
use crate::task::curriculum::next_level;
use crate::task::rewards::{StepContext, step_rewards_into};
use crate::world::field::{Field, training_subfield};

mod controller;
mod embodiment;
mod observations;
pub mod terms;
mod vec_env;
mod walking;

pub use controller::GoalSeekingGains;
pub use embodiment::fixed_embodiment;
pub(crate) use embodiment::{build, build_with, embodiment};
pub use vec_env::VecEnv;

pub use crate::task::failure::Ending;

/// A finished episode.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeReport {
    /// The environment's index in its `VecEnv`.
    pub env: usize,
    /// The curriculum level it ran at.
    pub level: u32,
    /// Why it ended.
    pub ending: Ending,
    /// Whether it ended within the success radius.
    pub success: bool,
    /// Distance to the goal at the end [m].
    pub final_goal_distance: f64,
    /// Control steps.
    pub steps: usize,
    /// The sum of its rewards.
    pub total_return: f64,
    /// Per reward term, its sum over the episode, in the order of [`NavEnv::term_names`].
    pub term_sums: Vec<f64>,
    /// Mean forward speed toward the goal [m/s]: the start-to-goal distance covered over time.
    pub progress_speed: f64,
    /// The same speed until the goal was first reached [m/s]: the distance covered by then over
    /// the time it took (equal to `progress_speed` when the goal was never reached). A robot
    /// that arrives early and then stands still keeps the speed it travelled at.
    pub speed_to_goal: f64,
    /// Steps on which the trunk or base touched an obstacle.
    pub collisions: usize,
    /// Planar distance the base travelled [m] (SPL's ρ).
    pub path_length: f64,
    /// Why it failed (`Failure::None` for a success): see [`crate::task::failure`].
    pub failure: crate::task::failure::Failure,
}

/// One evaluation trial (Section VI.A): a fixed robot, not a template sample, in a given field
/// from its start to its goal, for at most `max_steps` control steps; success is ending within
/// `success_radius` of the goal.
#[derive(Debug, Clone)]
pub struct TrialSetup {
    /// The robot's name.
    pub robot: String,
    /// The robot, with its trial gains.
    pub model: RobotModel,
    /// The trial's field, start and goal.
    pub field: Field,
    /// The trial's step limit.
    pub max_steps: usize,
    /// Within this distance of the goal the trial succeeds [m].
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
    /// Its index in its `VecEnv`.
    pub index: usize,
    group: RobotGroup,
    template_name: String,
    template: RobotFile,
    grid: TrainingGrid,
    settings: Settings,
    seed: u64,
    episode: u64,
    /// The curriculum level of the current episode.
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
    /// The base's height above the ground beneath it when the held scan was taken [m].
    held_base_above_ground: f32,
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
    /// The distance field [`ObservationTerm::PathAhead`] descends, planned for the circumscribed
    /// footprint plus [`ROUTE_MARGIN`] (a path the robot can turn anywhere on), when observed.
    route: Option<crate::world::paths::DistanceField>,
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
    /// The episode's last steps, for telling `stuck` from `timeout`.
    motion: crate::task::failure::MotionWindow,
    /// How the privileged controller tracks its path (wheeled robots): the group's
    /// `path_tracker`, or the Planner row's ([`Self::set_path_tracker`]).
    path_tracker: Option<crate::config::experiment::PathTracker>,
    /// The privileged controller's path-tracking state (wheeled robots with a path tracker).
    tracking: controller::Tracking,
    /// The expert's actions are velocity commands to the group's learned locomotion
    /// (`experts.groups[].learned_locomotion`), which the caller turns into joint targets.
    walking: Option<crate::config::experiment::LocomotionCommands>,
}

/// Where an environment stands inside its episode, enough to rebuild it exactly.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeProgress {
    /// The episode's first step (see [`NavEnv::start_late`]).
    pub start_step: usize,
    /// The commands applied since, one per step.
    pub commands: Vec<Vec<f64>>,
}

impl NavEnv {
    /// Environment `index` of `group`'s expert: an embodiment of `template` in a subfield of `grid`, drawn from `seed`.
    pub fn new(
        settings: &Settings,
        grid: &TrainingGrid,
        group: RobotGroup,
        template_name: &str,
        template: &RobotFile,
        index: usize,
        seed: u64,
    ) -> Self {
        Self::with_trial(settings, grid, group, template_name, template, index, seed, None)
    }

    #[allow(clippy::too_many_arguments)]
    fn with_trial(
        settings: &Settings,
        grid: &TrainingGrid,
        group: RobotGroup,
        template_name: &str,
        template: &RobotFile,
        index: usize,
        seed: u64,
        trial: Option<Box<TrialSetup>>,
    ) -> Self {
        let settings = &settings.for_group_physics(group);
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
            held_base_above_ground: 0.0,
            fixed_level: None,
            prior: if trial.is_some() && !settings.unified.actions_on_gait_prior {
                None
            } else {
                settings.experts.action_prior(group)
            },
            trial,
            path_length: 0.0,
            last_planar: (0.0, 0.0),
            potential: None,
            route: None,
            geodesic: 0.0,
            episode_start_step: 0,
            episode_commands: Vec::new(),
            arrival: None,
            gains: GoalSeekingGains::default(),
            residual_to_controller: false,
            motion: crate::task::failure::MotionWindow::new(&settings.eval.stuck, settings.simulation.control_dt()),
            path_tracker: settings.experts.path_tracker(group),
            tracking: controller::Tracking::default(),
            walking: None,
        };
        if env.trial.is_none() {
            env.walking = settings.experts.learned_locomotion(group);
        }
        env.residual_to_controller =
            env.trial.is_none() && settings.experts.ppo.for_group(group).residual_to_controller;
        env.reset();
        env
    }

    /// An environment whose every episode is `trial`; `group` gives the robot's kind (a
    /// student needs nothing else of it) and the actions are a student's (the group's gait
    /// prior under them only with `unified.actions_on_gait_prior`).
    pub fn for_trial(
        settings: &Settings,
        grid: &TrainingGrid,
        group: RobotGroup,
        robot_file: &RobotFile,
        trial: TrialSetup,
        index: usize,
    ) -> Self {
        let name = trial.robot.clone();
        Self::with_trial(settings, grid, group, &name, robot_file, index, 0, Some(Box::new(trial)))
    }

    /// Makes a trial's actions an expert's (or its controller's): the group's gait prior, the
    /// residual on the controller if the expert was trained so, the velocity commands to the
    /// group's learned locomotion if it navigates on one (`on_locomotion`), and `robot_file`'s
    /// embodiment parameters in the privileged observation.
    pub fn drive_as_expert(&mut self, robot_file: &RobotFile, residual_to_controller: bool, on_locomotion: bool) {
        self.prior = self.settings.experts.action_prior(self.group);
        self.residual_to_controller = residual_to_controller;
        self.walking = if on_locomotion { self.settings.experts.learned_locomotion(self.group) } else { None };
        let params = fixed_embodiment(robot_file, &self.sim.model);
        if let Some(trial) = self.trial.as_mut() {
            trial.embodiment = params;
        }
        self.reset();
    }

    /// Makes the privileged controller of a wheeled robot track its path with `tracker` (the
    /// Planner row's); `None` restores the corner chaser. Starts the episode anew.
    pub fn set_path_tracker(&mut self, tracker: Option<crate::config::experiment::PathTracker>) {
        self.path_tracker = tracker;
        self.reset();
    }

    /// Names of the reward terms, in the order of `term_sums`.
    pub fn term_names(&self) -> Vec<&'static str> {
        self.settings
            .experts
            .rewards
            .task
            .iter()
            .map(|t| t.name())
            .chain(self.regularizers.iter().map(|r| r.name()))
            .collect()
    }

    /// Quadruped or wheeled.
    pub fn kind(&self) -> RobotKind {
        self.group.kind()
    }

    /// The current episode's field.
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

    /// The gait prior actions are added to, if the group declares one and it is in use.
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
        // A path tracker's state follows from the controller being asked once before every
        // step, as a warm start and the imitation term ask it.
        let tracked = (self.kind() == RobotKind::Wheeled || self.walking.is_some()) && self.path_tracker.is_some();
        for command in &progress.commands {
            if tracked {
                self.goal_seeking_action();
            }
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
            let (model, params, id) =
                embodiment(&self.template_name, &self.template, self.seed, self.index, self.episode);
            if let Some(rule) = self.settings.experts.trial_pairs(self.group) {
                let mut rng =
                    Rng::new(derive(self.seed, &["trial-pair", &self.index.to_string(), &self.episode.to_string()]));
                draw_training_pair(&mut self.field, &self.grid, &rule, model.footprint_circumradius(), &mut rng);
            }
            self.embodiment = params;
            self.embodiment_id = id;
            self.sim = build(&self.settings, &self.field, model);
        }
        self.path_length = 0.0;
        self.last_planar = self.field.start;
        self.step = 0;
        let n = crate::task::layout::action_size(self.kind());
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
        self.motion.clear();
        self.tracking = controller::Tracking::default();
        // A trial computes the potential too: its record's `stuck` is judged by geodesic progress.
        let shaped = self
            .settings
            .experts
            .rewards
            .task
            .iter()
            .any(|t| matches!(t, crate::config::experiment::TaskTerm::Progress { .. }));
        let routed = self.settings.experts.observations_of(self.group).contains(&ObservationTerm::PathAhead);
        self.potential = (shaped || self.trial.is_some()).then(|| {
            // Half the width, not half the length as the controller's plan takes: a robot fits
            // through a gap wider than its width, and the potential should lead it there.
            let (lo, hi) = self.sim.model.base_bounds();
            let radius = 0.5 * (hi.y - lo.y).min(hi.x - lo.x).min(1.0) + 0.05;
            crate::world::paths::DistanceField::to_goal(&self.planning_occupancy(radius), self.field.goal)
        });
        self.route = routed.then(|| {
            let radius = self.sim.model.footprint_circumradius() + ROUTE_MARGIN;
            crate::world::paths::DistanceField::to_goal(&self.planning_occupancy(radius), self.field.goal)
        });
        self.geodesic = self.geodesic_distance();
        let step =
            crate::task::layout::unified_action_layout().size() + crate::task::layout::unified_proprioception_size();
        self.history = std::iter::repeat_n(vec![0.0; step], self.settings.unified.history_steps).collect();
        self.hold_height_scan_if_due();
    }

    /// Planar distance from the base to the goal [m].
    pub fn goal_distance(&self) -> f64 {
        let p = self.sim.base_position();
        (self.field.goal.0 - p.x).hypot(self.field.goal.1 - p.y)
    }

    /// Time since the episode began [s].
    fn time(&self) -> f64 {
        self.step as f64 * self.settings.simulation.control_dt()
    }

    /// T of the time-left observation: the episode's, or a trial's whole length.
    fn episode_steps(&self) -> usize {
        match &self.trial {
            Some(t) => t.max_steps.max(1),
            None => (self.settings.experts.episode_length_of(self.group) / self.settings.simulation.control_dt())
                .round()
                .max(1.0) as usize,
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
            Actuation::Drive { .. } => self
                .sim
                .set_velocity_command(action.first().copied().unwrap_or(0.0), action.get(1).copied().unwrap_or(0.0)),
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
        let to_goal = if self.potential.is_some() { geodesic } else { self.goal_distance() };
        self.motion.push(to_goal, collided);
        let ctx = StepContext {
            time: self.step as f64 * dt,
            episode_length: self.settings.experts.episode_length_of(self.group),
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
            && crate::task::terminations::any_terminates(
                &self.settings.experts.terminations,
                &crate::task::terminations::TrunkState {
                    touches_ground: self.sim.base_touches_ground(),
                    projected_gravity_z: self.sim.projected_gravity().z,
                },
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
        (
            reward,
            Some(self.end_episode(
                if fell { Ending::Fell } else { Ending::Timeout },
                distance,
                !fell && distance < success_radius,
            )),
        )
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
            failure: crate::task::failure::classify(success, ending, &self.motion, &self.settings.eval.stuck),
        };
        self.level = match self.fixed_level {
            Some(level) => level,
            None => {
                let draw =
                    Rng::new(derive(self.seed, &["curriculum", &self.index.to_string(), &self.episode.to_string()]))
                        .below(u64::from(self.grid.levels));
                next_level(self.level, distance, &self.settings.experts.curriculum, self.grid.levels - 1, draw as u32)
            }
        };
        self.reset();
        report
    }

    /// One control step of physics alone, holding the current targets: the benchmark's
    /// baseline for what the task layer adds.
    pub fn step_physics_only(&mut self) {
        self.sim.step();
    }

    /// The current robot.
    pub fn model(&self) -> &RobotModel {
        &self.sim.model
    }

    /// Gravity's direction in the base frame.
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

    /// The base's position [m].
    pub fn base_position(&self) -> DVec3 {
        self.sim.base_position()
    }

    /// The base's orientation.
    pub fn base_rotation(&self) -> DQuat {
        self.sim.base_rotation()
    }
}

/// How far the route of [`ObservationTerm::PathAhead`] keeps the robot's turning circle from
/// obstacles [m] (the regulated pure pursuit's default `footprint_margin`).
pub const ROUTE_MARGIN: f64 = 0.1;

/// Start/goal draws per episode before the grid's own pair is kept.
const TRAINING_PAIR_DRAWS: usize = 50;

/// With probability `rule.share`, replaces `field`'s start and goal by a pair of the evaluation's
/// rule for a footprint of `radius` (kept as it was when none is found in
/// [`TRAINING_PAIR_DRAWS`] draws).
fn draw_training_pair(
    field: &mut Field,
    grid: &TrainingGrid,
    rule: &crate::config::experiment::TrainingPairs,
    radius: f64,
    rng: &mut Rng,
) {
    if rng.uniform(0.0, 1.0) >= rule.share {
        return;
    }
    let blocked = rng.uniform(0.0, 1.0) < rule.blocked_share;
    let occupancy = crate::world::paths::Occupancy::of_field(field, radius, 0.1);
    let grid_pair = (field.start, field.goal);
    if crate::world::pairs::draw_pair_by_geodesic(
        field,
        &occupancy,
        &grid.start_goal,
        rule.geodesic,
        rule.placement,
        blocked,
        rng,
        TRAINING_PAIR_DRAWS,
    )
    .is_none()
    {
        (field.start, field.goal) = grid_pair;
    }
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}
