"""The vectorized plane-fit constraint of core.patches.planes against a plain LP."""

import numpy as np
import pytest
from patch_brute_force import chebyshev_residual

from dem_simplifier.core.patches import planes as fit


def _random_sets(rng, k, size):
    """``k`` random sets of cells of a ``size x size`` block with a plane plus noise."""
    z, x, y, starts = [], [], [], []
    for _ in range(k):
        n = int(rng.integers(1, size * size + 1))
        cells = rng.choice(size * size, n, replace=False)
        cx, cy = cells % size, cells // size
        a, b, c = rng.normal(size=3)
        z.append(a * cx + b * cy + c + rng.uniform(-1, 1, n) * rng.uniform(0, 1.5))
        x.append(cx)
        y.append(cy)
        starts.append(n)
    starts = np.cumsum(starts) - starts
    return fit.CellSets(np.concatenate(z), np.concatenate(x).astype(float), np.concatenate(y).astype(float), starts)


@pytest.mark.parametrize("seed", range(3))
def test_decisions_agree_with_the_lp(seed):
    rng = np.random.default_rng(seed)
    sets = _random_sets(rng, 60, 6)
    tolerance = 0.3
    counts = fit.FitCounts(budget=10**6)
    fits, planes = fit.fit_sets(sets, tolerance, counts)
    ends = np.append(sets.starts, len(sets.z))
    for i in range(len(sets)):
        part = slice(ends[i], ends[i + 1])
        optimum = chebyshev_residual(sets.x[part], sets.y[part], sets.z[part])
        if abs(optimum - tolerance) < 1e-6:
            continue  # too close to call in floating point
        assert fits[i] == (optimum <= tolerance)
        if fits[i]:
            a, b, c = planes[i]
            assert np.abs(a * sets.x[part] + b * sets.y[part] + c - sets.z[part]).max() <= tolerance
    # Every stage is used on such sets.
    assert (
        counts.rms_no
        and counts.least_squares_yes
        and (counts.lawson_yes + counts.lawson_no + counts.lp_yes + counts.lp_no)
    )


def test_duality_bound_never_exceeds_the_chebyshev_optimum():
    rng = np.random.default_rng(5)
    sets = _random_sets(rng, 40, 5)
    weight = rng.random(len(sets.z))
    _, _, bound = fit._weighted_fit(sets, weight)
    ends = np.append(sets.starts, len(sets.z))
    for i in range(len(sets)):
        part = slice(ends[i], ends[i + 1])
        assert bound[i] <= chebyshev_residual(sets.x[part], sets.y[part], sets.z[part]) + 1e-9


def test_least_squares_of_degenerate_sets():
    # One cell: the plane through it; cells on a row: the line through them, no slope across.
    moments = fit.cell_moments(np.array([4.0]), True, np.array([2.0]), np.array([3.0])).sum(axis=0)
    plane, rms = fit.least_squares(moments)
    assert rms == 0 and plane[0] * 2 + plane[1] * 3 + plane[2] == pytest.approx(4.0)
    x = np.arange(5.0)
    moments = fit.cell_moments(2 * x + 1, True, x, np.full(5, 7.0)).sum(axis=0)
    plane, rms = fit.least_squares(moments)
    assert rms == pytest.approx(0, abs=1e-9)
    np.testing.assert_allclose(plane[0] * x + plane[1] * 7 + plane[2], 2 * x + 1)


def test_moments_move_with_the_coordinates():
    rng = np.random.default_rng(2)
    x, y, z = rng.random(20), rng.random(20), rng.random(20)
    moved = fit.shifted(fit.cell_moments(z, True, x, y).sum(axis=0), 3.0, -2.0)
    np.testing.assert_allclose(moved, fit.cell_moments(z, True, x + 3, y - 2).sum(axis=0))


def test_exact_plane_is_checked_at_every_sample():
    xy = np.array([[0.0, 0], [1, 0], [0, 1], [1, 1]])
    z = np.array([0.0, 0, 0, 1])  # the Chebyshev optimum is exactly 1/4
    assert fit.exact_plane(xy, z, 0.2) is None
    plane = fit.exact_plane(xy, z, 0.26)
    assert np.abs(xy @ plane[:2] + plane[2] - z).max() <= 0.26
