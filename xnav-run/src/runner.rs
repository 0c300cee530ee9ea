//! The scheduler: a run's jobs decided, then executed by `--jobs` workers in dependency order
//! (training jobs one at a time), each claimed so that several runners (or Slurm nodes) can
//! share one results folder; then the manifest. Also `run-job` (one job of a planned run) and
//! `status`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use serde_json::json;

use xnav_core::config::{Project, ResolvedExperiment};
use xnav_core::fsutil::write_atomic;

use crate::artifacts::{JobStatus, read_status, write_status};
use crate::claims::{Attempt, Claims};
use crate::decide::{
    adopt, adopt_expert_through_demonstrations, changed_input, clear_for_rerun, decide, finish, keep_before_rerun,
    restore_if_reproduced, reuse,
};
use crate::error::RunError;
use crate::evaluate::{Context, evaluate};
use crate::feasibility::{check_feasibility, print_feasibility, print_trial_gains};
use crate::jobs::{Decision, INVOCATION, Invocation, Job, JobKind};
use crate::plan::{Plan, plan, write_run_files};
use crate::report::report_run;
use crate::request::{Executor, ExperimentRequest, RunRequest, TrainingRequest};
use crate::setup::{all_cores, command_line, profile_name, resolve};
use crate::students::{PolicyRequest, PolicyTraining};
use xnav_learn::ppo::run::Outcome;

/// How often a runner looks again at jobs another runner holds.
const CLAIM_POLL: std::time::Duration = std::time::Duration::from_millis(500);

