//! Every shipped RON file parses and validates, and the resolved form of every experiment under
//! every profile is snapshot-tested, so a change to any robot, environment, method, pipeline or
//! profile shows up as a reviewable diff.

use std::path::{Path, PathBuf};

use xnav_core::config::{
    AnyConfig, Catalog, FileKind, OverrideRequest, Project, ResolvedExperiment, SourceFile, resolve_experiment,
    ron_options, to_ron_string,
};

fn project() -> Project {
    Project::at(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
}

fn ron_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.is_dir() {
            ron_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "ron") {
            out.push(path);
        }
    }
}

/// Resolution with no environment variables, so the host's `XNAV_…` never leaks in.
fn resolve(project: &Project, experiment: &str, profile: Option<&str>) -> ResolvedExperiment {
    let path = project.folder(Catalog::Experiments).join(format!("{experiment}.ron"));
    let request = OverrideRequest { profile: profile.map(str::to_string), env: vec![], set: vec![] };
    resolve_experiment(project, &path, &request).unwrap_or_else(|e| panic!("{experiment} / {profile:?}:\n{e}"))
}

#[test]
fn every_shipped_file_parses_and_validates() {
    let project = project();
    let mut files = Vec::new();
    for folder in ["robots", "environments", "experiments"] {
        ron_files(&project.root.join(folder), &mut files);
    }
    assert!(files.len() >= 30, "expected the shipped config files, found {}", files.len());
    let mut kinds = std::collections::BTreeMap::<&str, usize>::new();
    for path in &files {
        let file = SourceFile::read(path, path.strip_prefix(&project.root).unwrap().to_path_buf()).unwrap();
        let kind = FileKind::detect(&file, path).unwrap();
        AnyConfig::parse(&file, kind).unwrap_or_else(|e| panic!("{e}"));
        *kinds.entry(kind.noun()).or_default() += 1;
    }
    assert_eq!(kinds.get("experiment"), Some(&3));
    assert_eq!(kinds.get("profile"), Some(&3));
    assert!(kinds.get("robot").copied().unwrap_or(0) >= 9);
}

#[test]
fn the_six_test_robots_and_three_templates_are_shipped() {
    let names = project().list(Catalog::Robots);
    for robot in [
        "go2",
        "a1",
        "anymal_b",
        "jackal",
        "dingo",
        "create3",
        "template_small_quadruped",
        "template_large_quadruped",
        "template_wheeled",
    ] {
        assert!(names.iter().any(|n| n == robot), "missing robots/{robot}.ron in {names:?}");
    }
}

#[test]
fn fixed_robots_weigh_what_their_sources_publish() {
    // Totals from ROBOT_SPECS.md: Go2 URDF 16.087 kg, A1 (legged_gym) 12.454, ANYmal B
    // (legged_gym) 30.621, Jackal 18.432, Dingo-D 10.323, Create 3 3.05.
    let project = project();
    let resolved = resolve(&project, "table3", None);
    let expected = [
        ("go2", 16.087),
        ("a1", 12.454),
        ("anymal_b", 30.621),
        ("jackal", 18.432),
        ("dingo", 10.323),
        ("create3", 3.05),
    ];
    for (name, published) in expected {
        let mass = match &resolved.robots[name] {
            xnav_core::config::robot::RobotFile::Quadruped(q) => q.body.total_mass(),
            xnav_core::config::robot::RobotFile::Wheeled(w) => w.body.total_mass(),
            other => panic!("{name} is a {}", other.variant_name()),
        };
        assert!((mass - published).abs() / published < 0.01, "{name}: {mass} kg vs {published} kg published");
    }
}

#[test]
fn the_small_quadruped_template_is_within_30_kg_and_the_large_is_not() {
    let resolved = resolve(&project(), "table3", None);
    let mass = |name: &str| match &resolved.robots[name] {
        xnav_core::config::robot::RobotFile::QuadrupedTemplate(t) => t.template.total_mass(),
        _ => panic!("{name} is not a quadruped template"),
    };
    assert!(mass("template_small_quadruped") < 30.0);
    assert!(mass("template_large_quadruped") > 30.0);
}

