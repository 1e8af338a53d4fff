"""Steady-state statistics, the estimator of granheat's C++
steady_statistics (include/granheat/measure/steady_state.hpp) that
`granheat batch` writes into summary.csv / summary.h5:

    mean, var = (1/n) sum (x - mean)^2,
    tau_int = 1/2 + sum_{t=1}^{M} rho(t), M the first lag with M >= 5 tau_int,
    stderr = sqrt(var / n * 2 tau_int)     (tau_int at least 1/2).

The cumulative columns (external_work, heat_generated: totals since the
start of the run) are summarised by their rate over the window instead,
steady_rate (steady_rate in the C++), as external_work_rate and
heat_generated_rate.

Also the split of the time-series datasets into the summary's scalar
columns (sigma_xy, q_cond_f1_y, k_along_gradient_f0, ...), the window's
rows (steady_rows) and the quantities scripts/steady_state.py reports
(report_quantities)."""
import math
from typing import NamedTuple

import numpy as np

from .errors import NoSteadyRowsError

# Time-series columns that are totals since the start of the run.
CUMULATIVE = ("external_work", "heat_generated")


class SteadyStatistics(NamedTuple):
    samples: int
    mean: float
    std: float
    stderr: float
    tau_int: float  # integrated autocorrelation time, in samples


def steady_statistics(x):
    """Mean and autocorrelation-corrected standard error of the samples x
    (every sample counts, as in the C++: a NaN gives NaN)."""
    x = np.asarray(x, dtype=float).reshape(-1)
    n = x.size
    if n == 0:
        return SteadyStatistics(0, math.nan, math.nan, math.nan, 0.5)
    # Sums in sequence, as the C++ loop (cumsum adds left to right; sum() and
    # dot() would add pairwise): the same roundings, so constant columns
    # (Lx) give the same round-off variance.
    mean = float(np.cumsum(x)[-1]) / n
    d = x - mean
    var = float(np.cumsum(d * d)[-1]) / n
    std = math.sqrt(var)
    if n < 2:
        return SteadyStatistics(n, mean, std, math.nan, 0.5)
    if var == 0:
        return SteadyStatistics(n, mean, std, 0.0, 0.5)
    tau = 0.5
    for t in range(1, n):
        tau += float(np.cumsum(d[:-t] * d[t:])[-1]) / (n * var)
        if t >= 5.0 * tau:
            break
    tau = max(tau, 0.5)
    return SteadyStatistics(n, mean, std, math.sqrt(var / n * 2.0 * tau), tau)


AXES = "xyz"


def split_components(name, data):
    """The scalar columns of one time-series dataset (rows first), named as
    in the batch summary: a T x 3 x 3 tensor gives name_xx ... name_zz, a
    T x F x 3 flux (q_*) name_f0_x ..., a T x F array name_f0 ...; a T
    array is its own column."""
    data = np.asarray(data)
    if data.ndim == 1:
        return {name: data}
    if data.ndim == 3 and data.shape[1:] == (3, 3) and not name.startswith("q_"):
        return {f"{name}_{AXES[a]}{AXES[b]}": data[:, a, b] for a in range(3) for b in range(3)}
    if data.ndim == 3 and data.shape[2] == 3:
        return {f"{name}_f{f}_{AXES[c]}": data[:, f, c] for f in range(data.shape[1]) for c in range(3)}
    if data.ndim == 2:
        return {f"{name}_f{f}": data[:, f] for f in range(data.shape[1])}
    return {}


def steady_rate(t, x):
    """The rate of a cumulative quantity x(t) over the window's samples:
    mean = (x_last - x_first) / (t_last - t_first), the time-weighted mean of
    the per-interval rates r_i = (x_{i+1} - x_i) / (t_{i+1} - t_i); std,
    stderr and tau_int are those of the r_i (the standard error of their
    mean, the rate for rows equally spaced in time); samples counts the
    rows. Fewer than two rows give NaN."""
    t = np.asarray(t, dtype=float).reshape(-1)
    x = np.asarray(x, dtype=float).reshape(-1)
    n = min(t.size, x.size)
    t, x = t[:n], x[:n]
    s = steady_statistics(np.diff(x) / np.diff(t) if n >= 2 else [])
    mean = (x[-1] - x[0]) / (t[-1] - t[0]) if n >= 2 else math.nan
    return s._replace(samples=n, mean=float(mean))


