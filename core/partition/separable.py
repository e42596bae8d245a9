"""Recursively separable partitions (Agarwal & Suri, Section 5) and Lemma 5.1's conversion.

A recursively separable partition is a binary tree: a leaf is one trapezoid (or nothing), an inner
node a line ℓ whose two sides hold the two sub-partitions.  Here the tree also fixes where points
*on* ℓ go: strictly left of the directed line (its positive side) to ``positive``, on or right of
it to ``non_positive``.  Routing a point down the tree is then a function (:func:`route`), the one
the decision tree of Theorem 6.5 evaluates; the trees built in this package keep the invariant
that every point of P routed to a node is covered by a trapezoid of that node's subtree.

:func:`separable_from_partition` is Lemma 5.1: any trapezoidal partition with k trapezoids becomes
a recursively separable one with O(k log k), each inside a trapezoid of the input.
"""

from collections.abc import Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Optional, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InternalError
from .geometry import Line, Trapezoid, common_shear, horizontal


@dataclass(frozen=True)
class Split:
    """An inner node: ``line`` separates ``positive`` (its left) from ``non_positive``."""

    line: Line
    positive: object
    non_positive: object


def split(line, positive, non_positive):
    """A :class:`Split`, or the one non-empty side when the other holds no trapezoid: every inner
    node of a recursively separable partition has trapezoids on both sides."""
    if positive is None:
        return non_positive
    if non_positive is None:
        return positive
    return Split(line, positive, non_positive)


def tree_back(node, shear):
    """A tree built in the working frame of ``shear``, in the original frame: lines mapped back
    by the inverse shear, trapezoids marked with their frame (:class:`~.geometry.Trapezoid`)."""
    if node is None or not shear.delta:
        return node
    if isinstance(node, Trapezoid):
        return replace(node, shear=shear.delta)
    return Split(shear.line_back(node.line), tree_back(node.positive, shear), tree_back(node.non_positive, shear))


def leaves(node):
    """The trapezoids of a tree, in depth-first order (positive side first)."""
    if node is None:
        return []
    if isinstance(node, Trapezoid):
        return [node]
    return leaves(node.positive) + leaves(node.non_positive)


def route(node, x, y):
    """Index (into :func:`leaves`) of the leaf each point ``(x, y)`` is routed to; -1 where the
    leaf is empty.  Exact: side tests are :meth:`Line.side`."""
    x, y = np.asarray(x), np.asarray(y)
    result = np.full(len(x), -1, dtype=np.int64)
    _route(node, np.arange(len(x)), x, y, result, [0])
    return result


def _route(node, rows, x, y, result, counter):
    if node is None:
        return
    if isinstance(node, Trapezoid):
        result[rows] = counter[0]
        counter[0] += 1
        return
    side = node.line.side(x[rows], y[rows]) if len(rows) else np.zeros(0, dtype=np.int8)
    _route(node.positive, rows[side > 0], x, y, result, counter)
    _route(node.non_positive, rows[side <= 0], x, y, result, counter)


def depth(node):
    if node is None or isinstance(node, Trapezoid):
        return 0
    return 1 + max(depth(node.positive), depth(node.non_positive))


def is_recursively_separable(node, x, y):
    """Check the definition of Section 5 on a tree, exactly: at every inner node both sides hold
    a trapezoid, the line meets the interior of none of the node's trapezoids, and each lies on
    its own side; and every point routed to a leaf lies in that leaf's trapezoid.

    Returns
    -------
    bool
    """
    if not _separable(node):
        return False
    pieces = leaves(node)
    where = route(node, x, y)
    return all(pieces[i].contains(np.asarray([x[k]]), np.asarray([y[k]]))[0] for k, i in enumerate(where) if i >= 0)


def _separable(node):
    if node is None or isinstance(node, Trapezoid):
        return True
    positive, non_positive = leaves(node.positive), leaves(node.non_positive)
    if not positive or not non_positive:
        return False
    for pieces, sign in ((positive, 1), (non_positive, -1)):
        for piece in pieces:
            for px, py in piece.extent_points():
                if node.line.side(np.asarray([px], dtype=object), np.asarray([py], dtype=object))[0] * sign < 0:
                    return False
    return _separable(node.positive) and _separable(node.non_positive)


