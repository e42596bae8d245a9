"""Red/blue pieces written as float triangles: at most two per trapezoid (Agarwal & Suri, Theorem 6.4).

A piece of the partition is a closed trapezoid; its triangles only have to cover the blue points
routed to it (Section 5's routing, :func:`.separable.route`), contain no red point and stay apart
from the other pieces' triangles.  Each piece is therefore first shrunk to its *tight trapezoid*:
the same four edge directions, each edge moved inwards until it meets one of its blue points.  The
tight trapezoids are closed subsets of the pieces (disjoint interiors, no red point, at a positive
distance from every red point).  Each is then grown by a margin ``m``: its four edge lines moved
outwards by ``m``, which keeps it a quadrilateral (two triangles) of positive area even when the
tight trapezoid is a segment (collinear blue points, a zero-height piece); a tight trapezoid
shaped as a triangle grows as a triangle, a point into a small equilateral triangle (one each).  ``m`` is a
quarter of the piece's distance to the red points and to the other pieces, divided by how far a
corner moves per unit of ``m`` (acute corners move farther), and at most ``MARGIN`` of the points'
extent: grown pieces stay at least half their distance apart and away from every red point.

Pieces that touch (a blue point on the edge of a neighbour's tight trapezoid, common on grids) get
no margin: their corners are rounded as they are, which moves them by units in the last place,
far below the independent check's tolerance (:mod:`.checks`).  A tight trapezoid of zero area
that touches another piece is written point by point instead: a grown zero-height trapezoid
around each of its blue points that no other piece covers.

All float arithmetic runs in centred, scaled local coordinates (:class:`LocalFrame`); exact
corners (Fractions) are mapped there before rounding, and only the final corners are mapped back
to world coordinates.
"""

from dataclasses import dataclass, replace
from fractions import Fraction

import numpy as np

from ..errors import InputError
from .canonical import extreme_point
from .geometry import Line, Trapezoid, vertical
from .separable import point_trapezoid

# Largest margin, as a fraction of the points' extent.
MARGIN = 1.0 / 1024
# Red points tested against the pieces' edges per vectorized batch.
_RED_PER_BATCH = 4096


@dataclass(frozen=True)
class LocalFrame:
    """Centred, scaled coordinates ``(p - centre) / unit``: the points' bounding box centred on the
    origin with its longer side 1, so that float arithmetic there is as fine as the data allow.

    Attributes
    ----------
    centre : ndarray of float64, shape (2,)
    unit : float
        The longer side of the points' bounding box (1 for a single point).
    """

    centre: np.ndarray
    unit: float

    @classmethod
    def around(cls, *point_sets):
        every = np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in point_sets])
        low, high = every.min(axis=0), every.max(axis=0)
        extent = float((high - low).max())
        return cls(low / 2 + high / 2, extent if extent > 0 else 1.0)

    def local(self, points):
        """Float world points (n, 2) in local coordinates."""
        return (np.asarray(points, dtype=np.float64).reshape(-1, 2) - self.centre) / self.unit

    def exact_local(self, point):
        """A point given exactly (Fractions or floats) in local coordinates, rounded once."""
        return [float((Fraction(v) - Fraction(c)) / Fraction(self.unit)) for v, c in zip(point, self.centre)]

    def world(self, local):
        return np.asarray(local, dtype=np.float64) * self.unit + self.centre


@dataclass(frozen=True)
class Outlines:
    """Float triangles for the pieces of a red/blue partition.

    Attributes
    ----------
    triangles : ndarray of float64, shape (m, 3, 2)
        Counter-clockwise, in world coordinates.
    triangle_piece : ndarray of int64, shape (m,)
        The piece (index into the pieces given) each triangle belongs to.
    n_outlines : int
        Quadrilaterals written (one per piece that holds blue points, or one per blue point for
        a zero-area piece written point by point); each is one or two triangles.
    """

    triangles: np.ndarray
    triangle_piece: np.ndarray
    n_outlines: int


