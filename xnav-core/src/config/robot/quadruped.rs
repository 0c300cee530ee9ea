//! Quadrupeds: the body, legs, joints, gains and camera of a fixed robot, and a template's
//! randomization ranges (Table I).

use super::*;

/// A rectangular body: size [m] and mass [kg].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxBody {
    /// Along x [m].
    pub length: f64,
    /// Along y [m].
    pub width: f64,
    /// Along z [m].
    pub height: f64,
    /// [kg]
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
    /// The hip (abduction) joint's.
    pub hip: T,
    /// The thigh (hip flexion) joint's.
    pub thigh: T,
    /// The calf (knee) joint's.
    pub calf: T,
}

/// Joint angles of a front and a rear leg [rad]. The hip angle is the left legs'; the right legs
/// take its negative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegPose {
    /// The front legs' angles.
    pub front: LegJoints<f64>,
    /// The rear legs' angles.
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
        v.field("horizontal_fov", |v| {
            v.ensure(self.horizontal_fov > 0.0 && self.horizontal_fov < pi, || {
                format!("must lie in (0, π) rad, got {}", self.horizontal_fov)
            })
        });
        v.field("vertical_fov", |v| {
            v.ensure(self.vertical_fov > 0.0 && self.vertical_fov < pi, || {
                format!("must lie in (0, π) rad, got {}", self.vertical_fov)
            })
        });
        v.field("pitch_down", |v| {
            v.ensure(self.pitch_down.abs() < pi / 2.0, || {
                format!("must lie in (−π/2, π/2) rad, got {}", self.pitch_down)
            })
        });
        v.count("width", u64::from(self.width), 4096, "depth pixels are ray-cast every step");
        v.count("height", u64::from(self.height), 4096, "depth pixels are ray-cast every step");
        v.non_negative("near", self.near, "m");
        v.field("far", |v| {
            v.ensure(self.far > self.near, || format!("must exceed near ({} m), got {} m", self.near, self.far))
        });
    }
}

/// A quadruped made of primitives: a box trunk and four three-joint legs (hip abduction, thigh
/// and calf flexion) ending in spherical feet. The trunk frame's origin is the trunk box's centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadrupedBody {
    /// The trunk box.
    pub trunk: BoxBody,
    /// Front-left hip (abduction) joint in the trunk frame; the other legs are mirrored [m].
    pub hip_position: Vec3,
    /// The hip link between the abduction and flexion joints.
    pub hip: HipLink,
    /// The thigh capsule.
    pub thigh: LimbSegment,
    /// The calf capsule.
    pub calf: LimbSegment,
    /// The spherical foot.
    pub foot: Foot,
    /// Each joint's range and limits, by joint.
    pub joints: LegJoints<JointSpec>,
    /// Nominal standing joint angles, also the offset the policy's actions are added to [rad].
    pub standing_pose: LegPose,
    /// The joints' PD gains.
    pub pd_gains: PdGains,
    /// Target angle = standing angle + action_scale × action.
    pub action_scale: f64,
    /// The depth camera.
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
            for (end, pose, rear) in
                [("front", &self.standing_pose.front, false), ("rear", &self.standing_pose.rear, true)]
            {
                v.field(end, |v| {
                    for (name, angle, spec) in [
                        ("hip", pose.hip, &self.joints.hip),
                        ("thigh", pose.thigh, &self.joints.thigh),
                        ("calf", pose.calf, &self.joints.calf),
                    ] {
                        let limits = if rear { spec.rear_limits.unwrap_or(spec.limits) } else { spec.limits };
                        v.field(name, |v| {
                            v.ensure(limits.contains(angle), || {
                                format!(
                                    "standing angle {angle} rad lies outside the joint limits [{}, {}]",
                                    limits.min, limits.max
                                )
                            })
                        });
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
    /// The robot.
    pub body: QuadrupedBody,
}

/// Table I ranges for quadrupeds. Gains are factors on the template's gains (eq. 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadrupedRandomization {
    /// Trunk length [m].
    pub trunk_length: Range,
    /// Trunk width [m].
    pub trunk_width: Range,
    /// Trunk height [m].
    pub trunk_height: Range,
    /// Trunk mass [kg].
    pub trunk_mass: Range,
    /// Thigh radius [m].
    pub thigh_radius: Range,
    /// Thigh length [m].
    pub thigh_length: Range,
    /// Thigh mass [kg].
    pub thigh_mass: Range,
    /// Calf radius [m].
    pub calf_radius: Range,
    /// Calf length [m].
    pub calf_length: Range,
    /// Calf mass [kg].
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
    /// Name in tables.
    pub display_name: String,
    /// `SmallQuad` or `LargeQuad`.
    pub group: RobotGroup,
    /// Where the numbers come from.
    pub source: String,
    /// The template robot: v_temp and m_temp of eq. 2, and every part that is not randomized.
    pub template: QuadrupedBody,
    /// Table I's ranges around the template.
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
        v.field("group", |v| {
            v.ensure(self.group.kind() == RobotKind::Quadruped, || {
                "a quadruped template belongs to `SmallQuad` or `LargeQuad`".to_string()
            })
        });
        v.field("template", |v| self.template.validate(v));
        v.field("sampled_stance", |v| {
            v.field("leg_extension", |v| {
                v.ensure(self.sampled_stance.leg_extension > 0.0 && self.sampled_stance.leg_extension < 1.0, || {
                    format!(
                        "must lie in (0, 1): a share of the leg's length, got {}",
                        self.sampled_stance.leg_extension
                    )
                })
            });
            v.field("leg_splay", |v| {
                v.ensure(self.sampled_stance.leg_splay.abs() < 0.8, || {
                    format!("must lie in (−0.8, 0.8) rad, got {}", self.sampled_stance.leg_splay)
                })
            });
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
