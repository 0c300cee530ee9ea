//! Demonstrations as training samples of a chunking student.
//!
//! Sample (episode, t): the observations of steps t−L_o+1 … t (before an episode's first step,
//! its first observation repeated: the same window a policy holds at the start of an episode)
//! and the target chunk, the actions of steps t … t+L_a−1. Steps past the episode's end are
//! padding: their mask is 0, so they are never learned, and neither are the unified action
//! dimensions the robot does not use.
//!
//! Inputs and targets are standardised per dimension with statistics of the training episodes;
//! the statistics travel with the policy.

use serde::{Deserialize, Serialize};

use xnav_core::rng::{Rng, derive};
use xnav_core::task::demos::DemoSet;
use xnav_core::task::layout::{Layout, unified_action_layout};

use super::batch::ChunkBatch;

use crate::error::LearnError;

/// Per-dimension mean and standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardizer {
    /// Mean of each dimension.
    pub mean: Vec<f32>,
    /// Standard deviation of each dimension (at least 0.01).
    pub std: Vec<f32>,
}

/// Below this a dimension is treated as constant (a wheeled robot's zero joint slots).
const STD_FLOOR: f32 = 1e-2;

impl Standardizer {
    /// Statistics of `rows` (each `width` long), counting entry k of a row only where
    /// `valid(row, k)`.
    pub fn fit(rows: impl Iterator<Item = (Vec<f32>, Vec<bool>)>, width: usize) -> Self {
        let mut n = vec![0f64; width];
        let mut sum = vec![0f64; width];
        let mut sq = vec![0f64; width];
        for (row, valid) in rows {
            for k in 0..width {
                if valid[k] {
                    let x = f64::from(row[k]);
                    n[k] += 1.0;
                    sum[k] += x;
                    sq[k] += x * x;
                }
            }
        }
        let mean: Vec<f64> = (0..width).map(|k| if n[k] > 0.0 { sum[k] / n[k] } else { 0.0 }).collect();
        let std = (0..width)
            .map(|k| {
                if n[k] > 0.0 {
                    ((sq[k] / n[k] - mean[k] * mean[k]).max(0.0).sqrt() as f32).max(STD_FLOOR)
                } else {
                    1.0
                }
            })
            .collect();
        Self { mean: mean.into_iter().map(|m| m as f32).collect(), std }
    }

    /// Whether statistics read from a file standardise vectors of `width` values.
    pub fn check(&self, what: &str, width: usize) -> Result<(), LearnError> {
        if self.mean.len() != width || self.std.len() != width {
            return Err(LearnError::Invalid(format!(
                "the {what} normalization holds {} means and {} deviations for {width} values",
                self.mean.len(),
                self.std.len()
            )));
        }
        if let Some(k) = self
            .mean
            .iter()
            .position(|m| !m.is_finite())
            .or_else(|| self.std.iter().position(|s| !(s.is_finite() && *s > 0.0)))
        {
            return Err(LearnError::Invalid(format!(
                "the {what} normalization's value {k} is not finite, or its deviation not positive"
            )));
        }
        Ok(())
    }

    /// The standardisation that leaves `width` values as they are.
    pub fn identity(width: usize) -> Self {
        Self { mean: vec![0.0; width], std: vec![1.0; width] }
    }

    /// Standardises `x` in place (its width a multiple of the dimensions).
    pub fn apply(&self, x: &mut [f32]) {
        for (i, v) in x.iter_mut().enumerate() {
            let k = i % self.mean.len();
            *v = (*v - self.mean[k]) / self.std[k];
        }
    }

    /// Undoes [`Self::apply`] in place.
    pub fn invert(&self, x: &mut [f32]) {
        for (i, v) in x.iter_mut().enumerate() {
            let k = i % self.mean.len();
            *v = *v * self.std[k] + self.mean[k];
        }
    }
}

/// Standardisation of observations and actions, fitted on training episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// Of the unified observation.
    pub observation: Standardizer,
    /// Of the unified action.
    pub action: Standardizer,
}

impl Normalization {
    /// Fitted on the steps of `episodes` of `set` (the action only on the dimensions a robot uses).
    pub fn fit(set: &DemoSet, episodes: &[usize]) -> Self {
        let d = set.observation_size();
        let a = unified_action_layout().size();
        let obs_rows = episodes
            .iter()
            .flat_map(|&e| set.episodes[e].observations.chunks(d).map(move |r| (r.to_vec(), vec![true; d])));
        let act_rows = episodes.iter().flat_map(|&e| {
            let mask = set.episodes[e].action_mask();
            set.episodes[e].actions.chunks(a).map(move |r| (r.to_vec(), mask.clone()))
        });
        Self { observation: Standardizer::fit(obs_rows, d), action: Standardizer::fit(act_rows, a) }
    }
}

