"""REPORT.md: header (runs, binary, machine), claims table, findings,
k_direct vs k_sum, figures, per-run table, eq. 14 fits, cross-check with
summary.csv, log. Each section is a function returning its lines."""
import math
import os
import re
import time

import numpy as np

from .claims import FAIL, INCONCLUSIVE
from .runs import close, err, snap, val
from . import causes
from .text import fmt, fmt_time, md_table


def read_kv(path):
    d = {}
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                if "=" in line:
                    k, v = line.rstrip("\n").split("=", 1)
                    d[k] = v
    return d


def read_invocations(out):
    ip = os.path.join(out, "invocations.txt")
    if not os.path.exists(ip):
        return []
    with open(ip) as f:
        return [l.split() for l in f if l.strip() and not l.startswith("#")]


def repository_relative(path):
    """A path inside this checkout relative to it (the report names no machine's folders)."""
    root = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
    full = os.path.normpath(os.path.abspath(path))
    return os.path.relpath(full, root) if full.startswith(root + os.sep) else os.path.basename(full)


def header(a, complete, partial, allruns, ref_run, ref, lag_runs):
    """Title, binary, runs, machine and wall times."""
    mach = read_kv(os.path.join(a.out, "machine.txt"))
    inv = read_invocations(a.out)
    L = []
    title = "Validation report" + (" (--quick)" if a.mode == "quick" else "")
    L.append(f"# {title}: Rognon et al. EPL 2010, Figs. 2-6, and the k_direct / k_sum cross-check\n")
    src = read_kv(os.path.join(a.out, "bin", "source.txt"))
    if "binary" in src:
        src["binary"] = repository_relative(src["binary"])
    L.append(f"Generated {time.strftime('%Y-%m-%d %H:%M:%S %Z')} by `validation/report.py` "
             f"(`validation/run.sh{' --quick' if a.mode == 'quick' else ''}`); granheat {ref_run['version']}, binary "
             f"{src.get('binary', '?')} (built {src.get('binary_time', '?')}, sha256 {src.get('sha256', '?')}..., "
             f"working tree {src.get('git_at_copy', mach.get('git', '?'))} when it was taken for these runs).\n")
    n_total = len(allruns) - len(lag_runs)
    L.append(f"Runs: {len(complete)} complete of {n_total}" + (f" (plus {len(lag_runs)} thermal-lag run)" if lag_runs else "")
             + (f" ({len(partial)} not complete: " + ", ".join(f"{r['name']} [{r['status']}, strain {r['strain_reached']:.2f}]" for r in partial) + ")" if partial else "")
             + f". {complete[0]['N']} grains, strain {complete[0]['strain_total']:g}, steady window from strain "
             f"{complete[0]['steady_from']:g}, reference run mu {ref[0]:g}, kappa {ref[1]:g}, I {ref[2]:g}.\n")
    cpu_total = sum(r["wall_total"] for r in allruns if math.isfinite(r["wall_total"]))
    inv_wall = sum(float(x[-1]) for x in inv if x and re.match(r"^[0-9.]+$", x[-1])) if inv else math.nan
    L.append(f"Machine: {mach.get('cores', '?')} cores ({mach.get('cpu', '?')}), {mach.get('memory_gb', '?')} GB, "
             f"shared with other users (load average at start {mach.get('load_at_start', '?')}, at end "
             f"{mach.get('load_at_end', '?')}); {mach.get('jobs', '?')} run(s) at a time, one thread each. "
             f"Wall time of the simulations: {fmt_time(inv_wall)} over {len(inv)} invocation(s) of run.sh "
             f"(last: {mach.get('start', '?')} to {mach.get('end', '?')}); sum of the runs' own wall times "
             f"{fmt_time(cpu_total)}; "
             f"speed {np.nanmedian([r['us_per_grain_step'] for r in allruns]):.2f} µs per grain-step (median).\n")
    return L


