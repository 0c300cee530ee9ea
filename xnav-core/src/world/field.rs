//! Obstacle fields: one 10 × 10 m subfield of the curriculum grid, or one environment of the
//! evaluation suite, generated from its config and a seed. Coordinates are local to the field:
//! the origin at its centre, x and y in [−size/2, size/2], z up.

use crate::config::common::Extent2;
use crate::config::environment::{Difficulty, EvalSuite, ObstacleGenerator, ObstacleShape, StartGoal, TrainingGrid};
use crate::rng::{Rng, derive};

/// One placed obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// Box, pyramid or cylinder.
    pub shape: ObstacleShape,
    /// Centre of the footprint [m].
    pub x: f64,
    /// [m]
    pub y: f64,
    /// Rotation about z [rad] (boxes and pyramids).
    pub yaw: f64,
    /// Footprint side (box, pyramid base) or diameter (cylinder) [m].
    pub size: f64,
    /// [m]
    pub height: f64,
}

impl Obstacle {
    /// Radius of the circle that contains the footprint [m].
    pub fn bounding_radius(&self) -> f64 {
        match self.shape {
            ObstacleShape::Cylinder => 0.5 * self.size,
            ObstacleShape::Box | ObstacleShape::Pyramid => 0.5 * self.size * std::f64::consts::SQRT_2,
        }
    }

    /// Whether the footprint, grown by `margin`, contains (px, py).
    pub fn covers(&self, px: f64, py: f64, margin: f64) -> bool {
        let (dx, dy) = (px - self.x, py - self.y);
        match self.shape {
            ObstacleShape::Cylinder => dx.hypot(dy) <= 0.5 * self.size + margin,
            ObstacleShape::Box | ObstacleShape::Pyramid => {
                let (s, c) = self.yaw.sin_cos();
                let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
                let h = 0.5 * self.size;
                let ox = (lx.abs() - h).max(0.0);
                let oy = (ly.abs() - h).max(0.0);
                ox.hypot(oy) <= margin
            }
        }
    }

    /// Height of the obstacle's top surface above the ground at (px, py), 0 outside [m].
    pub fn height_at(&self, px: f64, py: f64) -> f64 {
        if !self.covers(px, py, 0.0) {
            return 0.0;
        }
        match self.shape {
            ObstacleShape::Box | ObstacleShape::Cylinder => self.height,
            ObstacleShape::Pyramid => {
                let (s, c) = self.yaw.sin_cos();
                let (dx, dy) = (px - self.x, py - self.y);
                let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
                let h = 0.5 * self.size;
                self.height * (1.0 - lx.abs().max(ly.abs()) / h).max(0.0)
            }
        }
    }
}

/// A terrain heightmap on a regular grid of `cell`-spaced samples covering the field.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    /// Distance between samples [m].
    pub cell: f64,
    /// Samples along x.
    pub nx: usize,
    /// Samples along y.
    pub ny: usize,
    /// Heights [m], row-major: `heights[iy * nx + ix]` at x = −size_x/2 + ix·cell, y = −size_y/2 + iy·cell.
    pub heights: Vec<f64>,
    /// The field it covers [m].
    pub size: Extent2,
}

impl Terrain {
    /// Flat ground over `size`, sampled every `cell` metres.
    pub fn flat(size: Extent2, cell: f64) -> Self {
        let nx = (size.x / cell).round() as usize + 1;
        let ny = (size.y / cell).round() as usize + 1;
        Self { cell, nx, ny, heights: vec![0.0; nx * ny], size }
    }

    /// Bilinearly interpolated height at (x, y) [m]; clamped to the field's edge.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let fx = ((x + 0.5 * self.size.x) / self.cell).clamp(0.0, (self.nx - 1) as f64);
        let fy = ((y + 0.5 * self.size.y) / self.cell).clamp(0.0, (self.ny - 1) as f64);
        let (ix, iy) = ((fx.floor() as usize).min(self.nx - 2), (fy.floor() as usize).min(self.ny - 2));
        let (tx, ty) = (fx - ix as f64, fy - iy as f64);
        let h = |i: usize, j: usize| self.heights[j * self.nx + i];
        let a = h(ix, iy) * (1.0 - tx) + h(ix + 1, iy) * tx;
        let b = h(ix, iy + 1) * (1.0 - tx) + h(ix + 1, iy + 1) * tx;
        a * (1.0 - ty) + b * ty
    }

    /// The largest |height| [m].
    pub fn max_deviation(&self) -> f64 {
        self.heights.iter().fold(0.0f64, |m, h| m.max(h.abs()))
    }
}

