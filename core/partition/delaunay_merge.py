"""A red/blue partition for large point sets: merged Delaunay triangles (no approximation factor).

Theorem 6.4's dynamic program grows as n^8 and the greedy cover of Theorem 4.1 as n^6, so neither
reaches a real point layer.  This method keeps the guarantees that matter (disjoint triangles,
every blue point covered, no red point inside, checked independently by :mod:`.checks`) and
scales as O(n log n) plus the merging:

1. the Delaunay triangulation of all points (Qhull, in centred scaled coordinates) is a
   partition of their hull into triangles whose only points are their corners, so a triangle
   with three blue corners (an *all-blue* triangle) holds no red point;
2. adjacent pieces, starting from the all-blue triangles, are merged greedily while their union
   stays convex with at most four corners (collinear boundary points are no corners): each piece
   is a triangle or a convex quadrilateral, written as one or two triangles whose corners are
   input points, so containment and disjointness are exact (orientation tests in rational
   arithmetic where floats cannot decide);
3. a blue point on no all-blue triangle gets a *filler* inside one Delaunay triangle around it: a
   triangle on the blue edge to a blue neighbour that is also left over, else a small triangle at
   the point.  Fillers keep to their own part of the host triangle (away from its red corners and
   from each other), so they too are disjoint and red-free.

Points that are all on one line are written as thin quadrilaterals around the runs of blue
points between red ones.  There is no bound in terms of the optimum K_o: the pieces never leave
the triangulation's all-blue region, so a cluster whose hull has many corners takes several
pieces where a trapezoid reaching into the mixed triangles would take one (the bench measures
the ratio to the exact partition).
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import Delaunay, QhullError

from ..errors import InputError, check_cancelled
from ..hints import IsCancelled
from .geometry import Line, orientation
from .outlines import MARGIN, LocalFrame
from .predicates import orientation_signs

# Corners a merged piece may have: a quadrilateral is two triangles.
MAX_CORNERS = 4
# Barycentric weights of the fillers' corners in their host triangle: an edge filler's apex
# (3/8, 3/8, 1/4) keeps the opposite corner's weight at most 1/4, a point filler's corners keep
# its own weight at least 1/2, so fillers for different points of one host never meet.
_EDGE_APEX = (0.375, 0.375, 0.25)
_POINT_CORNERS = ((0.5, 0.375, 0.125), (0.5, 0.125, 0.375))


@dataclass(frozen=True)
class DelaunayMerge:
    """The merged pieces.

    Attributes
    ----------
    pieces : list of ndarray, shape (k, 2)
        Each piece's corners (3 or 4, counter-clockwise, world coordinates).
    triangles : ndarray of float64, shape (m, 3, 2)
    triangle_piece : ndarray of int64, shape (m,)
    n_fillers : int
        Pieces that are fillers (step 3) or thin quadrilaterals of collinear points.
    n_blue_triangles : int
        All-blue Delaunay triangles before merging.
    """

    pieces: list
    triangles: np.ndarray
    triangle_piece: np.ndarray
    n_fillers: int
    n_blue_triangles: int


def delaunay_merge(
    red: NDArray[np.float64],
    blue: NDArray[np.float64],
    frame: LocalFrame,
    tolerance: float,
    is_cancelled: Optional[IsCancelled] = None,
) -> DelaunayMerge:
    """Disjoint triangles covering ``blue`` and no point of ``red`` by merged Delaunay triangles.

    Parameters
    ----------
    red, blue : ndarray of float64, shape (r, 2), (b, 2)
        Distinct points, none at the same place in both.
    frame : LocalFrame
        The centred scaled coordinates the triangulation runs in.
    tolerance : float
        The independent check's τ (world units).
    is_cancelled : callable() -> bool, optional

    Returns
    -------
    DelaunayMerge

    Raises
    ------
    InputError
        When Qhull leaves a point out of the triangulation (points closer than it resolves) or
        cannot triangulate nearly collinear points.
    """
    points = np.concatenate([blue, red])
    is_blue = np.arange(len(points)) < len(blue)
    if len(points) < 3 or _collinear(points):
        return _collinear_runs(points, is_blue, frame)
    try:
        qhull = Delaunay(frame.local(points))
    except QhullError as error:
        raise InputError(
            "the points are too close to one line for a triangulation; use the exact method on a subset, or check "
            f"the coordinates ({str(error).splitlines()[0]})"
        ) from None
    if len(qhull.coplanar):
        x, y = points[qhull.coplanar[0, 0]]
        raise InputError(
            f"the point ({x:.17g}, {y:.17g}) is closer to another one than the triangulation resolves; merge or "
            "remove near-duplicate points"
        )
    simplices = qhull.simplices.astype(np.int64)
    turn = orientation_signs(*(points[simplices[:, k]] for k in range(3)))
    simplices[turn < 0] = simplices[turn < 0][:, [0, 2, 1]]
    usable = turn != 0
    # A flat simplex may hide a point on its neighbours' edge: those neighbours are not used.
    usable &= ~np.isin(np.arange(len(simplices)), qhull.neighbors[~usable].ravel())
    all_blue = usable & is_blue[simplices].all(axis=1)
    merger = _Merger(points, simplices, qhull.neighbors, all_blue)
    merger.run(is_cancelled)
    pieces = [points[corners] for corners in merger.corners()]
    covered = np.zeros(len(points), dtype=bool)
    covered[simplices[all_blue].ravel()] = True
    fillers = _fillers(points, simplices, usable, is_blue & ~covered, frame)
    pieces += fillers
    triangles, triangle_piece = _fans(pieces)
    return DelaunayMerge(pieces, triangles, triangle_piece, len(fillers), int(all_blue.sum()))


def _collinear(points):
    """Exactly on one line (or a single place)?"""
    far = int(np.argmax(np.abs(points - points[0]).sum(axis=1)))
    if far == 0:
        return True
    return not Line(tuple(points[0]), tuple(points[far])).side(points[:, 0], points[:, 1]).any()


def _collinear_runs(points, is_blue, frame):
    """Points on one line: a thin quadrilateral around each run of consecutive blue points, as
    wide as a quarter of the gap to the next red point along the line (at most ``MARGIN``)."""
    order = np.lexsort((points[:, 1], points[:, 0]))
    local = frame.local(points[order])
    blue = is_blue[order]
    direction = local[-1] - local[0]
    length = np.hypot(*direction)
    direction = direction / length if length > 0 else np.array([1.0, 0.0])
    normal = np.array([-direction[1], direction[0]])
    along = local @ direction
    pieces = []
    starts = np.flatnonzero(blue & ~np.concatenate([[False], blue[:-1]]))
    stops = np.flatnonzero(blue & ~np.concatenate([blue[1:], [False]]))
    for start, stop in zip(starts, stops):
        gaps = [along[start] - along[start - 1]] if start > 0 else []
        gaps += [along[stop + 1] - along[stop]] if stop + 1 < len(along) else []
        h = min([MARGIN] + [g / 4 for g in gaps])
        a, b = local[start] - h * direction, local[stop] + h * direction
        pieces.append(frame.world(np.array([a - h * normal, b - h * normal, b + h * normal, a + h * normal])))
    triangles, triangle_piece = _fans(pieces)
    return DelaunayMerge(pieces, triangles, triangle_piece, len(pieces), 0)


class _Merger:
    """Greedy merging of adjacent convex pieces (cycles of point ids, counter-clockwise) while the
    union stays convex with at most ``MAX_CORNERS`` corners."""

    def __init__(self, points, simplices, neighbours, all_blue):
        self.xy = [tuple(map(float, p)) for p in points]
        chosen = np.flatnonzero(all_blue)
        self.cycle = {int(t): list(map(int, simplices[t])) for t in chosen}
        self.corner = {int(t): [True, True, True] for t in chosen}
        self.parent = {int(t): int(t) for t in chosen}
        pairs = [(int(t), int(u)) for t in chosen for u in neighbours[t] if u > t and all_blue[u]]
        self.pairs = pairs

    def find(self, t):
        while self.parent[t] != t:
            self.parent[t] = self.parent[self.parent[t]]
            t = self.parent[t]
        return t

    def run(self, is_cancelled):
        merged = True
        while merged:
            merged = False
            for t, u in self.pairs:
                check_cancelled(is_cancelled)
                p, q = self.find(t), self.find(u)
                if p != q and self._merge(p, q):
                    merged = True

    def corners(self):
        return [[v for v, c in zip(self.cycle[p], self.corner[p]) if c] for p in self.cycle]

    def _merge(self, p, q):
        """Merge piece ``q`` into ``p`` if their union is convex with few enough corners."""
        P, Q = self.cycle[p], self.cycle[q]
        shared = set(P) & set(Q)
        if len(shared) < 2:
            return False
        run = _run(P, shared)
        if run is None:
            return False
        start, length = run
        first, last = P[start], P[(start + length - 1) % len(P)]
        q_first, q_last = Q.index(first), Q.index(last)
        if (q_first - q_last) % len(Q) != length - 1:
            return False
        # P from `last` round to `first`, then Q strictly between `first` and `last`.
        p_part = [(start + length - 1 + i) % len(P) for i in range(len(P) - length + 2)]
        q_part = [(q_first + i) % len(Q) for i in range(1, (q_last - q_first) % len(Q))]
        cycle = [P[i] for i in p_part] + [Q[i] for i in q_part]
        corner = [self.corner[p][i] for i in p_part] + [self.corner[q][i] for i in q_part]
        for position in (0, len(p_part) - 1):
            turn = orientation(
                self.xy[cycle[position - 1]], self.xy[cycle[position]], self.xy[cycle[(position + 1) % len(cycle)]]
            )
            if turn < 0:
                return False
            corner[position] = turn > 0
        if sum(corner) > MAX_CORNERS:
            return False
        self.cycle[p], self.corner[p] = cycle, corner
        del self.cycle[q], self.corner[q]
        self.parent[q] = p
        return True


def _run(cycle, shared):
    """``(start, length)`` of the one contiguous run of ``shared`` ids in ``cycle``, or None."""
    inside = [v in shared for v in cycle]
    starts = [i for i in range(len(cycle)) if inside[i] and not inside[i - 1]]
    if len(starts) != 1:
        return None
    return starts[0], len(shared)


def _fillers(points, simplices, usable, left_over, frame):
    """Filler triangles (world corners) for the ``left_over`` blue points (step 3); their blue
    corners are the input points themselves, so the points are covered exactly."""
    incident = {}
    for t in np.flatnonzero(usable):
        for v in simplices[t]:
            incident.setdefault(int(v), []).append(int(t))
    local = frame.local(points)
    pending = set(np.flatnonzero(left_over).tolist())
    fillers = []
    for v in sorted(pending):
        if v not in pending:
            continue
        pending.discard(v)
        hosts = incident.get(v, [])
        if not hosts:
            x, y = points[v]
            raise InputError(
                f"the blue point ({x:.17g}, {y:.17g}) is on no triangle of the triangulation; check for "
                "near-duplicate or nearly collinear points around it"
            )
        partner = next(((t, int(w)) for t in hosts for w in simplices[t] if int(w) in pending), None)
        if partner is not None:
            host, w = partner
            pending.discard(w)
            corners = [c for c in simplices[host] if c not in (v, w)]
            weights = np.array([_EDGE_APEX])
            apex = weights @ local[[v, w, corners[0]]]
            fillers.append(np.vstack([points[[v, w]], frame.world(apex)]))
        else:
            host = hosts[0]
            others = [int(c) for c in simplices[host] if c != v]
            ring = local[[v] + others]
            corners = np.array(_POINT_CORNERS) @ ring
            fillers.append(np.vstack([points[[v]], frame.world(corners)]))
    return [_counter_clockwise(f) for f in fillers]


def _counter_clockwise(corners):
    a, b, c = corners
    turn = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return corners if turn > 0 else corners[[0, 2, 1]]


def _fans(pieces):
    """Each convex piece (3 or 4 corners) as one or two triangles, and their piece ids."""
    triangles, triangle_piece = [], []
    for k, corners in enumerate(pieces):
        for i in range(1, len(corners) - 1):
            triangles.append(corners[[0, i, i + 1]])
            triangle_piece.append(k)
    return np.array(triangles, dtype=np.float64).reshape(-1, 3, 2), np.array(triangle_piece, dtype=np.int64)
