"""demsimplifier:simplifypoints with FLAT_AREAS (Agarwal & Suri, Theorem 7.4): the TIN written is
within ε of every point of every flat polygon, measured on the written layer; bad flat areas are
refused naming the feature."""

import json

import numpy as np
import pytest
from osgeo import ogr, osr
from test_simplifypoints import triangles_and_vertices, write_points

from dem_simplifier.core.partition import flat_error, polygon_triangles
from dem_simplifier.core.points.evaluate import evaluate_point_tin

ALGORITHM = "demsimplifier:simplifypoints"
TOLERANCE = 0.5
# Four corners of a 6 x 6 field and a point on its far side.
X, Y, Z = [0.0, 6.0, 6.0, 0.0, 3.0], [0.0, 0.0, 6.0, 6.0, 5.5], [10.0, 12.0, 14.0, 11.0, 13.0]
LAKE = "POLYGON ((2 1, 4 1, 4 3, 2 3, 2 1))"
LAKE_RINGS = [[[2, 1], [4, 1], [4, 3], [2, 3]]]


def write_polygons(path, wkts, elevations=None, epsg=32613, with_z=False):
    """A GeoPackage polygon layer of ``wkts`` (None: no geometry) with a field ``level`` (``elevations``)."""
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(epsg)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    layer = dataset.CreateLayer("flat", srs, ogr.wkbPolygon25D if with_z else ogr.wkbPolygon)
    layer.CreateField(ogr.FieldDefn("level", ogr.OFTReal))
    for i, wkt in enumerate(wkts):
        feature = ogr.Feature(layer.GetLayerDefn())
        if wkt is not None:
            feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        if elevations is not None:
            feature.SetField("level", float(elevations[i]))
        layer.CreateFeature(feature)
    dataset = None
    return path


def simplify(run, points, lake, output, feedback=None, **parameters):
    """Run simplifypoints on ``points`` within ``TOLERANCE`` with the flat areas ``lake``, their
    elevations in the field ``level`` unless ``parameters`` say otherwise."""
    return run(
        ALGORITHM,
        {
            "INPUT": str(points),
            "TOLERANCE": TOLERANCE,
            "FLAT_AREAS": str(lake),
            "FLAT_Z_FIELD": "level",
            "OUTPUT": str(output),
            **parameters,
        },
        feedback=feedback,
    )


def assert_within(output, rings, level, points=(X, Y, Z)):
    """The written TIN is within ε of the points and of every point of the flat polygon."""
    corners = triangles_and_vertices(output)
    vertices, tin = corners.reshape(-1, 3), np.arange(3 * len(corners)).reshape(-1, 3)
    triangles = polygon_triangles(rings)
    measured = flat_error(vertices, tin, triangles, np.full(len(triangles), level))
    assert measured.max_error <= TOLERANCE and not measured.uncovered.any()
    assert evaluate_point_tin(*map(np.array, points), vertices, tin).max_error <= TOLERANCE
    return measured.max_error


def test_flat_area_parameters(provider):
    from qgis.core import QgsApplication

    from dem_simplifier.plugin.compat import PARAMETER_OPTIONAL

    algorithm = QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)
    flat = algorithm.parameterDefinition("FLAT_AREAS")
    field = algorithm.parameterDefinition("FLAT_Z_FIELD")

    assert flat.type() == "source" and flat.flags() & PARAMETER_OPTIONAL
    assert field.type() == "field" and field.parentLayerParameterName() == "FLAT_AREAS"
    assert field.flags() & PARAMETER_OPTIONAL
    assert "Theorem 7.4" in algorithm.shortHelpString()
    assert "overlap" in flat.help() and "Z" in field.help()


def test_a_lake_is_within_tolerance_everywhere(run, tmp_path):
    points = write_points(tmp_path / "points.gpkg", X, Y, Z)
    lake = write_polygons(tmp_path / "lake.gpkg", [LAKE], [11.5])
    output = tmp_path / "tin.gpkg"

    results = simplify(run, points, lake, output)

    assert results["METHOD_USED"] == "exact"
    error = assert_within(output, LAKE_RINGS, 11.5)
    assert error <= results["MAX_ERROR"] <= TOLERANCE


def test_the_polygons_z_is_the_default_and_a_hole_is_kept(run, tmp_path):
    points = write_points(tmp_path / "points.gpkg", X[:4], Y[:4], Z[:4])
    wkt = "POLYGON Z ((1 1 12, 5 1 12, 5 5 12, 1 5 12, 1 1 12), (2 2 12, 2 3 12, 3 3 12, 3 2 12, 2 2 12))"
    lake = write_polygons(tmp_path / "lake.gpkg", [wkt], with_z=True)
    output = tmp_path / "tin.gpkg"

    run(ALGORITHM, {"INPUT": str(points), "TOLERANCE": TOLERANCE, "FLAT_AREAS": str(lake), "OUTPUT": str(output)})

    rings = [[[1, 1], [5, 1], [5, 5], [1, 5]], [[2, 2], [2, 3], [3, 3], [3, 2]]]
    assert_within(output, rings, 12.0, (X[:4], Y[:4], Z[:4]))


