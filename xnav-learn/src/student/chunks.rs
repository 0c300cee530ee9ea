//! From predicted action chunks to the action executed at each step (Section IV.B.4, eq. 12,
//! and the Table V variants), one strategy per robot kind.
//!
//! A chunk predicted at step t holds the actions for steps t, t+1, …, t+L_a−1. The temporal
//! ensemble averages, for the current step, every stored chunk's prediction of it with weights
//! w_i = exp(−k·i), i = 0 for the oldest (ACT, Zhao et al. 2023: the oldest weighted most).

use std::collections::VecDeque;

use xnav_core::config::method::InferenceStrategy;

/// The per-episode state of a chunking policy's action selection.
#[derive(Debug, Clone)]
pub struct ChunkExecutor {
    /// How chunks become actions (first action, execute a chunk, temporal ensemble).
    pub strategy: InferenceStrategy,
    chunk_length: usize,
    k: f64,
    executed_steps: usize,
    /// Step of the episode.
    step: usize,
    /// (step it was predicted at, its actions), oldest first.
    chunks: VecDeque<(usize, Vec<Vec<f32>>)>,
    /// `ExecuteChunk`: actions still to execute.
    pending: VecDeque<Vec<f32>>,
    predictions: usize,
}

impl ChunkExecutor {
    /// An executor for chunks of `chunk_length` actions: ensemble weight `k` (eq. 12),
    /// `executed_steps` per chunk when executing chunks.
    pub fn new(strategy: InferenceStrategy, chunk_length: usize, k: f64, executed_steps: usize) -> Self {
        Self {
            strategy,
            chunk_length,
            k,
            executed_steps: executed_steps.clamp(1, chunk_length),
            step: 0,
            chunks: VecDeque::new(),
            pending: VecDeque::new(),
            predictions: 0,
        }
    }

    /// A new episode: nothing predicted yet.
    pub fn reset(&mut self) {
        self.step = 0;
        self.chunks.clear();
        self.pending.clear();
    }

    /// Whether this step needs a new chunk before [`Self::act`].
    pub fn needs_prediction(&self) -> bool {
        match self.strategy {
            InferenceStrategy::ExecuteChunk => self.pending.is_empty(),
            InferenceStrategy::FirstAction | InferenceStrategy::TemporalEnsemble => true,
        }
    }

    /// Hands over the chunk predicted at this step (`chunk_length` actions).
    pub fn push(&mut self, chunk: Vec<Vec<f32>>) {
        assert_eq!(chunk.len(), self.chunk_length, "a chunk holds chunk_length actions");
        self.predictions += 1;
        match self.strategy {
            InferenceStrategy::ExecuteChunk => self.pending.extend(chunk.into_iter().take(self.executed_steps)),
            InferenceStrategy::FirstAction => {
                self.chunks.clear();
                self.chunks.push_back((self.step, chunk));
            }
            InferenceStrategy::TemporalEnsemble => {
                self.chunks.push_back((self.step, chunk));
                // A chunk older than L_a steps has no prediction for this step or later ones.
                while self.chunks.front().is_some_and(|(t, _)| t + self.chunk_length <= self.step) {
                    self.chunks.pop_front();
                }
            }
        }
    }

    /// The action of this step; advances to the next step.
    pub fn act(&mut self) -> Vec<f32> {
        let action = match self.strategy {
            InferenceStrategy::ExecuteChunk => {
                self.pending.pop_front().expect("push a chunk when needs_prediction() says so")
            }
            InferenceStrategy::FirstAction => self.chunks.back().expect("push a chunk first").1[0].clone(),
            InferenceStrategy::TemporalEnsemble => {
                let live: Vec<&(usize, Vec<Vec<f32>>)> =
                    self.chunks.iter().filter(|(t, _)| self.step < t + self.chunk_length).collect();
                let weights = ensemble_weights(live.len(), self.k);
                let width = live[0].1[0].len();
                let mut mean = vec![0.0f64; width];
                for ((t, chunk), w) in live.iter().zip(&weights) {
                    for (m, a) in mean.iter_mut().zip(&chunk[self.step - t]) {
                        *m += w * f64::from(*a);
                    }
                }
                mean.into_iter().map(|m| m as f32).collect()
            }
        };
        self.step += 1;
        action
    }

