//! Exteroception by ray casting against the world (never the robot itself): the depth camera,
//! its conversion to the unified laser scan (Section IV.B.1), and the privileged height scan.
//!
//! Depth → laser: every pixel's ray hit is projected onto the horizontal plane through the
//! camera, in the robot's heading frame (yaw only), giving an azimuth and a planar distance. A
//! pixel counts as an obstacle only if its hit point stands more than `obstacle_min_height`
//! above the ground beneath it (the terrain height there), so the floor, however rough, never
//! becomes an obstacle; this is the test a real robot makes with a ground-plane estimate. The
//! obstacle pixels are binned at evenly spaced azimuths across the camera's horizontal field of
//! view (one bin per image column), each bin keeping its nearest distance, and the bins are
//! linearly interpolated onto the unified rays — between two returns only: next to a bin with no
//! return the nearer sample's value is taken, so no obstacle is invented at an in-between range.
//! Unified rays outside the camera's view, and bins that saw no obstacle, read the maximum range.
//!
//! An obstacle nearer than the camera's `near` limit has no depth. `LaserScan::too_close` says
//! what its rays read: nothing (the maximum range) or the laser's minimum range.

use glam::{DQuat, DVec3};
use rapier3d::prelude::*;

use super::robot_groups;
use crate::config::experiment::{HeightScan, LaserScan, TooClose};
use crate::config::robot::DepthCamera;

/// One depth image: z-depth along the optical axis [m] and the world point each pixel hit.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Pixels across.
    pub width: usize,
    /// Pixels down.
    pub height: usize,
    /// Row-major, `depth[v * width + u]`; the far limit where nothing was hit, the near limit where
    /// the surface is nearer than the camera can range.
    pub depth: Vec<f32>,
    /// The hit point of each pixel in the world, `None` where nothing was hit within range.
    pub hits: Vec<Option<DVec3>>,
    /// The hit point of each pixel whose surface lies nearer than the camera's `near` limit
    /// (its depth reads `near`), for the floor test of [`depth_to_laser`].
    pub too_close: Vec<Option<DVec3>>,
}

/// The camera's world pose from its robot's base pose and its mount.
pub fn camera_pose(base_position: DVec3, base_rotation: DQuat, camera: &DepthCamera) -> (DVec3, DQuat) {
    let mount = DVec3::new(camera.position.x, camera.position.y, camera.position.z);
    (base_position + base_rotation * mount, base_rotation * DQuat::from_rotation_y(camera.pitch_down))
}

/// The unit ray of pixel (u, v) in the camera frame (x along the optical axis, y left, z up).
pub fn pixel_ray(camera: &DepthCamera, u: usize, v: usize) -> DVec3 {
    let (w, h) = (f64::from(camera.width), f64::from(camera.height));
    let a = (0.5 * camera.horizontal_fov).tan() * (1.0 - 2.0 * (u as f64 + 0.5) / w);
    let b = (0.5 * camera.vertical_fov).tan() * (1.0 - 2.0 * (v as f64 + 0.5) / h);
    DVec3::new(1.0, a, b).normalize()
}

fn v3(v: DVec3) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Renders the depth image of `camera` at the world pose `(position, rotation)`.
pub fn depth_image(world: &PhysicsWorld, position: DVec3, rotation: DQuat, camera: &DepthCamera) -> DepthImage {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let mut depth = vec![camera.far as f32; w * h];
    let mut hits = vec![None; w * h];
    let mut too_close = vec![None; w * h];
    let query = world.query_pipeline_with_filter(QueryFilter::default().groups(robot_groups()));
    let origin = v3(position);
    for v in 0..h {
        for u in 0..w {
            let local = pixel_ray(camera, u, v);
            let dir = rotation * local;
            let max_t = camera.far / local.x;
            if let Some((_, t)) = query.cast_ray(&Ray::new(origin, v3(dir)), max_t as f32, true) {
                let t = f64::from(t);
                let z_depth = t * local.x;
                if z_depth >= camera.near {
                    depth[v * w + u] = z_depth as f32;
                    hits[v * w + u] = Some(position + dir * t);
                } else {
                    depth[v * w + u] = camera.near as f32;
                    too_close[v * w + u] = Some(position + dir * t);
                }
            }
        }
    }
    DepthImage { width: w, height: h, depth, hits, too_close }
}

