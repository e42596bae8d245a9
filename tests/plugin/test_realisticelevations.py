"""demsimplifier:realisticelevations through processing.run, qgis_process and a model after
simplifydem."""

import json

import numpy as np
import pytest
from osgeo import ogr
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE

from dem_simplifier.core.realism.coplanar import flat_tolerance
from dem_simplifier.core.realism.elevation_choice import Objective
from dem_simplifier.core.realism.graph import tin_graph
from dem_simplifier.core.realism.terrain_measures import measure_terrain
from dem_simplifier.core.realism.triangles import tin_geometry
from dem_simplifier.core.report import tin_from_corners
from dem_simplifier.core.sampling import read_dem
from dem_simplifier.core.tin.evaluate import evaluate_tin

ALGORITHM = "demsimplifier:realisticelevations"


@pytest.fixture(scope="module")
def front_range_tin(tmp_path_factory, provider):
    import processing

    path = tmp_path_factory.mktemp("tin") / "tin.gpkg"
    processing.run(
        "demsimplifier:simplifydem",
        {
            "INPUT": str(FRONT_RANGE),
            "BAND": 1,
            "TOLERANCE": FRONT_RANGE_TOLERANCE,
            "OUTPUT": str(path),
        },
    )
    return path


def corners_of(path):
    dataset = ogr.Open(str(path))
    return np.array([feature.GetGeometryRef().GetGeometryRef(0).GetPoints()[:3] for feature in dataset.GetLayer(0)])


def measured(corners, objective, input_corners, uncertainty):
    """The objective of the TIN whose triangles have these corners, measured here from the layer
    (FRONT_RANGE is in degrees: areas and slopes in metres; coplanarity within the tolerance of
    the input's intervals)."""
    vertices, triangles, _ = tin_from_corners(corners)
    graph = tin_graph(len(vertices), triangles)
    geometry = tin_geometry(vertices[:, :2], triangles, geographic=True)
    z = input_corners[:, :, 2]
    tolerance = flat_tolerance(z - uncertainty, z + uncertainty)
    measures = measure_terrain(graph, vertices[:, 2], geometry=geometry, flat_tolerance=tolerance)
    return list(Objective)[objective].of(measures), measures


def test_tolerance_is_optional_and_objectives_are_capitalised(provider):
    from qgis.core import QgsApplication

    from dem_simplifier.plugin.compat import PARAMETER_OPTIONAL

    algorithm = QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)
    tolerance = algorithm.parameterDefinition("TOLERANCE")
    assert tolerance.flags() & PARAMETER_OPTIONAL
    assert tolerance.defaultValue() is None and "only with a DEM" in tolerance.description()
    assert "Tolerance ε: optional, used only with a DEM" in algorithm.shortHelpString()
    options = algorithm.parameterDefinition("OBJECTIVE").options()
    assert options[0] == "Fewest local extrema (pits and peaks)" and len(options) == len(Objective)
    assert all(option[:1].isupper() for option in options)
    assert "never reported as NaN" in algorithm.shortHelpString()


def test_a_dem_without_tolerance_is_refused_and_a_tolerance_without_dem_ignored(
    run, tmp_path, front_range_tin, recording_feedback
):
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException, match="With a DEM, set TOLERANCE"):
        run(
            ALGORITHM,
            {
                "INPUT": str(front_range_tin),
                "OBJECTIVE": 0,
                "DEM": str(FRONT_RANGE),
                "OUTPUT": str(tmp_path / "refused.gpkg"),
            },
        )
    assert not (tmp_path / "refused.gpkg").exists()
    results = run(
        ALGORITHM,
        {
            "INPUT": str(front_range_tin),
            "OBJECTIVE": 0,
            "UNCERTAINTY": 5.0,
            "TOLERANCE": 3.0,
            "OUTPUT": str(tmp_path / "out.gpkg"),
        },
        feedback=recording_feedback,
    )
    assert results["OBJECTIVE_AFTER"] <= results["OBJECTIVE_BEFORE"]
    assert any("used only with a DEM" in info for info in recording_feedback.infos)


