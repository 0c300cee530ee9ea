//! Episodes of the navigation task under a scripted policy, without learning (`task rollout`):
//! what the task's rewards, endings and observations do before any network is involved.

use crate::rng::{Rng, derive};
use crate::task::env::{EpisodeReport, VecEnv};
use crate::task::layout::action_size;

/// Who acts in a scripted rollout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScriptedPolicy {
    /// Uniform actions in [−1, 1].
    Random,
    /// All-zero actions.
    Zero,
    /// The privileged controller (`NavEnv::goal_seeking_action`).
    GoalSeeking,
}

/// Which observation a rollout computes at every step, as a policy would need it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObservationKind {
    /// The expert's privileged observation.
    Expert,
    /// The student's unified observation (with the depth camera's laser).
    Unified,
}

/// What turns a controller's commands into what the environments execute.
pub type WalkFn<'a> = dyn FnMut(&VecEnv, Vec<Vec<f64>>) -> Vec<Vec<f64>> + 'a;

/// Runs `vec`'s environments until `episodes` episodes have ended, every environment held at
/// `level` when one is given (`NavEnv::fix_level`). Each step computes `observation` for every
/// environment on the pool, as a policy would, and `policy` acts; a random policy draws from
/// `seed`. The controller's commands go through `walk` before they are executed: the joint
/// targets of a group that walks on learned locomotion, where the caller has its policy (the
/// identity otherwise). Returns the reports in the order the episodes ended, and the
/// observation's width.
pub fn scripted_episodes(
    vec: &mut VecEnv,
    policy: ScriptedPolicy,
    observation: ObservationKind,
    episodes: usize,
    level: Option<u32>,
    seed: u64,
    walk: &mut WalkFn,
) -> (Vec<EpisodeReport>, usize) {
    if level.is_some() {
        for e in &mut vec.envs {
            e.fix_level(level);
        }
    }
    let mut rng = Rng::new(derive(seed, &["rollout-policy"]));
    let (mut done, mut width, mut expert) = (Vec::new(), 0, Vec::new());
    while done.len() < episodes {
        width = match observation {
            ObservationKind::Expert => {
                vec.expert_observations_into(&mut expert);
                expert.len() / vec.envs.len().max(1)
            }
            ObservationKind::Unified => vec.unified_observations().first().map_or(0, Vec::len),
        };
        let actions: Vec<Vec<f64>> = match policy {
            ScriptedPolicy::GoalSeeking => {
                let commands = vec.envs.iter_mut().map(|e| e.goal_seeking_action()).collect();
                walk(vec, commands)
            }
            ScriptedPolicy::Zero => vec.envs.iter().map(|e| vec![0.0; action_size(e.kind())]).collect(),
            ScriptedPolicy::Random => {
                vec.envs.iter().map(|e| (0..action_size(e.kind())).map(|_| rng.uniform(-1.0, 1.0)).collect()).collect()
            }
        };
        let (_, finished) = vec.step(&actions);
        done.extend(finished);
    }
    done.truncate(episodes);
    (done, width)
}
