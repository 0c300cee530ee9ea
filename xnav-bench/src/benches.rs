//! `bench …`: throughput measured (benchmarks, not tests): simulation, sensors, the task
//! layer, PPO's rollout and update, and the students' networks.

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use xnav_core::config::experiment::Pipeline;
use xnav_core::config::{Catalog, Project};
use xnav_core::task::env::terms::unified_layout;
use xnav_learn::student::consistency::CpNet;
use xnav_learn::student::diffusion::DpNet;
use xnav_learn::student::navact::{NavAct, NavActShape};
use xnav_learn::student::nets::BcNet;
use xnav_learn::student::policy::{NetworkSpec, fresh};
use xnav_run::setup::{all_cores, expert_setup, resolve, simulation_of};
use xnav_run::students::{StudentPlan, method_named, plan_of};

use crate::cli::{BenchCommand, BenchPolicyArgs, ExperimentArgs, Group, RobotArgs};
use crate::error::CliError;
use crate::inspect::{environment_file, robot_model};

pub fn bench(project: &Project, command: &BenchCommand) -> Result<ExitCode, CliError> {
    use xnav_core::sim::bench::{BenchScene, run};
    let (robots, envs, scenes, seconds, threads, pipeline, json) = match command {
        BenchCommand::Sensors { robot, house, seconds, json } => {
            return bench_sensors(project, robot, house, *seconds, *json);
        }
        BenchCommand::Policy(args) => return bench_policy(project, args),
        BenchCommand::Env { experiment, profile, set, envs, seconds, groups, json } => {
            return bench_env(
                project,
                &ExperimentArgs { experiment: experiment.clone(), profile: profile.clone(), set: set.clone() },
                *envs,
                *seconds,
                groups,
                *json,
            );
        }
        BenchCommand::Physics { sweep, only, json } => {
            return crate::physics_bench::bench_physics(project, sweep, only, *json);
        }
        BenchCommand::Learn { experiment, group, envs, iterations, epochs, threads, json } => {
            return bench_learn(project, experiment, *group, *envs, *iterations, *epochs, *threads, *json);
        }
        BenchCommand::Sim { robots, envs, scenes, seconds, threads, pipeline, set, json } => {
            (robots, envs, scenes, seconds, threads, (pipeline, set), json)
        }
    };
    let settings = simulation_of(project, pipeline.0, pipeline.1)?;
    let pipeline = pipeline.0;
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut rows = Vec::new();
    for reference in robots {
        let args = RobotArgs {
            robot: reference.clone(),
            sample: None,
            seed: 0,
            pipeline: pipeline.clone(),
            set: Vec::new(),
            json: false,
        };
        let model = robot_model(project, &args)?;
        for scene in scenes {
            let scene = match scene.as_str() {
                "plane" => BenchScene::Plane,
                "rough" => BenchScene::Rough,
                other => return Err(CliError::Usage(format!("unknown scene {other:?}: expected plane or rough"))),
            };
            for &n in envs {
                let row = run(&model, &settings, scene, n, if n == 1 { 1 } else { threads }, *seconds);
                if !json {
                    println!(
                        "{:<24} {:<6} envs {:>3} threads {}: {:>8.0} control steps per CPU-s ({:.0} per wall-s, {:.1} \
                            µs CPU per physics step)",
                        row.robot,
                        format!("{:?}", row.scene).to_lowercase(),
                        row.envs,
                        row.threads,
                        row.control_steps_per_cpu_s,
                        row.control_steps_per_wall_s,
                        row.physics_step_cpu_us
                    );
                }
                rows.push(row);
            }
        }
    }
    if *json {
        #[derive(serde::Serialize)]
        struct Report<'a> {
            rows: &'a [xnav_core::sim::bench::SimBenchRow],
            physics_dt_s: f64,
            decimation: u32,
        }
        println!(
            "{}",
            serde_json::to_string(&Report {
                rows: &rows,
                physics_dt_s: settings.physics_dt,
                decimation: settings.decimation
            })
            .expect("serializes")
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn bench_sensors(project: &Project, robot: &str, house: &str, seconds: f64, json: bool) -> Result<ExitCode, CliError> {
    use xnav_core::sim::bench::{BenchScene, bench_env, sensor_rates};
    let model = robot_model(
        project,
        &RobotArgs {
            robot: robot.into(),
            sample: None,
            seed: 0,
            pipeline: "xnav".into(),
            set: Vec::new(),
            json: false,
        },
    )?;
    let pipeline_path = project.path_of(Catalog::Pipelines, "xnav", Path::new(""));
    let parsed: Pipeline = project.read(&pipeline_path)?.parse_validated()?;
    let laser = parsed.unified.laser;
    let mut rows = Vec::new();
    // The rough twin: the camera where the standing robot carries it.
    let mut sim = bench_env(&model, &parsed.simulation, BenchScene::Rough);
    // Settle (and fill the broad phase that ray casts query).
    for _ in 0..50 {
        sim.step();
    }
    let (position, _) = xnav_core::sim::sensors::camera_pose(sim.base_position(), sim.base_rotation(), &model.camera);
    rows.extend(sensor_rates(
        &sim.world,
        "rough",
        position,
        &model.camera,
        &laser,
        &xnav_core::sim::bench::harness_terrain_height,
        seconds,
    ));
    // A house: the camera at the same height above the floor, at a free start point.
    let (env, dir) = environment_file(project, house)?;
    let (mesh, floor) = xnav_core::world::house::house_mesh(&env, &dir)?;
    let mut world = xnav_core::sim::new_world(&parsed.simulation);
    xnav_core::sim::scene::add_trimesh(&mut world, &mesh)?;
    world.step();
    let (lo, hi) = mesh.bounds();
    let size = (((hi[0] - lo[0]) / 0.05).ceil() as usize, ((hi[1] - lo[1]) / 0.05).ceil() as usize);
    let occupancy =
        xnav_core::sim::scene::occupancy_of_world(&world, (lo[0], lo[1]), size, 0.05, floor, (0.1, 1.0)).inflated(0.3);
    let start = xnav_core::world::house::sample_pairs(
        &occupancy,
        1,
        xnav_core::config::common::Range { min: 5.0, max: f64::INFINITY },
        0,
    )
    .first()
    .map(|p| p.0)
    .unwrap_or((0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])));
    let at = glam::DVec3::new(start.0, start.1, floor + position.z);
    rows.extend(sensor_rates(&world, house, at, &model.camera, &laser, &|_, _| floor, seconds));
    if json {
        #[derive(serde::Serialize)]
        struct Report<'a> {
            rows: &'a [xnav_core::sim::bench::SensorBenchRow],
        }
        println!("{}", serde_json::to_string(&Report { rows: &rows }).expect("serializes"));
    } else {
        for r in &rows {
            println!(
                "{:<16} {:<14} {:>6} rays/frame: {:>10.0} rays per CPU-s ({:.0} frames per CPU-s)",
                r.scene, r.sensor, r.rays_per_frame, r.rays_per_cpu_s, r.frames_per_cpu_s
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn bench_env(
    project: &Project,
    experiment: &ExperimentArgs,
    count: usize,
    seconds: f64,
    groups: &[String],
    json: bool,
) -> Result<ExitCode, CliError> {
    use xnav_core::config::environment::EnvironmentFile;
    use xnav_core::sim::bench::process_cpu_seconds;
    use xnav_core::task::env::NavEnv;
    let resolved = resolve(project, &experiment.request())?;
    let EnvironmentFile::TrainingGrid(grid) = &resolved.environments[&resolved.settings.experts.grid] else {
        return Err(CliError::Usage("the experts' grid is not a TrainingGrid".into()));
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    #[derive(serde::Serialize)]
    struct Row {
        group: &'static str,
        envs: usize,
        physics_steps_per_cpu_s: f64,
        env_steps_per_cpu_s: f64,
        task_overhead: f64,
    }
    let known: Vec<&str> = resolved.settings.experts.groups.iter().map(|g| g.group.snake_name()).collect();
    if let Some(unknown) = groups.iter().find(|g| !known.contains(&g.as_str())) {
        return Err(CliError::Usage(format!(
            "--group {unknown}: the experiment's expert groups are {}",
            known.join(", ")
        )));
    }
    // Physics alone and the full step alternate in short rounds, so that a change in the
    // machine's speed during the run weighs on both alike.
    const ROUNDS: usize = 4;
    let seconds = seconds / ROUNDS as f64;
    let time = |envs: &mut Vec<NavEnv>, full: bool| -> (f64, f64) {
        let per = envs.len().div_ceil(threads).max(1);
        let cpu0 = process_cpu_seconds();
        let start = std::time::Instant::now();
        let steps: u64 = std::thread::scope(|scope| {
            let handles: Vec<_> = envs
                .chunks_mut(per)
                .map(|chunk| {
                    scope.spawn(move || {
                        xnav_core::numerics::flush_subnormals();
                        let mut steps = 0u64;
                        let mut observation = Vec::new();
                        while start.elapsed().as_secs_f64() < seconds {
                            for e in chunk.iter_mut() {
                                if full {
                                    let a = [0.0; 12];
                                    std::hint::black_box(e.step(&a[..xnav_core::task::layout::action_size(e.kind())]));
                                    e.expert_observation_into(&mut observation);
                                    std::hint::black_box(&observation);
                                } else {
                                    e.step_physics_only();
                                }
                                steps += 1;
                            }
                        }
                        steps
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().expect("bench thread")).sum()
        });
        let cpu = match (cpu0, process_cpu_seconds()) {
            (Some(a), Some(b)) if b > a => b - a,
            _ => start.elapsed().as_secs_f64() * threads as f64,
        };
        (steps as f64, cpu)
    };
    let mut rows = Vec::new();
    for spec in &resolved.settings.experts.groups {
        if !groups.is_empty() && !groups.iter().any(|g| g == spec.group.snake_name()) {
            continue;
        }
        let template = &resolved.robots[&spec.template];
        let mut envs: Vec<NavEnv> = (0..count)
            .map(|i| {
                NavEnv::new(&resolved.settings, grid, spec.group, &spec.template, template, i, resolved.settings.seed)
            })
            .collect();
        let (mut physics_steps, mut physics_cpu, mut full_steps, mut full_cpu) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..ROUNDS {
            let (steps, cpu) = time(&mut envs, false);
            (physics_steps, physics_cpu) = (physics_steps + steps, physics_cpu + cpu);
            let (steps, cpu) = time(&mut envs, true);
            (full_steps, full_cpu) = (full_steps + steps, full_cpu + cpu);
        }
        let (physics, full) = (physics_steps / physics_cpu, full_steps / full_cpu);
        let row = Row {
            group: spec.group.snake_name(),
            envs: count,
            physics_steps_per_cpu_s: physics,
            env_steps_per_cpu_s: full,
            task_overhead: physics / full - 1.0,
        };
        if !json {
            println!(
                "{:<11} {} envs: {:>8.0} env steps per CPU-s with observations and rewards, {:>8.0} physics alone \
                    ({:+.0}% for the task layer)",
                row.group,
                row.envs,
                row.env_steps_per_cpu_s,
                row.physics_steps_per_cpu_s,
                100.0 * row.task_overhead
            );
        }
        rows.push(row);
    }
    if json {
        #[derive(serde::Serialize)]
        struct Report {
            rows: Vec<Row>,
        }
        println!("{}", serde_json::to_string(&Report { rows }).expect("serializes"));
    }
    Ok(ExitCode::SUCCESS)
}

#[allow(clippy::too_many_arguments)]
fn bench_learn(
    project: &Project,
    experiment: &ExperimentArgs,
    group: Group,
    envs: usize,
    iterations: usize,
    epochs: Option<usize>,
    threads: Option<usize>,
    json: bool,
) -> Result<ExitCode, CliError> {
    use xnav_learn::ppo::train::{Learner, Rollout, Trainer};
    let resolved = resolve(project, &experiment.request())?;
    let threads = threads.unwrap_or_else(all_cores);
    let profile = xnav_run::setup::profile_name(&resolved);
    let results = project.root.join("results");
    let mut setup = xnav_run::locomotion::with_locomotion(
        expert_setup(&resolved, group.into(), threads, "flex")?,
        &results,
        &profile,
        &resolved.experiment,
    )?;
    let ppo = setup.ppo();
    // Rollout: the simulator, observations and batched policy inference, at `envs` environments.
    setup.settings.experts.ppo = ppo.clone();
    setup.settings.experts.ppo.num_envs = envs;
    let mut trainer = Trainer::new(setup.clone());
    trainer.iterate();
    let (mut rollout_s, mut samples) = (0.0, 0.0);
    for _ in 0..iterations {
        let m = trainer.iterate();
        rollout_s += m.get("rollout_s").unwrap_or(0.0);
        samples += (ppo.steps_per_env * envs) as f64;
    }
    // Update: the configured batch (the paper's 24 576 by default) of synthetic data.
    let mut update_ppo = ppo.clone();
    update_ppo.learning_epochs = epochs.unwrap_or(ppo.learning_epochs);
    let (obs, act) = (setup.observation_size(), setup.action_size());
    let batch = Rollout::synthetic(ppo.steps_per_env, ppo.num_envs, obs, act, 7);
    let mut learner = Learner::new_seeded(obs, act, &update_ppo, &setup.device, 0);
    let mut rng = xnav_core::rng::Rng::new(1);
    let mut warm = update_ppo.clone();
    warm.learning_epochs = 1;
    learner.update(&batch, &warm, &mut rng);
    let started = std::time::Instant::now();
    learner.update(&batch, &update_ppo, &mut rng);
    let update_s = started.elapsed().as_secs_f64();
    let batch_size = ppo.batch_size();
    let report = serde_json::json!({
        "group": setup.group.snake_name(),
        "threads": threads,
        "observation_size": obs,
        "action_size": act,
        "actor_hidden": ppo.actor_hidden,
        "critic_hidden": ppo.critic_hidden,
        "rollout_envs": envs,
        "rollout_samples_per_s": samples / rollout_s.max(1e-9),
        "update_batch": batch_size,
        "update_minibatches": ppo.minibatches,
        "update_epochs": update_ppo.learning_epochs,
        "update_s": update_s,
        "update_samples_per_s": batch_size as f64 / update_s,
    });
    if json {
        println!("{report}");
    } else {
        println!(
            "{}: rollout {:.0} samples/s ({envs} envs, {threads} threads); update {:.0} samples/s (batch {batch_size}, \
                {} minibatches, {} epochs, {:.2} s, networks {:?} / {:?})",
            setup.group.snake_name(),
            samples / rollout_s.max(1e-9),
            batch_size as f64 / update_s,
            ppo.minibatches,
            update_ppo.learning_epochs,
            update_s,
            ppo.actor_hidden,
            ppo.critic_hidden
        );
        println!(
            "compare: python3 bench/ppo_update.py --observations {obs} --actions {act} --hidden {} --batch \
                {batch_size} --minibatches {} --epochs {} --threads {threads}",
            ppo.actor_hidden.iter().map(|h| h.to_string()).collect::<Vec<_>>().join(" "),
            ppo.minibatches,
            update_ppo.learning_epochs
        );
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
    let model = fresh::<M>(&plan.network, shape, &device, 1)?;
    let (lo, la) = (shape.observation_steps, shape.chunk_length);
    let data = |n: usize, w: usize| (0..n * w).map(|i| ((i % 97) as f32 * 0.01).sin()).collect::<Vec<f32>>();
    let input = |n: usize, w: usize| Tensor::<3>::from_data(TensorData::new(data(n * lo, w), [n, lo, w]), &device);
    let mut rng = xnav_core::rng::Rng::new(0);
    let mut evaluations_per_chunk = 0;
    let mut forward = |n: usize| {
        let (out, evaluations) = model.predict(
            input(n, shape.laser),
            input(n, shape.history),
            input(n, shape.proprioception + shape.goal),
            &mut rng,
        );
        evaluations_per_chunk = evaluations;
        out.into_data().try_to_vec::<f32>().expect("f32").len()
    };
    let one_core = xnav_core::numerics::thread_pool(1)?;
    let latency_s = one_core.install(|| {
        time_it(seconds, &mut || {
            forward(1);
        })
    });
    let batched_s = time_it(seconds, &mut || {
        forward(batch);
    });
    let ad = device.clone().autodiff();
    let mut train_model = Some(fresh::<M>(&plan.network, shape, &ad, 1)?.with_stand_in_teacher(shape, &ad));
    let mut optim = xnav_learn::student::fit::optimizer(weight_decay);
    let mut rng = xnav_core::rng::Rng::new(0);
    let b = training_batch;
    let chunk = xnav_learn::student::batch::ChunkBatch {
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
    Ok(NetworkTimings {
        latency_s,
        batched_s,
        train_step_s,
        evaluations_per_chunk,
        parameters: model.policy_parameters(),
    })
}

/// Seconds per observation encoded and per chunk decoded by Nav-ACT's streaming engine
/// (`xnav_learn::student::streaming`) at batch 1, on the network `time_network` builds.
fn time_streaming(plan: &StudentPlan, shape: &NavActShape, seconds: f64) -> Result<(f64, f64), CliError> {
    use xnav_learn::student::streaming::NavActStream;
    let model = fresh::<NavAct>(&plan.network, shape, &burn::prelude::Device::flex(), 1)?;
    let mut stream = NavActStream::new(&model, shape)?;
    let input = |w: usize, t: usize| (0..w).map(|i| ((i + 97 * t) as f32 * 0.01).sin()).collect::<Vec<f32>>();
    let steps: Vec<[Vec<f32>; 3]> = (0..16)
        .map(|t| [input(shape.laser, t), input(shape.history, t), input(shape.proprioception + shape.goal, t)])
        .collect();
    let mut t = 0;
    let observe_s = time_it(seconds / 2.0, &mut || {
        t += 1;
        let [laser, history, proprioception_goal] = &steps[t % steps.len()];
        stream.observe(laser, history, proprioception_goal);
    });
    let predict_s = time_it(seconds / 2.0, &mut || {
        std::hint::black_box(stream.predict());
    });
    Ok((observe_s, predict_s))
}

/// Per method and robot kind: latency of one action at batch 1 on one core, batched actions/s,
/// network evaluations per action and training samples/s.
fn bench_policy(project: &Project, args: &BenchPolicyArgs) -> Result<ExitCode, CliError> {
    let experiment = xnav_run::ExperimentRequest {
        experiment: args.experiment.clone(),
        profile: args.profile.clone(),
        set: Vec::new(),
    };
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
            NetworkSpec::NavAct => time_network::<NavAct>(
                &plan,
                &shape,
                training.batch_size,
                training.weight_decay,
                args.batch,
                args.seconds,
            )?,
            NetworkSpec::Bc { .. } => time_network::<BcNet>(
                &plan,
                &shape,
                training.batch_size,
                training.weight_decay,
                args.batch,
                args.seconds,
            )?,
            NetworkSpec::Diffusion(_) => time_network::<DpNet>(
                &plan,
                &shape,
                training.batch_size,
                training.weight_decay,
                args.batch,
                args.seconds,
            )?,
            NetworkSpec::Consistency(_) => time_network::<CpNet>(
                &plan,
                &shape,
                training.batch_size,
                training.weight_decay,
                args.batch,
                args.seconds,
            )?,
        };
        let streaming = match &plan.network {
            NetworkSpec::NavAct => Some(time_streaming(&plan, &shape, args.seconds)?),
            _ => None,
        };
        for (kind, strategy) in [("wheeled", plan.inference.wheeled), ("quadruped", plan.inference.quadruped)] {
            // Chunks predicted per action, counted by the executor itself over 60 steps.
            let mut executor = xnav_learn::student::chunks::ChunkExecutor::new(
                strategy,
                plan.chunk_length,
                plan.inference.temporal_ensemble_k,
                plan.inference.executed_steps,
            );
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
                // Every step encodes its observation; a chunk is decoded when the strategy needs one.
                "streaming_latency_ms_batch1": streaming.map(|(observe_s, predict_s)| 1e3 * (observe_s + predict_s * chunks_per_action)),
                "actions_per_s_batched": args.batch as f64 / timings.batched_s / chunks_per_action,
                "batch": args.batch,
                "network_evals_per_action": evals_per_action,
                "train_samples_per_s": training.batch_size as f64 / timings.train_step_s,
                "parameters": timings.parameters,
            }));
        }
    }
    let report = serde_json::json!({
        "rows": rows,
        "threads_batched": all_cores(),
        "training_batch": training.batch_size,
        "model_width": settings.distillation.encoders.model_width(),
    });
    if args.json {
        println!("{report}");
    } else {
        for r in &rows {
            let streamed =
                r["streaming_latency_ms_batch1"].as_f64().map_or(String::new(), |ms| format!(" ({ms:.3} ms streamed)"));
            println!(
                "{:<10} {:<9} {:<16} {:>9} params  {:>8.3} ms/action at batch 1 (1 core){streamed}  {:>8.0} actions/s at batch \
                    {}  {:>5.2} network evals/action  {:>6.0} training samples/s",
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
            "compare Nav-ACT: python3 bench/policy_latency.py --laser-width {} --history-width {} \
                --proprioception-width {} --layers {} --heads {} --feedforward {} --batch {} --train-batch {}",
            e.laser, e.history, e.proprioception, d.layers, d.heads, d.feedforward, args.batch, training.batch_size
        );
    }
    Ok(ExitCode::SUCCESS)
}
