#!/usr/bin/python3
"""Steady-state means of a granheat output: python3 scripts/steady_state.py OUT.h5 [--from STRAIN]"""
import argparse
import h5py
import numpy as np

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("file")
p.add_argument("--from", dest="start", type=float, default=3.0, help="steady window start strain")
a = p.parse_args()
with h5py.File(a.file, "r") as f:
    ts = f["timeseries"]
    target = f.attrs["normal_stress"]
    sel = ts["strain"][:] >= a.start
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
        stat(k, ts[k][:])
    stat("k_yy", ts["k_sum"][:, 1, 1])
    stat("k_zz", ts["k_sum"][:, 2, 2])
    stat("mu_eff", -ts["sigma"][:, 0, 1] / ts["sigma"][:, 1, 1])
