#!/bin/bash
# The script that made this folder's CSVs (session 15): LF_DEM vs ours on 1 and 2 threads,
# windows of 0.5 strain from the four steady-state frames of ../vs_lfdem_0.5_s14 (README.md
# there: our own runs of perf/bias/base-n500.toml sheared from generated packings), every state
# through perf/vs_lfdem.sh, then each of our runs' summary line by line (logs_<PASS>.csv).
#   PASS=a run.sh LFDEM_BIN LFDEM_KOKKOS WORKDIR [NAME ...]   # 3 rotating rounds at N = 500, 2 at N = 2000
# PASS names the CSVs (S_<state>_<PASS>.csv, logs_<PASS>.csv; default a).
# WORKDIR holds the four configurations and params_05.txt (perf/lfdem_seed_params.txt with
# time_end = 0.5h). NAMEs: only those runs; default all. Nothing else should run meanwhile.
# OUT=DIR writes the CSVs there instead (session 16's ../vs_lfdem_0.5_s16/ was made so);
# N2000_REPS=3 runs 3 rounds at N = 2000 (session 18's ../vs_lfdem_0.5_s18/).
set -u
ROOT=$(cd "$(dirname "$0")/../../.." && pwd)
HERE=$(readlink -f "${OUT:-$(dirname "$0")}")
LF=$(readlink -f "$1") O=$(readlink -f "$2") W=$3
shift 3
ONLY=" $* "
P=${PASS:-a}
V=$ROOT/perf/vs_lfdem.sh
cd "$W"
run() {  # name conf control reps
  [ "$ONLY" != "  " ] && [[ "$ONLY" != *" $1 "* ]] && return
  echo "=== $1 window 0.5 $(date +%T)"
  bash "$V" "$LF" "$2" params_05.txt "$3" "$4" "$W/$1" "$O" 2>&1
  cp "$W/$1/runs.csv" "$HERE/$1_$P.csv"
  /usr/bin/python3 - "$W/$1" "$1" >> "$HERE/logs_$P.csv" <<'PY'
import glob, os, re, sys
d, name = sys.argv[1], sys.argv[2]
for f in sorted(glob.glob(os.path.join(d, "ours.t*.r*.log"))):
    t, r = re.search(r"ours\.t(\d+)\.r(\d+)\.log", f).groups()
    s = open(f).read()
    g = lambda p, k=1: (m.group(k) if (m := re.search(p, s)) else "")
    print(",".join([name, t, r, g(r"in ([\d.]+)s wall"), g(r"wall, (\d+) steps"), g(r"time in step\(\): ([\d.]+) s"),
                    g(r"= ([\d.]+) ms/step"), g(r"CG ([\d.]+) it/step"), g(r"rate-independent column ([\d.]+)"),
                    g(r"rate-proportional ([\d.]+)"), g(r"written rows: ([\d.]+) s"), g(r"mean eta_r over strain >= 0 \(\[run\]\.sample_from\): ([\d.]+)")]))
PY
}
[ -f "$HERE/logs_$P.csv" ] || echo "state,threads,rep,wall_s,steps,step_s,ms_per_step,cg_it_per_step,cg_it_ri,cg_it_rp,stress_parts_s,eta_r" > "$HERE/logs_$P.csv"
run S_w500_070 D2N500VF0.70_s1.dat "-s 1r" 3
run S_w500_072 D2N500VF0.72_s10.dat "-s 10r" 3
run S_w500_076 D2N500VF0.76_s100.dat "-s 100r" 3
run S_w2000_074 D2N2000VF0.74_s100.dat "-s 100r" "${N2000_REPS:-2}"
echo "=== end $(date +%T)"
