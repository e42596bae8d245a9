"""General position (the exact shear) and the snapping of rounded lattices to their nodes."""

from fractions import Fraction

import numpy as np
import pytest
from partition_brute_force import general_position_shear
from sample_dems import FRONT_RANGE

from dem_simplifier.core.partition.position import general_position, snap_to_lattice
from dem_simplifier.core.sampling import read_dem, sample_points

GRID = np.array([[x, y] for y in range(4) for x in range(5)], dtype=float)


def heights(points, delta):
    return [Fraction(y) + delta * Fraction(x) for x, y in points]


def test_every_grid_point_gets_its_own_level_in_row_major_order():
    delta = general_position(GRID).delta

    levels = heights(GRID, delta)

    assert len(set(levels)) == len(GRID)
    assert np.argsort(levels, kind="stable").tolist() == np.lexsort((GRID[:, 0], GRID[:, 1])).tolist()
    assert delta.denominator & (delta.denominator - 1) == 0  # a power of two: δ x is exact in floats


def test_red_points_are_kept_off_the_levels_of_the_blue_ones():
    blue = GRID[GRID.sum(axis=1) % 2 == 0]
    red = GRID[GRID.sum(axis=1) % 2 == 1] + [0.0, 0.25]

    delta = general_position(blue, red).delta

    assert not set(heights(blue, delta)) & set(heights(red, delta))
    ratios = [abs((b[1] - r[1]) / (b[0] - r[0])) for b in blue for r in red if b[0] != r[0] and b[1] != r[1]]
    assert delta <= min(ratios) / 4


@pytest.mark.parametrize("seed", range(6))
def test_the_shear_is_the_largest_power_of_two_below_a_quarter_of_every_slope_ratio(seed):
    """The promise of general_position, against exact ratios computed here: δ = 2^-k at most a
    quarter of every |Δy / Δx| (point pairs and point-witness pairs) and 1/16, and no larger power
    of two is; the float ratios of the code must not let rounding pick a δ above the exact bound."""
    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.integers(-3, 4)
    points = scale * rng.random((12, 2))
    witnesses = scale * rng.random((5, 2)) if seed % 2 else ()
    # Nearly horizontal pairs, whose ratios are small: they decide δ.
    points[1] = points[0] + scale * np.array([0.5, 3e-7])

    delta = general_position(points, witnesses if len(witnesses) else None).delta

    assert delta == general_position_shear(points, witnesses)
    levels = heights(points, delta)
    assert len(set(levels)) == len(points) and not set(levels) & set(heights(np.reshape(witnesses, (-1, 2)), delta))


def test_a_red_point_on_a_blue_one_is_refused():
    with pytest.raises(ValueError, match=r"both at \(1, 2\)"):
        general_position([[0.0, 0.0], [1.0, 2.0]], [[1.0, 2.0]])


def test_dem_cell_centres_in_degrees_snap_to_their_lattice():
    samples = sample_points(read_dem(FRONT_RANGE), stride=7)
    points = np.column_stack([samples.x, samples.y])

    lattice, nodes = snap_to_lattice(points)

    assert np.array_equal(nodes, np.round(nodes))
    assert lattice.residual < 1e-9 * lattice.step[0]
    assert np.allclose(lattice.points_to_world(nodes), points, rtol=0, atol=1e-12)


@pytest.mark.parametrize("case", ["integer grid", "projected grid", "scattered"])
def test_points_exactly_on_a_lattice_or_on_none_are_left_alone(case):
    points = {
        "integer grid": GRID,
        "projected grid": 500000.0 + 30.0 * GRID,
        "scattered": np.random.default_rng(0).random((30, 2)),
    }[case]

    assert snap_to_lattice(points) is None


@pytest.mark.parametrize("seed", range(4))
def test_side_tests_of_rational_lines_and_points_are_exact(seed):
    """Lines and points of the working frames are Fractions (sheared heights, crossings), which
    round when converted to floats; the float filter of Line.side must still give the exact
    sign, also for points on the line or 1e-30 beside it."""
    from dem_simplifier.core.partition.geometry import Line

    rng = np.random.default_rng(seed)
    tail = (Fraction(int(rng.integers(1, 10**6)), 3), Fraction(int(rng.integers(1, 10**6)), 7))
    step = (Fraction(int(rng.integers(1, 1000)), 11), Fraction(int(rng.integers(1, 1000)), 13))
    head = (tail[0] + step[0], tail[1] + step[1])
    on_line = [(tail[0] + k * step[0], tail[1] + k * step[1]) for k in range(-20, 21)]
    nudged = [(x, y + s * Fraction(1, 10**30)) for x, y in on_line for s in (-1, 1)]
    scattered = [(Fraction(int(v), 3), Fraction(int(w), 7)) for v, w in rng.integers(1, 3 * 10**6, (40, 2))]
    points = np.array(on_line + nudged + scattered, dtype=object)

    sides = Line(tail, head).side(points[:, 0], points[:, 1])

    expected = [np.sign((head[0] - tail[0]) * (y - tail[1]) - (head[1] - tail[1]) * (x - tail[0])) for x, y in points]
    assert sides.tolist() == expected
