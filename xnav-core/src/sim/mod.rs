//! The only home of rapier3d: robots and scenes turned into physics, stepped at the control rate.
//!
//! World frame: z up, gravity −9.81 m/s² along z. One [`RobotSim`] holds one world with one
//! robot; environments run in parallel as separate worlds (one per thread), which scales almost
//! linearly, while rapier's in-world parallelism gains nothing for a 13-body robot.
//!
//! - Quadrupeds are multibodies (reduced coordinates): 13 links, 12 revolute joints with
//!   force-based PD motors (`τ = kp (q* − q) − kd q̇`, gains in N·m/rad, torque limits enforced
//!   by the motor's maximum force) and joint limits. See docs/performance.md for why multibody.
//! - Wheeled robots are one rigid body resting on frictionless wheel and caster shapes, moved by
//!   a base velocity servo: forces in the base frame make its forward and yaw velocity follow the
//!   commanded ones through the robot's acceleration limits and cancel sideways slip, as a
//!   diff-drive or skid-steer controller does on a real robot. This is the documented
//!   equivalent of wheel contacts: tracking follows the robot file's limits, obstacles still stop
//!   the robot through contacts, and a skid-steer robot needs no tyre-slip model.

use glam::{DQuat, DVec3};
use rapier3d::prelude::*;

use crate::config::experiment::{JointModel, JointPd, Simulation};
use crate::config::robot::RobotKind;
use crate::robot::model::{Actuation, Pose as ModelPose, RobotModel, ShapeKind};

/// What a collider is, stored in its `user_data`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Role {
    /// The terrain.
    Ground = 0,
    /// An obstacle, a wall or furniture.
    Obstacle = 1,
    /// The trunk or chassis: its contacts with obstacles are the undesired collisions.
    Base = 2,
    /// A hip, thigh or calf.
    Limb = 3,
    /// A foot.
    Foot = 4,
}

impl Role {
    fn of(collider: &Collider) -> Role {
        match collider.user_data as u8 {
            0 => Role::Ground,
            1 => Role::Obstacle,
            2 => Role::Base,
            3 => Role::Limb,
            _ => Role::Foot,
        }
    }
}

const ROBOT_GROUP: Group = Group::GROUP_1;
const WORLD_GROUP: Group = Group::GROUP_2;

fn robot_groups() -> InteractionGroups {
    InteractionGroups::new(ROBOT_GROUP, WORLD_GROUP, InteractionTestMode::And)
}

fn world_groups() -> InteractionGroups {
    InteractionGroups::new(WORLD_GROUP, ROBOT_GROUP, InteractionTestMode::And)
}

fn v3(v: DVec3) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

fn q4(q: DQuat) -> Rotation {
    Rotation::from_xyzw(q.x as f32, q.y as f32, q.z as f32, q.w as f32).normalize()
}

fn pose(p: &ModelPose) -> Pose {
    Pose::from_parts(v3(p.translation), q4(p.rotation))
}

fn collider_of(kind: &ShapeKind, local: &ModelPose, friction: f64, role: Role) -> ColliderBuilder {
    // rapier's capsules and cylinders run along y; ours along z.
    let along_z = ModelPose::new(glam::DVec3::ZERO, DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2));
    let (builder, local) = match *kind {
        ShapeKind::Box { half_extents: h } => (ColliderBuilder::cuboid(h.x as f32, h.y as f32, h.z as f32), *local),
        ShapeKind::Sphere { radius } => (ColliderBuilder::ball(radius as f32), *local),
        ShapeKind::Capsule { half_length, radius } => {
            (ColliderBuilder::capsule_y(half_length as f32, radius as f32), local.mul(&along_z))
        }
        ShapeKind::Cylinder { half_height, radius } => {
            (ColliderBuilder::cylinder(half_height as f32, radius as f32), local.mul(&along_z))
        }
    };
    builder
        .position(pose(&local))
        .density(0.0)
        .friction(friction as f32)
        .friction_combine_rule(CoefficientCombineRule::Multiply)
        .collision_groups(robot_groups())
        .user_data(role as u128)
}

