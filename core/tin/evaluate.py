"""Independent check of a TIN against the DEM samples it approximates.

This module shares no geometry or bookkeeping with the refinement, only the generic index
helper :func:`.scan.repeated_ids`: it rasterizes every output triangle onto the cell centres
itself, in floating point with barycentric interpolation (the refinement scans in exact
integer arithmetic with plane equations), and measures the vertical distance
``|Σ(x_p, y_p) - z_p|`` of Agarwal & Suri's ε-approximation condition (Section 1) at every
valid sample.  It also reports coverage: valid samples outside every triangle, and nodata
centres inside triangles, split by whether the nodata mode allowed them (:mod:`.domain`).
"""

from dataclasses import dataclass

import numpy as np

from ..batching import batch_bounds, in_parts, thread_parts
from ..compiled import flags, lightest_part, use_compiled
from ..errors import check_cancelled
from .scan import repeated_ids

# Cells tested per vectorized batch; triangles per call of the compiled loop, and rows they span
# per batch of numpy's row crossings: numpy's arrays then stay small enough to be reused by the
# allocator rather than mapped and faulted in afresh (0.6x the time of batches of 65536
# triangles on fractal4097 at 1 %).
MAX_CELLS_PER_BATCH = 1 << 18
MAX_TRIANGLES_PER_BATCH = 1 << 16
MAX_ROWS_PER_BATCH = 1 << 15
# Triangles of the lightest part of the evaluation run on a thread of its own.
MIN_TRIANGLES_PER_THREAD = 1 << 13
# Slack, in cells, that keeps centres on an edge inside both triangles sharing it.
EDGE_SLACK = 1e-9
# Cells: a vertex this near a cell centre stands on it, as a sample of that cell.
CENTRE_SLACK = 1e-6


@dataclass(frozen=True)
class Evaluation:
    """Measured fit of a TIN.

    Attributes
    ----------
    max_error : float
        Largest vertical distance between the TIN and a valid sample it covers, in z units.
    triangle_max_error : ndarray of float64, shape (m,)
        The same per triangle, over the valid cell centres inside or on it.
    triangle_n_samples : ndarray of int64, shape (m,)
        Valid cell centres inside or on each triangle.
    n_uncovered : int
        Valid samples that are neither a vertex nor inside a triangle.
    n_nodata_inside : int
        Nodata cell centres inside or on a triangle (none in ``holes`` mode).
    triangle_n_nodata : ndarray of int64, shape (m,)
        Nodata cell centres inside or on each triangle.
    n_outside_triangles : int
        Valid samples inside no triangle, vertices of no triangle included.
    n_not_coverable : int
        Nodata centres inside or on a triangle that the nodata mode does not allow there
        (a correct TIN has none).
    """

    max_error: float
    triangle_max_error: np.ndarray
    triangle_n_samples: np.ndarray
    n_uncovered: int
    n_nodata_inside: int
    triangle_n_nodata: np.ndarray
    n_outside_triangles: int
    n_not_coverable: int


