"""demsimplifier:terraintiles, "DEM to Cesium terrain tiles": its declarations, a pyramid of the
bundled Front Range DEM through processing.run and through qgis_process, and its refusals."""

import inspect
import json

import pytest
from pyramid_layout import assert_pyramid_layout, dem_bounds, tiles_on_disk
from sample_dems import FRONT_RANGE

from dem_simplifier.core.terrain_tiles import default_max_zoom, write_pyramid

ALGORITHM = "demsimplifier:terraintiles"
TOLERANCE = 10.0
# The Front Range DEM's 0.00083° cells match level 10's samples (180° / 2^10 / 217 = 0.00081°).
FRONT_RANGE_MAX_ZOOM = 10
# Parameters that are write_pyramid's keywords, by name.
CORE_KEYWORDS = {
    "MIN_ZOOM": "min_zoom",
    "NODATA_MODE": "nodata_mode",
    "VERTEX_NORMALS": "normals",
    "METADATA": "metadata",
    "MEMORY_LIMIT": "memory_limit",
    "WORKERS": "workers",
    "DASK_SCHEDULER": "scheduler",
}


@pytest.fixture
def algorithm(provider):
    from qgis.core import QgsApplication

    return QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)


def test_parameters_take_the_cores_defaults(algorithm):
    from dem_simplifier.core.dem_options import NODATA_MODE

    defaults = {name: p.default for name, p in inspect.signature(write_pyramid).parameters.items()}
    for name, keyword in CORE_KEYWORDS.items():
        default = algorithm.parameterDefinition(name).defaultValue()
        if name == "NODATA_MODE":
            default = NODATA_MODE[default][0]
        assert default == defaults[keyword], name
    assert algorithm.parameterDefinition("MAX_ZOOM").defaultValue() == -1  # default_max_zoom
    assert algorithm.parameterDefinition("OUTPUT").type() == "folderDestination"
    assert {output.name() for output in algorithm.outputDefinitions()} == {"OUTPUT", "TILE_COUNT", "LEVELS", "BYTES"}


def test_the_front_range_becomes_a_pyramid_to_the_level_of_its_cells(run, recording_feedback, tmp_path):
    assert default_max_zoom(str(FRONT_RANGE)) == FRONT_RANGE_MAX_ZOOM
    folder = tmp_path / "tiles"
    results = run(
        ALGORITHM,
        {"INPUT": str(FRONT_RANGE), "BAND": 1, "TOLERANCE": TOLERANCE, "OUTPUT": str(folder)},
        feedback=recording_feedback,
    )

    layer, tiles = assert_pyramid_layout(folder, dem_bounds(FRONT_RANGE), 0, FRONT_RANGE_MAX_ZOOM)
    assert results["OUTPUT"] == str(folder)
    assert results["TILE_COUNT"] == len(tiles)
    assert results["LEVELS"] == FRONT_RANGE_MAX_ZOOM + 1 == len(layer["available"])
    assert results["BYTES"] == sum(path.stat().st_size for path in folder.rglob("*.terrain"))
    assert layer["extensions"] == ["metadata"], "metadata by default, no normals"
    # Every level is made within its error as measured (on GDAL >= 3.13 the DEM has cells at
    # levels 0-3 too, where a 7-cell triangle can sag more than the error).
    assert all(entry["maxError"] <= entry["error"] for entry in layer["metadata"]["levels"])
    # Every level's error is said in the log, ε at the most detailed.
    levels = [line for line in recording_feedback.infos if line.startswith("Terrain tiles: level ")]
    assert len(levels) == FRONT_RANGE_MAX_ZOOM + 1
    assert levels[0].startswith(f"Terrain tiles: level {FRONT_RANGE_MAX_ZOOM}:") and " of 10 m" in levels[0]
    assert recording_feedback.progress[-1] == 100


