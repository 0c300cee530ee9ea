//! Worlds without physics: obstacle fields generated from environment files, their terrain, and
//! shortest paths for SPL and clearance for path tracking. `crate::sim::scene` builds them in rapier.

pub mod clearance;
pub mod field;
pub mod house;
pub mod mesh;
pub mod pairs;
pub mod paths;
