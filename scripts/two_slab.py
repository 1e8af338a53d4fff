#!/usr/bin/python3
"""Two-slab conductivity of a granheat run (configs/scenarios/two_slab.toml).

    /usr/bin/python3 scripts/two_slab.py OUT.h5 [--from TIME] [--margin D] [--k-direct K.h5]

Reads /timeseries/temperature_profile (mean temperature of the conducting
grains in output.profile_bins bins along y), averages it over the steady
window (time >= --from; default: the last quarter of the run), fits a line
to the bins of each gap between the source and the sink slab (bins whose
centre is at least --margin mean diameters from a slab edge) and prints

    k_two_slab = P / (Lx Lz (|dT/dy|_gap1 + |dT/dy|_gap2))

(the two gaps carry P1 + P2 = P in parallel; with P1 = P2 = P/2 this is
(P/2) / (Lx Lz |dT/dy|)), each gap's own (P/2) / (Lx Lz |dT/dy|), and
k_sum_yy averaged over the same rows. With --k-direct, k_direct_yy of a
tensor-mode run on the same packing (same seed) is printed too.
"""
import argparse
import sys
import tomllib

import h5py
import numpy as np


def gap_fit(y, t, lo, hi):
    """Slope of T(y) over the bins with lo <= y <= hi (y may wrap past Ly)."""
    sel = (y >= lo) & (y <= hi) & np.isfinite(t)
    if sel.sum() < 3:
        sys.exit(f"two_slab.py: fewer than 3 bins between y = {lo:.3g} and {hi:.3g}: lower --margin "
                 "or raise output.profile_bins")
    slope, _ = np.polyfit(y[sel], t[sel], 1)
    return slope, int(sel.sum())


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file")
    p.add_argument("--from", dest="start", type=float, default=None, help="steady window start time")
    p.add_argument("--margin", type=float, default=1.0, help="bins kept this far from the slabs, in diameters")
    p.add_argument("--k-direct", dest="k_direct", default=None, help="tensor-mode output of the same packing")
    a = p.parse_args()

    with h5py.File(a.file, "r") as f:
        config = tomllib.loads(f.attrs["config"])
        ts = f["timeseries"]
        if "temperature_profile" not in ts:
            sys.exit("two_slab.py: no /timeseries/temperature_profile (set output.profile_bins)")
        time = ts["time"][:]
        profile = ts["temperature_profile"][:]
        lx, ly, lz = ts["Lx"][:], ts["Ly"][:], ts["Lz"][:]
        k_sum_yy = ts["k_sum"][:, 1, 1]
    h = config["heating"]
    power = h["slab_power"]
    if power <= 0:
        sys.exit("two_slab.py: heating.slab_power is 0 in this run")
    d = config["grains"]["diameter"]
    start = a.start if a.start is not None else time[-1] - 0.25 * (time[-1] - time[0])
    rows = time >= start
    if rows.sum() == 0:
        sys.exit(f"two_slab.py: no rows after time {start}")
    t_mean = profile[rows].mean(axis=0)
    Ly = ly[rows].mean()
    area = (lx[rows] * lz[rows]).mean()
    bins = t_mean.size
    y = (np.arange(bins) + 0.5) / bins * Ly
    m = a.margin * d
    # Source [s0, s1), sink [k0, k1) as fractions of Ly; the gaps between them,
    # the second one wrapping through y = Ly (bins shifted by Ly).
    s0, s1, k0, k1 = (h[k] * Ly for k in ("source_slab_from", "source_slab_to", "sink_slab_from", "sink_slab_to"))
    if s1 <= k0:
        gaps = [(s1 + m, k0 - m, y), (k1 + m, s0 + Ly - m, np.where(y < s0, y + Ly, y))]
    else:
        gaps = [(k1 + m, s0 - m, y), (s1 + m, k0 + Ly - m, np.where(y < k0, y + Ly, y))]
    slopes = []
    print(f"{a.file}: {rows.sum()} rows from time {start:.4g} to {time[-1]:.4g}, P = {power:g}, "
          f"Lx Lz = {area:.6g}, Ly = {Ly:.6g}, {bins} bins")
    for n, (lo, hi, yy) in enumerate(gaps, 1):
        slope, used = gap_fit(yy, t_mean, lo, hi)
        slopes.append(abs(slope))
        print(f"gap {n}: y in [{lo:.4g}, {hi:.4g}], {used} bins, dT/dy = {slope:.6g}, "
              f"(P/2)/(Lx Lz |dT/dy|) = {0.5 * power / (area * abs(slope)):.6g}")
    k_two_slab = power / (area * sum(slopes))
    split = slopes[0] / sum(slopes)
    print(f"k_two_slab  {k_two_slab:.6g}   (share of P through gap 1: {split:.3f})")
    print(f"k_sum_yy    {k_sum_yy[rows].mean():.6g}   (same rows; ratio k_two_slab / k_sum_yy "
          f"{k_two_slab / k_sum_yy[rows].mean():.4f})")
    if a.k_direct:
        with h5py.File(a.k_direct, "r") as f:
            ts = f["timeseries"]
            if "k_direct" not in ts:
                sys.exit(f"two_slab.py: {a.k_direct} has no /timeseries/k_direct (thermal.measure_tensor)")
            kd = ts["k_direct"][:, 1, 1].mean()
        print(f"k_direct_yy {kd:.6g}   ({a.k_direct}; ratio k_two_slab / k_direct_yy {k_two_slab / kd:.4f})")


if __name__ == "__main__":
    main()
