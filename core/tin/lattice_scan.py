"""The refinement's scan: each triangle's worst cell, over the DEM or a sparse lattice of it.

:func:`scan_triangles` scores every cell centre inside or on each triangle (the row runs of
:mod:`.scan`) and keeps, per triangle, the largest key and its cell, with counts of the cells and
of the coverable ones: a :class:`TriangleScan`.  The key is the vertical distance to the
triangle's plane, or, for the preferred insertion over voids, the cell's depth in the triangle.
A :class:`Lattice` of stride > 1 holds every stride-th row and column, for the first, sparse scan
of large triangles (:func:`coarse_strides`).  The loops of the distance scan and of the strides
have compiled twins in :mod:`.compiled_scan`, with the same results.
"""

from dataclasses import dataclass

import numpy as np

from ..batching import batch_bounds, in_parts, thread_parts
from ..compiled import flags, lightest_part, twin
from ..errors import check_cancelled
from .scan import doubled_areas, planes, repeated_ids, row_spans, segment_max, tiny_cells

# Cells scored cell by cell per vectorized batch (scan buffers of about 60 bytes per cell).
MAX_CELLS_PER_CHUNK = 1 << 17
# Triangles per call of the compiled scan, and row runs per batch of numpy's (run buffers of
# about 250 bytes per run): numpy's arrays then stay small enough to be reused by the allocator
# rather than mapped afresh and faulted in page by page (the numpy scans of fractal4097 at 0.2 %
# took 0.73x the time of batches of 65536 triangles).
MAX_TRIANGLES_PER_SCAN = 1 << 16
MAX_RUNS_PER_SCAN = 1 << 15
# The least number of runs worth a step of their own when runs are scored position by position
# (fewer are scored cell by cell: a step costs some microseconds whatever its size).
MIN_RUNS_PER_POSITION = 1 << 11
# Triangles of the lightest part of a scan run on a thread of its own (the refinement's scans
# visit some tens of cells per triangle: large triangles go to sparse lattices first).
MIN_TRIANGLES_PER_THREAD = 1 << 9
# Large triangles are scanned first on a sparse lattice of about this many cells.
COARSE_SAMPLES = 64
MAX_COARSE_STRIDE = 64


_compiled = twin(__package__, "compiled_scan")


@dataclass
class TriangleScan:
    """Per-triangle scan results: the largest key, the cell holding it, and counts of the
    coverable cells and of all cells inside."""

    key: np.ndarray
    cell: np.ndarray
    n_coverable: np.ndarray
    n_cells: np.ndarray

    def take(self, index):
        return TriangleScan(self.key[index], self.cell[index], self.n_coverable[index], self.n_cells[index])

    def put(self, index, other):
        for name in ("key", "cell", "n_coverable", "n_cells"):
            getattr(self, name)[index] = getattr(other, name)

    @classmethod
    def empty(cls, size):
        """A fit of ``size`` triangles with no cell: key -1, cell 0, no counts."""
        return cls(np.full(size, -1.0), np.zeros(size, np.int64), np.zeros(size, np.int64), np.zeros(size, np.int64))


@dataclass(frozen=True)
class Lattice:
    """The DEM cells whose row and column are multiples of ``stride``, as views of the DEM.

    ``z``, ``valid`` (None when every cell is valid), ``coverable`` (None when every cell is) and
    ``coast`` (valid cells with a nodata neighbour in the DEM; None when every cell is valid)
    are flat: lattice cell ``(i, j)``, DEM cell ``(stride i, stride j)``, has the flat id
    ``i ncols + j``, and the DEM's flat id is ``stride`` times it.  So the lattice of stride
    ``s`` is every ``s``-th element of the flat DEM, a view that copies nothing (with gaps in
    the ids past the lattice's last column), and ``ncols`` is the DEM's width ``grid_ncols``.
    """

    z: np.ndarray
    valid: np.ndarray
    coverable: np.ndarray
    coast: np.ndarray
    ncols: int
    stride: int
    grid_ncols: int

    @classmethod
    def of(cls, z, valid, coverable, coast=None, stride=1):
        """The lattice of ``stride`` over the DEM arrays (shape (rows, cols)); they are copied
        only when not C-contiguous."""

        def every_stride_th(grid):
            return None if grid is None else np.ascontiguousarray(grid).ravel()[::stride]

        return cls(
            z=every_stride_th(z),
            valid=every_stride_th(valid),
            coverable=every_stride_th(coverable),
            coast=every_stride_th(coast),
            ncols=z.shape[1],
            stride=stride,
            grid_ncols=z.shape[1],
        )

    def grid_cells(self, cells):
        """Flat DEM ids of flat lattice ids ``cells``."""
        return cells if self.stride == 1 else cells * self.stride

    def subsample(self, flags):
        """The lattice's share of flat per-cell DEM ``flags`` (a view)."""
        return flags[:: self.stride]


