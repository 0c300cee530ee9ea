//! Houses for Table IV. The Matterport3D houses cannot be shipped, so a procedural generator
//! lays out rooms along a central corridor — walls, doorways, furniture-like boxes — and writes
//! the result as a triangle mesh (OBJ). Any OBJ, a converted MP3D house included, loads back
//! through [`crate::world::mesh`].
//!
//! Layout: the corridor runs along the house's longer side, through its middle; each side of it
//! is cut into rooms at least `min_room_side` wide, each room opening onto the corridor through
//! one door. Furniture boxes stand inside rooms, clear of a door's approach and of each other.

use crate::config::environment::ProceduralHouse;
use crate::rng::{Rng, derive};

/// An axis-aligned box: centre and half extents [m], z up, floor at z = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HouseBox {
    /// Centre [m].
    pub centre: [f64; 3],
    /// Half extents [m].
    pub half: [f64; 3],
    /// A wall or a piece of furniture.
    pub kind: BoxKind,
}

/// What a box of a house is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxKind {
    /// A wall (doorways are gaps between walls).
    Wall,
    /// A piece of furniture.
    Furniture,
}

/// A generated house: its walls and furniture, the floor spanning the footprint.
#[derive(Debug, Clone, PartialEq)]
pub struct House {
    /// Outer size [m], the house spanning [0, x] × [0, y].
    pub size: (f64, f64),
    /// Walls and furniture.
    pub boxes: Vec<HouseBox>,
    /// Rooms laid out.
    pub rooms: usize,
}

fn wall_x(x0: f64, x1: f64, y: f64, t: f64, h: f64) -> HouseBox {
    HouseBox {
        centre: [0.5 * (x0 + x1), y, 0.5 * h],
        half: [0.5 * (x1 - x0).abs(), 0.5 * t, 0.5 * h],
        kind: BoxKind::Wall,
    }
}

fn wall_y(y0: f64, y1: f64, x: f64, t: f64, h: f64) -> HouseBox {
    HouseBox {
        centre: [x, 0.5 * (y0 + y1), 0.5 * h],
        half: [0.5 * t, 0.5 * (y1 - y0).abs(), 0.5 * h],
        kind: BoxKind::Wall,
    }
}

/// Splits `length` into `n` parts each at least `min`, at random (fewer parts if it must).
fn partition(length: f64, n: usize, min: f64, rng: &mut Rng) -> Vec<f64> {
    let n = n.min((length / min).floor() as usize).max(1);
    let spare = length - n as f64 * min;
    let weights: Vec<f64> = (0..n).map(|_| rng.uniform(0.2, 1.0)).collect();
    let total: f64 = weights.iter().sum();
    weights.iter().map(|w| min + spare * w / total).collect()
}

