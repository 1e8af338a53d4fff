"""Reading the sweeps: one dict per run output (OUT.h5) with its parameters,
derived time series, steady statistics, drift, transient length and the
snapshot analysis (steady network, recount, velocity profile); accessors used
by claims, figures and writer."""
import glob
import math
import os
import re
import time
import tomllib

import numpy as np

from . import granheat_package  # noqa: F401 (puts python/ on the path)
import granheat  # noqa: E402 (reads outputs a running sweep is writing: no HDF5 file lock)

from .network import steady_network_k  # noqa: E402
from .recount import recount_check  # noqa: E402
from .stats import max_generalised_ratio, moving_average, project, shear_plane, snapshot_mean, steady_stats  # noqa: E402


# --------------------------------------------------------------------------
# accessors

def close(a, b, rel=1e-6):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def val(r, k):
    return r["st"][k]["mean"]


def err(r, k):
    return r["st"][k]["se"]


def arr(rs, k):
    return np.array([val(r, k) for r in rs]), np.array([err(r, k) for r in rs])


def snap(r, k):
    d = r.get("snap", {}).get(k)
    return (d["mean"], d["se"]) if d and d["n"] > 0 else (math.nan, math.nan)


def group_series(runs, ref):
    """The paper's series around the reference (mu0, kappa0, I0): a mu series
    at I0 for every kappa, the kappa series and the I series."""
    mu0, kappa0, I0 = ref
    out = {}
    kappas = sorted({r["kappa"] for r in runs if close(r["I"], I0)})
    for kap in kappas:
        out[("mu", float(f"{kap:.6g}"))] = sorted([r for r in runs if close(r["I"], I0) and close(r["kappa"], kap)],
                                                  key=lambda r: r["mu"])
    out[("kappa",)] = sorted([r for r in runs if close(r["I"], I0) and close(r["mu"], mu0)], key=lambda r: r["kappa"])
    out[("I",)] = sorted([r for r in runs if close(r["kappa"], kappa0) and close(r["mu"], mu0)], key=lambda r: r["I"])
    return out


# --------------------------------------------------------------------------
# snapshots

def velocity_profile(s, shear_rate):
    """Mean v_x / (gamma_dot Ly) in 10 layers across y."""
    y = np.asarray(s["positions"][()], dtype=float)[:, 1]
    vx = np.asarray(s["velocities"][()], dtype=float)[:, 0]
    Ly = float(s.attrs["Ly"])
    b = np.clip((y / Ly * 10).astype(int), 0, 9)
    return [vx[b == q].mean() / (shear_rate * Ly) if np.any(b == q) else math.nan for q in range(10)]


def profile_fit(profiles):
    """Line through the snapshot-averaged layer profile: slope and rms
    deviation (units of gamma_dot Ly)."""
    prof = np.nanmean(np.array(profiles), axis=0)
    yc = (np.arange(10) + 0.5) / 10
    slope, icpt = np.polyfit(yc, prof, 1)
    return dict(v=prof.tolist(), slope=float(slope),
                rms=float(np.sqrt(np.mean((prof - (icpt + slope * yc)) ** 2))), n=len(profiles))


def steady_network_ratios(s, ks):
    """The steady field of snapshot s's frozen network against the snapshot's
    k_sum and k_direct, or None without contacts."""
    pairs = np.asarray(s["contacts/pairs"][()], dtype=np.int64)
    if pairs.size == 0:
        return None
    branch = np.asarray(s["contacts/branch"][()], dtype=float)
    a = np.asarray(s["contacts/contact_radius"][()], dtype=float)
    V = float(s.attrs["Lx"] * s.attrs["Ly"] * s.attrs["Lz"])
    n = int(s["diameters"].shape[0])
    kst, info = steady_network_k(n, pairs, branch, 2.0 * a * ks, V)
    ksum = np.asarray(s["k_sum"][()], dtype=float)
    s1, s2, _, _, _ = shear_plane(kst)
    k1, k2, _, _, _ = shear_plane(ksum)
    out = dict(snap_ratio1=s1 / k1, snap_ratio2=s2 / k2,
               snap_dirichlet=max_generalised_ratio(kst[None], ksum[None])[0],
               snap_strain=float(s.attrs["strain"]), network_residual=info["residual"])
    if "k_direct" in s:
        d1, d2, _, _, _ = shear_plane(np.asarray(s["k_direct"][()], dtype=float))
        out["snap_dyn_over_steady1"] = d1 / s1
        out["snap_dyn_over_steady2"] = d2 / s2
    return out


