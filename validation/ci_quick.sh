#!/usr/bin/env bash
# CI entry of the validation suite (for .ci/run): the --quick validation from
# scratch (1000 grains, 12 runs, 3-10 min on 2 cores plus the build if no
# binary exists), failing when a gated claim of validation/report_quick/
# REPORT.md FAILS or a run fails. Uses the binary CI has just built
# (build/granheat, from scripts/setup.sh) when it exists, otherwise
# validation/run.sh builds build-val/. First the unit tests of the report's
# numerics (validation/tests, a few seconds): exit 2 when one fails.
#   bash validation/ci_quick.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
if [[ -z "${GRANHEAT:-}" && -x build/granheat ]]; then
  export GRANHEAT="$PWD/build/granheat"
fi
/usr/bin/python3 -m unittest discover -s validation/tests -q ||
  { echo "ci_quick.sh: validation/tests FAILED (report numerics)" >&2; exit 2; }
exec bash validation/run.sh --quick --fresh --jobs "${JOBS:-2}"
