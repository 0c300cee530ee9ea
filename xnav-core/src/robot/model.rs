//! `RobotModel`: a simulator-independent description of one concrete robot — links with mass,
//! inertia and collision shapes, joints with axes and limits, actuators, the depth camera and the
//! nominal standing pose. Built from a fixed robot, a template sample or a URDF; turned into
//! rapier bodies by `crate::sim`.

use glam::{DMat3, DQuat, DVec3};
use serde::Serialize;

use crate::config::robot::{
    BaseShape, DepthCamera, DriveModel, JointSpec, QuadrupedBody, RobotKind, VelocityLimits, WheeledBody,
};

/// A rigid transform (f64).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// The origin of the frame [m].
    pub translation: DVec3,
    /// Its orientation.
    pub rotation: DQuat,
}

impl Pose {
    /// No translation, no rotation.
    pub const IDENTITY: Pose = Pose { translation: DVec3::ZERO, rotation: DQuat::IDENTITY };

    /// A translation by `t`.
    pub fn from_translation(t: DVec3) -> Self {
        Self { translation: t, rotation: DQuat::IDENTITY }
    }

    /// A translation by `t` after a rotation by `r`.
    pub fn new(t: DVec3, r: DQuat) -> Self {
        Self { translation: t, rotation: r }
    }

    /// `self ∘ other`: `other` expressed in `self`'s frame, composed.
    pub fn mul(&self, other: &Pose) -> Pose {
        Pose {
            translation: self.translation + self.rotation * other.translation,
            rotation: self.rotation * other.rotation,
        }
    }

    /// The point `p` of this frame in the parent frame.
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.translation + self.rotation * p
    }

    /// The pose of the parent frame in this one.
    pub fn inverse(&self) -> Pose {
        let r = self.rotation.inverse();
        Pose { translation: -(r * self.translation), rotation: r }
    }
}

/// A collision shape in its link's frame. Capsules and cylinders run along their local z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeKind {
    /// A box.
    Box {
        /// Half its size along x, y, z [m].
        half_extents: DVec3,
    },
    /// A sphere.
    Sphere {
        /// [m]
        radius: f64,
    },
    /// A capsule along z.
    Capsule {
        /// Half the length of its cylindrical part [m].
        half_length: f64,
        /// [m]
        radius: f64,
    },
    /// A cylinder along z.
    Cylinder {
        /// Half its height [m].
        half_height: f64,
        /// [m]
        radius: f64,
    },
}

/// A collision shape placed in its link's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// Its geometry.
    pub kind: ShapeKind,
    /// Where it sits in the link's frame.
    pub pose: Pose,
    /// Coulomb friction against the ground and obstacles.
    pub friction: f64,
}

/// Mass, centre of mass and inertia about the centre of mass (link frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProps {
    /// [kg]
    pub mass: f64,
    /// The centre of mass in the link's frame [m].
    pub com: DVec3,
    /// The inertia tensor about the centre of mass [kg·m²].
    pub inertia: DMat3,
}

impl MassProps {
    /// No mass.
    pub const ZERO: MassProps = MassProps { mass: 0.0, com: DVec3::ZERO, inertia: DMat3::ZERO };

    /// A solid primitive of `mass` placed at `pose`.
    pub fn of_shape(kind: &ShapeKind, mass: f64, pose: &Pose) -> Self {
        let diag = match *kind {
            ShapeKind::Box { half_extents: h } => {
                let (x, y, z) = (2.0 * h.x, 2.0 * h.y, 2.0 * h.z);
                DVec3::new(y * y + z * z, x * x + z * z, x * x + y * y) * (mass / 12.0)
            }
            ShapeKind::Sphere { radius } => DVec3::splat(0.4 * mass * radius * radius),
            ShapeKind::Capsule { half_length, radius } | ShapeKind::Cylinder { half_height: half_length, radius } => {
                let l = 2.0 * half_length;
                let side = mass * (3.0 * radius * radius + l * l) / 12.0;
                DVec3::new(side, side, 0.5 * mass * radius * radius)
            }
        };
        let r = DMat3::from_quat(pose.rotation);
        MassProps { mass, com: pose.translation, inertia: r * DMat3::from_diagonal(diag) * r.transpose() }
    }

