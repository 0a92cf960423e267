#!/usr/bin/env bash
# Build the CUDA binaries for the GPU machine (H100/H200, sm_90) from a clean clone, one command:
#   scripts/build-gpu.sh [DIR]            (default: build-gpu, ignored by git)
# 1. scripts/setup.sh --cuda-only: apt packages + Kokkos/Kokkos Kernels 3.4.01 for CUDA, patched for
#    nvcc 13 and Kokkos_ARCH_HOPPER90 (LFDEM_SKIP_SETUP=1 skips this step; LFDEM_CUDA_ARCH picks
#    another Kokkos arch, e.g. AMPERE80);
# 2. configures DIR/cmake with nvcc_wrapper (Release; HDF5 linked statically, --as-needed) and
#    builds lfdem, lfdem_tests, bench_scaling, bench_trajectory and the Kokkos Tools library
#    kp_copy_counter. libstdc++ stays shared: Debian's libtomlplusplus.so needs it, and one copy
#    per process is safer than a static one beside it (exceptions cross toml++); the CUDA runtime
#    stays shared too (Kokkos 3.4's exported target names libcudart.so): both are carried;
# 3. stages in DIR/stage/ and packs into DIR/carry/carry.tar.gz (what travels to the GPU machine,
#    gzip-ed to stay under the 64 MiB a device call carries; scripts/gpu-check.sh unpacks it):
#      bin/     the stripped executables and libkp_copy_counter.so
#      lib/     the shared libraries they need beyond glibc and the NVIDIA driver (libcudart,
#               libstdc++, libgcc_s, libgomp, libtomlplusplus, libsz, libaec, libz), found through
#               LD_LIBRARY_PATH set by gpu-check.sh
#      shared/  shared/cases and shared/reference (test data beside the checkout, which does not travel)
#      BUILD-INFO.txt  sizes, ldd, the GPU code embedded (scripts/fatbin_list.py), the commit
#    and checks that carry/ is under the 64 MiB a device call carries.
# Builds with LFDEM_JOBS jobs (default: nproc) at the niceness of the caller.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DEPS=${LFDEM_DEPS:-$HOME/.cache/lfdem-kokkos}
B=${1:-$ROOT/build-gpu}
case "$B" in /*) ;; *) B=$PWD/$B ;; esac
JOBS=${LFDEM_JOBS:-$(nproc)}
SHARED=${LFDEM_SHARED_DIR:-$ROOT/../shared}
export LFDEM_CUDA_ARCH=${LFDEM_CUDA_ARCH:-HOPPER90}
STEP=start
trap 'rc=$?; [ $rc -eq 0 ] || echo "build-gpu.sh: FAILED at step: $STEP (exit $rc)" >&2' EXIT

if [ "${LFDEM_SKIP_SETUP:-0}" != 1 ]; then
  STEP="scripts/setup.sh --cuda-only"
  LFDEM_JOBS=$JOBS "$ROOT/scripts/setup.sh" --cuda-only
fi
STEP="find the CUDA stack"
[ -f "$DEPS/cuda/.kk-done" ] || { echo "build-gpu.sh: no CUDA stack in $DEPS/cuda (scripts/setup.sh --cuda-only)" >&2; exit 1; }
grep -q "Kokkos_ARCH_${LFDEM_CUDA_ARCH}=ON" "$DEPS/cuda/.kokkos-done" 2>/dev/null \
  || { echo "build-gpu.sh: $DEPS/cuda was built for another arch than $LFDEM_CUDA_ARCH ($(grep -o 'Kokkos_ARCH_[A-Z0-9]*' "$DEPS/cuda/.kokkos-done" || echo '?')); rerun without LFDEM_SKIP_SETUP" >&2; exit 1; }
export PATH=/usr/local/cuda/bin:$PATH
export NVCC_WRAPPER_DEFAULT_COMPILER=${NVCC_WRAPPER_DEFAULT_COMPILER:-g++}
W=$DEPS/src/kokkos-cuda-patched/bin/nvcc_wrapper

STEP="configure $B/cmake"
if [ ! -f "$B/cmake/CMakeCache.txt" ]; then
  # --as-needed drops HDF5's libcurl/libcrypto (only its ROS3 driver, which we do not link in, uses them)
  cmake -S "$ROOT" -B "$B/cmake" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$W" \
        -DCMAKE_PREFIX_PATH="$DEPS/cuda" -DLFDEM_BUILD_PERF=ON -DLFDEM_SHARED_DIR="$SHARED" \
        -DHDF5_USE_STATIC_LIBRARIES=ON \
        "-DCMAKE_EXE_LINKER_FLAGS=-Wl,--as-needed" \
        ${LFDEM_CMAKE_ARGS:-}
fi
STEP="build"
cmake --build "$B/cmake" -j "$JOBS" --target lfdem lfdem_tests bench_scaling bench_trajectory kp_copy_counter

STEP="fill $B/carry"
C=$B/stage
rm -rf "$C"; mkdir -p "$C/bin" "$C/lib" "$C/shared"
cp "$B/cmake/lfdem" "$B/cmake/tests/lfdem_tests" "$B/cmake/perf/bench_scaling" "$B/cmake/perf/bench_trajectory" \
   "$B/cmake/perf/libkp_copy_counter.so" "$C/bin/"
strip --strip-unneeded "$C/bin/"*
# shared libraries beyond glibc and the driver (libcuda, loaded by the CUDA runtime at run time)
for f in "$C/bin/"*; do ldd "$f"; done | awk '$2 == "=>" && $3 ~ /^\// {print $1, $3}' | sort -u |
while read -r soname path; do
  case "$soname" in
    libc.so.*|libm.so.*|libdl.so.*|libpthread.so.*|librt.so.*|ld-linux*|libresolv.so.*|libcuda.so.*|libnvidia*) ;;
    *) cp -L "$path" "$C/lib/$soname" ;;
  esac
done
for d in cases reference; do
  [ -d "$SHARED/$d" ] && cp -r "$SHARED/$d" "$C/shared/" || echo "build-gpu.sh: warning: $SHARED/$d missing (tests that read it will fail there)" >&2
done

STEP="report"
{
  echo "# build-gpu.sh $(date -u +%Y-%m-%dT%H:%MZ), commit $(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo '?')$(git -C "$ROOT" diff --quiet 2>/dev/null || echo ' (+ uncommitted changes)')"
  echo "# Kokkos arch: $LFDEM_CUDA_ARCH; nvcc: $(nvcc --version | tail -2 | head -1)"
  echo "## sizes"
  (cd "$C" && du -b bin/* lib/* 2>/dev/null | sort -k2)
  echo "total carry/: $(du -sb "$C" | cut -f1) bytes"
  echo "## ldd (lib/ = carried; the rest must be on the GPU machine)"
  for f in "$C/bin/lfdem" "$C/bin/lfdem_tests" "$C/bin/bench_scaling"; do echo "$(basename "$f"):"; LD_LIBRARY_PATH=$C/lib ldd "$f"; done
  echo "## highest glibc symbol version needed"
  for f in "$C/bin/"* "$C/lib/"*; do objdump -T "$f" 2>/dev/null | grep -o 'GLIBC_[0-9.]*' ; done | sort -t. -k2,2n -k3,3n -u | tail -1
  echo "## GPU code (scripts/fatbin_list.py)"
  for f in lfdem lfdem_tests bench_scaling bench_trajectory; do echo "$f:"; python3 "$ROOT/scripts/fatbin_list.py" "$C/bin/$f" || true; done
} > "$C/BUILD-INFO.txt" 2>&1
STEP="pack $B/carry/carry.tar.gz"
K=$B/carry
rm -rf "$K"; mkdir -p "$K"
tar czf "$K/carry.tar.gz" -C "$C" .
cp "$C/BUILD-INFO.txt" "$K/BUILD-INFO.txt"
echo "packed: $(du -b "$K/carry.tar.gz" | cut -f1) bytes (gzip of the staged $(du -sb "$C" | cut -f1))" >> "$K/BUILD-INFO.txt"
cat "$K/BUILD-INFO.txt"
total=$(du -sb "$K" | cut -f1)
if [ "$total" -gt $((60 * 1024 * 1024)) ]; then
  echo "build-gpu.sh: $K is $total bytes; with the working tree over the 64 MiB a device call carries" >&2; exit 1
fi
arch_num=$(case "$LFDEM_CUDA_ARCH" in HOPPER90) echo 90;; AMPERE80) echo 80;; AMPERE86) echo 86;; *) echo "";; esac)
if [ -n "$arch_num" ]; then
  python3 "$ROOT/scripts/fatbin_list.py" "$C/bin/lfdem_tests" --require-elf "$arch_num" >/dev/null \
    || { echo "build-gpu.sh: lfdem_tests holds no sm_$arch_num code" >&2; exit 1; }
fi
echo "build-gpu.sh: done; carry $(realpath --relative-to="$ROOT" "$K" 2>/dev/null || echo "$K") ($total bytes)"
