//! A point mass that drives to a goal: the smallest [`VecEnvironment`] on which PPO has
//! something to learn, so that a test runs the real trainer (rollout, GAE, update, metrics)
//! in seconds, with no physics engine.
//!
//! Each environment holds a point on a plane and a goal 0.5–1 m away in a random direction. It
//! observes the goal relative to itself; its action, clipped to [−1, 1] per axis, is its velocity
//! in m/s for 0.1 s. An episode lasts 20 steps. The reward is ten times the step's decrease of
//! the distance to the goal, plus 1 for every step that ends within 0.1 m of it, which is also
//! what counts as success.

use xnav_core::rng::{Rng, derive};
use xnav_core::task::env::{Ending, EpisodeReport};

use super::environment::VecEnvironment;

const STEP_S: f64 = 0.1;
const EPISODE_STEPS: usize = 20;
const SUCCESS_RADIUS_M: f64 = 0.1;
const PROGRESS_WEIGHT: f64 = 10.0;

struct Episode {
    position: [f64; 2],
    goal: [f64; 2],
    start_distance: f64,
    steps: usize,
    total_return: f64,
    path_m: f64,
}

/// `len` point masses, each episode's goal drawn from a stream of the seed.
pub struct PointMass {
    episodes: Vec<Episode>,
    rng: Rng,
}

impl PointMass {
    /// `len` point masses with goals drawn from `seed`.
    pub fn new(len: usize, seed: u64) -> Self {
        let mut rng = Rng::new(derive(seed, &["point-mass"]));
        let episodes = (0..len).map(|_| Self::fresh_episode(&mut rng)).collect();
        Self { episodes, rng }
    }

    fn fresh_episode(rng: &mut Rng) -> Episode {
        let (angle, distance) = (rng.uniform(0.0, std::f64::consts::TAU), rng.uniform(0.5, 1.0));
        Episode {
            position: [0.0, 0.0],
            goal: [distance * angle.cos(), distance * angle.sin()],
            start_distance: distance,
            steps: 0,
            total_return: 0.0,
            path_m: 0.0,
        }
    }
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

impl VecEnvironment for PointMass {
    fn len(&self) -> usize {
        self.episodes.len()
    }

    fn observation_size(&self) -> usize {
        2
    }

    fn action_size(&self) -> usize {
        2
    }

    fn term_names(&self) -> Vec<&'static str> {
        vec!["progress", "at_goal"]
    }

    fn observations_into(&mut self, out: &mut Vec<f32>) {
        out.clear();
        for e in &self.episodes {
            out.extend([(e.goal[0] - e.position[0]) as f32, (e.goal[1] - e.position[1]) as f32]);
        }
    }

    fn step(&mut self, actions: &[Vec<f64>]) -> (Vec<f64>, Vec<EpisodeReport>) {
        let mut rewards = Vec::with_capacity(self.episodes.len());
        let mut ended = Vec::new();
        for (env, (e, action)) in self.episodes.iter_mut().zip(actions).enumerate() {
            let before = distance(e.position, e.goal);
            let velocity = [action[0].clamp(-1.0, 1.0), action[1].clamp(-1.0, 1.0)];
            let moved = [velocity[0] * STEP_S, velocity[1] * STEP_S];
            e.position = [e.position[0] + moved[0], e.position[1] + moved[1]];
            e.path_m += moved[0].hypot(moved[1]);
            let after = distance(e.position, e.goal);
            let progress = PROGRESS_WEIGHT * (before - after);
            let at_goal = if after < SUCCESS_RADIUS_M { 1.0 } else { 0.0 };
            rewards.push(progress + at_goal);
            e.total_return += progress + at_goal;
            e.steps += 1;
            if e.steps == EPISODE_STEPS {
                let seconds = EPISODE_STEPS as f64 * STEP_S;
                let speed = (e.start_distance - after) / seconds;
                ended.push(EpisodeReport {
                    env,
                    level: 0,
                    ending: Ending::Timeout,
                    success: after < SUCCESS_RADIUS_M,
                    final_goal_distance: after,
                    steps: e.steps,
                    total_return: e.total_return,
                    term_sums: vec![
                        PROGRESS_WEIGHT * (e.start_distance - after),
                        e.total_return - PROGRESS_WEIGHT * (e.start_distance - after),
                    ],
                    progress_speed: speed,
                    speed_to_goal: speed,
                    collisions: 0,
                    path_length: e.path_m,
                    failure: if after < SUCCESS_RADIUS_M {
                        xnav_core::task::failure::Failure::None
                    } else {
                        xnav_core::task::failure::Failure::Timeout
                    },
                });
                *e = Self::fresh_episode(&mut self.rng);
            }
        }
        (rewards, ended)
    }

    /// The way straight to the goal, at full speed.
    fn teacher_actions(&mut self) -> Vec<Vec<f64>> {
        self.episodes
            .iter()
            .map(|e| {
                let (dx, dy) = (e.goal[0] - e.position[0], e.goal[1] - e.position[1]);
                let norm = dx.hypot(dy).max(1e-9);
                vec![dx / norm, dy / norm]
            })
            .collect()
    }

    fn levels(&self) -> Vec<u32> {
        vec![0; self.episodes.len()]
    }

    fn level_count(&self) -> usize {
        1
    }

    fn observation_name(&self, _index: usize) -> &'static str {
        "goal"
    }
}

#[cfg(test)]
mod tests {
    use burn::prelude::Device;
    use xnav_core::config::experiment::Ppo;

    use super::*;
    use crate::ppo::train::Trainer;

    fn ppo() -> Ppo {
        Ppo {
            num_envs: 64,
            steps_per_env: EPISODE_STEPS,
            iterations: 40,
            actor_hidden: vec![32, 32],
            critic_hidden: vec![32, 32],
            max_learning_rate: 1e-2,
            normalize_observations: true,
            checkpoint_every: 10,
            timeout_bootstrap: false,
            ..crate::ppo::algorithm::learning_tests::bandit_ppo()
        }
    }

    /// PPO's whole loop learns to drive to the goal: from the untrained policy's few successes
    /// to most episodes, and the same seed gives the same run.
    #[test]
    fn the_trainer_learns_to_drive_a_point_mass_to_its_goal() {
        let device = Device::flex();
        let run = || {
            let ppo = ppo();
            let mut trainer = Trainer::with_environment(PointMass::new(ppo.num_envs, 5), ppo.clone(), 5, &device);
            (0..ppo.iterations).map(|_| trainer.iterate()).collect::<Vec<_>>()
        };
        // Everything but the wall-clock timings.
        let learned = |metrics: &[crate::ppo::train::IterationMetrics]| -> Vec<Vec<(String, f64)>> {
            metrics
                .iter()
                .map(|m| m.values.iter().filter(|(name, _)| !name.ends_with("_s")).cloned().collect())
                .collect()
        };
        let metrics = run();
        let success = |i: usize| metrics[i].get("success_rate").expect("a success rate");
        let first = success(0);
        let last = success(metrics.len() - 1);
        assert!(first < 0.2, "the untrained policy already succeeds in {:.0}% of episodes", 100.0 * first);
        assert!(
            last > 0.8,
            "after {} iterations the policy succeeds in {:.0}% of episodes (first {:.0}%)",
            metrics.len(),
            100.0 * last,
            100.0 * first
        );
        let returns = |i: usize| metrics[i].get("mean_return").unwrap_or(f64::NAN);
        assert!(returns(metrics.len() - 1) > returns(0), "return {} → {}", returns(0), returns(metrics.len() - 1));
        assert_eq!(learned(&metrics), learned(&run()), "the same seed gave another run");
    }
}
