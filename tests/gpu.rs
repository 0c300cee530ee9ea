//! The GPU path on the smoke profile: one PPO iteration of the wheeled expert and one epoch of
//! Nav-ACT on burn's `wgpu` backend, and both policies read back and act on the CPU backend.
//!
//! It needs a build with `--features wgpu` and a Vulkan driver. CI installs Mesa's lavapipe, a
//! software Vulkan driver (`.ci/run`):
//!
//! ```sh
//! cargo test -p xnav-learn --features wgpu --test gpu -- --nocapture
//! ```
//!
//! Without either, the test prints SKIPPED and why.

#[cfg(not(feature = "wgpu"))]
#[test]
fn wgpu_smoke() {
    eprintln!("SKIPPED: built without the wgpu backend (cargo test -p xnav-learn --features wgpu --test gpu)");
}

#[cfg(feature = "wgpu")]
mod on_wgpu {
    use std::path::{Path, PathBuf};

    use xnav_core::config::environment::EnvironmentFile;
    use xnav_core::config::method::{ChunkInference, ChunkLoss, InferenceStrategy};
    use xnav_core::config::robot::{RobotGroup, RobotKind};
    use xnav_core::config::{Catalog, OverrideRequest, Project, ResolvedExperiment, resolve_experiment};
    use xnav_core::task::demos::{DemoEpisode, DemoSet};
    use xnav_core::task::env::terms::unified_layout;
    use xnav_learn::ppo::checkpoint::ExpertPolicy;
    use xnav_learn::ppo::run::{Outcome, RunOptions, read_metrics, train_expert};
    use xnav_learn::ppo::train::ExpertSetup;
    use xnav_learn::student::navact::NavActShape;
    use xnav_learn::student::policy::{NetworkSpec, load_policy};
    use xnav_learn::student::train::{StudentOutcome, StudentRun, train_student};

