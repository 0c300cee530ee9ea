//! Embodiment randomization (Section IV.A.2): robots sampled from a template's Table I ranges,
//! with PD gains scaled by eq. 2, `kp = kp_temp × m_new / m_temp × v`.
//!
//! Table I names only some parameters; the rest follow the sample so the robot stays
//! consistent, and each rule is stated here:
//! - hip positions and the camera's forward offset scale with trunk length and width;
//! - joint torque limits scale with the mass ratio `m_new / m_temp`, like the gains, so a heavier
//!   robot is not left with a template's motors;
//! - the foot sphere is at least as thick as the calf (else the calf's end touches the ground
//!   with limb friction and the stance slides);
//! - the standing pose follows the template's `sampled_stance`: the knee angle gives the declared
//!   leg extension (hip-to-foot distance as a share of the leg's length), and the thigh angle
//!   tilts each leg outward by the declared splay (front feet ahead of their hips, rear feet
//!   behind), so the trunk rests level on a support wider than its hips. (The template's own
//!   angles would put the feet of a long-thighed, short-calfed sample far behind its hips and
//!   lift its rear feet; a short trunk on long legs with feet under its hips tips over.);
//! - a wheeled robot's track keeps the template's wheel-to-side clearance, its casters and camera
//!   move with the base's length and height; it keeps the template's wheels, and its velocity limits
//!   unless the template randomizes them.

use serde::Serialize;

#[cfg(test)]
mod tests {
    use super::thigh_angle_for_foot_under_hip;

    #[test]
    fn the_knee_angle_gives_the_asked_extension() {
        use super::{knee_angle_for_extension, leg_extension};
        let e = leg_extension(0.31, 0.255, 0.8, -1.5);
        for (lt, lc) in [(0.31, 0.255), (0.16, 0.36), (0.46, 0.12)] {
            let knee = knee_angle_for_extension(lt, lc, e, -1.0);
            assert!(knee < 0.0);
            let thigh = thigh_angle_for_foot_under_hip(lt, lc, knee);
            assert!((leg_extension(lt, lc, thigh, knee) - e).abs() < 1e-9, "{lt} {lc}");
        }
    }

    #[test]
    fn the_foot_lands_under_the_hip() {
        for (lt, lc, knee) in [(0.2, 0.2, -1.5), (0.43, 0.14, -1.5), (0.3, 0.3, 0.8), (0.25, 0.4, -0.6)] {
            let t = thigh_angle_for_foot_under_hip(lt, lc, knee);
            let x = -lt * f64::sin(t) - lc * f64::sin(t + knee);
            let z = -lt * f64::cos(t) - lc * f64::cos(t + knee);
            assert!(x.abs() < 1e-12 && z < 0.0, "{lt} {lc} {knee}: foot at ({x}, {z})");
        }
    }
}

use crate::config::robot::{QuadrupedBody, QuadrupedTemplate, VelocityLimits, WheeledBody, WheeledTemplate};
use crate::rng::{Rng, derive};

/// The Table I parameters of one sampled quadruped, and what eq. 2 made of them (SI units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QuadrupedSample {
    /// The sample's index (the embodiment id).
    pub index: usize,
    /// The seed it was drawn from.
    pub seed: u64,
    /// [m]
    pub trunk_length: f64,
    /// [m]
    pub trunk_width: f64,
    /// [m]
    pub trunk_height: f64,
    /// [kg]
    pub trunk_mass: f64,
    /// [m]
    pub thigh_radius: f64,
    /// [m]
    pub thigh_length: f64,
    /// [kg]
    pub thigh_mass: f64,
    /// [m]
    pub calf_radius: f64,
    /// [m]
    pub calf_length: f64,
    /// [kg]
    pub calf_mass: f64,
    /// v of eq. 2 for kp.
    pub kp_factor: f64,
    /// v of eq. 2 for kd.
    pub kd_factor: f64,
    /// m_new [kg].
    pub total_mass: f64,
    /// m_temp [kg].
    pub template_mass: f64,
    /// Scaled stiffness [N·m/rad].
    pub kp: f64,
    /// Scaled damping [N·m·s/rad].
    pub kd: f64,
}

