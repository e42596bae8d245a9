"""Where a TIN may reach: the cells its triangles may cover under each nodata mode.

A TIN of a DEM with voids must decide what its triangles do over nodata.  Three modes:

``holes``
    No nodata cell centre lies inside or on a triangle: the TIN follows every void exactly, and
    valid cells in one-cell strips or alone can only be vertices of no triangle.
``outline``
    Triangles may cover nodata cell centres within ``outline_tolerance`` cells (Chebyshev
    distance, so diagonal neighbours count as 1) of a valid cell: the TIN follows the outline of
    the data within that distance, bays narrower than twice it are bridged, and every valid cell
    lies inside a triangle.
``fill``
    One TIN over the whole raster extent: voids are bridged by the triangulation.

In every mode the error is measured at valid cells only.  A vertex may stand on a nodata cell of
the domain; its elevation there is taken from the nearest valid cell (:func:`filled_elevations`).
"""

import numpy as np
from scipy import ndimage

from ..choices import check_choice, choice_keys
from ..dem_options import NODATA_MODE, check_outline_tolerance

NODATA_MODES = choice_keys(NODATA_MODE)


def covers_valid_cells_only(mode, outline_tolerance=1):
    """Whether triangles may cover no nodata centre: in ``holes`` mode, and in ``outline`` mode
    with an outline tolerance of 0.  There a valid cell that no triangle can reach without covering
    nodata (a lone cell, a one-cell strip) is a vertex of no triangle, and counts as covered."""
    return mode == "holes" or (mode == "outline" and int(outline_tolerance) == 0)


def coverable_cells(valid, mode="outline", outline_tolerance=1):
    """The mask of cells whose centres the TIN's triangles may cover.

    Parameters
    ----------
    valid : ndarray of bool, shape (rows, cols)
        Cells that hold data.
    mode : {"outline", "holes", "fill"}
        The nodata mode (see the module docstring).
    outline_tolerance : int
        With ``mode="outline"``: how many cells, at most, a covered nodata centre may be from a
        valid cell; 0 is the same as ``holes``.

    Returns
    -------
    ndarray of bool, shape (rows, cols)
        ``valid`` itself in ``holes`` mode (no copy), all True in ``fill`` mode.

    Raises
    ------
    InputError
        For an unknown mode or a negative tolerance.
    """
    check_choice(mode, NODATA_MODE, "nodata mode")
    outline_tolerance = check_outline_tolerance(outline_tolerance)
    if mode == "holes" or valid.all() or (mode == "outline" and outline_tolerance == 0):
        return valid
    if mode == "fill":
        return np.ones(valid.shape, dtype=bool)
    # Chebyshev distance <= k is a dilation by a (2k + 1) square, done as k 3 x 3 steps.
    return ndimage.binary_dilation(valid, structure=np.ones((3, 3), bool), iterations=outline_tolerance)


def filled_elevations(z, valid):
    """``z`` with every nodata cell given the value of its nearest valid cell (Euclidean distance).

    Returns ``z`` itself when every cell is valid.
    """
    if valid.all():
        return z
    nearest = ndimage.distance_transform_edt(~valid, return_distances=False, return_indices=True)
    return z[tuple(nearest)]
