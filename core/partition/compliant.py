"""The optimal compliant partition: the dynamic program of Agarwal & Suri, Section 6 (Theorem 6.2).

A compliant partition is canonical and recursively separable with canonical separating lines;
by Lemmas 3.1 and 5.1 (Theorem 6.1) the best one has O(K_o log K_o) trapezoids, K_o the size of an
optimal partition of any kind.  The program computes, for every canonical trapezoid
Δ = Δ(b, t, L, R) that contains points,

    σ(Δ) = 0                              if Δ covers no point of P,
    σ(Δ) = 1                              if C(Δ) = 1,
    σ(Δ) = min( min_u  σ(b, u, L, R) + σ(u + 1, t, L, R),
                min_ℓ  σ(b, t, L, ℓ) + σ(b, t, ℓ, R) )    otherwise,

where ``u`` runs over the levels with ``b <= u < t`` and ℓ over the sloped canonical lines that meet
both the bottom and the top edge of Δ (other than L and R); the answer is σ of the containing
trapezoid.  The partition itself is rebuilt from the table as a :class:`~.separable.Split` tree.

The paper's halves Δ ∩ ℓ⁺ and Δ ∩ ℓ⁻ of a horizontal split share ℓ.  For a point set the
program instead gives the level ``u`` (and its one point) to the lower part and starts the upper
one at the next level, ``u + 1``: the open strip between holds no point of P, and red points in
it need not be kept out of a piece.  A constraint whose pieces must cover a region
(:attr:`~.constraints.Constraint.covers_area`: Section 7's triangles) needs the paper's tiling,
so there the parts are ``(b, u)`` and ``(u, t)`` with ``b < u < t``, a trapezoid needs a piece
exactly where it holds part of that region, and the pieces together cover all of it.  Such a
cover always exists (cut at every level, then each strip along the triangles' edges in their
left-to-right order).  Its σ is the size of the optimal compliant *cover of the triangles*, which
is not ordered with the paper's σ of their vertices in general (smaller on the tests' strip
instance, 2 against 3); Theorem 7.4's O(K_o log K_o) is proven for that partition plus Lemma 7.3's
supplement, not for this cover; the terrain of Theorem 7.4 is :mod:`.flat_terrain`'s.

Departures from the text, all of which keep σ the paper's quantity or smaller (for point constraints):

- general position (:mod:`.position`): the program runs on the sheared set ``(x, y + δ x)``, in
  which no two points and no point and red witness share a level, so that every point has a
  zero-height trapezoid of its own and a partition always exists (without it a point with a red
  point on its own row could not be isolated: a split by ℓ never yields the piece (ℓ, ℓ)); the
  constraint is evaluated on the original coordinates (the covered subsets are the same), and the
  partition is mapped back, where its top and bottom edges have slope -δ;
- the containing trapezoid is the slab between the lowest and highest levels bounded by lines at
  infinity (the unbounded T the proof of Lemma 5.1 starts from), so no bounded canonical T is needed;
- an empty trapezoid costs 0, not 1 (it needs no piece): one that covers no point of P, or for
  a constraint that covers area, one that holds none of the region;
- among partitions of the same size the program prefers fewer zero-height pieces (a secondary
  key), which only chooses between optima.

Vectorization: for one pair of levels every (L, R) is handled at once; the sloped minimum runs in
increasing order of the trapezoids' width (the sum of the rank gaps between R and L at both
levels), which strictly drops from a trapezoid to both its parts, as one array minimum over all
candidate lines per width.  Constraints are evaluated once per distinct covered subset.
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError, InternalError, check_cancelled
from ..hints import IsCancelled, Progress
from .canonical import TrapezoidTable
from .constraints import Constraint
from .geometry import horizontal
from .separable import split, tree_back

# Cost of a piece is SIZE_WEIGHT + (1 if it has zero height): the size is cost // SIZE_WEIGHT.
SIZE_WEIGHT = 1 << 12
INFEASIBLE = np.int64(1) << 40


@dataclass(frozen=True)
class CompliantPartition:
    """An optimal compliant partition.

    Attributes
    ----------
    tree : Split, Trapezoid or None
        The partition as a recursively separable tree; its leaves are the trapezoids, in the
        original frame (their ``shear`` is the general-position δ).
    size : int
        σ(P, T): the number of trapezoids.
    zero_height : int
        How many of them have zero height (segments or points).
    n_states : int
        Canonical trapezoids in the table (valid 6-tuples).
    n_constraint_checks : int
        Distinct covered subsets the constraint decided (0 for a constraint that only forbids
        witnesses: the table's occupancy decides it).
    shear : Fraction
        δ of the general-position frame (:mod:`.position`).
    """

    tree: object
    size: int
    zero_height: int
    n_states: int
    n_constraint_checks: int
    shear: object


def compliant_partition(
    points: ArrayLike,
    constraint: Constraint,
    progress: Optional[Progress] = None,
    is_cancelled: Optional[IsCancelled] = None,
) -> CompliantPartition:
    """Theorem 6.2: an optimal compliant partition of ``points`` respecting ``constraint``.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        The point set P to cover: distinct points, in any units, in any position (rows of a grid,
        collinear points).
    constraint : Constraint
        C, with the subset property (3.1).  Its witnesses are ``points`` themselves when they are
        equal, else any points (e.g. red points, :class:`~.constraints.Bichromatic`).
    progress : callable(float), optional
        Receives percentages.
    is_cancelled : callable() -> bool, optional
        Polled once per pair of levels; True raises :class:`~..errors.Cancelled`.

    Returns
    -------
    CompliantPartition
        For a point constraint every point of P is routed by the tree to a piece that covers it.
        For one that covers area (:class:`~.constraints.HorizontalTriangles`) the pieces cover
        the whole region (every triangle), and a point on a separating line may be covered by
        the pieces on the side it is not routed to.

    Raises
    ------
    InputError
        If no compliant partition respects the constraint (only possible when no canonical
        trapezoid separates a point from the witnesses that forbid it, e.g. red points on the
        horizontal line through all the blue ones).

    Notes
    -----
    Time O(n^8) in the worst case with O(n^6) constraint checks, memory O(n^6), for n points
    (Theorem 6.2); red points of :class:`~.constraints.Bichromatic` add O(r n^2) time and no
    memory per trapezoid (the table keeps their occupancy, one bit per trapezoid).
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    lines = constraint.canonical_lines(points)
    table = TrapezoidTable.for_constraint(lines, constraint)
    holds, base, checks = _base_costs(table, constraint)
    tiles = constraint.covers_area
    cost = base.copy()
    rank = lines.rank
    sloped = np.arange(1, lines.n_lines - 1)
    todo_all = table.valid & (base >= INFEASIBLE)
    for step, (b, t) in enumerate(table.pairs):
        check_cancelled(is_cancelled)
        if progress is not None:
            progress(100.0 * step / len(table.pairs))
        pair = table.pair_index[b, t]
        todo = todo_all[pair]
        if not todo.any():
            continue
        here = cost[pair]
        tops, bottoms = _horizontal_parts(b, t, tiles)
        if len(tops):
            below = cost[table.pair_index[b, tops]]
            above = cost[table.pair_index[bottoms, t]]
            np.minimum(here, (below + above).min(axis=0), out=here, where=todo)
        rb, rt = rank[b], rank[t]
        width = (rb[None, :] - rb[:, None]) + (rt[None, :] - rt[:, None])
        lefts, rights = np.nonzero(todo)
        order = np.argsort(width[lefts, rights], kind="stable")
        lefts, rights = lefts[order], rights[order]
        widths = width[lefts, rights]
        bounds = np.flatnonzero(np.diff(widths, prepend=-1, append=widths.max(initial=0) + 1))
        for start, stop in zip(bounds[:-1], bounds[1:]):
            left, right = lefts[start:stop], rights[start:stop]
            crosses = _crossing_lines(rb, rt, left, right, sloped)
            values = here[left[:, None], sloped[None, :]] + here[sloped[None, :], right[:, None]]
            best = np.where(crosses, values, INFEASIBLE).min(axis=1, initial=INFEASIBLE)
            here[left, right] = np.minimum(here[left, right], best)
    root = (table.pair_index[0, len(lines.levels) - 1], 0, lines.n_lines - 1)
    total = int(cost[root])
    if total >= INFEASIBLE:
        raise InputError(
            "no partition into canonical trapezoids respects the constraint: it fails even on a "
            "trapezoid that holds a single point"
        )
    tree = _rebuild(table, cost, holds, base, root, sloped, tiles)
    return CompliantPartition(
        tree=tree_back(tree, lines.shear),
        size=total // SIZE_WEIGHT,
        zero_height=total % SIZE_WEIGHT,
        n_states=int(table.valid.sum()),
        n_constraint_checks=checks,
        shear=lines.shear.delta,
    )


def _base_costs(table, constraint):
    """σ where no split is needed: 0 for empty trapezoids, a piece's cost where C holds."""
    if constraint.covers_area:
        nonempty = np.zeros(table.valid.shape, dtype=bool)
        valid = np.nonzero(table.valid)
        nonempty[valid] = table.needs_piece(constraint, valid)
    else:
        nonempty = table.cover.any(axis=-1)
    candidate = table.valid & nonempty
    index = np.nonzero(candidate)
    holds = np.zeros(table.valid.shape, dtype=bool)
    holds[index], checks = table.holds(constraint, index)
    height = (table.pairs[:, 1] - table.pairs[:, 0])[:, None, None]
    piece = SIZE_WEIGHT + (height == 0).astype(np.int64)
    base = np.full(table.valid.shape, INFEASIBLE, dtype=np.int64)
    base[table.valid & ~nonempty] = 0
    base = np.where(holds, np.broadcast_to(piece, base.shape), base)
    return holds, base, checks


def _horizontal_parts(b, t, tiles):
    """For the horizontal splits of a state with levels (b, t): the top level of each lower part
    and the bottom level of the matching upper part (the same level when the parts tile)."""
    if tiles:
        tops = np.arange(b + 1, t)
        return tops, tops
    tops = np.arange(b, t)
    return tops, tops + 1


def _crossing_lines(rb, rt, left, right, sloped):
    """For trapezoids (left[i], right[i]) at levels with ranks rb, rt: which sloped lines meet
    both their bottom and top edges and differ from both sides."""
    lb, lt = rb[left][:, None], rt[left][:, None]
    hb, ht = rb[right][:, None], rt[right][:, None]
    cb, ct = rb[sloped][None, :], rt[sloped][None, :]
    inside = (lb <= cb) & (cb <= hb) & (lt <= ct) & (ct <= ht)
    return inside & ~((cb == lb) & (ct == lt)) & ~((cb == hb) & (ct == ht))


def _rebuild(table, cost, holds, base, state, sloped, tiles):
    """The partition of a state, from the table: a tree of Splits over Trapezoid leaves."""
    pair, left, right = state
    b, t = table.pairs[pair]
    value = cost[state]
    if base[state] == 0:
        return None
    if holds[state]:
        return table.lines.trapezoid(b, t, left, right)
    for u, above_from in zip(*_horizontal_parts(b, t, tiles)):
        below = (table.pair_index[b, u], left, right)
        above = (table.pair_index[above_from, t], left, right)
        if cost[below] + cost[above] == value:
            return split(
                horizontal(table.lines.levels[u]),
                _rebuild(table, cost, holds, base, above, sloped, tiles),
                _rebuild(table, cost, holds, base, below, sloped, tiles),
            )
    rank = table.lines.rank
    crosses = _crossing_lines(rank[b], rank[t], np.array([left]), np.array([right]), sloped)[0]
    for line_id in sloped[crosses]:
        west, east = (pair, left, line_id), (pair, line_id, right)
        if cost[west] + cost[east] == value:
            return split(
                table.lines.line(line_id),
                _rebuild(table, cost, holds, base, west, sloped, tiles),
                _rebuild(table, cost, holds, base, east, sloped, tiles),
            )
    raise InternalError("internal error: the compliant-partition table has no split for a state")
