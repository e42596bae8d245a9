"""demsimplifier:simplifydem through processing.run, on the bundled DEMs and made-up rasters."""

import hashlib
import math
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from gpkg_checks import TIN_FIELDS, data_layers, read_tin
from osgeo import ogr
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE, TIDAL_MARSH, TIDAL_MARSH_TOLERANCE
from tin_checks import measure_tin

from dem_simplifier.core.sampling import read_dem

ALGORITHM = "demsimplifier:simplifydem"


@pytest.fixture
def algorithm(provider):
    from qgis.core import QgsApplication

    return QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)


def simplify(run, dem, tolerance, output, feedback=None, context=None, **parameters):
    parameters = {"INPUT": str(dem), "BAND": 1, "TOLERANCE": tolerance, "OUTPUT": str(output), **parameters}
    return run(ALGORITHM, parameters, feedback=feedback, context=context)


def test_parameters(algorithm):
    from dem_simplifier.plugin.compat import PARAMETER_OPTIONAL

    expected = {
        "INPUT": "raster",
        "BAND": "band",
        "TOLERANCE": "number",
        "MAX_VERTICES": "number",
        "METHOD": "enum",
        "NODATA_MODE": "enum",
        "OUTLINE_TOLERANCE": "number",
        "REALISM": "enum",
        "RESERVE": "number",
        "BREAKLINES": "source",
        "BREAKLINE_TYPE": "enum",
        "FLAT_AREAS": "source",
        "FLAT_Z_FIELD": "field",
        "BOUNDARY": "source",
        "MEMORY_LIMIT": "number",
        "TILE_SIZE": "number",
        "WORKERS": "number",
        "MAX_HOURS": "number",
        "DASK_SCHEDULER": "string",
        "OUTPUT": "sink",
        "OUTPUT_VERTICES": "sink",
        "OUTPUT_MESH": "fileDestination",
    }
    assert {p.name(): p.type() for p in algorithm.parameterDefinitions()} == expected
    optional = {p.name() for p in algorithm.parameterDefinitions() if p.flags() & PARAMETER_OPTIONAL}
    assert optional == {
        "OUTPUT_VERTICES",
        "OUTPUT_MESH",
        "DASK_SCHEDULER",
        "BREAKLINES",
        "BREAKLINE_TYPE",
        "FLAT_AREAS",
        "FLAT_Z_FIELD",
        "BOUNDARY",
    }
    assert algorithm.parameterDefinition("BAND").defaultValue() == 1
    assert algorithm.parameterDefinition("TOLERANCE").defaultValue() == 1.0
    assert algorithm.parameterDefinition("MAX_VERTICES").defaultValue() == 0
    # Smallest and outline are the defaults; greedy and holes reproduce the peers.
    method, nodata = algorithm.parameterDefinition("METHOD"), algorithm.parameterDefinition("NODATA_MODE")
    assert method.options()[method.defaultValue()].startswith("Smallest") and "Greedy" in method.options()
    assert nodata.options()[nodata.defaultValue()].startswith("Outline")
    assert [o.split()[0] for o in nodata.options()] == ["Outline", "Holes", "Fill"]
    assert algorithm.parameterDefinition("OUTLINE_TOLERANCE").defaultValue() == 1
    assert "2dm" in algorithm.parameterDefinition("OUTPUT_MESH").fileFilter()
    outputs = {o.name(): o.type() for o in algorithm.outputDefinitions()}
    for name in ("VERTEX_COUNT", "TRIANGLE_COUNT", "MAX_ERROR", "TILE_COUNT"):
        assert outputs[name] == "outputNumber"
    realism = algorithm.parameterDefinition("REALISM")
    assert realism.options()[realism.defaultValue()] == "None"
    assert [o.split()[-1] for o in realism.options()[1:]] == ["extrema", "patches", "area", "steepness"]
    assert algorithm.parameterDefinition("RESERVE").defaultValue() == 0.25
    assert outputs["REALISM_BEFORE"] == outputs["REALISM_AFTER"] == "outputNumber"
    assert "left out of the results when Realism is None or was skipped" in algorithm.shortHelpString()


