#!/usr/bin/env bash
# The first GPU run, as one script that runs as it is on the GPU machine, in a copy of
# the working tree, and always finishes within its budget (default 420 s):
#   scripts/gpu-check.sh OUTDIR            CUDA binaries of scripts/build-gpu.sh (build-gpu/carry)
#   scripts/gpu-check.sh --cpu OUTDIR      dry run on a CPU machine with an OpenMP build (build/),
#                                          small sizes and the [backend] tests only
# Steps (in the order of LFDEM_GPU_STEPS, default probe,traj,scaling,tests), each with its own
# timeout, cut to what is left of the budget (a step that would get under 5 s is skipped and
# says so):
#   probe       OS release, glibc, CPU/memory, nvidia-smi, ldd of the binaries, cuobjdump listing
#   traj        perf/bench_trajectory: default space vs Serial over 100 steps (2D block Jacobi on
#               both, 2D "auto", 3D predictor-corrector block Jacobi), pass = 1e-10
#   scaling     perf/bench_scaling one size per process (2D N = 1e4, 1e5, 1e6; 3D N = 1e4, 1e5),
#               with the Kokkos Tools library kp_copy_counter counting deep-copy bytes per step
#   tests       lfdem_tests (all but the hidden [.long] ones; --cpu: "[backend]"), JUnit + console
#   summary     (always) perf/summarize_gpu.py: one table of steps/s, phases, CG iterations,
#               memory per particle, apply vs STREAM triad, host<->device bytes per step
# OUTDIR receives at most 5 files (the device tool brings back 8): summary.txt, probe.txt,
# tests.log, gpu-check.tar.gz (every CSV and log of the run; refreshed after each step, so a run
# cut short still leaves what it had), steps.csv (step, rc, seconds, note).
# Environment: LFDEM_CARRY (default build-gpu/carry), LFDEM_CPU_BUILD (default build),
# LFDEM_GPU_BUDGET (seconds, default 420), LFDEM_GPU_STEPS, LFDEM_GPU_TESTS (Catch2 test spec),
# LFDEM_GPU_TESTS_CAP (seconds, default 200), LFDEM_GPU_CASES (scaling cases
# "dim:N:steps:reps:timeout ..."), OMP_NUM_THREADS (default 4; --cpu 2).
# A rerun of a part, e.g.: LFDEM_GPU_STEPS=probe,tests LFDEM_GPU_BUDGET=200 scripts/gpu-check.sh OUT
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
MODE=gpu
if [ "${1:-}" = "--cpu" ]; then MODE=cpu; shift; fi
OUT=${1:?usage: scripts/gpu-check.sh [--cpu] OUTDIR}
mkdir -p "$OUT" || { echo "gpu-check.sh: cannot create $OUT" >&2; exit 2; }
OUT=$(cd "$OUT" && pwd)
T0=$(date +%s)
BUDGET=${LFDEM_GPU_BUDGET:-420}
W=$(mktemp -d /tmp/gpu-check.XXXXXX)

