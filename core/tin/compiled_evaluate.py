"""The independent check's measurement as a compiled loop (:mod:`..compiled`).

It repeats :func:`.evaluate._row_crossings` and :func:`.evaluate._measured_rows` operation for
operation (floating-point crossings with the same slack, the same linear form of the barycentric
interpolation), so it returns the same floats as the numpy code, and like it shares nothing with
the refinement.  Import this module only when :func:`..compiled.use_compiled` is true: importing
it imports numba.
"""

import math

import numpy as np

from ..compiled import jit


@jit
def measure_triangles(
    z, valid, x, y, h, triangles, part, slack, triangle_max, triangle_count, triangle_nodata, in_triangle, nodata_hit
):
    """Measure each triangle of ``part`` at the cell centres inside or on it.

    Parameters
    ----------
    z, valid : ndarray, shape (rows, cols)
        Elevations and valid cells; ``valid`` of shape (0, 0) when every cell is valid.
    x, y, h : ndarray of float64, shape (n,)
        Vertex positions in grid index space and elevations.
    triangles : ndarray of int64, shape (m, 3)
    part : ndarray of int64
        The triangles to measure, in the order to visit them.
    slack : float
        :data:`.evaluate.EDGE_SLACK`.
    triangle_max, triangle_count, triangle_nodata : ndarray, shape (m,)
        Filled, at ``part``, with each triangle's largest error at a valid cell (0 without one), its valid
        cells and its nodata cells.
    in_triangle, nodata_hit : ndarray of bool, shape (rows, cols)
        Set at the valid and the nodata cells inside a triangle; ``nodata_hit`` of shape (0, 0)
        when every cell is valid.
    """
    nrows, ncols = z.shape
    all_valid = valid.size == 0
    # Each triangle with corners of its own, gathered in a short loop (its cache misses overlap):
    # the long loop then reads them in order.
    m = part.size
    x, y, h = _gathered(x, triangles, part), _gathered(y, triangles, part), _gathered(h, triangles, part)
    for t in range(m):
        i0, i1, i2 = 3 * t, 3 * t + 1, 3 * t + 2
        # A stable sort of the corners by row: top (a), middle (b), bottom (c).
        a, b, c = i0, i1, i2
        if y[b] < y[a]:
            a, b = b, a
        if y[c] < y[b]:
            b, c = c, b
        if y[b] < y[a]:
            a, b = b, a
        xa, xb, xc, ya, yb, yc = x[a], x[b], x[c], y[a], y[b], y[c]
        step_ac = (xc - xa) / (yc - ya)
        step_ab = (xb - xa) / (yb - ya) if yb != ya else 0.0
        step_bc = (xc - xb) / (yc - yb) if yc != yb else 0.0
        x0, y0, h0 = x[i0], y[i0], h[i0]
        e1x, e1y, e1h = x[i1] - x0, y[i1] - y0, h[i1] - h0
        e2x, e2y, e2h = x[i2] - x0, y[i2] - y0, h[i2] - h0
        det = e1x * e2y - e2x * e1y
        q = (e2y * e1h - e1y * e2h) / det
        r = (e1x * e2h - e2x * e1h) / det
        p = h0 - q * x0 - r * y0
        worst, count, nodata = 0.0, 0, 0
        top = int(max(math.ceil(ya - slack), 0.0))
        bottom = int(min(math.floor(yc + slack), nrows - 1.0))
        for row in range(top, bottom + 1):
            long_edge = xa + step_ac * (row - ya)
            if row < yb - slack:
                short_edge = xa + step_ab * (row - ya)
            elif row > yb + slack:
                short_edge = xb + step_bc * (row - yb)
            else:
                short_edge = xb
            first = int(max(math.ceil(min(long_edge, short_edge) - slack), 0.0))
            last = int(min(math.floor(max(long_edge, short_edge) + slack), ncols - 1.0))
            start = p + r * row + q * first
            for k in range(last - first + 1):
                col = first + k
                if all_valid or valid[row, col]:
                    error = abs(start + q * k - z[row, col])
                    if error > worst:
                        worst = error
                    count += 1
                    in_triangle[row, col] = True
                else:
                    nodata += 1
                    nodata_hit[row, col] = True
        triangle_max[part[t]], triangle_count[part[t]], triangle_nodata[part[t]] = worst, count, nodata


@jit
def _gathered(values, triangles, part):
    """``values`` at the corners of the triangles ``part``, corner by corner (3 per triangle)."""
    out = np.empty(3 * part.size)
    for t in range(part.size):
        for k in range(3):
            out[3 * t + k] = values[triangles[part[t], k]]
    return out
