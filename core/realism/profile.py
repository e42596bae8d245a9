"""Imprecise 1.5D terrains (profiles): Lubiw & Stroud, Section 2.

Point i of a profile lies at a precise distance ``x_i`` along it, with an imprecise elevation in
the vertical segment ``ℓ_i = {x_i} × [lo_i, hi_i]``; the segments bound a polygon P (the
*corridor*).  :func:`shortest_path_profile` computes the shortest path from ℓ_1 to ℓ_n inside P,
which by Theorem 1 and Proposition 1 is at once optimal for #1 (fewest local extrema), #3
(shortest length) and #4 (lexicographically least steep).  :func:`min_link_profile` follows a
minimum-link path of P from ℓ_1 to ℓ_n, the 2-approximation of #2 (fewest bends) of Theorem 2.
"""

import math
from bisect import bisect_left, bisect_right
from collections import deque
from fractions import Fraction
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError, InternalError, check_cancelled
from ..hints import IsCancelled
from ..slope import degree_lengths


def check_profile(
    x: ArrayLike, lo: ArrayLike, hi: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``x, lo, hi`` as float64 arrays, or InputError naming what is wrong with them."""
    x, lo, hi = (np.asarray(v, dtype=np.float64).ravel() for v in (x, lo, hi))
    if not (len(x) == len(lo) == len(hi)) or len(x) == 0:
        raise InputError(
            f"a profile needs as many distances as bounds, at least one: got {len(x)}, {len(lo)}, {len(hi)}"
        )
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise InputError("a profile's distances and elevation bounds must be finite numbers (no NaN or infinity)")
    if np.any(np.diff(x) <= 0):
        i = int(np.flatnonzero(np.diff(x) <= 0)[0])
        raise InputError(
            f"profile distances must increase strictly, but x[{i + 1}] = {x[i + 1]:g} follows x[{i}] = {x[i]:g}; "
            "remove repeated points and order them along the line"
        )
    if np.any(lo > hi):
        i = int(np.flatnonzero(lo > hi)[0])
        raise InputError(f"interval {i} has lo = {lo[i]:g} above hi = {hi[i]:g}; swap or fix the bounds")
    return x, lo, hi


def shortest_path_profile(
    x: ArrayLike, lo: ArrayLike, hi: ArrayLike, reference: Optional[NDArray[np.floating[Any]]] = None
) -> NDArray[np.float64]:
    """The shortest path from ℓ_1 to ℓ_n in the corridor, as elevations at ``x`` (Theorem 1).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Strictly increasing distances along the profile.
    lo, hi : ndarray, shape (n,)
        Elevation bounds, lo <= hi, in z units.
    reference : ndarray, shape (n,), optional
        Only used when the path is horizontal and free to shift: its height is then the mean
        of ``reference`` clipped into the feasible band (default: the band's middle).

    Returns
    -------
    ndarray of float64, shape (n,)
        ``z`` with ``lo <= z <= hi``; optimal for fewest extrema (Theorem 1), least length and,
        lexicographically, least maximum steepness (Proposition 1).

    Notes
    -----
    Free ends.  If one horizontal line crosses every segment, it is the path.  Otherwise let
    k be the first segment that no horizontal line through ℓ_1 .. ℓ_{k-1} reaches, and say the
    corridor rises there (the falling case is the mirror): clipping any path from below at
    h = min(hi_1 .. hi_{k-1}) over ℓ_1 .. ℓ_k, then from above over the prefix, never lengthens
    it, and the shortest path is unique, so it is horizontal at h up to the last segment j < k
    with hi_j = h and passes through that top endpoint.  The same holds from the right end.
    Between the two fixed points the path is found by the funnel algorithm for x-monotone
    corridors (apex, upper and lower chains; every endpoint is pushed and popped once), in
    linear time.
    """
    x, lo, hi = check_profile(x, lo, hi)
    n = len(x)
    band_lo, band_hi = np.maximum.accumulate(lo), np.minimum.accumulate(hi)
    if band_lo[-1] <= band_hi[-1]:
        middle = (band_lo[-1] + band_hi[-1]) / 2 if reference is None else np.mean(reference)
        return np.full(n, np.clip(middle, band_lo[-1], band_hi[-1]))
    start, start_z = _free_end(lo, hi, band_lo, band_hi)
    end, end_z = _free_end(lo[::-1], hi[::-1], np.maximum.accumulate(lo[::-1]), np.minimum.accumulate(hi[::-1]))
    end = n - 1 - end
    path_x, path_z = _funnel(x, lo, hi, start, start_z, end, end_z)
    z = np.interp(x, path_x, path_z)
    z[: start + 1] = start_z
    z[end:] = end_z
    return np.clip(z, lo, hi)


def _free_end(lo, hi, band_lo, band_hi):
    """Where the shortest path leaves its horizontal start: ``(index, elevation)`` (Notes above)."""
    k = int(np.argmax(band_lo > band_hi))
    if lo[k] > band_hi[k - 1]:  # the corridor rises: the path touches the lowest top before k
        height = band_hi[k - 1]
        return int(np.flatnonzero(hi[:k] == height)[-1]), height
    height = band_lo[k - 1]
    return int(np.flatnonzero(lo[:k] == height)[-1]), height


def _funnel(x, lo, hi, start, start_z, end, end_z):
    """Vertices of the shortest path from (x[start], start_z) to (x[end], end_z) through the
    segments strictly between them, by the funnel algorithm."""
    xs, tops, bottoms = x.tolist(), hi.tolist(), lo.tolist()
    path_x, path_z = [xs[start]], [start_z]
    apex = [xs[start], start_z]
    upper, lower = deque(), deque()

    def add(chain, other, px, pz, sign):
        # Drop the chain's last points where the path to p no longer bends (sign +1: the path
        # bends upwards under a top endpoint, slopes increase; -1: downwards over a bottom one).
        while chain:
            qx, qz = chain[-1]
            rx, rz = chain[-2] if len(chain) > 1 else apex
            if sign * (qz - rz) * (px - qx) >= sign * (pz - qz) * (qx - rx):
                chain.pop()
            else:
                break
        if not chain:
            # The path to p from the apex would cross the other chain: wrap around it.
            ax, az = apex
            while other:
                ox, oz = other[0]
                if sign * (pz - az) * (ox - ax) < sign * (oz - az) * (px - ax):
                    ax, az = other.popleft()
                    path_x.append(ax)
                    path_z.append(az)
                else:
                    break
            apex[0], apex[1] = ax, az
        chain.append((px, pz))

    for i in range(start + 1, end):
        add(upper, lower, xs[i], tops[i], 1)
        add(lower, upper, xs[i], bottoms[i], -1)
    add(upper, lower, xs[end], end_z, 1)
    for px, pz in upper:
        path_x.append(px)
        path_z.append(pz)
    return np.array(path_x), np.array(path_z)


def min_link_profile(
    x: ArrayLike, lo: ArrayLike, hi: ArrayLike, is_cancelled: Optional[IsCancelled] = None
) -> tuple[NDArray[np.float64], int]:
    """A 1.5D terrain from a minimum-link path from ℓ_1 to ℓ_n in the corridor (Theorem 2).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Strictly increasing distances along the profile.
    lo, hi : ndarray, shape (n,)
        Elevation bounds, lo <= hi, in z units; zero-width intervals are allowed.
    is_cancelled : callable() -> bool, optional
        Polled once per window; :class:`~..errors.Cancelled` is raised when it returns True.

    Returns
    -------
    z : ndarray of float64, shape (n,)
        The path's heights at ``x``, inside ``[lo, hi]``: at most twice the fewest possible bends
        (each bend of the path becomes at most two bends of the terrain, Theorem 2).
    links : int
        Links of the minimum-link path: ``links - 1`` is a lower bound on the bends of any
        terrain in the intervals.

    Notes
    -----
    The greedy window method of Suri (and Imai & Iri) for x-monotone paths.  The lines
    ``z = a + s x`` through the current window (first ℓ_1) that stay in the corridor form, in
    the dual plane of (intercept, slope), convex polygons (per piece of the window between the
    segments inside its x-range, two wedges: a line meets a segment PQ when P and Q lie on
    opposite sides of it, or on it); they are clipped by each next segment's bounds until none
    is left.  Among their vertices, the line leaving the corridor farthest (the exit is a
    linear-fractional function of the line), and of those the one bounding the visible region
    (steepest when it leaves through the top, least steep through the bottom), gives the next
    window: its part from where it crosses the current window to its exit point.  The window's
    end sees the whole of the next segment, so each window reaches at least one segment more
    than the last, and any monotone path reaches no farther with as many links: the number of
    windows is minimum.  The path bends where each window's line crosses the previous window.

    Everything is decided exactly, with closed half-planes, so feasible sets that are a segment
    or a single line (zero-width intervals, integer elevations) are kept: every float is a
    dyadic rational, so the profile is scaled to Python integers by one power of two, the
    polygons' vertices are homogeneous integer points and the windows rationals
    (:class:`fractions.Fraction`).  Windows pivoting on each other lengthen the numbers, but
    such chains are short on terrain: the cost stays linear, about 0.1-0.2 ms per point.
    """
    x, lo, hi = check_profile(x, lo, hi)
    n = len(x)
    if n <= 2:
        return (lo + hi) / 2, 1
    corridor, scale = _integer_corridor(x, lo, hi)
    xs, los, his, _, _ = corridor
    window = ((xs[0], los[0]), (xs[0], his[0]))
    bends = []
    i = 1
    while True:
        check_cancelled(is_cancelled)
        polygons = _lines_through_window(window, corridor, i)
        reached, polygons = _stab(polygons, corridor, i)
        if reached < i:  # impossible in exact arithmetic: the window's end sees segment i
            raise InternalError(
                f"internal error: a window of the minimum-link path reaches no further than x = {x[i - 1]:g}"
            )
        if reached == n - 1:
            line = _central_line(polygons[0])
            bends.append(_crossing(line, window))
            bends.append((xs[-1], line[0] + line[1] * xs[-1]))
            break
        line, exit_point = _farthest_line(polygons, corridor, reached + 1)
        bends.append(_crossing(line, window))
        window = (bends[-1], exit_point)
        i = reached + 1
    return _heights(bends, xs, scale, lo, hi), len(bends) - 1


def _integer_corridor(x, lo, hi):
    """``((xs, los, his, lowest, highest), scale)``: the profile as Python integers, exactly,
    in units of ``1 / scale`` (floats are dyadic rationals, so one power of two serves), with
    the distances from the first point."""
    origin = Fraction(float(x[0]))
    values = [
        [Fraction(v) - origin for v in x.tolist()],
        [Fraction(v) for v in lo.tolist()],
        [Fraction(v) for v in hi.tolist()],
    ]
    scale = max(v.denominator for row in values for v in row)
    xs, los, his = ([int(v * scale) for v in row] for row in values)
    return (xs, los, his, min(los), max(his)), scale


def _heights(bends, xs, scale, lo, hi):
    """The heights at ``xs`` of the path through ``bends`` (increasing x), as floats in [lo, hi]."""
    z = np.empty(len(xs))
    link = 0
    for k, xk in enumerate(xs):
        while link < len(bends) - 2 and bends[link + 1][0] < xk:
            link += 1
        (x1, z1), (x2, z2) = bends[link], bends[link + 1]
        z[k] = float((z1 + (z2 - z1) * (xk - x1) / (x2 - x1) if x2 != x1 else z1) / scale)
    # The exact heights lie in the intervals; rounding to the nearest float keeps them there.
    return np.clip(z, lo, hi)


def _lines_through_window(window, corridor, i):
    """The lines z = a + s x that cross the window P1P2 (P1 left of or below P2; rational points)
    and stay in the corridor up to segment i - 1, as convex polygons of homogeneous integer
    points (A, S, W), W > 0, for (a, s) = (A / W, S / W): per piece of the window between the
    segments inside its x-range, the lines crossing that piece (two wedges) and within the
    bounds of the segments from the piece's right end on."""
    xs, los, his, low, high = corridor
    (x1, z1), (x2, z2) = window
    inside = range(bisect_right(xs, x1), bisect_left(xs, x2))
    points = [(x1, z1), *((xs[j], z1 + (z2 - z1) * (xs[j] - x1) / (x2 - x1)) for j in inside), (x2, z2)]
    polygons = []
    for q1, q2 in zip(points[:-1], points[1:]):
        first = bisect_left(xs, q2[0])  # the segments at or right of the piece's end bind it
        nearest = xs[bisect_right(xs, q2[0])]
        # No line through the piece and that nearest segment is steeper, or meets x = 0 farther.
        steepest = math.ceil(Fraction(high - low) / (nearest - q2[0])) + 1
        farthest = max(abs(low), abs(high)) + steepest * math.ceil(max(abs(q1[0]), abs(q2[0]))) + 1
        box = [(-farthest, -steepest, 1), (farthest, -steepest, 1), (farthest, steepest, 1), (-farthest, steepest, 1)]
        for side in (1, -1) if q1[0] != q2[0] else (1,):
            polygon = _clip_crossing(box, q1, q2, side)
            for j in range(first, i):
                polygon = _clip_bounds(polygon, xs[j], los[j], his[j])
            if polygon:
                polygons.append(polygon)
    return polygons


def _stab(polygons, corridor, i):
    """``(reached, polygons)``: clip the polygons by segments i, i + 1, ... while some line is
    left; ``reached`` is the last segment stabbed and ``polygons`` the lines that stab it."""
    xs, los, his, _, _ = corridor
    while i < len(xs):
        clipped = [p for p in (_clip_bounds(p, xs[i], los[i], his[i]) for p in polygons) if p]
        if not clipped:
            break
        polygons = clipped
        i += 1
    return i - 1, polygons


def clip_lines(polygon, alpha, beta, gamma):
    """The part of a convex polygon of lines z = a + s x (a list of (a, s)) where
    alpha * a + beta * s <= gamma, on floats or :class:`fractions.Fraction` alike (see
    :func:`_cut`)."""
    return _cut(polygon, [alpha * a + beta * s - gamma for a, s in polygon], _interpolated)


def _interpolated(p, q, fp, fq):
    t = fp / (fp - fq)
    return p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])


