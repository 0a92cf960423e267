"""Shared helpers of the lfdem-kokkos plotting scripts (analysis/plot_*.py).

Run the scripts with Debian's /usr/bin/python3 (matplotlib, numpy, h5py). Inputs:
  * TRAJ.h5      `lfdem run` trajectory, layout in docs/interfaces.md
  * ANALYSIS.h5  `lfdem analyze TRAJ.h5 -o ANALYSIS.h5`, layout in analysis/h5_io.hpp
A missing dataset or attribute raises InputError naming the file and the object; every
script turns it into "plot_x.py: error: ..." on stderr and exit status 2.
"""
import math
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

try:
    import h5py  # noqa: E402
except ImportError:  # pragma: no cover
    sys.stderr.write("lfdem plots need h5py: run with /usr/bin/python3 (Debian python3-h5py)\n")
    raise

try:
    import tomllib  # Python >= 3.11
except ImportError:  # pragma: no cover
    tomllib = None


class InputError(Exception):
    """An input file lacks something a plot needs (message names file and object)."""


# ----------------------------------------------------------------------------- files
def open_h5(path, kind="HDF5 file"):
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file ({kind})")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise InputError(f"{path}: not a readable HDF5 file ({e})")


def fname(f):
    return f.filename


def need(f, path, hint=""):
    """Dataset `path` of open file `f` as a numpy array (InputError if missing)."""
    if path not in f or not isinstance(f[path], h5py.Dataset):
        raise InputError(f"{fname(f)}: missing dataset {path}" + (f" ({hint})" if hint else ""))
    return f[path][()]


def has(f, path):
    return path in f and isinstance(f[path], h5py.Dataset)


def need_attr(f, obj, name, hint=""):
    if obj not in f:
        raise InputError(f"{fname(f)}: missing group {obj}" + (f" ({hint})" if hint else ""))
    a = f[obj].attrs
    if name not in a:
        raise InputError(f"{fname(f)}: missing attribute {obj}@{name}" + (f" ({hint})" if hint else ""))
    v = a[name]
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, np.ndarray) and v.size == 1:
        v = v.reshape(-1)[0]
    return v


def get_attr(f, obj, name, default=None):
    try:
        return need_attr(f, obj, name)
    except InputError:
        return default


def is_trajectory(f):
    return "particles/all/position/value" in f


def is_analysis(f):
    return "summary" in f and "frames" in f


def run_main(main):
    prog = os.path.basename(sys.argv[0])
    try:
        rc = main()
    except InputError as e:
        sys.stderr.write(f"{prog}: error: {e}\n")
        sys.exit(2)
    sys.exit(rc or 0)


