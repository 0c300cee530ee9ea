//! What the trials of each cell did beyond SR and SPL: why they failed (`timeout`, `stuck`,
//! `fell`, `diverged`), how many succeeded without touching an obstacle (collision-free SR, as
//! habitat reports collisions beside SR), how far they went, and SR by the length of the
//! shortest path (geodesic bands). For reading a table whose SR is low.

use std::io::Cursor;

use polars::prelude::*;
use serde::Serialize;

use xnav_core::fsutil::write_atomic;
use xnav_core::metrics::TrialRecord;

use crate::demos::DataError;
use crate::tables::TableLayout;
use crate::trials::UNRECORDED;

/// The geodesic bands [m] `report` splits SR by: the trial rule's 2–3.7 m in three.
pub const GEODESIC_BANDS: [(f64, f64); 3] = [(2.0, 2.5), (2.5, 3.0), (3.0, 3.7)];

/// One cell's trials, summarised.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialSummary {
    /// The method's name.
    pub method: String,
    /// The robot's name.
    pub robot: String,
    /// Trials behind the cell.
    pub trials: usize,
    /// Success rate [%].
    pub sr: f64,
    /// Successes with no step touching an obstacle [%] of all trials.
    pub collision_free_sr: f64,
    /// Failed by running out of time, not pinned [%]; `None` where the records predate `failure`.
    pub timeout: Option<f64>,
    /// Failed pinned against an obstacle [%]; `None` where the records predate `failure`.
    pub stuck: Option<f64>,
    /// Fell [%].
    pub fell: f64,
    /// The simulation blew up [%].
    pub diverged: f64,
    /// Mean geodesic length ℓ [m].
    pub geodesic_m: f64,
    /// Mean final distance to the goal [m].
    pub final_distance_m: f64,
    /// Mean path length ρ [m].
    pub path_m: f64,
    /// Mean steps touching an obstacle per trial.
    pub collision_steps: f64,
    /// Mean speed toward the goal of the successful trials [m/s] (`TrialRecord::speed_to_goal_mps`);
    /// `None` without successes or where the records predate the field.
    pub speed_to_goal_mps: Option<f64>,
}

/// The share (in percent) of `cell` for which `f` holds.
fn percent(cell: &[&TrialRecord], f: impl Fn(&TrialRecord) -> bool) -> f64 {
    if cell.is_empty() { 0.0 } else { 100.0 * cell.iter().filter(|r| f(r)).count() as f64 / cell.len() as f64 }
}

/// The summary of one cell's trials (`cell` non-empty).
pub fn summarize(method: &str, robot: &str, cell: &[&TrialRecord]) -> TrialSummary {
    let n = cell.len().max(1) as f64;
    let mean = |f: &dyn Fn(&TrialRecord) -> f64| cell.iter().map(|r| f(r)).sum::<f64>() / n;
    let recorded = cell.iter().all(|r| r.failure != UNRECORDED);
    TrialSummary {
        method: method.into(),
        robot: robot.into(),
        trials: cell.len(),
        sr: percent(cell, |r| r.success),
        collision_free_sr: percent(cell, |r| r.success && r.collisions == 0),
        timeout: recorded.then(|| percent(cell, |r| r.failure == "timeout")),
        stuck: recorded.then(|| percent(cell, |r| r.failure == "stuck")),
        fell: percent(cell, |r| r.termination == "fell"),
        diverged: percent(cell, |r| r.termination == "diverged"),
        geodesic_m: mean(&|r| r.geodesic_m),
        final_distance_m: mean(&|r| r.final_distance_m),
        path_m: mean(&|r| r.path_m),
        collision_steps: mean(&|r| f64::from(r.collisions)),
        speed_to_goal_mps: success_speed(cell),
    }
}

/// The mean speed toward the goal over `cell`'s successes, if any have one recorded.
fn success_speed(cell: &[&TrialRecord]) -> Option<f64> {
    let speeds: Vec<f64> = cell.iter().filter(|r| r.success).map(|r| r.speed_to_goal_mps).collect();
    (!speeds.is_empty() && speeds.iter().all(|v| v.is_finite()))
        .then(|| speeds.iter().sum::<f64>() / speeds.len() as f64)
}

