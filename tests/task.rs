//! The navigation task: scripted episodes succeed where they should, observations have their
//! layout's size, and results do not depend on the thread count.

use std::path::Path;

use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::robot::{RobotGroup, RobotKind};
use xnav_core::config::{Catalog, OverrideRequest, Project, ResolvedExperiment, resolve_experiment};
use xnav_core::task::env::terms::expert_layout;
use xnav_core::task::env::{Ending, NavEnv, VecEnv};
use xnav_core::task::layout::action_size;

fn resolved() -> ResolvedExperiment {
    let project = Project::at(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."));
    let path = project.folder(Catalog::Experiments).join("table3.ron");
    resolve_experiment(&project, &path, &OverrideRequest::default()).unwrap()
}

/// The pipeline with its quadruped experts on the scripted trot, as before learned locomotion
/// (docs/training.md, "The quadrupeds' gait prior"): the foot-space trot under their actions,
/// the paper's 8 s episodes and shared observations, and the students with the gait clock and
/// their actions on the prior.
fn resolved_on_trot() -> ResolvedExperiment {
    use xnav_core::config::experiment::ActionPrior;
    let mut r = resolved();
    for g in r.settings.experts.groups.iter_mut().filter(|g| g.group.kind() == RobotKind::Quadruped) {
        g.action_prior = Some(ActionPrior::FootTrot { frequency: 2.5, stride: 0.15, clearance: 0.06, lead: -0.1 });
        g.learned_locomotion = None;
        g.path_tracker = None;
        g.trial_pairs = None;
        g.observations = None;
        g.episode_length = None;
    }
    r.settings.unified.gait_clock = true;
    r.settings.unified.actions_on_gait_prior = true;
    r
}

fn envs(r: &ResolvedExperiment, group: RobotGroup, count: usize) -> Vec<NavEnv> {
    let spec = r.settings.experts.groups.iter().find(|g| g.group == group).unwrap();
    let EnvironmentFile::TrainingGrid(grid) = &r.environments[&r.settings.experts.grid] else { panic!() };
    (0..count)
        .map(|i| NavEnv::new(&r.settings, grid, group, &spec.template, &r.robots[&spec.template], i, r.settings.seed))
        .collect()
}

#[test]
fn a_goal_seeking_wheeled_robot_reaches_level_0_goals_most_of_the_time() {
    let r = resolved();
    let mut list = envs(&r, RobotGroup::Wheeled, 4);
    for e in &mut list {
        e.set_level(0);
    }
    let mut vec = VecEnv::new(list, 2);
    let mut done = Vec::new();
    while done.len() < 16 {
        let actions: Vec<Vec<f64>> = vec.envs.iter_mut().map(|e| e.goal_seeking_action()).collect();
        let (_, finished) = vec.step(&actions);
        for report in finished {
            vec.envs[report.env].set_level(0);
            done.push(report);
        }
    }
    let successes = done.iter().filter(|e| e.success).count();
    assert!(successes * 10 >= done.len() * 8, "{successes} of {} episodes succeeded", done.len());
    assert!(done.iter().all(|e| e.ending == Ending::Timeout));
    // Success is measured right: a successful episode ends within σ_hard of the goal.
    for e in &done {
        assert_eq!(e.success, e.final_goal_distance < r.settings.experts.rewards.goal_radius);
    }
}

#[test]
fn standing_still_never_succeeds_and_quadrupeds_holding_their_stance_do_not_fall() {
    let r = resolved();
    // Without the gait prior a zero action holds the standing pose (with it, zero walks).
    let mut list = envs(&r, RobotGroup::SmallQuad, 2);
    for e in &mut list {
        e.use_gait_prior(false);
    }
    let mut vec = VecEnv::new(list, 2);
    let mut done = Vec::new();
    while done.len() < 2 {
        let (_, finished) = vec.step(&[vec![0.0; 12], vec![0.0; 12]]);
        done.extend(finished);
    }
    for e in &done {
        assert_eq!(e.ending, Ending::Timeout, "{e:?}");
        assert!(!e.success);
        let seconds = r.settings.experts.episode_length_of(RobotGroup::SmallQuad);
        assert_eq!(e.steps as f64, (seconds / r.settings.simulation.control_dt()).round(), "{seconds} s of steps");
    }
}

#[test]
fn expert_observations_have_their_layouts_size() {
    let r = resolved();
    for group in [RobotGroup::Wheeled, RobotGroup::SmallQuad, RobotGroup::LargeQuad] {
        let mut e = envs(&r, group, 1).remove(0);
        let layout = expert_layout(
            group.kind(),
            r.settings.experts.observations_of(group),
            &r.settings.experts.height_scan,
            e.gait_prior().is_some(),
        );
        let first = e.expert_observation();
        assert_eq!(first.len(), layout.size(), "{group:?}");
        let t = layout.slice("time_left").unwrap().start;
        assert_eq!(first[t], 1.0);
        e.step(&vec![0.0; action_size(group.kind())]);
        let next = e.expert_observation();
        assert!(next[t] < 1.0);
        // A scan measured down from the base (the shared list's); one measured up from the
        // ground reads the floor as 0.
        if let (RobotKind::Quadruped, Some(scan)) = (group.kind(), layout.slice("height_scan")) {
            assert!(
                next[scan.start..scan.start + scan.len].iter().any(|h| *h > 0.2),
                "the base stands above the ground"
            );
        }
    }
}

/// `experts.observations` is the one list: the layout's slices and the values written follow
/// it, and each remaining term holds what the full observation holds there.
#[test]
fn the_declared_observation_terms_give_both_the_layout_and_the_values() {
    use xnav_core::config::experiment::ObservationTerm;
    // Every group on the shared list (the shipped wheeled group declares its own).
    let shared = || {
        let mut r = resolved();
        for g in &mut r.settings.experts.groups {
            g.observations = None;
        }
        r
    };
    let full = shared();
    let mut short = shared();
    short.settings.experts.observations =
        vec![ObservationTerm::Goal, ObservationTerm::LastAction, ObservationTerm::TimeLeft, ObservationTerm::GaitPhase];
    for group in [RobotGroup::Wheeled, RobotGroup::SmallQuad] {
        let (mut a, mut b) = (envs(&full, group, 1).remove(0), envs(&short, group, 1).remove(0));
        let action = vec![0.1; action_size(group.kind())];
        for _ in 0..3 {
            a.step(&action);
            b.step(&action);
        }
        let prior = a.gait_prior().is_some();
        let long =
            expert_layout(group.kind(), &full.settings.experts.observations, &full.settings.experts.height_scan, prior);
        let cut = expert_layout(
            group.kind(),
            &short.settings.experts.observations,
            &short.settings.experts.height_scan,
            prior,
        );
        let names: Vec<&str> = cut.slices.iter().map(|s| s.name).collect();
        let expected: &[&str] = if prior {
            &["goal", "last_action", "time_left", "gait_phase"]
        } else {
            &["goal", "last_action", "time_left"]
        };
        assert_eq!(names, expected, "{group:?}");
        let (fa, sb) = (a.expert_observation(), b.expert_observation());
        assert_eq!(sb.len(), cut.size(), "{group:?}");
        assert!(sb.len() < fa.len());
        for s in &cut.slices {
            let f = long.slice(s.name).unwrap();
            assert_eq!(&sb[s.start..s.start + s.len], &fa[f.start..f.start + f.len], "{group:?} {}", s.name);
        }
    }
    let mut twice = resolved();
    twice.settings.experts.observations = vec![ObservationTerm::Goal, ObservationTerm::Goal];
    let issues = xnav_core::config::Validate::issues(&twice.settings.experts);
    assert!(
        issues.iter().any(|i| i.path.to_string() == "observations[1]" && i.message.contains("listed twice")),
        "{issues:?}"
    );
}

/// Each term's writer appends exactly the width its definition declares, for every term of every
/// group (those a robot lacks write nothing), and each unified term fills its slice.
#[test]
fn every_term_writes_its_declared_width_for_every_group() {
    use xnav_core::config::experiment::ObservationTerm;
    use xnav_core::task::env::terms::{expert_term_size, unified_layout, unified_terms};
    for gait_clock in [false, true] {
        let mut r = resolved();
        r.settings.unified.gait_clock = gait_clock;
        for spec in &mut r.settings.experts.groups {
            spec.observations = Some(ObservationTerm::ALL.to_vec());
        }
        for group in [RobotGroup::Wheeled, RobotGroup::SmallQuad, RobotGroup::LargeQuad] {
            for mut e in envs(&r, group, 2) {
                e.step(&vec![0.1; action_size(group.kind())]);
                for term in ObservationTerm::ALL {
                    let mut written = vec![7.0f32; 3];
                    e.write_expert_term(term, &mut written);
                    let width =
                        expert_term_size(term, group.kind(), &r.settings.experts.height_scan, e.gait_prior().is_some())
                            .unwrap_or(0);
                    assert_eq!(written.len() - 3, width, "{group:?} {term:?}");
                    assert_eq!(written[..3], [7.0; 3], "{group:?} {term:?} appends");
                }
                let layout = unified_layout(&r.settings.unified);
                let terms = unified_terms(&r.settings.unified);
                assert_eq!(terms.len(), layout.slices.len());
                let whole = e.unified_observation();
                assert_eq!(whole.len(), layout.size());
                for (term, slice) in terms.into_iter().zip(&layout.slices) {
                    let mut part = vec![f32::NAN; slice.len];
                    e.write_unified_term(term, &mut part);
                    assert_eq!(part, whole[slice.start..slice.start + slice.len], "{group:?} {term:?} is its slice");
                }
            }
        }
    }
}

/// A group's own observation list replaces `experts.observations` for it alone: the wheeled
/// expert's drive limits are its robot's, its path points lie along the way to the goal, and
/// quadrupeds without a list of their own (on the trot) keep the shared one.
#[test]
fn a_group_s_own_observation_terms_hold_its_limits_and_the_path_ahead() {
    use xnav_core::config::experiment::ObservationTerm;
    use xnav_core::robot::model::Actuation;
    let mut r = resolved_on_trot();
    let own = vec![
        ObservationTerm::Goal,
        ObservationTerm::DriveLimits,
        ObservationTerm::PathAhead,
        ObservationTerm::HeightScan,
        ObservationTerm::HeightScanAboveGround,
    ];
    r.settings.experts.groups.iter_mut().find(|g| g.group == RobotGroup::Wheeled).unwrap().observations =
        Some(own.clone());
    let layout = expert_layout(RobotKind::Wheeled, &own, &r.settings.experts.height_scan, false);
    let points = r.settings.experts.height_scan.points();
    let points = points.0 * points.1;
    assert_eq!(
        layout.slices.iter().map(|s| (s.name, s.len)).collect::<Vec<_>>(),
        [
            ("goal", 2),
            ("drive_limits", 4),
            ("path_ahead", 4),
            ("height_scan", points),
            ("height_scan_above_ground", points)
        ]
    );
    for mut e in envs(&r, RobotGroup::Wheeled, 3) {
        e.step(&[0.2, 0.0]);
        let o = e.expert_observation();
        assert_eq!(o.len(), layout.size());
        let Actuation::Drive { limits, .. } = &e.model().actuation else { panic!("a wheeled robot") };
        assert_eq!(
            &o[2..6],
            &[limits.linear, limits.angular, limits.linear_acceleration, limits.angular_acceleration].map(|x| x as f32)
        );
        let goal = f64::from(o[0]).hypot(f64::from(o[1]));
        let (near, far) = ((f64::from(o[6]), f64::from(o[7])), (f64::from(o[8]), f64::from(o[9])));
        // A point lies no farther than the path to it, and the nearer one about 0.5 m away
        // (training goals lie farther than that).
        assert!(goal > 1.0, "goal {goal}");
        assert!((near.0.hypot(near.1) - 0.5).abs() < 0.1, "{near:?}");
        let far_distance = far.0.hypot(far.1);
        assert!(far_distance <= 1.55 && far_distance > 0.6, "{far:?}");
        // Measured up from the flat floor: the floor reads 0 whatever the base's height, and
        // every point is the base's height less the scan from the base.
        let (below, above) = (&o[10..10 + points], &o[10 + points..]);
        let base = e.base_position().z as f32;
        for (b, a) in below.iter().zip(above) {
            assert!((a - (base - b)).abs() < 1e-5, "{a} vs {base} − {b}");
        }
        let floor = above.iter().filter(|h| h.abs() < 1e-3).count();
        assert!(floor * 2 > points, "{floor} of {points} points on the floor");
        assert!(above.iter().all(|h| *h > -1e-3), "nothing lies below the floor");
    }
    let quad = envs(&r, RobotGroup::SmallQuad, 1).remove(0);
    let shared = expert_layout(
        RobotKind::Quadruped,
        &r.settings.experts.observations,
        &r.settings.experts.height_scan,
        quad.gait_prior().is_some(),
    );
    assert_eq!(quad.expert_observation().len(), shared.size());
    assert_eq!(
        expert_layout(RobotKind::Quadruped, &own, &r.settings.experts.height_scan, false).size(),
        2 + 4 + 2 * points,
        "quadrupeds have no drive limits"
    );
}

#[test]
fn a_height_scan_every_4_steps_is_the_live_scan_at_those_steps_and_held_between() {
    let live = resolved();
    let mut held = resolved();
    held.settings.experts.height_scan.every = 4;
    let group = RobotGroup::Wheeled;
    let layout = expert_layout(
        group.kind(),
        live.settings.experts.observations_of(group),
        &live.settings.experts.height_scan,
        false,
    );
    let scan = layout.slice("height_scan").or_else(|| layout.slice("height_scan_above_ground")).unwrap();
    let part = |o: &[f32]| o[scan.start..scan.start + scan.len].to_vec();
    let (mut a, mut b) = (envs(&live, group, 1).remove(0), envs(&held, group, 1).remove(0));
    let mut last_scan = Vec::new();
    let mut changed = 0;
    for step in 0..80 {
        let (oa, ob) = (a.expert_observation(), b.expert_observation());
        assert_eq!(oa.len(), ob.len());
        if step % 4 == 0 {
            assert_eq!(part(&oa), part(&ob), "step {step}: scanned now");
            changed += usize::from(part(&ob) != last_scan);
            last_scan = part(&ob);
        } else {
            assert_eq!(part(&ob), last_scan, "step {step}: held since the last scan");
        }
        // Everything else in the observation is live.
        assert_eq!(oa[..scan.start], ob[..scan.start]);
        let action = [0.3, 0.2];
        a.step(&action);
        b.step(&action);
    }
    assert!(changed >= 2, "the robot drives, so the scans differ");
}

#[test]
fn one_and_two_threads_give_identical_trajectories() {
    let r = resolved();
    let run = |threads: usize| {
        let mut vec = VecEnv::new(envs(&r, RobotGroup::SmallQuad, 3), threads);
        let mut rng = xnav_core::rng::Rng::new(5);
        let mut rewards = Vec::new();
        for _ in 0..60 {
            let actions: Vec<Vec<f64>> = (0..3).map(|_| (0..12).map(|_| rng.uniform(-1.0, 1.0)).collect()).collect();
            rewards.extend(vec.step(&actions).0);
        }
        let state: Vec<(f64, f64, f64)> = vec
            .envs
            .iter()
            .map(|e| {
                let p = e.base_position();
                (p.x, p.y, p.z)
            })
            .collect();
        (rewards, state)
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn task_rollout_prints_the_promised_json() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_xnav-bench"))
        .args([
            "task",
            "rollout",
            "table3",
            "--group",
            "wheeled",
            "--policy",
            "goal_seeking",
            "--episodes",
            "2",
            "--level",
            "0",
            "--json",
        ])
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["episodes"], 2);
    assert!(json["success_rate"].is_f64() && json["mean_return"].is_f64());
    for term in ["pos_soft", "pos_hard", "forward", "stand", "collide", "action_rate_l2"] {
        assert!(json["term_sums"][term].is_f64(), "{term} missing");
    }
}

#[test]
fn unified_observations_are_380_long_and_2_more_with_the_clock_padded_for_wheeled_robots_and_see_obstacles() {
    let mut r = resolved_on_trot();
    assert!(!resolved().settings.unified.gait_clock, "the pipeline's students see the paper's observation");
    assert!(r.settings.unified.gait_clock, "the trot's students see its clock");
    let layout = xnav_core::task::env::terms::unified_layout(&r.settings.unified);
    assert_eq!(layout.size(), 382);
    r.settings.unified.gait_clock = false;
    assert_eq!(
        xnav_core::task::env::terms::unified_layout(&r.settings.unified).size(),
        380,
        "eq. 10 without the clock"
    );
    r.settings.unified.gait_clock = true;
    assert!(r.settings.unified.actions_on_gait_prior, "the trot's students act on the gait prior");
    for (group, on_prior) in
        [(RobotGroup::Wheeled, true), (RobotGroup::SmallQuad, true), (RobotGroup::SmallQuad, false)]
    {
        r.settings.unified.actions_on_gait_prior = on_prior;
        let mut e = envs(&r, group, 1).remove(0);
        e.set_level(5);
        let action = vec![0.1; action_size(group.kind())];
        // The unified action of a step is read before it is taken (a gait prior depends on time).
        let unified = e.unified_action(&action);
        // The history holds the joint targets the step applied: with the actions on the gait
        // prior, the prior is added under the unified action, as it is under a student's.
        let mut applied = unified.clone();
        if group.kind() == RobotKind::Quadruped {
            let offset = action_size(RobotKind::Wheeled);
            for (k, x) in e.effective_action(&action).iter().enumerate() {
                applied[offset + k] = *x as f32;
            }
            assert_eq!(
                on_prior,
                applied != unified,
                "the prior is in the unified action exactly when the actions are not on it"
            );
        }
        e.step(&action);
        let obs = e.unified_observation();
        assert_eq!(obs.len(), layout.size(), "{group:?}");
        let prio = layout.slice("proprioception").unwrap();
        if group.kind() == RobotKind::Wheeled {
            assert!(obs[prio.start + 3..prio.start + prio.len].iter().all(|x| *x == 0.0), "padded with zeros");
            let a = &unified;
            let mask = xnav_core::task::layout::action_mask(RobotKind::Wheeled);
            assert!(a.iter().zip(&mask).all(|(x, m)| *m || *x == 0.0));
        }
        let hist = layout.slice("history").unwrap();
        let newest = &obs[hist.start + hist.len - 44..hist.start + hist.len];
        assert_eq!(&newest[..14], applied.as_slice(), "{group:?}, actions on the prior: {on_prior}");
        let laser = layout.slice("laser").unwrap();
        assert!(obs[laser.start..].iter().all(|r| (0.2..=8.0).contains(r)));
    }
}

/// With `unified.gait_clock` the student sees the phase its teacher's gait prior followed (the
/// expert observation's `gait_phase`), also when it drives the robot itself, and wheeled robots
/// see zeros there.
#[test]
fn the_gait_clock_in_the_unified_observation_is_the_experts_phase() {
    let mut r = resolved_on_trot();
    r.settings.unified.gait_clock = true;
    let layout = xnav_core::task::env::terms::unified_layout(&r.settings.unified);
    let clock = layout.slice("gait_clock").expect("a gait_clock slice").clone();
    let mut quad = envs(&r, RobotGroup::SmallQuad, 1).remove(0);
    let expert =
        expert_layout(RobotKind::Quadruped, &r.settings.experts.observations, &r.settings.experts.height_scan, true);
    let phase = expert.slice("gait_phase").unwrap().clone();
    let prior = r.settings.experts.action_prior(RobotGroup::SmallQuad).expect("the small quadrupeds have a gait prior");
    let dt = r.settings.simulation.control_dt();
    let mut seen = Vec::new();
    for step in 0..8 {
        let obs = quad.unified_observation();
        assert_eq!(obs.len(), layout.size());
        let got = &obs[clock.start..clock.start + 2];
        if quad.gait_prior().is_some() {
            let expert_obs = quad.expert_observation();
            assert_eq!(got, &expert_obs[phase.start..phase.start + 2], "step {step}");
        }
        let want = prior.phase_features(step as f64 * dt).map(|x| x as f32);
        assert_eq!(got, &want[..], "step {step}");
        seen.push(got[0]);
        if step == 3 {
            quad.use_gait_prior(false); // a student's trial: no prior under the actions
        }
        quad.step(&[0.0; 12]);
    }
    assert!(seen.windows(2).all(|w| w[0] != w[1]), "the clock runs: {seen:?}");
    let mut wheeled = envs(&r, RobotGroup::Wheeled, 1).remove(0);
    wheeled.step(&[0.1, 0.0]);
    let obs = wheeled.unified_observation();
    assert_eq!(&obs[clock.start..clock.start + 2], &[0.0, 0.0]);
}

/// A demonstration's unified action, replayed by a student in a trial, moves the robot as the
/// expert's command did: with `unified.actions_on_gait_prior` the action is the command itself
/// and the student's trial adds the gait prior under it; without, the action is the whole joint
/// target (the prior folded in) and the trial adds nothing.
#[test]
fn a_replayed_unified_action_moves_a_student_as_the_expert_moved_with_or_without_the_prior_under_it() {
    use xnav_core::task::env::TrialSetup;
    for on_prior in [false, true] {
        let mut r = resolved_on_trot();
        r.settings.unified.actions_on_gait_prior = on_prior;
        let spec = r.settings.experts.groups.iter().find(|g| g.group == RobotGroup::SmallQuad).unwrap();
        let EnvironmentFile::TrainingGrid(grid) = &r.environments[&r.settings.experts.grid] else { panic!() };
        let template = &r.robots[&spec.template];
        let source = envs(&r, RobotGroup::SmallQuad, 1).remove(0);
        let setup = TrialSetup {
            robot: "replay".into(),
            model: source.model().clone(),
            field: source.field().clone(),
            max_steps: 1000,
            success_radius: 0.1,
            mesh: None,
            walls: None,
            embodiment: Vec::new(),
        };
        let mut expert = NavEnv::for_trial(&r.settings, grid, RobotGroup::SmallQuad, template, setup.clone(), 0);
        expert.drive_as_expert(template, false, false);
        let mut student = NavEnv::for_trial(&r.settings, grid, RobotGroup::SmallQuad, template, setup, 0);
        assert_eq!(
            student.gait_prior().is_some(),
            on_prior,
            "a student's trial has the prior under its actions only when asked"
        );
        let mut prior_folded_in = false;
        let start = expert.base_position();
        for step in 0..50 {
            // Multiples of 1/8 are exact in f32, the dataset's type.
            let command: Vec<f64> = (0..12).map(|k| ((step + k) % 5) as f64 * 0.125 - 0.25).collect();
            let unified = expert.unified_action(&command);
            let joints = &unified[action_size(RobotKind::Wheeled)..];
            let same = joints.iter().zip(&command).all(|(u, c)| f64::from(*u) == *c);
            if on_prior {
                assert!(same, "step {step}: the unified action is the command");
            }
            prior_folded_in |= !same;
            expert.step(&command);
            student.step(&joints.iter().map(|x| f64::from(*x)).collect::<Vec<_>>());
        }
        assert_eq!(prior_folded_in, !on_prior, "without the option the prior is folded into the unified action");
        let gap = (expert.base_position() - student.base_position()).length();
        assert!(gap < 1e-2, "on_prior {on_prior}: the student ended {gap} m from the expert");
        let moved = (expert.base_position() - start).length();
        assert!(moved > 0.01, "the trot moved the base ({moved} m), so the comparison means something");
    }
}

/// The steerable trot: a positive (counter-clockwise) turn shortens the left legs' strides and
/// lengthens the right legs'; no stride leaves only the knee lift; and knees bend their own way,
/// so the rear legs of an "X" configuration lift their feet instead of pushing them down.
#[test]
fn the_trot_prior_steers_and_bends_each_knee_its_own_way() {
    use xnav_core::config::experiment::ActionPrior;
    let prior = ActionPrior::Trot { frequency: 2.0, thigh_amplitude: 0.3, calf_amplitude: 0.8 };
    let unitree = [-1.0; 4];
    let t = 0.01;
    let plain = prior.offsets(t, unitree);
    assert_eq!(prior.steered_offsets(t, unitree, 1.0, 0.0), plain);
    let left_turn = prior.steered_offsets(t, unitree, 1.0, 0.5);
    for (leg, left) in [(0, true), (1, false), (2, true), (3, false)] {
        let (steered, base) = (left_turn[3 * leg + 1].abs(), plain[3 * leg + 1].abs());
        if left {
            assert!(steered < base, "leg {leg}")
        } else {
            assert!(steered > base, "leg {leg}")
        }
        assert_eq!(left_turn[3 * leg + 2], plain[3 * leg + 2], "the knee lift does not steer");
    }
    let in_place = prior.steered_offsets(t, unitree, 0.0, 0.0);
    assert!((0..4).all(|leg| in_place[3 * leg + 1] == 0.0));
    // A quarter period in, FL and RR are in swing: their knees flex, Unitree's toward negative
    // angles, the X configuration's rear knees (positive standing calf) toward positive ones.
    let swing = 0.125;
    let x_knees = [-1.0, -1.0, 1.0, 1.0];
    assert!(prior.offsets(swing, unitree)[3 * 3 + 2] < 0.0);
    assert!(prior.offsets(swing, x_knees)[3 * 3 + 2] > 0.0);
    assert!(prior.offsets(swing, x_knees)[2] < 0.0);
}

/// The foot-space trot: diagonal pairs half a period apart; a swinging foot lifts and moves
/// forward, a foot in stance stays down and slides back; a positive turn shortens the left
/// feet's strides; no stride leaves only the lift; the lead moves the lift against the sweep.
#[test]
fn the_foot_space_trot_lifts_swinging_feet_and_steers_by_stride() {
    use xnav_core::config::experiment::ActionPrior;
    let prior = ActionPrior::FootTrot { frequency: 2.0, stride: 0.1, clearance: 0.05, lead: 0.0 };
    assert!(prior.foot_displacements(0.0, 1.0, 0.0).is_some());
    let quarter = 0.125; // FL and RR mid-swing, FR and RL mid-stance
    let feet = prior.foot_displacements(quarter, 1.0, 0.0).unwrap();
    for leg in [0, 3] {
        assert!((feet[leg].1 - 0.05).abs() < 1e-9, "leg {leg} lifts by the clearance");
    }
    for leg in [1, 2] {
        assert_eq!(feet[leg].1, 0.0, "leg {leg} is down in stance");
    }
    // Sweep: a swinging foot moves forward, a standing one back.
    let later = prior.foot_displacements(quarter + 0.01, 1.0, 0.0).unwrap();
    assert!(later[0].0 > feet[0].0 && later[1].0 < feet[1].0);
    let turning = prior.foot_displacements(0.03, 1.0, 0.5).unwrap();
    let plain = prior.foot_displacements(0.03, 1.0, 0.0).unwrap();
    for (leg, left) in [(0, true), (1, false), (2, true), (3, false)] {
        let (steered, base) = (turning[leg].0.abs(), plain[leg].0.abs());
        if left {
            assert!(steered < base, "leg {leg}")
        } else {
            assert!(steered > base, "leg {leg}")
        }
        assert_eq!(turning[leg].1, plain[leg].1, "the lift does not steer");
    }
    assert!(prior.foot_displacements(0.03, 0.0, 0.0).unwrap().iter().all(|(dx, _)| *dx == 0.0));
    let lagged = ActionPrior::FootTrot { frequency: 2.0, stride: 0.1, clearance: 0.05, lead: -0.05 };
    // At the start of swing the lagged lift has not begun.
    assert_eq!(lagged.foot_displacements(0.01, 1.0, 0.0).unwrap()[0].1, 0.0);
    assert!(prior.foot_displacements(0.01, 1.0, 0.0).unwrap()[0].1 > 0.0);
    assert!(
        ActionPrior::Trot { frequency: 2.0, thigh_amplitude: 0.3, calf_amplitude: 0.8 }
            .foot_displacements(0.0, 1.0, 0.0)
            .is_none()
    );
}

/// The privileged controller steers a quadruped's gait: on level 0 it walks toward its goals
/// (the progress speed is clearly positive) where the plain gait does not get closer as fast.
#[test]
fn a_goal_seeking_quadruped_walks_toward_its_goal() {
    let r = resolved_on_trot();
    let progress = |steer: bool| {
        let mut list = envs(&r, RobotGroup::SmallQuad, 6);
        for e in &mut list {
            e.set_level(0);
        }
        let mut vec = VecEnv::new(list, 2);
        let mut done = Vec::new();
        let mut ended = [false; 6];
        while ended.iter().any(|e| !e) {
            let actions: Vec<Vec<f64>> =
                vec.envs.iter_mut().map(|e| if steer { e.goal_seeking_action() } else { vec![0.0; 12] }).collect();
            let (_, finished) = vec.step(&actions);
            for report in finished {
                if !ended[report.env] {
                    ended[report.env] = true;
                    done.push(report);
                }
            }
        }
        done.iter().map(|e| e.progress_speed).sum::<f64>() / done.len() as f64
    };
    let (steered, plain) = (progress(true), progress(false));
    assert!(steered > 0.05 && steered > plain, "steered {steered:.3} m/s, plain gait {plain:.3} m/s");
}

/// A residual expert (`experts.ppo.residual_to_controller`) whose network outputs 0 drives
/// exactly as the scripted controller, and its output moves the command by itself.
#[test]
fn a_zero_residual_on_the_controller_is_the_controller() {
    let plain = resolved_on_trot();
    let mut residual = resolved_on_trot();
    residual.settings.experts.ppo.residual_to_controller = true;
    for group in [RobotGroup::SmallQuad, RobotGroup::Wheeled] {
        let mut controller = VecEnv::new(envs(&plain, group, 2), 2);
        let mut expert = VecEnv::new(envs(&residual, group, 2), 2);
        assert!(expert.residual_to_controller() && !controller.residual_to_controller());
        let size = action_size(group.kind());
        for step in 0..60 {
            let raw = controller.goal_seeking_raw_actions();
            let commands = controller.expert_commands(&raw);
            assert_eq!(expert.expert_commands(&vec![vec![0.0; size]; 2]), commands, "{group:?}, step {step}");
            if step % 20 == 0 {
                // A small residual shifts the command by itself (away from the clips).
                let nudge: Vec<Vec<f64>> = (0..2).map(|_| vec![0.01; size]).collect();
                let shifted: Vec<Vec<f64>> = raw.iter().map(|a| a.iter().map(|x| x + 0.01).collect()).collect();
                let expected = controller.expert_commands(&shifted);
                let got = expert.expert_commands(&nudge);
                for (g, e) in got.iter().flatten().zip(expected.iter().flatten()) {
                    assert!((g - e).abs() < 1e-12, "{group:?}: {g} against {e}");
                }
            }
            controller.step(&commands);
            expert.step(&commands);
        }
        for (a, b) in controller.envs.iter().zip(&expert.envs) {
            assert_eq!(a.goal_distance(), b.goal_distance(), "{group:?}: the same trajectory");
        }
    }
}

#[test]
fn the_declared_terminations_decide_when_a_quadruped_has_fallen() {
    use xnav_core::config::experiment::Termination;
    // One episode of a trotting small quadruped (the gait prior under zero actions).
    let episode = |terminations: Vec<Termination>| {
        let mut r = resolved_on_trot();
        r.settings.experts.terminations = terminations;
        let mut list = envs(&r, RobotGroup::SmallQuad, 1);
        list[0].set_level(0);
        let mut vec = VecEnv::new(list, 1);
        loop {
            let (_, finished) = vec.step(&[vec![0.0; 12]]);
            if let Some(report) = finished.into_iter().next() {
                return report;
            }
        }
    };
    // A trot sways the trunk by more than half a degree: with that as the limit it has fallen
    // within the first second.
    let strict = episode(vec![Termination::Tilt { max_degrees: 0.5 }]);
    assert_eq!(strict.ending, Ending::Fell, "{strict:?}");
    assert!(strict.steps < 50, "fell after {} steps", strict.steps);
    // With no termination declared nothing ends the episode before its 8 s.
    let none = episode(Vec::new());
    assert_eq!((none.ending, none.steps), (Ending::Timeout, 400), "{none:?}");
}

/// A 10 × 10 m flat field with the given obstacles, start and goal.
fn hand_built_field(
    obstacles: Vec<xnav_core::world::field::Obstacle>,
    start: (f64, f64),
    goal: (f64, f64),
) -> xnav_core::world::field::Field {
    use xnav_core::config::common::Extent2;
    use xnav_core::world::field::{Field, Terrain};
    let size = Extent2 { x: 10.0, y: 10.0 };
    Field {
        size,
        level: 0,
        generator: "hand-built".into(),
        terrain: Terrain::flat(size, 0.1),
        obstacles,
        start,
        goal,
        seed: 0,
    }
}

fn wall_box(x: f64, y: f64, size: f64) -> xnav_core::world::field::Obstacle {
    use xnav_core::config::environment::ObstacleShape;
    xnav_core::world::field::Obstacle { shape: ObstacleShape::Box, x, y, yaw: 0.0, size, height: 1.0 }
}

fn robot_model(r: &ResolvedExperiment, name: &str) -> xnav_core::robot::model::RobotModel {
    let project = Project::at(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."));
    xnav_core::robot::model_of(name, &r.robots[name], &project.folder(Catalog::Robots)).unwrap().0
}

/// A trial whose robot drives straight into a wall and keeps pushing is recorded as `stuck`; the
/// same trial standing still in the open is a `timeout`.
#[test]
fn a_trial_that_drives_into_a_wall_and_stays_there_is_stuck() {
    use xnav_core::task::env::TrialSetup;
    use xnav_core::task::failure::Failure;
    let r = resolved();
    let EnvironmentFile::TrainingGrid(grid) = &r.environments[&r.settings.experts.grid] else { panic!() };
    let model = robot_model(&r, "jackal");
    let outcome = |obstacles: Vec<xnav_core::world::field::Obstacle>, speed: f64| {
        let setup = TrialSetup {
            robot: "jackal".into(),
            model: model.clone(),
            field: hand_built_field(obstacles, (-2.0, 0.0), (2.0, 0.0)),
            max_steps: 400,
            success_radius: 0.5,
            mesh: None,
            walls: None,
            embodiment: Vec::new(),
        };
        let mut env = NavEnv::for_trial(&r.settings, grid, RobotGroup::Wheeled, &r.robots["jackal"], setup, 0);
        loop {
            if let (_, Some(report)) = env.step(&[speed, 0.0]) {
                return report;
            }
        }
    };
    // A 1 m wide wall across the straight line, 1 m ahead: the robot reaches it in under a second.
    let pinned = outcome(vec![wall_box(0.0, 0.0, 1.0)], 0.5);
    assert!(pinned.collisions > 100, "it pressed into the wall: {pinned:?}");
    assert_eq!((pinned.success, pinned.failure), (false, Failure::Stuck), "{pinned:?}");
    let waiting = outcome(vec![wall_box(0.0, 0.0, 1.0)], 0.0);
    assert_eq!((waiting.collisions, waiting.failure), (0, Failure::Timeout), "{waiting:?}");
    // Without the wall it drives through the goal and beyond: a timeout, not stuck.
    let open = outcome(Vec::new(), 1.0);
    assert_eq!((open.collisions, open.failure), (0, Failure::Timeout), "{open:?}");
}

/// The geometric feasibility check: a gap between two walls that Create3 (circumscribed radius
/// 0.16 m) passes and Dingo (0.38 m) cannot.
#[test]
fn the_feasibility_check_rejects_a_pair_a_wide_robot_cannot_pass_and_accepts_it_for_a_narrow_one() {
    use xnav_learn::trials::passable;
    let r = resolved();
    let (dingo, create3) = (robot_model(&r, "dingo"), robot_model(&r, "create3"));
    assert!((dingo.footprint_circumradius() - 0.378).abs() < 1e-3, "{}", dingo.footprint_circumradius());
    assert!(
        (create3.footprint_circumradius() - 0.164).abs() < 1e-3,
        "a round base is its circle: {}",
        create3.footprint_circumradius()
    );
    // A wall across the whole field at x = 0, 0.6 m thick, with a 0.6 m gap at y = 0: blocks of
    // 0.6 m side centred every 0.6 m, the one at y = 0 left out.
    let wall: Vec<_> = (-9..=9).filter(|k| *k != 0).map(|k| wall_box(0.0, 0.6 * f64::from(k), 0.6)).collect();
    let field = hand_built_field(wall, (-2.0, 0.0), (2.0, 0.0));
    assert!(passable(&field, None, create3.footprint_circumradius()), "0.33 m of width passes a 0.6 m gap");
    assert!(!passable(&field, None, dingo.footprint_circumradius()), "0.76 m of circle does not");
    // Dingo aligned with the gap would fit by width (0.52 m): the check is the turning circle's.
    assert!(dingo.footprint_half_width() < 0.3);
}

/// The Planner row (regulated pure pursuit on the circumscribed-footprint path) reaches its
/// goal in at least 95% of a seeded set of the suite's trials on each wheeled test robot.
#[test]
fn the_planner_reaches_95_percent_of_seeded_trials_on_wheeled_robots() {
    use xnav_learn::trials::{PlannerDriver, TrialPlan, TrialWorlds, run_trials};
    let r = resolved();
    let EnvironmentFile::EvalSuite(suite) = &r.environments[&r.settings.eval.suite] else { panic!() };
    let EnvironmentFile::TrainingGrid(grid) = &r.environments[&suite.grid] else { panic!() };
    let indices: Vec<u32> = (0..20).collect();
    let xnav_core::config::method::Method::Planner(planner) = &r.methods["planner"] else {
        panic!("planner is a Planner")
    };
    let tracker = planner.path_tracker;
    assert!(tracker.is_some(), "the shipped Planner tracks its path");
    for robot in ["jackal", "dingo", "create3"] {
        let model = robot_model(&r, robot);
        let plan = TrialPlan {
            experiment: &r.experiment,
            method: "planner",
            robot,
            robot_file: &r.robots[robot],
            model: &model,
            settings: &r.settings,
            grid,
            worlds: TrialWorlds::Fields(suite),
            threads: 2,
        };
        let (records, _) = run_trials(&plan, &mut PlannerDriver(tracker), &indices, 0, |_| {}).unwrap();
        let successes = records.iter().filter(|t| t.success).count();
        let failures: Vec<String> = records
            .iter()
            .filter(|t| !t.success)
            .map(|t| format!("trial {} {} at {:.2} m", t.trial, t.failure, t.final_distance_m))
            .collect();
        assert!(successes * 100 >= 95 * records.len(), "{robot}: {successes} of {} ({failures:?})", records.len());
    }
}

#[test]
fn an_expert_on_learned_locomotion_commands_only_what_its_locomotion_learned() {
    let r = resolved();
    let mut env = envs(&r, RobotGroup::SmallQuad, 1).remove(0);
    let commands = env.walks_on_locomotion().expect("the pipeline's small quadrupeds walk on learned locomotion");
    let slowest = r.settings.locomotion.as_ref().unwrap().commands.min_planar_speed;
    let mut forward = |v: f64| env.expert_command(&[v, 0.0])[0];
    // Forward only, up to the group's speed; below the slowest walk the locomotion learned,
    // standing or that walk, whichever is nearer.
    assert_eq!(forward(-0.3), 0.0);
    assert_eq!(forward(0.4 * slowest), 0.0);
    assert_eq!(forward(0.6 * slowest), slowest);
    assert_eq!(forward(1.5 * slowest), 1.5 * slowest);
    assert_eq!(forward(10.0), commands.speed);
    assert_eq!(env.expert_command(&[0.5, 10.0])[1], commands.yaw_rate);
    assert_eq!(env.expert_command(&[0.5, -10.0])[1], -commands.yaw_rate);
}
