#!/usr/bin/python3
"""viz_mdanalysis: MDAnalysis (Debian python3-mdanalysis) reads our H5MD trajectories.

  check_mdanalysis.py DIR   (DIR from make_runs.sh: r2.h5, r3.h5)

Checks, for the 2D and the 3D run:
  * the default reading (convert_units=True) stops with MDAnalysis' own "no readable units ...
    set convert_units=False" ValueError, not with an unrecognised-unit RuntimeError: our
    reduced units (a_s, 1/gammadot0) are not physical units, and MDAnalysis 2.4 refuses any
    unit string it does not know even with convert_units=False (docs/interfaces.md);
  * with convert_units=False, the reader and a Universe give every frame's positions,
    velocities and time as stored, and a box: dimensions = [lx, ly, lz, alpha, beta, gamma]
    from the edge vectors, ly = 2 a_max in 2D (never None), the Lees-Edwards tilt in beta;
  * the reduced units are named in the `reduced_unit` attributes.
"""
import math
import os
import sys
import warnings

warnings.filterwarnings("ignore")
try:
    import h5py
    import numpy as np
    import MDAnalysis as mda
    from MDAnalysis.coordinates.H5MD import H5MDReader
except ImportError as e:
    sys.exit(f"check_mdanalysis.py: FAIL: {e} (Debian python3-mdanalysis and python3-h5py; scripts/setup.sh installs them)")

fails = []


def check(ok, msg):
    print(("ok   " if ok else "FAIL ") + msg)
    if not ok:
        fails.append(msg)


def expected_dims(e):
    a, b, c = e
    la, lb, lc = (np.linalg.norm(v) for v in (a, b, c))
    ang = lambda u, v, lu, lv: math.degrees(math.acos(np.dot(u, v) / (lu * lv)))
    return np.array([la, lb, lc, ang(b, c, lb, lc), ang(a, c, la, lc), ang(a, b, la, lb)])


d = sys.argv[1]
for name in ("r2.h5", "r3.h5"):
    path = os.path.join(d, name)
    with h5py.File(path, "r") as f:
        P = f["/particles/all/position/value"][()]
        V = f["/particles/all/velocity/value"][()]
        tt = f["/particles/all/position/time"][()]
        E = f["/particles/all/box/edges/value"][()]
        dim = int(f["/parameters"].attrs["dim"])
        amax = float(f["/particles/all/radius"][()].max())
        ru = {k: f[k].attrs.get("reduced_unit") for k in ("/particles/all/position/value", "/particles/all/velocity/value",
                                                         "/particles/all/position/time", "/particles/all/box/edges/value")}
    T, N = P.shape[0], P.shape[1]
    print(f"-- {name}: {dim}D, N = {N}, {T} frames")
    check(ru == {"/particles/all/position/value": "a_s", "/particles/all/velocity/value": "a_s gammadot0",
                 "/particles/all/position/time": "gammadot0-1", "/particles/all/box/edges/value": "a_s"},
          f"{name}: reduced_unit attributes {ru}")
    try:
        H5MDReader(path)
        check(False, f"{name}: default reading: expected MDAnalysis' ValueError asking for convert_units=False, got a reader")
    except ValueError as e:
        check("convert_units" in str(e), f"{name}: default reading stops with: ValueError {str(e)[:90]}...")
    except Exception as e:
        check(False, f"{name}: default reading failed with {type(e).__name__}: {e} (an unit string MDAnalysis cannot read?)")
    try:
        r = H5MDReader(path, convert_units=False)
    except Exception as e:
        check(False, f"{name}: H5MDReader(convert_units=False) failed: {type(e).__name__}: {e}")
        continue
    check(r.n_frames == T and r.n_atoms == N, f"{name}: reader holds {r.n_frames} frames of {r.n_atoms} atoms")
    worst = 0.0
    box_ok = True
    for k, ts in enumerate(r):
        worst = max(worst, float(np.abs(ts.positions - P[k]).max()), float(np.abs(ts.velocities - V[k]).max()),
                    abs(ts.time - tt[k]))
        if ts.dimensions is None:
            box_ok = False
            print(f"     frame {k}: dimensions None")
            continue
        ex = expected_dims(E[k])
        if not np.allclose(ts.dimensions, ex, rtol=1e-5, atol=1e-3):
            box_ok = False
            print(f"     frame {k}: dimensions {ts.dimensions} != {ex}")
    check(worst < 1e-4 * max(1.0, float(np.abs(P).max()), float(np.abs(V).max())),
          f"{name}: positions, velocities and time of every frame as stored (max |diff| {worst:.2g}, float32)")
    last = r[T - 1]  # (iterating leaves the reader rewound to frame 0)
    ld = None if last.dimensions is None else np.asarray(last.dimensions, float)
    check(box_ok, f"{name}: a box in every frame = the edge vectors (last: {None if ld is None else np.round(ld, 4).tolist()})")
    if dim == 2:
        check(ld is not None and abs(ld[1] - 2 * amax) < 1e-5, f"{name}: 2D y edge = 2 a_max = {2 * amax}")
    check(ld is not None and abs(E[-1][2, 0]) > 1e-6 and abs(ld[4] - 90) > 1e-3,
          f"{name}: the Lees-Edwards tilt shows in beta (last frame D_x = {E[-1][2, 0]:.4g}, "
          f"beta = {None if ld is None else round(ld[4], 4)})")
    u = mda.Universe.empty(N, trajectory=False)
    u.load_new(path, format="H5MD", convert_units=False)
    u.trajectory[-1]
    check(u.trajectory.n_frames == T and np.allclose(u.atoms.positions, P[-1], atol=1e-4),
          f"{name}: Universe.empty({N}).load_new(..., format='H5MD', convert_units=False): last frame as stored")
if fails:
    sys.exit(f"check_mdanalysis.py: {len(fails)} check(s) failed")
print("check_mdanalysis.py: all checks passed")
