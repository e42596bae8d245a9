import numpy as np
import pytest

from dem_simplifier.core.tin.scan import SHORT_ROW, doubled_areas, reduced_rows, row_spans, triangle_cells


def brute_force_cells(x, y):
    """Lattice points inside or on a triangle, by exact orientation tests over its bounding box."""
    cells = set()
    sign = np.sign((x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]))
    for row in range(min(y), max(y) + 1):
        for col in range(min(x), max(x) + 1):
            if all(
                sign * ((x[j] - x[i]) * (row - y[i]) - (y[j] - y[i]) * (col - x[i])) >= 0
                for i, j in ((0, 1), (1, 2), (2, 0))
            ):
                cells.add((row, col))
    return cells


@pytest.mark.parametrize("seed", range(3))
def test_row_spans_cover_exactly_the_lattice_points_of_each_triangle(seed):
    rng = np.random.default_rng(seed)
    cols = rng.integers(0, 30, 90)
    rows = rng.integers(0, 30, 90)
    triangles = np.arange(90).reshape(30, 3)
    # Axis-aligned and sliver triangles have many points exactly on edges.
    cols[:3], rows[:3] = [0, 20, 0], [0, 0, 20]
    cols[3:6], rows[3:6] = [0, 29, 15], [5, 6, 6]
    triangles = triangles[doubled_areas(cols, rows, triangles) != 0]
    triangle, row, lo, hi = row_spans(cols, rows, triangles)
    assert (np.diff(triangle) >= 0).all() and (hi >= lo).all()
    for t, (a, b, c) in enumerate(triangles):
        mine = {
            (r, col)
            for r, first, last in zip(row[triangle == t], lo[triangle == t], hi[triangle == t])
            for col in range(first, last + 1)
        }
        assert mine == brute_force_cells(cols[[a, b, c]], rows[[a, b, c]])


def test_doubled_area_sign_follows_orientation():
    cols, rows = np.array([0, 4, 0]), np.array([0, 0, 3])
    assert doubled_areas(cols, rows, np.array([[0, 1, 2], [0, 2, 1]])).tolist() == [12, -12]


@pytest.mark.parametrize("step", [2, 3, 8])
def test_row_step_keeps_exactly_the_rows_that_are_multiples_of_it(step):
    rng = np.random.default_rng(step)
    cols, rows = rng.integers(0, 60, 300), rng.integers(0, 60, 300)
    triangles = np.arange(300).reshape(100, 3)
    triangles = triangles[doubled_areas(cols, rows, triangles) != 0]
    every = row_spans(cols, rows, triangles)
    kept = every[1] % step == 0
    for got, expected in zip(row_spans(cols, rows, triangles, row_step=step), every):
        np.testing.assert_array_equal(got, expected[kept])


@pytest.mark.parametrize("seed", range(3))
def test_triangle_cells_list_every_lattice_point_once_tiny_triangles_included(seed):
    rng = np.random.default_rng(seed)
    cols, rows = rng.integers(0, 12, 600), rng.integers(0, 12, 600)
    triangles = np.arange(600).reshape(200, 3)
    # Triangles of doubled area 1 and 2 (with and without an edge midpoint), in both orientations.
    cols[:12], rows[:12] = [0, 1, 0, 0, 0, 1, 0, 2, 0, 3, 5, 4], [0, 0, 1, 0, 1, 0, 0, 0, 1, 3, 4, 5]
    triangles = triangles[doubled_areas(cols, rows, triangles) != 0]
    assert {1, 2} <= set(np.abs(doubled_areas(cols, rows, triangles)).tolist())
    triangle, col, row = triangle_cells(cols, rows, triangles)
    assert (np.diff(triangle) >= 0).all()
    for t, corners in enumerate(triangles):
        mine = list(zip(row[triangle == t].tolist(), col[triangle == t].tolist()))
        assert len(mine) == len(set(mine))
        assert set(mine) == brute_force_cells(cols[corners], rows[corners])


@pytest.mark.parametrize("width", [0, 1, 3, SHORT_ROW, SHORT_ROW + 1, 40])
def test_reduced_rows_match_numpy_reductions_of_the_last_axis(width):
    rng = np.random.default_rng(width)
    values = rng.integers(-5, 5, size=(7, 3, width))
    flags = values > 2
    for ufunc, array in ((np.maximum, values), (np.minimum, values), (np.logical_or, flags), (np.logical_and, flags)):
        if width == 0 and ufunc in (np.maximum, np.minimum):
            continue  # no identity: numpy refuses too
        expected = ufunc.reduce(array, axis=-1)
        got = reduced_rows(ufunc, array)
        assert got.dtype == expected.dtype and np.array_equal(got, expected)
