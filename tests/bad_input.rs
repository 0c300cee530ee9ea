//! Bad input gets one clear, positioned message and a non-zero exit. Each case runs the real
//! `xnav-bench` binary, as a user would.

use std::path::Path;
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn xnav(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_xnav-bench"));
    command.args(args).current_dir(root());
    for (name, _) in std::env::vars().filter(|(k, _)| k.starts_with("XNAV_")) {
        command.env_remove(name);
    }
    command.envs(env.iter().copied());
    command.output().expect("xnav-bench runs")
}

/// Runs a failing command and returns its error lines, without the `error: ` prefix.
fn errors(args: &[&str], env: &[(&str, &str)]) -> Vec<String> {
    let out = xnav(args, env);
    assert!(!out.status.success(), "{args:?} should fail, printed:\n{}", String::from_utf8_lossy(&out.stdout));
    String::from_utf8_lossy(&out.stderr).lines().filter_map(|l| l.strip_prefix("error: ").map(str::to_string)).collect()
}

fn fixture_error(name: &str) -> String {
    let path = format!("tests/fixtures/bad/{name}.ron");
    let lines = errors(&["validate", &path], &[]);
    assert_eq!(lines.len(), 1, "{name}: expected one message, got {lines:#?}");
    lines[0].clone()
}

#[test]
fn syntax_error() {
    assert_eq!(fixture_error("syntax_error"), "tests/fixtures/bad/syntax_error.ron:4:3: Expected comma");
}

#[test]
fn unknown_field_lists_the_valid_names() {
    assert_eq!(
        fixture_error("unknown_field"),
        "tests/fixtures/bad/unknown_field.ron:6:37: Unexpected field named `widht` in `WheeledBase`, expected one \
         of `shape`, `length`, `width`, `height`, `mass`, or `ground_clearance` instead"
    );
}

#[test]
fn unknown_variant_lists_the_valid_names() {
    assert_eq!(
        fixture_error("unknown_variant"),
        "tests/fixtures/bad/unknown_variant.ron:8:40: Unexpected variant named `Flatt` in enum `TerrainKind`, \
         expected either `Flat` or `Rough` instead"
    );
}

#[test]
fn wrong_type() {
    assert_eq!(fixture_error("wrong_type"), "tests/fixtures/bad/wrong_type.ron:5:16: Expected integer");
}

#[test]
fn range_with_min_above_max_says_how_to_fix_it() {
    assert_eq!(
        fixture_error("range_min_gt_max"),
        "tests/fixtures/bad/range_min_gt_max.ron:43:5: randomization.trunk_mass: min (19.5) exceeds max (4.8); \
         swap them or write the interval as (min: 4.8, max: 19.5)"
    );
}

#[test]
fn negative_mass() {
    assert_eq!(
        fixture_error("negative_mass"),
        "tests/fixtures/bad/negative_mass.ron:7:68: body.base.mass: must be a positive number of kg, got -10"
    );
}

#[test]
fn unknown_robot_reference_suggests_the_closest_name() {
    let message = fixture_error("unknown_robot");
    assert!(
        message.starts_with(
            "tests/fixtures/bad/unknown_robot.ron:9:21: eval.robots[1]: unknown robot \"go3\": there is no \
             robots/go3.ron (did you mean \"go2\"?); known robots: a1, anymal_b,"
        ),
        "{message}"
    );
}

#[test]
fn chunk_shorter_than_executed_steps() {
    assert_eq!(
        fixture_error("chunk_shorter_than_executed_steps"),
        "tests/fixtures/bad/chunk_shorter_than_executed_steps.ron:7:91: inference.executed_steps: executed_steps \
         (6) must lie in 1..=chunk_length (4): a chunk cannot execute more actions than it predicts; lower \
         executed_steps or raise chunk_length"
    );
}

#[test]
fn mistyped_profile_key_is_located_in_the_profile() {
    assert_eq!(
        fixture_error("unknown_profile_key"),
        "tests/fixtures/bad/unknown_profile_key.ron:6:5: eval.trial_per_robot: unknown field `trial_per_robot` in \
         `eval`; expected one of `suite`, `methods`, `robots`, `trials_per_robot`, `max_steps`, `success_radius`, \
         `allow_infeasible_trials`, `quadruped_gains`, `quadruped_stance`, `stuck`"
    );
}

