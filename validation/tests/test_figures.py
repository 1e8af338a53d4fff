"""Tests of the report's figures and of the style they share with the
granheat package (granheat.style):

    /usr/bin/python3 -m unittest discover -s validation/tests -v

the style helpers on small hand-made axes (log ticks, error bars, legend
placement, clipping checks), then every figure of figures.py drawn from
synthetic figdata CSVs: panel letters, no 'New:' titles, 2 SE error bars,
no label outside the figure, no legend over data, CSV round trip."""
import io
import math
import os
import shutil
import sys
import tempfile
import unittest
from contextlib import redirect_stderr

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.container import ErrorbarContainer  # noqa: E402

from granheat_report import figures  # noqa: E402 (puts python/ on the path)
from granheat import style  # noqa: E402


def drawn_ticks(ax, which):
    return style.labelled_ticks(ax, which)


class TestLogTicks(unittest.TestCase):
    def axis_over(self, lo, hi, which="x"):
        fig, ax = plt.subplots(figsize=(style.TWO_COLUMN / 3, 2.0))
        self.addCleanup(plt.close, fig)
        x = np.geomspace(lo, hi, 5)
        ax.plot(x, x) if which == "x" else ax.plot(np.arange(5), x)
        style.readable_log(ax, which)
        (ax.set_xlim if which == "x" else ax.set_ylim)(lo, hi)
        return fig, ax

    def test_inertial_number_range_has_labelled_ticks(self):
        """0.003 .. 0.1 (1.5 decades): matplotlib's default labels only 0.01
        and 0.1; the readable axis labels at least three."""
        fig, ax = self.axis_over(0.003, 0.1)
        labels = drawn_ticks(ax, "x")
        self.assertGreaterEqual(len(labels), 3, labels)
        self.assertEqual(labels, ["0.003", "0.01", "0.03", "0.1"])

    def test_one_decade_in_powers_of_ten(self):
        """kappa 3e-4 .. 3e-3: three labelled ticks, all written alike."""
        fig, ax = self.axis_over(3e-4, 3e-3)
        labels = drawn_ticks(ax, "x")
        self.assertGreaterEqual(len(labels), 3, labels)
        self.assertTrue(all("10^" in t for t in labels), labels)

    def test_under_a_decade(self):
        """0.45 .. 1.5 on a log y axis: evenly spaced round numbers."""
        fig, ax = self.axis_over(0.45, 1.5, "y")
        labels = drawn_ticks(ax, "y")
        self.assertGreaterEqual(len(labels), 3, labels)
        self.assertEqual(labels, ["0.5", "1", "1.5"])

    def test_many_decades_keep_one_label_per_decade(self):
        ticks = style.readable_log_ticks(1e-5, 1e-1)
        np.testing.assert_allclose(ticks, [1e-5, 1e-4, 1e-3, 1e-2, 1e-1])

    def test_no_overlap_on_a_narrow_panel(self):
        fig, ax = self.axis_over(0.003, 0.1)
        self.assertEqual(style.overlapping_ticklabels(fig), [])


