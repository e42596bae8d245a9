"""Free vertex elevations: a Chebyshev (minimax) fit of each vertex's elevation to its star.

Greedy insertion pins every vertex to the elevation of its sample, so the surface passes through
the samples and spends half of the error band on one side of them.  Agarwal & Suri's ε-approximation
(Section 1) asks only that the surface be within ε of every sample; their Theorem 6.3 fits each
patch's plane by a linear program over its samples.  Here the unknowns are the vertex elevations
of a triangulation whose vertices stay at cell centres.  For one vertex ``v`` with its neighbours
fixed, the TIN over the star of ``v`` at a sample ``p`` is ``S(p) + w_v(p) Δ`` when ``v`` moves by
``Δ``, with ``w_v`` the barycentric weight (the hat function) of ``v``, so the constraints
``|S(p) + w_v(p) Δ - z_p| ≤ t`` of the Chebyshev LP restricted to one variable are an interval of
``Δ``: the intersection over the star's samples of
``[(-t - e_p) / w_p, (t - e_p) / w_p]`` with ``e_p = S(p) - z_p``.  That one-variable LP is solved
exactly, for many vertices at once, by segmented maxima and minima; vertices moved together have
disjoint stars (an independent set), so every move keeps its whole star within ``t``.  This is
block-coordinate descent on the Chebyshev LP over the vertex elevations, the plane-fit LP of
Theorem 6.3 with the planes tied together at shared vertices.

A move is made only when the interval is non-empty at ``t`` = the refinement's threshold less
:func:`fit_margin`: every constrained sample of the star is then within ε after the move, the
triangles that violated it before included, so the number of violating triangles strictly drops.
The refinement scans the moved stars again in floating point, and the independent evaluator
checks the final surface, so the guarantee never rests on this module's arithmetic.
"""

from dataclasses import dataclass

import numpy as np

from ..batching import batch_bounds, joined_parts, thread_parts
from ..compiled import flags, lightest_part, twin
from .scan import doubled_areas, planes, segment_max, triangle_cells
from .triangulation import _slot_of, first_claims

# Cells of star scans per vectorized batch.
MAX_CELLS_PER_BATCH = 1 << 17
# Barycentric weights below this are rounding noise on the edge opposite the vertex.
MIN_WEIGHT = 1e-9
# Star triangles of the lightest part of a fit run on a thread of its own.
MIN_PAIRS_PER_THREAD = 1 << 11


_compiled = twin(__package__, "compiled_fit")


def fit_margin(tolerance, largest):
    """Extra tightening of the fit's constraints, in z units, so that the elevations it chooses
    stay within the refinement's threshold after the rounding of the rescan: a few ulps of the
    largest elevation ``largest`` and of the interval arithmetic, and a millionth of ε."""
    return 1e-6 * tolerance + 256 * np.finfo(np.float64).eps * max(abs(largest), 1.0)


def stars(triangulation, vertices, starts):
    """The triangles around each of ``vertices``, found by walking from ``starts`` (a triangle of
    each vertex) across the edges at the vertex.

    Returns
    -------
    owner, triangle : ndarray of int64
        Pairs (index into ``vertices``, triangle slot), every star triangle once, by owner, then
        triangle.
    """
    corners = triangulation.vertices
    neighbours = triangulation.neighbours
    compiled = _compiled()
    if compiled is not None:
        return compiled.walked_stars(
            corners, neighbours, len(triangulation.cols), np.asarray(vertices, np.int64), np.asarray(starts, np.int64)
        )
    owner, triangle = [np.arange(len(vertices))], [starts]

    def walk(active, turn):
        """Walk from the starts of ``active`` across the edge leaving (turn 0) or entering
        (turn 2) the vertex; return those that reached the hull."""
        current = starts[active]
        on_hull = []
        while active.size:
            # (Flat gathers by column: cheaper than an argmax over rows and 2-d indexing.)
            slot = (_slot_of(corners.take(current, axis=0), vertices.take(active)) + turn) % 3
            current = neighbours.take(3 * current + slot)
            outside = current < 0
            on_hull.append(active[outside])
            going = ~outside & (current != starts.take(active))
            active, current = active[going], current[going]
            owner.append(active)
            triangle.append(current)
        return np.concatenate(on_hull) if on_hull else active

    # A star cut by the hull is walked the other way too, from its start.
    walk(walk(np.arange(len(vertices)), 0), 2)
    key = np.unique(np.concatenate(owner) * len(corners) + np.concatenate(triangle))
    return key // len(corners), key % len(corners)


