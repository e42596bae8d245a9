"""Independent checks of a constrained TIN against the user's constraints (issue 22).

The TIN is given as plain arrays (vertices ``(n, 3)`` in world coordinates, triangles ``(m, 3)``)
and the constraints as world coordinates too: a breakline is a ``(k, 2)`` or ``(k, 3)`` array of
its vertices, a polygon a sequence of rings (each a ``(k, 2|3)`` array, open or closed, exterior
first, then holes), so the same checks serve core's TINs, GeoPackages read back and the outputs of
qgis_process.  Nothing here comes from ``core.constraints``: the geometry is done in the grid's
coordinates (the centre of cell ``(row, col)`` at ``(col, row)``), where the snap distance is
1/16 of a cell (:data:`SNAP`), and every predicate a check depends on is decided exactly, in
rational arithmetic on the world coordinates' floats, wherever floating point is within
:data:`AMBIGUOUS` of the threshold.

What is checked (the design's last section, notes/constraints_api.md):

- :func:`check_breaklines`: every breakline segment, clipped to the grid's extent of cell centres
  (and to given polygons, e.g. a boundary), is covered by a chain of TIN edges whose vertices are
  all within :data:`SNAP` of it, from a vertex within :data:`SNAP` of its start to one near its
  end (where it was clipped, the chain may run on past the cut along it); and no TIN edge crosses
  it: an edge crosses a segment when its ends are farther than
  :data:`SNAP` from the segment's line on opposite sides and the segment's ends farther than
  :data:`SNAP` from the edge's line on opposite sides (such an edge separates the two ends of any
  chain that stays within the snap distance, so a TIN that honours the line has none);
- :func:`off_dem_line_vertices`: a hard line without Z holds the DEM's bilinear z at the vertices
  of the chains that cover it;
- :func:`check_flat_area`: triangles inside a lake have exactly its z at their three vertices,
  the triangles inside add up to its area, and its shore is a breakline;
- :func:`check_boundary`: every triangle inside the boundary, their area that of the boundary
  within the TIN of the run without constraints, no edge crossing the outline;
- :func:`counted_error`: the ε bound at every counted cell (valid, outside every flat area,
  inside the boundary), measured by core's independent rasterizer of TIN surfaces
  (``core.tin.evaluate``, which tests/tin_checks.py uses too).
"""

from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from dem_simplifier.core.tin.evaluate import tin_at_cells

# Cells: constraint points may move this far (the limit; the lattice of 16 points a cell
# moves them at most √2/32).
SNAP = 1 / 16
# Cells: a flat area holds the cell centres this close to its drawn outline: those within a cut's
# rounding (√2/32) of its snapped outline, itself within √2/32 of the drawn one.
SHORE = 2**0.5 / 16
# Cells: a floating-point distance this close to a threshold is decided exactly instead.
AMBIGUOUS = 1e-6


# --------------------------------------------------------------------------------------------------
# Coordinates


def grid_points(geotransform, world):
    """Grid ``(col, row)`` of world points ``(k, >= 2)``, in floating point."""
    x0, dx, _, y0, _, dy = geotransform
    world = np.asarray(world, dtype=np.float64).reshape(-1, np.shape(world)[-1])
    return np.column_stack(((world[:, 0] - x0) / dx - 0.5, (world[:, 1] - y0) / dy - 0.5))


class _ExactPoints:
    """Exact grid coordinates (Fractions) of world points, made when first asked for."""

    def __init__(self, geotransform, world):
        self._gt = [Fraction(v) for v in geotransform]
        self._world = np.asarray(world, dtype=np.float64)
        self._cache = {}

    def __getitem__(self, i):
        point = self._cache.get(i)
        if point is None:
            x0, dx, _, y0, _, dy = self._gt
            x, y = (Fraction(float(v)) for v in self._world[i, :2])
            point = self._cache[i] = ((x - x0) / dx - Fraction(1, 2), (y - y0) / dy - Fraction(1, 2))
        return point


def _open_ring(ring):
    ring = np.asarray(ring, dtype=np.float64)
    return ring[:-1] if len(ring) > 1 and np.array_equal(ring[0, :2], ring[-1, :2]) else ring


def polygon_rings(geotransform, polygons):
    """The rings of ``polygons`` (a sequence of polygons, each a sequence of rings) in grid
    coordinates, open, with whether each is an exterior."""
    rings = []
    for polygon in polygons:
        for k, ring in enumerate(polygon):
            rings.append((grid_points(geotransform, _open_ring(ring)), k == 0))
    return rings


def tin_edges(triangles):
    """The distinct undirected edges ``(e, 2)`` of ``triangles``, lower vertex id first."""
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    return np.unique(np.sort(edges, axis=1), axis=0)


# --------------------------------------------------------------------------------------------------
# Exact predicates on Fraction points