/// A flat ground: its top face is z = 0.
pub fn add_ground_plane(world: &mut PhysicsWorld, half_size: f32) -> ColliderHandle {
    let body = world.insert_body(RigidBodyBuilder::fixed());
    let collider = ColliderBuilder::cuboid(half_size, half_size, 0.5)
        .translation(Vector::new(0.0, 0.0, -0.5))
        .friction(1.0)
        .collision_groups(world_groups())
        .user_data(Role::Ground as u128);
    world.colliders.insert_with_parent(collider, body, &mut world.bodies)
}

/// A new world with xnav's gravity and rates (`physics_dt`; the decimation is applied by
/// [`RobotSim::step`]).
pub fn new_world(settings: &Simulation) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = settings.physics_dt as f32;
    world.integration_parameters.num_solver_iterations = settings.solver_iterations as usize;
    world.integration_parameters.num_internal_pgs_iterations = settings.internal_pgs_iterations as usize;
    world.integration_parameters.num_internal_stabilization_iterations =
        settings.internal_stabilization_iterations as usize;
    world.integration_parameters.multibody_mass_matrix_once_per_step = settings.mass_matrix_once_per_step;
    world
}

/// The 12 leg joints, as multibody links or as impulse joints between free bodies.
#[derive(Debug, Clone)]
enum Chain {
    Multibody(Vec<MultibodyJointHandle>),
    /// Joint handles, with the parent and child bodies and the joint frames' rotations in them.
    Impulse(Vec<(ImpulseJointHandle, RigidBodyHandle, RigidBodyHandle, Rotation, Rotation)>),
}

#[derive(Debug, Clone)]
struct LegState {
    chain: Chain,
    /// The multibody's own implicit joint springs hold the targets (else rapier's motors do).
    implicit_pd: bool,
    targets: [f64; 12],
    kp: f64,
    kd: f64,
    torque_limits: [f64; 12],
    foot_colliders: [ColliderHandle; 4],
}

#[derive(Debug, Clone)]
struct DriveState {
    body: RigidBodyHandle,
    command: [f64; 2],
    reference: [f64; 2],
    limits: crate::config::robot::VelocityLimits,
    mass: f64,
    yaw_inertia: f64,
}

#[derive(Debug, Clone)]
enum Actuators {
    Legs(LegState),
    Drive(DriveState),
}

/// One robot in one world.
pub struct RobotSim {
    /// The physics world: the robot, the ground and the obstacles.
    pub world: PhysicsWorld,
    /// The robot it simulates.
    pub model: RobotModel,
    base: RigidBodyHandle,
    base_colliders: Vec<ColliderHandle>,
    actuators: Actuators,
    decimation: u32,
    control_dt: f64,
    /// A shove's force is on the trunk for this control step ([`RobotSim::shove`]).
    shoved: bool,
}

/// A revolute multibody joint's one free axis (AngX) in rapier's 6-DoF spatial layout.
const SPRING_AXIS: usize = 3;

/// Moves each implicit joint spring's rest angle to the target, but no further from the joint's
/// angle than its torque limit allows (|kp (rest − q)| ≤ τ_max): a spring has no force bound of
/// its own, and the motor variant clamps inside the solver.
fn clamp_springs(world: &mut PhysicsWorld, legs: &LegState) {
    let Chain::Multibody(joints) = &legs.chain else { return };
    let Some((mb, _)) = world.multibody_joints.get_mut(joints[0]) else { return };
    for k in 0..12 {
        let Some(link) = mb.link_mut(k + 1) else { continue };
        let q = f64::from(link.joint.coords()[SPRING_AXIS]);
        let reach = legs.torque_limits[k] / legs.kp.max(1e-9);
        let rest = legs.targets[k].clamp(q - reach, q + reach);
        link.joint.set_spring(SPRING_AXIS, legs.kp as f32, rest as f32);
    }
}

/// The velocity servo's time constant [s]: how fast the base force closes a velocity error.
const SERVO_TIME_CONSTANT: f64 = 0.02;

