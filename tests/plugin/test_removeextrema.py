"""demsimplifier:removeextrema through processing.run and qgis_process."""

import json

import numpy as np
import pytest
from osgeo import gdal
from sample_dems import FRONT_RANGE, TIDAL_MARSH

from dem_simplifier.core.realism.extrema import count_extrema
from dem_simplifier.core.realism.graph import GridGraph
from dem_simplifier.core.sampling import read_dem

ALGORITHM = "demsimplifier:removeextrema"


def band_of(path):
    dataset = gdal.Open(str(path))
    band = dataset.GetRasterBand(1)
    return band.ReadAsArray().astype(np.float64), band.GetNoDataValue(), dataset.GetGeoTransform(), band.DataType


@pytest.mark.parametrize("mode, dem", [(0, TIDAL_MARSH), (1, FRONT_RANGE), (2, FRONT_RANGE)])
def test_every_cell_stays_within_its_uncertainty(run, tmp_path, mode, dem):
    output = tmp_path / "out.tif"
    results = run(
        ALGORITHM,
        {
            "INPUT": str(dem),
            "BAND": 1,
            "UNCERTAINTY": 0.05 if dem == TIDAL_MARSH else 5.0,
            "MODE": mode,
            "OUTPUT": str(output),
        },
    )
    grid = read_dem(dem)
    values, nodata, geotransform, data_type = band_of(output)
    source = gdal.Open(str(dem))
    assert geotransform == source.GetGeoTransform() and data_type == gdal.GDT_Float32
    assert nodata == source.GetRasterBand(1).GetNoDataValue() or (nodata is not None and np.isnan(nodata))
    uncertainty = 0.05 if dem == TIDAL_MARSH else 5.0
    change = np.abs(values - grid.z)[grid.valid]
    assert change.max() <= uncertainty * (1 + 1e-6)
    if not grid.valid.all():
        assert np.all(values[~grid.valid] == nodata)  # nodata stays nodata
    counts = count_extrema(GridGraph(grid.valid, 8), np.where(grid.valid, values, 0), boundary_drains=True)
    assert (results["PITS_AFTER"], results["PEAKS_AFTER"]) == (counts.n_minima, counts.n_maxima)
    assert results["CELLS_CHANGED"] == np.count_nonzero(change)
    if mode in (0, 2):
        assert results["PITS_AFTER"] < results["PITS_BEFORE"]
    if mode in (1, 2):
        assert results["PEAKS_AFTER"] < results["PEAKS_BEFORE"]


def test_an_uncertainty_raster_on_another_grid_is_refused_and_nothing_is_written(run, tmp_path, make_geotiff):
    from qgis.core import QgsProcessingException

    other = make_geotiff("other.tif", np.ones((10, 10)))
    output = tmp_path / "out.tif"
    with pytest.raises(QgsProcessingException, match="resample it onto the DEM's grid"):
        run(ALGORITHM, {"INPUT": str(FRONT_RANGE), "BAND": 1, "UNCERTAINTY_RASTER": str(other), "OUTPUT": str(output)})
    assert not output.exists()


def test_a_per_cell_uncertainty_raster_bounds_each_cell(run, tmp_path, make_geotiff):
    grid = read_dem(FRONT_RANGE)
    dataset = gdal.Open(str(FRONT_RANGE))
    uncertainty = np.where(np.arange(grid.shape[1])[None, :] < grid.shape[1] // 2, 0.0, 8.0) * np.ones(grid.shape)
    path = make_geotiff("u.tif", uncertainty, geotransform=dataset.GetGeoTransform())
    output = tmp_path / "out.tif"
    results = run(
        ALGORITHM, {"INPUT": str(FRONT_RANGE), "BAND": 1, "UNCERTAINTY_RASTER": str(path), "OUTPUT": str(output)}
    )
    values = band_of(output)[0]
    assert np.array_equal(values[:, : grid.shape[1] // 2], grid.z[:, : grid.shape[1] // 2].astype(np.float32))
    assert np.all(np.abs(values - grid.z) <= uncertainty + 1e-3) and results["CELLS_CHANGED"] > 0


def test_qgis_process_json(qgis_process, tmp_path):
    output = tmp_path / "out.tif"
    completed = qgis_process(ALGORITHM, f"INPUT={FRONT_RANGE}", "BAND=1", "UNCERTAINTY=5", "MODE=0", f"OUTPUT={output}")
    assert completed.returncode == 0, completed.stderr
    results = json.loads(completed.stdout)["results"]
    assert results["PITS_AFTER"] < results["PITS_BEFORE"] and output.exists()