def _cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _dist2_to_segment(p, a, b):
    ux, uy = b[0] - a[0], b[1] - a[1]
    wx, wy = p[0] - a[0], p[1] - a[1]
    length2 = ux * ux + uy * uy
    t = min(max((wx * ux + wy * uy) / length2, 0), 1) if length2 else 0
    ex, ey = wx - t * ux, wy - t * uy
    return ex * ex + ey * ey


def _side(a, b, p, snap):
    """+1 when ``p`` is farther than ``snap`` left of the line ``ab``, -1 right, 0 within."""
    c = _cross(a, b, p)
    length2 = (b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2
    if c * c <= snap * snap * length2:
        return 0
    return 1 if c > 0 else -1


# --------------------------------------------------------------------------------------------------
# Vectorized float predicates, with the ambiguous band


def _dist_to_segment(points, a, b):
    u = b - a
    w = points - a
    length2 = float(u @ u)
    t = np.clip((w @ u) / length2, 0.0, 1.0) if length2 else np.zeros(len(points))
    return np.hypot(w[:, 0] - t * u[0], w[:, 1] - t * u[1])


def _signed_distances(a, b, points):
    """Signed distances of ``points`` from the line through ``a`` and ``b`` (left positive);
    ``a``, ``b`` broadcast with ``points``."""
    u = b - a
    w = points - a
    return (u[..., 0] * w[..., 1] - u[..., 1] * w[..., 0]) / np.hypot(u[..., 0], u[..., 1])


def _within(distances, snap):
    """Per distance: True within ``snap``, False beyond, None-like (-1) when ambiguous."""
    out = np.where(distances <= snap, 1, 0)
    out[np.abs(distances - snap) <= AMBIGUOUS] = -1
    return out


# --------------------------------------------------------------------------------------------------
# Segments of the constraints: exact, clipped


def _exact_vertices(geotransform, coordinates):
    points = _ExactPoints(geotransform, coordinates)
    return [points[i] for i in range(len(coordinates))]


def _clip_to_box(a, b, width, height):
    """Parameters ``(t0, t1)`` of the part of segment ``ab`` in ``[0, width] x [0, height]``, or
    None (Liang-Barsky, exact)."""
    t0, t1 = Fraction(0), Fraction(1)
    d = (b[0] - a[0], b[1] - a[1])
    for p, q in ((-d[0], a[0]), (d[0], width - a[0]), (-d[1], a[1]), (d[1], height - a[1])):
        if p == 0:
            if q < 0:
                return None
        else:
            r = Fraction(q) / p
            if p < 0:
                t0 = max(t0, r)
            else:
                t1 = min(t1, r)
    return (t0, t1) if t0 < t1 else None


def _point_in_rings(p, rings):
    """Even-odd test of an exact point against exact rings (lists of vertices); on a ring: False."""
    inside = False
    for ring in rings:
        for i in range(len(ring)):
            a, b = ring[i], ring[(i + 1) % len(ring)]
            if (a[1] > p[1]) != (b[1] > p[1]):
                x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
                if x > p[0]:
                    inside = not inside
    return inside


def _pieces_inside(a, b, rings):
    """Parameter intervals of segment ``ab`` inside the exact ``rings`` (even-odd)."""
    cuts = {Fraction(0), Fraction(1)}
    d = (b[0] - a[0], b[1] - a[1])
    for ring in rings:
        for i in range(len(ring)):
            p, q = ring[i], ring[(i + 1) % len(ring)]
            e = (q[0] - p[0], q[1] - p[1])
            denominator = d[0] * e[1] - d[1] * e[0]
            if denominator == 0:
                continue
            t = ((p[0] - a[0]) * e[1] - (p[1] - a[1]) * e[0]) / denominator
            s = ((p[0] - a[0]) * d[1] - (p[1] - a[1]) * d[0]) / denominator
            if 0 < t < 1 and 0 <= s <= 1:
                cuts.add(t)
    cuts = sorted(cuts)
    pieces = []
    for t0, t1 in zip(cuts[:-1], cuts[1:]):
        mid = (t0 + t1) / 2
        if _point_in_rings((a[0] + mid * d[0], a[1] + mid * d[1]), rings):
            if pieces and pieces[-1][1] == t0:
                pieces[-1] = (pieces[-1][0], t1)
            else:
                pieces.append((t0, t1))
    return pieces


def _at(a, b, t):
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))


# --------------------------------------------------------------------------------------------------
# Breaklines


@dataclass
class BreaklineReport:
    """What :func:`check_breaklines` found.

    Attributes
    ----------
    uncovered : list of (line, segment, start, end)
        Pieces of input segments no chain of TIN edges within the snap distance covers: the
        line's index, the segment's index in it, and the piece's ends in grid ``(col, row)``.
    crossings : list of (line, segment, vertex, vertex)
        TIN edges that cross an input segment (see the module docstring).
    checked_segments : int
        Segment pieces whose coverage was checked (those longer than twice the snap distance).
    chains : list of (line, segment, ndarray of int64)
        The vertex ids of the chain covering each covered piece, in order along it.
    """

    uncovered: list = field(default_factory=list)
    crossings: list = field(default_factory=list)
    checked_segments: int = 0
    chains: list = field(default_factory=list)

    @property
    def crossing_edges(self):
        """The distinct TIN edges that cross some segment."""
        return {(i, j) for _, _, i, j in self.crossings}

    def problems(self):
        out = [
            f"line {k} segment {s}: ({float(p[0]):.4f}, {float(p[1]):.4f}) to ({float(q[0]):.4f}, "
            f"{float(q[1]):.4f}) is no chain of TIN edges"
            for k, s, p, q in self.uncovered[:10]
        ]
        out += [f"line {k} segment {s}: TIN edge {i}-{j} crosses it" for k, s, i, j in self.crossings[:10]]
        return out


