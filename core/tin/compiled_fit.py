"""The star fit's loops compiled (:mod:`..compiled`): the same results as :mod:`.fit`, bit for bit.

Stars are walked, independent sets chosen and intervals of moves found one star at a time, with
the arithmetic of :mod:`.fit` operation for operation.  Import this module only when
:func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import math

import numpy as np

from ..compiled import jit
from .compiled_scan import doubled_area, gathered_corners, grown, lattice_points, plane, tile_order, triangle_spans

# A star walk takes about this many times as long per vertex as one pass takes per triangle.
WALK_STEPS_PER_PASS = 150
# Triangles a star is given room for in a pass over all triangles (stars average six).
STAR_ROOM = 12
# A star with a triangle of more cells than this is first tried on every SPARSE_STRIDE-th row and
# column: an empty interval there proves that no move fits before the star is scanned in full.
SPARSE_TRY_CELLS = 4096
SPARSE_STRIDE = 8
# The worst-cell test gathers the corners of this many (vertex, triangle) pairs at a time.
GATHERED_PAIRS = 1 << 16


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
                if count == found.size:
                    found = grown(found, count + 1)
                found[count] = following
                count += 1
                current = following
            if following != -1:
                break
        if n + count > owner.size:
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
    triangle, by owner, then triangle.

    The pass files each triangle under its asked corners in rows of :data:`STAR_ROOM` slots per
    star; only when a star has more triangles is a second pass made, that counts them first.
    """
    index = np.full(n_vertices, -1, np.int64)
    index[vertices] = np.arange(vertices.size)
    # Most corners are not asked for: a flag per vertex, eight times smaller, stays in cache.
    asked = np.zeros(n_vertices, np.bool_)
    asked[vertices] = True
    filed = np.empty((vertices.size, STAR_ROOM), np.int64)
    degree = np.zeros(vertices.size, np.int64)
    crowded = False
    for t in range(corners.shape[0]):
        for c in range(3):
            if asked[corners[t, c]]:
                k = index[corners[t, c]]
                if degree[k] < STAR_ROOM:
                    filed[k, degree[k]] = t
                else:
                    crowded = True
                degree[k] += 1
    if crowded:
        return _stars_by_count(corners, index, asked, degree)
    total = degree.sum()
    owner, triangle = np.empty(total, np.int64), np.empty(total, np.int64)
    at = 0
    for k in range(vertices.size):
        for j in range(degree[k]):
            owner[at], triangle[at] = k, filed[k, j]
            at += 1
    return owner, triangle


@jit
def _stars_by_count(corners, index, asked, degree):
    """:func:`_stars_by_pass` from the star sizes ``degree``, by a second pass over every
    triangle."""
    offset = np.zeros(degree.size + 1, np.int64)
    offset[1:] = np.cumsum(degree)
    owner = np.empty(offset[-1], np.int64)
    triangle = np.empty(offset[-1], np.int64)
    for t in range(corners.shape[0]):
        for c in range(3):
            if asked[corners[t, c]]:
                k = index[corners[t, c]]
                owner[offset[k]], triangle[offset[k]] = k, t
                offset[k] += 1
    return owner, triangle


@jit
def by_owner(owner, n_owners):
    """The stable order of ``owner`` (values below ``n_owners``), as ``np.argsort(owner,
    kind="stable")`` gives it, by counting."""
    start = np.zeros(n_owners + 1, np.int64)
    for k in owner:
        start[k + 1] += 1
    start = np.cumsum(start)
    order = np.empty(owner.size, np.int64)
    for pair in range(owner.size):
        order[start[owner[pair]]] = pair
        start[owner[pair]] += 1
    return order


@jit
def greedy_independent_stars(owner, triangle, n_owners, n_slots, excluded):
    """:func:`.fit.independent_stars` as the sequential greedy it equals: owners by index
    (``owner`` sorted), each chosen, unless ``excluded`` (size 0: none is), when none of its
    triangles belongs to an owner chosen before.

    The rounds of :func:`.fit.independent_stars` choose an owner exactly when it comes first among
    the undecided on each of its triangles, so each owner waits for every lower owner sharing a
    triangle with it and is chosen exactly when none of those was: the same set.
    """
    chosen = np.zeros(n_owners, np.bool_)
    taken = np.zeros(n_slots, np.bool_)
    start = 0
    while start < owner.size:
        stop = start
        free = excluded.size == 0 or not excluded[owner[start]]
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
def _hat(cols, rows, i0, i1, i2, col, row):
    """The plane of the barycentric weight of the corner at ``col, row`` over triangle
    ``i0, i1, i2`` (a vertex is the only one at its cell)."""
    return plane(
        cols,
        rows,
        i0,
        i1,
        i2,
        1.0 if cols[i0] == col and rows[i0] == row else 0.0,
        1.0 if cols[i1] == col and rows[i1] == row else 0.0,
        1.0 if cols[i2] == col and rows[i2] == row else 0.0,
    )