def claims_section(claims, with_causes=False):
    L = ["## Claims (PHYSICS.md 7)\n"]
    L.append("Tolerances are written in the claim functions of `validation/granheat_report/claims.py` (three were refined after the "
             "first runs, each said in its row or in docs/validation.md); ± values are one autocorrelation-corrected "
             "standard error of the steady mean (Sokal window). Threshold tests (x within a tolerance): PASS when "
             "x ± 2 SE is inside, FAIL when x ± 2 SE is outside, INCONCLUSIVE when the statistics do not decide. "
             "Trend tests: FAIL when a step between neighbouring points goes the wrong way by more than 2 combined SE, "
             "PASS when the end-to-end change goes the claimed way by more than 2 SE, INCONCLUSIVE otherwise. Rows "
             "marked (gate) make `run.sh --quick` exit non-zero when they FAIL.\n")
    rows = [[c["id"], c["status"] + (" (gate)" if c["gate"] else ""), c["paper"], c["ours"], c["tol"], c["note"]]
            for c in claims.rows]
    header = ["#", "result", "paper / PHYSICS.md", "ours", "tolerance", "note"]
    if with_causes:  # the full report: each FAIL's cause from the controlled studies (causes.py)
        header.append(causes.COLUMN)
        for r, c in zip(rows, claims.rows):
            r.append(causes.cause_cell(c["id"], c["status"]))
    L.append(md_table(header, rows) + "\n")
    if with_causes:
        L.extend(causes.findings_lines())
    return L


def findings(complete, series, ref_run, ref, claims):
    """Plain statements about what the data show (generated, so they stay in
    sync with the numbers); the investigation of failures is in
    docs/validation.md and in the lead's report."""
    out = [finding_reference(ref_run)]
    if complete:
        out.append(finding_beta(complete, ref_run))
    rs = series[("I",)]
    if len(rs) >= 2:
        out.append(finding_I(rs))
    zs = [(k[1], series[k][0]) for k in sorted(x for x in series if x[0] == "mu") if series[k]]
    if zs:
        out.append(finding_Z(zs, series[("I",)], ref))
    fails = [c for c in claims.rows if c["status"] == FAIL]
    if fails:
        out.append("- FAILED: " + "; ".join(f"{c['id']} ({c['paper']})" for c in fails) + ".")
    inc = [c for c in claims.rows if c["status"] == INCONCLUSIVE]
    if inc:
        out.append("- INCONCLUSIVE (not resolved by the statistics): " + "; ".join(c["id"] for c in inc) + ".")
    out.append("")
    return out


def finding_reference(r):
    return (f"- Reference run ({r['name']}): sigma_yy/target {fmt(val(r, 'syy'), err(r, 'syy'))}, "
            f"mu_eff = |sigma_xy|/sigma_yy {fmt(val(r, 'mu_eff'), err(r, 'mu_eff'), 3)}, Z {fmt(val(r, 'Z'), err(r, 'Z'))} "
            f"(non-rattlers {fmt(val(r, 'Z_nonrattler'), err(r, 'Z_nonrattler'))}, rattler fraction "
            f"{fmt(val(r, 'rattler_fraction'), err(r, 'rattler_fraction'), 3)}), nu {fmt(val(r, 'nu'), err(r, 'nu'))}, "
            f"k1 {fmt(val(r, 'k1'), err(r, 'k1'))}, k2 {fmt(val(r, 'k2'), err(r, 'k2'))}, k_zz {fmt(val(r, 'k_zz'), err(r, 'k_zz'))}, "
            f"kinetic sigma_yy/target {fmt(val(r, 'skin_yy'), err(r, 'skin_yy'), 3)}.")


def finding_beta(complete, r):
    """beta: the deviation from 45 deg is the normal-stress difference of the x-y block."""
    wb = max(complete, key=lambda q: abs(val(q, "beta_sigma") - 45))
    return (f"- beta: tan(2 (beta - 45 deg)) = (sigma_yy - sigma_xx) / (2 |sigma_xy|) exactly, so beta != 45 "
            f"is a normal-stress difference in the shear plane. Reference run: beta_sigma "
            f"{fmt(val(r, 'beta_sigma'), err(r, 'beta_sigma'), 3)}, (sigma_xx - sigma_yy)/target "
            f"{fmt(val(r, 'N1'), err(r, 'N1'), 2)}; largest deviation {wb['name']}: beta_sigma "
            f"{fmt(val(wb, 'beta_sigma'), err(wb, 'beta_sigma'), 3)}, (sigma_xx - sigma_yy)/target "
            f"{fmt(val(wb, 'N1'), err(wb, 'N1'), 2)}, |sigma_xy|/target {fmt(val(wb, 'sxy'), err(wb, 'sxy'), 3)}. "
            f"With the kinetic stress added: reference {fmt(val(r, 'beta_sigma_total'), err(r, 'beta_sigma_total'), 3)}, "
            f"{wb['name']} {fmt(val(wb, 'beta_sigma_total'), err(wb, 'beta_sigma_total'), 3)}. beta_k follows "
            f"beta_sigma_n (reference beta_sigma_n {fmt(val(r, 'beta_sigma_n'), err(r, 'beta_sigma_n'), 3)}, "
            f"beta_k {fmt(val(r, 'beta_k'), err(r, 'beta_k'), 3)}).")


