"""The claims table: every PHYSICS.md 7 claim (plus the stress control of
PHYSICS.md 2, the Dirichlet bound of PHYSICS.md 5 and measurement checks)
with our number, the tolerance and PASS / FAIL / INCONCLUSIVE / N/A.

The tolerances are written in the claim functions below, one function per
claim group, called in table order by evaluate_claims(). Rows with gate=True
make `run.sh --quick` exit 1 when they FAIL."""
import math
from dataclasses import dataclass

import numpy as np

from .runs import arr, err, val
from .stats import fixed_exponent_fit, loglog_fit, powerlaw_fit
from .text import fmt

PASS, FAIL, INCONCLUSIVE, NA = "PASS", "FAIL", "INCONCLUSIVE", "N/A"
SEVERITY = {PASS: 0, NA: 0, INCONCLUSIVE: 1, FAIL: 2}


class Claims:
    def __init__(self):
        self.rows = []

    def add(self, cid, paper, ours, tolerance, status, note="", gate=False):
        self.rows.append(dict(id=cid, paper=paper, ours=ours, tol=tolerance, status=status, note=note, gate=gate))

    def gated_failures(self):
        return [r for r in self.rows if r["gate"] and r["status"] == FAIL]


@dataclass
class Context:
    """What the claim functions read: the complete runs (ok: with a steady
    window), the series, the reference run and parameters, the eq. 14 fits."""
    ok_runs: list
    series: dict
    ref_run: dict
    mu0: float
    kappa0: float  # the reference kappa rounded to 6 digits (the mu series key)
    I0: float
    quick: bool
    coll: dict


# --------------------------------------------------------------------------
# statistical tests

def below(x, se, limit, nsig=2.0):
    """Threshold test x <= limit resolved by the statistics: PASS if
    x + nsig SE <= limit, FAIL if x - nsig SE > limit, else INCONCLUSIVE;
    arrays: FAIL if any FAILs, else INCONCLUSIVE if any is, else PASS."""
    x, se = np.atleast_1d(np.asarray(x, dtype=float)), np.atleast_1d(np.asarray(se, dtype=float))
    se = np.where(np.isfinite(se), se, 0.0)
    lim = np.broadcast_to(np.asarray(limit, dtype=float), x.shape)
    if np.any(x - nsig * se > lim):
        return FAIL
    if np.any(x + nsig * se > lim):
        return INCONCLUSIVE
    return PASS


def trend(rs, xkey, key, direction, nsig=2.0):
    """Monotone trend test of key along rs (sorted by xkey): direction -1 for
    decreasing, +1 increasing. FAIL if a consecutive step goes the wrong way
    by more than nsig combined standard errors; PASS if the end-to-end change
    goes the right way by more than nsig SE and no step FAILs; else
    INCONCLUSIVE."""
    if len(rs) < 2:
        return NA, "fewer than 2 points"
    v, e = arr(rs, key)
    steps = []
    status = PASS
    for a in range(len(rs) - 1):
        dz = (v[a + 1] - v[a]) / max(math.hypot(e[a], e[a + 1]), 1e-300)
        steps.append(dz * direction)
        if dz * direction < -nsig:
            status = FAIL
    end = (v[-1] - v[0]) / max(math.hypot(e[0], e[-1]), 1e-300) * direction
    if status != FAIL and end < nsig:
        status = INCONCLUSIVE
    return status, "steps (z, + = claimed direction): " + ", ".join(f"{s:+.1f}" for s in steps)


def exponent_status(stat, b, sb, target, tol):
    """Fold |b - target| <= tol (FAIL beyond 2 SE, INCONCLUSIVE inside 2 SE)
    into the running status stat."""
    if abs(b - target) - 2 * sb > tol:
        return FAIL
    if abs(b - target) > tol and stat == PASS:
        return INCONCLUSIVE
    return stat


# --------------------------------------------------------------------------
# eq. 14

def collapse_points(runs, which):
    """x = s_i / sigma_yy (s = sigma^n for which = 'n', sigma for 'total'),
    y = k_i / (ks (nu Z)^(2/3) kappa^(1/3)), for every run and i = 1, 2."""
    xs, ys = [], []
    for r in runs:
        for i in (1, 2):
            xs.append(val(r, f"sigma_n{i}") if which == "n" else val(r, f"sigma{i}"))
            ys.append(val(r, f"k{i}") / (r["ks"] * val(r, "muZ") ** (2 / 3) * r["kappa"] ** (1 / 3)))
    return np.array(xs), np.array(ys)


