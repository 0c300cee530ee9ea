//! An experiment expanded into its job graph: train each expert → collect the demonstrations →
//! train each method → evaluate each method on each robot → report. Each job is keyed by a hash
//! of everything it reads, so a changed setting changes only the keys of the jobs that read it
//! and of the jobs after them.
//!
//! Experts, demonstrations and policies are shared by every experiment of a profile
//! (`results/{experts,demos,policies}/<profile>/`); trials, tables, pictures and the manifest of
//! an experiment are in `results/<experiment>/<profile>/`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::collections::BTreeMap;

use xnav_core::config::environment::{EnvironmentFile, EvalSuite, HouseSuite, TrainingGrid};
use xnav_core::config::experiment::OnPolicy;
use xnav_core::config::method::Method;
use xnav_core::config::robot::{RobotGroup, RobotKind};
use xnav_core::config::{Catalog, Project, ResolvedExperiment};
use xnav_core::fsutil::write_atomic;

use crate::error::RunError;
use crate::jobs::{Job, JobKind};

fn key_of(parts: Value) -> String {
    let mut hash = xnav_core::fsutil::Fnv1a::new();
    hash.update(parts.to_string().as_bytes());
    hash.hex()
}

/// An on-policy job's key: the key of everything but its number of rounds, then that number.
pub(crate) fn on_policy_key(rounds_free: &str, rounds: usize) -> String {
    format!("{rounds_free}.rounds_{rounds}")
}

/// Whether two on-policy keys differ in their number of rounds only.
pub(crate) fn same_but_rounds(a: &str, b: &str) -> bool {
    let prefix = |k: &str| k.split_once(".rounds_").map(|(p, _)| p.to_string());
    prefix(a).is_some() && prefix(a) == prefix(b)
}

fn to_value<T: Serialize>(t: &T) -> Value {
    serde_json::to_value(t).expect("serializes")
}

/// Where an experiment's trials run.
pub enum Suite {
    /// Obstacle fields (Tables III and V).
    Fields(EvalSuite),
    /// Houses (Table IV).
    Houses(HouseSuite),
}

/// The experiment's suite, the grid its trial environments are made with (the suite's for an
/// obstacle-field suite, the experts' otherwise), and what of them a trial reads (for keys).
pub fn suite_of(resolved: &ResolvedExperiment) -> Result<(Suite, TrainingGrid, Value), RunError> {
    let name = &resolved.settings.eval.suite;
    let grid_named = |g: &str| match resolved.environments.get(g) {
        Some(EnvironmentFile::TrainingGrid(grid)) => Ok(grid.clone()),
        _ => Err(RunError::Usage(format!("{g:?} is not a TrainingGrid"))),
    };
    match resolved.environments.get(name) {
        Some(EnvironmentFile::EvalSuite(s)) => {
            let grid = grid_named(&s.grid)?;
            let key = json!({ "suite": to_value(s), "grid": to_value(&grid) });
            Ok((Suite::Fields(s.clone()), grid, key))
        }
        Some(EnvironmentFile::HouseSuite(s)) => {
            let grid = grid_named(&resolved.settings.experts.grid)?;
            let houses: Vec<Value> = s.houses.iter().map(|h| to_value(&resolved.environments[h])).collect();
            let key = json!({ "suite": to_value(s), "houses": houses });
            Ok((Suite::Houses(s.clone()), grid, key))
        }
        _ => Err(RunError::Usage(format!("eval.suite {name:?} is not an EvalSuite or HouseSuite"))),
    }
}

/// The unified space as an expert's key sees it: the gait clock, the students' actions on the
/// gait prior and how the laser reads what is too close concern students only, so changing them
/// retrains no expert and re-runs no reference row.
fn unified_for_experts(unified: &xnav_core::config::experiment::UnifiedSpace) -> Value {
    use xnav_core::config::experiment::{LaserScan, TooClose, UnifiedSpace};
    let mut value =
        to_value(&UnifiedSpace { laser: LaserScan { too_close: TooClose::NoReturn, ..unified.laser }, ..*unified });
    // The students' options are not the experts' business; leaving them out keeps the keys of
    // experts trained before `config show` printed them.
    if let Some(fields) = value.as_object_mut() {
        fields.remove("gait_clock");
        fields.remove("actions_on_gait_prior");
    }
    value
}

