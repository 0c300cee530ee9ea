#!/usr/bin/env bash
# A newcomer's first hour, timed: a fresh clone of REPO (default: this repository) with an empty
# target directory, then the README's two commands one after the other. Prints each command's
# wall time and keeps the logs. Run it on an otherwise idle machine.
#
#   bench/newcomer.sh [REPO] [WORKDIR]
#
# With TIMINGS=1 the first command also writes cargo's build timings (which crate took how long,
# and when) to WORKDIR/xnav/target/cargo-timings/.
set -u
repo="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
work="${2:-$(mktemp -d)}"
git clone -q "$repo" "$work/xnav"
cd "$work/xnav"
unset CARGO_TARGET_DIR
t0=$(date +%s)
cargo run ${TIMINGS:+--timings} -p xnav-bench -- run experiments/table3.ron --profile smoke >"$work/run.log" 2>&1
echo "first command (cargo run): exit $?, $(( $(date +%s) - t0 )) s; $(grep -m1 'Finished' "$work/run.log" | sed 's/^ *//')"
t1=$(date +%s)
cargo test --workspace >"$work/test.log" 2>&1
echo "second command (cargo test): exit $?, $(( $(date +%s) - t1 )) s; $(grep -m1 'Finished' "$work/test.log" | sed 's/^ *//')"
echo "logs: $work/run.log, $work/test.log"
