"""The one exception the package raises for a file it cannot use."""


class GranheatFileError(OSError):
    """A file that is missing, not HDF5, truncated, or not a granheat output
    (or batch summary). str() is "'PATH': reason"; .path and .reason hold
    the two parts."""

    def __init__(self, path, reason):
        super().__init__(f"'{path}': {reason}")
        self.path = str(path)
        self.reason = reason
