"""Gray et al.'s sweep on a raster compiled (:mod:`..compiled`): the same results as
:mod:`.flooding`, bit for bit.

The numpy path ranks every cell by one global sort and builds its arrays from the ranks; these
loops compare cells by their keys directly (``(h, id)``, or ``(lo, start, id)`` for the bounds,
the order in which the numpy path breaks ties), so no sort of the cells, no rank and no parent
array is needed: a cell's parent in the descent forest is found again from its neighbours when a
walk needs it.  Basins, passes (a hash table of basin pairs), the sweep (union-find over the
passes and the queries, in increasing level) and the fills (Kruskal over the passes) follow the
numpy path's definitions, so the outlets, the minimum spanning tree of the bounds' basins and
hence the chosen surface are the same.  The working memory is one int32 label and one value a
cell beside the inputs.  Import this module only when :func:`..compiled.use_compiled` is true:
importing it imports numba.
"""

from typing import NamedTuple

import numpy as np

from ..compiled import jit
from ..errors import InputError, check_cancelled
from .flooding import _stable_argsort
from .graph import _OFFSETS

# The pairs of adjacent basins are gathered in bands of rows of about this many cells, and
# room is made first for this many (a pair that crosses bands comes once a band) a basin.
BAND_CELLS = 1 << 18
CANDIDATES_PER_BASIN = 5
EMPTY = -1


def grid_minima_sweep(graph, lo, hi, s, boundary_drains, is_cancelled):
    """:func:`.flooding.minima_sweep` on a :class:`.graph.GridGraph`, with ``s`` the reference
    clipped into the bounds: a new array, which becomes the lowered surface ``g`` in place."""
    rows, cols = graph.shape
    valid = graph.valid
    half = np.array(_OFFSETS[graph.connectivity], dtype=np.int64)
    # Every neighbour, in the order of GridGraph.neighbours.
    full = np.array([(sign * dr, sign * dc) for dr, dc in half for sign in (1, -1)], dtype=np.int64)
    grid = _Grid(valid, rows, cols, half[:, 0].copy(), half[:, 1].copy(), full[:, 0].copy(), full[:, 1].copy())
    drains = graph.boundary if boundary_drains else np.zeros(0, dtype=bool)

    # The bounds' basins, in the order (lo, s, id) of the numpy path's (shared or fresh) ones.
    lower = _GridBasins(grid, lo, s, s)
    check_cancelled(is_cancelled)
    query = _basin_minima(hi, lower.label, lower.k)
    roots, root_cells = _lowest_outlets(lo, lower.label, drains, np.zeros(0, np.int64), lower.k)
    heights = np.concatenate([lo[lower.pass_cell], lo[root_cells]])
    outlets = _necessary_outlets(
        lower.k, lower.keys, roots, heights, _stable_argsort(heights), query, _stable_argsort(query), lower.bottom
    )
    del query, heights
    check_cancelled(is_cancelled)

    # The fill of s runs on the same basins when s never rises along their forest (it does not
    # when the numpy path shares them between lo and s), else on basins of its own.
    surface = lower if lower.monotone else _GridBasins(grid, s, s, s)
    surface_weights = s[surface.weight_cell]
    sources = _too_high(s, surface.label, _drain_levels_of(surface, s, surface_weights, drains, outlets), hi)
    if len(sources):
        check_cancelled(is_cancelled)
        roots, root_cells = _lowest_outlets(lo, lower.label, drains, outlets, lower.k)
        edge_cells = np.concatenate([lower.pass_cell, root_cells])
        weights = lo[edge_cells]
        # scipy's spanning tree takes the edges by their ranks: height, then index.
        order = _stable_argsort(weights)
        changed, changed_parent = _capped(
            lower.k, lower.keys, roots, edge_cells, weights, order, sources, hi, lo, s, lower.label,
            surface.k1, surface.k2, grid.valid, rows, cols, grid.full_dr, grid.full_dc,
        )  # fmt: skip
        del edge_cells, weights, order, sources
        if np.all(s[changed_parent] <= s[changed]):
            _lowered_passes(
                surface_weights, surface.keys, surface.k, surface.label, s, changed, valid, rows, cols, grid.full_dr,
                grid.full_dc,
            )  # fmt: skip
        else:
            surface = lower = None
            surface = _GridBasins(grid, s, s, s)
            surface_weights = s[surface.weight_cell]
    # The fill in place: s becomes z (nodata cells keep s).
    _filled_surface(s, surface.label, _drain_levels_of(surface, s, surface_weights, drains, outlets), s)
    return s, outlets


