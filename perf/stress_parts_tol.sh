#!/usr/bin/env bash
# Accuracy of the per-force stress groups at their CG tolerance ([output] stress_parts_tol;
# perf/README.md "Session 21"). The groups are output only: the trajectory does not depend on
# how tightly they are solved, so one scene run twice, with a setting under test and with a
# tight reference tolerance, gives the same trajectory (checked bitwise on every row's total
# stress), and the groups' differences row by row are the setting's error alone, without the
# chaotic spread that a bias sweep of a dynamical knob has to average out.
#   perf/stress_parts_tol.sh LFDEM SCENE.toml STRAIN OUT.csv [TOL ...]
# TOL: the settings compared with the reference (default "0", the row's own evaluation's
# tolerance, and 1e-4, the fixed cg_tol of sessions 12-20); the reference is 1e-9. Each run:
# `env -i PATH=/usr/bin:/bin OMP_NUM_THREADS=2 lfdem run SCENE --strain STRAIN --set
# output.stress_parts_tol=TOL`. Per setting and group (viscosity_contact, _hydro, _repulsive,
# _dashpot): the reference's mean and its standard error (10 blocks of consecutive rows), the
# mean of the differences, z = that mean / the standard error, and the rows' RMS difference
# relative to the reference's RMS; plus the CG iterations per row and the groups' share of the
# time in step() from the run summary. One CSV row per setting and group, appended to OUT.csv.
set -euo pipefail
L=$(readlink -f "$1") S=$(readlink -f "$2") STRAIN=$3 OUT=$4
shift 4
TOLS=("$@")
[ ${#TOLS[@]} -gt 0 ] || TOLS=(0 1e-4)
W=$(mktemp -d /tmp/lfdem_sptol.XXXXXX)
trap 'rm -rf "$W"' EXIT
cd "$(dirname "$S")"
one() {  # tol name
  env -i PATH=/usr/bin:/bin OMP_NUM_THREADS=2 "$L" run "$S" -o "$W/$2.h5" --force --strain "$STRAIN" \
      --set output.stress_parts_tol="$1" 2> "$W/$2.log" > /dev/null || { cat "$W/$2.log" >&2; exit 1; }
}
one 1e-9 ref
k=0
for t in "${TOLS[@]}"; do
  one "$t" "t$k"
  k=$((k + 1))
done
/usr/bin/python3 - "$W" "$S" "$OUT" "${TOLS[@]}" <<'EOF'
import os, re, sys
import h5py
import numpy as np
w, scene, out, tols = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
def load(name):
    f = h5py.File(os.path.join(w, name + ".h5"), "r")["observables"]
    return {k: f[k]["value"][:] for k in f}
def cost(name):
    log = open(os.path.join(w, name + ".log")).read()
    m = re.search(r"per-force stress groups of (\d+) written rows: ([\d.e+-]+) s \(([\d.e+-]+)% of the time in step\(\)\), ([\d.e+-]+) CG it/row", log)
    return (int(m.group(1)), float(m.group(3)), float(m.group(4))) if m else (0, float("nan"), float("nan"))
ref = load("ref")
rows = []
for k, t in enumerate(tols):
    a = load(f"t{k}")
    for key in ("stress_total_xy", "shear_rate", "Z"):  # the same trajectory
        if not np.array_equal(a[key], ref[key]):
            sys.exit(f"stress_parts_tol.sh: {key} differs between tol {t} and the reference: not the same trajectory")
    n, share, it = cost(f"t{k}")
    for g in ("contact", "hydro", "repulsive", "dashpot"):
        b, x = ref["viscosity_" + g][1:], a["viscosity_" + g][1:]  # from the first step's row on
        d = x - b
        nb = 10
        blocks = np.array([c.mean() for c in np.array_split(b, nb)])
        se = blocks.std(ddof=1) / np.sqrt(nb)
        z = d.mean() / se if se > 0 else float("nan")
        rel = np.sqrt((d * d).mean()) / np.sqrt((b * b).mean()) if (b * b).mean() > 0 else 0.0
        rows.append([os.path.basename(os.path.dirname(scene)) or scene, t, g, len(b), b.mean(), se, d.mean(), z, rel, n, share, it])
new = not os.path.exists(out)
with open(out, "a") as f:
    if new:
        f.write("scene,tol,group,rows,ref_mean,ref_se,mean_diff,z,rms_rel_diff,cost_rows,cost_share_pct,cg_it_per_row\n")
    for r in rows:
        f.write(",".join(str(v) if not isinstance(v, float) else f"{v:.6g}" for v in r) + "\n")
print(f"{'tol':>6s} {'group':>10s} {'ref mean':>11s} {'ref se':>9s} {'mean diff':>10s} {'z':>7s} {'rms rel':>8s} {'it/row':>6s} {'share%':>6s}")
for r in rows:
    print(f"{r[1]:>6s} {r[2]:>10s} {r[4]:11.5g} {r[5]:9.3g} {r[6]:10.3g} {r[7]:7.3f} {r[8]:8.2g} {r[11]:6.1f} {r[10]:6.2f}")
print(f"reference 1e-9: {cost('ref')[2]:.1f} CG it/row, {cost('ref')[1]:.1f}% of the time in step()")
EOF
