//! The batched trial loop. Every row of a table drives its trials through one trait,
//! [`Driver`]: a student through its [`Policy`], the Planner and the Expert through their
//! controllers.

use std::time::Instant;

use xnav_core::config::experiment::{PathTracker, RegulatedPurePursuit};
use xnav_core::config::robot::{RobotGroup, RobotKind, VelocityLimits};
use xnav_core::metrics::TrialRecord;
use xnav_core::rng::derive;
use xnav_core::task::env::{NavEnv, TrialSetup, VecEnv};
use xnav_core::task::layout::robot_action;
use xnav_core::task::locomotion::VelocityCommand;
use xnav_core::world::field::Field;
use xnav_core::world::paths::Occupancy;

use super::worlds::{TrialPlan, TrialWorlds, group_of_model, trial_world};
use crate::error::LearnError;
use crate::ppo::checkpoint::ExpertPolicy;
use crate::student::policy::Policy;

/// Trials evaluated side by side.
pub const TRIAL_BATCH: usize = 32;

/// A trial's path for a picture: its field, the base's planar path, and a house's walls.
#[derive(Debug, Clone)]
pub struct TrialPath {
    /// The trial's field.
    pub field: Field,
    /// The base's planar path [m].
    pub path: Vec<(f64, f64)>,
    /// A house's walls, for a house trial.
    pub walls: Option<std::sync::Arc<Occupancy>>,
    /// The trial's index.
    pub trial: u32,
    /// Why it failed (`none` for a success; `xnav_core::task::failure::Failure::name`).
    pub failure: &'static str,
}

/// Who acts in a trial: one implementation per kind of row.
pub trait Driver {
    /// Readies one trial environment of a `group` robot before its batch starts.
    fn prepare(&mut self, env: &mut NavEnv, plan: &TrialPlan, group: RobotGroup) -> Result<(), LearnError>;
    /// Starts a batch of `slots` trials of `kind` robots; a sampling policy draws from `seed`.
    fn start(&mut self, _kind: RobotKind, _slots: usize, _seed: u64) {}
    /// This step's commands for every environment of the batch.
    fn actions(&mut self, venv: &mut VecEnv, kind: RobotKind) -> Vec<Vec<f64>>;
}

/// A student on the unified observation, setting whole joint targets.
pub struct StudentDriver<'a>(pub &'a mut dyn Policy);

impl Driver for StudentDriver<'_> {
    fn prepare(&mut self, _env: &mut NavEnv, _plan: &TrialPlan, _group: RobotGroup) -> Result<(), LearnError> {
        Ok(())
    }

    fn start(&mut self, kind: RobotKind, slots: usize, seed: u64) {
        self.0.start(&vec![kind; slots]);
        self.0.reseed(seed);
    }

    fn actions(&mut self, venv: &mut VecEnv, kind: RobotKind) -> Vec<Vec<f64>> {
        let obs = venv.unified_observations();
        self.0.act(&obs).iter().map(|a| robot_action(kind, a)).collect()
    }
}

/// The privileged shortest-path controller (`NavEnv::goal_seeking_action`): a wheeled robot
/// tracking its path with the given tracker (absent: its group's controller), a quadruped
/// steering its group's gait prior. The Planner reference row.
pub struct PlannerDriver(pub Option<PathTracker>);

impl Driver for PlannerDriver {
    fn prepare(&mut self, env: &mut NavEnv, plan: &TrialPlan, _group: RobotGroup) -> Result<(), LearnError> {
        env.drive_as_expert(plan.robot_file, false, false);
        if self.0.is_some() {
            env.set_path_tracker(self.0);
        }
        Ok(())
    }

    fn actions(&mut self, venv: &mut VecEnv, _kind: RobotKind) -> Vec<Vec<f64>> {
        let raw = venv.goal_seeking_raw_actions();
        venv.expert_commands(&raw)
    }
}

/// The Planner row on learned locomotion (`PlannerRow::learned_locomotion`): regulated pure
/// pursuit along the shortest path gives a velocity command within `limits`, and the group's
/// locomotion policy turns it into the 12 joint targets.
pub struct WalkingPlannerDriver<'a> {
    tracker: RegulatedPurePursuit,
    limits: VelocityLimits,
    locomotion: &'a ExpertPolicy,
    observations: Vec<f32>,
    one: Vec<f32>,
}

