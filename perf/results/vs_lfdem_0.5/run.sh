#!/bin/bash
# session 10: steady-state windows of 0.5 strain (issue 16), LF_DEM vs ours 1 and 2 threads, sweeps paused
LF=/tmp/lfdem-scratch/LF_DEM/LF_DEM
V=/work/main/perf/vs_lfdem.sh
O=/root/lfdem-runs/bin/lfdem-s10d
cd /tmp/vs
stop() { for p in $(pgrep -f "/root/lfdem-runs/bin/lfdem-s10 "); do kill -STOP $p; done; }
cont() { for p in $(pgrep -f "/root/lfdem-runs/bin/lfdem-s10 "); do kill -CONT $p; done; }
trap cont EXIT
stop
echo "=== N500 phi0.72 s10 window 0.5 $(date +%T)"; bash $V $LF D2N500VF0.72Bidi1.4_0.5Seed_2.dat params_05.txt "-s 10r" 3 /tmp/vs/F_w500b $O 2>&1
stop
echo "=== N500 phi0.70 s1 window 0.5 $(date +%T)"; bash $V $LF D2N500VF0.70_s1_f150.dat params_05.txt "-s 1r" 3 /tmp/vs/F_w500c $O 2>&1
stop
echo "=== N500 phi0.76 s100 window 0.5 $(date +%T)"; bash $V $LF D2N500VF0.76Bidi1.4_0.5Seed_1.dat params_05.txt "-s 100r" 3 /tmp/vs/F_w500a $O 2>&1
stop
echo "=== N2000 phi0.74 s100 window 0.5 $(date +%T)"; bash $V $LF D2N2000VF0.74Bidi1.4_0.5Seed_1.dat seed_params_05.txt "-s 100r" 2 /tmp/vs/F_w2000 $O 2>&1
stop
echo "=== N500 phi0.70 s1 strict dt rule $(date +%T)"; OURS_SET="--set integration.dt_slide_lag=false" bash $V $LF D2N500VF0.70_s1_f150.dat params_05.txt "-s 1r" 2 /tmp/vs/F_w500c_strict $O 2>&1
echo "=== end $(date +%T)"
