//! Stage 1's locomotion layer (issue 45; not in the paper, whose experts map observations to
//! joint targets end to end): one policy per quadruped group that tracks a velocity command from
//! joint targets, trained with PPO on the group's sampled embodiments and legged_gym's rewards
//! (Rudin et al. 2021). A navigation policy on top issues the commands, as Isaac Lab builds its
//! own navigation tasks.

use serde::{Deserialize, Serialize};

use super::super::common::Range;
use super::super::robot::RobotGroup;
use super::super::validate::{Validate, Validator};
use super::{Ppo, RegularizerTerm, Simulation};

/// The locomotion task and its training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Locomotion {
    /// The groups that get a locomotion policy (quadruped groups of `experts.groups`).
    pub groups: Vec<RobotGroup>,
    /// Episode length [s] (legged_gym: 20).
    pub episode_length: f64,
    /// A new command is drawn this often [s] (legged_gym: 10).
    pub command_resampling: f64,
    /// The commands' ranges.
    pub commands: VelocityCommands,
    /// The tracking terms, the task of this layer.
    pub tracking: Vec<TrackingTerm>,
    /// The regularisation terms, as the navigation experts declare theirs.
    pub regularizers: Vec<RegularizerTerm>,
    /// A group's own regularisation terms in place of `regularizers` (absent: those). legged_gym
    /// weighs torques 20× more for A1 (−2e-4) than for ANYmal (−1e-5): at a large quadruped's
    /// torques A1's weight outweighs the tracking terms at every step.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub regularizers_by_group: std::collections::BTreeMap<RobotGroup, Vec<RegularizerTerm>>,
    /// Clip each step's summed reward at 0 (legged_gym's `only_positive_rewards`): early on
    /// the penalties would otherwise teach the policy to end its episodes.
    pub only_positive_rewards: bool,
    /// The ground the policy walks on.
    pub terrain: WalkTerrain,
    /// Random shoves of the trunk; `None` for none.
    #[serde(default)]
    pub push: Option<Push>,
    /// The PPO values of this layer.
    pub ppo: Ppo,
    /// The physics this layer trains and walks in, where it differs from the pipeline's
    /// `simulation` (absent: the pipeline's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simulation: Option<Simulation>,
    /// Sampled embodiments (of a seed training never drew) a finished training walks for its
    /// summary's figures, spread over the levels.
    pub eval_embodiments: usize,
}

/// The ranges velocity commands are drawn from, uniformly, in the trunk's frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VelocityCommands {
    /// Forward speed [m/s].
    pub forward: Range,
    /// Sideways speed [m/s].
    pub lateral: Range,
    /// Yaw rate [rad/s].
    pub yaw: Range,
    /// Share of the draws that command standing still.
    pub standing_share: f64,
    /// Below this planar speed [m/s] a drawn command's planar part is zeroed (legged_gym: 0.2).
    pub min_planar_speed: f64,
}

/// A tracking term: `weight · exp(−error² / sigma)`, error the planar velocity's distance to the
/// command or the yaw rate's (legged_gym's `tracking_lin_vel` and `tracking_ang_vel`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TrackingTerm {
    /// `exp(−‖v_cmd,xy − v_xy‖² / sigma)`.
    TrackingLinVel {
        /// The weight (legged_gym: 1.0).
        weight: f64,
        /// The error scale [m²/s²] (legged_gym: 0.25; not squared).
        sigma: f64,
    },
    /// `exp(−(ω_cmd − ω_z)² / sigma)`.
    TrackingAngVel {
        /// The weight (legged_gym: 0.5).
        weight: f64,
        /// The error scale [rad²/s²] (legged_gym: 0.25).
        sigma: f64,
    },
}

/// The walking ground: the experts' grid's rough terrain at a level, without obstacles, over a
/// square the episodes start at the centre of.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalkTerrain {
    /// The square's side [m]; an episode that walks within 0.5 m of its edge ends as a timeout.
    pub size: f64,
    /// The level every environment starts at.
    pub start_level: u32,
    /// The highest level the curriculum reaches (the experts' grid gives each level's
    /// roughness).
    pub max_level: u32,
    /// Up a level when an episode covered at least this share of the distance its commands
    /// asked for; down when it covered less than half of that share (legged_gym moves on the
    /// distance walked).
    pub promote_share: f64,
}

