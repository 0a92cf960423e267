#!/usr/bin/env bash
# End-to-end test of `lfdem sweep --slurm` against a real Slurm (no mock): a single-node cluster on
# localhost (scripts/slurm-local.sh) runs a 4-point sweep as a job array; one running array task is
# requeued on the way (it must continue from its checkpoint). The result must be bitwise equal to
# the same sweep run locally (`lfdem sweep -j 2`): every dataset of every point's trajectory, and
# the two `lfdem sweep collect` tables apart from wall-time columns.
#
# usage: tests/slurm/sweep_slurm.sh LFDEM_BINARY SOURCE_DIR [WORK_DIR]
#   WORK_DIR (default ./sweep_slurm) is emptied first and kept afterwards for inspection.
# Exit status: 0 pass, 1 fail, 77 skip (only when Slurm is not installed at all: ctest
# SKIP_RETURN_CODE; scripts/setup.sh installs slurm-wlm and munge, so CI runs it).
# The cluster gets its own state directory and free ports, so that it does not meet a cluster
# started by hand or by a concurrent test run; it is stopped on every exit path.
set -euo pipefail

[ $# -ge 2 ] || { echo "usage: $0 LFDEM_BINARY SOURCE_DIR [WORK_DIR]" >&2; exit 2; }
LFDEM=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
SRC=$(cd "$2" && pwd)
WORK=${3:-$PWD/sweep_slurm}
SL=$SRC/scripts/slurm-local.sh
# The daemons live in /usr/sbin, which a non-root PATH may lack.
export PATH=$PATH:/usr/sbin:/sbin
# Debian's python3 has h5py (python3-h5py from scripts/setup.sh); a python3 earlier on PATH may not.
PY=/usr/bin/python3; [ -x "$PY" ] || PY=python3

missing=""
for c in munged slurmctld slurmd sbatch squeue scontrol; do command -v "$c" >/dev/null 2>&1 || missing="$missing $c"; done
if [ -n "$missing" ]; then
  echo "SKIP: Slurm is not installed (missing:$missing); scripts/setup.sh installs slurm-wlm and munge"
  exit 77
fi
[ -x "$LFDEM" ] || { echo "FAIL: lfdem binary $LFDEM not found" >&2; exit 1; }

fail() { echo "FAIL: $*" >&2; exit 1; }
step() { echo "==> [sweep_slurm] $(date +%T) $*"; }

rm -rf "$WORK"; mkdir -p "$WORK"
# Short path for the state directory (unix socket paths are limited to 107 characters).
export LFDEM_SLURM_DIR; LFDEM_SLURM_DIR=$(mktemp -d "${TMPDIR:-/tmp}/lfdem-slurm-test.XXXXXX")
export SLURM_CONF=$LFDEM_SLURM_DIR/slurm.conf
export LFDEM_SLURM_PORT; LFDEM_SLURM_PORT=$("$PY" - <<'EOF'
import random, socket
def free(p):
    s = socket.socket()
    try:
        s.bind(("127.0.0.1", p)); return True
    except OSError:
        return False
    finally:
        s.close()
for _ in range(200):
    p = random.randrange(20000, 40000, 2)
    if free(p) and free(p + 1):
        print(p); break
EOF
)
[ -n "$LFDEM_SLURM_PORT" ] || fail "no two free consecutive TCP ports found for slurmctld/slurmd"

cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if [ $rc -ne 0 ] && [ -d "$LFDEM_SLURM_DIR/log" ]; then
    for f in "$LFDEM_SLURM_DIR"/log/*.log; do echo "---- tail of $f" >&2; tail -n 20 "$f" >&2; done
    for f in "$WORK"/slurm/slurm/*.out; do [ -f "$f" ] && { echo "---- $f" >&2; tail -n 20 "$f" >&2; }; done
  fi
  "$SL" stop >/dev/null 2>&1 || echo "sweep_slurm: stopping the cluster failed (state in $LFDEM_SLURM_DIR)" >&2
  if [ $rc -eq 0 ]; then rm -rf "$LFDEM_SLURM_DIR"; else echo "sweep_slurm: cluster state kept in $LFDEM_SLURM_DIR" >&2; fi
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
# A SIGKILL (e.g. a ctest timeout) runs no trap: a watcher outside this process group stops the
# cluster once this script has gone.
setsid bash -c 'while kill -0 "$1" 2>/dev/null; do sleep 2; done; "$2" stop' watcher $$ "$SL" \
  </dev/null >/dev/null 2>&1 &

step "start the local cluster (state $LFDEM_SLURM_DIR, ports $LFDEM_SLURM_PORT-$((LFDEM_SLURM_PORT + 1)))"
"$SL" start

# A tiny 4-point sweep: the quick scene with 40 particles to strain 0.2 (a second or two per point),
# checkpoints every 0.01 (the requeued task below continues from one).
cat > "$WORK/sweep.toml" <<EOF
base = "$SRC/scenes/quick.toml"
[set]
"system.N" = 40
"output.data_every" = 0.005
"output.frame_every" = 0.01
"output.checkpoint_every" = 0.01
[axes]
"system.phi" = [0.60, 0.65]
"control.value" = [5.0, 10.0]
[run]
strain = 0.2
[analysis]
from_strain = 0.1
EOF

step "local sweep: lfdem sweep sweep.toml -d local -j 2 --threads 1"
"$LFDEM" sweep "$WORK/sweep.toml" -d "$WORK/local" -j 2 --threads 1 -q \
  || fail "local sweep exited with $?"

step "Slurm sweep: lfdem sweep sweep.toml -d slurm --slurm --submit --partition debug --time 00:10:00 --max-running 2"
out=$(cd "$WORK" && "$LFDEM" sweep "$WORK/sweep.toml" -d "$WORK/slurm" --slurm --submit \
        --partition debug --time 00:10:00 --max-running 2 2>&1) || fail "lfdem sweep --slurm --submit exited with $?: $out"
echo "$out"
job=$(echo "$out" | sed -n 's/^[Ss]ubmitted batch job \([0-9][0-9]*\).*/\1/p' | tail -1)
[ -n "$job" ] || fail "no 'Submitted batch job ID' line in the output of lfdem sweep --slurm --submit"
sb=$WORK/slurm/slurm/sweep.sbatch
[ -f "$sb" ] || fail "$sb not written"
grep -q '^#SBATCH --array=0-3%2' "$sb" || fail "$sb: no '#SBATCH --array=0-3%2' line (4 unfinished points, at most 2 running)"
grep -q '^#SBATCH --requeue' "$sb" || fail "$sb: no '#SBATCH --requeue' line"
grep -q '^#SBATCH --partition=debug' "$sb" || fail "$sb: no '#SBATCH --partition=debug' line"
grep -q '^#SBATCH --time=00:10:00' "$sb" || fail "$sb: no '#SBATCH --time=00:10:00' line"

# Requeue array task 0 while its point runs, once the point has written its first checkpoint:
# Slurm kills the task and starts it again; the point must continue from its checkpoint.
# Task 0 runs the first state point (`lfdem sweep --list`: index 0) of this fresh sweep.
name0=$("$LFDEM" sweep "$WORK/sweep.toml" -d "$WORK/slurm" --list | awk 'NR == 1 { print $2 }')
[ -n "$name0" ] || fail "lfdem sweep --list printed no state point"
p0=$WORK/slurm/points/$name0
step "job $job: requeue task ${job}_0 (point $name0) once it runs and has a checkpoint"
requeued=0
for i in $(seq 1 6000); do
  if [ -f "$p0/traj.ckpt.h5" ] && ! grep -qs "^state = .done" "$p0/status.toml"; then
    [ "$(squeue -h -j "${job}_0" -o %T 2>/dev/null || true)" = RUNNING ] && scontrol requeue "${job}_0" && requeued=1
    break
  fi
  # every second: stop looking once the task left the queue
  if [ $((i % 20)) -eq 0 ] && [ -z "$(squeue -h -j "${job}_0" -o %T 2>/dev/null || true)" ]; then break; fi
  sleep 0.05
done
if [ $requeued -eq 1 ]; then step "requeued ${job}_0 while point $name0 ran"
else step "NOTE: task ${job}_0 finished before it could be requeued (requeue not exercised this time)"; fi

step "wait for job $job"
"$SL" wait "$job" 600 || fail "job $job did not complete every array task with exit code 0 (scripts/slurm-local.sh wait: $?)"
if [ $requeued -eq 1 ]; then
  restarts=$(scontrol -o show job "${job}_0" | sed -n 's/.* Restarts=\([0-9]*\).*/\1/p')
  [ "${restarts:-0}" -ge 1 ] || fail "task ${job}_0 was requeued but slurmctld reports Restarts=${restarts:-?}"
  step "task ${job}_0 ran $((restarts + 1)) times; point $name0's log:"
  grep -E '^(== |done: )' "$p0/log.txt" || true
fi

step "collect both sweeps"
"$LFDEM" sweep collect "$WORK/local" || fail "lfdem sweep collect $WORK/local exited with $?"
"$LFDEM" sweep collect "$WORK/slurm" || fail "lfdem sweep collect $WORK/slurm exited with $?"
for d in local slurm; do [ -s "$WORK/$d/sweep.csv" ] || fail "$WORK/$d/sweep.csv not written"; done

step "compare local and Slurm sweeps"
"$PY" "$SRC/tests/slurm/compare_sweeps.py" "$WORK/local" "$WORK/slurm" \
  || fail "the Slurm sweep differs from the local sweep"
step "PASS"
