"""Raster layers to core grids: the nodata, scale and offset QGIS uses are honoured."""

import os

import numpy as np
import pytest
from osgeo import gdal
from sample_dems import TIDAL_MARSH
from terrain import GEOTRANSFORM, fractal_terrain

from dem_simplifier.core.sampling import read_dem
from dem_simplifier.plugin import raster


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


def truncated_geotiff(tmp_path, crs_wkt=""):
    """A tiled GeoTIFF in the CRS ``crs_wkt`` cut in half: QGIS opens it, its second row of blocks is
    gone.  Laid out as a cloud-optimized GeoTIFF, its header and tags (the CRS among them) come
    before the blocks and survive the cut."""
    path = tmp_path / "truncated.tif"
    whole = gdal.GetDriverByName("MEM").Create("", 513, 513, 1, gdal.GDT_Float32)
    whole.SetGeoTransform(GEOTRANSFORM)
    whole.SetProjection(crs_wkt)
    whole.GetRasterBand(1).WriteArray(fractal_terrain(513, seed=1))
    options = ["BLOCKSIZE=256", "OVERVIEWS=NONE", "COMPRESS=DEFLATE"]
    gdal.GetDriverByName("COG").CreateCopy(str(path), whole, options=options)
    os.truncate(path, os.path.getsize(path) // 2)
    return path


def test_a_truncated_geotiff_is_named_damaged_at_its_block(qgis_app, tmp_path):
    path = truncated_geotiff(tmp_path)
    with pytest.raises(
        ValueError,
        match=rf"cannot read band 1 of {path}: the file is damaged at block 0, 1 "
        r"\(rows 256-511, columns 0-255; GDAL: [^\n]*TIFFFillTile:Read error[^\n]*\); "
        r"replace it by a good copy",
    ):
        raster.dem_grid(layer_of(path), 1)


def test_simplifydem_says_a_truncated_geotiff_is_damaged(run, tmp_path):
    from qgis.core import QgsProcessingException

    path = truncated_geotiff(tmp_path)
    with pytest.raises(QgsProcessingException, match="the file is damaged at block 0, 1"):
        run(
            "demsimplifier:simplifydem",
            {"INPUT": str(path), "BAND": 1, "TOLERANCE": 1.0, "OUTPUT": str(tmp_path / "tin.gpkg")},
        )
    assert not (tmp_path / "tin.gpkg").exists()


def test_a_file_gdal_cannot_read_is_named_as_such(qgis_app, tmp_path, make_geotiff):
    text = tmp_path / "notes.tif"
    text.write_text("not a raster")
    message = raster.unreadable_raster_file(str(text))
    # GDAL's own words between the two differ across versions ("… not recognized as [being in] a
    # supported file format").
    assert message.startswith(f"Not a raster GDAL can read: {text}: `{text}' not recognized as ")
    assert message.endswith("supported file format; choose a raster file (GeoTIFF, VRT, …).")
    # A missing file is QGIS's "not found", and a raster is readable.
    assert raster.unreadable_raster_file(str(tmp_path / "missing.tif")) is None
    assert raster.unreadable_raster_file(str(make_geotiff("dem.tif", np.ones((3, 3))))) is None


@pytest.mark.parametrize(
    "algorithm, output",
    [("simplifydem", "OUTPUT=tin.gpkg"), ("sampledem", "OUTPUT=points.gpkg"), ("removeextrema", "OUTPUT=filled.tif")],
)
def test_qgis_process_names_a_file_that_is_no_raster(qgis_process, tmp_path, algorithm, output):
    text = tmp_path / "notes.tif"
    text.write_text("not a raster")
    name, _, file_name = output.partition("=")
    completed = qgis_process(
        f"demsimplifier:{algorithm}", f"INPUT={text}", "BAND=1", "TOLERANCE=1", f"{name}={tmp_path / file_name}"
    )
    assert completed.returncode != 0
    assert f"Not a raster GDAL can read: {text}" in completed.stdout + completed.stderr
    assert "Traceback" not in completed.stdout + completed.stderr
    assert sorted(path.name for path in tmp_path.iterdir()) == ["notes.tif"]