@pytest.mark.parametrize("objective", range(len(Objective)))
def test_constant_uncertainty(run, tmp_path, front_range_tin, objective):
    output = tmp_path / "out.gpkg"
    results = run(
        ALGORITHM, {"INPUT": str(front_range_tin), "OBJECTIVE": objective, "UNCERTAINTY": 20.0, "OUTPUT": str(output)}
    )
    before, after = corners_of(front_range_tin), corners_of(output)
    assert np.array_equal(before[:, :, :2], after[:, :, :2])  # the same triangles
    assert np.all(np.abs(after[:, :, 2] - before[:, :, 2]) <= 20.0 + 1e-9)
    assert results["OBJECTIVE_AFTER"] < results["OBJECTIVE_BEFORE"]
    assert not any(isinstance(value, float) and np.isnan(value) for value in results.values())
    assert ("SECOND_SLOPE" in results) == (list(Objective)[objective] is Objective.STEEPNESS)
    value, measures = measured(after, objective, before, 20.0)
    assert results["OBJECTIVE_AFTER"] == pytest.approx(value, rel=1e-9)
    assert results["OBJECTIVE_BEFORE"] == pytest.approx(measured(before, objective, before, 20.0)[0], rel=1e-9)
    assert results["EXTREMA_AFTER"] == measures.n_extrema and results["AREA_AFTER"] == pytest.approx(measures.area)
    assert results["BENDS_AFTER"] == measures.bends and results["DROPPED_TRIANGLES"] == 0


@pytest.mark.parametrize("objective", [1, 5])
def test_slack_of_the_dem_keeps_epsilon(run, tmp_path, front_range_tin, objective):
    output = tmp_path / "out.gpkg"
    results = run(
        ALGORITHM,
        {
            "INPUT": str(front_range_tin),
            "OBJECTIVE": objective,
            "DEM": str(FRONT_RANGE),
            "BAND": 1,
            "TOLERANCE": FRONT_RANGE_TOLERANCE,
            "OUTPUT": str(output),
        },
    )
    grid = read_dem(FRONT_RANGE)
    vertices, triangles, _ = tin_from_corners(corners_of(output))
    x0, dx, _, y0, _, dy = grid.geotransform
    cols, rows = np.rint((vertices[:, 0] - x0) / dx - 0.5), np.rint((vertices[:, 1] - y0) / dy - 0.5)
    fit = evaluate_tin(grid.z, grid.valid, cols, rows, vertices[:, 2], triangles)
    assert fit.max_error <= FRONT_RANGE_TOLERANCE * (1 + 1e-9) and fit.n_uncovered == 0
    assert results["OBJECTIVE_AFTER"] < results["OBJECTIVE_BEFORE"]


def test_without_clarabel_the_message_says_what_to_install(run, tmp_path, front_range_tin, monkeypatch):
    import sys

    from qgis.core import QgsProcessingException

    monkeypatch.setitem(sys.modules, "clarabel", None)  # as if it were not installed
    output = tmp_path / "out.gpkg"
    for objective in (4, 5):
        with pytest.raises(QgsProcessingException, match="pip install clarabel"):
            run(
                ALGORITHM,
                {"INPUT": str(front_range_tin), "OBJECTIVE": objective, "UNCERTAINTY": 5.0, "OUTPUT": str(output)},
            )
        assert not output.exists()
    results = run(ALGORITHM, {"INPUT": str(front_range_tin), "OBJECTIVE": 3, "UNCERTAINTY": 5.0, "OUTPUT": str(output)})
    assert results["PATCHES_AFTER"] < results["PATCHES_BEFORE"]


def test_bounds_from_a_vertex_layer_and_bad_bounds(run, tmp_path, front_range_tin):
    from qgis.core import QgsProcessingException

    vertices, _, _ = tin_from_corners(corners_of(front_range_tin))
    points = tmp_path / "points.gpkg"
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(points))
    tin_dataset = ogr.Open(str(front_range_tin))  # its layer's spatial reference lives as long as it
    layer = dataset.CreateLayer("points", tin_dataset.GetLayer(0).GetSpatialRef().Clone(), ogr.wkbPoint25D)
    for name in ("lo", "hi"):
        layer.CreateField(ogr.FieldDefn(name, ogr.OFTReal))
    for i, (x, y, z) in enumerate(vertices.tolist()):
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetField("lo", z - (i % 3))
        feature.SetField("hi", z + 1 if i else z - 5)  # the first vertex: lo > hi
        feature.SetGeometry(ogr.CreateGeometryFromWkt(f"POINT Z ({x:.17g} {y:.17g} {z:.17g})"))
        layer.CreateFeature(feature)
    dataset = None
    output = tmp_path / "out.gpkg"
    parameters = {
        "INPUT": str(front_range_tin),
        "OBJECTIVE": 1,
        "VERTICES": str(points),
        "LO_FIELD": "lo",
        "HI_FIELD": "hi",
        "OUTPUT": str(output),
    }
    with pytest.raises(QgsProcessingException, match="lo above hi"):
        run(ALGORITHM, parameters)
    assert not output.exists()


def test_qgis_process_json(qgis_process, tmp_path, front_range_tin):
    output = tmp_path / "out.gpkg"
    completed = qgis_process(ALGORITHM, f"INPUT={front_range_tin}", "OBJECTIVE=0", "UNCERTAINTY=10", f"OUTPUT={output}")
    assert completed.returncode == 0, completed.stderr
    results = json.loads(completed.stdout)["results"]
    assert results["OBJECTIVE_AFTER"] <= results["OBJECTIVE_BEFORE"]


