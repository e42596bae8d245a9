"""Stitching a partition into one continuous terrain (Agarwal & Suri, Section 1).

The paper lifts each trapezoid of a plane-fit partition to its plane and stitches the lifted
pieces together, "introducing at most a constant factor more triangles".  Here each piece keeps at
most four corners (six where its sides are nearly level), and the gaps between pieces get no
vertex of their own:

1. *Ownership.*  A point on the common edge of two pieces is within ε of both planes (each plane
   fits every point of its closed piece), so it may be given to either.  Each point goes to the
   piece that contains the points just beyond it in the direction ``(1, η)`` of the pieces'
   working frame (η > 0 infinitesimal), when there is one: such a piece holds it on neither its
   top edge nor its right side.  Points on the outer boundary of the pieces keep their piece.
2. *Shapes.*  Each piece is shrunk to the tight trapezoid of the points it owns: its four edges
   translated inwards until each meets one of them (step (i) of Lemma 3.2's canonicalization),
   so an edge that owns no point is pulled off the neighbouring piece; or to a smaller polygon
   of at most as many corners that still holds them (their hull, or the trapezoid cut by their
   box: :func:`_shape_of`).  Shapes lie in their tight trapezoids, hence in their pieces, so two
   shapes can only meet on the common edge of their pieces; where they do, the points of one that lie in the other are
   handed over (they lie in both pieces), or, should that not separate them, the two shapes
   shrink to their points' convex hulls, which hand-overs always separate (where two hulls meet
   on a line, an end of one's stretch lies in the other's).  The shapes end pairwise disjoint,
   each holding exactly the points it owns.
3. *Gaps.*  The shapes' corners, lifted onto their own piece's plane, are triangulated with every
   shape edge as a constraint and no new vertex.  A triangle inside a shape is that shape's plane;
   the triangles between shapes hold no point (every point is in its own shape, and their edges
   pass through no vertex), so every point lies in or on a triangle of its own piece's plane and
   the terrain is within ε wherever its pieces are.

For the exact method's partitions (:func:`.compliant.compliant_partition`) step 1 alone separates
the shapes: pieces there meet only on split lines, whose points the tree routes to the east or
lower side, so the west or lower piece's tight trapezoid, which holds its shape, is off the line.  Measured on
random sets, grids and the greedy cover's partitions, hand-overs are rare and hull shrinks did
not occur (tests/core/partition/test_stitch.py builds both on purpose).
"""

from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations

import numpy as np

from ..errors import InputError, InternalError
from .canonical import extreme_point
from .geometry import (
    Line,
    Trapezoid,
    clip_convex,
    common_shear,
    convex_hull,
    in_simple_polygon,
    on_segment,
    orientation,
    polygon_area,
    segments_meet,
    vertical,
)

_EPS = np.finfo(np.float64).eps
# Absolute allowance for products that underflow.
_TINY = 16.0 * np.finfo(np.float64).tiny


@dataclass(frozen=True)
class Terrain:
    """A stitched terrain.

    Attributes
    ----------
    vertex_ids : ndarray of int64, shape (v,)
        The input point at each vertex, -1 for a corner of a piece's trapezoid that is no input
        point.
    vertices : ndarray of float64, shape (v, 3)
        Vertex positions (in the points' coordinates) and the vertex's piece's plane there.
    vertex_piece : ndarray of int64, shape (v,)
        The piece whose plane lifts each vertex.
    triangles : ndarray of int64, shape (t, 3)
        Counter-clockwise vertex indices.
    owner : ndarray of int64, shape (n,)
        The piece each point was finally given; the terrain is that piece's plane there.
    """

    vertex_ids: np.ndarray
    vertices: np.ndarray
    vertex_piece: np.ndarray
    triangles: np.ndarray
    owner: np.ndarray


