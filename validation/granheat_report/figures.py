"""The report's PNG figures (matplotlib, Agg): Figs. 2-6 of the paper and the
k_direct / k_sum figure, in the style of granheat.style (panel letters,
error bars of 2 SE, readable log ticks, legends off the data, journal widths).

Drawing is in two steps: write_figdata() puts what the figures show into
small CSVs (REPORT_DIR/figdata/: runs.csv with every run's steady means and
standard errors, collapse.csv with the eq. 14 fits, fig2*.csv with the
transients), and draw_figures() draws every figure from those CSVs only. The
CSVs are committed with the report, so a figure can be redrawn without the
run outputs:

    cd validation && /usr/bin/python3 -m granheat_report.figures report_quick
"""
import csv
import math
import os
import sys

import matplotlib
import numpy as np

matplotlib.use("Agg")

from . import granheat_package  # noqa: E402,F401 (puts python/ on the path)
from granheat.style import DPI as STYLE_DPI  # noqa: E402
from granheat.style import (TWO_COLUMN, errorbars, figure, legend_outside, panel_letters, place_legends,  # noqa: E402
                            readable_log, styled)
from granheat.style import save as save_styled  # noqa: E402

from .runs import arr, close, group_series, snap, val  # noqa: E402

FIGDATA = "figdata"
# steady statistics the figures show (keys of runs.derived_series)
RUN_KEYS = ["k1", "k2", "sigma1", "sigma2", "nu", "Z", "Z_nonrattler", "sn_on1", "sn_on2", "st_on1", "st_on2",
            "st_xy_share", "st_yy_share", "sigma_n1", "sigma_n2", "muZ", "kd1", "kd2", "kdc1", "kdc2", "ratio1",
            "ratio2", "ratio_c1", "ratio_c2", "adv_x", "adv_y", "adv_z"]
SNAP_KEYS = ["snap_ratio1", "snap_ratio2"]
RUN_PARAMETERS = ["name", "mu", "kappa", "I", "N", "ks"]
TRANSIENT_KEYS = ["syy", "sxy", "st_yy", "st_xy", "Z", "Z_nonrattler", "nu", "k1", "k2", "k_yy", "k_xy", "kd1", "kd2",
                  "beta_sigma", "beta_k", "beta_kd", "kinetic_energy"]
COLLAPSE_KEYS = ["C", "b", "scatter", "C_23", "scatter_23"]
SERIES_AXES = (("mu", r"friction $\mu$", False), ("kappa", r"stiffness $\kappa$", True),
               ("I", "inertial number I", True))
BARS = "error bars: ±2 SE (autocorrelation-corrected); where none shows it is shorter than the symbol"
DPI = STYLE_DPI  # of the PNGs (the tests lower it: rasterising is most of their time)


def save(fig, path):
    """Save a figure (also used by studies.py): granheat.style.save."""
    save_styled(fig, path, dpi=DPI)


# ---------------------------------------------------------------------------
# figdata: the CSVs the figures are drawn from

def _num(v):
    return "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else repr(float(v))


def write_csv(path, meta, header, rows):
    """A CSV with '# key=value' lines first (the figure's parameters)."""
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        for k, v in meta.items():
            f.write(f"# {k}={v}\n")
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    os.replace(tmp, path)


def read_csv(path):
    """(meta dict, list of row dicts) of a write_csv file."""
    meta, lines = {}, []
    with open(path, newline="") as f:
        for line in f:
            if line.startswith("# "):
                k, _, v = line[2:].rstrip("\n").partition("=")
                meta[k] = v
            else:
                lines.append(line)
    return meta, list(csv.DictReader(lines))