class _Runs:
    """Row runs of lattice cells with the plane of their triangle, ready to score cell by cell.

    Run ``r`` covers the flat lattice cells ``first[r] + k`` for ``k < length[r]``, where the
    plane is ``base[r] + slope[r] * k``; with ``base`` and ``slope`` of shape (runs, 3), the three
    barycentric weights of the triangle instead, whose smallest is the key.
    """

    def __init__(self, first, length, base, slope):
        self.first, self.length, self.base, self.slope = first, length, base, slope

    def maxima(self, start, stop, lattice, preference, is_cancelled=None):
        """The largest key of each of the runs ``start..stop`` and their counts of coverable cells
        (None when the whole grid is).

        Cells are scored position by position along the runs while many runs are that long: the
        ``k``-th cells of the runs longer than ``k`` at once, in arrays of runs that stay in cache
        and need no gathers by run (0.85x the time of scoring every cell by cell, on the scans of
        a 4097² DEM at 1 % and of a 600² one at 0.2 %).  The ends of the longest runs are scored
        cell by cell (:meth:`cellwise`)."""
        count = stop - start
        if count < MIN_RUNS_PER_POSITION:
            return self.cellwise(np.arange(start, stop), lattice, preference, is_cancelled)
        length = self.length[start:stop]
        # Longest first, so that the runs longer than k are a prefix (a counting sort; runs past
        # 65535 cells tie, and only the cell by cell scoring reaches their ends).
        order = np.argsort((65535 - np.minimum(length, 65535)).astype(np.uint16), kind="stable")
        first, base, slope = (values[start:stop].take(order, axis=0) for values in (self.first, self.base, self.slope))
        longer = count - np.cumsum(np.bincount(length))  # runs longer than k, by k
        best = np.full(count, -np.inf)
        covered = None if lattice.coverable is None else np.zeros(count, dtype=np.int64)
        k = 0
        while longer[k] >= MIN_RUNS_PER_POSITION:
            check_cancelled(is_cancelled)
            n = longer[k]
            cell = first[:n] + k
            key, inside = _usable_keys(_raw_keys(base[:n], slope[:n], k, lattice, cell), cell, lattice, preference)
            np.maximum(best[:n], key, out=best[:n])
            if covered is not None:
                covered[:n] += inside
            k += 1
        n = longer[k]
        if n:
            rest, rest_covered = self.cellwise(start + order[:n], lattice, preference, is_cancelled, skip=k)
            np.maximum(best[:n], rest, out=best[:n])
            if covered is not None:
                covered[:n] += rest_covered
        return _unsorted(order, best), None if covered is None else _unsorted(order, covered)

    def cellwise(self, select, lattice, preference, is_cancelled=None, skip=0):
        """:meth:`maxima` of runs ``select`` (an index array) but their first ``skip`` cells,
        scored cell by cell in batches of ``MAX_CELLS_PER_CHUNK``; ``is_cancelled`` is polled
        between them."""
        best = np.empty(len(select))
        covered = None if lattice.coverable is None else np.empty(len(select), dtype=np.int64)
        bounds = batch_bounds(self.length[select] - skip, MAX_CELLS_PER_CHUNK)
        for start, stop in zip(bounds[:-1], bounds[1:]):
            check_cancelled(is_cancelled)
            key, _, starts, inside = self.keys(select[start:stop], lattice, preference, skip)
            best[start:stop] = np.maximum.reduceat(key, starts)
            if covered is not None:
                covered[start:stop] = np.add.reduceat(inside, starts, dtype=np.int64)
        return best, covered

    def keys(self, select, lattice, preference, skip=0):
        """Keys of the cells of runs ``select`` (an index array) but their first ``skip``, their
        flat lattice ids, the run starts, and which cells are coverable (None when the whole
        grid is)."""
        length = self.length[select] - skip if skip else self.length[select]
        starts = np.cumsum(length) - length
        # Each cell's run, then gathers by it (``take``: faster than indexing): cheaper than
        # repeating every per-run array.
        run = repeated_ids(length)
        position = np.arange(len(run))
        k = position - starts.take(run)
        if skip:
            k += skip
        cell = (self.first[select] - starts).take(run)
        cell += position
        if skip:
            cell += skip
        raw = _raw_keys(self.base[select].take(run, axis=0), self.slope[select].take(run, axis=0), k, lattice, cell)
        key, inside = _usable_keys(raw, cell, lattice, preference)
        return key, cell, starts, inside


