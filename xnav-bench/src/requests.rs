//! The command line's arguments as `xnav-run`'s requests: the library knows nothing of clap.

use crate::cli::{ClusterArgs, Executor, ExperimentArgs, Group, RunArgs, TrainingRunArgs};

impl From<Group> for xnav_core::config::robot::RobotGroup {
    fn from(group: Group) -> Self {
        match group {
            Group::Wheeled => Self::Wheeled,
            Group::SmallQuad => Self::SmallQuad,
            Group::LargeQuad => Self::LargeQuad,
        }
    }
}

impl ExperimentArgs {
    pub fn request(&self) -> xnav_run::ExperimentRequest {
        xnav_run::ExperimentRequest {
            experiment: self.experiment.clone(),
            profile: self.profile.clone(),
            set: self.set.clone(),
        }
    }
}

impl TrainingRunArgs {
    pub fn request(&self) -> xnav_run::TrainingRequest {
        xnav_run::TrainingRequest {
            resume: self.resume,
            results: self.results.clone(),
            threads: self.threads,
            backend: self.backend.clone(),
            stop_after: self.stop_after,
        }
    }
}

impl ClusterArgs {
    pub fn resources(&self) -> xnav_core::config::experiment::Cluster {
        xnav_core::config::experiment::Cluster {
            partition: self.partition.clone(),
            training_partition: self.training_partition.clone(),
            account: self.account.clone(),
            gpus_per_training: self.gpus_per_training,
            cpus_per_job: self.cpus_per_job,
            training_time: self.training_time.clone(),
            job_time: self.job_time.clone(),
        }
    }
}

impl RunArgs {
    pub fn request(&self) -> xnav_run::RunRequest {
        xnav_run::RunRequest {
            experiment: self.experiment.request(),
            dry_run: self.dry_run,
            jobs: self.jobs,
            threads: self.threads,
            results: self.results.clone(),
            executor: match self.executor {
                Executor::Local => xnav_run::Executor::Local,
                Executor::Slurm => xnav_run::Executor::Slurm,
            },
            wait: self.wait,
            cluster: self.cluster.resources(),
        }
    }
}
