//! The evaluation protocol of Section VI.A: trials of one method on one robot unseen in training.
//!
//! Trial `i` takes environment `i mod N` of the suite and draws its start and goal on the field's
//! boundary from a seed of (experiment, robot, i), so every method faces exactly the same trials;
//! the pair is redrawn until the robot's footprint can connect them, and the geodesic shortest
//! path ℓ is recorded for SPL. Quadrupeds walk on the suite's rough terrain, wheeled robots on
//! flat ground. A trial lasts `max_steps` control steps or until a fall, and succeeds when it ends
//! within `success_radius` of the goal.
//!
//! In a house suite (Table IV) trial `i` takes house `i mod H` and its start/goal pair
//! `(i / H) mod P`, the pairs drawn once per house and robot footprint from the suite's seed in
//! the house's free space, at least `min_geodesic_distance` apart along the path.
//!
//! Trials run in fixed batches of [`TRIAL_BATCH`] (never a thread-count-dependent size): one
//! batched network evaluation serves the batch, a sampling policy's noise is seeded per batch, and
//! so the records do not depend on the number of threads.

use std::time::Instant;

use xnav_core::config::common::Range;
use xnav_core::config::environment::{EvalSuite, TrainingGrid};
use xnav_core::config::experiment::Settings;
use xnav_core::config::robot::{RobotFile, RobotGroup, RobotKind};
use xnav_core::metrics::TrialRecord;
use xnav_core::rng::{Rng, derive};
use xnav_core::robot::model::{Actuation, RobotModel};
use xnav_core::task::env::{NavEnv, TrialSetup, VecEnv};
use xnav_core::task::layout::robot_action;
use xnav_core::world::field::{Field, eval_environment};
use xnav_core::world::mesh::TriMesh;
use xnav_core::world::pairs::{connect_start_goal, draw_pair_by_geodesic};
use xnav_core::world::paths::Occupancy;

use super::policy::Policy;
use crate::ppo::checkpoint::ExpertPolicy;

use crate::error::LearnError;

/// Trials evaluated side by side.
pub const TRIAL_BATCH: usize = 32;