def test_metadata(algorithm):
    assert algorithm.displayName() == "Simplify DEM to TIN"
    assert algorithm.group() == "Terrain" and algorithm.groupId() == "terrain"
    assert not algorithm.icon().isNull()
    help_text = algorithm.shortHelpString()
    for topic in (
        "Tolerance ε",
        "Elevation band",
        "Maximum vertices",
        "TIN vertices",
        "TIN mesh",
        "Guarantee",
        "Realism",
        "Reserve",
        "patch_id",
    ):
        assert topic in help_text
    for option in algorithm.parameterDefinition("METHOD").options():  # every method is explained
        assert option.split()[0] in help_text


def test_front_range_within_tolerance(run, tmp_path, recording_feedback, front_range_layer):
    from qgis.core import QgsVectorLayer

    from dem_simplifier.plugin.compat import WKB_POLYGON_Z

    results = simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "tin.gpkg", feedback=recording_feedback)

    tin = QgsVectorLayer(results["OUTPUT"])
    assert tin.wkbType() == WKB_POLYGON_Z
    assert tin.crs() == front_range_layer.crs()
    corners, rows = read_tin(results["OUTPUT"])
    assert len(rows) == results["TRIANGLE_COUNT"] > 0
    assert 3 <= results["VERTEX_COUNT"] < 144 * 240
    assert results["MAX_ERROR"] <= FRONT_RANGE_TOLERANCE
    assert not any(name.startswith("REALISM") for name in results)  # Realism None: left out, never NaN
    assert not any(isinstance(value, float) and math.isnan(value) for value in results.values())
    assert list(rows[0]) == TIN_FIELDS
    assert [row["tri_id"] for row in rows] == list(range(len(rows)))
    assert max(row["max_error"] for row in rows) == pytest.approx(results["MAX_ERROR"])

    measured = measure_tin(FRONT_RANGE, corners, rows)
    assert measured.max_error <= FRONT_RANGE_TOLERANCE
    assert measured.n_uncovered == 0
    assert measured.max_error == pytest.approx(results["MAX_ERROR"])
    assert any(f"{results['TRIANGLE_COUNT']} triangles" in info for info in recording_feedback.infos)
    assert recording_feedback.warnings == []
    assert recording_feedback.progress[-1] == pytest.approx(100.0)


@pytest.mark.parametrize("installed", [True, False], ids=["with numba", "without numba"])
def test_the_log_says_how_to_install_numba_when_it_is_missing(
    run, tmp_path, recording_feedback, monkeypatch, installed
):
    from dem_simplifier.plugin import simplify_dem
    from dem_simplifier.plugin.algorithm import DemAlgorithm

    monkeypatch.setattr(simplify_dem, "NUMBA_AVAILABLE", installed)
    monkeypatch.setattr(DemAlgorithm, "packages_said_missing", set())  # a fresh QGIS session
    simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "tin.gpkg", feedback=recording_feedback)
    hints = [info for info in recording_feedback.infos if "numba" in info]
    assert len(hints) == (0 if installed else 1)
    if hints:
        assert "pip install numba" in hints[0] and "OSGeo4W" in hints[0]


def test_tidal_marsh_nodata_stays_out(run, tmp_path):
    checksum = hashlib.sha256(TIDAL_MARSH.read_bytes()).hexdigest()

    results = simplify(run, TIDAL_MARSH, TIDAL_MARSH_TOLERANCE, tmp_path / "tin.gpkg", NODATA_MODE=1)  # holes

    assert hashlib.sha256(TIDAL_MARSH.read_bytes()).hexdigest() == checksum, "the input DEM is never modified"
    measured = measure_tin(TIDAL_MARSH, *read_tin(results["OUTPUT"]))
    assert measured.n_nodata_inside == 0
    assert measured.n_uncovered == 0
    assert measured.max_error <= TIDAL_MARSH_TOLERANCE


