#!/usr/bin/python3
"""Steady-state means of a granheat output: python3 scripts/steady_state.py OUT.h5 [--from STRAIN]

Exits 1, with the reason on stderr, on a file it cannot read or a run that ends before --from."""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import granheat  # noqa: E402

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("file")
p.add_argument("--from", dest="start", type=float, default=3.0, help="steady window start strain")
a = p.parse_args()
try:
    run = granheat.open(a.file)
except granheat.GranheatFileError as e:
    sys.exit(f"steady_state.py: {e}")
with run:
    ts = run.timeseries
    try:
        sel = granheat.steady_rows(ts["strain"], a.start)
    except granheat.NoSteadyRowsError as e:
        sys.exit(f"steady_state.py: {e}")
    print(f"{sel.size} rows from strain {a.start}")
    gradient = run.config.get("thermal", {}).get("gradient")
    for name, x in granheat.report_quantities(ts, run.target_stress, gradient).items():
        x = np.asarray(x)[sel]
        print(f"{name:18s} mean {x.mean(): .6g}  std {x.std(): .4g}")