def _unsorted(order, values):
    """``values`` given in ``order`` put back in the original order."""
    out = np.empty_like(values)
    out[order] = values
    return out


def _raw_keys(base, slope, k, lattice, cell):
    """Keys of cells ``cell`` (flat lattice ids) at position ``k`` of their runs, whose planes
    (or barycentric weights) are ``base`` and ``slope`` (:class:`_Runs`), before
    :func:`_usable_keys`."""
    if base.ndim == 2:
        return np.min([base[:, j] + slope[:, j] * k for j in range(3)], axis=0)
    # In place: a temporary of the cells' size costs about as much as the arithmetic.
    key = slope * k
    key += base
    key -= _at(lattice.z, cell)
    np.abs(key, out=key)
    return key


def _at(values, cell):
    """``values[cell]`` for flat ids ``cell`` known to be in range: ``take`` without its bounds
    errors is faster than indexing on a contiguous array, but copies a strided one (a sparse
    lattice) whole."""
    if values.flags.c_contiguous:
        return values.take(cell, mode="clip")
    return values[cell]


def _usable_keys(key, cell, lattice, preference):
    """Raw keys of ``cell`` (flat lattice ids) made the keys of :func:`scan_triangles`: the bonus
    with a preference, -1 where the cell may not be chosen; and which cells are coverable
    (None when the whole grid is)."""
    inside = None if lattice.coverable is None else _at(lattice.coverable, cell)
    if preference is None:
        usable = None if lattice.valid is None else _at(lattice.valid, cell)
    else:
        eligible, taken, bonus = preference
        if bonus is not None:
            key += _at(bonus, cell)
        usable = ~_at(taken, lattice.grid_cells(cell))
        if eligible is not None:
            usable &= _at(eligible, cell)
    if usable is not None:
        key[~usable] = -1.0
    return key, inside