class _Tin:
    """A TIN's vertices in grid coordinates (float and exact) and its edges, sorted for lookups."""

    def __init__(self, geotransform, vertices, triangles):
        vertices = np.asarray(vertices, dtype=np.float64)
        self.points = grid_points(geotransform, vertices)
        self.exact = _ExactPoints(geotransform, vertices)
        self.edges = tin_edges(triangles)
        ends = self.points[self.edges]
        self.edge_min = ends.min(axis=1)
        self.edge_max = ends.max(axis=1)
        self.order = np.argsort(self.edge_min[:, 0], kind="stable")
        self.sorted_xmin = self.edge_min[self.order, 0]
        self.longest = float((self.edge_max[:, 0] - self.edge_min[:, 0]).max(initial=0.0))
        self.vertex_order = np.argsort(self.points[:, 0], kind="stable")
        self.sorted_x = self.points[self.vertex_order, 0]

    def edges_near(self, lo, hi, margin):
        """Ids of edges whose bounding box meets the box ``lo``..``hi`` grown by ``margin``."""
        first = np.searchsorted(self.sorted_xmin, lo[0] - margin - self.longest, side="left")
        last = np.searchsorted(self.sorted_xmin, hi[0] + margin, side="right")
        ids = self.order[first:last]
        keep = (self.edge_max[ids, 0] >= lo[0] - margin) & (self.edge_min[ids, 1] <= hi[1] + margin)
        keep &= self.edge_max[ids, 1] >= lo[1] - margin
        return ids[keep]

    def vertices_near(self, lo, hi, margin):
        first = np.searchsorted(self.sorted_x, lo[0] - margin, side="left")
        last = np.searchsorted(self.sorted_x, hi[0] + margin, side="right")
        ids = self.vertex_order[first:last]
        y = self.points[ids, 1]
        return ids[(y >= lo[1] - margin) & (y <= hi[1] + margin)]

    def within(self, ids, distances, exact_distance2, snap):
        """Of vertex ``ids`` with float ``distances``, those within ``snap`` (ambiguous ones decided by
        ``exact_distance2(exact point)``)."""
        verdict = _within(distances, snap)
        for k in np.flatnonzero(verdict < 0):
            verdict[k] = exact_distance2(self.exact[int(ids[k])]) <= Fraction(snap) ** 2
        return ids[verdict.astype(bool)]


