"""The granheat Python package on outputs of the built binary:

    PYTHONPATH=python GRANHEAT_BINARY=build/granheat /usr/bin/python3 -m unittest discover -s python/tests

open() (time series, snapshots, config), steady() against the batch
summary, read_summary(), the bad-file errors and the plotting helpers."""
import math
import os
import shutil
import unittest

import h5py
import numpy as np

from support import FRICTIONS, STEADY_FROM, scratch, sweep

import granheat  # noqa: E402 (support puts python/ on the path)


def close(a, b, rel):
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= rel * max(abs(a), abs(b)) or a == b


class TestOpen(unittest.TestCase):
    def setUp(self):
        self.dir, self.runs = sweep()

    def test_timeseries_are_named_arrays_with_the_rows_of_strain(self):
        with granheat.open(self.runs[0]) as run, h5py.File(self.runs[0], "r") as f:
            ts = run.timeseries
            rows = f["timeseries/strain"].shape[0]
            self.assertGreater(rows, 30)
            self.assertEqual(set(ts), set(f["timeseries"].keys()))
            self.assertEqual(ts["sigma"].shape, (rows, 3, 3))
            self.assertEqual(ts["q_cond"].shape, (rows, 3, 3))
            np.testing.assert_array_equal(ts["k_direct"], f["timeseries/k_direct"][()])
            np.testing.assert_array_equal(ts.column("k_direct_yy"), ts["k_direct"][:, 1, 1])
            np.testing.assert_array_equal(ts.column("q_adv_f2_x"), ts["q_adv"][:, 2, 0])
            np.testing.assert_array_equal(ts.Z, ts["Z"])
            with self.assertRaises(KeyError):
                ts.column("k_direct_yw")
            self.assertEqual(run.status, "complete")

    def test_datasets_and_root_attributes_name_their_units(self):
        with granheat.open(self.runs[0]) as run:
            self.assertEqual(run.about("kappa")[1], "dimensionless")
            self.assertEqual(run.about("timeseries/k_sum")[1], "conductivity (energy / (time length temperature))")
            name = run.snapshots.names[-1]
            description, units = run.about(f"snapshots/{name}/contacts/heat_flow")
            self.assertIn("heat flow", description)
            self.assertEqual(units, "energy / time")
            self.assertEqual(run.attrs["schema_version"], 1)
            with self.assertRaises(KeyError):
                run.about("timeseries")

    def test_config_is_the_resolved_config(self):
        for path, mu in zip(self.runs, FRICTIONS):
            with granheat.open(path) as run:
                self.assertEqual(run.config["material"]["friction"], mu)
                self.assertEqual(run.config["grains"]["count"], 60)
                self.assertEqual(run.target_stress, run.attrs["normal_stress"])

    def test_snapshots_with_contacts_read_on_access(self):
        with granheat.open(self.runs[1]) as run, h5py.File(self.runs[1], "r") as f:
            self.assertEqual(len(run.snapshots), len(f["snapshots"]))
            self.assertGreaterEqual(len(run.snapshots), 4)
            strains = run.snapshots.strains()
            self.assertTrue(np.all(np.diff(strains) > 0))
            last = run.snapshots[-1]
            name = sorted(f["snapshots"].keys())[-1]
            np.testing.assert_array_equal(last["positions"], f[f"snapshots/{name}/positions"][()])
            self.assertEqual(last["positions"].shape, (60, 3))
            c = last.contacts
            self.assertEqual(c["pairs"].shape[1], 2)
            self.assertTrue(np.all(c["pairs"][:, 0] < c["pairs"][:, 1]))
            self.assertEqual(c["normal_force"].shape, (c["pairs"].shape[0], 3))
            np.testing.assert_array_equal(last["contacts/contact_radius"], c["contact_radius"])
            self.assertAlmostEqual(last.attrs["Ly"], float(f[f"snapshots/{name}"].attrs["Ly"]))
            with self.assertRaises(KeyError):
                last["no_such_dataset"]

    def test_rows_a_killed_run_left_half_written_are_cut(self):
        """A run killed in the middle of a row leaves datasets one row longer
        than strain: the time series stop at strain's rows."""
        d = scratch()
        path = os.path.join(d, "killed.h5")
        shutil.copy(self.runs[0], path)
        with h5py.File(path, "r+") as f:
            rows = f["timeseries/strain"].shape[0]
            f["timeseries/strain"].resize((rows - 1,))
        with granheat.open(path) as run:
            self.assertEqual(run.timeseries["sigma"].shape[0], rows - 1)
            self.assertEqual(run.timeseries["Z"].shape[0], rows - 1)


