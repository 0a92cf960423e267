#!/bin/bash
# The script that made this folder's CSVs (session 10): steady-state windows of 0.5 strain,
# LF_DEM vs ours on 1 and 2 threads, every state through perf/vs_lfdem.sh.
#   run.sh LFDEM_BIN LFDEM_KOKKOS WORKDIR [PAUSE_PATTERN [NAME ...]]
# WORKDIR holds the configurations (D2N500VF0.72Bidi1.4_0.5Seed_2.dat, D2N500VF0.70_s1_f150.dat,
# D2N500VF0.76Bidi1.4_0.5Seed_1.dat, D2N2000VF0.74Bidi1.4_0.5Seed_1.dat: steady-state frames
# written by `lfdem convert TRAJ.h5 CONF.dat`) and params_05.txt / seed_params_05.txt
# (perf/lfdem_seed_params.txt with time_end = 0.5h). PAUSE_PATTERN: processes (pgrep -f) stopped
# with SIGSTOP while the runs go and continued at the end (e.g. background sweeps). NAMEs: only
# those runs (e.g. F_w500c F_w500c_strict F_w500b, session 11: ../vs_lfdem_0.5_s11/); default all.
set -u
ROOT=$(cd "$(dirname "$0")/../../.." && pwd)
LF=$(readlink -f "$1") O=$(readlink -f "$2") W=$3 PAUSE=${4:-}
shift 4 2>/dev/null || shift $#
ONLY=" $* "
V=$ROOT/perf/vs_lfdem.sh
cd "$W"
stop() { [ -n "$PAUSE" ] && for p in $(pgrep -f "$PAUSE"); do kill -STOP "$p"; done; }
cont() { [ -n "$PAUSE" ] && for p in $(pgrep -f "$PAUSE"); do kill -CONT "$p"; done; }
trap cont EXIT
run() {  # name conf params control reps [OURS_SET]
  [ "$ONLY" != "  " ] && [[ "$ONLY" != *" $1 "* ]] && return
  stop
  echo "=== $1 window 0.5 $(date +%T)"
  OURS_SET=${6:-} bash "$V" "$LF" "$2" "$3" "$4" "$5" "$W/$1" "$O" 2>&1
}
run F_w500b D2N500VF0.72Bidi1.4_0.5Seed_2.dat params_05.txt "-s 10r" 3
run F_w500c D2N500VF0.70_s1_f150.dat params_05.txt "-s 1r" 3
run F_w500a D2N500VF0.76Bidi1.4_0.5Seed_1.dat params_05.txt "-s 100r" 3
run F_w2000 D2N2000VF0.74Bidi1.4_0.5Seed_1.dat seed_params_05.txt "-s 100r" 2
run F_w500c_strict D2N500VF0.70_s1_f150.dat params_05.txt "-s 1r" 2 "--set integration.dt_slide_lag=false"
echo "=== end $(date +%T)"
