"""The greedy baseline of Agarwal & Suri, Theorem 4.1.

Cover P greedily by valid canonical trapezoids, ignoring disjointness (the set cover has
O(K_o log K_o) trapezoids), then make the cover disjoint through its arrangement: cut the plane
by horizontal lines through every vertex (corners and crossings of sides), keep the cells inside
some chosen trapezoid, and merge cells stacked with the same sides where no vertex or horizontal
edge separates them, which gives the trapezoidal decomposition of the arrangement's faces.  Each
cell lies in a valid trapezoid, so the constraint holds on it by (3.1); the result has
O((K_o log K_o)²) pieces, and Ω(K_o²) in the worst case (the theorem's remark).  Cells that own
no point to cover are dropped: they are needed by no one, and counting them would overstate the
partition (``GreedyCover.n_cells`` keeps the arrangement's count).

Like the dynamic program it works in the general-position frame of :mod:`.position` (every point
on a level of its own) and returns its trapezoids in the original frame.
"""

from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import check_cancelled
from ..hints import IsCancelled, Progress
from . import masks as bitmasks
from .canonical import TrapezoidTable, extreme_point
from .constraints import Constraint
from .geometry import Line, Trapezoid, common_shear, vertical
from .separable import point_trapezoid

GREEDY_COVER_LIMIT = 20


@dataclass(frozen=True)
class GreedyCover:
    """Theorem 4.1's partition.

    Attributes
    ----------
    chosen : list of Trapezoid
        The greedy set cover (overlapping), sides at infinity replaced by bounded ones.
    pieces : list of Trapezoid
        Disjoint trapezoids refining it, only those that own a point to cover (cells of the
        arrangement that hold none are left out); a point covered only by degenerate chosen
        trapezoids is a piece of its own (a point-sized trapezoid).  Both in the original frame
        (their ``shear`` is the general-position δ).
    owner : ndarray of int64, shape (n,)
        The piece each point to cover is assigned to (-1 for the others); every piece owns one.
    shear : Fraction
        δ of the general-position frame (:mod:`.position`).
    n_cells : int
        Cells of the disjoint refinement, the empty ones included (the paper's count).
    """

    chosen: list
    pieces: list
    owner: np.ndarray
    shear: object
    n_cells: int = 0


def greedy_cover(
    points: ArrayLike,
    constraint: Constraint,
    must_cover: Optional[NDArray[np.bool_]] = None,
    progress: Optional[Progress] = None,
    is_cancelled: Optional[IsCancelled] = None,
) -> GreedyCover:
    """Theorem 4.1: a greedy set cover by valid canonical trapezoids, made disjoint.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Distinct points.
    constraint : Constraint
        C with the subset property (3.1); witnesses as for :func:`.compliant.compliant_partition`.
    must_cover : ndarray of bool, optional
        The points to cover (default all).

    Returns
    -------
    GreedyCover
    """
    n = len(np.asarray(points).reshape(-1, 2))
    must = np.ones(n, dtype=bool) if must_cover is None else np.asarray(must_cover, dtype=bool)
    lines = constraint.canonical_lines(points)
    points = lines.points
    table = TrapezoidTable.for_constraint(lines, constraint)
    cover = table.cover & bitmasks.pack(must)
    index = np.nonzero(table.valid & cover.any(axis=-1))
    holds, _ = table.holds(constraint, index)
    index = tuple(i[holds] for i in index)
    sets = cover[index]
    positive_height = table.pairs[index[0], 1] > table.pairs[index[0], 0]
    uncovered = bitmasks.pack(must)
    chosen = []
    while uncovered.any():
        check_cancelled(is_cancelled)
        gain = bitmasks.popcount(sets & uncovered)
        best = np.flatnonzero(gain == gain.max())
        pick = best[np.argmax(positive_height[best])]
        pair, left, right = (int(i[pick]) for i in index)
        b, t = table.pairs[pair]
        chosen.append(_bounded(lines.trapezoid(b, t, left, right), points[bitmasks.unpack(sets[pick], n)]))
        uncovered &= ~sets[pick]
        if progress is not None:
            progress(100.0 * (1.0 - bitmasks.popcount(uncovered) / max(1, must.sum())))
    cells = disjoint_refinement(chosen)
    owner = np.full(n, -1, dtype=np.int64)
    pieces: list[Trapezoid] = []
    for cell in cells:
        free = np.flatnonzero((owner < 0) & must)
        inside = free[cell.contains(points[free, 0], points[free, 1])]
        if len(inside):
            owner[inside] = len(pieces)
            pieces.append(cell)
    for i in np.flatnonzero((owner < 0) & must):
        owner[i] = len(pieces)
        pieces.append(point_trapezoid(points[i, 0], points[i, 1]))

    def back(trapezoid):
        return replace(trapezoid, shear=lines.shear.delta)

    return GreedyCover(
        chosen=[back(t) for t in chosen],
        pieces=[back(t) for t in pieces],
        owner=owner,
        shear=lines.shear.delta,
        n_cells=len(cells),
    )


