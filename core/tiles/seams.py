"""Seams: the rows and columns that neighbouring tiles share, simplified once, before the tiles.

A seam segment (:class:`.layout.Segment`) is a 1.5D terrain in the sense of Lubiw & Stroud,
Section 2: cell ``k`` along it is a precise position with an imprecise elevation, the interval
``[z_k - t, z_k + t]`` of a valid cell (``t`` just below ε).  Its vertices are a subset of its
cells with elevations chosen inside their intervals, and the piecewise-linear profile through them
stays in every valid cell's interval, so every TIN edge along the seam is within ε of the cells
it passes over, whichever tile's triangle holds it.  Both tiles beside a segment take its
vertices as fixed boundary vertices (:mod:`.tile`) and insert no other vertex on it, so their
triangulations meet edge to edge.

Fewest vertices is the fewest-bends problem of Lubiw & Stroud's Objective #2 with the bends at
the given positions: their Theorem 2 gives a 2-approximation from a minimum-link path, and their
Conclusion believes the exact problem weakly NP-hard.  :func:`profile_vertices` is a greedy
instead, linear in the cells: from each vertex it carries the whole interval of elevations that
the vertex may still take, reaches as far as one line from that interval stays in the corridor,
and fixes the elevations backwards once the end is reached (measured against the exhaustive
optimum in the tests and against the minimum-link lower bound in ``make bench``).

Voids.  Along a segment, the cells a triangle may cover (:mod:`..tin.domain`) form runs; the ends
of every run are vertices, so no edge along the seam joins coverable cells across a void.  A
cell inside a run lies on one seam edge and is inside a triangle only if one of the two tiles
has a triangle on that edge; every edge that holds a valid cell is given to a tile able to
cover it (:attr:`SeamVertices.edge_side`): one with a coverable inner cell next to the edge, the
*support* that makes the triangle (edge ends, support) free of any other cell centre.  An edge
that neither side can cover (a one-cell strip of valid cells along the seam, in ``holes`` mode)
is split at every cell, as the refinement itself leaves such strips as vertices.
"""

from dataclasses import dataclass

import numpy as np

from ..compiled import twin
from ..errors import InternalError
from ..realism.profile import clip_lines
from ..tin.domain import coverable_cells, filled_elevations

_compiled = twin(__package__, "compiled_seams")

# Width, as a fraction of the tolerance, of the interval a fixed elevation is given in the
# greedy, so that clipping in floating point never misses it; the verification uses the exact value.
FIXED_SLACK = 1e-9


