"""Theorem 6.2's dynamic program against a plain recursion, and the validity of its partitions,
on random points and on points of a grid (rows sharing a y, collinear triples)."""

from dataclasses import replace

import numpy as np
import pytest
from partition_brute_force import brute_force_size, general_position_shear, sheared
from partition_checks import (
    assert_compliant,
    assert_recursively_separable,
    assert_valid_partition,
    lemma_5_1_bound,
    on_horizontal_edge_lines,
)
from scipy.optimize import linprog

from dem_simplifier.core.partition import (
    Bichromatic,
    PlaneFit,
    canonicalize,
    compliant_partition,
    separable_from_partition,
)
from dem_simplifier.core.partition.separable import is_recursively_separable, leaves, route

EPSILON = 0.3


def lp_fits(xy, z, epsilon):
    """A second plane-fit decision: one LP on the vertical distances, no pre-filter."""
    design = np.column_stack([xy, np.ones(len(xy))])
    result = linprog(
        [0, 0, 0],
        A_ub=np.vstack([design, -design]),
        b_ub=np.concatenate([z + epsilon, epsilon - z]),
        bounds=[(None, None)] * 3,
        method="highs",
    )
    return result.status == 0


def random_instance(seed, n_blue, n_red):
    rng = np.random.default_rng(seed)
    return rng.random((n_blue, 2)), rng.random((n_red, 2))


def grid_instance(seed, n_blue, n_red, columns=4, rows=3):
    """Blue and red points drawn without repetition from a small integer grid."""
    rng = np.random.default_rng(seed)
    grid = np.array([[x, y] for y in range(rows) for x in range(columns)], dtype=float)
    chosen = rng.permutation(len(grid))[: n_blue + n_red]
    return grid[chosen[:n_blue]], grid[chosen[n_blue:]]


def red_blue_brute_force(blue, red):
    """The brute-force optimum of the red/blue problem in a general-position frame of the test's
    own (:func:`general_position_shear`), red points decided by the brute force's containment."""
    delta = general_position_shear(blue, red)
    exact_red = sheared(red, delta)
    _, inside = brute_force_size(sheared(blue, delta), lambda covered, region: True)
    return brute_force_size(
        sheared(blue, delta), lambda covered, region: not any(inside(region, r) for r in exact_red)
    )[0]


def plane_fit_brute_force(xy, z, epsilon):
    delta = general_position_shear(xy)

    def fits(covered, region):
        return lp_fits(xy[sorted(covered)], z[sorted(covered)], epsilon)

    return brute_force_size(sheared(xy, delta), fits)[0]


@pytest.mark.parametrize("seed", range(6))
def test_red_blue_optimum_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    blue, red = random_instance(seed, int(rng.integers(3, 7)), int(rng.integers(1, 6)))

    assert compliant_partition(blue, Bichromatic(red)).size == red_blue_brute_force(blue, red)


@pytest.mark.parametrize("seed", range(6))
def test_plane_fit_optimum_equals_brute_force(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(4, 7))
    xy, z = rng.random((n, 2)), 3 * rng.random(n)

    assert compliant_partition(xy, PlaneFit.within(xy, z, EPSILON)).size == plane_fit_brute_force(xy, z, EPSILON)


@pytest.mark.parametrize("seed", range(6))
def test_red_blue_on_a_grid_equals_brute_force_and_is_valid(seed):
    blue, red = grid_instance(seed, 3 + seed % 3, 4 + seed % 4)

    result = compliant_partition(blue, Bichromatic(red))

    assert result.size == red_blue_brute_force(blue, red)
    pieces = leaves(result.tree)
    assert len(pieces) == result.size
    assert_valid_partition(pieces, blue, forbidden=red)
    assert_compliant(result.tree, blue, general_position_shear(blue, red))
    assert is_recursively_separable(result.tree, blue[:, 0], blue[:, 1])


@pytest.mark.parametrize("seed", range(4))
def test_plane_fit_on_a_grid_equals_brute_force_and_is_valid(seed):
    xy, _ = grid_instance(50 + seed, 5 + seed % 2, 0, columns=3, rows=3)
    z = np.random.default_rng(seed).choice([0.0, 0.5, 1.0, 2.0], len(xy))

    result = compliant_partition(xy, PlaneFit.within(xy, z, EPSILON))

    assert result.size == plane_fit_brute_force(xy, z, EPSILON)
    assert_valid_partition(leaves(result.tree), xy, fits=lambda inner: lp_fits(xy[inner], z[inner], EPSILON))
    assert_compliant(result.tree, xy, general_position_shear(xy))


