"""Corner merging: half-edge collapses of a lattice TIN that keep every cell within ε.

After stitching, neighbouring patches each keep their own corners on both sides of the cell-free
gap between them: two corners where one would do wherever their planes agree.  A half-edge
collapse moves vertex ``v`` onto a neighbour ``w`` (``v``'s triangles without ``w`` are re-made
with ``w``, the two with both disappear); it is kept only when the new triangles are
counter-clockwise, the mesh stays a manifold (the links of ``v`` and ``w`` share exactly the
corners opposite their edge), and every valid cell centre in the new triangles is within ε of
them and every one is coverable (:mod:`..tin.domain`).  So a patch's corner merges into its
neighbour's exactly where the two planes agree within ε there, and the bound holds after every
collapse.  The same test removes refinement vertices that the final surface no longer needs.

Collapses run in vectorized rounds.  A vertex tests all its neighbours at once with the cheap
conditions (orientation, manifold, and its own cell's error under the new triangles) and keeps
the best, until its star changes; each round, vertices with a candidate and no two of them
neighbours, so that their stars never overlap, are tested again on the current mesh and have
their new triangles scanned at every cell.  A rejected target is not tried again until the
vertex's star changes.
"""

import numpy as np

from ..batching import batch_bounds, ranks_in_runs
from ..errors import check_cancelled
from ..tin.scan import doubled_areas, planes, row_spans

MAX_ROUNDS = 500
MIN_SHARE_PER_ROUND = 0.001
# Candidate collapses tested together with the cheap conditions.
MAX_PAIRS_PER_BATCH = 1 << 17
LARGE_MESH = 10_000
# Large new triangles are first sampled at about this many cells.
SPARSE_SAMPLES = 16


