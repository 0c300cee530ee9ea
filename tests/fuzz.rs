//! Seeded mutation fuzzing of every loader: the shipped RON files (robots, environments,
//! methods, pipelines, profiles, experiments), the URDF import, the OBJ reader, the demonstration
//! and trial Parquet readers, expert checkpoints and the expert and student policy files.
//!
//! Each input is mutated (truncated, bytes flipped, spans deleted or repeated, numbers replaced
//! by huge, negative, NaN or wrongly typed values, deep nesting inserted) and loaded again. The
//! result must be `Ok` or an error: never a panic, never one allocation of 256 MiB or more (the
//! allocator below records the largest request), never a case slower than 20 s.
//!
//! `XNAV_FUZZ_CASES` sets the cases per input (default 40, about 3 000 cases in all, ~1 min);
//! `XNAV_FUZZ_SEED` the seed. The counts print in the test output.

// The allocator that records the largest request needs `unsafe impl GlobalAlloc`.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use xnav_core::config::robot::RobotFile;
use xnav_core::config::{AnyConfig, Catalog, FileKind, OverrideRequest, Project, SourceFile, resolve_experiment};
use xnav_core::rng::Rng;

/// Passes every request to the system allocator and records the largest one.
struct Largest;

static LARGEST_REQUEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST_REQUEST.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST_REQUEST.fetch_max(new_size, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Largest = Largest;

const ALLOCATION_LIMIT: usize = 256 << 20;
const CASE_LIMIT: Duration = Duration::from_secs(20);

fn root() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).to_path_buf()
}

fn cases() -> usize {
    std::env::var("XNAV_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(40)
}

fn seed() -> u64 {
    std::env::var("XNAV_FUZZ_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(20261215)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xnav-fuzz-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const REPLACEMENTS: &[&str] = &[
    "1e308",
    "-1e308",
    "1e999",
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0.0",
    "1e-320",
    "18446744073709551616",
    "4294967296",
    "1000000000",
    "\"x\"",
    "[]",
    "()",
    "{}",
    "true",
    "Some(1)",
    "None",
];

/// One mutation of `input`; text mutations replace number-like tokens and insert nesting.
fn mutate(input: &[u8], text: bool, rng: &mut Rng) -> (String, Vec<u8>) {
    let mut bytes = input.to_vec();
    let n = bytes.len().max(1);
    let at = rng.below(n as u64) as usize;
    let kinds = if text { 7 } else { 4 };
    let kind = rng.below(kinds);
    let what = match kind {
        0 => {
            bytes.truncate(at);
            format!("truncated at {at}")
        }
        1 => {
            let flips = 1 + rng.below(4) as usize;
            for _ in 0..flips {
                let i = rng.below(n as u64) as usize;
                if i < bytes.len() {
                    bytes[i] ^= 1 << rng.below(8);
                }
            }
            format!("{flips} bits flipped")
        }
        2 => {
            let len = (1 + rng.below(64) as usize).min(bytes.len().saturating_sub(at));
            bytes.drain(at..at + len);
            format!("{len} bytes deleted at {at}")
        }
        3 => {
            let len = (1 + rng.below(256) as usize).min(bytes.len().saturating_sub(at));
            let span: Vec<u8> = bytes[at..at + len].to_vec();
            let times = 1 + rng.below(8) as usize;
            for _ in 0..times {
                bytes.splice(at..at, span.iter().copied());
            }
            format!("{len} bytes at {at} repeated {times}×")
        }
        4 | 5 => {
            // The number nearest after `at`, replaced.
            let start = (at..bytes.len()).find(|&i| bytes[i].is_ascii_digit()).unwrap_or(bytes.len());
            let end = (start..bytes.len())
                .find(|&i| !(bytes[i].is_ascii_digit() || bytes[i] == b'.' || bytes[i] == b'e'))
                .unwrap_or(bytes.len());
            let replacement = REPLACEMENTS[rng.below(REPLACEMENTS.len() as u64) as usize];
            bytes.splice(start..end, replacement.bytes());
            format!("number at {start} replaced by {replacement}")
        }
        _ => {
            let (open, close) = [("(", ")"), ("[", "]"), ("{", "}"), ("<link>", "</link>")][rng.below(4) as usize];
            let depth = 1000 + rng.below(20_000) as usize;
            let nest = open.repeat(depth) + &close.repeat(depth);
            bytes.splice(at..at, nest.bytes());
            format!("{depth} levels of {open} inserted at {at}")
        }
    };
    (what, bytes)
}

#[derive(Default)]
struct Tally {
    cases: usize,
    ok: usize,
    errors: usize,
    failures: Vec<String>,
}

/// Loads `cases()` mutations of `input` with `load`, counting outcomes.
fn fuzz(
    tally: &mut Tally,
    label: &str,
    input: &[u8],
    text: bool,
    rng: &mut Rng,
    load: &dyn Fn(&[u8]) -> Result<(), String>,
) {
    for case in 0..cases() {
        let (what, bytes) = mutate(input, text, rng);
        LARGEST_REQUEST.store(0, Ordering::Relaxed);
        let started = Instant::now();
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| load(&bytes)));
        let (elapsed, largest) = (started.elapsed(), LARGEST_REQUEST.load(Ordering::Relaxed));
        tally.cases += 1;
        let case = format!("{label} case {case} ({what})");
        match outcome {
            Ok(Ok(())) => tally.ok += 1,
            Ok(Err(_)) => tally.errors += 1,
            Err(p) => {
                let message = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                tally.failures.push(format!("{case}: panicked: {message}"));
            }
        }
        if largest >= ALLOCATION_LIMIT {
            tally.failures.push(format!("{case}: one allocation of {} MiB", largest >> 20));
        }
        if elapsed > CASE_LIMIT {
            tally.failures.push(format!("{case}: took {:.1} s", elapsed.as_secs_f64()));
        }
    }
}

