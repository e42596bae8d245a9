"""The refinement's bookkeeping as compiled loops (:mod:`..compiled`): the same results as
:mod:`.refine`'s numpy, without its temporary arrays and sorts of whole lists.  Import this module
only when :func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import numpy as np

from ..compiled import jit


@jit
def first_corners(corners, triangles, n_vertices):
    """The corners of ``triangles`` in the order they first appear, each with the triangle it
    first appears in (the vertices and starts that :meth:`.refine.Refiner.fit_elevations`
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
    """:meth:`.refine.Refiner.touched`'s marks: the corners of the triangles ``changed`` may fit
    again, and they and their neighbours may flip again (in place)."""
    for t in changed:
        unflippable[t] = False
        for k in range(3):
            unfit[corners[t, k]] = False
            if neighbours[t, k] >= 0:
                unflippable[neighbours[t, k]] = False


@jit
def near(open_slots, key, n_coverable, n_cells, exact, threshold, reach):
    """:meth:`.refine.Refiner.near` before its sort: the triangles of ``open_slots`` free of
    uncoverable cells, farther than ``threshold`` but at most ``reach``, and scanned in full."""
    kept = np.empty(open_slots.size, np.int64)
    n = 0
    for t in open_slots:
        if n_coverable[t] == n_cells[t] and threshold < key[t] <= reach and exact[t]:
            kept[n] = t
            n += 1
    return kept[:n].copy()


@jit
def still_open(open_slots, changed, key, n_coverable, n_cells, void_key, threshold):
    """:meth:`.refine.Refiner.touched`'s open list: the sorted union of ``open_slots`` (sorted,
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
