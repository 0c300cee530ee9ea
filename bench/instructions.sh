#!/usr/bin/env bash
# Instructions per simulated second of standing (docs/performance.md, "The patched rapier"):
# callgrind counts `robot stand robots/bench/a1_like.ron` for 6 s and for 2 s of simulated time;
# the difference over 4 is the cost of one simulated second without start-up. Deterministic, so
# it compares builds and settings on a loaded machine. Needs valgrind and a release build.
#
#   bench/instructions.sh [-- extra `robot stand` arguments, e.g. --set joint_pd=ImplicitSpring]
set -euo pipefail
[ "${1:-}" = "--" ] && shift
bin=${XNAV_BENCH:-target/release/xnav-bench}
[ -x "$bin" ] || { echo "no $bin: run cargo build --release first (or set XNAV_BENCH)" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "valgrind is not installed" >&2; exit 2; }
count() {
  local seconds=$1; shift
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" robot stand robots/bench/a1_like.ron --seconds "$seconds" "$@" 2>&1 \
    | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
short=$(count 2 "$@")
long=$(count 6 "$@")
echo "$(( (long - short) / 4 )) instructions per simulated second"
