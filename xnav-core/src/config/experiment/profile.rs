//! Profiles: named sets of overrides, and the Slurm resources a profile asks for.

use super::*;

/// A named set of overrides (`--profile smoke`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// What the profile is for.
    pub description: String,
    /// Dotted [`Settings`] paths and their values; enum values are written as strings.
    pub set: BTreeMap<String, ron::Value>,
    /// Resources for `run --executor slurm`; they change where jobs run, never what they compute.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cluster: Option<Cluster>,
}

/// Slurm resources of a profile (`run --executor slurm`); command-line flags of the same names
/// take precedence.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Cluster {
    /// Partition for every job.
    pub partition: Option<String>,
    /// Partition for the training jobs (experts and policies), e.g. one of GPU nodes.
    pub training_partition: Option<String>,
    /// The account jobs are charged to.
    pub account: Option<String>,
    /// GPUs per training job (`--gres=gpu:N`).
    pub gpus_per_training: Option<u32>,
    /// CPUs per job (`--cpus-per-task`, and the job's stepping threads).
    pub cpus_per_job: Option<u32>,
    /// Time limit of a training job, in Slurm's format (`4:00:00`).
    pub training_time: Option<String>,
    /// Time limit of every other job.
    pub job_time: Option<String>,
}

impl Validate for Profile {
    fn validate(&self, v: &mut Validator) {
        v.field("set", |v| {
            let keys: Vec<&String> = self.set.keys().collect();
            for key in &keys {
                for other in &keys {
                    if other.len() > key.len() && other.starts_with(key.as_str()) && other[key.len()..].starts_with('.')
                    {
                        v.field(other, |v| v.error(format!("also sets its parent {key:?}; keep one of the two")));
                    }
                }
            }
        });
    }
}