def evaluate_tin(z, valid, vertex_cols, vertex_rows, vertex_z, triangles, is_cancelled=None, coverable=None):
    """Measure the vertical error of a TIN at every valid cell centre of a grid, and its coverage.

    Parameters
    ----------
    z, valid : ndarray, shape (rows, cols)
        Elevations and the mask of valid cells.
    vertex_cols, vertex_rows : ndarray, shape (n,)
        Vertex positions in grid index space (the centre of cell ``(row, col)`` is at ``(col, row)``).
    vertex_z : ndarray, shape (n,)
        Vertex elevations.
    triangles : ndarray of int, shape (m, 3)
        Vertex ids, either orientation, non-zero area.
    is_cancelled : callable() -> bool, optional
        Polled between batches; True raises :class:`~.errors.Cancelled`.
    coverable : ndarray of bool, shape (rows, cols), optional
        Cells whose centres triangles may cover (see :func:`.domain.coverable_cells`); ``valid``
        when not given.

    Returns
    -------
    Evaluation

    Notes
    -----
    A vertex at a valid cell's centre (within ``CENTRE_SLACK`` cells) is a sample of the TIN even
    when no triangle uses it: its error ``|vertex_z - z|`` counts in ``max_error``; a vertex
    between cell centres is no sample.  Each triangle is cut by the grid rows it spans; where a
    row meets the triangle, the cell centres between the two crossings of its boundary (found in
    floating point, with a slack of ``EDGE_SLACK`` cells) are inside, and the TIN there is the
    barycentric interpolation of the vertex elevations.  Batches of triangles and
    of cells keep memory bounded.
    """
    x, y, h, triangles = _vertex_arrays(vertex_cols, vertex_rows, vertex_z, triangles)
    z_flat, valid_flat = z.ravel(), valid.ravel()
    vertex_cell = np.rint(y).astype(np.int64) * z.shape[1] + np.rint(x).astype(np.int64)
    # Only a vertex at a cell centre is that cell's sample (constraint vertices lie between them,
    # at least 1/16 cell away); the slack keeps centres read back from world coordinates.
    at_centre = np.maximum(np.abs(x - np.rint(x)), np.abs(y - np.rint(y))) <= CENTRE_SLACK
    vertex_valid = valid_flat[vertex_cell] & at_centre
    vertex_error = np.abs(h[vertex_valid] - z_flat[vertex_cell[vertex_valid]]).max(initial=0.0)
    nodata = None if valid_flat.all() else valid_flat  # None skips the validity lookups
    # Triangles by tiles of the grid share its cached rows (twice as fast on large DEMs); the
    # results do not depend on the order.
    order = _by_tile(x, y, triangles, z.shape[1])
    in_triangle = np.zeros(z.size, dtype=bool)  # set at valid cells only
    # Set at nodata cells only: none to set when every cell is valid.
    nodata_hit = np.zeros(0 if nodata is None else z.size, dtype=bool)
    triangle_max = np.zeros(len(triangles))
    triangle_count = np.zeros(len(triangles), dtype=np.int64)
    triangle_nodata = np.zeros(len(triangles), dtype=np.int64)

    compiled = use_compiled()
    if compiled:
        from .compiled_evaluate import measure_triangles

        valid_flags = flags(None if nodata is None else valid, ndim=2)
    else:  # the rows each triangle spans, in the order of the batches
        heights = np.ptp(y.take(triangles[order]), axis=1) + 1

    def measure(first, last):
        # Parts write the rows of their own triangles; the cell flags are only ever set to True.
        if compiled:
            bounds = np.append(np.arange(first, last, MAX_TRIANGLES_PER_BATCH), last)
        else:
            bounds = first + batch_bounds(heights[first:last], MAX_ROWS_PER_BATCH)
        for start, stop in zip(bounds[:-1], bounds[1:]):
            part = order[start:stop]
            if compiled:
                check_cancelled(is_cancelled)
                measure_triangles(
                    z,
                    valid_flags,
                    x,
                    y,
                    h,
                    triangles,
                    part,
                    EDGE_SLACK,
                    triangle_max,
                    triangle_count,
                    triangle_nodata,
                    in_triangle.reshape(z.shape),
                    nodata_hit.reshape(z.shape if nodata_hit.size else (0, 0)),
                )
                continue
            corners = triangles[part]
            crossings = _row_crossings(x[corners], y[corners], h[corners], z.shape)
            rows = _measured_rows(z_flat, nodata, z.shape[1], crossings, is_cancelled)
            for hit, error, count, n_cells, cell, ok in rows:
                hit = part[hit]
                triangle_max[hit] = np.maximum(triangle_max[hit], error)
                triangle_count[hit] += count
                triangle_nodata[hit] += n_cells - count
                if ok is None:
                    in_triangle[cell] = True
                else:
                    in_triangle[cell.compress(ok)] = True
                    nodata_hit[cell.compress(~ok)] = True

    in_parts(measure, thread_parts(len(triangles), lightest_part(MIN_TRIANGLES_PER_THREAD)))
    # Counted without masks of the whole grid: in_triangle holds valid cells only, nodata_hit
    # nodata cells only.
    n_outside_triangles = int(np.count_nonzero(valid_flat)) - int(np.count_nonzero(in_triangle))
    # Valid vertex cells inside no triangle are few (isolated vertices): only they are made unique.
    valid_vertex_cells = vertex_cell[vertex_valid]
    n_uncovered = n_outside_triangles - len(np.unique(valid_vertex_cells[~in_triangle[valid_vertex_cells]]))
    coverable_flat = valid_flat if coverable is None else np.asarray(coverable, dtype=bool).ravel()
    n_not_coverable = int(np.count_nonzero(nodata_hit > coverable_flat)) if nodata_hit.size else 0
    return Evaluation(
        max_error=float(max(triangle_max.max(initial=0.0), vertex_error)),
        triangle_max_error=triangle_max,
        triangle_n_samples=triangle_count,
        n_uncovered=n_uncovered,
        n_nodata_inside=int(triangle_nodata.sum()),
        triangle_n_nodata=triangle_nodata,
        n_outside_triangles=n_outside_triangles,
        n_not_coverable=n_not_coverable,
    )