SNAP_KEYS = ("snap_ratio1", "snap_ratio2", "snap_dirichlet", "snap_dyn_over_steady1", "snap_dyn_over_steady2",
             "snap_strain", "network_residual")


def analyse_snapshots(run, steady_from, ks, recount, shear_rate=math.nan):
    """Steady-network k on every steady snapshot (mean and SE over them), the
    velocity profile; with recount, an independent recount of the contacts,
    sigma and k_sum on the last steady snapshot."""
    out = {k: [] for k in SNAP_KEYS}
    last = None
    profiles = []  # mean v_x in 10 layers across y, over the steady snapshots (localisation check)
    for s in run.snapshots:
        if float(s.attrs.get("strain", -1)) < steady_from - 1e-9 or "contacts" not in s:
            continue
        last = s
        if "velocities" in s and math.isfinite(shear_rate):
            profiles.append(velocity_profile(s, shear_rate))
        one = steady_network_ratios(s, ks)
        for k, v in (one or {}).items():
            out[k].append(v)
    res = {}
    if profiles:
        res["profile"] = profile_fit(profiles)
    for k, v in out.items():
        res[k] = snapshot_mean(v)
    if recount and last is not None:
        res["recount"] = recount_check(last, ks)
    return res


def mean_f13(run, steady_from):
    """<f^(1/3)> of the normal forces f = Fn / <Fn>, averaged over the steady
    snapshots."""
    f13 = []
    for s in run.snapshots:
        if float(s.attrs.get("strain", -1)) >= steady_from and "contacts" in s:
            fn = np.asarray(s["contacts/normal_force"][()], dtype=float)
            fn = fn.reshape(-1) if fn.ndim == 1 else np.linalg.norm(fn, axis=-1) if fn.shape[-1] == 3 else fn.reshape(-1)
            fn = fn[fn > 0]
            if fn.size:
                f13.append(np.mean((fn / fn.mean()) ** (1 / 3)))
    return float(np.mean(f13)) if f13 else math.nan


# --------------------------------------------------------------------------
# one run

def run_parameters(run, name, path):
    status = str(run.attrs.get("status", ""))
    cfg, attrs = run.config, run.attrs
    return dict(name=name, path=path, status=status, target=float(attrs["normal_stress"]),
                mu=float(cfg["material"]["friction"]), kappa=float(attrs["kappa"]),
                I=float(attrs["inertial_number"]), N=int(cfg["grains"]["count"]),
                strain_total=float(cfg["loading"]["strain"]),
                ks=float(cfg["material"]["conductivity"]),
                time_scale=float(cfg.get("thermal", {}).get("time_scale", 1.0)),
                version=str(attrs.get("granheat_version", "?")),
                wall=float(attrs.get("wall_seconds", math.nan)),
                us_per_grain_step=float(attrs.get("microseconds_per_grain_step", math.nan)))


def log_wall_seconds(path):
    """Wall seconds of every finished segment in the run's .log."""
    logp = os.path.splitext(path)[0] + ".log"
    segs = []
    if os.path.exists(logp):
        with open(logp, errors="replace") as lf:
            for line in lf:
                m = re.match(r"done: .* wall ([0-9.]+) s", line)
                if m:
                    segs.append(float(m.group(1)))
    return segs


def stress_series(ts, tgt):
    """Stress series normalised by the target sigma_yy: components, shares of
    the tangential part, eigenstresses and their normal / tangential split,
    angles, normal-stress differences."""
    S = {}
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
    return S


def structure_series(ts):
    """Angles of k, contact structure, k_sum components, nu Z."""
    S = {"beta_k": ts["beta_k"]}
    for k in ["Z", "Z_nonrattler", "nu", "k1", "k2", "rattler_fraction", "kinetic_energy"]:
        S[k] = ts[k]
    S["k_zz"] = ts["k_sum"][:, 2, 2]
    S["k_yy"] = ts["k_sum"][:, 1, 1]
    S["k_xy"] = -ts["k_sum"][:, 0, 1]
    S["muZ"] = ts["nu"] * ts["Z"]
    return S