@jit
def _pairs(cols, rows, vertex_z, corners, vertices, owner, triangle, order):
    """``owner, triangle`` pairs visited in ``order``: the
    :func:`.compiled_scan.gathered_corners` of their triangles, and the cell (``col, row``) of
    their star vertices."""
    corner_cols, corner_rows, corner_z = gathered_corners(cols, rows, vertex_z, corners, triangle[order])
    own_col, own_row = np.empty(order.size, np.int64), np.empty(order.size, np.int64)
    for j in range(order.size):
        vertex = vertices[owner[order[j]]]
        own_col[j], own_row[j] = cols[vertex], rows[vertex]
    return corner_cols, corner_rows, corner_z, own_col, own_row


@jit
def hopeless_stars(
    z,
    valid,
    ncols,
    cols,
    rows,
    vertex_z,
    vertices,
    corners,
    owner,
    triangle,
    key,
    cell,
    n_coverable,
    n_cells,
    exact,
    reach,
    bound,
    min_weight,
):
    """:meth:`.fit.StarFit._hopeless_stars`: which star triangles (``owner, triangle`` pairs, the
    triangles' corners in ``corners``) constrain the moves, by the scans ``key, cell,
    n_coverable, n_cells, exact`` of every slot and ``reach``, and which vertices have an empty
    interval of moves at the worst cells of those triangles and their own cell; ``valid`` of
    size 0 when every cell is valid.  The pairs of a star found hopeless in an earlier chunk are
    skipped (not marked constrained): whether an interval is empty does not depend on the order
    of its constraints."""
    lower = np.full(vertices.size, -np.inf)
    upper = np.full(vertices.size, np.inf)
    constrained = np.zeros(vertices.size, np.bool_)
    use = np.zeros(owner.size, np.bool_)
    star_of, triangle_of = np.empty(GATHERED_PAIRS, np.int64), np.empty(GATHERED_PAIRS, np.int64)
    # In chunks, so that the gathered corners stay small.
    for first in range(0, owner.size, GATHERED_PAIRS):
        n = 0
        for pair in range(first, min(first + GATHERED_PAIRS, owner.size)):
            t, star = triangle[pair], owner[pair]
            if lower[star] > upper[star]:
                continue
            use[pair] = exact[t] and n_coverable[t] == n_cells[t] and key[t] <= reach
            if use[pair] and key[t] >= 0:
                star_of[n], triangle_of[n] = star, t
                n += 1
        corner_cols, corner_rows, corner_z = gathered_corners(cols, rows, vertex_z, corners, triangle_of[:n])
        worst = cell[triangle_of[:n]]
        cell_z = z[worst]
        for j in range(n):
            i0, i1, i2 = 3 * j, 3 * j + 1, 3 * j + 2
            star = star_of[j]
            s0, s1, s2 = plane(corner_cols, corner_rows, i0, i1, i2, corner_z[i0], corner_z[i1], corner_z[i2])
            w0, w1, w2 = _hat(corner_cols, corner_rows, i0, i1, i2, cols[vertices[star]], rows[vertices[star]])
            x, y = float(worst[j] % ncols), float(worst[j] // ncols)
            error = s0 * x + s1 * y + s2 - cell_z[j]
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
    return use, lower > upper


@jit
def _fits_sparsely(
    z, valid, ncols, corner_cols, corner_rows, corner_z, own_col, own_row, start, stop, bound, min_weight, spans
):
    """Whether the interval of moves of the star of pairs ``start .. stop - 1`` (as
    :func:`star_intervals` orders them) is non-empty at the cells of its large triangles on
    every :data:`SPARSE_STRIDE`-th row and column, a subset of its constraints; returns that
    and ``spans``."""
    low, high = -np.inf, np.inf
    for pair in range(start, stop):
        i0, i1, i2 = 3 * pair, 3 * pair + 1, 3 * pair + 2
        if abs(doubled_area(corner_cols, corner_rows, i0, i1, i2)) <= 2 * SPARSE_TRY_CELLS:
            continue
        s0, s1, s2 = plane(corner_cols, corner_rows, i0, i1, i2, corner_z[i0], corner_z[i1], corner_z[i2])
        w0, w1, w2 = _hat(corner_cols, corner_rows, i0, i1, i2, own_col[pair], own_row[pair])
        n, spans = triangle_spans(corner_cols, corner_rows, i0, i1, i2, SPARSE_STRIDE, spans)
        for run in range(n):
            r = spans[run, 0]
            first = -(-spans[run, 1] // SPARSE_STRIDE) * SPARSE_STRIDE
            for c in range(first, spans[run, 2] + 1, SPARSE_STRIDE):
                cell = r * ncols + c
                if valid.size and not valid[cell]:
                    continue
                error = s0 * c + s1 * r + s2 - z[cell]
                weight = w0 * c + w1 * r + w2
                if weight > min_weight:
                    low = max(low, (-bound - error) / weight)
                    high = min(high, (bound - error) / weight)
                    if low > high:
                        return False, spans
    return True, spans


@jit
def star_intervals(z, valid, ncols, cols, rows, vertex_z, vertices, corners, owner, triangle, bound, min_weight):
    """:meth:`.fit.StarFit._moves` over every star at once.

    ``owner, triangle`` (p,, sorted by owner) are the constrained star triangles, as indices into
    ``vertices`` and slots of ``corners`` (the triangles' vertex ids); ``valid`` of size 0 when
    every cell is valid.  Returns ``lower, upper, middle`` per vertex and ``key, best`` per pair.
    A star's scan stops as soon as its interval is empty.
    """
    lower = np.full(vertices.size, -np.inf)
    upper = np.full(vertices.size, np.inf)
    middle = np.zeros(vertices.size)
    key = np.full(owner.size, -1.0)
    best = np.zeros(owner.size, np.int64)
    all_valid = valid.size == 0
    # Stars in the tile order of their vertices: each star's pairs stay together and in order.
    order = tile_order(cols, rows, vertices[owner])
    corner_cols, corner_rows, corner_z, own_col, own_row = _pairs(
        cols, rows, vertex_z, corners, vertices, owner, triangle, order
    )
    col, row, spans = np.empty(64, np.int64), np.empty(64, np.int64), np.empty((8, 3), np.int64)
    # The star's cells, with their error and weight, kept from the interval to the rescoring.
    cell, usable, error, weight = np.empty(256, np.int64), np.empty(256, np.bool_), np.empty(256), np.empty(256)
    first = np.empty(64, np.int64)
    start = 0
    while start < owner.size:
        stop = start
        while stop < owner.size and owner[order[stop]] == owner[order[start]]:
            stop += 1
        star = owner[order[start]]
        # First the star's interval of moves, then each triangle's largest distance after the move.
        n, low, high = 0, -np.inf, np.inf
        fits, spans = _fits_sparsely(
            z, valid, ncols, corner_cols, corner_rows, corner_z, own_col, own_row, start, stop, bound, min_weight, spans
        )
        if not fits:
            low, high = np.inf, -np.inf
        if stop - start + 1 > first.size:
            first = grown(first, stop - start + 1)
        for pair in range(start, stop):
            if low > high:
                break
            i0, i1, i2 = 3 * pair, 3 * pair + 1, 3 * pair + 2
            s0, s1, s2 = plane(corner_cols, corner_rows, i0, i1, i2, corner_z[i0], corner_z[i1], corner_z[i2])
            w0, w1, w2 = _hat(corner_cols, corner_rows, i0, i1, i2, own_col[pair], own_row[pair])
            count, col, row, spans = lattice_points(corner_cols, corner_rows, i0, i1, i2, col, row, spans)
            if n + count > cell.size:  # only then: each array passed to a call costs reference counts
                cell, usable = grown(cell, n + count), grown(usable, n + count)
                error, weight = grown(error, n + count), grown(weight, n + count)
            first[pair - start] = n
            for j in range(count):
                cell[n] = row[j] * ncols + col[j]
                usable[n] = all_valid or valid[cell[n]]
                error[n] = s0 * col[j] + s1 * row[j] + s2 - z[cell[n]]
                weight[n] = w0 * col[j] + w1 * row[j] + w2
                if usable[n] and weight[n] > min_weight:
                    low = max(low, (-bound - error[n]) / weight[n])
                    high = min(high, (bound - error[n]) / weight[n])
                    if low > high:
                        break
                n += 1
        if low > high:
            # No move fits: the rest of the star need not be scanned, nor its triangles scored.
            lower[star], upper[star] = np.inf, -np.inf
            start = stop
            continue
        first[stop - start] = n
        lower[star], upper[star] = low, high
        if math.isfinite(low):
            middle[star] = 0.5 * (low + high)
        for pair in range(start, stop):
            top, where = -np.inf, 0
            for j in range(first[pair - start], first[pair - start + 1]):
                after = abs(error[j] + weight[j] * middle[star]) if usable[j] else -1.0
                if after > top:
                    top, where = after, cell[j]
            key[order[pair]], best[order[pair]] = top, where
        start = stop
    return lower, upper, middle, key, best
