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

use xnav_core::config::environment::{EvalSuite, TrainingGrid};
use xnav_core::config::experiment::Settings;
use xnav_core::metrics::TrialRecord;
use xnav_core::config::robot::{RobotFile, RobotGroup, RobotKind};
use xnav_core::rng::{Rng, derive};
use xnav_core::robot::model::{Actuation, RobotModel};
use xnav_core::task::env::{Ending, NavEnv, TrialSetup, VecEnv};
use xnav_core::task::layout::robot_action;
use xnav_core::world::field::{Field, connect_start_goal, eval_environment};
use xnav_core::world::mesh::TriMesh;
use xnav_core::world::paths::Occupancy;

use super::policy::Policy;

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
    pub name: String,
    pub mesh: std::sync::Arc<TriMesh>,
    /// The walls and furniture in the robot's band, for pictures.
    pub walls: std::sync::Arc<Occupancy>,
    pub field: Field,
    pub pairs: Vec<((f64, f64), (f64, f64), f64)>,
}

/// A house's geometry, independent of the robot: its mesh and an empty flat field of its
/// footprint, both centred on the origin with the floor at z = 0, and the occupancy of the band
/// a robot moves through (0.1–1.0 m above the floor) at 0.1 m cells.
#[derive(Debug, Clone)]
pub struct HouseFloor {
    pub name: String,
    pub mesh: std::sync::Arc<TriMesh>,
    pub field: Field,
    pub occupancy: Occupancy,
}

/// The floor of house `name` from its mesh and floor height (`world::house::house_mesh`).
pub fn house_floor(name: &str, mesh: &TriMesh, floor: f64, simulation: &xnav_core::config::experiment::Simulation) -> Result<HouseFloor, String> {
    use xnav_core::config::common::Extent2;
    use xnav_core::world::field::Terrain;
    let (lo, hi) = mesh.bounds();
    let centre = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    let centred = TriMesh { vertices: mesh.vertices.iter().map(|v| [v[0] - centre.0, v[1] - centre.1, v[2] - floor]).collect(), triangles: mesh.triangles.clone() };
    let size = Extent2 { x: hi[0] - lo[0], y: hi[1] - lo[1] };
    let mut world = xnav_core::sim::new_world(simulation);
    xnav_core::sim::scene::add_trimesh(&mut world, &centred).map_err(|e| format!("house {name}: {e}"))?;
    world.step();
    let cell = 0.1;
    let cells = ((size.x / cell).ceil() as usize, (size.y / cell).ceil() as usize);
    let occupancy = xnav_core::sim::scene::occupancy_of_world(&world, (-0.5 * size.x, -0.5 * size.y), cells, cell, 0.0, (0.1, 1.0));
    let field = Field { size, level: 0, generator: name.into(), terrain: Terrain::flat(size, 0.1), obstacles: Vec::new(), start: (0.0, 0.0), goal: (0.0, 0.0), seed: 0 };
    Ok(HouseFloor { name: name.into(), mesh: std::sync::Arc::new(centred), field, occupancy })
}

/// `floor` with `pairs` start/goal pairs at least `min_distance` apart along a path a robot of
/// footprint `radius` can take, drawn from `seed`.
pub fn house_world(floor: &HouseFloor, radius: f64, pairs: usize, min_distance: f64, seed: u64) -> Result<HouseWorld, String> {
    let occupancy = floor.occupancy.inflated(radius);
    let drawn = xnav_core::world::house::sample_pairs(&occupancy, pairs, min_distance, seed);
    if drawn.len() < pairs {
        return Err(format!("house {}: only {} of {pairs} start/goal pairs {min_distance} m apart for a {radius:.2} m footprint", floor.name, drawn.len()));
    }
    Ok(HouseWorld { name: floor.name.clone(), mesh: floor.mesh.clone(), walls: std::sync::Arc::new(floor.occupancy.clone()), field: Field { seed, ..floor.field.clone() }, pairs: drawn })
}

