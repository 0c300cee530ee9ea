//! Embodiment randomization (Section IV.A.2): robots sampled from a template's Table I ranges,
//! with PD gains scaled by eq. 2, `kp = kp_temp × m_new / m_temp × v`.
//!
//! Table I names only some parameters; the rest follow the sample so the robot stays
//! consistent, and each rule is stated here:
//! - hip positions and the camera's forward offset scale with trunk length and width;
//! - joint torque limits scale with the mass ratio `m_new / m_temp`, like the gains, so a heavier
//!   robot is not left with a template's motors;
//! - a wheeled robot's track keeps the template's wheel-to-side clearance, its casters and camera
//!   move with the base's length and height; it keeps the template's wheels and velocity limits.

use serde::Serialize;

use crate::config::robot::{QuadrupedBody, QuadrupedTemplate, WheeledBody, WheeledTemplate};
use crate::rng::{Rng, derive};

/// The Table I parameters of one sampled quadruped, and what eq. 2 made of them (SI units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QuadrupedSample {
    pub index: usize,
    pub seed: u64,
    pub trunk_length: f64,
    pub trunk_width: f64,
    pub trunk_height: f64,
    pub trunk_mass: f64,
    pub thigh_radius: f64,
    pub thigh_length: f64,
    pub thigh_mass: f64,
    pub calf_radius: f64,
    pub calf_length: f64,
    pub calf_mass: f64,
    pub kp_factor: f64,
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
    pub index: usize,
    pub seed: u64,
    pub base_length: f64,
    pub base_width: f64,
    pub base_height: f64,
    pub base_mass: f64,
    pub total_mass: f64,
}

/// The seed of sample `index` of a template: independent of how many are drawn.
pub fn sample_seed(seed: u64, template: &str, index: usize) -> u64 {
    derive(seed, &["embodiment", template, &index.to_string()])
}

/// Draws sample `index` of a quadruped template.
pub fn sample_quadruped(name: &str, t: &QuadrupedTemplate, seed: u64, index: usize) -> (QuadrupedSample, QuadrupedBody) {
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

    let template_mass = base.total_mass();
    let total_mass = body.total_mass();
    let ratio = total_mass / template_mass;
    body.pd_gains.kp = base.pd_gains.kp * ratio * kp_factor;
    body.pd_gains.kd = base.pd_gains.kd * ratio * kd_factor;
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
    let sample = WheeledSample {
        index,
        seed: sample_seed,
        base_length,
        base_width,
        base_height,
        base_mass,
        total_mass: body.total_mass(),
    };
    (sample, body)
}
