#!/usr/bin/python3
"""Movie of an `lfdem run` trajectory over strain: one picture per frame of the particles in the
x (flow) - z (gradient) box, seamless across the Lees-Edwards periodic images.

Output by its name: .mp4 through ffmpeg (Debian's ffmpeg, installed by scripts/setup.sh), .gif
through Pillow (python3-pil); the default is movie.mp4 where ffmpeg is found, else movie.gif.
Colours follow the snapshots of the paper: grey discs (large ones darker), rigid clusters
(--analysis ANALYSIS.h5 with /frames/rigid_label, 2D) filled in colour and outlined in blue,
optional non-affine velocity arrows (v - gammadot z x) in black and frictional contacts in red.
Frames that the analysis did not cover (before its @from_strain) are drawn without labels and
say so in their title. 3D: the y slab |y - ly/2| < a of each particle, as cross-sections.
"""
import argparse
import os
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lfdem_plots as L  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402


def parse():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("traj", help="TRAJ.h5 from `lfdem run`")
    p.add_argument("-o", "--output", help="movie file, .mp4 (ffmpeg) or .gif (Pillow); default movie.mp4 "
                                          "where ffmpeg is installed, else movie.gif")
    p.add_argument("--analysis", help="ANALYSIS.h5 of `lfdem analyze` (rigid clusters from /frames/rigid_label)")
    p.add_argument("--from-strain", type=float, help="first strain shown (default: the first frame)")
    p.add_argument("--to-strain", type=float, help="last strain shown (default: the last frame)")
    p.add_argument("--every", type=int, default=1, help="use every K-th frame (default 1)")
    p.add_argument("--fps", type=float, default=8, help="frames per second (default 8)")
    p.add_argument("--dpi", type=int, default=100, help="resolution (default 100)")
    p.add_argument("--arrows", action="store_true", help="non-affine velocity arrows of every particle")
    p.add_argument("--contacts", action="store_true", help="draw frictional (non-sliding and sliding) contacts")
    return p.parse_args()


def pick_writer(out, fps):
    ext = os.path.splitext(out)[1].lower()
    if ext == ".mp4":
        if not animation.writers.is_available("ffmpeg") or shutil.which("ffmpeg") is None:
            raise L.InputError(f"{out}: an MP4 needs ffmpeg, which is not on PATH (Debian: apt-get install "
                               f"ffmpeg, as scripts/setup.sh does); or write a .gif")
        return animation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    if ext == ".gif":
        try:
            import PIL  # noqa: F401
        except ImportError:
            raise L.InputError(f"{out}: a GIF needs Pillow (Debian: python3-pil, installed by scripts/setup.sh)")
        return animation.PillowWriter(fps=fps)
    raise L.InputError(f"{out}: unknown movie type '{ext}' (use .mp4 or .gif)")


def read_labels(path, N):
    """{step: label[N]} from ANALYSIS.h5 /frames/rigid_label (rows matched by /frames/step)."""
    with L.open_h5(path, "analysis") as a:
        lab = L.need(a, "/frames/rigid_label", "written by `lfdem analyze` on a 2D trajectory")
        steps = np.asarray(L.need(a, "/frames/step"), float).astype(np.int64)
    lab = np.asarray(lab, int)
    if lab.ndim != 2 or lab.shape[1] != N or lab.shape[0] != len(steps):
        raise L.InputError(f"{path}: /frames/rigid_label is {list(lab.shape)}, expected [{len(steps)}, {N}] "
                           f"(an analysis of another trajectory?)")
    return {int(s): lab[k] for k, s in enumerate(steps)}


