"""Coplanar patches and bends (Lubiw & Stroud, Section 4): counting, Theorem 5's strip
5-approximation against brute force, and the region-growing heuristic's gap on small TINs."""

import numpy as np
import pytest
from realism_brute import coplanar_optimum, random_strip, roof_strip_case, two_plane_tin_case
from scipy.spatial import Delaunay

from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.realism.coplanar import (
    _helly_plane,
    central_plane,
    count_patches,
    fewest_bends_strip,
    flat_tolerance,
    grow_patches,
    plane_at,
    strip_order,
)
from dem_simplifier.core.realism.profile import min_link_profile
from dem_simplifier.core.realism.triangles import triangle_adjacency


def test_patches_and_bends_of_planes():
    rng = np.random.default_rng(0)
    xy = rng.random((30, 2)) * 20
    triangles = Delaunay(xy).simplices
    adjacency = triangle_adjacency(xy, triangles)
    plane = 2 * xy[:, 0] - xy[:, 1] + 5
    assert count_patches(len(triangles), adjacency, plane, 1e-9) == (1, 0)
    roof = np.abs(xy[:, 0] - 10.0)  # a ridge along x = 10: flat on both sides
    patches, bends = count_patches(len(triangles), adjacency, roof, 1e-9)
    crossing = np.sum((xy[adjacency.quads][:, :, 0] < 10).any(axis=1) & (xy[adjacency.quads][:, :, 0] > 10).any(axis=1))
    assert patches >= 2 and 0 < bends <= crossing
    noisy = plane + rng.normal(size=30)
    assert count_patches(len(triangles), adjacency, noisy, 1e-9) == (len(triangles), len(adjacency.first))


def test_strip_five_approximation_against_brute_force():
    """Theorem 5: at most 5 times the fewest bends (and patches = bends + 1 on a strip); the
    measured ratio is far below 5."""
    rng = np.random.default_rng(0)
    ratios = []
    for _ in range(30):
        xy, triangles, lo, hi = roof_strip_case(rng)
        order = strip_order(xy, triangles[rng.permutation(len(triangles))])
        assert order is not None
        chosen = fewest_bends_strip(xy, triangles, lo, hi)
        assert np.all((chosen >= lo) & (chosen <= hi))
        patches, bends = count_patches(
            len(triangles), triangle_adjacency(xy, triangles), chosen, flat_tolerance(lo, hi)
        )
        optimum = coplanar_optimum(xy, triangles, lo, hi)
        assert patches == bends + 1
        assert bends <= 5 * optimum
        if optimum:
            ratios.append(bends / optimum)
    assert max(ratios) <= 4 and np.mean(ratios) < 2


def fan_strip(base_x, base_lo, base_hi):
    """A strip (Lubiw & Stroud, Figure 6) whose first triangle, flat at z = 0, cannot be coplanar
    with the next, followed by a fan around the pivot (9, 1) over base vertices on y = 0: the
    fan F of Theorem 5 is then the whole base.  Returns ``xy, triangles, lo, hi``."""
    m = len(base_x)
    xy = np.array([(0.0, 1.0), (-1.0, 0.0), (9.0, 1.0)] + [(float(x), 0.0) for x in base_x])
    triangles = np.array([(0, 1, 2), (2, 1, 3)] + [(2, 3 + t, 4 + t) for t in range(m - 1)])
    lo = np.concatenate([[0.0, 0.0, 0.0], np.asarray(base_lo, float)])
    hi = np.concatenate([[0.0, 0.0, 0.0], np.asarray(base_hi, float)])
    return xy, triangles, lo, hi


def assert_theorem_5(xy, triangles, lo, hi):
    assert strip_order(xy, triangles) is not None
    chosen = fewest_bends_strip(xy, triangles, lo, hi)
    assert np.all((chosen >= lo) & (chosen <= hi))
    patches, bends = count_patches(len(triangles), triangle_adjacency(xy, triangles), chosen, flat_tolerance(lo, hi))
    assert patches == bends + 1 and bends <= 5 * coplanar_optimum(xy, triangles, lo, hi)


def test_the_issue_18_fan_finishes_and_polls_cancel():
    """Issue 18: this fan's base made the minimum-link path loop for ever."""
    xy, triangles, lo, hi = fan_strip([3, 4, 7, 10, 13, 15], [1, 5, 1, 1, 0, 0], [1, 8, 3, 1, 0, 2])
    assert_theorem_5(xy, triangles, lo, hi)
    polls = []
    _, links = min_link_profile(xy[3:, 0], lo[3:], hi[3:])
    assert links >= 2
    # The first poll is the run's, the next ones one per window of the fan's path: the third
    # poll, which cancels, is in the path's second window.
    with pytest.raises(Cancelled):
        fewest_bends_strip(xy, triangles, lo, hi, is_cancelled=lambda: len(polls) == 2 or polls.append(1))
    assert len(polls) == 2


