#!/usr/bin/env bash
# Refresh the committed tables and figures of results/ from the sweep folders (issue 19):
#   results/refresh.sh LFDEM RUNS_DIR [NAME ...]
# LFDEM: the lfdem binary; RUNS_DIR: the folder holding one sweep folder per sweep file of
# results/sweeps/ (named like the file, e.g. RUNS_DIR/coarse-n500 for sweeps/coarse-n500.toml,
# as the commands in results/README.md make them). NAMEs: only those sweeps (default: every
# sweep file whose folder exists). For each: `lfdem sweep collect` (sweep.csv, sweep_lines.csv,
# sweep.h5 in the sweep folder; nothing there is rewritten but these three), the two CSVs copied
# to results/NAME/, and for the sweeps with more than a few points every figure of
# analysis/plot_sweep_dir.py in results/NAME/figures/. A sweep still running is collected with
# its unfinished points listed as such.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
[ $# -ge 2 ] || { echo "usage: results/refresh.sh LFDEM RUNS_DIR [NAME ...]" >&2; exit 2; }
L=$(readlink -f "$1") R=$(readlink -f "$2")
shift 2
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for f in "$ROOT"/results/sweeps/*.toml; do
    n=$(basename "$f" .toml)
    [ -d "$R/$n" ] && names+=("$n")
  done
fi
[ ${#names[@]} -gt 0 ] || { echo "results/refresh.sh: no sweep folder of results/sweeps/*.toml in $R" >&2; exit 2; }
for n in "${names[@]}"; do
  [ -f "$ROOT/results/sweeps/$n.toml" ] || { echo "results/refresh.sh: no results/sweeps/$n.toml" >&2; exit 2; }
  [ -d "$R/$n" ] || { echo "results/refresh.sh: no sweep folder $R/$n" >&2; exit 2; }
  echo "== $n"
  "$L" sweep collect "$R/$n" 2>&1 | grep -E "^lfdem sweep collect|phi_J|phi_c\[member|wrote" || true
  mkdir -p "$ROOT/results/$n"
  cp "$R/$n/sweep.csv" "$R/$n/sweep_lines.csv" "$ROOT/results/$n/"
  points=$(($(wc -l < "$R/$n/sweep.csv") - 1))
  if [ "$points" -gt 4 ]; then
    /usr/bin/python3 "$ROOT/analysis/plot_sweep_dir.py" "$R/$n" -o "$ROOT/results/$n/figures" --dpi 90 | tail -1
  fi
done
