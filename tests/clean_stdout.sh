#!/bin/bash
# Runs `lfdem` as a user does, with a scrubbed environment (no OMP_* / KOKKOS_* variables), and
# checks that stdout holds only the command's machine-readable output:
#   rigidity CASE --json  -> valid JSON (python3 -m json.tool), for every CASE given
#   scene --print         -> valid TOML (python3 tomllib)
#   convert CONF OUT.h5   -> nothing on stdout
#   convert PARAMS SCENE.toml -s 5r (no --config) -> nothing on stdout, the fallback noted on stderr
# usage: clean_stdout.sh LFDEM_BINARY SCRATCH_DIR CASE...
set -u -o pipefail
bin=$1; scratch=$2; shift 2
PY=/usr/bin/python3
fail=0
run() { env -i PATH=/usr/bin:/bin "$bin" "$@"; }
for c in "$@"; do
  if [ ! -f "$c" ]; then echo "FAIL: no such case file $c"; fail=1; continue; fi
  if ! run rigidity "$c" --json | $PY -m json.tool > /dev/null; then
    echo "FAIL: lfdem rigidity $c --json: stdout is not valid JSON:"; run rigidity "$c" --json | head -5
    fail=1
  else
    echo "ok: lfdem rigidity $c --json | python3 -m json.tool"
  fi
done
if ! run scene --print | $PY -c 'import sys, tomllib; tomllib.load(sys.stdin.buffer)'; then
  echo "FAIL: lfdem scene --print: stdout is not valid TOML"; fail=1
else
  echo "ok: lfdem scene --print | tomllib"
fi
mkdir -p "$scratch"
rm -f "$scratch/clean_stdout.dat" "$scratch/clean_stdout.h5"
printf '# np1 np2 vf lx ly lz vf1 vf2 disp\n# 2 0 0.1 10 0 10 0.1 0 0\n2 0 3 1\n5 0 3 1\n' > "$scratch/clean_stdout.dat"
out=$(run convert "$scratch/clean_stdout.dat" "$scratch/clean_stdout.h5" 2> /dev/null)
rc=$?
if [ $rc -ne 0 ] || [ -n "$out" ]; then
  echo "FAIL: lfdem convert (rc $rc) wrote to stdout: $out"; fail=1
else
  echo "ok: lfdem convert writes nothing on stdout"
fi
# a scene without --config: stdout empty, stderr says it falls back to the generated system
printf 'kn = 5000r;\nlubrication_model = tangential;\n' > "$scratch/clean_stdout_params.txt"
rm -f "$scratch/clean_stdout.toml"
out=$(run convert "$scratch/clean_stdout_params.txt" "$scratch/clean_stdout.toml" -s 5r 2> "$scratch/clean_stdout.err")
rc=$?
if [ $rc -ne 0 ] || [ -n "$out" ] || ! grep -q "falls back to the generated system" "$scratch/clean_stdout.err"; then
  echo "FAIL: lfdem convert PARAMS SCENE -s 5r (rc $rc): stdout '$out', stderr:"; cat "$scratch/clean_stdout.err"; fail=1
else
  echo "ok: lfdem convert without --config notes the generated system on stderr"
fi
exit $fail
