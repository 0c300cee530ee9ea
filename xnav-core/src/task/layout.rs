//! Observation and action layouts: named slices whose sizes are computed from the list of terms,
//! never stored by hand. The observation terms themselves (each one's width and writer) are in
//! [`crate::task::env::terms`]; here are the widths of the robot parts they are made of and the
//! unified action.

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
pub const QUADRUPED_PROPRIOCEPTION: [(&str, usize); 4] =
    [("trunk_velocity", 3), ("projected_gravity", 3), ("joint_positions", 12), ("joint_velocities", 12)];
/// Wheeled proprioception: linear and angular velocity.
pub const WHEELED_PROPRIOCEPTION: [(&str, usize); 2] = [("linear_velocity", 1), ("angular_velocity", 1)];
/// Embodiment parameters. Quadrupeds: trunk size (3) and mass, thigh and calf size (radius,
/// length) and mass. Wheeled: base size (3) and mass.
pub const QUADRUPED_EMBODIMENT: [(&str, usize); 6] =
    [("trunk_size", 3), ("trunk_mass", 1), ("thigh_size", 2), ("thigh_mass", 1), ("calf_size", 2), ("calf_mass", 1)];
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

/// Width of a robot kind's embodiment parameters.
pub fn embodiment_size(kind: RobotKind) -> usize {
    match kind {
        RobotKind::Quadruped => total(&QUADRUPED_EMBODIMENT),
        RobotKind::Wheeled => total(&WHEELED_EMBODIMENT),
    }
}

/// Where a wheeled robot's proprioception (forward velocity, yaw rate) sits in the unified one:
/// the quadruped's trunk-velocity slots x and z.
pub const WHEELED_IN_UNIFIED_PROPRIOCEPTION: [usize; 2] = [0, 2];

/// Width of a robot kind's own proprioception.
pub fn proprioception_size(kind: RobotKind) -> usize {
    match kind {
        RobotKind::Quadruped => total(&QUADRUPED_PROPRIOCEPTION),
        RobotKind::Wheeled => total(&WHEELED_PROPRIOCEPTION),
    }
}

/// The unified action: wheeled velocities first, then the 12 joint targets.
pub fn unified_action_layout() -> Layout {
    Layout::from_terms(&[
        ("wheeled", action_size(RobotKind::Wheeled)),
        ("quadruped", action_size(RobotKind::Quadruped)),
    ])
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

#[cfg(test)]
mod tests {
    use super::*;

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
