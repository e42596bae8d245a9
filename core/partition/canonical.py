"""Canonical lines L(P), canonical trapezoids and Lemma 3.1's canonicalization (Section 3).

The canonical lines of a point set P are the horizontal lines through its points and the lines
through two of its points; a trapezoid is canonical when all its edges lie on canonical lines.
Lemma 3.1: any trapezoidal partition with k trapezoids becomes a canonical one with at most 4k,
each inside the trapezoid it came from, so that a constraint with the subset property (3.1)
still holds (:func:`canonicalize`).

The dynamic program (Section 6) names a canonical trapezoid ``Δ(b, t, L, R)`` by its bottom and top
levels (indices into the sorted distinct heights of P) and its left and right sloped lines; all
the geometry it needs is the left-to-right order of the lines and points at each level, computed
here once in exact arithmetic (:class:`CanonicalLines`, :class:`TrapezoidTable`).

Departure (general position, :mod:`.position`): the lines and trapezoids of the engine are those of
the sheared set ``P' = {(x, y + δ x)}``, in which every point has a level of its own; sides are
tested against the original coordinates (a shear keeps every side), levels by the exact sheared
height.  ``canonical_lines(points, Shear())`` gives the paper's unsheared family.
"""

import bisect
from collections.abc import Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from . import masks as bitmasks
from .geometry import Line, Shear, Trapezoid, common_shear, convex_hull
from .position import general_position

# Witness points whose sides are computed per vectorized batch.
_WITNESSES_PER_BATCH = 1 << 15
_EPS = np.finfo(np.float64).eps


@dataclass(frozen=True)
class CanonicalLines:
    """The canonical lines of a point set in its working frame, and their order at each level.

    Line ids: 0 is the line at infinity on the left, ``1..k`` are the sloped canonical lines and
    ``k + 1`` the line at infinity on the right; the sentinels bound the containing trapezoid.

    Attributes
    ----------
    original : ndarray of float64, shape (n, 2)
        The points as given.
    shear : Shear
        The map from the original frame to the working frame.
    points : ndarray of object, shape (n, 2)
        The points in the working frame (Fractions).
    levels : ndarray of object, shape (m,)
        The distinct heights of the points in the working frame, increasing: the horizontal
        canonical lines (``m = n`` in general position).
    point_level : ndarray of int64, shape (n,)
    sloped : list of Line
        The k sloped canonical lines of the working frame, directed upwards, each through the
        lowest and the highest of the points on it (collinear points give one line).
    rank : ndarray of int64, shape (m, k + 2)
        ``rank[j, l]`` orders line ``l`` at level ``j`` among the lines and the points there
        (equal ranks: same x); -1 and a large value for the sentinels.
    point_rank : ndarray of int64, shape (n,)
        Each point's rank at its own level, comparable with ``rank``.
    """

    original: np.ndarray
    shear: Shear
    points: np.ndarray
    levels: np.ndarray
    point_level: np.ndarray
    sloped: list
    rank: np.ndarray
    point_rank: np.ndarray

    @property
    def n_lines(self):
        """Line ids, sentinels included."""
        return len(self.sloped) + 2

    def line(self, line_id):
        """The Line of a line id in the working frame, None for a sentinel."""
        return self.sloped[line_id - 1] if 1 <= line_id <= len(self.sloped) else None

    def original_line(self, line_id):
        """The same line in the original frame (through the original points)."""
        return self.shear.line_back(self.sloped[line_id - 1])

    def trapezoid(self, bottom, top, left, right):
        """The Trapezoid Δ(bottom, top, left, right) (level indices and line ids), working frame."""
        return Trapezoid(self.levels[bottom], self.levels[top], self.line(left), self.line(right))

    def level_range(self, x, y):
        """For points ``(x, y)`` of the original frame: the index of the highest level at or
        below each, and of the lowest level at or above it (-1 below every level, m above); exact.

        Float heights decide wherever they are farther from the nearest levels than their rounding
        error; the others are compared as Fractions.
        """
        x, y = np.asarray(x).ravel(), np.asarray(y).ravel()
        delta = float(self.shear.delta)
        fx, fy = x.astype(np.float64), y.astype(np.float64)
        height = fy + delta * fx
        level = np.array([float(v) for v in self.levels])
        lowest = np.searchsorted(level, height, side="right") - 1
        highest = np.searchsorted(level, height, side="left")
        margin = 4 * _EPS * (np.abs(fy) + delta * np.abs(fx) + 2 * np.abs(height)) + 1e-300
        last = len(level) - 1
        unsure = (np.abs(height - level[np.clip(lowest, 0, last)]) <= margin) | (
            np.abs(height - level[np.clip(highest, 0, last)]) <= margin
        )
        if unsure.any():
            levels = list(self.levels)
            exact = self.shear.heights(x[unsure], y[unsure])
            lowest[unsure] = [bisect.bisect_right(levels, h) - 1 for h in exact]
            highest[unsure] = [bisect.bisect_left(levels, h) for h in exact]
        return lowest.astype(np.int64), highest.astype(np.int64)