def separable_from_partition(
    trapezoids: Sequence[Trapezoid], points: ArrayLike, must_cover: Optional[NDArray[np.bool_]] = None
) -> Union[Split, Trapezoid, None]:
    """Lemma 5.1: a recursively separable partition refining a trapezoidal partition of P.

    Parameters
    ----------
    trapezoids : sequence of Trapezoid
        Bounded trapezoids with pairwise disjoint interiors (degenerate ones allowed), all in one
        frame (the paper's or one sheared frame, whose horizontal lines the cuts then follow).
    points : array_like, shape (n, 2)
        The points (original frame); every one must lie in some trapezoid.
    must_cover : ndarray of bool, optional
        The points the partition has to cover (default all).

    Returns
    -------
    node : Split, Trapezoid or None
        The tree.  Every leaf lies inside an input trapezoid, so any constraint with the subset
        property (3.1) still holds on it, and every point is routed to a leaf that contains it.

    Notes
    -----
    The recursion of the proof (after Paterson & Yao's binary space partitions), on a containing
    trapezoid T: a trapezoid of the partition that crosses T from its bottom to its top is split off
    along its right side if it is the leftmost, else along its left side; otherwise T is cut by the
    horizontal line through the interior vertex of median height, cutting the trapezoids it crosses.
    Points on a vertical cut go to the side of the crossing trapezoid, which covers all of the cut;
    points on a horizontal cut go below, and one that only a trapezoid above covers is given a
    point-sized trapezoid below (inside that trapezoid) so that routing stays covered.  Such
    additions, and degenerate input trapezoids, are counted in the output size.

    Size, the proof's O(k log k) with its constant: at most ``k (2 floor(log2 k) + 4)`` trapezoids
    plus the point-sized ones (at most one per point on the horizontal line of an input edge).
    Each horizontal cut halves the interior vertex heights of both parts, so there are at most
    ``floor(log2 k) + 2`` rounds of cuts, and each cut adds one piece to each of the at most two
    parts of an input trapezoid that still have a vertex inside their region.
    """
    frame = common_shear(trapezoids)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if frame.delta:
        points = frame.apply(points)
    must = np.ones(len(points), dtype=bool) if must_cover is None else np.asarray(must_cover, dtype=bool)
    pieces = [t.unsheared() for t in trapezoids]
    pieces = [t for t in pieces if t.contains(points[:, 0], points[:, 1])[must].any()]
    bottom = min((Fraction(t.bottom) for t in pieces), default=Fraction(0))
    top = max((Fraction(t.top) for t in pieces), default=Fraction(0))
    rows = np.flatnonzero(must)
    return tree_back(_lemma51(Trapezoid(bottom, top), pieces, points, rows), frame)


def _lemma51(region, pieces, points, rows):
    x, y = points[:, 0], points[:, 1]
    pieces = [p for p in pieces if len(rows) and p.contains(x[rows], y[rows]).any()]
    if not pieces:
        return None
    if len(pieces) == 1:
        return pieces[0]
    crossing = next((p for p in pieces if p.bottom == region.bottom and p.top == region.top), None)
    if crossing is not None:
        # A piece inside the crossing one (one of zero area, on its edge or within it) adds no
        # point, and no cut along a side of the crossing trapezoid would separate it from it.
        others = [q for q in pieces if q is not crossing and not _within(q, crossing)]
        if not others:
            return crossing
        west = [q for q in others if _lies_west_of(q, crossing.left)]
        if not west:
            # Leftmost: cut along its right side, directed downwards so that the crossing
            # trapezoid, which covers the whole cut, is on the non-positive side.
            side = crossing.right
            line = Line(side.head, side.tail, side.anchor)
            east = [q for q in others if _lies_west_of(q, line)]
            closed = [crossing] + [q for q in others if q not in east]
            return _split(line, east, closed, region, points, rows)
        closed = [crossing] + [q for q in others if q not in west]
        return _split(crossing.left, west, closed, region, points, rows)
    if not any(region.bottom < h < region.top for piece in pieces for h in (piece.bottom, piece.top)):
        return _flat(region, pieces, points, rows)
    cut = _median_interior_vertex(region, pieces)
    below, above = [], []
    for piece in pieces:
        if piece.top <= cut:
            below.append(piece)
        elif piece.bottom >= cut:
            above.append(piece)
        else:
            below.append(Trapezoid(piece.bottom, cut, piece.left, piece.right))
            above.append(Trapezoid(cut, piece.top, piece.left, piece.right))
    on_cut = rows[_equal(y[rows], cut)]
    for k in on_cut:
        if not any(p.contains(x[[k]], y[[k]])[0] for p in below):
            below.append(point_trapezoid(x[k], y[k]))  # inside the piece above that covers it
    line = horizontal(cut)
    side = line.side(x[rows], y[rows])
    return split(
        line,
        _lemma51(Trapezoid(cut, region.top), above, points, rows[side > 0]),
        _lemma51(Trapezoid(region.bottom, cut), below, points, rows[side <= 0]),
    )


