#!/usr/bin/python3
"""Self-test of the plotting scripts: writes SYNTHETIC trajectories (docs/interfaces.md layout) and
ANALYSIS.h5 files (analysis/h5_io.hpp layout) with h5py into a temporary directory, runs every
plot script on them to PNG, and checks that a file lacking a dataset gives exit status 2 and an
error naming that dataset. Exit status 0 = all passed.

  /usr/bin/python3 analysis/plot_selftest.py [--keep DIR] [--lfdem BIN]

--keep DIR keeps the inputs and PNGs in DIR (to look at them). --lfdem BIN (or $LFDEM_BIN) also
tests rigid-cluster labels computed by `lfdem rigidity`. The synthetic numbers are made up
(smooth model functions + noise): they exercise the layouts and the plots, not the physics.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile

try:
    import h5py
    import matplotlib  # noqa: F401  (the scripts need it)
    import numpy as np
except ImportError as e:  # exit 77: ctest counts the test as skipped
    sys.stderr.write(f"plot_selftest.py: {e}: run with Debian's /usr/bin/python3 (python3-h5py, python3-matplotlib)\n")
    sys.exit(77)

HERE = os.path.dirname(os.path.abspath(__file__))
PY = sys.executable
RNG = np.random.default_rng(12345)


# ----------------------------------------------------------------------------- synthetic model
def phiJ_model(sigma, dim):
    f = np.exp(-1.0 / sigma)  # Wyart-Cates-like frictional fraction
    if dim == 2:
        return f * 0.765 + (1 - f) * 0.83
    return f * 0.58 + (1 - f) * 0.64


def eta_model(phi, sigma, dim):
    return 1.5 * (1 - phi / phiJ_model(sigma, dim)) ** -2


def phic_model(sigma):
    return 0.745 + 0.06 * np.exp(-sigma / 3.0)


def scene_toml(phi, sigma, dim, N):
    return f"""# synthetic scene (plot_selftest.py)
[system]
dimension = {dim}
N = {N}
size_ratio = 1.4
phi = {phi}
seed = 1

[control]
mode = "stress"
value = {float(sigma)}

