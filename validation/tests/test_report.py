"""Unit tests of the validation report's numerics (granheat_report):

    /usr/bin/python3 -m unittest discover -s validation/tests -v

recount (k-d tree with Lees-Edwards images = brute force), steady network
solve (heat balance, a series chain by hand, a dense reference), statistics
(autocorrelation time of AR(1) series)."""
import math
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from granheat_report.network import steady_field, steady_network_k  # noqa: E402
from granheat_report.recount import nearest_image, recount_contacts, recount_contacts_brute  # noqa: E402
from granheat_report.stats import steady_stats  # noqa: E402


def sheared_packing(rng, n=600, L=(9.0, 8.0, 7.0), off=2.7, phi=0.62):
    """Random polydisperse grains in a cell L with Lees-Edwards offset off,
    at a solid fraction that gives many overlaps, plus pairs placed to touch
    only through the sheared y boundary."""
    Lx, Ly, Lz = L
    d = rng.uniform(0.8, 1.2, n)
    d *= (phi * Lx * Ly * Lz / (np.pi / 6 * np.sum(d ** 3))) ** (1 / 3)
    x = rng.random((n, 3)) * L
    # 20 pairs across the y boundary: a just below the top, b just above the
    # bottom; through +y the image of b is at (x_b + off, y_b + Ly), placed to
    # overlap a, so only the Lees-Edwards image of b touches a
    for q in range(20):
        a, b = 2 * q, 2 * q + 1
        gap = 0.9 * 0.5 * (d[a] + d[b])
        x[a] = (rng.random() * Lx, Ly - 0.3, rng.random() * Lz)
        x[b] = ((x[a, 0] + 0.3 * gap - off) % Lx, x[a, 1] + math.sqrt(1 - 0.3 ** 2) * gap - Ly, x[a, 2])
    return x, d, Lx, Ly, Lz, off


class TestRecount(unittest.TestCase):
    def test_kdtree_equals_brute_force(self):
        rng = np.random.default_rng(7)
        for off in (2.7, -3.1, 0.0, 12.4):
            x, d, Lx, Ly, Lz, off = sheared_packing(rng, off=off)
            brute, bb = recount_contacts_brute(x, d, Lx, Ly, Lz, off)
            fast, bf = recount_contacts(x, d, Lx, Ly, Lz, off)
            self.assertGreater(len(brute), 500)
            self.assertEqual(fast, brute)  # same set, same order
            np.testing.assert_array_equal(bf, bb)  # same branch vectors, bit for bit
            # contacts across the y boundary: the Lees-Edwards shift was needed
            pa = np.array(brute)
            raw = x[pa[:, 1]] - x[pa[:, 0]]
            across = np.abs(raw[:, 1]) > Ly / 2
            self.assertGreaterEqual(int(across.sum()), 20)
            self.assertTrue({(2 * q, 2 * q + 1) for q in range(20)} <= set(brute))

    def test_shear_offset_matters(self):
        """The placed pairs touch through the sheared boundary only: with the
        offset ignored they are no contacts."""
        x, d, Lx, Ly, Lz, off = sheared_packing(np.random.default_rng(3), off=2.7)
        with_le = set(recount_contacts(x, d, Lx, Ly, Lz, off)[0])
        without = set(recount_contacts(x, d, Lx, Ly, Lz, 0.0)[0])
        placed = {(2 * q, 2 * q + 1) for q in range(20)}
        self.assertTrue(placed <= with_le)
        self.assertFalse(placed & without)

    def test_unwrapped_positions(self):
        """Positions moved by Lees-Edwards lattice vectors give the same
        contacts (the recount wraps them itself)."""
        rng = np.random.default_rng(11)
        x, d, Lx, Ly, Lz, off = sheared_packing(rng)
        ref, rb = recount_contacts(x, d, Lx, Ly, Lz, off)
        ny = rng.integers(-2, 3, len(d))
        nx = rng.integers(-2, 3, len(d))
        nz = rng.integers(-2, 3, len(d))
        moved = x + np.stack([ny * off + nx * Lx, ny * Ly, nz * Lz], axis=1)
        got, gb = recount_contacts(moved, d, Lx, Ly, Lz, off)
        self.assertEqual(got, ref)
        np.testing.assert_allclose(gb, rb, atol=1e-9)

    def test_nearest_image_convention(self):
        """Crossing the cell in +y shifts x by +offset (README)."""
        dx = nearest_image(np.array([[2.0 + 0.1, 7.9, 0.0]]), 9.0, 8.0, 7.0, 2.0)
        np.testing.assert_allclose(dx, [[0.1, -0.1, 0.0]], atol=1e-12)


