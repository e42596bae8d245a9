"""The decimation's choice of a round as compiled loops (:mod:`..compiled`): the same results
as :mod:`.decimation`, bit for bit.

One pass over the triangles gathers every candidate's star triangles (:func:`gathered_stars`),
their corners and scans read through them where needed; each candidate is then tested
(:func:`link_range_tests`), ranked and chosen (:func:`chosen_stars`), and each chosen hole's
options made and tested (:func:`hole_choices`), star by star, its test cells visited once
against its own link or hole instead of building arrays of every (cell, triangle) pair.  The
tests and the hole options of different stars are independent: parts of them run on threads at
once.  Only the stars that changed since the previous round are sorted: the others keep their
order of that round's ranking, and the two are merged.  Import this module only when
:func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import numpy as np

from ..compiled import jit
from .compiled_scan import plane
from .compiled_triangulation import _clip_ears, _orientation_of, orientation
from .decimation import PLANE_SLACK

# Ranked vertices whose stars' places :func:`chosen_stars` reads ahead at once.
RANKED_BLOCK = 1 << 12
# Candidates whose link-range tests :func:`link_range_tests` gathers what they read for at once.
TESTED_AT_ONCE = 256
# The ranking sorts the loads' bits this many at a time.
RADIX_BITS = 11
# Chosen stars whose hole options :func:`hole_choices` gathers what they read for at once.
CHOSEN_AT_ONCE = 64


@jit
def _around(corners, t, v):
    """The corners after and before ``v`` in triangle ``t`` (counter-clockwise)."""
    c = 0 if corners[t, 0] == v else (1 if corners[t, 1] == v else 2)
    return corners[t, (c + 1) % 3], corners[t, (c + 2) % 3]


@jit
def _beyond_tolerance(weight_a, weight_b, weight_c, ha, hb, hc, h, threshold, largest, spread):
    """Whether the plane through heights ``ha, hb, hc`` is farther than ``threshold`` from
    ``h`` at a point of its triangle whose barycentric weights (times twice the area, integers)
    are ``weight_a, weight_b, weight_c``, from the exact value: 1 surely farther, -1 surely not,
    from every corner order :func:`.compiled_scan.plane` may take, 0 when rounding could decide
    (``largest``, ``spread``: the H and 2 Dh (Uy X + Ux Y) of :data:`.decimation.PLANE_SLACK`)."""
    area = weight_a + weight_b + weight_c
    if area <= 0:
        return 0
    off = abs(weight_a * ha + weight_b * hb + weight_c * hc - area * h)
    margin = 2.0 * PLANE_SLACK * (largest * area + spread)
    if off > area * threshold + margin:
        return 1
    if off < area * threshold - margin:
        return -1
    return 0


@jit
def _holding_weights(xa, ya, xb, yb, xc, yc, x, y):
    """The orientations of the point ``x, y`` against the edges ``ab``, ``bc`` and ``ca`` of a
    counter-clockwise triangle (its barycentric weights of ``c``, ``a`` and ``b`` times twice the
    area), or ``-1, -1, -1`` as soon as one is negative: the point is outside."""
    ab = _orientation_of(xa, ya, xb, yb, x, y)
    if ab < 0:
        return -1, -1, -1
    bc = _orientation_of(xb, yb, xc, yc, x, y)
    if bc < 0:
        return -1, -1, -1
    ca = _orientation_of(xc, yc, xa, ya, x, y)
    if ca < 0:
        return -1, -1, -1
    return ab, bc, ca


@jit
def _slack_scales(high, low, h, threshold, box, reach_x, reach_y):
    """:func:`_beyond_tolerance`'s ``largest`` and ``spread`` for plane heights in ``[low, high]``
    over corners in ``box`` (``left, right, top, bottom``), at a cell of height ``h`` and points
    within ``reach_x, reach_y`` of the origin."""
    left, right, top, bottom = box
    largest = max(abs(high), abs(low)) + abs(h) + threshold
    return largest, 2.0 * (high - low) * ((bottom - top) * reach_x + (right - left) * reach_y)


@jit
def _failing_cell(ncols, cols, rows, vertex_z, corners, size, cells, cell_z, n_cells, first, threshold):
    """The index in ``cells[:n_cells]`` (heights ``cell_z``) of a cell at which the hole
    triangles ``corners[:size]`` (a triangulation of a hole) are farther than ``threshold``,
    ``cells[first]`` tried first (the one that ruled out the previous option usually rules out
    this one too), or -1 when there is none.  A cell fails when a triangle that holds it (inside
    or on it) is farther than ``threshold`` from it, its plane evaluated only where
    :func:`_beyond_tolerance` leaves it to rounding; a cell strictly inside a triangle is in no
    other one.  One loop with no calls that take arrays: each such call costs two reference
    counts per array."""
    for k in range(n_cells):
        i = (first + k) % n_cells
        cell = cells[i]
        x, y = cell % ncols, cell // ncols
        h = cell_z[i]
        for q in range(size):
            a, b, c = corners[q, 0], corners[q, 1], corners[q, 2]
            xa, xb, xc, ya, yb, yc = cols[a], cols[b], cols[c], rows[a], rows[b], rows[c]
            ab, bc, ca = _holding_weights(xa, ya, xb, yb, xc, yc, x, y)
            if ab < 0:
                continue
            ha, hb, hc = vertex_z[a], vertex_z[b], vertex_z[c]
            largest, spread = _slack_scales(
                max(ha, hb, hc),
                min(ha, hb, hc),
                h,
                threshold,
                (min(xa, xb, xc), max(xa, xb, xc), min(ya, yb, yc), max(ya, yb, yc)),
                float(max(abs(x), abs(xa), abs(xb), abs(xc))),
                float(max(abs(y), abs(ya), abs(yb), abs(yc))),
            )
            side = _beyond_tolerance(bc, ca, ab, ha, hb, hc, h, threshold, largest, spread)
            if side == 0:
                pa, pb, pc = plane(cols, rows, a, b, c, ha, hb, hc)
                side = 1 if abs(pa * x + pb * y + pc - h) > threshold else -1
            if side > 0:
                return i
            if ab > 0 and bc > 0 and ca > 0:
                break
    return -1


@jit
def _beyond_every_hole(cols, rows, vertex_z, vertex, h, polygon, d, threshold):
    """Whether every triangle of link vertices ``polygon[:d]`` that holds the cell of ``vertex``
    (of height ``h``) is farther than ``threshold`` from it: then every triangulation of its hole fails the cheap
    tests there, and ear clipping and fans need not be built.  A plane counts as near when it is
    from one of its three counter-clockwise corner orders, so that rounding decides as in the
    tests; the planes are only evaluated so where the plane's value from the cell's barycentric
    weights (exact integers: the sum rounds in a few products only) is within
    :data:`.decimation.PLANE_SLACK` of the tolerance."""
    x, y = cols[vertex], rows[vertex]
    high, low = -np.inf, np.inf
    left, right, top, bottom = x, x, y, y
    for i in range(d):
        w = polygon[i]
        high, low = max(high, vertex_z[w]), min(low, vertex_z[w])
        left, right = min(left, cols[w]), max(right, cols[w])
        top, bottom = min(top, rows[w]), max(bottom, rows[w])
    largest, spread = _slack_scales(
        high,
        low,
        h,
        threshold,
        (left, right, top, bottom),
        float(max(abs(left), abs(right))),
        float(max(abs(top), abs(bottom))),
    )
    for i in range(d):
        for k in range(i + 1, d):
            for m in range(k + 1, d):
                a, b, c = polygon[i], polygon[k], polygon[m]
                turn = orientation(cols, rows, a, b, cols[c], rows[c])
                if turn == 0:
                    continue
                if turn < 0:
                    b, c = c, b
                weight_c, weight_a, weight_b = _holding_weights(
                    cols[a], rows[a], cols[b], rows[b], cols[c], rows[c], x, y
                )
                if weight_c < 0:
                    continue
                side = _beyond_tolerance(
                    weight_a, weight_b, weight_c, vertex_z[a], vertex_z[b], vertex_z[c], h, threshold, largest, spread
                )
                if side > 0:
                    continue
                if side < 0:
                    return False
                for _ in range(3):
                    pa, pb, pc = plane(cols, rows, a, b, c, vertex_z[a], vertex_z[b], vertex_z[c])
                    if abs(pa * x + pb * y + pc - h) <= threshold:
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
def _hole_choice(
    ncols,
    cols,
    rows,
    vertex_z,
    v,
    polygon,
    d,
    cells,
    cell_z,
    n_cells,
    attempt,
    threshold,
    remaining,
    ears,
    option,
    order,
    length,
):
    """The ``attempt``-th option of :func:`.decimation._chosen_holes` (the ear clipping, then the
    fans of :func:`.decimation._fan_order`) for the hole of ``v`` (link ``polygon[:d]`` from its
    start, test cells ``cells[:n_cells]`` with heights ``cell_z``, its own cell first when
    valid; a hole whose own cell is not :func:`_beyond_every_hole`) that passes the cheap tests,
    the options made and tested one after another until it is found: 0 when there is none, 1 for
    the ear clipping (in ``ears``), 2 for a fan (in ``option``); ``remaining``, ``order`` and
    ``length`` are scratch."""
    _clip_ears(cols, rows, polygon, d, remaining, ears, 0)
    passed = 0
    failing = _failing_cell(ncols, cols, rows, vertex_z, ears, d - 2, cells, cell_z, n_cells, 0, threshold)
    if failing < 0:
        if attempt == 0:
            return 1
        passed, failing = 1, 0
    _by_length(cols, rows, v, polygon, d, length, order)
    for r in range(d):
        apex = order[r]
        if _in_every(polygon[apex], ears, d - 2) or not _fan(cols, rows, polygon, d, apex, option):
            continue
        failing = _failing_cell(ncols, cols, rows, vertex_z, option, d - 2, cells, cell_z, n_cells, failing, threshold)
        if failing < 0:
            failing = 0
            if passed == attempt:
                return 2
            passed += 1
        if d == 4:  # a quadrilateral's fans from opposite corners are the same
            break
    return 0


@jit
def _link_cycle(after, before, first, d, current, link):
    """Into ``link[first:first + d]``: the link vertices of a star counter-clockwise from its
    triangle ``current``, as :func:`.compiled_triangulation._links` orders them, from the
    corners after and before the vertex in each of its triangles, ``after[first:first + d]``
    and ``before[first:first + d]``; False when the star is not closed."""
    for step in range(d):
        link[first + step] = after[current]
        # Counter-clockwise, the next triangle has the edge into this one's corner before v.
        following = first
        while following < first + d and after[following] != before[current]:
            following += 1
        if following == first + d:
            return False
        current = following
    return True


@jit
def _before(x, y):
    """``x < y`` as numba's sorts order floats: NaN last."""
    return x < y or (np.isnan(y) and not np.isnan(x))


