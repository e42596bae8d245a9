"""Batch insertion into a lattice triangulation as a compiled loop (:mod:`..compiled`).

:meth:`.triangulation.LatticeTriangulation.insert` splits each triangle of a batch and restores
the Delaunay property in passes of independent flips.  This loop makes the same batch: the same
deferred points, the same slots for the new triangles with their corners in the same order, and
the same legalization passes (the same edges flagged in the same order, the same flips chosen in
each pass), so the triangulation it leaves is the numpy one, slot for slot.  Splits and flips are
applied one at a time with the neighbours of the triangles around them updated at once; as no
two of a batch touch the same triangle, the result does not depend on that order.  Import this
module only when :func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import numpy as np

from ..compiled import jit
from .compiled_scan import grown

# The legalization judges flagged edges this many at a time, gathering what the judgements read in
# short loops first (as :func:`.compiled_scan.gathered_corners` does): their cache misses overlap.
JUDGED_AT_ONCE = 128


@jit
def orientation(cols, rows, a, b, px, py):
    """:func:`.triangulation.orientation` of vertices ``a, b`` (ids) and the point ``px, py``."""
    return _orientation_of(cols[a], rows[a], cols[b], rows[b], px, py)


@jit
def _orientation_of(ax, ay, bx, by, px, py):
    """:func:`.triangulation.orientation` of one triangle given by its coordinates."""
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


@jit
def _in_circle(cols, rows, a, b, c, d):
    """The sign of the in-circle determinant of :func:`.triangulation.in_circle` of vertices
    ``a, b, c, d`` (ids), in int64 (coordinate differences below ``_EXACT_INT64_SPAN``)."""
    return _in_circle_sign(
        cols[a] - cols[d], rows[a] - rows[d], cols[b] - cols[d], rows[b] - rows[d], cols[c] - cols[d], rows[c] - rows[d]
    )


@jit
def _in_circle_sign(adx, ady, bdx, bdy, cdx, cdy):
    """:func:`.triangulation._in_circle_sign` of one quadrilateral, in int64."""
    det = (
        (adx * adx + ady * ady) * (bdx * cdy - cdx * bdy)
        + (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy)
        + (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady)
    )
    return (det > 0) - (det < 0)


@jit
def _in_circle_of(quad_cols, quad_rows, q):
    """:func:`_in_circle` of the corners in row ``q`` of ``quad_cols, quad_rows``."""
    x, y = quad_cols[q, 3], quad_rows[q, 3]
    return _in_circle_sign(
        quad_cols[q, 0] - x,
        quad_rows[q, 0] - y,
        quad_cols[q, 1] - x,
        quad_rows[q, 1] - y,
        quad_cols[q, 2] - x,
        quad_rows[q, 2] - y,
    )


@jit
def slot_towards(neighbours, triangle, other):
    """:func:`.triangulation._slot_of`: the edge of ``triangle`` facing ``other`` (2 when none)."""
    if neighbours[triangle, 0] == other:
        return 0
    if neighbours[triangle, 1] == other:
        return 1
    return 2


@jit
def _put(rows, t, first, second, third):
    """Row ``t`` of ``rows`` (corners or neighbours) set to ``first, second, third``."""
    rows[t, 0], rows[t, 1], rows[t, 2] = first, second, third


@jit
def _point_back(neighbours, outside, old, new):
    """Make triangle ``outside`` (if any) face ``new`` where it faced ``old``."""
    if outside >= 0:
        neighbours[outside, slot_towards(neighbours, outside, old)] = new


@jit
def _flip(vertices, neighbours, t, i, u, j):
    """:meth:`.triangulation.LatticeTriangulation._flip` of one edge: ``(a, b, c)`` in ``t`` and
    ``(b, a, d)`` in ``u`` become ``(a, d, c)`` and ``(d, b, c)``."""
    a, b, c = vertices[t, i], vertices[t, (i + 1) % 3], vertices[t, (i + 2) % 3]
    d = vertices[u, (j + 2) % 3]
    across_bc, across_ca = neighbours[t, (i + 1) % 3], neighbours[t, (i + 2) % 3]
    across_ad, across_db = neighbours[u, (j + 1) % 3], neighbours[u, (j + 2) % 3]
    _put(vertices, t, a, d, c)
    _put(vertices, u, d, b, c)
    _put(neighbours, t, across_ad, u, across_ca)
    _put(neighbours, u, across_db, across_bc, t)
    _point_back(neighbours, across_ad, u, t)
    _point_back(neighbours, across_bc, t, u)


@jit
def _judged(cols, rows, vertices, neighbours, flagged_t, flagged_s, n_flagged, t_pass, i_pass, u_pass, j_pass):
    """The illegal ones of the first ``n_flagged`` flagged edges ``(flagged_t, flagged_s)``, in
    order, into ``t_pass, i_pass``, with the triangle across and its edge towards them into
    ``u_pass, j_pass``; returns how many.

    :data:`JUDGED_AT_ONCE` edges at a time, what their judgements read is gathered first, in short
    loops: ``quad`` the corners of each edge's triangle from the edge on, the corner across and
    the triangle across (-1 on the hull, where triangle 0 stands in while gathering),
    ``quad_cols, quad_rows`` the corners' coordinates.
    """
    quad = np.empty((JUDGED_AT_ONCE, 5), np.int64)
    quad_cols, quad_rows = np.empty((JUDGED_AT_ONCE, 4), np.int64), np.empty((JUDGED_AT_ONCE, 4), np.int64)
    n = 0
    for first in range(0, n_flagged, JUDGED_AT_ONCE):
        m = min(JUDGED_AT_ONCE, n_flagged - first)
        for q in range(m):
            t, i = flagged_t[first + q], flagged_s[first + q]
            quad[q, 0], quad[q, 1], quad[q, 2] = vertices[t, i], vertices[t, (i + 1) % 3], vertices[t, (i + 2) % 3]
            quad[q, 4] = neighbours[t, i]
        for q in range(m):
            u = max(quad[q, 4], 0)
            quad[q, 3] = vertices[u, (slot_towards(neighbours, u, flagged_t[first + q]) + 2) % 3]
        for q in range(m):
            for k in range(4):
                quad_cols[q, k], quad_rows[q, k] = cols[quad[q, k]], rows[quad[q, k]]
        for q in range(m):
            if quad[q, 4] >= 0 and _in_circle_of(quad_cols, quad_rows, q) > 0:
                t, u = flagged_t[first + q], quad[q, 4]
                t_pass[n], i_pass[n], u_pass[n], j_pass[n] = t, flagged_s[first + q], u, slot_towards(neighbours, u, t)
                n += 1
    return n


@jit
def _legalize(cols, rows, vertices, neighbours, flagged_t, flagged_s, n_flagged, claim):
    """:meth:`.triangulation.LatticeTriangulation.legalize` of the first ``n_flagged`` edges
    ``(flagged_t, flagged_s)``; ``claim``, -1 at every slot, is scratch and left so.

    Returns the slots that changed, with repeats: the flagged edges' triangles and those of every
    flip (a list, not a mask over the whole storage, which took longer than a small batch).
    """
    changed = np.empty(2 * n_flagged, np.int64)
    changed[:n_flagged] = flagged_t[:n_flagged]
    n_changed = n_flagged
    t_pass, i_pass = np.empty(n_flagged, np.int64), np.empty(n_flagged, np.int64)
    u_pass, j_pass = np.empty(n_flagged, np.int64), np.empty(n_flagged, np.int64)
    chosen = np.empty(n_flagged, np.bool_)
    while n_flagged:
        if t_pass.size < n_flagged:
            t_pass, i_pass = np.empty(n_flagged, np.int64), np.empty(n_flagged, np.int64)
            u_pass, j_pass = np.empty(n_flagged, np.int64), np.empty(n_flagged, np.int64)
            chosen = np.empty(n_flagged, np.bool_)
        # Every flagged edge is judged on the triangulation as the pass finds it.
        n = _judged(cols, rows, vertices, neighbours, flagged_t, flagged_s, n_flagged, t_pass, i_pass, u_pass, j_pass)
        if n == 0:
            break
        # Each triangle goes to the first illegal edge that touches it; the other edges wait.
        for e in range(n):
            for triangle in (t_pass[e], u_pass[e]):
                if claim[triangle] < 0:
                    claim[triangle] = e
        n_waiting = 0
        for e in range(n):
            chosen[e] = claim[t_pass[e]] == e and claim[u_pass[e]] == e
            if not chosen[e]:
                flagged_t[n_waiting], flagged_s[n_waiting] = t_pass[e], i_pass[e]
                n_waiting += 1
        for e in range(n):
            claim[t_pass[e]] = -1
            claim[u_pass[e]] = -1
        n_chosen = n - n_waiting
        n_flagged = n_waiting + 4 * n_chosen
        if flagged_t.size < n_flagged:
            flagged_t, flagged_s = grown(flagged_t, n_flagged), grown(flagged_s, n_flagged)
        changed = grown(changed, n_changed + 2 * n_chosen)
        # The exposed edges in the numpy order: t's slot 0, t's slot 2, u's slot 0, u's slot 1.
        k = n_waiting
        for e in range(n):
            if not chosen[e]:
                continue
            t, u = t_pass[e], u_pass[e]
            _flip(vertices, neighbours, t, i_pass[e], u, j_pass[e])
            changed[n_changed], changed[n_changed + 1] = t, u
            n_changed += 2
            flagged_t[k], flagged_s[k] = t, 0
            flagged_t[k + n_chosen], flagged_s[k + n_chosen] = t, 2
            flagged_t[k + 2 * n_chosen], flagged_s[k + 2 * n_chosen] = u, 0
            flagged_t[k + 3 * n_chosen], flagged_s[k + 3 * n_chosen] = u, 1
            k += 1
    return changed[:n_changed]


@jit
def insert_points(cols, rows, vertices, neighbours, n_vertices, n_triangles, triangles, point_cols, point_rows, claim):
    """:meth:`.triangulation.LatticeTriangulation.insert` on the storage arrays, which must have
    room for every point and three new triangles per point; ``claim``, -1 at every slot of the
    storage, is scratch and left so (the caller keeps it: filling a fresh one per call took as
    long as inserting a few hundred points).

    Returns ``inserted`` (per point), the slots that changed (with repeats), and the new vertex
    and triangle counts.
    """
    k_all = triangles.size
    edge = np.full(k_all, -1, np.int64)
    across = np.full(k_all, -1, np.int64)
    # The corners' coordinates first, in a short loop of their own: its cache misses overlap.
    corner_cols, corner_rows = np.empty((k_all, 3), np.int64), np.empty((k_all, 3), np.int64)
    for p in range(k_all):
        for i in range(3):
            v = vertices[triangles[p], i]
            corner_cols[p, i], corner_rows[p, i] = cols[v], rows[v]
    for p in range(k_all):
        for i in range(3):
            ax, ay = corner_cols[p, i], corner_rows[p, i]
            bx, by = corner_cols[p, (i + 1) % 3], corner_rows[p, (i + 1) % 3]
            if _orientation_of(ax, ay, bx, by, point_cols[p], point_rows[p]) == 0:
                edge[p] = i
    for p in range(k_all):
        if edge[p] >= 0:
            across[p] = neighbours[triangles[p], edge[p]]
    # Each point claims its triangle and the one across its edge; the first claim wins.
    for p in range(k_all):
        for triangle in (triangles[p], across[p]):
            if triangle >= 0 and claim[triangle] < 0:
                claim[triangle] = p
    inserted = np.zeros(k_all, np.bool_)
    k_inside = k_edge = k_paired = 0
    for p in range(k_all):
        inserted[p] = claim[triangles[p]] == p and (across[p] < 0 or claim[across[p]] == p)
        if inserted[p]:
            if edge[p] < 0:
                k_inside += 1
            else:
                k_edge += 1
                k_paired += across[p] >= 0
    for p in range(k_all):
        for triangle in (triangles[p], across[p]):
            if triangle >= 0:
                claim[triangle] = -1
    # New slots as the numpy splits append them: the 1 -> 3 splits' second and third triangles,
    # then the edge splits' second triangles, then those of the triangles across.
    second, third = n_triangles, n_triangles + k_inside
    edge_second, across_second = n_triangles + 2 * k_inside, n_triangles + 2 * k_inside + k_edge
    n_flagged = 3 * k_inside + 2 * k_edge + 2 * k_paired
    flagged_t, flagged_s = np.empty(n_flagged, np.int64), np.empty(n_flagged, np.int64)
    r_inside = r_edge = r_paired = 0
    point = n_vertices
    for p in range(k_all):
        if not inserted[p]:
            continue
        cols[point], rows[point] = point_cols[p], point_rows[p]
        t = triangles[p]
        if edge[p] < 0:
            a, b, c = vertices[t, 0], vertices[t, 1], vertices[t, 2]
            t1, t2 = second + r_inside, third + r_inside
            n0, n1, n2 = neighbours[t, 0], neighbours[t, 1], neighbours[t, 2]
            _put(vertices, t, a, b, point)
            _put(vertices, t1, b, c, point)
            _put(vertices, t2, c, a, point)
            _put(neighbours, t, n0, t1, t2)
            _put(neighbours, t1, n1, t2, t)
            _put(neighbours, t2, n2, t, t1)
            _point_back(neighbours, n1, t, t1)
            _point_back(neighbours, n2, t, t2)
            for part, triangle in enumerate((t, t1, t2)):
                flagged_t[part * k_inside + r_inside], flagged_s[part * k_inside + r_inside] = triangle, 0
            r_inside += 1
        else:
            e = edge[p]
            a, b, c = vertices[t, e], vertices[t, (e + 1) % 3], vertices[t, (e + 2) % 3]
            across_bc, across_ca = neighbours[t, (e + 1) % 3], neighbours[t, (e + 2) % 3]
            pb = edge_second + r_edge
            _put(vertices, t, a, point, c)
            _put(vertices, pb, point, b, c)
            _put(neighbours, t, -1, pb, across_ca)
            _put(neighbours, pb, -1, across_bc, t)
            _point_back(neighbours, across_bc, t, pb)
            base = 3 * k_inside
            flagged_t[base + r_edge], flagged_s[base + r_edge] = t, 2
            flagged_t[base + k_edge + r_edge], flagged_s[base + k_edge + r_edge] = pb, 1
            u = across[p]
            if u >= 0:
                s = slot_towards(neighbours, u, t)
                d = vertices[u, (s + 2) % 3]
                across_ad, across_db = neighbours[u, (s + 1) % 3], neighbours[u, (s + 2) % 3]
                pa = across_second + r_paired
                _put(vertices, u, b, point, d)
                _put(vertices, pa, point, a, d)
                _put(neighbours, u, pb, pa, across_db)
                _put(neighbours, pa, t, across_ad, u)
                neighbours[t, 0], neighbours[pb, 0] = pa, u
                _point_back(neighbours, across_ad, u, pa)
                base = 3 * k_inside + 2 * k_edge
                flagged_t[base + r_paired], flagged_s[base + r_paired] = u, 2
                flagged_t[base + k_paired + r_paired], flagged_s[base + k_paired + r_paired] = pa, 1
                r_paired += 1
            r_edge += 1
        point += 1
    n_triangles += 2 * k_inside + k_edge + k_paired
    changed = _legalize(cols, rows, vertices, neighbours, flagged_t, flagged_s, n_flagged, claim)
    return inserted, changed, point, n_triangles


@jit
def _links(vertices, n_vertices, removed, starts):
    """The link of each of ``removed`` (vertex ids below ``n_vertices``) counter-clockwise from
    its triangle in ``starts``, as :meth:`.triangulation.LatticeTriangulation.star_cycles`
    walks it: the link vertices one after another, and where each link starts
    (``removed.size + 1`` offsets); None when a star is not closed (the vertex is on the hull).

    A walk from triangle to triangle waits for memory at every step; one pass over the
    triangles reads them in order and gathers each star, which is then ordered locally.
    """
    index = np.full(n_vertices, -1, np.int64)
    index[removed] = np.arange(removed.size)
    offset = np.zeros(removed.size + 1, np.int64)
    for t in range(vertices.shape[0]):
        for c in range(3):
            j = index[vertices[t, c]]
            if j >= 0:
                offset[j + 1] += 1
    offset = np.cumsum(offset)
    fill = offset[:-1].copy()
    triangle = np.empty(offset[-1], np.int64)
    after = np.empty(offset[-1], np.int64)  # the corner after the vertex, counter-clockwise
    before = np.empty(offset[-1], np.int64)  # the corner before it
    for t in range(vertices.shape[0]):
        for c in range(3):
            j = index[vertices[t, c]]
            if j >= 0:
                at = fill[j]
                triangle[at], after[at], before[at] = t, vertices[t, (c + 1) % 3], vertices[t, (c + 2) % 3]
                fill[j] += 1
    link = np.empty(offset[-1], np.int64)
    for j in range(removed.size):
        first, stop = offset[j], offset[j + 1]
        current = first
        while triangle[current] != starts[j]:
            current += 1
        for step in range(stop - first):
            link[first + step] = after[current]
            # Counter-clockwise, the next triangle has the edge into this one's corner before v.
            following = first
            while following < stop and after[following] != before[current]:
                following += 1
            if following == stop:
                return None
            current = following
    return link, offset


@jit
def _holds_no_vertex(cols, rows, remaining, size, corner):
    """Whether the triangle of ``corner`` of the polygon ``remaining[:size]`` holds no other
    polygon vertex, inside or on it."""
    a, b, c = remaining[(corner - 1) % size], remaining[corner], remaining[(corner + 1) % size]
    for offset in range(2, size - 1):
        q = remaining[(corner + offset) % size]
        if (
            orientation(cols, rows, a, b, cols[q], rows[q]) >= 0
            and orientation(cols, rows, b, c, cols[q], rows[q]) >= 0
            and orientation(cols, rows, c, a, cols[q], rows[q]) >= 0
        ):
            return False
    return True


@jit
def _clip_ears(cols, rows, polygon, n_link, remaining, corners, at):
    """:func:`.triangulation._clip_ears` of one polygon ``polygon[:n_link]`` (int64 in-circle
    tests): its ``n_link - 2`` triangles into ``corners[at:]``, in the same order; returns the
    row after them."""
    remaining[:n_link] = polygon[:n_link]
    size = n_link
    while size > 3:
        # The first ear whose circumcircle holds no link vertex strictly inside, else the first
        # ear.  A strictly convex corner with such a circle is an ear: every point inside or on
        # its triangle but its corners lies strictly inside the circle.
        choice, first_ear = -1, -1
        for corner in range(size):
            a, b, c = remaining[(corner - 1) % size], remaining[corner], remaining[(corner + 1) % size]
            if orientation(cols, rows, a, b, cols[c], rows[c]) <= 0:
                continue
            delaunay = True
            for k in range(n_link):
                if _in_circle(cols, rows, a, b, c, polygon[k]) > 0:
                    delaunay = False
                    break
            if delaunay:
                choice = corner
                break
            if first_ear < 0 and _holds_no_vertex(cols, rows, remaining, size, corner):
                first_ear = corner
        if choice < 0:
            choice = max(first_ear, 0)
        corners[at, 0] = remaining[(choice - 1) % size]
        corners[at, 1] = remaining[choice]
        corners[at, 2] = remaining[(choice + 1) % size]
        at += 1
        for k in range(choice, size - 1):
            remaining[k] = remaining[k + 1]
        size -= 1
    corners[at, 0], corners[at, 1], corners[at, 2] = remaining[0], remaining[1], remaining[2]
    return at + 1


@jit
def hole_triangulations(cols, rows, vertices, removed, starts):
    """:meth:`.triangulation.LatticeTriangulation.hole_triangulations` of the vertices
    ``removed`` (int64 in-circle tests): ``owner, corners`` in the same order, and whether every
    vertex was interior (when not, the arrays are empty)."""
    walked = _links(vertices, cols.size, removed, starts)
    if walked is None:
        return np.zeros(0, np.int64), np.zeros((0, 3), np.int64), False
    link, offset = walked
    owner = np.empty(offset[-1] - 2 * removed.size, np.int64)
    corners = np.empty((owner.size, 3), np.int64)
    remaining = np.empty(int(np.max(np.diff(offset))) if removed.size else 0, np.int64)
    at = 0
    for j in range(removed.size):
        degree = offset[j + 1] - offset[j]
        owner[at : at + degree - 2] = j
        at = _clip_ears(cols, rows, link[offset[j] : offset[j + 1]], degree, remaining, corners, at)
    return owner, corners, True


@jit
def _star_cycle(vertices, neighbours, v, start, triangles, corners):
    """The triangles around ``v`` counter-clockwise from ``start`` into ``triangles`` and the
    corner ``v`` holds in each into ``corners``, as
    :meth:`.triangulation.LatticeTriangulation.star_cycles` walks them; returns how many, -1
    when the walk reaches the hull, -2 when ``triangles`` has too little room."""
    current, d = start, 0
    while True:
        if d == triangles.size:
            return -2
        at = slot_towards(vertices, current, v)
        triangles[d], corners[d] = current, at
        d += 1
        current = neighbours[current, (at + 2) % 3]
        if current < 0:
            return -1
        if current == start:
            return d


@jit
def remove_vertices(vertices, neighbours, n_triangles, removed, starts, new_owner, new_corners):
    """:meth:`.triangulation.LatticeTriangulation.remove` on the storage arrays, the holes
    ``new_owner, new_corners`` given: the same triangles in the same slots, with the same moves.

    Returns ``changed, moved_from, moved_to`` and a status: 0 done, 1 a vertex on the hull, 2
    two neighbours (then nothing was changed).
    """
    n_removed = removed.size
    empty = np.zeros(0, np.int64)
    # Each star counter-clockwise from its start, with what lies across its link edges.
    offset = np.zeros(n_removed + 1, np.int64)
    star = np.empty(8 * n_removed + 8, np.int64)
    corner = np.empty(star.size, np.int64)
    for j in range(n_removed):
        d = _star_cycle(vertices, neighbours, removed[j], starts[j], star[offset[j] :], corner[offset[j] :])
        while d == -2 and star.size - offset[j] <= n_triangles:
            star, corner = grown(star, 2 * star.size), grown(corner, 2 * corner.size)
            d = _star_cycle(vertices, neighbours, removed[j], starts[j], star[offset[j] :], corner[offset[j] :])
        if d < 0:
            return empty, empty, empty, 1
        offset[j + 1] = offset[j] + d
    n_star = offset[-1]
    position = np.full(n_triangles, -1, np.int64)
    for k in range(n_star):
        if position[star[k]] >= 0:
            return empty, empty, empty, 2
        position[star[k]] = k
    # Each star triangle's link edge, after -> before, and what lies across it.
    after, before = np.empty(n_star, np.int64), np.empty(n_star, np.int64)
    outside = np.empty(n_star, np.int64)
    back = np.empty(n_star, np.int64)  # the edge of ``outside`` that faces the star triangle
    for k in range(n_star):
        after[k], before[k] = vertices[star[k], (corner[k] + 1) % 3], vertices[star[k], (corner[k] + 2) % 3]
        outside[k] = neighbours[star[k], (corner[k] + 1) % 3]
        back[k] = slot_towards(neighbours, outside[k], star[k]) if outside[k] >= 0 else 0
    # The new triangles of a hole take its first d - 2 star slots; the link edge of each star
    # triangle passes to the new triangle edge (3 * slot + edge) that runs along it.
    inherited = np.full(n_star, -1, np.int64)
    changed = np.empty(new_owner.size, np.int64)
    first_new = 0
    for j in range(n_removed):
        first, d = offset[j], offset[j + 1] - offset[j]
        for q in range(d - 2):
            slot = star[first + q]
            changed[first_new + q] = slot
            for c in range(3):
                vertices[slot, c] = new_corners[first_new + q, c]
        for q in range(d - 2):
            for e in range(3):
                x, y = new_corners[first_new + q, e], new_corners[first_new + q, (e + 1) % 3]
                k = 0
                while k < d and after[first + k] != x:
                    k += 1
                if k < d and before[first + k] == y:
                    inherited[first + k] = 3 * star[first + q] + e
                    continue
                # A diagonal: the new triangle running it the other way lies across.
                for other in range(d - 2):
                    o = first_new + other
                    if (
                        (new_corners[o, 0] == y and new_corners[o, 1] == x)
                        or (new_corners[o, 1] == y and new_corners[o, 2] == x)
                        or (new_corners[o, 2] == y and new_corners[o, 0] == x)
                    ):
                        neighbours[star[first + q], e] = star[first + other]
                        break
        first_new += d - 2
    for k in range(n_star):
        slot, e = inherited[k] // 3, inherited[k] % 3
        across = outside[k]
        if across >= 0 and position[across] >= 0:
            # Across lies another hole, whose new triangle along the same edge faces this one.
            neighbours[slot, e] = inherited[position[across]] // 3
        else:
            neighbours[slot, e] = across
            if across >= 0:
                neighbours[across, back[k]] = slot
    # The freed slots (each star's last two) below the new count take the last triangles.
    n_left = n_triangles - 2 * n_removed
    freed = np.zeros(n_triangles, np.bool_)
    for j in range(n_removed):
        freed[star[offset[j + 1] - 2]] = True
        freed[star[offset[j + 1] - 1]] = True
    n_moved = 0
    for t in range(n_left):
        n_moved += freed[t]
    moved_from, moved_to = np.empty(n_moved, np.int64), np.empty(n_moved, np.int64)
    remap = np.arange(n_triangles)
    hole, mover = 0, n_left
    for i in range(n_moved):
        while not freed[hole]:
            hole += 1
        while freed[mover]:
            mover += 1
        moved_from[i], moved_to[i] = mover, hole
        remap[mover] = hole
        for c in range(3):
            vertices[hole, c] = vertices[mover, c]
            neighbours[hole, c] = neighbours[mover, c]
        hole += 1
        mover += 1
    # Whoever points at a moved triangle: the moved ones themselves and their neighbours.
    for hole in moved_to:
        for c in range(3):
            around = neighbours[hole, c]
            if around >= 0:
                around = remap[around]
                for s in range(3):
                    if neighbours[around, s] >= 0:
                        neighbours[around, s] = remap[neighbours[around, s]]
        for c in range(3):
            if neighbours[hole, c] >= 0:
                neighbours[hole, c] = remap[neighbours[hole, c]]
    for q in range(changed.size):
        changed[q] = remap[changed[q]]
    return changed, moved_from, moved_to, 0
