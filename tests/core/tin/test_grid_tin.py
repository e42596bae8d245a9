from fractions import Fraction

import numpy as np
import pytest
from sample_dems import real_dems
from terrain import GEOTRANSFORM, TERRAINS, fractal_terrain, synthetic_city
from tin_checks import assert_within, coverable_by_brute_force, relief

from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.sampling import grid_from_array, read_dem
from dem_simplifier.core.slope import slope_aspect
from dem_simplifier.core.tin.evaluate import evaluate_tin
from dem_simplifier.core.tin.grid_tin import simplify_grid
from dem_simplifier.core.tin.refine import greedy_refinement


@pytest.mark.parametrize("method", ["greedy", "fit", "flip", "decimate", "optimized", "smallest"])
@pytest.mark.parametrize("fraction", [0.002, 0.01, 0.05])
def test_tolerance_holds_on_synthetic_terrains(terrain, fraction, method):
    _, band = terrain
    grid = grid_from_array(band, GEOTRANSFORM, nodata=-9999)
    tolerance = max(fraction * relief(grid), 1e-3)
    tin = simplify_grid(grid, tolerance, method=method)
    assert_within(grid, tin, tolerance)
    assert len(tin.vertices) <= grid.valid.sum() + np.count_nonzero(~grid.valid)


@pytest.mark.parametrize("path", real_dems(), ids=lambda p: p.name)
def test_tolerance_holds_on_real_dems(path):
    grid = read_dem(path)
    tolerance = 0.01 * relief(grid)
    tin = simplify_grid(grid, tolerance, method="optimized")
    assert_within(grid, tin, tolerance)
    assert len(tin.vertices) < grid.valid.sum()


def test_brute_force_rational_check_on_a_small_grid():
    band = np.round(np.random.default_rng(11).normal(scale=5.0, size=(12, 14)), 1)
    band[4:7, 5:8] = -9999
    grid = grid_from_array(band, (0.0, 1.0, 0.0, 0.0, 0.0, -1.0), nodata=-9999)
    tolerance = 2.0
    tin = simplify_grid(grid, tolerance, method="greedy", nodata_mode="holes")
    cols, rows = tin.vertex_col, tin.vertex_row
    covered = np.zeros(band.shape, bool)
    covered[rows, cols] = True
    for tri in tin.triangles:
        c, r = cols[tri].tolist(), rows[tri].tolist()
        h = [Fraction(v) for v in band[r, c]]
        det = (c[1] - c[0]) * (r[2] - r[0]) - (c[2] - c[0]) * (r[1] - r[0])
        for row in range(min(r), max(r) + 1):
            for col in range(min(c), max(c) + 1):
                w1 = Fraction((col - c[0]) * (r[2] - r[0]) - (c[2] - c[0]) * (row - r[0]), det)
                w2 = Fraction((c[1] - c[0]) * (row - r[0]) - (col - c[0]) * (r[1] - r[0]), det)
                if min(w1, w2, 1 - w1 - w2) < 0:
                    continue
                assert grid.valid[row, col], f"nodata cell {(row, col)} inside a triangle"
                surface = (1 - w1 - w2) * h[0] + w1 * h[1] + w2 * h[2]
                assert abs(surface - Fraction(band[row, col])) <= tolerance
                covered[row, col] = True
    assert covered[grid.valid].all()


def test_disconnected_regions_get_separate_tins():
    band = np.full((40, 60), -9999.0)
    band[5:35, 2:25] = np.add.outer(np.arange(30.0), np.arange(23.0)) ** 1.5
    band[5:35, 35:58] = 100 - np.add.outer(np.arange(30.0), np.arange(23.0))
    grid = grid_from_array(band, GEOTRANSFORM, nodata=-9999)
    tin = simplify_grid(grid, 0.5, nodata_mode="holes")
    assert_within(grid, tin, 0.5)
    sides = tin.vertex_col[tin.triangles] < 30
    assert np.all(sides.all(axis=1) | ~sides.any(axis=1)), "a triangle bridges the two regions"
    assert sides.all(axis=1).any() and (~sides).all(axis=1).any()


@pytest.mark.parametrize("shape", [(1, 1), (1, 7), (9, 1)])
def test_collinear_valid_cells_are_refused(shape):
    grid = grid_from_array(np.ones(shape), GEOTRANSFORM)
    with pytest.raises(ValueError, match="collinear"):
        simplify_grid(grid, 1.0)


@pytest.mark.parametrize("tolerance", [0.0, -1.0, float("nan"), float("inf")])
def test_tolerance_must_be_positive_and_finite(tolerance):
    grid = grid_from_array(np.ones((3, 3)), GEOTRANSFORM)
    with pytest.raises(ValueError, match="positive number"):
        simplify_grid(grid, tolerance)


@pytest.mark.parametrize("name", ["fractal", "holes and islands", "NaN-laden"])
def test_vertex_budget_stops_early_and_says_so(name):
    grid = grid_from_array(TERRAINS[name](), GEOTRANSFORM, nodata=-9999)
    tolerance = 0.001 * relief(grid)
    free = simplify_grid(grid, tolerance)
    budget = len(free.vertices) // 3
    capped = simplify_grid(grid, tolerance, max_vertices=budget)
    assert len(capped.vertices) <= budget
    assert not capped.within_tolerance
    assert capped.max_error > tolerance or capped.n_uncovered > 0
    # What the budget yields is still measured honestly.
    coverable = coverable_by_brute_force(grid.valid, capped.nodata_mode)
    result = evaluate_tin(
        grid.z,
        grid.valid,
        capped.vertex_col,
        capped.vertex_row,
        capped.vertices[:, 2],
        capped.triangles,
        coverable=coverable,
    )
    assert result.max_error == pytest.approx(capped.max_error) and result.n_not_coverable == 0


