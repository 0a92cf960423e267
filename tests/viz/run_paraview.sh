#!/usr/bin/env bash
# viz_paraview: pvbatch (Debian paraview + python3-paraview) on check_paraview.py under a
# virtual X server (xvfb-run, Debian xvfb): Debian's ParaView renders through GLX only, and
# `pvbatch --force-offscreen-rendering` without an X server aborts.
#   run_paraview.sh DIR
set -uo pipefail
DIR=$1
HERE=$(cd "$(dirname "$0")" && pwd)
for t in pvbatch xvfb-run; do
  command -v $t >/dev/null || { echo "run_paraview.sh: FAIL: $t not found (Debian paraview, python3-paraview, xvfb; scripts/setup.sh installs them)" >&2; exit 1; }
done
# Debian's pvbatch 5.11 now and then fails to open the (running) virtual display at start-up
# ("bad X server connection", before any check ran; about 1 start in 5 here, seen with
# xvfb-run and with a plain Xvfb): that start-up failure, and only that, is retried.
for attempt in 1 2 3 4 5 6; do
  env -i PATH=/usr/bin:/bin HOME="$DIR" xvfb-run -a -s "-screen 0 1024x768x24" \
    pvbatch "$HERE/check_paraview.py" "$DIR" > "$DIR/paraview.log" 2>&1
  rc=$?
  if grep -q "bad X server connection" "$DIR/paraview.log" && ! grep -q "^ok \|^FAIL " "$DIR/paraview.log"; then
    echo "run_paraview.sh: attempt $attempt: pvbatch could not open the virtual display; retrying" >&2
    sleep 1
    continue
  fi
  break
done
grep -v "^ *$" "$DIR/paraview.log" | grep -v "^[0-9 ]*0x" | tail -40
grep -q "^check_paraview.py: all checks passed" "$DIR/paraview.log" || { echo "run_paraview.sh: FAIL (pvbatch rc $rc)" >&2; exit 1; }
exit 0
