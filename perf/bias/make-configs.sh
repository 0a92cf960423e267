#!/bin/bash
# The bias sweeps' starting configurations (perf/bias/README.md): three steady-state frames
# (strain 2.0, 2.5, 3.0; also 1.8, 2.3, 2.8 at phi 0.76, sigma/sigma0 100) of five points of the
# coarse N = 500 sweep, as LF_DEM configuration
# files in perf/bias/conf/ (not committed: made from a sweep's trajectories).
#   perf/bias/make-configs.sh LFDEM_BIN COARSE_SWEEP_DIR
set -euo pipefail
bin=${1:?LFDEM_BIN}; dir=${2:?COARSE_SWEEP_DIR}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$here/conf"
for pt in phi0.76_value100 phi0.72_value10 phi0.7_value1 phi0.74_value100 phi0.78_value5; do
  frames="100 125 150"
  # three more replicas where the bias sweeps are closest to their noise (session 13)
  [ "$pt" = phi0.76_value100 ] && frames="$frames 90 115 140"
  for f in $frames; do
    [ -e "$here/conf/${pt}_f$f.dat" ] ||   # made already (the frames do not change)
      "$bin" convert "$dir/points/$pt/traj.h5" "$here/conf/${pt}_f$f.dat" --frame $f > /dev/null
  done
done
ls "$here/conf"
