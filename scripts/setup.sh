#!/usr/bin/env bash
# granheat setup: install the Debian packages it needs, build, then run or test.
#
#   scripts/setup.sh [run]       install what building and running need, build
#                                Release in build/, run configs/default.toml -> granheat.h5
#   scripts/setup.sh test        also what the tests need (GoogleTest, scipy,
#                                hdf5-tools); build Release in build/, run the
#                                unit tests (ctest)
#   scripts/setup.sh dev         also the developer tools (clang, clang-tidy,
#                                clang-format, cppcheck, sanitizer runtimes,
#                                lammps, meshio, paraview, xvfb, slurm-wlm,
#                                munge: the quality gates and the checks that
#                                use other programs); then as test
#   scripts/setup.sh MODE --deps-only   install MODE's missing packages and stop
#
# Each mode installs its own packages and those of the modes above it.
# Idempotent: only missing packages are installed ('apt-get update' only when
# something is missing). Installing needs root; without root and with
# everything present it just builds. Environment: BUILD_DIR (default build),
# JOBS (default: number of cores).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build}"
JOBS="${JOBS:-$(nproc 2>/dev/null || echo 2)}"

# Building and running: the toolchain, the libraries, the OpenMP runtime
# (GCC's libgomp) and the Python post-processing of the outputs.
RUN_PACKAGES=(
  build-essential cmake g++ libgomp1
  libeigen3-dev libsundials-dev libhdf5-dev libtomlplusplus-dev libcli11-dev
  python3-h5py python3-matplotlib python3-numpy
)
# The unit tests (ctest): GoogleTest, scipy (validation report tests),
# h5diff / h5dump.
TEST_PACKAGES=(libgtest-dev googletest python3-scipy hdf5-tools)
# Developer tools: the quality gates (.ci/gates: clang, clang-tidy,
# clang-format, cppcheck, sanitizer/fuzzer runtimes, OpenMP for clang), the
# checks against other programs (LAMMPS, meshio, ParaView under xvfb) and
# the Slurm check (scripts/check_slurm.sh).
DEV_PACKAGES=(
  clang clang-tidy clang-format cppcheck libclang-rt-14-dev libomp-dev
  lammps python3-meshio paraview xvfb slurm-wlm munge
)
PACKAGES=()

log() { printf '[setup] %s\n' "$*" >&2; }
die() { printf '[setup] error: %s\n' "$*" >&2; exit 1; }

usage() {
  sed -n '2,21p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
}

missing_packages() {
  local p
  for p in "${PACKAGES[@]}"; do
    installed "$p" || printf '%s\n' "$p"
  done
}

install_deps() {
  command -v dpkg-query >/dev/null 2>&1 || die "dpkg-query not found: this script supports Debian/Ubuntu only"
  local missing
  mapfile -t missing < <(missing_packages)
  if ((${#missing[@]} == 0)); then
    log "all ${#PACKAGES[@]} packages present"
    return 0
  fi
  if [[ "$(id -u)" -ne 0 ]]; then
    die "missing packages: ${missing[*]}
  run as root:  sudo $0 $mode --deps-only
  or install:   sudo apt-get install ${missing[*]}"
  fi
  log "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" </dev/null
  mapfile -t missing < <(missing_packages)
  ((${#missing[@]} == 0)) || die "still missing after install: ${missing[*]}"
}

build_release() {  # build_release TESTS(ON|OFF) [TARGET]
  log "configuring Release in ${BUILD_DIR}/ (tests $1)"
  cmake -S "$ROOT" -B "$ROOT/$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DGRANHEAT_TESTS="$1"
  log "building ${2:-everything} with ${JOBS} jobs"
  cmake --build "$ROOT/$BUILD_DIR" -j "$JOBS" ${2:+--target "$2"}
}

installed() { [[ "$(dpkg-query -W -f='${db:Status-Status}' "$1" 2>/dev/null || true)" == "installed" ]]; }

mode="run"
deps_only=0
for arg in "$@"; do
  case "$arg" in
    --deps-only) deps_only=1 ;;
    run | test | dev) mode="$arg" ;;
    -h | --help) usage; exit 0 ;;
    *) usage >&2; die "unknown argument: $arg" ;;
  esac
done
PACKAGES=("${RUN_PACKAGES[@]}")
[[ "$mode" == run ]] || PACKAGES+=("${TEST_PACKAGES[@]}")
[[ "$mode" == dev ]] && PACKAGES+=("${DEV_PACKAGES[@]}")

install_deps
((deps_only == 0)) || exit 0
case "$mode" in
  run)
    # Only the binary; the tests too if a build with them is wanted and
    # GoogleTest is there (a build directory of 'test' keeps its tests).
    tests=OFF
    installed libgtest-dev && tests=ON
    build_release "$tests" granheat
    cd "$ROOT"
    log "running configs/default.toml -> granheat.h5 (replacing the previous one)"
    "$ROOT/$BUILD_DIR/granheat" run configs/default.toml -o granheat.h5 --overwrite
    ;;
  test | dev)
    build_release ON
    log "running the unit tests"
    ctest --test-dir "$ROOT/$BUILD_DIR" --output-on-failure -j "$JOBS"
    ;;
esac
