#!/usr/bin/env bash
# Classifies libFuzzer artifacts by re-running each one alone:
#
#   fuzz/triage.sh FUZZER ARTIFACT...
#
# Prints one line per artifact, "<class> <artifact> <kind> <frame>", where
# <frame> is the first stack frame outside the sanitizer / libFuzzer / libc
# runtime, and <class> is
#   ours     the report is in granheat code: our frame first, a sanitizer
#            report in instrumented code (UBSan, leaks not suppressed), the
#            harness's own finding (abort with a message), an uncaught
#            exception, or a memory error on a buffer that we allocated;
#   libhdf5  the crash, hang or out-of-memory is inside libhdf5 (and, for a
#            heap error, the bad buffer was allocated by libhdf5): an
#            upstream bug, see fuzz/README.md;
#   flaky    the input does not reproduce alone.
# The full report of each artifact is kept next to it as ARTIFACT.log.
# Exit status: 1 if any artifact is "ours", else 0.
#
# Environment: ASAN_OPTIONS / UBSAN_OPTIONS / LSAN_OPTIONS as for the fuzzer
# (.ci/gates sets them), TRIAGE_TIMEOUT (seconds per input, default 30).
set -uo pipefail

if (($# < 2)); then
  sed -n '2,22p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
fuzzer="$1"
shift
per_input="${TRIAGE_TIMEOUT:-30}"

# Frames that belong to the runtime rather than to the code under test.
runtime='__asan|__lsan|__ubsan|__sanitizer|__interceptor|__interception|fuzzer::|libFuzzer|in (malloc|calloc|realloc|free|posix_memalign|aligned_alloc)( |$)|operator new|operator delete|libc\.so|libm\.so|libstdc\+\+\.so|libgcc_s|__libc_|__cxa_|std::terminate|in _start|in (raise|abort|gsignal)( |$)| (math|sysdeps|nptl|signal|stdlib|csu)/'

# First stack frame after the line matching $2 (an ERE) in report file $1,
# skipping runtime frames; empty if none. A frame of the fuzzer executable
# without a source location is runtime too (a sanitizer interceptor such as
# strdup, or libFuzzer): our code is always built with -g.
first_frame() {
  awk -v start="$2" -v runtime="$runtime" -v exe="($(readlink -f "$fuzzer")+0x" '
    !found && $0 ~ start { found = 1; next }
    found && /^[[:space:]]*#[0-9]+ / {
      in_stack = 1
      if ($0 !~ runtime && index($0, exe) == 0) { sub(/^[[:space:]]+/, ""); print; exit }
      next
    }
    found && in_stack && !/^[[:space:]]*#[0-9]+ / { exit }
  ' "$1"
}

ours=0
for artifact in "$@"; do
  log="$artifact.log"
  timeout -k 10 $((per_input + 60)) "$fuzzer" -timeout="$per_input" -rss_limit_mb=2048 "$artifact" >"$log" 2>&1
  rc=$?
  kind="" class="" frame=""
  if ((rc == 0)); then
    class=flaky kind="no report alone"
  elif grep -q 'ERROR: LeakSanitizer' "$log"; then
    kind=leak class=ours  # libhdf5-internal leaks are suppressed (fuzz/lsan.supp)
    frame="$(first_frame "$log" 'leak of')"
  elif grep -q 'runtime error:' "$log"; then
    kind=ubsan class=ours
    frame="$(grep -m1 'runtime error:' "$log")"
  elif grep -Eq '^(fuzz_[a-z0-9_]+): ' "$log"; then
    kind=finding class=ours
    frame="$(grep -Em1 '^fuzz_[a-z0-9_]+: ' "$log")"
  elif grep -q 'terminate called' "$log"; then
    kind="uncaught exception" class=ours
    frame="$(grep -m1 -A1 'terminate called' "$log" | tr '\n' ' ')"
  else
    if grep -q 'ERROR: libFuzzer: timeout' "$log"; then
      kind=timeout
      frame="$(first_frame "$log" 'ERROR: libFuzzer: timeout|ALARM: working on the last Unit')"
      [[ -n "$frame" ]] || frame="$(first_frame "$log" 'AlarmCallback')"
    elif grep -q 'ERROR: libFuzzer: out-of-memory' "$log"; then
      kind=oom
      frame="$(first_frame "$log" 'ERROR: libFuzzer: out-of-memory')"
    elif grep -q 'ERROR: AddressSanitizer' "$log"; then
      kind="$(grep -Eom1 'SUMMARY: AddressSanitizer: [A-Za-z-]+' "$log" | sed 's/.*: //')"
      frame="$(first_frame "$log" 'ERROR: AddressSanitizer')"
    else
      kind="$(grep -Eom1 'ERROR: [A-Za-z]+: [a-z -]+' "$log" || echo "exit $rc")"
      frame="$(first_frame "$log" 'ERROR: ')"
    fi
    if [[ "$frame" == *libhdf5* ]]; then
      class=libhdf5
      # A heap error on a buffer allocated outside libhdf5 (by us) is ours.
      if grep -q 'allocated by thread' "$log"; then
        alloc="$(first_frame "$log" 'allocated by thread')"
        [[ -z "$alloc" || "$alloc" == *libhdf5* ]] || class=ours
      fi
    else
      class=ours
    fi
  fi
  [[ "$class" == ours ]] && ours=1
  printf '%-8s %s %s | %s\n' "$class" "$artifact" "$kind" "${frame:0:200}"
done
exit "$ours"