def tight_trapezoid(piece, members):
    """The trapezoid with ``piece``'s edge directions whose edges each meet a point of ``members``
    (points of the piece, original frame, n x 2), in the piece's frame; exact.  Sides at infinity
    become vertical lines through the extreme points."""
    work = piece.frame.apply(members)
    plain = piece.unsheared()
    heights = list(work[:, 1])
    sides = []
    for side, smallest in ((plain.left, True), (plain.right, False)):
        through = tuple(work[extreme_point(side, work, smallest)])
        sides.append(vertical(through[0]) if side is None else Line(side.tail, side.head, origin=through))
    return Trapezoid(min(heights), max(heights), sides[0], sides[1], shear=piece.shear)


def piece_outlines(pieces, owner, blue, red, to_world, frame, tolerance, obstacles=()):
    """Float triangles (at most two per quadrilateral) for the blue points of each piece.

    Parameters
    ----------
    pieces : list of Trapezoid
        Closed pieces with disjoint interiors and no red point, in the partition's frame.
    owner : ndarray of int64, shape (b,)
        The piece each blue point is routed to.
    blue, red : ndarray, shape (b, 2), (r, 2)
        Points in the partition's frame.
    to_world : callable
        Exact map of a point of the partition's frame to world coordinates (Fractions or floats).
    frame : LocalFrame
    tolerance : float
        The independent check's tolerance τ, in world units.
    obstacles : sequence of (int, list of points)
        The pieces of positive area, each with its exact polygon cut at the bounding box
        (partition frame): the outlines of zero-area pieces keep clear of them too, and a blue
        point of a zero-area piece inside one is written with it.

    Returns
    -------
    Outlines

    Raises
    ------
    InputError
        When a red point is within a few τ of a piece: closer than world floats can separate it.
    """
    owner = _moved_into_positive(pieces, owner, blue, [k for k, _ in obstacles])
    outlines, outline_piece = [], []
    for k, piece in enumerate(pieces):
        members = blue[owner == k]
        if len(members):
            outlines.append(tight_trapezoid(piece, members))
            outline_piece.append(k)
    flat = [outline.area == 0 for outline in outlines]
    positive = {k for k, _ in obstacles}
    quads = _LocalQuads.of(outlines, to_world, frame)
    barriers = _Edges.of(
        [[frame.exact_local(to_world(p)) for p in polygon] for _, polygon in obstacles], [k for k, _ in obstacles]
    )
    margin = _margins(quads, outline_piece, positive, red, to_world, frame, tolerance, barriers)
    # Zero-area outlines touching another piece: one grown point per blue point not covered.
    tau = tolerance / frame.unit
    kept = [i for i in range(len(outlines)) if not (flat[i] and margin[i] < tau)]
    points, point_piece = [], []
    for i in sorted(set(range(len(outlines))) - set(kept)):
        k = outline_piece[i]
        for p in blue[owner == k]:
            if not any(outlines[j].contains(np.array([p[0]]), np.array([p[1]]))[0] for j in kept):
                work = pieces[k].frame.point(p)
                points.append(replace(point_trapezoid(work[0], work[1]), shear=pieces[k].shear))
                point_piece.append(k)
    if points:
        outlines = [outlines[i] for i in kept] + points
        outline_piece = [outline_piece[i] for i in kept] + point_piece
        flat = [flat[i] for i in kept] + [True] * len(points)
        quads = _LocalQuads.of(outlines, to_world, frame)
        margin = _margins(quads, outline_piece, positive, red, to_world, frame, tolerance, barriers)
    corners = quads.corners + margin[:, None, None] * quads.growth
    triangles = frame.world(corners[:, [[0, 1, 2], [0, 2, 3]]]).reshape(-1, 3, 2)
    triangle_piece = np.repeat(np.asarray(outline_piece, dtype=np.int64), 2)
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    positive = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) > 0
    return Outlines(triangles[positive], triangle_piece[positive], len(outlines))


def _moved_into_positive(pieces, owner, blue, positive):
    """``owner`` with the blue points of zero-area pieces that lie in a piece of positive area
    (Lemma 5.1 adds such point pieces on its cuts) given to that piece: its tight trapezoid still
    lies in it, and the zero-area outlines keep clear of the pieces of positive area."""
    owner = owner.copy()
    positive = set(positive)
    for i in np.flatnonzero(~np.isin(owner, list(positive))):
        for k in positive:
            if pieces[k].contains(blue[i : i + 1, 0], blue[i : i + 1, 1])[0]:
                owner[i] = k
                break
    return owner


