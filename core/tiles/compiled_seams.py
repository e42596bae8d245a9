"""The seam profile's greedy compiled (:mod:`..compiled`): the vertices and elevations of
:func:`.seams._greedy_vertices`, bit for bit.

A polygon of lines ``(a, s)`` is a slice of two flat arrays; a reach keeps the slice of each of
its polygons (``offset``, ``size``), sharing one where the corridor cut nothing, as the Python
reach shares the list.  Clipping, intervals and the backward pass do the arithmetic of
:func:`..realism.profile.clip_lines` and :mod:`.seams` operation for operation, and take minima
and maxima as Python's ``min`` and ``max`` do (the first of equal values).  Import this module
only when :func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import numpy as np

from ..compiled import jit
from ..tin.compiled_scan import grown
from .seams import LOOKAHEAD


@jit
def _cut(a, s, first, count, alpha, beta, gamma, out_a, out_s, at, values):
    """:func:`..realism.profile._cut` of the polygon ``a, s[first : first + count]`` by
    ``alpha a + beta s <= gamma``, written at ``out_a, out_s[at:]`` (room for ``2 count``):
    how many vertices it has there, 0 when nothing is left, -1 when nothing was cut (the
    polygon itself).  ``values`` has room for ``count``."""
    positive = 0
    for k in range(count):
        values[k] = alpha * a[first + k] + beta * s[first + k] - gamma
        if values[k] > 0:
            positive += 1
    if positive == 0:
        return -1
    if positive == count:
        return 0
    n_out = 0
    for k in range(count):
        q = k + 1 if k + 1 < count else 0
        fp, fq = values[k], values[q]
        if fp <= 0:
            out_a[at + n_out], out_s[at + n_out] = a[first + k], s[first + k]
            n_out += 1
        if (fp < 0 < fq) or (fq < 0 < fp):
            t = fp / (fp - fq)
            out_a[at + n_out] = a[first + k] + t * (a[first + q] - a[first + k])
            out_s[at + n_out] = s[first + k] + t * (s[first + q] - s[first + k])
            n_out += 1
    # Consecutive repeats merged, the last against the first; all equal, the first kept.
    previous_a, previous_s = out_a[at + n_out - 1], out_s[at + n_out - 1]
    kept = 0
    for k in range(n_out):
        vertex_a, vertex_s = out_a[at + k], out_s[at + k]
        if vertex_a != previous_a or vertex_s != previous_s:
            out_a[at + kept], out_s[at + kept] = vertex_a, vertex_s
            kept += 1
        previous_a, previous_s = vertex_a, vertex_s
    return max(kept, 1)


@jit
def _reach(xs, los, his, steepest, start, low, high, offset, size, a, s):
    """:class:`.seams._Reach` from ``[low, high]`` at ``start``: the number of polygons, polygon
    ``m`` (through position ``start + 1 + m``) at ``a, s[offset[m] : offset[m] + size[m]]``, and
    the four arrays, grown where they had no room."""
    a, s = grown(a, 4), grown(s, 4)
    a[0], a[1], a[2], a[3] = low, high, high, low
    s[0], s[1], s[2], s[3] = -steepest, -steepest, steepest, steepest
    # int64 from the start: numba compiles a callee once more for each literal argument.
    origin = np.int64(0)
    first, count, used, n_polygons = origin, origin + 4, origin + 4, 0
    cut_a, cut_s, values = np.empty(8), np.empty(8), np.empty(8)
    for k in range(start + 1, xs.size):
        d = xs[k] - xs[start]
        # Each cut at most doubles the vertices (tested first: most positions need no room).
        if used + 4 * count > a.size:
            a, s = grown(a, used + 4 * count), grown(s, used + 4 * count)
        if 2 * count > values.size:
            cut_a, cut_s, values = grown(cut_a, 2 * count), grown(cut_s, 2 * count), grown(values, 2 * count)
        below = _cut(a, s, first, count, 1.0, d, his[k], cut_a, cut_s, origin, values)
        if below == 0:
            break
        if below < 0:
            above = _cut(a, s, first, count, -1.0, -d, -los[k], a, s, used, values)
        else:
            above = _cut(cut_a, cut_s, origin, below, -1.0, -d, -los[k], a, s, used, values)
        if above == 0:
            break
        # Where neither cut changed it, the polygon is shared with the one before.
        if above > 0:
            first, count = used, above
            used += above
        elif below > 0:
            a[used : used + below], s[used : used + below] = cut_a[:below], cut_s[:below]
            first, count = used, below
            used += below
        if n_polygons == offset.size:
            offset, size = grown(offset, n_polygons + 1), grown(size, n_polygons + 1)
        offset[n_polygons], size[n_polygons] = first, count
        n_polygons += 1
    return n_polygons, offset, size, a, s


@jit
def _interval(a, s, first, count, d, low_bound, high_bound):
    """:meth:`.seams._Reach.interval`: the range at distance ``d`` of the polygon's lines,
    inside ``[low_bound, high_bound]``."""
    smallest = largest = a[first] + s[first] * d
    for k in range(first + 1, first + count):
        value = a[k] + s[k] * d
        if value < smallest:
            smallest = value
        if value > largest:
            largest = value
    return (low_bound if low_bound > smallest else smallest), (high_bound if high_bound < largest else largest)


@jit
def _through(a, s, first, count, d, target):
    """:func:`.seams._through` on the polygon ``a, s[first : first + count]``."""
    f = np.empty(count)
    for k in range(count):
        f[k] = a[first + k] + s[first + k] * d - target
    hits = np.empty(2 * count)
    n_hits = 0
    for k in range(count):
        if f[k] == 0:
            hits[n_hits] = a[first + k]
            n_hits += 1
    for k in range(count):
        q = k + 1 if k + 1 < count else 0
        fp, fq = f[k], f[q]
        if (fp < 0 < fq) or (fq < 0 < fp):
            t = fp / (fp - fq)
            hits[n_hits] = a[first + k] + t * (a[first + q] - a[first + k])
            n_hits += 1
    if n_hits == 0:
        nearest = 0
        for k in range(1, count):
            if abs(f[k]) < abs(f[nearest]):
                nearest = k
        return a[first + nearest]
    lowest = highest = hits[0]
    for k in range(1, n_hits):
        if hits[k] < lowest:
            lowest = hits[k]
        if hits[k] > highest:
            highest = hits[k]
    return 0.5 * (lowest + highest)


@jit
def _candidates(start, last, around):
    """:func:`.seams._candidates`, ``around`` -1 for None."""
    span = last - start
    if span <= 2 * LOOKAHEAD:
        return np.arange(last, start, -1) if around < 0 else np.empty(0, np.int64)
    step = (span + LOOKAHEAD - 1) // LOOKAHEAD
    if around < 0:
        return np.arange(last, start, -step)
    positions = np.arange(min(around + step - 1, last), max(around - step, start), -1)
    return positions[positions != around]


@jit
def _linked(link_offset, link_a, link_s, k, a, s, first, count):
    """The links' polygons with link ``k`` (the last) the polygon ``a, s[first : first + count]``."""
    link_offset = grown(link_offset, k + 2)
    stop = link_offset[k] + count
    link_a, link_s = grown(link_a, stop), grown(link_s, stop)
    link_a[link_offset[k] : stop], link_s[link_offset[k] : stop] = a[first : first + count], s[first : first + count]
    link_offset[k + 1] = stop
    return link_offset, link_a, link_s


