"""Independent check of a TIN against scattered points.

Shares no bookkeeping with the methods that build the TIN (the partition engine, greedy insertion):
it checks that the triangles form a triangulation, finds the triangles containing each point by
its own search, interpolates barycentrically there and measures the vertical distance
``|Σ(x_p, y_p) - z_p|`` of Agarwal & Suri's ε-approximation condition (Section 1) at every point.

The triangulation test is decided where it can be exactly: every triangle is counter-clockwise by
an exact orientation (a float determinant trusted beyond its rounding bound, else rational), every
edge is used at most once in each direction, no vertex's triangles wind around it more than once
(angle sums), and no two boundary edges cross (exact).  A point is measured in every closed
triangle containing it (exact orientation, so points on an edge, a sliver's included, are in both
triangles); a point in none counts as covered by a triangle it is within ``EDGE_SLACK`` of in
barycentric weight, or ``COVERAGE_ULPS`` units in the last place of the coordinates of in distance
(rounding at the hull).  Weights are float where their rounding bound is below
``WELL_CONDITIONED`` and rational in slivers, so values are right in near-collinear layouts and
far from the origin alike.
"""

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..batching import batch_bounds
from ..errors import check_cancelled
from ..partition.predicates import orientation_signs, resolve_orientation, turn_with_bound

# Point-triangle pairs tested per vectorized batch.
MAX_PAIRS_PER_BATCH = 1 << 21
# Barycentric slack within which a point outside every triangle still counts as covered.
EDGE_SLACK = 1e-9
# A point this many units in the last place of the coordinates outside every triangle is on one:
# the input's positions are known no better.
COVERAGE_ULPS = 8
# Rounding bound on float barycentric weights above which a value is computed exactly instead.
WELL_CONDITIONED = 1e-12
# Slack on a vertex's angle sum (radians): rounding of a fan's angles is below 1e-12.
ANGLE_SLACK = 1e-9


@dataclass(frozen=True)
class PointEvaluation:
    """Measured fit of a TIN to points.

    Attributes
    ----------
    errors : ndarray of float64, shape (n,)
        Largest vertical distance at each point over the triangles containing it (NaN if none).
    max_error : float
        The largest over the covered points.
    triangle_max_error : ndarray of float64, shape (m,)
    triangle_n_samples : ndarray of int64, shape (m,)
        Points inside or on each triangle.
    n_uncovered : int
        Points in no triangle.
    problem : str
        Empty for a valid triangulation, else what is wrong with it.
    """

    errors: np.ndarray
    max_error: float
    triangle_max_error: np.ndarray
    triangle_n_samples: np.ndarray
    n_uncovered: int
    problem: str


def evaluate_point_tin(x, y, z, vertices, triangles, is_cancelled=None):
    """Measure a TIN (``vertices`` (v, 3), ``triangles`` (m, 3), counter-clockwise) at the points
    ``(x, y, z)``: the :class:`PointEvaluation` (see the module docstring for what it decides)."""
    x, y, z = (np.asarray(a, dtype=np.float64) for a in (x, y, z))
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    problem = _triangulation_problem(vertices, triangles)
    errors = np.full(len(x), np.nan)
    triangle_max = np.zeros(len(triangles))
    triangle_count = np.zeros(len(triangles), dtype=np.int64)
    near = []
    if len(triangles):
        order = np.argsort(x, kind="stable")
        xs = x[order]
        corners = vertices[triangles]
        slack = _slack(corners)
        low = np.searchsorted(xs, corners[:, :, 0].min(axis=1) - slack, side="left")
        high = np.searchsorted(xs, corners[:, :, 0].max(axis=1) + slack, side="right")
        counts = high - low
        y_low = corners[:, :, 1].min(axis=1) - slack
        y_high = corners[:, :, 1].max(axis=1) + slack
        bounds = batch_bounds(counts, MAX_PAIRS_PER_BATCH)
        for start, stop in zip(bounds[:-1], bounds[1:]):
            check_cancelled(is_cancelled)
            tri = np.repeat(np.arange(start, stop), counts[start:stop])
            run = np.cumsum(counts[start:stop]) - counts[start:stop]
            offset = np.arange(tri.size) - np.repeat(run, counts[start:stop])
            point = order[np.repeat(low[start:stop], counts[start:stop]) + offset]
            # The x-sorted search bounds x only; the y-range drops most pairs before the turns.
            keep = (y[point] >= y_low[tri]) & (y[point] <= y_high[tri])
            tri, point = tri[keep], point[keep]
            inside, close, value = _measure(corners[tri], x[point], y[point])
            _record(
                errors,
                triangle_max,
                triangle_count,
                tri[inside],
                point[inside],
                np.abs(value[inside] - z[point[inside]]),
            )
            near.append((tri[close], point[close], np.abs(value[close] - z[point[close]])))
    # Points in no triangle may lie just outside one (within the slack): they count as covered.
    for tri, point, error in near:
        alone = np.isnan(errors[point])
        _record(errors, triangle_max, triangle_count, tri[alone], point[alone], error[alone])
    covered = ~np.isnan(errors)
    return PointEvaluation(
        errors=errors,
        max_error=float(errors[covered].max(initial=0.0)),
        triangle_max_error=triangle_max,
        triangle_n_samples=triangle_count,
        n_uncovered=int(np.count_nonzero(~covered)),
        problem=problem,
    )


