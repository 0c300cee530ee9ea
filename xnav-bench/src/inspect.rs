//! The commands that look without learning: `validate`, `list`, `config show`, `robot …`,
//! `env …`, `sensor render` and `task …`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use xnav_core::config::experiment::Pipeline;
use xnav_core::config::robot::RobotFile;
use xnav_core::config::{
    AnyConfig, Catalog, ConfigError, FileKind, OverrideRequest, Project, resolve_experiment, to_ron_string,
};
use xnav_core::fsutil::write_atomic;
use xnav_core::robot::{RobotModel, model_of, sample, sampled_model};
use xnav_core::sim::checks;
use xnav_run::setup::{load_robot, load_robot_model, resolve, simulation_of};

use crate::cli::{
    ExperimentArgs, FieldArgs, ListWhat, ObservationKind, RobotArgs, RobotCommand, ScriptedPolicy, TaskCommand,
    ValidateArgs,
};
use crate::error::CliError;

/// Prints `value` as one JSON object, or each line of `text`.
fn emit<T: serde::Serialize>(json: bool, value: &T, text: impl FnOnce() -> String) {
    if json {
        println!("{}", serde_json::to_string(value).expect("reports serialize"));
    } else {
        println!("{}", text());
    }
}

pub fn robot_model(project: &Project, args: &RobotArgs) -> Result<RobotModel, CliError> {
    if let Some(k) = args.sample {
        let (name, file, _) = load_robot(project, &args.robot)?;
        return sampled_model(&name, &file, args.seed, k).ok_or_else(|| {
            CliError::Usage(format!("{name} is not a template: --sample needs a QuadrupedTemplate or WheeledTemplate"))
        });
    }
    Ok(load_robot_model(project, &args.robot)?.1)
}

