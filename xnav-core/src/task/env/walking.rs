//! A quadruped trial on its group's learned locomotion (Isaac Lab's hierarchical navigation):
//! the privileged path tracker turns the shortest path into a velocity command, and the
//! locomotion policy, run by the caller on [`NavEnv::walk_observation_into`], turns the command
//! into the 12 joint targets the environment steps with. No gait prior is under them.

use super::*;
use crate::config::experiment::RegulatedPurePursuit;
use crate::config::robot::VelocityLimits;
use crate::task::locomotion::{VelocityCommand, walk_observation_into};

/// How far past the goal tolerance a walking robot may drift at its goal before it tracks
/// back [m].
pub const REARM_MARGIN: f64 = 0.05;

impl NavEnv {
    /// Makes a trial's actions a locomotion policy's: raw joint offsets about the standing pose
    /// with no gait prior, and `robot_file`'s embodiment parameters for the policy to observe.
    pub fn drive_on_learned_locomotion(&mut self, robot_file: &RobotFile) {
        self.prior = None;
        self.residual_to_controller = false;
        let params = fixed_embodiment(robot_file, &self.sim.model);
        if let Some(trial) = self.trial.as_mut() {
            trial.embodiment = params;
        }
        self.reset();
    }

    /// The velocity command regulated pure pursuit gives along the shortest path within
    /// `limits` (see the wheeled robots' tracker), in the range the locomotion learned: it walks
    /// forward only, so the watchdog's backing up becomes standing still before it replans; and
    /// it learned no planar speed below the commands' `min_planar_speed` (slower ones were
    /// standing), so a slower forward command is raised to it. A walking robot drifts where it
    /// stands (`robot walk`'s `standing` case), so at the goal it tracks again once it has
    /// drifted [`REARM_MARGIN`] beyond `goal_tolerance`, not twice the tolerance as a wheeled one.
    pub fn walking_command(&mut self, tracker: &RegulatedPurePursuit, limits: VelocityLimits) -> VelocityCommand {
        let command = self.pursuit_command(tracker, limits, tracker.goal_tolerance + REARM_MARGIN);
        let forward = if command[0] > 0.0 { command[0].max(self.slowest_walk()) } else { 0.0 };
        VelocityCommand { forward, lateral: 0.0, yaw: command[1] }
    }

    /// `forward` moved into the commands the locomotion learned: it learned no planar speed
    /// below `min_planar_speed` (legged_gym zeroes slower commands, so they were standing). A
    /// slower command is standing below half that speed and the slowest walk above it. An
    /// expert's exploration noise spreads its commands over that gap, and at its goal, where
    /// its Stand term asks for a speed near 0, Go2 fell in 6% of its development trials
    /// (docs/studies/2026-12-24-experts-on-learned-locomotion.md).
    pub fn learned_forward(&self, forward: f64) -> f64 {
        let slowest = self.slowest_walk();
        if forward < 0.5 * slowest { 0.0 } else { forward.max(slowest) }
    }

    /// The slowest planar speed the locomotion learned to walk at (`commands.min_planar_speed`).
    fn slowest_walk(&self) -> f64 {
        self.settings.locomotion.as_ref().map_or(0.0, |l| l.commands.min_planar_speed)
    }

    /// The commands this environment's expert actions are, if it navigates on learned
    /// locomotion: its [`Self::expert_command`] is then `[forward, yaw]`, for the caller's
    /// locomotion policy to walk.
    pub fn walks_on_locomotion(&self) -> Option<crate::config::experiment::LocomotionCommands> {
        self.walking
    }

    /// The settings this environment runs with (its group's physics in `simulation`).
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The locomotion policy's observation of this robot asked to follow `command`
    /// ([`crate::task::locomotion::walk_observation_into`]).
    pub fn walk_observation_into(&self, command: &VelocityCommand, out: &mut Vec<f32>) {
        walk_observation_into(&self.sim, command, &self.last_action, &self.embodiment, out);
    }
}