#[test]
fn mistyped_set_key_is_an_error_not_a_no_op() {
    let lines = errors(&["config", "show", "experiments/table3.ron", "--set", "eval.trial_per_robot=3"], &[]);
    assert_eq!(
        lines,
        ["--set eval.trial_per_robot=3: eval.trial_per_robot: unknown field `trial_per_robot` in `eval`; expected \
          one of `suite`, `methods`, `robots`, `trials_per_robot`, `max_steps`, `success_radius`, \
          `allow_infeasible_trials`, \
          `quadruped_gains`, `quadruped_stance`, `stuck`"]
    );
}

#[test]
fn set_value_of_the_wrong_type() {
    let lines = errors(&["config", "show", "table3", "--set", "eval.max_steps=lots"], &[]);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(lines[0].starts_with("--set eval.max_steps=lots: eval.max_steps: invalid type"), "{}", lines[0]);
}

#[test]
fn set_value_that_breaks_a_rule_is_blamed_on_the_argument() {
    let lines = errors(&["config", "show", "table3", "--set", "experts.curriculum.sigma_far=0.1"], &[]);
    assert_eq!(
        lines,
        ["--set experts.curriculum.sigma_far=0.1: experts.curriculum.sigma_far: σ_far (0.1 m) must exceed σ_close \
          (0.5 m), or no level is stable"]
    );
}

#[test]
fn mistyped_environment_variable_is_an_error() {
    let lines = errors(&["config", "show", "table3"], &[("XNAV_EVAL__TRIALS", "3")]);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(lines[0].starts_with("environment variable XNAV_EVAL__TRIALS: eval.trials: unknown field `trials`"));
}