def test_vertices_output(run, tmp_path):
    from qgis.core import QgsVectorLayer

    from dem_simplifier.plugin.compat import WKB_POINT_Z

    results = simplify(
        run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "tin.gpkg", OUTPUT_VERTICES=str(tmp_path / "vertices.gpkg")
    )

    vertices = QgsVectorLayer(results["OUTPUT_VERTICES"])
    assert vertices.wkbType() == WKB_POINT_Z
    assert vertices.featureCount() == results["VERTEX_COUNT"]
    assert vertices.fields().names() == ["fid", "vertex_id", "z", "sample_z", "row", "col"]
    grid = read_dem(FRONT_RANGE)
    for feature in vertices.getFeatures():
        point = feature.geometry().constGet()
        # The optimized method chooses z; sample_z is the DEM's value there.
        assert point.z() == feature["z"] and feature["sample_z"] == grid.z[feature["row"], feature["col"]]


def test_mesh_output_is_loaded_in_dem_crs(provider, tmp_path, qgis_new_project, layer_tree_view, front_range_layer):
    import processing

    mesh_path = tmp_path / "tin.2dm"
    results = processing.runAndLoadResults(
        ALGORITHM,
        {
            "INPUT": str(FRONT_RANGE),
            "BAND": 1,
            "TOLERANCE": FRONT_RANGE_TOLERANCE,
            "OUTPUT": "TEMPORARY_OUTPUT",
            "OUTPUT_MESH": str(mesh_path),
        },
    )

    assert results["OUTPUT_MESH"] == str(mesh_path)
    meshes = [layer for layer in qgis_new_project.mapLayers().values() if layer.providerType() == "mdal"]
    assert len(meshes) == 1
    mesh = meshes[0]
    assert mesh.isValid() and mesh.source() == str(mesh_path)
    assert mesh.crs() == front_range_layer.crs()
    assert mesh.dataProvider().vertexCount() == results["VERTEX_COUNT"]
    assert mesh.dataProvider().faceCount() == results["TRIANGLE_COUNT"]


def test_optional_outputs_not_written_by_default(run, tmp_path):
    results = simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "tin.gpkg")

    assert "OUTPUT_VERTICES" not in results and "OUTPUT_MESH" not in results
    assert sorted(path.name for path in tmp_path.iterdir()) == ["tin.gpkg"]


def test_vertex_budget_warns_that_tolerance_is_not_reached(run, tmp_path, recording_feedback):
    results = simplify(run, FRONT_RANGE, 1.0, tmp_path / "tin.gpkg", MAX_VERTICES=50, feedback=recording_feedback)

    assert results["VERTEX_COUNT"] <= 50
    assert results["MAX_ERROR"] > 1.0
    assert len(recording_feedback.warnings) == 1
    warning = recording_feedback.warnings[0]
    assert "NOT reached" in warning and f"{results['MAX_ERROR']:g}" in warning


def test_a_bad_thread_count_fails_the_run_with_the_fix(run, tmp_path, monkeypatch):
    from qgis.core import QgsProcessingException

    from dem_simplifier.core import batching

    monkeypatch.setenv("DEM_SIMPLIFIER_THREADS", "many")
    monkeypatch.setattr(batching, "THREADS", None)
    message = "DEM_SIMPLIFIER_THREADS='many' is not a positive whole number; set it to 1 or more"
    with pytest.raises(QgsProcessingException, match=message):
        simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "tin.gpkg")
    assert not (tmp_path / "tin.gpkg").exists()


@pytest.mark.parametrize("tolerance", [0.0, -1.0, math.nan, math.inf])
def test_tolerance_must_be_positive_and_finite(run, tmp_path, tolerance):
    from qgis.core import QgsProcessingException

    message = "tolerance ε must be a finite number greater than 0.*set TOLERANCE"
    with pytest.raises(QgsProcessingException, match=message):
        simplify(run, FRONT_RANGE, tolerance, tmp_path / "tin.gpkg")
    assert not (tmp_path / "tin.gpkg").exists()


def test_band_out_of_range(run, tmp_path):
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException, match="Band 5 does not exist.*has 1 band.*between 1 and 1"):
        simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "tin.gpkg", BAND=5)


def test_all_nodata_raster(run, tmp_path, make_geotiff):
    from qgis.core import QgsProcessingException

    dem = make_geotiff("voids.tif", np.full((8, 8), -9999.0), nodata=-9999.0)
    with pytest.raises(QgsProcessingException, match="no valid cell.*nodata"):
        simplify(run, dem, 1.0, tmp_path / "tin.gpkg")
    assert not (tmp_path / "tin.gpkg").exists()


