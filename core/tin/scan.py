"""Exact scan conversion of lattice triangles onto grid cell centres.

DEM cells are addressed by integer ``(col, row)``; a triangle whose vertices are cell centres is a
lattice triangle.  :func:`row_spans` lists, for every triangle and every grid row it meets, the
closed run of columns ``lo..hi`` whose centres lie inside or on the triangle.  The bounds are found
with integer arithmetic only, so a centre on an edge is never lost to rounding.
"""

import numpy as np

# :func:`reduced_rows` reduces rows up to this long column by column (measured: faster up to ~24).
SHORT_ROW = 16


def _corner_values(values, triangles):
    """``values`` at the corners of ``triangles`` (m x 3 vertex ids), corner by corner: a 3 x m
    array, whose rows are contiguous (``take`` is faster than indexing)."""
    values, corners = np.asarray(values), np.asarray(triangles).T
    # ``take`` would copy a strided array whole.
    return values.take(corners) if values.flags.c_contiguous else values[corners]


def repeated_ids(counts):
    """``np.repeat(np.arange(len(counts)), counts)`` for non-negative integer ``counts``, several
    times faster: a one at each id's first position, summed."""
    counts = np.asarray(counts)
    present = None
    if not counts.all():  # ids repeated no times start where the next one does
        present = np.flatnonzero(counts)
        counts = counts[present]
    ids = np.zeros(int(counts.sum()), dtype=np.intp)
    ids[np.cumsum(counts[:-1])] = 1
    np.cumsum(ids, out=ids)
    return ids if present is None else present.take(ids)


def doubled_areas(cols, rows, triangles):
    """Twice the signed area of each lattice triangle, as int64 (positive when counter-clockwise
    in ``(col, row)`` axes)."""
    x = _corner_values(cols, triangles)
    y = _corner_values(rows, triangles)
    return (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0])


def _by_row(x, y):
    """The corners of each triangle (``x, y``: 3 x m, corner by corner) ordered by row:
    ``(xa, xb, xc), (ya, yb, yc)`` with ``ya <= yb <= yc`` (three compare-and-swap steps,
    cheaper than a sort of each row)."""
    (xa, xb, xc), (ya, yb, yc) = x, y
    for first, second in ((0, 1), (1, 2), (0, 1)):
        xs, ys = [xa, xb, xc], [ya, yb, yc]
        swap = ys[first] > ys[second]
        xs[first], xs[second] = np.where(swap, xs[second], xs[first]), np.where(swap, xs[first], xs[second])
        ys[first], ys[second] = np.where(swap, ys[second], ys[first]), np.where(swap, ys[first], ys[second])
        (xa, xb, xc), (ya, yb, yc) = xs, ys
    return (xa, xb, xc), (ya, yb, yc)


