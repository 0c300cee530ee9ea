//! Whether a robot can finish a suite's trials: in time at its speed limit (Section VI.A's
//! 750 × 0.02 s), and through the gaps for its circumscribed footprint.

use xnav_core::config::experiment::Settings;
use xnav_core::robot::model::{Actuation, RobotModel};
use xnav_core::world::field::Field;
use xnav_core::world::paths::Occupancy;

use super::worlds::{TrialPlan, TrialWorlds, footprint_radius, trial_world};
use crate::error::LearnError;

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
        Actuation::Legs { .. } => match settings
            .experts
            .rewards
            .task
            .iter()
            .find_map(|t| if let TaskTerm::Forward { v_max, .. } = t { Some(*v_max) } else { None })
        {
            Some(v) => (
                v,
                "the forward reward's v_max (experts.rewards.task: Forward; a quadruped file declares no speed limit)"
                    .into(),
            ),
            None => (
                f64::INFINITY,
                "none (a quadruped file declares no speed limit and there is no Forward reward term)".into(),
            ),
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
                TrialWorlds::Fields(_) => {
                    Occupancy::of_field(&field, radius, 0.05).line_of_sight(field.start, field.goal)
                }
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
pub fn feasibility(
    robot: &str,
    model: &RobotModel,
    settings: &Settings,
    lengths: &[(f64, bool)],
    impassable: Vec<u32>,
) -> Feasibility {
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