impl RobotSim {
    /// Spawns `model` in `world` with its base at (x, y), heading `yaw` [rad], resting on flat
    /// ground at z = `ground_z` in its nominal pose.
    pub fn spawn(
        mut world: PhysicsWorld,
        model: RobotModel,
        settings: &Simulation,
        x: f64,
        y: f64,
        ground_z: f64,
        yaw: f64,
    ) -> Self {
        let height = model.nominal_base_height() + ground_z + 0.005;
        let base_pose = ModelPose::new(DVec3::new(x, y, height), DQuat::from_rotation_z(yaw));
        // Multibody links are placed at q = 0 (insertion resets them there) and then moved to the
        // standing pose; impulse-joint bodies are placed at the standing pose directly.
        let placement_q = match settings.joints {
            JointModel::Multibody => vec![0.0; model.joints.len()],
            JointModel::Impulse => model.nominal_q(),
        };
        let zero_poses = model.forward_kinematics(&placement_q);
        let mut bodies = Vec::with_capacity(model.links.len());
        let mut base_colliders = Vec::new();
        let mut foot_colliders = Vec::new();
        let feet: Vec<(usize, DVec3)> = match &model.actuation {
            Actuation::Legs { feet, .. } => feet.iter().map(|(l, c, _)| (*l, *c)).collect(),
            Actuation::Drive { .. } => Vec::new(),
        };
        for (i, link) in model.links.iter().enumerate() {
            let world_pose = base_pose.mul(&zero_poses[i]);
            let m = &link.mass;
            let inertia = Matrix::from_cols(v3(m.inertia.x_axis), v3(m.inertia.y_axis), v3(m.inertia.z_axis));
            let props = MassProperties::with_inertia_matrix(v3(m.com), m.mass.max(1e-4) as f32, inertia);
            let body = world.insert_body(
                RigidBodyBuilder::dynamic().pose(pose(&world_pose)).can_sleep(false).additional_mass_properties(props),
            );
            for shape in &link.shapes {
                let is_foot = feet.iter().any(|(l, c)| *l == i && (shape.pose.translation - *c).length() < 1e-6)
                    && matches!(shape.kind, ShapeKind::Sphere { .. });
                let role = if i == 0 {
                    Role::Base
                } else if is_foot {
                    Role::Foot
                } else {
                    Role::Limb
                };
                let handle = world.colliders.insert_with_parent(
                    collider_of(&shape.kind, &shape.pose, shape.friction, role),
                    body,
                    &mut world.bodies,
                );
                if i == 0 {
                    base_colliders.push(handle);
                }
                if is_foot {
                    foot_colliders.push(handle);
                }
            }
            bodies.push(body);
        }

        let actuators = match &model.actuation {
            Actuation::Legs { kp, kd, standing_pose, .. } => {
                let implicit_pd =
                    settings.joint_pd == JointPd::ImplicitSpring && settings.joints == JointModel::Multibody;
                let mut multibody = Vec::with_capacity(model.joints.len());
                let mut impulse = Vec::with_capacity(model.joints.len());
                let mut torque_limits = [0.0; 12];
                for (k, joint) in model.joints.iter().enumerate() {
                    let axis = joint.axis.normalize();
                    let align = DQuat::from_rotation_arc(DVec3::X, axis);
                    let frame1 = ModelPose::new(joint.origin.translation, joint.origin.rotation * align);
                    let frame2 = ModelPose::new(DVec3::ZERO, align);
                    let mut builder = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                        .local_frame1(pose(&frame1))
                        .local_frame2(pose(&frame2))
                        .contacts_enabled(false);
                    if !implicit_pd {
                        builder = builder
                            .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                            .motor_position(JointAxis::AngX, standing_pose[k] as f32, *kp as f32, *kd as f32)
                            .motor_max_force(JointAxis::AngX, joint.torque_limit as f32);
                    }
                    if let Some((lo, hi)) = joint.limits {
                        builder = builder.limits(JointAxis::AngX, [lo as f32, hi as f32]);
                    }
                    match settings.joints {
                        JointModel::Multibody => multibody.push(
                            world
                                .insert_multibody_joint(bodies[joint.parent], bodies[joint.child], builder.build())
                                .expect("a robot's joints form a tree"),
                        ),
                        JointModel::Impulse => {
                            let (p, c) = (bodies[joint.parent], bodies[joint.child]);
                            let handle = world.insert_impulse_joint(p, c, builder.build());
                            impulse.push((handle, p, c, q4(frame1.rotation), q4(frame2.rotation)));
                        }
                    }
                    torque_limits[k] = joint.torque_limit;
                }
                // Multibody insertion resets joints to q = 0: move them to the standing pose.
                if let Some(first) = multibody.first()
                    && let Some((mb, _)) = world.multibody_joints.get_mut(*first)
                {
                    for (k, angle) in standing_pose.iter().enumerate().take(multibody.len()) {
                        if let Some(link) = mb.link_mut(k + 1) {
                            link.joint.apply_displacement(&[*angle as f32]);
                            if implicit_pd {
                                link.joint.set_spring(SPRING_AXIS, *kp as f32, *angle as f32);
                            }
                        }
                    }
                    // Armature, and the PD law's damping as the joint's own (implicit) damping on
                    // top of rapier's default 0.1 N·m·s/rad, which the motor variant also keeps.
                    for k in 0..multibody.len() {
                        let Some(dof) = mb.link(k + 1).map(|l| l.assembly_id()) else { continue };
                        mb.armature_mut()[dof] += settings.armature as f32;
                        if implicit_pd {
                            mb.damping_mut()[dof] += *kd as f32;
                        }
                    }
                    mb.forward_kinematics(&world.bodies, true);
                    mb.update_rigid_bodies(&mut world.bodies, true);
                }
                Actuators::Legs(LegState {
                    chain: if multibody.is_empty() { Chain::Impulse(impulse) } else { Chain::Multibody(multibody) },
                    implicit_pd,
                    targets: *standing_pose,
                    kp: *kp,
                    kd: *kd,
                    torque_limits,
                    foot_colliders: foot_colliders.try_into().unwrap_or_else(|_| panic!("a quadruped has four feet")),
                })
            }
            Actuation::Drive { limits, .. } => {
                let m = &model.links[0].mass;
                Actuators::Drive(DriveState {
                    body: bodies[0],
                    command: [0.0; 2],
                    reference: [0.0; 2],
                    limits: *limits,
                    mass: m.mass,
                    yaw_inertia: m.inertia.z_axis.z,
                })
            }
        };
        let settings_control_dt = settings.control_dt();
        let mut sim = Self {
            world,
            model,
            base: bodies[0],
            base_colliders,
            actuators,
            decimation: settings.decimation,
            control_dt: settings_control_dt,
            shoved: false,
        };
        sim.check_link_order();
        sim
    }

