"""The types core's signatures share: the callbacks a long run takes, and what names a file.

Written with :mod:`typing`'s ``Optional`` and ``Union``, not ``X | None``: QGIS 3.22 on Windows
runs Python 3.9, which evaluates annotations when a function is defined.
"""

import os
from collections.abc import Callable
from typing import Union

#: Receives the run's progress as a percentage in [0, 100].
Progress = Callable[[float], None]
#: Polled between steps; True stops the run with :class:`~.errors.Cancelled`.
IsCancelled = Callable[[], bool]
#: A file name as :func:`open` and GDAL take it.
PathArg = Union[str, "os.PathLike[str]"]
