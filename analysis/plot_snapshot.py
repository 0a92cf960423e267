#!/usr/bin/python3
"""One frame of an `lfdem run` trajectory: disks in the x-z box, contacts coloured by state,
particles coloured by cluster, optional non-affine velocity arrows and cluster rotation Omega_C.

Cluster colouring (--clusters):
  rigid     (3,3) pebble-game rigid clusters. Labels are taken from ANALYSIS.h5 dataset
            /frames/rigid_label [n_analysed, N] (matched by /frames/step) when --analysis has it,
            otherwise computed by `lfdem rigidity --json` on this frame (needs --lfdem BIN or $LFDEM_BIN).
  k3, k4..  k-neighbour clusters (>= k frictional contacts, connected), computed here.
  none      no cluster colouring (species colours).
  auto      rigid if labels can be had, else none (default).
Default look (the paper's Fig. "coarse_grained"): particles light grey, members of clusters light
blue outlined in blue, black non-affine velocity arrows (v - gammadot z x) on cluster members with
an arrow-scale key in units of gammadot a_s, no contact lines (--contacts draws them thin,
coloured by state), orange stars at cluster centres of mass with --omega (Omega_C labels on the
--omega-labels largest clusters only). --colour-clusters gives every cluster its own colour.
Representative clusters with their rotation (Fig. "coarse-grained_angvel"): --zoom-cluster N.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lfdem_plots as L  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402

STATE_STYLE = {1: ("frictionless", "0.6", 0.4), 2: ("non-sliding", "#D55E00", 0.8), 3: ("sliding", "#E69F00", 0.8)}
BLUE, FILL = "#0072B2", "#BFD9EE"


def parse():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("traj", help="TRAJ.h5 from `lfdem run`")
    p.add_argument("-o", "--output", default="snapshot.png", help="output image (default snapshot.png)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--frame", type=int, default=-1, help="frame index (default -1 = last; negative from the end)")
    g.add_argument("--strain", type=float, help="frame nearest to this strain")
    p.add_argument("--analysis", help="ANALYSIS.h5 (for per-frame rigid labels /frames/rigid_label if present)")
    p.add_argument("--clusters", default="auto", help="auto | rigid | none | k<K> (e.g. k3)")
    p.add_argument("--lfdem", default=os.environ.get("LFDEM_BIN"), help="lfdem binary for `lfdem rigidity` (or $LFDEM_BIN)")
    p.add_argument("--arrows", action="store_true", help="(default) non-affine velocity arrows of cluster members")
    p.add_argument("--no-arrows", action="store_true", help="no velocity arrows")
    p.add_argument("--arrow-length", type=float, default=2.0,
                   help="length (a_s) of the arrow of the 95th-percentile speed (default 2)")
    p.add_argument("--colour-clusters", "--color-clusters", action="store_true", help="one colour per cluster")
    p.add_argument("--omega-labels", type=int, default=8, help="with --omega: label Omega_C of this many largest clusters")
    p.add_argument("--all-arrows", action="store_true", help="non-affine velocity arrows of every particle")
    p.add_argument("--omega", action="store_true", help="cluster centres of mass (star) and Omega_C rotation arrows")
    p.add_argument("--min-size", type=int, default=3, help="smallest cluster drawn with arrows/Omega_C (default 3)")
    p.add_argument("--contacts", action="store_true", help="draw contact lines coloured by state")
    p.add_argument("--no-contacts", action="store_true", help="(default) no contact lines")
    p.add_argument("--force-width", action="store_true", help="contact line width proportional to normal force")
    p.add_argument("--zoom-cluster", type=int, help="zoom on the n-th largest cluster (0 = largest)")
    p.add_argument("--slab", type=float, help="3D: half-thickness (sim. units) of the y slab drawn (default a_max)")
    return p.parse_args()


def rigid_from_analysis(ana_path, fr):
    with L.open_h5(ana_path, "analysis") as a:
        if not L.has(a, "/frames/rigid_label"):
            return None
        steps = np.asarray(L.need(a, "/frames/step"), float).astype(np.int64)
        k = np.flatnonzero(steps == fr["step"])
        if not len(k):
            return None
        return np.asarray(a["/frames/rigid_label"][int(k[0])], int)


def main():
    a = parse()
    with L.open_h5(a.traj, "trajectory") as t:
        if not L.is_trajectory(t):
            raise L.InputError(f"{a.traj}: missing dataset /particles/all/position/value (not a trajectory)")
        fr = L.read_frame(t, a.frame if a.strain is None else None, a.strain)
        try:
            sc = L.scene_of(t)
            title_state = rf"$\phi$ = {sc['system']['phi']}, $\sigma/\sigma_0$ = {sc['control']['value']:g}"
        except (L.InputError, KeyError, TypeError):
            title_state = ""
        species = np.asarray(t["/particles/all/species"][()]) if L.has(t, "/particles/all/species") else None
    N = len(fr["radius"])
    pos, rad = fr["pos"], fr["radius"]
    lx, lz, delta = fr["lx"], fr["lz"], fr["delta"]
    dim = fr["dim"]
    # 3D: a y slab, cross-section radii
    show = np.ones(N, bool)
    rdraw = rad.copy()
    if dim == 3:
        y0 = 0.5 * fr["ly"]
        w = a.slab if a.slab else rad.max()
        dy = np.abs(pos[:, 1] - y0)
        show = dy < np.minimum(w, rad)
        rdraw = np.sqrt(np.clip(rad ** 2 - dy ** 2, 0, None))

    # cluster labels
    lab, lab_name = None, ""
    mode = a.clusters
    if mode in ("auto", "rigid"):
        if dim == 3:
            if mode == "rigid":
                raise L.InputError("the (3,3) pebble game applies to 2D monolayers only; use --clusters k4")
        else:
            if a.analysis:
                lab = rigid_from_analysis(a.analysis, fr)
                lab_name = "rigid clusters (ANALYSIS.h5 /frames/rigid_label)"
            if lab is None and a.lfdem:
                lab = L.rigid_labels_lfdem(fr, a.lfdem)
                lab_name = "rigid clusters ((3,3) pebble game, lfdem rigidity)"
            if lab is None and mode == "rigid":
                raise L.InputError("no rigid-cluster labels: ANALYSIS.h5 lacks /frames/rigid_label for this frame "
                                   "and no --lfdem BIN (or $LFDEM_BIN) was given to compute them")
    elif mode.startswith("k"):
        try:
            k = int(mode[1:])
        except ValueError:
            raise L.InputError(f"--clusters {mode}: expected auto, rigid, none or k<K>")
        lab = L.k_clusters(fr, k)
        lab_name = f"k≥{k} clusters (≥{k} frictional contacts)"
    elif mode != "none":
        raise L.InputError(f"--clusters {mode}: expected auto, rigid, none or k<K>")

    arrows = not a.no_arrows
    W = 7.0 if N <= 500 else 10.0
    fig, ax = plt.subplots(figsize=(W, W * lz / lx if lx > 0 else W))
    lw_disk = 0.5 if N <= 500 else 0.3
    # particle colours
    base_col = np.array([[0.9, 0.9, 0.9, 1.0]] * N)
    if lab is None and species is not None and len(species) == N:
        base_col[species == 1] = (0.8, 0.8, 0.8, 1.0)
    edge = np.array([[0.55, 0.55, 0.55, 1.0]] * N)
    lwd = np.full(N, lw_disk)
    ncl = 0
    sizes = {}
    if lab is not None:
        ids = sorted(set(lab[lab >= 0].tolist()))
        ncl = len(ids)
        cm = plt.get_cmap("tab20")
        import matplotlib.colors as mcolors
        for n, c in enumerate(ids):
            m = lab == c
            sizes[c] = int(m.sum())
            base_col[m] = cm(n % 20) if a.colour_clusters else mcolors.to_rgba(FILL)
            edge[m] = mcolors.to_rgba(BLUE)
            lwd[m] = 3 * lw_disk
    # draw periodic images that cross the box so the picture is seamless
    X, Z, Rr, C, E, LW = [], [], [], [], [], []
    for nz in (-1, 0, 1):  # Lees-Edwards images: a_z = (delta, lz), then every x copy
        x0 = np.mod(pos[:, 0] + nz * delta, lx)
        z = pos[:, 2] + nz * lz
        for sx in (-1, 0, 1):
            xs = x0 + sx * lx
            v = show  # every copy; the axes clip (zoomed views may leave the box)
            X.append(xs[v]); Z.append(z[v]); Rr.append(rdraw[v]); C.append(base_col[v]); E.append(edge[v])
            LW.append(lwd[v])
    X, Z, Rr = np.concatenate(X), np.concatenate(Z), np.concatenate(Rr)
    C, E, LW = np.concatenate(C), np.concatenate(E), np.concatenate(LW)
    # de-duplicate (the +-lx sweep can hit the same copy twice)
    key = np.round(np.stack([X, Z], 1), 6)
    _, uniq = np.unique(key, axis=0, return_index=True)
    X, Z, Rr, C, E, LW = X[uniq], Z[uniq], Rr[uniq], C[uniq], E[uniq], LW[uniq]
    ec = EllipseCollection(2 * Rr, 2 * Rr, np.zeros_like(Rr), units="xy", offsets=np.stack([X, Z], 1),
                           transOffset=ax.transData, facecolors=C, edgecolors=E, linewidths=LW)
    ax.add_collection(ec)

    # contacts
    handles = []
    if a.contacts and not a.no_contacts and len(fr["pairs"]):
        sh = L.image_vector(fr, fr["image"])
        copies = [np.array([sx * lx + nz * delta, nz * lz]) for nz in (-1, 0, 1) for sx in (-2, -1, 0, 1, 2)]
        fn = fr["fn"]
        fmax = np.nanmax(np.abs(fn)) if fn is not None and len(fn) and np.nanmax(np.abs(fn)) > 0 else 1.0
        for st, (name, col, lw) in STATE_STYLE.items():
            m = (fr["state"] == st)
            if dim == 3:
                m &= show[fr["pairs"][:, 0]] & show[fr["pairs"][:, 1]]
            if not m.any():
                continue
            segs = []
            widths = []
            for idx in np.flatnonzero(m):
                i, j = fr["pairs"][idx]
                pi = pos[i, [0, 2]]
                pj = pos[j, [0, 2]] + sh[idx, [0, 2]]
                w = lw * (0.3 + 2.5 * abs(fn[idx]) / fmax) if a.force_width and fn is not None else lw
                for s in copies:  # every periodic copy of the segment; the axes clip
                    segs.append([pi + s, pj + s])
                    widths.append(w)
            ax.add_collection(LineCollection(segs, colors=col, linewidths=widths, zorder=2))
            handles.append(plt.Line2D([], [], color=col, lw=lw, label=f"{name} ({int(m.sum())})"))

    gd = fr["shear_rate"]
    v_na = None
    if fr["vel"] is not None:
        v_na = fr["vel"][:, [0, 2]].copy()
        if np.isfinite(gd):
            v_na[:, 0] -= gd * pos[:, 2]
    def wrap(R):  # a point into the primary cell (Lees-Edwards: crossing z shifts x by delta)
        nz = np.floor(R[1] / lz)
        return np.array([np.mod(R[0] - nz * delta, lx), R[1] - nz * lz])

    # arrows / cluster rotation
    info = []
    sel_members = None
    vscale, qh = None, None
    if v_na is not None and (arrows or a.all_arrows):
        sp = np.hypot(v_na[:, 0], v_na[:, 1])
        sel = sp[show & (lab >= 0)] if (lab is not None and not a.all_arrows and (lab >= 0).any()) else sp[show]
        v95 = float(np.nanpercentile(sel, 95)) if len(sel) else 0.0
        vscale = a.arrow_length * rad.min() / v95 if v95 > 0 else None  # length per unit speed
    n_lab = 0
    if lab is not None and (arrows or a.omega or a.zoom_cluster is not None):
        if v_na is None and (arrows or a.omega):
            raise L.InputError(f"{a.traj}: missing dataset /particles/all/velocity/value (needed for arrows)")
        uw = L.unwrap_clusters(fr, lab)
        order = sorted(uw, key=lambda c: -len(uw[c][0]))
        if a.zoom_cluster is not None:
            if a.zoom_cluster >= len(order):
                raise L.InputError(f"--zoom-cluster {a.zoom_cluster}: this frame has only {len(order)} clusters")
            zoom_c = order[a.zoom_cluster]
        scale = None
        for c in order:
            mem, xz, ok = uw[c]
            if len(mem) < a.min_size:
                continue
            if ok:  # move the unwrapped cluster so that its centre of mass lies in the box
                R0, _ = L.cluster_rotation(xz, np.zeros_like(xz), rad[mem] ** 2)
                xz = xz + (wrap(R0) - R0)
                uw[c] = (mem, xz, ok)
            xz_draw = xz if ok else pos[mem][:, [0, 2]]  # a wrapping cluster: arrows at the stored positions
            if arrows and not a.all_arrows and vscale is not None:
                vv = v_na[mem]
                qh = ax.quiver(xz_draw[:, 0], xz_draw[:, 1], vv[:, 0], vv[:, 1], angles="xy", scale_units="xy",
                               scale=1 / vscale, width=0.0022 if N <= 500 else 0.0014, color="k", zorder=4)
            if a.omega and v_na is not None:
                R, W = L.cluster_rotation(xz, v_na[mem], rad[mem] ** 2)
                info.append((c, len(mem), W, ok))
                if not ok or not np.isfinite(W):
                    continue
                Rw = wrap(R)
                ax.plot(Rw[0], Rw[1], marker="*", ms=11 if N <= 500 else 8, color="#E69F00", mec="k", mew=0.5, zorder=5)
                n_lab += 1
                if n_lab > a.omega_labels:
                    continue
                rg = max(np.sqrt(((xz - R) ** 2).sum(1).mean()), rad.min())
                # Omega_C < 0 is counter-clockwise in this x (right) - z (up) picture
                sgn = 1.0 if W < 0 else -1.0
                th = np.linspace(0, sgn * 1.4 * np.pi, 40) + np.pi / 2
                ax.plot(Rw[0] + rg * np.cos(th[:-1]), Rw[1] + rg * np.sin(th[:-1]), color="purple", lw=1.3, zorder=5)
                ax.annotate("", xy=(Rw[0] + rg * np.cos(th[-1]), Rw[1] + rg * np.sin(th[-1])),
                            xytext=(Rw[0] + rg * np.cos(th[-3]), Rw[1] + rg * np.sin(th[-3])),
                            arrowprops=dict(arrowstyle="-|>", color="purple", lw=1.3), zorder=5)
                ax.text(Rw[0] + rg, Rw[1] + rg, f"Ω={W:+.2g}", fontsize=7, color="purple", zorder=6, clip_on=True)
        if a.zoom_cluster is not None:
            sel_members = uw[zoom_c]
    if a.all_arrows and v_na is not None:
        vm = np.nanmax(np.hypot(v_na[:, 0], v_na[:, 1])) or 1.0
        m = show
        qh = ax.quiver(pos[m, 0], pos[m, 2], v_na[m, 0], v_na[m, 1], angles="xy", scale_units="xy",
                       scale=1 / vscale if vscale else vm / (6 * rad.min()), width=0.0014, color="k", zorder=4)
    if info:
        print("cluster  size  Omega_C (non-affine)  unwrapped")
        for c, n, W, ok in info:
            print(f"{c:7d} {n:5d}  {W:+.5g}  {'yes' if ok else 'no (wraps: no centre of mass)'}")

    ax.plot([0, lx, lx, 0, 0], [0, 0, lz, lz, 0], color="k", lw=1.0)
    if sel_members is not None:
        mem, xz, ok = sel_members
        lo, hi = xz.min(0) - 2 * rad.max(), xz.max(0) + 2 * rad.max()
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    else:
        ax.set_xlim(0, lx)
        ax.set_ylim(0, lz)
    ax.set_aspect("equal")
    if qh is not None and vscale is not None and np.isfinite(gd) and gd > 0:
        # the key: an arrow of the 95th-percentile speed, labelled in units of gammadot a_s
        ref = a.arrow_length * rad.min() / vscale
        ky = -0.42 / (fig.get_size_inches()[1] * ax.get_position().height)  # at the x label's height, right
        ax.quiverkey(qh, 0.74, ky, ref,
                     rf"$|\tilde v|$ = {ref / (gd * rad.min()):.2g} $\dot\gamma a_s$", labelpos="E", coordinates="axes",
                     fontproperties={"size": 8})
    ax.set_xlabel(r"$x$ (flow)")
    ax.set_ylabel(r"$z$ (gradient)")
    ttl = f"{os.path.basename(a.traj)} frame {fr['t']}/{fr['n_frames'] - 1}, " + rf"$\gamma$ = {fr['strain']:.3g}"
    if title_state:
        ttl += f", {title_state}"
    if lab is not None:
        n_in = int((lab >= 0).sum())
        ttl += f"\n{lab_name}: {ncl} clusters, {n_in}/{N} particles"
        if dim == 3:
            ttl += " (slab)"
    elif dim == 3:
        ttl += "\n(y slab cross-section)"
    ax.set_title(ttl, fontsize=9)
    if handles:
        ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.85)
    L.save(fig, a.output)
    return 0


if __name__ == "__main__":
    L.run_main(main)
