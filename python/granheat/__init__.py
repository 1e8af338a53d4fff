"""Reading granheat outputs (needs h5py and numpy; matplotlib for .plot).

    import granheat
    run = granheat.open("granheat.h5")
    run.timeseries["k_sum"][:, 1, 1]       # named numpy arrays, rows first
    run.timeseries.column("k_direct_yy")   # one scalar column by summary name
    run.config["material"]["friction"]     # the resolved config, a dict
    run.snapshots[-1]["positions"]         # snapshots, read on access
    run.steady(from_strain=3.0)["k1"]      # mean, stderr as `granheat batch`
    granheat.read_summary("out/sweep")     # a batch's summary.h5 / .csv

A missing, non-HDF5, truncated or foreign file raises GranheatFileError
(an OSError) naming the file and the reason; a steady window after the
run's last row (steady_rows) NoSteadyRowsError (a ValueError)."""
from .errors import GranheatFileError, NoSteadyRowsError
from .output import Run, Snapshot, Timeseries, open  # noqa: A004
from .steady import (CUMULATIVE, SteadyStatistics, report_quantities, split_components, steady_rate, steady_rows,
                     steady_statistics)
from .summary import Summary, read_summary

__all__ = ["CUMULATIVE", "GranheatFileError", "NoSteadyRowsError", "Run", "Snapshot", "SteadyStatistics", "Summary",
           "Timeseries", "open", "read_summary", "report_quantities", "split_components", "steady_rate", "steady_rows",
           "steady_statistics"]