def _flat(region, pieces, points, rows):
    """No crossing trapezoid and no interior vertex: all pieces have zero height on the region's
    bottom or top line.  Separate the two lines, then along one line cut after the leftmost piece
    (pieces of zero area have no interior for a cut to meet)."""
    x, y = points[:, 0], points[:, 1]
    on_top = [p for p in pieces if p.bottom == region.top]
    if on_top and len(on_top) < len(pieces):
        line = horizontal(region.bottom)
        side = line.side(x[rows], y[rows])
        rest = [p for p in pieces if p.bottom != region.top]
        return split(
            line, _lemma51(region, on_top, points, rows[side > 0]), _lemma51(region, rest, points, rows[side <= 0])
        )
    level = pieces[0].bottom
    ends = [(p.left.x_at(level), p.right.x_at(level)) for p in pieces]
    first = min(range(len(pieces)), key=lambda k: ends[k])
    cut = ends[first][1]
    line = Line((cut, Fraction(1)), (cut, Fraction(0)))
    side = line.side(x[rows], y[rows])
    east = []
    for piece, (start, stop) in zip(pieces, ends):
        if piece is pieces[first] or stop < cut:
            continue
        if start < cut:
            piece = Trapezoid(piece.bottom, piece.top, Line((cut, Fraction(0)), (cut, Fraction(1))), piece.right)
        east.append(piece)
    return split(
        line, _lemma51(region, east, points, rows[side > 0]), _lemma51(region, [pieces[first]], points, rows[side <= 0])
    )


def _split(line, positive, non_positive, region, points, rows):
    side = line.side(points[rows, 0], points[rows, 1])
    return split(
        line,
        _lemma51(region, positive, points, rows[side > 0]),
        _lemma51(region, non_positive, points, rows[side <= 0]),
    )


def _equal(values, level):
    return np.array([Fraction(v) == Fraction(level) for v in values], dtype=bool)


def point_trapezoid(px, py):
    """The degenerate trapezoid ``{(px, py)}``: zero height, both sides the vertical through it."""
    up = Line((px, py), (px, Fraction(py) + 1))
    return Trapezoid(py, py, up, up)


def _lies_west_of(piece, line):
    """For a trapezoid on one side of ``line``: is it on the positive side (some point strictly
    there)?  Pieces lying on the line count as not west."""
    return bool((line.side(*_extent(piece)) > 0).any())


def _within(piece, other):
    """Is the trapezoid ``piece`` inside the trapezoid ``other`` (both of one frame)?  Exact."""
    return bool(other.contains(*_extent(piece)).all())


def _extent(piece):
    """The points whose hull is the trapezoid, as two object arrays of exact coordinates."""
    probe = piece.extent_points()
    px = np.empty(len(probe), dtype=object)
    py = np.empty(len(probe), dtype=object)
    px[:], py[:] = [p[0] for p in probe], [p[1] for p in probe]
    return px, py


def _median_interior_vertex(region, pieces):
    """The height of the corner of median height among those strictly inside the region."""
    heights = sorted(
        Fraction(h)
        for piece in pieces
        for h in (piece.bottom, piece.top)
        for _ in range(2)
        if region.bottom < h < region.top
    )
    if not heights:
        raise InternalError("internal error: Lemma 5.1 found neither a crossing trapezoid nor an interior vertex")
    return heights[(len(heights) - 1) // 2]
