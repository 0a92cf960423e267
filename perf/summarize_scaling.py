#!/usr/bin/env python3
"""Summarise repeated bench_scaling runs (CSV files) per (dim, N, threads).

    /usr/bin/python3 perf/summarize_scaling.py [--sizes 2:32000,2:128000,3:32000] FILE.csv ...

Default cases: every (dim, N) with N >= 32000 found in the files (the apply/STREAM target's range).

Prints, per case: number of runs, the apply / STREAM ratio (median, min-max, how many >= 0.5),
the whole-step time (best, median), and the 2-thread speed-up from best and from median step
times. Runs with 1 and 2 threads alternate in time on a shared machine, so best-of is the
machine's capability and the median shows the spread.
"""
import csv
import statistics as st
import sys


def main(argv):
    sizes = None
    files = []
    i = 0
    while i < len(argv):
        if argv[i] == "--sizes":
            sizes = [tuple(s.split(":")) for s in argv[i + 1].split(",")]
            i += 2
        else:
            files.append(argv[i])
            i += 1
    if not files:
        print(__doc__)
        return 2
    if sizes is None:
        found = set()
        for f in files:
            for r in csv.DictReader(open(f)):
                if int(r["N"]) >= 32000:
                    found.add((r["dim"], r["N"]))
        sizes = sorted(found, key=lambda k: (int(k[0]), int(k[1])))
    rows = {}
    for f in files:
        for r in csv.DictReader(open(f)):
            k = (r["dim"], r["N"])
            if k in sizes:
                rows.setdefault((k, r["threads"]), []).append(
                    (float(r["apply_over_stream"]), 1e3 * float(r["step_s"]), float(r["stream_triad_GBps"])))
    print("| case | threads | runs | apply / STREAM: median (min-max) | >= 0.5 | step [ms]: best, median |")
    print("|---|---|---|---|---|---|")
    allr = []
    for k in sizes:
        for t in ("1", "2"):
            v = rows.get((k, t), [])
            if not v:
                continue
            ra = [x[0] for x in v]
            sp = [x[1] for x in v]
            allr += ra
            print("| %sD %s | %s | %d | %.2f (%.2f-%.2f) | %d of %d | %.3g, %.3g |" % (
                k[0], k[1], t, len(v), st.median(ra), min(ra), max(ra), sum(x >= 0.5 for x in ra), len(ra),
                min(sp), st.median(sp)))
    if allr:
        print("all: %d measurements, %d >= 0.5, median %.2f, min %.2f" % (
            len(allr), sum(x >= 0.5 for x in allr), st.median(allr), min(allr)))
    for k in sizes:
        a = [x[1] for x in rows.get((k, "1"), [])]
        b = [x[1] for x in rows.get((k, "2"), [])]
        if a and b:
            print("speed-up %sD %s: best/best %.2f, median/median %.2f" % (
                k[0], k[1], min(a) / min(b), st.median(a) / st.median(b)))
    s = [x[2] for v in rows.values() for x in v]
    if s:
        print("in-run triad: %.0f-%.0f GB/s" % (min(s), max(s)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