/// One generated field: terrain, obstacles, and an episode's start and goal.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Its size [m].
    pub size: Extent2,
    /// The curriculum level it was made for.
    pub level: u32,
    /// The obstacle generator that made it.
    pub generator: String,
    /// The ground.
    pub terrain: Terrain,
    /// The obstacles.
    pub obstacles: Vec<Obstacle>,
    /// The start (x, y) [m].
    pub start: (f64, f64),
    /// The goal (x, y) [m].
    pub goal: (f64, f64),
    /// The seed everything above was drawn from.
    pub seed: u64,
}

/// Rough terrain: uniform heights in [−r, r] on a lattice twice the cell size, bilinearly
/// interpolated onto the cells, so slopes stay walkable; r is the level's roughness, and the
/// ground within `flat_radius` of `keep_flat` points is levelled.
fn rough_terrain(
    size: Extent2,
    cell: f64,
    roughness: f64,
    rng: &mut Rng,
    keep_flat: &[(f64, f64)],
    flat_radius: f64,
) -> Terrain {
    let mut terrain = Terrain::flat(size, cell);
    if roughness <= 0.0 {
        return terrain;
    }
    let coarse = Terrain::flat(size, 2.0 * cell);
    let coarse_heights: Vec<f64> = (0..coarse.heights.len()).map(|_| rng.uniform(-roughness, roughness)).collect();
    let coarse = Terrain { heights: coarse_heights, ..coarse };
    for iy in 0..terrain.ny {
        for ix in 0..terrain.nx {
            let x = -0.5 * size.x + ix as f64 * cell;
            let y = -0.5 * size.y + iy as f64 * cell;
            let flat = keep_flat.iter().any(|(px, py)| (x - px).hypot(y - py) < flat_radius);
            terrain.heights[iy * terrain.nx + ix] = if flat { 0.0 } else { coarse.height(x, y) };
        }
    }
    terrain
}

/// A point on the boundary of the field, `margin` inside it, uniform along the perimeter.
fn boundary_point(size: Extent2, margin: f64, rng: &mut Rng) -> (f64, f64) {
    let (hx, hy) = (0.5 * size.x - margin, 0.5 * size.y - margin);
    let perimeter = 4.0 * (hx + hy);
    let mut s = rng.uniform(0.0, perimeter);
    for (length, point) in [
        (2.0 * hx, Box::new(|t: f64| (-hx + t, -hy)) as Box<dyn Fn(f64) -> (f64, f64)>),
        (2.0 * hy, Box::new(|t: f64| (hx, -hy + t))),
        (2.0 * hx, Box::new(|t: f64| (hx - t, hy))),
        (2.0 * hy, Box::new(|t: f64| (-hx, hy - t))),
    ] {
        if s <= length {
            return point(s);
        }
        s -= length;
    }
    (-hx, -hy)
}

/// A start and a goal on the boundary, between `min_distance` and `max_distance` apart.
pub fn sample_start_goal(size: Extent2, sg: &StartGoal, rng: &mut Rng) -> ((f64, f64), (f64, f64)) {
    let apart = |a: (f64, f64), b: (f64, f64)| {
        let d = (b.0 - a.0).hypot(b.1 - a.1);
        d >= sg.min_distance && d <= sg.max_distance
    };
    let mut best = (boundary_point(size, sg.boundary_margin, rng), boundary_point(size, sg.boundary_margin, rng));
    for _ in 0..1000 {
        if apart(best.0, best.1) {
            break;
        }
        best = (boundary_point(size, sg.boundary_margin, rng), boundary_point(size, sg.boundary_margin, rng));
    }
    best
}

/// Obstacle count and size of a generator at a level.
pub fn count_and_size(generator: &ObstacleGenerator, level: u32, levels: u32) -> (usize, f64) {
    match generator.difficulty {
        Difficulty::Density { count, size } => (count.at(level, levels).round().max(0.0) as usize, size),
        Difficulty::Size { size, count } => (count as usize, size.at(level, levels)),
    }
}

/// Places obstacles uniformly, keeping `clearance` free around start and goal; an obstacle that
/// finds no free place in 200 draws is left out.
fn place_obstacles(
    generator: &ObstacleGenerator,
    level: u32,
    levels: u32,
    size: Extent2,
    keep_clear: &[(f64, f64)],
    clearance: f64,
    rng: &mut Rng,
) -> Vec<Obstacle> {
    let (count, footprint) = count_and_size(generator, level, levels);
    let mut obstacles = Vec::with_capacity(count);
    for _ in 0..count {
        for _ in 0..200 {
            let o = Obstacle {
                shape: generator.shape,
                x: rng.uniform(-0.5 * size.x, 0.5 * size.x),
                y: rng.uniform(-0.5 * size.y, 0.5 * size.y),
                yaw: rng.uniform(0.0, std::f64::consts::FRAC_PI_2),
                size: footprint,
                height: rng.uniform(generator.height.min, generator.height.max),
            };
            if keep_clear.iter().all(|(px, py)| !o.covers(*px, *py, clearance)) {
                obstacles.push(o);
                break;
            }
        }
    }
    obstacles
}

