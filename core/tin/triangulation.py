"""Incremental Delaunay triangulation of lattice points, with vectorized batch insertion.

Vertices are grid cells with integer coordinates ``(col, row)``, so every predicate (orientation,
in-circle) is evaluated exactly in integers.  A batch inserts at most one point per triangle: points
strictly inside a triangle split it in three, points on an edge split the two triangles sharing it in
four (two on the hull), and Lawson's edge flips then restore the Delaunay property, many flips at a
time on triangles that do not touch each other.  Cocircular points, which lattices are full of, are
left unflipped, so ties are broken by insertion order.

Vertices are removed in batches too (:meth:`LatticeTriangulation.remove`, for decimation): the
hole each leaves is re-triangulated by clipping ears, Delaunay ears first, with the same exact
predicates.

Triangles are stored in slots: ``vertices[t]`` holds three vertex ids counter-clockwise in
``(col, row)`` axes, and ``neighbours[t, i]`` the triangle across edge ``vertices[t, i] ->
vertices[t, (i + 1) % 3]``, or -1 on the hull.  A slot keeps its id when the triangle in it is
replaced, so callers can cache per-slot data and refresh only the slots listed as changed.
"""

import numpy as np

from ..compiled import use_compiled
from ..errors import InputError
from .scan import reduced_rows

# In-circle determinants are exact in int64 while coordinate differences stay below this.
_EXACT_INT64_SPAN = 25_000


