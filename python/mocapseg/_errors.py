"""The exceptions and the warning class of mocapseg. Each message is the one line the command line prints
after "mocapseg: " (file, byte offset or line, and what was expected)."""


class MocapsegError(ValueError):
    """A file that cannot be read (damaged, unsupported, asking for absurd memory) or a request that does not
    fit the data: the command line's exit 1."""


class UsageError(MocapsegError):
    """An option value outside its range, an unknown value, or a combination of options that makes no sense:
    the command line's exit 2 (its message names the flag, e.g. ``--max-error``, for ``max_error=``)."""


class MocapsegOSError(MocapsegError, OSError):
    """The operating system refused (no such file, permission denied...); ``errno`` is set when it said."""


class MocapsegWarning(UserWarning):
    """A non-fatal problem the reader or the analysis found (what the command line prints as a warning)."""
