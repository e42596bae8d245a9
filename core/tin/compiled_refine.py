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
    without repeats, each still open) and ``changed``, keeping those of ``changed`` free of
    uncoverable cells and farther than ``threshold``, and those holding an uncoverable cell with
    a void preference (``void_key >= 0``).  Only the changed slots are tested: a slot's scan
    changes only with it."""
    for j in range(1, changed.size):
        if changed[j] <= changed[j - 1]:  # not already sorted without repeats, as insertions give it
            changed = np.unique(changed)
            break
    kept = np.empty(open_slots.size + changed.size, np.int64)
    i, n = 0, 0
    for t in changed:
        while i < open_slots.size and open_slots[i] < t:
            kept[n] = open_slots[i]
            i += 1
            n += 1
        i += i < open_slots.size and open_slots[i] == t
        far = n_coverable[t] == n_cells[t] and key[t] > threshold
        if far or (n_coverable[t] < n_cells[t] and void_key[t] >= 0):
            kept[n] = t
            n += 1
    kept[n : n + open_slots.size - i] = open_slots[i:]
    return kept[: n + open_slots.size - i].copy()


@jit
def insertions(
    open_slots, too_far, key, cell, blocked, neighbours, fit_key, n_coverable, n_cells, void_key, void_cell, threshold
):
    """:meth:`.refine.Refiner.insertions` after its worst insertable cells: the slots and cells to
    insert, most urgent first.

    ``open_slots`` (sorted) are the open triangles, ``too_far`` which of them are free of
    uncoverable cells and farther than ``threshold``; ``key, cell`` are the largest distance at an
    insertable cell of each of those and the cell, ``blocked`` the sorted slots among them whose
    worst cell may not be inserted; ``fit_key, n_coverable, n_cells`` and ``void_key, void_cell``
    are the refinement's scans of every slot.
    """
    far = open_slots[too_far]
    slots = np.empty(open_slots.size, np.int64)
    cells = np.empty(open_slots.size, np.int64)
    priority = np.empty(open_slots.size)
    # Voids first (they decide the domain), then the worst fits, by priority negated: an
    # ascending stable sort, as numpy's of the negated priorities.
    first_void = 0.0
    for t in open_slots:
        first_void = max(first_void, fit_key[t])
    first_void += 2.0
    n = 0
    for j in range(open_slots.size):
        if not too_far[j]:
            t = open_slots[j]
            slots[n], cells[n], priority[n] = t, void_cell[t], -(void_key[t] + first_void)
            n += 1
    for j in range(far.size):
        # Insert only where a triangle is worse than its neighbours.
        top = -1.0
        for k in range(3):
            u = neighbours[far[j], k]
            if u < 0:
                continue
            score = -1.0
            at = np.searchsorted(blocked, u) if blocked.size else 0
            if at < blocked.size and blocked[at] == u:
                score = key[np.searchsorted(far, u)]
            elif n_coverable[u] == n_cells[u] and fit_key[u] > threshold:
                score = fit_key[u]
            top = max(top, score)
        if key[j] >= top and key[j] > threshold:
            slots[n], cells[n], priority[n] = far[j], cell[j], -key[j]
            n += 1
    order = np.argsort(priority[:n], kind="mergesort")
    slots, cells = slots[:n][order], cells[:n][order]
    # A cell on an edge can be the worst of both triangles: insert it once.
    by_cell = np.argsort(cells, kind="mergesort")
    first = np.empty(n, np.int64)
    m = 0
    for j in range(n):
        if j == 0 or cells[by_cell[j]] != cells[by_cell[j - 1]]:
            first[m] = by_cell[j]
            m += 1
    first = np.sort(first[:m])
    return slots[first], cells[first]
