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
        "INPUT": "raster",
        "BAND": "band",
        "STRIDE": "number",
        "OUTPUT": "sink",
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


def test_stride_keeps_its_lattice_and_spans_the_valid_extent(run, tmp_path):
    """With a stride the samples used to stop up to stride - 1 cells short of the DEM's last row
    and column (the partition model's TIN did): the lattice of the stride is kept, and so are the
    first and last valid rows and columns and the outermost valid cells of every kept line."""
    from qgis.core import QgsVectorLayer

    stride = 8
    points = QgsVectorLayer(sample(run, TIDAL_MARSH, tmp_path / "samples.gpkg", stride=stride)["OUTPUT"])

    values, nodata, (x0, dx, _, y0, _, dy) = read_band(TIDAL_MARSH)
    valid = values != nodata
    kept = {(f["row"], f["col"]) for f in points.getFeatures()}
    assert points.featureCount() == len(kept) < np.count_nonzero(valid) / 10
    assert all(valid[cell] for cell in kept)
    lattice = np.zeros_like(valid)
    lattice[::stride, ::stride] = valid[::stride, ::stride]
    assert set(zip(*(a.tolist() for a in np.nonzero(lattice)))) <= kept
    rows, cols = np.nonzero(valid)
    kept_rows, kept_cols = (np.array(a) for a in zip(*kept))
    assert (kept_rows.min(), kept_rows.max(), kept_cols.min(), kept_cols.max()) == (
        rows.min(),
        rows.max(),
        cols.min(),
        cols.max(),
    )
    assert rows.max() % stride or cols.max() % stride  # where the lattice alone fell short
    extent = points.extent()
    assert (extent.xMinimum(), extent.xMaximum()) == (x0 + (cols.min() + 0.5) * dx, x0 + (cols.max() + 0.5) * dx)
    assert (extent.yMaximum(), extent.yMinimum()) == (y0 + (rows.min() + 0.5) * dy, y0 + (rows.max() + 0.5) * dy)


def test_stride_below_one_is_refused(run, tmp_path):
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException, match="STRIDE"):
        sample(run, TIDAL_MARSH, tmp_path / "samples.gpkg", stride=0)


def test_a_tin_of_strided_samples_spans_the_dem(run, tmp_path):
    """The partition model's chain, sampledem then simplifypoints: its TIN stopped about
    stride - 1 cells short of the DEM's right and bottom edges; it now reaches its outer cell centres."""
    from qgis.core import QgsVectorLayer

    samples = sample(run, FRONT_RANGE, tmp_path / "samples.gpkg", stride=7)["OUTPUT"]
    tin = run(
        "demsimplifier:simplifypoints", {"INPUT": samples, "TOLERANCE": 20.0, "OUTPUT": str(tmp_path / "tin.gpkg")}
    )

    values, _, (x0, dx, _, y0, _, dy) = read_band(FRONT_RANGE)
    rows, cols = values.shape
    assert (rows - 1) % 7 and (cols - 1) % 7  # the lattice alone misses the last row and column
    extent = QgsVectorLayer(tin["OUTPUT"]).extent()
    assert extent.xMinimum() == pytest.approx(x0 + 0.5 * dx, abs=1e-9 * abs(dx))
    assert extent.xMaximum() == pytest.approx(x0 + (cols - 0.5) * dx, abs=1e-9 * abs(dx))
    assert extent.yMaximum() == pytest.approx(y0 + 0.5 * dy, abs=1e-9 * abs(dy))
    assert extent.yMinimum() == pytest.approx(y0 + (rows - 0.5) * dy, abs=1e-9 * abs(dy))
