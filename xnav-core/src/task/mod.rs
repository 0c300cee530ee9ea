//! The navigation MDP of Sections III and IV.A: reward terms, observation layouts and the
//! curriculum. (Episodes and the vectorized environment build on these.)

pub mod curriculum;
pub mod demos;
pub mod env;
pub mod failure;
pub mod gait_check;
pub mod layout;
pub mod locomotion;
pub mod pursuit;
pub mod rewards;
pub mod rollout;
pub mod terminations;
