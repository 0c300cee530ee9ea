//! The game-inspired curriculum of eq. 9: after each episode the robot moves up a level when it
//! ended within σ_close of the goal, down a level when it ended farther than σ_far, and stays
//! otherwise, clamped to [L_min, L_max].

use crate::config::experiment::{AfterTopLevel, Curriculum};

/// The next level after an episode that ended `goal_distance` [m] from the goal; `random_level`
/// is a level drawn uniformly from 0..=max_level, used when a robot succeeds on the top level
/// under [`AfterTopLevel::RandomLevel`].
pub fn next_level(level: u32, goal_distance: f64, curriculum: &Curriculum, max_level: u32, random_level: u32) -> u32 {
    if goal_distance < curriculum.sigma_close {
        if level >= max_level && curriculum.after_top_level == AfterTopLevel::RandomLevel {
            return random_level.min(max_level);
        }
        (level + 1).min(max_level)
    } else if goal_distance > curriculum.sigma_far {
        level.saturating_sub(1)
    } else {
        level
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: Curriculum =
        Curriculum { sigma_close: 0.5, sigma_far: 3.0, start_level: 0, after_top_level: AfterTopLevel::Stay };
    const RANDOM: Curriculum = Curriculum { after_top_level: AfterTopLevel::RandomLevel, ..C };

    #[test]
    fn promotion_demotion_and_staying() {
        assert_eq!(next_level(2, 0.3, &C, 5, 0), 3);
        assert_eq!(next_level(2, 4.0, &C, 5, 0), 1);
        assert_eq!(next_level(2, 1.0, &C, 5, 0), 2);
        // The thresholds themselves: strict inequalities, as in eq. 9.
        assert_eq!(next_level(2, 0.5, &C, 5, 0), 2);
        assert_eq!(next_level(2, 3.0, &C, 5, 0), 2);
    }

    #[test]
    fn clamped_at_both_ends() {
        assert_eq!(next_level(5, 0.1, &C, 5, 1), 5);
        assert_eq!(next_level(0, 9.0, &C, 5, 3), 0);
    }

    #[test]
    fn a_success_on_the_top_level_goes_to_the_drawn_level_only_when_asked() {
        assert_eq!(next_level(5, 0.1, &RANDOM, 5, 1), 1);
        assert_eq!(next_level(5, 0.1, &RANDOM, 5, 9), 5, "clamped to the levels there are");
        // Below the top, and on the top without a success, the rule is eq. 9's.
        assert_eq!(next_level(4, 0.1, &RANDOM, 5, 1), 5);
        assert_eq!(next_level(5, 1.0, &RANDOM, 5, 1), 5);
        assert_eq!(next_level(5, 4.0, &RANDOM, 5, 1), 4);
    }
}