class TestStyleHelpers(unittest.TestCase):
    def fig(self, **kw):
        with style.styled():
            fig, axs = style.figure(1, 1, style.ONE_COLUMN, 2.4, **kw)
        self.addCleanup(plt.close, fig)
        return fig, axs[0, 0]

    def test_error_bars_are_two_standard_errors(self):
        fig, ax = self.fig()
        x, y, se = np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 1.5]), np.array([0.1, 0.05, 0.2])
        c = style.errorbars(ax, x, y, se, label="q")
        self.assertIsInstance(c, ErrorbarContainer)
        self.assertTrue(c.has_yerr)
        seg = c.lines[2][0].get_segments()
        half = np.array([(s[1][1] - s[0][1]) / 2 for s in seg])
        np.testing.assert_allclose(half, 2 * se)
        self.assertEqual(len(c.lines[1]), 2)  # caps
        line = c.lines[0]
        self.assertTrue(all(b.get_zorder() > line.get_zorder() for b in c.lines[2]))

    def test_legend_avoids_the_data(self):
        """Data along the top: the legend goes to a lower corner."""
        fig, ax = self.fig()
        x = np.linspace(0, 1, 50)
        ax.plot(x, 1 + 0.02 * np.sin(20 * x), label="near the top")
        ax.plot(x, 0.9 + 0.02 * np.cos(20 * x), label="also near the top")
        ax.set_ylim(0, 1.05)
        legend = style.place_legend(ax)
        self.assertFalse(style.legend_covers_data(ax))
        self.assertIn(legend._loc, (3, 4, 8))  # lower left / right / center

    def test_a_full_axes_puts_the_legend_outside(self):
        fig, ax = self.fig()
        rng = np.random.default_rng(1)
        ax.plot(rng.random(400), rng.random(400), "o", ms=2, label="everywhere")
        style.place_legend(ax, headroom=(1.0,))
        fig.canvas.draw()
        bb = ax.get_legend().get_window_extent(fig.canvas.get_renderer()).transformed(ax.transAxes.inverted())
        self.assertGreaterEqual(bb.x0, 1.0)  # beside the axes
        self.assertFalse(style.legend_covers_data(ax))
        self.assertEqual(style.clipped_labels(fig), [])

    def test_legend_over_data_is_detected(self):
        fig, ax = self.fig()
        x = np.linspace(0, 1, 50)
        ax.plot(x, x, label="diagonal")
        ax.legend(loc="center")
        self.assertTrue(style.legend_covers_data(ax))

    def test_clipped_label_is_detected(self):
        fig, ax = plt.subplots(figsize=(2, 2))
        self.addCleanup(plt.close, fig)
        ax.set_ylabel("a long label\nthat ends outside", labelpad=60)
        self.assertTrue(any("y label" in n for n in style.clipped_labels(fig)))
        fig.text(0.98, 0.5, "past the right edge")  # figure texts are not laid out
        out = tempfile.mkdtemp()
        self.addCleanup(shutil.rmtree, out, True)
        with redirect_stderr(io.StringIO()) as err:
            style.save(fig, os.path.join(out, "x.png"), close=False)
        self.assertIn("figure text 'past the right edge'", err.getvalue())
        self.assertNotIn("y label", err.getvalue())  # tight_layout made room for it

    def test_panel_letters_above_the_axes(self):
        with style.styled():
            fig, axs = style.figure(1, 2, style.TWO_COLUMN, 2.5)
        self.addCleanup(plt.close, fig)
        texts = style.panel_letters(axs)
        self.assertEqual([t.get_text() for t in texts], ["a", "b"])
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        for t, ax in zip(texts, axs.ravel()):
            self.assertGreaterEqual(t.get_window_extent(r).y0, ax.get_window_extent(r).y1)

    def test_journal_widths(self):
        fig, _ = self.fig()
        self.assertAlmostEqual(fig.get_figwidth(), style.ONE_COLUMN)
        self.assertEqual(fig.get_layout_engine().__class__.__name__, "ConstrainedLayoutEngine")


# ---------------------------------------------------------------------------
# synthetic runs, as runs.read_run makes them (only what the figures use)

STEADY_FROM = 3.0


def synthetic_run(rng, mu, kappa, I, name, n_rows=40):
    """A run dict: parameters, steady stats of figures.RUN_KEYS and
    SNAP_KEYS, and the transient series of figures.TRANSIENT_KEYS."""
    k1 = 0.2 * (kappa / 1e-3) ** 0.4 * (1 - 0.3 * mu)
    means = {"k1": k1, "k2": 0.6 * k1, "sigma1": 1.3 + 0.2 * mu, "sigma2": 0.7 - 0.25 * mu, "nu": 0.62 - 0.08 * mu,
             "Z": 5.0 - 1.8 * mu, "Z_nonrattler": 5.1 - 1.6 * mu, "sn_on1": 1.25 + 0.1 * mu, "sn_on2": 0.72 - 0.2 * mu,
             "st_on1": 0.15 * mu, "st_on2": -0.12 * mu, "st_xy_share": 0.3 * mu, "st_yy_share": 0.04 * mu,
             "sigma_n1": 1.25 + 0.1 * mu, "sigma_n2": 0.72 - 0.2 * mu, "muZ": (0.62 - 0.08 * mu) * (5.0 - 1.8 * mu),
             "kd1": 0.93 * k1, "kd2": 0.85 * 0.6 * k1, "kdc1": 0.92 * k1, "kdc2": 0.84 * 0.6 * k1,
             "ratio1": 0.93, "ratio2": 0.85, "ratio_c1": 0.92, "ratio_c2": 0.84,
             "adv_x": 0.003 * I / 0.1, "adv_y": 0.0025 * I / 0.1, "adv_z": 0.0024 * I / 0.1}
    st = {k: {"mean": v * (1 + 0.01 * rng.standard_normal()), "se": abs(v) * 0.01 + 1e-4} for k, v in means.items()}
    snap = {"snap_ratio1": {"mean": 0.91, "se": 0.005, "n": 10}, "snap_ratio2": {"mean": 0.83, "se": 0.01, "n": 10}}
    strain = np.linspace(0.05, 6.0, n_rows)
    noise = lambda m, rel: m * (1 + rel * rng.standard_normal(n_rows))  # noqa: E731
    series = {"syy": noise(1.0, 0.03), "sxy": noise(0.45, 0.05), "st_yy": noise(0.02, 0.1), "st_xy": noise(0.09, 0.1),
              "Z": noise(4.6, 0.01), "Z_nonrattler": noise(4.8, 0.01), "nu": noise(0.58, 0.003), "k1": noise(k1, 0.02),
              "k2": noise(0.6 * k1, 0.02), "k_yy": noise(0.8 * k1, 0.02), "k_xy": noise(0.2 * k1, 0.05),
              "kd1": noise(0.93 * k1, 0.02), "kd2": noise(0.5 * k1, 0.02), "beta_sigma": noise(47, 0.02),
              "beta_k": noise(47, 0.02), "beta_kd": noise(47, 0.02), "kinetic_energy": noise(3e-4, 0.3)}
    return dict(name=name, mu=mu, kappa=kappa, I=I, N=1000, ks=1.0, st=st, snap=snap, series=series, strain=strain,
                steady_from=STEADY_FROM)


