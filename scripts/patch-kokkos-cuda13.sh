#!/usr/bin/env bash
# Patch a copy of Kokkos 3.4.01 (from Debian's trilinos 13.2.0) so it builds with nvcc 13:
#  1. cudaMemPrefetchAsync takes a cudaMemLocation and flags from CUDA 13 on;
#  2. the CUDA half_t header (cuda_fp16 based) does not compile with nvcc >= 13: use the float fallback;
#  3. nvcc_wrapper's default architecture sm_35 is gone from nvcc 13: default to sm_80;
#  4. Kokkos_ARCH_HOPPER90 (sm_90, H100/H200), which 3.4 does not know: the same option and
#     -arch flag as its AMPERE80, one line each (a HOPPER90 build runs native sm_90 code);
#  5. Cuda::initialize aborts unless the kernel it launches ran code of the device's own major
#     compute capability, which rejects sm_80 code JIT-compiled from its PTX on sm_90: accept a
#     lower major (the driver's PTX JIT) with the warning Kokkos already prints for a lower minor.
set -euo pipefail
K=${1:?usage: patch-kokkos-cuda13.sh KOKKOS_SRC_DIR}
f=$K/core/src/Cuda/Kokkos_CudaSpace.cpp
grep -q 'LFDEM_PATCH_PREFETCH' "$f" || /usr/bin/python3 - "$f" <<'PY'
import sys
p=sys.argv[1]; s=open(p).read()
old="""    CUDA_SAFE_CALL(cudaMemPrefetchAsync(ptr, bytes, space.cuda_device(),
                                        space.cuda_stream()));"""
new="""#if CUDART_VERSION >= 13000  // LFDEM_PATCH_PREFETCH
    cudaMemLocation loc;
    loc.type = cudaMemLocationTypeDevice;
    loc.id   = space.cuda_device();
    CUDA_SAFE_CALL(cudaMemPrefetchAsync(ptr, bytes, loc, 0u, space.cuda_stream()));
#else
    CUDA_SAFE_CALL(cudaMemPrefetchAsync(ptr, bytes, space.cuda_device(),
                                        space.cuda_stream()));
#endif"""
assert old in s, "cudaMemPrefetchAsync call not found"
open(p,'w').write(s.replace(old,new))
PY
h=$K/core/src/Cuda/Kokkos_Cuda_Half.hpp
grep -q 'LFDEM_PATCH_HALF' "$h" || sed -i '0,/^#ifdef KOKKOS_ENABLE_CUDA$/s//#if defined(KOKKOS_ENABLE_CUDA) \&\& !(defined(__CUDACC_VER_MAJOR__) \&\& __CUDACC_VER_MAJOR__ >= 13)  \/\/ LFDEM_PATCH_HALF/' "$h"
grep -q 'LFDEM_PATCH_HALF' "$h" || { echo "patch-kokkos-cuda13.sh: half_t patch failed" >&2; exit 1; }
w=$K/bin/nvcc_wrapper
sed -i 's/^default_arch="sm_35"/default_arch="${NVCC_WRAPPER_DEFAULT_ARCH:-sm_80}"/' "$w"
grep -q 'NVCC_WRAPPER_DEFAULT_ARCH:-sm_80' "$w" || { echo "patch-kokkos-cuda13.sh: nvcc_wrapper patch failed" >&2; exit 1; }
a=$K/cmake/kokkos_arch.cmake
grep -q 'LFDEM_PATCH_HOPPER' "$a" || {
  sed -i 's/^KOKKOS_ARCH_OPTION(AMPERE86 .*$/&\nKOKKOS_ARCH_OPTION(HOPPER90        GPU  "NVIDIA Hopper generation CC 9.0")  # LFDEM_PATCH_HOPPER/' "$a"
  sed -i 's/^CHECK_CUDA_ARCH(AMPERE86  sm_86)$/&\nCHECK_CUDA_ARCH(HOPPER90  sm_90)/' "$a"
  sed -i 's/^#cmakedefine KOKKOS_ARCH_AMPERE86$/&\n#cmakedefine KOKKOS_ARCH_HOPPER90/' "$K/cmake/KokkosCore_config.h.in"
}
grep -q 'CHECK_CUDA_ARCH(HOPPER90  sm_90)' "$a" && grep -q 'LFDEM_PATCH_HOPPER' "$a" \
  || { echo "patch-kokkos-cuda13.sh: HOPPER90 patch failed" >&2; exit 1; }
c=$K/core/src/Cuda/Kokkos_Cuda_Instance.cpp
grep -q 'LFDEM_PATCH_PTXJIT' "$c" || sed -i 's/^    if (compiled_major != cudaProp.major || compiled_minor > cudaProp.minor) {$/    if (compiled_major > cudaProp.major ||  \/\/ LFDEM_PATCH_PTXJIT\n        (compiled_major == cudaProp.major \&\& compiled_minor > cudaProp.minor)) {/' "$c"
grep -q 'LFDEM_PATCH_PTXJIT' "$c" || { echo "patch-kokkos-cuda13.sh: PTX-JIT check patch failed" >&2; exit 1; }
echo "    patched $K for CUDA 13"