impl<'a> WalkingPlannerDriver<'a> {
    /// Trials that `tracker` steers within `limits`, walked by `locomotion`.
    pub fn new(tracker: RegulatedPurePursuit, limits: VelocityLimits, locomotion: &'a ExpertPolicy) -> Self {
        Self { tracker, limits, locomotion, observations: Vec::new(), one: Vec::new() }
    }
}

impl Driver for WalkingPlannerDriver<'_> {
    fn prepare(&mut self, env: &mut NavEnv, plan: &TrialPlan, group: RobotGroup) -> Result<(), LearnError> {
        if self.locomotion.meta.group != group {
            return Err(LearnError::Trials(format!(
                "the {} locomotion policy cannot walk {} (a {} robot)",
                self.locomotion.meta.group.snake_name(),
                plan.robot,
                group.snake_name()
            )));
        }
        env.drive_on_learned_locomotion(plan.robot_file);
        env.walk_observation_into(&VelocityCommand::default(), &mut self.one);
        if self.one.len() != self.locomotion.meta.observation_size {
            return Err(LearnError::Trials(format!(
                "the locomotion policy observes {} values, {}'s walk {}: it was trained on another configuration",
                self.locomotion.meta.observation_size,
                plan.robot,
                self.one.len()
            )));
        }
        Ok(())
    }

    fn actions(&mut self, venv: &mut VecEnv, _kind: RobotKind) -> Vec<Vec<f64>> {
        self.observations.clear();
        for env in &mut venv.envs {
            let command = env.walking_command(&self.tracker, self.limits);
            env.walk_observation_into(&command, &mut self.one);
            self.observations.extend_from_slice(&self.one);
        }
        self.locomotion.act(&self.observations)
    }
}

/// The group's Stage-1 expert on privileged observations with the group's gait prior (and the
/// controller under it, if it was trained as a residual): the Expert reference row.
pub struct ExpertDriver<'a> {
    expert: &'a ExpertPolicy,
    locomotion: Option<&'a ExpertPolicy>,
    observations: Vec<f32>,
}

impl<'a> ExpertDriver<'a> {
    /// Trials driven by `expert`, on `locomotion` if the expert navigates on learned locomotion
    /// (`PolicyMeta::on_learned_locomotion`: it must be the policy it trained on).
    pub fn new(expert: &'a ExpertPolicy, locomotion: Option<&'a ExpertPolicy>) -> Self {
        Self { expert, locomotion, observations: Vec::new() }
    }
}

impl Driver for ExpertDriver<'_> {
    fn prepare(&mut self, env: &mut NavEnv, plan: &TrialPlan, group: RobotGroup) -> Result<(), LearnError> {
        if self.expert.meta.group != group {
            return Err(LearnError::Trials(format!(
                "the {} expert cannot drive {} (a {} robot)",
                self.expert.meta.group.snake_name(),
                plan.robot,
                group.snake_name()
            )));
        }
        let on_locomotion = self.expert.meta.on_learned_locomotion;
        if on_locomotion && self.locomotion.is_none_or(|l| l.meta.group != group) {
            return Err(LearnError::Trials(format!(
                "the {} expert navigates on its group's learned locomotion, and no {} locomotion policy was given",
                group.snake_name(),
                group.snake_name()
            )));
        }
        if on_locomotion && env.settings().experts.learned_locomotion(group).is_none() {
            return Err(LearnError::Trials(format!(
                "the {} expert navigates on learned locomotion, and the configuration's experts.groups gives it \
                 no `learned_locomotion` commands: it was trained on another configuration",
                group.snake_name()
            )));
        }
        env.drive_as_expert(plan.robot_file, self.expert.meta.residual_to_controller, on_locomotion);
        Ok(())
    }

    fn actions(&mut self, venv: &mut VecEnv, _kind: RobotKind) -> Vec<Vec<f64>> {
        venv.expert_observations_into(&mut self.observations);
        let raw = self.expert.act(&self.observations);
        crate::ppo::walking::joint_commands(venv, &raw, self.locomotion)
    }
}

