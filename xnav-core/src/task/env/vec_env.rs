//! Many environments stepped at once on a thread pool.

use super::*;

/// Many environments of one group, stepped on a rayon pool of `threads` threads. Each
/// environment is independent and owns its random streams, and results are gathered in
/// environment order, so they do not depend on the thread count.
pub struct VecEnv {
    /// The environments, in order.
    pub envs: Vec<NavEnv>,
    pool: rayon::ThreadPool,
    observation_buffers: Vec<Vec<f32>>,
}

impl VecEnv {
    /// `envs`, stepped on `threads` threads.
    pub fn new(envs: Vec<NavEnv>, threads: usize) -> Self {
        let pool = crate::numerics::thread_pool(threads).expect("a thread pool");
        let observation_buffers = vec![Vec::new(); envs.len()];
        Self { envs, pool, observation_buffers }
    }

    /// Environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Puts each environment at (level, episode count, episode in progress), replaying the
    /// episodes on the pool.
    pub fn restore_mid_episode(&mut self, states: Vec<(u32, u64, EpisodeProgress)>) {
        use rayon::prelude::*;
        let envs = &mut self.envs;
        self.pool.install(|| {
            envs.par_iter_mut()
                .zip(states.par_iter())
                .for_each(|(e, (level, count, progress))| e.restore_mid_episode(*level, *count, progress))
        });
    }

    /// Every environment's [`NavEnv::goal_seeking_raw_action`], computed on the pool (a new
    /// episode plans its shortest path on first use).
    pub fn goal_seeking_raw_actions(&mut self) -> Vec<Vec<f64>> {
        use rayon::prelude::*;
        let envs = &mut self.envs;
        self.pool.install(|| envs.par_iter_mut().map(NavEnv::goal_seeking_raw_action).collect())
    }

    /// Each environment's [`NavEnv::expert_command`] for its raw expert action (on the pool: a
    /// residual expert runs the scripted controller first).
    pub fn expert_commands(&mut self, raw: &[Vec<f64>]) -> Vec<Vec<f64>> {
        use rayon::prelude::*;
        let envs = &mut self.envs;
        self.pool.install(|| envs.par_iter_mut().zip(raw.par_iter()).map(|(env, a)| env.expert_command(a)).collect())
    }

    /// Every environment's locomotion observation ([`NavEnv::walk_observation_into`]) for its
    /// `[forward, yaw]` command, row after row, into `out`: what a locomotion policy under an
    /// expert on learned locomotion walks from.
    pub fn walk_observations_into(&self, commands: &[Vec<f64>], out: &mut Vec<f32>) {
        let mut one = Vec::new();
        out.clear();
        for (env, c) in self.envs.iter().zip(commands) {
            let command = crate::task::locomotion::VelocityCommand { forward: c[0], lateral: 0.0, yaw: c[1] };
            env.walk_observation_into(&command, &mut one);
            out.extend_from_slice(&one);
        }
    }

    /// Whether the experts' actions are commands to a learned locomotion.
    pub fn walks_on_locomotion(&self) -> bool {
        self.envs.first().is_some_and(|e| e.walks_on_locomotion().is_some())
    }

    /// Whether the experts' raw actions are residuals on the scripted controller's.
    pub fn residual_to_controller(&self) -> bool {
        self.envs.first().is_some_and(|e| e.residual_to_controller)
    }

    /// Every environment's privileged observation, row after row, into `out` (computed on the
    /// pool: the height scan's ray casts are a large part of a wheeled robot's step).
    pub fn expert_observations_into(&mut self, out: &mut Vec<f32>) {
        use rayon::prelude::*;
        let envs = &self.envs;
        let buffers = &mut self.observation_buffers;
        self.pool
            .install(|| buffers.par_iter_mut().zip(envs.par_iter()).for_each(|(b, e)| e.expert_observation_into(b)));
        out.clear();
        for b in &self.observation_buffers {
            out.extend_from_slice(b);
        }
    }

    /// Every environment's unified observation (the student's, with its depth-camera laser),
    /// computed on the pool.
    pub fn unified_observations(&self) -> Vec<Vec<f32>> {
        use rayon::prelude::*;
        let envs = &self.envs;
        self.pool.install(|| envs.par_iter().map(NavEnv::unified_observation).collect())
    }

    /// Steps every environment with its action; returns rewards and finished episodes, in
    /// environment order.
    pub fn step(&mut self, actions: &[Vec<f64>]) -> (Vec<f64>, Vec<EpisodeReport>) {
        use rayon::prelude::*;
        let envs = &mut self.envs;
        let results: Vec<(f64, Option<EpisodeReport>)> =
            self.pool.install(|| envs.par_iter_mut().zip(actions.par_iter()).map(|(e, a)| e.step(a)).collect());
        let rewards = results.iter().map(|(r, _)| *r).collect();
        let episodes = results.into_iter().filter_map(|(_, e)| e).collect();
        (rewards, episodes)
    }
}
