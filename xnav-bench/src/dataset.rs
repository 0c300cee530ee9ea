//! `dataset …`: a demonstration dataset's contents, and how students respond to its inputs.

use std::process::ExitCode;

use xnav_learn::student::policy::load_policy;

use crate::cli::DatasetCommand;
use crate::error::CliError;

pub fn dataset(command: &DatasetCommand) -> Result<ExitCode, CliError> {
    match command {
        DatasetCommand::Info { file, json } => {
            let info = xnav_data::demos::info(file)?;
            if *json {
                println!("{}", serde_json::to_string(&info).expect("serializes"));
                return Ok(ExitCode::SUCCESS);
            }
            println!(
                "{}: {} rows, {} episodes ({} successful)",
                info.file, info.rows, info.episodes, info.successful_episodes
            );
            for e in &info.experts {
                println!(
                    "  expert {:<10} level {} kept {:>5} of {:>6} run ({} successful), {} steps, checkpoint {}",
                    e.expert_id, e.level, e.kept, e.episodes_run, e.successes, e.steps, e.checkpoint_hash
                );
            }
            println!("  {:<16} {:>4} {:>10} {:>10} {:>10} {:>10}", "slice", "len", "mean", "std", "min", "max");
            for s in &info.slices {
                println!(
                    "  {:<16} {:>4} {:>10.4} {:>10.4} {:>10.4} {:>10.4}",
                    s.name, s.len, s.mean, s.std, s.min, s.max
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        DatasetCommand::Sensitivity { file, students, windows, json } => {
            let meta = xnav_data::demos::read_meta(file)?;
            // The dataset's own slices are the layout its students were trained on.
            let terms: Vec<(&'static str, usize)> =
                meta.observation_slices.iter().map(|s| (&*Box::leak(s.name.clone().into_boxed_str()), s.len)).collect();
            let layout = xnav_core::task::layout::Layout::from_terms(&terms);
            let (set, _) = xnav_data::demos::read(file, &layout)?;
            let device = xnav_learn::device::device("flex")?;
            let mut rows = Vec::new();
            if !json {
                println!(
                    "mean squared change of the executed action, {windows} windows per group of {}",
                    file.display()
                );
                println!(
                    "  {:<12} {:<10} {:>12} {:>12} {:>12} {:>12} {:>12}",
                    "student", "group", "vs demo", "goal +45°", "history", "laser", "gait clock"
                );
            }
            for dir in students {
                let method = dir.file_name().and_then(|n| n.to_str()).unwrap_or("student").to_string();
                let mut policy = load_policy(&method, &dir.join("policy"), &layout, None, &device)?;
                for group in xnav_core::config::robot::RobotGroup::ALL {
                    let Some(s) =
                        xnav_learn::student::sensitivity::sensitivity(&set, policy.as_mut(), group, *windows, 7)
                    else {
                        continue;
                    };
                    if !json {
                        let clock = s.gait_clock_replaced.map_or("–".to_string(), |c| format!("{c:.5}"));
                        println!(
                            "  {:<12} {:<10} {:>12.5} {:>12.5} {:>12.5} {:>12.5} {:>12}",
                            method,
                            s.group,
                            s.error_to_demonstration,
                            s.goal_turned_45_deg,
                            s.history_replaced,
                            s.laser_replaced,
                            clock
                        );
                    }
                    rows.push(serde_json::json!({ "student": method, "folder": dir, "sensitivity": s }));
                }
            }
            if *json {
                println!("{}", serde_json::json!({ "dataset": file, "windows_per_group": windows, "rows": rows }));
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
