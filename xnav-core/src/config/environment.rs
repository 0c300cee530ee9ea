//! Environment files (`environments/**/*.ron`): the curriculum grid of obstacle subfields, the
//! evaluation suite, houses and house suites. Everything is seeded and named; values are SI.

use serde::{Deserialize, Serialize};

use super::common::{CountRange, Extent2, LevelRamp, Range};
use super::validate::{Validate, Validator};

/// The top level of an environment file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum EnvironmentFile {
    /// The rows × columns grid of subfields of the curriculum (Section IV.A.4).
    TrainingGrid(TrainingGrid),
    /// Seeded unseen obstacle fields for evaluation (Section VI.A).
    EvalSuite(EvalSuite),
    /// A house generated from a seed (stand-in for Matterport3D houses).
    ProceduralHouse(ProceduralHouse),
    /// A house loaded from a user-supplied triangle mesh.
    MeshHouse(MeshHouse),
    /// Houses with start/goal pairs, for Table IV.
    HouseSuite(HouseSuite),
}

impl EnvironmentFile {
    /// The variant's name as RON writes it.
    pub fn variant_name(&self) -> &'static str {
        match self {
            EnvironmentFile::TrainingGrid(_) => "TrainingGrid",
            EnvironmentFile::EvalSuite(_) => "EvalSuite",
            EnvironmentFile::ProceduralHouse(_) => "ProceduralHouse",
            EnvironmentFile::MeshHouse(_) => "MeshHouse",
            EnvironmentFile::HouseSuite(_) => "HouseSuite",
        }
    }

    /// True for the kinds an experiment can evaluate on.
    pub fn is_evaluation_suite(&self) -> bool {
        matches!(self, EnvironmentFile::EvalSuite(_) | EnvironmentFile::HouseSuite(_))
    }

    /// True for the kinds that describe one house.
    pub fn is_house(&self) -> bool {
        matches!(self, EnvironmentFile::ProceduralHouse(_) | EnvironmentFile::MeshHouse(_))
    }
}

impl Validate for EnvironmentFile {
    fn validate(&self, v: &mut Validator) {
        match self {
            EnvironmentFile::TrainingGrid(g) => g.validate(v),
            EnvironmentFile::EvalSuite(s) => s.validate(v),
            EnvironmentFile::ProceduralHouse(h) => h.validate(v),
            EnvironmentFile::MeshHouse(h) => h.validate(v),
            EnvironmentFile::HouseSuite(s) => s.validate(v),
        }
    }
}

/// The three obstacle types of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ObstacleShape {
    /// An upright box with a square footprint of side `size`.
    Box,
    /// A square pyramid with base side `size`.
    Pyramid,
    /// An upright cylinder of diameter `size`.
    Cylinder,
}

/// Which aspect of an obstacle type grows with the level (the other stays fixed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Difficulty {
    /// More obstacles of a fixed size [m] as the level rises.
    Density {
        /// Obstacles per subfield, rising with the level.
        count: LevelRamp,
        /// Their size [m].
        size: f64,
    },
    /// Larger obstacles [m], a fixed number of them, as the level rises.
    Size {
        /// Their size [m], rising with the level.
        size: LevelRamp,
        /// Obstacles per subfield.
        count: u32,
    },
}

/// One named obstacle generator: an obstacle type and its difficulty progression.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleGenerator {
    /// The generator's name (`boxes`, `pyramids`, …).
    pub name: String,
    /// Box, pyramid or cylinder, with its footprint.
    pub shape: ObstacleShape,
    /// How density and size rise with the level.
    pub difficulty: Difficulty,
    /// Obstacle heights, sampled uniformly [m].
    pub height: Range,
    /// Grid columns that use this generator.
    pub columns: u32,
}

impl Validate for ObstacleGenerator {
    fn validate(&self, v: &mut Validator) {
        v.field("name", |v| v.ensure(!self.name.is_empty(), || "give the generator a name".into()));
        v.field("difficulty", |v| match self.difficulty {
            Difficulty::Density { count, size } => {
                v.field("count", |v| {
                    count.check(v, "obstacles");
                    v.ensure(count.level_max >= count.level_0, || {
                        format!(
                            "a density progression must not thin out: level_max ({}) < level_0 ({})",
                            count.level_max, count.level_0
                        )
                    });
                });
                v.positive("size", size, "m");
            }
            Difficulty::Size { size, .. } => {
                v.field("size", |v| {
                    size.check(v, "m");
                    v.ensure(size.level_0 > 0.0, || "obstacles need a size above 0 m".into());
                    v.ensure(size.level_max >= size.level_0, || {
                        format!(
                            "a size progression must not shrink: level_max ({}) < level_0 ({})",
                            size.level_max, size.level_0
                        )
                    });
                });
            }
        });
        v.field("height", |v| self.height.check(v, "m", true));
    }
}

