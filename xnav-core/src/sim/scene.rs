//! Static scene parts: heightfield terrain and obstacles, in the z-up world.

use rapier3d::prelude::*;

use super::{Role, add_ground_plane, world_groups};

/// A heightfield covering `[-size_x/2, size_x/2] × [-size_y/2, size_y/2]` around (cx, cy),
/// sampled `nx × ny` times from `height(x, y)` [m] in world coordinates.
pub fn add_heightfield(
    world: &mut PhysicsWorld,
    center: (f64, f64),
    size: (f64, f64),
    samples: (usize, usize),
    height: impl Fn(f64, f64) -> f64,
) -> ColliderHandle {
    let (nx, ny) = samples;
    let (sx, sy) = size;
    // parry's heightfield is y-up with rows along its z axis and columns along x; rotated +90°
    // about x, its z axis becomes the world's −y, so row i lies at y = +sy/2 − i·dy.
    let mut data = vec![0.0f32; nx * ny];
    for i in 0..ny {
        let y = center.1 + 0.5 * sy - sy * i as f64 / (ny - 1) as f64;
        for j in 0..nx {
            let x = center.0 - 0.5 * sx + sx * j as f64 / (nx - 1) as f64;
            data[i + j * ny] = height(x, y) as f32;
        }
    }
    let heights = rapier3d::parry::utils::Array2::new(ny, nx, data);
    let collider = ColliderBuilder::heightfield_with_flags(
        heights,
        Vector::new(sx as f32, 1.0, sy as f32),
        HeightFieldFlags::FIX_INTERNAL_EDGES,
    )
    .position(Pose::from_parts(
        Vector::new(center.0 as f32, center.1 as f32, 0.0),
        Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2),
    ))
    .friction(1.0)
    .collision_groups(world_groups())
    .user_data(Role::Ground as u128);
    let body = world.insert_body(RigidBodyBuilder::fixed());
    world.colliders.insert_with_parent(collider, body, &mut world.bodies)
}

/// A static obstacle: a box of half extents (hx, hy, hz) or an upright cylinder (radius, half
/// height), centred at (x, y, z) and turned `yaw` about z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObstacleShape {
    /// A box.
    Box {
        /// Half its size along x [m].
        hx: f64,
        /// Half its size along y [m].
        hy: f64,
        /// Half its height [m].
        hz: f64,
    },
    /// An upright cylinder.
    Cylinder {
        /// [m]
        radius: f64,
        /// Half its height [m].
        half_height: f64,
    },
}

/// Adds a fixed obstacle to `world` at `at`, turned `yaw` about z; its collider has the obstacle role.
pub fn add_obstacle(world: &mut PhysicsWorld, shape: ObstacleShape, at: (f64, f64, f64), yaw: f64) -> ColliderHandle {
    let builder = match shape {
        ObstacleShape::Box { hx, hy, hz } => ColliderBuilder::cuboid(hx as f32, hy as f32, hz as f32),
        ObstacleShape::Cylinder { radius, half_height } => ColliderBuilder::cylinder(half_height as f32, radius as f32),
    };
    let rotation = match shape {
        ObstacleShape::Box { .. } => Rotation::from_rotation_z(yaw as f32),
        // rapier's cylinders run along y: stand them up.
        ObstacleShape::Cylinder { .. } => Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2),
    };
    let collider = builder
        .position(Pose::from_parts(Vector::new(at.0 as f32, at.1 as f32, at.2 as f32), rotation))
        .friction(0.8)
        .collision_groups(world_groups())
        .user_data(Role::Obstacle as u128);
    let body = world.insert_body(RigidBodyBuilder::fixed());
    world.colliders.insert_with_parent(collider, body, &mut world.bodies)
}

/// A square pyramid with base side `size` and `height`, its base centred at (x, y, z).
pub fn add_pyramid(
    world: &mut PhysicsWorld,
    size: f64,
    height: f64,
    at: (f64, f64, f64),
    yaw: f64,
) -> Option<ColliderHandle> {
    let h = 0.5 * size as f32;
    let points = [
        Vector::new(-h, -h, 0.0),
        Vector::new(h, -h, 0.0),
        Vector::new(h, h, 0.0),
        Vector::new(-h, h, 0.0),
        Vector::new(0.0, 0.0, height as f32),
    ];
    let collider = ColliderBuilder::convex_hull(&points)?
        .position(Pose::from_parts(
            Vector::new(at.0 as f32, at.1 as f32, at.2 as f32),
            Rotation::from_rotation_z(yaw as f32),
        ))
        .friction(0.8)
        .collision_groups(world_groups())
        .user_data(Role::Obstacle as u128);
    let body = world.insert_body(RigidBodyBuilder::fixed());
    Some(world.colliders.insert_with_parent(collider, body, &mut world.bodies))
}