@jit
def _merged(first, second, load):
    """The vertices of ``first`` and ``second``, each ordered by ``load`` and then by id, merged
    in that order: a stable sort of them all by ``load``, ties by id."""
    out = np.empty(first.size + second.size, np.int64)
    i = j = 0
    for at in range(out.size):
        if j == second.size:
            take_first = True
        elif i == first.size:
            take_first = False
        else:
            a, b = first[i], second[j]
            take_first = _before(load[a], load[b]) or (not _before(load[b], load[a]) and a < b)
        if take_first:
            out[at] = first[i]
            i += 1
        else:
            out[at] = second[j]
            j += 1
    return out


@jit
def _by_load(vertices, load):
    """``vertices`` in a stable sort by ``load`` as numba's sorts order floats (NaN last, -0.0 with
    0.0): an LSD radix sort of the loads' bits, :data:`RADIX_BITS` at a time, each pass a
    counting sort (passes where every key has the same digit are skipped), where a merge sort
    compared its way through log n passes."""
    n = vertices.size
    heights = np.empty(n)
    for i in range(n):
        heights[i] = load[vertices[i]]
    keys = heights.view(np.uint64)
    sign = np.uint64(1) << np.uint64(63)
    for i in range(n):
        if np.isnan(heights[i]):
            keys[i] = ~np.uint64(0)
        elif heights[i] == 0.0:
            keys[i] = sign
        elif keys[i] & sign:
            keys[i] = ~keys[i]
        else:
            keys[i] |= sign
    order, other_keys, other = vertices.copy(), np.empty(n, np.uint64), np.empty(n, np.int64)
    buckets = 1 << RADIX_BITS
    count = np.empty(buckets + 1, np.int64)
    mask = np.uint64(buckets - 1)
    for shift in range(0, 64, RADIX_BITS):
        count[:] = 0
        for i in range(n):
            count[((keys[i] >> np.uint64(shift)) & mask) + 1] += 1
        if count.max() == n:
            continue
        for b in range(buckets):
            count[b + 1] += count[b]
        for i in range(n):
            digit = (keys[i] >> np.uint64(shift)) & mask
            at = count[digit]
            other_keys[at], other[at] = keys[i], order[i]
            count[digit] = at + 1
        keys, other_keys, order, other = other_keys, keys, other, order
    return order


