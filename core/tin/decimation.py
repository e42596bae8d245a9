"""Decimation after the refinement: vertices removed while every valid cell stays within ε.

:func:`decimate` works on a :class:`.refine.Refiner` that has converged, re-triangulates each
hole with the first of its candidate triangulations that keeps ε (the ear clipping of
:meth:`.triangulation.LatticeTriangulation.hole_triangulations`, then the fans of half-edge
collapses) and keeps the refiner's scans of the triangles it makes.
"""

from functools import partial
from itertools import combinations

import numpy as np

from .. import compiled as loops
from ..batching import joined_parts, thread_parts
from ..errors import InputError, check_cancelled
from .scan import planes, reduced_rows, repeated_ids
from .triangulation import HULL_VERTEX, _clip_ears, _small, orientation

# Decimation stops after this many rounds, or once a round removes under this share of the vertices.
MAX_DECIMATION_ROUNDS = 20
MIN_DECIMATION_SHARE = 0.002
# Star triangles (about) of the lightest part of a round's tests run on a thread of its own.
MIN_STAR_TRIANGLES_PER_THREAD = 1 << 13
# The plane :func:`.scan.planes` (and :func:`.compiled_scan.plane`) computes through a triangle's
# corners, from any of their orders, is within 24 ulps of ``H + 2 Dh (Uy X + Ux Y) / W`` of the
# exact plane at a point of the triangle (H: the largest |elevation|, Dh: their span, Ux, Uy: the
# corners' spans, X, Y: the largest |coordinates|, W: twice its area); a decision on the exact
# value leaves 21 times that for the rounding.  Both twins take it from here.
PLANE_SLACK = 2.0**-44
# The numpy hole tests take holes of degree d in parts of about this many entries over d³.
MAX_HOLE_ENTRIES = 1 << 22


_compiled = loops.twin(__package__, "compiled_decimation")


def _cells(refiner):
    """The refiner's elevations and valid flags, flat, as the compiled loops take them."""
    return refiner.z.ravel(), loops.flags(None if refiner.valid is None else refiner.valid.ravel())


def decimate(refiner):
    """Remove the vertices of ``refiner``'s triangulation whose removal keeps every valid cell
    within ε and covered, in rounds of vertices no two of which are neighbours (their holes are
    disjoint).

    The hole a vertex leaves has several triangulations on the current vertex elevations
    (:func:`_chosen_holes`, :func:`_fan_order`): the ear clipping of
    :meth:`.triangulation.LatticeTriangulation.hole_triangulations`, then the fan from each link
    vertex the hole is star-shaped from, the nearest first (the half-edge collapse of the vertex
    onto it).  The removed vertex's cell and the worst cells of its old triangles are tested
    on them first, which rejects most before a hole is scanned; a vertex's hole is scanned with
    its first triangulation that passes, and after a failed scan with the next one, a round
    later.  The removal is kept when every new triangle is free of uncoverable cells and within
    ε at its valid cells, or, outside the TIN, holds no valid cell at all.  Vertices on the
    hull, fixed ones and those with no triangulation left to try (until their star changes) are
    not tried; the least loaded stars (smallest error relative to ε) go first.  Decimation in
    the sense of Garland & Heckbert's survey (CMU-CS-95-181, Section 2.4), run after greedy
    insertion with the same guarantee; the fans make it the edge-collapse decimation of their
    Section 2.4 too, which fits the data where the Delaunay hole does not.
    """
    n = len(refiner.triangulation.cols)
    tried = np.zeros(n, dtype=bool)  # no triangulation left to try since their star changed
    attempt = np.zeros(n, dtype=np.int64)  # triangulations passing the cheap tests tried since then
    in_link_range = np.zeros(n, dtype=bool)  # not hopeless (below) since their star changed
    load = np.zeros(n)  # of the stars in link range: their worst error
    ranked = np.zeros(0, dtype=np.int64)  # the last round's vertices in link range, least loaded first
    for _ in range(MAX_DECIMATION_ROUNDS):
        check_cancelled(refiner.is_cancelled)
        n_removed, ranked = _decimation_round(refiner, tried, in_link_range, load, attempt, ranked)
        if n_removed is None or 0 < n_removed < MIN_DECIMATION_SHARE * n:
            return