/// Every cell of `layout` with records, in row and column order.
pub fn trial_summaries(layout: &TableLayout, records: &[TrialRecord]) -> Vec<TrialSummary> {
    let mut out = Vec::new();
    for (method, _, _) in layout.all_rows() {
        for (robot, _) in &layout.robots {
            let cell: Vec<&TrialRecord> = records.iter().filter(|r| &r.method == method && &r.robot == robot).collect();
            if !cell.is_empty() {
                out.push(summarize(method, robot, &cell));
            }
        }
    }
    out
}

fn display<'a>(pairs: &'a [(String, String)], name: &'a str) -> &'a str {
    pairs.iter().find(|(n, _)| n == name).map_or(name, |(_, d)| d.as_str())
}

fn method_display<'a>(layout: &'a TableLayout, name: &'a str) -> &'a str {
    layout.all_rows().find(|(m, _, _)| m.as_str() == name).map_or(name, |(_, d, _)| d.as_str())
}

/// The trials table: per cell, SR, collision-free SR, the share of each failure and the means.
pub fn trials_markdown(layout: &TableLayout, summaries: &[TrialSummary]) -> String {
    let mut out = format!(
        "## {}: what the trials did

| Method | Robot | n | SR (%) | collision-free SR (%) | timeout (%) | stuck (%) | fell (%) | diverged (%) | geodesic ℓ \
(m) | final distance to goal (m) | path ρ (m) | steps touching an obstacle per trial | speed to goal (m/s) |
|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|
",
        layout.title
    );
    let optional = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.1}"));
    for s in summaries {
        out.push_str(&format!(
            "| {} | {} | {} | {:.1} | {:.1} | {} | {} | {:.1} | {:.1} | {:.2} | {:.2} | {:.2} | {:.1} | {} |\n",
            method_display(layout, &s.method),
            display(&layout.robots, &s.robot),
            s.trials,
            s.sr,
            s.collision_free_sr,
            optional(s.timeout),
            optional(s.stuck),
            s.fell,
            s.diverged,
            s.geodesic_m,
            s.final_distance_m,
            s.path_m,
            s.collision_steps,
            s.speed_to_goal_mps.map_or("–".to_string(), |v| format!("{v:.2}")),
        ));
    }
    out.push_str(&format!(
        "\nA failed trial is `stuck` when its base touched an obstacle in its last seconds and it came less than the \
            rule's distance closer to the goal over them (`eval.stuck`), else `timeout`; \
         collision-free SR counts successes that never touched an obstacle; speed to goal is the successes' mean \
         straight-line speed until they first came within the success radius. A dash: records written before the \
         field existed (a failure of {UNRECORDED}), or no successes.\n"
    ));
    out
}

/// The trials table as long-form CSV: `table,method,robot,trials,sr,collision_free_sr,timeout,
/// stuck,fell,diverged,geodesic_m,final_distance_m,path_m,collision_steps,speed_to_goal_mps`
/// (percentages; an empty field where the records predate `failure` or `speed_to_goal_mps`, or
/// a cell has no successes to give a speed).
pub fn trials_csv(table: &str, summaries: &[TrialSummary]) -> Result<String, PolarsError> {
    let text = |f: fn(&TrialSummary) -> &str| summaries.iter().map(f).collect::<Vec<&str>>();
    let number =
        |f: fn(&TrialSummary) -> f64| summaries.iter().map(|s| (f(s) * 1e4).round() / 1e4).collect::<Vec<f64>>();
    let optional = |f: fn(&TrialSummary) -> Option<f64>| {
        summaries.iter().map(|s| f(s).map(|v| (v * 1e4).round() / 1e4)).collect::<Vec<Option<f64>>>()
    };
    let mut df = DataFrame::new(
        summaries.len(),
        vec![
            Column::new("table".into(), vec![table; summaries.len()]),
            Column::new("method".into(), text(|s| &s.method)),
            Column::new("robot".into(), text(|s| &s.robot)),
            Column::new("trials".into(), summaries.iter().map(|s| s.trials as u32).collect::<Vec<u32>>()),
            Column::new("sr".into(), number(|s| s.sr)),
            Column::new("collision_free_sr".into(), number(|s| s.collision_free_sr)),
            Column::new("timeout".into(), optional(|s| s.timeout)),
            Column::new("stuck".into(), optional(|s| s.stuck)),
            Column::new("fell".into(), number(|s| s.fell)),
            Column::new("diverged".into(), number(|s| s.diverged)),
            Column::new("geodesic_m".into(), number(|s| s.geodesic_m)),
            Column::new("final_distance_m".into(), number(|s| s.final_distance_m)),
            Column::new("path_m".into(), number(|s| s.path_m)),
            Column::new("collision_steps".into(), number(|s| s.collision_steps)),
            Column::new("speed_to_goal_mps".into(), optional(|s| s.speed_to_goal_mps)),
        ],
    )?;
    let mut out = Cursor::new(Vec::new());
    CsvWriter::new(&mut out).finish(&mut df)?;
    Ok(String::from_utf8(out.into_inner()).expect("CSV is UTF-8"))
}