def _record(errors, triangle_max, triangle_count, tri, point, error):
    np.fmax.at(errors, point, error)
    np.maximum.at(triangle_max, tri, error)
    np.add.at(triangle_count, tri, 1)


def _measure(corners, px, py):
    """For each triangle-point pair: is the point in the closed triangle (exact), else within the
    slack outside it (barycentric weights at least ``-EDGE_SLACK``, less the resolution's share
    and their rounding bound), and the TIN's value there.

    A weight is the turn of the point against the opposite edge over the triangle's: float where
    its rounding bound is below ``WELL_CONDITIONED``, else rational (slivers: near-collinear
    corners).  Signs the float turns leave in doubt are decided exactly.
    """
    p = np.column_stack([px, py])
    a, b, c = corners[:, 0, :2], corners[:, 1, :2], corners[:, 2, :2]
    turns, bounds, doubtful = (
        np.array(v) for v in zip(*(turn_with_bound(s, e, p) for s, e in ((b, c), (c, a), (a, b))))
    )
    signs = np.sign(turns).astype(np.int8)
    outside = ((signs < 0) & ~doubtful).any(axis=0)
    for (s, e), sign, doubt in zip(((b, c), (c, a), (a, b)), signs, doubtful):
        resolve_orientation(s, e, p, sign, doubt & ~outside)
    inside = (signs >= 0).all(axis=0)
    det, det_bound, _ = turn_with_bound(a, b, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        weights = turns / det
        error = np.nan_to_num((bounds + np.abs(weights) * det_bound) / np.abs(det), nan=np.inf)
    value = np.einsum("ik,ki->i", corners[:, :, 2], weights)
    well = error.max(axis=0) <= WELL_CONDITIONED
    # Outside by the coordinates' resolution is on the triangle: a weight is the signed distance
    # from the opposite edge over the height there (the doubled area over the edge's length).
    resolution = _resolution(corners)
    lengths = np.array([np.hypot(*(e - s).T) for s, e in ((b, c), (c, a), (a, b))])
    with np.errstate(divide="ignore", invalid="ignore"):
        slack = EDGE_SLACK + resolution * lengths / np.abs(det)
    close = ~inside & well & (weights >= -slack - error).all(axis=0)
    # Just outside, the TIN is its value at the nearest point of the edge: the weights clamped.
    clamped = np.maximum(weights[:, close], 0)
    value[close] = np.einsum("ik,ki->i", corners[close, :, 2], clamped / clamped.sum(axis=0))
    for i in np.flatnonzero((inside | (weights >= -slack - error).all(axis=0)) & ~well):
        exact = _rational_weights(corners[i], px[i], py[i])
        close[i] = not inside[i] and all(w >= -limit for w, limit in zip(exact, slack[:, i]))
        exact = [max(w, 0) for w in exact] if close[i] else exact
        value[i] = float(sum(w * Fraction(float(h)) for w, h in zip(exact, corners[i, :, 2])) / sum(exact))
    return inside, close, value


def _resolution(corners):
    """``COVERAGE_ULPS`` units in the last place of each triangle's largest coordinate."""
    return COVERAGE_ULPS * np.spacing(np.abs(corners[:, :, :2]).max(axis=(1, 2)))


def _rational_weights(corners, px, py):
    """The barycentric weights of a point in one triangle, exactly."""
    (ax, ay), (bx, by), (cx, cy) = (tuple(map(Fraction, map(float, corner[:2]))) for corner in corners)
    px, py = Fraction(float(px)), Fraction(float(py))
    det = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay)
    w1 = ((px - ax) * (cy - ay) - (cx - ax) * (py - ay)) / det
    w2 = ((bx - ax) * (py - ay) - (px - ax) * (by - ay)) / det
    return 1 - w1 - w2, w1, w2