    /// Multibody link ids must follow the model's joint order (link k + 1 = child of joint k).
    fn check_link_order(&mut self) {
        if let Actuators::Legs(LegState { chain: Chain::Multibody(joints), .. }) = &self.actuators {
            for (k, handle) in joints.iter().enumerate() {
                let (_, link_id) = self.world.multibody_joints.get(*handle).expect("joint exists");
                assert_eq!(link_id, k + 1, "multibody links are numbered in joint order");
            }
        }
    }

    /// Quadruped or wheeled.
    pub fn kind(&self) -> RobotKind {
        self.model.kind
    }

    /// Control step [s].
    pub fn control_dt(&self) -> f64 {
        self.control_dt
    }

    /// Joint position targets [rad] for the 12 leg joints (canonical order).
    pub fn set_joint_targets(&mut self, targets: &[f64; 12]) {
        if let Actuators::Legs(legs) = &mut self.actuators {
            legs.targets = *targets;
            let (kp, kd) = (legs.kp as f32, legs.kd as f32);
            match &legs.chain {
                // The springs' rest angles follow the targets at each physics step (`step`).
                Chain::Multibody(_) if legs.implicit_pd => {}
                Chain::Multibody(joints) => {
                    if let Some((mb, _)) = self.world.multibody_joints.get_mut(joints[0]) {
                        for (k, target) in targets.iter().enumerate().take(12) {
                            if let Some(link) = mb.link_mut(k + 1) {
                                link.joint.data.set_motor_position(JointAxis::AngX, *target as f32, kp, kd);
                            }
                        }
                    }
                }
                Chain::Impulse(joints) => {
                    for (k, (handle, ..)) in joints.iter().enumerate() {
                        if let Some(j) = self.world.impulse_joints.get_mut(*handle, false) {
                            j.data.set_motor_position(JointAxis::AngX, targets[k] as f32, kp, kd);
                        }
                    }
                }
            }
        }
    }

