//! Demonstrations in the unified space (Section IV.B.2): what collection produces, what the
//! dataset file holds and what students train on. Observations are laid out as
//! [`super::env::terms::unified_layout`] says; actions are the 14-d unified action, and which of its
//! dimensions an episode's robot uses is its kind's [`super::layout::action_mask`].

use crate::config::robot::{RobotGroup, RobotKind};

use super::layout::{Layout, action_mask, unified_action_layout};

/// One successful expert episode.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoEpisode {
    /// Unique within a dataset.
    pub episode_id: u64,
    /// Which expert acted: its group's snake-case name (`small_quad`).
    pub expert_id: String,
    /// The expert's group.
    pub group: RobotGroup,
    /// The template sample the robot was (`NavEnv::embodiment_id`).
    pub embodiment_id: u64,
    /// The curriculum level.
    pub level: u32,
    /// Whether the episode ended at the goal.
    pub success: bool,
    /// Distance to the goal at the end [m].
    pub final_goal_distance: f64,
    /// Steps × observation size, row after row.
    pub observations: Vec<f32>,
    /// Steps × 14, row after row.
    pub actions: Vec<f32>,
}

impl DemoEpisode {
    /// Quadruped or wheeled.
    pub fn kind(&self) -> RobotKind {
        self.group.kind()
    }

    /// Steps recorded.
    pub fn steps(&self) -> usize {
        self.actions.len() / unified_action_layout().size()
    }

    /// Which unified action dimensions the robot uses.
    pub fn action_mask(&self) -> Vec<bool> {
        action_mask(self.kind())
    }
}

/// Demonstrations of one or more experts, in one observation layout.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoSet {
    /// The layout of every observation row.
    pub observation: Layout,
    /// The episodes.
    pub episodes: Vec<DemoEpisode>,
}

impl DemoSet {
    /// Width of an observation row.
    pub fn observation_size(&self) -> usize {
        self.observation.size()
    }

    /// Steps over all episodes.
    pub fn steps(&self) -> usize {
        self.episodes.iter().map(DemoEpisode::steps).sum()
    }

    /// Episodes per expert id, in the order they first appear.
    pub fn counts(&self) -> Vec<(String, usize, usize)> {
        let mut counts: Vec<(String, usize, usize)> = Vec::new();
        for e in &self.episodes {
            match counts.iter_mut().find(|(id, _, _)| *id == e.expert_id) {
                Some(entry) => {
                    entry.1 += 1;
                    entry.2 += e.steps();
                }
                None => counts.push((e.expert_id.clone(), 1, e.steps())),
            }
        }
        counts
    }
}
