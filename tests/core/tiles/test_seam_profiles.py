"""Seam profiles: the bound at every position, fixed ends, and vertex counts against the
exhaustive optimum (vertices at given positions, elevations free: an LP per subset)."""

from itertools import combinations

import numpy as np
import pytest
from scipy.optimize import linprog

from dem_simplifier.core.tiles.seams import profile_vertices, seam_profile


def within(x, lo, hi, index, z):
    profile = np.interp(x, x[index], z)
    return np.all(profile >= lo - 1e-12) and np.all(profile <= hi + 1e-12)


def feasible(x, lo, hi, index):
    """Is there a profile with vertices exactly at ``index`` inside every interval? (an LP)"""
    n, k = len(x), len(index)
    rows, bounds = [], []
    for i in range(n):
        j = min(np.searchsorted(x[index], x[i], side="right") - 1, k - 2)
        t = (x[i] - x[index[j]]) / (x[index[j + 1]] - x[index[j]])
        row = np.zeros(k)
        row[j], row[j + 1] = 1 - t, t
        rows += [row, -row]
        bounds += [hi[i], -lo[i]]
    result = linprog(np.zeros(k), A_ub=np.array(rows), b_ub=np.array(bounds), bounds=[(None, None)] * k, method="highs")
    return result.status == 0


def optimum(x, lo, hi):
    n = len(x)
    for k in range(2, n + 1):
        for inner in combinations(range(1, n - 1), k - 2):
            if feasible(x, lo, hi, np.array([0, *inner, n - 1])):
                return k
    raise AssertionError("unreachable: every position a vertex is feasible")


@pytest.mark.parametrize("seed", range(12))
def test_profile_is_within_its_intervals_and_near_the_optimum(seed):
    rng = np.random.default_rng(seed)
    n = 9
    x = np.cumsum(rng.integers(1, 3, n)).astype(float)
    z = np.cumsum(rng.normal(0, 1.5, n))
    width = rng.uniform(0.2, 1.5)
    index, vz = profile_vertices(x, z - width, z + width)
    assert index[0] == 0 and index[-1] == n - 1
    assert within(x, z - width, z + width, index, vz)
    best = optimum(x, z - width, z + width)
    assert best <= len(index) <= best + 1


def test_fixed_ends_are_kept():
    rng = np.random.default_rng(5)
    x = np.arange(200.0)
    z = np.cumsum(rng.normal(0, 1, 200))
    index, vz = profile_vertices(x, z - 2, z + 2, fixed_start=z[0] + 1.5, fixed_end=z[-1] - 2)
    assert vz[0] == z[0] + 1.5 and vz[-1] == z[-1] - 2
    assert within(x, z - 2, z + 2, index, vz)


def test_two_fixed_ends_alone_are_the_profile():
    # A seam across a void in fill mode: its two nodes, far apart, and nothing between.
    index, vz = profile_vertices(
        np.array([0.0, 217.0]),
        np.array([-62.0, -62.8]),
        np.array([66.0, 65.2]),
        fixed_start=2.075758695602417,
        fixed_end=1.1943848133087158,
    )
    np.testing.assert_array_equal(index, [0, 1])
    np.testing.assert_array_equal(vz, [2.075758695602417, 1.1943848133087158])


def test_void_splits_a_seam_into_runs_with_their_ends_as_vertices():
    z = np.linspace(0, 10, 30)
    valid = np.ones(30, bool)
    valid[10:15] = False
    positions, _, side, support, _ = seam_profile(
        z, valid, valid, None, [valid.copy(), valid.copy()], (z[0], z[-1]), 0.1, "holes"
    )
    assert {0, 9, 15, 29} <= set(positions.tolist())
    assert not np.isin(np.arange(10, 15), positions).any()
    # The edge across the void is no one's; the others belong to a side with a support.
    gap = np.flatnonzero((positions[:-1] == 9) & (positions[1:] == 15))
    assert side[gap] == 0 and support[gap] == -1
    assert np.all(side[positions[1:] <= 9] != 0)


def test_strip_without_support_becomes_vertices_in_holes_mode():
    z = np.linspace(0, 1, 12)
    valid = np.ones(12, bool)
    positions, _, side, _, n_split = seam_profile(
        z, valid, valid, None, [np.zeros(12, bool), np.zeros(12, bool)], (z[0], z[-1]), 1.0, "holes"
    )
    np.testing.assert_array_equal(positions, np.arange(12))
    assert n_split == 1 and not side.any()
