#!/usr/bin/python3
"""Time series vs strain: trajectory observables (/observables/<name>, default viscosity =
eta_r, shear_rate, Z) of one or more TRAJ.h5 files, and optionally per-frame analysis series of
ANALYSIS.h5 files (/frames/<name>, e.g. m_rig_member, Z_net, n_clusters, omega_std,
k3/percolating), e.g. for the strain-resolved rigid fraction (paper Suppl. Fig. S7).

One averaging window for every curve: strain >= --from-strain, else the first ANALYSIS.h5's
@from_strain (the window `lfdem analyze` used), else the scene's [run] sample_from. A dashed
vertical line marks it, the legend gives each curve's mean over it, and the title says where
the window came from.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lfdem_plots as L  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

YLAB = {"viscosity": r"$\eta_r$", "shear_rate": r"$\dot\gamma/\dot\gamma_0$", "Z": r"$Z$ (frictional / particle)",
        "viscosity_contact": r"$\eta_r^\mathrm{contact}$", "viscosity_hydro": r"$\eta_r^\mathrm{hydro}$",
        "viscosity_repulsive": r"$\eta_r^\mathrm{rep}$", "m_rig_interior": r"$m_\mathrm{rig}$ (interior)",
        "m_rig_member": r"$m_\mathrm{rig}$ (member)", "Z_net": r"$Z_\mathrm{net}$"}


def parse():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("traj", nargs="*", help="TRAJ.h5 files from `lfdem run`")
    p.add_argument("-o", "--output", default="timeseries.png", help="output image")
    p.add_argument("--obs", default="viscosity,shear_rate,Z",
                   help="comma list of /observables names (viscosity, viscosity_contact, viscosity_hydro, "
                        "viscosity_repulsive, shear_rate, Z, N1, N2, min_gap, max_overlap, dt, cg_iterations)")
    p.add_argument("--analysis", nargs="*", default=[], help="ANALYSIS.h5 files for per-frame series")
    p.add_argument("--frames", default="m_rig_member,Z_net",
                   help="comma list of /frames datasets of the ANALYSIS.h5 files (k3/percolating etc. allowed)")
    p.add_argument("--from-strain", type=float, help="start of the averaging window (strain)")
    p.add_argument("--logy", default="viscosity", help="comma list of quantities with log y axis ('' = none)")
    return p.parse_args()


def main():
    a = parse()
    if not a.traj and not a.analysis:
        raise L.InputError("give at least one TRAJ.h5 or --analysis ANALYSIS.h5")
    obs = [q for q in a.obs.split(",") if q] if a.traj else []
    frs = [q for q in a.frames.split(",") if q] if a.analysis else []
    logy = set(a.logy.split(","))
    rows = [("obs", q) for q in obs] + [("frames", q) for q in frs]
    fig, axes = plt.subplots(len(rows), 1, figsize=(9.5, 2.0 * len(rows) + 0.8), sharex=True, squeeze=False)
    axes = axes[:, 0]
    cols = L.colors_for(max(len(a.traj), len(a.analysis)), "series")
    # one window for every curve
    win, win_src = a.from_strain, "--from-strain"
    if win is None and a.analysis:
        with L.open_h5(a.analysis[0], "analysis") as f:
            w = L.get_attr(f, "/", "from_strain")
        if w is not None:
            win, win_src = float(w), f"{os.path.basename(a.analysis[0])}@from_strain"
    for k, path in enumerate(a.traj):
        with L.open_h5(path, "trajectory") as t:
            try:
                sc = L.scene_of(t)
                lab = rf"$\phi$ = {sc['system']['phi']}, $\sigma/\sigma_0$ = {sc['control']['value']:g}"
                fs = sc.get("run", {}).get("sample_from", 0.0)
            except (L.InputError, KeyError, TypeError):
                lab, fs = os.path.basename(path), 0.0
            if win is None:
                win, win_src = fs, "the scene's [run] sample_from"
            fs = win
            for r, (kind, q) in enumerate(rows):
                if kind != "obs":
                    continue
                s, v = L.observable(t, q)
                m = s >= fs
                mean = np.nanmean(v[m]) if m.any() else np.nan
                axes[r].plot(s, v, "-", color=cols[k], lw=1, label=f"{lab}: mean {mean:.4g}")
    for k, path in enumerate(a.analysis):
        with L.open_h5(path, "analysis") as f:
            s = np.asarray(L.need(f, "/frames/strain", "written by `lfdem analyze`"), float)
            phi, sigma = L.state_of_analysis(path)
            lab = os.path.basename(path) if phi is None else rf"$\phi$ = {phi:.3f}, $\sigma/\sigma_0$ = {sigma:g}"
            if win is None:
                win, win_src = 0.0, "none given"
            for r, (kind, q) in enumerate(rows):
                if kind != "frames":
                    continue
                v = np.asarray(L.need(f, "/frames/" + q, "2D-only for rigidity series; k<k>/... per k"), float)
                m = s >= win
                mean = np.nanmean(v[m]) if m.any() else np.nan
                axes[r].plot(s, v, "o-", ms=3, color=cols[k], lw=1, label=f"{lab}: mean {mean:.4g}")
    xmax = max([ln.get_xdata().max() for ax in axes for ln in ax.get_lines() if len(ln.get_xdata())] + [win])
    for r, (kind, q) in enumerate(rows):
        ax = axes[r]
        ax.set_ylabel(YLAB.get(q, q), fontsize=8)
        if q in logy:
            ax.set_yscale("log")
            L.nice_log_axis(ax, "y")
        ax.axvline(win, color="k", ls="--", lw=0.9)
        ax.axvspan(win, xmax, color="0.9", zorder=0)
        ax.set_xlim(right=xmax * 1.01 if xmax > 0 else None)
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel(r"strain $\gamma$")
    axes[0].set_title(f"averaging window (shaded): strain ≥ {win:g} (from {win_src}); means over it in the legends",
                      fontsize=8)
    L.save(fig, a.output)
    return 0


if __name__ == "__main__":
    L.run_main(main)
