//! What an environment shows its policy: the expert's privileged observation and the
//! student's unified one, with the history both are built from.

use super::*;
use crate::config::experiment::ObservationTerm;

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

    /// Writes the unified proprioception into `p` (30 slots).
    pub(super) fn write_unified_proprioception(&self, p: &mut [f32]) {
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
        let action = if self.settings.unified.actions_on_gait_prior { action.to_vec() } else { self.effective_action(action) };
        for (k, x) in action.iter().enumerate() {
            a[offset + k] = *x as f32;
        }
        a
    }

    /// The student's unified observation (eq. 10): goal, unified proprioception, the history of
    /// the last unified actions and proprioceptions, and the 128-ray laser derived from this
    /// robot's depth camera. Laid out as [`crate::task::layout::unified_layout`] says.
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
        debug_assert_eq!(obs.len(), expert_layout(self.kind(), terms, &self.settings.experts.height_scan, self.prior.is_some()).size());
    }

    /// One term of the expert's observation, appended: as many values as
    /// [`expert_term_size`](crate::task::layout::expert_term_size) says.
    pub fn write_expert_term(&self, term: ObservationTerm, obs: &mut Vec<f32>) {
        match term {
            ObservationTerm::LastAction => obs.extend(self.last_action.iter().map(|a| *a as f32)),
            ObservationTerm::Proprioception => {
                let v = self.sim.base_linear_velocity();
                match self.kind() {
                    RobotKind::Quadruped => {
                        let g = self.sim.projected_gravity();
                        let (q, qd) = self.sim.joint_state().expect("a quadruped has joints");
                        obs.extend([v.x, v.y, v.z, g.x, g.y, g.z].map(|x| x as f32));
                        let standing = self.standing();
                        obs.extend(q.iter().zip(&standing).map(|(a, b)| (a - b) as f32));
                        obs.extend(qd.iter().map(|x| *x as f32));
                    }
                    RobotKind::Wheeled => obs.extend([v.x as f32, self.sim.base_angular_velocity().z as f32]),
                }
            }
            ObservationTerm::Goal => {
                let (gx, gy) = self.goal_in_robot_frame();
                obs.extend([gx as f32, gy as f32]);
            }
            ObservationTerm::TimeLeft => obs.push((1.0 - self.step as f64 / self.episode_steps() as f64) as f32),
            ObservationTerm::Embodiment => obs.extend(self.embodiment.iter().map(|x| *x as f32)),
            ObservationTerm::HeightScan => self.height_scan_into(obs),
            ObservationTerm::HeightScanAboveGround => {
                let start = obs.len();
                self.height_scan_into(obs);
                let base_above_ground = if self.settings.experts.height_scan.every > 1 { self.held_base_above_ground } else { self.base_above_ground() };
                for h in &mut obs[start..] {
                    *h = base_above_ground - *h;
                }
            }
            ObservationTerm::GaitPhase => {
                if let Some(prior) = &self.prior {
                    obs.extend(prior.phase_features(self.time()).map(|x| x as f32));
                }
            }
            ObservationTerm::DriveLimits => {
                if let Actuation::Drive { limits, .. } = &self.sim.model.actuation {
                    obs.extend([limits.linear, limits.angular, limits.linear_acceleration, limits.angular_acceleration].map(|x| x as f32));
                }
            }
            ObservationTerm::PathAhead => {
                let p = self.sim.base_position();
                let route = self.route.as_ref().expect("a path_ahead observation plans the episode's route");
                for point in route.points_along_descent((p.x, p.y), &crate::task::layout::PATH_AHEAD_DISTANCES) {
                    let (x, y) = self.in_robot_frame(point);
                    obs.extend([x as f32, y as f32]);
                }
            }
        }
    }

    /// The base's height above the ground beneath it [m].
    fn base_above_ground(&self) -> f32 {
        let p = self.sim.base_position();
        (p.z - self.field.terrain.height(p.x, p.y)) as f32
    }

    /// The height scan below the base (held between scans with `height_scan.every` > 1), appended.
    fn height_scan_into(&self, obs: &mut Vec<f32>) {
        if self.settings.experts.height_scan.every > 1 {
            obs.extend_from_slice(&self.held_height_scan);
        } else {
            height_scan_into(&self.sim.world, self.sim.base_position(), self.heading(), &self.settings.experts.height_scan, obs);
        }
    }

    /// With `height_scan.every` = N > 1, scans at steps 0, N, 2N, … of an episode into the
    /// scan that observations read until the next.
    pub(super) fn hold_height_scan_if_due(&mut self) {
        let every = self.settings.experts.height_scan.every as usize;
        let terms = self.settings.experts.observations_of(self.group);
        let observed = terms.contains(&ObservationTerm::HeightScan) || terms.contains(&ObservationTerm::HeightScanAboveGround);
        if observed && every > 1 && self.step.is_multiple_of(every) {
            self.held_height_scan.clear();
            self.held_base_above_ground = self.base_above_ground();
            height_scan_into(&self.sim.world, self.sim.base_position(), self.heading(), &self.settings.experts.height_scan, &mut self.held_height_scan);
        }
    }
}