def canonical_lines(points: ArrayLike, shear: Optional[Shear] = None) -> CanonicalLines:
    """The canonical lines L(P') of distinct points ``points`` (n x 2) in the working frame.

    Parameters
    ----------
    points : array_like, shape (n, 2)
    shear : Shear, optional
        The working frame; default :func:`.position.general_position` of the points.

    Collinear points give one line.  Exact: orders come from rational x-coordinates.
    """
    original = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    shear = general_position(original) if shear is None else shear
    work = shear.apply(original)
    n = len(original)
    levels = np.array(sorted(set(work[:, 1])), dtype=object)
    position = {v: j for j, v in enumerate(levels)}
    point_level = np.array([position[v] for v in work[:, 1]], dtype=np.int64)
    sloped: list[Line] = []
    seen: set[tuple[int, int]] = set()
    for i in range(n):
        for j in range(i + 1, n):
            if point_level[i] == point_level[j] or (i, j) in seen:
                continue
            through = Line(tuple(original[i]), tuple(original[j]))
            on = np.flatnonzero(through.side(original[:, 0], original[:, 1]) == 0)
            seen.update((int(a), int(b)) for a in on for b in on if a < b)
            ordered = sorted(on, key=lambda k: point_level[k])
            sloped.append(Line(tuple(work[ordered[0]]), tuple(work[ordered[-1]])))
    m, k = len(levels), len(sloped)
    rank = np.empty((m, k + 2), dtype=np.int64)
    point_rank = np.empty(n, dtype=np.int64)
    for j, y in enumerate(levels):
        at_level = np.flatnonzero(point_level == j)
        xs = [line.x_at(y) for line in sloped] + [work[i, 0] for i in at_level]
        order = sorted(set(xs))
        rank_of = {x: r for r, x in enumerate(order)}
        rank[j, 1 : k + 1] = [rank_of[x] for x in xs[:k]]
        rank[j, 0], rank[j, k + 1] = -1, len(order)
        point_rank[at_level] = [rank_of[x] for x in xs[k:]]
    return CanonicalLines(original, shear, work, levels, point_level, sloped, rank, point_rank)


