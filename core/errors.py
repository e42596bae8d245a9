"""Exceptions raised by the library, and the poll of a cancel callback that raises one."""


class Cancelled(Exception):
    """The caller's ``is_cancelled`` callback asked the computation to stop."""


def check_cancelled(is_cancelled):
    """Raise :class:`Cancelled` if the callback ``is_cancelled`` (None: never) says to stop."""
    if is_cancelled is not None and is_cancelled():
        raise Cancelled()


class OutputError(ValueError):
    """An output cannot be written where asked: a missing or read-only folder, a full disk,
    another run writing the same file, or an output that would replace an input.  The message
    names the file and what to do; whatever the destination held before is left as it was."""