def save(fig, out):
    d = os.path.dirname(os.path.abspath(out))
    os.makedirs(d, exist_ok=True)
    dpi = float(os.environ.get("LFDEM_PLOT_DPI", 130))  # plot_sweep_dir.py --dpi sets it for every script
    fig.savefig(out, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    print(f"wrote {out}")


# ----------------------------------------------------------------------------- scene / state
def scene_of(traj):
    """Resolved scene of a trajectory (dict from /parameters@scene_toml)."""
    txt = need_attr(traj, "/parameters", "scene_toml", "written by `lfdem run`")
    if isinstance(txt, bytes):
        txt = txt.decode()
    if tomllib is None:
        raise InputError("this Python has no tomllib (need Python >= 3.11, /usr/bin/python3)")
    try:
        return tomllib.loads(str(txt))
    except Exception as e:
        raise InputError(f"{fname(traj)}: /parameters@scene_toml is not valid TOML ({e})")


def traj_dim(traj):
    d = get_attr(traj, "/parameters", "dim")
    if d is not None:
        return int(d)
    e = need(traj, "/particles/all/box/edges/value")
    return 2 if e[0, 1, 1] == 0 else 3


def find_trajectory(ana, ana_path, explicit=None):
    """Path of the trajectory an ANALYSIS.h5 was made from (its @source), or None."""
    cands = []
    if explicit:
        cands.append(explicit)
    src = get_attr(ana, "/", "source")
    if src:
        src = str(src)
        cands += [src, os.path.join(os.path.dirname(os.path.abspath(ana_path)), src),
                  os.path.join(os.path.dirname(os.path.abspath(ana_path)), os.path.basename(src))]
    for c in cands:
        if c and os.path.exists(c):
            return c
    if explicit:
        raise InputError(f"{explicit}: no such trajectory file")
    return None


def observable(traj, name):
    """(strain, value) of /observables/<name>, strain matched through the step datasets."""
    base = f"/observables/{name}"
    val = np.asarray(need(traj, base + "/value", "written by `lfdem run`"), float)
    st = np.asarray(need(traj, base + "/step"), np.int64)
    s_val = np.asarray(need(traj, "/observables/strain/value", "strain of each sample"), float)
    s_st = np.asarray(need(traj, "/observables/strain/step"), np.int64)
    lut = dict(zip(s_st.tolist(), s_val.tolist()))
    strain = np.array([lut.get(int(s), np.nan) for s in st])
    n = min(len(val), len(strain))
    return strain[:n], val[:n]


def state_point(path, traj_path=None, from_strain=None, phi=None, sigma=None):
    """One (phi, sigma) state of a sweep from an ANALYSIS.h5 and/or a TRAJ.h5.

    Returns a dict with phi, sigma, mode, dim, N, eta (mean /observables/viscosity over strain
    >= from_strain: samples are equally spaced in strain, so this is sigma/<gammadot>_time), eta_sem,
    gdot (mean /observables/shear_rate over the same samples), summary (ANALYSIS.h5 /summary
    attrs, or {}), ana (path or None), traj (path or None).
    """
    f = open_h5(path)
    st = {"file": path, "ana": None, "traj": None, "summary": {}, "phi": phi, "sigma": sigma}
    with f:
        if is_analysis(f):
            st["ana"] = path
            st["summary"] = {k: (v.item() if hasattr(v, "item") else v) for k, v in f["summary"].attrs.items()}
            if from_strain is None:
                from_strain = float(get_attr(f, "/", "from_strain", 0.0))
            traj_path = find_trajectory(f, path, traj_path)
        elif is_trajectory(f):
            traj_path = path
        else:
            raise InputError(f"{path}: neither a trajectory (/particles/all/position/value) nor an "
                             f"analysis file (/summary, /frames)")
    st["from_strain"] = 0.0 if from_strain is None else from_strain
    if traj_path is None:
        if st["phi"] is None or st["sigma"] is None:
            raise InputError(f"{path}: its trajectory (@source) was not found; phi and sigma come from "
                             f"the trajectory's /parameters@scene_toml (pass ANALYSIS.h5:TRAJ.h5)")
        st.update(mode="stress", dim=int(st["summary"].get("dim", 2)), N=int(st["summary"].get("N", 0)),
                  eta=np.nan, eta_sem=np.nan, gdot=np.nan)
        return st
    st["traj"] = traj_path
    with open_h5(traj_path, "trajectory") as t:
        sc = scene_of(t)
        syst, ctl = sc.get("system", {}), sc.get("control", {})
        if st["phi"] is None:
            if "phi" not in syst:
                raise InputError(f"{traj_path}: scene_toml has no [system] phi")
            st["phi"] = float(syst["phi"])
        st["mode"] = ctl.get("mode", "stress")
        if st["sigma"] is None:
            if "value" not in ctl:
                raise InputError(f"{traj_path}: scene_toml has no [control] value")
            st["sigma"] = float(ctl["value"])
        st["dim"] = traj_dim(t)
        st["N"] = int(syst.get("N", 0))
        s, eta = observable(t, "viscosity")
        s2, gd = observable(t, "shear_rate")
        m = s >= st["from_strain"]
        m2 = s2 >= st["from_strain"]
        st["eta"] = float(np.mean(eta[m])) if m.any() else np.nan
        st["eta_sem"] = float(np.std(eta[m]) / math.sqrt(m.sum())) if m.sum() > 1 else np.nan
        st["gdot"] = float(np.mean(gd[m2])) if m2.any() else np.nan
    return st


def state_label(st):
    return f"φ={st['phi']:.3f}, σ/σ₀={st['sigma']:g}"


def state_of_analysis(path, spec_traj=None):
    """(phi, sigma) of an ANALYSIS.h5 for labels; (None, None) if its trajectory is absent."""
    try:
        st = state_point(path, spec_traj)
        return st["phi"], st["sigma"]
    except InputError:
        return None, None


def split_spec(spec):
    """'ANA.h5:TRAJ.h5' -> (ANA.h5, TRAJ.h5); 'ANA.h5' -> (ANA.h5, None)."""
    if ":" in spec and not os.path.exists(spec):
        a, b = spec.split(":", 1)
        return a, b
    return spec, None


# ----------------------------------------------------------------------------- sweep helpers
def groups(states, key):
    out = {}
    for s in states:
        out.setdefault(round(s[key], 10), []).append(s)
    return dict(sorted(out.items()))


def dst_analysis(states):
    """DST classification from stress-controlled flow curves (paper Sec. III).

    For each phi, states sorted by sigma; forward slope d<gdot>/dsigma between consecutive stresses.
    Sets s['dgdot_neg'] (slope to the next stress < 0) and s['dst'] (sigma above the first stress at
    which <gdot> decreases with sigma at that phi, i.e. on or beyond the DST branch). Returns
    (onset_by_phi: {phi: sigma_onset}, onset_line: [(sigma, phi_min)] = smallest phi with
    d<gdot>/dsigma < 0 at each stress, the paper's blue triangles).
    """
    onset_by_phi = {}
    for phi, ss in groups(states, "phi").items():
        ss = sorted(ss, key=lambda s: s["sigma"])
        for s in ss:
            s["dgdot_neg"] = False
            s["dst"] = False
        first = None
        for i in range(len(ss) - 1):
            a, b = ss[i], ss[i + 1]
            if np.isfinite(a["gdot"]) and np.isfinite(b["gdot"]) and b["gdot"] < a["gdot"]:
                a["dgdot_neg"] = True
                if first is None:
                    first = i
        if first is not None:
            onset_by_phi[phi] = ss[first]["sigma"]
            for s in ss[first + 1:]:
                s["dst"] = True
    line = []
    for sig, ss in groups(states, "sigma").items():
        neg = [s["phi"] for s in ss if s.get("dgdot_neg")]
        if neg:
            line.append((sig, min(neg)))
    return onset_by_phi, line


def maron_pierce(phi, eta, min_points=2):
    """Fit eta = A (1 - phi/phi_J)^-2 by a straight line through eta^(-1/2) vs phi.

    Returns (phi_J, A) or None (too few points, or eta^(-1/2) not decreasing with phi).
    """
    phi = np.asarray(phi, float)
    eta = np.asarray(eta, float)
    m = np.isfinite(phi) & np.isfinite(eta) & (eta > 0)
    if m.sum() < min_points or len(np.unique(phi[m])) < 2:
        return None
    slope, icpt = np.polyfit(phi[m], eta[m] ** -0.5, 1)
    if not (slope < 0 and icpt > 0):
        return None
    return -icpt / slope, 1.0 / icpt ** 2


def chi_peak(phi, chi):
    """phi_c = vertex of the parabola through the 3 largest chi points (paper: peak of chi_rig).

    The same rule as `lfdem sweep collect` (analysis/state_diagram.hpp): a peak is reported only
    when it is interior: the largest chi is not at the smallest or largest phi of the stress, the
    parabola through the three largest points is concave and its vertex lies within their phi
    range. Returns (phi_c, "parabola") or (None, "no peak in range: <reason>").
    """
    phi = np.asarray(phi, float)
    chi = np.asarray(chi, float)
    m = np.isfinite(phi) & np.isfinite(chi)
    phi, chi = phi[m], chi[m]
    if len(phi) < 3 or len(np.unique(phi)) < 3:
        return None, f"no peak in range: {len(np.unique(phi))} phi values (need 3)"
    if not np.any(chi > 0):
        return None, "no peak in range: chi_rig = 0 everywhere"
    k = int(np.argmax(chi))
    if phi[k] <= phi.min():
        return None, f"no peak in range: chi_rig is largest at the smallest phi ({phi[k]:g})"
    if phi[k] >= phi.max():
        return None, f"no peak in range: chi_rig is largest at the largest phi ({phi[k]:g})"
    top = np.argsort(chi, kind="stable")[-3:]
    x, y = phi[top], chi[top]
    if len(np.unique(x)) < 3:
        return None, "no peak in range: the three largest chi_rig share a phi"
    a, b, _ = np.polyfit(x, y, 2)
    if not a < 0:
        return None, "no peak in range: the parabola through the three largest chi_rig is not concave"
    xv = -b / (2 * a)
    if not x.min() <= xv <= x.max():
        return None, "no peak in range: the parabola's vertex lies outside the three points"
    return float(xv), "parabola"


def top3_parabola(phi, chi):
    """(coefficients, phi of the 3 points) of the parabola through the 3 largest finite chi, or None."""
    phi = np.asarray(phi, float)
    chi = np.asarray(chi, float)
    m = np.isfinite(phi) & np.isfinite(chi)
    phi, chi = phi[m], chi[m]
    if len(phi) < 3:
        return None
    top = np.argsort(chi, kind="stable")[-3:]
    if len(np.unique(phi[top])) < 3:
        return None
    return np.polyfit(phi[top], chi[top], 2), phi[top]


def state_map(ax, phi, sigma, val, label, cmap="viridis", levels=12, iso=None, zero_line=False,
              logy=True, diverging=False, jammed=None):
    """Filled contour map of `val` over the (phi, sigma/sigma0) plane + simulated state points.

    Triangulated in (phi, log10 sigma) over the simulated points only (no extrapolation); the
    x range is the simulated phi range. `iso` (a value): one labelled black dashed isoline there
    (e.g. Z = 3 in 2D). zero_line: white zero isoline. jammed: (phi, sigma) of shear-jammed
    points, drawn as black crosses. With < 3 states or collinear states only coloured points.
    """
    phi = np.asarray(phi, float)
    sigma = np.asarray(sigma, float)
    val = np.asarray(val, float)
    ok = np.isfinite(phi) & np.isfinite(sigma) & (sigma > 0)
    m = ok & np.isfinite(val)
    xr = (np.min(phi[ok]), np.max(phi[ok])) if ok.any() else (0, 1)
    phi, sigma, val = phi[m], sigma[m], val[m]
    norm = None
    if diverging and len(val):
        vmax = float(np.nanmax(np.abs(val))) or 1.0
        norm = matplotlib.colors.TwoSlopeNorm(vcenter=0.0, vmin=-vmax, vmax=vmax)
        cmap = "RdBu_r"
    mappable = None
    y = np.log10(sigma) if logy else sigma
    if len(phi) >= 3 and len(np.unique(phi)) >= 2 and len(np.unique(y)) >= 2:
        try:
            import matplotlib.tri as mtri
            tri = mtri.Triangulation(phi, y)
            if np.ptp(val) > 0:
                from matplotlib.ticker import MaxNLocator
                if norm is not None:  # round, symmetric levels
                    lev = MaxNLocator(nbins=levels, symmetric=True).tick_values(-norm.vmax, norm.vmax)
                    norm = matplotlib.colors.TwoSlopeNorm(vcenter=0.0, vmin=lev[0], vmax=lev[-1])
                else:
                    lev = MaxNLocator(nbins=levels).tick_values(val.min(), val.max())
                mappable = ax.tricontourf(tri, val, levels=lev, cmap=cmap, norm=norm)
                ax.tricontour(tri, val, levels=mappable.levels, colors="white", linewidths=0.4, alpha=0.6)
                if zero_line and val.min() < 0 < val.max():
                    cs = ax.tricontour(tri, val, levels=[0.0], colors="white", linewidths=2.2)
                    ax.clabel(cs, fmt={0.0: "0"}, fontsize=7)
                if iso is not None and val.min() < iso < val.max():
                    cs = ax.tricontour(tri, val, levels=[iso], colors="k", linewidths=1.8, linestyles="--")
                    ax.clabel(cs, fmt={iso: f"{iso:g}"}, fontsize=8)
        except (RuntimeError, ValueError):
            mappable = None
    sc = ax.scatter(phi, y, c=val if mappable is None else "0.5", cmap=cmap if mappable is None else None,
                    norm=norm if mappable is None else None, s=14 if mappable is not None else 60,
                    edgecolors="k", linewidths=0.4, zorder=3, label="simulated states")
    if jammed is not None and len(jammed[0]):
        jy = np.log10(np.asarray(jammed[1], float)) if logy else np.asarray(jammed[1], float)
        ax.scatter(jammed[0], jy, marker="X", s=60, color="k", edgecolors="w", linewidths=0.6, zorder=4,
                   label="shear-jammed")
    cb = plt.colorbar(mappable if mappable is not None else sc, ax=ax)
    cb.set_label(label)
    if iso is not None:
        cb.ax.axhline(iso, color="k", ls="--", lw=1.5)
    pad = 0.02 * (xr[1] - xr[0] or 1.0)
    ax.set_xlim(xr[0] - pad, xr[1] + pad)
    ax.set_xlabel(r"$\phi$")
    ax.set_ylabel(r"$\sigma/\sigma_0$" if logy else r"$\sigma/\sigma_0$")
    return mappable


# ----------------------------------------------------------------------------- labels, palette
# LaTeX-style (mathtext) axis and colour-bar labels with units of the quantities the scripts draw.
LABELS = {
    "phi": r"$\phi$",
    "sigma": r"$\sigma/\sigma_0$",
    "eta_r": r"$\eta_r$",
    "gammadot": r"$\langle\dot\gamma\rangle/\dot\gamma_0$",
    "Z": r"$Z$ (frictional contacts per particle)",
    "Z_net": r"$\langle Z_\mathrm{net}\rangle$",
    "f_perc_k3": r"$f_\mathrm{perc}$, $k\geq 3$ (fraction of frames)",
    "f_perc_k4": r"$f_\mathrm{perc}$, $k\geq 4$ (fraction of frames)",
    "f_perc_k5": r"$f_\mathrm{perc}$, $k\geq 5$ (fraction of frames)",
    "C_omega_near": r"$C_\omega^\mathrm{near}=\langle\omega'_i\omega'_j\rangle$, gap $<0.1\,a_s$",
    "omega_std": r"std $\tilde\omega$ $[\dot\gamma_0]$,  $\tilde\omega=\omega_y-\dot\gamma/2$",
    "omega_prime_std": r"std $\omega'$,  $\omega'=\tilde\omega/\dot\gamma$",
    "omega_kurtosis": r"excess kurtosis of $\tilde\omega$",
    "r0_vx": r"$r_0/a_s$ (first zero of $C_{\tilde v_x}$)",
    "r0_vz": r"$r_0/a_s$ (first zero of $C_{\tilde v_z}$)",
    "N_C": r"$\langle N_\mathcal{C}\rangle$",
    "largest_cluster": r"largest rigid cluster (particles)",
}
for _rd in ("member", "interior", "allnbr_rigid", "isolated"):
    LABELS["m_rig_" + _rd] = r"$\langle m_\mathrm{rig}\rangle$" + f" ({_rd})"
    LABELS["chi_rig_" + _rd] = r"$\chi_\mathrm{rig}$" + f" ({_rd})"
# The default m_rig reading everywhere (C++ kDefaultReading, /summary@m_rig_reading): cluster
# members, the reading whose counts match the paper's (0.19 = ~380 particles in ~75 clusters).
DEFAULT_READING = "member"
LABELS["m_rig"] = LABELS["m_rig_" + DEFAULT_READING]
LABELS["chi_rig"] = LABELS["chi_rig_" + DEFAULT_READING]


def label(key):
    """Axis label of a quantity (LABELS), else the raw name."""
    return LABELS.get(key, key)


# Okabe & Ito's colour-blind-safe palette, ordered dark blue -> orange -> red, without its yellow
# (invisible on white). Ordered series (stresses, phi) use it in this order.
OKABE_ITO = ["#0072B2", "#56B4E9", "#009E73", "#E69F00", "#D55E00", "#CC79A7", "#000000"]


def colors_for(n, cmap="viridis", lo=0.05, hi=0.95):
    """n line colours: "viridis"/"plasma"/"series" (the default for ordered series) give the
    Okabe-Ito palette for n <= 7 and a yellow-free part of plasma beyond; other names pick that
    colormap between lo and hi."""
    if cmap in ("viridis", "plasma", "series"):
        if n <= len(OKABE_ITO):
            return OKABE_ITO[:n] if n > 2 else [OKABE_ITO[0], OKABE_ITO[4]][:n]
        cmap, lo, hi = "plasma", 0.0, 0.8
    cm = plt.get_cmap(cmap)
    return [cm(x) for x in (np.linspace(lo, hi, n) if n > 1 else [0.5 * (lo + hi)])]


def style():
    """Figure defaults shared by the scripts (sizes, grid-free axes, mathtext)."""
    plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 10, "legend.fontsize": 7,
                         "legend.framealpha": 0.85, "mathtext.fontset": "dejavusans", "savefig.dpi": 130})


