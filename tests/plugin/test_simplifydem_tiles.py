"""demsimplifier:simplifydem's tiled runs: MEMORY_LIMIT, TILE_SIZE, WORKERS, DASK_SCHEDULER and
TILE_COUNT through processing.run, read back from the layers, and bad input refused before any
output exists."""

import numpy as np
import pytest
from huge_rasters import huge_vrt
from osgeo import ogr
from terrain import fractal_terrain
from test_simplifydem import ALGORITHM, measure_tin, read_tin, simplify
from tile_checks import conformity_defects, corrupt_block

GEOTRANSFORM = (300000.0, 5.0, 0.0, 5000000.0, 0.0, -5.0)


@pytest.fixture
def dem(make_geotiff):
    z = fractal_terrain(257, seed=9)
    z[100:140, 20:90] = -9999.0  # a lake across the seams
    return make_geotiff("dem.tif", z, GEOTRANSFORM, nodata=-9999.0)


def test_tiled_parameters_are_advanced_with_automatic_defaults_and_help(provider):
    from qgis.core import QgsApplication

    from dem_simplifier.plugin.compat import PARAMETER_ADVANCED

    algorithm = QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)
    help_text = algorithm.shortHelpString()
    for name, default, topic in (
        ("MEMORY_LIMIT", 0, "Memory limit:"),
        ("TILE_SIZE", 0, "Tile size:"),
        ("WORKERS", 0, "Workers:"),
        ("DASK_SCHEDULER", "", "Dask scheduler:"),
        ("MAX_HOURS", 8.0, "Time limit:"),
    ):
        definition = algorithm.parameterDefinition(name)
        assert definition.flags() & PARAMETER_ADVANCED
        assert definition.defaultValue() == default
        assert topic in help_text


def test_tiled_run_is_within_tolerance_and_conforming(run, tmp_path, dem, recording_feedback):
    results = simplify(
        run,
        dem,
        15.0,
        tmp_path / "tin.gpkg",
        feedback=recording_feedback,
        TILE_SIZE=100,
        WORKERS=1,
        OUTPUT_VERTICES=str(tmp_path / "vertices.gpkg"),
        OUTPUT_MESH=str(tmp_path / "tin.2dm"),
    )
    assert results["TILE_COUNT"] == 9
    assert any("Tiled run: a tile size of 100 cells was given" in info for info in recording_feedback.infos)
    # 257 cells at most 100 a side: tiles of up to 87 sharing their seams, and the log says why not 100.
    assert any(
        "3 x 3 tiles of up to 87 x 87 cells (not 100: the raster is cut into the fewest tiles of at most 100 "
        "cells a side, made equal" in info
        for info in recording_feedback.infos
    )
    assert not any(name.startswith("REALISM") for name in results)  # no NaN for a realism that was not run
    corners, rows = read_tin(tmp_path / "tin.gpkg")
    assert len(rows) == results["TRIANGLE_COUNT"]
    evaluation = measure_tin(dem, corners, rows)
    assert evaluation.max_error <= 15.0 and evaluation.n_outside_triangles == 0
    assert results["MAX_ERROR"] == pytest.approx(evaluation.max_error)
    triangles = np.array([[row["v1"], row["v2"], row["v3"]] for row in rows])
    vertices = ogr.Open(str(tmp_path / "vertices.gpkg"))
    points = {f.GetField("vertex_id"): (f.GetField("col"), f.GetField("row")) for f in vertices.GetLayer(0)}
    assert sorted(points) == list(range(results["VERTEX_COUNT"]))
    cols, grid_rows = np.array([points[i] for i in range(len(points))]).T
    assert not any(conformity_defects(cols, grid_rows, triangles).values())


def test_raster_above_the_memory_limit_is_tiled(run, tmp_path, make_geotiff, recording_feedback):
    dem = make_geotiff("large.tif", fractal_terrain(2049, seed=1)[:1300, :1300] * 0.1, GEOTRANSFORM)
    results = simplify(run, dem, 8.0, tmp_path / "tin.gpkg", feedback=recording_feedback, MEMORY_LIMIT=140, WORKERS=1)
    assert results["TILE_COUNT"] > 1
    assert any("above the memory limit of 0.1 GiB" in info for info in recording_feedback.infos)
    corners, rows = read_tin(tmp_path / "tin.gpkg")
    assert measure_tin(dem, corners, rows).max_error <= 8.0


def test_cancel_during_a_tiled_run_leaves_no_output(run, tmp_path, dem):
    from qgis.core import QgsProcessingException, QgsProcessingFeedback

    feedback = QgsProcessingFeedback()
    feedback.progressChanged.connect(lambda progress: progress > 10 and feedback.cancel())
    outputs = tmp_path / "out"
    outputs.mkdir()
    with pytest.raises(QgsProcessingException, match="Cancelled"):
        simplify(
            run,
            dem,
            5.0,
            outputs / "tin.gpkg",
            feedback=feedback,
            TILE_SIZE=64,
            WORKERS=2,
            OUTPUT_VERTICES=str(outputs / "vertices.gpkg"),
            OUTPUT_MESH=str(outputs / "tin.2dm"),
        )
    assert list(outputs.iterdir()) == []


