"""Decimation after the refinement: vertices removed while every valid cell stays within ε.

:func:`decimate` works on a :class:`.refine.Refiner` that has converged, re-triangulates the
holes with :meth:`.triangulation.LatticeTriangulation.hole_triangulations` and keeps the
refiner's scans of the triangles it makes.
"""

from functools import partial

import numpy as np

from .. import compiled as loops
from ..errors import check_cancelled
from .fit import independent_stars, stars
from .scan import planes
from .triangulation import orientation

# Decimation stops after this many rounds, or once a round removes under this share of the vertices.
MAX_DECIMATION_ROUNDS = 20
MIN_DECIMATION_SHARE = 0.002


_compiled = loops.twin(__package__, "compiled_decimation")


def _cells(refiner):
    """The refiner's elevations and valid flags, flat, as the compiled loops take them."""
    return refiner.z.ravel(), loops.flags(None if refiner.valid is None else refiner.valid.ravel())


def decimate(refiner):
    """Remove the vertices of ``refiner``'s triangulation whose removal keeps every valid cell
    within ε and covered, in rounds of vertices no two of which are neighbours (their holes are
    disjoint).

    The hole a vertex leaves is re-triangulated as
    :meth:`.triangulation.LatticeTriangulation.hole_triangulations` does, on the current
    vertex elevations.  The removal is kept when every new triangle is free of uncoverable
    cells and within ε at its valid cells, or, outside the TIN, holds no valid cell at all;
    the removed vertex's cell and the worst cells of its old triangles are tested first,
    which rejects most candidates before their holes are scanned.  Vertices on the hull,
    fixed ones and those whose last removal failed (until their star changes) are not
    tried; the least loaded stars (smallest error relative to ε) go first.  Decimation in
    the sense of Garland & Heckbert's survey (CMU-CS-95-181, Section 2.4), run after greedy
    insertion with the same guarantee.
    """
    tri = refiner.triangulation
    tried = np.zeros(len(tri.cols), dtype=bool)  # failed since their star last changed
    spoils = partial(_removal_spoils, threshold=refiner.threshold)
    for _ in range(MAX_DECIMATION_ROUNDS):
        check_cancelled(refiner.is_cancelled)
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
            return
        owner, triangle = stars(tri, candidates, start[candidates])
        # Whatever fills a hole interpolates its link vertices: a test cell of the star
        # farther than ε outside their range of elevations rules the removal out.
        hopeless = _outside_link_range(refiner, candidates, owner, triangle)
        tried[candidates[hopeless]] = True
        keep = ~hopeless[owner]
        candidates, owner, triangle = candidates[~hopeless], np.cumsum(~hopeless)[owner[keep]] - 1, triangle[keep]
        if candidates.size == 0:
            return
        load = np.maximum.reduceat(
            np.maximum(refiner.fit.key[triangle], 0.0), np.flatnonzero(np.diff(owner, prepend=-1))
        )
        rank = np.empty(len(candidates), dtype=np.int64)
        rank[np.argsort(load, kind="stable")] = np.arange(len(candidates))
        chosen = candidates[independent_stars(rank[owner], triangle, len(candidates))[rank]]
        new_owner, corners = tri.hole_triangulations(chosen, start[chosen])
        tried[chosen] = True
        # Cheap tests first, then the new triangles of the holes that pass, sparse first.
        hopeful = _within_after_removal(refiner, chosen, new_owner, corners, owner, triangle, candidates)
        scanned = hopeful[new_owner]
        fit, _ = refiner.scan_sparse_first(corners[scanned], spoils)
        spoiled = np.zeros(len(chosen), dtype=bool)
        spoiled[new_owner[scanned][spoils(fit)]] = True
        removed = np.flatnonzero(hopeful & ~spoiled)
        if removed.size == 0:
            continue
        done = np.flatnonzero(np.isin(new_owner[scanned], removed))
        kept = np.isin(new_owner, removed)
        holes = np.searchsorted(removed, new_owner[kept]), corners[kept]
        changed, moved_from, moved_to = tri.remove(chosen[removed], start[chosen[removed]], holes)
        for cache in (refiner.fit, refiner.void_fit):
            cache.put(moved_to, cache.take(moved_from))
        for flags in (refiner.exact, refiner.unflippable):
            flags[moved_to] = flags[moved_from]
        refiner.fit.put(changed, fit.take(done))
        refiner.exact[changed] = True
        refiner.void_fit.key[changed] = -1.0
        refiner.removed[chosen[removed]] = True
        # Vertices whose star changed may go now.
        tried[tri.vertices[changed].ravel()] = False
        if removed.size < MIN_DECIMATION_SHARE * n:
            return


def _outside_link_range(refiner, vertices, owner, triangle):
    """Which of ``vertices`` (with their stars as ``owner, triangle`` pairs, by owner) have a
    valid test cell (their own, or the worst of a star triangle) farther than ε above the
    highest or below the lowest elevation of their link vertices."""
    tri = refiner.triangulation
    compiled = _compiled()
    if compiled is not None:
        fit = refiner.fit
        return compiled.outside_link_range(
            *_cells(refiner),
            refiner.ncols,
            tri.cols,
            tri.rows,
            tri.vertices,
            refiner.vertex_z,
            fit.key,
            fit.cell,
            vertices,
            refiner.threshold,
        )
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


def _within_after_removal(refiner, vertices, new_owner, corners, owner, triangle, candidates):
    """Whether the new triangles of each removal (``new_owner, corners``) are within ε at the
    removed vertex's cell and at the worst cells of its old triangles (``owner, triangle``
    pairs over ``candidates``), where those are valid."""
    tri = refiner.triangulation
    index = np.searchsorted(candidates, vertices)
    compiled = _compiled()
    if compiled is not None:
        fit = refiner.fit
        return compiled.within_after_removal(
            *_cells(refiner),
            refiner.ncols,
            tri.cols,
            tri.rows,
            refiner.vertex_z,
            fit.key,
            fit.cell,
            vertices,
            index,
            np.searchsorted(new_owner, np.arange(len(vertices) + 1)),
            corners,
            np.searchsorted(owner, np.arange(len(candidates) + 1)),
            triangle,
            refiner.threshold,
        )
    ok = np.ones(len(vertices), dtype=bool)
    # Test points per hole: the worst cells of the old star, the vertex's own cell.
    pair = np.flatnonzero(np.isin(owner, index))
    hole = np.searchsorted(index, owner[pair])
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
    candidate = (
        np.repeat(first[point_hole], count) + np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    )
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
