//! Every observation term defined once: its width for a robot and the code that writes it, side
//! by side. Layouts are computed from these widths and the environment writes through the same
//! definitions, so the two cannot drift apart; `tests/task.rs` writes every term of every group
//! and compares its length with its width.
//!
//! Expert (privileged, Section IV.A.1): `[a, o_prio, l_g, λ, o_embod, o_scan]` and the terms not
//! in the paper. Student (unified, eq. 10): `[l_g, o_prio^uni, o_hist^uni, o_ray]`, of 2, 30, 220
//! and 128 values (380) with the paper's settings; the goal is 2-d (x, y in the robot's heading
//! frame).
//! `unified.gait_clock` adds the experts' gait phase (2) after the proprioception.

use super::NavEnv;
use crate::config::experiment::{HeightScan, ObservationTerm, UnifiedSpace};
use crate::config::robot::RobotKind;
use crate::robot::model::Actuation;
use crate::task::layout::{
    Layout, PATH_AHEAD_DISTANCES, action_size, embodiment_size, proprioception_size, unified_action_layout,
    unified_proprioception_size,
};

/// What an expert term's width depends on.
#[derive(Debug, Clone, Copy)]
pub struct TermShape<'a> {
    /// The robot's kind.
    pub kind: RobotKind,
    /// The experts' height scan.
    pub scan: &'a HeightScan,
    /// Whether a gait prior drives the robot.
    pub gait_prior: bool,
}

