#!/usr/bin/env bash
# Validation suite: reproduce the paper's Figs. 2-6 and the k_direct / k_sum
# cross-check (docs/validation.md).
#
#   validation/run.sh [--quick] [--jobs N] [--fresh] [--report-only] [--rebuild]
#
#   (default)      5000 grains to strain 10 (validation/mu_kappa.toml,
#                  inertial.toml, thermal_lag.toml) -> validation/out/,
#                  report validation/report/REPORT.md
#   --quick        1000 grains to strain 6, fewer points (validation/quick/)
#                  -> validation/out_quick/, report validation/report_quick/;
#                  exits non-zero when a gated claim FAILS (CI use)
#   --jobs N       runs at a time (default 1; each run uses one thread)
#   --fresh        delete the output folder first (all runs again; CI uses
#                  it with --quick so that a new binary is really tested)
#   --report-only  no simulations: only (re)write the report (safe beside a
#                  running sweep: an interim report of the complete runs)
#   --rebuild      rebuild the binary even if it exists
#
# Resumable: rerunning the same command skips complete runs and continues
# interrupted ones from their checkpoints (granheat batch --resume).
# Environment: GRANHEAT=/path/to/granheat to use a given binary instead of
# building BUILD_DIR (default <repo>/build-val).
#
# Exit codes: 0 all good; 1 runs failed or (--quick) a gated claim failed;
# 2 bad usage, build failure or report failure.
set -uo pipefail
# The whole script is one function, parsed before it runs: editing this file
# while a long sweep runs cannot change the running copy.
main() {
here="$(cd "$(dirname "$self")" && pwd)"
repo="$(cd "$here/.." && pwd)"

quick=0 jobs=1 report_only=0 rebuild=0 fresh=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --quick) quick=1 ;;
    --jobs) jobs="${2:?--jobs needs a number}"; shift ;;
    --jobs=*) jobs="${1#--jobs=}" ;;
    --report-only) report_only=1 ;;
    --fresh) fresh=1 ;;
    --rebuild) rebuild=1 ;;
    -h|--help) sed -n '2,/^set -uo/p' "$self" | sed '$d'; exit 0 ;;
    *) echo "run.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "run.sh: --jobs must be a positive integer" >&2; exit 2; }

if [[ $quick -eq 1 ]]; then
  sweeps=("$here/quick/mu_kappa.toml" "$here/quick/inertial.toml" "$here/quick/thermal_lag.toml")
  out="$here/out_quick" report="$here/report_quick" mode=quick
else
  sweeps=("$here/mu_kappa.toml" "$here/inertial.toml" "$here/thermal_lag.toml")
  out="$here/out" report="$here/report" mode=full
fi
[[ $fresh -eq 1 && $report_only -eq 1 ]] && { echo "run.sh: --fresh and --report-only exclude each other" >&2; exit 2; }
if [[ $fresh -eq 1 && -d "$out" ]]; then
  exec 9>"$out/.lock"
  flock -n 9 || { echo "run.sh: another validation run is using $out (lock $out/.lock)" >&2; exit 2; }
  find "$out" -mindepth 1 -maxdepth 1 ! -name .lock -exec rm -rf {} +
fi
mkdir -p "$out"
log="$out/run.log"
say() { printf '[validation %s] %s\n' "$(date '+%F %T')" "$*" | tee -a "$log" >&2; }

# One run.sh per output folder at a time (--report-only only reads: it may
# run beside a sweep for an interim report).
exec 9>"$out/.lock"
if [[ $report_only -eq 0 ]] && ! flock -n 9; then
  echo "run.sh: another validation run is using $out (lock $out/.lock)" >&2
  exit 2
fi

