"""Greedy insertion on scattered points: the ε-TIN for point sets above the partition engine's
exact limit.

The method of Garland & Heckbert (and of core/tin on grids), on scipy's Delaunay triangulation:
start from the convex hull's corners and, in rounds, insert into every triangle the point farthest
outside its elevation interval, until every point is within it.  A vertex is an input point at
the middle of its interval.  No size guarantee: ε only (Agarwal & Suri's ε-approximation condition,
Section 1, checked at every point).

Qhull decides in floating point relative to the coordinates' magnitude, so every geometric kernel
here runs on :func:`local_coordinates` (projected or geographic coordinates far from the origin
would otherwise lose the points' layout to rounding).  Even there Qhull merges points within about
1e-13 of the extent of each other, more in tight clusters (``Delaunay.coplanar``): such a point is
not a vertex, and is checked like any other point inside a triangle; if it needs to be a vertex, it
is refused by name.  Qhull's triangles are checked in exact arithmetic (orientation, each edge once
in each direction): points collinear or cocircular to within rounding, where Qhull's floating
point output is no triangulation, are refused with advice rather than returned as a wrong TIN.
"""

import math

import numpy as np
from scipy.spatial import ConvexHull, Delaunay, QhullError

from ..errors import InputError, InternalError, check_cancelled
from ..partition.predicates import orientation_signs

DEGENERATE_MESSAGE = (
    "the points are collinear or cocircular to within rounding (nearly on one line, or a grid with "
    "noise in the last digits of its coordinates), where Qhull's triangulation is not valid in exact "
    "arithmetic: round the coordinates (e.g. to a millimetre), or add points off the line"
)


def local_coordinates(xy):
    """Points centred on their bounding box and scaled by a power of two to an extent in [0.5, 1).

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Points in any units (metres, degrees), not all at one position.

    Returns
    -------
    ndarray of float64, shape (n, 2)
        The same layout about the origin.  When the points are far from the origin compared with
        their extent (projected or geographic coordinates), the subtraction is exact (Sterbenz)
        and so is the scaling: the local points are the input's geometry, without rounding.
    """
    xy = np.asarray(xy, dtype=np.float64)
    low, high = xy.min(axis=0), xy.max(axis=0)
    _, exponent = math.frexp(float((high - low).max()))
    return np.ldexp(xy - (low + high) / 2, -exponent)


def greedy_insertion(xy, lower, upper, progress=None, is_cancelled=None):
    """Vertices and triangles of a Delaunay TIN within ``[lower, upper]`` at every point.

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Distinct points, not all collinear.
    lower, upper : ndarray, shape (n,)
        The elevation interval each point's TIN value must fall in.
    progress : callable(float), optional
    is_cancelled : callable() -> bool, optional

    Returns
    -------
    vertex_ids : ndarray of int64
        Input points used as vertices (elevation: the middle of their interval); every other point
        is inside (or on) a triangle, within its interval there.
    triangles : ndarray of int64, shape (m, 3)
        Counter-clockwise, as indices into ``vertex_ids``.

    Raises
    ------
    InputError
        If the points are collinear or cocircular to within rounding (Qhull cannot triangulate
        them, or gives flat or overlapping triangles), or if a point needs to be a vertex but lies closer to
        another than Qhull separates (about 1e-13 of the extent, more in tight clusters).
    """
    xy = np.asarray(xy, dtype=np.float64)
    local = local_coordinates(xy)
    middle = (np.asarray(lower) + np.asarray(upper)) / 2
    requested = np.zeros(len(xy), dtype=bool)
    requested[_qhull(ConvexHull, local).vertices] = True
    for _ in range(len(xy)):
        check_cancelled(is_cancelled)
        triangulation, vertex_ids, triangles, merged = _delaunay(local, np.flatnonzero(requested))
        is_vertex = np.zeros(len(xy), dtype=bool)
        is_vertex[vertex_ids] = True
        triangle, low, high = _interpolate(triangulation, local, middle[np.flatnonzero(requested)])
        excess = np.maximum(lower - low, high - upper)
        excess[np.isnan(excess)] = np.inf
        excess[is_vertex] = -np.inf
        bad = excess > 0
        stuck = np.flatnonzero(bad[merged[:, 0]])
        if len(stuck):
            raise InputError(_merged_message(xy, merged[stuck[0]], len(stuck)))
        if progress is not None:
            progress(100.0 * (1.0 - np.count_nonzero(bad) / len(xy)))
        if not bad.any():
            return vertex_ids, triangles
        worst = np.full(len(triangles) + 1, -1, dtype=np.int64)
        candidates = np.flatnonzero(bad)
        order = candidates[np.argsort(excess[candidates], kind="stable")]
        worst[np.where(triangle[order] < 0, len(triangles), triangle[order])] = order
        requested[worst[worst >= 0]] = True
    raise InternalError("internal error: greedy insertion did not converge")


