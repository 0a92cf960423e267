#!/usr/bin/python3
"""Compare an LF_DEM run with an lfdem-kokkos run of the same scene from the same configuration.

    /usr/bin/python3 perf/compare_lfdem.py LFDEM_data_FILE.dat OURS.h5 [--strains 0,0.001,0.005,0.01,0.02]

LFDEM_data_FILE.dat: LF_DEM's data_*.dat (columns 2 strain, 3 shear rate, 4 viscosity,
20 frictional contact number); OURS.h5: the trajectory of `lfdem run` (its /observables).
Prints gamma_dot, eta_r and Z of both at the given strains (nearest output row) and the
means over the common strain window. Runs started from the same configuration follow the
same trajectory until chaos separates them, so early values agree closely and later ones
only statistically.
"""
import argparse
import sys

import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("lfdem_data")
    ap.add_argument("ours_h5")
    ap.add_argument("--strains", default="0,0.001,0.002,0.005,0.01,0.015,0.02")
    a = ap.parse_args()
    try:
        d = np.loadtxt(a.lfdem_data, comments="#")
    except (OSError, ValueError) as e:
        sys.exit(f"compare_lfdem: cannot read {a.lfdem_data}: {e}")
    if d.ndim != 2 or d.shape[1] < 20:
        sys.exit(f"compare_lfdem: {a.lfdem_data}: expected LF_DEM's data_ columns (>= 20), got shape {d.shape}")
    s, g, eta, z = d[:, 1], d[:, 2], d[:, 3], d[:, 19]
    try:
        with h5py.File(a.ours_h5, "r") as f:
            o = f["observables"]
            os_, og, oe, oz = (o[k]["value"][:] for k in ("strain", "shear_rate", "viscosity", "Z"))
    except (OSError, KeyError) as e:
        sys.exit(f"compare_lfdem: cannot read /observables of {a.ours_h5}: {e}")
    print(f"{'strain':>8} | {'LF_DEM gdot':>11} {'eta_r':>9} {'Z':>6} | {'ours gdot':>11} {'eta_r':>9} {'Z':>6} | rel. diff eta_r")
    for t in (float(x) for x in a.strains.split(",")):
        i, j = np.argmin(abs(s - t)), np.argmin(abs(os_ - t))
        print(f"{t:8.4f} | {g[i]:11.6g} {eta[i]:9.5g} {z[i]:6.3f} | {og[j]:11.6g} {oe[j]:9.5g} {oz[j]:6.3f} | "
              f"{(oe[j] - eta[i]) / eta[i]:+.2e}")
    hi = min(s.max(), os_.max())
    m, mo = (s > 0) & (s <= hi + 1e-12), (os_ > 0) & (os_ <= hi + 1e-12)
    print(f"means over strain (0, {hi:g}]: eta_r LF_DEM {eta[m].mean():.5g}, ours {oe[mo].mean():.5g}; "
          f"mean gdot LF_DEM {g[m].mean():.5g}, ours {og[mo].mean():.5g}; "
          f"Z {z[m].mean():.4g} vs {oz[mo].mean():.4g}")


if __name__ == "__main__":
    main()
