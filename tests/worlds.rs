//! Worlds and sensors: generated fields, the depth camera and its laser scan, the height scan.

use std::path::Path;

use glam::{DQuat, DVec3};
use xnav_core::config::common::{Range, Vec3};
use xnav_core::config::environment::{EnvironmentFile, EvalSuite, TrainingGrid};
use xnav_core::config::experiment::{HeightScan, LaserScan, TooClose};
use xnav_core::config::experiment::{JointModel, JointPd, Simulation};
use xnav_core::config::robot::DepthCamera;
use xnav_core::config::{Catalog, Project};
use xnav_core::sim::scene::{ObstacleShape, add_field, add_obstacle};
use xnav_core::sim::sensors::{depth_image, depth_to_laser, height_scan, height_scan_by_bvh};
use xnav_core::sim::{add_ground_plane, new_world};
use xnav_core::world::field::{count_and_size, eval_environment, training_subfield};
use xnav_core::world::paths::{Occupancy, shortest_path};

fn project() -> Project {
    Project::at(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
}

fn environment(name: &str) -> EnvironmentFile {
    let path = project().folder(Catalog::Environments).join(format!("{name}.ron"));
    project().read(&path).and_then(|f| f.parse_validated()).unwrap()
}

fn grid() -> TrainingGrid {
    match environment("training_grid") {
        EnvironmentFile::TrainingGrid(g) => g,
        _ => panic!("training_grid is a TrainingGrid"),
    }
}

fn suite() -> EvalSuite {
    match environment("eval_suite") {
        EnvironmentFile::EvalSuite(s) => s,
        _ => panic!("eval_suite is an EvalSuite"),
    }
}

#[test]
fn the_same_seed_gives_the_same_world_bit_for_bit() {
    let g = grid();
    for column in [0, 20, 63] {
        let a = training_subfield(&g, 3, column, 7, true);
        let b = training_subfield(&g, 3, column, 7, true);
        assert_eq!(a, b);
        assert_ne!(a, training_subfield(&g, 3, column, 8, true), "another episode is another field");
    }
    let s = suite();
    assert_eq!(eval_environment(&s, &g, 5, true), eval_environment(&s, &g, 5, true));
    assert_ne!(eval_environment(&s, &g, 5, true), eval_environment(&s, &g, 6, true));
}

#[test]
fn obstacle_count_and_size_rise_with_their_level_and_roughness_stays_in_bound() {
    let g = grid();
    for generator in &g.obstacles {
        let mut previous = (0usize, 0.0f64);
        for level in 0..g.levels {
            let (count, size) = count_and_size(generator, level, g.levels);
            assert!(count >= previous.0 && size >= previous.1, "{} level {level}", generator.name);
            previous = (count, size);
        }
        let first = count_and_size(generator, 0, g.levels);
        let last = count_and_size(generator, g.levels - 1, g.levels);
        assert!(last.0 > first.0 || last.1 > first.1, "{} must get harder", generator.name);
    }
    // Placed obstacles (after keeping start and goal clear) rise too, on average over episodes.
    let mean_count = |level: u32, column: u32| -> f64 {
        (0..20).map(|e| training_subfield(&g, level, column, e, false).obstacles.len() as f64).sum::<f64>() / 20.0
    };
    assert!(mean_count(5, 0) > mean_count(0, 0) + 5.0);
    for level in 0..g.levels {
        let bound = g.terrain.roughness.at(level, g.levels);
        for column in [0, 40] {
            let field = training_subfield(&g, level, column, 1, true);
            let deviation = field.terrain.max_deviation();
            assert!(deviation <= bound + 1e-12, "level {level}: {deviation} > {bound}");
            if level == 0 {
                assert_eq!(deviation, 0.0);
            }
        }
        assert_eq!(training_subfield(&g, level, 0, 1, false).terrain.max_deviation(), 0.0, "flat for wheeled robots");
    }
    assert!(training_subfield(&g, 5, 0, 1, true).terrain.max_deviation() > 0.06);
}

#[test]
fn start_and_goal_lie_on_the_boundary_apart_and_clear_of_obstacles() {
    let g = grid();
    let sg = g.start_goal;
    for e in 0..50 {
        let f = training_subfield(&g, 5, (e % 64) as u32, e, true);
        for (x, y) in [f.start, f.goal] {
            let edge = 0.5 * f.size.x - sg.boundary_margin;
            assert!((x.abs() - edge).abs() < 1e-9 || (y.abs() - edge).abs() < 1e-9, "({x}, {y}) not on the boundary");
            assert!(f.obstacles.iter().all(|o| !o.covers(x, y, sg.clearance)));
        }
        let d = (f.goal.0 - f.start.0).hypot(f.goal.1 - f.start.1);
        assert!(d >= sg.min_distance && d <= sg.max_distance, "{d}");
    }
}

#[test]
fn shortest_paths_on_generated_fields_are_at_least_the_straight_line() {
    let g = grid();
    let s = suite();
    let mut found = 0;
    for index in 0..20 {
        let f = eval_environment(&s, &g, index, false);
        let occupancy = Occupancy::of_field(&f, 0.3, 0.05);
        if let Some(length) = shortest_path(&occupancy, f.start, f.goal).length() {
            let straight = (f.goal.0 - f.start.0).hypot(f.goal.1 - f.start.1);
            assert!(length >= straight - 1e-9, "{length} < {straight}");
            found += 1;
        }
    }
    assert!(found >= 15, "most evaluation pairs are reachable for a 0.3 m robot: {found} of 20");
}

#[test]
fn the_occupancy_of_a_field_is_every_cell_some_obstacle_covers() {
    // `Occupancy::of_field` tests each obstacle only near it; this is the definition it must match.
    let g = grid();
    let mut blocked = 0;
    for (level, column, episode) in [(0, 0, 1), (5, 10, 2), (9, 40, 3), (9, 63, 4), (7, 25, 5)] {
        let field = training_subfield(&g, level, column, episode, false);
        for (radius, cell) in [(0.0, 0.1), (0.3, 0.1), (0.27, 0.05), (1.1, 0.1)] {
            let fast = Occupancy::of_field(&field, radius, cell);
            let (nx, ny) = ((field.size.x / cell).ceil() as usize, (field.size.y / cell).ceil() as usize);
            let every = Occupancy::from_fn((-0.5 * field.size.x, -0.5 * field.size.y), nx, ny, cell, |x, y| {
                field.obstacles.iter().any(|o| o.covers(x, y, radius))
            });
            assert_eq!(fast, every, "level {level} column {column}, radius {radius} m, cell {cell} m");
            blocked += nx * ny - every.free_cells();
        }
    }
    assert!(blocked > 1000, "the fields have obstacles to cover: {blocked} blocked cells");
}

#[test]
fn every_evaluation_environment_has_a_pair_reachable_for_the_footprint() {
    let g = grid();
    let s = suite();
    for index in 0..30 {
        for radius in [0.25, 0.45] {
            let (f, length) = xnav_core::world::pairs::reachable_eval_environment(&s, &g, index, false, radius)
                .unwrap_or_else(|| panic!("environment {index}: no reachable pair for radius {radius}"));
            let occupancy = Occupancy::of_field(&f, radius, 0.05);
            assert_eq!(shortest_path(&occupancy, f.start, f.goal).length(), Some(length));
            assert!((f.goal.0 - f.start.0).hypot(f.goal.1 - f.start.1) >= s.start_goal.min_distance);
            assert_eq!(f.obstacles, eval_environment(&s, &g, index, false).obstacles, "the obstacles stay");
        }
    }
}

fn camera(pitch_down: f64) -> DepthCamera {
    DepthCamera {
        position: Vec3 { x: 0.0, y: 0.0, z: 0.0 },
        pitch_down,
        horizontal_fov: 1.5184,
        vertical_fov: 1.0123,
        width: 64,
        height: 42,
        near: 0.105,
        far: 8.0,
        source: "test".into(),
    }
}

fn laser() -> LaserScan {
    LaserScan {
        rays: 128,
        fov: std::f64::consts::FRAC_PI_2,
        min_range: 0.2,
        max_range: 8.0,
        obstacle_min_height: 0.1,
        too_close: TooClose::NoReturn,
    }
}

fn settings() -> Simulation {
    Simulation {
        physics_dt: 0.005,
        decimation: 4,
        solver_iterations: 4,
        joints: JointModel::Multibody,
        joint_pd: JointPd::SolverMotor,
        internal_pgs_iterations: 1,
        internal_stabilization_iterations: 1,
        armature: 0.0,
        mass_matrix_once_per_step: false,
    }
}

/// The laser scan of a camera 0.3 m above a plane at the origin, looking along +x.
fn scan(build: impl FnOnce(&mut rapier3d::prelude::PhysicsWorld), pitch_down: f64) -> Vec<f32> {
    scan_reading_too_close(build, pitch_down, TooClose::NoReturn)
}

fn scan_reading_too_close(
    build: impl FnOnce(&mut rapier3d::prelude::PhysicsWorld),
    pitch_down: f64,
    too_close: TooClose,
) -> Vec<f32> {
    let mut world = new_world(&settings());
    add_ground_plane(&mut world, 30.0);
    build(&mut world);
    world.step();
    let cam = camera(pitch_down);
    let position = DVec3::new(0.0, 0.0, 0.3);
    let rotation = DQuat::from_rotation_y(pitch_down);
    let image = depth_image(&world, position, rotation, &cam);
    depth_to_laser(&image, position, 0.0, &cam, &LaserScan { too_close, ..laser() }, 0.1, &|_, _| 0.0)
}

fn ray_angle(k: usize) -> f64 {
    let l = laser();
    -0.5 * l.fov + l.fov * k as f64 / (l.rays - 1) as f64
}

#[test]
fn a_wall_two_metres_ahead_reads_two_metres_on_every_ray_in_view() {
    let rays = scan(
        |w| {
            add_obstacle(w, ObstacleShape::Box { hx: 0.05, hy: 10.0, hz: 1.5 }, (2.05, 0.0, 1.5), 0.0);
        },
        0.0,
    );
    let half_fov = 0.5 * camera(0.0).horizontal_fov;
    let mut in_view = 0;
    for (k, r) in rays.iter().enumerate() {
        let phi = ray_angle(k);
        if phi.abs() < half_fov - 0.02 {
            // The forward distance to a flat wall is 2 m on every ray.
            let forward = f64::from(*r) * phi.cos();
            assert!((forward - 2.0).abs() < 0.02, "ray {k} at {:.1}°: {r} m, forward {forward:.3}", phi.to_degrees());
            in_view += 1;
        } else if phi.abs() > half_fov {
            assert_eq!(*r, 8.0, "ray {k} lies outside the camera's view");
        }
    }
    assert!(in_view > 110, "{in_view}");
}

#[test]
fn a_wall_nearer_than_the_camera_can_range_reads_as_the_laser_is_told() {
    // 5 cm ahead of a camera whose near limit is 10.5 cm: a robot pressed against a wall.
    let wall = |w: &mut rapier3d::prelude::PhysicsWorld| {
        add_obstacle(w, ObstacleShape::Box { hx: 0.05, hy: 10.0, hz: 1.5 }, (0.1, 0.0, 1.5), 0.0);
    };
    let half_fov = 0.5 * camera(0.0).horizontal_fov;
    let in_view: Vec<usize> = (0..laser().rays).filter(|&k| ray_angle(k).abs() < half_fov - 0.02).collect();
    let blind = scan_reading_too_close(wall, 0.0, TooClose::NoReturn);
    assert!(in_view.iter().all(|&k| blind[k] == 8.0), "no return: free space in view, {blind:?}");
    let seen = scan_reading_too_close(wall, 0.0, TooClose::MinimumRange);
    assert!(in_view.iter().all(|&k| seen[k] == 0.2), "minimum range in view, {seen:?}");
    // The floor nearer than the camera can range stays floor: a camera 5 cm above the ground,
    // pitched down 30°, sees it from 6 cm ahead.
    let mut world = new_world(&settings());
    add_ground_plane(&mut world, 30.0);
    world.step();
    let cam = camera(0.5);
    let position = DVec3::new(0.0, 0.0, 0.05);
    let image = depth_image(&world, position, DQuat::from_rotation_y(0.5), &cam);
    assert!(image.too_close.iter().any(Option::is_some), "some floor pixels lie nearer than the camera's limit");
    let laser = LaserScan { too_close: TooClose::MinimumRange, ..laser() };
    let floor = depth_to_laser(&image, position, 0.0, &cam, &laser, 0.1, &|_, _| 0.0);
    assert!(floor.iter().all(|&r| r == 8.0), "the near floor became an obstacle: {floor:?}");
}

#[test]
fn a_cylinder_shows_up_at_its_bearing_and_only_there() {
    // A 0.3 m-radius cylinder 3 m away, 20° to the left.
    let bearing = 20f64.to_radians();
    let rays = scan(
        |w| {
            add_obstacle(
                w,
                ObstacleShape::Cylinder { radius: 0.3, half_height: 1.0 },
                (3.0 * bearing.cos(), 3.0 * bearing.sin(), 1.0),
                0.0,
            );
        },
        0.0,
    );
    let angular_radius = (0.3f64 / 3.0).asin();
    for (k, r) in rays.iter().enumerate() {
        let off = (ray_angle(k) - bearing).abs();
        if off < 0.5 * angular_radius {
            assert!((f64::from(*r) - 2.7).abs() < 0.08, "ray {k} ({:.1}°) reads {r}", ray_angle(k).to_degrees());
        } else if off > angular_radius + 0.05 {
            assert_eq!(*r, 8.0, "ray {k} ({:.1}°) should see nothing", ray_angle(k).to_degrees());
        }
    }
    let nearest = rays.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
    assert!((ray_angle(nearest) - bearing).abs() < angular_radius, "the nearest ray points at the cylinder");
}

#[test]
fn an_empty_view_and_a_flat_floor_give_the_maximum_range() {
    for pitch in [0.0, 0.5] {
        let rays = scan(|_| {}, pitch);
        assert!(rays.iter().all(|&r| r == 8.0), "pitch {pitch}: the floor became an obstacle: {rays:?}");
    }
}

#[test]
fn rough_ground_is_not_an_obstacle() {
    let g = grid();
    let field = training_subfield(&g, 5, 0, 3, true);
    let mut world = new_world(&settings());
    let empty = xnav_core::world::field::Field { obstacles: vec![], ..field.clone() };
    add_field(&mut world, &empty);
    world.step();
    let cam = camera(0.35);
    let position = DVec3::new(-4.0, 0.0, 0.35 + empty.terrain.max_deviation());
    let rotation = DQuat::from_rotation_y(0.35);
    let image = depth_image(&world, position, rotation, &cam);
    let rays = depth_to_laser(&image, position, 0.0, &cam, &laser(), 0.1, &|x, y| empty.terrain.height(x, y));
    assert!(rays.iter().all(|&r| r == 8.0), "rough floor read as obstacles");
    assert!(image.hits.iter().flatten().count() > 1000, "the camera sees the ground");
}

#[test]
fn the_height_scan_reads_the_base_height_and_obstacles() {
    let mut world = new_world(&settings());
    add_ground_plane(&mut world, 30.0);
    add_obstacle(&mut world, ObstacleShape::Box { hx: 0.5, hy: 0.5, hz: 0.25 }, (2.0, 0.0, 0.25), 0.0);
    world.step();
    let scan =
        HeightScan { x: Range { min: -1.0, max: 3.0 }, y: Range { min: -1.0, max: 1.0 }, spacing: 0.5, every: 1 };
    let (nx, ny) = scan.points();
    assert_eq!((nx, ny), (9, 5));
    let values = height_scan(&world, DVec3::new(0.0, 0.0, 0.4), 0.0, &scan);
    assert_eq!(values.len(), nx * ny);
    let at = |x: f64, y: f64| {
        let ix = ((x - scan.x.min) / scan.spacing).round() as usize;
        let iy = ((y - scan.y.min) / scan.spacing).round() as usize;
        values[ix * ny + iy]
    };
    assert!((at(0.0, 0.0) - 0.4).abs() < 1e-4);
    assert!((at(2.0, 0.0) - (0.4 - 0.5)).abs() < 1e-4, "on top of the box: {}", at(2.0, 0.0));
    // Turned 90° left, the box is now to the robot's right.
    let turned = height_scan(&world, DVec3::new(0.0, 0.0, 0.4), std::f64::consts::FRAC_PI_2, &scan);
    let iy_right = 0; // y = −1 m
    let ix_one = ((1.0 - scan.x.min) / scan.spacing).round() as usize;
    assert!((turned[ix_one * ny + iy_right] - 0.4).abs() < 1e-4);
}

#[test]
fn the_height_scan_matches_the_bvh_cast_to_the_bit() {
    // Generated fields at several levels and obstacle columns, read at positions and
    // headings across the field (edges included, where part of the grid leaves the terrain).
    let g = grid();
    let scan =
        HeightScan { x: Range { min: -1.0, max: 1.0 }, y: Range { min: -1.0, max: 1.0 }, spacing: 0.1, every: 1 };
    let mut compared = 0;
    for (level, column, episode) in [(0, 0, 0), (3, 20, 4), (5, 40, 8), (5, 63, 2)] {
        let field = training_subfield(&g, level, column, episode, true);
        let mut world = new_world(&settings());
        add_field(&mut world, &field);
        world.step();
        for k in 0..40 {
            let t = k as f64;
            let position = DVec3::new(-5.2 + 0.27 * t, 4.9 - 0.25 * t, 0.3 + 0.01 * t);
            let heading = 0.7 * t;
            let fast = height_scan(&world, position, heading, &scan);
            let reference = height_scan_by_bvh(&world, position, heading, &scan);
            assert_eq!(fast.len(), reference.len());
            for (a, b) in fast.iter().zip(&reference) {
                assert_eq!(a.to_bits(), b.to_bits(), "level {level} column {column} episode {episode} at {position:?}");
            }
            compared += 1;
        }
    }
    assert_eq!(compared, 160);
}

#[test]
fn env_and_sensor_render_write_pictures() {
    let dir = std::env::temp_dir().join(format!("xnav-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_xnav-bench"))
            .args(args)
            .current_dir(&project().root)
            .output()
            .unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let top = dir.join("top.png");
    let said = run(&["env", "render", "eval_suite", "--seed", "3", "--out", top.to_str().unwrap()]);
    assert!(said.contains("shortest path") || said.contains("unreachable"), "{said}");
    let bytes = std::fs::read(&top).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    assert_eq!(u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]), 600, "10 m at 60 px/m");
    let view = dir.join("view.png");
    let said = run(&["sensor", "render", "go2", "training_grid", "--level", "5", "--out", view.to_str().unwrap()]);
    assert!(said.contains("laser rays hit an obstacle"), "{said}");
    assert!(std::fs::metadata(&view).unwrap().len() > 1000);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_committed_house_meshes_are_what_their_files_generate() {
    let mut sizes = (0.0, 0.0);
    for name in ["house_a", "house_b", "house_c", "house_d"] {
        let EnvironmentFile::ProceduralHouse(config) = environment(&format!("houses/{name}")) else { panic!("{name}") };
        let house = xnav_core::world::house::generate(&config);
        let committed =
            std::fs::read_to_string(project().root.join(format!("environments/houses/{name}.obj"))).unwrap();
        let regenerated =
            house.to_obj(&format!("generated by `xnav-bench env house houses/{name}` from its RON file; do not edit"));
        assert!(
            committed == regenerated,
            "environments/houses/{name}.obj is stale: rerun `xnav-bench env house houses/{name} --out \
                environments/houses/{name}.obj`"
        );
        sizes.0 += house.size.0 / 4.0;
        sizes.1 += house.size.1 / 4.0;
    }
    assert_eq!(sizes, (22.0, 25.0), "the houses average 22 × 25 m like the paper's");
}

