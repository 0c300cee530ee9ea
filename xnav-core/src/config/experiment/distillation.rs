//! Stage 2: demonstrations, the students' shared encoders and decoder, their training budget.

use super::*;

/// Which curriculum level demonstrations are collected in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DemoLevel {
    /// The most difficult level (Section IV.B.2).
    Hardest,
    /// A level by number.
    Level(u32),
}

/// Stage 2 data: successful expert episodes in the unified space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Demonstrations {
    /// Successful episodes kept per expert (4096).
    pub per_expert: usize,
    /// The curriculum level the experts collect at.
    pub level: DemoLevel,
    /// Episodes an expert may run before collection stops short of `per_expert` (not in the
    /// paper; a weak expert then yields fewer demonstrations and says so instead of running on).
    pub max_episodes_per_expert: usize,
    /// Keep only successful episodes (the paper). `false` keeps every episode, marked by its
    /// `success` column: for the smoke profile, whose two-iteration experts never succeed.
    pub successful_only: bool,
    /// Standard deviation of Gaussian noise added to the expert's action (in its network's units)
    /// while it drives, the recorded action staying the noiseless one (DART, Laskey et al. 2017).
    /// The student then sees states off the expert's path labelled with the way back. 0, the
    /// paper's collection, when absent.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub action_noise: f64,
    /// The wheeled expert's σ in place of `action_noise` (not in the paper): its actions are
    /// velocities [m/s, rad/s] where the quadrupeds' are joint offsets, so one σ does not fit
    /// both. Absent: `action_noise`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_noise_wheeled: Option<f64>,
    /// Standard deviation of Gaussian noise added to the joint targets (in action units) of a
    /// quadruped that walks on a learned locomotion policy, while it drives; the recorded targets
    /// stay the noiseless ones (DART at the joints, not in the paper). `action_noise` perturbs
    /// such an expert's velocity commands, which its locomotion policy smooths out; this
    /// perturbs its gait, so that a student sees the states its own joint errors lead to,
    /// labelled with the locomotion policy's way back. 0 when absent.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub joint_noise: f64,
    /// Seconds of each episode recorded after the robot first came within the goal radius
    /// (`experts.rewards.goal_radius`); the rest of the episode, standing at the goal, is not
    /// recorded (not in the paper). A trial still has to stay at the goal, so a little of it is
    /// kept, but an expert that arrives in 3 s of a 12 s episode otherwise fills three quarters
    /// of its demonstrations with standing. Absent: the whole episode, as the paper.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold_after_arrival: Option<f64>,
}

impl Demonstrations {
    /// The σ of the noise on `group`'s actions while it drives.
    pub fn action_noise_of(&self, group: crate::config::robot::RobotGroup) -> f64 {
        match (group, self.action_noise_wheeled) {
            (crate::config::robot::RobotGroup::Wheeled, Some(sigma)) => sigma,
            _ => self.action_noise,
        }
    }
}

/// Output widths of the three linear encoders; their sum is the transformer width d.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Encoders {
    /// Laser rays (128) → this width.
    pub laser: usize,
    /// History (220) → this width.
    pub history: usize,
    /// Proprioception (30) and goal (2) → this width.
    pub proprioception: usize,
}

impl Encoders {
    /// The step-embedding width d: the three encoder outputs concatenated.
    pub fn model_width(&self) -> usize {
        self.laser + self.history + self.proprioception
    }
}

/// The transformer decoder shared by the transformer-based methods.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Decoder {
    /// Decoder layers (4).
    pub layers: usize,
    /// Attention heads (4).
    pub heads: usize,
    /// Width of the position-wise feed-forward layer.
    pub feedforward: usize,
    /// Dropout in the decoder (0.1).
    pub dropout: f64,
    /// Standard deviation of the learned query (and memory position) embeddings at
    /// initialisation. 0.02 (GPT-2's) when absent; ACT's queries are a PyTorch `nn.Embedding`,
    /// initialised N(0, 1). With pre-norm layers and small queries, the cross-attention output
    /// dominates every query's residual stream from the first layer on.
    #[serde(default = "default_query_init_std", skip_serializing_if = "is_default_query_init_std")]
    pub query_init_std: f64,
    /// How the layers use the learned queries. `PreNorm` (when absent) feeds them in
    /// once as the decoder's input to burn's pre-norm layers; `Act` is ACT's (DETR's) decoder.
    #[serde(default, skip_serializing_if = "DecoderStyle::is_pre_norm")]
    pub style: DecoderStyle,
}

