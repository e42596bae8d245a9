"""demsimplifier:realisticprofile through processing.run and qgis_process."""

import json

import numpy as np
import pytest
from osgeo import ogr, osr
from sample_dems import FRONT_RANGE

from dem_simplifier.core.sampling import cell_centres, read_dem

ALGORITHM = "demsimplifier:realisticprofile"


@pytest.fixture
def lines(tmp_path):
    """Two lines across the Front Range DEM (EPSG:4326), one of two parts."""
    grid = read_dem(FRONT_RANGE)
    (x0, x1), (y0, y1) = cell_centres(
        grid.geotransform, np.array([3, grid.shape[0] - 4]), np.array([3, grid.shape[1] - 4])
    )
    path = tmp_path / "lines.gpkg"
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(4326)
    srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    layer = dataset.CreateLayer("lines", srs, ogr.wkbMultiLineString)
    layer.CreateField(ogr.FieldDefn("name", ogr.OFTString))
    for name, wkt in (
        ("diagonal", f"MULTILINESTRING (({x0} {y0}, {x1} {y1}))"),
        ("two parts", f"MULTILINESTRING (({x0} {y1}, {x1} {y1}), ({x0} {y0}, {x0} {y1}))"),
    ):
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetField("name", name)
        feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        layer.CreateFeature(feature)
    dataset = None
    return path


def profiles(path):
    dataset = ogr.Open(str(path))
    rows = []
    for feature in dataset.GetLayer(0):
        geometry = feature.GetGeometryRef()
        rows.append((feature.items(), np.array(geometry.GetPoints())))
    return rows


@pytest.mark.parametrize("spacing", [0.0, 500.0])
def test_profiles_stay_within_uncertainty_and_are_no_worse(run, tmp_path, lines, spacing):
    output = tmp_path / "profiles.gpkg"
    results = run(
        ALGORITHM,
        {
            "LINES": str(lines),
            "INPUT": str(FRONT_RANGE),
            "BAND": 1,
            "UNCERTAINTY": 10.0,
            "SPACING": spacing,
            "OUTPUT": str(output),
        },
    )
    grid = read_dem(FRONT_RANGE)
    x0, dx, _, y0, _, dy = grid.geotransform
    rows = profiles(output)
    assert results["PROFILE_COUNT"] == len(rows) == 3
    for attributes, points in rows:
        col = np.floor((points[:, 0] - x0) / dx).astype(int)
        row = np.floor((points[:, 1] - y0) / dy).astype(int)
        assert np.all(np.abs(points[:, 2] - grid.z[row, col]) <= 10.0 + 1e-9)
        assert attributes["n_vertices"] == len(points)
        assert attributes["extrema_after"] <= attributes["extrema_before"]
        assert attributes["length_after"] <= attributes["length_before"]
        assert attributes["max_slope_after"] <= attributes["max_slope_before"]
        assert attributes["name"] in ("diagonal", "two parts")
    if spacing == 0.0:  # a vertex in every cell crossed: the diagonal crosses more cells than rows
        assert len(rows[0][1]) > grid.shape[0]


def test_qgis_process_json(qgis_process, tmp_path, lines):
    output = tmp_path / "profiles.gpkg"
    completed = qgis_process(
        ALGORITHM, f"LINES={lines}", f"INPUT={FRONT_RANGE}", "BAND=1", "UNCERTAINTY=5", f"OUTPUT={output}"
    )
    assert completed.returncode == 0, completed.stderr
    assert json.loads(completed.stdout)["results"]["PROFILE_COUNT"] == 3


def test_a_spacing_too_small_for_memory_is_refused_with_the_smallest_that_works(run, tmp_path, lines):
    from qgis.core import QgsProcessingException

    output = tmp_path / "profiles.gpkg"
    with pytest.raises(
        QgsProcessingException,
        match=r"A spacing of 1e-06 puts [\d,]+ vertices on a line .* use a "
        r"spacing of at least [\d.e+-]+, or 0 for a vertex in every cell",
    ):
        run(
            ALGORITHM,
            {
                "LINES": str(lines),
                "INPUT": str(FRONT_RANGE),
                "BAND": 1,
                "UNCERTAINTY": 10.0,
                "SPACING": 1e-6,
                "OUTPUT": str(output),
            },
        )
    assert not output.exists()