/// What trials of one method on one robot need.
pub struct TrialPlan<'a> {
    pub experiment: &'a str,
    pub method: &'a str,
    pub robot: &'a str,
    pub robot_file: &'a RobotFile,
    pub model: &'a RobotModel,
    pub settings: &'a Settings,
    pub grid: &'a TrainingGrid,
    pub worlds: TrialWorlds<'a>,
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
    let (lo, hi) = model.base_bounds();
    0.5 * (hi.y - lo.y)
}

/// A trial's path for a picture: its field, the base's planar path, and a house's walls.
#[derive(Debug, Clone)]
pub struct TrialPath {
    pub field: Field,
    pub path: Vec<(f64, f64)>,
    pub walls: Option<std::sync::Arc<Occupancy>>,
}

/// Trial `index`'s field (start and goal drawn for it), its environment's index, the geodesic
/// length and the house mesh if any, or why none exists. In houses, trial `i` takes house
/// `i mod H` and that house's pair `(i / H) mod P`.
pub fn trial_world(plan: &TrialPlan, index: u32) -> Result<(Field, u32, f64, Option<std::sync::Arc<TriMesh>>), String> {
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
fn trial_field(plan: &TrialPlan, suite: &EvalSuite, index: u32) -> Result<(Field, u32, f64), String> {
    let environment = index % suite.environments;
    let rough = group_of_model(plan.model).kind() == RobotKind::Quadruped;
    let mut field = eval_environment(suite, plan.grid, environment, rough);
    let radius = footprint_radius(plan.model);
    let occupancy = Occupancy::of_field(&field, radius, 0.05);
    let mut rng = Rng::new(derive(plan.settings.seed, &["trial-world", plan.experiment, plan.robot, &index.to_string()]));
    if let Some(length) = connect_start_goal(&mut field, &occupancy, &suite.start_goal, &mut rng, false) {
        return Ok((field, environment, length));
    }
    Err(format!("trial {index}: no start and goal in environment {environment} that a {radius:.2} m footprint can connect in 100 draws"))
}

/// Runs trials `indices` of `plan` with `policy`; `on_trial(done)` after each batch. Returns the
/// records in trial order and, for the first `keep_paths` trials, the planar path of the base
/// and the trial's field.
pub fn run_trials(plan: &TrialPlan, policy: &mut dyn Policy, indices: &[u32], keep_paths: usize, mut on_trial: impl FnMut(usize)) -> Result<(Vec<TrialRecord>, Vec<TrialPath>), String> {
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
            let setup = TrialSetup { robot: plan.robot.into(), model: plan.model.clone(), field: field.clone(), max_steps: eval.max_steps as usize, success_radius: eval.success_radius, mesh };
            envs.push(NavEnv::for_trial(plan.settings, plan.grid, group, plan.robot_file, setup, slot));
            fields.push((field, environment, geodesic));
        }
        let mut venv = VecEnv::new(envs, plan.threads);
        let seed = derive(plan.settings.seed, &["trial-policy", plan.experiment, plan.method, plan.robot, &batch[0].to_string()]);
        policy.start(&vec![kind; batch.len()]);
        policy.reseed(seed);
        let tracked = batch.iter().filter(|&&i| (i as usize) < keep_paths).count();
        let mut traces: Vec<Vec<(f64, f64)>> = fields.iter().take(tracked).map(|(f, _, _)| vec![f.start]).collect();
        let mut finished = vec![None; batch.len()];
        while finished.iter().any(Option::is_none) {
            let obs = venv.unified_observations();
            let actions: Vec<Vec<f64>> = policy.act(&obs).iter().map(|a| robot_action(kind, a)).collect();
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
        for ((report, &index), (field, environment, geodesic)) in finished.into_iter().flatten().zip(batch).zip(&fields) {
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
                termination: match report.ending {
                    Ending::Timeout => "timeout".into(),
                    Ending::Fell => "fell".into(),
                },
                wall_s: wall,
            });
        }
        for (trace, (field, environment, _)) in traces.into_iter().zip(fields) {
            let walls = match plan.worlds {
                TrialWorlds::Houses(houses) => Some(houses[environment as usize].walls.clone()),
                TrialWorlds::Fields(_) => None,
            };
            paths.push(TrialPath { field, path: trace, walls });
        }
        on_trial(records.len());
    }
    Ok((records, paths))
}
