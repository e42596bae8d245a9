"""The family of cut lines of the restricted partition: breaklines found in the DEM, and the cut of
a block by one of them into two parts that each fit a plane.

Agarwal & Suri's canonical lines (Section 3) pass through pairs of points; at DEM scale the family
is restricted to a few directions: the axes, the diagonals and the dominant directions of the DEM's
breaklines (walls, roof ridges, terrace edges), each as an integer normal ``(p, q)`` so that the
lines ``p col + q row = k + ½`` never pass through a cell centre.

A breakline shows where no plane fits three consecutive cells of a row or a column: if
``|z[i-1] - 2 z[i] + z[i+1]| > 4 ε`` no plane is within ε of the three (a collinear triple of
Helly's theorem, as in :class:`..partition.constraints.PlaneFit`), so those cells are
:func:`break_cells`.  The directions of the breaklines are the peaks of the histogram of gradient
orientations around break cells (:func:`dominant_directions`), on the DEM smoothed over a few
cells: walls and roof ridges are perpendicular to the gradient next to them.
"""

import numpy as np
from scipy import ndimage

from . import planes as fit

# Largest |p| or |q| of a direction.
MAX_COEFFICIENT = 12
MAX_DIRECTIONS = 4
# Cells over which gradients are averaged to find breaklines' orientations, and the most cells
# next to breaks whose orientations are counted.
SMOOTHING = 5
MAX_ORIENTATION_SAMPLES = 200_000
# A histogram peak counts when it holds at least this share of the highest one.
PEAK_SHARE = 0.25
# Angle (radians) within which the simplest integer direction is taken over the closest one.
DIRECTION_TOLERANCE = np.radians(0.5)
# Half-width of a peak, in degrees (one-degree bins).
PEAK_WIDTH = 8
AXES_AND_DIAGONALS = ((1, 0), (0, 1), (1, 1), (1, -1))
# Cells of candidate blocks cut at once.
MAX_CUT_CELLS = 1 << 18


def break_cells(z, valid, tolerance):
    """Cells at the middle of three consecutive valid cells of a row or a column that no plane
    fits within ``tolerance``."""
    breaks = np.zeros(z.shape, dtype=bool)
    for axis in (0, 1):
        centre = [slice(None), slice(None)]
        before, after = list(centre), list(centre)
        centre[axis], before[axis], after[axis] = slice(1, -1), slice(None, -2), slice(2, None)
        centre, before, after = tuple(centre), tuple(before), tuple(after)
        second = z[before] - 2 * z[centre] + z[after]
        usable = valid[before] & valid[centre] & valid[after]
        breaks[centre] |= usable & (np.abs(second) > 4 * tolerance)
    return breaks


def dominant_directions(z, valid, breaks, max_directions=MAX_DIRECTIONS, max_coefficient=MAX_COEFFICIENT):
    """Integer normals ``(p, q)`` of the breaklines' main orientations, with their perpendiculars.

    Returns an array of shape (d, 2) (possibly empty), without the axes and diagonals.
    """
    near = ndimage.binary_dilation(breaks, structure=np.ones((3, 3), dtype=bool))
    # Cells whose whole smoothing window, and the windows one cell to each side, are valid.
    half = SMOOTHING // 2 + 1
    near[:half], near[-half:], near[:, :half], near[:, -half:] = False, False, False, False
    rows, cols = np.nonzero(near)
    if len(rows) > MAX_ORIENTATION_SAMPLES:
        pick = np.random.default_rng(0).choice(len(rows), MAX_ORIENTATION_SAMPLES, replace=False)
        rows, cols = rows[pick], cols[pick]
    # Gradients of the DEM averaged over SMOOTHING cells, from summed-area tables: a wall
    # rasterised as a staircase has axis-aligned steps, but their mean is normal to the wall.
    table = _summed_area(np.where(valid, z, 0.0))
    count = _summed_area(valid.astype(np.float64))

    def mean(r, c):
        return _box(table, r, c) / np.maximum(_box(count, r, c), 1.0)

    full = _box(count, rows, cols) + _box(count, rows, cols - 1) + _box(count, rows, cols + 1)
    use = (full == 3 * SMOOTHING**2) & (_box(count, rows - 1, cols) + _box(count, rows + 1, cols) == 2 * SMOOTHING**2)
    rows, cols = rows[use], cols[use]
    if rows.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    gx = (mean(rows, cols + 1) - mean(rows, cols - 1)) / 2
    gy = (mean(rows + 1, cols) - mean(rows - 1, cols)) / 2
    # A direction and its perpendicular count together: orientations modulo 90 degrees.
    quarter = np.pi / 2
    angle = np.arctan2(gy, gx) % quarter
    weight = np.hypot(gx, gy)
    bins = 90
    histogram = np.bincount((angle / quarter * bins).astype(np.int64) % bins, weights=weight, minlength=bins)
    paired = sum(np.roll(histogram, k) for k in range(-2, 3))  # smoothed over ±2 degrees
    found = []
    for _ in range(max_directions):
        peak = int(np.argmax(paired))
        if paired[peak] <= 0 or (found and paired[peak] < PEAK_SHARE * found[0][1]):
            break
        found.append((peak, paired[peak]))
        paired[(peak + np.arange(-PEAK_WIDTH, PEAK_WIDTH + 1)) % bins] = 0
    directions = set()
    for peak, _ in found:
        # The peak's orientation: the weighted mean of the angles within PEAK_WIDTH of it.
        centre = (peak + 0.5) / bins * quarter
        offset = (angle - centre + quarter / 2) % quarter - quarter / 2
        near_peak = np.abs(offset) <= np.radians(PEAK_WIDTH)
        theta = centre + np.average(offset[near_peak], weights=weight[near_peak])
        for phi in (theta, theta + quarter):
            directions.add(rational_direction(phi, max_coefficient))
    directions -= {canonical(*d) for d in AXES_AND_DIAGONALS}
    return np.array(sorted(directions), dtype=np.int64).reshape(-1, 2)