def _decimation_round(refiner, tried, in_link_range, load, attempt, ranked):
    """One round of :func:`decimate`: its choice (:func:`_round_choice`), the scans of the
    chosen holes and the removals that keep ε, ``tried``, ``in_link_range`` and ``attempt``
    updated in place.  A function of its own so that its arrays are gone before the next
    round's choice gathers the stars.

    Returns how many vertices went (None when no vertex was left to try) and the ranking.
    """
    tri = refiner.triangulation
    round_choice, ranked = _round_choice(refiner, tried, in_link_range, load, attempt, ranked)
    if round_choice is None:
        return None, ranked
    chosen, start, new_owner, corners, hopeful = round_choice
    tried[chosen[~hopeful]] = True
    attempt[chosen] += 1
    # The new triangles (all of holes that passed the cheap tests), sparse first.
    spoils = partial(_removal_spoils, threshold=refiner.threshold)
    fit, _ = refiner.scan_sparse_first(corners, spoils)
    spoiled = np.zeros(len(chosen), dtype=bool)
    spoiled[new_owner[spoils(fit)]] = True
    going = hopeful & ~spoiled
    removed = np.flatnonzero(going)
    if removed.size == 0:
        return 0, ranked
    kept = going[new_owner]
    done = np.flatnonzero(kept)
    holes = np.searchsorted(removed, new_owner[kept]), corners[kept]
    changed, moved_from, moved_to = tri.remove(chosen[removed], start[removed], holes)
    for cache in (refiner.fit, refiner.void_fit):
        cache.put(moved_to, cache.take(moved_from))
    for flags in (refiner.exact, refiner.unflippable):
        flags[moved_to] = flags[moved_from]
    refiner.fit.put(changed, fit.take(done))
    refiner.exact[changed] = True
    refiner.void_fit.key[changed] = -1.0
    refiner.removed[chosen[removed]] = True
    # Vertices whose star changed may go now.
    touched = tri.vertices[changed].ravel()
    tried[touched] = False
    attempt[touched] = 0
    in_link_range[touched] = False
    return removed.size, ranked


def _round_choice(refiner, tried, in_link_range, star_load, attempt, ranked):
    """One round's choice of vertices to try: the candidates (interior, not fixed, with a
    triangulation left to try), less the hopeless ones (marked ``tried``), the least loaded first
    and no two neighbours, each with its hole triangulation to scan (:func:`_chosen_holes`).
    ``in_link_range`` marks the stars whose link-range test passed, ``star_load`` holds their
    loads (the compiled loop reads them there while the star is unchanged), ``ranked`` is the
    previous round's order of the candidates left (the compiled loop keeps it for those whose
    star is unchanged and merges the others in).

    Returns ``choice, ranked``: ``choice`` is ``chosen, starts, new_owner, corners, hopeful`` (a
    triangle of each chosen star, the triangles of the holes that passed the cheap tests by
    index into ``chosen``, and which did), or None when no vertex is left to try; ``ranked`` the
    candidates left, least loaded first (ties by id).
    """
    tri = refiner.triangulation
    compiled = _compiled()
    if compiled is not None:
        return _compiled_round_choice(compiled, refiner, tried, in_link_range, star_load, attempt, ranked)
    m, n = len(tri.vertices), len(tri.cols)
    corners = tri.vertices.ravel()
    start = np.full(n, -1, dtype=np.int64)
    start[corners] = np.repeat(np.arange(m), 3)
    on_hull = np.zeros(n, dtype=bool)
    hull_t, hull_s = np.nonzero(tri.neighbours < 0)
    on_hull[tri.vertices[hull_t, hull_s]] = True
    on_hull[tri.vertices[hull_t, (hull_s + 1) % 3]] = True
    fixed = np.zeros(n, dtype=bool)
    fixed[: len(refiner.fixed)] = refiner.fixed
    candidates = np.flatnonzero((start >= 0) & ~on_hull & ~fixed & ~tried & ~refiner.removed[:n])
    if candidates.size == 0:
        return None, ranked[:0]
    degree = np.bincount(corners, minlength=n)[candidates]
    triangle, link = _walked_stars(tri, candidates, start[candidates], degree)
    owner = repeated_ids(degree)
    # Whatever fills a hole interpolates its link vertices: a test cell of the star
    # farther than ε outside their range of elevations rules the removal out (tested once
    # per star: it depends on the star alone).
    unchecked = ~in_link_range[candidates]
    hopeless = np.zeros(len(candidates), dtype=bool)
    if unchecked.any():
        in_star = unchecked[owner]
        hopeless[unchecked] = _outside_link_range(
            refiner,
            candidates[unchecked],
            (np.cumsum(unchecked) - 1)[owner[in_star]],
            triangle[in_star],
            refiner.vertex_z[link[in_star]],
        )
    in_link_range[candidates[unchecked]] = True
    tried[candidates[hopeless]] = True
    keep = ~hopeless[owner]
    candidates, degree, triangle, link = candidates[~hopeless], degree[~hopeless], triangle[keep], link[keep]
    if candidates.size == 0:
        return None, ranked[:0]
    first = np.cumsum(degree) - degree
    load = np.maximum.reduceat(np.maximum(refiner.fit.key[triangle], 0.0), first)
    star_load[candidates] = load
    by_load = np.argsort(load, kind="stable")
    rank = np.empty(len(candidates), dtype=np.int64)
    rank[by_load] = np.arange(len(candidates))
    chosen = np.flatnonzero(_least_ranked_independent(candidates, rank, degree, link, n))
    vertices = candidates[chosen]
    new_owner, corners, hopeful = _chosen_holes(
        refiner, vertices, attempt, first[chosen], degree[chosen], link, triangle
    )
    return (vertices, start[vertices], new_owner, corners, hopeful), candidates[by_load]


