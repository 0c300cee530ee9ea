//! Robot files (`robots/*.ron`). Three ways to declare a robot: a randomization *template*
//! (Table I), a *fixed* robot with measured dimensions, or a robot backed by a *URDF* file.
//! Frames follow ROS: x forward, y left, z up. All values SI (m, kg, rad, N·m, rad/s, m/s).

use serde::{Deserialize, Serialize};

use super::common::{Range, Vec3};
use super::validate::{Validate, Validator};

mod quadruped;
mod urdf;
mod wheeled;

pub use quadruped::*;
pub use urdf::*;
pub use wheeled::*;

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
    /// Legs driven by joint PD targets.
    Quadruped,
    /// Wheels driven by velocity targets.
    Wheeled,
}

/// The three expert groups of Section IV.A.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum RobotGroup {
    /// Quadrupeds within 30 kg of total mass.
    SmallQuad,
    /// Quadrupeds above 30 kg.
    LargeQuad,
    /// Wheeled robots.
    Wheeled,
}

impl RobotGroup {
    /// Every group, in table order.
    pub const ALL: [RobotGroup; 3] = [RobotGroup::SmallQuad, RobotGroup::LargeQuad, RobotGroup::Wheeled];

    /// Quadruped or wheeled.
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
    /// Quadruped or wheeled.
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

    /// The name tables show.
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
