"""ε-approximation of a DEM by greedy refinement of a Delaunay triangulation.

The method is the classical greedy insertion (Garland & Heckbert's "Greedy Insertion", the
method behind hmm/pydelatin), run in vectorized batches: every round, each triangle whose
worst-fit sample is farther than ε from its plane receives that sample as a new vertex, the
Delaunay triangulation is rebuilt, and only triangles that did not exist in the previous round
are scanned again.  It yields a continuous piecewise-linear ε-approximation in the sense of
Agarwal & Suri, Section 1, whose vertices are samples; it carries no size guarantee (the
``O(K_o log K_o)`` bound of their Theorem is for the partition algorithms, not for this heuristic).

Triangles whose closure contains a nodata cell centre are not part of the TIN: while such a
triangle still contains a valid cell that is not a vertex, a valid cell next to the void is
inserted, so triangles come to hug voids and irregular footprints and cover every valid cell.
"""

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import binary_dilation
from scipy.spatial import Delaunay

from .errors import Cancelled
from .scan import chunk_bounds, doubled_areas, expand_runs, row_spans

# Cells scanned per vectorized batch; bounds the working memory at about 80 bytes per cell.
MAX_CELLS_PER_CHUNK = 1 << 21


@dataclass(frozen=True)
class Refinement:
    """Result of :func:`greedy_refinement`, in grid index space.

    Attributes
    ----------
    cols, rows : ndarray of int64, shape (n,)
        Vertex cells.
    triangles : ndarray of int64, shape (m, 3)
        Vertex ids of the triangles free of nodata cell centres, counter-clockwise in
        ``(col, row)`` axes.
    converged : bool
        True when every triangle is within the tolerance; False when ``max_vertices`` stopped
        the refinement first.
    """

    cols: np.ndarray
    rows: np.ndarray
    triangles: np.ndarray
    converged: bool


@dataclass
class _Fit:
    """Per-triangle scan results: the largest key, the cell holding it, and cell counts."""

    key: np.ndarray
    cell: np.ndarray
    n_valid: np.ndarray
    n_cells: np.ndarray

    def take(self, index):
        return _Fit(self.key[index], self.cell[index], self.n_valid[index], self.n_cells[index])

    def put(self, index, other):
        for name in ("key", "cell", "n_valid", "n_cells"):
            getattr(self, name)[index] = getattr(other, name)

    @classmethod
    def empty(cls, size):
        return cls(np.empty(size), np.empty(size, np.int64), np.empty(size, np.int64), np.empty(size, np.int64))


def _segment_max(values, starts):
    """Maximum of each segment ``values[starts[i]:starts[i+1]]`` and the index where it first occurs."""
    maxima = np.maximum.reduceat(values, starts)
    lengths = np.diff(np.append(starts, len(values)))
    segment = np.repeat(np.arange(len(starts)), lengths)
    hits = np.flatnonzero(values == maxima[segment])
    first = np.ones(hits.size, dtype=bool)
    first[1:] = segment[hits[1:]] != segment[hits[:-1]]
    return maxima, hits[first]


def _planes(cols, rows, z, triangles):
    """Coefficients ``(a, b, c)`` of ``z = a col + b row + c`` through each triangle's vertices."""
    x = cols[triangles].astype(np.float64)
    y = rows[triangles].astype(np.float64)
    h = z[triangles]
    ux, uy, uh = x[:, 1] - x[:, 0], y[:, 1] - y[:, 0], h[:, 1] - h[:, 0]
    vx, vy, vh = x[:, 2] - x[:, 0], y[:, 2] - y[:, 0], h[:, 2] - h[:, 0]
    normal_z = ux * vy - uy * vx
    a = -(uy * vh - uh * vy) / normal_z
    b = -(uh * vx - ux * vh) / normal_z
    return a, b, h[:, 0] - a * x[:, 0] - b * y[:, 0]


