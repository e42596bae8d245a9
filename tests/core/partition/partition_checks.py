"""Independent checks of partitions, in plain rational arithmetic.

Nothing here uses the engine's side tests, containment or masks: a piece is the convex polygon of
its exact extreme points (``Trapezoid.extent_points``, in the original frame), membership is a
cross-product sign in Fractions, and two pieces have disjoint interiors when an edge line of one
leaves the other on its outer closed side (the separating-axis theorem for convex polygons).
"""

from fractions import Fraction
from itertools import combinations

import numpy as np


def _cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def polygon(piece):
    """The piece's vertices, counter-clockwise, exact (1 to 4 of them)."""
    points = sorted({(Fraction(x), Fraction(y)) for x, y in piece.extent_points()})
    if len(points) <= 2:
        return points

    def chain(sequence):
        hull = []
        for p in sequence:
            while len(hull) >= 2 and _cross(hull[-2], hull[-1], p) <= 0:
                hull.pop()
            hull.append(p)
        return hull[:-1]

    hull = chain(points) + chain(points[::-1])
    return hull if len(hull) >= 3 else [points[0], points[-1]]


def area(vertices):
    return sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(vertices, vertices[1:] + vertices[:1])) / 2


def inside(vertices, point):
    """Is ``point`` in the closed convex polygon (or on the segment, or at the point)?"""
    p = (Fraction(point[0]), Fraction(point[1]))
    if len(vertices) == 1:
        return p == vertices[0]
    if len(vertices) == 2:
        a, b = vertices
        return (
            _cross(a, b, p) == 0
            and min(a[0], b[0]) <= p[0] <= max(a[0], b[0])
            and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])
        )
    return all(_cross(a, b, p) >= 0 for a, b in zip(vertices, vertices[1:] + vertices[:1]))


def interiors_disjoint(first, second):
    """For convex polygons: no point is interior to both."""
    if len(first) < 3 or len(second) < 3 or area(first) == 0 or area(second) == 0:
        return True
    for one, other in ((first, second), (second, first)):
        for a, b in zip(one, one[1:] + one[:1]):
            if all(_cross(a, b, q) <= 0 for q in other):
                return True
    return False


def assert_valid_partition(pieces, points, forbidden=(), fits=None):
    """Every point of ``points`` in a piece, pieces pairwise interior-disjoint, no ``forbidden``
    point in a piece, and ``fits(member_indices)`` true for the points of every piece."""
    polygons = [polygon(piece) for piece in pieces]
    members = np.array([[inside(vertices, p) for p in points] for vertices in polygons], dtype=bool).reshape(
        -1, len(points)
    )
    assert members.any(axis=0).all(), "a point is in no piece"
    for (i, a), (j, b) in combinations(enumerate(polygons), 2):
        assert interiors_disjoint(a, b), f"pieces {i} and {j} overlap"
    for vertices, inner in zip(polygons, members):
        assert not any(inside(vertices, r) for r in forbidden), "a piece holds a forbidden point"
        if fits is not None:
            assert fits(np.flatnonzero(inner)), "a piece violates the constraint"


def assert_valid_red_blue(result, blue, red):
    """A red/blue partition's pieces and triangles: the pieces form a valid partition (exactly);
    every triangle has positive area; the thin triangles written for zero-area pieces, checked
    exactly on their float corners, hold no red point, overlap no piece of positive area and no
    other thin triangle, and cover the blue points no piece of positive area covers."""
    assert_valid_partition(result.pieces, blue, forbidden=red)
    assert np.all(result.area > 0), "a triangle has no area"
    shapes = [polygon(piece) for piece in result.pieces]
    positive = [k for k, shape in enumerate(shapes) if len(shape) >= 3 and area(shape) > 0]
    thin = [
        [(Fraction(x), Fraction(y)) for x, y in triangle]
        for triangle, k in zip(result.triangles, result.triangle_piece)
        if k not in positive
    ]
    assert all(area(shape) > 0 for shape in thin), "a thin triangle is flat or clockwise"
    for i, shape in enumerate(thin):
        assert not any(inside(shape, r) for r in red), "a thin triangle holds a red point"
        assert all(interiors_disjoint(shape, shapes[k]) for k in positive), "a thin triangle overlaps a piece"
        assert all(interiors_disjoint(shape, other) for other in thin[i + 1 :]), "thin triangles overlap"
    for p in blue:
        assert any(inside(shapes[k], p) for k in positive) or any(inside(shape, p) for shape in thin), (
            "a blue point of a zero-area piece is in no triangle"
        )


