//! What one expert is trained on: the settings, the group and its template, the grid, threads and
//! device, and what follows from them (its PPO values, environments and sizes).

use std::sync::Arc;

use burn::prelude::*;

use xnav_core::config::environment::TrainingGrid;
use xnav_core::config::experiment::{ActionPrior, Ppo, Settings};
use xnav_core::config::robot::{RobotFile, RobotGroup};
use xnav_core::rng::derive;
use xnav_core::task::env::NavEnv;
use xnav_core::task::env::terms::expert_layout;
use xnav_core::task::layout::action_size;

use super::checkpoint::ExpertPolicy;

/// What one expert is trained on.
#[derive(Clone)]
pub struct ExpertSetup {
    /// The experiment's settings.
    pub settings: Settings,
    /// The expert's group.
    pub group: RobotGroup,
    /// The template's name (its embodiments' names derive from it).
    pub template_name: String,
    /// The template the embodiments are sampled from.
    pub template: RobotFile,
    /// The curriculum grid.
    pub grid: TrainingGrid,
    /// Environment-stepping threads.
    pub threads: usize,
    /// The burn device training runs on.
    pub device: Device,
    /// The group's locomotion policy, where its expert navigates on learned locomotion
    /// (`experts.groups[].learned_locomotion`): the layer every execution of the expert's
    /// commands goes through ([`super::walking::joint_commands`]).
    pub locomotion: Option<Arc<ExpertPolicy>>,
}

impl ExpertSetup {
    /// The PPO values of this group (the shared ones with the group's changes).
    pub fn ppo(&self) -> Ppo {
        self.settings.experts.ppo.for_group(self.group)
    }

    /// `count` environments, drawn from `seed`.
    pub fn make_envs(&self, count: usize, seed: u64) -> Vec<NavEnv> {
        (0..count)
            .map(|i| NavEnv::new(&self.settings, &self.grid, self.group, &self.template_name, &self.template, i, seed))
            .collect()
    }

    /// Width of the expert's observation (`experts.observations`).
    pub fn observation_size(&self) -> usize {
        expert_layout(
            self.group.kind(),
            self.settings.experts.observations_of(self.group),
            &self.settings.experts.height_scan,
            self.action_prior().is_some(),
        )
        .size()
    }

    /// The group's declared gait prior.
    pub fn action_prior(&self) -> Option<ActionPrior> {
        self.settings.experts.action_prior(self.group)
    }

    /// Width of the expert's action: the robot's own, or 2 (forward speed and yaw rate) for an
    /// expert on learned locomotion.
    pub fn action_size(&self) -> usize {
        if self.settings.experts.learned_locomotion(self.group).is_some() { 2 } else { action_size(self.group.kind()) }
    }

    /// The locomotion policy under the expert, if it navigates on one.
    pub fn locomotion(&self) -> Option<&ExpertPolicy> {
        self.locomotion.as_deref()
    }

    /// The root seed of this expert's training.
    pub(crate) fn seed(&self) -> u64 {
        derive(self.settings.seed, &["expert", self.group.snake_name()])
    }
}
