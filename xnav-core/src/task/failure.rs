//! Why an episode or trial failed: `none` (it succeeded), `timeout` (it ran out of time away
//! from the goal, still moving or at least not pinned), `stuck` (pinned against an obstacle),
//! `fell` or `diverged`.
//!
//! Stuck is decided over the episode's last [`StuckRule::window`] seconds: the base touched an
//! obstacle on at least one of those steps and the distance to the goal (geodesic where the
//! environment has it, straight-line otherwise) fell by less than [`StuckRule::min_progress`].
//! Contact on one step suffices because a velocity servo pressing into a wall bounces in and
//! out of contact; progress, not displacement, because a robot sliding along a wall or rocking
//! against it moves without getting closer.

use serde::{Deserialize, Serialize};

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Ending {
    /// Ran the full episode length (bootstrapping continues through it).
    Timeout,
    /// The robot fell.
    Fell,
    /// The simulation left physical behaviour (a non-finite state, an impossible speed, or a
    /// failure inside the physics engine): a failure, and the episode starts anew.
    Diverged,
}

impl Ending {
    /// The name trial records and reports use (`termination`).
    pub fn name(self) -> &'static str {
        match self {
            Ending::Timeout => "timeout",
            Ending::Fell => "fell",
            Ending::Diverged => "diverged",
        }
    }
}

/// Why an episode ended without success, or `None` for a success.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Failure {
    /// It ended within the success radius.
    None,
    /// It ran all its steps away from the goal, not pinned against an obstacle.
    Timeout,
    /// It ran all its steps away from the goal, pinned against an obstacle (see the module docs).
    Stuck,
    /// The robot fell.
    Fell,
    /// The simulation blew up.
    Diverged,
}

impl Failure {
    /// The name trial records, `metrics.csv` and reports use.
    pub fn name(self) -> &'static str {
        match self {
            Failure::None => "none",
            Failure::Timeout => "timeout",
            Failure::Stuck => "stuck",
            Failure::Fell => "fell",
            Failure::Diverged => "diverged",
        }
    }

    /// Every failure, in the order reports list them.
    pub const ALL: [Failure; 5] = [Failure::None, Failure::Timeout, Failure::Stuck, Failure::Fell, Failure::Diverged];
}

/// When a timed-out episode counts as stuck.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StuckRule {
    /// The final stretch of the episode that is judged [s] (default 3).
    pub window: f64,
    /// Less progress toward the goal than this over the window, with contact, is stuck [m]
    /// (default 0.1).
    pub min_progress: f64,
}

impl Default for StuckRule {
    fn default() -> Self {
        Self { window: 3.0, min_progress: 0.1 }
    }
}

/// The last steps of an episode: each step's distance to the goal and whether the base touched
/// an obstacle, in a ring of fixed capacity.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MotionWindow {
    distances: std::collections::VecDeque<f64>,
    contacts: std::collections::VecDeque<bool>,
    capacity: usize,
}

impl MotionWindow {
    /// A window of `rule.window` seconds at control steps of `dt` seconds.
    pub fn new(rule: &StuckRule, dt: f64) -> Self {
        let capacity = (rule.window / dt).round().max(1.0) as usize;
        Self { distances: Default::default(), contacts: Default::default(), capacity }
    }

    /// Forgets every step (a new episode).
    pub fn clear(&mut self) {
        self.distances.clear();
        self.contacts.clear();
    }

    /// Records a step that ended `distance` from the goal, touching an obstacle or not. The
    /// window keeps one distance more than its steps: the distance before its first step.
    pub fn push(&mut self, distance: f64, touched: bool) {
        if self.distances.len() > self.capacity {
            self.distances.pop_front();
        }
        self.distances.push_back(distance);
        if self.contacts.len() == self.capacity {
            self.contacts.pop_front();
        }
        self.contacts.push_back(touched);
    }

    /// Whether the window is pinned: full, with contact on a step of it and less than
    /// `rule.min_progress` of progress from its first distance to its last.
    pub fn is_stuck(&self, rule: &StuckRule) -> bool {
        if self.distances.len() <= self.capacity {
            return false;
        }
        let progress = self.distances.front().copied().unwrap_or(0.0) - self.distances.back().copied().unwrap_or(0.0);
        self.contacts.iter().any(|&c| c) && progress < rule.min_progress
    }
}

/// The failure of an episode that ended by `ending`, with `success`, its last steps in `window`.
pub fn classify(success: bool, ending: Ending, window: &MotionWindow, rule: &StuckRule) -> Failure {
    match ending {
        _ if success => Failure::None,
        Ending::Fell => Failure::Fell,
        Ending::Diverged => Failure::Diverged,
        Ending::Timeout if window.is_stuck(rule) => Failure::Stuck,
        Ending::Timeout => Failure::Timeout,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window_of(steps: &[(f64, bool)]) -> MotionWindow {
        let mut w = MotionWindow::new(&StuckRule::default(), 0.02);
        for &(d, c) in steps {
            w.push(d, c);
        }
        w
    }

    #[test]
    fn pinned_against_a_wall_is_stuck_and_moving_is_not() {
        let rule = StuckRule::default();
        // 200 steps (4 s) 2 m from the goal, touching every other step: stuck.
        let pinned: Vec<(f64, bool)> = (0..200).map(|k| (2.0 + 0.01 * (k % 3) as f64, k % 2 == 0)).collect();
        assert_eq!(classify(false, Ending::Timeout, &window_of(&pinned), &rule), Failure::Stuck);
        // The same distances without contact: a timeout (waiting, circling, lost).
        let free: Vec<(f64, bool)> = pinned.iter().map(|&(d, _)| (d, false)).collect();
        assert_eq!(classify(false, Ending::Timeout, &window_of(&free), &rule), Failure::Timeout);
        // Touching while closing in at 0.2 m/s (0.6 m over the window): not stuck.
        let sliding: Vec<(f64, bool)> = (0..200).map(|k| (3.0 - 0.004 * k as f64, true)).collect();
        assert_eq!(classify(false, Ending::Timeout, &window_of(&sliding), &rule), Failure::Timeout);
        // Progress just below the threshold over exactly the window's 150 steps is stuck.
        let creeping: Vec<(f64, bool)> = (0..=150).map(|k| (3.0 - 0.09 * k as f64 / 150.0, true)).collect();
        assert!(window_of(&creeping).is_stuck(&rule));
        // A window not yet full (an episode shorter than 3 s) never is.
        assert!(!window_of(&pinned[..100]).is_stuck(&rule));
    }

    #[test]
    fn success_and_endings_take_precedence() {
        let rule = StuckRule::default();
        let pinned: Vec<(f64, bool)> = (0..200).map(|_| (0.3, true)).collect();
        let w = window_of(&pinned);
        assert_eq!(
            classify(true, Ending::Timeout, &w, &rule),
            Failure::None,
            "a success pressed against an obstacle at the goal is a success"
        );
        assert_eq!(classify(false, Ending::Fell, &w, &rule), Failure::Fell);
        assert_eq!(classify(false, Ending::Diverged, &w, &rule), Failure::Diverged);
        assert_eq!(Failure::ALL.map(Failure::name), ["none", "timeout", "stuck", "fell", "diverged"]);
    }
}
