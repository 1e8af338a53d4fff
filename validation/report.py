#!/usr/bin/python3
"""Validation report (entry point; the code is the package granheat_report/
beside this file). Same command line as always:

    /usr/bin/python3 validation/report.py --mode full|quick --out OUT_DIR \
        --report REPORT_DIR --sweep=SWEEP.toml [--sweep=...]

Exit code: 0; 1 in --mode quick when a gated claim FAILS; 2 on an error
(no readable run at all). `--help` for all options.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from granheat_report.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
