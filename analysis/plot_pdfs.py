#!/usr/bin/python3
"""Angular-velocity distributions from ANALYSIS.h5 files (`lfdem analyze`, group /pdf, /clusters).

--kind inside-outside (default when the files have populations): one panel per file with
  P(omega') overall, inside and outside the population (2D: rigid_<reading>; 3D: k4, k5), each
  with its error envelope (+-1 s.e.; --err frames: standard error over snapshots, *_err_frames,
  default; --err binomial: *_err), log y (paper Fig. "angVel_rig_nonrig"; 3D: Suppl. Fig. S6).
--kind all: P(omega') overall, one panel per phi, one curve per stress; with the trajectories at
  hand, curves of states below the DST onset at that phi are warm (yellow -> dark red with
  stress) and states in the DST region blue (paper Fig. "Pomy" right, Fig. "3d_pomy").
--kind cluster-omega: distribution of the cluster rotation rate Omega_C (/clusters/Omega_nonaffine
  or --lab: Omega_lab), one curve per file (paper Fig. "coarse-grained_angvel").
--kind cluster-size: rigid-cluster size distribution P(s) (/clusters/size, /clusters/count),
  log-log, one curve per file (paper Suppl. Fig. S8).
omega' = (omega_y - gammadot/2)/gammadot. DST classification: see lfdem_plots.dst_analysis.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lfdem_plots as L  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


IN_COL, OUT_COL = "#0072B2", "#D55E00"  # Okabe-Ito blue / vermillion
OM_LAB = r"$\omega'=\tilde\omega/\dot\gamma$"


def parse():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("analysis", nargs="+", help="ANALYSIS.h5 files (optionally ANA.h5:TRAJ.h5)")
    p.add_argument("-o", "--output", default="pdfs.png", help="output image")
    p.add_argument("--kind", choices=["auto", "inside-outside", "all", "cluster-omega", "cluster-size"], default="auto")
    p.add_argument("--pop", help="population name (rigid_member, k4, k5, ...; default: the first in the file)")
    p.add_argument("--err", choices=["frames", "binomial"], default="frames", help="error envelope")
    p.add_argument("--xmax", type=float, help="|omega'| range shown")
    p.add_argument("--lin", action="store_true", help="linear y axis")
    p.add_argument("--bins", type=int, default=40, help="cluster-omega: histogram bins")
    p.add_argument("--lab", action="store_true", help="cluster-omega: lab-frame Omega_lab instead of Omega_nonaffine")
    p.add_argument("--min-cluster-size", type=int, default=1, help="cluster-omega: smallest cluster counted")
    p.add_argument("--ncols", type=int, default=3, help="panels per row")
    p.add_argument("--min-samples", type=int, default=100,
                   help="inside-outside: do not draw a population with fewer samples (default 100)")
    return p.parse_args()


def pops_of(f):
    return sorted(k[len("inside_"):] for k in f["pdf"].keys()
                  if k.startswith("inside_") and not k.endswith("_err") and not k.endswith("_err_frames"))


def envelope(ax, x, y, e, col, label, ls="-"):
    """Curve with a +-e band; empty bins (y <= 0) break the line. On a log axis the band's lower
    edge is cut at a tenth of the smallest positive value of the curve (and the y range is set
    from the curves, not the bands)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    yp = np.where(np.isfinite(y) & (y > 0), y, np.nan)
    ax.plot(x, yp, ls, color=col, lw=1.4, label=label)
    if not np.isfinite(yp).any():
        return
    ymin = np.nanmin(yp)
    if e is not None:
        e = np.where(np.isfinite(e), np.asarray(e, float), 0)
        ok = np.isfinite(yp)
        lo = np.clip(yp - e, 0.1 * ymin, None)
        ax.fill_between(x, np.where(ok, lo, np.nan), np.where(ok, yp + e, np.nan), color=col, alpha=0.25, lw=0)
    lim = getattr(ax, "_lfdem_ylim", [np.inf, 0])
    ax._lfdem_ylim = [min(lim[0], ymin), max(lim[1], np.nanmax(yp))]


def fix_ylim(ax, log, headroom=False):
    """y range from the curves (not the bands); headroom: space above the peak for the legend."""
    lim = getattr(ax, "_lfdem_ylim", None)
    if lim and np.isfinite(lim[0]) and lim[1] > 0:
        top = (lim[1] / lim[0]) ** 0.45 if headroom and log else 3
        ax.set_ylim((0.3 * lim[0], top * lim[1]) if log else (0, (1.6 if headroom else 1.15) * lim[1]))


def grid(n, ncols):
    nc = min(n, ncols)
    nr = (n + nc - 1) // nc
    fig, axes = plt.subplots(nr, nc, figsize=(max(4.4 * nc, 6.8), 3.9 * nr + (0.6 if nr == 1 else 0)), squeeze=False)
    for k in range(n, nr * nc):
        axes.ravel()[k].set_visible(False)
    return fig, axes.ravel()