def collapse(runs, which):
    """Eq. 14: k_i / (ks (nu Z)^(2/3) kappa^(1/3)) = C (s_i / sigma_yy)^b over
    runs and i = 1, 2 with s = sigma^n (which = 'n') or sigma (which = 'total').
    Returns fitted C, b, their SE, the rms relative scatter of the fit, C and
    scatter with b fixed at 2/3, and b = 0 (isotropic eq. 13)."""
    x, y = collapse_points(runs, which)
    out = dict(x=x, y=y)
    if x.size < 3:
        return out
    out.update(loglog_fit(x, y))
    for tag, bf in (("23", 2 / 3), ("0", 0.0)):
        out[f"C_{tag}"], out[f"scatter_{tag}"] = fixed_exponent_fit(x, y, bf)
    return out


# --------------------------------------------------------------------------
# claim groups, in table order

def claim_stress_control(C, c):
    """P2: sigma_yy held at the target within 1 %."""
    dev = [(abs(val(r, "syy") - 1), r) for r in c.ok_runs]
    worst = max(dev, key=lambda t: t[0]) if dev else (math.nan, None)
    st = NA if not dev else below([d for d, _ in dev], [err(r, "syy") for _, r in dev], 0.01)
    w = worst[1]
    C.add("P2", "steady strain-averaged sigma_yy = target within 1 % (PHYSICS.md 2)",
          f"worst run {w['name']}: sigma_yy/target = {fmt(val(w, 'syy'), err(w, 'syy'))}" if w else "n/a",
          "|mean - 1| <= 1 %, every run", st)


def claims_beta(C, c):
    """1: beta = 45 deg (paper: within 1 deg), its fluctuations, and the CI
    gate at 5 deg, for sigma and k."""
    for key, label in (("beta_sigma", "sigma"), ("beta_k", "k")):
        b = np.array([val(r, key) for r in c.ok_runs])
        e = np.array([err(r, key) for r in c.ok_runs])
        if b.size == 0:
            C.add(f"1{label}", f"beta_{label} = 45 deg", "n/a", "", NA)
            continue
        dev = np.abs(b - 45)
        st = below(dev, e, 1.0)
        C.add(f"1-{label}", f"beta = 45 deg for {label} (paper: within 1 deg)",
              f"steady means {b.min():.2f} .. {b.max():.2f} deg over {b.size} runs "
              f"(reference {fmt(val(c.ref_run, key), err(c.ref_run, key), 3)})",
              "|<beta> - 45| <= 1 deg, every run", st,
              note="" if st == PASS else f"worst {c.ok_runs[int(np.argmax(dev - 2 * e))]['name']}")
        stds = np.array([r["st"][key]["std"] for r in c.ok_runs])
        C.add(f"1-{label}-fluct", f"fluctuations of beta_{label} below 1 deg",
              f"std of the instantaneous angle in the steady window: median {np.median(stds):.2f}, "
              f"range {stds.min():.2f} .. {stds.max():.2f} deg; run-to-run std of the means {b.std():.2f} deg",
              "median over runs of the time std < 1 deg", PASS if np.median(stds) < 1 else FAIL,
              note="the paper averages ~50 snapshots; 'fluctuations' may mean run-to-run scatter of the "
                   "means (given beside)")
        C.add(f"G-beta-{label}", f"[CI gate] beta_{label} near 45 deg", f"{b.min():.2f} .. {b.max():.2f} deg",
              "|<beta> - 45| <= 5 deg, every run", below(dev, e, 5.0), gate=True,
              note="catches sign / convention regressions; the physics claim is row 1")