def finding_I(rs):
    """I dependence: what eq. 14 predicts from nu Z and sigma^n."""
    lo, hi = rs[0], rs[-1]
    parts = []
    for i in (1, 2):
        meas = val(hi, f"k{i}") / val(lo, f"k{i}")
        pred = (val(hi, "muZ") / val(lo, "muZ")) ** (2 / 3) * (val(hi, f"sigma_n{i}") / val(lo, f"sigma_n{i}")) ** (2 / 3)
        parts.append(f"k{i}(I={hi['I']:g})/k{i}(I={lo['I']:g}) = {meas:.3f}, eq. 14 with b = 2/3 predicts {pred:.3f}")
    return (f"- I dependence: nu Z goes from {val(lo, 'muZ'):.3f} to {val(hi, 'muZ'):.3f} (Z {val(lo, 'Z'):.3f} to "
            f"{val(hi, 'Z'):.3f}, nu {val(lo, 'nu'):.4f} to {val(hi, 'nu'):.4f}) and sigma^n_2/sigma_yy from "
            f"{val(lo, 'sigma_n2'):.3f} to {val(hi, 'sigma_n2'):.3f} between I = {lo['I']:g} and {hi['I']:g}; "
            + "; ".join(parts) + ".")


def finding_Z(zs, Is, ref):
    """Z at the lowest friction of every mu series, and its trends."""
    s = "- Z at the lowest friction: " + ", ".join(
        f"kappa {kap:g} (mu {q['mu']:g}): Z {val(q, 'Z'):.3f}, non-rattlers {val(q, 'Z_nonrattler'):.3f}, "
        f"rattlers {100 * val(q, 'rattler_fraction'):.1f} %" for kap, q in zs)
    if len(zs) > 1:
        s += f"; Z {'rises' if val(zs[-1][1], 'Z') > val(zs[0][1], 'Z') else 'falls'} with kappa"
    if len(Is) > 1:
        s += (f" and {'falls' if val(Is[-1], 'Z') < val(Is[0], 'Z') else 'rises'} with I "
              f"(mu {ref[0]:g}: Z {val(Is[0], 'Z'):.3f} at I {Is[0]['I']:g}, "
              f"{val(Is[-1], 'Z'):.3f} at I {Is[-1]['I']:g})")
    return s + "."


def direct_section(complete, lag_runs):
    """k_direct vs k_sum: ranges, the steady snapshot networks, the thermal lag run."""
    kr = [r for r in complete if "ratio1" in r["st"]]
    if not kr:
        return []
    L = ["## k_direct vs k_sum\n"]
    r1 = [val(r, "ratio1") for r in kr]
    r2 = [val(r, "ratio2") for r in kr]
    rc1 = [val(r, "ratio_c1") for r in kr]
    rc2 = [val(r, "ratio_c2") for r in kr]
    L.append(f"Over {len(kr)} runs: k_direct1/k1 = {min(r1):.4f} .. {max(r1):.4f}, k_direct2/k2 = "
             f"{min(r2):.4f} .. {max(r2):.4f} (total flux); conductive flux only: {min(rc1):.4f} .. {max(rc1):.4f} "
             f"and {min(rc2):.4f} .. {max(rc2):.4f}. Advective share of the flux along G: "
             f"{min(val(r, 'adv_mean') for r in kr):.4f} .. {max(val(r, 'adv_mean') for r in kr):.4f} "
             "(mean over the three gradients). Asymmetry of the run's k_direct, |k_xy - k_yx| / k_direct1: "
             f"{min(val(r, 'kd_asym') for r in kr):.4f} .. {max(val(r, 'kd_asym') for r in kr):.4f} (the steady "
             "network field gives a symmetric tensor).\n")
    L.extend(steady_network_lines(kr))
    for lr in lag_runs:
        same = [r for r in kr if close(r["mu"], lr["mu"]) and close(r["kappa"], lr["kappa"]) and close(r["I"], lr["I"])]
        if same:
            L.append(thermal_lag_line(lr, same[0]))
    return L


