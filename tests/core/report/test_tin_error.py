import numpy as np
import pytest
from terrain import GEOTRANSFORM, fractal_terrain
from tin_checks import REPORT_NUMBERS

from dem_simplifier.core.report import measurable_tin, measure_tin, tin_from_corners
from dem_simplifier.core.report.tin_error import check_single_valued
from dem_simplifier.core.sampling import cell_centres, grid_from_array
from dem_simplifier.core.tin.grid_tin import simplify_grid

TOLERANCE = 5.0


@pytest.fixture(scope="module")
def grid():
    return grid_from_array(fractal_terrain(65, seed=3, relief=200.0), GEOTRANSFORM)


@pytest.fixture(scope="module")
def tin(grid):
    return simplify_grid(grid, TOLERANCE)


def test_agrees_with_the_simplifier_on_its_own_tin(grid, tin):
    measured = measure_tin(grid, tin.vertices, tin.triangles)

    assert measured.max_error == pytest.approx(tin.max_error, rel=1e-9)
    assert measured.n_uncovered == 0 and measured.n_overlap == 0
    assert measured.n_valid == measured.n_covered == grid.valid.sum()
    assert measured.vertex_count == len(tin.vertices) and measured.triangle_count == len(tin.triangles)
    assert measured.compression == pytest.approx(grid.valid.sum() / len(tin.vertices))
    magnitude = np.abs(measured.error[grid.valid])
    assert measured.rmse == pytest.approx(np.sqrt(np.mean(magnitude**2)))
    assert measured.p95_error == pytest.approx(np.percentile(magnitude, 95))
    assert measured.p95_error <= measured.max_error <= TOLERANCE
    np.testing.assert_allclose(measured.surface - grid.z, measured.error, atol=1e-9)


def test_locates_a_vertex_moved_up_by_twice_the_tolerance(grid, tin):
    # An interior vertex: its cell is shared by no other vertex, and the TIN at its cell centre
    # is the vertex's elevation (fitted, so not always the cell's).
    vertex = int(np.argmin(np.abs(tin.vertex_row - 32) + np.abs(tin.vertex_col - 32)))
    moved = tin.vertices.copy()
    moved[vertex, 2] += 2 * TOLERANCE

    measured = measure_tin(grid, moved, tin.triangles)

    row, col = tin.vertex_row[vertex], tin.vertex_col[vertex]
    change = measured.error - measure_tin(grid, tin.vertices, tin.triangles).error
    assert change[row, col] == pytest.approx(2 * TOLERANCE)
    assert measured.max_error > TOLERANCE
    assert np.unravel_index(np.argmax(change), grid.shape) == (row, col)
    assert change.max() == pytest.approx(2 * TOLERANCE)


