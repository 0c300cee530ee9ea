//! Stage 1 on the smoke profile: each group trains for a few iterations with finite losses, the
//! policy artifact round-trips, and a paused run resumes where it stopped, exactly as if it had
//! never stopped.

use std::path::{Path, PathBuf};

use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::robot::RobotGroup;
use xnav_core::config::{Catalog, OverrideRequest, Project, resolve_experiment};
use xnav_learn::ppo::checkpoint::{Checkpoint, ExpertPolicy};
use xnav_learn::ppo::model::ActorCritic;
use xnav_learn::ppo::run::{Outcome, RunOptions, read_metrics, train_expert};
use xnav_learn::ppo::train::ExpertSetup;

fn setup(group: RobotGroup, iterations: usize) -> ExpertSetup {
    let project = Project::at(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."));
    let path = project.folder(Catalog::Experiments).join("table3.ron");
    let request = OverrideRequest {
        profile: Some("smoke".into()),
        set: vec![format!("experts.ppo.iterations={iterations}"), "experts.eval_episodes_per_level=2".into()],
        ..Default::default()
    };
    let r = resolve_experiment(&project, &path, &request).unwrap();
    let spec = r.settings.experts.groups.iter().find(|g| g.group == group).unwrap().clone();
    let EnvironmentFile::TrainingGrid(grid) = r.environments[&r.settings.experts.grid].clone() else { panic!() };
    ExpertSetup {
        settings: r.settings.clone(),
        group,
        template: r.robots[&spec.template].clone(),
        template_name: spec.template,
        grid,
        threads: 2,
        device: xnav_learn::device::device("flex").unwrap(),
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xnav-experts-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn options(out: &Path, resume: bool, stop_after: Option<usize>) -> RunOptions {
    RunOptions {
        out_dir: out.to_path_buf(),
        resume,
        resolved_ron: "test".into(),
        command: "test".into(),
        eval_levels: vec![0],
        eval_episodes_per_level: 2,
        stop_after,
    }
}

/// Observations to probe a policy with: a fixed pseudo-random batch.
fn probe(size: usize) -> Vec<f32> {
    (0..4 * size).map(|i| ((i * 7919 % 1000) as f32 / 500.0) - 1.0).collect()
}

fn trains_and_round_trips(group: RobotGroup) {
    let out = scratch(group.snake_name());
    let s = setup(group, 2);
    let Outcome::Finished(summary) = train_expert(s.clone(), &options(&out, false, None), &mut |_, _| {}).unwrap() else { panic!("paused") };
    assert_eq!(summary.iterations, 2);
    assert!(summary.env_steps > 0);
    for row in read_metrics(&out.join("metrics.csv"), usize::MAX).unwrap() {
        for name in ["surrogate_loss", "value_loss", "entropy", "kl", "grad_norm"] {
            let v = row.get(name).unwrap();
            assert!(v.is_finite(), "{name} = {v}");
        }
    }
    assert!(out.join("curves.png").is_file() && out.join("summary.json").is_file());
    // The policy artifact acts exactly as the final checkpoint's networks, each read back from
    // its own file.
    let device = xnav_learn::device::device("flex").unwrap();
    let a = ExpertPolicy::load(&out.join("policy"), &device).unwrap();
    let checkpoint = Checkpoint::latest(&out.join("checkpoints")).unwrap().unwrap();
    let m = &checkpoint.state.meta;
    let fresh = xnav_learn::device::seeded(&device, 0, || ActorCritic::new(m.observation_size, m.action_size, &m.actor_hidden, &m.critic_hidden, 1.0, &device));
    let b = ExpertPolicy::new(m.clone(), checkpoint.state.normalizer.clone(), &checkpoint.load_model(fresh).unwrap(), &device);
    let x = probe(a.meta.observation_size);
    assert_eq!(a.act(&x), b.act(&x));
    assert_eq!(a.meta.observation_size, s.observation_size());
    // A finished run is not silently overwritten.
    let again = train_expert(s, &options(&out, false, None), &mut |_, _| {});
    assert!(again.err().unwrap().contains("--resume"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn wheeled_expert_trains_and_round_trips() {
    trains_and_round_trips(RobotGroup::Wheeled);
}

#[test]
fn small_quadruped_expert_trains_and_round_trips() {
    trains_and_round_trips(RobotGroup::SmallQuad);
}

#[test]
fn large_quadruped_expert_trains_and_round_trips() {
    trains_and_round_trips(RobotGroup::LargeQuad);
}

#[test]
fn a_resumed_run_continues_the_count_and_matches_an_uninterrupted_one() {
    let group = RobotGroup::Wheeled;
    let whole = scratch("whole");
    train_expert(setup(group, 3), &options(&whole, false, None), &mut |_, _| {}).unwrap();

    let split = scratch("split");
    let Outcome::Paused { iteration } = train_expert(setup(group, 3), &options(&split, false, Some(1)), &mut |_, _| {}).unwrap() else {
        panic!("should pause")
    };
    assert_eq!(iteration, 1);
    let mut seen = Vec::new();
    let Outcome::Finished(summary) = train_expert(setup(group, 3), &options(&split, true, None), &mut |m, _| seen.push(m.get("iteration").unwrap())).unwrap() else {
        panic!("paused")
    };
    assert_eq!(summary.iterations, 3);
    assert_eq!(seen, vec![2.0, 3.0], "resume continues the iteration count");
    assert_eq!(read_metrics(&split.join("metrics.csv"), usize::MAX).unwrap().len(), 3);

    let device = xnav_learn::device::device("flex").unwrap();
    let a = ExpertPolicy::load(&whole.join("policy"), &device).unwrap();
    let b = ExpertPolicy::load(&split.join("policy"), &device).unwrap();
    let x = probe(a.meta.observation_size);
    assert_eq!(a.act(&x), b.act(&x), "resuming changed the result");
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&split);
}

#[test]
fn resume_without_a_checkpoint_is_a_clear_error() {
    let out = scratch("none");
    let e = train_expert(setup(RobotGroup::Wheeled, 1), &options(&out, true, None), &mut |_, _| {}).err().unwrap();
    assert!(e.contains("no checkpoint"), "{e}");
}
