//! Robot files (`robots/*.ron`). Three ways to declare a robot: a randomization *template*
//! (Table I), a *fixed* robot with measured dimensions, or a robot backed by a *URDF* file.
//! Frames follow ROS: x forward, y left, z up. All values SI (m, kg, rad, N·m, rad/s, m/s).

use serde::{Deserialize, Serialize};

use super::common::{Range, Vec3};
use super::validate::{Validate, Validator};

/// The top level of a robot file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
// Read once per robot: boxing the large variant would only make the RON mirror less direct.
#[allow(clippy::large_enum_variant)]
pub enum RobotFile {
    /// Randomized quadrupeds around a template robot (Table I, eq. 2).
    QuadrupedTemplate(QuadrupedTemplate),
    /// Randomized wheeled robots around a template robot (Table I).
    WheeledTemplate(WheeledTemplate),
    /// A fixed quadruped built from primitives.
    Quadruped(FixedQuadruped),
    /// A fixed wheeled robot built from primitives.
    Wheeled(FixedWheeled),
    /// A robot whose links and joints come from a URDF file.
    Urdf(UrdfRobot),
}

/// How a robot moves, which decides its action space and inference strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotKind {
    Quadruped,
    Wheeled,
}

/// The three expert groups of Section IV.A.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum RobotGroup {
    /// Quadrupeds within 30 kg of total mass.
    SmallQuad,
    /// Quadrupeds above 30 kg.
    LargeQuad,
    Wheeled,
}

impl RobotGroup {
    pub const ALL: [RobotGroup; 3] = [RobotGroup::SmallQuad, RobotGroup::LargeQuad, RobotGroup::Wheeled];

    pub fn kind(self) -> RobotKind {
        match self {
            RobotGroup::SmallQuad | RobotGroup::LargeQuad => RobotKind::Quadruped,
            RobotGroup::Wheeled => RobotKind::Wheeled,
        }
    }

    /// The name used on the command line and in result paths.
    pub fn snake_name(self) -> &'static str {
        match self {
            RobotGroup::SmallQuad => "small_quad",
            RobotGroup::LargeQuad => "large_quad",
            RobotGroup::Wheeled => "wheeled",
        }
    }
}

impl RobotFile {
    pub fn kind(&self) -> RobotKind {
        match self {
            RobotFile::QuadrupedTemplate(_) | RobotFile::Quadruped(_) => RobotKind::Quadruped,
            RobotFile::WheeledTemplate(_) | RobotFile::Wheeled(_) => RobotKind::Wheeled,
            RobotFile::Urdf(u) => match u.model {
                UrdfModel::Quadruped(_) => RobotKind::Quadruped,
                UrdfModel::Wheeled(_) => RobotKind::Wheeled,
            },
        }
    }

    pub fn display_name(&self) -> &str {
        match self {
            RobotFile::QuadrupedTemplate(t) => &t.display_name,
            RobotFile::WheeledTemplate(t) => &t.display_name,
            RobotFile::Quadruped(r) => &r.display_name,
            RobotFile::Wheeled(r) => &r.display_name,
            RobotFile::Urdf(r) => &r.display_name,
        }
    }

    /// The expert group a template randomizes, `None` for a single robot.
    pub fn template_group(&self) -> Option<RobotGroup> {
        match self {
            RobotFile::QuadrupedTemplate(t) => Some(t.group),
            RobotFile::WheeledTemplate(_) => Some(RobotGroup::Wheeled),
            _ => None,
        }
    }

    /// The variant name as written in RON.
    pub fn variant_name(&self) -> &'static str {
        match self {
            RobotFile::QuadrupedTemplate(_) => "QuadrupedTemplate",
            RobotFile::WheeledTemplate(_) => "WheeledTemplate",
            RobotFile::Quadruped(_) => "Quadruped",
            RobotFile::Wheeled(_) => "Wheeled",
            RobotFile::Urdf(_) => "Urdf",
        }
    }
}