def profile_vertices(x, lo, hi, fixed_start=None, fixed_end=None, sampled=None):
    """Vertices of a piecewise-linear profile through the intervals ``[lo_k, hi_k]`` at ``x_k``,
    a subset of the positions: few, by a greedy with interval states and one link of lookahead.

    Parameters
    ----------
    x : ndarray of float64, shape (n,)
        Strictly increasing positions.
    lo, hi : ndarray of float64, shape (n,)
        Elevation bounds, ``lo <= hi``.
    fixed_start, fixed_end : float, optional
        Elevations the first and last vertex must have (inside their interval).
    sampled : ndarray of float64, shape (n,), optional
        Elevations every vertex must have if it is at that position (greedy insertion's vertices
        at their samples); inside the intervals; NaN where a vertex may take any.

    Returns
    -------
    index : ndarray of int64
        Positions (indices into ``x``) of the vertices, the first and the last included.
    z : ndarray of float64
        Their elevations; the profile through them is within ``[lo_k, hi_k]`` at every ``x_k``.

    Notes
    -----
    A line from vertex ``i`` is ``z_i + s (x - x_i)``; the lines with ``z_i`` in the vertex's
    interval that stay in the corridor up to ``x_k`` form a convex polygon in ``(z_i, s)``, clipped
    by two half-planes per position (:func:`_reach`).  Any position the link reaches may be the
    next vertex, its interval the range of the polygon's lines there; the next vertex is the
    candidate from which the following link reaches farthest (all candidates of links up to
    ``LOOKAHEAD`` positions, else that many spread evenly, then as many around the best).
    Backwards, each vertex's elevation is the middle of the polygon's lines through the next
    vertex's chosen point.  A check at every position follows; a position that rounding left
    outside its interval becomes a vertex (never needed in the tests).  With numba the greedy runs
    compiled (:mod:`.compiled_seams`), with the same vertices and elevations bit for bit.
    """
    x, lo, hi = (np.asarray(v, dtype=np.float64) for v in (x, lo, hi))
    n = len(x)
    lo, hi = lo.copy(), hi.copy()
    if sampled is not None:
        fixed_start = sampled[0] if fixed_start is None and not np.isnan(sampled[0]) else fixed_start
        fixed_end = sampled[-1] if fixed_end is None and not np.isnan(sampled[-1]) else fixed_end
    for k, value in ((0, fixed_start), (n - 1, fixed_end)):
        if value is not None:
            lo[k] = hi[k] = value
    if n == 1:
        return np.zeros(1, np.int64), np.array([(lo[0] + hi[0]) / 2])
    if n == 2 and fixed_start is not None and fixed_end is not None:
        # Both ends fixed and nothing between (a seam across a void in fill mode): the line
        # through them; the reach of a point to a point has no area and rounding may empty it.
        return np.array([0, 1], np.int64), np.array([lo[0], lo[1]])
    if np.all(hi == lo):
        # Every position fixed (constraint points and nodes only): all of them, for the same reason.
        return np.arange(n, dtype=np.int64), lo.copy()
    slack = FIXED_SLACK * max(float(np.max(hi - lo)), 1e-300)
    lows, highs = lo - slack, hi + slack
    steepest = (float(np.max(highs)) - float(np.min(lows))) / float(np.min(np.diff(x))) + 1.0
    compiled = _compiled()
    if compiled is not None:
        found = compiled.greedy_vertices(
            x,
            lows,
            highs,
            steepest,
            np.empty(0) if sampled is None else np.asarray(sampled, dtype=np.float64),
            fixed_end is not None,
            0.0 if fixed_end is None else float(fixed_end),
        )
    else:
        found = _greedy_vertices(x.tolist(), lows.tolist(), highs.tolist(), steepest, sampled, fixed_end)
    if len(found[0]) == 0:
        raise InternalError("a seam profile found no next vertex inside its corridor (rounding): please report it")
    index, z = np.asarray(found[0], dtype=np.int64), np.asarray(found[1], dtype=np.float64)
    if fixed_start is not None:
        z[0] = fixed_start
    if sampled is not None:
        at = np.asarray(sampled, dtype=np.float64)[index]
        z = np.where(np.isnan(at), z, at)
    return _repaired(x, lo, hi, index, z)


def _greedy_vertices(xs, los, his, steepest, sampled, fixed_end):
    """The greedy of :func:`profile_vertices` on lists: the vertices' positions and elevations
    (before the fixed and sampled ones are set), both empty when a vertex has no next one."""
    n = len(xs)
    reach = _Reach(xs, los, his, steepest)
    vertices = [0]
    links = []  # polygon of each link, through its last position
    polygons = reach(0, los[0], his[0])
    while vertices[-1] + len(polygons) < n - 1:
        start = vertices[-1]
        last = start + len(polygons)

        def attempt(p, best, polygons=polygons, start=start):
            low, high = reach.interval(polygons[p - start - 1], start, p)
            if sampled is not None and not np.isnan(sampled[p]):
                if not low <= sampled[p] <= high:
                    return best
                low = high = sampled[p]
            following = reach(p, low, high)
            return best if best is not None and p + len(following) <= best[0] else (p + len(following), p, following)

        best = None
        for p in _candidates(start, last):
            best = attempt(p, best)
        if best is not None:
            for p in _candidates(start, last, best[1]):
                best = attempt(p, best)
        else:  # vertices at their samples: every sparse candidate missed its sample
            for p in range(last, start, -1):
                best = attempt(p, best)
                if best is not None:
                    break
        if best is None:
            return [], []
        _, p, following = best
        links.append(polygons[p - start - 1])
        vertices.append(p)
        polygons = following
    links.append(polygons[-1])
    vertices.append(n - 1)
    z = [fixed_end if fixed_end is not None else 0.5 * sum(reach.interval(links[-1], vertices[-2], n - 1))]
    for k in range(len(links) - 1, -1, -1):
        z.append(_through(links[k], xs[vertices[k + 1]] - xs[vertices[k]], z[-1]))
    return vertices, z[::-1]