/// The generator of a grid column (columns are assigned to generators in their order).
pub fn generator_of_column(grid: &TrainingGrid, column: u32) -> &ObstacleGenerator {
    let mut first = 0;
    for g in &grid.obstacles {
        if column < first + g.columns {
            return g;
        }
        first += g.columns;
    }
    grid.obstacles.last().expect("a validated grid has generators")
}

/// Subfield (level, column) of the training grid, episode `episode` of it. `rough` applies the
/// level's roughness (quadrupeds); wheeled robots train on flat ground.
pub fn training_subfield(grid: &TrainingGrid, level: u32, column: u32, episode: u64, rough: bool) -> Field {
    let seed = derive(grid.seed, &["subfield", &level.to_string(), &column.to_string(), &episode.to_string()]);
    let generator = generator_of_column(grid, column);
    build(grid, generator, level, seed, rough, &grid.start_goal)
}

/// A square of `size` metres of the grid's rough terrain at `level`, without obstacles, levelled
/// within 0.5 m of its centre where the robot starts (the locomotion task's ground; start and
/// goal both at the centre).
pub fn walking_field(grid: &TrainingGrid, level: u32, size: f64, seed: u64) -> Field {
    let mut rng = Rng::new(seed);
    let extent = Extent2 { x: size, y: size };
    let roughness = grid.terrain.roughness.at(level, grid.levels);
    let terrain = rough_terrain(extent, grid.terrain.cell_size, roughness, &mut rng, &[(0.0, 0.0)], 0.5);
    Field {
        size: extent,
        level,
        generator: "walking".into(),
        terrain,
        obstacles: Vec::new(),
        start: (0.0, 0.0),
        goal: (0.0, 0.0),
        seed,
    }
}

/// Environment `index` of an evaluation suite.
pub fn eval_environment(suite: &EvalSuite, grid: &TrainingGrid, index: u32, rough: bool) -> Field {
    let seed = derive(suite.seed, &["eval-environment", &index.to_string()]);
    let mut rng = Rng::new(seed);
    let span = u64::from(suite.levels.max - suite.levels.min) + 1;
    let level = suite.levels.min + rng.below(span) as u32;
    let generator = &grid.obstacles[rng.below(grid.obstacles.len() as u64) as usize];
    build(grid, generator, level, derive(seed, &["field"]), rough, &suite.start_goal)
}

fn build(
    grid: &TrainingGrid,
    generator: &ObstacleGenerator,
    level: u32,
    seed: u64,
    rough: bool,
    sg: &StartGoal,
) -> Field {
    let mut rng = Rng::new(seed);
    let size = grid.subfield;
    let (start, goal) = sample_start_goal(size, sg, &mut rng);
    let obstacles = place_obstacles(generator, level, grid.levels, size, &[start, goal], sg.clearance, &mut rng);
    let roughness = if rough { grid.terrain.roughness.at(level, grid.levels) } else { 0.0 };
    let terrain = rough_terrain(size, grid.terrain.cell_size, roughness, &mut rng, &[start, goal], sg.clearance);
    Field { size, level, generator: generator.name.clone(), terrain, obstacles, start, goal, seed }
}

/// A start and a goal anywhere at least `sg.boundary_margin` inside the field, `sg.min_distance`
/// to `sg.max_distance` apart in a straight line, with no obstacle within `sg.clearance` of
/// either; `None` when 100 draws found none.
pub fn sample_interior_start_goal(field: &Field, sg: &StartGoal, rng: &mut Rng) -> Option<((f64, f64), (f64, f64))> {
    let (hx, hy) = (0.5 * field.size.x - sg.boundary_margin, 0.5 * field.size.y - sg.boundary_margin);
    let clear = |p: (f64, f64)| field.obstacles.iter().all(|o| !o.covers(p.0, p.1, sg.clearance));
    for _ in 0..100 {
        let start = (rng.uniform(-hx, hx), rng.uniform(-hy, hy));
        let distance = rng.uniform(sg.min_distance, sg.max_distance);
        let heading = rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
        let goal = (start.0 + distance * heading.cos(), start.1 + distance * heading.sin());
        if goal.0.abs() <= hx && goal.1.abs() <= hy && clear(start) && clear(goal) {
            return Some((start, goal));
        }
    }
    None
}