    /// The combined mass properties of two bodies rigidly joined (parallel-axis theorem).
    pub fn combine(&self, other: &MassProps) -> MassProps {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return MassProps::ZERO;
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |m: &MassProps| {
            let d = m.com - com;
            m.inertia + (DMat3::IDENTITY * d.length_squared() - outer(d, d)) * m.mass
        };
        MassProps { mass, com, inertia: shift(self) + shift(other) }
    }

    /// These mass properties seen from a frame in which their own frame sits at `pose`.
    pub fn transformed(&self, pose: &Pose) -> MassProps {
        let r = DMat3::from_quat(pose.rotation);
        MassProps { mass: self.mass, com: pose.transform_point(self.com), inertia: r * self.inertia * r.transpose() }
    }
}

fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// One rigid link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// The link's name.
    pub name: String,
    /// Its mass properties.
    pub mass: MassProps,
    /// Its collision shapes.
    pub shapes: Vec<Shape>,
}

/// A revolute joint between two links. At q = 0 the child's frame sits at `origin` in the
/// parent's frame; q rotates it about `axis` (child frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The joint's name.
    pub name: String,
    /// The parent link's index.
    pub parent: usize,
    /// The child link's index.
    pub child: usize,
    /// The child frame at q = 0, in the parent's frame.
    pub origin: Pose,
    /// The rotation axis in the child's frame (unit).
    pub axis: DVec3,
    /// Position limits [rad]; `None` for a continuous joint.
    pub limits: Option<(f64, f64)>,
    /// [N·m]
    pub torque_limit: f64,
    /// [rad/s]
    pub velocity_limit: f64,
}

/// The canonical leg order of the 12-d quadruped action: FL, FR, RL, RR × hip, thigh, calf.
pub const LEGS: [&str; 4] = ["FL", "FR", "RL", "RR"];
/// The canonical order of a leg's joints.
pub const LEG_JOINTS: [&str; 3] = ["hip", "thigh", "calf"];

/// How a robot is driven.
#[derive(Debug, Clone, PartialEq)]
// One per robot model; the legs' variant holds its gains and feet inline on purpose.
#[allow(clippy::large_enum_variant)]
pub enum Actuation {
    /// Joint PD position control of the 12 leg joints (in canonical order, `joints[0..12]`).
    Legs {
        /// [N·m/rad]
        kp: f64,
        /// [N·m·s/rad]
        kd: f64,
        /// Target = standing + action_scale × action [rad].
        action_scale: f64,
        /// The standing joint angles, in canonical order [rad].
        standing_pose: [f64; 12],
        /// The foot spheres: link index, centre in that link's frame, radius.
        feet: [(usize, DVec3, f64); 4],
    },
    /// A base driven by a target linear and angular velocity.
    Drive {
        /// Velocity and acceleration limits.
        limits: VelocityLimits,
        /// Differential or skid-steer.
        model: DriveModel,
        /// [m]
        wheel_radius: f64,
        /// Distance between the left and right wheels [m].
        track: f64,
    },
}

/// A concrete robot, ready to be simulated.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// The robot's name.
    pub name: String,
    /// Quadruped or wheeled.
    pub kind: RobotKind,
    /// `links[0]` is the base (trunk or chassis).
    pub links: Vec<Link>,
    /// For quadrupeds: the 12 leg joints in canonical order. Empty for wheeled robots, whose
    /// wheels are part of the base (see `crate::sim`).
    pub joints: Vec<Joint>,
    /// How it is driven.
    pub actuation: Actuation,
    /// The depth camera.
    pub camera: DepthCamera,
}

/// A summary for `robot inspect`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotSummary {
    /// The robot's name.
    pub name: String,
    /// Quadruped or wheeled.
    pub kind: RobotKind,
    /// [kg]
    pub total_mass_kg: f64,
    /// Rigid links.
    pub links: usize,
    /// Joints driven by the policy (0 for wheeled robots).
    pub actuated_joints: usize,
    /// Size of the base link (trunk or chassis with its wheels) along x, y, z [m].
    pub base_length_m: f64,
    /// Size of the base link along y [m].
    pub base_width_m: f64,
    /// Size of the base link along z [m].
    pub base_height_m: f64,
    /// Height of the base origin above flat ground in the nominal pose [m].
    pub nominal_base_height_m: f64,
}