def _summed_area(values):
    """The summed-area table of ``values``, with a leading row and column of zeros."""
    table = np.zeros((values.shape[0] + 1, values.shape[1] + 1))
    np.cumsum(np.cumsum(values, axis=0), axis=1, out=table[1:, 1:])
    return table


def _box(table, rows, cols):
    """Sums over the SMOOTHING x SMOOTHING windows centred on cells ``(rows, cols)``."""
    half = SMOOTHING // 2
    r0, r1, c0, c1 = rows - half, rows + half + 1, cols - half, cols + half + 1
    return table[r1, c1] - table[r0, c1] - table[r1, c0] + table[r0, c0]


def rational_direction(angle, max_coefficient=MAX_COEFFICIENT, within=DIRECTION_TOLERANCE):
    """The simplest integer vector ``(p, q)`` (smallest ``|p| + |q|``, each at most
    ``max_coefficient``) within ``within`` radians of ``(cos angle, sin angle)``, or the closest
    one when none is; reduced and with a canonical sign."""
    p, q = np.meshgrid(
        np.arange(-max_coefficient, max_coefficient + 1), np.arange(-max_coefficient, max_coefficient + 1)
    )
    p, q = p.ravel(), q.ravel()
    nonzero = (p != 0) | (q != 0)
    p, q = p[nonzero], q[nonzero]
    cosine = np.minimum(np.abs(p * np.cos(angle) + q * np.sin(angle)) / np.hypot(p, q), 1.0)
    off = np.arccos(cosine)
    candidates = np.flatnonzero(off <= within)
    if candidates.size:
        best = int(candidates[np.lexsort((off[candidates], (np.abs(p) + np.abs(q))[candidates]))[0]])
    else:
        best = int(np.argmin(off))
    return canonical(int(p[best]), int(q[best]))


def canonical(p, q):
    """``(p, q)`` divided by their gcd, with ``p > 0``, or ``p == 0`` and ``q > 0``."""
    g = np.gcd(p, q)
    p, q = p // g, q // g
    if p < 0 or (p == 0 and q < 0):
        p, q = -p, -q
    return int(p), int(q)


def cut_directions(z, valid, tolerance, breaks=None):
    """The directions of the cut lines: axes, diagonals and the DEM's dominant breaklines."""
    if breaks is None:
        breaks = break_cells(z, valid, tolerance)
    found = dominant_directions(z, valid, breaks)
    return np.concatenate([np.array([canonical(*d) for d in AXES_AND_DIAGONALS], dtype=np.int64), found])