def steady_network_lines(kr):
    sr1 = [snap(r, "snap_ratio1")[0] for r in kr]
    sr2 = [snap(r, "snap_ratio2")[0] for r in kr]
    lag1 = [snap(r, "snap_dyn_over_steady1")[0] for r in kr]
    lag2 = [snap(r, "snap_dyn_over_steady2")[0] for r in kr]
    if not any(math.isfinite(v) for v in sr1):
        return []
    L = ["Exact steady field of the frozen contact network of every steady snapshot (solved in report.py, "
         "independent of granheat's integrators; the limit of slow shear or fast heat relaxation): "
         f"k_steady1/k1 = {np.nanmin(sr1):.4f} .. {np.nanmax(sr1):.4f}, k_steady2/k2 = "
         f"{np.nanmin(sr2):.4f} .. {np.nanmax(sr2):.4f}. The run's own (dynamic) k_direct at the same "
         f"snapshots over k_steady: {np.nanmin(lag1):.4f} .. {np.nanmax(lag1):.4f} (eigenvalue 1), "
         f"{np.nanmin(lag2):.4f} .. {np.nanmax(lag2):.4f} (eigenvalue 2): above 1 where the temperature "
         "field lags the rearranging network (the larger, the larger the runs' thermal.time_scale).\n"]
    rows = []
    for r in sorted(kr, key=lambda r: (r["I"], r["kappa"], r["mu"])):
        rows.append([r["name"], f"{r['mu']:g}", f"{r['kappa']:g}", f"{r['I']:g}",
                     fmt(val(r, "ratio1"), err(r, "ratio1")), fmt(*snap(r, "snap_ratio1")),
                     fmt(*snap(r, "snap_dyn_over_steady1")),
                     fmt(val(r, "ratio2"), err(r, "ratio2")), fmt(*snap(r, "snap_ratio2")),
                     fmt(*snap(r, "snap_dyn_over_steady2")),
                     fmt(val(r, "adv_mean"), err(r, "adv_mean"), 3), r["snap"].get("snap_ratio1", {}).get("n", 0)])
    L.append(md_table(["run", "mu", "kappa", "I", "kd1/k1 (run)", "k_steady1/k1", "kd1/k_steady1",
                       "kd2/k2 (run)", "k_steady2/k2", "kd2/k_steady2", "adv share", "snapshots"], rows) + "\n")
    return L


def thermal_lag_line(lr, r0):
    """The thermal_lag run lr beside the run r0 with the same mechanics."""
    return (f"Thermal lag check ({lr['name']}, thermal.time_scale = {lr['time_scale']:g}, i.e. heat capacities "
            f"{1 / lr['time_scale']:g} x smaller, same mechanics as {r0['name']}): k_direct1/k1 = "
            f"{fmt(val(lr, 'ratio1'), err(lr, 'ratio1'))} (time scale {r0['time_scale']:g}: {fmt(val(r0, 'ratio1'), err(r0, 'ratio1'))}; "
            f"steady network {fmt(*snap(r0, 'snap_ratio1'))}), k_direct2/k2 = {fmt(val(lr, 'ratio2'), err(lr, 'ratio2'))} "
            f"(time scale {r0['time_scale']:g}: {fmt(val(r0, 'ratio2'), err(r0, 'ratio2'))}; steady network "
            f"{fmt(*snap(r0, 'snap_ratio2'))}); its own snapshots: k_direct/k_steady = "
            f"{fmt(*snap(lr, 'snap_dyn_over_steady1'))} and {fmt(*snap(lr, 'snap_dyn_over_steady2'))} "
            f"(time scale {r0['time_scale']:g}: {fmt(*snap(r0, 'snap_dyn_over_steady1'))} and {fmt(*snap(r0, 'snap_dyn_over_steady2'))}); "
            f"advective share {fmt(val(lr, 'adv_mean'), err(lr, 'adv_mean'), 3)}. The mechanics is unchanged "
            f"(k1 {fmt(val(lr, 'k1'), err(lr, 'k1'))} vs {fmt(val(r0, 'k1'), err(r0, 'k1'))}).\n")


def figures_section(figs):
    """Each figure under its number, its caption below it."""
    L = ["## Figures\n"]
    for fn, cap in figs:
        number, _, _ = cap.partition(":")
        L.append(f"### {number}\n\n![{number}]({fn})\n\n*{cap}.*\n")
    return L