# The binary: built once in BUILD_DIR, then copied into the output folder so
# that rebuilding BUILD_DIR while a long sweep runs cannot pull the binary
# from under it (granheat batch starts every run from its own executable).
exe="$out/bin/granheat"
if [[ $report_only -eq 0 ]]; then
  if [[ -n "${GRANHEAT:-}" ]]; then
    src="$GRANHEAT"
  else
    build="${BUILD_DIR:-$repo/build-val}"
    src="$build/granheat"
    if [[ $rebuild -eq 1 || ! -x "$src" ]]; then
      say "building granheat in $build"
      if ! { cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release >>"$log" 2>&1 &&
             cmake --build "$build" -j2 --target granheat >>"$log" 2>&1; }; then
        if [[ -x "$src" ]]; then
          say "build FAILED (see $log); using the existing $src"
        else
          say "build FAILED (see $log) and no binary to fall back on"; exit 2
        fi
      fi
    fi
  fi
  [[ -x "$src" ]] || { say "no granheat binary at $src"; exit 2; }
  mkdir -p "$out/bin"
  if ! cmp -s "$src" "$exe"; then
    cp "$src" "$exe.tmp" && mv -f "$exe.tmp" "$exe"
    # what the runs are made with (the report prints it)
    {
      echo "binary=$src"
      echo "binary_time=$(date -r "$src" '+%F %T %Z')"
      echo "copied=$(date '+%F %T %Z')"
      echo "sha256=$(sha256sum "$exe" | cut -c1-16)"
      echo "git_at_copy=$(git -C "$repo" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$repo" diff --quiet 2>/dev/null || echo '+dirty')"
    } >"$out/bin/source.txt"
  fi
fi

# Machine and wall time, for the report.
start=$(date +%s)
[[ $report_only -eq 0 ]] && {
  echo "mode=$mode"
  echo "jobs=$jobs"
  echo "start=$(date -d "@$start" '+%F %T %Z')"
  echo "cores=$(nproc)"
  echo "cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
  echo "memory_gb=$(awk '/MemTotal/ {printf "%.1f", $2 / 1048576}' /proc/meminfo)"
  echo "load_at_start=$(cut -d' ' -f1-3 /proc/loadavg)"
  echo "granheat=$("$exe" --version 2>/dev/null || echo unknown)"
  echo "git=$(git -C "$repo" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$repo" diff --quiet 2>/dev/null || echo '+dirty')"
} >"$out/machine.txt" 2>/dev/null

# one line per invocation that ran simulations: start, end, jobs, load at the
# end, wall seconds (the report sums them)
record_invocation() {
  echo "$(date -d "@$1" '+%FT%T') $(date -d "@$2" '+%FT%T') jobs=$jobs load=$(cut -d' ' -f1 /proc/loadavg) $(($2 - $1))" \
    >>"$out/invocations.txt"
}

failed=0
for sweep in "${sweeps[@]}"; do
  [[ $report_only -eq 1 ]] && continue
  say "granheat batch $sweep --resume --jobs $jobs"
  # In the background so that a TERM / INT to this script reaches the batch,
  # which lets its runs checkpoint (rerun the same command to continue).
  "$exe" batch "$sweep" --resume --jobs "$jobs" > >(tee -a "$log" >&2) 2>&1 &
  batch_pid=$!
  echo "$batch_pid" >"$out/batch.pid"
  trap 'kill -TERM "$batch_pid" 2>/dev/null' TERM INT HUP
  rc=0
  wait "$batch_pid" || rc=$?
  while kill -0 "$batch_pid" 2>/dev/null; do  # woken by a signal: wait for the clean stop
    rc=0; wait "$batch_pid" || rc=$?
  done
  trap - TERM INT HUP
  rm -f "$out/batch.pid"
  if [[ $rc -ne 0 ]]; then
    say "batch $sweep exited with $rc"
    failed=1
    if [[ $rc -ge 2 ]]; then  # bad input, or stopped: do not go on
      record_invocation "$start" "$(date +%s)"
      exit "$rc"
    fi
  fi
done
end=$(date +%s)
[[ $report_only -eq 0 ]] && {
  echo "end=$(date -d "@$end" '+%F %T %Z')"
  echo "wall_seconds=$((end - start))"
  echo "load_at_end=$(cut -d' ' -f1-3 /proc/loadavg)"
} >>"$out/machine.txt"
if [[ $report_only -eq 0 ]]; then
  say "simulations: $((end - start)) s wall"
  record_invocation "$start" "$end"
fi

say "report -> $report/REPORT.md"
/usr/bin/python3 "$here/report.py" --mode "$mode" --out "$out" --report "$report" \
  ${sweeps[@]/#/--sweep=} 2>&1 | tee -a "$log" >&2
rc=${PIPESTATUS[0]}
total=$(( $(date +%s) - start ))
say "done in $total s (report exit code $rc)"
if [[ $rc -ne 0 ]]; then
  [[ $rc -eq 1 ]] && exit 1  # a gated claim failed (--quick)
  exit 2
fi
exit $failed
}
self="${BASH_SOURCE[0]}"
main "$@"
exit $?
