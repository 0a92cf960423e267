#!/bin/bash
# The A/B runs of perf/README.md "Session 14" (this folder's CSVs): this commit's lfdem against the
# build of the commit before (OLD), and its new keys on and off, on the scenes that
# ../vs_lfdem_0.5_s14/run.sh made (WORKDIR/<state>/ours.toml: LF_DEM's parameters via
# `lfdem convert`, from the four steady-state frames), alternated.
#   run.sh LFDEM OLD_LFDEM WORKDIR
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
AB=$HERE/../../ab_phases.sh
L=$1 OLD=$2 W=$3
# the scenes without this commit's keys, for OLD (their defaults are the old behaviour)
for st in S_w500_070 S_w500_072 S_w500_076 S_w2000_074; do
  grep -Ev '^(columns_apart|ic0_local_pivots) =' "$W/$st/ours.toml" > "$W/$st/ours_old.toml"
done
for st in S_w500_070 S_w500_072 S_w500_076; do
  bash "$AB" "$L" "$W/$st/ours.toml" 4 0.05 "$HERE/$st.csv" \
    "old 1 thread|BIN=$OLD SCENE=$W/$st/ours_old.toml OMP_NUM_THREADS=1|" "new 1 thread|OMP_NUM_THREADS=1|" \
    "old 2 threads|BIN=$OLD SCENE=$W/$st/ours_old.toml OMP_NUM_THREADS=2|" "new 2 threads|OMP_NUM_THREADS=2|" \
    "new 2 columns together|OMP_NUM_THREADS=2|--set solver.columns_apart=false"
done
bash "$AB" "$L" "$W/S_w2000_074/ours.toml" 3 0.05 "$HERE/S_w2000_074.csv" \
  "old 1 thread|BIN=$OLD SCENE=$W/S_w2000_074/ours_old.toml OMP_NUM_THREADS=1|" "new 1 thread|OMP_NUM_THREADS=1|" \
  "new 1 shifts|OMP_NUM_THREADS=1|--set solver.ic0_local_pivots=false" \
  "old 2 threads|BIN=$OLD SCENE=$W/S_w2000_074/ours_old.toml OMP_NUM_THREADS=2|" "new 2 threads|OMP_NUM_THREADS=2|" \
  "new 2 shifts|OMP_NUM_THREADS=2|--set solver.ic0_local_pivots=false" \
  "new 2 columns apart serial step|OMP_NUM_THREADS=2|--set run.serial_below=4000"
