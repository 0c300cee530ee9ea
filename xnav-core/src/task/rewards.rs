//! The reward terms of eq. 3–8, one small pure function each over a read-only step context.
//! The function, its config variant and its logged column share one name (`action_rate_l2`,
//! `ActionRateL2`, `reward/action_rate_l2`). Constants come from the pipeline file (Table II).

use glam::DVec3;

use crate::config::experiment::{RegularizerTerm, Rewards, TaskTerm};

/// What one control step looked like, for computing its rewards.
#[derive(Debug, Clone, PartialEq)]
pub struct StepContext<'a> {
    /// Time since the episode began [s].
    pub time: f64,
    /// Episode length T [s].
    pub episode_length: f64,
    /// Control step [s].
    pub dt: f64,
    /// Planar distance from the robot to the goal [m].
    pub goal_distance: f64,
    /// Geodesic distance to the goal now and one step ago [m] (the progress potential; 0 where
    /// no term needs it).
    pub geodesic_distance: f64,
    /// One step ago [m].
    pub previous_geodesic_distance: f64,
    /// The discount γ of the learner (for potential-based shaping).
    pub gamma: f64,
    /// |angle| between the robot's heading and the direction to the goal [rad].
    pub heading_error: f64,
    /// Base linear velocity in the base frame [m/s].
    pub linear_velocity: DVec3,
    /// Base angular velocity in the base frame [rad/s].
    pub angular_velocity: DVec3,
    /// Gravity's direction in the base frame.
    pub projected_gravity: DVec3,
    /// The trunk or base touched an obstacle this step.
    pub collided: bool,
    /// This step's and the previous step's actions (the robot's own action space).
    pub action: &'a [f64],
    /// The previous step's.
    pub previous_action: &'a [f64],
    /// Joint torques [N·m], joint velocities now and one step ago [rad/s] (quadrupeds).
    pub torques: &'a [f64],
    /// Joint velocities now [rad/s].
    pub joint_velocity: &'a [f64],
    /// Joint velocities one step ago [rad/s].
    pub previous_joint_velocity: &'a [f64],
    /// Per foot: whether it touched down this step, and how long it had been in the air [s].
    pub touchdown: &'a [bool],
    /// Per foot: how long it had been in the air when it touched down [s].
    pub air_time: &'a [f64],
}

/// `1(t > T − T_r)`: the window at the end of an episode where the position terms act.
pub fn in_final_window(ctx: &StepContext, window: f64) -> bool {
    ctx.time > ctx.episode_length - window
}

/// eq. 5: `c1 / (1 + (d_goal / c2)²) · 1(t > T − T_r)`; soft and hard differ in constants.
pub fn pos_tracking(ctx: &StepContext, c1: f64, c2: f64, window: f64) -> f64 {
    if !in_final_window(ctx, window) {
        return 0.0;
    }
    c1 / (1.0 + (ctx.goal_distance / c2).powi(2))
}

/// eq. 6: `c_fwd · max(ReLU(v_x / v_max) · 1(δ_goal < σ_direct), 1(d_goal < σ_hard))`. The paper
/// says the ReLU "normalizes this reward value to be less than 1": the ratio is capped at 1.
pub fn forward(ctx: &StepContext, c_fwd: f64, v_max: f64, sigma_direct: f64, goal_radius: f64) -> f64 {
    let heading_ok = if ctx.heading_error < sigma_direct { 1.0 } else { 0.0 };
    let moving = (ctx.linear_velocity.x / v_max).clamp(0.0, 1.0) * heading_ok;
    let arrived = if ctx.goal_distance < goal_radius { 1.0 } else { 0.0 };
    c_fwd * moving.max(arrived)
}

/// eq. 7: `c1 / (1 + (‖v‖ / c2)²) · 1(t > T − T_r) · 1(d_goal < σ_hard)`, v the base's linear
/// velocity.
pub fn stand(ctx: &StepContext, c1: f64, c2: f64, window: f64, goal_radius: f64) -> f64 {
    if !in_final_window(ctx, window) || ctx.goal_distance >= goal_radius {
        return 0.0;
    }
    c1 / (1.0 + (ctx.linear_velocity.length() / c2).powi(2))
}

/// `c_collide · 1(collision)`.
pub fn collide(ctx: &StepContext, c_collide: f64) -> f64 {
    if ctx.collided { c_collide } else { 0.0 }
}

