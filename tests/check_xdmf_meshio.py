#!/usr/bin/python3
"""The XDMF of a granheat run as meshio reads it (ctest Xdmf.MeshioReadsTheSnapshots).

    check_xdmf_meshio.py GRANHEAT_BINARY CONFIG

Runs a small thermal run, plain and with output.compression (the
snapshots stored with shuffle + deflate), then opens each temporal collection of OUT.xdmf
(grains, contacts, cell) with meshio.xdmf.TimeSeriesReader and checks the
point and cell counts, the array names and the values against h5py. meshio
reads the last collection of a file, so each collection is also written
alone into a file of its own beside the output. Exit 77 (skipped) without
meshio or h5py.
"""
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

try:
    import h5py
    import meshio
    import numpy as np
except ImportError as e:
    print(f"skipped: {e} (Debian: python3-meshio python3-h5py)")
    sys.exit(77)


def run(binary, config, out, compression):
    args = [binary, "run", config, "-o", str(out), "--set", "grains.count=120", "--set", "loading.strain=0.3",
            "--set", "output.every_strain=0.05", "--set", "output.snapshot_every_strain=0.1",
            "--set", "preparation.relax_time=50", "--set", f"output.compression={str(compression).lower()}"]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def collection_alone(xdmf, name):
    """A copy of xdmf with only the temporal collection `name`."""
    tree = ET.parse(xdmf)
    domain = tree.getroot().find("Domain")
    for grid in list(domain):
        if grid.get("Name") != name:
            domain.remove(grid)
    path = xdmf.with_name(f"{xdmf.stem}_{name}.xdmf")
    tree.write(path)
    return path


def main():
    binary, config = sys.argv[1], sys.argv[2]
    for compression in (False, True):
        check(binary, config, compression)


def check(binary, config, compression):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.h5"
        run(binary, config, out, compression)
        xdmf = out.with_suffix(".xdmf")
        root = ET.parse(xdmf).getroot()
        assert root.tag == "Xdmf" and root.get("Version") == "3.0"
        names = [g.get("Name") for g in root.find("Domain")]
        assert names == ["cell", "contacts", "grains"], names
        with h5py.File(out, "r") as f:
            snaps = [f["snapshots"][k] for k in sorted(f["snapshots"])]
            assert len(snaps) >= 3
            assert (snaps[0]["positions"].compression == "gzip") == compression
            checks = 0

            # The whole file: meshio takes its last collection, the grains.
            with meshio.xdmf.TimeSeriesReader(xdmf) as reader:
                points, cells = reader.read_points_cells()
                assert reader.num_steps == len(snaps)
                np.testing.assert_array_equal(points, snaps[0]["positions"][()])

            with meshio.xdmf.TimeSeriesReader(collection_alone(xdmf, "grains")) as reader:
                points, cells = reader.read_points_cells()
                n = len(snaps[0]["ids"])
                assert points.shape == (n, 3), points.shape
                assert cells[0].type == "vertex" and len(cells[0].data) == n
                for k, s in enumerate(snaps):
                    t, point_data, _ = reader.read_data(k)
                    assert t == s.attrs["time"]
                    assert sorted(point_data) == sorted(["id", "diameter", "velocity", "angular_velocity",
                                                         "temperature"]), sorted(point_data)
                    for name, dataset in [("id", "ids"), ("diameter", "diameters"), ("velocity", "velocities"),
                                          ("angular_velocity", "angular_velocities"),
                                          ("temperature", "temperature")]:
                        np.testing.assert_array_equal(point_data[name], s[dataset][()])
                        checks += 1
                    assert point_data["temperature"].shape == (n, 3)

            with meshio.xdmf.TimeSeriesReader(collection_alone(xdmf, "contacts")) as reader:
                points, cells = reader.read_points_cells()
                m = len(snaps[0]["contacts/pairs"])
                assert m > 0
                assert points.shape == (2 * m, 3), points.shape
                assert cells[0].type == "line" and cells[0].data.shape == (m, 2)
                ends = points.reshape(m, 2, 3)
                x = snaps[0]["positions"][()]
                pairs = snaps[0]["contacts/pairs"][()]
                np.testing.assert_array_equal(ends[:, 0], x[pairs[:, 0]])
                np.testing.assert_allclose(ends[:, 1] - ends[:, 0], snaps[0]["contacts/branch"][()], atol=1e-12)
                for k, s in enumerate(snaps):
                    t, _, cell_data = reader.read_data(k)
                    assert t == s.attrs["time"]
                    assert sorted(cell_data) == ["conductance", "contact_radius", "heat_flow", "normal_force",
                                                 "tangential_force"], sorted(cell_data)
                    assert cell_data["heat_flow"][0].shape == (len(s["contacts/pairs"]), 3)
                    for name in cell_data:
                        np.testing.assert_array_equal(cell_data[name][0], s["contacts"][name][()])
                        checks += 1

            with meshio.xdmf.TimeSeriesReader(collection_alone(xdmf, "cell")) as reader:
                points, cells = reader.read_points_cells()
                assert points.shape == (8, 3) and cells[0].type == "hexahedron"
                s0 = snaps[0]
                lx, ly, lz = (s0.attrs[a] for a in ("Lx", "Ly", "Lz"))
                np.testing.assert_array_equal(points.min(axis=0), [0, 0, 0])
                np.testing.assert_array_equal(points.max(axis=0), [lx, ly, lz])
                x = snaps[0]["positions"][()]
                assert (x >= points.min(axis=0)).all() and (x < points.max(axis=0)).all()  # the box holds the grains
                for k, s in enumerate(snaps):
                    t, _, cell_data = reader.read_data(k)
                    assert t == s.attrs["time"]
                    assert cell_data["shear_offset"][0][0] == s.attrs["shear_offset"]
                    for name in ["sigma", "sigma_kin", "k_sum", "k_direct", "k_direct_cond"]:
                        np.testing.assert_array_equal(np.ravel(cell_data[name][0]), np.ravel(s[name][()]))
                        checks += 1
        kind = "compressed" if compression else "plain"
        print(f"meshio read {len(snaps)} snapshots of {xdmf.name} ({kind}): {checks} arrays equal to h5py")


if __name__ == "__main__":
    main()
