"""The interval model and its sources, and the ε-slack bound checked by the independent evaluator."""

import numpy as np
import pytest
from terrain import fractal_terrain

from dem_simplifier.core.realism.intervals import (
    Intervals,
    constant_intervals,
    slack_intervals,
    tin_slack,
    uncertainty_intervals,
)
from dem_simplifier.core.sampling import grid_from_array
from dem_simplifier.core.tin.evaluate import evaluate_tin
from dem_simplifier.core.tin.grid_tin import simplify_grid


def test_bad_bounds_are_refused_with_the_fix():
    with pytest.raises(ValueError, match="lo above hi"):
        Intervals([0.0, 2.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="NaN or infinite"):
        Intervals([0.0, np.nan], [1.0, 1.0])
    with pytest.raises(ValueError, match="NaN or infinite"):
        Intervals([0.0, 0.0], [1.0, np.inf])
    with pytest.raises(ValueError, match="differ in shape"):
        Intervals([0.0], [1.0, 2.0])
    with pytest.raises(ValueError, match=">= 0"):
        constant_intervals([1.0], -0.5)
    with pytest.raises(ValueError, match="resample"):
        uncertainty_intervals(np.zeros((3, 3)), np.ones((3, 4)))
    with pytest.raises(ValueError, match="negative uncertainty"):
        uncertainty_intervals(np.zeros(3), np.array([1.0, -1.0, 0.0]))


def test_sources_give_the_expected_bounds_and_copy_their_input():
    z = np.array([1.0, 2.0, 3.0])
    box = constant_intervals(z, 0.5)
    assert np.array_equal(box.lo, z - 0.5) and np.array_equal(box.hi, z + 0.5)
    u = np.array([0.0, 1.0, np.nan])
    box = uncertainty_intervals(z, u, valid=np.array([True, True, False]))
    assert np.array_equal(box.lo, [1.0, 1.0, 3.0]) and np.array_equal(box.hi, [1.0, 3.0, 3.0])
    assert not box.lo.flags.writeable and np.isnan(u[2])  # the input is untouched
    assert box.contains([1.0, 2.5, 3.0]) and not box.contains([1.0, 3.5, 3.0])


@pytest.mark.parametrize("seed", [0, 1])
def test_any_choice_inside_the_slack_boxes_keeps_the_tin_within_epsilon(seed):
    z = fractal_terrain(65, seed=seed)
    tolerance = 0.02 * np.ptp(z)
    grid = grid_from_array(z, (0.0, 1.0, 0.0, 0.0, 0.0, -1.0))
    tin = simplify_grid(grid, tolerance)
    triangles = tin.triangles
    fit = evaluate_tin(grid.z, grid.valid, tin.vertex_col, tin.vertex_row, tin.vertices[:, 2], triangles)
    box = slack_intervals(tin.vertices[:, 2], triangles, fit.triangle_max_error, tolerance)
    assert np.all(box.width >= 0)
    rng = np.random.default_rng(seed)
    corners = [box.lo, box.hi, np.where(rng.random(len(box.lo)) < 0.5, box.lo, box.hi)]
    for chosen in corners + [box.lo + rng.random(len(box.lo)) * box.width]:
        moved = evaluate_tin(grid.z, grid.valid, tin.vertex_col, tin.vertex_row, chosen, triangles)
        assert moved.max_error <= tolerance * (1 + 1e-9)
    # The bound is tight: moving one vertex twice its slack breaks ε next to it.
    slack = box.width / 2
    v = int(np.argmax(slack))
    pushed = tin.vertices[:, 2].copy()
    pushed[v] += 2 * slack[v] + 1e-6 * tolerance
    assert evaluate_tin(grid.z, grid.valid, tin.vertex_col, tin.vertex_row, pushed, triangles).max_error > tolerance


def test_a_tin_beyond_epsilon_has_no_slack():
    with pytest.raises(ValueError, match="no slack"):
        tin_slack(3, [[0, 1, 2]], [2.0], 1.0)
    assert np.array_equal(tin_slack(4, [[0, 1, 2]], [0.25], 1.0), [0.75, 0.75, 0.75, 1.0])