def test_in_a_model_after_simplifydem(provider, tmp_path):
    """A model built at test time: simplifydem, then realisticelevations on its TIN."""
    import processing
    from qgis.core import (
        QgsProcessingModelAlgorithm,
        QgsProcessingModelChildAlgorithm,
        QgsProcessingModelChildParameterSource,
        QgsProcessingModelOutput,
        QgsProcessingModelParameter,
        QgsProcessingParameterRasterLayer,
    )

    model = QgsProcessingModelAlgorithm("Realistic TIN of a DEM", "tests")
    model.addModelParameter(QgsProcessingParameterRasterLayer("DEM", "DEM"), QgsProcessingModelParameter("DEM"))
    simplify = QgsProcessingModelChildAlgorithm("demsimplifier:simplifydem")
    simplify.setChildId("simplify")
    simplify.addParameterSources("INPUT", [QgsProcessingModelChildParameterSource.fromModelParameter("DEM")])
    simplify.addParameterSources("BAND", [QgsProcessingModelChildParameterSource.fromStaticValue(1)])
    simplify.addParameterSources(
        "TOLERANCE", [QgsProcessingModelChildParameterSource.fromStaticValue(FRONT_RANGE_TOLERANCE)]
    )
    model.addChildAlgorithm(simplify)
    realism = QgsProcessingModelChildAlgorithm("demsimplifier:realisticelevations")
    realism.setChildId("realism")
    realism.addParameterSources("INPUT", [QgsProcessingModelChildParameterSource.fromChildOutput("simplify", "OUTPUT")])
    realism.addParameterSources("OBJECTIVE", [QgsProcessingModelChildParameterSource.fromStaticValue(1)])
    realism.addParameterSources("DEM", [QgsProcessingModelChildParameterSource.fromModelParameter("DEM")])
    realism.addParameterSources(
        "TOLERANCE", [QgsProcessingModelChildParameterSource.fromStaticValue(FRONT_RANGE_TOLERANCE)]
    )
    realism.setModelOutputs({"TIN": QgsProcessingModelOutput("TIN", "realism")})
    realism.modelOutput("TIN").setChildOutputName("OUTPUT")
    model.addChildAlgorithm(realism)
    model.updateDestinationParameters()
    # QGIS 3.22 names it "realism:TIN", 3.40 after the output's description.
    (destination,) = [parameter.name() for parameter in model.destinationParameterDefinitions()]
    output = tmp_path / "realistic.gpkg"
    results = processing.run(model, {"DEM": str(FRONT_RANGE), destination: str(output)})
    assert output.exists() and results[destination]
    assert len(corners_of(output)) > 100


def test_overlapping_triangles_are_refused_and_nothing_is_written(run, tmp_path, front_range_tin):
    """Two copies of a TIN, the second shifted by a few cells, stacked in one layer."""
    from qgis.core import QgsProcessingException

    corners = corners_of(front_range_tin)
    stacked = tmp_path / "stacked.gpkg"
    source = ogr.Open(str(front_range_tin))
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(stacked))
    layer = dataset.CreateLayer("tin", source.GetLayer(0).GetSpatialRef().Clone(), ogr.wkbPolygon25D)
    step = corners[0, 1, :2] - corners[0, 0, :2]
    for shift in (np.zeros(2), 2.5 * step):
        for triangle in corners:
            ring = ", ".join(
                f"{x + shift[0]:.17g} {y + shift[1]:.17g} {z:.17g}" for x, y, z in [*triangle, triangle[0]]
            )
            feature = ogr.Feature(layer.GetLayerDefn())
            feature.SetGeometry(ogr.CreateGeometryFromWkt(f"POLYGON Z (({ring}))"))
            layer.CreateFeature(feature)
    dataset = None
    output = tmp_path / "out.gpkg"
    with pytest.raises(QgsProcessingException, match="overlap"):
        run(ALGORITHM, {"INPUT": str(stacked), "OBJECTIVE": 4, "UNCERTAINTY": 5.0, "OUTPUT": str(output)})
    assert not output.exists()


def test_zero_width_intervals_leave_nothing_to_choose(run, tmp_path, front_range_tin, recording_feedback):
    """UNCERTAINTY 0: every interval is a point, so the input is written as it is, and said so."""
    output = tmp_path / "out.gpkg"
    results = run(
        ALGORITHM,
        {"INPUT": str(front_range_tin), "OBJECTIVE": 4, "UNCERTAINTY": 0.0, "OUTPUT": str(output)},
        feedback=recording_feedback,
    )
    assert np.array_equal(corners_of(output), corners_of(front_range_tin))
    assert results["OBJECTIVE_AFTER"] == results["OBJECTIVE_BEFORE"] == results["AREA_BEFORE"]
    assert any("nothing to choose" in warning for warning in recording_feedback.warnings)