/// The Table I parameters of one sampled wheeled robot (SI units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WheeledSample {
    /// The sample's index (the embodiment id).
    pub index: usize,
    /// The seed it was drawn from.
    pub seed: u64,
    /// [m]
    pub base_length: f64,
    /// [m]
    pub base_width: f64,
    /// [m]
    pub base_height: f64,
    /// [kg]
    pub base_mass: f64,
    /// The robot's total mass [kg].
    pub total_mass: f64,
    /// The base's limits (the template's unless the template randomizes them).
    pub limits: VelocityLimits,
}

/// The seed of sample `index` of a template: independent of how many are drawn.
pub fn sample_seed(seed: u64, template: &str, index: usize) -> u64 {
    derive(seed, &["embodiment", template, &index.to_string()])
}

/// Draws sample `index` of a quadruped template.
pub fn sample_quadruped(
    name: &str,
    t: &QuadrupedTemplate,
    seed: u64,
    index: usize,
) -> (QuadrupedSample, QuadrupedBody) {
    let sample_seed = sample_seed(seed, name, index);
    let mut rng = Rng::new(sample_seed);
    let r = &t.randomization;
    let mut draw = |range: &crate::config::common::Range| rng.uniform(range.min, range.max);
    let trunk_length = draw(&r.trunk_length);
    let trunk_width = draw(&r.trunk_width);
    let trunk_height = draw(&r.trunk_height);
    let trunk_mass = draw(&r.trunk_mass);
    let thigh_radius = draw(&r.thigh_radius);
    let thigh_length = draw(&r.thigh_length);
    let thigh_mass = draw(&r.thigh_mass);
    let calf_radius = draw(&r.calf_radius);
    let calf_length = draw(&r.calf_length);
    let calf_mass = draw(&r.calf_mass);
    let kp_factor = draw(&r.kp_factor);
    let kd_factor = draw(&r.kd_factor);

    let base = &t.template;
    let mut body = base.clone();
    body.trunk.length = trunk_length;
    body.trunk.width = trunk_width;
    body.trunk.height = trunk_height;
    body.trunk.mass = trunk_mass;
    body.thigh.radius = thigh_radius;
    body.thigh.length = thigh_length;
    body.thigh.mass = thigh_mass;
    body.calf.radius = calf_radius;
    body.calf.length = calf_length;
    body.calf.mass = calf_mass;
    body.hip_position.x = base.hip_position.x * trunk_length / base.trunk.length;
    body.hip_position.y = base.hip_position.y * trunk_width / base.trunk.width;
    body.camera.position.x = base.camera.position.x * trunk_length / base.trunk.length;
    // The foot is never thinner than the calf, or the calf's rounded end would be the foot.
    body.foot.radius = base.foot.radius.max(calf_radius);
    let stance = &t.sampled_stance;
    for (pose, outward, thigh_limits, calf_limits) in [
        (&mut body.standing_pose.front, 1.0, body.joints.thigh.limits, body.joints.calf.limits),
        (
            &mut body.standing_pose.rear,
            -1.0,
            body.joints.thigh.rear_limits.unwrap_or(body.joints.thigh.limits),
            body.joints.calf.rear_limits.unwrap_or(body.joints.calf.limits),
        ),
    ] {
        let bend = pose.calf.signum();
        let knee = knee_angle_for_extension(thigh_length, calf_length, stance.leg_extension, bend);
        pose.calf = knee.clamp(calf_limits.min, calf_limits.max);
        // Front feet ahead of their hips, rear feet behind: foot direction −outward × splay.
        let along = -outward * stance.leg_splay;
        pose.thigh = (along + thigh_angle_for_foot_under_hip(thigh_length, calf_length, pose.calf))
            .clamp(thigh_limits.min, thigh_limits.max);
    }

    let template_mass = base.total_mass();
    let total_mass = body.total_mass();
    let ratio = total_mass / template_mass;
    let (kp, kd) = eq2_gains(t, total_mass);
    body.pd_gains.kp = kp * kp_factor;
    body.pd_gains.kd = kd * kd_factor;
    for (spec, template_spec) in [
        (&mut body.joints.hip, &base.joints.hip),
        (&mut body.joints.thigh, &base.joints.thigh),
        (&mut body.joints.calf, &base.joints.calf),
    ] {
        spec.torque_limit = template_spec.torque_limit * ratio;
    }
    let sample = QuadrupedSample {
        index,
        seed: sample_seed,
        trunk_length,
        trunk_width,
        trunk_height,
        trunk_mass,
        thigh_radius,
        thigh_length,
        thigh_mass,
        calf_radius,
        calf_length,
        calf_mass,
        kp_factor,
        kd_factor,
        total_mass,
        template_mass,
        kp: body.pd_gains.kp,
        kd: body.pd_gains.kd,
    };
    (sample, body)
}