/// Terrain roughness: the maximum vertical deviation from a flat plane, as a heightfield.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughTerrain {
    /// Maximum vertical deviation per level [m] (0 to 0.08 in the paper).
    pub roughness: LevelRamp,
    /// Heightfield cell size [m].
    pub cell_size: f64,
}

impl Validate for RoughTerrain {
    fn validate(&self, v: &mut Validator) {
        v.field("roughness", |v| self.roughness.check(v, "m"));
        v.positive("cell_size", self.cell_size, "m");
        v.field("cell_size", |v| {
            v.ensure(
                self.cell_size.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || self.cell_size >= 1e-3,
                || {
                    format!(
                        "must be at least 0.001 m, got {}: a 10 m subfield would need {:.0e} height samples",
                        self.cell_size,
                        (10.0 / self.cell_size).powi(2)
                    )
                },
            )
        });
    }
}

/// Where episodes start and end inside a subfield.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartGoal {
    /// Start and goal lie this far inside the subfield's boundary [m].
    pub boundary_margin: f64,
    /// Minimum straight-line distance between start and goal [m].
    pub min_distance: f64,
    /// Maximum straight-line distance between start and goal [m] (training episodes are short).
    pub max_distance: f64,
    /// No obstacle is placed within this radius of the start or the goal [m].
    pub clearance: f64,
}

impl StartGoal {
    fn check(&self, v: &mut Validator, field: Extent2) {
        v.non_negative("boundary_margin", self.boundary_margin, "m");
        v.non_negative("clearance", self.clearance, "m");
        let inner_x = field.x - 2.0 * self.boundary_margin;
        let inner_y = field.y - 2.0 * self.boundary_margin;
        let diagonal = (inner_x * inner_x + inner_y * inner_y).sqrt();
        v.field("max_distance", |v| {
            v.ensure(self.max_distance >= self.min_distance, || {
                format!("max_distance ({} m) is below min_distance ({} m)", self.max_distance, self.min_distance)
            })
        });
        v.field("min_distance", |v| {
            v.ensure(self.min_distance >= 0.0 && self.min_distance < diagonal, || {
                format!(
                    "no two boundary points of a {} × {} m field with margin {} m are {} m apart \
                     (the longest is {diagonal:.2} m); lower min_distance",
                    field.x, field.y, self.boundary_margin, self.min_distance
                )
            })
        });
    }
}

/// The training grid: `levels` rows of difficulty × `columns` subfields per row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingGrid {
    /// What the grid is for.
    pub description: String,
    /// The seed every subfield derives from.
    pub seed: u64,
    /// Rows of the grid = difficulty levels; L_min = 0, L_max = levels − 1.
    pub levels: u32,
    /// Subfields per row; split among the obstacle generators by their `columns`.
    pub columns: u32,
    /// Size of one subfield [m].
    pub subfield: Extent2,
    /// The obstacle generators and the columns each fills.
    pub obstacles: Vec<ObstacleGenerator>,
    /// Roughness for quadrupeds; wheeled robots train on flat ground (Section IV.A.5).
    pub terrain: RoughTerrain,
    /// How starts and goals are drawn in a subfield.
    pub start_goal: StartGoal,
}

impl Validate for TrainingGrid {
    fn validate(&self, v: &mut Validator) {
        v.count("levels", u64::from(self.levels), 10_000, "difficulty levels of the curriculum grid");
        v.field("subfield", |v| self.subfield.check(v));
        v.field("obstacles", |v| {
            v.ensure(!self.obstacles.is_empty(), || "declare at least one obstacle generator".into());
            self.obstacles.validate(v);
            for (i, g) in self.obstacles.iter().enumerate() {
                if self.obstacles[..i].iter().any(|other| other.name == g.name) {
                    v.index(i, |v| v.field("name", |v| v.error(format!("duplicate generator name {:?}", g.name))));
                }
            }
        });
        let assigned: u32 = self.obstacles.iter().map(|g| g.columns).sum();
        v.field("columns", |v| {
            v.ensure(assigned == self.columns, || {
                format!(
                    "the generators' columns add up to {assigned}, but the grid has {} columns; \
                     make them match",
                    self.columns
                )
            })
        });
        v.field("terrain", |v| self.terrain.validate(v));
        v.field("start_goal", |v| self.start_goal.check(v, self.subfield));
    }
}

