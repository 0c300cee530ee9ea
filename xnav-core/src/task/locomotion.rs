//! The locomotion task (issue 45): a sampled quadruped of a group on the grid's rough terrain,
//! asked to follow a velocity command (forward, sideways, yaw rate) from 12 joint targets, with
//! legged_gym's observation, rewards and terrain curriculum (Rudin et al. 2021), plus the
//! embodiment parameters the navigation experts see. A navigation policy on top issues the
//! commands (Isaac Lab's hierarchical navigation).
//!
//! The action is the navigation experts' (`standing pose + action_scale × a`, clipped to the
//! joint limits) with no gait prior: whatever gait there is, the policy learns it.

use glam::DVec3;

use crate::config::common::Range;
use crate::config::environment::TrainingGrid;
use crate::config::experiment::{Locomotion, Push, Settings, TrackingTerm, VelocityCommands, WalkTerrain};
use crate::config::robot::{RobotFile, RobotGroup};
use crate::rng::{Rng, derive};
use crate::robot::model::{Actuation, RobotModel};
use crate::sim::RobotSim;
use crate::task::env::{EpisodeReport, build, embodiment};
use crate::task::failure::{Ending, Failure};
use crate::task::rewards::StepContext;
use crate::world::field::{Field, walking_field};

/// A velocity command in the trunk's frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VelocityCommand {
    /// Forward speed [m/s].
    pub forward: f64,
    /// Sideways speed, left positive [m/s].
    pub lateral: f64,
    /// Yaw rate, counter-clockwise positive [rad/s].
    pub yaw: f64,
}

impl VelocityCommand {
    /// The planar speed it asks for [m/s].
    pub fn planar_speed(&self) -> f64 {
        self.forward.hypot(self.lateral)
    }
}

fn uniform(range: Range, rng: &mut Rng) -> f64 {
    if range.max > range.min { rng.uniform(range.min, range.max) } else { range.min }
}

/// A command drawn from `commands`: standing with probability `standing_share`, else each part
/// uniform in its range, the planar part zeroed below `min_planar_speed` (legged_gym's rule, so
/// that a slow shuffle is never asked for).
pub fn draw_command(commands: &VelocityCommands, rng: &mut Rng) -> VelocityCommand {
    let standing = rng.uniform(0.0, 1.0) < commands.standing_share;
    let mut command = VelocityCommand {
        forward: uniform(commands.forward, rng),
        lateral: uniform(commands.lateral, rng),
        yaw: uniform(commands.yaw, rng),
    };
    if standing {
        return VelocityCommand::default();
    }
    if command.planar_speed() < commands.min_planar_speed {
        command.forward = 0.0;
        command.lateral = 0.0;
    }
    command
}

/// `weight · exp(−error² / sigma)` for a tracking term, with the trunk's velocities in its own
/// frame.
pub fn tracking_reward(term: &TrackingTerm, command: &VelocityCommand, linear: DVec3, angular: DVec3) -> f64 {
    match *term {
        TrackingTerm::TrackingLinVel { weight, sigma } => {
            let error = (command.forward - linear.x).powi(2) + (command.lateral - linear.y).powi(2);
            weight * (-error / sigma).exp()
        }
        TrackingTerm::TrackingAngVel { weight, sigma } => weight * (-(command.yaw - angular.z).powi(2) / sigma).exp(),
    }
}

/// The terrain curriculum: up a level after an episode that covered at least `promote_share` of
/// the planar distance its commands asked for, down after one that covered less than half of
/// that; an episode that asked for under 1 m keeps its level. (A fall moves down a level
/// whatever the distance: see [`WalkEnv::step`].)
pub fn next_walk_level(level: u32, walked: f64, commanded: f64, terrain: &WalkTerrain) -> u32 {
    if commanded < 1.0 {
        return level;
    }
    if walked >= terrain.promote_share * commanded {
        (level + 1).min(terrain.max_level)
    } else if walked < 0.5 * terrain.promote_share * commanded {
        level.saturating_sub(1)
    } else {
        level
    }
}

/// Width of the locomotion observation: trunk velocity (3) and yaw-pitch-roll rates (3),
/// projected gravity (3), the command (3), joint angles about the standing pose (12), joint
/// velocities (12), the last action (12), then the embodiment parameters and the joint gains.
pub fn observation_size(embodiment_parameters: usize) -> usize {
    48 + embodiment_parameters + 2
}