#[test]
fn the_paper_profile_changes_nothing() {
    let project = project();
    for experiment in project.list(Catalog::Experiments) {
        let plain = resolve(&project, &experiment, None);
        let paper = resolve(&project, &experiment, Some("paper"));
        assert_eq!(plain.settings, paper.settings, "{experiment}");
    }
}

#[test]
fn paper_values_survive_resolution() {
    let s = resolve(&project(), "table3", None).settings;
    assert_eq!(s.experts.ppo.batch_size(), 24576);
    assert_eq!(s.experts.ppo.iterations, 4000);
    assert_eq!(s.experts.ppo.actor_hidden, vec![1024, 512, 256]);
    assert_eq!(s.simulation.control_dt(), 0.02);
    assert_eq!(s.distillation.encoders.model_width(), 256);
    assert_eq!(s.eval.trials_per_robot, 3000);
    assert_eq!(s.eval.max_steps, 750);
    assert_eq!(s.demonstrations.per_expert, 4096);
}

#[test]
fn a_resolved_experiment_reads_back_identical() {
    let project = project();
    for profile in [None, Some("smoke"), Some("cpu")] {
        let resolved = resolve(&project, "table5", profile);
        let text = to_ron_string(&resolved);
        let back: ResolvedExperiment = ron_options().from_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(back, resolved, "{profile:?}");
    }
}

#[test]
fn variants_change_only_what_they_set() {
    let resolved = resolve(&project(), "table5", None);
    use xnav_core::config::method::{ChunkLoss, InferenceStrategy, Method};
    let nav = |name: &str| match &resolved.methods[name] {
        Method::NavAct(m) => m.clone(),
        other => panic!("{name} is {}", other.variant_name()),
    };
    let base = nav("xnav");
    let l1 = nav("xnav_l1");
    assert_eq!(l1.loss, ChunkLoss::L1);
    assert_eq!(l1.display_name, "X-Nav w L1");
    assert_eq!(l1.inference, base.inference);
    let ec = nav("xnav_ec");
    assert_eq!(ec.inference.wheeled, InferenceStrategy::ExecuteChunk);
    assert_eq!(ec.inference.quadruped, InferenceStrategy::ExecuteChunk);
    assert_eq!(nav("xnav_wo_te").inference.wheeled, InferenceStrategy::FirstAction);
    assert_eq!(nav("xnav_fte").inference.quadruped, InferenceStrategy::TemporalEnsemble);
}

#[test]
fn teachers_are_resolved_with_their_students() {
    let resolved = resolve(&project(), "table3", None);
    assert!(resolved.methods.contains_key("dp"));
    assert_eq!(resolved.methods["cp"].teacher(), Some("dp"));
}

#[test]
fn overrides_apply_in_order_profile_then_environment_then_command_line() {
    let project = project();
    let path = project.folder(Catalog::Experiments).join("table3.ron");
    let request = OverrideRequest {
        profile: Some("smoke".into()),
        env: vec![("XNAV_EVAL__TRIALS_PER_ROBOT".into(), "7".into()), ("XNAV_SEED".into(), "9".into())],
        set: vec!["eval.trials_per_robot=11".into()],
    };
    let r = resolve_experiment(&project, &path, &request).unwrap();
    assert_eq!(r.settings.eval.trials_per_robot, 11, "--set wins over the environment and the profile");
    assert_eq!(r.settings.seed, 9, "the environment wins over the file");
    assert_eq!(r.settings.experts.ppo.iterations, 2, "the profile wins over the file");
    assert_eq!(r.overrides.last().map(String::as_str), Some("--set eval.trials_per_robot=11"));
}

#[test]
fn resolved_experiments_match_their_snapshots() {
    let project = project();
    let experiments = project.list(Catalog::Experiments);
    assert_eq!(experiments, ["table3", "table4", "table5"]);
    for experiment in &experiments {
        for profile in ["smoke", "cpu", "paper"] {
            let text = to_ron_string(&resolve(&project, experiment, Some(profile)));
            insta::assert_snapshot!(format!("resolved_{experiment}_{profile}"), text);
        }
    }
}
