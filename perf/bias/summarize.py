#!/usr/bin/env python3
"""Bias of a numerical knob against its tightest value, from a bias sweep (perf/bias/README.md).

    /usr/bin/python3 perf/bias/summarize.py SWEEP_DIR [SWEEP_DIR ...] KNOB[=DEFAULT] [KNOB2[=DEFAULT] ...]
                                            [--ref VALUE[,VALUE2 ...]] [--md]

SWEEP_DIR: a folder of `lfdem sweep` whose axes are KNOB (e.g. solver.cg_tol) and the replicas
(system.init_file or system.seed), after `lfdem sweep collect SWEEP_DIR`. Several folders of
one state are pooled; with several knobs a setting is the tuple of their values, and a row of a
folder whose sweep.csv lacks a knob's column takes its DEFAULT (e.g. `solver.cg_rate_error=0`
for the cg_tol sweeps, which ran with the rule off). Per knob value (or tuple): the
replica mean of eta_r, Z, m_rig (member and interior readings) with the standard error from
the spread of the replicas (std / sqrt(n)); the difference to the reference value (default the
tightest = smallest) with the combined error sqrt(se^2 + se_ref^2), and z = |diff| / err; cost
from each point's log (ms per step, CG iterations per step, steps per unit strain, wall time).
A difference is "within noise" when |diff| <= 2 err.
"""
import csv
import math
import os
import re
import sys

MEASURES = [("eta_r", "eta_r"), ("Z", "Z"), ("m_rig_member", "m_rig(member)"),
            ("m_rig_interior", "m_rig(interior)"), ("N_C", "N_C")]


def cost(point_dir):
    """ms/step, CG it/step, steps/strain from the point's log.txt summary lines."""
    out = {}
    try:
        text = open(os.path.join(point_dir, "log.txt")).read()
    except OSError:
        return out
    done = re.findall(r"done: strain ([0-9.e+-]+) -> ([0-9.e+-]+) in .*? wall, (\d+) steps", text)
    if done:
        steps = sum(int(d[2]) for d in done)
        strain = sum(float(d[1]) - float(d[0]) for d in done)
        out["steps_per_strain"] = steps / strain if strain > 0 else float("nan")
    ms = re.findall(r"= ([0-9.e+-]+) ms/step;.*?CG ([0-9.]+) it/step", text)
    if ms:
        out["ms_per_step"] = sum(float(m[0]) for m in ms) / len(ms)
        out["cg_per_step"] = sum(float(m[1]) for m in ms) / len(ms)
    # the solves' tolerance: "at tolerance X" or "... geometric mean X" (lfdem since session 13)
    # (since session 15 the two columns' iterations in parentheses between them)
    tol = re.findall(r"it/step(?: \([^)]*\))? at tolerance ([0-9.e+-]+)(?: to [0-9.e+-]+, geometric mean ([0-9.e+-]+))?", text)
    if tol:
        vals = [float(t[1] or t[0]) for t in tol]
        out["cg_tol_geo"] = math.exp(sum(math.log(v) for v in vals) / len(vals))
    return out


def mean_se(xs):
    xs = [x for x in xs if x == x]
    n = len(xs)
    if n == 0:
        return float("nan"), float("nan"), 0
    m = sum(xs) / n
    if n < 2:
        return m, float("nan"), n
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1))
    return m, sd / math.sqrt(n), n


def knob_value(text):
    """A knob's value: a number, or a boolean (false = 0 < true = 1)."""
    t = text.strip().lower()
    if t in ("false", "true"):
        return float(t == "true")
    return float(t)


def main():
    args = sys.argv[1:]
    md = "--md" in args
    args = [a for a in args if a != "--md"]
    ref = None
    if "--ref" in args:
        i = args.index("--ref")
        ref = tuple(knob_value(x) for x in args[i + 1].split(","))
        del args[i:i + 2]
    sweeps = [a for a in args if os.path.isdir(a)]
    knobs = [a for a in args if not os.path.isdir(a)]
    if not sweeps or not knobs:
        sys.exit(__doc__)
    defaults = {}
    for k in list(knobs):
        if "=" in k:
            name, d = k.split("=", 1)
            defaults[name] = d
            knobs[knobs.index(k)] = name
    groups = {}
    labels = {}
    for sweep in sweeps:
        rows = list(csv.DictReader(open(os.path.join(sweep, "sweep.csv"))))
        for knob in knobs:
            if rows and knob not in rows[0] and knob not in defaults:
                sys.exit(f"{sweep}/sweep.csv has no column {knob} (give KNOB=DEFAULT for folders without it)")
        for r in rows:
            if r["state"] != "done":
                continue
            texts = [r.get(k, defaults.get(k, "")).strip() or defaults.get(k, "") for k in knobs]
            v = tuple(knob_value(t) for t in texts)
            labels[v] = texts[0] if len(knobs) == 1 else ", ".join(texts)
            c = cost(os.path.join(sweep, "points", r["name"]))
            r.update({k: str(x) for k, x in c.items()})
            groups.setdefault(v, []).append(r)
    if not groups:
        sys.exit("no finished point")
    ref = min(groups) if ref is None else ref
    if ref not in groups:
        sys.exit(f"no finished point at the reference {', '.join(knobs)} = {ref}")

    def stat(v, col):
        return mean_se([float(r[col]) if r.get(col, "") not in ("", "nan") else float("nan") for r in groups[v]])

    head = [", ".join(knobs), "n", "steps/strain", "ms/step", "CG it/step", "CG tol (geo. mean)", "s/strain (wall)"]
    for _, name in MEASURES:
        head += [name, f"diff {name}", "z"]
    lines = []
    for v in sorted(groups):
        n = len(groups[v])
        cells = [labels[v], str(n)]
        for col, fmt in (("steps_per_strain", "{:.0f}"), ("ms_per_step", "{:.2f}"), ("cg_per_step", "{:.1f}"),
                         ("cg_tol_geo", "{:.2g}"), ("s_per_strain", "{:.0f}")):
            m, _, _ = stat(v, col)
            cells.append(fmt.format(m) if m == m else "")
        for col, _ in MEASURES:
            m, se, _ = stat(v, col)
            mr, ser, _ = stat(ref, col)
            cells.append(f"{m:.4g} ± {se:.2g}")
            if v == ref:
                cells += ["(ref)", ""]
            else:
                d, e = m - mr, math.sqrt(se * se + ser * ser)
                cells += [f"{d:+.3g} ± {e:.2g}", f"{abs(d) / e:.1f}" if e > 0 else ""]
        lines.append(cells)
    if md:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for c in lines:
            print("| " + " | ".join(c) + " |")
    else:
        w = csv.writer(sys.stdout)
        w.writerow(head)
        w.writerows(lines)


if __name__ == "__main__":
    main()