/// Episodes split into training and validation, by a seeded shuffle.
pub fn split_episodes(episodes: usize, validation_fraction: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let mut order: Vec<usize> = (0..episodes).collect();
    Rng::new(seed).shuffle(&mut order);
    let validation =
        if episodes >= 2 { ((episodes as f64 * validation_fraction).round() as usize).min(episodes - 1) } else { 0 };
    let (val, train) = order.split_at(validation);
    let (mut train, mut val) = (train.to_vec(), val.to_vec());
    train.sort_unstable();
    val.sort_unstable();
    (train, val)
}

/// Where each input of a student sits in the unified observation.
#[derive(Debug, Clone)]
pub struct InputSlices {
    /// (start, length) of the laser scan.
    pub laser: (usize, usize),
    /// (start, length) of the history.
    pub history: (usize, usize),
    /// (start, length) of the proprioception.
    pub proprioception: (usize, usize),
    /// (start, length) of the goal.
    pub goal: (usize, usize),
    /// The gait phase, when the unified space has one; it enters the proprioception encoder.
    pub gait_clock: Option<(usize, usize)>,
}

impl InputSlices {
    /// The slices of `layout` (the unified observation's).
    pub fn of(layout: &Layout) -> Self {
        let find = |name: &str| layout.slice(name).map(|s| (s.start, s.len));
        let get = |name: &str| find(name).unwrap_or_else(|| panic!("the unified layout has a {name:?} slice"));
        Self {
            laser: get("laser"),
            history: get("history"),
            proprioception: get("proprioception"),
            goal: get("goal"),
            gait_clock: find("gait_clock"),
        }
    }
}

/// Appends one standardised observation's encoder inputs to the batch vectors.
pub fn push_inputs(
    slices: &InputSlices,
    obs: &[f32],
    laser: &mut Vec<f32>,
    history: &mut Vec<f32>,
    proprioception_goal: &mut Vec<f32>,
) {
    let part = |(s, n): (usize, usize)| &obs[s..s + n];
    laser.extend_from_slice(part(slices.laser));
    history.extend_from_slice(part(slices.history));
    proprioception_goal.extend_from_slice(part(slices.proprioception));
    if let Some(clock) = slices.gait_clock {
        proprioception_goal.extend_from_slice(part(clock));
    }
    proprioception_goal.extend_from_slice(part(slices.goal));
}

/// The samples of a set of episodes, standardised once.
pub struct ChunkSamples {
    slices: InputSlices,
    observation_size: usize,
    observation_steps: usize,
    chunk_length: usize,
    /// Per episode: standardised observations, standardised actions, its mask.
    episodes: Vec<(Vec<f32>, Vec<f32>, Vec<bool>)>,
    /// (episode, step) of every sample.
    pub index: Vec<(usize, usize)>,
}

impl ChunkSamples {
    /// Every (episode, step) of `episodes` as a sample: windows of `observation_steps`, chunks of `chunk_length`.
    pub fn new(
        set: &DemoSet,
        episodes: &[usize],
        norm: &Normalization,
        observation_steps: usize,
        chunk_length: usize,
    ) -> Self {
        let mut data = Vec::new();
        let mut index = Vec::new();
        for (k, &e) in episodes.iter().enumerate() {
            let ep = &set.episodes[e];
            let mut obs = ep.observations.clone();
            norm.observation.apply(&mut obs);
            let mut act = ep.actions.clone();
            norm.action.apply(&mut act);
            data.push((obs, act, ep.action_mask()));
            index.extend((0..ep.steps()).map(|t| (k, t)));
        }
        Self {
            slices: InputSlices::of(&set.observation),
            observation_size: set.observation_size(),
            observation_steps,
            chunk_length,
            episodes: data,
            index,
        }
    }