[run]
strain = 3.0
sample_from = 1.0
"""


def make_positions(N, dim, phi):
    """Jittered square/cubic lattice of bidisperse particles, box scaled to the packing fraction."""
    rad = np.where(np.arange(N) % 2 == 0, 1.0, 1.4)
    if dim == 2:
        area = np.pi * (rad ** 2).sum() / phi
        L = np.sqrt(area)
        n = int(np.ceil(np.sqrt(N)))
        g = (np.stack(np.meshgrid(np.arange(n), np.arange(n)), -1).reshape(-1, 2)[:N] + 0.5) * L / n
        g = g + RNG.normal(0, 0.05 * L / n, g.shape)
        pos = np.zeros((N, 3))
        pos[:, 0] = np.mod(g[:, 0], L)
        pos[:, 2] = np.mod(g[:, 1], L)
        return rad, (L, 0.0, L), pos
    vol = 4 / 3 * np.pi * (rad ** 3).sum() / phi
    L = vol ** (1 / 3)
    n = int(np.ceil(N ** (1 / 3)))
    g = (np.stack(np.meshgrid(np.arange(n), np.arange(n), np.arange(n)), -1).reshape(-1, 3)[:N] + 0.5) * L / n
    g = np.mod(g + RNG.normal(0, 0.05 * L / n, g.shape), L)
    return rad, (L, L, L), g


def contacts_of(pos, rad, box, delta, dim, frac_contact):
    """Near pairs (gap < 0.6) as contacts, states 1/2/3, image of p1 by the Box::min_image rule."""
    lx, ly, lz = box
    N = len(rad)
    pairs, images, states = [], [], []
    for i in range(N):
        for j in range(i + 1, N):
            dz = pos[j, 2] - pos[i, 2]
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            nz = 0
            if dz > 0.5 * lz:
                dz -= lz; dx -= delta; nz = -1
            elif dz < -0.5 * lz:
                dz += lz; dx += delta; nz = 1
            nx = 0
            while dx > 0.5 * lx:
                dx -= lx; nx -= 1
            while dx < -0.5 * lx:
                dx += lx; nx += 1
            ny = 0
            if dim == 3:
                while dy > 0.5 * ly:
                    dy -= ly; ny -= 1
                while dy < -0.5 * ly:
                    dy += ly; ny += 1
            r = np.sqrt(dx * dx + dy * dy + dz * dz)
            if r < rad[i] + rad[j] + 0.6 and RNG.random() < frac_contact:
                pairs.append((i, j))
                images.append((nx, ny, nz))
                states.append(RNG.choice([1, 2, 2, 2, 3]))
    return np.array(pairs, np.int32).reshape(-1, 2), np.array(images, np.int32).reshape(-1, 3), np.array(states, np.int32)


def write_traj(path, phi, sigma, dim=2, N=64, T=6, frac_contact=0.7):
    eta = eta_model(phi, sigma, dim)
    gd0 = sigma / eta
    rad, box, pos0 = make_positions(N, dim, phi)
    lx, ly, lz = box
    strains = np.linspace(0, 3.0, T)
    with h5py.File(path, "w") as f:
        f.create_group("h5md").attrs["version"] = [1, 1]
        f["h5md"].create_group("author").attrs["name"] = "plot_selftest"
        c = f["h5md"].create_group("creator")
        c.attrs["name"] = "lfdem-kokkos"
        c.attrs["version"] = "selftest"
        p = f.create_group("parameters")
        p.attrs["scene_toml"] = scene_toml(phi, sigma, dim, N)
        p.attrs["program_version"] = "selftest"
        p.attrs["dim"] = dim
        p.attrs["N"] = N
        steps = np.arange(T, dtype=np.int64) * 100
        times = strains / gd0
        P, V, W, E = [], [], [], []
        cs, cc, allp, alli, alls, allfn, allft = [], [], [], [], [], [], []
        for t in range(T):
            delta = np.mod(strains[t] * lz, lx)
            pos = pos0.copy()
            pos[:, 0] = np.mod(pos[:, 0] + RNG.normal(0, 0.05, N), lx)
            v = np.zeros((N, 3))
            v[:, 0] = gd0 * pos[:, 2] + RNG.normal(0, 0.1 * gd0 * lz / 10, N)
            v[:, 2] = RNG.normal(0, 0.1 * gd0 * lz / 10, N)
            w = np.zeros((N, 3))
            w[:, 1] = 0.5 * gd0 + gd0 * RNG.laplace(0, 0.5, N)
            if dim == 3:
                v[:, 1] = RNG.normal(0, 0.1 * gd0, N)
                w[:, 0] = gd0 * RNG.laplace(0, 0.5, N)
                w[:, 2] = gd0 * RNG.laplace(0, 0.5, N)
            P.append(pos); V.append(v); W.append(w)
            E.append(np.array([[lx, 0, 0], [0, ly, 0], [delta, 0, lz]], float))
            pr, im, st = contacts_of(pos, rad, box, delta, dim, frac_contact)
            cs.append(sum(len(x) for x in allp)); cc.append(len(pr))
            allp.append(pr); alli.append(im); alls.append(st)
            allfn.append(RNG.exponential(1.0, len(pr))); allft.append(RNG.normal(0, 0.3, (len(pr), 3)))
        g = f.create_group("particles/all")
        for name, arr in (("position", P), ("velocity", V), ("angular_velocity", W)):
            h = g.create_group(name)
            h["step"] = steps
            h["time"] = times
            h["value"] = np.array(arr)
        g["radius"] = rad
        g["species"] = (np.arange(N) % 2).astype(np.int32)
        b = g.create_group("box")
        b.attrs["dimension"] = 3
        b.attrs["boundary"] = ["periodic", "periodic", "periodic"]
        e = b.create_group("edges")
        e["step"] = steps
        e["time"] = times
        e["value"] = np.array(E)
        ct = f.create_group("contacts")
        ct["step"] = steps
        ct["strain"] = strains
        ct["start"] = np.array(cs, np.int64)
        ct["count"] = np.array(cc, np.int64)
        ct["pairs"] = np.concatenate(allp).astype(np.int32)
        ct["state"] = np.concatenate(alls).astype(np.int32)
        ct["normal_force"] = np.concatenate(allfn)
        ct["tangential_force"] = np.concatenate(allft)
        ct["image"] = np.concatenate(alli).astype(np.int32)
        # observables every 0.05 strain
        so = np.round(np.arange(0, 3.0 + 1e-9, 0.05), 10)
        no = len(so)
        ost = np.arange(no, dtype=np.int64) * 20
        gd = gd0 * np.exp(RNG.normal(0, 0.05, no))
        obs = {"strain": so, "shear_rate": gd, "viscosity": sigma / gd, "viscosity_contact": 0.6 * sigma / gd,
               "viscosity_hydro": 0.3 * sigma / gd, "viscosity_repulsive": 0.1 * sigma / gd,
               "N1": RNG.normal(0, 1, no), "N2": RNG.normal(0, 1, no),
               "Z": np.clip(2.0 + 2.0 * (1 - np.exp(-sigma / 5)) + RNG.normal(0, 0.05, no), 0, None),
               "min_gap": -0.01 * np.ones(no), "max_overlap": 0.01 * np.ones(no), "dt": 1e-4 * np.ones(no),
               "cg_iterations": 30 * np.ones(no)}
        for name, val in obs.items():
            h = f.create_group("observables/" + name)
            h["step"] = ost
            h["time"] = so / gd0
            h["value"] = val


def write_analysis(path, traj, phi, sigma, dim=2, N=2000, T=20, with_labels=False):
    """ANALYSIS.h5 in the layout of analysis/h5_io.cpp write_analysis_h5 (values synthetic)."""
    pc = phic_model(sigma)
    x = (phi - pc) / 0.01
    m_mean = 1 / (1 + np.exp(-x))  # rigid fraction rises through phi_c
    m_std = 0.02 + 0.15 * np.exp(-x * x / 2)  # fluctuations peak at phi_c
    znet = 2.0 + 1.0 * (1 - np.exp(-sigma / 5)) + 8 * (phi - 0.70) * (1 - np.exp(-sigma / 5))
    fperc = float(np.clip((phi - (0.80 - 0.05 * np.log10(sigma + 1))) / 0.02, 0, 1)) if dim == 2 else \
        float(np.clip((phi - (0.60 - 0.02 * np.log10(sigma + 1))) / 0.01, 0, 1))
    r0 = 2.0 + 20 * max(0.0, phi - 0.70) * np.log10(sigma + 1)
    strain = np.linspace(1.0, 3.0, T)
    m_fr = np.clip(m_mean + m_std * RNG.normal(0, 1, T), 0, 1)
    with h5py.File(path, "w") as f:
        f.attrs["source"] = traj
        f.attrs["creator"] = "lfdem analyze"
        f.attrs["from_strain"] = 1.0
        g = f.create_group("frames")
        g["strain"] = strain
        g["step"] = np.arange(T) * 100.0
        g["shear_rate"] = np.full(T, sigma / eta_model(phi, sigma, dim))
        g["Z"] = znet * 0.9 + RNG.normal(0, 0.02, T)
        g["Z_net"] = znet + RNG.normal(0, 0.02, T)
        g["sliding_fraction"] = np.full(T, 0.05)
        g["n_frictional"] = np.full(T, znet * N / 2)
        g["omega_std"] = np.full(T, 0.1 + 0.05 * np.log10(sigma + 1))
        g["omega_kurtosis"] = np.full(T, 1.0 + 3 * (phi - 0.7) * 10)
        if dim == 2:
            for n in ("rank", "redundant", "dof"):
                g[n] = np.full(T, 100.0)
            g["n_clusters"] = np.maximum(1, 80 * (1 - m_fr) * m_fr * 4)
            g["largest_cluster"] = m_fr * N * 0.5
            g["n_overcon_contacts"] = np.zeros(T)
            g["n_wrapping_clusters"] = (m_fr > 0.5).astype(float)
            for rd, fac in (("member", 1.0), ("interior", 0.8), ("allnbr_rigid", 0.9), ("isolated", 0.5)):
                g["m_rig_" + rd] = m_fr * fac
            if with_labels:  # optional per-frame labels (not written by lfdem analyze at present)
                g["rigid_label"] = np.tile(np.where(np.arange(N) % 4 == 0, np.arange(N) % 3, -1), (T, 1))
        for k in ([3] if dim == 2 else [4, 5]):
            gk = g.create_group(f"k{k}")
            gk["n_kparticles"] = np.full(T, N * 0.3)
            gk["n_kclusters"] = np.full(T, 10.0)
            gk["largest"] = np.full(T, N * 0.1)
            perc = (RNG.random(T) < fperc).astype(float)
            gk["percolating"] = perc
            gk["extent_spanning"] = perc
            gk["percolating_x"] = perc
            if dim == 3:
                gk["percolating_y"] = perc
            gk["percolating_z"] = perc
        s = f.create_group("summary")
        sa = s.attrs
        sa["n_frames"] = float(T); sa["N"] = float(N); sa["dim"] = float(dim)
        sa["Z"] = znet * 0.9; sa["Z_net"] = znet; sa["sliding_fraction"] = 0.05
        if dim == 2:
            for rd, fac in (("member", 1.0), ("interior", 0.8), ("allnbr_rigid", 0.9), ("isolated", 0.5)):
                sa["m_rig_" + rd] = m_mean * fac
                sa["m_rig_std_" + rd] = m_std * fac
                sa["chi_rig_" + rd] = N * (m_std * fac) ** 2
            sa["m_rig"] = m_mean * 0.8
            sa["chi_rig"] = N * (m_std * 0.8) ** 2
            sa["N_C"] = float(max(1, 300 * m_mean * (1 - m_mean)))
            sa["largest_cluster"] = m_mean * N * 0.5
        for k in ([3] if dim == 2 else [4, 5]):
            sa[f"f_perc_k{k}"] = fperc; sa[f"f_extent_k{k}"] = fperc
            sa[f"f_perc_x_k{k}"] = fperc; sa[f"f_perc_z_k{k}"] = fperc
            if dim == 3:
                sa[f"f_perc_y_k{k}"] = fperc
        a_s = 1.0
        sa["r0_vx"] = r0; sa["r0_vz"] = 0.8 * r0
        cnear = 0.2 - 0.5 * (phi - 0.70) / 0.06 * np.log10(sigma + 1) / 2
        sa["C_omega_near"] = cnear
        sa["omega_std"] = 0.1 + 0.05 * np.log10(sigma + 1) + (phi - 0.7)
        sa["omega_kurtosis"] = 1.0 + 30 * (phi - 0.7)
        sa["omega_prime_std"] = 0.3 + 0.3 * np.log10(sigma + 1)
        if dim == 2:
            c = f.create_group("clusters")
            c["size"] = np.arange(2, 30, dtype=np.int64)
            c["count"] = (1000 * np.arange(2, 30, dtype=float) ** -2.0).astype(np.int64)
            nc = 400
            width = 0.05 + 0.1 * np.exp(-((phi - pc) / 0.02) ** 2)
            c["Omega_nonaffine"] = RNG.normal(0, width, nc)
            c["Omega_lab"] = RNG.normal(-0.5, width, nc)
            c["Omega_cluster_size"] = RNG.integers(2, 30, nc).astype(float)
            c["Omega_frame"] = RNG.integers(0, T, nc).astype(float)
            c["Omega_wrap_rank"] = np.zeros(nc)
        cr = f.create_group("correlations")
        cr.attrs["a_s"] = a_s
        r = np.arange(0.05, 20, 0.1) + 1.95
        cr["r"] = r
        cr["C_vx"] = np.exp(-r / (1.5 * r0)) * np.cos(np.pi * r / (2 * r0)) + RNG.normal(0, 0.01, len(r))
        cr["C_vz"] = np.exp(-r / (1.2 * r0)) * np.cos(np.pi * r / (1.6 * r0)) + RNG.normal(0, 0.01, len(r))
        if dim == 3:
            cr["C_vy"] = np.exp(-r / r0) * np.cos(np.pi * r / (1.8 * r0))
        cr["C_omega"] = cnear * np.exp(-(r - 2) / 1.5) * np.cos(2 * np.pi * (r - 2) / 2.8)
        cr["pair_count"] = 1000 * r
        cr.attrs["r0_vx"] = r0; cr.attrs["r0_vz"] = 0.8 * r0; cr.attrs["C_omega_near"] = cnear
        gt = cr.create_group("omega_r_theta")
        nr, nt, dr = 20, 36, 0.5
        gt.attrs["dr"] = dr; gt.attrs["ntheta"] = nt
        gt["r_edges"] = np.arange(nr + 1) * dr
        te = -np.pi + np.arange(nt + 1) * 2 * np.pi / nt
        gt["theta_edges"] = te
        rc = (np.arange(nr) + 0.5) * dr
        tc = 0.5 * (te[1:] + te[:-1])
        R, TH = np.meshgrid(rc, tc, indexing="ij")
        base = np.exp(-(R - 2.4) ** 2 / 0.5) * (np.cos(2 * TH) - 0.3) * 2 + 0.05 * np.exp(-R / 4) * np.sin(2 * TH)
        for p, amp in (("all", 1.0), ("inside_inside", 1.5 if dim == 2 else 0), ("inside_outside", -1.0 if dim == 2 else 0)):
            C = amp * base + RNG.normal(0, 0.001, base.shape)
            cnt = np.where(R < 1.8, 0.0, 50.0 * R)
            C = np.where(cnt > 0, C, np.nan)
            gt.create_dataset(p, data=C)
            gt.create_dataset(p + "_count", data=cnt)
        pd = f.create_group("pdf")
        xb = np.linspace(-5, 5, 101)
        xc = 0.5 * (xb[1:] + xb[:-1])
        pd["omega_prime"] = xc

        def lap(b):
            y = np.exp(-np.abs(xc) / b) / (2 * b)
            return y / (y.sum() * 0.1)

        b_all = 0.3 + 0.3 * np.log10(sigma + 1)
        for name, y in (("all", lap(b_all)),):
            pd[name] = y; pd[name + "_err"] = 0.02 * y + 1e-4; pd[name + "_err_frames"] = 0.05 * y + 1e-4
        pops = ["rigid_member"] if dim == 2 else ["k4", "k5"]
        for pop in pops:
            bi = b_all * (0.6 + 0.8 * max(0, phi - 0.74) / 0.02)
            bo = b_all * (1.2 - 0.5 * max(0, phi - pc) / 0.02)
            for side, b in (("inside", bi), ("outside", max(bo, 0.1))):
                y = lap(b)
                pd[f"{side}_{pop}"] = y
                pd[f"{side}_{pop}_err"] = 0.03 * y + 1e-4
                pd[f"{side}_{pop}_err_frames"] = 0.08 * y + 1e-4
                pd.attrs[f"std_{side}_{pop}"] = np.sqrt(2) * b
                pd.attrs[f"n_{side}_{pop}"] = 1000.0


READINGS = ("member", "interior", "allnbr_rigid", "isolated")


def write_sweep_dir(d, dim=2, with_dst=True):
    """A synthetic sweep folder in the layout of `lfdem sweep collect` (src/app/sweep_collect.hpp):
    d/points/NAME/{traj.h5, analysis.h5} and d/sweep.h5 with /points, /state_diagram, /dst.

    2D: phi_c found at sigma = 10 and 100 (with errors), "no peak in range" at sigma = 1; the
    point (0.80, 100) is shear-jammed, (0.80, 1) unfinished. with_dst=False: no DST onset at all.
    Returns dict(sigmas, phic_found={sigma: phic}, jammed=[(phi, sigma)]).
    """
    phis = [0.72, 0.74, 0.76, 0.78, 0.80] if dim == 2 else [0.54, 0.56, 0.58]
    sigmas = [1.0, 10.0, 100.0]
    rows = []
    for phi in phis:
        for sg in sigmas:
            name = f"phi{phi:g}_value{sg:g}"
            pd = os.path.join(d, "points", name)
            os.makedirs(pd, exist_ok=True)
            state = "done"
            if dim == 2 and phi == 0.80 and sg == 100.0:
                state = "jammed"
            elif dim == 2 and phi == 0.80 and sg == 1.0:
                state = "running"
            if state == "done":
                write_traj(os.path.join(pd, "traj.h5"), phi, sg, dim=dim, N=100 if dim == 2 else 27, T=3, frac_contact=0.6)
                write_analysis(os.path.join(pd, "analysis.h5"), "traj.h5", phi, sg, dim=dim, N=100, T=6)
            rows.append((name, state, phi, sg))
    n = len(rows)
    cols = {k: np.full(n, np.nan) for k in ("phi", "sigma", "eta_r", "eta_r_sem", "gammadot", "gammadot_sem", "dim", "N",
                                            "stationary", "Z_net", "N_C", "f_perc_k3", "f_perc_k4", "f_perc_k5", "r0_vx",
                                            "omega_std", "omega_kurtosis", "C_omega_near", "index")}
    for rd in READINGS:
        for k in ("m_rig_", "m_rig_std_", "chi_rig_", "chi_rig_err_"):
            cols[k + rd] = np.full(n, np.nan)
    for i, (name, state, phi, sg) in enumerate(rows):
        cols["index"][i] = i
        cols["phi"][i], cols["sigma"][i], cols["dim"][i], cols["N"][i] = phi, sg, dim, 100
        if state != "done":
            continue
        with h5py.File(os.path.join(d, "points", name, "analysis.h5"), "r") as f:
            sa = dict(f["summary"].attrs)
        eta = eta_model(min(phi, 0.99 * phiJ_model(sg, dim)), sg, dim)
        if with_dst and phi >= 0.76 and sg == 100.0:  # <gammadot> falls from sigma 10 to 100 at phi >= 0.76
            eta *= 30
        cols["eta_r"][i], cols["eta_r_sem"][i] = eta, 0.05 * eta
        cols["gammadot"][i], cols["gammadot_sem"][i] = sg / eta, 0.05 * sg / eta
        cols["stationary"][i] = 0 if i % 5 == 0 else 1
        for k in cols:
            if k in sa and k not in ("N", "dim"):
                cols[k][i] = float(sa[k])
        for rd in READINGS:
            if ("chi_rig_" + rd) in sa:
                cols["chi_rig_err_" + rd][i] = 0.1 * float(sa["chi_rig_" + rd])
    phic_found = {}
    with h5py.File(os.path.join(d, "sweep.h5"), "w") as f:
        f.attrs["creator"] = "lfdem sweep collect"
        f.attrs["from_strain"] = 1.0
        f.attrs["strain"] = 3.0
        P = f.create_group("points")
        for k, v in cols.items():
            P[k] = v
        P.attrs["name"] = np.array([r[0] for r in rows], dtype=h5py.string_dtype())
        P.attrs["state"] = np.array([r[1] for r in rows], dtype=h5py.string_dtype())
        P.attrs["note"] = np.array(["" for r in rows], dtype=h5py.string_dtype())
        S = f.create_group("state_diagram")
        S["sigma"] = np.array(sigmas)
        S["phiJ"] = np.array([phiJ_model(sg, dim) for sg in sigmas])
        S["phiJ_err"] = np.array([0.004, 0.003, 0.002])
        S["A"] = np.full(3, 1.5)
        S["mp_points"] = np.full(3, 4.0)
        S["phiJ_upper_jammed"] = np.array([np.nan, np.nan, 0.80]) if dim == 2 else np.full(3, np.nan)
        S["dst_phi"] = np.array([np.nan, phis[2], np.nan]) if with_dst else np.full(3, np.nan)
        S.attrs["mp_note"] = np.array(["weighted fit of 4 points"] * 3, dtype=h5py.string_dtype())
        sys.path.insert(0, HERE)
        import lfdem_plots as LP
        for rd in READINGS:  # phi_c as collect finds it: the interior-peak rule on these points
            pc = np.full(3, np.nan)
            if dim == 2:
                for j, sg in enumerate(sigmas):
                    m = cols["sigma"] == sg
                    v, _ = LP.chi_peak(cols["phi"][m], cols["chi_rig_" + rd][m])
                    pc[j] = np.nan if v is None else v
            found = np.isfinite(pc).astype(float)
            S["phic_" + rd] = pc
            S["phic_err_" + rd] = np.where(found > 0, 0.003, np.nan)
            S["phic_found_" + rd] = found
            S.attrs["phic_note_" + rd] = np.array([("parabola through phi = ..." if x else
                                                    "no peak in range: chi_rig is largest at the smallest phi (0.72)")
                                                   for x in found], dtype=h5py.string_dtype())
        D = f.create_group("dst")
        D["phi"] = np.array(phis)
        D["onset_sigma"] = np.array([10.0 if (with_dst and p >= 0.76) else np.nan for p in phis])
        for rd in ("interior",):
            phic_found = {sg: float(pc) for sg, pc, fd in zip(sigmas, S["phic_" + rd][()], S["phic_found_" + rd][()]) if fd}
    return dict(sigmas=sigmas, phic_found=phic_found,
                jammed=[(r[2], r[3]) for r in rows if r[1] == "jammed"])


def check_sweep_figures(d, info, fail):
    """In-process checks that the sweep figures say what sweep.h5 says (stars, notes, jammed)."""
    sys.path.insert(0, HERE)
    import plot_sweep as PS
    sw = PS.Sweep.from_sweep(d)
    ok = True
    # phi_c stars only where found, at the stored values
    fig = PS.figure(sw, "state")
    stars = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_marker() == "*" and len(ln.get_xdata())]
    xs = sorted(float(x) for ln in stars for x in ln.get_xdata())
    want = sorted(info["phic_found"].values())
    if not np.allclose(xs, want):
        print(f"FAIL state diagram: phi_c stars at {xs}, sweep.h5 has found phi_c at {want}")
        ok = False
    legend = " ".join(t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts())
    if "no $\\chi_\\mathrm{rig}$ peak in range" not in legend or "1" not in legend:
        print(f"FAIL state diagram legend lacks the 'no chi_rig peak in range' entry: {legend!r}")
        ok = False
    jam = [c for ax in fig.axes for c in ax.collections if c.get_label() == "shear-jammed"]
    if not jam or len(jam[0].get_offsets()) != len(info["jammed"]):
        print("FAIL state diagram: jammed points not drawn as their own marker")
        ok = False
    PS.plt.close(fig)
    # the m_rig band never goes below 0
    fig = PS.figure(sw, "mrig")
    for ax in fig.axes[:1]:
        for c in ax.collections:
            for path in c.get_paths():
                if len(path.vertices) and np.nanmin(path.vertices[:, 1]) < -1e-12:
                    print("FAIL mrig: the +-1 std band goes below 0")
                    ok = False
    PS.plt.close(fig)
    # the chi figure draws the parabola where phi_c was found (one thick line per found stress)
    fig = PS.figure(sw, "chi")
    thick = [ln for ln in fig.axes[0].get_lines() if ln.get_linewidth() >= 2.4]
    if len(thick) != len(info["phic_found"]):
        print(f"FAIL chi: {len(thick)} parabolas drawn, {len(info['phic_found'])} phi_c found")
        ok = False
    PS.plt.close(fig)
    # maps: x range = the simulated phi, not an extrapolated phi_J
    fig = PS.figure(sw, "map:Z_net")
    lo, hi = fig.axes[0].get_xlim()
    pl, ph = sw.phi_range
    if not (lo >= pl - 0.05 * (ph - pl) and hi <= ph + 0.05 * (ph - pl)):
        print(f"FAIL map: x range {lo:.3f}..{hi:.3f} beyond the simulated phi {pl}..{ph}")
        ok = False
    PS.plt.close(fig)
    print(("ok  " if ok else "FAIL") + " sweep figures say what sweep.h5 says (phi_c stars, notes, jammed, band, parabola, map range)")
    if not ok:
        fail.append("check_sweep_figures")


# ----------------------------------------------------------------------------- runner
class Runner:
    def __init__(self, out):
        self.out = out
        self.fail = []
        self.n = 0

    def run(self, script, args, png=None, expect_rc=0, expect_text=None):
        self.n += 1
        cmd = [PY, os.path.join(HERE, script)] + args
        if png:
            cmd += ["-o", os.path.join(self.out, png)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        ok = r.returncode == expect_rc
        if ok and png and expect_rc == 0:
            p = os.path.join(self.out, png)
            ok = os.path.exists(p) and os.path.getsize(p) > 1000
        if ok and expect_text:
            ok = expect_text in (r.stdout + r.stderr)
        tag = "ok  " if ok else "FAIL"
        shown = [os.path.basename(x) if os.path.isabs(x) else x for x in args]
        if len(shown) > 8:
            shown = shown[:3] + [f"... ({len(shown) - 5} more) ..."] + shown[-2:]
        print(f"{tag} {script} {' '.join(shown)}"
              + (f" -> {png}" if png else "") + (f" (rc {r.returncode})" if not ok else ""))
        if not ok:
            self.fail.append(script)
            sys.stdout.write(r.stdout[-2000:] + r.stderr[-3000:])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--keep", help="keep inputs and PNGs in this directory")
    ap.add_argument("--lfdem", default=os.environ.get("LFDEM_BIN"), help="lfdem binary (optional rigidity test)")
    a = ap.parse_args()
    d = a.keep or tempfile.mkdtemp(prefix="lfdem_plot_selftest_")
    os.makedirs(d, exist_ok=True)
    print(f"synthetic inputs and PNGs in {d}")
    # 2D sweep: phi x sigma
    phis = [0.70, 0.72, 0.74, 0.75, 0.76, 0.765]
    sigmas = [0.3, 1, 3, 10, 30, 100]
    ana2 = {}
    for phi in phis:
        for s in sigmas:
            tag = f"p{phi:.3f}_s{s:g}"
            tr = os.path.join(d, f"traj_{tag}.h5")
            an = os.path.join(d, f"ana_{tag}.h5")
            write_traj(tr, phi, s, dim=2, N=16, T=2, frac_contact=0.5)  # tiny: only observables matter
            write_analysis(an, os.path.basename(tr), phi, s, dim=2)  # @source relative to the analysis dir
            ana2[(phi, s)] = an
    # a larger 2D trajectory for the snapshot, with an analysis holding optional labels
    snap = os.path.join(d, "traj_snapshot.h5")
    write_traj(snap, 0.76, 100, dim=2, N=100, T=4, frac_contact=0.8)
    snap_ana = os.path.join(d, "ana_snapshot.h5")
    write_analysis(snap_ana, snap, 0.76, 100, dim=2, N=100, T=4, with_labels=True)
    with h5py.File(snap_ana, "a") as f:  # match the labels' frames to the trajectory's steps
        del f["frames/step"]
        f["frames/step"] = np.arange(4) * 100.0
    # 3D
    ana3 = {}
    for phi in (0.54, 0.56, 0.58):
        for s in (1, 10, 100):
            tag = f"3d_p{phi:.3f}_s{s:g}"
            tr = os.path.join(d, f"traj_{tag}.h5")
            an = os.path.join(d, f"ana_{tag}.h5")
            write_traj(tr, phi, s, dim=3, N=27, T=2, frac_contact=0.5)
            write_analysis(an, tr, phi, s, dim=3)
            ana3[(phi, s)] = an
    snap3 = os.path.join(d, "traj_3d_p0.560_s10.h5")
    # a broken analysis file (no /pdf/all) and a broken trajectory (no /contacts/state)
    broken = os.path.join(d, "ana_broken.h5")
    shutil.copy(ana2[(0.74, 100)], broken)
    with h5py.File(broken, "a") as f:
        del f["pdf/all"]
        del f["correlations/C_vx"]
    broken_tr = os.path.join(d, "traj_broken.h5")
    shutil.copy(snap, broken_tr)
    with h5py.File(broken_tr, "a") as f:
        del f["contacts/state"]
        del f["observables/viscosity"]

    R = Runner(d)
    all2 = [ana2[k] for k in sorted(ana2)]
    all3 = [ana3[k] for k in sorted(ana3)]
    s100 = [ana2[(p, 100)] for p in phis]
    # --help of every script
    for sc in ("plot_snapshot.py", "plot_correlations.py", "plot_pdfs.py", "plot_timeseries.py", "plot_sweep.py",
               "plot_sweep_dir.py"):
        R.run(sc, ["--help"], expect_text="usage:")
    # snapshot
    R.run("plot_snapshot.py", [snap, "--clusters", "k3", "--arrows", "--omega", "--min-size", "2"], "snapshot_k3.png")
    R.run("plot_snapshot.py", [snap, "--analysis", snap_ana, "--clusters", "rigid", "--arrows", "--omega"], "snapshot_labels.png")
    R.run("plot_snapshot.py", [snap, "--clusters", "none", "--force-width", "--all-arrows", "--frame", "0"], "snapshot_plain.png")
    R.run("plot_snapshot.py", [snap, "--clusters", "k3", "--zoom-cluster", "0", "--arrows", "--omega", "--min-size", "1"], "snapshot_zoom.png")
    R.run("plot_snapshot.py", [snap3, "--clusters", "k4"], "snapshot_3d.png")
    if a.lfdem and os.path.exists(a.lfdem):
        R.run("plot_snapshot.py", [snap, "--lfdem", a.lfdem, "--clusters", "rigid", "--arrows", "--omega", "--min-size", "2"], "snapshot_rigid_lfdem.png")
    # correlations
    R.run("plot_correlations.py", [ana2[(0.70, 10)], ana2[(0.74, 10)], ana2[(0.76, 100)]], "corr_radial.png")
    R.run("plot_correlations.py", [ana2[(p, s)] for p in (0.70, 0.74, 0.76) for s in (1, 100)]
          + ["--group-by", "sigma", "--quantities", "C_omega"], "corr_omega_by_sigma.png")
    R.run("plot_correlations.py", [ana2[(0.74, 100)], ana2[(0.76, 100)], "--kind", "polar"], "corr_polar.png")
    R.run("plot_correlations.py", all3[:3] + ["--quantities", "C_vx,C_vy,C_vz,C_omega"], "corr_3d.png")
    # pdfs
    R.run("plot_pdfs.py", [ana2[(p, 100)] for p in (0.74, 0.75, 0.76, 0.765)], "pdf_inside_outside.png")
    R.run("plot_pdfs.py", [ana2[(p, s)] for p in (0.70, 0.74, 0.76, 0.765) for s in sigmas] + ["--kind", "all"], "pdf_all_by_phi.png")
    R.run("plot_pdfs.py", [ana2[(p, 100)] for p in (0.72, 0.74, 0.75)] + ["--kind", "cluster-omega"], "pdf_cluster_omega.png")
    R.run("plot_pdfs.py", [ana2[(p, 100)] for p in (0.72, 0.74, 0.75)] + ["--kind", "cluster-size"], "pdf_cluster_size.png")
    R.run("plot_pdfs.py", all3 + ["--kind", "all"], "pdf_3d_all.png")
    R.run("plot_pdfs.py", [ana3[(0.58, 100)], "--pop", "k4"], "pdf_3d_k4.png")
    # time series
    R.run("plot_timeseries.py", [snap, os.path.join(d, "traj_p0.740_s10.h5"), "--analysis", snap_ana,
                                 "--frames", "m_rig_interior,Z_net,k3/percolating"], "timeseries.png")
    # sweep
    R.run("plot_sweep.py", all2 + ["--table", os.path.join(d, "sweep.csv")], "sweep_overview.png",
          expect_text="sweep_lines.csv")
    R.run("plot_sweep.py", all2 + ["--plot", "state"], "sweep_state.png")
    R.run("plot_sweep.py", all2 + ["--plot", "flow"], "sweep_flow.png")
    R.run("plot_sweep.py", s100 + ["--plot", "mrig"], "sweep_mrig_s100.png")
    for attr in ("Z_net", "f_perc_k3", "C_omega_near", "omega_std", "r0_vx"):
        R.run("plot_sweep.py", all2 + ["--plot", f"map:{attr}"], f"sweep_map_{attr}.png")
    R.run("plot_sweep.py", all3 + ["--plot", "map:f_perc_k4"], "sweep_3d_map_fperc_k4.png")
    R.run("plot_sweep.py", all3 + ["--plot", "overview"], "sweep_3d_overview.png")
    R.run("plot_sweep.py", [os.path.join(d, f"traj_p{p:.3f}_s{s:g}.h5") for p in phis for s in sigmas]
          + ["--plot", "flow"], "sweep_flow_from_traj.png")
    # the one command for a sweep folder (synthetic sweep.h5 in collect's layout)
    sdir = os.path.join(d, "sweep2d")
    info = write_sweep_dir(sdir)
    figs = os.path.join(d, "sweep2d_figs")
    R.run("plot_sweep_dir.py", [sdir, "-o", figs], expect_text="no peak in range")
    want = ["flow", "state", "eta_phi", "mrig", "chi", "znet", "fperc", "overview", "map_Z_net", "map_f_perc_k3",
            "map_C_omega_near", "map_omega_std", "map_r0_vx", "map_omega_kurtosis", "corr_by_sigma", "corr_polar",
            "pdf_inside_outside", "pdf_all", "cluster_size", "cluster_omega", "timeseries", "snapshot"]
    missing = [w for w in want if not os.path.exists(os.path.join(figs, w + ".png"))]
    print(("ok  " if not missing else "FAIL") + f" plot_sweep_dir.py wrote {len(want) - len(missing)}/{len(want)} figures"
          + (f" (missing {missing})" if missing else ""))
    if missing:
        R.fail.append("plot_sweep_dir.py")
    for fn in ("sweep_points.csv", "sweep_points_lines.csv"):
        with open(os.path.join(figs, fn)) as fh:
            txt = fh.read()
        if "\n\n" in txt or "# line" in txt:
            print(f"FAIL {fn}: more than one table in one CSV")
            R.fail.append("table")
    check_sweep_figures(sdir, info, R.fail)
    sdir0 = os.path.join(d, "sweep2d_nodst")
    write_sweep_dir(sdir0, with_dst=False)
    R.run("plot_sweep.py", ["--sweep", sdir0, "--plot", "flow"], "sweep_dir_flow_nodst.png", expect_text="no DST onset found")
    sdir3 = os.path.join(d, "sweep3d")
    write_sweep_dir(sdir3, dim=3)
    R.run("plot_sweep_dir.py", [sdir3, "-o", os.path.join(d, "sweep3d_figs")])
    R.run("plot_sweep.py", ["--sweep", os.path.join(d, "nonexistent")], "x.png", expect_rc=2, expect_text="no such file")
    # chi_peak: the interior-peak rule of collect
    sys.path.insert(0, HERE)
    import lfdem_plots as LP
    cases = [([0.70, 0.72, 0.74, 0.76], [1.0, 2.0, 3.0, 4.0], None),   # monotone: no peak
             ([0.70, 0.72, 0.74, 0.76], [4.0, 3.0, 2.0, 1.0], None),
             ([0.70, 0.72, 0.74, 0.76], [1.0, 3.0, 2.5, 1.0], "parabola")]
    for ph, ch, want_how in cases:
        pc, how = LP.chi_peak(ph, ch)
        good = (pc is None and want_how is None and how.startswith("no peak in range")) or (want_how == how and pc is not None)
        print(("ok  " if good else "FAIL") + f" chi_peak({ch}) -> {pc}, {how}")
        if not good:
            R.fail.append("chi_peak")
    # errors name the missing dataset
    R.run("plot_pdfs.py", [broken, "--kind", "all"], "x.png", expect_rc=2, expect_text="/pdf/all")
    R.run("plot_correlations.py", [broken], "x.png", expect_rc=2, expect_text="/correlations/C_vx")
    R.run("plot_snapshot.py", [broken_tr], "x.png", expect_rc=2, expect_text="/contacts/state")
    R.run("plot_timeseries.py", [broken_tr], "x.png", expect_rc=2, expect_text="/observables/viscosity")
    R.run("plot_sweep.py", [ana2[(0.70, 1)], broken_tr, "--plot", "flow"], "x.png", expect_rc=2,
          expect_text="/observables/viscosity")
    R.run("plot_snapshot.py", [os.path.join(d, "nonexistent.h5")], "x.png", expect_rc=2, expect_text="no such file")
    print(f"{R.n - len(R.fail)}/{R.n} passed" + (f"; FAILED: {sorted(set(R.fail))}" if R.fail else ""))
    if not a.keep and not R.fail:
        shutil.rmtree(d)
    return 1 if R.fail else 0


if __name__ == "__main__":
    sys.exit(main())
