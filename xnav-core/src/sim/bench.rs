//! `xnav-bench bench sim`: control steps (each `decimation` physics steps) per CPU-second, for
//! one robot on a plane or on the rough obstacle field, with 1 or many environments stepped on
//! all cores (one world per environment, environments split across threads).
//!
//! The rough scene is the twin of `shared/bench/mujoco/scene_terrain.xml`, so the figures can be
//! compared with the MuJoCo harness side by side: a 10 × 10 m heightfield of 101 × 101 samples
//! of the harness's closed-form terrain, four perimeter walls and its 20 obstacles.

use std::time::Instant;

use serde::Serialize;

use super::scene::{ObstacleShape, add_heightfield, add_obstacle};
use super::{RobotSim, add_ground_plane, new_world};
use crate::config::experiment::Simulation;
use crate::robot::model::RobotModel;

/// The benchmark scenes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BenchScene {
    /// A plane.
    Plane,
    /// The MuJoCo harness's rough terrain (±5 cm, [`harness_terrain_height`]).
    Rough,
}

/// One row of the benchmark.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimBenchRow {
    /// The robot.
    pub robot: String,
    /// The scene.
    pub scene: BenchScene,
    /// Environments stepped together.
    pub envs: usize,
    /// Threads they were stepped on.
    pub threads: usize,
    /// Control steps over all environments.
    pub control_steps: u64,
    /// CPU time of the process [s].
    pub cpu_s: f64,
    /// Wall time [s].
    pub wall_s: f64,
    /// Control steps per CPU second.
    pub control_steps_per_cpu_s: f64,
    /// Control steps per wall second.
    pub control_steps_per_wall_s: f64,
    /// CPU time of one physics step [µs].
    pub physics_step_cpu_us: f64,
}

/// Height [m] of the MuJoCo harness's terrain at (x, y): ±5 cm, flat within 0.8 m of the origin
/// (`bench_common.terrain_height`).
pub fn harness_terrain_height(x: f64, y: f64) -> f64 {
    let r = (x * x + y * y).sqrt();
    let t = ((r - 0.8) / 0.7).clamp(0.0, 1.0);
    let mask = t * t * (3.0 - 2.0 * t);
    let s = 0.6 * (1.3 * x + 0.4).sin() * (1.1 * y - 0.7).cos() + 0.4 * (2.9 * x - 1.7 * y + 1.1).sin();
    0.05 * mask * s.clamp(-1.0, 1.0)
}

/// The harness's obstacles: (box half extents or cylinder radius/half-height, position, yaw).
const HARNESS_OBSTACLES: [(ObstacleShape, (f64, f64, f64), f64); 24] = {
    use ObstacleShape::{Box as B, Cylinder as C};
    [
        (B { hx: 5.1, hy: 0.05, hz: 0.5 }, (0.0, 5.05, 0.5), 0.0),
        (B { hx: 5.1, hy: 0.05, hz: 0.5 }, (0.0, -5.05, 0.5), 0.0),
        (B { hx: 0.05, hy: 5.1, hz: 0.5 }, (5.05, 0.0, 0.5), 0.0),
        (B { hx: 0.05, hy: 5.1, hz: 0.5 }, (-5.05, 0.0, 0.5), 0.0),
        (B { hx: 0.17, hy: 0.28, hz: 0.76 }, (-1.55, -3.07, 0.71), 1.1519),
        (C { radius: 0.19, half_height: 0.33 }, (-3.89, 0.07, 0.28), 0.0),
        (B { hx: 0.36, hy: 0.18, hz: 0.6 }, (-3.79, -3.6, 0.55), 0.6981),
        (C { radius: 0.18, half_height: 0.7 }, (1.12, 3.94, 0.65), 0.0),
        (B { hx: 0.22, hy: 0.19, hz: 0.9 }, (4.19, -3.99, 0.85), 0.3665),
        (C { radius: 0.22, half_height: 0.43 }, (-1.69, 2.78, 0.38), 0.0),
        (B { hx: 0.17, hy: 0.16, hz: 0.68 }, (1.22, -1.12, 0.63), 0.6458),
        (C { radius: 0.16, half_height: 0.62 }, (-1.64, 0.75, 0.57), 0.0),
        (B { hx: 0.29, hy: 0.28, hz: 0.47 }, (2.59, 1.75, 0.42), 2.7576),
        (C { radius: 0.12, half_height: 0.99 }, (2.02, -1.87, 0.94), 0.0),
        (B { hx: 0.27, hy: 0.16, hz: 0.41 }, (-0.72, 2.26, 0.36), 2.0944),
        (C { radius: 0.16, half_height: 0.91 }, (2.33, 0.64, 0.86), 0.0),
        (B { hx: 0.32, hy: 0.17, hz: 0.63 }, (2.99, 3.91, 0.58), 2.1991),
        (C { radius: 0.15, half_height: 0.39 }, (-3.88, 2.36, 0.34), 0.0),
        (B { hx: 0.37, hy: 0.39, hz: 0.55 }, (-1.95, -0.75, 0.50), 0.4712),
        (C { radius: 0.2, half_height: 0.46 }, (-2.85, -2.36, 0.41), 0.0),
        (B { hx: 0.25, hy: 0.24, hz: 0.3 }, (0.78, -2.09, 0.25), 1.7802),
        (C { radius: 0.22, half_height: 0.66 }, (3.99, 1.68, 0.61), 0.0),
        (B { hx: 0.34, hy: 0.37, hz: 0.93 }, (1.55, -3.92, 0.88), 2.5133),
        (C { radius: 0.11, half_height: 0.34 }, (-3.49, 1.18, 0.29), 0.0),
    ]
};