def orientation(ax, ay, bx, by, cx, cy):
    """Twice the signed area of triangles ``abc``: > 0 counter-clockwise, 0 collinear (int64)."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def in_circle(ax, ay, bx, by, cx, cy, dx, dy):
    """Sign of the in-circle determinant: > 0 where ``d`` is strictly inside the circle through the
    counter-clockwise triangle ``abc``, 0 where the four points are cocircular."""
    adx, ady, bdx, bdy, cdx, cdy = ax - dx, ay - dy, bx - dx, by - dy, cx - dx, cy - dy
    span = np.max(np.abs([adx, ady, bdx, bdy, cdx, cdy]), axis=0, initial=0)
    if np.any(span >= _EXACT_INT64_SPAN):
        # Python integers never overflow; only huge triangles take this slow path.
        adx, ady, bdx, bdy, cdx, cdy = (v.astype(object) for v in (adx, ady, bdx, bdy, cdx, cdy))
    return _in_circle_sign(adx, ady, bdx, bdy, cdx, cdy)


def _in_circle_sign(adx, ady, bdx, bdy, cdx, cdy):
    """The in-circle sign from the differences ``a - d, b - d, c - d``."""
    det = (
        (adx * adx + ady * ady) * (bdx * cdy - cdx * bdy)
        + (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy)
        + (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady)
    )
    return np.sign(det).astype(np.int64)


# Why vertices cannot be removed.
HULL_VERTEX = "only interior vertices can be removed: a vertex on the hull has no closed hole"
OVERLAPPING_STARS = "vertices removed together must not be neighbours: their stars overlap"
# The slot after and before each slot of a triangle (lookups: cheaper than ``% 3``).
_NEXT_SLOT = np.array([1, 2, 0])
_PREV_SLOT = np.array([2, 0, 1])


def _entries(table, rows, slots):
    """``table[rows, slots]`` of a k x 3 table: a flat ``take`` is about twice as fast as 2-d
    indexing."""
    return table.take(3 * rows + slots)


def _put_entries(table, rows, slots, values):
    """``table[rows, slots] = values`` on a k x 3 table, by flat ids."""
    table.put(3 * rows + slots, values)


def _put_rows(table, rows, *columns):
    """``table[rows] = np.column_stack(columns)`` on a k x 3 table, column by column (row
    assignment is several times slower)."""
    for slot, column in enumerate(columns):
        table.put(3 * rows + slot, column)


def _slot_of(rows, values):
    """The column of each row of ``rows`` (k x 3) that holds the matching entry of ``values``
    (the last column when none does)."""
    return np.where(rows[:, 0] == values, 0, np.where(rows[:, 1] == values, 1, 2))


def first_claims(claims, claimants):
    """Whether each claim ``claimants[i]`` on ``claims[i]`` (non-negative ids) is the lowest one
    on it.

    One sort of ``claim * span + claimant`` puts each claim's lowest claimant first: cheaper
    than a two-key ``lexsort``, and numpy's ``minimum.at`` is several times slower still.
    """
    claims, claimants = np.asarray(claims, dtype=np.int64), np.asarray(claimants, dtype=np.int64)
    if len(claims) == 0:
        return np.ones(0, dtype=bool)
    span = int(claimants.max()) + 1
    ordered = np.sort(claims * span + claimants)
    claim = ordered // span
    first = np.ones(len(ordered), dtype=bool)
    np.not_equal(claim[1:], claim[:-1], out=first[1:])
    lowest = np.empty(int(claim[-1]) + 1, dtype=np.int64)
    lowest[claim[first]] = ordered[first] - claim[first] * span
    return lowest[claims] == claimants


def distinct_slots(slots, n_slots):
    """The distinct entries of ``slots`` (ids below ``n_slots``) in increasing order, as
    ``np.unique`` gives them; by marking slots when there are many (no sort)."""
    if len(slots) * 16 < n_slots:
        return np.unique(slots)
    marked = np.zeros(n_slots, dtype=bool)
    marked[slots] = True
    return np.flatnonzero(marked)


def with_room(values, size, fill=0):
    """``values`` with room for ``size`` rows, the new ones ``fill``.  Zeros come from the system
    untouched, so with ``fill`` 0 the room costs no memory until it is used."""
    shape = (size,) + values.shape[1:]
    grown = np.zeros(shape, values.dtype) if fill == 0 else np.full(shape, fill, values.dtype)
    grown[: len(values)] = values
    return grown


def _clip_ears(cols, rows, polygons, small=False):
    """Triangulations of simple polygons by clipping ears (see
    :meth:`LatticeTriangulation.hole_triangulations`).

    Parameters
    ----------
    cols, rows : ndarray of int64
        Vertex coordinates.
    polygons : ndarray of int64, shape (h, k), k >= 3
        Vertex ids of ``h`` simple polygons of ``k`` corners each, counter-clockwise.
    small : bool
        Coordinate differences are small enough for int64 in-circle determinants.

    Returns
    -------
    ndarray of int64, shape (h, k - 2, 3)
        Counter-clockwise triangles of each polygon.

    A strictly convex corner whose circumcircle holds no polygon vertex strictly inside is an
    ear (every point inside or on its triangle but its corners is strictly inside the circle),
    so only the polygons without such a corner look for an ear.  A clip changes the triangles
    of its two neighbouring corners alone: only theirs are tested again.
    """
    h, size = polygons.shape
    at = np.arange(h)
    remaining = polygons
    empty = _first_empty_circles(cols, rows, polygons, small)
    triangles = []
    while size > 3:
        choice = np.argmax(empty, axis=1)
        no_circle = np.flatnonzero(~empty[at, choice])
        if no_circle.size:
            choice[no_circle] = _first_ears(cols, rows, remaining[no_circle])
        before, after = (choice - 1) % size, (choice + 1) % size
        triangles.append(np.column_stack([remaining[at, before], remaining[at, choice], remaining[at, after]]))
        keep = np.arange(size)[None, :] != choice[:, None]
        size -= 1
        remaining, empty = remaining[keep].reshape(h, size), empty[keep].reshape(h, size)
        if size > 3:
            hole, corner = np.concatenate([at, at]), np.concatenate([before - (before > choice), choice % size])
            empty[hole, corner] = _empty_circles(cols, rows, polygons, remaining, hole, corner, small)
    triangles.append(remaining)
    return np.stack(triangles, axis=1)


def _corner_triangles(remaining, hole, corner):
    """The corners before, at and after positions ``corner`` of the polygons ``remaining[hole]``."""
    size = remaining.shape[1]
    return remaining[hole, (corner - 1) % size], remaining[hole, corner], remaining[hole, (corner + 1) % size]


def _first_empty_circles(cols, rows, polygons, small):
    """:func:`_empty_circles` of every corner of ``polygons`` (h x k), each circle tested at the
    ``k - 3`` polygon vertices other than its corners (on the circle: they never count), one
    position after the corner's triangle at a time (temporaries of the polygons' size)."""
    size = polygons.shape[1]
    x, y = cols[polygons], rows[polygons]
    (ax, ay), (bx, by), (cx, cy) = ((np.roll(x, shift, axis=1), np.roll(y, shift, axis=1)) for shift in (1, 0, -1))
    empty = orientation(ax, ay, bx, by, cx, cy) > 0
    for shift in range(2, size - 1):
        dx, dy = np.roll(x, -shift, axis=1), np.roll(y, -shift, axis=1)
        if small:
            circle = _in_circle_sign(ax - dx, ay - dy, bx - dx, by - dy, cx - dx, cy - dy)
        else:
            circle = in_circle(ax, ay, bx, by, cx, cy, dx, dy)
        empty &= circle <= 0
    return empty


def _empty_circles(cols, rows, polygons, remaining, hole, corner, small):
    """Whether the corner at each position ``corner`` of polygon ``remaining[hole]`` is strictly
    convex with no vertex of ``polygons[hole]`` strictly inside its triangle's circumcircle."""
    a, b, c = _corner_triangles(remaining, hole, corner)
    (ax, ay), (bx, by), (cx, cy) = ((cols[v], rows[v]) for v in (a, b, c))
    empty = orientation(ax, ay, bx, by, cx, cy) > 0
    hole = hole[empty]
    (ax, ay), (bx, by), (cx, cy) = ((x[empty][:, None], y[empty][:, None]) for x, y in ((ax, ay), (bx, by), (cx, cy)))
    link = polygons[hole]
    dx, dy = cols[link], rows[link]
    if small:
        circle = _in_circle_sign(ax - dx, ay - dy, bx - dx, by - dy, cx - dx, cy - dy)
    else:
        circle = in_circle(ax, ay, bx, by, cx, cy, dx, dy)
    empty[empty] = ~reduced_rows(np.logical_or, circle > 0)
    return empty