/// The key of `group`'s locomotion training under `resolved`: what that training reads (its
/// section with the group's own regularizers, the physics, the seed, the template and the
/// grid, the experts' reward scaling and terminations), and nothing of the other groups. `None`
/// where the configuration trains no locomotion policy for the group.
pub(crate) fn locomotion_key(resolved: &ResolvedExperiment, group: RobotGroup) -> Option<String> {
    let s = &resolved.settings;
    let locomotion = s.locomotion.as_ref().filter(|l| l.groups.contains(&group))?;
    let spec = s.experts.groups.iter().find(|g| g.group == group)?;
    let mut section = to_value(locomotion.as_ref());
    if let Some(fields) = section.as_object_mut() {
        for own in ["groups", "regularizers_by_group", "simulation"] {
            fields.remove(own);
        }
        fields.insert("regularizers".into(), to_value(&locomotion.regularizers_of(group)));
    }
    Some(key_of(json!({
        "stage": "locomotion",
        "seed": s.seed,
        "locomotion": section,
        "simulation": to_value(&locomotion.simulation.unwrap_or(s.simulation)),
        "scale_by_dt": s.experts.rewards.scale_by_dt,
        "terminations": to_value(&s.experts.terminations),
        "template": to_value(&resolved.robots.get(&spec.template)?),
        "grid": to_value(resolved.environments.get(&s.experts.grid)?),
    })))
}

/// A run's job graph and its folder.
pub struct Plan {
    /// The jobs in an order where each comes after those it needs; the report is last.
    pub jobs: Vec<Job>,
    /// `results/<experiment>/<profile>/`.
    pub run_dir: PathBuf,
}

