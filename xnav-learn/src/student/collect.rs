//! Demonstration collection (Section IV.B.2): a trained expert drives freshly sampled
//! embodiments of its group on one level's subfields; its successful episodes are kept in the
//! unified space.
//!
//! Collection runs in two passes. The screening pass steps the expert exactly as its
//! evaluation does (privileged observations, mean actions) and remembers each episode's
//! commands. Only the episodes to keep are then replayed from their start, computing the unified
//! observation — the depth image and its laser scan, the costly part of a step — along the way.
//! Simulation is deterministic, so a replay ends where its screening ended; that is checked, and
//! a replay that diverges is an error, not a silently different demonstration.
//!
//! With `action_noise` the expert drives with Gaussian noise on its action while the noiseless
//! action is what the demonstration records (DART): the screening pass remembers both, the
//! replay executes the noisy one and records the other.

use rayon::prelude::*;

use xnav_core::config::experiment::{DemoLevel, Demonstrations};
use xnav_core::rng::{Rng, derive};
use xnav_core::task::demos::DemoEpisode;
use xnav_core::task::env::{EpisodeReport, NavEnv, VecEnv};

use crate::ppo::checkpoint::ExpertPolicy;
use crate::ppo::train::ExpertSetup;
use crate::ppo::walking::joint_commands;

use crate::error::LearnError;

/// The level `demonstrations.level` names on this grid.
pub fn collection_level(level: DemoLevel, levels: u32) -> u32 {
    match level {
        DemoLevel::Hardest => levels - 1,
        DemoLevel::Level(l) => l.min(levels - 1),
    }
}

/// What one expert's collection did.
#[derive(Debug, Clone, PartialEq)]
pub struct Collected {
    /// The episodes kept, replayed in the unified space.
    pub episodes: Vec<DemoEpisode>,
    /// The curriculum level they were collected at.
    pub level: u32,
    /// Episodes screened.
    pub episodes_run: usize,
    /// Of those, successful.
    pub successes: usize,
}

/// Where collection stands, for a progress bar.
#[derive(Debug, Clone, Copy)]
pub struct CollectProgress {
    /// Episodes screened so far.
    pub episodes_run: usize,
    /// Of those, successful.
    pub successes: usize,
    /// Episodes kept so far.
    pub kept: usize,
    /// Steps in the episodes kept so far (as run: a demonstration's `hold_after_arrival`
    /// trims its record afterwards).
    pub kept_steps: usize,
    /// Episodes to keep (`demonstrations.per_expert`).
    pub target: usize,
    /// The most episodes to screen (`demonstrations.max_episodes_per_expert`).
    pub max_episodes: usize,
}

struct Candidate {
    env: usize,
    episode_number: u64,
    /// What was executed, step by step.
    commands: Vec<Vec<f64>>,
    /// What the expert asked for: the recorded action (the executed one without noise).
    demonstrated: Vec<Vec<f64>>,
    report: EpisodeReport,
}

/// Environments stepped side by side during screening.
const SCREENING_ENVS: usize = 64;

/// Collects up to `demos.per_expert` episodes of this expert. Episode ids start at
/// `first_episode_id` and run on in the order the episodes finished (then by environment), so
/// the result does not depend on the thread count.
pub fn collect(
    setup: &ExpertSetup,
    policy: &ExpertPolicy,
    demos: &Demonstrations,
    first_episode_id: u64,
    progress: &mut dyn FnMut(CollectProgress),
) -> Result<Collected, LearnError> {
    let level = collection_level(demos.level, setup.grid.levels);
    let seed = derive(setup.settings.seed, &["demonstrations", setup.group.snake_name()]);
    let count = SCREENING_ENVS.min(demos.max_episodes_per_expert);
    let mut envs = setup.make_envs(count, seed);
    for e in &mut envs {
        e.fix_level(Some(level));
    }
    let mut venv = VecEnv::new(envs, setup.threads);
    let mut commands: Vec<Vec<Vec<f64>>> = vec![Vec::new(); count];
    let mut demonstrated: Vec<Vec<Vec<f64>>> = vec![Vec::new(); count];
    // One stream per environment, drawn in environment order: the noise does not depend on the
    // thread count.
    let mut noise: Vec<Rng> = (0..count).map(|e| Rng::new(derive(seed, &["action-noise", &e.to_string()]))).collect();
    let mut joint_noise: Vec<Rng> =
        (0..count).map(|e| Rng::new(derive(seed, &["joint-noise", &e.to_string()]))).collect();
    let mut candidates: Vec<Candidate> = Vec::new();
    let (mut episodes_run, mut successes, mut kept_steps) = (0usize, 0usize, 0usize);
    let mut obs = Vec::new();
    let done = |run: usize, kept: usize| kept >= demos.per_expert || run >= demos.max_episodes_per_expert;
    while !done(episodes_run, candidates.len()) {
        venv.expert_observations_into(&mut obs);
        let raw = policy.act(&obs);
        let clean_commands = joint_commands(&mut venv, &raw, setup.locomotion());
        let sigma = demos.action_noise_of(setup.group);
        let mut step_commands = if sigma > 0.0 {
            let noisy: Vec<Vec<f64>> = raw
                .iter()
                .zip(&mut noise)
                .map(|(a, rng)| a.iter().map(|x| x + sigma * rng.normal()).collect())
                .collect();
            joint_commands(&mut venv, &noisy, setup.locomotion())
        } else {
            clean_commands.clone()
        };
        if demos.joint_noise > 0.0 && venv.walks_on_locomotion() {
            for (command, rng) in step_commands.iter_mut().zip(&mut joint_noise) {
                command.iter_mut().for_each(|x| *x += demos.joint_noise * rng.normal());
            }
        }
        for ((history, wanted), (c, clean)) in
            commands.iter_mut().zip(&mut demonstrated).zip(step_commands.iter().zip(clean_commands))
        {
            history.push(c.clone());
            wanted.push(clean);
        }
        let (_, reports) = venv.step(&step_commands);
        for report in reports {
            if done(episodes_run, candidates.len()) {
                break;
            }
            episodes_run += 1;
            successes += usize::from(report.success);
            let episode_commands = std::mem::take(&mut commands[report.env]);
            let episode_demonstrated = std::mem::take(&mut demonstrated[report.env]);
            if report.success || !demos.successful_only {
                // The environment has already begun its next episode.
                let episode_number = venv.envs[report.env].episode_count() - 1;
                kept_steps += episode_commands.len();
                candidates.push(Candidate {
                    env: report.env,
                    episode_number,
                    commands: episode_commands,
                    demonstrated: episode_demonstrated,
                    report,
                });
            }
            progress(CollectProgress {
                episodes_run,
                successes,
                kept: candidates.len(),
                kept_steps,
                target: demos.per_expert,
                max_episodes: demos.max_episodes_per_expert,
            });
        }
    }
    let pool = xnav_core::numerics::thread_pool(setup.threads).map_err(|e| LearnError::Invalid(e.to_string()))?;
    let episodes: Vec<DemoEpisode> = pool.install(|| {
        candidates
            .par_iter()
            .enumerate()
            .map(|(k, c)| replay(setup, seed, level, c, first_episode_id + k as u64))
            .collect::<Result<_, _>>()
    })?;
    Ok(Collected { episodes, level, episodes_run, successes })
}