def collapse_edges(cols, rows, vertex_z, triangles, z, valid, coverable, tolerance, fixed=None, is_cancelled=None):
    """Collapse edges of a TIN while every valid cell stays within ``tolerance``.

    Parameters
    ----------
    cols, rows : ndarray of int64, shape (n,)
        Vertex lattice positions.
    vertex_z : ndarray, shape (n,)
    triangles : ndarray of int64, shape (m, 3)
        Counter-clockwise in ``(col, row)`` axes.
    z, valid, coverable : ndarray, shape (grid rows, grid cols)
        Elevations, valid cells, and the cells triangles may cover.
    tolerance : float
    fixed : ndarray of bool, shape (n,), optional
        Vertices that must stay (those on the boundary of the mesh always do).
    is_cancelled : callable() -> bool, optional

    Returns
    -------
    removed : ndarray of bool, shape (n,)
        Vertices collapsed onto a neighbour.
    triangles : ndarray of int64, shape (m', 3)
        The triangles after the collapses (vertex ids unchanged).
    origin : ndarray of int64, shape (m',)
        The input triangle each one replaces (itself when unchanged).
    """
    n = len(cols)
    grid = _Grid(z, valid, coverable)
    triangles = np.asarray(triangles, dtype=np.int64).copy()
    origin = np.arange(len(triangles))
    removed = np.zeros(n, dtype=bool)
    stay = np.zeros(n, dtype=bool) if fixed is None else np.asarray(fixed, dtype=bool).copy()
    failed = np.zeros(0, dtype=np.int64)  # keys v * n + w of rejected collapses
    target = np.full(n, -1, dtype=np.int64)  # each vertex's best collapse that passed the cheap tests
    dirty = np.ones(n, dtype=bool)  # vertices whose best collapse must be found again
    rng = np.random.default_rng(1)
    for _ in range(MAX_ROUNDS):
        check_cancelled(is_cancelled)
        mesh = _Stars(triangles, n)
        movable = ~stay & ~removed & ~mesh.boundary & (mesh.degree > 0)
        look = dirty & movable
        candidates = mesh.pairs(look)
        candidates = candidates[~np.isin(candidates[:, 0] * n + candidates[:, 1], failed)]
        best = _best_targets(cols, rows, vertex_z, mesh, candidates, grid, tolerance)
        target[look] = -1
        target[best[:, 0]] = best[:, 1]
        dirty[look] = False
        ready = np.flatnonzero((target >= 0) & movable)
        if ready.size == 0:
            break
        # Independent vertices: a random priority beats every neighbour that also moves.
        priority = np.full(n, -1.0)
        priority[ready] = rng.random(ready.size)
        beaten = np.full(n, -1.0)
        np.maximum.at(beaten, mesh.edges[:, 0], priority[mesh.edges[:, 1]])
        chosen = ready[priority[ready] > beaten[ready]]
        # The cheap tests again, on the mesh as it is now, then the full scan.
        pairs, new, owner, source = _cheap_best(
            cols, rows, vertex_z, mesh, np.column_stack([chosen, target[chosen]]), grid, tolerance
        )
        ok = _scan_ok(cols, rows, vertex_z, new, owner, len(pairs), grid, tolerance)
        stale = np.setdiff1d(chosen, pairs[:, 0])
        rejected = np.concatenate([pairs[~ok], np.column_stack([stale, target[stale]])])
        failed = np.concatenate([failed, rejected[:, 0] * n + rejected[:, 1]])
        dirty[rejected[:, 0]] = True
        done = np.flatnonzero(ok)
        # Late rounds remove few vertices each at the cost of a whole round: on a large mesh,
        # stop once a round removes less than MIN_SHARE_PER_ROUND of its vertices.
        vertices = len(triangles) / 2
        last = vertices >= LARGE_MESH and done.size < MIN_SHARE_PER_ROUND * vertices
        if done.size == 0:
            if last:
                break
            continue
        v = pairs[done, 0]
        keep_new = ok[owner]
        replaced = mesh.star_mask(v)
        triangles = np.concatenate([triangles[~replaced], new[keep_new]])
        origin = np.concatenate([origin[~replaced], origin[source[keep_new]]])
        removed[v] = True
        # Every vertex whose star changed, and its neighbours (whose links the manifold test
        # reads), looks for its best collapse again, the targets it failed on included.
        changed = np.zeros(n, dtype=bool)
        changed[new[keep_new].ravel()] = True
        changed[v] = False
        failed = failed[~changed[failed // n]]
        dirty |= changed
        if last:
            break
    return removed, triangles, origin


class _Grid:
    """Flat views of the grid for the scans."""

    def __init__(self, z, valid, coverable):
        self.ncols = z.shape[1]
        self.z, self.valid, self.coverable = z.ravel(), valid.ravel(), coverable.ravel()


class _Stars:
    """Incidences of a triangle list: directed edges, each vertex's triangles, the boundary."""

    def __init__(self, triangles, n):
        self.triangles, self.n = triangles, n
        self.edges = np.concatenate([triangles[:, [i, (i + 1) % 3]] for i in range(3)])
        # Undirected edges, sorted: an edge of one triangle only is on the boundary.
        keys = np.sort(
            np.minimum(self.edges[:, 0], self.edges[:, 1]) * n + np.maximum(self.edges[:, 0], self.edges[:, 1])
        )
        start = np.flatnonzero(np.diff(keys, prepend=-1))
        once = np.diff(np.append(start, len(keys))) == 1
        self._keys = keys[start]
        self.boundary = np.zeros(n, dtype=bool)
        lone = self._keys[once]
        self.boundary[lone // n] = True
        self.boundary[lone % n] = True
        self.degree = np.bincount(self.edges[:, 0], minlength=n)
        corner = triangles.ravel()
        order = np.argsort(corner, kind="stable")
        self._star_triangle = order // 3
        self._star_start = np.searchsorted(corner[order], np.arange(n + 1))

    def has(self, a, b):
        """Whether ``a`` and ``b`` are joined by an edge."""
        keys = np.minimum(a, b) * self.n + np.maximum(a, b)
        where = np.minimum(np.searchsorted(self._keys, keys), len(self._keys) - 1)
        return self._keys[where] == keys

    def pairs(self, movable):
        """Directed edges ``(v, w)`` out of movable vertices."""
        return self.edges[movable[self.edges[:, 0]]]

    def star(self, vertices):
        """(index into ``vertices``, triangle) of every triangle at each vertex."""
        start, stop = self._star_start[vertices], self._star_start[vertices + 1]
        count = stop - start
        owner = np.repeat(np.arange(len(vertices)), count)
        at = np.repeat(start, count) + ranks_in_runs(count)
        return owner, self._star_triangle[at]

    def star_mask(self, vertices):
        mask = np.zeros(len(self.triangles), dtype=bool)
        mask[self.star(vertices)[1]] = True
        return mask


def _best_targets(cols, rows, vertex_z, mesh, candidates, grid, tolerance):
    """:func:`_cheap_best`'s best pair of each vertex, in batches of about MAX_PAIRS_PER_BATCH
    candidate pairs (all the pairs of a vertex in one batch), to bound the memory."""
    candidates = candidates[np.argsort(candidates[:, 0], kind="stable")]
    starts = np.flatnonzero(np.diff(candidates[:, 0], prepend=-1))
    bounds = batch_bounds(np.diff(np.append(starts, len(candidates))), MAX_PAIRS_PER_BATCH)
    best = [np.zeros((0, 2), dtype=np.int64)]
    for first, last in zip(bounds[:-1], bounds[1:]):
        stop = starts[last] if last < len(starts) else len(candidates)
        best.append(_cheap_best(cols, rows, vertex_z, mesh, candidates[starts[first] : stop], grid, tolerance)[0])
    return np.concatenate(best)


def _cheap_best(cols, rows, vertex_z, mesh, candidates, grid, tolerance):
    """For each vertex among the candidate collapses ``(v, w)``, the best one that passes the
    cheap tests (new triangles counter-clockwise, manifold, ``v``'s own cell within tolerance).

    Returns the best pairs (one per vertex), their new triangles, the index into the best pairs
    of each new triangle, and the triangle each replaces."""
    empty = (np.zeros((0, 2), np.int64), np.zeros((0, 3), np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64))
    if len(candidates) == 0:
        return empty
    n = mesh.n
    v, w = candidates[:, 0], candidates[:, 1]
    k = len(candidates)
    owner, triangle = mesh.star(v)
    corners = mesh.triangles[triangle]
    with_w = (corners == w[owner][:, None]).any(axis=1)
    # The new triangles must be counter-clockwise.
    moved = ~with_w
    new_owner, new_source = owner[moved], triangle[moved]
    new = corners[moved]
    new[new == v[new_owner][:, None]] = w[new_owner]
    x, y = cols[new], rows[new]
    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    cell = rows[v] * grid.ncols + cols[v]
    ok = (np.bincount(new_owner, weights=area <= 0, minlength=k) == 0) & grid.coverable[cell]
    # v's own cell, now inside (or on) one of the new triangles: its error there.
    rows_ok = np.flatnonzero(ok[new_owner])
    surface, inside = _interpolate(
        cols, rows, vertex_z, new[rows_ok], cols[v][new_owner[rows_ok]], rows[v][new_owner[rows_ok]]
    )
    hit = rows_ok[inside]
    error = np.full(k, np.inf)
    np.minimum.at(error, new_owner[hit], np.abs(surface[inside] - grid.z[cell][new_owner[hit]]))
    error = np.where(grid.valid[cell], error, np.where(np.isfinite(error), 0.0, np.inf))
    ok &= error <= tolerance
    # Manifold: the common neighbours of v and w are the corners opposite their edge.
    star_ok = ok[owner]
    opposite = np.bincount(owner[with_w & star_ok], minlength=k)
    links = corners[star_ok][corners[star_ok] != v[owner[star_ok]][:, None]].reshape(-1, 2)
    pair = np.unique(np.repeat(owner[star_ok], 2) * n + links.ravel())
    pair_owner, pair_vertex = pair // n, pair % n
    adjacent = (pair_vertex != w[pair_owner]) & mesh.has(w[pair_owner], pair_vertex)
    ok &= np.bincount(pair_owner[adjacent], minlength=k) == opposite
    good = np.flatnonzero(ok)
    if good.size == 0:
        return empty
    length = (cols[v] - cols[w]) ** 2 + (rows[v] - rows[w]) ** 2
    order = good[np.lexsort((length[good], error[good], v[good]))]
    first = order[np.flatnonzero(np.diff(v[order], prepend=-1))]
    index = np.full(k, -1, dtype=np.int64)
    index[first] = np.arange(len(first))
    keep = index[new_owner] >= 0
    return candidates[first], new[keep], index[new_owner[keep]], new_source[keep]


def _interpolate(cols, rows, vertex_z, triangles, px, py):
    """Each triangle's plane at its point ``(px, py)``, and whether the point is in the closed
    triangle (exact in integers)."""
    x, y = cols[triangles], rows[triangles]
    inside = np.ones(len(triangles), dtype=bool)
    for i in range(3):
        j = (i + 1) % 3
        inside &= (x[:, j] - x[:, i]) * (py - y[:, i]) - (y[:, j] - y[:, i]) * (px - x[:, i]) >= 0
    return _planes_at(cols, rows, vertex_z, triangles, px, py), inside


def _planes_at(cols, rows, vertex_z, triangles, px, py):
    """Barycentric interpolation of each triangle's vertex elevations at ``(px, py)``."""
    x, y = cols[triangles].astype(np.float64), rows[triangles].astype(np.float64)
    h = vertex_z[triangles]
    det = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    det = np.where(det == 0, 1.0, det)
    w1 = ((px - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (py - y[:, 0])) / det
    w2 = ((x[:, 1] - x[:, 0]) * (py - y[:, 0]) - (px - x[:, 0]) * (y[:, 1] - y[:, 0])) / det
    return h[:, 0] + w1 * (h[:, 1] - h[:, 0]) + w2 * (h[:, 2] - h[:, 0])


def _scan_ok(cols, rows, vertex_z, new, owner, k, grid, tolerance):
    """Whether every cell of the new triangles of each of ``k`` collapses is coverable and, if
    valid, within the tolerance.

    Large triangles are first sampled on a lattice of about SPARSE_SAMPLES cells, which rejects
    most failing collapses at a fraction of the cost; every collapse left is then scanned at
    every cell."""
    ok = np.ones(k, dtype=bool)
    if len(new) == 0:
        return ok
    a, b, c = planes(cols, rows, vertex_z[new], new)
    area = np.abs(doubled_areas(cols, rows, new))
    coarse = np.maximum(np.floor(np.sqrt(area / (2.0 * SPARSE_SAMPLES))), 1).astype(np.int64)
    for stride in list(np.unique(coarse[coarse > 1])) + [1]:
        index = np.flatnonzero(ok[owner] & ((coarse == stride) if stride > 1 else True))
        if index.size == 0:
            continue
        t, r, lo, hi = row_spans(cols, rows, new[index], row_step=stride)
        first = -(-lo // stride) * stride
        length = np.maximum((hi - first) // stride + 1, 0)
        t = index[t]
        for start, stop in zip(*_batches(length)):
            part = slice(start, stop)
            n_cells = length[part]
            offset = ranks_in_runs(n_cells) * stride
            tri = np.repeat(t[part], n_cells)
            col = np.repeat(first[part], n_cells) + offset
            row = np.repeat(r[part], n_cells)
            cell = row * grid.ncols + col
            surface = a[tri] * col + b[tri] * row + c[tri]
            wrong = ~grid.coverable[cell] | (grid.valid[cell] & (np.abs(surface - grid.z[cell]) > tolerance))
            ok &= np.bincount(owner[tri[wrong]], minlength=k) == 0
    return ok


def _batches(lengths, max_cells=1 << 21):
    """Start and stop indices of consecutive runs whose lengths add up to about ``max_cells``."""
    bounds = batch_bounds(lengths, max_cells)
    return bounds[:-1], bounds[1:]