pub fn robot(project: &Project, command: &RobotCommand) -> Result<ExitCode, CliError> {
    match command {
        RobotCommand::Inspect(args) => {
            let model = robot_model(project, args)?;
            let summary = model.summary();
            emit(args.json, &summary, || {
                format!(
                    "{} ({}): {:.3} kg, {} links, {} actuated joints, base {:.3} × {:.3} × {:.3} m, base origin {:.3} \
                        m above ground when standing",
                    summary.name,
                    serde_json::to_value(summary.kind)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default(),
                    summary.total_mass_kg,
                    summary.links,
                    summary.actuated_joints,
                    summary.base_length_m,
                    summary.base_width_m,
                    summary.base_height_m,
                    summary.nominal_base_height_m
                )
            });
        }
        RobotCommand::Sample { template, count, seed, json } => {
            let (name, file, _) = load_robot(project, template)?;
            #[derive(serde::Serialize)]
            struct Samples<T> {
                template: String,
                seed: u64,
                samples: Vec<T>,
            }
            match &file {
                RobotFile::QuadrupedTemplate(t) => {
                    let samples: Vec<_> = (0..*count).map(|k| sample::sample_quadruped(&name, t, *seed, k).0).collect();
                    emit(*json, &Samples { template: name.clone(), seed: *seed, samples: samples.clone() }, || {
                        samples
                            .iter()
                            .map(|s| serde_json::to_string(s).unwrap_or_default())
                            .collect::<Vec<_>>()
                            .join("\n")
                    });
                }
                RobotFile::WheeledTemplate(t) => {
                    let samples: Vec<_> = (0..*count).map(|k| sample::sample_wheeled(&name, t, *seed, k).0).collect();
                    emit(*json, &Samples { template: name.clone(), seed: *seed, samples: samples.clone() }, || {
                        samples
                            .iter()
                            .map(|s| serde_json::to_string(s).unwrap_or_default())
                            .collect::<Vec<_>>()
                            .join("\n")
                    });
                }
                other => {
                    return Err(CliError::Usage(format!(
                        "{template} is a {} robot, not a template (QuadrupedTemplate or WheeledTemplate)",
                        other.variant_name()
                    )));
                }
            }
        }
        RobotCommand::Stand { robot, seconds } => {
            let model = robot_model(project, robot)?;
            if model.kind != xnav_core::config::robot::RobotKind::Quadruped {
                return Err(CliError::Usage(format!(
                    "{} is wheeled: `robot stand` is for quadrupeds; try `robot drive`",
                    model.name
                )));
            }
            let report = checks::stand(&model, &simulation_of(project, &robot.pipeline, &robot.set)?, *seconds);
            emit(robot.json, &report, || {
                format!(
                    "{}: trunk {:.3} m → {:.3} m (lowest {:.3} m) over {} s, max tilt {:.1}°, joint error {:.3} rad, \
                        joint speed {:.3} rad/s, {}",
                    report.robot,
                    report.start_height_m,
                    report.end_height_m,
                    report.min_height_m,
                    report.seconds,
                    report.max_tilt_rad.to_degrees(),
                    report.mean_joint_error_rad,
                    report.mean_joint_speed_radps,
                    match (&report.diverged, report.fell) {
                        (Some(why), _) => format!("DIVERGED: {why}"),
                        (None, true) => "FELL".into(),
                        (None, false) => "stood".into(),
                    }
                )
            });
        }
        RobotCommand::Walk { robot, policy, experiment, profile, set, count, threads, json } => {
            let request = xnav_run::ExperimentRequest {
                experiment: experiment.clone(),
                profile: profile.clone(),
                set: set.clone(),
            };
            let report = xnav_run::locomotion::walk(project, &request, robot, policy, *count, *threads)?;
            emit(*json, &report, || xnav_run::locomotion::walk_lines(&report).join("\n"));
        }
        RobotCommand::Drive { robot, linear, angular, seconds } => {
            let model = robot_model(project, robot)?;
            if model.kind != xnav_core::config::robot::RobotKind::Wheeled {
                return Err(CliError::Usage(format!(
                    "{} is a quadruped: `robot drive` is for wheeled robots",
                    model.name
                )));
            }
            let report = checks::drive(
                &model,
                &simulation_of(project, &robot.pipeline, &robot.set)?,
                *linear,
                *angular,
                *seconds,
            );
            emit(robot.json, &report, || {
                format!(
                    "{}: commanded {:.3} m/s, {:.3} rad/s; after 1 s measured {:.3} m/s, {:.3} rad/s (mean error \
                        {:.1}%, {:.1}%)",
                    report.robot,
                    report.command_linear_mps,
                    report.command_angular_radps,
                    report.mean_linear_mps,
                    report.mean_angular_radps,
                    100.0 * report.linear_error_ratio,
                    100.0 * report.angular_error_ratio
                )
            });
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The project a file belongs to: `--root`, else the nearest project above the file.
fn project_of(file: &Path, root: Option<&Path>) -> Option<Project> {
    match root {
        Some(r) => Some(Project::at(r)),
        None => Project::discover(file).ok(),
    }
}

pub fn validate(args: &ValidateArgs, root: Option<&Path>) -> Result<ExitCode, CliError> {
    let mut failed = 0usize;
    for path in &args.files {
        match validate_one(path, root) {
            Ok(summary) => println!("ok  {}  {summary}", path.display()),
            Err(e) => {
                failed += 1;
                for line in e.to_string().lines() {
                    eprintln!("error: {line}");
                }
            }
        }
    }
    let total = args.files.len();
    if failed == 0 {
        println!("{total} file(s) valid");
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("{failed} of {total} file(s) invalid");
        Ok(ExitCode::FAILURE)
    }
}

/// Checks one file on its own and, for files that refer to others, that the references resolve.
fn validate_one(path: &Path, root: Option<&Path>) -> Result<String, ConfigError> {
    let project = project_of(path, root);
    let display = xnav_core::config::load::display_path(path, project.as_ref().map(|p| p.root.as_path()));
    let file = xnav_core::config::SourceFile::read(path, display.clone())?;
    let kind = FileKind::detect(&file, path)?;
    let parsed = AnyConfig::parse(&file, kind)?;
    let mut summary = parsed.summary();
    if let Some(project) = &project {
        match &parsed {
            AnyConfig::Experiment(_) => {
                let resolved = resolve_experiment(project, path, &OverrideRequest::default())?;
                summary.push_str(", references resolved");
                let report =
                    xnav_run::feasibility::check_feasibility(project, path, &resolved).map_err(|e| match e {
                        xnav_run::RunError::Config(e) => e,
                        other => ConfigError::in_file(display.clone(), None, other.to_string()),
                    })?;
                xnav_run::feasibility::print_feasibility(&report);
                xnav_run::feasibility::print_trial_gains(project, path, &resolved).map_err(|e| match e {
                    xnav_run::RunError::Config(e) => e,
                    other => ConfigError::in_file(display.clone(), None, other.to_string()),
                })?;
                let short = report.iter().filter(|f| f.beyond_reach > 0).count();
                summary.push_str(&if short == 0 {
                    format!(", trials feasible for {} robot(s)", report.len())
                } else {
                    format!(
                        ", trials beyond the reach of {short} of {} robot(s), allowed by eval.allow_infeasible_trials",
                        report.len()
                    )
                });
            }
            AnyConfig::Robot(robot @ RobotFile::Urdf(_)) => {
                // A URDF-backed robot is only valid if its URDF builds.
                let name = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
                let dir = path.parent().unwrap_or(Path::new("."));
                let (_, warnings) = model_of(&name, robot, dir).map_err(|e| {
                    let field = xnav_core::config::locate::FieldPath::from_dotted("urdf");
                    ConfigError::single(file.origin_of(&field), Some(field), e.to_string())
                })?;
                for w in warnings {
                    eprintln!("warning: {}: {w}", file.display_path.display());
                }
                summary.push_str(", URDF builds");
            }
            AnyConfig::Method(_) => {
                let name = path.to_string_lossy().to_string();
                match xnav_core::config::resolve::resolve_method(project, &name, Path::new("")) {
                    Ok(_) => {}
                    Err(xnav_core::config::resolve::MethodProblem::Broken(e)) => return Err(e),
                    Err(xnav_core::config::resolve::MethodProblem::Unknown(message)) => {
                        return Err(ConfigError::in_file(file.display_path.clone(), None, message));
                    }
                }
            }
            AnyConfig::Profile(_) => {
                // A profile must apply to every experiment of the project.
                let profile = path.to_string_lossy().to_string();
                let experiments = project.list(Catalog::Experiments);
                for name in &experiments {
                    let experiment = project.folder(Catalog::Experiments).join(format!("{name}.ron"));
                    let request = OverrideRequest { profile: Some(profile.clone()), ..Default::default() };
                    resolve_experiment(project, &experiment, &request)?;
                }
                summary.push_str(&format!(", applies to {} experiment(s)", experiments.len()));
            }
            _ => {}
        }
    }
    Ok(summary)
}

pub fn list(project: &Project, what: ListWhat) -> Result<ExitCode, CliError> {
    let catalog = match what {
        ListWhat::Robots => Catalog::Robots,
        ListWhat::Environments => Catalog::Environments,
        ListWhat::Methods => Catalog::Methods,
        ListWhat::Experiments => Catalog::Experiments,
        ListWhat::Profiles => Catalog::Profiles,
        ListWhat::Pipelines => Catalog::Pipelines,
    };
    for name in project.list(catalog) {
        println!("{name}");
    }
    Ok(ExitCode::SUCCESS)
}

pub fn config_show(project: &Project, args: &ExperimentArgs) -> Result<ExitCode, CliError> {
    let resolved = resolve(project, &args.request())?;
    println!("{}", to_ron_string(&resolved));
    Ok(ExitCode::SUCCESS)
}

/// The stages of a run, in order, with how many jobs each has for this experiment.
/// The field an environment file and the field arguments name.
fn field_of(project: &Project, args: &FieldArgs) -> Result<xnav_core::world::field::Field, CliError> {
    use xnav_core::config::environment::EnvironmentFile;
    use xnav_core::world::field::{eval_environment, training_subfield};
    let path = if Path::new(&args.env).is_file() {
        PathBuf::from(&args.env)
    } else {
        project.path_of(Catalog::Environments, &args.env, Path::new(""))
    };
    let env: EnvironmentFile = project.read(&path)?.parse_validated()?;
    match env {
        EnvironmentFile::TrainingGrid(grid) => {
            if args.level >= grid.levels || args.column >= grid.columns {
                return Err(CliError::Usage(format!(
                    "the grid has levels 0..{} and columns 0..{}",
                    grid.levels - 1,
                    grid.columns - 1
                )));
            }
            Ok(training_subfield(&grid, args.level, args.column, args.seed, args.rough))
        }
        EnvironmentFile::EvalSuite(suite) => {
            let grid_path =
                project.path_of(Catalog::Environments, &suite.grid, path.parent().unwrap_or(Path::new(".")));
            let grid = match project.read(&grid_path)?.parse_validated::<EnvironmentFile>()? {
                EnvironmentFile::TrainingGrid(g) => g,
                other => {
                    return Err(CliError::Usage(format!(
                        "{} is a {}, not a TrainingGrid",
                        suite.grid,
                        other.variant_name()
                    )));
                }
            };
            if args.seed >= u64::from(suite.environments) {
                return Err(CliError::Usage(format!("the suite has environments 0..{}", suite.environments - 1)));
            }
            Ok(eval_environment(&suite, &grid, args.seed as u32, args.rough))
        }
        other => Err(CliError::Usage(format!(
            "{} is a {}: rendering draws TrainingGrid subfields and EvalSuite environments",
            args.env,
            other.variant_name()
        ))),
    }
}

pub fn environment_file(
    project: &Project,
    reference: &str,
) -> Result<(xnav_core::config::environment::EnvironmentFile, PathBuf), CliError> {
    let path = if Path::new(reference).is_file() {
        PathBuf::from(reference)
    } else {
        project.path_of(Catalog::Environments, reference, Path::new(""))
    };
    let env = project.read(&path)?.parse_validated()?;
    Ok((env, path.parent().unwrap_or(Path::new(".")).to_path_buf()))
}

pub fn env_house(project: &Project, house: &str, out: &Path) -> Result<ExitCode, CliError> {
    use xnav_core::config::environment::EnvironmentFile;
    let (env, _) = environment_file(project, house)?;
    let EnvironmentFile::ProceduralHouse(config) = &env else {
        return Err(CliError::Usage(format!("{house} is a {}, not a ProceduralHouse", env.variant_name())));
    };
    let generated = xnav_core::world::house::generate(config);
    let obj = generated.to_obj(&format!("generated by `xnav-bench env house {house}` from its RON file; do not edit"));
    write_atomic(out, obj.as_bytes()).map_err(|error| CliError::Io { path: out.to_path_buf(), error })?;
    println!(
        "{}: {} × {} m, {} rooms, {} walls and furniture boxes",
        out.display(),
        generated.size.0,
        generated.size.1,
        generated.rooms,
        generated.boxes.len()
    );
    Ok(ExitCode::SUCCESS)
}

/// A top view of a house: walls and furniture in the band the robot moves through, one
/// start/goal pair and its shortest path.
fn house_render(project: &Project, args: &FieldArgs, radius: f64, out: &Path) -> Result<ExitCode, CliError> {
    use xnav_core::render::{Canvas, GOAL, PATH, START, TopView};
    let (env, dir) = environment_file(project, &args.env)?;
    let (mesh, floor) = xnav_core::world::house::house_mesh(&env, &dir)?;
    let (lo, hi) = mesh.bounds();
    let settings = simulation_of(project, "xnav", &[])?;
    let mut world = xnav_core::sim::new_world(&settings);
    xnav_core::sim::scene::add_trimesh(&mut world, &mesh)?;
    world.step();
    let cell = 0.05;
    let size = (((hi[0] - lo[0]) / cell).ceil() as usize, ((hi[1] - lo[1]) / cell).ceil() as usize);
    let raw = xnav_core::sim::scene::occupancy_of_world(&world, (lo[0], lo[1]), size, cell, floor, (0.1, 1.0));
    let occupancy = raw.inflated(radius);
    let pairs = xnav_core::world::house::sample_pairs(
        &occupancy,
        1,
        xnav_core::config::common::Range { min: 5.0, max: f64::INFINITY },
        args.seed,
    );
    let ppm = 25.0;
    let (w, h) = ((size.0 as f64 * cell * ppm) as usize, (size.1 as f64 * cell * ppm) as usize);
    let mut canvas = Canvas::new(w, h, [245, 245, 250]);
    let view = TopView { scale: ppm, size: (hi[0] - lo[0], hi[1] - lo[1]) };
    let centre = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    let px = |x: f64, y: f64| view.pixel(x - centre.0, y - centre.1);
    for j in 0..size.1 {
        for i in 0..size.0 {
            let colour = if raw.is_blocked((i, j)) {
                [60, 50, 45]
            } else if occupancy.is_blocked((i, j)) {
                [215, 205, 195]
            } else {
                continue;
            };
            let (x, y) = raw.centre((i, j));
            let (a, b) = px(x - 0.5 * cell, y + 0.5 * cell);
            let (c, d) = px(x + 0.5 * cell, y - 0.5 * cell);
            canvas.fill_rect(a as i64, b as i64, c as i64, d as i64, colour);
        }
    }
    match pairs.first() {
        Some((start, goal, length)) => {
            if let xnav_core::world::paths::PathResult::Found { waypoints, .. } =
                xnav_core::world::paths::shortest_path(&occupancy, *start, *goal)
            {
                for pair in waypoints.windows(2) {
                    canvas.line(px(pair[0].0, pair[0].1), px(pair[1].0, pair[1].1), 3.0, PATH);
                }
            }
            let (sx, sy) = px(start.0, start.1);
            canvas.disc(sx, sy, 6.0, START);
            let (gx, gy) = px(goal.0, goal.1);
            canvas.disc(gx, gy, 6.0, GOAL);
            canvas.save_png(out).map_err(|error| CliError::Io { path: out.to_path_buf(), error })?;
            println!(
                "{}: {:.1} × {:.1} m, shortest path {length:.2} m for a {radius} m footprint",
                out.display(),
                hi[0] - lo[0],
                hi[1] - lo[1]
            );
        }
        None => {
            canvas.save_png(out).map_err(|error| CliError::Io { path: out.to_path_buf(), error })?;
            println!("{}: no start/goal pair 5 m apart found", out.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn env_render(project: &Project, args: &FieldArgs, radius: f64, out: &Path) -> Result<ExitCode, CliError> {
    use xnav_core::world::paths::{Occupancy, PathResult, shortest_path};
    if environment_file(project, &args.env)?.0.is_house() {
        return house_render(project, args, radius, out);
    }
    let field = field_of(project, args)?;
    let occupancy = Occupancy::of_field(&field, radius, 0.05);
    let path = shortest_path(&occupancy, field.start, field.goal);
    let waypoints = match &path {
        PathResult::Found { waypoints, .. } => Some(waypoints.as_slice()),
        PathResult::Unreachable { .. } => None,
    };
    use xnav_core::plot::{Mark, with_key};
    use xnav_core::render::{GOAL, PATH, START};
    let canvas = with_key(
        &xnav_core::render::render_field(&field, 60.0, waypoints),
        60.0,
        &[
            ("start", START, Mark::Disc),
            ("goal", GOAL, Mark::Disc),
            ("shortest path", PATH, Mark::Line),
            ("obstacle", [180, 110, 55], Mark::Square),
        ],
    );
    canvas.save_png(out).map_err(|error| CliError::Io { path: out.to_path_buf(), error })?;
    match path {
        PathResult::Found { length, .. } => {
            println!(
                "{}: level {}, {} ({} obstacles), shortest path {length:.2} m for a {radius} m footprint",
                out.display(),
                field.level,
                field.generator,
                field.obstacles.len()
            )
        }
        PathResult::Unreachable { reason } => {
            println!("{}: level {}, {}: goal unreachable ({reason})", out.display(), field.level, field.generator)
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn sensor_render(
    project: &Project,
    robot: &str,
    args: &FieldArgs,
    pipeline: &str,
    out: &Path,
) -> Result<ExitCode, CliError> {
    use glam::{DQuat, DVec3};
    use xnav_core::render::{Canvas, GOAL, PATH, START, mix};
    use xnav_core::sim::sensors::{camera_pose, depth_image, depth_to_laser};
    let field = field_of(project, args)?;
    let model = robot_model(
        project,
        &RobotArgs {
            robot: robot.into(),
            sample: None,
            seed: 0,
            pipeline: pipeline.into(),
            set: Vec::new(),
            json: false,
        },
    )?;
    let pipeline_path = project.path_of(Catalog::Pipelines, pipeline, Path::new(""));
    let parsed: Pipeline = project.read(&pipeline_path)?.parse_validated()?;
    let mut world = xnav_core::sim::new_world(&parsed.simulation);
    xnav_core::sim::scene::add_field(&mut world, &field);
    world.step();
    let heading = (field.goal.1 - field.start.1).atan2(field.goal.0 - field.start.0);
    let base = DVec3::new(
        field.start.0,
        field.start.1,
        field.terrain.height(field.start.0, field.start.1) + model.nominal_base_height(),
    );
    let (position, rotation) = camera_pose(base, DQuat::from_rotation_z(heading), &model.camera);
    let image = depth_image(&world, position, rotation, &model.camera);
    let laser = parsed.unified.laser;
    let rays = depth_to_laser(&image, position, heading, &model.camera, &laser, laser.obstacle_min_height, &|x, y| {
        field.terrain.height(x, y)
    });

    // Left: the depth image, near light and far dark, 4 pixels per pixel. Right: the laser
    // scan from above, the robot at the bottom centre, 40 pixels per metre.
    let zoom = 4;
    let (dw, dh) = (image.width * zoom, image.height * zoom);
    let scan_px = 40.0;
    let (sw, sh) = ((2.0 * laser.max_range * scan_px) as usize, (laser.max_range * scan_px) as usize + 20);
    let mut canvas = Canvas::new(dw + 20 + sw, dh.max(sh), [255, 255, 255]);
    for v in 0..image.height {
        for u in 0..image.width {
            let d = f64::from(image.depth[v * image.width + u]);
            let shade = mix([250, 250, 250], [20, 20, 60], d / model.camera.far);
            canvas.fill_rect(
                (u * zoom) as i64,
                (v * zoom) as i64,
                ((u + 1) * zoom - 1) as i64,
                ((v + 1) * zoom - 1) as i64,
                shade,
            );
        }
    }
    let origin = ((dw + 20) as f64 + 0.5 * sw as f64, sh as f64 - 10.0);
    for (k, r) in rays.iter().enumerate() {
        let phi = -0.5 * laser.fov + laser.fov * k as f64 / (laser.rays - 1) as f64;
        let end = (origin.0 - f64::from(*r) * phi.sin() * scan_px, origin.1 - f64::from(*r) * phi.cos() * scan_px);
        let hit = f64::from(*r) < laser.max_range;
        canvas.line(origin, end, 1.0, if hit { PATH } else { [200, 210, 230] });
        if hit {
            canvas.disc(end.0, end.1, 2.0, GOAL);
        }
    }
    canvas.disc(origin.0, origin.1, 5.0, START);
    canvas.save_png(out).map_err(|error| CliError::Io { path: out.to_path_buf(), error })?;
    let seen = rays.iter().filter(|r| f64::from(**r) < laser.max_range).count();
    println!(
        "{}: {} at the start of {} (level {}), {seen} of {} laser rays hit an obstacle",
        out.display(),
        model.name,
        field.generator,
        field.level,
        laser.rays
    );
    Ok(ExitCode::SUCCESS)
}

pub fn task(project: &Project, command: &TaskCommand) -> Result<ExitCode, CliError> {
    use xnav_core::config::environment::EnvironmentFile;
    use xnav_core::task::env::{Ending, NavEnv, VecEnv};
    use xnav_core::task::rollout;
    let TaskCommand::Rollout { experiment, group, policy, episodes, level, envs, threads, observation, json } = command;
    let resolved = resolve(project, &experiment.request())?;
    let group: xnav_core::config::robot::RobotGroup = (*group).into();
    let spec = resolved
        .settings
        .experts
        .groups
        .iter()
        .find(|g| g.group == group)
        .ok_or_else(|| CliError::Usage(format!("the experiment trains no {} expert", group.snake_name())))?;
    let template = &resolved.robots[&spec.template];
    let EnvironmentFile::TrainingGrid(grid) = &resolved.environments[&resolved.settings.experts.grid] else {
        return Err(CliError::Usage("the experts' grid is not a TrainingGrid".into()));
    };
    let count = envs.unwrap_or((*episodes).clamp(1, 8));
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let list: Vec<NavEnv> = (0..count)
        .map(|i| NavEnv::new(&resolved.settings, grid, group, &spec.template, template, i, resolved.settings.seed))
        .collect();
    let names: Vec<&str> = list[0].term_names();
    let mut vec = VecEnv::new(list, threads);
    let scripted = match policy {
        ScriptedPolicy::GoalSeeking => rollout::ScriptedPolicy::GoalSeeking,
        ScriptedPolicy::Zero => rollout::ScriptedPolicy::Zero,
        ScriptedPolicy::Random => rollout::ScriptedPolicy::Random,
    };
    let kind = match observation {
        ObservationKind::Expert => rollout::ObservationKind::Expert,
        ObservationKind::Unified => rollout::ObservationKind::Unified,
    };
    // A group on learned locomotion walks the controller's commands with its locomotion policy.
    let locomotion = match spec.learned_locomotion {
        Some(_) => Some(xnav_run::locomotion::load_locomotion_policy(
            &project.root.join("results"),
            &xnav_run::setup::profile_name(&resolved),
            &resolved.experiment,
            group,
            &xnav_learn::device::device("flex")?,
            &format!("the {} controller", group.snake_name()),
        )?),
        None => None,
    };
    let mut walk =
        |venv: &VecEnv, commands: Vec<Vec<f64>>| xnav_learn::ppo::walking::walked(venv, commands, locomotion.as_ref());
    let (done, observation_size) =
        rollout::scripted_episodes(&mut vec, scripted, kind, *episodes, *level, resolved.settings.seed, &mut walk);
    let n = done.len() as f64;
    #[derive(serde::Serialize)]
    struct EpisodeOut<'a> {
        env: usize,
        level: u32,
        ending: &'a str,
        success: bool,
        final_goal_distance_m: f64,
        steps: usize,
        episode_return: f64,
        progress_speed_mps: f64,
        speed_to_goal_mps: f64,
        collision_steps: usize,
    }
    #[derive(serde::Serialize)]
    struct Report<'a> {
        group: &'a str,
        policy: String,
        observation: String,
        observation_size: usize,
        episodes: usize,
        success_rate: f64,
        fall_rate: f64,
        mean_return: f64,
        mean_progress_speed_mps: f64,
        mean_speed_to_goal_mps: f64,
        term_sums: std::collections::BTreeMap<&'a str, f64>,
        per_episode: Vec<EpisodeOut<'a>>,
    }
    let mut term_sums = std::collections::BTreeMap::new();
    for (k, name) in names.iter().enumerate() {
        term_sums.insert(*name, done.iter().map(|r| r.term_sums[k]).sum::<f64>() / n);
    }
    let report = Report {
        group: group.snake_name(),
        policy: format!("{policy:?}").to_lowercase(),
        observation: format!("{observation:?}").to_lowercase(),
        observation_size,
        episodes: done.len(),
        success_rate: done.iter().filter(|r| r.success).count() as f64 / n,
        fall_rate: done.iter().filter(|r| r.ending == Ending::Fell).count() as f64 / n,
        mean_return: done.iter().map(|r| r.total_return).sum::<f64>() / n,
        mean_progress_speed_mps: done.iter().map(|r| r.progress_speed).sum::<f64>() / n,
        mean_speed_to_goal_mps: done.iter().map(|r| r.speed_to_goal).sum::<f64>() / n,
        term_sums,
        per_episode: done
            .iter()
            .map(|r| EpisodeOut {
                env: r.env,
                level: r.level,
                ending: r.ending.name(),
                success: r.success,
                final_goal_distance_m: r.final_goal_distance,
                steps: r.steps,
                episode_return: r.total_return,
                progress_speed_mps: r.progress_speed,
                speed_to_goal_mps: r.speed_to_goal,
                collision_steps: r.collisions,
            })
            .collect(),
    };
    emit(*json, &report, || {
        let mut lines = vec![format!(
            "{} / {} ({} observation, {} values): {} episodes, success {:.0}%, falls {:.0}%, mean return {:.2}, \
                progress {:.2} m/s ({:.2} m/s until the goal)",
            report.group,
            report.policy,
            report.observation,
            report.observation_size,
            report.episodes,
            100.0 * report.success_rate,
            100.0 * report.fall_rate,
            report.mean_return,
            report.mean_progress_speed_mps,
            report.mean_speed_to_goal_mps
        )];
        for (name, sum) in &report.term_sums {
            lines.push(format!("  reward/{name:<20} {sum:>10.3} per episode"));
        }
        lines.join("\n")
    });
    Ok(ExitCode::SUCCESS)
}