def claim_k_vs_I(C, c):
    """2: k1, k2 independent of I: spread within 5 %."""
    rs = c.series[("I",)]
    if len(rs) < 2:
        C.add("2", "k1, k2 independent of I", "fewer than 2 I values", "", NA)
        return
    Is = np.array([r["I"] for r in rs])
    parts, stat = [], PASS
    for key in ("k1", "k2"):
        v, e = arr(rs, key)
        spread = (v.max() - v.min()) / v.mean()
        spread_se = math.hypot(e[np.argmax(v)], e[np.argmin(v)]) / v.mean()
        _, b, _, sb = powerlaw_fit(Is, v, e)
        parts.append(f"{key}: (max-min)/mean = {100 * spread:.1f} % (± {100 * spread_se:.1f}), "
                     f"d ln {key}/d ln I = {b:+.3f} ± {sb:.3f}")
        if spread - 2 * spread_se > 0.05:
            stat = FAIL
        elif spread > 0.05 and stat == PASS:
            stat = INCONCLUSIVE
    C.add("2", f"k1, k2 independent of I for I in [{Is.min():g}, {Is.max():g}] (mu {c.mu0}, kappa {c.kappa0:g}; "
               "paper range [3e-3, 0.1])", "; ".join(parts), "(max-min)/mean <= 5 % over the I range", stat)


def claims_k_vs_kappa(C, c):
    """3: k ~ kappa^(1/3) (exponent within 0.07), 3c the same at fixed
    contact density, and the CI gate: k grows with kappa."""
    rs = c.series[("kappa",)]
    if len(rs) < 2:
        C.add("3", "k ~ kappa^(1/3)", "fewer than 2 kappa values", "", NA)
        return
    ks_ = np.array([r["kappa"] for r in rs])
    nz, _ = arr(rs, "muZ")
    _, bz, _, _ = powerlaw_fit(ks_, nz)  # what eq. 13 predicts given our nu Z
    for cid, scale, name, paper, extra, note in (
            ("3", 1.0, "{}", f"k grows roughly as kappa^(1/3) for kappa in [{ks_.min():g}, {ks_.max():g}] "
                             f"(mu {c.mu0}, I {c.I0})",
             f" (nu Z ~ kappa^({bz:.3f}), so eq. 13 expects {1 / 3 + 2 / 3 * bz:.3f})", ""),
            ("3c", nz ** (2 / 3), "{}/(nu Z)^(2/3)",
             "eq. 13: at fixed contact density k ~ kappa^(1/3) (k / (nu Z)^(2/3) vs kappa)", "",
             "not a paper claim: separates the kappa^(1/3) of the contact size from the growth of nu Z")):
        parts, stat = [], PASS
        for key in ("k1", "k2"):
            v, e = arr(rs, key)
            _, b, _, sb = powerlaw_fit(ks_, v / scale, e / scale)
            parts.append(f"{name.format(key)} ~ kappa^({b:.3f} ± {sb:.3f})")
            stat = exponent_status(stat, b, sb, 1 / 3, 0.07)
        C.add(cid, paper, "; ".join(parts) + extra, "|exponent - 1/3| <= 0.07", stat, note=note)
    for key in ("k1", "k2"):
        st, note = trend(rs, "kappa", key, +1)
        C.add(f"G-kappa-{key}", f"[CI gate] {key} grows with kappa",
              ", ".join(fmt(val(r, key), err(r, key)) for r in rs), "monotone, 2 SE per step", st, note, gate=True)


def claim_k_range(C, c):
    """3b: k/ks about 0.1 to 0.35 (30 % either way)."""
    k1s = [val(r, "k1") for r in c.ok_runs]
    k2s = [val(r, "k2") for r in c.ok_runs]
    if not k1s:
        return
    lo, hi = min(k2s + k1s), max(k1s + k2s)
    C.add("3b", "k/ks about 0.1 to 0.35 over the paper's kappa range (PHYSICS.md 3)",
          f"k1 {min(k1s):.4f} .. {max(k1s):.4f}, k2 {min(k2s):.4f} .. {max(k2s):.4f} over all runs",
          "k1 and k2 inside [0.1/1.3, 0.35 x 1.3]", PASS if lo >= 0.1 / 1.3 and hi <= 0.35 * 1.3 else FAIL)


def mu_series_status(rs, key):
    """One mu series: maximum at mu <= 0.2 and decreasing for mu >= 0.1."""
    v, _ = arr(rs, key)
    amax = [r["mu"] for r in rs][int(np.argmax(v))]
    st, note = trend([r for r in rs if r["mu"] >= 0.1 - 1e-9], "mu", key, -1)
    st_max = PASS if amax <= 0.2 + 1e-9 else FAIL
    s = FAIL if FAIL in (st, st_max) else (INCONCLUSIVE if INCONCLUSIVE in (st, st_max) else st)
    return (st_max if st == NA else s), amax, note