/// Shaping with Φ = −geodesic distance: `weight · (γ Φ(s′) − Φ(s)) / dt`, γ the learner's
/// discount unless `discount` is given.
pub fn progress(ctx: &StepContext, weight: f64, discount: Option<f64>) -> f64 {
    let gamma = discount.unwrap_or(ctx.gamma);
    weight * (ctx.previous_geodesic_distance - gamma * ctx.geodesic_distance) / ctx.dt
}

/// `weight · 1(‖v_xy‖ < min_speed) · 1(d_goal > σ_hard)`.
pub fn stall(ctx: &StepContext, weight: f64, min_speed: f64, goal_radius: f64) -> f64 {
    let speed = ctx.linear_velocity.x.hypot(ctx.linear_velocity.y);
    if speed < min_speed && ctx.goal_distance > goal_radius { weight } else { 0.0 }
}

/// `v_z²`.
pub fn lin_vel_z_l2(ctx: &StepContext) -> f64 {
    ctx.linear_velocity.z.powi(2)
}

/// `ω_x² + ω_y²`.
pub fn ang_vel_xy_l2(ctx: &StepContext) -> f64 {
    ctx.angular_velocity.x.powi(2) + ctx.angular_velocity.y.powi(2)
}

/// `‖τ‖²`.
pub fn torques_l2(ctx: &StepContext) -> f64 {
    ctx.torques.iter().map(|t| t * t).sum()
}

/// `‖a_t − a_{t−1}‖²`.
pub fn action_rate_l2(ctx: &StepContext) -> f64 {
    ctx.action.iter().zip(ctx.previous_action).map(|(a, b)| (a - b).powi(2)).sum()
}

/// `‖q̈‖²`, q̈ by finite difference over one control step.
pub fn joint_acc_l2(ctx: &StepContext) -> f64 {
    ctx.joint_velocity.iter().zip(ctx.previous_joint_velocity).map(|(a, b)| ((a - b) / ctx.dt).powi(2)).sum()
}

/// `Σ_f (t_air,f − target)` over the feet that touched down this step (legged_gym's form: the
/// air time is rewarded when a step ends, so long steps pay and short shuffles cost).
pub fn feet_air_time(ctx: &StepContext, target: f64) -> f64 {
    ctx.touchdown.iter().zip(ctx.air_time).filter(|(down, _)| **down).map(|(_, t)| t - target).sum()
}

/// `‖g_xy‖²` of the projected gravity.
pub fn flat_orientation_l2(ctx: &StepContext) -> f64 {
    ctx.projected_gravity.x.powi(2) + ctx.projected_gravity.y.powi(2)
}

impl TaskTerm {
    /// The term's name in logs and `metrics.csv` (`term_<name>`).
    pub fn name(&self) -> &'static str {
        match self {
            TaskTerm::PosSoft { .. } => "pos_soft",
            TaskTerm::PosHard { .. } => "pos_hard",
            TaskTerm::Forward { .. } => "forward",
            TaskTerm::Stand { .. } => "stand",
            TaskTerm::Collide { .. } => "collide",
            TaskTerm::Progress { .. } => "progress",
            TaskTerm::Stall { .. } => "stall",
        }
    }

    /// This term's reward for one step (before any dt scaling).
    pub fn reward(&self, ctx: &StepContext, rewards: &Rewards) -> f64 {
        let (window, radius) = (rewards.activation_window, rewards.goal_radius);
        match *self {
            TaskTerm::PosSoft { c1, c2 } | TaskTerm::PosHard { c1, c2 } => pos_tracking(ctx, c1, c2, window),
            TaskTerm::Forward { c_fwd, v_max, sigma_direct } => forward(ctx, c_fwd, v_max, sigma_direct, radius),
            TaskTerm::Stand { c1, c2 } => stand(ctx, c1, c2, window, radius),
            TaskTerm::Collide { c_collide } => collide(ctx, c_collide),
            TaskTerm::Progress { weight, discount } => progress(ctx, weight, discount),
            TaskTerm::Stall { weight, min_speed } => stall(ctx, weight, min_speed, radius),
        }
    }
}