/// One cell's SR over the trials whose geodesic length lies in one band.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BandCell {
    /// The method's name.
    pub method: String,
    /// The robot's name.
    pub robot: String,
    /// The band's shortest geodesic length [m] (included).
    pub band_min_m: f64,
    /// The band's longest geodesic length [m] (excluded, but for the last band).
    pub band_max_m: f64,
    /// Trials in the band.
    pub trials: usize,
    /// Their success rate [%] (NaN for a band without trials).
    pub sr: f64,
}

/// The band of `bands` holding `length`: `[min, max)`, the last band closed at its top.
pub fn band_of(length: f64, bands: &[(f64, f64)]) -> Option<usize> {
    let last = bands.len().checked_sub(1)?;
    bands.iter().enumerate().position(|(k, &(lo, hi))| length >= lo && (length < hi || (k == last && length <= hi)))
}

/// SR by geodesic band for every cell of `layout` with records: one entry per cell and band.
/// Trials outside every band are left out (the suite's rule keeps them inside).
pub fn sr_by_band(layout: &TableLayout, records: &[TrialRecord], bands: &[(f64, f64)]) -> Vec<BandCell> {
    let mut out = Vec::new();
    for (method, _, _) in layout.all_rows() {
        for (robot, _) in &layout.robots {
            let cell: Vec<&TrialRecord> = records.iter().filter(|r| &r.method == method && &r.robot == robot).collect();
            if cell.is_empty() {
                continue;
            }
            for (k, &(lo, hi)) in bands.iter().enumerate() {
                let inside: Vec<&TrialRecord> =
                    cell.iter().copied().filter(|r| band_of(r.geodesic_m, bands) == Some(k)).collect();
                let sr = if inside.is_empty() { f64::NAN } else { percent(&inside, |r| r.success) };
                out.push(BandCell {
                    method: method.clone(),
                    robot: robot.clone(),
                    band_min_m: lo,
                    band_max_m: hi,
                    trials: inside.len(),
                    sr,
                });
            }
        }
    }
    out
}

/// SR by geodesic band: a row per method and robot, a column per band, each `SR (n)`.
pub fn bands_markdown(layout: &TableLayout, cells: &[BandCell], bands: &[(f64, f64)]) -> String {
    let mut out = format!("## {}: SR (%) by geodesic length ℓ\n\n| Method | Robot |", layout.title);
    for (lo, hi) in bands {
        out.push_str(&format!(" ℓ {lo}–{hi} m |"));
    }
    out.push_str("\n|---|---|");
    out.push_str(&"---:|".repeat(bands.len()));
    out.push('\n');
    for chunk in cells.chunks(bands.len().max(1)) {
        let Some(first) = chunk.first() else { continue };
        out.push_str(&format!(
            "| {} | {} |",
            method_display(layout, &first.method),
            display(&layout.robots, &first.robot)
        ));
        for c in chunk {
            if c.trials == 0 {
                out.push_str(" – (0) |");
            } else {
                out.push_str(&format!(" {:.1} ({}) |", c.sr, c.trials));
            }
        }
        out.push('\n');
    }
    out.push_str(
        "\nEach cell: SR over the trials whose shortest path lies in the band (their number in parentheses).\n",
    );
    out
}

