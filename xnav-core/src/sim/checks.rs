//! Quick physical checks of one robot on flat ground: does it stand, does it drive. Used by
//! `xnav-bench robot stand|drive` and by the tests.

use serde::Serialize;

use super::{RobotSim, add_ground_plane, new_world};
use crate::config::experiment::Simulation;
use crate::robot::model::{Actuation, RobotModel};

/// What happened while a quadruped held its standing pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StandReport {
    /// The robot.
    pub robot: String,
    /// Simulated time held [s].
    pub seconds: f64,
    /// Trunk height above the ground at the start and the end [m].
    pub start_height_m: f64,
    /// At the end.
    pub end_height_m: f64,
    /// Lowest trunk height during the check [m].
    pub min_height_m: f64,
    /// The largest tilt of the trunk from level during the check [rad].
    pub max_tilt_rad: f64,
    /// Mean |q − q*| over the 12 joints in the last second [rad]: how well the PD motors hold
    /// their targets under the robot's weight.
    pub mean_joint_error_rad: f64,
    /// Mean |q̇| over the 12 joints in the last second [rad/s]: whether the stance has settled.
    pub mean_joint_speed_radps: f64,
    /// Whether the trunk touched the ground at any step.
    pub trunk_touched_ground: bool,
    /// Fell: the trunk dropped below 60% of its start height or touched the ground.
    pub fell: bool,
    /// Why the simulation left physical behaviour, if it did (the check stops there).
    pub diverged: Option<String>,
}

/// Holds the standing pose for `seconds` on flat ground.
pub fn stand(model: &RobotModel, settings: &Simulation, seconds: f64) -> StandReport {
    let mut world = new_world(settings);
    add_ground_plane(&mut world, 50.0);
    let mut sim = RobotSim::spawn(world, model.clone(), settings, 0.0, 0.0, 0.0, 0.0);
    let targets: [f64; 12] = match &model.actuation {
        Actuation::Legs { standing_pose, .. } => *standing_pose,
        Actuation::Drive { .. } => [0.0; 12],
    };
    sim.set_joint_targets(&targets);
    let start = sim.base_position().z;
    let steps = (seconds / sim.control_dt()).round() as usize;
    let (mut min_height, mut max_tilt, mut touched) = (start, 0.0f64, false);
    let last_second = steps.saturating_sub((1.0 / sim.control_dt()).round() as usize);
    let (mut error_sum, mut speed_sum, mut samples) = (0.0, 0.0, 0usize);
    let mut diverged = None;
    for step in 0..steps {
        if let Err(why) = sim.try_step() {
            diverged = Some(why.to_string());
            break;
        }
        if step >= last_second
            && let Some((q, qd)) = sim.joint_state()
        {
            error_sum += q.iter().zip(&targets).map(|(a, b)| (a - b).abs()).sum::<f64>() / 12.0;
            speed_sum += qd.iter().map(|v| v.abs()).sum::<f64>() / 12.0;
            samples += 1;
        }
        let h = sim.base_position().z;
        min_height = min_height.min(h);
        max_tilt = max_tilt.max((-sim.projected_gravity().z).clamp(-1.0, 1.0).acos());
        touched |= sim.base_touches_ground();
    }
    let end = if diverged.is_some() { f64::NAN } else { sim.base_position().z };
    StandReport {
        robot: model.name.clone(),
        seconds,
        start_height_m: start,
        end_height_m: end,
        min_height_m: min_height,
        max_tilt_rad: max_tilt,
        mean_joint_error_rad: error_sum / samples.max(1) as f64,
        mean_joint_speed_radps: speed_sum / samples.max(1) as f64,
        trunk_touched_ground: touched,
        fell: touched || min_height < 0.6 * start || diverged.is_some(),
        diverged,
    }
}

/// How well a wheeled robot followed a constant velocity command.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DriveReport {
    /// The robot.
    pub robot: String,
    /// Simulated time driven [s].
    pub seconds: f64,
    /// The commanded forward velocity [m/s].
    pub command_linear_mps: f64,
    /// The commanded yaw rate [rad/s].
    pub command_angular_radps: f64,
    /// Mean measured velocities after the first second.
    pub mean_linear_mps: f64,
    /// The yaw rate's.
    pub mean_angular_radps: f64,
    /// Mean absolute tracking error after the first second.
    pub linear_error_mps: f64,
    /// The yaw rate's.
    pub angular_error_radps: f64,
    /// Tracking errors relative to the command (0.1 = 10%); 0 for a zero command.
    pub linear_error_ratio: f64,
    /// The yaw rate's.
    pub angular_error_ratio: f64,
}

/// Drives at a constant command for `seconds` on flat ground.
pub fn drive(model: &RobotModel, settings: &Simulation, linear: f64, angular: f64, seconds: f64) -> DriveReport {
    let mut world = new_world(settings);
    add_ground_plane(&mut world, 100.0);
    let mut sim = RobotSim::spawn(world, model.clone(), settings, 0.0, 0.0, 0.0, 0.0);
    sim.set_velocity_command(linear, angular);
    let steps = (seconds / sim.control_dt()).round() as usize;
    let settle = (1.0 / sim.control_dt()).round() as usize;
    let (mut n, mut sum_v, mut sum_w, mut err_v, mut err_w) = (0usize, 0.0, 0.0, 0.0, 0.0);
    for step in 0..steps {
        sim.step();
        if step >= settle {
            let v = sim.base_linear_velocity().x;
            let w = sim.base_angular_velocity().z;
            sum_v += v;
            sum_w += w;
            err_v += (v - linear).abs();
            err_w += (w - angular).abs();
            n += 1;
        }
    }
    let n = n.max(1) as f64;
    let ratio = |e: f64, c: f64| if c == 0.0 { 0.0 } else { e / c.abs() };
    DriveReport {
        robot: model.name.clone(),
        seconds,
        command_linear_mps: linear,
        command_angular_radps: angular,
        mean_linear_mps: sum_v / n,
        mean_angular_radps: sum_w / n,
        linear_error_mps: err_v / n,
        angular_error_radps: err_w / n,
        linear_error_ratio: ratio(err_v / n, linear),
        angular_error_ratio: ratio(err_w / n, angular),
    }
}
