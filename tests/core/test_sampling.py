import os

import numpy as np
import pytest
from osgeo import gdal
from sample_dems import SHARED_DEMS
from terrain import GEOTRANSFORM, fractal_terrain
from tile_checks import corrupt_block

from dem_simplifier.core.outputs import write_geotiff
from dem_simplifier.core.sampling import (
    cell_centres,
    centre_cells,
    check_memory,
    estimate_memory_bytes,
    grid_from_array,
    read_dem,
    sample_points,
)


def test_nodata_and_nan_cells_are_invalid():
    band = np.array([[1.0, -9999.0, 3.0], [np.nan, 5.0, 6.0]])
    grid = grid_from_array(band, GEOTRANSFORM, nodata=-9999.0)
    assert grid.valid.tolist() == [[True, False, True], [False, True, True]]
    assert grid.z[grid.valid].tolist() == [1.0, 3.0, 5.0, 6.0]


def test_input_array_is_not_modified_and_grid_is_read_only():
    band = np.array([[1.0, -9999.0], [np.nan, 4.0]])
    before = band.copy()
    grid = grid_from_array(band, GEOTRANSFORM, nodata=-9999.0)
    np.testing.assert_array_equal(band, before)
    with pytest.raises(ValueError):
        grid.z[0, 0] = 0.0


def test_a_band_handed_over_becomes_the_grid_with_the_same_cells():
    band = np.array([[1.0, -9999.0], [np.nan, 4.0]])
    copied = grid_from_array(band.copy(), GEOTRANSFORM, nodata=-9999.0)
    taken = grid_from_array(band, GEOTRANSFORM, nodata=-9999.0, copy=False)
    assert np.shares_memory(taken.z, band)
    np.testing.assert_array_equal(taken.z, copied.z)
    np.testing.assert_array_equal(taken.valid, copied.valid)
    # A read-only buffer, or another dtype, cannot be taken over: it is converted, and left as it was.
    frozen = np.array([[1.0, -9999.0]])
    frozen.setflags(write=False)
    for other in (frozen, np.array([[1, -9999]], dtype=np.int32)):
        before = other.copy()
        grid = grid_from_array(other, GEOTRANSFORM, nodata=-9999.0, copy=False)
        assert grid.z.tolist() == [[1.0, 0.0]] and grid.valid.tolist() == [[True, False]]
        np.testing.assert_array_equal(other, before)


def test_integer_band_nodata_is_compared_in_the_band_type():
    band = np.array([[-32768, 10], [20, 30]], dtype=np.int16)
    grid = grid_from_array(band, GEOTRANSFORM, nodata=-32768.0)
    assert grid.valid.sum() == 3 and grid.z.dtype == np.float64


@pytest.mark.parametrize(
    "geotransform, message",
    [
        ((0.0, 1.0, 0.5, 0.0, 0.0, -1.0), "rotated or sheared"),
        ((0.0, 1.0, 0.0, 0.0, 0.2, -1.0), "rotated or sheared"),
        ((0.0, 0.0, 0.0, 0.0, 0.0, -1.0), "pixel size is zero"),
        ((0.0, 1.0, 0.0), "6 finite numbers"),
    ],
)
def test_unusable_geotransforms_are_refused(geotransform, message):
    with pytest.raises(ValueError, match=message):
        grid_from_array(np.ones((2, 2)), geotransform)


@pytest.mark.parametrize("band", [np.full((3, 3), -9999.0), np.full((2, 2), np.nan)])
def test_raster_without_valid_cells_is_refused(band):
    with pytest.raises(ValueError, match="no valid cell"):
        grid_from_array(band, GEOTRANSFORM, nodata=-9999.0)


@pytest.mark.parametrize("band", [np.ones(4), np.ones((0, 3)), np.ones((2, 2, 2))])
def test_band_must_be_a_non_empty_matrix(band):
    with pytest.raises(ValueError, match="non-empty 2-D"):
        grid_from_array(band, GEOTRANSFORM)


def test_cell_centres_follow_non_square_geotransform():
    x, y = cell_centres(GEOTRANSFORM, np.array([0, 2]), np.array([0, 3]))
    np.testing.assert_allclose(x, [500_015.0, 500_105.0])
    np.testing.assert_allclose(y, [4_199_990.0, 4_199_950.0])


