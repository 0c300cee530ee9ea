//! Observation and action layouts: named slices whose sizes are computed from the list of terms,
//! never stored by hand.
//!
//! Expert (privileged, Section IV.A.1): `[a, o_prio, l_g, λ, o_embod, o_scan]`. Student
//! (unified, eq. 10): `[l_g, o_prio^uni, o_hist^uni, o_ray]` = 2 + 30 + 220 + 128 = 380 with the
//! paper's settings; the goal is 2-d (x, y in the robot's heading frame). `unified.gait_clock`
//! adds the experts' gait phase (2) after the proprioception.

use crate::config::experiment::{HeightScan, ObservationTerm, UnifiedSpace};
use crate::config::robot::RobotKind;

/// One named part of a flat vector.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Slice {
    /// The slice's name (`goal`, `laser`, …).
    pub name: &'static str,
    /// Its first index.
    pub start: usize,
    /// Its width.
    pub len: usize,
}

/// A flat vector's named parts, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// The slices, in order and contiguous.
    pub slices: Vec<Slice>,
}

impl Layout {
    /// Slices of the given names and widths, in order.
    pub fn from_terms(terms: &[(&'static str, usize)]) -> Self {
        let mut start = 0;
        let slices = terms
            .iter()
            .map(|&(name, len)| {
                let s = Slice { name, start, len };
                start += len;
                s
            })
            .collect();
        Self { slices }
    }

    /// Width of the whole vector.
    pub fn size(&self) -> usize {
        self.slices.last().map_or(0, |s| s.start + s.len)
    }

    /// The slice named `name`.
    pub fn slice(&self, name: &str) -> Option<&Slice> {
        self.slices.iter().find(|s| s.name == name)
    }
}

/// Quadruped proprioception: trunk velocity 3, projected gravity 3, joint positions 12, joint
/// velocities 12.
pub const QUADRUPED_PROPRIOCEPTION: [(&str, usize); 4] = [("trunk_velocity", 3), ("projected_gravity", 3), ("joint_positions", 12), ("joint_velocities", 12)];
/// Wheeled proprioception: linear and angular velocity.
pub const WHEELED_PROPRIOCEPTION: [(&str, usize); 2] = [("linear_velocity", 1), ("angular_velocity", 1)];
/// Embodiment parameters. Quadrupeds: trunk size (3) and mass, thigh and calf size (radius,
/// length) and mass. Wheeled: base size (3) and mass.
pub const QUADRUPED_EMBODIMENT: [(&str, usize); 6] = [("trunk_size", 3), ("trunk_mass", 1), ("thigh_size", 2), ("thigh_mass", 1), ("calf_size", 2), ("calf_mass", 1)];
/// Wheeled embodiment parameters: base size (3) and mass.
pub const WHEELED_EMBODIMENT: [(&str, usize); 2] = [("base_size", 3), ("base_mass", 1)];

/// How far along the shortest path the points of [`ObservationTerm::PathAhead`] lie [m].
pub const PATH_AHEAD_DISTANCES: [f64; 2] = [0.5, 1.5];

fn total(terms: &[(&str, usize)]) -> usize {
    terms.iter().map(|(_, n)| n).sum()
}

/// The robot's own action size: 12 target joint angles, or target linear and angular velocity.
pub fn action_size(kind: RobotKind) -> usize {
    match kind {
        RobotKind::Quadruped => 12,
        RobotKind::Wheeled => 2,
    }
}

/// Width of a robot kind's own proprioception.
pub fn proprioception_size(kind: RobotKind) -> usize {
    match kind {
        RobotKind::Quadruped => total(&QUADRUPED_PROPRIOCEPTION),
        RobotKind::Wheeled => total(&WHEELED_PROPRIOCEPTION),
    }
}

/// The size of one term of the expert's observation; `None` when the robot has no such part
/// (the gait phase without a gait prior).
pub fn expert_term_size(term: ObservationTerm, kind: RobotKind, scan: &HeightScan, gait_prior: bool) -> Option<usize> {
    let (nx, ny) = scan.points();
    match term {
        ObservationTerm::LastAction => Some(action_size(kind)),
        ObservationTerm::Proprioception => Some(proprioception_size(kind)),
        ObservationTerm::Goal => Some(2),
        ObservationTerm::TimeLeft => Some(1),
        ObservationTerm::Embodiment => Some(match kind {
            RobotKind::Quadruped => total(&QUADRUPED_EMBODIMENT),
            RobotKind::Wheeled => total(&WHEELED_EMBODIMENT),
        }),
        ObservationTerm::HeightScan | ObservationTerm::HeightScanAboveGround => Some(nx * ny),
        ObservationTerm::GaitPhase => gait_prior.then_some(2),
        ObservationTerm::DriveLimits => (kind == RobotKind::Wheeled).then_some(4),
        ObservationTerm::PathAhead => Some(2 * PATH_AHEAD_DISTANCES.len()),
    }
}

/// The expert's privileged observation: `terms` (`experts.observations`) in order, each the
/// size [`expert_term_size`] gives, those a robot lacks left out.
pub fn expert_layout(kind: RobotKind, terms: &[ObservationTerm], scan: &HeightScan, gait_prior: bool) -> Layout {
    let terms: Vec<(&'static str, usize)> = terms.iter().filter_map(|&t| expert_term_size(t, kind, scan, gait_prior).map(|n| (t.name(), n))).collect();
    Layout::from_terms(&terms)
}

/// The unified action: wheeled velocities first, then the 12 joint targets.
pub fn unified_action_layout() -> Layout {
    Layout::from_terms(&[("wheeled", action_size(RobotKind::Wheeled)), ("quadruped", action_size(RobotKind::Quadruped))])
}

/// Which unified action dimensions a robot of `kind` uses — stated, never inferred from zeros.
pub fn action_mask(kind: RobotKind) -> Vec<bool> {
    let layout = unified_action_layout();
    let used = match kind {
        RobotKind::Wheeled => "wheeled",
        RobotKind::Quadruped => "quadruped",
    };
    layout.slices.iter().flat_map(|s| std::iter::repeat_n(s.name == used, s.len)).collect()
}

/// A robot's own action from a unified one: the slice its kind uses.
pub fn robot_action(kind: RobotKind, unified: &[f32]) -> Vec<f64> {
    let layout = unified_action_layout();
    let used = match kind {
        RobotKind::Wheeled => "wheeled",
        RobotKind::Quadruped => "quadruped",
    };
    let s = layout.slice(used).expect("both kinds have a slice");
    unified[s.start..s.start + s.len].iter().map(|&x| f64::from(x)).collect()
}

/// The unified proprioception: the quadruped's 30, wheeled robots' 2 in the trunk-velocity
/// slots (forward velocity, yaw rate in the first and third) and zeros elsewhere.
pub fn unified_proprioception_size() -> usize {
    proprioception_size(RobotKind::Quadruped).max(proprioception_size(RobotKind::Wheeled))
}

/// The student's unified observation.
pub fn unified_layout(space: &UnifiedSpace) -> Layout {
    let step = unified_action_layout().size() + unified_proprioception_size();
    let mut terms = vec![("goal", 2), ("proprioception", unified_proprioception_size())];
    if space.gait_clock {
        terms.push(("gait_clock", 2));
    }
    terms.extend([("history", space.history_steps * step), ("laser", space.laser.rays)]);
    Layout::from_terms(&terms)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::common::Range;
    use crate::config::experiment::LaserScan;

    fn space() -> UnifiedSpace {
        UnifiedSpace {
            laser: LaserScan { rays: 128, fov: std::f64::consts::FRAC_PI_2, min_range: 0.2, max_range: 8.0, obstacle_min_height: 0.1 },
            history_steps: 5,
            gait_clock: false,
            actions_on_gait_prior: false,
        }
    }

    #[test]
    fn the_gait_clock_follows_the_proprioception() {
        let l = unified_layout(&UnifiedSpace { gait_clock: true, ..space() });
        assert_eq!(
            l.slices.iter().map(|s| (s.name, s.start, s.len)).collect::<Vec<_>>(),
            [("goal", 0, 2), ("proprioception", 2, 30), ("gait_clock", 32, 2), ("history", 34, 220), ("laser", 254, 128)]
        );
    }

    #[test]
    fn the_unified_observation_is_2_30_220_128() {
        let l = unified_layout(&space());
        assert_eq!(l.slices.iter().map(|s| (s.name, s.start, s.len)).collect::<Vec<_>>(), [("goal", 0, 2), ("proprioception", 2, 30), ("history", 32, 220), ("laser", 252, 128)]);
        assert_eq!(l.size(), 380);
    }

    #[test]
    fn expert_layouts_per_kind() {
        let scan = HeightScan { x: Range { min: -1.0, max: 3.0 }, y: Range { min: -2.0, max: 2.0 }, spacing: 0.2, every: 1 };
        let quad = expert_layout(RobotKind::Quadruped, &crate::config::experiment::default_observations(), &scan, false);
        assert_eq!(quad.slice("proprioception").unwrap().len, 30);
        assert_eq!(quad.slice("embodiment").unwrap().len, 10);
        assert_eq!(quad.slice("height_scan").unwrap().len, 21 * 21);
        assert_eq!(quad.size(), 12 + 30 + 2 + 1 + 10 + 441);
        let wheeled = expert_layout(RobotKind::Wheeled, &crate::config::experiment::default_observations(), &scan, false);
        assert_eq!(wheeled.size(), 2 + 2 + 2 + 1 + 4 + 441);
    }

    #[test]
    fn action_masks_are_explicit() {
        let wheeled = action_mask(RobotKind::Wheeled);
        assert_eq!(wheeled.len(), 14);
        assert_eq!(wheeled.iter().filter(|m| **m).count(), 2);
        assert!(wheeled[0] && wheeled[1] && !wheeled[2]);
        let quad = action_mask(RobotKind::Quadruped);
        assert!(!quad[0] && !quad[1] && quad[2..].iter().all(|m| *m));
    }
}
