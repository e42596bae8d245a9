"""The models shipped in resources/models: valid as the Model Designer sees them, filed in the
toolbox groups of the plugin's algorithms, run through processing.run and through qgis_process."""

import json
from pathlib import Path

import pytest
from osgeo import ogr
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE

MODEL = "demsimplifier:Steep triangles"
MIN_SLOPE = 25.0


def slopes(path):
    dataset = ogr.Open(str(path))
    return [feature.GetField("slope_deg") for feature in dataset.GetLayer(0)]


def all_triangle_slopes(run, tmp_path):
    results = run(
        "demsimplifier:simplifydem",
        {
            "INPUT": str(FRONT_RANGE),
            "BAND": 1,
            "TOLERANCE": FRONT_RANGE_TOLERANCE,
            "OUTPUT": str(tmp_path / "all.gpkg"),
        },
    )
    return slopes(results["OUTPUT"])


def test_model_parameters(provider):
    from qgis.core import QgsApplication

    model = QgsApplication.processingRegistry().createAlgorithmById(MODEL)
    assert {p.name(): p.type() for p in model.parameterDefinitions()} == {
        "DEM": "raster",
        "TOLERANCE": "number",
        "MIN_SLOPE": "number",
        "extractsteep:STEEP_TRIANGLES": "sink",
    }
    assert model.group() == "Terrain"
    assert model.groupId() == "terrain"


MODEL_IDS = ["demsimplifier:DEM to partition TIN", MODEL]
MODEL_FILES = sorted((Path(__file__).resolve().parents[2] / "resources" / "models").glob("*.model3"))


def _provider_algorithms():
    from qgis.core import QgsApplication

    return QgsApplication.processingRegistry().providerById("demsimplifier").algorithms()


def _model_ids():
    from qgis.core import QgsProcessingModelAlgorithm

    return sorted(a.id() for a in _provider_algorithms() if isinstance(a, QgsProcessingModelAlgorithm))


def test_one_toolbox_group_per_id_and_name(provider):
    """The toolbox makes a group per group id: models and algorithms share ids and names."""
    from qgis.core import QgsProcessingModelAlgorithm

    names_by_id, ids_by_name = {}, {}
    for algorithm in _provider_algorithms():
        names_by_id.setdefault(algorithm.groupId(), set()).add(algorithm.group())
        ids_by_name.setdefault(algorithm.group(), set()).add(algorithm.groupId())
    assert all(len(names) == 1 for names in names_by_id.values()), names_by_id
    assert all(len(ids) == 1 for ids in ids_by_name.values()), ids_by_name
    assert len(_model_ids()) == len(MODEL_FILES) == 2
    own_groups = {a.groupId() for a in _provider_algorithms() if not isinstance(a, QgsProcessingModelAlgorithm)}
    assert {a.groupId() for a in _provider_algorithms() if isinstance(a, QgsProcessingModelAlgorithm)} <= own_groups


@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda path: path.stem)
def test_shipped_model_is_valid_in_the_designer(provider, path):
    """Validate the model file as the Model Designer does, child by child: a parameter added to an
    algorithm without a default in the model makes it "invalid" there."""
    from qgis.core import QgsProcessingModelAlgorithm

    model = QgsProcessingModelAlgorithm()
    assert model.fromFile(str(path))
    for child_id in model.childAlgorithms():
        ok, issues = model.validateChildAlgorithm(child_id)
        assert ok and not issues, f"{path.name}, child {child_id}: {issues}"
    assert model.validate() == (True, [])


def test_registered_models_are_valid_and_have_their_outputs(provider):
    from qgis.core import QgsApplication

    assert _model_ids() == sorted(MODEL_IDS), "every shipped model is in MODEL_IDS, which the runs below take"
    for model_id in _model_ids():
        registered = QgsApplication.processingRegistry().algorithmById(model_id)
        assert registered.validate() == (True, []), model_id
        assert registered.destinationParameterDefinitions(), f"{model_id} has no outputs as registered"
        created = QgsApplication.processingRegistry().createAlgorithmById(model_id)
        assert [p.name() for p in registered.destinationParameterDefinitions()] == [
            p.name() for p in created.destinationParameterDefinitions()
        ]


@pytest.mark.parametrize("model_id", MODEL_IDS)
def test_model_runs_with_every_output_at_its_default(run, model_id):
    """The model parameters but DEM and TOLERANCE left out, as a headless run leaves them, and every
    output given its default value, as the dialog fills it in (a temporary layer)."""
    from qgis.core import QgsApplication

    assert model_id in _model_ids()
    model = QgsApplication.processingRegistry().algorithmById(model_id)
    outputs = {parameter.name(): parameter.defaultValue() for parameter in model.destinationParameterDefinitions()}
    assert outputs and all(value == "TEMPORARY_OUTPUT" for value in outputs.values()), outputs
    results = run(model_id, {"DEM": str(FRONT_RANGE), "TOLERANCE": FRONT_RANGE_TOLERANCE, **outputs})
    for name in outputs:
        assert results.get(name), f"{name}: no result in {results}"
        assert _feature_count(results[name]) > 0


