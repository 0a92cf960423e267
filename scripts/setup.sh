#!/usr/bin/env bash
# lfdem-kokkos: set up a Debian 12 machine (run as root).
#   scripts/setup.sh           system packages + Kokkos/Kokkos Kernels 3.4.01 (Serial+OpenMP)
#   scripts/setup.sh --cuda    additionally the same stack for CUDA (nvcc at /usr/local/cuda), for
#                              the H100/H200 (sm_90, Kokkos_ARCH_HOPPER90; LFDEM_CUDA_ARCH=AMPERE80 etc.)
#   scripts/setup.sh --cuda-only   system packages + the CUDA stack alone (scripts/build-gpu.sh)
#   scripts/setup.sh --deps-only / --no-apt   skip apt (for machines already provisioned)
# Idempotent: each step checks its own stamp or result and is skipped when done.
# The install cache lives outside any build tree: $LFDEM_DEPS (default ~/.cache/lfdem-kokkos).
set -euo pipefail

TRILINOS_VER=13.2.0
TRILINOS_SHA256=0ddb47784ba7b8a6b9a07a4822b33be508feb4ccd54301b2a5d10c9e54524b90
DEPS=${LFDEM_DEPS:-$HOME/.cache/lfdem-kokkos}
JOBS=${LFDEM_JOBS:-$(nproc)}
WANT_CUDA=0; WANT_HOST=1; DO_APT=1
for a in "$@"; do
  case "$a" in
    --cuda) WANT_CUDA=1 ;;
    --cuda-only) WANT_CUDA=1; WANT_HOST=0 ;;
    --no-apt) DO_APT=0 ;;
    -h|--help) sed -n 2,10p "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$a'" >&2; exit 2 ;;
  esac
done
HERE=$(cd "$(dirname "$0")" && pwd)

STEP="start"
step() { STEP="$*"; echo "==> [setup] $*"; }
trap 'rc=$?; if [ $rc -ne 0 ]; then echo "setup.sh: FAILED at step: $STEP (exit $rc)" >&2; fi' EXIT

SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo

# ---------------------------------------------------------------------------
enable_sources() {
  # Derive deb-src and bookworm-backports entries from the archive entries that are
  # already configured (deb822 *.sources or one-line sources.list); write no host name.
  local out=/etc/apt/sources.list.d/lfdem-extra.sources
  if [ -f "$out" ]; then echo "    $out exists"; return; fi
  local tmp; tmp=$(mktemp)
  # deb822 stanzas whose Suites contain plain 'bookworm'
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    awk -v RS= '/Suites:[^\n]*(^|[ \t])bookworm([ \t]|\n|$)/ && /Types:[^\n]*deb/ {
        uris=""; sb=""; comp="";
        n=split($0, L, "\n");
        for (k=1;k<=n;k++) {
          if (L[k] ~ /^URIs:/) uris=L[k];
          if (L[k] ~ /^Signed-By:/) sb=L[k];
          if (L[k] ~ /^Components:/) comp=L[k];
        }
        print "Types: deb-src"; print uris; print "Suites: bookworm bookworm-updates"; print comp; if (sb!="") print sb; print "";
        print "Types: deb deb-src"; print uris; print "Suites: bookworm-backports"; print comp; if (sb!="") print sb; print "";
      }' "$f" >> "$tmp"
  done
  # one-line format
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [ -f "$f" ] || continue
    awk '$1=="deb" && $0 ~ / bookworm( |$)/ {
        line=$0; sub(/^deb /, "", line);
        uri=""; opts=""; rest=line;
        if (rest ~ /^\[/) { opts=substr(rest,1,index(rest,"]")); rest=substr(rest,index(rest,"]")+2); }
        split(rest, P, " "); uri=P[1]; comps="";
        for (k=3;k<=length(P);k++) comps=comps" "P[k];
        print "Types: deb-src"; print "URIs: " uri; print "Suites: bookworm bookworm-updates"; print "Components:" comps; print "";
        print "Types: deb deb-src"; print "URIs: " uri; print "Suites: bookworm-backports"; print "Components:" comps; print "";
      }' "$f" >> "$tmp"
  done
  if ! grep -q . "$tmp"; then
    echo "setup.sh: no Debian bookworm archive entry found in /etc/apt to derive deb-src/backports from" >&2
    rm -f "$tmp"; exit 1
  fi
  $SUDO install -m 0644 "$tmp" "$out"; rm -f "$tmp"
  echo "    wrote $out"
}