def chain(H, l=1.0):
    """Grains 0..n-1 at x = i l in a periodic cell of length n l: a ring of
    contacts (i, i + 1), the last one through the x boundary."""
    n = len(H)
    pairs = np.array([(i, (i + 1) % n) if i + 1 < n else (0, n - 1) for i in range(n)], dtype=np.int64)
    branch = np.array([[l, 0.0, 0.0] if i + 1 < n else [-l, 0.0, 0.0] for i in range(n)])
    return n, pairs, branch, np.asarray(H, dtype=float)


class TestNetwork(unittest.TestCase):
    def test_series_chain(self):
        """Conductances 1, 2, 4, 4 in series around a ring of length 4: the
        same flow q0 = Lx / sum(1/H) = 2 through every contact, k_xx =
        q0 Lx / V = 2 (k_sum = sum H l^2 / V = 2.75), nothing along y, z."""
        n, pairs, branch, H = chain([1.0, 2.0, 4.0, 4.0])
        V = 4.0 * 1.0 * 1.0
        k, info = steady_network_k(n, pairs, branch, H, V)
        expect = np.zeros((3, 3))
        expect[0, 0] = 2.0
        np.testing.assert_allclose(k, expect, atol=1e-12)
        theta, phi, ncomp = steady_field(n, pairs, branch, H)
        self.assertEqual(ncomp, 1)
        # temperature steps along the ring: q0 / H - l = 1, 0, -0.5 (and -0.5 back to grain 0)
        np.testing.assert_allclose(np.diff(theta[:, 0]), [1.0, 0.0, -0.5], atol=1e-12)
        np.testing.assert_allclose(np.abs(phi[:, 0]), 2.0, atol=1e-12)
        self.assertLess(info["residual"], 1e-12)

    def test_components_and_isolated_grains(self):
        """Two separate rings and an isolated grain: each ring conducts as in
        series, the grain without contacts changes nothing."""
        n1, p1, b1, H1 = chain([1.0, 2.0, 4.0, 4.0])
        n2, p2, b2, H2 = chain([3.0, 3.0, 3.0, 3.0])
        pairs = np.concatenate([p1, p2 + n1 + 1])  # grain n1 has no contact
        k, info = steady_network_k(n1 + n2 + 1, pairs, np.concatenate([b1, b2]), np.concatenate([H1, H2]), 4.0)
        self.assertEqual(info["components"], 3)
        # ring 1: q0 = 2; ring 2: q0 = 4 / (4/3) = 3; k_xx = (2 + 3) * 4 / V
        self.assertAlmostEqual(k[0, 0], 5.0, places=12)

    def random_network(self, rng, n=300):
        from scipy.spatial import cKDTree
        L = (n / 0.6 * np.pi / 6) ** (1 / 3)
        x = rng.random((n, 3)) * L
        pairs = cKDTree(x, boxsize=L).query_pairs(1.1, output_type="ndarray").astype(np.int64)
        branch = x[pairs[:, 1]] - x[pairs[:, 0]]
        branch -= L * np.round(branch / L)
        return n, pairs, branch, rng.uniform(0.1, 2.0, len(pairs)), L ** 3

    def test_heat_balance_random_network(self):
        """No net heat flow into any grain (checked contact by contact), a
        symmetric k and the Dirichlet bound G.k.G <= G.k_sum.G."""
        n, pairs, branch, H, V = self.random_network(np.random.default_rng(5))
        theta, phi, _ = steady_field(n, pairs, branch, H)
        net = np.zeros((n, 3))
        for c, (i, j) in enumerate(pairs):  # plain loop: independent of the solver's bincount
            net[i] += phi[c]
            net[j] -= phi[c]
        scale = np.abs(phi).max()
        self.assertLess(np.abs(net).max(), 1e-10 * scale)
        k, info = steady_network_k(n, pairs, branch, H, V)
        self.assertLess(info["residual"], 1e-11)
        np.testing.assert_allclose(k, k.T, atol=1e-10 * np.abs(k).max())
        ksum = np.einsum("c,ci,cj->ij", H, branch, branch) / V
        self.assertGreater(np.linalg.eigvalsh(ksum - 0.5 * (k + k.T)).min(), -1e-12)

    def test_matches_dense_solve(self):
        """The same k as a dense least-squares solve of L theta = b."""
        n, pairs, branch, H, V = self.random_network(np.random.default_rng(9), n=200)
        Ld = np.zeros((n, n))
        b = np.zeros((n, 3))
        for c, (i, j) in enumerate(pairs):
            Ld[i, i] += H[c]
            Ld[j, j] += H[c]
            Ld[i, j] -= H[c]
            Ld[j, i] -= H[c]
            b[i] += H[c] * branch[c]
            b[j] -= H[c] * branch[c]
        theta = np.linalg.lstsq(Ld, b, rcond=None)[0]
        phi = -H[:, None] * (branch + theta[pairs[:, 1]] - theta[pairs[:, 0]])
        k_dense = -np.einsum("cf,ci->if", phi, branch) / V
        k, _ = steady_network_k(n, pairs, branch, H, V)
        np.testing.assert_allclose(k, k_dense, rtol=0, atol=1e-9 * np.abs(k_dense).max())


