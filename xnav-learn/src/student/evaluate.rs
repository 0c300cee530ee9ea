//! A student's score against its teacher's: both drive the same held-out embodiments (seeds apart
//! from collection's) on the same subfields of one level, one episode per environment. The
//! student acts without the gait prior (its actions are the whole joint targets) and sees only
//! the unified observation; the expert sees its privileged one.

use serde::Serialize;

use xnav_core::task::env::{Ending, EpisodeReport, VecEnv};
use xnav_core::task::layout::robot_action;

use super::policy::Policy;
use crate::ppo::checkpoint::ExpertPolicy;
use crate::ppo::train::ExpertSetup;

/// A student's (or its expert's) score on held-out embodiments of one group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    /// The group.
    pub group: String,
    /// The curriculum level of the subfields.
    pub level: u32,
    /// Episodes, one embodiment each.
    pub episodes: usize,
    /// Share that ended at the goal.
    pub success_rate: f64,
    /// Share that ended in a fall.
    pub fall_rate: f64,
    /// Mean distance to the goal at the end [m].
    pub mean_final_goal_distance_m: f64,
    /// Mean forward speed [m/s].
    pub mean_forward_speed_mps: f64,
}

fn score(setup: &ExpertSetup, level: u32, episodes: &[EpisodeReport]) -> Score {
    let n = episodes.len().max(1) as f64;
    Score {
        group: setup.group.snake_name().into(),
        level,
        episodes: episodes.len(),
        success_rate: episodes.iter().filter(|e| e.success).count() as f64 / n,
        fall_rate: episodes.iter().filter(|e| e.ending == Ending::Fell).count() as f64 / n,
        mean_final_goal_distance_m: episodes.iter().map(|e| e.final_goal_distance).sum::<f64>() / n,
        mean_forward_speed_mps: episodes.iter().map(|e| e.progress_speed).sum::<f64>() / n,
    }
}

fn envs(setup: &ExpertSetup, level: u32, count: usize, seed: u64, gait_prior: bool) -> VecEnv {
    let mut envs = setup.make_envs(count, seed);
    for e in &mut envs {
        e.use_gait_prior(gait_prior);
        e.fix_level(Some(level));
    }
    VecEnv::new(envs, setup.threads)
}

/// Steps until every environment finished its first episode.
fn first_episodes(
    venv: &mut VecEnv,
    mut actions: impl FnMut(&mut VecEnv) -> Vec<Vec<f64>>,
    mut on_step: impl FnMut(usize, usize),
) -> Vec<EpisodeReport> {
    let count = venv.len();
    let mut finished: Vec<Option<EpisodeReport>> = vec![None; count];
    let mut steps = 0;
    while finished.iter().any(Option::is_none) {
        let a = actions(venv);
        let (_, reports) = venv.step(&a);
        for r in reports {
            let slot = &mut finished[r.env];
            if slot.is_none() {
                *slot = Some(r);
            }
        }
        steps += 1;
        on_step(steps, finished.iter().flatten().count());
    }
    finished.into_iter().flatten().collect()
}

/// The student on `count` episodes; also returns its network evaluations per action.
pub fn evaluate_student(
    setup: &ExpertSetup,
    policy: &mut dyn Policy,
    level: u32,
    count: usize,
    seed: u64,
    on_step: impl FnMut(usize, usize),
) -> (Score, f64) {
    let mut venv = envs(setup, level, count, seed, setup.settings.unified.actions_on_gait_prior);
    let kind = setup.group.kind();
    policy.start(&vec![kind; count]);
    let mut actions_taken = 0usize;
    let reports = first_episodes(
        &mut venv,
        |venv| {
            let obs = venv.unified_observations();
            let unified = policy.act(&obs);
            actions_taken += unified.len();
            unified.iter().map(|a| robot_action(kind, a)).collect()
        },
        on_step,
    );
    (score(setup, level, &reports), policy.network_evaluations() as f64 / actions_taken.max(1) as f64)
}

/// The expert on exactly the environments [`evaluate_student`] gets for the same arguments.
pub fn evaluate_expert(setup: &ExpertSetup, expert: &ExpertPolicy, level: u32, count: usize, seed: u64) -> Score {
    let mut venv = envs(setup, level, count, seed, true);
    let mut obs = Vec::new();
    let reports = first_episodes(
        &mut venv,
        |venv| {
            venv.expert_observations_into(&mut obs);
            crate::ppo::walking::joint_commands(venv, &expert.act(&obs), setup.locomotion())
        },
        |_, _| {},
    );
    score(setup, level, &reports)
}
