#!/usr/bin/env bash
# OUT.xdmf in ParaView's own XDMF reader (issue 26), outside the default
# test run (ParaView is large):
#
#   scripts/check_paraview.sh [BUILD_DIR] [PNG]
#
# Runs a small thermal run of configs/default.toml with BUILD_DIR/granheat
# (default build/), opens its XDMF with pvpython (Xdmf3ReaderT, and
# Xdmf3ReaderS for the point count; under xvfb-run), checks every time
# step's points, cells, array names and values against the HDF5 file, and
# renders the last snapshot into PNG (default docs/images/paraview_last_snapshot.png).
# The run's snapshots are compressed (output.compression): ParaView reads
# them through its HDF5 with the deflate filter.
# Needs Debian's paraview (pvpython) with python3-h5py. Exit 0 when all holds.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${1:-$ROOT/build}
PNG=${2:-$ROOT/docs/images/paraview_last_snapshot.png}
command -v pvpython >/dev/null || { echo "check_paraview.sh: no pvpython (Debian: apt-get install paraview)" >&2; exit 2; }
[ -x "$BUILD/granheat" ] || { echo "check_paraview.sh: no $BUILD/granheat (build first)" >&2; exit 2; }
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
"$BUILD/granheat" run "$ROOT/configs/default.toml" -o "$WORK/run.h5" \
  --set grains.count=400 --set loading.strain=0.5 --set output.every_strain=0.05 \
  --set output.snapshot_every_strain=0.1 --set preparation.relax_time=50 \
  --set output.progress_every_seconds=1e9 --set output.compression=true >"$WORK/run.log" 2>&1 || { cat "$WORK/run.log" >&2; exit 1; }
mkdir -p "$(dirname "$PNG")"
# Rendering needs an X server (Debian's ParaView has no EGL/OSMesa): a
# virtual one when xvfb-run is there, else ParaView's offscreen window.
if command -v xvfb-run >/dev/null; then
  xvfb-run -a pvpython "$ROOT/scripts/check_paraview.py" "$WORK/run.xdmf" "$PNG"
else
  pvpython --force-offscreen-rendering "$ROOT/scripts/check_paraview.py" "$WORK/run.xdmf" "$PNG"
fi
# A palette PNG is a third of the size (Pillow, if present).
/usr/bin/python3 -c "import sys; from PIL import Image; Image.open(sys.argv[1]).convert('RGB').quantize(256).save(sys.argv[1], optimize=True)" "$PNG" 2>/dev/null || true
echo "check_paraview.sh: OK"
