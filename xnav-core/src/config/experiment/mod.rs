//! Experiments (`experiments/*.ron`), the training pipeline they share
//! (`experiments/pipelines/*.ron`) and profiles of overrides (`experiments/profiles/*.ron`).
//!
//! An experiment names a pipeline (experts → demonstrations → distillation) and says what to
//! evaluate; one experiment is one table of the paper. [`Settings`] is the experiment with its
//! pipeline inlined: the value that profiles, `XNAV_…` variables and `--set` override.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::common::Range;
use super::robot::RobotGroup;
use super::validate::{Validate, Validator};

mod distillation;
mod evaluation;
mod experts;
mod locomotion;
mod profile;
mod simulation;
mod task;

pub use distillation::*;
pub use evaluation::*;
pub use experts::*;
pub use locomotion::*;
pub use profile::*;
pub use simulation::*;
pub use task::*;

// ---------------------------------------------------------------------------------------------
// The pipeline

/// The training pipeline: simulation settings, the unified space, Stage 1 and Stage 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pipeline {
    /// What the pipeline is for.
    pub description: String,
    /// Physics and control rates.
    pub simulation: Simulation,
    /// The unified observation and action space.
    pub unified: UnifiedSpace,
    /// Stage 1.
    pub experts: Experts,
    /// The demonstrations Stage 2 learns from.
    pub demonstrations: Demonstrations,
    /// Stage 2.
    pub distillation: Distillation,
    /// Not in the paper: a locomotion policy per quadruped group (issue 45); absent, none.
    /// Boxed: it is as large as the rest of a pipeline.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub locomotion: Option<Box<Locomotion>>,
}

impl Validate for Pipeline {
    fn validate(&self, v: &mut Validator) {
        v.field("simulation", |v| self.simulation.validate(v));
        v.field("unified", |v| {
            self.unified.validate(v);
            if self.unified.gait_clock {
                v.field("gait_clock", |v| {
                    v.ensure(self.experts.groups.iter().any(|g| g.action_prior.is_some()), || {
                        "is the phase of an expert's action_prior, and no expert group declares one".into()
                    })
                });
            }
            if self.unified.actions_on_gait_prior {
                v.field("actions_on_gait_prior", |v| {
                    v.ensure(self.experts.groups.iter().any(|g| g.action_prior.is_some()), || {
                        "puts the students' actions on an expert's action_prior, and no expert group declares one"
                            .into()
                    })
                });
            }
        });
        v.field("experts", |v| {
            self.experts.validate(v);
            let control_dt = self.simulation.control_dt();
            v.field("episode_length", |v| {
                v.ensure(self.experts.episode_length >= control_dt, || {
                    format!("the episode must last at least one control step ({control_dt} s)")
                })
            });
        });
        v.field("demonstrations", |v| {
            v.at_least_one("per_expert", self.demonstrations.per_expert as u64);
            v.field("max_episodes_per_expert", |v| {
                let d = &self.demonstrations;
                v.ensure(d.max_episodes_per_expert >= d.per_expert, || {
                    format!("must be at least per_expert ({}), got {}", d.per_expert, d.max_episodes_per_expert)
                })
            });
            let d = &self.demonstrations;
            let noises = [
                ("action_noise", Some(d.action_noise)),
                ("action_noise_wheeled", d.action_noise_wheeled),
                ("joint_noise", Some(d.joint_noise)),
            ];
            for (name, noise) in noises {
                let Some(noise) = noise else { continue };
                v.field(name, |v| {
                    v.ensure(noise.is_finite() && (0.0..=10.0).contains(&noise), || {
                        format!("must be in [0, 10], got {noise}")
                    });
                });
            }
            if let Some(hold) = self.demonstrations.hold_after_arrival {
                v.field("hold_after_arrival", |v| {
                    v.ensure(hold.is_finite() && hold >= 0.0, || {
                        format!("must be a duration of at least 0 s, got {hold}")
                    });
                });
            }
        });
        v.field("distillation", |v| self.distillation.validate(v));
        if let Some(locomotion) = &self.locomotion {
            // A group without an expert group is refused when its training starts (which needs
            // the expert group's template), not here: narrowing `experts.groups` stays valid.
            v.field("locomotion", |v| locomotion.validate(v));
        }
        v.field("experts", |v| {
            v.field("groups", |v| {
                for (i, g) in self.experts.groups.iter().enumerate() {
                    if g.learned_locomotion.is_none() {
                        continue;
                    }
                    let trained = self.locomotion.as_ref().is_some_and(|l| l.groups.contains(&g.group));
                    v.index(i, |v| {
                        v.field("learned_locomotion", |v| {
                            v.ensure(trained, || {
                                format!(
                                    "walks on the {:?} locomotion policy, and the `locomotion` section trains none \
                                     for it (add the group to locomotion.groups)",
                                    g.group
                                )
                            })
                        })
                    });
                }
            })
        });
    }
}

