//! Stage 2: the experts' demonstrations collected, and a method's student trained on them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;

use xnav_core::config::method::Method;
use xnav_core::config::method::{ChunkInference, ChunkLoss, InferenceStrategy};
use xnav_core::config::resolve::resolve_method;
use xnav_core::config::{Project, ResolvedExperiment, to_ron_string};
use xnav_core::fsutil::{content_hash, write_atomic};
use xnav_core::rng::derive;
use xnav_core::task::demos::DemoSet;
use xnav_core::task::env::terms::unified_layout;
use xnav_data::demos::{DatasetMeta, ExpertContribution, FORMAT};
use xnav_learn::ppo::checkpoint::ExpertPolicy;
use xnav_learn::student::collect::{collect, collection_level};
use xnav_learn::student::consistency::{ConsistencySettings, CpNet};
use xnav_learn::student::diffusion::{DiffusionSettings, DpNet};
use xnav_learn::student::navact::{NavAct, NavActShape};
use xnav_learn::student::nets::BcNet;
use xnav_learn::student::nets::StudentModel;
use xnav_learn::student::policy::{NetworkSpec, fresh, load_policy};
use xnav_learn::student::train::{StudentOutcome, StudentRun, train_student};

use crate::error::RunError;
use crate::progress::Progress;
use crate::request::{ExperimentRequest, TrainingRequest};
use crate::setup::{all_cores, command_line, expert_setup, profile_name, resolve};

/// Where a group's trained expert policy lives.
pub fn expert_policy_dir(results: &Path, profile: &str, group: &str) -> PathBuf {
    results.join("experts").join(profile).join(group).join("policy")
}

/// Where `collect` writes and `train policy` reads the demonstrations.
pub fn dataset_path(results: &Path, profile: &str) -> PathBuf {
    results.join("demos").join(profile).join(xnav_data::demos::DATASET_FILE)
}

/// What [`collect_demonstrations`] wrote.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Collection {
    /// The Parquet file written.
    pub dataset: PathBuf,
    /// Episodes kept.
    pub episodes: usize,
    /// Their steps.
    pub steps: usize,
    /// What each expert contributed.
    pub experts: Vec<ExpertContribution>,
    /// Wall time of the collection [min].
    pub wall_minutes: f64,
}

/// Every trained expert of the experiment drives its own group's robots; the episodes kept go
/// to `results/demos/<profile>/demonstrations.parquet`.
pub fn collect_demonstrations(
    project: &Project,
    experiment: &ExperimentRequest,
    results: Option<&Path>,
    threads: Option<usize>,
) -> Result<Collection, RunError> {
    let resolved = resolve(project, experiment)?;
    let settings = &resolved.settings;
    let profile = profile_name(&resolved);
    let results = results.map_or_else(|| project.root.join("results"), Path::to_path_buf);
    let threads = threads.unwrap_or_else(all_cores);
    let demos = settings.demonstrations;
    let mut episodes = Vec::new();
    let mut contributions = Vec::new();
    let started = Instant::now();
    for spec in &settings.experts.groups {
        let setup = expert_setup(&resolved, spec.group, threads, "flex")?;
        let setup = crate::locomotion::with_locomotion(setup, &results, &profile, &resolved.experiment)?;
        let name = spec.group.snake_name();
        let dir = expert_policy_dir(&results, &profile, name);
        let expert = ExpertPolicy::load(&dir, &setup.device).map_err(|e| {
            RunError::Usage(format!(
                "{e}\nno trained {name} expert for profile {profile}: run `xnav-bench train expert \
                {} --profile {profile} --group {name}` first",
                resolved.experiment
            ))
        })?;
        let hash = content_hash(&[&dir.join("policy.json"), &dir.join("model.bpk")])
            .map_err(|e| RunError::Io { path: dir.clone(), error: e })?;
        let level = collection_level(demos.level, setup.grid.levels);
        let mut bar = Progress::new(format!("collect {name} (level {level})"), demos.max_episodes_per_expert);
        let collected = collect(&setup, &expert, &demos, episodes.len() as u64, &mut |p| {
            bar.update(
                p.episodes_run,
                &format!(
                    "kept {}/{} success {:.1}%",
                    p.kept,
                    p.target,
                    100.0 * p.successes as f64 / p.episodes_run.max(1) as f64
                ),
            );
        })?;
        let steps: usize = collected.episodes.iter().map(|e| e.steps()).sum();
        say!(
            "{name}: {} episodes run at level {level}, {} successful ({:.1}%), {} kept ({steps} steps)",
            collected.episodes_run,
            collected.successes,
            100.0 * collected.successes as f64 / collected.episodes_run.max(1) as f64,
            collected.episodes.len()
        );
        contributions.push(ExpertContribution {
            expert_id: name.into(),
            checkpoint_hash: hash,
            level,
            episodes_run: collected.episodes_run,
            successes: collected.successes,
            kept: collected.episodes.len(),
            steps,
        });
        episodes.extend(collected.episodes);
    }
    let set = DemoSet { observation: unified_layout(&settings.unified), episodes };
    let path = dataset_path(&results, &profile);
    let meta = dataset_meta(
        &set,
        contributions,
        to_ron_string(&crate::setup::narrowed_to(&resolved, crate::setup::SharedJob::Demonstrations)),
    );
    xnav_data::demos::write(&path, &set, &meta)?;
    let wall_minutes = started.elapsed().as_secs_f64() / 60.0;
    Ok(Collection { dataset: path, episodes: meta.episodes, steps: meta.steps, experts: meta.experts, wall_minutes })
}

