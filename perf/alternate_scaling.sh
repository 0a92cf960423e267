#!/usr/bin/env bash
# Repeated bench_scaling runs with 1 and 2 OpenMP threads alternating in time, then their
# summary (perf/summarize_scaling.py): on a shared machine whose speed drifts, a 1-thread and a
# 2-thread run made minutes apart are not comparable, but the best and the median of several
# alternating runs are. This is how perf/results/apply_stream/ was made.
#
#   perf/alternate_scaling.sh BUILD_DIR OUT_DIR [ROUNDS] [-- bench_scaling args]
#   e.g. perf/alternate_scaling.sh build /tmp/alt 7 -- --sizes2d 32000,128000 --sizes3d 32000 --steps 3
set -euo pipefail
[ $# -ge 2 ] || { sed -n 2,9p "$0" >&2; exit 2; }
build=$1 out=$2 rounds=${3:-5}
shift $(( $# >= 3 ? 3 : 2 ))
[ "${1:-}" = "--" ] && shift
args=("$@")
[ ${#args[@]} -gt 0 ] || args=(--sizes2d 32000,128000 --sizes3d 32000 --steps 3)
bench="$build/perf/bench_scaling"
[ -x "$bench" ] || { echo "alternate_scaling.sh: no $bench (build with the perf targets first)" >&2; exit 1; }
mkdir -p "$out"
for k in $(seq 1 "$rounds"); do
  for t in 1 2; do
    echo "== round $k, $t thread(s)"
    OMP_NUM_THREADS=$t OMP_PROC_BIND=false "$bench" "${args[@]}" --csv "$out/r${k}_t$t.csv" | grep -v "step phases"
  done
done
py=/usr/bin/python3
[ -x "$py" ] || py=python3
"$py" "$(dirname "$0")/summarize_scaling.py" "$out"/r*_t*.csv
