#!/usr/bin/env bash
# The bitwise safety net for changes that must not change behaviour (refactors): a fixed set
# of short runs, and one SHA-256 per run over everything the run computed (positions,
# velocities, angular velocities, every observable row, the contact network of every frame).
#   scripts/trajectory-checksums.sh [LFDEM] [WORKDIR]      (default build/lfdem, a temp dir)
# Prints "name threads sha256" lines; run it before and after a change and diff the output.
# Runs: 2D and 3D, stress and rate control, Euler and predictor-corrector, frictional contacts
# from overlaps, LF_DEM conventions (the others pin the seed's, lfdem_compat = false: the
# default before session 12, so that the references of earlier sessions still compare; for the
# same reason every run pins [solver] cg_rate_error = 0, the fixed tolerance before session 13,
# except 2d-stress-rate-error, which runs the rule; and ic0_local_pivots = false, columns_apart =
# false, the behaviour before session 14, except in 2d-columns-apart, whose 2-thread line must
# equal its 1-thread line), IC(0) in 4 domains (on 2 threads; one domain
# on 1), and four restarts (each checksum must equal the uninterrupted run's: the lines
# "restart ... same as 2d-stress-euler" / "... same as 2d-stress-rate-error" / "... same as
# 2d-guess-history" / "... same as 2d-cg-team" say so), each on 1 and on 2 threads
# (the thread count changes the rounding of reductions, so the two columns differ from each
# other but each must stay the same across the change). ~1 min on 2 cores.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
L=$(readlink -f "${1:-$ROOT/build/lfdem}")
W=${2:-$(mktemp -d /tmp/lfdem_checksums.XXXXXX)}
mkdir -p "$W"
cd "$W"
Q="$ROOT/scenes/quick.toml" M="$ROOT/scenes/monolayer-2d.toml" B="$ROOT/scenes/bulk-3d.toml"
# name | scene | overrides
RUNS=(
  "2d-stress-euler|$Q|--set run.strain=0.04 --set output.frame_every=0.01 --set conventions.lfdem_compat=false"
  "2d-rate-pc|$Q|--set run.strain=0.04 --set control.mode=rate --set control.value=1 --set integration.method=predictor_corrector --set conventions.lfdem_compat=false"
  "2d-contacts-lfdem|$M|--set system.N=200 --set system.phi=0.79 --set run.strain=0.01 --set conventions.lfdem_compat=true --set output.frame_every=0.005"
  "3d-stress-pc|$B|--set system.N=150 --set run.strain=0.01 --set integration.method=predictor_corrector --set output.frame_every=0.005 --set conventions.lfdem_compat=false"
  "3d-rate-euler|$B|--set system.N=150 --set system.phi=0.6 --set run.strain=0.01 --set control.mode=rate --set control.value=1 --set output.frame_every=0.005 --set conventions.lfdem_compat=false"
  "2d-ic0-domains|$M|--set system.N=600 --set system.phi=0.78 --set run.strain=0.01 --set solver.ic0_chunk=100 --set output.frame_every=0.005 --set conventions.lfdem_compat=false"
  "2d-stress-rate-error|$Q|--set run.strain=0.04 --set output.frame_every=0.01 --set solver.cg_rate_error=5e-3 --set solver.cg_tol_max=1e-3"
  "2d-columns-apart|$Q|--set run.strain=0.04 --set output.frame_every=0.01 --set run.serial_below=1000 --set solver.columns_apart=true --set solver.ic0_local_pivots=true"
  "2d-columns-seq|$M|--set system.N=600 --set system.phi=0.78 --set run.strain=0.01 --set solver.ic0_chunk=100 --set output.frame_every=0.005 --set conventions.lfdem_compat=false --set solver.columns_apart=true"
  "2d-guess-history|$M|--set system.N=200 --set system.phi=0.79 --set run.strain=0.04 --set output.frame_every=0.01 --set output.data_every=0.002 --set solver.cg_guess_history=3 --set solver.columns_apart=true"
  "2d-cg-team|$M|--set system.N=400 --set system.phi=0.79 --set run.strain=0.04 --set output.frame_every=0.01 --set output.data_every=0.002 --set conventions.lfdem_compat=true --set solver.cg_guess_history=3 --set solver.columns_apart=true --set solver.cg_team=true --set solver.ic0_chunk=0"
)
# the key list read once (grep -q on a pipe would end lfdem with SIGPIPE, which pipefail reports)
KEYS=$("$L" scene --keys 2>/dev/null || true)
# every run on the threads asked for (these systems are below [run].serial_below, which would
# otherwise put the 2-thread column on one thread)
SB="--set run.serial_below=0"
grep -q "serial_below" <<<"$KEYS" || SB=""  # an older lfdem: no such key
# the rule pinned off before each run's own overrides (the last --set of a key wins, so
# 2d-stress-rate-error keeps its rule); an older lfdem (no cg_rate_error key) skips that run
RE="--set solver.cg_rate_error=0"
grep -q "cg_rate_error" <<<"$KEYS" || { RE=""; unset 'RUNS[6]'; }
# likewise IC(0)'s shifts, the only breakdown remedy before session 14, and the columns together
# (2d-columns-apart runs today's defaults: below serial_below on 2 threads the columns apart,
# which must give its 1-thread line bitwise; 2d-columns-seq is 2d-ic0-domains with the columns
# one after the other, session 15, which must give that run's line bitwise); an older lfdem
# skips those runs. No run here meets
# an IC(0) breakdown (they need a sheared, contact-rich state: tests/test_hydro_ic0.cpp forces
# them), so the pin leaves their arithmetic as it was.
if grep -q "ic0_local_pivots" <<<"$KEYS"; then
  RE="$RE --set solver.ic0_local_pivots=false --set solver.columns_apart=false"
