"""Exact plane geometry for the partition engine: directed lines, closed trapezoids, hulls, and
the exact shear that puts a point set into general position.

Agarwal & Suri's partitions (Section 3) are decided by which points lie inside, on or outside
trapezoids whose edges pass through input points, so every such test here is exact: a floating
point orientation determinant is trusted only when it exceeds a bound on its rounding error, and
is otherwise recomputed in rational arithmetic (``fractions.Fraction``, exact for binary floats).
Coordinates are floats (input points) or Fractions (corners, levels and sheared points derived
from them).
"""

from collections.abc import Iterable
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Optional, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

# Relative bound on the rounding error of a float orientation determinant whose two factors each
# come from one subtraction (Shewchuk's ccwerrboundA is 3.3e-16; this leaves room for inputs that
# were themselves rounded once).  For coordinates that had to be rounded to floats first (Fractions)
# the same factor bounds the error relative to the coordinates' magnitudes instead (about 6 units
# in the last place of |x| |y| products, derived term by term).
_ORIENTATION_ERROR = 8.0 * np.finfo(np.float64).eps
# Absolute allowance for products that underflow.
_TINY = 16.0 * np.finfo(np.float64).tiny


def _is_float(value):
    return not isinstance(value, Fraction)


@dataclass(frozen=True)
class Line:
    """A directed line through ``origin`` with the direction ``head - tail``.

    The three points are kept as given (floats or Fractions), so that side tests are exact: a
    line through two input points ``p, q`` is ``Line(p, q)``; the parallel to it through ``r`` is
    ``Line(p, q, origin=r)``.  A point is on the *positive* side when it lies strictly to the left
    of the direction.
    """

    tail: tuple
    head: tuple
    origin: Optional[tuple] = None

    @property
    def anchor(self):
        return self.tail if self.origin is None else self.origin

    @property
    def direction(self):
        return (Fraction(self.head[0]) - Fraction(self.tail[0]), Fraction(self.head[1]) - Fraction(self.tail[1]))

    def exact_points(self):
        return all(_is_float(v) for point in (self.tail, self.head, self.anchor) for v in point)

    def side(self, x, y):
        """Sign (+1 left, 0 on, -1 right of the direction) of each point ``(x, y)``; exact.

        ``x`` and ``y`` are arrays of floats, or of objects (Fractions) for derived points; the
        line's points may be either.  A float determinant decides wherever it exceeds its rounding
        error bound, rational arithmetic the rest.
        """
        x = np.asarray(x)
        y = np.asarray(y)
        (tx, ty), (hx, hy), (ox, oy) = ((float(a), float(b)) for a, b in (self.tail, self.head, self.anchor))
        fx, fy = x.astype(np.float64), y.astype(np.float64)
        first = (hx - tx) * (fy - oy)
        second = (hy - ty) * (fx - ox)
        det = first - second
        if self.exact_points() and x.dtype.kind == "f" and y.dtype.kind == "f":
            bound = _ORIENTATION_ERROR * (np.abs(first) + np.abs(second))
        else:
            bound = _ORIENTATION_ERROR * (
                (abs(hx) + abs(tx)) * (np.abs(fy) + abs(oy)) + (abs(hy) + abs(ty)) * (np.abs(fx) + abs(ox))
            )
        sign = np.sign(det).astype(np.int8)
        unsure = np.abs(det) <= bound + _TINY
        if unsure.any():
            sign[unsure] = [self._exact_side(px, py) for px, py in zip(x[unsure], y[unsure])]
        return sign

    def _exact_side(self, px, py):
        dx, dy = self.direction
        ox, oy = self.anchor
        det = dx * (Fraction(py) - Fraction(oy)) - dy * (Fraction(px) - Fraction(ox))
        return (det > 0) - (det < 0)

    def x_at(self, y):
        """The exact x where this non-horizontal line crosses height ``y`` (a Fraction)."""
        dx, dy = self.direction
        ox, oy = self.anchor
        return Fraction(ox) + (Fraction(y) - Fraction(oy)) * dx / dy

    def as_dict(self):
        """The line as JSON-ready ``{"through": [[x, y], [x, y]], "coefficients": [a, b, c]}``.

        ``a x + b y + c`` has the sign of :meth:`side`; exact rationals are written as strings.
        """
        dx, dy = self.direction
        ox, oy = self.anchor
        through = [[_number(ox), _number(oy)], [_number(Fraction(ox) + dx), _number(Fraction(oy) + dy)]]
        a, b, c = -dy, dx, dy * Fraction(ox) - dx * Fraction(oy)
        return {"through": through, "coefficients": [float(a), float(b), float(c)]}

    @classmethod
    def from_dict(cls, data):
        (x1, y1), (x2, y2) = data["through"]
        return cls((_parse(x1), _parse(y1)), (_parse(x2), _parse(y2)))