def write_figdata(report_dir, complete, ref_run, ref, coll, paper_case=None):
    """Everything the figures show, as CSVs in report_dir/figdata."""
    d = os.path.join(report_dir, FIGDATA)
    os.makedirs(d, exist_ok=True)
    header = RUN_PARAMETERS + [c for k in RUN_KEYS + SNAP_KEYS for c in (k, k + "_se")]
    rows = []
    for r in sorted(complete, key=lambda r: (r["I"], r["kappa"], r["mu"], r["name"])):
        row = [r["name"], _num(r["mu"]), _num(r["kappa"]), _num(r["I"]), str(r["N"]), _num(r["ks"])]
        for k in RUN_KEYS:
            row += [_num(val(r, k)), _num(r["st"][k]["se"])] if k in r["st"] else ["", ""]
        for k in SNAP_KEYS:
            row += [_num(v) for v in snap(r, k)]
        rows.append(row)
    write_csv(os.path.join(d, "runs.csv"), {"reference": ",".join(f"{x:g}" for x in ref)}, header, rows)
    crow = [[w] + [_num(coll[w].get(k)) for k in COLLAPSE_KEYS]
            + ([_num(np.min(coll[w]["x"])), _num(np.max(coll[w]["x"]))] if "b" in coll[w] else ["", ""])
            for w in ("total", "n")]
    write_csv(os.path.join(d, "collapse.csv"), {}, ["stress"] + COLLAPSE_KEYS + ["x_min", "x_max"], crow)
    if paper_case is not None:
        write_transient(os.path.join(d, "fig2_transient.csv"), paper_case, "the paper's case")
        write_transient(os.path.join(d, "fig2b_transient_reference.csv"), ref_run, "the reference run")
    else:
        write_transient(os.path.join(d, "fig2_transient.csv"), ref_run, "the reference run")
        stale = os.path.join(d, "fig2b_transient_reference.csv")
        if os.path.exists(stale):
            os.remove(stale)


def write_transient(path, r, what):
    S = r["series"]
    keys = [k for k in TRANSIENT_KEYS if k in S]
    meta = {"what": what, "name": r["name"], "mu": f"{r['mu']:g}", "kappa": f"{r['kappa']:g}", "I": f"{r['I']:g}",
            "N": r["N"], "steady_from": f"{r['steady_from']:g}"}
    rows = [[_num(g)] + [_num(S[k][i]) for k in keys] for i, g in enumerate(r["strain"])]
    write_csv(path, meta, ["strain"] + keys, rows)


def read_runs(path):
    """runs.csv as run dicts with the accessors' layout (st, snap) and the
    reference (mu, kappa, I)."""
    meta, rows = read_csv(path)
    runs = []
    for row in rows:
        r = {"name": row["name"], "N": int(row["N"])}
        r.update({k: float(row[k]) for k in ("mu", "kappa", "I", "ks")})
        r["st"] = {k: {"mean": float(row[k]), "se": float(row[k + "_se"] or "nan")} for k in RUN_KEYS
                   if row.get(k)}
        r["snap"] = {k: {"mean": float(row[k]), "se": float(row[k + "_se"] or "nan"), "n": 1} for k in SNAP_KEYS
                     if row.get(k)}
        runs.append(r)
    ref = tuple(float(x) for x in meta["reference"].split(","))
    return runs, ref


def read_collapse(path):
    _, rows = read_csv(path)
    coll = {}
    for row in rows:
        c = {k: float(row[k]) for k in COLLAPSE_KEYS if row.get(k)}
        if row.get("x_min"):
            c["x"] = np.array([float(row["x_min"]), float(row["x_max"])])
        coll[row["stress"]] = c
    return coll


def read_transient(path):
    meta, rows = read_csv(path)
    cols = {k: np.array([float(row[k]) if row[k] else math.nan for row in rows]) for k in rows[0]} if rows else {}
    return meta, cols


# ---------------------------------------------------------------------------
# the figures

def errplot(ax, x, rs, key, marker, label, filled=True, color=None, scale=1.0):
    """The steady means of key along a series, +-2 SE."""
    v, e = arr(rs, key)
    return errorbars(ax, x, v * scale, e * scale, marker=marker, filled=filled, color=color, label=label)


def shade_steady(ax, start, end):
    ax.axvspan(start, end, color="0.9", zorder=-1, lw=0)


