//! Regulated pure pursuit (Macenski, Singh, Martin and Ginés 2023, "Regulated Pure Pursuit for
//! Robot Path Tracking"; ROS 2 Nav2's `nav2_regulated_pure_pursuit_controller`) as one pure
//! function of the robot's state and its path: the wheeled Planner's tracker.
//!
//! The path is pruned to the point nearest the robot; the carrot is the point a lookahead
//! distance further along it (the speed × `lookahead_time`, clamped). A carrot whose bearing
//! exceeds `rotate_to_heading_min_angle` is turned to in place, at a rate that stops without
//! overshoot under the robot's angular acceleration. Otherwise the robot drives on the arc
//! through the carrot at its top speed, regulated down (but not below `regulated_min_speed`) on
//! tight arcs and near obstacles, slowed over the last `approach_dist` of the path and by what
//! its deceleration can stop in, and capped so that the arc's yaw rate stays within the limit.

use crate::config::experiment::RegulatedPurePursuit;
use crate::config::robot::VelocityLimits;

/// What the tracker reads at one control step.
#[derive(Debug, Clone, Copy)]
pub struct PursuitInput<'a> {
    /// The base's planar position [m].
    pub position: (f64, f64),
    /// Its heading [rad].
    pub heading: f64,
    /// Its forward speed [m/s].
    pub speed: f64,
    /// The path's points from start to goal (at least one) [m].
    pub path: &'a [(f64, f64)],
    /// The segment the robot was on at the previous step (pruning never goes back).
    pub segment: usize,
    /// Distance from the footprint's edge to the nearest obstacle [m].
    pub clearance: f64,
    /// The robot's limits.
    pub limits: VelocityLimits,
}

/// The command, and where on the path the robot is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PursuitCommand {
    /// Forward speed [m/s].
    pub linear: f64,
    /// Yaw rate [rad/s].
    pub angular: f64,
    /// The segment nearest the robot (the next step's `segment`).
    pub segment: usize,
    /// Path length left from the nearest point to the goal [m].
    pub remaining: f64,
}

fn distance(a: (f64, f64), b: (f64, f64)) -> f64 {
    (b.0 - a.0).hypot(b.1 - a.1)
}

/// The point of segment `a`–`b` nearest `p`, as the fraction along it.
fn projection(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let length2 = dx * dx + dy * dy;
    if length2 <= 0.0 { 0.0 } else { (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / length2).clamp(0.0, 1.0) }
}

fn lerp(a: (f64, f64), b: (f64, f64), t: f64) -> (f64, f64) {
    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
}

/// Segments ahead of the current one that pruning may jump to in one step.
const PRUNE_WINDOW: usize = 4;

/// The nearest point of `path` to `p` on segments `from..from + PRUNE_WINDOW`: (segment,
/// fraction along it).
pub fn nearest_on_path(path: &[(f64, f64)], p: (f64, f64), from: usize) -> (usize, f64) {
    let segments = path.len().saturating_sub(1);
    if segments == 0 {
        return (0, 0.0);
    }
    let first = from.min(segments - 1);
    let mut best = (first, 0.0, f64::INFINITY);
    for k in first..(first + PRUNE_WINDOW).min(segments) {
        let t = projection(p, path[k], path[k + 1]);
        let d = distance(p, lerp(path[k], path[k + 1], t));
        if d < best.2 {
            best = (k, t, d);
        }
    }
    (best.0, best.1)
}

/// The point `ahead` metres along `path` from (segment, fraction), or the path's end; and the
/// path length from (segment, fraction) to the end.
pub fn along_path(path: &[(f64, f64)], segment: usize, t: f64, ahead: f64) -> ((f64, f64), f64) {
    let Some(&end) = path.last() else { return ((0.0, 0.0), 0.0) };
    if path.len() < 2 {
        return (end, 0.0);
    }
    let here = lerp(path[segment], path[segment + 1], t);
    let mut remaining =
        distance(here, path[segment + 1]) + path[segment + 1..].windows(2).map(|w| distance(w[0], w[1])).sum::<f64>();
    remaining = remaining.max(0.0);
    let mut left = ahead;
    let mut from = here;
    for k in segment..path.len() - 1 {
        let length = distance(from, path[k + 1]);
        if length >= left {
            return (lerp(from, path[k + 1], if length > 0.0 { left / length } else { 0.0 }), remaining);
        }
        left -= length;
        from = path[k + 1];
    }
    (end, remaining)
}