style()


# ----------------------------------------------------------------------------- sweep folder
READINGS = ("member", "interior", "allnbr_rigid", "isolated")
READING_ALIASES = {"allnbr": "allnbr_rigid"}


def _strs(obj, name, n):
    v = obj.attrs.get(name)
    if v is None:
        return [""] * n
    v = [x.decode() if isinstance(x, bytes) else str(x) for x in np.atleast_1d(v)]
    return v + [""] * (n - len(v))


def read_sweep_dir(d):
    """What `lfdem sweep collect` wrote into DIR/sweep.h5 (src/app/sweep_collect.hpp), nothing refitted.

    Returns dict: dir, from_strain, strain, points (list of dicts, one per state point: every
    /points column, text columns included, plus ana/traj paths of points/NAME/analysis.h5 and
    traj.h5 when present), lines (dict of /state_diagram arrays and notes), dst (dict phi,
    onset_sigma).
    """
    path = d if d.endswith(".h5") else os.path.join(d, "sweep.h5")
    root = os.path.dirname(os.path.abspath(path))
    f = open_h5(path, "sweep.h5 from `lfdem sweep collect DIR`")
    with f:
        if "points" not in f or "state_diagram" not in f:
            raise InputError(f"{path}: missing group /points or /state_diagram (not written by `lfdem sweep collect`?)")
        P = f["points"]
        cols = {k: np.asarray(P[k][()], float) for k in P if isinstance(P[k], h5py.Dataset)}
        for k in ("phi", "sigma", "eta_r", "gammadot", "dim"):
            if k not in cols:
                raise InputError(f"{path}: missing dataset /points/{k}")
        n = len(cols["phi"])
        text = {k: _strs(P, k, n) for k in P.attrs}
        S = f["state_diagram"]
        lines = {k: np.asarray(S[k][()], float) for k in S if isinstance(S[k], h5py.Dataset)}
        for k in ("sigma", "phiJ", "phiJ_err", "dst_phi"):
            if k not in lines:
                raise InputError(f"{path}: missing dataset /state_diagram/{k}")
        ns = len(lines["sigma"])
        notes = {k: _strs(S, k, ns) for k in S.attrs if k != "description"}
        dst = {}
        if "dst" in f:
            dst = {k: np.asarray(f["dst"][k][()], float) for k in f["dst"] if isinstance(f["dst"][k], h5py.Dataset)}
        out = dict(dir=root, file=path, from_strain=float(f.attrs.get("from_strain", np.nan)),
                   strain=float(f.attrs.get("strain", np.nan)), lines=lines, notes=notes, dst=dst)
    pts = []
    for i in range(n):
        p = {k: v[i] for k, v in cols.items()}
        p.update({k: v[i] for k, v in text.items()})
        name = p.get("name", "")
        pd = os.path.join(root, "points", name) if name else None
        p["ana"] = os.path.join(pd, "analysis.h5") if pd and os.path.exists(os.path.join(pd, "analysis.h5")) else None
        p["traj"] = os.path.join(pd, "traj.h5") if pd and os.path.exists(os.path.join(pd, "traj.h5")) else None
        pts.append(p)
    out["points"] = pts
    return out