/// SR by band as long-form CSV: `table,method,robot,band_min_m,band_max_m,trials,sr`.
pub fn bands_csv(table: &str, cells: &[BandCell]) -> Result<String, PolarsError> {
    let text = |f: fn(&BandCell) -> &str| cells.iter().map(f).collect::<Vec<&str>>();
    let mut df = DataFrame::new(
        cells.len(),
        vec![
            Column::new("table".into(), vec![table; cells.len()]),
            Column::new("method".into(), text(|c| &c.method)),
            Column::new("robot".into(), text(|c| &c.robot)),
            Column::new("band_min_m".into(), cells.iter().map(|c| c.band_min_m).collect::<Vec<f64>>()),
            Column::new("band_max_m".into(), cells.iter().map(|c| c.band_max_m).collect::<Vec<f64>>()),
            Column::new("trials".into(), cells.iter().map(|c| c.trials as u32).collect::<Vec<u32>>()),
            Column::new(
                "sr".into(),
                cells
                    .iter()
                    .map(|c| (!c.sr.is_nan()).then(|| (c.sr * 100.0).round() / 100.0))
                    .collect::<Vec<Option<f64>>>(),
            ),
        ],
    )?;
    let mut out = Cursor::new(Vec::new());
    CsvWriter::new(&mut out).finish(&mut df)?;
    Ok(String::from_utf8(out.into_inner()).expect("CSV is UTF-8"))
}

