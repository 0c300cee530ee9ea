//! The locomotion layer (issue 45) on the smoke profile: a policy trains, pauses and resumes
//! from the command line, `robot walk` prints its figures for a robot and for sampled
//! embodiments and refuses a robot of another group; the Planner and an expert navigate on it
//! (the expert's demonstrations record its joint targets), and `run` trains it as a job where
//! it is missing; a quadruped standing still under a
//! standing command is paid for it and does not fall; and a locomotion section that names a
//! wheeled group is an error that names the field.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::robot::RobotGroup;
use xnav_core::config::{Catalog, OverrideRequest, Project, resolve_experiment};
use xnav_core::task::locomotion::{VelocityCommand, WalkEnv};

fn root() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xnav-locomotion-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn xnav(args: &[&str]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_xnav-bench"));
    command.args(args).current_dir(root());
    for (name, _) in std::env::vars().filter(|(k, _)| k.starts_with("XNAV_")) {
        command.env_remove(name);
    }
    command.output().expect("xnav-bench runs")
}

fn ok(args: &[&str]) -> String {
    let out = xnav(args);
    assert!(out.status.success(), "{args:?} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("utf-8")
}

fn json(args: &[&str]) -> serde_json::Value {
    let text = ok(args);
    assert_eq!(text.trim().lines().count(), 1, "one JSON object: {text}");
    serde_json::from_str(&text).expect("JSON")
}

/// The four commanded cases of a walk report, each with finite figures over `walks` walks.
fn assert_walk_figures(report: &serde_json::Value, walks: u64) {
    assert_eq!(report["levels"], serde_json::json!([0, 1, 2, 3, 4, 5]), "{report}");
    let cases = report["cases"].as_array().expect("cases");
    assert_eq!(
        cases.iter().map(|c| c["case"].as_str().unwrap()).collect::<Vec<_>>(),
        ["forward", "turning", "standing", "fast"]
    );
    for case in cases {
        assert_eq!(case["walks"], walks, "{case}");
        for field in ["tracking_error_mps", "yaw_error_radps", "mean_forward_speed_mps", "fall_rate"] {
            assert!(case[field].as_f64().is_some_and(f64::is_finite), "{field} in {case}");
        }
    }
    let forward: Vec<f64> = cases.iter().map(|c| c["command"]["forward"].as_f64().unwrap()).collect();
    assert_eq!(forward, [0.5, 0.5, 0.0, 1.0]);
    assert_eq!(cases[1]["command"]["yaw"], 0.5);
}

#[test]
fn a_smoke_locomotion_policy_trains_resumes_and_walks() {
    let results = scratch("train");
    let r = results.to_str().unwrap();
    let train = ["train", "locomotion", "table3", "--group", "small_quad", "--profile", "smoke", "--results", r];
    let paused = json(&[&train[..], &["--stop-after", "1", "--json"]].concat());
    assert_eq!(paused["paused_at_iteration"], 1);
    let again = xnav(&train);
    assert!(!again.status.success(), "a second start over a run in progress must not overwrite it");
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"), "{}", String::from_utf8_lossy(&again.stderr));
    let summary = json(&[&train[..], &["--resume", "--json"]].concat());
    assert_eq!(summary["iterations"], 2);
    assert_eq!(summary["env_steps"], 2 * 4 * 16, "2 iterations × 4 environments × 16 steps");
    assert_walk_figures(&summary["walk"], 6);
    let dir = results.join("locomotion/smoke/small_quad");
    for file in ["metrics.csv", "curves.png", "summary.json", "resolved.ron", "policy/policy.json", "policy/model.bpk"]
    {
        assert!(dir.join(file).is_file(), "{file} written");
    }

    let policy = dir.join("policy");
    let p = policy.to_str().unwrap();
    let go2 = json(&["robot", "walk", "go2", "--policy", p, "--profile", "smoke", "--count", "6", "--json"]);
    assert_eq!(go2["robots"], "go2");
    assert_walk_figures(&go2, 6);
    let sampled = json(&[
        "robot",
        "walk",
        "template_small_quadruped",
        "--policy",
        p,
        "--profile",
        "smoke",
        "--count",
        "12",
        "--json",
    ]);
    assert_eq!(sampled["robots"], "12 sampled small_quad embodiments");
    assert_walk_figures(&sampled, 12);

    let large = xnav(&["robot", "walk", "anymal_b", "--policy", p, "--profile", "smoke"]);
    assert!(!large.status.success());
    let why = String::from_utf8_lossy(&large.stderr);
    assert!(why.contains("anymal_b is a large_quad robot") && why.contains("walks small_quad"), "{why}");
    let wheeled = xnav(&["robot", "walk", "jackal", "--policy", p, "--profile", "smoke"]);
    assert!(!wheeled.status.success());
    assert!(String::from_utf8_lossy(&wheeled.stderr).contains("jackal is wheeled"));

    // The Planner row on learned locomotion walks Go2 with this policy (no gait prior under
    // it); a results folder without the policy says how to train one.
    let experiment = walking_planner_experiment(&results);
    let e = experiment.to_str().unwrap();
    ok(&["run", e, "--profile", "smoke", "--results", r, "--jobs", "1", "--threads", "1"]);
    let records =
        xnav_data::trials::read(&results.join("walking_planner/smoke/trials/planner_walking/go2.parquet")).unwrap();
    assert_eq!(records.len(), 4);
    assert!(records.iter().all(|t| t.path_m > 0.0 && t.final_distance_m.is_finite()), "{records:?}");

    // An expert on learned locomotion: it commands a forward speed and a yaw rate, the policy
    // above walks them; the Expert row walks Go2 so, and its demonstrations record the joint
    // targets the locomotion set, not its commands.
    let walking_expert = expert_on_learned_locomotion_sets();
    let sets: Vec<&str> = walking_expert.iter().flat_map(|s| ["--set", s.as_str()]).collect();
    let expert_row = expert_row_experiment(&results);
    let x = expert_row.to_str().unwrap();
    ok(&[&["run", x, "--profile", "smoke", "--results", r, "--jobs", "1", "--threads", "1"][..], &sets].concat());
    let expert: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(results.join("experts/smoke/small_quad/policy/policy.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(expert["meta"]["action_size"], 2, "a forward speed and a yaw rate");
    assert_eq!(expert["meta"]["on_learned_locomotion"], true);
    let records = xnav_data::trials::read(&results.join("expert_row/smoke/trials/expert/go2.parquet")).unwrap();
    assert_eq!(records.len(), 4);
    assert!(records.iter().all(|t| t.path_m > 0.0 && t.final_distance_m.is_finite()), "{records:?}");
    ok(&[&["collect", "table3", "--profile", "smoke", "--results", r, "--threads", "1"][..], &sets].concat());
    let meta = xnav_data::demos::read_meta(&results.join("demos/smoke/demonstrations.parquet")).unwrap();
    let resolved: xnav_core::config::ResolvedExperiment =
        xnav_core::config::ron_options().from_str(&meta.resolved_config).unwrap();
    let layout = xnav_core::task::env::terms::unified_layout(&resolved.settings.unified);
    let (set, _) = xnav_data::demos::read(&results.join("demos/smoke/demonstrations.parquet"), &layout).unwrap();
    assert!(!set.episodes.is_empty());
    let width = xnav_core::task::layout::unified_action_layout().size();
    for episode in &set.episodes {
        let joints: Vec<Vec<f64>> = episode
            .actions
            .chunks(width)
            .map(|a| xnav_core::task::layout::robot_action(xnav_core::config::robot::RobotKind::Quadruped, a))
            .collect();
        assert_eq!(joints[0].len(), 12, "one joint target per joint");
        let moving = (0..12).filter(|&j| joints.iter().any(|a| a[j].abs() > 1e-6)).count();
        assert!(moving > 2, "the recorded actions are the locomotion's joint targets: {moving} joints move");
    }
    // Without the policy under it, training such an expert says how to get one.
    let bare = scratch("no-walking-policy");
    let missing = xnav(
        &[
            &["train", "expert", "table3", "--group", "small_quad", "--profile", "smoke"][..],
            &["--results", bare.to_str().unwrap()],
            &sets,
        ]
        .concat(),
    );
    assert!(!missing.status.success());
    let why = String::from_utf8_lossy(&missing.stderr);
    assert!(why.contains("the small_quad expert walks on") && why.contains("xnav-bench train locomotion"), "{why}");
    let _ = std::fs::remove_dir_all(&bare);

    // `run` adopted the policy `train locomotion` made above: it trained no other.
    let status: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("job.json")).unwrap()).unwrap();
    assert_eq!(status["finished"], true, "{status}");
    assert_eq!(summary["iterations"], 2);
    // In a results folder without it, `run` trains the locomotion policy as a job of its own
    // before the row that walks on it.
    let empty = scratch("no-locomotion");
    let fresh = empty.to_str().unwrap();
    let out = ok(&["run", e, "--profile", "smoke", "--results", fresh, "--jobs", "1", "--threads", "1", "--dry-run"]);
    assert!(out.contains("locomotion/small_quad"), "{out}");
    ok(&["run", e, "--profile", "smoke", "--results", fresh, "--jobs", "1", "--threads", "1"]);
    let trained = empty.join("locomotion/smoke/small_quad");
    assert!(trained.join("policy/policy.json").is_file() && trained.join("job.json").is_file());
    assert!(empty.join("walking_planner/smoke/trials/planner_walking/go2.parquet").is_file());
    let _ = std::fs::remove_dir_all(&results);
    let _ = std::fs::remove_dir_all(&empty);
}

/// Table III's trial rule with the Planner on learned locomotion as its one row, on Go2, as
/// `walking_planner.ron` in `dir`.
fn walking_planner_experiment(dir: &Path) -> PathBuf {
    let table3 = std::fs::read_to_string(root().join("experiments/table3.ron")).unwrap();
    let robots = r#"robots: ["go2", "a1", "anymal_b", "jackal", "dingo", "create3"]"#;
    let methods = r#"methods: ["bc", "bct", "dp", "cp", "xnav", "planner", "expert"]"#;
    assert!(table3.contains(robots) && table3.contains(methods));
    let path = dir.join("walking_planner.ron");
    let text = table3.replace(robots, r#"robots: ["go2"]"#).replace(methods, r#"methods: ["planner_walking"]"#);
    std::fs::write(&path, text).unwrap();
    path
}

/// `--set` values that make the small quadrupeds' expert navigate on learned locomotion, the
/// only expert: no gait prior, its path tracker as teacher, the students without the gait clock.
fn expert_on_learned_locomotion_sets() -> Vec<String> {
    vec![
        r#"experts.groups=[(group: "SmallQuad", template: "template_small_quadruped", eval_levels: [0], path_tracker: {"RegulatedPurePursuit": {}}, learned_locomotion: (speed: 1.0, yaw_rate: 1.0, linear_acceleration: 1.0, angular_acceleration: 2.0))]"#.into(),
        "unified.gait_clock=false".into(),
        "unified.actions_on_gait_prior=false".into(),
    ]
}

/// Table III's trial rule with the Expert row as its one row, on Go2, as `expert_row.ron` in
/// `dir`.
fn expert_row_experiment(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(walking_planner_experiment(dir)).unwrap();
    let path = dir.join("expert_row.ron");
    std::fs::write(&path, text.replace(r#"methods: ["planner_walking"]"#, r#"methods: ["expert"]"#)).unwrap();
    path
}

fn resolved(set: &[&str]) -> Result<xnav_core::config::ResolvedExperiment, String> {
    let project = Project::at(root());
    let path = project.folder(Catalog::Experiments).join("table3.ron");
    let request = OverrideRequest {
        profile: Some("smoke".into()),
        set: set.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    resolve_experiment(&project, &path, &request).map_err(|e| e.to_string())
}

#[test]
fn a_quadruped_asked_to_stand_is_paid_for_standing_and_stays_up() {
    let r = resolved(&["locomotion.episode_length=2.0"]).unwrap();
    let (rewards, report) = walk_in_place(&r, RobotGroup::SmallQuad, "template_small_quadruped", 0.0);
    assert!(report.success, "holding the standing pose it does not fall: {:?}", report.ending);
    // Standing still under a standing command: the tracking terms pay nearly their weights
    // (1 + 0.5, × dt) on the steps after the robot settles.
    let mean = mean_of(&rewards[rewards.len() / 2..]);
    assert!(mean > 0.8 * 1.5 * 0.02, "mean settled reward {mean}");
}

#[test]
fn a_large_quadruped_exploring_is_paid_only_with_its_groups_torque_weight() {
    // Joint targets jittering by ±0.5 (× action_scale) about the standing pose, as an
    // untrained policy's noise moves them: with legged_gym's ANYmal weights the step's sum
    // stays positive; with A1's torque weight the torques outweigh the tracking terms and the
    // clip at 0 leaves nothing to learn from.
    let mut r = resolved(&["locomotion.episode_length=2.0"]).unwrap();
    let template = "template_large_quadruped";
    let (own, _) = walk_in_place(&r, RobotGroup::LargeQuad, template, 0.5);
    r.settings.locomotion.as_mut().unwrap().regularizers_by_group.clear();
    let (small_weights, _) = walk_in_place(&r, RobotGroup::LargeQuad, template, 0.5);
    let (own, small_weights) = (mean_of(&own), mean_of(&small_weights));
    assert!(own > 0.1 * 1.5 * 0.02, "with ANYmal's weights: mean reward {own}");
    assert!(small_weights < 0.1 * own, "with A1's weights: mean reward {small_weights}, against {own}");
}

fn mean_of(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// The rewards of one 2 s walk of a `group` robot of `template` under a standing command, its
/// joint targets the standing pose ± `jitter` (alternating at every step), and how it ended.
fn walk_in_place(
    r: &xnav_core::config::ResolvedExperiment,
    group: RobotGroup,
    template: &str,
    jitter: f64,
) -> (Vec<f64>, xnav_core::task::env::EpisodeReport) {
    let EnvironmentFile::TrainingGrid(grid) = r.environments[&r.settings.experts.grid].clone() else { panic!() };
    let mut env = WalkEnv::new(&r.settings, &grid, group, template, &r.robots[template], 0, 3);
    env.fix_level(Some(0));
    env.fix_command(Some(VelocityCommand::default()));
    let mut rewards = Vec::new();
    for step in 0..env.steps_per_episode() {
        let sign = if step % 2 == 0 { 1.0 } else { -1.0 };
        let (reward, report) = env.step(&[sign * jitter; 12]);
        rewards.push(reward);
        if let Some(report) = report {
            return (rewards, report);
        }
    }
    panic!("the episode ends at its length")
}

/// The planar speed of a quadruped standing under a zero action for `seconds`, at its fastest
/// over the last second, with the settings `set`.
fn fastest_standing_speed(set: &[&str], seconds: f64) -> f64 {
    let r = resolved(set).unwrap();
    let EnvironmentFile::TrainingGrid(grid) = r.environments[&r.settings.experts.grid].clone() else { panic!() };
    let template = "template_small_quadruped";
    let mut env = WalkEnv::new(&r.settings, &grid, RobotGroup::SmallQuad, template, &r.robots[template], 0, 3);
    env.fix_level(Some(0));
    env.fix_command(Some(VelocityCommand::default()));
    let steps = (seconds / 0.02).round() as usize;
    let mut fastest: f64 = 0.0;
    for step in 0..steps {
        env.step(&[0.0; 12]);
        if step + 50 >= steps {
            let v = env.base_linear_velocity();
            fastest = fastest.max(v.x.hypot(v.y));
        }
    }
    fastest
}

#[test]
fn a_push_shoves_a_standing_quadruped_and_none_comes_without_one() {
    let still = fastest_standing_speed(&["locomotion.episode_length=5.0"], 2.0);
    let pushed = fastest_standing_speed(
        &["locomotion.episode_length=5.0", "locomotion.push=(interval: 1.5, max_speed: 1.0)"],
        2.0,
    );
    assert!(pushed > still + 0.2, "a shove of up to 1 m/s per axis at 1.5 s: {pushed} m/s, unpushed {still} m/s");
}

#[test]
fn a_locomotion_layer_for_a_wheeled_group_names_the_field() {
    let error = resolved(&["locomotion.groups=[\"Wheeled\"]"]).unwrap_err();
    assert!(error.contains("locomotion.groups[0]") && error.contains("not a quadruped group"), "{error}");
}
