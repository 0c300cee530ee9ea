//! Stage 2 commands: `collect`, `dataset info`, `train policy`, `bench policy`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use burn::module::Module;

use xnav_core::config::method::Method;
use xnav_core::config::method::{ChunkInference, ChunkLoss, InferenceStrategy};
use xnav_core::config::resolve::resolve_method;
use xnav_core::config::{Project, ResolvedExperiment, to_ron_string};
use xnav_core::fsutil::{content_hash, write_atomic};
use xnav_core::rng::derive;
use xnav_core::task::demos::DemoSet;
use xnav_core::task::layout::unified_layout;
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

use crate::cli::{BenchPolicyArgs, CollectArgs, DatasetCommand, TrainPolicyArgs};
use crate::error::CliError;
use crate::progress::Progress;
use crate::setup::resolve;
use crate::setup::{all_cores, expert_setup};

fn profile_name(resolved: &ResolvedExperiment) -> String {
    resolved.profile.clone().unwrap_or_else(|| "paper".into())
}

fn command_line() -> String {
    format!("xnav-bench {}", std::env::args().skip(1).collect::<Vec<_>>().join(" "))
}

pub(crate) fn expert_policy_dir(results: &Path, profile: &str, group: &str) -> PathBuf {
    results.join("experts").join(profile).join(group).join("policy")
}

/// Where `collect` writes and `train policy` reads the demonstrations.
pub fn dataset_path(results: &Path, profile: &str) -> PathBuf {
    results.join("demos").join(profile).join("demonstrations.parquet")
}

fn json_error(e: impl std::fmt::Display) -> CliError {
    CliError::Usage(e.to_string())
}