    /// Samples.
    pub fn len(&self) -> usize {
        self.index.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// The batch of samples `which` (indices into [`Self::index`]).
    pub fn batch(&self, which: &[usize]) -> ChunkBatch {
        let (d, lo, la) = (self.observation_size, self.observation_steps, self.chunk_length);
        let a = unified_action_layout().size();
        let mut b = ChunkBatch {
            batch: which.len(),
            observation_steps: lo,
            chunk_length: la,
            laser: Vec::new(),
            history: Vec::new(),
            proprioception_goal: Vec::new(),
            target: Vec::new(),
            mask: Vec::new(),
        };
        for &i in which {
            let (e, t) = self.index[i];
            let (obs, act, mask) = &self.episodes[e];
            let steps = act.len() / a;
            for j in 0..lo {
                let s = (t + j + 1).saturating_sub(lo);
                push_inputs(
                    &self.slices,
                    &obs[s * d..(s + 1) * d],
                    &mut b.laser,
                    &mut b.history,
                    &mut b.proprioception_goal,
                );
            }
            for j in 0..la {
                let s = t + j;
                if s < steps {
                    b.target.extend_from_slice(&act[s * a..(s + 1) * a]);
                    b.mask.extend(mask.iter().map(|&m| if m { 1.0 } else { 0.0 }));
                } else {
                    b.target.extend(std::iter::repeat_n(0.0, a));
                    b.mask.extend(std::iter::repeat_n(0.0, a));
                }
            }
        }
        b
    }

    /// The sample order of one epoch: a shuffle seeded by (seed, epoch).
    pub fn epoch_order(&self, seed: u64, epoch: usize) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.len()).collect();
        Rng::new(derive(seed, &["epoch", &epoch.to_string()])).shuffle(&mut order);
        order
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use xnav_core::config::robot::RobotGroup;
    use xnav_core::task::demos::DemoEpisode;

    fn set() -> DemoSet {
        let layout = Layout::from_terms(&[("goal", 2), ("proprioception", 1), ("history", 1), ("laser", 1)]);
        // Observation of step t: every value is t; action of step t: every value is 10 + t.
        let steps = 3;
        let episode = DemoEpisode {
            episode_id: 0,
            expert_id: "wheeled".into(),
            group: RobotGroup::Wheeled,
            embodiment_id: 0,
            level: 0,
            success: true,
            final_goal_distance: 0.0,
            observations: (0..steps).flat_map(|t| std::iter::repeat_n(t as f32, 5)).collect(),
            actions: (0..steps).flat_map(|t| std::iter::repeat_n(10.0 + t as f32, 14)).collect(),
        };
        DemoSet { observation: layout, episodes: vec![episode] }
    }

    fn identity() -> Normalization {
        Normalization { observation: Standardizer::identity(5), action: Standardizer::identity(14) }
    }

    #[test]
    fn windows_repeat_the_first_observation_and_padding_is_masked() {
        let set = set();
        let samples = ChunkSamples::new(&set, &[0], &identity(), 2, 2);
        assert_eq!(samples.index, vec![(0, 0), (0, 1), (0, 2)]);
        // Step 0: the window is (obs 0, obs 0); step 2: (obs 1, obs 2).
        let b = samples.batch(&[0, 2]);
        assert_eq!(b.laser, vec![0.0, 0.0, 1.0, 2.0]);
        assert_eq!(b.proprioception_goal.len(), 2 * 2 * 3);
        // Step 2's chunk: action 2, then padding.
        let second = &b.target[2 * 14..];
        assert_eq!(&second[..14], &[12.0; 14]);
        assert_eq!(&second[14..], &[0.0; 14]);
        let mask = &b.mask[2 * 14..];
        // A wheeled robot uses the first two dimensions; the padded step uses none.
        assert_eq!(mask[..14].iter().sum::<f32>(), 2.0);
        assert_eq!((mask[0], mask[1], mask[2]), (1.0, 1.0, 0.0));
        assert_eq!(mask[14..].iter().sum::<f32>(), 0.0);
    }

    #[test]
    fn action_statistics_ignore_unused_dimensions() {
        let mut set = set();
        // Garbage in the quadruped slots of a wheeled robot must not move their statistics.
        for (i, a) in set.episodes[0].actions.iter_mut().enumerate() {
            if i % 14 >= 2 {
                *a = 1e6;
            }
        }
        let n = Normalization::fit(&set, &[0]);
        assert!((n.action.mean[0] - 11.0).abs() < 1e-5);
        assert_eq!((n.action.mean[5], n.action.std[5]), (0.0, 1.0));
        let mut x = vec![11.0f32];
        n.observation.apply(&mut x);
        n.observation.invert(&mut x);
        assert!((x[0] - 11.0).abs() < 1e-5);
    }

    #[test]
    fn the_split_is_seeded_and_keeps_a_training_episode() {
        let (train, val) = split_episodes(20, 0.25, 1);
        assert_eq!((train.len(), val.len()), (15, 5));
        assert_eq!(split_episodes(20, 0.25, 1), (train, val));
        assert_eq!(split_episodes(1, 0.4, 1), (vec![0], vec![]));
    }
}
