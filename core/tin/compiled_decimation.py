"""The decimation's cheap tests as compiled loops (:mod:`..compiled`): the same results as
:mod:`.decimation`, bit for bit.

Each candidate's test cells are visited once, against its own link or hole, instead of building
arrays of every (cell, triangle) pair.  Import this module only when
:func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import numpy as np

from ..compiled import jit
from .compiled_scan import plane
from .compiled_triangulation import orientation


@jit
def _far(z, valid, cell, low, high, threshold):
    """Whether the valid ``cell`` (any cell when ``valid`` is empty) is farther than
    ``threshold`` below ``low`` or above ``high``."""
    if valid.size and not valid[cell]:
        return False
    return z[cell] > high + threshold or z[cell] < low - threshold


@jit
def outside_link_range(z, valid, ncols, cols, rows, corners, vertex_z, fit_key, fit_cell, vertices, threshold):
    """:func:`.decimation._outside_link_range` of ``vertices`` with their whole stars: ``z``
    and ``valid`` flat (``valid`` empty when every cell is), ``corners`` every triangle's vertex
    ids, ``fit_key, fit_cell`` the cached worst distance and cell of each triangle.

    Two passes over the triangles in storage order find each star's link range, then test its
    cells; following the stars instead would wait for memory at every triangle.
    """
    index = np.full(cols.size, -1, np.int64)
    index[vertices] = np.arange(vertices.size)
    high = np.full(vertices.size, -np.inf)
    low = np.full(vertices.size, np.inf)
    for t in range(corners.shape[0]):
        for c in range(3):
            k = index[corners[t, c]]
            if k >= 0:
                for other in (corners[t, (c + 1) % 3], corners[t, (c + 2) % 3]):
                    high[k] = max(high[k], vertex_z[other])
                    low[k] = min(low[k], vertex_z[other])
    hopeless = np.zeros(vertices.size, np.bool_)
    for t in range(corners.shape[0]):
        if fit_key[t] < 0:
            continue
        for c in range(3):
            k = index[corners[t, c]]
            if k >= 0 and _far(z, valid, fit_cell[t], low[k], high[k], threshold):
                hopeless[k] = True
    for k in range(vertices.size):
        own = rows[vertices[k]] * ncols + cols[vertices[k]]
        if _far(z, valid, own, low[k], high[k], threshold):
            hopeless[k] = True
    return hopeless


@jit
def _spoils_hole(z, ncols, cols, rows, vertex_z, new_corners, first, stop, cell, threshold):
    """Whether a new triangle ``first .. stop - 1`` of a hole that holds ``cell`` (inside or on
    it) is farther than ``threshold`` from it."""
    x, y = cell % ncols, cell // ncols
    for q in range(first, stop):
        a, b, c = new_corners[q, 0], new_corners[q, 1], new_corners[q, 2]
        if (
            orientation(cols, rows, a, b, x, y) >= 0
            and orientation(cols, rows, b, c, x, y) >= 0
            and orientation(cols, rows, c, a, x, y) >= 0
        ):
            pa, pb, pc = plane(cols, rows, a, b, c, vertex_z[a], vertex_z[b], vertex_z[c])
            if abs(pa * x + pb * y + pc - z[cell]) > threshold:
                return True
    return False


@jit
def within_after_removal(
    z,
    valid,
    ncols,
    cols,
    rows,
    vertex_z,
    fit_key,
    fit_cell,
    vertices,
    candidate,
    first_new,
    new_corners,
    first_pair,
    triangle,
    threshold,
):
    """:func:`.decimation._within_after_removal`: for each of ``vertices`` (index ``candidate``
    among the candidates, whose old star triangles are ``triangle[first_pair[i]:first_pair[i+1]]``),
    whether its new triangles ``new_corners[first_new[j]:first_new[j+1]]`` are within
    ``threshold`` at its own cell and at the worst cells of its old triangles, where valid."""
    ok = np.ones(vertices.size, np.bool_)
    for j in range(vertices.size):
        own = rows[vertices[j]] * ncols + cols[vertices[j]]
        spoiled = (valid.size == 0 or valid[own]) and _spoils_hole(
            z, ncols, cols, rows, vertex_z, new_corners, first_new[j], first_new[j + 1], own, threshold
        )
        for pair in range(first_pair[candidate[j]], first_pair[candidate[j] + 1]):
            if spoiled:
                break
            t = triangle[pair]
            if fit_key[t] >= 0 and (valid.size == 0 or valid[fit_cell[t]]):
                spoiled = _spoils_hole(
                    z, ncols, cols, rows, vertex_z, new_corners, first_new[j], first_new[j + 1], fit_cell[t], threshold
                )
        ok[j] = not spoiled
    return ok