/// The two ways a decoder can treat its learned queries.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum DecoderStyle {
    /// The queries are the decoder's input; pre-norm layers (burn's `norm_first`), no final norm.
    #[default]
    PreNorm,
    /// ACT's decoder (DETR's `forward_post`): the input is zeros, the queries are added to the
    /// attention queries (and the memory positions to the keys) in every layer, and each
    /// sublayer is followed by its layer norm. A chunk position cannot wash out with depth.
    Act,
}

impl DecoderStyle {
    fn is_pre_norm(&self) -> bool {
        *self == DecoderStyle::PreNorm
    }
}

fn default_query_init_std() -> f64 {
    0.02
}

fn is_default_query_init_std(x: &f64) -> bool {
    *x == 0.02
}

/// Optimisation budget of Stage 2, the same for every method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyTraining {
    /// Passes over the training episodes (100).
    pub epochs: usize,
    /// Samples per batch (256).
    pub batch_size: usize,
    /// Adam's learning rate (1e-4).
    pub learning_rate: f64,
    /// Adam's (coupled, L2) weight decay.
    pub weight_decay: f64,
    /// Share of episodes held out to measure validation loss.
    pub validation_fraction: f64,
}

/// Stage 2: the shared encoders, decoder and training budget of every student method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Distillation {
    /// Output widths of the laser, history and proprioception encoders.
    pub encoders: Encoders,
    /// The transformer decoder.
    pub decoder: Decoder,
    /// The optimisation budget.
    pub training: PolicyTraining,
    /// Methods (by name) that train for another number of epochs than `training.epochs`. A
    /// profile uses it where one method's step costs several times the others' (CP solves its
    /// teacher's ODE in every step) and the shared budget would not fit the machine. The
    /// experiments of one pipeline share a profile, so a name that is not among an experiment's
    /// methods is not an error there: it is not used.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub epochs_by_method: BTreeMap<String, usize>,
    /// Which replicate of the students this is. 0 (the default) trains each student from a seed
    /// derived from the experiment's seed; k > 0 trains every student again from a seed derived
    /// from both, on the same experts and demonstrations. A replicate's policies and tables go to
    /// their own folders ([`Distillation::students_folder`]), so replicates sit side by side in
    /// one results folder and a student's spread over seeds can be measured.
    #[serde(default, skip_serializing_if = "is_zero_u64")]
    pub student_seed: u64,
    /// Methods (by name) that go on, after their training on the demonstrations, with rounds of
    /// on-policy labels (DAgger, Ross et al. 2011; not in the paper): the student drives, the
    /// experts label the states it reaches, and it trains on. A method without an entry trains
    /// on the demonstrations alone, as the paper does.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub on_policy_by_method: BTreeMap<String, OnPolicy>,
}

