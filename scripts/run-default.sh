#!/usr/bin/env bash
# One command for a fresh Debian 12 machine: set up, build, and run the main job on the
# default scene (the seed's 2D monolayer, scenes/monolayer-2d.toml).
#   scripts/run-default.sh [extra `lfdem run` options, e.g. -o out.h5]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
B=${LFDEM_BUILD:-$ROOT/build}
bash "$ROOT/scripts/setup.sh"
bash "$ROOT/scripts/build.sh" "$B" lfdem   # the program only: no tests, no benchmarks
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-$(nproc)} OMP_PROC_BIND=${OMP_PROC_BIND:-false}
exec "$B/lfdem" run "$ROOT/scenes/monolayer-2d.toml" "$@"
