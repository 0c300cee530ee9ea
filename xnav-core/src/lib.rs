//! xnav: cross-embodiment navigation experiments, from RON files to SR/SPL tables.

pub mod config;
pub mod fsutil;
pub mod metrics;
pub mod numerics;
pub mod rng;
pub mod robot;
pub mod sim;
pub mod world;
pub mod plot;
pub mod render;
pub mod task;
