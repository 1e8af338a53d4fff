"""Validation report: the paper's Figs. 2-6, the k_direct / k_sum cross-check
and the PHYSICS.md 7 claims table, from the outputs of the validation sweeps.

    /usr/bin/python3 validation/report.py --mode full|quick --out OUT_DIR \\
        --report REPORT_DIR --sweep=SWEEP.toml [--sweep=...]

Reads every run output (OUT.h5) of the sweeps with the granheat Python
package (python/granheat); steady-state means and their
autocorrelation-corrected standard errors are computed here with the
estimator of granheat batch (granheat.steady_statistics, Sokal's automatic
window), including for derived quantities (ratios, projections) that the
batch summary does not hold; the batch summary (granheat.read_summary) is
read to cross-check our means against granheat's own.

Exit code: 0; 1 in --mode quick when a gated claim FAILS; 2 on an error
(no readable run at all).
"""
import argparse
import os
import sys
import time

from .claims import FAIL, INCONCLUSIVE, NA, PASS, collapse, evaluate_claims
from .figures import make_figures
from .runs import close, group_series, load_runs, unique_runs
from .writer import write_partial_report, write_report


def parse_args(argv=None):
    p = argparse.ArgumentParser(prog="report.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--mode", choices=["full", "quick"], default="full")
    p.add_argument("--out", required=True, help="output folder of run.sh (machine.txt, invocations.txt)")
    p.add_argument("--report", required=True, help="report folder")
    p.add_argument("--sweep", action="append", required=True)
    p.add_argument("--reference", default="0.4,1e-3,0.1", help="mu,kappa,I of the reference run")
    return p.parse_args(argv)


def reference_run(complete, ref):
    for r in complete:
        if close(r["mu"], ref[0]) and close(r["kappa"], ref[1]) and close(r["I"], ref[2]):
            return r
    print("report.py: the reference run (mu %g, kappa %g, I %g) is not complete yet" % ref, file=sys.stderr)
    return complete[0] if complete else None


def print_summary(a, claims):
    print(f"report.py: {os.path.join(a.report, 'REPORT.md')}: "
          + ", ".join(f"{s} {sum(1 for r in claims.rows if r['status'] == s)}" for s in (PASS, FAIL, INCONCLUSIVE, NA)),
          file=sys.stderr)
    for r in claims.rows:
        print(f"  {r['status']:12s} {r['id']:16s} {r['paper']}: {r['ours']}", file=sys.stderr)


def exit_code(a, claims, uniq):
    """--quick: 1 when a gated claim FAILS or a run is not complete."""
    if a.mode != "quick":
        return 0
    failures = claims.gated_failures()
    if failures:
        print("report.py: gated claims FAILED: " + ", ".join(r["id"] for r in failures), file=sys.stderr)
        return 1
    missing = [r for r in uniq if not r["complete"]]
    if missing:
        print(f"report.py: {len(missing)} runs not complete", file=sys.stderr)
        return 1
    return 0


def main(argv=None):
    a = parse_args(argv)
    t0 = time.time()
    ref = tuple(float(f"{float(x):.6g}") for x in a.reference.split(","))
    os.makedirs(a.report, exist_ok=True)
    log = []
    runs, _, xcheck = load_runs(a.sweep, log)
    if not runs:
        print("report.py: no readable run outputs", file=sys.stderr)
        for line in log:
            print("  " + line, file=sys.stderr)
        return 2
    uniq = unique_runs(runs, log)
    # only complete runs enter the figures and claims; partial ones are listed;
    # the thermal_lag sweep's runs (the reference point at another thermal
    # time scale) only enter the k_direct section
    ok = [r for r in uniq if r["complete"] and r["steady_samples"] >= 3]
    lag_runs = [r for r in ok if r.get("sweep") == "thermal_lag.toml"]
    complete = [r for r in ok if r.get("sweep") != "thermal_lag.toml"]
    partial = [r for r in uniq if not (r["complete"] and r["steady_samples"] >= 3)]
    series = group_series(complete, ref)
    ref_run = reference_run(complete, ref)
    if ref_run is None:
        print("report.py: no complete run yet", file=sys.stderr)
        write_partial_report(a, uniq, log)
        return 2 if a.mode == "quick" else 0
    coll = {"n": collapse(complete, "n"), "total": collapse(complete, "total")}
    claims = evaluate_claims(complete, series, ref_run, ref, a.mode, coll)
    figs = make_figures(a.report, complete, series, ref_run, ref, coll)
    write_report(a, complete, partial, uniq, series, ref_run, ref, claims, coll, figs, xcheck, log, t0, lag_runs)
    print_summary(a, claims)
    return exit_code(a, claims, uniq)
