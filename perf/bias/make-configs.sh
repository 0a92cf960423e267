#!/bin/bash
# The bias sweeps' starting configurations (perf/bias/README.md): three steady-state frames
# (strain 2.0, 2.5, 3.0) of three points of the coarse N = 500 sweep, as LF_DEM configuration
# files in perf/bias/conf/ (not committed: made from a sweep's trajectories).
#   perf/bias/make-configs.sh LFDEM_BIN COARSE_SWEEP_DIR
set -euo pipefail
bin=${1:?LFDEM_BIN}; dir=${2:?COARSE_SWEEP_DIR}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$here/conf"
for pt in phi0.76_value100 phi0.72_value10 phi0.7_value1; do
  for f in 100 125 150; do
    "$bin" convert "$dir/points/$pt/traj.h5" "$here/conf/${pt}_f$f.dat" --frame $f > /dev/null
  done
done
ls "$here/conf"
