"""viz_paraview (run by pvbatch under xvfb-run, see run_paraview.sh): ParaView opens the XDMF
descriptions of our trajectories as particles and renders a frame to PNG.

  pvbatch check_paraview.py DIR   (DIR from make_runs.sh: r2.xdmf, r3.xdmf, r2_labels.xdmf, ...)

For every XDMF file: ParaView picks an Xdmf3 reader for it; its time steps are the frames'
strains; at every time step N points and N polyvertex cells whose positions, velocity, omega
and radius equal the HDF5 data of that frame; r2_labels.xdmf: rigid_label equals the synthetic
analysis row of the frame's step, -1 for frames not analysed. Then the last frame of r2_labels
(2D, coloured by velocity) and r3 is rendered to DIR/*.png; each PNG must be non-empty and
not blank (>= 10 % of the pixels differ from the background, several colours).
"""
import os
import sys

import h5py
import numpy as np
from paraview.simple import ColorBy, GetActiveViewOrCreate, Hide, OpenDataFile, Render, SaveScreenshot, Show
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader

fails = []


def check(ok, msg):
    print(("ok   " if ok else "FAIL ") + msg, flush=True)
    if not ok:
        fails.append(msg)


def output_at(reader, t):
    alg = reader.GetClientSideObject()
    alg.UpdateTimeStep(t)
    out = alg.GetOutputDataObject(0)
    if out.IsA("vtkMultiBlockDataSet"):  # a temporal collection comes as one block per time
        out = out.GetBlock(0)
    return out


d = os.path.abspath(sys.argv[1])
with h5py.File(os.path.join(d, "synthetic_analysis.h5"), "r") as a:
    syn = {int(s): lab for s, lab in zip(a["/frames/step"][()], a["/frames/rigid_label"][()])}
for xdmf, traj, labels in (("r2.xdmf", "r2.h5", None), ("r3.xdmf", "r3.h5", None),
                           ("r2_labels.xdmf", "r2.h5", syn), ("r2_analysed.xdmf", "r2.h5", "real")):
    with h5py.File(os.path.join(d, traj), "r") as f:
        P = f["/particles/all/position/value"][()]
        V = f["/particles/all/velocity/value"][()]
        W = f["/particles/all/angular_velocity/value"][()]
        R = f["/particles/all/radius"][()]
        S = f["/contacts/strain"][()]
        steps = f["/particles/all/position/step"][()]
    T, N = P.shape[:2]
    print(f"-- {xdmf}: {T} frames of {N} particles", flush=True)
    r = OpenDataFile(os.path.join(d, xdmf))
    check(r is not None and r.GetXMLName().startswith("Xdmf3Reader"),
          f"{xdmf}: ParaView opens it with {r.GetXMLName() if r else None}")
    times = list(r.TimestepValues)
    check(len(times) == T and np.allclose(times, S), f"{xdmf}: time steps = the frames' strains {np.round(times, 4).tolist()}")
    bad = []
    for k, t in enumerate(times[:T]):
        g = output_at(r, t)
        if g is None or g.GetNumberOfPoints() != N or g.GetNumberOfCells() != N:
            bad.append(f"frame {k}: {g.GetNumberOfPoints() if g else None} points, {g.GetNumberOfCells() if g else None} cells")
            continue
        pd = g.GetPointData()
        got = {"position": vtk_to_numpy(g.GetPoints().GetData())}
        for name in ("velocity", "omega", "radius", "rigid_label"):
            arr = pd.GetArray(name)
            got[name] = vtk_to_numpy(arr) if arr is not None else None
        for name, ref in (("position", P[k]), ("velocity", V[k]), ("omega", W[k]), ("radius", R)):
            if got[name] is None or got[name].shape != ref.shape or not np.allclose(got[name], ref, rtol=1e-12, atol=1e-12):
                bad.append(f"frame {k}: {name} differs from the HDF5 data")
        if labels is not None:
            if got["rigid_label"] is None:
                bad.append(f"frame {k}: no rigid_label")
            elif labels != "real":
                ref = labels.get(int(steps[k]), -np.ones(N, int))
                if not np.array_equal(got["rigid_label"].astype(int), ref):
                    bad.append(f"frame {k}: rigid_label differs from the analysis row of step {steps[k]}")
    check(not bad, f"{xdmf}: every frame has {N} points and cells, positions/velocity/omega/radius"
                   + (" and rigid_label" if labels is not None else "") + " as stored" + ("" if not bad else ": " + "; ".join(bad[:4])))
    if labels is syn:
        n_an = sum(int(s) in syn for s in steps)
        check(0 < n_an < T, f"{xdmf}: {n_an} of {T} frames analysed (both kinds covered)")

# render the last frame of a 2D and a 3D file
v = GetActiveViewOrCreate("RenderView")
shown = None
for xdmf, png in (("r2_labels.xdmf", "frame2d.png"), ("r3.xdmf", "frame3d.png")):
    if shown is not None:
        Hide(shown, v)
    r = shown = OpenDataFile(os.path.join(d, xdmf))
    v.ViewSize = [400, 400]
    v.ViewTime = list(r.TimestepValues)[-1]
    rep = Show(r, v)
    rep.SetRepresentationType("Point Gaussian")
    rep.ScaleByArray = 1
    rep.SetScaleArray = ["POINTS", "radius"]
    rep.UseScaleFunction = 0
    rep.GaussianRadius = 1.0
    rep.ShaderPreset = "Sphere"
    ColorBy(rep, ("POINTS", "velocity", "Magnitude"))
    v.CameraPosition = [0, -100, 0]
    v.CameraFocalPoint = [0, 0, 0]
    v.CameraViewUp = [0, 0, 1]
    v.ResetCamera()
    Render(v)
    out = os.path.join(d, png)
    if os.path.exists(out):
        os.unlink(out)
    SaveScreenshot(out, v, ImageResolution=[400, 400])
    ok = os.path.exists(out) and os.path.getsize(out) > 0
    check(ok, f"{png}: written ({os.path.getsize(out) if ok else 0} bytes)")
    if not ok:
        continue
    pr = vtkPNGReader()
    pr.SetFileName(out)
    pr.Update()
    img = pr.GetOutput()
    nx, ny, _ = img.GetDimensions()
    px = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(ny, nx, -1)[:, :, :3].astype(int)
    bg = px[0, 0]
    frac = float((np.abs(px - bg).sum(2) > 30).mean())
    ncol = len(np.unique(px.reshape(-1, 3) // 16, axis=0))
    check(nx == 400 and ny == 400 and frac >= 0.10 and ncol >= 8,
          f"{png}: {nx}x{ny}, {100 * frac:.1f} % of the pixels differ from the background, {ncol} colour bins")
if fails:
    print(f"check_paraview.py: {len(fails)} check(s) failed", flush=True)
    sys.exit(1)
print("check_paraview.py: all checks passed", flush=True)
