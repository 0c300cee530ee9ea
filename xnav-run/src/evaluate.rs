//! One cell of a table: a method (or a reference row) driven on one robot over the suite's
//! trials, its records written and its first trials drawn.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use xnav_core::config::experiment::{PathTracker, TrialGains, TrialStance};
use xnav_core::config::method::Method;
use xnav_core::config::robot::{QuadrupedTemplate, RobotFile};
use xnav_core::config::{Catalog, Project, ResolvedExperiment};
use xnav_core::model_error::ModelError;
use xnav_core::robot::model::{Actuation, RobotModel};
use xnav_core::task::env::terms::unified_layout;
use xnav_learn::ppo::checkpoint::ExpertPolicy;
use xnav_learn::student::navact::NavActShape;
use xnav_learn::student::policy::load_policy_with_inference;
use xnav_learn::trials::{
    ExpertDriver, HouseFloor, HouseWorld, PlannerDriver, StudentDriver, TrialPath, TrialPlan, TrialWorlds,
    WalkingPlannerDriver, footprint_radius, group_of_model, house_floor, house_world, run_trials,
};

use crate::error::RunError;
use crate::locomotion::load_locomotion_policy;
use crate::plan::{Suite, file_stem, robot_dir, suite_of};
use crate::progress::Progress;
use crate::request::ExperimentRequest;

/// Trials per (method, robot) whose paths are drawn in the run's pictures.
const PICTURED_TRIALS: usize = 4;

/// Everything a job needs to run.
pub(crate) struct Context<'a> {
    pub project: &'a Project,
    pub resolved: &'a ResolvedExperiment,
    pub experiment: &'a ExperimentRequest,
    /// The experiment file's folder: robots named by path are relative to it.
    pub experiment_dir: PathBuf,
    pub results: PathBuf,
    pub profile: String,
    pub run_dir: PathBuf,
    pub threads: usize,
    /// Training jobs draw from the burn device's random stream: one at a time keeps them
    /// deterministic whatever `--jobs` says.
    pub training: Mutex<()>,
}