@jit
def gathered_stars(corners, neighbours, fixed, removed, tried, in_link_range, n, ranked, star_type):
    """The first step of :func:`.decimation._round_choice`: one pass over the triangles finds
    the candidates (interior, not fixed, removed or tried), a second gathers each one's star
    triangles in increasing order (only them: their corners and scans, read through them
    later, would take five times the memory); the last one, ``star[offset[k + 1] - 1]``, is
    candidate ``k``'s start.  ``star``, ``index`` and the places the second pass fills are of
    ``star_type`` (int32 when the star entries fit: half the memory, and half the cache misses
    of the pass's scattered reads and writes).  ``kept`` are the vertices of the previous
    round's ``ranked`` still candidates whose star is unchanged, in that order.

    Returns ``index`` (each vertex's candidate number, -1 for none), ``candidates``, ``offset``
    (candidate ``k``'s triangles are ``offset[k]`` to ``offset[k + 1]``), ``star`` and ``kept``.
    """
    m = corners.shape[0]
    degree = np.zeros(n, np.int64)
    on_hull = np.zeros(n, np.bool_)
    for t in range(m):
        for c in range(3):
            degree[corners[t, c]] += 1
            if neighbours[t, c] < 0:
                on_hull[corners[t, c]] = True
                on_hull[corners[t, (c + 1) % 3]] = True
    index = np.full(n, -1, star_type)
    candidates = np.empty(n, np.int64)
    offset = np.zeros(n + 1, np.int64)
    n_candidates = 0
    for v in range(n):
        if degree[v] and not on_hull[v] and not (v < fixed.size and fixed[v]) and not tried[v] and not removed[v]:
            index[v], candidates[n_candidates] = n_candidates, v
            offset[n_candidates + 1] = offset[n_candidates] + degree[v]
            n_candidates += 1
    candidates, offset = candidates[:n_candidates], offset[: n_candidates + 1]
    star = np.empty(offset[-1], star_type)
    fill = offset[:-1].astype(star_type)
    for t in range(m):
        for c in range(3):
            k = index[corners[t, c]]
            if k >= 0:
                star[fill[k]] = t
                fill[k] += 1
    kept = np.empty(ranked.size, np.int64)
    n_kept = 0
    for v in ranked:
        if index[v] >= 0 and in_link_range[v]:
            kept[n_kept] = v
            n_kept += 1
    return index, candidates, offset, star, kept[:n_kept]