else
  unset 'RUNS[7]' 'RUNS[8]'
fi
# and CG's initial guess from the last solutions (session 15) pinned to the last solution alone,
# except in 2d-guess-history (contacts, so the per-force stress groups' solves use it too),
# which also restarts (its restart line must equal its own run's)
if grep -q "cg_guess_history" <<<"$KEYS"; then
  RE="$RE --set solver.cg_guess_history=0"
else
  unset 'RUNS[9]'
fi
# and CG's row loops as Kokkos regions with IC(0)'s domains of ic0_chunk 1000, as before session
# 16, except in 2d-cg-team (today's defaults: each solve in one region, two domains on 2 threads,
# LF_DEM's per-force stress groups on written rows), which also restarts
if grep -q "cg_team" <<<"$KEYS"; then
  RE="$RE --set solver.cg_team=false --set solver.ic0_chunk=1000"
else
  unset 'RUNS[10]'
fi
sum() {
  /usr/bin/python3 - "$1" <<'EOF'
import hashlib, sys
import h5py
h = hashlib.sha256()
with h5py.File(sys.argv[1], "r") as f:
    paths = ["/particles/all/position/value", "/particles/all/velocity/value",
             "/particles/all/angular_velocity/value", "/particles/all/position/step",
             "/contacts/pairs", "/contacts/state", "/contacts/normal_force", "/contacts/tangential_force",
             "/contacts/count"]
    paths += sorted(f"/observables/{k}/value" for k in f["/observables"].keys())
    for p in paths:
        if p in f:
            h.update(p.encode())
            h.update(f[p][()].tobytes())
print(h.hexdigest())
EOF
}
for t in 1 2; do
  for r in "${RUNS[@]}"; do
    IFS='|' read -r name scene over <<<"$r"
    # shellcheck disable=SC2086
    env -i PATH=/usr/bin:/bin OMP_NUM_THREADS=$t "$L" run "$scene" $RE $SB $over -o "$name.t$t.h5" --force -q
    echo "$name $t $(sum "$name.t$t.h5")"
  done
  if [ -n "${RUNS[8]:-}" ]; then
    a=$(sum 2d-columns-seq.t$t.h5) b=$(sum 2d-ic0-domains.t$t.h5)
    echo "2d-columns-seq $t $([ "$a" = "$b" ] && echo "same as 2d-ic0-domains" || echo "DIFFERS from 2d-ic0-domains")"
  fi
  if [ "$t" = 2 ] && [ -n "${RUNS[7]:-}" ]; then
    a=$(sum 2d-columns-apart.t2.h5) b=$(sum 2d-columns-apart.t1.h5)
    echo "2d-columns-apart 2 $([ "$a" = "$b" ] && echo "same as 1 thread" || echo "DIFFERS from 1 thread")"
  fi
  # restart: the first run (and the rule's) stopped at strain 0.02 and continued to 0.04 in a new file
  for k in 0 6 9 10; do
    [ -n "${RUNS[$k]:-}" ] || continue
    IFS='|' read -r name scene over <<<"${RUNS[$k]}"
    rs=restart; [ "$k" = 6 ] && rs=restart-rate-error; [ "$k" = 9 ] && rs=restart-guess-history
    [ "$k" = 10 ] && rs=restart-cg-team
    # shellcheck disable=SC2086
    env -i PATH=/usr/bin:/bin OMP_NUM_THREADS=$t "$L" run "$scene" $RE $SB $over --strain 0.02 -o "$rs.t$t.h5" --force -q
    env -i PATH=/usr/bin:/bin OMP_NUM_THREADS=$t "$L" run --restart "$rs.t$t.ckpt.h5" --strain 0.04 -q
    a=$(sum "$rs.t$t.h5") b=$(sum "$name.t$t.h5")
    echo "$rs $t $a $([ "$a" = "$b" ] && echo "same as $name" || echo "DIFFERS from $name")"
  done
done