if [ $MODE = gpu ]; then
  C=${LFDEM_CARRY:-$ROOT/build-gpu/carry}
  if [ -f "$C/carry.tar.gz" ]; then  # scripts/build-gpu.sh packs bin/ lib/ shared/ (gzip)
    mkdir -p "$W/carry" && tar xzf "$C/carry.tar.gz" -C "$W/carry" \
      || echo "gpu-check.sh: cannot unpack $C/carry.tar.gz" >&2
    C=$W/carry
  fi
  BIN=$C/bin LIB=$C/lib SHARED=$C/shared
  chmod +x "$BIN"/* 2>/dev/null  # in case the copy lost the mode bits
  LFDEM=$BIN/lfdem TESTS=$BIN/lfdem_tests BENCH=$BIN/bench_scaling TRAJ=$BIN/bench_trajectory KP=$BIN/libkp_copy_counter.so
  TEST_SPEC=${LFDEM_GPU_TESTS:-}
  CASES=${LFDEM_GPU_CASES:-"2:10000:10:20:45 2:100000:10:20:70 2:1000000:5:10:150 3:10000:10:20:50 3:100000:5:10:110"}
  TRAJ_N=500 TRAJ_N3=500
  export OMP_NUM_THREADS=${OMP_NUM_THREADS:-4}
else
  BLD=${LFDEM_CPU_BUILD:-$ROOT/build}
  LIB="" SHARED=${LFDEM_SHARED_DIR:-$ROOT/../shared}
  LFDEM=$BLD/lfdem TESTS=$BLD/tests/lfdem_tests BENCH=$BLD/perf/bench_scaling TRAJ=$BLD/perf/bench_trajectory
  KP=$BLD/perf/libkp_copy_counter.so
  TEST_SPEC=${LFDEM_GPU_TESTS:-"[backend]"}
  CASES=${LFDEM_GPU_CASES:-"2:500:3:4:60 2:2000:3:4:60 3:500:3:4:60"}
  TRAJ_N=200 TRAJ_N3=100
  export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2}
fi
export OMP_PROC_BIND=${OMP_PROC_BIND:-false}
export LD_LIBRARY_PATH=${LIB}${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
export LFDEM_TEST_SHARED_DIR=$SHARED LFDEM_TEST_SOURCE_DIR=$ROOT LFDEM_TEST_BINARY=$LFDEM LFDEM_TEST_KP_LIB=$KP
export PYTHONUNBUFFERED=1
STEPS=${LFDEM_GPU_STEPS:-probe,traj,scaling,tests}
TESTS_CAP=${LFDEM_GPU_TESTS_CAP:-200}
PY=python3
[ -x /usr/bin/python3 ] && [ $MODE = cpu ] && PY=/usr/bin/python3

echo "step,rc,seconds,note" > "$W/steps.csv"
elapsed() { echo $(( $(date +%s) - T0 )); }
# seconds a step may take: its cap, cut to what is left of the budget (minus 15 s for the summary)
allow() { local left=$(( BUDGET - $(elapsed) - 15 )); [ "$1" -lt "$left" ] && echo "$1" || echo "$left"; }
pack() {
  cp "$W/steps.csv" "$OUT/steps.csv" 2>/dev/null
  [ -f "$W/probe.txt" ] && cp "$W/probe.txt" "$OUT/probe.txt"
  [ -f "$W/tests.log" ] && cp "$W/tests.log" "$OUT/tests.log"
  tar czf "$OUT/gpu-check.tar.gz.tmp" --exclude=./carry -C "$W" . 2>/dev/null && mv "$OUT/gpu-check.tar.gz.tmp" "$OUT/gpu-check.tar.gz"
}
# run NAME CAP CMD...: CMD under `timeout`, stdout+stderr to $W/NAME.log, one line in steps.csv
run() {
  local name=$1 cap=$2; shift 2
  local t; t=$(allow "$cap")
  if [ "$t" -lt 5 ]; then
    echo "$name,skipped,0,budget spent" >> "$W/steps.csv"; echo "== $name: skipped (budget spent)"; return 0
  fi
  echo "== $name (timeout ${t}s): $*"
  local s=$(date +%s)
  timeout -k 5 "$t" "$@" > "$W/$name.log" 2>&1
  local rc=$?
  local d=$(( $(date +%s) - s ))
  local note=""
  [ $rc -eq 124 ] || [ $rc -eq 137 ] && note="timed out after ${t}s"
  echo "$name,$rc,$d,$note" >> "$W/steps.csv"
  echo "   rc $rc in ${d}s ${note}"
  tail -n 3 "$W/$name.log" | sed 's/^/   | /'
  pack
  return 0
}

# --- probe ----------------------------------------------------------------------------------
probe() {
  echo "## mode $MODE, $(date -u +%Y-%m-%dT%H:%M:%SZ), root $ROOT"
  echo "## os-release"; cat /etc/os-release 2>&1 | head -5
  echo "## uname"; uname -srm
  echo "## glibc"; ldd --version 2>&1 | head -1
  echo "## cpu / memory"; nproc; grep -m1 'model name' /proc/cpuinfo; free -g | head -2
  echo "## nvidia-smi"
  if command -v nvidia-smi >/dev/null; then
    timeout 10 nvidia-smi 2>&1 | head -25
    timeout 5 nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm,clocks.max.mem --format=csv 2>&1
  else echo "(no nvidia-smi)"; fi
  echo "## nvcc / cuobjdump"; command -v nvcc && nvcc --version 2>&1 | tail -2 | head -1
  if command -v cuobjdump >/dev/null; then
    echo "cuobjdump --list-elf --list-ptx $TESTS (entries per arch):"
    timeout 10 cuobjdump --list-elf --list-ptx "$TESTS" 2>&1 | grep -o 'sm_[0-9a]*\|compute_[0-9a]*' | sort | uniq -c
  else echo "(no cuobjdump)"; fi
  [ -f "$ROOT/scripts/fatbin_list.py" ] && { echo "fatbin_list.py $TESTS:"; timeout 10 $PY "$ROOT/scripts/fatbin_list.py" "$TESTS" 2>&1; }
  for b in "$LFDEM" "$TESTS" "$BENCH" "$TRAJ" "$KP"; do
    echo "## ldd $(basename "$b") (LD_LIBRARY_PATH=$LD_LIBRARY_PATH)"; ls -la "$b" 2>&1; ldd "$b" 2>&1
  done
  echo "## python3"; timeout 5 $PY -c 'import sys; print(sys.version.split()[0])' 2>&1
  [ -f "$C/BUILD-INFO.txt" ] 2>/dev/null && { echo "## BUILD-INFO.txt"; head -3 "$C/BUILD-INFO.txt"; }
  echo "## missing"; for b in "$LFDEM" "$TESTS" "$BENCH" "$TRAJ" "$KP"; do [ -e "$b" ] || echo "missing: $b"; done
  true
}
do_probe() {
  echo "== probe"
  local s=$(date +%s)
  timeout -k 2 20 bash -c "$(declare -f probe); $(declare -p MODE ROOT TESTS LFDEM BENCH TRAJ KP PY 2>/dev/null); C='${C:-}'; probe" > "$W/probe.txt" 2>&1
  echo "probe,$?,$(( $(date +%s) - s )),"  >> "$W/steps.csv"
  grep -A3 "^## nvidia-smi" "$W/probe.txt" | tail -3
  grep "^missing:" "$W/probe.txt" && echo "gpu-check.sh: binaries missing (scripts/build-gpu.sh on the CPU machine, then carry build-gpu/carry)"
  pack
}

# --- tests ----------------------------------------------------------------------------------
# Catch2: console to tests.log, JUnit to tests-junit.xml, per-test durations
do_tests() {
  local spec=(); [ -n "$TEST_SPEC" ] && spec=("$TEST_SPEC")
  run tests "$TESTS_CAP" "$TESTS" "${spec[@]}" --durations yes --colour-mode none --reporter console \
      --reporter "junit::out=$W/tests-junit.xml"
  grep -E "^(test cases|All tests passed)" "$W/tests.log" 2>/dev/null | tail -2 | sed 's/^/   /'
  # A crash (signal) or a timeout ends the whole suite: then each test case that did not finish
  # (no "<seconds> s: <name>" line of --durations in tests.log) in its own process (60 s each)
  # for what is left of the budget, into tests-per-case.csv (name, rc, seconds).
  local rc; rc=$(awk -F, '$1 == "tests" {print $2}' "$W/steps.csv" | tail -1)
  if [ -n "$rc" ] && [ "$rc" != skipped ] && [ "$rc" -ge 124 ]; then
    echo "== tests crashed or timed out (rc $rc): one process per test case"
    "$TESTS" "${spec[@]}" --list-tests --verbosity quiet > "$W/tests-names.txt" 2>/dev/null
    grep -E '^[0-9]+\.[0-9]+ s: ' "$W/tests.log" | sed -E 's/^[0-9.]+ s: //' > "$W/tests-finished.txt"
    echo "name,rc,seconds" > "$W/tests-per-case.csv"
    local name t s0 r
    while IFS= read -r name; do
      [ -n "$name" ] || continue
      grep -Fxq -- "$name" "$W/tests-finished.txt" && continue
      t=$(allow 60); [ "$t" -lt 5 ] && { echo "\"$name\",skipped,0" >> "$W/tests-per-case.csv"; continue; }
      s0=$(date +%s)
      # Catch2 test spec: escape its special characters in the name
      timeout -k 3 "$t" "$TESTS" "$(printf '%s' "$name" | sed 's/[][,*\\]/\\&/g')" --colour-mode none \
          < /dev/null >> "$W/tests-per-case.log" 2>&1
      r=$?
      echo "\"$name\",$r,$(( $(date +%s) - s0 ))" >> "$W/tests-per-case.csv"
    done < "$W/tests-names.txt"
    echo "   per case: $(awk -F, 'NR > 1 {n[$(NF-1)]++} END {for (k in n) printf "rc %s: %d  ", k, n[k]}' "$W/tests-per-case.csv")"
    pack
  fi
}

# --- trajectories: default space vs Serial ------------------------------------------------------
do_traj() {
  run traj_2d_bj 40 "$TRAJ" --dim 2 --N $TRAJ_N --steps 100 --precond block_jacobi --csv "$W/trajectory_2d_block_jacobi.csv"
  run traj_2d_auto 40 "$TRAJ" --dim 2 --N $TRAJ_N --steps 100 --precond auto --csv "$W/trajectory_2d_auto.csv"
  run traj_3d_bj 60 "$TRAJ" --dim 3 --N $TRAJ_N3 --steps 100 --integrator pc --precond block_jacobi \
      --csv "$W/trajectory_3d_pc_block_jacobi.csv"
}

# --- scaling, one size per process, deep copies counted -------------------------------------------
do_scaling() {
  local c dim n steps reps cap sz
  for c in $CASES; do
    IFS=: read -r dim n steps reps cap <<< "$c"
    if [ "$dim" = 2 ]; then sz=(--sizes2d "$n" --sizes3d none); else sz=(--sizes2d none --sizes3d "$n"); fi
    run "scaling_${dim}d_$n" "$cap" env KOKKOS_PROFILE_LIBRARY="$KP" KOKKOS_TOOLS_LIBS="$KP" \
        LFDEM_KP_CSV="$W/copies_${dim}d_$n.csv" \
        "$BENCH" "${sz[@]}" --steps "$steps" --reps "$reps" --csv "$W/scaling_${dim}d_$n.csv"
  done
}

for st in ${STEPS//,/ }; do
  case "$st" in
    probe) do_probe ;; tests) do_tests ;; traj) do_traj ;; scaling) do_scaling ;;
    *) echo "gpu-check.sh: unknown step '$st' in LFDEM_GPU_STEPS (probe, tests, traj, scaling)" >&2
       echo "$st,unknown,0,not a step" >> "$W/steps.csv" ;;
  esac
done

# --- summary ----------------------------------------------------------------------------------
{
  echo "# gpu-check.sh ($MODE) $(date -u +%Y-%m-%dT%H:%M:%SZ), $(elapsed) s of budget $BUDGET s"
  grep -m1 -A1 "memory.total" "$W/probe.txt" 2>/dev/null | tail -1
  echo "## steps (step, rc, seconds, note)"; cat "$W/steps.csv"
  echo "## tests"; grep -E "^(test cases|assertions|All tests passed)" "$W/tests.log" 2>/dev/null | tail -3
  grep -B2 -A12 "FAILED:" "$W/tests.log" 2>/dev/null | head -80
  echo "## trajectories"; for f in "$W"/traj_*.log; do [ -f "$f" ] && { echo "$(basename "$f" .log): $(grep -E '^# (PASS|FAIL)' "$f" || echo 'no verdict (see log)')"; }; done
  echo "## scaling"
  timeout 20 $PY "$ROOT/perf/summarize_gpu.py" "$W" 2>&1
} > "$W/summary.txt" 2>&1
pack
cp "$W/summary.txt" "$OUT/summary.txt"
cat "$W/summary.txt"
echo "gpu-check.sh: done in $(elapsed) s; files in $OUT: $(ls "$OUT" | tr '\n' ' ')"
rm -rf "$W"
