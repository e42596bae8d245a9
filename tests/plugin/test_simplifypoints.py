"""demsimplifier:simplifypoints through processing.run and qgis_process."""

import json

import numpy as np
import pytest
from osgeo import ogr, osr

from dem_simplifier.core.points.evaluate import evaluate_point_tin

ALGORITHM = "demsimplifier:simplifypoints"


def write_points(path, x, y, z, with_z=True, field=True):
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(32613)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    layer = dataset.CreateLayer("points", srs, ogr.wkbPoint25D if with_z else ogr.wkbPoint)
    layer.CreateField(ogr.FieldDefn("elev", ogr.OFTReal))
    for xi, yi, zi in zip(x, y, z):
        feature = ogr.Feature(layer.GetLayerDefn())
        wkt = f"POINT Z ({xi:.17g} {yi:.17g} {zi:.17g})" if with_z else f"POINT ({xi:.17g} {yi:.17g})"
        feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        if field and zi is not None:
            feature.SetField("elev", float(zi))
        layer.CreateFeature(feature)
    dataset = None
    return path


def hills(n, seed=0):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 1000
    return xy[:, 0], xy[:, 1], 50 * np.sin(xy[:, 0] / 200) + 0.02 * xy[:, 1]


def triangles_and_vertices(path):
    dataset = ogr.Open(str(path))  # keep it referenced while its layer is read
    layer = dataset.GetLayer(0)
    triangles = []
    for feature in layer:
        ring = feature.GetGeometryRef().GetGeometryRef(0)
        triangles.append([ring.GetPoint(i) for i in range(3)])
    return np.array(triangles)


def test_parameters(provider):
    from qgis.core import QgsApplication

    algorithm = QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)
    assert {p.name(): p.type() for p in algorithm.parameterDefinitions()} == {
        "INPUT": "source",
        "Z_FIELD": "field",
        "TOLERANCE": "number",
        "METHOD": "enum",
        "FLAT_AREAS": "source",
        "FLAT_Z_FIELD": "field",
        "OUTPUT": "sink",
        "OUTPUT_VERTICES": "sink",
    }
    assert algorithm.groupId() == "partition" and algorithm.group() == "Partition"
    assert {o.name() for o in algorithm.outputDefinitions()} >= {
        "VERTEX_COUNT",
        "PIECE_COUNT",
        "TRIANGLE_COUNT",
        "MAX_ERROR",
        "METHOD_USED",
    }
    assert "PIECE_COUNT" in algorithm.shortHelpString()
    assert "Theorem 6.3" in algorithm.shortHelpString() and "ε only" in algorithm.shortHelpString()


@pytest.mark.parametrize("method, name", [(1, "exact"), (2, "greedy_cover"), (3, "refinement")])
def test_every_method_writes_a_tin_within_tolerance(run, tmp_path, method, name):
    x, y, z = hills(14)
    source = write_points(tmp_path / "points.gpkg", x, y, z)
    results = run(
        ALGORITHM,
        {
            "INPUT": str(source),
            "TOLERANCE": 2.0,
            "METHOD": method,
            "OUTPUT": str(tmp_path / "tin.gpkg"),
            "OUTPUT_VERTICES": str(tmp_path / "vertices.gpkg"),
        },
    )

    assert results["METHOD_USED"] == name
    corners = triangles_and_vertices(results["OUTPUT"])
    assert len(corners) == results["TRIANGLE_COUNT"]
    vertices = corners.reshape(-1, 3)
    check = evaluate_point_tin(x, y, z, vertices, np.arange(len(vertices)).reshape(-1, 3))
    assert check.n_uncovered == 0 and check.max_error <= 2.0
    assert ogr.Open(results["OUTPUT_VERTICES"]).GetLayer(0).GetFeatureCount() == results["VERTEX_COUNT"]
    if name == "refinement":
        assert results["PIECE_COUNT"] == 0
    else:  # the stitched pieces give at most four corners each (Section 1)
        assert 1 <= results["PIECE_COUNT"] and results["VERTEX_COUNT"] <= 4 * results["PIECE_COUNT"] + 4


def test_elevation_field_instead_of_z(run, tmp_path):
    x, y, z = hills(40, 1)
    source = write_points(tmp_path / "points.gpkg", x, y, z, with_z=False)
    results = run(
        ALGORITHM, {"INPUT": str(source), "Z_FIELD": "elev", "TOLERANCE": 1.0, "OUTPUT": str(tmp_path / "tin.gpkg")}
    )

    assert results["METHOD_USED"] == "refinement"
    assert results["MAX_ERROR"] <= 1.0


@pytest.mark.parametrize(
    "case, message",
    [
        ("no_z", "no Z coordinates"),
        ("null", "no numeric elevation"),
        ("collinear", "one line"),
        ("clash", "differ by more than 2ε"),
        ("few", "at least 3 points"),
        ("exact_too_many", "refinement method"),
        ("zero_tolerance", "greater than 0"),
    ],
)
def test_bad_input_names_problem_and_fix(run, tmp_path, case, message):
    from qgis.core import QgsProcessingException

    x, y, z = hills(6, 2)
    parameters = {"TOLERANCE": 1.0, "OUTPUT": str(tmp_path / "tin.gpkg")}
    if case == "no_z":
        source = write_points(tmp_path / "p.gpkg", x, y, z, with_z=False)
    elif case == "null":
        source = write_points(tmp_path / "p.gpkg", x, y, list(z[:-1]) + [None], with_z=False)
        parameters["Z_FIELD"] = "elev"
    elif case == "collinear":
        source = write_points(tmp_path / "p.gpkg", [0, 1, 2, 3], [0, 2, 4, 6], [1, 2, 3, 4])
    elif case == "clash":
        source = write_points(tmp_path / "p.gpkg", [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 9])
    elif case == "few":
        source = write_points(tmp_path / "p.gpkg", [0, 1], [0, 1], [0, 1])
    elif case == "zero_tolerance":
        source = write_points(tmp_path / "p.gpkg", x, y, z)
        parameters["TOLERANCE"] = 0.0
    else:
        source = write_points(tmp_path / "p.gpkg", *hills(30, 3))
        parameters["METHOD"] = 1
    parameters["INPUT"] = str(source)

    with pytest.raises(QgsProcessingException, match=message):
        run(ALGORITHM, parameters)
    assert not (tmp_path / "tin.gpkg").exists()


def test_qgis_process_json(qgis_process, tmp_path):
    source = write_points(tmp_path / "points.gpkg", *hills(12, 4))
    output = tmp_path / "tin.gpkg"
    completed = qgis_process(ALGORITHM, f"INPUT={source}", "TOLERANCE=2", "METHOD=1", f"OUTPUT={output}")

    assert completed.returncode == 0, completed.stderr
    results = json.loads(completed.stdout)["results"]
    assert results["METHOD_USED"] == "exact" and results["MAX_ERROR"] <= 2
    assert ogr.Open(str(output)).GetLayer(0).GetFeatureCount() == results["TRIANGLE_COUNT"]


def test_model_samples_a_dem_and_partitions_the_samples(run, tmp_path):
    from sample_dems import FRONT_RANGE

    results = run(
        "demsimplifier:DEM to partition TIN",
        {
            "DEM": str(FRONT_RANGE),
            "STRIDE": 48,
            "TOLERANCE": 100.0,
            "METHOD": 0,
            "simplify:TIN": str(tmp_path / "tin.gpkg"),
        },
    )

    dataset = ogr.Open(results["simplify:TIN"])
    assert dataset.GetLayer(0).GetFeatureCount() > 0
