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

HERE = os.path.dirname(os.path.abspath(__file__))
STUDIES = os.path.join(HERE, "..", "studies")
REPORT = os.path.join(HERE, "..", "report", "studies")

# Steady-window quantities of every study (keys of runs.derived_series).
QUANTITIES = ["Z", "Z_nonrattler", "nu", "rattler_fraction", "mu_eff", "syy", "st_xy_share", "st_yy_share",
              "N1", "N2", "sigma_n1", "sigma_n2", "beta_sigma", "beta_sigma_n", "beta_k", "k1", "k2", "muZ", "kd1", "kd2", "ratio1",
              "ratio2", "adv_mean"]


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


FIGURES = {"sigma_t_shares": fig_sigma_t_shares, "rolling_limit": fig_rolling_limit, "isostatic": fig_isostatic,
           "thermal_lag_pe": fig_thermal_lag_pe, "beta_normal_stress": fig_beta_normal_stress,
           "finite_size": None, "localisation": fig_localisation}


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
    return out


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
    return out


TEXTS = {"beta_normal_stress": text_beta_normal_stress, "isostatic": text_isostatic, "localisation": text_localisation, "finite_size": text_finite_size,
         "sigma_t_shares": text_sigma_t_shares, "rolling_limit": text_rolling_limit,
         "thermal_lag_pe": text_thermal_lag_pe}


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
    write_markdown(names, os.path.join(REPORT, "..", "STUDIES.md"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
