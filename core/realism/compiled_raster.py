"""The narrowing of a raster's bounds to float32 compiled (:mod:`..compiled`): the same bounds as
:func:`.raster._representable`, in one pass instead of six.  Import this module only when
:func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import numpy as np

from ..compiled import jit


@jit
def narrowed_to_float32(lo, hi):
    """``[lo, hi]`` narrowed to its smallest and largest float32 values, as :func:`.raster._representable`."""
    low = np.empty(len(lo), np.float32)
    high = np.empty(len(hi), np.float32)
    up, down = np.float32(np.inf), np.float32(-np.inf)
    for i in range(len(lo)):
        a, b = np.float32(lo[i]), np.float32(hi[i])
        if a < lo[i]:
            a = np.float32(np.nextafter(a, up))
        if b > hi[i]:
            b = np.float32(np.nextafter(b, down))
        if a > b:
            a, b = b, a
        low[i], high[i] = a, b
    return low, high
