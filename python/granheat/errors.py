"""The exceptions the package raises: a file it cannot use, a steady window
with no rows."""


class GranheatFileError(OSError):
    """A file that is missing, not HDF5, truncated, or not a granheat output
    (or batch summary). str() is "'PATH': reason"; .path and .reason hold
    the two parts."""

    def __init__(self, path, reason):
        super().__init__(f"'{path}': {reason}")
        self.path = str(path)
        self.reason = reason


class NoSteadyRowsError(ValueError):
    """A steady window that starts after the run's last row. str() is "no
    steady rows after strain X (the run ends at strain Y)"; .from_strain and
    .last_strain (None without rows) hold the two."""

    def __init__(self, from_strain, last_strain):
        ends = "has no rows" if last_strain is None else f"ends at strain {last_strain:g}"
        super().__init__(f"no steady rows after strain {from_strain:g} (the run {ends})")
        self.from_strain = from_strain
        self.last_strain = last_strain