impl RegularizerTerm {
    /// The term's name in logs and `metrics.csv` (`term_<name>`).
    pub fn name(&self) -> &'static str {
        match self {
            RegularizerTerm::LinVelZL2 { .. } => "lin_vel_z_l2",
            RegularizerTerm::AngVelXyL2 { .. } => "ang_vel_xy_l2",
            RegularizerTerm::TorquesL2 { .. } => "torques_l2",
            RegularizerTerm::ActionRateL2 { .. } => "action_rate_l2",
            RegularizerTerm::JointAccL2 { .. } => "joint_acc_l2",
            RegularizerTerm::FeetAirTime { .. } => "feet_air_time",
            RegularizerTerm::FlatOrientationL2 { .. } => "flat_orientation_l2",
        }
    }

    /// This term's weighted reward for one step (before any dt scaling).
    pub fn reward(&self, ctx: &StepContext) -> f64 {
        match *self {
            RegularizerTerm::LinVelZL2 { weight } => weight * lin_vel_z_l2(ctx),
            RegularizerTerm::AngVelXyL2 { weight } => weight * ang_vel_xy_l2(ctx),
            RegularizerTerm::TorquesL2 { weight } => weight * torques_l2(ctx),
            RegularizerTerm::ActionRateL2 { weight } => weight * action_rate_l2(ctx),
            RegularizerTerm::JointAccL2 { weight } => weight * joint_acc_l2(ctx),
            RegularizerTerm::FeetAirTime { weight, target } => weight * feet_air_time(ctx, target),
            RegularizerTerm::FlatOrientationL2 { weight } => weight * flat_orientation_l2(ctx),
        }
    }
}

/// Every term's reward for a step, in the order of the config (task terms, then the kind's
/// regularizers), each multiplied by dt when the config says so.
pub fn step_rewards(
    ctx: &StepContext,
    rewards: &Rewards,
    regularizers: &[RegularizerTerm],
) -> Vec<(&'static str, f64)> {
    let mut values = vec![0.0; rewards.task.len() + regularizers.len()];
    step_rewards_into(ctx, rewards, regularizers, &mut values);
    let names = rewards.task.iter().map(|t| t.name()).chain(regularizers.iter().map(|r| r.name()));
    names.zip(values).collect()
}