impl Validate for RobotFile {
    fn validate(&self, v: &mut Validator) {
        match self {
            RobotFile::QuadrupedTemplate(t) => t.validate(v),
            RobotFile::WheeledTemplate(t) => t.validate(v),
            RobotFile::Quadruped(r) => v.field("body", |v| r.body.validate(v)),
            RobotFile::Wheeled(r) => v.field("body", |v| r.body.validate(v)),
            RobotFile::Urdf(r) => r.validate(v),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Quadrupeds

/// A rectangular body: size [m] and mass [kg].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxBody {
    pub length: f64,
    pub width: f64,
    pub height: f64,
    pub mass: f64,
}

impl Validate for BoxBody {
    fn validate(&self, v: &mut Validator) {
        v.positive("length", self.length, "m");
        v.positive("width", self.width, "m");
        v.positive("height", self.height, "m");
        v.positive("mass", self.mass, "kg");
    }
}

/// A capsule-shaped leg segment from one joint to the next.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimbSegment {
    /// Joint-to-joint length [m].
    pub length: f64,
    /// Capsule radius [m].
    pub radius: f64,
    /// [kg]
    pub mass: f64,
}

impl Validate for LimbSegment {
    fn validate(&self, v: &mut Validator) {
        v.positive("length", self.length, "m");
        v.positive("radius", self.radius, "m");
        v.positive("mass", self.mass, "kg");
    }
}

/// The hip (abduction) link between the hip joint and the thigh joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HipLink {
    /// Offset from the hip (abduction) joint to the thigh joint, for the front-left leg; other
    /// legs are mirrored [m].
    pub offset: Vec3,
    /// Radius of the sphere standing in for the hip actuator [m].
    pub radius: f64,
    /// [kg]
    pub mass: f64,
}

/// The spherical foot at the end of the calf.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Foot {
    /// [m]
    pub radius: f64,
    /// [kg]
    pub mass: f64,
    /// Coulomb friction coefficient against the ground.
    pub friction: f64,
}

/// Limits of one joint type.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Position limits of the front legs (left side; right side mirrored for the hip) [rad].
    pub limits: Range,
    /// Position limits of the rear legs when they differ from the front [rad].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rear_limits: Option<Range>,
    /// Torque limit [N·m].
    pub torque_limit: f64,
    /// Velocity limit [rad/s].
    pub velocity_limit: f64,
}

impl Validate for JointSpec {
    fn validate(&self, v: &mut Validator) {
        v.field("limits", |v| self.limits.check(v, "rad", false));
        if let Some(rear) = &self.rear_limits {
            v.field("rear_limits", |v| rear.check(v, "rad", false));
        }
        v.positive("torque_limit", self.torque_limit, "N·m");
        v.positive("velocity_limit", self.velocity_limit, "rad/s");
    }
}

/// One value per joint of a leg.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegJoints<T> {
    pub hip: T,
    pub thigh: T,
    pub calf: T,
}

/// Joint angles of a front and a rear leg [rad]. The hip angle is the left legs'; the right legs
/// take its negative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegPose {
    pub front: LegJoints<f64>,
    pub rear: LegJoints<f64>,
}

impl LegPose {
    /// The 12 joint angles in canonical order (FL, FR, RL, RR × hip, thigh, calf), the right
    /// legs' hips mirrored.
    pub fn canonical(&self) -> [f64; 12] {
        let mut q = [0.0; 12];
        for leg in 0..4 {
            let pose = if leg < 2 { &self.front } else { &self.rear };
            let left = leg % 2 == 0;
            q[3 * leg] = if left { pose.hip } else { -pose.hip };
            q[3 * leg + 1] = pose.thigh;
            q[3 * leg + 2] = pose.calf;
        }
        q
    }
}

/// Joint PD gains of the position controller: τ = kp (q* − q) − kd q̇.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdGains {
    /// Stiffness [N·m/rad].
    pub kp: f64,
    /// Damping [N·m·s/rad].
    pub kd: f64,
}

impl Validate for PdGains {
    fn validate(&self, v: &mut Validator) {
        v.positive("kp", self.kp, "N·m/rad");
        v.non_negative("kd", self.kd, "N·m·s/rad");
    }
}