def test_sample_points_lists_valid_cells_row_major_with_stride():
    band = np.arange(20.0).reshape(4, 5)
    band[0, 2] = -9999.0
    grid = grid_from_array(band, GEOTRANSFORM, nodata=-9999.0)
    every = sample_points(grid)
    assert len(every.z) == 19 and every.row.tolist() == sorted(every.row.tolist())
    np.testing.assert_array_equal(every.z, band[every.row, every.col])
    lattice = sample_points(grid, stride=2)
    assert list(zip(lattice.row.tolist(), lattice.col.tolist())) == [(0, 0), (0, 4), (2, 0), (2, 2), (2, 4)]
    strided = sample_points(grid, stride=2, edges=True)
    # Rows 0, 2 and the last, 3; columns 0, 2, 4; (1, 2) is column 2's first valid cell, below the nodata one.
    assert list(zip(strided.row.tolist(), strided.col.tolist())) == [
        (0, 0),
        (0, 4),
        (1, 2),
        (2, 0),
        (2, 2),
        (2, 4),
        (3, 0),
        (3, 2),
        (3, 4),
    ]
    with pytest.raises(ValueError, match="stride"):
        sample_points(grid, stride=0)


def valid_box(valid):
    rows, cols = np.nonzero(valid)
    return rows.min(), rows.max(), cols.min(), cols.max()


@pytest.mark.parametrize("stride", [2, 3, 7, 8, 50])
def test_strided_samples_span_the_valid_cells_of_a_dem_with_nodata_borders(stride):
    """The partition model's TIN stopped up to stride - 1 cells short of the DEM's right and
    bottom edges: the last row and column, and the first ones inside nodata borders, were dropped."""
    band = np.arange(40.0 * 61).reshape(40, 61)
    band[:3] = band[-5:] = band[:, :2] = band[:, -4:] = -9999.0  # nodata borders of 3, 5, 2 and 4 cells
    band[10:20, 2:9] = -9999.0  # a notch in the left edge
    grid = grid_from_array(band, GEOTRANSFORM, nodata=-9999.0)

    samples = sample_points(grid, stride=stride, edges=True)

    assert (samples.row.min(), samples.row.max(), samples.col.min(), samples.col.max()) == valid_box(grid.valid)
    x0, dx, _, y0, _, dy = GEOTRANSFORM
    centres_x, centres_y = x0 + (np.nonzero(grid.valid)[1] + 0.5) * dx, y0 + (np.nonzero(grid.valid)[0] + 0.5) * dy
    assert (samples.x.min(), samples.x.max()) == (centres_x.min(), centres_x.max())
    assert (samples.y.min(), samples.y.max()) == (centres_y.min(), centres_y.max())
    assert grid.valid[samples.row, samples.col].all()
    np.testing.assert_array_equal(samples.z, band[samples.row, samples.col])
    order = samples.row * 61 + samples.col
    assert np.all(np.diff(order) > 0)  # row-major, no cell twice
    # The lattice of the stride is kept, and the strided set is much smaller than every cell.
    lattice = np.zeros_like(grid.valid)
    lattice[::stride, ::stride] = grid.valid[::stride, ::stride]
    assert set(zip(*np.nonzero(lattice))) <= set(zip(samples.row.tolist(), samples.col.tolist()))
    # Every line row's outermost valid cells are kept, so the notch's edge is followed.
    for row in range(0, 40, stride):
        cols = np.flatnonzero(grid.valid[row])
        if len(cols):
            assert {cols[0], cols[-1]} <= set(samples.col[samples.row == row].tolist())


def test_strided_samples_of_a_full_dem_include_its_last_row_and_column():
    grid = grid_from_array(np.zeros((10, 17)), GEOTRANSFORM)
    samples = sample_points(grid, stride=4, edges=True)
    assert sorted(set(samples.row.tolist())) == [0, 4, 8, 9]
    assert sorted(set(samples.col.tolist())) == [0, 4, 8, 12, 16]
    assert len(samples.z) == 4 * 5