@pytest.mark.parametrize("objective", [3, 4, 5])
def test_cancel_while_choosing_writes_nothing(run, tmp_path, front_range_tin, objective):
    from qgis.core import QgsProcessingException, QgsProcessingFeedback

    class CancelWhileChoosing(QgsProcessingFeedback):
        def setProgressText(self, text):
            super().setProgressText(text)
            if text.startswith("Choosing"):
                self.cancel()

    output = tmp_path / "out.gpkg"
    with pytest.raises(QgsProcessingException, match="Cancelled"):
        run(
            ALGORITHM,
            {"INPUT": str(front_range_tin), "OBJECTIVE": objective, "UNCERTAINTY": 20.0, "OUTPUT": str(output)},
            feedback=CancelWhileChoosing(),
        )
    assert not output.exists()


def test_a_strip_whose_fan_degenerates_finishes(qgis_process, tmp_path):
    """Issue 18: a strip (Lubiw & Stroud, Figure 6) whose fan has the base x = 3 .. 15 with
    zero-width intervals, where the minimum-link path (Theorem 2) looped for ever.  Run in a
    qgis_process so that a hang fails (its timeout) instead of stopping the session; the chosen
    elevations are inside the vertex layer's bounds and as good as the core's strip answer."""
    from osgeo import osr

    from dem_simplifier.core.realism.coplanar import count_patches, fewest_bends_strip
    from dem_simplifier.core.realism.triangles import triangle_adjacency

    # A first triangle flat at z = 0 that cannot be coplanar with the second, then the fan
    # around the pivot (9, 1): Theorem 5's fan is the whole base.
    base_x, base_lo, base_hi = [3, 4, 7, 10, 13, 15], [1, 5, 1, 1, 0, 0], [1, 8, 3, 1, 0, 2]
    xy = np.array([(0.0, 1.0), (-1.0, 0.0), (9.0, 1.0)] + [(float(x), 0.0) for x in base_x])
    lo, hi = np.array([0.0, 0, 0, *base_lo]), np.array([0.0, 0, 0, *base_hi])
    triangles = np.array([(0, 1, 2), (2, 1, 3)] + [(2, 3 + t, 4 + t) for t in range(len(base_x) - 1)])
    middle = (lo + hi) / 2
    reference = osr.SpatialReference()
    reference.ImportFromEPSG(32613)
    tin, points = tmp_path / "strip.gpkg", tmp_path / "bounds.gpkg"
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(tin))
    layer = dataset.CreateLayer("strip", reference, ogr.wkbPolygon25D)
    for triangle in triangles:
        ring = ", ".join(f"{xy[v, 0]:.17g} {xy[v, 1]:.17g} {middle[v]:.17g}" for v in [*triangle, triangle[0]])
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(f"POLYGON Z (({ring}))"))
        layer.CreateFeature(feature)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(points))
    layer = dataset.CreateLayer("bounds", reference, ogr.wkbPoint25D)
    for name in ("lo", "hi"):
        layer.CreateField(ogr.FieldDefn(name, ogr.OFTReal))
    for v in range(len(xy)):
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetField("lo", float(lo[v]))
        feature.SetField("hi", float(hi[v]))
        feature.SetGeometry(ogr.CreateGeometryFromWkt(f"POINT Z ({xy[v, 0]:.17g} {xy[v, 1]:.17g} {middle[v]:.17g})"))
        layer.CreateFeature(feature)
    dataset = layer = None
    output = tmp_path / "out.gpkg"
    completed = qgis_process(
        ALGORITHM,
        f"INPUT={tin}",
        f"OBJECTIVE={list(Objective).index(Objective.PATCHES)}",
        f"VERTICES={points}",
        "LO_FIELD=lo",
        "HI_FIELD=hi",
        f"OUTPUT={output}",
    )
    assert completed.returncode == 0, completed.stderr
    results = json.loads(completed.stdout)["results"]
    corners = corners_of(output)
    vertex = {(round(x, 6), round(y, 6)): v for v, (x, y) in enumerate(xy.tolist())}
    index = np.array([[vertex[round(x, 6), round(y, 6)] for x, y, _ in triangle] for triangle in corners.tolist()])
    assert np.all((corners[:, :, 2] >= lo[index]) & (corners[:, :, 2] <= hi[index]))
    strip = fewest_bends_strip(xy, triangles, lo, hi)
    _, strip_bends = count_patches(len(triangles), triangle_adjacency(xy, triangles), strip, flat_tolerance(lo, hi))
    assert results["BENDS_AFTER"] <= strip_bends