fn execute(ctx: &Context, job: &Job, resume: bool) -> Result<(), RunError> {
    let run = TrainingRequest {
        resume,
        results: Some(ctx.results.clone()),
        threads: Some(ctx.threads),
        ..TrainingRequest::default()
    };
    // A student's job: the profile's dataset, no held-out evaluation (the cells are the evaluation).
    let policy_request = |method: &str, run| PolicyRequest {
        experiment: ctx.experiment.clone(),
        method: method.to_string(),
        dataset: None,
        eval_episodes: Some(0),
        run,
    };
    match &job.kind {
        JobKind::Locomotion(group) => {
            let _lock = ctx.training.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            match crate::locomotion::train(ctx.project, ctx.experiment, *group, &run)?.outcome {
                xnav_learn::ppo::locomotion::WalkOutcome::Finished(_) => Ok(()),
                xnav_learn::ppo::locomotion::WalkOutcome::Paused { iteration } => {
                    Err(RunError::Usage(format!("job {}: paused at iteration {iteration}", job.id)))
                }
            }
        }
        JobKind::Expert(group) => {
            let _lock = ctx.training.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            match crate::experts::train(ctx.project, ctx.experiment, *group, &run)?.outcome {
                Outcome::Finished(summary) => {
                    crate::experts::summary_lines(&summary).iter().for_each(|line| say!("{line}"))
                }
                Outcome::Paused { iteration } => {
                    return Err(RunError::Usage(format!("job {}: paused at iteration {iteration}", job.id)));
                }
            }
            Ok(())
        }
        JobKind::Demonstrations => {
            let c = crate::students::collect_demonstrations(
                ctx.project,
                ctx.experiment,
                Some(&ctx.results),
                Some(ctx.threads),
            )?;
            say!(
                "{} episodes, {} steps in {:.1} min → {}",
                c.episodes,
                c.steps,
                c.wall_minutes,
                ctx.project.display(&c.dataset).display()
            );
            Ok(())
        }
        JobKind::Policy(method) => {
            let _lock = ctx.training.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            let request = policy_request(method, run);
            match crate::students::train_policy(ctx.project, &request)? {
                PolicyTraining::Finished { .. } => Ok(()),
                PolicyTraining::Paused { epoch } => {
                    Err(RunError::Usage(format!("job {}: paused after epoch {epoch}", job.id)))
                }
            }
        }
        JobKind::OnPolicy(method) => {
            let _lock = ctx.training.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            crate::students::train_on_policy(ctx.project, &policy_request(method, run)).map(|_| ())
        }
        JobKind::Evaluate { method, robot } => evaluate(ctx, method, robot),
        JobKind::Report => report_run(&ctx.run_dir).map(|_| ()),
    }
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

/// How a run ended, for the caller to show.
#[derive(Debug)]
pub enum RunOutcome {
    /// Every job finished here; `markdown` is the experiment's table.
    Finished {
        /// The experiment's table.
        markdown: String,
        /// Where its tables, trials, pictures and manifest are.
        run_dir: PathBuf,
        /// Wall time of this call.
        wall_s: f64,
    },
    /// `run-job`: the one job (and nothing else) finished.
    JobFinished,
    /// A dry run: what each job would do.
    Planned(Vec<PlannedJob>),
    /// Submitted to Slurm. With a dry run, `scripts` holds the batch scripts it would submit;
    /// with `wait`, `markdown` holds the table once every job finished.
    Submitted {
        /// With a dry run: each batch script's path and text.
        scripts: Vec<(PathBuf, String)>,
        /// With `wait`: the table.
        markdown: Option<String>,
    },
}

/// One job of a dry run.
#[derive(Debug, Clone)]
pub struct PlannedJob {
    /// What the runner would do with it.
    pub decision: Decision,
    /// The job's id.
    pub id: String,
    /// The job's key.
    pub key: String,
    /// The ids of the jobs it waits for.
    pub after: Vec<String>,
    /// Its estimated wall time [s] and where the estimate comes from, for a job to run or
    /// resume; `None` where nothing here measured it.
    pub estimate: Option<(f64, &'static str)>,
}

/// What each job is expected to take, from the times recorded here: for a student's training
/// that resumes, its remaining epochs at the mean time of the epochs its `metrics.csv` records;
/// else its own last run at its path (whatever its key then); else, for an evaluation, the mean
/// of this method's recorded cells. Recorded seconds are those of the machine that ran them.
/// `planned_epochs` gives a student training's epochs under this run's settings.
fn estimates(
    jobs: &[Job],
    decisions: &[Decision],
    planned_epochs: &dyn Fn(&Job) -> Option<usize>,
) -> Vec<Option<(f64, &'static str)>> {
    let recorded: Vec<Option<f64>> = jobs
        .iter()
        .map(|j| read_status(&j.status_path).filter(|s| s.finished && s.seconds > 0.0).map(|s| s.seconds))
        .collect();
    let method_of = |j: &Job| match &j.kind {
        JobKind::Evaluate { method, .. } => Some(method.clone()),
        _ => None,
    };
    jobs.iter()
        .zip(decisions)
        .enumerate()
        .map(|(i, (job, decision))| {
            if *decision == Decision::Reuse {
                return None;
            }
            if *decision == Decision::Resume
                && let Some(seconds) = planned_epochs(job).and_then(|planned| remaining_epochs_seconds(job, planned))
            {
                return Some((seconds, "its recorded epochs here"));
            }
            if let Some(seconds) = recorded[i] {
                return Some((seconds, "its last run here"));
            }
            let method = method_of(job)?;
            let cells: Vec<f64> = (0..jobs.len())
                .filter(|&j| method_of(&jobs[j]).as_ref() == Some(&method))
                .filter_map(|j| recorded[j])
                .collect();
            (!cells.is_empty())
                .then(|| (cells.iter().sum::<f64>() / cells.len() as f64, "this method's other cells here"))
        })
        .collect()
}

/// A resumed student training's remaining `planned - done` epochs at the mean wall time of the
/// `done` that its `metrics.csv` records; `None` without a recorded epoch.
fn remaining_epochs_seconds(job: &Job, planned: usize) -> Option<f64> {
    let done = xnav_learn::student::train::read_student_metrics(&job.status_path.with_file_name("metrics.csv"));
    if done.is_empty() {
        return None;
    }
    let mean = done.iter().map(|m| m.wall_s).sum::<f64>() / done.len() as f64;
    Some(planned.saturating_sub(done.len()) as f64 * mean)
}

/// Runs an experiment's whole pipeline: its job graph planned, decided and executed.
pub fn run(project: &Project, request: &RunRequest) -> Result<RunOutcome, RunError> {
    run_graph(project, request, None)
}

/// One job of a run planned by [`run`] (what a Slurm batch script calls), through the same code
/// path as a local runner's (claimed, decided, executed, recorded). Its dependencies must have
/// finished. `threads` defaults to Slurm's `SLURM_CPUS_PER_TASK`, then to all cores.
pub fn run_job(run_dir: &Path, job: &str, threads: Option<usize>) -> Result<RunOutcome, RunError> {
    let path = run_dir.join(INVOCATION);
    let text = std::fs::read_to_string(&path).map_err(|error| RunError::Io { path: path.clone(), error })?;
    let invocation: Invocation =
        serde_json::from_str(&text).map_err(|e| RunError::RunFile { path: path.clone(), message: e.to_string() })?;
    let project = Project::at(&invocation.project_root);
    let threads = threads.or_else(|| std::env::var("SLURM_CPUS_PER_TASK").ok().and_then(|s| s.parse().ok()));
    let request = RunRequest {
        experiment: ExperimentRequest {
            experiment: invocation.experiment,
            profile: invocation.profile,
            set: invocation.set,
        },
        jobs: Some(1),
        threads,
        results: Some(invocation.results),
        ..RunRequest::default()
    };
    run_graph(&project, &request, Some(job))
}

/// The run, or with `only` one job of it whose dependencies have finished.
/// The demonstrations job when it finished under these settings and only its dataset is gone
/// (a clone lacks it by design), while every job in scope that reads it is reused: running it
/// would recollect data nothing reads. Its recorded status stands for it (the digest its
/// readers ran on).
fn unneeded_reruns(jobs: &[Job], scope: &[bool], decisions: &[Decision]) -> Vec<usize> {
    (0..jobs.len())
        .filter(|&i| {
            let job = &jobs[i];
            let readers: Vec<usize> = (0..jobs.len()).filter(|&j| scope[j] && jobs[j].deps.contains(&i)).collect();
            scope[i]
                && job.kind == JobKind::Demonstrations
                && decisions[i] == Decision::Run
                && read_status(&job.status_path)
                    .is_some_and(|s| s.finished && s.key == job.key && !s.artifacts.is_empty())
                && !job.status_path.with_file_name(xnav_data::demos::DATASET_FILE).exists()
                && !readers.is_empty()
                && readers.iter().all(|&j| decisions[j] == Decision::Reuse)
        })
        .collect()
}

fn run_graph(project: &Project, args: &RunRequest, only: Option<&str>) -> Result<RunOutcome, RunError> {
    if args.jobs == Some(0) || args.threads == Some(0) {
        return Err(RunError::Usage("--jobs and --threads must be at least 1".into()));
    }
    let started = Instant::now();
    let resolved = resolve(project, &args.experiment)?;
    let profile = profile_name(&resolved);
    let results = args.results.clone().unwrap_or_else(|| project.root.join("results"));
    let results = if results.is_absolute() {
        results
    } else {
        std::env::current_dir().map(|d| d.join(&results)).unwrap_or(results)
    };
    let Plan { jobs, run_dir } = plan(&resolved, &results, &profile)?;
    let scope = scope_of(&jobs, only)?;
    if !args.dry_run {
        adopt_finished(&results, &profile, &jobs, &scope);
    }
    let experiment_file = crate::setup::experiment_path(project, &args.experiment.experiment)?;
    if only.is_none() {
        print_feasibility(&check_feasibility(project, &experiment_file, &resolved)?);
        print_trial_gains(project, &experiment_file, &resolved)?;
    }
    let (decisions, reasons) = decide_all(&jobs, &scope, only)?;
    say!("experiment {} (profile {profile}): {}", resolved.experiment, resolved.settings.description);
    for (reason, _) in reasons.iter().zip(&scope).filter(|(_, s)| **s) {
        if let Some(reason) = reason {
            say!("{reason}");
        }
    }
    let count = |d: Decision| decisions.iter().zip(&scope).filter(|&(&x, &s)| s && x == d).count();
    say!(
        "{} jobs: {} to run, {} to resume, {} finished earlier",
        scope.iter().filter(|&&s| s).count(),
        count(Decision::Run),
        count(Decision::Resume),
        count(Decision::Reuse)
    );
    if args.executor == Executor::Slurm {
        let invocation = Invocation {
            project_root: project.root.canonicalize().unwrap_or_else(|_| project.root.clone()),
            experiment: experiment_file
                .canonicalize()
                .unwrap_or_else(|_| experiment_file.clone())
                .to_string_lossy()
                .to_string(),
            profile: args.experiment.profile.clone(),
            set: args.experiment.set.clone(),
            results: results.clone(),
        };
        return submit_to_slurm(args, &invocation, &resolved, &jobs, &decisions, &run_dir);
    }
    if args.dry_run {
        let planned = jobs
            .iter()
            .zip(&decisions)
            .zip(estimates(&jobs, &decisions, &|job| match &job.kind {
                JobKind::Policy(method) => Some(resolved.settings.distillation.for_method(method).training.epochs),
                _ => None,
            }))
            .map(|((job, decision), estimate)| PlannedJob {
                decision: *decision,
                id: job.id.clone(),
                key: job.key.clone(),
                after: job.deps.iter().map(|&d| jobs[d].id.clone()).collect(),
                estimate,
            })
            .collect();
        return Ok(RunOutcome::Planned(planned));
    }
    if only.is_none() {
        write_run_files(&resolved, &jobs, &run_dir)?;
    }

    let workers = args.jobs.unwrap_or(1).min(jobs.len()).max(1);
    let threads = args.threads.unwrap_or_else(|| (all_cores() / workers).max(1));
    let experiment_dir =
        experiment_file.parent().map(Path::to_path_buf).unwrap_or_else(|| project.root.join("experiments"));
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
    let (seconds, decisions, me) = schedule(&ctx, &jobs, &scope, &decisions, workers)?;
    write_manifest(
        &RunRecord {
            project,
            resolved: &resolved,
            profile: &profile,
            jobs: &jobs,
            decisions: &decisions,
            seconds: &seconds,
            workers,
            threads,
            started,
            me: &me,
            run_dir: &run_dir,
        },
        only,
    )?;
    if only.is_some() {
        return Ok(RunOutcome::JobFinished);
    }
    let markdown =
        std::fs::read_to_string(run_dir.join("tables").join(format!("{}.md", resolved.experiment))).unwrap_or_default();
    Ok(RunOutcome::Finished { markdown, run_dir, wall_s: started.elapsed().as_secs_f64() })
}

/// The run's jobs submitted to Slurm (`--executor slurm`), waited for with `--wait`.
fn submit_to_slurm(
    args: &RunRequest,
    invocation: &Invocation,
    resolved: &ResolvedExperiment,
    jobs: &[Job],
    decisions: &[Decision],
    run_dir: &Path,
) -> Result<RunOutcome, RunError> {
    let submission =
        crate::slurm::Submission { resolved, jobs, decisions, run_dir, invocation, cluster: &args.cluster };
    if !args.dry_run {
        write_run_files(resolved, jobs, run_dir)?;
    }
    let scripts = crate::slurm::submit(&submission, args.dry_run)?;
    let mut markdown = None;
    if args.wait && !args.dry_run {
        crate::slurm::wait(&submission)?;
        markdown = Some(
            std::fs::read_to_string(run_dir.join("tables").join(format!("{}.md", resolved.experiment)))
                .unwrap_or_default(),
        );
    }
    Ok(RunOutcome::Submitted { scripts, markdown })
}

/// Which jobs this run takes on: all of them, or with `only` the job and what it needs (the
/// rest of the graph is left alone).
fn scope_of(jobs: &[Job], only: Option<&str>) -> Result<Vec<bool>, RunError> {
    Ok(match only {
        None => vec![true; jobs.len()],
        Some(id) => {
            let target = jobs.iter().position(|j| j.id == id).ok_or_else(|| {
                RunError::Usage(format!(
                    "run-job: no job {id:?} in this run; its jobs are {}",
                    jobs.iter().map(|j| j.id.as_str()).collect::<Vec<_>>().join(", ")
                ))
            })?;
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
    })
}

/// Finished artifacts made under the same settings that this run's status files do not know
/// yet, adopted (each job's status written), so that they are reused.
fn adopt_finished(results: &Path, profile: &str, jobs: &[Job], scope: &[bool]) {
    let mut adopted: Vec<&str> =
        jobs.iter().zip(scope).filter(|(j, s)| **s && adopt(results, profile, j)).map(|(j, _)| j.id.as_str()).collect();
    if let Some(demos) = jobs.iter().find(|j| j.kind == JobKind::Demonstrations) {
        adopted.extend(
            jobs.iter()
                .zip(scope)
                .filter(|(j, s)| **s && adopt_expert_through_demonstrations(results, profile, j, demos))
                .map(|(j, _)| j.id.as_str()),
        );
    }
    if !adopted.is_empty() {
        say!("adopted finished artifacts made under the same settings: {}", adopted.join(", "));
    }
}

/// Each job's decision (run, resume or reuse) and why, where a reason is worth saying; with
/// `only`, an error unless everything the job needs is finished.
fn decide_all(
    jobs: &[Job],
    scope: &[bool],
    only: Option<&str>,
) -> Result<(Vec<Decision>, Vec<Option<String>>), RunError> {
    let (mut decisions, mut reasons): (Vec<Decision>, Vec<Option<String>>) = jobs.iter().map(decide).unzip();
    for i in unneeded_reruns(jobs, scope, &decisions) {
        decisions[i] = Decision::Reuse;
        reasons[i] = Some(format!(
            "{}: finished under these settings; its dataset is not here (it is not committed), but every job that \
                reads it is finished, so it is not collected again",
            jobs[i].id
        ));
    }
    if let Some(id) = only {
        let unfinished: Vec<&str> = jobs
            .iter()
            .zip(scope)
            .zip(&decisions)
            .filter(|((j, s), d)| **s && j.id != id && **d != Decision::Reuse)
            .map(|((j, _), _)| j.id.as_str())
            .collect();
        if !unfinished.is_empty() {
            return Err(RunError::Usage(format!(
                "run-job {id}: its dependencies {} have not finished",
                unfinished.join(", ")
            )));
        }
    }
    Ok((decisions, reasons))
}

/// The jobs in `scope` run by `workers` workers in dependency order (training jobs one at a
/// time), each claimed first so that several runners can share one results folder. Returns each
/// job's seconds this run, the decision each ran under, and this runner's name.
fn schedule(
    ctx: &Context,
    jobs: &[Job],
    scope: &[bool],
    decisions: &[Decision],
    workers: usize,
) -> Result<(Vec<f64>, Vec<Decision>, String), RunError> {
    let claims = Claims::new();
    let me = claims.me().name();
    // Per job: 0 waiting, 1 running here, 2 done, 3 held by another runner; seconds; the first
    // error; each done job's outputs digest; the decision each job was run under.
    let state = Mutex::new((
        scope.iter().map(|&s| if s { 0u8 } else { 2 }).collect::<Vec<u8>>(),
        vec![0.0f64; jobs.len()],
        None::<RunError>,
        vec![String::new(); jobs.len()],
        decisions.to_vec(),
    ));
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
                            let trains = |i: usize| crate::jobs::trains(&jobs[i]) && decisions[i] != Decision::Reuse;
                            let training_now = (0..total).any(|i| guard.0[i] == 1 && trains(i));
                            let ready = (0..total).find(|&i| {
                                guard.0[i] == 0
                                    && jobs[i].deps.iter().all(|&d| guard.0[d] == 2)
                                    && !(training_now && trains(i))
                            });
                            if let Some(i) = ready {
                                guard.0[i] = 1;
                                break Some(i);
                            }
                            if guard.0.contains(&3) {
                                // Another runner's jobs: look again shortly (its claim gone,
                                // its status finished, or its holder dead).
                                guard = wake
                                    .wait_timeout(guard, CLAIM_POLL)
                                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                                    .0;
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
                    let (decision, claimed) = match claim(&claims, job, decisions[i]) {
                        Ok(Claim::Go { decision, claimed }) => (decision, claimed),
                        Ok(Claim::Held(holder)) => {
                            if announced.lock().unwrap_or_else(std::sync::PoisonError::into_inner).insert(i) {
                                say!("{}: running in {}; waiting for it", job.id, holder.name());
                            }
                            let mut guard = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                            guard.0[i] = 3;
                            drop(guard);
                            wake.notify_all();
                            continue;
                        }
                        Err(error) => {
                            let mut guard = state.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                            guard.2.get_or_insert(error);
                            drop(guard);
                            wake.notify_all();
                            continue;
                        }
                    };
                    let (decision, outcome) = run_decided(ctx, job, decision, inputs, &me, began);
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
                            let how = if decision == Decision::Reuse {
                                "reused".to_string()
                            } else {
                                format!("{:.1} s", guard.1[i])
                            };
                            say!("[{done}/{total}] {} {how}", job.id);
                        }
                        Err(e) => {
                            // Recorded for `status`; the claim is released, so another runner
                            // may try the job again.
                            let _ = write_status(
                                &job.status_path,
                                &JobStatus {
                                    inputs: BTreeMap::new(),
                                    runner: Some(me.clone()),
                                    error: Some(e.to_string()),
                                    ..JobStatus::started(&job.key)
                                },
                            );
                            guard.2.get_or_insert(RunError::Job { job: job.id.clone(), error: Box::new(e) });
                        }
                    }
                    drop(guard);
                    wake.notify_all();
                }
            });
        }
    });
    let (_, seconds, error, _, decisions) = state.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
    match error {
        Some(e) => Err(e),
        None => Ok((seconds, decisions, me)),
    }
}