def test_read_dem_respects_band_and_nodata(tmp_path):
    path = tmp_path / "two_bands.tif"
    dataset = gdal.GetDriverByName("GTiff").Create(str(path), 3, 2, 2, gdal.GDT_Float32)
    dataset.SetGeoTransform(GEOTRANSFORM)
    for index, value in ((1, 10.0), (2, 20.0)):
        band = dataset.GetRasterBand(index)
        band.WriteArray(np.array([[value, value, -1.0], [value, value, value]], dtype=np.float32))
        band.SetNoDataValue(-1.0)
    dataset = None
    grid = read_dem(path, band=2)
    assert grid.valid.sum() == 5 and set(grid.z[grid.valid]) == {20.0}
    assert grid.geotransform == GEOTRANSFORM
    with pytest.raises(ValueError, match="band 3 does not exist"):
        read_dem(path, band=3)


@pytest.mark.parametrize("exceptions", [False, True], ids=["GDAL errors as codes", "GDAL exceptions"])
def test_read_dem_reports_an_unreadable_file_and_keeps_gdal_exception_mode(tmp_path, exceptions):
    was_using_exceptions = gdal.GetUseExceptions()
    (gdal.UseExceptions if exceptions else gdal.DontUseExceptions)()
    try:
        (tmp_path / "not_a_raster.tif").write_text("plain text")
        for path in (tmp_path / "missing.tif", tmp_path / "not_a_raster.tif"):
            with pytest.raises(ValueError, match=f"not a raster GDAL can read: {path}: ."):
                read_dem(path)
            assert gdal.GetUseExceptions() == exceptions
    finally:
        (gdal.UseExceptions if was_using_exceptions else gdal.DontUseExceptions)()


def damage(path, how):
    """Spoil the tiled GeoTIFF at ``path``: garbage in its block 1, 0, or the file cut in half."""
    if how == "corrupt":
        corrupt_block(path, (1, 0))
    else:
        os.truncate(path, os.path.getsize(path) // 2)


# The driver's words come first on GDAL 3.6, after the generic ones on GDAL >= 3.9.
@pytest.mark.parametrize(
    "how, block",
    [
        ("corrupt", r"block 1, 0 \(rows 0-255, columns 256-511; GDAL: [^\n]*ZIPDecode"),
        ("truncated", r"block 0, 1 \(rows 256-511, columns 0-255; GDAL: [^\n]*TIFFFillTile:Read error"),
    ],
)
def test_read_dem_names_the_damaged_block(tmp_path, how, block):
    path = tmp_path / "dem.tif"
    write_geotiff(path, fractal_terrain(513, seed=1), GEOTRANSFORM)  # blocks of 256 x 256
    damage(path, how)
    with pytest.raises(ValueError, match=f"cannot read band 1 of {path}: the file is damaged at {block}.*good copy"):
        read_dem(path)


@pytest.mark.skipif(not SHARED_DEMS.is_dir(), reason="../shared/data/dems is not beside the checkout")
def test_read_dem_masks_the_voids_of_a_real_dem():
    grid = read_dem(SHARED_DEMS / "rterra_elev_luxembourg.tif")
    assert grid.shape == (90, 95)
    assert np.count_nonzero(~grid.valid) == 3942


def test_memory_check_refuses_rasters_that_cannot_fit():
    assert estimate_memory_bytes(1000, 1000) < estimate_memory_bytes(2000, 1000)
    check_memory(100, 100)
    with pytest.raises(ValueError, match="clip it to a smaller extent or resample it"):
        check_memory(10**6, 10**6)


def test_centre_cells_inverts_cell_centres_and_refuses_other_points():
    grid = grid_from_array(np.zeros((4, 5)), GEOTRANSFORM)
    rows, cols = np.array([0, 3, 2]), np.array([4, 0, 1])
    x, y = cell_centres(GEOTRANSFORM, rows, cols)
    found_cols, found_rows = centre_cells(grid, x, y)
    assert found_cols.tolist() == cols.tolist() and found_rows.tolist() == rows.tolist()
    with pytest.raises(ValueError, match="^2 points are not cell centres"):
        centre_cells(grid, x + np.array([0.0, 0.25 * GEOTRANSFORM[1], 5 * GEOTRANSFORM[1]]), y)