def stitch(points, pieces, planes, owner):
    """One terrain from pieces with planes: at most four vertices per piece that holds a point in
    the usual case (six for a piece whose sides are nearly level, more only where two pieces'
    shapes had to shrink to hulls).

    Parameters
    ----------
    points : ndarray, shape (n, 2)
        Distinct points (floats).
    pieces : sequence of Trapezoid
        Closed pieces with pairwise disjoint interiors, all in one frame (bounded or with sides at
        infinity; degenerate ones allowed).
    planes : sequence of (a, b, c)
        The plane ``z = a x + b y + c`` of each piece, within the tolerance at every point of the
        closed piece.
    owner : array_like of int, shape (n,)
        A piece containing each point.

    Returns
    -------
    Terrain

    Raises
    ------
    InputError
        If a point's ``owner`` does not contain it.
    InternalError
        If the pieces overlap, so that their shapes cannot be separated: a bug in the partition
        that produced them.
    """
    work, frame, shapes, owner = disjoint_shapes(points, pieces, owner)
    return terrain_of_shapes(work, frame, shapes, planes, owner)


def disjoint_shapes(points, pieces, owner):
    """Steps 1 and 2 of :func:`stitch` alone: the pieces' pairwise disjoint shapes.

    Parameters and errors as :func:`stitch`.

    Returns
    -------
    work : ndarray of object, shape (n, 2)
        The points in the pieces' working frame.
    frame : Shear
        That frame.
    shapes : dict of int to list
        For each piece that owns a point, its shape's corners in the working frame
        (counter-clockwise; one or two for a point or a segment); it lies in the piece.
    owner : ndarray of int64, shape (n,)
        The piece each point was finally given; its shape holds it.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    frame = common_shear(pieces)
    work = frame.apply(points)
    plain = [piece.unsheared() for piece in pieces]
    holds = np.array([piece.contains(work[:, 0], work[:, 1]) for piece in plain], dtype=bool).reshape(-1, len(points))
    owner = _checked_owner(points, plain, holds, owner)
    owner = _owners_beyond(work, plain, holds, owner)
    shapes = _separated_shapes(work, plain, holds, owner)
    return work, frame, {k: shape.corners for k, shape in shapes.items()}, owner


def _checked_owner(points, pieces, holds, owner):
    owner = np.asarray(owner, dtype=np.int64).ravel().copy()
    bad = np.flatnonzero((owner < 0) | (owner >= len(pieces)))
    bad = bad if len(bad) else np.flatnonzero(~holds[owner, np.arange(len(points))])
    if len(bad):
        raise InputError(
            f"{len(bad)} points are not in the piece given as their owner (the first is point {bad[0]}); "
            "give each point a piece that contains it"
        )
    return owner


def _owners_beyond(work, pieces, holds, owner):
    """Step 1: each point to the piece holding the points just beyond it in the direction
    ``(1, η)``, where one does: below its top and strictly left of its right side."""
    owner = owner.copy()
    for k, piece in enumerate(pieces):
        beyond = holds[k] & np.array([y < piece.top for y in work[:, 1]], dtype=bool)
        if piece.right is not None:
            beyond &= piece.right.side(work[:, 0], work[:, 1]) > 0
        owner[beyond] = k
    return owner


@dataclass
class _Shape:
    """A piece's shape: the points it owns and the convex polygon (working frame) that holds them."""

    members: list
    corners: list
    tight: bool  # the tight trapezoid may be used; False once shrunk to the hull for good