    /// Target forward [m/s] and yaw [rad/s] velocity of a wheeled robot, clamped to its limits.
    pub fn set_velocity_command(&mut self, linear: f64, angular: f64) {
        if let Actuators::Drive(drive) = &mut self.actuators {
            drive.command = [
                linear.clamp(-drive.limits.linear, drive.limits.linear),
                angular.clamp(-drive.limits.angular, drive.limits.angular),
            ];
        }
    }

    /// Advances one control step: `decimation` physics steps.
    pub fn step(&mut self) {
        let dt = f64::from(self.world.integration_parameters.dt);
        for _ in 0..self.decimation {
            match &mut self.actuators {
                Actuators::Drive(drive) => drive_servo(&mut self.world.bodies, drive, dt),
                Actuators::Legs(legs) if legs.implicit_pd => clamp_springs(&mut self.world, legs),
                Actuators::Legs(_) => {}
            }
            self.world.step();
        }
        if std::mem::take(&mut self.shoved) {
            self.world.bodies[self.base].reset_forces(true);
        }
    }

    /// Shoves a legged robot: for the next control step a force on the trunk that would change
    /// the whole robot's planar velocity by `delta` [m/s, world frame] if nothing resisted
    /// (legged_gym sets the trunk's velocity instead; a multibody's root velocity is the
    /// solver's, so a force stands in for it). The feet's friction takes part of it.
    pub fn shove(&mut self, delta: (f64, f64)) {
        let force = self.model.total_mass() / self.control_dt * DVec3::new(delta.0, delta.1, 0.0);
        self.world.bodies[self.base].add_force(v3(force), true);
        self.shoved = true;
    }

    /// [`RobotSim::step`], then a check that the state is still physical. A panic inside the
    /// physics engine (rapier clamps a motor impulse with a NaN bound when a link's mass is near
    /// zero) and a non-finite or impossibly fast state are both a [`Divergence`]; after one the
    /// simulation is not to be stepped again (episodes rebuild it).
    pub fn try_step(&mut self) -> Result<(), Divergence> {
        quiet_panics(|| self.step()).map_err(|PanicMessage(why)| Divergence::EnginePanicked(why))?;
        self.divergence().map_or(Ok(()), Err)
    }

    /// Why the state is not physical, if it is not: a non-finite base pose or velocity, or a
    /// speed beyond [`MAX_BASE_SPEED_MPS`], [`MAX_BASE_ANGULAR_SPEED`] or [`MAX_JOINT_SPEED`].
    pub fn divergence(&self) -> Option<Divergence> {
        let body = &self.world.bodies[self.base];
        let (t, v, w) = (body.translation(), body.linvel(), body.angvel());
        let finite = [t.x, t.y, t.z, v.x, v.y, v.z, w.x, w.y, w.z].iter().all(|x| x.is_finite());
        if !finite {
            return Some(Divergence::NonFinite);
        }
        let speed = f64::from(v.length());
        if speed > MAX_BASE_SPEED_MPS {
            return Some(Divergence::TooFast { what: "base", speed, bound: MAX_BASE_SPEED_MPS });
        }
        let spin = f64::from(w.length());
        if spin > MAX_BASE_ANGULAR_SPEED {
            return Some(Divergence::TooFast { what: "base rotation", speed: spin, bound: MAX_BASE_ANGULAR_SPEED });
        }
        if let Some((q, qd)) = self.joint_state() {
            if !q.iter().chain(&qd).all(|x| x.is_finite()) {
                return Some(Divergence::NonFinite);
            }
            let fastest = qd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if fastest > MAX_JOINT_SPEED {
                return Some(Divergence::TooFast { what: "joint", speed: fastest, bound: MAX_JOINT_SPEED });
            }
        }
        None
    }

    /// Base position in the world [m].
    pub fn base_position(&self) -> DVec3 {
        let t = self.world.bodies[self.base].translation();
        DVec3::new(f64::from(t.x), f64::from(t.y), f64::from(t.z))
    }

    /// Base orientation in the world.
    pub fn base_rotation(&self) -> DQuat {
        let r = self.world.bodies[self.base].rotation();
        DQuat::from_xyzw(f64::from(r.x), f64::from(r.y), f64::from(r.z), f64::from(r.w))
    }

