"""Independent check of a red/blue partition by triangles (Agarwal & Suri, Theorem 6.4).

It shares nothing with the methods that build the triangles (no pieces, no trees, no exact
lines): only the float triangles and the points.  It works in centred coordinates, with one
tolerance ``τ`` in world units (:func:`coordinate_tolerance`): a few hundred units in the last
place of the largest coordinate, which is what float corners can resolve there.  Within ``τ``
means inside the triangle grown by ``τ`` along each edge's normal, and

- every triangle has positive area;
- every blue point is within ``τ`` of a triangle (covered);
- no red point is within ``τ`` of a triangle (on an edge, or closer than ``τ``, counts as in);
- no two triangles overlap by more than ``τ``: along some edge normal of the two their
  projections overlap by at most ``τ`` (the separating-axis test; touching along an edge or at a
  corner passes).

Candidate pairs come from a uniform grid of bounding boxes, so a check of 10⁵ triangles and points
is a few vectorized passes.
"""

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from ..batching import batch_bounds, ranks_in_runs

# The check's tolerance, in units in the last place of the largest coordinate.
TOLERANCE_ULPS = 256
# Candidate pairs tested per vectorized batch.
PAIRS_PER_BATCH = 1 << 20


def coordinate_tolerance(*point_sets):
    """``τ``: ``TOLERANCE_ULPS`` units in the last place of the largest absolute coordinate of the
    given point sets (world units), at least the smallest normal float."""
    largest = max((float(np.abs(np.asarray(p, dtype=np.float64)).max(initial=0.0)) for p in point_sets), default=0.0)
    return TOLERANCE_ULPS * float(np.spacing(max(largest, np.finfo(np.float64).tiny)))


def check_red_blue(triangles: ArrayLike, red: ArrayLike, blue: ArrayLike, tolerance: Optional[float] = None) -> str:
    """Check triangles (m, 3, 2) against red and blue points (r, 2), (b, 2), in world units.

    Parameters
    ----------
    tolerance : float, optional
        ``τ``; default :func:`coordinate_tolerance` of the triangles and the points.

    Returns
    -------
    str
        Empty when the triangles pass (see the module docstring), else the first problem found.
    """
    triangles = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 2)
    red = np.asarray(red, dtype=np.float64).reshape(-1, 2)
    blue = np.asarray(blue, dtype=np.float64).reshape(-1, 2)
    if tolerance is None:
        tolerance = coordinate_tolerance(triangles.reshape(-1, 2), red, blue)
    if not len(triangles):
        return "there is no triangle" if len(blue) else ""
    centre = triangles[0, 0].copy()
    corners, red, blue = triangles - centre, red - centre, blue - centre
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    doubled = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    if np.any(doubled <= 0):
        return f"{np.count_nonzero(doubled <= 0)} triangles are flat or clockwise"
    normals, offsets = _edge_lines(corners)
    near = _points_near(corners, normals, offsets, blue, tolerance)
    if not near.all():
        k = int(np.flatnonzero(~near)[0]) if len(near) else 0
        x, y = blue[k] + centre
        return f"{np.count_nonzero(~near)} blue points are in no triangle, e.g. ({x:.17g}, {y:.17g})"
    near = _points_near(corners, normals, offsets, red, tolerance)
    if near.any():
        x, y = red[int(np.flatnonzero(near)[0])] + centre
        return (
            f"{np.count_nonzero(near)} red points are in or within {tolerance:.3g} of a triangle, "
            f"e.g. ({x:.17g}, {y:.17g})"
        )
    pair = _overlapping_pair(corners, normals, tolerance)
    if pair is not None:
        return f"triangles {pair[0]} and {pair[1]} overlap by more than {tolerance:.3g}"
    return ""


def _edge_lines(corners):
    """Unit outward normals (m, 3, 2) of the counter-clockwise triangles' edges and the offsets
    (m, 3) with ``normal · p <= offset`` inside."""
    edges = np.roll(corners, -1, axis=1) - corners
    normals = np.stack([edges[..., 1], -edges[..., 0]], axis=-1)
    normals /= np.hypot(normals[..., 0], normals[..., 1])[..., None]
    return normals, (normals * corners).sum(axis=-1)


