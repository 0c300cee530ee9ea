//! `xnav-bench evaluate POLICY_DIR --robot FILE`: one committed student on one robot, without
//! retraining anything. It writes an experiment file of its own,
//! `results/evaluate_<method>_<robot>/evaluate_<method>_<robot>.ron`, for the shipped pipeline
//! with the policy's seed, and runs it with the policy's profile. The experts, demonstrations and
//! policy are reused by key, so only the evaluation and the report run. If the key of the
//! committed policy is not the one that experiment gives, the command refuses before running
//! anything.

use std::path::{Path, PathBuf};

use xnav_core::config::Project;

use crate::error::RunError;
use crate::jobs::Decision;
use crate::request::{ExperimentRequest, RunRequest};
use crate::runner::{RunOutcome, run};

/// One student evaluated on one robot.
#[derive(Debug, Clone)]
pub struct EvaluateRequest {
    /// The student's folder: `results/policies/<profile>/<method>` (or its `policy/`).
    pub policy: PathBuf,
    /// The robot: a file's path or a name in `robots/`.
    pub robot: String,
    /// Trials [default: the profile's `eval.trials_per_robot`].
    pub trials: Option<u32>,
    /// The evaluation suite [default: `eval_suite`].
    pub suite: Option<String>,
    /// Threads [default: all cores].
    pub threads: Option<usize>,
}

/// Runs `request`; returns the run's outcome (its table and folder).
pub fn evaluate_policy(project: &Project, request: &EvaluateRequest) -> Result<RunOutcome, RunError> {
    let dir = if request.policy.file_name().is_some_and(|n| n == "policy") {
        request.policy.parent().map(Path::to_path_buf).unwrap_or_default()
    } else {
        request.policy.clone()
    };
    let method = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
    // A student's folder is <results>/policies/<profile>/<method>.
    let results = dir.parent().and_then(Path::parent).and_then(Path::parent).map(Path::to_path_buf);
    let results = match results {
        Some(r)
            if dir.join("policy").join("policy.json").is_file()
                && dir.parent().and_then(Path::parent).is_some_and(|p| p.ends_with("policies")) =>
        {
            r
        }
        _ => {
            return Err(RunError::Usage(format!(
                "{}: not a trained student's folder (results/policies/<profile>/<method> with policy/policy.json)",
                request.policy.display()
            )));
        }
    };
    let trained = crate::setup::read_resolved(&dir.join("resolved.ron"))?;
    let (robot_name, _, _) = crate::setup::load_robot(project, &request.robot)?;
    let robot_path = if Path::new(&request.robot).is_file() {
        std::fs::canonicalize(&request.robot)
            .map_err(|error| RunError::Io { path: request.robot.clone().into(), error })?
    } else {
        project.path_of(xnav_core::config::Catalog::Robots, &request.robot, Path::new(""))
    };
    let name = format!("evaluate_{method}_{robot_name}");
    let experiment_dir = results.join(&name);
    let experiment_file = experiment_dir.join(format!("{name}.ron"));
    std::fs::create_dir_all(&experiment_dir).map_err(|error| RunError::Io { path: experiment_dir.clone(), error })?;
    // The robot as the experiment names it: relative to the experiment's folder.
    let robot_path = std::fs::canonicalize(&experiment_dir)
        .ok()
        .and_then(|base| std::fs::canonicalize(&robot_path).ok().map(|target| relative(&base, &target)))
        .unwrap_or(robot_path);
    let eval = &trained.settings.eval;
    let text = format!(
        "// Written by `xnav-bench evaluate`: the committed {method} on {robot_name}.\n\
         Experiment(\n  description: \"{method} on {robot_name}\",\n  pipeline: \"xnav\",\n  seed: {seed},\n  eval: \
         (\n    \
         suite: {suite:?},\n    methods: [{method:?}],\n    robots: [{robot:?}],\n    trials_per_robot: {trials},\n    \
         max_steps: {max_steps},\n    success_radius: {radius:?},\n    quadruped_gains: {gains:?},\n    quadruped_stance: {stance:?},\n  ),\n)\n",
        seed = trained.settings.seed,
        suite = request.suite.clone().unwrap_or_else(|| "eval_suite".into()),
        robot = robot_path.to_string_lossy(),
        trials = eval.trials_per_robot,
        max_steps = eval.max_steps,
        radius = eval.success_radius,
        gains = eval.quadruped_gains,
        stance = eval.quadruped_stance,
    );
    xnav_core::fsutil::write_atomic(&experiment_file, text.as_bytes())
        .map_err(|error| RunError::Io { path: experiment_file.clone(), error })?;
    let mut set = Vec::new();
    if let Some(trials) = request.trials {
        set.push(format!("eval.trials_per_robot={trials}"));
    }
    let run_request = |dry_run| RunRequest {
        experiment: ExperimentRequest {
            experiment: experiment_file.to_string_lossy().to_string(),
            profile: trained.profile.clone(),
            set: set.clone(),
        },
        dry_run,
        threads: request.threads,
        results: Some(results.clone()),
        ..RunRequest::default()
    };
    if let RunOutcome::Planned(jobs) = run(project, &run_request(true))? {
        let training: Vec<String> = jobs
            .iter()
            .filter(|j| !j.id.starts_with("evaluate/") && j.id != "report" && j.decision != Decision::Reuse)
            .map(|j| format!("{} ({:?})", j.id, j.decision))
            .collect();
        if !training.is_empty() {
            return Err(RunError::Usage(format!(
                "{}: evaluating it here would train {}: the policy was not trained under the shipped pipeline's \
                 settings for profile {}; run an experiment instead",
                dir.display(),
                training.join(", "),
                trained.profile.as_deref().unwrap_or("paper")
            )));
        }
    }
    run(project, &run_request(false))
}

/// `target` relative to the folder `base` (both absolute).
fn relative(base: &Path, target: &Path) -> PathBuf {
    let (b, t): (Vec<_>, Vec<_>) = (base.components().collect(), target.components().collect());
    let common = b.iter().zip(&t).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}
