//! What one training step of a student sees: observation windows and target chunks, with their
//! masks, as flat row-major buffers.

/// A batch, row-major: `laser` [B, L_o, laser], `history` [B, L_o, history],
/// `proprioception_goal` [B, L_o, proprioception + goal], `target` and `mask` [B, L_a, actions].
pub struct ChunkBatch {
    /// Samples B.
    pub batch: usize,
    /// Observations per sample L_o.
    pub observation_steps: usize,
    /// Actions per chunk L_a.
    pub chunk_length: usize,
    /// Laser scans, [B, L_o, laser].
    pub laser: Vec<f32>,
    /// Histories, [B, L_o, history].
    pub history: Vec<f32>,
    /// Proprioception and goal, [B, L_o, proprioception + goal].
    pub proprioception_goal: Vec<f32>,
    /// Demonstrated chunks, [B, L_a, actions].
    pub target: Vec<f32>,
    /// 1 where a target counts, 0 past an episode's end or on a dimension the robot does not use.
    pub mask: Vec<f32>,
}
