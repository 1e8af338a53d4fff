#!/usr/bin/python3
"""Steady-state means of a granheat output: python3 scripts/steady_state.py OUT.h5 [--from STRAIN]"""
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
    target = run.target_stress
    sel = ts["strain"] >= a.start
    print(f"{sel.sum()} rows from strain {a.start}")

    def stat(name, x):
        x = np.asarray(x)[sel]
        print(f"{name:18s} mean {x.mean(): .6g}  std {x.std(): .4g}")

    stat("sigma_yy/target", ts["sigma"][:, 1, 1] / target)
    stat("sigma_xy/target", ts["sigma"][:, 0, 1] / target)
    stat("sigma_kin_yy/tgt", ts["sigma_kin"][:, 1, 1] / target)
    stat("sigma_t_xy/sig_xy", ts["sigma_t"][:, 0, 1] / ts["sigma"][:, 0, 1])
    stat("sigma_t_yy/sig_yy", ts["sigma_t"][:, 1, 1] / ts["sigma"][:, 1, 1])
    for k in ["beta_k", "beta_sigma", "beta_sigma_n", "Z", "Z_nonrattler", "nu", "k1", "k2", "sigma1", "sigma2"]:
        stat(k, ts[k])
    stat("k_yy", ts["k_sum"][:, 1, 1])
    stat("k_zz", ts["k_sum"][:, 2, 2])
    stat("mu_eff", -ts["sigma"][:, 0, 1] / ts["sigma"][:, 1, 1])
    if "k_direct" in ts:
        for k in ["k_direct1", "k_direct2", "beta_k_direct"]:
            stat(k, ts[k])
        stat("k_direct_yy", ts["k_direct"][:, 1, 1])
        stat("k_direct_zz", ts["k_direct"][:, 2, 2])
        stat("k_direct1/k1", ts["k_direct1"] / ts["k1"])
        stat("k_direct2/k2", ts["k_direct2"] / ts["k2"])
        kd = ts["k_direct"]
        stat("asym |kxy-kyx|/k1", np.abs(kd[:, 0, 1] - kd[:, 1, 0]) / ts["k_direct1"])
        qc, qa = ts["q_cond"], ts["q_adv"]
        # advective share of the flux along each imposed gradient (field f, component f)
        for f, axis in enumerate("xyz"):
            stat(f"q_adv/q_{axis}{axis}", qa[:, f, f] / (qc[:, f, f] + qa[:, f, f]))