def _walked_stars(tri, vertices, starts, degree):
    """The star triangles of each of ``vertices`` (interior, with ``degree`` triangles and the
    triangle ``starts`` among them) counter-clockwise from its start, as
    :meth:`.triangulation.LatticeTriangulation.star_cycles` walks them, by vertex: ``triangle``
    and ``link``, the link vertex after the vertex in each (the link counter-clockwise).  Each
    star is written at its place, known from the degrees: no sort."""
    corners, across = tri.vertices.ravel(), tri.neighbours.ravel()
    first = np.cumsum(degree) - degree
    triangle, link = np.empty(int(degree.sum()), dtype=np.int64), np.empty(int(degree.sum()), dtype=np.int64)
    active, current = np.arange(len(vertices)), np.asarray(starts, dtype=np.int64)
    for step in range(int(degree.max(initial=0))):
        going = degree[active] > step
        if not going.all():
            active, current = active[going], current[going]
        at, slot = first[active] + step, _slot_in(corners, current, vertices[active])
        triangle[at] = current
        link[at] = corners.take(3 * current + (slot + 1) % 3)
        # Counter-clockwise around the vertex, the next triangle lies across the edge into it.
        current = across.take(3 * current + (slot + 2) % 3)
    return triangle, link


def _slot_in(corners, triangle, vertex):
    """The corner (0, 1 or 2) that ``vertex`` holds in ``triangle``, from the triangles' flat
    ``corners`` (gathers of single entries: cheaper than of rows)."""
    base = 3 * triangle
    return np.where(corners.take(base) == vertex, 0, np.where(corners.take(base + 1) == vertex, 1, 2))


def _least_ranked_independent(candidates, rank, degree, link, n):
    """Which ``candidates`` are chosen when, the least ``rank`` first, each is chosen unless a
    neighbour (a vertex of its ``link``, ``degree`` entries per candidate) was, as the compiled
    :func:`.compiled_decimation.chosen_stars` chooses them one by one: in rounds, every
    undecided candidate whose rank is below that of each undecided neighbour is chosen, and its
    neighbours drop out.  ``n``: the number of vertices."""
    index = np.full(n, -1, dtype=np.int64)
    index[candidates] = np.arange(len(candidates))
    owner, neighbour = repeated_ids(degree), index[link]
    chosen = np.zeros(len(candidates), dtype=bool)
    undecided = np.ones(len(candidates), dtype=bool)
    while undecided.any():
        live = (neighbour >= 0) & undecided[owner] & undecided[np.maximum(neighbour, 0)]
        owner, neighbour = owner[live], neighbour[live]
        beaten = np.zeros(len(candidates), dtype=bool)
        beaten[owner[rank[neighbour] < rank[owner]]] = True
        won = undecided & ~beaten
        chosen |= won
        undecided &= ~won
        undecided[neighbour[won[owner]]] = False
    return chosen