def _scan(grid_z, grid_valid, cols, rows, vertex_z, triangles, preference=None, is_cancelled=None):
    """Scan ``triangles`` over the grid and return a :class:`_Fit`.

    The key of a cell is its vertical distance to the triangle's plane, -1 for nodata cells.  With
    ``preference = (eligible, bonus)`` (flat grid arrays) the key is ``distance + bonus`` on
    eligible cells and -1 elsewhere.
    """
    ncols = grid_z.shape[1]
    z_flat, valid_flat = grid_z.ravel(), grid_valid.ravel()
    a, b, c = _planes(cols, rows, vertex_z, triangles)
    triangle, row, lo, hi = row_spans(cols, rows, triangles)
    lengths = hi - lo + 1
    run_key = np.empty(len(row))
    run_cell = np.empty(len(row), np.int64)
    run_valid = np.empty(len(row), np.int64)
    # Per run the plane is base + slope * col.
    slope = a[triangle]
    base = b[triangle] * row + c[triangle]
    offset = row * ncols
    bounds = chunk_bounds(lengths, MAX_CELLS_PER_CHUNK)
    for start, stop in zip(bounds[:-1], bounds[1:]):
        if is_cancelled is not None and is_cancelled():
            raise Cancelled()
        run, col = expand_runs(row[start:stop], lo[start:stop], hi[start:stop])
        run += start
        cell = offset[run] + col
        valid = valid_flat[cell]
        key = np.abs(base[run] + slope[run] * col - z_flat[cell])
        if preference is None:
            key[~valid] = -1.0
        else:
            eligible, bonus = preference
            key += bonus[cell]
            key[~(valid & eligible[cell])] = -1.0
        starts = np.cumsum(lengths[start:stop]) - lengths[start:stop]
        run_key[start:stop], where = _segment_max(key, starts)
        run_cell[start:stop] = cell[where]
        run_valid[start:stop] = np.add.reduceat(valid, starts, dtype=np.int64)
    triangle_starts = np.flatnonzero(np.diff(triangle, prepend=-1))
    key, where = _segment_max(run_key, triangle_starts)
    return _Fit(
        key=key,
        cell=run_cell[where],
        n_valid=np.add.reduceat(run_valid, triangle_starts),
        n_cells=np.add.reduceat(lengths, triangle_starts),
    )


def _match_rows(old, new):
    """For each row of ``new`` (sorted vertex triples) the index of the equal row of ``old``, or -1."""
    match = np.full(len(new), -1, dtype=np.int64)
    if len(old) == 0:
        return match
    both = np.concatenate([old, new])
    source = np.repeat([0, 1], [len(old), len(new)])
    order = np.lexsort((source, both[:, 2], both[:, 1], both[:, 0]))
    ranked = both[order]
    same = np.all(ranked[1:] == ranked[:-1], axis=1) & (source[order[:-1]] == 0) & (source[order[1:]] == 1)
    pairs = np.flatnonzero(same)
    match[order[pairs + 1] - len(old)] = order[pairs]
    return match


def _hull_cells(valid):
    """Flat ids of valid cells that span the convex hull of the valid cell centres.

    Raises ValueError when the valid cells are collinear, so no triangle can be formed.
    """
    rows = np.flatnonzero(valid.any(axis=1))
    left = np.argmax(valid[rows], axis=1)
    right = valid.shape[1] - 1 - np.argmax(valid[rows, ::-1], axis=1)
    row = np.concatenate([rows, rows])
    col = np.concatenate([left, right])
    # The extreme points in x and y with the two farthest from their chord span a triangle
    # unless all points are collinear; checked exactly in integers.
    d_row, d_col = row - row[0], col - col[0]
    far = np.argmax(np.abs(d_row) + np.abs(d_col))
    cross = d_col[far] * d_row - d_row[far] * d_col
    if not np.any(cross):
        raise ValueError(
            "the valid cells are collinear (a single row, column or cell): a TIN needs at least "
            "three valid cells that are not in one line"
        )
    from scipy.spatial import ConvexHull

    hull = ConvexHull(np.column_stack([col, row]).astype(np.float64))
    return np.unique(row[hull.vertices] * valid.shape[1] + col[hull.vertices])