def steady_rows(strain, from_strain):
    """Indices of the rows with strain >= from_strain; NoSteadyRowsError
    (naming both strains) when the run ends before."""
    strain = np.asarray(strain, dtype=float).reshape(-1)
    keep = np.flatnonzero(strain >= from_strain)
    if keep.size == 0:
        raise NoSteadyRowsError(from_strain, float(strain[-1]) if strain.size else None)
    return keep


def _ratio(a, b):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(a, dtype=float) / np.asarray(b, dtype=float)


def report_quantities(ts, target_stress, gradient=None):
    """The per-row quantities scripts/steady_state.py reports, label ->
    array (rows of ts): stress ratios, the structure, k_sum, mu_eff and,
    with an imposed gradient, k_direct: the tensor's components with
    thermal.measure_tensor, else k_direct_G = k_along_gradient of the one
    field beside k_sum along G (G.k_sum.G / |G|^2) and the advective share
    of its flux. gradient: thermal.gradient of the config."""
    out = {}
    s, st = ts["sigma"], ts["sigma_t"]
    out["sigma_yy/target"] = s[:, 1, 1] / target_stress
    out["sigma_xy/target"] = s[:, 0, 1] / target_stress
    out["sigma_kin_yy/tgt"] = ts["sigma_kin"][:, 1, 1] / target_stress
    out["sigma_t_xy/sig_xy"] = _ratio(st[:, 0, 1], s[:, 0, 1])
    out["sigma_t_yy/sig_yy"] = _ratio(st[:, 1, 1], s[:, 1, 1])
    for k in ["beta_k", "beta_sigma", "beta_sigma_n", "Z", "Z_nonrattler", "nu", "k1", "k2", "sigma1", "sigma2"]:
        out[k] = ts[k]
    out["k_yy"] = ts["k_sum"][:, 1, 1]
    out["k_zz"] = ts["k_sum"][:, 2, 2]
    out["mu_eff"] = -_ratio(s[:, 0, 1], s[:, 1, 1])
    if "k_direct" in ts:
        for k in ["k_direct1", "k_direct2", "beta_k_direct"]:
            out[k] = ts[k]
        kd = ts["k_direct"]
        out["k_direct_yy"] = kd[:, 1, 1]
        out["k_direct_zz"] = kd[:, 2, 2]
        out["k_direct1/k1"] = _ratio(ts["k_direct1"], ts["k1"])
        out["k_direct2/k2"] = _ratio(ts["k_direct2"], ts["k2"])
        out["asym |kxy-kyx|/k1"] = _ratio(np.abs(kd[:, 0, 1] - kd[:, 1, 0]), ts["k_direct1"])
        qc, qa = ts["q_cond"], ts["q_adv"]
        # advective share of the flux along each imposed gradient (field f, component f)
        for f, axis in enumerate("xyz"):
            out[f"q_adv/q_{axis}{axis}"] = _ratio(qa[:, f, f], qc[:, f, f] + qa[:, f, f])
    elif "k_along_gradient" in ts and ts["k_along_gradient"].shape[1] == 1:
        out["k_direct_G"] = ts["k_along_gradient"][:, 0]
        g = np.asarray(gradient if gradient is not None else [0.0, 0.0, 0.0], dtype=float)
        if np.any(g != 0):
            k_sum_g = np.einsum("a,tab,b->t", g, ts["k_sum"], g) / g.dot(g)
            out["k_sum_G"] = k_sum_g
            out["k_direct_G/k_sum_G"] = _ratio(ts["k_along_gradient"][:, 0], k_sum_g)
        out["adv share along G"] = 1.0 - _ratio(ts["k_cond_along_gradient"][:, 0], ts["k_along_gradient"][:, 0])
    return out