impl RobotModel {
    /// The sum of the links' masses [kg].
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass.mass).sum()
    }

    /// Link poses in the base frame for joint angles `q` (one per joint).
    pub fn forward_kinematics(&self, q: &[f64]) -> Vec<Pose> {
        let mut poses = vec![Pose::IDENTITY; self.links.len()];
        // Joints are listed parent-first in every model this crate builds.
        for (joint, &angle) in self.joints.iter().zip(q) {
            let rotation = DQuat::from_axis_angle(joint.axis.normalize(), angle);
            poses[joint.child] = poses[joint.parent].mul(&joint.origin).mul(&Pose::new(DVec3::ZERO, rotation));
        }
        poses
    }

    /// Where `leg`'s foot centre sits in the base frame at joint angles `q` (canonical order).
    /// Only that leg's chain is composed: a leg's hip joint hangs from the base in every
    /// quadruped this crate builds or imports.
    pub fn foot_position(&self, leg: usize, q: &[f64; 12]) -> DVec3 {
        let Actuation::Legs { feet, .. } = &self.actuation else { return DVec3::ZERO };
        let (foot_link, centre, _) = feet[leg];
        let mut pose = Pose::IDENTITY;
        let leg_joints = 3 * leg..3 * leg + 3;
        for (joint, angle) in self.joints[leg_joints.clone()].iter().zip(&q[leg_joints]) {
            let rotation = DQuat::from_axis_angle(joint.axis.normalize(), *angle);
            pose = pose.mul(&joint.origin).mul(&Pose::new(DVec3::ZERO, rotation));
        }
        if self.joints[3 * leg + 2].child != foot_link {
            return self.forward_kinematics(q)[foot_link].transform_point(centre);
        }
        pose.transform_point(centre)
    }

    /// Sets `leg`'s thigh and calf angles in `q` so that its foot centre comes to `target` in
    /// the base frame's x–z plane (the hip angle stays), by Gauss–Newton from the angles `q`
    /// holds: started at the standing pose it keeps the standing knee direction.
    pub fn place_foot(&self, leg: usize, q: &mut [f64; 12], target: DVec3) {
        const STEP: f64 = 1e-5;
        for _ in 0..4 {
            let p = self.foot_position(leg, q);
            let residual = [target.x - p.x, target.z - p.z];
            if residual[0].hypot(residual[1]) < 1e-5 {
                break;
            }
            let mut jacobian = [[0.0; 2]; 2];
            for (column, k) in [3 * leg + 1, 3 * leg + 2].into_iter().enumerate() {
                let mut shifted = *q;
                shifted[k] += STEP;
                let d = (self.foot_position(leg, &shifted) - p) / STEP;
                jacobian[0][column] = d.x;
                jacobian[1][column] = d.z;
            }
            let det = jacobian[0][0] * jacobian[1][1] - jacobian[0][1] * jacobian[1][0];
            if det.abs() < 1e-9 {
                break; // a straight leg: stay where it is rather than jump
            }
            let d_thigh = (jacobian[1][1] * residual[0] - jacobian[0][1] * residual[1]) / det;
            let d_calf = (jacobian[0][0] * residual[1] - jacobian[1][0] * residual[0]) / det;
            q[3 * leg + 1] += d_thigh.clamp(-0.5, 0.5);
            q[3 * leg + 2] += d_calf.clamp(-0.5, 0.5);
        }
    }

    /// The nominal joint angles (standing pose for quadrupeds).
    pub fn nominal_q(&self) -> Vec<f64> {
        match &self.actuation {
            Actuation::Legs { standing_pose, .. } => standing_pose.to_vec(),
            Actuation::Drive { .. } => Vec::new(),
        }
    }

    /// Height of the base origin above flat ground when the robot rests in its nominal pose.
    pub fn nominal_base_height(&self) -> f64 {
        let poses = self.forward_kinematics(&self.nominal_q());
        let mut lowest = f64::INFINITY;
        for (link, pose) in self.links.iter().zip(&poses) {
            for shape in &link.shapes {
                let world = pose.mul(&shape.pose);
                let bottom = match shape.kind {
                    ShapeKind::Sphere { radius } => world.translation.z - radius,
                    ShapeKind::Box { half_extents: h } => {
                        let mut min = f64::INFINITY;
                        for sx in [-1.0, 1.0] {
                            for sy in [-1.0, 1.0] {
                                for sz in [-1.0, 1.0] {
                                    min = min.min(world.transform_point(h * DVec3::new(sx, sy, sz)).z);
                                }
                            }
                        }
                        min
                    }
                    ShapeKind::Capsule { half_length, radius } => {
                        let a = world.transform_point(DVec3::Z * half_length).z;
                        let b = world.transform_point(-DVec3::Z * half_length).z;
                        a.min(b) - radius
                    }
                    ShapeKind::Cylinder { half_height, radius } => {
                        let axis = world.rotation * DVec3::Z;
                        let radial = radius * (1.0 - axis.z * axis.z).max(0.0).sqrt();
                        world.translation.z - half_height * axis.z.abs() - radial
                    }
                };
                lowest = lowest.min(bottom);
            }
        }
        -lowest
    }

    /// Axis-aligned bounds of the base link's shapes in the base frame.
    pub fn base_bounds(&self) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for shape in &self.links[0].shapes {
            for p in box_corners(shape) {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        (lo, hi)
    }

    /// Half the base's width across its y axis, wheels included [m]: the narrowest gap it fits
    /// through, aligned with it, is twice this.
    pub fn footprint_half_width(&self) -> f64 {
        let (lo, hi) = self.base_bounds();
        0.5 * (hi.y - lo.y)
    }

    /// The radius of the smallest circle about the base's origin that holds its footprint, wheels
    /// included [m]: what turning in place sweeps. A vertical cylinder counts as its circle, not
    /// its bounding square.
    pub fn footprint_circumradius(&self) -> f64 {
        let mut radius = 0.0f64;
        for shape in &self.links[0].shapes {
            let axis = shape.pose.rotation * DVec3::Z;
            if let ShapeKind::Cylinder { radius: r, .. } = shape.kind
                && axis.z.abs() > 1.0 - 1e-9
            {
                radius = radius.max(shape.pose.translation.truncate().length() + r);
                continue;
            }
            for p in box_corners(shape) {
                radius = radius.max(p.truncate().length());
            }
        }
        radius
    }

    /// What `robot inspect` prints.
    pub fn summary(&self) -> RobotSummary {
        let (lo, hi) = self.base_bounds();
        let size = (hi - lo).max(DVec3::ZERO);
        let (length, width, height) = (size.x, size.y, size.z);
        RobotSummary {
            name: self.name.clone(),
            kind: self.kind,
            total_mass_kg: self.total_mass(),
            links: self.links.len(),
            actuated_joints: match self.actuation {
                Actuation::Legs { .. } => self.joints.len(),
                Actuation::Drive { .. } => 2,
            },
            base_length_m: length,
            base_width_m: width,
            base_height_m: height,
            nominal_base_height_m: self.nominal_base_height(),
        }
    }
}