    /// Base linear velocity in the base frame [m/s].
    pub fn base_linear_velocity(&self) -> DVec3 {
        let v = self.world.bodies[self.base].linvel();
        self.base_rotation().inverse() * DVec3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
    }

    /// Base angular velocity in the base frame [rad/s].
    pub fn base_angular_velocity(&self) -> DVec3 {
        let w = self.world.bodies[self.base].angvel();
        self.base_rotation().inverse() * DVec3::new(f64::from(w.x), f64::from(w.y), f64::from(w.z))
    }

    /// Gravity's direction in the base frame (unit vector; (0, 0, −1) when level).
    pub fn projected_gravity(&self) -> DVec3 {
        self.base_rotation().inverse() * DVec3::new(0.0, 0.0, -1.0)
    }

    /// Joint angles [rad] and velocities [rad/s] of the 12 leg joints.
    pub fn joint_state(&self) -> Option<([f64; 12], [f64; 12])> {
        let Actuators::Legs(legs) = &self.actuators else { return None };
        let mut q = [0.0; 12];
        let mut qd = [0.0; 12];
        match &legs.chain {
            Chain::Multibody(joints) => {
                let (mb, _) = self.world.multibody_joints.get(joints[0])?;
                for k in 0..12 {
                    let link = mb.link(k + 1)?;
                    q[k] = f64::from(link.joint().coords()[3]);
                    qd[k] = f64::from(mb.joint_velocity(link)[0]);
                }
            }
            Chain::Impulse(joints) => {
                for (k, (_, parent, child, frame1, frame2)) in joints.iter().enumerate() {
                    let (b1, b2) = (&self.world.bodies[*parent], &self.world.bodies[*child]);
                    let r1 = *b1.rotation() * *frame1;
                    let r2 = *b2.rotation() * *frame2;
                    let err = r1.inverse() * r2;
                    let half = err.x.clamp(-1.0, 1.0).asin() * 2.0;
                    q[k] = f64::from(if r1.dot(r2) < 0.0 { -half } else { half });
                    let axis = r1 * Vector::X;
                    qd[k] = f64::from((b2.angvel() - b1.angvel()).dot(axis));
                }
            }
        }
        Some((q, qd))
    }

    /// The PD torques [N·m] the motors apply for the current state and targets, clamped to the
    /// torque limits.
    pub fn joint_torques(&self) -> Option<[f64; 12]> {
        let Actuators::Legs(legs) = &self.actuators else { return None };
        let (q, qd) = self.joint_state()?;
        let mut tau = [0.0; 12];
        for k in 0..12 {
            let raw = legs.kp * (legs.targets[k] - q[k]) - legs.kd * qd[k];
            tau[k] = raw.clamp(-legs.torque_limits[k], legs.torque_limits[k]);
        }
        Some(tau)
    }

    fn touching(&self, collider: ColliderHandle, roles: &[Role]) -> bool {
        self.world.narrow_phase.contact_pairs_with(collider).any(|pair| {
            let other = if pair.collider1 == collider { pair.collider2 } else { pair.collider1 };
            pair.has_any_active_contact()
                && self.world.colliders.get(other).is_some_and(|c| roles.contains(&Role::of(c)))
        })
    }

    /// Whether the trunk/base touches the ground.
    pub fn base_touches_ground(&self) -> bool {
        self.base_colliders
            .iter()
            .filter(|c| self.world.colliders.get(**c).is_some_and(|col| col.friction() > 0.0))
            .any(|c| self.touching(*c, &[Role::Ground]))
    }

    /// Whether the trunk/base touches an obstacle (an undesired collision).
    pub fn base_touches_obstacle(&self) -> bool {
        self.base_colliders.iter().any(|c| self.touching(*c, &[Role::Obstacle]))
    }

    /// Ground contact of each foot (FL, FR, RL, RR).
    pub fn foot_contacts(&self) -> Option<[bool; 4]> {
        let Actuators::Legs(legs) = &self.actuators else { return None };
        Some(legs.foot_colliders.map(|c| self.touching(c, &[Role::Ground, Role::Obstacle])))
    }
}