/// Converts a depth image into the unified laser scan. Ray k looks at azimuth
/// `−fov/2 + k·fov/(rays − 1)` in the robot's heading frame (k = 0 is the rightmost ray).
pub fn depth_to_laser(
    image: &DepthImage,
    camera_position: DVec3,
    heading: f64,
    camera: &DepthCamera,
    laser: &LaserScan,
    obstacle_min_height: f64,
    ground_height: &dyn Fn(f64, f64) -> f64,
) -> Vec<f32> {
    let (sin, cos) = (-heading).sin_cos();
    let planar = |p: DVec3| {
        let d = p - camera_position;
        (cos * d.x - sin * d.y, sin * d.x + cos * d.y)
    };
    // 1. Per image column, the nearest obstacle pixel: its azimuth and planar distance; a column
    //    that sees no obstacle reads the maximum range at its centre ray's azimuth.
    let mut samples: Vec<(f64, f64)> = Vec::with_capacity(image.width);
    for u in 0..image.width {
        let mut nearest: Option<(f64, f64)> = None;
        for v in 0..image.height {
            let i = v * image.width + u;
            let (hit, too_close) = match (image.hits[i], image.too_close[i], laser.too_close) {
                (Some(hit), _, _) => (hit, false),
                (None, Some(hit), TooClose::MinimumRange) => (hit, true),
                _ => continue,
            };
            if hit.z - ground_height(hit.x, hit.y) <= obstacle_min_height {
                continue;
            }
            let (x, y) = planar(hit);
            // Its range is unknown, only below the camera's: it reads the laser's minimum.
            let r = if too_close { 0.0 } else { x.hypot(y) };
            if nearest.is_none_or(|(_, best)| r < best) {
                nearest = Some((y.atan2(x), r));
            }
        }
        let centre = pixel_ray(camera, u, image.height / 2);
        let centre_azimuth = centre.y.atan2(centre.x);
        samples.push(nearest.unwrap_or((centre_azimuth, f64::INFINITY)));
    }
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    let interpolate = |points: &[(f64, f64)], angle: f64| -> f64 {
        let i = points.partition_point(|(a, _)| *a < angle);
        // No return stays infinite between the stages; only the final rays are clamped.
        let clamp = |r: f64| if r.is_finite() { r.min(laser.max_range) } else { r };
        match (i.checked_sub(1).map(|j| points[j]), points.get(i).copied()) {
            (Some((a0, r0)), Some((a1, r1))) if a1 > a0 => {
                let t = (angle - a0) / (a1 - a0);
                if r0.is_finite() && r1.is_finite() {
                    clamp(r0) * (1.0 - t) + clamp(r1) * t
                } else {
                    // Between a return and no return, invent no obstacle at an in-between range.
                    clamp(if t < 0.5 { r0 } else { r1 })
                }
            }
            (Some((_, r)), _) | (None, Some((_, r))) => clamp(r),
            (None, None) => f64::INFINITY,
        }
    };
    // 2. Distances at evenly spaced angles across the camera's field of view.
    let half_fov = 0.5 * camera.horizontal_fov;
    let n = image.width.max(2);
    let even: Vec<(f64, f64)> = (0..n)
        .map(|k| {
            let angle = -half_fov + camera.horizontal_fov * k as f64 / (n - 1) as f64;
            (angle, interpolate(&samples, angle))
        })
        .collect();
    // 3. Interpolated onto the unified rays; rays outside the camera's view read the maximum.
    (0..laser.rays)
        .map(|k| {
            let phi = -0.5 * laser.fov + laser.fov * k as f64 / (laser.rays.max(2) - 1) as f64;
            let r = if phi.abs() > half_fov { laser.max_range } else { interpolate(&even, phi).min(laser.max_range) };
            r.clamp(laser.min_range, laser.max_range) as f32
        })
        .collect()
}

/// The privileged height scan: for each grid point around the robot (heading frame), the base
/// height minus the height of the terrain-or-obstacle surface below it [m], x-major.
pub fn height_scan(world: &PhysicsWorld, base_position: DVec3, heading: f64, scan: &HeightScan) -> Vec<f32> {
    let mut out = Vec::new();
    height_scan_into(world, base_position, heading, scan, &mut out);
    out
}