def synthetic_sweep():
    """The quick validation's design: a mu series at I 0.1 for three kappas
    and an I series at mu 0.4, kappa 1e-3 (the reference is mu 0.4, kappa
    1e-3, I 0.1)."""
    rng = np.random.default_rng(5)
    runs = [synthetic_run(rng, mu, kap, 0.1, f"mk_{kap:g}_{mu:g}") for kap in (3e-4, 1e-3, 3e-3)
            for mu in (0.0, 0.4, 0.8)]
    runs += [synthetic_run(rng, 0.4, 1e-3, I, f"I_{I:g}") for I in (0.01, 0.03)]
    ref = (0.4, 1e-3, 0.1)
    coll = {"total": dict(x=np.array([0.42, 1.5]), C=0.864, b=0.52, scatter=0.032, C_23=0.88, scatter_23=0.081),
            "n": dict(x=np.array([0.55, 1.4]), C=0.863, b=0.674, scatter=0.017, C_23=0.863, scatter_23=0.017)}
    return runs, ref, coll


class TestReportFigures(unittest.TestCase):
    """Every figure drawn once from synthetic figdata CSVs (setUpClass)."""

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="granheat_figures_")
        cls.runs, cls.ref, coll = synthetic_sweep()
        series = figures.group_series(cls.runs, cls.ref)
        ref_run = [r for r in cls.runs if r["name"] == "mk_0.001_0.4"][0]
        cls.drawn = {}
        cls.dpi, figures.DPI = figures.DPI, 40  # the checks do not depend on the raster
        figures.write_figdata(cls.dir, cls.runs, ref_run, cls.ref, coll, series[("I",)][0])
        with redirect_stderr(io.StringIO()) as err:
            cls.figs = figures.draw_figures(cls.dir, cls.drawn)
        cls.warnings = err.getvalue()
        figures.DPI = cls.dpi

    @classmethod
    def tearDownClass(cls):
        for fig in cls.drawn.values():
            plt.close(fig)
        shutil.rmtree(cls.dir, ignore_errors=True)

    def test_every_figure_drawn_and_saved(self):
        names = [fn for fn, _ in self.figs]
        self.assertEqual(names, ["fig2_transient.png", "fig2b_transient_reference.png", "fig3_k_sigma.png",
                                 "fig4_nu_Z.png", "fig5_sigma_split.png", "fig6_collapse.png", "fig7_k_direct.png"])
        for fn in names:
            self.assertGreater(os.path.getsize(os.path.join(self.dir, fn)), 5000, fn)
        self.assertEqual(self.warnings, "")  # save() found nothing clipped or crowded

    def test_panel_letters(self):
        for fn, fig in self.drawn.items():
            axes = [ax for ax in fig.axes if ax.get_visible()]
            letters = [t.get_text() for ax in axes for t in ax.texts if t.get_fontweight() == "bold"]
            self.assertEqual(letters, list("abcdefghij"[:len(axes)]), fn)

    def test_no_new_titles(self):
        for fn, fig in self.drawn.items():
            titles = [fig._suptitle.get_text()] if fig._suptitle is not None else []
            titles += [ax.get_title(loc) for ax in fig.axes for loc in ("left", "center", "right")]
            self.assertFalse([t for t in titles if t.startswith("New")], fn)
        self.assertFalse([c for _, c in self.figs if c.startswith("New")])

    def test_error_bars_where_standard_errors_exist(self):
        """fig3..5 and fig7 show steady means: every data series is an
        errorbar container with 2 SE bars."""
        for fn in ("fig3_k_sigma.png", "fig4_nu_Z.png", "fig5_sigma_split.png", "fig7_k_direct.png"):
            fig = self.drawn[fn]
            containers = [c for ax in fig.axes for c in ax.containers if isinstance(c, ErrorbarContainer)]
            self.assertTrue(containers, fn)
            self.assertTrue(all(c.has_yerr for c in containers), fn)
        # panel a of fig3: k1 along the mu series at kappa 1e-3, bars of 2 SE
        ax = self.drawn["fig3_k_sigma.png"].axes[0]
        c = [c for c in ax.containers if c.get_label() == "$k_1$"][0]
        mu_runs = sorted((r for r in self.runs if r["kappa"] == 1e-3 and r["I"] == 0.1), key=lambda r: r["mu"])
        half = [(s[1][1] - s[0][1]) / 2 for s in c.lines[2][0].get_segments()]
        np.testing.assert_allclose(half, [2 * r["st"]["k1"]["se"] for r in mu_runs], rtol=1e-12)

    def test_nothing_outside_the_figure(self):
        for fn, fig in self.drawn.items():
            self.assertEqual(style.clipped_labels(fig), [], fn)
            self.assertEqual(style.overlapping_ticklabels(fig, drawn=True), [], fn)

    def test_legends_do_not_cover_data(self):
        for fn, fig in self.drawn.items():
            fig.canvas.draw()
            r = fig.canvas.get_renderer()
            self.assertEqual([i for i, ax in enumerate(fig.axes) if style.legend_covers_data(ax, r)], [], fn)

    def test_log_axes_readable(self):
        """The kappa and I panels (log x) label at least three ticks."""
        fig = self.drawn["fig3_k_sigma.png"]
        for ax in fig.axes[1:3]:
            self.assertEqual(ax.get_xscale(), "log")
            self.assertGreaterEqual(len(style.labelled_ticks(ax, "x")), 3)

    def test_journal_width(self):
        for fn, fig in self.drawn.items():
            self.assertAlmostEqual(fig.get_figwidth(), style.TWO_COLUMN, msg=fn)

    def test_figdata_round_trip(self):
        runs, ref = figures.read_runs(os.path.join(self.dir, "figdata", "runs.csv"))
        self.assertEqual(ref, self.ref)
        mine = {r["name"]: r for r in self.runs}
        self.assertEqual(sorted(r["name"] for r in runs), sorted(mine))
        for r in runs:
            for k in figures.RUN_KEYS:
                self.assertEqual(r["st"][k]["mean"], mine[r["name"]]["st"][k]["mean"])  # bit for bit
                self.assertEqual(r["st"][k]["se"], mine[r["name"]]["st"][k]["se"])
        meta, S = figures.read_transient(os.path.join(self.dir, "figdata", "fig2_transient.csv"))
        self.assertEqual(meta["name"], "I_0.01")
        src = [r for r in self.runs if r["name"] == "I_0.01"][0]
        np.testing.assert_array_equal(S["kinetic_energy"], src["series"]["kinetic_energy"])

    def test_redraw_from_the_csvs_alone(self):
        """The command line redraws every PNG from a copied figdata folder."""
        other = tempfile.mkdtemp(prefix="granheat_redraw_")
        self.addCleanup(shutil.rmtree, other, True)
        shutil.copytree(os.path.join(self.dir, "figdata"), os.path.join(other, "figdata"))
        with redirect_stderr(io.StringIO()), redirect_stdout_null():
            self.assertEqual(figures.main([other]), 0)
        self.assertEqual(sorted(f for f in os.listdir(other) if f.endswith(".png")),
                         sorted(fn for fn, _ in self.figs))
        with redirect_stderr(io.StringIO()) as err:
            self.assertEqual(figures.main([os.path.join(other, "missing")]), 2)
        self.assertIn("runs.csv", err.getvalue())

    def test_missing_quantities_leave_gaps(self):
        """A run without a quantity (k_direct not measured) is written as an
        empty cell and read back without it."""
        rng = np.random.default_rng(9)
        r = synthetic_run(rng, 0.4, 1e-3, 0.1, "no_kd")
        for k in ("kd1", "kd2"):
            del r["st"][k]
        d = tempfile.mkdtemp(prefix="granheat_gap_")
        self.addCleanup(shutil.rmtree, d, True)
        figures.write_figdata(d, [r], r, self.ref, {"total": {}, "n": {}})
        runs, _ = figures.read_runs(os.path.join(d, "figdata", "runs.csv"))
        self.assertNotIn("kd1", runs[0]["st"])
        self.assertTrue(math.isfinite(runs[0]["st"]["k1"]["mean"]))


class redirect_stdout_null:
    def __enter__(self):
        self._old, sys.stdout = sys.stdout, io.StringIO()

    def __exit__(self, *exc):
        sys.stdout = self._old


if __name__ == "__main__":
    unittest.main()
