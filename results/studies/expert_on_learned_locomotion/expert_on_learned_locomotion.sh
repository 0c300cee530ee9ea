#!/bin/bash
# The small quadrupeds' expert on learned locomotion (issue 45; docs/studies/2026-12-24-experts-on-learned-locomotion.md),
# cpu profile, in a results folder of its own that walks on the committed small_quad locomotion policy.
# Usage: bash results/studies/expert_on_learned_locomotion/expert_on_learned_locomotion.sh run results/studies/expert_on_learned_locomotion/dev_quadrupeds.ron [flags]
set -e
cd "$(dirname "$0")/../../.."
B=${B:-target/release/xnav-bench}
R=${R:-/tmp/xnav-expert-on-learned-locomotion}
mkdir -p "$R/locomotion/cpu/small_quad"
[ -d "$R/locomotion/cpu/small_quad/policy" ] || cp -r results/locomotion/cpu/small_quad/policy "$R/locomotion/cpu/small_quad/"
G='experts.groups=[(group: "SmallQuad", template: "template_small_quadruped", eval_levels: [0, 1, 2, 3, 4, 5], observations: ["LastAction", "Proprioception", "Goal", "TimeLeft", "Embodiment", "HeightScanAboveGround", "PathAhead"], episode_length: 12.0, path_tracker: {"RegulatedPurePursuit": {}}, trial_pairs: (share: 0.5, geodesic: (min: 2.0, max: 3.7), placement: "Interior", blocked_share: 0.5), learned_locomotion: (speed: 1.0, yaw_rate: 1.0, linear_acceleration: 1.0, angular_acceleration: 2.0))]'
exec "$B" "$@" --profile cpu --results "$R" --set "$G" --set experts.ppo.groups.SmallQuad.residual_to_controller=false --set unified.gait_clock=false --set unified.actions_on_gait_prior=false