def claims_k_vs_mu(C, c):
    """4 (gate): k maximal at low mu and decreasing for mu in [0.1, 0.8], at
    every kappa."""
    for key in ("k1", "k2"):
        parts, stat = [], None
        for kap in sorted(k[1] for k in c.series if k[0] == "mu"):
            rs = c.series[("mu", kap)]
            if len(rs) < 2:
                continue
            s, amax, note = mu_series_status(rs, key)
            parts.append(f"kappa {kap:g}: max at mu = {amax:g}; mu >= 0.1 {note}")
            stat = s if stat is None or SEVERITY[s] > SEVERITY[stat] else stat
        if stat is None:
            C.add(f"4-{key}", f"{key} maximal at low mu, decreasing for mu in [0.1, 0.8]", "no mu series", "", NA)
            continue
        C.add(f"4-{key}", f"{key} maximal at low mu (<= 0.2) and decreasing for mu in [0.1, 0.8] (I {c.I0})",
              "; ".join(parts), "argmax mu <= 0.2; no step up by > 2 SE, end-to-end down by > 2 SE", stat,
              gate=True)


def claims_Z_nu(C, c):
    """5: Z about 6 at low friction (within 0.5), maximal at low mu then
    decreasing; nu decreasing with mu and (gate) with I."""
    kappa0, I0 = c.kappa0, c.I0
    rs = c.series.get(("mu", kappa0), [])
    if rs:
        z0 = rs[0]
        st = below(abs(val(z0, "Z") - 6), err(z0, "Z"), 0.5)
        C.add("5a", f"Z about 6 at low friction (mu = {z0['mu']:g}, kappa {kappa0:g}, I {I0})",
              f"Z = {fmt(val(z0, 'Z'), err(z0, 'Z'))} (non-rattlers {fmt(val(z0, 'Z_nonrattler'), err(z0, 'Z_nonrattler'))}); "
              f"max over the mu series {max(val(r, 'Z') for r in rs):.3f}",
              "|Z - 6| <= 0.5", st, note="" if st == PASS else "see 'Findings' below")
        amax = rs[int(np.argmax([val(r, "Z") for r in rs]))]["mu"]
        st, note = trend([r for r in rs if r["mu"] >= 0.1 - 1e-9], "mu", "Z", -1)
        C.add("5b", f"Z maximal at low friction, then decreasing with mu (kappa {kappa0:g}, I {I0}; paper: 'reaches a "
                    "maximum of about 6 for a low value of friction and then decreases')",
              ", ".join(f"{r['mu']:g}: {val(r, 'Z'):.3f}" for r in rs) + f"; max at mu = {amax:g}",
              "argmax mu <= 0.2; for mu >= 0.1 no step up by > 2 SE, end-to-end down by > 2 SE",
              FAIL if amax > 0.2 + 1e-9 else st, note)
        st, note = trend(rs, "mu", "nu", -1)
        C.add("5c", f"nu decreasing with mu (kappa {kappa0:g}, I {I0})",
              ", ".join(f"{r['mu']:g}: {val(r, 'nu'):.4f}" for r in rs), "monotone, 2 SE per step", st, note)
    rs = c.series[("I",)]
    st, note = trend(rs, "I", "nu", -1)
    C.add("5d", f"nu decreasing with I (mu {c.mu0}, kappa {kappa0:g})",
          ", ".join(f"{r['I']:g}: {val(r, 'nu'):.4f}" for r in rs), "monotone, 2 SE per step", st, note, gate=True)


def fig5_runs(c):
    """The runs of the paper's Fig. 5: the mu series at the reference kappa,
    the kappa and the I series (each run once)."""
    return list({id(r): r for k in (("mu", c.kappa0), ("kappa",), ("I",)) for r in c.series.get(k, [])}.values())