def test_fans_over_integer_intervals_of_width_zero_to_three():
    """Theorem 5 against brute force where the fan's minimum-link windows degenerate."""
    rng = np.random.default_rng(18)
    for _ in range(40):
        m = int(rng.integers(3, 7))
        base_x = np.cumsum(rng.integers(1, 4, m)) - 1
        base_lo = rng.integers(1, 5, m)  # above 0: the first triangle stays apart
        xy, triangles, lo, hi = fan_strip(base_x, base_lo, base_lo + rng.integers(0, 4, m))
        assert_theorem_5(xy, triangles, lo, hi)


def test_strip_order_refuses_what_is_not_a_strip():
    rng = np.random.default_rng(2)
    xy, triangles = random_strip(rng, 4, 4)
    shuffled = triangles[::-1]
    order = strip_order(xy, shuffled)
    assert order is not None and sorted(order.tolist()) == list(range(len(triangles)))
    moved = xy.copy()
    moved[0, 1] = 0.5  # a vertex off the two lines
    assert strip_order(moved, triangles) is None


def test_heuristic_gap_to_the_fewest_patches_on_small_tins():
    """Fewest patches is NP-hard (Theorem 6): region growing is measured against brute force on
    small Delaunay TINs.  It never has more patches than the input, and misses the optimum by
    at most a few patches (the numbers are in docs/benchmarks.md)."""
    rng = np.random.default_rng(3)
    gaps = []
    for _ in range(8):
        xy, triangles, z, lo, hi = two_plane_tin_case(rng)
        adjacency = triangle_adjacency(xy, triangles)
        tolerance = flat_tolerance(lo, hi)
        chosen = grow_patches(xy, triangles, adjacency, lo, hi, z, tolerance)
        assert np.all((chosen >= lo) & (chosen <= hi))
        patches, _ = count_patches(len(triangles), adjacency, chosen, tolerance)
        assert patches <= count_patches(len(triangles), adjacency, z, tolerance)[0]
        gaps.append(patches - coplanar_optimum(xy, triangles, lo, hi, key="patches"))
    assert min(gaps) >= 0 and max(gaps) <= 3 and np.mean(np.array(gaps) == 0) >= 0.5


def test_helly_widening_decides_as_the_linear_program():
    """The exact small-patch test (Helly's theorem over four-point sets, collinear triples
    included) agrees with the LP on random sets, grid points with collinear triples among them."""
    rng = np.random.default_rng(4)
    decided = []
    for trial in range(300):
        k = int(rng.integers(3, 8))
        xy = rng.integers(0, 4, (k + 1, 2)).astype(float) if trial % 2 else rng.random((k + 1, 2)) * 4
        if len(np.unique(xy, axis=0)) < k + 1:
            continue
        z = 0.5 * xy[:, 0] - xy[:, 1] + rng.normal(size=k + 1) * 0.3
        half = rng.random(k + 1) * 0.4
        lo, hi = z - half, z + half
        if central_plane(xy[:k], lo[:k], hi[:k]) is None:
            continue  # the patch itself must have a plane
        lp = central_plane(xy, lo, hi)
        helly = _helly_plane(xy, np.arange(k), k, lo, hi, 1e-9)
        assert (lp is None) == (helly is None), trial
        if helly is not None:
            height = plane_at(helly, xy)
            assert np.all((height >= lo - 1e-7) & (height <= hi + 1e-7))
        decided.append(helly is not None)
    assert len(decided) > 100 and 0.2 < np.mean(decided) < 0.8


@pytest.mark.parametrize("n", [8, 40])
def test_central_plane_is_inside_every_interval(n):
    rng = np.random.default_rng(n)
    xy = rng.random((n, 2)) * 1000 + 5e5  # large coordinates, as in a projected CRS
    z = 0.01 * xy[:, 0] + 0.02 * xy[:, 1] + rng.normal(size=n) * 0.1
    plane = central_plane(xy, z - 0.5, z + 0.5)
    height = plane_at(plane, xy)
    assert np.all(np.abs(height - z) <= 0.5 + 1e-9)
    assert central_plane(xy, z - 1e-6, z + 1e-6) is None
