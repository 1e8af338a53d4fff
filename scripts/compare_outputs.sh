#!/usr/bin/env bash
# Bitwise comparison of two granheat binaries' outputs (for refactors that
# must not change a bit):
#
#   scripts/compare_outputs.sh run BINARY DIR     # run every case into DIR
#   scripts/compare_outputs.sh diff REF_DIR NEW_DIR
#
# The cases: configs/default.toml (1 and 2 threads, the explicit, cvode and
# steady integrators) and every configs/scenarios/*.toml at test size (as
# tests/test_scenarios.cpp shrinks them). `diff` compares every dataset and
# attribute with h5diff, after removing the attributes that may differ
# between two runs of the same binary (timings, the config file's path);
# it prints one line per case and exits 1 if any differs.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PYTHON=/usr/bin/python3
# Root attributes that are not results: wall-clock timings.
VOLATILE="wall_seconds microseconds_per_grain_step preparation_time"

QUICK=(--set preparation.relax_time=50 --set output.progress_every_seconds=1e9)
SMALL=(--set grains.count=300 --set loading.strain=0.2 --set output.every_strain=0.02
       --set output.snapshot_every_strain=0.1)
STATIC=(--set grains.count=300 --set output.every_time=1 --set output.snapshot_every_time=5)

run_case() {  # name config args...
  local bin=$1 dir=$2 name=$3 config=$4
  shift 4
  # granheat run refuses an existing output (and a stale checkpoint): remove
  # the previous run's first (not --overwrite: older binaries lack it).
  rm -f "$dir/$name.h5" "$dir/$name.h5.ckpt.h5" "$dir/$name.h5.ckpt.h5.tmp"
  (cd "$dir" && "$bin" run "$ROOT/$config" -o "$name.h5" "$@" >"$name.log" 2>&1) ||
    { echo "$name: run failed (see $dir/$name.log)"; return 1; }
  echo "$name: ran"
}

run_all() {
  local bin dir
  bin=$(realpath "$1")
  mkdir -p "$2"
  dir=$(realpath "$2")
  run_case "$bin" "$dir" default configs/default.toml
  run_case "$bin" "$dir" default_threads2 configs/default.toml --set numerics.threads=2
  run_case "$bin" "$dir" default_cvode configs/default.toml "${QUICK[@]}" "${SMALL[@]}" \
    --set 'thermal.integrator="cvode"'
  run_case "$bin" "$dir" default_steady configs/default.toml "${QUICK[@]}" "${SMALL[@]}" \
    --set 'thermal.integrator="steady"'
  run_case "$bin" "$dir" shear_heating configs/scenarios/shear_heating.toml "${QUICK[@]}" "${SMALL[@]}"
  run_case "$bin" "$dir" shear_heating_threads2 configs/scenarios/shear_heating.toml "${QUICK[@]}" "${SMALL[@]}" \
    --set numerics.threads=2
  run_case "$bin" "$dir" gradient_shear configs/scenarios/gradient_shear.toml "${QUICK[@]}" "${SMALL[@]}"
  run_case "$bin" "$dir" two_slab configs/scenarios/two_slab.toml "${QUICK[@]}" "${STATIC[@]}" \
    --set loading.duration=20 --set output.profile_bins=10
  run_case "$bin" "$dir" hot_layer_relaxation configs/scenarios/hot_layer_relaxation.toml "${QUICK[@]}" \
    "${STATIC[@]}" --set loading.duration=20
  run_case "$bin" "$dir" ambient_cooling configs/scenarios/ambient_cooling.toml "${QUICK[@]}" "${STATIC[@]}" \
    --set loading.duration=20
  run_case "$bin" "$dir" thermal_expansion_cycling configs/scenarios/thermal_expansion_cycling.toml \
    "${QUICK[@]}" --set grains.count=200 --set loading.duration=200 --set output.every_time=10 \
    --set output.snapshot_every_time=100
}

# A copy of $1 without the volatile root attributes and with the config's
# path taken out of the stored config text.
strip_copy() {
  "$PYTHON" - "$1" "$2" $VOLATILE <<'EOF'
import shutil, sys, h5py
src, dst, *volatile = sys.argv[1:]
shutil.copyfile(src, dst)
with h5py.File(dst, "r+") as f:
    for name in volatile:
        if name in f.attrs:
            del f.attrs[name]
    for name in ("config_path", "config_file"):
        if name in f.attrs:
            del f.attrs[name]
EOF
}

diff_all() {
  local ref=$1 new=$2 tmp status=0 name
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' RETURN
  for f in "$ref"/*.h5; do
    name=$(basename "$f" .h5)
    [[ "$name" == *.ckpt ]] && continue
    if [[ ! -f "$new/$name.h5" ]]; then
      echo "$name: MISSING in $new"; status=1; continue
    fi
    strip_copy "$f" "$tmp/ref.h5"
    strip_copy "$new/$name.h5" "$tmp/new.h5"
    if out=$(h5diff -c "$tmp/ref.h5" "$tmp/new.h5" 2>&1) && [[ -z "$out" ]]; then
      echo "$name: identical"
    else
      echo "$name: DIFFERS"; printf '%s\n' "$out" | head -20; status=1
    fi
  done
  return $status
}

case "${1:-}" in
  run) [[ $# -eq 3 ]] || { sed -n '2,6p' "$0"; exit 2; }; run_all "$2" "$3" ;;
  diff) [[ $# -eq 3 ]] || { sed -n '2,6p' "$0"; exit 2; }; diff_all "$2" "$3" ;;
  *) sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 2 ;;
esac
