//! `xnav-bench run`: an experiment expanded into jobs (train each expert → collect the
//! demonstrations → train each method → evaluate each method on each robot → report), each keyed
//! by a hash of everything it reads. A job whose `job.json` holds its key is reused; one that
//! holds its key but did not finish is resumed from its checkpoint; any other runs afresh. A
//! changed setting changes only the keys of the jobs that read it and of the jobs after them.
//!
//! Experts, demonstrations and policies are shared by every experiment of a profile
//! (`results/{experts,demos,policies}/<profile>/`); trials, tables, pictures and the manifest of
//! an experiment are in `results/<experiment>/<profile>/`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use xnav_core::config::environment::{EnvironmentFile, EvalSuite, HouseSuite, TrainingGrid};
use xnav_core::config::experiment::TrialGains;
use xnav_core::config::method::Method;
use xnav_core::config::robot::{RobotFile, RobotGroup, RobotKind};
use xnav_core::config::{Catalog, Project, ResolvedExperiment};
use xnav_core::fsutil::write_atomic;
use xnav_core::metrics::TrialRecord;
use xnav_core::robot::model::{Actuation, RobotModel};
use xnav_core::task::layout::unified_layout;
use xnav_data::tables::{TableLayout, table_rows, write_tables};
use xnav_learn::ppo::checkpoint::ExpertPolicy;
use xnav_learn::student::navact::NavActShape;
use xnav_learn::student::policy::load_policy_with_inference;
use xnav_learn::student::trials::{
    Driver, Feasibility, HouseFloor, HouseWorld, TrialPath, TrialPlan, TrialWorlds, feasibility, footprint_radius, group_of_model, house_floor, house_world, run_trials, shared_pair_lengths,
    trial_lengths,
};

use crate::artifacts::{JobStatus, check, files_under, outputs_digest, read_status, record, write_status};
use crate::claims::{Attempt, Claims};
use crate::cli::{CollectArgs, ExperimentArgs, Group, ReportArgs, RunArgs, TrainExpertArgs, TrainPolicyArgs, TrainingRunArgs};
use crate::error::CliError;
use crate::jobs::{Decision, INVOCATION, Invocation, Job, JobKind, trains};
use crate::progress::Progress;
use crate::setup::all_cores;
use crate::setup::resolve;

/// How often a runner looks again at jobs another runner holds.
const CLAIM_POLL: std::time::Duration = std::time::Duration::from_millis(500);

/// Trials per (method, robot) whose paths are drawn in the run's pictures.
const PICTURED_TRIALS: usize = 4;

fn key_of(parts: Value) -> String {
    let mut hash = xnav_core::fsutil::Fnv1a::new();
    hash.update(parts.to_string().as_bytes());
    hash.hex()
}

fn to_value<T: Serialize>(t: &T) -> Value {
    serde_json::to_value(t).expect("serializes")
}

fn group_arg(group: RobotGroup) -> Group {
    match group {
        RobotGroup::Wheeled => Group::Wheeled,
        RobotGroup::SmallQuad => Group::SmallQuad,
        RobotGroup::LargeQuad => Group::LargeQuad,
    }
}

/// Where an experiment's trials run.
pub(crate) enum Suite {
    Fields(EvalSuite),
    Houses(HouseSuite),
}

/// The experiment's suite, the grid its trial environments are made with (the suite's for an
/// obstacle-field suite, the experts' otherwise), and what of them a trial reads (for keys).
pub(crate) fn suite_of(resolved: &ResolvedExperiment) -> Result<(Suite, TrainingGrid, Value), CliError> {
    let name = &resolved.settings.eval.suite;
    let grid_named = |g: &str| match resolved.environments.get(g) {
        Some(EnvironmentFile::TrainingGrid(grid)) => Ok(grid.clone()),
        _ => Err(CliError::Usage(format!("{g:?} is not a TrainingGrid"))),
    };
    match resolved.environments.get(name) {
        Some(EnvironmentFile::EvalSuite(s)) => {
            let grid = grid_named(&s.grid)?;
            let key = json!({ "suite": to_value(s), "grid": to_value(&grid) });
            Ok((Suite::Fields(s.clone()), grid, key))
        }
        Some(EnvironmentFile::HouseSuite(s)) => {
            let grid = grid_named(&resolved.settings.experts.grid)?;
            let houses: Vec<Value> = s.houses.iter().map(|h| to_value(&resolved.environments[h])).collect();
            let key = json!({ "suite": to_value(s), "houses": houses });
            Ok((Suite::Houses(s.clone()), grid, key))
        }
        _ => Err(CliError::Usage(format!("eval.suite {name:?} is not an EvalSuite or HouseSuite"))),
    }
}

/// The unified space as an expert's key sees it: the gait clock is a student's input only, so
/// turning it on retrains no expert and re-runs no reference row.
fn unified_for_experts(unified: &xnav_core::config::experiment::UnifiedSpace) -> Value {
    to_value(&xnav_core::config::experiment::UnifiedSpace { gait_clock: false, ..*unified })
}

pub(crate) struct Plan {
    pub jobs: Vec<Job>,
    pub run_dir: PathBuf,
}

