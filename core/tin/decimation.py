"""Decimation after the refinement: vertices removed while every valid cell stays within ε.

:func:`decimate` works on a :class:`.refine.Refiner` that has converged, re-triangulates each
hole with the first of its candidate triangulations that keeps ε (the ear clipping of
:meth:`.triangulation.LatticeTriangulation.hole_triangulations`, then the fans of half-edge
collapses) and keeps the refiner's scans of the triangles it makes.
"""

from functools import partial

import numpy as np

from .. import compiled as loops
from ..batching import joined_parts, ranks_in_runs, thread_parts
from ..errors import InputError, check_cancelled
from .fit import independent_stars, stars
from .scan import planes, repeated_ids
from .triangulation import HULL_VERTEX, orientation

# Decimation stops after this many rounds, or once a round removes under this share of the vertices.
MAX_DECIMATION_ROUNDS = 20
MIN_DECIMATION_SHARE = 0.002
# Star triangles (about) of the lightest part of a round's tests run on a thread of its own.
MIN_STAR_TRIANGLES_PER_THREAD = 1 << 13


_compiled = loops.twin(__package__, "compiled_decimation")


def _cells(refiner):
    """The refiner's elevations and valid flags, flat, as the compiled loops take them."""
    return refiner.z.ravel(), loops.flags(None if refiner.valid is None else refiner.valid.ravel())


