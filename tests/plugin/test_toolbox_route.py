"""Every algorithm of the provider, shipped models included, run the way the toolbox runs it.

The Processing dialog hands each destination to the algorithm as a
``QgsProcessingOutputLayerDefinition`` whose ``destinationProject`` is set ("Open output file after
running algorithm"), then loads ``context.layersToLoadOnCompletion()`` with
``handleAlgorithmResults`` and reports in red every registered layer it cannot load.  These tests
run that route for each algorithm of ``DemSimplifierProvider`` — the list is read from the
provider, so an algorithm added later is covered without new code — with temporary outputs, file
outputs and layers added to a GeoPackage that already holds one, and finally through the real
algorithm dialog, offscreen.

Inputs are chosen by parameter type from example layers made from the bundled Front Range DEM
(the DEM itself, a point layer sampled from it, a line layer across it, its TIN).  An input that
cannot be guessed from its type goes into ``EXAMPLE_INPUTS``; a required parameter with neither
a default nor an example fails the test with a message saying so.
"""

import time

import numpy as np
import pytest
from osgeo import ogr, osr
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE

from dem_simplifier.core.sampling import cell_centres, read_dem

# Inputs that the parameter type does not determine, by algorithm id, then parameter name.
# Values are plain values, or an example layer's name in angle brackets: "<dem>", "<points>",
# "<lines>" or "<tin>".
EXAMPLE_INPUTS = {
    # The 11 highest of the 240 samples: blue points on grid rows they share with red ones.
    "demsimplifier:bichromaticpartition": {"BLUE_EXPRESSION": '"z" > 2990'},
    "demsimplifier:realisticelevations": {"TOLERANCE": FRONT_RANGE_TOLERANCE},
    # The default ε of 1 m makes the Front Range's pyramid take a minute.
    "demsimplifier:terraintiles": {"TOLERANCE": FRONT_RANGE_TOLERANCE},
}

DIALOG_TIMEOUT_S = 120


def _algorithm_ids():
    """Ids of the provider's algorithms and models, read from the provider itself."""
    from dem_simplifier.plugin.provider import DemSimplifierProvider

    provider = DemSimplifierProvider()
    provider.loadAlgorithms()
    return sorted(algorithm.id() for algorithm in provider.algorithms())


ALGORITHM_IDS = _algorithm_ids()


# ------------------------------------------------------------------------------------------------
# Example layers


@pytest.fixture(scope="module")
def example_files(tmp_path_factory, provider):
    """Files of the example layers: the DEM, its samples, two lines across it and its TIN."""
    import processing

    folder = tmp_path_factory.mktemp("examples")
    grid = read_dem(FRONT_RANGE)
    rows, cols = np.nonzero(grid.valid)
    keep = (rows % 12 == 0) & (cols % 12 == 0)
    x, y = cell_centres(grid.geotransform, rows[keep], cols[keep])
    points = folder / "points.gpkg"
    _write_ogr(
        points,
        ogr.wkbPoint25D,
        [
            (f"POINT Z ({xi:.17g} {yi:.17g} {zi:.17g})", {"z": zi})
            for xi, yi, zi in zip(x, y, grid.z[rows[keep], cols[keep]].tolist())
        ],
        {"z": ogr.OFTReal},
    )
    (x0, x1), (y0, y1) = cell_centres(
        grid.geotransform, np.array([5, grid.shape[0] - 6]), np.array([5, grid.shape[1] - 6])
    )
    lines = folder / "lines.gpkg"
    _write_ogr(
        lines,
        ogr.wkbLineString,
        [
            (f"LINESTRING ({x0:.17g} {y0:.17g}, {x1:.17g} {y1:.17g})", {"name": "diagonal"}),
            (
                f"LINESTRING ({x0:.17g} {y1:.17g}, {(x0 + x1) / 2:.17g} {(y0 + y1) / 2:.17g}, {x1:.17g} {y1:.17g})",
                {"name": "bent"},
            ),
        ],
        {"name": ogr.OFTString},
    )
    tin = folder / "tin.gpkg"
    processing.run(
        "demsimplifier:simplifydem",
        {
            "INPUT": str(FRONT_RANGE),
            "BAND": 1,
            "TOLERANCE": FRONT_RANGE_TOLERANCE,
            "OUTPUT": str(tin),
        },
    )
    return {"dem": FRONT_RANGE, "points": points, "lines": lines, "tin": tin}


