"""OUT.xdmf as ParaView reads it: run by scripts/check_paraview.sh under pvpython.

    pvpython --force-offscreen-rendering check_paraview.py OUT.xdmf [PNG]

Opens the XDMF with ParaView's own reader, Xdmf3ReaderT (the three temporal
collections become blocks 0, 1, 2: cell, contacts, grains; ParaView names
blocks only for grids, not for collections), checks that every snapshot is
a time step whose blocks have the point and cell counts, the array names
and the values of the HDF5 file (h5py), that Xdmf3ReaderS reads the same
points (as three pieces of one dataset), and renders the last snapshot
(grains coloured by temperature, contact lines by normal force, the sheared
cell as a wireframe) into PNG.
"""
import sys
from pathlib import Path

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import (ColorBy, ExtractBlock, GetActiveViewOrCreate, GetColorTransferFunction, GetScalarBar, Render,
                             ResetCamera, SaveScreenshot, Show, UpdatePipeline, Xdmf3ReaderS, Xdmf3ReaderT)
from vtkmodules.numpy_interface import dataset_adapter as dsa


BLOCKS = ["cell", "contacts", "grains"]  # the order of the collections in the file


def blocks(reader):
    """The reader's output blocks (the VTK objects), by collection name."""
    data = reader.GetClientSideObject().GetOutputDataObject(0)
    assert data.GetNumberOfBlocks() == len(BLOCKS), data.GetNumberOfBlocks()
    return {name: data.GetBlock(i) for i, name in enumerate(BLOCKS)}


def check(xdmf):
    h5 = xdmf.with_suffix(".h5")
    reader = Xdmf3ReaderT(FileName=[str(xdmf)])
    reader.UpdatePipelineInformation()
    pieces = Xdmf3ReaderS(FileName=[str(xdmf)])
    times = list(reader.TimestepValues) if reader.TimestepValues else []
    arrays = 0
    with h5py.File(h5, "r") as f:
        snaps = [f["snapshots"][k] for k in sorted(f["snapshots"])]
        assert len(times) == len(snaps), f"{len(times)} time steps, {len(snaps)} snapshots"
        for t, s in zip(times, snaps):
            assert t == s.attrs["time"], (t, s.attrs["time"])
            reader.UpdatePipeline(t)
            grains, contacts, cell = (dsa.WrapDataObject(blocks(reader)[k]) for k in ("grains", "contacts", "cell"))
            n, m = len(s["ids"]), len(s["contacts/pairs"])
            pieces.UpdatePipeline(t)
            assert pieces.GetDataInformation().GetNumberOfPoints() == n + 2 * m + 8
            assert grains.GetNumberOfPoints() == n and grains.GetNumberOfCells() == n
            assert contacts.GetNumberOfPoints() == 2 * m and contacts.GetNumberOfCells() == m
            assert cell.GetNumberOfPoints() == 8 and cell.GetNumberOfCells() == 1
            np.testing.assert_array_equal(grains.Points, s["positions"][()])
            np.testing.assert_array_equal(contacts.Points, s["contact_segments"][()])
            for name, dataset in [("id", "ids"), ("diameter", "diameters"), ("velocity", "velocities"),
                                  ("angular_velocity", "angular_velocities"), ("temperature", "temperature")]:
                np.testing.assert_array_equal(np.ravel(grains.PointData[name]), np.ravel(s[dataset][()]))
                arrays += 1
            for name in ["normal_force", "tangential_force", "contact_radius", "conductance", "heat_flow"]:
                np.testing.assert_array_equal(np.ravel(contacts.CellData[name]), np.ravel(s["contacts"][name][()]))
                arrays += 1
            assert cell.CellData["shear_offset"][0] == s.attrs["shear_offset"]
            np.testing.assert_array_equal(np.max(cell.Points, axis=0), [s.attrs[a] for a in ("Lx", "Ly", "Lz")])
            # VTK keeps a tensor column-major (component i + 3 j is T_ij): the
            # reader turns the row-major HDF5 tensor around.
            for name in ["sigma", "k_sum", "k_direct"]:
                np.testing.assert_array_equal(np.ravel(cell.CellData[name]), np.ravel(s[name][()], order="F"))
                arrays += 1
    print(f"ParaView {servermanager.vtkSMProxyManager.GetParaViewSourceVersion()}: Xdmf3ReaderT read "
          f"{len(times)} time steps of {xdmf.name}, {arrays} arrays equal to h5py")
    return reader, times


def render(reader, time, png):
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [800, 600]
    view.ViewTime = time
    view.OrientationAxesVisibility = 1
    view.Background = [1, 1, 1]
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    parts = {}
    for index, name in enumerate(BLOCKS):
        part = ExtractBlock(Input=reader, Selectors=[f"/Root/Block{index}"])
        parts[name] = part
        UpdatePipeline(time, part)
    box = Show(parts["cell"], view)
    box.SetRepresentationType("Wireframe")
    ColorBy(box, None)
    box.AmbientColor = box.DiffuseColor = [0.2, 0.2, 0.2]
    box.LineWidth = 2
    lines = Show(parts["contacts"], view)
    ColorBy(lines, ("CELLS", "normal_force", "Magnitude"))
    lines.LineWidth = 2
    force = GetColorTransferFunction("normal_force")
    force.ApplyPreset("Inferno (matplotlib)", True)
    grains = Show(parts["grains"], view)
    grains.SetRepresentationType("Point Gaussian")
    grains.ScaleByArray = 1
    grains.SetScaleArray = ["POINTS", "diameter"]
    grains.ScaleTransferFunction.Points = [0.0, 0.0, 0.5, 0.0, 10.0, 10.0, 0.5, 0.0]  # radius = d / 2
    grains.GaussianRadius = 0.5
    grains.ShaderPreset = "Sphere"
    grains.Opacity = 0.5
    # Tensor mode: three temperature fields; the second has its gradient along y.
    ColorBy(grains, ("POINTS", "temperature", "Y"))
    temperature = GetColorTransferFunction("temperature")
    temperature.ApplyPreset("Cool to Warm", True)
    for lut, title, where in [(temperature, "temperature, field 1", [0.86, 0.55]),
                              (force, "|normal force|", [0.86, 0.08])]:
        bar = GetScalarBar(lut, view)
        bar.Title, bar.ComponentTitle = title, ""
        bar.TitleColor = bar.LabelColor = [0.1, 0.1, 0.1]
        bar.WindowLocation = "Any Location"
        bar.Position = where
        bar.ScalarBarLength = 0.38
        bar.Visibility = 1
    view.CameraPosition = [-1.0, 0.6, 3.0]
    view.CameraFocalPoint = [0, 0, 0]
    view.CameraViewUp = [0, 1, 0]
    ResetCamera(view)
    Render(view)
    SaveScreenshot(str(png), view, ImageResolution=[800, 600])
    print(f"rendered the snapshot at t = {time:g} into {png}")


def main():
    xdmf = Path(sys.argv[1]).resolve()
    reader, times = check(xdmf)
    if len(sys.argv) > 2:
        render(reader, times[-1], Path(sys.argv[2]))


if __name__ == "__main__":
    main()
