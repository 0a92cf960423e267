#!/usr/bin/python3
"""Every figure type of the paper from one sweep folder, in one command:

  /usr/bin/python3 analysis/plot_sweep_dir.py DIR -o FIGDIR      (after `lfdem sweep collect DIR`)

Sweep figures (plot_sweep.py --sweep DIR): they read DIR/sweep.h5 and draw what `lfdem sweep
collect` found, nothing refitted: phi_J with its bootstrap error, the DST onset ("no DST onset
found" when there is none), phi_c with its error only where collect found an interior chi_rig
peak ("no chi_rig peak in range" for the other stresses), shear-jammed points as black crosses.
  flow.png  state.png  eta_phi.png  mrig.png  chi.png  znet.png  fperc.png  overview.png
  map_<q>.png for q = Z_net (Z_iso isoline), f_perc_k3 (3D: k4, k5), C_omega_near (zero isoline),
              omega_std, r0_vx, omega_kurtosis (x range = the simulated phi)
Per-point figures, from the points' analysis.h5 (and traj.h5) by the other scripts:
  corr_by_sigma.png     C_vx, C_vz, C_omega vs r, one row per stress        (plot_correlations.py)
  corr_polar.png        C_omega(r, theta) in-in / in-out at two phi, top stress (2D)
  pdf_inside_outside.png  P(omega') inside / outside rigid clusters (3D: k>=4), top stress (plot_pdfs.py)
  pdf_all.png           P(omega') per phi, warm below / blue above the DST onset
  cluster_size.png, cluster_omega.png   P(s) and P(Omega_C) at the top stress (2D)
  timeseries.png        observables and per-frame m_rig, Z_net of one point (plot_timeseries.py)
  snapshot.png          that point's last frame: rigid clusters outlined in blue (3D: k>=4),
                        black non-affine velocity arrows with a scale key (plot_snapshot.py)
The representative point is the finished point with the largest phi at the largest stress
(--point NAME picks another). Exit status 0 when every figure was drawn; a figure that cannot
be drawn from the data (e.g. no finished point at a stress) is reported and skipped (status 1).
"""
import argparse
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import lfdem_plots as L  # noqa: E402
import plot_sweep as PS  # noqa: E402
import numpy as np  # noqa: E402

SWEEP_FIGS = [("flow", "flow"), ("state", "state"), ("eta-phi", "eta_phi"), ("mrig", "mrig"), ("chi", "chi"),
              ("znet", "znet"), ("fperc", "fperc"), ("overview", "overview")]
MAPS_2D = ["Z_net", "f_perc_k3", "C_omega_near", "omega_std", "r0_vx", "omega_kurtosis"]
MAPS_3D = ["Z_net", "f_perc_k4", "f_perc_k5", "C_omega_near", "omega_std", "r0_vx", "omega_kurtosis"]


def parse():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", help="sweep folder (holds sweep.h5 from `lfdem sweep collect DIR`)")
    p.add_argument("-o", "--output", default=None, help="figure folder (default DIR/figures)")
    PS.add_args(p)
    p.add_argument("--point", help="representative point (folder name under DIR/points) for timeseries/snapshot")
    p.add_argument("--lfdem", default=os.environ.get("LFDEM_BIN"),
                   help="lfdem binary: snapshot labels by `lfdem rigidity` when analysis.h5 lacks /frames/rigid_label")
    p.add_argument("--no-points", action="store_true", help="only the sweep figures (no per-point figures)")
    p.add_argument("--dpi", type=float, help="resolution of every PNG (default 130)")
    return p.parse_args()


def spec(st):
    return f"{st['ana']}:{st['traj']}" if st["traj"] else st["ana"]


