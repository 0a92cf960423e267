#!/usr/bin/env bash
# Patch a copy of Kokkos 3.4.01 (from Debian's trilinos 13.2.0) so it builds with nvcc 13:
#  1. cudaMemPrefetchAsync takes a cudaMemLocation and flags from CUDA 13 on;
#  2. the CUDA half_t header (cuda_fp16 based) does not compile with nvcc >= 13: use the float fallback;
#  3. nvcc_wrapper's default architecture sm_35 is gone from nvcc 13: default to sm_80.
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
echo "    patched $K for CUDA 13"
