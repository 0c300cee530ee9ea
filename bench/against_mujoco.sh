#!/usr/bin/env bash
# Issue 18's headline figure: quadruped control steps per CPU-second, xnav against MuJoCo on the
# same A1-like model, interleaved A B A B on this machine (docs/performance.md, "Against MuJoCo,
# side by side"). Needs the MuJoCo harness (`shared/bench/mujoco`, `pip install mujoco numpy`)
# and a release build (`cargo build --release`).
#
#   bench/against_mujoco.sh [HARNESS_DIR] [PAIRS] [-- extra `bench sim` arguments]
#
# A MuJoCo control step is 4 physics steps of 0.005 s (the harness's model); xnav's is whatever
# its settings make it (by default the pipeline's 4 × 0.005 s; `--set physics_dt=0.01 --set
# decimation=2` for 2 × 0.01 s). Prints each pair and the median of the per-pair ratios.
set -euo pipefail
harness=${1:-../shared/bench/mujoco}
pairs=${2:-5}
shift $(( $# < 2 ? $# : 2 ))
[ "${1:-}" = "--" ] && shift
bin=${XNAV_BENCH:-target/release/xnav-bench}
[ -x "$bin" ] || { echo "no $bin: run cargo build --release first (or set XNAV_BENCH)" >&2; exit 2; }
[ -f "$harness/step_only.py" ] || { echo "no MuJoCo harness at $harness (step_only.py)" >&2; exit 2; }
ratios=()
for i in $(seq 1 "$pairs"); do
  mujoco_us=$(cd "$harness" && python3 step_only.py plane 2 | sed -n 's/.*wall, \([0-9.]*\) us\/step cpu.*/\1/p')
  xnav=$("$bin" bench sim --robot robots/bench/a1_like.ron --envs 1 --scene plane --seconds 2 --json "$@" \
    | python3 -c 'import json,sys; print(json.load(sys.stdin)["rows"][0]["control_steps_per_cpu_s"])')
  line=$(python3 -c "m=1e6/(4*$mujoco_us); x=$xnav; print(f'{m:.0f} {x:.0f} {x/m:.3f}')")
  read -r mujoco_rate xnav_rate ratio <<<"$line"
  echo "pair $i: mujoco ${mujoco_us} us/physics step = ${mujoco_rate} control steps/CPU-s; xnav ${xnav_rate}; ratio ${ratio}"
  ratios+=("$ratio")
done
python3 -c "import statistics,sys; r=[float(x) for x in sys.argv[1:]]; print(f'median ratio {statistics.median(r):.3f} (min {min(r):.3f}, max {max(r):.3f}, {len(r)} pairs)')" "${ratios[@]}"