if [ $DO_APT -eq 1 ]; then
  PKGS="build-essential cmake ninja-build pkg-config libhdf5-dev hdf5-tools libtomlplusplus-dev
        python3 python3-matplotlib python3-numpy python3-h5py xz-utils dpkg-dev slurm-wlm munge
        python3-mdanalysis paraview python3-paraview xvfb xauth ffmpeg python3-pil"
  need=0
  for p in $PKGS libcatch2-dev; do dpkg -s "$p" >/dev/null 2>&1 || need=1; done
  if [ $need -eq 1 ]; then
    step "enable deb-src and bookworm-backports"
    enable_sources
    step "apt-get update"
    $SUDO apt-get update -qq
    step "install build, HDF5, TOML and plotting packages"
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $PKGS >/dev/null
    step "install Catch2 v3 from bookworm-backports"
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends -t bookworm-backports libcatch2-dev >/dev/null
  else
    step "system packages already installed"
  fi
  ver=$(dpkg-query -W -f='${Version}' libcatch2-dev 2>/dev/null || true)
  case "$ver" in 3.*) ;; *) echo "setup.sh: libcatch2-dev is '$ver', need 3.x from bookworm-backports" >&2; STEP="check Catch2 v3"; exit 1;; esac
fi

# ---------------------------------------------------------------------------
SRC=$DEPS/src
mkdir -p "$SRC"
KSRC=$SRC/trilinos-$TRILINOS_VER/packages
if [ ! -f "$SRC/.extracted-$TRILINOS_VER" ]; then
  step "fetch Debian trilinos $TRILINOS_VER source package"
  ( cd "$SRC"
    ls trilinos_${TRILINOS_VER}*.orig.tar.* >/dev/null 2>&1 || {
      grep -rqs 'deb-src' /etc/apt/sources.list.d/ /etc/apt/sources.list || enable_sources
      apt-get source --download-only -qq "trilinos=${TRILINOS_VER}"* >/dev/null 2>&1 || apt-get source --download-only -qq trilinos; } )
  TB=$(ls "$SRC"/trilinos_${TRILINOS_VER}*.orig.tar.* | head -1)
  step "verify sha256 of $(basename "$TB")"
  echo "$TRILINOS_SHA256  $TB" | sha256sum -c --quiet - || { echo "setup.sh: sha256 mismatch for $TB" >&2; exit 1; }
  step "extract packages/kokkos and packages/kokkos-kernels"
  rm -rf "$SRC/trilinos-$TRILINOS_VER"; mkdir -p "$SRC/trilinos-$TRILINOS_VER"
  tar xf "$TB" -C "$SRC/trilinos-$TRILINOS_VER" --strip-components=1 --wildcards \
      '*/packages/kokkos/*' '*/packages/kokkos-kernels/*'
  [ -f "$KSRC/kokkos/CMakeLists.txt" ] && [ -f "$KSRC/kokkos-kernels/CMakeLists.txt" ] \
      || { echo "setup.sh: kokkos sources missing after extraction" >&2; exit 1; }
  touch "$SRC/.extracted-$TRILINOS_VER"
else
  step "trilinos $TRILINOS_VER sources already extracted"
fi