/// What claiming a job gave.
enum Claim {
    /// Run it under this decision (`claimed`: this runner holds its claim and releases it).
    Go { decision: Decision, claimed: bool },
    /// A live runner holds it.
    Held(crate::claims::Holder),
}

/// A job finished before this run started is read, not claimed; any other is claimed first, and
/// decided again under the claim: another runner may have finished or begun it since.
fn claim(claims: &Claims, job: &Job, decision: Decision) -> Result<Claim, RunError> {
    if decision == Decision::Reuse {
        return Ok(Claim::Go { decision, claimed: false });
    }
    match claims
        .try_claim(&job.status_path)
        .map_err(|error| RunError::Io { path: crate::claims::claim_path(&job.status_path), error })?
    {
        Attempt::Taken { took_over_from } => {
            if let Some(gone) = took_over_from {
                say!("{}: its runner {} is gone; taking it over", job.id, gone.name());
            }
            let (now, reason) = decide(job);
            if let Some(reason) = reason.filter(|_| now != decision) {
                say!("{reason}");
            }
            Ok(Claim::Go { decision: now, claimed: true })
        }
        Attempt::Held(holder) => Ok(Claim::Held(holder)),
    }
}

/// A claimed (or finished) job run under `decision`, or reused: a job whose inputs changed
/// since it ran starts over. Returns the decision it ran under and its outputs' digest.
fn run_decided(
    ctx: &Context,
    job: &Job,
    mut decision: Decision,
    inputs: BTreeMap<String, String>,
    me: &str,
    began: Instant,
) -> (Decision, Result<String, RunError>) {
    // A finished job, or a training to resume, made from other inputs than
    // those there now starts over.
    if decision != Decision::Run
        && let Some(changed) = changed_input(job, &inputs)
    {
        say!("{}: the output of {changed} changed since it ran; rerunning", job.id);
        decision = Decision::Run;
    }
    let runner = Some(match std::env::var("SLURM_JOB_ID") {
        Ok(slurm) => format!("{me} (slurm job {slurm})"),
        Err(_) => me.to_string(),
    });
    let kept = if decision == Decision::Run { keep_before_rerun(job) } else { None };
    let outcome = match decision {
        Decision::Reuse => reuse(job, &inputs),
        _ => (if decision == Decision::Run { clear_for_rerun(job) } else { Ok(()) })
            .and_then(|_| {
                write_status(
                    &job.status_path,
                    &JobStatus { inputs: inputs.clone(), runner: runner.clone(), ..JobStatus::started(&job.key) },
                )
            })
            .and_then(|_| execute(ctx, job, decision == Decision::Resume))
            .and_then(|_| finish(job, began.elapsed().as_secs_f64(), inputs, runner)),
    };
    if let (Ok(_), Some(kept)) = (&outcome, &kept) {
        match restore_if_reproduced(job, kept) {
            Ok(true) => {
                say!("{}: reproduced its recorded outputs byte for byte; its files are left as they were", job.id)
            }
            Ok(false) => {}
            Err(e) => return (decision, Err(e)),
        }
    }
    (decision, outcome)
}

