"""1.5D (Lubiw & Stroud, Section 2): the corridor's shortest path (Theorem 1, Proposition 1) and
the minimum-link 2-approximation of fewest bends (Theorem 2)."""

from functools import partial

import numpy as np
import pytest
from profile_brute import bends_of, fewest_bends, fewest_runs
from realism_brute import claim4_optimum
from scipy.optimize import linprog, minimize

from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.realism.extrema import count_extrema
from dem_simplifier.core.realism.graph import EdgeGraph
from dem_simplifier.core.realism.profile import min_link_profile, shortest_path_profile


def path_graph(n):
    return EdgeGraph(n, np.arange(n - 1), np.arange(1, n), np.zeros(n, dtype=bool))


def corridors(seed, count, n_max=6, integer=True):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = int(rng.integers(2, n_max + 1))
        x = np.cumsum(rng.integers(1, 4, n)).astype(float)
        centre = rng.integers(0, 6, n).astype(float)
        half = rng.integers(0, 3, n).astype(float) if integer else rng.integers(0, 2, n) + 0.5 * rng.random(n)
        yield x, centre - half, centre + half


def max_steepness_lp(x, lo, hi):
    """min t subject to |z_{i+1} - z_i| <= t (x_{i+1} - x_i), lo <= z <= hi."""
    n = len(x)
    rows = []
    for i in range(n - 1):
        for sign in (1, -1):
            row = np.zeros(n + 1)
            row[i], row[i + 1], row[n] = -sign, sign, -(x[i + 1] - x[i])
            rows.append(row)
    result = linprog(
        np.r_[np.zeros(n), 1.0], A_ub=np.array(rows), b_ub=np.zeros(len(rows)), bounds=list(zip(lo, hi)) + [(0, None)]
    )
    return result.fun


def length(x, z):
    return float(np.sum(np.hypot(np.diff(x), np.diff(z))))


def test_shortest_path_has_the_fewest_extrema_and_least_steepness():
    """Theorem 1 (#1) against brute force over Claim 4's values; #4 against a linear program."""
    for x, lo, hi in corridors(0, 60):
        z = shortest_path_profile(x, lo, hi)
        assert np.all((z >= lo) & (z <= hi))
        graph = path_graph(len(x))
        assert count_extrema(graph, z).n_extrema == claim4_optimum(graph, lo, hi)
        if len(x) > 1:
            assert np.max(np.abs(np.diff(z)) / np.diff(x)) == pytest.approx(max_steepness_lp(x, lo, hi), abs=1e-7)


def test_shortest_path_is_shortest_and_lexicographically_least_steep():
    """#3 against a generic optimizer from many starts; Proposition 1: the sorted steepness
    vector is lexicographically no larger than the optimizer's."""
    for x, lo, hi in corridors(1, 12, n_max=7, integer=False):
        z = shortest_path_profile(x, lo, hi)
        rng = np.random.default_rng(len(x))
        for _ in range(3):
            start = lo + rng.random(len(x)) * (hi - lo)
            other = minimize(partial(length, x), start, bounds=list(zip(lo, hi)), method="L-BFGS-B").x
            assert length(x, z) <= length(x, other) + 1e-9
            ours = np.sort(np.abs(np.diff(z)) / np.diff(x))[::-1]
            theirs = np.sort(np.abs(np.diff(other)) / np.diff(x))[::-1]
            difference = ours - theirs
            first = np.flatnonzero(np.abs(difference) > 1e-6)
            assert len(first) == 0 or difference[first[0]] < 0


def assert_theorem_2(x, lo, hi):
    """Theorem 2 against the exact brute forces of profile_brute: the terrain lies in the
    intervals; the path's links are at least the fewest stabbed runs (any k-link path gives k)
    and at most the fewest bends + 1 (its bends are a lower bound); each of its bends becomes at
    most two of the terrain, so the terrain has at most twice the fewest bends."""
    z, links = min_link_profile(x, lo, hi)
    assert np.all((z >= lo) & (z <= hi))
    fewest = fewest_bends(x, lo, hi)
    bends = bends_of(x, z)
    assert fewest_runs(x, lo, hi) <= links <= fewest + 1
    assert fewest <= bends <= 2 * (links - 1) <= 2 * fewest
    return z, links, fewest


def test_min_link_path_is_within_twice_the_fewest_bends():
    for x, lo, hi in corridors(2, 80, n_max=7, integer=False):
        assert_theorem_2(x, lo, hi)


