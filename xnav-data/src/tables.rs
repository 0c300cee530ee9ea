//! The paper's tables from trial records: one row per (method, robot) with SR (percent, as in
//! the paper), SPL in [0, 1], their 95% intervals (Wilson; percentile bootstrap) and n, written
//! as long-form CSV (through polars), Markdown (methods × robots) and LaTeX.

use std::io::Cursor;
use std::path::Path;

use polars::prelude::*;
use serde::Serialize;

use xnav_core::fsutil::write_atomic;
use xnav_core::metrics::{TrialRecord, bootstrap_mean_interval, spl, spl_term, success_rate, wilson_interval};
use xnav_core::rng::derive;

use crate::demos::DataError;

/// Bootstrap resamples per SPL interval.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// One cell of a table: a method on a robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TableRow {
    /// The table (`table3`).
    pub table: String,
    /// The method's name (the row).
    pub method: String,
    /// The robot's name (the column).
    pub robot: String,
    /// Trials behind the cell.
    pub trials: usize,
    /// Success rate [%].
    pub sr: f64,
    /// Success weighted by path length, in [0, 1].
    pub spl: f64,
    /// Wilson's 95% interval of SR [%].
    pub sr_ci_low: f64,
    /// Upper end of SR's interval [%].
    pub sr_ci_high: f64,
    /// The seeded percentile bootstrap's 95% interval of SPL.
    pub spl_ci_low: f64,
    /// Upper end of SPL's interval.
    pub spl_ci_high: f64,
    /// A reference row (Planner, Expert): shown below the methods, never ranked with them.
    pub reference: bool,
}

/// A table's rows and columns, with the names people read.
#[derive(Debug, Clone)]
pub struct TableLayout {
    /// The table's name, its files' stem (`table3`).
    pub table: String,
    /// The caption.
    pub title: String,
    /// (method name, display name), in row order.
    pub methods: Vec<(String, String)>,
    /// Reference rows (Planner, Expert), below a rule after the methods, in row order.
    pub references: Vec<(String, String)>,
    /// (robot name, display name), in column order.
    pub robots: Vec<(String, String)>,
}

impl TableLayout {
    /// Every row, methods first: (method name, display name, is a reference).
    pub fn all_rows(&self) -> impl Iterator<Item = (&String, &String, bool)> {
        self.methods.iter().map(|(m, d)| (m, d, false)).chain(self.references.iter().map(|(m, d)| (m, d, true)))
    }
}

/// Every (method, robot) cell of `layout` that has records (a cell without is left out: the
/// Markdown and LaTeX show it as a dash).
pub fn table_rows(layout: &TableLayout, records: &[TrialRecord]) -> Vec<TableRow> {
    let mut rows = Vec::new();
    for (method, _, reference) in layout.all_rows() {
        for (robot, _) in &layout.robots {
            let cell: Vec<TrialRecord> =
                records.iter().filter(|r| &r.method == method && &r.robot == robot).cloned().collect();
            if cell.is_empty() {
                continue;
            }
            let successes = cell.iter().filter(|r| r.success).count();
            let (lo, hi) = wilson_interval(successes, cell.len());
            let terms: Vec<f64> = cell.iter().map(|r| spl_term(r.success, r.geodesic_m, r.path_m)).collect();
            let (spl_lo, spl_hi) = bootstrap_mean_interval(
                &terms,
                BOOTSTRAP_RESAMPLES,
                derive(0, &["spl-bootstrap", &layout.table, method, robot]),
            );
            rows.push(TableRow {
                table: layout.table.clone(),
                method: method.clone(),
                robot: robot.clone(),
                trials: cell.len(),
                sr: 100.0 * success_rate(&cell),
                spl: spl(&cell),
                sr_ci_low: 100.0 * lo,
                sr_ci_high: 100.0 * hi,
                spl_ci_low: spl_lo,
                spl_ci_high: spl_hi,
                reference,
            });
        }
    }
    rows
}