/// What one run did, for `manifest.json`: each runner's own record, and the run's manifest,
/// which the last runner to finish writes.
struct RunRecord<'a> {
    project: &'a Project,
    resolved: &'a ResolvedExperiment,
    profile: &'a str,
    jobs: &'a [Job],
    decisions: &'a [Decision],
    seconds: &'a [f64],
    workers: usize,
    threads: usize,
    started: Instant,
    me: &'a str,
    run_dir: &'a Path,
}

fn write_manifest(record: &RunRecord, only: Option<&str>) -> Result<(), RunError> {
    let RunRecord { project, resolved, profile, jobs, decisions, seconds, workers, threads, started, me, run_dir } =
        record;
    let manifest = json!({
        "experiment": resolved.experiment,
        "profile": profile,
        "overrides": resolved.overrides,
        "xnav_version": env!("CARGO_PKG_VERSION"),
        "git_commit": git_commit(&project.root),
        "command": command_line(),
        "seed": resolved.settings.seed,
        "jobs_at_once": workers,
        "threads_per_job": threads,
        "wall_s": started.elapsed().as_secs_f64(),
        "runner": me,
        "jobs": jobs.iter().zip(*decisions).zip(*seconds).map(|((j, d), s)| {
            let status = read_status(&j.status_path);
            json!({
                "id": j.id,
                "key": j.key,
                "decision": d,
                "seconds_this_run": s,
                "seconds_when_run": status.as_ref().map(|s| s.seconds),
                "ran_by": status.and_then(|s| s.runner),
            })
        }).collect::<Vec<_>>(),
    });
    // Each runner's own record, and the run's manifest: the last runner to finish writes it.
    let text = serde_json::to_string_pretty(&manifest).expect("serializes");
    let runner_path = run_dir.join("runners").join(format!("{}.json", me.replace(':', "-")));
    write_atomic(&runner_path, text.as_bytes()).map_err(|error| RunError::Io { path: runner_path.clone(), error })?;
    if only.is_none_or(|id| jobs.iter().any(|j| j.id == id && j.kind == JobKind::Report)) {
        let manifest_path = run_dir.join("manifest.json");
        write_atomic(&manifest_path, text.as_bytes())
            .map_err(|error| RunError::Io { path: manifest_path.clone(), error })?;
    }
    Ok(())
}