pub(crate) fn plan(resolved: &ResolvedExperiment, results: &Path, profile: &str) -> Result<Plan, CliError> {
    let s = &resolved.settings;
    let run_dir = results.join(&resolved.experiment).join(profile);
    let mut jobs: Vec<Job> = Vec::new();
    let mut experts = Vec::new();
    for spec in &s.experts.groups {
        // Only what this group trains with: another group's PPO overrides do not touch it.
        let mut experts_value = to_value(&s.experts);
        experts_value["groups"] = json!([to_value(spec)]);
        experts_value["ppo"] = to_value(&s.experts.ppo.for_group(spec.group));
        let key = key_of(json!({
            "stage": "expert",
            "seed": s.seed,
            "simulation": to_value(&s.simulation),
            "unified": unified_for_experts(&s.unified),
            "experts": experts_value,
            "template": to_value(&resolved.robots[&spec.template]),
            "grid": to_value(&resolved.environments[&s.experts.grid]),
        }));
        let name = spec.group.snake_name();
        experts.push(jobs.len());
        jobs.push(Job { id: format!("expert/{name}"), kind: JobKind::Expert(spec.group), key, deps: Vec::new(), status_path: results.join("experts").join(profile).join(name).join("job.json") });
    }
    let demos_key = key_of(json!({
        "stage": "demonstrations",
        "experts": experts.iter().map(|&i| jobs[i].key.clone()).collect::<Vec<_>>(),
        "demonstrations": to_value(&s.demonstrations),
        "unified": to_value(&s.unified),
    }));
    let demos = jobs.len();
    jobs.push(Job { id: "demonstrations".into(), kind: JobKind::Demonstrations, key: demos_key, deps: experts.clone(), status_path: results.join("demos").join(profile).join("job.json") });

    // Policies: the evaluated methods and their teachers, teachers first.
    let mut policy_jobs: std::collections::BTreeMap<String, usize> = Default::default();
    let mut order: Vec<String> = Vec::new();
    for m in s.eval.methods.iter().filter(|m| !resolved.methods[*m].is_reference()) {
        let m = resolved.shared_policies.get(m).unwrap_or(m);
        if let Some(teacher) = resolved.methods[m].teacher()
            && !order.iter().any(|o| o == teacher)
        {
            order.push(teacher.to_string());
        }
        if !order.iter().any(|o| o == m) {
            order.push(m.clone());
        }
    }
    for m in &order {
        let method = &resolved.methods[m];
        let mut deps = vec![demos];
        let teacher_key = method.teacher().map(|t| {
            let j = policy_jobs[t];
            deps.push(j);
            jobs[j].key.clone()
        });
        let key = key_of(json!({
            "stage": "policy",
            "method_name": m,
            "seed": s.seed,
            "demonstrations": jobs[demos].key,
            "distillation": to_value(&s.distillation.for_method(m)),
            "unified": to_value(&s.unified),
            "method": to_value(method),
            "teacher": teacher_key,
        }));
        policy_jobs.insert(m.clone(), jobs.len());
        jobs.push(Job { id: format!("policy/{m}"), kind: JobKind::Policy(m.clone()), key, deps, status_path: results.join("policies").join(profile).join(m).join("job.json") });
    }

    let (_, _, suite_key) = suite_of(resolved)?;
    let mut evals = Vec::new();
    for m in &s.eval.methods {
        let method = &resolved.methods[m];
        // A reference row acts through the experts' gait priors and controller; the Expert row
        // also through their policies (any group's: a robot's group is known once it is built).
        let (policy_key, deps) = match method {
            Method::Planner(_) => (json!({ "planner": to_value(method), "experts": to_value(&s.experts) }), Vec::new()),
            Method::Expert(_) => (json!({ "expert": to_value(method), "experts": experts.iter().map(|&i| jobs[i].key.clone()).collect::<Vec<_>>() }), experts.clone()),
            _ => match resolved.shared_policies.get(m) {
                // Another method's weights with this method's inference.
                Some(base) => (json!({ "policy": jobs[policy_jobs[base]].key, "method": to_value(method) }), vec![policy_jobs[base]]),
                None => (json!(jobs[policy_jobs[m]].key), vec![policy_jobs[m]]),
            },
        };
        for r in &s.eval.robots {
            let mut parts = json!({
                "stage": "evaluate",
                "experiment": resolved.experiment,
                "seed": s.seed,
                "policy": policy_key,
                "trials": s.eval.trials_per_robot,
                "max_steps": s.eval.max_steps,
                "success_radius": s.eval.success_radius,
                "worlds": suite_key,
                "simulation": to_value(&s.simulation),
                "unified": if method.is_reference() { unified_for_experts(&s.unified) } else { to_value(&s.unified) },
                "robot": r,
                "robot_file": to_value(&resolved.robots[r]),
            });
            // A quadruped's trial gains may come from the templates (eq. 2); a wheeled robot's
            // key stays as it was before the rule existed.
            if resolved.robots[r].kind() == RobotKind::Quadruped {
                let templates: Vec<Value> = s.experts.groups.iter().map(|g| to_value(&resolved.robots[&g.template])).collect();
                parts["quadruped_gains"] = json!({ "rule": to_value(&s.eval.quadruped_gains), "templates": templates });
            }
            let key = key_of(parts);
            evals.push(jobs.len());
            jobs.push(Job {
                id: format!("evaluate/{m}/{r}"),
                kind: JobKind::Evaluate { method: m.clone(), robot: r.clone() },
                key,
                deps: deps.clone(),
                status_path: run_dir.join("trials").join(file_stem(m)).join(format!("{}.json", file_stem(r))),
            });
        }
    }
    let report_key = key_of(json!({ "stage": "report", "evaluations": evals.iter().map(|&i| jobs[i].key.clone()).collect::<Vec<_>>(), "description": s.description }));
    jobs.push(Job { id: "report".into(), kind: JobKind::Report, key: report_key, deps: evals, status_path: run_dir.join("tables").join("job.json") });
    Ok(Plan { jobs: needed_by_report(jobs), run_dir })
}

/// The jobs the report (the last job) depends on, directly or not, in their order: a table of
/// reference rows alone needs the experts but no demonstrations.
fn needed_by_report(jobs: Vec<Job>) -> Vec<Job> {
    let mut needed = vec![false; jobs.len()];
    let mut stack = vec![jobs.len() - 1];
    while let Some(j) = stack.pop() {
        if !std::mem::replace(&mut needed[j], true) {
            stack.extend(&jobs[j].deps);
        }
    }
    let mut new_index = vec![usize::MAX; jobs.len()];
    let mut kept = Vec::new();
    for (old, mut job) in jobs.into_iter().enumerate() {
        if needed[old] {
            new_index[old] = kept.len();
            job.deps = job.deps.iter().map(|&d| new_index[d]).collect();
            kept.push(job);
        }
    }
    kept
}

/// A file name for a robot or method: a name as it is (`go2`), a path to a RON file with its
/// separators and dots as underscores (`../robots/urdf/go2.ron` → `robots_urdf_go2`), so a
/// robot named by path never writes outside the run's folders.
fn file_stem(name: &str) -> String {
    let name = name.strip_suffix(".ron").unwrap_or(name);
    let stem: String = name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
    let stem = stem.trim_matches('_').to_string();
    if stem.is_empty() { "robot".into() } else { stem }
}

/// The folder of a robot's RON file (its URDF path is relative to it): a robot named by path is
/// found from the experiment's folder, as resolution found it, wherever the experiment lives.
fn robot_dir(project: &Project, experiment_dir: &Path, robot: &str) -> PathBuf {
    let path = project.path_of(Catalog::Robots, robot, experiment_dir);
    path.parent().map(Path::to_path_buf).unwrap_or_else(|| project.root.join("robots"))
}

/// The resolved experiment a finished artifact of `job` was made under, if the artifact is there
/// and says (artifacts of the standalone `train expert`, `collect` and `train policy` commands).
fn artifact_config(job: &Job) -> Option<ResolvedExperiment> {
    let dir = job.status_path.parent()?;
    let text = match &job.kind {
        JobKind::Expert(_) | JobKind::Policy(_) if dir.join("policy").join("policy.json").is_file() => std::fs::read_to_string(dir.join("resolved.ron")).ok()?,
        JobKind::Demonstrations if dir.join("demonstrations.parquet").is_file() => {
            let meta: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("demonstrations.json")).ok()?).ok()?;
            meta.get("resolved_config")?.as_str()?.to_string()
        }
        _ => return None,
    };
    xnav_core::config::ron_options().from_str(&text).ok()
}

/// Marks an artifact made outside the runner as this job's finished output when the config it
/// was made under gives the job the same key.
fn adopt(results: &Path, profile: &str, job: &Job) -> bool {
    if read_status(&job.status_path).is_some() {
        return false;
    }
    let Some(theirs) = artifact_config(job) else { return false };
    let Ok(their_plan) = plan(&theirs, results, profile) else { return false };
    let same = their_plan.jobs.iter().any(|j| j.id == job.id && j.key == job.key);
    same && write_status(&job.status_path, &JobStatus { finished: true, ..JobStatus::started(&job.key) }).is_ok()
}

/// An expert trained before its own config could be read back is adopted through the
/// demonstrations collected from it: they record the hash of the expert's policy files, and
/// the config they were collected under gives the expert the same key.
fn adopt_expert_through_demonstrations(results: &Path, profile: &str, job: &Job, demos: &Job) -> bool {
    let JobKind::Expert(group) = job.kind else { return false };
    if read_status(&job.status_path).is_some() {
        return false;
    }
    let Some(dir) = demos.status_path.parent() else { return false };
    let Ok(text) = std::fs::read_to_string(dir.join("demonstrations.json")) else { return false };
    let Ok(meta) = serde_json::from_str::<xnav_data::demos::DatasetMeta>(&text) else { return false };
    let Ok(theirs) = xnav_core::config::ron_options().from_str::<ResolvedExperiment>(&meta.resolved_config) else { return false };
    let Ok(their_plan) = plan(&theirs, results, profile) else { return false };
    if !their_plan.jobs.iter().any(|j| j.id == job.id && j.key == job.key) {
        return false;
    }
    let policy = job.status_path.with_file_name("policy");
    let Ok(hash) = xnav_core::fsutil::content_hash(&[&policy.join("policy.json"), &policy.join("model.bpk")]) else { return false };
    let recorded = meta.experts.iter().any(|e| e.expert_id == group.snake_name() && e.checkpoint_hash == hash);
    recorded && write_status(&job.status_path, &JobStatus { finished: true, ..JobStatus::started(&job.key) }).is_ok()
}