/// The long-form CSV: `table,method,robot,trials,sr,spl,sr_ci_low,sr_ci_high,spl_ci_low,spl_ci_high,reference`.
pub fn csv(rows: &[TableRow]) -> Result<String, PolarsError> {
    let text = |f: fn(&TableRow) -> &str| rows.iter().map(f).collect::<Vec<&str>>();
    let number = |f: fn(&TableRow) -> f64, digits: i32| {
        rows.iter().map(|r| (f(r) * 10f64.powi(digits)).round() / 10f64.powi(digits)).collect::<Vec<f64>>()
    };
    let mut df = DataFrame::new(
        rows.len(),
        vec![
            Column::new("table".into(), text(|r| &r.table)),
            Column::new("method".into(), text(|r| &r.method)),
            Column::new("robot".into(), text(|r| &r.robot)),
            Column::new("trials".into(), rows.iter().map(|r| r.trials as u32).collect::<Vec<u32>>()),
            Column::new("sr".into(), number(|r| r.sr, 2)),
            Column::new("spl".into(), number(|r| r.spl, 4)),
            Column::new("sr_ci_low".into(), number(|r| r.sr_ci_low, 2)),
            Column::new("sr_ci_high".into(), number(|r| r.sr_ci_high, 2)),
            Column::new("spl_ci_low".into(), number(|r| r.spl_ci_low, 4)),
            Column::new("spl_ci_high".into(), number(|r| r.spl_ci_high, 4)),
            Column::new("reference".into(), rows.iter().map(|r| r.reference).collect::<Vec<bool>>()),
        ],
    )?;
    let mut out = Cursor::new(Vec::new());
    CsvWriter::new(&mut out).finish(&mut df)?;
    Ok(String::from_utf8(out.into_inner()).expect("CSV is UTF-8"))
}

fn cell<'a>(rows: &'a [TableRow], method: &str, robot: &str) -> Option<&'a TableRow> {
    rows.iter().find(|r| r.method == method && r.robot == robot)
}

fn trial_counts(rows: &[TableRow]) -> String {
    let mut counts: Vec<usize> = rows.iter().map(|r| r.trials).collect();
    counts.sort_unstable();
    counts.dedup();
    match counts.as_slice() {
        [n] => format!("n = {n} trials per cell"),
        _ => format!("n = {} to {} trials per cell", counts.first().unwrap_or(&0), counts.last().unwrap_or(&0)),
    }
}

/// Methods × robots, SR [%] and SPL per robot, each with its 95% interval.
pub fn markdown(layout: &TableLayout, rows: &[TableRow]) -> String {
    let mut out = format!("## {}\n\n| Method |", layout.title);
    for (_, robot) in &layout.robots {
        out.push_str(&format!(" {robot} SR (%) | {robot} SPL |"));
    }
    out.push_str("\n|---|");
    out.push_str(&"---:|---:|".repeat(layout.robots.len()));
    out.push('\n');
    for (method, display, reference) in layout.all_rows() {
        if reference && layout.references.first().is_some_and(|(m, _)| m == method) {
            out.push_str(&format!("| *reference rows, not ranked* |{}\n", " | |".repeat(layout.robots.len())));
        }
        out.push_str(&format!("| {display} |"));
        for (robot, _) in &layout.robots {
            match cell(rows, method, robot) {
                Some(r) => out.push_str(&format!(
                    " {:.1} [{:.1}, {:.1}] | {:.3} [{:.3}, {:.3}] |",
                    r.sr, r.sr_ci_low, r.sr_ci_high, r.spl, r.spl_ci_low, r.spl_ci_high
                )),
                None => out.push_str(" – | – |"),
            }
        }
        out.push('\n');
    }
    out.push_str(&format!(
        "\n{}; 95% intervals in brackets (Wilson for SR, percentile bootstrap of \
        {BOOTSTRAP_RESAMPLES} resamples for SPL).\n",
        trial_counts(rows)
    ));
    out
}

/// The same table as a LaTeX `tabular` (booktabs).
pub fn latex(layout: &TableLayout, rows: &[TableRow]) -> String {
    let escape = |s: &str| s.replace('&', "\\&").replace('_', "\\_").replace('%', "\\%");
    let mut out = format!(
        "% {}; {}\n\\begin{{tabular}}{{l{}}}\n\\toprule\n",
        escape(&layout.title),
        trial_counts(rows),
        "rr".repeat(layout.robots.len())
    );
    out.push_str("Method");
    for (_, robot) in &layout.robots {
        out.push_str(&format!(" & \\multicolumn{{2}}{{c}}{{{}}}", escape(robot)));
    }
    out.push_str(" \\\\\n");
    out.push_str(&" & SR (\\%) & SPL".repeat(layout.robots.len()));
    out.push_str(" \\\\\n\\midrule\n");
    for (method, display, reference) in layout.all_rows() {
        if reference && layout.references.first().is_some_and(|(m, _)| m == method) {
            out.push_str("\\midrule\n");
        }
        out.push_str(&escape(display));
        for (robot, _) in &layout.robots {
            match cell(rows, method, robot) {
                Some(r) => out.push_str(&format!(" & {:.1} & {:.3}", r.sr, r.spl)),
                None => out.push_str(" & -- & --"),
            }
        }
        out.push_str(" \\\\\n");
    }
    out.push_str("\\bottomrule\n\\end{tabular}\n");
    out
}

