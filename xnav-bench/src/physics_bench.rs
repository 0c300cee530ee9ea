//! `xnav-bench bench physics SWEEP`: simulation settings side by side, each judged by its cost
//! (µs per control step of the A1-like model) and by what it does to the robots (standing
//! quality, the gait prior's walk). One file declares the variants (`bench/physics_sweep.ron`),
//! each a list of `--set` overrides on one experiment, so the table is rerun with one command.

use std::path::Path;
use std::process::ExitCode;

use serde::{Deserialize, Serialize};
use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::{OverrideRequest, Project, Validate, Validator, resolve_experiment};
use xnav_core::sim::bench::{BenchScene, run as bench_run};
use xnav_core::sim::checks::{StandReport, stand};
use xnav_core::task::gait_check::{TrotReport, trot};

use crate::error::CliError;
use xnav_run::setup::{experiment_path, load_robot_model};

/// A sweep file: what to measure, and the settings to measure it under.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSweep {
    pub description: String,
    /// The experiment (and profile) whose simulation, gait priors and training grid are used.
    pub experiment: String,
    #[serde(default)]
    pub profile: Option<String>,
    /// The robot timed on a plane, one environment, one thread.
    pub speed_robot: String,
    /// Wall seconds of timing per variant.
    pub speed_seconds: f64,
    /// Quadrupeds held standing and walked on their group's gait prior.
    pub robots: Vec<String>,
    /// Simulated seconds of standing (the last second is averaged).
    pub stand_seconds: f64,
    /// Simulated seconds of the trot.
    pub trot_seconds: f64,
    /// Training-grid levels the trot walks on (obstacles removed; level 0 is flat).
    pub trot_levels: Vec<u32>,
    /// Trots per robot and level, each on its own subfield from its own corner.
    pub trot_trials: u64,
    pub variants: Vec<Variant>,
}

/// One setting of the simulation.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    pub name: String,
    /// Overrides on the experiment, as `--set` takes them (`simulation.solver_iterations=1`).
    pub set: Vec<String>,
}

impl Validate for PhysicsSweep {
    fn validate(&self, v: &mut Validator) {
        v.positive("speed_seconds", self.speed_seconds, "s");
        v.positive("stand_seconds", self.stand_seconds, "s");
        v.positive("trot_seconds", self.trot_seconds, "s");
        v.field("trot_trials", |v| v.ensure(self.trot_trials >= 1, || "walk at least one trial".into()));
        v.field("variants", |v| v.ensure(!self.variants.is_empty(), || "name at least one variant".into()));
        v.field("robots", |v| v.ensure(!self.robots.is_empty(), || "name at least one quadruped".into()));
    }
}

#[derive(Debug, Serialize)]
struct RobotRow {
    robot: String,
    stand: StandReport,
    trot: Vec<TrotReport>,
}

#[derive(Debug, Serialize)]
struct VariantRow {
    variant: String,
    set: Vec<String>,
    speed_robot: String,
    control_step_cpu_us: f64,
    control_steps_per_cpu_s: f64,
    physics_dt_s: f64,
    decimation: u32,
    robots: Vec<RobotRow>,
}