def test_counts_the_cells_a_missing_triangle_leaves_uncovered(grid, tin):
    # The largest triangle inside the TIN: each of its edges is another triangle's too.
    edges = np.sort(tin.triangles[:, [[0, 1], [1, 2], [2, 0]]], axis=2).reshape(-1, 2)
    _, where, uses = np.unique(edges, axis=0, return_inverse=True, return_counts=True)
    inner = (uses[where.reshape(-1, 3)] == 2).all(axis=1)
    largest = int(np.argmax(np.where(inner, tin.triangle_n_samples, -1)))
    measured = measure_tin(grid, tin.vertices, np.delete(tin.triangles, largest, axis=0))

    # The cells strictly inside the removed triangle are the uncovered ones (its vertices and
    # edge cells belong to its neighbours too).
    corners = tin.vertices[tin.triangles[largest]]
    rows, cols = np.mgrid[0 : grid.shape[0], 0 : grid.shape[1]]
    x, y = cell_centres(grid.geotransform, rows, cols)
    strictly_inside = np.ones(grid.shape, bool)
    for i in range(3):
        a, b = corners[i], corners[(i + 1) % 3]
        side = (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
        (ux, uy), (vx, vy) = corners[1, :2] - corners[0, :2], corners[2, :2] - corners[0, :2]
        orientation = np.sign(ux * vy - uy * vx)
        strictly_inside &= side * orientation > 1e-9 * np.abs(side).max()
    assert measured.n_uncovered == strictly_inside.sum() > 0
    assert np.isnan(measured.error[strictly_inside]).all()


def test_flags_overlapping_triangles_that_disagree_only(grid, tin):
    duplicate = np.vstack([tin.triangles, tin.triangles[:5]])
    assert measure_tin(grid, tin.vertices, duplicate).n_overlap == 0, "identical triangles agree"

    raised = np.vstack([tin.vertices, tin.vertices[tin.triangles[0]] + [0.0, 0.0, 50.0]])
    overlapping = np.vstack([tin.triangles, [len(tin.vertices), len(tin.vertices) + 1, len(tin.vertices) + 2]])
    measured = measure_tin(grid, raised, overlapping)
    assert measured.n_overlap == tin.triangle_n_samples[0]
    assert measured.max_error >= 50.0 - TOLERANCE, "the larger deviation is reported"


def test_measures_a_tin_whose_vertices_are_not_cell_centres():
    rows, cols = np.mgrid[0:20, 0:30]
    grid = grid_from_array(3.0 * cols - 2.0 * rows + 100.0, (0.0, 1.0, 0.0, 20.0, 0.0, -1.0))
    # A plane TIN over a plane DEM, its corners outside the grid: exact everywhere it covers.
    x = np.array([-3.0, 33.0, 33.0, -3.0])
    y = np.array([23.0, 23.0, -3.0, -3.0])
    plane = 3.0 * (x - 0.5) - 2.0 * (20.0 - y - 0.5) + 100.0
    measured = measure_tin(grid, np.column_stack([x, y, plane]), [[0, 1, 2], [0, 2, 3]])
    assert measured.n_uncovered == 0
    assert measured.max_error == pytest.approx(0.0, abs=1e-9)


def test_tin_from_corners_merges_shared_corners_and_drops_flat_triangles():
    corners = [
        [[0, 0, 1], [1, 0, 2], [0, 1, 3]],
        [[1, 0, 2], [1, 1, 4], [0, 1, 3]],
        [[0, 0, 1], [1, 1, 4], [2, 2, 5]],  # collinear in x, y
    ]
    vertices, triangles, n_degenerate = tin_from_corners(corners)
    assert len(vertices) == 5 and n_degenerate == 1
    np.testing.assert_array_equal(vertices[triangles], np.asarray(corners[:2], dtype=float))
    with pytest.raises(ValueError, match="not a finite number"):
        tin_from_corners([[[0, 0, np.nan], [1, 0, 2], [0, 1, 3]]])


def test_a_measurable_tin_counts_its_collinear_triangles_and_needs_one_triangle():
    corners = [[[0, 0, 1], [1, 0, 2], [0, 1, 3]], [[0, 0, 1], [1, 1, 4], [2, 2, 5]]]  # the second collinear
    vertices, triangles, n_non_triangles = measurable_tin(corners, 2, "tin.gpkg")
    assert len(triangles) == 1 and n_non_triangles == 3
    np.testing.assert_array_equal(vertices[triangles[0]], np.asarray(corners[0], dtype=float))
    with pytest.raises(ValueError, match="^tin.gpkg holds no triangle: none of its 4 features or parts"):
        measurable_tin(corners[1:], 3, "tin.gpkg")


def test_the_results_are_named_in_the_reports_order(grid, tin):
    measured = measure_tin(grid, tin.vertices, tin.triangles)
    results = measured.named_results(n_non_triangles=4)
    assert tuple(results) == REPORT_NUMBERS
    assert results["NON_TRIANGLES"] == 4 and results["P95_ERROR"] == measured.p95_error
    assert (results["VERTEX_COUNT"], results["COMPRESSION"]) == (measured.vertex_count, measured.compression)


def test_refuses_a_tin_beside_the_dem(grid, tin):
    with pytest.raises(ValueError, match="do not overlap.*same CRS"):
        measure_tin(grid, tin.vertices + [1e6, 0.0, 0.0], tin.triangles)
    with pytest.raises(ValueError, match="no triangle"):
        measure_tin(grid, tin.vertices, np.empty((0, 3), int))


def test_corners_that_disagree_in_z_are_refused():
    corners = np.array([[[0, 0, 1], [1, 0, 1], [0, 1, 1]], [[1, 0, 1], [1, 1, 1], [0, 1, 2]]], dtype=float)
    vertices, _, _ = tin_from_corners(corners)
    with pytest.raises(ValueError, match="^1 points of the TIN carry two or more elevations"):
        check_single_valued(vertices)
    check_single_valued(tin_from_corners(corners[:1])[0])
