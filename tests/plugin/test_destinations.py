"""Every output of every algorithm pointed where it cannot be written — a folder that does not
exist or is a file, a read-only file system, a folder nothing may be created in, an extension of no
format the output is written as — is refused by ``checkParameterValues`` (and ``prepareAlgorithm``,
which a model's step goes through) with a message naming the parameter, the place and the fix:
before any work, with no progress reported and nothing created.

The good parameters and inputs are test_bad_input_matrix's, whose matrix checks the same
destinations' messages at the end of the run.
"""

import re
import shutil
import subprocess
from contextlib import contextmanager
from pathlib import Path

import pytest
import test_bad_input_matrix
from immutable_files import immutable
from test_bad_input_matrix import (
    ALGORITHMS,
    FILE_OUTPUTS,
    FOLDER_OUTPUTS,
    LAYER_OUTPUTS,
    MODELS,
    RASTER_OUTPUTS,
    parameters_of,
    snapshot,
)

inputs = test_bad_input_matrix.inputs  # the fixture of the matrix's inputs

OUTPUTS = [
    (algorithm, name)
    for kinds in (LAYER_OUTPUTS, RASTER_OUTPUTS, FILE_OUTPUTS, FOLDER_OUTPUTS)
    for algorithm, names in kinds.items()
    if algorithm not in MODELS
    for name in names
]
# Outputs named by a file's extension (a folder takes any name).
FILE_NAMED_OUTPUTS = [(algorithm, name) for algorithm, name in OUTPUTS if name not in FOLDER_OUTPUTS.get(algorithm, [])]
GEOTIFF_ONLY = r"the raster output {path} is written as a GeoTIFF, not as \{extension}: give it the extension \.tif"
UNKNOWN_EXTENSION = {
    "sink": r"no vector format has the extension \.xyz \({path}\): give the file the extension \.gpkg",
    "rasterDestination": GEOTIFF_ONLY.replace("{extension}", ".xyz"),
    "fileDestination": r"the file is written as .* \(\*\.(2dm|json|html|xml)\), not as \.xyz \({path}\): "
    r"give it the extension \.(2dm|json|html|glb)",
}
# Each case: the destination's folder (made by the block, which yields the folder and the file
# name) and the reason the message gives after "cannot write <file>: ".
REASONS = {
    "missing-folder": "the folder {folder} does not exist: create it or choose another output",
    "file-as-folder": "{folder} is a file, not a folder: choose an output inside a folder",
    "read-only-file-system": "the folder {folder} is on a read-only file system: choose another folder",
    "immutable-folder": r"permission denied \(Operation not permitted\): choose a folder you may write in",
}