def cut_blocks(cells_z, cells_valid, cells_break, directions, tolerance, counts):
    """The cut of each block along its breakline into two parts that each fit a plane, if the
    block has one.

    Parameters
    ----------
    cells_z, cells_valid, cells_break : ndarray, shape (k, h, w)
        The blocks' cells and break cells (:func:`break_cells`).
    directions : ndarray of int64, shape (d, 2)
    tolerance : float
    counts : planes.FitCounts

    Returns
    -------
    ok : ndarray of bool, shape (k,)
        Blocks with a valid cut.
    direction : ndarray of int64, shape (k, 2)
    offset : ndarray of int64, shape (k,)
        The cut is ``p x + q y = offset + ½`` in block-local coordinates; the part with
        ``p x + q y <= offset`` is the low part.
    low_plane, high_plane : ndarray, shape (k, 3)
        Planes of the two parts, block-local.

    Notes
    -----
    A block has a breakline along ``(p, q)`` when its break cells lie in a strip
    ``smin <= p x + q y <= smax`` at most two digital lines thick (``2 (|p| + |q|)``); its
    candidate cuts are the lines through that strip.  The cells of those blocks are bucketed by
    ``s = p x + q y`` and their moments accumulated along ``s``, so the least-squares fit of both
    sides of every candidate comes from prefix sums; the candidate whose worse side has the
    smallest RMS, over all directions, is then checked exactly by :func:`.planes.fit_sets`.
    """
    k, height, width = cells_z.shape
    x = np.arange(width, dtype=np.float64)[None, None, :]
    y = np.arange(height, dtype=np.float64)[None, :, None]
    moments = fit.cell_moments(cells_z, cells_valid, x, y).reshape(k, height * width, 10)
    breaks = cells_break.reshape(k, -1)
    best_score = np.full(k, np.inf)
    best_direction = np.zeros((k, 2), dtype=np.int64)
    best_offset = np.zeros(k, dtype=np.int64)
    for p, q in directions:
        s = (p * np.arange(width)[None, :] + q * np.arange(height)[:, None]).ravel()
        low = int(s.min())
        span = int(s.max()) - low + 1
        first = np.where(breaks, s, s.max() + 1).min(axis=1)
        last = np.where(breaks, s, low - 1).max(axis=1)
        blocks = np.flatnonzero((last >= first) & (last - first <= 2 * (abs(p) + abs(q))))
        if blocks.size == 0 or span < 2:
            continue
        key = (np.arange(len(blocks))[:, None] * span + (s - low)[None, :]).ravel()
        chosen = moments[blocks]
        prefix = (
            np.stack(
                [np.bincount(key, weights=chosen[:, :, m].ravel(), minlength=len(blocks) * span) for m in range(10)],
                axis=-1,
            )
            .reshape(len(blocks), span, 10)
            .cumsum(axis=1)
        )
        total = prefix[:, -1:, :]
        _, rms_low = fit.least_squares(prefix)
        _, rms_high = fit.least_squares(total - prefix)
        n_low, n_high = prefix[..., fit.N], total[..., fit.N] - prefix[..., fit.N]
        offsets = low + np.arange(span)
        through = (offsets[None, :] >= first[blocks, None] - 1) & (offsets[None, :] <= last[blocks, None])
        score = np.where(through & (n_low > 0) & (n_high > 0), np.maximum(rms_low, rms_high), np.inf)
        score[score > tolerance] = np.inf
        j = np.argmin(score, axis=1)
        value = score[np.arange(len(blocks)), j]
        better = value < best_score[blocks]
        best_score[blocks[better]] = value[better]
        best_direction[blocks[better]] = (p, q)
        best_offset[blocks[better]] = offsets[j[better]]
    ok = np.isfinite(best_score)
    low_plane = np.zeros((k, 3))
    high_plane = np.zeros((k, 3))
    rows = np.flatnonzero(ok)
    if rows.size:
        s = best_direction[rows, 0, None, None] * x + best_direction[rows, 1, None, None] * y
        high_side = s > best_offset[rows, None, None]
        sides = []
        for side_valid in (cells_valid[rows] & ~high_side, cells_valid[rows] & high_side):
            sides.append(fit.fit_sets(fit.CellSets.of_blocks(cells_z[rows], side_valid, x, y), tolerance, counts))
        (fits_low, planes_low), (fits_high, planes_high) = sides
        ok[rows] = fits_low & fits_high
        low_plane[rows], high_plane[rows] = planes_low, planes_high
    return ok, best_direction, best_offset, low_plane, high_plane