def _chain(tin, a, b, t0, t1, snap):
    """The chain of TIN edges within ``snap`` of segment ``ab`` (exact points) that spans its
    piece from parameter ``t0`` to ``t1``, as vertex ids in order, or None when there is none: it
    joins a vertex within ``snap`` of the piece's start to one within ``snap`` of its end.  Where
    the piece was cut off the segment (by the grid's extent or a polygon) the chain may reach
    beyond the cut, still along the segment: a vertex at or past the cut counts.  Of the chains,
    the shortest: the one along the constrained edges, not through a free vertex beside them
    within ``snap`` (a detour)."""
    p, q = _at(a, b, t0), _at(a, b, t1)
    fa, fb = np.array([float(a[0]), float(a[1])]), np.array([float(b[0]), float(b[1])])
    ids = tin.vertices_near(np.minimum(fa, fb), np.maximum(fa, fb), snap + AMBIGUOUS)
    near = tin.within(ids, _dist_to_segment(tin.points[ids], fa, fb), lambda v: _dist2_to_segment(v, a, b), snap)
    if near.size == 0:
        return None

    def reaching(end, t, past):
        """The near vertices within ``snap`` of ``end``, or, ``past`` (-1 before, +1 after), at or past
        parameter ``t`` along the segment."""
        fe = np.array([float(end[0]), float(end[1])])
        found = tin.within(
            near, np.hypot(*(tin.points[near] - fe).T), lambda v: (v[0] - end[0]) ** 2 + (v[1] - end[1]) ** 2, snap
        )
        if not past:
            return found
        u = fb - fa
        length = float(np.hypot(*u))
        # Signed distance past the cut, along the segment: within snap of "0 or more" is exact below.
        beyond = past * (((tin.points[near] - fa) @ u) / length - float(t) * length)
        verdict = np.where(beyond >= 0, 1, 0)
        for k in np.flatnonzero(np.abs(beyond) <= AMBIGUOUS):
            v = tin.exact[int(near[k])]
            along = (v[0] - a[0]) * (b[0] - a[0]) + (v[1] - a[1]) * (b[1] - a[1])
            verdict[k] = past * (along - t * ((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2)) >= 0
        return np.union1d(found, near[verdict.astype(bool)])

    starts = reaching(p, t0, -1 if t0 > 0 else 0)
    ends = reaching(q, t1, 1 if t1 < 1 else 0)
    if starts.size == 0 or ends.size == 0:
        return None
    local = np.full(len(tin.points), -1, dtype=np.int64)
    local[near] = np.arange(near.size)
    edges = tin.edges[tin.edges_near(np.minimum(fa, fb), np.maximum(fa, fb), snap + AMBIGUOUS)]
    edges = local[edges]
    edges = edges[(edges >= 0).all(axis=1)]
    length = np.hypot(*(tin.points[near[edges[:, 0]]] - tin.points[near[edges[:, 1]]]).T)
    graph = coo_matrix((length, (edges[:, 0], edges[:, 1])), shape=(near.size, near.size))
    distance, previous, _ = dijkstra(
        graph, directed=False, indices=local[starts], min_only=True, return_predecessors=True
    )
    reached = local[ends][np.isfinite(distance[local[ends]])]
    if reached.size == 0:
        return None
    chain = [int(reached[np.argmin(distance[reached])])]
    while previous[chain[-1]] >= 0:
        chain.append(int(previous[chain[-1]]))
    return near[chain[::-1]]


def _crossing_edges(tin, a, b, snap):
    """Ids of TIN edges crossing segment ``ab`` (exact points), as the module docstring defines."""
    fa, fb = np.array([float(a[0]), float(a[1])]), np.array([float(b[0]), float(b[1])])
    if np.hypot(*(fb - fa)) <= 2 * snap - AMBIGUOUS:
        return []  # no edge can pass between the ends' neighbourhoods
    ids = tin.edges_near(np.minimum(fa, fb), np.maximum(fa, fb), 0.0)
    p, q = tin.points[tin.edges[ids, 0]], tin.points[tin.edges[ids, 1]]
    sp, sq = _signed_distances(fa, fb, p), _signed_distances(fa, fb, q)
    sa, sb = _signed_distances(p, q, fa), _signed_distances(p, q, fb)

    def opposite(s1, s2):
        """1: beyond snap on opposite sides, 0: not, -1: ambiguous."""
        clear = ((s1 > snap + AMBIGUOUS) & (s2 < -snap - AMBIGUOUS)) | (
            (s1 < -snap - AMBIGUOUS) & (s2 > snap + AMBIGUOUS)
        )
        impossible = (np.abs(s1) < snap - AMBIGUOUS) | (np.abs(s2) < snap - AMBIGUOUS) | (s1 * s2 > 0)
        return np.where(clear, 1, np.where(impossible & ~clear, 0, -1))

    line_sides, edge_sides = opposite(sp, sq), opposite(sa, sb)
    verdict = np.where((line_sides == 0) | (edge_sides == 0), 0, np.where((line_sides == 1) & (edge_sides == 1), 1, -1))
    snap_f = Fraction(snap)
    for k in np.flatnonzero(verdict < 0):
        i, j = (int(v) for v in tin.edges[ids[k]])
        ep, eq = tin.exact[i], tin.exact[j]
        sides = _side(a, b, ep, snap_f) * _side(a, b, eq, snap_f), _side(ep, eq, a, snap_f) * _side(ep, eq, b, snap_f)
        verdict[k] = sides == (-1, -1)
    return [tuple(int(v) for v in tin.edges[e]) for e in ids[verdict == 1]]


def check_breaklines(
    geotransform, shape, vertices, triangles, lines, within=(), snap=SNAP, closed=False, coverage=True
):
    """Check that the TIN honours breaklines.

    Parameters
    ----------
    geotransform, shape
        The DEM's GDAL geotransform and ``(rows, cols)``.
    vertices : (n, 3) world coordinates; triangles : (m, 3) vertex ids.
    lines : sequence of (k, 2 or 3) arrays
        The breaklines' vertices in world coordinates, as the user drew them.
    within : sequence of polygons, optional
        Coverage is checked only for the parts of segments inside these (e.g. the boundary: no
        triangle is outside it); crossings everywhere.
    snap : float
        Cells.
    closed : bool
        The lines are rings (a lake's shore, a boundary): their last vertex joins the first.
    coverage : bool
        False: crossings only.

    Returns
    -------
    BreaklineReport
    """
    rows, cols = shape
    tin = _Tin(geotransform, vertices, triangles)
    clip_rings = [_exact_vertices(geotransform, _open_ring(ring)) for polygon in within for ring in polygon]
    report = BreaklineReport()
    for k, line in enumerate(lines):
        line = _open_ring(line) if closed else np.asarray(line, dtype=np.float64)
        points = _exact_vertices(geotransform, line)
        pairs = list(zip(points[:-1], points[1:])) + ([(points[-1], points[0])] if closed else [])
        for s, (a, b) in enumerate(pairs):
            if a == b:
                continue
            clipped = _clip_to_box(a, b, cols - 1, rows - 1)
            if clipped is None:
                continue
            c0, c1 = clipped
            inside_a, inside_b = _at(a, b, c0), _at(a, b, c1)
            for i, j in _crossing_edges(tin, inside_a, inside_b, snap):
                report.crossings.append((k, s, i, j))
            if not coverage:
                continue
            pieces = _pieces_inside(inside_a, inside_b, clip_rings) if clip_rings else [(Fraction(0), Fraction(1))]
            for t0, t1 in pieces:
                t0, t1 = c0 + t0 * (c1 - c0), c0 + t1 * (c1 - c0)  # along the whole segment
                p, q = _at(a, b, t0), _at(a, b, t1)
                if (q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2 <= (2 * Fraction(snap)) ** 2:
                    continue  # snapping may join its ends
                report.checked_segments += 1
                chain = _chain(tin, a, b, t0, t1, snap)
                if chain is None:
                    report.uncovered.append((k, s, p, q))
                else:
                    report.chains.append((k, s, chain))
    return report


def length_inside(geotransform, shape, line):
    """The length, in cells, of a world polyline within the grid's extent of cell centres (exact
    clipping, then rounded to float)."""
    rows, cols = shape
    points = _exact_vertices(geotransform, np.asarray(line, dtype=np.float64))
    total = 0.0
    for a, b in zip(points[:-1], points[1:]):
        clipped = _clip_to_box(a, b, cols - 1, rows - 1) if a != b else None
        if clipped is not None:
            total += float(clipped[1] - clipped[0]) * float(np.hypot(float(b[0] - a[0]), float(b[1] - a[1])))
    return total


def assert_breaklines_honoured(*args, **kwargs):
    """:func:`check_breaklines`, failing with what it found."""
    report = check_breaklines(*args, **kwargs)
    assert not report.uncovered and not report.crossings, "\n".join(report.problems())
    return report


def off_dem_line_vertices(geotransform, dem_z, valid, vertices, triangles, line, snap=SNAP):
    """Vertices of a hard breakline without Z whose z is not the DEM's along it.

    The line's vertices are those of the chains of TIN edges that cover it (``(k, 2)`` world), as
    :func:`check_breaklines` finds them (its uncovered pieces have none: that check reports them);
    a free vertex beside the chain within ``snap`` is not the line's.  Each must have the DEM's
    bilinear value at its own position, up to what moving it by ``snap`` changes it: the relief
    of the 3 x 3 cells around it times ``snap``, and float rounding.  Vertices whose cells hold
    nodata are left out.  Returns ``(ids, z, expected)`` arrays.
    """
    z = np.asarray(dem_z, dtype=np.float64)
    rows, cols = z.shape
    vertices = np.asarray(vertices, dtype=np.float64)
    points = grid_points(geotransform, vertices)
    report = check_breaklines(geotransform, z.shape, vertices, triangles, [line], snap=snap)
    ids = np.unique(np.concatenate([chain for _, _, chain in report.chains] + [np.zeros(0, dtype=np.int64)]))
    ids = ids[(points[ids, 0] >= 0) & (points[ids, 0] <= cols - 1)]
    ids = ids[(points[ids, 1] >= 0) & (points[ids, 1] <= rows - 1)]
    c, r = points[ids, 0], points[ids, 1]
    c0, r0 = (
        np.clip(np.floor(c).astype(np.int64), 0, max(cols - 2, 0)),
        np.clip(np.floor(r).astype(np.int64), 0, max(rows - 2, 0)),
    )
    fc, fr = c - c0, r - r0
    c1, r1 = np.minimum(c0 + 1, cols - 1), np.minimum(r0 + 1, rows - 1)
    expected = (z[r0, c0] * (1 - fc) + z[r0, c1] * fc) * (1 - fr) + (z[r1, c0] * (1 - fc) + z[r1, c1] * fc) * fr
    around = np.stack([np.clip(np.rint(r) + dr, 0, rows - 1).astype(np.int64) for dr in (-1, 0, 1)])
    across = np.stack([np.clip(np.rint(c) + dc, 0, cols - 1).astype(np.int64) for dc in (-1, 0, 1)])
    block = z[around[:, None, :], across[None, :, :]].reshape(9, -1)
    held = np.asarray(valid, dtype=bool)[around[:, None, :], across[None, :, :]].reshape(9, -1).all(axis=0)
    slack = np.ptp(block, axis=0) * snap + 1e-9 * (1 + np.abs(expected))
    bad = held & (np.abs(vertices[ids, 2] - expected) > slack)
    return ids[bad], vertices[ids[bad], 2], expected[bad]


# --------------------------------------------------------------------------------------------------
# Polygons, in floating point: areas, and which cells or centroids are inside (points within the
# snap distance of an outline are left out by the callers, so rounding cannot decide them)


def _shoelace(ring):
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _perimeter(rings):
    return sum(float(np.hypot(*(np.roll(ring, -1, axis=0) - ring).T).sum()) for ring, _ in rings)


def _inside(points, rings):
    """Even-odd test of ``points`` (k, 2) against ``rings`` (grid arrays)."""
    inside = np.zeros(len(points), dtype=bool)
    x, y = points[:, 0], points[:, 1]
    for ring in rings:
        a, b = ring, np.roll(ring, -1, axis=0)
        for (ax, ay), (bx, by) in zip(a, b):
            straddle = (ay > y) != (by > y)
            with np.errstate(divide="ignore", invalid="ignore"):
                crossing_x = ax + (y - ay) * (bx - ax) / (by - ay)
            inside ^= straddle & (crossing_x > x)
    return inside


def _near_rings(points, rings, distance):
    """Which ``points`` are within ``distance`` of an edge of ``rings``."""
    near = np.zeros(len(points), dtype=bool)
    for ring in rings:
        for a, b in zip(ring, np.roll(ring, -1, axis=0)):
            lo, hi = np.minimum(a, b) - distance, np.maximum(a, b) + distance
            box = np.flatnonzero(((points >= lo) & (points <= hi)).all(axis=1))
            near[box[_dist_to_segment(points[box], a, b) <= distance]] = True
    return near


def _clip_convex(subject, window):
    """Sutherland-Hodgman: ``subject`` (k, 2) clipped by the convex ``window`` (j, 2).  The
    subject may be non-convex: its clipped signed area is still that of its part in the window."""
    orientation = np.sign(_shoelace(window))
    out = [np.asarray(p, dtype=np.float64) for p in subject]
    for c0, c1 in zip(window, np.roll(window, -1, axis=0)):
        if not out:
            break
        points, out = out, []

        def side(p, c0=c0, c1=c1):
            return orientation * ((c1[0] - c0[0]) * (p[1] - c0[1]) - (c1[1] - c0[1]) * (p[0] - c0[0]))

        for previous, current in zip(points[-1:] + points[:-1], points):
            sp, sc = side(previous), side(current)
            if (sc >= 0) != (sp >= 0):
                out.append(previous + (current - previous) * (sp / (sp - sc)))
            if sc >= 0:
                out.append(current)
    return np.array(out).reshape(-1, 2)


def _clipped_area(rings, window):
    """Area of the polygon ``rings`` (exterior first, holes after) inside the convex ``window``."""
    area = 0.0
    for ring, exterior in rings:
        part = abs(_shoelace(_clip_convex(ring, window))) if len(ring) >= 3 else 0.0
        area += part if exterior else -part
    return area


def _extent(shape):
    rows, cols = shape
    return np.array([[0.0, 0.0], [cols - 1.0, 0.0], [cols - 1.0, rows - 1.0], [0.0, rows - 1.0]])


def _triangle_geometry(points, triangles):
    corners = points[np.asarray(triangles, dtype=np.int64).reshape(-1, 3)]
    u, v = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    return corners.mean(axis=1), 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]), corners


