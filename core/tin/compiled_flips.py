"""The flip candidates of :mod:`.flips` as compiled loops (:mod:`..compiled`): the same results as
its numpy, without its temporary arrays.  Import this module only when
:func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import numpy as np

from ..compiled import jit
from .compiled_scan import gathered_corners, plane
from .compiled_triangulation import orientation, slot_towards


@jit
def _within_after_flip(cols, rows, heights, a, b, c, d, cell, cell_z, ncols, threshold):
    """:func:`.flips._within_after_flip` of one edge at one cell (flat id ``cell`` of
    elevation ``cell_z``)."""
    x, y = cell % ncols, cell // ncols
    if orientation(cols, rows, d, c, x, y) >= 0:
        i0, i1, i2 = a, d, c
    else:
        i0, i1, i2 = d, b, c
    pa, pb, pc = plane(cols, rows, i0, i1, i2, heights[i0], heights[i1], heights[i2])
    return abs(pa * x + pb * y + pc - cell_z) <= threshold


@jit
def flip_candidates(
    corners, neighbours, cols, rows, vertex_z, z, ncols, exact, key, cell, n_coverable, n_cells, near, threshold
):
    """:func:`.flips._flip_candidates`: the edges of the triangles ``near`` (in order,
    slots 0-2) that may flip, as rows ``triangle, slot, across, a, b, c, d``.

    ``z`` is the DEM, flat; ``exact, key, cell, n_coverable, n_cells`` are the refinement's
    per-slot scans.  The edges are found first, then everything the tests read is gathered in
    short loops, which overlap their cache misses, then the tests run on it in order.
    """
    found = np.empty((7, 3 * near.size), np.int64)
    n = 0
    for t in near:
        for slot in range(3):
            u = neighbours[t, slot]
            if u >= 0 and exact[u] and n_coverable[u] == n_cells[u]:
                found[0, n], found[1, n], found[2, n] = t, slot, u
                found[3, n], found[4, n] = corners[t, slot], corners[t, (slot + 1) % 3]
                found[5, n] = corners[t, (slot + 2) % 3]
                found[6, n] = corners[u, (slot_towards(neighbours, u, t) + 2) % 3]
                n += 1
    # Corners a, b, c, d of edge k are 4k ... 4k + 3.
    quadrilaterals = np.ascontiguousarray(found[3:, :n].T)
    corner_cols, corner_rows, corner_z = gathered_corners(cols, rows, vertex_z, quadrilaterals, np.arange(n))
    own_cell, other_cell, other_key = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n)
    for k in range(n):
        own_cell[k], other_cell[k], other_key[k] = cell[found[0, k]], cell[found[2, k]], key[found[2, k]]
    own_z, other_z = np.empty(n), np.empty(n)
    for k in range(n):
        own_z[k], other_z[k] = z[own_cell[k]], z[other_cell[k]]
    kept = 0
    for k in range(n):
        a, b, c, d = 4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 3
        convex = (
            orientation(corner_cols, corner_rows, a, d, corner_cols[c], corner_rows[c]) > 0
            and orientation(corner_cols, corner_rows, d, b, corner_cols[c], corner_rows[c]) > 0
        )
        if (
            convex
            and _within_after_flip(
                corner_cols, corner_rows, corner_z, a, b, c, d, own_cell[k], own_z[k], ncols, threshold
            )
            and (
                other_key[k] < 0
                or _within_after_flip(
                    corner_cols, corner_rows, corner_z, a, b, c, d, other_cell[k], other_z[k], ncols, threshold
                )
            )
        ):
            found[:, kept] = found[:, k]
            kept += 1
    return found[:, :kept].copy()