def tin_at_cells(vertex_cols, vertex_rows, vertex_z, triangles, shape, is_cancelled=None):
    """The TIN's elevation at every cell centre inside or on each of its triangles, in batches.

    Parameters
    ----------
    vertex_cols, vertex_rows, vertex_z, triangles, is_cancelled
        As for :func:`evaluate_tin`; vertices may lie anywhere, not only at cell centres.
    shape : tuple of int
        ``(rows, cols)`` of the grid.

    Yields
    ------
    triangle, cell, surface : ndarray, shape (k,)
        For each (triangle, cell centre inside or on it) pair of a batch: the triangle's index,
        the cell's flat index ``row * cols + col`` and the barycentric interpolation of the
        triangle's vertex elevations there.  A centre on an edge shared by two triangles is
        reported for both.
    """
    x, y, h, triangles = _vertex_arrays(vertex_cols, vertex_rows, vertex_z, triangles)
    for group in range(0, len(triangles), MAX_TRIANGLES_PER_BATCH):
        corners = triangles[group : group + MAX_TRIANGLES_PER_BATCH]
        crossings = _row_crossings(x[corners], y[corners], h[corners], shape)
        for run_triangle, _, _, run, cell, surface in _cells_in_rows(crossings, shape[1], is_cancelled):
            yield (run_triangle + group).take(run), cell, surface


