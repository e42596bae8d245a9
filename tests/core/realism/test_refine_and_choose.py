"""Realistic elevations inside an ε-TIN refined with (1 - r)·ε: the bound kept at every valid
cell (independent evaluator) and the objective improved, on both bundled DEMs."""

import numpy as np
import pytest
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE, TIDAL_MARSH, TIDAL_MARSH_TOLERANCE
from terrain import synthetic_city

from dem_simplifier.core.dem_options import RESERVE
from dem_simplifier.core.patches.patch_tin import simplify_patches
from dem_simplifier.core.realism.elevation_choice import Objective
from dem_simplifier.core.realism.intervals import tin_slack
from dem_simplifier.core.realism.refine_and_choose import realistic_tin, refinement_tolerance
from dem_simplifier.core.sampling import grid_from_array, read_dem
from dem_simplifier.core.tin.evaluate import evaluate_tin
from dem_simplifier.core.tin.grid_tin import simplify_grid

DEMS = {
    "front_range": (FRONT_RANGE, FRONT_RANGE_TOLERANCE, True),
    "tidal_marsh": (TIDAL_MARSH, TIDAL_MARSH_TOLERANCE, False),
}


@pytest.fixture(scope="module", params=sorted(DEMS))
def reserved_tin(request):
    path, tolerance, geographic = DEMS[request.param]
    grid = read_dem(path)
    return grid, simplify_grid(grid, refinement_tolerance(tolerance, RESERVE)), tolerance, geographic


@pytest.mark.parametrize("objective", [Objective.EXTREMA, Objective.PATCHES, Objective.AREA, Objective.STEEPNESS])
def test_the_choice_keeps_epsilon_and_improves_its_objective(reserved_tin, objective):
    grid, tin, tolerance, geographic = reserved_tin
    result, choice = realistic_tin(grid, tin, tolerance, objective, geographic=geographic)
    evaluation = evaluate_tin(
        grid.z, grid.valid, result.vertex_col, result.vertex_row, result.vertices[:, 2], result.triangles
    )
    assert evaluation.max_error <= tolerance and result.max_error == evaluation.max_error
    assert result.within_tolerance and np.array_equal(result.triangles, tin.triangles)
    assert np.array_equal(result.vertices[:, :2], tin.vertices[:, :2])
    assert choice.after < choice.before
    slack = tin_slack(len(tin.vertices), tin.triangles, tin.triangle_max_error, tolerance)
    assert np.all(np.abs(result.vertices[:, 2] - tin.vertices[:, 2]) <= slack)  # inside the slack boxes
    assert slack.min() >= RESERVE * tolerance * (1 - 1e-9)


def test_a_reserve_must_be_a_fraction_and_a_tin_beyond_epsilon_has_no_slack(reserved_tin):
    grid, tin, tolerance, _ = reserved_tin
    assert refinement_tolerance(10.0, 0.25) == 7.5
    for reserve in (1.0, -0.1, 1.5):
        with pytest.raises(ValueError, match="reserve"):
            refinement_tolerance(tolerance, reserve)
    with pytest.raises(ValueError, match="no slack"):
        realistic_tin(grid, tin, tin.max_error / 2, Objective.AREA)


def test_patch_ids_of_the_partition_method_stay_on_coplanar_triangles():
    grid = grid_from_array(synthetic_city(64, seed=2), (0.0, 1.0, 0.0, 64.0, 0.0, -1.0))
    tin = simplify_patches(grid, refinement_tolerance(0.2, RESERVE))
    result, _ = realistic_tin(grid, tin, 0.2, Objective.EXTREMA)
    moved = (result.vertices[:, 2] != tin.vertices[:, 2])[tin.triangles].any(axis=1)
    assert moved.any() and (tin.triangle_patch[moved] >= 0).any()  # the choice did move patch corners
    assert np.array_equal(result.triangle_patch, np.where(moved, -1, tin.triangle_patch))
    for patch in np.unique(result.triangle_patch[result.triangle_patch >= 0]):
        xyz = result.vertices[np.unique(result.triangles[result.triangle_patch == patch])]
        design = np.column_stack([xyz[:, 0], xyz[:, 1], np.ones(len(xyz))])
        coefficients, *_ = np.linalg.lstsq(design, xyz[:, 2], rcond=None)
        assert np.abs(design @ coefficients - xyz[:, 2]).max() < 1e-6
