#!/bin/bash
# The 1.0-strain windows of this folder (S_w500_076_w10_a.csv, S_w500_072_w10_a.csv,
# logs_w10_a.csv): perf/vs_lfdem.sh on the phi 0.76 and phi 0.72 frames with LF_DEM's
# params_10.txt (perf/lfdem_seed_params.txt with time_end = 1h), 3 rotating rounds each.
#   run_w10.sh LFDEM_BIN LFDEM_KOKKOS WORKDIR
set -u
ROOT=$(cd "$(dirname "$0")/../../.." && pwd)
HERE=$(cd "$(dirname "$0")" && pwd)
LF=$(readlink -f "$1") O=$(readlink -f "$2") W=$3
cd "$W"
for st in "S_w500_076_w10 D2N500VF0.76_s100.dat -s 100r" "S_w500_072_w10 D2N500VF0.72_s10.dat -s 10r"; do
  set -- $st
  echo "=== $1 window 1.0 $(date +%T)"
  bash "$ROOT/perf/vs_lfdem.sh" "$LF" "$2" params_10.txt "$3 $4" 3 "$W/$1" "$O" 2>&1
  cp "$W/$1/runs.csv" "$HERE/$1_a.csv"
  for f in "$W/$1"/ours.t*.r*.log; do
    t=$(basename "$f" | sed 's/ours.t\([0-9]\).r\([0-9]\).log/\1,\2/')
    echo "$1,$t,$(grep -o 'wall, [0-9]* steps' "$f" | grep -o '[0-9]*'),$(grep -o '= [0-9.]* ms/step' "$f" | grep -o '[0-9.]*')" >> "$HERE/logs_w10_a.csv"
  done
done
echo "=== end $(date +%T)"