    /// Network evaluations so far (for the cost of a strategy: evaluations per action).
    pub fn predictions(&self) -> usize {
        self.predictions
    }
}

/// eq. 12's normalised weights for `n` predictions, oldest first: exp(−k·i) / Σ.
pub fn ensemble_weights(n: usize, k: f64) -> Vec<f64> {
    let raw: Vec<f64> = (0..n).map(|i| (-k * i as f64).exp()).collect();
    let total: f64 = raw.iter().sum();
    raw.into_iter().map(|w| w / total).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chunk predicted at step t whose action for step s is [100·t + s].
    fn chunk(t: usize, length: usize) -> Vec<Vec<f32>> {
        (0..length).map(|j| vec![(100 * t + t + j) as f32]).collect()
    }

    #[test]
    fn weights_favour_the_oldest_and_sum_to_one() {
        let w = ensemble_weights(3, 0.5);
        let e = [1.0, (-0.5f64).exp(), (-1.0f64).exp()];
        let total: f64 = e.iter().sum();
        for (a, b) in w.iter().zip(e) {
            assert!((a - b / total).abs() < 1e-12);
        }
        assert!(w[0] > w[1] && w[1] > w[2]);
        assert_eq!(ensemble_weights(1, 1e-4), vec![1.0]);
    }

    #[test]
    fn temporal_ensemble_averages_every_live_prediction_of_this_step() {
        let k = 0.5;
        let mut ex = ChunkExecutor::new(InferenceStrategy::TemporalEnsemble, 3, k, 3);
        // Step 0: only chunk 0 exists.
        ex.push(chunk(0, 3));
        assert_eq!(ex.act(), vec![0.0]);
        // Step 1: chunk 0 says 1, chunk 1 says 101 + 0 = 101; weights for (oldest, newest).
        ex.push(chunk(1, 3));
        let w = ensemble_weights(2, k);
        let a = ex.act()[0] as f64;
        assert!((a - (w[0] * 1.0 + w[1] * 101.0)).abs() < 1e-4, "{a}");
        // Step 2: chunks 0, 1, 2 all predict step 2: 2, 102, 202.
        ex.push(chunk(2, 3));
        let w = ensemble_weights(3, k);
        let a = ex.act()[0] as f64;
        assert!((a - (w[0] * 2.0 + w[1] * 102.0 + w[2] * 202.0)).abs() < 1e-3, "{a}");
        // Step 3: chunk 0 (steps 0..2) has expired; 1, 2, 3 remain.
        ex.push(chunk(3, 3));
        let a = ex.act()[0] as f64;
        assert!((a - (w[0] * 103.0 + w[1] * 203.0 + w[2] * 303.0)).abs() < 1e-3, "{a}");
    }

    #[test]
    fn a_reset_forgets_the_previous_episode() {
        let mut ex = ChunkExecutor::new(InferenceStrategy::TemporalEnsemble, 3, 1e-4, 3);
        ex.push(chunk(0, 3));
        ex.act();
        ex.push(chunk(1, 3));
        ex.act();
        ex.reset();
        ex.push(vec![vec![7.0]; 3]);
        assert_eq!(ex.act(), vec![7.0], "only the new episode's chunk counts");
    }

    #[test]
    fn first_action_takes_the_newest_chunks_first_action() {
        let mut ex = ChunkExecutor::new(InferenceStrategy::FirstAction, 3, 1e-4, 3);
        for t in 0..4 {
            assert!(ex.needs_prediction());
            ex.push(chunk(t, 3));
            assert_eq!(ex.act(), vec![(100 * t + t) as f32]);
        }
        assert_eq!(ex.predictions(), 4);
    }

    #[test]
    fn execute_chunk_predicts_once_per_executed_steps() {
        let mut ex = ChunkExecutor::new(InferenceStrategy::ExecuteChunk, 6, 1e-4, 6);
        let mut actions = Vec::new();
        for t in 0..12 {
            if ex.needs_prediction() {
                ex.push(chunk(t, 6));
            }
            actions.push(ex.act()[0]);
        }
        assert_eq!(ex.predictions(), 2, "one network evaluation per 6 actions");
        assert_eq!(actions[..6], [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(actions[6], 606.0);
    }
}