/// The metadata written beside a dataset of `set`'s episodes.
fn dataset_meta(set: &DemoSet, experts: Vec<ExpertContribution>, resolved_config: String) -> DatasetMeta {
    DatasetMeta {
        format: FORMAT.into(),
        observation_slices: DatasetMeta::slices_of(&set.observation),
        action_size: xnav_core::task::layout::unified_action_layout().size(),
        episodes: set.episodes.len(),
        steps: set.steps(),
        experts,
        command: command_line(),
        resolved_config,
    }
}

/// The named method, from the experiment's evaluated ones or the method catalog.
pub fn method_named(project: &Project, resolved: &ResolvedExperiment, name: &str) -> Result<Method, RunError> {
    if let Some(m) = resolved.methods.get(name) {
        return Ok(m.clone());
    }
    resolve_method(project, name, &project.root.join("experiments")).map_err(|e| match e {
        xnav_core::config::resolve::MethodProblem::Unknown(message) => RunError::Usage(format!("--method: {message}")),
        xnav_core::config::resolve::MethodProblem::Broken(error) => RunError::Config(error),
    })
}

/// How a method's student is built and driven: its network, window, chunk, loss and inference.
pub struct StudentPlan {
    /// The network and its settings.
    pub network: NetworkSpec,
    /// Observations in its input window.
    pub observation_steps: usize,
    /// Actions per predicted chunk.
    pub chunk_length: usize,
    /// How a chunk is scored against the demonstration.
    pub loss: ChunkLoss,
    /// How chunks become executed actions, per robot kind.
    pub inference: ChunkInference,
    /// The method a distilled student learns from (CP's Diffusion Policy).
    pub teacher: Option<String>,
}

fn diffusion_settings(m: &xnav_core::config::method::DiffusionPolicy) -> DiffusionSettings {
    DiffusionSettings {
        edm: m.edm,
        train_noise_levels: m.train_noise_levels,
        inference_steps: m.inference_steps,
        solver: m.solver,
    }
}

