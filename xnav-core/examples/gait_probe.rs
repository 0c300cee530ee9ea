//! Runs the privileged goal-seeking controller on one expert group and prints how its
//! episodes end, for sweeps of the controller's quadruped gains.
//!
//! ```text
//! cargo run --release -p xnav-core --example gait_probe -- \
//!     GROUP LEVEL EPISODES [turn stride_cutoff attitude attitude_rate]
//! ```
use std::path::Path;

use xnav_core::config::environment::EnvironmentFile;
use xnav_core::config::robot::RobotGroup;
use xnav_core::config::{OverrideRequest, Project, resolve_experiment};
use xnav_core::task::env::{Ending, GoalSeekingGains, NavEnv, VecEnv};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let group = match args[1].as_str() {
        "wheeled" => RobotGroup::Wheeled,
        "small_quad" => RobotGroup::SmallQuad,
        _ => RobotGroup::LargeQuad,
    };
    let level: u32 = args[2].parse().unwrap();
    let episodes: usize = args[3].parse().unwrap();
    let mut gains = GoalSeekingGains::default();
    let extra: Vec<f64> = args[4..].iter().map(|a| a.parse().unwrap()).collect();
    if extra.len() == 6 {
        gains = GoalSeekingGains {
            turn: extra[0],
            stride_cutoff: extra[1],
            attitude: extra[2],
            attitude_rate: extra[3],
            speed: extra[4],
            side_speed: extra[5],
        };
    }
    let project = Project::discover(Path::new(".")).unwrap();
    let request = OverrideRequest { profile: Some("cpu".into()), ..Default::default() };
    let mut resolved = resolve_experiment(&project, Path::new("experiments/table3.ron"), &request).unwrap();
    if let Ok(text) = std::env::var("PROBE_PRIOR") {
        let v: Vec<f64> = text.split(',').map(|x| x.parse().unwrap()).collect();
        let prior = xnav_core::config::experiment::ActionPrior::FootTrot {
            frequency: v[0],
            stride: v[1],
            clearance: v[2],
            lead: v.get(3).copied().unwrap_or(0.0),
        };
        for g in &mut resolved.settings.experts.groups {
            if g.action_prior.is_some() {
                g.action_prior = Some(prior);
            }
        }
    }
    let spec = resolved.settings.experts.groups.iter().find(|g| g.group == group).unwrap();
    let mut template = resolved.robots[&spec.template].clone();
    // PROBE_GAINS=kp_scale,kd_scale multiplies the template's PD gains (v_temp of eq. 2).
    if let (Ok(text), xnav_core::config::robot::RobotFile::QuadrupedTemplate(t)) =
        (std::env::var("PROBE_GAINS"), &mut template)
    {
        let v: Vec<f64> = text.split(',').map(|x| x.parse().unwrap()).collect();
        t.template.pd_gains.kp *= v[0];
        t.template.pd_gains.kd *= v[1];
    }
    let template = &template;
    let EnvironmentFile::TrainingGrid(grid) = &resolved.environments[&resolved.settings.experts.grid] else { panic!() };
    let list: Vec<NavEnv> = (0..8)
        .map(|i| {
            let mut e =
                NavEnv::new(&resolved.settings, grid, group, &spec.template, template, i, resolved.settings.seed);
            e.set_goal_seeking_gains(gains);
            e.set_level(level);
            e
        })
        .collect();
    let mut vec = VecEnv::new(list, 2);
    let mut done = Vec::new();
    let mut max_tilt = [0.0f64; 8];
    let mut tilts = Vec::new();
    let mut vx = [0.0f64; 8];
    let mut vy = [0.0f64; 8];
    let mut params: Vec<Vec<f64>> = vec.envs.iter().map(|e| e.embodiment_parameters().to_vec()).collect();
    let verbose = std::env::var("PROBE_VERBOSE").is_ok();
    while done.len() < episodes {
        let plain = std::env::var("PROBE_PLAIN").is_ok();
        let actions: Vec<Vec<f64>> =
            vec.envs.iter_mut().map(|e| if plain { vec![0.0; 12] } else { e.goal_seeking_action() }).collect();
        for (k, e) in vec.envs.iter().enumerate() {
            max_tilt[k] = max_tilt[k].max((-e.projected_gravity().z).acos());
            vx[k] += e.base_linear_velocity().x;
            vy[k] += e.base_linear_velocity().y;
        }
        if std::env::var("PROBE_TRACE").is_ok() && done.is_empty() {
            let e = &vec.envs[0];
            let (q, _) = e.joint_state().unwrap();
            let target = e.effective_action(&actions[0]);
            let model = e.model();
            let standing: [f64; 12] = model.nominal_q().try_into().unwrap();
            let mut tq = standing;
            if let xnav_core::robot::model::Actuation::Legs { action_scale, .. } = &model.actuation {
                for k in 0..12 {
                    tq[k] += action_scale * target[k];
                }
            }
            let foot = model.foot_position(0, &q);
            let want = model.foot_position(0, &tq);
            let stand = model.foot_position(0, &standing);
            let world = e.base_position() + e.base_rotation() * foot;
            print!(
                "world foot ({:+.3},{:+.3}) base x {:+.3} z {:.3} | ",
                world.x,
                world.z,
                e.base_position().x,
                e.base_position().z
            );
            println!(
                "FL target ({:+.3},{:+.3}) actual ({:+.3},{:+.3}) vx {:+.2} q {:+.2} {:+.2} tq {:+.2} {:+.2}",
                want.x - stand.x,
                want.z - stand.z,
                foot.x - stand.x,
                foot.z - stand.z,
                e.base_linear_velocity().x,
                q[1],
                q[2],
                tq[1],
                tq[2]
            );
        }
        let (_, finished) = vec.step(&actions);
        for r in finished {
            tilts.push(max_tilt[r.env].to_degrees());
            if verbose {
                let steps = r.steps as f64;
                println!(
                    "{:?} steps {} vx {:.3} vy {:.3} tilt {:.0} params {:.2?}",
                    r.ending,
                    r.steps,
                    vx[r.env] / steps,
                    vy[r.env] / steps,
                    max_tilt[r.env].to_degrees(),
                    params[r.env]
                );
            }
            vx[r.env] = 0.0;
            vy[r.env] = 0.0;
            max_tilt[r.env] = 0.0;
            vec.envs[r.env].set_level(level);
            params[r.env] = vec.envs[r.env].embodiment_parameters().to_vec();
            done.push(r);
        }
    }
    done.truncate(episodes);
    let n = done.len() as f64;
    let success = done.iter().filter(|r| r.success).count() as f64 / n;
    let falls = done.iter().filter(|r| r.ending == Ending::Fell).count() as f64 / n;
    let speed = done.iter().map(|r| r.progress_speed).sum::<f64>() / n;
    let to_goal = done.iter().map(|r| r.speed_to_goal).sum::<f64>() / n;
    let fall_steps: Vec<usize> = done.iter().filter(|r| r.ending == Ending::Fell).map(|r| r.steps).collect();
    let mean_tilt = tilts.iter().sum::<f64>() / tilts.len() as f64;
    println!(
        "{} L{level} {gains:?}: success {:.3} falls {:.3} progress {:.3} m/s to_goal {:.3} m/s mean max tilt {:.1} deg \
            fall steps {:?}",
        args[1], success, falls, speed, to_goal, mean_tilt, fall_steps
    );
}
