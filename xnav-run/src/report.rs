//! A run's tables rebuilt from its trial records alone (Markdown, CSV, LaTeX), and compared
//! with published cells.

use std::path::Path;

use xnav_core::fsutil::write_atomic;
use xnav_core::metrics::TrialRecord;
use xnav_data::tables::{TableLayout, table_rows, write_tables};

use crate::artifacts::read_status;
use crate::error::RunError;
use crate::plan::{RunLayout, file_stem};

/// Rebuilds `RUN_DIR/tables/` from `RUN_DIR/layout.json` and `RUN_DIR/trials/`; returns the
/// Markdown table. With `partial`, cells whose evaluation has not run are shown as dashes
/// instead of being an error.
pub fn report_run(run_dir: &Path) -> Result<String, RunError> {
    report_cells(run_dir, false)
}

/// A run's table layout and the trial records of its cells (with `partial`, of those evaluated
/// so far).
fn run_cells(run_dir: &Path, partial: bool) -> Result<(TableLayout, Vec<TrialRecord>), RunError> {
    let layout_path = run_dir.join("layout.json");
    let text =
        std::fs::read_to_string(&layout_path).map_err(|error| RunError::Io { path: layout_path.clone(), error })?;
    let layout: RunLayout = serde_json::from_str(&text)
        .map_err(|e| RunError::RunFile { path: layout_path.clone(), message: e.to_string() })?;
    let mut records: Vec<TrialRecord> = Vec::new();
    for (method, _) in layout.methods.iter().chain(&layout.references) {
        for (robot, _) in &layout.robots {
            let path = run_dir.join("trials").join(file_stem(method)).join(format!("{}.parquet", file_stem(robot)));
            if !path.is_file() {
                if partial {
                    say!("{}: {method} on {robot}: not evaluated yet", run_dir.display());
                    continue;
                }
                return Err(RunError::Usage(format!(
                    "{}: missing; the evaluation of {method} on {robot} has not run (run the experiment again)",
                    path.display()
                )));
            }
            if let Some(expected) = layout.cell_keys.get(&format!("{method}/{robot}")) {
                let status_path = path.with_extension("json");
                let found = read_status(&status_path).filter(|s| s.finished).map(|s| s.key);
                if found.as_ref() != Some(expected) {
                    let why = format!(
                        "{}: the trials of {method} on {robot} were made under other settings (key {}, this run's is \
                            {expected}); run the experiment again",
                        status_path.display(),
                        found.as_deref().unwrap_or("none")
                    );
                    if partial {
                        say!("{}: {method} on {robot}: left out, {why}", run_dir.display());
                        continue;
                    }
                    return Err(RunError::Usage(why));
                }
            }
            records.extend(xnav_data::trials::read(&path)?);
        }
    }
    let table = TableLayout {
        table: layout.table.clone(),
        title: layout.title.clone(),
        methods: layout.methods.clone(),
        references: layout.references.clone(),
        robots: layout.robots.clone(),
    };
    Ok((table, records))
}

fn report_cells(run_dir: &Path, partial: bool) -> Result<String, RunError> {
    let (table, records) = run_cells(run_dir, partial)?;
    let rows = table_rows(&table, &records);
    write_tables(&run_dir.join("tables"), &table, &rows)?;
    let diagnostics = xnav_data::diagnostics::write_diagnostics(&run_dir.join("tables"), &table, &records)?;
    Ok(format!("{}\n{diagnostics}", xnav_data::tables::markdown(&table, &rows)))
}

/// Rebuilds a run's tables (see [`report_run`]) and, given published cells (`paper`, a CSV),
/// writes and returns their comparison too.
pub fn report(run_dir: &Path, partial: bool, paper: Option<&Path>) -> Result<(String, Option<String>), RunError> {
    let markdown = report_cells(run_dir, partial)?;
    let comparison = paper.map(|paper| compare_with_paper(run_dir, partial, paper)).transpose()?;
    Ok((markdown, comparison))
}

/// Writes tables/<table>_vs_paper.md: the run's cells (as the report just wrote them) against
/// published ones.
fn compare_with_paper(run_dir: &Path, partial: bool, paper: &Path) -> Result<String, RunError> {
    let text = std::fs::read_to_string(paper).map_err(|error| RunError::Io { path: paper.to_path_buf(), error })?;
    let cells =
        xnav_data::paper::read_paper_csv(&text).map_err(|e| RunError::Usage(format!("{}: {e}", paper.display())))?;
    let (table, records) = run_cells(run_dir, partial)?;
    let markdown = xnav_data::paper::comparison_markdown(&table, &table_rows(&table, &records), &cells, "xnav");
    let path = run_dir.join("tables").join(format!("{}_vs_paper.md", table.table));
    write_atomic(&path, markdown.as_bytes()).map_err(|error| RunError::Io { path: path.clone(), error })?;
    Ok(markdown)
}

/// The cells of several runs of one table, each a replicate of its students
/// (`distillation.student_seed`: `results/<experiment>/<profile>/`,
/// `…/<profile>.student_seed_1/`, …), over the replicates: see [`xnav_data::replicates`]. The
/// first run's layout gives the rows and columns; a cell is kept where every run evaluated it.
/// A cell that a run's layout plans but has no finished trials for is an error, or with
/// `partial` left out (named on stderr). Writes nothing.
pub fn replicates(
    run_dirs: &[std::path::PathBuf],
    partial: bool,
) -> Result<(TableLayout, Vec<xnav_data::replicates::ReplicateCell>), RunError> {
    let Some(first) = run_dirs.first() else {
        return Err(RunError::Usage("replicates: name at least one run folder".into()));
    };
    let (layout, first_records) = run_cells(first, partial)?;
    let mut all = vec![first_records];
    for dir in &run_dirs[1..] {
        let (other, records) = run_cells(dir, partial)?;
        if other.table != layout.table {
            return Err(RunError::Usage(format!(
                "{}: a run of {}, not of {} like {}",
                dir.display(),
                other.table,
                layout.table,
                first.display()
            )));
        }
        all.push(records);
    }
    let cells = xnav_data::replicates::replicate_cells(&layout, &all);
    if cells.is_empty() {
        return Err(RunError::Usage(format!("no cell was evaluated in all {} runs", run_dirs.len())));
    }
    Ok((layout, cells))
}
