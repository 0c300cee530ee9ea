//! How much a student's executed action moves when one of its inputs changes, on windows of
//! demonstrations: the goal turned by 45° about the robot, or the history (its past actions
//! and proprioception), the laser or the gait clock replaced by another demonstration's of the
//! same group.
//! A student that steers moves with the goal; one that copies its past actions moves with the
//! history (the "copycat" failure of imitation with observation histories).

use serde::Serialize;

use xnav_core::config::robot::RobotGroup;
use xnav_core::rng::Rng;
use xnav_core::task::demos::DemoSet;
use xnav_core::task::layout::action_mask;

use super::policy::Policy;

/// Mean squared changes of the executed action (in the action's own units, over the
/// dimensions the robot uses), and its error against the demonstrated action.
#[derive(Debug, Clone, Serialize)]
pub struct Sensitivity {
    /// The group of the demonstrations.
    pub group: String,
    /// Windows sampled.
    pub windows: usize,
    /// The executed action against the demonstrated one.
    pub error_to_demonstration: f64,
    /// With the goal turned by 45° about the robot.
    pub goal_turned_45_deg: f64,
    /// With the history taken from another demonstration.
    pub history_replaced: f64,
    /// With the laser scan taken from another demonstration.
    pub laser_replaced: f64,
    /// With `unified.gait_clock`: the trot's phase taken from another demonstration.
    pub gait_clock_replaced: Option<f64>,
}

/// Steps fed before the action that is read: enough to fill any window of the methods here.
const WARMUP: usize = 8;

