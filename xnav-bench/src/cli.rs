//! The command line's arguments (clap): what every command and flag is called and means.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Cross-embodiment navigation experiments, from RON files to SR/SPL tables.
#[derive(Debug, Parser)]
#[command(name = "xnav-bench", version, about, propagate_version = true)]
pub struct Cli {
    /// Project folder holding robots/, environments/ and experiments/ [default: the nearest such
    /// folder at or above the current directory]
    #[arg(long, global = true, value_name = "DIR")]
    pub root: Option<PathBuf>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run an experiment's whole pipeline and write its tables under results/
    Run(RunArgs),
    /// Rebuild a run's tables (Markdown, CSV, LaTeX) from its trial records
    Report(ReportArgs),
    /// One table's cells over replicates of its students (`distillation.student_seed`): each
    /// replicate's SR, mean ± standard deviation, pooled SR, and each robot's ranking by mean
    Replicates(ReplicatesArgs),
    /// Check that every finished job's files under a results folder are as the job wrote them
    Verify(VerifyArgs),
    /// Write a trained policy (an expert's or a Nav-ACT student's folder) for use outside xnav:
    /// model.safetensors, model.onnx, config.json and sample.json
    Export(ExportArgs),
    /// Evaluate one trained student on one robot without retraining anything: the table and the
    /// trial records, in results/evaluate_<method>_<robot>/
    Evaluate(EvaluateArgs),
    /// Show each job of a run: queued, running (where, since when), done or failed (and its log)
    Status(StatusArgs),
    /// Run one job of a run planned by `run` (what a Slurm batch script calls); its
    /// dependencies must have finished
    RunJob(RunJobArgs),
    /// Check config files: syntax, types, cross-field rules and references
    Validate(ValidateArgs),
    /// List the names in a catalog folder, one per line
    List(ListArgs),
    /// Inspect resolved configuration
    Config {
        #[command(subcommand)]
        command: ConfigCommand,
    },
    /// Inspect, sample and try out robots
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
    /// Collect the experts' demonstrations in the unified space into
    /// results/demos/<profile>/demonstrations.parquet
    Collect(CollectArgs),
    /// Inspect a demonstration dataset
    Dataset {
        #[command(subcommand)]
        command: DatasetCommand,
    },
    /// Train an expert (Stage 1) or a student policy (Stage 2)
    Train {
        #[command(subcommand)]
        command: TrainCommand,
    },
    /// Inspect the navigation task without learning
    Task {
        #[command(subcommand)]
        command: TaskCommand,
    },
    /// Draw environments
    Env {
        #[command(subcommand)]
        command: EnvCommand,
    },
    /// Draw what a robot's sensors see
    Sensor {
        #[command(subcommand)]
        command: SensorCommand,
    },
    /// Measure throughput (a benchmark, not a test)
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum Group {
    Wheeled,
    SmallQuad,
    LargeQuad,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum ScriptedPolicy {
    /// Uniform actions in [−1, 1]
    Random,
    /// All-zero actions (quadrupeds hold their stance, wheeled robots stand still)
    Zero,
    /// Privileged: follow the shortest path, driving at its next corner (wheeled) or steering the
    /// gait prior toward it (quadrupeds)
    GoalSeeking,
}

#[derive(Debug, Subcommand)]
pub enum TaskCommand {
    /// Run episodes of an expert group's task with a scripted policy and report returns,
    /// per-term reward sums and success
    Rollout {
        #[command(flatten)]
        experiment: ExperimentArgs,
        #[arg(long, value_enum)]
        group: Group,
        #[arg(long, value_enum, default_value_t = ScriptedPolicy::GoalSeeking)]
        policy: ScriptedPolicy,
        /// Episodes to finish
        #[arg(long, default_value_t = 10)]
        episodes: usize,
        /// Hold every episode at this curriculum level (default: the curriculum moves it)
        #[arg(long)]
        level: Option<u32>,
        /// Parallel environments [default: min(episodes, 8)]
        #[arg(long)]
        envs: Option<usize>,
        /// Worker threads [default: all cores]
        #[arg(long)]
        threads: Option<usize>,
        /// Which observation to compute at every step: the expert's privileged one, or the
        /// student's unified one (with the depth camera's laser)
        #[arg(long, value_enum, default_value_t = ObservationKind::Expert)]
        observation: ObservationKind,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum ObservationKind {
    Expert,
    Unified,
}

/// Which field of an environment file.
#[derive(Debug, Args)]
pub struct FieldArgs {
    /// Environment file (environments/eval_suite.ron) or name (eval_suite)
    pub env: String,
    /// For a training grid, the episode drawn in the subfield; for an evaluation suite, the
    /// environment's index; for a house, the start/goal pair's seed
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// For a training grid: the subfield's row (difficulty level)
    #[arg(long, default_value_t = 0)]
    pub level: u32,
    /// For a training grid: the subfield's column
    #[arg(long, default_value_t = 0)]
    pub column: u32,
    /// Draw rough terrain (quadrupeds); wheeled robots see flat ground
    #[arg(long)]
    pub rough: bool,
}

#[derive(Debug, Subcommand)]
pub enum EnvCommand {
    /// Write a procedural house's triangle mesh as OBJ
    House {
        /// ProceduralHouse file or name (houses/house_a)
        house: String,
        /// Output OBJ
        #[arg(long)]
        out: PathBuf,
    },
    /// Top view: heights shaded, obstacles, start (green), goal (red), shortest path (blue)
    Render {
        #[command(flatten)]
        field: FieldArgs,
        /// Footprint radius the shortest path keeps from obstacles [m]
        #[arg(long, default_value_t = 0.3)]
        radius: f64,
        /// Output PNG
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
pub enum SensorCommand {
    /// The depth image and the 128-ray laser scan from the robot's start pose, facing the goal
    Render {
        /// Robot file or name
        robot: String,
        #[command(flatten)]
        field: FieldArgs,
        /// Pipeline whose unified laser settings are used
        #[arg(long, default_value = "xnav")]
        pipeline: String,
        /// Output PNG
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Args)]
pub struct CollectArgs {
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Results folder holding experts/ and receiving demos/ [default: results/ in the project]
    #[arg(long, value_name = "DIR")]
    pub results: Option<PathBuf>,
    /// Environment-stepping threads [default: all cores]
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Print a summary as one JSON object
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Subcommand)]
pub enum DatasetCommand {
    /// Counts per expert and statistics of every observation slice and the masked actions
    Info {
        /// The dataset (demonstrations.parquet; its .json metadata beside it)
        file: PathBuf,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// How much trained students' actions move when one input of the dataset's windows changes
    /// (the goal turned by 45°; the history, the laser or the gait clock taken from another demonstration)
    Sensitivity {
        /// The dataset (demonstrations.parquet)
        file: PathBuf,
        /// Student run folders (results/policies/<profile>/<method>), each with its policy/
        #[arg(required = true)]
        students: Vec<PathBuf>,
        /// Windows per training group
        #[arg(long, default_value_t = 256)]
        windows: usize,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Args)]
pub struct BenchPolicyArgs {
    /// Experiment whose distillation sizes are used (without a profile: the paper's)
    #[arg(default_value = "table3")]
    pub experiment: String,
    /// Named profile of overrides (smoke, cpu, paper) or a path to one
    #[arg(long, value_name = "PROFILE")]
    pub profile: Option<String>,
    /// Methods to measure (names in experiments/methods/)
    #[arg(long = "method", default_values = ["xnav", "bc", "bct", "dp"])]
    pub methods: Vec<String>,
    /// Batch of the throughput measurement
    #[arg(long, default_value_t = 64)]
    pub batch: usize,
    /// Wall-clock seconds per measurement
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Student inference latency at batch 1 on one core, batched actions/s, network evaluations
    /// per action and training samples/s
    Policy(BenchPolicyArgs),
    /// Environment steps per CPU-second (observation and rewards included) for each expert
    /// group, next to the same environments' physics alone
    /// PPO throughput: rollout samples/s on the simulator and update samples/s for the
    /// configured (by default the paper's) networks, separately
    Learn {
        #[command(flatten)]
        experiment: ExperimentArgs,
        /// Expert group whose observations and actions are used
        #[arg(long, value_enum, default_value = "small_quad")]
        group: Group,
        /// Environments in the rollout measurement
        #[arg(long, default_value_t = 64)]
        envs: usize,
        /// Rollout iterations measured (after one warm-up)
        #[arg(long, default_value_t = 2)]
        iterations: usize,
        /// Passes over the batch in the update measurement [default: the configured epochs]
        #[arg(long)]
        epochs: Option<usize>,
        /// Environment-stepping threads [default: all cores]
        #[arg(long)]
        threads: Option<usize>,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    Env {
        /// Experiment whose pipeline and profile are used
        #[arg(default_value = "table3")]
        experiment: String,
        /// Named profile of overrides (smoke, cpu, paper)
        #[arg(long)]
        profile: Option<String>,
        /// Override one setting: key.path=value (repeatable), e.g. simulation.solver_iterations=1
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Environments per group
        #[arg(long, default_value_t = 64)]
        envs: usize,
        /// Wall-clock seconds per row
        #[arg(long, default_value_t = 2.0)]
        seconds: f64,
        /// Only these expert groups (repeatable; small_quad, large_quad, wheeled) [default: all]
        #[arg(long = "group", value_name = "GROUP")]
        groups: Vec<String>,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// Rays per CPU-second of the depth camera, a 128-ray lidar and the unified laser, on the
    /// rough obstacle field (the MuJoCo harness's twin) and in a house
    Sensors {
        /// Camera of this robot (the MuJoCo harness's 64 × 48, 87°, 20° down by default)
        #[arg(long, default_value = "robots/bench/a1_like.ron")]
        robot: String,
        /// House for the indoor row
        #[arg(long, default_value = "houses/house_a")]
        house: String,
        /// Wall-clock seconds per row
        #[arg(long, default_value_t = 1.0)]
        seconds: f64,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// Simulation settings side by side: cost per control step, standing quality and the gait
    /// prior's walk, for each variant of a sweep file (bench/physics_sweep.ron)
    Physics {
        /// Sweep file
        #[arg(default_value = "bench/physics_sweep.ron")]
        sweep: PathBuf,
        /// Only the variants of these names (repeatable)
        #[arg(long = "variant")]
        only: Vec<String>,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// Control steps (physics substeps included) per CPU-second, by robot, scene and number of
    /// environments
    Sim {
        /// Robots to measure (files or names)
        #[arg(long = "robot", default_values = ["robots/bench/a1_like.ron", "jackal"])]
        robots: Vec<String>,
        /// Environment counts
        #[arg(long = "envs", default_values_t = [1usize, 64])]
        envs: Vec<usize>,
        /// Scenes: plane, rough
        #[arg(long = "scene", default_values = ["plane", "rough"])]
        scenes: Vec<String>,
        /// Wall-clock seconds per row
        #[arg(long, default_value_t = 2.0)]
        seconds: f64,
        /// Threads [default: all cores]
        #[arg(long)]
        threads: Option<usize>,
        /// Pipeline whose simulation settings are used
        #[arg(long, default_value = "xnav")]
        pipeline: String,
        /// Override one of the pipeline's simulation settings: field=value (repeatable)
        #[arg(long = "set", value_name = "FIELD=VALUE")]
        set: Vec<String>,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
}

/// A robot file and the simulation settings to try it with.
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// Robot file (robots/go2.ron) or name (go2)
    pub robot: String,
    /// For a template: simulate sample K instead of the template robot
    #[arg(long, value_name = "K")]
    pub sample: Option<usize>,
    /// Seed of the sample
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Pipeline whose simulation settings (physics step, decimation) are used
    #[arg(long, default_value = "xnav")]
    pub pipeline: String,
    /// Override one of the pipeline's simulation settings: field=value (repeatable), e.g.
    /// `--set joint_pd=ImplicitSpring --set solver_iterations=1`
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub set: Vec<String>,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Name, kind, total mass, actuated joints and dimensions of a robot
    Inspect(RobotArgs),
    /// Draw embodiments from a template: the Table I parameters and the eq. 2 gains
    Sample {
        /// Template file or name (template_small_quadruped)
        template: String,
        /// How many samples
        #[arg(long, default_value_t = 1)]
        count: usize,
        /// Seed; sample k is the same whatever the count
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// Hold a quadruped's standing pose on flat ground and report whether it fell
    Stand {
        #[command(flatten)]
        robot: RobotArgs,
        /// Simulated time [s]
        #[arg(long, default_value_t = 5.0)]
        seconds: f64,
    },
    /// Walk a quadruped with a trained locomotion policy, commanded 0.5 m/s forward and 0.5 m/s
    /// turning at 0.5 rad/s, on every curriculum level: velocity tracking error and falls. A
    /// robot file walks --count times per command, each on its own ground; a template walks as
    /// --count sampled embodiments, of a seed its training never drew
    Walk {
        /// Robot file (robots/go2.ron) or name (go2, template_small_quadruped)
        robot: String,
        /// The trained policy's folder (results/locomotion/<profile>/<group>/policy)
        #[arg(long, value_name = "DIR")]
        policy: PathBuf,
        /// The experiment whose pipeline's `locomotion` section the policy trained under
        #[arg(long, default_value = "table3")]
        experiment: String,
        /// Profile the policy trained under (smoke, cpu, paper)
        #[arg(long, value_name = "PROFILE")]
        profile: Option<String>,
        /// Override one setting: key.path=value (repeatable)
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Walks per command, spread over the levels (for a template: sampled embodiments)
        #[arg(long, default_value_t = 64)]
        count: usize,
        /// Environment-stepping threads [default: all cores]
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
        /// Print one JSON object
        #[arg(long)]
        json: bool,
    },
    /// Drive a wheeled robot at a constant command on flat ground and report the tracking error
    Drive {
        #[command(flatten)]
        robot: RobotArgs,
        /// Forward velocity command [m/s]
        #[arg(long, default_value_t = 0.3)]
        linear: f64,
        /// Yaw rate command [rad/s]
        #[arg(long, default_value_t = 0.5)]
        angular: f64,
        /// Simulated time [s]
        #[arg(long, default_value_t = 5.0)]
        seconds: f64,
    },
}

/// An experiment and the overrides applied to it.
#[derive(Debug, Clone, Args)]
pub struct ExperimentArgs {
    /// Experiment file (experiments/table3.ron) or name (table3)
    pub experiment: String,
    /// Named profile of overrides from experiments/profiles/ (smoke, cpu, paper) or a path to one
    #[arg(long, value_name = "PROFILE")]
    pub profile: Option<String>,
    /// Override one setting, after the profile and XNAV_… variables: key.path=value (repeatable)
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

#[derive(Debug, Subcommand)]
pub enum TrainCommand {
    /// Train one group's PPO expert with privileged observations into
    /// results/experts/<profile>/<group>/ (resumable with --resume)
    Expert(TrainExpertArgs),
    /// Train one quadruped group's locomotion policy (velocity commands → joint targets, the
    /// pipeline's `locomotion` section) into results/locomotion/<profile>/<group>/ (resumable
    /// with --resume)
    Locomotion(TrainExpertArgs),
    /// Train a student policy on the collected demonstrations into
    /// results/policies/<profile>/<method>/, then score it against the experts on held-out
    /// embodiments (resumable with --resume)
    Policy(TrainPolicyArgs),
}

/// What every training command shares.
#[derive(Debug, Args)]
pub struct TrainingRunArgs {
    /// Continue the run from its latest checkpoint
    #[arg(long)]
    pub resume: bool,
    /// Results folder [default: results/ in the project]
    #[arg(long, value_name = "DIR")]
    pub results: Option<PathBuf>,
    /// Environment-stepping threads [default: all cores]
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// burn backend: flex (CPU), or cuda / wgpu when built with those features
    #[arg(long, default_value = "flex")]
    pub backend: String,
    /// Stop (checkpointed, resumable) after this many iterations or epochs in this call
    #[arg(long, value_name = "N")]
    pub stop_after: Option<usize>,
    /// Print the summary as one JSON object
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct TrainPolicyArgs {
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// The method to train (a name in experiments/methods/: xnav, xnav_l1, …)
    #[arg(long)]
    pub method: String,
    /// Dataset [default: results/demos/<profile>/demonstrations.parquet]
    #[arg(long, value_name = "FILE")]
    pub dataset: Option<PathBuf>,
    /// Held-out episodes per training group in the final evaluation [default:
    /// experts.eval_episodes_per_level]
    #[arg(long, value_name = "N")]
    pub eval_episodes: Option<usize>,
    #[command(flatten)]
    pub run: TrainingRunArgs,
}

#[derive(Debug, Args)]
pub struct TrainExpertArgs {
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// The expert group to train
    #[arg(long, value_enum)]
    pub group: Group,
    #[command(flatten)]
    pub run: TrainingRunArgs,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Print the plan of jobs and stop
    #[arg(long)]
    pub dry_run: bool,
    /// Jobs run at once (training jobs still take turns) [default: 1]
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Environment-stepping threads per job [default: all cores / jobs]
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Folder that receives <experiment>/<profile>/ and the shared experts/, demos/ and
    /// policies/ [default: results/ in the project]
    #[arg(long, value_name = "DIR")]
    pub results: Option<PathBuf>,
    /// Where the jobs run: in this process (any number of runners may share a results folder),
    /// or submitted to Slurm with `sbatch`, one batch job per job and the evaluations as one
    /// job array
    #[arg(long, value_enum, default_value = "local")]
    pub executor: Executor,
    /// With `--executor slurm`: wait for the submitted jobs, then print the table, or name the
    /// failed jobs and their logs and exit non-zero
    #[arg(long)]
    pub wait: bool,
    #[command(flatten)]
    pub cluster: ClusterArgs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Executor {
    Local,
    Slurm,
}

/// Slurm resources, each over the profile's `cluster` section.
#[derive(Debug, Clone, Default, Args)]
pub struct ClusterArgs {
    /// Slurm partition for every job
    #[arg(long, value_name = "NAME")]
    pub partition: Option<String>,
    /// Slurm partition for training jobs (experts, policies), e.g. a GPU partition
    #[arg(long, value_name = "NAME")]
    pub training_partition: Option<String>,
    /// Slurm account to charge
    #[arg(long, value_name = "NAME")]
    pub account: Option<String>,
    /// GPUs per training job (`--gres=gpu:N`)
    #[arg(long, value_name = "N")]
    pub gpus_per_training: Option<u32>,
    /// CPUs per job (`--cpus-per-task`; also the job's stepping threads)
    #[arg(long, value_name = "N")]
    pub cpus_per_job: Option<u32>,
    /// Time limit of a training job (Slurm's format, e.g. 4:00:00)
    #[arg(long, value_name = "TIME")]
    pub training_time: Option<String>,
    /// Time limit of every other job
    #[arg(long, value_name = "TIME")]
    pub job_time: Option<String>,
}

#[derive(Debug, Args)]
pub struct StatusArgs {
    /// A run's folder, results/<experiment>/<profile>/
    pub run_dir: PathBuf,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct RunJobArgs {
    /// A run's folder, results/<experiment>/<profile>/, as `run` planned it
    pub run_dir: PathBuf,
    /// The job's id (`expert/small_quad`, `policy/xnav`, `evaluate/xnav/go2`, `report`)
    pub job: String,
    /// Environment-stepping threads [default: $SLURM_CPUS_PER_TASK, else all cores]
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A run's folder, results/<experiment>/<profile>/
    pub run_dir: PathBuf,
    /// Report the cells evaluated so far of a run that has not finished (the others are dashes)
    #[arg(long)]
    pub partial: bool,
    /// Published numbers to compare with, cell by cell (`table,method,robot,sr,spl` CSV, e.g.
    /// experiments/published/table3.csv): writes tables/<table>_vs_paper.md
    #[arg(long, value_name = "CSV")]
    pub paper: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ReplicatesArgs {
    /// The runs' folders, replicate 0 first: results/table3/cpu results/table3/cpu.student_seed_1 …
    #[arg(required = true)]
    pub run_dirs: Vec<PathBuf>,
    /// Leave out the cells some run has not evaluated yet (each named on stderr) instead of
    /// stopping at the first
    #[arg(long)]
    pub partial: bool,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// A trained student's folder: results/policies/<profile>/<method>
    pub policy: PathBuf,
    /// The robot: a file's path or a name in robots/
    #[arg(long)]
    pub robot: String,
    /// Trials [default: the policy's profile's eval.trials_per_robot]
    #[arg(long)]
    pub trials: Option<u32>,
    /// The evaluation suite [default: eval_suite]
    #[arg(long)]
    pub suite: Option<String>,
    /// Threads [default: all cores]
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// A policy folder: an expert's (results/experts/<profile>/<group>/policy) or a student's
    /// (results/policies/<profile>/<method>)
    pub policy: PathBuf,
    /// The folder to write the four files into
    #[arg(long)]
    pub out: PathBuf,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// A results folder: results/, or a run's results/<experiment>/<profile>/
    pub results: PathBuf,
    /// Also evaluate K of the run's committed cells again (chosen at random from --seed) with
    /// this build, into a scratch folder, and report every trial that differs; RESULTS must be a
    /// run's folder
    #[arg(long, value_name = "K")]
    pub rerun: Option<usize>,
    /// The seed that chooses the cells to rerun
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Threads for the reruns (all cores by default); the trials do not depend on it
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print one JSON object
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// RON files to check
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum ListWhat {
    Robots,
    Environments,
    Methods,
    Experiments,
    Profiles,
    Pipelines,
}

#[derive(Debug, Args)]
pub struct ListArgs {
    /// What to list
    pub what: ListWhat,
}

#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Print an experiment fully resolved (pipeline inlined, overrides applied, every referenced
    /// robot, environment and method included) as RON
    Show(ExperimentArgs),
}
