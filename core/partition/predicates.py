"""Exact orientation of many point triples at once (scattered points, Delaunay merges).

The float determinant of each turn decides where it exceeds its rounding bound or is exactly zero;
the rest (near-collinear triples: slivers, grid points on an edge) are decided in rational
arithmetic by :func:`.geometry.orientation`, which is exact for binary floats.
"""

import numpy as np

from .geometry import orientation

# Bound on the rounding of a 2x2 determinant of coordinate differences, relative to the sum of its
# two products' magnitudes (Shewchuk's ccwerrboundA is 3.3e-16, with room for one more rounding).
DETERMINANT_ROUNDING = 8.0 * np.finfo(np.float64).eps


def orientation_signs(a, b, c):
    """Exact signs of the turns ``a[i] -> b[i] -> c[i]``.

    Parameters
    ----------
    a, b, c : ndarray of float64, shape (k, 2)

    Returns
    -------
    ndarray of int8, shape (k,)
        +1 counter-clockwise, 0 collinear, -1 clockwise.
    """
    det, _, doubtful = turn_with_bound(a, b, c)
    sign = np.sign(det).astype(np.int8)
    resolve_orientation(a, b, c, sign, doubtful)
    return sign


def turn_with_bound(a, b, c):
    """The float turn determinants ``(b - a) x (c - a)``, a bound on their rounding error, and
    where that bound leaves the sign in doubt.

    Returns
    -------
    det, bound : ndarray of float64, shape (k,)
    doubtful : ndarray of bool, shape (k,)
        ``|det| <= bound``, except where a zero coordinate difference in each product makes the
        determinant exactly zero.
    """
    u, v = b - a, c - a
    first, second = u[:, 0] * v[:, 1], u[:, 1] * v[:, 0]
    det = first - second
    exactly_zero = ((u[:, 0] == 0) | (v[:, 1] == 0)) & ((u[:, 1] == 0) | (v[:, 0] == 0))
    bound = DETERMINANT_ROUNDING * (np.abs(first) + np.abs(second)) + np.finfo(np.float64).tiny
    return det, bound, (np.abs(det) <= bound) & ~exactly_zero


def resolve_orientation(a, b, c, sign, which):
    """Decide ``sign`` exactly where ``which``, in place."""
    for i in np.flatnonzero(which):
        sign[i] = orientation(*(tuple(map(float, p[i])) for p in (a, b, c)))