def fig_transient(meta, S, path):
    """Fig. 2 from a transient CSV: stresses, Z, nu, k, angles, kinetic energy."""
    g = S["strain"]
    with styled():
        fig, axs = figure(2, 3, TWO_COLUMN, 4.6)
        a, b, c, d, e, f = axs.ravel()
        a.plot(g, S["syy"], label=r"$\sigma_{yy}$")
        a.plot(g, S["sxy"], label=r"$|\sigma_{xy}|$")
        a.plot(g, S["st_yy"], label=r"$\sigma^t_{yy}$")
        a.plot(g, S["st_xy"], label=r"$|\sigma^t_{xy}|$")
        a.set_ylabel(r"stress / target $\sigma_{yy}$")
        b.plot(g, S["Z"], label="all grains")
        b.plot(g, S["Z_nonrattler"], label="non-rattlers")
        b.set_ylabel("coordination number Z")
        c.plot(g, S["nu"], color="C2")
        c.set_ylabel(r"solid fraction $\nu$")
        d.plot(g, S["k1"], color="C0", label=r"$k_1$")
        d.plot(g, S["k2"], color="C1", label=r"$k_2$")
        d.plot(g, S["k_yy"], color="C2", lw=0.7, label=r"$k_{yy}$")
        d.plot(g, S["k_xy"], color="C3", lw=0.7, label=r"$|k_{xy}|$")
        if "kd1" in S:
            d.plot(g, S["kd1"], "--", color="C4", label=r"$k^{direct}_1$")
            d.plot(g, S["kd2"], "--", color="C5", label=r"$k^{direct}_2$")
        d.set_ylabel(r"conductivity / $k_s$")
        e.plot(g, S["beta_sigma"], label=r"$\beta_\sigma$")
        e.plot(g, S["beta_k"], label=r"$\beta_k$")
        if "beta_kd" in S:
            e.plot(g, S["beta_kd"], label=r"$\beta_{k,direct}$")
        e.axhline(45, color="k", lw=0.5)
        e.set_ylabel("principal angle (deg)")
        f.plot(g, S["kinetic_energy"])
        readable_log(f, "y")
        f.set_ylabel("kinetic energy")
        for ax in axs.flat:
            shade_steady(ax, float(meta["steady_from"]), float(np.nanmax(g)))
            ax.set_xlim(0, float(np.nanmax(g)))
        for ax in axs[1]:
            ax.set_xlabel(r"shear strain $\gamma$")
        panel_letters(axs)
        place_legends(axs, outside="top")
        save(fig, path)
    return fig


def transient_caption(fig_id, meta):
    return (f"Fig. {fig_id}: transient to the steady state, {meta['what']} {meta['name']} (mu {meta['mu']}, "
            f"kappa {meta['kappa']}, I {meta['I']}, N {meta['N']}): (a) stresses over the target sigma_yy, "
            "(b) coordination number, (c) solid fraction, (d) k_sum eigenvalues and components and k_direct, "
            "(e) principal angles of sigma, k_sum and k_direct (line: 45 deg), (f) kinetic energy; grey: the "
            f"steady window (from strain {meta['steady_from']})")


def series_runs(series, kappa0):
    """(runs, key, label, log) of the three series: mu, kappa, I."""
    mu_rs = series.get(("mu", kappa0), [])
    return [(rs, xk, xl, logx) for rs, (xk, xl, logx) in zip((mu_rs, series[("kappa",)], series[("I",)]),
                                                              SERIES_AXES)]


def three_axes(series, kappa0, keys_rows, ylabels, path):
    """Rows of panels (one per entry of keys_rows), columns mu / kappa / I;
    one legend per row, beside its last panel."""
    nrow = len(keys_rows)
    with styled():
        fig, axs = figure(nrow, 3, TWO_COLUMN, 2.1 * nrow)
        for row, keys in enumerate(keys_rows):
            for col, (rs, xk, xl, logx) in enumerate(series_runs(series, kappa0)):
                ax = axs[row, col]
                if not rs:
                    ax.text(0.5, 0.5, "no runs", transform=ax.transAxes, ha="center", va="center")
                    continue
                x = np.array([r[xk] for r in rs])
                for (key, label, marker, filled, color) in keys:
                    if key in rs[0]["st"]:
                        errplot(ax, x, rs, key, marker, label, filled, color)
                if logx:
                    readable_log(ax, "x")
                ax.set_xlabel(xl)
                if col == 0:
                    ax.set_ylabel(ylabels[row])
            handles, labels = [], []
            for ax in axs[row]:
                for h, lab in zip(*ax.get_legend_handles_labels()):
                    if lab not in labels:
                        handles.append(h)
                        labels.append(lab)
            if handles:
                legend_outside(axs[row, -1], "right", handles, labels)
        panel_letters(axs)
        save(fig, path)
    return fig