class TrapezoidTable:
    """Every canonical trapezoid Δ(b, t, L, R) with the points of P and the witnesses it covers.

    Level pairs ``b <= t`` are numbered in order of height then bottom (``pair_index``); arrays
    are indexed ``[pair, left, right]``.

    Attributes
    ----------
    pairs : ndarray of int64, shape (p, 2)
    pair_index : ndarray of int64, shape (m, m)
        -1 where ``b > t``.
    valid : ndarray of bool, shape (p, n_lines, n_lines)
        The 4-tuple is a trapezoid: left on or left of right at both levels.
    cover : ndarray of uint8, shape (p, n_lines, n_lines, bytes)
        Packed masks of the points of P in the closed trapezoid.
    witness : ndarray of uint8, shape (p, n_lines, n_lines, bytes), or None
        Packed masks of the constraint's witnesses in it (``cover`` when they are P itself; None
        with ``occupancy``).
    occupied : ndarray of bool, shape (p, n_lines, n_lines), or None
        With ``occupancy``: whether the trapezoid covers any witness.
    """

    def __init__(self, lines, witnesses=None, occupancy=False):
        self.lines = lines
        m = len(lines.levels)
        self.pairs = np.array(
            sorted(((b, t) for b in range(m) for t in range(b, m)), key=lambda bt: (bt[1] - bt[0], bt[0])),
            dtype=np.int64,
        ).reshape(-1, 2)
        self.pair_index = np.full((m, m), -1, dtype=np.int64)
        self.pair_index[self.pairs[:, 0], self.pairs[:, 1]] = np.arange(len(self.pairs))
        rank = lines.rank
        bottom, top = rank[self.pairs[:, 0]], rank[self.pairs[:, 1]]
        self.valid = (bottom[:, :, None] <= bottom[:, None, :]) & (top[:, :, None] <= top[:, None, :])
        self.cover = self._masks(*self._point_sides())
        self.witness, self.occupied = self.cover, None
        if witnesses is not None:
            witnesses = np.asarray(witnesses).reshape(-1, 2)
            if occupancy:
                self.witness, self.occupied = None, self._occupancy(witnesses)
            else:
                lowest, highest = lines.level_range(witnesses[:, 0], witnesses[:, 1])
                self.witness = self._masks(*self._sides(witnesses[:, 0], witnesses[:, 1]), lowest, highest)

    @classmethod
    def for_constraint(cls, lines, constraint):
        """The table a constraint needs: its witness masks, or their mere occupancy for a
        constraint that only forbids witnesses (:attr:`.constraints.Constraint.forbids_witnesses`)."""
        witnesses = np.asarray(constraint.witnesses)
        same = witnesses.dtype.kind == "f" and np.array_equal(witnesses.reshape(-1, 2), lines.original)
        if same:
            return cls(lines)
        return cls(lines, witnesses, occupancy=constraint.forbids_witnesses)

    def holds(self, constraint, index):
        """C at the states ``index`` (a tuple of index arrays), and how many distinct witness
        subsets the constraint decided."""
        if self.occupied is not None:
            return ~self.occupied[index], 0
        return self._per_subset(constraint.holds, index)

    def needs_piece(self, constraint, index):
        """Whether the states ``index`` hold part of the region a :attr:`~.constraints.Constraint.covers_area`
        constraint must cover (:meth:`~.constraints.Constraint.needs_piece`); False for the others."""
        if not constraint.covers_area:
            return np.zeros(len(index[0]), dtype=bool)
        return self._per_subset(constraint.needs_piece, index)[0]

    def _per_subset(self, decide, index):
        """``decide`` on each distinct witness mask of the states ``index``, spread back to them."""
        unique, inverse = np.unique(self.witness[index], axis=0, return_inverse=True)
        return decide(unique)[inverse.ravel()], len(unique)

    def _point_sides(self):
        lines = self.lines
        ranks = lines.rank[lines.point_level]
        right_of = ranks <= lines.point_rank[:, None]
        left_of = ranks >= lines.point_rank[:, None]
        return right_of, left_of, lines.point_level, lines.point_level

    def _sides(self, x, y):
        """Which points of the original frame are on or right of (``right_of``) and on or left of
        (``left_of``) each line id; a shear keeps sides, so the original lines decide."""
        n_lines = self.lines.n_lines
        right_of = np.zeros((len(x), n_lines), dtype=bool)
        left_of = np.zeros((len(x), n_lines), dtype=bool)
        right_of[:, 0] = left_of[:, -1] = True
        for line_id in range(1, n_lines - 1):
            side = self.lines.original_line(line_id).side(x, y)
            right_of[:, line_id] = side <= 0
            left_of[:, line_id] = side >= 0
        return right_of, left_of

    def _masks(self, right_of, left_of, lowest, highest):
        """Packed masks of the points with the given sides, inside slab [b, t] exactly when
        ``b <= lowest`` and ``highest <= t`` (the levels at or below and at or above them)."""
        m, n_lines = len(self.lines.levels), self.lines.n_lines
        count = len(right_of)
        masks = np.zeros((len(self.pairs), n_lines, n_lines, bitmasks.n_bytes(count)), dtype=np.uint8)
        in_range = (lowest >= 0) & (highest < m)
        for b in range(m):
            accumulated = np.zeros((n_lines, n_lines, masks.shape[-1]), dtype=np.uint8)
            for t in range(b, m):
                for q in np.flatnonzero(in_range & (highest == t) & (lowest >= b)):
                    inside = right_of[q][:, None] & left_of[q][None, :]
                    accumulated[:, :, q >> 3] |= inside.astype(np.uint8) << np.uint8(q & 7)
                masks[self.pair_index[b, t]] = accumulated
        return masks

    def _occupancy(self, witnesses):
        """Whether each trapezoid covers a witness, without a mask per witness: only witnesses in
        the slab of the levels can be covered, and witnesses between the same two levels with the
        same sides of every line (one cell of the arrangement of canonical lines) are covered by
        the same trapezoids, so one per cell decides.  Memory O(states), not O(states x witnesses)."""
        m, n_lines = len(self.lines.levels), self.lines.n_lines
        lowest, highest = self.lines.level_range(witnesses[:, 0], witnesses[:, 1])
        keep = (lowest >= 0) & (highest < m)
        witnesses, lowest, highest = witnesses[keep], lowest[keep], highest[keep]
        slab = lowest * (m + 1) + highest
        hit = {}
        for start in range(0, len(witnesses), _WITNESSES_PER_BATCH):
            stop = start + _WITNESSES_PER_BATCH
            right_of, left_of = self._sides(witnesses[start:stop, 0], witnesses[start:stop, 1])
            for key in np.unique(slab[start:stop]):
                rows = slab[start:stop] == key
                cells = np.unique(np.concatenate([right_of[rows], left_of[rows]], axis=1), axis=0)
                covered = (cells[:, :n_lines].T.astype(np.float32) @ cells[:, n_lines:].astype(np.float32)) > 0
                hit[int(key)] = hit[int(key)] | covered if int(key) in hit else covered
        occupied = np.zeros((len(self.pairs), n_lines, n_lines), dtype=bool)
        for b in range(m):
            accumulated = np.zeros((n_lines, n_lines), dtype=bool)
            for t in range(b, m):
                for low in range(b, t + 1):
                    covered = hit.get(low * (m + 1) + t)
                    if covered is not None:
                        accumulated |= covered
                occupied[self.pair_index[b, t]] = accumulated
        return occupied


