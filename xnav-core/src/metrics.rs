//! The evaluation metrics of Section VI.A as pure functions over trial records: success rate,
//! SPL (Anderson et al. 2018), and their 95% intervals (Wilson for a proportion, a seeded
//! percentile bootstrap for SPL's mean).

use serde::{Deserialize, Serialize};

use crate::rng::Rng;

/// One trial's outcome: a row of `trials.parquet`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// The experiment (its table).
    pub experiment: String,
    /// The method (the row).
    pub method: String,
    /// The robot (the column).
    pub robot: String,
    /// The trial's index.
    pub trial: u32,
    /// The method's own random stream for this trial's batch (a sampling policy's noise).
    pub seed: u64,
    /// The suite environment (or house) it ran in.
    pub environment: u32,
    /// Its curriculum level.
    pub level: u32,
    /// Whether it ended within the success radius.
    pub success: bool,
    /// ℓ, the geodesic shortest path from start to goal [m].
    pub geodesic_m: f64,
    /// ρ, the planar path the base travelled [m].
    pub path_m: f64,
    /// Control steps.
    pub steps: u32,
    /// Steps on which the trunk or base touched an obstacle.
    pub collisions: u32,
    /// Distance to the goal at the end [m].
    pub final_distance_m: f64,
    /// `timeout` (the trial ran its steps), `fell`, or `diverged` (the simulation blew up).
    pub termination: String,
    /// Why it failed: `none` (a success), `timeout`, `stuck`, `fell` or `diverged`
    /// (`crate::task::failure`); `unrecorded` in records written before the field existed.
    pub failure: String,
    /// The trial's share of its batch's wall time [s]; not part of any table.
    pub wall_s: f64,
    /// How fast it came toward the goal [m/s]: the straight-line distance covered until it
    /// first came within the success radius, over the time that took (over the whole trial if
    /// it never did); NaN in records written before the field existed.
    pub speed_to_goal_mps: f64,
}

/// S_i ℓ_i / max(ρ_i, ℓ_i): 0 for a failure, 1 for a success along the shortest path.
pub fn spl_term(success: bool, geodesic: f64, path: f64) -> f64 {
    if success && geodesic > 0.0 { geodesic / path.max(geodesic) } else { 0.0 }
}

/// Fraction of successful trials (0 for none).
pub fn success_rate(records: &[TrialRecord]) -> f64 {
    if records.is_empty() { 0.0 } else { records.iter().filter(|r| r.success).count() as f64 / records.len() as f64 }
}

/// SPL = (1/N) Σ S_i ℓ_i / max(ρ_i, ℓ_i).
pub fn spl(records: &[TrialRecord]) -> f64 {
    if records.is_empty() {
        0.0
    } else {
        records.iter().map(|r| spl_term(r.success, r.geodesic_m, r.path_m)).sum::<f64>() / records.len() as f64
    }
}

/// The 95% Wilson score interval of `successes` in `n` trials.
pub fn wilson_interval(successes: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054;
    let (n, p) = (n as f64, successes as f64 / n as f64);
    let denominator = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denominator;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denominator;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// A 95% percentile-bootstrap interval of the mean of `values`, from `resamples` resamples
/// drawn from `seed`.
pub fn bootstrap_mean_interval(values: &[f64], resamples: usize, seed: u64) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let mut rng = Rng::new(seed);
    let n = values.len();
    let mut means: Vec<f64> =
        (0..resamples).map(|_| (0..n).map(|_| values[rng.below(n as u64) as usize]).sum::<f64>() / n as f64).collect();
    means.sort_by(f64::total_cmp);
    let at = |q: f64| means[((q * (resamples - 1) as f64).round() as usize).min(resamples - 1)];
    (at(0.025), at(0.975))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trial(success: bool, geodesic: f64, path: f64) -> TrialRecord {
        TrialRecord {
            experiment: "t".into(),
            method: "m".into(),
            robot: "r".into(),
            trial: 0,
            seed: 0,
            environment: 0,
            level: 0,
            success,
            geodesic_m: geodesic,
            path_m: path,
            steps: 1,
            collisions: 0,
            final_distance_m: 0.0,
            termination: "timeout".into(),
            failure: if success { "none" } else { "timeout" }.into(),
            wall_s: 0.0,
            speed_to_goal_mps: 0.5,
        }
    }

    #[test]
    fn spl_of_hand_built_trials() {
        // The optimal straight path: 1. A failure: 0 whatever its path. Twice the optimum: 0.5.
        assert_eq!(spl_term(true, 7.0, 7.0), 1.0);
        assert_eq!(spl_term(false, 7.0, 7.0), 0.0);
        assert_eq!(spl_term(true, 5.0, 10.0), 0.5);
        // A path shorter than the geodesic (the footprint-inflated plan is conservative) caps at 1.
        assert_eq!(spl_term(true, 5.0, 4.9), 1.0);
        let records = [trial(true, 6.0, 6.0), trial(false, 6.0, 3.0), trial(true, 4.0, 8.0), trial(false, 9.0, 20.0)];
        assert!((spl(&records) - (1.0 + 0.0 + 0.5 + 0.0) / 4.0).abs() < 1e-12);
        assert_eq!(success_rate(&records), 0.5);
        assert_eq!((spl(&[]), success_rate(&[])), (0.0, 0.0));
    }

    #[test]
    fn wilson_interval_matches_hand_computed_values() {
        // 8 of 10: the textbook interval is (0.4902, 0.9433).
        let (lo, hi) = wilson_interval(8, 10);
        assert!((lo - 0.4902).abs() < 1e-4 && (hi - 0.9433).abs() < 1e-4, "({lo}, {hi})");
        // 0 of 20: the lower end is 0 and the upper end is z²/(n + z²) = 0.1611.
        let (lo, hi) = wilson_interval(0, 20);
        assert!(lo == 0.0 && (hi - 0.1611).abs() < 1e-4, "({lo}, {hi})");
        let (lo, hi) = wilson_interval(20, 20);
        assert!(hi == 1.0 && (lo - 0.8389).abs() < 1e-4, "({lo}, {hi})");
    }

    #[test]
    fn the_bootstrap_interval_brackets_the_mean_and_narrows_with_n() {
        let values: Vec<f64> = (0..200).map(|i| if i % 4 == 0 { 0.8 } else { 0.0 }).collect();
        let mean = values.iter().sum::<f64>() / 200.0;
        let (lo, hi) = bootstrap_mean_interval(&values, 2000, 1);
        assert!(lo < mean && mean < hi, "({lo}, {hi}) around {mean}");
        // The normal approximation: σ² = 0.25 · 0.8² − 0.2² = 0.12, ± 1.96 σ/√n = ± 0.048.
        assert!(((hi - lo) / 2.0 - 1.96 * 0.12f64.sqrt() / 200f64.sqrt()).abs() < 0.008, "({lo}, {hi})");
        let (lo4, hi4) = bootstrap_mean_interval(&values[..20], 2000, 1);
        assert!(hi4 - lo4 > 2.0 * (hi - lo));
        assert_eq!(bootstrap_mean_interval(&values, 500, 3), bootstrap_mean_interval(&values, 500, 3));
        let (lo, hi) = bootstrap_mean_interval(&[0.4; 10], 100, 1);
        assert!((lo - 0.4).abs() < 1e-12 && (hi - 0.4).abs() < 1e-12, "a constant has no spread: ({lo}, {hi})");
    }
}
