#!/usr/bin/python3
"""Sweep plots over (phi, sigma/sigma0) state points.

Two kinds of input:
  --sweep DIR   a sweep folder after `lfdem sweep collect DIR`: the points and the lines of the
                state diagram are read from DIR/sweep.h5 exactly as collect found them (phi_J with
                its bootstrap error, DST onset, phi_c only where an interior chi_rig peak exists,
                "no peak in range" otherwise); nothing is refitted. Shear-jammed points are drawn
                as black crosses, unfinished ones as grey plus signs. (`plot_sweep_dir.py DIR`
                draws every figure of a sweep at once.)
  FILES         one ANALYSIS.h5 (or ANA.h5:TRAJ.h5, or TRAJ.h5) per state point: phi and sigma from
                the trajectory's /parameters@scene_toml, eta_r and <gammadot> = means over strain >=
                the ANALYSIS.h5's @from_strain (--from-strain overrides); the lines are fitted here
                with the same rules as collect but without bootstrap errors (phi_c: interior peak
                only).

--plot (default overview):
  flow      eta_r vs sigma/sigma0 (one curve per phi, block standard errors) and <gammadot> vs
            sigma, DST onset marked (first stress at which <gammadot> decreases)  [paper Fig. 1 left]
  state     state diagram: simulated points, phi_J(sigma) Maron-Pierce (red, +-error), DST onset
            (blue triangles), phi_c(sigma) chi_rig peak (magenta stars, +-error)   [Fig. 1 right]
  eta-phi   eta_r vs phi per stress with the Maron-Pierce fit A(1-phi/phi_J)^-2
  mrig      <m_rig> vs phi per stress, +-1 std band (clipped to [0, 1]), inset <N_C>, phi_c dashed
                                                                               [Fig. "cluster_stats"]
  chi       chi_rig = N(<m^2>-<m>^2) vs phi (+- bootstrap error with --sweep) with the parabola
            through the 3 largest points drawn where it gives phi_c
  znet      <Z_net> vs phi per stress (Z_iso = 3 in 2D, 4 in 3D dotted)
  fperc     f_perc (fraction of frames with a winding k-cluster) vs phi per stress
  map:ATTR  contour map over the simulated (phi, sigma) plane of a point quantity (Z_net with the
            Z_iso isoline, f_perc_k3, C_omega_near with its zero isoline, omega_std, omega_kurtosis,
            r0_vx, m_rig_<reading>, chi_rig_<reading>, ...) with the three lines
            [Figs. "znet_contour", "contours_f_perc_k3", "contours_omy_nearest" left, "Pomy" left;
            Suppl. S2-S4, S9]
  overview  flow, state, eta-phi, mrig, chi, znet, fperc in one figure
--table FILE.csv writes the state points to FILE.csv and the lines to FILE_lines.csv.
The m_rig reading (--reading, default member = /summary@m_rig, the one `lfdem analyze` reports
first and the one whose counts match the paper's) picks m_rig, chi_rig and phi_c.
"""
import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lfdem_plots as L  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

READINGS = L.READINGS
PLOTS = ("flow", "state", "eta-phi", "mrig", "chi", "znet", "fperc", "overview")
S_LAB = r"$\sigma/\sigma_0$"


def add_args(p):
    p.add_argument("--reading", default=L.DEFAULT_READING, choices=READINGS + tuple(L.READING_ALIASES),
                   help="m_rig reading for m_rig, chi_rig, phi_c (default %(default)s)")
    p.add_argument("--k", type=int, help="k of f_perc_k<k> (default 3 in 2D, 4 in 3D)")
    p.add_argument("--sigma", type=float, action="append", help="only this stress (repeatable) in per-stress plots")


def parse():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inputs", nargs="*", help="ANALYSIS.h5 (or ANA.h5:TRAJ.h5, or TRAJ.h5) per state point")
    p.add_argument("--sweep", metavar="DIR", help="a sweep folder with DIR/sweep.h5 (lfdem sweep collect)")
    p.add_argument("-o", "--output", default="sweep.png", help="output image")
    p.add_argument("--plot", default="overview", help=" | ".join(PLOTS) + " | map:ATTR")
    add_args(p)
    p.add_argument("--from-strain", type=float, help="FILES: averaging window start for eta_r, <gammadot>")
    p.add_argument("--mp-points", type=int, default=0, help="FILES: Maron-Pierce fit on the N largest phi per stress (0 = all)")
    p.add_argument("--mp-min-phi", type=float, default=0.0, help="FILES: Maron-Pierce fit on phi >= this only")
    p.add_argument("--table", help="write the state points to this CSV (and the lines to <name>_lines.csv)")
    a = p.parse_args()
    if bool(a.inputs) == bool(a.sweep):
        p.error("give either --sweep DIR or ANALYSIS.h5 files (not both)")
    return a


