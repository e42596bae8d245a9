"""Pieces of the partition joined into planar patches.

The restricted DP of :mod:`.hierarchy` minimises pieces within its family, so a roof facet that
is not aligned with the hierarchy comes out as many pieces whose planes all fit it.  Here adjacent
pieces are joined while the union of their cells still fits one plane within ε: in vectorized
rounds, every patch proposes to the neighbour whose union has the smallest least-squares residual,
and mutual proposals are decided exactly by :func:`.planes.fit_sets`.  By the subset property
(3.1) a union that fails stays failed whatever either side gains later, so a failed pair is never
tried again.

Then border cells move to a much larger adjacent patch whose plane is within ε of them
(:func:`grow`), so walls and ridges are followed by the patches on both sides, not by slivers of
cells between them.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import check_cancelled
from . import planes as fit

# A border cell moves to a neighbouring patch at least this many times larger that fits it, in
# at most this many rounds.
GROW_RATIO = 2.0
GROW_ROUNDS = 16
# Only patches smaller than this give cells away: large neighbours whose planes overlap within ε
# keep their borders.
GROW_DONOR_CELLS = 256


@dataclass(frozen=True)
class Patches:
    """Planar patches of a DEM.

    Attributes
    ----------
    label : ndarray of int64, shape (rows, cols)
        The patch of each valid cell, -1 at invalid cells.
    planes : ndarray of float64, shape (k, 3)
        ``(a, b, c)`` of ``z = a col + b row + c`` per patch, within the tolerance at each of its
        cells.
    n_cells : ndarray of int64, shape (k,)
    """

    label: np.ndarray
    planes: np.ndarray
    n_cells: np.ndarray


def adjacent_pairs(label):
    """Unique pairs ``(a, b)``, ``a < b``, of labels >= 0 that touch across a row or column."""
    pairs = []
    for first, second in ((label[:, :-1], label[:, 1:]), (label[:-1], label[1:])):
        touch = (first != second) & (first >= 0) & (second >= 0)
        a, b = first[touch], second[touch]
        pairs.append(np.column_stack([np.minimum(a, b), np.maximum(a, b)]))
    pairs = np.concatenate(pairs)
    return np.unique(pairs, axis=0) if len(pairs) else pairs.reshape(0, 2)


class _Cells:
    """The valid cells grouped by piece, to gather the cells of unions of pieces quickly."""

    def __init__(self, label, z):
        flat = label.ravel()
        cells = np.flatnonzero(flat >= 0)
        order = np.argsort(flat[cells], kind="stable")
        self.cells = cells[order]
        self.ncols = label.shape[1]
        counts = np.bincount(flat[cells], minlength=int(flat.max(initial=-1)) + 1)
        self.starts = np.cumsum(counts) - counts
        self.counts = counts
        self.z = z.ravel()[self.cells]
        self.x = (self.cells % self.ncols).astype(np.float64)
        self.y = (self.cells // self.ncols).astype(np.float64)

    def sets(self, groups):
        """:class:`.planes.CellSets` of groups of pieces: ``groups`` is a list of piece arrays
        (set ``i`` holds the cells of ``groups[i]``), given as (piece, set) pairs sorted by set."""
        piece, owner = groups
        lengths = self.counts[piece]
        at = np.repeat(self.starts[piece] - (np.cumsum(lengths) - lengths), lengths) + np.arange(lengths.sum())
        set_lengths = np.bincount(owner, weights=lengths, minlength=int(owner.max(initial=-1)) + 1).astype(np.int64)
        return fit.CellSets(self.z[at], self.x[at], self.y[at], np.cumsum(set_lengths) - set_lengths)


def merge_pieces(pieces, z, tolerance, is_cancelled=None):
    """Join adjacent pieces whose union fits one plane within ``tolerance``.

    Parameters
    ----------
    pieces : hierarchy.Pieces
    z : ndarray, shape (rows, cols)
    tolerance : float
    is_cancelled : callable() -> bool, optional

    Returns
    -------
    Patches
    """
    n = len(pieces.planes)
    if n == 0:
        return Patches(label=pieces.label, planes=pieces.planes, n_cells=pieces.n_cells)
    cells = _Cells(pieces.label, z)
    moments = fit.cell_moments(cells.z, True, cells.x, cells.y)
    patch_moments = np.zeros((n, 10))
    np.add.at(patch_moments, np.repeat(np.arange(n), cells.counts), moments)
    planes = pieces.planes.copy()
    patch = np.arange(n)  # patch of each piece
    edges = adjacent_pairs(pieces.label)
    failed = np.zeros(len(edges), dtype=bool)
    counts = pieces.counts
    while True:
        check_cancelled(is_cancelled)
        a, b = edges[:, 0], edges[:, 1]
        _, rms = fit.least_squares(patch_moments[a] + patch_moments[b])
        failed |= rms > tolerance
        hopeful = np.flatnonzero(~failed)
        if hopeful.size == 0:
            break
        target, best_edge = _proposals(n, a, b, rms, hopeful)
        # The proposals form trees whose roots are mutual pairs (Borůvka's step): each tree's
        # union is tried whole, and where it fails, its root pair alone.
        tree, root, groups = _trees(target)
        fits, found = _try_unions(cells, patch, groups, patch_moments, counts, tolerance, cheap=True)
        whole = np.flatnonzero(fits)
        pair_roots = root[~fits]
        pair_groups = np.full(n, -1, dtype=np.int64)
        pair_groups[pair_roots] = np.arange(len(pair_roots))
        pair_groups[target[pair_roots]] = np.arange(len(pair_roots))
        pair_fits, pair_found = _try_unions(cells, patch, pair_groups, patch_moments, counts, tolerance)
        failed[best_edge[pair_roots[~pair_fits]]] = True
        # Each union takes the id of its root; its edges inherit every failure of its parts, since
        # a union containing a failed one fails too.
        relabel = np.arange(n)
        merged_tree = np.isin(tree, root[whole]) & (groups >= 0)
        relabel[merged_tree] = tree[merged_tree]
        merged_pair = pair_groups >= 0
        merged_pair[merged_pair] = pair_fits[pair_groups[merged_pair]]
        relabel[merged_pair] = pair_roots[pair_groups[merged_pair]]
        if np.array_equal(relabel, np.arange(n)) and not (~pair_fits).any():
            break
        new_moments = np.zeros_like(patch_moments)
        np.add.at(new_moments, relabel, patch_moments)
        patch_moments = new_moments
        planes[root[whole]] = found[whole]
        planes[pair_roots[pair_fits]] = pair_found[pair_fits]
        patch = relabel[patch]
        edges = np.sort(relabel[edges], axis=1)
        inner = edges[:, 0] == edges[:, 1]
        edges, failed = edges[~inner], failed[~inner]
        if len(edges) == 0:
            break
        edges, inverse = np.unique(edges, axis=0, return_inverse=True)
        failed = np.bincount(inverse.ravel(), weights=failed, minlength=len(edges)) > 0
    ids, patch = np.unique(patch, return_inverse=True)
    label = np.where(pieces.label >= 0, patch[np.maximum(pieces.label, 0)], -1)
    return Patches(label=label, planes=planes[ids], n_cells=np.bincount(label[label >= 0], minlength=len(ids)))


def _proposals(n, a, b, rms, hopeful):
    """Each patch's proposal: the neighbour (and the edge) of smallest residual among the
    ``hopeful`` edges, ties to the first edge, so that the best edge of all is mutual; -1 for
    patches without a hopeful edge."""
    ends = np.concatenate([a[hopeful], b[hopeful]])
    others = np.concatenate([b[hopeful], a[hopeful]])
    edge = np.tile(hopeful, 2)
    order = np.lexsort((edge, np.tile(rms[hopeful], 2), ends))
    first = order[np.flatnonzero(np.diff(ends[order], prepend=-1))]
    target = np.full(n, -1, dtype=np.int64)
    best_edge = np.full(n, -1, dtype=np.int64)
    target[ends[first]] = others[first]
    best_edge[ends[first]] = edge[first]
    return target, best_edge


def _trees(target):
    """The trees of the proposal pointers: the root of each patch's tree (-1 for patches without
    a proposal that nobody proposed to), the roots (the smaller patch of each mutual pair), and
    each patch's group (its tree's index in ``roots``, -1 outside every tree)."""
    n = len(target)
    ids = np.arange(n)
    has = target >= 0
    mutual = has & (target[np.maximum(target, 0)] == ids)
    roots = np.flatnonzero(mutual & (ids < target))
    parent = np.where(has, target, ids)
    parent[roots] = roots
    tree = parent
    while True:  # pointer jumping to the roots
        further = tree[tree]
        if np.array_equal(further, tree):
            break
        tree = further
    in_tree = np.zeros(n, dtype=bool)
    in_tree[roots] = True
    in_tree = in_tree[tree] & (has | in_tree)
    index = np.full(n, -1, dtype=np.int64)
    index[roots] = np.arange(len(roots))
    groups = np.where(in_tree, index[tree], -1)
    return np.where(in_tree, tree, -1), roots, groups


def _try_unions(cells, patch, groups, patch_moments, counts, tolerance, cheap=False):
    """Decide whether each group of patches (``groups[p]``: the group of patch ``p``, -1 for none)
    fits one plane with all its cells; returns the verdicts and planes (grid coordinates), one per
    group.  With ``cheap``, least squares only (see :func:`.planes.fit_sets`)."""
    k = int(groups.max(initial=-1)) + 1
    if k == 0:
        return np.zeros(0, dtype=bool), np.zeros((0, 3))
    member = np.flatnonzero(groups[patch] >= 0)
    owner = groups[patch[member]]
    order = np.argsort(owner, kind="stable")
    moments = np.zeros((k, 10))
    inside = groups >= 0
    np.add.at(moments, groups[inside], patch_moments[inside])
    return fit.fit_sets(cells.sets((member[order], owner[order])), tolerance, counts, moments, cheap)


def grow(patches, z, tolerance, ratio=GROW_RATIO, donors=GROW_DONOR_CELLS, rounds=GROW_ROUNDS):
    """Give border cells of patches smaller than ``donors`` cells to an adjacent patch at least
    ``ratio`` times larger whose plane is within ``tolerance`` of them, one ring of cells per
    round.

    So small patches dissolve into their large neighbours, and slivers that the partition made
    across a wall or a ridge (a steep plane through the edge of a roof and the ground next to
    it) give their cells back to the roof and the ground; two large patches whose planes agree
    within ε along their border keep it straight.  A cell only ever moves to a larger
    patch, which keeps fitting it, so nothing moves back.

    Returns new :class:`Patches`; the planes are unchanged.
    """
    if len(patches.planes) == 0:
        return patches
    label = patches.label.copy()
    planes = patches.planes
    rows_any = np.flatnonzero((label >= 0).any(axis=1))
    top, bottom = rows_any[0], rows_any[-1] + 1
    window = label[top:bottom]  # a view: moves are written through it
    zw = z[top:bottom]
    for _ in range(rounds):
        size = np.bincount(label[label >= 0], minlength=len(planes))
        best_error = np.full(window.shape, np.inf)
        best = np.full(window.shape, -1, dtype=np.int64)
        for dr, dc in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            neighbour = np.full(window.shape, -1, dtype=np.int64)
            source = (slice(max(dr, 0), window.shape[0] + min(dr, 0)), slice(max(dc, 0), window.shape[1] + min(dc, 0)))
            target = (
                slice(max(-dr, 0), window.shape[0] + min(-dr, 0)),
                slice(max(-dc, 0), window.shape[1] + min(-dc, 0)),
            )
            neighbour[target] = window[source]
            r, c = np.nonzero((neighbour >= 0) & (window >= 0) & (neighbour != window))
            if r.size == 0:
                continue
            mine, theirs = window[r, c], neighbour[r, c]
            larger = (size[theirs] >= ratio * size[mine]) & (size[mine] < donors)
            r, c, theirs = r[larger], c[larger], theirs[larger]
            p = planes[theirs]
            error = np.abs(p[:, 0] * c + p[:, 1] * (r + top) + p[:, 2] - zw[r, c])
            take = (error <= tolerance) & (error < best_error[r, c])
            best_error[r[take], c[take]], best[r[take], c[take]] = error[take], theirs[take]
        moved = best >= 0
        if not moved.any():
            break
        window[moved] = best[moved]
    return Patches(label=label, planes=planes, n_cells=np.bincount(label[label >= 0], minlength=len(planes)))
