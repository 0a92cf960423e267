#!/usr/bin/python3
"""Work-precision plot of perf/bench_work_precision's CSV.

    /usr/bin/python3 perf/plot_work_precision.py work_precision.csv [work_precision.png]

Three panels, wall time per unit strain (x) against the error vs the tightest setting (y),
one line per knob, each point labelled with the knob's value:
  (a) relative error of eta_r at strain 0 (the strain-0 gamma_dot error is the same order),
  (b) maximum position deviation after the fixed strain,
  (c) |<eta_r> - <eta_r>_ref| over the strain window, with its error bar (if measured).
Reference points (error 0 by construction) are drawn at the bottom edge as open markers.
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    src = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else src.rsplit(".", 1)[0] + ".png"
    rows = list(csv.DictReader(open(src)))
    knobs = []
    for r in rows:
        if r["knob"] not in knobs:
            knobs.append(r["knob"])
    panels = [("err_eta0_rel", None, "(a) strain 0: |eta_r - ref| / ref"),
              ("pos_dev_max", None, "(b) max |x - x_ref| after fixed strain [a]"),
              ("d_eta_mean", "d_eta_err", "(c) |<eta_r> - <eta_r>_ref| over window")]
    fig, axes = plt.subplots(1, 3, figsize=(16, 5))
    markers = "osD^v<>"
    for ax, (key, errkey, title) in zip(axes, panels):
        allv = [abs(float(r[key])) for r in rows if r["ok"] == "1" and r[key] not in ("", "nan")
                and math.isfinite(float(r[key])) and float(r[key]) != 0]
        floor = min(allv) / 10 if allv else 1e-16
        for m, k in zip(markers, knobs):
            sel = [r for r in rows if r["knob"] == k and r["ok"] == "1"]
            xs, ys, es, labels = [], [], [], []
            for r in sel:
                x = float(r["time_per_strain_s"])
                y = float(r[key]) if r[key] not in ("", "nan") else float("nan")
                if not math.isfinite(x) or not math.isfinite(y):
                    continue
                xs.append(x)
                ys.append(max(abs(y), floor))
                es.append(float(r[errkey]) if errkey and r[errkey] not in ("", "nan") else 0.0)
                labels.append(r["value"] + ("*" if r["is_reference"] == "1" else ""))
            if not xs:
                continue
            line = ax.plot(xs, ys, marker=m, linestyle="-", label=k)[0]
            if errkey and any(math.isfinite(e) and e > 0 for e in es):
                ax.errorbar(xs, ys, yerr=[e if math.isfinite(e) else 0 for e in es], fmt="none",
                            ecolor=line.get_color(), capsize=3)
            for x, y, lab in zip(xs, ys, labels):
                ax.annotate(lab, (x, y), textcoords="offset points", xytext=(3, 3), fontsize=7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time per unit strain [s]")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    n = rows[0]["N"] if rows else "?"
    fig.suptitle(f"lfdem-kokkos work-precision, 2D seed scene, N = {n} (* = reference; "
                 f"errors at the floor are 0)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print("wrote", out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