def fin(x):
    return x is not None and np.isfinite(x)


def outside_legend(ax, width=42, **kw):
    """Legend to the right of the axes (never over the data), long entries wrapped."""
    import textwrap
    h, lab = ax.get_legend_handles_labels()
    if h:
        lab = ["\n".join(textwrap.wrap(t, width)) if "$" not in t or len(t) > 60 else t for t in lab]
        ax.legend(h, lab, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **kw)


class Sweep:
    """State points + state-diagram lines, from sweep.h5 (from_sweep) or ANALYSIS.h5 files (from_files).

    states: dicts with phi, sigma, eta, eta_sem, gdot, gdot_sem, q (point quantities by the
    sweep.h5 /points names), state (done | jammed | ...), name, ana, traj, dst (above the DST
    onset at that phi). phiJ: {sigma: dict(phiJ, err, A, note, upper)}. dst_line: [(sigma, phi)].
    onset_by_phi: {phi: sigma}. phic: {sigma: dict(found, phic, err, note)} for the reading.
    """

    def __init__(self, reading=L.DEFAULT_READING, k=None, sigma_sel=None):
        self.reading = L.READING_ALIASES.get(reading, reading)
        self.k_opt = k
        self.sigma_sel = sigma_sel

    # ------------------------------------------------------------ construction
    @classmethod
    def from_sweep(cls, d, **kw):
        sw = cls(**kw)
        S = L.read_sweep_dir(d)
        # the sweep folder's name, not where it lies on this machine (figures get committed)
        f = os.path.abspath(S["file"])
        sw.source = f"{os.path.basename(os.path.dirname(f))}/{os.path.basename(f)} (lfdem sweep collect)"
        sw.from_strain = S["from_strain"]
        sw.states = []
        for p in S["points"]:
            st = dict(phi=p["phi"], sigma=p["sigma"], eta=p["eta_r"], eta_sem=p.get("eta_r_sem", np.nan),
                      gdot=p["gammadot"], gdot_sem=p.get("gammadot_sem", np.nan), q=p, state=p.get("state", "done"),
                      name=p.get("name", ""), ana=p["ana"], traj=p["traj"], dim=int(p["dim"]) if fin(p["dim"]) else None,
                      stationary=p.get("stationary", np.nan))
            sw.states.append(st)
        dims = {s["dim"] for s in sw.states if s["dim"] is not None}
        if len(dims) != 1:
            raise L.InputError(f"{S['file']}: {'no finished point' if not dims else 'points of mixed dimension'}")
        sw.dim = dims.pop()
        ln, nt = S["lines"], S["notes"]
        sig = ln["sigma"]
        sw.phiJ = {}
        for i, s in enumerate(sig):
            sw.phiJ[s] = dict(phiJ=ln["phiJ"][i], err=ln["phiJ_err"][i], A=ln.get("A", np.full(len(sig), np.nan))[i],
                              note=nt.get("mp_note", [""] * len(sig))[i],
                              upper=ln.get("phiJ_upper_jammed", np.full(len(sig), np.nan))[i])
        sw.dst_line = [(s, p) for s, p in zip(sig, ln["dst_phi"]) if fin(p)]
        sw.onset_by_phi = {}
        if S["dst"]:
            for ph, so in zip(S["dst"].get("phi", []), S["dst"].get("onset_sigma", [])):
                if fin(so):
                    sw.onset_by_phi[round(float(ph), 10)] = float(so)
        rd = sw.reading
        sw.phic = {}
        if f"phic_{rd}" in ln:
            for i, s in enumerate(sig):
                found = bool(ln.get(f"phic_found_{rd}", np.zeros(len(sig)))[i] > 0.5) and fin(ln[f"phic_{rd}"][i])
                sw.phic[s] = dict(found=found, phic=ln[f"phic_{rd}"][i], err=ln.get(f"phic_err_{rd}", np.full(len(sig), np.nan))[i],
                                  note=nt.get(f"phic_note_{rd}", [""] * len(sig))[i])
        sw._finish()
        return sw

    @classmethod
    def from_files(cls, inputs, from_strain=None, mp_points=0, mp_min_phi=0.0, **kw):
        sw = cls(**kw)
        sw.source = "ANALYSIS.h5 files (lines fitted by plot_sweep.py)"
        sw.states = []
        for spec in inputs:
            path, tp = L.split_spec(spec)
            s = L.state_point(path, tp, from_strain)
            q = dict(s["summary"])
            q.update(phi=s["phi"], sigma=s["sigma"], eta_r=s["eta"], gammadot=s["gdot"])
            sw.states.append(dict(phi=s["phi"], sigma=s["sigma"], eta=s["eta"], eta_sem=s["eta_sem"], gdot=s["gdot"],
                                  gdot_sem=np.nan, q=q, state="done", name=os.path.basename(path), ana=s["ana"],
                                  traj=s["traj"], dim=s["dim"], stationary=np.nan, file=path, from_strain=s["from_strain"]))
        sw.from_strain = sw.states[0]["from_strain"]
        dims = {s["dim"] for s in sw.states}
        if len(dims) > 1:
            raise L.InputError("the inputs mix 2D and 3D systems")
        sw.dim = dims.pop()
        sw.onset_by_phi, sw.dst_line = L.dst_analysis(sw.states)
        sw.phiJ = {}
        for sig, ss in L.groups(sw.states, "sigma").items():
            ss = sorted([s for s in ss if s["phi"] >= mp_min_phi], key=lambda s: s["phi"])
            if mp_points:
                ss = ss[-mp_points:]
            r = L.maron_pierce([s["phi"] for s in ss], [s["eta"] for s in ss])
            sw.phiJ[sig] = dict(phiJ=r[0] if r else np.nan, err=np.nan, A=r[1] if r else np.nan,
                                note=f"unweighted fit of {len(ss)} points" if r else "no fit", upper=np.nan)
        sw.phic = {}
        if sw.dim == 2 and all(s["ana"] for s in sw.states):
            ck = f"chi_rig_{sw.reading}"
            for sig, ss in L.groups(sw.states, "sigma").items():
                pc, how = L.chi_peak([s["phi"] for s in ss], [s["q"].get(ck, np.nan) for s in ss])
                sw.phic[sig] = dict(found=pc is not None, phic=pc if pc is not None else np.nan, err=np.nan,
                                    note=how if pc is None else "parabola through the 3 largest chi_rig")
        sw._finish()
        return sw

    def _finish(self):
        self.k = self.k_opt or (3 if self.dim == 2 else 4)
        for s in self.states:
            s["jammed"] = s["state"] == "jammed"
            s["ok"] = s["state"] == "done" and fin(s["eta"])
            on = self.onset_by_phi.get(round(s["phi"], 10)) if fin(s["phi"]) else None
            s["dst"] = on is not None and fin(s["sigma"]) and s["sigma"] > on
        self.done = [s for s in self.states if s["ok"]]
        if not self.done:
            raise L.InputError(f"{self.source}: no finished state point")
        self.jammed = [s for s in self.states if s["jammed"]]
        self.unfinished = [s for s in self.states if not s["ok"] and not s["jammed"]]
        self.have_rig = self.dim == 2 and all(s["ana"] or "m_rig_interior" in s["q"] for s in self.done) and \
            all(fin(s["q"].get(f"m_rig_{self.reading}", np.nan)) for s in self.done)
        self.sigmas = sorted({s["sigma"] for s in self.done})
        if self.sigma_sel:
            self.sigmas = [x for x in self.sigmas if any(abs(x - y) <= 1e-9 * max(1, abs(y)) for y in self.sigma_sel)]
            if not self.sigmas:
                raise L.InputError(f"--sigma {self.sigma_sel}: no such stress among the points")
        self.phi_range = (min(s["phi"] for s in self.states if fin(s["phi"])),
                          max(s["phi"] for s in self.states if fin(s["phi"])))

    def by_sigma(self):
        g = L.groups(self.done, "sigma")
        return [(s, sorted(g[round(s, 10)], key=lambda x: x["phi"])) for s in self.sigmas if round(s, 10) in g]

    def q(self, st, key):
        v = st["q"].get(key)
        if v is None:
            if st["ana"] is None and st["q"].get("m_rig_interior") is None:
                raise L.InputError(f"{st.get('file', st['name'])}: a trajectory, not an ANALYSIS.h5: {key} needs `lfdem analyze`")
            raise L.InputError(f"{st.get('file', st['name'])}: no quantity {key} (/summary@{key} or sweep.h5 /points/{key})")
        return float(v)

    def colours(self, n):
        return L.colors_for(n, "series")

    def phic_found(self):
        return {s: p for s, p in self.phic.items() if p["found"]}

    def phic_missing(self):
        return sorted(s for s, p in self.phic.items() if not p["found"])

    # ---------------------------------------------------------------- panels
    def flow(self, ax, ax2=None):
        g = L.groups(self.done, "phi")
        jam = L.groups(self.jammed, "phi") if self.jammed else {}
        cols = self.colours(len(g))
        for (phi, ss), col in zip(g.items(), cols):
            ss = sorted(ss, key=lambda s: s["sigma"])
            sg = np.array([s["sigma"] for s in ss])
            eta = np.array([s["eta"] for s in ss])
            err = np.array([s["eta_sem"] for s in ss])
            lab = rf"$\phi$ = {phi:.3f}"
            if phi in jam:
                lab += rf" (jammed at {S_LAB} = " + ", ".join(f"{s['sigma']:g}" for s in jam[phi]) + ")"
            ax.errorbar(sg, eta, yerr=np.where(np.isfinite(err), err, 0), fmt="o-", ms=4, color=col, capsize=2, label=lab)
            so = self.onset_by_phi.get(phi)
            if so is not None:
                e0 = [s["eta"] for s in ss if abs(s["sigma"] - so) < 1e-9 * max(1, so)]
                if e0:
                    ax.plot([so], e0[:1], "^", ms=11, mfc="none", mec="#0072B2", mew=1.8, zorder=5)
            if ax2 is not None:
                gd = np.array([s["gdot"] for s in ss])
                ge = np.array([s["gdot_sem"] for s in ss])
                ax2.errorbar(sg, gd, yerr=np.where(np.isfinite(ge), ge, 0), fmt="o-", ms=4, color=col, capsize=2, label=lab)
                if so is not None:
                    g0 = [s["gdot"] for s in ss if abs(s["sigma"] - so) < 1e-9 * max(1, so)]
                    if g0:
                        ax2.plot([so], g0[:1], "^", ms=11, mfc="none", mec="#0072B2", mew=1.8, zorder=5)
        note = ("△: DST onset" + r" (first $\sigma$ at which $\langle\dot\gamma\rangle$ decreases)" if self.onset_by_phi
                else r"no DST onset found: $\langle\dot\gamma\rangle$ increases with $\sigma$ at every $\phi$")
        for a_, yl in ((ax, L.label("eta_r")), (ax2, L.label("gammadot"))):
            if a_ is None:
                continue
            a_.set_xscale("log")
            a_.set_yscale("log")
            a_.set_xlabel(S_LAB)
            a_.set_ylabel(yl)
            L.nice_log_axis(a_, "x")
            L.nice_log_axis(a_, "y")
            a_.text(0.02, 0.98, note, transform=a_.transAxes, va="top", fontsize=7,
                    color="#0072B2" if self.onset_by_phi else "0.25")
        ax.set_title("flow curves", fontsize=9)
        if ax2 is not None:
            ax2.set_title(r"shear rate vs stress", fontsize=9)
            outside_legend(ax2)
        else:
            outside_legend(ax)

    def lines(self, ax, legend=True, xmax=None):
        """phi_J (red), DST onset (blue), phi_c (magenta) over a log10(sigma) y axis; phi_J beyond
        xmax (the right edge of the plot) is drawn as an arrow head at xmax with its value in the legend."""
        import matplotlib.patheffects as pe
        halo = [pe.withStroke(linewidth=3, foreground="white")]
        sj = sorted(s for s, v in self.phiJ.items() if fin(v["phiJ"]))
        beyond = []
        if sj:
            x = np.array([self.phiJ[s]["phiJ"] for s in sj])
            e = np.array([self.phiJ[s]["err"] for s in sj])
            y = np.log10(sj)
            inside = x <= xmax if xmax is not None else np.ones(len(x), bool)
            if inside.any():
                ax.errorbar(x[inside], y[inside], xerr=np.where(np.isfinite(e[inside]), e[inside], 0), fmt="o-", color="#D55E00",
                        ms=6, lw=1.3, capsize=3, label=r"$\phi_J(\sigma)$ Maron–Pierce ($\pm$1 s.e.)", zorder=6,
                        path_effects=halo)
            beyond = [(s, v) for s, v, i in zip(sj, x, inside) if not i]
            if beyond:  # an arrow at the right edge of the simulated range: phi_J lies further right
                ax.plot([xmax] * len(beyond), np.log10([b[0] for b in beyond]), ">", color="#D55E00", ms=9,
                        mec="k", mew=0.5, zorder=6, clip_on=False,
                        label=r"$\phi_J$ beyond the simulated $\phi$: " +
                        ", ".join(f"{v:.3f} ({S_LAB} = {s:g})" for s, v in beyond))
        if self.dst_line:
            ax.plot([p for _, p in self.dst_line], np.log10([s for s, _ in self.dst_line]), "^-", color="#0072B2",
                    ms=8, lw=1.3, label="DST onset", zorder=6, path_effects=halo)
        else:
            ax.plot([], [], "^", color="#0072B2", ms=8, mfc="none", label="no DST onset found")
        pf = self.phic_found()
        if pf:
            s = sorted(pf)
            ax.errorbar([pf[x]["phic"] for x in s], np.log10(s), xerr=[pf[x]["err"] if fin(pf[x]["err"]) else 0 for x in s],
                        fmt="*-", color="#CC79A7", ms=13, mec="k", mew=0.5, lw=1.3, capsize=3,
                        label=r"$\phi_c(\sigma)$ peak of $\chi_\mathrm{rig}$" + f" ({self.reading})", zorder=7)
        miss = self.phic_missing()
        if self.dim == 2 and miss:
            ax.plot([], [], "*", color="#CC79A7", mfc="none", ms=11,
                    label=r"no $\chi_\mathrm{rig}$ peak in range at " + S_LAB + " = " + ", ".join(f"{m:g}" for m in miss))
        if legend:
            outside_legend(ax)

    def state(self, ax):
        d = self.done
        ax.scatter([s["phi"] for s in d], np.log10([s["sigma"] for s in d]), s=28, color="0.7", edgecolors="0.3",
                   label="simulated states", zorder=2)
        ns = [s for s in d if s.get("stationary") == 0]
        if ns:
            ax.scatter([s["phi"] for s in ns], np.log10([s["sigma"] for s in ns]), s=70, facecolors="none",
                       edgecolors="0.45", linestyles=":", label=r"$\eta_r$ not stationary over the window", zorder=2)
        if self.jammed:
            ax.scatter([s["phi"] for s in self.jammed], np.log10([s["sigma"] for s in self.jammed]), marker="X", s=70,
                       color="k", edgecolors="w", label="shear-jammed", zorder=3)
            ax.plot([], [], " ", label=r"(a jammed point bounds $\phi_J$ from above)")
        if self.unfinished:
            u = [s for s in self.unfinished if fin(s["phi"]) and fin(s["sigma"])]
            ax.scatter([s["phi"] for s in u], np.log10([s["sigma"] for s in u]), marker="+", s=50, color="0.5",
                       label="unfinished", zorder=3)
        lo, hi = self.phi_range
        pad = 0.08 * (hi - lo or 0.1)  # room for a phi_J just beyond the points, not for extrapolations
        self.lines(ax, legend=False, xmax=hi + pad)
        ax.set_xlim(lo - pad, hi + pad)
        ys = np.log10([s["sigma"] for s in self.states if fin(s["sigma"]) and s["sigma"] > 0])
        ax.set_ylim(ys.min() - 0.2, ys.max() + 0.2)
        ax.set_xlabel(r"$\phi$")
        L.log_sigma_axis(ax)
        ax.set_title("state diagram", fontsize=9)
        outside_legend(ax)

    def eta_phi(self, ax):
        cols = self.colours(len(self.sigmas))
        for (sig, ss), col in zip(self.by_sigma(), cols):
            phi = np.array([s["phi"] for s in ss])
            eta = np.array([s["eta"] for s in ss])
            err = np.array([s["eta_sem"] for s in ss])
            v = self.phiJ.get(sig, {})
            pj, A = v.get("phiJ", np.nan), v.get("A", np.nan)
            lab = f"{S_LAB} = {sig:g}"
            if fin(pj):
                lab += rf": $\phi_J$ = {pj:.3f}" + (rf" $\pm$ {v['err']:.3f}" if fin(v.get("err")) else "")
            ax.errorbar(phi, eta, yerr=np.where(np.isfinite(err), err, 0), fmt="o", color=col, capsize=2, label=lab)
            if fin(pj) and fin(A):
                lo, hi = self.phi_range
                x = np.linspace(phi.min(), min(hi + 0.1 * (hi - lo), pj - 1e-3), 200)  # no far extrapolation
                ax.plot(x, A * (1 - x / pj) ** -2, "-", color=col, lw=1)
        ax.set_yscale("log")
        L.nice_log_axis(ax, "y")
        ax.set_xlabel(r"$\phi$")
        ax.set_ylabel(L.label("eta_r"))
        ax.set_title(r"$\eta_r(\phi)$ with Maron–Pierce fits $A(1-\phi/\phi_J)^{-2}$", fontsize=9)
        outside_legend(ax)

    def _need_rig(self):
        if self.dim != 2:
            raise L.InputError("rigid-cluster statistics exist for 2D monolayers only")
        if not self.have_rig:
            raise L.InputError(f"{self.source}: m_rig_{self.reading} missing for some points (rigidity needs `lfdem analyze`)")

    def mrig(self, ax):
        self._need_rig()
        rd = self.reading
        cols = self.colours(len(self.sigmas))
        ins = ax.inset_axes([0.1, 0.56, 0.32, 0.38])
        top = 0.0
        left = 0.0  # the band's top under the inset (the left 45 % of the phi range)
        lo, hi = self.phi_range
        for (sig, ss), col in zip(self.by_sigma(), cols):
            phi = np.array([s["phi"] for s in ss])
            m = np.array([self.q(s, f"m_rig_{rd}") for s in ss])
            sd = np.array([self.q(s, f"m_rig_std_{rd}") for s in ss])
            ax.plot(phi, m, "o-", color=col, ms=4, label=f"{S_LAB} = {sig:g}")
            ax.fill_between(phi, np.clip(m - sd, 0, 1), np.clip(m + sd, 0, 1), color=col, alpha=0.2, lw=0)
            up = np.clip(m + sd, 0, 1)
            top = max(top, np.nanmax(up))
            under = phi <= lo + 0.45 * (hi - lo)
            if under.any() and np.isfinite(up[under]).any():
                left = max(left, np.nanmax(up[under]))
            ins.plot(phi, [self.q(s, "N_C") for s in ss], "o-", color=col, ms=3)
            pc = self.phic.get(sig)
            if pc and pc["found"]:
                ax.axvline(pc["phic"], color=col, ls="--", lw=1)
        # a fraction: the axis ends at 1 at most; below that, headroom for the inset above the
        # band on the left
        ax.set_ylim(0, min(1.02, max(max(top, 1e-3) * 1.15, left / 0.5)))
        if top == 0:
            ax.text(0.5, 0.3, r"$m_\mathrm{rig}$" + f" ({rd}) = 0 at every point", transform=ax.transAxes,
                    ha="center", fontsize=8, color="0.3")
        ins.set_ylabel(L.label("N_C"), fontsize=7)
        ins.set_xlabel(r"$\phi$", fontsize=7)
        ins.tick_params(labelsize=6)
        ax.set_xlabel(r"$\phi$")
        ax.set_ylabel(L.label(f"m_rig_{rd}"))
        miss = self.phic_missing()
        ax.set_title("rigid fraction; band ±1 std over frames" +
                     (r"; dashed: $\phi_c$" if self.phic_found() else r"; no $\chi_\mathrm{rig}$ peak: no $\phi_c$"),
                     fontsize=9)
        if miss and self.phic_found():
            ax.plot([], [], " ", label=r"no $\phi_c$ at " + ", ".join(f"{m:g}" for m in miss))
        outside_legend(ax)

    def chi(self, ax):
        self._need_rig()
        rd = self.reading
        cols = self.colours(len(self.sigmas))
        drawn = False
        for (sig, ss), col in zip(self.by_sigma(), cols):
            phi = np.array([s["phi"] for s in ss])
            chi = np.array([self.q(s, f"chi_rig_{rd}") for s in ss])
            err = np.array([s["q"].get(f"chi_rig_err_{rd}", np.nan) for s in ss], float)
            pc = self.phic.get(sig)
            lab = f"{S_LAB} = {sig:g}" + ("" if pc is None else
                                          (rf": $\phi_c$ = {pc['phic']:.4f}" + (rf" $\pm$ {pc['err']:.4f}" if fin(pc["err"]) else "")
                                           if pc["found"] else ": no peak in range"))
            ax.errorbar(phi, chi, yerr=np.where(np.isfinite(err), err, 0), fmt="o-", color=col, ms=4, capsize=2, lw=1,
                        label=lab)
            if pc and pc["found"]:
                fit = L.top3_parabola(phi, chi)
                if fit is not None:
                    c, xs = fit
                    x = np.linspace(xs.min(), xs.max(), 60)
                    ax.plot(x, np.polyval(c, x), "-", color=col, lw=2.5, alpha=0.45)
                    xv = -c[1] / (2 * c[0]) if c[0] != 0 else np.nan
                    if not (abs(xv - pc["phic"]) <= max(1e-4, 0.1 * (pc["err"] if fin(pc["err"]) else 0))):
                        print(f"warning: sigma/sigma0 = {sig:g}: the parabola through the 3 largest chi_rig has its "
                              f"vertex at {xv:.4f}, {self.source} says phi_c = {pc['phic']:.4f}", file=sys.stderr)
                    ax.errorbar([pc["phic"]], [np.polyval(c, pc["phic"])], xerr=[pc["err"] if fin(pc["err"]) else 0],
                                fmt="*", color="#CC79A7", ms=14, mec="k", mew=0.5, capsize=3, zorder=6)
                    drawn = True
        ax.set_xlabel(r"$\phi$")
        ax.set_ylabel(L.label(f"chi_rig_{rd}") + r" $= N(\langle m^2\rangle-\langle m\rangle^2)$")
        ax.set_ylim(bottom=0)
        if not any(np.nanmax([self.q(s, f"chi_rig_{rd}") for s in ss] + [0]) > 0 for _, ss in self.by_sigma()):
            ax.text(0.5, 0.3, r"$\chi_\mathrm{rig}$" + f" ({rd}) = 0 at every point", transform=ax.transAxes,
                    ha="center", fontsize=8, color="0.3")
        ax.set_title((r"★ $\phi_c$: vertex of the parabola (thick) through the 3 largest $\chi_\mathrm{rig}$"
                      if drawn else r"no interior $\chi_\mathrm{rig}$ peak at any stress: no $\phi_c$"), fontsize=9)
        outside_legend(ax)

    def vs_phi(self, ax, key, title):
        cols = self.colours(len(self.sigmas))
        for (sig, ss), col in zip(self.by_sigma(), cols):
            ax.plot([s["phi"] for s in ss], [self.q(s, key) for s in ss], "o-", color=col, ms=4, label=f"{S_LAB} = {sig:g}")
        ax.set_xlabel(r"$\phi$")
        ax.set_ylabel(L.label(key))
        ax.set_title(title, fontsize=9)
        outside_legend(ax)

    def znet(self, ax):
        self.vs_phi(ax, "Z_net", "mean frictional contact number of the contact network")
        ziso = 3 if self.dim == 2 else 4
        ax.axhline(ziso, color="k", ls=":", lw=1)
        ax.text(ax.get_xlim()[0], ziso, rf" $Z_\mathrm{{iso}}$ = {ziso}", va="bottom", fontsize=7)

    def fperc(self, ax):
        self.vs_phi(ax, f"f_perc_k{self.k}", rf"fraction of frames with a winding $k\geq{self.k}$ cluster")
        ax.set_ylim(-0.03, 1.03)

    def map(self, ax, key):
        val = [self.q(s, key) for s in self.done]
        iso = (3 if self.dim == 2 else 4) if key == "Z_net" else None
        div = key.startswith("C_omega")
        L.state_map(ax, [s["phi"] for s in self.done], [s["sigma"] for s in self.done], val, L.label(key),
                    zero_line=div, diverging=div, iso=iso,
                    jammed=([s["phi"] for s in self.jammed], [s["sigma"] for s in self.jammed]))
        lo, hi = self.phi_range
        pad = 0.02 * (hi - lo or 1.0)
        self.lines(ax, legend=False, xmax=hi + pad)
        ax.set_xlim(lo - pad, hi + pad)  # the simulated range, never an extrapolated phi_J
        ys = np.log10([s["sigma"] for s in self.states if fin(s["sigma"]) and s["sigma"] > 0])
        ax.set_ylim(ys.min() - 0.1, ys.max() + 0.1)
        L.log_sigma_axis(ax)
        fv = np.asarray(val, float)[np.isfinite(np.asarray(val, float))]
        reached = iso is not None and len(fv) and fv.min() < iso < fv.max()
        extra = {"Z_net": (rf", dashed: $Z$ = {iso}" + ("" if reached else " (not reached)")) if iso else "",
                 "C_omega_near": ", white: zero isoline"}.get(key, "")
        ax.set_title(L.label(key) + extra, fontsize=9)
        outside_legend(ax)
        leg = ax.get_legend()
        if leg is not None:  # the colour bar sits right of the axes: put the legend below instead
            leg.remove()
            h, lab = ax.get_legend_handles_labels()
            ax.legend(h, lab, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=6.5)

    # ---------------------------------------------------------------- tables
    def table(self, path):
        base = os.path.splitext(path)[0]
        keys = sorted({k for s in self.states for k in s["q"] if k not in ("ana", "traj")})
        first = ["name", "state", "phi", "sigma", "eta_r", "eta_r_sem", "gammadot", "dst"]
        keys = first + [k for k in keys if k not in first]
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(keys)
            for s in sorted(self.states, key=lambda s: (s["sigma"], s["phi"])):
                row = dict(s["q"])
                row.update(name=s["name"], state=s["state"], dst=int(s["dst"]), eta_r=s["eta"], eta_r_sem=s["eta_sem"],
                           gammadot=s["gdot"])
                w.writerow([row.get(k, "") for k in keys])
        lp = base + "_lines.csv"
        with open(lp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["sigma", "phiJ", "phiJ_err", "A", "phiJ_note", "phiJ_upper_jammed", "dst_phi",
                        f"phic_{self.reading}", f"phic_err_{self.reading}", "phic_note"])
            dl = dict(self.dst_line)
            for sig in sorted(set(self.phiJ) | set(self.phic) | set(dl)):
                v = self.phiJ.get(sig, {})
                c = self.phic.get(sig, {})
                w.writerow([sig, v.get("phiJ", ""), v.get("err", ""), v.get("A", ""), v.get("note", ""), v.get("upper", ""),
                            dl.get(sig, ""), c.get("phic", "") if c.get("found") else "",
                            c.get("err", "") if c.get("found") else "", c.get("note", "")])
        print(f"wrote {path}\nwrote {lp}")

    def report(self):
        for sig in sorted(self.phiJ):
            v = self.phiJ[sig]
            print(f"sigma/sigma0 = {sig:g}: phi_J = " + (f"{v['phiJ']:.4f}" + (f" +- {v['err']:.4f}" if fin(v["err"]) else "")
                                                         if fin(v["phiJ"]) else f"- ({v['note']})"))
        if not self.dst_line:
            print("no DST onset found")
        for sig, phi in self.dst_line:
            print(f"sigma/sigma0 = {sig:g}: DST onset phi = {phi:.4f}")
        for sig in sorted(self.phic):
            c = self.phic[sig]
            print(f"sigma/sigma0 = {sig:g}: phi_c[{self.reading}] = " +
                  (f"{c['phic']:.4f}" + (f" +- {c['err']:.4f}" if fin(c["err"]) else "") if c["found"] else c["note"]))


