#!/usr/bin/env bash
# OMPL's RRTConnect against the project's RRT-Connect on the MotionBenchMaker problems,
# in one process (see main.cpp). Needs libompl-dev (OMPL 1.5, Debian 12) and g++.
#   bash crates/testbed/bench/ompl_mbm/run.sh [--repeats N] [--timeout S] [--seed S]
#        [--limit N] [--csv OUT] [PROBLEMS.json...]
# Without problem files it runs the three scenes of ../shared/bench/mbm.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../../../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
# Release build of the staticlib (the shared target folder: the dependencies built for
# `cargo xtask` are reused).
CARGO_TARGET_DIR="$target" cargo build --release --quiet --manifest-path "$here/Cargo.toml"
bin="$target/ompl_mbm/ompl_mbm"
mkdir -p "$(dirname "$bin")"
if [[ ! -x "$bin" || "$here/main.cpp" -nt "$bin" || "$here/ompl_mbm.h" -nt "$bin" \
      || "$target/release/libompl_mbm.a" -nt "$bin" ]]; then
  g++ -O3 -std=c++17 -I/usr/include/ompl-1.5 -I/usr/include/eigen3 -I"$here" \
      "$here/main.cpp" "$target/release/libompl_mbm.a" \
      -lompl -lpthread -ldl -lm -lgcc_s -lrt -lutil -o "$bin"
fi
files=()
opts=()
while (($#)); do
  case "$1" in
    --*) opts+=("$1" "${2:?$1 needs a value}"); shift 2 ;;
    *) files+=("$1"); shift ;;
  esac
done
if ((${#files[@]} == 0)); then
  mbm="$root/../shared/bench/mbm"
  files=("$mbm/panda_table_pick.json" "$mbm/panda_table_under_pick.json" "$mbm/panda_box.json")
fi
echo "machine: $(nproc) cores, $(uptime)"
exec "$bin" "${opts[@]}" "${files[@]}"