def main():
    a = parse()
    out = a.output or os.path.join(a.dir, "figures")
    if a.dpi:
        os.environ["LFDEM_PLOT_DPI"] = f"{a.dpi:g}"  # this process and the scripts it runs
    os.makedirs(out, exist_ok=True)
    sw = PS.Sweep.from_sweep(a.dir, reading=a.reading, k=a.k, sigma_sel=a.sigma)
    made, failed = [], []

    def sweep_fig(kind, name):
        path = os.path.join(out, name + ".png")
        try:
            L.save(PS.figure(sw, kind), path)
            made.append(path)
        except L.InputError as e:
            failed.append((name, str(e)))
            PS.plt.close("all")

    for kind, name in SWEEP_FIGS:
        if kind in ("mrig", "chi") and sw.dim != 2:
            continue
        sweep_fig(kind, name)
    for q in (MAPS_2D if sw.dim == 2 else MAPS_3D):
        sweep_fig("map:" + q, "map_" + q)
    sw.table(os.path.join(out, "sweep_points.csv"))

    def script(name, args, png):
        path = os.path.join(out, png)
        cmd = [sys.executable, os.path.join(HERE, name)] + args + ["-o", path]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode == 0:
            made.append(path)
            print(f"wrote {path}")
        else:
            failed.append((png, (r.stderr.strip() or r.stdout.strip())[-300:]))

    if not a.no_points:
        have = [s for s in sw.done if s["ana"]]
        if not have:
            failed.append(("per-point figures", "no finished point has an analysis.h5"))
        else:
            top = max(s["sigma"] for s in have)
            at_top = sorted([s for s in have if s["sigma"] == top], key=lambda s: s["phi"])
            script("plot_correlations.py", [spec(s) for s in sorted(have, key=lambda s: (s["sigma"], s["phi"]))]
                   + ["--group-by", "sigma"], "corr_by_sigma.png")
            if sw.dim == 2 and len(at_top) >= 1:
                two = [at_top[0], at_top[-1]] if len(at_top) > 1 else at_top
                two = [at_top[len(at_top) // 2], at_top[-1]] if len(at_top) > 2 else two
                script("plot_correlations.py", [spec(s) for s in two] + ["--kind", "polar"], "corr_polar.png")
            script("plot_pdfs.py", [spec(s) for s in at_top] + ["--kind", "inside-outside"], "pdf_inside_outside.png")
            script("plot_pdfs.py", [spec(s) for s in sorted(have, key=lambda s: (s["phi"], s["sigma"]))]
                   + ["--kind", "all"], "pdf_all.png")
            if sw.dim == 2:
                script("plot_pdfs.py", [spec(s) for s in at_top] + ["--kind", "cluster-size"], "cluster_size.png")
                script("plot_pdfs.py", [spec(s) for s in at_top] + ["--kind", "cluster-omega"], "cluster_omega.png")
            rep = at_top[-1]
            if a.point:
                m = [s for s in sw.states if s["name"] == a.point]
                if not m or not m[0]["ana"]:
                    raise L.InputError(f"--point {a.point}: no such finished point with an analysis.h5 in {a.dir}/points")
                rep = m[0]
            print(f"representative point: {rep['name']} (phi = {rep['phi']:g}, sigma/sigma0 = {rep['sigma']:g})")
            if rep["traj"]:
                frames = "m_rig_member,Z_net" if sw.dim == 2 else "Z_net,k4/percolating"
                script("plot_timeseries.py", [rep["traj"], "--analysis", rep["ana"], "--frames", frames,
                                              "--from-strain", f"{sw.from_strain:g}"], "timeseries.png")
                snap = [rep["traj"], "--analysis", rep["ana"]]
                with L.open_h5(rep["ana"], "analysis") as f:
                    labels = L.has(f, "/frames/rigid_label")
                    st = np.asarray(f["/frames/strain"][()], float) if L.has(f, "/frames/strain") else np.zeros(0)
                if len(st):
                    snap += ["--strain", f"{st[-1]:.12g}"]  # the last analysed frame (labels exist for it)
                if sw.dim == 2 and (labels or a.lfdem):
                    snap += ["--clusters", "rigid"] + (["--lfdem", a.lfdem] if a.lfdem else [])
                elif sw.dim == 2:
                    print(f"{rep['ana']}: no /frames/rigid_label and no --lfdem: snapshot with k>=3 clusters")
                    snap += ["--clusters", "k3"]
                else:
                    snap += ["--clusters", "k4"]
                script("plot_snapshot.py", snap, "snapshot.png")
    sw.report()
    print(f"{len(made)} figures in {out}")
    for name, why in failed:
        print(f"not drawn: {name}: {why}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    L.run_main(main)