/// An expert term: its width (`None` where the robot has no such part, as the gait phase without
/// a gait prior) and its writer, which appends exactly that many values.
struct ExpertTerm {
    width: fn(TermShape<'_>) -> Option<usize>,
    write: fn(&NavEnv, &mut Vec<f32>),
}

fn expert_term(term: ObservationTerm) -> ExpertTerm {
    match term {
        ObservationTerm::LastAction => ExpertTerm {
            width: |s| Some(action_size(s.kind)),
            write: |env, obs| obs.extend(env.last_action.iter().map(|a| *a as f32)),
        },
        ObservationTerm::Proprioception => ExpertTerm {
            width: |s| Some(proprioception_size(s.kind)),
            write: |env, obs| {
                let (values, len) = env.proprioception();
                obs.extend_from_slice(&values[..len]);
            },
        },
        ObservationTerm::Goal => ExpertTerm {
            width: |_| Some(2),
            write: |env, obs| {
                let (x, y) = env.goal_in_robot_frame();
                obs.extend([x as f32, y as f32]);
            },
        },
        ObservationTerm::TimeLeft => ExpertTerm {
            width: |_| Some(1),
            write: |env, obs| obs.push((1.0 - env.step as f64 / env.episode_steps() as f64) as f32),
        },
        ObservationTerm::Embodiment => ExpertTerm {
            width: |s| Some(embodiment_size(s.kind)),
            write: |env, obs| obs.extend(env.embodiment.iter().map(|x| *x as f32)),
        },
        ObservationTerm::HeightScan => {
            ExpertTerm { width: |s| Some(scan_points(s.scan)), write: |env, obs| env.height_scan_into(obs) }
        }
        ObservationTerm::HeightScanAboveGround => ExpertTerm {
            width: |s| Some(scan_points(s.scan)),
            write: |env, obs| {
                let start = obs.len();
                env.height_scan_into(obs);
                let base_above_ground = if env.settings.experts.height_scan.every > 1 {
                    env.held_base_above_ground
                } else {
                    env.base_above_ground()
                };
                for h in &mut obs[start..] {
                    *h = base_above_ground - *h;
                }
            },
        },
        ObservationTerm::GaitPhase => ExpertTerm {
            width: |s| s.gait_prior.then_some(2),
            write: |env, obs| {
                if let Some(prior) = &env.prior {
                    obs.extend(prior.phase_features(env.time()).map(|x| x as f32));
                }
            },
        },
        ObservationTerm::DriveLimits => ExpertTerm {
            width: |s| (s.kind == RobotKind::Wheeled).then_some(4),
            write: |env, obs| {
                if let Actuation::Drive { limits, .. } = &env.sim.model.actuation {
                    obs.extend(
                        [limits.linear, limits.angular, limits.linear_acceleration, limits.angular_acceleration]
                            .map(|x| x as f32),
                    );
                }
            },
        },
        ObservationTerm::PathAhead => ExpertTerm {
            width: |_| Some(2 * PATH_AHEAD_DISTANCES.len()),
            write: |env, obs| {
                let p = env.sim.base_position();
                let route = env.route.as_ref().expect("a path_ahead observation plans the episode's route");
                for point in route.points_along_descent((p.x, p.y), &PATH_AHEAD_DISTANCES) {
                    let (x, y) = env.in_robot_frame(point);
                    obs.extend([x as f32, y as f32]);
                }
            },
        },
    }
}

fn scan_points(scan: &HeightScan) -> usize {
    let (nx, ny) = scan.points();
    nx * ny
}

/// The width of one term of the expert's observation; `None` when the robot has no such part
/// (the gait phase without a gait prior).
pub fn expert_term_size(term: ObservationTerm, kind: RobotKind, scan: &HeightScan, gait_prior: bool) -> Option<usize> {
    (expert_term(term).width)(TermShape { kind, scan, gait_prior })
}

/// The expert's privileged observation: `terms` (`experts.observations`) in order, each the
/// width [`expert_term_size`] gives, those a robot lacks left out.
pub fn expert_layout(kind: RobotKind, terms: &[ObservationTerm], scan: &HeightScan, gait_prior: bool) -> Layout {
    let terms: Vec<(&'static str, usize)> =
        terms.iter().filter_map(|&t| expert_term_size(t, kind, scan, gait_prior).map(|n| (t.name(), n))).collect();
    Layout::from_terms(&terms)
}

/// One part of the student's unified observation (eq. 10).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnifiedTerm {
    /// l_g: the goal in the robot's heading frame (x, y) [m].
    Goal,
    /// o_prio^uni: the unified proprioception ([`NavEnv::unified_proprioception`]).
    Proprioception,
    /// The group's gait phase (sin, cos), with `unified.gait_clock` only.
    GaitClock,
    /// o_hist^uni: the last `history_steps` unified actions and proprioceptions, oldest first.
    History,
    /// o_ray: the laser scan derived from the robot's depth camera.
    Laser,
}

/// A unified term: its width and its writer, which fills a slice of exactly that width.
struct UnifiedDefinition {
    name: &'static str,
    width: fn(&UnifiedSpace) -> usize,
    write: fn(&NavEnv, &mut [f32]),
}

fn unified_term(term: UnifiedTerm) -> UnifiedDefinition {
    match term {
        UnifiedTerm::Goal => UnifiedDefinition {
            name: "goal",
            width: |_| 2,
            write: |env, out| {
                let (x, y) = env.goal_in_robot_frame();
                out.copy_from_slice(&[x as f32, y as f32]);
            },
        },
        UnifiedTerm::Proprioception => UnifiedDefinition {
            name: "proprioception",
            width: |_| unified_proprioception_size(),
            write: |env, out| env.write_unified_proprioception(out),
        },
        UnifiedTerm::GaitClock => UnifiedDefinition {
            name: "gait_clock",
            width: |_| 2,
            write: |env, out| {
                // The group's clock whether or not the prior drives this robot: a student in a
                // trial sets whole joint targets, and its teacher's targets followed this phase.
                let clock =
                    env.settings.experts.action_prior(env.group).map_or([0.0; 2], |p| p.phase_features(env.time()));
                out.copy_from_slice(&clock.map(|x| x as f32));
            },
        },
        UnifiedTerm::History => UnifiedDefinition {
            name: "history",
            width: |space| space.history_steps * (unified_action_layout().size() + unified_proprioception_size()),
            write: |env, out| {
                let mut at = 0;
                for entry in &env.history {
                    out[at..at + entry.len()].copy_from_slice(entry);
                    at += entry.len();
                }
                assert_eq!(at, out.len(), "the history holds history_steps entries");
            },
        },
        UnifiedTerm::Laser => UnifiedDefinition {
            name: "laser",
            width: |space| space.laser.rays,
            write: |env, out| out.copy_from_slice(&env.laser_scan()),
        },
    }
}

/// The unified observation's terms, in order.
pub fn unified_terms(space: &UnifiedSpace) -> Vec<UnifiedTerm> {
    let mut terms = vec![UnifiedTerm::Goal, UnifiedTerm::Proprioception];
    if space.gait_clock {
        terms.push(UnifiedTerm::GaitClock);
    }
    terms.extend([UnifiedTerm::History, UnifiedTerm::Laser]);
    terms
}

/// The student's unified observation, laid out as [`unified_terms`] lists it.
pub fn unified_layout(space: &UnifiedSpace) -> Layout {
    let terms: Vec<(&'static str, usize)> =
        unified_terms(space).into_iter().map(unified_term).map(|d| (d.name, (d.width)(space))).collect();
    Layout::from_terms(&terms)
}

impl NavEnv {
    /// One term of the expert's observation, appended: as many values as [`expert_term_size`]
    /// says.
    pub fn write_expert_term(&self, term: ObservationTerm, obs: &mut Vec<f32>) {
        (expert_term(term).write)(self, obs);
    }

    /// One term of the unified observation, written into `out`, which is as wide as
    /// [`unified_layout`] makes that term's slice (a writer panics on any other width).
    pub fn write_unified_term(&self, term: UnifiedTerm, out: &mut [f32]) {
        (unified_term(term).write)(self, out);
    }

    /// The student's unified observation (eq. 10), each term written into its slice of
    /// [`unified_layout`].
    pub fn unified_observation(&self) -> Vec<f32> {
        let space = &self.settings.unified;
        let layout = unified_layout(space);
        let mut obs = vec![0.0f32; layout.size()];
        for (term, slice) in unified_terms(space).into_iter().zip(&layout.slices) {
            self.write_unified_term(term, &mut obs[slice.start..slice.start + slice.len]);
        }
        obs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::common::Range;
    use crate::config::experiment::LaserScan;

    fn space() -> UnifiedSpace {
        UnifiedSpace {
            laser: LaserScan {
                rays: 128,
                fov: std::f64::consts::FRAC_PI_2,
                min_range: 0.2,
                max_range: 8.0,
                obstacle_min_height: 0.1,
                too_close: crate::config::experiment::TooClose::NoReturn,
            },
            history_steps: 5,
            gait_clock: false,
            actions_on_gait_prior: false,
        }
    }

    #[test]
    fn the_gait_clock_follows_the_proprioception() {
        let l = unified_layout(&UnifiedSpace { gait_clock: true, ..space() });
        assert_eq!(
            l.slices.iter().map(|s| (s.name, s.start, s.len)).collect::<Vec<_>>(),
            [
                ("goal", 0, 2),
                ("proprioception", 2, 30),
                ("gait_clock", 32, 2),
                ("history", 34, 220),
                ("laser", 254, 128)
            ]
        );
    }

    #[test]
    fn the_unified_observation_is_2_30_220_128() {
        let l = unified_layout(&space());
        assert_eq!(
            l.slices.iter().map(|s| (s.name, s.start, s.len)).collect::<Vec<_>>(),
            [("goal", 0, 2), ("proprioception", 2, 30), ("history", 32, 220), ("laser", 252, 128)]
        );
        assert_eq!(l.size(), 380);
    }

    #[test]
    fn expert_layouts_per_kind() {
        let scan =
            HeightScan { x: Range { min: -1.0, max: 3.0 }, y: Range { min: -2.0, max: 2.0 }, spacing: 0.2, every: 1 };
        let quad =
            expert_layout(RobotKind::Quadruped, &crate::config::experiment::default_observations(), &scan, false);
        assert_eq!(quad.slice("proprioception").unwrap().len, 30);
        assert_eq!(quad.slice("embodiment").unwrap().len, 10);
        assert_eq!(quad.slice("height_scan").unwrap().len, 21 * 21);
        assert_eq!(quad.size(), 12 + 30 + 2 + 1 + 10 + 441);
        let wheeled =
            expert_layout(RobotKind::Wheeled, &crate::config::experiment::default_observations(), &scan, false);
        assert_eq!(wheeled.size(), 2 + 2 + 2 + 1 + 4 + 441);
    }
}