@jit
def link_range_tests(
    z,
    valid,
    ncols,
    cols,
    rows,
    vertex_z,
    corners,
    fit_key,
    fit_cell,
    candidates,
    offset,
    star,
    tried,
    in_link_range,
    load,
    threshold,
):
    """The link-range test of :func:`.decimation._outside_link_range` of each of ``candidates``
    (with their stars as :func:`gathered_stars` gives them; a star is closed: the corners after
    the candidate are its link vertices, each once) whose star changed since its last test:
    ``tried`` set where its own valid cell or the worst valid cell of a star triangle is farther
    than ``threshold`` (ε) outside the link vertices' range of elevations, ``load`` (the star's
    worst error) where not, ``in_link_range`` set at every one tested.

    :data:`TESTED_AT_ONCE` candidates at a time, what their tests read is gathered first, in
    short loops (the link vertices and worst cells, then their heights): their cache misses
    overlap, where one test after another waited for each.

    Returns the candidates that passed, in order, and how many were not tested (their stars
    unchanged).  Each candidate's entries are its own: parts of the candidates may run at once.
    """
    fresh = np.empty(candidates.size, np.int64)
    n_fresh = n_stale = 0
    widest = 0
    for begin in range(0, candidates.size, TESTED_AT_ONCE):
        stop = min(begin + TESTED_AT_ONCE, candidates.size)
        widest = max(widest, offset[stop] - offset[begin])
    link_z, key, cell_z = np.empty(widest), np.empty(widest), np.empty(widest)
    link, cell = np.empty(widest, np.int64), np.empty(widest, np.int64)
    tested, own_z = np.empty(widest, np.bool_), np.empty(TESTED_AT_ONCE)
    for begin in range(0, candidates.size, TESTED_AT_ONCE):
        stop = min(begin + TESTED_AT_ONCE, candidates.size)
        base = offset[begin]
        for k in range(begin, stop):
            v = candidates[k]
            if in_link_range[v]:
                continue
            for q in range(offset[k], offset[k + 1]):
                t = star[q]
                link[q - base] = _around(corners, t, v)[0]
                key[q - base], cell[q - base] = fit_key[t], fit_cell[t]
        for k in range(begin, stop):
            v = candidates[k]
            if in_link_range[v]:
                continue
            own = rows[v] * ncols + cols[v]
            # NaN for a cell that is not valid: it is far from no range.
            own_z[k - begin] = z[own] if valid.size == 0 or valid[own] else np.nan
            for q in range(offset[k] - base, offset[k + 1] - base):
                link_z[q] = vertex_z[link[q]]
                tested[q] = key[q] >= 0 and (valid.size == 0 or valid[cell[q]])
                if tested[q]:
                    cell_z[q] = z[cell[q]]
        for k in range(begin, stop):
            v = candidates[k]
            if in_link_range[v]:
                n_stale += 1
                continue
            in_link_range[v] = True
            first, last = offset[k] - base, offset[k + 1] - base
            high, low = -np.inf, np.inf
            for q in range(first, last):
                high, low = max(high, link_z[q]), min(low, link_z[q])
            far = own_z[k - begin] > high + threshold or own_z[k - begin] < low - threshold
            for q in range(first, last):
                far = far or (tested[q] and (cell_z[q] > high + threshold or cell_z[q] < low - threshold))
            if far:
                tried[v] = True
                continue
            load[v] = 0.0
            for q in range(first, last):
                load[v] = max(load[v], key[q])
            fresh[n_fresh] = v
            n_fresh += 1
    return fresh[:n_fresh], n_stale


