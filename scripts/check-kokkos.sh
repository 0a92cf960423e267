#!/usr/bin/env bash
# Build and test the project against another Kokkos / Kokkos Kernels release (host backends:
# OpenMP + Serial), from their source trees, in a scratch folder:
#   scripts/check-kokkos.sh KOKKOS_SRC KOKKOS_KERNELS_SRC [WORKDIR]   (default WORKDIR: a temp dir)
# e.g. checkouts of the tags 4.6.01 (kokkos/kokkos) and 4.6.02 (kokkos/kokkos-kernels). Builds
# and installs both into WORKDIR/inst, builds lfdem and lfdem_tests against them, runs the
# engine and I/O tests (LFDEM_TEST_BACKEND=openmp2, without the [heavy] sweeps) and the
# bitwise trajectory checksums (scripts/trajectory-checksums.sh, printed for comparison with a
# build against the project's default stack). Exit status: that of the tests.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
K=$(readlink -f "$1") KK=$(readlink -f "$2")
W=${3:-$(mktemp -d /tmp/lfdem_check_kokkos.XXXXXX)}
J=${LFDEM_JOBS:-$(nproc)}
mkdir -p "$W"
cd "$W"
echo "check-kokkos.sh: Kokkos from $K, Kokkos Kernels from $KK, in $W"
cmake -S "$K" -B kokkos-build -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$W/inst" \
      -DKokkos_ENABLE_OPENMP=ON -DKokkos_ENABLE_SERIAL=ON -DCMAKE_CXX_STANDARD=17 > kokkos.log 2>&1
cmake --build kokkos-build -j "$J" >> kokkos.log 2>&1 && cmake --install kokkos-build >> kokkos.log 2>&1
# Kokkos Kernels without explicit instantiations (the project instantiates what it uses)
cmake -S "$KK" -B kk-build -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$W/inst" \
      -DKokkos_ROOT="$W/inst" -DKokkosKernels_ENABLE_TPL_BLAS=OFF \
      -DKokkosKernels_INST_EXECSPACE_OPENMP=OFF -DKokkosKernels_INST_EXECSPACE_SERIAL=OFF > kk.log 2>&1
cmake --build kk-build -j "$J" >> kk.log 2>&1 && cmake --install kk-build >> kk.log 2>&1
cmake -S "$ROOT" -B lfdem-build -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$W/inst" \
      -DLFDEM_BUILD_PERF=OFF > lfdem.log 2>&1
cmake --build lfdem-build -j "$J" >> lfdem.log 2>&1
grep -m1 "lfdem: Kokkos" lfdem.log
echo "check-kokkos.sh: compiler warnings: $(grep -c 'warning:' lfdem.log || true)"
set +e
LFDEM_TEST_BACKEND=openmp2 OMP_NUM_THREADS=2 KOKKOS_NUM_THREADS=2 OMP_PROC_BIND=false \
  lfdem-build/tests/lfdem_tests "~[heavy]" > tests.log 2>&1
rc=$?
set -e
tail -3 tests.log
bash "$ROOT/scripts/trajectory-checksums.sh" "$W/lfdem-build/lfdem" "$W/checksums"
exit $rc