/// How `method` (named `name`) is built and driven; a Consistency Policy's teacher is looked up
/// and must match its window and chunk.
pub fn plan_of(
    project: &Project,
    resolved: &ResolvedExperiment,
    method: &Method,
    name: &str,
) -> Result<StudentPlan, RunError> {
    // A one-action chunk is executed as it comes, whatever the robot.
    let single = ChunkInference {
        wheeled: InferenceStrategy::FirstAction,
        quadruped: InferenceStrategy::FirstAction,
        temporal_ensemble_k: 1e-4,
        executed_steps: 1,
    };
    let plan = |network, observation_steps, chunk_length, loss, inference| StudentPlan {
        network,
        observation_steps,
        chunk_length,
        loss,
        inference,
        teacher: None,
    };
    Ok(match method {
        Method::NavAct(m) => plan(NetworkSpec::NavAct, m.observation_steps, m.chunk_length, m.loss, m.inference),
        Method::Bct(m) => plan(NetworkSpec::NavAct, m.context_steps, 1, ChunkLoss::Mse, single),
        Method::Bc(m) => plan(NetworkSpec::Bc { hidden: m.hidden.clone() }, 1, 1, ChunkLoss::Mse, single),
        Method::DiffusionPolicy(m) => plan(
            NetworkSpec::Diffusion(diffusion_settings(m)),
            m.observation_steps,
            m.chunk_length,
            ChunkLoss::Mse,
            m.inference,
        ),
        Method::ConsistencyPolicy(m) => {
            let Method::DiffusionPolicy(teacher) = method_named(project, resolved, &m.teacher)? else {
                return Err(RunError::Usage(format!(
                    "method {name:?}: its teacher {:?} is not a DiffusionPolicy",
                    m.teacher
                )));
            };
            if (teacher.observation_steps, teacher.chunk_length) != (m.observation_steps, m.chunk_length) {
                return Err(RunError::Usage(format!(
                    "method {name:?}: observation_steps {} and chunk_length {} must equal its teacher {:?}'s ({} and \
                        {}): the student starts from the teacher's network",
                    m.observation_steps, m.chunk_length, m.teacher, teacher.observation_steps, teacher.chunk_length
                )));
            }
            let network = NetworkSpec::Consistency(ConsistencySettings {
                teacher: diffusion_settings(&teacher),
                ctm: m.ctm,
                inference_steps: m.inference_steps,
            });
            StudentPlan {
                teacher: Some(m.teacher.clone()),
                ..plan(network, m.observation_steps, m.chunk_length, ChunkLoss::Mse, m.inference)
            }
        }
        Method::Planner(_) | Method::Expert(_) => {
            return Err(RunError::Usage(format!(
                "method {name:?} is a reference row ({}): it has no student to train",
                method.variant_name()
            )));
        }
    })
}

/// A student's training: which method, on which dataset, evaluated how.
#[derive(Debug, Clone)]
pub struct PolicyRequest {
    /// The experiment whose settings the student trains under.
    pub experiment: ExperimentRequest,
    /// The method's name (the experiment's, or one in `experiments/methods/`).
    pub method: String,
    /// The demonstrations [default: the profile's collected dataset].
    pub dataset: Option<PathBuf>,
    /// Held-out embodiments per group to compare student and expert on [default: the
    /// experts' `eval_episodes_per_level`]; 0 skips the comparison.
    pub eval_episodes: Option<usize>,
    /// Resume, results folder, threads, backend, pause point.
    pub run: TrainingRequest,
}

/// A training call's end.
pub enum PolicyTraining {
    /// `stop_after` was reached: `epoch` epochs are done and checkpointed.
    Paused {
        /// Epochs done.
        epoch: usize,
    },
    /// Trained; `summary` is what `summary.json` in `out_dir` holds.
    Finished {
        /// `results/policies/<profile>/<method>/`.
        out_dir: PathBuf,
        /// The student's numbers, and its scores against the experts.
        summary: serde_json::Value,
    },
}

/// What a student's training (on the demonstrations, or in on-policy rounds) is set up from.
struct StudentJob {
    resolved: ResolvedExperiment,
    profile: String,
    results: PathBuf,
    method: Method,
    plan: StudentPlan,
    set: DemoSet,
    data_path: PathBuf,
    shape: NavActShape,
    /// `results/policies/<students>/<method>/`.
    out_dir: PathBuf,
    /// The training on the demonstrations.
    run: StudentRun,
}

