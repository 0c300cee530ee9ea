//! The evaluation protocol of Section VI.A: trials of one method on one robot unseen in training.
//!
//! Trial `i` takes environment `i mod N` of the suite and draws its start and goal on the field's
//! boundary from a seed of (experiment, robot, i), so every method faces exactly the same trials;
//! the pair is redrawn until the robot's footprint can connect them, and the geodesic shortest
//! path ℓ is recorded for SPL. Quadrupeds walk on the suite's rough terrain, wheeled robots on
//! flat ground. A trial lasts `max_steps` control steps or until a fall, and succeeds when it ends
//! within `success_radius` of the goal.
//!
//! In a house suite (Table IV) trial `i` takes house `i mod H` and its start/goal pair
//! `(i / H) mod P`, the pairs drawn once per house and robot footprint from the suite's seed in
//! the house's free space, at least `min_geodesic_distance` apart along the path.
//!
//! Trials run in fixed batches of [`TRIAL_BATCH`] (never a thread-count-dependent size): one
//! batched network evaluation serves the batch, a sampling policy's noise is seeded per batch, and
//! so the records do not depend on the number of threads.
//!
//! `worlds`: where trials take place (fields and houses, the shared start/goal pairs, the
//! [`TrialPlan`]); `run`: the batched trial loop and the [`Driver`] through which every row (a
//! student's [`Policy`](crate::student::policy::Policy), the Planner, the Expert) plugs in;
//! `feasibility`: whether a robot can finish a suite's trials (speed and circumscribed footprint).

pub mod feasibility;
pub mod run;
pub mod worlds;

pub use feasibility::{Feasibility, feasibility, impassable_trials, passable, speed_limit, trial_lengths};
pub use run::{
    Driver, ExpertDriver, PlannerDriver, StudentDriver, TRIAL_BATCH, TrialPath, WalkingPlannerDriver, run_trials,
};
pub use worlds::{
    HouseFloor, HouseWorld, TrialPlan, TrialWorld, TrialWorlds, draw_shared_pair, footprint_radius, group_of_model,
    house_floor, house_world, shared_pair_lengths, trial_world,
};