def ar1(rng, phi, n, m=1):
    """m AR(1) series x_t = phi x_{t-1} + e_t of length n (stationary start)."""
    e = rng.standard_normal((m, n))
    x = np.empty((m, n))
    x[:, 0] = e[:, 0] / math.sqrt(1 - phi ** 2)
    for t in range(1, n):
        x[:, t] = phi * x[:, t - 1] + e[:, t]
    return x


class TestStats(unittest.TestCase):
    def test_ar1_autocorrelation_time(self):
        """tau_int = 1/2 + sum_t phi^t = (1 + phi) / (2 (1 - phi)): 4.5 for
        phi = 0.8, 0.5 for white noise; SE = sqrt(2 tau var / n)."""
        rng = np.random.default_rng(1)
        for phi, tol in ((0.8, 0.06), (0.5, 0.05), (0.0, 0.05)):
            x = ar1(rng, phi, 200_000)[0]
            s = steady_stats(x)
            tau = (1 + phi) / (2 * (1 - phi))
            self.assertAlmostEqual(s["tau"] / tau, 1.0, delta=tol, msg=f"phi {phi}")
            var = 1 / (1 - phi ** 2)
            self.assertAlmostEqual(s["se"] / math.sqrt(2 * tau * var / x.size), 1.0, delta=tol)

    def test_se_matches_spread_of_means(self):
        """Over 300 independent AR(1) runs of 2000 samples the SE predicts
        the scatter of the means (a naive SE would be 3x too small)."""
        x = ar1(np.random.default_rng(2), 0.8, 2000, 300)
        stats = [steady_stats(r) for r in x]
        spread = np.std([s["mean"] for s in stats])
        se = np.sqrt(np.mean([s["se"] ** 2 for s in stats]))
        self.assertAlmostEqual(se / spread, 1.0, delta=0.12)
        self.assertLess(np.sqrt(np.mean([s["std"] ** 2 for s in stats]) / 2000) / spread, 0.4)

    def test_edge_cases(self):
        self.assertEqual(steady_stats([])["n"], 0)
        s = steady_stats([1.0, math.nan, 1.0, 1.0])
        self.assertEqual((s["n"], s["mean"], s["se"], s["tau"]), (3, 1.0, 0.0, 0.5))
        self.assertTrue(math.isnan(steady_stats([2.0])["se"]))


if __name__ == "__main__":
    unittest.main()


class TestBinaryPath(unittest.TestCase):
    """The report names the binary relative to the checkout, never by a machine's absolute folders."""

    def test_binary_inside_the_checkout_is_relative(self):
        from granheat_report.writer import repository_relative
        root = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
        self.assertEqual(repository_relative(os.path.join(root, "build", "granheat")), os.path.join("build", "granheat"))

    def test_binary_elsewhere_is_named_by_its_file_name(self):
        from granheat_report.writer import repository_relative
        self.assertEqual(repository_relative("/opt/somewhere/bin/granheat"), "granheat")


class TestThermalLagSize(unittest.TestCase):
    """studies.text_thermal_lag_size: the lag is each run's k_direct / k_sum over the steady run's at the same N."""

    def rows(self, n, excess):
        base = {"N": n, "thermal.time_scale": 1.0, "ratio1_se": 0.001, "ratio2_se": 0.001, "loading.inertial_number": 0.1}
        steady = dict(base, **{"thermal.integrator": "steady", "ratio1_mean": 0.90, "ratio2_mean": 0.80})
        lagged = dict(base, **{"thermal.integrator": "explicit", "ratio1_mean": 0.90 * (1 + excess),
                               "ratio2_mean": 0.80 * (1 + 2 * excess)})
        return [steady, lagged]

    def test_lag_over_the_steady_run_of_the_same_size(self):
        from granheat_report import studies
        by_n = studies.size_lag(self.rows(1000, 0.02) + self.rows(4000, 0.01))
        lag = {n: [r for r in sel if "lag1_mean" in r][0] for n, sel in by_n.items()}
        self.assertAlmostEqual(lag[1000]["lag1_mean"], 1.02)
        self.assertAlmostEqual(lag[1000]["lag2_mean"], 1.04)
        self.assertAlmostEqual(lag[4000]["lag1_mean"], 1.01)
        self.assertFalse(any("lag1_mean" in r for sel in by_n.values() for r in sel
                             if r["thermal.integrator"] == "steady"))

    def test_size_sentence_reports_the_largest_change_with_n(self):
        from granheat_report import studies
        rows = self.rows(1000, 0.02) + self.rows(4000, 0.01)
        text = "\n".join(studies.text_thermal_lag_size(rows, pe_csv=os.devnull + ".absent"))
        self.assertIn("at most 2.00 points", text)  # minor: 4 % at N = 1000 against 2 % at N = 4000