def scan_triangles(lattice, cols, rows, vertex_z, corners, preference=None, is_cancelled=None):
    """Scan the triangles ``corners`` (vertex ids, m x 3) over the cells of ``lattice``, in
    batches of ``MAX_TRIANGLES_PER_SCAN`` (compiled) or of ``MAX_RUNS_PER_SCAN`` row runs
    (numpy); a :class:`TriangleScan` of them.

    The key of a cell is its vertical distance to the triangle's plane, -1 for nodata cells.  With
    ``preference = (eligible, taken, bonus)`` the key is ``depth + bonus`` on eligible cells that
    are not taken and -1 elsewhere, where the depth is the cell's smallest barycentric weight:
    the deepest cell splits the triangle most evenly (fewer vertices along voids than choosing
    by vertical distance).  ``eligible`` and ``bonus`` (True adds 1) are flat over the lattice
    (None: every cell, no bonus), ``taken`` flat over the DEM.  On a lattice of stride > 1 the
    key is a lower bound of the full scan's, and the counts are of lattice cells.  Cells are
    returned as flat ids of the DEM.  ``is_cancelled`` is polled between batches.  Parts of the
    triangles run on threads at once (:func:`..batching.thread_parts`).
    """
    if _compiled() is not None and preference is None:
        heights = None
    else:  # the rows each triangle spans, at most its runs
        corner_rows = rows.take(corners)
        heights = (corner_rows.max(axis=1) - corner_rows.min(axis=1)) // lattice.stride + 1

    def batches(first, last):
        if heights is None:
            return np.append(np.arange(first, last, MAX_TRIANGLES_PER_SCAN), last)
        return first + batch_bounds(heights[first:last], MAX_RUNS_PER_SCAN)

    def scan_part(first, last):
        bounds = batches(first, last)
        for start, stop in zip(bounds[:-1], bounds[1:]):
            part = slice(start, stop)
            fit.put(part, _scan(lattice, cols, rows, vertex_z, corners[part], preference, is_cancelled))

    parts = thread_parts(len(corners), lightest_part(MIN_TRIANGLES_PER_THREAD))
    if len(parts) == 2 and len(batches(0, len(corners))) <= 2:  # one batch: its scan as it is
        return _scan(lattice, cols, rows, vertex_z, corners, preference, is_cancelled)
    fit = TriangleScan.empty(len(corners))
    in_parts(scan_part, parts)
    return fit


def _scan(lattice, cols, rows, vertex_z, triangles, preference=None, is_cancelled=None):
    """:func:`scan_triangles` of one batch of triangles."""
    if len(triangles) == 0:
        return TriangleScan.empty(0)
    compiled = _compiled()
    if compiled is not None and preference is None:
        check_cancelled(is_cancelled)
        key, cell, n_coverable, n_cells, _ = compiled.scan_distances(
            lattice.z,
            flags(lattice.valid),
            flags(lattice.coverable),
            lattice.ncols,
            lattice.stride,
            lattice.grid_ncols,
            cols,
            rows,
            vertex_z,
            np.ascontiguousarray(triangles, dtype=np.int64),
        )
        return TriangleScan(key, cell, n_coverable, n_cells)
    if lattice.stride == 1:
        tiny = np.abs(doubled_areas(cols, rows, triangles)) <= 2
        if tiny.any():
            small, large = np.flatnonzero(tiny), np.flatnonzero(~tiny)
            fit = TriangleScan.empty(len(triangles))
            fit.put(small, _scan_tiny(lattice, cols, rows, vertex_z, triangles[small], preference))
            if len(large):
                fit.put(large, _scan_runs(lattice, cols, rows, vertex_z, triangles[large], preference, is_cancelled))
            return fit
    return _scan_runs(lattice, cols, rows, vertex_z, triangles, preference, is_cancelled)


