//! Robots described by a URDF file: the file, how its links and joints are named, and what the
//! import adds (gains, camera, limits).

use super::*;

/// A robot whose links, masses and joints come from a URDF; the RON file adds what URDF lacks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfRobot {
    /// Name in tables.
    pub display_name: String,
    /// Where the description comes from (repository, commit, licence).
    pub source: String,
    /// Path of the URDF file, relative to this RON file.
    pub urdf: String,
    /// What the URDF describes and how its names map onto xnav's parts.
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
        v.field("urdf", |v| {
            v.ensure(!self.urdf.trim().is_empty(), || "name the URDF file, relative to this RON file".into())
        });
        match &self.model {
            UrdfModel::Quadruped(q) => v.field("model", |v| q.validate(v)),
            UrdfModel::Wheeled(w) => v.field("model", |v| w.validate(v)),
        }
    }
}

/// What the URDF describes and how its names map onto xnav's canonical parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum UrdfModel {
    /// A quadruped.
    Quadruped(UrdfQuadruped),
    /// A wheeled robot.
    Wheeled(UrdfWheeled),
}

/// Leg names substituted for `{leg}` in joint and link patterns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegNames {
    /// The front-left leg's name.
    pub front_left: String,
    /// The front-right leg's name.
    pub front_right: String,
    /// The rear-left leg's name.
    pub rear_left: String,
    /// The rear-right leg's name.
    pub rear_right: String,
}

/// Maps URDF joint names onto the canonical 12 leg joints (FL/FR/RL/RR × hip/thigh/calf).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointNaming {
    /// Joint name pattern with `{leg}` and `{joint}` placeholders, e.g. `"{leg}_{joint}_joint"`.
    pub pattern: String,
    /// Names substituted for `{leg}`.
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
    /// How the URDF names the leg joints.
    pub naming: JointNaming,
    /// The joints' PD gains (URDF has none).
    pub pd_gains: PdGains,
    /// Nominal standing joint angles, also the offset actions are added to [rad].
    pub standing_pose: LegPose,
    /// Target angle = standing angle + action_scale × action.
    pub action_scale: f64,
    /// The depth camera (URDF has none).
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
            v.field("foot_link", |v| {
                v.ensure(self.naming.foot_link.contains("{leg}"), || {
                    format!("the foot link pattern must contain {{leg}}, got {:?}", self.naming.foot_link)
                })
            });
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
    /// Differential or skid-steer drive.
    pub drive: DriveModel,
    /// Velocity and acceleration limits of the base.
    pub limits: VelocityLimits,
    /// The depth camera (URDF has none).
    pub camera: DepthCamera,
}

impl Validate for UrdfWheeled {
    fn validate(&self, v: &mut Validator) {
        v.field("left_wheels", |v| {
            v.ensure(!self.left_wheels.is_empty(), || "name at least one left wheel joint".into())
        });
        v.field("right_wheels", |v| {
            v.ensure(!self.right_wheels.is_empty(), || "name at least one right wheel joint".into())
        });
        v.field("limits", |v| self.limits.validate(v));
        v.field("camera", |v| self.camera.validate(v));
    }
}
