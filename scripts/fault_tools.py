"""Helpers of scripts/fault_injection.sh: inspect, compare and damage HDF5 files.

  fault_tools.py check FILE            print the root `status`; exit 1 if any
                                       dataset cannot be read or a timeseries
                                       value is not finite
  fault_tools.py same A B              exit 0 if every dataset and non-timing
                                       attribute of A equals B's, bit for bit
  fault_tools.py corrupt FILE SEED N   overwrite N bytes at a seeded random
                                       offset past the superblock; print it
  fault_tools.py nan FILE DATASET      set the first element of DATASET to NaN
  fault_tools.py unlink FILE DATASET   remove DATASET ("LAST" in its path: the
                                       last member of that group)
  fault_tools.py status FILE           print the root `status` (or "unreadable")

Run with Debian's /usr/bin/python3 (h5py, numpy).
"""
import os
import random
import sys

import h5py
import numpy as np

# Attributes that differ between identical runs (wall-clock timings).
VOLATILE = {"wall_seconds", "microseconds_per_grain_step", "preparation_time"}


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def status(path):
    try:
        with h5py.File(path, "r") as f:
            return text(f.attrs.get("status", "none"))
    except Exception:  # any reason the file does not open is "unreadable"
        return "unreadable"


def check(path):
    bad = []
    with h5py.File(path, "r") as f:

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                data = obj[()]
                if name.startswith("timeseries/") and np.issubdtype(data.dtype, np.floating):
                    if not np.all(np.isfinite(data)):
                        bad.append(name + ": non-finite")

        f.visititems(visit)
        print(text(f.attrs.get("status", "none")))
    for b in bad:
        print(b, file=sys.stderr)
    return 1 if bad else 0


def items(path):
    out = {}
    with h5py.File(path, "r") as f:

        def visit(name, obj):
            for key, value in obj.attrs.items():
                if key not in VOLATILE:
                    out["@" + name + "/" + key] = np.asarray(value).tobytes()
            if isinstance(obj, h5py.Dataset):
                out[name] = np.asarray(obj[()]).tobytes()

        for key, value in f.attrs.items():
            if key not in VOLATILE:
                out["@/" + key] = np.asarray(value).tobytes()
        f.visititems(visit)
    return out


def same(a, b):
    ia, ib = items(a), items(b)
    differ = sorted(k for k in set(ia) | set(ib) if ia.get(k) != ib.get(k))
    for k in differ[:10]:
        print("differs:", k, file=sys.stderr)
    return 1 if differ else 0


def corrupt(path, seed, count):
    size = os.path.getsize(path)
    rng = random.Random(seed)
    offset = rng.randrange(96, size - count)  # past the superblock
    with open(path, "r+b") as f:
        f.seek(offset)
        old = f.read(count)
        new = bytes(b ^ rng.randrange(1, 256) for b in old)
        f.seek(offset)
        f.write(new)
    print(offset)
    return 0


def nan(path, dataset):
    with h5py.File(path, "r+") as f:
        data = f[dataset]
        flat = np.asarray(data[()], dtype=float).reshape(-1)
        flat[0] = np.nan
        data[...] = flat.reshape(data.shape)
    return 0


def unlink(path, dataset):
    with h5py.File(path, "r+") as f:
        if "LAST" in dataset:
            group, rest = dataset.split("LAST", 1)
            dataset = group + sorted(f[group.rstrip("/")].keys())[-1] + rest
        del f[dataset]
    return 0


def main(argv):
    command = argv[1]
    if command == "check":
        return check(argv[2])
    if command == "same":
        return same(argv[2], argv[3])
    if command == "corrupt":
        return corrupt(argv[2], int(argv[3]), int(argv[4]))
    if command == "nan":
        return nan(argv[2], argv[3])
    if command == "unlink":
        return unlink(argv[2], argv[3])
    if command == "status":
        print(status(argv[2]))
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