/// One step of regulated pure pursuit (see the module docs).
pub fn regulated_pure_pursuit(p: &RegulatedPurePursuit, input: &PursuitInput) -> PursuitCommand {
    let limits = input.limits;
    let (segment, t) = nearest_on_path(input.path, input.position, input.segment);
    let lookahead = (input.speed.abs() * p.lookahead_time).clamp(p.min_lookahead, p.max_lookahead);
    let (carrot, remaining) = along_path(input.path, segment, t, lookahead);
    let goal = input.path.last().copied().unwrap_or(input.position);
    let (dx, dy) = (carrot.0 - input.position.0, carrot.1 - input.position.1);
    let (sin, cos) = input.heading.sin_cos();
    let (x, y) = (cos * dx + sin * dy, -sin * dx + cos * dy);
    let bearing = y.atan2(x);
    let stop = |remaining| PursuitCommand { linear: 0.0, angular: 0.0, segment, remaining };
    if distance(input.position, goal) < p.goal_tolerance {
        return stop(remaining);
    }
    if bearing.abs() > p.rotate_to_heading_min_angle {
        // The fastest turn that still stops at the carrot's bearing: ω² = 2 α |θ|.
        let rate = limits.angular.min((2.0 * limits.angular_acceleration * bearing.abs()).sqrt());
        return PursuitCommand { linear: 0.0, angular: rate.copysign(bearing), segment, remaining };
    }
    let v_max = limits.linear;
    let curvature = if x * x + y * y > 1e-12 { 2.0 * y / (x * x + y * y) } else { 0.0 };
    let radius = if curvature.abs() > 1e-9 { 1.0 / curvature.abs() } else { f64::INFINITY };
    let by_curvature = if radius < p.regulated_min_radius { v_max * radius / p.regulated_min_radius } else { v_max };
    let by_proximity = if input.clearance < p.cost_scaling_dist {
        v_max * p.cost_scaling_gain * input.clearance.max(0.0) / p.cost_scaling_dist
    } else {
        v_max
    };
    let mut v = by_curvature.min(by_proximity).max(p.regulated_min_speed.min(v_max));
    if remaining < p.approach_dist {
        v = v.min((v * remaining / p.approach_dist).max(p.min_approach_speed));
    }
    // What the deceleration can still stop in before the goal tolerance.
    let braking = (2.0 * limits.linear_acceleration * (remaining - 0.5 * p.goal_tolerance).max(0.0)).sqrt();
    v = v.min(braking.max(p.min_approach_speed)).clamp(0.0, v_max);
    let mut angular = v * curvature;
    if angular.abs() > limits.angular {
        angular = limits.angular.copysign(angular);
        v = limits.angular / curvature.abs();
    }
    PursuitCommand { linear: v, angular, segment, remaining }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> VelocityLimits {
        VelocityLimits { linear: 2.0, angular: 4.0, linear_acceleration: 20.0, angular_acceleration: 25.0 }
    }

    fn input<'a>(path: &'a [(f64, f64)], position: (f64, f64), heading: f64) -> PursuitInput<'a> {
        PursuitInput { position, heading, speed: 1.0, path, segment: 0, clearance: 10.0, limits: limits() }
    }

    #[test]
    fn a_straight_path_ahead_is_driven_at_the_speed_limit() {
        let path = [(0.0, 0.0), (5.0, 0.0)];
        let c = regulated_pure_pursuit(&RegulatedPurePursuit::default(), &input(&path, (0.0, 0.0), 0.0));
        assert_eq!((c.linear, c.angular, c.segment), (2.0, 0.0, 0));
        assert!((c.remaining - 5.0).abs() < 1e-12);
    }

    #[test]
    fn obstacles_tight_arcs_and_the_goal_slow_it_down() {
        let p = RegulatedPurePursuit::default();
        let path = [(0.0, 0.0), (5.0, 0.0)];
        // 0.3 m from an obstacle: half of the 0.6 m scaling distance, half the speed.
        let near = regulated_pure_pursuit(&p, &PursuitInput { clearance: 0.3, ..input(&path, (0.0, 0.0), 0.0) });
        assert!((near.linear - 1.0).abs() < 1e-12, "{near:?}");
        // Touching: the regulated floor, 0.25 m/s.
        let touching = regulated_pure_pursuit(&p, &PursuitInput { clearance: 0.0, ..input(&path, (0.0, 0.0), 0.0) });
        assert!((touching.linear - 0.25).abs() < 1e-12);
        // 0.3 m from the end of the path: the approach scaling halves the speed (0.3 / 0.6 m),
        // and a robot that decelerates at 1 m/s² is held to √(2 · 1 · (0.3 − 0.125)) m/s.
        let ending = regulated_pure_pursuit(&p, &input(&path, (4.7, 0.0), 0.0));
        assert!((ending.linear - 1.0).abs() < 1e-9, "{ending:?}");
        let gentle = VelocityLimits { linear_acceleration: 1.0, ..limits() };
        let braking = regulated_pure_pursuit(&p, &PursuitInput { limits: gentle, ..input(&path, (4.7, 0.0), 0.0) });
        assert!((braking.linear - 0.35f64.sqrt()).abs() < 1e-9, "{braking:?}");
        // Within the goal tolerance it stops.
        let arrived = regulated_pure_pursuit(&p, &input(&path, (4.9, 0.0), 0.0));
        assert_eq!((arrived.linear, arrived.angular), (0.0, 0.0));
        // At 0.3 m/s the carrot is 0.45 m along: 0.3 m ahead and 0.15 m to the left: a tight
        // arc, slowed and turning left.
        let corner = [(0.0, 0.0), (0.3, 0.0), (0.3, 3.0)];
        let c = regulated_pure_pursuit(&p, &PursuitInput { speed: 0.3, ..input(&corner, (0.0, 0.0), 0.0) });
        assert!(c.angular > 0.0 && c.linear < 2.0, "{c:?}");
        assert!(c.angular.abs() <= 4.0 + 1e-12);
    }

    #[test]
    fn a_carrot_behind_is_turned_to_in_place() {
        let path = [(0.0, 0.0), (-3.0, 0.0)];
        let c = regulated_pure_pursuit(&RegulatedPurePursuit::default(), &input(&path, (0.0, 0.0), 0.1));
        assert_eq!(c.linear, 0.0);
        // Turning left by π − 0.1: the full rate (√(2 · 25 · 3.04) > 4).
        assert!((c.angular - 4.0).abs() < 1e-12, "{c:?}");
        // Nearly aligned beyond the threshold, the rate stops without overshoot: ω = √(2 α θ).
        let slow = VelocityLimits { angular_acceleration: 2.0, ..limits() };
        let side = [(0.0, 0.0), (0.0, -3.0)];
        let c = regulated_pure_pursuit(
            &RegulatedPurePursuit::default(),
            &PursuitInput { limits: slow, ..input(&side, (0.0, 0.0), 0.0) },
        );
        assert!(
            c.angular < 0.0 && (c.angular.abs() - (2.0f64 * 2.0 * std::f64::consts::FRAC_PI_2).sqrt()).abs() < 1e-2,
            "{c:?}"
        );
    }

    #[test]
    fn pruning_follows_the_robot_along_the_path_and_never_back() {
        let path = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)];
        assert_eq!(nearest_on_path(&path, (1.0, 0.1), 0).0, 0);
        assert_eq!(nearest_on_path(&path, (2.1, 1.0), 0).0, 1);
        // Close to the first segment again, but pruned past it: it stays on the last.
        assert_eq!(nearest_on_path(&path, (0.2, 1.9), 2).0, 2);
        let (carrot, remaining) = along_path(&path, 0, 0.5, 1.5);
        assert!((carrot.0 - 2.0).abs() < 1e-12 && (carrot.1 - 0.5).abs() < 1e-12, "{carrot:?}");
        assert!((remaining - 5.0).abs() < 1e-12);
        assert_eq!(along_path(&path, 2, 0.5, 9.0), ((0.0, 2.0), 1.0));
    }
}