#[test]
fn a_bad_file_among_good_ones_fails_the_whole_validation() {
    let out = xnav(&["validate", "robots/go2.ron", "tests/fixtures/bad/syntax_error.ron"], &[]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("ok  robots/go2.ron"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("1 of 2 file(s) invalid"));
}

#[test]
fn unknown_experiment_and_profile_names() {
    let lines = errors(&["config", "show", "table9"], &[]);
    assert!(lines[0].contains("no experiment \"table9\"") && lines[0].contains("table3, table4, table5"), "{lines:?}");
    let lines = errors(&["config", "show", "table3", "--profile", "smok"], &[]);
    assert!(lines[0].contains("unknown profile \"smok\"") && lines[0].contains("did you mean \"smoke\"?"), "{lines:?}");
}

#[test]
fn missing_file() {
    let lines = errors(&["validate", "robots/nothing.ron"], &[]);
    assert_eq!(lines, ["robots/nothing.ron: cannot read: no such file"]);
}

#[test]
fn shipped_files_validate_through_the_cli() {
    let out = xnav(&["validate", "experiments/table3.ron", "experiments/profiles/cpu.ron", "robots/jackal.ron"], &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn list_robots_shows_the_test_robots_and_templates_one_per_line() {
    let out = xnav(&["list", "robots"], &[]);
    assert!(out.status.success());
    let names: Vec<String> = String::from_utf8_lossy(&out.stdout).lines().map(str::to_string).collect();
    for robot in ["go2", "a1", "anymal_b", "jackal", "dingo", "create3", "template_small_quadruped"] {
        assert!(names.iter().any(|n| n == robot), "{robot} missing from {names:?}");
    }
}

#[test]
fn dry_run_lists_every_job_and_writes_nothing() {
    let results = std::env::temp_dir().join(format!("xnav-dry-run-test-{}", std::process::id()));
    let out = xnav(&["run", "table5", "--dry-run", "--results", results.to_str().unwrap()], &[]);
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    // Every job with its decision, key and what it waits for; Table V's variants share Nav-ACT's
    // experts and demonstrations.
    let line = |id: &str| {
        stdout
            .lines()
            .find(|l| l.split_whitespace().nth(1) == Some(id))
            .unwrap_or_else(|| panic!("no job {id} in:\n{stdout}"))
            .to_string()
    };
    // The three inference variants act with X-Nav's weights: one training for four rows.
    // X-Nav w L1 changes the loss and is trained on its own.
    for variant in ["xnav_ec", "xnav_wo_te", "xnav_fte"] {
        for robot in ["go2", "jackal"] {
            let eval = line(&format!("evaluate/{variant}/{robot}"));
            // A fresh results folder has no recorded times to estimate from.
            assert!(eval.starts_with("run ") && eval.ends_with("after [policy/xnav]  ~? (never run here)"), "{eval}");
        }
        assert!(
            !stdout.lines().any(|l| l.split_whitespace().nth(1) == Some(&format!("policy/{variant}"))),
            "no training job for {variant}:\n{stdout}"
        );
    }
    assert_ne!(
        line("evaluate/xnav_ec/go2").split_whitespace().nth(3),
        line("evaluate/xnav/go2").split_whitespace().nth(3),
        "a variant's key is its own"
    );
    assert!(line("policy/xnav_l1").contains("after [demonstrations]  ~?"));
    assert!(line("report").contains("evaluate/xnav_wo_te/go2"));
    assert_eq!(
        stdout.lines().filter(|l| l.split_whitespace().nth(1).is_some_and(|id| id.starts_with("evaluate/"))).count(),
        14,
        "5 methods and 2 reference rows × Go2 and Jackal"
    );
    // The reference rows train nothing of their own: the Expert row waits for the experts, the
    // Planner for the locomotion policies its quadrupeds walk on.
    assert!(
        line("evaluate/expert/go2").contains("after [expert/small_quad, expert/large_quad, expert/wheeled]"),
        "{}",
        line("evaluate/expert/go2")
    );
    assert!(
        line("evaluate/planner/go2").contains("after [locomotion/small_quad, locomotion/large_quad]"),
        "{}",
        line("evaluate/planner/go2")
    );
    assert!(stdout.lines().last().is_some_and(|l| l.starts_with("estimated: ")), "the total comes last:\n{stdout}");
    assert!(
        !stdout
            .lines()
            .any(|l| l.split_whitespace().nth(1).is_some_and(|id| id == "policy/planner" || id == "policy/expert"))
    );
    assert!(!results.exists(), "a dry run writes nothing");
}

#[test]
fn negative_mass_in_a_template_range() {
    assert_eq!(
        fixture_error("negative_mass_range"),
        "tests/fixtures/bad/negative_mass_range.ron:43:5: randomization.trunk_mass: must lie above zero (a physical kg \
         quantity), got min -4.8; raise min above 0"
    );
}

#[test]
fn stage_two_commands_name_what_is_missing() {
    let scratch = std::env::temp_dir().join(format!("xnav-bad-stage2-{}", std::process::id()));
    let results = scratch.to_string_lossy().to_string();
    // No dataset yet: the message names the file and the command that makes it.
    let lines =
        errors(&["train", "policy", "table3", "--profile", "smoke", "--method", "xnav", "--results", &results], &[]);
    assert!(lines.iter().any(|l| l.contains("demos/smoke/demonstrations.json")), "{lines:#?}");
    assert!(lines.iter().any(|l| l.contains("xnav-bench collect table3 --profile smoke")), "{lines:#?}");
    // No experts yet, nor the locomotion policy the first walks on: the first missing step.
    let lines = errors(&["collect", "table3", "--profile", "smoke", "--results", &results], &[]);
    assert!(
        lines.iter().any(|l| l.contains("xnav-bench train locomotion table3 --group small_quad --profile smoke")),
        "{lines:#?}"
    );
    // An unknown method lists the known ones; a method without a trainer says so.
    let lines =
        errors(&["train", "policy", "table3", "--profile", "smoke", "--method", "xnva", "--results", &results], &[]);
    assert!(lines[0].contains("unknown method \"xnva\"") && lines[0].contains("xnav, xnav_ec"), "{lines:#?}");
    let lines = errors(&["dataset", "info", "no/such/demonstrations.parquet"], &[]);
    assert_eq!(
        lines[0],
        "no/such/demonstrations.json: No such file or directory (os error 2) (every dataset has its metadata file \
            beside it)"
    );
}

#[test]
fn a_planner_walking_a_wheeled_group_on_learned_locomotion_is_located() {
    assert_eq!(
        fixture_error("walking_planner_for_wheeled"),
        "tests/fixtures/bad/walking_planner_for_wheeled.ron:6:5: learned_locomotion.groups: only quadruped groups \
         (SmallQuad, LargeQuad) walk"
    );
}

#[test]
fn a_method_given_no_epochs_is_named() {
    let lines = errors(&["config", "show", "table3", "--set", r#"distillation.epochs_by_method={"cp": 0}"#], &[]);
    assert_eq!(
        lines,
        [concat!(
            r#"--set distillation.epochs_by_method={"cp": 0}: "#,
            "distillation.epochs_by_method.cp: must be at least 1, got 0"
        )]
    );
}

#[test]
fn an_on_policy_share_outside_zero_to_one_is_named() {
    let value = r#"distillation.on_policy_by_method={"xnav": {"rounds": 1, "episodes_per_expert": 8, "expert_share": 1.5, "epochs": 1}}"#;
    let lines = errors(&["config", "show", "table3", "--set", value], &[]);
    assert_eq!(
        lines,
        [format!("--set {value}: distillation.on_policy_by_method.xnav.expert_share: must lie in [0, 1], got 1.5")]
    );
}

/// The suite of before 2026-12-15 (start and goal on the boundary, at least 6 m apart) asks
/// Create3 for more than its 0.306 m/s covers in 750 × 0.02 s: rejected, at the robot's name,
/// with the numbers. The shipped suite passes, and the explicit setting lets the old one run.
#[test]
fn the_feasibility_check_rejects_the_old_suite_for_create3_and_accepts_the_new_one() {
    let lines = errors(&["validate", "tests/fixtures/feasibility/boundary_suite_experiment.ron"], &[]);
    assert_eq!(lines.len(), 2, "{lines:#?}");
    // Jackal is fast enough, but 2 of its own pairs (drawn for its half width) are too narrow
    // for it to turn in.
    assert!(
        lines[0].starts_with(
            "tests/fixtures/feasibility/boundary_suite_experiment.ron:9:14: eval.robots[0]: \
        jackal's footprint (circumscribed radius 0.309 m) cannot pass"
        ),
        "{}",
        lines[0]
    );
    assert!(lines[0].contains("drawn for its half width (0.208 m)"), "{}", lines[0]);
    let line = &lines[1];
    assert!(
        line.starts_with(
            "tests/fixtures/feasibility/boundary_suite_experiment.ron:9:24: eval.robots[1]: create3 \
        cannot finish 20 of 20 trials (100.0%)"
        ),
        "{line}"
    );
    assert!(
        line.contains("exceeds its speed limit 0.306 m/s × the trial's 15.0 s (eval.max_steps 750 × 0.02 s) = 4.59 m"),
        "{line}"
    );
    assert!(!lines.iter().any(|l| l.contains("jackal cannot finish")), "Jackal (2 m/s) can finish them: {lines:?}");

    for fixture in ["new_suite_experiment", "allowed_boundary_suite_experiment"] {
        let out = xnav(&["validate", &format!("tests/fixtures/feasibility/{fixture}.ron")], &[]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{fixture}: {stderr}");
        let create3 = stderr
            .lines()
            .find(|l| l.starts_with("feasible  create3"))
            .unwrap_or_else(|| panic!("{fixture}: no report for create3:\n{stderr}"));
        let expected = if fixture.starts_with("new") { "0.0% beyond reach" } else { "100.0% beyond reach" };
        assert!(create3.contains(expected), "{fixture}: {create3}");
    }
}

/// A trial's quadruped gets the gains its expert's embodiments were trained under (eq. 2 with
/// v = 1 from its group's template) and `validate` says so; `quadruped_gains: RobotFile` keeps
/// the file's vendor gains.
#[test]
fn validate_names_the_gains_each_quadruped_gets_in_its_trials() {
    let gains = |fixture: &str| lines_of("gains ", fixture);
    let eq2 = gains("quadruped_gains_experiment");
    assert_eq!(eq2.len(), 2, "{eq2:#?}");
    assert!(
        eq2[0].contains("go2")
            && eq2[0].contains("kp 77.8 N·m/rad, kd 1.95 N·m·s/rad: eq. 2 from template_small_quadruped at 16.09 kg"),
        "{}",
        eq2[0]
    );
    assert!(eq2[0].contains("the file's kp 20, kd 0.5"), "{}", eq2[0]);
    assert!(
        eq2[1].contains("anymal_b")
            && eq2[1].contains("kp 161.3")
            && eq2[1].contains("eq. 2 from template_large_quadruped"),
        "{}",
        eq2[1]
    );
    let file = gains("file_gains_experiment");
    assert_eq!(file.len(), 2, "{file:#?}");
    assert!(
        file[0].contains("go2") && file[0].contains("kp 20 N·m/rad, kd 0.5 N·m·s/rad: the robot file's"),
        "{}",
        file[0]
    );
    assert!(file[1].contains("anymal_b") && file[1].contains("kp 80 N·m/rad, kd 2 N·m·s/rad"), "{}", file[1]);
}

/// `validate`'s lines of `fixture` (tests/fixtures/feasibility/) that start with `prefix`.
fn lines_of(prefix: &str, fixture: &str) -> Vec<String> {
    let out = xnav(&["validate", &format!("tests/fixtures/feasibility/{fixture}.ron")], &[]);
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "{fixture}: {stderr}");
    stderr.lines().filter(|l| l.starts_with(prefix)).map(str::to_string).collect()
}

/// A trial's quadruped stands as its group's samples stand (the template's `sampled_stance` on
/// its own legs) and `validate` prints the angles; `quadruped_stance: RobotFile` keeps the
/// file's pose.
#[test]
fn validate_names_the_stance_each_quadruped_gets_in_its_trials() {
    let template = lines_of("stance ", "quadruped_gains_experiment");
    assert_eq!(template.len(), 2, "{template:#?}");
    assert!(
        template[1].contains("anymal_b")
            && template[1].contains("front 0.67 / -1.53, rear -0.67 / 1.53 rad: its group's sampled_stance")
            && template[1].contains("the file's front 0.40 / -0.80, rear -0.40 / 0.80 rad applies"),
        "{}",
        template[1]
    );
    let file = lines_of("stance ", "file_gains_experiment");
    assert_eq!(file.len(), 2, "{file:#?}");
    assert!(
        file[0].contains("go2") && file[0].ends_with("front 0.80 / -1.50, rear 1.00 / -1.50 rad: the robot file's")
    );
    assert!(
        file[1].contains("anymal_b")
            && file[1].ends_with("front 0.40 / -0.80, rear -0.40 / 0.80 rad: the robot file's")
    );
}

/// A `--set` or `XNAV_…` value that the profile's per-group or per-method setting outranks is not
/// silent: a warning names what wins and the `--set` that would change it.
#[test]
fn an_outranked_set_is_named_with_what_wins_and_how_to_change_it() {
    let out = xnav(
        &["config", "show", "experiments/table3.ron", "--profile", "cpu", "--set", "experts.ppo.iterations=150"],
        &[],
    );
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let warning = stderr
        .lines()
        .find(|l| l.starts_with("warning: --set experts.ppo.iterations=150 is outranked"))
        .unwrap_or_else(|| panic!("no warning:\n{stderr}"));
    assert!(warning.contains("experts.ppo.groups.Wheeled.iterations = 200"), "{warning}");
    assert!(warning.contains("--set experts.ppo.groups.Wheeled.iterations=150"), "{warning}");
    let out = xnav(
        &["config", "show", "experiments/table3.ron", "--profile", "cpu"],
        &[("XNAV_DISTILLATION__TRAINING__EPOCHS", "3")],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(
            "warning: XNAV_DISTILLATION__TRAINING__EPOCHS=3 is outranked where a more specific setting \
        applies: distillation.epochs_by_method.cp = 4"
        ),
        "{stderr}"
    );
    // A value nothing outranks says nothing.
    let out = xnav(
        &["config", "show", "experiments/table3.ron", "--profile", "cpu", "--set", "eval.trials_per_robot=7"],
        &[],
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning:"));
}

/// Absurd sizes are positioned errors, not a run that allocates gigabytes or never ends.
#[test]
fn absurd_sizes_are_positioned_errors() {
    assert_eq!(
        fixture_error("huge_subfield"),
        "tests/fixtures/bad/huge_subfield.ron:12:14: subfield.x: must be at most 1000 m, got 1000000: worlds are \
            planned on 5–10 cm occupancy grids"
    );
    assert_eq!(
        fixture_error("huge_camera"),
        "tests/fixtures/bad/huge_camera.ron:38:7: body.camera.width: must be at most 4096, got 100000: depth pixels \
            are ray-cast every step"
    );
    for (set, message) in [
        ("unified.laser.rays=1000000000", "unified.laser.rays: must be at most 65536, got 1000000000"),
        ("eval.max_steps=1000000000", "eval.max_steps: must be at most 10000000, got 1000000000"),
        ("experts.ppo.num_envs=1000000000", "experts.ppo.num_envs: must be at most 1048576, got 1000000000"),
        ("experts.episode_length=1000000000.0", "experts.episode_length: must be at most 3600 s, got 1000000000"),
    ] {
        let lines = errors(&["config", "show", "experiments/table3.ron", "--set", set], &[]);
        assert_eq!(lines.len(), 1, "{lines:#?}");
        assert!(lines[0].starts_with(&format!("--set {set}: {message}")), "{}", lines[0]);
    }
}

/// A group's own settings are checked as the shared ones are: velocity outputs on a quadruped
/// and a group episode shorter than the reward window are errors naming the group's field.
#[test]
fn a_group_s_own_episode_length_and_wheeled_actions_are_checked() {
    let groups = concat!(
        r#"experts.groups=[{"group":"SmallQuad","template":"template_small_quadruped","eval_levels":[0],"#,
        r#""action_prior":{"FootTrot":{"frequency":2.5,"stride":0.15,"clearance":0.06,"lead":-0.1}},"#,
        r#""wheeled_actions":"Velocity"},"#,
        r#"{"group":"Wheeled","template":"template_wheeled","eval_levels":[0],"episode_length":1.0,"#,
        r#""observations":["Goal","Goal"]}]"#
    );
    let lines = errors(&["config", "show", "experiments/table3.ron", "--set", groups], &[]);
    assert_eq!(lines.len(), 3, "{lines:#?}");
    assert!(
        lines[0].ends_with("experts.groups[0].wheeled_actions: only wheeled experts output velocities; remove it"),
        "{}",
        lines[0]
    );
    assert!(
        lines[1].ends_with("experts.groups[1].episode_length: T_r (1.5 s) must not exceed the episode length T (1 s)"),
        "{}",
        lines[1]
    );
    assert!(lines[2].ends_with("experts.groups[1].observations[1]: Goal is listed twice; keep one"), "{}", lines[2]);
}

#[test]
fn a_gait_clock_or_actions_on_a_gait_prior_without_a_gait_prior_are_errors() {
    // The pipeline's experts declare no gait prior (the quadrupeds walk on learned locomotion).
    let clock = "unified.gait_clock=true";
    let on_prior = "unified.actions_on_gait_prior=true";
    let lines = errors(&["config", "show", "experiments/table3.ron", "--set", clock, "--set", on_prior], &[]);
    assert_eq!(lines.len(), 2, "{lines:#?}");
    assert_eq!(
        lines[0],
        format!(
            "--set {clock}: unified.gait_clock: is the phase of an expert's action_prior, and no expert group declares one"
        )
    );
    assert_eq!(
        lines[1],
        format!(
            "--set {on_prior}: unified.actions_on_gait_prior: puts the students' actions on an expert's action_prior, \
             and no expert group declares one"
        )
    );
    let lines = errors(&["config", "show", "experiments/table3.ron", "--set", on_prior], &[]);
    assert_eq!(lines.len(), 1, "{lines:#?}");
    assert!(lines[0].contains("unified.actions_on_gait_prior"), "{}", lines[0]);
    let out = xnav(&["config", "show", "experiments/table3.ron"], &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// `config show table3` with one expert group, on learned locomotion (`group` and `template`
/// as RON strings), the students without the gait prior, and the `more` settings; its errors.
fn learned_locomotion_errors(group: &str, template: &str, more: &[&str]) -> (String, Vec<String>) {
    let groups = format!(
        r#"experts.groups=[(group: "{group}", template: "{template}", eval_levels: [0], path_tracker: {{"RegulatedPurePursuit": {{}}}}, learned_locomotion: (speed: 1.0, yaw_rate: 1.0, linear_acceleration: 1.0, angular_acceleration: 2.0))]"#
    );
    let mut args = vec![
        "config",
        "show",
        "table3",
        "--set",
        groups.as_str(),
        "--set",
        "unified.gait_clock=false",
        "--set",
        "unified.actions_on_gait_prior=false",
    ];
    for m in more {
        args.extend(["--set", m]);
    }
    let lines = errors(&args, &[]);
    (groups, lines)
}

#[test]
fn an_expert_on_learned_locomotion_that_no_locomotion_section_trains_is_named() {
    let (groups, lines) =
        learned_locomotion_errors("SmallQuad", "template_small_quadruped", &[r#"locomotion.groups=["LargeQuad"]"#]);
    assert_eq!(
        lines,
        [format!(
            "--set {groups}: experts.groups[0].learned_locomotion: walks on the SmallQuad locomotion policy, and the \
             `locomotion` section trains none for it (add the group to locomotion.groups)"
        )]
    );
}

#[test]
fn a_wheeled_expert_on_learned_locomotion_is_refused() {
    let (_, lines) = learned_locomotion_errors("Wheeled", "template_wheeled", &[]);
    assert!(
        lines.iter().any(|l| l.ends_with(
            "experts.groups[0].learned_locomotion: only quadruped groups (SmallQuad, LargeQuad) walk on a locomotion policy"
        )),
        "{lines:#?}"
    );
}