/// A front-facing depth camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthCamera {
    /// Optical centre in the trunk/base frame [m].
    pub position: Vec3,
    /// Downward pitch of the optical axis [rad]; positive looks down.
    pub pitch_down: f64,
    /// [rad]
    pub horizontal_fov: f64,
    /// [rad]
    pub vertical_fov: f64,
    /// Simulated image width [px]; real sensors are downsampled to keep ray casting affordable.
    pub width: u32,
    /// Simulated image height [px].
    pub height: u32,
    /// Minimum depth [m].
    pub near: f64,
    /// Maximum depth [m].
    pub far: f64,
    /// Where the numbers come from.
    pub source: String,
}

impl Validate for DepthCamera {
    fn validate(&self, v: &mut Validator) {
        let pi = std::f64::consts::PI;
        v.field("horizontal_fov", |v| v.ensure(self.horizontal_fov > 0.0 && self.horizontal_fov < pi, || format!("must lie in (0, π) rad, got {}", self.horizontal_fov)));
        v.field("vertical_fov", |v| v.ensure(self.vertical_fov > 0.0 && self.vertical_fov < pi, || format!("must lie in (0, π) rad, got {}", self.vertical_fov)));
        v.field("pitch_down", |v| v.ensure(self.pitch_down.abs() < pi / 2.0, || format!("must lie in (−π/2, π/2) rad, got {}", self.pitch_down)));
        v.count("width", u64::from(self.width), 4096, "depth pixels are ray-cast every step");
        v.count("height", u64::from(self.height), 4096, "depth pixels are ray-cast every step");
        v.non_negative("near", self.near, "m");
        v.field("far", |v| v.ensure(self.far > self.near, || format!("must exceed near ({} m), got {} m", self.near, self.far)));
    }
}

/// A quadruped made of primitives: a box trunk and four three-joint legs (hip abduction, thigh
/// and calf flexion) ending in spherical feet. The trunk frame's origin is the trunk box's centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadrupedBody {
    pub trunk: BoxBody,
    /// Front-left hip (abduction) joint in the trunk frame; the other legs are mirrored [m].
    pub hip_position: Vec3,
    pub hip: HipLink,
    pub thigh: LimbSegment,
    pub calf: LimbSegment,
    pub foot: Foot,
    pub joints: LegJoints<JointSpec>,
    /// Nominal standing joint angles, also the offset the policy's actions are added to [rad].
    pub standing_pose: LegPose,
    pub pd_gains: PdGains,
    /// Target angle = standing angle + action_scale × action.
    pub action_scale: f64,
    pub camera: DepthCamera,
}

impl QuadrupedBody {
    /// Sum of all link masses [kg].
    pub fn total_mass(&self) -> f64 {
        self.trunk.mass + 4.0 * (self.hip.mass + self.thigh.mass + self.calf.mass + self.foot.mass)
    }
}

impl Validate for QuadrupedBody {
    fn validate(&self, v: &mut Validator) {
        v.field("trunk", |v| self.trunk.validate(v));
        v.field("hip", |v| {
            v.positive("radius", self.hip.radius, "m");
            v.positive("mass", self.hip.mass, "kg");
        });
        v.field("thigh", |v| self.thigh.validate(v));
        v.field("calf", |v| self.calf.validate(v));
        v.field("foot", |v| {
            v.positive("radius", self.foot.radius, "m");
            v.non_negative("mass", self.foot.mass, "kg");
            v.non_negative("friction", self.foot.friction, "(dimensionless)");
        });
        v.field("joints", |v| {
            v.field("hip", |v| self.joints.hip.validate(v));
            v.field("thigh", |v| self.joints.thigh.validate(v));
            v.field("calf", |v| self.joints.calf.validate(v));
        });
        v.field("standing_pose", |v| {
            for (end, pose, rear) in [("front", &self.standing_pose.front, false), ("rear", &self.standing_pose.rear, true)] {
                v.field(end, |v| {
                    for (name, angle, spec) in [("hip", pose.hip, &self.joints.hip), ("thigh", pose.thigh, &self.joints.thigh), ("calf", pose.calf, &self.joints.calf)] {
                        let limits = if rear { spec.rear_limits.unwrap_or(spec.limits) } else { spec.limits };
                        v.field(name, |v| v.ensure(limits.contains(angle), || format!("standing angle {angle} rad lies outside the joint limits [{}, {}]", limits.min, limits.max)));
                    }
                });
            }
        });
        v.field("pd_gains", |v| self.pd_gains.validate(v));
        v.positive("action_scale", self.action_scale, "rad per action unit");
        v.field("camera", |v| self.camera.validate(v));
    }
}

