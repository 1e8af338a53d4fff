"""python3 -m granheat_report (from validation/): the same as validation/report.py."""
import sys

from .cli import main

sys.exit(main())