def _shape_of(work, piece, members, tight):
    """The convex polygon with the fewest corners (then the least area) that holds ``members``
    and lies in their tight trapezoid in ``piece`` (:func:`tight_trapezoid`), among their hull
    and the intersections of three, four or all six of the closed half-planes bounding that
    trapezoid and the points' tight vertical box; the hull alone when ``tight`` is False.

    Each intersection holds the points; those reaching farther than twice the box's size from its
    centre are left out.  That is what leaves six corners at most, four in the usual case: a
    piece whose sides are nearly level (a canonical line through two points of almost the same
    height) has a tight trapezoid that is a long thin strip, which the box cuts to a hexagon."""
    inside = work[members]
    hull = [tuple(inside[i]) for i in convex_hull([tuple(p) for p in inside])]
    if not tight or len(hull) <= 2:
        return hull
    low = (min(inside[:, 0]), min(inside[:, 1]))
    high = (max(inside[:, 0]), max(inside[:, 1]))
    box = Trapezoid(low[1], high[1], vertical(low[0]), vertical(high[0]))
    tight_piece = tight_trapezoid(piece, inside)
    half_planes = tight_piece.lines() + box.lines()[2:]
    reach = 2 * max(high[0] - low[0], high[1] - low[1])
    centre = ((low[0] + high[0]) / 2, (low[1] + high[1]) / 2)
    frame = [(centre[0] + dx * reach, centre[1] + dy * reach) for dx, dy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    best = (len(hull), polygon_area(hull), hull)
    for count in (3, 4, 6):
        for chosen in combinations(half_planes, count):
            corners = frame
            for line in chosen:
                corners = _clip(corners, line)
            if len(corners) < 3 or len(corners) > best[0] or any(_on_frame(p, centre, reach) for p in corners):
                continue
            xs, ys = np.empty(len(corners), dtype=object), np.empty(len(corners), dtype=object)
            xs[:], ys[:] = [p[0] for p in corners], [p[1] for p in corners]
            if not tight_piece.contains(xs, ys).all():
                continue
            candidate = (len(corners), polygon_area(corners), corners)
            if candidate[:2] < best[:2]:
                best = candidate
    return best[2]


def tight_trapezoid(piece, inside):
    """The smallest trapezoid with ``piece``'s edge directions that holds ``inside``: each edge
    translated inwards until it meets a point (Lemma 3.2, step (i)); a side at infinity becomes
    the parallel to the other side (vertical when both are) through the farthest point.

    Parameters
    ----------
    piece : Trapezoid
        In its own (unsheared) frame.
    inside : ndarray of object, shape (k, 2)
        Points of the piece in that frame, k >= 1.

    Returns
    -------
    Trapezoid
        Inside ``piece``; every edge holds a point of ``inside``.
    """
    left, right = piece.left, piece.right
    if left is None and right is None:
        left, right = vertical(min(inside[:, 0])), vertical(max(inside[:, 0]))
    left = left if left is not None else right
    right = right if right is not None else left
    left = Line(left.tail, left.head, origin=tuple(inside[extreme_point(left, inside, smallest=True)]))
    right = Line(right.tail, right.head, origin=tuple(inside[extreme_point(right, inside, smallest=False)]))
    return Trapezoid(min(inside[:, 1]), max(inside[:, 1]), left, right)


def _on_frame(p, centre, reach):
    return abs(p[0] - centre[0]) == reach or abs(p[1] - centre[1]) == reach


def _clip(corners, line):
    """The convex polygon (counter-clockwise) cut to the closed non-positive side of ``line``;
    exact, repeated and collinear corners removed."""
    ring = clip_convex(corners, line)
    changed = True
    while changed and len(ring) > 2:
        changed = False
        for i in range(len(ring)):
            if orientation(ring[i - 1], ring[i], ring[(i + 1) % len(ring)]) == 0:
                del ring[i]
                changed = True
                break
    return ring


def _separated_shapes(work, pieces, holds, owner):
    """Step 2: pairwise disjoint shapes, each holding the points its piece owns (``owner`` is
    updated by the hand-overs)."""
    shapes = {}
    for k, piece in enumerate(pieces):
        members = [int(i) for i in np.flatnonzero(owner == k)]
        if members:
            shapes[k] = _Shape(members, _shape_of(work, piece, members, True), True)
    while True:
        pair = _meeting_pair(shapes)
        if pair is None:
            return shapes
        if not _hand_over(work, pieces, holds, owner, shapes, *pair):
            raise InternalError(
                "internal error: two pieces of the partition overlap in a way no reassignment of their "
                "shared points separates"
            )


def _meeting_pair(shapes):
    keys = sorted(shapes)
    for i, a in enumerate(keys):
        for b in keys[i + 1 :]:
            if _polygons_meet(shapes[a].corners, shapes[b].corners):
                return a, b
    return None


def _hand_over(work, pieces, holds, owner, shapes, a, b):
    """Separate two meeting shapes by one step that shrinks them: hand the points of one that lie
    in the other over to it (preferring a hand-over that separates them), else shrink the shapes
    to their points' hulls.  False when neither is possible.

    The receiver keeps its shape (it holds the new points); the donor's new shape lies in its old
    one (else it is the hull of its remaining points, which does) and loses one of the points
    handed over, so the points inside shapes strictly decrease and :func:`_separated_shapes`
    ends."""
    options = []
    for donor, receiver in ((a, b), (b, a)):
        moved = [
            p for p in shapes[donor].members if holds[receiver, p] and _in_polygon(shapes[receiver].corners, work[p])
        ]
        if not moved:
            continue
        remaining = [p for p in shapes[donor].members if p not in moved]
        corners = _shape_of(work, pieces[donor], remaining, shapes[donor].tight) if remaining else []
        if not all(_in_polygon(shapes[donor].corners, corner) for corner in corners):
            corners = _shape_of(work, pieces[donor], remaining, False)
        if corners and all(_in_polygon(corners, work[p]) for p in moved):
            continue
        separates = not corners or not _polygons_meet(corners, shapes[receiver].corners)
        options.append((not separates, len(moved), donor, receiver, moved, remaining, corners))
    if options:
        _, _, donor, receiver, moved, remaining, corners = min(options, key=lambda o: o[:2])
        owner[moved] = receiver
        shapes[receiver].members = shapes[receiver].members + moved
        if remaining:
            shapes[donor].members, shapes[donor].corners = remaining, corners
        else:
            del shapes[donor]
        return True
    shrunk = False
    for k in (a, b):
        if shapes[k].tight:
            shapes[k].tight = False
            shapes[k].corners = _shape_of(work, pieces[k], shapes[k].members, False)
            shrunk = True
    return shrunk


def _in_polygon(corners, p):
    """Is ``p`` in the closed convex polygon (counter-clockwise corners, 1 to many)?  Exact."""
    p = tuple(p)
    if len(corners) == 1:
        return corners[0] == p
    if len(corners) == 2:
        return on_segment(corners[0], corners[1], p)
    return all(orientation(u, v, p) >= 0 for u, v in zip(corners, corners[1:] + corners[:1]))


def _edges(corners):
    if len(corners) > 2:
        return list(zip(corners, corners[1:] + corners[:1]))
    return [tuple(corners)] if len(corners) == 2 else []


def _polygons_meet(first, second):
    """Do two closed convex polygons share a point?  Exact."""
    if not _boxes_meet(first, second):
        return False
    if any(_in_polygon(second, v) for v in first) or any(_in_polygon(first, v) for v in second):
        return True
    return any(segments_meet(a, b, c, d) for a, b in _edges(first) for c, d in _edges(second))


def _boxes_meet(first, second):
    return all(
        min(p[k] for p in first) <= max(p[k] for p in second) and min(p[k] for p in second) <= max(p[k] for p in first)
        for k in (0, 1)
    )


def terrain_of_shapes(work, frame, shapes, planes, owner, on_edges=None, gap_edges=()):
    """Step 3 of :func:`stitch`: the shapes' corners triangulated exactly with the shapes' edges as
    constraints, rounded to floats (outwards, :func:`_rounded_outwards`) and lifted onto their
    planes.

    Parameters
    ----------
    work, frame, shapes, owner
        As :func:`disjoint_shapes` returns them.
    planes : sequence of (a, b, c)
        Each piece's plane.
    on_edges : dict of int to list, optional
        Further vertices of a shape: points on its boundary (working frame), lifted onto its plane;
        its edges are split at them.
    gap_edges : sequence of (p, q), optional
        Segments between shapes (working frame) that must be edges: each end is a corner of a
        shape or a point of ``on_edges``; they cross no shape and no other segment.

    Returns
    -------
    Terrain
    """
    on_edges = on_edges or {}
    point_at = {tuple(p): i for i, p in enumerate(work)}
    vertex_ids, exact, vertex_piece, constraints, rings = [], [], [], [], []
    vertex_at = {}
    for k in sorted(shapes):
        corners = shapes[k]
        ring = _ring_with(corners, on_edges.get(k, ()))
        first = len(exact)
        for corner in ring:
            vertex_at[corner] = len(exact)
            vertex_ids.append(point_at.get(corner, -1))
            exact.append(tuple(Fraction(v) for v in frame.point_back(corner)))
            vertex_piece.append(k)
        count = len(ring)
        closed = len(corners) > 2
        constraints += [(first + i, first + (i + 1) % count) for i in range(count if closed else count - 1)]
        rings.append(list(range(first, len(exact))) if closed else list(range(first, first + len(corners))))
    constraints += [(vertex_at[tuple(p)], vertex_at[tuple(q)]) for p, q in gap_edges]
    exact_xy = np.empty((len(exact), 2), dtype=object)
    exact_xy[:] = exact
    triangles = constrained_triangulation(exact_xy, np.array(constraints, dtype=np.int64).reshape(-1, 2))
    vertex_ids = np.array(vertex_ids, dtype=np.int64)
    xy = _rounded_outwards(exact_xy, rings, vertex_ids >= 0, triangles)
    coefficients = np.array([planes[k] for k in vertex_piece], dtype=np.float64).reshape(-1, 3)
    z = coefficients[:, 0] * xy[:, 0] + coefficients[:, 1] * xy[:, 1] + coefficients[:, 2]
    return Terrain(
        vertex_ids=vertex_ids,
        vertices=np.column_stack([xy, z]),
        vertex_piece=np.array(vertex_piece, dtype=np.int64),
        triangles=triangles,
        owner=owner,
    )


def _ring_with(corners, extra):
    """The shape's corners with the points of ``extra`` on its edges inserted in order along them
    (points equal to a corner left out); a segment's are inserted between its two ends."""
    corners = list(corners)
    extra = list(dict.fromkeys(tuple(p) for p in extra if tuple(p) not in corners))
    if not extra or len(corners) < 2:
        return corners
    edges = list(zip(corners, corners[1:] + corners[:1])) if len(corners) > 2 else [tuple(corners)]
    ring, placed = [], set()
    for a, b in edges:
        ring.append(a)
        along = [p for p in extra if p not in placed and on_segment(a, b, p)]
        placed.update(along)
        ring += sorted(
            along, key=lambda p: (Fraction(p[0]) - Fraction(a[0])) ** 2 + (Fraction(p[1]) - Fraction(a[1])) ** 2
        )
    if len(corners) == 2:
        ring.append(corners[1])
    if len(placed) != len(extra):
        raise InternalError("internal error: a point given on a shape's edge is on none of them")
    return ring


def _rounded_outwards(exact_xy, rings, fixed, triangles):
    """Float vertices for exact ones such that each shape (a ring of vertex ids) still holds its
    exact self, so that a point on a shape's edge stays on or in the shape's triangles: corners
    that are no input point are pushed away from the shape's centre by a little more than their
    rounding before they are rounded (corners at input points are floats already; one of them on
    an edge between pushed corners leaves the float ring slightly reflex there, still holding the
    exact shape).  Plain rounding for the corners of a triangle the push would turn (never for
    shapes apart by more than the push)."""
    rounded = exact_xy.astype(np.float64)
    pushed = rounded.copy()
    for ring in rings:
        movable = [v for v in ring if not fixed[v]]
        if len(ring) < 3 or not movable:
            continue
        corners = [exact_xy[v] for v in ring]
        centre = (sum(c[0] for c in corners) / len(ring), sum(c[1] for c in corners) / len(ring))
        near = min(_distance_to_line(centre, a, b) for a, b in zip(corners, corners[1:] + corners[:1]))
        push = 8 * _EPS * float(np.abs(rounded[ring]).max()) / near
        for _ in range(8):
            for v in movable:
                pushed[v] = [float(c + (1 + Fraction(push)) * (p - c)) for p, c in zip(exact_xy[v], centre)]
            ring_floats = [tuple(map(float, pushed[v])) for v in ring]
            if all(in_simple_polygon(ring_floats, corner) for corner in corners):
                break
            push *= 2
        else:
            pushed[ring] = rounded[ring]
    # Where a pushed corner turns a triangle, its corners are rounded plainly instead (a few at most).
    for _ in range(len(pushed)):
        turned = triangles[_Vertices(pushed).orientations(*triangles.T) <= 0] if len(triangles) else triangles
        if not len(turned):
            return pushed
        pushed[np.unique(turned)] = rounded[np.unique(turned)]
    return rounded


def _distance_to_line(p, a, b):
    """Distance (float) from ``p`` to the line through ``a`` and ``b`` (exact inputs)."""
    cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    return abs(float(cross)) / float(np.hypot(float(b[0] - a[0]), float(b[1] - a[1])))


def constrained_triangulation(xy, constraints):
    """A triangulation of the convex hull of ``xy`` that contains the ``constraints`` as edges.

    The greedy triangulation with the constraints inserted first: candidate edges in order of
    increasing length, each kept unless it passes through a vertex or crosses a kept edge.  Exact:
    orientations are computed in floats about the first vertex, trusted beyond their rounding
    error bound and recomputed in rational arithmetic where they are too close to call, so three
    collinear vertices (a corner on the line of another piece's edge) never make a flat triangle.

    Parameters
    ----------
    xy : ndarray, shape (v, 2)
        Distinct vertices: floats, or objects (Fractions).
    constraints : ndarray of int64, shape (c, 2)
        Edges that must appear: pairwise non-crossing, through no other vertex.

    Returns
    -------
    ndarray of int64, shape (t, 3)
        Counter-clockwise triangles; none when the vertices are collinear.

    Raises
    ------
    InternalError
        If two constraints cross or one passes through a vertex.
    """
    points = _Vertices(xy)
    n = len(xy)
    first, second = np.triu_indices(n, 1)
    through_vertex = _through_vertex(points, first, second)
    pair_index = np.full((n, n), -1, dtype=np.int64)
    pair_index[first, second] = np.arange(len(first))
    kept = np.zeros((n, n), dtype=bool)
    for a, b in constraints:
        a, b = min(a, b), max(a, b)
        if a == b or kept[a, b] or through_vertex[pair_index[a, b]]:
            raise InternalError("internal error: a shape edge of the stitched terrain passes through a vertex")
        kept[a, b] = True
    accepted = [tuple(e) for e in np.argwhere(kept)]
    if accepted and any(_crossing(points, np.array(accepted), accepted)):
        raise InternalError("internal error: two shape edges of the stitched terrain cross")
    length = np.hypot(*(points.approx[first] - points.approx[second]).T)
    for i in np.lexsort((second, first, length)):
        a, b = int(first[i]), int(second[i])
        if kept[a, b] or through_vertex[i]:
            continue
        if accepted and _crossing(points, np.array(accepted), [(a, b)])[0]:
            continue
        kept[a, b] = True
        accepted.append((a, b))
    return _faces(points, kept | kept.T)


class _Vertices:
    """Vertices for exact orientation tests: exact offsets from the first vertex (Fractions) and
    their float values."""

    def __init__(self, xy):
        xy = np.asarray(xy).reshape(-1, 2)
        origin = [Fraction(v) for v in xy[0]] if len(xy) else [Fraction(0), Fraction(0)]
        self.exact = [(Fraction(x) - origin[0], Fraction(y) - origin[1]) for x, y in xy]
        self.approx = np.array([[float(x), float(y)] for x, y in self.exact], dtype=np.float64).reshape(-1, 2)

    def orientations(self, a, b, c):
        """Exact signs of the turns ``a -> b -> c`` for index arrays.  The float determinant's error
        bound is relative to the coordinates' magnitudes, which covers their rounding to floats
        (as :meth:`.geometry.Line.side` does for derived points)."""
        pa, pb, pc = self.approx[a], self.approx[b], self.approx[c]
        det = (pb[:, 0] - pa[:, 0]) * (pc[:, 1] - pa[:, 1]) - (pb[:, 1] - pa[:, 1]) * (pc[:, 0] - pa[:, 0])
        magnitude = (np.abs(pb[:, 0]) + np.abs(pa[:, 0])) * (np.abs(pc[:, 1]) + np.abs(pa[:, 1])) + (
            np.abs(pb[:, 1]) + np.abs(pa[:, 1])
        ) * (np.abs(pc[:, 0]) + np.abs(pa[:, 0]))
        sign = np.sign(det).astype(np.int8)
        for k in np.flatnonzero(np.abs(det) <= 8 * _EPS * magnitude + _TINY):
            sign[k] = orientation(self.exact[a[k]], self.exact[b[k]], self.exact[c[k]])
        return sign


def _through_vertex(points, first, second):
    """For each candidate edge: does a vertex other than its ends lie on it?"""
    n = len(points.approx)
    a, b = np.repeat(first, n), np.repeat(second, n)
    c = np.tile(np.arange(n), len(first))
    ends = (c == a) | (c == b)
    xy = points.approx
    low, high = np.minimum(xy[a], xy[b]), np.maximum(xy[a], xy[b])
    near = ~ends & np.all(
        (xy[c] >= low - 1e-9 * (1 + np.abs(low))) & (xy[c] <= high + 1e-9 * (1 + np.abs(high))), axis=1
    )
    on = np.zeros(len(a), dtype=bool)
    candidates = np.flatnonzero(near)
    turn = points.orientations(a[candidates], b[candidates], c[candidates])
    for k in candidates[turn == 0]:
        on[k] = on_segment(points.exact[a[k]], points.exact[b[k]], points.exact[c[k]])
    return on.reshape(len(first), n).any(axis=1)


def _crossing(points, edges, candidates):
    """For each candidate: does it cross one of ``edges`` (with no common end)?  Edges through no
    vertex meet only so (a collinear overlap would pass through an end)."""
    c, d = edges[:, 0], edges[:, 1]
    result = []
    for a, b in candidates:
        disjoint = np.flatnonzero((c != a) & (c != b) & (d != a) & (d != b))
        ea, eb = np.full(len(disjoint), a), np.full(len(disjoint), b)
        cd, dd = c[disjoint], d[disjoint]
        o1, o2 = points.orientations(ea, eb, cd), points.orientations(ea, eb, dd)
        o3, o4 = points.orientations(cd, dd, ea), points.orientations(cd, dd, eb)
        result.append(bool(((o1 * o2 < 0) & (o3 * o4 < 0)).any()))
    return result


def _faces(points, adjacent):
    """The faces of a triangulation given by its adjacency: its 3-cycles with no vertex inside,
    counter-clockwise."""
    n = len(points.approx)
    cycles = [
        (a, b, c) for a, b in np.argwhere(np.triu(adjacent)) for c in np.flatnonzero(adjacent[a] & adjacent[b]) if c > b
    ]
    if not cycles:
        return np.zeros((0, 3), dtype=np.int64)
    cycles = np.array(cycles, dtype=np.int64)
    turn = points.orientations(cycles[:, 0], cycles[:, 1], cycles[:, 2])
    cycles, turn = cycles[turn != 0], turn[turn != 0]
    cycles[turn < 0] = cycles[turn < 0][:, [0, 2, 1]]
    m = len(cycles)
    vertex = np.tile(np.arange(n), m)
    inside = np.ones(m * n, dtype=bool)
    for i in range(3):
        u, v = np.repeat(cycles[:, i], n), np.repeat(cycles[:, (i + 1) % 3], n)
        inside &= points.orientations(u, v, vertex) > 0
    return cycles[~inside.reshape(m, n).any(axis=1)]