@pytest.mark.parametrize("model_id", MODEL_IDS)
def test_model_through_qgis_process_with_its_outputs_left_out(qgis_process, model_id):
    """qgis_process reads the outputs of the model as registered, and the model hands its outputs'
    defaults (temporary layers) to its child algorithms.  The temporary layers go with the
    process, so only the results are checked."""
    from qgis.core import Qgis, QgsApplication

    if Qgis.QGIS_VERSION_INT < 33400:
        pytest.skip("this qgis_process refuses a run that leaves out any output, defaults or not")
    completed = qgis_process(model_id, f"DEM={FRONT_RANGE}", f"TOLERANCE={FRONT_RANGE_TOLERANCE}")

    assert completed.returncode == 0, completed.stderr
    results = json.loads(completed.stdout)["results"]
    model = QgsApplication.processingRegistry().createAlgorithmById(model_id)
    for parameter in model.destinationParameterDefinitions():
        assert results.get(parameter.name()), f"{parameter.name()}: no result in {results}"


def _feature_count(result):
    """The number of features of a result layer: a file path, or a layer of the run's context."""
    if isinstance(result, str):
        dataset = ogr.Open(result.split("|")[0])
        if dataset is not None:
            return dataset.GetLayer(0).GetFeatureCount()
    from qgis.core import QgsProcessingContext, QgsProcessingUtils

    layer = (
        QgsProcessingUtils.mapLayerFromString(str(result), QgsProcessingContext())
        if isinstance(result, str)
        else result
    )
    assert layer is not None, f"{result} is no layer"
    return layer.featureCount()


def triangle_count(path):
    return _feature_count(str(path))


def test_partition_model_stride_defaults_as_in_the_dialog(run, tmp_path):
    """STRIDE left out of a headless run is the model's default, 8, not sampledem's 1."""
    from qgis.core import QgsApplication

    model_id = "demsimplifier:DEM to partition TIN"
    model = QgsApplication.processingRegistry().algorithmById(model_id)
    assert model.parameterDefinition("STRIDE").defaultValue() == 8
    common = {"DEM": str(FRONT_RANGE), "TOLERANCE": FRONT_RANGE_TOLERANCE}
    headless = run(model_id, {**common, "simplify:TIN": str(tmp_path / "headless.gpkg")})
    explicit = run(model_id, {**common, "STRIDE": 8, "simplify:TIN": str(tmp_path / "explicit.gpkg")})
    coarser = run(model_id, {**common, "STRIDE": 16, "simplify:TIN": str(tmp_path / "coarser.gpkg")})
    assert triangle_count(headless["simplify:TIN"]) == triangle_count(explicit["simplify:TIN"])
    assert triangle_count(coarser["simplify:TIN"]) != triangle_count(explicit["simplify:TIN"])


def test_model_through_processing_run(run, tmp_path):
    output = tmp_path / "steep.gpkg"
    results = run(
        MODEL,
        {
            "DEM": str(FRONT_RANGE),
            "TOLERANCE": FRONT_RANGE_TOLERANCE,
            "MIN_SLOPE": MIN_SLOPE,
            "extractsteep:STEEP_TRIANGLES": str(output),
        },
    )

    assert results["extractsteep:STEEP_TRIANGLES"] == str(output)
    steep = slopes(output)
    assert steep and min(steep) > MIN_SLOPE
    assert len(steep) == sum(slope > MIN_SLOPE for slope in all_triangle_slopes(run, tmp_path))


def test_model_through_qgis_process(qgis_process, run, tmp_path):
    output = tmp_path / "steep.gpkg"
    completed = qgis_process(
        MODEL,
        f"DEM={FRONT_RANGE}",
        f"TOLERANCE={FRONT_RANGE_TOLERANCE}",
        f"MIN_SLOPE={MIN_SLOPE}",
        f"extractsteep:STEEP_TRIANGLES={output}",
    )

    assert completed.returncode == 0, completed.stderr
    assert json.loads(completed.stdout)["results"]["extractsteep:STEEP_TRIANGLES"] == str(output)
    steep = slopes(output)
    assert len(steep) == sum(slope > MIN_SLOPE for slope in all_triangle_slopes(run, tmp_path))


@pytest.mark.parametrize("model_id", MODEL_IDS)
def test_model_choices_are_their_steps_choices(provider, model_id):
    """A model's choice parameter hands its index to a step: its options must be the step's,
    or an added option of the algorithm is missing from the model (as Partition at DEM scale was
    from "DEM to partition TIN")."""
    from qgis.core import QgsApplication

    from dem_simplifier.plugin.compat import MODEL_PARAMETER_SOURCE

    model = QgsApplication.processingRegistry().createAlgorithmById(model_id)
    compared = 0
    for child in model.childAlgorithms().values():
        for name, sources in child.parameterSources().items():
            for source in sources:
                if source.source() != MODEL_PARAMETER_SOURCE:
                    continue
                outer = model.parameterDefinition(source.parameterName())
                inner = child.algorithm().parameterDefinition(name)
                if inner.type() == "enum":
                    assert outer.type() == "enum" and outer.options() == inner.options(), (child.childId(), name)
                    assert outer.defaultValue() in range(len(inner.options()))
                    compared += 1
    assert compared or model_id == MODEL