def _scan_runs(lattice, cols, rows, vertex_z, triangles, preference, is_cancelled):
    """:func:`_scan` of triangles row run by row run (:func:`.scan.row_spans`)."""
    a, b, c = planes(cols, rows, _at(vertex_z, triangles), triangles)
    stride = lattice.stride
    triangle, row, lo, hi = row_spans(cols, rows, triangles, row_step=stride)
    if stride != 1:
        lo, hi = -((-lo) // stride) * stride, hi // stride * stride
        keep = hi >= lo
        triangle, row, lo, hi = triangle[keep], row[keep], lo[keep], hi[keep]
        if len(row) == 0:
            return TriangleScan.empty(len(triangles))
    if preference is not None:
        # Depth in the triangle: three barycentric weights, each linear along a run.
        hats = [planes(cols, rows, np.tile(np.eye(3)[j], (len(triangles), 1)), triangles) for j in range(3)]
        base = np.column_stack([hb[triangle] * row + hc[triangle] + ha[triangle] * lo for ha, hb, hc in hats])
        slope = np.column_stack([ha[triangle] * stride for ha, _, _ in hats])
    else:
        a = a.take(triangle)
        base, slope = b.take(triangle) * row + c.take(triangle) + a * lo, a * stride
    if stride == 1:  # no divisions: they cost as much as the rest of the run arithmetic
        runs = _Runs(first=row * lattice.ncols + lo, length=hi - lo + 1, base=base, slope=slope)
    else:
        runs = _Runs(
            first=(row // stride) * lattice.ncols + lo // stride, length=(hi - lo) // stride + 1, base=base, slope=slope
        )
    run_key = np.empty(len(row))
    run_coverable = runs.length.copy()
    # In chunks of runs: a batch of one tall triangle may hold more.
    for start in range(0, len(row), MAX_RUNS_PER_SCAN):
        stop = min(start + MAX_RUNS_PER_SCAN, len(row))
        run_key[start:stop], covered = runs.maxima(start, stop, lattice, preference, is_cancelled)
        if covered is not None:
            run_coverable[start:stop] = covered
    triangle_starts = np.flatnonzero(np.diff(triangle, prepend=-1))
    key, best_run = segment_max(run_key, triangle_starts)
    # The worst cell of each triangle lies in its best run: score those runs again for the argmax.
    best_key, best_cell, starts, _ = runs.keys(best_run, lattice, preference)
    segment = repeated_ids(runs.length[best_run])
    _, where = segment_max(best_key, starts, segment)
    best_cell = lattice.grid_cells(best_cell[where])
    # Subsampling may miss thin triangles altogether: they keep the empty fit.
    fit = TriangleScan.empty(len(triangles))
    fit.put(
        triangle[triangle_starts],
        TriangleScan(
            key=key,
            cell=best_cell,
            n_coverable=np.add.reduceat(run_coverable, triangle_starts),
            n_cells=np.add.reduceat(runs.length, triangle_starts),
        ),
    )
    return fit


def _scan_tiny(lattice, cols, rows, vertex_z, triangles, preference):
    """:func:`_scan` of triangles of doubled area 1 or 2 (full resolution), whose cells are their
    corners and perhaps an edge midpoint (:func:`.scan.tiny_cells`)."""
    col, row, count = tiny_cells(cols, rows, triangles)  # 4 x m, point by point
    cell = row * lattice.ncols + col
    if preference is None:
        a, b, c = planes(cols, rows, _at(vertex_z, triangles), triangles)
        key = a * col
        key += b * row
        key += c
        key -= _at(lattice.z, cell)
        np.abs(key, out=key)
    else:
        hats = [planes(cols, rows, np.tile(np.eye(3)[j], (len(triangles), 1)), triangles) for j in range(3)]
        key = np.min([ha * col + hb * row + hc for ha, hb, hc in hats], axis=0)
    key, inside = _usable_keys(key, cell, lattice, preference)
    # The first point with the largest key (``argmax``; keys are never NaN).  The fourth point
    # repeats the first corner where there is no midpoint: maxima are unchanged.
    top, best = key[0], np.zeros(len(triangles), dtype=np.int64)
    for point in range(1, 4):
        better = key[point] > top
        top = np.where(better, key[point], top)
        best[better] = point
    n_coverable = count if inside is None else (inside & (np.arange(4)[:, None] < count)).sum(axis=0)
    cell = cell.take(best * len(triangles) + np.arange(len(triangles)))
    return TriangleScan(key=top, cell=cell, n_coverable=n_coverable, n_cells=count)


def coarse_strides(cols, rows, corners):
    """Sampling stride for a first, sparse scan of the triangles ``corners`` (vertex ids, m x 3,
    counter-clockwise) of vertices ``cols, rows``: a power of two that leaves about
    COARSE_SAMPLES cells, or 1 (no sparse scan) for triangles too small to gain from one."""
    compiled = _compiled()
    if compiled is not None:
        return compiled.coarse_strides(cols, rows, corners, COARSE_SAMPLES, MAX_COARSE_STRIDE)
    ratio = np.maximum(doubled_areas(cols, rows, corners) / (2.0 * COARSE_SAMPLES), 1.0)
    return np.minimum(2 ** np.floor(0.5 * np.log2(ratio)), MAX_COARSE_STRIDE).astype(np.int64)
