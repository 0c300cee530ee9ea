//! What PPO's trainer needs of the environments it learns in (rsl_rl's `VecEnv`), and the
//! experts' environments behind it: a [`VecEnv`] of navigation tasks for one robot group.

use xnav_core::rng::{Rng, derive};
use xnav_core::task::env::terms::expert_layout;
use xnav_core::task::env::{EpisodeReport, VecEnv};

use super::setup::ExpertSetup;

/// A batch of environments stepped together. Actions are the policy's raw outputs, one row per
/// environment; an environment that ends an episode resets itself and reports the episode.
pub trait VecEnvironment {
    /// How many environments step side by side.
    fn len(&self) -> usize;
    /// Whether there are none.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Width of one environment's observation.
    fn observation_size(&self) -> usize;
    /// Width of one environment's action.
    fn action_size(&self) -> usize;
    /// The reward terms, in the order of [`EpisodeReport::term_sums`].
    fn term_names(&self) -> Vec<&'static str>;
    /// Every environment's observation, row after row, into `out` (resized to fit).
    fn observations_into(&mut self, out: &mut Vec<f32>);
    /// One step of every environment: the rewards, and the episodes that ended.
    fn step(&mut self, actions: &[Vec<f64>]) -> (Vec<f64>, Vec<EpisodeReport>);
    /// A scripted teacher's raw action in every environment's current state, for the imitation
    /// term of a warm-started run. An environment without a teacher is never asked: a run asks
    /// only when its configuration has an imitation term.
    fn teacher_actions(&mut self) -> Vec<Vec<f64>>;
    /// Every environment's curriculum level (0 where there is no curriculum).
    fn levels(&self) -> Vec<u32>;
    /// How many curriculum levels there are (at least 1).
    fn level_count(&self) -> usize;
    /// Moves every environment to a random point of its episode, drawn from `seed` and the
    /// iteration, so that episodes do not all end in the same step. Nothing by default.
    fn desynchronize(&mut self, _seed: u64, _iteration: usize) {}
    /// The name of the observation slice that holds entry `index` of an observation row, for
    /// an error that names where a non-finite value came from.
    fn observation_name(&self, _index: usize) -> &'static str {
        "?"
    }
}

/// One expert's training environments: navigation tasks of its group's sampled robots.
pub struct ExpertEnvs {
    /// What the environments are made from.
    pub setup: ExpertSetup,
    /// The environments, stepped together.
    pub vec: VecEnv,
}

impl ExpertEnvs {
    /// `count` environments of `setup`'s group, drawn from `seed`.
    pub fn new(setup: ExpertSetup, count: usize, seed: u64) -> Self {
        let envs = setup.make_envs(count, seed);
        let vec = VecEnv::new(envs, setup.threads);
        Self { setup, vec }
    }
}

impl VecEnvironment for ExpertEnvs {
    fn len(&self) -> usize {
        self.vec.len()
    }

    fn observation_size(&self) -> usize {
        self.setup.observation_size()
    }

    fn action_size(&self) -> usize {
        self.setup.action_size()
    }

    fn term_names(&self) -> Vec<&'static str> {
        self.vec.envs[0].term_names()
    }

    fn observations_into(&mut self, out: &mut Vec<f32>) {
        self.vec.expert_observations_into(out);
    }

    fn step(&mut self, actions: &[Vec<f64>]) -> (Vec<f64>, Vec<EpisodeReport>) {
        let commands = super::walking::joint_commands(&mut self.vec, actions, self.setup.locomotion());
        self.vec.step(&commands)
    }

    fn teacher_actions(&mut self) -> Vec<Vec<f64>> {
        self.vec.goal_seeking_raw_actions()
    }

    fn levels(&self) -> Vec<u32> {
        self.vec.envs.iter().map(|e| e.level).collect()
    }

    fn level_count(&self) -> usize {
        self.setup.grid.levels as usize
    }

    fn desynchronize(&mut self, seed: u64, iteration: usize) {
        let mut rng = Rng::new(derive(seed, &["desynchronize", &iteration.to_string()]));
        for env in &mut self.vec.envs {
            let steps = env.steps_per_episode() as u64;
            env.start_late(rng.below(steps) as usize);
        }
    }

    fn observation_name(&self, index: usize) -> &'static str {
        let layout = expert_layout(
            self.setup.group.kind(),
            self.setup.settings.experts.observations_of(self.setup.group),
            &self.setup.settings.experts.height_scan,
            self.setup.action_prior().is_some(),
        );
        layout.slices.iter().find(|s| (s.start..s.start + s.len).contains(&index)).map_or("?", |s| s.name)
    }
}
