"""A plain recursion over the restricted partition family of :mod:`core.patches.hierarchy`, for
tiny grids, sharing nothing with the dynamic program: rectangles are tuples, the plane fit is a
fresh Chebyshev LP (scipy's HiGHS), least squares is ``numpy.linalg.lstsq``, and breaks are
recomputed from second differences."""

from functools import cache

import numpy as np
from scipy.optimize import linprog


def chebyshev_residual(x, y, z):
    """The smallest largest vertical distance of a plane to the points, by LP."""
    n = len(z)
    if n <= 2:
        return 0.0
    design = np.column_stack([x, y, np.ones(n)])
    ones = np.ones((n, 1))
    a_ub = np.vstack([np.hstack([design, -ones]), np.hstack([-design, -ones])])
    b_ub = np.concatenate([z, -z])
    result = linprog([0, 0, 0, 1], A_ub=a_ub, b_ub=b_ub, bounds=[(None, None)] * 4, method="highs")
    return float(result.x[3])


def least_squares_rms(x, y, z):
    design = np.column_stack([x, y, np.ones(len(z))])
    coefficients, *_ = np.linalg.lstsq(design, z, rcond=None)
    return float(np.sqrt(np.mean((design @ coefficients - z) ** 2)))


def brute_force_pieces(z, valid, tolerance, directions=None, min_cut_side=4):
    """σ of the whole grid: the fewest pieces of the restricted family (k-d rectangles of a square
    root tile, optionally cut once along the best-scoring line through the block's breakline)."""
    size = 1 << int(np.ceil(np.log2(max(z.shape))))
    zp = np.zeros((size, size))
    vp = np.zeros((size, size), dtype=bool)
    zp[: z.shape[0], : z.shape[1]], vp[: z.shape[0], : z.shape[1]] = z, valid
    second = np.zeros((size, size), dtype=bool)
    for axis in (0, 1):
        for i in range(1, size - 1):
            a = [slice(None), slice(None)]
            b, c = list(a), list(a)
            a[axis], b[axis], c[axis] = i - 1, i, i + 1
            ok = vp[tuple(a)] & vp[tuple(b)] & vp[tuple(c)]
            bad = np.abs(zp[tuple(a)] - 2 * zp[tuple(b)] + zp[tuple(c)]) > 4 * tolerance
            second[tuple(b)] |= ok & bad

    def cells(top, left, h, w, keep=None):
        rows, cols = np.mgrid[top : top + h, left : left + w]
        mask = vp[top : top + h, left : left + w].copy()
        if keep is not None:
            mask &= keep
        return (
            (cols - left)[mask].astype(float),
            (rows - top)[mask].astype(float),
            zp[top : top + h, left : left + w][mask],
        )

    def fits(*args):
        x, y, values = cells(*args)
        return chebyshev_residual(x, y, values) <= tolerance

    def cut(top, left, h, w):
        best = (np.inf, None)
        local_rows, local_cols = np.mgrid[0:h, 0:w]
        block_breaks = second[top : top + h, left : left + w]
        for p, q in directions:
            s = p * local_cols + q * local_rows
            # Only along a breakline: the block's break cells in a strip two digital lines thick.
            first, last = s[block_breaks].min(), s[block_breaks].max()
            if last - first > 2 * (abs(p) + abs(q)):
                continue
            for offset in range(max(int(s.min()), first - 1), min(int(s.max()), last + 1)):
                sides = [cells(top, left, h, w, s <= offset), cells(top, left, h, w, s > offset)]
                if any(len(side[2]) == 0 for side in sides):
                    continue
                score = max(least_squares_rms(*side) for side in sides)
                if score <= tolerance and score < best[0]:
                    best = (score, sides)
        return best[1] is not None and all(chebyshev_residual(*side) <= tolerance for side in best[1])

    @cache
    def sigma(top, left, h, w):
        if not vp[top : top + h, left : left + w].any():
            return 0
        if fits(top, left, h, w):
            return 1
        options = []
        if w >= h and w > 1:
            options.append(sigma(top, left, h, w // 2) + sigma(top, left + w // 2, h, w // 2))
        if h >= w and h > 1:
            options.append(sigma(top, left, h // 2, w) + sigma(top + h // 2, left, h // 2, w))
        best = min(options)
        breaks = second[top : top + h, left : left + w].any()
        if directions is not None and min(h, w) >= min_cut_side and best >= 3 and breaks and cut(top, left, h, w):
            return 2
        return best

    return sigma(0, 0, size, size)
