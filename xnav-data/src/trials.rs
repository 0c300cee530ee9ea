//! Trial records on disk: one Parquet row per trial (`xnav_core::metrics::TrialRecord`, column
//! for field), written atomically.

use std::io::Cursor;
use std::path::Path;

use polars::prelude::*;

use xnav_core::fsutil::write_atomic;
use xnav_core::metrics::TrialRecord;

use crate::demos::DataError;

fn error(path: &Path, message: impl std::fmt::Display) -> DataError {
    DataError { path: path.to_path_buf(), message: message.to_string() }
}

/// The `failure` of a record read from a file written before the column existed.
pub const UNRECORDED: &str = "unrecorded";

/// Writes `records` to a Parquet file, atomically.
pub fn write(path: &Path, records: &[TrialRecord]) -> Result<(), DataError> {
    let n = records.len();
    let text = |f: fn(&TrialRecord) -> &str| records.iter().map(f).collect::<Vec<&str>>();
    let columns = vec![
        Column::new("experiment".into(), text(|r| &r.experiment)),
        Column::new("method".into(), text(|r| &r.method)),
        Column::new("robot".into(), text(|r| &r.robot)),
        Column::new("trial".into(), records.iter().map(|r| r.trial).collect::<Vec<u32>>()),
        Column::new("seed".into(), records.iter().map(|r| r.seed).collect::<Vec<u64>>()),
        Column::new("environment".into(), records.iter().map(|r| r.environment).collect::<Vec<u32>>()),
        Column::new("level".into(), records.iter().map(|r| r.level).collect::<Vec<u32>>()),
        Column::new("success".into(), records.iter().map(|r| r.success).collect::<Vec<bool>>()),
        Column::new("geodesic_m".into(), records.iter().map(|r| r.geodesic_m).collect::<Vec<f64>>()),
        Column::new("path_m".into(), records.iter().map(|r| r.path_m).collect::<Vec<f64>>()),
        Column::new("steps".into(), records.iter().map(|r| r.steps).collect::<Vec<u32>>()),
        Column::new("collisions".into(), records.iter().map(|r| r.collisions).collect::<Vec<u32>>()),
        Column::new("final_distance_m".into(), records.iter().map(|r| r.final_distance_m).collect::<Vec<f64>>()),
        Column::new("termination".into(), text(|r| &r.termination)),
        Column::new("failure".into(), text(|r| &r.failure)),
        Column::new("wall_s".into(), records.iter().map(|r| r.wall_s).collect::<Vec<f64>>()),
        Column::new("speed_to_goal_mps".into(), records.iter().map(|r| r.speed_to_goal_mps).collect::<Vec<f64>>()),
    ];
    let mut df = DataFrame::new(n, columns).map_err(|e| error(path, e))?;
    let mut bytes = Cursor::new(Vec::new());
    ParquetWriter::new(&mut bytes).finish(&mut df).map_err(|e| error(path, e))?;
    write_atomic(path, bytes.get_ref()).map_err(|e| error(path, e))
}

