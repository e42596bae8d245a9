"""Exceptions raised by the library."""


class Cancelled(Exception):
    """The caller's ``is_cancelled`` callback asked the computation to stop."""


class OutputError(ValueError):
    """An output cannot be written where asked: a missing or read-only folder, a full disk,
    another run writing the same file, or an output that would replace an input.  The message
    names the file and what to do; whatever the destination held before is left as it was."""