pub(crate) fn evaluate(ctx: &Context, method: &str, robot: &str) -> Result<(), RunError> {
    let resolved = ctx.resolved;
    let settings = &resolved.settings;
    let (suite, grid, _) = suite_of(resolved)?;
    let robot_file = &resolved.robots[robot];
    let (model, houses) = trial_robot(ctx.project, &ctx.experiment_dir, resolved, &suite, robot)?;
    let worlds = match &suite {
        Suite::Fields(s) => TrialWorlds::Fields(s),
        Suite::Houses(_) => TrialWorlds::Houses(&houses),
    };
    let plan = TrialPlan {
        experiment: &resolved.experiment,
        method,
        robot,
        robot_file,
        model: &model,
        settings,
        grid: &grid,
        worlds,
        threads: ctx.threads,
    };
    let trials = settings.eval.trials_per_robot as usize;
    let indices: Vec<u32> = (0..settings.eval.trials_per_robot).collect();
    let mut bar = Progress::new(format!("evaluate {method} on {robot}"), trials);
    let device = xnav_learn::device::device("flex")?;
    let (records, paths) = match &resolved.methods[method] {
        Method::Planner(planner) => {
            let group = group_of_model(&model);
            match (&planner.learned_locomotion, planner.path_tracker) {
                (Some(walking), Some(PathTracker::RegulatedPurePursuit(tracker)))
                    if walking.groups.contains(&group) =>
                {
                    let locomotion = load_locomotion_policy(
                        &ctx.results,
                        &ctx.profile,
                        &resolved.experiment,
                        group,
                        &device,
                        &format!("the Planner row on {robot}"),
                    )?;
                    // The policy walks on the physics it learned on.
                    let mut walking_settings = settings.clone();
                    if let Some(simulation) = settings.locomotion.as_ref().and_then(|l| l.simulation) {
                        walking_settings.simulation = simulation;
                    }
                    let plan = TrialPlan { settings: &walking_settings, ..plan };
                    let mut driver = WalkingPlannerDriver::new(tracker, walking.limits(), &locomotion);
                    run_trials(&plan, &mut driver, &indices, PICTURED_TRIALS, |done| bar.update(done, ""))
                }
                _ => run_trials(&plan, &mut PlannerDriver(planner.path_tracker), &indices, PICTURED_TRIALS, |done| {
                    bar.update(done, "")
                }),
            }
        }
        Method::Expert(_) => {
            let group = group_of_model(&model);
            let dir = crate::students::expert_policy_dir(&ctx.results, &ctx.profile, group.snake_name());
            let expert = ExpertPolicy::load(&dir, &device).map_err(|e| {
                RunError::Usage(format!("the Expert row on {robot} needs the {} expert: {e}", group.snake_name()))
            })?;
            let locomotion = match expert.meta.on_learned_locomotion {
                true => Some(load_locomotion_policy(
                    &ctx.results,
                    &ctx.profile,
                    &resolved.experiment,
                    group,
                    &device,
                    &format!("the Expert row on {robot}"),
                )?),
                false => None,
            };
            run_trials(&plan, &mut ExpertDriver::new(&expert, locomotion.as_ref()), &indices, PICTURED_TRIALS, |done| {
                bar.update(done, "")
            })
        }
        _ => {
            let layout = unified_layout(&settings.unified);
            let trained = resolved.shared_policies.get(method).map_or(method, String::as_str);
            let policy_dir = crate::students::serving_policy_dir(
                &ctx.results,
                &settings.distillation.students_folder(&ctx.profile),
                &settings.distillation,
                trained,
            );
            let file = xnav_learn::student::policy::read_student_file(&policy_dir, None)?;
            let expected = NavActShape::new(
                &layout,
                &settings.distillation,
                file.shape.observation_steps,
                file.shape.chunk_length,
            );
            let inference = resolved
                .shared_policies
                .contains_key(method)
                .then(|| resolved.methods[method].inference().copied())
                .flatten();
            let mut policy =
                load_policy_with_inference(method, &policy_dir, &layout, Some(&expected), inference, &device)?;
            run_trials(&plan, &mut StudentDriver(policy.as_mut()), &indices, PICTURED_TRIALS, |done| {
                bar.update(done, "")
            })
        }
    }?;
    let dir = ctx.run_dir.join("trials").join(file_stem(method));
    std::fs::create_dir_all(&dir).map_err(|error| RunError::Io { path: dir.clone(), error })?;
    xnav_data::trials::write(&dir.join(format!("{}.parquet", file_stem(robot))), &records)?;
    let (first, failures): (Vec<TrialPath>, Vec<TrialPath>) =
        paths.into_iter().partition(|p| (p.trial as usize) < PICTURED_TRIALS);
    let pictures = ctx.run_dir.join("trajectories");
    draw_trajectories(&pictures.join(format!("{}_{}.png", file_stem(method), file_stem(robot))), &first)?;
    let failures_picture = pictures.join(format!("{}_{}_failures.png", file_stem(method), file_stem(robot)));
    if failures.is_empty() {
        // An earlier run's picture of failures this run does not have would pass for its own.
        return match std::fs::remove_file(&failures_picture) {
            Err(error) if error.kind() != std::io::ErrorKind::NotFound => {
                Err(RunError::Io { path: failures_picture, error })
            }
            _ => Ok(()),
        };
    }
    draw_trajectories(&failures_picture, &failures)
}

/// Robot `robot`'s model and, in a house suite, the houses with their start/goal pairs and the
/// robot's geodesic lengths.
pub(crate) fn trial_robot(
    project: &Project,
    experiment_dir: &Path,
    resolved: &ResolvedExperiment,
    suite: &Suite,
    robot: &str,
) -> Result<(RobotModel, Vec<HouseWorld>), RunError> {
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
                let (mesh, floor) = xnav_core::world::house::house_mesh(env, &dir)
                    .map_err(|source| ModelError::House { house: name.clone(), source })?;
                floors.insert(cache_key.clone(), house_floor(name, &mesh, floor, &settings.simulation)?);
            }
            floors[&cache_key].clone()
        };
        let seed = xnav_core::rng::derive(h.seed, &["house-pairs", name, &draw_radius.to_bits().to_string()]);
        houses.push(
            house_world(&floor, draw_radius, robot_radius, h.pairs_per_house as usize, h.geodesic(), seed)
                .map_err(|e| RunError::Usage(format!("robot {robot}: {e}")))?,
        );
    }
    Ok((model, houses))
}

/// Robot `robot` as its trials simulate it: its file's model with the gains of
/// `eval.quadruped_gains` and the stance of `eval.quadruped_stance`, and those gains where they
/// replace the file's.
pub(crate) fn trial_model(
    project: &Project,
    experiment_dir: &Path,
    resolved: &ResolvedExperiment,
    robot: &str,
) -> Result<(RobotModel, Option<TrialPdGains>), RunError> {
    let robot_file = &resolved.robots[robot];
    let (mut model, _) = xnav_core::robot::model_of(robot, robot_file, &robot_dir(project, experiment_dir, robot))
        .map_err(|source| ModelError::Robot { robot: robot.to_string(), source })?;
    let gains = apply_trial_rules(resolved, robot, &mut model)?;
    Ok((model, gains))
}

