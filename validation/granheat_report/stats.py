"""Statistics of the steady window and small tensor / fit helpers."""
import math

import numpy as np

from . import granheat_package  # noqa: F401 (puts python/ on the path)
from granheat import steady_statistics  # noqa: E402


def steady_stats(x):
    """Mean, standard error (integrated autocorrelation time, Sokal window
    M >= 5 tau), std and tau_int (in samples): granheat.steady_statistics,
    the estimator of granheat batch, on the finite samples of x."""
    x = np.asarray(x, dtype=float)
    s = steady_statistics(x[np.isfinite(x)])
    return dict(mean=s.mean, se=s.stderr, std=s.std, tau=s.tau_int if s.samples else math.nan, n=s.samples)


def moving_average(x, w):
    """Trailing moving average over w samples (NaN for the first w - 1)."""
    if w <= 1 or x.size < w:
        return x.copy()
    c = np.cumsum(np.insert(x, 0, 0.0))
    out = np.full(x.size, math.nan)
    out[w - 1:] = (c[w:] - c[:-w]) / w
    return out


def snapshot_mean(v):
    """Plain mean and standard error of per-snapshot values (snapshots are
    strain 1 apart: treated as independent)."""
    v = np.asarray(v, dtype=float)
    return dict(mean=float(v.mean()) if v.size else math.nan,
                se=float(v.std() / math.sqrt(v.size - 1)) if v.size > 1 else math.nan, n=int(v.size))


def shear_plane(t):
    """Eigenvalues (major, minor), beta in degrees (clockwise from x, as
    granheat) and the unit major / minor vectors of the symmetric x-y block."""
    a = t[..., 0, 0]
    d = t[..., 1, 1]
    b = 0.5 * (t[..., 0, 1] + t[..., 1, 0])
    m = 0.5 * (a + d)
    r = np.sqrt((0.5 * (a - d)) ** 2 + b ** 2)
    theta = 0.5 * np.arctan2(2 * b, a - d)  # counter-clockwise angle of the major axis
    e1 = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    e2 = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
    beta = -np.degrees(theta)
    beta = np.where(beta <= -90, beta + 180, np.where(beta > 90, beta - 180, beta))
    return m + r, m - r, beta, e1, e2


def project(t, e):
    """e . sym(t_xy block) . e, row-wise."""
    s = 0.5 * (t[..., :2, :2] + np.swapaxes(t[..., :2, :2], -1, -2))
    return np.einsum("...i,...ij,...j->...", e, s, e)


def max_generalised_ratio(kd, ks):
    """Row-wise max over G of G.sym(kd).G / G.ks.G (largest eigenvalue of
    ks^-1/2 sym(kd) ks^-1/2): <= 1 is the Dirichlet bound for every G."""
    out = np.full(kd.shape[0], math.nan)
    for r in range(kd.shape[0]):
        k = ks[r]
        s = 0.5 * (kd[r] + kd[r].T)
        if not (np.all(np.isfinite(k)) and np.all(np.isfinite(s))):
            continue
        w, v = np.linalg.eigh(0.5 * (k + k.T))
        if w.min() <= 0:
            continue
        h = v @ np.diag(w ** -0.5) @ v.T
        out[r] = np.linalg.eigvalsh(h @ s @ h).max()
    return out


def powerlaw_fit(x, y, ey=None):
    """ln y = a + b ln x, weighted by (y/ey)^2 when given: (a, b, se_a, se_b)."""
    lx, ly = np.log(x), np.log(y)
    w = np.ones_like(lx) if ey is None else (y / np.maximum(ey, 1e-300)) ** 2
    A = np.stack([np.ones_like(lx), lx], axis=1)
    W = np.diag(w)
    cov = np.linalg.inv(A.T @ W @ A)
    coef = cov @ A.T @ W @ ly
    res = ly - A @ coef
    dof = max(len(lx) - 2, 1)
    # scale the covariance by the reduced chi^2 when it exceeds 1 (scatter beyond the error bars)
    chi2 = float(res @ W @ res) / dof
    cov = cov * max(chi2, 1.0) if len(lx) > 2 else cov
    return coef[0], coef[1], math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])


def loglog_fit(x, y):
    """Unweighted ln y = ln C + b ln x: C, b, SE of b and of ln C, and the
    rms relative scatter about the fit."""
    lx, ly = np.log(x), np.log(y)
    b, a = np.polyfit(lx, ly, 1)
    res = ly - (a + b * lx)
    n = lx.size
    s2 = float(res @ res) / max(n - 2, 1)
    sxx = float(((lx - lx.mean()) ** 2).sum())
    return dict(C=math.exp(a), b=b, se_b=math.sqrt(s2 / sxx) if sxx > 0 else math.nan,
                se_lnC=math.sqrt(s2 * (1 / n + lx.mean() ** 2 / sxx)) if sxx > 0 else math.nan,
                scatter=float(np.sqrt(np.mean((np.exp(res) - 1) ** 2))))


def fixed_exponent_fit(x, y, b):
    """ln y = ln C + b ln x with b given: C and the rms relative scatter."""
    lx, ly = np.log(x), np.log(y)
    a = float(np.mean(ly - b * lx))
    r = ly - a - b * lx
    return math.exp(a), float(np.sqrt(np.mean((np.exp(r) - 1) ** 2)))