@contextmanager
def read_only_file_system(folder):
    """``folder``, an empty read-only tmpfs for the block: root may not write in it either (root
    ignores permissions); skipped where mounting is not allowed."""
    folder.mkdir()
    mount = shutil.which("mount")
    if (
        mount is None
        or subprocess.run(
            [mount, "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(folder)], capture_output=True
        ).returncode
        != 0
    ):
        pytest.skip("mounting a read-only tmpfs is not allowed here")
    try:
        yield folder
    finally:
        subprocess.run([shutil.which("umount"), str(folder)], check=True)


@contextmanager
def unwritable_folder(case, tmp_path):
    """The folder of ``case`` under ``tmp_path`` for the block."""
    folder = tmp_path / case
    if case == "missing-folder":
        yield folder
    elif case == "file-as-folder":
        folder.write_text("a file")
        yield folder
    elif case == "read-only-file-system":
        with read_only_file_system(folder):
            yield folder
    else:
        folder.mkdir()
        with immutable(folder):
            yield folder


@pytest.fixture
def algorithm_by_id(provider):
    from qgis.core import QgsApplication

    return QgsApplication.processingRegistry().createAlgorithmById


def assert_refused_before_any_work(
    algorithm_by_id, run, context, recording_feedback, algorithm, parameters, name, reason
):
    """``parameters`` are refused for the output ``name`` by the check, by a model step's
    preparation and by ``processing.run``, before the algorithm reports anything."""
    from qgis.core import QgsProcessingException

    instance = algorithm_by_id(f"demsimplifier:{algorithm}")
    expected = rf"{re.escape(instance.parameterDefinition(name).description())} \({name}\): {reason}"
    checked, message = instance.checkParameterValues(parameters, context)
    assert not checked and re.search(expected, message), message
    with pytest.raises(QgsProcessingException, match=expected):
        instance.prepareAlgorithm(parameters, context, recording_feedback)
    with pytest.raises(QgsProcessingException, match=expected):
        run(f"demsimplifier:{algorithm}", parameters, feedback=recording_feedback, context=context)
    assert recording_feedback.progress == [] and recording_feedback.infos == []


def test_the_matrix_has_every_destination_of_every_algorithm(provider):
    from qgis.core import QgsApplication, QgsProcessingModelAlgorithm

    algorithms = [
        a
        for a in QgsApplication.processingRegistry().providerById(provider).algorithms()
        if not isinstance(a, QgsProcessingModelAlgorithm)
    ]
    destinations = [(a.name(), d.name()) for a in algorithms for d in a.destinationParameterDefinitions()]
    assert sorted(OUTPUTS) == sorted(destinations)


@pytest.mark.parametrize("case", REASONS)
@pytest.mark.parametrize("algorithm, name", OUTPUTS)
def test_an_output_that_cannot_be_written_is_refused_before_any_work(
    algorithm_by_id, run, context, recording_feedback, inputs, tmp_path, algorithm, name, case
):
    out = tmp_path / "out"
    out.mkdir()
    with unwritable_folder(case, tmp_path) as folder:
        path = folder / f"o{Path(ALGORITHMS[algorithm][name]).suffix}"
        parameters = parameters_of(algorithm, {name: str(path)}, {**inputs, "out": str(out)})
        before = snapshot(inputs["inputs"], tmp_path)
        reason = "cannot write {path}: " + REASONS[case]
        escaped = {"path": re.escape(str(path)), "folder": re.escape(str(folder))}
        assert_refused_before_any_work(
            algorithm_by_id, run, context, recording_feedback, algorithm, parameters, name, reason.format(**escaped)
        )
        assert snapshot(inputs["inputs"], tmp_path) == before


@pytest.mark.parametrize("algorithm, name", FILE_NAMED_OUTPUTS)
def test_an_output_of_an_unknown_extension_is_refused_before_any_work(
    algorithm_by_id, run, context, recording_feedback, inputs, tmp_path, algorithm, name
):
    path = tmp_path / "o.xyz"
    parameters = parameters_of(algorithm, {name: str(path)}, {**inputs, "out": str(tmp_path)})
    instance = algorithm_by_id(f"demsimplifier:{algorithm}")  # owns the definition
    kind = instance.parameterDefinition(name).type()
    before = snapshot(inputs["inputs"], tmp_path)
    assert_refused_before_any_work(
        algorithm_by_id,
        run,
        context,
        recording_feedback,
        algorithm,
        parameters,
        name,
        UNKNOWN_EXTENSION[kind].format(path=re.escape(str(path))),
    )
    assert snapshot(inputs["inputs"], tmp_path) == before


@pytest.mark.parametrize("extension", [".asc", ".img", ".vrt"])
@pytest.mark.parametrize("algorithm, name", [(a, name) for a, names in RASTER_OUTPUTS.items() for name in names])
def test_a_raster_output_in_another_gdal_format_is_refused_before_any_work(
    algorithm_by_id, run, context, recording_feedback, inputs, tmp_path, algorithm, name, extension
):
    """GDAL writes these formats, the algorithms only GeoTIFF: converting is the user's step."""
    path = tmp_path / f"o{extension}"
    parameters = parameters_of(algorithm, {name: str(path)}, {**inputs, "out": str(tmp_path)})
    before = snapshot(inputs["inputs"], tmp_path)
    reason = GEOTIFF_ONLY.format(path=re.escape(str(path)), extension=extension)
    assert_refused_before_any_work(
        algorithm_by_id, run, context, recording_feedback, algorithm, parameters, name, reason
    )
    assert snapshot(inputs["inputs"], tmp_path) == before


@pytest.mark.parametrize(
    "file, reason", [("missing-folder/o.gpkg", REASONS["missing-folder"]), ("o.xyz", UNKNOWN_EXTENSION["sink"])]
)
def test_the_dialogs_output_definition_is_checked_as_a_path(algorithm_by_id, context, inputs, tmp_path, file, reason):
    """The dialog gives a layer output as a ``QgsProcessingOutputLayerDefinition``."""
    from qgis.core import QgsProcessingOutputLayerDefinition

    path = tmp_path / file
    parameters = parameters_of("sampledem", {}, {**inputs, "out": str(tmp_path)})
    parameters["OUTPUT"] = QgsProcessingOutputLayerDefinition(str(path), context.project())
    checked, message = algorithm_by_id("demsimplifier:sampledem").checkParameterValues(parameters, context)
    escaped = {"path": re.escape(str(path)), "folder": re.escape(str(path.parent))}
    assert not checked and re.search(reason.format(**escaped), message), message


@pytest.mark.parametrize("model", sorted(MODELS))
def test_a_models_output_that_cannot_be_written_is_refused_before_its_first_step(
    algorithm_by_id, run, context, recording_feedback, inputs, tmp_path, model
):
    """Without the model's own check, the first steps ran (49 progress reports for "DEM to
    partition TIN") before its TIN step found the missing folder."""
    from qgis.core import QgsProcessingException

    instance = algorithm_by_id(f"demsimplifier:{model}")
    missing = tmp_path / "missing"
    for definition in instance.destinationParameterDefinitions():
        name = definition.name()
        path = missing / f"o{Path(ALGORITHMS[model][name]).suffix}"
        parameters = parameters_of(model, {name: str(path)}, {**inputs, "out": str(tmp_path)})
        expected = (
            rf"\({re.escape(name)}\): cannot write {re.escape(str(path))}: the folder {re.escape(str(missing))} "
            "does not exist"
        )
        checked, message = instance.checkParameterValues(parameters, context)
        assert not checked and re.search(expected, message), message
        with pytest.raises(QgsProcessingException, match=expected):
            run(f"demsimplifier:{model}", parameters, feedback=recording_feedback, context=context)
        assert recording_feedback.progress == [] and recording_feedback.infos == []
        assert not missing.exists()
