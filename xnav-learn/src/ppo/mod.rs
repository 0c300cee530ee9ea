//! Stage 1: PPO experts with privileged observations (Section IV.A.5, V.A).

pub mod algorithm;
pub mod checkpoint;
pub mod environment;
pub mod evaluate;
pub mod gae;
pub mod grad;
pub mod locomotion;
pub mod model;
pub mod normalizer;
pub mod point_mass;
pub mod run;
pub mod setup;
pub mod storage;
pub mod train;
pub mod walking;
pub mod warm_start;
