"""The refinement's scans as compiled loops (:mod:`..compiled`): each triangle's cells visited once.

The loops repeat the arithmetic of :mod:`.scan` and :mod:`.lattice_scan` operation for
operation (the same planes, the same exact row crossings, cells in the same order, ties broken
the same way), so they return the same floats as the numpy code; they only skip building the
arrays of all (triangle, run, cell) triples.  They visit the triangles tile by tile
(:func:`tile_order`), from corners gathered beforehand (:func:`gathered_corners`): the loops are
bound by waiting for memory, not by arithmetic.  Import this module only when
:func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import math

import numpy as np

from ..compiled import jit

# The loops visit triangles and stars tile by tile of this many DEM rows and columns, so that
# neighbours share the cached rows of the DEM and their corners.  No result depends on the order.
TILE_CELLS = 64


@jit
def grown(values, size):
    """``values`` with room for ``size`` entries (at least doubled when it grows)."""
    if size <= values.size:
        return values
    larger = np.empty(max(size, 2 * values.size), values.dtype)
    larger[: values.size] = values
    return larger


@jit
def tile_order(cols, rows, vertices):
    """Indices that visit items tile by tile of :data:`TILE_CELLS` x :data:`TILE_CELLS` cells,
    by the tile of each item's vertex in ``vertices``, tiles row by row, items in their order
    within a tile (a stable counting sort)."""
    m = vertices.size
    tile_row, tile_col = np.empty(m, np.int64), np.empty(m, np.int64)
    for k in range(m):
        tile_row[k], tile_col[k] = rows[vertices[k]] // TILE_CELLS, cols[vertices[k]] // TILE_CELLS
    tile_cols = tile_col.max() + 1 if m else 1
    start = np.zeros(tile_cols * (tile_row.max() + 1 if m else 1) + 1, np.int64)
    for k in range(m):
        start[tile_row[k] * tile_cols + tile_col[k] + 1] += 1
    for k in range(1, start.size):
        start[k] += start[k - 1]
    order = np.empty(m, np.int64)
    for k in range(m):
        tile = tile_row[k] * tile_cols + tile_col[k]
        order[start[tile]] = k
        start[tile] += 1
    return order


@jit
def gathered_corners(cols, rows, heights, corners, triangles):
    """The ``cols, rows, heights`` of the corners of ``triangles`` (rows of ``corners``, vertex
    ids, w per row), each with corners of its own: row ``triangles[j]`` has corners
    ``w j, ..., w j + w - 1``.

    The long loops that follow then read in order: a gather in a short loop overlaps its cache
    misses, a long loop body does not (a full scan of a 4097² DEM's TIN ran twice as fast).
    """
    m, width = triangles.size, corners.shape[1]
    corner_cols, corner_rows = np.empty(width * m, np.int64), np.empty(width * m, np.int64)
    corner_heights = np.empty(width * m)
    for j in range(m):
        for k in range(width):
            v, at = corners[triangles[j], k], width * j + k
            corner_cols[at], corner_rows[at], corner_heights[at] = cols[v], rows[v], heights[v]
    return corner_cols, corner_rows, corner_heights


@jit
def unsorted(order, values):
    """``values`` given in ``order`` (of :func:`tile_order`) put back in the original order."""
    out = np.empty_like(values)
    for j in range(order.size):
        out[order[j]] = values[j]
    return out


@jit
def plane(cols, rows, i0, i1, i2, h0, h1, h2):
    """``(a, b, c)`` of ``h = a col + b row + c`` through heights ``h0, h1, h2`` at vertices
    ``i0, i1, i2`` (:func:`.scan.planes`)."""
    x0, y0 = float(cols[i0]), float(rows[i0])
    ux, uy, uh = float(cols[i1]) - x0, float(rows[i1]) - y0, h1 - h0
    vx, vy, vh = float(cols[i2]) - x0, float(rows[i2]) - y0, h2 - h0
    normal_z = ux * vy - uy * vx
    a = -(uy * vh - uh * vy) / normal_z
    b = -(uh * vx - ux * vh) / normal_z
    return a, b, h0 - a * x0 - b * y0


@jit
def _by_row(xa, xb, xc, ya, yb, yc):
    """The corners ordered by row with :func:`.scan._by_row`'s three compare-and-swap steps."""
    if ya > yb:
        xa, xb, ya, yb = xb, xa, yb, ya
    if yb > yc:
        xb, xc, yb, yc = xc, xb, yc, yb
    if ya > yb:
        xa, xb, ya, yb = xb, xa, yb, ya
    return xa, xb, xc, ya, yb, yc


@jit
def row_spans(x0, y0, x1, y1, x2, y2, row_step, out, at=0):
    """:func:`.scan.row_spans` of one triangle: writes ``row, lo, hi`` of its non-empty runs on
    rows that are multiples of ``row_step`` into ``out`` (k x 3 from row ``at``, large enough)
    and returns k."""
    xa, xb, xc, ya, yb, yc = _by_row(x0, x1, x2, y0, y1, y2)
    top = math.ceil(ya / row_step) * row_step
    height = max(math.floor((yc - top) / row_step) + 1, 0.0)
    short_left = (xb - xa) * (yc - ya) - (xc - xa) * (yb - ya) < 0
    n = 0
    for i in range(int(height)):
        row = top + row_step * i
        long_edge = (xc - xa) * (row - ya) / (yc - ya) + xa
        if row < yb:
            short_edge = (xb - xa) * (row - ya) / (yb - ya) + xa
        elif row > yb:
            short_edge = (xc - xb) * (row - yb) / (yc - yb) + xb
        else:
            short_edge = xb
        if short_left:
            lo, hi = math.ceil(short_edge), math.floor(long_edge)
        else:
            lo, hi = math.ceil(long_edge), math.floor(short_edge)
        if hi >= lo:
            out[at + n, 0], out[at + n, 1], out[at + n, 2] = int(row), int(lo), int(hi)
            n += 1
    return n


@jit
def doubled_area(cols, rows, i0, i1, i2):
    """:func:`.scan.doubled_areas` of one triangle (int64)."""
    return (cols[i1] - cols[i0]) * (rows[i2] - rows[i0]) - (cols[i2] - cols[i0]) * (rows[i1] - rows[i0])


@jit
def coarse_strides(cols, rows, corners, samples, largest):
    """:func:`.lattice_scan.coarse_strides` of the triangles ``corners``, in integers: the
    largest power of two ``s`` up to ``largest`` whose ``s²`` cells of a doubled area of ``2
    samples s²`` the triangle covers, or 1 (the floor of half the base-2 logarithm of the area's
    ratio to ``2 samples``, exactly)."""
    stride = np.ones(corners.shape[0], np.int64)
    for t in range(corners.shape[0]):
        area = doubled_area(cols, rows, corners[t, 0], corners[t, 1], corners[t, 2])
        while stride[t] < largest and 2 * samples * (2 * stride[t]) ** 2 <= area:
            stride[t] *= 2
    return stride


@jit
def triangle_spans(cols, rows, i0, i1, i2, row_step, spans):
    """:func:`row_spans` of triangle ``i0, i1, i2`` into ``spans``, grown to the triangle's rows
    when too small; returns the number of runs and ``spans``."""
    height = max(rows[i0], rows[i1], rows[i2]) - min(rows[i0], rows[i1], rows[i2]) + 1
    if spans.shape[0] < height:
        spans = np.empty((height, 3), np.int64)
    n = row_spans(
        float(cols[i0]),
        float(rows[i0]),
        float(cols[i1]),
        float(rows[i1]),
        float(cols[i2]),
        float(rows[i2]),
        float(row_step),
        spans,
    )
    return n, spans


@jit
def scan_distances(z, valid, coverable, ncols, stride, grid_ncols, cols, rows, vertex_z, triangles):
    """Each triangle's largest vertical distance from its plane to a valid lattice cell, as
    :func:`.lattice_scan.scan_triangles` without a preference computes it.

    Parameters
    ----------
    z, valid, coverable : ndarray, flat over the lattice
        The lattice's elevations and masks; ``valid`` and ``coverable`` of size 0 when every
        cell is.
    ncols, stride, grid_ncols : int
        Lattice width, its stride in DEM cells, and the DEM's width.
    cols, rows, vertex_z, triangles
        The triangulation's vertices (grid index space), their elevations, and the triangles
        to scan (m x 3 vertex ids).

    Returns
    -------
    key, cell, n_coverable, n_cells : ndarray, shape (m,)
        The fields of :class:`.lattice_scan.TriangleScan`; ``cell`` is a flat DEM id.
    touched : float
        The sum of the elevations read ahead, returned only so that the
        reads are made.
    """
    m = triangles.shape[0]
    # Filled in tile order, returned in the triangles' order.
    key = np.full(m, -1.0)
    cell = np.zeros(m, np.int64)
    n_coverable = np.zeros(m, np.int64)
    n_cells = np.zeros(m, np.int64)
    all_valid, all_coverable = valid.size == 0, coverable.size == 0
    tiny_col, tiny_row = np.empty(4, np.int64), np.empty(4, np.int64)
    order = tile_order(cols, rows, triangles[:, 0])
    corner_cols, corner_rows, corner_z = gathered_corners(cols, rows, vertex_z, triangles, order)
    # The row runs of this triangle and of the next, in two halves of one buffer tall enough for
    # any: no arrays are made, swapped or passed per triangle (each would cost reference counts).
    tallest = 1
    for t in range(m):
        i0, i1, i2 = 3 * t, 3 * t + 1, 3 * t + 2
        tallest = max(
            tallest,
            max(corner_rows[i0], corner_rows[i1], corner_rows[i2])
            - min(corner_rows[i0], corner_rows[i1], corner_rows[i2])
            + 1,
        )
    runs = np.empty((2 * tallest, 3), np.int64)
    touched = 0.0
    n_ahead = -1
    for t in range(-1, m):
        n, half = n_ahead, (t % 2) * tallest
        # The next triangle's runs, -1 for a tiny one (:func:`tiny_cells`) or past the end, and
        # the DEM read at the ends of its runs on the full lattice: its rows are on their way from
        # memory while this one is scanned (0.75x the time of a 4097² DEM's rescans).
        n_ahead, j0 = -1, 3 * t + 3
        if t + 1 < m and not (stride == 1 and abs(doubled_area(corner_cols, corner_rows, j0, j0 + 1, j0 + 2)) <= 2):
            at = tallest - half
            n_ahead = row_spans(
                float(corner_cols[j0]),
                float(corner_rows[j0]),
                float(corner_cols[j0 + 1]),
                float(corner_rows[j0 + 1]),
                float(corner_cols[j0 + 2]),
                float(corner_rows[j0 + 2]),
                float(stride),
                runs,
                at,
            )
            if stride == 1:
                for q in range(at, at + n_ahead):
                    touched += z[runs[q, 0] * ncols + runs[q, 1]] + z[runs[q, 0] * ncols + runs[q, 2]]
        if t < 0:
            continue
        i0, i1, i2 = 3 * t, 3 * t + 1, 3 * t + 2
        a, b, c = plane(corner_cols, corner_rows, i0, i1, i2, corner_z[i0], corner_z[i1], corner_z[i2])
        best, best_cell, covered, count = -np.inf, 0, 0, 0
        if n < 0:
            # :func:`.lattice_scan._scan_tiny`: the corners, then an edge midpoint (or the first corner).
            count = tiny_cells(corner_cols, corner_rows, i0, i1, i2, tiny_col, tiny_row)
            for p in range(4):
                at = tiny_row[p] * ncols + tiny_col[p]
                distance = abs(a * tiny_col[p] + b * tiny_row[p] + c - z[at])
                if not (all_valid or valid[at]):
                    distance = -1.0
                if distance > best:
                    best, best_cell = distance, at
                if p < count and (all_coverable or coverable[at]):
                    covered += 1
        else:
            for q in range(half, half + n):
                row, lo, hi = runs[q, 0], runs[q, 1], runs[q, 2]
                # Integer division costs tens of cycles: none on the full lattice.
                if stride == 1:
                    first, length = row * ncols + lo, hi - lo + 1
                else:
                    lo, hi = -((-lo) // stride) * stride, hi // stride * stride
                    if hi < lo:
                        continue
                    first, length = (row // stride) * ncols + lo // stride, (hi - lo) // stride + 1
                base = b * row + c + a * lo
                slope = a * stride
                for k in range(length):
                    at = first + k
                    distance = abs(base + slope * k - z[at])
                    if not (all_valid or valid[at]):
                        distance = -1.0
                    if distance > best:
                        best, best_cell = distance, row * grid_ncols + lo + k * stride
                    if all_coverable or coverable[at]:
                        covered += 1
                count += length
        if count:
            key[t], cell[t], n_coverable[t], n_cells[t] = best, best_cell, covered, count
    return unsorted(order, key), unsorted(order, cell), unsorted(order, n_coverable), unsorted(order, n_cells), touched


@jit
def tiny_cells(cols, rows, i0, i1, i2, col, row):
    """:func:`.scan.tiny_cells` of one triangle, into ``col, row`` (4 each); returns 3 or 4."""
    corners = (i0, i1, i2)
    count = 3
    col[3], row[3] = cols[i0], rows[i0]
    for j in range(3):
        col[j], row[j] = cols[corners[j]], rows[corners[j]]
    for j in range(3):
        following = corners[(j + 1) % 3]
        dx, dy = cols[following] - cols[corners[j]], rows[following] - rows[corners[j]]
        if dx % 2 == 0 and dy % 2 == 0:
            col[3], row[3] = cols[corners[j]] + dx // 2, rows[corners[j]] + dy // 2
            count = 4
            break
    return count


@jit
def lattice_points(cols, rows, i0, i1, i2, col, row, spans):
    """:func:`.scan.triangle_cells` of one triangle: its lattice points in the same order, in
    ``col, row`` (grown when too small, hence returned) with their count."""
    if abs(doubled_area(cols, rows, i0, i1, i2)) <= 2:
        return tiny_cells(cols, rows, i0, i1, i2, col, row), col, row, spans
    width = max(cols[i0], cols[i1], cols[i2]) - min(cols[i0], cols[i1], cols[i2]) + 1
    height = max(rows[i0], rows[i1], rows[i2]) - min(rows[i0], rows[i1], rows[i2]) + 1
    if col.size < width * height:
        col, row = np.empty(width * height, np.int64), np.empty(width * height, np.int64)
    n, spans = triangle_spans(cols, rows, i0, i1, i2, 1, spans)
    count = 0
    for s in range(n):
        for c in range(spans[s, 1], spans[s, 2] + 1):
            col[count], row[count] = c, spans[s, 0]
            count += 1
    return count, col, row, spans
