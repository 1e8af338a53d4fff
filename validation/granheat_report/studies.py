"""The controlled studies of validation/studies/ (issue 28): one summary.csv
per study (steady means and standard errors of the quantities it is about,
per run, with the swept parameters) and one figure.

    cd validation && /usr/bin/python3 -m granheat_report.studies [STUDY ...]

reads validation/studies/STUDY.toml and its output folder and writes
validation/report/studies/STUDY.csv and STUDY.png. The CSVs are small and
committed: the figures can be redrawn from them (--from-csv) without the
outputs."""
import argparse
import csv
import glob
import math
import os
import sys
import tomllib

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .figures import save  # noqa: E402
from .runs import parse_sweep, read_run, run_outputs  # noqa: E402
from .stats import snapshot_mean  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
STUDIES = os.path.join(HERE, "..", "studies")
REPORT = os.path.join(HERE, "..", "report", "studies")

# Steady-window quantities of every study (keys of runs.derived_series).
QUANTITIES = ["Z", "Z_nonrattler", "nu", "rattler_fraction", "mu_eff", "syy", "st_xy_share", "st_yy_share",
              "N1", "N2", "sigma_n1", "sigma_n2", "beta_sigma", "beta_sigma_n", "beta_k", "k1", "k2", "muZ", "kd1", "kd2", "ratio1",
              "ratio2", "kdc1", "kdc2", "ratio_c1", "ratio_c2", "adv_mean"]


def dotted(cfg, key):
    node = cfg
    for part in key.split("."):
        node = node[part]
    return node


def run_config(path):
    import h5py

    with h5py.File(path, "r") as f:
        text = f.attrs["config"]
    return tomllib.loads(text.decode() if isinstance(text, bytes) else text)


def thermal_peclet(path, cfg, steady_from):
    """Pe_th = gamma_dot <C_i> / <sum_j H_ij>: the grains' thermal relaxation
    time (capacity over total contact conductance, H = 2 a ks) in units of the
    shear time 1 / gamma_dot, averaged over the steady snapshots."""
    import h5py

    mat = cfg["material"]
    c_p = float(mat.get("heat_capacity", 1.0)) * float(cfg["thermal"].get("time_scale", 1.0))
    ks, rho = float(mat.get("conductivity", 1.0)), float(mat["density"])
    values = []
    with h5py.File(path, "r") as f:
        rate = float(f.attrs["shear_rate"])
        for s in f["snapshots"].values():
            if float(s.attrs.get("strain", -1)) < steady_from - 1e-9 or "contacts" not in s:
                continue
            d = np.asarray(s["diameters"][()], dtype=float)
            capacity = rho * math.pi / 6 * d**3 * c_p
            a = np.asarray(s["contacts/contact_radius"][()], dtype=float)
            conductance_per_grain = 2.0 * np.sum(2.0 * a * ks) / d.size  # each contact serves two grains
            values.append(rate * capacity.mean() / conductance_per_grain)
    return float(np.mean(values)) if values else math.nan


def network_disorder(path, cfg, steady_from):
    """Disorder of the conducting network over the steady snapshots (mean and
    SE over them): the coefficient of variation of the contact conductances
    H = 2 a ks (std / mean over the contacts) and the floating fraction (grains
    outside the largest connected component of the contact graph: rattlers
    and the clusters that conduct no heat to the network)."""
    import h5py
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    ks = float(cfg["material"].get("conductivity", 1.0))
    cv, floating = [], []
    with h5py.File(path, "r") as f:
        for s in f["snapshots"].values():
            if float(s.attrs.get("strain", -1)) < steady_from - 1e-9 or "contacts" not in s:
                continue
            h = 2.0 * np.asarray(s["contacts/contact_radius"][()], dtype=float) * ks
            pairs = np.asarray(s["contacts/pairs"][()], dtype=np.int64).reshape(-1, 2)
            n = int(s["diameters"].shape[0])
            if h.size < 2:
                continue
            cv.append(float(h.std() / h.mean()))
            g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
            _, labels = connected_components(g, directed=False)
            floating.append(1.0 - np.bincount(labels).max() / n)
    out = {}
    for key, v in (("h_cv", cv), ("floating_fraction", floating)):
        m = snapshot_mean(v)
        out[key + "_mean"], out[key + "_se"] = m["mean"], m["se"]
    return out


def summarise(study):
    """Rows of the study's summary (one per readable run)."""
    sweep = parse_sweep(os.path.join(STUDIES, study + ".toml"))
    keys = sorted(sweep["doc"].get("sweep", {}))
    steady_from = sweep["steady_from"]
    rows, log = [], []
    for path in run_outputs(sweep["output_dir"]):
        r = read_run(path, steady_from if steady_from is not None else 0.0, log, recount=False)
        if r is None:
            continue
        cfg = run_config(path)
        row = {"run": r["name"], "status": r["status"], "strain_reached": r["strain_reached"],
               "steady_samples": r["steady_samples"], "N": r["N"], "I": r["I"], "kappa": r["kappa"], "mu": r["mu"]}
        for k in keys:
            row[k] = dotted(cfg, k)
        for q in QUANTITIES:
            st = r["st"].get(q)
            row[q + "_mean"] = st["mean"] if st else math.nan
            row[q + "_se"] = st["se"] if st else math.nan
        for k, v in r.get("snap", {}).items():
            if k.startswith("snap_") and isinstance(v, dict):
                row[k + "_mean"], row[k + "_se"] = v["mean"], v["se"]
        if cfg.get("thermal", {}).get("enabled", False):
            row["pe_th"] = thermal_peclet(path, cfg, steady_from)
        if study == "kdirect_ksum":
            row.update(network_disorder(path, cfg, steady_from))
        if study == "localisation" and r["status"] == "complete":
            localisation_extra(path, steady_from, row)
        prof = r.get("snap", {}).get("profile")
        if prof:
            for k, v in prof.items():
                if isinstance(v, (int, float)):
                    row["profile_" + k] = v
        rows.append(row)
    for line in log:
        print(f"{study}: {line}", file=sys.stderr)
    return keys, rows


def write_csv(path, rows):
    cols = []
    for r in rows:
        cols += [c for c in r if c not in cols]
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({c: (f"{v:.10g}" if isinstance(v, float) else v) for c, v in r.items()})


def read_csv(path):
    def value(s):
        if s in ("True", "true"):
            return True
        if s in ("False", "false"):
            return False
        try:
            return float(s)
        except ValueError:
            return s

    with open(path, newline="") as f:
        return [{k: value(v) for k, v in r.items()} for r in csv.DictReader(f)]


def complete(rows):
    return [r for r in rows if r["status"] == "complete"]


def series(rows, x, q):
    rows = sorted(rows, key=lambda r: r[x])
    return (np.array([r[x] for r in rows], dtype=float), np.array([r[q + "_mean"] for r in rows], dtype=float),
            np.array([r[q + "_se"] for r in rows], dtype=float))


def panel(ax, rows, x, q, label, marker="o", scale=1.0):
    xs, m, e = series(rows, x, q)
    if xs.size:
        ax.errorbar(xs, m * scale, yerr=2 * e * scale, marker=marker, ms=4, capsize=2, label=label)


def letter(axs):
    for k, ax in enumerate(np.ravel(axs)):
        ax.text(0.02, 0.97, f"({chr(97 + k)})", transform=ax.transAxes, va="top", fontweight="bold")


# --------------------------------------------------------------------------
# the figures, one per study

def onoff(v):
    return "on" if v is True or v == 1.0 else "off"