# ----------------------------------------------------------------------------- trajectory frames
def read_frame(traj, t=None, strain=None):
    """One frame of a trajectory as a dict (positions, velocities, contacts, box, shear rate)."""
    base = "/particles/all/"
    P = traj[base + "position/value"] if base + "position/value" in traj else None
    if P is None:
        raise InputError(f"{fname(traj)}: missing dataset {base}position/value (not a trajectory?)")
    cstrain = np.asarray(need(traj, "/contacts/strain"), float)
    T = min(P.shape[0], len(cstrain), traj[base + "box/edges/value"].shape[0] if base + "box/edges/value" in traj else 0)
    if T == 0:
        need(traj, base + "box/edges/value")
        raise InputError(f"{fname(traj)}: no frames")
    if strain is not None:
        t = int(np.argmin(np.abs(cstrain[:T] - strain)))
    if t is None:
        t = T - 1
    if t < 0:
        t += T
    if not 0 <= t < T:
        raise InputError(f"{fname(traj)}: frame {t} out of range (0..{T - 1})")
    fr = {"t": t, "n_frames": T, "strain": float(cstrain[t])}
    fr["pos"] = np.asarray(P[t], float)
    fr["vel"] = np.asarray(need(traj, base + "velocity/value")[t], float) if has(traj, base + "velocity/value") else None
    fr["omega"] = np.asarray(traj[base + "angular_velocity/value"][t], float) if has(traj, base + "angular_velocity/value") else None
    fr["radius"] = np.asarray(need(traj, base + "radius"), float)
    e = np.asarray(traj[base + "box/edges/value"][t], float)
    fr["lx"], fr["ly"], fr["lz"], fr["delta"] = e[0, 0], e[1, 1], e[2, 2], e[2, 0]
    fr["dim"] = traj_dim(traj)
    if fr["dim"] == 2:
        fr["ly"] = 0.0  # 2D files store a nominal y edge (the monolayer thickness 2 a_max) for viewers
    step = np.asarray(need(traj, base + "position/step"), np.int64)[t]
    fr["step"] = int(step)
    fr["shear_rate"] = np.nan
    if has(traj, "/observables/shear_rate/value"):
        sv = np.asarray(traj["/observables/shear_rate/value"][()], float)
        ss = np.asarray(need(traj, "/observables/shear_rate/step"), np.int64)
        if len(ss):
            k = int(np.argmin(np.abs(ss[:len(sv)] - step)))
            fr["shear_rate"] = float(sv[k])
    start = int(need(traj, "/contacts/start")[t])
    count = int(need(traj, "/contacts/count")[t])
    sl = slice(start, start + count)
    fr["pairs"] = np.asarray(traj["/contacts/pairs"][sl], int).reshape(-1, 2) if count else np.zeros((0, 2), int)
    fr["state"] = np.asarray(need(traj, "/contacts/state")[sl], int) if count else np.zeros(0, int)
    fr["image"] = (np.asarray(traj["/contacts/image"][sl], int).reshape(-1, 3)
                   if count and has(traj, "/contacts/image") else None)
    fr["fn"] = np.asarray(traj["/contacts/normal_force"][sl], float) if count and has(traj, "/contacts/normal_force") else None
    if count and fr["image"] is None:
        fr["image"] = min_image_shifts(fr)
    elif not count:
        fr["image"] = np.zeros((0, 3), int)
    return fr


