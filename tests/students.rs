//! Stage 2 on the smoke profile: collection replays the screened episodes exactly and records
//! the unified space, the dataset round-trips through Parquet, Nav-ACT trains with finite losses
//! and resumes exactly, and the student is scored against its expert on the same environments.

use std::path::{Path, PathBuf};
use xnav_learn::error::LearnError;

use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::method::{ChunkInference, ChunkLoss, InferenceStrategy};
use xnav_core::config::robot::{RobotGroup, RobotKind};
use xnav_core::config::{Catalog, OverrideRequest, Project, ResolvedExperiment, resolve_experiment};
use xnav_core::task::demos::DemoSet;
use xnav_core::task::env::terms::unified_layout;
use xnav_core::task::layout::action_mask;
use xnav_data::demos::{DatasetMeta, FORMAT};
use xnav_learn::ppo::checkpoint::{ExpertPolicy, PolicyMeta};
use xnav_learn::ppo::locomotion::untrained_locomotion;
use xnav_learn::ppo::model::ActorCritic;
use xnav_learn::ppo::normalizer::Normalizer;
use xnav_learn::ppo::train::ExpertSetup;
use xnav_learn::student::collect::collect;
use xnav_learn::student::navact::{NavAct, NavActShape};
use xnav_learn::student::policy::{NavActPolicy, NetworkSpec, Policy, load_policy};
use xnav_learn::student::train::{StudentOutcome, StudentRun, read_student_metrics, train_student};

