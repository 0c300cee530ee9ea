//! One table's cells over several replicates of its students (`distillation.student_seed`):
//! each replicate's SR, their mean and spread, and SR pooled over every replicate's trials.
//!
//! A cell's Wilson interval measures trial noise alone; retraining a student from another seed
//! moves a cell by more than that (docs/evaluation.md). The spread over replicates is the
//! number that says whether two methods are separated.

use serde::Serialize;

use xnav_core::metrics::{TrialRecord, spl, success_rate, wilson_interval};

use crate::tables::TableLayout;

/// One (method, robot) cell over the replicates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplicateCell {
    /// The method's name (the row).
    pub method: String,
    /// The robot's name (the column).
    pub robot: String,
    /// Whether the row is a reference row (Planner, Expert), not ranked.
    pub reference: bool,
    /// Each replicate's SR, in the order the replicates were given [%].
    pub sr_by_replicate: Vec<f64>,
    /// Mean of the replicates' SR [%].
    pub sr_mean: f64,
    /// Sample standard deviation of the replicates' SR (n − 1 in the denominator) [%]; 0 for
    /// one replicate.
    pub sr_std: f64,
    /// Mean of the replicates' SPL, in [0, 1].
    pub spl_mean: f64,
    /// Trials over all replicates.
    pub trials: usize,
    /// SR of every replicate's trials pooled [%].
    pub pooled_sr: f64,
    /// Wilson's 95% interval of the pooled SR [%] (trial noise only).
    pub pooled_sr_ci_low: f64,
    /// Upper end of the pooled SR's interval [%].
    pub pooled_sr_ci_high: f64,
}

/// Mean and sample standard deviation (n − 1); the deviation of fewer than two values is 0.
pub fn mean_and_sample_std(values: &[f64]) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, 0.0);
    }
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, variance.sqrt())
}

/// The cells of `layout`, in its order, that every replicate evaluated. `replicates[k]` holds
/// replicate k's trial records.
pub fn replicate_cells(layout: &TableLayout, replicates: &[Vec<TrialRecord>]) -> Vec<ReplicateCell> {
    let mut cells = Vec::new();
    for (method, _, reference) in layout.all_rows() {
        for (robot, _) in &layout.robots {
            let per: Vec<Vec<TrialRecord>> = replicates
                .iter()
                .map(|records| records.iter().filter(|r| &r.method == method && &r.robot == robot).cloned().collect())
                .collect();
            if per.is_empty() || per.iter().any(Vec::is_empty) {
                continue;
            }
            let sr_by_replicate: Vec<f64> = per.iter().map(|c| 100.0 * success_rate(c)).collect();
            let (sr_mean, sr_std) = mean_and_sample_std(&sr_by_replicate);
            let (spl_mean, _) = mean_and_sample_std(&per.iter().map(|c| spl(c)).collect::<Vec<_>>());
            let trials: usize = per.iter().map(Vec::len).sum();
            let successes: usize = per.iter().flatten().filter(|r| r.success).count();
            let (lo, hi) = wilson_interval(successes, trials);
            cells.push(ReplicateCell {
                method: method.clone(),
                robot: robot.clone(),
                reference,
                sr_by_replicate,
                sr_mean,
                sr_std,
                spl_mean,
                trials,
                pooled_sr: 100.0 * successes as f64 / trials as f64,
                pooled_sr_ci_low: 100.0 * lo,
                pooled_sr_ci_high: 100.0 * hi,
            });
        }
    }
    cells
}

/// For each robot, the ranked methods (reference rows left out) by mean SR, highest first; ties
/// keep the layout's order.
pub fn ranking_by_mean(layout: &TableLayout, cells: &[ReplicateCell]) -> Vec<(String, Vec<(String, f64)>)> {
    layout
        .robots
        .iter()
        .map(|(robot, _)| {
            let mut ranked: Vec<(String, f64)> = cells
                .iter()
                .filter(|c| &c.robot == robot && !c.reference)
                .map(|c| (c.method.clone(), c.sr_mean))
                .collect();
            ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
            (robot.clone(), ranked)
        })
        .filter(|(_, ranked)| !ranked.is_empty())
        .collect()
}

