"""The decimation's cheap tests as compiled loops (:mod:`..compiled`): the same results as
:mod:`.decimation`, bit for bit.

Each candidate's test cells are visited once, against its own link or hole, instead of building
arrays of every (cell, triangle) pair.  Import this module only when
:func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import numpy as np

from ..compiled import jit
from .compiled_scan import plane
from .compiled_triangulation import _clip_ears, _links, orientation


@jit
def _far(z, valid, cell, low, high, threshold):
    """Whether the valid ``cell`` (any cell when ``valid`` is empty) is farther than
    ``threshold`` below ``low`` or above ``high``."""
    if valid.size and not valid[cell]:
        return False
    return z[cell] > high + threshold or z[cell] < low - threshold


@jit
def outside_link_range(
    z, valid, ncols, cols, rows, corners, vertex_z, fit_key, fit_cell, vertices, owner, triangle, threshold
):
    """:func:`.decimation._outside_link_range` of ``vertices`` with their stars as ``owner,
    triangle`` pairs (by owner): ``z`` and ``valid`` flat (``valid`` empty when every cell is),
    ``corners`` every triangle's vertex ids, ``fit_key, fit_cell`` the cached worst distance and
    cell of each triangle."""
    hopeless = np.zeros(vertices.size, np.bool_)
    first = 0
    while first < owner.size:
        k, stop = owner[first], first
        while stop < owner.size and owner[stop] == k:
            stop += 1
        high, low = -np.inf, np.inf
        for q in range(first, stop):
            for c in range(3):
                other = corners[triangle[q], c]
                if other != vertices[k]:
                    high = max(high, vertex_z[other])
                    low = min(low, vertex_z[other])
        own = rows[vertices[k]] * ncols + cols[vertices[k]]
        far = _far(z, valid, own, low, high, threshold)
        for q in range(first, stop):
            if far:
                break
            t = triangle[q]
            far = fit_key[t] >= 0 and _far(z, valid, fit_cell[t], low, high, threshold)
        hopeless[k] = far
        first = stop
    return hopeless


@jit
def _spoils_hole(z, ncols, cols, rows, vertex_z, new_corners, size, cell, threshold):
    """Whether a triangle of ``new_corners[:size]`` (a triangulation of a hole) that holds
    ``cell`` (inside or on it) is farther than ``threshold`` from it.  A cell strictly inside a
    triangle is in no other one, so the search stops there."""
    x, y = cell % ncols, cell // ncols
    for q in range(size):
        a, b, c = new_corners[q, 0], new_corners[q, 1], new_corners[q, 2]
        ab = orientation(cols, rows, a, b, x, y)
        if ab < 0:
            continue
        bc = orientation(cols, rows, b, c, x, y)
        if bc < 0:
            continue
        ca = orientation(cols, rows, c, a, x, y)
        if ca < 0:
            continue
        pa, pb, pc = plane(cols, rows, a, b, c, vertex_z[a], vertex_z[b], vertex_z[c])
        if abs(pa * x + pb * y + pc - z[cell]) > threshold:
            return True
        if ab > 0 and bc > 0 and ca > 0:
            return False
    return False


@jit
def _test_cells(valid, ncols, cols, rows, fit_key, fit_cell, vertex, pairs, cells):
    """Into ``cells``: the valid cells a hole of ``vertex`` is tested at, its own and the worst
    cell of each of its old star triangles ``pairs``; returns how many."""
    n = 0
    own = rows[vertex] * ncols + cols[vertex]
    if valid.size == 0 or valid[own]:
        cells[n] = own
        n += 1
    for t in pairs:
        if fit_key[t] >= 0 and (valid.size == 0 or valid[fit_cell[t]]):
            cells[n] = fit_cell[t]
            n += 1
    return n


@jit
def _failing_cell(z, ncols, cols, rows, vertex_z, corners, size, cells, n_cells, first, threshold):
    """The index in ``cells[:n_cells]`` of a cell at which the hole triangles ``corners[:size]``
    are farther than ``threshold``, ``cells[first]`` tried first (the one that ruled out the
    previous option usually rules out this one too), or -1 when there is none."""
    for k in range(n_cells):
        i = (first + k) % n_cells
        if _spoils_hole(z, ncols, cols, rows, vertex_z, corners, size, cells[i], threshold):
            return i
    return -1


@jit
def _beyond_every_hole(z, ncols, cols, rows, vertex_z, vertex, polygon, d, threshold):
    """Whether every triangle of link vertices ``polygon[:d]`` that holds the cell of ``vertex``
    is farther than ``threshold`` from it: then every triangulation of its hole fails the cheap
    tests there, and ear clipping and fans need not be built.  Each plane is evaluated from each
    of its three counter-clockwise corner orders, so that rounding decides as in the tests."""
    x, y = cols[vertex], rows[vertex]
    cell = y * ncols + x
    for i in range(d):
        for k in range(i + 1, d):
            for m in range(k + 1, d):
                a, b, c = polygon[i], polygon[k], polygon[m]
                turn = orientation(cols, rows, a, b, cols[c], rows[c])
                if turn == 0:
                    continue
                if turn < 0:
                    b, c = c, b
                if (
                    orientation(cols, rows, a, b, x, y) >= 0
                    and orientation(cols, rows, b, c, x, y) >= 0
                    and orientation(cols, rows, c, a, x, y) >= 0
                ):
                    for _ in range(3):
                        pa, pb, pc = plane(cols, rows, a, b, c, vertex_z[a], vertex_z[b], vertex_z[c])
                        if abs(pa * x + pb * y + pc - z[cell]) <= threshold:
                            return False
                        a, b, c = b, c, a
    return True


@jit
def _by_length(cols, rows, vertex, polygon, d, length, order):
    """``order[:d]``: the positions of ``polygon[:d]`` by squared distance to ``vertex``, ties in
    polygon order (an insertion sort: links are short)."""
    for k in range(d):
        w = polygon[k]
        length[k] = (cols[vertex] - cols[w]) ** 2 + (rows[vertex] - rows[w]) ** 2
        r = k
        while r > 0 and length[order[r - 1]] > length[k]:
            order[r] = order[r - 1]
            r -= 1
        order[r] = k


@jit
def _in_every(vertex, triangles, size):
    """Whether ``vertex`` is a corner of each of ``triangles[:size]``."""
    for q in range(size):
        if triangles[q, 0] != vertex and triangles[q, 1] != vertex and triangles[q, 2] != vertex:
            return False
    return True


@jit
def _fan(cols, rows, polygon, d, apex, corners):
    """The fan of ``polygon[:d]`` from its vertex ``apex`` into ``corners[:d - 2]``; False (and
    ``corners`` partly written) when one of its triangles is not counter-clockwise."""
    for i in range(1, d - 1):
        a, b, c = polygon[apex], polygon[(apex + i) % d], polygon[(apex + i + 1) % d]
        if orientation(cols, rows, a, b, cols[c], rows[c]) <= 0:
            return False
        corners[i - 1, 0], corners[i - 1, 1], corners[i - 1, 2] = a, b, c
    return True


@jit
def chosen_holes(
    z,
    valid,
    ncols,
    cols,
    rows,
    vertices,
    vertex_z,
    fit_key,
    fit_cell,
    removed,
    starts,
    attempt,
    candidate,
    first_pair,
    triangle,
    threshold,
):
    """:func:`.decimation._chosen_holes`: for each of ``removed`` (a triangle of each star in
    ``starts``, index ``candidate`` among the candidates, whose old star triangles are
    ``triangle[first_pair[i]:first_pair[i+1]]``), its ``attempt``-th option of
    :func:`.decimation._hole_options` that passes the cheap tests, the options made and tested
    one after another until it is found.  Returns ``owner, corners, hopeful`` and whether every
    vertex was interior (when not, the arrays are empty)."""
    walked = _links(vertices, cols.size, removed, starts)
    if walked is None:
        return np.zeros(0, np.int64), np.zeros((0, 3), np.int64), np.zeros(0, np.bool_), False
    link, offset = walked
    owner = np.empty(offset[-1] - 2 * removed.size, np.int64)
    corners = np.empty((owner.size, 3), np.int64)
    hopeful = np.zeros(removed.size, np.bool_)
    widest = int(np.max(np.diff(offset))) if removed.size else 0
    remaining = np.empty(widest, np.int64)
    ears = np.empty((widest, 3), np.int64)
    option = np.empty((widest, 3), np.int64)
    order = np.empty(widest, np.int64)
    length = np.empty(widest, np.int64)
    cells = np.empty(int(np.max(np.diff(first_pair))) + 1 if removed.size else 1, np.int64)
    at = 0
    for j in range(removed.size):
        v, d = removed[j], offset[j + 1] - offset[j]
        polygon = link[offset[j] : offset[j + 1]]
        pairs = triangle[first_pair[candidate[j]] : first_pair[candidate[j] + 1]]
        own = rows[v] * ncols + cols[v]
        if (valid.size == 0 or valid[own]) and _beyond_every_hole(
            z, ncols, cols, rows, vertex_z, v, polygon, d, threshold
        ):
            continue
        n_cells = _test_cells(valid, ncols, cols, rows, fit_key, fit_cell, v, pairs, cells)
        _clip_ears(cols, rows, polygon, d, remaining, ears, 0)
        passed, found, fan = 0, False, False
        failing = _failing_cell(z, ncols, cols, rows, vertex_z, ears, d - 2, cells, n_cells, 0, threshold)
        if failing < 0:
            passed, found, failing = 1, attempt[j] == 0, 0
        if not found:
            _by_length(cols, rows, v, polygon, d, length, order)
            for r in range(d):
                apex = order[r]
                if _in_every(polygon[apex], ears, d - 2) or not _fan(cols, rows, polygon, d, apex, option):
                    continue
                failing = _failing_cell(
                    z, ncols, cols, rows, vertex_z, option, d - 2, cells, n_cells, failing, threshold
                )
                if failing < 0:
                    failing = 0
                    if passed == attempt[j]:
                        found = fan = True
                        break
                    passed += 1
                if d == 4:  # a quadrilateral's fans from opposite corners are the same
                    break
        if found:
            hopeful[j] = True
            owner[at : at + d - 2] = j
            corners[at : at + d - 2] = option[: d - 2] if fan else ears[: d - 2]
            at += d - 2
    return owner[:at], corners[:at], hopeful, True