def _first_ears(cols, rows, polygons):
    """The position of the first ear of each polygon (a row): a strictly convex corner whose
    triangle holds no other vertex of the polygon, inside or on it (0 when there is none)."""
    h, size = polygons.shape
    hole, corner = np.repeat(np.arange(h), size), np.tile(np.arange(size), h)
    a, b, c = _corner_triangles(polygons, hole, corner)
    convex = orientation(cols[a], rows[a], cols[b], rows[b], cols[c], rows[c]) > 0
    hole, corner, a, b, c = hole[convex], corner[convex], a[convex], b[convex], c[convex]
    (ax, ay), (bx, by), (cx, cy) = ((cols[v][:, None], rows[v][:, None]) for v in (a, b, c))
    qx, qy = cols[polygons[hole]], rows[polygons[hole]]
    inside = (
        (orientation(ax, ay, bx, by, qx, qy) >= 0)
        & (orientation(bx, by, cx, cy, qx, qy) >= 0)
        & (orientation(cx, cy, ax, ay, qx, qy) >= 0)
    )
    offset = (np.arange(size)[None, :] - corner[:, None]) % size
    inside &= (offset > 1) & (offset < size - 1)
    ear = np.zeros((h, size), dtype=bool)
    ear[hole, corner] = ~reduced_rows(np.logical_or, inside)
    return np.argmax(ear, axis=1)


def _small(cols, rows):
    """Whether coordinate differences within the box of ``cols, rows`` keep in-circle
    determinants exact in int64 (every later vertex lies inside the first ones' hull)."""
    return bool(len(cols)) and max(np.ptp(cols), np.ptp(rows)) < _EXACT_INT64_SPAN