/// Writes `<dir>/<table>_trials.{md,csv}` and `<dir>/<table>_bands.{md,csv}`, each atomically;
/// returns the two Markdown tables.
pub fn write_diagnostics(
    dir: &std::path::Path,
    layout: &TableLayout,
    records: &[TrialRecord],
) -> Result<String, DataError> {
    let summaries = trial_summaries(layout, records);
    let bands = sr_by_band(layout, records, &GEODESIC_BANDS);
    let (trials_md, bands_md) = (trials_markdown(layout, &summaries), bands_markdown(layout, &bands, &GEODESIC_BANDS));
    let failed = |e: PolarsError| DataError { path: dir.to_path_buf(), message: e.to_string() };
    std::fs::create_dir_all(dir).map_err(|e| DataError { path: dir.to_path_buf(), message: e.to_string() })?;
    for (name, text) in [
        ("trials.md", trials_md.clone()),
        ("trials.csv", trials_csv(&layout.table, &summaries).map_err(failed)?),
        ("bands.md", bands_md.clone()),
        ("bands.csv", bands_csv(&layout.table, &bands).map_err(failed)?),
    ] {
        let path = dir.join(format!("{}_{name}", layout.table));
        write_atomic(&path, text.as_bytes()).map_err(|e| DataError { path: path.clone(), message: e.to_string() })?;
    }
    Ok(format!("{trials_md}\n{bands_md}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(robot: &str, success: bool, geodesic: f64, failure: &str, collisions: u32) -> TrialRecord {
        TrialRecord {
            experiment: "t".into(),
            method: "xnav".into(),
            robot: robot.into(),
            trial: 0,
            seed: 0,
            environment: 0,
            level: 0,
            success,
            geodesic_m: geodesic,
            path_m: geodesic,
            steps: 750,
            collisions,
            final_distance_m: if success { 0.2 } else { 2.0 },
            termination: if failure == "fell" { "fell" } else { "timeout" }.into(),
            failure: failure.into(),
            wall_s: 0.0,
            speed_to_goal_mps: 0.5,
        }
    }

    fn layout() -> TableLayout {
        TableLayout {
            table: "t".into(),
            title: "T".into(),
            methods: vec![("xnav".into(), "X-Nav".into())],
            references: vec![],
            robots: vec![("jackal".into(), "Jackal".into()), ("go2".into(), "Go2".into())],
        }
    }

    #[test]
    fn failure_shares_and_collision_free_sr_are_counted_per_cell() {
        let records = vec![
            trial("jackal", true, 2.2, "none", 0),
            trial("jackal", true, 2.7, "none", 12),
            trial("jackal", false, 3.1, "stuck", 300),
            trial("jackal", false, 3.5, "timeout", 0),
            trial("go2", false, 2.1, "fell", 0),
        ];
        let s = trial_summaries(&layout(), &records);
        assert_eq!(s.len(), 2);
        let j = &s[0];
        assert_eq!((j.robot.as_str(), j.trials, j.sr, j.collision_free_sr), ("jackal", 4, 50.0, 25.0));
        assert_eq!((j.timeout, j.stuck, j.fell), (Some(25.0), Some(25.0), 0.0));
        assert_eq!((s[1].fell, s[1].stuck), (100.0, Some(0.0)));
        let md = trials_markdown(&layout(), &s);
        assert!(md.contains("| X-Nav | Jackal | 4 | 50.0 | 25.0 | 25.0 | 25.0 | 0.0 |"), "{md}");
        let csv = trials_csv("t", &s).unwrap();
        assert!(
            csv.starts_with("table,method,robot,trials,sr,collision_free_sr,timeout,stuck,fell,diverged,"),
            "{csv}"
        );
        // Records from before the field: the failure columns are unknown, not zero.
        let old: Vec<TrialRecord> =
            records.iter().map(|r| TrialRecord { failure: UNRECORDED.into(), ..r.clone() }).collect();
        let s = trial_summaries(&layout(), &old);
        assert_eq!((s[0].timeout, s[0].stuck, s[1].fell), (None, None, 100.0));
        assert!(trials_markdown(&layout(), &s).contains("| 50.0 | 25.0 | – | – |"));
    }

    #[test]
    fn speed_to_goal_is_the_successes_mean_and_blank_without_one() {
        let at = |success: bool, speed: f64| TrialRecord {
            speed_to_goal_mps: speed,
            ..trial("go2", success, 2.5, "none", 0)
        };
        let cell = [at(true, 0.4), at(true, 0.6), at(false, 0.01)];
        let s = summarize("xnav", "go2", &cell.iter().collect::<Vec<_>>());
        assert!((s.speed_to_goal_mps.unwrap() - 0.5).abs() < 1e-12, "the failure's crawl is not averaged in: {s:?}");
        assert!(trials_markdown(&layout(), &[s]).contains("| 0.50 |"));
        let failed = [at(false, 0.3)];
        assert_eq!(summarize("xnav", "go2", &failed.iter().collect::<Vec<_>>()).speed_to_goal_mps, None);
        let old = [at(true, f64::NAN), at(true, 0.5)];
        assert_eq!(summarize("xnav", "go2", &old.iter().collect::<Vec<_>>()).speed_to_goal_mps, None, "unrecorded");
    }

    #[test]
    fn sr_is_split_by_geodesic_band() {
        assert_eq!(band_of(2.0, &GEODESIC_BANDS), Some(0));
        assert_eq!(band_of(2.5, &GEODESIC_BANDS), Some(1), "a band includes its lower end");
        assert_eq!(band_of(3.7, &GEODESIC_BANDS), Some(2), "the last band includes its upper end");
        assert_eq!((band_of(1.9, &GEODESIC_BANDS), band_of(3.71, &GEODESIC_BANDS)), (None, None));
        let records = vec![
            trial("jackal", true, 2.1, "none", 0),
            trial("jackal", false, 2.4, "stuck", 9),
            trial("jackal", true, 3.6, "none", 0),
        ];
        let cells = sr_by_band(&layout(), &records, &GEODESIC_BANDS);
        assert_eq!(cells.iter().map(|c| c.trials).collect::<Vec<_>>(), [2, 0, 1]);
        assert_eq!((cells[0].sr, cells[2].sr), (50.0, 100.0));
        assert!(cells[1].sr.is_nan());
        let md = bands_markdown(&layout(), &cells, &GEODESIC_BANDS);
        assert!(md.contains("| X-Nav | Jackal | 50.0 (2) | – (0) | 100.0 (1) |"), "{md}");
        let csv = bands_csv("t", &cells).unwrap();
        assert_eq!(csv.lines().next(), Some("table,method,robot,band_min_m,band_max_m,trials,sr"));
        assert_eq!(csv.lines().count(), 4);
    }
}