def _bounded(trapezoid, covered):
    """``trapezoid`` with each side at infinity replaced by the parallel to the other side through
    the farthest covered point (or a vertical line when both are at infinity)."""
    left, right = trapezoid.left, trapezoid.right
    if left is None and right is None:
        left, right = vertical(covered[:, 0].min()), vertical(covered[:, 0].max())
    elif left is None:
        left = Line(right.tail, right.head, origin=tuple(covered[extreme_point(right, covered, smallest=True)]))
    elif right is None:
        right = Line(left.tail, left.head, origin=tuple(covered[extreme_point(left, covered, smallest=False)]))
    return Trapezoid(trapezoid.bottom, trapezoid.top, left, right)


def disjoint_refinement(trapezoids):
    """The trapezoidal decomposition of the arrangement of bounded ``trapezoids`` (all in one
    frame), restricted to their union: disjoint trapezoids of that frame, each inside one of them,
    covering every point of positive-height ones.  Exact (rational) geometry."""
    frame = common_shear(trapezoids)
    if frame.delta:
        return [replace(t, shear=frame.delta) for t in disjoint_refinement([t.unsheared() for t in trapezoids])]
    positive = [t for t in trapezoids if t.top > t.bottom]
    sides = []
    for t in positive:
        for side in (t.left, t.right):
            sides.append((side, Fraction(t.bottom), Fraction(t.top)))
    events = {Fraction(t.bottom) for t in positive} | {Fraction(t.top) for t in positive}
    vertices = {}
    for t in positive:
        for corner in t.corners():
            vertices.setdefault(corner[1], set()).add(corner[0])
    for i, (a, a_low, a_high) in enumerate(sides):
        for b, b_low, b_high in sides[i + 1 :]:
            crossing = _crossing_height(a, b)
            if crossing is not None and max(a_low, b_low) <= crossing <= min(a_high, b_high):
                events.add(crossing)
                vertices.setdefault(crossing, set()).add(a.x_at(crossing))
    heights = sorted(events)
    columns = []
    for low, high in zip(heights, heights[1:]):
        middle = (low + high) / 2
        active = [t for t in positive if t.bottom <= low and high <= t.top]
        lines = {}
        for t in active:
            for side in (t.left, t.right):
                lines.setdefault(side.x_at(middle), side)
        order = sorted(lines)
        cells = {}
        for x0, x1 in zip(order, order[1:]):
            if any(t.left.x_at(middle) <= x0 and x1 <= t.right.x_at(middle) for t in active):
                cells[(_key(lines[x0]), _key(lines[x1]))] = (lines[x0], lines[x1])
        columns.append((low, high, cells))
    pieces, open_cells = [], {}
    for low, _, cells in columns:
        blocked = _blocked_boundary(low, positive, vertices)
        still_open = {}
        for key, (left, right) in cells.items():
            started = open_cells.get(key)
            if started is not None and not blocked(left, right):
                still_open[key] = (started[0], left, right)
            else:
                still_open[key] = (low, left, right)
        for key, (start, left, right) in open_cells.items():
            if key not in still_open or still_open[key][0] != start:
                pieces.append(Trapezoid(start, low, left, right))
        open_cells = still_open
    if columns:
        for start, left, right in open_cells.values():
            pieces.append(Trapezoid(start, columns[-1][1], left, right))
    return pieces


def _key(line):
    """A hashable identity of a sloped line: its x at heights 0 and 1."""
    return (line.x_at(0), line.x_at(1))


def _crossing_height(a, b):
    """Height where two non-parallel sloped lines cross, or None."""
    (adx, ady), (bdx, bdy) = a.direction, b.direction
    slope_a, slope_b = adx / ady, bdx / bdy  # dx per unit y
    if slope_a == slope_b:
        return None
    xa0, xb0 = a.x_at(0), b.x_at(0)
    return (xb0 - xa0) / (slope_a - slope_b)


def _blocked_boundary(height, trapezoids, vertices):
    """Whether a cell boundary at ``height`` between two lines is crossed by the decomposition:
    a vertex on it, or a horizontal edge of a trapezoid along it."""
    xs = vertices.get(height, set())
    edges = [(t.left.x_at(height), t.right.x_at(height)) for t in trapezoids if height in (t.bottom, t.top)]

    def blocked(left, right):
        x0, x1 = left.x_at(height), right.x_at(height)
        if any(x0 <= x <= x1 for x in xs):
            return True
        return any(e0 < x1 and x0 < e1 for e0, e1 in edges)

    return blocked
