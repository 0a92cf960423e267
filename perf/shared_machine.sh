#!/usr/bin/env bash
# Per-step time of `lfdem run` alone and beside one competing CPU-bound process (issue 16: "no
# more than 1.5x slowdown per step when one other CPU-bound process shares the machine").
# Cases, interleaved in each repetition (the VM drifts; compare within a repetition):
#   alone     2 threads (OMP_NUM_THREADS=2) | 1 thread | no thread count (lfdem's default)
#   competing 2 threads asked | 1 thread | no thread count (lfdem's default: the free cores)
#   midrun    no thread count, the busy process started 0.3 s into the run: [run] adapt_threads
#             "auto" (the default: onto one thread) | "off" (the threads of the start throughout)
#   until     no thread count, the busy process there at start and ended UNTIL s into the run
#             (default 2): adapt_threads "auto" goes on to all threads then
# "competing" is a shell busy loop started before the run and killed after it. Prints one CSV
# row per run (case, rep, threads used at start, ms/step from the run summary, steps on one
# thread by adapt_threads) and a table of medians with the slowdowns against "alone, no thread
# count". CASES="basic" runs only the first six (the session-16 table).
#   perf/shared_machine.sh LFDEM SCENE.toml REPS [OUT.csv] [-- run options, e.g. --strain 0.02]
# SCENE: e.g. the `lfdem convert` scene of a steady-state frame (perf/vs_lfdem.sh's ours.toml).
set -euo pipefail
L=$(readlink -f "$1") S=$(readlink -f "$2") REPS=$3
shift 3
OUT=/dev/null
if [ $# -gt 0 ] && [ "$1" != "--" ]; then OUT=$(readlink -f "$1"); shift; fi
[ "${1:-}" = "--" ] && shift
W=$(mktemp -d /tmp/lfdem_shared.XXXXXX)
HOG=
trap '[ -n "$HOG" ] && kill "$HOG" 2>/dev/null; rm -rf "$W"' EXIT
cd "$(dirname "$S")"
one() {  # case rep [VAR=value ...]
  local c=$1 r=$2
  shift 2
  local extra=()
  if [[ $c == competing* || $c == until* ]]; then
    ( while :; do :; done ) &
    HOG=$!
    sleep 0.5
  fi
  local killer=
  if [[ $c == until* ]]; then ( sleep "${UNTIL:-2}"; kill "$HOG" 2>/dev/null ) & killer=$!; fi
  if [[ $c == midrun* ]]; then ( sleep 0.3; exec sh -c 'while :; do :; done' ) & HOG=$!; fi
  [[ $c == *"adapt off"* ]] && extra=(--set run.adapt_threads=off)
  env -i PATH=/usr/bin:/bin "$@" "$L" run "$S" -o "$W/o.h5" --force --progress-lines "${RUN_ARGS[@]}" \
      "${extra[@]}" 2> "$W/err" > /dev/null || { cat "$W/err" >&2; exit 1; }
  if [ -n "$killer" ]; then kill "$killer" 2>/dev/null || true; wait "$killer" 2>/dev/null || true; fi
  if [ -n "$HOG" ]; then kill "$HOG" 2>/dev/null || true; wait "$HOG" 2>/dev/null || true; HOG=; fi
  local ms th one
  ms=$(sed -n 's/.* = \([0-9.e+-]*\) ms\/step.*/\1/p' "$W/err")
  th=$(sed -n 's/^backend: .*(OpenMP, \([0-9]*\) host thread.*/\1/p; s/^backend: .*(Serial.*/1/p' "$W/err" | head -1)
  one=$(sed -n 's/.*adapt_threads): \([0-9]*\) of .*/\1/p' "$W/err")
  echo "$c,$r,${th:-?},$ms,${one:-0}"
}
RUN_ARGS=("$@")
{
  echo "case,rep,threads_used,ms_per_step,steps_one_thread"
  for r in $(seq "$REPS"); do
    one "alone 2 threads" "$r" OMP_NUM_THREADS=2
    one "competing 2 threads asked" "$r" OMP_NUM_THREADS=2
    one "alone 1 thread" "$r" OMP_NUM_THREADS=1
    one "competing default" "$r"
    one "alone default" "$r"
    one "competing 1 thread" "$r" OMP_NUM_THREADS=1
    if [ "${CASES:-all}" != basic ]; then
      one "midrun default" "$r"
      one "midrun default adapt off" "$r"
      one "until default" "$r"
    fi
  done
} | tee "$OUT" > "$W/runs.csv"
/usr/bin/python3 - "$W/runs.csv" <<'EOF'
import csv, statistics as st, sys
rows = list(csv.DictReader(open(sys.argv[1])))
cases = []
for r in rows:
    if r["case"] not in cases:
        cases.append(r["case"])
med = {c: st.median(float(r["ms_per_step"]) for r in rows if r["case"] == c) for c in cases}
base = med.get("alone default")
print(f"{'case':28s} {'threads':>7s} {'ms/step (runs)':32s} {'median':>8s} {'vs alone default':>16s} {'steps on 1 thread':>18s}")
for c in cases:
    v = [float(r["ms_per_step"]) for r in rows if r["case"] == c]
    th = sorted({r["threads_used"] for r in rows if r["case"] == c})
    one = " ".join(r.get("steps_one_thread") or "0" for r in rows if r["case"] == c)
    print(f"{c:28s} {','.join(th):>7s} {' '.join(f'{x:.2f}' for x in v):32s} {med[c]:8.2f} {med[c] / base:15.2f}x {one:>18s}")
EOF
