//! Learning for xnav on burn: Stage 1 PPO experts and Stage 2 students.
//!
//! The burn backend is chosen at run time from the backends compiled in: `flex` (the CPU
//! backend, always) and, behind the cargo features `cuda` and `wgpu`, the GPU ones.

#![warn(missing_docs)]

pub mod device;
pub mod error;
pub mod export;
pub mod ppo;
pub mod student;
pub mod trials;
