//! An expert's score on stated levels of its training grid: fresh environments (seeds apart from
//! training's), the level held fixed, the mean action, one episode per environment.

use serde::Serialize;

use xnav_core::rng::derive;
use xnav_core::task::env::{Ending, EpisodeReport, VecEnv};

use super::checkpoint::ExpertPolicy;
use super::setup::ExpertSetup;

/// An expert's (or the privileged controller's) score over fixed levels.
#[derive(Debug, Clone, Serialize)]
pub struct ExpertScore {
    /// The levels evaluated.
    pub levels: Vec<u32>,
    /// Episodes over all levels.
    pub episodes: usize,
    /// Share of episodes that ended at the goal.
    pub success_rate: f64,
    /// Share of episodes that ended in a fall.
    pub fall_rate: f64,
    /// Mean forward speed of the base over the episodes [m/s].
    pub mean_forward_speed_mps: f64,
    /// Speed toward the goal until it was first reached ([`EpisodeReport::speed_to_goal`]).
    pub mean_speed_to_goal_mps: f64,
    /// Mean distance to the goal when the episodes ended [m].
    pub mean_final_goal_distance_m: f64,
    /// The same numbers level by level.
    pub per_level: Vec<LevelScore>,
}

/// One level's share of an [`ExpertScore`].
#[derive(Debug, Clone, Serialize)]
pub struct LevelScore {
    /// The curriculum level.
    pub level: u32,
    /// Episodes at this level.
    pub episodes: usize,
    /// Share that ended at the goal.
    pub success_rate: f64,
    /// Share that ended in a fall.
    pub fall_rate: f64,
    /// Mean forward speed [m/s].
    pub mean_forward_speed_mps: f64,
    /// Mean speed toward the goal until it was first reached [m/s].
    pub mean_speed_to_goal_mps: f64,
}

fn summarize(episodes: &[EpisodeReport]) -> (f64, f64, f64, f64, f64) {
    let n = episodes.len().max(1) as f64;
    (
        episodes.iter().map(|e| e.speed_to_goal).sum::<f64>() / n,
        episodes.iter().filter(|e| e.success).count() as f64 / n,
        episodes.iter().filter(|e| e.ending == Ending::Fell).count() as f64 / n,
        episodes.iter().map(|e| e.progress_speed).sum::<f64>() / n,
        episodes.iter().map(|e| e.final_goal_distance).sum::<f64>() / n,
    )
}

/// Runs `episodes_per_level` episodes at each of `levels` with the expert's mean action.
pub fn evaluate(setup: &ExpertSetup, policy: &ExpertPolicy, levels: &[u32], episodes_per_level: usize) -> ExpertScore {
    score_episodes(setup, levels, episodes_per_level, &mut |venv, obs| {
        venv.expert_observations_into(obs);
        let actions = policy.act(obs);
        super::walking::joint_commands(venv, &actions, setup.locomotion())
    })
}

/// The privileged scripted controller ([`xnav_core::task::env::NavEnv::goal_seeking_action`])
/// on exactly the episodes [`evaluate`] runs: the reference an expert is read against.
pub fn evaluate_reference(setup: &ExpertSetup, levels: &[u32], episodes_per_level: usize) -> ExpertScore {
    score_episodes(setup, levels, episodes_per_level, &mut |venv, _| {
        let commands = venv.envs.iter_mut().map(|e| e.goal_seeking_action()).collect();
        super::walking::walked(venv, commands, setup.locomotion())
    })
}

/// One episode per environment, `episodes_per_level` environments per level, the level fixed;
/// `act` gives every environment's command for the current step.
/// Every environment's command for the current step, from the environments and an observation buffer.
type ActFn<'a> = dyn FnMut(&mut VecEnv, &mut Vec<f32>) -> Vec<Vec<f64>> + 'a;

fn score_episodes(setup: &ExpertSetup, levels: &[u32], episodes_per_level: usize, act: &mut ActFn) -> ExpertScore {
    let seed = derive(setup.settings.seed, &["expert-evaluation", setup.group.snake_name()]);
    let mut all = Vec::new();
    let mut per_level = Vec::new();
    for &level in levels {
        let mut envs = setup.make_envs(episodes_per_level, derive(seed, &["level", &level.to_string()]));
        for e in &mut envs {
            e.fix_level(Some(level));
        }
        let mut venv = VecEnv::new(envs, setup.threads);
        let mut finished: Vec<Option<EpisodeReport>> = vec![None; episodes_per_level];
        let mut obs = Vec::new();
        while finished.iter().any(Option::is_none) {
            let commands = act(&mut venv, &mut obs);
            let (_, episodes) = venv.step(&commands);
            for ep in episodes {
                let slot = &mut finished[ep.env];
                if slot.is_none() {
                    *slot = Some(ep);
                }
            }
        }
        let episodes: Vec<EpisodeReport> = finished.into_iter().flatten().collect();
        let (to_goal, success_rate, fall_rate, speed, _) = summarize(&episodes);
        per_level.push(LevelScore {
            level,
            episodes: episodes.len(),
            success_rate,
            fall_rate,
            mean_forward_speed_mps: speed,
            mean_speed_to_goal_mps: to_goal,
        });
        all.extend(episodes);
    }
    let (to_goal, success_rate, fall_rate, speed, distance) = summarize(&all);
    ExpertScore {
        levels: levels.to_vec(),
        episodes: all.len(),
        success_rate,
        fall_rate,
        mean_forward_speed_mps: speed,
        mean_speed_to_goal_mps: to_goal,
        mean_final_goal_distance_m: distance,
        per_level,
    }
}
