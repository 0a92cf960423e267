#!/bin/bash
# The script that made this folder's CSVs (session 14): LF_DEM vs ours on 1 and 2 threads,
# windows of 0.5 strain from four steady-state frames, every state through perf/vs_lfdem.sh.
#   run.sh LFDEM_BIN LFDEM_KOKKOS WORKDIR [NAME ...]
# WORKDIR holds the configurations (LF_DEM .dat files written by `lfdem convert TRAJ.h5 CONF.dat
# --frame K` from our own runs of the bias scene perf/bias/base-n500.toml at the state point,
# sheared from its generated packing: strain 1.0 at phi 0.70 / 0.72 and N = 2000, 1.2 at
# phi 0.76; README.md here) and params_05.txt (perf/lfdem_seed_params.txt with
# time_end = 0.5h). NAMEs: only those runs; default all. Nothing else should run meanwhile.
set -u
ROOT=$(cd "$(dirname "$0")/../../.." && pwd)
LF=$(readlink -f "$1") O=$(readlink -f "$2") W=$3
shift 3
ONLY=" $* "
V=$ROOT/perf/vs_lfdem.sh
cd "$W"
run() {  # name conf control reps
  [ "$ONLY" != "  " ] && [[ "$ONLY" != *" $1 "* ]] && return
  echo "=== $1 window 0.5 $(date +%T)"
  bash "$V" "$LF" "$2" params_05.txt "$3" "$4" "$W/$1" "$O" 2>&1
}
run S_w500_070 D2N500VF0.70_s1.dat "-s 1r" 3
run S_w500_072 D2N500VF0.72_s10.dat "-s 10r" 3
run S_w500_076 D2N500VF0.76_s100.dat "-s 100r" 3
run S_w2000_074 D2N2000VF0.74_s100.dat "-s 100r" 2
echo "=== end $(date +%T)"