@pytest.mark.parametrize("seed", range(6))
def test_partition_is_valid_compliant_and_separable(seed):
    rng = np.random.default_rng(200 + seed)
    n = 10
    xy, z = rng.random((n, 2)), np.sin(4 * rng.random(n))
    result = compliant_partition(xy, PlaneFit.within(xy, z, 0.1))
    pieces = leaves(result.tree)

    assert len(pieces) == result.size
    assert is_recursively_separable(result.tree, xy[:, 0], xy[:, 1])
    assert_compliant(result.tree, xy, general_position_shear(xy))
    assert_valid_partition(pieces, xy, fits=lambda inner: lp_fits(xy[inner], z[inner], 0.1))
    inside = np.array([piece.contains(xy[:, 0], xy[:, 1]) for piece in pieces])
    owner = route(result.tree, xy[:, 0], xy[:, 1])
    assert inside[owner, np.arange(n)].all()


def test_red_points_are_in_no_piece():
    blue, red = random_instance(7, 12, 12)
    pieces = leaves(compliant_partition(blue, Bichromatic(red)).tree)

    assert_valid_partition(pieces, blue, forbidden=red)


def test_a_blue_point_between_red_points_on_its_own_row_is_isolated():
    blue = np.array([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0], [2.0, 1.0]])
    red = np.array([[1.0, 0.0], [3.0, 0.0], [5.0, 0.0], [-1.0, 0.0], [2.0, -1.0]])

    result = compliant_partition(blue, Bichromatic(red))

    assert_valid_partition(leaves(result.tree), blue, forbidden=red)
    assert result.size == red_blue_brute_force(blue, red)


def test_checkerboard_rows_are_partitioned():
    grid = np.array([[x, y] for y in range(4) for x in range(4)], dtype=float)
    black = grid.sum(axis=1) % 2 == 0

    result = compliant_partition(grid[black], Bichromatic(grid[~black]))

    assert_valid_partition(leaves(result.tree), grid[black], forbidden=grid[~black])
    assert_compliant(result.tree, grid[black], general_position_shear(grid[black], grid[~black]))
    assert result.size == red_blue_brute_force(grid[black], grid[~black])


def test_one_plane_needs_one_piece():
    xy = np.random.default_rng(3).random((9, 2))
    z = 2 * xy[:, 0] - xy[:, 1] + 5

    assert compliant_partition(xy, PlaneFit.within(xy, z, 1e-6)).size == 1


@pytest.mark.parametrize("seed", range(4))
def test_theorem_6_1_the_optimum_is_at_most_the_compliant_refinement_of_any_partition(seed):
    """Theorem 6.1 made concrete: samples of k planes over k trapezoids (a valid partition of size
    k, so K_o <= k) become, by Lemma 3.1 and Lemma 5.1, a valid recursively separable partition of
    at most lemma_5_1_bound(4 k) pieces; the optimal compliant partition is no larger."""
    from test_canonical import random_partition

    rng = np.random.default_rng(300 + seed)
    xy = 0.9 * rng.random((10, 2))
    delta = general_position_shear(xy)
    partition = [replace(piece, shear=delta) for piece in random_partition(rng, 4)]
    owner = np.argmax([piece.contains(xy[:, 0], xy[:, 1]) for piece in partition], axis=0)
    planes = rng.normal(size=(len(partition), 3))
    z = planes[owner, 0] * xy[:, 0] + planes[owner, 1] * xy[:, 1] + planes[owner, 2]

    def fits(inner):
        return lp_fits(xy[inner], z[inner], 0.01)

    assert_valid_partition(partition, xy, fits=fits)

    canonical = [piece for pieces in canonicalize(xy, partition) for piece in pieces]
    refinement = separable_from_partition(canonical, xy)
    pieces = assert_recursively_separable(refinement)
    assert_valid_partition(pieces, xy, fits=fits)
    assert len(canonical) <= 4 * len(partition)
    assert len(pieces) <= lemma_5_1_bound(len(canonical), on_horizontal_edge_lines(xy, canonical))

    assert compliant_partition(xy, PlaneFit.within(xy, z, 0.01)).size <= len(pieces)
