"""Checks of a TIN against its DEM (a core ``Tin``, or one read back from a file), shared by the ε-TIN tests."""

import numpy as np
import pytest
from scipy import ndimage

from dem_simplifier.core.sampling import read_dem
from dem_simplifier.core.tin.evaluate import evaluate_tin

# The numbers the TIN error report returns (demsimplifier:tinerror, dem-simplifier report), in order.
REPORT_NUMBERS = (
    "MAX_ERROR",
    "RMSE",
    "MEAN_ERROR",
    "P95_ERROR",
    "UNCOVERED_CELLS",
    "OVERLAP_CELLS",
    "NON_TRIANGLES",
    "VERTEX_COUNT",
    "TRIANGLE_COUNT",
    "COMPRESSION",
)


def relief(grid):
    return float(np.ptp(grid.z[grid.valid]))


def coverable_by_brute_force(valid, nodata_mode, outline_tolerance=1):
    """The cells a triangle may cover, by definition: valid, within Chebyshev distance
    ``outline_tolerance`` of a valid cell, or every cell."""
    if nodata_mode == "fill":
        return np.ones_like(valid)
    if nodata_mode == "holes":
        return valid
    return ndimage.maximum_filter(valid, size=2 * outline_tolerance + 1, mode="constant")


def assert_within(grid, tin, tolerance, outline_tolerance=1):
    """The ε bound, every valid sample covered as the nodata mode demands, nodata centres covered
    only where it allows: re-measured from the returned world coordinates, not from the TIN's own
    bookkeeping."""
    x0, dx, _, y0, _, dy = grid.geotransform
    cols = (tin.vertices[:, 0] - x0) / dx - 0.5
    rows = (tin.vertices[:, 1] - y0) / dy - 0.5
    # Vertices are cell centres: their grid positions are whole numbers, up to rounding.  The
    # error is measured at those whole positions: the rounding of world coordinates (1e-11 cells
    # on geographic grids) would otherwise tilt steep triangles by more than a tiny ε.
    np.testing.assert_allclose(cols, np.rint(cols), atol=1e-6)
    np.testing.assert_allclose(rows, np.rint(rows), atol=1e-6)
    cols, rows = np.rint(cols), np.rint(rows)
    coverable = coverable_by_brute_force(grid.valid, tin.nodata_mode, outline_tolerance)
    result = evaluate_tin(grid.z, grid.valid, cols, rows, tin.vertices[:, 2], tin.triangles, coverable=coverable)
    assert result.max_error <= tolerance
    assert result.n_not_coverable == 0
    # An outline tolerance of 0 is holes mode: lone valid cells can only be vertices.
    if tin.nodata_mode == "holes" or (tin.nodata_mode == "outline" and outline_tolerance == 0):
        assert result.n_uncovered == 0 and result.n_nodata_inside == 0
    else:
        assert result.n_outside_triangles == 0, "a valid cell is inside no triangle"
    assert tin.within_tolerance and tin.max_error == pytest.approx(result.max_error, abs=1e-9)
    np.testing.assert_array_equal(tin.triangle_over_void, result.triangle_n_nodata > 0)
    on_data = grid.valid[tin.vertex_row, tin.vertex_col]
    np.testing.assert_array_equal(tin.sample_z[on_data], grid.z[tin.vertex_row, tin.vertex_col][on_data])
    assert np.isnan(tin.sample_z[~on_data]).all()
    if tin.method == "greedy":
        np.testing.assert_array_equal(tin.vertices[on_data, 2], tin.sample_z[on_data])


def measure_tin(dem, corners, rows, coverable=None):
    """Error of a read-back TIN at every valid cell of ``dem``, with core's independent evaluator."""
    grid = read_dem(dem)
    x0, dx, _, y0, _, dy = grid.geotransform
    triangles = np.array([[row["v1"], row["v2"], row["v3"]] for row in rows])
    vertices = np.zeros((triangles.max() + 1, 3))
    vertices[triangles.ravel()] = corners.reshape(-1, 3)
    cols = (vertices[:, 0] - x0) / dx - 0.5
    grid_rows = (vertices[:, 1] - y0) / dy - 0.5
    # Every vertex is a cell centre: snap away the rounding of the world coordinates.
    assert np.abs(cols - np.rint(cols)).max() < 1e-6 and np.abs(grid_rows - np.rint(grid_rows)).max() < 1e-6
    return evaluate_tin(
        grid.z, grid.valid, np.rint(cols), np.rint(grid_rows), vertices[:, 2], triangles, coverable=coverable
    )
