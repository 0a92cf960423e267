#!/usr/bin/python3
"""Sweep plots over (phi, sigma/sigma0) state points: one ANALYSIS.h5 (or TRAJ.h5) per state.

Inputs: ANALYSIS.h5 files from `lfdem analyze` (their trajectory is found through @source, or
give ANA.h5:TRAJ.h5); plain TRAJ.h5 files are accepted for the rheology-only plots (flow,
eta-phi, state without phi_c). phi and sigma come from the trajectory's /parameters@scene_toml;
eta_r = mean of /observables/viscosity and <gammadot> = mean of /observables/shear_rate over
strain >= the ANALYSIS.h5's @from_strain (--from-strain overrides; the samples are equally spaced
in strain, so mean(eta) = sigma/<gammadot>_time).

--plot (default overview):
  flow      eta_r vs sigma/sigma0 (one curve per phi) and <gammadot> vs sigma, DST onset marked
            (first stress at which <gammadot> decreases with sigma)            [paper Fig. 1 left]
  state     state diagram: simulated points (grey), phi_J(sigma) from Maron-Pierce fits (red),
            DST onset (blue triangles), phi_c(sigma) from the chi_rig peak (magenta stars) [Fig. 1 right]
  eta-phi   eta_r vs phi per stress with the Maron-Pierce fit A(1-phi/phi_J)^-2 (linear fit of
            eta_r^(-1/2) vs phi)
  mrig      <m_rig> vs phi per stress, +-1 std band, inset <N_C>, phi_c dashed    [Fig. "cluster_stats"]
  chi       chi_rig = N(<m^2>-<m>^2) vs phi with the parabola through the 3 largest points
  znet      <Z_net> vs phi per stress
  fperc     f_perc (fraction of frames with a winding k-cluster) vs phi per stress
  map:ATTR  contour map over the (phi, sigma) plane of a /summary attribute (Z_net, f_perc_k3,
            C_omega_near (zero isoline), omega_std, omega_kurtosis, r0_vx, m_rig, chi_rig, ...)
            with the phi_J, DST and phi_c lines  [Figs. "znet_contour", "contours_f_perc_k3",
            "contours_omy_nearest" left, "Pomy" left; Suppl. S2-S4, S9]
  overview  flow, state, eta-phi, mrig, chi, znet, fperc in one figure
--table FILE.csv writes the state points and the derived lines.
"""
import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lfdem_plots as L  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

READINGS = ("member", "interior", "allnbr_rigid", "isolated")


def parse():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inputs", nargs="+", help="ANALYSIS.h5 (or ANA.h5:TRAJ.h5, or TRAJ.h5) per state point")
    p.add_argument("-o", "--output", default="sweep.png", help="output image")
    p.add_argument("--plot", default="overview", help="flow | state | eta-phi | mrig | chi | znet | fperc | map:ATTR | overview")
    p.add_argument("--reading", default="interior", choices=READINGS, help="m_rig reading (default interior = /summary@m_rig)")
    p.add_argument("--k", type=int, help="k of f_perc_k<k> (default 3 in 2D, 4 in 3D)")
    p.add_argument("--from-strain", type=float, help="averaging window start for eta_r, <gammadot>")
    p.add_argument("--mp-points", type=int, default=0, help="Maron-Pierce fit: use only the N largest phi per stress (0 = all)")
    p.add_argument("--mp-min-phi", type=float, default=0.0, help="Maron-Pierce fit: use only phi >= this")
    p.add_argument("--sigma", type=float, action="append", help="only this stress (repeatable) in per-stress plots")
    p.add_argument("--table", help="write the state points and derived lines to this CSV")
    return p.parse_args()


def summary(st, key, need_analysis=True):
    if st["ana"] is None:
        if need_analysis:
            raise L.InputError(f"{st['file']}: a trajectory, not an ANALYSIS.h5: /summary@{key} needs `lfdem analyze`")
        return np.nan
    if key not in st["summary"]:
        raise L.InputError(f"{st['ana']}: missing attribute /summary@{key}")
    return float(st["summary"][key])


def mrig_keys(reading):
    if reading == "interior":
        return "m_rig", "m_rig_std_interior", "chi_rig"
    return f"m_rig_{reading}", f"m_rig_std_{reading}", f"chi_rig_{reading}"


