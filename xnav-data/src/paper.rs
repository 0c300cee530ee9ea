//! A run's table against a published one, cell by cell: whether the published SR and SPL lie in
//! this run's 95% intervals, and how the methods rank on each robot in both.
//!
//! Published numbers are long-form CSV, `table,method,robot,sr,spl` (SR in percent), one line per
//! cell, with the method and robot names of the experiment (`experiments/published/table3.csv`).

use std::cmp::Ordering;

use crate::tables::{TableLayout, TableRow};

/// One published cell.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperCell {
    /// The method's name, as xnav names it (`xnav`, `bc`, …).
    pub method: String,
    /// The robot's name, as xnav names it (`go2`, `jackal`, …).
    pub robot: String,
    /// Success rate [%].
    pub sr: f64,
    /// SPL, as the paper prints it.
    pub spl: f64,
}

/// What is wrong with a published table's CSV, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperCsvError {
    /// The line (1-based); 0 when the file has no lines at all.
    pub line: usize,
    /// What is wrong there.
    pub message: String,
}

impl std::fmt::Display for PaperCsvError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            0 => write!(f, "{}", self.message),
            line => write!(f, "line {line}: {}", self.message),
        }
    }
}

impl std::error::Error for PaperCsvError {}

/// Reads `table,method,robot,sr,spl` lines (a header first; `#` lines are comments). An error
/// names the line and what is wrong with it.
pub fn read_paper_csv(text: &str) -> Result<Vec<PaperCell>, PaperCsvError> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(PaperCsvError { line: 0, message: "empty: expected the header table,method,robot,sr,spl".into() });
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let at = |name: &str| {
        columns
            .iter()
            .position(|c| *c == name)
            .ok_or_else(|| PaperCsvError { line: 1, message: format!("no column {name:?} in the header {header:?}") })
    };
    let (method, robot, sr, spl) = (at("method")?, at("robot")?, at("sr")?, at("spl")?);
    let mut cells = Vec::new();
    for (index, line) in lines {
        let error = |message: String| PaperCsvError { line: index + 1, message };
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let field =
            |i: usize, name: &str| fields.get(i).copied().ok_or_else(|| error(format!("no {name} field in {line:?}")));
        let number = |i: usize, name: &str, max: f64| -> Result<f64, PaperCsvError> {
            let text = field(i, name)?;
            let value: f64 = text.parse().map_err(|_| error(format!("{name} {text:?} is not a number")))?;
            if !(0.0..=max).contains(&value) {
                return Err(error(format!("{name} {value} outside [0, {max}]")));
            }
            Ok(value)
        };
        cells.push(PaperCell {
            method: field(method, "method")?.into(),
            robot: field(robot, "robot")?.into(),
            sr: number(sr, "sr", 100.0)?,
            spl: number(spl, "spl", 1.0)?,
        });
    }
    Ok(cells)
}

/// Ranks of `values` (1 = highest; equal values share the better rank).
fn ranks(values: &[f64]) -> Vec<usize> {
    values.iter().map(|v| 1 + values.iter().filter(|&w| w > v).count()).collect()
}

/// The paper's name for a method of this run's table: the table name up to what the run adds to
/// the method (" + 1 on-policy round", `plan::table_name`), which the paper's method lacks.
fn as_published(display: &str) -> &str {
    display.split(" + ").next().unwrap_or(display)
}

/// The methods of `layout` ranked by SR on `robot`, best first, as "X-Nav 69.0 > BC 32.0".
fn ranking(names: &[(String, String)], srs: &[f64]) -> String {
    let mut order: Vec<usize> = (0..srs.len()).collect();
    order.sort_by(|&a, &b| srs[b].partial_cmp(&srs[a]).unwrap_or(Ordering::Equal));
    order.iter().map(|&i| format!("{} {:.1}", names[i].1, srs[i])).collect::<Vec<_>>().join(" > ")
}