def _clip_exact(polygon, alpha, beta, gamma):
    """:func:`clip_lines` on homogeneous integer points (A, S, W), W > 0, and integer coefficients:
    exact, and each new vertex reduced to lowest terms (so equal points compare equal)."""
    return _cut(polygon, [alpha * a + beta * s - gamma * w for a, s, w in polygon], _combined)


def _combined(p, q, fp, fq):
    # fq p - fp q is where the form vanishes on pq (it is linear in the homogeneous point).
    sign = 1 if fq > 0 else -1
    point = [sign * (fq * u - fp * v) for u, v in zip(p, q)]
    common = math.gcd(*point)
    return tuple(u // common for u in point)


def _cut(polygon, values, cut):
    """Sutherland-Hodgman on one closed half-plane: the vertices where ``values <= 0`` and the
    crossings ``cut(p, q, fp, fq)`` of the edges that change sign.  The half-plane is closed, so
    a polygon that degenerates to a segment or a point is kept; consecutive repeated vertices
    are merged."""
    if not polygon or max(values) <= 0:
        return polygon
    if min(values) > 0:
        return []
    out = []
    count = len(polygon)
    for k in range(count):
        fp, fq = values[k], values[(k + 1) % count]
        if fp <= 0:
            out.append(polygon[k])
        if (fp < 0 < fq) or (fq < 0 < fp):
            out.append(cut(polygon[k], polygon[(k + 1) % count], fp, fq))
    merged = [vertex for k, vertex in enumerate(out) if vertex != out[k - 1]]
    return merged or out[:1]


def _clip_bounds(polygon, xi, low, high):
    """Lines z = a + s x with low <= z(xi) <= high (integers)."""
    return _clip_exact(_clip_exact(polygon, 1, xi, high), -1, -xi, -low)


def _clip_crossing(polygon, p1, p2, side):
    """Lines with p1 on one side (``side`` +1: the line at or above p1) and p2 on the other (p1,
    p2 rational points): side * (L(p1) - p1z) >= 0 and side * (L(p2) - p2z) <= 0."""
    for point, sense in ((p1, -side), (p2, side)):
        if polygon:
            (x, z), w = point, math.lcm(point[0].denominator, point[1].denominator)
            polygon = _clip_exact(polygon, sense * w, sense * int(x * w), sense * int(z * w))
    return polygon


def _central_line(polygon):
    """The mean of the polygon's vertices, inside it, as a rational line (a, s)."""
    return tuple(sum(Fraction(vertex[k], vertex[2]) for vertex in polygon) / len(polygon) for k in (0, 1))


def _farthest_line(polygons, corridor, i):
    """``(line, exit_point)``: of the polygons' vertices (lines inside the corridor up to segment
    i - 1, outside at segment i), the one leaving the corridor farthest, and of those the one
    bounding the region seen (steepest through the top, least steep through the bottom)."""
    xs, los, his, _, _ = corridor
    best = None
    for polygon in polygons:
        for vertex in polygon:
            a, s = Fraction(vertex[0], vertex[2]), Fraction(vertex[1], vertex[2])
            z0, z1 = a + s * xs[i - 1], a + s * xs[i]
            top = z1 > his[i]
            edge0, edge1 = (his[i - 1], his[i]) if top else (los[i - 1], los[i])
            t = (edge0 - z0) / ((z1 - z0) - (edge1 - edge0))  # > 0 below: inside at i - 1, outside at i
            key = (t, s if top else -s)
            if best is None or key > best[0]:
                best = (key, (a, s), (xs[i - 1] + t * (xs[i] - xs[i - 1]), z0 + t * (z1 - z0)))
    return best[1], best[2]


def _crossing(line, window):
    """Where the line z = a + s x crosses the window segment (which it meets)."""
    a, s = line
    (x1, z1), (x2, z2) = window
    f1, f2 = a + s * x1 - z1, a + s * x2 - z2
    t = f1 / (f1 - f2) if f1 != f2 else 0
    return x1 + t * (x2 - x1), z1 + t * (z2 - z1)


# Vertices a profile may have (about 1 GB of arrays): a spacing that asks for more is refused
# before its arrays are made.
MAX_PROFILE_VERTICES = 10_000_000


def profile_points(line, geotransform, shape, spacing=0.0, geographic=False):
    """The vertices of a DEM profile along a polyline, and the cell under each.

    Parameters
    ----------
    line : ndarray, shape (k, 2)
        World ``x, y`` of the polyline's vertices, in the DEM's CRS.
    geotransform : tuple of 6 floats
        The DEM's (north-up) geotransform.
    shape : (rows, cols)
    spacing : float
        0: a vertex at the middle of each piece of the line inside one cell, plus the line's two
        ends; > 0: a vertex every ``spacing`` along the line (distance units), plus the end.
    geographic : bool
        ``line`` is in degrees: distances are measured in metres (local scale at each segment's
        mean latitude).

    Returns
    -------
    x, y : ndarray
        World positions of the profile's vertices, in order along the line.
    distance : ndarray
        Strictly increasing distance along the line of each vertex.
    row, col : ndarray of int64
        The cell under each vertex, -1 outside the raster.
    """
    line = np.asarray(line, dtype=np.float64).reshape(-1, 2)
    step = np.diff(line, axis=0)
    if geographic:
        metric = step * degree_lengths((line[:-1, 1] + line[1:, 1]) / 2)
    else:
        metric = step
    segment = np.hypot(metric[:, 0], metric[:, 1])
    at = np.concatenate([[0.0], np.cumsum(segment)])
    x0, dx, _, y0, _, dy = geotransform
    if spacing > 0:
        if at[-1] / spacing > MAX_PROFILE_VERTICES:
            raise InputError(
                f"a spacing of {spacing:g} puts {at[-1] / spacing:,.0f} vertices on a line {at[-1]:g} long, more than "
                f"the {MAX_PROFILE_VERTICES:,} a profile takes: use a spacing of at least "
                f"{at[-1] / MAX_PROFILE_VERTICES:.3g}, or 0 for a vertex in every cell the line crosses"
            )
        distance = np.append(np.arange(0.0, at[-1], spacing), at[-1])
    else:
        # Where the line crosses cell borders (grid lines), per segment, as distances.
        crossings = [at]
        for k in range(len(step)):
            for axis, origin, size in ((0, x0, dx), (1, y0, dy)):
                a, b = (line[k, axis] - origin) / size, (line[k + 1, axis] - origin) / size
                if a != b:
                    borders = np.arange(np.ceil(min(a, b)), np.floor(max(a, b)) + 1)
                    crossings.append(at[k] + (borders - a) / (b - a) * segment[k])
        borders = np.unique(np.concatenate(crossings))
        distance = np.concatenate([[at[0]], (borders[:-1] + borders[1:]) / 2, [at[-1]]])
    distance = np.unique(distance)
    x = np.interp(distance, at, line[:, 0])
    y = np.interp(distance, at, line[:, 1])
    col = np.floor((x - x0) / dx).astype(np.int64)
    row = np.floor((y - y0) / dy).astype(np.int64)
    outside = (row < 0) | (row >= shape[0]) | (col < 0) | (col >= shape[1])
    row[outside], col[outside] = -1, -1
    return x, y, distance, row, col


def profile_summary(x, z):
    """``(extrema, length, max_slope_deg)`` of the profile ``z`` at distances ``x``: its extreme
    plateaus (ends included, as in Section 2), its length and its steepest slope in degrees."""
    from .extrema import count_extrema
    from .graph import EdgeGraph

    n = len(z)
    graph = EdgeGraph(n, np.arange(n - 1), np.arange(1, n), np.zeros(n, dtype=bool))
    dx, dz = np.diff(x), np.diff(z)
    steepest = float(np.max(np.abs(dz) / dx)) if n > 1 else 0.0
    return count_extrema(graph, z).n_extrema, float(np.sum(np.hypot(dx, dz))), float(np.degrees(np.arctan(steepest)))
