//! Stage 1 on the smoke profile: each group trains for a few iterations with finite losses, the
//! policy artifact round-trips, and a paused run resumes where it stopped, exactly as if it had
//! never stopped.

use std::path::{Path, PathBuf};
use xnav_learn::error::LearnError;

use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::robot::RobotGroup;
use xnav_core::config::{Catalog, OverrideRequest, Project, resolve_experiment};
use xnav_learn::ppo::checkpoint::{Checkpoint, ExpertPolicy};
use xnav_learn::ppo::locomotion::untrained_locomotion;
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
    let walks = spec.learned_locomotion.is_some();
    let mut setup = ExpertSetup {
        settings: r.settings.clone(),
        group,
        template: r.robots[&spec.template].clone(),
        template_name: spec.template,
        grid,
        threads: 2,
        device: xnav_learn::device::device("flex").unwrap(),
        locomotion: None,
    };
    // The pipeline's quadruped experts walk on their group's locomotion policy; an untrained
    // one carries the plumbing (tests/locomotion.rs trains one through the command line).
    if walks {
        setup.locomotion = Some(std::sync::Arc::new(untrained_locomotion(&setup).unwrap()));
    }
    setup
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
    let Outcome::Finished(summary) = train_expert(s.clone(), &options(&out, false, None), &mut |_, _| {}).unwrap()
    else {
        panic!("paused")
    };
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
    let fresh = xnav_learn::device::seeded(&device, 0, || {
        ActorCritic::new(m.observation_size, m.action_size, &m.actor_hidden, &m.critic_hidden, 1.0, &device)
    });
    let b = ExpertPolicy::new(
        m.clone(),
        checkpoint.state.normalizer.clone(),
        &checkpoint.load_model(fresh).unwrap(),
        &device,
    );
    let x = probe(a.meta.observation_size);
    assert_eq!(a.act(&x), b.act(&x));
    assert_eq!(a.meta.observation_size, s.observation_size());
    // A finished run is not silently overwritten.
    let again = train_expert(s, &options(&out, false, None), &mut |_, _| {});
    let Err(e) = again else { panic!("a second run over a finished one started") };
    assert!(matches!(&e, LearnError::Checkpoint(m) if m.contains("--resume")), "{e:?}");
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

fn resumes_exactly(group: RobotGroup) {
    let whole = scratch(&format!("whole-{}", group.snake_name()));
    train_expert(setup(group, 3), &options(&whole, false, None), &mut |_, _| {}).unwrap();

    let split = scratch(&format!("split-{}", group.snake_name()));
    let Outcome::Paused { iteration } =
        train_expert(setup(group, 3), &options(&split, false, Some(1)), &mut |_, _| {}).unwrap()
    else {
        panic!("should pause")
    };
    assert_eq!(iteration, 1);
    let mut seen = Vec::new();
    let Outcome::Finished(summary) =
        train_expert(setup(group, 3), &options(&split, true, None), &mut |m, _| seen.push(m.get("iteration").unwrap()))
            .unwrap()
    else {
        panic!("paused")
    };
    assert_eq!(summary.iterations, 3);
    assert_eq!(seen, vec![2.0, 3.0], "resume continues the iteration count");
    let (a_rows, b_rows) = (
        read_metrics(&whole.join("metrics.csv"), usize::MAX).unwrap(),
        read_metrics(&split.join("metrics.csv"), usize::MAX).unwrap(),
    );
    assert_eq!(b_rows.len(), 3);
    // The resumed iterations saw the same episodes: the same returns and losses.
    for name in ["mean_return", "value_loss", "surrogate_loss"] {
        assert_eq!(
            a_rows[2].get(name).map(f64::to_bits),
            b_rows[2].get(name).map(f64::to_bits),
            "{name} after resuming"
        );
    }

    let device = xnav_learn::device::device("flex").unwrap();
    let a = ExpertPolicy::load(&whole.join("policy"), &device).unwrap();
    let b = ExpertPolicy::load(&split.join("policy"), &device).unwrap();
    let x = probe(a.meta.observation_size);
    assert_eq!(a.act(&x), b.act(&x), "resuming changed the result");
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&split);
}

/// A paused run whose newest checkpoint was damaged resumes from the one before it, with a
/// warning, and still ends with the uninterrupted run's policy, byte for byte.
#[test]
fn a_damaged_checkpoint_is_skipped_for_the_one_before() {
    let group = RobotGroup::Wheeled;
    let whole = scratch("whole-damaged");
    train_expert(setup(group, 3), &options(&whole, false, None), &mut |_, _| {}).unwrap();
    let split = scratch("split-damaged");
    let Outcome::Paused { iteration: 2 } =
        train_expert(setup(group, 3), &options(&split, false, Some(2)), &mut |_, _| {}).unwrap()
    else {
        panic!("should pause after two iterations")
    };
    let checkpoints = split.join("checkpoints");
    let kept: Vec<String> = {
        let mut names: Vec<String> = std::fs::read_dir(&checkpoints)
            .unwrap()
            .flatten()
            .filter(|e| e.path().is_dir())
            .map(|e| e.file_name().to_string_lossy().to_string())
            .collect();
        names.sort();
        names
    };
    assert_eq!(kept, ["iteration_000001", "iteration_000002"], "the checkpoint before the newest is kept");
    let model = checkpoints.join("iteration_000002/model.bpk");
    let mut bytes = std::fs::read(&model).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x10;
    std::fs::write(&model, bytes).unwrap();
    assert_eq!(
        Checkpoint::latest(&checkpoints).unwrap().map(|c| c.state.iteration),
        Some(1),
        "the damaged newest is skipped"
    );
    let mut seen = Vec::new();
    let Outcome::Finished(_) =
        train_expert(setup(group, 3), &options(&split, true, None), &mut |m, _| seen.push(m.get("iteration").unwrap()))
            .unwrap()
    else {
        panic!("paused")
    };
    assert_eq!(seen, vec![2.0, 3.0], "iteration 2 runs again");
    for file in ["policy/model.bpk", "policy/policy.json"] {
        assert!(
            std::fs::read(whole.join(file)).unwrap() == std::fs::read(split.join(file)).unwrap(),
            "{file}: the resumed run wrote other bytes ({} and {})",
            whole.display(),
            split.display()
        );
    }
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&split);
}

