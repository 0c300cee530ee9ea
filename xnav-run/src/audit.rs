//! `verify RUN_DIR --rerun K`: a reproduction audit. K committed evaluation cells, chosen at
//! random from a seed, are evaluated again with the current code into a scratch folder, from the
//! run's own `resolved.ron` and the committed experts and policies; every trial that differs from
//! its committed record is reported field by field.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use xnav_core::config::{Catalog, Project};
use xnav_core::metrics::TrialRecord;
use xnav_core::rng::Rng;

use crate::artifacts::read_status;
use crate::error::RunError;
use crate::evaluate::{Context, evaluate};
use crate::jobs::JobKind;
use crate::plan::{file_stem, plan};
use crate::request::ExperimentRequest;
use crate::setup::profile_name;

/// One field of one trial that a rerun gives differently.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TrialDifference {
    /// `method/robot`.
    pub cell: String,
    /// The trial.
    pub trial: u32,
    /// The field (`path_m`, `success`, …).
    pub field: String,
    /// Its committed value.
    pub committed: String,
    /// Its value now.
    pub rerun: String,
}

/// What the audit did.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RerunReport {
    /// The run audited.
    pub run_dir: PathBuf,
    /// The cells evaluated again (`method/robot`).
    pub cells: Vec<String>,
    /// Trials compared.
    pub trials: usize,
    /// Every difference.
    pub differences: Vec<TrialDifference>,
    /// Cells whose committed status was made under other settings than the run's plan now, and
    /// cells of the table (`layout.json`) that the run's plan does not make.
    pub stale_cells: Vec<String>,
    /// Whether every rerun trial equals its committed record.
    pub ok: bool,
}

/// The fields of a trial record that a rerun must reproduce (`wall_s` is a time, not a result).
fn fields(r: &TrialRecord) -> Vec<(&'static str, String)> {
    vec![
        ("experiment", r.experiment.clone()),
        ("method", r.method.clone()),
        ("robot", r.robot.clone()),
        ("seed", r.seed.to_string()),
        ("environment", r.environment.to_string()),
        ("level", r.level.to_string()),
        ("success", r.success.to_string()),
        ("geodesic_m", format!("{:?}", r.geodesic_m)),
        ("path_m", format!("{:?}", r.path_m)),
        ("steps", r.steps.to_string()),
        ("collisions", r.collisions.to_string()),
        ("final_distance_m", format!("{:?}", r.final_distance_m)),
        ("termination", r.termination.clone()),
        ("failure", r.failure.clone()),
    ]
}

/// Evaluates `count` cells of the run in `run_dir` again (chosen from `seed`) into `scratch`,
/// and compares their trials with the committed ones.
pub fn rerun_cells(
    project: &Project,
    run_dir: &Path,
    count: usize,
    seed: u64,
    threads: usize,
    scratch: &Path,
) -> Result<RerunReport, RunError> {
    let resolved = crate::setup::read_resolved(&run_dir.join("resolved.ron"))?;
    // A run folder is results/<experiment>/<students>.
    let results = run_dir.parent().and_then(Path::parent).map(Path::to_path_buf).ok_or_else(|| {
        RunError::Usage(format!("{}: not a run folder (results/<experiment>/<profile>)", run_dir.display()))
    })?;
    let profile = profile_name(&resolved);
    let jobs = plan(&resolved, &results, &profile)?.jobs;
    let mut stale_cells = Vec::new();
    let mut cells: Vec<(String, String)> = Vec::new();
    for job in &jobs {
        if let JobKind::Evaluate { method, robot } = &job.kind {
            match read_status(&job.status_path) {
                Some(s) if s.finished && s.key == job.key => cells.push((method.clone(), robot.clone())),
                Some(_) => stale_cells.push(format!("{method}/{robot}")),
                None => {}
            }
        }
    }
    // The table's cells (layout.json) that the run's plan at HEAD does not make: a later run with
    // fewer methods or robots rewrote resolved.ron, but the table still shows them.
    if let Ok(text) = std::fs::read_to_string(run_dir.join("layout.json"))
        && let Ok(layout) = serde_json::from_str::<serde_json::Value>(&text)
        && let Some(keys) = layout.get("cell_keys").and_then(|k| k.as_object())
    {
        for cell in keys.keys() {
            let planned = jobs.iter().any(|j| j.id == format!("evaluate/{cell}"));
            if !planned && !stale_cells.contains(cell) {
                stale_cells.push(cell.clone());
            }
        }
    }
    if cells.is_empty() {
        return Err(RunError::Usage(format!("{}: no finished evaluation cell to rerun", run_dir.display())));
    }
    let mut rng = Rng::new(seed);
    for i in (1..cells.len()).rev() {
        cells.swap(i, rng.below((i + 1) as u64) as usize);
    }
    cells.truncate(count.max(1));
    cells.sort();
    let _ = std::fs::remove_dir_all(scratch);
    let request = ExperimentRequest {
        experiment: resolved.experiment.clone(),
        profile: resolved.profile.clone(),
        set: Vec::new(),
    };
    let ctx = Context {
        project,
        resolved: &resolved,
        experiment: &request,
        experiment_dir: project.folder(Catalog::Experiments),
        results: results.clone(),
        profile: profile.clone(),
        run_dir: scratch.to_path_buf(),
        threads,
        training: Mutex::new(()),
    };
    let mut differences = Vec::new();
    let mut trials = 0;
    for (method, robot) in &cells {
        evaluate(&ctx, method, robot)?;
        let file =
            |root: &Path| root.join("trials").join(file_stem(method)).join(format!("{}.parquet", file_stem(robot)));
        let committed = xnav_data::trials::read(&file(run_dir))?;
        let now = xnav_data::trials::read(&file(scratch))?;
        let cell = format!("{method}/{robot}");
        if committed.len() != now.len() {
            differences.push(TrialDifference {
                cell: cell.clone(),
                trial: 0,
                field: "trials".into(),
                committed: committed.len().to_string(),
                rerun: now.len().to_string(),
            });
        }
        for (a, b) in committed.iter().zip(&now) {
            trials += 1;
            for ((field, x), (_, y)) in fields(a).into_iter().zip(fields(b)) {
                if x != y {
                    differences.push(TrialDifference {
                        cell: cell.clone(),
                        trial: a.trial,
                        field: field.into(),
                        committed: x,
                        rerun: y,
                    });
                }
            }
        }
    }
    let ok = differences.is_empty() && stale_cells.is_empty();
    Ok(RerunReport {
        run_dir: run_dir.to_path_buf(),
        cells: cells.iter().map(|(m, r)| format!("{m}/{r}")).collect(),
        trials,
        differences,
        stale_cells,
        ok,
    })
}