@jit
def chosen_stars(n_slots, candidates, index, offset, star, tried, in_link_range, load, kept, fresh, all_stale):
    """The ranking and the independent set of :func:`.decimation._round_choice`: the candidates
    that passed the link-range test in ``fresh`` (in candidate order) sorted by load and merged
    into ``kept`` (or, unless ``all_stale``, every candidate in link range sorted anew), then the
    least loaded first, each chosen when no neighbour is: when none of its triangles (of
    ``n_slots``) is a chosen one's (a neighbour shares an edge, hence two triangles).

    Returns ``vertices, starts`` (the chosen, in candidate order, with their start triangles)
    and the ranking.
    """
    if not all_stale:  # not ranked by the previous round: rank them all
        kept = kept[:0]
        fresh = np.empty(candidates.size, np.int64)
        n_fresh = 0
        for v in candidates:
            if in_link_range[v] and not tried[v]:
                fresh[n_fresh] = v
                n_fresh += 1
        fresh = fresh[:n_fresh]
    fresh = _by_load(fresh, load)
    ranked = _merged(kept, fresh, load)
    # Flags by triangle, not by vertex: a star's triangles are at hand, its link is not.
    taken = np.zeros(n_slots, np.bool_)
    chosen = np.zeros(candidates.size, np.bool_)
    # The stars' numbers and ranges read ahead, a block at a time: loads that do not wait on
    # each other (in ranked order, each one a cache miss) overlap.
    number = np.empty(RANKED_BLOCK, np.int64)
    first, stop = np.empty(RANKED_BLOCK, np.int64), np.empty(RANKED_BLOCK, np.int64)
    for begin in range(0, ranked.size, RANKED_BLOCK):
        size = min(RANKED_BLOCK, ranked.size - begin)
        for j in range(size):
            number[j] = index[ranked[begin + j]]
        for j in range(size):
            first[j], stop[j] = offset[number[j]], offset[number[j] + 1]
        for j in range(size):
            free = True
            for q in range(first[j], stop[j]):
                if taken[star[q]]:
                    free = False
                    break
            if free:
                chosen[number[j]] = True
                for q in range(first[j], stop[j]):
                    taken[star[q]] = True
    n_chosen = np.count_nonzero(chosen)
    vertices, starts = np.empty(n_chosen, np.int64), np.empty(n_chosen, np.int64)
    j = 0
    for k in range(candidates.size):
        if chosen[k]:
            vertices[j], starts[j] = candidates[k], star[offset[k + 1] - 1]
            j += 1
    return vertices, starts, ranked


