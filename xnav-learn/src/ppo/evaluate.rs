//! An expert's score on stated levels of its training grid: fresh environments (seeds apart from
//! training's), the level held fixed, the mean action, one episode per environment.

use serde::Serialize;

use xnav_core::rng::derive;
use xnav_core::task::env::{Ending, EpisodeReport, VecEnv};

use super::checkpoint::ExpertPolicy;
use super::train::ExpertSetup;

#[derive(Debug, Clone, Serialize)]
pub struct ExpertScore {
    pub levels: Vec<u32>,
    pub episodes: usize,
    pub success_rate: f64,
    pub fall_rate: f64,
    pub mean_forward_speed_mps: f64,
    pub mean_final_goal_distance_m: f64,
    pub per_level: Vec<LevelScore>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LevelScore {
    pub level: u32,
    pub episodes: usize,
    pub success_rate: f64,
    pub fall_rate: f64,
    pub mean_forward_speed_mps: f64,
}

fn summarize(episodes: &[EpisodeReport]) -> (f64, f64, f64, f64) {
    let n = episodes.len().max(1) as f64;
    (
        episodes.iter().filter(|e| e.success).count() as f64 / n,
        episodes.iter().filter(|e| e.ending == Ending::Fell).count() as f64 / n,
        episodes.iter().map(|e| e.progress_speed).sum::<f64>() / n,
        episodes.iter().map(|e| e.final_goal_distance).sum::<f64>() / n,
    )
}

/// Runs `episodes_per_level` episodes at each of `levels`.
pub fn evaluate(setup: &ExpertSetup, policy: &ExpertPolicy, levels: &[u32], episodes_per_level: usize) -> ExpertScore {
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
            venv.expert_observations_into(&mut obs);
            let actions = policy.act(&obs);
            let commands = venv.expert_commands(&actions);
            let (_, episodes) = venv.step(&commands);
            for ep in episodes {
                let slot = &mut finished[ep.env];
                if slot.is_none() {
                    *slot = Some(ep);
                }
            }
        }
        let episodes: Vec<EpisodeReport> = finished.into_iter().flatten().collect();
        let (success_rate, fall_rate, speed, _) = summarize(&episodes);
        per_level.push(LevelScore { level, episodes: episodes.len(), success_rate, fall_rate, mean_forward_speed_mps: speed });
        all.extend(episodes);
    }
    let (success_rate, fall_rate, speed, distance) = summarize(&all);
    ExpertScore {
        levels: levels.to_vec(),
        episodes: all.len(),
        success_rate,
        fall_rate,
        mean_forward_speed_mps: speed,
        mean_final_goal_distance_m: distance,
        per_level,
    }
}
