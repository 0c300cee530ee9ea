//! Can a robot finish the suite's trials at its speed limit? Checked before a run (and by
//! `validate`), with the trial PD gains each quadruped will run under.

use std::path::Path;

use xnav_core::config::robot::RobotKind;
use xnav_core::config::{Project, ResolvedExperiment};
use xnav_core::model_error::ModelError;
use xnav_core::robot::model::Actuation;
use xnav_learn::trials::{
    Feasibility, TrialPlan, TrialWorlds, feasibility, impassable_trials, shared_pair_lengths, trial_lengths,
};

use crate::error::RunError;
use crate::evaluate::{trial_model, trial_robot};
use crate::plan::{Suite, robot_dir, suite_of};

/// Every evaluated robot's [`Feasibility`] on the trials `resolved` runs. Unless
/// `eval.allow_infeasible_trials`, a robot with a trial no robot of its speed could finish, or
/// one whose circumscribed footprint cannot pass between its start and goal, is an error,
/// positioned at the robot's name in the experiment file and naming the numbers and trials.
pub fn check_feasibility(
    project: &Project,
    experiment_file: &Path,
    resolved: &ResolvedExperiment,
) -> Result<Vec<Feasibility>, RunError> {
    use xnav_core::config::locate::{FieldPath, Segment};
    let settings = &resolved.settings;
    let (suite, grid, _) = suite_of(resolved)?;
    let experiment_dir =
        experiment_file.parent().map(Path::to_path_buf).unwrap_or_else(|| project.root.join("experiments"));
    let mut report = Vec::new();
    let mut diagnostics = Vec::new();
    let mut shared: Option<Vec<(f64, bool)>> = None;
    let source = xnav_core::config::SourceFile::read(
        experiment_file,
        xnav_core::config::load::display_path(experiment_file, Some(&project.root)),
    )?;
    for (index, (robot, robot_file)) in resolved.evaluated_robots().enumerate() {
        let (model, houses) = trial_robot(project, &experiment_dir, resolved, &suite, robot)?;
        let worlds = match &suite {
            Suite::Fields(s) => TrialWorlds::Fields(s),
            Suite::Houses(_) => TrialWorlds::Houses(&houses),
        };
        let plan = TrialPlan {
            experiment: &resolved.experiment,
            method: "feasibility",
            robot,
            robot_file,
            model: &model,
            settings,
            grid: &grid,
            worlds,
            threads: 1,
        };
        let lengths = match &suite {
            // The suite's pairs and their lengths for its footprint, an upper bound of each
            // narrower robot's own (computed once: they are every robot's).
            Suite::Fields(s) if s.pairs.is_some() => {
                if shared.is_none() {
                    shared = Some(shared_pair_lengths(
                        settings.seed,
                        &resolved.experiment,
                        s,
                        &grid,
                        settings.eval.trials_per_robot,
                    )?);
                }
                shared.clone().expect("just computed")
            }
            _ => trial_lengths(&plan).map_err(|e| RunError::Usage(format!("robot {robot}: {e}")))?,
        };
        let impassable = impassable_trials(&plan).map_err(|e| RunError::Usage(format!("robot {robot}: {e}")))?;
        let f = feasibility(robot, &model, settings, &lengths, impassable);
        if !f.impassable_trials.is_empty() && !settings.eval.allow_infeasible_trials {
            let path =
                FieldPath(vec![Segment::Field("eval".into()), Segment::Field("robots".into()), Segment::Index(index)]);
            let shown: Vec<String> = f.impassable_trials.iter().take(10).map(u32::to_string).collect();
            diagnostics.push(xnav_core::config::Diagnostic {
                origin: source.origin_of(&path),
                path: Some(path),
                message: format!(
                    "{robot}'s footprint (circumscribed radius {:.3} m) cannot pass between start and goal in {} of {} \
                        trials ({:.1}%) of suite {:?} \
                     (trials {}{}); their pairs were drawn for {}. Raise the suite's pairs.footprint_radius to at \
                     least {:.3}, \
                     or set eval.allow_infeasible_trials: true",
                    f.circumscribed_radius_m,
                    f.impassable_trials.len(),
                    f.trials,
                    100.0 * f.impassable_share,
                    settings.eval.suite,
                    shown.join(", "),
                    if f.impassable_trials.len() > shown.len() { ", …" } else { "" },
                    match pair_radius(&suite) {
                        Some(r) => format!("a {r:.3} m footprint"),
                        None => format!(
                            "its half width ({:.3} m), each robot its own (the suite draws no shared \
                            pairs)",
                            model.footprint_half_width()
                        ),
                    },
                    f.circumscribed_radius_m,
                ),
            });
        }
        if f.beyond_reach > 0 && !settings.eval.allow_infeasible_trials {
            let path =
                FieldPath(vec![Segment::Field("eval".into()), Segment::Field("robots".into()), Segment::Index(index)]);
            diagnostics.push(xnav_core::config::Diagnostic {
                origin: source.origin_of(&path),
                path: Some(path),
                message: format!(
                    "{robot} cannot finish {} of {} trials ({:.1}%) of suite {:?}: their geodesic length (up to {:.2} \
                        m, mean {:.2} m) exceeds \
                     its speed limit {:.3} m/s × the trial's {:.1} s (eval.max_steps {} × {} s) = {:.2} m; the speed \
                     limit is {}. \
                     Shorten the suite's pairs.geodesic, lengthen eval.max_steps, or set eval.allow_infeasible_trials: \
                     true",
                    f.beyond_reach,
                    f.trials,
                    100.0 * f.beyond_reach_share,
                    settings.eval.suite,
                    f.geodesic_max_m,
                    f.geodesic_mean_m,
                    f.speed_limit_m_s,
                    f.trial_s,
                    settings.eval.max_steps,
                    settings.simulation.control_dt(),
                    f.reach_m,
                    f.speed_limit_source,
                ),
            });
        }
        report.push(f);
    }
    if !diagnostics.is_empty() {
        return Err(RunError::Config(xnav_core::config::ConfigError { diagnostics }));
    }
    Ok(report)
}