class Sweep:
    def __init__(self, a):
        self.a = a
        self.states = []
        for spec in a.inputs:
            path, tp = L.split_spec(spec)
            self.states.append(L.state_point(path, tp, a.from_strain))
        dims = {s["dim"] for s in self.states}
        if len(dims) > 1:
            raise L.InputError("the inputs mix 2D and 3D systems")
        self.dim = dims.pop()
        self.k = a.k or (3 if self.dim == 2 else 4)
        self.onset_by_phi, self.dst_line = L.dst_analysis(self.states)
        self.phiJ = {}
        for sig, ss in L.groups(self.states, "sigma").items():
            ss = sorted([s for s in ss if s["phi"] >= a.mp_min_phi], key=lambda s: s["phi"])
            if a.mp_points:
                ss = ss[-a.mp_points:]
            r = L.maron_pierce([s["phi"] for s in ss], [s["eta"] for s in ss])
            if r:
                self.phiJ[sig] = r
        self.phic = {}
        self.have_rig = self.dim == 2 and all(s["ana"] for s in self.states)
        if self.have_rig:
            _, _, ck = mrig_keys(a.reading)
            for sig, ss in L.groups(self.states, "sigma").items():
                pc, how = L.chi_peak([s["phi"] for s in ss], [summary(s, ck) for s in ss])
                if pc is not None:
                    self.phic[sig] = (pc, how)
        self.sigmas = sorted({s["sigma"] for s in self.states})
        if a.sigma:
            self.sigmas = [x for x in self.sigmas if any(abs(x - y) <= 1e-9 * max(1, abs(y)) for y in a.sigma)]
            if not self.sigmas:
                raise L.InputError(f"--sigma {a.sigma}: no such stress among the inputs")

    def by_sigma(self):
        g = L.groups(self.states, "sigma")
        return [(s, sorted(g[round(s, 10)], key=lambda x: x["phi"])) for s in self.sigmas]

    # ---------------------------------------------------------------- panels
    def flow(self, ax, ax2=None):
        g = L.groups(self.states, "phi")
        cols = L.colors_for(len(g), "viridis")
        for (phi, ss), col in zip(g.items(), cols):
            ss = sorted(ss, key=lambda s: s["sigma"])
            sg = np.array([s["sigma"] for s in ss])
            eta = np.array([s["eta"] for s in ss])
            err = np.array([s["eta_sem"] for s in ss])
            ax.errorbar(sg, eta, yerr=np.where(np.isfinite(err), err, 0), fmt="o-", ms=4, color=col, label=f"φ={phi:.3f}")
            if phi in self.onset_by_phi:
                so = self.onset_by_phi[phi]
                e0 = [s["eta"] for s in ss if s["sigma"] == so][0]
                ax.plot([so], [e0], "^", ms=10, mfc="none", mec="b", mew=1.5)
            if ax2 is not None:
                ax2.plot(sg, [s["gdot"] for s in ss], "o-", ms=4, color=col, label=f"φ={phi:.3f}")
                if phi in self.onset_by_phi:
                    so = self.onset_by_phi[phi]
                    ax2.plot([so], [s["gdot"] for s in ss if s["sigma"] == so], "^", ms=10, mfc="none", mec="b", mew=1.5)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("σ/σ₀")
        ax.set_ylabel("η_r")
        ax.set_title("flow curves (blue △: DST onset, first dγ̇/dσ < 0)", fontsize=9)
        ax.legend(fontsize=6)
        if ax2 is not None:
            ax2.set_xscale("log")
            ax2.set_yscale("log")
            ax2.set_xlabel("σ/σ₀")
            ax2.set_ylabel("⟨γ̇⟩/γ̇₀")
            ax2.set_title("⟨γ̇⟩ vs σ", fontsize=9)

    def lines(self, ax, logy=True, legend=True):
        f = np.log10 if logy else (lambda v: v)
        if self.phiJ:
            s = sorted(self.phiJ)
            ax.plot([self.phiJ[x][0] for x in s], f(np.array(s)), "o-", color="red", mfc="red", ms=6, lw=1,
                    label="φ_J(σ) Maron–Pierce")
        if self.dst_line:
            ax.plot([p for _, p in self.dst_line], f(np.array([s for s, _ in self.dst_line])), "^-", color="blue",
                    ms=7, lw=1, label="DST onset")
        if self.phic:
            s = sorted(self.phic)
            ax.plot([self.phic[x][0] for x in s], f(np.array(s)), "*-", color="magenta", ms=11, lw=1,
                    label="φ_c(σ) max χ_rig")
        if legend:
            ax.legend(fontsize=6, loc="upper left")

    def state(self, ax):
        ax.scatter([s["phi"] for s in self.states], np.log10([s["sigma"] for s in self.states]), s=25,
                   color="0.6", edgecolors="0.3", label="simulated states", zorder=1)
        self.lines(ax, legend=False)
        ax.legend(fontsize=6, loc="upper left")
        ax.set_xlabel("φ")
        L.log_sigma_axis(ax)
        ax.set_title("state diagram", fontsize=9)

    def eta_phi(self, ax):
        cols = L.colors_for(len(self.sigmas), "plasma")
        for (sig, ss), col in zip(self.by_sigma(), cols):
            phi = np.array([s["phi"] for s in ss])
            eta = np.array([s["eta"] for s in ss])
            ax.plot(phi, eta, "o", color=col, label=f"σ/σ₀={sig:g}")
            if sig in self.phiJ:
                pj, A = self.phiJ[sig]
                x = np.linspace(phi.min(), phi.min() + 0.98 * (pj - phi.min()), 200)
                x = x[A * (1 - x / pj) ** -2 <= 30 * np.nanmax(eta)]
                ax.plot(x, A * (1 - x / pj) ** -2, "-", color=col, lw=1)
                ax.axvline(pj, color=col, ls=":", lw=0.8)
                ax.text(pj, np.nanmax(eta), f" φ_J={pj:.3f}", color=col, fontsize=6,
                        rotation=90, va="top")
        ax.set_yscale("log")
        ax.set_xlabel("φ")
        ax.set_ylabel("η_r")
        ax.set_title("η_r vs φ, Maron–Pierce fits A(1−φ/φ_J)⁻²", fontsize=9)
        ax.legend(fontsize=6)

    def _need_rig(self):
        if self.dim != 2:
            raise L.InputError("rigid-cluster statistics exist for 2D monolayers only")
        for s in self.states:
            if s["ana"] is None:
                raise L.InputError(f"{s['file']}: a trajectory, not an ANALYSIS.h5 (rigidity needs `lfdem analyze`)")

    def mrig(self, ax):
        self._need_rig()
        mk, sk, _ = mrig_keys(self.a.reading)
        cols = L.colors_for(len(self.sigmas), "plasma")
        ins = ax.inset_axes([0.1, 0.58, 0.3, 0.36])
        for (sig, ss), col in zip(self.by_sigma(), cols):
            phi = np.array([s["phi"] for s in ss])
            m = np.array([summary(s, mk) for s in ss])
            sd = np.array([summary(s, sk) for s in ss])
            ax.plot(phi, m, "o-", color=col, ms=4, label=f"σ/σ₀={sig:g}")
            ax.fill_between(phi, m - sd, m + sd, color=col, alpha=0.2, lw=0)
            ins.plot(phi, [summary(s, "N_C") for s in ss], "o-", color=col, ms=3)
            if sig in self.phic:
                ax.axvline(self.phic[sig][0], color=col, ls="--", lw=0.8)
        ins.set_ylabel("⟨N_C⟩", fontsize=7)
        ins.tick_params(labelsize=6)
        ax.set_xlabel("φ")
        ax.set_ylabel(f"⟨m_rig⟩ ({self.a.reading})")
        ax.set_title("rigid fraction (band ±1 std), φ_c dashed; inset ⟨N_C⟩", fontsize=9)
        ax.legend(fontsize=6, loc="center left")

    def chi(self, ax):
        self._need_rig()
        _, _, ck = mrig_keys(self.a.reading)
        cols = L.colors_for(len(self.sigmas), "plasma")
        for (sig, ss), col in zip(self.by_sigma(), cols):
            phi = np.array([s["phi"] for s in ss])
            chi = np.array([summary(s, ck) for s in ss])
            ax.plot(phi, chi, "o-", color=col, ms=4, label=f"σ/σ₀={sig:g}")
            if sig in self.phic:
                pc, how = self.phic[sig]
                if how == "parabola":
                    top = np.argsort(chi)[-3:]
                    c = np.polyfit(phi[top], chi[top], 2)
                    x = np.linspace(phi[top].min(), phi[top].max(), 50)
                    ax.plot(x, np.polyval(c, x), "-", color=col, lw=2, alpha=0.5)
                ax.plot([pc], [np.nanmax(chi)], "*", color="magenta", ms=11, mec="k", mew=0.4)
        ax.set_xlabel("φ")
        ax.set_ylabel(f"χ_rig ({self.a.reading})")
        ax.set_title("χ_rig = N(⟨m²⟩−⟨m⟩²); ★ φ_c (parabola through 3 largest)", fontsize=9)
        ax.legend(fontsize=6)

    def vs_phi(self, ax, key, ylab, title):
        cols = L.colors_for(len(self.sigmas), "plasma")
        for (sig, ss), col in zip(self.by_sigma(), cols):
            ax.plot([s["phi"] for s in ss], [summary(s, key) for s in ss], "o-", color=col, ms=4, label=f"σ/σ₀={sig:g}")
        ax.set_xlabel("φ")
        ax.set_ylabel(ylab)
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=6)

    def znet(self, ax):
        self.vs_phi(ax, "Z_net", "⟨Z_net⟩", "frictional contact number of the network")
        if self.dim == 2:
            ax.axhline(3, color="k", ls=":", lw=0.8)
        else:
            ax.axhline(4, color="k", ls=":", lw=0.8)

    def fperc(self, ax):
        self.vs_phi(ax, f"f_perc_k{self.k}", f"f_perc (k≥{self.k})", f"fraction of frames with a winding k≥{self.k} cluster")

    def map(self, ax, key):
        val = [summary(s, key) for s in self.states]
        L.state_map(ax, [s["phi"] for s in self.states], [s["sigma"] for s in self.states], val, key,
                    zero_line=key.startswith("C_omega"), diverging=key.startswith("C_omega"))
        self.lines(ax)
        L.log_sigma_axis(ax)
        ax.set_title(f"{key} over the state diagram", fontsize=9)

    def table(self, path):
        keys = ["file", "traj", "phi", "sigma", "eta", "eta_sem", "gdot", "dst", "dgdot_neg"]
        skeys = sorted({k for s in self.states for k in s["summary"]})
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(keys + skeys)
            for s in sorted(self.states, key=lambda s: (s["sigma"], s["phi"])):
                w.writerow([s.get(k, "") for k in keys] + [s["summary"].get(k, "") for k in skeys])
            w.writerow([])
            w.writerow(["# line", "sigma", "phi", "extra"])
            for sig, (pj, A) in sorted(self.phiJ.items()):
                w.writerow(["phi_J", sig, pj, f"A={A}"])
            for sig, phi in self.dst_line:
                w.writerow(["dst_onset", sig, phi, ""])
            for sig, (pc, how) in sorted(self.phic.items()):
                w.writerow(["phi_c", sig, pc, how])
        print(f"wrote {path}")