/// Eq. 2 with v = 1: the PD gains (kp, kd) a quadruped of total mass `mass` [kg] gets from
/// `template`, `v_temp × m_new / m_temp`. A sample's gains are these times its Table I factors.
pub fn eq2_gains(template: &QuadrupedTemplate, mass: f64) -> (f64, f64) {
    let body = &template.template;
    let ratio = mass / body.total_mass();
    (body.pd_gains.kp * ratio, body.pd_gains.kd * ratio)
}

/// Hip-to-foot distance as a share of the leg's length, for thigh and knee angles [rad].
pub fn leg_extension(thigh_length: f64, calf_length: f64, thigh: f64, knee: f64) -> f64 {
    let x = -thigh_length * thigh.sin() - calf_length * (thigh + knee).sin();
    let z = -thigh_length * thigh.cos() - calf_length * (thigh + knee).cos();
    (x * x + z * z).sqrt() / (thigh_length + calf_length)
}

/// The knee angle (with the sign `bend`) that puts the foot `extension × (l_t + l_c)` from the
/// thigh joint (law of cosines; clamped to what the two segments can reach).
pub fn knee_angle_for_extension(thigh_length: f64, calf_length: f64, extension: f64, bend: f64) -> f64 {
    let reach = extension * (thigh_length + calf_length);
    let cos =
        (reach * reach - thigh_length * thigh_length - calf_length * calf_length) / (2.0 * thigh_length * calf_length);
    bend * cos.clamp(-1.0, 1.0).acos()
}

/// The thigh angle that puts the foot straight below the thigh joint for a knee angle `knee`
/// [rad] (thigh and knee rotate about y; at zero the leg points straight down).
pub fn thigh_angle_for_foot_under_hip(thigh_length: f64, calf_length: f64, knee: f64) -> f64 {
    // Foot x = −l_t sin θ − l_c sin(θ + knee) = 0.
    (-calf_length * knee.sin()).atan2(thigh_length + calf_length * knee.cos())
}

/// Draws sample `index` of a wheeled template.
pub fn sample_wheeled(name: &str, t: &WheeledTemplate, seed: u64, index: usize) -> (WheeledSample, WheeledBody) {
    let sample_seed = sample_seed(seed, name, index);
    let mut rng = Rng::new(sample_seed);
    let r = &t.randomization;
    let base_length = rng.uniform(r.base_length.min, r.base_length.max);
    let base_width = rng.uniform(r.base_width.min, r.base_width.max);
    let base_height = rng.uniform(r.base_height.min, r.base_height.max);
    let base_mass = rng.uniform(r.base_mass.min, r.base_mass.max);

    let tb = &t.template;
    let mut body = tb.clone();
    body.base.length = base_length;
    body.base.width = base_width;
    body.base.height = base_height;
    body.base.mass = base_mass;
    body.wheels.track = tb.wheels.track - tb.base.width + base_width;
    let length_ratio = base_length / tb.base.length;
    let centre_height = body.base.ground_clearance + 0.5 * base_height;
    for caster in &mut body.casters {
        caster.position.x *= length_ratio;
        caster.position.z = caster.radius - centre_height;
    }
    body.camera.position.x = tb.camera.position.x * length_ratio;
    body.camera.position.z = tb.camera.position.z - 0.5 * tb.base.height + 0.5 * base_height;
    // Drawn after the base, so that a template without limit ranges samples the bases it did.
    if let Some(ranges) = &r.limits {
        let mut log_uniform = |range: &crate::config::common::Range| rng.uniform(range.min.ln(), range.max.ln()).exp();
        body.limits = VelocityLimits {
            linear: log_uniform(&ranges.linear),
            angular: log_uniform(&ranges.angular),
            linear_acceleration: log_uniform(&ranges.linear_acceleration),
            angular_acceleration: log_uniform(&ranges.angular_acceleration),
        };
    }
    let sample = WheeledSample {
        index,
        seed: sample_seed,
        base_length,
        base_width,
        base_height,
        base_mass,
        total_mass: body.total_mass(),
        limits: body.limits,
    };
    (sample, body)
}
