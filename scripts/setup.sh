#!/usr/bin/env bash
# granheat setup: install the Debian packages it needs, build, then run or test.
#
#   scripts/setup.sh [run]       install missing deps, build Release in build/,
#                                run configs/default.toml -> granheat.h5
#   scripts/setup.sh test        install missing deps, build Release in build/,
#                                run the unit tests (ctest)
#   scripts/setup.sh --deps-only install missing deps and stop
#
# Idempotent: only missing packages are installed ('apt-get update' only when
# something is missing). Installing needs root; without root and with
# everything present it just builds. Environment: BUILD_DIR (default build),
# JOBS (default: number of cores).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-build}"
JOBS="${JOBS:-$(nproc 2>/dev/null || echo 2)}"

# Everything a developer or CI needs: toolchain, libraries, quality tools
# (clang, clang-tidy, clang-format, cppcheck, sanitizer/fuzzer runtimes,
# OpenMP for clang) and the Python post-processing stack.
PACKAGES=(
  build-essential cmake g++
  libeigen3-dev libsundials-dev libhdf5-dev libtomlplusplus-dev libcli11-dev
  libgtest-dev googletest
  clang clang-tidy clang-format cppcheck libclang-rt-14-dev libomp-dev
  python3-h5py python3-matplotlib python3-numpy python3-scipy hdf5-tools
)

log() { printf '[setup] %s\n' "$*" >&2; }
die() { printf '[setup] error: %s\n' "$*" >&2; exit 1; }

usage() {
  sed -n '2,13p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
}

missing_packages() {
  local p status
  for p in "${PACKAGES[@]}"; do
    status="$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)"
    [[ "$status" == "installed" ]] || printf '%s\n' "$p"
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
  run as root:  sudo $0 --deps-only
  or install:   sudo apt-get install ${missing[*]}"
  fi
  log "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" </dev/null
  mapfile -t missing < <(missing_packages)
  ((${#missing[@]} == 0)) || die "still missing after install: ${missing[*]}"
}

build_release() {
  log "configuring Release in ${BUILD_DIR}/"
  cmake -S "$ROOT" -B "$ROOT/$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
  log "building with ${JOBS} jobs"
  cmake --build "$ROOT/$BUILD_DIR" -j "$JOBS"
}

cmd="run"
for arg in "$@"; do
  case "$arg" in
    --deps-only) cmd="deps" ;;
    run | test) cmd="$arg" ;;
    -h | --help) usage; exit 0 ;;
    *) usage >&2; die "unknown argument: $arg" ;;
  esac
done

install_deps
case "$cmd" in
  deps) ;;
  run)
    build_release
    cd "$ROOT"
    log "running configs/default.toml -> granheat.h5 (replacing the previous one)"
    "$ROOT/$BUILD_DIR/granheat" run configs/default.toml -o granheat.h5 --overwrite
    ;;
  test)
    build_release
    log "running the unit tests"
    ctest --test-dir "$ROOT/$BUILD_DIR" --output-on-failure -j "$JOBS"
    ;;
esac