def fig_sigma_t_shares(rows, path):
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    combos = sorted({(r["material.rolling"], r["material.twisting"]) for r in rows}, reverse=True)
    for (roll, twist), marker in zip(combos, "osD^"):
        sel = [r for r in rows if r["material.rolling"] == roll and r["material.twisting"] == twist]
        label = f"rolling {onoff(roll)}, twisting {onoff(twist)}"
        panel(axs[0], sel, "material.friction", "st_xy_share", label, marker, 100)
        panel(axs[1], sel, "material.friction", "st_yy_share", label, marker, 100)
        panel(axs[2], sel, "material.friction", "mu_eff", label, marker)
    axs[0].axhline(20, color="grey", ls=":", lw=1)
    axs[1].axhline(3, color="grey", ls=":", lw=1)
    axs[0].set_ylabel(r"$\sigma^t_{xy}/\sigma_{xy}$ (%)")
    axs[1].set_ylabel(r"$\sigma^t_{yy}/\sigma_{yy}$ (%)")
    axs[2].set_ylabel(r"$\mu_{eff} = \sigma_{xy}/\sigma_{yy}$")
    for ax in axs:
        ax.set_xlabel(r"friction $\mu$")
    axs[0].legend(fontsize=8, loc="lower right")
    letter(axs)
    save(fig, path)


def fig_rolling_limit(rows, path):
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    for mu, marker in zip(sorted({r["material.friction"] for r in rows}), "os"):
        sel = [r for r in rows if r["material.friction"] == mu]
        panel(axs[0], sel, "material.rolling_limit", "st_xy_share", rf"$\mu$ = {mu:g}", marker, 100)
        panel(axs[1], sel, "material.rolling_limit", "st_yy_share", rf"$\mu$ = {mu:g}", marker, 100)
        panel(axs[2], sel, "material.rolling_limit", "mu_eff", rf"$\mu$ = {mu:g}", marker)
    axs[0].set_ylabel(r"$\sigma^t_{xy}/\sigma_{xy}$ (%)")
    axs[1].set_ylabel(r"$\sigma^t_{yy}/\sigma_{yy}$ (%)")
    axs[2].set_ylabel(r"$\mu_{eff}$")
    for ax in axs:
        ax.set_xscale("log")
        ax.set_xlabel(r"rolling limit ($|\Gamma_r| \leq$ limit $a F_n$)")
    axs[0].legend(fontsize=8)
    letter(axs)
    save(fig, path)


def fig_isostatic(rows, path):
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    mus = sorted({r["material.friction"] for r in rows})
    for ax, mu in zip(axs[:2], mus):
        for kap, marker in zip(sorted({r["loading.kappa"] for r in rows}), "osD^v"):
            sel = [r for r in rows if r["material.friction"] == mu and r["loading.kappa"] == kap]
            panel(ax, sel, "loading.inertial_number", "Z", rf"Z, $\kappa$ = {kap:g}", marker)
            panel(ax, sel, "loading.inertial_number", "Z_nonrattler", None, marker)
        ax.axhline(6, color="grey", ls=":", lw=1)
        ax.set_title(rf"$\mu$ = {mu:g} (open: non-rattlers)", fontsize=10)
        ax.set_xscale("log")
        ax.set_xlabel("I")
        ax.set_ylabel("Z")
    axs[0].legend(fontsize=8)
    for mu, marker in zip(mus, "os"):
        sel = [r for r in rows if r["material.friction"] == mu]
        panel(axs[2], sel, "loading.inertial_number", "nu", rf"$\mu$ = {mu:g}", marker)
    axs[2].set_xscale("log")
    axs[2].set_xlabel("I")
    axs[2].set_ylabel(r"$\nu$")
    axs[2].legend(fontsize=8)
    letter(axs)
    save(fig, path)


def fig_beta_normal_stress(rows, path):
    fig, axs = plt.subplots(1, 4, figsize=(17, 4))
    combos = sorted({(r["material.rolling"], r["material.twisting"]) for r in rows}, reverse=True)
    for (roll, twist), marker in zip(combos, "osD^"):
        sel = [r for r in rows if r["material.rolling"] == roll and r["material.twisting"] == twist]
        label = f"rolling {onoff(roll)}, twisting {onoff(twist)}"
        panel(axs[0], sel, "loading.inertial_number", "beta_sigma", label, marker)
        panel(axs[1], sel, "loading.inertial_number", "N1", label, marker)
        panel(axs[2], sel, "loading.inertial_number", "N2", label, marker)
        for r in sel:  # eq. 14's prefactor: k_i / (ks (nu Z)^(2/3) kappa^(1/3) (sigma^n_i / sigma_yy)^(2/3))
            for e in ("1", "2"):
                scale = (r["muZ_mean"] * r["sigma_n" + e + "_mean"]) ** (2 / 3) * r["kappa"] ** (1 / 3)
                r["kn" + e + "_mean"], r["kn" + e + "_se"] = r["k" + e + "_mean"] / scale, r["k" + e + "_se"] / scale
        panel(axs[3], sel, "loading.inertial_number", "kn1", label + " (1)", marker)
        panel(axs[3], sel, "loading.inertial_number", "kn2", None, marker)
    axs[0].axhline(45, color="grey", ls=":", lw=1)
    axs[0].set_ylabel(r"$\beta_\sigma$ (deg)")
    axs[1].set_ylabel(r"$(\sigma_{xx} - \sigma_{yy}) / \sigma_{yy}$")
    axs[2].set_ylabel(r"$(\sigma_{yy} - \sigma_{zz}) / \sigma_{yy}$")
    axs[3].set_ylabel(r"$k_i / (k_s (\nu Z)^{2/3} \kappa^{1/3} (\sigma^n_i/\sigma_{yy})^{2/3})$")
    for ax in axs:
        ax.set_xscale("log")
        ax.set_xlabel("I")
    axs[1].legend(fontsize=7)
    letter(axs)
    save(fig, path)


BAND_RMS = 0.05  # a snapshot is "banded" when its layer profile deviates by more (units of gamma_dot Ly)


def layer_profiles(path):
    """Per snapshot: strain and mean v_x / (gamma_dot Ly) in 10 layers across y."""
    import h5py

    from .runs import velocity_profile

    strains, profiles = [], []
    with h5py.File(path, "r") as f:
        rate = float(f.attrs["shear_rate"])
        for name in sorted(f["snapshots"]):
            s = f["snapshots"][name]
            if "velocities" in s:
                strains.append(float(s.attrs["strain"]))
                profiles.append(velocity_profile(s, rate))
    return np.array(strains), np.array(profiles)


def band_rms(profiles):
    yc = (np.arange(10) + 0.5) / 10
    out = []
    for p in profiles:
        slope, icpt = np.polyfit(yc, p, 1)
        out.append(float(np.sqrt(np.mean((p - (icpt + slope * yc)) ** 2))))
    return np.array(out)


def localisation_extra(path, steady_from, row):
    """Band statistics and the steady means without the banded windows."""
    from .runs import derived_series
    from .stats import steady_stats
    import h5py

    strains, profiles = layer_profiles(path)
    rms = band_rms(profiles)
    steady = strains >= steady_from
    banded = steady & (rms > BAND_RMS)
    row["band_fraction"] = float(banded.sum() / max(1, steady.sum()))
    # band lifetime: mean length (in strain) of runs of consecutive banded snapshots
    lengths, n = [], 0
    for b in banded[steady]:
        if b:
            n += 1
        elif n:
            lengths.append(n)
            n = 0
    if n:
        lengths.append(n)
    dstrain = float(np.median(np.diff(strains))) if strains.size > 1 else math.nan
    row["band_lifetime"] = float(np.mean(lengths) * dstrain) if lengths else 0.0
    with h5py.File(path, "r") as f:
        ts = {k: f["timeseries"][k][()] for k in f["timeseries"].keys()}
        S = derived_series(ts, float(f.attrs["normal_stress"]))
    g = ts["strain"]
    keep = g >= steady_from
    for st in strains[banded]:
        keep &= np.abs(g - st) > 0.5 * dstrain
    for q in ("Z", "nu", "mu_eff", "beta_sigma", "k1", "k2"):
        r = steady_stats(S[q][keep])
        row[q + "_unbanded_mean"], row[q + "_unbanded_se"] = r["mean"], r["se"]
    return strains, profiles