def _by_tile(x, y, triangles, ncols, tile=64):
    """The order of ``triangles`` by the ``tile`` x ``tile`` cells tile of their first corner,
    tiles row by row, stable."""
    first = triangles[:, 0]
    key = np.floor(y[first] / tile) * (ncols // tile + 1) + np.floor(x[first] / tile)
    if key.size and 0 <= key.min() and key.max() <= np.iinfo(np.uint16).max:
        key = key.astype(np.uint16)  # sorted by counting: several times faster
    return np.argsort(key, kind="stable")


def _vertex_arrays(vertex_cols, vertex_rows, vertex_z, triangles):
    return (
        np.asarray(vertex_cols, dtype=np.float64),
        np.asarray(vertex_rows, dtype=np.float64),
        np.asarray(vertex_z, dtype=np.float64),
        np.asarray(triangles, dtype=np.int64).reshape(-1, 3),
    )


def _cells_in_rows(crossings, ncols, is_cancelled):
    """The cell centres of the rows of :func:`_row_crossings`, in batches of about
    MAX_CELLS_PER_BATCH cells.

    Yields, per batch, the triangle, the number of cells and the batch position of the first
    cell of each row run, then the run, the flat id and the TIN's elevation of each cell.
    """
    triangle, row, first, last, base, slope = crossings
    width = last - first + 1
    bounds = batch_bounds(width, MAX_CELLS_PER_BATCH)
    for start, stop in zip(bounds[:-1], bounds[1:]):
        check_cancelled(is_cancelled)
        part = slice(start, stop)
        n = width[part]
        # Each cell's run, then gathers by it: cheaper than repeating every per-run array.
        run = repeated_ids(n)
        run_start = np.cumsum(n) - n
        offset = np.arange(len(run))
        offset -= run_start.take(run)
        cell = (row[part] * ncols + first[part]).take(run)
        cell += offset
        surface = slope[part].take(run)
        surface *= offset
        surface += (base[part] + slope[part] * first[part]).take(run)
        yield triangle[part], n, run_start, run, cell, surface


def _measured_rows(z_flat, valid_flat, ncols, crossings, is_cancelled):
    """Measure the rows of :func:`_row_crossings` in batches of about MAX_CELLS_PER_BATCH cells.

    ``valid_flat`` is None when every cell is valid.  Yields, per batch, the triangles met, their
    largest error, valid-cell count and cell count in the batch, the flat ids of the cells
    inside, and which of those are valid (None when every cell is).
    """
    for triangle, n, run_start, _, cell, surface in _cells_in_rows(crossings, ncols, is_cancelled):
        error = surface
        error -= z_flat.take(cell)
        np.abs(error, out=error)
        # Rows of one triangle are consecutive: reduce per triangle from where its first row starts.
        new_triangle = np.flatnonzero(np.diff(triangle, prepend=-1))
        starts = run_start.take(new_triangle)
        n_cells = np.add.reduceat(n, new_triangle)
        if valid_flat is None:
            ok, count = None, n_cells
        else:
            ok = valid_flat.take(cell)
            np.copyto(error, 0.0, where=~ok)
            count = np.add.reduceat(ok, starts, dtype=np.int64)
        yield triangle[new_triangle], np.maximum.reduceat(error, starts), count, n_cells, cell, ok


def _row_crossings(tx, ty, th, shape):
    """Where grid rows cross triangles ``(tx, ty)`` (m x 3) with vertex elevations ``th``.

    Returns, for each (triangle, row) that holds at least one cell centre, the triangle, the row,
    the first and last column inside, and the TIN along that row as ``base + slope * col``.
    """
    # Name the vertices top (a), middle (b) and bottom (c) by row: a row crosses the long edge
    # a-c and, above b, the edge a-b, below it b-c.
    order = np.argsort(ty, axis=1, kind="stable")
    (xa, xb, xc), (ya, yb, yc) = np.take_along_axis(tx, order, 1).T, np.take_along_axis(ty, order, 1).T
    step_ac = (xc - xa) / (yc - ya)
    step_ab = np.divide(xb - xa, yb - ya, out=np.zeros_like(xa), where=yb != ya)
    step_bc = np.divide(xc - xb, yc - yb, out=np.zeros_like(xa), where=yc != yb)
    top = np.maximum(np.ceil(ya - EDGE_SLACK), 0).astype(np.int64)
    bottom = np.minimum(np.floor(yc + EDGE_SLACK), shape[0] - 1).astype(np.int64)
    heights = np.maximum(bottom - top + 1, 0)  # 0 for a triangle above or below the grid
    triangle = repeated_ids(heights)
    row = (top - (np.cumsum(heights) - heights)).take(triangle)
    row += np.arange(triangle.size)
    below_a, row_yb, row_xb = row - ya.take(triangle), yb.take(triangle), xb.take(triangle)
    long_edge = xa.take(triangle) + step_ac.take(triangle) * below_a
    # A row within the slack of b passes through b: this keeps nearly flat edges from rounding
    # noise in the vertex positions.
    above = row < row_yb - EDGE_SLACK
    below = row > row_yb + EDGE_SLACK
    short_edge = np.where(
        above,
        xa.take(triangle) + step_ab.take(triangle) * below_a,
        np.where(below, row_xb + step_bc.take(triangle) * (row - row_yb), row_xb),
    )
    first = np.maximum(np.ceil(np.minimum(long_edge, short_edge) - EDGE_SLACK), 0).astype(np.int64)
    last = np.minimum(np.floor(np.maximum(long_edge, short_edge) + EDGE_SLACK), shape[1] - 1).astype(np.int64)
    keep = last >= first
    triangle, row, first, last = triangle.compress(keep), row.compress(keep), first.compress(keep), last.compress(keep)
    # The barycentric interpolation sum_i w_i(x, y) h_i is linear: h = p + q x + r y.
    x0, y0, h0 = tx[:, 0], ty[:, 0], th[:, 0]
    e1x, e1y, e1h = tx[:, 1] - x0, ty[:, 1] - y0, th[:, 1] - h0
    e2x, e2y, e2h = tx[:, 2] - x0, ty[:, 2] - y0, th[:, 2] - h0
    det = e1x * e2y - e2x * e1y
    # w1 = ((x - x0) e2y - e2x (y - y0)) / det,  w2 = (e1x (y - y0) - (x - x0) e1y) / det
    q = (e2y * e1h - e1y * e2h) / det
    r = (e1x * e2h - e2x * e1h) / det
    p = h0 - q * x0 - r * y0
    return triangle, row, first, last, p.take(triangle) + r.take(triangle) * row, q.take(triangle)