/// Which steps of an episode are recorded: all of them, or with
/// `demonstrations.hold_after_arrival` those until that long after the robot first came within
/// the goal radius.
struct RecordingWindow {
    goal_radius: f64,
    /// Steps recorded from the first step within the goal radius on; `None`: every step.
    hold_steps: Option<usize>,
    since_arrival: Option<usize>,
}

impl RecordingWindow {
    fn new(settings: &xnav_core::config::experiment::Settings) -> Self {
        let hold_steps =
            settings.demonstrations.hold_after_arrival.map(|s| (s / settings.simulation.control_dt()).round() as usize);
        Self::with(settings.experts.rewards.goal_radius, hold_steps)
    }

    fn with(goal_radius: f64, hold_steps: Option<usize>) -> Self {
        Self { goal_radius, hold_steps, since_arrival: None }
    }

    /// Whether the step that begins `goal_distance` from the goal is recorded.
    fn records(&mut self, goal_distance: f64) -> bool {
        let Some(hold) = self.hold_steps else { return true };
        if self.since_arrival.is_none() && goal_distance < self.goal_radius {
            self.since_arrival = Some(0);
        }
        match &mut self.since_arrival {
            None => true,
            Some(n) => {
                *n += 1;
                *n <= hold.max(1)
            }
        }
    }
}

/// Runs a screened episode again from its start and records it in the unified space.
fn replay(
    setup: &ExpertSetup,
    seed: u64,
    level: u32,
    c: &Candidate,
    episode_id: u64,
) -> Result<DemoEpisode, LearnError> {
    let mut env =
        NavEnv::new(&setup.settings, &setup.grid, setup.group, &setup.template_name, &setup.template, c.env, seed);
    env.fix_level(Some(level));
    env.restore(level, c.episode_number - 1);
    let embodiment_id = env.embodiment_id();
    let mut observations = Vec::new();
    let mut actions = Vec::new();
    let mut ending = None;
    let mut recording = RecordingWindow::new(&setup.settings);
    for (command, wanted) in c.commands.iter().zip(&c.demonstrated) {
        if recording.records(env.goal_distance()) {
            observations.extend(env.unified_observation());
            actions.extend(env.unified_action(wanted));
        }
        // The whole episode is stepped, so that its ending can be checked against the screening.
        ending = env.step(command).1;
    }
    match ending {
        Some(r) if r.final_goal_distance == c.report.final_goal_distance && r.steps == c.report.steps => {
            Ok(DemoEpisode {
                episode_id,
                expert_id: setup.group.snake_name().into(),
                group: setup.group,
                embodiment_id,
                level,
                success: r.success,
                final_goal_distance: r.final_goal_distance,
                observations,
                actions,
            })
        }
        other => Err(LearnError::Trials(format!(
            "replaying {} episode {} of environment {} diverged from its screening run (ended {:?} at {:.6} m, \
                screening {} steps at {:.6} m): the simulation is not deterministic here",
            setup.group.snake_name(),
            c.episode_number,
            c.env,
            other.as_ref().map(|r| r.steps),
            other.as_ref().map_or(f64::NAN, |r| r.final_goal_distance),
            c.report.steps,
            c.report.final_goal_distance
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::RecordingWindow;

    #[test]
    fn a_recording_window_keeps_every_step_without_a_hold() {
        let mut window = RecordingWindow::with(0.5, None);
        assert!([3.0, 0.4, 0.1, 0.1, 0.1].iter().all(|&d| window.records(d)));
    }

    #[test]
    fn a_recording_window_stops_its_hold_after_the_first_arrival() {
        let mut window = RecordingWindow::with(0.5, Some(2));
        // Leaving the radius again after arriving does not restart the hold.
        let kept: Vec<bool> = [3.0, 1.0, 0.4, 0.3, 0.6, 0.2].iter().map(|&d| window.records(d)).collect();
        assert_eq!(kept, [true, true, true, true, false, false]);
    }
}
