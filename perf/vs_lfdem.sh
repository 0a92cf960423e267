#!/usr/bin/env bash
# Wall time of LF_DEM and of lfdem-kokkos on the same state, alternated, LF_DEM configured as
# it should be on a shared-memory machine (OMP_THREAD_LIMIT=1 OPENBLAS_NUM_THREADS=1: without
# the first LF_DEM's OpenMP regions oversubscribe the cores and it runs ~2.5x slower here).
#   [OURS_SET="--set solver.cg_tol=1e-5 ..."] perf/vs_lfdem.sh LFDEM_BIN CONF.dat PARAMS.txt "-s 100r" [REPS] [WORKDIR] [LFDEM_KOKKOS]
# OURS_SET: scene overrides for our runs (numerics we compare, e.g. a tolerance), printed.
# CONF.dat: an LF_DEM configuration (e.g. `lfdem convert TRAJ.h5 CONF.dat` of a steady-state
# frame); PARAMS.txt: LF_DEM parameters (its time_end is the window; perf/lfdem_seed_params.txt
# is the seed scene); the control in LF_DEM's syntax. Ours runs `lfdem convert PARAMS -s|-r X
# --config CONF` (lfdem_compat) to the same strain, on 1 and on 2 threads. Each repetition runs
# LF_DEM, ours 1 thread, ours 2 threads, in rotating order. LF_DEM's binary is the user's own
# build (never part of this repository). Prints a CSV line per run and the ratios of medians
# (strain per wall-second, ours / LF_DEM) with their ranges (min/max over runs).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
LF=$(readlink -f "$1"); CONF=$(readlink -f "$2"); PRM=$(readlink -f "$3"); CTRL=$4
REPS=${5:-3}
D=${6:-/tmp/lfdem_vs_lfdem}
OURS=$(readlink -f "${7:-$ROOT/build/lfdem}")
mkdir -p "$D"
cd "$D"
read -r flag val <<<"$CTRL"
"$OURS" convert "$PRM" ours.toml "$flag" "$val" --config "$CONF" --force > /dev/null
strain=$(sed -n 's/^strain = \(.*\)/\1/p' ours.toml | head -1)
run_lfdem() {
  rm -rf lf && mkdir lf && cd lf
  local t0 t1
  t0=$(date +%s.%N)
  env -i PATH=/usr/bin:/bin OMP_THREAD_LIMIT=1 OPENBLAS_NUM_THREADS=1 "$LF" "$flag" "$val" "$CONF" "$PRM" > log.txt 2>&1
  t1=$(date +%s.%N)
  cd ..
  echo "$t1 - $t0" | bc
}
run_ours() {  # threads rep; the run's log (its summary: steps, ms/step, phases) kept as ours.tT.rR.log
  local t0 t1
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  env -i PATH=/usr/bin:/bin OMP_NUM_THREADS="$1" "$OURS" run ours.toml -o ours.h5 --force ${OURS_SET:-} > /dev/null 2> "ours.t$1.r$2.log"
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc
}
echo "# ours: ours.toml ${OURS_SET:-(no overrides)}"
{
  echo "program,threads,rep,wall_s,strain"
  for r in $(seq 1 "$REPS"); do
    order="lf o1 o2"
    [ $((r % 3)) -eq 2 ] && order="o1 o2 lf"
    [ $((r % 3)) -eq 0 ] && order="o2 lf o1"
    for p in $order; do
      case $p in
        lf) echo "LF_DEM,1,$r,$(run_lfdem),$strain" ;;
        o1) echo "lfdem-kokkos,1,$r,$(run_ours 1 "$r"),$strain" ;;
        o2) echo "lfdem-kokkos,2,$r,$(run_ours 2 "$r"),$strain" ;;
      esac
    done
  done
} | tee runs.csv
/usr/bin/python3 - runs.csv <<'EOF'
import csv, statistics as st, sys
rows = list(csv.DictReader(open(sys.argv[1])))
w = lambda p, t: [float(r["wall_s"]) for r in rows if r["program"] == p and r["threads"] == t]
lf = w("LF_DEM", "1")
for t in ("1", "2"):
    o = w("lfdem-kokkos", t)
    print(f"# ours {t} thread(s) / LF_DEM 1 thread: median ratio {st.median(lf) / st.median(o):.2f}x "
          f"(range {min(lf) / max(o):.2f}-{max(lf) / min(o):.2f}x); walls LF_DEM {min(lf):.1f}-{max(lf):.1f} s, "
          f"ours {min(o):.1f}-{max(o):.1f} s")
EOF
