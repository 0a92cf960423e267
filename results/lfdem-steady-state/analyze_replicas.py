#!/usr/bin/python3
"""Steady-state comparison of LF_DEM and lfdem-kokkos runs with replicas.

    /usr/bin/python3 analyze_replicas.py [--from 1.0] [--to 3.0] [--blocks 10] [--csv runs.csv]
        CODE:PHI:REPLICA:PATH [CODE:PHI:REPLICA:PATH ...]

CODE is 'LF_DEM' (PATH = LF_DEM's data_*.dat: columns 2 strain, 3 shear rate,
4 viscosity, 20 frictional contact number) or 'ours' (PATH = the HDF5 trajectory of
`lfdem run`: /observables/{strain,shear_rate,viscosity,Z}/value). Each run is averaged over
the samples with FROM < strain <= TO (both codes sample at equal strain intervals), with a
standard error from BLOCKS contiguous blocks of the window. Per state (PHI) and code the
replica mean and its error std(run means, ddof=1)/sqrt(n_replicas) are printed, and the
z-score (ours - LF_DEM) / sqrt(err_ours^2 + err_LF_DEM^2) per quantity, as a Markdown table.
"""
import argparse
import csv
import sys

import numpy as np

QUANTS = ("eta_r", "gdot", "Z")


def load(code, path):
    if code == "LF_DEM":
        try:
            d = np.loadtxt(path, comments="#")
        except (OSError, ValueError) as e:
            sys.exit(f"analyze_replicas: cannot read {path}: {e}")
        if d.ndim != 2 or d.shape[1] < 20:
            sys.exit(f"analyze_replicas: {path}: expected LF_DEM's data_ columns (>= 20), got shape {d.shape}")
        return d[:, 1], {"eta_r": d[:, 3], "gdot": d[:, 2], "Z": d[:, 19]}
    if code == "ours":
        import h5py
        try:
            with h5py.File(path, "r") as f:
                o = f["observables"]
                s, g, e, z = (o[k]["value"][:] for k in ("strain", "shear_rate", "viscosity", "Z"))
        except (OSError, KeyError) as e:
            sys.exit(f"analyze_replicas: cannot read /observables of {path}: {e}")
        return s, {"eta_r": e, "gdot": g, "Z": z}
    sys.exit(f"analyze_replicas: unknown code '{code}' (expected LF_DEM or ours)")


def block_mean_se(x, nb):
    if len(x) < 2 * nb:
        sys.exit(f"analyze_replicas: only {len(x)} samples in the window for {nb} blocks")
    blocks = np.array([b.mean() for b in np.array_split(x, nb)])
    return x.mean(), blocks.std(ddof=1) / np.sqrt(nb)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--from", dest="lo", type=float, default=1.0)
    ap.add_argument("--to", dest="hi", type=float, default=3.0)
    ap.add_argument("--blocks", type=int, default=10)
    ap.add_argument("--csv")
    a = ap.parse_args()
    rows = []
    for spec in a.runs:
        parts = spec.split(":", 3)
        if len(parts) != 4:
            sys.exit(f"analyze_replicas: '{spec}' is not CODE:PHI:REPLICA:PATH")
        code, phi, rep, path = parts
        s, q = load(code, path)
        m = (s > a.lo + 1e-9) & (s <= a.hi + 1e-9)
        row = {"code": code, "phi": phi, "replica": rep, "strain_from": a.lo,
               "strain_to": float(s[m].max()) if m.any() else float("nan"), "samples": int(m.sum())}
        if s.max() < a.hi - 1e-6:
            print(f"warning: {spec}: reaches strain {s.max():.4g} < {a.hi}", file=sys.stderr)
        for k in QUANTS:
            row[k], row[k + "_se"] = block_mean_se(q[k][m], a.blocks)
        rows.append(row)
    print(f"per run, window strain ({a.lo:g}, {a.hi:g}], {a.blocks}-block standard errors:\n")
    print("| code | phi | replica | strain to | samples | eta_r | <gammadot> | Z |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['code']} | {r['phi']} | {r['replica']} | {r['strain_to']:.3f} | {r['samples']} | "
              + " | ".join(f"{r[k]:.4g} ± {r[k + '_se']:.2g}" for k in QUANTS) + " |")
    print("\nreplica means, error = std(run means)/sqrt(n); z = (ours - LF_DEM)/sqrt(err_o^2 + err_L^2):\n")
    print("| phi | n (LF_DEM / ours) | LF_DEM eta_r | ours eta_r | z | LF_DEM <gammadot> | ours <gammadot> | z "
          "| LF_DEM Z | ours Z | z |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for phi in dict.fromkeys(r["phi"] for r in rows):
        stat = {}
        for code in ("LF_DEM", "ours"):
            rs = [r for r in rows if r["phi"] == phi and r["code"] == code]
            if not rs:  # one code only: its replica mean, no comparison
                stat[code] = {k: (np.nan, np.nan) for k in QUANTS}
                stat[code]["n"] = 0
                continue
            stat[code] = {k: (np.mean([r[k] for r in rs]),
                              np.std([r[k] for r in rs], ddof=1) / np.sqrt(len(rs)) if len(rs) > 1 else np.nan)
                          for k in QUANTS}
            stat[code]["n"] = len(rs)
        L, O = stat["LF_DEM"], stat["ours"]
        cells = []
        for k in QUANTS:
            z = (O[k][0] - L[k][0]) / np.hypot(O[k][1], L[k][1]) if L["n"] and O["n"] else np.nan
            cells += [f"{L[k][0]:.4g} ± {L[k][1]:.2g}" if L["n"] else "–",
                      f"{O[k][0]:.4g} ± {O[k][1]:.2g}" if O["n"] else "–", "–" if np.isnan(z) else f"{z:+.2f}"]
        print(f"| {phi} | {L['n']} / {O['n']} | " + " | ".join(cells) + " |")
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            for r in rows:
                w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


if __name__ == "__main__":
    main()