fn student_job(project: &Project, args: &PolicyRequest) -> Result<StudentJob, RunError> {
    let resolved = resolve(project, &args.experiment)?;
    let settings = &resolved.settings;
    let profile = profile_name(&resolved);
    let results = args.run.results.clone().unwrap_or_else(|| project.root.join("results"));
    let method = method_named(project, &resolved, &args.method)?;
    let plan = plan_of(project, &resolved, &method, &args.method)?;
    let layout = unified_layout(&settings.unified);
    let data_path = args.dataset.clone().unwrap_or_else(|| dataset_path(&results, &profile));
    let (set, _) = xnav_data::demos::read(&data_path, &layout).map_err(|e| {
        RunError::Usage(format!(
            "{e}\n(demonstrations come from `xnav-bench collect {} --profile {profile}`)",
            resolved.experiment
        ))
    })?;
    let shape = NavActShape::new(&layout, &settings.distillation, plan.observation_steps, plan.chunk_length);
    let device = xnav_learn::device::device(&args.run.backend)?;
    let students = settings.distillation.students_folder(&profile);
    let out_dir = results.join("policies").join(&students).join(&args.method);
    let teacher_dir = match &plan.teacher {
        Some(teacher) => {
            let dir = results.join("policies").join(&students).join(teacher).join("policy");
            if !dir.join("policy.json").exists() {
                return Err(RunError::Usage(format!(
                    "{} distils its teacher {teacher:?}, which is not trained for profile {profile}: {} is missing \
                        (run `xnav-bench train policy {} --profile {profile} --method {teacher}` first)",
                    args.method,
                    project.display(&dir.join("policy.json")).display(),
                    resolved.experiment
                )));
            }
            Some(dir)
        }
        None => None,
    };
    let run = StudentRun {
        method: args.method.clone(),
        network: plan.network.clone(),
        shape: shape.clone(),
        inference: plan.inference,
        loss: plan.loss,
        training: settings.distillation.for_method(&args.method).training,
        seed: settings.distillation.student_training_seed(settings.seed, &args.method),
        out_dir: out_dir.clone(),
        resume: args.run.resume,
        resolved_ron: to_ron_string(&crate::setup::narrowed_to(
            &resolved,
            crate::setup::SharedJob::Policy(&args.method),
        )),
        stop_after: args.run.stop_after,
        device,
        teacher: teacher_dir,
        warm_start: None,
    };
    Ok(StudentJob { resolved, profile, results, method, plan, set, data_path, shape, out_dir, run })
}

/// A progress bar per training (an on-policy round is a training of its own, over more data).
fn epoch_bar(method: &str) -> impl FnMut(xnav_learn::student::train::StudentProgress) + '_ {
    let mut bar: Option<(usize, Progress)> = None;
    move |p| {
        let total = p.epochs * p.batches;
        if bar.as_ref().is_none_or(|(t, _)| *t != total) {
            bar = Some((total, Progress::new(format!("{method} epochs"), total)));
        }
        if let Some((_, bar)) = bar.as_mut() {
            bar.update(
                p.epoch * p.batches + p.batch,
                &format!("epoch {}/{} loss {:.4}", p.epoch + 1, p.epochs, p.last_loss),
            );
        }
    }
}

fn train_network(
    network: &NetworkSpec,
    set: &DemoSet,
    run: &StudentRun,
    on_batch: &mut dyn FnMut(xnav_learn::student::train::StudentProgress),
) -> Result<StudentOutcome, RunError> {
    Ok(match network {
        NetworkSpec::NavAct => train_student::<NavAct>(set, run, on_batch),
        NetworkSpec::Bc { .. } => train_student::<BcNet>(set, run, on_batch),
        NetworkSpec::Diffusion(_) => train_student::<DpNet>(set, run, on_batch),
        NetworkSpec::Consistency(_) => train_student::<CpNet>(set, run, on_batch),
    }?)
}

