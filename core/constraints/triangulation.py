"""A mutable constrained triangulation of integer lattice points, grown from an existing TIN.

:class:`ConformingTriangulation` starts from any triangulation (a TIN's triangles, not necessarily
convex, with holes) and takes constraints into it: points are inserted in batches (a triangle
split in three, an edge in two or four) with Lawson's flips restoring the Delaunay property
around them, never across a constrained edge; segments are recovered by Sloan's edge flipping
(:class:`..patches.cdt.FlipMesh`), split where they pass through a vertex; a point inserted on a
constrained edge splits the constraint.  Every predicate is exact on the lattice
(:mod:`..tin.triangulation`).  Storage is that of
:class:`..tin.triangulation.LatticeTriangulation`: counter-clockwise triangles in ``(col, row)``
axes, ``neighbours[t, i]`` across edge ``vertices[t, i] -> vertices[t, (i + 1) % 3]``, -1 on the
outline; each constrained edge remembers the constraint segment it is part of.

Segments that leave the triangulation (over voids, outside a non-convex outline) are cut where
they leave it by :func:`cut_at_outline`, on the outline edge or just inside (see there for how
far the cut point may be from the crossing); :meth:`ConformingTriangulation.add_outline_triangle`
and :meth:`ConformingTriangulation.cut_off_corner` let a caller first put an outline vertex
nearer a crossing.  In-circle tests are exact too (int64, or Python integers on large spans).
"""

import numpy as np

from ..batching import ranks_in_runs
from ..errors import InternalError
from ..patches.cdt import KEY, ConstrainedTriangulation, FlipMesh, edge_keys
from ..tin.triangulation import first_claims, orientation, with_room

# Point location buckets hold about this many triangles each.
TRIANGLES_PER_BUCKET = 4


def edge_neighbours(triangles):
    """``neighbours`` of counter-clockwise ``triangles`` (m, 3): the triangle across each edge
    ``i -> i + 1``, -1 where no triangle shares it."""
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    m = len(triangles)
    start, end = triangles.ravel(), triangles[:, [1, 2, 0]].ravel()
    # The two slots of an edge share its undirected key: next to each other once sorted.
    key = np.minimum(start, end) * KEY + np.maximum(start, end)
    order = np.argsort(key)
    first = np.flatnonzero(key[order][1:] == key[order][:-1])
    a, b = order[first], order[first + 1]
    opposite = start[a] == end[b]
    a, b = a[opposite], b[opposite]
    neighbours = np.full(3 * m, -1, dtype=np.int64)
    neighbours[a], neighbours[b] = b // 3, a // 3
    return neighbours.reshape(m, 3)