/// The footprint radius a suite's shared pairs are drawn for, if it draws shared pairs.
fn pair_radius(suite: &Suite) -> Option<f64> {
    match suite {
        Suite::Fields(s) => s.pairs.map(|p| p.footprint_radius),
        Suite::Houses(h) => h.pairs.map(|p| p.footprint_radius),
    }
}

/// Two lines per quadruped, for the terminal: the trial gains `eval.quadruped_gains` sets and
/// the stance `eval.quadruped_stance` sets.
pub fn print_trial_gains(
    project: &Project,
    experiment_file: &Path,
    resolved: &ResolvedExperiment,
) -> Result<(), RunError> {
    let experiment_dir =
        experiment_file.parent().map(Path::to_path_buf).unwrap_or_else(|| project.root.join("experiments"));
    for (robot, robot_file) in resolved.evaluated_robots() {
        if robot_file.kind() != RobotKind::Quadruped {
            continue;
        }
        let (model, gains) = trial_model(project, &experiment_dir, resolved, robot)?;
        match gains {
            Some(g) => say!(
                "gains     {robot:<12} kp {:.1} N·m/rad, kd {:.2} N·m·s/rad: eq. 2 from {} at {:.2} kg (the file's kp \
                    {}, kd {} apply with eval.quadruped_gains: RobotFile)",
                g.kp,
                g.kd,
                g.template,
                model.total_mass(),
                g.file_kp,
                g.file_kd
            ),
            None => {
                if let Actuation::Legs { kp, kd, .. } = model.actuation {
                    say!("gains     {robot:<12} kp {kp} N·m/rad, kd {kd} N·m·s/rad: the robot file's");
                }
            }
        }
        let (file_model, _) =
            xnav_core::robot::model_of(robot, robot_file, &robot_dir(project, &experiment_dir, robot))
                .map_err(|source| ModelError::Robot { robot: robot.to_string(), source })?;
        let pose = |m: &xnav_core::robot::RobotModel| match &m.actuation {
            Actuation::Legs { standing_pose: q, .. } => {
                format!("front {:.2} / {:.2}, rear {:.2} / {:.2} rad", q[1], q[2], q[7], q[8])
            }
            Actuation::Drive { .. } => String::new(),
        };
        if model.nominal_q() == file_model.nominal_q() && model.joints == file_model.joints {
            say!("stance    {robot:<12} thigh / knee {}: the robot file's", pose(&model));
        } else {
            say!(
                "stance    {robot:<12} thigh / knee {}: its group's sampled_stance on its legs, within the template's \
                    joint ranges (the file's {} applies with eval.quadruped_stance: RobotFile)",
                pose(&model),
                pose(&file_model)
            );
        }
    }
    Ok(())
}

/// One line per robot for the terminal.
pub fn print_feasibility(report: &[Feasibility]) {
    for f in report {
        say!(
            "feasible  {:<12} {} trials, geodesic {:.2}–{:.2} m (mean {:.2}), reach {:.2} m at {:.3} m/s: {:.1}% \
                beyond reach, {:.1}% beyond 80% of it; straight line blocked in {:.1}%; {:.1}% impassable for its \
                {:.3} m circumscribed footprint",
            f.robot,
            f.trials,
            f.geodesic_min_m,
            f.geodesic_max_m,
            f.geodesic_mean_m,
            f.reach_m,
            f.speed_limit_m_s,
            100.0 * f.beyond_reach_share,
            100.0 * f.beyond_80_percent_share,
            100.0 * f.straight_line_blocked_share,
            100.0 * f.impassable_share,
            f.circumscribed_radius_m
        );
    }
}