/// Trains (or with `run.resume` continues) a method's student into
/// `results/policies/<profile>/<method>/`, then compares it with the experts on held-out
/// embodiments.
pub fn train_policy(project: &Project, args: &PolicyRequest) -> Result<PolicyTraining, RunError> {
    let StudentJob { resolved, profile, results, method, plan, set, data_path, shape, out_dir, run } =
        student_job(project, args)?;
    let settings = &resolved.settings;
    let layout = unified_layout(&settings.unified);
    let device = run.device.clone();
    let parameters = match &plan.network {
        NetworkSpec::NavAct => fresh::<NavAct>(&plan.network, &shape, &device, 0).map(|m| m.num_params()),
        NetworkSpec::Bc { .. } => fresh::<BcNet>(&plan.network, &shape, &device, 0).map(|m| m.num_params()),
        NetworkSpec::Diffusion(_) => fresh::<DpNet>(&plan.network, &shape, &device, 0).map(|m| m.num_params()),
        NetworkSpec::Consistency(_) => fresh::<CpNet>(&plan.network, &shape, &device, 0).map(|m| m.policy_parameters()),
    }?;
    say!(
        "training {} ({}): {parameters} parameters (d = {}), {} episodes / {} steps, {} epochs of batch {}, into {}",
        args.method,
        method.display_name(),
        shape.model_width(),
        set.episodes.len(),
        set.steps(),
        run.training.epochs,
        run.training.batch_size,
        project.display(&out_dir).display()
    );
    let started = Instant::now();
    let outcome = train_network(&plan.network, &set, &run, &mut epoch_bar(&args.method))?;
    let (policy_dir, metrics, next_action_mse_by_group) = match outcome {
        StudentOutcome::Paused { epoch } => {
            return Ok(PolicyTraining::Paused { epoch });
        }
        StudentOutcome::Finished { policy_dir, metrics, next_action_mse_by_group, .. } => {
            (policy_dir, metrics, next_action_mse_by_group)
        }
    };
    let threads = args.run.threads.unwrap_or_else(all_cores);
    let train_minutes = started.elapsed().as_secs_f64() / 60.0;
    // The student against its teachers on held-out embodiments of the training groups.
    let episodes = args.eval_episodes.unwrap_or(settings.experts.eval_episodes_per_level);
    let mut groups = Vec::new();
    if episodes == 0 {
        say!("no held-out evaluation (--eval-episodes 0)");
    }
    for spec in settings.experts.groups.iter().filter(|_| episodes > 0) {
        let name = spec.group.snake_name();
        let setup = expert_setup(&resolved, spec.group, threads, "flex")?;
        let setup = crate::locomotion::with_locomotion(setup, &results, &profile, &resolved.experiment)?;
        let level = collection_level(settings.demonstrations.level, setup.grid.levels);
        let seed = derive(settings.seed, &["student-evaluation", name]);
        let mut policy = load_policy(&args.method, &policy_dir, &layout, Some(&shape), &setup.device)?;
        let mut bar = Progress::new(format!("evaluate {} on {name}", args.method), episodes);
        let (student, evals_per_action) = xnav_learn::student::evaluate::evaluate_student(
            &setup,
            policy.as_mut(),
            level,
            episodes,
            seed,
            |_, finished| bar.update(finished, ""),
        );
        let expert_dir = expert_policy_dir(&results, &profile, name);
        let expert = ExpertPolicy::load(&expert_dir, &setup.device)?;
        let teacher = xnav_learn::student::evaluate::evaluate_expert(&setup, &expert, level, episodes, seed);
        let ratio = if teacher.success_rate > 0.0 { student.success_rate / teacher.success_rate } else { f64::NAN };
        say!(
            "{name} (level {level}, {episodes} held-out embodiments): student success {:.1}%, expert {:.1}%, ratio {}",
            100.0 * student.success_rate,
            100.0 * teacher.success_rate,
            if ratio.is_finite() { format!("{ratio:.2}") } else { "undefined (the expert never succeeds)".into() }
        );
        groups.push(serde_json::json!({
            "group": name,
            "level": level,
            "episodes": episodes,
            "student": student,
            "expert": teacher,
            "success_ratio": if ratio.is_finite() { serde_json::json!(ratio) } else { serde_json::Value::Null },
            "network_evaluations_per_action": evals_per_action,
        }));
    }
    let last = metrics.last();
    let summary = serde_json::json!({
        "method": args.method,
        "display_name": method.display_name(),
        "parameters": parameters,
        "model_width": shape.model_width(),
        "epochs": metrics.len(),
        "final_train_loss": last.map(|m| m.train_loss),
        "final_validation_loss": last.map(|m| m.validation_loss).filter(|v| v.is_finite()),
        "validation_next_action_mse": next_action_mse_by_group
            .iter()
            .map(|(g, v)| (g.snake_name().to_string(), serde_json::json!(v)))
            .collect::<serde_json::Map<_, _>>(),
        "train_minutes_this_call": train_minutes,
        "dataset": data_path,
        "dataset_episodes": set.episodes.len(),
        "dataset_steps": set.steps(),
        "groups": groups,
        "command": command_line(),
    });
    let summary_path = out_dir.join("summary.json");
    write_atomic(&summary_path, serde_json::to_string_pretty(&summary).expect("serializes").as_bytes())
        .map_err(|e| RunError::Io { path: summary_path.clone(), error: e })?;
    Ok(PolicyTraining::Finished { out_dir, summary })
}