def _write_ogr(path, geometry_type, rows, field_types):
    """A GeoPackage of one layer, named after the file, in EPSG:4326 (the DEM's CRS), holding
    ``rows``: (WKT, attributes) pairs."""
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(4326)
    srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    layer = dataset.CreateLayer(path.stem, srs, geometry_type)
    for name, field_type in field_types.items():
        layer.CreateField(ogr.FieldDefn(name, field_type))
    for wkt, attributes in rows:
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        for name, value in attributes.items():
            feature.SetField(name, value)
        layer.CreateFeature(feature)
    dataset = None


@pytest.fixture
def example_project(qgis_new_project, layer_tree_view, example_files):
    """The project, emptied, holding the example layers (the dialog picks its inputs from it)."""
    from qgis.core import QgsRasterLayer, QgsVectorLayer

    layers = {}
    for name, path in example_files.items():
        layer = QgsRasterLayer(str(path), name, "gdal") if name == "dem" else QgsVectorLayer(str(path), name, "ogr")
        assert layer.isValid(), f"the example layer {name} ({path}) does not load"
        qgis_new_project.addMapLayer(layer)
        layers[name] = layer
    return qgis_new_project, layers


def example_inputs(algorithm, layers):
    """Input parameter values for ``algorithm``: EXAMPLE_INPUTS, else by type, else the default."""
    from dem_simplifier.plugin.compat import PARAMETER_OPTIONAL

    examples = EXAMPLE_INPUTS.get(algorithm.id(), {})
    values = {}
    for parameter in algorithm.parameterDefinitions():
        name = parameter.name()
        if parameter.isDestination():
            continue
        if name in examples:
            values[name] = _example_value(examples[name], layers)
        elif parameter.type() == "raster":
            values[name] = layers["dem"]
        elif parameter.type() in ("source", "vector") and not parameter.flags() & PARAMETER_OPTIONAL:
            # An untouched dialog leaves optional layers (simplifydem's constraints) empty.
            values[name] = _layer_for(parameter, layers, algorithm)
        elif parameter.type() == "band":
            values[name] = 1
        elif parameter.defaultValue() is not None:
            values[name] = parameter.defaultValue()
        elif not parameter.flags() & PARAMETER_OPTIONAL:
            pytest.fail(
                f"{algorithm.id()}: the required parameter {name} ({parameter.type()}) has no default and "
                "no example: add one to EXAMPLE_INPUTS in this file"
            )
    return values


def _example_value(value, layers):
    """An EXAMPLE_INPUTS value, with "<name>" replaced by the example layer of that name."""
    if isinstance(value, str) and value.startswith("<") and value.endswith(">"):
        return layers[value[1:-1]]
    return value


def _layer_for(parameter, layers, algorithm):
    """The example vector layer whose geometry a source parameter accepts."""
    from dem_simplifier.plugin.compat import SOURCE_LINE, SOURCE_POINT, SOURCE_POLYGON

    by_type = {int(SOURCE_POINT): "points", int(SOURCE_LINE): "lines", int(SOURCE_POLYGON): "tin"}
    for data_type in parameter.dataTypes():
        if int(data_type) in by_type:
            return layers[by_type[int(data_type)]]
    pytest.fail(f"{algorithm.id()}: no example layer for {parameter.name()}: add one to EXAMPLE_INPUTS")


# ------------------------------------------------------------------------------------------------
# Destinations, as the dialog gives them