def test_qgis_process_writes_the_levels_asked_for(qgis_process, tmp_path):
    folder = tmp_path / "tiles"
    completed = qgis_process(
        ALGORITHM,
        f"INPUT={FRONT_RANGE}",
        "BAND=1",
        f"TOLERANCE={TOLERANCE}",
        "MIN_ZOOM=7",
        "MAX_ZOOM=9",
        "VERTEX_NORMALS=true",
        "METADATA=false",
        f"OUTPUT={folder}",
    )

    assert completed.returncode == 0, completed.stderr
    results = json.loads(completed.stdout)["results"]
    layer, tiles = assert_pyramid_layout(folder, dem_bounds(FRONT_RANGE), 7, 9)
    assert {level for level, _, _ in tiles} == set(range(10)), "levels 7 to 9 and, below, their ancestors"
    assert results["TILE_COUNT"] == len(tiles) and results["LEVELS"] == 3
    assert layer["extensions"] == ["octvertexnormals"]


def test_a_bad_tolerance_or_zoom_range_is_refused_and_nothing_is_written(run, tmp_path):
    from qgis.core import QgsProcessingException

    base = {"INPUT": str(FRONT_RANGE), "BAND": 1, "OUTPUT": str(tmp_path / "tiles")}
    with pytest.raises(QgsProcessingException, match=r"set TOLERANCE to the largest vertical error"):
        run(ALGORITHM, {**base, "TOLERANCE": 0})
    with pytest.raises(QgsProcessingException, match=r"zoom levels run from 0 to \d+ with the minimum at most"):
        run(ALGORITHM, {**base, "TOLERANCE": TOLERANCE, "MIN_ZOOM": 9, "MAX_ZOOM": 8})
    assert list(tmp_path.iterdir()) == []


def test_a_cancel_leaves_the_pyramid_there_before(run, tmp_path, qgis_app):
    from qgis.core import QgsProcessingException, QgsProcessingFeedback

    folder = tmp_path / "tiles"
    parameters = {"INPUT": str(FRONT_RANGE), "BAND": 1, "TOLERANCE": TOLERANCE, "MAX_ZOOM": 8, "OUTPUT": str(folder)}
    run(ALGORITHM, {**parameters, "MIN_ZOOM": 8})
    before = {path: path.read_bytes() for path in folder.rglob("*") if path.is_file()}

    feedback = QgsProcessingFeedback()
    feedback.progressChanged.connect(lambda percent: percent > 0 and feedback.cancel())
    with pytest.raises(QgsProcessingException, match="Cancelled: no output was written"):
        run(ALGORITHM, parameters, feedback=feedback)
    assert {path: path.read_bytes() for path in folder.rglob("*") if path.is_file()} == before
    assert {level for level, _, _ in tiles_on_disk(folder)} == set(range(9))
    assert [path.name for path in tmp_path.iterdir()] == ["tiles"], "no staged folder left behind"


def test_an_unreachable_dask_scheduler_is_refused_and_nothing_is_written(algorithm, run, tmp_path, monkeypatch):
    from qgis.core import QgsProcessingException

    from dem_simplifier.plugin.compat import PARAMETER_ADVANCED

    definition = algorithm.parameterDefinition("DASK_SCHEDULER")
    assert definition.type() == "string" and definition.flags() & PARAMETER_ADVANCED
    assert "Dask scheduler:" in algorithm.shortHelpString()
    assert "beside the terrain tiles folder" in algorithm.shortHelpString()

    pytest.importorskip("distributed", reason="dask.distributed is not installed")
    from dem_simplifier.core.tiles import workers

    monkeypatch.setattr(workers, "CONNECT_SECONDS", 1)
    parameters = {"INPUT": str(FRONT_RANGE), "BAND": 1, "TOLERANCE": TOLERANCE, "OUTPUT": str(tmp_path / "tiles")}
    with pytest.raises(QgsProcessingException, match="^Cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'"):
        run(ALGORITHM, {**parameters, "MIN_ZOOM": 9, "DASK_SCHEDULER": "tcp://127.0.0.1:9"})
    assert list(tmp_path.iterdir()) == []