/// The locomotion policy's observation of `sim` asked to follow `command`, after
/// `last_action`, into `out` (cleared first): legged_gym's 48 values with its scales, then the
/// robot's `embodiment` parameters and its two eq. 2 gains (kp / 100, kd / 10).
pub fn walk_observation_into(
    sim: &RobotSim,
    command: &VelocityCommand,
    last_action: &[f64],
    embodiment: &[f64],
    out: &mut Vec<f32>,
) {
    out.clear();
    let v = sim.base_linear_velocity();
    let w = sim.base_angular_velocity();
    let g = sim.projected_gravity();
    let c = command;
    let (q, qd) = sim.joint_state().unwrap_or(([0.0; 12], [0.0; 12]));
    let (standing, kp, kd) = match &sim.model.actuation {
        Actuation::Legs { standing_pose, kp, kd, .. } => (*standing_pose, *kp, *kd),
        Actuation::Drive { .. } => ([0.0; 12], 0.0, 0.0),
    };
    let values = [2.0 * v.x, 2.0 * v.y, 2.0 * v.z, 0.25 * w.x, 0.25 * w.y, 0.25 * w.z, g.x, g.y, g.z]
        .into_iter()
        .chain([2.0 * c.forward, 2.0 * c.lateral, 0.25 * c.yaw])
        .chain((0..12).map(|k| q[k] - standing[k]))
        .chain(qd.iter().map(|x| 0.05 * x))
        .chain((0..12).map(|k| last_action.get(k).copied().unwrap_or(0.0)))
        .chain(embodiment.iter().copied())
        .chain([kp / 100.0, kd / 10.0]);
    out.extend(values.map(|x| x as f32));
}

/// How an episode's walking went, for the report and the `robot walk` figures.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WalkTally {
    /// Steps counted in the errors below (those after the first second of a command).
    pub tracked_steps: usize,
    /// Sum over those steps of the planar velocity's distance to the command [m/s].
    pub planar_error_sum: f64,
    /// Sum over those steps of |ω_z − ω_cmd| [rad/s].
    pub yaw_error_sum: f64,
    /// Sum over those steps of the forward velocity [m/s].
    pub forward_speed_sum: f64,
}

/// One locomotion environment.
pub struct WalkEnv {
    /// Its index among the training environments.
    pub index: usize,
    group: RobotGroup,
    template_name: String,
    template: Option<RobotFile>,
    grid: TrainingGrid,
    settings: Settings,
    task: Locomotion,
    seed: u64,
    episode: u64,
    /// The curriculum level of the current episode.
    pub level: u32,
    fixed_level: Option<u32>,
    fixed_command: Option<VelocityCommand>,
    fixed_robot: Option<(RobotModel, Vec<f64>)>,
    sim: RobotSim,
    field: Field,
    embodiment: Vec<f64>,
    embodiment_id: u64,
    step: usize,
    command: VelocityCommand,
    command_step: usize,
    last_action: [f64; 12],
    previous_joint_velocity: [f64; 12],
    air_time: [f64; 4],
    was_in_contact: [bool; 4],
    term_sums: Vec<f64>,
    /// The episode's return: the per-step totals after `only_positive_rewards`.
    episode_return: f64,
    commanded_distance: f64,
    path_length: f64,
    last_planar: (f64, f64),
    tally: WalkTally,
}

/// What `Settings` must hold for a walking environment (its `simulation` replaces the
/// pipeline's, where it has one).
fn task_of(settings: &Settings) -> Locomotion {
    *settings.locomotion.clone().expect("a walking environment needs the pipeline's `locomotion` section")
}

impl WalkEnv {
    /// Environment `index` of `group`'s locomotion training: embodiments of `template`, drawn
    /// from `seed`. `settings.locomotion` must be present.
    pub fn new(
        settings: &Settings,
        grid: &TrainingGrid,
        group: RobotGroup,
        template_name: &str,
        template: &RobotFile,
        index: usize,
        seed: u64,
    ) -> Self {
        Self::make(settings, grid, group, template_name, Some(template.clone()), None, index, seed)
    }