def test_min_link_path_on_integer_intervals_of_width_zero_to_three():
    """The degenerate class: integer distances and bounds, widths 0-3, so feasible sets of lines
    are often a segment or a single line (1 200 profiles of 3 to 8 points)."""
    rng = np.random.default_rng(18)
    single_lines = 0
    for _ in range(1200):
        n = int(rng.integers(3, 9))
        x = np.cumsum(rng.integers(1, 4, n)).astype(float)
        lo = rng.integers(-2, 4, n).astype(float)
        hi = lo + rng.integers(0, 4, n)
        _, links, fewest = assert_theorem_2(x, lo, hi)
        single_lines += links == 1 and fewest == 0
    assert single_lines > 50  # the class holds many one-link profiles, the case that vanished


def test_the_only_line_is_found():
    """Issue 18: the only line through the intervals is (0, 3) - (2, -1), tangent at x = 1."""
    z, links = min_link_profile([0, 1, 2], [3, -2, -1], [5, 1, 1])
    assert links == 1 and np.array_equal(z, [3, 1, -1])


def test_degenerate_windows_keep_the_factor_two():
    """Issue 18: 5 bends were returned where 2 suffice."""
    x, lo, hi = [3, 6, 9, 10, 13, 15, 18], [2, -1, 0, 0, 3, 1, -1], [4, 1, 1, 2, 5, 3, 1]
    _, links, fewest = assert_theorem_2(np.array(x, float), np.array(lo, float), np.array(hi, float))
    assert fewest == 2 and links <= 3


def test_a_window_on_a_zero_width_interval_advances():
    """Issue 18: this profile never returned.  Each window reaches at least one segment more
    than the last, so the windows, and the polls for cancel (one per window), are at most n - 1."""
    x, lo, hi = np.array([3, 4, 7, 10, 13, 15.0]), np.array([1, 5, 1, 1, 0, 0.0]), np.array([1, 8, 3, 1, 0, 2.0])
    polls = []
    _, links = min_link_profile(x, lo, hi, is_cancelled=lambda: polls.append(1) and False)
    assert len(polls) == links <= len(x) - 1
    assert_theorem_2(x, lo, hi)
    with pytest.raises(Cancelled):
        min_link_profile(x, lo, hi, is_cancelled=lambda: True)


def test_exact_on_float_inputs_far_from_the_origin():
    """Floats are rationals, decided exactly: points on one line at UTM-like distances, most of
    zero width, are one link followed exactly; with one of them an ulp above the line, the path
    must climb to it and come back: 3 bends (the brute force), 4 links."""
    x = 5e5 + np.arange(7) * 0.125
    line = 1234.5 + (x - x[0]) * 0.25  # exact in binary
    widths = np.array([0, 2.0**-30, 0, 0, 2.0**-30, 0, 0])
    z, links = min_link_profile(x, line, line + widths)
    assert links == 1 and np.array_equal(z, line)
    off = line.copy()
    off[3] = np.nextafter(off[3], np.inf)
    z, links = min_link_profile(x, off, off + widths)
    assert links == fewest_bends(x, off, off + widths) + 1 == 4
    assert np.array_equal(z[widths == 0], off[widths == 0]) and np.all((z >= off) & (z <= off + widths))


def test_free_ends_and_flat_corridors():
    x = np.array([0.0, 1.0, 2.0, 3.0])
    # A band crosses every interval: a horizontal path, at the reference's mean clipped into it.
    z = shortest_path_profile(x, [0, 1, 0, 0], [5, 5, 2, 5], reference=[9, 9, 9, 9])
    assert np.array_equal(z, [2, 2, 2, 2])
    # Rising corridor: the path starts flat at the lowest top before the rise.
    z = shortest_path_profile(x, [0, 0, 5, 5], [3, 2, 9, 9])
    assert np.allclose(z, [2, 2, 5, 5])


def test_bad_profiles_are_refused():
    with pytest.raises(ValueError, match="increase strictly"):
        shortest_path_profile([0, 1, 1], [0, 0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match="increase strictly"):
        min_link_profile([0, 2, 1], [0, 0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match="lo = 2 above hi = 1"):
        shortest_path_profile([0, 1], [0, 2], [1, 1])
    with pytest.raises(ValueError, match="finite"):
        shortest_path_profile([0, 1], [0, np.nan], [1, 1])