#[test]
fn a_resumed_run_continues_the_count_and_matches_an_uninterrupted_one() {
    resumes_exactly(RobotGroup::Wheeled);
}

/// The articulated quadruped's episodes are replayed through rapier's multibody solver: the
/// replay must land on the same state bit for bit.
#[test]
fn a_resumed_quadruped_run_matches_an_uninterrupted_one() {
    resumes_exactly(RobotGroup::SmallQuad);
}

/// A checkpoint saves the episodes in progress instead of restarting them, so a run that writes
/// one after every iteration learns exactly what a run that writes none before the end learns.
#[test]
fn checkpoints_do_not_disturb_training() {
    let group = RobotGroup::Wheeled;
    let every = scratch("checkpoint-every");
    let mut often = setup(group, 3);
    often.settings.experts.ppo.checkpoint_every = 1;
    train_expert(often, &options(&every, false, None), &mut |_, _| {}).unwrap();
    let once = scratch("checkpoint-once");
    let mut rarely = setup(group, 3);
    rarely.settings.experts.ppo.checkpoint_every = 100;
    train_expert(rarely, &options(&once, false, None), &mut |_, _| {}).unwrap();
    let (a, b) = (
        read_metrics(&every.join("metrics.csv"), usize::MAX).unwrap(),
        read_metrics(&once.join("metrics.csv"), usize::MAX).unwrap(),
    );
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.get("mean_return").map(f64::to_bits), y.get("mean_return").map(f64::to_bits));
        assert_eq!(x.get("value_loss").map(f64::to_bits), y.get("value_loss").map(f64::to_bits));
    }
    let device = xnav_learn::device::device("flex").unwrap();
    let pa = ExpertPolicy::load(&every.join("policy"), &device).unwrap();
    let pb = ExpertPolicy::load(&once.join("policy"), &device).unwrap();
    let x = probe(pa.meta.observation_size);
    assert_eq!(pa.act(&x), pb.act(&x), "checkpointing changed the result");
    let _ = std::fs::remove_dir_all(&every);
    let _ = std::fs::remove_dir_all(&once);
}

/// The warm start clones the scripted controller: afterwards the actor's mean reproduces the
/// controller's actions on the states it collected (a loss far below the actions' variance),
/// the imitation weight decays as declared, and the run records what the warm start did.
#[test]
fn a_warm_start_clones_the_privileged_controller() {
    use xnav_core::config::experiment::WarmStart;
    let group = RobotGroup::Wheeled;
    let mut s = setup(group, 1);
    let ws = WarmStart {
        steps_per_env: 100,
        epochs: 60,
        learning_rate: 3e-3,
        batch_size: 64,
        imitation_coef: 2.0,
        imitation_iterations: 4,
    };
    assert_eq!(ws.imitation_coef_at(0), 2.0);
    assert_eq!(ws.imitation_coef_at(2), 1.0);
    assert_eq!(ws.imitation_coef_at(9), 0.0);
    s.settings.experts.ppo.warm_start = Some(ws);
    let mut trainer = xnav_learn::ppo::train::Trainer::new(s.clone());
    let report = trainer.warm_start(&ws, 0.99);
    assert_eq!(report.samples, 100 * s.ppo().num_envs);
    assert!(report.actor_mse < 0.02, "actor MSE {} after cloning", report.actor_mse);
    let out = scratch("warm-start");
    let Outcome::Finished(summary) = train_expert(s, &options(&out, false, None), &mut |_, _| {}).unwrap() else {
        panic!("paused")
    };
    assert!(summary.warm_start.is_some() && out.join("warm_start.json").is_file());
    assert_eq!(summary.env_steps as usize, 100 * 4 + 16 * 4, "the warm start's samples are counted");
    let rows = read_metrics(&out.join("metrics.csv"), usize::MAX).unwrap();
    assert_eq!(rows[0].get("imitation_coef"), Some(2.0));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn resume_without_a_checkpoint_is_a_clear_error() {
    let out = scratch("none");
    let e = train_expert(setup(RobotGroup::Wheeled, 1), &options(&out, true, None), &mut |_, _| {}).err().unwrap();
    assert!(matches!(&e, LearnError::Checkpoint(m) if m.contains("no checkpoint")), "{e:?}");
}
