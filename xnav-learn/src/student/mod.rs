//! Stage 2: students in the unified observation/action space (Section IV.B).

pub mod chunks;
pub mod fit;
pub mod navact;