/// `windows` windows of `group`'s episodes, drawn from `seed`; `None` if it has no episode
/// longer than the warm-up.
pub fn sensitivity(
    set: &DemoSet,
    policy: &mut dyn Policy,
    group: RobotGroup,
    windows: usize,
    seed: u64,
) -> Option<Sensitivity> {
    let d = set.observation_size();
    let slice = |name: &str| set.observation.slice(name).map(|s| (s.start, s.len));
    let episodes: Vec<usize> = (0..set.episodes.len())
        .filter(|&e| set.episodes[e].group == group && set.episodes[e].steps() > WARMUP)
        .collect();
    if episodes.is_empty() {
        return None;
    }
    let mut rng = Rng::new(seed);
    let draw = |rng: &mut Rng| {
        let e = episodes[rng.below(episodes.len() as u64) as usize];
        (e, WARMUP - 1 + rng.below((set.episodes[e].steps() - WARMUP + 1) as u64) as usize)
    };
    // (episode, step read) and the other demonstration's (episode, step) a replacement comes from.
    let samples: Vec<((usize, usize), (usize, usize))> =
        (0..windows).map(|_| (draw(&mut rng), draw(&mut rng))).collect();
    let observation = |(e, t): (usize, usize), k: usize| {
        &set.episodes[e].observations[(t + 1 - WARMUP + k) * d..(t + 2 - WARMUP + k) * d]
    };
    let mut run = |change: &dyn Fn(&mut [f32], &[f32])| {
        policy.start(&vec![group.kind(); samples.len()]);
        let mut out = Vec::new();
        for k in 0..WARMUP {
            let batch: Vec<Vec<f32>> = samples
                .iter()
                .map(|&(this, other)| {
                    let mut x = observation(this, k).to_vec();
                    change(&mut x, observation(other, k));
                    x
                })
                .collect();
            out = policy.act(&batch);
        }
        out
    };
    let replace = |name: &'static str| {
        let (start, len) = slice(name).unwrap_or((0, 0));
        move |x: &mut [f32], other: &[f32]| x[start..start + len].copy_from_slice(&other[start..start + len])
    };
    let base = run(&|_, _| {});
    let (goal_start, _) = slice("goal").expect("the unified observation has a goal");
    let (cos, sin) = (std::f32::consts::FRAC_PI_4.cos(), std::f32::consts::FRAC_PI_4.sin());
    let turned = run(&|x: &mut [f32], _: &[f32]| {
        let (gx, gy) = (x[goal_start], x[goal_start + 1]);
        x[goal_start] = cos * gx - sin * gy;
        x[goal_start + 1] = sin * gx + cos * gy;
    });
    let history = run(&replace("history"));
    let laser = run(&replace("laser"));
    let clock = slice("gait_clock").map(|_| run(&replace("gait_clock")));
    let demonstrated: Vec<Vec<f32>> =
        samples.iter().map(|&((e, t), _)| set.episodes[e].actions[t * 14..(t + 1) * 14].to_vec()).collect();
    let mask = action_mask(group.kind());
    let mean_square = |a: &[Vec<f32>], b: &[Vec<f32>]| {
        let (mut sum, mut n) = (0.0f64, 0.0f64);
        for (x, y) in a.iter().zip(b) {
            for k in (0..x.len()).filter(|&k| mask[k]) {
                sum += f64::from(x[k] - y[k]).powi(2);
                n += 1.0;
            }
        }
        sum / n.max(1.0)
    };
    Some(Sensitivity {
        group: group.snake_name().to_string(),
        windows,
        error_to_demonstration: mean_square(&base, &demonstrated),
        goal_turned_45_deg: mean_square(&base, &turned),
        history_replaced: mean_square(&base, &history),
        laser_replaced: mean_square(&base, &laser),
        gait_clock_replaced: clock.map(|c| mean_square(&base, &c)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use xnav_core::config::robot::RobotKind;
    use xnav_core::task::demos::DemoEpisode;
    use xnav_core::task::layout::Layout;

    /// A wheeled "student" whose forward and yaw commands are the goal's x and y, and which
    /// reads nothing else.
    struct GoalEcho;

    impl Policy for GoalEcho {
        fn method(&self) -> &str {
            "goal_echo"
        }
        fn start(&mut self, _: &[RobotKind]) {}
        fn reset(&mut self, _: usize) {}
        fn act(&mut self, observations: &[Vec<f32>]) -> Vec<Vec<f32>> {
            observations.iter().map(|o| (0..14).map(|k| if k < 2 { o[k] } else { 0.0 }).collect()).collect()
        }
        fn network_evaluations(&self) -> usize {
            0
        }
    }

    /// Wheeled episodes whose goal is (1, 0) at every step, whose history and laser vary, and
    /// whose demonstrated action is (1, 0.5).
    fn set() -> DemoSet {
        let observation = Layout::from_terms(&[("goal", 2), ("history", 3), ("laser", 4)]);
        let episodes = (0..3)
            .map(|e| {
                let steps = 20;
                let observations = (0..steps)
                    .flat_map(|t| [1.0, 0.0, t as f32, e as f32, 1.0, 2.0, 3.0, t as f32, e as f32])
                    .collect();
                let actions =
                    (0..steps).flat_map(|_| (0..14).map(|k| [1.0, 0.5].get(k).copied().unwrap_or(0.0))).collect();
                DemoEpisode {
                    episode_id: e,
                    expert_id: "wheeled".into(),
                    group: RobotGroup::Wheeled,
                    embodiment_id: e,
                    level: 0,
                    success: true,
                    final_goal_distance: 0.0,
                    observations,
                    actions,
                }
            })
            .collect();
        DemoSet { observation, episodes }
    }

    #[test]
    fn a_policy_that_reads_only_the_goal_moves_with_the_goal_alone() {
        let s = sensitivity(&set(), &mut GoalEcho, RobotGroup::Wheeled, 32, 1).unwrap();
        // (1, 0) turned by 45° is (0.707, 0.707): each of the two commands moves by 0.293 or
        // 0.707, a mean square of (0.293² + 0.707²) / 2 = 0.293.
        assert!((s.goal_turned_45_deg - (1.0 - std::f64::consts::FRAC_1_SQRT_2)).abs() < 1e-6, "{s:?}");
        assert_eq!((s.history_replaced, s.laser_replaced, s.gait_clock_replaced), (0.0, 0.0, None));
        // It commands (1, 0) where the demonstration did (1, 0.5).
        assert!((s.error_to_demonstration - 0.125).abs() < 1e-9, "{s:?}");
        assert_eq!(s.windows, 32);
        assert!(sensitivity(&set(), &mut GoalEcho, RobotGroup::SmallQuad, 32, 1).is_none());
    }
}