def decimate(refiner):
    """Remove the vertices of ``refiner``'s triangulation whose removal keeps every valid cell
    within ε and covered, in rounds of vertices no two of which are neighbours (their holes are
    disjoint).

    The hole a vertex leaves has several triangulations on the current vertex elevations
    (:func:`_hole_options`): the ear clipping of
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
    start = np.full(n, -1, dtype=np.int64)
    start[tri.vertices.ravel()] = np.repeat(np.arange(m), 3)
    on_hull = np.zeros(n, dtype=bool)
    hull_t, hull_s = np.nonzero(tri.neighbours < 0)
    on_hull[tri.vertices[hull_t, hull_s]] = True
    on_hull[tri.vertices[hull_t, (hull_s + 1) % 3]] = True
    fixed = np.zeros(n, dtype=bool)
    fixed[: len(refiner.fixed)] = refiner.fixed
    candidates = np.flatnonzero((start >= 0) & ~on_hull & ~fixed & ~tried & ~refiner.removed[:n])
    if candidates.size == 0:
        return None, ranked[:0]
    owner, triangle = stars(tri, candidates, start[candidates])
    # Whatever fills a hole interpolates its link vertices: a test cell of the star
    # farther than ε outside their range of elevations rules the removal out (tested once
    # per star: it depends on the star alone).
    unchecked = ~in_link_range[candidates]
    hopeless = np.zeros(len(candidates), dtype=bool)
    if unchecked.any():
        in_star = unchecked[owner]
        hopeless[unchecked] = _outside_link_range(
            refiner, candidates[unchecked], (np.cumsum(unchecked) - 1)[owner[in_star]], triangle[in_star]
        )
    in_link_range[candidates[unchecked]] = True
    tried[candidates[hopeless]] = True
    keep = ~hopeless[owner]
    candidates, owner, triangle = candidates[~hopeless], np.cumsum(~hopeless)[owner[keep]] - 1, triangle[keep]
    if candidates.size == 0:
        return None, ranked[:0]
    load = np.maximum.reduceat(np.maximum(refiner.fit.key[triangle], 0.0), np.flatnonzero(np.diff(owner, prepend=-1)))
    star_load[candidates] = load
    by_load = np.argsort(load, kind="stable")
    rank = np.empty(len(candidates), dtype=np.int64)
    rank[by_load] = np.arange(len(candidates))
    chosen = candidates[independent_stars(rank[owner], triangle, len(candidates))[rank]]
    new_owner, corners, hopeful = _chosen_holes(refiner, chosen, start[chosen], attempt, owner, triangle, candidates)
    return (chosen, start[chosen], new_owner, corners, hopeful), candidates[by_load]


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
    star_type = np.int32 if len(tri.vertices) < 2**31 else np.int64
    index, candidates, offset, start, star, kept = compiled.gathered_stars(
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
        tri.vertices, candidates, index, offset, start, star, tried, in_link_range, star_load, kept, fresh, n, all_stale
    )
    return index, offset, star, vertices, starts, ranked


def _outside_link_range(refiner, vertices, owner, triangle):
    """Which of ``vertices`` (with their stars as ``owner, triangle`` pairs, by owner) have a
    valid test cell (their own, or the worst of a star triangle) farther than ε above the
    highest or below the lowest elevation of their link vertices."""
    tri = refiner.triangulation
    corners = tri.vertices[triangle]
    link_z = np.where(corners == vertices[owner][:, None], np.nan, refiner.vertex_z[corners])
    starts = np.flatnonzero(np.diff(owner, prepend=-1))
    high = np.fmax.reduceat(np.nanmax(link_z, axis=1), starts)
    low = np.fmin.reduceat(np.nanmin(link_z, axis=1), starts)
    cells = np.concatenate([refiner.fit.cell[triangle], tri.rows[vertices] * refiner.ncols + tri.cols[vertices]])
    who = np.concatenate([owner, np.arange(len(vertices))])
    usable = np.concatenate([refiner.fit.key[triangle] >= 0, np.ones(len(vertices), dtype=bool)])
    if refiner.valid is not None:
        usable &= refiner.valid.ravel()[cells]
    z = refiner.z.ravel()[cells[usable]]
    who = who[usable]
    out = (z > high[who] + refiner.threshold) | (z < low[who] - refiner.threshold)
    hopeless = np.zeros(len(vertices), dtype=bool)
    hopeless[who[out]] = True
    return hopeless


def _removal_spoils(fit, threshold):
    """Which scanned new triangles forbid a removal: a valid cell farther than ``threshold`` (ε),
    or a valid cell in a triangle with uncoverable cells (on a sparse lattice too, both are
    proofs)."""
    return (fit.key > threshold) | ((fit.n_coverable < fit.n_cells) & (fit.key >= 0))


def _chosen_holes(refiner, vertices, starts, attempt, owner, triangle, candidates):
    """The hole triangulation to scan for each of ``vertices`` (with a triangle of each star in
    ``starts``; their old stars are the ``owner, triangle`` pairs over ``candidates``): its
    ``attempt[v]``-th option of :func:`_hole_options` (counted from 0) that is within ε at the
    vertex's own cell and at the worst cells of its old triangles, where those are valid.

    Returns ``new_owner, corners`` (the chosen triangles, by index into ``vertices``,
    counter-clockwise) and ``hopeful``: which vertices have such a triangulation.
    """
    tri = refiner.triangulation
    index = np.searchsorted(candidates, vertices)
    first_pair = np.searchsorted(owner, np.arange(len(candidates) + 1))
    option_vertex, option_owner, option_corners = _hole_options(tri, vertices, starts)
    passes = _within_after_removal(
        refiner, vertices[option_vertex], index[option_vertex], option_owner, option_corners, first_pair, triangle
    )
    # Options are by vertex, in the order they are tried: the attempt-th that passes.
    passing = np.flatnonzero(passes)
    n_passing = np.bincount(option_vertex[passing], minlength=len(vertices))
    rank = np.arange(len(passing)) - (np.cumsum(n_passing) - n_passing)[option_vertex[passing]]
    picked = passing[rank == attempt[vertices][option_vertex[passing]]]
    chosen = np.zeros(len(option_vertex), dtype=bool)
    chosen[picked] = True
    keep = chosen[option_owner]
    hopeful = np.zeros(len(vertices), dtype=bool)
    hopeful[option_vertex[picked]] = True
    return option_vertex[option_owner[keep]], option_corners[keep], hopeful


def _hole_options(tri, vertices, starts):
    """The triangulations of the hole each of ``vertices`` leaves, in the order decimation tries
    them: the ear clipping of :meth:`.triangulation.LatticeTriangulation.hole_triangulations`,
    then the fan from each link vertex whose triangles are all counter-clockwise and which is
    not in every ear (that fan is the ear clipping), the nearest link vertex first (ties in the
    link's counter-clockwise order from ``starts``); a quadrilateral has one fan, its other
    diagonal.

    Returns ``option_vertex`` (the index into ``vertices`` of each option, by vertex, in that
    order), ``option_owner`` (the option of each triangle, ascending) and ``corners``.
    """
    ear_owner, ear_corners = tri.hole_triangulations(vertices, starts)
    owner, star_triangle, corner, _ = tri.star_cycles(vertices, starts)
    link = tri.vertices[star_triangle, (corner + 1) % 3]
    degree = np.bincount(owner, minlength=len(vertices))
    first = np.cumsum(degree) - degree
    cols, rows, n = tri.cols, tri.rows, len(tri.cols)
    # How many ears of its vertex's hole each link vertex is in, by key vertex * n + link vertex.
    in_ears = np.sort((ear_owner[:, None] * n + ear_corners).ravel())
    # Fans as (vertex, link position) with their triangles; the ear clipping is position -1.
    fan_vertex, fan_position, fan_corners = [np.arange(len(vertices))], [np.full(len(vertices), -1)], []
    for d in np.unique(degree):
        group = np.flatnonzero(degree == d)
        polygon = link[first[group][:, None] + np.arange(d)]
        apex = np.arange(d)[:, None]
        step = np.arange(1, d - 1)[None, :]
        a = np.broadcast_to(polygon[:, :, None], (len(group), d, d - 2))
        b, c = polygon[:, (apex + step) % d], polygon[:, (apex + step + 1) % d]
        area = (cols[b] - cols[a]) * (rows[c] - rows[a]) - (cols[c] - cols[a]) * (rows[b] - rows[a])
        key = group[:, None] * n + polygon
        ears_at = np.searchsorted(in_ears, key, side="right") - np.searchsorted(in_ears, key)
        member, position = np.nonzero((area > 0).all(axis=2) & (ears_at < d - 2))
        fan_vertex.append(group[member])
        fan_position.append(position)
        fan_corners.append(np.stack([a[member, position], b[member, position], c[member, position]], axis=-1))
    option_vertex, position = np.concatenate(fan_vertex), np.concatenate(fan_position)
    v, w = vertices[option_vertex], link[first[option_vertex] + np.maximum(position, 0)]
    length = np.where(position < 0, -1, (cols[v] - cols[w]) ** 2 + (rows[v] - rows[w]) ** 2)
    order = np.lexsort((position, length, option_vertex))
    # A quadrilateral's fans from opposite corners are the same: the first is kept.
    ordered_vertex = option_vertex[order]
    rank = np.arange(len(order)) - np.searchsorted(ordered_vertex, ordered_vertex)
    order = order[(degree[ordered_vertex] != 4) | (rank <= 1)]
    triangles_of = np.concatenate([ear_corners.reshape(-1, 3)] + [fans.reshape(-1, 3) for fans in fan_corners])
    size = degree[option_vertex] - 2
    first_triangle = np.cumsum(size) - size
    # Each option's triangles, the options in trying order.
    option_owner = repeated_ids(size[order])
    pick = (
        first_triangle[order][option_owner]
        + np.arange(len(option_owner))
        - (np.cumsum(size[order]) - size[order])[option_owner]
    )
    return option_vertex[order], option_owner, triangles_of[pick]


def _within_after_removal(refiner, vertices, index, new_owner, corners, first_pair, triangle):
    """Whether the new triangles of each hole (``new_owner, corners``, one hole per entry of
    ``vertices``) are within ε at the removed vertex's cell and at the worst cells of its old
    triangles (``triangle[first_pair[i]:first_pair[i + 1]]`` for the hole's candidate ``i`` in
    ``index``), where those are valid."""
    tri = refiner.triangulation
    ok = np.ones(len(vertices), dtype=bool)
    # Test points per hole: the worst cells of the old star, the vertex's own cell.
    count = first_pair[index + 1] - first_pair[index]
    hole = repeated_ids(count)
    pair = first_pair[index][hole] + np.arange(len(hole)) - (np.cumsum(count) - count)[hole]
    cells = np.concatenate([refiner.fit.cell[triangle[pair]], tri.rows[vertices] * refiner.ncols + tri.cols[vertices]])
    point_hole = np.concatenate([hole, np.arange(len(vertices))])
    usable = np.concatenate([refiner.fit.key[triangle[pair]] >= 0, np.ones(len(vertices), dtype=bool)])
    if refiner.valid is not None:
        usable &= refiner.valid.ravel()[cells]
    cells, point_hole = cells[usable], point_hole[usable]
    # Pair each point with the new triangles of its hole; keep the first that holds it.
    first = np.searchsorted(new_owner, np.arange(len(vertices)))
    count = np.diff(np.append(first, len(new_owner)))[point_hole]
    point = np.repeat(np.arange(len(cells)), count)
    candidate = np.repeat(first[point_hole], count) + ranks_in_runs(count)
    x, y = cells[point] % refiner.ncols, cells[point] // refiner.ncols
    c = corners[candidate]
    cols, rows = tri.cols, tri.rows
    inside = np.ones(len(point), dtype=bool)
    for i in range(3):
        j = (i + 1) % 3
        inside &= orientation(cols[c[:, i]], rows[c[:, i]], cols[c[:, j]], rows[c[:, j]], x, y) >= 0
    point, candidate, x, y = point[inside], candidate[inside], x[inside], y[inside]
    pa, pb, pc = planes(cols, rows, refiner.vertex_z[corners[candidate]], corners[candidate])
    far = np.abs(pa * x + pb * y + pc - refiner.z.ravel()[cells[point]]) > refiner.threshold
    ok[point_hole[point[far]]] = False
    return ok