/// Rounds of on-policy labels (DAgger) after a student's training on the demonstrations.
///
/// Each round every expert's group is driven by the student from the previous round on the
/// collection level's subfields, one fresh embodiment per episode. At each step the executed
/// action is the expert's with probability `expert_share` and the student's otherwise (Ross et
/// al.'s β mixture); every step is recorded with the expert's action as its label. The student
/// then trains `epochs` more epochs, from its weights and normalisation, on the demonstrations
/// and every round's episodes so far.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OnPolicy {
    /// Rounds of collection and training.
    pub rounds: usize,
    /// Episodes recorded per expert group in each round.
    pub episodes_per_expert: usize,
    /// Probability that a step executes the expert's action instead of the student's (β).
    pub expert_share: f64,
    /// Epochs of training after each round's collection.
    pub epochs: usize,
    /// The fewest steps a round records per expert group: when set, a group's round goes on
    /// past `episodes_per_expert` episodes until its episodes hold this many steps. A student
    /// that falls within a second gives a walking group a hundredth of the steps a driving one
    /// gives from the same episode count; a step budget gives each group's mistakes an equal
    /// share of the labels. Absent: episodes alone decide.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_steps_per_expert: Option<usize>,
    /// Which episodes a round records. Absent: `FirstToFinish`, as rounds did before the
    /// choice existed.
    #[serde(default, skip_serializing_if = "EpisodeSelection::is_first_to_finish")]
    pub selection: EpisodeSelection,
}

/// Which of the episodes that a round's environments run it records.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum EpisodeSelection {
    /// The first `episodes_per_expert` to end, whichever environment ran them. These are the
    /// short ones: an episode that runs the whole clock (the student pressed against an
    /// obstacle, or stepping in place) ends last, so a round of twice as many episodes as
    /// environments records few or none of them.
    #[default]
    FirstToFinish,
    /// Each environment runs its share of `episodes_per_expert` (as even as they divide) to the
    /// end, and every one is recorded, however long. With `min_steps_per_expert`, every
    /// environment runs one more episode at a time until the round holds that many steps.
    EveryStarted,
}

impl EpisodeSelection {
    fn is_first_to_finish(&self) -> bool {
        *self == Self::FirstToFinish
    }
}

fn is_zero_u64(x: &u64) -> bool {
    *x == 0
}

impl Distillation {
    /// The folder under `policies/` and `<experiment>/` that holds this replicate's students
    /// and tables: the profile's name for replicate 0, `<profile>.student_seed_<k>` for k > 0.
    /// Experts and demonstrations stay under the profile's name: replicates share them.
    pub fn students_folder(&self, profile: &str) -> String {
        match self.student_seed {
            0 => profile.to_string(),
            k => format!("{profile}.student_seed_{k}"),
        }
    }

    /// The seed of `method`'s training under the experiment's `seed`. Replicate 0 derives it as
    /// every earlier run did, so its students are unchanged.
    pub fn student_training_seed(&self, seed: u64, method: &str) -> u64 {
        match self.student_seed {
            0 => crate::rng::derive(seed, &["student", method]),
            k => crate::rng::derive(seed, &["student", method, &format!("student_seed_{k}")]),
        }
    }

    /// What the method named `method` trains with on the demonstrations: `epochs_by_method`
    /// folded into `training`, and no on-policy rounds.
    /// A method without an entry gets exactly the shared section, so adding an entry for one
    /// method changes no other method's run.
    pub fn for_method(&self, method: &str) -> Distillation {
        // On-policy rounds are a job of their own, after this training: not part of it.
        let mut own =
            Distillation { epochs_by_method: BTreeMap::new(), on_policy_by_method: BTreeMap::new(), ..self.clone() };
        if let Some(&epochs) = self.epochs_by_method.get(method) {
            own.training.epochs = epochs;
        }
        own
    }

    /// The on-policy rounds `method` goes on with, if any.
    pub fn on_policy_of(&self, method: &str) -> Option<OnPolicy> {
        self.on_policy_by_method.get(method).copied()
    }
}