def main():
    a = parse()
    sw = Sweep(a)
    kind = a.plot
    if kind == "flow":
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4))
        sw.flow(ax, ax2)
    elif kind == "overview":
        panels = ["flow", "state", "eta-phi", "znet", "fperc"]
        if sw.have_rig:
            panels[3:3] = ["mrig", "chi"]
        n = len(panels)
        nc = 3
        nr = (n + nc - 1) // nc
        fig, axes = plt.subplots(nr, nc, figsize=(5 * nc, 4 * nr), squeeze=False)
        axes = axes.ravel()
        for ax in axes[n:]:
            ax.set_visible(False)
        for ax, p in zip(axes, panels):
            if p in ("znet", "fperc") and any(s["ana"] is None for s in sw.states):
                ax.text(0.5, 0.5, f"{p}: needs ANALYSIS.h5 inputs", transform=ax.transAxes, ha="center")
                continue
            {"flow": lambda: sw.flow(ax), "state": lambda: sw.state(ax), "eta-phi": lambda: sw.eta_phi(ax),
             "mrig": lambda: sw.mrig(ax), "chi": lambda: sw.chi(ax), "znet": lambda: sw.znet(ax),
             "fperc": lambda: sw.fperc(ax)}[p]()
    else:
        fig, ax = plt.subplots(figsize=(6, 4.5))
        if kind == "state":
            sw.state(ax)
        elif kind == "eta-phi":
            sw.eta_phi(ax)
        elif kind == "mrig":
            sw.mrig(ax)
        elif kind == "chi":
            sw.chi(ax)
        elif kind == "znet":
            sw.znet(ax)
        elif kind == "fperc":
            sw.fperc(ax)
        elif kind.startswith("map:"):
            sw.map(ax, kind[4:])
        else:
            raise L.InputError(f"--plot {kind}: unknown (see --help)")
    fig.tight_layout()
    L.save(fig, a.output)
    if a.table:
        sw.table(a.table)
    for sig, (pj, A) in sorted(sw.phiJ.items()):
        print(f"sigma/sigma0 = {sig:g}: phi_J = {pj:.4f} (A = {A:.3g})")
    for sig, phi in sw.dst_line:
        print(f"sigma/sigma0 = {sig:g}: DST onset phi = {phi:.4f}")
    for sig, (pc, how) in sorted(sw.phic.items()):
        print(f"sigma/sigma0 = {sig:g}: phi_c = {pc:.4f} ({how})")
    return 0


if __name__ == "__main__":
    L.run_main(main)