fn resolved(set: &[&str]) -> ResolvedExperiment {
    let project = Project::at(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."));
    let path = project.folder(Catalog::Experiments).join("table3.ron");
    let request = OverrideRequest {
        profile: Some("smoke".into()),
        set: set.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    resolve_experiment(&project, &path, &request).unwrap()
}

fn setup(r: &ResolvedExperiment, group: RobotGroup) -> ExpertSetup {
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
    // The pipeline's quadruped experts walk on their group's locomotion policy: an untrained one
    // carries the plumbing, as the untrained expert below does.
    if walks {
        setup.locomotion = Some(std::sync::Arc::new(untrained_locomotion(&setup).unwrap()));
    }
    setup
}

/// An untrained expert: collection and evaluation do not care how good it is.
fn expert(s: &ExpertSetup) -> ExpertPolicy {
    let (obs, act) = (s.observation_size(), s.action_size());
    let meta = PolicyMeta {
        group: s.group,
        observation_size: obs,
        action_size: act,
        actor_hidden: vec![16],
        critic_hidden: vec![16],
        residual_to_controller: false,
        on_learned_locomotion: s.locomotion.is_some(),
    };
    let model = xnav_learn::device::seeded(&s.device, 11, || ActorCritic::new(obs, act, &[16], &[16], 1.0, &s.device));
    ExpertPolicy::new(meta, Normalizer::new(obs, false), &model, &s.device)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xnav-students-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn demos(r: &ResolvedExperiment) -> DemoSet {
    let mut episodes = Vec::new();
    for group in [RobotGroup::Wheeled, RobotGroup::SmallQuad] {
        let s = setup(r, group);
        let c = collect(&s, &expert(&s), &r.settings.demonstrations, episodes.len() as u64, &mut |_| {}).unwrap();
        episodes.extend(c.episodes);
    }
    DemoSet { observation: unified_layout(&r.settings.unified), episodes }
}

#[test]
fn collection_records_the_unified_space_of_replayed_episodes() {
    let r = resolved(&[]);
    for group in [RobotGroup::Wheeled, RobotGroup::SmallQuad] {
        let s = setup(&r, group);
        let d = r.settings.demonstrations;
        // Every replay is checked against its screening run inside `collect`: an Err here means
        // the simulation did not repeat itself.
        let c = collect(&s, &expert(&s), &d, 100, &mut |_| {}).unwrap();
        assert_eq!(c.episodes.len(), d.per_expert, "the smoke profile keeps failures too");
        assert!(c.episodes_run >= d.per_expert);
        let layout = unified_layout(&r.settings.unified);
        let mask = action_mask(group.kind());
        for (k, e) in c.episodes.iter().enumerate() {
            assert_eq!(e.episode_id, 100 + k as u64);
            assert_eq!(e.expert_id, group.snake_name());
            assert!(e.steps() > 0);
            assert_eq!(e.observations.len(), e.steps() * layout.size());
            assert!(e.observations.iter().all(|x| x.is_finite()));
            // Dimensions the robot does not use are exactly zero; the laser is a range in metres.
            for row in e.actions.chunks(14) {
                assert!(row.iter().zip(&mask).all(|(a, used)| *used || *a == 0.0));
            }
            let laser = layout.slice("laser").unwrap();
            let row = &e.observations[laser.start..laser.start + laser.len];
            assert!(row.iter().all(|&x| (0.0..=8.0 + 1e-3).contains(&x)), "{row:?}");
        }
    }
}

/// Per step after the first: the newest action in the observation's history (what was
/// executed one step before) and the action recorded one step before.
fn executed_and_recorded(r: &ResolvedExperiment, e: &xnav_core::task::demos::DemoEpisode) -> Vec<(Vec<f32>, Vec<f32>)> {
    let layout = unified_layout(&r.settings.unified);
    let history = layout.slice("history").unwrap();
    let newest = history.start + history.len - history.len / r.settings.unified.history_steps;
    (1..e.steps())
        .map(|t| {
            (e.observations[t * layout.size() + newest..][..14].to_vec(), e.actions[(t - 1) * 14..t * 14].to_vec())
        })
        .collect()
}

#[test]
fn with_action_noise_the_expert_drives_noisily_and_the_noiseless_action_is_recorded() {
    let clean = resolved(&[]);
    let s = setup(&clean, RobotGroup::Wheeled);
    let c = collect(&s, &expert(&s), &clean.settings.demonstrations, 0, &mut |_| {}).unwrap();
    let pairs: Vec<_> = c.episodes.iter().flat_map(|e| executed_and_recorded(&clean, e)).collect();
    assert!(
        !pairs.is_empty() && pairs.iter().all(|(executed, recorded)| executed == recorded),
        "without noise the recorded action is the executed one"
    );

    let noisy = resolved(&["demonstrations.action_noise=0.3"]);
    let s = setup(&noisy, RobotGroup::Wheeled);
    // The replays of the noisy screening runs are checked inside `collect`.
    let c = collect(&s, &expert(&s), &noisy.settings.demonstrations, 0, &mut |_| {}).unwrap();
    let pairs: Vec<_> = c.episodes.iter().flat_map(|e| executed_and_recorded(&noisy, e)).collect();
    let differing = pairs.iter().filter(|(executed, recorded)| executed != recorded).count();
    assert!(
        differing * 10 >= pairs.len() * 9,
        "{differing} of {} steps executed something other than what was recorded",
        pairs.len()
    );
    let again = collect(&s, &expert(&s), &noisy.settings.demonstrations, 0, &mut |_| {}).unwrap();
    assert_eq!(again.episodes, c.episodes, "the noise is seeded");
}

#[test]
fn with_joint_noise_a_walking_quadruped_executes_noisy_targets_and_the_noiseless_ones_are_recorded() {
    let noisy = resolved(&["demonstrations.joint_noise=0.3"]);
    let s = setup(&noisy, RobotGroup::SmallQuad);
    // The replays of the noisy screening runs are checked inside `collect`.
    let c = collect(&s, &expert(&s), &noisy.settings.demonstrations, 0, &mut |_| {}).unwrap();
    let pairs: Vec<_> = c.episodes.iter().flat_map(|e| executed_and_recorded(&noisy, e)).collect();
    let differing = pairs.iter().filter(|(executed, recorded)| executed != recorded).count();
    assert!(
        !pairs.is_empty() && differing * 10 >= pairs.len() * 9,
        "{differing} of {} steps executed something other than what was recorded",
        pairs.len()
    );
    let again = collect(&s, &expert(&s), &noisy.settings.demonstrations, 0, &mut |_| {}).unwrap();
    assert_eq!(again.episodes, c.episodes, "the noise is seeded");
    // Wheeled robots have no joints to perturb.
    let s = setup(&noisy, RobotGroup::Wheeled);
    let c = collect(&s, &expert(&s), &noisy.settings.demonstrations, 0, &mut |_| {}).unwrap();
    assert!(c.episodes.iter().flat_map(|e| executed_and_recorded(&noisy, e)).all(|(x, r)| x == r));
}

#[test]
fn an_expert_that_never_succeeds_yields_no_demonstrations_and_stops_at_the_cap() {
    let r = resolved(&["demonstrations.successful_only=true", "demonstrations.max_episodes_per_expert=3"]);
    let s = setup(&r, RobotGroup::Wheeled);
    let c = collect(&s, &expert(&s), &r.settings.demonstrations, 0, &mut |_| {}).unwrap();
    assert_eq!(c.episodes_run, 3);
    assert_eq!(c.episodes.len(), c.successes.min(2));
    assert!(c.episodes.iter().all(|e| e.success));
}

#[test]
fn a_collected_dataset_round_trips_through_parquet() {
    let r = resolved(&[]);
    let set = demos(&r);
    let path = scratch("dataset").join("demonstrations.parquet");
    let meta = DatasetMeta {
        format: FORMAT.into(),
        observation_slices: DatasetMeta::slices_of(&set.observation),
        action_size: 14,
        episodes: set.episodes.len(),
        steps: set.steps(),
        experts: Vec::new(),
        command: "test".into(),
        resolved_config: String::new(),
    };
    xnav_data::demos::write(&path, &set, &meta).unwrap();
    let (back, _) = xnav_data::demos::read(&path, &set.observation).unwrap();
    assert_eq!(back.episodes.len(), set.episodes.len());
    for (a, b) in set.episodes.iter().zip(&back.episodes) {
        assert_eq!(a.observations, b.observations);
        assert_eq!(a.actions, b.actions);
        assert_eq!((a.group, a.embodiment_id, a.level), (b.group, b.embodiment_id, b.level));
    }
    let info = xnav_data::demos::info(&path).unwrap();
    assert_eq!(info.rows, set.steps());
    assert_eq!(
        info.slices.iter().map(|s| s.name.as_str()).collect::<Vec<_>>(),
        ["goal", "proprioception", "history", "laser", "action (masked)"],
        "the paper's unified observation (eq. 10)"
    );
    let _ = std::fs::remove_dir_all(path.parent().unwrap());
}

fn student_run(
    r: &ResolvedExperiment,
    out: &Path,
    epochs: usize,
    resume: bool,
    stop_after: Option<usize>,
) -> StudentRun {
    let layout = unified_layout(&r.settings.unified);
    let mut training = r.settings.distillation.training;
    training.epochs = epochs;
    StudentRun {
        method: "xnav".into(),
        network: NetworkSpec::NavAct,
        shape: NavActShape::new(&layout, &r.settings.distillation, 4, 6),
        inference: ChunkInference {
            wheeled: InferenceStrategy::TemporalEnsemble,
            quadruped: InferenceStrategy::FirstAction,
            temporal_ensemble_k: 1e-4,
            executed_steps: 6,
        },
        loss: ChunkLoss::Mse,
        training,
        seed: 5,
        out_dir: out.to_path_buf(),
        resume,
        resolved_ron: "test".into(),
        stop_after,
        device: xnav_learn::device::device("flex").unwrap(),
        teacher: None,
        warm_start: None,
    }
}

/// Actions of a policy on a fixed sequence of observations of both kinds.
fn probe_actions(policy: &mut NavActPolicy, set: &DemoSet) -> Vec<Vec<f32>> {
    let d = set.observation_size();
    let kinds: Vec<RobotKind> = set.episodes.iter().map(|e| e.kind()).collect();
    policy.start(&kinds);
    let mut out = Vec::new();
    for t in 0..8 {
        let obs: Vec<Vec<f32>> = set
            .episodes
            .iter()
            .map(|e| e.observations[(t % e.steps()) * d..(t % e.steps() + 1) * d].to_vec())
            .collect();
        out.extend(policy.act(&obs));
    }
    out
}

#[test]
fn navact_trains_and_a_resumed_run_matches_an_uninterrupted_one() {
    let r = resolved(&["distillation.training.validation_fraction=0.25"]);
    let set = demos(&r);
    let layout = set.observation.clone();
    let (whole, split) = (scratch("whole"), scratch("split"));
    let StudentOutcome::Finished { policy_dir: a, metrics, .. } =
        train_student::<NavAct>(&set, &student_run(&r, &whole, 3, false, None), &mut |_| {}).unwrap()
    else {
        panic!("paused")
    };
    assert_eq!(metrics.len(), 3);
    assert!(
        metrics.iter().all(|m| m.train_loss.is_finite()
            && m.validation_loss.is_finite()
            && m.validation_next_action_mse.is_finite()),
        "{metrics:?}"
    );
    assert!(whole.join("curves.png").is_file());
    let StudentOutcome::Paused { epoch } =
        train_student::<NavAct>(&set, &student_run(&r, &split, 3, false, Some(1)), &mut |_| {}).unwrap()
    else {
        panic!("finished")
    };
    assert_eq!(epoch, 1);
    let StudentOutcome::Finished { policy_dir: b, .. } =
        train_student::<NavAct>(&set, &student_run(&r, &split, 3, true, None), &mut |_| {}).unwrap()
    else {
        panic!("paused")
    };
    let device = xnav_learn::device::device("flex").unwrap();
    let mut pa = NavActPolicy::load("xnav", &a, &layout, None, &device).unwrap();
    let mut pb = NavActPolicy::load("xnav", &b, &layout, None, &device).unwrap();
    assert_eq!(probe_actions(&mut pa, &set), probe_actions(&mut pb, &set));
    let losses = |m: &[xnav_learn::student::train::EpochMetrics]| {
        m.iter().map(|m| (m.epoch, m.train_loss, m.validation_loss)).collect::<Vec<_>>()
    };
    assert_eq!(losses(&metrics), losses(&read_student_metrics(&split.join("metrics.csv"))));
    for dir in [whole, split] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// The next-action error compares methods on one footing: for a one-action student it is the
/// training loss itself, and a chunking student is judged on its first action only.
#[test]
fn the_next_action_error_is_the_error_of_the_first_predicted_action() {
    use xnav_learn::student::data::{ChunkSamples, Normalization};
    use xnav_learn::student::nets::BcNet;
    use xnav_learn::student::policy::fresh;
    use xnav_learn::student::train::{evaluate_loss, next_action_mse};
    let r = resolved(&[]);
    let set = demos(&r);
    let device = xnav_learn::device::device("flex").unwrap();
    let all: Vec<usize> = (0..set.episodes.len()).collect();
    let norm = Normalization::fit(&set, &all);
    let one = NavActShape::new(&set.observation, &r.settings.distillation, 1, 1);
    let bc: BcNet = fresh(&NetworkSpec::Bc { hidden: vec![16] }, &one, &device, 3).unwrap();
    let samples = ChunkSamples::new(&set, &all, &norm, 1, 1);
    let (next, loss) =
        (next_action_mse(&bc, &samples, 7, &device), evaluate_loss(&bc, &samples, ChunkLoss::Mse, 7, &device));
    assert!(next > 0.0 && (next - loss).abs() < 1e-5 * loss, "{next} vs {loss}");
    // A chunk of six is judged on its first action: windows whose targets hold only that action
    // give the same error as windows holding all six.
    let six = NavActShape::new(&set.observation, &r.settings.distillation, 4, 6);
    let navact: NavAct = fresh(&NetworkSpec::NavAct, &six, &device, 3).unwrap();
    let chunks = ChunkSamples::new(&set, &all, &norm, 4, 6);
    let firsts = ChunkSamples::new(&set, &all, &norm, 4, 1);
    let (next, first) = (next_action_mse(&navact, &chunks, 5, &device), next_action_mse(&navact, &firsts, 5, &device));
    assert!(next > 0.0 && (next - first).abs() < 1e-9 * next, "{next} vs {first}");
    assert!(
        (next - evaluate_loss(&navact, &chunks, ChunkLoss::Mse, 5, &device)).abs() > 1e-6,
        "the chunk's loss is not the first action's"
    );
}

/// CP distils a trained DP: the run loads the teacher from its policy folder, and a paused and
/// resumed run (its EMA target is in the checkpoint, its teacher loaded again) ends where an
/// uninterrupted one does.
#[test]
fn a_consistency_policy_distils_its_teacher_and_resumes_exactly() {
    use xnav_core::config::method::{CtmConfig, EdmSchedule, EdmSolver};
    use xnav_learn::student::consistency::{ConsistencySettings, CpNet};
    use xnav_learn::student::diffusion::{DiffusionSettings, DpNet};
    let r = resolved(&[]);
    let set = demos(&r);
    let layout = set.observation.clone();
    let diffusion = DiffusionSettings {
        edm: EdmSchedule { sigma_min: 0.002, sigma_max: 80.0, sigma_data: 1.0, rho: 7.0 },
        train_noise_levels: 80,
        inference_steps: 2,
        solver: EdmSolver::Heun,
    };
    let (teacher_out, whole, split) = (scratch("dp-teacher"), scratch("cp-whole"), scratch("cp-split"));
    let teacher_run = StudentRun {
        method: "dp".into(),
        network: NetworkSpec::Diffusion(diffusion.clone()),
        ..student_run(&r, &teacher_out, 1, false, None)
    };
    let StudentOutcome::Finished { policy_dir: teacher, .. } =
        train_student::<DpNet>(&set, &teacher_run, &mut |_| {}).unwrap()
    else {
        panic!("paused")
    };
    let consistency = ConsistencySettings {
        teacher: diffusion,
        ctm: CtmConfig { discretization_steps: 6, dsm_weight: 1.0, ctm_weight: 1.0, ema_decay: 0.9 },
        inference_steps: 1,
    };
    let cp = |out: &Path, resume: bool, stop_after: Option<usize>| StudentRun {
        method: "cp".into(),
        network: NetworkSpec::Consistency(consistency.clone()),
        teacher: Some(teacher.clone()),
        ..student_run(&r, out, 2, resume, stop_after)
    };
    let no_teacher = StudentRun { teacher: None, ..cp(&whole, false, None) };
    let error = train_student::<CpNet>(&set, &no_teacher, &mut |_| {}).unwrap_err();
    assert!(matches!(&error, LearnError::Invalid(m) if m.contains("teacher")), "{error:?}");
    let StudentOutcome::Finished { policy_dir: a, metrics, .. } =
        train_student::<CpNet>(&set, &cp(&whole, false, None), &mut |_| {}).unwrap()
    else {
        panic!("paused")
    };
    assert!(metrics.iter().all(|m| m.train_loss.is_finite()), "{metrics:?}");
    let StudentOutcome::Paused { .. } = train_student::<CpNet>(&set, &cp(&split, false, Some(1)), &mut |_| {}).unwrap()
    else {
        panic!("finished")
    };
    let StudentOutcome::Finished { policy_dir: b, .. } =
        train_student::<CpNet>(&set, &cp(&split, true, None), &mut |_| {}).unwrap()
    else {
        panic!("paused")
    };
    let device = xnav_learn::device::device("flex").unwrap();
    let (mut pa, mut pb) = (
        load_policy("cp", &a, &layout, None, &device).unwrap(),
        load_policy("cp", &b, &layout, None, &device).unwrap(),
    );
    let kinds: Vec<RobotKind> = set.episodes.iter().map(|e| e.kind()).collect();
    let d = set.observation_size();
    let observations: Vec<Vec<f32>> = set.episodes.iter().map(|e| e.observations[..d].to_vec()).collect();
    pa.start(&kinds);
    pb.start(&kinds);
    assert_eq!(pa.act(&observations), pb.act(&observations));
    // One network evaluation per chunk, a chunk per robot at the first step.
    assert_eq!(pa.network_evaluations(), kinds.len());
    let losses =
        |m: &[xnav_learn::student::train::EpochMetrics]| m.iter().map(|m| (m.epoch, m.train_loss)).collect::<Vec<_>>();
    assert_eq!(losses(&metrics), losses(&read_student_metrics(&split.join("metrics.csv"))));
    for dir in [teacher_out, whole, split] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// DAgger's mixture (`distillation.on_policy_by_method`): with β = 1 the expert drives and what
/// it did is recorded, as in a collection without noise; with β = 0 the student drives and the
/// expert's action at each state is still what is recorded; a round's training starts from the
/// student's own weights and normalisation.
#[test]
fn on_policy_episodes_execute_the_mixture_and_record_the_expert() {
    use xnav_core::config::experiment::{EpisodeSelection, OnPolicy};
    use xnav_learn::student::on_policy::collect_on_policy;
    let r = resolved(&[]);
    let set = demos(&r);
    let out = scratch("on-policy");
    let StudentOutcome::Finished { policy_dir, .. } =
        train_student::<NavAct>(&set, &student_run(&r, &out.join("base"), 1, false, None), &mut |_| {}).unwrap()
    else {
        panic!()
    };
    let s = setup(&r, RobotGroup::Wheeled);
    let device = xnav_learn::device::device("flex").unwrap();
    let level = r.settings.demonstrations.level;
    let run_in = |s: &ExpertSetup, share: f64, seed: u64, min_steps_per_expert: Option<usize>, selection| {
        let mut student = NavActPolicy::load("xnav", &policy_dir, &set.observation, None, &device).unwrap();
        let settings = OnPolicy {
            rounds: 1,
            episodes_per_expert: 3,
            expert_share: share,
            epochs: 1,
            min_steps_per_expert,
            selection,
        };
        collect_on_policy(s, &expert(s), &mut student, &settings, level, seed, 40, &mut |_| {})
    };
    let run_with = |share: f64, seed: u64, min_steps: Option<usize>| {
        run_in(&s, share, seed, min_steps, EpisodeSelection::FirstToFinish)
    };
    let run = |share: f64, seed: u64| run_with(share, seed, None);
    let expert_driven = run(1.0, 3);
    assert_eq!(expert_driven.episodes.len(), 3);
    assert_eq!(expert_driven.episodes.iter().map(|e| e.episode_id).collect::<Vec<_>>(), [40, 41, 42]);
    let pairs: Vec<_> = expert_driven.episodes.iter().flat_map(|e| executed_and_recorded(&r, e)).collect();
    assert!(!pairs.is_empty() && pairs.iter().all(|(executed, recorded)| executed == recorded));

    let student_driven = run(0.0, 3);
    let pairs: Vec<_> = student_driven.episodes.iter().flat_map(|e| executed_and_recorded(&r, e)).collect();
    let differing = pairs.iter().filter(|(executed, recorded)| executed != recorded).count();
    assert!(
        differing * 10 >= pairs.len() * 9,
        "with β = 0 only {differing} of {} steps executed something other than the expert's label",
        pairs.len()
    );
    assert_eq!(run(0.0, 3).episodes, student_driven.episodes, "the mixture and the student are seeded");

    // A step budget goes on past the episode count, and stops at the episode that meets it.
    let steps = |episodes: &[xnav_core::task::demos::DemoEpisode]| episodes.iter().map(|e| e.steps()).sum::<usize>();
    let budget = steps(&student_driven.episodes) + 1;
    let budgeted = run_with(0.0, 3, Some(budget)).episodes;
    assert!(budgeted.len() > 3, "a budget above three episodes' steps must record a fourth");
    assert_eq!(budgeted[..3], student_driven.episodes[..], "the budget only decides when to stop");
    assert!(steps(&budgeted) >= budget && steps(&budgeted[..budgeted.len() - 1]) < budget);

    // Every started episode: on the quadrupeds, whose episodes end when they fall (here at a
    // lean of 4°, so that episodes end at scattered times), each of the three environments
    // records its first episode, however long it runs, where the first three to finish are not
    // one from each. A step budget adds whole waves, one per environment.
    let quads = setup(&resolved(&[r#"experts.terminations=[{"Tilt": {"max_degrees": 4.0}}]"#]), RobotGroup::SmallQuad);
    let collection_level = xnav_learn::student::collect::collection_level(level, quads.grid.levels);
    let first_embodiments: Vec<u64> = quads
        .make_envs(3, 5)
        .iter_mut()
        .map(|e| {
            e.fix_level(Some(collection_level));
            e.embodiment_id()
        })
        .collect();
    let every_started = run_in(&quads, 0.0, 5, None, EpisodeSelection::EveryStarted).episodes;
    let mut recorded: Vec<u64> = every_started.iter().map(|e| e.embodiment_id).collect();
    recorded.sort_unstable();
    let mut expected = first_embodiments.clone();
    expected.sort_unstable();
    assert_eq!(recorded, expected, "one episode from each environment, its first");
    let first_to_finish = run_in(&quads, 0.0, 5, None, EpisodeSelection::FirstToFinish).episodes;
    let mut finished_first: Vec<u64> = first_to_finish.iter().map(|e| e.embodiment_id).collect();
    finished_first.sort_unstable();
    assert_ne!(
        finished_first,
        expected,
        "the first three to finish include an environment's second episode (steps {:?}, every started {:?})",
        first_to_finish.iter().map(|e| e.steps()).collect::<Vec<_>>(),
        every_started.iter().map(|e| e.steps()).collect::<Vec<_>>()
    );
    assert!(steps(&first_to_finish) < steps(&every_started), "and they are the shorter ones");
    let budget = steps(&every_started) + 1;
    let waves = run_in(&quads, 0.0, 5, Some(budget), EpisodeSelection::EveryStarted).episodes;
    assert!(waves.len() >= 6 && waves.len() % 3 == 0, "{} episodes: whole waves of three", waves.len());
    assert!(steps(&waves) >= budget);

    // A round continues the student: its normalisation is kept, not refitted to the new data.
    let mut more = set.clone();
    more.episodes.extend(student_driven.episodes);
    let round =
        StudentRun { warm_start: Some(policy_dir.clone()), ..student_run(&r, &out.join("round"), 1, false, None) };
    let StudentOutcome::Finished { policy_dir: continued, .. } =
        train_student::<NavAct>(&more, &round, &mut |_| {}).unwrap()
    else {
        panic!()
    };
    let file = |dir: &Path| xnav_learn::student::policy::read_student_file(dir, None).unwrap().normalization;
    assert_eq!(file(&continued), file(&policy_dir));
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn a_student_is_scored_on_the_environments_its_expert_is_scored_on() {
    let r = resolved(&[]);
    let set = demos(&r);
    let out = scratch("score");
    let StudentOutcome::Finished { policy_dir, .. } =
        train_student::<NavAct>(&set, &student_run(&r, &out, 1, false, None), &mut |_| {}).unwrap()
    else {
        panic!()
    };
    let s = setup(&r, RobotGroup::Wheeled);
    let device = xnav_learn::device::device("flex").unwrap();
    let mut policy = NavActPolicy::load("xnav", &policy_dir, &set.observation, None, &device).unwrap();
    let (score, evals) = xnav_learn::student::evaluate::evaluate_student(&s, &mut policy, 1, 3, 9, |_, _| {});
    assert_eq!((score.episodes, score.level), (3, 1));
    // The temporal ensemble evaluates the network at every step.
    assert_eq!(evals, 1.0);
    let teacher = xnav_learn::student::evaluate::evaluate_expert(&s, &expert(&s), 1, 3, 9);
    assert_eq!(teacher.episodes, 3);
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn a_checkpoint_of_another_model_or_shape_is_rejected() {
    let r = resolved(&[]);
    let set = demos(&r);
    let out = scratch("reject");
    let StudentOutcome::Finished { policy_dir, .. } =
        train_student::<NavAct>(&set, &student_run(&r, &out, 1, false, None), &mut |_| {}).unwrap()
    else {
        panic!()
    };
    let device = xnav_learn::device::device("flex").unwrap();
    let mut other = student_run(&r, &out, 1, false, None).shape;
    other.laser_width *= 2;
    let e = NavActPolicy::load("xnav", &policy_dir, &set.observation, Some(&other), &device).err().unwrap();
    assert!(
        matches!(&e, LearnError::File { path, message }
            if path.ends_with("policy.json") && message.contains("laser_width: 16 in the checkpoint, 32 here")),
        "{e:?}"
    );
    // An expert's policy folder is not a student.
    let s = setup(&r, RobotGroup::Wheeled);
    let expert_dir = out.join("expert");
    expert(&s).save(&expert_dir).unwrap();
    let e = NavActPolicy::load("xnav", &expert_dir, &set.observation, None, &device).err().unwrap();
    assert!(
        matches!(&e, LearnError::File { path, message } if path.ends_with("policy.json") && message.contains("not a \
            student policy")),
        "{e:?}"
    );
    // Resuming with another network shape names the difference instead of loading garbage.
    let mut run = student_run(&r, &out, 2, true, None);
    run.shape = other;
    let e = train_student::<NavAct>(&set, &run, &mut |_| {}).err().unwrap();
    assert!(matches!(&e, LearnError::File { message, .. } if message.contains("laser_width")), "{e:?}");
    let _ = std::fs::remove_dir_all(out);
}

/// A clone holds a policy's `checkpoints/latest.json` but not the (ignored) checkpoint it names:
/// a fresh training there starts over instead of failing on the pointer; a resumed one still
/// says that nothing intact is there.
#[test]
fn a_fresh_training_ignores_a_checkpoint_pointer_without_its_checkpoint() {
    let r = resolved(&[]);
    let set = demos(&r);
    let out = scratch("dangling-pointer");
    let root = out.join("checkpoints");
    std::fs::create_dir_all(&root).unwrap();
    std::fs::write(root.join("latest.json"), r#"{"folder":"epoch_000020"}"#).unwrap();
    let resumed = train_student::<NavAct>(&set, &student_run(&r, &out, 1, true, None), &mut |_| {});
    assert!(resumed.is_err(), "resuming from a pointer to nothing must fail");
    let fresh = train_student::<NavAct>(&set, &student_run(&r, &out, 1, false, None), &mut |_| {}).unwrap();
    assert!(matches!(fresh, StudentOutcome::Finished { .. }));
    let latest = std::fs::read_to_string(root.join("latest.json")).unwrap();
    assert!(latest.contains("epoch_000001"), "the pointer names the new checkpoint: {latest}");
    let _ = std::fs::remove_dir_all(out);
}