def _slack(corners):
    """How far outside a triangle a point may be found (``EDGE_SLACK`` and the resolution)."""
    extent = np.ptp(corners[:, :, :2].reshape(len(corners), -1), axis=1)
    return EDGE_SLACK * np.maximum(extent, 1.0) + 2 * _resolution(corners)


def _triangulation_problem(vertices, triangles):
    """Empty if the triangles are a triangulation of the region inside their boundary, else what
    is wrong: a triangle clockwise or flat, an edge used twice in one direction, triangles winding
    around a vertex more than once, or two boundary edges that cross."""
    if not len(triangles):
        return "the TIN has no triangle"
    xy = vertices[:, :2]
    turn = orientation_signs(xy[triangles[:, 0]], xy[triangles[:, 1]], xy[triangles[:, 2]])
    if np.any(turn <= 0):
        return f"{np.count_nonzero(turn <= 0)} triangles are clockwise or flat"
    directed = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    unique, counts = np.unique(directed, axis=0, return_counts=True)
    if np.any(counts > 1):
        return "an edge is used twice in the same direction: triangles overlap"
    keys = set(map(tuple, unique))
    boundary = np.array([e for e in map(tuple, unique) if (e[1], e[0]) not in keys], dtype=np.int64).reshape(-1, 2)
    wound = _wound_vertices(xy, triangles, np.unique(boundary))
    if len(wound):
        return (
            f"the triangles wind more than once around {len(wound)} vertices (e.g. vertex {wound[0]}): "
            "triangles overlap"
        )
    crossing = _crossing_edges(xy, boundary)
    if crossing is not None:
        return f"boundary edges {tuple(crossing[0])} and {tuple(crossing[1])} cross: triangles overlap"
    return ""


def _wound_vertices(xy, triangles, boundary_vertices):
    """Vertices whose triangles' angles add up to more than one turn: 2π at an interior vertex
    (a fan closing on itself once), less at a boundary vertex."""
    total = np.zeros(len(xy))
    for k in range(3):
        apex = xy[triangles[:, k]]
        u, v = xy[triangles[:, (k + 1) % 3]] - apex, xy[triangles[:, (k + 2) % 3]] - apex
        angle = np.arctan2(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0], np.einsum("ij,ij->i", u, v))
        total += np.bincount(triangles[:, k], weights=angle, minlength=len(xy))
    limit = np.full(len(xy), 3 * np.pi)
    limit[boundary_vertices] = 2 * np.pi + ANGLE_SLACK
    return np.flatnonzero(total > limit)


def _crossing_edges(xy, edges):
    """A pair of the ``edges`` (vertex pairs) that cross properly (exact), or None: edges of
    counter-clockwise triangles that cross have both triangles on the left of the crossing."""
    if not len(edges):
        return None
    ends = xy[edges]
    order = np.argsort(ends[:, :, 0].min(axis=1), kind="stable")
    edges, ends = edges[order], ends[order]
    low = ends[:, :, 0].min(axis=1)
    later = np.searchsorted(low, ends[:, :, 0].max(axis=1), side="right") - np.arange(1, len(edges) + 1)
    bounds = batch_bounds(later, MAX_PAIRS_PER_BATCH)
    for start, stop in zip(bounds[:-1], bounds[1:]):
        first = np.repeat(np.arange(start, stop), later[start:stop])
        run = np.cumsum(later[start:stop]) - later[start:stop]
        second = first + 1 + np.arange(first.size) - np.repeat(run, later[start:stop])
        apart = (edges[first][:, :, None] != edges[second][:, None, :]).all(axis=(1, 2))
        first, second = first[apart], second[apart]
        p, q = ends[first], ends[second]
        across_first = orientation_signs(p[:, 0], p[:, 1], q[:, 0]) * orientation_signs(p[:, 0], p[:, 1], q[:, 1]) < 0
        across_second = orientation_signs(q[:, 0], q[:, 1], p[:, 0]) * orientation_signs(q[:, 0], q[:, 1], p[:, 1]) < 0
        crossed = np.flatnonzero(across_first & across_second)
        if len(crossed):
            return edges[first[crossed[0]]], edges[second[crossed[0]]]
    return None
