"""demsimplifier:bichromaticpartition through processing.run and qgis_process."""

import json

import numpy as np
import pytest
from osgeo import ogr, osr

from dem_simplifier.core.partition.decision_tree import DecisionTree

ALGORITHM = "demsimplifier:bichromaticpartition"


def write_coloured(path, xy, blue):
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(32613)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    layer = dataset.CreateLayer("points", srs, ogr.wkbPoint)
    layer.CreateField(ogr.FieldDefn("colour", ogr.OFTString))
    for (x, y), is_blue in zip(xy, blue):
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(f"POINT ({x:.17g} {y:.17g})"))
        feature.SetField("colour", "blue" if is_blue else "red")
        layer.CreateFeature(feature)
    dataset = None
    return path


def polygons(path):
    dataset = ogr.Open(str(path))  # keep it referenced while its layer is read
    return [feature.GetGeometryRef().Clone() for feature in dataset.GetLayer(0)]


def coloured_points(seed=0, n=20):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 100
    return xy, np.arange(n) % 2 == 0


def test_parameters(provider):
    from qgis.core import QgsApplication

    algorithm = QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)
    assert {p.name(): p.type() for p in algorithm.parameterDefinitions()} == {
        "INPUT": "source",
        "BLUE_EXPRESSION": "expression",
        "METHOD": "enum",
        "OUTPUT": "sink",
        "OUTPUT_TREE": "fileDestination",
    }
    assert algorithm.group() == "Partition"
    assert "Theorem 6.4" in algorithm.shortHelpString()


@pytest.mark.parametrize("method", [1, 2, 3, 4])
def test_triangles_cover_blue_avoid_red_and_the_tree_agrees(run, tmp_path, method):
    xy, blue = coloured_points()
    source = write_coloured(tmp_path / "points.gpkg", xy, blue)
    results = run(
        ALGORITHM,
        {
            "INPUT": str(source),
            "BLUE_EXPRESSION": "\"colour\" = 'blue'",
            "METHOD": method,
            "OUTPUT": str(tmp_path / "partition.gpkg"),
            "OUTPUT_TREE": str(tmp_path / "tree.json"),
        },
    )

    shapes = polygons(results["OUTPUT"])
    assert len(shapes) == results["TRIANGLE_COUNT"] <= 2 * results["PIECE_COUNT"]
    for (x, y), is_blue in zip(xy, blue):
        point = ogr.CreateGeometryFromWkt(f"POINT ({x:.17g} {y:.17g})")
        inside = any(shape.Intersects(point) for shape in shapes)
        assert inside == is_blue
    if method == 4:  # the Delaunay merge builds no tree
        assert not (tmp_path / "tree.json").exists()
        return
    tree = DecisionTree.from_json(json.loads((tmp_path / "tree.json").read_text()))
    assert (tree.classify(xy[:, 0], xy[:, 1]) == np.where(blue, 1, -1)).all()


def test_automatic_scales_past_the_exact_limit(run, tmp_path):
    """300 points (150 blue) at UTM offsets: Automatic takes the rectangles."""
    xy, blue = coloured_points(4, 300)
    xy = xy * 10 + [5e5, 4.4e6]
    source = write_coloured(tmp_path / "points.gpkg", xy, blue)
    results = run(
        ALGORITHM,
        {"INPUT": str(source), "BLUE_EXPRESSION": "\"colour\" = 'blue'", "OUTPUT": str(tmp_path / "partition.gpkg")},
    )

    assert results["METHOD_USED"] == "rectangles"
    shapes = polygons(results["OUTPUT"])
    assert len(shapes) == results["TRIANGLE_COUNT"] <= 2 * results["PIECE_COUNT"]
    for (x, y), is_blue in zip(xy, blue):
        point = ogr.CreateGeometryFromWkt(f"POINT ({x:.17g} {y:.17g})")
        assert any(shape.Intersects(point) for shape in shapes) == is_blue


def test_red_and_blue_at_one_place_is_refused(run, tmp_path):
    from qgis.core import QgsProcessingException

    xy = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]])
    source = write_coloured(tmp_path / "points.gpkg", xy, [True, True, False])

    with pytest.raises(QgsProcessingException, match="both a red and a blue point"):
        run(
            ALGORITHM,
            {"INPUT": str(source), "BLUE_EXPRESSION": "\"colour\" = 'blue'", "OUTPUT": str(tmp_path / "p.gpkg")},
        )
    assert not (tmp_path / "p.gpkg").exists()


@pytest.mark.parametrize(
    "case, message", [("exact_too_many", "greedy cover"), ("null", "no true or false"), ("no_blue", "no blue point")]
)
def test_bad_input_names_problem_and_fix(run, tmp_path, case, message):
    from qgis.core import QgsProcessingException

    xy, blue = coloured_points(2, 40)
    expression, method = "\"colour\" = 'blue'", 0
    if case == "exact_too_many":
        method = 1
    elif case == "null":
        expression = "if(\"colour\" = 'blue', true, NULL)"
    else:
        blue[:] = False
    source = write_coloured(tmp_path / "points.gpkg", xy, blue)

    with pytest.raises(QgsProcessingException, match=message):
        run(
            ALGORITHM,
            {
                "INPUT": str(source),
                "BLUE_EXPRESSION": expression,
                "METHOD": method,
                "OUTPUT": str(tmp_path / "p.gpkg"),
                "OUTPUT_TREE": str(tmp_path / "tree.json"),
            },
        )
    assert not (tmp_path / "p.gpkg").exists() and not (tmp_path / "tree.json").exists()


def test_qgis_process_json(qgis_process, tmp_path):
    xy, blue = coloured_points(1, 16)
    source = write_coloured(tmp_path / "points.gpkg", xy, blue)
    output = tmp_path / "partition.gpkg"
    completed = qgis_process(ALGORITHM, f"INPUT={source}", "BLUE_EXPRESSION=\"colour\" = 'blue'", f"OUTPUT={output}")

    assert completed.returncode == 0, completed.stderr
    results = json.loads(completed.stdout)["results"]
    assert results["METHOD_USED"] == "exact"
    assert ogr.Open(str(output)).GetLayer(0).GetFeatureCount() == results["TRIANGLE_COUNT"]