def canonicalize(points: ArrayLike, trapezoids: Sequence[Trapezoid]) -> list[list[Trapezoid]]:
    """Lemma 3.1: each trapezoid of a partition of ``points`` as at most four canonical ones.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        The point set P (distinct points, not all on one horizontal line).
    trapezoids : sequence of Trapezoid
        A trapezoidal partition of P (any trapezoids: bounded, or with sides at infinity), all in
        one frame (the paper's, or one sheared frame).

    Returns
    -------
    list of list of Trapezoid
        For each input trapezoid Δ, at most four canonical trapezoids (of the same frame) inside Δ,
        with pairwise disjoint interiors, that together cover the points of P in Δ (none for an
        empty Δ).  Ties (several points on an edge, collinear points, whole rows at one height)
        are broken as the proof allows: any extreme point will do.

    Notes
    -----
    The proof's construction: if the hull of ``P ∩ Δ`` is itself a trapezoid, return it;
    otherwise (i) shrink Δ until each edge meets a point (``p_t, p_b, p_ℓ, p_r``), (ii) cut along
    ``p_t p_b``, (iii) cut each half by the horizontal line through ``p_ℓ`` (resp. ``p_r``) and
    (iv) rotate each quarter's outer side about ``p_ℓ`` (resp. ``p_r``) until it meets a point.
    Quarters that cover no point are discarded.
    """
    frame = common_shear(trapezoids)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    work = frame.apply(points) if frame.delta else points
    result = []
    for trapezoid in trapezoids:
        trapezoid = trapezoid.unsheared()
        pieces = _canonical_pieces(work, trapezoid, work[trapezoid.contains(work[:, 0], work[:, 1])])
        result.append([replace(piece, shear=frame.delta) for piece in pieces] if frame.delta else pieces)
    return result


