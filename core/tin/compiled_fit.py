"""The star fit's loops compiled (:mod:`..compiled`): the same results as :mod:`.fit`, bit for bit.

Stars are walked, independent sets chosen and intervals of moves found one star at a time, with
the arithmetic of :mod:`.fit` operation for operation.  Import this module only when
:func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import math

import numpy as np

from ..compiled import jit
from .compiled_scan import grown, lattice_points, plane

# A star walk takes about this many times as long per vertex as one pass takes per triangle.
WALK_STEPS_PER_PASS = 200


@jit
def _corner(corners, triangle, vertex):
    """The corner (0, 1, 2) of ``vertex`` in ``triangle`` (0 when absent, as numpy's argmax)."""
    for k in range(3):
        if corners[triangle, k] == vertex:
            return k
    return 0


@jit
def walked_stars(corners, neighbours, n_vertices, vertices, starts):
    """:func:`.fit.stars`: every (owner, triangle) pair of the stars of ``vertices``, walked from
    ``starts``, sorted by owner, then triangle.

    A walk waits for memory at every step; for many vertices one pass over all triangles, which
    reads memory in order, is cheaper and finds the same stars.
    """
    if vertices.size * WALK_STEPS_PER_PASS > corners.shape[0]:
        return _stars_by_pass(corners, n_vertices, vertices)
    owner = np.empty(8 * vertices.size + 8, np.int64)
    triangle = np.empty(8 * vertices.size + 8, np.int64)
    found = np.empty(16, np.int64)
    n = 0
    for k in range(vertices.size):
        v, start = vertices[k], starts[k]
        found[0] = start
        count = 1
        # Across the edge leaving v, then, if that reached the hull, across the edge entering it.
        for turn in (0, 2):
            current = start
            while True:
                following = neighbours[current, (_corner(corners, current, v) + turn) % 3]
                if following < 0 or following == start:
                    break
                found = grown(found, count + 1)
                found[count] = following
                count += 1
                current = following
            if following != -1:
                break
        owner, triangle = grown(owner, n + count), grown(triangle, n + count)
        # Sorted by insertion (stars are small), without repeats.
        first = n
        for j in range(count):
            slot = found[j]
            at = n
            while at > first and triangle[at - 1] > slot:
                at -= 1
            if at > first and triangle[at - 1] == slot:
                continue
            for shift in range(n, at, -1):
                triangle[shift] = triangle[shift - 1]
            triangle[at] = slot
            owner[n] = k
            n += 1
    return owner[:n].copy(), triangle[:n].copy()


@jit
def _stars_by_pass(corners, n_vertices, vertices):
    """The stars of ``vertices`` (all different, below ``n_vertices``) from one pass over every
    triangle, by owner, then triangle."""
    index = np.full(n_vertices, -1, np.int64)
    index[vertices] = np.arange(vertices.size)
    degree = np.zeros(vertices.size + 1, np.int64)
    for t in range(corners.shape[0]):
        for c in range(3):
            k = index[corners[t, c]]
            if k >= 0:
                degree[k + 1] += 1
    offset = np.cumsum(degree)
    owner = np.empty(offset[-1], np.int64)
    triangle = np.empty(offset[-1], np.int64)
    for t in range(corners.shape[0]):
        for c in range(3):
            k = index[corners[t, c]]
            if k >= 0:
                owner[offset[k]], triangle[offset[k]] = k, t
                offset[k] += 1
    return owner, triangle


@jit
def greedy_independent_stars(owner, triangle, n_owners, n_slots):
    """:func:`.fit.independent_stars` as the sequential greedy it equals: owners by index
    (``owner`` sorted), each chosen when none of its triangles belongs to an owner chosen before.

    The rounds of :func:`.fit.independent_stars` choose an owner exactly when it comes first among
    the undecided on each of its triangles, so each owner waits for every lower owner sharing a
    triangle with it and is chosen exactly when none of those was: the same set.
    """
    chosen = np.zeros(n_owners, np.bool_)
    taken = np.zeros(n_slots, np.bool_)
    start = 0
    while start < owner.size:
        stop = start
        free = True
        while stop < owner.size and owner[stop] == owner[start]:
            free = free and not taken[triangle[stop]]
            stop += 1
        if free:
            chosen[owner[start]] = True
            for pair in range(start, stop):
                taken[triangle[pair]] = True
        start = stop
    return chosen


@jit
def _hat(cols, rows, i0, i1, i2, vertex):
    """The plane of the barycentric weight of ``vertex`` over triangle ``i0, i1, i2``."""
    return plane(
        cols, rows, i0, i1, i2, 1.0 if i0 == vertex else 0.0, 1.0 if i1 == vertex else 0.0, 1.0 if i2 == vertex else 0.0
    )


@jit
def worst_cell_intervals(
    z, valid, ncols, cols, rows, vertex_z, vertices, corners, owner, triangle, cells, bound, min_weight
):
    """:meth:`.fit.StarFit._intervals_at_worst_cells`: ``lower, upper`` per vertex from the worst
    cell ``cells`` (-1: none) of each constrained star triangle (``owner, triangle`` pairs, the
    triangles' corners in ``corners``) and the vertex's own cell; ``valid`` of size 0 when every
    cell is valid."""
    lower = np.full(vertices.size, -np.inf)
    upper = np.full(vertices.size, np.inf)
    constrained = np.zeros(vertices.size, np.bool_)
    for pair in range(owner.size):
        if cells[pair] < 0:
            continue
        t = triangle[pair]
        i0, i1, i2 = corners[t, 0], corners[t, 1], corners[t, 2]
        star = owner[pair]
        s0, s1, s2 = plane(cols, rows, i0, i1, i2, vertex_z[i0], vertex_z[i1], vertex_z[i2])
        w0, w1, w2 = _hat(cols, rows, i0, i1, i2, vertices[star])
        x, y = float(cells[pair] % ncols), float(cells[pair] // ncols)
        error = s0 * x + s1 * y + s2 - z[cells[pair]]
        weight = w0 * x + w1 * y + w2
        constrained[star] = True
        if weight > min_weight:
            lower[star] = max(lower[star], (-bound - error) / weight)
            upper[star] = min(upper[star], (bound - error) / weight)
    for star in range(vertices.size):
        own = rows[vertices[star]] * ncols + cols[vertices[star]]
        if constrained[star] and (valid.size == 0 or valid[own]):
            error = vertex_z[vertices[star]] - z[own]
            lower[star] = max(lower[star], (-bound - error) / 1.0)
            upper[star] = min(upper[star], (bound - error) / 1.0)
    return lower, upper


@jit
def star_intervals(z, valid, ncols, cols, rows, vertex_z, corners, owner, own, n_owners, bound, min_weight):
    """:meth:`.fit.StarFit._moves` over every star at once.

    ``corners`` (p x 3) are the constrained star triangles, ``owner`` (p,, sorted) the index of
    the star each belongs to, ``own`` (p,) the star's vertex; ``valid`` of size 0 when every cell
    is valid.  Returns ``lower, upper, middle`` per star and ``key, best`` per pair.
    """
    lower = np.full(n_owners, -np.inf)
    upper = np.full(n_owners, np.inf)
    middle = np.zeros(n_owners)
    key = np.full(owner.size, -1.0)
    best = np.zeros(owner.size, np.int64)
    all_valid = valid.size == 0
    col, row, spans = np.empty(64, np.int64), np.empty(64, np.int64), np.empty((8, 3), np.int64)
    # The star's cells, with their error and weight, kept from the interval to the rescoring.
    cell, usable, error, weight = np.empty(256, np.int64), np.empty(256, np.bool_), np.empty(256), np.empty(256)
    first = np.empty(64, np.int64)
    start = 0
    while start < owner.size:
        stop = start
        while stop < owner.size and owner[stop] == owner[start]:
            stop += 1
        star = owner[start]
        # First the star's interval of moves, then each triangle's largest distance after the move.
        n = 0
        first = grown(first, stop - start + 1)
        for pair in range(start, stop):
            i0, i1, i2 = corners[pair, 0], corners[pair, 1], corners[pair, 2]
            s0, s1, s2 = plane(cols, rows, i0, i1, i2, vertex_z[i0], vertex_z[i1], vertex_z[i2])
            w0, w1, w2 = _hat(cols, rows, i0, i1, i2, own[pair])
            count, col, row, spans = lattice_points(cols, rows, i0, i1, i2, col, row, spans)
            cell, usable = grown(cell, n + count), grown(usable, n + count)
            error, weight = grown(error, n + count), grown(weight, n + count)
            first[pair - start] = n
            for j in range(count):
                cell[n] = row[j] * ncols + col[j]
                usable[n] = all_valid or valid[cell[n]]
                error[n] = s0 * col[j] + s1 * row[j] + s2 - z[cell[n]]
                weight[n] = w0 * col[j] + w1 * row[j] + w2
                if usable[n] and weight[n] > min_weight:
                    lower[star] = max(lower[star], (-bound - error[n]) / weight[n])
                    upper[star] = min(upper[star], (bound - error[n]) / weight[n])
                n += 1
        first[stop - start] = n
        if math.isfinite(lower[star]) and lower[star] <= upper[star]:
            middle[star] = 0.5 * (lower[star] + upper[star])
        for pair in range(start, stop):
            top, where = -np.inf, 0
            for j in range(first[pair - start], first[pair - start + 1]):
                after = abs(error[j] + weight[j] * middle[star]) if usable[j] else -1.0
                if after > top:
                    top, where = after, cell[j]
            key[pair], best[pair] = top, where
        start = stop
    return lower, upper, middle, key, best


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