/// The job graph of `resolved` under `results` for `profile`: experts, demonstrations and
/// policies shared by the profile's experiments, then this experiment's cells and report. Only
/// the jobs the report needs are kept.
pub fn plan(resolved: &ResolvedExperiment, results: &Path, profile: &str) -> Result<Plan, RunError> {
    let s = &resolved.settings;
    let students = s.distillation.students_folder(profile);
    let run_dir = results.join(&resolved.experiment).join(&students);
    let mut jobs: Vec<Job> = Vec::new();
    // The locomotion policies, before the experts and rows that walk on them.
    let mut locomotion_jobs: BTreeMap<RobotGroup, usize> = BTreeMap::new();
    for &group in s.locomotion.as_ref().map_or(&[][..], |l| &l.groups[..]) {
        let Some(key) = locomotion_key(resolved, group) else { continue };
        locomotion_jobs.insert(group, jobs.len());
        jobs.push(Job {
            id: format!("locomotion/{}", group.snake_name()),
            kind: JobKind::Locomotion(group),
            key,
            deps: Vec::new(),
            status_path: crate::locomotion::locomotion_policy_dir(results, profile, group).with_file_name("job.json"),
        });
    }
    let walking_on = |group: RobotGroup, jobs: &[Job]| {
        locomotion_jobs.get(&group).map(|&j| (j, jobs[j].key.clone())).ok_or_else(|| {
            RunError::Usage(format!(
                "{} walks on learned locomotion, and the `locomotion` section trains no policy for it",
                group.snake_name()
            ))
        })
    };
    let mut experts = Vec::new();
    for spec in &s.experts.groups {
        // Only what this group trains with: another group's PPO overrides do not touch it.
        let mut experts_value = to_value(&s.experts);
        experts_value["groups"] = json!([to_value(spec)]);
        experts_value["ppo"] = to_value(&s.experts.ppo.for_group(spec.group));
        let mut parts = json!({
            "stage": "expert",
            "seed": s.seed,
            "simulation": to_value(&s.simulation),
            "unified": unified_for_experts(&s.unified),
            "experts": experts_value,
            "template": to_value(&resolved.robots[&spec.template]),
            "grid": to_value(&resolved.environments[&s.experts.grid]),
        });
        // An expert on learned locomotion learns on the locomotion policy under it; a key
        // without it is unchanged.
        let mut deps = Vec::new();
        if spec.learned_locomotion.is_some() {
            let (job, key) = walking_on(spec.group, &jobs)?;
            parts["locomotion"] = json!({ "settings": to_value(&s.locomotion), "policy": key });
            deps.push(job);
        }
        let key = key_of(parts);
        let name = spec.group.snake_name();
        experts.push(jobs.len());
        jobs.push(Job {
            id: format!("expert/{name}"),
            kind: JobKind::Expert(spec.group),
            key,
            deps,
            status_path: results.join("experts").join(profile).join(name).join("job.json"),
        });
    }
    let demos_key = key_of(json!({
        "stage": "demonstrations",
        "experts": experts.iter().map(|&i| jobs[i].key.clone()).collect::<Vec<_>>(),
        "demonstrations": to_value(&s.demonstrations),
        "unified": to_value(&s.unified),
    }));
    let demos = jobs.len();
    jobs.push(Job {
        id: "demonstrations".into(),
        kind: JobKind::Demonstrations,
        key: demos_key,
        deps: experts.clone(),
        status_path: results.join("demos").join(profile).join("job.json"),
    });

    // Policies: the evaluated methods and their teachers, teachers first.
    let mut policy_jobs: std::collections::BTreeMap<String, usize> = Default::default();
    let mut order: Vec<String> = Vec::new();
    for m in s.eval.methods.iter().filter(|m| !resolved.methods[*m].is_reference()) {
        let m = resolved.shared_policies.get(m).unwrap_or(m);
        if let Some(teacher) = resolved.methods[m].teacher()
            && !order.iter().any(|o| o == teacher)
        {
            order.push(teacher.to_string());
        }
        if !order.iter().any(|o| o == m) {
            order.push(m.clone());
        }
    }
    for m in &order {
        let method = &resolved.methods[m];
        let mut deps = vec![demos];
        let teacher_key = method.teacher().map(|t| {
            let j = policy_jobs[t];
            deps.push(j);
            jobs[j].key.clone()
        });
        let key = key_of(json!({
            "stage": "policy",
            "method_name": m,
            "seed": s.seed,
            "demonstrations": jobs[demos].key,
            "distillation": to_value(&s.distillation.for_method(m)),
            "unified": to_value(&s.unified),
            "method": to_value(method),
            "teacher": teacher_key,
        }));
        policy_jobs.insert(m.clone(), jobs.len());
        jobs.push(Job {
            id: format!("policy/{m}"),
            kind: JobKind::Policy(m.clone()),
            key,
            deps,
            status_path: results.join("policies").join(&students).join(m).join("job.json"),
        });
    }

    // On-policy rounds after a policy's training: the method is then evaluated on their policy.
    let mut serving = policy_jobs.clone();
    for m in &order {
        let Some(on_policy) = s.distillation.on_policy_of(m) else { continue };
        let policy = policy_jobs[m];
        // Round k reads only rounds 1..=k, so the key names the rounds apart from the rest:
        // a run asking for more (or fewer) rounds continues from those done.
        let rounds_free = key_of(json!({
            "stage": "on_policy",
            "method_name": m,
            "seed": s.seed,
            "policy": jobs[policy].key,
            "experts": experts.iter().map(|&i| jobs[i].key.clone()).collect::<Vec<_>>(),
            "on_policy": to_value(&OnPolicy { rounds: 0, ..on_policy }),
            "level": to_value(&s.demonstrations.level),
        }));
        let key = on_policy_key(&rounds_free, on_policy.rounds);
        serving.insert(m.clone(), jobs.len());
        jobs.push(Job {
            id: format!("on_policy/{m}"),
            kind: JobKind::OnPolicy(m.clone()),
            key,
            // The rounds train on the demonstrations' dataset as well as their own episodes.
            deps: [policy, demos].into_iter().chain(experts.iter().copied()).collect(),
            status_path: results
                .join("policies")
                .join(&students)
                .join(m)
                .join(crate::students::ON_POLICY_FOLDER)
                .join("job.json"),
        });
    }

    // A configuration narrowed to a shared job (`setup::narrowed_to`) evaluates nothing and
    // names no suite.
    let suite_key =
        if s.eval.methods.is_empty() || s.eval.robots.is_empty() { Value::Null } else { suite_of(resolved)?.2 };
    let mut evals = Vec::new();
    for m in &s.eval.methods {
        let method = &resolved.methods[m];
        // A reference row acts through the experts' gait priors and controller; the Expert row
        // also through their policies (any group's: a robot's group is known once it is built).
        let (policy_key, deps) = match method {
            Method::Planner(planner) => {
                let mut key = json!({ "planner": to_value(method), "experts": to_value(&s.experts) });
                // A Planner on learned locomotion reads the locomotion policies it walks on.
                let mut deps = Vec::new();
                if let Some(walking) = &planner.learned_locomotion {
                    let mut policies = Vec::new();
                    for &group in &walking.groups {
                        let (job, key) = walking_on(group, &jobs)?;
                        policies.push(json!({ "group": group.snake_name(), "policy": key }));
                        deps.push(job);
                    }
                    key["locomotion"] = json!({ "settings": to_value(&s.locomotion), "policies": policies });
                }
                (key, deps)
            }
            Method::Expert(_) => (
                json!({
                    "expert": to_value(method),
                    "experts": experts.iter().map(|&i| jobs[i].key.clone()).collect::<Vec<_>>(),
                }),
                experts.clone(),
            ),
            _ => match resolved.shared_policies.get(m) {
                // Another method's weights with this method's inference.
                Some(base) => {
                    (json!({ "policy": jobs[serving[base]].key, "method": to_value(method) }), vec![serving[base]])
                }
                None => (json!(jobs[serving[m]].key), vec![serving[m]]),
            },
        };
        for r in &s.eval.robots {
            let mut parts = json!({
                "stage": "evaluate",
                "experiment": resolved.experiment,
                "seed": s.seed,
                "policy": policy_key,
                "trials": s.eval.trials_per_robot,
                "max_steps": s.eval.max_steps,
                "success_radius": s.eval.success_radius,
                "stuck": to_value(&s.eval.stuck),
                "worlds": suite_key,
                "simulation": to_value(&s.simulation),
                "unified": if method.is_reference() { unified_for_experts(&s.unified) } else { to_value(&s.unified) },
                "robot": r,
                "robot_file": to_value(&resolved.robots[r]),
            });
            // A quadruped's trial gains and stance may come from the templates; a wheeled
            // robot's key stays as it was before those rules existed.
            if resolved.robots[r].kind() == RobotKind::Quadruped {
                let templates: Vec<Value> =
                    s.experts.groups.iter().map(|g| to_value(&resolved.robots[&g.template])).collect();
                parts["quadruped_gains"] = json!({ "rule": to_value(&s.eval.quadruped_gains), "templates": templates });
                parts["quadruped_stance"] = to_value(&s.eval.quadruped_stance);
            }
            let key = key_of(parts);
            evals.push(jobs.len());
            jobs.push(Job {
                id: format!("evaluate/{m}/{r}"),
                kind: JobKind::Evaluate { method: m.clone(), robot: r.clone() },
                key,
                deps: deps.clone(),
                status_path: run_dir.join("trials").join(file_stem(m)).join(format!("{}.json", file_stem(r))),
            });
        }
    }
    let report_key = key_of(json!({
        "stage": "report",
        "evaluations": evals.iter().map(|&i| jobs[i].key.clone()).collect::<Vec<_>>(),
        "description": s.description,
    }));
    jobs.push(Job {
        id: "report".into(),
        kind: JobKind::Report,
        key: report_key,
        deps: evals,
        status_path: run_dir.join("tables").join("job.json"),
    });
    Ok(Plan { jobs: needed_by_report(jobs), run_dir })
}

