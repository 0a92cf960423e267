#!/usr/bin/env bash
# One command for a fresh Debian 12 machine: set up dependencies, build, run all tests.
#   scripts/test.sh            (CI runs exactly this via .ci/run)
# Environment: LFDEM_DEPS (dependency cache, default ~/.cache/lfdem-kokkos), LFDEM_BUILD
# (build dir, default ./build), LFDEM_JOBS.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
B=${LFDEM_BUILD:-$ROOT/build}
t0=$(date +%s)
bash "$ROOT/scripts/setup.sh"
t1=$(date +%s)
echo "==> [test] build in $B"
bash "$ROOT/scripts/build.sh" "$B"
t2=$(date +%s)
echo "==> [test] times so far: setup $((t1-t0)) s, build $((t2-t1)) s"
# Each engine test runs once per backend configuration (serial, openmp1, openmp2, openmp4; the
# configuration sets its own OMP_NUM_THREADS), the rest once: tests/CMakeLists.txt. ctest ends
# with the time per label (configuration).
echo "==> [test] ctest (backend configurations: tests/CMakeLists.txt; OMP_NUM_THREADS=2 for the rest)"
cd "$B"
set +e
OMP_NUM_THREADS=2 OMP_PROC_BIND=false ctest --output-on-failure -LE long --timeout 900 -j1
rc=$?
set -e
# ctest's own summary stays the last thing printed (CI reads the closing lines).
exit $rc
