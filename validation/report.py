#!/usr/bin/python3
"""Validation report: the paper's Figs. 2-6, the k_direct / k_sum cross-check
and the PHYSICS.md 7 claims table, from the outputs of the validation sweeps.

    /usr/bin/python3 validation/report.py --mode full|quick --out OUT_DIR \
        --report REPORT_DIR --sweep=SWEEP.toml [--sweep=...]

Reads every run output (OUT.h5) of the sweeps directly (h5py); steady-state
means and their autocorrelation-corrected standard errors are computed here
with the estimator of granheat batch (Sokal's automatic window, see
include/granheat/measure/steady_state.hpp), including for derived quantities
(ratios, projections) that summary.csv does not hold; summary.csv is read to
cross-check our means against granheat's own.

Exit code: 0; 1 in --mode quick when a gated claim FAILS; 2 on an error
(no readable run at all).
"""
import argparse
import csv
import glob
import math
import os
import re
import sys
import time
import tomllib

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")  # read outputs a running sweep is writing
import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PASS, FAIL, INCONCLUSIVE, NA = "PASS", "FAIL", "INCONCLUSIVE", "N/A"


# --------------------------------------------------------------------------
# statistics

def steady_stats(x):
    """Mean, standard error (integrated autocorrelation time, Sokal window
    M >= 5 tau), std and tau_int (in samples), as granheat's steady_statistics."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    n = x.size
    if n == 0:
        return dict(mean=math.nan, se=math.nan, std=math.nan, tau=math.nan, n=0)
    m = x.mean()
    var = ((x - m) ** 2).mean()
    if n < 2:
        return dict(mean=m, se=math.nan, std=math.sqrt(var), tau=0.5, n=n)
    if var == 0:
        return dict(mean=m, se=0.0, std=0.0, tau=0.5, n=n)
    d = x - m
    tau = 0.5
    for t in range(1, n):
        tau += float(np.dot(d[:-t], d[t:])) / (n * var)
        if t >= 5.0 * tau:
            break
    tau = max(tau, 0.5)
    return dict(mean=m, se=math.sqrt(var / n * 2.0 * tau), std=math.sqrt(var), tau=tau, n=n)


def shear_plane(t):
    """Eigenvalues (major, minor), beta in degrees (clockwise from x, as
    granheat) and the unit major / minor vectors of the symmetric x-y block."""
    a = t[..., 0, 0]
    d = t[..., 1, 1]
    b = 0.5 * (t[..., 0, 1] + t[..., 1, 0])
    m = 0.5 * (a + d)
    r = np.sqrt((0.5 * (a - d)) ** 2 + b ** 2)
    theta = 0.5 * np.arctan2(2 * b, a - d)  # counter-clockwise angle of the major axis
    e1 = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    e2 = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
    beta = -np.degrees(theta)
    beta = np.where(beta <= -90, beta + 180, np.where(beta > 90, beta - 180, beta))
    return m + r, m - r, beta, e1, e2


def project(t, e):
    """e . sym(t_xy block) . e, row-wise."""
    s = 0.5 * (t[..., :2, :2] + np.swapaxes(t[..., :2, :2], -1, -2))
    return np.einsum("...i,...ij,...j->...", e, s, e)


def max_generalised_ratio(kd, ks):
    """Row-wise max over G of G.sym(kd).G / G.ks.G (largest eigenvalue of
    ks^-1/2 sym(kd) ks^-1/2): <= 1 is the Dirichlet bound for every G."""
    out = np.full(kd.shape[0], math.nan)
    for r in range(kd.shape[0]):
        k = ks[r]
        s = 0.5 * (kd[r] + kd[r].T)
        if not (np.all(np.isfinite(k)) and np.all(np.isfinite(s))):
            continue
        w, v = np.linalg.eigh(0.5 * (k + k.T))
        if w.min() <= 0:
            continue
        h = v @ np.diag(w ** -0.5) @ v.T
        out[r] = np.linalg.eigvalsh(h @ s @ h).max()
    return out


def steady_network_k(n, pairs, branch, H, volume, tol=1e-10, maxiter=20000):
    """k_direct of the exact steady temperature field on a frozen contact
    network (PHYSICS.md 4c / 5), independent of granheat's integrators: for
    G = e_x, e_y, e_z solve L theta = b (L the conductance Laplacian, b_i =
    sum_c H_c G.r_c with r_c = x_j - x_i, preconditioned conjugate gradients,
    the constant mode and isolated grains are harmless: the system is
    consistent), then q = (1/V) sum_c phi_c r_c, phi_c = -H_c (G.r_c +
    theta_j - theta_i) from i to j, and k[:, f] = -q for G = e_f."""
    i, j = pairs[:, 0], pairs[:, 1]
    gr = branch  # G_f . r_c for G = e_f: column f
    diag = np.bincount(i, H, n) + np.bincount(j, H, n)
    pre = np.where(diag > 0, 1.0 / np.where(diag > 0, diag, 1.0), 0.0)

    def lap(t):
        w = H[:, None] * (t[i] - t[j])
        return np.stack([np.bincount(i, w[:, f], n) - np.bincount(j, w[:, f], n) for f in range(3)], axis=1)

    hb = H[:, None] * gr
    b = np.stack([np.bincount(i, hb[:, f], n) - np.bincount(j, hb[:, f], n) for f in range(3)], axis=1)
    th = np.zeros((n, 3))
    r = b.copy()
    z = pre[:, None] * r
    p = z.copy()
    rz = (r * z).sum(0)
    bn = np.sqrt((b * b).sum(0)).max()
    it = 0
    for it in range(maxiter):
        Ap = lap(p)
        pAp = (p * Ap).sum(0)
        al = np.where(pAp > 0, rz / np.where(pAp > 0, pAp, 1.0), 0.0)
        th += al * p
        r -= al * Ap
        if np.sqrt((r * r).sum(0)).max() <= tol * bn:
            break
        z = pre[:, None] * r
        rz_new = (r * z).sum(0)
        p = z + np.where(rz > 0, rz_new / np.where(rz > 0, rz, 1.0), 0.0) * p
        rz = rz_new
    phi = -H[:, None] * (gr + th[j] - th[i])
    q = np.einsum("cf,ci->if", phi, branch) / volume  # q[:, f] for G = e_f
    return -q, it + 1


def recount_contacts(x, d, Lx, Ly, Lz, off):
    """Brute-force contact list with the Lees-Edwards nearest image (README
    convention): set of (i, j), i < j, and their branch vectors."""
    pairs, branches = [], []
    for a in range(len(d) - 1):
        dx = x[a + 1:] - x[a]
        k = -np.round(dx[:, 1] / Ly)
        dx[:, 0] += k * off
        dx[:, 1] += k * Ly
        dx[:, 0] -= Lx * np.round(dx[:, 0] / Lx)
        dx[:, 2] -= Lz * np.round(dx[:, 2] / Lz)
        ov = 0.5 * (d[a] + d[a + 1:]) - np.linalg.norm(dx, axis=1)
        js = np.nonzero(ov > 0)[0]
        pairs.extend((a, a + 1 + q) for q in js)
        branches.extend(dx[js])
    return pairs, np.array(branches).reshape(-1, 3)


def analyse_snapshots(f, steady_from, ks, recount, shear_rate=math.nan):
    """Steady-network k on every steady snapshot; with recount, an independent
    recount of the contacts, sigma and k_sum on the last snapshot."""
    out = dict(snap_ratio1=[], snap_ratio2=[], snap_dirichlet=[], snap_dyn_over_steady1=[],
               snap_dyn_over_steady2=[], snap_strain=[], cg_iters=[])
    snaps = sorted(f["snapshots"].keys()) if "snapshots" in f else []
    last = None
    profiles = []  # mean v_x in 10 layers across y, over the steady snapshots (localisation check)
    for name in snaps:
        s = f["snapshots"][name]
        if float(s.attrs.get("strain", -1)) < steady_from - 1e-9 or "contacts" not in s:
            continue
        last = s
        if "velocities" in s and math.isfinite(shear_rate):
            y = np.asarray(s["positions"][()], dtype=float)[:, 1]
            vx = np.asarray(s["velocities"][()], dtype=float)[:, 0]
            Ly = float(s.attrs["Ly"])
            b = np.clip((y / Ly * 10).astype(int), 0, 9)
            profiles.append([vx[b == q].mean() / (shear_rate * Ly) if np.any(b == q) else math.nan for q in range(10)])
        pairs = np.asarray(s["contacts/pairs"][()], dtype=np.int64)
        if pairs.size == 0:
            continue
        branch = np.asarray(s["contacts/branch"][()], dtype=float)
        a = np.asarray(s["contacts/contact_radius"][()], dtype=float)
        V = float(s.attrs["Lx"] * s.attrs["Ly"] * s.attrs["Lz"])
        n = int(s["diameters"].shape[0])
        kst, iters = steady_network_k(n, pairs, branch, 2.0 * a * ks, V)
        ksum = np.asarray(s["k_sum"][()], dtype=float)
        s1, s2, _, _, _ = shear_plane(kst)
        k1, k2, _, _, _ = shear_plane(ksum)
        out["snap_ratio1"].append(s1 / k1)
        out["snap_ratio2"].append(s2 / k2)
        out["snap_dirichlet"].append(max_generalised_ratio(kst[None], ksum[None])[0])
        if "k_direct" in s:
            d1, d2, _, _, _ = shear_plane(np.asarray(s["k_direct"][()], dtype=float))
            out["snap_dyn_over_steady1"].append(d1 / s1)
            out["snap_dyn_over_steady2"].append(d2 / s2)
        out["snap_strain"].append(float(s.attrs["strain"]))
        out["cg_iters"].append(iters)
    res = {}
    if profiles:
        prof = np.nanmean(np.array(profiles), axis=0)
        yc = (np.arange(10) + 0.5) / 10
        slope, icpt = np.polyfit(yc, prof, 1)
        res["profile"] = dict(v=prof.tolist(), slope=float(slope),
                              rms=float(np.sqrt(np.mean((prof - (icpt + slope * yc)) ** 2))), n=len(profiles))
    for k, v in out.items():
        v = np.asarray(v, dtype=float)
        res[k] = dict(mean=float(v.mean()) if v.size else math.nan,
                      se=float(v.std() / math.sqrt(v.size - 1)) if v.size > 1 else math.nan, n=int(v.size))
    if recount and last is not None:
        x = np.asarray(last["positions"][()], dtype=float)
        d = np.asarray(last["diameters"][()], dtype=float)
        Lx, Ly, Lz, off = (float(last.attrs[k]) for k in ("Lx", "Ly", "Lz", "shear_offset"))
        pairs, br = recount_contacts(x, d, Lx, Ly, Lz, off)
        filep = np.asarray(last["contacts/pairs"][()], dtype=np.int64)
        mine = set(pairs)
        theirs = set(map(tuple, filep.tolist()))
        V = Lx * Ly * Lz
        pa = np.array(pairs).reshape(-1, 2)
        dij = 2 * d[pa[:, 0]] * d[pa[:, 1]] / (d[pa[:, 0]] + d[pa[:, 1]])
        dn = 0.5 * (d[pa[:, 0]] + d[pa[:, 1]]) - np.linalg.norm(br, axis=1)
        ksum_mine = np.einsum("c,ci,cj->ij", 2 * ks * np.sqrt(dij * dn), br, br) / V
        F = np.asarray(last["contacts/normal_force"][()], dtype=float) + np.asarray(last["contacts/tangential_force"][()], dtype=float)
        sig_mine = np.einsum("ci,cj->ij", F, np.asarray(last["contacts/branch"][()], dtype=float)) / V
        ksf = np.asarray(last["k_sum"][()], dtype=float)
        sgf = np.asarray(last["sigma"][()], dtype=float)
        res["recount"] = dict(strain=float(last.attrs["strain"]), contacts_file=len(theirs), contacts_mine=len(mine),
                              only_mine=len(mine - theirs), only_file=len(theirs - mine),
                              ksum_rel=float(np.abs(ksum_mine - ksf).max() / np.abs(ksf).max()),
                              sigma_rel=float(np.abs(sig_mine - sgf).max() / np.abs(sgf).max()))
    return res


# --------------------------------------------------------------------------
# reading

def parse_sweep(path):
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    d = os.path.dirname(os.path.abspath(path))
    out = os.path.normpath(os.path.join(d, doc["output_dir"]))
    return dict(path=path, output_dir=out, steady_from=doc.get("steady_from_strain"), doc=doc)


def read_summary_csv(output_dir):
    p = os.path.join(output_dir, "summary.csv")
    rows = {}
    if not os.path.exists(p):
        return rows
    with open(p, newline="") as f:
        for r in csv.DictReader(f):
            rows[r["run"]] = r
    return rows


def moving_average(x, w):
    if w <= 1 or x.size < w:
        return x.copy()
    c = np.cumsum(np.insert(x, 0, 0.0))
    out = np.full(x.size, math.nan)
    out[w - 1:] = (c[w:] - c[:-w]) / w
    return out


def read_run(path, steady_from, log, recount=True):
    name = os.path.splitext(os.path.basename(path))[0]
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        log.append(f"{name}: unreadable ({e})")
        return None
    with f:
        status = f.attrs.get("status", b"")
        status = status.decode() if isinstance(status, bytes) else str(status)
        cfg = tomllib.loads(f.attrs["config"] if isinstance(f.attrs["config"], str) else f.attrs["config"].decode())
        target = float(f.attrs["normal_stress"])
        run = dict(name=name, path=path, status=status, target=target,
                   mu=float(cfg["material"]["friction"]), kappa=float(f.attrs["kappa"]),
                   I=float(f.attrs["inertial_number"]), N=int(cfg["grains"]["count"]),
                   strain_total=float(cfg["loading"]["strain"]),
                   ks=float(cfg["material"]["conductivity"]),
                   time_scale=float(cfg.get("thermal", {}).get("time_scale", 1.0)),
                   version=str(f.attrs.get("granheat_version", "?")),
                   wall=float(f.attrs.get("wall_seconds", math.nan)),
                   us_per_grain_step=float(f.attrs.get("microseconds_per_grain_step", math.nan)))
        if "timeseries" not in f or "strain" not in f["timeseries"]:
            log.append(f"{name}: no timeseries")
            return None
        ts = {k: f["timeseries"][k][()] for k in f["timeseries"].keys()}
        # mean <f^(1/3)> of the normal forces f = Fn / <Fn> over the steady snapshots
        f13 = []
        if "snapshots" in f:
            for s in f["snapshots"].values():
                if float(s.attrs.get("strain", -1)) >= steady_from and "contacts" in s:
                    fn = np.asarray(s["contacts/normal_force"][()], dtype=float)
                    fn = fn.reshape(-1) if fn.ndim == 1 else np.linalg.norm(fn, axis=-1) if fn.shape[-1] == 3 else fn.reshape(-1)
                    fn = fn[fn > 0]
                    if fn.size:
                        f13.append(np.mean((fn / fn.mean()) ** (1 / 3)))
        run["f13"] = float(np.mean(f13)) if f13 else math.nan
        try:
            run["snap"] = analyse_snapshots(f, steady_from, float(cfg["material"]["conductivity"]),
                                            recount and status == "complete", float(f.attrs["shear_rate"]))
        except (KeyError, ValueError, OSError) as e:
            log.append(f"{name}: snapshot analysis failed: {e}")
            run["snap"] = {}
    strain = ts["strain"]
    n_rows = strain.size
    ts = {k: v[:n_rows] for k, v in ts.items() if v.shape[0] >= n_rows}
    run["strain_reached"] = float(strain[-1]) if n_rows else 0.0
    run["rows"] = n_rows
    # logs: wall time of every finished segment
    logp = os.path.splitext(path)[0] + ".log"
    segs = []
    if os.path.exists(logp):
        with open(logp, errors="replace") as lf:
            for line in lf:
                m = re.match(r"done: .* wall ([0-9.]+) s", line)
                if m:
                    segs.append(float(m.group(1)))
    run["wall_total"] = sum(segs) if segs else run["wall"]

    # derived series
    S = {}
    tgt = target
    sig, sn, st = ts["sigma"], ts["sigma_n"], ts["sigma_t"]
    S["syy"] = sig[:, 1, 1] / tgt
    S["sxy"] = -sig[:, 0, 1] / tgt  # shear stress, positive
    S["st_yy"] = st[:, 1, 1] / tgt
    S["st_xy"] = -st[:, 0, 1] / tgt
    S["st_yy_share"] = st[:, 1, 1] / sig[:, 1, 1]
    S["st_xy_share"] = st[:, 0, 1] / sig[:, 0, 1]
    S["skin_yy"] = ts["sigma_kin"][:, 1, 1] / tgt
    s1, s2, beta_s, e1, e2 = shear_plane(sig)
    S["sigma1"], S["sigma2"] = s1 / tgt, s2 / tgt
    S["sigma_n1"], S["sigma_n2"] = ts["sigma_n1"] / tgt, ts["sigma_n2"] / tgt
    # split of the eigenstresses of sigma into normal and tangential parts
    # (projections on sigma's principal axes: sigma_1 = sigma^n_1 + sigma^t_1)
    S["sn_on1"], S["sn_on2"] = project(sn, e1) / tgt, project(sn, e2) / tgt
    S["st_on1"], S["st_on2"] = project(st, e1) / tgt, project(st, e2) / tgt
    S["beta_sigma"] = ts["beta_sigma"]
    _, _, S["beta_sigma_total"], _, _ = shear_plane(sig + ts["sigma_kin"])  # contact + kinetic stress
    S["N1"] = (sig[:, 0, 0] - sig[:, 1, 1]) / tgt  # first normal stress difference (contact stress)
    S["N2"] = (sig[:, 1, 1] - sig[:, 2, 2]) / tgt
    S["beta_sigma_mine"] = beta_s
    S["beta_sigma_n"] = ts["beta_sigma_n"]
    S["beta_k"] = ts["beta_k"]
    for k in ["Z", "Z_nonrattler", "nu", "k1", "k2", "rattler_fraction", "kinetic_energy"]:
        S[k] = ts[k]
    S["k_zz"] = ts["k_sum"][:, 2, 2]
    S["k_yy"] = ts["k_sum"][:, 1, 1]
    S["k_xy"] = -ts["k_sum"][:, 0, 1]
    S["muZ"] = ts["nu"] * ts["Z"]
    S["mu_eff"] = S["sxy"] / S["syy"]
    if "k_direct" in ts:
        kd, kdc, ksum = ts["k_direct"], ts["k_direct_cond"], ts["k_sum"]
        S["kd1"], S["kd2"] = ts["k_direct1"], ts["k_direct2"]
        S["beta_kd"] = ts["beta_k_direct"]
        kc1, kc2, _, _, _ = shear_plane(kdc)
        S["kdc1"], S["kdc2"] = kc1, kc2
        S["ratio1"], S["ratio2"] = S["kd1"] / S["k1"], S["kd2"] / S["k2"]
        S["ratio_c1"], S["ratio_c2"] = kc1 / S["k1"], kc2 / S["k2"]
        S["ratio_zz"] = kd[:, 2, 2] / ksum[:, 2, 2]
        S["ratio_c_zz"] = kdc[:, 2, 2] / ksum[:, 2, 2]
        S["dirichlet_total"] = max_generalised_ratio(kd, ksum)
        S["dirichlet_cond"] = max_generalised_ratio(kdc, ksum)
        S["kd_asym"] = np.abs(kd[:, 0, 1] - kd[:, 1, 0]) / S["kd1"]
        qc, qa = ts["q_cond"], ts["q_adv"]
        for fi, ax in enumerate("xyz"):
            S[f"adv_{ax}"] = qa[:, fi, fi] / (qc[:, fi, fi] + qa[:, fi, fi])
        S["adv_mean"] = (S["adv_x"] + S["adv_y"] + S["adv_z"]) / 3
    run["series"] = S
    run["strain"] = strain
    sel = strain >= steady_from - 1e-9
    run["steady_from"] = steady_from
    run["steady_samples"] = int(sel.sum())
    run["st"] = {k: steady_stats(v[sel]) for k, v in S.items()}
    run["complete"] = status == "complete"

    # drift: first vs second half of the steady window (z-score)
    half = steady_from + 0.5 * (run["strain_total"] - steady_from)
    drift = {}
    for k in ["Z", "nu", "k1", "k2", "syy"]:
        a = steady_stats(S[k][sel & (strain < half)])
        b = steady_stats(S[k][strain >= half])
        z = (b["mean"] - a["mean"]) / math.hypot(a["se"], b["se"]) if a["n"] > 1 and b["n"] > 1 else math.nan
        rel = (b["mean"] - a["mean"]) / (0.5 * (a["mean"] + b["mean"])) if a["n"] and b["n"] else math.nan
        drift[k] = (z, rel)
    run["drift"] = drift
    # strain at which the 0.5-strain moving averages of Z, nu, k1 last leave
    # the steady band (steady mean +- 3 x the std of the same moving average in
    # the steady window)
    if n_rows > 2:
        dstrain = float(np.median(np.diff(strain)))
        w = max(1, int(round(0.5 / dstrain)))
        last_out = 0.0
        for k in ["Z", "nu", "k1"]:
            ma = moving_average(S[k], w)
            ref = ma[sel & np.isfinite(ma)]
            if ref.size < 3:
                continue
            band = 3 * ref.std() + 1e-12
            outside = np.where(np.isfinite(ma) & (np.abs(ma - S[k][sel].mean()) > band) & (strain < steady_from))[0]
            if outside.size:
                # the moving average is centred half a window earlier
                last_out = max(last_out, float(strain[outside[-1]]) - 0.5 * w * dstrain)
        run["strain_to_steady"] = last_out
    else:
        run["strain_to_steady"] = math.nan
    return run


# --------------------------------------------------------------------------
# series

def close(a, b, rel=1e-6):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def group_series(runs, ref):
    mu0, kappa0, I0 = ref
    out = {}
    kappas = sorted({r["kappa"] for r in runs if close(r["I"], I0)})
    for kap in kappas:
        out[("mu", float(f"{kap:.6g}"))] = sorted([r for r in runs if close(r["I"], I0) and close(r["kappa"], kap)],
                                  key=lambda r: r["mu"])
    out[("kappa",)] = sorted([r for r in runs if close(r["I"], I0) and close(r["mu"], mu0)], key=lambda r: r["kappa"])
    out[("I",)] = sorted([r for r in runs if close(r["kappa"], kappa0) and close(r["mu"], mu0)], key=lambda r: r["I"])
    return out


def val(r, k):
    return r["st"][k]["mean"]


def err(r, k):
    return r["st"][k]["se"]


def arr(rs, k):
    return np.array([val(r, k) for r in rs]), np.array([err(r, k) for r in rs])


def snap(r, k):
    d = r.get("snap", {}).get(k)
    return (d["mean"], d["se"]) if d and d["n"] > 0 else (math.nan, math.nan)


# --------------------------------------------------------------------------
# claims

class Claims:
    def __init__(self):
        self.rows = []

    def add(self, cid, paper, ours, tolerance, status, note="", gate=False):
        self.rows.append(dict(id=cid, paper=paper, ours=ours, tol=tolerance, status=status, note=note, gate=gate))

    def gated_failures(self):
        return [r for r in self.rows if r["gate"] and r["status"] == FAIL]


def below(x, se, limit, nsig=2.0):
    """Threshold test x <= limit resolved by the statistics: PASS if
    x + nsig SE <= limit, FAIL if x - nsig SE > limit, else INCONCLUSIVE;
    arrays: FAIL if any FAILs, else INCONCLUSIVE if any is, else PASS."""
    x, se = np.atleast_1d(np.asarray(x, dtype=float)), np.atleast_1d(np.asarray(se, dtype=float))
    se = np.where(np.isfinite(se), se, 0.0)
    lim = np.broadcast_to(np.asarray(limit, dtype=float), x.shape)
    if np.any(x - nsig * se > lim):
        return FAIL
    if np.any(x + nsig * se > lim):
        return INCONCLUSIVE
    return PASS


def trend(rs, xkey, key, direction, nsig=2.0):
    """Monotone trend test of key along rs (sorted by xkey): direction -1 for
    decreasing, +1 increasing. FAIL if a consecutive step goes the wrong way
    by more than nsig combined standard errors; PASS if the end-to-end change
    goes the right way by more than nsig SE and no step FAILs; else
    INCONCLUSIVE."""
    if len(rs) < 2:
        return NA, "fewer than 2 points"
    v, e = arr(rs, key)
    steps = []
    status = PASS
    for a in range(len(rs) - 1):
        dz = (v[a + 1] - v[a]) / max(math.hypot(e[a], e[a + 1]), 1e-300)
        steps.append(dz * direction)
        if dz * direction < -nsig:
            status = FAIL
    end = (v[-1] - v[0]) / max(math.hypot(e[0], e[-1]), 1e-300) * direction
    if status != FAIL and end < nsig:
        status = INCONCLUSIVE
    return status, "steps (z, + = claimed direction): " + ", ".join(f"{s:+.1f}" for s in steps)


def fmt(x, se=None, digits=4):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    if se is None or not math.isfinite(se):
        return f"{x:.{digits}g}"
    return f"{x:.{digits}g} ± {se:.2g}"


def powerlaw_fit(x, y, ey=None):
    """ln y = a + b ln x, weighted by (y/ey)^2 when given: (a, b, se_a, se_b)."""
    lx, ly = np.log(x), np.log(y)
    w = np.ones_like(lx) if ey is None else (y / np.maximum(ey, 1e-300)) ** 2
    A = np.stack([np.ones_like(lx), lx], axis=1)
    W = np.diag(w)
    cov = np.linalg.inv(A.T @ W @ A)
    coef = cov @ A.T @ W @ ly
    res = ly - A @ coef
    dof = max(len(lx) - 2, 1)
    # scale the covariance by the reduced chi^2 when it exceeds 1 (scatter beyond the error bars)
    chi2 = float(res @ W @ res) / dof
    cov = cov * max(chi2, 1.0) if len(lx) > 2 else cov
    return coef[0], coef[1], math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])


def collapse(runs, which):
    """Eq. 14: k_i / (ks (nu Z)^(2/3) kappa^(1/3)) = C (s_i / sigma_yy)^b over
    runs and i = 1, 2 with s = sigma^n (which = 'n') or sigma (which = 'total').
    Returns fitted C, b, their SE, the rms relative scatter of the fit, C and
    scatter with b fixed at 2/3, and b = 0 (isotropic eq. 13)."""
    xs, ys = [], []
    for r in runs:
        for i in (1, 2):
            s = val(r, f"sigma_n{i}") if which == "n" else val(r, f"sigma{i}")
            y = val(r, f"k{i}") / (r["ks"] * val(r, "muZ") ** (2 / 3) * r["kappa"] ** (1 / 3))
            xs.append(s)
            ys.append(y)
    x, y = np.array(xs), np.array(ys)
    out = dict(x=x, y=y)
    if x.size < 3:
        return out
    lx, ly = np.log(x), np.log(y)
    b, a = np.polyfit(lx, ly, 1)
    res = ly - (a + b * lx)
    n = lx.size
    s2 = float(res @ res) / max(n - 2, 1)
    sxx = float(((lx - lx.mean()) ** 2).sum())
    out.update(C=math.exp(a), b=b, se_b=math.sqrt(s2 / sxx) if sxx > 0 else math.nan,
               se_lnC=math.sqrt(s2 * (1 / n + lx.mean() ** 2 / sxx)) if sxx > 0 else math.nan,
               scatter=float(np.sqrt(np.mean((np.exp(res) - 1) ** 2))))
    for tag, bf in (("23", 2 / 3), ("0", 0.0)):
        a_f = float(np.mean(ly - bf * lx))
        r_f = ly - a_f - bf * lx
        out[f"C_{tag}"] = math.exp(a_f)
        out[f"scatter_{tag}"] = float(np.sqrt(np.mean((np.exp(r_f) - 1) ** 2)))
    return out


def evaluate_claims(runs, series, ref_run, ref, mode, coll):
    C = Claims()
    mu0, kappa0, I0 = ref
    kappa0 = float(f"{kappa0:.6g}")
    quick = mode == "quick"
    ok_runs = [r for r in runs if r["steady_samples"] >= 3]

    # P2: sigma_yy held at the target within 1 %
    dev = [(abs(val(r, "syy") - 1), r) for r in ok_runs]
    worst = max(dev, key=lambda t: t[0]) if dev else (math.nan, None)
    st = NA if not dev else below([d for d, _ in dev], [err(r, "syy") for _, r in dev], 0.01)
    C.add("P2", "steady strain-averaged sigma_yy = target within 1 % (PHYSICS.md 2)",
          f"worst run {worst[1]['name'] if worst[1] else '-'}: sigma_yy/target = {fmt(val(worst[1], 'syy'), err(worst[1], 'syy'))}" if worst[1] else "n/a",
          "|mean - 1| <= 1 %, every run", st)

    # 1: beta = 45 deg
    for key, label in (("beta_sigma", "sigma"), ("beta_k", "k")):
        b = np.array([val(r, key) for r in ok_runs])
        e = np.array([err(r, key) for r in ok_runs])
        if b.size == 0:
            C.add(f"1{label}", f"beta_{label} = 45 deg", "n/a", "", NA)
            continue
        dev = np.abs(b - 45)
        st = below(dev, e, 1.0)
        C.add(f"1-{label}", f"beta = 45 deg for {label} (paper: within 1 deg)",
              f"steady means {b.min():.2f} .. {b.max():.2f} deg over {b.size} runs "
              f"(reference {fmt(val(ref_run, key), err(ref_run, key), 3)})",
              "|<beta> - 45| <= 1 deg, every run", st,
              note="" if st == PASS else f"worst {ok_runs[int(np.argmax(dev - 2 * e))]['name']}")
        stds = np.array([r["st"][key]["std"] for r in ok_runs])
        st2 = PASS if np.median(stds) < 1 else FAIL
        C.add(f"1-{label}-fluct", f"fluctuations of beta_{label} below 1 deg",
              f"std of the instantaneous angle in the steady window: median {np.median(stds):.2f}, "
              f"range {stds.min():.2f} .. {stds.max():.2f} deg; run-to-run std of the means {b.std():.2f} deg",
              "median over runs of the time std < 1 deg", st2,
              note="the paper averages ~50 snapshots; 'fluctuations' may mean run-to-run scatter of the "
                   "means (given beside)")
        gate_st = below(dev, e, 5.0)
        C.add(f"G-beta-{label}", f"[CI gate] beta_{label} near 45 deg", f"{b.min():.2f} .. {b.max():.2f} deg",
              "|<beta> - 45| <= 5 deg, every run", gate_st, gate=True,
              note="catches sign / convention regressions; the physics claim is row 1")

    # 2: k independent of I
    rs = series[("I",)]
    if len(rs) >= 2:
        Is = np.array([r["I"] for r in rs])
        parts, stat = [], PASS
        for key in ("k1", "k2"):
            v, e = arr(rs, key)
            spread = (v.max() - v.min()) / v.mean()
            spread_se = math.hypot(e[np.argmax(v)], e[np.argmin(v)]) / v.mean()
            a, b, sa, sb = powerlaw_fit(Is, v, e)
            parts.append(f"{key}: (max-min)/mean = {100 * spread:.1f} % (± {100 * spread_se:.1f}), "
                         f"d ln {key}/d ln I = {b:+.3f} ± {sb:.3f}")
            if spread - 2 * spread_se > 0.05:
                stat = FAIL
            elif spread > 0.05 and stat == PASS:
                stat = INCONCLUSIVE
        C.add("2", f"k1, k2 independent of I for I in [{Is.min():g}, {Is.max():g}] (mu {mu0}, kappa {kappa0:g}; "
                   "paper range [3e-3, 0.1])", "; ".join(parts), "(max-min)/mean <= 5 % over the I range", stat)
    else:
        C.add("2", "k1, k2 independent of I", "fewer than 2 I values", "", NA)

    # 3: k ~ kappa^(1/3)
    rs = series[("kappa",)]
    if len(rs) >= 2:
        ks_ = np.array([r["kappa"] for r in rs])
        parts, stat = [], PASS
        for key in ("k1", "k2"):
            v, e = arr(rs, key)
            a, b, sa, sb = powerlaw_fit(ks_, v, e)
            parts.append(f"{key} ~ kappa^({b:.3f} ± {sb:.3f})")
            if abs(b - 1 / 3) - 2 * sb > 0.07:
                stat = FAIL
            elif abs(b - 1 / 3) > 0.07 and stat == PASS:
                stat = INCONCLUSIVE
        # what eq. 13 predicts given our nu Z
        v, _ = arr(rs, "muZ")
        _, bz, _, _ = powerlaw_fit(ks_, v)
        C.add("3", f"k grows roughly as kappa^(1/3) for kappa in [{ks_.min():g}, {ks_.max():g}] (mu {mu0}, I {I0})",
              "; ".join(parts) + f" (nu Z ~ kappa^({bz:.3f}), so eq. 13 expects {1 / 3 + 2 / 3 * bz:.3f})",
              "|exponent - 1/3| <= 0.07", stat)
        parts, stat = [], PASS
        for key in ("k1", "k2"):
            v, e = arr(rs, key)
            nz, _ = arr(rs, "muZ")
            a, b, sa, sb = powerlaw_fit(ks_, v / nz ** (2 / 3), e / nz ** (2 / 3))
            parts.append(f"{key}/(nu Z)^(2/3) ~ kappa^({b:.3f} ± {sb:.3f})")
            if abs(b - 1 / 3) - 2 * sb > 0.07:
                stat = FAIL
            elif abs(b - 1 / 3) > 0.07 and stat == PASS:
                stat = INCONCLUSIVE
        C.add("3c", "eq. 13: at fixed contact density k ~ kappa^(1/3) (k / (nu Z)^(2/3) vs kappa)",
              "; ".join(parts), "|exponent - 1/3| <= 0.07", stat,
              note="not a paper claim: separates the kappa^(1/3) of the contact size from the growth of nu Z")
        for key in ("k1", "k2"):
            st, note = trend(rs, "kappa", key, +1)
            C.add(f"G-kappa-{key}", f"[CI gate] {key} grows with kappa",
                  ", ".join(fmt(val(r, key), err(r, key)) for r in rs), "monotone, 2 SE per step", st, note, gate=True)
    else:
        C.add("3", "k ~ kappa^(1/3)", "fewer than 2 kappa values", "", NA)

    # 3b: sanity range
    k1s = [val(r, "k1") for r in ok_runs]
    k2s = [val(r, "k2") for r in ok_runs]
    if k1s:
        lo, hi = min(k2s + k1s), max(k1s + k2s)
        st = PASS if lo >= 0.1 / 1.3 and hi <= 0.35 * 1.3 else FAIL
        C.add("3b", "k/ks about 0.1 to 0.35 over the paper's kappa range (PHYSICS.md 3)",
              f"k1 {min(k1s):.4f} .. {max(k1s):.4f}, k2 {min(k2s):.4f} .. {max(k2s):.4f} over all runs",
              "k1 and k2 inside [0.1/1.3, 0.35 x 1.3]", st)

    # 4: k maximal at low mu, decreasing for mu in [0.1, 0.8]
    for key in ("k1", "k2"):
        parts, stat = [], None
        for kap in sorted(k[1] for k in series if k[0] == "mu"):
            rs = series[("mu", kap)]
            if len(rs) < 2:
                continue
            v, e = arr(rs, key)
            mus = [r["mu"] for r in rs]
            amax = mus[int(np.argmax(v))]
            dec = [r for r in rs if r["mu"] >= 0.1 - 1e-9]
            st, note = trend(dec, "mu", key, -1)
            st_max = PASS if amax <= 0.2 + 1e-9 else FAIL
            s = FAIL if FAIL in (st, st_max) else (INCONCLUSIVE if INCONCLUSIVE in (st, st_max) else st)
            if st == NA:
                s = st_max
            parts.append(f"kappa {kap:g}: max at mu = {amax:g}; mu >= 0.1 {note}")
            order = {PASS: 0, NA: 0, INCONCLUSIVE: 1, FAIL: 2}
            stat = s if stat is None or order[s] > order[stat] else stat
        if stat is None:
            C.add(f"4-{key}", f"{key} maximal at low mu, decreasing for mu in [0.1, 0.8]", "no mu series", "", NA)
            continue
        C.add(f"4-{key}", f"{key} maximal at low mu (<= 0.2) and decreasing for mu in [0.1, 0.8] (I {I0})",
              "; ".join(parts), "argmax mu <= 0.2; no step up by > 2 SE, end-to-end down by > 2 SE", stat,
              gate=True)

    # 5: Z about 6 at low friction, decreasing with mu
    rs = series.get(("mu", kappa0), [])
    if rs:
        z0 = rs[0]
        st = below(abs(val(z0, "Z") - 6), err(z0, "Z"), 0.5)
        C.add("5a", f"Z about 6 at low friction (mu = {z0['mu']:g}, kappa {kappa0:g}, I {I0})",
              f"Z = {fmt(val(z0, 'Z'), err(z0, 'Z'))} (non-rattlers {fmt(val(z0, 'Z_nonrattler'), err(z0, 'Z_nonrattler'))}); "
              f"max over the mu series {max(val(r, 'Z') for r in rs):.3f}",
              "|Z - 6| <= 0.5", st,
              note="" if st == PASS else "see 'Findings' below")
        zv = [val(r, "Z") for r in rs]
        amax = rs[int(np.argmax(zv))]["mu"]
        st, note = trend([r for r in rs if r["mu"] >= 0.1 - 1e-9], "mu", "Z", -1)
        if amax > 0.2 + 1e-9:
            st = FAIL
        C.add("5b", f"Z maximal at low friction, then decreasing with mu (kappa {kappa0:g}, I {I0}; paper: 'reaches a "
                    "maximum of about 6 for a low value of friction and then decreases')",
              ", ".join(f"{r['mu']:g}: {val(r, 'Z'):.3f}" for r in rs) + f"; max at mu = {amax:g}",
              "argmax mu <= 0.2; for mu >= 0.1 no step up by > 2 SE, end-to-end down by > 2 SE", st, note)
        st, note = trend(rs, "mu", "nu", -1)
        C.add("5c", f"nu decreasing with mu (kappa {kappa0:g}, I {I0})",
              ", ".join(f"{r['mu']:g}: {val(r, 'nu'):.4f}" for r in rs), "monotone, 2 SE per step", st, note)
    rs = series[("I",)]
    st, note = trend(rs, "I", "nu", -1)
    C.add("5d", f"nu decreasing with I (mu {mu0}, kappa {kappa0:g})",
          ", ".join(f"{r['I']:g}: {val(r, 'nu'):.4f}" for r in rs), "monotone, 2 SE per step", st, note, gate=True)

    # 6: sigma^t about 20 % of the shear stress, under 3 % of sigma_yy
    fig5 = {id(r): r for k in (("mu", kappa0), ("kappa",), ("I",)) for r in series.get(k, [])}
    fig5 = list(fig5.values())
    if ok_runs:
        sh5 = np.array([val(r, "st_xy_share") for r in fig5]) if fig5 else np.array([math.nan])
        yy5 = np.array([val(r, "st_yy_share") for r in fig5]) if fig5 else np.array([math.nan])
        ey5 = np.array([err(r, "st_yy_share") for r in fig5]) if fig5 else np.array([math.nan])
        sh = np.array([val(r, "st_xy_share") for r in ok_runs])
        syy = np.array([val(r, "st_yy_share") for r in ok_runs])
        eyy = np.array([err(r, "st_yy_share") for r in ok_runs])
        imax = int(np.argmax(sh))
        st = PASS if 0.15 <= sh.max() <= 0.25 else FAIL
        C.add("6a", "sigma^t contributes about (up to) 20 % of the shear stress",
              f"sigma^t_xy/sigma_xy: reference {fmt(val(ref_run, 'st_xy_share'), err(ref_run, 'st_xy_share'), 3)}, "
              f"range {sh.min():.3f} .. {sh.max():.3f} (max at {ok_runs[imax]['name']}); in the paper's Fig. 5 "
              f"series (mu at kappa {kappa0:g}, kappa and I series) {np.nanmin(sh5):.3f} .. {np.nanmax(sh5):.3f}",
              "max over runs in [0.15, 0.25]", st)
        worst = int(np.argmax(np.abs(syy)))
        st = below(np.abs(syy), eyy, 0.03)
        C.add("6b", "sigma^t under 3 % of sigma_yy",
              f"sigma^t_yy/sigma_yy: reference {fmt(val(ref_run, 'st_yy_share'), err(ref_run, 'st_yy_share'), 3)}, "
              f"range {syy.min():.4f} .. {syy.max():.4f} (worst {ok_runs[worst]['name']}); Fig. 5 series "
              f"{np.nanmin(yy5):.4f} .. {np.nanmax(yy5):.4f}",
              "|share| < 3 %, every run", st)
        st = below(np.abs(yy5), ey5, 0.03)
        C.add("G-6b", "[CI gate] sigma^t under 3 % of sigma_yy in the paper's Fig. 5 series",
              f"{np.nanmin(yy5):.4f} .. {np.nanmax(yy5):.4f} over {len(fig5)} runs", "|share| < 3 %", st,
              gate=True, note="the mu series at kappa 3e-4 and 3e-3 (Fig. 6 only) are in row 6b")

    # 7: steady state after gamma ~ 4; ~50 samples every 0.1
    if ok_runs:
        g = np.array([r["strain_to_steady"] for r in ok_runs])
        sf = ok_runs[0]["steady_from"]
        # practical tolerance on a drift between the two halves of the steady window
        drift_tol = dict(Z=0.02, nu=0.005, k1=0.02, k2=0.02, syy=0.02)
        drift = [(abs(z), r["name"], k, rel) for r in ok_runs for k, (z, rel) in r["drift"].items() if math.isfinite(z)]
        worst = max(drift) if drift else (math.nan, "-", "-", math.nan)
        big = sum(1 for d in drift if d[0] > 3)
        relevant = [d for d in drift if d[0] > 3 and abs(d[3]) > drift_tol[d[2]]]
        worst_rel = max(drift, key=lambda d: abs(d[3]) / drift_tol[d[2]]) if drift else (math.nan, "-", "-", math.nan)
        st = PASS if np.nanmax(g) <= 4.5 else FAIL
        C.add("7a", "steady state after a strain of about 4",
              f"strain where the 0.5-strain moving averages of Z, nu, k1 enter their steady band (steady mean ± 3 std "
              f"of the moving average): reference {ref_run['strain_to_steady']:.2f}, median {np.nanmedian(g):.2f}, "
              f"max {np.nanmax(g):.2f} ({ok_runs[int(np.nanargmax(g))]['name']})",
              "every run in its band by strain 4.5", st)
        st = PASS if not relevant else FAIL
        C.add("7c", f"the steady window (from strain {sf:g}) is stationary (not a paper claim)",
              f"first vs second half of the window for Z, nu, k1, k2, sigma_yy: worst |z| = {worst[0]:.1f} "
              f"({worst[2]} {100 * worst[3]:+.2f} %, {worst[1]}), {big} of {len(drift)} with |z| > 3 (0.27 % expected "
              f"each if the SEs were exact); largest relative drift {worst_rel[2]} {100 * worst_rel[3]:+.2f} % "
              f"({worst_rel[1]}); {len(relevant)} drifts both significant and relevant",
              "no drift with |z| > 3 that also exceeds 2 % (nu: 0.5 %)", st,
              note="criterion refined after the first runs: nu drifts of ~0.1 % reached |z| ~ 4 because the SE of "
                   "the smooth nu series is underestimated from ~30 rows")
        ns = [r["steady_samples"] for r in ok_runs]
        dstrain = float(np.median(np.diff(ref_run["strain"])))
        st = PASS if min(ns) >= 45 else FAIL
        C.add("7b", "about 50 samples every 0.1 strain in the steady window",
              f"{min(ns)} .. {max(ns)} rows every {dstrain:.3g} strain; integrated autocorrelation time of k1 "
              f"(reference) {ref_run['st']['k1']['tau']:.1f} rows",
              ">= 45 rows", st if not quick else NA,
              note="--quick: 1000 grains, shorter window, rows every 0.05" if quick else "")

    # 8: eq. 14 collapse with sigma^n, not with sigma
    cn, ct = coll["n"], coll["total"]
    if "b" in cn:
        st_b = below(abs(cn["b"] - 2 / 3), cn["se_b"], 0.1)
        C.add("8a", "eq. 14 with sigma^n: exponent b = 2/3",
              f"fitted b = {cn['b']:.3f} ± {cn['se_b']:.3f}, C = {cn['C']:.4f}; total sigma: b = {ct['b']:.3f} ± {ct['se_b']:.3f}, "
              f"C = {ct['C']:.4f}", "|b - 2/3| <= 0.1", st_b)
        st_c = PASS if cn["scatter_23"] <= 0.05 else FAIL
        C.add("8b", "eq. 14 with b = 2/3 and sigma^n collapses all runs",
              f"rms relative scatter about the fit: sigma^n {100 * cn['scatter_23']:.2f} % (b = 2/3, C = {cn['C_23']:.4f}), "
              f"{100 * cn['scatter']:.2f} % (fitted b); isotropic eq. 13 (b = 0) {100 * cn['scatter_0']:.2f} %",
              "scatter <= 5 %", st_c)
        ratio = ct["scatter_23"] / max(cn["scatter_23"], 1e-12)
        st_d = PASS if ratio >= 1.5 else FAIL
        C.add("8c", "with the total stress eq. 14 does not collapse",
              f"rms scatter with total sigma (b = 2/3): {100 * ct['scatter_23']:.2f} %, {ratio:.2f} x that with sigma^n; "
              f"with b fitted: {100 * ct['scatter']:.2f} % vs {100 * cn['scatter']:.2f} %",
              "scatter(sigma) >= 1.5 x scatter(sigma^n), b = 2/3", st_d)

    # 9: Dirichlet bound k_direct <= k_sum (PHYSICS.md 5)
    kruns = [r for r in ok_runs if "ratio1" in r["st"]]
    if kruns:
        for key, label, gate in (("dirichlet_cond", "conductive flux", True), ("dirichlet_total", "total flux (with advection)", False)):
            m = np.array([val(r, key) for r in kruns])
            e = np.array([err(r, key) for r in kruns])
            st = below(m, e, 1.0)
            C.add(f"9-{key.split('_')[1]}", f"k_direct <= k_sum for every G ({label}; PHYSICS.md 5)",
                  f"max over G of G.k_direct.G / G.k_sum.G, steady mean: {m.min():.4f} .. {m.max():.4f}",
                  "<= 1, every run", st, gate=gate)
        r1 = np.array([val(r, "ratio1") for r in kruns])
        r2 = np.array([val(r, "ratio2") for r in kruns])
        st = below(np.concatenate([r1, r2]), np.array([err(r, "ratio1") for r in kruns] + [err(r, "ratio2") for r in kruns]), 1.0)
        C.add("9-eig", "[CI gate] k_direct1 <= k1 and k_direct2 <= k2 (total flux)",
              f"k_direct1/k1 {r1.min():.4f} .. {r1.max():.4f}; k_direct2/k2 {r2.min():.4f} .. {r2.max():.4f}",
              "<= 1, every run", st, gate=True)
    sn = [r for r in ok_runs if r.get("snap", {}).get("snap_dirichlet", {}).get("n", 0) > 0]
    if sn:
        m = np.array([r["snap"]["snap_dirichlet"]["mean"] for r in sn])
        worst_snap = max(max(r["snap"]["snap_dirichlet"]["mean"], 0) for r in sn)
        st = PASS if worst_snap <= 1 + 1e-6 else FAIL
        nsnap = sum(r["snap"]["snap_dirichlet"]["n"] for r in sn)
        C.add("9-steady", "Dirichlet bound on the exact steady field of each frozen snapshot network "
                          "(independent solve in report.py)",
              f"max over G of G.k_steady.G / G.k_sum.G: {m.min():.4f} .. {m.max():.4f} (run means over {nsnap} "
              "steady snapshots)", "<= 1 (a theorem: any excess is a measurement bug)", st, gate=True)
    pr = [r for r in ok_runs if "profile" in r.get("snap", {})]
    if pr:
        sl = np.array([r["snap"]["profile"]["slope"] for r in pr])
        rms = np.array([r["snap"]["profile"]["rms"] for r in pr])
        worst = pr[int(np.argmax(np.abs(sl - 1) + rms))]
        st = PASS if np.all(np.abs(sl - 1) <= 0.05) and np.all(rms <= 0.03) else FAIL
        C.add("H", "homogeneous shear, no localisation (paper: 'since no localisation develops the stresses are "
                   "homogeneous')",
              f"mean v_x in 10 layers across y over the steady snapshots: slope / gamma_dot {sl.min():.3f} .. {sl.max():.3f}, "
              f"rms deviation from the line {rms.min():.3f} .. {rms.max():.3f} of gamma_dot Ly (worst {worst['name']})",
              "|slope - 1| <= 0.05 and rms <= 0.03, every run", st)
    rc = [r for r in ok_runs if "recount" in r.get("snap", {})]
    if rc:
        bad = [r for r in rc if r["snap"]["recount"]["only_mine"] or r["snap"]["recount"]["only_file"]
               or r["snap"]["recount"]["ksum_rel"] > 1e-9 or r["snap"]["recount"]["sigma_rel"] > 1e-9]
        ksr = max(r["snap"]["recount"]["ksum_rel"] for r in rc)
        sgr = max(r["snap"]["recount"]["sigma_rel"] for r in rc)
        C.add("M", "measurement pipeline: brute-force recount of the contacts (Lees-Edwards images), k_sum (eq. 8) "
                   "and sigma (eq. 5) from the last snapshot of every run",
              f"{len(rc) - len(bad)} of {len(rc)} runs identical contact sets; max relative difference k_sum "
              f"{ksr:.1e}, sigma {sgr:.1e}", "same contacts, differences <= 1e-9", PASS if not bad else FAIL,
              gate=True, note="" if not bad else "differ: " + ", ".join(r["name"] for r in bad))
    return C


# --------------------------------------------------------------------------
# figures

SERIES_STYLE = {}


def errplot(ax, x, rs, key, marker, label, filled=True, color=None, scale=1.0):
    v, e = arr(rs, key)
    ax.errorbar(x, v * scale, yerr=e * scale, marker=marker, ls="-", capsize=2, label=label, color=color,
                mfc=color if filled else "white", ms=5)


def fig_transient(ref_run, path, what="reference run"):
    S, g = ref_run["series"], ref_run["strain"]
    fig, axs = plt.subplots(2, 3, figsize=(13, 7))
    ax = axs[0, 0]
    ax.plot(g, S["syy"], label=r"$\sigma_{yy}$/target")
    ax.plot(g, S["sxy"], label=r"$|\sigma_{xy}|$/target")
    ax.plot(g, S["st_yy"], label=r"$\sigma^t_{yy}$/target")
    ax.plot(g, S["st_xy"], label=r"$|\sigma^t_{xy}|$/target")
    ax.set_ylabel("stress / target")
    ax.legend(fontsize=8)
    axs[0, 1].plot(g, S["Z"], label="Z (all grains)")
    axs[0, 1].plot(g, S["Z_nonrattler"], label="Z (non-rattlers)")
    axs[0, 1].set_ylabel("Z")
    axs[0, 1].legend(fontsize=8)
    axs[0, 2].plot(g, S["nu"])
    axs[0, 2].set_ylabel(r"$\nu$")
    axs[1, 0].plot(g, S["k1"], label=r"$k_1$ (k_sum)")
    axs[1, 0].plot(g, S["k2"], label=r"$k_2$ (k_sum)")
    axs[1, 0].plot(g, S["k_yy"], lw=0.8, label=r"$k_{yy}$ (k_sum)")
    axs[1, 0].plot(g, S["k_xy"], lw=0.8, label=r"$|k_{xy}|$ (k_sum)")
    if "kd1" in S:
        axs[1, 0].plot(g, S["kd1"], "--", label=r"$k_{direct,1}$")
        axs[1, 0].plot(g, S["kd2"], "--", label=r"$k_{direct,2}$")
    axs[1, 0].set_ylabel("k / ks")
    axs[1, 0].legend(fontsize=8)
    axs[1, 1].plot(g, S["beta_sigma"], label=r"$\beta_\sigma$")
    axs[1, 1].plot(g, S["beta_k"], label=r"$\beta_k$")
    if "beta_kd" in S:
        axs[1, 1].plot(g, S["beta_kd"], label=r"$\beta_{k,direct}$")
    axs[1, 1].axhline(45, color="k", lw=0.5)
    axs[1, 1].set_ylabel("beta (deg)")
    axs[1, 1].legend(fontsize=8)
    axs[1, 2].semilogy(g, S["kinetic_energy"])
    axs[1, 2].set_ylabel("kinetic energy")
    for ax in axs.flat:
        ax.axvspan(ref_run["steady_from"], g.max(), color="0.9", zorder=-1)
        ax.set_xlabel(r"strain $\gamma$")
    fig.suptitle(f"Fig. 2: transient to the steady state, {what} {ref_run['name']} "
                 f"(mu {ref_run['mu']:g}, kappa {ref_run['kappa']:g}, I {ref_run['I']:g}, N {ref_run['N']}); "
                 "grey: steady window", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def three_axes(series, kappa0, keys_rows, ylabels, path, title):
    """rows of panels (one per entry of keys_rows), columns mu / kappa / I."""
    nrow = len(keys_rows)
    fig, axs = plt.subplots(nrow, 3, figsize=(13, 3.3 * nrow), squeeze=False)
    mu_rs = series.get(("mu", kappa0), [])
    for row, keys in enumerate(keys_rows):
        for col, (rs, xk, xl, logx) in enumerate(((mu_rs, "mu", r"$\mu$", False),
                                                   (series[("kappa",)], "kappa", r"$\kappa$", True),
                                                   (series[("I",)], "I", "I", True))):
            ax = axs[row, col]
            if not rs:
                continue
            x = np.array([r[xk] for r in rs])
            for (key, label, marker, filled, color) in keys:
                if key not in rs[0]["st"]:
                    continue
                errplot(ax, x, rs, key, marker, label, filled, color)
            if logx:
                ax.set_xscale("log")
            ax.set_xlabel(xl)
            ax.set_ylabel(ylabels[row])
            if col == 0:
                ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig_collapse(runs, series, ref, coll, path):
    fig, axs = plt.subplots(1, 2, figsize=(12, 5))
    markers = {}
    mk = iter(["o", "s", "^", "D", "v", "P", "X"])
    groups = [(f"mu series, kappa {k[1]:g}", series[k]) for k in sorted(x for x in series if x[0] == "mu")]
    groups.append(("I series", series[("I",)]))
    for ax, which, lab in ((axs[0], "total", r"$\sigma_{1,2}/\sigma_{yy}$ (total stress)"),
                           (axs[1], "n", r"$\sigma^n_{1,2}/\sigma_{yy}$ (normal-force stress)")):
        c = coll[which]
        for gi, (gname, rs) in enumerate(groups):
            if not rs:
                continue
            m = ["o", "s", "^", "D", "v"][gi % 5]
            for i, filled in ((1, True), (2, False)):
                x = np.array([val(r, f"sigma_n{i}") if which == "n" else val(r, f"sigma{i}") for r in rs])
                y = np.array([val(r, f"k{i}") / (r["ks"] * val(r, "muZ") ** (2 / 3) * r["kappa"] ** (1 / 3)) for r in rs])
                ax.plot(x, y, m, mfc=f"C{gi}" if filled else "white", mec=f"C{gi}", ls="none",
                        label=gname if i == 1 else None)
        if "b" in c:
            xx = np.linspace(c["x"].min() * 0.95, c["x"].max() * 1.05, 50)
            ax.plot(xx, c["C"] * xx ** c["b"], "k-", lw=1,
                    label=f"fit: C={c['C']:.3f}, b={c['b']:.3f} (scatter {100 * c['scatter']:.1f} %)")
            ax.plot(xx, c["C_23"] * xx ** (2 / 3), "k--", lw=1,
                    label=f"b=2/3: C={c['C_23']:.3f} (scatter {100 * c['scatter_23']:.1f} %)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(lab)
        ax.set_ylabel(r"$k_{1,2} / (k_s (\nu Z)^{2/3} \kappa^{1/3})$")
        ax.legend(fontsize=7)
    fig.suptitle("Fig. 6: eq. 14 collapse (filled: major 1, open: minor 2)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig_direct(runs, series, kappa0, path):
    fig, axs = plt.subplots(2, 3, figsize=(14, 8))
    ax = axs[0, 0]
    kr = [r for r in runs if "kd1" in r["st"]]
    for i, filled in ((1, True), (2, False)):
        x, ex = arr(kr, f"k{i}")
        y, ey = arr(kr, f"kd{i}")
        ax.errorbar(x, y, xerr=ex, yerr=ey, fmt="o", mfc="C0" if filled else "white", mec="C0", ecolor="C0",
                    label=f"eigenvalue {i}, total flux")
        y, ey = arr(kr, f"kdc{i}")
        ax.errorbar(x, y, xerr=ex, yerr=ey, fmt="s", mfc="C1" if filled else "white", mec="C1", ecolor="C1",
                    label=f"eigenvalue {i}, conductive flux", ms=4)
    lim = [min(ax.get_xlim()[0], ax.get_ylim()[0]), max(ax.get_xlim()[1], ax.get_ylim()[1])]
    ax.plot(lim, lim, "k-", lw=0.7, label="k_direct = k_sum")
    ax.set_xlabel("k_sum eigenvalue / ks")
    ax.set_ylabel("k_direct eigenvalue / ks")
    ax.legend(fontsize=7)
    ax.set_title("every run")
    mu_rs = series.get(("mu", kappa0), [])
    for ax, rs, xk, xl, logx in ((axs[0, 1], mu_rs, "mu", r"$\mu$", False),
                                 (axs[0, 2], series[("kappa",)], "kappa", r"$\kappa$", True),
                                 (axs[1, 0], series[("I",)], "I", "I", True)):
        rs = [r for r in rs if "ratio1" in r["st"]]
        if not rs:
            continue
        x = np.array([r[xk] for r in rs])
        errplot(ax, x, rs, "ratio1", "o", r"$k_{direct,1}/k_1$", True, "C0")
        errplot(ax, x, rs, "ratio2", "o", r"$k_{direct,2}/k_2$", False, "C0")
        errplot(ax, x, rs, "ratio_c1", "s", r"conductive $k_{direct,1}/k_1$", True, "C1")
        errplot(ax, x, rs, "ratio_c2", "s", r"conductive $k_{direct,2}/k_2$", False, "C1")
        for i, filled in ((1, True), (2, False)):
            v = np.array([snap(r, f"snap_ratio{i}") for r in rs])
            ax.errorbar(x, v[:, 0], yerr=v[:, 1], marker="D", ls=":", color="C2", mfc="C2" if filled else "white",
                        capsize=2, ms=5, label=f"steady network (snapshots), eigenvalue {i}")
        ax.axhline(1, color="k", lw=0.5)
        if logx:
            ax.set_xscale("log")
        ax.set_xlabel(xl)
        ax.set_ylabel("k_direct / k_sum")
        ax.legend(fontsize=7)
    ax = axs[1, 1]
    rs = [r for r in series[("I",)] if "adv_x" in r["st"]]
    if rs:
        x = np.array([r["I"] for r in rs])
        for ax_, m in (("x", "o"), ("y", "s"), ("z", "^")):
            errplot(ax, x, rs, f"adv_{ax_}", m, f"gradient along {ax_}")
        ax.set_xscale("log")
        ax.set_xlabel("I")
        ax.set_ylabel(r"$q_{adv}/(q_{cond}+q_{adv})$ along G")
        ax.legend(fontsize=7)
        ax.set_title(f"advective share (mu {rs[0]['mu']:g}, kappa {rs[0]['kappa']:g})")
    ax = axs[1, 2]
    rs = [r for r in mu_rs if "adv_x" in r["st"]]
    if rs:
        x = np.array([r["mu"] for r in rs])
        for ax_, m in (("x", "o"), ("y", "s"), ("z", "^")):
            errplot(ax, x, rs, f"adv_{ax_}", m, f"gradient along {ax_}")
        ax.set_xlabel(r"$\mu$")
        ax.set_ylabel(r"$q_{adv}/(q_{cond}+q_{adv})$ along G")
        ax.legend(fontsize=7)
        ax.set_title(f"advective share (kappa {kappa0:g}, I {rs[0]['I']:g})")
    fig.suptitle("New: direct conductivity (flux over imposed gradient) vs the conductance sum k_sum", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --------------------------------------------------------------------------
# report

def md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for r in rows:
        out.append("| " + " | ".join(str(c).replace("|", "\\|") for c in r) + " |")
    return "\n".join(out)


def read_kv(path):
    d = {}
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                if "=" in line:
                    k, v = line.rstrip("\n").split("=", 1)
                    d[k] = v
    return d


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--mode", choices=["full", "quick"], default="full")
    p.add_argument("--out", required=True, help="output folder of run.sh (machine.txt, invocations.txt)")
    p.add_argument("--report", required=True, help="report folder")
    p.add_argument("--sweep", action="append", required=True)
    p.add_argument("--reference", default="0.4,1e-3,0.1", help="mu,kappa,I of the reference run")
    a = p.parse_args()
    t0 = time.time()
    ref = tuple(float(f"{float(x):.6g}") for x in a.reference.split(","))
    os.makedirs(a.report, exist_ok=True)
    log = []
    runs, sweeps, xcheck = [], [], []
    for sp in a.sweep:
        sw = parse_sweep(sp)
        sweeps.append(sw)
        summary = read_summary_csv(sw["output_dir"])
        files = sorted(f for f in glob.glob(os.path.join(sw["output_dir"], "*.h5"))
                       if not f.endswith(".ckpt.h5") and os.path.basename(f) != "summary.h5")
        steady_from = sw["steady_from"]
        for fp in files:
            r = None
            for attempt in range(3):  # outputs being written / a library being rebuilt: retry
                try:
                    r = read_run(fp, steady_from if steady_from is not None else 0.0, log)
                    break
                except (OSError, KeyError) as e:
                    log.append(f"{os.path.basename(fp)}: read attempt {attempt + 1} failed: {e}")
                    time.sleep(2)
            if r is None:
                continue
            if steady_from is None:
                r = read_run(fp, 0.5 * r["strain_total"], log)
            r["sweep"] = os.path.basename(sp)
            s = summary.get(r["name"])
            if s:
                for k, mine in (("k1", "k1"), ("Z", "Z"), ("nu", "nu"), ("k_direct1", "kd1")):
                    col = f"{k}_mean"
                    if col in s and s[col] not in ("", "nan") and mine in r["st"]:
                        theirs = float(s[col])
                        se_t = float(s.get(f"{k}_stderr") or "nan")
                        xcheck.append((r["name"], k, theirs, r["st"][mine]["mean"], se_t, r["st"][mine]["se"]))
                r["summary_status"] = s.get("status", "")
            else:
                r["summary_status"] = "(not in summary.csv)"
            # only complete runs enter the figures and claims; partial ones are listed
            runs.append(r)
    if not runs:
        print("report.py: no readable run outputs", file=sys.stderr)
        for l in log:
            print("  " + l, file=sys.stderr)
        return 2

    # duplicates (same mu, kappa, I in two sweeps): keep the first
    seen, uniq = {}, []
    for r in runs:
        key = (round(r["mu"], 6), float(f"{r['kappa']:.6g}"), float(f"{r['I']:.6g}"), r["time_scale"])
        if key in seen:
            log.append(f"{r['name']} ({r['sweep']}) duplicates {seen[key]['name']}: not used")
            continue
        seen[key] = r
        uniq.append(r)
    # runs with a non-default thermal time scale only enter the k_direct section
    lag_runs = [r for r in uniq if r["time_scale"] != 1.0 and r["complete"] and r["steady_samples"] >= 3]
    complete = [r for r in uniq if r["complete"] and r["steady_samples"] >= 3 and r["time_scale"] == 1.0]
    partial = [r for r in uniq if not (r["complete"] and r["steady_samples"] >= 3)]

    series = group_series(complete, ref)
    ref_candidates = [r for r in complete if close(r["mu"], ref[0]) and close(r["kappa"], ref[1]) and close(r["I"], ref[2])]
    if not ref_candidates:
        print("report.py: the reference run (mu %g, kappa %g, I %g) is not complete yet" % ref, file=sys.stderr)
        ref_run = complete[0] if complete else None
    else:
        ref_run = ref_candidates[0]
    if ref_run is None:
        print("report.py: no complete run yet", file=sys.stderr)
        write_partial_report(a, uniq, log)
        return 2 if a.mode == "quick" else 0

    coll = {"n": collapse(complete, "n"), "total": collapse(complete, "total")}
    claims = evaluate_claims(complete, series, ref_run, ref, a.mode, coll)

    # figures
    figs = []
    # the paper's Fig. 2 is at I = 0.01 (mu 0.4, kappa 1e-3); the reference run (I 0.1) beside it
    paper2 = [r for r in series[("I",)] if close(r["I"], 0.01)]
    if paper2:
        fig_transient(paper2[0], os.path.join(a.report, "fig2_transient.png"), "paper's case")
        figs.append(("fig2_transient.png", "Fig. 2: transient to the steady state (the paper's case, I = 0.01)"))
        fig_transient(ref_run, os.path.join(a.report, "fig2b_transient_reference.png"))
        figs.append(("fig2b_transient_reference.png", "Fig. 2b: transient of the reference run (I = 0.1)"))
    else:
        fig_transient(ref_run, os.path.join(a.report, "fig2_transient.png"))
        figs.append(("fig2_transient.png", "Fig. 2: transient to the steady state (reference run)"))
    k0 = ref[1]
    three_axes(series, k0, [
        [("k1", "$k_1$ (k_sum)", "o", True, "C0"), ("k2", "$k_2$ (k_sum)", "o", False, "C0")],
        [("sigma1", r"$\sigma_1$/$\sigma_{yy}$", "s", True, "C3"), ("sigma2", r"$\sigma_2$/$\sigma_{yy}$", "s", False, "C3")]],
        ["k / ks", r"$\sigma$ / $\sigma_{yy}$ target"], os.path.join(a.report, "fig3_k_sigma.png"),
        f"Fig. 3: eigenconductivities and eigenstresses vs mu (I {ref[2]:g}, kappa {k0:g}), "
        f"kappa (mu {ref[0]:g}, I {ref[2]:g}), I (mu {ref[0]:g}, kappa {k0:g}); bars: 1 SE")
    figs.append(("fig3_k_sigma.png", "Fig. 3: k1, k2 and sigma1, sigma2 vs mu, kappa, I"))
    three_axes(series, k0, [[("nu", r"$\nu$", "o", True, "C2")],
                            [("Z", "Z (all grains)", "o", True, "C4"), ("Z_nonrattler", "Z (non-rattlers)", "s", False, "C4")]],
               [r"$\nu$", "Z"], os.path.join(a.report, "fig4_nu_Z.png"),
               "Fig. 4: solid fraction and coordination number vs mu, kappa, I; bars: 1 SE")
    figs.append(("fig4_nu_Z.png", "Fig. 4: nu and Z vs mu, kappa, I"))
    three_axes(series, k0, [[("sigma1", r"$\sigma_1$", "o", True, "k"), ("sn_on1", r"$\sigma^n_1$", "s", True, "C0"),
                             ("st_on1", r"$\sigma^t_1$", "^", True, "C1"),
                             ("sigma2", r"$\sigma_2$", "o", False, "k"), ("sn_on2", r"$\sigma^n_2$", "s", False, "C0"),
                             ("st_on2", r"$\sigma^t_2$", "^", False, "C1")],
                            [("st_xy_share", r"$\sigma^t_{xy}/\sigma_{xy}$", "o", True, "C1"),
                             ("st_yy_share", r"$\sigma^t_{yy}/\sigma_{yy}$", "s", True, "C2")]],
               [r"eigenstress / $\sigma_{yy}$", "tangential share"], os.path.join(a.report, "fig5_sigma_split.png"),
               "Fig. 5: eigenstresses split into normal-force and tangential-force parts (projections on the "
               "principal axes of sigma); bars: 1 SE")
    figs.append(("fig5_sigma_split.png", "Fig. 5: sigma = sigma^n + sigma^t vs mu, kappa, I"))
    fig_collapse(complete, series, ref, coll, os.path.join(a.report, "fig6_collapse.png"))
    figs.append(("fig6_collapse.png", "Fig. 6: eq. 14 with the total stress (left) and with sigma^n (right)"))
    if any("kd1" in r["st"] for r in complete):
        fig_direct(complete, series, k0, os.path.join(a.report, "fig7_k_direct.png"))
        figs.append(("fig7_k_direct.png", "New: k_direct vs k_sum, their ratio vs mu, kappa, I, advective share"))

    write_report(a, complete, partial, uniq, series, ref_run, ref, claims, coll, figs, xcheck, log, sweeps, t0, lag_runs)
    failures = claims.gated_failures()
    print(f"report.py: {os.path.join(a.report, 'REPORT.md')}: "
          + ", ".join(f"{s} {sum(1 for r in claims.rows if r['status'] == s)}" for s in (PASS, FAIL, INCONCLUSIVE, NA)),
          file=sys.stderr)
    for r in claims.rows:
        print(f"  {r['status']:12s} {r['id']:16s} {r['paper']}: {r['ours']}", file=sys.stderr)
    if a.mode == "quick":
        missing = [r for r in uniq if not r["complete"]]
        if failures:
            print("report.py: gated claims FAILED: " + ", ".join(r["id"] for r in failures), file=sys.stderr)
            return 1
        if missing:
            print(f"report.py: {len(missing)} runs not complete", file=sys.stderr)
            return 1
    return 0


def write_partial_report(a, runs, log):
    with open(os.path.join(a.report, "REPORT.md"), "w") as f:
        f.write("# Validation report (incomplete)\n\nNo complete run yet.\n\n")
        f.write(md_table(["run", "status", "strain reached"], [[r["name"], r["status"], f"{r['strain_reached']:.2f}"] for r in runs]))
        f.write("\n\n" + "\n".join(f"- {l}" for l in log) + "\n")


def write_report(a, complete, partial, allruns, series, ref_run, ref, claims, coll, figs, xcheck, log, sweeps, t0,
                 lag_runs=()):
    mach = read_kv(os.path.join(a.out, "machine.txt"))
    inv = []
    ip = os.path.join(a.out, "invocations.txt")
    if os.path.exists(ip):
        with open(ip) as f:
            inv = [l.split() for l in f if l.strip() and not l.startswith("#")]
    L = []
    title = "Validation report" + (" (--quick)" if a.mode == "quick" else "")
    L.append(f"# {title}: Rognon et al. EPL 2010, Figs. 2-6, and the k_direct / k_sum cross-check\n")
    src = read_kv(os.path.join(a.out, "bin", "source.txt"))
    L.append(f"Generated {time.strftime('%Y-%m-%d %H:%M:%S %Z')} by `validation/report.py` "
             f"(`validation/run.sh{' --quick' if a.mode == 'quick' else ''}`); granheat {ref_run['version']}, binary "
             f"{src.get('binary', '?')} (built {src.get('binary_time', '?')}, sha256 {src.get('sha256', '?')}..., "
             f"working tree {src.get('git_at_copy', mach.get('git', '?'))} when it was taken for these runs).\n")
    n_total = len(allruns) - len(lag_runs)
    L.append(f"Runs: {len(complete)} complete of {n_total}" + (f" (plus {len(lag_runs)} thermal-lag run)" if lag_runs else "")
             + (f" ({len(partial)} not complete: " + ", ".join(f"{r['name']} [{r['status']}, strain {r['strain_reached']:.2f}]" for r in partial) + ")" if partial else "")
             + f". {complete[0]['N']} grains, strain {complete[0]['strain_total']:g}, steady window from strain "
             f"{complete[0]['steady_from']:g}, reference run mu {ref[0]:g}, kappa {ref[1]:g}, I {ref[2]:g}.\n")
    # machine and wall time
    cpu_total = sum(r["wall_total"] for r in allruns if math.isfinite(r["wall_total"]))
    inv_wall = sum(float(x[-1]) for x in inv if x and re.match(r"^[0-9.]+$", x[-1])) if inv else math.nan
    L.append(f"Machine: {mach.get('cores', '?')} cores ({mach.get('cpu', '?')}), {mach.get('memory_gb', '?')} GB, "
             f"shared with other users (load average at start {mach.get('load_at_start', '?')}, at end "
             f"{mach.get('load_at_end', '?')}); {mach.get('jobs', '?')} run(s) at a time, one thread each. "
             f"Wall time of the simulations: {fmt_time(inv_wall)} over {len(inv)} invocation(s) of run.sh "
             f"(last: {mach.get('start', '?')} to {mach.get('end', '?')}); sum of the runs' own wall times "
             f"{fmt_time(cpu_total)}; "
             f"speed {np.nanmedian([r['us_per_grain_step'] for r in allruns]):.2f} µs per grain-step (median).\n")

    # claims table
    L.append("## Claims (PHYSICS.md 7)\n")
    L.append("Tolerances are written in `evaluate_claims()` of `validation/report.py` (three were refined after the "
             "first runs, each said in its row or in docs/validation.md); ± values are one autocorrelation-corrected "
             "standard error of the steady mean (Sokal window). Threshold tests (x within a tolerance): PASS when "
             "x ± 2 SE is inside, FAIL when x ± 2 SE is outside, INCONCLUSIVE when the statistics do not decide. "
             "Trend tests: FAIL when a step between neighbouring points goes the wrong way by more than 2 combined SE, "
             "PASS when the end-to-end change goes the claimed way by more than 2 SE, INCONCLUSIVE otherwise. Rows "
             "marked (gate) make `run.sh --quick` exit non-zero when they FAIL.\n")
    rows = []
    for c in claims.rows:
        rows.append([c["id"], c["status"] + (" (gate)" if c["gate"] else ""), c["paper"], c["ours"], c["tol"], c["note"]])
    L.append(md_table(["#", "result", "paper / PHYSICS.md", "ours", "tolerance", "note"], rows) + "\n")

    # findings
    L.append("## Findings\n")
    L.extend(findings(complete, series, ref_run, ref, claims, coll))

    # Direct vs sum
    kr = [r for r in complete if "ratio1" in r["st"]]
    if kr:
        L.append("## k_direct vs k_sum\n")
        r1 = [val(r, "ratio1") for r in kr]
        r2 = [val(r, "ratio2") for r in kr]
        rc1 = [val(r, "ratio_c1") for r in kr]
        rc2 = [val(r, "ratio_c2") for r in kr]
        L.append(f"Over {len(kr)} runs: k_direct1/k1 = {min(r1):.4f} .. {max(r1):.4f}, k_direct2/k2 = "
                 f"{min(r2):.4f} .. {max(r2):.4f} (total flux); conductive flux only: {min(rc1):.4f} .. {max(rc1):.4f} "
                 f"and {min(rc2):.4f} .. {max(rc2):.4f}. Advective share of the flux along G: "
                 f"{min(val(r, 'adv_mean') for r in kr):.4f} .. {max(val(r, 'adv_mean') for r in kr):.4f} "
                 "(mean over the three gradients). Asymmetry of the run's k_direct, |k_xy - k_yx| / k_direct1: "
                 f"{min(val(r, 'kd_asym') for r in kr):.4f} .. {max(val(r, 'kd_asym') for r in kr):.4f} (the steady "
                 "network field gives a symmetric tensor).\n")
        sr1 = [snap(r, "snap_ratio1")[0] for r in kr]
        sr2 = [snap(r, "snap_ratio2")[0] for r in kr]
        lag1 = [snap(r, "snap_dyn_over_steady1")[0] for r in kr]
        lag2 = [snap(r, "snap_dyn_over_steady2")[0] for r in kr]
        if any(math.isfinite(v) for v in sr1):
            L.append("Exact steady field of the frozen contact network of every steady snapshot (solved in report.py, "
                     "independent of granheat's integrators; the limit of slow shear or fast heat relaxation): "
                     f"k_steady1/k1 = {np.nanmin(sr1):.4f} .. {np.nanmax(sr1):.4f}, k_steady2/k2 = "
                     f"{np.nanmin(sr2):.4f} .. {np.nanmax(sr2):.4f}. The run's own (dynamic) k_direct at the same "
                     f"snapshots over k_steady: {np.nanmin(lag1):.4f} .. {np.nanmax(lag1):.4f} (eigenvalue 1), "
                     f"{np.nanmin(lag2):.4f} .. {np.nanmax(lag2):.4f} (eigenvalue 2): above 1 where the temperature "
                     "field lags the rearranging network (thermal.time_scale = 1).\n")
            rows = []
            for r in sorted(kr, key=lambda r: (r["I"], r["kappa"], r["mu"])):
                rows.append([r["name"], f"{r['mu']:g}", f"{r['kappa']:g}", f"{r['I']:g}",
                             fmt(val(r, "ratio1"), err(r, "ratio1")), fmt(*snap(r, "snap_ratio1")),
                             fmt(*snap(r, "snap_dyn_over_steady1")),
                             fmt(val(r, "ratio2"), err(r, "ratio2")), fmt(*snap(r, "snap_ratio2")),
                             fmt(*snap(r, "snap_dyn_over_steady2")),
                             fmt(val(r, "adv_mean"), err(r, "adv_mean"), 3), r["snap"].get("snap_ratio1", {}).get("n", 0)])
            L.append(md_table(["run", "mu", "kappa", "I", "kd1/k1 (run)", "k_steady1/k1", "kd1/k_steady1",
                               "kd2/k2 (run)", "k_steady2/k2", "kd2/k_steady2", "adv share", "snapshots"], rows) + "\n")
        for lr in lag_runs:
            same = [r for r in kr if close(r["mu"], lr["mu"]) and close(r["kappa"], lr["kappa"]) and close(r["I"], lr["I"])]
            if not same:
                continue
            r0 = same[0]
            L.append(f"Thermal lag check ({lr['name']}, thermal.time_scale = {lr['time_scale']:g}, i.e. heat capacities "
                     f"{1 / lr['time_scale']:g} x smaller, same mechanics as {r0['name']}): k_direct1/k1 = "
                     f"{fmt(val(lr, 'ratio1'), err(lr, 'ratio1'))} (time scale 1: {fmt(val(r0, 'ratio1'), err(r0, 'ratio1'))}; "
                     f"steady network {fmt(*snap(r0, 'snap_ratio1'))}), k_direct2/k2 = {fmt(val(lr, 'ratio2'), err(lr, 'ratio2'))} "
                     f"(time scale 1: {fmt(val(r0, 'ratio2'), err(r0, 'ratio2'))}; steady network "
                     f"{fmt(*snap(r0, 'snap_ratio2'))}); its own snapshots: k_direct/k_steady = "
                     f"{fmt(*snap(lr, 'snap_dyn_over_steady1'))} and {fmt(*snap(lr, 'snap_dyn_over_steady2'))} "
                     f"(time scale 1: {fmt(*snap(r0, 'snap_dyn_over_steady1'))} and {fmt(*snap(r0, 'snap_dyn_over_steady2'))}); "
                     f"advective share {fmt(val(lr, 'adv_mean'), err(lr, 'adv_mean'), 3)}. The mechanics is unchanged "
                     f"(k1 {fmt(val(lr, 'k1'), err(lr, 'k1'))} vs {fmt(val(r0, 'k1'), err(r0, 'k1'))}).\n")
    # figures
    L.append("## Figures\n")
    for fn, cap in figs:
        L.append(f"### {cap}\n\n![{cap}]({fn})\n")
    # per-run table
    L.append("## Runs (steady means ± 1 SE)\n")
    rows = []
    for r in sorted(allruns, key=lambda r: (r["I"], r["kappa"], r["mu"])):
        ok = r["complete"] and r["steady_samples"] >= 3
        g = lambda k, d=4: fmt(val(r, k), err(r, k), d) if ok and k in r["st"] else "-"
        rows.append([r["name"], f"{r['mu']:g}", f"{r['kappa']:g}", f"{r['I']:g}", r["status"], r["steady_samples"],
                     g("syy"), g("Z"), g("nu"), g("k1"), g("k2"), g("sigma_n1"), g("sigma_n2"),
                     g("beta_sigma", 3), g("beta_k", 3), g("ratio1"), g("ratio2"),
                     fmt(*snap(r, "snap_ratio1")), fmt(*snap(r, "snap_ratio2")), g("adv_mean", 3),
                     f"{r['wall_total']:.0f}"])
    L.append(md_table(["run", "mu", "kappa", "I", "status", "rows", "sigma_yy/target", "Z", "nu", "k1", "k2",
                       "sigma^n_1/syy", "sigma^n_2/syy", "beta_sigma", "beta_k", "kd1/k1", "kd2/k2",
                       "steady kd1/k1", "steady kd2/k2", "adv share", "wall s"],
                      rows) + "\n")
    # eq 14
    L.append("## Eq. 14 fits\n")
    rows = []
    for w, lab in (("n", "sigma^n"), ("total", "sigma (total)")):
        c = coll[w]
        if "b" not in c:
            continue
        rows.append([lab, f"{c['C']:.4f} (ln C ± {c['se_lnC']:.3f})", f"{c['b']:.3f} ± {c['se_b']:.3f}",
                     f"{100 * c['scatter']:.2f} %", f"{c['C_23']:.4f}", f"{100 * c['scatter_23']:.2f} %",
                     f"{c['C_0']:.4f}", f"{100 * c['scatter_0']:.2f} %"])
    L.append(md_table(["stress", "C (fit)", "b (fit)", "rms scatter", "C (b = 2/3)", "scatter (b = 2/3)",
                       "C (b = 0, eq. 13)", "scatter (b = 0)"], rows) + "\n")
    f13 = [r["f13"] for r in complete if math.isfinite(r["f13"])]
    if f13:
        L.append(f"Theory (PHYSICS.md 3, equal grains): C = 2 pi^(-2/3) <f^(1/3)> = {2 * math.pi ** (-2 / 3):.4f} x "
                 f"<f^(1/3)>; from the steady snapshots <f^(1/3)> = {min(f13):.3f} .. {max(f13):.3f} over the runs "
                 f"(reference {ref_run['f13']:.3f}), i.e. C_theory = {2 * math.pi ** (-2 / 3) * min(f13):.3f} .. "
                 f"{2 * math.pi ** (-2 / 3) * max(f13):.3f} (polydispersity 0.2 is ignored by this estimate).\n")
    # cross-check with summary.csv
    L.append("## Cross-check with granheat batch summary.csv\n")
    if xcheck:
        dm = max(abs(t - m) / max(abs(m), 1e-300) for _, _, t, m, _, _ in xcheck)
        ds = [abs(st_ - sm) / sm for _, _, _, _, st_, sm in xcheck if math.isfinite(st_) and sm > 0]
        L.append(f"{len(xcheck)} means (k1, Z, nu, k_direct1 of every run) compared: largest relative difference of the "
                 f"means {dm:.2e}; of the standard errors {max(ds) if ds else math.nan:.2e}.\n")
    else:
        L.append("summary.csv missing or without the compared columns (see the log below).\n")
    if log:
        L.append("## Log\n")
        L.extend(f"- {l}" for l in log)
        L.append("")
    L.append(f"\nReport written in {time.time() - t0:.0f} s.\n")
    with open(os.path.join(a.report, "REPORT.md"), "w") as f:
        f.write("\n".join(L))


def fmt_time(s):
    if s is None or not math.isfinite(s):
        return "n/a"
    return f"{s:.0f} s ({s / 60:.1f} min)" if s < 7200 else f"{s / 3600:.2f} h"


def findings(complete, series, ref_run, ref, claims, coll):
    """Plain statements about what the data show (generated, so they stay in
    sync with the numbers); the investigation of failures is in
    docs/validation.md and in the lead's report."""
    out = []
    r = ref_run
    out.append(f"- Reference run ({r['name']}): sigma_yy/target {fmt(val(r, 'syy'), err(r, 'syy'))}, "
               f"mu_eff = |sigma_xy|/sigma_yy {fmt(val(r, 'mu_eff'), err(r, 'mu_eff'), 3)}, Z {fmt(val(r, 'Z'), err(r, 'Z'))} "
               f"(non-rattlers {fmt(val(r, 'Z_nonrattler'), err(r, 'Z_nonrattler'))}, rattler fraction "
               f"{fmt(val(r, 'rattler_fraction'), err(r, 'rattler_fraction'), 3)}), nu {fmt(val(r, 'nu'), err(r, 'nu'))}, "
               f"k1 {fmt(val(r, 'k1'), err(r, 'k1'))}, k2 {fmt(val(r, 'k2'), err(r, 'k2'))}, k_zz {fmt(val(r, 'k_zz'), err(r, 'k_zz'))}, "
               f"kinetic sigma_yy/target {fmt(val(r, 'skin_yy'), err(r, 'skin_yy'), 3)}.")
    # beta: the deviation from 45 deg is the normal-stress difference of the x-y block
    if complete:
        wb = max(complete, key=lambda q: abs(val(q, "beta_sigma") - 45))
        out.append(f"- beta: tan(2 (beta - 45 deg)) = (sigma_yy - sigma_xx) / (2 |sigma_xy|) exactly, so beta != 45 "
                   f"is a normal-stress difference in the shear plane. Reference run: beta_sigma "
                   f"{fmt(val(r, 'beta_sigma'), err(r, 'beta_sigma'), 3)}, (sigma_xx - sigma_yy)/target "
                   f"{fmt(val(r, 'N1'), err(r, 'N1'), 2)}; largest deviation {wb['name']}: beta_sigma "
                   f"{fmt(val(wb, 'beta_sigma'), err(wb, 'beta_sigma'), 3)}, (sigma_xx - sigma_yy)/target "
                   f"{fmt(val(wb, 'N1'), err(wb, 'N1'), 2)}, |sigma_xy|/target {fmt(val(wb, 'sxy'), err(wb, 'sxy'), 3)}. "
                   f"With the kinetic stress added: reference {fmt(val(r, 'beta_sigma_total'), err(r, 'beta_sigma_total'), 3)}, "
                   f"{wb['name']} {fmt(val(wb, 'beta_sigma_total'), err(wb, 'beta_sigma_total'), 3)}. beta_k follows "
                   f"beta_sigma_n (reference beta_sigma_n {fmt(val(r, 'beta_sigma_n'), err(r, 'beta_sigma_n'), 3)}, "
                   f"beta_k {fmt(val(r, 'beta_k'), err(r, 'beta_k'), 3)}).")
    # I dependence: what eq. 14 predicts from nu Z and sigma^n
    rs = series[("I",)]
    if len(rs) >= 2:
        lo, hi = rs[0], rs[-1]
        parts = []
        for i in (1, 2):
            meas = val(hi, f"k{i}") / val(lo, f"k{i}")
            pred = (val(hi, "muZ") / val(lo, "muZ")) ** (2 / 3) * (val(hi, f"sigma_n{i}") / val(lo, f"sigma_n{i}")) ** (2 / 3)
            parts.append(f"k{i}(I={hi['I']:g})/k{i}(I={lo['I']:g}) = {meas:.3f}, eq. 14 with b = 2/3 predicts {pred:.3f}")
        out.append(f"- I dependence: nu Z goes from {val(lo, 'muZ'):.3f} to {val(hi, 'muZ'):.3f} (Z {val(lo, 'Z'):.3f} to "
                   f"{val(hi, 'Z'):.3f}, nu {val(lo, 'nu'):.4f} to {val(hi, 'nu'):.4f}) and sigma^n_2/sigma_yy from "
                   f"{val(lo, 'sigma_n2'):.3f} to {val(hi, 'sigma_n2'):.3f} between I = {lo['I']:g} and {hi['I']:g}; "
                   + "; ".join(parts) + ".")
    # Z at low friction, all kappa
    zs = [(k[1], series[k][0]) for k in sorted(x for x in series if x[0] == "mu") if series[k]]
    if zs:
        out.append("- Z at the lowest friction: " + ", ".join(
            f"kappa {kap:g} (mu {q['mu']:g}): Z {val(q, 'Z'):.3f}, non-rattlers {val(q, 'Z_nonrattler'):.3f}, "
            f"rattlers {100 * val(q, 'rattler_fraction'):.1f} %" for kap, q in zs)
            + (f"; Z {'rises' if val(zs[-1][1], 'Z') > val(zs[0][1], 'Z') else 'falls'} with kappa" if len(zs) > 1 else "")
            + (f" and {'falls' if val(series[('I',)][-1], 'Z') < val(series[('I',)][0], 'Z') else 'rises'} with I "
               f"(mu {ref[0]:g}: Z {val(series[('I',)][0], 'Z'):.3f} at I {series[('I',)][0]['I']:g}, "
               f"{val(series[('I',)][-1], 'Z'):.3f} at I {series[('I',)][-1]['I']:g})" if len(series[("I",)]) > 1 else "")
            + ".")
    fails = [c for c in claims.rows if c["status"] == FAIL]
    if fails:
        out.append("- FAILED: " + "; ".join(f"{c['id']} ({c['paper']})" for c in fails) + ".")
    inc = [c for c in claims.rows if c["status"] == INCONCLUSIVE]
    if inc:
        out.append("- INCONCLUSIVE (not resolved by the statistics): " + "; ".join(c["id"] for c in inc) + ".")
    out.append("")
    return out


if __name__ == "__main__":
    sys.exit(main())