fn one() -> u32 {
    1
}

fn is_one(n: &u32) -> bool {
    *n == 1
}

fn is_default<T: Default + PartialEq>(value: &T) -> bool {
    *value == T::default()
}

fn yes() -> bool {
    true
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

// ---------------------------------------------------------------------------------------------
// Experiments and settings

/// An experiment file: one table of the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// The table's caption.
    pub description: String,
    /// The training pipeline (`experiments/pipelines/`).
    pub pipeline: String,
    /// Root seed; every other seed is derived from it.
    pub seed: u64,
    /// What to evaluate and how.
    pub eval: Evaluation,
}

impl Validate for Experiment {
    fn validate(&self, v: &mut Validator) {
        v.field("eval", |v| self.eval.validate(v));
    }
}

/// An experiment with its pipeline inlined; profiles, `XNAV_…` variables and `--set` address its
/// fields (`experts.ppo.iterations`, `eval.trials_per_robot`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// The experiment's caption.
    pub description: String,
    /// The pipeline's name.
    pub pipeline: String,
    /// The root seed.
    pub seed: u64,
    /// The pipeline's simulation settings.
    pub simulation: Simulation,
    /// The pipeline's unified space.
    pub unified: UnifiedSpace,
    /// The pipeline's Stage 1.
    pub experts: Experts,
    /// The pipeline's demonstrations.
    pub demonstrations: Demonstrations,
    /// The pipeline's Stage 2.
    pub distillation: Distillation,
    /// The pipeline's locomotion layer, if it declares one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub locomotion: Option<Box<Locomotion>>,
    /// The experiment's evaluation.
    pub eval: Evaluation,
}

/// Top-level fields of [`Settings`] that come from the pipeline file.
pub const PIPELINE_FIELDS: [&str; 6] =
    ["simulation", "unified", "experts", "demonstrations", "distillation", "locomotion"];

impl Settings {
    /// The experiment with `pipeline` inlined.
    pub fn compose(experiment: Experiment, pipeline: Pipeline) -> Self {
        Self {
            description: experiment.description,
            pipeline: experiment.pipeline,
            seed: experiment.seed,
            simulation: pipeline.simulation,
            unified: pipeline.unified,
            experts: pipeline.experts,
            demonstrations: pipeline.demonstrations,
            distillation: pipeline.distillation,
            locomotion: pipeline.locomotion,
            eval: experiment.eval,
        }
    }

    /// The physics `group`'s robots run on: the locomotion section's, where the group's expert
    /// navigates on its learned locomotion (that policy learned on it), else `simulation`.
    pub fn simulation_of(&self, group: crate::config::robot::RobotGroup) -> Simulation {
        match (&self.locomotion, self.experts.learned_locomotion(group)) {
            (Some(locomotion), Some(_)) => locomotion.simulation.unwrap_or(self.simulation),
            _ => self.simulation,
        }
    }

    /// These settings with `simulation` set to [`Self::simulation_of`] `group`.
    pub fn for_group_physics(&self, group: crate::config::robot::RobotGroup) -> Settings {
        let mut settings = self.clone();
        settings.simulation = self.simulation_of(group);
        settings
    }

    /// The pipeline part, with the pipeline file's description.
    pub fn pipeline_part(&self, description: String) -> Pipeline {
        Pipeline {
            description,
            simulation: self.simulation,
            unified: self.unified,
            experts: self.experts.clone(),
            demonstrations: self.demonstrations,
            distillation: self.distillation.clone(),
            locomotion: self.locomotion.clone(),
        }
    }
}

impl Validate for Settings {
    fn validate(&self, v: &mut Validator) {
        self.pipeline_part(String::new()).validate(v);
        v.field("eval", |v| {
            self.eval.validate(v);
            v.field("max_steps", |v| v.ensure(self.eval.max_steps >= 1, || "a trial needs at least one step".into()));
        });
    }
}