/// Reads the records [`write`] wrote; a file of another shape is an error naming it.
pub fn read(path: &Path) -> Result<Vec<TrialRecord>, DataError> {
    let df = crate::demos::read_parquet(path)?;
    let col = |name: &str| {
        df.column(name)
            .map(|c| c.as_materialized_series().clone())
            .map_err(|_| error(path, format!("has no column {name:?}; columns: {:?}", df.get_column_names())))
    };
    let typed = |name: &str, what: &str| error(path, format!("column {name:?} is not {what}"));
    let strings = |name: &str| -> Result<Vec<String>, DataError> {
        Ok(col(name)?.str().map_err(|_| typed(name, "text"))?.iter().map(|v| v.unwrap_or("").to_string()).collect())
    };
    let u32s = |name: &str| -> Result<Vec<u32>, DataError> {
        Ok(col(name)?.u32().map_err(|_| typed(name, "u32"))?.iter().map(|v| v.unwrap_or(0)).collect())
    };
    let f64s = |name: &str| -> Result<Vec<f64>, DataError> {
        Ok(col(name)?.f64().map_err(|_| typed(name, "f64"))?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
    };
    let (experiment, method, robot, termination) =
        (strings("experiment")?, strings("method")?, strings("robot")?, strings("termination")?);
    // Records written before `failure` existed read as `unrecorded`: reports show their failure
    // columns as unknown rather than guessing.
    let failure =
        if df.column("failure").is_ok() { strings("failure")? } else { vec![UNRECORDED.to_string(); df.height()] };
    // And before `speed_to_goal_mps` existed, as NaN: reports leave its column blank.
    let speed =
        if df.column("speed_to_goal_mps").is_ok() { f64s("speed_to_goal_mps")? } else { vec![f64::NAN; df.height()] };
    let (trial, environment, level, steps, collisions) =
        (u32s("trial")?, u32s("environment")?, u32s("level")?, u32s("steps")?, u32s("collisions")?);
    let (geodesic, path_m, distance, wall) =
        (f64s("geodesic_m")?, f64s("path_m")?, f64s("final_distance_m")?, f64s("wall_s")?);
    let seed: Vec<u64> = col("seed")?.u64().map_err(|_| typed("seed", "u64"))?.iter().map(|v| v.unwrap_or(0)).collect();
    let success: Vec<bool> =
        col("success")?.bool().map_err(|_| typed("success", "bool"))?.iter().map(|v| v.unwrap_or(false)).collect();
    Ok((0..df.height())
        .map(|i| TrialRecord {
            experiment: experiment[i].clone(),
            method: method[i].clone(),
            robot: robot[i].clone(),
            trial: trial[i],
            seed: seed[i],
            environment: environment[i],
            level: level[i],
            success: success[i],
            geodesic_m: geodesic[i],
            path_m: path_m[i],
            steps: steps[i],
            collisions: collisions[i],
            final_distance_m: distance[i],
            termination: termination[i].clone(),
            failure: failure[i].clone(),
            wall_s: wall[i],
            speed_to_goal_mps: speed[i],
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_records_round_trip() {
        let records: Vec<TrialRecord> = (0..5)
            .map(|i| TrialRecord {
                experiment: "table3".into(),
                method: "xnav".into(),
                robot: if i % 2 == 0 { "go2" } else { "jackal" }.into(),
                trial: i,
                seed: 1000 + u64::from(i),
                environment: i % 3,
                level: i,
                success: i % 2 == 0,
                geodesic_m: 6.5 + f64::from(i),
                path_m: 7.25 * f64::from(i),
                steps: 750 - i,
                collisions: i * 2,
                final_distance_m: 0.25 * f64::from(i),
                termination: if i == 3 { "fell" } else { "timeout" }.into(),
                failure: ["none", "stuck", "none", "fell", "timeout"][i as usize].into(),
                wall_s: 0.5,
                speed_to_goal_mps: 0.1 * f64::from(i),
            })
            .collect();
        let path = std::env::temp_dir().join(format!("xnav-trials-{}.parquet", std::process::id()));
        write(&path, &records).unwrap();
        let back = read(&path).unwrap();
        assert_eq!(back, records);
        // A file from before the `failure` and `speed_to_goal_mps` columns: its records read as
        // `unrecorded`, with a NaN speed.
        let mut old =
            crate::demos::read_parquet(&path).unwrap().drop("failure").unwrap().drop("speed_to_goal_mps").unwrap();
        let mut bytes = Cursor::new(Vec::new());
        ParquetWriter::new(&mut bytes).finish(&mut old).unwrap();
        std::fs::write(&path, bytes.get_ref()).unwrap();
        let back = read(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        assert!(back.iter().all(|r| r.failure == UNRECORDED && r.speed_to_goal_mps.is_nan()), "{back:?}");
        let without = |r: &TrialRecord| TrialRecord { failure: String::new(), speed_to_goal_mps: 0.0, ..r.clone() };
        assert_eq!(back.iter().map(without).collect::<Vec<_>>(), records.iter().map(without).collect::<Vec<_>>());
    }
}