/// Where trials take place.
pub enum TrialWorlds<'a> {
    /// The obstacle fields of an evaluation suite (Tables III and V).
    Fields(&'a EvalSuite),
    /// Houses, each with its start/goal pairs (Table IV).
    Houses(&'a [HouseWorld]),
}

/// One house ready for trials: its mesh and an empty flat field of its footprint, both centred
/// on the origin with the floor at z = 0, and start/goal pairs in its free space with their
/// geodesic lengths.
#[derive(Debug, Clone)]
pub struct HouseWorld {
    /// The house's name.
    pub name: String,
    /// Its mesh, centred.
    pub mesh: std::sync::Arc<TriMesh>,
    /// The walls and furniture in the robot's band, for pictures.
    pub walls: std::sync::Arc<Occupancy>,
    /// An empty flat field of its footprint (the seed of the trial).
    pub field: Field,
    /// Start/goal pairs with their geodesic lengths for the robot.
    pub pairs: Vec<xnav_core::world::house::Pair>,
}

/// A house's geometry, independent of the robot: its mesh and an empty flat field of its
/// footprint, both centred on the origin with the floor at z = 0, and the occupancy of the band
/// a robot moves through (0.1–1.0 m above the floor) at 0.1 m cells.
#[derive(Debug, Clone)]
pub struct HouseFloor {
    /// The house's name.
    pub name: String,
    /// Its mesh, centred.
    pub mesh: std::sync::Arc<TriMesh>,
    /// An empty flat field of its footprint.
    pub field: Field,
    /// The walls and furniture in the robot's band.
    pub occupancy: Occupancy,
}

/// The floor of house `name` from its mesh and floor height (`world::house::house_mesh`).
pub fn house_floor(name: &str, mesh: &TriMesh, floor: f64, simulation: &xnav_core::config::experiment::Simulation) -> Result<HouseFloor, LearnError> {
    use xnav_core::config::common::Extent2;
    use xnav_core::world::field::Terrain;
    let (lo, hi) = mesh.bounds();
    let centre = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    let centred = TriMesh { vertices: mesh.vertices.iter().map(|v| [v[0] - centre.0, v[1] - centre.1, v[2] - floor]).collect(), triangles: mesh.triangles.clone() };
    let size = Extent2 { x: hi[0] - lo[0], y: hi[1] - lo[1] };
    let mut world = xnav_core::sim::new_world(simulation);
    xnav_core::sim::scene::add_trimesh(&mut world, &centred).map_err(|e| LearnError::Trials(format!("house {name}: {e}")))?;
    world.step();
    let cell = 0.1;
    let cells = ((size.x / cell).ceil() as usize, (size.y / cell).ceil() as usize);
    let occupancy = xnav_core::sim::scene::occupancy_of_world(&world, (-0.5 * size.x, -0.5 * size.y), cells, cell, 0.0, (0.1, 1.0));
    let field = Field { size, level: 0, generator: name.into(), terrain: Terrain::flat(size, 0.1), obstacles: Vec::new(), start: (0.0, 0.0), goal: (0.0, 0.0), seed: 0 };
    Ok(HouseFloor { name: name.into(), mesh: std::sync::Arc::new(centred), field, occupancy })
}

/// `floor` with `pairs` start/goal pairs whose shortest path for a footprint of `draw_radius`
/// has a length in `geodesic`, drawn from `seed`; each pair's length is then that of the path a
/// robot of footprint `robot_radius` takes.
pub fn house_world(floor: &HouseFloor, draw_radius: f64, robot_radius: f64, pairs: usize, geodesic: Range, seed: u64) -> Result<HouseWorld, LearnError> {
    let occupancy = floor.occupancy.inflated(draw_radius);
    let mut drawn = xnav_core::world::house::sample_pairs(&occupancy, pairs, geodesic, seed);
    if drawn.len() < pairs {
        return Err(LearnError::Trials(format!(
            "house {}: only {} of {pairs} start/goal pairs {}–{} m apart along the path for a {draw_radius:.2} m footprint",
            floor.name,
            drawn.len(),
            geodesic.min,
            geodesic.max
        )));
    }
    if robot_radius != draw_radius {
        let own = floor.occupancy.inflated(robot_radius);
        for (k, (a, b, length)) in drawn.iter_mut().enumerate() {
            *length = xnav_core::world::paths::shortest_path(&own, *a, *b).length().ok_or_else(|| {
                LearnError::Trials(format!(
                    "house {}: pair {k} drawn for a {draw_radius:.2} m footprint has no path for this robot's {robot_radius:.2} m \
                     footprint; raise the suite's pairs.footprint_radius to at least {robot_radius:.2}",
                    floor.name
                ))
            })?;
        }
    }
    Ok(HouseWorld { name: floor.name.clone(), mesh: floor.mesh.clone(), walls: std::sync::Arc::new(floor.occupancy.clone()), field: Field { seed, ..floor.field.clone() }, pairs: drawn })
}

/// What trials of one method on one robot need.
pub struct TrialPlan<'a> {
    /// The experiment's name (trial seeds derive from it).
    pub experiment: &'a str,
    /// The method's name.
    pub method: &'a str,
    /// The robot's name.
    pub robot: &'a str,
    /// The robot's file.
    pub robot_file: &'a RobotFile,
    /// Its model (with the trial's gains).
    pub model: &'a RobotModel,
    /// The experiment's settings.
    pub settings: &'a Settings,
    /// The grid the trial environments are made with.
    pub grid: &'a TrainingGrid,
    /// The suite's obstacle fields, or the houses.
    pub worlds: TrialWorlds<'a>,
    /// Threads the trials run on.
    pub threads: usize,
}

/// The robot group a concrete robot belongs to (RobotGroup's 30 kg line between the quadruped
/// groups); a student needs only its kind.
pub fn group_of_model(model: &RobotModel) -> RobotGroup {
    match model.actuation {
        Actuation::Legs { .. } if model.total_mass() > 30.0 => RobotGroup::LargeQuad,
        Actuation::Legs { .. } => RobotGroup::SmallQuad,
        Actuation::Drive { .. } => RobotGroup::Wheeled,
    }
}