class _Grid(NamedTuple):
    """A raster's cells and neighbours for the loops: the flat valid mask, its shape, and the
    neighbour offsets, once per undirected edge (``half``) and all of them (``full``)."""

    valid: np.ndarray
    rows: int
    cols: int
    half_dr: np.ndarray
    half_dc: np.ndarray
    full_dr: np.ndarray
    full_dc: np.ndarray


class _GridBasins:
    """The descent forest of the cells in the order ``(k1, k2, id)``, its basins and passes.

    ``label`` (basin of each cell, -1 for nodata), ``bottom`` (each basin's lowest cell),
    ``keys``/``u``/``v`` (pairs of adjacent basins, sorted), ``pass_cell`` (each pair's pass: the
    earliest higher end of its edges, in this order), ``weight_cell`` (the same in the order of
    ``weight``, whose height at it is the lowest max of ``weight`` over the pair's edges) and
    ``monotone`` (whether ``weight`` never rises along the forest).
    """

    def __init__(self, grid, k1, k2, weight):
        valid, rows, cols, _, _, full_dr, full_dc = grid
        self.k1, self.k2 = k1, k2
        self.label = np.empty(rows * cols, dtype=np.int32 if rows * cols < 2**31 - 2 else np.int64)
        self.bottom, self.monotone = _descent_basins(k1, k2, weight, valid, rows, cols, full_dr, full_dc, self.label)
        self.k = len(self.bottom)
        self.keys, self.pass_cell, self.weight_cell = _basin_passes(k1, k2, weight, self.label, self.k, grid)


def _drain_levels_of(basins, h, weights, drains, outlets):
    """Each basin's height in the fill of ``h`` draining to ``drains`` and ``outlets``: its
    bottleneck height to them over ``basins`` (which descend in h), with pass heights ``weights``."""
    roots, root_cells = _lowest_outlets(h, basins.label, drains, outlets, basins.k)
    edge_weights = np.concatenate([weights, h[root_cells]])
    level = _drain_levels(basins.k, basins.keys, roots, _stable_argsort(edge_weights))
    if np.any(level < 0):
        raise InputError("a connected part of the terrain has no outlet to drain to; give it a boundary or an outlet")
    return edge_weights[level].astype(np.float64)


@jit
def _before(k1, k2, a, b):
    """Whether cell ``a`` comes before cell ``b`` in the order of ``(k1, k2, id)``."""
    if k1[a] != k1[b]:
        return k1[a] < k1[b]
    if k2[a] != k2[b]:
        return k2[a] < k2[b]
    return a < b


@jit
def _row_col(cell, cols):
    """The row and column of a cell (ids are never negative: no floor correction, unlike divmod)."""
    row = np.uint64(cell) // np.uint64(cols)
    return np.int64(row), np.int64(cell - np.int64(row) * cols)


@jit
def _lowest(k1, k2, valid, rows, cols, dr, dc, cell):
    """The earliest of ``cell`` and its valid neighbours: its parent in the descent forest."""
    r, c = _row_col(cell, cols)
    return _lowest_at(k1, k2, valid, rows, cols, dr, dc, r, c)