def test_rotated_raster(run, tmp_path, make_geotiff):
    from qgis.core import QgsProcessingException

    dem = make_geotiff("rotated.tif", np.arange(64.0).reshape(8, 8), geotransform=(0.0, 1.0, 0.2, 0.0, 0.2, -1.0))
    with pytest.raises(QgsProcessingException, match="rotated or sheared.*warp it"):
        simplify(run, dem, 1.0, tmp_path / "tin.gpkg")
    assert not (tmp_path / "tin.gpkg").exists()


def test_raster_too_large_for_memory(run, tmp_path, monkeypatch):
    from qgis.core import QgsProcessingException

    from dem_simplifier.core import sampling

    # A raster that does not fit is tiled; with no memory for even the smallest tiles, the
    # message gives the memory limit that would do.
    monkeypatch.setattr(sampling, "available_memory_bytes", lambda: 1024)
    with pytest.raises(QgsProcessingException, match=r"below what .* worker\(s\) need.*raise it to at least \d+ MiB"):
        simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "tin.gpkg")
    assert not (tmp_path / "tin.gpkg").exists()


def test_cancel_leaves_no_output(run, tmp_path):
    from qgis.core import QgsProcessingException, QgsProcessingFeedback

    feedback = QgsProcessingFeedback()
    feedback.progressChanged.connect(lambda progress: feedback.cancel())
    with pytest.raises(QgsProcessingException, match="Cancelled"):
        simplify(
            run,
            FRONT_RANGE,
            1.0,
            tmp_path / "tin.gpkg",
            feedback=feedback,
            OUTPUT_VERTICES=str(tmp_path / "vertices.gpkg"),
            OUTPUT_MESH=str(tmp_path / "tin.2dm"),
        )
    assert list(tmp_path.iterdir()) == []


def test_core_refusal_becomes_processing_exception(run, tmp_path):
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException, match=r"^The vertex budget 2 .*\.$"):
        simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "tin.gpkg", MAX_VERTICES=2)
    assert not (tmp_path / "tin.gpkg").exists()


def test_flat_triangles_have_null_aspect(run, tmp_path, make_geotiff):
    dem = make_geotiff("flat.tif", np.full((5, 6), 7.0))

    results = simplify(run, dem, 0.1, tmp_path / "tin.gpkg")

    _, rows = read_tin(results["OUTPUT"])
    assert results["MAX_ERROR"] == 0.0
    assert rows and all(row["slope_deg"] == 0.0 and row["aspect_deg"] is None for row in rows)


def cancel_while_writing(output):
    """A feedback that cancels once ``output`` (its description) is being written."""
    from qgis.core import QgsProcessingFeedback

    class CancelWhileWriting(QgsProcessingFeedback):
        writing = False

        def setProgressText(self, text):
            super().setProgressText(text)
            self.writing = text == f"Writing {output}…"

        def setProgress(self, progress):
            super().setProgress(progress)
            if self.writing and progress > 10:
                self.cancel()

    return CancelWhileWriting()


@pytest.mark.parametrize("output", ["TIN", "TIN vertices"])
@pytest.mark.parametrize("extension", ["gpkg", "shp"])
def test_cancel_while_writing_removes_every_output(run, tmp_path, output, extension):
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException, match="Cancelled"):
        simplify(
            run,
            FRONT_RANGE,
            FRONT_RANGE_TOLERANCE / 4,
            tmp_path / f"tin.{extension}",
            feedback=cancel_while_writing(output),
            OUTPUT_VERTICES=str(tmp_path / f"vertices.{extension}"),
            OUTPUT_MESH=str(tmp_path / "tin.2dm"),
        )
    assert list(tmp_path.iterdir()) == []