def clip(subject, convex):
    """The exact intersection of the convex polygon ``subject`` with the closed convex polygon
    ``convex`` (counter-clockwise, 3 or more vertices): Sutherland-Hodgman in Fractions.  Points
    of ``subject`` on the boundary of ``convex`` are kept, so a touching part comes back as a
    segment or a point."""
    result = list(subject)
    for a, b in zip(convex, convex[1:] + convex[:1]):
        before, result = result, []
        for k, current in enumerate(before):
            previous = before[k - 1]
            now, then = _cross(a, b, current), _cross(a, b, previous)
            if (now >= 0) != (then >= 0):
                t = then / (then - now)
                result.append(
                    (previous[0] + t * (current[0] - previous[0]), previous[1] + t * (current[1] - previous[1]))
                )
            if now >= 0:
                result.append(current)
        if not result:
            return []
    return result


def assert_recursively_separable(node):
    """Section 5's definition on a tree of ``Split(line, positive, non_positive)`` nodes, in exact
    arithmetic: both sides of every inner node hold a piece, and every corner of every piece below
    the positive (non-positive) side is on the closed positive (non-positive) side of the line, so
    that the line meets the interior of no piece."""
    if not hasattr(node, "line"):
        return [node] if node is not None else []
    positive, non_positive = (
        assert_recursively_separable(node.positive),
        assert_recursively_separable(node.non_positive),
    )
    assert positive and non_positive, "a separating line with no piece on one side"
    (ax, ay), (dx, dy) = map(Fraction, node.line.anchor), node.line.direction
    for pieces, sign in ((positive, 1), (non_positive, -1)):
        for piece in pieces:
            for x, y in polygon(piece):
                assert sign * (dx * (y - ay) - dy * (x - ax)) >= 0, "a separating line crosses a piece"
    return positive + non_positive


def separating_lines(node):
    """The lines of the inner nodes of a tree of ``Split`` nodes, depth first."""
    return (
        [node.line] + separating_lines(node.positive) + separating_lines(node.non_positive)
        if hasattr(node, "line")
        else []
    )


def on_line(line, point):
    """Is ``point`` exactly on the line (its anchor and direction)?"""
    (ax, ay), (dx, dy) = map(Fraction, line.anchor), line.direction
    return dx * (Fraction(point[1]) - ay) == dy * (Fraction(point[0]) - ax)


def assert_compliant(tree, points, delta):
    """Section 6's compliant partition, exactly, in the sheared frame of ``delta`` (computed by the
    caller, not taken from the engine): every piece has its bottom and top on levels of
    ``P' = {(x, y + δ x)}`` and its sides, where not at infinity, on lines through two points of
    P'; every separating line (in the original frame) is a level of P' mapped back (slope -δ
    through a point) or a line through two points of P."""
    work = [(Fraction(x), Fraction(y) + delta * Fraction(x)) for x, y in points]
    original = [(Fraction(x), Fraction(y)) for x, y in points]
    levels = {y for _, y in work}

    def through_two(line, where):
        return sum(on_line(line, p) for p in where) >= 2

    for piece in assert_recursively_separable(tree):
        assert Fraction(piece.shear) == delta, "a piece in another frame"
        assert Fraction(piece.bottom) in levels and Fraction(piece.top) in levels, "a piece edge off the levels"
        assert all(side is None or through_two(side, work) for side in (piece.left, piece.right)), "a side off L(P')"
    for line in separating_lines(tree):
        dx, dy = line.direction
        level = dy == -delta * dx and any(on_line(line, p) for p in original)
        assert level or through_two(line, original), "a separating line off L(P)"


def lemma_5_1_bound(k, points_on_cuts=0):
    """The size bound of Lemma 5.1 with its constant, as the proof's recursion gives it: at most
    ``k (2 floor(log2 k) + 4) + points_on_cuts`` trapezoids from a partition of ``k``.

    A horizontal cut goes through the median of the interior vertex heights (each counted for both
    corners), so each part has at most half of them, and after ``floor(log2 k) + 2`` rounds of cuts
    none is left.  A trapezoid is cut only while a vertex of its remaining part is inside the
    region: the first cut leaves at most two such parts, each later cut one more piece from each,
    so a trapezoid ends as at most ``2 (floor(log2 k) + 2)`` pieces.  ``points_on_cuts`` bounds
    the point-sized pieces added for points on a horizontal cut that only a trapezoid above covers
    (the points of P on the horizontal lines of the partition's edges)."""
    if k == 0:
        return points_on_cuts
    return k * (2 * (k.bit_length() - 1) + 4) + points_on_cuts


def on_horizontal_edge_lines(points, trapezoids):
    """How many of ``points`` lie on the line of a top or bottom edge of one of ``trapezoids``
    (in the trapezoids' frame: the sheared heights when they are sheared)."""
    heights = {Fraction(h) for piece in trapezoids for h in (piece.bottom, piece.top)}
    delta = {Fraction(piece.shear) for piece in trapezoids} or {Fraction(0)}
    (delta,) = delta
    return sum(Fraction(y) + delta * Fraction(x) in heights for x, y in points)