/// Generates the house declared by `config`.
pub fn generate(config: &ProceduralHouse) -> House {
    let mut rng = Rng::new(derive(config.seed, &["house"]));
    // Work in a frame where the corridor runs along u (the longer side), then map back.
    let along_x = config.footprint.x >= config.footprint.y;
    let (length, depth) =
        if along_x { (config.footprint.x, config.footprint.y) } else { (config.footprint.y, config.footprint.x) };
    let (t, h, door) = (config.wall_thickness, config.wall_height, config.door_width);
    let c0 = 0.5 * (depth - config.corridor_width);
    let c1 = 0.5 * (depth + config.corridor_width);
    let rooms_total = config.rooms.min + rng.below(u64::from(config.rooms.max - config.rooms.min) + 1) as u32;
    let per_side = [rooms_total.div_ceil(2) as usize, (rooms_total / 2) as usize];

    let mut boxes = vec![
        wall_x(0.0, length, 0.0, t, h),
        wall_x(0.0, length, depth, t, h),
        wall_y(0.0, depth, 0.0, t, h),
        wall_y(0.0, depth, length, t, h),
    ];
    let mut rooms = 0;
    for (side, &count) in per_side.iter().enumerate() {
        let (y_room0, y_room1, y_corridor_wall) = if side == 0 { (0.0, c0, c0) } else { (c1, depth, c1) };
        let widths = partition(length, count.max(1), config.min_room_side, &mut rng);
        let mut u = 0.0;
        for (k, width) in widths.iter().enumerate() {
            let (u0, u1) = (u, u + width);
            u = u1;
            rooms += 1;
            // The wall to the corridor, with one door.
            let door_at = rng.uniform(u0 + 0.5 * door + t, (u1 - 0.5 * door - t).max(u0 + 0.5 * door + t));
            boxes.push(wall_x(u0, door_at - 0.5 * door, y_corridor_wall, t, h));
            boxes.push(wall_x(door_at + 0.5 * door, u1, y_corridor_wall, t, h));
            if k + 1 < widths.len() {
                boxes.push(wall_y(y_room0, y_room1, u1, t, h));
            }
            // Furniture, clear of the door's approach and of each other.
            let pieces = config.furniture_per_room.min
                + rng.below(u64::from(config.furniture_per_room.max - config.furniture_per_room.min) + 1) as u32;
            let door_y = y_corridor_wall;
            let mut placed: Vec<HouseBox> = Vec::new();
            for _ in 0..pieces {
                for _ in 0..50 {
                    let (a, b) = (
                        rng.uniform(config.furniture_size.min, config.furniture_size.max),
                        rng.uniform(config.furniture_size.min, config.furniture_size.max),
                    );
                    let height = rng.uniform(config.furniture_height.min, config.furniture_height.max);
                    let margin = t + 0.2;
                    let (lo_u, hi_u) = (u0 + margin + 0.5 * a, u1 - margin - 0.5 * a);
                    let (lo_v, hi_v) = (y_room0 + margin + 0.5 * b, y_room1 - margin - 0.5 * b);
                    if lo_u >= hi_u || lo_v >= hi_v {
                        break;
                    }
                    let (cu, cv) = (rng.uniform(lo_u, hi_u), rng.uniform(lo_v, hi_v));
                    let near_door = (cu - door_at).abs() < 0.5 * a + door && (cv - door_y).abs() < 0.5 * b + 1.2;
                    let overlaps = placed.iter().any(|p| {
                        (p.centre[0] - cu).abs() < p.half[0] + 0.5 * a + 0.6
                            && (p.centre[1] - cv).abs() < p.half[1] + 0.5 * b + 0.6
                    });
                    if !near_door && !overlaps {
                        placed.push(HouseBox {
                            centre: [cu, cv, 0.5 * height],
                            half: [0.5 * a, 0.5 * b, 0.5 * height],
                            kind: BoxKind::Furniture,
                        });
                        break;
                    }
                }
            }
            boxes.extend(placed);
        }
    }
    if !along_x {
        for b in &mut boxes {
            b.centre.swap(0, 1);
            b.half.swap(0, 1);
        }
    }
    House { size: (config.footprint.x, config.footprint.y), boxes, rooms }
}

impl House {
    /// The house as an OBJ triangle mesh (z up, metres): a floor quad and every box.
    pub fn to_obj(&self, comment: &str) -> String {
        let mut out = format!(
            "# {comment}\n# xnav procedural house, {} × {} m, {} rooms, z up, metres\n",
            self.size.0, self.size.1, self.rooms
        );
        out.push_str(&format!(
            "v 0 0 0\nv {} 0 0\nv {} {} 0\nv 0 {} 0\nf 1 2 3\nf 1 3 4\n",
            self.size.0, self.size.0, self.size.1, self.size.1
        ));
        let mut base = 5;
        for b in &self.boxes {
            let [cx, cy, cz] = b.centre;
            let [hx, hy, hz] = b.half;
            for (sx, sy, sz) in [
                (-1., -1., -1.),
                (1., -1., -1.),
                (1., 1., -1.),
                (-1., 1., -1.),
                (-1., -1., 1.),
                (1., -1., 1.),
                (1., 1., 1.),
                (-1., 1., 1.),
            ] {
                out.push_str(&format!("v {:.4} {:.4} {:.4}\n", cx + sx * hx, cy + sy * hy, cz + sz * hz));
            }
            for [a, b2, c] in [
                [0, 2, 1],
                [0, 3, 2],
                [4, 5, 6],
                [4, 6, 7],
                [0, 1, 5],
                [0, 5, 4],
                [1, 2, 6],
                [1, 6, 5],
                [2, 3, 7],
                [2, 7, 6],
                [3, 0, 4],
                [3, 4, 7],
            ] {
                out.push_str(&format!("f {} {} {}\n", base + a, base + b2, base + c));
            }
            base += 8;
        }
        out
    }
}