def fig_collapse(runs, series, coll, path):
    """Fig. 6: k over ks (nu Z)^(2/3) kappa^(1/3) against the eigenstresses
    (total, normal-force), the fitted power law and b = 2/3."""
    groups = [(rf"$\mu$ series, $\kappa$ = {k[1]:g}", series[k]) for k in sorted(x for x in series if x[0] == "mu")]
    groups.append(("I series", series[("I",)]))
    with styled():
        fig, axs = figure(1, 2, TWO_COLUMN, 3.0)
        for ax, which, lab in ((axs[0, 0], "total", r"$\sigma_{1,2}/\sigma_{yy}$ (total stress)"),
                               (axs[0, 1], "n", r"$\sigma^n_{1,2}/\sigma_{yy}$ (normal-force stress)")):
            c = coll[which]
            for gi, (gname, rs) in enumerate(groups):
                if not rs:
                    continue
                m = ["o", "s", "^", "D", "v"][gi % 5]
                for i, filled in ((1, True), (2, False)):
                    x = np.array([val(r, f"sigma_n{i}") if which == "n" else val(r, f"sigma{i}") for r in rs])
                    y = np.array([val(r, f"k{i}") / (r["ks"] * val(r, "muZ") ** (2 / 3) * r["kappa"] ** (1 / 3))
                                  for r in rs])
                    ax.plot(x, y, m, mfc=f"C{gi}" if filled else "white", mec=f"C{gi}", ls="none",
                            label=gname if i == 1 and which == "total" else None)  # symbols: legend of (a)
            if "b" in c:
                xx = np.geomspace(c["x"].min() * 0.95, c["x"].max() * 1.05, 50)
                ax.plot(xx, c["C"] * xx ** c["b"], "k-", lw=0.8,
                        label=f"fit: C = {c['C']:.3f}, b = {c['b']:.3f} (scatter {100 * c['scatter']:.1f} %)")
                ax.plot(xx, c["C_23"] * xx ** (2 / 3), "k--", lw=0.8,
                        label=f"b = 2/3: C = {c['C_23']:.3f} (scatter {100 * c['scatter_23']:.1f} %)")
            readable_log(ax, "x")
            readable_log(ax, "y")
            ax.set_xlabel(lab)
            ax.set_ylabel(r"$k_{1,2} / (k_s (\nu Z)^{2/3} \kappa^{1/3})$")
        panel_letters(axs)
        place_legends(axs, outside="top")
        save(fig, path)
    return fig


def eigenvalue_keys():
    """Legend entries for the filled / open convention (black, no line)."""
    from matplotlib.lines import Line2D

    return ([Line2D([], [], marker="o", ls="none", color="k"), Line2D([], [], marker="o", ls="none", color="k",
                                                                      mfc="white")],
            ["eigenvalue 1 (filled)", "eigenvalue 2 (open)"])


def panel_direct_vs_sum(ax, runs):
    """k_direct eigenvalues (total and conductive flux) against k_sum's."""
    kr = [r for r in runs if "kd1" in r["st"]]
    for i, filled in ((1, True), (2, False)):
        x, ex = arr(kr, f"k{i}")
        y, ey = arr(kr, f"kd{i}")
        errorbars(ax, x, y, ey, xse=ex, marker="o", ls="none", filled=filled, color="C0")
        y, ey = arr(kr, f"kdc{i}")
        errorbars(ax, x, y, ey, xse=ex, marker="s", ls="none", filled=filled, color="C1", ms=3)
    lim = [min(ax.get_xlim()[0], ax.get_ylim()[0]), max(ax.get_xlim()[1], ax.get_ylim()[1])]
    ax.plot(lim, lim, "k-", lw=0.6, zorder=-1)  # k_direct = k_sum; symbols as in the ratio panels
    ax.set_xlabel(r"$k^{sum}$ eigenvalue / $k_s$")
    ax.set_ylabel(r"$k^{direct}$ eigenvalue / $k_s$")


def panel_ratio(ax, rs, xk, xl, logx):
    """k_direct / k_sum of the runs (total, conductive) and of the steady
    snapshot networks along one series (filled: eigenvalue 1, open: 2)."""
    rs = [r for r in rs if "ratio1" in r["st"]]
    if not rs:
        return
    x = np.array([r[xk] for r in rs])
    for i, filled in ((1, True), (2, False)):
        errplot(ax, x, rs, f"ratio{i}", "o", "total flux" if i == 1 else None, filled, "C0")
        errplot(ax, x, rs, f"ratio_c{i}", "s", "conductive flux" if i == 1 else None, filled, "C1")
        v = np.array([snap(r, f"snap_ratio{i}") for r in rs])
        if np.any(np.isfinite(v[:, 0])):
            errorbars(ax, x, v[:, 0], v[:, 1], marker="D", ls=":", color="C2", filled=filled,
                      label="steady network (snapshots)" if i == 1 else None)
    ax.axhline(1, color="k", lw=0.5)
    if logx:
        readable_log(ax, "x")
    ax.set_xlabel(xl)