/// The files `job` writes, relative to the folder of its status file.
fn job_files(job: &Job) -> Vec<String> {
    let dir = job.status_path.parent().unwrap_or(Path::new("."));
    match &job.kind {
        JobKind::Expert(_) | JobKind::Policy(_) | JobKind::Demonstrations => files_under(dir),
        JobKind::Evaluate { method, robot } => {
            [format!("{}.parquet", file_stem(robot)), format!("../../trajectories/{}_{}.png", file_stem(method), file_stem(robot))].into_iter().filter(|f| dir.join(f).is_file()).collect()
        }
        // `report --paper` adds its comparison later; it is not the run's.
        JobKind::Report => files_under(dir).into_iter().filter(|f| !f.ends_with("_vs_paper.md")).collect(),
    }
}

/// The files of `job` that other jobs read.
fn consumed_outputs(job: &Job) -> Vec<String> {
    match &job.kind {
        JobKind::Expert(_) | JobKind::Policy(_) => vec!["policy/model.bpk".into(), "policy/policy.json".into()],
        JobKind::Demonstrations => vec!["demonstrations.parquet".into()],
        JobKind::Evaluate { robot, .. } => vec![format!("{}.parquet", file_stem(robot))],
        JobKind::Report => Vec::new(),
    }
}

/// What to do with `job`, and why it runs again when it had finished.
pub(crate) fn decide(job: &Job) -> (Decision, Option<String>) {
    let resumable = trains(job) && job.status_path.with_file_name("checkpoints").join("latest.json").is_file();
    match read_status(&job.status_path) {
        Some(s) if s.key == job.key && s.finished => {
            let dir = job.status_path.parent().unwrap_or(Path::new("."));
            // A status written before files were recorded is trusted once, but not for an
            // output it cannot have: a fresh clone lacks the git-ignored datasets.
            let missing = if s.artifacts.is_empty() { consumed_outputs(job).into_iter().find(|file| !dir.join(file).is_file()) } else { None };
            if let Some(file) = missing {
                return (Decision::Run, Some(format!("{}: {file} is missing; rerunning", job.id)));
            }
            match check(dir, &s.artifacts).first() {
                None => (Decision::Reuse, None),
                // A finished job reruns from the start: resuming would keep whatever of its
                // output the last checkpoint does not rewrite.
                Some((file, problem)) => (Decision::Run, Some(format!("{}: {file} {problem}; rerunning", job.id))),
            }
        }
        // Only training keeps checkpoints to resume from (once its first is written); an
        // evaluation or report reruns.
        Some(s) if s.key == job.key && resumable => (Decision::Resume, None),
        _ => (Decision::Run, None),
    }
}

/// Before a job of unchanged settings runs again from the start: its checkpoints would make
/// the trainer refuse to start over.
fn clear_for_rerun(job: &Job) -> Result<(), CliError> {
    let checkpoints = job.status_path.with_file_name("checkpoints");
    if trains(job) && read_status(&job.status_path).is_some_and(|s| s.key == job.key) && checkpoints.exists() {
        std::fs::remove_dir_all(&checkpoints).map_err(|error| CliError::Io { path: checkpoints, error })?;
    }
    Ok(())
}

/// The status of finished `job`, its files recorded, and the digest of the outputs others read.
fn finish(job: &Job, seconds: f64, inputs: BTreeMap<String, String>, runner: Option<String>) -> Result<String, CliError> {
    let dir = job.status_path.parent().unwrap_or(Path::new("."));
    let artifacts = record(dir, &job_files(job))?;
    let digest = outputs_digest(&artifacts, &consumed_outputs(job));
    write_status(&job.status_path, &JobStatus { key: job.key.clone(), finished: true, seconds, artifacts, inputs, runner, error: None })?;
    Ok(digest)
}

/// The digest of a reused job's outputs; a status written before files were recorded gets them
/// (and its inputs) recorded now.
fn reuse(job: &Job, inputs: &BTreeMap<String, String>) -> Result<String, CliError> {
    let status = read_status(&job.status_path).ok_or_else(|| CliError::Usage(format!("{}: unreadable", job.status_path.display())))?;
    if status.artifacts.is_empty() {
        return finish(job, status.seconds, inputs.clone(), status.runner);
    }
    Ok(outputs_digest(&status.artifacts, &consumed_outputs(job)))
}

/// The first dependency whose outputs are not those `job` ran on.
fn changed_input(job: &Job, inputs: &BTreeMap<String, String>) -> Option<String> {
    let status = read_status(&job.status_path)?;
    inputs.iter().find(|(id, digest)| status.inputs.get(*id).is_some_and(|then| then != *digest)).map(|(id, _)| id.clone())
}

/// Everything a job needs to run.
struct Context<'a> {
    project: &'a Project,
    resolved: &'a ResolvedExperiment,
    experiment: &'a ExperimentArgs,
    /// The experiment file's folder: robots named by path are relative to it.
    experiment_dir: PathBuf,
    results: PathBuf,
    profile: String,
    run_dir: PathBuf,
    threads: usize,
    /// Training jobs draw from the burn device's random stream: one at a time keeps them
    /// deterministic whatever `--jobs` says.
    training: Mutex<()>,
}

fn failed(code: ExitCode, job: &str) -> Result<(), CliError> {
    if code == ExitCode::SUCCESS { Ok(()) } else { Err(CliError::Usage(format!("job {job} failed"))) }
}

fn execute(ctx: &Context, job: &Job, resume: bool) -> Result<(), CliError> {
    let run = || TrainingRunArgs { resume, results: Some(ctx.results.clone()), threads: Some(ctx.threads), backend: "flex".into(), stop_after: None, json: false };
    match &job.kind {
        JobKind::Expert(group) => {
            let _lock = ctx.training.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            let args = TrainExpertArgs { experiment: ctx.experiment.clone(), group: group_arg(*group), run: run() };
            failed(crate::train::expert(ctx.project, &args)?, &job.id)
        }
        JobKind::Demonstrations => {
            let args = CollectArgs { experiment: ctx.experiment.clone(), results: Some(ctx.results.clone()), threads: Some(ctx.threads), json: false };
            failed(crate::student::collect_demos(ctx.project, &args)?, &job.id)
        }
        JobKind::Policy(method) => {
            let _lock = ctx.training.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            let args = TrainPolicyArgs { experiment: ctx.experiment.clone(), method: method.clone(), dataset: None, eval_episodes: Some(0), run: run() };
            failed(crate::student::train_policy(ctx.project, &args)?, &job.id)
        }
        JobKind::Evaluate { method, robot } => evaluate(ctx, method, robot),
        JobKind::Report => report_run(&ctx.run_dir).map(|_| ()),
    }
}

fn evaluate(ctx: &Context, method: &str, robot: &str) -> Result<(), CliError> {
    let resolved = ctx.resolved;
    let settings = &resolved.settings;
    let (suite, grid, _) = suite_of(resolved)?;
    let robot_file = &resolved.robots[robot];
    let (model, houses) = trial_robot(ctx.project, &ctx.experiment_dir, resolved, &suite, robot)?;
    let worlds = match &suite {
        Suite::Fields(s) => TrialWorlds::Fields(s),
        Suite::Houses(_) => TrialWorlds::Houses(&houses),
    };
    let plan = TrialPlan { experiment: &resolved.experiment, method, robot, robot_file, model: &model, settings, grid: &grid, worlds, threads: ctx.threads };
    let trials = settings.eval.trials_per_robot as usize;
    let indices: Vec<u32> = (0..settings.eval.trials_per_robot).collect();
    let mut bar = Progress::new(format!("evaluate {method} on {robot}"), trials);
    let device = xnav_learn::device::device("flex").map_err(CliError::Usage)?;
    let (records, paths) = match &resolved.methods[method] {
        Method::Planner(_) => run_trials(&plan, &mut Driver::Planner, &indices, PICTURED_TRIALS, |done| bar.update(done, "")),
        Method::Expert(_) => {
            let group = group_of_model(&model);
            let dir = crate::student::expert_policy_dir(&ctx.results, &ctx.profile, group.snake_name());
            let expert = ExpertPolicy::load(&dir, &device).map_err(|e| CliError::Usage(format!("the Expert row on {robot} needs the {} expert: {e}", group.snake_name())))?;
            run_trials(&plan, &mut Driver::Expert(&expert), &indices, PICTURED_TRIALS, |done| bar.update(done, ""))
        }
        _ => {
            let layout = unified_layout(&settings.unified);
            let trained = resolved.shared_policies.get(method).map_or(method, String::as_str);
            let policy_dir = ctx.results.join("policies").join(&ctx.profile).join(trained).join("policy");
            let file = xnav_learn::student::policy::read_student_file(&policy_dir, None).map_err(CliError::Usage)?;
            let expected = NavActShape::new(&layout, &settings.distillation, file.shape.observation_steps, file.shape.chunk_length);
            let inference = resolved.shared_policies.contains_key(method).then(|| resolved.methods[method].inference().copied()).flatten();
            let mut policy = load_policy_with_inference(method, &policy_dir, &layout, Some(&expected), inference, &device).map_err(CliError::Usage)?;
            run_trials(&plan, &mut Driver::Student(policy.as_mut()), &indices, PICTURED_TRIALS, |done| bar.update(done, ""))
        }
    }
    .map_err(CliError::Usage)?;
    let dir = ctx.run_dir.join("trials").join(file_stem(method));
    std::fs::create_dir_all(&dir).map_err(|error| CliError::Io { path: dir.clone(), error })?;
    xnav_data::trials::write(&dir.join(format!("{}.parquet", file_stem(robot))), &records).map_err(|e| CliError::Usage(e.to_string()))?;
    draw_trajectories(&ctx.run_dir.join("trajectories").join(format!("{}_{}.png", file_stem(method), file_stem(robot))), &paths)
}