def row_spans(cols, rows, triangles, row_step=1):
    """Runs of cell centres covered by each triangle, one run per (triangle, grid row).

    Parameters
    ----------
    cols, rows : ndarray of int64, shape (n,)
        Vertex positions in grid index space.
    triangles : ndarray of int, shape (m,) x 3
        Vertex ids of triangles with non-zero area, in either orientation.
    row_step : int
        Only rows that are multiples of ``row_step`` are listed.

    Returns
    -------
    triangle, row, lo, hi : ndarray of int64, shape (k,)
        Run ``j`` covers cells ``(row[j], lo[j]..hi[j])`` of triangle ``triangle[j]``; empty runs are
        left out.  Runs are ordered by triangle, then by row.

    Notes
    -----
    With the corners ``a, b, c`` ordered by row, a row crosses the long edge ``a - c`` on one
    side and ``a - b`` (above ``b``) or ``b - c`` (below it) on the other; the run is the columns
    from the ceiling of the left crossing to the floor of the right one.  A crossing is
    ``x_s + dx (row - y_s) / dy`` with integer terms: the quotient is rounded once in float64,
    which never moves it across an integer while ``|dx (row - y_s)| < 2**53``, so the floor and
    ceiling are exact (a quotient ``k - d`` with ``d >= 1 / dy`` stays below ``k`` when its
    rounding error, at most ``|dx (row - y_s)| / dy * 2**-53``, is below ``1 / dy``).
    """
    x = _corner_values(cols, triangles).astype(np.float64)
    y = _corner_values(rows, triangles).astype(np.float64)
    (xa, xb, xc), (ya, yb, yc) = _by_row(x, y)
    top = np.ceil(ya / row_step) * row_step
    heights = np.maximum(np.floor((yc - top) / row_step) + 1, 0).astype(np.int64)
    # Each triangle's rows in two segments, above b and from b's row down, each bounded by two
    # edges: the long one and a short one.  On b's row the short edge b -> c gives
    # ``dx * 0 / dy + xb = xb`` (``dy`` 1 when it is horizontal), b itself.
    above = np.minimum(np.maximum(np.ceil((yb - top) / row_step), 0).astype(np.int64), heights)
    segment_heights = np.column_stack([above, heights - above]).ravel()
    segment_top = np.column_stack([top, top + row_step * above]).ravel().astype(np.int64)
    # Edges ``(x0, y0, dx, dy)`` bounding the runs of each segment, segments by triangle: the
    # short one a -> b or b -> c, and the long one a -> c.
    upper = (xa, ya, xb - xa, yb - ya)
    lower = (xb, yb, xc - xb, np.where(yc == yb, 1.0, yc - yb))
    long = (xa, ya, xc - xa, yc - ya)
    # b lies left of the long edge when the short edges bound the runs on the left.
    short_left = (xb - xa) * (yc - ya) - (xc - xa) * (yb - ya) < 0
    # Parameter by side by triangle, then by triangle by side: the order of the segments.
    short = np.array([upper, lower]).transpose(1, 0, 2)
    long = np.array(long)[:, None]
    left = np.where(short_left, short, long).transpose(0, 2, 1).reshape(4, -1)
    right = np.where(short_left, long, short).transpose(0, 2, 1).reshape(4, -1)

    segment = repeated_ids(segment_heights)
    starts = np.cumsum(segment_heights) - segment_heights
    row = (segment_top - row_step * starts).take(segment)
    row += row_step * np.arange(len(segment))
    row_float = row.astype(np.float64)
    # A crossing ``x0 + dx (row - y0) / dy``, in this order of operations (see Notes).
    lo, hi = (
        np.ceil(_crossings(row_float, segment, *left)),
        np.floor(_crossings(row_float, segment, *right)),
    )
    keep = np.flatnonzero(hi >= lo)
    return (
        segment.take(keep) >> 1,
        row.take(keep),
        lo.take(keep).astype(np.int64),
        hi.take(keep).astype(np.int64),
    )


def _crossings(row, segment, x0, y0, dx, dy):
    """Columns where rows ``row`` cross the edge ``(x0, y0, dx, dy)`` of their ``segment``."""
    crossing = row - y0.take(segment)
    crossing *= dx.take(segment)
    crossing /= dy.take(segment)
    crossing += x0.take(segment)
    return crossing


def tiny_cells(cols, rows, triangles):
    """The lattice points of triangles of doubled area 1 or 2, without a scan.

    By Pick's theorem (``2A = 2I + B - 2``) such a triangle has no interior lattice point, and
    on its boundary only its corners (doubled area 1) or its corners and the midpoint of the one
    edge whose coordinate differences are both even (doubled area 2).  At fine tolerances most
    triangles of a TIN are of these two kinds.

    Returns
    -------
    col, row : ndarray of int64, shape (4, m)
        The corners, then the midpoint; where there is none, the first corner again (point by
        point: each row is contiguous).
    count : ndarray of int64, shape (m,)
        3 or 4 distinct points.
    """
    x = _corner_values(cols, triangles).astype(np.int64)
    y = _corner_values(rows, triangles).astype(np.int64)
    following = [1, 2, 0]
    dx, dy = x[following] - x, y[following] - y
    even = ((dx | dy) & 1) == 0
    has = even[0] | even[1] | even[2]
    # The first edge with even differences (only read where there is one).
    at = np.where(even[0], 0, np.where(even[1], 1, 2)) * len(has) + np.arange(len(has))
    points = []
    for corners, differences in ((x, dx), (y, dy)):
        point = np.empty((4, len(has)), dtype=np.int64)
        point[:3] = corners
        point[3] = np.where(has, corners.take(at) + (differences.take(at) >> 1), corners[0])
        points.append(point)
    return points[0], points[1], 3 + has.astype(np.int64)