def direct_series(ts, S):
    """k_direct (total and conductive flux) against k_sum, the Dirichlet
    ratios and the advective share; needs S's k1, k2."""
    D = {}
    kd, kdc, ksum = ts["k_direct"], ts["k_direct_cond"], ts["k_sum"]
    D["kd1"], D["kd2"] = ts["k_direct1"], ts["k_direct2"]
    D["beta_kd"] = ts["beta_k_direct"]
    kc1, kc2, _, _, _ = shear_plane(kdc)
    D["kdc1"], D["kdc2"] = kc1, kc2
    D["ratio1"], D["ratio2"] = D["kd1"] / S["k1"], D["kd2"] / S["k2"]
    D["ratio_c1"], D["ratio_c2"] = kc1 / S["k1"], kc2 / S["k2"]
    D["ratio_zz"] = kd[:, 2, 2] / ksum[:, 2, 2]
    D["ratio_c_zz"] = kdc[:, 2, 2] / ksum[:, 2, 2]
    D["dirichlet_total"] = max_generalised_ratio(kd, ksum)
    D["dirichlet_cond"] = max_generalised_ratio(kdc, ksum)
    D["kd_asym"] = np.abs(kd[:, 0, 1] - kd[:, 1, 0]) / D["kd1"]
    qc, qa = ts["q_cond"], ts["q_adv"]
    for fi, ax in enumerate("xyz"):
        D[f"adv_{ax}"] = qa[:, fi, fi] / (qc[:, fi, fi] + qa[:, fi, fi])
    D["adv_mean"] = (D["adv_x"] + D["adv_y"] + D["adv_z"]) / 3
    return D


def derived_series(ts, target):
    S = stress_series(ts, target)
    S.update(structure_series(ts))
    S["mu_eff"] = S["sxy"] / S["syy"]
    if "k_direct" in ts:
        S.update(direct_series(ts, S))
    return S


def drift(S, strain, sel, steady_from, strain_total):
    """First vs second half of the steady window: (z-score, relative change)
    of Z, nu, k1, k2, sigma_yy."""
    half = steady_from + 0.5 * (strain_total - steady_from)
    out = {}
    for k in ["Z", "nu", "k1", "k2", "syy"]:
        a = steady_stats(S[k][sel & (strain < half)])
        b = steady_stats(S[k][strain >= half])
        z = (b["mean"] - a["mean"]) / math.hypot(a["se"], b["se"]) if a["n"] > 1 and b["n"] > 1 else math.nan
        rel = (b["mean"] - a["mean"]) / (0.5 * (a["mean"] + b["mean"])) if a["n"] and b["n"] else math.nan
        out[k] = (z, rel)
    return out


def strain_to_steady(S, strain, sel, steady_from):
    """Strain at which the 0.5-strain moving averages of Z, nu, k1 last leave
    the steady band (steady mean +- 3 x the std of the same moving average in
    the steady window)."""
    if strain.size <= 2:
        return math.nan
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
    return last_out


def read_run(path, steady_from, log, recount=True):
    """One run output, or None (unreadable, no time series; said in log)."""
    name = os.path.splitext(os.path.basename(path))[0]
    try:
        output = granheat.open(path)
    except granheat.GranheatFileError as e:
        log.append(f"{name}: unreadable ({e})")
        return None
    with output:
        run = run_parameters(output, name, path)
        if "strain" not in output.timeseries:
            log.append(f"{name}: no timeseries")
            return None
        ts = dict(output.timeseries)
        run["f13"] = mean_f13(output, steady_from)
        try:
            run["snap"] = analyse_snapshots(output, steady_from, run["ks"], recount and run["status"] == "complete",
                                            float(output.attrs["shear_rate"]))
        except (KeyError, ValueError, OSError) as e:
            log.append(f"{name}: snapshot analysis failed: {e}")
            run["snap"] = {}
    strain = ts["strain"]
    n_rows = strain.size
    ts = {k: v for k, v in ts.items() if v.shape[0] >= n_rows}
    run["strain_reached"] = float(strain[-1]) if n_rows else 0.0
    run["rows"] = n_rows
    segs = log_wall_seconds(path)
    run["wall_total"] = sum(segs) if segs else run["wall"]
    S = derived_series(ts, run["target"])
    sel = strain >= steady_from - 1e-9
    run.update(series=S, strain=strain, steady_from=steady_from, steady_samples=int(sel.sum()),
               st={k: steady_stats(v[sel]) for k, v in S.items()}, complete=run["status"] == "complete",
               drift=drift(S, strain, sel, steady_from, run["strain_total"]),
               strain_to_steady=strain_to_steady(S, strain, sel, steady_from))
    return run