/// [`height_scan`] appended to `out`, for loops that reuse their buffers.
///
/// Every ray is vertical and they all fall in one small footprint, so the colliders the footprint
/// overlaps are found once and each ray is cast against them alone, instead of descending the
/// world's BVH 441 times. The result is the BVH cast's to the bit (each collider's ray cast is the
/// same call; the nearest of them wins either way): `the_height_scan_matches_the_bvh_cast_to_the_bit`
/// in tests/worlds.rs.
pub fn height_scan_into(
    world: &PhysicsWorld,
    base_position: DVec3,
    heading: f64,
    scan: &HeightScan,
    out: &mut Vec<f32>,
) {
    let query = world.query_pipeline_with_filter(QueryFilter::default().groups(robot_groups()));
    let (nx, ny) = scan.points();
    let (sin, cos) = heading.sin_cos();
    let top = base_position.z + 5.0;
    let point = |ix: usize, iy: usize| {
        let (lx, ly) = (scan.x.min + ix as f64 * scan.spacing, scan.y.min + iy as f64 * scan.spacing);
        ((base_position.x + cos * lx - sin * ly) as f32, (base_position.y + sin * lx + cos * ly) as f32)
    };
    let (mut lo, mut hi) = (
        Vector::new(f32::MAX, f32::MAX, (top - HEIGHT_SCAN_REACH) as f32),
        Vector::new(f32::MIN, f32::MIN, top as f32),
    );
    for (ix, iy) in [(0, 0), (nx - 1, 0), (0, ny - 1), (nx - 1, ny - 1)] {
        let (x, y) = point(ix, iy);
        (lo.x, lo.y, hi.x, hi.y) = (lo.x.min(x), lo.y.min(y), hi.x.max(x), hi.y.max(y));
    }
    let margin = Vector::new(1.0e-3, 1.0e-3, 1.0e-3);
    let footprint = Aabb::new(lo - margin, hi + margin);
    // With their boxes: a ray outside a collider's box cannot hit it, and that test is what spares
    // the BVH the convex (pyramid) ray casts that miss. Loosened by a millimetre, as the BVH's
    // boxes are: a shape's own ray cast counts hits on its boundary, which rounding can put a
    // hair outside its exact box (a heightfield's edge).
    let candidates: Vec<(&Collider, Aabb)> = query
        .intersect_aabb_conservative(footprint)
        .map(|(_, collider)| (collider, collider.compute_aabb().loosened(1.0e-3)))
        .collect();
    out.reserve(nx * ny);
    let reach = HEIGHT_SCAN_REACH as f32;
    for ix in 0..nx {
        for iy in 0..ny {
            let (x, y) = point(ix, iy);
            let ray = Ray::new(Vector::new(x, y, top as f32), Vector::new(0.0, 0.0, -1.0));
            let nearest = candidates
                .iter()
                .filter(|(_, aabb)| aabb.mins.x <= x && x <= aabb.maxs.x && aabb.mins.y <= y && y <= aabb.maxs.y)
                .fold(reach, |best, (collider, _)| {
                    collider.shape().cast_ray(collider.position(), &ray, best, true).map_or(best, |t| t.min(best))
                });
            let surface = if nearest < reach { top - f64::from(nearest) } else { top - HEIGHT_SCAN_REACH };
            out.push((base_position.z - surface) as f32);
        }
    }
}

/// How far below the ray origin (5 m above the base) the height scan looks [m].
const HEIGHT_SCAN_REACH: f64 = 20.0;

/// The height scan by casting each ray through the world's BVH, the straightforward way: the
/// reference that [`height_scan_into`] equals to the bit (kept for that test, and slower).
pub fn height_scan_by_bvh(world: &PhysicsWorld, base_position: DVec3, heading: f64, scan: &HeightScan) -> Vec<f32> {
    let query = world.query_pipeline_with_filter(QueryFilter::default().groups(robot_groups()));
    let (nx, ny) = scan.points();
    let (sin, cos) = heading.sin_cos();
    let top = base_position.z + 5.0;
    let mut out = Vec::with_capacity(nx * ny);
    for ix in 0..nx {
        for iy in 0..ny {
            let (lx, ly) = (scan.x.min + ix as f64 * scan.spacing, scan.y.min + iy as f64 * scan.spacing);
            let (x, y) =
                ((base_position.x + cos * lx - sin * ly) as f32, (base_position.y + sin * lx + cos * ly) as f32);
            let ray = Ray::new(Vector::new(x, y, top as f32), Vector::new(0.0, 0.0, -1.0));
            let surface = query
                .cast_ray(&ray, HEIGHT_SCAN_REACH as f32, true)
                .map_or(top - HEIGHT_SCAN_REACH, |(_, t)| top - f64::from(t));
            out.push((base_position.z - surface) as f32);
        }
    }
    out
}