/// A quadruped with fixed, measured dimensions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedQuadruped {
    /// Name in tables ("ANYmal B").
    pub display_name: String,
    /// Where the numbers come from.
    pub source: String,
    pub body: QuadrupedBody,
}

/// Table I ranges for quadrupeds. Gains are factors on the template's gains (eq. 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadrupedRandomization {
    pub trunk_length: Range,
    pub trunk_width: Range,
    pub trunk_height: Range,
    pub trunk_mass: Range,
    pub thigh_radius: Range,
    pub thigh_length: Range,
    pub thigh_mass: Range,
    pub calf_radius: Range,
    pub calf_length: Range,
    pub calf_mass: Range,
    /// Factor v on the template's kp in eq. 2 (dimensionless).
    pub kp_factor: Range,
    /// Factor v on the template's kd in eq. 2 (dimensionless).
    pub kd_factor: Range,
}

impl QuadrupedRandomization {
    /// Each range with its name, unit and the template's value it must contain (gain factors
    /// contain 1, the template itself).
    pub fn entries<'a>(&'a self, t: &QuadrupedBody) -> [(&'static str, &'a Range, &'static str, f64); 12] {
        [
            ("trunk_length", &self.trunk_length, "m", t.trunk.length),
            ("trunk_width", &self.trunk_width, "m", t.trunk.width),
            ("trunk_height", &self.trunk_height, "m", t.trunk.height),
            ("trunk_mass", &self.trunk_mass, "kg", t.trunk.mass),
            ("thigh_radius", &self.thigh_radius, "m", t.thigh.radius),
            ("thigh_length", &self.thigh_length, "m", t.thigh.length),
            ("thigh_mass", &self.thigh_mass, "kg", t.thigh.mass),
            ("calf_radius", &self.calf_radius, "m", t.calf.radius),
            ("calf_length", &self.calf_length, "m", t.calf.length),
            ("calf_mass", &self.calf_mass, "kg", t.calf.mass),
            ("kp_factor", &self.kp_factor, "(factor)", 1.0),
            ("kd_factor", &self.kd_factor, "(factor)", 1.0),
        ]
    }
}

/// Randomized quadrupeds: Table I ranges around a template robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadrupedTemplate {
    pub display_name: String,
    /// `SmallQuad` or `LargeQuad`.
    pub group: RobotGroup,
    pub source: String,
    /// The template robot: v_temp and m_temp of eq. 2, and every part that is not randomized.
    pub template: QuadrupedBody,
    pub randomization: QuadrupedRandomization,
    /// How sampled robots stand: their proportions differ from the template's, so its joint
    /// angles do not carry over.
    pub sampled_stance: SampledStance,
}

/// The standing pose of sampled quadrupeds, solved per sample from its leg lengths.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SampledStance {
    /// Hip-to-foot distance as a share of the leg's length (thigh + calf).
    pub leg_extension: f64,
    /// Angle of the hip-to-foot line from the vertical, feet outward: front feet ahead of their
    /// hips, rear feet behind [rad].
    pub leg_splay: f64,
}