def figure(sw, kind):
    """One figure of kind `kind` (PLOTS or map:ATTR) for Sweep `sw`."""
    if kind == "flow":
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4))
        sw.flow(ax, ax2)
    elif kind == "overview":
        panels = ["flow", "state", "eta-phi", "znet", "fperc"]
        if sw.have_rig:
            panels[3:3] = ["mrig", "chi"]
        have_q = all("Z_net" in s["q"] for s in sw.done)
        n = len(panels)
        nc = 2
        nr = (n + nc - 1) // nc
        fig, axes = plt.subplots(nr, nc, figsize=(7.5 * nc, 3.8 * nr), squeeze=False)
        axes = axes.ravel()
        for ax in axes[n:]:
            ax.set_visible(False)
        for ax, p in zip(axes, panels):
            if p in ("znet", "fperc") and not have_q:
                ax.text(0.5, 0.5, f"{p}: needs ANALYSIS.h5 inputs", transform=ax.transAxes, ha="center")
                continue
            {"flow": lambda: sw.flow(ax), "state": lambda: sw.state(ax), "eta-phi": lambda: sw.eta_phi(ax),
             "mrig": lambda: sw.mrig(ax), "chi": lambda: sw.chi(ax), "znet": lambda: sw.znet(ax),
             "fperc": lambda: sw.fperc(ax)}[p]()
    else:
        wide = kind.startswith("map:")
        fig, ax = plt.subplots(figsize=(6.4, 5.4) if wide else (9.0, 4.4))
        f = {"state": sw.state, "eta-phi": sw.eta_phi, "mrig": sw.mrig, "chi": sw.chi, "znet": sw.znet,
             "fperc": sw.fperc}.get(kind)
        if f is not None:
            f(ax)
        elif wide:
            sw.map(ax, kind[4:])
        else:
            raise L.InputError(f"--plot {kind}: unknown (see --help)")
    fig.text(0.005, 0.003, f"data: {sw.source}; window strain ≥ {sw.from_strain:g}", fontsize=6, color="0.4",
             ha="left", va="bottom")
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    return fig


def main():
    a = parse()
    kw = dict(reading=a.reading, k=a.k, sigma_sel=a.sigma)
    if a.sweep:
        sw = Sweep.from_sweep(a.sweep, **kw)
    else:
        sw = Sweep.from_files(a.inputs, a.from_strain, a.mp_points, a.mp_min_phi, **kw)
    L.save(figure(sw, a.plot), a.output)
    if a.table:
        sw.table(a.table)
    sw.report()
    return 0


if __name__ == "__main__":
    L.run_main(main)