/// Markdown: per robot, each method's SR and SPL with this run's interval beside the published
/// value, whether it lies inside, and both rankings; then how often the first-ranked method is
/// the same. Reference rows are not ranked (the paper has none). `focus` is the method whose
/// wins are counted (X-Nav).
pub fn comparison_markdown(layout: &TableLayout, rows: &[TableRow], paper: &[PaperCell], focus: &str) -> String {
    let find = |m: &str, r: &str| rows.iter().find(|x| x.method == m && x.robot == r);
    let published = |m: &str, r: &str| paper.iter().find(|x| x.method == m && x.robot == r);
    let mut out = format!(
        "## {} against the paper\n\n| robot | method | SR (%) [95%] | paper SR | in interval | SPL [95%] | paper SPL | \
            in interval | rank by SR | paper rank |\n|---|---|---:|---:|:-:|---:|---:|:-:|---:|---:|\n",
        layout.title
    );
    let mut summary = Vec::new();
    let (mut focus_first, mut focus_first_paper, mut compared_robots, mut inside, mut cells) = (0, 0, 0, 0, 0);
    for (robot, robot_name) in &layout.robots {
        let methods: Vec<(String, String)> = layout
            .methods
            .iter()
            .filter(|(m, _)| find(m, robot).is_some() && published(m, robot).is_some())
            .cloned()
            .collect();
        if methods.is_empty() {
            continue;
        }
        compared_robots += 1;
        let ours: Vec<f64> = methods.iter().map(|(m, _)| find(m, robot).map_or(0.0, |r| r.sr)).collect();
        let theirs: Vec<f64> = methods.iter().map(|(m, _)| published(m, robot).map_or(0.0, |p| p.sr)).collect();
        let (our_ranks, paper_ranks) = (ranks(&ours), ranks(&theirs));
        for (i, (method, display)) in methods.iter().enumerate() {
            let (r, p) = (find(method, robot).expect("filtered"), published(method, robot).expect("filtered"));
            let sr_in = (r.sr_ci_low..=r.sr_ci_high).contains(&p.sr);
            let spl_in = (r.spl_ci_low..=r.spl_ci_high).contains(&p.spl);
            inside += usize::from(sr_in);
            cells += 1;
            let mark = |b: bool| if b { "yes" } else { "no" };
            out.push_str(&format!(
                "| {robot_name} | {display} | {:.1} [{:.1}, {:.1}] | {:.1} | {} | {:.3} [{:.3}, {:.3}] | {:.2} | {} | \
                    {} | {} |\n",
                r.sr,
                r.sr_ci_low,
                r.sr_ci_high,
                p.sr,
                mark(sr_in),
                r.spl,
                r.spl_ci_low,
                r.spl_ci_high,
                p.spl,
                mark(spl_in),
                our_ranks[i],
                paper_ranks[i]
            ));
            if method == focus {
                // Every method at 0% ranks no one first.
                focus_first += usize::from(our_ranks[i] == 1 && ours[i] > 0.0);
                focus_first_paper += usize::from(paper_ranks[i] == 1 && theirs[i] > 0.0);
            }
        }
        let here =
            if ours.iter().all(|&v| v == 0.0) { "no method succeeds".to_string() } else { ranking(&methods, &ours) };
        let published_names: Vec<(String, String)> =
            methods.iter().map(|(m, d)| (m.clone(), as_published(d).to_string())).collect();
        summary.push(format!("- **{robot_name}**: here {here}; paper {}.", ranking(&published_names, &theirs)));
    }
    out.push('\n');
    out.push_str(&summary.join("\n"));
    let focus_name = layout.methods.iter().find(|(m, _)| m == focus).map_or(focus, |(_, d)| d.as_str());
    let paper_focus = if as_published(focus_name) == focus_name {
        String::new()
    } else {
        format!(" ({} there)", as_published(focus_name))
    };
    out.push_str(&format!(
        "\n\n{focus_name} is first in SR (ties included; not where every method is at 0%) on {focus_first} of \
            {compared_robots} robots here, on {focus_first_paper} in the paper{paper_focus}. \
         The paper's SR lies in this run's 95% interval in {inside} of {cells} cells.\n"
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(method: &str, robot: &str, sr: f64, low: f64, high: f64) -> TableRow {
        TableRow {
            table: "t".into(),
            method: method.into(),
            robot: robot.into(),
            trials: 100,
            sr,
            spl: sr / 100.0,
            sr_ci_low: low,
            sr_ci_high: high,
            spl_ci_low: (sr - 10.0) / 100.0,
            spl_ci_high: (sr + 10.0) / 100.0,
            reference: false,
        }
    }

    #[test]
    fn the_published_cells_are_read_and_bad_lines_named() {
        let cells = read_paper_csv("# Table III\ntable,method,robot,sr,spl\ntable3,xnav,go2,69.1,0.60\n").unwrap();
        assert_eq!(cells, [PaperCell { method: "xnav".into(), robot: "go2".into(), sr: 69.1, spl: 0.6 }]);
        let error = read_paper_csv("table,method,robot,sr,spl\nt,bc,go2,abc,0.5\n").unwrap_err();
        assert_eq!((error.line, error.to_string()), (2, "line 2: sr \"abc\" is not a number".to_string()));
        assert_eq!(
            read_paper_csv("table,method,robot,sr,spl\nt,bc,go2,120,0.5\n").unwrap_err().to_string(),
            "line 2: sr 120 outside [0, 100]"
        );
        let error = read_paper_csv("method,robot,sr\n").unwrap_err();
        assert!(error.line == 1 && error.to_string().contains("no column \"spl\""), "{error}");
    }

    #[test]
    fn ties_share_the_better_rank() {
        assert_eq!(ranks(&[80.0, 62.0, 80.0, 10.0]), [1, 3, 1, 4]);
    }

    #[test]
    fn cells_are_checked_against_the_intervals_and_first_places_counted() {
        let layout = TableLayout {
            table: "t".into(),
            title: "T".into(),
            methods: vec![("bc".into(), "BC".into()), ("xnav".into(), "X-Nav".into())],
            references: vec![("expert".into(), "Expert".into())],
            robots: vec![("go2".into(), "Go2".into()), ("jackal".into(), "Jackal".into())],
        };
        let rows = [
            row("bc", "go2", 14.0, 8.5, 22.1),
            row("xnav", "go2", 10.0, 5.0, 17.0),
            row("bc", "jackal", 80.0, 71.0, 87.0),
            row("xnav", "jackal", 80.0, 71.0, 87.0),
        ];
        let paper = [
            PaperCell { method: "bc".into(), robot: "go2".into(), sr: 63.6, spl: 0.55 },
            PaperCell { method: "xnav".into(), robot: "go2".into(), sr: 69.1, spl: 0.60 },
            PaperCell { method: "bc".into(), robot: "jackal".into(), sr: 57.5, spl: 0.51 },
            PaperCell { method: "xnav".into(), robot: "jackal".into(), sr: 85.0, spl: 0.84 },
        ];
        let md = comparison_markdown(&layout, &rows, &paper, "xnav");
        assert!(md.contains("| Go2 | BC | 14.0 [8.5, 22.1] | 63.6 | no |"), "{md}");
        assert!(md.contains("| Jackal | X-Nav | 80.0 [71.0, 87.0] | 85.0 | yes |"), "{md}");
        assert!(md.contains("- **Go2**: here BC 14.0 > X-Nav 10.0; paper X-Nav 69.1 > BC 63.6."), "{md}");
        assert!(
            md.contains(
                "X-Nav is first in SR (ties included; not where every method is at 0%) on 1 of 2 robots \
            here, on 2 in the paper."
            ),
            "{md}"
        );
        assert!(md.contains("in 1 of 4 cells"), "{md}");
        assert!(!md.contains("Expert"), "reference rows are not compared: {md}");
        // What this run adds to a method (its on-policy rounds) is named here, not in the paper's ranking.
        let with_round = TableLayout {
            methods: vec![("bc".into(), "BC".into()), ("xnav".into(), "X-Nav + 1 on-policy round".into())],
            ..layout.clone()
        };
        let md = comparison_markdown(&with_round, &rows, &paper, "xnav");
        assert!(md.contains("| Go2 | X-Nav + 1 on-policy round | 10.0 [5.0, 17.0] | 69.1 | no |"), "{md}");
        assert!(md.contains("here BC 14.0 > X-Nav + 1 on-policy round 10.0; paper X-Nav 69.1 > BC 63.6."), "{md}");
        assert!(md.contains("on 1 of 2 robots here, on 2 in the paper (X-Nav there)."), "{md}");
        let zeros = [row("bc", "go2", 0.0, 0.0, 3.7), row("xnav", "go2", 0.0, 0.0, 3.7)];
        let md = comparison_markdown(&layout, &zeros, &paper, "xnav");
        assert!(md.contains("- **Go2**: here no method succeeds;") && md.contains("on 0 of 1 robots here"), "{md}");
    }
}