/// One physics step of the base velocity servo (see the module docs).
fn drive_servo(bodies: &mut RigidBodySet, drive: &mut DriveState, dt: f64) {
    let limits = drive.limits;
    let step_toward = |current: f64, target: f64, rate: f64| current + (target - current).clamp(-rate * dt, rate * dt);
    drive.reference[0] = step_toward(drive.reference[0], drive.command[0], limits.linear_acceleration);
    drive.reference[1] = step_toward(drive.reference[1], drive.command[1], limits.angular_acceleration);

    let body = &mut bodies[drive.body];
    let r = body.rotation();
    let rotation = DQuat::from_xyzw(f64::from(r.x), f64::from(r.y), f64::from(r.z), f64::from(r.w));
    let v = body.linvel();
    let w = body.angvel();
    let v_world = DVec3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z));
    let forward = rotation * DVec3::X;
    let up = rotation * DVec3::Z;
    let flat_forward = DVec3::new(forward.x, forward.y, 0.0).normalize_or_zero();
    let flat_left = DVec3::Z.cross(flat_forward);
    let v_forward = v_world.dot(flat_forward);
    let v_side = v_world.dot(flat_left);
    let yaw_rate = DVec3::new(f64::from(w.x), f64::from(w.y), f64::from(w.z)).dot(up);

    // The servo's authority: enough to follow the reference ramp and reject disturbances, but
    // bounded, so an obstacle stops the robot instead of being pushed through.
    let linear_cap = 2.0 * limits.linear_acceleration + 2.0;
    let angular_cap = 2.0 * limits.angular_acceleration + 2.0;
    let a_forward = ((drive.reference[0] - v_forward) / SERVO_TIME_CONSTANT).clamp(-linear_cap, linear_cap);
    let a_side = (-v_side / SERVO_TIME_CONSTANT).clamp(-linear_cap, linear_cap);
    let alpha = ((drive.reference[1] - yaw_rate) / SERVO_TIME_CONSTANT).clamp(-angular_cap, angular_cap);
    let force = (flat_forward * a_forward + flat_left * a_side) * drive.mass;
    let torque = up * alpha * drive.yaw_inertia;
    body.reset_forces(false);
    body.reset_torques(false);
    body.add_force(v3(force), false);
    body.add_torque(v3(torque), false);
}

/// Bounds no robot of this benchmark approaches (the fastest drives at 2 m/s; a fall from a
/// metre reaches 4.4 m/s): beyond them the solver has blown up, and the episode ends as
/// `diverged`.
pub const MAX_BASE_SPEED_MPS: f64 = 50.0;
/// [rad/s]
pub const MAX_BASE_ANGULAR_SPEED: f64 = 200.0;
/// [rad/s]; the shipped robots' joint velocity limits are 15–30 rad/s.
pub const MAX_JOINT_SPEED: f64 = 1000.0;

/// How a simulation left physical behaviour.
#[derive(Debug, Clone, PartialEq)]
pub enum Divergence {
    /// rapier panicked during a step (its message).
    EnginePanicked(String),
    /// A position or velocity became NaN or infinite.
    NonFinite,
    /// Something moved faster than anything physical here.
    TooFast {
        /// What: `base`, `base rotation` or `joint`.
        what: &'static str,
        /// Its speed [m/s or rad/s].
        speed: f64,
        /// The bound it passed.
        bound: f64,
    },
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Divergence::EnginePanicked(why) => write!(f, "the physics engine failed: {why}"),
            Divergence::NonFinite => write!(f, "the state became non-finite"),
            Divergence::TooFast { what, speed, bound } => {
                write!(f, "{what} speed {speed:.3e} beyond the bound {bound}")
            }
        }
    }
}

thread_local! {
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// The message of a panic caught by [`quiet_panics`].
struct PanicMessage(String);

/// Runs `f`, returning a panic inside it as its message, unprinted: a diverged episode is an
/// outcome, not a crash report. Other panics print through the hook that was there before.
fn quiet_panics<T>(f: impl FnOnce() -> T) -> Result<T, PanicMessage> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(std::cell::Cell::get) {
                previous(info);
            }
        }));
    });
    QUIET.with(|q| q.set(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    QUIET.with(|q| q.set(false));
    result.map_err(|e| {
        PanicMessage(
            e.downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| e.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".into()),
        )
    })
}

pub mod bench;
pub mod checks;
pub mod scene;
pub mod sensors;
