"""The refinement's bookkeeping and flip candidates as compiled loops (:mod:`..compiled`): the
same results as :mod:`.refine`'s numpy, without its temporary arrays and sorts of whole lists.
Import this module only when :func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import numpy as np

from ..compiled import jit
from .compiled_scan import gathered_corners, plane
from .compiled_triangulation import orientation, slot_towards


@jit
def first_corners(corners, triangles, n_vertices):
    """The corners of ``triangles`` in the order they first appear, each with the triangle it
    first appears in (the vertices and starts that :meth:`.refine._Refiner.fit_elevations`
    offers the fit)."""
    seen = np.zeros(n_vertices, np.bool_)
    vertex = np.empty(3 * triangles.size, np.int64)
    start = np.empty(3 * triangles.size, np.int64)
    n = 0
    for t in triangles:
        for c in range(3):
            v = corners[t, c]
            if not seen[v]:
                seen[v] = True
                vertex[n], start[n] = v, t
                n += 1
    return vertex[:n].copy(), start[:n].copy()


@jit
def mark_touched(changed, corners, neighbours, unfit, unflippable):
    """:meth:`.refine._Refiner.touched`'s marks: the corners of the triangles ``changed`` may fit
    again, and they and their neighbours may flip again (in place)."""
    for t in changed:
        unflippable[t] = False
        for k in range(3):
            unfit[corners[t, k]] = False
            if neighbours[t, k] >= 0:
                unflippable[neighbours[t, k]] = False


@jit
def settled(triangles, exact, key, n_coverable, n_cells, reach):
    """:meth:`.refine._Refiner._settled`."""
    out = np.empty(triangles.size, np.bool_)
    for k in range(triangles.size):
        t = triangles[k]
        out[k] = exact[t] and n_coverable[t] == n_cells[t] and key[t] <= reach
    return out


@jit
def worst_cells(triangles, key, cell):
    """:meth:`.refine._Refiner._worst_cells`."""
    out = np.empty(triangles.size, np.int64)
    for k in range(triangles.size):
        out[k] = cell[triangles[k]] if key[triangles[k]] >= 0 else -1
    return out


@jit
def still_open(open_slots, changed, key, n_coverable, n_cells, void_key, threshold):
    """:meth:`.refine._Refiner.touched`'s open list: the sorted union of ``open_slots`` (sorted,
    without repeats) and ``changed``, keeping the triangles free of uncoverable cells and farther
    than ``threshold``, and those holding an uncoverable cell with a void preference
    (``void_key >= 0``)."""
    changed = np.unique(changed)
    kept = np.empty(open_slots.size + changed.size, np.int64)
    i, j, n = 0, 0, 0
    while i < open_slots.size or j < changed.size:
        if j == changed.size or (i < open_slots.size and open_slots[i] < changed[j]):
            t = open_slots[i]
            i += 1
        else:
            t = changed[j]
            i += i < open_slots.size and open_slots[i] == t
            j += 1
        far = n_coverable[t] == n_cells[t] and key[t] > threshold
        if far or (n_coverable[t] < n_cells[t] and void_key[t] >= 0):
            kept[n] = t
            n += 1
    return kept[:n].copy()


@jit
def _within_after_flip(cols, rows, heights, a, b, c, d, cell, cell_z, ncols, threshold):
    """:meth:`.refine._Refiner._within_after_flip` of one edge at one cell (flat id ``cell`` of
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
    """:meth:`.refine._Refiner._flip_candidates`: the edges of the triangles ``near`` (in order,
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
            and _within_after_flip(corner_cols, corner_rows, corner_z, a, b, c, d, own_cell[k], own_z[k], ncols, threshold)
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