pub fn bench_physics(project: &Project, sweep_path: &Path, only: &[String], json: bool) -> Result<ExitCode, CliError> {
    let sweep: PhysicsSweep = project.read(sweep_path)?.parse_validated()?;
    let experiment = experiment_path(project, &sweep.experiment)?;
    let mut rows = Vec::new();
    for variant in sweep.variants.iter().filter(|v| only.is_empty() || only.contains(&v.name)) {
        let request = OverrideRequest::from_process(sweep.profile.clone(), variant.set.clone());
        let resolved = resolve_experiment(project, &experiment, &request)?;
        let settings = &resolved.settings;
        let EnvironmentFile::TrainingGrid(grid) = &resolved.environments[&settings.experts.grid] else {
            return Err(CliError::Usage(format!("{}: the experts' grid is not a TrainingGrid", sweep.experiment)));
        };
        let speed_model = load_robot_model(project, &sweep.speed_robot)?.1;
        let timing = bench_run(&speed_model, &settings.simulation, BenchScene::Plane, 1, 1, sweep.speed_seconds);
        let mut robot_rows = Vec::new();
        for reference in &sweep.robots {
            let (file, model) = load_robot_model(project, reference)?;
            if model.kind != xnav_core::config::robot::RobotKind::Quadruped {
                return Err(CliError::Usage(format!(
                    "{}: robots: {reference} is wheeled; the sweep stands and walks quadrupeds",
                    sweep_path.display()
                )));
            }
            let group = xnav_learn::trials::group_of_model(&model);
            let standing = stand(&model, &settings.simulation, sweep.stand_seconds);
            let walks = sweep
                .trot_levels
                .iter()
                .flat_map(|&level| (0..sweep.trot_trials).map(move |trial| (level, trial)))
                .map(|(level, trial)| trot(settings, grid, group, &file, &model, level, sweep.trot_seconds, trial))
                .collect();
            robot_rows.push(RobotRow { robot: model.name.clone(), stand: standing, trot: walks });
        }
        let row = VariantRow {
            variant: variant.name.clone(),
            set: variant.set.clone(),
            speed_robot: speed_model.name.clone(),
            control_step_cpu_us: 1e6 / timing.control_steps_per_cpu_s,
            control_steps_per_cpu_s: timing.control_steps_per_cpu_s,
            physics_dt_s: settings.simulation.physics_dt,
            decimation: settings.simulation.decimation,
            robots: robot_rows,
        };
        if !json {
            eprintln!("{}: {:.0} µs per control step", row.variant, row.control_step_cpu_us);
        }
        rows.push(row);
    }
    if json {
        #[derive(Serialize)]
        struct Report<'a> {
            sweep: String,
            description: &'a str,
            variants: &'a [VariantRow],
        }
        println!(
            "{}",
            serde_json::to_string(&Report {
                sweep: sweep_path.display().to_string(),
                description: &sweep.description,
                variants: &rows
            })
            .expect("serializes")
        );
    } else {
        println!("{}: {}\n", sweep_path.display(), sweep.description);
        print!("{}", markdown(&rows, &sweep.trot_levels, sweep.trot_seconds, sweep.trot_trials));
    }
    Ok(ExitCode::SUCCESS)
}

fn markdown(rows: &[VariantRow], levels: &[u32], trot_seconds: f64, trials: u64) -> String {
    let mut out = String::from(
        "| variant | µs per control step | robot | trunk start → end (m) | \\|q − q*\\| (rad) | \\|q̇\\| (rad/s) |",
    );
    for level in levels {
        out += &format!(" trot level {level}: m/s, falls of {trials} ({trot_seconds} s) |");
    }
    out += "\n|---|---:|---|---|---:|---:|";
    out += &"---|".repeat(levels.len());
    out += "\n";
    for row in rows {
        for (i, r) in row.robots.iter().enumerate() {
            let (name, cost) = if i == 0 {
                (row.variant.as_str(), format!("{:.0}", row.control_step_cpu_us))
            } else {
                ("", String::new())
            };
            let s = &r.stand;
            let standing = if s.fell {
                format!("{:.3} → {:.3}, falls", s.start_height_m, s.end_height_m)
            } else {
                format!("{:.3} → {:.3}", s.start_height_m, s.end_height_m)
            };
            out += &format!(
                "| {name} | {cost} | {} | {standing} | {:.3} | {:.3} |",
                r.robot, s.mean_joint_error_rad, s.mean_joint_speed_radps
            );
            for level in levels {
                let walks: Vec<&TrotReport> = r.trot.iter().filter(|t| t.level == *level).collect();
                let speed = walks.iter().map(|t| t.forward_speed_mps).sum::<f64>() / walks.len().max(1) as f64;
                let falls = walks.iter().filter(|t| t.fell || t.diverged).count();
                out += &format!(" {speed:.2}, {falls} |");
            }
            out += "\n";
        }
    }
    out
}