/// Random shoves: every `interval` the trunk's planar velocity gets a uniform kick of up to
/// `max_speed` in x and y (legged_gym: every 15 s, 1 m/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Time between shoves [s].
    pub interval: f64,
    /// The largest kick per axis [m/s].
    pub max_speed: f64,
}

impl TrackingTerm {
    /// The term's name in logs and `metrics.csv`.
    pub fn name(&self) -> &'static str {
        match self {
            TrackingTerm::TrackingLinVel { .. } => "tracking_lin_vel",
            TrackingTerm::TrackingAngVel { .. } => "tracking_ang_vel",
        }
    }
}

impl Locomotion {
    /// `group`'s regularisation terms: its own list, or `regularizers`.
    pub fn regularizers_of(&self, group: RobotGroup) -> &[RegularizerTerm] {
        self.regularizers_by_group.get(&group).unwrap_or(&self.regularizers)
    }
}

impl Validate for Locomotion {
    fn validate(&self, v: &mut Validator) {
        v.field("regularizers_by_group", |v| {
            for group in self.regularizers_by_group.keys() {
                v.field(&format!("{group:?}"), |v| {
                    v.ensure(self.groups.contains(group), || {
                        format!("{group:?} is not one of `groups`: it has no locomotion policy to train")
                    })
                });
            }
        });
        v.field("groups", |v| {
            v.ensure(!self.groups.is_empty(), || "name at least one quadruped group".into());
            for (i, g) in self.groups.iter().enumerate() {
                v.index(i, |v| {
                    v.ensure(g.kind() == super::super::robot::RobotKind::Quadruped, || {
                        format!(
                            "{} is not a quadruped group: wheeled robots take velocity commands already",
                            g.snake_name()
                        )
                    })
                });
            }
        });
        v.positive("episode_length", self.episode_length, "s");
        v.positive("command_resampling", self.command_resampling, "s");
        v.field("commands", |v| {
            for (name, range) in
                [("forward", self.commands.forward), ("lateral", self.commands.lateral), ("yaw", self.commands.yaw)]
            {
                v.field(name, |v| {
                    v.ensure(range.min.is_finite() && range.max.is_finite() && range.min <= range.max, || {
                        format!("needs min ≤ max, got ({}, {})", range.min, range.max)
                    })
                });
            }
            v.field("standing_share", |v| {
                let s = self.commands.standing_share;
                v.ensure((0.0..=1.0).contains(&s), || format!("must be in [0, 1], got {s}"))
            });
            v.field("min_planar_speed", |v| {
                let s = self.commands.min_planar_speed;
                v.ensure(s.is_finite() && s >= 0.0, || format!("must be ≥ 0 m/s, got {s}"))
            });
        });
        v.field("tracking", |v| v.ensure(!self.tracking.is_empty(), || "declare at least one tracking term".into()));
        v.field("terrain", |v| {
            v.positive("size", self.terrain.size, "m");
            v.field("size", |v| v.ensure(self.terrain.size >= 2.0, || "must be at least 2 m".into()));
            v.field("start_level", |v| {
                v.ensure(self.terrain.start_level <= self.terrain.max_level, || {
                    format!("must be at most max_level ({})", self.terrain.max_level)
                })
            });
            v.positive("promote_share", self.terrain.promote_share, "");
        });
        if let Some(push) = &self.push {
            v.field("push", |v| {
                v.positive("interval", push.interval, "s");
                v.field("max_speed", |v| {
                    v.ensure(push.max_speed.is_finite() && push.max_speed >= 0.0, || "must be ≥ 0 m/s".into())
                });
            });
        }
        v.field("ppo", |v| self.ppo.validate(v));
        if let Some(simulation) = &self.simulation {
            v.field("simulation", |v| simulation.validate(v));
        }
        v.at_least_one("eval_embodiments", self.eval_embodiments as u64);
    }
}