impl Validate for QuadrupedTemplate {
    fn validate(&self, v: &mut Validator) {
        v.field("group", |v| v.ensure(self.group.kind() == RobotKind::Quadruped, || "a quadruped template belongs to `SmallQuad` or `LargeQuad`".to_string()));
        v.field("template", |v| self.template.validate(v));
        v.field("sampled_stance", |v| {
            v.field("leg_extension", |v| {
                v.ensure(self.sampled_stance.leg_extension > 0.0 && self.sampled_stance.leg_extension < 1.0, || {
                    format!("must lie in (0, 1): a share of the leg's length, got {}", self.sampled_stance.leg_extension)
                })
            });
            v.field("leg_splay", |v| v.ensure(self.sampled_stance.leg_splay.abs() < 0.8, || format!("must lie in (−0.8, 0.8) rad, got {}", self.sampled_stance.leg_splay)));
        });
        v.field("randomization", |v| {
            for (name, range, unit, template_value) in self.randomization.entries(&self.template) {
                v.field(name, |v| {
                    range.check(v, unit, true);
                    v.ensure(range.min > range.max || range.contains(template_value), || {
                        format!(
                            "the template's value {template_value} lies outside [{}, {}]; the template \
                             robot must be one of the robots it randomizes",
                            range.min, range.max
                        )
                    });
                });
            }
        });
    }
}

// ---------------------------------------------------------------------------------------------
// Wheeled robots

/// The shape of a wheeled robot's base.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BaseShape {
    /// A box of `length × width × height`.
    Box,
    /// An upright cylinder of diameter `length` (= `width`) and `height`.
    Cylinder,
}

/// The chassis of a wheeled robot. The base frame's origin is the centre of this shape.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheeledBase {
    pub shape: BaseShape,
    /// [m]
    pub length: f64,
    /// [m]
    pub width: f64,
    /// [m]
    pub height: f64,
    /// Chassis mass without wheels [kg].
    pub mass: f64,
    /// Height of the chassis bottom above flat ground [m].
    pub ground_clearance: f64,
}

/// The drive wheels, in left/right pairs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wheels {
    /// [m]
    pub radius: f64,
    /// [m]
    pub width: f64,
    /// Mass of one wheel [kg].
    pub mass: f64,
    /// Lateral distance between the left and right wheel centres [m].
    pub track: f64,
    /// Longitudinal distance between front and rear axles; 0 for a single pair [m].
    pub wheelbase: f64,
    /// Number of left/right wheel pairs (1 or 2).
    pub pairs: u32,
    /// Longitudinal position of the axle (or of the midpoint between axles) in the base frame [m].
    pub x_offset: f64,
}

/// A passive caster ball.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Caster {
    /// Contact sphere centre in the base frame [m].
    pub position: Vec3,
    /// [m]
    pub radius: f64,
    /// [kg]
    pub mass: f64,
}

/// How wheel speeds follow the commanded linear and angular velocity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum DriveModel {
    /// Two driven wheels (plus casters).
    Differential,
    /// Four driven wheels, turning by slipping; the kinematic track is `track_multiplier` × the
    /// geometric track (Clearpath uses 1.5 for the Jackal).
    SkidSteer { track_multiplier: f64 },
}

/// Velocity and acceleration limits of the base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VelocityLimits {
    /// [m/s]
    pub linear: f64,
    /// [rad/s]
    pub angular: f64,
    /// [m/s²]
    pub linear_acceleration: f64,
    /// [rad/s²]
    pub angular_acceleration: f64,
}

impl Validate for VelocityLimits {
    fn validate(&self, v: &mut Validator) {
        v.positive("linear", self.linear, "m/s");
        v.positive("angular", self.angular, "rad/s");
        v.positive("linear_acceleration", self.linear_acceleration, "m/s²");
        v.positive("angular_acceleration", self.angular_acceleration, "rad/s²");
    }
}

/// A wheeled robot made of primitives, driven by a target linear and angular velocity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheeledBody {
    pub base: WheeledBase,
    pub wheels: Wheels,
    #[serde(default)]
    pub casters: Vec<Caster>,
    pub drive: DriveModel,
    pub limits: VelocityLimits,
    pub camera: DepthCamera,
}

impl WheeledBody {
    /// Chassis, wheels and casters [kg].
    pub fn total_mass(&self) -> f64 {
        self.base.mass + 2.0 * f64::from(self.wheels.pairs) * self.wheels.mass + self.casters.iter().map(|c| c.mass).sum::<f64>()
    }
}

