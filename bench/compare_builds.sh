#!/usr/bin/env bash
# Two builds of granheat_bench side by side, interleaved (A, B, A, B, ...), so
# that a change of the host's speed during the run falls on both alike:
#
#   bench/compare_builds.sh BUILD_A BUILD_B [--reps R] [--steps N] [--warmup W]
#                           [--threads "1 2"] [--variants "hertz hertz_heat ..."]
#
# Every variant at every thread count, R times each build (min reported), on
# the peers' common 5000-grain packing (PEERS_SRC/common/packed.data), pinned
# to the first T cores as bench/run.sh does. Prints one row per variant and
# thread count: min us per grain-step of A and B, B / A of the mins and of the
# medians (two-thread reps scatter by several per cent); writes every run
# to $OUT (default: a temporary file, named at the end).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PEERS_SRC=${PEERS_SRC:-$ROOT/../shared/bench/peers}
DATA=${DATA:-$PEERS_SRC/common/packed.data}
REPS=5
STEPS=3000
WARMUP=500
THREADS="1 2"
VARIANTS="hertz hertz_heat full_model sheared sheared_heat"

usage() { sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; }
[[ $# -ge 2 ]] || { usage >&2; exit 2; }
A=$1 B=$2
shift 2
while [[ $# -gt 0 ]]; do
  case $1 in
    --reps) REPS=$2; shift 2 ;;
    --steps) STEPS=$2; shift 2 ;;
    --warmup) WARMUP=$2; shift 2 ;;
    --threads) THREADS=$2; shift 2 ;;
    --variants) VARIANTS=$2; shift 2 ;;
    -h | --help) usage; exit 0 ;;
    *) usage >&2; echo "compare_builds.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for build in "$A" "$B"; do
  [[ -x $build/granheat_bench ]] || { echo "compare_builds.sh: no $build/granheat_bench" >&2; exit 2; }
done
[[ -f $DATA ]] || { echo "compare_builds.sh: no packing $DATA (set DATA or PEERS_SRC)" >&2; exit 2; }
OUT=${OUT:-$(mktemp /tmp/compare_builds.XXXXXX.csv)}
echo "build,variant,threads,rep,us_per_grain_step" >"$OUT"

one() {  # build variant threads rep
  local line
  line=$(taskset -c "0-$(($3 - 1))" "$1/granheat_bench" -v "$2" -t "$3" -n "$STEPS" -w "$WARMUP" -d "$DATA" \
    2>/dev/null | grep '^BENCH ')
  echo "$1,$2,$3,$4,$(grep -o ' us_per_grain_step=[^ ]*' <<<"$line" | cut -d= -f2)" >>"$OUT"
}

for t in $THREADS; do
  for v in $VARIANTS; do
    for ((r = 1; r <= REPS; ++r)); do
      if ((r % 2)); then one "$A" "$v" "$t" "$r"; one "$B" "$v" "$t" "$r"; else one "$B" "$v" "$t" "$r"; one "$A" "$v" "$t" "$r"; fi
    done
  done
done

/usr/bin/python3 - "$OUT" "$A" "$B" <<'EOF'
import csv, statistics, sys
path, a, b = sys.argv[1:]
runs = {}
for row in csv.DictReader(open(path)):
    runs.setdefault((row["variant"], int(row["threads"]), row["build"]), []).append(float(row["us_per_grain_step"]))
print(f"A = {a}\nB = {b}\n")
print("| variant | threads | A min | B min | B / A (min) | B / A (median) |")
print("|---|---|---|---|---|---|")
for (v, t, build) in sorted(k for k in runs if k[2] == a):
    ra, rb = runs[(v, t, a)], runs.get((v, t, b), [float("nan")])
    median = statistics.median(rb) / statistics.median(ra)
    print(f"| {v} | {t} | {min(ra):.4f} | {min(rb):.4f} | {min(rb) / min(ra):.3f} | {median:.3f} |")
EOF
echo "(every run: $OUT)"