#[test]
fn every_house_of_the_suite_has_twenty_pairs_five_metres_apart_along_the_path() {
    let EnvironmentFile::HouseSuite(suite) = environment("house_suite") else { panic!() };
    for house in &suite.houses {
        let env = environment(house);
        let (mesh, floor) =
            xnav_core::world::house::house_mesh(&env, &project().folder(Catalog::Environments).join("houses")).unwrap();
        let mut world = new_world(&settings());
        xnav_core::sim::scene::add_trimesh(&mut world, &mesh).unwrap();
        world.step();
        let (lo, hi) = mesh.bounds();
        let cell = 0.05;
        let size = (((hi[0] - lo[0]) / cell).ceil() as usize, ((hi[1] - lo[1]) / cell).ceil() as usize);
        let raw = xnav_core::sim::scene::occupancy_of_world(&world, (lo[0], lo[1]), size, cell, floor, (0.1, 1.0));
        assert!(raw.free_cells() < size.0 * size.1, "{house}: walls are seen");
        let occupancy = raw.inflated(0.3);
        let pairs =
            xnav_core::world::house::sample_pairs(&occupancy, suite.pairs_per_house as usize, suite.geodesic(), 7);
        assert_eq!(pairs.len(), suite.pairs_per_house as usize, "{house}");
        for (a, b, length) in pairs {
            assert!(suite.geodesic().contains(length) && length >= (a.0 - b.0).hypot(a.1 - b.1));
        }
    }
}