@jit
def _lowest_at(k1, k2, valid, rows, cols, dr, dc, r, c):
    """:func:`_lowest` of the cell at row ``r``, column ``c``."""
    cell = r * cols + c
    best, best1, best2 = cell, k1[cell], k2[cell]
    inside = 0 < r < rows - 1 and 0 < c < cols - 1
    for i in range(len(dr)):
        if inside:
            other = cell + dr[i] * cols + dc[i]
        else:
            nr, nc = r + dr[i], c + dc[i]
            if not (0 <= nr < rows and 0 <= nc < cols):
                continue
            other = nr * cols + nc
        if not valid[other]:
            continue
        # _before(k1, k2, other, best), with the best keys held.
        key1 = k1[other]
        if key1 < best1 or (key1 == best1 and (k2[other] < best2 or (k2[other] == best2 and other < best))):
            best, best1, best2 = other, key1, k2[other]
    return best


@jit
def _descent_basins(k1, k2, weight, valid, rows, cols, dr, dc, label):
    """Fill ``label`` with each valid cell's basin (basins numbered by their bottoms' ids, -1 for
    nodata); return the bottoms and whether ``weight`` never rises from a cell to its parent.

    While the trees are climbed, a labelled cell holds its basin and an unlabelled one ``-2 -
    parent``."""
    n = rows * cols
    k = 0
    monotone = True
    for r in range(rows):
        for c in range(cols):
            cell = r * cols + c
            if not valid[cell]:
                label[cell] = -1
                continue
            parent = _lowest_at(k1, k2, valid, rows, cols, dr, dc, r, c)
            if parent == cell:
                label[cell] = k
                k += 1
            else:
                label[cell] = -2 - parent
                if weight[parent] > weight[cell]:
                    monotone = False
    bottom = np.empty(k, np.int64)
    for cell in range(n):
        if label[cell] >= 0:
            bottom[label[cell]] = cell
    for cell in range(n):
        if label[cell] <= -2:
            up = -2 - label[cell]
            while label[up] <= -2:
                up = -2 - label[up]
            basin = label[up]
            up = cell
            while label[up] <= -2:
                parent = -2 - label[up]
                label[up] = basin
                up = parent
    return bottom, monotone