    /// An environment whose every episode walks `model` (a fixed robot, its embodiment
    /// parameters as the expert sees them).
    pub fn for_robot(
        settings: &Settings,
        grid: &TrainingGrid,
        group: RobotGroup,
        model: RobotModel,
        embodiment: Vec<f64>,
        index: usize,
        seed: u64,
    ) -> Self {
        let name = model.name.clone();
        Self::make(settings, grid, group, &name, None, Some((model, embodiment)), index, seed)
    }

    #[allow(clippy::too_many_arguments)]
    fn make(
        settings: &Settings,
        grid: &TrainingGrid,
        group: RobotGroup,
        template_name: &str,
        template: Option<RobotFile>,
        fixed_robot: Option<(RobotModel, Vec<f64>)>,
        index: usize,
        seed: u64,
    ) -> Self {
        let mut task = task_of(settings);
        task.regularizers = task.regularizers_of(group).to_vec();
        let mut settings = settings.clone();
        if let Some(simulation) = task.simulation {
            settings.simulation = simulation;
        }
        let settings = &settings;
        let field = walking_field(grid, 0, task.terrain.size, seed);
        let model = match (&fixed_robot, &template) {
            (Some((m, _)), _) => m.clone(),
            (None, Some(t)) => embodiment(template_name, t, seed, index, 0).0,
            (None, None) => unreachable!("a walking environment has a template or a robot"),
        };
        let sim = build(settings, &field, model);
        let mut env = Self {
            index,
            group,
            template_name: template_name.into(),
            template,
            grid: grid.clone(),
            settings: settings.clone(),
            level: task.terrain.start_level,
            task,
            seed,
            episode: 0,
            fixed_level: None,
            fixed_command: None,
            fixed_robot,
            sim,
            field,
            embodiment: Vec::new(),
            embodiment_id: 0,
            step: 0,
            command: VelocityCommand::default(),
            command_step: 0,
            last_action: [0.0; 12],
            previous_joint_velocity: [0.0; 12],
            air_time: [0.0; 4],
            was_in_contact: [true; 4],
            term_sums: Vec::new(),
            episode_return: 0.0,
            commanded_distance: 0.0,
            path_length: 0.0,
            last_planar: (0.0, 0.0),
            tally: WalkTally::default(),
        };
        env.reset();
        env
    }

    /// The group it walks for.
    pub fn group(&self) -> RobotGroup {
        self.group
    }