/// The jobs the report (the last job) depends on, directly or not, in their order: a table of
/// reference rows alone needs the experts but no demonstrations.
fn needed_by_report(jobs: Vec<Job>) -> Vec<Job> {
    let mut needed = vec![false; jobs.len()];
    let mut stack = vec![jobs.len() - 1];
    while let Some(j) = stack.pop() {
        if !std::mem::replace(&mut needed[j], true) {
            stack.extend(&jobs[j].deps);
        }
    }
    let mut new_index = vec![usize::MAX; jobs.len()];
    let mut kept = Vec::new();
    for (old, mut job) in jobs.into_iter().enumerate() {
        if needed[old] {
            new_index[old] = kept.len();
            job.deps = job.deps.iter().map(|&d| new_index[d]).collect();
            kept.push(job);
        }
    }
    kept
}

/// A file name for a robot or method: a name as it is (`go2`), a path to a RON file with its
/// separators and dots as underscores (`../robots/urdf/go2.ron` → `robots_urdf_go2`), so a
/// robot named by path never writes outside the run's folders.
pub(crate) fn file_stem(name: &str) -> String {
    let name = name.strip_suffix(".ron").unwrap_or(name);
    let stem: String = name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
    let stem = stem.trim_matches('_').to_string();
    if stem.is_empty() { "robot".into() } else { stem }
}