/// The footprint radius the geodesic path is planned for: half the base's width, so ℓ is the
/// shortest a robot of that width could drive (a lower bound, which keeps SPL conservative).
pub fn footprint_radius(model: &RobotModel) -> f64 {
    model.footprint_half_width()
}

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

/// A trial's world: its field, its environment index, the geodesic length and the house mesh.
pub type TrialWorld = (Field, u32, f64, Option<std::sync::Arc<TriMesh>>);

/// Trial `index`'s field (start and goal drawn for it), its environment's index, the geodesic
/// length and the house mesh if any, or why none exists. In houses, trial `i` takes house
/// `i mod H` and that house's pair `(i / H) mod P`.
pub fn trial_world(plan: &TrialPlan, index: u32) -> Result<TrialWorld, LearnError> {
    match plan.worlds {
        TrialWorlds::Fields(suite) => trial_field(plan, suite, index).map(|(f, e, l)| (f, e, l, None)),
        TrialWorlds::Houses(houses) => {
            let h = index as usize % houses.len();
            let house = &houses[h];
            let (start, goal, length) = house.pairs[(index as usize / houses.len()) % house.pairs.len()];
            Ok((Field { start, goal, ..house.field.clone() }, h as u32, length, Some(house.mesh.clone())))
        }
    }
}

/// Trial `index`'s obstacle field (start and goal drawn for it) and geodesic length.
fn trial_field(plan: &TrialPlan, suite: &EvalSuite, index: u32) -> Result<(Field, u32, f64), LearnError> {
    let environment = index % suite.environments;
    let rough = group_of_model(plan.model).kind() == RobotKind::Quadruped;
    let mut field = eval_environment(suite, plan.grid, environment, rough);
    let radius = footprint_radius(plan.model);
    let Some(pairs) = &suite.pairs else {
        let occupancy = Occupancy::of_field(&field, radius, 0.05);
        let mut rng = Rng::new(derive(plan.settings.seed, &["trial-world", plan.experiment, plan.robot, &index.to_string()]));
        if let Some(length) = connect_start_goal(&mut field, &occupancy, &suite.start_goal, &mut rng, false) {
            return Ok((field, environment, length));
        }
        return Err(LearnError::Trials(format!("trial {index}: no start and goal in environment {environment} that a {radius:.2} m footprint can connect in 100 draws")));
    };
    let shared = Occupancy::of_field(&field, pairs.footprint_radius, 0.05);
    let length = draw_shared_pair(plan.settings.seed, plan.experiment, suite, &mut field, &shared, index)?;
    if radius == pairs.footprint_radius {
        return Ok((field, environment, length));
    }
    let own = Occupancy::of_field(&field, radius, 0.05);
    match xnav_core::world::paths::shortest_path(&own, field.start, field.goal).length() {
        Some(length) => Ok((field, environment, length)),
        None => Err(LearnError::Trials(format!(
            "trial {index}: robot {}'s footprint ({radius:.2} m) cannot connect the pair drawn for the suite's {:.2} m \
             footprint; raise pairs.footprint_radius to at least {radius:.2}",
            plan.robot, pairs.footprint_radius
        ))),
    }
}

/// Start/goal draws per trial before a suite with `pairs` gives up.
const PAIR_DRAWS: usize = 1000;

/// Sets trial `index`'s start and goal on `field` (environment `index mod N` of a suite with
/// `pairs`, `shared` its occupancy for the suite's footprint) and returns the pair's length for
/// that footprint. The pair depends on the trial alone, not the robot: every robot faces the
/// same pairs. Obstacles do not depend on the terrain, so quadrupeds and wheeled robots share
/// them too.
pub fn draw_shared_pair(seed: u64, experiment: &str, suite: &EvalSuite, field: &mut Field, shared: &Occupancy, index: u32) -> Result<f64, LearnError> {
    let pairs = suite.pairs.as_ref().expect("a suite with shared pairs");
    let mut rng = Rng::new(derive(seed, &["trial-pair", experiment, &index.to_string()]));
    let blocked = rng.uniform(0.0, 1.0) < pairs.blocked_share;
    draw_pair_by_geodesic(field, shared, &suite.start_goal, pairs.geodesic, pairs.placement, blocked, &mut rng, PAIR_DRAWS).ok_or_else(|| {
        LearnError::Trials(format!(
            "trial {index}: no start and goal in environment {} {}–{} m apart along a path for a {:.2} m footprint in {PAIR_DRAWS} \
             draws; widen the suite's pairs.geodesic",
            index % suite.environments,
            pairs.geodesic.min,
            pairs.geodesic.max,
            pairs.footprint_radius
        ))
    })
}