def min_image_shifts(fr):
    """Image (nx, ny, nz) of p1 per contact by the Box::min_image rule (when /contacts/image is absent)."""
    p = fr["pos"]
    out = np.zeros((len(fr["pairs"]), 3), int)
    for m, (i, j) in enumerate(fr["pairs"]):
        dz = p[j, 2] - p[i, 2]
        dx = p[j, 0] - p[i, 0]
        nz = 0
        if dz > 0.5 * fr["lz"]:
            nz = -1
            dx -= fr["delta"]
        elif dz < -0.5 * fr["lz"]:
            nz = 1
            dx += fr["delta"]
        nx = -int(round(dx / fr["lx"]))
        ny = 0
        if fr["dim"] == 3 and fr["ly"] > 0:
            ny = -int(round((p[j, 1] - p[i, 1]) / fr["ly"]))
        out[m] = (nx, ny, nz)
    return out


def image_vector(fr, img):
    """Real-space shift of an image (nx, ny, nz): nx a_x + ny a_y + nz a_z, a_z = (delta, 0, lz)."""
    img = np.asarray(img, float).reshape(-1, 3)
    return np.stack([img[:, 0] * fr["lx"] + img[:, 2] * fr["delta"], img[:, 1] * fr["ly"], img[:, 2] * fr["lz"]], axis=1)


