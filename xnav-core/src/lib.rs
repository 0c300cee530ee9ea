//! xnav: cross-embodiment navigation experiments, from RON files to SR/SPL tables.

pub mod config;
pub mod fsutil;
pub mod metrics;
pub mod numerics;
pub mod plot;
pub mod render;
pub mod rng;
pub mod robot;
pub mod sim;
pub mod task;
pub mod world;
