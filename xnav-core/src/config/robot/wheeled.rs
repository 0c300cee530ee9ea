//! Wheeled robots: base, wheels, casters, drive model and velocity limits of a fixed robot, and
//! a template's randomization ranges (Table I).

use super::*;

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
    /// Box or cylinder.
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
    SkidSteer {
        /// Kinematic over geometric track.
        track_multiplier: f64,
    },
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
    /// The chassis.
    pub base: WheeledBase,
    /// The drive wheels.
    pub wheels: Wheels,
    /// Passive casters, if any.
    #[serde(default)]
    pub casters: Vec<Caster>,
    /// Differential or skid-steer drive.
    pub drive: DriveModel,
    /// Velocity and acceleration limits of the base.
    pub limits: VelocityLimits,
    /// The depth camera.
    pub camera: DepthCamera,
}

impl WheeledBody {
    /// Chassis, wheels and casters [kg].
    pub fn total_mass(&self) -> f64 {
        self.base.mass
            + 2.0 * f64::from(self.wheels.pairs) * self.wheels.mass
            + self.casters.iter().map(|c| c.mass).sum::<f64>()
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
                v.field("width", |v| {
                    v.ensure((self.base.width - self.base.length).abs() < 1e-9, || {
                        format!("a cylinder base has one diameter: set width equal to length ({})", self.base.length)
                    })
                });
            }
        });
        v.field("wheels", |v| {
            v.positive("radius", self.wheels.radius, "m");
            v.positive("width", self.wheels.width, "m");
            v.positive("mass", self.wheels.mass, "kg");
            v.positive("track", self.wheels.track, "m");
            v.non_negative("wheelbase", self.wheels.wheelbase, "m");
            v.field("pairs", |v| {
                v.ensure(matches!(self.wheels.pairs, 1 | 2), || {
                    format!("must be 1 or 2 wheel pairs, got {}", self.wheels.pairs)
                })
            });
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
            DriveModel::Differential => v.ensure(self.wheels.pairs == 1, || {
                "a differential drive has one wheel pair; use SkidSteer for two".to_string()
            }),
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
    /// Name in tables.
    pub display_name: String,
    /// Where the numbers come from.
    pub source: String,
    /// The robot.
    pub body: WheeledBody,
}

/// Table I ranges for wheeled robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheeledRandomization {
    /// Base length [m].
    pub base_length: Range,
    /// Base width [m].
    pub base_width: Range,
    /// Base height [m].
    pub base_height: Range,
    /// Base mass [kg].
    pub base_mass: Range,
    /// Not in Table I, which randomizes no limits: the base's speed and acceleration limits,
    /// each drawn log-uniformly (a robot twice as fast is as likely as one half as fast). Absent:
    /// every sample keeps the template's limits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<LimitRanges>,
}

/// Ranges of a wheeled base's velocity and acceleration limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitRanges {
    /// [m/s]
    pub linear: Range,
    /// [rad/s]
    pub angular: Range,
    /// [m/s²]
    pub linear_acceleration: Range,
    /// [rad/s²]
    pub angular_acceleration: Range,
}

/// Randomized wheeled robots: Table I ranges around a template robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheeledTemplate {
    /// Name in tables.
    pub display_name: String,
    /// Where the numbers come from.
    pub source: String,
    /// The template robot, every part not randomized included.
    pub template: WheeledBody,
    /// Table I's ranges around the template.
    pub randomization: WheeledRandomization,
}

impl Validate for WheeledTemplate {
    fn validate(&self, v: &mut Validator) {
        v.field("template", |v| {
            self.template.validate(v);
            v.field("base", |v| {
                v.field("shape", |v| {
                    v.ensure(self.template.base.shape == BaseShape::Box, || {
                        "Table I randomizes a box base (length, width, height): use shape: Box".to_string()
                    })
                })
            });
        });
        let r = &self.randomization;
        let b = &self.template.base;
        v.field("randomization", |v| {
            for (name, range, unit, value) in [
                ("base_length", &r.base_length, "m", b.length),
                ("base_width", &r.base_width, "m", b.width),
                ("base_height", &r.base_height, "m", b.height),
                ("base_mass", &r.base_mass, "kg", b.mass),
            ] {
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
            if let Some(limits) = &r.limits {
                let t = &self.template.limits;
                v.field("limits", |v| {
                    for (name, range, unit, value) in [
                        ("linear", &limits.linear, "m/s", t.linear),
                        ("angular", &limits.angular, "rad/s", t.angular),
                        ("linear_acceleration", &limits.linear_acceleration, "m/s²", t.linear_acceleration),
                        ("angular_acceleration", &limits.angular_acceleration, "rad/s²", t.angular_acceleration),
                    ] {
                        v.field(name, |v| {
                            range.check(v, unit, true);
                            v.ensure(range.min > range.max || range.contains(value), || {
                                format!(
                                    "the template's value {value} lies outside [{}, {}]; the template robot must \
                                    be one of the robots it randomizes",
                                    range.min, range.max
                                )
                            });
                        });
                    }
                });
            }
        });
    }
}
