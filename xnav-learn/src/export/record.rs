//! The inputs of `sample.json`, recorded in the policy's own setting: environments of each
//! expert group of its experiment (a sampled embodiment in a training subfield), driven by the
//! privileged goal-seeking controller, so that the inputs are observations a robot makes.

use xnav_core::config::ResolvedExperiment;
use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::robot::RobotGroup;
use xnav_core::task::env::NavEnv;

use crate::error::LearnError;

fn envs(resolved: &ResolvedExperiment, group: RobotGroup, count: usize) -> Result<Vec<NavEnv>, LearnError> {
    let settings = &resolved.settings;
    let spec = settings
        .experts
        .groups
        .iter()
        .find(|g| g.group == group)
        .ok_or_else(|| LearnError::Invalid(format!("the experiment has no {} expert group", group.snake_name())))?;
    let Some(EnvironmentFile::TrainingGrid(grid)) = resolved.environments.get(&settings.experts.grid) else {
        return Err(LearnError::Invalid(format!(
            "the experiment's grid {:?} is not a TrainingGrid",
            settings.experts.grid
        )));
    };
    let template = resolved
        .robots
        .get(&spec.template)
        .ok_or_else(|| LearnError::Invalid(format!("the experiment holds no robot {:?}", spec.template)))?;
    let seed = xnav_core::rng::derive(settings.seed, &["export-samples", group.snake_name()]);
    Ok((0..count).map(|i| NavEnv::new(settings, grid, group, &spec.template, template, i, seed)).collect())
}

/// `count` privileged observations of `group`'s environments (two environments, alternating).
pub fn expert_observations(
    resolved: &ResolvedExperiment,
    group: RobotGroup,
    count: usize,
) -> Result<Vec<Vec<f32>>, LearnError> {
    let mut list = envs(resolved, group, 2)?;
    let mut out = Vec::with_capacity(count);
    while out.len() < count {
        for env in &mut list {
            if out.len() < count {
                out.push(env.expert_observation());
            }
            let action = env.goal_seeking_action();
            env.step(&action);
        }
    }
    Ok(out)
}

/// `count` windows of `steps` raw unified observations (oldest first, an episode's first
/// observation repeated before it), half from a wheeled and half from a small quadruped's
/// environment where the experiment has both groups.
pub fn unified_windows(
    resolved: &ResolvedExperiment,
    steps: usize,
    count: usize,
) -> Result<Vec<Vec<Vec<f32>>>, LearnError> {
    let groups: Vec<RobotGroup> = [RobotGroup::Wheeled, RobotGroup::SmallQuad, RobotGroup::LargeQuad]
        .into_iter()
        .filter(|g| resolved.settings.experts.groups.iter().any(|s| s.group == *g))
        .take(2)
        .collect();
    if groups.is_empty() {
        return Err(LearnError::Invalid("the experiment has no expert group to record observations in".into()));
    }
    let mut out = Vec::with_capacity(count);
    for (k, &group) in groups.iter().enumerate() {
        let share = if k + 1 == groups.len() { count - out.len() } else { count / groups.len() };
        let mut env = envs(resolved, group, 1)?.remove(0);
        let mut window: std::collections::VecDeque<Vec<f32>> = std::collections::VecDeque::new();
        for _ in 0..share {
            let obs = env.unified_observation();
            while window.len() < steps {
                window.push_back(obs.clone());
            }
            window.push_back(obs);
            window.pop_front();
            out.push(window.iter().cloned().collect());
            let action = env.goal_seeking_action();
            if env.step(&action).1.is_some() {
                window.clear();
            }
        }
    }
    Ok(out)
}