@pytest.mark.parametrize("budget", [1, 3])
def test_vertex_budget_below_the_hull_corners_is_refused(budget):
    grid = grid_from_array(TERRAINS["smooth"](), GEOTRANSFORM)
    with pytest.raises(ValueError, match="vertex budget"):
        simplify_grid(grid, 1.0, max_vertices=budget)


def test_cancel_stops_the_computation():
    grid = grid_from_array(np.random.default_rng(0).normal(size=(200, 200)), GEOTRANSFORM)
    polls = []

    def is_cancelled():
        polls.append(1)
        return len(polls) > 3

    with pytest.raises(Cancelled):
        simplify_grid(grid, 0.01, is_cancelled=is_cancelled)


def test_progress_is_reported_as_percentages():
    grid = grid_from_array(np.random.default_rng(0).normal(size=(60, 60)), GEOTRANSFORM)
    seen = []
    simplify_grid(grid, 0.5, progress=seen.append)
    assert seen and all(0.0 <= p <= 100.0 for p in seen)


def test_triangles_are_counter_clockwise_in_world_coordinates():
    grid = grid_from_array(np.random.default_rng(1).normal(size=(30, 40)), GEOTRANSFORM)
    tin = simplify_grid(grid, 0.5)
    p = tin.vertices[tin.triangles]
    area2 = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 2, 0] - p[:, 0, 0]) * (
        p[:, 1, 1] - p[:, 0, 1]
    )
    assert (area2 > 0).all()


def test_slope_and_aspect_of_known_planes():
    vertices = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 10], [10, 0, 0], [0, 10, 10]], dtype=float)
    # Flat; then z = y: rising northwards at 45 degrees, facing (downslope) south.
    slope, aspect = slope_aspect(vertices, np.array([[0, 1, 2], [3, 4, 5]]))
    assert slope[0] == 0 and np.isnan(aspect[0])
    vertices[3:, 2] = vertices[3:, 1]
    slope, aspect = slope_aspect(vertices, np.array([[0, 1, 2], [3, 4, 5]]))
    assert slope[1] == pytest.approx(45.0) and aspect[1] == pytest.approx(180.0)
    # In degrees at 60 N one degree of longitude is about half a degree of latitude.
    east = np.array([[0, 60, 0], [0.001, 60, 55.66], [0, 60.001, 0]])
    slope, aspect = slope_aspect(east, np.array([[0, 1, 2]]), geographic=True)
    assert slope[0] == pytest.approx(45.0, abs=0.5) and aspect[0] == pytest.approx(270.0)


def test_a_triangle_with_no_area_in_plan_is_vertical_not_nan():
    # Collinear in x, y (a sliver of the exact partition) but not in z: facing east or west.
    vertices = np.array([[0, 0, 0], [1, 1, 0], [2, 2, 5], [0, 0, 0], [1e-300, 0, 0], [0, 1, 0]], dtype=float)
    with np.errstate(all="raise"):
        slope, aspect = slope_aspect(vertices, np.array([[0, 1, 2], [3, 4, 5]]))
    assert slope[0] == 90.0 and np.isfinite(aspect[0]) and aspect[0] % 180.0 == pytest.approx(135.0)
    assert slope[1] == 0.0 and np.isnan(aspect[1])


def test_constant_dem_needs_only_its_hull():
    grid = grid_from_array(np.full((50, 70), 12.5), GEOTRANSFORM)
    tin = simplify_grid(grid, 0.1)
    assert len(tin.vertices) == 4 and len(tin.triangles) == 2 and tin.max_error == 0


def test_fitting_large_triangles_keeps_the_tolerance_with_fewer_vertices():
    """Large triangles whose sparse samples the fit can still reach are scanned in full and
    fitted instead of split: within ε (independent evaluator), and fewer vertices here."""
    z = fractal_terrain(513, seed=4)
    valid = np.ones(z.shape, dtype=bool)
    tolerance = 0.03 * float(np.ptp(z))
    counts = []
    for fit_large_triangles in (False, True):
        refinement = greedy_refinement(
            z, valid, tolerance, fit_elevations=True, fit_large_triangles=fit_large_triangles
        )
        evaluation = evaluate_tin(z, valid, refinement.cols, refinement.rows, refinement.vertex_z, refinement.triangles)
        assert refinement.converged and evaluation.max_error <= tolerance and evaluation.n_uncovered == 0
        counts.append(len(refinement.cols))
    assert counts[1] < counts[0]


@pytest.mark.parametrize("tolerance", [0.1, 0.5])
def test_decimation_collapses_vertices_along_roof_ridges(tolerance):
    """On gabled roofs the Delaunay re-triangulation of a hole cuts across the ridge, and a fan
    from a ridge neighbour (a collapse along the ridge) keeps it: *smallest* then needs under a
    third of *optimized*'s vertices here (about half with the Delaunay holes alone), within ε by
    the independent check."""
    grid = grid_from_array(synthetic_city(96, seed=1), GEOTRANSFORM)
    counts = {}
    for method in ("optimized", "smallest"):
        tin = simplify_grid(grid, tolerance, method=method)
        assert_within(grid, tin, tolerance)
        counts[method] = len(tin.vertices)
    assert counts["smallest"] < counts["optimized"] / 3