def panel_advection(ax, rs, xk, xl, logx, title):
    """Advective share of the flux along each gradient along one series."""
    rs = [r for r in rs if "adv_x" in r["st"]]
    if not rs:
        return
    x = np.array([r[xk] for r in rs])
    for ax_, m in (("x", "o"), ("y", "s"), ("z", "^")):
        errplot(ax, x, rs, f"adv_{ax_}", m, f"gradient along {ax_}")
    if logx:
        readable_log(ax, "x")
    ax.set_xlabel(xl)
    ax.set_title(title(rs[0]), fontsize=7)


def fig_direct(runs, series, kappa0, path):
    """k_direct / k_sum along the three series (top row, one legend), every
    run's eigenvalues against each other and the advective share (bottom)."""
    (mu_rs, _, mu_l, _), (ka_rs, _, ka_l, _), (i_rs, _, i_l, _) = series_runs(series, kappa0)
    with styled():
        fig, axs = figure(2, 3, TWO_COLUMN, 4.6)
        panel_ratio(axs[0, 0], mu_rs, "mu", mu_l, False)
        panel_ratio(axs[0, 1], ka_rs, "kappa", ka_l, True)
        panel_ratio(axs[0, 2], i_rs, "I", i_l, True)
        axs[0, 0].set_ylabel(r"$k^{direct} / k^{sum}$")
        handles, labels = axs[0, 0].get_legend_handles_labels()
        proxies, names = eigenvalue_keys()
        if handles:
            legend_outside(axs[0, 2], "right", handles + proxies, labels + names)
        panel_direct_vs_sum(axs[1, 0], runs)
        panel_advection(axs[1, 1], i_rs, "I", i_l, True,
                        lambda r: rf"$\mu$ = {r['mu']:g}, $\kappa$ = {r['kappa']:g}")
        panel_advection(axs[1, 2], mu_rs, "mu", mu_l, False,
                        lambda r: rf"$\kappa$ = {kappa0:g}, I = {r['I']:g}")
        axs[1, 1].set_ylabel(r"$q_{adv}/(q_{cond}+q_{adv})$ along G")
        if axs[1, 2].get_legend_handles_labels()[0]:
            legend_outside(axs[1, 2], "right")
        panel_letters(axs)
        save(fig, path)
    return fig


# rows of the series figures: (key, legend label, marker, filled, colour)
FIG3_ROWS = [[("k1", "$k_1$", "o", True, "C0"), ("k2", "$k_2$", "o", False, "C0")],
             [("sigma1", r"$\sigma_1$", "s", True, "C3"), ("sigma2", r"$\sigma_2$", "s", False, "C3")]]
FIG4_ROWS = [[("nu", r"$\nu$", "o", True, "C2")],
             [("Z", "Z (all grains)", "o", True, "C4"), ("Z_nonrattler", "Z (non-rattlers)", "s", False, "C4")]]
FIG5_ROWS = [[("sigma1", r"$\sigma_1$", "o", True, "k"), ("sn_on1", r"$\sigma^n_1$", "s", True, "C0"),
              ("st_on1", r"$\sigma^t_1$", "^", True, "C1"), ("sigma2", r"$\sigma_2$", "o", False, "k"),
              ("sn_on2", r"$\sigma^n_2$", "s", False, "C0"), ("st_on2", r"$\sigma^t_2$", "^", False, "C1")],
             [("st_xy_share", r"$\sigma^t_{xy}/\sigma_{xy}$", "o", True, "C1"),
              ("st_yy_share", r"$\sigma^t_{yy}/\sigma_{yy}$", "s", True, "C2")]]


