//! Running observation normalisation (the empirical normaliser of rsl_rl): per-dimension mean and
//! variance over every observation seen in training, merged batch by batch (Chan et al.), frozen
//! for inference and saved with the checkpoint so a loaded policy sees what it was trained on.

use serde::{Deserialize, Serialize};

use crate::error::LearnError;

/// Running mean and variance of each observation dimension, merged batch by batch (Chan et al.).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    /// Observations seen.
    pub count: f64,
    /// The running mean of each dimension.
    pub mean: Vec<f64>,
    /// Sum of squared deviations from the mean (M2).
    pub m2: Vec<f64>,
    /// Normalised values are clipped to ±this (outliers of a fresh embodiment must not blow up
    /// the first layer).
    pub clip: f64,
    /// Whether statistics are applied at all (`normalize_observations` in RON).
    pub enabled: bool,
}

impl Normalizer {
    /// Statistics of `size` dimensions, none seen yet.
    pub fn new(size: usize, enabled: bool) -> Self {
        Self { count: 0.0, mean: vec![0.0; size], m2: vec![0.0; size], clip: 10.0, enabled }
    }

    /// Dimensions normalised.
    pub fn size(&self) -> usize {
        self.mean.len()
    }

    /// Whether statistics read from a file fit observations of `size` values and are usable.
    pub fn check(&self, size: usize) -> Result<(), LearnError> {
        if self.mean.len() != size || self.m2.len() != size {
            return Err(LearnError::Invalid(format!(
                "the normalizer holds {} means and {} variances for observations of {size} values",
                self.mean.len(),
                self.m2.len()
            )));
        }
        if !(self.count.is_finite() && self.count >= 0.0 && self.clip.is_finite() && self.clip > 0.0) {
            return Err(LearnError::Invalid(format!(
                "the normalizer's count ({}) or clip ({}) is not a finite non-negative number",
                self.count, self.clip
            )));
        }
        if let Some(k) = self.mean.iter().chain(&self.m2).position(|x| !x.is_finite()) {
            return Err(LearnError::Invalid(format!("the normalizer's statistic {k} is not finite")));
        }
        Ok(())
    }

    /// Merges a batch of observations, `rows` × `size()` row-major.
    pub fn update(&mut self, batch: &[f32]) {
        if !self.enabled || batch.is_empty() {
            return;
        }
        let d = self.size();
        let n = (batch.len() / d) as f64;
        for k in 0..d {
            let column = batch.iter().skip(k).step_by(d).map(|x| f64::from(*x));
            let batch_mean = column.clone().sum::<f64>() / n;
            let batch_m2 = column.map(|x| (x - batch_mean) * (x - batch_mean)).sum::<f64>();
            let total = self.count + n;
            let delta = batch_mean - self.mean[k];
            self.mean[k] += delta * n / total;
            self.m2[k] += batch_m2 + delta * delta * self.count * n / total;
        }
        self.count += n;
    }

    /// Dimension `k`'s standard deviation (1 before two observations, at least 0.01).
    pub fn std(&self, k: usize) -> f64 {
        if self.count < 2.0 { 1.0 } else { (self.m2[k] / self.count).sqrt().max(1e-2) }
    }

    /// Normalises `batch` in place (row-major, `size()` columns).
    pub fn apply(&self, batch: &mut [f32]) {
        if !self.enabled || self.count < 2.0 {
            return;
        }
        let d = self.size();
        let scale: Vec<f64> = (0..d).map(|k| 1.0 / self.std(k)).collect();
        for row in batch.chunks_mut(d) {
            for (k, x) in row.iter_mut().enumerate() {
                *x = ((f64::from(*x) - self.mean[k]) * scale[k]).clamp(-self.clip, self.clip) as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_batches_equal_one_batch() {
        let data: Vec<f32> = (0..40).map(|i| ((i * 37) % 11) as f32 * 0.5 - 1.0).collect();
        let mut whole = Normalizer::new(2, true);
        whole.update(&data);
        let mut parts = Normalizer::new(2, true);
        parts.update(&data[..14]);
        parts.update(&data[14..]);
        for k in 0..2 {
            assert!((whole.mean[k] - parts.mean[k]).abs() < 1e-9);
            assert!((whole.std(k) - parts.std(k)).abs() < 1e-9);
        }
    }

    #[test]
    fn normalised_data_has_zero_mean_unit_std() {
        let data: Vec<f32> = (0..1000).map(|i| 3.0 + 2.0 * ((i as f32) * 0.37).sin()).collect();
        let mut n = Normalizer::new(1, true);
        n.update(&data);
        let mut x = data.clone();
        n.apply(&mut x);
        let mean = x.iter().map(|v| f64::from(*v)).sum::<f64>() / 1000.0;
        let var = x.iter().map(|v| (f64::from(*v) - mean).powi(2)).sum::<f64>() / 1000.0;
        assert!(mean.abs() < 1e-4 && (var - 1.0).abs() < 1e-3, "{mean} {var}");
    }

    #[test]
    fn disabled_is_identity() {
        let mut n = Normalizer::new(1, false);
        n.update(&[5.0, 7.0]);
        let mut x = [5.0f32, 7.0];
        n.apply(&mut x);
        assert_eq!(x, [5.0, 7.0]);
    }
}