/// Geodesic lengths (for the suite's footprint) and whether the straight line is blocked, of
/// trials `0..trials` of a suite with shared pairs: the same for every robot.
pub fn shared_pair_lengths(seed: u64, experiment: &str, suite: &EvalSuite, grid: &TrainingGrid, trials: u32) -> Result<Vec<(f64, bool)>, LearnError> {
    let pairs = suite.pairs.as_ref().expect("a suite with shared pairs");
    let mut occupancies: std::collections::BTreeMap<u32, Occupancy> = Default::default();
    let mut out = Vec::with_capacity(trials as usize);
    for index in 0..trials {
        let environment = index % suite.environments;
        let mut field = eval_environment(suite, grid, environment, false);
        let shared = occupancies.entry(environment).or_insert_with(|| Occupancy::of_field(&field, pairs.footprint_radius, 0.05));
        let length = draw_shared_pair(seed, experiment, suite, &mut field, shared, index)?;
        out.push((length, !shared.line_of_sight(field.start, field.goal)));
    }
    Ok(out)
}

/// Who acts in a trial.
pub enum Driver<'a> {
    /// A student on the unified observation, setting whole joint targets.
    Student(&'a mut dyn Policy),
    /// The privileged shortest-path controller (`NavEnv::goal_seeking_action`): a wheeled robot
    /// tracking its path with the given tracker (absent: its group's controller), a quadruped
    /// steering its group's gait prior. The Planner reference row.
    Planner(Option<xnav_core::config::experiment::PathTracker>),
    /// The group's Stage-1 expert on privileged observations with the group's gait prior (and
    /// the controller under it, if it was trained as a residual): the Expert reference row.
    Expert(&'a ExpertPolicy),
}

/// Runs trials `indices` of `plan` with `driver`; `on_trial(done)` after each batch. Returns the
/// records in trial order and, for the first `keep_paths` trials and the first `keep_paths`
/// failed trials after them, the planar path of the base and the trial's field.
pub fn run_trials(plan: &TrialPlan, driver: &mut Driver, indices: &[u32], keep_paths: usize, mut on_trial: impl FnMut(usize)) -> Result<(Vec<TrialRecord>, Vec<TrialPath>), LearnError> {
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
            match driver {
                Driver::Student(_) => {}
                Driver::Planner(tracker) => {
                    env.drive_as_expert(plan.robot_file, false);
                    if tracker.is_some() {
                        env.set_path_tracker(*tracker);
                    }
                }
                Driver::Expert(expert) => {
                    if expert.meta.group != group {
                        return Err(LearnError::Trials(format!("the {} expert cannot drive {} (a {} robot)", expert.meta.group.snake_name(), plan.robot, group.snake_name())));
                    }
                    env.drive_as_expert(plan.robot_file, expert.meta.residual_to_controller);
                }
            }
            envs.push(env);
            fields.push((field, environment, geodesic));
        }
        let mut venv = VecEnv::new(envs, plan.threads);
        let seed = derive(plan.settings.seed, &["trial-policy", plan.experiment, plan.method, plan.robot, &batch[0].to_string()]);
        if let Driver::Student(policy) = driver {
            policy.start(&vec![kind; batch.len()]);
            policy.reseed(seed);
        }
        let mut expert_obs = Vec::new();
        // Every trial's path is traced, so that the first failures can be pictured too.
        let mut traces: Vec<Vec<(f64, f64)>> = fields.iter().map(|(f, _, _)| vec![f.start]).collect();
        let mut finished = vec![None; batch.len()];
        while finished.iter().any(Option::is_none) {
            let actions: Vec<Vec<f64>> = match driver {
                Driver::Student(policy) => {
                    let obs = venv.unified_observations();
                    policy.act(&obs).iter().map(|a| robot_action(kind, a)).collect()
                }
                Driver::Planner(_) => {
                    let raw = venv.goal_seeking_raw_actions();
                    venv.expert_commands(&raw)
                }
                Driver::Expert(expert) => {
                    venv.expert_observations_into(&mut expert_obs);
                    let raw = expert.act(&expert_obs);
                    venv.expert_commands(&raw)
                }
            };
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
        for ((report, &index), (field, environment, geodesic)) in finished.into_iter().flatten().zip(batch).zip(&fields) {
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
            });
        }
        for ((trace, (field, environment, _)), (trial, failure)) in traces.into_iter().zip(fields).zip(failures) {
            let first = (trial as usize) < keep_paths;
            let failures_kept = paths.iter().filter(|p: &&TrialPath| p.failure != "none" && p.trial as usize >= keep_paths).count();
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

/// Whether a robot can finish a suite's trials in time (Section VI.A's 750 × 0.02 s): how many
/// trials ask for more than the robot's speed limit × the trial's duration.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Feasibility {
    /// The robot's name.
    pub robot: String,
    /// [m/s]
    pub speed_limit_m_s: f64,
    /// Where the speed limit comes from: a wheeled robot's drive limit, or for a quadruped
    /// (whose files declare none) the forward reward's v_max the experts are trained to.
    pub speed_limit_source: String,
    /// Duration of a trial [s].
    pub trial_s: f64,
    /// Speed limit × trial duration [m].
    pub reach_m: f64,
    /// Trials.
    pub trials: usize,
    /// The shortest geodesic length [m].
    pub geodesic_min_m: f64,
    /// The mean geodesic length [m].
    pub geodesic_mean_m: f64,
    /// The longest geodesic length [m].
    pub geodesic_max_m: f64,
    /// Trials whose geodesic length exceeds `reach_m`: no robot of that speed could finish them.
    pub beyond_reach: usize,
    /// `beyond_reach` as a share of the trials.
    pub beyond_reach_share: f64,
    /// Trials whose geodesic length exceeds 80% of `reach_m` (the suite's design margin).
    pub beyond_80_percent_share: f64,
    /// Trials whose straight start-goal line is blocked for the footprint their lengths were
    /// planned for: the robot's own ([`trial_lengths`]) or the suite's shared one.
    pub straight_line_blocked_share: f64,
    /// The robot's circumscribed footprint radius [m] ([`RobotModel::footprint_circumradius`]).
    pub circumscribed_radius_m: f64,
    /// The trials whose start and goal that footprint cannot connect ([`impassable_trials`]).
    pub impassable_trials: Vec<u32>,
    /// Their share of the trials.
    pub impassable_share: f64,
}