def draw_figures(report_dir, drawn=None):
    """Every figure of report_dir from its figdata CSVs: [(file name,
    caption)] in report order; drawn (a dict), when given, gets the
    matplotlib Figure of every file name (for tests)."""
    d = os.path.join(report_dir, FIGDATA)
    runs, ref = read_runs(os.path.join(d, "runs.csv"))
    coll = read_collapse(os.path.join(d, "collapse.csv"))
    series = group_series(runs, ref)
    k0 = float(f"{ref[1]:.6g}")
    figs = []

    def add(fn, draw, caption):
        fig = draw(os.path.join(report_dir, fn))
        if drawn is not None:
            drawn[fn] = fig
        figs.append((fn, caption))

    for name, fig_id in (("fig2_transient", "2"), ("fig2b_transient_reference", "2b")):
        p = os.path.join(d, name + ".csv")
        if os.path.exists(p):
            meta, S = read_transient(p)
            add(name + ".png", lambda path: fig_transient(meta, S, path), transient_caption(fig_id, meta))
    add("fig3_k_sigma.png", lambda path: three_axes(series, k0, FIG3_ROWS, [
        r"$k^{sum}$ eigenvalue / $k_s$", r"eigenstress / target $\sigma_{yy}$"], path),
        f"Fig. 3: eigenconductivities k1, k2 of k_sum (a-c) and eigenstresses sigma1, sigma2 (d-f) vs mu "
        f"(I {ref[2]:g}, kappa {k0:g}), kappa (mu {ref[0]:g}, I {ref[2]:g}) and I (mu {ref[0]:g}, kappa {k0:g}); "
        f"{BARS}")
    add("fig4_nu_Z.png", lambda path: three_axes(series, k0, FIG4_ROWS, [
        r"solid fraction $\nu$", "coordination number Z"], path),
        f"Fig. 4: solid fraction nu (a-c) and coordination number Z (d-f) vs mu, kappa, I; {BARS}")
    add("fig5_sigma_split.png", lambda path: three_axes(series, k0, FIG5_ROWS, [
        r"eigenstress / $\sigma_{yy}$", "tangential share"], path),
        "Fig. 5: sigma = sigma^n + sigma^t vs mu, kappa, I: the eigenstresses split into normal-force and "
        "tangential-force parts (projections on the principal axes of sigma) (a-c) and the tangential shares of "
        f"sigma_xy and sigma_yy (d-f); {BARS}")
    add("fig6_collapse.png", lambda path: fig_collapse(runs, series, coll, path),
        "Fig. 6: eq. 14 with the total stress (a) and with sigma^n (b); filled symbols: major eigenvalue 1, open: "
        "minor 2 (symbols as in the legend of (a))")
    if any("kd1" in r["st"] for r in runs):
        add("fig7_k_direct.png", lambda path: fig_direct(runs, series, k0, path),
            "Fig. 7: direct conductivity (flux over imposed gradient) against the conductance sum k_sum: "
            "k_direct / k_sum of the runs (total and conductive flux) and of the steady snapshot networks vs mu, "
            "kappa, I (a-c), every run's eigenvalues (d; line: k_direct = k_sum), the advective share of the flux "
            f"along each gradient vs I (e) and mu (f); {BARS}")
    return figs


def make_figures(report_dir, complete, series, ref_run, ref, coll):
    """Every figure into report_dir, drawn from the figdata CSVs written
    first: [(file name, caption)] in report order."""
    # the paper's Fig. 2 is at I = 0.01 (mu 0.4, kappa 1e-3); the reference run (I 0.1) beside it
    paper2 = [r for r in series[("I",)] if close(r["I"], 0.01)]
    write_figdata(report_dir, complete, ref_run, ref, coll, paper2[0] if paper2 else None)
    return draw_figures(report_dir)


def main(argv=None):
    """Redraw the figures of a report folder from its figdata CSVs."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0].startswith("-"):
        print("usage: python3 -m granheat_report.figures REPORT_DIR  (redraws REPORT_DIR/fig*.png from "
              "REPORT_DIR/figdata/*.csv)", file=sys.stderr)
        return 2
    if not os.path.exists(os.path.join(argv[0], FIGDATA, "runs.csv")):
        print(f"figures: {os.path.join(argv[0], FIGDATA, 'runs.csv')}: no such file", file=sys.stderr)
        return 2
    for fn, _ in draw_figures(argv[0]):
        print(os.path.join(argv[0], fn))
    return 0


if __name__ == "__main__":
    sys.exit(main())
