"""Scattered points that lie on a regular grid (DEM samples, e.g. from ``sampledem``) as a DEM
for the partition method.

The partition method works on the cells of a grid; points whose x and y each lie on an arithmetic
progression are the valid cells of one, the grid's other nodes nodata.
"""

import numpy as np

from ..partition.position import LATTICE_TOLERANCE, axis_lattice
from ..sampling import grid_from_array


def lattice_grid(xy, z):
    """The DEM whose valid cells are the points, if they lie on an axis-aligned lattice.

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Distinct positions.
    z : ndarray, shape (n,)
        Their elevations.

    Returns
    -------
    (DemGrid, ndarray of int64, ndarray of int64) or None
        The grid (north-up when y decreases with rows, as the points' lattice has it), and each
        point's row and column; None when the points are on no lattice or the lattice would hold
        more than 16 nodes per point, or most neighbouring coordinates along an axis are more than one
        step apart (too sparse to be a DEM's samples: a strided sample, whose last row and column
        sit off its stride, lies on the full lattice with most of its cells empty).
    """
    axes = [axis_lattice(xy[:, k], LATTICE_TOLERANCE) for k in range(2)]
    if any(axis is None for axis in axes):
        return None
    (x0, dx, col), (y0, dy, row) = axes
    col, row = col.astype(np.int64), row.astype(np.int64)
    if any(len(used) > 1 and np.median(np.diff(used)) > 1 for used in (np.unique(col), np.unique(row))):
        return None
    shape = (int(row.max()) + 1, int(col.max()) + 1)
    if shape[0] * shape[1] > 16 * len(xy) or len(np.unique(row * shape[1] + col)) < len(xy):
        return None
    band = np.full(shape, np.nan)
    band[row, col] = z
    # Row r of the grid is y0 + r dy: the geotransform puts its first row at y0.
    grid = grid_from_array(band, (x0 - dx / 2, dx, 0.0, y0 - dy / 2, 0.0, dy))
    return grid, row, col