def _canonical_pieces(points, trapezoid, inside):
    if not len(inside):
        return []
    hull_piece = _hull_as_trapezoid(points, inside)
    if hull_piece is not None:
        return [hull_piece]
    ys = inside[:, 1]
    top = tuple(inside[np.argmax(ys)])
    bottom = tuple(inside[np.argmin(ys)])
    diagonal = Line(bottom, top)
    left_point = tuple(inside[extreme_point(trapezoid.left, inside, smallest=True)])
    right_point = tuple(inside[extreme_point(trapezoid.right, inside, smallest=False)])
    x, y = inside[:, 0], inside[:, 1]
    on_diagonal = diagonal.side(x, y)
    left_half, right_half = on_diagonal >= 0, on_diagonal <= 0
    pieces = []
    for half, pivot, is_left in ((left_half, left_point, True), (right_half, right_point, False)):
        for upper in (True, False):
            quarter = inside[half & ((y >= pivot[1]) if upper else (y <= pivot[1]))]
            if not len(quarter):
                continue
            side = _rotated_side(points, quarter, pivot, upper, is_left, diagonal)
            low, high = (pivot[1], top[1]) if upper else (bottom[1], pivot[1])
            left, right = (side, diagonal) if is_left else (diagonal, side)
            pieces.append(Trapezoid(low, high, left, right))
    return pieces


def extreme_point(side, inside, smallest):
    """Index of the point of ``inside`` met first when ``side`` is translated towards it: the
    smallest (or largest) horizontal offset from the side; a side at infinity is translated as a
    vertical line.  Exact."""
    if side is None:
        offsets = [Fraction(px) for px in inside[:, 0]]
    else:
        offsets = [Fraction(px) - side.x_at(py) for px, py in inside]
    chosen = min(offsets) if smallest else max(offsets)
    return offsets.index(chosen)


def _rotated_side(points, quarter, pivot, upper, is_left, diagonal):
    """Step (iv): the line through ``pivot`` and a point of ``quarter`` with all of ``quarter``
    on its inner side: the side rotated about ``pivot`` until it meets a point."""
    beyond = [tuple(p) for p in quarter if (p[1] > pivot[1] if upper else p[1] < pivot[1])]
    if not beyond:
        # A quarter of zero height: any canonical line through the pivot bounds it.
        other = next(tuple(p) for p in points if p[1] != pivot[1])
        return Line(*sorted([pivot, other], key=lambda p: p[1]))
    qx = np.array([p[0] for p in quarter])
    qy = np.array([p[1] for p in quarter])
    best = beyond[0]
    for candidate in beyond[1:]:
        line = _upward(pivot, best)
        outside = line.side(np.array([candidate[0]]), np.array([candidate[1]]))[0]
        if (outside > 0) if is_left else (outside < 0):
            best = candidate
    line = _upward(pivot, best)
    sides = line.side(qx, qy)
    assert np.all(sides <= 0) if is_left else np.all(sides >= 0)
    return line


def _upward(a, b):
    return Line(a, b) if a[1] < b[1] else Line(b, a)


def _hull_as_trapezoid(points, inside):
    """The hull of ``inside`` as a canonical trapezoid when it is one (every hull vertex on the
    lowest or the highest level), else None."""
    ys = inside[:, 1]
    low, high = ys.min(), ys.max()
    bottom = inside[ys == low]
    top = inside[ys == high]
    hull = inside[convex_hull([tuple(p) for p in inside])]
    if not np.all((hull[:, 1] == low) | (hull[:, 1] == high)):
        return None
    corners = [
        tuple(bottom[np.argmin(bottom[:, 0])]),
        tuple(bottom[np.argmax(bottom[:, 0])]),
        tuple(top[np.argmin(top[:, 0])]),
        tuple(top[np.argmax(top[:, 0])]),
    ]
    if low == high:
        other = next(tuple(p) for p in points if p[1] != low)
        left, right = _upward(corners[0], other), _upward(corners[1], other)
        return Trapezoid(low, high, left, right)
    return Trapezoid(low, high, Line(corners[0], corners[2]), Line(corners[1], corners[3]))