# Links up to this many positions try every next vertex; longer ones this many, twice.
LOOKAHEAD = 8


def _candidates(start, last, around=None):
    """Positions after ``start`` up to ``last`` to try as the next vertex, farthest first: every
    one of a short link, else ``LOOKAHEAD`` spread evenly; with ``around`` (the best of those),
    the positions between it and its neighbours among them."""
    span = last - start
    if span <= 2 * LOOKAHEAD:
        return range(last, start, -1) if around is None else ()
    step = -(-span // LOOKAHEAD)
    if around is None:
        return range(last, start, -step)
    return [p for p in range(min(around + step - 1, last), max(around - step, start), -1) if p != around]


class _Reach:
    """The polygons of the lines from a vertex's interval through each next position, until the
    corridor stops them: ``reach(i, low, high)[m]`` is the polygon through position ``i + 1 + m``."""

    def __init__(self, xs, los, his, steepest):
        self.xs, self.los, self.his, self.steepest = xs, los, his, steepest

    def __call__(self, start, low, high):
        xs, los, his = self.xs, self.los, self.his
        polygon = [(low, -self.steepest), (high, -self.steepest), (high, self.steepest), (low, self.steepest)]
        out = []
        for k in range(start + 1, len(xs)):
            d = xs[k] - xs[start]
            clipped = clip_lines(polygon, 1.0, d, his[k])
            clipped = clip_lines(clipped, -1.0, -d, -los[k]) if clipped else clipped
            if not clipped:
                break
            polygon = clipped
            out.append(polygon)
        return out

    def interval(self, polygon, start, position):
        """The elevations at ``position`` of the polygon's lines from ``start``, inside the
        position's own interval."""
        d = self.xs[position] - self.xs[start]
        values = [a + s * d for a, s in polygon]
        return max(min(values), self.los[position]), min(max(values), self.his[position])


def _through(polygon, d, target):
    """The middle of the elevations ``a`` of the polygon's lines ``(a, s)`` with ``a + s d =
    target``; the nearest line's when rounding leaves none."""
    f = [a + s * d - target for a, s in polygon]
    hits = [a for (a, _), value in zip(polygon, f) if value == 0]
    count = len(polygon)
    for k in range(count):
        fp, fq = f[k], f[(k + 1) % count]
        if (fp < 0 < fq) or (fq < 0 < fp):
            t = fp / (fp - fq)
            hits.append(polygon[k][0] + t * (polygon[(k + 1) % count][0] - polygon[k][0]))
    if not hits:
        return polygon[int(np.argmin(np.abs(f)))][0]
    return 0.5 * (min(hits) + max(hits))


def _repaired(x, lo, hi, index, z):
    """``index, z`` with a vertex added, at the interpolated elevation clipped into its interval,
    at every position outside its interval, until there is none."""
    while True:
        profile = np.interp(x, x[index], z)
        outside = np.flatnonzero((profile < lo) | (profile > hi))
        if outside.size == 0:
            return index, z
        index = np.concatenate([index, outside])
        z = np.concatenate([z, np.clip(profile[outside], lo[outside], hi[outside])])
        order = np.argsort(index, kind="stable")
        index, z = index[order], z[order]


@dataclass(frozen=True)
class SeamVertices:
    """The vertices of one seam segment, in order along it.

    Attributes
    ----------
    rows, cols : ndarray of int64, shape (k,)
        Their cells; the first and the last are the segment's nodes.
    z : ndarray of float64, shape (k,)
        Chosen elevations.
    sample_z : ndarray of float64, shape (k,)
        The DEM value there, NaN on nodata.
    edge_side : ndarray of int8, shape (k - 1,)
        Which tile must hold a triangle on each edge ``(k, k + 1)`` so that its valid cells are
        inside a triangle: -1 the tile before (above or left), +1 the tile after, 0 neither needs
        to (the edge crosses a void, holds no valid cell, or has no cell between its ends in
        ``holes`` mode).
    support_rows, support_cols : ndarray of int64, shape (k - 1,)
        The support cell of each edge given to a tile (-1 elsewhere): a coverable cell of that
        tile's inner line next to the seam, between the edge's ends.
    valid : ndarray of bool, shape (length,)
        Valid cells of the segment, from its start.
    n_split : int
        Edges split at every cell because neither tile could cover them.
    """

    rows: np.ndarray
    cols: np.ndarray
    z: np.ndarray
    sample_z: np.ndarray
    edge_side: np.ndarray
    support_rows: np.ndarray
    support_cols: np.ndarray
    valid: np.ndarray
    n_split: int


@dataclass(frozen=True)
class SeamTask:
    """What a worker needs to simplify one segment (see :func:`simplify_seam`)."""

    source: object
    segment: object
    node_z: tuple
    tolerance: float
    nodata_mode: str
    outline_tolerance: int
    inner: tuple
    sampled: bool = False


def simplify_seam(task, is_cancelled=None, progress=None):
    """The :class:`SeamVertices` of ``task.segment``, read from ``task.source``.

    ``task.node_z`` holds the elevations of the segment's two nodes (shared with the segments
    that meet there), ``task.tolerance`` ε (the profile keeps to :func:`profile_tolerance`),
    and ``task.inner`` whether the tile before and the tile after have an inner line next to
    the seam (they have none beyond the raster, or when only two cells thick).
    """
    segment, k = task.segment, max(int(task.outline_tolerance), 0) if task.nodata_mode == "outline" else 0
    halo = k + 1
    if segment.axis == 0:
        window = ((segment.line - halo, segment.line + halo), (segment.start - k, segment.stop + k))
    else:
        window = ((segment.start - k, segment.stop + k), (segment.line - halo, segment.line + halo))
    z, valid = task.source.read(*window)
    top, left = max(window[0][0], 0), max(window[1][0], 0)
    coverable = coverable_cells(valid, task.nodata_mode, task.outline_tolerance)
    if segment.axis == 1:  # work along rows
        z, valid, coverable = z.T, valid.T, coverable.T
        top, left = left, top
    line = segment.line - top
    along = slice(segment.start - left, segment.stop - left + 1)
    filled = filled_elevations(z, valid)[line, along] if valid.any() else None
    lines = [None, None]
    for side, offset, inner in ((0, -1, task.inner[0]), (1, 1, task.inner[1])):
        if inner:
            lines[side] = coverable[line + offset, along]
    largest = float(np.abs(z[valid]).max(initial=0.0))
    positions, vertex_z, edge_side, support, n_split = seam_profile(
        z[line, along],
        valid[line, along],
        coverable[line, along],
        filled,
        lines,
        task.node_z,
        profile_tolerance(task.tolerance, largest),
        task.nodata_mode,
        task.sampled,
    )
    rows, cols = segment.cells(positions)
    line_valid = valid[line, along]
    sample_z = np.where(line_valid[positions], z[line, along][positions], np.nan)
    has_support = support >= 0
    support_rows, support_cols = segment.cells(np.maximum(support, 0))
    across = np.where(edge_side < 0, -1, 1)
    if segment.axis == 0:
        support_rows = support_rows + across
    else:
        support_cols = support_cols + across
    return SeamVertices(
        rows=rows.astype(np.int64),
        cols=cols.astype(np.int64),
        z=vertex_z,
        sample_z=sample_z,
        edge_side=edge_side,
        support_rows=np.where(has_support, support_rows, -1).astype(np.int64),
        support_cols=np.where(has_support, support_cols, -1).astype(np.int64),
        valid=line_valid.copy(),
        n_split=n_split,
    )


def profile_tolerance(tolerance, largest):
    """The bound a seam profile keeps to: ε less a millionth of it and the rounding of planes
    through elevations near ``largest``, so that the refinement of each tile, with its own
    rounding margin, measures the seam's cells within its threshold."""
    return tolerance - (1e-6 * tolerance + 256 * np.finfo(np.float64).eps * max(abs(largest), 1.0))


def seam_profile(z, valid, coverable, filled, sides, node_z, tolerance, nodata_mode, sampled=False):
    """Vertices, elevations and edge assignments of one segment's cells (see :func:`simplify_seam`).

    Parameters
    ----------
    z, valid, coverable : ndarray, shape (n,)
        The segment's cells.
    filled : ndarray of float64, shape (n,), or None
        Elevations with nodata cells given their nearest valid cell's (None when no cell near the
        segment is valid).
    sides : list of two ndarray of bool, shape (n,), or None
        Coverable cells of the inner line of the tile before and after, None where there is none.
    node_z : (float, float)
        The fixed elevations of the two ends.
    tolerance : float
        The profile's bound around each valid cell.
    nodata_mode : str
    sampled : bool
        Vertices at their cells' elevations (nodata cells: ``filled``), as greedy insertion has them.

    Returns
    -------
    positions : ndarray of int64
    vertex_z : ndarray of float64
    edge_side : ndarray of int8
    support : ndarray of int64
        Position of each edge's support along the segment (-1 for none).
    n_split : int
        Edges split at every cell because no side can cover them.
    """
    n = len(z)
    if filled is None:
        filled = np.interp(np.arange(n), [0, n - 1], node_z)
    centre = np.where(valid, z, filled)
    positions, vertex_z = run_profiles(
        centre - tolerance, centre + tolerance, valid, coverable, node_z, sampled=centre if sampled else None
    )
    return seam_edges(positions, vertex_z, coverable, valid, sides, nodata_mode)


def run_profiles(lo, hi, bounded, coverable, node_z, fixed_x=(), fixed_z=(), sampled=None):
    """The vertices of a segment's profile (see :func:`seam_profile`): its two nodes at
    ``node_z``, and in every run of ``coverable`` cells a :func:`profile_vertices` through the
    run's ends and its ``bounded`` cells, within their intervals ``[lo, hi]``, and through the
    points at positions ``fixed_x`` inside the run (fractional ones too) at exactly ``fixed_z``;
    a vertex at a cell takes its ``sampled`` elevation, where not NaN.

    Returns positions along the segment (int64, float64 with fixed points) and elevations.
    """
    n = len(lo)
    fixed_x, fixed_z = np.asarray(fixed_x, dtype=np.float64), np.asarray(fixed_z, dtype=np.float64)
    positions, values = [np.array([0]), np.array([n - 1])], [np.array([node_z[0]]), np.array([node_z[1]])]
    for start, stop in _runs(coverable):
        x = np.unique(np.concatenate([[start, stop], np.flatnonzero(bounded[start : stop + 1]) + start]))
        low, high = lo[x], hi[x]
        at = None if sampled is None else sampled[x]
        inside = (fixed_x >= start) & (fixed_x <= stop)
        if inside.any():
            # The fixed points win over the cells they stand on.
            cells = ~np.isin(x, fixed_x[inside])
            x = np.concatenate([x[cells], fixed_x[inside]])
            low = np.concatenate([low[cells], fixed_z[inside]])
            high = np.concatenate([high[cells], fixed_z[inside]])
            order = np.argsort(x)
            x, low, high = x[order], low[order], high[order]
            if at is not None:
                at = np.concatenate([at[cells], np.full(np.count_nonzero(inside), np.nan)])[order]
        index, vertex_z = profile_vertices(
            x,
            low,
            high,
            fixed_start=node_z[0] if start == 0 else None,
            fixed_end=node_z[1] if stop == n - 1 else None,
            sampled=at,
        )
        positions.append(x[index])
        values.append(vertex_z)
    positions, first = np.unique(np.concatenate(positions), return_index=True)
    return positions, np.concatenate(values)[first]


def seam_edges(positions, vertex_z, coverable, valid, sides, nodata_mode, profile=None):
    """Which tile holds each edge of a segment's profile, vertices at the cells ``positions``
    (see :func:`seam_profile`), with the edges that no side can cover split at every cell at the
    elevation of ``profile`` there (``(x, z)``, the profile's own vertices when not given).

    Returns positions, elevations, edge sides, supports and the number of edges split.
    """
    n = len(coverable)
    none = np.zeros(len(positions) - 1, np.int8), np.full(len(positions) - 1, -1, np.int64)
    if nodata_mode == "fill" or (sides[0] is None and sides[1] is None and nodata_mode != "holes"):
        return positions, vertex_z, *none, 0
    profile_x, profile_z = (positions, vertex_z) if profile is None else profile
    # Edges that need a triangle but have no support on either side are split at every cell, at
    # the profile's own elevations, so the profile is unchanged.
    needs = _edges_needing_cover(positions, coverable, valid, nodata_mode)
    (before, _), (after, _) = (_supports(positions, side, n) for side in sides)
    stranded = needs & (before < 0) & (after < 0)
    n_split = int(np.count_nonzero(stranded))
    if n_split:
        extra = np.concatenate([np.arange(a + 1, b) for a, b in zip(positions[:-1][stranded], positions[1:][stranded])])
        vertex_z = np.concatenate([vertex_z, np.interp(extra, profile_x, profile_z)])
        positions = np.concatenate([positions, extra])
        order = np.argsort(positions, kind="stable")
        positions, vertex_z = positions[order], vertex_z[order]
        needs = _edges_needing_cover(positions, coverable, valid, nodata_mode)
        (before, _), (after, _) = (_supports(positions, side, n) for side in sides)
    edge_side, support = np.zeros(len(positions) - 1, np.int8), np.full(len(positions) - 1, -1, np.int64)
    (_, n_before), (_, n_after) = (_supports(positions, side, n) for side in sides)
    # The side with a support takes the edge; with both, the one with more coverable cells next to it.
    take_after = needs & (after >= 0) & ((before < 0) | (n_after >= n_before))
    take_before = needs & (before >= 0) & ~take_after
    edge_side[take_after], support[take_after] = 1, after[take_after]
    edge_side[take_before], support[take_before] = -1, before[take_before]
    return positions, vertex_z, edge_side, support, n_split


def _runs(mask):
    """``(start, stop)`` of each run of True in ``mask``, ends included."""
    padded = np.concatenate([[False], mask, [False]])
    change = np.flatnonzero(padded[1:] != padded[:-1])
    return list(zip(change[::2].tolist(), (change[1::2] - 1).tolist()))


def _edges_needing_cover(positions, coverable, valid, nodata_mode):
    """Which edges hold valid cells that must be inside a triangle: in ``holes`` mode cells
    between the ends (the ends are vertices), else any valid cell of the closed edge; edges that
    cross an uncoverable cell are no one's."""
    a, b = positions[:-1], positions[1:]
    blocked = np.concatenate([[0], np.cumsum(~coverable)])
    crosses_void = blocked[b + 1] - blocked[a] > 0
    count = np.concatenate([[0], np.cumsum(valid)])
    holds = count[b] - count[a + 1] > 0 if nodata_mode == "holes" else count[b + 1] - count[a] > 0
    return holds & ~crosses_void


def _supports(positions, side, n):
    """The support of each edge on one side: the coverable cell of the side's inner line nearest
    the edge's middle, between the edge's ends and off the nodes (-1 for none), and how many
    coverable cells it has there."""
    a, b = positions[:-1], positions[1:]
    best = np.full(len(a), -1, np.int64)
    if side is None:
        return best, np.zeros(len(a), np.int64)
    inner = side.copy()
    inner[[0, n - 1]] = False
    low, high = np.maximum(a, 1), np.minimum(b, n - 2)
    count = np.concatenate([[0], np.cumsum(inner)])
    n_cells = np.where(high >= low, count[np.clip(high + 1, 0, n)] - count[np.clip(low, 0, n)], 0)
    cells = np.flatnonzero(inner)
    if len(cells) == 0:
        return best, n_cells
    middle = (a + b) // 2
    where = np.searchsorted(cells, middle)
    for candidate in (cells[np.minimum(where, len(cells) - 1)], cells[np.maximum(where - 1, 0)]):
        ok = (candidate >= low) & (candidate <= high)
        closer = ok & ((best < 0) | (np.abs(candidate - middle) < np.abs(best - middle)))
        best[closer] = candidate[closer]
    return best, n_cells