/// Terrain per robot kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TerrainKind {
    /// Flat ground.
    Flat,
    /// Roughness of the environment's level, from the grid's ramp.
    Rough,
}

/// Terrain for each kind of robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainByKind {
    /// For quadrupeds.
    pub quadruped: TerrainKind,
    /// For wheeled robots.
    pub wheeled: TerrainKind,
}

/// Seeded unseen environments with the training grid's obstacle types.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalSuite {
    /// What the suite is for.
    pub description: String,
    /// Seed of the suite; environments are unseen because this differs from the grid's seed.
    pub seed: u64,
    /// Number of environments.
    pub environments: u32,
    /// The training grid whose generators, subfield size and roughness ramp are reused.
    pub grid: String,
    /// Levels the environments are drawn from, uniformly.
    pub levels: CountRange,
    /// Terrain for each kind of robot.
    pub terrain: TerrainByKind,
    /// How starts and goals are drawn.
    pub start_goal: StartGoal,
    /// Start/goal pairs shared by every evaluated robot, drawn by their geodesic length. Without
    /// it each robot gets its own pairs, only `start_goal`'s straight-line distances apply.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pairs: Option<TrialPairs>,
}

/// How the start/goal pairs of a suite are drawn: the same pairs for every robot, each one
/// connectable by a footprint of `footprint_radius` along a path of a length in `geodesic`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialPairs {
    /// Shortest-path (geodesic) length of a pair [m] (docs/evaluation.md derives 2–3.7 m).
    pub geodesic: Range,
    /// The footprint radius the paths are planned for when pairs are drawn [m]: a robot up to
    /// this wide can take every pair. Each robot's own ℓ is planned for its own footprint.
    pub footprint_radius: f64,
    /// Where in an obstacle field start and goal lie (houses draw them anywhere in free space).
    #[serde(default)]
    pub placement: PairPlacement,
    /// The share of an obstacle field's trials whose straight start-goal line must be blocked
    /// for the suite's footprint (so that the robot has to go around something); the others are
    /// drawn without regard to it. 0 leaves every pair to chance.
    #[serde(default)]
    pub blocked_share: f64,
}

/// Where a trial's start and goal are drawn in an obstacle field.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PairPlacement {
    /// On the boundary, `start_goal.boundary_margin` inside it (Section VI.A).
    #[default]
    Boundary,
    /// Anywhere at least `boundary_margin` inside the boundary, with no obstacle within
    /// `start_goal.clearance` of start or goal.
    Interior,
}

impl Validate for TrialPairs {
    fn validate(&self, v: &mut Validator) {
        v.field("geodesic", |v| self.geodesic.check(v, "m", true));
        v.positive("footprint_radius", self.footprint_radius, "m");
        v.field("blocked_share", |v| {
            v.ensure((0.0..=1.0).contains(&self.blocked_share), || {
                format!("a share lies in [0, 1], got {}", self.blocked_share)
            })
        });
    }
}

impl Validate for EvalSuite {
    fn validate(&self, v: &mut Validator) {
        v.count(
            "environments",
            u64::from(self.environments),
            1_000_000,
            "each environment is generated and kept for its trials",
        );
        v.field("levels", |v| self.levels.check(v));
        v.field("start_goal", |v| {
            v.non_negative("boundary_margin", self.start_goal.boundary_margin, "m");
            v.non_negative("min_distance", self.start_goal.min_distance, "m");
            v.field("max_distance", |v| {
                v.ensure(self.start_goal.max_distance >= self.start_goal.min_distance, || {
                    format!(
                        "max_distance ({} m) is below min_distance ({} m)",
                        self.start_goal.max_distance, self.start_goal.min_distance
                    )
                })
            });
            v.non_negative("clearance", self.start_goal.clearance, "m");
        });
        if let Some(pairs) = &self.pairs {
            v.field("pairs", |v| {
                pairs.validate(v);
                v.field("geodesic", |v| {
                    v.ensure(pairs.geodesic.max >= self.start_goal.min_distance, || {
                        format!(
                            "no pair can be shorter along its path ({} m) than in a straight line \
                            (start_goal.min_distance {} m)",
                            pairs.geodesic.max, self.start_goal.min_distance
                        )
                    })
                });
            });
        }
    }
}