def fig_localisation(rows, path):
    import os as _os

    sweep = parse_sweep(_os.path.join(STUDIES, "localisation.toml"))
    runs = sorted(rows, key=lambda r: -r["loading.inertial_number"])
    fig, axs = plt.subplots(1, len(runs), figsize=(5 * len(runs), 4), squeeze=False)
    for ax, r in zip(axs[0], runs):
        strains, profiles = layer_profiles(_os.path.join(sweep["output_dir"], r["run"] + ".h5"))
        yc = (np.arange(10) + 0.5) / 10
        dev = profiles - (yc - 0.5)[None, :]  # against the homogeneous profile
        im = ax.imshow(dev.T, origin="lower", aspect="auto", cmap="RdBu_r", vmin=-0.15, vmax=0.15,
                       extent=[strains[0], strains[-1], 0, 1])
        ax.set_xlabel("strain")
        ax.set_ylabel("y / Ly")
        ax.set_title(f"I = {r['loading.inertial_number']:g}: banded {100 * r['band_fraction']:.0f} % of the window",
                     fontsize=10)
    fig.colorbar(im, ax=axs[0].tolist(), label=r"$v_x/(\dot\gamma L_y) - (y/L_y - 1/2)$")
    letter(axs)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def text_localisation(rows):
    out = []
    for r in sorted(rows, key=lambda r: -r["loading.inertial_number"]):
        out.append(f"- I = {r['loading.inertial_number']:g}: {100 * r['band_fraction']:.0f} % of the steady snapshots "
                   f"banded (layer-profile rms > {BAND_RMS:g} gamma_dot Ly), mean band lifetime "
                   f"{r['band_lifetime']:.2g} strain; Z {pm(r, 'Z', digits=4)} (without the banded windows "
                   f"{pm(r, 'Z_unbanded', digits=4)}), mu_eff {pm(r, 'mu_eff', digits=4)} "
                   f"({pm(r, 'mu_eff_unbanded', digits=4)}), beta_sigma {pm(r, 'beta_sigma', digits=4)} "
                   f"({pm(r, 'beta_sigma_unbanded', digits=4)}), k1 {pm(r, 'k1', digits=4)} "
                   f"({pm(r, 'k1_unbanded', digits=4)})")
    return out


def lag_rows(rows):
    """The thermal-lag study's runs with lag_e = k_direct_e / k_steady_e. The
    reference is the steady-integrator run at the same I: without thermal
    expansion the mechanics do not depend on the thermal settings, so both
    runs have the same networks and k_sum, and the ratio of their
    k_direct / k_sum compares the two fields on the same contacts. Without
    that run, k_steady is the snapshot networks' steady field."""
    steady = {r["loading.inertial_number"]: r for r in rows if r.get("thermal.integrator") == "steady"}
    for r in rows:
        if r.get("thermal.integrator") == "steady":
            r["pe_th"] = 0.0  # no capacity: the network's steady field at every step
        ref = steady.get(r["loading.inertial_number"])
        for e in ("1", "2"):
            if ref is not None:
                m, rm = r[f"ratio{e}_mean"], ref[f"ratio{e}_mean"]
                r[f"lag{e}_mean"] = m / rm
                r[f"lag{e}_se"] = math.hypot(r[f"ratio{e}_se"] / rm, ref[f"ratio{e}_se"] * m / rm**2)
            else:
                kst = r[f"snap_ratio{e}_mean"] * r[f"k{e}_mean"]
                r[f"lag{e}_mean"] = r[f"kd{e}_mean"] / kst
                r[f"lag{e}_se"] = r[f"kd{e}_se"] / kst
    return rows


def lag_criterion(rows, tol=0.01):
    """Per I: the largest Pe_th below which both k_direct eigenvalues are
    within tol of the steady-network ones (log-linear interpolation)."""
    out = {}
    for I in sorted({r["loading.inertial_number"] for r in rows}):
        sel = sorted([r for r in rows if r["loading.inertial_number"] == I and r["pe_th"] > 0], key=lambda r: r["pe_th"])
        dev = [max(r["lag1_mean"], r["lag2_mean"]) - 1 for r in sel]
        x = math.nan
        for k in range(len(sel)):
            if dev[k] > tol:
                if k == 0:
                    x = -sel[0]["pe_th"]  # already above at the smallest Pe: an upper bound
                else:
                    p0, p1 = math.log(sel[k - 1]["pe_th"]), math.log(sel[k]["pe_th"])
                    w = (tol - dev[k - 1]) / (dev[k] - dev[k - 1])
                    x = math.exp(p0 + w * (p1 - p0))
                break
        out[I] = x
    return out


def fig_thermal_lag_pe(rows, path):
    rows = lag_rows(rows)
    fig, axs = plt.subplots(1, 3, figsize=(14, 4))
    for I, marker in zip(sorted({r["loading.inertial_number"] for r in rows}), "osD^v"):
        sel = [r for r in rows if r["loading.inertial_number"] == I and r["pe_th"] > 0]
        panel(axs[0], sel, "pe_th", "lag1", f"I = {I:g}", marker)
        panel(axs[1], sel, "pe_th", "lag2", f"I = {I:g}", marker)
        line = panel(axs[2], sel, "pe_th", "ratio2", f"I = {I:g}", marker)
        ref = [r for r in rows if r["loading.inertial_number"] == I and r["pe_th"] == 0]
        for r in ref:
            axs[2].axhline(r["ratio2_mean"], ls="--", lw=1, color=axs[2].lines[-1].get_color() if axs[2].lines else None)
        del line
    for ax in axs[:2]:
        ax.axhline(1.01, color="grey", ls=":", lw=1)
        ax.axhline(1.0, color="grey", lw=0.5)
    axs[0].set_ylabel(r"$k^{direct}_1 / k^{steady}_1$")
    axs[1].set_ylabel(r"$k^{direct}_2 / k^{steady}_2$")
    axs[2].set_ylabel(r"$k^{direct}_2 / k^{sum}_2$ (dashed: steady integrator)")
    for ax in axs:
        ax.set_xscale("log")
        ax.set_xlabel(r"$Pe_{th} = \dot\gamma \langle C_i \rangle / \langle \sum_j H_{ij} \rangle$")
    axs[0].legend(fontsize=8)
    letter(axs)
    save(fig, path)


# --------------------------------------------------------------------------
# kdirect_ksum: k_direct (conductive flux, like k_sum) against k_sum, and its
# dependence on the network's disorder

def lsq(X, y):
    """Least squares y ~ X beta: beta, standard errors from the residual
    variance (the scatter about the fit dominates the runs' own SEs)."""
    X = np.asarray(X, dtype=float)
    beta = np.linalg.lstsq(X, y, rcond=None)[0]
    res = y - X @ beta
    dof = max(1, len(y) - X.shape[1])
    cov = (res @ res / dof) * np.linalg.inv(X.T @ X)
    return beta, np.sqrt(np.diag(cov))


def kd_columns(rows, e):
    col = lambda q: np.array([r[q] for r in rows], dtype=float)  # noqa: E731
    return dict(y=col(f"ratio_c{e}_mean"), se=col(f"ratio_c{e}_se"), cv2=col("h_cv_mean") ** 2,
                rattler=col("rattler_fraction_mean"), floating=col("floating_fraction_mean"), Z=col("Z_mean"))


def kdirect_fits(rows):
    """Per eigenvalue: candidate corrections r = k_direct_cond / k_sum as a
    function of the network's disorder, each with its coefficients (value,
    SE), predictions and rms relative residual; the best by that residual."""
    out = {}
    for e in ("1", "2"):
        c = kd_columns(rows, e)
        y = c["y"]
        fits = []
        b, se = lsq(c["cv2"][:, None], 1 - y)
        fits.append(dict(form="1 - c CV^2", coef=[("c", b[0], se[0])], pred=1 - b[0] * c["cv2"]))
        for name, x in (("rattler", c["rattler"]), ("floating", c["floating"])):
            b, se = lsq(np.column_stack([np.ones_like(x), x]), y)
            fits.append(dict(form=f"a + b f_{name}", coef=[("a", b[0], se[0]), ("b", b[1], se[1])],
                             pred=b[0] + b[1] * x))
        b, se = lsq(np.column_stack([np.ones_like(y), np.log(c["Z"])]), np.log(1 - y))
        fits.append(dict(form="1 - A Z^p", coef=[("A", math.exp(b[0]), math.exp(b[0]) * se[0]), ("p", b[1], se[1])],
                         pred=1 - math.exp(b[0]) * c["Z"] ** b[1]))
        for f in fits:
            f["rms"] = float(np.sqrt(np.mean(((f["pred"] - y) / y) ** 2)))
            f["max"] = float(np.max(np.abs((f["pred"] - y) / y)))
        out[e] = dict(fits=fits, best=min(fits, key=lambda f: f["rms"]), n=len(y))
    return out