/// Each job of a run, as [`status`] found it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunStatus {
    /// The run's folder.
    pub run_dir: PathBuf,
    /// Every job of the run, in the plan's order.
    pub jobs: Vec<JobState>,
    /// Jobs waiting to run.
    pub queued: usize,
    /// Jobs a live runner holds.
    pub running: usize,
    /// Jobs finished under their current key.
    pub done: usize,
    /// Jobs whose last attempt failed.
    pub failed: usize,
}

/// One job's state: `queued`, `running`, `done` or `failed`, with where and since when, or why.
#[derive(Debug, Clone, serde::Serialize)]
pub struct JobState {
    /// The job's id.
    pub job: String,
    /// `queued`, `running`, `done` or `failed`.
    pub state: &'static str,
    /// How long it took and who ran it; where and since when it runs; or its error.
    pub detail: String,
    /// `local` or `slurm`.
    pub executor: &'static str,
    /// Its Slurm job id, if it was submitted.
    pub slurm_job: Option<String>,
    /// Its Slurm log, if it was submitted.
    pub log: Option<PathBuf>,
    /// The runner that holds it, or that ran it.
    pub runner: Option<String>,
}

/// `xnav-bench status RUN_DIR`: each job of the run as queued, running (where, since when),
/// done or failed (with its log), from the statuses and claims on disk and, for a run
/// submitted to Slurm, its submission record.
pub fn status(run_dir: &Path) -> Result<RunStatus, RunError> {
    let path = run_dir.join("resolved.ron");
    let text = std::fs::read_to_string(&path).map_err(|error| RunError::Io { path: path.clone(), error })?;
    let resolved: ResolvedExperiment = xnav_core::config::ron_options()
        .from_str(&text)
        .map_err(|e| RunError::RunFile { path: path.clone(), message: e.to_string() })?;
    let profile = profile_name(&resolved);
    let results = run_dir.parent().and_then(Path::parent).ok_or_else(|| {
        RunError::Usage(format!("{}: not a run folder (results/<experiment>/<profile>/)", run_dir.display()))
    })?;
    let Plan { jobs, .. } = plan(&resolved, results, &profile)?;
    let slurm = crate::slurm::submitted(run_dir);
    let mut rows = Vec::new();
    for job in &jobs {
        let status = read_status(&job.status_path).filter(|s| s.key == job.key);
        let holder = crate::claims::is_held(&job.status_path);
        let (state, detail) = match (&status, &holder) {
            (Some(s), _) if s.finished => {
                ("done", format!("{:.1} s by {}", s.seconds, s.runner.as_deref().unwrap_or("an earlier runner")))
            }
            (_, Some(h)) => ("running", format!("on {} since {}", h.name(), crate::claims::utc_time(h.since_unix_s))),
            (Some(s), None) if s.error.is_some() => ("failed", s.error.clone().unwrap_or_default()),
            _ => ("queued", String::new()),
        };
        let submission = slurm.get(&job.id);
        rows.push(JobState {
            job: job.id.clone(),
            state,
            detail,
            executor: if submission.is_some() { "slurm" } else { "local" },
            slurm_job: submission.map(|(id, _)| id.clone()),
            log: submission.map(|(_, log)| log.clone()),
            runner: holder
                .as_ref()
                .map(crate::claims::Holder::name)
                .or_else(|| status.as_ref().and_then(|s| s.runner.clone())),
        });
    }
    let count = |state: &str| rows.iter().filter(|r| r.state == state).count();
    Ok(RunStatus {
        run_dir: run_dir.to_path_buf(),
        queued: count("queued"),
        running: count("running"),
        done: count("done"),
        failed: count("failed"),
        jobs: rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::artifacts::ArtifactRecord;

    #[test]
    fn estimates_come_from_a_jobs_last_run_or_its_methods_other_cells() {
        let dir = std::env::temp_dir().join(format!("xnav-estimates-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let finished = |seconds| JobStatus { finished: true, seconds, ..JobStatus::started("old key") };
        write_status(&dir.join("dp.json"), &finished(600.0)).unwrap();
        write_status(&dir.join("dp_go2.json"), &finished(100.0)).unwrap();
        write_status(&dir.join("dp_a1.json"), &finished(200.0)).unwrap();
        let job = |id: &str, kind: JobKind, file: &str| Job {
            id: id.into(),
            kind,
            key: "k".into(),
            deps: Vec::new(),
            status_path: dir.join(file),
        };
        let evaluate = |m: &str, r: &str| JobKind::Evaluate { method: m.into(), robot: r.into() };
        let jobs = vec![
            job("policy/dp", JobKind::Policy("dp".into()), "dp.json"),
            job("evaluate/dp/go2", evaluate("dp", "go2"), "dp_go2.json"),
            job("evaluate/dp/a1", evaluate("dp", "a1"), "dp_a1.json"),
            job("evaluate/dp/jackal", evaluate("dp", "jackal"), "dp_jackal.json"),
            job("evaluate/cp/jackal", evaluate("cp", "jackal"), "cp_jackal.json"),
        ];
        let twenty_epochs = |job: &Job| matches!(job.kind, JobKind::Policy(_)).then_some(20);
        let run = vec![Decision::Run; jobs.len()];
        let e = estimates(&jobs, &run, &twenty_epochs);
        assert_eq!(e[0], Some((600.0, "its last run here")));
        assert_eq!(e[3], Some((150.0, "this method's other cells here")));
        assert_eq!(e[4], None, "no cell of CP ran here");
        let mut reused = run.clone();
        reused[0] = Decision::Reuse;
        assert_eq!(estimates(&jobs, &reused, &twenty_epochs)[0], None, "a reused job costs nothing");

        let mut resumed = run.clone();
        resumed[0] = Decision::Resume;
        assert_eq!(
            estimates(&jobs, &resumed, &twenty_epochs)[0],
            Some((600.0, "its last run here")),
            "a resumed training that recorded no epoch falls back to its last run"
        );
        let epoch = |n: usize, wall_s: f64| format!("{n},0.5,0.4,0.0001,1000,10.0,{wall_s:.3},0.3\n");
        std::fs::write(
            dir.join("metrics.csv"),
            format!("{}{}{}", "epoch,train_loss,validation_loss,learning_rate,samples,samples_per_s,wall_s,validation_next_action_mse\n", epoch(1, 100.0), epoch(2, 200.0)),
        )
        .unwrap();
        assert_eq!(
            estimates(&jobs, &resumed, &twenty_epochs)[0],
            Some((18.0 * 150.0, "its recorded epochs here")),
            "18 epochs left at the mean of the 2 recorded"
        );
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_missing_dataset_that_only_finished_jobs_read_is_not_collected_again() {
        let dir = std::env::temp_dir().join(format!("xnav-unneeded-{}", std::process::id()));
        let demos_dir = dir.join("demos");
        std::fs::create_dir_all(&demos_dir).unwrap();
        let dataset = ArtifactRecord { path: xnav_data::demos::DATASET_FILE.into(), bytes: 4, hash: "0".into() };
        write_status(
            &demos_dir.join("job.json"),
            &JobStatus { finished: true, artifacts: vec![dataset], ..JobStatus::started("k") },
        )
        .unwrap();
        let jobs = vec![
            Job {
                id: "demonstrations".into(),
                kind: JobKind::Demonstrations,
                key: "k".into(),
                deps: Vec::new(),
                status_path: demos_dir.join("job.json"),
            },
            Job {
                id: "policy/bc".into(),
                kind: JobKind::Policy("bc".into()),
                key: "p".into(),
                deps: vec![0],
                status_path: dir.join("bc.json"),
            },
        ];
        let scope = [true, true];
        assert_eq!(
            unneeded_reruns(&jobs, &scope, &[Decision::Run, Decision::Reuse]),
            [0],
            "every reader finished: not collected again"
        );
        assert!(
            unneeded_reruns(&jobs, &scope, &[Decision::Run, Decision::Run]).is_empty(),
            "a policy to train needs the dataset"
        );
        assert!(
            unneeded_reruns(&jobs[..1], &scope[..1], &[Decision::Run]).is_empty(),
            "a dataset nothing reads in this run is collected when asked for"
        );
        let other_key = Job { key: "other".into(), ..jobs[0].clone() };
        assert!(
            unneeded_reruns(&[other_key, jobs[1].clone()], &scope, &[Decision::Run, Decision::Reuse]).is_empty(),
            "other settings: collected anew"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