@dataclass(frozen=True)
class _LocalQuads:
    """Tight trapezoids in local coordinates, as the corners of what they are grown into:
    ``corners`` (k, 4, 2) counter-clockwise and ``growth`` (k, 4, 2), how each corner moves per
    unit of margin.  A trapezoid is grown by moving its edge lines outwards; one shaped as a
    triangle (its top or bottom edge of zero length) by moving its three lines, and a point into
    the equilateral triangle of inradius ``m`` around it: both are written with their last corner
    repeated, one triangle."""

    corners: np.ndarray
    growth: np.ndarray

    @classmethod
    def of(cls, outlines, to_world, frame):
        scale = np.array([float(Fraction(v)) for v in _axis_scale(to_world)])
        corners, growth = [], []
        for t in outlines:
            exact = t.corners()
            local = np.array([frame.exact_local(to_world(c)) for c in exact])
            if exact[0] == exact[1] == exact[2] == exact[3]:
                corners.append(local)
                growth.append(np.vstack([_POINT_GROWTH, _POINT_GROWTH[-1:]]))
                continue
            normals = _edge_normals(t, scale)
            if exact[0] == exact[1] and exact[2] != exact[3]:
                pairs, keep = [(3, 1), (1, 2), (2, 3), (2, 3)], [0, 2, 3, 3]
            elif exact[2] == exact[3] and exact[0] != exact[1]:
                pairs, keep = [(3, 0), (0, 1), (1, 3), (1, 3)], [0, 1, 2, 2]
            else:
                pairs, keep = [(3, 0), (0, 1), (1, 2), (2, 3)], [0, 1, 2, 3]
            system = np.array([[normals[a], normals[b]] for a, b in pairs])
            corners.append(local[keep])
            growth.append(
                np.linalg.solve(system, np.ones((4, 2, 1)))[..., 0]
            )  # b as a stack of columns in numpy 1 and 2
        empty = np.zeros((0, 4, 2))
        return cls(
            np.array(corners).reshape(-1, 4, 2) if corners else empty,
            np.array(growth).reshape(-1, 4, 2) if growth else empty,
        )


# Corners of the equilateral triangle of inradius 1 around the origin, counter-clockwise.
_POINT_GROWTH = 2 * np.array([[np.cos(a), np.sin(a)] for a in np.radians([90, 210, 330])])


def _edge_normals(trapezoid, scale):
    """Unit outward normals (4, 2), in local axes, of a trapezoid's edge lines in counter-clockwise
    order: bottom, right, top, left (the levels have slope -δ in the original frame)."""
    delta = Fraction(trapezoid.shear)
    level = (Fraction(1), -delta)
    left, right = ((d[0], d[1] - delta * d[0]) for d in (trapezoid.left.direction, trapezoid.right.direction))
    edges = np.array(
        [
            [float(e[0]) * scale[0], float(e[1]) * scale[1]]
            for e in (level, right, (-level[0], -level[1]), (-left[0], -left[1]))
        ]
    )
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])
    return normals / np.hypot(normals[:, 0], normals[:, 1])[:, None]


def _axis_scale(to_world):
    """The world length of a unit step along each axis of the partition's frame (its lattice
    steps, or 1): ``to_world`` is affine with axis-aligned scaling."""
    origin = to_world((Fraction(0), Fraction(0)))
    return (
        Fraction(to_world((Fraction(1), Fraction(0)))[0]) - Fraction(origin[0]),
        Fraction(to_world((Fraction(0), Fraction(1)))[1]) - Fraction(origin[1]),
    )


@dataclass(frozen=True)
class _Edges:
    """Segments ``start``, ``stop`` (e, 2) of polygons, with the polygon and piece of each."""

    start: np.ndarray
    stop: np.ndarray
    polygon: np.ndarray
    piece: np.ndarray

    @classmethod
    def of(cls, polygons, pieces):
        start, stop, polygon, piece = [], [], [], []
        for i, (vertices, k) in enumerate(zip(polygons, pieces)):
            vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 2)
            start.append(vertices)
            stop.append(np.roll(vertices, -1, axis=0))
            polygon += [i] * len(vertices)
            piece += [k] * len(vertices)
        empty = np.zeros((0, 2))
        return cls(
            np.concatenate(start) if start else empty,
            np.concatenate(stop) if stop else empty,
            np.array(polygon, dtype=np.int64),
            np.array(piece, dtype=np.int64),
        )