def test_cancel_while_writing_keeps_the_other_layers_of_a_geopackage(run, tmp_path):
    from qgis.core import QgsProcessingException

    existing = tmp_path / "project.gpkg"
    simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, f"ogr:dbname='{existing}' table=\"first\" (geom)")
    with pytest.raises(QgsProcessingException, match="Cancelled"):
        simplify(
            run,
            FRONT_RANGE,
            FRONT_RANGE_TOLERANCE / 4,
            f"ogr:dbname='{existing}' table=\"second\" (geom)",
            feedback=cancel_while_writing("TIN"),
        )
    assert data_layers(existing) == ["first"]


def test_temporary_output_is_a_geopackage(run):
    results = simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, "TEMPORARY_OUTPUT")

    assert isinstance(results["OUTPUT"], str) and results["OUTPUT"].endswith(".gpkg")
    assert ogr.Open(results["OUTPUT"]).GetLayer(0).GetFeatureCount() == results["TRIANGLE_COUNT"]


@pytest.mark.parametrize("output", ["TIN", "TIN vertices"])
def test_cancel_while_writing_dialog_destinations_removes_what_was_written(run, output):
    from qgis.core import QgsProcessingContext, QgsProcessingException, QgsProcessingOutputLayerDefinition, QgsProject

    project = QgsProject.instance()
    context = QgsProcessingContext()
    context.setProject(project)
    parameters = {"INPUT": str(FRONT_RANGE), "BAND": 1, "TOLERANCE": FRONT_RANGE_TOLERANCE / 4}
    for name in ("OUTPUT", "OUTPUT_VERTICES", "OUTPUT_MESH"):
        parameters[name] = QgsProcessingOutputLayerDefinition("TEMPORARY_OUTPUT", project)
    with pytest.raises(QgsProcessingException, match="Cancelled"):
        run(ALGORITHM, parameters, feedback=cancel_while_writing(output), context=context)
    registered = list(context.layersToLoadOnCompletion())
    assert registered, "the sinks that were created registered their files"
    assert not any(Path(path).exists() for path in registered), "every file written is removed"


@pytest.mark.parametrize("open_after_running", [True, False])
def test_mesh_is_loaded_only_when_the_dialog_asks_for_it(run, tmp_path, open_after_running):
    from qgis.core import QgsProcessingContext, QgsProcessingOutputLayerDefinition, QgsProject

    context = QgsProcessingContext()
    context.setProject(QgsProject.instance())
    mesh_path = tmp_path / "tin.2dm"
    destination = QgsProcessingOutputLayerDefinition(
        str(mesh_path), QgsProject.instance() if open_after_running else None
    )

    results = simplify(
        run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "tin.gpkg", context=context, OUTPUT_MESH=destination
    )

    assert results["OUTPUT_MESH"] == str(mesh_path) and mesh_path.is_file()
    assert (str(mesh_path) in context.layersToLoadOnCompletion()) == open_after_running


def read_layer(source):
    """Everything a layer holds, read with OGR: name, SRS, field definitions, rows and WKT."""
    path, _, name = str(source).partition("|layername=")
    dataset = ogr.Open(path)
    layer = dataset.GetLayerByName(name) if name else dataset.GetLayer(0)
    definition = layer.GetLayerDefn()
    fields = [
        (definition.GetFieldDefn(i).GetName(), definition.GetFieldDefn(i).GetTypeName())
        for i in range(definition.GetFieldCount())
    ]
    rows = [(feature.items(), feature.GetGeometryRef().ExportToIsoWkt()) for feature in layer]
    srs = layer.GetSpatialRef()  # None without a CRS in recent GDAL (3.6 gives an empty one)
    return layer.GetName(), srs.ExportToWkt() if srs else "", layer.GetGeomType(), fields, rows