/// The robot's speed limit [m/s] and where it comes from.
pub fn speed_limit(model: &RobotModel, settings: &Settings) -> (f64, String) {
    use xnav_core::config::experiment::TaskTerm;
    match &model.actuation {
        Actuation::Drive { limits, .. } => (limits.linear, "the robot's drive limit (limits.linear)".into()),
        Actuation::Legs { .. } => match settings.experts.rewards.task.iter().find_map(|t| if let TaskTerm::Forward { v_max, .. } = t { Some(*v_max) } else { None }) {
            Some(v) => (v, "the forward reward's v_max (experts.rewards.task: Forward; a quadruped file declares no speed limit)".into()),
            None => (f64::INFINITY, "none (a quadruped file declares no speed limit and there is no Forward reward term)".into()),
        },
    }
}

/// Geodesic lengths for this robot's footprint and whether the straight line is blocked, of
/// every trial of `plan`: the same pairs and lengths its trials get.
pub fn trial_lengths(plan: &TrialPlan) -> Result<Vec<(f64, bool)>, LearnError> {
    let radius = footprint_radius(plan.model);
    let house_walls: Vec<Occupancy> = match plan.worlds {
        TrialWorlds::Houses(houses) => houses.iter().map(|h| h.walls.inflated(radius)).collect(),
        TrialWorlds::Fields(_) => Vec::new(),
    };
    (0..plan.settings.eval.trials_per_robot)
        .map(|index| {
            let (field, environment, length, _) = trial_world(plan, index)?;
            let clear = match plan.worlds {
                TrialWorlds::Houses(_) => house_walls[environment as usize].line_of_sight(field.start, field.goal),
                TrialWorlds::Fields(_) => Occupancy::of_field(&field, radius, 0.05).line_of_sight(field.start, field.goal),
            };
            Ok((length, !clear))
        })
        .collect()
}

