#!/usr/bin/env bash
# Fixture of the viz_* tests: tiny runs (N = 40, strain 0.05, 6 frames) in 2D and 3D, written as
# users run them (env -i, no OMP_* variables), an `lfdem analyze` of the 2D one, and a
# synthetic analysis file whose rigid labels differ per frame (the real one of so short a run
# has no rigid cluster, so it cannot show that rows are matched to the right frames).
#   make_runs.sh LFDEM SOURCE_DIR OUT_DIR
set -euo pipefail
LFDEM=$1; SRC=$2; OUT=$3
rm -rf "$OUT"; mkdir -p "$OUT"; cd "$OUT"
run() { env -i PATH=/usr/bin:/bin HOME="$OUT" OMP_PROC_BIND=false "$LFDEM" "$@"; }
run run "$SRC/scenes/quick.toml" --set system.N=40 -o r2.h5 -q
run run "$SRC/scenes/quick.toml" --set system.N=40 --set system.dimension=3 --set system.phi=0.5 -o r3.h5 -q
for f in r2.h5 r2.xdmf r3.h5 r3.xdmf; do
  [ -s "$f" ] || { echo "make_runs.sh: lfdem run did not write $OUT/$f" >&2; exit 1; }
done
run analyze r2.h5 -o a2.h5 --from-strain 0.02 --no-correlations > analyze.log
/usr/bin/python3 - <<'PY'
import h5py, numpy as np
with h5py.File("r2.h5", "r") as t:
    steps = t["/particles/all/position/step"][()]
    N = t["/particles/all/radius"].shape[0]
rows = np.arange(1, len(steps), 2)  # frames 1, 3, 5 analysed; 0, 2, 4 not
with h5py.File("synthetic_analysis.h5", "w") as a:
    g = a.create_group("frames")
    g["step"] = steps[rows].astype(float)
    g["rigid_label"] = np.array([(np.arange(N) + 7 * k) % 5 - 1 for k in range(len(rows))], np.int32)
PY
run convert r2.h5 r2_labels.xdmf --analysis synthetic_analysis.h5
run convert r2.h5 r2_analysed.xdmf --analysis a2.h5
echo "make_runs.sh: runs in $OUT"