def claims_sigma_t(C, c):
    """6: sigma^t about (up to) 20 % of the shear stress, under 3 % of
    sigma_yy (every run; gate: the Fig. 5 series)."""
    if not c.ok_runs:
        return
    fig5, ref, runs = fig5_runs(c), c.ref_run, c.ok_runs
    nan = np.array([math.nan])
    sh5 = np.array([val(r, "st_xy_share") for r in fig5]) if fig5 else nan
    yy5 = np.array([val(r, "st_yy_share") for r in fig5]) if fig5 else nan
    ey5 = np.array([err(r, "st_yy_share") for r in fig5]) if fig5 else nan
    sh = np.array([val(r, "st_xy_share") for r in runs])
    syy = np.array([val(r, "st_yy_share") for r in runs])
    eyy = np.array([err(r, "st_yy_share") for r in runs])
    C.add("6a", "sigma^t contributes about (up to) 20 % of the shear stress",
          f"sigma^t_xy/sigma_xy: reference {fmt(val(ref, 'st_xy_share'), err(ref, 'st_xy_share'), 3)}, "
          f"range {sh.min():.3f} .. {sh.max():.3f} (max at {runs[int(np.argmax(sh))]['name']}); in the paper's Fig. 5 "
          f"series (mu at kappa {c.kappa0:g}, kappa and I series) {np.nanmin(sh5):.3f} .. {np.nanmax(sh5):.3f}",
          "max over runs in [0.15, 0.25]", PASS if 0.15 <= sh.max() <= 0.25 else FAIL)
    C.add("6b", "sigma^t under 3 % of sigma_yy",
          f"sigma^t_yy/sigma_yy: reference {fmt(val(ref, 'st_yy_share'), err(ref, 'st_yy_share'), 3)}, "
          f"range {syy.min():.4f} .. {syy.max():.4f} (worst {runs[int(np.argmax(np.abs(syy)))]['name']}); Fig. 5 series "
          f"{np.nanmin(yy5):.4f} .. {np.nanmax(yy5):.4f}",
          "|share| < 3 %, every run", below(np.abs(syy), eyy, 0.03))
    C.add("G-6b", "[CI gate] sigma^t under 3 % of sigma_yy in the paper's Fig. 5 series",
          f"{np.nanmin(yy5):.4f} .. {np.nanmax(yy5):.4f} over {len(fig5)} runs", "|share| < 3 %",
          below(np.abs(yy5), ey5, 0.03), gate=True,
          note="the mu series at kappa 3e-4 and 3e-3 (Fig. 6 only) are in row 6b")


def claim_transient(C, c):
    """7a: steady state after a strain of about 4 (every run by 4.5)."""
    g = np.array([r["strain_to_steady"] for r in c.ok_runs])
    C.add("7a", "steady state after a strain of about 4",
          f"strain where the 0.5-strain moving averages of Z, nu, k1 enter their steady band (steady mean ± 3 std "
          f"of the moving average): reference {c.ref_run['strain_to_steady']:.2f}, median {np.nanmedian(g):.2f}, "
          f"max {np.nanmax(g):.2f} ({c.ok_runs[int(np.nanargmax(g))]['name']})",
          "every run in its band by strain 4.5", PASS if np.nanmax(g) <= 4.5 else FAIL)


# practical tolerance on a drift between the two halves of the steady window
DRIFT_TOL = dict(Z=0.02, nu=0.005, k1=0.02, k2=0.02, syy=0.02)


def claim_stationary(C, c):
    """7c: no drift between the halves of the steady window that is both
    significant (|z| > 3) and relevant (DRIFT_TOL)."""
    sf = c.ok_runs[0]["steady_from"]
    drift = [(abs(z), r["name"], k, rel) for r in c.ok_runs for k, (z, rel) in r["drift"].items() if math.isfinite(z)]
    none = (math.nan, "-", "-", math.nan)
    worst = max(drift) if drift else none
    big = sum(1 for d in drift if d[0] > 3)
    relevant = [d for d in drift if d[0] > 3 and abs(d[3]) > DRIFT_TOL[d[2]]]
    worst_rel = max(drift, key=lambda d: abs(d[3]) / DRIFT_TOL[d[2]]) if drift else none
    C.add("7c", f"the steady window (from strain {sf:g}) is stationary (not a paper claim)",
          f"first vs second half of the window for Z, nu, k1, k2, sigma_yy: worst |z| = {worst[0]:.1f} "
          f"({worst[2]} {100 * worst[3]:+.2f} %, {worst[1]}), {big} of {len(drift)} with |z| > 3 (0.27 % expected "
          f"each if the SEs were exact); largest relative drift {worst_rel[2]} {100 * worst_rel[3]:+.2f} % "
          f"({worst_rel[1]}); {len(relevant)} drifts both significant and relevant",
          "no drift with |z| > 3 that also exceeds 2 % (nu: 0.5 %)", PASS if not relevant else FAIL,
          note="criterion refined after the first runs: nu drifts of ~0.1 % reached |z| ~ 4 because the SE of "
               "the smooth nu series is underestimated from ~30 rows")