/// A procedurally generated house: rooms off corridors, doorways, furniture-like obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProceduralHouse {
    /// What the house is for.
    pub description: String,
    /// The seed of its layout.
    pub seed: u64,
    /// Outer size of the house [m].
    pub footprint: Extent2,
    /// Rooms.
    pub rooms: CountRange,
    /// Minimum side length of a room [m].
    pub min_room_side: f64,
    /// [m]
    pub corridor_width: f64,
    /// [m]
    pub door_width: f64,
    /// [m]
    pub wall_height: f64,
    /// [m]
    pub wall_thickness: f64,
    /// Furniture pieces per room.
    pub furniture_per_room: CountRange,
    /// Footprint side of furniture pieces, sampled uniformly [m].
    pub furniture_size: Range,
    /// [m]
    pub furniture_height: Range,
}

impl Validate for ProceduralHouse {
    fn validate(&self, v: &mut Validator) {
        v.field("footprint", |v| self.footprint.check(v));
        v.field("rooms", |v| self.rooms.check(v));
        v.positive("min_room_side", self.min_room_side, "m");
        v.positive("corridor_width", self.corridor_width, "m");
        v.positive("door_width", self.door_width, "m");
        v.positive("wall_height", self.wall_height, "m");
        v.positive("wall_thickness", self.wall_thickness, "m");
        v.field("door_width", |v| {
            v.ensure(self.door_width < self.min_room_side, || {
                format!("a door ({} m) must fit in the smallest room side ({} m)", self.door_width, self.min_room_side)
            })
        });
        v.field("furniture_per_room", |v| self.furniture_per_room.check(v));
        v.field("furniture_size", |v| self.furniture_size.check(v, "m", true));
        v.field("furniture_height", |v| self.furniture_height.check(v, "m", true));
    }
}

/// Which mesh axis points up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum UpAxis {
    /// The mesh's y axis points up (Matterport, most OBJ exports).
    Y,
    /// The mesh's z axis points up.
    Z,
}

/// A house from a triangle mesh (OBJ), e.g. a converted Matterport3D house.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshHouse {
    /// What the house is.
    pub description: String,
    /// Mesh path, relative to this RON file.
    pub mesh: String,
    /// Which mesh axis points up.
    pub up_axis: UpAxis,
    /// Multiplies mesh coordinates to get metres.
    pub scale: f64,
    /// Height of the walkable floor in mesh units after scaling [m].
    pub floor_height: f64,
}

impl Validate for MeshHouse {
    fn validate(&self, v: &mut Validator) {
        v.field("mesh", |v| v.ensure(!self.mesh.trim().is_empty(), || "name the mesh file".into()));
        v.positive("scale", self.scale, "(factor)");
        v.finite("floor_height", self.floor_height);
    }
}

/// Houses with seeded start/goal pairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HouseSuite {
    /// What the suite is for.
    pub description: String,
    /// The seed of its start/goal pairs.
    pub seed: u64,
    /// Environment names of the houses (`houses/house_a`).
    pub houses: Vec<String>,
    /// Start/goal pairs sampled in each house.
    pub pairs_per_house: u32,
    /// Minimum geodesic start-goal distance [m], pairs drawn for each robot's own footprint.
    /// Give this or `pairs`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_geodesic_distance: Option<f64>,
    /// Pairs shared by every robot, by geodesic length (as an `EvalSuite`'s `pairs`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pairs: Option<TrialPairs>,
}

impl HouseSuite {
    /// The geodesic lengths a pair may have [m].
    pub fn geodesic(&self) -> Range {
        match (&self.pairs, self.min_geodesic_distance) {
            (Some(p), _) => p.geodesic,
            (None, min) => Range { min: min.unwrap_or(0.0), max: f64::INFINITY },
        }
    }
}

impl Validate for HouseSuite {
    fn validate(&self, v: &mut Validator) {
        v.field("houses", |v| v.ensure(!self.houses.is_empty(), || "list at least one house".into()));
        v.at_least_one("pairs_per_house", u64::from(self.pairs_per_house));
        match (self.min_geodesic_distance, &self.pairs) {
            (Some(min), None) => v.non_negative("min_geodesic_distance", min, "m"),
            (None, Some(pairs)) => v.field("pairs", |v| pairs.validate(v)),
            (Some(_), Some(_)) => v.field("min_geodesic_distance", |v| {
                v.error(
                    "give either min_geodesic_distance \
                (pairs for each robot) or pairs (shared by every robot), not both",
                )
            }),
            (None, None) => v.field("pairs", |v| {
                v.error(
                    "give pairs: (geodesic: (min: .., max: ..), footprint_radius: \
                ..) or min_geodesic_distance",
                )
            }),
        }
    }
}