/// Builds a generated field: its terrain (a heightfield when rough, else a plane) and its
/// obstacles, each sunk `SINK` m into the ground so rough terrain leaves no gap under it.
pub fn add_field(world: &mut PhysicsWorld, field: &crate::world::field::Field) {
    use crate::config::environment::ObstacleShape as Kind;
    const SINK: f64 = 0.1;
    let t = &field.terrain;
    if t.max_deviation() > 0.0 {
        add_heightfield(world, (0.0, 0.0), (field.size.x, field.size.y), (t.nx, t.ny), |x, y| t.height(x, y));
    } else {
        add_ground_plane(world, 0.5 * field.size.x.max(field.size.y) as f32 + 20.0);
    }
    for o in &field.obstacles {
        let ground = t.height(o.x, o.y) - SINK;
        let full = o.height + SINK;
        match o.shape {
            Kind::Box => {
                add_obstacle(
                    world,
                    ObstacleShape::Box { hx: 0.5 * o.size, hy: 0.5 * o.size, hz: 0.5 * full },
                    (o.x, o.y, ground + 0.5 * full),
                    o.yaw,
                );
            }
            Kind::Cylinder => {
                add_obstacle(
                    world,
                    ObstacleShape::Cylinder { radius: 0.5 * o.size, half_height: 0.5 * full },
                    (o.x, o.y, ground + 0.5 * full),
                    0.0,
                );
            }
            Kind::Pyramid => {
                // Grown by the sink so the slope above ground is the pyramid's own.
                let grown = o.size * full / o.height;
                add_pyramid(world, grown, full, (o.x, o.y, ground), o.yaw);
            }
        }
    }
}

/// A static triangle mesh (a house). Its floor (upward-facing triangles at the mesh's lowest
/// height) is ground, as the terrain is; every other surface (walls, furniture) is an obstacle
/// to the robot's base. Counted as one obstacle, the floor made a wheeled robot "touch an
/// obstacle" in every step of every house trial.
pub fn add_trimesh(
    world: &mut PhysicsWorld,
    mesh: &crate::world::mesh::TriMesh,
) -> Result<(), crate::world::mesh::MeshError> {
    let vertices: Vec<Vector> =
        mesh.vertices.iter().map(|v| Vector::new(v[0] as f32, v[1] as f32, v[2] as f32)).collect();
    let (lo, _) = mesh.bounds();
    let (floor, rest): (Vec<[u32; 3]>, Vec<[u32; 3]>) = mesh.triangles.iter().partition(|t| is_floor(mesh, t, lo[2]));
    let body = world.insert_body(RigidBodyBuilder::fixed());
    for (triangles, role) in [(floor, Role::Ground), (rest, Role::Obstacle)] {
        if triangles.is_empty() {
            continue;
        }
        let collider =
            ColliderBuilder::trimesh_with_flags(vertices.clone(), triangles, TriMeshFlags::FIX_INTERNAL_EDGES)
                .map_err(|e| {
                    crate::world::mesh::MeshError::new(format!("the mesh is not a valid triangle mesh: {e:?}"))
                })?
                .friction(1.0)
                .collision_groups(world_groups())
                .user_data(role as u128);
        world.colliders.insert_with_parent(collider, body, &mut world.bodies);
    }
    Ok(())
}

/// Within this height of the mesh's lowest point a level triangle is floor [m].
const FLOOR_TOLERANCE: f64 = 0.01;

fn is_floor(mesh: &crate::world::mesh::TriMesh, triangle: &[u32; 3], lowest: f64) -> bool {
    let [a, b, c] = triangle.map(|i| mesh.vertices[i as usize]);
    let (u, v) = ([b[0] - a[0], b[1] - a[1], b[2] - a[2]], [c[0] - a[0], c[1] - a[1], c[2] - a[2]]);
    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let length = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let level = length > 0.0 && n[2].abs() > 0.99 * length;
    level && [a, b, c].iter().all(|p| p[2] < lowest + FLOOR_TOLERANCE)
}

/// The occupancy of a built world in a horizontal band: a cell is blocked when its column from
/// `floor + band.0` to `floor + band.1` intersects a surface (a wall, furniture), so floors and
/// ceilings outside the band do not count. (A mesh is hollow: the inside of a thick wall stays
/// free, but it is enclosed by blocked cells and unreachable.)
pub fn occupancy_of_world(
    world: &PhysicsWorld,
    origin: (f64, f64),
    size: (usize, usize),
    cell: f64,
    floor: f64,
    band: (f64, f64),
) -> crate::world::paths::Occupancy {
    let query = world.query_pipeline_with_filter(QueryFilter::default().groups(super::robot_groups()));
    let column = Cuboid::new(Vector::new(0.5 * cell as f32, 0.5 * cell as f32, 0.5 * (band.1 - band.0) as f32));
    let mid = floor + 0.5 * (band.0 + band.1);
    crate::world::paths::Occupancy::from_fn(origin, size.0, size.1, cell, |x, y| {
        let at = Pose::from_translation(Vector::new(x as f32, y as f32, mid as f32));
        query.intersect_shape(at, &column).next().is_some()
    })
}