def greedy_refinement(z, valid, tolerance, max_vertices=0, progress=None, is_cancelled=None):
    """Greedy ε-approximation of a grid of samples by a Delaunay TIN whose vertices are samples.

    Parameters
    ----------
    z : ndarray of float64, shape (rows, cols)
        Elevations; ignored where ``valid`` is False.
    valid : ndarray of bool, shape (rows, cols)
        Cells that hold data.
    tolerance : float
        ε, in the units of ``z``: refinement stops once every valid cell centre is within
        ``tolerance`` of the TIN (a small margin absorbs floating-point rounding).
    max_vertices : int
        Vertex budget; 0 means none.  When the budget is reached first the result has
        ``converged=False``.
    progress : callable(float), optional
        Receives the percentage of valid cells already in accepted triangles.
    is_cancelled : callable() -> bool, optional
        Polled between batches; True raises :class:`~.errors.Cancelled`.

    Returns
    -------
    Refinement

    Notes
    -----
    Each round costs one Delaunay triangulation of the current vertices (Qhull) plus a scan of
    the cells of the triangles that are new in that round; a vertex inserted into a
    triangle only changes the triangles whose circumcircle contains it, so late rounds scan few
    cells.  Memory is the grid itself plus ``MAX_CELLS_PER_CHUNK`` cells of scan buffers.
    """
    z = np.asarray(z, dtype=np.float64)
    valid = np.asarray(valid, dtype=bool)
    ncols = z.shape[1]
    z_flat = z.ravel()
    relief = float(np.ptp(z[valid]))
    # Rounding of the plane through three samples is a few ulps of the largest elevation.
    margin = 1e-9 * tolerance + 64 * np.finfo(np.float64).eps * float(np.abs(z[valid]).max())
    threshold = tolerance - margin
    if threshold <= 0:
        raise ValueError(
            f"the tolerance {tolerance:g} is below the floating-point resolution of elevations "
            f"near {np.abs(z[valid]).max():g}; use a larger tolerance"
        )

    is_vertex = np.zeros(z.size, dtype=bool)
    next_to_void = (valid & binary_dilation(~valid, structure=np.ones((3, 3), bool))).ravel()
    hole_bonus = next_to_void * (relief + 1.0)
    cells = _hull_cells(valid)
    triangles = np.empty((0, 3), np.int64)
    fit = _Fit.empty(0)
    hole_fit = _Fit.empty(0)
    converged = False
    while True:
        if is_cancelled is not None and is_cancelled():
            raise Cancelled()
        is_vertex[cells] = True
        cols, rows = cells % ncols, cells // ncols
        vertex_z = z_flat[cells]
        delaunay = Delaunay(np.column_stack([cols, rows]).astype(np.float64))
        simplices = delaunay.simplices.astype(np.int64)
        nonflat = doubled_areas(cols, rows, simplices) != 0
        neighbours = delaunay.neighbors
        renumber = np.full(len(simplices) + 1, -1)
        renumber[:-1][nonflat] = np.arange(nonflat.sum())
        neighbours = renumber[neighbours[nonflat]]
        simplices = simplices[nonflat]
        previous = np.sort(triangles, axis=1)
        match = _match_rows(previous, np.sort(simplices, axis=1))
        old, new = match >= 0, match < 0
        triangles = simplices
        new_fit = _scan(z, valid, cols, rows, vertex_z, triangles[new], is_cancelled=is_cancelled)
        fit_next = _Fit.empty(len(triangles))
        fit_next.put(old, fit.take(match[old]))
        fit_next.put(new, new_fit)
        fit = fit_next
        has_void = fit.n_valid < fit.n_cells
        # For triangles over voids, the preferred insertion is a non-vertex valid cell next to a void.
        hole_next = _Fit.empty(len(triangles))
        hole_next.key[:] = -1.0
        hole_next.cell[:] = 0
        reuse = old & has_void
        hole_next.put(reuse, hole_fit.take(match[reuse]))
        rescan = new & has_void
        if rescan.any():
            preference = (~is_vertex, hole_bonus)
            hole_next.put(rescan, _scan(z, valid, cols, rows, vertex_z, triangles[rescan], preference, is_cancelled))
        # A cached preference may point at a cell that became a vertex since; rescan those.
        stale = reuse & is_vertex[hole_next.cell] & (hole_next.key >= 0)
        if stale.any():
            preference = (~is_vertex, hole_bonus)
            hole_next.put(stale, _scan(z, valid, cols, rows, vertex_z, triangles[stale], preference, is_cancelled))
        hole_fit = hole_next

        too_far = ~has_void & (fit.key > threshold)
        # Insert only where a triangle is worse than its neighbours: the same feature often spoils
        # adjacent triangles, and one vertex resolves it, as in one-at-a-time greedy insertion.
        score = np.append(np.where(too_far, fit.key, -1.0), -1.0)
        local_worst = too_far & (score[:-1] >= score[neighbours].max(axis=1))
        over_void = has_void & (hole_fit.key >= 0)
        if progress is not None:
            accepted = fit.n_valid[~too_far & ~over_void].sum()
            progress(100.0 * accepted / max(fit.n_valid.sum(), 1))
        # Voids first (they decide the domain), then the worst fits.
        candidates = np.concatenate([hole_fit.cell[over_void], fit.cell[local_worst]])
        priority = np.concatenate([hole_fit.key[over_void] + 2 * relief + 2, fit.key[local_worst]])
        order = np.argsort(-priority, kind="stable")
        candidates, first = np.unique(candidates[order], return_index=True)
        candidates = candidates[np.argsort(first)]
        candidates = candidates[~is_vertex[candidates]]
        if candidates.size == 0:
            converged = not too_far.any()
            break
        if max_vertices:
            room = max_vertices - len(cells)
            if room <= 0:
                break
            candidates = candidates[:room]
        cells = np.concatenate([cells, candidates])

    keep = fit.n_valid == fit.n_cells
    kept = triangles[keep]
    flip = doubled_areas(cols, rows, kept) < 0
    kept[flip] = kept[flip][:, ::-1]
    return Refinement(cols=cols, rows=rows, triangles=kept, converged=converged)
