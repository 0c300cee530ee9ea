//! The declared terminations (`experts.terminations`), one pure function each: whether the
//! robot's state after a control step ends its episode as a fall.

use crate::config::experiment::Termination;

/// What a termination reads of the robot after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrunkState {
    /// The trunk (the base link) touches the ground.
    pub touches_ground: bool,
    /// The z component of gravity's unit vector in the trunk's frame: −1 upright, 0 on its side.
    pub projected_gravity_z: f64,
}

/// Whether `termination` holds for `state`.
pub fn terminates(termination: &Termination, state: &TrunkState) -> bool {
    match *termination {
        Termination::TrunkContact => state.touches_ground,
        // The trunk's up axis makes the angle acos(−g_z) with the world's.
        Termination::Tilt { max_degrees } => state.projected_gravity_z > -(max_degrees.to_radians().cos()),
    }
}

/// Whether any of `terminations` holds.
pub fn any_terminates(terminations: &[Termination], state: &TrunkState) -> bool {
    terminations.iter().any(|t| terminates(t, state))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tilted(degrees: f64) -> TrunkState {
        TrunkState { touches_ground: false, projected_gravity_z: -degrees.to_radians().cos() }
    }

    #[test]
    fn a_tilt_past_the_limit_ends_the_episode_and_one_below_does_not() {
        let tilt = Termination::Tilt { max_degrees: 60.0 };
        assert!(!terminates(&tilt, &tilted(0.0)));
        assert!(!terminates(&tilt, &tilted(59.0)));
        assert!(terminates(&tilt, &tilted(61.0)));
        assert!(terminates(&tilt, &tilted(180.0)));
        assert!(!terminates(&Termination::Tilt { max_degrees: 90.0 }, &tilted(80.0)));
    }

    #[test]
    fn trunk_contact_ends_the_episode_whatever_the_tilt() {
        let upright_on_the_ground = TrunkState { touches_ground: true, projected_gravity_z: -1.0 };
        assert!(terminates(&Termination::TrunkContact, &upright_on_the_ground));
        assert!(!terminates(&Termination::TrunkContact, &tilted(80.0)));
    }

    #[test]
    fn no_termination_declared_never_ends_an_episode() {
        assert!(!any_terminates(&[], &TrunkState { touches_ground: true, projected_gravity_z: 1.0 }));
        assert!(any_terminates(&crate::config::experiment::default_terminations(), &tilted(70.0)));
    }
}