/// A start, a goal and the geodesic length between them [m].
pub type Pair = ((f64, f64), (f64, f64), f64);

/// Start/goal pairs in free space of `occupancy` (already inflated by the robot's radius) whose
/// geodesic distance lies in `geodesic`, drawn from `seed`; each with its path length.
pub fn sample_pairs(
    occupancy: &crate::world::paths::Occupancy,
    count: usize,
    geodesic: crate::config::common::Range,
    seed: u64,
) -> Vec<Pair> {
    let min_distance = geodesic.min;
    use crate::world::paths::shortest_path;
    let mut rng = Rng::new(seed);
    let mut pairs = Vec::with_capacity(count);
    let free: Vec<(usize, usize)> = (0..occupancy.ny)
        .flat_map(|j| (0..occupancy.nx).map(move |i| (i, j)))
        .filter(|c| !occupancy.is_blocked(*c))
        .collect();
    if free.is_empty() {
        return pairs;
    }
    // A bounded range needs more draws: most random pairs in a house are too far apart.
    let attempts = if geodesic.max.is_finite() { count * 400 } else { count * 50 };
    for _ in 0..attempts {
        if pairs.len() == count {
            break;
        }
        let a = occupancy.centre(free[rng.below(free.len() as u64) as usize]);
        let b = occupancy.centre(free[rng.below(free.len() as u64) as usize]);
        let straight = (a.0 - b.0).hypot(a.1 - b.1);
        if straight < 0.5 * min_distance || straight > geodesic.max {
            continue;
        }
        if let Some(length) = shortest_path(occupancy, a, b).length()
            && geodesic.contains(length)
        {
            pairs.push((a, b, length));
        }
    }
    pairs
}

/// The triangle mesh of a house environment file (generated, or read relative to `ron_dir`) and
/// the height of its walkable floor.
pub fn house_mesh(
    env: &crate::config::environment::EnvironmentFile,
    ron_dir: &std::path::Path,
) -> Result<(crate::world::mesh::TriMesh, f64), crate::world::mesh::MeshError> {
    use crate::config::environment::{EnvironmentFile, UpAxis};
    match env {
        EnvironmentFile::ProceduralHouse(config) => {
            let obj = generate(config).to_obj("generated");
            Ok((crate::world::mesh::parse_obj(&obj, UpAxis::Z, 1.0)?, 0.0))
        }
        EnvironmentFile::MeshHouse(m) => {
            Ok((crate::world::mesh::read_obj(&ron_dir.join(&m.mesh), m.up_axis, m.scale)?, m.floor_height))
        }
        other => Err(crate::world::mesh::MeshError::new(format!("a {} is not a house", other.variant_name()))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::common::{CountRange, Extent2, Range};

    fn config(seed: u64, x: f64, y: f64) -> ProceduralHouse {
        ProceduralHouse {
            description: String::new(),
            seed,
            footprint: Extent2 { x, y },
            rooms: CountRange { min: 6, max: 9 },
            min_room_side: 3.0,
            corridor_width: 1.6,
            door_width: 1.0,
            wall_height: 2.5,
            wall_thickness: 0.15,
            furniture_per_room: CountRange { min: 1, max: 4 },
            furniture_size: Range { min: 0.4, max: 1.4 },
            furniture_height: Range { min: 0.4, max: 1.2 },
        }
    }

    #[test]
    fn houses_are_seeded_and_have_rooms_walls_and_furniture_inside_their_footprint() {
        let a = generate(&config(1, 22.0, 25.0));
        assert_eq!(a, generate(&config(1, 22.0, 25.0)));
        assert_ne!(a, generate(&config(2, 22.0, 25.0)));
        assert!((6..=9).contains(&a.rooms), "{}", a.rooms);
        assert!(a.boxes.iter().any(|b| b.kind == BoxKind::Furniture));
        for b in &a.boxes {
            for i in 0..2 {
                let size = if i == 0 { a.size.0 } else { a.size.1 };
                assert!(b.centre[i] - b.half[i] >= -0.1 && b.centre[i] + b.half[i] <= size + 0.1, "{b:?}");
            }
        }
        let obj = a.to_obj("test");
        let mesh = crate::world::mesh::parse_obj(&obj, crate::config::environment::UpAxis::Z, 1.0).unwrap();
        assert_eq!(mesh.triangles.len(), 2 + 12 * a.boxes.len());
    }
}
