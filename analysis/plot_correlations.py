#!/usr/bin/python3
"""Velocity correlations from ANALYSIS.h5 files (`lfdem analyze`, group /correlations).

--kind radial (default): C_vx(r), C_vz(r) [C_vy(r) in 3D] and C_omega(r) vs r/a_s, one line per
  input file, zero crossing r0 marked (the /correlations@r0_* attrs, lengths in sim. units).
  --group-by sigma|phi puts each stress (or phi) in its own row, lines coloured by the other
  variable (paper Fig. "contours_omy_nearest", right; Fig. "spatial_vx_corr_representative").
--kind polar: C_omega(r, theta) = <omega'_i omega'_j> maps (/correlations/omega_r_theta/<pop>),
  one panel per (file, population), all with one symmetric-log colour scale whose limits are
  +-max|C| over the panels, one shared colour bar (paper Fig. "angvel_correlations").
phi and sigma labels come from the trajectory named by ANALYSIS.h5@source (or ANA.h5:TRAJ.h5).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lfdem_plots as L  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import SymLogNorm  # noqa: E402

QLAB = {"C_vx": r"$C_{\tilde v_x}(r)$", "C_vz": r"$C_{\tilde v_z}(r)$", "C_vy": r"$C_{\tilde v_y}(r)$",
        "C_omega": r"$C_\omega(r)$"}
R0 = {"C_vx": "r0_vx", "C_vz": "r0_vz"}


def parse():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("analysis", nargs="+", help="ANALYSIS.h5 files (optionally ANA.h5:TRAJ.h5)")
    p.add_argument("-o", "--output", default="correlations.png", help="output image")
    p.add_argument("--kind", choices=["radial", "polar"], default="radial")
    p.add_argument("--quantities", default=None,
                   help="radial: comma list of C_vx,C_vz,C_vy,C_omega (default C_vx,C_vz,C_omega)")
    p.add_argument("--group-by", choices=["none", "sigma", "phi"], default="none",
                   help="radial: one row per stress (or phi)")
    p.add_argument("--rmax", type=float, help="largest r/a_s shown")
    p.add_argument("--min-pairs", type=float, default=50,
                   help="radial: drop r bins with fewer pairs than this (default 50; 0 keeps all)")
    p.add_argument("--no-band", action="store_true", help="radial: no error band")
    p.add_argument("--pops", default="inside_inside,inside_outside",
                   help="polar: comma list of all, inside_inside, inside_outside (default the last two)")
    p.add_argument("--linthresh", type=float, help="polar: SymLogNorm linear range (default 1%% of max|C|)")
    p.add_argument("--min-count", type=float, default=1, help="polar: hide bins with fewer pairs (default 1)")
    return p.parse_args()


def load(spec):
    path, tp = L.split_spec(spec)
    f = L.open_h5(path, "analysis")
    if "correlations" not in f:
        raise L.InputError(f"{path}: missing group /correlations (was `lfdem analyze` run with --no-correlations?)")
    phi, sigma = L.state_of_analysis(path, tp)
    lab = os.path.basename(path) if phi is None else rf"$\phi$ = {phi:.3f}, $\sigma/\sigma_0$ = {sigma:g}"
    return path, f, phi, sigma, lab


def radial(a, items):
    qs = (a.quantities or "C_vx,C_vz,C_omega").split(",")
    for q in qs:
        if q not in QLAB:
            raise L.InputError(f"--quantities: unknown {q} (choose from {', '.join(QLAB)})")
    if a.group_by != "none" and any(it[2] is None for it in items):
        raise L.InputError("--group-by needs phi and sigma of every file (their trajectories were not found)")
    if a.group_by == "none":
        rows = {None: items}
    else:
        key = 3 if a.group_by == "sigma" else 2
        rows = {}
        for it in sorted(items, key=lambda it: (it[key], it[5 - key])):
            rows.setdefault(it[key], []).append(it)
    nr, nc = len(rows), len(qs)
    fig, axes = plt.subplots(nr, nc, figsize=(4.2 * nc, 3.2 * nr), squeeze=False, sharex=True)
    for r, (rk, its) in enumerate(rows.items()):
        cols = L.colors_for(len(its), "series")
        for c, q in enumerate(qs):
            ax = axes[r, c]
            for (path, f, phi, sigma, lab), col in zip(its, cols):
                g = "/correlations/"
                rr = np.asarray(L.need(f, g + "r"), float)
                C = np.asarray(L.need(f, g + q, "C_vy exists in 3D only" if q == "C_vy" else ""), float)
                a_s = float(L.need_attr(f, "/correlations", "a_s"))
                x = rr / a_s
                m = np.isfinite(C)
                npair = np.asarray(f[g + "pair_count"][()], float) if L.has(f, g + "pair_count") else None
                if npair is not None and len(npair) == len(C):
                    m &= npair >= a.min_pairs
                if a.rmax:
                    m &= x <= a.rmax
                if a.group_by == "sigma":
                    lab2 = rf"$\phi$ = {phi:.3f}"
                elif a.group_by == "phi":
                    lab2 = rf"$\sigma/\sigma_0$ = {sigma:g}"
                else:
                    lab2 = lab
                Cm = np.where(m, C, np.nan)  # gaps, not lines, across dropped bins
                ax.plot(x, Cm, "-", color=col, lw=1.3, label=lab2)
                if npair is not None and len(npair) == len(C) and not a.no_band:
                    se = np.sqrt((1 + Cm ** 2) / np.where(npair > 0, npair, np.nan))
                    ax.fill_between(x, Cm - se, Cm + se, color=col, alpha=0.18, lw=0)
                if q in R0:
                    r0 = L.get_attr(f, "/correlations", R0[q])
                    if r0 is not None and np.isfinite(r0):
                        ax.axvline(r0 / a_s, color=col, ls=":", lw=1)
                        ax.plot([r0 / a_s], [0], "o", color=col, ms=4)
                elif q == "C_omega":
                    cn = L.get_attr(f, "/correlations", "C_omega_near")
                    if cn is not None and np.isfinite(cn):
                        ax.plot([x[m][0] if m.any() else 0], [cn], "s", color=col, ms=5, mfc="none")
            ax.axhline(0, color="k", lw=0.6)
            ax.set_ylabel(QLAB[q])
            if r == nr - 1:
                ax.set_xlabel(r"$r/a_s$")
            ttl = QLAB[q]
            if rk is not None:
                ttl += "   (" + (r"$\sigma/\sigma_0$" if a.group_by == "sigma" else r"$\phi$") + f" = {rk:g})"
            ax.set_title(ttl, fontsize=9)
            if c == nc - 1:
                ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    fig.text(0.01, 0.005, r"dotted lines / dots: zero crossing $r_0$;  open squares: near-contact $C_\omega$ "
             rf"(gap $<0.1a_s$);  bins with < {a.min_pairs:g} pairs dropped;  band $\pm\sqrt{{(1+C^2)/n_\mathrm{{pairs}}}}$"
             " (independent-pair error, a lower bound)", fontsize=7)
    fig.tight_layout(rect=(0, 0.025, 1, 1))
    return fig


def polar(a, items):
    pops = a.pops.split(",")
    panels = []
    for path, f, phi, sigma, lab in items:
        g = "/correlations/omega_r_theta/"
        re = np.asarray(L.need(f, g + "r_edges"), float)
        te = np.asarray(L.need(f, g + "theta_edges"), float)
        a_s = float(L.need_attr(f, "/correlations", "a_s"))
        for p in pops:
            if p not in ("all", "inside_inside", "inside_outside"):
                raise L.InputError(f"--pops: unknown population {p}")
            C = np.asarray(L.need(f, g + p, "2D rigid populations only" if p != "all" else ""), float)
            cnt = np.asarray(L.need(f, g + p + "_count"), float)
            if C.shape != (len(re) - 1, len(te) - 1):
                raise L.InputError(f"{path}: {g}{p} has shape {C.shape}, expected [{len(re) - 1}, {len(te) - 1}]")
            C = np.where(cnt >= a.min_count, C, np.nan)
            panels.append((lab, p, re / a_s, te, C))
    vmax = max([np.nanmax(np.abs(P[4])) if np.isfinite(P[4]).any() else 0 for P in panels] + [0])
    if vmax == 0:
        vmax = 1.0
    lt = a.linthresh if a.linthresh else 0.01 * vmax
    norm = SymLogNorm(linthresh=lt, vmin=-vmax, vmax=vmax, base=10)
    nf, npop = len(items), len(pops)
    # rows = populations, columns = files (paper: rows in-in / in-out, columns phi)
    fig, axes = plt.subplots(npop, nf, subplot_kw={"projection": "polar"}, figsize=(3.6 * nf + 1, 3.4 * npop),
                             squeeze=False)
    fig.subplots_adjust(hspace=0.5, wspace=0.35, right=0.8)
    pm = None
    for k, (lab, p, re, te, C) in enumerate(panels):
        ax = axes[k % npop, k // npop]
        Cm = np.ma.masked_invalid(C)
        ax.grid(False)
        pm = ax.pcolormesh(te, re, Cm, cmap="RdBu_r", norm=norm, shading="flat")
        ax.set_title(f"{lab}\n{p.replace('_', '–')} pairs", fontsize=8, pad=14)
        if not np.isfinite(C).any():
            ax.text(0.5, 0.5, "no pairs in this population", transform=ax.transAxes, ha="center", fontsize=8)
        ax.set_rlabel_position(135)
        ax.tick_params(labelsize=6)
        ax.grid(alpha=0.3)
    fig.colorbar(pm, ax=axes.ravel().tolist(), shrink=0.8,
                 label=r"$C_\omega(r,\theta)=\langle\omega'_i\omega'_j\rangle$" + f"  (symmetric log, linear below {lt:.2g})")
    fig.text(0.01, 0.01, r"$\theta$ = atan2($\Delta z$, $\Delta x$) from the flow direction $x$; radius $r/a_s$", fontsize=7)
    return fig


def main():
    a = parse()
    items = [load(s) for s in a.analysis]
    fig = radial(a, items) if a.kind == "radial" else polar(a, items)
    L.save(fig, a.output)
    for it in items:
        it[1].close()
    return 0


if __name__ == "__main__":
    L.run_main(main)