/// [`step_rewards`] written into `out` (one slot per term), for the allocation-free step loop;
/// returns the total.
pub fn step_rewards_into(
    ctx: &StepContext,
    rewards: &Rewards,
    regularizers: &[RegularizerTerm],
    out: &mut [f64],
) -> f64 {
    let scale = if rewards.scale_by_dt { ctx.dt } else { 1.0 };
    let values = rewards.task.iter().map(|t| t.reward(ctx, rewards)).chain(regularizers.iter().map(|r| r.reward(ctx)));
    let mut total = 0.0;
    for (slot, v) in out.iter_mut().zip(values) {
        *slot = scale * v;
        total += *slot;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx() -> StepContext<'static> {
        StepContext {
            time: 7.0,
            episode_length: 8.0,
            dt: 0.02,
            goal_distance: 1.0,
            geodesic_distance: 1.2,
            previous_geodesic_distance: 1.25,
            gamma: 0.99,
            heading_error: 0.3,
            linear_velocity: DVec3::new(0.15, 0.0, 0.1),
            angular_velocity: DVec3::new(0.3, -0.4, 2.0),
            projected_gravity: DVec3::new(0.1, -0.2, -0.97),
            collided: false,
            action: &[1.0, 2.0],
            previous_action: &[0.5, 2.5],
            torques: &[1.0, -2.0, 3.0],
            joint_velocity: &[1.0, 2.0],
            previous_joint_velocity: &[0.98, 2.0],
            touchdown: &[true, false, true, false],
            air_time: &[0.7, 0.9, 0.2, 0.0],
        }
    }

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }

    #[test]
    fn position_terms_act_only_in_the_final_window() {
        let mut c = ctx();
        // Table II: soft c1 20, c2 5; hard c1 15, c2 0.5; T_r 1.5 s of T = 8 s.
        close(pos_tracking(&c, 20.0, 5.0, 1.5), 20.0 / (1.0 + 0.04));
        close(pos_tracking(&c, 15.0, 0.5, 1.5), 15.0 / 5.0);
        c.time = 6.5; // exactly T − T_r: the indicator is strict
        close(pos_tracking(&c, 20.0, 5.0, 1.5), 0.0);
        c.time = 1.0;
        close(pos_tracking(&c, 20.0, 5.0, 1.5), 0.0);
    }

    #[test]
    fn forward_rewards_speed_toward_the_goal_capped_at_one_or_arrival() {
        let mut c = ctx();
        close(forward(&c, 2.0, 0.3, 1.75, 0.5), 2.0 * 0.5);
        c.heading_error = 2.0; // facing away: no speed reward
        close(forward(&c, 2.0, 0.3, 1.75, 0.5), 0.0);
        c.goal_distance = 0.4; // but at the goal: 1
        close(forward(&c, 2.0, 0.3, 1.75, 0.5), 2.0);
        c.heading_error = 0.0;
        c.goal_distance = 3.0;
        c.linear_velocity.x = 0.9; // three times v_max: capped
        close(forward(&c, 2.0, 0.3, 1.75, 0.5), 2.0);
        c.linear_velocity.x = -0.2; // backwards: ReLU
        close(forward(&c, 2.0, 0.3, 1.75, 0.5), 0.0);
    }

    #[test]
    fn stand_needs_the_final_window_and_the_goal() {
        let mut c = ctx();
        close(stand(&c, 10.0, 0.2, 1.5, 0.5), 0.0); // 1 m from the goal
        c.goal_distance = 0.3;
        let speed = c.linear_velocity.length();
        close(stand(&c, 10.0, 0.2, 1.5, 0.5), 10.0 / (1.0 + (speed / 0.2).powi(2)));
        c.time = 2.0;
        close(stand(&c, 10.0, 0.2, 1.5, 0.5), 0.0);
    }

    #[test]
    fn progress_is_potential_based_and_telescopes() {
        let mut c = ctx();
        close(progress(&c, 2.0, None), 2.0 * (1.25 - 0.99 * 1.2) / 0.02);
        close(progress(&c, 2.0, Some(1.0)), 2.0 * 0.05 / 0.02);
        // Over a trajectory the discounted sum is γ^T Φ(s_T) − Φ(s_0), whatever the path.
        let path = [3.0, 2.5, 2.8, 1.0, 0.2];
        let mut sum = 0.0;
        for (t, w) in path.windows(2).enumerate() {
            c.previous_geodesic_distance = w[0];
            c.geodesic_distance = w[1];
            sum += 0.99f64.powi(t as i32) * progress(&c, 1.0, None) * c.dt;
        }
        close(sum, -0.99f64.powi(4) * 0.2 + 3.0);
    }

    #[test]
    fn stall_penalises_standing_still_away_from_the_goal() {
        let mut c = ctx();
        c.linear_velocity = DVec3::new(0.05, 0.05, 0.0);
        close(stall(&c, -1.0, 0.1, 0.5), -1.0);
        c.goal_distance = 0.3; // at the goal: standing is the task
        close(stall(&c, -1.0, 0.1, 0.5), 0.0);
        c.goal_distance = 2.0;
        c.linear_velocity = DVec3::new(0.2, 0.0, 0.0);
        close(stall(&c, -1.0, 0.1, 0.5), 0.0);
    }

    #[test]
    fn collision_and_regularizers_match_hand_computed_values() {
        let mut c = ctx();
        close(collide(&c, -40.0), 0.0);
        c.collided = true;
        close(collide(&c, -40.0), -40.0);
        close(lin_vel_z_l2(&c), 0.01);
        close(ang_vel_xy_l2(&c), 0.09 + 0.16);
        close(torques_l2(&c), 14.0);
        close(action_rate_l2(&c), 0.5);
        close(joint_acc_l2(&c), (0.02f64 / 0.02).powi(2));
        close(feet_air_time(&c, 0.5), (0.7 - 0.5) + (0.2 - 0.5));
        close(flat_orientation_l2(&c), 0.01 + 0.04);
    }

    #[test]
    fn step_rewards_apply_weights_names_and_the_declared_dt_scaling() {
        let c = ctx();
        let mut rewards = Rewards {
            goal_radius: 0.5,
            activation_window: 1.5,
            task: vec![TaskTerm::Collide { c_collide: -40.0 }, TaskTerm::PosSoft { c1: 20.0, c2: 5.0 }],
            quadruped_regularizers: vec![],
            wheeled_regularizers: vec![RegularizerTerm::ActionRateL2 { weight: -0.01 }],
            scale_by_dt: false,
        };
        let wheeled = rewards.wheeled_regularizers.clone();
        let out = step_rewards(&c, &rewards, &wheeled);
        assert_eq!(out.iter().map(|(n, _)| *n).collect::<Vec<_>>(), ["collide", "pos_soft", "action_rate_l2"]);
        close(out[2].1, -0.01 * 0.5);
        rewards.scale_by_dt = true;
        let scaled = step_rewards(&c, &rewards, &wheeled);
        close(scaled[1].1, 0.02 * out[1].1);
    }
}
