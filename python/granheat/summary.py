"""The summary of a `granheat batch` sweep (OUTPUT_DIR/summary.h5, full
precision; summary.csv, 10 significant digits, when the .h5 is absent)."""
import csv
import math
import os

import numpy as np

from .errors import GranheatFileError
from .output import open_hdf5


class Summary:
    """One row per run of the sweep. runs, status: lists of str;
    parameters: swept key -> values (float array; parameters_text the
    values as written); steady_samples: int array; mean, stderr: column
    name ('sigma_xy', 'k_direct_yy', ...) -> float array (NaN where a run
    has no value)."""

    def __init__(self, path, runs, status, parameters, parameters_text, steady_samples, mean, stderr):
        self.path = path
        self.runs = runs
        self.status = status
        self.parameters = parameters
        self.parameters_text = parameters_text
        self.steady_samples = steady_samples
        self.mean = mean
        self.stderr = stderr

    def __len__(self):
        return len(self.runs)

    def row(self, run):
        """One run by name: dict with status, the swept values, steady_samples
        and every <column>_mean / <column>_stderr (floats)."""
        try:
            r = self.runs.index(run)
        except ValueError:
            raise KeyError(f"'{self.path}': no run '{run}'") from None
        out = {"run": run, "status": self.status[r], "steady_samples": int(self.steady_samples[r])}
        for k, v in self.parameters_text.items():
            out[k] = v[r]
        for c in self.mean:
            out[f"{c}_mean"] = float(self.mean[c][r])
            out[f"{c}_stderr"] = float(self.stderr[c][r])
        return out


def _lines(v):
    v = v.decode() if isinstance(v, bytes) else str(v)
    return v.split("\n") if v else []


def _from_h5(path):
    with open_hdf5(path, "granheat batch summary") as f:
        if "runs" not in f.attrs or "steady_samples" not in f:
            raise GranheatFileError(path, "an HDF5 file but not a granheat batch summary "
                                    "(no root attribute 'runs' or dataset 'steady_samples')")
        runs = _lines(f.attrs["runs"])
        status = _lines(f.attrs.get("status", ""))
        params, text = {}, {}
        for k, d in (f["parameters"].items() if "parameters" in f else []):
            params[k] = d[()].astype(float)
            text[k] = _lines(d.attrs.get("values_text", ""))
        mean = {k: d[()].astype(float) for k, d in f["mean"].items()} if "mean" in f else {}
        err = {k: d[()].astype(float) for k, d in f["stderr"].items()} if "stderr" in f else {}
        samples = f["steady_samples"][()].astype(int)
    return Summary(path, runs, status, params, text, samples, mean, err)


def _number(s):
    return float(s) if s not in ("", None) else math.nan


def _from_csv(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise GranheatFileError(path, "empty file, not a granheat batch summary") from None
        rows = list(reader)
    if header[:2] != ["run", "status"] or "steady_samples" not in header:
        raise GranheatFileError(path, "not a granheat batch summary (header must start with run,status and "
                                "have steady_samples)")
    ns = header.index("steady_samples")
    swept = header[2:ns]
    cols = [h[:-len("_mean")] for h in header[ns + 1::2]]
    runs = [r[0] for r in rows]
    status = [r[1] for r in rows]
    text = {k: [r[2 + i] for r in rows] for i, k in enumerate(swept)}
    params = {k: np.array([_number(v) for v in vs]) for k, vs in text.items()}
    samples = np.array([int(r[ns]) for r in rows], dtype=int)
    mean = {c: np.array([_number(r[ns + 1 + 2 * i]) for r in rows]) for i, c in enumerate(cols)}
    err = {c: np.array([_number(r[ns + 2 + 2 * i]) for r in rows]) for i, c in enumerate(cols)}
    return Summary(path, runs, status, params, text, samples, mean, err)


def read_summary(directory):
    """The batch summary in directory (summary.h5, else summary.csv)."""
    directory = os.fspath(directory)
    h5 = os.path.join(directory, "summary.h5")
    if os.path.exists(h5):
        return _from_h5(h5)
    c = os.path.join(directory, "summary.csv")
    if os.path.exists(c):
        return _from_csv(c)
    if not os.path.isdir(directory):
        raise GranheatFileError(directory, "no such directory")
    raise GranheatFileError(directory, "no summary.h5 or summary.csv (run `granheat batch SWEEP.toml` "
                            "or `granheat batch SWEEP.toml --summary-only`)")