/// Whether a footprint of `radius` can go from `field`'s start to its goal among its obstacles
/// (or `walls`, a house's, when given), on a 5 cm grid.
pub fn passable(field: &Field, walls: Option<&Occupancy>, radius: f64) -> bool {
    let occupancy = match walls {
        Some(w) => w.inflated(radius),
        None => Occupancy::of_field(field, radius, 0.05),
    };
    xnav_core::world::paths::shortest_path(&occupancy, field.start, field.goal).length().is_some()
}

/// The trials of `plan` whose start and goal its robot's circumscribed footprint
/// ([`RobotModel::footprint_circumradius`]: what turning in place sweeps) cannot connect.
/// Pairs drawn for a footprint at least that wide are passable by construction and not
/// searched again.
pub fn impassable_trials(plan: &TrialPlan) -> Result<Vec<u32>, LearnError> {
    let radius = plan.model.footprint_circumradius();
    let drawn_for = match plan.worlds {
        TrialWorlds::Fields(suite) => suite.pairs.map(|p| p.footprint_radius),
        TrialWorlds::Houses(_) => None,
    };
    if drawn_for.is_some_and(|r| r >= radius) {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for index in 0..plan.settings.eval.trials_per_robot {
        let (field, environment, _, _) = trial_world(plan, index)?;
        let walls = match plan.worlds {
            TrialWorlds::Houses(houses) => Some(houses[environment as usize].walls.clone()),
            TrialWorlds::Fields(_) => None,
        };
        if !passable(&field, walls.as_deref(), radius) {
            out.push(index);
        }
    }
    Ok(out)
}

/// [`Feasibility`] of a robot on trials of geodesic lengths `lengths` (with whether each
/// straight line is blocked) and the trials its circumscribed footprint cannot pass.
pub fn feasibility(robot: &str, model: &RobotModel, settings: &Settings, lengths: &[(f64, bool)], impassable: Vec<u32>) -> Feasibility {
    let (speed, source) = speed_limit(model, settings);
    let trial_s = settings.eval.max_steps as f64 * settings.simulation.control_dt();
    let reach = speed * trial_s;
    let beyond = lengths.iter().filter(|(l, _)| *l > reach).count();
    let beyond_80 = lengths.iter().filter(|(l, _)| *l > 0.8 * reach).count();
    let blocked = lengths.iter().filter(|(_, b)| *b).count();
    let n = lengths.len().max(1) as f64;
    Feasibility {
        robot: robot.into(),
        speed_limit_m_s: speed,
        speed_limit_source: source,
        trial_s,
        reach_m: reach,
        trials: lengths.len(),
        geodesic_min_m: lengths.iter().map(|(l, _)| *l).fold(f64::INFINITY, f64::min),
        geodesic_mean_m: lengths.iter().map(|(l, _)| *l).sum::<f64>() / n,
        geodesic_max_m: lengths.iter().map(|(l, _)| *l).fold(0.0, f64::max),
        beyond_reach: beyond,
        beyond_reach_share: beyond as f64 / n,
        beyond_80_percent_share: beyond_80 as f64 / n,
        straight_line_blocked_share: blocked as f64 / n,
        circumscribed_radius_m: model.footprint_circumradius(),
        impassable_share: impassable.len() as f64 / n,
        impassable_trials: impassable,
    }
}