impl Validate for WheeledBody {
    fn validate(&self, v: &mut Validator) {
        v.field("base", |v| {
            v.positive("length", self.base.length, "m");
            v.positive("width", self.base.width, "m");
            v.positive("height", self.base.height, "m");
            v.positive("mass", self.base.mass, "kg");
            v.non_negative("ground_clearance", self.base.ground_clearance, "m");
            if self.base.shape == BaseShape::Cylinder {
                v.field("width", |v| v.ensure((self.base.width - self.base.length).abs() < 1e-9, || format!("a cylinder base has one diameter: set width equal to length ({})", self.base.length)));
            }
        });
        v.field("wheels", |v| {
            v.positive("radius", self.wheels.radius, "m");
            v.positive("width", self.wheels.width, "m");
            v.positive("mass", self.wheels.mass, "kg");
            v.positive("track", self.wheels.track, "m");
            v.non_negative("wheelbase", self.wheels.wheelbase, "m");
            v.field("pairs", |v| v.ensure(matches!(self.wheels.pairs, 1 | 2), || format!("must be 1 or 2 wheel pairs, got {}", self.wheels.pairs)));
            if self.wheels.pairs == 2 {
                v.positive("wheelbase", self.wheels.wheelbase, "m (two axles need a wheelbase)");
            }
        });
        v.field("casters", |v| {
            for (i, c) in self.casters.iter().enumerate() {
                v.index(i, |v| {
                    v.positive("radius", c.radius, "m");
                    v.non_negative("mass", c.mass, "kg");
                });
            }
        });
        v.field("drive", |v| match self.drive {
            DriveModel::Differential => v.ensure(self.wheels.pairs == 1, || "a differential drive has one wheel pair; use SkidSteer for two".to_string()),
            DriveModel::SkidSteer { track_multiplier } => {
                v.ensure(self.wheels.pairs == 2, || "SkidSteer needs two wheel pairs".to_string());
                v.positive("track_multiplier", track_multiplier, "(factor)");
            }
        });
        v.field("limits", |v| self.limits.validate(v));
        v.field("camera", |v| self.camera.validate(v));
    }
}

/// A wheeled robot with fixed, measured dimensions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedWheeled {
    pub display_name: String,
    pub source: String,
    pub body: WheeledBody,
}

/// Table I ranges for wheeled robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheeledRandomization {
    pub base_length: Range,
    pub base_width: Range,
    pub base_height: Range,
    pub base_mass: Range,
}

/// Randomized wheeled robots: Table I ranges around a template robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheeledTemplate {
    pub display_name: String,
    pub source: String,
    pub template: WheeledBody,
    pub randomization: WheeledRandomization,
}

impl Validate for WheeledTemplate {
    fn validate(&self, v: &mut Validator) {
        v.field("template", |v| {
            self.template.validate(v);
            v.field("base", |v| v.field("shape", |v| v.ensure(self.template.base.shape == BaseShape::Box, || "Table I randomizes a box base (length, width, height): use shape: Box".to_string())));
        });
        let r = &self.randomization;
        let b = &self.template.base;
        v.field("randomization", |v| {
            for (name, range, unit, value) in
                [("base_length", &r.base_length, "m", b.length), ("base_width", &r.base_width, "m", b.width), ("base_height", &r.base_height, "m", b.height), ("base_mass", &r.base_mass, "kg", b.mass)]
            {
                v.field(name, |v| {
                    range.check(v, unit, true);
                    v.ensure(range.min > range.max || range.contains(value), || {
                        format!(
                            "the template's value {value} lies outside [{}, {}]; the template robot \
                             must be one of the robots it randomizes",
                            range.min, range.max
                        )
                    });
                });
            }
        });
    }
}

// ---------------------------------------------------------------------------------------------
// URDF-backed robots