def triangle_cells(cols, rows, triangles):
    """Every lattice point inside or on each triangle (non-zero area), by triangle in input
    order: tiny triangles from :func:`tiny_cells`, the others row by row from :func:`row_spans`.

    Returns
    -------
    triangle, col, row : ndarray of int64
        One entry per (triangle, lattice point).
    """
    tiny = np.abs(doubled_areas(cols, rows, triangles)) <= 2
    small, large = np.flatnonzero(tiny), np.flatnonzero(~tiny)
    small_col, small_row, small_count = tiny_cells(cols, rows, triangles[small])
    run_triangle, run_row, lo, hi = row_spans(cols, rows, triangles[large])
    run_triangle = large[run_triangle]
    length = hi - lo + 1
    count = np.bincount(run_triangle, weights=length, minlength=len(triangles)).astype(np.int64)
    count[small] = small_count
    offset = np.cumsum(count) - count
    total = int(count.sum())
    triangle = repeated_ids(count)
    col = np.empty(total, dtype=np.int64)
    row = np.empty(total, dtype=np.int64)
    real = np.arange(4)[:, None] < small_count
    at = (offset[small] + np.arange(4)[:, None])[real]
    col[at], row[at] = small_col[real], small_row[real]
    if len(length):
        # Each point's run, then gathers by it: cheaper than repeating every per-run array.
        run = repeated_ids(length)
        position = np.arange(len(run))
        run_start = np.cumsum(length) - length  # among the runs' points
        run_col = (lo - run_start).take(run)
        run_col += position
        if len(small):
            # Runs of one triangle are consecutive: its points go from its offset on.
            shift = offset.take(run_triangle) - run_start.take(np.searchsorted(run_triangle, run_triangle))
            at = shift.take(run)
            at += position
            col[at], row[at] = run_col, run_row.take(run)
        else:
            col, row = run_col, run_row.take(run)
    return triangle, col, row


def planes(cols, rows, heights, corners):
    """Coefficients ``(a, b, c)`` of ``h = a col + b row + c`` through ``heights`` (m x 3) at the
    lattice triangles ``corners`` (m x 3 vertex ids), in float64."""
    x = _corner_values(cols, corners).astype(np.float64)
    y = _corner_values(rows, corners).astype(np.float64)
    ux, uy, uh = x[1] - x[0], y[1] - y[0], heights[:, 1] - heights[:, 0]
    vx, vy, vh = x[2] - x[0], y[2] - y[0], heights[:, 2] - heights[:, 0]
    normal_z = ux * vy - uy * vx
    a = -(uy * vh - uh * vy) / normal_z
    b = -(uh * vx - ux * vh) / normal_z
    return a, b, heights[:, 0] - a * x[0] - b * y[0]


def reduced_rows(ufunc, values):
    """``ufunc.reduce(values, axis=-1)`` (a binary ufunc such as ``np.logical_or`` or
    ``np.maximum``); a short last axis column by column, several times faster than numpy's
    reduction, which goes row by row there."""
    if not 0 < values.shape[-1] <= SHORT_ROW:
        return ufunc.reduce(values, axis=-1)
    reduced = values[..., 0].copy()
    for column in range(1, values.shape[-1]):
        ufunc(reduced, values[..., column], out=reduced)
    return reduced


def segment_max(values, starts, segment=None):
    """Maximum of each segment ``values[starts[i]:starts[i+1]]`` and the index where it first occurs.

    ``segment`` (the segment of each value) is derived from ``starts`` when not given.
    """
    maxima = np.maximum.reduceat(values, starts)
    if segment is None:
        segment = repeated_ids(np.diff(np.append(starts, len(values))))
    hits = np.flatnonzero(values == maxima[segment])
    first = np.ones(hits.size, dtype=bool)
    first[1:] = segment[hits[1:]] != segment[hits[:-1]]
    return maxima, hits[first]