/// Where `method`'s policy for evaluation lives: its on-policy rounds' last policy when
/// `distillation.on_policy_by_method` names it, else its training's.
pub fn serving_policy_dir(
    results: &Path,
    students: &str,
    distillation: &xnav_core::config::experiment::Distillation,
    method: &str,
) -> PathBuf {
    let dir = results.join("policies").join(students).join(method);
    match distillation.on_policy_of(method) {
        Some(_) => dir.join(ON_POLICY_FOLDER).join("policy"),
        None => dir.join("policy"),
    }
}

/// Whether `args.method` has on-policy rounds under its experiment's settings.
pub fn has_on_policy_rounds(project: &Project, args: &PolicyRequest) -> Result<bool, RunError> {
    Ok(resolve(project, &args.experiment)?.settings.distillation.on_policy_of(&args.method).is_some())
}

/// The folder of a method's on-policy rounds, inside its policy folder.
pub const ON_POLICY_FOLDER: &str = "on_policy";

/// Runs (or with `run.resume` continues) the on-policy rounds of `args.method`
/// (`distillation.on_policy_by_method`) from its trained policy into
/// `results/policies/<profile>/<method>/on_policy/`: `round_<k>/` holds each round's episodes
/// and training, `policy/` the last round's policy, `summary.json` what each round collected.
pub fn train_on_policy(project: &Project, args: &PolicyRequest) -> Result<serde_json::Value, RunError> {
    let StudentJob { resolved, profile, results, plan, mut set, shape, out_dir, run, .. } = student_job(project, args)?;
    let settings = &resolved.settings;
    let Some(on_policy) = settings.distillation.on_policy_of(&args.method) else {
        return Err(RunError::Usage(format!(
            "method {:?} has no on-policy rounds (distillation.on_policy_by_method)",
            args.method
        )));
    };
    let base = out_dir.join("policy");
    if !base.join("policy.json").is_file() {
        return Err(RunError::Usage(format!(
            "{}'s on-policy rounds start from its trained policy, and {} is missing (run `xnav-bench train policy {} \
                --profile {profile} --method {}` first)",
            args.method,
            project.display(&base.join("policy.json")).display(),
            resolved.experiment,
            args.method
        )));
    }
    let rounds_dir = out_dir.join(ON_POLICY_FOLDER);
    // A fresh run's rounds follow the policy there now, not an earlier one's; a resumed run
    // keeps the rounds it asks for and drops those past them (it may ask for fewer).
    for entry in std::fs::read_dir(&rounds_dir).into_iter().flatten().flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        let past_the_last =
            name.strip_prefix("round_").and_then(|k| k.parse::<usize>().ok()).is_some_and(|k| k > on_policy.rounds);
        if !args.run.resume && (name.starts_with("round_") || name == "policy") || args.run.resume && past_the_last {
            let path = entry.path();
            std::fs::remove_dir_all(&path).map_err(|error| RunError::Io { path, error })?;
        }
    }
    let threads = args.run.threads.unwrap_or_else(all_cores);
    let resolved_ron = {
        let mut own = crate::setup::narrowed_to(&resolved, crate::setup::SharedJob::Policy(&args.method));
        own.experiment = format!("on_policy/{}", args.method);
        own.settings.distillation.on_policy_by_method.insert(args.method.clone(), on_policy);
        to_ron_string(&own)
    };
    let started = Instant::now();
    let mut policy_dir = base;
    let mut rounds = Vec::new();
    let mut on_batch = epoch_bar(&args.method);
    for round in 1..=on_policy.rounds {
        let round_dir = rounds_dir.join(format!("round_{round}"));
        let (episodes, report) = on_policy_episodes(
            &resolved,
            &results,
            &profile,
            &args.method,
            &policy_dir,
            &shape,
            &on_policy,
            round,
            set.episodes.iter().map(|e| e.episode_id + 1).max().unwrap_or(0),
            &round_dir,
            threads,
        )?;
        set.episodes.extend(episodes);
        let round_run = StudentRun {
            resolved_ron: resolved_ron.clone(),
            out_dir: round_dir.clone(),
            resume: args.run.resume && has_checkpoint(&round_dir),
            training: xnav_core::config::experiment::PolicyTraining { epochs: on_policy.epochs, ..run.training },
            seed: derive(run.seed, &["on-policy", &round.to_string()]),
            stop_after: None,
            warm_start: Some(policy_dir.clone()),
            ..run.clone()
        };
        say!(
            "on-policy round {round}/{}: training {} epochs on {} episodes / {} steps, from {}",
            on_policy.rounds,
            on_policy.epochs,
            set.episodes.len(),
            set.steps(),
            project.display(&policy_dir).display()
        );
        let StudentOutcome::Finished { policy_dir: dir, metrics, .. } =
            train_network(&plan.network, &set, &round_run, &mut on_batch)?
        else {
            unreachable!("an on-policy round has no pause point")
        };
        policy_dir = dir;
        let mut report = report;
        report["final_validation_next_action_mse"] =
            serde_json::json!(metrics.last().map(|m| m.validation_next_action_mse).filter(|v| v.is_finite()));
        rounds.push(report);
    }
    let final_dir = rounds_dir.join("policy");
    std::fs::create_dir_all(&final_dir).map_err(|error| RunError::Io { path: final_dir.clone(), error })?;
    for name in ["policy.json", "model.bpk"] {
        let bytes = std::fs::read(policy_dir.join(name))
            .map_err(|error| RunError::Io { path: policy_dir.join(name), error })?;
        write_atomic(&final_dir.join(name), &bytes)
            .map_err(|error| RunError::Io { path: final_dir.join(name), error })?;
    }
    let summary = serde_json::json!({
        "method": args.method,
        "on_policy": on_policy,
        "rounds": rounds,
        "dataset_episodes": set.episodes.len(),
        "dataset_steps": set.steps(),
        "train_minutes_this_call": started.elapsed().as_secs_f64() / 60.0,
        "command": command_line(),
    });
    let summary_path = rounds_dir.join("summary.json");
    write_atomic(&summary_path, serde_json::to_string_pretty(&summary).expect("serializes").as_bytes())
        .map_err(|e| RunError::Io { path: summary_path.clone(), error: e })?;
    Ok(summary)
}