def horizontal(y):
    """The horizontal line at height ``y``, directed towards +x: its positive side is above."""
    return Line((0.0 if _is_float(y) else Fraction(0), y), (1.0 if _is_float(y) else Fraction(1), y))


def vertical(x):
    """The vertical line at ``x``, directed towards +y: its positive side is to the west."""
    return Line((x, 0.0 if _is_float(x) else Fraction(0)), (x, 1.0 if _is_float(x) else Fraction(1)))


def _number(value):
    """A JSON number for a value that is a float exactly, else the exact rational as "p/q"."""
    value = Fraction(value)
    as_float = float(value)
    return as_float if Fraction(as_float) == value else f"{value.numerator}/{value.denominator}"


def _parse(value):
    return Fraction(value) if isinstance(value, str) else float(value)


@dataclass(frozen=True)
class Shear:
    """The exact affine map ``(x, y) -> (x, y + δ x)`` with a rational ``δ >= 0``.

    It has determinant 1: it keeps orientations, areas, collinearity, convexity and which points a
    region contains, and maps lines to lines and triangles to triangles.  A δ below every slope
    ratio of a point set (:func:`.position.general_position`) gives every point its own height
    ``y + δ x`` while keeping the order of the heights the order of ``(y, x)``.
    """

    delta: Fraction = Fraction(0)

    def apply(self, points: ArrayLike) -> NDArray[np.object_]:
        """The images of ``points`` (n x 2, floats or Fractions) as an (n, 2) object array of Fractions."""
        points = np.asarray(points).reshape(-1, 2)
        out = np.empty(points.shape, dtype=object)
        for i, p in enumerate(points):
            out[i] = self.point(p)
        return out

    def point(self, p):
        x, y = Fraction(p[0]), Fraction(p[1])
        return (x, y + self.delta * x)

    def point_back(self, p):
        """The preimage of ``p``, each coordinate a float where that is exact, else a Fraction."""
        x, y = Fraction(p[0]), Fraction(p[1])
        return (_simplest(x), _simplest(y - self.delta * x))

    def line_back(self, line):
        """The preimage of a Line: the line through the preimages of its points."""
        return Line(self.point_back(line.tail), self.point_back(line.head), self.point_back(line.anchor))

    def heights(self, x, y):
        """The exact sheared heights ``y + δ x`` (an object array of Fractions)."""
        return np.array(
            [Fraction(b) + self.delta * Fraction(a) for a, b in zip(np.ravel(x), np.ravel(y))], dtype=object
        ).reshape(np.shape(x))


def _simplest(value):
    as_float = float(value)
    return as_float if Fraction(as_float) == value else value


