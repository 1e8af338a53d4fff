"""Makes the granheat Python package (python/granheat/ of this checkout)
importable: the report reads the run outputs and batch summaries with it."""
import os
import sys

_PYTHON_DIR = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
if os.path.isdir(os.path.join(_PYTHON_DIR, "granheat")) and _PYTHON_DIR not in sys.path:
    sys.path.insert(0, _PYTHON_DIR)