    /// Names of the reward terms, in the order of an episode report's `term_sums`.
    pub fn term_names(&self) -> Vec<&'static str> {
        self.task
            .tracking
            .iter()
            .map(TrackingTerm::name)
            .chain(self.task.regularizers.iter().map(|r| r.name()))
            .collect()
    }

    /// The curriculum's highest level.
    pub fn max_level(&self) -> u32 {
        self.task.terrain.max_level
    }

    /// Holds every episode at `level` (the curriculum no longer moves it), or releases it.
    pub fn fix_level(&mut self, level: Option<u32>) {
        self.fixed_level = level.map(|l| l.min(self.task.terrain.max_level));
        if let Some(l) = self.fixed_level {
            self.level = l;
            self.reset();
        }
    }

    /// Stops the shoves (`push`): a measurement of walking, not of recovering from a push.
    pub fn stop_pushes(&mut self) {
        self.task.push = None;
    }

    /// Holds the command at `command` for whole episodes (no resampling), or releases it.
    pub fn fix_command(&mut self, command: Option<VelocityCommand>) {
        self.fixed_command = command;
        self.reset();
    }

    /// Control steps in one episode.
    pub fn steps_per_episode(&self) -> usize {
        (self.task.episode_length / self.settings.simulation.control_dt()).round().max(1.0) as usize
    }

    fn steps_per_command(&self) -> usize {
        (self.task.command_resampling / self.settings.simulation.control_dt()).round().max(1.0) as usize
    }

    /// Starts the current episode's clock `steps` in, so that environments that began together
    /// do not all end together.
    pub fn start_late(&mut self, steps: usize) {
        self.step = steps.min(self.steps_per_episode().saturating_sub(1));
    }

    /// Episodes begun so far.
    pub fn episode_count(&self) -> u64 {
        self.episode
    }

    /// The command being followed.
    pub fn command(&self) -> VelocityCommand {
        self.command
    }

    /// The current robot.
    pub fn model(&self) -> &RobotModel {
        &self.sim.model
    }

    /// The current episode's tally so far.
    pub fn tally(&self) -> WalkTally {
        self.tally
    }

    /// The trunk's linear velocity in its own frame [m/s].
    pub fn base_linear_velocity(&self) -> DVec3 {
        self.sim.base_linear_velocity()
    }

    /// Puts the environment at `level` with `episode_count` episodes begun, then starts the
    /// next one, as an uninterrupted environment would after its reset (a resumed training).
    pub fn restore(&mut self, level: u32, episode_count: u64) {
        self.level = level.min(self.task.terrain.max_level);
        self.episode = episode_count;
        self.reset();
    }

    /// A new episode: a new embodiment (unless the robot is fixed) on new ground at the current
    /// level, and a new command.
    pub fn reset(&mut self) {
        self.episode += 1;
        let (i, e) = (self.index.to_string(), self.episode.to_string());
        let ground_seed = derive(self.seed, &["walk-ground", &i, &e]);
        self.field = walking_field(&self.grid, self.level, self.task.terrain.size, ground_seed);
        let (model, params, id) = match (&self.fixed_robot, &self.template) {
            (Some((m, p)), _) => (m.clone(), p.clone(), 0),
            (None, Some(t)) => embodiment(&self.template_name, t, self.seed, self.index, self.episode),
            (None, None) => unreachable!("a walking environment has a template or a robot"),
        };
        self.embodiment = params;
        self.embodiment_id = id;
        self.sim = build(&self.settings, &self.field, model);
        self.step = 0;
        self.command_step = 0;
        self.draw_command();
        self.last_action = [0.0; 12];
        self.previous_joint_velocity = self.sim.joint_state().map_or([0.0; 12], |(_, qd)| qd);
        self.air_time = [0.0; 4];
        self.was_in_contact = [true; 4];
        self.term_sums = vec![0.0; self.term_names().len()];
        self.episode_return = 0.0;
        self.commanded_distance = 0.0;
        self.path_length = 0.0;
        self.last_planar = self.field.start;
        self.tally = WalkTally::default();
    }

    fn draw_command(&mut self) {
        self.command = match self.fixed_command {
            Some(c) => c,
            None => {
                let stream = derive(
                    self.seed,
                    &["walk-command", &self.index.to_string(), &self.episode.to_string(), &self.step.to_string()],
                );
                draw_command(&self.task.commands, &mut Rng::new(stream))
            }
        };
        self.command_step = self.step;
    }

    /// The observation (see [`observation_size`]) into `out`, cleared first.
    pub fn observation_into(&self, out: &mut Vec<f32>) {
        walk_observation_into(&self.sim, &self.command, &self.last_action, &self.embodiment, out);
    }

    /// Applies one action (12 joint offsets, scaled by the robot's `action_scale` about its
    /// standing pose), steps, and returns the reward and, if the episode ended, its report (the
    /// environment has then already been reset).
    pub fn step(&mut self, action: &[f64]) -> (f64, Option<EpisodeReport>) {
        if let Actuation::Legs { action_scale, standing_pose, .. } = &self.sim.model.actuation {
            let mut targets = [0.0; 12];
            for k in 0..12 {
                let mut t = standing_pose[k] + action_scale * action.get(k).copied().unwrap_or(0.0);
                if let Some((lo, hi)) = self.sim.model.joints[k].limits {
                    t = t.clamp(lo, hi);
                }
                targets[k] = t;
            }
            self.sim.set_joint_targets(&targets);
        }
        if let Some(push) = self.task.push {
            self.shove_if_due(&push);
        }
        let stepped = self.sim.try_step();
        self.step += 1;
        if stepped.is_err() {
            return (0.0, Some(self.end_episode(Ending::Diverged)));
        }
        let dt = self.sim.control_dt();
        let contacts = self.sim.foot_contacts().unwrap_or([false; 4]);
        let mut touchdown = [false; 4];
        for f in 0..4 {
            touchdown[f] = contacts[f] && !self.was_in_contact[f];
        }
        let air_time = self.air_time;
        for (air, contact) in self.air_time.iter_mut().zip(contacts) {
            *air = if contact { 0.0 } else { *air + dt };
        }
        self.was_in_contact = contacts;
        let (joint_velocity, torques) = match self.sim.joint_state() {
            Some((_, qd)) => (qd, self.sim.joint_torques().unwrap_or([0.0; 12])),
            None => ([0.0; 12], [0.0; 12]),
        };
        let linear = self.sim.base_linear_velocity();
        let angular = self.sim.base_angular_velocity();
        let mut applied = [0.0; 12];
        for (a, x) in applied.iter_mut().zip(action) {
            *a = *x;
        }
        let ctx = StepContext {
            time: self.step as f64 * dt,
            episode_length: self.task.episode_length,
            dt,
            goal_distance: 0.0,
            geodesic_distance: 0.0,
            previous_geodesic_distance: 0.0,
            gamma: self.task.ppo.gamma,
            heading_error: 0.0,
            linear_velocity: linear,
            angular_velocity: angular,
            projected_gravity: self.sim.projected_gravity(),
            collided: false,
            action: &applied,
            previous_action: &self.last_action,
            torques: &torques,
            joint_velocity: &joint_velocity,
            previous_joint_velocity: &self.previous_joint_velocity,
            touchdown: &touchdown,
            air_time: &air_time,
        };
        let scale = if self.settings.experts.rewards.scale_by_dt { dt } else { 1.0 };
        let mut total = 0.0;
        let tracking = self.task.tracking.iter().map(|t| tracking_reward(t, &self.command, linear, angular));
        let regularizers = self.task.regularizers.iter().map(|r| r.reward(&ctx));
        for (sum, r) in self.term_sums.iter_mut().zip(tracking.chain(regularizers)) {
            *sum += scale * r;
            total += scale * r;
        }
        if self.task.only_positive_rewards {
            total = total.max(0.0);
        }
        self.episode_return += total;
        self.last_action = applied;
        self.previous_joint_velocity = joint_velocity;

        let p = self.sim.base_position();
        self.path_length += (p.x - self.last_planar.0).hypot(p.y - self.last_planar.1);
        self.last_planar = (p.x, p.y);
        self.commanded_distance += self.command.planar_speed() * dt;
        // A command's first second is the gait changing over, not tracking.
        if (self.step - self.command_step) as f64 * dt >= 1.0 {
            self.tally.tracked_steps += 1;
            self.tally.planar_error_sum += (self.command.forward - linear.x).hypot(self.command.lateral - linear.y);
            self.tally.yaw_error_sum += (self.command.yaw - angular.z).abs();
            self.tally.forward_speed_sum += linear.x;
        }
        if self.step - self.command_step >= self.steps_per_command() && self.fixed_command.is_none() {
            self.draw_command();
        }

        let fell = crate::task::terminations::any_terminates(
            &self.settings.experts.terminations,
            &crate::task::terminations::TrunkState {
                touches_ground: self.sim.base_touches_ground(),
                projected_gravity_z: self.sim.projected_gravity().z,
            },
        );
        let edge = 0.5 * self.task.terrain.size - 0.5;
        let left_the_ground = p.x.abs() > edge || p.y.abs() > edge;
        if fell {
            return (total, Some(self.end_episode(Ending::Fell)));
        }
        if self.step >= self.steps_per_episode() || left_the_ground {
            return (total, Some(self.end_episode(Ending::Timeout)));
        }
        (total, None)
    }

    /// Every `push.interval` into the episode, a shove of up to `push.max_speed` per planar axis
    /// (legged_gym's `push_robots`), drawn from the environment's own stream.
    fn shove_if_due(&mut self, push: &Push) {
        let every = (push.interval / self.sim.control_dt()).round().max(1.0) as usize;
        if self.step == 0 || !self.step.is_multiple_of(every) {
            return;
        }
        let stream = derive(
            self.seed,
            &["walk-push", &self.index.to_string(), &self.episode.to_string(), &self.step.to_string()],
        );
        let mut rng = Rng::new(stream);
        let delta = (rng.uniform(-push.max_speed, push.max_speed), rng.uniform(-push.max_speed, push.max_speed));
        self.sim.shove(delta);
    }

    fn end_episode(&mut self, ending: Ending) -> EpisodeReport {
        let dt = self.sim.control_dt();
        let tracked = self.tally.tracked_steps.max(1) as f64;
        let report = EpisodeReport {
            env: self.index,
            level: self.level,
            ending,
            success: ending == Ending::Timeout,
            final_goal_distance: 0.0,
            steps: self.step,
            total_return: self.episode_return,
            term_sums: self.term_sums.clone(),
            progress_speed: self.tally.forward_speed_sum / tracked,
            speed_to_goal: self.path_length / (self.step.max(1) as f64 * dt),
            collisions: 0,
            path_length: self.path_length,
            failure: match ending {
                Ending::Timeout => Failure::None,
                Ending::Fell => Failure::Fell,
                Ending::Diverged => Failure::Diverged,
            },
        };
        self.level = match self.fixed_level {
            Some(level) => level,
            None if ending == Ending::Fell => self.level.saturating_sub(1),
            None => next_walk_level(self.level, self.path_length, self.commanded_distance, &self.task.terrain),
        };
        self.reset();
        report
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn commands() -> VelocityCommands {
        VelocityCommands {
            forward: Range { min: 0.0, max: 1.0 },
            lateral: Range { min: -0.5, max: 0.5 },
            yaw: Range { min: -1.0, max: 1.0 },
            standing_share: 0.1,
            min_planar_speed: 0.2,
        }
    }

    #[test]
    fn drawn_commands_lie_in_their_ranges_and_slow_planar_ones_are_zeroed() {
        let mut rng = Rng::new(7);
        let (mut standing, mut zeroed_planar) = (0, 0);
        for _ in 0..2000 {
            let c = draw_command(&commands(), &mut rng);
            assert!((0.0..=1.0).contains(&c.forward) && (-0.5..=0.5).contains(&c.lateral), "{c:?}");
            assert!((-1.0..=1.0).contains(&c.yaw), "{c:?}");
            let planar = c.planar_speed();
            assert!(planar == 0.0 || planar >= 0.2, "{c:?}");
            standing += usize::from(c == VelocityCommand::default());
            zeroed_planar += usize::from(planar == 0.0 && c.yaw != 0.0);
        }
        assert!((150..=250).contains(&standing), "{standing} of 2000 standing, 10% asked");
        assert!(zeroed_planar > 0);
    }

    #[test]
    fn tracking_pays_its_weight_on_the_command_and_decays_with_the_error() {
        let term = TrackingTerm::TrackingLinVel { weight: 1.0, sigma: 0.25 };
        let c = VelocityCommand { forward: 0.5, lateral: 0.0, yaw: 0.3 };
        let exact = tracking_reward(&term, &c, DVec3::new(0.5, 0.0, 0.7), DVec3::ZERO);
        assert!((exact - 1.0).abs() < 1e-12, "the vertical speed is not tracked");
        let off = tracking_reward(&term, &c, DVec3::new(0.0, 0.0, 0.0), DVec3::ZERO);
        assert!((off - (-1.0f64).exp()).abs() < 1e-12, "0.5 m/s short: exp(−0.25 / 0.25)");
        let yaw = TrackingTerm::TrackingAngVel { weight: 0.5, sigma: 0.25 };
        assert!((tracking_reward(&yaw, &c, DVec3::ZERO, DVec3::new(9.0, 9.0, 0.3)) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_terrain_curriculum_moves_on_the_distance_walked_against_the_distance_asked() {
        let terrain = WalkTerrain { size: 12.0, start_level: 0, max_level: 5, promote_share: 0.8 };
        assert_eq!(next_walk_level(2, 8.5, 10.0, &terrain), 3);
        assert_eq!(next_walk_level(5, 10.0, 10.0, &terrain), 5, "capped at max_level");
        assert_eq!(next_walk_level(2, 5.0, 10.0, &terrain), 2, "between the two shares");
        assert_eq!(next_walk_level(2, 3.0, 10.0, &terrain), 1);
        assert_eq!(next_walk_level(0, 0.0, 10.0, &terrain), 0);
        assert_eq!(next_walk_level(3, 0.0, 0.5, &terrain), 3, "standing still asked: no move");
    }
}
