//! Robots: Table I sampling and eq. 2, every robot standing or driving in rapier, URDF import.

use std::path::{Path, PathBuf};
use std::process::Command;

use xnav_core::config::experiment::{JointModel, JointPd, Simulation};
use xnav_core::config::robot::{RobotFile, RobotKind};
use xnav_core::config::{Catalog, Project};
use xnav_core::robot::sample::{sample_quadruped, sample_wheeled};
use xnav_core::robot::{RobotModel, model_of, sampled_model};
use xnav_core::sim::{RobotSim, add_ground_plane, checks, new_world};

fn project() -> Project {
    Project::at(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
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

fn robot_file(path: &Path) -> RobotFile {
    project().read(path).and_then(|f| f.parse_validated()).unwrap_or_else(|e| panic!("{e}"))
}

fn shipped(name: &str) -> (RobotFile, PathBuf) {
    let path = project().folder(Catalog::Robots).join(format!("{name}.ron"));
    (robot_file(&path), path)
}

fn model(name: &str) -> RobotModel {
    let (file, path) = shipped(name);
    model_of(name, &file, path.parent().unwrap()).unwrap().0
}

/// Eq. 2 with v = 1 gives a template its own gains, scales them with the mass, and a sample's
/// gains are it times the sample's Table I factors: the rule a trial's quadruped gets
/// (`eval.quadruped_gains: Eq2`).
#[test]
fn eq_2_without_a_factor_gives_the_gains_of_a_mass() {
    use xnav_core::robot::sample::eq2_gains;
    let RobotFile::QuadrupedTemplate(t) = shipped("template_small_quadruped").0 else { panic!("a quadruped template") };
    let m_temp = t.template.total_mass();
    assert_eq!(eq2_gains(&t, m_temp), (t.template.pd_gains.kp, t.template.pd_gains.kd));
    let (kp, kd) = eq2_gains(&t, 0.5 * m_temp);
    assert!((kp - 0.5 * t.template.pd_gains.kp).abs() < 1e-12 && (kd - 0.5 * t.template.pd_gains.kd).abs() < 1e-12);
    for k in 0..50 {
        let (s, body) = sample_quadruped("template_small_quadruped", &t, 7, k);
        let (kp, kd) = eq2_gains(&t, s.total_mass);
        assert_eq!((body.pd_gains.kp, body.pd_gains.kd), (kp * s.kp_factor, kd * s.kd_factor), "sample {k}");
    }
    // Go2 (16.085 kg) on the small template (20.67 kg, kp 100, kd 2.5).
    let (kp, kd) = eq2_gains(&t, model("go2").total_mass());
    assert!((kp - 77.82).abs() < 0.01 && (kd - 1.945).abs() < 0.001, "{kp} {kd}");
}

#[test]
fn a_thousand_samples_per_template_lie_in_table_i_follow_eq_2_and_repeat_per_seed() {
    for name in ["template_small_quadruped", "template_large_quadruped"] {
        let RobotFile::QuadrupedTemplate(t) = shipped(name).0 else { panic!("{name} is a quadruped template") };
        let r = &t.randomization;
        let template_mass = t.template.total_mass();
        for k in 0..1000 {
            let (s, body) = sample_quadruped(name, &t, 42, k);
            for (field, value, range) in [
                ("trunk_length", s.trunk_length, r.trunk_length),
                ("trunk_width", s.trunk_width, r.trunk_width),
                ("trunk_height", s.trunk_height, r.trunk_height),
                ("trunk_mass", s.trunk_mass, r.trunk_mass),
                ("thigh_radius", s.thigh_radius, r.thigh_radius),
                ("thigh_length", s.thigh_length, r.thigh_length),
                ("thigh_mass", s.thigh_mass, r.thigh_mass),
                ("calf_radius", s.calf_radius, r.calf_radius),
                ("calf_length", s.calf_length, r.calf_length),
                ("calf_mass", s.calf_mass, r.calf_mass),
                ("kp_factor", s.kp_factor, r.kp_factor),
                ("kd_factor", s.kd_factor, r.kd_factor),
            ] {
                assert!(range.contains(value), "{name}#{k}: {field} = {value} outside [{}, {}]", range.min, range.max);
            }
            assert_eq!(body.trunk.mass, s.trunk_mass);
            assert!((body.total_mass() - s.total_mass).abs() < 1e-12);
            // eq. 2: v_temp × m_new / m_temp × v
            let expected_kp = t.template.pd_gains.kp * s.total_mass / template_mass * s.kp_factor;
            let expected_kd = t.template.pd_gains.kd * s.total_mass / template_mass * s.kd_factor;
            assert!((body.pd_gains.kp - expected_kp).abs() < 1e-9 * expected_kp, "{name}#{k} kp");
            assert!((body.pd_gains.kd - expected_kd).abs() < 1e-9 * expected_kd, "{name}#{k} kd");
            assert_eq!(sample_quadruped(name, &t, 42, k), (s.clone(), body.clone()), "deterministic per seed");
        }
        assert_ne!(sample_quadruped(name, &t, 42, 0).0, sample_quadruped(name, &t, 43, 0).0, "seeds differ");
        assert_ne!(sample_quadruped(name, &t, 42, 0).0, sample_quadruped(name, &t, 42, 1).0, "samples differ");
    }
    let RobotFile::WheeledTemplate(t) = shipped("template_wheeled").0 else { panic!("a wheeled template") };
    let r = &t.randomization;
    for k in 0..1000 {
        let (s, body) = sample_wheeled("template_wheeled", &t, 42, k);
        for (value, range) in [
            (s.base_length, r.base_length),
            (s.base_width, r.base_width),
            (s.base_height, r.base_height),
            (s.base_mass, r.base_mass),
        ] {
            assert!(range.contains(value), "template_wheeled#{k}: {value} outside [{}, {}]", range.min, range.max);
        }
        assert_eq!(
            (body.base.length, body.base.width, body.base.height, body.base.mass),
            (s.base_length, s.base_width, s.base_height, s.base_mass)
        );
        assert_eq!(sample_wheeled("template_wheeled", &t, 42, k).0, s);
    }
}

/// A template that randomizes its limits draws them log-uniformly inside their ranges, keeps the
/// bases it drew without them, and gives them to the robot it builds.
#[test]
fn a_wheeled_template_with_limit_ranges_draws_limits_and_keeps_its_bases() {
    use xnav_core::config::common::Range;
    use xnav_core::config::robot::LimitRanges;
    let RobotFile::WheeledTemplate(mut fixed) = shipped("template_wheeled").0 else { panic!("a wheeled template") };
    fixed.randomization.limits = None;
    let mut t = fixed.clone();
    let ranges = LimitRanges {
        linear: Range { min: 0.25, max: 2.5 },
        angular: Range { min: 1.0, max: 5.0 },
        linear_acceleration: Range { min: 0.5, max: 25.0 },
        angular_acceleration: Range { min: 1.5, max: 30.0 },
    };
    t.randomization.limits = Some(ranges);
    let mut below_template_speed = 0;
    for k in 0..1000 {
        let (s, body) = sample_wheeled("template_wheeled", &t, 42, k);
        let (without, _) = sample_wheeled("template_wheeled", &fixed, 42, k);
        assert_eq!(
            (s.base_length, s.base_width, s.base_height, s.base_mass),
            (without.base_length, without.base_width, without.base_height, without.base_mass)
        );
        assert_eq!(without.limits, fixed.template.limits, "no ranges: the template's limits");
        let l = s.limits;
        for (value, range) in [
            (l.linear, ranges.linear),
            (l.angular, ranges.angular),
            (l.linear_acceleration, ranges.linear_acceleration),
            (l.angular_acceleration, ranges.angular_acceleration),
        ] {
            assert!(range.contains(value), "#{k}: {value} outside [{}, {}]", range.min, range.max);
        }
        assert_eq!(body.limits, l);
        below_template_speed += usize::from(l.linear < 0.25f64.sqrt() * 2.5f64.sqrt());
    }
    // Log-uniform: half the draws below the ranges' geometric mean (0.79 m/s), not a third as a
    // uniform draw over [0.25, 2.5] would give.
    assert!((450..550).contains(&below_template_speed), "{below_template_speed} of 1000 below the geometric mean");
}

#[test]
fn samples_cover_their_ranges() {
    let RobotFile::QuadrupedTemplate(t) = shipped("template_small_quadruped").0 else { panic!() };
    let masses: Vec<f64> = (0..1000).map(|k| sample_quadruped("t", &t, 7, k).0.trunk_mass).collect();
    let (lo, hi) = masses.iter().fold((f64::MAX, f64::MIN), |(a, b), &m| (a.min(m), b.max(m)));
    let r = t.randomization.trunk_mass;
    let span = r.max - r.min;
    assert!(
        lo < r.min + 0.02 * span && hi > r.max - 0.02 * span,
        "samples span [{lo}, {hi}] of [{}, {}]",
        r.min,
        r.max
    );
}

fn assert_stands(model: &RobotModel) {
    let report = checks::stand(model, &settings(), 5.0);
    assert!(
        !report.fell,
        "{} fell: trunk {:.3} → lowest {:.3} m (60% of start is {:.3}), touched ground: {}",
        report.robot,
        report.start_height_m,
        report.min_height_m,
        0.6 * report.start_height_m,
        report.trunk_touched_ground
    );
}

#[test]
fn every_shipped_quadruped_stands_for_five_seconds() {
    for name in ["go2", "a1", "anymal_b", "template_small_quadruped", "template_large_quadruped"] {
        assert_stands(&model(name));
    }
}

#[test]
fn two_hundred_samples_of_each_quadruped_template_stand_for_five_seconds() {
    let mut jobs = Vec::new();
    for name in ["template_small_quadruped", "template_large_quadruped"] {
        let (file, _) = shipped(name);
        for k in 0..200 {
            jobs.push(sampled_model(name, &file, 1, k).unwrap());
        }
    }
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let chunk = jobs.len().div_ceil(threads);
    let failures: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .chunks(chunk)
            .map(|models| {
                scope.spawn(move || {
                    models
                        .iter()
                        .filter_map(|m| {
                            let r = checks::stand(m, &settings(), 5.0);
                            r.fell.then(|| {
                                format!(
                                    "{}: {:.3} → {:.3} m, ground contact {}",
                                    r.robot, r.start_height_m, r.min_height_m, r.trunk_touched_ground
                                )
                            })
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    assert!(failures.is_empty(), "{} of 400 sampled quadrupeds fell:\n{}", failures.len(), failures.join("\n"));
}

/// 0.3 m/s and 0.5 rad/s, or 80% of a slower robot's limits.
fn assert_tracks(model: &RobotModel) {
    let xnav_core::robot::model::Actuation::Drive { limits, .. } = &model.actuation else {
        panic!("{} is wheeled", model.name)
    };
    let (linear, angular) = (0.3f64.min(0.8 * limits.linear), 0.5f64.min(0.8 * limits.angular));
    let r = checks::drive(model, &settings(), linear, angular, 4.0);
    assert!(
        r.linear_error_ratio < 0.1 && r.angular_error_ratio < 0.1,
        "{}: measured {:.3} m/s and {:.3} rad/s for {linear:.3} and {angular:.3} (errors {:.1}%, {:.1}%)",
        r.robot,
        r.mean_linear_mps,
        r.mean_angular_radps,
        100.0 * r.linear_error_ratio,
        100.0 * r.angular_error_ratio
    );
}

#[test]
fn every_wheeled_robot_tracks_velocity_within_ten_percent() {
    for name in ["jackal", "dingo", "create3", "template_wheeled"] {
        assert_tracks(&model(name));
    }
    let (file, _) = shipped("template_wheeled");
    for k in 0..20 {
        assert_tracks(&sampled_model("template_wheeled", &file, 1, k).unwrap());
    }
}

#[test]
fn a_spawned_quadruped_starts_in_its_standing_pose_on_its_feet() {
    let m = model("a1");
    let mut world = new_world(&settings());
    add_ground_plane(&mut world, 10.0);
    let mut sim = RobotSim::spawn(world, m.clone(), &settings(), 0.0, 0.0, 0.0, 0.0);
    let standing = m.nominal_q();
    sim.set_joint_targets(&standing.clone().try_into().unwrap());
    sim.step();
    let (q, _) = sim.joint_state().unwrap();
    for (k, (a, b)) in q.iter().zip(&standing).enumerate() {
        assert!((a - b).abs() < 0.05, "joint {k}: {a} vs standing {b}");
    }
    assert_eq!(sim.foot_contacts(), Some([true; 4]), "all four feet on the ground");
    assert!(!sim.base_touches_ground());
    assert!((sim.base_position().z - m.nominal_base_height()).abs() < 0.02);
}

#[test]
fn a_wheeled_robot_is_stopped_by_nothing_on_flat_ground_and_turns_the_right_way() {
    let m = model("dingo");
    let mut world = new_world(&settings());
    add_ground_plane(&mut world, 50.0);
    let mut sim = RobotSim::spawn(world, m, &settings(), 0.0, 0.0, 0.0, 0.0);
    sim.set_velocity_command(0.5, 0.0);
    for _ in 0..100 {
        sim.step();
    }
    let p = sim.base_position();
    assert!(p.x > 0.7 && p.x < 1.05 && p.y.abs() < 0.01, "{p:?}");
    sim.set_velocity_command(0.0, 1.0);
    for _ in 0..50 {
        sim.step();
    }
    let heading = sim.base_rotation() * glam::DVec3::X;
    assert!(heading.y > 0.5, "a positive yaw rate turns left: heading {heading:?}");
}

/// A house's floor is ground, its walls obstacles: a wheeled robot driving across an empty room
/// touches nothing until it meets the wall ahead.
#[test]
fn a_robot_crossing_an_empty_room_touches_nothing_until_the_wall() {
    use xnav_core::world::mesh::TriMesh;
    // A 10 × 10 m floor and a wall 3 m ahead: (x 3.0–3.2, y ±2, z 0–1).
    let mut vertices = vec![[-5.0, -5.0, 0.0], [5.0, -5.0, 0.0], [5.0, 5.0, 0.0], [-5.0, 5.0, 0.0]];
    let mut triangles = vec![[0, 1, 2], [0, 2, 3]];
    for x in [3.0, 3.2] {
        for y in [-2.0, 2.0] {
            for z in [0.0, 1.0] {
                vertices.push([x, y, z]);
            }
        }
    }
    // Corners 4 + (x, y, z) bits: the six faces of the wall, two triangles each.
    for [a, b, c, d] in [[4, 5, 7, 6], [8, 10, 11, 9], [4, 8, 9, 5], [6, 7, 11, 10], [4, 6, 10, 8], [5, 9, 11, 7]] {
        triangles.push([a, b, c]);
        triangles.push([a, c, d]);
    }
    let mesh = TriMesh { vertices, triangles };
    let mut world = new_world(&settings());
    xnav_core::sim::scene::add_trimesh(&mut world, &mesh).unwrap();
    let mut sim = RobotSim::spawn(world, model("dingo"), &settings(), 0.0, 0.0, 0.0, 0.0);
    sim.set_velocity_command(0.5, 0.0);
    let mut first_touch = None;
    for step in 0..400 {
        sim.step();
        if sim.base_touches_obstacle() {
            first_touch.get_or_insert((step, sim.base_position().x));
        }
    }
    let (step, x) = first_touch.expect("the wall 3 m ahead stops the robot");
    assert!(x > 2.4, "touched an obstacle at x = {x:.2} m (step {step}): the floor counted as one");
}

fn fixture(name: &str) -> (String, RobotFile, PathBuf) {
    let path = project().root.join("tests/fixtures/urdf").join(format!("{name}.ron"));
    (name.to_string(), robot_file(&path), path.parent().unwrap().to_path_buf())
}

#[test]
fn urdf_fixtures_load_with_their_declared_masses_and_stand_or_drive() {
    let (name, file, dir) = fixture("tiny_quadruped");
    let (m, warnings) = model_of(&name, &file, &dir).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(m.kind, RobotKind::Quadruped);
    assert_eq!(m.joints.len(), 12);
    assert!((m.total_mass() - 7.2).abs() < 1e-9, "{}", m.total_mass());
    assert_eq!(m.joints[3].name, "FR_hip_joint", "canonical order FL, FR, RL, RR");
    assert_stands(&m);

    let (name, file, dir) = fixture("tiny_wheeled");
    let (m, _) = model_of(&name, &file, &dir).unwrap();
    assert_eq!(m.kind, RobotKind::Wheeled);
    assert!((m.total_mass() - 4.5).abs() < 1e-9, "{}", m.total_mass());
    match m.actuation {
        xnav_core::robot::model::Actuation::Drive { track, wheel_radius, .. } => {
            assert!((track - 0.28).abs() < 1e-9 && (wheel_radius - 0.05).abs() < 1e-9, "{track} {wheel_radius}");
        }
        _ => panic!("wheeled"),
    }
    assert_tracks(&m);
}

#[test]
fn bad_urdf_input_gives_clear_errors() {
    let (name, file, dir) = fixture("missing_link");
    let e = model_of(&name, &file, &dir).unwrap_err().to_string();
    assert_eq!(e, "joint \"caster_joint\" names a child link \"castor\" that the URDF does not define");
    let (name, file, dir) = fixture("unmatched_pattern");
    let e = model_of(&name, &file, &dir).unwrap_err().to_string();
    assert!(
        e.starts_with(
            "the joint pattern \"{leg}_{joint}_jnt\" gives \"FL_hip_jnt\", which matches no joint of the \
        URDF; its joints are: FL_hip_joint,"
        ),
        "{e}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_xnav-bench"))
        .args(["validate", "tests/fixtures/urdf/missing_link.ron"])
        .current_dir(&project().root)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("tests/fixtures/urdf/missing_link.ron:5:3: urdf: joint \"caster_joint\""), "{stderr}");
}

/// The published total masses (ROBOT_SPECS.md) of the real robots' URDFs.
const PUBLISHED_MASSES: [(&str, f64); 6] =
    [("a1", 13.741), ("go2", 16.087), ("anymal_b", 30.621), ("jackal", 18.432), ("dingo", 10.323), ("create3", 3.05)];

#[test]
fn real_urdfs_load_through_robot_files_with_their_published_masses() {
    for (name, published) in PUBLISHED_MASSES {
        let path = project().folder(Catalog::Robots).join("urdf").join(format!("{name}.ron"));
        let file = robot_file(&path);
        let (m, _) = model_of(name, &file, path.parent().unwrap()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mass = m.total_mass();
        assert!((mass - published).abs() / published < 0.02, "{name}: {mass:.3} kg vs {published} kg published");
        match m.kind {
            RobotKind::Quadruped => assert_stands(&m),
            RobotKind::Wheeled => assert_tracks(&m),
        }
    }
}

#[test]
fn robot_commands_print_json_with_snake_case_si_fields() {
    let run = |args: &[&str]| {
        let out =
            Command::new(env!("CARGO_BIN_EXE_xnav-bench")).args(args).current_dir(&project().root).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let inspect = run(&["robot", "inspect", "go2", "--json"]);
    assert_eq!(inspect["kind"], "quadruped");
    assert_eq!(inspect["actuated_joints"], 12);
    assert!((inspect["total_mass_kg"].as_f64().unwrap() - 16.085).abs() < 1e-6);
    let samples = run(&["robot", "sample", "template_small_quadruped", "--count", "3", "--seed", "5", "--json"]);
    let first = &samples["samples"][0];
    for key in ["trunk_length", "thigh_mass", "kp_factor", "total_mass", "kp", "kd"] {
        assert!(first[key].is_f64(), "{key} missing in {first}");
    }
    assert_eq!(samples["samples"].as_array().unwrap().len(), 3);
    let again = run(&["robot", "sample", "template_small_quadruped", "--count", "1", "--seed", "5", "--json"]);
    assert_eq!(again["samples"][0], samples["samples"][0], "sample 0 does not depend on the count");
    let wheeled = run(&["robot", "sample", "template_wheeled", "--count", "1", "--json"]);
    assert!(wheeled["samples"][0]["base_width"].is_f64());
    let stand = run(&["robot", "stand", "a1", "--seconds", "1", "--json"]);
    assert_eq!(stand["fell"], false);
    let drive = run(&["robot", "drive", "jackal", "--seconds", "2", "--json"]);
    assert!(drive["linear_error_ratio"].as_f64().unwrap() < 0.1);
}

#[test]
fn impulse_joints_are_a_working_alternative() {
    let impulse = Simulation { joints: JointModel::Impulse, ..settings() };
    let m = model("a1");
    let report = checks::stand(&m, &impulse, 3.0);
    assert!(!report.fell, "{report:?}");
    let mut world = new_world(&impulse);
    add_ground_plane(&mut world, 10.0);
    let sim = RobotSim::spawn(world, m.clone(), &impulse, 0.0, 0.0, 0.0, 0.0);
    let (q, _) = sim.joint_state().unwrap();
    for (k, (a, b)) in q.iter().zip(m.nominal_q()).enumerate() {
        assert!((a - b).abs() < 1e-3, "joint {k} starts at {a}, standing pose {b}");
    }
}

/// The foot-space gait's inverse kinematics: on the real robots and on template samples, every
/// foot reaches targets up to 8 cm from where it stands (forward, back, up), to a tenth of a
/// millimetre, and keeps its knee bending the way it stood.
#[test]
fn place_foot_reaches_targets_around_the_standing_foot_keeping_the_knee_direction() {
    use xnav_core::robot::model::Actuation;
    let mut models = vec![model("go2"), model("a1"), model("anymal_b")];
    for name in ["template_small_quadruped", "template_large_quadruped"] {
        let (file, _) = shipped(name);
        models.extend((0..20).map(|k| sampled_model(name, &file, 3, k).unwrap()));
    }
    for m in &models {
        let Actuation::Legs { standing_pose, .. } = &m.actuation else { panic!("{} is a quadruped", m.name) };
        for leg in 0..4 {
            let home = m.foot_position(leg, standing_pose);
            for (dx, dz) in [(0.08, 0.0), (-0.08, 0.0), (0.0, 0.06), (0.05, 0.05), (-0.04, 0.02)] {
                let mut q = *standing_pose;
                let target = home + glam::DVec3::new(dx, 0.0, dz);
                m.place_foot(leg, &mut q, target);
                let reached = m.foot_position(leg, &q);
                let miss = (reached.x - target.x).hypot(reached.z - target.z);
                assert!(miss < 1e-4, "{} leg {leg}: ({dx}, {dz}) missed by {miss:.5} m", m.name);
                assert_eq!(q[3 * leg], standing_pose[3 * leg], "the hip stays");
                assert_eq!(
                    q[3 * leg + 2].signum(),
                    standing_pose[3 * leg + 2].signum(),
                    "{} leg {leg}: the knee flipped",
                    m.name
                );
            }
        }
    }
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap().flatten() {
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// The six URDF robots need nothing outside the repository: `robots/` copied alone into a fresh
/// folder, with no `shared/` beside it or above it, loads every one at its published mass.
#[test]
fn a_fresh_clone_without_shared_loads_all_six_urdf_robots() {
    let scratch = std::env::temp_dir().join(format!("xnav-fresh-clone-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    let clone = scratch.join("xnav");
    copy_tree(&project().root.join("robots"), &clone.join("robots"));
    assert!(
        clone.ancestors().all(|dir| !dir.join("shared").join("robots-urdf").exists()),
        "a shared/robots-urdf is reachable from {}",
        clone.display()
    );
    for (name, published) in PUBLISHED_MASSES {
        let path = clone.join("robots/urdf").join(format!("{name}.ron"));
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(!text.contains("../"), "{name}: its URDF path leaves the robot folder");
        let file = robot_file(&path);
        let (m, _) =
            model_of(name, &file, path.parent().unwrap()).unwrap_or_else(|e| panic!("{name} in a fresh clone: {e}"));
        assert!((m.total_mass() - published).abs() / published < 0.02, "{name}: {} kg", m.total_mass());
    }
    let _ = std::fs::remove_dir_all(scratch);
}
