#!/usr/bin/env python3
"""Compare two `lfdem sweep` folders: the same state points, bitwise equal trajectories and
equal sweep.csv tables (apart from wall-time columns and the folders' own paths).

usage: compare_sweeps.py DIR_A DIR_B
Prints one line per point and per difference; exit status 0 when equal, 1 otherwise.
Compared in every points/NAME/traj.h5: every dataset under /particles, /observables and
/contacts (shape, dtype and bytes). In sweep.csv: the header and every cell, except columns
whose name says they are a wall time or a rate of it.
"""
import csv
import os
import re
import sys

import h5py
import numpy as np

GROUPS = ("/particles", "/observables", "/contacts")
# Columns that differ between two runs of the same physics: wall-clock timings.
WALL_COLUMN = re.compile(r"wall|seconds|s_per_strain|per_strain|elapsed|runtime|host|date", re.I)


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out["/" + name] = (obj.dtype, obj.shape, obj[()])
        for g in GROUPS:
            if g in f:
                f[g].visititems(lambda n, o, g=g: visit(g.lstrip("/") + "/" + n, o))
    return out


def compare_traj(a, b, label):
    da, db = datasets(a), datasets(b)
    errs = []
    if not da:
        errs.append(f"{label}: no datasets under {', '.join(GROUPS)} in {a}")
    for k in sorted(set(da) | set(db)):
        if k not in da or k not in db:
            errs.append(f"{label}: dataset {k} only in {a if k in da else b}")
            continue
        (ta, sa, va), (tb, sb, vb) = da[k], db[k]
        if ta != tb or sa != sb:
            errs.append(f"{label}: {k}: dtype/shape {ta}{sa} vs {tb}{sb}")
        elif np.asarray(va).tobytes() != np.asarray(vb).tobytes():
            diff = np.asarray(va) != np.asarray(vb)
            errs.append(f"{label}: {k}: {int(np.count_nonzero(diff))} of {diff.size} values differ")
    return errs, len(da)


def read_csv(path, own_dir):
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    if not rows:
        return [], []
    header, body = rows[0], rows[1:]
    keep = [i for i, h in enumerate(header) if not WALL_COLUMN.search(h)]
    own = os.path.abspath(own_dir)
    def norm(c):
        return c.replace(own, "<DIR>").replace(own_dir, "<DIR>")
    return [header[i] for i in keep], [[norm(r[i]) if i < len(r) else "" for i in keep] for r in body]


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    A, B = sys.argv[1], sys.argv[2]
    errs = []
    pa = sorted(os.listdir(os.path.join(A, "points")))
    pb = sorted(os.listdir(os.path.join(B, "points")))
    if pa != pb:
        errs.append(f"points differ: {pa} vs {pb}")
    if not pa:
        errs.append(f"no state points in {A}/points")
    for p in sorted(set(pa) & set(pb)):
        ta, tb = (os.path.join(d, "points", p, "traj.h5") for d in (A, B))
        for t in (ta, tb):
            if not os.path.isfile(t):
                errs.append(f"{p}: missing {t}")
        if os.path.isfile(ta) and os.path.isfile(tb):
            e, n = compare_traj(ta, tb, p)
            errs += e
            print(f"{p}: {n} datasets compared, {'equal' if not e else 'DIFFERENT'}")
    ha, ra = read_csv(os.path.join(A, "sweep.csv"), A)
    hb, rb = read_csv(os.path.join(B, "sweep.csv"), B)
    if ha != hb:
        errs.append(f"sweep.csv headers differ:\n  {ha}\n  {hb}")
    elif len(ra) != len(pa) or len(rb) != len(pb):
        errs.append(f"sweep.csv rows: {len(ra)} and {len(rb)} for {len(pa)} points")
    else:
        for i, (x, y) in enumerate(zip(ra, rb)):
            for h, u, v in zip(ha, x, y):
                if u != v:
                    errs.append(f"sweep.csv row {i + 1} column {h}: {u!r} vs {v!r}")
        print(f"sweep.csv: {len(ra)} rows x {len(ha)} columns compared "
              f"(wall-time columns left out: {sorted(set(csv_header(A)) - set(ha))})")
    for e in errs:
        print("DIFF " + e)
    return 1 if errs else 0


def csv_header(d):
    with open(os.path.join(d, "sweep.csv"), newline="") as f:
        for r in csv.reader(f):
            if r and not r[0].startswith("#"):
                return r
    return []


if __name__ == "__main__":
    sys.exit(main())