def destinations(algorithm, mode, folder, project):
    """Destination values for every output of ``algorithm``, the way the dialog builds them.

    ``mode`` is "temporary" (every output, optional ones too, to a temporary file), "files"
    (named files), "geopackage" (vector layers added to ``folder/existing.gpkg``, which holds a
    layer of its own; other outputs to files) or "defaults" (what an untouched dialog passes:
    required and create-by-default outputs temporary, the others skipped).
    """
    from qgis.core import QgsProcessing, QgsProcessingOutputLayerDefinition

    values = {}
    for parameter in algorithm.destinationParameterDefinitions():
        name = parameter.name()
        stem = name.lower().replace(":", "_")  # a model's outputs are named child:output
        if mode == "defaults" and not parameter.createByDefault():
            continue
        if mode in ("temporary", "defaults"):
            sink = QgsProcessing.TEMPORARY_OUTPUT
        elif mode == "geopackage" and parameter.type() == "sink":
            sink = f"ogr:dbname='{folder / 'existing.gpkg'}' table=\"{stem}\" (geom)"
        else:
            sink = str(folder / f"{stem}.{parameter.defaultFileExtension()}")
        values[name] = QgsProcessingOutputLayerDefinition(sink, project)
    return values


def existing_geopackage(path):
    """A GeoPackage holding one layer, named after the file, of three points; returns its rows."""
    rows = [(f"POINT ({i} {i})", {"n": i}) for i in range(3)]
    _write_ogr(path, ogr.wkbPoint, rows, {"n": ogr.OFTInteger})
    return rows


def error_recording_feedback():
    """A ``QgsProcessingFeedback`` that records in ``errors`` what is reported as an error (the
    dialog's red text)."""
    from qgis.core import QgsProcessingFeedback

    class ErrorRecordingFeedback(QgsProcessingFeedback):
        def __init__(self):
            super().__init__()
            self.errors = []

        def reportError(self, error, fatalError=False):
            self.errors.append(error)
            super().reportError(error, fatalError)

    return ErrorRecordingFeedback()


# ------------------------------------------------------------------------------------------------
# The route


def run_as_the_dialog_does(algorithm_id, parameters, project):
    """Run ``algorithm_id`` as the dialog does, then load its results with handleAlgorithmResults.

    Returns the results, the feedback and, for every layer the run registered to load on
    completion, ``{source: layer}`` with the layer as the run's context resolves it before
    loading (None if it cannot).
    """
    from processing.gui.Postprocessing import handleAlgorithmResults
    from processing.tools import dataobjects
    from qgis.core import QgsApplication, QgsProcessingUtils

    feedback = error_recording_feedback()
    context = dataobjects.createContext(feedback)
    context.setProject(project)
    algorithm = QgsApplication.processingRegistry().createAlgorithmById(algorithm_id)
    results, ok = algorithm.run(parameters, context, feedback)
    assert ok, f"{algorithm_id} failed: {feedback.errors}"
    registered = {
        source: QgsProcessingUtils.mapLayerFromString(source, context, typeHint=details.layerTypeHint)
        for source, details in context.layersToLoadOnCompletion().items()
    }
    assert handleAlgorithmResults(algorithm, context, feedback, parameters=parameters), feedback.errors
    return results, registered, feedback


EXPECTED_LAYER = {"sink": "vector", "vectorDestination": "vector", "rasterDestination": "raster"}