# --------------------------------------------------------------------------
# sweeps

def parse_sweep(path):
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    d = os.path.dirname(os.path.abspath(path))
    out = os.path.normpath(os.path.join(d, doc["output_dir"]))
    return dict(path=path, output_dir=out, steady_from=doc.get("steady_from_strain"), doc=doc)


def read_summary_rows(output_dir, log):
    """The batch summary's rows by run name (granheat.read_summary: floats
    of summary.h5), or {} without a summary."""
    try:
        summary = granheat.read_summary(output_dir)
    except granheat.GranheatFileError as e:
        if os.path.exists(os.path.join(output_dir, "summary.h5")) or os.path.exists(
                os.path.join(output_dir, "summary.csv")):
            log.append(f"batch summary unreadable: {e}")
        return {}
    return {name: summary.row(name) for name in summary.runs}


def run_outputs(output_dir):
    return sorted(f for f in glob.glob(os.path.join(output_dir, "*.h5"))
                  if not f.endswith(".ckpt.h5") and os.path.basename(f) != "summary.h5")


def read_with_retry(fp, steady_from, log):
    """read_run, three attempts (outputs being written / a library being
    rebuilt); without a steady_from_strain, the second half of the run."""
    r = None
    for attempt in range(3):
        try:
            r = read_run(fp, steady_from if steady_from is not None else 0.0, log)
            break
        except (OSError, KeyError) as e:
            log.append(f"{os.path.basename(fp)}: read attempt {attempt + 1} failed: {e}")
            time.sleep(2)
    if r is not None and steady_from is None:
        r = read_run(fp, 0.5 * r["strain_total"], log)
    return r


def cross_check(r, s, xcheck):
    """Our steady means of k1, Z, nu, k_direct1 beside granheat batch's
    summary row s (granheat.read_summary): appends (run, quantity, theirs, ours, se theirs, se
    ours) to xcheck."""
    for k, mine in (("k1", "k1"), ("Z", "Z"), ("nu", "nu"), ("k_direct1", "kd1")):
        col = f"{k}_mean"
        if col in s and math.isfinite(s[col]) and mine in r["st"]:
            theirs = s[col]
            se_t = s.get(f"{k}_stderr", math.nan)
            xcheck.append((r["name"], k, theirs, r["st"][mine]["mean"], se_t, r["st"][mine]["se"]))


def load_runs(sweep_paths, log):
    """Every readable run of the sweeps (complete or not), the parsed sweeps
    and the summary.csv cross-check rows."""
    runs, sweeps, xcheck = [], [], []
    for sp in sweep_paths:
        sw = parse_sweep(sp)
        sweeps.append(sw)
        summary = read_summary_rows(sw["output_dir"], log)
        for fp in run_outputs(sw["output_dir"]):
            r = read_with_retry(fp, sw["steady_from"], log)
            if r is None:
                continue
            r["sweep"] = os.path.basename(sp)
            s = summary.get(r["name"])
            if s:
                cross_check(r, s, xcheck)
                r["summary_status"] = s.get("status", "")
            else:
                r["summary_status"] = "(not in summary.csv)"
            runs.append(r)
    return runs, sweeps, xcheck


def unique_runs(runs, log):
    """Runs with the same mu, kappa, I and time scale in two sweeps: the first."""
    seen, uniq = {}, []
    for r in runs:
        key = (round(r["mu"], 6), float(f"{r['kappa']:.6g}"), float(f"{r['I']:.6g}"), r["time_scale"])
        if key in seen:
            log.append(f"{r['name']} ({r['sweep']}) duplicates {seen[key]['name']}: not used")
            continue
        seen[key] = r
        uniq.append(r)
    return uniq
