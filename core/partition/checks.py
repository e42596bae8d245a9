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

Candidate pairs come from sorted bounding boxes, so a check of 10⁴ triangles and 10⁵ points is a
few vectorized passes.
"""

import numpy as np

from ..batching import batch_bounds

# The check's tolerance, in units in the last place of the largest coordinate.
TOLERANCE_ULPS = 256
# Candidate pairs tested per vectorized batch.
PAIRS_PER_BATCH = 1 << 20


def coordinate_tolerance(*point_sets):
    """``τ``: ``TOLERANCE_ULPS`` units in the last place of the largest absolute coordinate of the
    given point sets (world units), at least the smallest normal float."""
    largest = max((float(np.abs(np.asarray(p, dtype=np.float64)).max(initial=0.0)) for p in point_sets), default=0.0)
    return TOLERANCE_ULPS * float(np.spacing(max(largest, np.finfo(np.float64).tiny)))


def check_red_blue(triangles, red, blue, tolerance=None):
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
        return f"{np.count_nonzero(near)} red points are in or within {tolerance:.3g} of a triangle, e.g. ({x:.17g}, {y:.17g})"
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
    """Pairs (i, j) with box i = [low[i], high[i]] (m, 2) meeting query box j; generator of
    batches, by a sort on x and a filter on y."""
    order = np.argsort(low[:, 0], kind="stable")
    sorted_low = low[order, 0]
    last = np.searchsorted(sorted_low, queries_high[:, 0], side="right")
    # Boxes starting left of the query may still reach it: start from the widest reach.
    reach = np.maximum.accumulate(high[order, 0])
    first = np.searchsorted(reach, queries_low[:, 0], side="left")
    counts = np.maximum(last - first, 0)
    bounds = batch_bounds(counts, PAIRS_PER_BATCH)
    for start, stop in zip(bounds[:-1], bounds[1:]):
        query = np.repeat(np.arange(start, stop), counts[start:stop])
        run = np.cumsum(counts[start:stop]) - counts[start:stop]
        offset = np.arange(query.size) - np.repeat(run, counts[start:stop])
        box = order[np.repeat(first[start:stop], counts[start:stop]) + offset]
        keep = (low[box, 0] <= queries_high[query, 0]) & (high[box, 0] >= queries_low[query, 0])
        keep &= (low[box, 1] <= queries_high[query, 1]) & (high[box, 1] >= queries_low[query, 1])
        yield box[keep], query[keep]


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
