"""Data-dependent edge flips of the refinement: an edge of a triangle farther than ε is flipped
when both triangles it then separates are within ε, which spares an insertion.

:func:`flip_edges` works on a :class:`.refine.Refiner`'s open triangles within reach, and stores
the scans of the triangles it makes.  Its candidate search has a compiled twin,
:func:`.compiled_flips.flip_candidates`, with the same results.
"""

import numpy as np

from ..batching import joined_parts, thread_parts
from ..compiled import lightest_part, twin
from .scan import planes
from .triangulation import orientation

_compiled = twin(__package__, "compiled_flips")

# Triangles of the lightest part of the candidate search run on a thread of its own.
MIN_TRIANGLES_PER_THREAD = 1 << 12


def flip_edges(refiner):
    """Flip the edges of ``refiner``'s open triangles within reach (:meth:`.refine.Refiner.near`)
    whose flip brings both triangles it separates within ε.

    This is the data-dependent triangulation of Dyn, Levin & Rippa ("Data dependent
    triangulations for piecewise linear interpolation", IMA J. Numer. Anal. 10, 1990), with
    the cost of Garland & Heckbert's data-dependent greedy insertion (CMU-CS-95-181,
    Section 4.3): the largest vertical error of the two triangles, here only accepted
    within ε.  Later insertions restore the Delaunay property only around themselves.
    """
    tri = refiner.triangulation
    near = refiner.near()
    near = near[~refiner.unflippable[near]]
    if near.size == 0:
        return
    # Tried now; refit clears the mark of the triangles it touches, the flipped ones included.
    refiner.unflippable[near] = True
    triangles, slots, across, a, b, c, d = _flip_candidates(refiner, near)
    if triangles.size == 0:
        return
    fit = refiner.scan_corners(np.concatenate([np.column_stack([a, d, c]), np.column_stack([d, b, c])]))
    k = len(triangles)
    within = (fit.key <= refiner.threshold) & (fit.n_coverable == fit.n_cells)
    good = np.flatnonzero(within[:k] & within[k:])
    if good.size == 0:
        return
    # No two flips may share a triangle: the most urgent claim on each triangle wins.
    claimed = np.concatenate([triangles[good], across[good]])
    owner = np.concatenate([good, good])
    order = np.lexsort((owner, claimed))
    lost = np.zeros(k, dtype=bool)
    repeated = np.flatnonzero(claimed[order][1:] == claimed[order][:-1]) + 1
    lost[owner[order][repeated]] = True
    chosen = good[~lost[good]]
    across = tri.flip(triangles[chosen], slots[chosen])
    # The flipped triangles were just scanned: store those scans.
    flipped = np.concatenate([triangles[chosen], across])
    refiner.fit.put(flipped, fit.take(np.concatenate([chosen, chosen + k])))
    refiner.exact[flipped] = True
    refiner.touched(flipped)


def _flip_candidates(refiner, near):
    """The edges of the triangles ``near`` worth a full test of a flip, in order: inner, the
    triangle across scanned in full and free of uncoverable cells, the diagonal of a strictly
    convex quadrilateral, and within ε after the flip at the worst cells of both triangles
    (a test at two cells that rejects most candidates before their quadrilaterals are scanned).
    Returns ``triangles, slots, across`` and the corners ``a, b, c, d`` of each: the edge
    ``a -> b`` of ``(a, b, c)`` becomes ``c - d``.  Parts of ``near`` run on threads at once."""
    return joined_parts(
        lambda start, stop: _candidates_of(refiner, near[start:stop]),
        thread_parts(len(near), lightest_part(MIN_TRIANGLES_PER_THREAD)),
    )


def _candidates_of(refiner, near):
    """:func:`_flip_candidates` of some triangles."""
    tri = refiner.triangulation
    fit = refiner.fit
    compiled = _compiled()
    if compiled is not None and not tri.pins_edges:
        return tuple(
            compiled.flip_candidates(
                tri.vertices,
                tri.neighbours,
                tri.cols,
                tri.rows,
                refiner.vertex_z,
                refiner.z.ravel(),
                refiner.ncols,
                refiner.exact,
                fit.key,
                fit.cell,
                fit.n_coverable,
                fit.n_cells,
                near,
                refiner.threshold,
            )
        )
    triangles, slots = np.repeat(near, 3), np.tile(np.arange(3), near.size)
    across = tri.neighbours[triangles, slots]
    usable = across >= 0
    usable[usable] = refiner.exact[across[usable]] & (fit.n_coverable == fit.n_cells)[across[usable]]
    triangles, slots = triangles[usable], slots[usable]
    convex = tri.convex_flips(triangles, slots)
    triangles, slots = triangles[convex], slots[convex]
    across = tri.neighbours[triangles, slots]
    a = tri.vertices[triangles, slots]
    b = tri.vertices[triangles, (slots + 1) % 3]
    c = tri.vertices[triangles, (slots + 2) % 3]
    d = tri.vertices[across, (np.argmax(tri.neighbours[across] == triangles[:, None], axis=1) + 2) % 3]
    promising = _within_after_flip(refiner, a, b, c, d, fit.cell[triangles])
    promising &= (fit.key[across] < 0) | _within_after_flip(refiner, a, b, c, d, fit.cell[across])
    return tuple(values[promising] for values in (triangles, slots, across, a, b, c, d))


def _within_after_flip(refiner, a, b, c, d, cells):
    """Whether the surface after flipping edge ``a -> b`` of ``(a, b, c)`` to ``c - d`` is
    within ε at ``cells``, flat ids of valid cells inside the quadrilateral ``a, d, b, c``."""
    tri = refiner.triangulation
    x, y = cells % refiner.ncols, cells // refiner.ncols
    cols, rows = tri.cols, tri.rows
    # Left of d -> c lies (a, d, c), right of it (d, b, c); on it, both planes agree.
    in_adc = orientation(cols[d], rows[d], cols[c], rows[c], x, y) >= 0
    corners = np.where(in_adc[:, None], np.column_stack([a, d, c]), np.column_stack([d, b, c]))
    pa, pb, pc = planes(cols, rows, refiner.vertex_z[corners], corners)
    return np.abs(pa * x + pb * y + pc - refiner.z.ravel()[cells]) <= refiner.threshold
