"""The README's Python quick start (between the quick-start-python markers)
runs as written on a granheat output named granheat.h5, and the scripts
that read outputs through the package still work."""
import os
import re
import subprocess
import sys
import unittest

from support import SOURCE_DIR, STEADY_FROM, scratch, single_gradient_run, sweep

import granheat  # noqa: E402 (support puts python/ on the path)


def readme_snippet():
    with open(os.path.join(SOURCE_DIR, "README.md")) as f:
        text = f.read()
    m = re.search(r"<!-- quick-start-python[^>]*-->\s*```python\n(.*?)```\s*<!-- end quick-start-python -->", text,
                  re.S)
    if not m:
        raise AssertionError("README.md: no ```python block between the quick-start-python markers")
    return m.group(1)


def env():
    e = dict(os.environ, MPLBACKEND="Agg")
    e["PYTHONPATH"] = os.path.join(SOURCE_DIR, "python") + os.pathsep + e.get("PYTHONPATH", "")
    return e


class TestReadme(unittest.TestCase):
    def test_quick_start_snippet_runs(self):
        code = readme_snippet()
        self.assertIn("granheat.open(\"granheat.h5\")", code)
        _, runs = sweep()
        d = scratch()
        os.symlink(runs[0], os.path.join(d, "granheat.h5"))
        done = subprocess.run([sys.executable, "-c", code], cwd=d, env=env(), capture_output=True, text=True,
                              timeout=120)
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertGreater(os.path.getsize(os.path.join(d, "k_yy.png")), 5000)


class TestScripts(unittest.TestCase):
    def test_steady_state_script(self):
        _, runs = sweep()
        script = os.path.join(SOURCE_DIR, "scripts", "steady_state.py")
        done = subprocess.run([sys.executable, script, runs[0], "--from", str(STEADY_FROM)], env=env(),
                              capture_output=True, text=True, timeout=60)
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("rows from strain 0.2", done.stdout)
        self.assertRegex(done.stdout, r"k_direct1/k1 +mean +0\.\d+")
        bad = subprocess.run([sys.executable, script, os.path.join(scratch(), "absent.h5")], env=env(),
                             capture_output=True, text=True, timeout=60)
        self.assertEqual(bad.returncode, 1)
        self.assertIn("absent.h5': no such file", bad.stderr)

    def test_steady_state_script_refuses_a_window_after_the_run(self):
        _, runs = sweep()
        script = os.path.join(SOURCE_DIR, "scripts", "steady_state.py")
        done = subprocess.run([sys.executable, script, runs[0], "--from", "3"], env=env(), capture_output=True,
                              text=True, timeout=60)
        self.assertEqual(done.returncode, 1, done.stdout)
        with granheat.open(runs[0]) as run:
            last = run.timeseries["strain"][-1]
        self.assertAlmostEqual(last, 0.4, delta=0.01)
        self.assertIn(f"no steady rows after strain 3 (the run ends at strain {last:g})", done.stderr)
        self.assertNotIn("nan", done.stdout)

    def test_steady_state_script_reports_the_single_gradient_k_direct(self):
        path = single_gradient_run()
        script = os.path.join(SOURCE_DIR, "scripts", "steady_state.py")
        done = subprocess.run([sys.executable, script, path, "--from", str(STEADY_FROM)], env=env(),
                              capture_output=True, text=True, timeout=60)
        self.assertEqual(done.returncode, 0, done.stderr)
        with granheat.open(path) as run:
            ts = run.timeseries
            k = ts["k_along_gradient"][ts["strain"] >= STEADY_FROM, 0]
        self.assertNotIn("k_direct", ts)
        m = re.search(r"^k_direct_G +mean +(\S+)", done.stdout, re.MULTILINE)
        self.assertIsNotNone(m, done.stdout)
        self.assertAlmostEqual(float(m.group(1)), k.mean(), delta=1e-5 * abs(k.mean()))
        self.assertGreater(k.mean(), 0)
        self.assertRegex(done.stdout, r"k_direct_G/k_sum_G +mean +\d")


if __name__ == "__main__":
    unittest.main()