@dataclass(frozen=True)
class Trapezoid:
    """A closed trapezoid with horizontal top and bottom edges (Agarwal & Suri, Section 3).

    It is the set of points with ``bottom <= y <= top``, on or right of ``left`` and on or left
    of ``right``; a side that is None is at infinity.  ``bottom == top`` (a segment or a point) and
    sides meeting at a corner (a triangle) are the degenerate trapezoids the paper allows.

    With ``shear = δ > 0`` the trapezoid lives in the sheared frame ``(x, y + δ x)`` of
    :class:`Shear` (the general-position frame of :func:`.position.general_position`): its fields
    are that frame's heights and lines, while its methods take and return coordinates of the
    original frame, where its top and bottom edges have slope -δ.

    Attributes
    ----------
    bottom, top : float or Fraction
        Heights of the horizontal edges (in the sheared frame when ``shear`` is set).
    left, right : Line or None
        The sides, directed upwards (towards increasing y).
    shear : Fraction or 0
    """

    bottom: object
    top: object
    left: Optional[Line] = None
    right: Optional[Line] = None
    shear: Union[int, Fraction] = 0

    @property
    def frame(self):
        """The :class:`Shear` of the frame the fields are in."""
        return Shear(Fraction(self.shear))

    def unsheared(self):
        """The same trapezoid as a plain one of its own frame (the image of this one by its shear)."""
        return replace(self, shear=0) if self.shear else self

    def contains(self, x, y):
        """Boolean mask of the points ``(x, y)`` in the closed trapezoid; exact."""
        if self.shear:
            return self.unsheared().contains(x, self.frame.heights(x, y))
        x = np.asarray(x)
        y = np.asarray(y)
        inside = (y >= self.bottom) & (y <= self.top)
        if self.left is not None:
            inside &= self.left.side(x, y) <= 0
        if self.right is not None:
            inside &= self.right.side(x, y) >= 0
        return np.asarray(inside, dtype=bool)

    def corners(self):
        """The corners ``[bottom-left, bottom-right, top-right, top-left]`` as Fraction pairs."""
        if self.left is None or self.right is None:
            raise InputError("an unbounded trapezoid has no corners")
        corners = [
            (self.left.x_at(self.bottom), Fraction(self.bottom)),
            (self.right.x_at(self.bottom), Fraction(self.bottom)),
            (self.right.x_at(self.top), Fraction(self.top)),
            (self.left.x_at(self.top), Fraction(self.top)),
        ]
        if self.shear:
            back = self.frame.point_back
            corners = [tuple(Fraction(v) for v in back(c)) for c in corners]
        return corners

    def extent_points(self, far=Fraction(10) ** 30):
        """Points whose convex hull is the trapezoid: its corners, or for one with sides at infinity
        its corners on vertical lines ``far`` away (what a side test of a whole piece needs)."""
        if self.left is not None and self.right is not None:
            return self.corners()
        points = []
        for y in (self.bottom, self.top):
            xl = self.left.x_at(y) if self.left is not None else -far
            xr = self.right.x_at(y) if self.right is not None else far
            points += [(xl, Fraction(y)), (xr, Fraction(y))]
        if self.shear:
            points = [tuple(Fraction(v) for v in self.frame.point_back(p)) for p in points]
        return points

    def polygon(self):
        """The corners with repeated ones removed (counter-clockwise; 1 to 4 points)."""
        ring = []
        for corner in self.corners():
            if not ring or ring[-1] != corner:
                ring.append(corner)
        if len(ring) > 1 and ring[0] == ring[-1]:
            ring.pop()
        return ring

    @property
    def area(self):
        """Exact area (a Fraction); 0 for the degenerate ones.  A shear keeps areas."""
        (x0, y0), (x1, _), (x2, y2), (x3, _) = self.unsheared().corners()
        return ((x1 - x0) + (x2 - x3)) * (y2 - y0) / 2

    def lines(self):
        """The directed lines of its edges, each with the trapezoid on its non-positive side, for
        the closed tests of a decision tree (Theorem 6.5); sides at infinity give no line."""
        top = horizontal(self.top)
        bottom = horizontal(self.bottom)
        sides = [top, Line(bottom.head, bottom.tail)]
        if self.left is not None:
            sides.append(self.left)
        if self.right is not None:
            sides.append(Line(self.right.head, self.right.tail, self.right.anchor))
        if self.shear:
            sides = [self.frame.line_back(line) for line in sides]
        return sides


def common_shear(trapezoids: Iterable[Trapezoid]) -> Shear:
    """The one :class:`Shear` whose frame all ``trapezoids`` are in (the identity for none)."""
    shears = {Fraction(t.shear) for t in trapezoids}
    if len(shears) > 1:
        raise InputError("the trapezoids are in different sheared frames; give them in one frame")
    return Shear(shears.pop() if shears else Fraction(0))


def orientation(a, b, c):
    """Exact sign of the turn ``a -> b -> c``: +1 counter-clockwise, 0 collinear, -1 clockwise."""
    ax, ay = a
    bx, by = b
    cx, cy = c
    if (
        isinstance(ax, float)
        and isinstance(ay, float)
        and isinstance(bx, float)
        and isinstance(by, float)
        and isinstance(cx, float)
        and isinstance(cy, float)
    ):
        first = (bx - ax) * (cy - ay)
        second = (by - ay) * (cx - ax)
        det = first - second
        if abs(det) > _ORIENTATION_ERROR * (abs(first) + abs(second)):
            return 1 if det > 0 else -1
    det = (Fraction(bx) - Fraction(ax)) * (Fraction(cy) - Fraction(ay)) - (Fraction(by) - Fraction(ay)) * (
        Fraction(cx) - Fraction(ax)
    )
    return (det > 0) - (det < 0)


