//! A fixed quadruped made to stand as its group's training embodiments stand.
//!
//! Every sampled embodiment's joint offsets are about a stance solved from its own leg lengths
//! (the template's `sampled_stance`), and its targets stay within the template's joint ranges.
//! A robot file declares its own pose and limits: ANYmal B's legged_gym pose puts its feet at
//! 92% of its leg's length where every large sample stands at 73%, and its model's ±9.42 rad
//! placeholder limits let through the targets that training clamped. On both, the large
//! quadrupeds' locomotion fell in 32–100% of its walks; solved as its samples are, in 0%
//! (docs/studies/2026-12-25-anymal-b-s-stance-and-joint-limits.md).

use glam::DVec3;

use super::model::{Actuation, RobotModel, quadruped_from_body};
use crate::config::robot::{QuadrupedTemplate, SampledStance};

/// Why a robot cannot take its template's stance.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StanceError {
    /// The robot's and the template's joint ranges do not overlap (another sign convention).
    #[error(
        "joint {joint:?}: its range [{own_min}, {own_max}] rad and the template's [{template_min}, {template_max}] \
         rad do not overlap (is its sign convention the template's?)"
    )]
    DisjointLimits {
        /// The joint's name.
        joint: String,
        /// The robot's range [rad].
        own_min: f64,
        /// The robot's range [rad].
        own_max: f64,
        /// The template's range [rad].
        template_min: f64,
        /// The template's range [rad].
        template_max: f64,
    },
    /// No thigh and knee angle put the foot where the stance asks.
    #[error("leg {leg}: no thigh and knee angles put its foot {extension} of its length from its thigh joint")]
    Unreachable {
        /// The leg (FL, FR, RL, RR).
        leg: usize,
        /// The stance's `leg_extension`.
        extension: f64,
    },
    /// The model is not a quadruped.
    #[error("{0} is not a quadruped")]
    NotLegged(String),
}

/// Gives `model` the stance and joint ranges of `template`'s samples: each joint's range is the
/// overlap of its own and the template's, and its standing pose is `template.sampled_stance`
/// solved on its own legs ([`solve_stance`]), clamped to those ranges.
pub fn stand_as_template(model: &mut RobotModel, template: &QuadrupedTemplate) -> Result<(), StanceError> {
    let reference = quadruped_from_body("template", &template.template);
    for (joint, template_joint) in model.joints.iter_mut().zip(&reference.joints).take(12) {
        joint.limits = match (joint.limits, template_joint.limits) {
            (Some((lo, hi)), Some((t_lo, t_hi))) => {
                let (min, max) = (lo.max(t_lo), hi.min(t_hi));
                if min > max {
                    return Err(StanceError::DisjointLimits {
                        joint: joint.name.clone(),
                        own_min: lo,
                        own_max: hi,
                        template_min: t_lo,
                        template_max: t_hi,
                    });
                }
                Some((min, max))
            }
            (None, template_limits) => template_limits,
            (own, None) => own,
        };
    }
    let mut pose = solve_stance(model, &template.sampled_stance)?;
    for (angle, joint) in pose.iter_mut().zip(&model.joints) {
        if let Some((lo, hi)) = joint.limits {
            *angle = angle.clamp(lo, hi);
        }
    }
    match &mut model.actuation {
        Actuation::Legs { standing_pose, .. } => *standing_pose = pose,
        Actuation::Drive { .. } => return Err(StanceError::NotLegged(model.name.clone())),
    }
    Ok(())
}