class LatticeTriangulation:
    """Delaunay triangulation of integer points that grows by batches of insertions.

    Parameters
    ----------
    cols, rows : ndarray of int64
        The vertices of a strictly convex polygon, counter-clockwise in ``(col, row)`` axes; they
        are the first vertices and their fan triangulation, made Delaunay, the first triangles.

    Attributes
    ----------
    cols, rows : ndarray of int64, shape (n,)
        Vertex coordinates.
    vertices : ndarray of int64, shape (m, 3)
    neighbours : ndarray of int64, shape (m, 3)
    """

    def __init__(self, cols, rows):
        cols = np.asarray(cols, dtype=np.int64)
        rows = np.asarray(rows, dtype=np.int64)
        n = len(cols)
        if n < 3:
            raise InputError("a triangulation needs at least three vertices")
        self._cols, self._rows = cols.copy(), rows.copy()
        self._n_vertices = n
        fan = np.arange(1, n - 1)
        self._vertices = np.column_stack([np.zeros(n - 2, np.int64), fan, fan + 1])
        m = n - 2
        self._neighbours = np.full((m, 3), -1, dtype=np.int64)
        # Triangle k = (0, k+1, k+2) meets k-1 across 0 -> k+1 and k+1 across k+2 -> 0.
        self._neighbours[1:, 0] = np.arange(m - 1)
        self._neighbours[:-1, 2] = np.arange(1, m)
        self._n_triangles = m
        # Scratch, all -1 between operations: the position of each replaced triangle in the saved
        # copy of its neighbours.
        self._position = np.full(m, -1, dtype=np.int64)
        self._small = _small(cols, rows)
        if np.any(self._areas(np.arange(m)) <= 0):
            raise InputError("the initial polygon must be strictly convex and counter-clockwise")
        self.legalize(np.column_stack([np.arange(1, m), np.zeros(m - 1, np.int64)]))

    @classmethod
    def from_triangles(cls, cols, rows, vertices, neighbours):
        """A triangulation that starts from given triangles (any triangulation of the points, not
        necessarily Delaunay), stored as :attr:`vertices` and :attr:`neighbours` are.  Insertions
        then restore the Delaunay property around themselves only."""
        self = cls.__new__(cls)
        self._cols = np.array(cols, dtype=np.int64)
        self._rows = np.array(rows, dtype=np.int64)
        self._n_vertices = len(self._cols)
        self._vertices = np.array(vertices, dtype=np.int64).reshape(-1, 3)
        self._neighbours = np.array(neighbours, dtype=np.int64).reshape(-1, 3)
        self._n_triangles = m = len(self._vertices)
        self._position = np.full(m, -1, dtype=np.int64)
        self._small = _small(self._cols, self._rows)
        return self

    def _flippable(self, a, b):
        """Which edges ``a - b`` (vertex ids) flips may replace: all of them here; a subclass may
        pin some."""
        return np.ones(len(a), dtype=bool)

    @property
    def pins_edges(self):
        """Whether a subclass pins edges (overrides :meth:`_flippable`): the compiled loops
        know no pinned edges."""
        return type(self)._flippable is not LatticeTriangulation._flippable

    @property
    def cols(self):
        return self._cols[: self._n_vertices]

    @property
    def rows(self):
        return self._rows[: self._n_vertices]

    @property
    def vertices(self):
        return self._vertices[: self._n_triangles]

    @property
    def neighbours(self):
        return self._neighbours[: self._n_triangles]

    def _areas(self, triangles):
        v = self._vertices[triangles]
        x, y = self._cols[v], self._rows[v]
        return orientation(x[:, 0], y[:, 0], x[:, 1], y[:, 1], x[:, 2], y[:, 2])

    def _reserve(self, n_vertices, n_triangles):
        """Grow the storage so that it holds ``n_vertices`` and ``n_triangles``."""
        if n_vertices > len(self._cols):
            size = max(n_vertices, 2 * len(self._cols))
            self._cols, self._rows = with_room(self._cols, size), with_room(self._rows, size)
        if n_triangles > len(self._vertices):
            size = max(n_triangles, 2 * len(self._vertices))
            self._vertices = with_room(self._vertices, size)
            self._neighbours = with_room(self._neighbours, size)
            self._position = with_room(self._position, size, -1)

    def _save(self, old):
        """Keep the neighbours of triangles ``old`` as they are before replacing them."""
        self._saved = self._neighbours.take(old, axis=0)
        self._position[old] = np.arange(len(old))

    def _saved_neighbours(self, triangles):
        """Neighbour rows of ``triangles`` as they were at the last :meth:`_save`."""
        position = self._position.take(triangles)
        rows = self._neighbours.take(triangles, axis=0)
        replaced = position >= 0
        rows[replaced] = self._saved.take(position[replaced], axis=0)
        return rows

    def _slot_towards(self, triangles, others):
        """Edge slot of each of ``triangles`` whose neighbour is the matching one of ``others``."""
        return _slot_of(self._neighbours.take(triangles, axis=0), others)

    def _rewire(self, old, owner, new_slots, new_edges):
        """Point triangles outside a replaced group at the triangles that now own their edges.

        ``old`` holds the replaced slot ids, in the order they were passed to :meth:`_save`;
        ``owner[k, s]`` is the new triangle that owns old edge ``s`` of ``old[k]``
        (-1 if that edge vanished).  ``new_slots, new_edges`` list, for each new triangle edge that
        faces outwards, ``(triangle, slot)`` and the pair ``(old triangle, old slot)`` it inherits.
        """
        owner_of = self._position
        new_t, new_s = new_slots
        old_t, old_s = new_edges
        outside = _entries(self._saved, owner_of.take(old_t), old_s)
        resolved = np.full(len(new_t), -1, dtype=np.int64)
        has = outside >= 0
        back = np.zeros(len(new_t), dtype=np.int64)
        back[has] = self._slot_towards_old(outside[has], old_t[has])
        replaced = has & (owner_of.take(np.maximum(outside, 0)) >= 0)
        resolved[replaced] = _entries(owner, owner_of.take(outside[replaced]), back[replaced])
        kept = has & ~replaced
        resolved[kept] = outside[kept]
        _put_entries(self._neighbours, new_t, new_s, resolved)
        _put_entries(self._neighbours, outside[kept], back[kept], new_t[kept])
        owner_of[old] = -1
        del self._saved

    def locate_on_edge(self, triangles, cols, rows):
        """For points inside or on ``triangles``: the slot of the edge each lies on, or -1."""
        v = self._vertices.take(triangles, axis=0)
        x, y = self._cols.take(v), self._rows.take(v)
        slot = np.full(len(triangles), -1, dtype=np.int64)
        for i in range(3):
            j = (i + 1) % 3
            on = orientation(x[:, i], y[:, i], x[:, j], y[:, j], cols, rows) == 0
            slot[on] = i
        return slot

    def insert(self, triangles, cols, rows):
        """Insert points, each inside or on the boundary of its triangle, at most one per triangle.

        Points on an edge also split the triangle across it; a point whose split would touch a
        triangle already claimed by an earlier point of the batch is deferred.

        Parameters
        ----------
        triangles : ndarray of int64, shape (k,)
            Containing triangle of each point, all different.
        cols, rows : ndarray of int64, shape (k,)
            The points, none equal to a vertex; earlier points take precedence.

        Returns
        -------
        inserted : ndarray of bool, shape (k,)
            Points that were inserted (the others were deferred).
        changed : ndarray of int64
            Slots whose triangle is new or replaced, after the Delaunay property is restored.
        """
        triangles = np.asarray(triangles, dtype=np.int64)
        cols = np.asarray(cols, dtype=np.int64)
        rows = np.asarray(rows, dtype=np.int64)
        # The compiled loop knows int64 in-circle tests only.
        if use_compiled() and self._small and not self.pins_edges:
            from .compiled_triangulation import insert_points

            self._reserve(self._n_vertices + len(triangles), self._n_triangles + 3 * len(triangles))
            inserted, changed, self._n_vertices, self._n_triangles = insert_points(
                self._cols,
                self._rows,
                self._vertices,
                self._neighbours,
                self._n_vertices,
                self._n_triangles,
                triangles,
                cols,
                rows,
                self._position,  # -1 at every slot between calls: the loop's scratch for claims
            )
            return inserted, distinct_slots(changed, self._n_triangles)
        edge = self.locate_on_edge(triangles, cols, rows)
        across = np.where(edge >= 0, _entries(self._neighbours, triangles, np.maximum(edge, 0)), -1)
        # Each point claims its triangle, and the one across its edge; the first claim wins.
        claims = np.concatenate([triangles, across[across >= 0]])
        claimants = np.concatenate([np.arange(len(triangles)), np.flatnonzero(across >= 0)])
        inserted = np.ones(len(triangles), dtype=bool)
        inserted[claimants[~first_claims(claims, claimants)]] = False

        triangles, cols, rows = triangles[inserted], cols[inserted], rows[inserted]
        edge, across = edge[inserted], across[inserted]
        k = len(triangles)
        first_vertex = self._n_vertices
        self._reserve(first_vertex + k, self._n_triangles + 3 * k)
        self._cols[first_vertex : first_vertex + k] = cols
        self._rows[first_vertex : first_vertex + k] = rows
        self._n_vertices += k
        point = np.arange(first_vertex, first_vertex + k)
        inside = edge < 0
        self._save(np.concatenate([triangles[inside], triangles[~inside], across[~inside & (across >= 0)]]))
        parts = [
            self._split_inside(triangles[inside], point[inside]),
            self._split_edge(triangles[~inside], edge[~inside], across[~inside], point[~inside]),
        ]
        changed, old, owner, slot_t, slot_s, edge_t, edge_s = (np.concatenate(p) for p in zip(*parts))
        self._rewire(old, owner, (slot_t, slot_s), (edge_t, edge_s))
        # Edges at a new point are Delaunay; only the outer edges of the splits need checking.
        flipped = self.legalize(np.column_stack([slot_t, slot_s]))
        return inserted, distinct_slots(np.concatenate([changed, flipped]), self._n_triangles)

    def _append(self, count):
        start = self._n_triangles
        self._n_triangles += count
        return np.arange(start, start + count)

    def _split_inside(self, triangles, point):
        """1 -> 3 splits: triangle ``(a, b, c)`` becomes ``(a, b, p)``, ``(b, c, p)``, ``(c, a, p)``."""
        k = len(triangles)
        a, b, c = self._vertices.take(triangles, axis=0).T
        t0, t1, t2 = triangles, self._append(k), self._append(k)
        for t, (u, v) in ((t0, (a, b)), (t1, (b, c)), (t2, (c, a))):
            _put_rows(self._vertices, t, u, v, point)
        # Edge 1 (v -> p) faces the next sub-triangle, edge 2 (p -> u) the previous one.
        for t, after, before in ((t0, t1, t2), (t1, t2, t0), (t2, t0, t1)):
            _put_entries(self._neighbours, t, 1, after)
            _put_entries(self._neighbours, t, 2, before)
        new = np.concatenate([t0, t1, t2])
        owner = np.column_stack([t0, t1, t2])
        return new, triangles, owner, new, np.zeros(3 * k, np.int64), np.tile(triangles, 3), np.repeat(np.arange(3), k)

    def _split_edge(self, triangles, edge, across, point):
        """Splits of the triangles on both sides of the edge each point lies on.

        With ``p`` on edge ``a -> b`` of ``(a, b, c)``, that triangle becomes ``(a, p, c)`` and
        ``(p, b, c)``; the triangle ``(b, a, d)`` across becomes ``(b, p, d)`` and ``(p, a, d)``.
        """
        k = len(triangles)
        # Old slots of t's edges b -> c and c -> a.
        slot_bc, slot_ca = _NEXT_SLOT.take(edge), _PREV_SLOT.take(edge)
        a, b, c = (_entries(self._vertices, triangles, slot) for slot in (edge, slot_bc, slot_ca))
        t_ap, t_pb = triangles, self._append(k)
        _put_rows(self._vertices, t_ap, a, point, c)
        _put_rows(self._vertices, t_pb, point, b, c)
        _put_entries(self._neighbours, t_ap, 1, t_pb)
        _put_entries(self._neighbours, t_pb, 2, t_ap)
        owner_t = np.full((k, 3), -1, dtype=np.int64)
        owner_t[np.arange(k), slot_bc] = t_pb
        owner_t[np.arange(k), slot_ca] = t_ap

        paired = across >= 0
        u = across[paired]
        q = paired.sum()
        u_bp, u_pa = u, self._append(q)
        slot_ab_in_u = self._slot_towards_old(u, triangles[paired])
        slot_ad, slot_db = _NEXT_SLOT.take(slot_ab_in_u), _PREV_SLOT.take(slot_ab_in_u)
        d = _entries(self._vertices, u, slot_db)
        _put_rows(self._vertices, u_bp, b[paired], point[paired], d)
        _put_rows(self._vertices, u_pa, point[paired], a[paired], d)
        _put_entries(self._neighbours, u_bp, 1, u_pa)
        _put_entries(self._neighbours, u_pa, 2, u_bp)
        # The split edge: a -> p faces p -> a, p -> b faces b -> p, or the hull.
        _put_entries(self._neighbours, t_ap, 0, -1)
        _put_entries(self._neighbours, t_pb, 0, -1)
        _put_entries(self._neighbours, t_ap[paired], 0, u_pa)
        _put_entries(self._neighbours, t_pb[paired], 0, u_bp)
        _put_entries(self._neighbours, u_bp, 0, t_pb[paired])
        _put_entries(self._neighbours, u_pa, 0, t_ap[paired])
        owner_u = np.full((q, 3), -1, dtype=np.int64)
        owner_u[np.arange(q), slot_ad] = u_pa
        owner_u[np.arange(q), slot_db] = u_bp

        # Outward edges: c -> a of (a, p, c), b -> c of (p, b, c), d -> b of (b, p, d), a -> d of (p, a, d).
        new = np.concatenate([t_ap, t_pb, u_bp, u_pa])
        new_slot = np.repeat([2, 1, 2, 1], [k, k, q, q])
        return (
            new,
            np.concatenate([triangles, u]),
            np.concatenate([owner_t, owner_u]),
            new,
            new_slot,
            np.concatenate([triangles, triangles, u, u]),
            np.concatenate([slot_ca, slot_bc, slot_db, slot_ad]),
        )

    def _slot_towards_old(self, triangles, others):
        """Like :meth:`_slot_towards`, on the neighbours as they were at the last :meth:`_save`."""
        return _slot_of(self._saved_neighbours(triangles), others)

    def _in_circle(self, a, b, c, d):
        """:func:`in_circle` of vertices ``a, b, c, d`` (ids), without its overflow test when every
        coordinate difference of the triangulation is small enough for int64."""
        x, y = self._cols, self._rows
        if not self._small:
            return in_circle(x[a], y[a], x[b], y[b], x[c], y[c], x[d], y[d])
        xd, yd = x.take(d), y.take(d)
        return _in_circle_sign(
            x.take(a) - xd, y.take(a) - yd, x.take(b) - xd, y.take(b) - yd, x.take(c) - xd, y.take(c) - yd
        )

    def legalize(self, flagged):
        """Flip edges until none of ``flagged`` (rows of ``(triangle, slot)``) or the edges that the
        flips expose violates the Delaunay condition.  Returns the slots whose triangle changed."""
        changed = []
        flagged = np.asarray(flagged, dtype=np.int64).reshape(-1, 2)
        while len(flagged):
            t, i = flagged[:, 0], flagged[:, 1]
            u = _entries(self._neighbours, t, i)
            inner = u >= 0
            # An edge flagged twice is flipped once: the second claim on its triangles loses, and
            # by the next pass the slot holds a new edge, which is checked afresh.
            t, i, u = t[inner], i[inner], u[inner]
            j = self._slot_towards(u, t)
            a, b, c, d = self._quadrilaterals(t, i, u, j)
            illegal = (self._in_circle(a, b, c, d) > 0) & self._flippable(a, b)
            t, i, u, j = t[illegal], i[illegal], u[illegal], j[illegal]
            if len(t) == 0:
                break
            # Flip a set of edges no two of which share a triangle: each triangle goes to the
            # first illegal edge that touches it.
            order = np.arange(len(t))
            claimants = np.concatenate([order, order])
            chosen = np.ones(len(t), dtype=bool)
            chosen[claimants[~first_claims(np.concatenate([t, u]), claimants)]] = False
            waiting = np.column_stack([t[~chosen], i[~chosen]])
            exposed = self._flip(t[chosen], i[chosen], u[chosen], j[chosen])
            changed.append(t[chosen])
            changed.append(u[chosen])
            flagged = np.concatenate([waiting, exposed])
        return distinct_slots(np.concatenate(changed), self._n_triangles) if changed else np.empty(0, np.int64)

    def star_cycles(self, vertices, starts):
        """The triangles around each vertex in counter-clockwise order, walked from ``starts``.

        Parameters
        ----------
        vertices, starts : ndarray of int64, shape (k,)
            Vertex ids and a triangle of each one's star.

        Returns
        -------
        owner, triangle, corner : ndarray of int64
            For every star triangle, by owner and counter-clockwise from the start: the index
            into ``vertices``, the triangle, and the corner (0, 1, 2) the vertex holds in it.
        interior : ndarray of bool, shape (k,)
            Vertices not on the hull (their star is a closed cycle); for the others the walk
            stops at the hull and their entries are incomplete.
        """
        vertices = np.asarray(vertices, dtype=np.int64)
        current = np.asarray(starts, dtype=np.int64).copy()
        active = np.arange(len(vertices))
        interior = np.ones(len(vertices), dtype=bool)
        owner, triangle, corner, step = [], [], [], []
        for k in range(len(self._vertices) + 1):
            if active.size == 0:
                break
            at = _slot_of(self._vertices[current], vertices[active])
            owner.append(active)
            triangle.append(current)
            corner.append(at)
            step.append(np.full(active.size, k))
            # Counter-clockwise around v, the next triangle lies across the edge into v.
            following = self._neighbours[current, (at + 2) % 3]
            interior[active[following < 0]] = False
            going = (following >= 0) & (following != starts[active])
            active, current = active[going], following[going]
        owner, triangle, corner, step = (np.concatenate(v) for v in (owner, triangle, corner, step))
        order = np.lexsort((step, owner))
        return owner[order], triangle[order], corner[order], interior

    def hole_triangulations(self, vertices, starts):
        """The triangles that would fill the hole each interior vertex leaves when removed.

        The hole is the vertex's link, a simple polygon star-shaped from the vertex.  It is
        triangulated by clipping ears: an ear is a strictly convex corner whose triangle holds
        no other polygon vertex (inside or on it), which the two-ears theorem guarantees; among
        the ears the first whose circumcircle holds no link vertex strictly inside is clipped,
        else the first ear.  When the triangulation is Delaunay the result is too, because the
        Delaunay triangles of the link vertices inside the hole always offer such an ear.  All
        predicates are exact integer orientation and in-circle tests.

        Parameters
        ----------
        vertices, starts : ndarray of int64, shape (k,)
            Interior vertices, and a triangle of each one's star.

        Returns
        -------
        owner : ndarray of int64
            Index into ``vertices`` of each new triangle, ``degree - 2`` per vertex, by owner.
        corners : ndarray of int64, shape (len(owner), 3)
            The new triangles, counter-clockwise.
        """
        if use_compiled() and self._small:
            from .compiled_triangulation import hole_triangulations

            vertices, starts = np.asarray(vertices, np.int64), np.asarray(starts, np.int64)
            new_owner, new_corners, interior = hole_triangulations(
                self.cols, self.rows, self.vertices, vertices, starts
            )
            if not interior:
                raise InputError(HULL_VERTEX)
            return new_owner, new_corners
        owner, triangle, corner, interior = self.star_cycles(vertices, starts)
        if not interior.all():
            raise InputError(HULL_VERTEX)
        # The link vertex after v in each star triangle, in counter-clockwise order.
        link = self._vertices[triangle, (corner + 1) % 3]
        degree = np.bincount(owner, minlength=len(vertices))
        first = np.cumsum(degree) - degree
        new_owner, new_corners = [], []
        for k in np.unique(degree):
            group = np.flatnonzero(degree == k)
            polygon = link[first[group][:, None] + np.arange(k)]
            new_owner.append(np.repeat(group, k - 2))
            new_corners.append(_clip_ears(self._cols, self._rows, polygon, self._small).reshape(-1, 3))
        new_owner = np.concatenate(new_owner)
        order = np.argsort(new_owner, kind="stable")
        return new_owner[order], np.concatenate(new_corners)[order]

    def remove(self, vertices, starts, holes=None):
        """Remove interior vertices, no two of them neighbours, re-triangulating each hole as
        :meth:`hole_triangulations` does.

        The vertices keep their ids (no triangle refers to them any more).  Each hole of ``d``
        triangles is filled with ``d - 2``, so slots are freed: triangles from the end of the
        storage move into them, and the moves are returned so that callers can move what they
        cache per slot.

        Parameters
        ----------
        vertices, starts : ndarray of int64, shape (k,)
            The vertices, and a triangle of each one's star.
        holes : tuple of ndarray, optional
            Their :meth:`hole_triangulations`, when the caller has them already.

        Returns
        -------
        changed : ndarray of int64
            Slots of the new triangles, in the order of :meth:`hole_triangulations`.
        moved_from, moved_to : ndarray of int64
            Triangles (new ones included) that moved from one slot to another.

        Raises
        ------
        InputError
            For a vertex on the hull, or two neighbours.
        """
        vertices = np.asarray(vertices, dtype=np.int64)
        starts = np.asarray(starts, dtype=np.int64)
        if use_compiled():
            return self._compiled_remove(vertices, starts, holes)
        owner, triangle, corner, interior = self.star_cycles(vertices, starts)
        if not interior.all():
            raise InputError(HULL_VERTEX)
        if np.unique(triangle).size < triangle.size:
            raise InputError(OVERLAPPING_STARS)
        new_owner, corners = self.hole_triangulations(vertices, starts) if holes is None else holes
        degree = np.bincount(owner, minlength=len(vertices))
        first = np.cumsum(degree) - degree
        # The d - 2 new triangles of a hole take its first d - 2 slots; the last two are freed.
        rank = np.arange(len(new_owner)) - (np.cumsum(degree - 2) - (degree - 2))[new_owner]
        taken = np.zeros(len(triangle), dtype=bool)
        taken[first[new_owner] + rank] = True
        slots, freed = triangle[first[new_owner] + rank], triangle[~taken]

        # Directed edges of the new triangles: the link edge a -> b of each old star triangle is
        # one of them (in its own hole), the others are diagonals met twice, once each way.
        n_new = len(corners)
        edge_q = np.repeat(np.arange(n_new), 3)
        edge_e = np.tile(np.arange(3), n_new)
        edge_x, edge_y = corners[edge_q, edge_e], corners[edge_q, (edge_e + 1) % 3]
        edge_hole = new_owner[edge_q]
        link_slot = (corner + 1) % 3
        link_a, link_b = self._vertices_before(triangle, link_slot)
        # Sort link edges (kind 0) and new edges (kind 1) together: a link edge comes right
        # before the new edge that inherits it.
        hole = np.concatenate([owner, edge_hole])
        x, y = np.concatenate([link_a, edge_x]), np.concatenate([link_b, edge_y])
        kind = np.concatenate([np.zeros(len(owner), np.int64), np.ones(len(edge_q), np.int64)])
        order = np.lexsort((kind, y, x, hole))
        same = (hole[order][1:] == hole[order][:-1]) & (x[order][1:] == x[order][:-1]) & (y[order][1:] == y[order][:-1])
        pairs = np.flatnonzero(same & (kind[order][:-1] == 0))
        inherited_link, inheriting = order[pairs], order[pairs + 1] - len(owner)
        old_owner = np.full((len(triangle), 3), -1, dtype=np.int64)
        old_owner[inherited_link, link_slot[inherited_link]] = slots[edge_q[inheriting]]
        # Diagonals: the two directions of an edge within a hole face each other.
        diagonal = np.ones(len(edge_q), dtype=bool)
        diagonal[inheriting] = False
        diagonal = np.flatnonzero(diagonal)
        low = np.minimum(edge_x[diagonal], edge_y[diagonal])
        high = np.maximum(edge_x[diagonal], edge_y[diagonal])
        order = diagonal[np.lexsort((high, low, edge_hole[diagonal]))]
        one, other = order[0::2], order[1::2]

        self._save(triangle)
        self._vertices[slots] = corners
        self._neighbours[slots[edge_q[one]], edge_e[one]] = slots[edge_q[other]]
        self._neighbours[slots[edge_q[other]], edge_e[other]] = slots[edge_q[one]]
        self._rewire(
            triangle,
            old_owner,
            (slots[edge_q[inheriting]], edge_e[inheriting]),
            (triangle[inherited_link], link_slot[inherited_link]),
        )
        return self._compact(freed, slots)

    def _compiled_remove(self, vertices, starts, holes):
        """:meth:`remove` by the compiled loop: the same slots, moves and neighbours."""
        from .compiled_triangulation import remove_vertices

        new_owner, corners = self.hole_triangulations(vertices, starts) if holes is None else holes
        changed, moved_from, moved_to, status = remove_vertices(
            self._vertices,
            self._neighbours,
            self._n_triangles,
            vertices,
            starts,
            np.asarray(new_owner, np.int64),
            np.ascontiguousarray(corners, np.int64),
        )
        if status == 1:
            raise InputError(HULL_VERTEX)
        if status == 2:
            raise InputError(OVERLAPPING_STARS)
        self._n_triangles -= 2 * len(vertices)
        return changed, moved_from, moved_to

    def _vertices_before(self, triangles, slots):
        """The endpoints of edges ``slots`` of ``triangles``."""
        return self._vertices[triangles, slots], self._vertices[triangles, (slots + 1) % 3]

    def _compact(self, freed, new):
        """Fill the ``freed`` slots with the triangles at the end of the storage, and shrink it.
        Returns the final slots of the ``new`` triangles and the moves ``(from, to)``."""
        n = self._n_triangles
        n_left = n - len(freed)
        is_freed = np.zeros(n, dtype=bool)
        is_freed[freed] = True
        holes = np.sort(freed[freed < n_left])
        movers = n_left + np.flatnonzero(~is_freed[n_left:])
        remap = np.arange(n)
        remap[movers] = holes
        self._vertices[holes] = self._vertices[movers]
        self._neighbours[holes] = self._neighbours[movers]
        # Whoever points at a moved triangle: the moved ones themselves and their neighbours.
        around = self._neighbours[holes].ravel()
        affected = np.unique(np.concatenate([holes, remap[around[around >= 0]]]))
        rows = self._neighbours[affected]
        rows[rows >= 0] = remap[rows[rows >= 0]]
        self._neighbours[affected] = rows
        self._n_triangles = n_left
        return remap[new], movers, holes

    def flip(self, triangles, slots):
        """Flip the edges ``slots`` of ``triangles`` whatever the Delaunay condition says (for a
        data-dependent triangulation); no two flips may share a triangle, and each edge must be
        the diagonal of a strictly convex quadrilateral.  Returns the triangles across, which,
        with ``triangles``, are the slots that changed."""
        triangles = np.asarray(triangles, dtype=np.int64)
        slots = np.asarray(slots, dtype=np.int64)
        across = _entries(self._neighbours, triangles, slots)
        self._flip(triangles, slots, across, self._slot_towards(across, triangles))
        return across

    def convex_flips(self, triangles, slots):
        """Whether each edge ``slots`` of ``triangles`` is inner and the diagonal of a strictly
        convex quadrilateral, so that :meth:`flip` may flip it."""
        across = _entries(self._neighbours, triangles, slots)
        inner = across >= 0
        t, i, u = triangles[inner], slots[inner], across[inner]
        a, b, c, d = self._quadrilaterals(t, i, u, self._slot_towards(u, t))
        x, y = self._cols, self._rows
        convex = np.zeros(len(triangles), dtype=bool)
        # The flipped triangles (a, d, c) and (d, b, c) must both be counter-clockwise.
        convex[inner] = (
            (orientation(x[a], y[a], x[d], y[d], x[c], y[c]) > 0)
            & (orientation(x[d], y[d], x[b], y[b], x[c], y[c]) > 0)
            & self._flippable(a, b)
        )
        return convex

    def _flip(self, t, i, u, j):
        """Replace ``(a, b, c)`` in ``t`` and ``(b, a, d)`` in ``u`` by ``(a, d, c)`` and ``(d, b, c)``.

        Returns the four outer edges of each flipped quadrilateral as ``(triangle, slot)`` rows.
        """
        a, b, c, d = self._quadrilaterals(t, i, u, j)
        old = np.concatenate([t, u])
        self._save(old)
        _put_rows(self._vertices, t, a, d, c)
        _put_rows(self._vertices, u, d, b, c)
        _put_entries(self._neighbours, t, 1, u)
        _put_entries(self._neighbours, u, 2, t)
        k = len(t)
        rows = np.arange(k)
        next_i, prev_i, next_j, prev_j = _NEXT_SLOT.take(i), _PREV_SLOT.take(i), _NEXT_SLOT.take(j), _PREV_SLOT.take(j)
        # Rows of t first, then of u, as in ``old``.
        owner = np.full((2 * k, 3), -1, dtype=np.int64)
        _put_entries(owner, rows, next_i, u)  # b -> c
        _put_entries(owner, rows, prev_i, t)  # c -> a
        _put_entries(owner, rows + k, next_j, t)  # a -> d
        _put_entries(owner, rows + k, prev_j, u)  # d -> b
        new_slots = (np.concatenate([t, t, u, u]), np.repeat([0, 2, 0, 1], k))
        new_edges = (np.concatenate([u, t, u, t]), np.concatenate([next_j, prev_i, prev_j, next_i]))
        self._rewire(old, owner, new_slots, new_edges)
        return np.column_stack(new_slots)

    def _quadrilaterals(self, t, i, u, j):
        """Vertices ``a, b, c, d`` of the quadrilaterals of edges ``i`` of ``t``, which is
        ``(a, b, c)`` from slot ``i``, and ``j`` of ``u`` across, whose third vertex is ``d``."""
        vertices = self._vertices
        return (
            _entries(vertices, t, i),
            _entries(vertices, t, _NEXT_SLOT.take(i)),
            _entries(vertices, t, _PREV_SLOT.take(i)),
            _entries(vertices, u, _PREV_SLOT.take(j)),
        )