def _candidates(low, high, queries_low, queries_high):
    """Pairs (i, j) with box i = [low[i], high[i]] (m, 2) meeting query box j, as a generator of
    batches.  Boxes and queries are hashed to the cells of a uniform grid about the size of a
    typical box; a pair is reported once, in the cell holding the lower left corner of the two
    boxes' intersection, so the work grows with the pairs that nearly meet, not with m²."""
    every_low = np.minimum(low.min(axis=0, initial=np.inf), queries_low.min(axis=0, initial=np.inf))
    every_high = np.maximum(high.max(axis=0, initial=-np.inf), queries_high.max(axis=0, initial=-np.inf))
    extent = float(max((every_high - every_low).max(), np.finfo(np.float64).tiny))
    side = max(float(np.median((high - low).max(axis=1))) if len(low) else extent, extent / _GRID_CELLS)
    while True:
        box_cells, box_of = _cells(low, high, every_low, side)
        if len(box_cells) <= _REPLICAS * max(len(low), 1) or side >= extent:
            break
        side *= 2
    query_cells, query_of = _cells(queries_low, queries_high, every_low, side)
    order = np.argsort(box_cells, kind="stable")
    box_cells, box_of = box_cells[order], box_of[order]
    first = np.searchsorted(box_cells, query_cells, side="left")
    counts = np.searchsorted(box_cells, query_cells, side="right") - first
    bounds = batch_bounds(counts, PAIRS_PER_BATCH)
    for start, stop in zip(bounds[:-1], bounds[1:]):
        replica = np.repeat(np.arange(start, stop), counts[start:stop])
        run = np.cumsum(counts[start:stop]) - counts[start:stop]
        offset = np.arange(replica.size) - np.repeat(run, counts[start:stop])
        box = box_of[np.repeat(first[start:stop], counts[start:stop]) + offset]
        query = query_of[replica]
        meet = np.all(low[box] <= queries_high[query], axis=1) & np.all(high[box] >= queries_low[query], axis=1)
        corner = np.maximum(low[box], queries_low[query])
        home = _cell_keys(np.floor((corner - every_low) / side).astype(np.int64))
        keep = meet & (home == query_cells[replica])
        yield box[keep], query[keep]


# Grid cells along the longer side at most, and replicas of boxes in cells per box at most.
_GRID_CELLS = 1 << 12
_REPLICAS = 16


def _cell_keys(index):
    return index[..., 0] * (2 * _GRID_CELLS + 2) + index[..., 1]


def _cells(low, high, origin, side):
    """Keys of the grid cells each box covers, and the box of each key."""
    first = np.floor((low - origin) / side).astype(np.int64)
    last = np.floor((high - origin) / side).astype(np.int64)
    span = last - first + 1
    counts = span[:, 0] * span[:, 1]
    box = np.repeat(np.arange(len(low)), counts)
    offset = ranks_in_runs(counts)
    index = first[box] + np.column_stack([offset // span[box, 1], offset % span[box, 1]])
    return _cell_keys(index), box


def _points_near(corners, normals, offsets, points, tolerance):
    """Which points are within ``tolerance`` of some triangle (inside every edge line grown by it)."""
    near = np.zeros(len(points), dtype=bool)
    if not len(points):
        return near
    low, high = corners.min(axis=1) - tolerance, corners.max(axis=1) + tolerance
    for tri, point in _candidates(low, high, points, points):
        distance = (normals[tri] * points[point][:, None, :]).sum(axis=-1) - offsets[tri]
        near[point[(distance <= tolerance).all(axis=1)]] = True
    return near


def _overlapping_pair(corners, normals, tolerance):
    """The first pair of triangles whose projections overlap by more than ``tolerance`` on all six
    of their edge normals, or None."""
    low, high = corners.min(axis=1), corners.max(axis=1)
    for first, second in _candidates(low, high, low, high):
        keep = first < second
        first, second = first[keep], second[keep]
        axes = np.concatenate([normals[first], normals[second]], axis=1)  # (k, 6, 2)
        p = np.einsum("kad,kcd->kac", axes, corners[first])
        q = np.einsum("kad,kcd->kac", axes, corners[second])
        depth = np.minimum(p.max(axis=2), q.max(axis=2)) - np.maximum(p.min(axis=2), q.min(axis=2))
        overlap = (depth > tolerance).all(axis=1)
        if overlap.any():
            k = int(np.flatnonzero(overlap)[0])
            return int(first[k]), int(second[k])
    return None