def frictional_degree(fr):
    """Number of frictional contacts (state 2 or 3) of every particle (k-neighbour degree)."""
    N = len(fr["radius"])
    deg = np.zeros(N, int)
    fric = (fr["state"] == 2) | (fr["state"] == 3)
    for i, j in fr["pairs"][fric]:
        deg[i] += 1
        deg[j] += 1
    return deg


def k_clusters(fr, k):
    """k-neighbour clusters (deg >= k, connected through frictional contacts): label per particle, -1 = none."""
    N = len(fr["radius"])
    deg = frictional_degree(fr)
    parent = np.arange(N)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    fric = (fr["state"] == 2) | (fr["state"] == 3)
    for i, j in fr["pairs"][fric]:
        if deg[i] >= k and deg[j] >= k:
            ri, rj = find(i), find(j)
            if ri != rj:
                parent[max(ri, rj)] = min(ri, rj)
    lab = -np.ones(N, int)
    ids = {}
    for i in range(N):
        if deg[i] >= k:
            r = find(i)
            lab[i] = ids.setdefault(r, len(ids))
    return lab


def rigid_labels_lfdem(fr, lfdem_bin):
    """(3,3) pebble-game cluster label per particle, computed by `lfdem rigidity --json` on the
    frame's frictional network written in the case format (shared/cases/rigidity/FORMAT.md)."""
    import json
    fric = (fr["state"] == 2) | (fr["state"] == 3)
    N = len(fr["radius"])
    lines = [f"N {N}"]
    seen = set()
    rows = []
    for (i, j), s in zip(fr["pairs"][fric], fr["state"][fric]):
        key = (min(i, j), max(i, j))
        if key in seen:
            continue
        seen.add(key)
        rows.append(f"C {i} {j} {2 if s == 2 else 1}")
    lines.append(f"M {len(rows)}")
    lines += rows
    with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as tf:
        tf.write("\n".join(lines) + "\n")
        tmp = tf.name
    try:
        r = subprocess.run([lfdem_bin, "rigidity", tmp, "--json"], capture_output=True, text=True,
                           env=dict(os.environ, OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "1")))
    except OSError as e:
        raise InputError(f"cannot run {lfdem_bin} rigidity: {e}")
    finally:
        os.unlink(tmp)
    if r.returncode != 0:
        raise InputError(f"{lfdem_bin} rigidity failed: {r.stderr.strip()[-400:]}")
    txt = r.stdout[r.stdout.find("{"):]
    try:
        return np.asarray(json.loads(txt)["particle_label"], int)
    except Exception as e:
        raise InputError(f"{lfdem_bin} rigidity --json: unexpected output ({e})")