@pytest.mark.parametrize("mode", ["defaults", "temporary", "files", "geopackage"])
@pytest.mark.parametrize("algorithm_id", ALGORITHM_IDS)
def test_every_registered_layer_is_written_and_loads(algorithm_id, mode, example_project, tmp_path):
    from qgis.core import QgsApplication, QgsMapLayerType

    project, layers = example_project
    algorithm = QgsApplication.processingRegistry().createAlgorithmById(algorithm_id)
    kept = existing_geopackage(tmp_path / "existing.gpkg") if mode == "geopackage" else None
    outputs = destinations(algorithm, mode, tmp_path, project)
    before = set(project.mapLayers())

    results, registered, feedback = run_as_the_dialog_does(
        algorithm_id, {**example_inputs(algorithm, layers), **outputs}, project
    )

    assert feedback.errors == []
    for source, layer in registered.items():
        assert layer is not None and layer.isValid(), f"{source} is registered to load but does not"
    layer_types = {"vector": QgsMapLayerType.VectorLayer, "raster": QgsMapLayerType.RasterLayer}
    for name in outputs:
        expected = EXPECTED_LAYER.get(algorithm.parameterDefinition(name).type())
        if expected:
            assert results.get(name), f"{name} was asked for and has no result"
            layer = registered.get(results[name])
            assert layer is not None, (
                f"{name}: its result {results[name]} is not among the layers loaded, {list(registered)}"
            )
            assert layer.type() == layer_types[expected], f"{name} loads as {layer.type()}, not as a {expected} layer"
    added = {project.mapLayer(layer_id) for layer_id in set(project.mapLayers()) - before}
    assert len(added) == len(registered) and all(layer.isValid() for layer in added)
    if kept is not None:
        existing = ogr.Open(str(tmp_path / "existing.gpkg"))
        assert [feature.GetField("n") for feature in existing.GetLayerByName("existing")] == [
            attributes["n"] for _, attributes in kept
        ], "the layer the GeoPackage held is kept as it was"


# ------------------------------------------------------------------------------------------------
# The real dialog, offscreen


@pytest.fixture
def dialog_iface(qgis_iface):
    """pytest-qgis's interface stub, with the real browser model the parameter panel asks for,
    destroyed in the main thread once the patch is undone (see ``layer_tree_view``)."""
    from qgis.gui import QgsBrowserGuiModel
    from qgis.PyQt import sip

    model = QgsBrowserGuiModel()
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(qgis_iface, "browserModel", lambda: model, raising=False)
        yield qgis_iface
    sip.delete(model)


@pytest.mark.parametrize("algorithm_id", ALGORITHM_IDS)
def test_algorithm_dialog_runs_with_its_defaults(algorithm_id, example_project, dialog_iface, qgis_app):
    """Open the algorithm's dialog, press Run with what it shows by default, read its log."""
    import processing
    from qgis.PyQt.QtWidgets import QTextEdit

    project, layers = example_project
    dialog = processing.createAlgorithmDialog(algorithm_id, {})
    assert dialog is not None, f"no dialog for {algorithm_id}"
    before = set(project.mapLayers())
    try:
        _set_non_default_inputs(dialog, layers)
        dialog.runAlgorithm()
        deadline = time.monotonic() + DIALOG_TIMEOUT_S
        while not dialog.results() and time.monotonic() < deadline:
            qgis_app.processEvents()
            time.sleep(0.01)
        log = dialog.findChild(QTextEdit, "txtLog").toHtml()
        assert dialog.results(), f"{algorithm_id} did not finish within {DIALOG_TIMEOUT_S} s:\n{log}"
        text = dialog.findChild(QTextEdit, "txtLog").toPlainText()
        for red in ("color:#ff0000", "color:red"):
            assert red not in log.replace(" ", ""), f"{algorithm_id} logged an error in red:\n{text}"
        added = set(project.mapLayers()) - before
        # An algorithm that writes layers loads them; one that writes files QGIS opens as no layer does not.
        if any(d.type() in EXPECTED_LAYER for d in dialog.algorithm().destinationParameterDefinitions()):
            assert added, f"{algorithm_id} loaded no result layer into the project"
        assert all(project.mapLayer(layer_id).isValid() for layer_id in added)
    finally:
        dialog.close()
        dialog.deleteLater()


def _set_non_default_inputs(dialog, layers):
    """Put the EXAMPLE_INPUTS of the dialog's algorithm into its widgets (all else as shown)."""
    examples = EXAMPLE_INPUTS.get(dialog.algorithm().id(), {})
    if not examples:
        return
    from qgis.core import QgsProcessingContext

    wrappers = dialog.mainWidget().wrappers
    for name, value in examples.items():
        wrappers[name].setParameterValue(_example_value(value, layers), QgsProcessingContext())
