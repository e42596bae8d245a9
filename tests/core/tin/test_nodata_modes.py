"""The three nodata modes: the bound at valid cells and the coverage each mode promises."""

import numpy as np
import pytest
from terrain import GEOTRANSFORM, coastal_terrain, fractal_terrain
from tin_checks import assert_within, relief

from dem_simplifier.core.sampling import grid_from_array
from dem_simplifier.core.tin.domain import coverable_cells, filled_elevations
from dem_simplifier.core.tin.grid_tin import simplify_grid


@pytest.fixture(scope="module")
def coast():
    return grid_from_array(coastal_terrain(129, seed=3), GEOTRANSFORM)


def _random_voids(seed):
    """Fractal terrain with random voids, islets and lone cells (seeded)."""
    rng = np.random.default_rng(seed)
    z = fractal_terrain(65, seed=seed)
    holes = rng.random(z.shape) < 0.15
    z[holes] = np.nan
    z[rng.integers(0, 65, 4), :] = np.nan  # whole rows cut the terrain into strips
    return z


@pytest.mark.parametrize("method", ["greedy", "fit", "flip", "decimate", "optimized", "smallest"])
@pytest.mark.parametrize("nodata_mode", ["holes", "outline", "fill"])
@pytest.mark.parametrize("seed", range(4))
def test_bound_and_coverage_hold_in_every_mode(seed, nodata_mode, method):
    grid = grid_from_array(_random_voids(seed), GEOTRANSFORM)
    tolerance = [0.005, 0.02, 0.05, 0.1][seed] * relief(grid)
    tin = simplify_grid(grid, tolerance, method=method, nodata_mode=nodata_mode)
    assert_within(grid, tin, tolerance)


@pytest.mark.parametrize("outline_tolerance", [1, 2, 4])
def test_outline_follows_the_data_within_its_tolerance(coast, outline_tolerance):
    tolerance = 0.03 * relief(coast)
    tin = simplify_grid(coast, tolerance, nodata_mode="outline", outline_tolerance=outline_tolerance)
    assert_within(coast, tin, tolerance, outline_tolerance=outline_tolerance)


def test_outline_puts_lone_cells_inside_triangles_and_fill_costs_fewest_vertices(coast):
    tolerance = 0.03 * relief(coast)
    holes = simplify_grid(coast, tolerance, method="greedy", nodata_mode="holes")
    outline = simplify_grid(coast, tolerance, method="greedy", nodata_mode="outline")
    fill = simplify_grid(coast, tolerance, method="greedy", nodata_mode="fill")
    on_data = coast.valid[holes.vertex_row, holes.vertex_col]
    in_triangles = np.zeros(len(holes.vertices), bool)
    in_triangles[holes.triangles.ravel()] = True
    # Lone rocks and the pier are vertices of no triangle when holes are exact, inside one
    # otherwise (assert_within checks that every valid cell is).
    assert (on_data & ~in_triangles).any()
    assert outline.n_uncovered == 0 and fill.n_uncovered == 0
    assert len(fill.vertices) < len(holes.vertices) / 2


def test_fill_spans_the_raster_and_flags_the_void_triangles(coast):
    tin = simplify_grid(coast, 0.03 * relief(coast), nodata_mode="fill")
    p = tin.vertices[tin.triangles]
    u, v = p[:, 1, :2] - p[:, 0, :2], p[:, 2, :2] - p[:, 0, :2]
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
    rows, cols = coast.shape
    assert area == pytest.approx((rows - 1) * (cols - 1) * abs(GEOTRANSFORM[1] * GEOTRANSFORM[5]))
    assert tin.triangle_over_void.any() and not tin.triangle_over_void.all()


def test_coverable_cells_by_mode():
    valid = np.zeros((7, 7), bool)
    valid[3, 3] = True
    assert coverable_cells(valid, "holes") is valid
    assert coverable_cells(valid, "fill").all()
    np.testing.assert_array_equal(
        np.argwhere(coverable_cells(valid, "outline", 1)), np.argwhere(np.pad(np.ones((3, 3), bool), 2))
    )
    assert coverable_cells(valid, "outline", 3).all()
    assert coverable_cells(valid, "outline", 0) is valid
    with pytest.raises(ValueError, match="nodata mode"):
        coverable_cells(valid, "bridges")
    with pytest.raises(ValueError, match="outline tolerance"):
        coverable_cells(valid, "outline", -1)


def test_filled_elevations_take_the_nearest_valid_value():
    z = np.array([[1.0, 0.0, 0.0, 0.0, 5.0]])
    valid = np.array([[True, False, False, False, True]])
    np.testing.assert_array_equal(filled_elevations(z, valid)[0, [1, 3]], [1.0, 5.0])