/// The joint angles that stand `model` as `stance` says: each foot `leg_extension` × its leg's
/// length from its thigh joint, on a line `leg_splay` from the vertical (front feet ahead of
/// their hips, rear feet behind), in the leg's own plane, hip angles as the model stands. A leg's length is its thigh's
/// and calf's in the x–z plane at q = 0, so a URDF leg's sideways offsets do not count. Solved
/// from the model's own standing pose, which keeps each knee bending the way it bends.
pub fn solve_stance(model: &RobotModel, stance: &SampledStance) -> Result<[f64; 12], StanceError> {
    let Actuation::Legs { standing_pose, .. } = &model.actuation else {
        return Err(StanceError::NotLegged(model.name.clone()));
    };
    // Solved in each leg's own plane (hip angles 0), as the sampler solves it; the hip angles
    // are put back after.
    let mut q = *standing_pose;
    for leg in 0..4 {
        q[3 * leg] = 0.0;
    }
    let planar = |v: DVec3| v.x.hypot(v.z);
    let at_zero = model.forward_kinematics(&[0.0; 12]);
    for leg in 0..4 {
        let (thigh, calf) = (&model.joints[3 * leg + 1], &model.joints[3 * leg + 2]);
        let origin_in = |poses: &[super::model::Pose], joint: &super::model::Joint| {
            poses[joint.parent].mul(&joint.origin).translation
        };
        let (thigh_at_zero, knee_at_zero) = (origin_in(&at_zero, thigh), origin_in(&at_zero, calf));
        let length = planar(knee_at_zero - thigh_at_zero) + planar(model.foot_position(leg, &[0.0; 12]) - knee_at_zero);
        let outward = if leg < 2 { 1.0 } else { -1.0 };
        let along = -outward * stance.leg_splay;
        let reach = stance.leg_extension * length;
        let target = origin_in(&at_zero, thigh) + DVec3::new(-reach * along.sin(), 0.0, -reach * along.cos());
        let miss = |q: &[f64; 12]| {
            let p = model.foot_position(leg, q);
            (p.x - target.x).hypot(p.z - target.z)
        };
        for _ in 0..16 {
            // place_foot stops within 10 µm.
            if miss(&q) < 1e-5 {
                break;
            }
            model.place_foot(leg, &mut q, target);
        }
        if miss(&q) > 1e-4 {
            return Err(StanceError::Unreachable { leg, extension: stance.leg_extension });
        }
        q[3 * leg] = standing_pose[3 * leg];
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::robot::RobotFile;
    use crate::robot::sample::sample_quadruped;

    fn template(file: &str) -> QuadrupedTemplate {
        let path = format!("{}/../robots/{file}.ron", env!("CARGO_MANIFEST_DIR"));
        match crate::config::load::ron_options().from_str::<RobotFile>(&std::fs::read_to_string(path).unwrap()).unwrap()
        {
            RobotFile::QuadrupedTemplate(t) => t,
            _ => panic!("{file} is not a quadruped template"),
        }
    }

    #[test]
    fn a_sample_solved_as_its_template_stands_as_it_was_sampled() {
        for file in ["template_small_quadruped", "template_large_quadruped"] {
            let t = template(file);
            for index in 0..12 {
                let (_, body) = sample_quadruped(file, &t, 7, index);
                let sampled = quadruped_from_body("sample", &body);
                let mut solved = sampled.clone();
                stand_as_template(&mut solved, &t).unwrap();
                let (Actuation::Legs { standing_pose: a, .. }, Actuation::Legs { standing_pose: b, .. }) =
                    (&sampled.actuation, &solved.actuation)
                else {
                    unreachable!()
                };
                for k in 0..12 {
                    assert!((a[k] - b[k]).abs() < 1e-4, "{file} #{index} joint {k}: sampled {} solved {}", a[k], b[k]);
                }
                assert_eq!(sampled.joints, solved.joints, "a sample's ranges are its template's");
            }
        }
    }

    #[test]
    fn anymal_b_stands_at_its_templates_leg_extension_within_its_templates_ranges() {
        let t = template("template_large_quadruped");
        let path = format!("{}/../robots/anymal_b.ron", env!("CARGO_MANIFEST_DIR"));
        let RobotFile::Quadruped(anymal) =
            crate::config::load::ron_options().from_str::<RobotFile>(&std::fs::read_to_string(path).unwrap()).unwrap()
        else {
            panic!("anymal_b is a quadruped file")
        };
        let mut model = quadruped_from_body("anymal_b", &anymal.body);
        stand_as_template(&mut model, &t).unwrap();
        let Actuation::Legs { standing_pose, .. } = model.actuation else { unreachable!() };
        for leg in 0..4 {
            let (thigh, knee) = (standing_pose[3 * leg + 1], standing_pose[3 * leg + 2]);
            let extension = crate::robot::sample::leg_extension(0.25, 0.314, thigh, knee);
            assert!((extension - 0.727).abs() < 1e-4, "leg {leg}: {extension}");
        }
        assert_eq!(model.joints[2].limits, Some((-2.5, -0.1)), "the file's ±9.42 rad give way to the template's");
    }

    #[test]
    fn a_robot_with_wider_limits_gets_the_templates_and_a_disjoint_range_is_refused() {
        let t = template("template_large_quadruped");
        let mut model = quadruped_from_body("wide", &t.template);
        for joint in &mut model.joints {
            joint.limits = Some((-9.42, 9.42));
        }
        stand_as_template(&mut model, &t).unwrap();
        let reference = quadruped_from_body("template", &t.template);
        assert_eq!(model.joints, reference.joints);

        let mut flipped = quadruped_from_body("flipped", &t.template);
        flipped.joints[2].limits = Some((0.1, 2.5)); // a front knee bending the rear's way
        let e = stand_as_template(&mut flipped, &t).unwrap_err().to_string();
        assert!(e.contains("FL_calf_joint") && e.contains("do not overlap"), "{e}");
    }
}