/// The folder of a robot's RON file (its URDF path is relative to it): a robot named by path is
/// found from the experiment's folder, as resolution found it, wherever the experiment lives.
pub(crate) fn robot_dir(project: &Project, experiment_dir: &Path, robot: &str) -> PathBuf {
    let path = project.path_of(Catalog::Robots, robot, experiment_dir);
    path.parent().map(Path::to_path_buf).unwrap_or_else(|| project.root.join("robots"))
}

/// What `report` needs to rebuild the tables from the trial records alone.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct RunLayout {
    pub table: String,
    pub title: String,
    pub methods: Vec<(String, String)>,
    /// Reference rows (Planner, Expert), below the methods and out of rankings.
    #[serde(default)]
    pub references: Vec<(String, String)>,
    pub robots: Vec<(String, String)>,
    /// The key each cell's evaluation carries in this run (`"method/robot"` → key): a trial
    /// record left from other settings is not one of this run's cells. Absent in runs written
    /// before it existed, whose cells are not checked.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub cell_keys: BTreeMap<String, String>,
}

/// A method's name in the tables: its display name, and its on-policy rounds where it has them
/// (those of the method whose weights it shares), since they change its data.
fn table_name(resolved: &ResolvedExperiment, method: &str) -> String {
    let name = resolved.methods[method].display_name();
    let trained_as = resolved.shared_policies.get(method).map_or(method, String::as_str);
    match resolved.settings.distillation.on_policy_of(trained_as) {
        Some(OnPolicy { rounds: 1, .. }) => format!("{name} + 1 on-policy round"),
        Some(OnPolicy { rounds, .. }) => format!("{name} + {rounds} on-policy rounds"),
        None => name.to_string(),
    }
}

fn run_layout(resolved: &ResolvedExperiment, jobs: &[Job]) -> RunLayout {
    RunLayout {
        cell_keys: jobs
            .iter()
            .filter_map(|j| j.id.strip_prefix("evaluate/").map(|cell| (cell.to_string(), j.key.clone())))
            .collect(),
        table: resolved.experiment.clone(),
        title: resolved.settings.description.clone(),
        methods: resolved
            .settings
            .eval
            .methods
            .iter()
            .filter(|m| !resolved.methods[*m].is_reference())
            .map(|m| (m.clone(), table_name(resolved, m)))
            .collect(),
        references: resolved
            .settings
            .eval
            .methods
            .iter()
            .filter(|m| resolved.methods[*m].is_reference())
            .map(|m| (m.clone(), resolved.methods[m].display_name().to_string()))
            .collect(),
        robots: resolved
            .settings
            .eval
            .robots
            .iter()
            .map(|r| (r.clone(), resolved.robots[r].display_name().to_string()))
            .collect(),
    }
}

/// The run's configuration and layout, written before its first job.
pub(crate) fn write_run_files(resolved: &ResolvedExperiment, jobs: &[Job], run_dir: &Path) -> Result<(), RunError> {
    std::fs::create_dir_all(run_dir).map_err(|error| RunError::Io { path: run_dir.to_path_buf(), error })?;
    let resolved_path = run_dir.join("resolved.ron");
    write_atomic(&resolved_path, xnav_core::config::to_ron_string(resolved).as_bytes())
        .map_err(|error| RunError::Io { path: resolved_path.clone(), error })?;
    let layout_path = run_dir.join("layout.json");
    write_atomic(
        &layout_path,
        serde_json::to_string_pretty(&run_layout(resolved, jobs)).expect("serializes").as_bytes(),
    )
    .map_err(|error| RunError::Io { path: layout_path.clone(), error })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_stems_stay_inside_their_folder() {
        assert_eq!(file_stem("go2"), "go2");
        assert_eq!(file_stem("xnav_wo_te"), "xnav_wo_te");
        assert_eq!(file_stem("../robots/urdf/go2.ron"), "robots_urdf_go2");
        assert_eq!(file_stem("/abs/my robot.ron"), "abs_my_robot");
        assert_eq!(file_stem("../.ron"), "robot");
    }
}