def _margins(quads, outline_piece, positive, red, to_world, frame, tolerance, barriers):
    """Each outline's margin (local units): a quarter of its distance to the red points, the other
    outlines and (for outlines of pieces not in ``positive``, of zero area) the ``barriers``, over
    its corners' growth, at most ``MARGIN`` (0 for touching outlines)."""
    k = len(quads.corners)
    tau = tolerance / frame.unit
    own = _Edges.of(list(quads.corners), outline_piece)
    red_local = np.array([frame.exact_local(to_world(p)) for p in red]).reshape(-1, 2)
    to_red = np.full(k, np.inf)
    nearest_red = np.zeros(k, dtype=np.int64)
    for start in range(0, len(red_local), _RED_PER_BATCH):
        distance = _point_segment_distances(red_local[start : start + _RED_PER_BATCH], own.start, own.stop)
        per_outline = np.full((len(distance), k), np.inf)
        np.minimum.at(per_outline.T, own.polygon, distance.T)
        closer = per_outline.min(axis=0) < to_red
        to_red = np.where(closer, per_outline.min(axis=0), to_red)
        nearest_red = np.where(closer, start + per_outline.argmin(axis=0), nearest_red)
    if k and np.any(to_red <= 4 * tau):
        i = int(np.argmin(to_red))
        raise InputError(
            f"the red point {_shown(to_world(red[nearest_red[i]]))} is {to_red[i] * frame.unit:.3g} from a piece that "
            f"must cover blue points (closer than {4 * tolerance:.3g}, what float coordinates of this size can "
            "separate): move or remove that red point"
        )
    between = _segment_distances(own.start, own.stop, own.start, own.stop)
    to_other = _per_polygon(between, own.polygon, own.polygon, k, exclude_same=True)
    if len(barriers.start):
        to_barrier = _segment_distances(own.start, own.stop, barriers.start, barriers.stop)
        to_barrier[own.piece[:, None] == barriers.piece[None, :]] = np.inf
        zero_area = ~np.isin(np.asarray(outline_piece, dtype=np.int64), list(positive))
        to_other = np.where(zero_area, np.minimum(to_other, _per_polygon(to_barrier, own.polygon, None, k)), to_other)
    reach = np.hypot(quads.growth[..., 0], quads.growth[..., 1]).max(axis=1) if k else np.zeros(0)
    return np.minimum(MARGIN, np.minimum(to_red, to_other) / (4 * reach))


def _per_polygon(distance, rows, columns, k, exclude_same=False):
    """The least of ``distance`` (edges x edges) per row polygon, over columns of other polygons."""
    if exclude_same:
        distance = np.where(rows[:, None] == columns[None, :], np.inf, distance)
    least = distance.min(axis=1, initial=np.inf)
    result = np.full(k, np.inf)
    np.minimum.at(result, rows, least)
    return result


def _shown(point):
    return f"({float(point[0]):.17g}, {float(point[1]):.17g})"


def _point_segment_distances(p, a, b):
    """Distances (k, m) from points ``p`` (k, 2) to segments ``ab`` (m, 2 each)."""
    p = np.asarray(p, dtype=np.float64).reshape(-1, 2)
    ab = b - a
    length2 = (ab**2).sum(axis=1)
    t = ((p[:, None, :] - a[None]) * ab[None]).sum(axis=2) / np.where(length2 > 0, length2, 1)
    closest = a[None] + np.clip(t, 0, 1)[:, :, None] * ab[None]
    return np.hypot(*(p[:, None, :] - closest).transpose(2, 0, 1))


def _turn(a, b, c):
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def _segment_distances(a, b, c, d):
    """Distances (k, m) between segments ``ab`` (k) and ``cd`` (m); 0 where they cross."""
    distance = np.minimum.reduce(
        [
            _point_segment_distances(a, c, d),
            _point_segment_distances(b, c, d),
            _point_segment_distances(c, a, b).T,
            _point_segment_distances(d, a, b).T,
        ]
    )
    A, B, C, D = a[:, None], b[:, None], c[None], d[None]
    cross = (np.sign(_turn(A, B, C)) * np.sign(_turn(A, B, D)) < 0) & (
        np.sign(_turn(C, D, A)) * np.sign(_turn(C, D, B)) < 0
    )
    return np.where(cross, 0.0, distance)