fn report(name: &str, tally: &Tally) {
    // Written to stderr directly, not through `println!`, so the counts show in the test output
    // without `--nocapture`.
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "fuzz {name}: {} cases, {} loaded, {} rejected with an error, {} failures",
        tally.cases,
        tally.ok,
        tally.errors,
        tally.failures.len()
    );
    assert!(
        tally.failures.is_empty(),
        "{name}: {} of {} cases failed:\n{}",
        tally.failures.len(),
        tally.cases,
        tally.failures.iter().take(20).cloned().collect::<Vec<_>>().join("\n")
    );
}

fn ron_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().flatten().map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            ron_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "ron") {
            out.push(path);
        }
    }
}

#[test]
fn mutated_config_files_load_or_fail_with_an_error() {
    let project = Project::at(root());
    let mut files = Vec::new();
    for catalog in [Catalog::Robots, Catalog::Environments, Catalog::Experiments] {
        ron_files(&project.folder(catalog), &mut files);
    }
    let mut rng = Rng::new(seed());
    let mut tally = Tally::default();
    for path in &files {
        let original = SourceFile::read(path, path.clone()).unwrap();
        let kind = FileKind::detect(&original, path).unwrap();
        let dir = path.parent().unwrap().to_path_buf();
        let label = path.strip_prefix(root()).unwrap_or(path).display().to_string();
        fuzz(&mut tally, &label, original.text.as_bytes(), true, &mut rng, &|bytes| {
            let file = SourceFile::from_text(path.clone(), String::from_utf8_lossy(bytes).into_owned());
            let parsed = AnyConfig::parse(&file, kind).map_err(|e| e.to_string())?;
            // A robot that parses is also built, as a run would.
            if let AnyConfig::Robot(robot) = parsed {
                xnav_core::robot::model_of("fuzzed", &robot, &dir).map_err(|e| e.to_string())?;
            }
            Ok(())
        });
    }
    report("config files", &tally);
}