/// Runs trials `indices` of `plan` with `driver`; `on_trial(done)` after each batch. Returns the
/// records in trial order and, for the first `keep_paths` trials and the first `keep_paths`
/// failed trials after them, the planar path of the base and the trial's field.
pub fn run_trials(
    plan: &TrialPlan,
    driver: &mut dyn Driver,
    indices: &[u32],
    keep_paths: usize,
    mut on_trial: impl FnMut(usize),
) -> Result<(Vec<TrialRecord>, Vec<TrialPath>), LearnError> {
    let group = group_of_model(plan.model);
    let kind = group.kind();
    let eval = &plan.settings.eval;
    let mut records = Vec::with_capacity(indices.len());
    let mut paths = Vec::new();
    for batch in indices.chunks(TRIAL_BATCH) {
        let started = Instant::now();
        let mut fields = Vec::with_capacity(batch.len());
        let mut envs = Vec::with_capacity(batch.len());
        for (slot, &index) in batch.iter().enumerate() {
            let (field, environment, geodesic, mesh) = trial_world(plan, index)?;
            let walls = match plan.worlds {
                TrialWorlds::Houses(houses) => Some(houses[environment as usize].walls.clone()),
                TrialWorlds::Fields(_) => None,
            };
            let setup = TrialSetup {
                robot: plan.robot.into(),
                model: plan.model.clone(),
                field: field.clone(),
                max_steps: eval.max_steps as usize,
                success_radius: eval.success_radius,
                mesh,
                walls,
                embodiment: Vec::new(),
            };
            let mut env = NavEnv::for_trial(plan.settings, plan.grid, group, plan.robot_file, setup, slot);
            driver.prepare(&mut env, plan, group)?;
            envs.push(env);
            fields.push((field, environment, geodesic));
        }
        let mut venv = VecEnv::new(envs, plan.threads);
        let seed = derive(
            plan.settings.seed,
            &["trial-policy", plan.experiment, plan.method, plan.robot, &batch[0].to_string()],
        );
        driver.start(kind, batch.len(), seed);
        // Every trial's path is traced, so that the first failures can be pictured too.
        let mut traces: Vec<Vec<(f64, f64)>> = fields.iter().map(|(f, _, _)| vec![f.start]).collect();
        let mut finished = vec![None; batch.len()];
        while finished.iter().any(Option::is_none) {
            let actions = driver.actions(&mut venv, kind);
            let (_, reports) = venv.step(&actions);
            for (slot, trace) in traces.iter_mut().enumerate() {
                if finished[slot].is_none() {
                    let p = venv.envs[slot].base_position();
                    trace.push((p.x, p.y));
                }
            }
            for r in reports {
                let slot = r.env;
                if finished[slot].is_none() {
                    finished[slot] = Some(r);
                }
            }
        }
        let wall = started.elapsed().as_secs_f64() / batch.len() as f64;
        let mut failures = Vec::with_capacity(batch.len());
        for ((report, &index), (field, environment, geodesic)) in finished.into_iter().flatten().zip(batch).zip(&fields)
        {
            failures.push((index, report.failure.name()));
            records.push(TrialRecord {
                experiment: plan.experiment.into(),
                method: plan.method.into(),
                robot: plan.robot.into(),
                trial: index,
                seed,
                environment: *environment,
                level: field.level,
                success: report.success,
                geodesic_m: *geodesic,
                path_m: report.path_length,
                steps: report.steps as u32,
                collisions: report.collisions as u32,
                final_distance_m: report.final_goal_distance,
                termination: report.ending.name().into(),
                failure: report.failure.name().into(),
                wall_s: wall,
                speed_to_goal_mps: report.speed_to_goal,
            });
        }
        for ((trace, (field, environment, _)), (trial, failure)) in traces.into_iter().zip(fields).zip(failures) {
            let first = (trial as usize) < keep_paths;
            let failures_kept =
                paths.iter().filter(|p: &&TrialPath| p.failure != "none" && p.trial as usize >= keep_paths).count();
            if !(first || (failure != "none" && failures_kept < keep_paths)) {
                continue;
            }
            let walls = match plan.worlds {
                TrialWorlds::Houses(houses) => Some(houses[environment as usize].walls.clone()),
                TrialWorlds::Fields(_) => None,
            };
            paths.push(TrialPath { field, path: trace, walls, trial, failure });
        }
        on_trial(records.len());
    }
    Ok((records, paths))
}
