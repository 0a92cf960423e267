#!/usr/bin/env bash
# Compile-and-link check of the whole project for CUDA (no GPU needed): configures against the
# CUDA stack of `scripts/setup.sh --cuda` with nvcc_wrapper and builds every target.
#   scripts/check-cuda.sh [BUILD_DIR]   (default: build-cuda)
# On a GPU machine, the built build-cuda/lfdem_tests can then be run.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DEPS=${LFDEM_DEPS:-$HOME/.cache/lfdem-kokkos}
B=${1:-$ROOT/build-cuda}
[ -f "$DEPS/cuda/.kk-done" ] || { echo "check-cuda.sh: no CUDA stack in $DEPS/cuda; run scripts/setup.sh --cuda" >&2; exit 1; }
export PATH=/usr/local/cuda/bin:$PATH
export NVCC_WRAPPER_DEFAULT_COMPILER=${NVCC_WRAPPER_DEFAULT_COMPILER:-g++}
W=$DEPS/src/kokkos-cuda-patched/bin/nvcc_wrapper
if [ ! -f "$B/CMakeCache.txt" ]; then
  cmake -S "$ROOT" -B "$B" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$W" \
        -DCMAKE_PREFIX_PATH="$DEPS/cuda" ${LFDEM_CMAKE_ARGS:-}
fi
cmake --build "$B" -j "${LFDEM_JOBS:-$(nproc)}" ${LFDEM_CUDA_TARGETS:+--target $LFDEM_CUDA_TARGETS}
echo "check-cuda.sh: built $(ls "$B"/lfdem "$B"/tests/lfdem_tests 2>/dev/null | tr '\n' ' ')"