# --------------------------------------------------------------------------------------------------
# Flat areas


@dataclass
class FlatAreaReport:
    """What :func:`check_flat_area` found, areas in cells².

    Attributes
    ----------
    z : float
        The lake's z: the one given, or the lowest valid DEM value at a cell centre inside (any of
        :func:`lake_z_choices`).
    not_flat : ndarray of int64
        Triangles whose centroid is inside (by more than the snap distance) with a vertex z other
        than the lake's.
    area_covered, area_expected, area_tolerance : float
        The area of the triangles whose centroid is inside, the polygon's within the grid's extent
        of cell centres, and the difference allowed (snap distance × perimeter).
    shore : BreaklineReport
        The outline checked as a breakline.
    """

    z: float
    not_flat: np.ndarray
    area_covered: float
    area_expected: float
    area_tolerance: float
    shore: BreaklineReport

    def problems(self):
        out = (
            [f"{len(self.not_flat)} triangles inside the lake are not at z = {self.z!r}"] if len(self.not_flat) else []
        )
        if abs(self.area_covered - self.area_expected) > self.area_tolerance:
            out.append(
                f"the lake's triangles cover {self.area_covered:.4f} cells², its polygon {self.area_expected:.4f} "
                f"(± {self.area_tolerance:.4f})"
            )
        return out + self.shore.problems()


