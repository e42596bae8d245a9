"""demsimplifier:sampledem through processing.run."""

import numpy as np
import pytest
from osgeo import gdal

from sample_dems import FRONT_RANGE, TIDAL_MARSH

ALGORITHM = "demsimplifier:sampledem"


def sample(run, dem, output, stride=1):
    return run(ALGORITHM, {"INPUT": str(dem), "BAND": 1, "STRIDE": stride, "OUTPUT": str(output)})


def read_band(path):
    """Values, nodata value and geotransform of band 1 of ``path``."""
    dataset = gdal.Open(str(path))  # keep it referenced while its band is used
    band = dataset.GetRasterBand(1)
    return band.ReadAsArray(), band.GetNoDataValue(), dataset.GetGeoTransform()


def test_parameters(provider):
    from qgis.core import QgsApplication

    algorithm = QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)
    assert {p.name(): p.type() for p in algorithm.parameterDefinitions()} == {
        "INPUT": "raster", "BAND": "band", "STRIDE": "number", "OUTPUT": "sink",
    }
    assert algorithm.parameterDefinition("STRIDE").defaultValue() == 1
    assert algorithm.parameterDefinition("STRIDE").minimum() == 1
    assert algorithm.displayName() == "Sample DEM to points"
    assert algorithm.groupId() == "terrain"
    assert not algorithm.icon().isNull()
    assert "Stride" in algorithm.shortHelpString()


def test_points_in_dem_crs(run, tmp_path, front_range_layer):
    from qgis.core import QgsVectorLayer

    from dem_simplifier.plugin.compat import WKB_POINT_Z

    points = QgsVectorLayer(sample(run, FRONT_RANGE, tmp_path / "samples.gpkg")["OUTPUT"])

    assert points.wkbType() == WKB_POINT_Z
    assert points.crs() == front_range_layer.crs()
    assert points.featureCount() == 144 * 240


def test_one_point_per_valid_cell(run, tmp_path):
    from qgis.core import QgsVectorLayer

    points = QgsVectorLayer(sample(run, TIDAL_MARSH, tmp_path / "samples.gpkg")["OUTPUT"])

    values, nodata, (x0, dx, _, y0, _, dy) = read_band(TIDAL_MARSH)
    valid = values != nodata
    assert points.featureCount() == np.count_nonzero(valid) == 452 * 300 - 35152
    assert points.fields().names() == ["fid", "z", "row", "col"]
    for feature in points.getFeatures():
        point = feature.geometry().constGet()
        row, col = feature["row"], feature["col"]
        assert valid[row, col]
        assert point.z() == feature["z"] == pytest.approx(values[row, col])
        assert (point.x(), point.y()) == (x0 + (col + 0.5) * dx, y0 + (row + 0.5) * dy)


def test_stride_keeps_rows_and_columns_multiple_of_it(run, tmp_path):
    from qgis.core import QgsVectorLayer

    points = QgsVectorLayer(sample(run, TIDAL_MARSH, tmp_path / "samples.gpkg", stride=4)["OUTPUT"])

    values, nodata, _ = read_band(TIDAL_MARSH)
    assert points.featureCount() == np.count_nonzero(values[::4, ::4] != nodata)
    assert all(f["row"] % 4 == 0 and f["col"] % 4 == 0 for f in points.getFeatures())


def test_stride_below_one_is_refused(run, tmp_path):
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException, match="STRIDE"):
        sample(run, TIDAL_MARSH, tmp_path / "samples.gpkg", stride=0)