/// A world for one environment of the benchmark, with the robot standing (or driving) at the
/// origin.
pub fn bench_env(model: &RobotModel, settings: &Simulation, scene: BenchScene) -> RobotSim {
    let mut world = new_world(settings);
    match scene {
        BenchScene::Plane => {
            add_ground_plane(&mut world, 50.0);
        }
        BenchScene::Rough => {
            add_heightfield(&mut world, (0.0, 0.0), (10.0, 10.0), (101, 101), harness_terrain_height);
            for (shape, at, yaw) in HARNESS_OBSTACLES {
                add_obstacle(&mut world, shape, at, yaw);
            }
        }
    }
    let mut sim = RobotSim::spawn(world, model.clone(), settings, 0.0, 0.0, 0.0, 0.0);
    if let Ok(targets) = <[f64; 12]>::try_from(model.nominal_q()) {
        sim.set_joint_targets(&targets);
    } else {
        sim.set_velocity_command(0.3, 0.5);
    }
    sim
}

/// CPU time of this process so far [s] (user + system, from /proc/self/stat), if available.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces) start after the last ')'.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    // Linux reports clock ticks; USER_HZ is 100 on every mainstream configuration.
    Some((utime + stime) / 100.0)
}

/// Steps `envs` environments for about `seconds` of wall time on `threads` threads.
pub fn run(
    model: &RobotModel,
    settings: &Simulation,
    scene: BenchScene,
    envs: usize,
    threads: usize,
    seconds: f64,
) -> SimBenchRow {
    let threads = threads.clamp(1, envs.max(1));
    let per_thread = envs.div_ceil(threads);
    let mut worlds: Vec<RobotSim> = (0..envs).map(|_| bench_env(model, settings, scene)).collect();
    // Settle for one simulated second so contacts are established before timing.
    for sim in worlds.iter_mut() {
        for _ in 0..50 {
            sim.step();
        }
    }
    let cpu0 = process_cpu_seconds();
    let wall0 = Instant::now();
    let steps: u64 = std::thread::scope(|scope| {
        let handles: Vec<_> = worlds
            .chunks_mut(per_thread)
            .map(|chunk| {
                scope.spawn(move || {
                    crate::numerics::flush_subnormals();
                    let start = Instant::now();
                    let mut steps = 0u64;
                    while start.elapsed().as_secs_f64() < seconds {
                        for sim in chunk.iter_mut() {
                            sim.step();
                            steps += 1;
                        }
                    }
                    steps
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("bench thread")).sum()
    });
    let wall = wall0.elapsed().as_secs_f64();
    let cpu = match (cpu0, process_cpu_seconds()) {
        (Some(a), Some(b)) if b > a => b - a,
        _ => wall * threads as f64,
    };
    SimBenchRow {
        robot: model.name.clone(),
        scene,
        envs,
        threads,
        control_steps: steps,
        cpu_s: cpu,
        wall_s: wall,
        control_steps_per_cpu_s: steps as f64 / cpu,
        control_steps_per_wall_s: steps as f64 / wall,
        physics_step_cpu_us: 1e6 * cpu / (steps as f64 * f64::from(settings.decimation)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harness_terrain_is_flat_near_the_origin_and_bounded() {
        assert_eq!(harness_terrain_height(0.3, -0.4), 0.0);
        for i in 0..100 {
            let (x, y) = (-5.0 + 0.1 * i as f64, 5.0 - 0.07 * i as f64);
            assert!(harness_terrain_height(x, y).abs() <= 0.05 + 1e-12);
        }
    }

    #[test]
    fn process_cpu_time_is_readable_and_grows() {
        let a = process_cpu_seconds().expect("/proc/self/stat");
        let mut x = 0u64;
        let start = Instant::now();
        while start.elapsed().as_millis() < 60 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
        }
        assert!(x != 1);
        let b = process_cpu_seconds().unwrap();
        assert!(b >= a);
    }
}

/// One row of `bench sensors`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorBenchRow {
    /// `rough` or the house's name.
    pub scene: String,
    /// `depth_64x48`, `lidar_128` (horizontal, 360°), or `unified_laser` (a depth image and its
    /// conversion to the 128-ray scan).
    pub sensor: String,
    /// Rays cast per frame.
    pub rays_per_frame: usize,
    /// Frames measured.
    pub frames: u64,
    /// CPU time they took [s].
    pub cpu_s: f64,
    /// Rays per CPU second.
    pub rays_per_cpu_s: f64,
    /// Frames per CPU second.
    pub frames_per_cpu_s: f64,
}

/// Times the depth camera, a 128-ray horizontal lidar and the unified laser from a camera at
/// `position` looking along +x, pitched down as `camera` says, in `world`.
pub fn sensor_rates(
    world: &rapier3d::prelude::PhysicsWorld,
    scene: &str,
    position: glam::DVec3,
    camera: &crate::config::robot::DepthCamera,
    laser: &crate::config::experiment::LaserScan,
    ground: &dyn Fn(f64, f64) -> f64,
    seconds: f64,
) -> Vec<SensorBenchRow> {
    use super::sensors::{depth_image, depth_to_laser};
    use glam::DQuat;
    use rapier3d::prelude::*;
    let rotation = DQuat::from_rotation_y(camera.pitch_down);
    let time = |frame: &mut dyn FnMut()| {
        let (cpu0, start) = (process_cpu_seconds(), Instant::now());
        let mut frames = 0u64;
        while start.elapsed().as_secs_f64() < seconds || frames < 3 {
            frame();
            frames += 1;
        }
        let cpu = match (cpu0, process_cpu_seconds()) {
            (Some(a), Some(b)) if b > a => b - a,
            _ => start.elapsed().as_secs_f64(),
        };
        (frames, cpu)
    };
    let depth_rays = (camera.width * camera.height) as usize;
    let mut rows = Vec::new();
    let mut push = |sensor: &str, rays: usize, (frames, cpu): (u64, f64)| {
        rows.push(SensorBenchRow {
            scene: scene.into(),
            sensor: sensor.into(),
            rays_per_frame: rays,
            frames,
            cpu_s: cpu,
            rays_per_cpu_s: (rays as u64 * frames) as f64 / cpu,
            frames_per_cpu_s: frames as f64 / cpu,
        });
    };
    push(
        &format!("depth_{}x{}", camera.width, camera.height),
        depth_rays,
        time(&mut || {
            std::hint::black_box(depth_image(world, position, rotation, camera));
        }),
    );
    let query = world.query_pipeline_with_filter(QueryFilter::default().groups(super::robot_groups()));
    let origin = Vector::new(position.x as f32, position.y as f32, position.z as f32);
    push(
        "lidar_128",
        128,
        time(&mut || {
            for k in 0..128 {
                let a = std::f32::consts::TAU * k as f32 / 128.0;
                std::hint::black_box(query.cast_ray(&Ray::new(origin, Vector::new(a.cos(), a.sin(), 0.0)), 10.0, true));
            }
        }),
    );
    push(
        "unified_laser",
        depth_rays,
        time(&mut || {
            let image = depth_image(world, position, rotation, camera);
            std::hint::black_box(depth_to_laser(
                &image,
                position,
                0.0,
                camera,
                laser,
                laser.obstacle_min_height,
                ground,
            ));
        }),
    );
    rows
}