/// Robot `robot`'s model and, in a house suite, the houses with their start/goal pairs and the
/// robot's geodesic lengths.
pub(crate) fn trial_robot(project: &Project, experiment_dir: &Path, resolved: &ResolvedExperiment, suite: &Suite, robot: &str) -> Result<(RobotModel, Vec<HouseWorld>), CliError> {
    let settings = &resolved.settings;
    let (model, _) = trial_model(project, experiment_dir, resolved, robot)?;
    let Suite::Houses(h) = suite else { return Ok((model, Vec::new())) };
    let robot_radius = footprint_radius(&model);
    let draw_radius = h.pairs.map_or(robot_radius, |p| p.footprint_radius);
    let mut houses = Vec::new();
    for name in &h.houses {
        let env = &resolved.environments[name];
        let path = project.path_of(Catalog::Environments, name, &project.folder(Catalog::Environments));
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let floor = {
            // A house's geometry is the same for every method and robot of a run.
            static FLOORS: Mutex<BTreeMap<String, HouseFloor>> = Mutex::new(BTreeMap::new());
            let mut floors = FLOORS.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            let cache_key = format!("{}:{name}", dir.display());
            if !floors.contains_key(&cache_key) {
                let (mesh, floor) = xnav_core::world::house::house_mesh(env, &dir).map_err(|e| CliError::Usage(format!("{name}: {e}")))?;
                floors.insert(cache_key.clone(), house_floor(name, &mesh, floor, &settings.simulation).map_err(CliError::Usage)?);
            }
            floors[&cache_key].clone()
        };
        let seed = xnav_core::rng::derive(h.seed, &["house-pairs", name, &draw_radius.to_bits().to_string()]);
        houses.push(house_world(&floor, draw_radius, robot_radius, h.pairs_per_house as usize, h.geodesic(), seed).map_err(|e| CliError::Usage(format!("robot {robot}: {e}")))?);
    }
    Ok((model, houses))
}

/// Robot `robot` as its trials simulate it: its file's model with the gains of
/// `eval.quadruped_gains`, and those gains where they replace the file's.
fn trial_model(project: &Project, experiment_dir: &Path, resolved: &ResolvedExperiment, robot: &str) -> Result<(RobotModel, Option<TrialPdGains>), CliError> {
    let robot_file = &resolved.robots[robot];
    let (mut model, _) = xnav_core::robot::model_of(robot, robot_file, &robot_dir(project, experiment_dir, robot)).map_err(|e| CliError::Usage(format!("robot {robot}: {e}")))?;
    let gains = trial_gains(resolved, &model);
    if let (Some(g), Actuation::Legs { kp, kd, .. }) = (&gains, &mut model.actuation) {
        (*kp, *kd) = (g.kp, g.kd);
    }
    Ok((model, gains))
}

/// A quadruped's joint PD gains in a trial when `eval.quadruped_gains` is `Eq2`: eq. 2 (v = 1)
/// from the template of its group's expert. `None` for wheeled robots, for `RobotFile`, and where
/// the experiment trains no expert of the robot's group (the file's gains stand).
fn trial_gains(resolved: &ResolvedExperiment, model: &RobotModel) -> Option<TrialPdGains> {
    let settings = &resolved.settings;
    let Actuation::Legs { kp, kd, .. } = model.actuation else { return None };
    if settings.eval.quadruped_gains != TrialGains::Eq2 {
        return None;
    }
    let group = group_of_model(model);
    settings.experts.groups.iter().find_map(|spec| match resolved.robots.get(&spec.template)? {
        RobotFile::QuadrupedTemplate(t) if t.group == group => {
            let (new_kp, new_kd) = xnav_core::robot::sample::eq2_gains(t, model.total_mass());
            Some(TrialPdGains { kp: new_kp, kd: new_kd, file_kp: kp, file_kd: kd, template: spec.template.clone() })
        }
        _ => None,
    })
}

/// What [`trial_gains`] chose, and the file's own gains it replaces.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TrialPdGains {
    pub kp: f64,
    pub kd: f64,
    pub file_kp: f64,
    pub file_kd: f64,
    pub template: String,
}

/// A 2 × 2 (or smaller) mosaic of top views, each with its trial's path (blue), start (green),
/// goal (red), and a house's walls and furniture (dark).
fn draw_trajectories(path: &Path, paths: &[TrialPath]) -> Result<(), CliError> {
    use xnav_core::render::{Canvas, GOAL, PATH, START, TopView, render_field};
    if paths.is_empty() {
        return Ok(());
    }
    let ppm = 24.0;
    let tiles: Vec<Canvas> = paths
        .iter()
        .map(|trial| {
            let mut canvas = render_field(&trial.field, ppm, None);
            let view = TopView { scale: ppm, size: (trial.field.size.x, trial.field.size.y) };
            if let Some(walls) = &trial.walls {
                let half = 0.5 * walls.cell;
                for j in 0..walls.ny {
                    for i in 0..walls.nx {
                        if walls.is_blocked((i, j)) {
                            let (x, y) = walls.centre((i, j));
                            let (a, b) = view.pixel(x - half, y + half);
                            let (c, d) = view.pixel(x + half, y - half);
                            canvas.fill_rect(a.floor() as i64, b.floor() as i64, c.ceil() as i64, d.ceil() as i64, [60, 50, 45]);
                        }
                    }
                }
            }
            for pair in trial.path.windows(2) {
                canvas.line(view.pixel(pair[0].0, pair[0].1), view.pixel(pair[1].0, pair[1].1), 3.0, PATH);
            }
            let marker = (0.25 * ppm).max(4.0);
            let (sx, sy) = view.pixel(trial.field.start.0, trial.field.start.1);
            canvas.disc(sx, sy, marker, START);
            let (gx, gy) = view.pixel(trial.field.goal.0, trial.field.goal.1);
            canvas.disc(gx, gy, marker, GOAL);
            canvas
        })
        .collect();
    let (w, h) = (tiles.iter().map(|t| t.width).max().unwrap_or(0), tiles.iter().map(|t| t.height).max().unwrap_or(0));
    let columns = tiles.len().min(2);
    let rows = tiles.len().div_ceil(columns);
    let gap = 6;
    let mut mosaic = Canvas::new(columns * (w + gap) - gap, rows * (h + gap) - gap, [60, 60, 60]);
    for (k, tile) in tiles.iter().enumerate() {
        let (ox, oy) = ((k % columns) * (w + gap), (k / columns) * (h + gap));
        for y in 0..tile.height {
            for x in 0..tile.width {
                mosaic.set((ox + x) as i64, (oy + y) as i64, tile.get(x, y));
            }
        }
    }
    let dir = path.parent().expect("a file in a folder");
    std::fs::create_dir_all(dir).map_err(|error| CliError::Io { path: dir.to_path_buf(), error })?;
    let tmp = path.with_extension("png.tmp");
    mosaic.save_png(&tmp).map_err(|error| CliError::Io { path: tmp.clone(), error })?;
    std::fs::rename(&tmp, path).map_err(|error| CliError::Io { path: path.to_path_buf(), error })
}