/// Writes `<dir>/<table>.md`, `.csv` and `.tex`, each atomically.
pub fn write_tables(dir: &Path, layout: &TableLayout, rows: &[TableRow]) -> Result<(), DataError> {
    std::fs::create_dir_all(dir).map_err(|e| DataError { path: dir.to_path_buf(), message: e.to_string() })?;
    let csv_text = csv(rows).map_err(|e| DataError { path: dir.to_path_buf(), message: e.to_string() })?;
    for (ext, text) in [("md", markdown(layout, rows)), ("csv", csv_text), ("tex", latex(layout, rows))] {
        let path = dir.join(format!("{}.{ext}", layout.table));
        write_atomic(&path, text.as_bytes()).map_err(|e| DataError { path: path.clone(), message: e.to_string() })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(method: &str, robot: &str, success: bool, path: f64) -> TrialRecord {
        TrialRecord {
            experiment: "t".into(),
            method: method.into(),
            robot: robot.into(),
            trial: 0,
            seed: 0,
            environment: 0,
            level: 0,
            success,
            geodesic_m: 5.0,
            path_m: path,
            steps: 10,
            collisions: 0,
            final_distance_m: 0.1,
            termination: "timeout".into(),
            failure: if success { "none" } else { "timeout" }.into(),
            wall_s: 0.0,
            speed_to_goal_mps: 0.5,
        }
    }

    fn layout() -> TableLayout {
        TableLayout {
            table: "table3".into(),
            title: "Table III".into(),
            methods: vec![("bc".into(), "BC".into()), ("xnav".into(), "X-Nav".into())],
            references: vec![],
            robots: vec![("go2".into(), "Go2".into()), ("jackal".into(), "Jackal".into())],
        }
    }

    #[test]
    fn cells_aggregate_their_own_trials() {
        let records = vec![
            trial("xnav", "go2", true, 5.0),
            trial("xnav", "go2", true, 10.0),
            trial("xnav", "go2", false, 3.0),
            trial("xnav", "go2", false, 1.0),
            trial("bc", "jackal", true, 5.0),
        ];
        let rows = table_rows(&layout(), &records);
        assert_eq!(rows.len(), 2, "two cells have trials");
        let x = rows.iter().find(|r| r.method == "xnav" && r.robot == "go2").unwrap();
        assert_eq!(x.trials, 4);
        assert_eq!(x.sr, 50.0);
        assert!((x.spl - (1.0 + 0.5) / 4.0).abs() < 1e-12);
        let (lo, hi) = wilson_interval(2, 4);
        assert!((x.sr_ci_low - 100.0 * lo).abs() < 1e-9 && (x.sr_ci_high - 100.0 * hi).abs() < 1e-9);
        assert!(x.spl_ci_low <= x.spl && x.spl <= x.spl_ci_high);
        assert!(!rows.iter().any(|r| r.method == "bc" && r.robot == "go2"));
        assert!(markdown(&layout(), &rows).contains("| BC | – | – |"));
    }

    #[test]
    fn csv_is_long_form_with_the_documented_header() {
        let rows = table_rows(&layout(), &[trial("xnav", "go2", true, 5.0)]);
        let text = csv(&rows).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("table,method,robot,trials,sr,spl,sr_ci_low,sr_ci_high,spl_ci_low,spl_ci_high,reference")
        );
        assert_eq!(lines.count(), 1);
        let md = markdown(&layout(), &rows);
        assert!(md.contains("| X-Nav | 100.0 [") && md.contains("Go2 SR (%)"), "{md}");
        assert!(latex(&layout(), &rows).contains("X-Nav & 100.0 & 1.000"));
    }

    #[test]
    fn reference_rows_sit_below_a_rule_after_the_methods() {
        let layout = TableLayout {
            references: vec![("planner".into(), "Planner".into()), ("expert".into(), "Expert".into())],
            ..layout()
        };
        let rows = table_rows(
            &layout,
            &[trial("planner", "go2", true, 5.0), trial("xnav", "go2", false, 5.0), trial("expert", "go2", true, 5.0)],
        );
        assert_eq!(
            rows.iter().map(|r| (r.method.as_str(), r.reference)).collect::<Vec<_>>(),
            [("xnav", false), ("planner", true), ("expert", true)]
        );
        let md = markdown(&layout, &rows);
        let (xnav, rule, planner) = (
            md.find("| X-Nav |").unwrap(),
            md.find("*reference rows, not ranked*").unwrap(),
            md.find("| Planner |").unwrap(),
        );
        assert!(xnav < rule && rule < planner && planner < md.find("| Expert |").unwrap(), "{md}");
        let tex = latex(&layout, &rows);
        assert_eq!(tex.matches("\\midrule").count(), 2, "{tex}");
        assert!(
            tex.find("X-Nav &").unwrap() < tex.rfind("\\midrule").unwrap()
                && tex.rfind("\\midrule").unwrap() < tex.find("Planner &").unwrap()
        );
        assert!(csv(&rows).unwrap().lines().nth(2).unwrap().ends_with(",true"));
    }
}
