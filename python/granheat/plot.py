"""Plotting helpers (matplotlib; a script without a display sets
MPLBACKEND=Agg or calls matplotlib.use("Agg") first).

    timeseries_panel(run)   the approach to the steady state, as the paper's
                            Fig. 2: stresses, conductivities, nu, Z vs strain
                            (in the style of granheat.style, which the
                            validation report's figures share)
    k_ellipse(ax, k)        a 3 x 3 (or 2 x 2) tensor's shear-plane block as
                            an ellipse with semi-axes its eigenvalues"""
import numpy as np


def shear_plane(t):
    """Eigenvalues (major, minor) of the symmetric x-y block of t (... x 3 x 3
    or ... x 2 x 2) and the major axis's angle beta in degrees, clockwise
    from x (granheat's beta_*), in (-90, 90]."""
    t = np.asarray(t, dtype=float)
    a, d = t[..., 0, 0], t[..., 1, 1]
    b = 0.5 * (t[..., 0, 1] + t[..., 1, 0])
    m = 0.5 * (a + d)
    r = np.hypot(0.5 * (a - d), b)
    beta = -np.degrees(0.5 * np.arctan2(2 * b, a - d))
    beta = np.where(beta <= -90, beta + 180, np.where(beta > 90, beta - 180, beta))
    return m + r, m - r, beta


def timeseries_panel(run, fig=None, steady_from=None):
    """Four panels against the shear strain: (a) sigma_yy, |sigma_xy| and
    their tangential-force parts over the target sigma_yy; (b) k_yy and
    |k_xy| of k_sum (and k_direct_yy when measured); (c) solid fraction nu;
    (d) coordination number Z. A dotted line marks steady_from. In the
    report's style (granheat.style: two-column width, panel letters, legends
    off the data). Returns the figure."""
    import matplotlib.pyplot as plt

    from . import style

    ts = run.timeseries
    g = ts["strain"]
    tgt = run.target_stress
    with style.styled():
        if fig is None:
            fig = plt.figure(figsize=(style.TWO_COLUMN, 5.0), layout="constrained")
        axes = fig.subplots(2, 2, sharex=True)
        a, b, c, d = axes.ravel()
        a.plot(g, ts["sigma"][:, 1, 1] / tgt, label=r"$\sigma_{yy}$")
        a.plot(g, np.abs(ts["sigma"][:, 0, 1]) / tgt, label=r"$|\sigma_{xy}|$")
        a.plot(g, ts["sigma_t"][:, 1, 1] / tgt, "--", label=r"$\sigma^t_{yy}$")
        a.plot(g, np.abs(ts["sigma_t"][:, 0, 1]) / tgt, "--", label=r"$|\sigma^t_{xy}|$")
        a.set_ylabel(r"stress / target $\sigma_{yy}$")
        b.plot(g, ts["k_sum"][:, 1, 1], label=r"$k_{yy}$")
        b.plot(g, np.abs(ts["k_sum"][:, 0, 1]), label=r"$|k_{xy}|$")
        if "k_direct" in ts:
            b.plot(g, ts["k_direct"][:, 1, 1], "--", label=r"$k^{direct}_{yy}$")
        b.set_ylabel("conductivity")
        c.plot(g, ts["nu"], color="C2")
        c.set_ylabel(r"solid fraction $\nu$")
        d.plot(g, ts["Z"], color="C3", label="all grains")
        if "Z_nonrattler" in ts:
            d.plot(g, ts["Z_nonrattler"], "--", color="C3", label="non-rattlers")
        d.set_ylabel("coordination number Z")
        for ax in axes.ravel():
            if steady_from is not None:
                ax.axvline(steady_from, color="0.5", lw=0.8, ls=":")
        for ax in (c, d):
            ax.set_xlabel(r"shear strain $\gamma$")
        if fig.get_layout_engine() is None:
            fig.tight_layout()
        style.panel_letters(axes)
        style.place_legends(axes, outside="top")
        fig.draw_without_rendering()  # tick labels take the style's sizes
    return fig


def k_ellipse(ax, k, center=(0.0, 0.0), scale=1.0, label=None, **style):
    """Draw the shear-plane block of tensor k as an ellipse centred at
    center: semi-axes scale * k1 and scale * k2 along the eigenvectors, the
    major one at beta (clockwise from x, so drawn at -beta). Returns the
    patch; style goes to matplotlib.patches.Ellipse."""
    from matplotlib.patches import Ellipse

    k1, k2, beta = (float(v) for v in shear_plane(k))
    style.setdefault("fill", False)
    e = Ellipse(center, 2 * scale * k1, 2 * scale * k2, angle=-beta, label=label, **style)
    ax.add_patch(e)
    r = scale * max(abs(k1), abs(k2)) * 1.1
    ax.set_xlim(min(ax.get_xlim()[0], center[0] - r), max(ax.get_xlim()[1], center[0] + r))
    ax.set_ylim(min(ax.get_ylim()[0], center[1] - r), max(ax.get_ylim()[1], center[1] + r))
    ax.set_aspect("equal")
    return e