#[test]
fn a_user_mesh_loads_and_bad_meshes_are_clear_errors() {
    let dir = std::env::temp_dir().join(format!("xnav-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A 4 × 4 m room, y up, in centimetres.
    let room = "v -200 0 -200\nv 200 0 -200\nv 200 0 200\nv -200 0 200\nf 1 2 3 4\nv -200 0 -200\nv 200 0 -200\nv 200 \
        250 -200\nv -200 250 -200\nf 5 6 7 8\n";
    std::fs::write(dir.join("room.obj"), room).unwrap();
    let mesh = xnav_core::world::mesh::read_obj(&dir.join("room.obj"), xnav_core::config::environment::UpAxis::Y, 0.01)
        .unwrap();
    let (lo, hi) = mesh.bounds();
    assert_eq!((lo[2], hi[2]), (0.0, 2.5), "y-up centimetres become z-up metres");
    assert!((hi[1] - 2.0).abs() < 1e-12, "the wall at z = −200 cm is at y = +2 m");
    std::fs::write(dir.join("bad.obj"), "v 1 2\nf 1 1 1\n").unwrap();
    let bad = xnav_core::world::mesh::read_obj(&dir.join("bad.obj"), xnav_core::config::environment::UpAxis::Z, 1.0)
        .unwrap_err();
    assert_eq!(bad.to_string(), format!("{}: line 1: a vertex needs x, y and z", dir.join("bad.obj").display()));
    assert_eq!(
        (bad.path.as_deref(), bad.line),
        (Some(dir.join("bad.obj").as_path()), Some(1)),
        "the file and the line, typed"
    );
    std::fs::write(dir.join("empty.obj"), "# nothing here\n").unwrap();
    assert!(
        xnav_core::world::mesh::read_obj(&dir.join("empty.obj"), xnav_core::config::environment::UpAxis::Z, 1.0)
            .unwrap_err()
            .to_string()
            .ends_with("the mesh has no faces")
    );
    std::fs::remove_dir_all(dir).unwrap();
}