def _compiled_round_choice(compiled, refiner, tried, in_link_range, star_load, attempt, ranked):
    """:func:`_round_choice` by the compiled loops of :mod:`.compiled_decimation`: the stars
    gathered in one pass, the link-range tests and the hole options in parts on threads (each
    candidate's and each chosen vertex's own work), the ranking and the choice in between
    (:func:`_compiled_ranking`)."""
    tri = refiner.triangulation
    z, valid = _cells(refiner)
    common = (
        z,
        valid,
        refiner.ncols,
        tri.cols,
        tri.rows,
        refiner.vertex_z,
        tri.vertices,
        refiner.fit.key,
        refiner.fit.cell,
    )
    index, offset, star, vertices, starts, ranked = _compiled_ranking(
        compiled, refiner, common, tried, in_link_range, star_load, ranked
    )
    if ranked.size == 0:
        return None, ranked

    def hole_choices(first, stop):
        *choices, status = compiled.hole_choices(
            *common,
            index,
            offset,
            star,
            attempt,
            vertices[first:stop],
            starts[first:stop],
            first,
            refiner.threshold,
        )
        if status:
            raise InputError(HULL_VERTEX)
        return choices

    # A hole's options cost about the square of its degree.
    chosen = index[vertices]
    degree = offset[chosen + 1] - offset[chosen]
    owner, corners, hopeful = joined_parts(
        hole_choices, thread_parts(len(vertices), MIN_STAR_TRIANGLES_PER_THREAD, lambda: degree**2)
    )
    return (vertices, starts, owner, corners, hopeful), ranked


def _compiled_ranking(compiled, refiner, common, tried, in_link_range, star_load, ranked):
    """The gathering of the stars, their link-range tests, ranking and choice for
    :func:`_compiled_round_choice` (``common``: the arrays every compiled loop takes first).

    Returns ``index, offset, star`` of :func:`.compiled_decimation.gathered_stars` (what the
    hole options need of it: its other arrays go when this returns), the chosen vertices with
    their start triangles, and the ranking.
    """
    tri = refiner.triangulation
    n = len(tri.cols)
    star_type = np.int32 if 3 * len(tri.vertices) < 2**31 else np.int64
    index, candidates, offset, star, kept = compiled.gathered_stars(
        tri.vertices, tri.neighbours, refiner.fixed, refiner.removed, tried, in_link_range, n, ranked, star_type
    )

    def link_range_tests(first, stop):
        passed, n_stale = compiled.link_range_tests(
            *common,
            candidates[first:stop],
            offset[first : stop + 1],
            star,
            tried,
            in_link_range,
            star_load,
            refiner.threshold,
        )
        return passed, np.array([n_stale])

    fresh, n_stale = joined_parts(
        link_range_tests, thread_parts(len(candidates), MIN_STAR_TRIANGLES_PER_THREAD, lambda: np.diff(offset))
    )
    all_stale = n_stale.sum() == len(kept)
    vertices, starts, ranked = compiled.chosen_stars(
        len(tri.vertices),
        candidates,
        index,
        offset,
        star,
        tried,
        in_link_range,
        star_load,
        kept,
        fresh,
        all_stale,
    )
    return index, offset, star, vertices, starts, ranked


def _outside_link_range(refiner, vertices, owner, triangle, link_z):
    """Which of ``vertices`` (with their stars as ``owner, triangle`` pairs, by owner, and the
    elevations ``link_z`` of the link vertex after the vertex in each triangle, as
    :func:`_walked_stars` gives them: each link vertex once) have a valid test cell (their own,
    or the worst of a star triangle) farther than ε above the highest or below the lowest
    elevation of their link vertices."""
    tri = refiner.triangulation
    starts = np.flatnonzero(np.diff(owner, prepend=-1))
    high = np.fmax.reduceat(link_z, starts) + refiner.threshold
    low = np.fmin.reduceat(link_z, starts) - refiner.threshold
    hopeless = np.zeros(len(vertices), dtype=bool)
    own = tri.rows[vertices] * refiner.ncols + tri.cols[vertices]
    # The worst cells of the star triangles that have a valid cell, then the own cells.
    for who, cells, usable in (
        (owner, refiner.fit.cell[triangle], refiner.fit.key[triangle] >= 0),
        (np.arange(len(vertices)), own, np.ones(len(vertices), dtype=bool)),
    ):
        if refiner.valid is not None:
            usable &= refiner.valid.ravel()[cells]
        who, z = who[usable], refiner.z.ravel()[cells[usable]]
        hopeless[who[(z > high[who]) | (z < low[who])]] = True
    return hopeless