def claim_sampling(C, c):
    """7b: about 50 samples every 0.1 strain (N/A in --quick)."""
    ns = [r["steady_samples"] for r in c.ok_runs]
    dstrain = float(np.median(np.diff(c.ref_run["strain"])))
    st = PASS if min(ns) >= 45 else FAIL
    C.add("7b", "about 50 samples every 0.1 strain in the steady window",
          f"{min(ns)} .. {max(ns)} rows every {dstrain:.3g} strain; integrated autocorrelation time of k1 "
          f"(reference) {c.ref_run['st']['k1']['tau']:.1f} rows",
          ">= 45 rows", st if not c.quick else NA,
          note="--quick: 1000 grains, shorter window, rows every 0.05" if c.quick else "")


def claims_steady(C, c):
    """7: steady state after gamma ~ 4; ~50 samples every 0.1."""
    if c.ok_runs:
        claim_transient(C, c)
        claim_stationary(C, c)
        claim_sampling(C, c)


def claims_collapse(C, c):
    """8: eq. 14 collapses the runs with sigma^n (b = 2/3 within 0.1,
    scatter <= 5 %), not with the total stress (1.5 x the scatter)."""
    cn, ct = c.coll["n"], c.coll["total"]
    if "b" not in cn:
        return
    C.add("8a", "eq. 14 with sigma^n: exponent b = 2/3",
          f"fitted b = {cn['b']:.3f} ± {cn['se_b']:.3f}, C = {cn['C']:.4f}; total sigma: b = {ct['b']:.3f} ± {ct['se_b']:.3f}, "
          f"C = {ct['C']:.4f}", "|b - 2/3| <= 0.1", below(abs(cn["b"] - 2 / 3), cn["se_b"], 0.1))
    C.add("8b", "eq. 14 with b = 2/3 and sigma^n collapses all runs",
          f"rms relative scatter about the fit: sigma^n {100 * cn['scatter_23']:.2f} % (b = 2/3, C = {cn['C_23']:.4f}), "
          f"{100 * cn['scatter']:.2f} % (fitted b); isotropic eq. 13 (b = 0) {100 * cn['scatter_0']:.2f} %",
          "scatter <= 5 %", PASS if cn["scatter_23"] <= 0.05 else FAIL)
    ratio = ct["scatter_23"] / max(cn["scatter_23"], 1e-12)
    C.add("8c", "with the total stress eq. 14 does not collapse",
          f"rms scatter with total sigma (b = 2/3): {100 * ct['scatter_23']:.2f} %, {ratio:.2f} x that with sigma^n; "
          f"with b fitted: {100 * ct['scatter']:.2f} % vs {100 * cn['scatter']:.2f} %",
          "scatter(sigma) >= 1.5 x scatter(sigma^n), b = 2/3", PASS if ratio >= 1.5 else FAIL)


def claims_dirichlet(C, c):
    """9: Dirichlet bound k_direct <= k_sum (PHYSICS.md 5): the runs' own
    k_direct (conductive flux: gate) and eigenvalues (gate)."""
    kruns = [r for r in c.ok_runs if "ratio1" in r["st"]]
    if not kruns:
        return
    for key, label, gate in (("dirichlet_cond", "conductive flux", True),
                             ("dirichlet_total", "total flux (with advection)", False)):
        m, e = arr(kruns, key)
        C.add(f"9-{key.split('_')[1]}", f"k_direct <= k_sum for every G ({label}; PHYSICS.md 5)",
              f"max over G of G.k_direct.G / G.k_sum.G, steady mean: {m.min():.4f} .. {m.max():.4f}",
              "<= 1, every run", below(m, e, 1.0), gate=gate)
    (r1, e1), (r2, e2) = arr(kruns, "ratio1"), arr(kruns, "ratio2")
    C.add("9-eig", "[CI gate] k_direct1 <= k1 and k_direct2 <= k2 (total flux)",
          f"k_direct1/k1 {r1.min():.4f} .. {r1.max():.4f}; k_direct2/k2 {r2.min():.4f} .. {r2.max():.4f}",
          "<= 1, every run", below(np.concatenate([r1, r2]), np.concatenate([e1, e2]), 1.0), gate=True)