@pytest.mark.parametrize("method", [0, 1, 4])
@pytest.mark.parametrize("nodata_mode", [0, 1, 2])
def test_every_method_and_nodata_mode_keeps_the_bound_after_the_round_trip(run, tmp_path, method, nodata_mode):
    from scipy import ndimage

    results = simplify(
        run,
        TIDAL_MARSH,
        TIDAL_MARSH_TOLERANCE,
        tmp_path / "tin.gpkg",
        METHOD=method,
        NODATA_MODE=nodata_mode,
        OUTPUT_VERTICES=str(tmp_path / "vertices.gpkg"),
    )
    corners, rows = read_tin(results["OUTPUT"])
    grid = read_dem(TIDAL_MARSH)
    coverable = [ndimage.maximum_filter(grid.valid, size=3, mode="constant"), grid.valid, np.ones_like(grid.valid)][
        nodata_mode
    ]
    measured = measure_tin(TIDAL_MARSH, corners, rows, coverable=coverable)
    assert measured.max_error <= TIDAL_MARSH_TOLERANCE and measured.n_not_coverable == 0
    assert (measured.n_uncovered if nodata_mode == 1 else measured.n_outside_triangles) == 0
    assert [row["over_void"] for row in rows] == (measured.triangle_n_nodata > 0).astype(int).tolist()
    vertices = read_layer(results["OUTPUT_VERTICES"])[4]
    on_data = [values for values, _ in vertices if values["sample_z"] is not None]
    assert all(values["sample_z"] == grid.z[values["row"], values["col"]] for values in on_data)
    if method == 1:  # greedy: every vertex at its sample
        assert all(values["z"] == values["sample_z"] for values in on_data)


@pytest.mark.parametrize("output", ["OUTPUT", "OUTPUT_VERTICES"])
def test_direct_geopackage_matches_the_feature_sink(run, tmp_path, monkeypatch, output):
    from dem_simplifier.plugin import algorithm

    def outputs(folder):
        folder.mkdir()
        results = simplify(
            run,
            TIDAL_MARSH,
            TIDAL_MARSH_TOLERANCE,
            folder / "tin.gpkg",
            NODATA_MODE=2,
            OUTPUT_VERTICES=str(folder / "vertices.gpkg"),
        )
        return results[output], read_layer(results[output])

    direct_id, direct = outputs(tmp_path / "direct")
    monkeypatch.setattr(algorithm, "geopackage_destination", lambda *arguments: None)
    sink_id, sink = outputs(tmp_path / "sink")
    assert Path(direct_id).relative_to(tmp_path / "direct") == Path(sink_id).relative_to(tmp_path / "sink")
    assert direct == sink
    # The spatial index is there, and finds what the geometries' own envelopes say.
    name, rows = direct[0], direct[4]
    envelopes = np.array([ogr.CreateGeometryFromWkt(wkt).GetEnvelope() for _, wkt in rows])  # x0, x1, y0, y1
    x0, x1, y0, y1 = envelopes[:, 0].min(), envelopes[:, 1].max(), envelopes[:, 2].min(), envelopes[:, 3].max()
    box = (x0 + 0.4 * (x1 - x0), x0 + 0.6 * (x1 - x0), y0 + 0.4 * (y1 - y0), y0 + 0.6 * (y1 - y0))
    expected = np.count_nonzero(
        (envelopes[:, 0] <= box[1])
        & (envelopes[:, 1] >= box[0])
        & (envelopes[:, 2] <= box[3])
        & (envelopes[:, 3] >= box[2])
    )
    with sqlite3.connect(direct_id.partition("|")[0]) as connection:
        assert connection.execute(f"SELECT rtreecheck('rtree_{name}_geom')").fetchone() == ("ok",)
        found = connection.execute(
            f"SELECT count(*) FROM rtree_{name}_geom WHERE minx <= ? AND maxx >= ? AND miny <= ? AND maxy >= ?",
            (box[1], box[0], box[3], box[2]),
        ).fetchone()[0]
    assert found == expected > 0


@pytest.mark.parametrize("dialog", [True, False])
def test_layer_added_to_an_existing_geopackage_directly_is_the_one_loaded(run, tmp_path, dialog):
    from qgis.core import QgsProcessingContext, QgsProcessingOutputLayerDefinition, QgsProject

    existing = tmp_path / "project.gpkg"
    simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, f"ogr:dbname='{existing}' table=\"first\" (geom)")
    context = QgsProcessingContext()
    context.setProject(QgsProject.instance())
    destination = f"ogr:dbname='{existing}' table=\"second\" (geom)"
    value = QgsProcessingOutputLayerDefinition(destination, QgsProject.instance()) if dialog else destination
    parameters = {"INPUT": str(FRONT_RANGE), "BAND": 1, "TOLERANCE": FRONT_RANGE_TOLERANCE * 2, "OUTPUT": value}
    results = run(ALGORITHM, parameters, context=context)
    assert results["OUTPUT"] == f"{existing}|layername=second"
    assert data_layers(existing) == ["first", "second"]
    assert list(context.layersToLoadOnCompletion()) == ([results["OUTPUT"]] if dialog else [])
    dataset = ogr.Open(str(existing))
    assert dataset.GetLayerByName("second").GetFeatureCount() == results["TRIANGLE_COUNT"]