def runs_section(allruns):
    L = ["## Runs (steady means ± 1 SE)\n"]
    rows = []
    for r in sorted(allruns, key=lambda r: (r["I"], r["kappa"], r["mu"])):
        ok = r["complete"] and r["steady_samples"] >= 3
        g = lambda k, d=4: fmt(val(r, k), err(r, k), d) if ok and k in r["st"] else "-"  # noqa: E731
        rows.append([r["name"], f"{r['mu']:g}", f"{r['kappa']:g}", f"{r['I']:g}", r["status"], r["steady_samples"],
                     g("syy"), g("Z"), g("nu"), g("k1"), g("k2"), g("sigma_n1"), g("sigma_n2"),
                     g("beta_sigma", 3), g("beta_k", 3), g("ratio1"), g("ratio2"),
                     fmt(*snap(r, "snap_ratio1")), fmt(*snap(r, "snap_ratio2")), g("adv_mean", 3),
                     f"{r['wall_total']:.0f}"])
    L.append(md_table(["run", "mu", "kappa", "I", "status", "rows", "sigma_yy/target", "Z", "nu", "k1", "k2",
                       "sigma^n_1/syy", "sigma^n_2/syy", "beta_sigma", "beta_k", "kd1/k1", "kd2/k2",
                       "steady kd1/k1", "steady kd2/k2", "adv share", "wall s"],
                      rows) + "\n")
    return L


def eq14_section(complete, ref_run, coll):
    L = ["## Eq. 14 fits\n"]
    rows = []
    for w, lab in (("n", "sigma^n"), ("total", "sigma (total)")):
        c = coll[w]
        if "b" not in c:
            continue
        rows.append([lab, f"{c['C']:.4f} (ln C ± {c['se_lnC']:.3f})", f"{c['b']:.3f} ± {c['se_b']:.3f}",
                     f"{100 * c['scatter']:.2f} %", f"{c['C_23']:.4f}", f"{100 * c['scatter_23']:.2f} %",
                     f"{c['C_0']:.4f}", f"{100 * c['scatter_0']:.2f} %"])
    L.append(md_table(["stress", "C (fit)", "b (fit)", "rms scatter", "C (b = 2/3)", "scatter (b = 2/3)",
                       "C (b = 0, eq. 13)", "scatter (b = 0)"], rows) + "\n")
    f13 = [r["f13"] for r in complete if math.isfinite(r["f13"])]
    if f13:
        L.append(f"Theory (PHYSICS.md 3, equal grains): C = 2 pi^(-2/3) <f^(1/3)> = {2 * math.pi ** (-2 / 3):.4f} x "
                 f"<f^(1/3)>; from the steady snapshots <f^(1/3)> = {min(f13):.3f} .. {max(f13):.3f} over the runs "
                 f"(reference {ref_run['f13']:.3f}), i.e. C_theory = {2 * math.pi ** (-2 / 3) * min(f13):.3f} .. "
                 f"{2 * math.pi ** (-2 / 3) * max(f13):.3f} (polydispersity 0.2 is ignored by this estimate).\n")
    return L


def crosscheck_section(xcheck):
    L = ["## Cross-check with granheat batch summary.csv\n"]
    if not xcheck:
        L.append("summary.csv missing or without the compared columns (see the log below).\n")
        return L
    dm = max(abs(t - m) / max(abs(m), 1e-300) for _, _, t, m, _, _ in xcheck)
    ds = [abs(st_ - sm) / sm for _, _, _, _, st_, sm in xcheck if math.isfinite(st_) and sm > 0]
    L.append(f"{len(xcheck)} means (k1, Z, nu, k_direct1 of every run) compared: largest relative difference of the "
             f"means {dm:.2e}; of the standard errors {max(ds) if ds else math.nan:.2e}.\n")
    return L


def write_report(a, complete, partial, allruns, series, ref_run, ref, claims, coll, figs, xcheck, log, t0,
                 lag_runs=()):
    L = header(a, complete, partial, allruns, ref_run, ref, lag_runs)
    L.extend(claims_section(claims, with_causes=a.mode == "full"))
    L.append("## Findings\n")
    L.extend(findings(complete, series, ref_run, ref, claims))
    L.extend(direct_section(complete, lag_runs))
    L.extend(figures_section(figs))
    L.extend(runs_section(allruns))
    L.extend(eq14_section(complete, ref_run, coll))
    L.extend(crosscheck_section(xcheck))
    if log:
        L.append("## Log\n")
        L.extend(f"- {l}" for l in log)
        L.append("")
    L.append(f"\nReport written in {time.time() - t0:.0f} s.\n")
    with open(os.path.join(a.report, "REPORT.md"), "w") as f:
        f.write("\n".join(L))


def write_partial_report(a, runs, log):
    with open(os.path.join(a.report, "REPORT.md"), "w") as f:
        f.write("# Validation report (incomplete)\n\nNo complete run yet.\n\n")
        f.write(md_table(["run", "status", "strain reached"], [[r["name"], r["status"], f"{r['strain_reached']:.2f}"] for r in runs]))
        f.write("\n\n" + "\n".join(f"- {l}" for l in log) + "\n")