@pytest.mark.parametrize(
    "parameters, message",
    [
        ({"TILE_SIZE": 2}, "at least 3 cells a side.*TILE_SIZE"),
        ({"MEMORY_LIMIT": 1}, r"memory limit of 1 MiB .* raise it to at least \d+ MiB"),
        ({"TILE_SIZE": 64, "METHOD": 2}, "needs it whole: choose Smallest, Optimized or Greedy"),
        ({"TILE_SIZE": 64, "MAX_VERTICES": 100}, "set Maximum vertices to 0"),
    ],
)
def test_bad_tiled_input_is_refused_before_any_output(run, tmp_path, dem, parameters, message):
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException, match=message):
        simplify(run, dem, 5.0, tmp_path / "tin.gpkg", **parameters)
    assert not (tmp_path / "tin.gpkg").exists()


def test_unreachable_scheduler_is_refused_before_any_output(run, tmp_path, dem, monkeypatch):
    from qgis.core import QgsProcessingException

    pytest.importorskip("distributed", reason="dask.distributed is not installed")
    from dem_simplifier.core.tiles import workers

    monkeypatch.setattr(workers, "CONNECT_SECONDS", 1)
    with pytest.raises(QgsProcessingException, match="Cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'"):
        simplify(run, dem, 5.0, tmp_path / "tin.gpkg", DASK_SCHEDULER="tcp://127.0.0.1:9")
    assert not (tmp_path / "tin.gpkg").exists()


def test_unreadable_raster_is_refused_before_any_output(run, tmp_path):
    from qgis.core import QgsProcessingException

    from dem_simplifier.core.outputs import write_geotiff

    dem = tmp_path / "deflated.tif"
    write_geotiff(dem, fractal_terrain(257, seed=9), GEOTRANSFORM)  # tiled and compressed
    corrupt_block(dem, (0, 0))
    with pytest.raises(QgsProcessingException, match="Cannot read rows 0-.*: the file is damaged at block 0, 0 "):
        simplify(run, dem, 5.0, tmp_path / "tin.gpkg", TILE_SIZE=64)
    assert not (tmp_path / "tin.gpkg").exists()


def test_a_corrupt_block_fails_the_tiled_run_naming_the_tile_and_leaves_no_output(run, tmp_path):
    from qgis.core import QgsProcessingException

    from dem_simplifier.core.outputs import write_geotiff

    dem = tmp_path / "dem.tif"
    write_geotiff(dem, fractal_terrain(2049, seed=3)[:1100, :1100], GEOTRANSFORM)  # 256² blocks
    corrupt_block(dem)  # rows and columns 256-511: inside tile 0,0 only
    outputs = tmp_path / "out"
    outputs.mkdir()
    with pytest.raises(
        QgsProcessingException, match=r"^Tile 0,0 \(rows 0-550, columns 0-550\): cannot read rows 0-551"
    ):
        simplify(
            run,
            dem,
            50.0,
            outputs / "tin.gpkg",
            TILE_SIZE=601,
            WORKERS=2,
            OUTPUT_VERTICES=str(outputs / "vertices.gpkg"),
            OUTPUT_MESH=str(outputs / "tin.2dm"),
        )
    assert list(outputs.iterdir()) == []


def test_tiled_run_through_qgis_process_on_two_workers(qgis_process, tmp_path, dem):
    import json

    completed = qgis_process(
        ALGORITHM,
        f"INPUT={dem}",
        "BAND=1",
        "TOLERANCE=15",
        "TILE_SIZE=100",
        "WORKERS=2",
        f"OUTPUT={tmp_path / 'tin.gpkg'}",
    )
    assert completed.returncode == 0, completed.stderr[-2000:]
    results = json.loads(completed.stdout)["results"]
    assert results["TILE_COUNT"] == 9
    corners, rows = read_tin(tmp_path / "tin.gpkg")
    assert len(rows) == results["TRIANGLE_COUNT"]
    assert measure_tin(dem, corners, rows).max_error <= 15.0


def test_a_raster_that_would_take_days_is_refused_before_any_output(run, tmp_path):
    from qgis.core import QgsProcessingException, QgsProcessingFeedback

    dem = huge_vrt(tmp_path)  # 200 000 x 200 000 cells
    feedback = QgsProcessingFeedback()
    feedback.cancel()  # were the run to start, it would stop at once instead of taking days
    outputs = tmp_path / "out"
    outputs.mkdir()
    with pytest.raises(
        QgsProcessingException,
        match=r"^The tiled run would take 40,000,000,000 cells .* about \d+ h "
        r".*clip the raster .* raise the time limit",
    ):
        simplify(run, dem, 5.0, outputs / "tin.gpkg", feedback=feedback, WORKERS=2)
    assert list(outputs.iterdir()) == []


def test_the_time_limit_is_the_users_to_set(run, tmp_path, dem):
    from qgis.core import QgsProcessingException

    outputs = tmp_path / "out"
    outputs.mkdir()
    with pytest.raises(QgsProcessingException, match=r"longer than the time limit of 1e-06 h: .* raise the time limit"):
        simplify(run, dem, 5.0, outputs / "tin.gpkg", TILE_SIZE=64, WORKERS=1, MAX_HOURS=1e-6)
    assert list(outputs.iterdir()) == []
    results = simplify(run, dem, 5.0, outputs / "tin.gpkg", TILE_SIZE=64, WORKERS=1, MAX_HOURS=0)
    assert results["TILE_COUNT"] > 1