class TestSteady(unittest.TestCase):
    def setUp(self):
        self.dir, self.runs = sweep()

    def test_agrees_with_the_batch_summary_to_1e_12(self):
        s = granheat.read_summary(self.dir)
        self.assertEqual(s.path, os.path.join(self.dir, "summary.h5"))
        self.assertEqual(len(s), 2)
        compared = 0
        for path in self.runs:
            name = os.path.splitext(os.path.basename(path))[0]
            r = s.runs.index(name)
            with granheat.open(path) as run:
                mine = run.steady(from_strain=STEADY_FROM)
            self.assertEqual(set(mine), set(s.mean))
            for col, st in mine.items():
                self.assertEqual(st.samples, s.steady_samples[r])
                self.assertTrue(close(st.mean, s.mean[col][r], 1e-12), (name, col, st.mean, s.mean[col][r]))
                self.assertTrue(close(st.stderr, s.stderr[col][r], 1e-12), (name, col, st.stderr, s.stderr[col][r]))
                compared += 1
        self.assertGreater(compared, 200)
        for col in ("external_work_rate", "heat_generated_rate"):
            self.assertIn(col, s.mean)
            self.assertTrue(np.all(np.isfinite(s.mean[col])), col)
            self.assertTrue(np.all(np.isfinite(s.stderr[col])), col)
        for cumulative in granheat.CUMULATIVE:
            self.assertNotIn(cumulative, s.mean)

    def test_cumulative_columns_are_their_rate_over_the_window(self):
        """The shear at a constant rate does work at a steady rate: the
        summary's rate is the slope of the time series over the window."""
        s = granheat.read_summary(self.dir)
        for path in self.runs:
            r = s.runs.index(os.path.splitext(os.path.basename(path))[0])
            with granheat.open(path) as run:
                ts = run.timeseries
                sel = ts["strain"] >= STEADY_FROM
                t = ts["time"][sel]
                for name in granheat.CUMULATIVE:
                    x = ts[name][sel]
                    rate = s.mean[f"{name}_rate"][r]
                    self.assertTrue(close(rate, (x[-1] - x[0]) / (t[-1] - t[0]), 1e-12), (name, rate))
                    self.assertGreater(rate, 0, name)
                    # a straight-line fit over the window agrees to its curvature
                    self.assertAlmostEqual(np.polyfit(t, x, 1)[0] / rate, 1.0, delta=0.1)
                    self.assertLess(s.stderr[f"{name}_rate"][r], 0.2 * rate, name)

    def test_agrees_with_summary_csv_to_its_ten_digits(self):
        d = scratch()
        shutil.copy(os.path.join(self.dir, "summary.csv"), d)
        csv = granheat.read_summary(d)
        self.assertTrue(csv.path.endswith("summary.csv"))
        for path in self.runs:
            name = os.path.splitext(os.path.basename(path))[0]
            row = csv.row(name)
            self.assertEqual(row["status"], "complete")
            with granheat.open(path) as run:
                for col, st in run.steady(from_strain=STEADY_FROM).items():
                    self.assertTrue(close(st.mean, row[f"{col}_mean"], 1e-9), (col, st.mean, row[f"{col}_mean"]))
                    self.assertTrue(close(st.stderr, row[f"{col}_stderr"], 1e-9), col)

    def test_default_window_is_the_second_half_of_the_strain(self):
        with granheat.open(self.runs[0]) as run:
            half = 0.5 * run.config["loading"]["strain"]
            self.assertEqual(run.steady()["k1"], run.steady(from_strain=half)["k1"])
            self.assertNotEqual(run.steady(from_strain=0.0)["k1"], run.steady()["k1"])

    def test_rate_of_a_linear_series_is_its_slope(self):
        t = np.linspace(2.0, 5.0, 31)
        r = granheat.steady_rate(t, 3.0 + 0.25 * t)
        self.assertEqual(r.samples, 31)
        self.assertAlmostEqual(r.mean, 0.25, places=14)
        self.assertLess(r.stderr, 1e-12)
        self.assertTrue(math.isnan(granheat.steady_rate([1.0], [2.0]).mean))

    def test_estimator(self):
        # uncorrelated-looking short series: tau_int clamps at 1/2, stderr = std / sqrt(n)
        s = granheat.steady_statistics([1.0, 2.0, 3.0, 4.0])
        self.assertEqual((s.samples, s.mean, s.tau_int), (4, 2.5, 0.5))
        self.assertAlmostEqual(s.stderr, math.sqrt(1.25 / 4), places=15)
        self.assertEqual(granheat.steady_statistics([3.0, 3.0, 3.0]).stderr, 0.0)
        self.assertTrue(math.isnan(granheat.steady_statistics([3.0]).stderr))
        self.assertTrue(math.isnan(granheat.steady_statistics([]).mean))
        # AR(1) with phi = 0.8: tau_int = (1 + phi) / (2 (1 - phi)) = 4.5
        rng = np.random.default_rng(3)
        x = np.zeros(40000)
        for t in range(1, x.size):
            x[t] = 0.8 * x[t - 1] + rng.standard_normal()
        self.assertAlmostEqual(granheat.steady_statistics(x).tau_int, 4.5, delta=0.5)


