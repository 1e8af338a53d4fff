"""One granheat run output (OUT.h5), opened read-only: the root attributes,
the resolved config as a dict, the time series as named numpy arrays, the
snapshots (with their contacts) read lazily, and the steady-state
statistics of the time series as `granheat batch` computes them."""
import builtins
import os
import re
import tomllib

# A run that is still going holds its output open: read it without HDF5's lock.
os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")
import h5py  # noqa: E402
import numpy as np  # noqa: E402

from .errors import GranheatFileError  # noqa: E402
from .steady import CUMULATIVE, split_components, steady_rate, steady_statistics  # noqa: E402

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def _attr_value(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v


def open_hdf5(path, what):
    """h5py.File(path, 'r') with the reason of a failure in words: missing,
    not a regular file, not HDF5, truncated or otherwise unreadable."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise GranheatFileError(path, "no such file")
    if not os.path.isfile(path):
        raise GranheatFileError(path, "not a regular file")
    with builtins.open(path, "rb") as f:
        head = f.read(len(HDF5_SIGNATURE))
    if head != HDF5_SIGNATURE:
        raise GranheatFileError(path, f"not an HDF5 file (expected a {what})")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        reason = str(e)
        m = re.search(r"eof = (\d+).*stored_eof = (\d+)", reason)
        if m:
            raise GranheatFileError(path, f"truncated HDF5 file: {m.group(1)} of its {m.group(2)} bytes "
                                    "(cut short while copied or written)") from None
        raise GranheatFileError(path, f"unreadable HDF5 file ({reason})") from None


class Timeseries(dict):
    """Dataset name -> numpy array, rows first (T, T x 3 x 3, T x F x 3, ...),
    cut to the rows of `strain` (a run killed while writing a row leaves
    some datasets one row longer). Names also read as attributes."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"no time series '{name}' (have: {', '.join(sorted(self))})") from None

    def column(self, name):
        """One scalar column by its summary name: 'sigma_xy', 'k_direct_yy',
        'q_cond_f1_y', 'Z', ..."""
        for dataset, data in self.items():
            if name == dataset or name.startswith(dataset + "_"):
                cols = split_components(dataset, data)
                if name in cols:
                    return cols[name]
        raise KeyError(f"no time-series column '{name}'")

    def columns(self):
        """Every scalar column, in the batch summary's order."""
        out = {}
        for dataset in sorted(self):
            out.update(split_components(dataset, self[dataset]))
        return out


class Snapshot:
    """One snapshot group: .attrs (time, strain, Lx, Ly, Lz, shear_offset),
    datasets read on access (snap['positions'], snap['contacts/pairs'],
    snap.contacts['normal_force']); `name in snap` as for an h5py group."""

    def __init__(self, run, name):
        self._run = run
        self.name = name
        self._group = run.file["snapshots"][name]
        self.attrs = {k: _attr_value(v) for k, v in self._group.attrs.items()}

    @property
    def strain(self):
        return float(self.attrs.get("strain", np.nan))

    @property
    def time(self):
        return float(self.attrs.get("time", np.nan))

    def __contains__(self, key):
        return key in self._group

    def keys(self):
        return list(self._group.keys())

    def __getitem__(self, key):
        if key not in self._group or not isinstance(self._group[key], h5py.Dataset):
            raise KeyError(f"'{self._run.path}': snapshot {self.name} has no dataset '{key}'")
        return self._group[key][()]

    @property
    def contacts(self):
        """Contact datasets as a dict of arrays (pairs, branch,
        contact_radius, normal_force, tangential_force); empty without."""
        if "contacts" not in self._group:
            return {}
        return {k: v[()] for k, v in self._group["contacts"].items()}

    def __repr__(self):
        return f"<granheat snapshot {self.name} strain {self.strain:g}>"


class Snapshots:
    """The run's snapshots in order, opened on access: len(), [k], iteration."""

    def __init__(self, run):
        self._run = run
        self.names = sorted(run.file["snapshots"].keys()) if "snapshots" in run.file else []

    def __len__(self):
        return len(self.names)

    def __getitem__(self, k):
        return Snapshot(self._run, self.names[k])

    def __iter__(self):
        for name in self.names:
            yield Snapshot(self._run, name)

    def strains(self):
        return np.array([s.strain for s in self])


class Run:
    """A granheat output opened with granheat.open(path). Use as a context
    manager or call close(); snapshots are read from the open file."""

    def __init__(self, path):
        self.path = os.fspath(path)
        self.file = open_hdf5(self.path, "granheat output")
        try:
            self._check()
            self.attrs = {k: _attr_value(v) for k, v in self.file.attrs.items()}
            try:
                self.config = tomllib.loads(_text(self.file.attrs["config"]))
            except tomllib.TOMLDecodeError as e:
                raise GranheatFileError(self.path, f"root attribute 'config' is not TOML ({e})") from None
            self.timeseries = self._read_timeseries()
            self.snapshots = Snapshots(self)
        except BaseException:
            self.file.close()
            raise

    def _check(self):
        missing = [a for a in ("granheat_version", "config") if a not in self.file.attrs]
        if missing:
            raise GranheatFileError(self.path, "an HDF5 file but not a granheat output (no root attribute "
                                    + " or ".join(f"'{a}'" for a in missing) + ")")

    def _read_timeseries(self):
        ts = Timeseries()
        self._raw_timeseries = {}  # every row of every dataset, for steady()
        if "timeseries" not in self.file:
            return ts
        raw = {k: v[()] for k, v in self.file["timeseries"].items() if isinstance(v, h5py.Dataset)}
        self._raw_timeseries = raw
        rows = raw["strain"].shape[0] if "strain" in raw else 0
        for k, v in raw.items():
            ts[k] = v[:rows]
        return ts

    # --------------------------------------------------------------------
    @property
    def status(self):
        """'complete', 'running' (killed, or still going), 'interrupted' or
        'failed: <reason>'."""
        return str(self.attrs.get("status", "running"))

    @property
    def target_stress(self):
        return float(self.attrs["normal_stress"])

    def steady(self, from_strain=None):
        """Steady-state statistics of every time-series column over the rows
        with strain >= from_strain (default: half of loading.strain, as
        `granheat batch` without steady_from_strain): column name ->
        SteadyStatistics(samples, mean, std, stderr, tau_int); the cumulative
        external_work and heat_generated as their rate over the window
        (external_work_rate, heat_generated_rate: steady_rate). The same
        numbers as the batch summary (summary.h5) of this run."""
        if from_strain is None:
            from_strain = 0.5 * float(self.config.get("loading", {}).get("strain", 0.0))
        raw = self._raw_timeseries
        if "strain" not in raw:
            return {}
        keep = np.flatnonzero(raw["strain"] >= from_strain)
        def window(col):
            return col[keep[keep < col.shape[0]]]

        out = {}
        for dataset in sorted(raw):
            for name, col in split_components(dataset, raw[dataset]).items():
                if name in CUMULATIVE:
                    out[f"{name}_rate"] = steady_rate(window(raw["time"]), window(col))
                else:
                    out[name] = steady_statistics(window(col))
        return out

    def about(self, name):
        """(description, units) of a root attribute ('kappa') or a dataset
        ('timeseries/k_sum', 'snapshots/000000/contacts/heat_flow') as the
        file stores them (docs/output.md); KeyError if it has none."""
        if name in self.file.attrs:
            obj = self.file.get(f"attribute_info/{name}")
        else:
            obj = self.file.get(name)
        if obj is None or "units" not in obj.attrs or "description" not in obj.attrs:
            raise KeyError(f"'{self.path}' describes no '{name}' (outputs of schema_version >= 1 do)")
        return _text(obj.attrs["description"]), _text(obj.attrs["units"])

    def close(self):
        self.file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        rows = self.timeseries["strain"].shape[0] if "strain" in self.timeseries else 0
        return f"<granheat run '{self.path}' {self.status}, {rows} rows, {len(self.snapshots)} snapshots>"


def open(path):  # noqa: A001 (granheat.open, as h5py.File / tarfile.open)
    """Open a granheat output: a Run (raises GranheatFileError with the
    file and the reason for a missing, non-HDF5, truncated or foreign file)."""
    return Run(path)