/// Gives a fixed robot's `model` the trial gains (`eval.quadruped_gains`) and stance
/// (`eval.quadruped_stance`) of `resolved`, as every trial and `robot walk` simulate it.
pub(crate) fn apply_trial_rules(
    resolved: &ResolvedExperiment,
    robot: &str,
    model: &mut RobotModel,
) -> Result<Option<TrialPdGains>, RunError> {
    let gains = trial_gains(resolved, model);
    if let (Some(g), Actuation::Legs { kp, kd, .. }) = (&gains, &mut model.actuation) {
        (*kp, *kd) = (g.kp, g.kd);
    }
    if resolved.settings.eval.quadruped_stance == TrialStance::Template
        && let Some((_, template)) = group_template(resolved, model)
    {
        xnav_core::robot::stance::stand_as_template(model, template).map_err(|e| {
            RunError::Usage(format!(
                "robot {robot}: cannot stand as its group's samples stand (eval.quadruped_stance: Template): {e}"
            ))
        })?;
    }
    Ok(gains)
}

/// The quadruped template (name, file) of the expert group `model` belongs to, where the
/// experiment trains one.
fn group_template<'a>(
    resolved: &'a ResolvedExperiment,
    model: &RobotModel,
) -> Option<(&'a str, &'a QuadrupedTemplate)> {
    if !matches!(model.actuation, Actuation::Legs { .. }) {
        return None;
    }
    let group = group_of_model(model);
    resolved.settings.experts.groups.iter().find_map(|spec| match resolved.robots.get(&spec.template)? {
        RobotFile::QuadrupedTemplate(t) if t.group == group => Some((spec.template.as_str(), t)),
        _ => None,
    })
}

/// A quadruped's joint PD gains in a trial when `eval.quadruped_gains` is `Eq2`: eq. 2 (v = 1)
/// from the template of its group's expert. `None` for wheeled robots, for `RobotFile`, and where
/// the experiment trains no expert of the robot's group (the file's gains stand).
fn trial_gains(resolved: &ResolvedExperiment, model: &RobotModel) -> Option<TrialPdGains> {
    let Actuation::Legs { kp, kd, .. } = model.actuation else { return None };
    if resolved.settings.eval.quadruped_gains != TrialGains::Eq2 {
        return None;
    }
    let (name, t) = group_template(resolved, model)?;
    let (new_kp, new_kd) = xnav_core::robot::sample::eq2_gains(t, model.total_mass());
    Some(TrialPdGains { kp: new_kp, kd: new_kd, file_kp: kp, file_kd: kd, template: name.to_string() })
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
/// goal (red), and a house's walls and furniture (dark), over a legend and a scale bar.
fn draw_trajectories(path: &Path, paths: &[TrialPath]) -> Result<(), RunError> {
    use xnav_core::plot::{Mark, with_key};
    use xnav_core::render::{Canvas, GOAL, PATH, START, TopView, render_field};
    const WALL: [u8; 3] = [60, 50, 45];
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
                            canvas.fill_rect(
                                a.floor() as i64,
                                b.floor() as i64,
                                c.ceil() as i64,
                                d.ceil() as i64,
                                WALL,
                            );
                        }
                    }
                }
            }
            for pair in trial.path.windows(2) {
                canvas.line(view.pixel(pair[0].0, pair[0].1), view.pixel(pair[1].0, pair[1].1), 3.0, PATH);
            }
            xnav_core::plot::caption(
                &mut canvas,
                &format!("trial {}: {}", trial.trial, if trial.failure == "none" { "success" } else { trial.failure }),
            );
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
    let mut key = vec![
        ("start", START, Mark::Disc),
        ("goal", GOAL, Mark::Disc),
        ("path", PATH, Mark::Line),
        ("obstacle", [180, 110, 55], Mark::Square),
    ];
    if paths.iter().any(|p| p.walls.is_some()) {
        key.push(("wall", WALL, Mark::Square));
    }
    let mosaic = with_key(&mosaic, ppm, &key);
    let dir = path.parent().expect("a file in a folder");
    std::fs::create_dir_all(dir).map_err(|error| RunError::Io { path: dir.to_path_buf(), error })?;
    let tmp = path.with_extension("png.tmp");
    mosaic.save_png(&tmp).map_err(|error| RunError::Io { path: tmp.clone(), error })?;
    std::fs::rename(&tmp, path).map_err(|error| RunError::Io { path: path.to_path_buf(), error })
}