build_stack() { # $1 = prefix, $2 = tag (host|cuda)
  local prefix=$1 tag=$2
  local bdir=$DEPS/build-$tag
  local kopts=(-DKokkos_ENABLE_SERIAL=ON -DKokkos_ENABLE_OPENMP=ON -DCMAKE_CXX_STANDARD=17
               -DCMAKE_BUILD_TYPE=Release -DKokkos_ENABLE_TESTS=OFF -DKokkos_ENABLE_EXAMPLES=OFF
               -DCMAKE_POSITION_INDEPENDENT_CODE=ON)
  # Serial is not pre-instantiated in Kokkos Kernels (halves its build): Serial calls, used
  # by the backend-comparison tests, instantiate the header templates in our own code.
  local kkopts=(-DKokkosKernels_INST_DOUBLE=ON -DKokkosKernels_INST_FLOAT=OFF
                -DKokkosKernels_INST_COMPLEX_DOUBLE=OFF -DKokkosKernels_INST_COMPLEX_FLOAT=OFF
                -DKokkosKernels_INST_ORDINAL_INT=ON -DKokkosKernels_INST_ORDINAL_INT64_T=OFF
                -DKokkosKernels_INST_OFFSET_INT=ON -DKokkosKernels_INST_OFFSET_SIZE_T=OFF
                -DKokkosKernels_INST_LAYOUTLEFT=ON -DKokkosKernels_INST_LAYOUTRIGHT=OFF
                -DKokkosKernels_INST_EXECSPACE_SERIAL=OFF
                -DKokkosKernels_ENABLE_TESTS=OFF -DKokkosKernels_ENABLE_EXAMPLES=OFF
                -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_STANDARD=17)
  local cxx=g++
  if [ "$tag" = cuda ]; then
    local ksrc=$DEPS/src/kokkos-cuda-patched
    if [ ! -f "$ksrc/.patched" ]; then
      step "[$tag] copy Kokkos 3.4.01 to patch it for CUDA 13"
      rm -rf "$ksrc"; cp -a "$KSRC/kokkos" "$ksrc"
      touch "$ksrc/.patched"
    fi
    step "[$tag] patch Kokkos 3.4.01 for CUDA 13 (idempotent)"
    bash "$HERE/patch-kokkos-cuda13.sh" "$ksrc"
    cxx=$ksrc/bin/nvcc_wrapper
    kopts+=(-DKokkos_ENABLE_CUDA=ON -DKokkos_ENABLE_CUDA_LAMBDA=ON -DKokkos_ARCH_${LFDEM_CUDA_ARCH:-HOPPER90}=ON
            -DCMAKE_CXX_COMPILER=$cxx)
    # No explicit instantiations for CUDA: with nvcc each of the ~120 ETI files (OpenMP and Cuda
    # spaces) takes a minute or more, while the few kernels we call (Blas1, spmv) instantiate
    # from the headers in our own translation units, as Serial does on the host.
    kkopts+=(-DKokkosKernels_ENABLE_TPL_CUSPARSE=OFF -DKokkosKernels_ENABLE_TPL_CUBLAS=OFF -DCMAKE_CXX_COMPILER=$cxx
             -DKokkosKernels_ADD_DEFAULT_ETI=OFF -DKokkosKernels_INST_DOUBLE=OFF)
    export PATH=/usr/local/cuda/bin:$PATH
  else
    ksrc=$KSRC/kokkos
  fi
  # Stamps hold the configuration they were built with: a changed option rebuilds.
  # (An empty stamp is from an earlier setup.sh that did not record options: kept as is.)
  local kstamp="${kopts[*]}" kkstamp="${kkopts[*]}"
  # a changed patch script rebuilds the patched Kokkos too
  [ "$tag" = cuda ] && kstamp+=" patches=$(sha256sum "$HERE/patch-kokkos-cuda13.sh" | cut -c1-16)"
  stale() { [ ! -f "$1" ] || { [ -s "$1" ] && [ "$(cat "$1")" != "$2" ]; }; }
  if stale "$prefix/.kokkos-done" "$kstamp"; then
    rm -f "$prefix/.kk-done"
    step "[$tag] build and install Kokkos 3.4.01 -> $prefix"
    rm -rf "$bdir/kokkos"
    cmake -S "$ksrc" -B "$bdir/kokkos" -DCMAKE_INSTALL_PREFIX="$prefix" "${kopts[@]}" >"$bdir-kokkos.log" 2>&1 \
      || { tail -30 "$bdir-kokkos.log"; exit 1; }
    cmake --build "$bdir/kokkos" -j "$JOBS" >>"$bdir-kokkos.log" 2>&1 || { tail -30 "$bdir-kokkos.log"; exit 1; }
    cmake --install "$bdir/kokkos" >>"$bdir-kokkos.log" 2>&1 || { tail -30 "$bdir-kokkos.log"; exit 1; }
    echo "$kstamp" > "$prefix/.kokkos-done"
  else
    step "[$tag] Kokkos already installed in $prefix"
  fi
  if stale "$prefix/.kk-done" "$kkstamp"; then
    step "[$tag] build and install Kokkos Kernels 3.4.01 -> $prefix (takes minutes)"
    rm -rf "$bdir/kk"
    cmake -S "$KSRC/kokkos-kernels" -B "$bdir/kk" -DCMAKE_INSTALL_PREFIX="$prefix" -DKokkos_ROOT="$prefix" \
      "${kkopts[@]}" >"$bdir-kk.log" 2>&1 || { tail -30 "$bdir-kk.log"; exit 1; }
    cmake --build "$bdir/kk" -j "$JOBS" >>"$bdir-kk.log" 2>&1 || { tail -30 "$bdir-kk.log"; exit 1; }
    cmake --install "$bdir/kk" >>"$bdir-kk.log" 2>&1 || { tail -30 "$bdir-kk.log"; exit 1; }
    echo "$kkstamp" > "$prefix/.kk-done"
  else
    step "[$tag] Kokkos Kernels already installed in $prefix"
  fi
}
mkdir -p "$DEPS"
if [ $WANT_HOST -eq 1 ]; then build_stack "$DEPS/host" host; fi
if [ $WANT_CUDA -eq 1 ]; then
  [ -x /usr/local/cuda/bin/nvcc ] || { STEP="find nvcc"; echo "setup.sh: /usr/local/cuda/bin/nvcc not found" >&2; exit 1; }
  build_stack "$DEPS/cuda" cuda
fi
step "done:$( [ $WANT_HOST -eq 1 ] && echo " host stack in $DEPS/host")$( [ $WANT_CUDA -eq 1 ] && echo " CUDA stack in $DEPS/cuda")"