def lake_z(geotransform, dem_z, valid, polygon):
    """The lowest valid DEM value at a cell centre inside ``polygon`` (hydro-flattening's z)."""
    inside, _ = cells_inside(geotransform, np.shape(dem_z), polygon, 0.0)
    inside &= np.asarray(valid).ravel()
    if not inside.any():
        raise ValueError("the flat area holds no valid cell centre: give its z")
    return float(np.asarray(dem_z, dtype=np.float64).ravel()[inside].min())


def lake_z_choices(geotransform, dem_z, valid, polygon, snap=SNAP):
    """The z values hydro-flattening may give a lake whose shore moves by up to ``snap``: the
    lowest valid DEM value at the centres inside, each centre within ``snap`` of the shore in or
    out (sorted; empty when no choice holds a centre)."""
    inside, near = cells_inside(geotransform, np.shape(dem_z), polygon, snap)
    valid = np.asarray(valid).ravel()
    z = np.asarray(dem_z, dtype=np.float64).ravel()
    sure, maybe = z[inside & ~near & valid], z[near & valid]
    floor = sure.min(initial=np.inf)
    return (
        np.unique(np.append(maybe[maybe < floor], floor if sure.size else [])) if (sure.size or maybe.size) else maybe
    )


def cells_inside(geotransform, shape, polygon, snap=SNAP):
    """Flat masks of the cell centres inside ``polygon``, and of those within ``snap`` of its outline."""
    rings = [ring for ring, _ in polygon_rings(geotransform, [polygon])]
    rows, cols = shape
    row, col = np.mgrid[0:rows, 0:cols]
    centres = np.column_stack((col.ravel(), row.ravel())).astype(np.float64)
    return _inside(centres, rings), _near_rings(centres, rings, snap) if snap else np.zeros(rows * cols, dtype=bool)


