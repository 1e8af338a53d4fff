"""The report's PNG figures (matplotlib, Agg): Figs. 2-6 of the paper and the
k_direct / k_sum figure."""
import os

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .runs import arr, close, snap, val  # noqa: E402


def errplot(ax, x, rs, key, marker, label, filled=True, color=None, scale=1.0):
    v, e = arr(rs, key)
    ax.errorbar(x, v * scale, yerr=e * scale, marker=marker, ls="-", capsize=2, label=label, color=color,
                mfc=color if filled else "white", ms=5)


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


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
    save(fig, path)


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
    save(fig, path)


def fig_collapse(runs, series, ref, coll, path):
    fig, axs = plt.subplots(1, 2, figsize=(12, 5))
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
    save(fig, path)


def panel_direct_vs_sum(ax, runs):
    """k_direct eigenvalues (total and conductive flux) against k_sum's."""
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


def panel_ratio(ax, rs, xk, xl, logx):
    """k_direct / k_sum of the runs (total, conductive) and of the steady
    snapshot networks along one series."""
    rs = [r for r in rs if "ratio1" in r["st"]]
    if not rs:
        return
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


def panel_advection(ax, rs, xk, xl, logx, title):
    """Advective share of the flux along each gradient along one series."""
    rs = [r for r in rs if "adv_x" in r["st"]]
    if not rs:
        return
    x = np.array([r[xk] for r in rs])
    for ax_, m in (("x", "o"), ("y", "s"), ("z", "^")):
        errplot(ax, x, rs, f"adv_{ax_}", m, f"gradient along {ax_}")
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xl)
    ax.set_ylabel(r"$q_{adv}/(q_{cond}+q_{adv})$ along G")
    ax.legend(fontsize=7)
    ax.set_title(title(rs[0]))


def fig_direct(runs, series, kappa0, path):
    fig, axs = plt.subplots(2, 3, figsize=(14, 8))
    panel_direct_vs_sum(axs[0, 0], runs)
    mu_rs = series.get(("mu", kappa0), [])
    panel_ratio(axs[0, 1], mu_rs, "mu", r"$\mu$", False)
    panel_ratio(axs[0, 2], series[("kappa",)], "kappa", r"$\kappa$", True)
    panel_ratio(axs[1, 0], series[("I",)], "I", "I", True)
    panel_advection(axs[1, 1], series[("I",)], "I", "I", True,
                    lambda r: f"advective share (mu {r['mu']:g}, kappa {r['kappa']:g})")
    panel_advection(axs[1, 2], mu_rs, "mu", r"$\mu$", False,
                    lambda r: f"advective share (kappa {kappa0:g}, I {r['I']:g})")
    fig.suptitle("New: direct conductivity (flux over imposed gradient) vs the conductance sum k_sum", fontsize=10)
    save(fig, path)


def make_figures(report_dir, complete, series, ref_run, ref, coll):
    """Every figure into report_dir: [(file name, caption)] in report order."""
    figs = []
    out = lambda fn: os.path.join(report_dir, fn)  # noqa: E731
    # the paper's Fig. 2 is at I = 0.01 (mu 0.4, kappa 1e-3); the reference run (I 0.1) beside it
    paper2 = [r for r in series[("I",)] if close(r["I"], 0.01)]
    if paper2:
        fig_transient(paper2[0], out("fig2_transient.png"), "paper's case")
        figs.append(("fig2_transient.png", "Fig. 2: transient to the steady state (the paper's case, I = 0.01)"))
        fig_transient(ref_run, out("fig2b_transient_reference.png"))
        figs.append(("fig2b_transient_reference.png", "Fig. 2b: transient of the reference run (I = 0.1)"))
    else:
        fig_transient(ref_run, out("fig2_transient.png"))
        figs.append(("fig2_transient.png", "Fig. 2: transient to the steady state (reference run)"))
    k0 = ref[1]
    three_axes(series, k0, [
        [("k1", "$k_1$ (k_sum)", "o", True, "C0"), ("k2", "$k_2$ (k_sum)", "o", False, "C0")],
        [("sigma1", r"$\sigma_1$/$\sigma_{yy}$", "s", True, "C3"), ("sigma2", r"$\sigma_2$/$\sigma_{yy}$", "s", False, "C3")]],
        ["k / ks", r"$\sigma$ / $\sigma_{yy}$ target"], out("fig3_k_sigma.png"),
        f"Fig. 3: eigenconductivities and eigenstresses vs mu (I {ref[2]:g}, kappa {k0:g}), "
        f"kappa (mu {ref[0]:g}, I {ref[2]:g}), I (mu {ref[0]:g}, kappa {k0:g}); bars: 1 SE")
    figs.append(("fig3_k_sigma.png", "Fig. 3: k1, k2 and sigma1, sigma2 vs mu, kappa, I"))
    three_axes(series, k0, [[("nu", r"$\nu$", "o", True, "C2")],
                            [("Z", "Z (all grains)", "o", True, "C4"), ("Z_nonrattler", "Z (non-rattlers)", "s", False, "C4")]],
               [r"$\nu$", "Z"], out("fig4_nu_Z.png"),
               "Fig. 4: solid fraction and coordination number vs mu, kappa, I; bars: 1 SE")
    figs.append(("fig4_nu_Z.png", "Fig. 4: nu and Z vs mu, kappa, I"))
    three_axes(series, k0, [[("sigma1", r"$\sigma_1$", "o", True, "k"), ("sn_on1", r"$\sigma^n_1$", "s", True, "C0"),
                             ("st_on1", r"$\sigma^t_1$", "^", True, "C1"),
                             ("sigma2", r"$\sigma_2$", "o", False, "k"), ("sn_on2", r"$\sigma^n_2$", "s", False, "C0"),
                             ("st_on2", r"$\sigma^t_2$", "^", False, "C1")],
                            [("st_xy_share", r"$\sigma^t_{xy}/\sigma_{xy}$", "o", True, "C1"),
                             ("st_yy_share", r"$\sigma^t_{yy}/\sigma_{yy}$", "s", True, "C2")]],
               [r"eigenstress / $\sigma_{yy}$", "tangential share"], out("fig5_sigma_split.png"),
               "Fig. 5: eigenstresses split into normal-force and tangential-force parts (projections on the "
               "principal axes of sigma); bars: 1 SE")
    figs.append(("fig5_sigma_split.png", "Fig. 5: sigma = sigma^n + sigma^t vs mu, kappa, I"))
    fig_collapse(complete, series, ref, coll, out("fig6_collapse.png"))
    figs.append(("fig6_collapse.png", "Fig. 6: eq. 14 with the total stress (left) and with sigma^n (right)"))
    if any("kd1" in r["st"] for r in complete):
        fig_direct(complete, series, k0, out("fig7_k_direct.png"))
        figs.append(("fig7_k_direct.png", "New: k_direct vs k_sum, their ratio vs mu, kappa, I, advective share"))
    return figs
