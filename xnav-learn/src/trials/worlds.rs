//! Where trials take place: a suite's obstacle fields with the start/goal pairs shared by every
//! robot, or houses with pairs drawn in their free space; and what one method's trials on one
//! robot need ([`TrialPlan`]).

use xnav_core::config::common::Range;
use xnav_core::config::environment::{EvalSuite, TrainingGrid};
use xnav_core::config::experiment::Settings;
use xnav_core::config::robot::{RobotFile, RobotGroup, RobotKind};
use xnav_core::rng::{Rng, derive};
use xnav_core::robot::model::{Actuation, RobotModel};
use xnav_core::world::field::{Field, eval_environment};
use xnav_core::world::mesh::TriMesh;
use xnav_core::world::pairs::{connect_start_goal, draw_pair_by_geodesic};
use xnav_core::world::paths::Occupancy;

use crate::error::LearnError;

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
pub fn house_floor(
    name: &str,
    mesh: &TriMesh,
    floor: f64,
    simulation: &xnav_core::config::experiment::Simulation,
) -> Result<HouseFloor, LearnError> {
    use xnav_core::config::common::Extent2;
    use xnav_core::world::field::Terrain;
    let (lo, hi) = mesh.bounds();
    let centre = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
    let centred = TriMesh {
        vertices: mesh.vertices.iter().map(|v| [v[0] - centre.0, v[1] - centre.1, v[2] - floor]).collect(),
        triangles: mesh.triangles.clone(),
    };
    let size = Extent2 { x: hi[0] - lo[0], y: hi[1] - lo[1] };
    let mut world = xnav_core::sim::new_world(simulation);
    xnav_core::sim::scene::add_trimesh(&mut world, &centred)
        .map_err(|e| LearnError::Trials(format!("house {name}: {e}")))?;
    world.step();
    let cell = 0.1;
    let cells = ((size.x / cell).ceil() as usize, (size.y / cell).ceil() as usize);
    let occupancy =
        xnav_core::sim::scene::occupancy_of_world(&world, (-0.5 * size.x, -0.5 * size.y), cells, cell, 0.0, (0.1, 1.0));
    let field = Field {
        size,
        level: 0,
        generator: name.into(),
        terrain: Terrain::flat(size, 0.1),
        obstacles: Vec::new(),
        start: (0.0, 0.0),
        goal: (0.0, 0.0),
        seed: 0,
    };
    Ok(HouseFloor { name: name.into(), mesh: std::sync::Arc::new(centred), field, occupancy })
}

/// `floor` with `pairs` start/goal pairs whose shortest path for a footprint of `draw_radius`
/// has a length in `geodesic`, drawn from `seed`; each pair's length is then that of the path a
/// robot of footprint `robot_radius` takes.
pub fn house_world(
    floor: &HouseFloor,
    draw_radius: f64,
    robot_radius: f64,
    pairs: usize,
    geodesic: Range,
    seed: u64,
) -> Result<HouseWorld, LearnError> {
    let occupancy = floor.occupancy.inflated(draw_radius);
    let mut drawn = xnav_core::world::house::sample_pairs(&occupancy, pairs, geodesic, seed);
    if drawn.len() < pairs {
        return Err(LearnError::Trials(format!(
            "house {}: only {} of {pairs} start/goal pairs {}–{} m apart along the path for a {draw_radius:.2} m \
                footprint",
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
                    "house {}: pair {k} drawn for a {draw_radius:.2} m footprint has no path for this robot's \
                        {robot_radius:.2} m \
                     footprint; raise the suite's pairs.footprint_radius to at least {robot_radius:.2}",
                    floor.name
                ))
            })?;
        }
    }
    Ok(HouseWorld {
        name: floor.name.clone(),
        mesh: floor.mesh.clone(),
        walls: std::sync::Arc::new(floor.occupancy.clone()),
        field: Field { seed, ..floor.field.clone() },
        pairs: drawn,
    })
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
        let mut rng =
            Rng::new(derive(plan.settings.seed, &["trial-world", plan.experiment, plan.robot, &index.to_string()]));
        if let Some(length) = connect_start_goal(&mut field, &occupancy, &suite.start_goal, &mut rng, false) {
            return Ok((field, environment, length));
        }
        return Err(LearnError::Trials(format!(
            "trial {index}: no start and goal in environment {environment} that a {radius:.2} m footprint can connect \
                in 100 draws"
        )));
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
pub fn draw_shared_pair(
    seed: u64,
    experiment: &str,
    suite: &EvalSuite,
    field: &mut Field,
    shared: &Occupancy,
    index: u32,
) -> Result<f64, LearnError> {
    let pairs = suite.pairs.as_ref().expect("a suite with shared pairs");
    let mut rng = Rng::new(derive(seed, &["trial-pair", experiment, &index.to_string()]));
    let blocked = rng.uniform(0.0, 1.0) < pairs.blocked_share;
    draw_pair_by_geodesic(
        field,
        shared,
        &suite.start_goal,
        pairs.geodesic,
        pairs.placement,
        blocked,
        &mut rng,
        PAIR_DRAWS,
    )
    .ok_or_else(|| {
        LearnError::Trials(format!(
            "trial {index}: no start and goal in environment {} {}–{} m apart along a path for a {:.2} m footprint in \
                {PAIR_DRAWS} \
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
pub fn shared_pair_lengths(
    seed: u64,
    experiment: &str,
    suite: &EvalSuite,
    grid: &TrainingGrid,
    trials: u32,
) -> Result<Vec<(f64, bool)>, LearnError> {
    let pairs = suite.pairs.as_ref().expect("a suite with shared pairs");
    let mut occupancies: std::collections::BTreeMap<u32, Occupancy> = Default::default();
    let mut out = Vec::with_capacity(trials as usize);
    for index in 0..trials {
        let environment = index % suite.environments;
        let mut field = eval_environment(suite, grid, environment, false);
        let shared =
            occupancies.entry(environment).or_insert_with(|| Occupancy::of_field(&field, pairs.footprint_radius, 0.05));
        let length = draw_shared_pair(seed, experiment, suite, &mut field, shared, index)?;
        out.push((length, !shared.line_of_sight(field.start, field.goal)));
    }
    Ok(out)
}
