//! What an environment shows its policy: the expert's privileged observation and the
//! student's unified one, with the history both are built from.

use super::terms::expert_layout;
use super::*;
use crate::config::experiment::ObservationTerm;
use crate::task::layout::WHEELED_IN_UNIFIED_PROPRIOCEPTION;

impl NavEnv {
    /// Pushes this step's applied action (the gait prior folded in, also where
    /// `unified.actions_on_gait_prior` keeps it out of the recorded unified action: the history
    /// says what the joints were told) and proprioception into the history, reusing the oldest
    /// entry's buffer.
    pub(super) fn record_history(&mut self, action: &[f64]) {
        let Some(mut entry) = self.history.pop_front() else { return };
        entry.iter_mut().for_each(|x| *x = 0.0);
        let offset = match self.kind() {
            RobotKind::Wheeled => 0,
            RobotKind::Quadruped => crate::task::layout::action_size(RobotKind::Wheeled),
        };
        for (k, x) in action.iter().enumerate() {
            entry[offset + k] = *x as f32;
        }
        let actions = crate::task::layout::unified_action_layout().size();
        self.write_unified_proprioception(&mut entry[actions..]);
        self.history.push_back(entry);
    }

    /// The robot's own proprioception (the expert's `Proprioception` term) in the first `len`
    /// values: a quadruped's trunk velocity, projected gravity, joint positions from standing and
    /// joint velocities (30); a wheeled base's forward velocity and yaw rate (2).
    pub(super) fn proprioception(&self) -> ([f32; 30], usize) {
        let mut p = [0.0f32; 30];
        let v = self.sim.base_linear_velocity();
        match self.kind() {
            RobotKind::Quadruped => {
                let g = self.sim.projected_gravity();
                let (q, qd) = self.sim.joint_state().expect("a quadruped has joints");
                let values = [v.x, v.y, v.z, g.x, g.y, g.z]
                    .into_iter()
                    .chain(q.iter().zip(self.standing()).map(|(a, b)| a - b))
                    .chain(qd);
                let mut len = 0;
                for (slot, x) in p.iter_mut().zip(values) {
                    *slot = x as f32;
                    len += 1;
                }
                (p, len)
            }
            RobotKind::Wheeled => {
                p[0] = v.x as f32;
                p[1] = self.sim.base_angular_velocity().z as f32;
                (p, 2)
            }
        }
    }

    /// Writes the unified proprioception into `p` (30 slots): [`Self::proprioception`], a
    /// wheeled robot's placed in its [`WHEELED_IN_UNIFIED_PROPRIOCEPTION`] slots.
    pub(super) fn write_unified_proprioception(&self, p: &mut [f32]) {
        p.iter_mut().for_each(|x| *x = 0.0);
        let (own, len) = self.proprioception();
        match self.kind() {
            RobotKind::Quadruped => p[..len].copy_from_slice(&own[..len]),
            RobotKind::Wheeled => {
                for (&slot, &x) in WHEELED_IN_UNIFIED_PROPRIOCEPTION.iter().zip(&own[..len]) {
                    p[slot] = x;
                }
            }
        }
    }

    /// The unified proprioception (30-d): a quadruped's own; a wheeled robot's forward velocity
    /// and yaw rate in the trunk-velocity slots 0 and 2, zeros elsewhere.
    pub fn unified_proprioception(&self) -> Vec<f32> {
        let mut p = vec![0.0f32; crate::task::layout::unified_proprioception_size()];
        self.write_unified_proprioception(&mut p);
        p
    }

    /// The robot's action in the unified 14-d space (its mask says which dimensions it uses).
    ///
    /// It is the action that sets the final targets without a prior: with a gait prior, the
    /// prior's current offsets (in action units) are added, so a student learns the whole
    /// joint target.
    /// With `unified.actions_on_gait_prior` a quadruped's is the offset on top of the gait prior,
    /// the prior not folded in.
    pub fn unified_action(&self, action: &[f64]) -> Vec<f32> {
        let mut a = vec![0.0f32; crate::task::layout::unified_action_layout().size()];
        let offset = match self.kind() {
            RobotKind::Wheeled => 0,
            RobotKind::Quadruped => crate::task::layout::action_size(RobotKind::Wheeled),
        };
        let action =
            if self.settings.unified.actions_on_gait_prior { action.to_vec() } else { self.effective_action(action) };
        for (k, x) in action.iter().enumerate() {
            a[offset + k] = *x as f32;
        }
        a
    }

    /// The 128-ray laser scan (`unified.laser`) derived from this robot's depth camera.
    pub(super) fn laser_scan(&self) -> Vec<f32> {
        use crate::sim::sensors::{camera_pose, depth_image, depth_to_laser};
        let camera = &self.sim.model.camera;
        let (position, rotation) = camera_pose(self.sim.base_position(), self.sim.base_rotation(), camera);
        let image = depth_image(&self.sim.world, position, rotation, camera);
        let laser = self.settings.unified.laser;
        let field = &self.field;
        depth_to_laser(&image, position, self.heading(), camera, &laser, laser.obstacle_min_height, &|x, y| {
            field.terrain.height(x, y)
        })
    }

    /// The goal in the robot's heading frame [m].
    pub fn goal_in_robot_frame(&self) -> (f64, f64) {
        self.in_robot_frame(self.field.goal)
    }

    /// A point of the field in the robot's heading frame [m].
    pub(super) fn in_robot_frame(&self, (x, y): (f64, f64)) -> (f64, f64) {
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

    /// [`Self::expert_observation`] written into `obs` (cleared first), reusing its allocation:
    /// the group's observation terms (`experts.observations` unless it lists its own), term by term.
    pub fn expert_observation_into(&self, obs: &mut Vec<f32>) {
        obs.clear();
        let terms = self.settings.experts.observations_of(self.group);
        for &term in terms {
            self.write_expert_term(term, obs);
        }
        debug_assert_eq!(
            obs.len(),
            expert_layout(self.kind(), terms, &self.settings.experts.height_scan, self.prior.is_some()).size()
        );
    }

    /// The base's height above the ground beneath it [m].
    pub(super) fn base_above_ground(&self) -> f32 {
        let p = self.sim.base_position();
        (p.z - self.field.terrain.height(p.x, p.y)) as f32
    }

    /// The height scan below the base (held between scans with `height_scan.every` > 1), appended.
    pub(super) fn height_scan_into(&self, obs: &mut Vec<f32>) {
        if self.settings.experts.height_scan.every > 1 {
            obs.extend_from_slice(&self.held_height_scan);
        } else {
            height_scan_into(
                &self.sim.world,
                self.sim.base_position(),
                self.heading(),
                &self.settings.experts.height_scan,
                obs,
            );
        }
    }

    /// With `height_scan.every` = N > 1, scans at steps 0, N, 2N, … of an episode into the
    /// scan that observations read until the next.
    pub(super) fn hold_height_scan_if_due(&mut self) {
        let every = self.settings.experts.height_scan.every as usize;
        let terms = self.settings.experts.observations_of(self.group);
        let observed =
            terms.contains(&ObservationTerm::HeightScan) || terms.contains(&ObservationTerm::HeightScanAboveGround);
        if observed && every > 1 && self.step.is_multiple_of(every) {
            self.held_height_scan.clear();
            self.held_base_above_ground = self.base_above_ground();
            height_scan_into(
                &self.sim.world,
                self.sim.base_position(),
                self.heading(),
                &self.settings.experts.height_scan,
                &mut self.held_height_scan,
            );
        }
    }
}