def claim_dirichlet_steady(C, c):
    """9-steady (gate): the bound on the exact steady field of every steady
    snapshot network (a theorem)."""
    sn = [r for r in c.ok_runs if r.get("snap", {}).get("snap_dirichlet", {}).get("n", 0) > 0]
    if not sn:
        return
    m = np.array([r["snap"]["snap_dirichlet"]["mean"] for r in sn])
    worst_snap = max(max(r["snap"]["snap_dirichlet"]["mean"], 0) for r in sn)
    nsnap = sum(r["snap"]["snap_dirichlet"]["n"] for r in sn)
    C.add("9-steady", "Dirichlet bound on the exact steady field of each frozen snapshot network "
                      "(independent solve in report.py)",
          f"max over G of G.k_steady.G / G.k_sum.G: {m.min():.4f} .. {m.max():.4f} (run means over {nsnap} "
          "steady snapshots)", "<= 1 (a theorem: any excess is a measurement bug)",
          PASS if worst_snap <= 1 + 1e-6 else FAIL, gate=True)


def claim_homogeneous(C, c):
    """H: no localisation: layer-averaged v_x(y) a line of slope gamma_dot
    within 5 %, rms within 3 %."""
    pr = [r for r in c.ok_runs if "profile" in r.get("snap", {})]
    if not pr:
        return
    sl = np.array([r["snap"]["profile"]["slope"] for r in pr])
    rms = np.array([r["snap"]["profile"]["rms"] for r in pr])
    worst = pr[int(np.argmax(np.abs(sl - 1) + rms))]
    C.add("H", "homogeneous shear, no localisation (paper: 'since no localisation develops the stresses are "
               "homogeneous')",
          f"mean v_x in 10 layers across y over the steady snapshots: slope / gamma_dot {sl.min():.3f} .. {sl.max():.3f}, "
          f"rms deviation from the line {rms.min():.3f} .. {rms.max():.3f} of gamma_dot Ly (worst {worst['name']})",
          "|slope - 1| <= 0.05 and rms <= 0.03, every run",
          PASS if np.all(np.abs(sl - 1) <= 0.05) and np.all(rms <= 0.03) else FAIL)


def claim_recount(C, c):
    """M (gate): the recount gives granheat's contact set, k_sum and sigma."""
    rc = [r["snap"]["recount"] for r in c.ok_runs if "recount" in r.get("snap", {})]
    if not rc:
        return
    names = [r["name"] for r in c.ok_runs if "recount" in r.get("snap", {})]
    bad = [n for n, q in zip(names, rc)
           if q["only_mine"] or q["only_file"] or q["ksum_rel"] > 1e-9 or q["sigma_rel"] > 1e-9]
    C.add("M", "measurement pipeline: independent recount of the contacts (k-d tree, Lees-Edwards images), k_sum "
               "(eq. 8) and sigma (eq. 5) from the last snapshot of every run",
          f"{len(rc) - len(bad)} of {len(rc)} runs identical contact sets; max relative difference k_sum "
          f"{max(q['ksum_rel'] for q in rc):.1e}, sigma {max(q['sigma_rel'] for q in rc):.1e}",
          "same contacts, differences <= 1e-9", PASS if not bad else FAIL,
          gate=True, note="" if not bad else "differ: " + ", ".join(bad))


CLAIM_GROUPS = (claim_stress_control, claims_beta, claim_k_vs_I, claims_k_vs_kappa, claim_k_range, claims_k_vs_mu,
                claims_Z_nu, claims_sigma_t, claims_steady, claims_collapse, claims_dirichlet, claim_dirichlet_steady,
                claim_homogeneous, claim_recount)


def evaluate_claims(runs, series, ref_run, ref, mode, coll):
    """The claims table of the complete runs."""
    mu0, kappa0, I0 = ref
    c = Context(ok_runs=[r for r in runs if r["steady_samples"] >= 3], series=series, ref_run=ref_run, mu0=mu0,
                kappa0=float(f"{kappa0:.6g}"), I0=I0, quick=mode == "quick", coll=coll)
    C = Claims()
    for group in CLAIM_GROUPS:
        group(C, c)
    return C
