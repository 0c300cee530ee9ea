//! On-policy labels (DAgger, Ross et al. 2011): a trained student drives its group's robots, its
//! expert labels every state the student reaches, and the episodes join the training data.
//!
//! A student trained on demonstrations alone fails in states the demonstrations never hold:
//! pressed against an obstacle, or turned away from the goal after a poor step. Its expert never
//! drives into them, so no demonstration shows the way out. Here the student's own mistakes
//! choose the states, and the privileged expert says what to do in each.
//!
//! At every step the executed action is the expert's with probability `expert_share` (β) and
//! the student's otherwise; the student acts at every step either way, so its observation window
//! and chunk executor follow the episode as they would if it drove alone.

use xnav_core::config::experiment::{DemoLevel, EpisodeSelection, OnPolicy};
use xnav_core::rng::{Rng, derive};
use xnav_core::task::demos::DemoEpisode;
use xnav_core::task::env::VecEnv;

use super::collect::{CollectProgress, Collected, collection_level};
use super::policy::Policy;
use crate::ppo::checkpoint::ExpertPolicy;
use crate::ppo::train::ExpertSetup;

/// Environments stepped side by side.
const ENVS: usize = 64;

/// One round's episodes of `setup`'s group: `on_policy.episodes_per_expert` of them, or more
/// until they hold `on_policy.min_steps_per_expert` steps where that is set, chosen by
/// `on_policy.selection`, driven by `student` mixed with `expert` and labelled by `expert`.
/// Episode ids start at `first_episode_id` and follow the order the episodes finished (then
/// environment order), so the result does not depend on the thread count. `seed` draws the
/// embodiments, the subfields and the mixture.
#[allow(clippy::too_many_arguments)]
pub fn collect_on_policy(
    setup: &ExpertSetup,
    expert: &ExpertPolicy,
    student: &mut dyn Policy,
    on_policy: &OnPolicy,
    level: DemoLevel,
    seed: u64,
    first_episode_id: u64,
    progress: &mut dyn FnMut(CollectProgress),
) -> Collected {
    let level = collection_level(level, setup.grid.levels);
    let target = on_policy.episodes_per_expert;
    let count = ENVS.min(target);
    let mut envs = setup.make_envs(count, seed);
    for e in &mut envs {
        e.fix_level(Some(level));
    }
    let mut venv = VecEnv::new(envs, setup.threads);
    let kind = setup.group.kind();
    student.start(&vec![kind; count]);
    student.reseed(derive(seed, &["student"]));
    let mut mixture: Vec<Rng> = (0..count).map(|e| Rng::new(derive(seed, &["mixture", &e.to_string()]))).collect();
    let mut observations: Vec<Vec<f32>> = vec![Vec::new(); count];
    let mut labels: Vec<Vec<f32>> = vec![Vec::new(); count];
    let mut embodiments: Vec<u64> = venv.envs.iter().map(|e| e.embodiment_id()).collect();
    let mut episodes: Vec<DemoEpisode> = Vec::new();
    let (mut episodes_run, mut successes, mut kept_steps) = (0usize, 0usize, 0usize);
    let min_steps = on_policy.min_steps_per_expert.unwrap_or(0);
    let first_to_finish = on_policy.selection == EpisodeSelection::FirstToFinish;
    let done = |episodes: usize, steps: usize| episodes >= target && steps >= min_steps;
    // Every started episode: how many episodes each environment records, and has recorded.
    let mut quotas: Vec<usize> = (0..count).map(|e| target / count + usize::from(e < target % count)).collect();
    let mut recorded = vec![0usize; count];
    let mut privileged = Vec::new();
    loop {
        let complete = if first_to_finish {
            done(episodes.len(), kept_steps)
        } else {
            recorded.iter().zip(&quotas).all(|(r, q)| r >= q)
        };
        if complete && !first_to_finish && kept_steps < min_steps {
            // One more episode from every environment: each runs its next one to the end.
            quotas.iter_mut().for_each(|q| *q += 1);
            continue;
        }
        if complete {
            break;
        }
        let unified = venv.unified_observations();
        let student_actions = student.act(&unified);
        venv.expert_observations_into(&mut privileged);
        let expert_commands =
            crate::ppo::walking::joint_commands(&mut venv, &expert.act(&privileged), setup.locomotion());
        let mut executed = Vec::with_capacity(count);
        for e in 0..count {
            let env = &venv.envs[e];
            observations[e].extend_from_slice(&unified[e]);
            labels[e].extend(env.unified_action(&expert_commands[e]));
            executed.push(if mixture[e].uniform(0.0, 1.0) < on_policy.expert_share {
                expert_commands[e].clone()
            } else {
                env.command_for_unified(&student_actions[e])
            });
        }
        let (_, reports) = venv.step(&executed);
        for report in reports {
            let e = report.env;
            let episode_observations = std::mem::take(&mut observations[e]);
            let episode_labels = std::mem::take(&mut labels[e]);
            let embodiment_id = std::mem::replace(&mut embodiments[e], venv.envs[e].embodiment_id());
            student.reset(e);
            let record = if first_to_finish { !done(episodes.len(), kept_steps) } else { recorded[e] < quotas[e] };
            if !record {
                continue;
            }
            recorded[e] += 1;
            episodes_run += 1;
            successes += usize::from(report.success);
            episodes.push(DemoEpisode {
                episode_id: first_episode_id + episodes.len() as u64,
                expert_id: setup.group.snake_name().into(),
                group: setup.group,
                embodiment_id,
                level,
                success: report.success,
                final_goal_distance: report.final_goal_distance,
                observations: episode_observations,
                actions: episode_labels,
            });
            kept_steps += episodes.last().map_or(0, DemoEpisode::steps);
            progress(CollectProgress {
                episodes_run,
                successes,
                kept: episodes.len(),
                kept_steps,
                target,
                max_episodes: target,
            });
        }
    }
    Collected { episodes, level, episodes_run, successes }
}
