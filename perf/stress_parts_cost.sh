#!/usr/bin/env bash
# Cost of the per-force stress groups ([output] stress_parts = "per_force", LF_DEM's booking:
# extra solves on every written row) against "total_velocity" (no extra solves), on the seed's
# 2D scene (N = 2000, sigma/sigma0 = 100) at the default output interval (data_every 0.01,
# frame_every 0.05), from a sheared state (contacts present).
#   perf/stress_parts_cost.sh [LFDEM] [WORKDIR] [REPS] [STRAIN]
# Defaults: build/lfdem, /tmp/lfdem_stress_parts, 3 repetitions, 0.05 strain per timed run.
# The two settings are run alternately (ABBA order), REPS times each, 2 threads. Prints one CSV line per run
# (mode, rep, wall s, steps, s in step(), s in the parts, rows, CG it/row) and the medians; the
# in-process share (parts time / step time) does not depend on how loaded the machine is, the
# wall ratio does. The trajectories of the two settings are compared bitwise: the split must
# not change the dynamics.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
L=${1:-$ROOT/build/lfdem}
D=${2:-/tmp/lfdem_stress_parts}
REPS=${3:-3}
STRAIN=${4:-0.05}
mkdir -p "$D"
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2} OMP_PROC_BIND=${OMP_PROC_BIND:-false}
S="$ROOT/scenes/monolayer-2d.toml"
if [ ! -s "$D/warm.h5" ]; then
  echo "# making a sheared state: $S to strain 0.3 (once)" >&2
  "$L" run "$S" --set run.strain=0.3 --set output.frame_every=0.3 -o "$D/warm.h5" --force -q
fi
{
echo "mode,rep,wall_s,steps,step_s,parts_s,rows,cg_it_per_row"
for r in $(seq 1 "$REPS"); do
  modes="per_force total_velocity"
  [ $((r % 2)) -eq 0 ] && modes="total_velocity per_force"  # ABBA: drift of the machine cancels
  for m in $modes; do
    out="$D/$m.$r.h5"
    t0=$(date +%s.%N)
    "$L" run "$S" --set system.init_file="$D/warm.h5" --set output.stress_parts=$m --strain "$STRAIN" \
      -o "$out" --force 2> "$D/$m.$r.log" > /dev/null
    t1=$(date +%s.%N)
    line=$(grep "time in step()" "$D/$m.$r.log" || true)
    step_s=$(sed -n 's/.*time in step(): \([0-9.e+-]*\) s = .*/\1/p' <<<"$line")
    steps=$(sed -n 's/^done:.* \([0-9]*\) steps, .*/\1/p' "$D/$m.$r.log")
    pl=$(grep "per-force stress groups of" "$D/$m.$r.log" || true)
    rows=$(sed -n 's/.*groups of \([0-9]*\) written rows.*/\1/p' <<<"$pl")
    parts_s=$(sed -n 's/.*written rows: \([0-9.e+-]*\) s .*/\1/p' <<<"$pl")
    it=$(sed -n 's/.*, \([0-9.]*\) CG it\/row.*/\1/p' <<<"$pl")
    echo "$m,$r,$(echo "$t1 - $t0" | bc),${steps:-},${step_s:-},${parts_s:-0},${rows:-0},${it:-}"
  done
done
} | tee "$D/runs.csv"
/usr/bin/python3 - "$D/runs.csv" <<'EOF'
import csv, statistics as st, sys
rows = list(csv.DictReader(open(sys.argv[1])))
def med(m, k):
    v = [float(r[k]) for r in rows if r["mode"] == m and r[k]]
    return st.median(v) if v else float("nan")
pf = [r for r in rows if r["mode"] == "per_force"]
share = [float(r["parts_s"]) / float(r["step_s"]) for r in pf if r["step_s"]]
print(f"# per_force: parts {100 * min(share):.2f}-{100 * max(share):.2f} % of the time in step() "
      f"(median {100 * st.median(share):.2f} %), {med('per_force', 'rows'):.0f} rows, "
      f"{med('per_force', 'cg_it_per_row'):.0f} CG it/row")
print(f"# wall median: per_force {med('per_force', 'wall_s'):.1f} s, total_velocity "
      f"{med('total_velocity', 'wall_s'):.1f} s, ratio {med('per_force', 'wall_s') / med('total_velocity', 'wall_s'):.3f}")
EOF
# the dynamics are the same: positions of the last frame bitwise equal
/usr/bin/python3 - "$D/per_force.1.h5" "$D/total_velocity.1.h5" <<'EOF'
import h5py, numpy as np, sys
a, b = (h5py.File(p, "r") for p in sys.argv[1:3])
pa, pb = a["/particles/all/position/value"][-1], b["/particles/all/position/value"][-1]
print("# last-frame positions bitwise equal:", bool(np.array_equal(pa, pb)))
va = a["/observables/viscosity/value"][:]; vb = b["/observables/viscosity/value"][:]
print("# viscosity rows bitwise equal:", bool(np.array_equal(va, vb)), f"({len(va)} rows)")
EOF