/// What `report` needs to rebuild the tables from the trial records alone.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct RunLayout {
    table: String,
    title: String,
    methods: Vec<(String, String)>,
    /// Reference rows (Planner, Expert), below the methods and out of rankings.
    #[serde(default)]
    references: Vec<(String, String)>,
    robots: Vec<(String, String)>,
    /// The key each cell's evaluation carries in this run (`"method/robot"` → key): a trial
    /// record left from other settings is not one of this run's cells. Absent in runs written
    /// before it existed, whose cells are not checked.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    cell_keys: BTreeMap<String, String>,
}

fn run_layout(resolved: &ResolvedExperiment, jobs: &[Job]) -> RunLayout {
    RunLayout {
        cell_keys: jobs.iter().filter_map(|j| j.id.strip_prefix("evaluate/").map(|cell| (cell.to_string(), j.key.clone()))).collect(),
        table: resolved.experiment.clone(),
        title: resolved.settings.description.clone(),
        methods: resolved.settings.eval.methods.iter().filter(|m| !resolved.methods[*m].is_reference()).map(|m| (m.clone(), resolved.methods[m].display_name().to_string())).collect(),
        references: resolved.settings.eval.methods.iter().filter(|m| resolved.methods[*m].is_reference()).map(|m| (m.clone(), resolved.methods[m].display_name().to_string())).collect(),
        robots: resolved.settings.eval.robots.iter().map(|r| (r.clone(), resolved.robots[r].display_name().to_string())).collect(),
    }
}

/// Rebuilds `RUN_DIR/tables/` from `RUN_DIR/layout.json` and `RUN_DIR/trials/`; returns the
/// Markdown table. With `partial`, cells whose evaluation has not run are shown as dashes
/// instead of being an error.
pub fn report_run(run_dir: &Path) -> Result<String, CliError> {
    report_cells(run_dir, false)
}

/// A run's table layout and the trial records of its cells (with `partial`, of those evaluated
/// so far).
fn run_cells(run_dir: &Path, partial: bool) -> Result<(TableLayout, Vec<TrialRecord>), CliError> {
    let layout_path = run_dir.join("layout.json");
    let text = std::fs::read_to_string(&layout_path).map_err(|error| CliError::Io { path: layout_path.clone(), error })?;
    let layout: RunLayout = serde_json::from_str(&text).map_err(|e| CliError::Usage(format!("{}: {e}", layout_path.display())))?;
    let mut records: Vec<TrialRecord> = Vec::new();
    for (method, _) in layout.methods.iter().chain(&layout.references) {
        for (robot, _) in &layout.robots {
            let path = run_dir.join("trials").join(file_stem(method)).join(format!("{}.parquet", file_stem(robot)));
            if !path.is_file() {
                if partial {
                    eprintln!("{method} on {robot}: not evaluated yet");
                    continue;
                }
                return Err(CliError::Usage(format!("{}: missing; the evaluation of {method} on {robot} has not run (run the experiment again)", path.display())));
            }
            if let Some(expected) = layout.cell_keys.get(&format!("{method}/{robot}")) {
                let status_path = path.with_extension("json");
                let found = read_status(&status_path).filter(|s| s.finished).map(|s| s.key);
                if found.as_ref() != Some(expected) {
                    let why = format!(
                        "{}: the trials of {method} on {robot} were made under other settings (key {}, this run's is {expected}); run the experiment again",
                        status_path.display(),
                        found.as_deref().unwrap_or("none")
                    );
                    if partial {
                        eprintln!("{method} on {robot}: left out, {why}");
                        continue;
                    }
                    return Err(CliError::Usage(why));
                }
            }
            records.extend(xnav_data::trials::read(&path).map_err(|e| CliError::Usage(e.to_string()))?);
        }
    }
    let table = TableLayout { table: layout.table.clone(), title: layout.title.clone(), methods: layout.methods.clone(), references: layout.references.clone(), robots: layout.robots.clone() };
    Ok((table, records))
}

fn report_cells(run_dir: &Path, partial: bool) -> Result<String, CliError> {
    let (table, records) = run_cells(run_dir, partial)?;
    let rows = table_rows(&table, &records);
    write_tables(&run_dir.join("tables"), &table, &rows).map_err(|e| CliError::Usage(e.to_string()))?;
    let diagnostics = xnav_data::tables::diagnostics_markdown(&table, &records);
    let path = run_dir.join("tables").join(format!("{}_trials.md", table.table));
    write_atomic(&path, diagnostics.as_bytes()).map_err(|error| CliError::Io { path: path.clone(), error })?;
    Ok(format!("{}\n{diagnostics}", xnav_data::tables::markdown(&table, &rows)))
}

pub fn report(args: &ReportArgs) -> Result<ExitCode, CliError> {
    let markdown = report_cells(&args.run_dir, args.partial)?;
    println!("{markdown}");
    if let Some(paper) = &args.paper {
        println!("{}", compare_with_paper(&args.run_dir, args.partial, paper)?);
    }
    Ok(ExitCode::SUCCESS)
}

/// Writes tables/<table>_vs_paper.md: the run's cells (as the report just wrote them) against
/// published ones.
fn compare_with_paper(run_dir: &Path, partial: bool, paper: &Path) -> Result<String, CliError> {
    let text = std::fs::read_to_string(paper).map_err(|error| CliError::Io { path: paper.to_path_buf(), error })?;
    let cells = xnav_data::paper::read_paper_csv(&text).map_err(|e| CliError::Usage(format!("{}: {e}", paper.display())))?;
    let (table, records) = run_cells(run_dir, partial)?;
    let markdown = xnav_data::paper::comparison_markdown(&table, &table_rows(&table, &records), &cells, "xnav");
    let path = run_dir.join("tables").join(format!("{}_vs_paper.md", table.table));
    write_atomic(&path, markdown.as_bytes()).map_err(|error| CliError::Io { path: path.clone(), error })?;
    Ok(markdown)
}

fn git_commit(root: &Path) -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(root)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

pub fn run(project: &Project, args: &RunArgs) -> Result<ExitCode, CliError> {
    run_graph(project, args, None)
}

/// `xnav-bench run-job RUN_DIR JOB`: one job of a planned run, through the same code path as a
/// local runner's (claimed, decided, executed, recorded).
pub fn run_job(args: &crate::cli::RunJobArgs) -> Result<ExitCode, CliError> {
    let path = args.run_dir.join(INVOCATION);
    let text = std::fs::read_to_string(&path).map_err(|error| CliError::Io { path: path.clone(), error })?;
    let invocation: Invocation = serde_json::from_str(&text).map_err(|e| CliError::Usage(format!("{}: {e}", path.display())))?;
    let project = Project::at(&invocation.project_root);
    let threads = args.threads.or_else(|| std::env::var("SLURM_CPUS_PER_TASK").ok().and_then(|s| s.parse().ok()));
    let run_args = RunArgs {
        experiment: ExperimentArgs { experiment: invocation.experiment, profile: invocation.profile, set: invocation.set },
        dry_run: false,
        jobs: Some(1),
        threads,
        results: Some(invocation.results),
        executor: crate::cli::Executor::Local,
        wait: false,
        cluster: crate::cli::ClusterArgs::default(),
    };
    run_graph(&project, &run_args, Some(&args.job))
}