@jit
def hole_choices(
    z,
    valid,
    ncols,
    cols,
    rows,
    vertex_z,
    corners,
    fit_key,
    fit_cell,
    index,
    offset,
    star,
    attempt,
    vertices,
    starts,
    first_chosen,
    threshold,
):
    """Each chosen vertex's hole option to scan (:func:`_hole_choice`), for ``vertices`` (with
    their ``starts``) numbered from ``first_chosen`` among the round's chosen.

    Returns ``owner`` (the chosen number of each new triangle), ``corners``, ``hopeful`` (per
    vertex) and a status: 0 done, 2 a star not closed (a bug)."""
    widest, size = 3, 0
    for j in range(vertices.size):
        k = index[vertices[j]]
        widest = max(widest, offset[k + 1] - offset[k])
        size += offset[k + 1] - offset[k] - 2
    owner = np.empty(size, np.int64)
    new_corners = np.empty((size, 3), np.int64)
    hopeful = np.zeros(vertices.size, np.bool_)
    link, remaining = np.empty(widest, np.int64), np.empty(widest, np.int64)
    order, length = np.empty(widest, np.int64), np.empty(widest, np.int64)
    cells, cell_z = np.empty(widest + 1, np.int64), np.empty(widest + 1)
    ears, option = np.empty((widest, 3), np.int64), np.empty((widest, 3), np.int64)
    # What a block of stars reads, by star triangle: the triangle, the corners after and before
    # the vertex, the link vertex there, the worst cell, whether it is tested and its height; by
    # star: its own cell's height and whether it is valid, where its triangles start, which is
    # its start, and whether its hole has options to try (its own cell is not beyond them all).
    entries = CHOSEN_AT_ONCE * widest
    triangle, after, before = np.empty(entries, np.int64), np.empty(entries, np.int64), np.empty(entries, np.int64)
    links, worst = np.empty(entries, np.int64), np.empty(entries, np.int64)
    tested, worst_z = np.empty(entries, np.bool_), np.empty(entries)
    own_z, own_valid = np.empty(CHOSEN_AT_ONCE), np.empty(CHOSEN_AT_ONCE, np.bool_)
    place, start = np.empty(CHOSEN_AT_ONCE + 1, np.int64), np.empty(CHOSEN_AT_ONCE, np.int64)
    live = np.empty(CHOSEN_AT_ONCE, np.bool_)
    at = 0
    for begin in range(0, vertices.size, CHOSEN_AT_ONCE):
        block = min(CHOSEN_AT_ONCE, vertices.size - begin)
        e = 0
        for j in range(block):
            v = vertices[begin + j]
            k = index[v]
            place[j], start[j] = e, e
            for q in range(offset[k], offset[k + 1]):
                t = star[q]
                triangle[e] = t
                after[e], before[e] = _around(corners, t, v)
                if t == starts[begin + j]:
                    start[j] = e
                e += 1
        place[block] = e
        for j in range(block):
            v = vertices[begin + j]
            own = rows[v] * ncols + cols[v]
            own_valid[j], own_z[j] = valid.size == 0 or valid[own], z[own]
        # The holes beyond every triangle of their link at their own cell first: most go, and
        # the worst cells of their old triangles are not read.
        for j in range(block):
            v = vertices[begin + j]
            first, d = place[j], place[j + 1] - place[j]
            if not _link_cycle(after, before, first, d, start[j], links):
                return owner[:0], new_corners[:0], hopeful, 2
            link[:d] = links[first : first + d]
            live[j] = not (own_valid[j] and _beyond_every_hole(cols, rows, vertex_z, v, own_z[j], link, d, threshold))
        for j in range(block):
            if live[j]:
                for e in range(place[j], place[j + 1]):
                    tested[e], worst[e] = fit_key[triangle[e]] >= 0, fit_cell[triangle[e]]
        for j in range(block):
            if live[j]:
                for e in range(place[j], place[j + 1]):
                    tested[e] = tested[e] and (valid.size == 0 or valid[worst[e]])
                    if tested[e]:
                        worst_z[e] = z[worst[e]]
        for j in range(block):
            if not live[j]:
                continue
            v = vertices[begin + j]
            first, d = place[j], place[j + 1] - place[j]
            link[:d] = links[first : first + d]
            # The test cells: its own, then the worst cell of each of its old star triangles.
            n_cells = 0
            if own_valid[j]:
                cells[0], cell_z[0], n_cells = rows[v] * ncols + cols[v], own_z[j], 1
            for e in range(first, first + d):
                if tested[e]:
                    cells[n_cells], cell_z[n_cells] = worst[e], worst_z[e]
                    n_cells += 1
            choice = _hole_choice(
                ncols,
                cols,
                rows,
                vertex_z,
                v,
                link,
                d,
                cells,
                cell_z,
                n_cells,
                attempt[v],
                threshold,
                remaining,
                ears,
                option,
                order,
                length,
            )
            if choice:
                hopeful[begin + j] = True
                made = ears if choice == 1 else option
                for q in range(d - 2):
                    owner[at] = first_chosen + begin + j
                    new_corners[at, 0], new_corners[at, 1], new_corners[at, 2] = made[q, 0], made[q, 1], made[q, 2]
                    at += 1
    # Copies: most of the room may be unused, and views would keep it.
    return owner[:at].copy(), new_corners[:at].copy(), hopeful, 0