def fmt_coef(coef):
    return ", ".join(f"{n} = {v:.4g} ± {s:.2g}" for n, v, s in coef)


def kd_series(rows):
    """The mu x kappa grid at the largest I and the I series (kappa 1e-3)."""
    top = max(r["loading.inertial_number"] for r in rows)
    grid = [r for r in rows if r["loading.inertial_number"] == top]
    iseries = [r for r in rows if math.isclose(r["loading.kappa"], 1e-3)]
    return top, grid, iseries


def fig_kdirect_ksum(rows, path):
    top, grid, iseries = kd_series(rows)
    fits = kdirect_fits(rows)
    fig, axs = plt.subplots(1, 5, figsize=(22, 4))
    for kap, marker in zip(sorted({r["loading.kappa"] for r in grid}), "osD"):
        sel = [r for r in grid if r["loading.kappa"] == kap]
        panel(axs[0], sel, "material.friction", "ratio_c1", rf"major, $\kappa$ = {kap:g}", marker)
        panel(axs[0], sel, "material.friction", "ratio_c2", rf"minor, $\kappa$ = {kap:g}", marker)
    mus = sorted({r["material.friction"] for r in iseries
                  if sum(q["material.friction"] == r["material.friction"] for q in iseries) > 1})
    for mu, marker in zip(mus, "osD^v"):
        sel = [r for r in iseries if r["material.friction"] == mu]
        if len(sel) > 1:
            panel(axs[1], sel, "loading.inertial_number", "ratio_c1", rf"major, $\mu$ = {mu:g}", marker)
            panel(axs[1], sel, "loading.inertial_number", "ratio_c2", rf"minor, $\mu$ = {mu:g}", marker)
    for ax, key, label in ((axs[2], "Z", "coordination number Z"),
                           (axs[3], "cv2", r"$CV^2$ of the contact conductances $H = 2 a k_s$"),
                           (axs[4], "rattler", "rattler fraction")):
        for e, marker in (("1", "o"), ("2", "s")):
            c = kd_columns(rows, e)
            ax.errorbar(c[key], c["y"], yerr=2 * c["se"], fmt=marker, ms=4, capsize=2,
                        label="major" if e == "1" else "minor")
            want = {"Z": "1 - A Z^p", "cv2": "1 - c CV^2", "rattler": "a + b f_rattler"}[key]
            f = next(f for f in fits[e]["fits"] if f["form"] == want)
            order = np.argsort(c[key])
            ax.plot(c[key][order], f["pred"][order], "-", lw=1, color=ax.lines[-1].get_color() if ax.lines else None)
        ax.set_xlabel(label)
        ax.legend(fontsize=8)
    axs[0].set_xlabel(rf"friction $\mu$ (I = {top:g})")
    axs[1].set_xlabel(r"I ($\kappa$ = 1e-3)")
    axs[1].set_xscale("log")
    for ax in axs:
        ax.set_ylabel(r"$k^{direct,cond}_i / k^{sum}_i$")
    axs[0].legend(fontsize=7)
    axs[1].legend(fontsize=7)
    letter(axs)
    save(fig, path)