/// The run, or with `only` one job of it whose dependencies have finished.
fn run_graph(project: &Project, args: &RunArgs, only: Option<&str>) -> Result<ExitCode, CliError> {
    if args.jobs == Some(0) || args.threads == Some(0) {
        return Err(CliError::Usage("--jobs and --threads must be at least 1".into()));
    }
    let started = Instant::now();
    let resolved = resolve(project, &args.experiment)?;
    let profile = resolved.profile.clone().unwrap_or_else(|| "paper".into());
    let results = args.results.clone().unwrap_or_else(|| project.root.join("results"));
    let results = if results.is_absolute() { results } else { std::env::current_dir().map(|d| d.join(&results)).unwrap_or(results) };
    let Plan { jobs, run_dir } = plan(&resolved, &results, &profile)?;
    // With `only`, the job and what it needs; the rest of the graph is left alone.
    let scope: Vec<bool> = match only {
        None => vec![true; jobs.len()],
        Some(id) => {
            let target = jobs
                .iter()
                .position(|j| j.id == id)
                .ok_or_else(|| CliError::Usage(format!("run-job: no job {id:?} in this run; its jobs are {}", jobs.iter().map(|j| j.id.as_str()).collect::<Vec<_>>().join(", "))))?;
            let mut scope = vec![false; jobs.len()];
            let mut stack = vec![target];
            while let Some(i) = stack.pop() {
                if !scope[i] {
                    scope[i] = true;
                    stack.extend(jobs[i].deps.iter().copied());
                }
            }
            scope
        }
    };
    let mut adopted: Vec<&str> = if args.dry_run { Vec::new() } else { jobs.iter().zip(&scope).filter(|(j, s)| **s && adopt(&results, &profile, j)).map(|(j, _)| j.id.as_str()).collect() };
    if !args.dry_run
        && let Some(demos) = jobs.iter().find(|j| j.kind == JobKind::Demonstrations)
    {
        adopted.extend(jobs.iter().zip(&scope).filter(|(j, s)| **s && adopt_expert_through_demonstrations(&results, &profile, j, demos)).map(|(j, _)| j.id.as_str()));
    }
    if !adopted.is_empty() {
        eprintln!("adopted finished artifacts made under the same settings: {}", adopted.join(", "));
    }
    let experiment_file = crate::setup::experiment_path(project, &args.experiment.experiment)?;
    if only.is_none() {
        print_feasibility(&check_feasibility(project, &experiment_file, &resolved)?);
        print_trial_gains(project, &experiment_file, &resolved)?;
    }
    let (decisions, reasons): (Vec<Decision>, Vec<Option<String>>) = jobs.iter().map(decide).unzip();
    if let Some(id) = only {
        let unfinished: Vec<&str> = jobs.iter().zip(&scope).zip(&decisions).filter(|((j, s), d)| **s && j.id != id && **d != Decision::Reuse).map(|((j, _), _)| j.id.as_str()).collect();
        if !unfinished.is_empty() {
            return Err(CliError::Usage(format!("run-job {id}: its dependencies {} have not finished", unfinished.join(", "))));
        }
    }
    eprintln!("experiment {} (profile {profile}): {}", resolved.experiment, resolved.settings.description);
    for (reason, _) in reasons.iter().zip(&scope).filter(|(_, s)| **s) {
        if let Some(reason) = reason {
            eprintln!("{reason}");
        }
    }
    let count = |d: Decision| decisions.iter().zip(&scope).filter(|&(&x, &s)| s && x == d).count();
    eprintln!("{} jobs: {} to run, {} to resume, {} finished earlier", scope.iter().filter(|&&s| s).count(), count(Decision::Run), count(Decision::Resume), count(Decision::Reuse));
    if args.executor == crate::cli::Executor::Slurm {
        let invocation = Invocation {
            project_root: project.root.canonicalize().unwrap_or_else(|_| project.root.clone()),
            experiment: experiment_file.canonicalize().unwrap_or_else(|_| experiment_file.clone()).to_string_lossy().to_string(),
            profile: args.experiment.profile.clone(),
            set: args.experiment.set.clone(),
            results: results.clone(),
        };
        let submission = crate::slurm::Submission { resolved: &resolved, jobs: &jobs, decisions: &decisions, run_dir: &run_dir, invocation: &invocation, cluster: &args.cluster };
        if !args.dry_run {
            write_run_files(&resolved, &jobs, &run_dir)?;
        }
        crate::slurm::submit(&submission, args.dry_run)?;
        if args.wait && !args.dry_run {
            crate::slurm::wait(&submission)?;
            let markdown = std::fs::read_to_string(run_dir.join("tables").join(format!("{}.md", resolved.experiment))).unwrap_or_default();
            println!("{markdown}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    if args.dry_run {
        for (job, decision) in jobs.iter().zip(&decisions) {
            let deps: Vec<&str> = job.deps.iter().map(|&d| jobs[d].id.as_str()).collect();
            println!("{:<8} {:<36} key {}  after [{}]", format!("{decision:?}").to_lowercase(), job.id, job.key, deps.join(", "));
        }
        return Ok(ExitCode::SUCCESS);
    }
    if only.is_none() {
        write_run_files(&resolved, &jobs, &run_dir)?;
    }

    let workers = args.jobs.unwrap_or(1).min(jobs.len()).max(1);
    let threads = args.threads.unwrap_or_else(|| (all_cores() / workers).max(1));
    let experiment_dir = experiment_file.parent().map(Path::to_path_buf).unwrap_or_else(|| project.root.join("experiments"));
    let ctx = Context {
        project,
        resolved: &resolved,
        experiment: &args.experiment,
        experiment_dir,
        results: results.clone(),
        profile: profile.clone(),
        run_dir: run_dir.clone(),
        threads,
        training: Mutex::new(()),
    };
    let claims = Claims::new();
    let me = claims.me().name();
    // Per job: 0 waiting, 1 running here, 2 done, 3 held by another runner; seconds; the first
    // error; each done job's outputs digest; the decision each job was run under.
    let state = Mutex::new((scope.iter().map(|&s| if s { 0u8 } else { 2 }).collect::<Vec<u8>>(), vec![0.0f64; jobs.len()], None::<CliError>, vec![String::new(); jobs.len()], decisions.clone()));
    let wake = std::sync::Condvar::new();
    let total = jobs.len();
    // Jobs whose holder was announced, so that waiting on another runner is said once per job.
    let announced = Mutex::new(std::collections::BTreeSet::<usize>::new());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                xnav_core::numerics::flush_subnormals();
                loop {
                    let next = {
                        let mut guard = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                        loop {
                            if guard.2.is_some() || guard.0.iter().all(|&s| s == 2) {
                                break None;
                            }
                            // Training jobs take turns: while one trains, another worker
                            // takes an evaluation rather than wait for its turn.
                            let trains = |i: usize| matches!(jobs[i].kind, JobKind::Expert(_) | JobKind::Policy(_)) && decisions[i] != Decision::Reuse;
                            let training_now = (0..total).any(|i| guard.0[i] == 1 && trains(i));
                            let ready = (0..total).find(|&i| guard.0[i] == 0 && jobs[i].deps.iter().all(|&d| guard.0[d] == 2) && !(training_now && trains(i)));
                            if let Some(i) = ready {
                                guard.0[i] = 1;
                                break Some(i);
                            }
                            if guard.0.contains(&3) {
                                // Another runner's jobs: look again shortly (its claim gone,
                                // its status finished, or its holder dead).
                                guard = wake.wait_timeout(guard, CLAIM_POLL).unwrap_or_else(std::sync::PoisonError::into_inner).0;
                                for s in guard.0.iter_mut().filter(|s| **s == 3) {
                                    *s = 0;
                                }
                            } else {
                                guard = wake.wait(guard).unwrap_or_else(std::sync::PoisonError::into_inner);
                            }
                        }
                    };
                    let Some(i) = next else {
                        wake.notify_all();
                        return;
                    };
                    let job = &jobs[i];
                    let began = Instant::now();
                    let inputs: BTreeMap<String, String> = {
                        let guard = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                        job.deps.iter().map(|&d| (jobs[d].id.clone(), guard.3[d].clone())).collect()
                    };
                    let mut decision = decisions[i];
                    // A job finished before this run started is read, not claimed; any other
                    // is claimed first, and decided again under the claim: another runner may
                    // have finished or begun it since.
                    let mut claimed = false;
                    if decision != Decision::Reuse {
                        match claims.try_claim(&job.status_path) {
                            Ok(Attempt::Taken { took_over_from }) => {
                                claimed = true;
                                if let Some(gone) = took_over_from {
                                    eprintln!("{}: its runner {} is gone; taking it over", job.id, gone.name());
                                }
                                let (now, reason) = decide(job);
                                if let Some(reason) = reason.filter(|_| now != decision) {
                                    eprintln!("{reason}");
                                }
                                decision = now;
                            }
                            Ok(Attempt::Held(holder)) => {
                                if announced.lock().unwrap_or_else(std::sync::PoisonError::into_inner).insert(i) {
                                    eprintln!("{}: running in {}; waiting for it", job.id, holder.name());
                                }
                                let mut guard = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                                guard.0[i] = 3;
                                drop(guard);
                                wake.notify_all();
                                continue;
                            }
                            Err(error) => {
                                let mut guard = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                                guard.2.get_or_insert(CliError::Io { path: crate::claims::claim_path(&job.status_path), error });
                                drop(guard);
                                wake.notify_all();
                                continue;
                            }
                        }
                    }
                    // A finished job, or a training to resume, made from other inputs than
                    // those there now starts over.
                    if decision != Decision::Run
                        && let Some(changed) = changed_input(job, &inputs)
                    {
                        eprintln!("{}: the output of {changed} changed since it ran; rerunning", job.id);
                        decision = Decision::Run;
                    }
                    let runner = Some(match std::env::var("SLURM_JOB_ID") {
                        Ok(slurm) => format!("{me} (slurm job {slurm})"),
                        Err(_) => me.clone(),
                    });
                    let outcome = match decision {
                        Decision::Reuse => reuse(job, &inputs),
                        _ => (if decision == Decision::Run { clear_for_rerun(job) } else { Ok(()) })
                            .and_then(|_| write_status(&job.status_path, &JobStatus { inputs: inputs.clone(), runner: runner.clone(), ..JobStatus::started(&job.key) }))
                            .and_then(|_| execute(&ctx, job, decision == Decision::Resume))
                            .and_then(|_| finish(job, began.elapsed().as_secs_f64(), inputs, runner)),
                    };
                    if claimed {
                        claims.release(&job.status_path);
                    }
                    let mut guard = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                    match outcome {
                        Ok(digest) => {
                            guard.0[i] = 2;
                            guard.1[i] = began.elapsed().as_secs_f64();
                            guard.3[i] = digest;
                            guard.4[i] = decision;
                            let done = guard.0.iter().filter(|&&s| s == 2).count();
                            let how = if decision == Decision::Reuse { "reused".to_string() } else { format!("{:.1} s", guard.1[i]) };
                            eprintln!("[{done}/{total}] {} {how}", job.id);
                        }
                        Err(e) => {
                            // Recorded for `status`; the claim is released, so another runner
                            // may try the job again.
                            let _ = write_status(&job.status_path, &JobStatus { inputs: BTreeMap::new(), runner: Some(me.clone()), error: Some(e.to_string()), ..JobStatus::started(&job.key) });
                            guard.2.get_or_insert(CliError::Usage(format!("job {}: {e}", job.id)));
                        }
                    }
                    drop(guard);
                    wake.notify_all();
                }
            });
        }
    });
    let (_, seconds, error, _, decisions) = state.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(e) = error {
        return Err(e);
    }
    let manifest = json!({
        "experiment": resolved.experiment,
        "profile": profile,
        "overrides": resolved.overrides,
        "xnav_version": env!("CARGO_PKG_VERSION"),
        "git_commit": git_commit(&project.root),
        "command": format!("xnav-bench {}", std::env::args().skip(1).collect::<Vec<_>>().join(" ")),
        "seed": resolved.settings.seed,
        "jobs_at_once": workers,
        "threads_per_job": threads,
        "wall_s": started.elapsed().as_secs_f64(),
        "runner": me,
        "jobs": jobs.iter().zip(&decisions).zip(&seconds).map(|((j, d), s)| {
            let status = read_status(&j.status_path);
            json!({ "id": j.id, "key": j.key, "decision": d, "seconds_this_run": s, "seconds_when_run": status.as_ref().map(|s| s.seconds), "ran_by": status.and_then(|s| s.runner) })
        }).collect::<Vec<_>>(),
    });
    // Each runner's own record, and the run's manifest: the last runner to finish writes it.
    let text = serde_json::to_string_pretty(&manifest).expect("serializes");
    let runner_path = run_dir.join("runners").join(format!("{}.json", me.replace(':', "-")));
    write_atomic(&runner_path, text.as_bytes()).map_err(|error| CliError::Io { path: runner_path.clone(), error })?;
    if only.is_none_or(|id| jobs.iter().any(|j| j.id == id && j.kind == JobKind::Report)) {
        let manifest_path = run_dir.join("manifest.json");
        write_atomic(&manifest_path, text.as_bytes()).map_err(|error| CliError::Io { path: manifest_path.clone(), error })?;
    }
    if only.is_some() {
        return Ok(ExitCode::SUCCESS);
    }
    let markdown = std::fs::read_to_string(run_dir.join("tables").join(format!("{}.md", resolved.experiment))).unwrap_or_default();
    println!("{markdown}");
    eprintln!("tables, trials, trajectories and manifest in {} ({:.1} s)", project.display(&run_dir).display(), started.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}