@jit
def _slot(keys, key):
    """The slot of ``key`` in an open-addressing table, or the empty slot where it goes."""
    mask = len(keys) - 1
    slot = np.int64((np.uint64(key) * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(33)) & mask
    while keys[slot] != EMPTY and keys[slot] != key:
        slot = (slot + 1) & mask
    return slot


@jit
def _grown(array, size):
    """``array`` in a new array of ``size`` entries (the rest unset)."""
    grown = np.empty(size, array.dtype)
    grown[: len(array)] = array
    return grown


@jit
def _pass_candidates(k1, k2, weight, label, k, valid, rows, cols, dr, dc):
    """Every pair of adjacent basins (key ``u * (k + 1) + v``, u < v) with its pass cells in the
    orders ``(k1, k2, id)`` and ``(weight, id)``, once for each band of rows that it crosses:
    a small hash table of one band's pairs stays in the cache, where one of all pairs would not."""
    band = max(1, BAND_CELLS // cols)
    table = np.full(1 << 12, EMPTY, np.int64)
    slot_of = np.empty(len(table), np.int64)  # each table slot's entry in the output
    n_out = 0
    out_keys = np.empty(CANDIDATES_PER_BASIN * k + 1024, np.int64)
    out_cells = np.empty(len(out_keys), label.dtype)
    out_weight_cells = np.empty(len(out_keys), label.dtype)
    for first_row in range(0, rows, band):
        table[:] = EMPTY
        band_start = n_out
        for r in range(first_row, min(rows, first_row + band)):
            for c in range(cols):
                a = r * cols + c
                if not valid[a]:
                    continue
                for i in range(len(dr)):
                    nr, nc = r + dr[i], c + dc[i]
                    if nr >= rows or nc < 0 or nc >= cols:
                        continue
                    b = nr * cols + nc
                    if not valid[b] or label[a] == label[b]:
                        continue
                    key = min(label[a], label[b]) * np.int64(k + 1) + max(label[a], label[b])
                    high = b if _before(k1, k2, a, b) else a
                    weight_high = b if _before(weight, weight, a, b) else a
                    slot = _slot(table, key)
                    if table[slot] != EMPTY:
                        j = slot_of[slot]
                        if _before(k1, k2, high, out_cells[j]):
                            out_cells[j] = high
                        if _before(weight, weight, weight_high, out_weight_cells[j]):
                            out_weight_cells[j] = weight_high
                        continue
                    if n_out == len(out_keys):
                        size = n_out + n_out // 2
                        out_keys = _grown(out_keys, size)
                        out_cells = _grown(out_cells, size)
                        out_weight_cells = _grown(out_weight_cells, size)
                    table[slot], slot_of[slot] = key, n_out
                    out_keys[n_out], out_cells[n_out], out_weight_cells[n_out] = key, high, weight_high
                    n_out += 1
                    if 2 * (n_out - band_start) > len(table):
                        # Twice the slots, this band's pairs entered again.
                        table = np.full(2 * len(table), EMPTY, np.int64)
                        slot_of = np.empty(len(table), np.int64)
                        for j in range(band_start, n_out):
                            slot = _slot(table, out_keys[j])
                            table[slot], slot_of[slot] = out_keys[j], j
    return out_keys[:n_out], out_cells[:n_out], out_weight_cells[:n_out]


@jit
def _merged_passes(k1, k2, weight, keys, cells, weight_cells, k):
    """The candidates of :func:`_pass_candidates` sorted by key, one per pair, with its
    earliest pass cells.  Sorted by a counting sort on the lower basin, then within each basin's
    pairs (by insertion, as they are few)."""
    start = np.zeros(k + 1, np.int64)
    for key in keys:
        start[key // (k + 1) + 1] += 1
    for basin in range(k):
        start[basin + 1] += start[basin]
    order = np.empty(len(keys), np.int64)
    fill = start[:-1].copy()
    for j in range(len(keys)):
        basin = keys[j] // (k + 1)
        order[fill[basin]] = j
        fill[basin] += 1
    for basin in range(k):
        first, stop = start[basin], start[basin + 1]
        if stop - first > 32:  # a basin with many neighbours (a lake among small pits)
            run = order[first:stop].copy()
            order[first:stop] = run[np.argsort(keys[run])]
            continue
        for i in range(first + 1, stop):
            j = order[i]
            while i > first and keys[order[i - 1]] > keys[j]:
                order[i] = order[i - 1]
                i -= 1
            order[i] = j
    n = 0
    for i in range(len(order)):
        n += i == 0 or keys[order[i]] != keys[order[i - 1]]
    merged_keys = np.empty(n, np.int64)
    merged_cells = np.empty(n, cells.dtype)
    merged_weight_cells = np.empty(n, cells.dtype)
    n = 0
    for j in order:
        if n and keys[j] == merged_keys[n - 1]:
            if _before(k1, k2, cells[j], merged_cells[n - 1]):
                merged_cells[n - 1] = cells[j]
            if _before(weight, weight, weight_cells[j], merged_weight_cells[n - 1]):
                merged_weight_cells[n - 1] = weight_cells[j]
        else:
            merged_keys[n], merged_cells[n], merged_weight_cells[n] = keys[j], cells[j], weight_cells[j]
            n += 1
    return merged_keys, merged_cells, merged_weight_cells


def _basin_passes(k1, k2, weight, label, k, grid):
    """The pairs of adjacent basins sorted (keys), their pass cells in the order ``(k1, k2, id)``
    and in the order ``(weight, id)``."""
    candidates = _pass_candidates(
        k1, k2, weight, label, k, grid.valid, grid.rows, grid.cols, grid.half_dr, grid.half_dc
    )
    return _merged_passes(k1, k2, weight, *candidates, k)


@jit
def _basin_minima(values, label, k):
    """The least of ``values`` over each basin's cells."""
    least = np.full(k, np.inf)
    for cell in range(len(label)):
        basin = label[cell]
        if basin >= 0 and values[cell] < least[basin]:
            least[basin] = values[cell]
    return least.astype(values.dtype)


@jit
def _lowest_outlets(h, label, mask, extra, k):
    """The basins holding an outlet (a ``mask`` cell, when ``mask`` is not empty, or an ``extra``
    cell), ascending, and each one's lowest outlet in the order ``(h, id)``."""
    lowest = np.full(k, -1, np.int64)
    for cell in range(len(mask)):
        if mask[cell] and label[cell] >= 0:
            basin = label[cell]
            if lowest[basin] < 0 or _before(h, h, cell, lowest[basin]):
                lowest[basin] = cell
    for cell in extra:
        basin = label[cell]
        if lowest[basin] < 0 or _before(h, h, cell, lowest[basin]):
            lowest[basin] = cell
    basins = np.flatnonzero(lowest >= 0)
    return basins, lowest[basins]


@jit
def _ends(keys, k, roots, i):
    """The two ends of edge ``i``: a pair of basins (``keys[i]``), or after the pairs a basin
    holding an outlet and the root ``k``."""
    if i < len(keys):
        u = keys[i] // (k + 1)
        return u, keys[i] - u * (k + 1)
    return roots[i - len(keys)], k


@jit
def _find(root, a):
    while root[a] != a:
        root[a] = root[root[a]]
        a = root[a]
    return a


@jit
def _necessary_outlets(k, keys, roots, heights, edges, query, asked, bottom):
    """Gray et al.'s sweep (:func:`.flooding._necessary_outlets`): the passes and the edges to the
    outlet root ``k`` (at ``heights``) join components in increasing height (order ``edges``),
    before the queries at the same level; the queries come in increasing level, ties in basin
    order (order ``asked``), and one whose component holds no outlet opens one at its basin's
    bottom."""
    root = np.arange(k + 1)
    hit = np.zeros(k + 1, np.bool_)
    hit[k] = True
    outlets = np.empty(k, np.int64)
    n_outlets = 0
    e = 0
    for basin in asked:
        level = query[basin]
        while e < len(edges) and heights[edges[e]] <= level:
            a, b = _ends(keys, k, roots, edges[e])
            a, b = _find(root, a), _find(root, b)
            if a != b:
                root[a] = b
                hit[b] = hit[b] or hit[a]
            e += 1
        a = _find(root, basin)
        if not hit[a]:
            hit[a] = True
            outlets[n_outlets] = bottom[basin]
            n_outlets += 1
    return outlets[:n_outlets].copy()


@jit
def _drain_levels(k, keys, roots, order):
    """For each basin, the edge (index into the passes followed by the root edges) at which it
    joins the root ``k`` when the edges join components in ``order`` (Kruskal): its bottleneck
    height to the outlets; -1 when it never does."""
    root = np.arange(k + 1)
    drained = np.zeros(k + 1, np.bool_)
    drained[k] = True
    # Each component's basins as a linked list, to hand them their level when it drains.
    head = np.arange(k + 1)
    head[k] = -1
    tail = head.copy()
    following = np.full(k + 1, -1, np.int64)
    level = np.full(k, -1, np.int64)
    for i in order:
        a, b = _ends(keys, k, roots, i)
        a, b = _find(root, a), _find(root, b)
        if a == b:
            continue
        if drained[a] != drained[b]:
            member = head[b] if drained[a] else head[a]
            while member >= 0:
                level[member] = i
                member = following[member]
        # Join a into b, a's list after b's.
        if head[a] >= 0:
            if head[b] >= 0:
                following[tail[b]] = head[a]
            else:
                head[b] = head[a]
            tail[b] = tail[a]
        root[a] = b
        drained[b] = drained[a] or drained[b]
    return level


@jit
def _filled_surface(h, label, level, out):
    """``out = max(level of the cell's basin, h)``, as ``np.maximum(level[label], h)`` (nodata keeps h)."""
    for cell in range(len(h)):
        basin = label[cell]
        if basin < 0:
            out[cell] = h[cell]
        else:
            out[cell] = level[basin] if level[basin] >= h[cell] else h[cell]


@jit
def _too_high(h, label, level, hi):
    """The valid cells whose fill, ``max(level of the basin, h)``, rises above their upper bound."""
    count = 0
    for cell in range(len(h)):
        if label[cell] >= 0 and max(level[label[cell]], h[cell]) > hi[cell]:
            count += 1
    cells = np.empty(count, np.int64)
    count = 0
    for cell in range(len(h)):
        if label[cell] >= 0 and max(level[label[cell]], h[cell]) > hi[cell]:
            cells[count] = cell
            count += 1
    return cells


@jit
def _spanning_tree(k, keys, roots, order):
    """The edges of the minimum spanning forest of the passes and root edges taken in ``order``
    (distinct ranks: the one scipy finds), hung from the root ``k``: each basin's parent basin
    and edge (``k`` and -1 when no outlet is reached), and the basins in breadth-first order."""
    root = np.arange(k + 1)
    tree = np.empty(k, np.int64)
    n_tree = 0
    for i in order:
        a, b = _ends(keys, k, roots, i)
        ra, rb = _find(root, a), _find(root, b)
        if ra != rb:
            root[ra] = rb
            tree[n_tree] = i
            n_tree += 1
    degree = np.zeros(k + 2, np.int64)
    for t in range(n_tree):
        i = tree[t]
        a, b = _ends(keys, k, roots, i)
        degree[a + 1] += 1
        degree[b + 1] += 1
    start = np.cumsum(degree)
    fill = start[:-1].copy()
    neighbour = np.empty(2 * n_tree, np.int64)
    via = np.empty(2 * n_tree, np.int64)
    for t in range(n_tree):
        i = tree[t]
        a, b = _ends(keys, k, roots, i)
        neighbour[fill[a]], via[fill[a]] = b, i
        fill[a] += 1
        neighbour[fill[b]], via[fill[b]] = a, i
        fill[b] += 1
    parent = np.full(k, k, np.int64)
    edge = np.full(k, -1, np.int64)
    seen = np.zeros(k + 1, np.bool_)
    seen[k] = True
    queue = np.empty(k + 1, np.int64)
    queue[0] = k
    size = 1
    head = 0
    while head < size:
        a = queue[head]
        head += 1
        for j in range(start[a], start[a + 1]):
            b = neighbour[j]
            if not seen[b]:
                seen[b] = True
                parent[b], edge[b] = a, via[j]
                queue[size] = b
                size += 1
    return parent, edge, queue[1:size].copy()


@jit
def _walk(caps, cell, value, k1, k2, valid, rows, cols, dr, dc):
    """Lower the caps down the descent forest from ``cell`` while ``value`` is below them;
    ``caps`` is a hash table of (cells, caps, entries), returned as it may have grown."""
    cells, values, used = caps
    while True:
        slot = _slot(cells, cell)
        if cells[slot] == EMPTY:
            cells[slot] = cell
            used += 1
        elif value >= values[slot]:
            break
        values[slot] = value
        if 2 * used > len(cells):
            cells, values = _grown_caps(cells, values)
        parent = _lowest(k1, k2, valid, rows, cols, dr, dc, cell)
        if parent == cell:
            break
        cell = parent
    return cells, values, used


@jit
def _grown_caps(cells, values):
    """The table of caps with twice the slots, the same entries."""
    new_cells = np.full(2 * len(cells), EMPTY, np.int64)
    new_values = np.empty(2 * len(cells), values.dtype)
    for old in range(len(cells)):
        if cells[old] != EMPTY:
            slot = _slot(new_cells, cells[old])
            new_cells[slot], new_values[slot] = cells[old], values[old]
    return new_cells, new_values


@jit
def _capped(
    k, keys, roots, edge_cells, weights, order, sources, hi, lo, s, label, fill_k1, fill_k2, valid, rows, cols, dr, dc
):
    """:meth:`.flooding._Basins.drain_path_caps` on the bounds' basins (``label``, forest of ``(lo,
    s, id)``), then ``g = max(lo, min(s, cap))`` in ``s`` on the capped cells; returns the cells
    that it lowered and their parents in the forest of ``(fill_k1, fill_k2, id)``.

    The caps are kept in a hash table: the drain paths hold few of the cells."""
    m = len(keys)
    parent, edge, breadth_first = _spanning_tree(k, keys, roots, order)
    need = np.full(k + 1, np.inf)
    for cell in sources:
        need[label[cell]] = min(need[label[cell]], hi[cell])
    for j in range(len(breadth_first) - 1, -1, -1):
        basin = breadth_first[j]
        if parent[basin] < k:
            need[parent[basin]] = min(need[parent[basin]], need[basin])
    size = 1 << 10
    while size < 8 * len(sources):
        size <<= 1
    caps = (np.full(size, EMPTY, np.int64), np.empty(size, np.float64), 0)
    for cell in sources:
        caps = _walk(caps, cell, np.float64(hi[cell]), lo, s, valid, rows, cols, dr, dc)
    for basin in range(k):
        if need[basin] == np.inf:
            continue
        e = edge[basin]
        high = edge_cells[e]
        caps = _walk(caps, high, need[basin], lo, s, valid, rows, cols, dr, dc)
        if e >= m:
            continue
        # The pass's lower end: a neighbour in the other basin no higher than the pass (the
        # last such in the order of :meth:`.graph.GridGraph.neighbours`, as numpy's assignment).
        other = parent[basin] if label[high] == basin else basin
        r, c = _row_col(high, cols)
        low = -1
        for i in range(len(dr)):
            nr, nc = r + dr[i], c + dc[i]
            if 0 <= nr < rows and 0 <= nc < cols:
                b = nr * cols + nc
                if valid[b] and label[b] == other and lo[b] <= weights[e]:
                    low = b
        if low >= 0:
            caps = _walk(caps, low, need[basin], lo, s, valid, rows, cols, dr, dc)
    cells, values, used = caps
    # The cells that g lowers, with their parents in the forest of the fill (read before s changes).
    changed = np.empty(used, np.int64)
    changed_parent = np.empty(used, np.int64)
    count = 0
    for slot in range(len(cells)):
        cell = cells[slot]
        if cell != EMPTY and _capped_value(s[cell], lo[cell], values[slot]) < s[cell]:
            changed[count] = cell
            changed_parent[count] = _lowest(fill_k1, fill_k2, valid, rows, cols, dr, dc, cell)
            count += 1
    for slot in range(len(cells)):
        cell = cells[slot]
        if cell != EMPTY:
            s[cell] = _capped_value(s[cell], lo[cell], values[slot])
    return changed[:count].copy(), changed_parent[:count].copy()


@jit
def _capped_value(s, lo, cap):
    """``np.maximum(lo, np.minimum(s, cap))`` for one cell."""
    lowered = s if s <= cap else cap
    return lo if lo >= lowered else lowered


@jit
def _lowered_passes(weights, keys, k, label, g, changed, valid, rows, cols, dr, dc):
    """The pass heights of a surface lowered to ``g`` at the ``changed`` cells: each pair's least
    of its old height and of its edges at a changed cell (:meth:`.flooding._Basins.lowered`)."""
    for a in changed:
        r, c = _row_col(a, cols)
        for i in range(len(dr)):
            nr, nc = r + dr[i], c + dc[i]
            if 0 <= nr < rows and 0 <= nc < cols:
                b = nr * cols + nc
                if not valid[b] or label[a] == label[b]:
                    continue
                key = min(label[a], label[b]) * np.int64(k + 1) + max(label[a], label[b])
                position = np.searchsorted(keys, key)
                height = g[a] if g[a] >= g[b] else g[b]
                if height < weights[position]:
                    weights[position] = height