def text_kdirect_ksum(rows):
    top, grid, iseries = kd_series(rows)
    out = []
    for e, name in (("1", "major"), ("2", "minor")):
        v = [r[f"ratio_c{e}_mean"] for r in rows]
        out.append(f"- {name} eigenvalue: k_direct_cond / k_sum = {min(v):.4f} .. {max(v):.4f} over {len(rows)} runs "
                   f"(the mu x kappa grid at I = {top:g} and the I series)")
    out += ["", "k_direct_cond is the tensor of the conductive flux alone (q_cond over the three gradients): it is "
            "the apples-to-apples partner of k_sum, which is conduction only. The advective flux adds "
            f"{max(100 * (r['ratio1_mean'] - r['ratio_c1_mean']) for r in rows):.2f}"
            " points at most to the major ratio (the total k_direct; q_adv measured before the floating-cluster "
            "correction of heat_flux.cpp in these runs, which k_direct_cond does not involve).", "",
            "| mu | kappa | I | time_scale | k_dc1 / k1 | k_dc2 / k2 | CV(H) | rattlers | floating | Z |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (-r["loading.inertial_number"], r["loading.kappa"], r["material.friction"])):
        out.append(f"| {r['material.friction']:g} | {r['loading.kappa']:g} | {r['loading.inertial_number']:g} | "
                   f"{r['thermal.time_scale']:g} | {pm(r, 'ratio_c1', digits=4)} | {pm(r, 'ratio_c2', digits=4)} | "
                   f"{pm(r, 'h_cv', digits=3)} | {pm(r, 'rattler_fraction', digits=2)} | "
                   f"{pm(r, 'floating_fraction', digits=2)} | {pm(r, 'Z', digits=3)} |")
    fits = kdirect_fits(rows)
    out += ["", "Corrections of k_sum by the network's disorder, fitted over all runs (coefficients ± SE from the "
            "scatter; rms and max relative residual of the ratio):", "",
            "| eigenvalue | k_direct / k_sum = | coefficients | rms residual | max residual |", "|---|---|---|---|---|"]
    for e, name in (("1", "major"), ("2", "minor")):
        for f in fits[e]["fits"]:
            star = " (best)" if f is fits[e]["best"] else ""
            out.append(f"| {name} | {f['form']}{star} | {fmt_coef(f['coef'])} | {100 * f['rms']:.2f} % | "
                       f"{100 * f['max']:.2f} % |")
    b1, b2 = fits["1"]["best"], fits["2"]["best"]
    out += ["", f"**Result.** k_direct < k_sum everywhere: the conductance sum (eq. 8) overestimates the conductivity "
            f"by {100 * (1 / max(r['ratio_c1_mean'] for r in rows) - 1):.1f} to "
            f"{100 * (1 / min(r['ratio_c1_mean'] for r in rows) - 1):.1f} % (major) and "
            f"{100 * (1 / max(r['ratio_c2_mean'] for r in rows) - 1):.1f} to "
            f"{100 * (1 / min(r['ratio_c2_mean'] for r in rows) - 1):.1f} % (minor), most at high friction and low "
            f"kappa, where the network is sparsest and its conductances most uneven. Best correction by the rms "
            f"residual: major k_direct / k_sum = {b1['form']} ({fmt_coef(b1['coef'])}; scatter "
            f"{100 * b1['rms']:.2f} %), minor {b2['form']} ({fmt_coef(b2['coef'])}; scatter {100 * b2['rms']:.2f} %)."]
    return out


# --------------------------------------------------------------------------
# k against I at fixed contact density (from the kdirect_ksum I series)

def k_density_rows(rows, kappa=1e-3):
    """Per mu: the I series at kappa with y_e = k_e / (ks (nu Z)^(2/3)
    kappa^(1/3)) and z_e = y_e / (sigma^n_e / sigma_yy)^(2/3) (the report's
    eq. 14 collapse, ks = 1 in the sweeps' units), SE from k's."""
    series_by_mu = {}
    for r in rows:
        if not math.isclose(r["loading.kappa"], kappa):
            continue
        for e in ("1", "2"):
            dens = r["muZ_mean"] ** (2 / 3) * r["loading.kappa"] ** (1 / 3)
            r[f"kdens{e}_mean"], r[f"kdens{e}_se"] = r[f"k{e}_mean"] / dens, r[f"k{e}_se"] / dens
            full = dens * r[f"sigma_n{e}_mean"] ** (2 / 3)
            r[f"keq14_{e}_mean"], r[f"keq14_{e}_se"] = r[f"k{e}_mean"] / full, r[f"k{e}_se"] / full
        series_by_mu.setdefault(r["material.friction"], []).append(r)
    return {mu: sorted(s, key=lambda r: r["loading.inertial_number"]) for mu, s in series_by_mu.items() if len(s) > 1}


def log_slope(sel, q):
    """d ln q / d ln I by weighted least squares (weights 1 / SE^2), its SE
    and the reduced chi^2 of a constant."""
    x = np.log([r["loading.inertial_number"] for r in sel])
    y = np.log([r[q + "_mean"] for r in sel])
    s = np.array([r[q + "_se"] / r[q + "_mean"] for r in sel])
    w = 1 / s**2
    X = np.column_stack([np.ones_like(x), x])
    cov = np.linalg.inv(X.T @ (w[:, None] * X))
    beta = cov @ X.T @ (w * y)
    mean = np.sum(w * y) / np.sum(w)
    chi2 = float(np.sum(w * (y - mean) ** 2) / max(1, len(y) - 1))
    return float(beta[1]), float(math.sqrt(cov[1, 1])), chi2


def fig_k_fixed_density(rows, path):
    by_mu = k_density_rows(rows)
    fig, axs = plt.subplots(1, 3, figsize=(14, 4))
    for (mu, sel), marker in zip(sorted(by_mu.items()), "osD"):
        for e, fill in (("1", None), ("2", "none")):
            for ax, q in ((axs[0], f"k{e}"), (axs[1], f"kdens{e}"), (axs[2], f"keq14_{e}")):
                xs, m, s = series(sel, "loading.inertial_number", q)
                ax.errorbar(xs, m / m[-1], yerr=2 * s / m[-1], marker=marker, mfc=fill, ms=5, capsize=2,
                            label=rf"$\mu$ = {mu:g}, " + ("major" if e == "1" else "minor"))
    axs[0].set_ylabel(r"$k_i(I) / k_i(I = 0.1)$")
    axs[1].set_ylabel(r"$k_i / (\nu Z)^{2/3}$, relative to I = 0.1")
    axs[2].set_ylabel(r"$k_i / ((\nu Z)^{2/3} (\sigma^n_i/\sigma_{yy})^{2/3})$, relative to I = 0.1")
    for ax in axs:
        ax.set_xscale("log")
        ax.set_xlabel(r"I ($\kappa$ = 1e-3)")
        ax.axhline(1, color="grey", lw=0.5)
    axs[0].legend(fontsize=7)
    letter(axs)
    save(fig, path)


def text_k_fixed_density(rows):
    by_mu = k_density_rows(rows)
    if not by_mu:
        return ["(no I series yet)"]
    out = ["From the kdirect_ksum I series (kappa 1e-3). y_i = k_i / (ks (nu Z)^(2/3) kappa^(1/3)) removes the "
           "contact density; z_i = y_i / (sigma^n_i / sigma_yy)^(2/3) is the report's eq. 14 collapse "
           "(PHYSICS.md 3, b = 2/3). Slopes d ln / d ln I by weighted least squares (± SE); 'flat' when "
           "|slope| <= 2 SE.", ""]
    for mu, sel in sorted(by_mu.items()):
        Is = ", ".join(f"{r['loading.inertial_number']:g}" for r in sel)
        out.append(f"- mu = {mu:g} (I = {Is}):")
        for e, name in (("1", "major"), ("2", "minor")):
            parts = []
            for q, label in ((f"k{e}", "k"), (f"kdens{e}", "y"), (f"keq14_{e}", "z")):
                vals = [r[q + "_mean"] for r in sel]
                slope, se, chi2 = log_slope(sel, q)
                flat = "flat" if abs(slope) <= 2 * se else "not flat"
                parts.append(f"{label}: (max-min)/mean {100 * (max(vals) - min(vals)) / np.mean(vals):.1f} %, "
                             f"slope {slope:+.4f} ± {se:.4f} ({flat})")
            out.append(f"  - {name}: " + "; ".join(parts))
    def slopes(q):
        return {(mu, e): log_slope(sel, q.format(e=e)) for mu, sel in by_mu.items() for e in "12"}

    allk, ally, allz = slopes("k{e}"), slopes("kdens{e}"), slopes("keq14_{e}")
    flat_z = [key for key, (s, se, _) in allz.items() if abs(s) <= 2 * se]
    name = {"1": "major", "2": "minor"}
    steep_z = [f"{name[e]} at mu = {mu:g}: {s:+.4f} ± {se:.4f}" for (mu, e), (s, se, _) in sorted(allz.items())
               if (mu, e) not in flat_z]
    out += ["", f"**Conclusion.** Dividing by (nu Z)^(2/3) alone does not make k flat in I: |d ln / d ln I| goes "
            f"from up to {max(abs(s) for s, _, _ in allk.values()):.3f} (k) to up to "
            f"{max(abs(s) for s, _, _ in ally.values()):.3f} (y)"
            + (", and the major y turns to rising with I. " if all(s > 0 for (_, e), (s, _, _) in ally.items()
                                                                   if e == "1") else ". ")
            + 
            "With the eq. 14 anisotropy factor also divided out (z), "
            f"{len(flat_z)} of {len(allz)} series are flat within 2 SE"
            + (f"; the others keep a small slope ({'; '.join(steep_z)})" if steep_z else "")
            + ". So the I dependence of k is that of nu Z together with the normal-force anisotropy "
            "sigma^n_i / sigma_yy, as eq. 14 says: the paper's 'mostly independent of I' holds only as far as "
            "both change little over its range."]
    return out


# --------------------------------------------------------------------------
# isostatic: Z - Z_c against I and kappa

def isostatic_model(X, zc, B, b, A, a):
    I, kap = X
    return zc + B * kap**b - A * I**a


def isostatic_fit(rows, mu, zc=None):
    """Z = Z_c + B kappa^b - A I^a (softness adds contacts, inertia removes
    them) by least squares; Z_c fixed when given. Parameters (value, SE),
    rms residual of Z."""
    from scipy.optimize import curve_fit

    sel = [r for r in rows if r["material.friction"] == mu]
    I = np.array([r["loading.inertial_number"] for r in sel])
    kap = np.array([r["loading.kappa"] for r in sel])
    Z = np.array([r["Z_mean"] for r in sel])
    names = ["Z_c", "B", "b", "A", "a"]
    p0 = [6.0, 10.0, 0.3, 8.0, 0.5]
    if zc is not None:
        f = lambda X, B, b, A, a: isostatic_model(X, zc, B, b, A, a)  # noqa: E731
        p, cov = curve_fit(f, (I, kap), Z, p0=p0[1:], maxfev=20000)
        p, se = np.concatenate([[zc], p]), np.concatenate([[0.0], np.sqrt(np.diag(cov))])
    else:
        p, cov = curve_fit(isostatic_model, (I, kap), Z, p0=p0, maxfev=20000)
        se = np.sqrt(np.diag(cov))
    pred = isostatic_model((I, kap), *p)
    return dict(mu=mu, params=dict(zip(names, zip(p, se))), p=p, rms=float(np.sqrt(np.mean((pred - Z) ** 2))),
                max=float(np.max(np.abs(pred - Z))), n=len(Z), fixed=zc is not None)


def about_six(fit, kappa, tol=0.2):
    """I range (on a log grid 1e-4 .. 0.3) where the fit's |Z - 6| <= tol."""
    grid = np.logspace(-4, math.log10(0.3), 400)
    z = isostatic_model((grid, np.full_like(grid, kappa)), *fit["p"])
    ok = grid[np.abs(z - 6) <= tol]
    return (float(ok.min()), float(ok.max())) if ok.size else None


def text_isostatic_fit(rows):
    out = ["", "**Fit.** Z = Z_c + B kappa^b - A I^a: the softer the grains (kappa) the more contacts at a given "
           "pressure, the faster the flow (I) the fewer enduring contacts; both corrections vanish in the "
           "rigid quasi-static limit, where Z_c is the isostatic value (6 for frictionless spheres; for mu = 0.1 "
           "fitted). An additive form because at low I, Z rises above 6 with kappa (no product of the two "
           "corrections can do that) (coefficients ± SE, rms residual of Z):", ""]
    fits = []
    for mu in sorted({r["material.friction"] for r in rows}):
        for zc in ((6.0, None) if mu == 0 else (None,)):
            try:
                fits.append(isostatic_fit(rows, mu, zc))
            except (RuntimeError, ValueError, np.linalg.LinAlgError) as e:
                out.append(f"- mu = {mu:g}: fit failed ({e})")
    for f in fits:
        pr = f["params"]
        zc = "Z_c = 6 (fixed)" if f["fixed"] else f"Z_c = {pr['Z_c'][0]:.3f} ± {pr['Z_c'][1]:.2g}"
        out.append(f"- mu = {f['mu']:g}: {zc}, B = {pr['B'][0]:.3g} ± {pr['B'][1]:.2g}, b = {pr['b'][0]:.3f} ± "
                   f"{pr['b'][1]:.2g}, A = {pr['A'][0]:.3g} ± {pr['A'][1]:.2g}, a = {pr['a'][0]:.3f} ± "
                   f"{pr['a'][1]:.2g}; rms residual {f['rms']:.3f} (max {f['max']:.3f}) over {f['n']} runs")
    free = [f for f in fits if not f["fixed"]]
    for f in free:
        zc, se = f["params"]["Z_c"]
        out.append(f"- mu = {f['mu']:g}, Z_c free: 6 is {abs(zc - 6) / se:.1f} SE from the fitted Z_c: the runs "
                   f"(I >= {min(r['loading.inertial_number'] for r in rows):g}, kappa >= "
                   f"{min(r['loading.kappa'] for r in rows):g}) "
                   + ("do not determine the rigid limit" if abs(zc - 6) <= 2 * se or se > 0.5 else
                      "exclude 6 as the rigid limit"))
    out += ["", "'About 6' (|Z - 6| <= 0.2) at mu = 0:"]
    mu0 = [r for r in rows if r["material.friction"] == 0]
    fixed = next((f for f in fits if f["mu"] == 0 and f["fixed"]), None)
    for kap in sorted({r["loading.kappa"] for r in mu0}):
        sel = sorted([r for r in mu0 if r["loading.kappa"] == kap], key=lambda r: r["loading.inertial_number"])
        runs = [f"{r['loading.inertial_number']:g}" for r in sel if abs(r["Z_mean"] - 6) <= 0.2]
        rng = about_six(fixed, kap) if fixed else None
        out.append(f"- kappa = {kap:g}: runs within 0.2 of 6 at I = {', '.join(runs) if runs else '(none)'}; the fit "
                   + (f"gives I in {rng[0]:.2g} .. {rng[1]:.2g}" if rng else "never comes within 0.2 of 6 for I in 1e-4 .. 0.3"))
    above = sorted({r["loading.kappa"] for r in mu0 if r["Z_mean"] > 6.2})
    out += ["", "So 'Z about 6' is not a low-I plateau: at finite kappa Z passes through 6 at a kappa-dependent I"
            + (f" and rises above it as I decreases further (kappa {', '.join(f'{k:g}' for k in above)})" if above else "")
            + "; only kappa -> 0 first, then I -> 0, gives 6."]
    return out


# --------------------------------------------------------------------------
# beta_aspect: the cell's shape

def aspect_label(v):
    if isinstance(v, str):
        parts = [float(x) for x in v.strip("[]").split(",")]
    else:
        parts = list(v)
    return ":".join(f"{x:g}" for x in parts)


def fig_beta_aspect(rows, path):
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    labels = sorted({aspect_label(r["cell.aspect"]) for r in rows}, key=lambda s: (s != "1:1:1", s))
    for I, marker in zip(sorted({r["loading.inertial_number"] for r in rows}), "os"):
        sel = {aspect_label(r["cell.aspect"]): r for r in rows if r["loading.inertial_number"] == I}
        xs = [k for k, lab in enumerate(labels) if lab in sel]
        for ax, q in zip(axs, ("beta_sigma", "N1", "N2")):
            ax.errorbar(xs, [sel[labels[k]][q + "_mean"] for k in xs], yerr=[2 * sel[labels[k]][q + "_se"] for k in xs],
                        marker=marker, ls="none", ms=5, capsize=3, label=f"I = {I:g}")
    for ax, lab in zip(axs, (r"$\beta_\sigma$ (deg)", r"$(\sigma_{xx} - \sigma_{yy}) / \sigma_{yy}$",
                             r"$(\sigma_{yy} - \sigma_{zz}) / \sigma_{yy}$")):
        ax.set_xticks(range(len(labels)), labels)
        ax.set_xlabel("cell aspect Lx:Ly:Lz")
        ax.set_ylabel(lab)
    axs[0].axhline(45, color="grey", ls=":", lw=1)
    axs[0].legend(fontsize=8)
    letter(axs)
    save(fig, path)


def text_beta_aspect(rows):
    out = []
    worst, worst_at = 0.0, {}
    for I in sorted({r["loading.inertial_number"] for r in rows}):
        sel = {aspect_label(r["cell.aspect"]): r for r in rows if r["loading.inertial_number"] == I}
        cube = sel.get("1:1:1")
        for lab, r in sorted(sel.items(), key=lambda kv: (kv[0] != "1:1:1", kv[0])):
            line = (f"- I = {I:g}, aspect {lab}: beta_sigma = {pm(r, 'beta_sigma', digits=4)} deg, "
                    f"(sigma_xx - sigma_yy) / sigma_yy = {pm(r, 'N1', digits=2)}, (sigma_yy - sigma_zz) / sigma_yy = "
                    f"{pm(r, 'N2', digits=2)}")
            if cube is not None and r is not cube:
                z = (r["beta_sigma_mean"] - cube["beta_sigma_mean"]) / math.hypot(r["beta_sigma_se"], cube["beta_sigma_se"])
                worst = max(worst, abs(z))
                if abs(z) >= abs(worst_at.get(I, (0.0, ""))[0]):
                    worst_at[I] = (z, lab)
                line += f"; beta - beta(1:1:1) = {r['beta_sigma_mean'] - cube['beta_sigma_mean']:+.2f} deg ({z:+.1f} SE)"
            out.append(line)
    out += ["", "**Cause.** " + (
        f"No aspect moves beta by more than 2 combined SE (largest {worst:.1f} SE): the departure from 45 deg at "
        "low I is not an artefact of the cubic cell's shape at 2000 grains." if worst <= 2 else
        f"The cell's shape moves beta by up to {worst:.1f} combined SE ("
        + "; ".join(f"I = {I:g}: {z:+.1f} SE at {lab}" for I, (z, lab) in sorted(worst_at.items()))
        + "): part of the departure from 45 deg depends on the periodic cell, which the growth of beta with N "
        "(finite_size) shows is not a shrinking small-cell correction.")]
    return out


FIGURES = {"sigma_t_shares": fig_sigma_t_shares, "rolling_limit": fig_rolling_limit, "isostatic": fig_isostatic,
           "thermal_lag_pe": fig_thermal_lag_pe, "beta_normal_stress": fig_beta_normal_stress,
           "finite_size": None, "localisation": fig_localisation, "kdirect_ksum": fig_kdirect_ksum,
           "beta_aspect": fig_beta_aspect}


# --------------------------------------------------------------------------
# the findings, in words, from the numbers

def pm(r, q, scale=1.0, digits=3):
    return f"{r[q + '_mean'] * scale:.{digits}g} ± {r[q + '_se'] * scale:.2g}"


def pick(rows, **want):
    for r in rows:
        if all(r.get(k.replace("__", ".")) == v for k, v in want.items()):
            return r
    return None


def text_sigma_t_shares(rows):
    mu = max(r["material.friction"] for r in rows)
    on = pick(rows, material__friction=mu, material__rolling=True, material__twisting=True)
    off = pick(rows, material__friction=mu, material__rolling=False, material__twisting=False)
    roll = pick(rows, material__friction=mu, material__rolling=True, material__twisting=False)
    twist = pick(rows, material__friction=mu, material__rolling=False, material__twisting=True)
    if not all((on, off, roll, twist)):
        return ["(incomplete)"]
    plain = [r for r in rows if r["material.rolling"] is False and r["material.twisting"] is False]
    return [
        f"At mu = {mu:g}: sigma^t_xy / sigma_xy = {pm(on, 'st_xy_share', 100)} % with rolling and twist "
        f"resistance, {pm(roll, 'st_xy_share', 100)} % with rolling only, {pm(twist, 'st_xy_share', 100)} % with "
        f"twisting only and {pm(off, 'st_xy_share', 100)} % with neither; sigma^t_yy / sigma_yy = "
        f"{pm(on, 'st_yy_share', 100)} %, {pm(roll, 'st_yy_share', 100)} %, {pm(twist, 'st_yy_share', 100)} % and "
        f"{pm(off, 'st_yy_share', 100)} %.",
        "",
        f"**Cause.** Rolling resistance adds {100 * (on['st_xy_share_mean'] - twist['st_xy_share_mean']):.1f} "
        f"points to the shear share and {100 * (on['st_yy_share_mean'] - twist['st_yy_share_mean']):.1f} to the "
        f"normal share at mu = {mu:g}; twist resistance adds "
        f"{100 * (on['st_xy_share_mean'] - roll['st_xy_share_mean']):.1f} and "
        f"{100 * (on['st_yy_share_mean'] - roll['st_yy_share_mean']):.1f}. With neither, the largest shares over "
        f"the friction range are {100 * max(r['st_xy_share_mean'] for r in plain):.1f} % and "
        f"{100 * max(r['st_yy_share_mean'] for r in plain):.1f} %, the paper's 'up to 20 %' and 'under 3 %': "
        f"the full model's larger shear share (row 6a) comes from its rolling and twist resistance.",
    ]


def text_rolling_limit(rows):
    out = []
    for mu in sorted({r["material.friction"] for r in rows}):
        sel = sorted([r for r in rows if r["material.friction"] == mu], key=lambda r: r["material.rolling_limit"])
        out.append(f"mu = {mu:g}: sigma^t_xy / sigma_xy from {pm(sel[0], 'st_xy_share', 100)} % (rolling limit "
                   f"{sel[0]['material.rolling_limit']:g}) to {pm(sel[-1], 'st_xy_share', 100)} % (limit "
                   f"{sel[-1]['material.rolling_limit']:g}); sigma^t_yy / sigma_yy from "
                   f"{pm(sel[0], 'st_yy_share', 100)} % to {pm(sel[-1], 'st_yy_share', 100)} %.")
    out += ["", "**Cause.** The shares rise steadily with the rolling limit: a weak rolling resistance "
            "(limit <= 0.1) gives the shares of the model without it, the default limit 1 those of the full model."]
    return out


def text_thermal_lag_pe(rows):
    rows = lag_rows(rows)
    out = []
    for r in sorted(rows, key=lambda r: (-r["loading.inertial_number"], -r["pe_th"])):
        if r["pe_th"] > 0:
            out.append(f"- I = {r['loading.inertial_number']:g}, time_scale {r['thermal.time_scale']:g}: "
                       f"Pe_th = {r['pe_th']:.3g}, k_direct / k_steady = {pm(r, 'lag1', digits=4)} (major), "
                       f"{pm(r, 'lag2', digits=4)} (minor); k_direct / k_sum = {pm(r, 'ratio1', digits=4)}, "
                       f"{pm(r, 'ratio2', digits=4)}")
        else:
            out.append(f"- I = {r['loading.inertial_number']:g}, steady integrator: k_direct / k_sum = "
                       f"{pm(r, 'ratio1', digits=4)}, {pm(r, 'ratio2', digits=4)}")
    crit = lag_criterion(rows)
    parts = [(f"I = {I:g}: Pe_th <= {x:.2g}" if x > 0 else f"I = {I:g}: below {-x:.2g} (not reached)")
             for I, x in crit.items() if not math.isnan(x)]
    out += ["", "**Criterion** (k_direct within 1 % of the steady-network conductivity, both eigenvalues): "
            + ("; ".join(parts) if parts else "not crossed in the runs so far") + "."]
    return out


def text_beta_normal_stress(rows):
    out = []
    lo, hi = min(r["loading.inertial_number"] for r in rows), max(r["loading.inertial_number"] for r in rows)
    combos = sorted({(r["material.rolling"], r["material.twisting"]) for r in rows}, reverse=True)
    for roll, twist in combos:
        a = pick(rows, loading__inertial_number=lo, material__rolling=roll, material__twisting=twist)
        b = pick(rows, loading__inertial_number=hi, material__rolling=roll, material__twisting=twist)
        if a and b:
            out.append(f"- rolling {onoff(roll)}, twisting {onoff(twist)}: beta_sigma = {pm(a, 'beta_sigma', digits=4)} "
                       f"deg at I = {lo:g}, {pm(b, 'beta_sigma', digits=4)} deg at I = {hi:g}; "
                       f"(sigma_xx - sigma_yy) / sigma_yy = {pm(a, 'N1', digits=2)} and {pm(b, 'N1', digits=2)}; "
                       f"(sigma_yy - sigma_zz) / sigma_yy = {pm(a, 'N2', digits=2)} and {pm(b, 'N2', digits=2)}")
    at_lo = [r for r in rows if r["loading.inertial_number"] == lo]
    worst = max(at_lo, key=lambda r: abs(r["beta_sigma_mean"] - 45))
    best = min(at_lo, key=lambda r: abs(r["beta_sigma_mean"] - 45))
    out += ["", f"**Cause.** At I = {lo:g} the angle is furthest from 45 deg with rolling {onoff(worst['material.rolling'])} "
            f"and twisting {onoff(worst['material.twisting'])} ({worst['beta_sigma_mean']:.2f} deg) and nearest with "
            f"rolling {onoff(best['material.rolling'])} and twisting {onoff(best['material.twisting'])} "
            f"({best['beta_sigma_mean']:.2f} deg). beta leaves 45 deg together with sigma_xx - sigma_yy (a beta above "
            f"45 deg is sigma_xx < sigma_yy in the shear plane), and both follow the rolling resistance at low I."]
    return out + LITERATURE_NORMAL_STRESS


# Published normal-stress differences of sheared 3D frictional spheres, as
# far as the sources found for this section state them (no figure values
# could be read from them: only the abstract's statements are used).
LITERATURE_NORMAL_STRESS = [
    "", "**Literature.** Srivastava, Silbert, Grest and Lechman, 'Viscometric flow of dense granular materials under "
    "controlled pressure and shear stress', J. Fluid Mech. (2021; online 20 November 2020), DEM of frictional "
    "spheres sheared in a fully periodic, stress-controlled cell, state in their abstract that the flow has "
    "non-negligible first and second normal stress differences, both negative in inertial flows, while in "
    "quasi-static flows the first switches from negative to slightly positive and the second tends to zero; "
    "they trace the first to the non-coaxiality of the contact fabric and the strain rate in the flow plane. "
    "Only these qualitative statements could be checked (no figure or number of that paper was available "
    "here, nor its sign convention), so the comparison is qualitative: our N1 = (sigma_xx - sigma_yy) / sigma_yy "
    "(compression positive) is small at I = 0.1 and grows in magnitude toward low I with rolling resistance, "
    "and stays near 0 without it; our N2 = (sigma_yy - sigma_zz) / sigma_yy is about 0.2 with rolling resistance "
    "and 0.13 without it at every I. A second normal stress difference that does not vanish at low I is "
    "therefore a property of the rolling-resistance model, not of frictional spheres as such."]


FINITE_SIZE_KEYS = [("k1", 4), ("k2", 4), ("beta_sigma", 4), ("Z", 4), ("nu", 4), ("mu_eff", 4), ("N1", 2), ("N2", 2)]


def converged_from(sel, q):
    """Smallest N whose value agrees with every larger N's within 2 combined SE."""
    for k, r in enumerate(sel):
        if all(abs(r[q + "_mean"] - t[q + "_mean"]) <= 2 * math.hypot(r[q + "_se"], t[q + "_se"]) for t in sel[k + 1:]):
            return int(r["grains.count"])
    return None


def text_finite_size(rows):
    out = []
    for I in sorted({r["loading.inertial_number"] for r in rows}, reverse=True):
        sel = sorted([r for r in rows if r["loading.inertial_number"] == I], key=lambda r: r["grains.count"])
        ns = ", ".join(str(int(r["grains.count"])) for r in sel)
        out.append(f"I = {I:g} (N = {ns}):")
        for q, digits in FINITE_SIZE_KEYS:
            vals = "; ".join(pm(r, q, digits=digits) for r in sel)
            conv = converged_from(sel, q) if len(sel) > 1 else None
            out.append(f"- {q}: {vals}" + (f" (converged within 2 SE from N = {conv})" if conv else ""))
        rms = [r.get("profile_rms") for r in sel]
        if all(isinstance(v, float) for v in rms):
            out.append("- rms deviation of the layer velocity profile from the line (units of gamma_dot Ly): "
                       + ", ".join(f"{v:.3f}" for v in rms))
        out.append("")
    return out


def text_isostatic(rows):
    out = []
    for mu in sorted({r["material.friction"] for r in rows}):
        for kap in sorted({r["loading.kappa"] for r in rows}):
            sel = sorted([r for r in rows if r["material.friction"] == mu and r["loading.kappa"] == kap],
                         key=lambda r: r["loading.inertial_number"])
            if not sel:
                continue
            within = [r["loading.inertial_number"] for r in sel if abs(r["Z_mean"] - 6) <= 0.5]
            out.append(f"- mu = {mu:g}, kappa = {kap:g}: Z = "
                       + ", ".join(f"{r['Z_mean']:.3f} (I {r['loading.inertial_number']:g})" for r in sel)
                       + (f"; |Z - 6| <= 0.5 for I in {', '.join(f'{i:g}' for i in within)}" if within else
                          "; |Z - 6| > 0.5 at every I run"))
    out += ["", "**Cause.** Z grows as I decreases (fewer collisional, more enduring contacts) and as kappa grows "
            "(softer grains overlap more); 'about 6 at low friction' holds at low I and moderate kappa, and the "
            "reference point I = 0.1 is too fast for it. The frictionless isostatic value 6 is the limit I -> 0 "
            "then kappa -> 0 (the runs at I = 1e-3 complete that limit)."]
    return out + text_isostatic_fit(rows)


def size_lag(rows):
    """Per grain count: the runs' k_direct / k_sum and, where the steady
    integrator ran at that N, the lag k_direct_e / k_steady_e (lag_rows)."""
    out = {}
    for n in sorted({r["N"] for r in rows}):
        sel = [dict(r) for r in rows if r["N"] == n]
        steady = [r for r in sel if r.get("thermal.integrator") == "steady"]
        for r in sel:
            for e in ("1", "2"):
                if steady and r is not steady[0]:
                    m, rm = r[f"ratio{e}_mean"], steady[0][f"ratio{e}_mean"]
                    r[f"lag{e}_mean"] = m / rm
                    r[f"lag{e}_se"] = math.hypot(r[f"ratio{e}_se"] / rm, steady[0][f"ratio{e}_se"] * m / rm**2)
        out[n] = sel
    return out


def text_thermal_lag_size(rows, pe_csv=None):
    """The lag against the cell size, beside thermal_lag_pe's 2000 grains at I = 0.1."""
    pe_csv = pe_csv or os.path.join(REPORT, "thermal_lag_pe.csv")
    extra = []
    if os.path.exists(pe_csv):
        extra = [r for r in complete(read_csv(pe_csv)) if r["loading.inertial_number"] == 0.1
                 and (r.get("thermal.integrator") == "steady" or r["thermal.time_scale"] in (1.0, 0.3))]
    out = []
    lagged = {}
    for n, sel in size_lag(extra + rows).items():
        for r in sel:
            line = (f"- N = {int(n)}, {r.get('thermal.integrator')}, time_scale {r['thermal.time_scale']:g}: "
                    f"k_direct/k_sum = {r['ratio1_mean']:.4f} ± {r['ratio1_se']:.2g} (major), "
                    f"{r['ratio2_mean']:.4f} ± {r['ratio2_se']:.2g} (minor)")
            if "lag1_mean" in r:
                line += f"; over the steady run of the same N: {r['lag1_mean']:.4f}, {r['lag2_mean']:.4f}"
                lagged.setdefault(r["thermal.time_scale"], []).append((n, r["lag1_mean"], r["lag2_mean"]))
            out.append(line)
    out.append("")
    for ts, v in sorted(lagged.items()):
        if len(v) > 1:
            spread = max(abs(a[1] - b[1]) for a in v for b in v), max(abs(a[2] - b[2]) for a in v for b in v)
            out.append(f"**Size.** At time_scale {ts:g} the excess of k_direct over the steady field is "
                       + ", ".join(f"{(l1 - 1) * 100:.2f} % / {(l2 - 1) * 100:.2f} % at N = {int(n)}" for n, l1, l2 in v)
                       + f" (major / minor): it changes by at most {100 * max(spread):.2f} points with N, so the lag "
                       "criterion (thermal_lag_pe) does not depend on the cell size over this range.")
    return out


TEXTS = {"beta_normal_stress": text_beta_normal_stress, "isostatic": text_isostatic, "localisation": text_localisation, "finite_size": text_finite_size,
         "sigma_t_shares": text_sigma_t_shares, "rolling_limit": text_rolling_limit,
         "thermal_lag_pe": text_thermal_lag_pe, "kdirect_ksum": text_kdirect_ksum, "beta_aspect": text_beta_aspect,
         "thermal_lag_size": text_thermal_lag_size}

# Sections derived from another study's CSV: name -> (source study, text, figure).
DERIVED = {"k_fixed_contact_density": ("kdirect_ksum", text_k_fixed_density, fig_k_fixed_density)}


def write_markdown(names, path):
    """validation/report/STUDIES.md: each study's header comment, its numbers in words and its figure."""
    lines = ["# Controlled studies (issue 28)", "",
             "Generated by `python3 -m granheat_report.studies` (from validation/) from the committed CSVs in "
             "`report/studies/`; sweep files in `validation/studies/`. ± is one autocorrelation-corrected standard "
             "error of the steady mean; error bars in the figures are 2 SE.", ""]
    for name in names:
        csv_path = os.path.join(REPORT, name + ".csv")
        if not os.path.exists(csv_path):
            continue
        rows = read_csv(csv_path)
        done = complete(rows)
        with open(os.path.join(STUDIES, name + ".toml")) as f:
            header = [ln[2:].rstrip() for ln in f if ln.startswith("# ")]
        lines += [f"## {name}", "", " ".join(header).replace("Study (issue 28): ", ""), "",
                  f"Runs: {len(done)} complete of {len(rows)} (`validation/studies/{name}.toml`).", ""]
        if name in TEXTS and done:
            lines += TEXTS[name](done) + [""]
        if os.path.exists(os.path.join(REPORT, name + ".png")):
            lines += [f"![{name}](studies/{name}.png)", ""]
        for derived, (source, text, _) in DERIVED.items():
            if source == name and done:
                lines += [f"## {derived}", "", f"Derived from the {name} runs.", ""] + text(done) + [""]
                if os.path.exists(os.path.join(REPORT, derived + ".png")):
                    lines += [f"![{derived}](studies/{derived}.png)", ""]
    with open(path, "w") as f:
        f.write("\n".join(lines))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("studies", nargs="*", help="study names (default: every validation/studies/*.toml)")
    p.add_argument("--from-csv", action="store_true", help="redraw the figures from the committed CSVs")
    a = p.parse_args(argv)
    names = a.studies or sorted(os.path.splitext(os.path.basename(s))[0]
                                for s in glob.glob(os.path.join(STUDIES, "*.toml")))
    for name in names:
        csv_path = os.path.join(REPORT, name + ".csv")
        if a.from_csv:
            if not os.path.exists(csv_path):
                continue
            rows = read_csv(csv_path)
        else:
            _, rows = summarise(name)
            if not rows:
                print(f"{name}: no outputs yet", file=sys.stderr)
                continue
            write_csv(csv_path, rows)
            rows = read_csv(csv_path)
        done = complete(rows)
        print(f"{name}: {len(done)} complete of {len(rows)} runs -> {csv_path}")
        if FIGURES.get(name) and done:
            FIGURES[name](done, os.path.join(REPORT, name + ".png"))
        for derived, (source, _, figure) in DERIVED.items():
            if source == name and done:
                figure(done, os.path.join(REPORT, derived + ".png"))
    write_markdown(names, os.path.join(REPORT, "..", "STUDIES.md"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
