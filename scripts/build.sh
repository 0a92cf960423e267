#!/usr/bin/env bash
# Configure and build lfdem-kokkos against the cached dependency stack (scripts/setup.sh).
#   scripts/build.sh [BUILD_DIR [TARGET ...]]   (default: build, every target)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DEPS=${LFDEM_DEPS:-$HOME/.cache/lfdem-kokkos}
B=${1:-$ROOT/build}
if [ ! -f "$B/CMakeCache.txt" ]; then
  cmake -S "$ROOT" -B "$B" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$DEPS/host" ${LFDEM_CMAKE_ARGS:-}
fi
shift || true
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$B" -j "${LFDEM_JOBS:-$(nproc)}" "${targets[@]}"