def unwrap_clusters(fr, lab):
    """Positions (x, z) of cluster members unwrapped through their contacts' images.

    Returns {cluster: (members, xz[n,2], consistent)}; consistent = False when the cluster
    wraps (closes a loop through a periodic image), so its centre of mass is ill-defined.
    """
    out = {}
    xz = fr["pos"][:, [0, 2]]
    sh = image_vector(fr, fr["image"])[:, [0, 2]] if len(fr["pairs"]) else np.zeros((0, 2))
    fric = (fr["state"] == 2) | (fr["state"] == 3)
    adj = {}
    for m, (i, j) in enumerate(fr["pairs"]):
        if not fric[m] or lab[i] < 0 or lab[i] != lab[j]:
            continue
        adj.setdefault(i, []).append((j, sh[m]))
        adj.setdefault(j, []).append((i, -sh[m]))
    for c in sorted(set(lab[lab >= 0].tolist())):
        mem = np.flatnonzero(lab == c)
        off = {int(mem[0]): np.zeros(2)}
        stack = [int(mem[0])]
        ok = True
        while stack:
            i = stack.pop()
            for j, s in adj.get(i, []):
                o = off[i] + s
                if j not in off:
                    off[j] = o
                    stack.append(j)
                elif np.abs(off[j] - o).max() > 1e-6:
                    ok = False
        if len(off) != len(mem):  # members not connected through frictional contacts
            for i in mem:
                off.setdefault(int(i), np.zeros(2))
            ok = False
        out[c] = (mem, np.array([xz[i] + off[int(i)] for i in mem]), ok)
    return out


