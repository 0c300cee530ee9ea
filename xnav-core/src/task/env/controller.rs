//! The privileged scripted controller (path pursuit for wheeled robots, a steered gait for
//! quadrupeds), and the gait prior an expert's action is added to.

use super::*;
use crate::config::experiment::{PathTracker, RegulatedPurePursuit, WheeledActions};
use crate::config::robot::VelocityLimits;
use crate::task::pursuit::{PursuitInput, regulated_pure_pursuit};
use crate::world::clearance::Clearance;

/// Progress along the path [m] below which the tracker's watchdog starts a recovery.
const MIN_PROGRESS_M: f64 = 0.1;

/// The wheeled path tracker's state within one episode: its path, where on it the robot is,
/// the clearance map, and the watchdog that backs up and replans when no progress is made.
#[derive(Debug, Clone, Default)]
pub(super) struct Tracking {
    path: Vec<(f64, f64)>,
    segment: usize,
    clearance: Option<Clearance>,
    /// The path length left at each of the last steps, oldest first.
    remaining: std::collections::VecDeque<f64>,
    /// Control steps of backing up left.
    backing_up: usize,
    /// Stopped at the goal.
    arrived: bool,
    /// Recoveries so far.
    pub(super) recoveries: usize,
}

/// The footprint radii a tracker plans with, widest first: the circumscribed radius plus the
/// margin, the circumscribed radius, then half the width plus 5 cm and half the width (a long
/// robot passes a gap narrower than its circle when it is aligned with it).
fn planning_radii(model: &RobotModel, margin: f64) -> [f64; 4] {
    let circumscribed = model.footprint_circumradius();
    let half_width = model.footprint_half_width();
    [circumscribed + margin, circumscribed, half_width + 0.05, half_width]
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

impl NavEnv {
    /// The gait prior's joint offsets [rad] at time `t`, steered (`stride = 1, turn = 0`: the
    /// plain gait). A foot-space prior goes through this robot's leg kinematics.
    pub(super) fn prior_offsets(&self, prior: &ActionPrior, t: f64, stride: f64, turn: f64) -> [f64; 12] {
        self.shifted_prior_offsets(prior, t, stride, turn, 0.0, 0.0)
    }

    /// [`Self::prior_offsets`] with every foot's path moved forward by `shift` [m] and to the
    /// left by `side_shift` [m] (a foot-space prior only).
    pub(super) fn shifted_prior_offsets(
        &self,
        prior: &ActionPrior,
        t: f64,
        stride: f64,
        turn: f64,
        shift: f64,
        side_shift: f64,
    ) -> [f64; 12] {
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
    pub(super) fn knee_directions(&self) -> [f64; 4] {
        let standing = self.standing();
        std::array::from_fn(|leg| if standing[3 * leg + 2] > 0.0 { 1.0 } else { -1.0 })
    }

    pub(super) fn standing(&self) -> [f64; 12] {
        match &self.sim.model.actuation {
            Actuation::Legs { standing_pose, .. } => *standing_pose,
            Actuation::Drive { .. } => [0.0; 12],
        }
    }

    /// The command an expert's raw network output stands for: quadruped joint offsets clipped to
    /// ±`action_clip`; for wheeled robots, forward and yaw commands as the group's
    /// `wheeled_actions` says: normalised by this robot's limits (clipped to ±1, then scaled), or
    /// velocities clipped to the limits.
    /// A residual expert's output is first added to the scripted controller's raw action. On
    /// learned locomotion: a forward speed in [0, `speed`], in the range the locomotion learned
    /// ([`Self::learned_forward`]), and a yaw rate within ±`yaw_rate`.
    pub fn expert_command(&mut self, raw: &[f64]) -> Vec<f64> {
        if let Some(commands) = self.walking {
            let forward = self.learned_forward(raw[0].clamp(0.0, commands.speed));
            return vec![forward, raw[1].clamp(-commands.yaw_rate, commands.yaw_rate)];
        }
        let residual_sum;
        let raw = if self.residual_to_controller {
            residual_sum =
                self.goal_seeking_raw_action().iter().zip(raw).map(|(base, r)| base + r).collect::<Vec<f64>>();
            &residual_sum[..]
        } else {
            raw
        };
        match &self.sim.model.actuation {
            Actuation::Drive { limits, .. } => match self.settings.experts.wheeled_actions_of(self.group) {
                WheeledActions::ShareOfLimits => {
                    vec![raw[0].clamp(-1.0, 1.0) * limits.linear, raw[1].clamp(-1.0, 1.0) * limits.angular]
                }
                WheeledActions::Velocity => {
                    vec![raw[0].clamp(-limits.linear, limits.linear), raw[1].clamp(-limits.angular, limits.angular)]
                }
            },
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

    /// The command that a unified action stands for in this environment, the inverse of
    /// [`Self::unified_action`]: with a gait prior in use whose offsets the unified action
    /// includes (`unified.actions_on_gait_prior: false`), they are taken out again, so a student's
    /// action and an expert's command can be executed in the same environment.
    pub fn command_for_unified(&self, unified: &[f32]) -> Vec<f64> {
        let action = crate::task::layout::robot_action(self.kind(), unified);
        match (&self.prior, &self.sim.model.actuation) {
            (Some(prior), Actuation::Legs { action_scale, .. }) if !self.settings.unified.actions_on_gait_prior => {
                let offsets = self.prior_offsets(prior, self.time(), 1.0, 0.0);
                action.iter().zip(offsets).map(|(a, o)| a - o / action_scale).collect()
            }
            _ => action,
        }
    }

    /// What blocks a footprint of `radius` in this episode: a trial house's walls, else the
    /// field's obstacles.
    pub(super) fn planning_occupancy(&self, radius: f64) -> crate::world::paths::Occupancy {
        match self.trial.as_ref().and_then(|t| t.walls.as_ref()) {
            Some(walls) => walls.inflated(radius),
            None => crate::world::paths::Occupancy::of_field(&self.field, radius, 0.1),
        }
    }

    /// The shortest path from the start for this robot's footprint, planned on first use.
    pub(super) fn plan(&mut self) -> &[(f64, f64)] {
        if self.plan.is_empty() {
            let (lo, hi) = self.sim.model.base_bounds();
            let radius = 0.5 * (hi.y - lo.y).max(hi.x - lo.x).min(1.0) + 0.05;
            self.plan = match crate::world::paths::shortest_path(
                &self.planning_occupancy(radius),
                self.field.start,
                self.field.goal,
            ) {
                crate::world::paths::PathResult::Found { waypoints, .. } => waypoints,
                crate::world::paths::PathResult::Unreachable { .. } => vec![self.field.start, self.field.goal],
            };
        }
        &self.plan
    }

    pub(super) fn heading(&self) -> f64 {
        let f = self.sim.base_rotation() * DVec3::X;
        f.y.atan2(f.x)
    }

    /// The geodesic distance to the goal [m] when a reward term asks for it, else 0.
    pub(super) fn geodesic_distance(&self) -> f64 {
        let p = self.sim.base_position();
        self.potential.as_ref().map_or(0.0, |d| d.at(p.x, p.y))
    }

    /// A privileged scripted controller: follow the shortest path's corners, turning toward the
    /// next and driving at it (wheeled robots). A quadruped with a gait prior steers the prior
    /// the same way ([`ActionPrior::steered_offsets`]: shorter strides on the inner side, none at
    /// the goal), its action being the steered gait's offset from the plain one; without a prior
    /// it holds its stance (walking needs a learned policy).
    pub fn goal_seeking_action(&mut self) -> Vec<f64> {
        if let (Some(commands), Some(PathTracker::RegulatedPurePursuit(tracker))) = (self.walking, self.path_tracker) {
            let command = self.walking_command(&tracker, commands.limits());
            return vec![command.forward, command.yaw];
        }
        if let (Some(PathTracker::RegulatedPurePursuit(tracker)), Actuation::Drive { limits, .. }) =
            (self.path_tracker, &self.sim.model.actuation)
        {
            let limits = *limits;
            return self.pursuit_command(&tracker, limits, 2.0 * tracker.goal_tolerance);
        }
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
                let wanted = if let ActionPrior::FootTrot { frequency, stride: length, .. } = prior {
                    2.0 * length * frequency * stride
                } else {
                    0.0
                };
                let velocity = self.sim.base_linear_velocity();
                let shift = gains.speed * (velocity.x - wanted);
                let side_shift = gains.side_speed * velocity.y;
                let mut steered =
                    self.shifted_prior_offsets(&prior, t, stride, if at_goal { 0.0 } else { turn }, shift, side_shift);
                let g = self.sim.projected_gravity();
                let w = self.sim.base_angular_velocity();
                // Roll φ ≈ −g.y and pitch θ ≈ g.x (nose down positive): the lower side's legs
                // extend. Extending a knee by δ and the thigh by −δ/2 keeps the foot under the hip.
                for (leg, (front, left)) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)].into_iter().enumerate()
                {
                    let extension =
                        gains.attitude * (g.y * left + g.x * front) + gains.attitude_rate * (w.y * front - w.x * left);
                    steered[3 * leg + 2] -= knees[leg] * extension;
                    steered[3 * leg + 1] += 0.5 * knees[leg] * extension;
                }
                steered.iter().zip(plain).map(|(s, p)| (s - p) / action_scale).collect()
            }
        }
    }

    /// The shortest path from `from` to the goal for the widest of [`planning_radii`] that has
    /// one, or `None`.
    fn tracker_path(&self, from: (f64, f64), margin: f64) -> Option<Vec<(f64, f64)>> {
        planning_radii(&self.sim.model, margin).into_iter().find_map(|radius| match crate::world::paths::shortest_path(
            &self.planning_occupancy(radius),
            from,
            self.field.goal,
        ) {
            crate::world::paths::PathResult::Found { waypoints, .. } => Some(waypoints),
            crate::world::paths::PathResult::Unreachable { .. } => None,
        })
    }

    /// Regulated pure pursuit along the tracker's path ([`crate::task::pursuit`]), with Nav2's
    /// recovery: after `no_progress_time` without 0.1 m of progress along the path, back up for
    /// `backup_time` at half the speed limit (at most 0.3 m/s), then replan from where the robot
    /// is. Stops within `goal_tolerance` of the goal and holds there until it drifts `rearm` [m]
    /// from the goal, then tracks again.
    pub(super) fn pursuit_command(
        &mut self,
        tracker: &RegulatedPurePursuit,
        limits: VelocityLimits,
        rearm: f64,
    ) -> Vec<f64> {
        let p = self.sim.base_position();
        let position = (p.x, p.y);
        if self.tracking.path.is_empty() {
            self.tracking.path = self
                .tracker_path(position, tracker.footprint_margin)
                .unwrap_or_else(|| vec![position, self.field.goal]);
            self.tracking.segment = 0;
        }
        if self.tracking.clearance.is_none() {
            self.tracking.clearance = Some(Clearance::of(&self.planning_occupancy(0.0)));
        }
        let dt = self.settings.simulation.control_dt();
        if self.tracking.backing_up > 0 {
            self.tracking.backing_up -= 1;
            if self.tracking.backing_up == 0 {
                if let Some(path) = self.tracker_path(position, tracker.footprint_margin) {
                    self.tracking.path = path;
                    self.tracking.segment = 0;
                }
                self.tracking.remaining.clear();
            }
            return vec![-(0.5 * limits.linear).min(0.3), 0.0];
        }
        let to_goal = self.goal_distance();
        if self.tracking.arrived && to_goal < rearm {
            return vec![0.0, 0.0];
        }
        self.tracking.arrived = false;
        let clearance = self.tracking.clearance.as_ref().map_or(f64::INFINITY, |c| c.at(p.x, p.y))
            - self.sim.model.footprint_half_width();
        let input = PursuitInput {
            position,
            heading: self.heading(),
            speed: self.sim.base_linear_velocity().x,
            path: &self.tracking.path,
            segment: self.tracking.segment,
            clearance,
            limits,
        };
        let command = regulated_pure_pursuit(tracker, &input);
        self.tracking.segment = command.segment;
        if to_goal < tracker.goal_tolerance {
            self.tracking.arrived = true;
            return vec![0.0, 0.0];
        }
        let window = (tracker.no_progress_time / dt).round().max(1.0) as usize;
        self.tracking.remaining.push_back(command.remaining);
        if self.tracking.remaining.len() > window + 1 {
            self.tracking.remaining.pop_front();
        }
        let progress = self.tracking.remaining.front().copied().unwrap_or(0.0) - command.remaining;
        if self.tracking.remaining.len() > window && progress < MIN_PROGRESS_M {
            self.tracking.backing_up = (tracker.backup_time / dt).round() as usize;
            self.tracking.remaining.clear();
            self.tracking.recoveries += 1;
            if self.tracking.backing_up > 0 {
                return vec![-(0.5 * limits.linear).min(0.3), 0.0];
            }
        }
        vec![command.linear, command.angular]
    }

    /// The bearing [rad] and distance [m] from the robot to the first corner of its shortest
    /// path that lies beyond 0.4 m (the goal when none does).
    pub(super) fn bearing_to_next_corner(&mut self) -> (f64, f64) {
        let p = self.sim.base_position();
        let plan = self.plan().to_vec();
        let target =
            plan.iter().skip(1).find(|(x, y)| (x - p.x).hypot(y - p.y) > 0.4).copied().unwrap_or(self.field.goal);
        let (gx, gy) = self.in_robot_frame(target);
        (gy.atan2(gx), gx.hypot(gy))
    }

    /// [`Self::goal_seeking_action`] in the expert network's own units (the inverse of
    /// [`Self::expert_command`]): a wheeled robot's commands (divided by its limits where the
    /// expert's outputs are shares of them), a quadruped's joint offsets as they are, and the
    /// velocity command of one on learned locomotion.
    pub fn goal_seeking_raw_action(&mut self) -> Vec<f64> {
        let command = self.goal_seeking_action();
        match &self.sim.model.actuation {
            Actuation::Drive { limits, .. } => match self.settings.experts.wheeled_actions_of(self.group) {
                WheeledActions::ShareOfLimits => vec![command[0] / limits.linear, command[1] / limits.angular],
                WheeledActions::Velocity => command,
            },
            Actuation::Legs { .. } => command,
        }
    }

    /// Replaces the scripted controller's quadruped gains (for sweeps; the default is the
    /// controller the pipeline uses).
    pub fn set_goal_seeking_gains(&mut self, gains: GoalSeekingGains) {
        self.gains = gains;
    }
}
