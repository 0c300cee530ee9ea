//! A Stage-1 expert: `clip((obs − mean) / std, ±clip)` and an MLP with ELU between its layers;
//! `actions` are the Gaussian's mean (the action a trial applies).

use serde_json::json;

use xnav_core::config::experiment::{Settings, WheeledActions};
use xnav_core::config::robot::RobotKind;
use xnav_core::task::env::terms::expert_layout;

use super::layers::linear;
use super::onnx::{Attribute, Dim, Graph, Tensor};
use super::{EXPORT_FORMAT, Exported, slices_json};
use crate::ppo::checkpoint::ExpertPolicy;

/// The normaliser as it acts (in f64, as xnav computes it): per-dimension mean and scale
/// (1 / std) and the clip, or `None` where it is off (disabled, or fewer than two observations).
fn normaliser(policy: &ExpertPolicy) -> Option<(Vec<f64>, Vec<f64>, f64)> {
    let n = &policy.normalizer;
    (n.enabled && n.count >= 2.0).then(|| (n.mean.clone(), (0..n.size()).map(|k| 1.0 / n.std(k)).collect(), n.clip))
}

fn narrow(v: &[f64]) -> Vec<f32> {
    v.iter().map(|x| *x as f32).collect()
}

/// The expert `policy` of an experiment with `settings`, with `samples` (raw observations) and
/// its outputs for them.
pub fn export_expert(policy: &ExpertPolicy, settings: &Settings, samples: &[Vec<f32>]) -> Exported {
    let meta = &policy.meta;
    let (d, a) = (meta.observation_size, meta.action_size);
    let mut tensors: Vec<(String, Tensor)> = Vec::new();
    let mut g = Graph::default();
    let obs = g.input("obs", &[Dim::Named("batch"), Dim::Fixed(d)]);
    let mut x = obs.clone();
    let normalizer = normaliser(policy);
    if let Some((mean, scale, clip)) = &normalizer {
        let m = g.constant("obs_mean", &[d], &narrow(mean));
        let s = g.constant("obs_scale", &[d], &narrow(scale));
        let clip = *clip as f32;
        let (lo, hi) = (g.constant("obs_clip_low", &[], &[-clip]), g.constant("obs_clip_high", &[], &[clip]));
        let centred = g.op("Sub", &[&x, &m], &[]);
        let scaled = g.op("Mul", &[&centred, &s], &[]);
        x = g.op("Clip", &[&scaled, &lo, &hi], &[]);
        tensors.push(("obs_mean".into(), Tensor { shape: vec![d], data: narrow(mean) }));
        tensors.push(("obs_scale".into(), Tensor { shape: vec![d], data: narrow(scale) }));
    }
    let layers = policy.actor().layers();
    for (i, layer) in layers.iter().enumerate() {
        // PyTorch's `nn.Sequential(Linear, ELU, Linear, ELU, …, Linear)` numbering (rsl_rl's).
        let name = format!("actor.{}", 2 * i);
        tensors.extend(super::layers::linear_tensors(&name, layer));
        x = linear(&mut g, &x, &name, layer);
        if i + 1 < layers.len() {
            x = g.op("Elu", &[&x], &[Attribute::Float("alpha", 1.0)]);
        }
    }
    g.output(&x, "actions", &[Dim::Named("batch"), Dim::Fixed(a)]);
    let group = meta.group;
    let kind = group.kind();
    let prior = settings.experts.action_prior(group);
    let layout =
        expert_layout(kind, settings.experts.observations_of(group), &settings.experts.height_scan, prior.is_some());
    let command = match kind {
        RobotKind::Wheeled => match settings.experts.wheeled_actions_of(group) {
            WheeledActions::Velocity => json!({
                "names": ["linear_velocity_m_per_s", "angular_velocity_rad_per_s"],
                "to_command": "the base's velocity targets, each clamped to the robot's limit: \
                               [clamp(a0, ±limits.linear), clamp(a1, ±limits.angular)]",
            }),
            WheeledActions::ShareOfLimits => json!({
                "names": ["linear_share_of_limit", "angular_share_of_limit"],
                "to_command": "velocity targets [clamp(a0, ±1) · limits.linear, clamp(a1, ±1) · limits.angular]",
            }),
        },
        RobotKind::Quadruped if meta.on_learned_locomotion => {
            let commands = settings.experts.learned_locomotion(group);
            let slowest = settings.locomotion.as_ref().map(|l| l.commands.min_planar_speed);
            json!({
                "names": ["forward_speed_m_per_s", "yaw_rate_rad_per_s"],
                "to_command": "a velocity command to the group's locomotion policy \
                               (results/locomotion/<profile>/<group>/policy), which sets the 12 joint targets: \
                               forward = clamp(a0, 0, speed), then 0 below min_planar_speed / 2 and at least \
                               min_planar_speed above it; yaw = clamp(a1, ±yaw_rate); no lateral command",
                "learned_locomotion": commands,
                "min_planar_speed": slowest,
            })
        }
        RobotKind::Quadruped => json!({
            "names": (0..a).map(|j| format!("joint_{j}")).collect::<Vec<_>>(),
            "to_command": "joint position targets q* = q_standing + action_scale · clamp(a, ±action_clip), in the \
                           robot file's joint order, held by its PD gains; with an action_prior the prior's \
                           offsets are added, and with residual_to_controller a is added to the scripted \
                           controller's action first",
            "action_clip": settings.experts.ppo.action_clip,
            "action_prior": prior,
            "residual_to_controller": meta.residual_to_controller,
        }),
    };
    let config = json!({
        "format": EXPORT_FORMAT,
        "method": "expert",
        "group": group.snake_name(),
        "kind": format!("{kind:?}"),
        "network": {
            "type": "mlp",
            "activation": "elu",
            "observation_size": d,
            "action_size": a,
            "hidden": meta.actor_hidden,
        },
        "inputs": { "obs": { "shape": ["batch", d], "meaning": "the raw privileged observation, laid out as \
            observation.slices" } },
        "outputs": { "actions": { "shape": ["batch", a], "meaning": "the Gaussian policy's mean, the action a trial \
            applies" } },
        "observation": {
            "terms": settings.experts.observations_of(group),
            "slices": slices_json(&layout),
            "height_scan": settings.experts.height_scan,
        },
        "normalizer": normalizer.as_ref().map(|(mean, scale, clip)| json!({
            "inside_onnx": true,
            "formula": "clip((obs - mean) * scale, -clip, clip), in float64, then float32; scale = 1 / max(std, 0.01)",
            "mean": mean,
            "scale": scale,
            "clip": clip,
        })),
        "action": command,
        "window": 1,
        "chunk_length": 1,
        "inference": "one action per control step",
        "control_period_s": settings.simulation.control_dt(),
        "pytorch": { "module": "ExpertMlp", "file": "python/xnav_policy.py" },
    });
    let flat: Vec<f32> = samples.iter().flatten().copied().collect();
    let actions = policy.act_f32(&flat);
    let sample = json!({ "inputs": { "obs": samples }, "actions": actions });
    Exported {
        tensors,
        onnx: g.to_model(&format!("xnav_expert_{}", group.snake_name()), "xnav Stage-1 expert"),
        config,
        sample,
    }
}