def check_flat_area(geotransform, dem_z, valid, vertices, triangles, polygon, z=None, snap=SNAP):
    """Check that the TIN is exactly flat over a flat area (a lake) and follows its shore.

    ``polygon`` is a sequence of world rings, exterior first; ``z`` the lake's elevation, or None
    for :func:`lake_z`.  Returns a :class:`FlatAreaReport`.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    rings = polygon_rings(geotransform, [polygon])
    points = grid_points(geotransform, vertices)
    centroids, areas, _ = _triangle_geometry(points, triangles)
    inside = _inside(centroids, [ring for ring, _ in rings])
    clearly = inside & ~_near_rings(centroids, [ring for ring, _ in rings], snap)
    corner_z = vertices[np.asarray(triangles, dtype=np.int64).reshape(-1, 3), 2]
    if z is None:
        # Which centres are inside depends on the snap near the shore: the TIN's lake z, when it
        # is one of the choices that leaves, else the lowest value inside.
        choices = lake_z_choices(geotransform, dem_z, valid, polygon, snap)
        values, counts = np.unique(corner_z[clearly], return_counts=True)
        held = values[np.argmax(counts)] if values.size else np.nan
        z = float(held) if held in choices else lake_z(geotransform, dem_z, valid, polygon)
    z = float(z)
    return FlatAreaReport(
        z=z,
        not_flat=np.flatnonzero(clearly & (corner_z != z).any(axis=1)),
        area_covered=float(areas[inside].sum()),
        area_expected=_clipped_area(rings, _extent(np.shape(dem_z))),
        area_tolerance=snap * _perimeter(rings) + 1e-9,
        shore=check_breaklines(geotransform, np.shape(dem_z), vertices, triangles, polygon, snap=snap, closed=True),
    )


def assert_flat(*args, **kwargs):
    """:func:`check_flat_area`, failing with what it found."""
    report = check_flat_area(*args, **kwargs)
    assert not report.problems(), "\n".join(report.problems())
    return report


# --------------------------------------------------------------------------------------------------
# Boundary


@dataclass
class BoundaryReport:
    """What :func:`check_boundary` found, areas in cells².

    Attributes
    ----------
    outside : ndarray of int64
        Triangles whose centroid is outside the boundary by more than the snap distance.
    area_covered, area_expected, area_tolerance : float
        The TIN's area, that of the boundary within the reference TIN (the run without
        constraints), and the difference allowed (snap distance × the outline's length).
    outline : BreaklineReport
        TIN edges crossing the outline (its coverage is not asked: over voids no triangle is).
    """

    outside: np.ndarray
    area_covered: float
    area_expected: float
    area_tolerance: float
    outline: BreaklineReport

    def problems(self):
        out = [f"{len(self.outside)} triangles outside the boundary"] if len(self.outside) else []
        if abs(self.area_covered - self.area_expected) > self.area_tolerance:
            out.append(
                f"the TIN covers {self.area_covered:.4f} cells², the boundary within the unconstrained TIN "
                f"{self.area_expected:.4f} (± {self.area_tolerance:.4f})"
            )
        return out + self.outline.problems()


def area_within(geotransform, reference_vertices, reference_triangles, polygons):
    """Area, in cells², of ``polygons`` (world) inside the union of a TIN's triangles."""
    rings = polygon_rings(geotransform, polygons)
    points = grid_points(geotransform, reference_vertices)
    centroids, areas, corners = _triangle_geometry(points, reference_triangles)
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    straddles = np.zeros(len(areas), dtype=bool)
    for ring, _ in rings:
        for a, b in zip(ring, np.roll(ring, -1, axis=0)):
            straddles |= ((lo <= np.maximum(a, b)) & (hi >= np.minimum(a, b))).all(axis=1)
    inside = _inside(centroids, [ring for ring, _ in rings])
    area = float(areas[inside & ~straddles].sum())
    for t in np.flatnonzero(straddles):
        area += _clipped_area(rings, corners[t])
    return area


def check_boundary(
    geotransform, shape, vertices, triangles, boundary, reference_vertices, reference_triangles, snap=SNAP
):
    """Check that the TIN covers exactly the boundary's area within the unconstrained run's TIN.

    ``boundary`` is a sequence of polygons (a multipolygon's parts), each a sequence of world
    rings; the reference TIN is the same run's without constraints.  Returns a
    :class:`BoundaryReport`.
    """
    rings = polygon_rings(geotransform, boundary)
    points = grid_points(geotransform, vertices)
    centroids, areas, _ = _triangle_geometry(points, triangles)
    outlines = [ring for ring, _ in rings]
    outside = ~_inside(centroids, outlines) & ~_near_rings(centroids, outlines, snap)
    lines = [ring for polygon in boundary for ring in polygon]
    return BoundaryReport(
        outside=np.flatnonzero(outside),
        area_covered=float(areas.sum()),
        area_expected=area_within(geotransform, reference_vertices, reference_triangles, boundary),
        area_tolerance=snap * _perimeter(rings) + 1e-9,
        outline=check_breaklines(
            geotransform, shape, vertices, triangles, lines, snap=snap, closed=True, coverage=False
        ),
    )


def assert_boundary_followed(*args, **kwargs):
    """:func:`check_boundary`, failing with what it found."""
    report = check_boundary(*args, **kwargs)
    assert not report.problems(), "\n".join(report.problems())
    return report


# --------------------------------------------------------------------------------------------------
# The ε bound at counted cells


@dataclass(frozen=True)
class CountedError:
    """The TIN's error at the counted cells (valid, outside every flat area, inside the boundary).

    Attributes
    ----------
    max_error : float
        Largest |TIN - DEM| at a counted cell inside a triangle (0 when none is).
    where : (row, col)
        That cell, (-1, -1) when none.
    n_counted : int
        Counted cells.
    n_uncovered : int
        Counted cells inside no triangle.
    n_ambiguous : int
        Valid cells within the snap distance of a flat area's or the boundary's outline: the snap
        may put them on either side, so they are not measured.
    """

    max_error: float
    where: tuple
    n_counted: int
    n_uncovered: int
    n_ambiguous: int


def counted_cells(geotransform, valid, flat_areas=(), boundary=(), snap=SNAP):
    """``(counted, ambiguous)`` boolean grids: the valid cells whose error counts, and the valid
    cells within ``snap`` of the boundary's outline or :data:`SHORE` of a flat area's (in neither)."""
    valid = np.asarray(valid, dtype=bool)
    rows, cols = valid.shape
    row, col = np.mgrid[0:rows, 0:cols]
    centres = np.column_stack((col.ravel(), row.ravel())).astype(np.float64)
    counted = valid.ravel().copy()
    near = np.zeros(valid.size, dtype=bool)
    for polygon in flat_areas:
        rings = [ring for ring, _ in polygon_rings(geotransform, [polygon])]
        counted &= ~_inside(centres, rings)
        near |= _near_rings(centres, rings, max(snap, SHORE))
    if len(boundary):
        rings = [ring for ring, _ in polygon_rings(geotransform, boundary)]
        counted &= _inside(centres, rings)
        near |= _near_rings(centres, rings, snap)
    ambiguous = valid.ravel() & near
    return (counted & ~near).reshape(valid.shape), ambiguous.reshape(valid.shape)


def counted_error(geotransform, dem_z, valid, vertices, triangles, flat_areas=(), boundary=(), snap=SNAP):
    """The ε measurement at counted cells only (:func:`counted_cells`), as a :class:`CountedError`.

    The TIN's surface at the cell centres comes from the rasterizer of core's independent
    evaluator (:func:`core.tin.evaluate.tin_at_cells`, as ``evaluate_tin`` measures it), taken at
    the counted cells only.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    z = np.asarray(dem_z, dtype=np.float64)
    counted, ambiguous = counted_cells(geotransform, valid, flat_areas, boundary, snap)
    counted_flat, z_flat = counted.ravel(), z.ravel()
    points = grid_points(geotransform, vertices)
    error = np.full(z.size, -1.0)
    for _, cell, surface in tin_at_cells(points[:, 0], points[:, 1], vertices[:, 2], triangles, z.shape):
        keep = counted_flat[cell]
        np.maximum.at(error, cell[keep], np.abs(surface[keep] - z_flat[cell[keep]]))
    worst = int(np.argmax(error))
    return CountedError(
        max_error=max(float(error[worst]), 0.0),
        where=divmod(worst, z.shape[1]) if error[worst] >= 0 else (-1, -1),
        n_counted=int(counted.sum()),
        n_uncovered=int(np.count_nonzero(counted_flat & (error < 0))),
        n_ambiguous=int(ambiguous.sum()),
    )