fn shape(kind: ShapeKind, pose: Pose, friction: f64) -> Shape {
    Shape { kind, pose, friction }
}

/// Builds a quadruped from primitives: a box trunk and four hip–thigh–calf legs.
pub fn quadruped_from_body(name: &str, body: &QuadrupedBody) -> RobotModel {
    let trunk_half = DVec3::new(body.trunk.length, body.trunk.width, body.trunk.height) * 0.5;
    let trunk_shape = ShapeKind::Box { half_extents: trunk_half };
    let mut links = vec![Link {
        name: "trunk".into(),
        mass: MassProps::of_shape(&trunk_shape, body.trunk.mass, &Pose::IDENTITY),
        shapes: vec![shape(trunk_shape, Pose::IDENTITY, 0.5)],
    }];
    let mut joints = Vec::new();
    let standing = body.standing_pose.canonical();
    let mut feet = [(0usize, DVec3::ZERO, 0.0); 4];
    let limits = |spec: &JointSpec, rear: bool| spec.rear_limits.filter(|_| rear).unwrap_or(spec.limits);

    for (leg_index, leg) in LEGS.iter().enumerate() {
        let front = leg_index < 2;
        let left = leg_index % 2 == 0;
        let (sx, sy) = (if front { 1.0 } else { -1.0 }, if left { 1.0 } else { -1.0 });
        let hip_link = links.len();
        let hip_shape = ShapeKind::Sphere { radius: body.hip.radius };
        links.push(Link {
            name: format!("{leg}_hip"),
            mass: MassProps::of_shape(&hip_shape, body.hip.mass, &Pose::IDENTITY),
            shapes: vec![shape(hip_shape, Pose::IDENTITY, 0.5)],
        });
        let hip_limits = body.joints.hip.limits;
        let (hip_lo, hip_hi) = if left { (hip_limits.min, hip_limits.max) } else { (-hip_limits.max, -hip_limits.min) };
        joints.push(Joint {
            name: format!("{leg}_hip_joint"),
            parent: 0,
            child: hip_link,
            origin: Pose::from_translation(DVec3::new(
                sx * body.hip_position.x,
                sy * body.hip_position.y,
                body.hip_position.z,
            )),
            axis: DVec3::X,
            limits: Some((hip_lo, hip_hi)),
            torque_limit: body.joints.hip.torque_limit,
            velocity_limit: body.joints.hip.velocity_limit,
        });

        let thigh_link = links.len();
        let thigh_pose = Pose::from_translation(DVec3::new(0.0, 0.0, -0.5 * body.thigh.length));
        let thigh_shape = ShapeKind::Capsule { half_length: 0.5 * body.thigh.length, radius: body.thigh.radius };
        links.push(Link {
            name: format!("{leg}_thigh"),
            mass: MassProps::of_shape(&thigh_shape, body.thigh.mass, &thigh_pose),
            shapes: vec![shape(thigh_shape, thigh_pose, 0.5)],
        });
        let thigh_limits = limits(&body.joints.thigh, !front);
        joints.push(Joint {
            name: format!("{leg}_thigh_joint"),
            parent: hip_link,
            child: thigh_link,
            origin: Pose::from_translation(DVec3::new(
                sx * body.hip.offset.x,
                sy * body.hip.offset.y,
                body.hip.offset.z,
            )),
            axis: DVec3::Y,
            limits: Some((thigh_limits.min, thigh_limits.max)),
            torque_limit: body.joints.thigh.torque_limit,
            velocity_limit: body.joints.thigh.velocity_limit,
        });

        let calf_link = links.len();
        let calf_pose = Pose::from_translation(DVec3::new(0.0, 0.0, -0.5 * body.calf.length));
        let calf_shape = ShapeKind::Capsule { half_length: 0.5 * body.calf.length, radius: body.calf.radius };
        let foot_centre = DVec3::new(0.0, 0.0, -body.calf.length);
        let foot_shape = ShapeKind::Sphere { radius: body.foot.radius };
        let calf_mass = MassProps::of_shape(&calf_shape, body.calf.mass, &calf_pose).combine(&MassProps::of_shape(
            &foot_shape,
            body.foot.mass,
            &Pose::from_translation(foot_centre),
        ));
        links.push(Link {
            name: format!("{leg}_calf"),
            mass: calf_mass,
            shapes: vec![
                shape(calf_shape, calf_pose, 0.5),
                shape(foot_shape, Pose::from_translation(foot_centre), body.foot.friction),
            ],
        });
        let calf_limits = limits(&body.joints.calf, !front);
        joints.push(Joint {
            name: format!("{leg}_calf_joint"),
            parent: thigh_link,
            child: calf_link,
            origin: Pose::from_translation(DVec3::new(0.0, 0.0, -body.thigh.length)),
            axis: DVec3::Y,
            limits: Some((calf_limits.min, calf_limits.max)),
            torque_limit: body.joints.calf.torque_limit,
            velocity_limit: body.joints.calf.velocity_limit,
        });

        feet[leg_index] = (calf_link, foot_centre, body.foot.radius);
    }

    RobotModel {
        name: name.to_string(),
        kind: RobotKind::Quadruped,
        links,
        joints,
        actuation: Actuation::Legs {
            kp: body.pd_gains.kp,
            kd: body.pd_gains.kd,
            action_scale: body.action_scale,
            standing_pose: standing,
            feet,
        },
        camera: body.camera.clone(),
    }
}

