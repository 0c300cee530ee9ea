//! Stage 2: students in the unified observation/action space (Section IV.B).

pub mod batch;
pub mod chunks;
pub mod collect;
pub mod consistency;
pub mod data;
pub mod diffusion;
pub mod edm;
pub mod evaluate;
pub mod file;
pub mod fit;
pub mod init;
pub mod navact;
pub mod nets;
pub mod on_policy;
pub mod policy;
pub mod sensitivity;
pub mod streaming;
pub mod train;