class TestReadSummary(unittest.TestCase):
    def test_rows_parameters_and_status(self):
        d, _ = sweep()
        s = granheat.read_summary(d)
        np.testing.assert_array_equal(s.parameters["material.friction"], FRICTIONS)
        self.assertEqual(s.parameters_text["material.friction"], [str(m) for m in FRICTIONS])
        self.assertEqual(s.status, ["complete", "complete"])
        row = s.row(s.runs[1])
        self.assertEqual(row["material.friction"], "0.4")
        self.assertEqual(row["k1_mean"], s.mean["k1"][1])
        with self.assertRaises(KeyError):
            s.row("no_such_run")

    def test_missing_summary_names_the_directory(self):
        d = scratch()
        with self.assertRaises(granheat.GranheatFileError) as e:
            granheat.read_summary(d)
        self.assertIn(d, str(e.exception))
        self.assertIn("no summary.h5 or summary.csv", str(e.exception))
        with self.assertRaises(granheat.GranheatFileError) as e:
            granheat.read_summary(os.path.join(d, "absent"))
        self.assertIn("no such directory", str(e.exception))

    def test_a_run_output_is_not_a_summary(self):
        d = scratch()
        _, runs = sweep()
        shutil.copy(runs[0], os.path.join(d, "summary.h5"))
        with self.assertRaises(granheat.GranheatFileError) as e:
            granheat.read_summary(d)
        self.assertIn("not a granheat batch summary", str(e.exception))


class TestBadFiles(unittest.TestCase):
    def check(self, path, reason):
        with self.assertRaises(granheat.GranheatFileError) as e:
            granheat.open(path)
        self.assertIsInstance(e.exception, OSError)
        self.assertIn(f"'{path}'", str(e.exception))
        self.assertIn(reason, e.exception.reason)
        self.assertEqual(e.exception.path, path)

    def test_missing_file(self):
        self.check(os.path.join(scratch(), "absent.h5"), "no such file")

    def test_not_hdf5(self):
        path = os.path.join(scratch(), "config.toml")
        with open(path, "w") as f:
            f.write("[grains]\ncount = 10\n")
        self.check(path, "not an HDF5 file")

    def test_truncated(self):
        _, runs = sweep()
        path = os.path.join(scratch(), "cut.h5")
        with open(runs[0], "rb") as src, open(path, "wb") as dst:
            dst.write(src.read(os.path.getsize(runs[0]) // 2))
        self.check(path, "truncated HDF5 file")

    def test_hdf5_from_another_program(self):
        path = os.path.join(scratch(), "other.h5")
        with h5py.File(path, "w") as f:
            f["timeseries/strain"] = np.arange(3.0)
        self.check(path, "not a granheat output")

    def test_a_directory(self):
        self.check(scratch(), "not a regular file")


class TestPlot(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        import matplotlib
        matplotlib.use("Agg")

    def test_timeseries_panel(self):
        from granheat import plot
        _, runs = sweep()
        with granheat.open(runs[0]) as run:
            fig = plot.timeseries_panel(run, steady_from=STEADY_FROM)
            n = run.timeseries["strain"].size
        axes = fig.get_axes()
        self.assertEqual(len(axes), 4)
        self.assertEqual([len(ax.get_lines()) for ax in axes], [4 + 1, 3 + 1, 1 + 1, 2 + 1])
        self.assertEqual(axes[0].get_lines()[0].get_xdata().size, n)
        self.assertEqual([ax.texts[0].get_text() for ax in axes], ["a", "b", "c", "d"])
        from granheat import style
        self.assertEqual(style.clipped_labels(fig), [])
        self.assertFalse(any(style.legend_covers_data(ax) for ax in axes))
        self.assertAlmostEqual(fig.get_figwidth(), style.TWO_COLUMN)
        out = os.path.join(scratch(), "panel.png")
        fig.savefig(out)
        self.assertGreater(os.path.getsize(out), 10000)

    def test_k_ellipse_axes_and_angle(self):
        import matplotlib.pyplot as plt
        from granheat import plot
        fig, ax = plt.subplots()
        e = plot.k_ellipse(ax, np.diag([2.0, 1.0, 0.5]))
        self.assertEqual((e.width, e.height, e.angle), (4.0, 2.0, 0.0))
        # major axis along (1, -1): 45 degrees clockwise from x, as granheat's beta
        k = np.array([[1.5, -0.5, 0], [-0.5, 1.5, 0], [0, 0, 1]])
        k1, k2, beta = plot.shear_plane(k)
        self.assertAlmostEqual(float(beta), 45.0)
        e = plot.k_ellipse(ax, k, center=(1.0, 1.0), scale=0.5)
        self.assertAlmostEqual(e.width, 2.0)
        self.assertAlmostEqual(e.height, 1.0)
        self.assertAlmostEqual(e.angle, -45.0)
        plt.close(fig)

    def test_shear_plane_matches_the_output_beta(self):
        from granheat import plot
        _, runs = sweep()
        with granheat.open(runs[0]) as run:
            ts = run.timeseries
            k1, k2, beta = plot.shear_plane(ts["k_sum"])
            np.testing.assert_allclose(k1, ts["k1"], rtol=1e-9)
            np.testing.assert_allclose(k2, ts["k2"], rtol=1e-9)
            np.testing.assert_allclose(beta, ts["beta_k"], atol=1e-7)


if __name__ == "__main__":
    unittest.main()