@dataclass(frozen=True)
class StarMoves:
    """What one sweep of :meth:`StarFit.fit` decided.

    Attributes
    ----------
    moved : ndarray of int64
        Vertices whose elevation changes.
    new_z : ndarray of float64
        Their new elevations.
    tried : ndarray of int64
        Vertices whose interval was found empty: no move of theirs alone can help.
    rescored : ndarray of int64
        Constrained triangles in the stars of ``moved``, scanned by the fit itself.
    key, cell : ndarray, shape (len(rescored),)
        Their largest distance to a valid sample after the moves and the flat cell holding it
        (-1 and 0 for a triangle without a valid cell).
    stale : ndarray of int64
        The other triangles of those stars: their planes moved and they need a scan.
    """

    moved: np.ndarray
    new_z: np.ndarray
    tried: np.ndarray
    rescored: np.ndarray
    key: np.ndarray
    cell: np.ndarray
    stale: np.ndarray


class StarFit:
    """Chebyshev fit of vertex elevations, one independent set of stars at a time.

    Parameters
    ----------
    lattice : lattice_scan.Lattice
        The full-resolution cells: flat ``z``, ``valid`` (None when all are), ``ncols``.
    threshold : float
        The refinement's bound on the distance to a sample, in z units.
    margin : float
        Tightening of ``threshold`` for the fit (:func:`fit_margin`).
    """

    def __init__(self, lattice, threshold, margin):
        self.z, self.valid, self.ncols = lattice.z, lattice.valid, lattice.ncols
        self.bound = threshold - margin

    def fit(self, triangulation, vertex_z, vertices, starts, scan, exact, reach):
        """Move the elevations of a maximal independent subset of ``vertices`` to the middle of
        their intervals.

        Parameters
        ----------
        triangulation : LatticeTriangulation
        vertex_z : ndarray of float64, shape (n,)
            Current vertex elevations (not modified).
        vertices, starts : ndarray of int64, shape (k,)
            Candidate vertices, all different, most urgent first, each with one triangle of its
            star.
        scan : lattice_scan.TriangleScan
            The refinement's scan of every triangle slot: the largest distance to a valid sample
            (-1 for none) and its cell, and the counts of coverable and of all cells.  The worst
            cells first rule out the vertices whose interval is empty at them, before any star
            is scanned in full.
        exact : ndarray of bool
            Which slots' scans are full, not sparse.
        reach : float
            The distance beyond which a triangle is split whatever the fit does.  Only the
            triangles scanned in full, free of uncoverable cells and within reach must be within
            the bound after a move; the others (to be split anyway) do not constrain.

        Returns
        -------
        StarMoves
        """
        # The triangle that offered each vertex alone proves most of the hopeless stars hopeless,
        # before any star is walked.
        ruled_out = self._hopeless_stars(
            triangulation, vertex_z, vertices, np.arange(len(vertices)), starts, scan, exact, reach
        )[1]
        hopeful = np.flatnonzero(~ruled_out)
        candidates = vertices[hopeful]
        owner, triangle = stars(triangulation, candidates, starts[hopeful])
        use, hopeless = self._hopeless_stars(triangulation, vertex_z, candidates, owner, triangle, scan, exact, reach)
        chosen = independent_stars(owner, triangle, len(candidates), excluded=hopeless)
        # The constrained triangles of the chosen stars, by owner.
        picked = use & chosen[owner]
        picked_owner, picked_triangle = owner[picked], triangle[picked]
        step, key, cell = self._moves(triangulation, vertex_z, candidates, picked_owner, picked_triangle)
        feasible = chosen & (step[0] <= step[1])
        # The middle of the interval leaves the star the most room for what follows (measured:
        # fewer vertices than the smallest move that fits).  A star without a constrained sample
        # gives no reason to move.
        moving = feasible & (step[2] != 0)
        moved = np.flatnonzero(moving)
        rescored = moving[picked_owner]
        tried = ruled_out
        tried[hopeful] = hopeless | (chosen & ~feasible)
        return StarMoves(
            moved=candidates[moved],
            new_z=vertex_z[candidates[moved]] + step[2][moved],
            tried=vertices[tried],
            rescored=picked_triangle[rescored],
            key=key[rescored],
            cell=cell[rescored],
            stale=triangle[~use & moving[owner]],
        )

    def _hopeless_stars(self, triangulation, vertex_z, vertices, owner, triangle, scan, exact, reach):
        """Which vertices are hopeless: the interval of moves that keeps the vertex's own cell and
        the worst cell of each of its constrained triangles among ``owner, triangle`` (pairs, by
        owner: the whole star, or some of its triangles) within the bound is empty.  That
        interval contains the full one of :meth:`_moves`, so an empty one proves there is no
        move.  Returns which pairs constrain the moves (see :meth:`fit`; meaningful in the stars
        that are not hopeless) and ``hopeless``."""

        def part(vertices, owner, triangle):
            return self._hopeless_of_stars(triangulation, vertex_z, vertices, owner, triangle, scan, exact, reach)

        return in_star_parts(part, vertices, owner, triangle)

    def _hopeless_of_stars(self, triangulation, vertex_z, vertices, owner, triangle, scan, exact, reach):
        """:meth:`_hopeless_stars` of some stars."""
        cols, rows = triangulation.cols, triangulation.rows
        compiled = _compiled()
        if compiled is not None:
            return compiled.hopeless_stars(
                self.z,
                flags(self.valid),
                self.ncols,
                cols,
                rows,
                vertex_z,
                vertices,
                triangulation.vertices,
                owner,
                triangle,
                scan.key,
                scan.cell,
                scan.n_coverable,
                scan.n_cells,
                exact,
                reach,
                self.bound,
                MIN_WEIGHT,
            )
        use = exact[triangle] & (scan.n_coverable[triangle] == scan.n_cells[triangle]) & (scan.key[triangle] <= reach)
        lower = np.full(len(vertices), -np.inf)
        upper = np.full(len(vertices), np.inf)
        has = use & (scan.key[triangle] >= 0)
        owner, triangle = owner[has], triangle[has]
        cells = scan.cell[triangle]
        corners = triangulation.vertices[triangle]
        x, y = (cells % self.ncols).astype(np.float64), (cells // self.ncols).astype(np.float64)
        surface = planes(cols, rows, vertex_z[corners], corners)
        hat = planes(cols, rows, (corners == vertices[owner][:, None]).astype(np.float64), corners)
        error = surface[0] * x + surface[1] * y + surface[2] - self.z[cells]
        weight = hat[0] * x + hat[1] * y + hat[2]
        # The vertex's own cell, where its weight is 1, in every star that has a constraint
        # (pairs come by owner: each run's first).
        constrained = owner[np.flatnonzero(np.diff(owner, prepend=-1))]
        counts = weight > MIN_WEIGHT
        owner, error, weight = owner[counts], error[counts], weight[counts]
        if owner.size:
            run = np.flatnonzero(np.diff(owner, prepend=-1))
            lower[owner[run]] = np.maximum.reduceat((-self.bound - error) / weight, run)
            upper[owner[run]] = np.minimum.reduceat((self.bound - error) / weight, run)
        own = rows[vertices[constrained]] * self.ncols + cols[vertices[constrained]]
        if self.valid is not None:
            constrained, own = constrained[self.valid[own]], own[self.valid[own]]
        # Maxima and minima do not depend on the order: the own cells' bounds join their runs'.
        own_error = vertex_z[vertices[constrained]] - self.z[own]
        lower[constrained] = np.maximum(lower[constrained], -self.bound - own_error)
        upper[constrained] = np.minimum(upper[constrained], self.bound - own_error)
        return use, lower > upper

    def _moves(self, triangulation, vertex_z, vertices, owner, triangle):
        """The interval ``[lower, upper]`` of moves of each of ``vertices`` that keeps the valid
        cells of its constrained star triangles (``owner, triangle`` pairs, by owner) within the
        bound (``-inf, inf`` for no constraint; ``inf, -inf`` when no move fits), the move to
        its middle (0 when empty or unbounded), and each pair's largest distance to a valid
        sample after that move, with the cell holding it (-1 and 0 in a star where no move
        fits: the compiled loop stops scanning such a star).

        Stars are scanned in batches of whole stars, so that each star's move is known before
        its cells are scored again; parts of whole stars run on threads at once.
        """
        if triangle.size == 0:
            unbounded = np.full(len(vertices), -np.inf), np.full(len(vertices), np.inf), np.zeros(len(vertices))
            return unbounded, np.full(0, -1.0), np.zeros(0, dtype=np.int64)

        def part(vertices, owner, triangle):
            return self._star_moves(triangulation, vertex_z, vertices, owner, triangle)

        lower, upper, middle, key, best = in_star_parts(part, vertices, owner, triangle)
        return (lower, upper, middle), key, best

    def _star_moves(self, triangulation, vertex_z, vertices, owner, triangle):
        """:meth:`_moves` of some stars, flat: ``lower, upper, middle, key, best``."""
        lower = np.full(len(vertices), -np.inf)
        upper = np.full(len(vertices), np.inf)
        middle = np.zeros(len(vertices))
        key = np.full(len(triangle), -1.0)
        best = np.zeros(len(triangle), dtype=np.int64)
        cols, rows = triangulation.cols, triangulation.rows
        compiled = _compiled()
        if compiled is not None:
            return compiled.star_intervals(
                self.z,
                flags(self.valid),
                self.ncols,
                cols,
                rows,
                vertex_z,
                vertices,
                triangulation.vertices,
                owner,
                triangle,
                self.bound,
                MIN_WEIGHT,
            )
        corners = triangulation.vertices[triangle]
        surface = planes(cols, rows, vertex_z[corners], corners)
        hat = planes(cols, rows, (corners == vertices[owner][:, None]).astype(np.float64), corners)
        # Cells per star, about: half the doubled areas, and the corners.
        size = np.bincount(owner, weights=np.abs(doubled_areas(cols, rows, corners)) / 2 + 3, minlength=len(vertices))
        first_pair = np.searchsorted(owner, np.arange(len(vertices) + 1))
        bounds = batch_bounds(size, MAX_CELLS_PER_BATCH)
        for start, stop in zip(bounds[:-1], bounds[1:]):
            pairs = np.arange(first_pair[start], first_pair[stop])
            if pairs.size == 0:
                continue
            # Every triangle holds its corners: each pair of the batch has a run of cells.
            in_batch, col, r = triangle_cells(cols, rows, corners[pairs])
            pair = in_batch + pairs[0]
            pair_owner = owner.take(pair)
            cell = r * self.ncols
            cell += col
            error = _plane_at(surface, pair, col, r)
            error -= self.z.take(cell)
            weight = _plane_at(hat, pair, col, r)
            usable = None if self.valid is None else self.valid.take(cell)
            counts = weight > MIN_WEIGHT
            if usable is not None:
                counts &= usable
            who = pair_owner.compress(counts)
            if who.size:
                # Cells come by owner: reduce each owner's run of cells at once.
                run = np.flatnonzero(np.diff(who, prepend=-1))
                counted_error, counted_weight = error.compress(counts), weight.compress(counts)
                lower[who.take(run)] = np.maximum.reduceat((-self.bound - counted_error) / counted_weight, run)
                np.subtract(self.bound, counted_error, out=counted_error)
                counted_error /= counted_weight
                upper[who.take(run)] = np.minimum.reduceat(counted_error, run)
            span = slice(start, stop)
            bounded = np.isfinite(lower[span]) & (lower[span] <= upper[span])
            middle[span][bounded] = 0.5 * (lower[span][bounded] + upper[span][bounded])
            after = middle.take(pair_owner)
            after *= weight
            after += error
            np.abs(after, out=after)
            if usable is not None:
                np.copyto(after, -1.0, where=~usable)
            top, where = segment_max(after, np.searchsorted(in_batch, np.arange(len(pairs))), in_batch)
            key[pairs] = top
            best[pairs] = cell.take(where)
        empty = lower > upper
        lower[empty], upper[empty] = np.inf, -np.inf
        stuck = empty[owner]
        key[stuck], best[stuck] = -1.0, 0
        return lower, upper, middle, key, best


def in_star_parts(compute, vertices, owner, *pair_arrays):
    """``compute(vertices, owner, *pair_arrays)`` over parts of whole stars, on threads at once
    (:func:`..batching.joined_parts`): each part gets a run of ``vertices``, the pairs of its stars
    (``owner`` sorted, made relative to the run) and their entries of each of ``pair_arrays``.
    ``compute`` returns a tuple of arrays, each per star or per pair; those of the parts are
    concatenated.  A star's work is taken to be its number of pairs."""
    bounds = thread_parts(
        len(vertices), lightest_part(MIN_PAIRS_PER_THREAD), lambda: np.bincount(owner, minlength=len(vertices))
    )
    if len(bounds) == 2:
        return compute(vertices, owner, *pair_arrays)

    def part(first, last):
        start, stop = np.searchsorted(owner, [first, last])
        return compute(vertices[first:last], owner[start:stop] - first, *(a[start:stop] for a in pair_arrays))

    return joined_parts(part, bounds)


def _plane_at(plane, pair, col, row):
    """``plane[0] * col + plane[1] * row + plane[2]`` at each cell of ``pair``, summed in that
    order (the same bits as the expression), with one temporary."""
    value = plane[0].take(pair)
    value *= col
    term = plane[1].take(pair)
    term *= row
    value += term
    value += plane[2].take(pair)
    return value


def independent_stars(owner, triangle, n_owners, excluded=None):
    """A maximal set of owners no two of which share a triangle, preferring lower indices (the
    more urgent), among those not ``excluded`` (bool per owner, optional): in rounds, an owner
    that comes first on every triangle of its star among the owners still undecided is chosen,
    and the owners that share a triangle with it drop out."""
    compiled = _compiled()
    if compiled is not None:
        if np.any(owner[1:] < owner[:-1]):
            order = compiled.by_owner(owner, n_owners)
            owner, triangle = owner[order], triangle[order]
        n_slots = int(triangle.max(initial=-1)) + 1
        return compiled.greedy_independent_stars(owner, triangle, n_owners, n_slots, flags(excluded))
    if excluded is not None:
        eligible = ~excluded[owner]
        owner, triangle = owner[eligible], triangle[eligible]
    n_triangles = int(triangle.max(initial=-1)) + 1
    chosen = np.zeros(n_owners, dtype=bool)
    undecided = np.ones(n_owners, dtype=bool)
    while True:
        live = undecided[owner]
        if not live.any():
            return chosen
        owner, triangle = owner[live], triangle[live]
        lost = np.zeros(n_owners, dtype=bool)
        lost[owner[~first_claims(triangle, owner)]] = True
        won = undecided & ~lost
        won_somewhere = np.zeros(n_owners, dtype=bool)
        won_somewhere[owner] = True
        won &= won_somewhere
        chosen |= won
        claimed = np.zeros(n_triangles, dtype=bool)
        claimed[triangle[won[owner]]] = True
        blocked = np.zeros(n_owners, dtype=bool)
        blocked[owner[claimed[triangle]]] = True
        undecided &= ~blocked