@jit
def greedy_vertices(xs, los, his, steepest, sampled, has_fixed_end, fixed_end):
    """:func:`.seams._greedy_vertices` on arrays (``sampled`` empty for None, ``fixed_end``
    used when ``has_fixed_end``): the vertices' positions (int64) and elevations, both empty
    when a vertex has no next one."""
    n = xs.size
    empty_index, empty = np.empty(0, np.int64), np.empty(0)
    # The reach of the last vertex, of the best next vertex so far, and of the one being tried.
    offset, size, a, s = empty_index, empty_index, empty, empty
    best_offset, best_size, best_a, best_s = empty_index, empty_index, empty, empty
    trial_offset, trial_size, trial_a, trial_s = empty_index, empty_index, empty, empty
    none = np.int64(-1)  # int64, as for _reach's literals
    n_polygons, offset, size, a, s = _reach(xs, los, his, steepest, none + 1, los[0], his[0], offset, size, a, s)
    vertices = np.zeros(16, np.int64)
    n_vertices = 1
    # The polygon of each link, through its last position.
    link_offset, link_a, link_s = np.zeros(17, np.int64), np.empty(64), np.empty(64)
    while vertices[n_vertices - 1] + n_polygons < n - 1:
        start = vertices[n_vertices - 1]
        last = start + n_polygons
        best_p, best_reach, best_count = none, none, 0
        for phase in range(3):
            if phase == 0:
                candidates = _candidates(start, last, none)
            elif phase == 1 and best_p >= 0:
                candidates = _candidates(start, last, best_p)
            elif phase == 2 and best_p < 0:  # vertices at their samples: every sparse candidate missed its sample
                candidates = np.arange(last, start, -1)
            else:
                continue
            for p in candidates:
                m = p - start - 1
                low, high = _interval(a, s, offset[m], size[m], xs[p] - xs[start], los[p], his[p])
                if sampled.size > 0 and not np.isnan(sampled[p]):
                    if not (low <= sampled[p] and sampled[p] <= high):
                        continue
                    low = high = sampled[p]
                count, trial_offset, trial_size, trial_a, trial_s = _reach(
                    xs, los, his, steepest, p, low, high, trial_offset, trial_size, trial_a, trial_s
                )
                if best_p < 0 or p + count > best_reach:
                    best_p, best_reach, best_count = p, p + count, count
                    best_offset, trial_offset = trial_offset, best_offset
                    best_size, trial_size = trial_size, best_size
                    best_a, trial_a = trial_a, best_a
                    best_s, trial_s = trial_s, best_s
                if phase == 2:
                    break
        if best_p < 0:
            return empty_index, empty
        link_offset, link_a, link_s = _linked(
            link_offset, link_a, link_s, n_vertices - 1, a, s, offset[best_p - start - 1], size[best_p - start - 1]
        )
        vertices = grown(vertices, n_vertices + 1)
        vertices[n_vertices] = best_p
        n_vertices += 1
        n_polygons = best_count
        offset, best_offset = best_offset, offset
        size, best_size = best_size, size
        a, best_a = best_a, a
        s, best_s = best_s, s
    link_offset, link_a, link_s = _linked(
        link_offset, link_a, link_s, n_vertices - 1, a, s, offset[n_polygons - 1], size[n_polygons - 1]
    )
    vertices = grown(vertices, n_vertices + 1)
    vertices[n_vertices] = n - 1
    n_vertices += 1
    z = np.empty(n_vertices)
    if has_fixed_end:
        z[-1] = fixed_end
    else:
        last_link = n_vertices - 2
        low, high = _interval(
            link_a,
            link_s,
            link_offset[last_link],
            link_offset[last_link + 1] - link_offset[last_link],
            xs[n - 1] - xs[vertices[n_vertices - 2]],
            los[n - 1],
            his[n - 1],
        )
        z[-1] = 0.5 * (0.0 + low + high)  # as sum((low, high)) adds them to 0
    for k in range(n_vertices - 2, -1, -1):
        z[k] = _through(
            link_a,
            link_s,
            link_offset[k],
            link_offset[k + 1] - link_offset[k],
            xs[vertices[k + 1]] - xs[vertices[k]],
            z[k + 1],
        )
    return vertices[:n_vertices].copy(), z