def locate_points(tx, ty, px, py):
    """The triangle each point lies inside or on, -1 for none (exact in integers).

    Parameters
    ----------
    tx, ty : ndarray of int64, shape (m, 3)
        Corners of counter-clockwise triangles.
    px, py : ndarray of int64, shape (k,)

    Returns
    -------
    ndarray of int64, shape (k,)
        The first containing triangle, by bucket then triangle order, for points on a shared
        edge or vertex.
    """
    px, py = np.asarray(px, dtype=np.int64), np.asarray(py, dtype=np.int64)
    found = np.full(len(px), -1, dtype=np.int64)
    if len(px) == 0 or len(tx) == 0:
        return found
    low_x, low_y = tx.min(axis=1), ty.min(axis=1)
    high_x, high_y = tx.max(axis=1), ty.max(axis=1)
    origin_x, origin_y = int(low_x.min()), int(low_y.min())
    extent = max(int(high_x.max()) - origin_x, int(high_y.max()) - origin_y, 1)
    # Square buckets, about TRIANGLES_PER_BUCKET triangles each over the triangles' box.
    n_side = max(1, int(np.sqrt(len(tx) / TRIANGLES_PER_BUCKET)))
    size = extent // n_side + 1
    bx0, by0 = (low_x - origin_x) // size, (low_y - origin_y) // size
    bx1, by1 = (high_x - origin_x) // size, (high_y - origin_y) // size
    width = bx1 - bx0 + 1
    count = width * (by1 - by0 + 1)
    owner = np.repeat(np.arange(len(tx)), count)
    offset = ranks_in_runs(count)
    bucket = (by0[owner] + offset // width[owner]) * (n_side + 2) + bx0[owner] + offset % width[owner]
    order = np.argsort(bucket, kind="stable")
    bucket, owner = bucket[order], owner[order]
    inside = (px >= origin_x) & (py >= origin_y) & (px <= origin_x + extent) & (py <= origin_y + extent)
    point = np.flatnonzero(inside)
    key = ((py[point] - origin_y) // size) * (n_side + 2) + (px[point] - origin_x) // size
    first, last = np.searchsorted(bucket, key), np.searchsorted(bucket, key, side="right")
    n = last - first
    pair_point = np.repeat(point, n)
    pair_triangle = owner[np.repeat(first, n) + ranks_in_runs(n)]
    x, y = tx[pair_triangle], ty[pair_triangle]
    qx, qy = px[pair_point], py[pair_point]
    hit = np.ones(len(pair_point), dtype=bool)
    for i in range(3):
        j = (i + 1) % 3
        hit &= orientation(x[:, i], y[:, i], x[:, j], y[:, j], qx, qy) >= 0
    pair_point, pair_triangle = pair_point[hit], pair_triangle[hit]
    # The first hit of each point (pairs are by point, then bucket order).
    first_hit = np.ones(len(pair_point), dtype=bool)
    first_hit[1:] = pair_point[1:] != pair_point[:-1]
    found[pair_point[first_hit]] = pair_triangle[first_hit]
    return found


def triangles_near(tx, ty, start, end, margin=0):
    """Which triangles (corners ``tx, ty``, shape (m, 3)) have bounding boxes meeting the box of
    some segment ``start -> end`` (int64 pairs) grown by ``margin``: every triangle a segment
    crosses or touches, and every one holding a point within ``margin`` of a segment's box."""
    near = np.zeros(len(tx), dtype=bool)
    if len(tx) == 0 or len(start) == 0:
        return near
    low_x, low_y, high_x, high_y = tx.min(axis=1), ty.min(axis=1), tx.max(axis=1), ty.max(axis=1)
    origin_x, origin_y = int(low_x.min()), int(low_y.min())
    extent = max(int(high_x.max()) - origin_x, int(high_y.max()) - origin_y, 1)
    size = extent // max(1, int(np.sqrt(len(tx)))) + 1
    n = extent // size + 1
    # Buckets covered by the grown segment boxes: a 2-d difference array, summed.
    box_low = np.minimum(start, end) - margin
    box_high = np.maximum(start, end) + margin
    bx0 = np.clip((box_low[:, 0] - origin_x) // size, 0, n)
    by0 = np.clip((box_low[:, 1] - origin_y) // size, 0, n)
    bx1 = np.clip((box_high[:, 0] - origin_x) // size + 1, 0, n)
    by1 = np.clip((box_high[:, 1] - origin_y) // size + 1, 0, n)
    cover = np.zeros((n + 1, n + 1), dtype=np.int64)
    for row, col, sign in ((by0, bx0, 1), (by0, bx1, -1), (by1, bx0, -1), (by1, bx1, 1)):
        np.add.at(cover, (row, col), sign)
    marked = np.cumsum(np.cumsum(cover, axis=0), axis=1)[:n, :n] > 0
    # Marked buckets in each triangle's range of buckets, by a summed-area table.
    table = np.zeros((n + 1, n + 1), dtype=np.int64)
    table[1:, 1:] = np.cumsum(np.cumsum(marked, axis=0), axis=1)
    tx0, ty0 = (low_x - origin_x) // size, (low_y - origin_y) // size
    tx1, ty1 = (high_x - origin_x) // size + 1, (high_y - origin_y) // size + 1
    return table[ty1, tx1] - table[ty0, tx1] - table[ty1, tx0] + table[ty0, tx0] > 0


def lattice_points_on(p, q, s):
    """The lattice point on segment ``p q`` (int64 pairs, arrays of them) nearest to
    ``p + s (q - p)``, ``s`` in [0, 1]: segment ``p q`` holds ``gcd(dx, dy) + 1`` lattice points,
    evenly spaced."""
    d = q - p
    steps = np.gcd(np.abs(d[:, 0]), np.abs(d[:, 1]))
    k = np.clip(np.rint(s * steps), 0, steps).astype(np.int64)
    return p + (d // np.maximum(steps, 1)[:, None]) * k[:, None]


def outline_crossings(start, end, outline_start, outline_end):
    """Where segments properly cross outline edges (exact): ``(segment, edge, s)``, the crossing
    at ``outline_start + s (outline_end - outline_start)`` of the edge (s in (0, 1), float)."""
    seg, edge = _candidate_pairs(start, end, outline_start, outline_end)
    a, b = start[seg], end[seg]
    p, q = outline_start[edge], outline_end[edge]
    o_a = orientation(p[:, 0], p[:, 1], q[:, 0], q[:, 1], a[:, 0], a[:, 1])
    o_b = orientation(p[:, 0], p[:, 1], q[:, 0], q[:, 1], b[:, 0], b[:, 1])
    o_p = orientation(a[:, 0], a[:, 1], b[:, 0], b[:, 1], p[:, 0], p[:, 1])
    o_q = orientation(a[:, 0], a[:, 1], b[:, 0], b[:, 1], q[:, 0], q[:, 1])
    proper = (np.sign(o_a) * np.sign(o_b) < 0) & (np.sign(o_p) * np.sign(o_q) < 0)
    s = o_p[proper] / (o_p[proper] - o_q[proper]).astype(np.float64)
    return seg[proper], edge[proper], s


def cut_at_outline(start, end, outline_start, outline_end, locate, on_outline=None):
    """The pieces of segments inside a triangulation, cut where they cross its outline.

    Parameters
    ----------
    start, end : ndarray of int64, shape (s, 2)
        Lattice points of the segments.
    outline_start, outline_end : ndarray of int64, shape (e, 2)
        The outline edges (edges of one triangle only).
    locate : callable(px, py, scale) -> bool ndarray
        Whether points ``(px, py) / scale`` lie inside or on the triangulation.
    on_outline : ndarray of bool, shape (s,), optional
        Segments always cut on the outline edge itself (polygon outlines: their pieces must
        meet the outline to close the regions they bound).

    Returns
    -------
    piece_start, piece_end : ndarray of int64, shape (k, 2)
    piece_segment : ndarray of int64, shape (k,)
        The segment each piece is part of.

    Notes
    -----
    A segment is cut at the outline's vertices on it and where it crosses an outline edge; the
    pieces whose ends and midpoint lie inside or on the triangulation are kept.  An outline edge ``p q``
    holds ``gcd(q - p) + 1`` evenly spaced lattice points, so its nearest one may be up to
    ``|q - p| / (2 gcd(q - p))`` from the crossing: within ``sqrt(2) / 2`` lattice units
    (``sqrt(2) / 32`` cell) on edges along rows, columns and diagonals of cells, farther on long
    edges at other angles (callers may first put outline vertices near such crossings).  The
    cut point is that lattice point when it is within ``sqrt(2) / 2`` lattice units, or the
    segment is ``on_outline``; else the nearest of the four lattice points around the crossing
    that lies inside the triangulation on the inner side of the edge (within ``sqrt(2)`` lattice
    units = ``sqrt(2) / 16`` cell), and the piece ends there: between it and the outline no TIN
    edge follows the segment, and edges there may cross it; where none of the four is inside
    (a sliver's tip), the edge's lattice point however far.
    """
    start, end = np.asarray(start, dtype=np.int64), np.asarray(end, dtype=np.int64)
    breaks_segment = [np.arange(len(start)), np.arange(len(start))]
    breaks_point = [start, end]
    breaks_t = [np.zeros(len(start)), np.ones(len(start))]
    if len(outline_start):
        seg, edge, s = outline_crossings(start, end, outline_start, outline_end)
        inside = np.ones(len(seg), dtype=bool) if on_outline is None else ~on_outline[seg]
        breaks_segment.append(seg)
        breaks_point.append(_cut_points(outline_start[edge], outline_end[edge], s, locate, inside))
        # Outline vertices on a segment (between its ends) are cut points too.
        seg, corner = _candidate_pairs(start, end, outline_start, outline_start + 0)
        a, b, v = start[seg], end[seg], outline_start[corner]
        on = (orientation(a[:, 0], a[:, 1], b[:, 0], b[:, 1], v[:, 0], v[:, 1]) == 0) & _between(a, v, b)
        breaks_segment.append(seg[on])
        breaks_point.append(v[on])
        for k in range(2, len(breaks_point)):
            breaks_t.append(_along(start[breaks_segment[k]], end[breaks_segment[k]], breaks_point[k]))
    segment = np.concatenate(breaks_segment)
    point = np.concatenate(breaks_point)
    t = np.concatenate(breaks_t)
    order = np.lexsort((t, segment))
    segment, point = segment[order], point[order]
    same = (segment[1:] == segment[:-1]) & np.any(point[1:] != point[:-1], axis=1)
    first, second = point[:-1][same], point[1:][same]
    middle = first + second  # doubled coordinates of the midpoint
    # Both ends inside too: a cut point moved inside must not pull in a piece from outside.
    keep = (
        locate(middle[:, 0], middle[:, 1], 2)
        & locate(first[:, 0], first[:, 1], 1)
        & locate(second[:, 0], second[:, 1], 1)
    )
    return first[keep], second[keep], segment[:-1][same][keep]


def _cut_points(p, q, s, locate, inside):
    """The cut points of :func:`cut_at_outline` at crossings ``p + s (q - p)`` of outline edges
    ``p -> q``; ``inside``: one inside the triangulation may be taken."""
    crossing = p + s[:, None] * (q - p)
    best = lattice_points_on(p, q, s)
    # -1: the edge's own lattice point stays.
    best_distance = np.where(~inside | (np.hypot(*(best - crossing).T) <= np.sqrt(0.5)), -1.0, np.inf)
    low = np.floor(crossing).astype(np.int64)
    for dx in (0, 1):
        for dy in (0, 1):
            c = low + [dx, dy]
            usable = (best_distance >= 0) & (orientation(p[:, 0], p[:, 1], q[:, 0], q[:, 1], c[:, 0], c[:, 1]) >= 0)
            usable[usable] = locate(c[usable, 0], c[usable, 1], 1)
            distance = np.hypot(*(c - crossing).T)
            better = usable & (distance < best_distance)
            best[better], best_distance[better] = c[better], distance[better]
    return best


def _between(a, v, b):
    """Whether ``v`` is strictly between ``a`` and ``b`` on their segment, given collinear."""
    inside = np.ones(len(a), dtype=bool)
    for k in range(2):
        low, high = np.minimum(a[:, k], b[:, k]), np.maximum(a[:, k], b[:, k])
        inside &= (low <= v[:, k]) & (v[:, k] <= high)
    return inside & np.any(v != a, axis=1) & np.any(v != b, axis=1)


def _along(a, b, v):
    """The position of points ``v`` projected on segments ``a b``, 0 at ``a``, 1 at ``b``."""
    d = (b - a).astype(np.float64)
    return np.einsum("ij,ij->i", (v - a).astype(np.float64), d) / np.einsum("ij,ij->i", d, d)


def _candidate_pairs(start, end, other_start, other_end):
    """Pairs (segment, other segment) whose bounding boxes overlap, found by sweeping in x."""
    low = np.minimum(start[:, 0], end[:, 0])
    high = np.maximum(start[:, 0], end[:, 0])
    other_low = np.minimum(other_start[:, 0], other_end[:, 0])
    other_high = np.maximum(other_start[:, 0], other_end[:, 0])
    order = np.argsort(other_low)
    sorted_low = other_low[order]
    # Others starting before this segment ends; those that also end after it starts overlap.
    stop = np.searchsorted(sorted_low, high, side="right")
    seg = np.repeat(np.arange(len(start)), stop)
    other = order[ranks_in_runs(stop)]
    keep = other_high[other] >= low[seg]
    seg, other = seg[keep], other[keep]
    y_low = np.minimum(start[seg, 1], end[seg, 1])
    y_high = np.maximum(start[seg, 1], end[seg, 1])
    keep = (np.maximum(other_start[other, 1], other_end[other, 1]) >= y_low) & (
        np.minimum(other_start[other, 1], other_end[other, 1]) <= y_high
    )
    return seg[keep], other[keep]


class ConformingTriangulation(ConstrainedTriangulation):
    """A lattice triangulation with vertex elevations whose constrained edges, each part of a
    numbered constraint segment, are never flipped.

    Made by :meth:`of_triangles`.  Attributes beyond :class:`..tin.triangulation.LatticeTriangulation`'s:

    z : ndarray of float64, shape (n,)
        Vertex elevations.
    """

    @classmethod
    def of_triangles(cls, cols, rows, z, triangles):
        """The triangulation of lattice points ``cols, rows`` (int64) with elevations ``z`` made
        of ``triangles`` (either orientation, all the same), no constraint yet."""
        cols, rows = np.asarray(cols, dtype=np.int64), np.asarray(rows, dtype=np.int64)
        triangles = np.array(triangles, dtype=np.int64).reshape(-1, 3)
        area = orientation(*(c for k in range(3) for c in (cols[triangles[:, k]], rows[triangles[:, k]])))
        if np.any(area == 0):
            raise InternalError("internal error: a TIN triangle has no area")
        clockwise = area < 0
        triangles[clockwise] = triangles[clockwise][:, ::-1]
        self = cls.from_triangles(cols, rows, triangles, edge_neighbours(triangles))
        self._z = np.array(z, dtype=np.float64)
        # Constrained edges: key -> segment, and the keys sorted for ``_flippable``.
        self._segment_of = {}
        self._pinned = np.zeros(0, dtype=np.int64)
        return self

    @property
    def z(self):
        return self._z[: self._n_vertices]

    def set_z(self, vertices, z):
        self._z[np.asarray(vertices, dtype=np.int64)] = z

    # ------------------------------------------------------------------ constraints

    def _pin(self, a, b, segment):
        for x, y, s in zip(np.atleast_1d(a).tolist(), np.atleast_1d(b).tolist(), np.atleast_1d(segment).tolist()):
            self._segment_of[min(x, y) * KEY + max(x, y)] = s
        self._pinned = np.array(sorted(self._segment_of), dtype=np.int64)

    def _unpin(self, a, b):
        for x, y in zip(np.atleast_1d(a).tolist(), np.atleast_1d(b).tolist()):
            self._segment_of.pop(min(x, y) * KEY + max(x, y), None)
        self._pinned = np.array(sorted(self._segment_of), dtype=np.int64)

    def edge_segments(self, a, b):
        """The constraint segment each edge ``a - b`` is part of, -1 for unconstrained edges."""
        keys = edge_keys(np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64), KEY)
        out = np.full(keys.shape, -1, dtype=np.int64)
        if len(self._pinned) == 0:
            return out
        where = np.minimum(np.searchsorted(self._pinned, keys), len(self._pinned) - 1)
        hit = self._pinned[where] == keys
        out[hit] = [self._segment_of[k] for k in keys[hit].tolist()]
        return out

    def slot_segments(self):
        """(m, 3): the constraint segment of edge ``i`` of each triangle, -1 where unconstrained."""
        v = self.vertices
        return np.column_stack([self.edge_segments(v[:, i], v[:, (i + 1) % 3]) for i in range(3)])

    def constrained_edges(self):
        """``(edges (k, 2), segment (k,))`` of every constrained edge."""
        keys = np.array(sorted(self._segment_of), dtype=np.int64)
        segment = np.array([self._segment_of[k] for k in keys.tolist()], dtype=np.int64)
        return np.column_stack([keys // KEY, keys % KEY]), segment

    # ------------------------------------------------------------------ points

    def outline_slots(self):
        """``(triangle, slot)`` of every edge of one triangle only."""
        return np.nonzero(self.neighbours < 0)

    def outline_edges(self):
        """``(start, end)`` vertex ids of the edges of one triangle only, counter-clockwise
        around the triangulation (its inside on their left)."""
        t, i = self.outline_slots()
        v = self.vertices
        return v[t, i], v[t, (i + 1) % 3]

    def add_outline_triangle(self, t, i, px, py, z):
        """Add a vertex at lattice point ``(px, py)``, right of outline edge ``i`` of triangle
        ``t`` (outside the triangulation), and the triangle joining it to that edge.  The caller
        makes sure the new triangle overlaps none.  Returns the new vertex."""
        p, q = int(self._vertices[t, i]), int(self._vertices[t, (i + 1) % 3])
        c = self._n_vertices
        self._reserve(c + 1, self._n_triangles + 1)
        if len(self._z) < c + 1:
            self._z = with_room(self._z, 2 * len(self._z))
        self._cols[c], self._rows[c], self._z[c] = px, py, z
        self._n_vertices += 1
        u = self._append(1)[0]
        # (q, p, c) is counter-clockwise: c lies right of p -> q; edge q -> p faces t.
        self._vertices[u] = (q, p, c)
        self._neighbours[u] = (t, -1, -1)
        self._neighbours[t, i] = u
        return c

    def cut_off_corner(self, t, i, px, py, z):
        """Insert a vertex at lattice point ``(px, py)`` strictly inside triangle ``t`` and
        remove the triangle it makes with ``t``'s outline edge ``i`` (a triangle at a corner of
        the outline has two), so that the vertex lies on the outline.  Returns the new vertex."""
        p, q = int(self._vertices[t, i]), int(self._vertices[t, (i + 1) % 3])
        c = self._n_vertices
        # Pinned while the flips run, so that the corner stays the triangle (p, q, c).
        self._pin([p, c], [c, q], [-2, -2])
        self.insert_at(np.array([t]), np.array([px]), np.array([py]), np.array([z]))
        self._unpin([p, c], [c, q])
        v = self.vertices
        corner = np.flatnonzero(np.all(np.sort(v, axis=1) == sorted((p, q, c)), axis=1))
        drop = np.zeros(len(v), dtype=bool)
        drop[corner] = True
        self.remove_triangles(drop)
        return c

    def slot_of_edge(self, p, q):
        """``(triangle, slot)`` of the directed edge ``p -> q``, or None."""
        v = self.vertices
        t, i = np.nonzero((v == p) & (v[:, [1, 2, 0]] == q))
        return (int(t[0]), int(i[0])) if len(t) else None

    def contains(self, px, py, scale=1):
        """Whether points ``(px, py) / scale`` lie inside or on a triangle (exact)."""
        v = self.vertices
        return locate_points(self.cols[v] * scale, self.rows[v] * scale, px, py) >= 0

    def contains_near(self, start, end):
        """:meth:`contains` for points within a lattice unit of the boxes of segments
        ``start -> end`` (int64 pairs): only the triangles near them are searched."""
        v = self.vertices
        x, y = self.cols[v], self.rows[v]
        near = triangles_near(x, y, start, end, margin=1)
        x, y = x[near], y[near]
        return lambda px, py, scale=1: locate_points(x * scale, y * scale, px, py) >= 0

    def locate(self, px, py):
        """The triangle each lattice point lies inside or on, -1 outside."""
        v = self.vertices
        return locate_points(self.cols[v], self.rows[v], px, py)

    def vertex_at(self, px, py):
        """The vertex at each lattice point, -1 where there is none."""
        keys = self.cols * KEY + self.rows
        order = np.argsort(keys)
        wanted = np.asarray(px, dtype=np.int64) * KEY + np.asarray(py, dtype=np.int64)
        where = np.minimum(np.searchsorted(keys[order], wanted), max(len(order) - 1, 0))
        hit = keys[order][where] == wanted
        return np.where(hit, order[where], -1)

    def surface_at(self, triangles, px, py):
        """The elevation of the triangles' planes at lattice points (float)."""
        v = self.vertices[triangles]
        x, y, h = self.cols[v].astype(np.float64), self.rows[v].astype(np.float64), self.z[v]
        e1x, e1y, e2x, e2y = x[:, 1] - x[:, 0], y[:, 1] - y[:, 0], x[:, 2] - x[:, 0], y[:, 2] - y[:, 0]
        det = e1x * e2y - e2x * e1y
        dx, dy = px - x[:, 0], py - y[:, 0]
        w1 = (dx * e2y - e2x * dy) / det
        w2 = (e1x * dy - dx * e1y) / det
        return h[:, 0] + w1 * (h[:, 1] - h[:, 0]) + w2 * (h[:, 2] - h[:, 0])

    def insert_at(self, triangles, px, py, z):
        """Insert lattice points, each inside or on its triangle (none at a vertex), with
        elevations ``z`` (NaN: the surface there, which then does not change).

        Points that would split a triangle an earlier point of the batch splits are left out;
        a point on a constrained edge splits the constraint in two.

        Returns
        -------
        inserted : ndarray of bool, shape (k,)
        vertex : ndarray of int64, shape (k,)
            The new vertex of each inserted point, -1 for the others.
        changed : ndarray of int64
            Slots whose triangle is new or replaced.
        """
        triangles = np.asarray(triangles, dtype=np.int64)
        px, py = np.asarray(px, dtype=np.int64), np.asarray(py, dtype=np.int64)
        z = np.asarray(z, dtype=np.float64)
        slot = self.locate_on_edge(triangles, px, py)
        on_edge = slot >= 0
        across = np.full(len(triangles), -1, dtype=np.int64)
        across[on_edge] = self._neighbours[triangles[on_edge], slot[on_edge]]
        # The claims of LatticeTriangulation.insert, made here so that every point passed on
        # is inserted and its vertex id known before the flips run.
        claims = np.concatenate([triangles, across[across >= 0]])
        claimants = np.concatenate([np.arange(len(triangles)), np.flatnonzero(across >= 0)])
        inserted = np.ones(len(triangles), dtype=bool)
        inserted[claimants[~first_claims(claims, claimants)]] = False
        index = np.flatnonzero(inserted)
        t, s = triangles[index], slot[index]
        height = z[index]
        free = np.isnan(height)
        height[free] = self.surface_at(t[free], px[index][free], py[index][free])
        n = self._n_vertices
        vertex = np.full(len(triangles), -1, dtype=np.int64)
        vertex[index] = np.arange(n, n + len(index))
        # Constrained edges split by a point become two constrained edges.
        edge = s >= 0
        a = self._vertices[t[edge], s[edge]]
        b = self._vertices[t[edge], (s[edge] + 1) % 3]
        segment = self.edge_segments(a, b)
        split = segment >= 0
        p = vertex[index][edge][split]
        self._unpin(a[split], b[split])
        self._pin(np.concatenate([a[split], p]), np.concatenate([p, b[split]]), np.tile(segment[split], 2))
        if len(self._z) < n + len(index):
            self._z = with_room(self._z, max(n + len(index), 2 * len(self._z)))
        self._z[n : n + len(index)] = height
        done, changed = self.insert(t, px[index], py[index])
        if not done.all():
            raise InternalError("internal error: a point left out of a batch without a conflict")
        return inserted, vertex, changed

    def insert_points(self, px, py, z):
        """Insert lattice points anywhere, in as many batches as needed (see :meth:`insert_at`).

        Returns the vertex of each point: a new one, the vertex already there, or -1 for points
        outside every triangle.
        """
        px, py = np.asarray(px, dtype=np.int64), np.asarray(py, dtype=np.int64)
        z = np.asarray(z, dtype=np.float64)
        vertex = self.vertex_at(px, py)
        pending = np.flatnonzero(vertex < 0)
        # Repeated points: the first one is inserted, the others take its vertex.
        _, first, inverse = np.unique(px[pending] * KEY + py[pending], return_index=True, return_inverse=True)
        unique = pending[first]
        todo = unique
        # Only the triangles near the points are searched.
        v = self.vertices
        points = np.column_stack([px[todo], py[todo]])
        near = np.flatnonzero(triangles_near(self.cols[v], self.rows[v], points, points))
        found = locate_points(self.cols[v[near]], self.rows[v[near]], px[todo], py[todo])
        triangle = np.where(found >= 0, near[np.maximum(found, 0)], -1)
        while len(todo):
            inside = triangle >= 0
            todo, triangle = todo[inside], triangle[inside]
            inserted, new, changed = self.insert_at(triangle, px[todo], py[todo], z[todo])
            vertex[todo[inserted]] = new[inserted]
            todo, kept = todo[~inserted], triangle[~inserted]
            # A point left out lies in its triangle still, or where triangles were split or
            # flipped: in a changed one.
            near = np.union1d(changed, kept)
            v = self.vertices[near]
            found = locate_points(self.cols[v], self.rows[v], px[todo], py[todo])
            triangle = np.where(found >= 0, near[np.maximum(found, 0)], -1)
            if np.any(found < 0):
                raise InternalError("internal error: a point left out of a batch is in no changed triangle")
        vertex[pending] = vertex[unique][inverse.ravel()]
        return vertex

    # ------------------------------------------------------------------ segments

    def recover_segments(self, start, end, segment):
        """Make every segment ``start[k] - end[k]`` (vertex ids) a chain of constrained edges.

        Returns
        -------
        chain_vertices : list of ndarray
            The vertices each segment passes through, ends first, for each segment.
        leaving : ndarray of int64
            The segments that leave the triangulation between their ends (for
            :func:`cut_at_outline` to cut again); they are recovered as far as the walk went.

        Raises
        ------
        InternalError
            If a segment crosses a constrained edge (constraint segments must not cross).
        """
        start, end = np.asarray(start, dtype=np.int64), np.asarray(end, dtype=np.int64)
        v = self.vertices
        # The walks and flips stay in the triangles the segments cross or end at, and look
        # around those triangles' corners: a FlipMesh of the triangles at those corners only, a
        # neighbour outside as -2 - its id (a hull edge to the walks).
        ends = np.column_stack([self.cols, self.rows])
        corner = np.zeros(len(self.cols), dtype=bool)
        corner[v[triangles_near(self.cols[v], self.rows[v], ends[start], ends[end])].ravel()] = True
        local = np.flatnonzero(corner[v].any(axis=1))
        position = np.full(len(v), -1, dtype=np.int64)
        position[local] = np.arange(len(local))
        nb = self.neighbours[local]
        outside = (nb >= 0) & (position[np.maximum(nb, 0)] < 0)
        nb = np.where(outside, -2 - nb, np.where(nb >= 0, position[np.maximum(nb, 0)], -1))
        mesh = FlipMesh(self.cols, self.rows, v[local], nb)
        chains, leaving = [], []
        segment_of = self._segment_of
        for k, (a, b, s) in enumerate(
            zip(np.asarray(start).tolist(), np.asarray(end).tolist(), np.asarray(segment).tolist())
        ):
            chain = [a, b]
            while a != b:
                if mesh.has_edge(a, b):
                    crossing, stop, at = [], "end", b
                else:
                    crossing, stop, at = mesh.walk(a, b)
                if stop == "hull":
                    leaving.append(k)
                    break
                if any(min(p, q) * KEY + max(p, q) in segment_of for p, q in crossing):
                    raise InternalError(f"internal error: constraint segment {s} crosses another one")
                if crossing:
                    mesh.recover(a, at, crossing)
                segment_of[min(a, at) * KEY + max(a, at)] = s
                if at != b:
                    chain.append(at)
                a = at
            chains.append(np.array(chain, dtype=np.int64))
        self._pinned = np.array(sorted(segment_of), dtype=np.int64)
        triangles = np.array(mesh.tri, dtype=np.int64).reshape(-1, 3)
        nb = np.array(mesh.nb, dtype=np.int64).reshape(-1, 3)
        self._vertices[local] = triangles
        self._neighbours[local] = np.where(nb >= 0, local[np.maximum(nb, 0)], np.where(nb == -1, -1, -2 - nb))
        # Triangles outside facing one whose edge a flip moved: turned to it again.
        t, i = np.nonzero(nb <= -2)
        outer = -2 - nb[t, i]
        a, b = triangles[t, i], triangles[t, (i + 1) % 3]
        corners = self._vertices[outer]
        slot = np.argmax((corners == b[:, None]) & (corners[:, [1, 2, 0]] == a[:, None]), axis=1)
        self._neighbours[outer, slot] = local[t]
        return chains, np.array(leaving, dtype=np.int64)

    # ------------------------------------------------------------------ removal

    def remove_triangles(self, drop):
        """Remove the triangles ``drop`` (bool per triangle); the others may move to new slots."""
        drop = np.asarray(drop, dtype=bool)
        freed = np.flatnonzero(drop)
        if len(freed) == 0:
            return
        nb = self._neighbours[: self._n_triangles]
        facing = (nb >= 0) & drop[np.maximum(nb, 0)]
        nb[facing] = -1
        self._compact(freed, np.zeros(0, dtype=np.int64))

    def remove_vertices(self, candidates):
        """Remove as many of the interior, unconstrained vertices ``candidates`` as possible,
        re-triangulating each hole (:meth:`..tin.triangulation.LatticeTriangulation.remove`).
        Returns the removed vertices."""
        removed = []
        candidates = np.unique(np.asarray(candidates, dtype=np.int64))
        while len(candidates):
            v = self.vertices
            kept = np.zeros(self._n_vertices, dtype=bool)
            kept[self.constrained_edges()[0].ravel()] = True
            kept[np.concatenate(self.outline_edges())] = True
            start = np.full(self._n_vertices, -1, dtype=np.int64)
            start[v.ravel()] = np.repeat(np.arange(len(v)), 3)
            candidates = candidates[~kept[candidates] & (start[candidates] >= 0)]
            # Removed together, no two may be neighbours: the lowest id of neighbours goes first.
            take = candidates[~_has_lower_neighbour(v, candidates, self._n_vertices)]
            if len(take) == 0:
                break
            self.remove(take, start[take])
            removed.append(take)
            candidates = np.setdiff1d(candidates, take)
        return np.concatenate(removed) if removed else np.zeros(0, dtype=np.int64)


def _has_lower_neighbour(triangles, vertices, n):
    """Which of ``vertices`` share an edge with one of ``vertices`` of a lower id."""
    chosen = np.zeros(n, dtype=bool)
    chosen[vertices] = True
    a, b = triangles, triangles[:, [1, 2, 0]]
    both = chosen[a] & chosen[b]
    blocked = np.zeros(n, dtype=bool)
    blocked[np.maximum(a[both], b[both])] = True
    return blocked[vertices]