def _removal_spoils(fit, threshold):
    """Which scanned new triangles forbid a removal: a valid cell farther than ``threshold`` (ε),
    or a valid cell in a triangle with uncoverable cells (on a sparse lattice too, both are
    proofs)."""
    return (fit.key > threshold) | ((fit.n_coverable < fit.n_cells) & (fit.key >= 0))


def _chosen_holes(refiner, vertices, attempt, first, degree, link, triangle):
    """The hole triangulation to scan for each of ``vertices`` (their stars are the ``degree``
    entries from ``first`` of ``triangle`` and ``link``, as :func:`_walked_stars` gives them): its
    ``attempt[v]``-th option (counted from 0) that is within ε at the vertex's own cell and at
    the worst cells of its old triangles, where those are valid (:func:`_far_somewhere`).  The
    options, in the order they are tried, are the ear clipping of
    :meth:`.triangulation.LatticeTriangulation.hole_triangulations`, then the fans of
    :func:`_fan_order`.  They are made and tested lazily, holes of one degree at a time in parts
    of bounded size: none of a hole whose own cell is beyond every triangle of its link
    (:func:`_beyond_every_triangle`), the ear clipping of the others, then the fans one link
    position after another, only of the holes still without their option.

    Returns ``new_owner, corners`` (the chosen triangles, by index into ``vertices``,
    counter-clockwise) and ``hopeful``: which vertices have such a triangulation.
    """
    tri = refiner.triangulation
    small = _small(tri.cols, tri.rows)
    holes, made = [np.zeros(0, dtype=np.int64)], [np.zeros((0, 3), dtype=np.int64)]
    for d in np.unique(degree):
        group = np.flatnonzero(degree == d)
        size = max(1, MAX_HOLE_ENTRIES // d**3)
        for part in (group[i : i + size] for i in range(0, len(group), size)):
            star = first[part][:, None] + np.arange(d)
            polygon, points = link[star], _test_points(refiner, vertices[part], triangle[star])
            live = ~_beyond_every_triangle(refiner, vertices[part], polygon, points)
            part, polygon, points = part[live], polygon[live], [p[live] for p in points]
            if part.size == 0:
                continue
            # The ear clipping of hole_triangulations, of the links at hand.
            ears = _clip_ears(tri.cols, tri.rows, polygon, small)
            # How many passing options come before the one to scan (-1: the ear clipping).
            skip = attempt[vertices[part]] - ~_far_somewhere(refiner, ears, points)
            holes.append(part[skip < 0])
            made.append(ears[skip < 0])
            fanned = skip >= 0
            part, polygon, points, skip = part[fanned], polygon[fanned], [p[fanned] for p in points], skip[fanned]
            order, count = _fan_order(tri, vertices[part], polygon, ears[fanned])
            for position in range(d):
                trying = np.flatnonzero((skip >= 0) & (count > position))
                if trying.size == 0:
                    break
                fans = _fans(polygon[trying], order[trying, position])
                passes = ~_far_somewhere(refiner, fans, [p[trying] for p in points])
                taken = passes & (skip[trying] == 0)
                holes.append(part[trying[taken]])
                made.append(fans[taken])
                skip[trying[passes]] -= 1
    hole = np.concatenate(holes)
    hopeful = np.zeros(len(vertices), dtype=bool)
    hopeful[hole] = True
    new_owner = np.repeat(hole, degree[hole] - 2)
    by_owner = np.argsort(new_owner, kind="stable")
    return new_owner[by_owner], np.concatenate([m.reshape(-1, 3) for m in made])[by_owner], hopeful


def _test_points(refiner, vertices, old):
    """The cells the holes of ``vertices`` are tested at, a row per vertex: its own cell first,
    then the worst cell of each of its old star triangles ``old`` (a row per vertex).

    Returns ``cols, rows, z, tested`` of those cells, ``tested`` where the cell is valid and, for
    a triangle's, the triangle has a valid cell.
    """
    tri = refiner.triangulation
    own = tri.rows[vertices] * refiner.ncols + tri.cols[vertices]
    cells = np.concatenate([own[:, None], refiner.fit.cell[old]], axis=1)
    tested = np.concatenate([np.ones((len(vertices), 1), dtype=bool), refiner.fit.key[old] >= 0], axis=1)
    if refiner.valid is not None:
        tested &= refiner.valid.ravel()[cells]
    return [cells % refiner.ncols, cells // refiner.ncols, refiner.z.ravel()[cells], tested]


def _far_somewhere(refiner, corners, points):
    """Whether each hole's triangles ``corners`` (shape ``(k, t, 3)``, counter-clockwise) are
    farther than ε from one of its tested ``points`` (:func:`_test_points`, ``k`` rows) at a
    triangle that holds it (inside or on it); the own cells first, which rule most holes out."""
    tri = refiner.triangulation
    flat = corners.reshape(-1, 3)
    plane = [c.reshape(corners.shape[:2]) for c in planes(tri.cols, tri.rows, refiner.vertex_z[flat], flat)]
    cx, cy = tri.cols[corners], tri.rows[corners]
    far = _far_at(refiner.threshold, cx, cy, plane, [p[:, :1] for p in points])
    rest = np.flatnonzero(~far)
    far[rest] = _far_at(refiner.threshold, cx[rest], cy[rest], [c[rest] for c in plane], [p[rest, 1:] for p in points])
    return far


def _far_at(threshold, cx, cy, plane, points):
    """:func:`_far_somewhere` of triangles with corner coordinates ``cx, cy`` (shape ``(k, t,
    3)``) and planes ``plane`` (``a, b, c`` of :func:`.scan.planes`, shape ``(k, t)``) at
    ``points``."""
    x, y, h, tested = (p[:, :, None] for p in points)
    cx, cy = cx[:, None], cy[:, None]
    held = tested
    for i in range(3):
        j = (i + 1) % 3
        held = held & (orientation(cx[..., i], cy[..., i], cx[..., j], cy[..., j], x, y) >= 0)
    pa, pb, pc = (c[:, None] for c in plane)
    far = held & (np.abs(pa * x + pb * y + pc - h) > threshold)
    return reduced_rows(np.logical_or, far.reshape(len(far), far.shape[1] * far.shape[2]))


def _beyond_every_triangle(refiner, vertices, polygon, points):
    """Whether the own cell of each of ``vertices`` (the first of its tested ``points``) is
    valid and farther than ε from every triangle of its link vertices ``polygon`` (a row per
    vertex) that holds it (inside or on it), from each of its three counter-clockwise corner
    orders: then every option of its hole fails there, and none need be made.  The twin of
    :func:`.compiled_decimation._beyond_every_hole`: a plane is decided from the cell's
    barycentric weights (exact integers) where :data:`PLANE_SLACK` allows, and evaluated in
    every corner order only where rounding could decide."""
    tri = refiner.triangulation
    cols, rows = tri.cols, tri.rows
    g, d = polygon.shape
    x, y, h = cols[vertices], rows[vertices], points[2][:, 0]
    px, py, pz = cols[polygon], rows[polygon], refiner.vertex_z[polygon]
    # The cell against each directed chord of the link (the orientation of chord and cell, the
    # cross product of the ends' offsets from it): a triangle's three weights add up to its turn.
    # Offsets by link position, then by vertex: rows of whole parts (numpy is slow on short rows).
    dx, dy = np.ascontiguousarray((px - x[:, None]).T), np.ascontiguousarray((py - y[:, None]).T)
    i, k, m = (np.array(c) for c in zip(*combinations(range(d), 3)))
    ik, km, mi = (dx[p] * dy[q] - dy[p] * dx[q] for p, q in ((i, k), (k, m), (m, i)))
    turn = ik + km + mi
    held = ((turn > 0) & (ik >= 0) & (km >= 0) & (mi >= 0)) | ((turn < 0) & (ik <= 0) & (km <= 0) & (mi <= 0))
    at = np.flatnonzero(held)
    triple, vertex = np.divmod(at, g)
    i, k, m = d * vertex + i[triple], d * vertex + k[triple], d * vertex + m[triple]
    turn = turn.ravel().take(at)
    area, link_z = np.abs(turn), pz.ravel()
    weighted = (
        np.abs(km.ravel().take(at)) * link_z.take(i)
        + np.abs(mi.ravel().take(at)) * link_z.take(k)
        + np.abs(ik.ravel().take(at)) * link_z.take(m)
    )
    off = np.abs(weighted - area * h[vertex])
    # The scales of the rounding bound over the link's box (:func:`.compiled_decimation._slack_scales`).
    high, low = reduced_rows(np.maximum, pz), reduced_rows(np.minimum, pz)
    left, right = np.minimum(reduced_rows(np.minimum, px), x), np.maximum(reduced_rows(np.maximum, px), x)
    top, bottom = np.minimum(reduced_rows(np.minimum, py), y), np.maximum(reduced_rows(np.maximum, py), y)
    largest = np.maximum(np.abs(high), np.abs(low)) + np.abs(h) + refiner.threshold
    reach_x, reach_y = np.maximum(np.abs(left), np.abs(right)), np.maximum(np.abs(top), np.abs(bottom))
    spread = 2.0 * (high - low) * ((bottom - top) * reach_x + (right - left) * reach_y)
    margin = 2.0 * PLANE_SLACK * (largest[vertex] * area + spread[vertex])
    near = off < area * refiner.threshold - margin
    unsure = np.flatnonzero(~near & (off <= area * refiner.threshold + margin))
    ccw = turn[unsure] > 0
    a, b, c = (polygon.ravel().take(corner[unsure]) for corner in (i, k, m))
    corners = np.stack([a, np.where(ccw, b, c), np.where(ccw, c, b)], axis=1)
    v = vertex[unsure]
    for _ in range(3):
        pa, pb, pc = planes(cols, rows, refiner.vertex_z[corners], corners)
        near[unsure] |= np.abs(pa * x[v] + pb * y[v] + pc - h[v]) <= refiner.threshold
        corners = corners[:, [1, 2, 0]]
    beyond = points[3][:, 0].copy()
    beyond[vertex[near]] = False
    return beyond


def _fan_order(tri, vertices, polygon, ears):
    """The fans the holes of ``vertices`` (links ``polygon``, a row per vertex, counter-clockwise
    from the start; ear clippings ``ears``) are tried with after the ear clipping: from each link
    vertex whose triangles are all counter-clockwise and which is not in every ear (that fan is
    the ear clipping), the nearest link vertex first (ties in link order); a quadrilateral has
    one fan, its other diagonal.

    Returns ``order`` (link positions, a row per vertex, the fans' first) and ``count`` (how many
    fans each hole has).
    """
    d = polygon.shape[1]
    px, py = tri.cols[polygon], tri.rows[polygon]
    # The other link vertices from each apex on, as offsets from it: a fan's triangles turn
    # counter-clockwise where consecutive offsets do.
    around = (np.arange(d)[:, None] + np.arange(1, d)) % d
    ox, oy = px[:, around] - px[:, :, None], py[:, around] - py[:, :, None]
    convex = reduced_rows(np.logical_and, ox[:, :, :-1] * oy[:, :, 1:] - oy[:, :, :-1] * ox[:, :, 1:] > 0)
    in_ear = reduced_rows(np.logical_or, ears[:, None, :, :] == polygon[:, :, None, None])
    in_every_ear = reduced_rows(np.logical_and, in_ear)
    fan = convex & ~in_every_ear
    length = (tri.cols[vertices][:, None] - px) ** 2 + (tri.rows[vertices][:, None] - py) ** 2
    order = np.argsort(np.where(fan, length, np.iinfo(np.int64).max), axis=1, kind="stable")
    count = np.count_nonzero(fan, axis=1)
    return order, np.minimum(count, 1) if d == 4 else count


def _fans(polygon, apex):
    """The fan triangulation of each polygon (a row, counter-clockwise) from its corner at
    position ``apex``, shape ``(len(polygon), d - 2, 3)``."""
    d = polygon.shape[1]
    at = np.arange(len(polygon))[:, None]
    b = (apex[:, None] + np.arange(1, d - 1)) % d
    return np.stack(
        [np.broadcast_to(polygon[at, apex[:, None]], b.shape), polygon[at, b], polygon[at, (b + 1) % d]], axis=-1
    )
