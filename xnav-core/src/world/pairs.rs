//! Start/goal pairs a robot can connect: drawn on a field and checked against the shortest path
//! of its footprint (`world::paths`), for the evaluation suite's trials and the experts' pairs.

use super::field::{Field, eval_environment, sample_interior_start_goal, sample_start_goal};
use super::paths::{Occupancy, shortest_path};
use crate::config::environment::{EvalSuite, StartGoal, TrainingGrid};
use crate::rng::{Rng, derive};

/// Environment `index` of an evaluation suite with a start and goal that a robot of footprint
/// `radius` can connect: the obstacles stay, and the pair is redrawn (on the boundary, apart by
/// the suite's minimum) until the shortest path exists. Returns the field and that path's
/// length, or `None` when 100 draws found no connected pair.
pub fn reachable_eval_environment(
    suite: &EvalSuite,
    grid: &TrainingGrid,
    index: u32,
    rough: bool,
    radius: f64,
) -> Option<(Field, f64)> {
    let mut field = eval_environment(suite, grid, index, rough);
    let occupancy = Occupancy::of_field(&field, radius, 0.05);
    let mut rng = Rng::new(derive(field.seed, &["reachable", &radius.to_bits().to_string()]));
    let length = connect_start_goal(&mut field, &occupancy, &suite.start_goal, &mut rng, true)?;
    Some((field, length))
}

/// Start/goal pairs (on the boundary by `start_goal`'s straight-line rule, or inside the field),
/// up to `attempts` of them, until `occupancy` connects one along a path of a length in
/// `geodesic` (with `blocked`, one whose straight line `occupancy` blocks); sets it on the field
/// and returns that length.
#[allow(clippy::too_many_arguments)]
pub fn draw_pair_by_geodesic(
    field: &mut Field,
    occupancy: &Occupancy,
    start_goal: &StartGoal,
    geodesic: crate::config::common::Range,
    placement: crate::config::environment::PairPlacement,
    blocked: bool,
    rng: &mut Rng,
    attempts: usize,
) -> Option<f64> {
    use crate::config::environment::PairPlacement;
    for _ in 0..attempts {
        (field.start, field.goal) = match placement {
            PairPlacement::Boundary => sample_start_goal(field.size, start_goal, rng),
            PairPlacement::Interior => match sample_interior_start_goal(field, start_goal, rng) {
                Some(pair) => pair,
                None => continue,
            },
        };
        let straight = (field.goal.0 - field.start.0).hypot(field.goal.1 - field.start.1);
        if straight > geodesic.max || (blocked && occupancy.line_of_sight(field.start, field.goal)) {
            continue;
        }
        if let Some(length) = shortest_path(occupancy, field.start, field.goal).length()
            && geodesic.contains(length)
        {
            return Some(length);
        }
    }
    None
}

/// Up to 100 start/goal pairs on `field`'s boundary until `occupancy` connects one; sets it on
/// the field and returns its shortest path length. `keep_given` tries the field's own pair first.
pub fn connect_start_goal(
    field: &mut Field,
    occupancy: &Occupancy,
    start_goal: &StartGoal,
    rng: &mut Rng,
    keep_given: bool,
) -> Option<f64> {
    for attempt in 0..100 {
        if attempt > 0 || !keep_given {
            (field.start, field.goal) = sample_start_goal(field.size, start_goal, rng);
        }
        if let Some(length) = shortest_path(occupancy, field.start, field.goal).length() {
            return Some(length);
        }
    }
    None
}
