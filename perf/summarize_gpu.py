#!/usr/bin/env python3
"""Summarise a scripts/gpu-check.sh run: one line per bench_scaling case, with the host<->device
bytes that the Kokkos Tools library kp_copy_counter counted per step, and the trajectory checks.

    python3 perf/summarize_gpu.py DIR      (DIR holds scaling_*.csv, copies_*.csv, trajectory_*.csv)

Columns: dim, N, backend, steps/s, ms/step, CG iterations per step (both stress-control columns),
the step's phases in % (nl = neighbour list, frc = forces, R = resistance build, ic0 = IC(0)
factorisation, cg = solve, str = stresses, oth = the rest), operator apply GB/s, STREAM triad
GB/s, apply/triad, bytes per particle, and per step: deep copies between different memory spaces,
their bytes, and the largest single one ("-" where no copy file was written). Copies inside
Kokkos made without deep_copy (a parallel_reduce's result to a host scalar) are not counted.
"""
import csv
import glob
import os
import sys


def copies(path):
    """(copies per step, bytes per step, largest copy) between different spaces in region lfdem::step"""
    if not os.path.exists(path):
        return None
    n = b = mx = 0
    entries = 0
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["kind"] != "copy" or r["region"] != "lfdem::step":
                continue
            entries = max(entries, int(r["entries"]))
            if r["dst_space"] and r["dst_space"] != r["src_space"]:
                n += int(r["copies"])
                b += int(r["bytes"])
                mx = max(mx, int(r["max_bytes"]))
    if entries == 0:
        return None
    return n / entries, b / entries, mx


def main(argv):
    if not argv:
        print(__doc__)
        return 2
    d = argv[0]
    rows = []
    for path in glob.glob(os.path.join(d, "scaling_*.csv")):
        with open(path) as f:
            for r in csv.DictReader(f):
                r["_copies"] = copies(path.replace("scaling_", "copies_"))
                rows.append(r)
    rows.sort(key=lambda r: (int(r["dim"]), int(r["N"])))
    print("%3s %8s %-7s %8s %9s %7s | %4s %4s %4s %4s %4s %4s %4s | %7s %7s %5s %7s | %6s %9s %8s  %s" % (
        "dim", "N", "backend", "steps/s", "ms/step", "cg/step", "nl", "frc", "R", "ic0", "cg", "str", "oth",
        "applyGB", "triadGB", "ratio", "B/part", "cp/st", "B/step", "maxcopy", "note"))
    for r in rows:
        f = lambda k: float(r.get(k) or 0)
        ph = [f("phase_neighbor_s"), f("phase_forces_s"), f("phase_resistance_s"), f("phase_ic0_factor_s"),
              f("phase_cg_s"), f("phase_stress_s"), f("phase_other_s")]
        tot = sum(ph) or 1
        c = r["_copies"]
        cs = ("%6.1f %9.0f %8d" % c) if c else "%6s %9s %8s" % ("-", "-", "-")
        sps = 1 / f("step_s") if f("step_s") > 0 else 0
        print("%3s %8s %-7s %8.2f %9.2f %7.1f | %s | %7.1f %7.1f %5.2f %7.0f | %s  %s" % (
            r["dim"], r["N"], r["backend"], sps, 1e3 * f("step_s"), f("cg_iter_per_step"),
            " ".join("%4.0f" % (100 * p / tot) for p in ph), f("apply_GBps"), f("stream_triad_GBps"),
            f("apply_over_stream"), f("mem_bytes_per_particle"), cs, r.get("note", "")))
    if not rows:
        print("(no scaling_*.csv in %s)" % d)
    for path in sorted(glob.glob(os.path.join(d, "trajectory_*.csv"))):
        with open(path) as fh:
            t = list(csv.DictReader(fh))
        if t:
            z = t[-1]
            print("%s: %s vs Serial, dim %s N %s, step %s: max|dpos| %s, |dstrain| %.3g, dvel/vmax %s, cg %s vs %s" % (
                os.path.basename(path), z["backend"], z["dim"], z["N"], z["step"], z["max_dpos"],
                abs(float(z["strain_default"]) - float(z["strain_serial"])), z["max_dvel_over_vmax"],
                z["cg_default"], z["cg_serial"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