/// Builds a wheeled robot from primitives: one rigid base carrying the chassis shape, the wheels
/// and the casters (wheels and casters are the contact points; see `crate::sim` for the drive).
pub fn wheeled_from_body(name: &str, body: &WheeledBody) -> RobotModel {
    let b = &body.base;
    let chassis = match b.shape {
        BaseShape::Box => ShapeKind::Box { half_extents: DVec3::new(b.length, b.width, b.height) * 0.5 },
        BaseShape::Cylinder => ShapeKind::Cylinder { half_height: 0.5 * b.height, radius: 0.5 * b.length },
    };
    let base_centre_height = b.ground_clearance + 0.5 * b.height;
    let mut mass = MassProps::of_shape(&chassis, b.mass, &Pose::IDENTITY);
    let mut shapes = vec![shape(chassis, Pose::IDENTITY, 0.5)];

    let w = &body.wheels;
    let wheel_z = w.radius - base_centre_height;
    let axles: Vec<f64> = if w.pairs == 2 {
        vec![w.x_offset + 0.5 * w.wheelbase, w.x_offset - 0.5 * w.wheelbase]
    } else {
        vec![w.x_offset]
    };
    // A wheel is a cylinder whose axis is the robot's y axis.
    let wheel_rotation = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    for &x in &axles {
        for side in [1.0, -1.0] {
            let pose = Pose::new(DVec3::new(x, side * 0.5 * w.track, wheel_z), wheel_rotation);
            let kind = ShapeKind::Cylinder { half_height: 0.5 * w.width, radius: w.radius };
            mass = mass.combine(&MassProps::of_shape(&kind, w.mass, &pose));
            shapes.push(shape(kind, pose, 0.0));
        }
    }
    for caster in &body.casters {
        let pose = Pose::from_translation(DVec3::new(caster.position.x, caster.position.y, caster.position.z));
        let kind = ShapeKind::Sphere { radius: caster.radius };
        mass = mass.combine(&MassProps::of_shape(&kind, caster.mass, &pose));
        shapes.push(shape(kind, pose, 0.0));
    }
    RobotModel {
        name: name.to_string(),
        kind: RobotKind::Wheeled,
        links: vec![Link { name: "base".into(), mass, shapes }],
        joints: Vec::new(),
        actuation: Actuation::Drive { limits: body.limits, model: body.drive, wheel_radius: w.radius, track: w.track },
        camera: body.camera.clone(),
    }
}

