#!/usr/bin/env bash
# Per-step time and its phases for several settings of `lfdem run` on one scene, alternated
# (the VM drifts; compare within a repetition): the A/B measurements of perf/README.md
# ("Columns apart", "IC(0) breakdown").
#   perf/ab_phases.sh LFDEM SCENE.toml REPS STRAIN OUT.csv 'NAME|ENV|ARGS' ['NAME|ENV|ARGS' ...]
# ENV: VAR=value assignments for the run (e.g. OMP_NUM_THREADS=2; BIN=path runs that lfdem binary
# instead of LFDEM, e.g. the build of the commit before a change, and SCENE=path the scene it
# reads instead of SCENE.toml), ARGS: run options (e.g.
# --set solver.columns_apart=false); each case runs `env -i PATH=/usr/bin:/bin ENV lfdem run
# SCENE --strain STRAIN ARGS`, repetition r in the order rotated by r. Prints one CSV row per run
# (ms per step and per phase from the run summary, CG iterations per step; the run's wall
# seconds, its steps and the seconds of the per-force stress groups of its written rows, which
# are outside step()) and the medians.
set -euo pipefail
L=$(readlink -f "$1") S=$(readlink -f "$2") REPS=$3 STRAIN=$4 OUT=$5
shift 5
CASES=("$@")
W=$(mktemp -d /tmp/lfdem_ab.XXXXXX)
trap 'rm -rf "$W"' EXIT
cd "$(dirname "$S")"
one() {  # rep case
  local name envs args
  IFS='|' read -r name envs args <<<"$2"
  # BIN=path / SCENE=path among the case's ENV: another lfdem binary (e.g. the commit before)
  # and the scene it reads (one without the keys added since)
  local bin=$L scene=$S
  for e in $envs; do
    [[ $e == BIN=* ]] && bin=$(readlink -f "${e#BIN=}")
    [[ $e == SCENE=* ]] && scene=$(readlink -f "${e#SCENE=}")
  done
  envs=$(tr ' ' '\n' <<<"$envs" | grep -Ev '^(BIN|SCENE)=' | tr '\n' ' ')
  local t0 t1
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  env -i PATH=/usr/bin:/bin $envs "$bin" run "$scene" -o "$W/o.h5" --force --strain "$STRAIN" $args \
      2> "$W/err" > /dev/null || { cat "$W/err" >&2; exit 1; }
  t1=$(date +%s.%N)
  /usr/bin/python3 - "$name" "$1" "$W/err" "$t0" "$t1" <<'EOF'
import re, sys
name, rep, log = sys.argv[1], sys.argv[2], open(sys.argv[3]).read()
wall = float(sys.argv[5]) - float(sys.argv[4])
m = re.search(r"time in step\(\): [\d.e+-]+ s = ([\d.e+-]+) ms/step; (.*?); CG ([\d.]+) it/step", log)
ms = float(m.group(1))
ph = dict((k.strip(), float(v)) for k, v in re.findall(r"([A-Za-z() 0-9]+?) (\d+)%", m.group(2)))
keys = ["neighbour", "forces", "resistance", "IC(0) factor", "CG", "stress", "other"]
st = re.search(r"done: .* in [\d.e+-]+s wall, (\d+) steps", log)
steps = int(st.group(1)) if st else 0
pf = re.search(r"per-force stress groups of \d+ written rows: ([\d.e+-]+) s", log)
print(",".join([name, rep, f"{ms:.4g}"] + [f"{ms * ph.get(k, 0) / 100:.4g}" for k in keys] + [m.group(3)]
               + [f"{wall:.4g}", str(steps), pf.group(1) if pf else "0"]))
EOF
}
{
  echo "case,rep,ms_per_step,neighbour_ms,forces_ms,resistance_ms,ic0_factor_ms,cg_ms,stress_ms,other_ms,cg_it_per_step,wall_s,steps,parts_s"
  n=${#CASES[@]}
  for r in $(seq "$REPS"); do
    for k in $(seq 0 $((n - 1))); do one "$r" "${CASES[$(((k + r - 1) % n))]}"; done
  done
} | tee "$OUT" > "$W/runs.csv"
/usr/bin/python3 - "$W/runs.csv" <<'EOF'
import csv, statistics as st, sys
rows = list(csv.DictReader(open(sys.argv[1])))
cases = []
for r in rows:
    if r["case"] not in cases:
        cases.append(r["case"])
cols = ["ms_per_step", "ic0_factor_ms", "cg_ms", "cg_it_per_step", "wall_s", "parts_s"]
print(f"{'case':24s} " + " ".join(f"{c:>16s}" for c in cols) + "   (medians; ms/step of every run)")
for c in cases:
    rr = [r for r in rows if r["case"] == c]
    med = [st.median(float(r[k]) for r in rr) for k in cols]
    print(f"{c:24s} " + " ".join(f"{v:16.4g}" for v in med) + "   " + " ".join(r["ms_per_step"] for r in rr))
EOF
