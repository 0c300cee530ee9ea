//! Small value types shared by several config files. All quantities are SI: metres, kilograms,
//! seconds, radians, newton-metres.

use serde::{Deserialize, Serialize};

use super::validate::Validator;

/// A closed interval `[min, max]`, sampled uniformly where it is randomized.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// The lower bound.
    pub min: f64,
    /// The upper bound.
    pub max: f64,
}

impl Range {
    /// Whether `value` lies in the interval.
    pub fn contains(&self, value: f64) -> bool {
        self.min <= value && value <= self.max
    }

    /// Checks `min <= max` (both finite) and, with `positive`, that `min > 0`.
    pub fn check(&self, v: &mut Validator, unit: &str, positive: bool) {
        if !(self.min.is_finite() && self.max.is_finite()) {
            v.error(format!("bounds must be finite numbers of {unit}, got [{}, {}]", self.min, self.max));
        } else if self.min > self.max {
            v.error(format!(
                "min ({}) exceeds max ({}); swap them or write the interval as (min: {}, max: {})",
                self.min, self.max, self.max, self.min
            ));
        } else if positive && self.min <= 0.0 {
            v.error(format!(
                "must lie above zero (a physical {unit} quantity), got min {}; raise min above 0",
                self.min
            ));
        }
    }
}

/// An inclusive interval of whole numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CountRange {
    /// The smallest count.
    pub min: u32,
    /// The largest count.
    pub max: u32,
}

impl CountRange {
    /// Checks `min <= max`.
    pub fn check(&self, v: &mut Validator) {
        v.ensure(self.min <= self.max, || format!("min ({}) exceeds max ({}); swap them", self.min, self.max));
    }
}

/// A quantity that rises (or falls) linearly with the curriculum level: `level_0` at the lowest
/// level, `level_max` at the highest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LevelRamp {
    /// The value at the lowest level.
    pub level_0: f64,
    /// The value at the highest level.
    pub level_max: f64,
}

impl LevelRamp {
    /// The value at `level` of `levels` (0-based; a single level gives `level_0`).
    pub fn at(&self, level: u32, levels: u32) -> f64 {
        if levels <= 1 {
            return self.level_0;
        }
        let t = f64::from(level.min(levels - 1)) / f64::from(levels - 1);
        self.level_0 + t * (self.level_max - self.level_0)
    }

    /// Checks that both ends are non-negative numbers of `unit`.
    pub fn check(&self, v: &mut Validator, unit: &str) {
        v.non_negative("level_0", self.level_0, unit);
        v.non_negative("level_max", self.level_max, unit);
    }
}

/// A point or offset in a body frame (x forward, y left, z up) [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vec3 {
    /// Forward [m].
    pub x: f64,
    /// Left [m].
    pub y: f64,
    /// Up [m].
    pub z: f64,
}

/// A horizontal extent [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Extent2 {
    /// Along x [m].
    pub x: f64,
    /// Along y [m].
    pub y: f64,
}

impl Extent2 {
    /// Both sides positive and at most 1 km: worlds are planned on 5–10 cm occupancy grids, so
    /// a side of 10⁶ m would need 10¹⁴ cells.
    pub fn check(&self, v: &mut Validator) {
        for (name, side) in [("x", self.x), ("y", self.y)] {
            v.positive(name, side, "m");
            // NaN is `positive`'s to report: only a number above the bound fails here.
            v.field(name, |v| {
                v.ensure(side.partial_cmp(&1000.0) != Some(std::cmp::Ordering::Greater), || {
                    format!("must be at most 1000 m, got {side}: worlds are planned on 5–10 cm occupancy grids")
                })
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_ramp_interpolates_between_its_ends() {
        let ramp = LevelRamp { level_0: 0.0, level_max: 0.08 };
        assert_eq!(ramp.at(0, 6), 0.0);
        assert!((ramp.at(5, 6) - 0.08).abs() < 1e-12);
        assert!((ramp.at(1, 6) - 0.016).abs() < 1e-12);
        assert!((ramp.at(99, 6) - 0.08).abs() < 1e-12, "levels above the top clamp");
        assert_eq!(ramp.at(3, 1), 0.0);
    }

    #[test]
    fn range_rejects_inverted_and_nonpositive_bounds() {
        let mut v = Validator::new();
        Range { min: 2.0, max: 1.0 }.check(&mut v, "kg", true);
        Range { min: -1.0, max: 1.0 }.check(&mut v, "kg", true);
        Range { min: -1.0, max: 1.0 }.check(&mut v, "rad", false);
        let issues = v.into_issues();
        assert_eq!(issues.len(), 2);
        assert!(issues[0].message.contains("min (2) exceeds max (1)"));
        assert!(issues[1].message.contains("above zero"));
    }
}
