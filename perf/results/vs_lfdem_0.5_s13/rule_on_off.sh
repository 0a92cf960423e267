#!/bin/bash
# Ours alone, the cg_rate_error rule on (the default) and off (cg_rate_error = 0), alternated,
# 1 thread, in the minutes after ../vs_lfdem_0.5/run.sh: rule_on_off.csv.
#   rule_on_off.sh LFDEM WORKDIR      (WORKDIR: run.sh's, with its F_w*/ours.toml)
L=$(readlink -f "$1") W=$(readlink -f "$2")
echo "state,setting,rep,wall_s,steps,ms_per_step,cg_it_per_step,tol"
for st in F_w500b F_w500c F_w500a F_w2000; do
  cd "$W/$st"
  reps=2
  for r in $(seq $reps); do
    for set in "default" "off"; do
      extra=""; [ $set = off ] && extra="--set solver.cg_rate_error=0"
      t0=$(date +%s.%N)
      env -i PATH=/usr/bin:/bin OMP_NUM_THREADS=1 $L run ours.toml -o onoff.h5 --force $extra 2> onoff.log > /dev/null
      t1=$(date +%s.%N)
      steps=$(sed -n 's/^done: .* wall, \([0-9]*\) steps.*/\1/p' onoff.log)
      ms=$(sed -n 's/.* = \([0-9.e+-]*\) ms\/step.*/\1/p' onoff.log)
      cg=$(sed -n 's/.*CG \([0-9.]*\) it\/step.*/\1/p' onoff.log)
      tol=$(sed -n 's/.*it\/step at tolerance \([^(;]*\).*/\1/p' onoff.log | sed 's/,/;/g')
      echo "$st,$set,$r,$(echo "$t1 - $t0" | bc),$steps,$ms,$cg,$tol"
    done
  done
done