/// The cells as Markdown: one row per cell, one SR column per replicate (headed by `names`),
/// then mean ± standard deviation, pooled SR with its interval, and each robot's ranking.
pub fn replicates_markdown(layout: &TableLayout, names: &[String], cells: &[ReplicateCell]) -> String {
    let display = |list: &[(String, String)], name: &str| {
        list.iter().find(|(n, _)| n == name).map_or_else(|| name.to_string(), |(_, d)| d.clone())
    };
    let mut out = format!("## {}: {} replicates of the students\n\n| Method | Robot |", layout.title, names.len());
    for name in names {
        out.push_str(&format!(" {name} SR (%) |"));
    }
    out.push_str(" mean ± std SR (%) | pooled SR (%) [95%] | mean SPL |\n|---|---|");
    out.push_str(&"---:|".repeat(names.len() + 3));
    out.push('\n');
    let all_methods: Vec<(String, String)> = layout.methods.iter().chain(&layout.references).cloned().collect();
    for c in cells {
        let method = display(&all_methods, &c.method);
        let method = if c.reference { format!("*{method}*") } else { method };
        out.push_str(&format!("| {method} | {} |", display(&layout.robots, &c.robot)));
        for sr in &c.sr_by_replicate {
            out.push_str(&format!(" {sr:.1} |"));
        }
        out.push_str(&format!(
            " {:.1} ± {:.1} | {:.1} [{:.1}, {:.1}] | {:.3} |\n",
            c.sr_mean, c.sr_std, c.pooled_sr, c.pooled_sr_ci_low, c.pooled_sr_ci_high, c.spl_mean
        ));
    }
    out.push_str(
        "\nstd: sample standard deviation over the replicates (training seeds); the pooled interval is \
        Wilson's over all their trials and measures trial noise only.\n\n",
    );
    for (robot, ranked) in ranking_by_mean(layout, cells) {
        let order: Vec<String> =
            ranked.iter().map(|(m, sr)| format!("{} {sr:.1}", display(&layout.methods, m))).collect();
        out.push_str(&format!("- **{}** by mean SR: {}\n", display(&layout.robots, &robot), order.join(" > ")));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(method: &str, robot: &str, trial: u32, success: bool) -> TrialRecord {
        TrialRecord {
            experiment: "table3".into(),
            method: method.into(),
            robot: robot.into(),
            trial,
            seed: 0,
            environment: 0,
            level: 0,
            success,
            geodesic_m: 2.0,
            path_m: if success { 2.5 } else { 4.0 },
            steps: 100,
            collisions: 0,
            final_distance_m: if success { 0.3 } else { 2.0 },
            termination: "timeout".into(),
            failure: if success { "none" } else { "timeout" }.into(),
            wall_s: 0.0,
            speed_to_goal_mps: 0.5,
        }
    }

    /// `successes` of `n` trials of `method` on `robot`.
    fn cell(method: &str, robot: &str, successes: usize, n: usize) -> Vec<TrialRecord> {
        (0..n).map(|i| record(method, robot, i as u32, i < successes)).collect()
    }

    fn layout() -> TableLayout {
        TableLayout {
            table: "table3".into(),
            title: "Table III".into(),
            methods: vec![("bct".into(), "BCT".into()), ("xnav".into(), "X-Nav".into())],
            references: vec![("expert".into(), "Expert".into())],
            robots: vec![("jackal".into(), "Jackal".into()), ("create3".into(), "Create3".into())],
        }
    }

    #[test]
    fn mean_and_sample_std_match_hand_computed_values() {
        // 70, 80, 90: mean 80, sample variance (100 + 0 + 100) / 2 = 100.
        let (mean, std) = mean_and_sample_std(&[70.0, 80.0, 90.0]);
        assert!((mean - 80.0).abs() < 1e-12 && (std - 10.0).abs() < 1e-12, "{mean} {std}");
        assert_eq!(mean_and_sample_std(&[42.0]), (42.0, 0.0));
        assert_eq!(mean_and_sample_std(&[]), (0.0, 0.0));
    }

    #[test]
    fn cells_pool_every_replicate_and_keep_only_cells_all_of_them_evaluated() {
        let first = [
            cell("bct", "jackal", 8, 10),
            cell("xnav", "jackal", 6, 10),
            cell("xnav", "create3", 5, 10),
            cell("expert", "jackal", 7, 10),
        ]
        .concat();
        // The second replicate did not evaluate X-Nav on Create3.
        let second =
            [cell("bct", "jackal", 6, 10), cell("xnav", "jackal", 9, 10), cell("expert", "jackal", 7, 10)].concat();
        let cells = replicate_cells(&layout(), &[first, second]);
        let names: Vec<(&str, &str)> = cells.iter().map(|c| (c.method.as_str(), c.robot.as_str())).collect();
        assert_eq!(names, [("bct", "jackal"), ("xnav", "jackal"), ("expert", "jackal")]);
        let bct = &cells[0];
        assert_eq!(bct.sr_by_replicate, [80.0, 60.0]);
        assert!((bct.sr_mean - 70.0).abs() < 1e-12);
        assert!((bct.sr_std - 200f64.sqrt()).abs() < 1e-9, "{}", bct.sr_std);
        assert_eq!(bct.trials, 20);
        assert!((bct.pooled_sr - 70.0).abs() < 1e-12);
        let (lo, hi) = wilson_interval(14, 20);
        assert!((bct.pooled_sr_ci_low - 100.0 * lo).abs() < 1e-9 && (bct.pooled_sr_ci_high - 100.0 * hi).abs() < 1e-9);
        assert!(cells[2].reference && !cells[1].reference);
        // SPL of BCT's first replicate: 8 of 10 succeed at 2 / 2.5 = 0.8.
        assert!((bct.spl_mean - 0.5 * (0.64 + 0.48)).abs() < 1e-9, "{}", bct.spl_mean);
    }

    #[test]
    fn the_ranking_is_by_mean_sr_and_leaves_the_reference_rows_out() {
        let first =
            [cell("bct", "jackal", 8, 10), cell("xnav", "jackal", 6, 10), cell("expert", "jackal", 10, 10)].concat();
        let second =
            [cell("bct", "jackal", 6, 10), cell("xnav", "jackal", 9, 10), cell("expert", "jackal", 10, 10)].concat();
        let cells = replicate_cells(&layout(), &[first, second]);
        let ranking = ranking_by_mean(&layout(), &cells);
        assert_eq!(ranking.len(), 1, "Create3 has no cell");
        let order: Vec<&str> = ranking[0].1.iter().map(|(m, _)| m.as_str()).collect();
        assert_eq!(order, ["xnav", "bct"], "X-Nav 75 > BCT 70; the Expert's 100 is not ranked");
        let markdown = replicates_markdown(&layout(), &["seed 0".into(), "seed 1".into()], &cells);
        assert!(markdown.contains("| X-Nav | Jackal | 60.0 | 90.0 | 75.0 ± 21.2 |"), "{markdown}");
        assert!(markdown.contains("| *Expert* | Jackal |"), "{markdown}");
        assert!(markdown.contains("- **Jackal** by mean SR: X-Nav 75.0 > BCT 70.0"), "{markdown}");
    }
}
