"""Small granheat outputs for the package's tests, made once per test
process by the built binary (GRANHEAT_BINARY, set by ctest; else the
checkout's build/granheat): a two-run batch sweep in a temporary directory,
whose run outputs also serve as single-run outputs."""
import atexit
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

SOURCE_DIR = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
sys.path.insert(0, os.path.join(SOURCE_DIR, "python"))

STEADY_FROM = 0.2
FRICTIONS = (0.2, 0.4)
SWEEP = f"""base = "{os.path.join(SOURCE_DIR, "configs", "default.toml")}"
output_dir = "sweep"
steady_from_strain = {STEADY_FROM}
[set]
"grains.count" = 60
"loading.strain" = 0.4
"output.every_strain" = 0.01
"output.snapshot_every_strain" = 0.1
"preparation.compression_time" = 200
"preparation.relax_time" = 20
[sweep]
"material.friction" = [{", ".join(str(m) for m in FRICTIONS)}]
"""

_made = {}


def binary():
    given = os.environ.get("GRANHEAT_BINARY")
    exe = given or os.path.join(SOURCE_DIR, "build", "granheat")
    if not os.access(exe, os.X_OK):
        if given:  # ctest names the build's binary: it must be there
            raise RuntimeError(f"GRANHEAT_BINARY='{given}' is not an executable")
        raise unittest.SkipTest(f"no granheat binary at '{exe}' (set GRANHEAT_BINARY)")
    return exe


def sweep():
    """(directory of the batch's outputs, [run output paths])."""
    if "dir" not in _made:
        tmp = tempfile.mkdtemp(prefix="granheat_py_")
        atexit.register(shutil.rmtree, tmp, True)
        with open(os.path.join(tmp, "sweep.toml"), "w") as f:
            f.write(SWEEP)
        done = subprocess.run([binary(), "batch", "sweep.toml", "--jobs", "2"], cwd=tmp, capture_output=True,
                              text=True, timeout=120)
        if done.returncode != 0:
            raise RuntimeError(f"granheat batch failed ({done.returncode}):\n{done.stderr}")
        out = os.path.join(tmp, "sweep")
        _made["dir"] = out
        _made["runs"] = sorted(os.path.join(out, f) for f in os.listdir(out)
                               if f.endswith(".h5") and f != "summary.h5")
        _made["tmp"] = tmp
    return _made["dir"], _made["runs"]


def single_gradient_run():
    """A run of the sweep's size with one imposed gradient (thermal.gradient
    = [0, 1, 0], no tensor mode): its output path."""
    if "single" not in _made:
        d = scratch()
        out = os.path.join(d, "single.h5")
        sets = ["grains.count=60", "loading.strain=0.4", "output.every_strain=0.01", "output.snapshot_every_strain=0",
                "preparation.compression_time=200", "preparation.relax_time=20", "thermal.measure_tensor=false",
                "thermal.gradient=[0, 1, 0]", f'output.file="{out}"']
        args = [binary(), "run", os.path.join(SOURCE_DIR, "configs", "default.toml")]
        for s in sets:
            args += ["--set", s]
        done = subprocess.run(args, cwd=d, capture_output=True, text=True, timeout=120)
        if done.returncode != 0:
            raise RuntimeError(f"granheat run failed ({done.returncode}):\n{done.stderr}")
        _made["single"] = out
    return _made["single"]


def scratch():
    """A fresh directory removed at exit."""
    d = tempfile.mkdtemp(prefix="granheat_py_")
    atexit.register(shutil.rmtree, d, True)
    return d