def _delaunay(local, requested):
    """Delaunay triangulation of the points ``requested`` (ids into ``local``).

    Returns scipy's triangulation, the vertex ids Qhull kept, the triangles (Qhull's, in its order)
    counter-clockwise as indices into those ids, and the requested points Qhull merged into a
    neighbour, as rows ``(point, nearest vertex)``."""
    triangulation = _qhull(Delaunay, local[requested])
    kept, simplices = np.unique(triangulation.simplices, return_inverse=True)
    vertex_ids = requested[kept]
    merged = requested[triangulation.coplanar[:, [0, 2]]].reshape(-1, 2)
    return triangulation, vertex_ids, _counter_clockwise(local[vertex_ids], simplices.reshape(-1, 3)), merged


def _qhull(kernel, points):
    """``kernel(points)``; Qhull's precision errors on points that are not exactly collinear
    (those were refused before) mean degenerate to within rounding."""
    try:
        return kernel(points)
    except QhullError as error:
        raise InputError(f"{DEGENERATE_MESSAGE} (Qhull: {str(error).splitlines()[0].strip()})") from None


def _interpolate(triangulation, local, vertex_z):
    """The triangle (Qhull's index) containing each point, -1 outside, and the TIN's value there
    by barycentric interpolation of ``vertex_z`` (one per triangulated point), widened by its
    rounding bound: the values' ``low`` and ``high`` (NaN outside or where the bound is unknown).

    The weights' error is bounded a posteriori: the inverse transform times the residual of the
    point rebuilt from its weights, plus that rebuild's own rounding (local coordinates are below
    1 in magnitude, so the bound is absolute).
    """
    triangle = triangulation.find_simplex(local)
    found = np.maximum(triangle, 0)
    transform = triangulation.transform[found]
    inverse, origin = transform[:, :2], transform[:, 2]
    weights = np.einsum("nij,nj->ni", inverse, local - origin)
    corners = triangulation.points[triangulation.simplices[found]]
    rebuilt = corners[:, 2] + np.einsum("ni,nij->nj", weights, corners[:, :2] - corners[:, 2:])
    rounding = 4 * np.finfo(np.float64).eps * (2 + np.abs(weights).sum(axis=1))
    error = np.abs(inverse).sum(axis=2).max(axis=1) * (np.abs(rebuilt - local).max(axis=1) + rounding)
    weights = np.column_stack([weights, 1.0 - weights.sum(axis=1)])
    heights = vertex_z[triangulation.simplices[found]]
    surface = np.einsum("ni,ni->n", weights, heights)
    # The weights add up to 1, so their errors move the value by at most twice the error times
    # the corners' spread in elevation; the sum itself rounds by a few units of the largest.
    spread = 2 * error * np.ptp(heights, axis=1) + 4 * np.finfo(np.float64).eps * np.abs(heights).max(axis=1)
    outside = triangle < 0
    return triangle, np.where(outside, np.nan, surface - spread), np.where(outside, np.nan, surface + spread)


def _counter_clockwise(xy, simplices):
    """Qhull's triangles turned counter-clockwise by the exact orientation (a float one misjudges
    slivers).  A flat triangle, or two using one edge in the same direction (Qhull, deciding in
    floating point, overlaps slivers and the fans of nearly cocircular points), means the points
    are degenerate to within rounding."""
    turn = orientation_signs(*(xy[simplices[:, k]] for k in range(3)))
    simplices = simplices.astype(np.int64)
    simplices[turn < 0] = simplices[turn < 0][:, ::-1]
    directed = np.concatenate([simplices[:, [0, 1]], simplices[:, [1, 2]], simplices[:, [2, 0]]])
    if np.any(turn == 0) or len(np.unique(directed, axis=0)) < len(directed):
        raise InputError(DEGENERATE_MESSAGE)
    return simplices


def _merged_message(xy, pair, count):
    point, vertex = xy[pair[0]], xy[pair[1]]
    return (
        f"{count} points lie closer to another point than the triangulation separates (about 1e-13 of the "
        f"points' extent for a pair, more in a tight cluster) and need elevations the other's vertex does "
        f"not give: e.g. ({point[0]!r}, {point[1]!r}) "
        f"is {np.hypot(*(point - vertex)):.3g} from ({vertex[0]!r}, {vertex[1]!r}); merge such points (one "
        "position, elevations within 2ε), or, for small sets, use the exact or greedy cover method"
    )