#[test]
fn mutated_urdf_and_obj_files_load_or_fail_with_an_error() {
    let mut rng = Rng::new(seed() ^ 1);
    let mut tally = Tally::default();
    let dir = scratch("urdf");
    for name in ["go2", "a1", "jackal"] {
        let ron = root().join("robots/urdf").join(format!("{name}.ron"));
        let file = SourceFile::read(&ron, ron.clone()).unwrap();
        let AnyConfig::Robot(RobotFile::Urdf(mut robot)) = AnyConfig::parse(&file, FileKind::Robot).unwrap() else {
            panic!("{name} is a URDF robot")
        };
        let original = std::fs::read(root().join("robots/urdf").join(&robot.urdf)).unwrap();
        // The mutated URDF sits where the original does, relative to the robot file, so its
        // mesh paths still resolve.
        let urdf_dir = root().join("robots/urdf").join(&robot.urdf).parent().unwrap().to_path_buf();
        let mutated = dir.join(format!("{name}.urdf"));
        robot.urdf = mutated.to_string_lossy().into_owned();
        let robot = RobotFile::Urdf(robot);
        fuzz(&mut tally, &format!("{name}.urdf"), &original, true, &mut rng, &|bytes| {
            std::fs::write(&mutated, bytes).unwrap();
            xnav_core::robot::model_of(name, &robot, &urdf_dir).map(|_| ()).map_err(|e| e.to_string())
        });
    }
    let obj = std::fs::read(root().join("environments/houses/house_a.obj")).unwrap();
    fuzz(&mut tally, "house_a.obj", &obj, true, &mut rng, &|bytes| {
        xnav_core::world::mesh::parse_obj(
            &String::from_utf8_lossy(bytes),
            xnav_core::config::environment::UpAxis::Z,
            1.0,
        )
        .map(|_| ())
        .map_err(|e| e.to_string())
    });
    report("URDF and OBJ", &tally);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn mutated_parquet_checkpoint_and_policy_files_load_or_fail_with_an_error() {
    use xnav_core::config::robot::RobotGroup;
    use xnav_core::metrics::TrialRecord;
    use xnav_learn::ppo::checkpoint::{Checkpoint, ExpertPolicy};

    let project = Project::at(root());
    let request = OverrideRequest {
        profile: Some("smoke".into()),
        set: vec!["experts.ppo.iterations=1".into()],
        ..Default::default()
    };
    let r = resolve_experiment(&project, &project.folder(Catalog::Experiments).join("table3.ron"), &request).unwrap();
    let device = xnav_learn::device::device("flex").unwrap();
    let dir = scratch("binary");
    let mut rng = Rng::new(seed() ^ 2);
    let mut tally = Tally::default();

    // An expert of one iteration: its policy files and checkpoint.
    let spec = r.settings.experts.groups.iter().find(|g| g.group == RobotGroup::Wheeled).unwrap().clone();
    let xnav_core::config::environment::EnvironmentFile::TrainingGrid(grid) =
        r.environments[&r.settings.experts.grid].clone()
    else {
        panic!()
    };
    let setup = xnav_learn::ppo::train::ExpertSetup {
        settings: r.settings.clone(),
        group: RobotGroup::Wheeled,
        template: r.robots[&spec.template].clone(),
        template_name: spec.template.clone(),
        grid,
        threads: 1,
        device: device.clone(),
        locomotion: None,
    };
    let expert_dir = dir.join("expert");
    let options = xnav_learn::ppo::run::RunOptions {
        out_dir: expert_dir.clone(),
        resume: false,
        resolved_ron: "fuzz".into(),
        command: "fuzz".into(),
        eval_levels: vec![0],
        eval_episodes_per_level: 1,
        stop_after: None,
    };
    xnav_learn::ppo::run::train_expert(setup, &options, &mut |_, _| {}).unwrap();
    let checkpoint = Checkpoint::latest(&expert_dir.join("checkpoints")).unwrap().unwrap();
    let mut expert_files: Vec<PathBuf> = ["policy/policy.json", "policy/model.bpk", "checkpoints/latest.json"]
        .iter()
        .map(|f| expert_dir.join(f))
        .collect();
    expert_files
        .extend(["state.json", "model.bpk", "optimizer.bpk", "files.json"].iter().map(|f| checkpoint.dir.join(f)));
    // The checkpoint's own files once more without its files.json (as written before there was
    // one), so that their readers, not the hash check, see the damage.
    let manifest = checkpoint.dir.join("files.json");
    let manifest_bytes = std::fs::read(&manifest).unwrap();
    let unlisted: Vec<PathBuf> = ["state.json", "model.bpk", "latest.json"]
        .iter()
        .map(|f| if *f == "latest.json" { expert_dir.join("checkpoints").join(f) } else { checkpoint.dir.join(f) })
        .collect();
    for (file, listed) in expert_files.iter().map(|f| (f, true)).chain(unlisted.iter().map(|f| (f, false))) {
        let original = std::fs::read(file).unwrap();
        let text = file.extension().is_some_and(|e| e == "json");
        let label =
            format!("{}{}", file.strip_prefix(&dir).unwrap().display(), if listed { "" } else { " (no files.json)" });
        if !listed {
            let _ = std::fs::remove_file(&manifest);
        }
        fuzz(&mut tally, &label, &original, text, &mut rng, &|bytes| {
            std::fs::write(file, bytes).unwrap();
            let result = (|| {
                let policy = ExpertPolicy::load(&expert_dir.join("policy"), &device).map_err(|e| e.to_string())?;
                let observation = vec![0.25f32; policy.meta.observation_size];
                let _ = policy.act(&observation);
                let c = Checkpoint::latest(&expert_dir.join("checkpoints"))
                    .map_err(|e| e.to_string())?
                    .ok_or("no checkpoint")?;
                let fresh = xnav_learn::ppo::model::ActorCritic::new(
                    c.state.meta.observation_size,
                    c.state.meta.action_size,
                    &c.state.meta.actor_hidden,
                    &c.state.meta.critic_hidden,
                    1.0,
                    &device,
                );
                c.load_model(fresh).map_err(|e| e.to_string())?;
                Ok::<(), String>(())
            })();
            std::fs::write(file, &original).unwrap();
            result
        });
        std::fs::write(&manifest, &manifest_bytes).unwrap();
    }

    // Trial records.
    let trials = dir.join("trials.parquet");
    let records: Vec<TrialRecord> = (0..8)
        .map(|i| TrialRecord {
            experiment: "table3".into(),
            method: "bc".into(),
            robot: "go2".into(),
            trial: i,
            seed: 7,
            environment: i,
            level: 0,
            success: i % 2 == 0,
            geodesic_m: 2.5,
            path_m: 3.0,
            steps: 700,
            collisions: 1,
            final_distance_m: 0.4,
            termination: "timeout".into(),
            failure: "timeout".into(),
            wall_s: 1.0,
            speed_to_goal_mps: 0.5,
        })
        .collect();
    xnav_data::trials::write(&trials, &records).unwrap();
    let original = std::fs::read(&trials).unwrap();
    fuzz(&mut tally, "trials.parquet", &original, false, &mut rng, &|bytes| {
        std::fs::write(&trials, bytes).unwrap();
        xnav_data::trials::read(&trials).map(|_| ()).map_err(|e| e.to_string())
    });

    // A demonstration dataset of two short episodes, and a BC student trained on it.
    let layout = xnav_core::task::env::terms::unified_layout(&r.settings.unified);
    let steps = 12;
    let episode = |group: RobotGroup, k: usize| xnav_core::task::demos::DemoEpisode {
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
    let set = xnav_core::task::demos::DemoSet {
        observation: layout.clone(),
        episodes: vec![episode(RobotGroup::Wheeled, 0), episode(RobotGroup::SmallQuad, 1)],
    };
    let meta = xnav_data::demos::DatasetMeta {
        format: xnav_data::demos::FORMAT.into(),
        observation_slices: xnav_data::demos::DatasetMeta::slices_of(&layout),
        action_size: 14,
        episodes: 2,
        steps: set.steps(),
        experts: Vec::new(),
        command: "fuzz".into(),
        resolved_config: String::new(),
    };
    let demos = dir.join("demos/demonstrations.parquet");
    xnav_data::demos::write(&demos, &set, &meta).unwrap();
    for file in [demos.clone(), xnav_data::demos::meta_path(&demos)] {
        let original = std::fs::read(&file).unwrap();
        let text = file.extension().is_some_and(|e| e == "json");
        fuzz(
            &mut tally,
            &file.strip_prefix(&dir).unwrap().display().to_string(),
            &original,
            text,
            &mut rng,
            &|bytes| {
                std::fs::write(&file, bytes).unwrap();
                let result = xnav_data::demos::read(&demos, &layout)
                    .map(|_| ())
                    .and_then(|_| xnav_data::demos::info(&demos).map(|_| ()))
                    .map_err(|e| e.to_string());
                std::fs::write(&file, &original).unwrap();
                result
            },
        );
    }

    let student_dir = dir.join("bc");
    let mut training = r.settings.distillation.training;
    training.epochs = 1;
    let run = xnav_learn::student::train::StudentRun {
        method: "bc".into(),
        network: xnav_learn::student::policy::NetworkSpec::Bc { hidden: vec![16] },
        shape: xnav_learn::student::navact::NavActShape::new(&layout, &r.settings.distillation, 1, 1),
        inference: r.methods["xnav"].inference().copied().unwrap(),
        loss: xnav_core::config::method::ChunkLoss::Mse,
        training,
        seed: 3,
        out_dir: student_dir.clone(),
        resume: false,
        resolved_ron: "fuzz".into(),
        stop_after: None,
        device: device.clone(),
        teacher: None,
        warm_start: None,
    };
    xnav_learn::student::train::train_student::<xnav_learn::student::nets::BcNet>(&set, &run, &mut |_| {}).unwrap();
    for name in ["policy.json", "model.bpk"] {
        let file = student_dir.join("policy").join(name);
        let original = std::fs::read(&file).unwrap();
        fuzz(&mut tally, &format!("bc/policy/{name}"), &original, name.ends_with(".json"), &mut rng, &|bytes| {
            std::fs::write(&file, bytes).unwrap();
            let result =
                xnav_learn::student::policy::load_policy("bc", &student_dir.join("policy"), &layout, None, &device)
                    .map(|mut policy| {
                        policy.start(&[xnav_core::config::robot::RobotKind::Wheeled]);
                        let _ = policy.act(&[vec![0.5f32; layout.size()]]);
                    })
                    .map_err(|e| e.to_string());
            std::fs::write(&file, &original).unwrap();
            result
        });
    }
    report("Parquet, checkpoints and policies", &tally);
    let _ = std::fs::remove_dir_all(dir);
}