def main():
    a = parse()
    out = a.output or ("movie.mp4" if shutil.which("ffmpeg") else "movie.gif")
    writer = pick_writer(out, a.fps)
    if a.every < 1:
        raise L.InputError(f"--every {a.every}: must be >= 1")
    t = L.open_h5(a.traj, "trajectory")
    if not L.is_trajectory(t):
        raise L.InputError(f"{a.traj}: missing dataset /particles/all/position/value (not a trajectory)")
    first = L.read_frame(t, 0)
    T = first["n_frames"]
    strains = np.asarray(L.need(t, "/contacts/strain"), float)[:T]
    sel = np.arange(T)
    if a.from_strain is not None:
        sel = sel[strains[sel] >= a.from_strain - 1e-12]
    if a.to_strain is not None:
        sel = sel[strains[sel] <= a.to_strain + 1e-12]
    sel = sel[::a.every]
    if len(sel) == 0:
        raise L.InputError(f"{a.traj}: no frame with strain in [{a.from_strain}, {a.to_strain}] "
                           f"(the frames span {strains[0]:.4g} .. {strains[-1]:.4g})")
    N = len(first["radius"])
    dim = first["dim"]
    labels = None
    if a.analysis:
        if dim == 3:
            raise L.InputError("rigid-cluster labels ((3,3) pebble game) exist for 2D monolayers only")
        labels = read_labels(a.analysis, N)
        if not any(int(s) in labels for s in np.asarray(L.need(t, "/particles/all/position/step"))[sel]):
            raise L.InputError(f"{a.analysis}: none of its frames is among the movie's frames")
    species = np.asarray(t["/particles/all/species"][()]) if L.has(t, "/particles/all/species") else None
    lx, lz = first["lx"], first["lz"]
    rad = first["radius"]

    fig, ax = plt.subplots(figsize=(6.4, max(2.0, 6.4 * lz / lx)))
    cmap = plt.get_cmap("tab20")

    def draw(k):
        fr = L.read_frame(t, int(sel[k]))
        ax.clear()
        pos, delta = fr["pos"], fr["delta"]
        show = np.ones(N, bool)
        rdraw = rad.copy()
        if dim == 3:
            dy = np.abs(pos[:, 1] - 0.5 * fr["ly"])
            show = dy < rad
            rdraw = np.sqrt(np.clip(rad ** 2 - dy ** 2, 0, None))
        face = np.tile([0.86, 0.86, 0.86, 1.0], (N, 1))
        if species is not None and len(species) == N:
            face[species == 1] = (0.70, 0.70, 0.70, 1.0)
        edge = np.tile([0.35, 0.35, 0.35, 1.0], (N, 1))
        lw = np.full(N, 0.4)
        note = ""
        if labels is not None:
            lab = labels.get(fr["step"])
            if lab is None:
                note = ", not analysed"
            else:
                ids = sorted(set(lab[lab >= 0].tolist()))
                for n, c in enumerate(ids):
                    m = lab == c
                    face[m] = cmap(n % 20)
                    edge[m] = (0.0, 0.2, 0.9, 1.0)
                    lw[m] = 1.2
                note = f", {len(ids)} rigid clusters ({int((lab >= 0).sum())}/{N} particles)"
        X, Z, R, F, E, W = [], [], [], [], [], []
        for nz in (-1, 0, 1):  # Lees-Edwards images: a_z = (delta, lz)
            x0 = np.mod(pos[:, 0] + nz * delta, lx)
            for sx in (-1, 0, 1):
                m = show
                X.append(x0[m] + sx * lx); Z.append(pos[m, 2] + nz * lz); R.append(rdraw[m])
                F.append(face[m]); E.append(edge[m]); W.append(lw[m])
        X, Z, R = np.concatenate(X), np.concatenate(Z), np.concatenate(R)
        ax.add_collection(EllipseCollection(2 * R, 2 * R, np.zeros_like(R), units="xy",
                                            offsets=np.stack([X, Z], 1), offset_transform=ax.transData,
                                            facecolors=np.concatenate(F), edgecolors=np.concatenate(E),
                                            linewidths=np.concatenate(W)))
        if a.contacts and len(fr["pairs"]):
            fric = (fr["state"] == 2) | (fr["state"] == 3)
            if dim == 3:
                fric &= show[fr["pairs"][:, 0]] & show[fr["pairs"][:, 1]]
            sh = L.image_vector(fr, fr["image"])
            segs = []
            for idx in np.flatnonzero(fric):
                i, j = fr["pairs"][idx]
                pi, pj = pos[i, [0, 2]], pos[j, [0, 2]] + sh[idx, [0, 2]]
                for nz in (-1, 0, 1):
                    for sx in (-1, 0, 1):
                        s = np.array([sx * lx + nz * delta, nz * lz])
                        segs.append([pi + s, pj + s])
            ax.add_collection(LineCollection(segs, colors="crimson", linewidths=0.8, zorder=2))
        if a.arrows and fr["vel"] is not None:
            v = fr["vel"][:, [0, 2]].copy()
            if np.isfinite(fr["shear_rate"]):
                v[:, 0] -= fr["shear_rate"] * pos[:, 2]
            vm = np.nanmax(np.hypot(v[:, 0], v[:, 1]))
            if vm > 0:
                ax.quiver(pos[show, 0], pos[show, 2], v[show, 0], v[show, 1], angles="xy", scale_units="xy",
                          scale=vm / (3 * rad.min()), width=0.003, color="k", zorder=4)
        ax.plot([0, lx, lx, 0, 0], [0, 0, lz, lz, 0], color="k", lw=1.0)
        ax.set_xlim(0, lx)
        ax.set_ylim(0, lz)
        ax.set_aspect("equal")
        ax.set_xlabel(r"$x/a_s$ (flow)")
        ax.set_ylabel(r"$z/a_s$ (gradient)")
        ax.set_title(f"{os.path.basename(a.traj)}: γ = {fr['strain']:.3f} (frame {fr['t']}/{T - 1}{note})"
                     + ("\ny slab cross-section" if dim == 3 else ""), fontsize=9)
        return []

    anim = animation.FuncAnimation(fig, draw, frames=len(sel), blit=False)
    d = os.path.dirname(os.path.abspath(out))
    os.makedirs(d, exist_ok=True)
    anim.save(out, writer=writer, dpi=a.dpi)
    plt.close(fig)
    t.close()
    print(f"wrote {out} ({len(sel)} frames, strain {strains[sel[0]]:.4g} .. {strains[sel[-1]]:.4g})")
    return 0


if __name__ == "__main__":
    L.run_main(main)