def test_a_lake_in_another_crs_is_reprojected_and_said(run, tmp_path, recording_feedback):
    metric, geographic = osr.SpatialReference(), osr.SpatialReference()
    metric.ImportFromEPSG(32613)
    geographic.ImportFromEPSG(4326)
    for srs in (metric, geographic):
        srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    to_degrees = osr.CoordinateTransformation(metric, geographic)
    x0, y0 = 500000.0, 4400000.0
    corners = [to_degrees.TransformPoint(x0 + x, y0 + y)[:2] for x, y in LAKE_RINGS[0]]
    wkt = "POLYGON ((" + ", ".join(f"{lon:.12f} {lat:.12f}" for lon, lat in corners + corners[:1]) + "))"
    points = write_points(tmp_path / "points.gpkg", np.add(X, x0), np.add(Y, y0), Z)
    lake = write_polygons(tmp_path / "lake.gpkg", [wkt], [11.5], epsg=4326)
    output = tmp_path / "tin.gpkg"

    simplify(run, points, lake, output, feedback=recording_feedback)

    assert any("Reprojected FLAT_AREAS from EPSG:4326" in info for info in recording_feedback.infos)
    corners = triangles_and_vertices(output)
    vertices, tin = corners.reshape(-1, 3), np.arange(3 * len(corners)).reshape(-1, 3)
    square = polygon_triangles([np.array(LAKE_RINGS[0], dtype=float) + [x0, y0]])
    measured = flat_error(vertices, tin, square, np.full(len(square), 11.5))
    # The reprojected lake is the metric square to within a millimetre (12 decimals of a degree),
    # over which the TIN's slope is below 1 m per metre: the error stays within ε + 1 mm.
    assert measured.max_error <= TOLERANCE + 1e-3


def test_a_feature_without_geometry_is_left_out_with_a_warning(run, tmp_path, recording_feedback):
    points = write_points(tmp_path / "points.gpkg", X, Y, Z)
    lake = write_polygons(tmp_path / "lake.gpkg", [None, LAKE], [20.0, 11.5])
    output = tmp_path / "tin.gpkg"

    simplify(run, points, lake, output, feedback=recording_feedback)

    assert "FLAT_AREAS: 1 feature(s) without geometry left out (feature ids 1)." in recording_feedback.warnings
    assert "Flat areas: 2 triangles from 1 polygon features (Theorem 7.4)." in recording_feedback.infos
    assert_within(output, LAKE_RINGS, 11.5)


@pytest.mark.parametrize(
    ("wkts", "elevations", "with_z", "field", "message"),
    [
        (
            [LAKE, "POLYGON ((3 2, 5 2, 5 4, 3 4, 3 2))"],
            [11, 12],
            False,
            "level",
            "Features 1 and 2 of FLAT_AREAS overlap",
        ),
        (["POLYGON ((20 20, 22 20, 22 22, 20 20))"], [11], False, "level", "Feature 1 of FLAT_AREAS lies outside"),
        ([LAKE], None, False, "", "choose the field that holds each flat area's elevation \\(FLAT_Z_FIELD\\)"),
        (["POLYGON Z ((2 1 11, 4 1 11, 4 3 12, 2 1 11))"], None, True, "", "Feature 1 of FLAT_AREAS is not flat"),
        ([LAKE], [float("nan")], False, "level", "Feature 1 of FLAT_AREAS has no finite elevation in the field level"),
        # A bow tie, refused by GEOS as simplifydem refuses it.
        (
            ["POLYGON ((2 1, 4 3, 4 1, 2 3, 2 1))"],
            [11],
            False,
            "level",
            "Feature 1 of FLAT_AREAS is not a valid polygon \\(Self-intersection at 3, 2\\)",
        ),
    ],
)
def test_bad_flat_areas_are_refused_naming_the_feature(run, tmp_path, wkts, elevations, with_z, field, message):
    from qgis.core import QgsProcessingException

    points = write_points(tmp_path / "points.gpkg", X, Y, Z)
    lake = write_polygons(tmp_path / "lake.gpkg", wkts, elevations, with_z=with_z)
    output = tmp_path / "tin.gpkg"

    with pytest.raises(QgsProcessingException, match=message):
        simplify(run, points, lake, output, FLAT_Z_FIELD=field)
    assert not output.exists()


@pytest.mark.parametrize(
    ("method", "wkt", "message"),
    [
        (3, LAKE, "Flat areas are honoured by the exact partition only"),
        (0, "POLYGON ((1 1, 2 1, 2 2, 3 2, 3 3, 4 3, 4 4, 1 4, 1 1))", "at most 12 distinct points"),
    ],
)
def test_flat_areas_the_exact_method_cannot_take_are_refused(run, tmp_path, method, wkt, message):
    from qgis.core import QgsProcessingException

    points = write_points(tmp_path / "points.gpkg", X, Y, Z)
    lake = write_polygons(tmp_path / "lake.gpkg", [wkt], [11.5])

    with pytest.raises(QgsProcessingException, match=message):
        simplify(run, points, lake, tmp_path / "tin.gpkg", METHOD=method)


def test_qgis_process_writes_a_tin_within_tolerance_of_a_lake(qgis_process, tmp_path):
    points = write_points(tmp_path / "points.gpkg", X, Y, Z)
    lake = write_polygons(tmp_path / "lake.gpkg", [LAKE], [11.5])
    output = tmp_path / "tin.gpkg"

    completed = qgis_process(
        ALGORITHM,
        f"INPUT={points}",
        f"TOLERANCE={TOLERANCE}",
        f"FLAT_AREAS={lake}",
        "FLAT_Z_FIELD=level",
        f"OUTPUT={output}",
    )

    assert completed.returncode == 0, completed.stderr
    results = json.loads(completed.stdout)["results"]
    assert results["METHOD_USED"] == "exact"
    assert assert_within(output, LAKE_RINGS, 11.5) <= results["MAX_ERROR"] <= TOLERANCE
