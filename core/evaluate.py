"""Independent check of a TIN against the DEM samples it approximates.

This module shares no code or bookkeeping with the refinement: it rasterizes every output triangle
onto the cell centres of its bounding box with floating-point barycentric coordinates, and measures
the vertical distance ``|Σ(x_p, y_p) - z_p|`` of Agarwal & Suri's ε-approximation condition
(Section 1) at every valid sample.
"""

from dataclasses import dataclass

import numpy as np

# Bounding-box cells tested per vectorized batch.
MAX_CELLS_PER_BATCH = 1 << 21
# Barycentric slack that keeps centres on an edge inside both triangles sharing it.
EDGE_SLACK = 1e-9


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
        Nodata cell centres inside or on a triangle (a correct TIN has none).
    """

    max_error: float
    triangle_max_error: np.ndarray
    triangle_n_samples: np.ndarray
    n_uncovered: int
    n_nodata_inside: int


def evaluate_tin(z, valid, vertex_cols, vertex_rows, vertex_z, triangles):
    """Measure the vertical error of a TIN at every valid cell centre of a grid.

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

    Returns
    -------
    Evaluation

    Notes
    -----
    Every cell of every triangle's bounding box is tested, in batches of ``MAX_CELLS_PER_BATCH``;
    the cost is the total bounding-box area, about twice the area of the triangulated domain.
    """
    x = np.asarray(vertex_cols, dtype=np.float64)
    y = np.asarray(vertex_rows, dtype=np.float64)
    h = np.asarray(vertex_z, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    tx, ty, th = x[triangles], y[triangles], h[triangles]
    covered = np.zeros(z.shape, dtype=bool)
    covered[np.rint(y).astype(np.int64), np.rint(x).astype(np.int64)] = True

    col0 = np.clip(np.ceil(tx.min(axis=1) - EDGE_SLACK), 0, z.shape[1] - 1).astype(np.int64)
    col1 = np.clip(np.floor(tx.max(axis=1) + EDGE_SLACK), 0, z.shape[1] - 1).astype(np.int64)
    row0 = np.clip(np.ceil(ty.min(axis=1) - EDGE_SLACK), 0, z.shape[0] - 1).astype(np.int64)
    row1 = np.clip(np.floor(ty.max(axis=1) + EDGE_SLACK), 0, z.shape[0] - 1).astype(np.int64)
    width = col1 - col0 + 1
    box_cells = width * (row1 - row0 + 1)
    box_end = np.cumsum(box_cells)
    triangle_max = np.zeros(len(triangles))
    triangle_count = np.zeros(len(triangles), dtype=np.int64)
    nodata_inside = 0
    total = int(box_end[-1]) if len(box_end) else 0
    for first in range(0, total, MAX_CELLS_PER_BATCH):
        index = np.arange(first, min(first + MAX_CELLS_PER_BATCH, total))
        t = np.searchsorted(box_end, index, side="right")
        local = index - (box_end[t] - box_cells[t])
        row = row0[t] + local // width[t]
        col = col0[t] + local % width[t]
        weights, inside = _barycentric(tx[t], ty[t], col, row)
        t, row, col = t[inside], row[inside], col[inside]
        surface = np.einsum("ij,ij->i", weights[inside], th[t])
        ok = valid[row, col]
        covered[row[ok], col[ok]] = True
        nodata_inside += int(np.count_nonzero(~ok))
        error = np.where(ok, np.abs(surface - z[row, col]), 0.0)
        starts = np.flatnonzero(np.diff(t, prepend=-1))
        hit = t[starts]
        triangle_max[hit] = np.maximum(triangle_max[hit], np.maximum.reduceat(error, starts))
        triangle_count[hit] += np.add.reduceat(ok, starts, dtype=np.int64)
    return Evaluation(
        max_error=float(triangle_max.max(initial=0.0)),
        triangle_max_error=triangle_max,
        triangle_n_samples=triangle_count,
        n_uncovered=int(np.count_nonzero(valid & ~covered)),
        n_nodata_inside=nodata_inside,
    )


def _barycentric(tx, ty, px, py):
    """Barycentric weights, shape (k, 3), of points ``(px, py)`` in triangles ``(tx, ty)`` (k x 3),
    and whether each point is inside or on its triangle."""
    e1x, e1y = tx[:, 1] - tx[:, 0], ty[:, 1] - ty[:, 0]
    e2x, e2y = tx[:, 2] - tx[:, 0], ty[:, 2] - ty[:, 0]
    qx, qy = px - tx[:, 0], py - ty[:, 0]
    det = e1x * e2y - e2x * e1y
    w1 = (qx * e2y - e2x * qy) / det
    w2 = (e1x * qy - qx * e1y) / det
    weights = np.column_stack([1.0 - w1 - w2, w1, w2])
    return weights, np.all(weights >= -EDGE_SLACK, axis=1)