/// `xnav-bench status RUN_DIR`: each job of the run as queued, running (where, since when),
/// done or failed (with its log), from the statuses and claims on disk and, for a run
/// submitted to Slurm, its submission record.
pub fn status(args: &crate::cli::StatusArgs) -> Result<ExitCode, CliError> {
    let path = args.run_dir.join("resolved.ron");
    let text = std::fs::read_to_string(&path).map_err(|error| CliError::Io { path: path.clone(), error })?;
    let resolved: ResolvedExperiment = xnav_core::config::ron_options().from_str(&text).map_err(|e| CliError::Usage(format!("{}: {e}", path.display())))?;
    let profile = resolved.profile.clone().unwrap_or_else(|| "paper".into());
    let results = args.run_dir.parent().and_then(Path::parent).ok_or_else(|| CliError::Usage(format!("{}: not a run folder (results/<experiment>/<profile>/)", args.run_dir.display())))?;
    let Plan { jobs, .. } = plan(&resolved, results, &profile)?;
    let slurm = crate::slurm::submitted(&args.run_dir);
    let mut rows = Vec::new();
    for job in &jobs {
        let status = read_status(&job.status_path).filter(|s| s.key == job.key);
        let holder = crate::claims::is_held(&job.status_path);
        let (state, detail) = match (&status, &holder) {
            (Some(s), _) if s.finished => ("done", format!("{:.1} s by {}", s.seconds, s.runner.as_deref().unwrap_or("an earlier runner"))),
            (_, Some(h)) => ("running", format!("on {} since {}", h.name(), crate::claims::utc_time(h.since_unix_s))),
            (Some(s), None) if s.error.is_some() => ("failed", s.error.clone().unwrap_or_default()),
            _ => ("queued", String::new()),
        };
        let submission = slurm.get(&job.id);
        rows.push(json!({
            "job": job.id,
            "state": state,
            "detail": detail,
            "executor": if submission.is_some() { "slurm" } else { "local" },
            "slurm_job": submission.map(|(id, _)| id),
            "log": submission.map(|(_, log)| log),
            "runner": holder.as_ref().map(crate::claims::Holder::name).or_else(|| status.as_ref().and_then(|s| s.runner.clone())),
        }));
    }
    if args.json {
        let count = |state: &str| rows.iter().filter(|r| r["state"] == state).count();
        println!("{}", json!({ "run_dir": args.run_dir, "jobs": rows, "queued": count("queued"), "running": count("running"), "done": count("done"), "failed": count("failed") }));
    } else {
        for r in &rows {
            let slurm = r["slurm_job"].as_str().map(|id| format!(" [slurm {id}]")).unwrap_or_default();
            let log = if r["state"] == "failed" { r["log"].as_str().map(|l| format!(" (log {l})")).unwrap_or_default() } else { String::new() };
            println!("{:<8} {:<36} {}{slurm}{log}", r["state"].as_str().unwrap_or(""), r["job"].as_str().unwrap_or(""), r["detail"].as_str().unwrap_or(""));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The run's configuration and layout, written before its first job.
pub(crate) fn write_run_files(resolved: &ResolvedExperiment, jobs: &[Job], run_dir: &Path) -> Result<(), CliError> {
    std::fs::create_dir_all(run_dir).map_err(|error| CliError::Io { path: run_dir.to_path_buf(), error })?;
    let resolved_path = run_dir.join("resolved.ron");
    write_atomic(&resolved_path, xnav_core::config::to_ron_string(resolved).as_bytes()).map_err(|error| CliError::Io { path: resolved_path.clone(), error })?;
    let layout_path = run_dir.join("layout.json");
    write_atomic(&layout_path, serde_json::to_string_pretty(&run_layout(resolved, jobs)).expect("serializes").as_bytes()).map_err(|error| CliError::Io { path: layout_path.clone(), error })
}

/// Every evaluated robot's [`Feasibility`] on the trials `resolved` runs. Unless
/// `eval.allow_infeasible_trials`, a robot with a trial no robot of its speed could finish is an
/// error, positioned at the robot's name in the experiment file and naming the numbers.
pub(crate) fn check_feasibility(project: &Project, experiment_file: &Path, resolved: &ResolvedExperiment) -> Result<Vec<Feasibility>, CliError> {
    use xnav_core::config::locate::{FieldPath, Segment};
    let settings = &resolved.settings;
    let (suite, grid, _) = suite_of(resolved)?;
    let experiment_dir = experiment_file.parent().map(Path::to_path_buf).unwrap_or_else(|| project.root.join("experiments"));
    let mut report = Vec::new();
    let mut diagnostics = Vec::new();
    let mut shared: Option<Vec<(f64, bool)>> = None;
    let source = xnav_core::config::SourceFile::read(experiment_file, xnav_core::config::load::display_path(experiment_file, Some(&project.root)))?;
    for (index, (robot, robot_file)) in resolved.evaluated_robots().enumerate() {
        let (model, houses) = trial_robot(project, &experiment_dir, resolved, &suite, robot)?;
        let worlds = match &suite {
            Suite::Fields(s) => TrialWorlds::Fields(s),
            Suite::Houses(_) => TrialWorlds::Houses(&houses),
        };
        let lengths = match &suite {
            // The suite's pairs and their lengths for its footprint, an upper bound of each
            // narrower robot's own (computed once: they are every robot's).
            Suite::Fields(s) if s.pairs.is_some() => {
                if shared.is_none() {
                    shared = Some(shared_pair_lengths(settings.seed, &resolved.experiment, s, &grid, settings.eval.trials_per_robot).map_err(CliError::Usage)?);
                }
                shared.clone().expect("just computed")
            }
            _ => {
                let plan = TrialPlan { experiment: &resolved.experiment, method: "feasibility", robot, robot_file, model: &model, settings, grid: &grid, worlds, threads: 1 };
                trial_lengths(&plan).map_err(|e| CliError::Usage(format!("robot {robot}: {e}")))?
            }
        };
        let f = feasibility(robot, &model, settings, &lengths);
        if f.beyond_reach > 0 && !settings.eval.allow_infeasible_trials {
            let path = FieldPath(vec![Segment::Field("eval".into()), Segment::Field("robots".into()), Segment::Index(index)]);
            diagnostics.push(xnav_core::config::Diagnostic {
                origin: source.origin_of(&path),
                path: Some(path),
                message: format!(
                    "{robot} cannot finish {} of {} trials ({:.1}%) of suite {:?}: their geodesic length (up to {:.2} m, mean {:.2} m) exceeds \
                     its speed limit {:.3} m/s × the trial's {:.1} s (eval.max_steps {} × {} s) = {:.2} m; the speed limit is {}. \
                     Shorten the suite's pairs.geodesic, lengthen eval.max_steps, or set eval.allow_infeasible_trials: true",
                    f.beyond_reach,
                    f.trials,
                    100.0 * f.beyond_reach_share,
                    settings.eval.suite,
                    f.geodesic_max_m,
                    f.geodesic_mean_m,
                    f.speed_limit_m_s,
                    f.trial_s,
                    settings.eval.max_steps,
                    settings.simulation.control_dt(),
                    f.reach_m,
                    f.speed_limit_source,
                ),
            });
        }
        report.push(f);
    }
    if !diagnostics.is_empty() {
        return Err(CliError::Config(xnav_core::config::ConfigError { diagnostics }));
    }
    Ok(report)
}

/// One line per quadruped whose trial gains `eval.quadruped_gains` sets, for the terminal.
pub(crate) fn print_trial_gains(project: &Project, experiment_file: &Path, resolved: &ResolvedExperiment) -> Result<(), CliError> {
    let experiment_dir = experiment_file.parent().map(Path::to_path_buf).unwrap_or_else(|| project.root.join("experiments"));
    for (robot, robot_file) in resolved.evaluated_robots() {
        if robot_file.kind() != RobotKind::Quadruped {
            continue;
        }
        let (model, gains) = trial_model(project, &experiment_dir, resolved, robot)?;
        match gains {
            Some(g) => eprintln!(
                "gains     {robot:<12} kp {:.1} N·m/rad, kd {:.2} N·m·s/rad: eq. 2 from {} at {:.2} kg (the file's kp {}, kd {} apply with eval.quadruped_gains: RobotFile)",
                g.kp,
                g.kd,
                g.template,
                model.total_mass(),
                g.file_kp,
                g.file_kd
            ),
            None => {
                if let Actuation::Legs { kp, kd, .. } = model.actuation {
                    eprintln!("gains     {robot:<12} kp {kp} N·m/rad, kd {kd} N·m·s/rad: the robot file's");
                }
            }
        }
    }
    Ok(())
}

/// One line per robot for the terminal.
pub(crate) fn print_feasibility(report: &[Feasibility]) {
    for f in report {
        eprintln!(
            "feasible  {:<12} {} trials, geodesic {:.2}–{:.2} m (mean {:.2}), reach {:.2} m at {:.3} m/s: {:.1}% beyond reach, {:.1}% beyond 80% of it; straight line blocked in {:.1}%",
            f.robot,
            f.trials,
            f.geodesic_min_m,
            f.geodesic_max_m,
            f.geodesic_mean_m,
            f.reach_m,
            f.speed_limit_m_s,
            100.0 * f.beyond_reach_share,
            100.0 * f.beyond_80_percent_share,
            100.0 * f.straight_line_blocked_share
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demonstrations_job(dir: &Path) -> Job {
        Job { id: "demonstrations".into(), kind: JobKind::Demonstrations, key: "k".into(), deps: Vec::new(), status_path: dir.join("job.json") }
    }

    #[test]
    fn a_finished_status_without_recorded_files_is_not_reused_when_its_output_is_missing() {
        let dir = std::env::temp_dir().join(format!("xnav-decide-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let job = demonstrations_job(&dir);
        std::fs::write(&job.status_path, r#"{"key": "k", "finished": true, "seconds": 0.0}"#).unwrap();
        let (decision, why) = decide(&job);
        assert_eq!(decision, Decision::Run);
        assert_eq!(why.as_deref(), Some("demonstrations: demonstrations.parquet is missing; rerunning"));
        std::fs::write(dir.join("demonstrations.parquet"), b"rows").unwrap();
        assert_eq!(decide(&job), (Decision::Reuse, None));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn file_stems_stay_inside_their_folder() {
        assert_eq!(file_stem("go2"), "go2");
        assert_eq!(file_stem("xnav_wo_te"), "xnav_wo_te");
        assert_eq!(file_stem("../robots/urdf/go2.ron"), "robots_urdf_go2");
        assert_eq!(file_stem("/abs/my robot.ron"), "abs_my_robot");
        assert_eq!(file_stem("../.ron"), "robot");
    }
}