/// A robot whose links, masses and joints come from a URDF; the RON file adds what URDF lacks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfRobot {
    pub display_name: String,
    pub source: String,
    /// Path of the URDF file, relative to this RON file.
    pub urdf: String,
    pub model: UrdfModel,
    /// Boxes standing in for collision meshes that cannot be read (mesh file name → box in the
    /// link's frame). A mesh that can be read becomes the box fitted to its bounds; one that can
    /// neither be read nor is listed here becomes a box of the link's inertia, with a warning.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mesh_boxes: Vec<MeshBox>,
}

/// A box standing in for a collision mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshBox {
    /// The mesh's file name, as it ends in the URDF (`diff_chassis_collision.stl`).
    pub mesh: String,
    /// Full size along x, y, z [m].
    pub size: Vec3,
    /// Centre in the mesh's own frame [m].
    pub center: Vec3,
}

impl Validate for UrdfRobot {
    fn validate(&self, v: &mut Validator) {
        v.field("urdf", |v| v.ensure(!self.urdf.trim().is_empty(), || "name the URDF file, relative to this RON file".into()));
        match &self.model {
            UrdfModel::Quadruped(q) => v.field("model", |v| q.validate(v)),
            UrdfModel::Wheeled(w) => v.field("model", |v| w.validate(v)),
        }
    }
}

/// What the URDF describes and how its names map onto xnav's canonical parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum UrdfModel {
    Quadruped(UrdfQuadruped),
    Wheeled(UrdfWheeled),
}

/// Leg names substituted for `{leg}` in joint and link patterns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegNames {
    pub front_left: String,
    pub front_right: String,
    pub rear_left: String,
    pub rear_right: String,
}

/// Maps URDF joint names onto the canonical 12 leg joints (FL/FR/RL/RR × hip/thigh/calf).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointNaming {
    /// Joint name pattern with `{leg}` and `{joint}` placeholders, e.g. `"{leg}_{joint}_joint"`.
    pub pattern: String,
    pub legs: LegNames,
    /// Names substituted for `{joint}`.
    pub joints: LegJoints<String>,
    /// Foot link pattern with a `{leg}` placeholder, e.g. `"{leg}_foot"`.
    pub foot_link: String,
}

/// A URDF quadruped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfQuadruped {
    /// The trunk link.
    pub base_link: String,
    pub naming: JointNaming,
    pub pd_gains: PdGains,
    pub standing_pose: LegPose,
    pub action_scale: f64,
    pub camera: DepthCamera,
}

impl Validate for UrdfQuadruped {
    fn validate(&self, v: &mut Validator) {
        v.field("naming", |v| {
            v.field("pattern", |v| {
                v.ensure(self.naming.pattern.contains("{leg}") && self.naming.pattern.contains("{joint}"), || {
                    format!("the pattern must contain both {{leg}} and {{joint}}, got {:?}", self.naming.pattern)
                })
            });
            v.field("foot_link", |v| v.ensure(self.naming.foot_link.contains("{leg}"), || format!("the foot link pattern must contain {{leg}}, got {:?}", self.naming.foot_link)));
        });
        v.field("pd_gains", |v| self.pd_gains.validate(v));
        v.positive("action_scale", self.action_scale, "rad per action unit");
        v.field("camera", |v| self.camera.validate(v));
    }
}

/// A URDF wheeled robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfWheeled {
    /// The chassis link.
    pub base_link: String,
    /// Left drive-wheel joint names; `*` matches any run of characters.
    pub left_wheels: Vec<String>,
    /// Right drive-wheel joint names; `*` matches any run of characters.
    pub right_wheels: Vec<String>,
    pub drive: DriveModel,
    pub limits: VelocityLimits,
    pub camera: DepthCamera,
}

impl Validate for UrdfWheeled {
    fn validate(&self, v: &mut Validator) {
        v.field("left_wheels", |v| v.ensure(!self.left_wheels.is_empty(), || "name at least one left wheel joint".into()));
        v.field("right_wheels", |v| v.ensure(!self.right_wheels.is_empty(), || "name at least one right wheel joint".into()));
        v.field("limits", |v| self.limits.validate(v));
        v.field("camera", |v| self.camera.validate(v));
    }
}