    /// Where the Vulkan loader looks for drivers, and the variables that point it elsewhere.
    fn vulkan_drivers() -> Vec<PathBuf> {
        let mut found = Vec::new();
        for variable in ["VK_ICD_FILENAMES", "VK_DRIVER_FILES"] {
            if let Ok(list) = std::env::var(variable) {
                found.extend(std::env::split_paths(&list).filter(|p| p.is_file()));
            }
        }
        for dir in ["/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d"] {
            if let Ok(entries) = std::fs::read_dir(dir) {
                found
                    .extend(entries.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "json")));
            }
        }
        found
    }

    fn resolved() -> ResolvedExperiment {
        let project = Project::at(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."));
        let path = project.folder(Catalog::Experiments).join("table3.ron");
        let request = OverrideRequest {
            profile: Some("smoke".into()),
            set: vec!["experts.ppo.iterations=1".into(), "experts.eval_episodes_per_level=1".into()],
            ..Default::default()
        };
        resolve_experiment(&project, &path, &request).unwrap()
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xnav-gpu-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn wgpu() -> burn::prelude::Device {
        xnav_learn::device::device("wgpu").unwrap()
    }

    fn expert_iteration(r: &ResolvedExperiment) {
        let group = RobotGroup::Wheeled;
        let spec = r.settings.experts.groups.iter().find(|g| g.group == group).unwrap().clone();
        let EnvironmentFile::TrainingGrid(grid) = r.environments[&r.settings.experts.grid].clone() else { panic!() };
        let setup = ExpertSetup {
            settings: r.settings.clone(),
            group,
            template: r.robots[&spec.template].clone(),
            template_name: spec.template,
            grid,
            threads: 2,
            device: wgpu(),
        };
        let out = scratch("expert");
        let options = RunOptions {
            out_dir: out.clone(),
            resume: false,
            resolved_ron: "gpu test".into(),
            command: "gpu test".into(),
            eval_levels: vec![0],
            eval_episodes_per_level: 1,
            stop_after: None,
        };
        let started = std::time::Instant::now();
        let Outcome::Finished(summary) = train_expert(setup, &options, &mut |_, _| {}).unwrap() else {
            panic!("paused")
        };
        eprintln!("wgpu: one smoke expert iteration in {:.1} s", started.elapsed().as_secs_f64());
        assert_eq!(summary.iterations, 1);
        for row in read_metrics(&out.join("metrics.csv"), usize::MAX).unwrap() {
            for name in ["surrogate_loss", "value_loss", "entropy", "kl", "grad_norm"] {
                let v = row.get(name).unwrap();
                assert!(v.is_finite(), "{name} = {v} on wgpu");
            }
        }
        // Trained on the GPU, deployed on the CPU.
        let policy = ExpertPolicy::load(&out.join("policy"), &xnav_learn::device::device("flex").unwrap()).unwrap();
        let actions = policy.act(&vec![0.1; policy.meta.observation_size]);
        assert!(actions.len() == 1 && actions[0].iter().all(|a| a.is_finite()), "{actions:?}");
        let _ = std::fs::remove_dir_all(&out);
    }

    fn student_epoch(r: &ResolvedExperiment) {
        let layout = unified_layout(&r.settings.unified);
        let steps = 40;
        let episode = |group: RobotGroup, k: usize| DemoEpisode {
            episode_id: k as u64,
            expert_id: group.snake_name().into(),
            group,
            embodiment_id: k as u64,
            level: 0,
            success: true,
            final_goal_distance: 0.3,
            observations: (0..steps * layout.size()).map(|i| ((i * 37 + k) % 101) as f32 / 101.0).collect(),
            actions: (0..steps * 14).map(|i| ((i * 13 + k) % 29) as f32 / 29.0 - 0.5).collect(),
        };
        let set = DemoSet {
            observation: layout.clone(),
            episodes: (0..6)
                .map(|k| episode(if k % 2 == 0 { RobotGroup::Wheeled } else { RobotGroup::SmallQuad }, k))
                .collect(),
        };
        let mut training = r.settings.distillation.training;
        training.epochs = 1;
        // Half the episodes held out, so that the validation loss is computed on the GPU too.
        training.validation_fraction = 0.5;
        let out = scratch("student");
        let run = StudentRun {
            method: "xnav".into(),
            network: NetworkSpec::NavAct,
            shape: NavActShape::new(&layout, &r.settings.distillation, 4, 6),
            inference: ChunkInference {
                wheeled: InferenceStrategy::TemporalEnsemble,
                quadruped: InferenceStrategy::FirstAction,
                temporal_ensemble_k: 1e-4,
                executed_steps: 6,
            },
            loss: ChunkLoss::Mse,
            training,
            seed: 5,
            out_dir: out.clone(),
            resume: false,
            resolved_ron: "gpu test".into(),
            stop_after: None,
            device: wgpu(),
            teacher: None,
            warm_start: None,
        };
        let started = std::time::Instant::now();
        let StudentOutcome::Finished { policy_dir, metrics, .. } =
            train_student::<xnav_learn::student::navact::NavAct>(&set, &run, &mut |_| {}).unwrap()
        else {
            panic!("paused")
        };
        eprintln!("wgpu: one smoke Nav-ACT epoch in {:.1} s", started.elapsed().as_secs_f64());
        assert_eq!(metrics.len(), 1);
        assert!(metrics[0].train_loss.is_finite() && metrics[0].validation_loss.is_finite(), "{:?}", metrics[0]);
        let mut policy =
            load_policy("xnav", &policy_dir, &layout, None, &xnav_learn::device::device("flex").unwrap()).unwrap();
        policy.start(&[RobotKind::Wheeled]);
        let actions = policy.act(&[set.episodes[0].observations[..layout.size()].to_vec()]);
        assert!(actions[0].iter().all(|a| a.is_finite()), "{actions:?}");
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn wgpu_smoke() {
        let drivers = vulkan_drivers();
        if drivers.is_empty() {
            eprintln!(
                "SKIPPED: no Vulkan driver found (no ICD file in /usr/share/vulkan/icd.d or /etc/vulkan/icd.d, and \
                 VK_ICD_FILENAMES unset); on Debian `apt-get install mesa-vulkan-drivers` gives lavapipe"
            );
            return;
        }
        eprintln!("Vulkan drivers: {drivers:?}");
        let r = resolved();
        expert_iteration(&r);
        student_epoch(&r);
    }
}