pub fn collect_demos(project: &Project, args: &CollectArgs) -> Result<ExitCode, CliError> {
    let resolved = resolve(project, &args.experiment)?;
    let settings = &resolved.settings;
    let profile = profile_name(&resolved);
    let results = args.results.clone().unwrap_or_else(|| project.root.join("results"));
    let threads = args.threads.unwrap_or_else(all_cores);
    let demos = settings.demonstrations;
    let mut episodes = Vec::new();
    let mut contributions = Vec::new();
    let started = Instant::now();
    for spec in &settings.experts.groups {
        let setup = expert_setup(&resolved, spec.group, threads, "flex")?;
        let name = spec.group.snake_name();
        let dir = expert_policy_dir(&results, &profile, name);
        let expert = ExpertPolicy::load(&dir, &setup.device).map_err(|e| {
            CliError::Usage(format!("{e}\nno trained {name} expert for profile {profile}: run `xnav-bench train expert {} --profile {profile} --group {name}` first", resolved.experiment))
        })?;
        let hash = content_hash(&[&dir.join("policy.json"), &dir.join("model.bpk")]).map_err(|e| CliError::Io { path: dir.clone(), error: e })?;
        let level = collection_level(demos.level, setup.grid.levels);
        let mut bar = Progress::new(format!("collect {name} (level {level})"), demos.max_episodes_per_expert);
        let collected = collect(&setup, &expert, &demos, episodes.len() as u64, &mut |p| {
            bar.update(p.episodes_run, &format!("kept {}/{} success {:.1}%", p.kept, p.target, 100.0 * p.successes as f64 / p.episodes_run.max(1) as f64));
        })
        .map_err(CliError::Usage)?;
        let steps: usize = collected.episodes.iter().map(|e| e.steps()).sum();
        eprintln!(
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
    let meta = DatasetMeta {
        format: FORMAT.into(),
        observation_slices: DatasetMeta::slices_of(&set.observation),
        action_size: xnav_core::task::layout::unified_action_layout().size(),
        episodes: set.episodes.len(),
        steps: set.steps(),
        experts: contributions,
        command: command_line(),
        resolved_config: to_ron_string(&resolved),
    };
    xnav_data::demos::write(&path, &set, &meta).map_err(json_error)?;
    let minutes = started.elapsed().as_secs_f64() / 60.0;
    if args.json {
        println!("{}", serde_json::json!({ "dataset": path, "episodes": meta.episodes, "steps": meta.steps, "experts": meta.experts, "wall_minutes": minutes }));
    } else {
        println!("{} episodes, {} steps in {:.1} min → {}", meta.episodes, meta.steps, minutes, project.display(&path).display());
    }
    Ok(ExitCode::SUCCESS)
}

pub fn dataset(command: &DatasetCommand) -> Result<ExitCode, CliError> {
    match command {
        DatasetCommand::Info { file, json } => {
            let info = xnav_data::demos::info(file).map_err(json_error)?;
            if *json {
                println!("{}", serde_json::to_string(&info).expect("serializes"));
                return Ok(ExitCode::SUCCESS);
            }
            println!("{}: {} rows, {} episodes ({} successful)", info.file, info.rows, info.episodes, info.successful_episodes);
            for e in &info.experts {
                println!(
                    "  expert {:<10} level {} kept {:>5} of {:>6} run ({} successful), {} steps, checkpoint {}",
                    e.expert_id, e.level, e.kept, e.episodes_run, e.successes, e.steps, e.checkpoint_hash
                );
            }
            println!("  {:<16} {:>4} {:>10} {:>10} {:>10} {:>10}", "slice", "len", "mean", "std", "min", "max");
            for s in &info.slices {
                println!("  {:<16} {:>4} {:>10.4} {:>10.4} {:>10.4} {:>10.4}", s.name, s.len, s.mean, s.std, s.min, s.max);
            }
            Ok(ExitCode::SUCCESS)
        }
        DatasetCommand::Sensitivity { file, students, windows, json } => {
            let meta = xnav_data::demos::read_meta(file).map_err(json_error)?;
            // The dataset's own slices are the layout its students were trained on.
            let terms: Vec<(&'static str, usize)> = meta.observation_slices.iter().map(|s| (&*Box::leak(s.name.clone().into_boxed_str()), s.len)).collect();
            let layout = xnav_core::task::layout::Layout::from_terms(&terms);
            let (set, _) = xnav_data::demos::read(file, &layout).map_err(json_error)?;
            let device = xnav_learn::device::device("flex").map_err(CliError::Usage)?;
            let mut rows = Vec::new();
            if !json {
                println!("mean squared change of the executed action, {windows} windows per group of {}", file.display());
                println!("  {:<12} {:<10} {:>12} {:>12} {:>12} {:>12} {:>12}", "student", "group", "vs demo", "goal +45°", "history", "laser", "gait clock");
            }
            for dir in students {
                let method = dir.file_name().and_then(|n| n.to_str()).unwrap_or("student").to_string();
                let mut policy = load_policy(&method, &dir.join("policy"), &layout, None, &device).map_err(CliError::Usage)?;
                for group in xnav_core::config::robot::RobotGroup::ALL {
                    let Some(s) = xnav_learn::student::sensitivity::sensitivity(&set, policy.as_mut(), group, *windows, 7) else { continue };
                    if !json {
                        let clock = s.gait_clock_replaced.map_or("–".to_string(), |c| format!("{c:.5}"));
                        println!(
                            "  {:<12} {:<10} {:>12.5} {:>12.5} {:>12.5} {:>12.5} {:>12}",
                            method, s.group, s.error_to_demonstration, s.goal_turned_45_deg, s.history_replaced, s.laser_replaced, clock
                        );
                    }
                    rows.push(serde_json::json!({ "student": method, "folder": dir, "sensitivity": s }));
                }
            }
            if *json {
                println!("{}", serde_json::json!({ "dataset": file, "windows_per_group": windows, "rows": rows }));
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The named method, from the experiment's evaluated ones or the method catalog.
fn method_named(project: &Project, resolved: &ResolvedExperiment, name: &str) -> Result<Method, CliError> {
    if let Some(m) = resolved.methods.get(name) {
        return Ok(m.clone());
    }
    resolve_method(project, name, &project.root.join("experiments")).map_err(|e| match e {
        xnav_core::config::resolve::MethodProblem::Unknown(message) => CliError::Usage(format!("--method: {message}")),
        xnav_core::config::resolve::MethodProblem::Broken(error) => CliError::Config(error),
    })
}

/// How a method's student is built and driven: its network, window, chunk, loss and inference.
pub(crate) struct StudentPlan {
    pub network: NetworkSpec,
    pub observation_steps: usize,
    pub chunk_length: usize,
    pub loss: ChunkLoss,
    pub inference: ChunkInference,
    /// The method a distilled student learns from (CP's Diffusion Policy).
    pub teacher: Option<String>,
}

fn diffusion_settings(m: &xnav_core::config::method::DiffusionPolicy) -> DiffusionSettings {
    DiffusionSettings { edm: m.edm, train_noise_levels: m.train_noise_levels, inference_steps: m.inference_steps, solver: m.solver }
}

pub(crate) fn plan_of(project: &Project, resolved: &ResolvedExperiment, method: &Method, name: &str) -> Result<StudentPlan, CliError> {
    // A one-action chunk is executed as it comes, whatever the robot.
    let single = ChunkInference { wheeled: InferenceStrategy::FirstAction, quadruped: InferenceStrategy::FirstAction, temporal_ensemble_k: 1e-4, executed_steps: 1 };
    let plan = |network, observation_steps, chunk_length, loss, inference| StudentPlan { network, observation_steps, chunk_length, loss, inference, teacher: None };
    Ok(match method {
        Method::NavAct(m) => plan(NetworkSpec::NavAct, m.observation_steps, m.chunk_length, m.loss, m.inference),
        Method::Bct(m) => plan(NetworkSpec::NavAct, m.context_steps, 1, ChunkLoss::Mse, single),
        Method::Bc(m) => plan(NetworkSpec::Bc { hidden: m.hidden.clone() }, 1, 1, ChunkLoss::Mse, single),
        Method::DiffusionPolicy(m) => plan(NetworkSpec::Diffusion(diffusion_settings(m)), m.observation_steps, m.chunk_length, ChunkLoss::Mse, m.inference),
        Method::ConsistencyPolicy(m) => {
            let Method::DiffusionPolicy(teacher) = method_named(project, resolved, &m.teacher)? else {
                return Err(CliError::Usage(format!("method {name:?}: its teacher {:?} is not a DiffusionPolicy", m.teacher)));
            };
            if (teacher.observation_steps, teacher.chunk_length) != (m.observation_steps, m.chunk_length) {
                return Err(CliError::Usage(format!(
                    "method {name:?}: observation_steps {} and chunk_length {} must equal its teacher {:?}'s ({} and {}): the student starts from the teacher's network",
                    m.observation_steps, m.chunk_length, m.teacher, teacher.observation_steps, teacher.chunk_length
                )));
            }
            let network = NetworkSpec::Consistency(ConsistencySettings { teacher: diffusion_settings(&teacher), ctm: m.ctm, inference_steps: m.inference_steps });
            StudentPlan { teacher: Some(m.teacher.clone()), ..plan(network, m.observation_steps, m.chunk_length, ChunkLoss::Mse, m.inference) }
        }
        Method::Planner(_) | Method::Expert(_) => {
            return Err(CliError::Usage(format!("method {name:?} is a reference row ({}): it has no student to train", method.variant_name())));
        }
    })
}

pub fn train_policy(project: &Project, args: &TrainPolicyArgs) -> Result<ExitCode, CliError> {
    let resolved = resolve(project, &args.experiment)?;
    let settings = &resolved.settings;
    let profile = profile_name(&resolved);
    let results = args.run.results.clone().unwrap_or_else(|| project.root.join("results"));
    let method = method_named(project, &resolved, &args.method)?;
    let plan = plan_of(project, &resolved, &method, &args.method)?;
    let layout = unified_layout(&settings.unified);
    let data_path = args.dataset.clone().unwrap_or_else(|| dataset_path(&results, &profile));
    let (set, _) =
        xnav_data::demos::read(&data_path, &layout).map_err(|e| CliError::Usage(format!("{e}\n(demonstrations come from `xnav-bench collect {} --profile {profile}`)", resolved.experiment)))?;
    let shape = NavActShape::new(&layout, &settings.distillation, plan.observation_steps, plan.chunk_length);
    let device = xnav_learn::device::device(&args.run.backend).map_err(CliError::Usage)?;
    let out_dir = results.join("policies").join(&profile).join(&args.method);
    let teacher_dir = match &plan.teacher {
        Some(teacher) => {
            let dir = results.join("policies").join(&profile).join(teacher).join("policy");
            if !dir.join("policy.json").exists() {
                return Err(CliError::Usage(format!(
                    "{} distils its teacher {teacher:?}, which is not trained for profile {profile}: {} is missing (run `xnav-bench train policy {} --profile {profile} --method {teacher}` first)",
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
        seed: derive(settings.seed, &["student", &args.method]),
        out_dir: out_dir.clone(),
        resume: args.run.resume,
        resolved_ron: to_ron_string(&resolved),
        stop_after: args.run.stop_after,
        device: device.clone(),
        teacher: teacher_dir,
    };
    let parameters = match &plan.network {
        NetworkSpec::NavAct => fresh::<NavAct>(&plan.network, &shape, &device, 0).map(|m| m.num_params()),
        NetworkSpec::Bc { .. } => fresh::<BcNet>(&plan.network, &shape, &device, 0).map(|m| m.num_params()),
        NetworkSpec::Diffusion(_) => fresh::<DpNet>(&plan.network, &shape, &device, 0).map(|m| m.num_params()),
        NetworkSpec::Consistency(_) => fresh::<CpNet>(&plan.network, &shape, &device, 0).map(|m| m.policy_parameters()),
    }
    .map_err(CliError::Usage)?;
    eprintln!(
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
    let mut bar: Option<Progress> = None;
    let mut on_batch = |p: xnav_learn::student::train::StudentProgress| {
        let bar = bar.get_or_insert_with(|| Progress::new(format!("{} epochs", args.method), p.epochs * p.batches));
        bar.update(p.epoch * p.batches + p.batch, &format!("epoch {}/{} loss {:.4}", p.epoch + 1, p.epochs, p.last_loss));
    };
    let outcome = match &plan.network {
        NetworkSpec::NavAct => train_student::<NavAct>(&set, &run, &mut on_batch),
        NetworkSpec::Bc { .. } => train_student::<BcNet>(&set, &run, &mut on_batch),
        NetworkSpec::Diffusion(_) => train_student::<DpNet>(&set, &run, &mut on_batch),
        NetworkSpec::Consistency(_) => train_student::<CpNet>(&set, &run, &mut on_batch),
    }
    .map_err(CliError::Usage)?;
    let train_minutes = started.elapsed().as_secs_f64() / 60.0;
    let (policy_dir, metrics, next_action_mse_by_group) = match outcome {
        StudentOutcome::Paused { epoch } => {
            eprintln!("paused after epoch {epoch}; continue with --resume");
            if args.run.json {
                println!("{}", serde_json::json!({ "paused_at_epoch": epoch }));
            }
            return Ok(ExitCode::SUCCESS);
        }
        StudentOutcome::Finished { policy_dir, metrics, next_action_mse_by_group, .. } => (policy_dir, metrics, next_action_mse_by_group),
    };
    // The student against its teachers on held-out embodiments of the training groups.
    let threads = args.run.threads.unwrap_or_else(all_cores);
    let episodes = args.eval_episodes.unwrap_or(settings.experts.eval_episodes_per_level);
    let mut groups = Vec::new();
    if episodes == 0 {
        eprintln!("no held-out evaluation (--eval-episodes 0)");
    }
    for spec in settings.experts.groups.iter().filter(|_| episodes > 0) {
        let name = spec.group.snake_name();
        let setup = expert_setup(&resolved, spec.group, threads, "flex")?;
        let level = collection_level(settings.demonstrations.level, setup.grid.levels);
        let seed = derive(settings.seed, &["student-evaluation", name]);
        let mut policy = load_policy(&args.method, &policy_dir, &layout, Some(&shape), &setup.device).map_err(CliError::Usage)?;
        let mut bar = Progress::new(format!("evaluate {} on {name}", args.method), episodes);
        let (student, evals_per_action) = xnav_learn::student::evaluate::evaluate_student(&setup, policy.as_mut(), level, episodes, seed, |_, finished| bar.update(finished, ""));
        let expert_dir = expert_policy_dir(&results, &profile, name);
        let expert = ExpertPolicy::load(&expert_dir, &setup.device).map_err(CliError::Usage)?;
        let teacher = xnav_learn::student::evaluate::evaluate_expert(&setup, &expert, level, episodes, seed);
        let ratio = if teacher.success_rate > 0.0 { student.success_rate / teacher.success_rate } else { f64::NAN };
        eprintln!(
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
        "validation_next_action_mse": next_action_mse_by_group.iter().map(|(g, v)| (g.snake_name().to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
        "train_minutes_this_call": train_minutes,
        "dataset": data_path,
        "dataset_episodes": set.episodes.len(),
        "dataset_steps": set.steps(),
        "groups": groups,
        "command": command_line(),
    });
    let summary_path = out_dir.join("summary.json");
    write_atomic(&summary_path, serde_json::to_string_pretty(&summary).expect("serializes").as_bytes()).map_err(|e| CliError::Io { path: summary_path.clone(), error: e })?;
    if args.run.json {
        println!("{summary}");
    } else {
        println!("results in {}", project.display(&out_dir).display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Timings of one network: seconds per forward pass at batch 1 on one core and at `batch` on
/// every core, seconds per training step at the training batch, and evaluations per chunk.
struct NetworkTimings {
    latency_s: f64,
    batched_s: f64,
    train_step_s: f64,
    evaluations_per_chunk: usize,
    parameters: usize,
}

fn time_it(seconds: f64, f: &mut dyn FnMut()) -> f64 {
    f();
    let started = Instant::now();
    let mut n = 0usize;
    while started.elapsed().as_secs_f64() < seconds {
        f();
        n += 1;
    }
    started.elapsed().as_secs_f64() / n.max(1) as f64
}

fn time_network<M: xnav_learn::student::policy::Buildable + Sync>(
    plan: &StudentPlan,
    shape: &NavActShape,
    training_batch: usize,
    weight_decay: f64,
    batch: usize,
    seconds: f64,
) -> Result<NetworkTimings, CliError> {
    use burn::prelude::{Device, Tensor, TensorData};
    let device = Device::flex();
    let model = fresh::<M>(&plan.network, shape, &device, 1).map_err(CliError::Usage)?;
    let (lo, la) = (shape.observation_steps, shape.chunk_length);
    let data = |n: usize, w: usize| (0..n * w).map(|i| ((i % 97) as f32 * 0.01).sin()).collect::<Vec<f32>>();
    let input = |n: usize, w: usize| Tensor::<3>::from_data(TensorData::new(data(n * lo, w), [n, lo, w]), &device);
    let mut rng = xnav_core::rng::Rng::new(0);
    let mut evaluations_per_chunk = 0;
    let mut forward = |n: usize| {
        let (out, evaluations) = model.predict(input(n, shape.laser), input(n, shape.history), input(n, shape.proprioception + shape.goal), &mut rng);
        evaluations_per_chunk = evaluations;
        out.into_data().try_to_vec::<f32>().expect("f32").len()
    };
    let one_core = xnav_core::numerics::thread_pool(1).map_err(|e| CliError::Usage(e.to_string()))?;
    let latency_s = one_core.install(|| {
        time_it(seconds, &mut || {
            forward(1);
        })
    });
    let batched_s = time_it(seconds, &mut || {
        forward(batch);
    });
    let ad = device.clone().autodiff();
    let mut train_model = Some(fresh::<M>(&plan.network, shape, &ad, 1).map_err(CliError::Usage)?.with_stand_in_teacher(shape, &ad));
    let mut optim = xnav_learn::student::fit::optimizer(weight_decay);
    let mut rng = xnav_core::rng::Rng::new(0);
    let b = training_batch;
    let chunk = xnav_learn::student::fit::ChunkBatch {
        batch: b,
        observation_steps: lo,
        chunk_length: la,
        laser: data(b * lo, shape.laser),
        history: data(b * lo, shape.history),
        proprioception_goal: data(b * lo, shape.proprioception + shape.goal),
        target: data(b * la, shape.actions),
        mask: vec![1.0; b * la * shape.actions],
    };
    let train_step_s = time_it(seconds, &mut || {
        let m = train_model.take().expect("model");
        let (m, _) = xnav_learn::student::fit::step(m, &mut optim, &chunk, plan.loss, 1e-4, &mut rng, &ad);
        train_model = Some(m);
    });
    Ok(NetworkTimings { latency_s, batched_s, train_step_s, evaluations_per_chunk, parameters: model.policy_parameters() })
}

/// Per method and robot kind: latency of one action at batch 1 on one core, batched actions/s,
/// network evaluations per action and training samples/s.
pub fn bench_policy(project: &Project, args: &BenchPolicyArgs) -> Result<ExitCode, CliError> {
    let experiment = crate::cli::ExperimentArgs { experiment: args.experiment.clone(), profile: args.profile.clone(), set: Vec::new() };
    let resolved = resolve(project, &experiment)?;
    let settings = &resolved.settings;
    let layout = unified_layout(&settings.unified);
    let training = settings.distillation.training;
    let mut rows = Vec::new();
    for name in &args.methods {
        let method = method_named(project, &resolved, name)?;
        let plan = plan_of(project, &resolved, &method, name)?;
        let shape = NavActShape::new(&layout, &settings.distillation, plan.observation_steps, plan.chunk_length);
        let timings = match &plan.network {
            NetworkSpec::NavAct => time_network::<NavAct>(&plan, &shape, training.batch_size, training.weight_decay, args.batch, args.seconds)?,
            NetworkSpec::Bc { .. } => time_network::<BcNet>(&plan, &shape, training.batch_size, training.weight_decay, args.batch, args.seconds)?,
            NetworkSpec::Diffusion(_) => time_network::<DpNet>(&plan, &shape, training.batch_size, training.weight_decay, args.batch, args.seconds)?,
            NetworkSpec::Consistency(_) => time_network::<CpNet>(&plan, &shape, training.batch_size, training.weight_decay, args.batch, args.seconds)?,
        };
        for (kind, strategy) in [("wheeled", plan.inference.wheeled), ("quadruped", plan.inference.quadruped)] {
            // Chunks predicted per action, counted by the executor itself over 60 steps.
            let mut executor = xnav_learn::student::chunks::ChunkExecutor::new(strategy, plan.chunk_length, plan.inference.temporal_ensemble_k, plan.inference.executed_steps);
            let steps = 60;
            for _ in 0..steps {
                if executor.needs_prediction() {
                    executor.push(vec![vec![0.0; shape.actions]; plan.chunk_length]);
                }
                executor.act();
            }
            let chunks_per_action = executor.predictions() as f64 / steps as f64;
            let evals_per_action = chunks_per_action * timings.evaluations_per_chunk as f64;
            rows.push(serde_json::json!({
                "method": name,
                "robot_kind": kind,
                "inference": format!("{strategy:?}"),
                "latency_ms_batch1": 1e3 * timings.latency_s * chunks_per_action,
                "actions_per_s_batched": args.batch as f64 / timings.batched_s / chunks_per_action,
                "batch": args.batch,
                "network_evals_per_action": evals_per_action,
                "train_samples_per_s": training.batch_size as f64 / timings.train_step_s,
                "parameters": timings.parameters,
            }));
        }
    }
    let report = serde_json::json!({ "rows": rows, "threads_batched": all_cores(), "training_batch": training.batch_size, "model_width": settings.distillation.encoders.model_width() });
    if args.json {
        println!("{report}");
    } else {
        for r in &rows {
            println!(
                "{:<10} {:<9} {:<16} {:>9} params  {:>8.3} ms/action at batch 1 (1 core)  {:>8.0} actions/s at batch {}  {:>5.2} network evals/action  {:>6.0} training samples/s",
                r["method"].as_str().unwrap_or(""),
                r["robot_kind"].as_str().unwrap_or(""),
                r["inference"].as_str().unwrap_or(""),
                r["parameters"],
                r["latency_ms_batch1"].as_f64().unwrap_or(f64::NAN),
                r["actions_per_s_batched"].as_f64().unwrap_or(f64::NAN),
                args.batch,
                r["network_evals_per_action"].as_f64().unwrap_or(f64::NAN),
                r["train_samples_per_s"].as_f64().unwrap_or(f64::NAN)
            );
        }
        let e = settings.distillation.encoders;
        let d = settings.distillation.decoder;
        println!(
            "compare Nav-ACT: python3 bench/policy_latency.py --laser-width {} --history-width {} --proprioception-width {} --layers {} --heads {} --feedforward {} --batch {} --train-batch {}",
            e.laser, e.history, e.proprioception, d.layers, d.heads, d.feedforward, args.batch, training.batch_size
        );
    }
    Ok(ExitCode::SUCCESS)
}