def cluster_rotation(xz, vxz, w):
    """Omega_C = sum w [(r-R) x (v-V)]_y / sum w |r-R|^2, [(dr)x(dv)]_y = dz dvx - dx dvz
    (same weights as analysis/motion.hpp cluster_rotation; w = a^2)."""
    w = np.asarray(w, float)
    R = (w[:, None] * xz).sum(0) / w.sum()
    V = (w[:, None] * vxz).sum(0) / w.sum()
    d = xz - R
    dv = vxz - V
    den = (w * (d ** 2).sum(1)).sum()
    if den <= 0 or len(w) < 2:
        return R, np.nan
    return R, float((w * (d[:, 1] * dv[:, 0] - d[:, 0] * dv[:, 1])).sum() / den)


def log_sigma_axis(ax):
    """y axis holding log10(sigma/sigma0): label the ticks with sigma/sigma0 itself."""
    from matplotlib.ticker import FixedLocator, FuncFormatter
    lo, hi = ax.get_ylim()
    ticks = [v for v in np.arange(np.floor(lo), np.ceil(hi) + 1) if lo - 1e-9 <= v <= hi + 1e-9]
    minor = [np.log10(m * 10.0 ** e) for e in range(int(np.floor(lo)) - 1, int(np.ceil(hi)) + 1)
             for m in range(2, 10) if lo <= np.log10(m * 10.0 ** e) <= hi]
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_minor_locator(FixedLocator(minor))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{10 ** v:g}"))
    ax.set_ylabel(r"$\sigma/\sigma_0$ (log scale)")


def nice_log_axis(ax, which="y", integer=False):
    """Plain-number tick labels on a log axis (1, 2, 5, 10, ... ; 10^n only for wide ranges), so
    that a range under two decades still has labelled ticks and no "3x10^0" labels."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
    axis = ax.yaxis if which == "y" else ax.xaxis
    lo, hi = (ax.get_ylim() if which == "y" else ax.get_xlim())
    if not (lo > 0 and hi > 0):
        return
    dec = np.log10(hi / lo)

    def fmt(v, _):
        if v <= 0:
            return ""
        if dec > 4:
            e = int(np.round(np.log10(v)))
            return rf"$10^{{{e}}}$" if abs(np.log10(v) - e) < 1e-6 else ""
        return f"{v:g}"

    subs = (1.0,) if dec > 2.5 else ((1.0, 3.0) if dec > 1.2 else (1.0, 2.0, 5.0))
    if dec < 0.7:  # under a decade: plain linear-looking ticks (integers where asked)
        from matplotlib.ticker import MaxNLocator
        axis.set_major_locator(MaxNLocator(nbins=5, integer=integer))
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())
        return
    axis.set_major_locator(LogLocator(base=10, subs=subs))
    axis.set_major_formatter(FuncFormatter(fmt))
    axis.set_minor_locator(LogLocator(base=10, subs=np.arange(2, 10) * 1.0))
    axis.set_minor_formatter(NullFormatter())
