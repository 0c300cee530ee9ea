//! The game-inspired curriculum of eq. 9: after each episode the robot moves up a level when it
//! ended within σ_close of the goal, down a level when it ended farther than σ_far, and stays
//! otherwise, clamped to [L_min, L_max].

use crate::config::experiment::Curriculum;

/// The next level after an episode that ended `goal_distance` [m] from the goal.
pub fn next_level(level: u32, goal_distance: f64, curriculum: &Curriculum, max_level: u32) -> u32 {
    if goal_distance < curriculum.sigma_close {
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

    const C: Curriculum = Curriculum { sigma_close: 0.5, sigma_far: 3.0, start_level: 0 };

    #[test]
    fn promotion_demotion_and_staying() {
        assert_eq!(next_level(2, 0.3, &C, 5), 3);
        assert_eq!(next_level(2, 4.0, &C, 5), 1);
        assert_eq!(next_level(2, 1.0, &C, 5), 2);
        // The thresholds themselves: strict inequalities, as in eq. 9.
        assert_eq!(next_level(2, 0.5, &C, 5), 2);
        assert_eq!(next_level(2, 3.0, &C, 5), 2);
    }

    #[test]
    fn clamped_at_both_ends() {
        assert_eq!(next_level(5, 0.1, &C, 5), 5);
        assert_eq!(next_level(0, 9.0, &C, 5), 0);
    }
}