REALISM_DEMS = {
    "front_range": (FRONT_RANGE, FRONT_RANGE_TOLERANCE),
    "tidal_marsh": (TIDAL_MARSH, TIDAL_MARSH_TOLERANCE),
}


@pytest.fixture(scope="module")
def plain_vertex_counts(tmp_path_factory, provider):
    """VERTEX_COUNT of each realism DEM without Realism: the reference for the reserve's cost."""
    import processing

    folder = tmp_path_factory.mktemp("plain")
    return {
        name: processing.run(
            ALGORITHM, {"INPUT": str(dem), "BAND": 1, "TOLERANCE": tolerance, "OUTPUT": str(folder / f"{name}.gpkg")}
        )["VERTEX_COUNT"]
        for name, (dem, tolerance) in REALISM_DEMS.items()
    }


@pytest.mark.parametrize("realism", [1, 2, 3, 4])
@pytest.mark.parametrize("dem", sorted(REALISM_DEMS))
def test_realism_keeps_epsilon_and_improves_its_objective(run, tmp_path, plain_vertex_counts, dem, realism):
    """REALISM refines to (1 - r)·ε and chooses inside the slack: the written TIN is within ε at
    every valid cell (independent evaluator on the read-back layer), its objective is better than
    the refined TIN's, and the reserve costs vertices."""
    path, tolerance = REALISM_DEMS[dem]
    results = simplify(run, path, tolerance, tmp_path / "tin.gpkg", REALISM=realism)
    corners, rows = read_tin(results["OUTPUT"])
    measured = measure_tin(path, corners, rows)
    assert measured.max_error <= tolerance and results["MAX_ERROR"] == pytest.approx(measured.max_error)
    assert results["REALISM_AFTER"] < results["REALISM_BEFORE"]
    assert results["VERTEX_COUNT"] > plain_vertex_counts[dem]


def test_realism_without_clarabel_says_what_to_install(run, tmp_path, monkeypatch):
    import sys

    from qgis.core import QgsProcessingException

    monkeypatch.setitem(sys.modules, "clarabel", None)
    output = tmp_path / "tin.gpkg"
    with pytest.raises(QgsProcessingException, match="pip install clarabel"):
        simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, output, REALISM=3)
    assert not output.exists()
    assert simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, output, REALISM=2)["REALISM_AFTER"] >= 0


def test_reserve_zero_chooses_in_what_slack_is_left_and_a_reserve_of_one_is_refused(run, tmp_path):
    from qgis.core import QgsProcessingException

    results = simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "tin.gpkg", REALISM=3, RESERVE=0.0)
    assert results["MAX_ERROR"] <= FRONT_RANGE_TOLERANCE and results["REALISM_AFTER"] <= results["REALISM_BEFORE"]
    with pytest.raises(QgsProcessingException):
        simplify(run, FRONT_RANGE, FRONT_RANGE_TOLERANCE, tmp_path / "other.gpkg", REALISM=3, RESERVE=1.0)
    assert not (tmp_path / "other.gpkg").exists()


def test_realism_is_skipped_with_a_warning_when_the_budget_leaves_no_slack(run, tmp_path, recording_feedback):
    results = simplify(
        run, FRONT_RANGE, 1.0, tmp_path / "tin.gpkg", MAX_VERTICES=50, REALISM=3, feedback=recording_feedback
    )
    assert results["MAX_ERROR"] > 1.0
    assert "REALISM_BEFORE" not in results and "REALISM_AFTER" not in results  # left out, never NaN
    assert any("Realism skipped" in warning for warning in recording_feedback.warnings)