def polygon_area(corners):
    """Signed area of the polygon ``corners``, positive counter-clockwise; exact for rationals."""
    return sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(corners, corners[1:] + corners[:1])) / 2


def distinct_ring(points):
    """The closed ring ``points`` without repeated consecutive points (the last one included)."""
    ring = []
    for p in points:
        if not ring or ring[-1] != p:
            ring.append(p)
    while len(ring) > 1 and ring[0] == ring[-1]:
        ring.pop()
    return ring


def clip_convex(corners, line, keep=-1):
    """Sutherland–Hodgman: the part of the convex polygon ``corners`` on the closed side ``keep`` of
    ``line`` (-1: where ``direction × (p − anchor) <= 0``; +1: where it is >= 0), repeated corners
    merged (:func:`distinct_ring`); exact for rational corners."""
    (dx, dy), (ox, oy) = line.direction, (Fraction(v) for v in line.anchor)
    side = [keep * (dx * (y - oy) - dy * (x - ox)) for x, y in corners]
    out = []
    for i, p in enumerate(corners):
        j = (i + 1) % len(corners)
        if side[i] >= 0:
            out.append(p)
        if (side[i] < 0 < side[j]) or (side[j] < 0 < side[i]):
            t = side[i] / (side[i] - side[j])
            q = corners[j]
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return distinct_ring(out)


def convex_hull(points):
    """Indices of the extreme points of ``points`` (n x 2) counter-clockwise (Andrew's monotone
    chain with exact orientation); collinear boundary points are left out.  One index for a
    single point, two for collinear points."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    unique = []
    for i in order:
        if not unique or tuple(points[unique[-1]]) != tuple(points[i]):
            unique.append(i)
    if len(unique) <= 2:
        return unique

    def chain(indices):
        hull = []
        for i in indices:
            while len(hull) >= 2 and orientation(points[hull[-2]], points[hull[-1]], points[i]) <= 0:
                hull.pop()
            hull.append(i)
        return hull

    lower, upper = chain(unique), chain(unique[::-1])
    hull = lower[:-1] + upper[:-1]
    return hull if len(hull) >= 2 else unique[:1] + unique[-1:]


def segments_meet(a, b, c, d):
    """True if the closed segments ``ab`` and ``cd`` share a point other than a common endpoint
    (they cross, touch, overlap, or one passes through an endpoint of the other); exact."""
    a, b, c, d = (tuple(p) for p in (a, b, c, d))
    if {a, b} == {c, d}:
        return True
    o1, o2 = orientation(a, b, c), orientation(a, b, d)
    o3, o4 = orientation(c, d, a), orientation(c, d, b)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True
    for p, (s, t), o in ((c, (a, b), o1), (d, (a, b), o2), (a, (c, d), o3), (b, (c, d), o4)):
        if p not in (s, t) and on_segment(s, t, p, o):
            return True
    return False


def on_segment(a, b, p, turn=None):
    """Is ``p`` on the closed segment ``ab``?  Exact; ``turn`` is ``orientation(a, b, p)`` when
    the caller has it."""
    if (orientation(a, b, p) if turn is None else turn) != 0:
        return False
    return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def in_simple_polygon(ring, p):
    """Is ``p`` in the closed simple polygon ``ring`` (either orientation, convex or not)?  Exact:
    on an edge, or inside by the even-odd rule."""
    p = tuple(Fraction(v) for v in p)
    edges = [(tuple(map(Fraction, a)), tuple(map(Fraction, b))) for a, b in zip(ring, ring[1:] + ring[:1])]
    if any(on_segment(a, b, p) for a, b in edges):
        return True
    inside = False
    for (ax, ay), (bx, by) in edges:
        if (ay > p[1]) != (by > p[1]) and p[0] < ax + (p[1] - ay) * (bx - ax) / (by - ay):
            inside = not inside
    return inside
