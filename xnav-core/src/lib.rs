//! xnav: cross-embodiment navigation experiments, from RON files to SR/SPL tables. This crate
//! holds everything but networks (`xnav-learn`), dataframes (`xnav-data`), orchestration
//! (`xnav-run`) and argv (`xnav-bench`): configs, robots, worlds, physics, sensors, the
//! navigation task and the metrics.

#![warn(missing_docs)]

pub mod config;
pub mod fsutil;
pub mod metrics;
pub mod model_error;
pub mod numerics;
pub mod plot;
pub mod render;
pub mod rng;
pub mod robot;
pub mod sim;
pub mod task;
pub mod world;