/// The eight corners of a shape's local bounding box, in its link's frame.
fn box_corners(shape: &Shape) -> impl Iterator<Item = DVec3> + '_ {
    let half = match shape.kind {
        ShapeKind::Box { half_extents } => half_extents,
        ShapeKind::Sphere { radius } => DVec3::splat(radius),
        ShapeKind::Capsule { half_length, radius } => DVec3::new(radius, radius, half_length + radius),
        ShapeKind::Cylinder { half_height, radius } => DVec3::new(radius, radius, half_height),
    };
    [-1.0, 1.0].into_iter().flat_map(move |sx| {
        [-1.0, 1.0].into_iter().flat_map(move |sy| {
            [-1.0, 1.0].into_iter().map(move |sz| shape.pose.transform_point(half * DVec3::new(sx, sy, sz)))
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_inertia_and_parallel_axis() {
        let kind = ShapeKind::Box { half_extents: DVec3::new(0.5, 0.5, 0.5) };
        let a = MassProps::of_shape(&kind, 6.0, &Pose::IDENTITY);
        assert!((a.inertia.x_axis.x - 1.0).abs() < 1e-12, "a 1 m cube of 6 kg has I = 6/12·2 = 1");
        let b = MassProps::of_shape(&kind, 6.0, &Pose::from_translation(DVec3::new(2.0, 0.0, 0.0)));
        let both = a.combine(&b);
        assert_eq!(both.mass, 12.0);
        assert!((both.com - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12);
        // About z through the joint COM: 2 × (1 + 6 × 1²) = 14.
        assert!((both.inertia.z_axis.z - 14.0).abs() < 1e-12);
        assert!((both.inertia.x_axis.x - 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_rotated_cylinder_swaps_its_axes() {
        let kind = ShapeKind::Cylinder { half_height: 0.5, radius: 0.1 };
        let upright = MassProps::of_shape(&kind, 1.0, &Pose::IDENTITY);
        let lying = MassProps::of_shape(
            &kind,
            1.0,
            &Pose::new(DVec3::ZERO, DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2)),
        );
        assert!((upright.inertia.z_axis.z - lying.inertia.y_axis.y).abs() < 1e-12);
    }

    #[test]
    fn pose_composition_and_inverse() {
        let a = Pose::new(DVec3::new(1.0, 2.0, 3.0), DQuat::from_rotation_z(0.7));
        let p = DVec3::new(-0.3, 0.4, 2.0);
        let back = a.inverse().transform_point(a.transform_point(p));
        assert!((back - p).length() < 1e-12);
        let id = a.mul(&a.inverse());
        assert!(id.translation.length() < 1e-12);
    }
}
