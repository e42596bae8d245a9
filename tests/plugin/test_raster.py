"""Raster layers to core grids: the nodata, scale and offset QGIS uses are honoured."""

import numpy as np
import pytest

from dem_simplifier.core.sampling import read_dem
from dem_simplifier.plugin import raster

from sample_dems import TIDAL_MARSH


def layer_of(path):
    from qgis.core import QgsRasterLayer

    layer = QgsRasterLayer(str(path), path.stem, "gdal")
    assert layer.isValid()
    return layer


def test_gdal_layer_matches_core_reader(tidal_marsh_layer):
    grid = raster.dem_grid(tidal_marsh_layer, 1)

    expected = read_dem(TIDAL_MARSH)
    assert grid.geotransform == expected.geotransform
    np.testing.assert_array_equal(grid.valid, expected.valid)
    np.testing.assert_array_equal(grid.z[grid.valid], expected.z[expected.valid])


def test_provider_block_matches_gdal(tidal_marsh_layer):
    values, geotransform = raster._read_with_provider(tidal_marsh_layer, 1)

    gdal_values, gdal_geotransform = raster._read_with_gdal(tidal_marsh_layer.source(), 1)
    np.testing.assert_array_equal(values, gdal_values)
    assert geotransform == pytest.approx(gdal_geotransform)


def test_user_nodata_ranges_are_masked(qgis_app, make_geotiff):
    from qgis.core import QgsRasterRange

    layer = layer_of(make_geotiff("ramp.tif", np.arange(20.0).reshape(4, 5), nodata=0.0))
    user_nodata = [QgsRasterRange(5.0, 7.0), QgsRasterRange(18.0, 19.0, QgsRasterRange.BoundsType.IncludeMin)]
    layer.dataProvider().setUserNoDataValue(1, user_nodata)

    grid = raster.dem_grid(layer, 1)

    expected_invalid = {0.0, 5.0, 6.0, 7.0, 18.0}
    assert {float(v) for v in np.arange(20.0)[~grid.valid.ravel()]} == expected_invalid


def test_source_nodata_can_be_switched_off(qgis_app, make_geotiff):
    layer = layer_of(make_geotiff("ramp.tif", np.arange(20.0).reshape(4, 5), nodata=0.0))
    layer.dataProvider().setUseSourceNoDataValue(1, False)

    assert raster.dem_grid(layer, 1).valid.all()


def test_band_scale_and_offset_are_applied(qgis_app, make_geotiff):
    values = np.arange(20.0).reshape(4, 5)
    layer = layer_of(make_geotiff("scaled.tif", values, nodata=0.0, scale=0.5, offset=100.0))

    grid = raster.dem_grid(layer, 1)

    assert not grid.valid[0, 0]
    np.testing.assert_array_equal(grid.z[grid.valid], values[values != 0] * 0.5 + 100.0)
