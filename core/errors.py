"""Exceptions raised by the library, and the poll of a cancel callback that raises one.

Every failure the library reports is a :class:`DemSimplifierError`, of one of four kinds, so
that a caller catches what it means: :class:`InputError` (fix the input and run again),
:class:`OutputError` (choose another destination), :class:`Cancelled` (the caller asked to
stop) and :class:`InternalError` (a bug: report it).  The QGIS plugin turns each into a
``QgsProcessingException`` in one place (``plugin.algorithm.DemAlgorithm.core_errors``).

:class:`InputError` and :class:`OutputError` are also ``ValueError``, and :class:`InternalError`
a ``RuntimeError``, as the library raised before this hierarchy, so that code catching those
still catches them.
"""


class DemSimplifierError(Exception):
    """The root of the library's exceptions: catch it to handle every failure the library
    reports, as opposed to a failure of Python itself (``MemoryError``, ``KeyboardInterrupt``)."""


class InputError(DemSimplifierError, ValueError):
    """An input cannot be used as given: a parameter out of range or of an unknown choice, a
    raster GDAL cannot read, points or triangles that no TIN or partition can be made of, or a
    missing optional package or interpreter the request needs.  The message names the problem
    and what to change; nothing was written.  The caller shows the message and lets the user
    fix the input."""


class OutputError(DemSimplifierError, ValueError):
    """An output cannot be written where asked: a missing or read-only folder, a full disk,
    another run writing the same file, or an output that would replace an input.  The message
    names the file and what to do; whatever the destination held before is left as it was.  The
    caller shows the message and lets the user choose another destination."""


class Cancelled(DemSimplifierError):
    """The caller's ``is_cancelled`` callback asked the computation to stop.  No output was
    written; the caller reports the cancel, not a failure."""


class InternalError(DemSimplifierError, RuntimeError):
    """The library broke one of its own guarantees, whatever the input: an independent check
    found a result outside ε, or an algorithm reached a state it rules out.  Nothing was written.
    It is a bug: the caller shows the message and asks for a report with the data that shows it."""


def check_cancelled(is_cancelled):
    """Raise :class:`Cancelled` if the callback ``is_cancelled`` (None: never) says to stop."""
    if is_cancelled is not None and is_cancelled():
        raise Cancelled()