fn has_checkpoint(dir: &Path) -> bool {
    crate::artifacts::has_checkpoint_to_resume(&dir.join("checkpoints"))
}

/// One on-policy round's episodes: read back from `round_dir/episodes.parquet` when an earlier
/// call wrote them, else collected with every expert group (each driven by the student at
/// `policy_dir`) and written there. Also what each group's collection did.
#[allow(clippy::too_many_arguments)]
fn on_policy_episodes(
    resolved: &ResolvedExperiment,
    results: &Path,
    profile: &str,
    method: &str,
    policy_dir: &Path,
    shape: &NavActShape,
    on_policy: &xnav_core::config::experiment::OnPolicy,
    round: usize,
    first_episode_id: u64,
    round_dir: &Path,
    threads: usize,
) -> Result<(Vec<xnav_core::task::demos::DemoEpisode>, serde_json::Value), RunError> {
    let settings = &resolved.settings;
    let layout = unified_layout(&settings.unified);
    let path = round_dir.join("episodes.parquet");
    if path.exists() {
        let (set, meta) = xnav_data::demos::read(&path, &layout)?;
        say!("on-policy round {round}: {} episodes read from {}", set.episodes.len(), path.display());
        return Ok((set.episodes, serde_json::json!({ "round": round, "groups": meta.experts })));
    }
    let mut episodes = Vec::new();
    let mut contributions = Vec::new();
    for spec in &settings.experts.groups {
        let setup = expert_setup(resolved, spec.group, threads, "flex")?;
        let setup = crate::locomotion::with_locomotion(setup, results, profile, &resolved.experiment)?;
        let name = spec.group.snake_name();
        let expert_dir = expert_policy_dir(results, profile, name);
        let expert = ExpertPolicy::load(&expert_dir, &setup.device)?;
        let hash = content_hash(&[&expert_dir.join("policy.json"), &expert_dir.join("model.bpk")])
            .map_err(|e| RunError::Io { path: expert_dir.clone(), error: e })?;
        let mut student = load_policy(method, policy_dir, &layout, Some(shape), &setup.device)?;
        let seed = derive(settings.seed, &["on-policy", method, name, &round.to_string()]);
        // With a step budget the bar counts steps, and stays short of full until the episode
        // count is reached too.
        let bar_total = on_policy.min_steps_per_expert.unwrap_or(on_policy.episodes_per_expert);
        let mut bar = Progress::new(format!("on-policy round {round}: {method} drives {name}"), bar_total);
        let collected = xnav_learn::student::on_policy::collect_on_policy(
            &setup,
            &expert,
            student.as_mut(),
            on_policy,
            settings.demonstrations.level,
            seed,
            first_episode_id + episodes.len() as u64,
            &mut |p| {
                let position = match on_policy.min_steps_per_expert {
                    None => p.kept,
                    Some(_) if p.kept < p.target => p.kept_steps.min(bar_total.saturating_sub(1)),
                    Some(_) => p.kept_steps.min(bar_total),
                };
                bar.update(
                    position,
                    &format!(
                        "{} episodes, success {:.1}%",
                        p.kept,
                        100.0 * p.successes as f64 / p.episodes_run.max(1) as f64
                    ),
                )
            },
        );
        let steps: usize = collected.episodes.iter().map(|e| e.steps()).sum();
        say!(
            "on-policy round {round}, {name}: {} episodes ({steps} steps), {:.1}% successful",
            collected.episodes.len(),
            100.0 * collected.successes as f64 / collected.episodes_run.max(1) as f64
        );
        contributions.push(ExpertContribution {
            expert_id: name.into(),
            checkpoint_hash: hash,
            level: collected.level,
            episodes_run: collected.episodes_run,
            successes: collected.successes,
            kept: collected.episodes.len(),
            steps,
        });
        episodes.extend(collected.episodes);
    }
    let set = DemoSet { observation: layout, episodes };
    let meta = dataset_meta(&set, contributions, String::new());
    std::fs::create_dir_all(round_dir).map_err(|error| RunError::Io { path: round_dir.to_path_buf(), error })?;
    xnav_data::demos::write(&path, &set, &meta)?;
    Ok((set.episodes, serde_json::json!({ "round": round, "groups": meta.experts })))
}
