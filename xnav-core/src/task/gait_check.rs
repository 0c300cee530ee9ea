//! How a quadruped walks on its group's gait prior alone: the open-loop trot an expert's
//! residual starts from, on a level of the training grid with its obstacles removed. Physics
//! settings are judged by it (`xnav-bench bench physics`): a cheaper solver must not make the
//! prior's walk slower or let it fall.

use serde::Serialize;

use super::env::{Ending, NavEnv, TrialSetup};
use crate::config::environment::TrainingGrid;
use crate::config::experiment::Settings;
use crate::config::robot::{RobotFile, RobotGroup};
use crate::robot::model::RobotModel;
use crate::world::field::training_subfield;

/// The trot's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrotReport {
    /// The robot.
    pub robot: String,
    /// The curriculum level of the terrain.
    pub level: u32,
    /// The trial's seed.
    pub trial: u64,
    /// Simulated time walked [s] (less than asked when the robot fell).
    pub seconds: f64,
    /// Base displacement along its starting heading over the time walked [m/s].
    pub forward_speed_mps: f64,
    /// Sideways displacement from the starting heading's line at the end [m].
    pub lateral_drift_m: f64,
    /// Mean trunk height above the terrain beneath it [m].
    pub mean_height_m: f64,
    /// Whether it fell.
    pub fell: bool,
    /// Why the simulation left physical behaviour, if it did.
    pub diverged: bool,
}

/// Walks `model` on `group`'s gait prior (zero residual) for `seconds` on `level` of `grid`,
/// obstacles removed, from corner `trial % 4` of subfield `trial` toward the opposite one
/// (12 m away: more than a 10 s trot covers).
#[allow(clippy::too_many_arguments)]
pub fn trot(
    settings: &Settings,
    grid: &TrainingGrid,
    group: RobotGroup,
    robot_file: &RobotFile,
    model: &RobotModel,
    level: u32,
    seconds: f64,
    trial: u64,
) -> TrotReport {
    let level = level.min(grid.levels.saturating_sub(1));
    let mut field = training_subfield(grid, level, 0, trial, true);
    field.obstacles.clear();
    // Field coordinates are centred on the subfield.
    let (far_x, far_y) = (0.5 * field.size.x - 0.75, 0.5 * field.size.y - 0.75);
    let (near_x, near_y) = (-far_x, -far_y);
    let ((sx, gx), (sy, gy)) = match trial % 4 {
        0 => ((near_x, far_x), (near_y, far_y)),
        1 => ((far_x, near_x), (near_y, far_y)),
        2 => ((far_x, near_x), (far_y, near_y)),
        _ => ((near_x, far_x), (far_y, near_y)),
    };
    field.start = (sx, sy);
    field.goal = (gx, gy);
    let control_dt = settings.simulation.control_dt();
    let steps = (seconds / control_dt).round() as usize;
    let setup = TrialSetup {
        robot: model.name.clone(),
        model: model.clone(),
        field: field.clone(),
        max_steps: steps + 1,
        success_radius: 0.0,
        mesh: None,
        walls: None,
        embodiment: Vec::new(),
    };
    let mut env = NavEnv::for_trial(settings, grid, group, robot_file, setup, 0);
    env.drive_as_expert(robot_file, false, false);
    let heading = (field.goal.1 - field.start.1).atan2(field.goal.0 - field.start.0);
    let (dir_x, dir_y) = (heading.cos(), heading.sin());
    let start = env.base_position();
    let zero = vec![0.0; super::layout::action_size(env.kind())];
    let (mut walked, mut height_sum, mut fell, mut diverged) = (0usize, 0.0, false, false);
    let mut last = start;
    for _ in 0..steps {
        let (_, ended) = env.step(&zero);
        if let Some(report) = ended {
            fell = report.ending == Ending::Fell;
            diverged = report.ending == Ending::Diverged;
            if fell || diverged {
                break;
            }
        }
        last = env.base_position();
        height_sum += last.z - field.terrain.height(last.x, last.y);
        walked += 1;
    }
    let time = walked as f64 * control_dt;
    let (dx, dy) = (last.x - start.x, last.y - start.y);
    TrotReport {
        robot: model.name.clone(),
        level,
        trial,
        seconds: time,
        forward_speed_mps: if time > 0.0 { (dx * dir_x + dy * dir_y) / time } else { 0.0 },
        lateral_drift_m: (-dx * dir_y + dy * dir_x).abs(),
        mean_height_m: height_sum / walked.max(1) as f64,
        fell,
        diverged,
    }
}