def main():
    a = parse()
    items = []
    for spec in a.analysis:
        path, tp = L.split_spec(spec)
        f = L.open_h5(path, "analysis")
        phi, sigma = L.state_of_analysis(path, tp)
        items.append(dict(path=path, tp=tp, f=f, phi=phi, sigma=sigma,
                          label=os.path.basename(path) if phi is None else rf"$\phi$ = {phi:.3f}, $\sigma/\sigma_0$ = {sigma:g}"))
    kind = a.kind
    if kind == "auto":
        f0 = items[0]["f"]
        kind = "inside-outside" if "pdf" in f0 and pops_of(f0) else "all"
    suf = "_err_frames" if a.err == "frames" else "_err"

    if kind == "inside-outside":
        fig, axes = grid(len(items), a.ncols)
        for ax, it in zip(axes, items):
            f = it["f"]
            x = np.asarray(L.need(f, "/pdf/omega_prime", "`lfdem analyze` without --no-correlations"), float)
            pops = pops_of(f)
            pop = a.pop or (pops[0] if pops else None)
            if pop is None:
                raise L.InputError(f"{it['path']}: /pdf has no inside_<pop> datasets (no populations)")
            ni = L.get_attr(f, "/pdf", "n_inside_" + pop)
            no = L.get_attr(f, "/pdf", "n_outside_" + pop)
            yin = np.asarray(L.need(f, f"/pdf/inside_{pop}", f"populations: {', '.join(pops)}"), float)
            yout = np.asarray(L.need(f, f"/pdf/outside_{pop}"), float)
            yall = np.asarray(L.need(f, "/pdf/all"), float)
            dx = float(np.mean(np.diff(x))) if len(x) > 1 else 1.0
            beyond = lambda y: max(0.0, 1.0 - float(np.nansum(y)) * dx) if np.nansum(y) > 0 else np.nan  # noqa: E731
            for y, e, col, side, n in ((yin, L.need(f, f"/pdf/inside_{pop}{suf}"), IN_COL, "inside", ni),
                                       (yout, L.need(f, f"/pdf/outside_{pop}{suf}"), OUT_COL, "outside", no)):
                lab = f"{side} {pop}" + (f" (n = {n:.0f})" if n is not None else "")
                if n is not None and n < a.min_samples:  # a histogram of a handful of samples says nothing
                    ax.plot([], [], "-", color=col, alpha=0.4, label=lab + f": < {a.min_samples}, not drawn")
                else:
                    envelope(ax, x, y, e, col, lab)
            envelope(ax, x, yall, L.need(f, "/pdf/all" + suf), "0.2", "all", "--")
            si, so = L.get_attr(f, "/pdf", "std_inside_" + pop), L.get_attr(f, "/pdf", "std_outside_" + pop)
            fmt = lambda v: f"{v:.3g}" if v is not None and np.isfinite(v) else "–"  # noqa: E731
            pct = lambda v: f"{100 * v:.1f} %" if np.isfinite(v) else "–"  # noqa: E731
            half = 0.5 * (x[-1] - x[0] + dx)
            txt = (f"std in {fmt(si)}, out {fmt(so)}\n"
                   f"beyond |ω'| = {half:g}: in {pct(beyond(yin))}, out {pct(beyond(yout))}")
            ax.text(0.02, 0.98, txt, transform=ax.transAxes, va="top", fontsize=6.5,
                    color="#D55E00" if any(v is not None and np.isfinite(v) and v > 0.5 * half for v in (si, so)) else "0.2")
            ax.set_title(it["label"], fontsize=9)
            ax.set_xlabel(OM_LAB)
            ax.set_ylabel(r"$P(\omega')$")
            if not a.lin:
                ax.set_yscale("log")
            fix_ylim(ax, not a.lin, headroom=True)
            ax.set_xlim(-a.xmax, a.xmax) if a.xmax else ax.set_xlim(x[0] - 0.5 * dx, x[-1] + 0.5 * dx)
            ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, borderaxespad=0)
        fig.suptitle(r"$P(\omega')$ inside / outside" + f" (each normalised over all its samples; envelopes ±1 s.e., {a.err})\n"
                     "x range = the histogram range of `lfdem analyze`; the share of samples beyond it is given", fontsize=9)
        fig.tight_layout()

    elif kind == "all":
        have_state = all(it["phi"] is not None for it in items)
        if have_state:
            states = []
            for it in items:
                st = L.state_point(it["path"], it["tp"])
                st["item"] = it
                states.append(st)
            onset, _ = L.dst_analysis(states)
            byphi = L.groups(states, "phi")
        else:
            byphi = {None: [dict(item=it, sigma=0, dst=False) for it in items]}
        fig, axes = grid(len(byphi), a.ncols)
        for ax, (phi, ss) in zip(axes, byphi.items()):
            ss = sorted(ss, key=lambda s: s["sigma"])
            below = [s for s in ss if not s["dst"]]
            above = [s for s in ss if s["dst"]]
            warm = L.colors_for(len(below), "OrRd", 0.45, 0.95) if below else []
            cool = L.colors_for(len(above), "Blues", 0.5, 1.0) if above else []
            for s, col in list(zip(below, warm)) + list(zip(above, cool)):
                f = s["item"]["f"]
                x = np.asarray(L.need(f, "/pdf/omega_prime", "`lfdem analyze` without --no-correlations"), float)
                y = np.asarray(L.need(f, "/pdf/all"), float)
                e = np.asarray(L.need(f, "/pdf/all" + suf), float)
                lab = rf"$\sigma/\sigma_0$ = {s['sigma']:g}" + (" (DST)" if s["dst"] else "") if phi is not None else s["item"]["label"]
                envelope(ax, x, y, e, col, lab)
            ax.set_title(rf"$\phi$ = {phi:.3f}" if phi is not None else r"$P(\omega')$", fontsize=9)
            ax.set_xlabel(OM_LAB)
            ax.set_ylabel(r"$P(\omega')$")
            if not a.lin:
                ax.set_yscale("log")
            fix_ylim(ax, not a.lin, headroom=True)
            if a.xmax:
                ax.set_xlim(-a.xmax, a.xmax)
            ax.legend(fontsize=6, loc="upper right")
        fig.suptitle(r"$P(\omega')$: warm = below the DST onset at that $\phi$, blue = DST region" if have_state
                     else r"$P(\omega')$ (no trajectories found: no DST classification)", fontsize=10)
        fig.tight_layout()

    elif kind == "cluster-size":
        fig, ax = plt.subplots(figsize=(8, 4))
        cols = L.colors_for(len(items), "series")
        for it, col in zip(items, cols):
            f = it["f"]
            sz = np.asarray(L.need(f, "/clusters/size", "2D rigidity analysis only"), float)
            cn = np.asarray(L.need(f, "/clusters/count"), float)
            if cn.sum() == 0:
                continue
            p = cn / cn.sum()
            k = cn > 0  # markers only: no line across sizes that never occur
            e = np.sqrt(cn[k]) / cn.sum()
            ax.errorbar(sz[k], p[k], yerr=[np.minimum(e, 0.9 * p[k]), e], fmt="o", ms=4, color=col, capsize=2,
                        label=f"{it['label']} ({cn.sum():.0f} clusters)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        L.nice_log_axis(ax, "x", integer=True)
        L.nice_log_axis(ax, "y")
        ax.set_xlabel(r"cluster size $s$ (particles)")
        ax.set_ylabel(r"$P(s)$")
        ax.set_title(r"rigid-cluster size distribution (all analysed frames; error $\sqrt{n_s}$)", fontsize=9)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
        fig.tight_layout()

    else:  # cluster-omega
        fig, ax = plt.subplots(figsize=(8, 4))
        name = "Omega_lab" if a.lab else "Omega_nonaffine"
        cols = L.colors_for(len(items), "series")
        data = []
        for it in items:
            f = it["f"]
            W = np.asarray(L.need(f, f"/clusters/{name}", "2D rigidity analysis only"), float)
            if a.min_cluster_size > 1:
                sz = np.asarray(L.need(f, "/clusters/Omega_cluster_size"), float)
                W = W[sz >= a.min_cluster_size]
            data.append(W[np.isfinite(W)])
        allw = np.concatenate(data) if data else np.zeros(0)
        MIN_N = 10  # fewer clusters than this in a file: no histogram for it
        if len(allw) == 0 or max(len(W) for W in data) < MIN_N:
            ax.text(0.5, 0.5, f"{len(allw)} rigid cluster(s) in these files: too few for a distribution "
                    f"(need {MIN_N} in a file)", transform=ax.transAxes, ha="center", fontsize=8)
        else:
            lim = a.xmax or np.nanpercentile(np.abs(allw), 99.5) or 1.0
            edges = np.linspace(-lim, lim, a.bins + 1)
            for it, W, col in zip(items, data, cols):
                if len(W) < MIN_N:
                    if len(W):
                        ax.plot([], [], " ", label=f"{it['label']}: {len(W)} cluster(s), not drawn")
                    continue
                h, _ = np.histogram(W, bins=edges)
                c = 0.5 * (edges[1:] + edges[:-1])
                w = np.diff(edges)
                pdf = h / (len(W) * w)
                err = np.sqrt(h) / (len(W) * w)
                envelope(ax, c, pdf, err, col, f"{it['label']} ({len(W)} clusters)")
            if not a.lin:
                ax.set_yscale("log")
            fix_ylim(ax, not a.lin)
            if not a.lin:
                L.nice_log_axis(ax, "y")
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
        ax.set_xlabel(r"$\Omega_\mathcal{C}$ $[\dot\gamma_0]$ (non-affine)" if not a.lab
                      else r"$\Omega_\mathcal{C}$ $[\dot\gamma_0]$ (lab frame)")
        ax.set_ylabel(r"$P(\Omega_\mathcal{C})$")
        ax.set_title("cluster rotation rate (envelope: Poisson per bin)", fontsize=9)
        fig.tight_layout()
    L.save(fig, a.output)
    for it in items:
        it["f"].close()
    return 0


if __name__ == "__main__":
    L.run_main(main)
