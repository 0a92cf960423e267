#!/usr/bin/env bash
# One `lfdem run` (N = 500 discs, 2 OpenMP threads) alone and beside one competing CPU-bound
# process, with libgomp's default wait policy (spinning; LFDEM_OMP_ENV=0: the program sets
# nothing), with OMP_WAIT_POLICY=passive, and with the program's default (passive only when the
# machine is oversubscribed at start, src/omp_env.hpp). Prints the per-step time from each
# run's summary, as a table; REPS repetitions of each case, interleaved. "alone" means no
# competing process of ours: the load average printed first says what else was running.
#   perf/oversubscribed.sh [BUILD_DIR] [REPS]      (default build, 2)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
B=${1:-$ROOT/build}
REPS=${2:-2}
LFDEM="$B/lfdem"
[ -x "$LFDEM" ] || { echo "no $LFDEM (build first)" >&2; exit 2; }
W=$(mktemp -d /tmp/lfdem_oversub.XXXXXX)
HOG=
trap '[ -n "$HOG" ] && kill "$HOG" 2>/dev/null; rm -rf "$W"' EXIT
sed -e 's/^N = 100$/N = 500/' -e 's/^strain = 0.05$/strain = 0.01/' \
    -e 's/^frame_every = .*/frame_every = 0.01/' -e 's/^data_every = .*/data_every = 0.005/' \
    -e 's/^checkpoint_every = .*/checkpoint_every = 0.0/' "$ROOT/scenes/quick.toml" > "$W/s.toml"

ms_per_step() {  # $1 = label, env in the rest; prints the ms/step of the summary
  env -i PATH=/usr/bin:/bin OMP_NUM_THREADS=2 "$@" "$LFDEM" run "$W/s.toml" -o "$W/o.h5" --force \
      --progress-lines 2> "$W/err" > /dev/null || { cat "$W/err" >&2; exit 1; }
  sed -n 's/.* = \([0-9.e+-]*\) ms\/step.*/\1/p' "$W/err"
}

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
printf '%-10s %-28s %s\n' "load" "wait policy" "ms/step (each repetition)"
for load in alone competing; do
  HOG=
  if [ "$load" = competing ]; then
    ( while :; do :; done ) &
    HOG=$!
  fi
  d=""; p=""; a=""
  for r in $(seq "$REPS"); do
    d="$d $(ms_per_step LFDEM_OMP_ENV=0 OMP_PROC_BIND=false)"
    p="$p $(ms_per_step OMP_WAIT_POLICY=passive)"
    a="$a $(ms_per_step)"
  done
  printf '%-10s %-28s %s\n' "$load" "libgomp default (spin)" "$d"
  printf '%-10s %-28s %s\n' "$load" "OMP_WAIT_POLICY=passive" "$p"
  printf '%-10s %-28s %s\n' "$load" "lfdem default (auto)" "$a"
  if [ -n "$HOG" ]; then kill "$HOG"; wait "$HOG" 2>/dev/null || true; HOG=; fi
done