impl Validate for Distillation {
    fn validate(&self, v: &mut Validator) {
        v.field("encoders", |v| {
            v.at_least_one("laser", self.encoders.laser as u64);
            v.at_least_one("history", self.encoders.history as u64);
            v.at_least_one("proprioception", self.encoders.proprioception as u64);
        });
        v.field("decoder", |v| {
            v.at_least_one("layers", self.decoder.layers as u64);
            v.at_least_one("heads", self.decoder.heads as u64);
            v.at_least_one("feedforward", self.decoder.feedforward as u64);
            v.field("query_init_std", |v| {
                let std = self.decoder.query_init_std;
                v.ensure(std.is_finite() && std > 0.0 && std <= 10.0, || format!("must lie in (0, 10], got {std}"));
            });
            v.field("dropout", |v| {
                v.ensure((0.0..1.0).contains(&self.decoder.dropout), || {
                    format!("must lie in [0, 1), got {}", self.decoder.dropout)
                })
            });
            let width = self.encoders.model_width();
            v.field("heads", |v| {
                v.ensure(self.decoder.heads > 0 && width.is_multiple_of(self.decoder.heads), || {
                    format!(
                        "the model width d = laser + history + proprioception = {width} must split \
                         evenly into {} heads; change the encoder widths or the head count",
                        self.decoder.heads
                    )
                })
            });
        });
        v.field("epochs_by_method", |v| {
            for (method, &epochs) in &self.epochs_by_method {
                v.at_least_one(method, epochs as u64);
            }
        });
        v.field("on_policy_by_method", |v| {
            for (method, o) in &self.on_policy_by_method {
                v.field(method, |v| {
                    v.at_least_one("rounds", o.rounds as u64);
                    v.at_least_one("episodes_per_expert", o.episodes_per_expert as u64);
                    v.at_least_one("epochs", o.epochs as u64);
                    if let Some(steps) = o.min_steps_per_expert {
                        v.at_least_one("min_steps_per_expert", steps as u64);
                    }
                    v.field("expert_share", |v| {
                        v.ensure((0.0..=1.0).contains(&o.expert_share), || {
                            format!("must lie in [0, 1], got {}", o.expert_share)
                        })
                    });
                });
            }
        });
        v.field("training", |v| {
            v.at_least_one("epochs", self.training.epochs as u64);
            v.at_least_one("batch_size", self.training.batch_size as u64);
            v.positive("learning_rate", self.training.learning_rate, "(step size)");
            v.non_negative("weight_decay", self.training.weight_decay, "(coefficient)");
            v.field("validation_fraction", |v| {
                v.ensure((0.0..0.5).contains(&self.training.validation_fraction), || {
                    format!("must lie in [0, 0.5), got {}", self.training.validation_fraction)
                })
            });
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distillation(student_seed: u64) -> Distillation {
        Distillation {
            encoders: Encoders { laser: 64, history: 32, proprioception: 32 },
            decoder: Decoder {
                layers: 2,
                heads: 4,
                feedforward: 256,
                dropout: 0.1,
                query_init_std: 0.02,
                style: DecoderStyle::PreNorm,
            },
            training: PolicyTraining {
                epochs: 20,
                batch_size: 256,
                learning_rate: 1e-4,
                weight_decay: 1e-3,
                validation_fraction: 0.05,
            },
            epochs_by_method: BTreeMap::new(),
            student_seed,
            on_policy_by_method: BTreeMap::new(),
        }
    }

    #[test]
    fn replicate_zero_keeps_the_profile_s_folder_and_the_earlier_seed() {
        let base = distillation(0);
        assert_eq!(base.students_folder("cpu"), "cpu");
        assert_eq!(base.student_training_seed(1, "xnav"), crate::rng::derive(1, &["student", "xnav"]));
        // Not written out, so every earlier job key and resolved file stays as it was.
        assert!(!crate::config::to_ron_string(&base).contains("student_seed"));
    }

    #[test]
    fn each_replicate_has_its_own_folder_and_seed_for_each_method() {
        let (first, second) = (distillation(1), distillation(2));
        assert_eq!(first.students_folder("cpu"), "cpu.student_seed_1");
        assert_eq!(second.students_folder("cpu"), "cpu.student_seed_2");
        let seeds: Vec<u64> = [0, 1, 2]
            .iter()
            .flat_map(|&k| ["xnav", "bct"].map(|m| distillation(k).student_training_seed(1, m)))
            .collect();
        let mut unique = seeds.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), seeds.len(), "{seeds:?}");
        assert!(crate::config::to_ron_string(&first).contains("student_seed: 1"));
    }
}
