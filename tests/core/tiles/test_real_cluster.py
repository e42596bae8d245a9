"""Tiled runs on a real Dask cluster (tests/dask_cluster.py): a scheduler and two worker processes
that import the installed wheel, not the checkout; the TIN they make, for simplify_raster here and
for the installed dem-simplifier command, is the one this process makes alone; a worker killed
mid-run leaves either that TIN or a clean failure, and so does a lost scheduler."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dask_cluster import DaskCluster, wheel_cluster
from gpkg_checks import read_tin
from installed_wheel import InstalledWheel
from terrain import fractal_terrain
from tile_checks import assert_conforming, triangle_set
from tin_checks import assert_within

from dem_simplifier.core.constraints.lines import Breakline, Constraints, FlatArea
from dem_simplifier.core.dem_options import SimplifyOptions
from dem_simplifier.core.dem_tin import RasterDem, simplify_dem
from dem_simplifier.core.errors import Cancelled, DemSimplifierError, InputError
from dem_simplifier.core.outputs import write_geotiff
from dem_simplifier.core.sampling import read_dem
from dem_simplifier.core.tiles import MemorySink, RasterSource, simplify_raster
from dem_simplifier.core.tiles.raster_tin import SEAM_PROGRESS

pytest.importorskip("distributed", reason="dask.distributed is not installed")
# A cluster takes 3-7 s to start (a venv with the wheel, a scheduler, two workers), a run 4-7 s.
pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[3]
GEOTRANSFORM = (500000.0, 10.0, 0.0, 4200000.0, 0.0, -10.0)
TOLERANCE = 10.0
# 600² cells in 3 x 3 tiles.
TILE_SIZE = 210


@pytest.fixture(scope="module")
def cluster(wheel, tmp_path_factory):
    with wheel_cluster(wheel, tmp_path_factory.mktemp("dask")) as cluster:
        yield cluster


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    path = tmp_path_factory.mktemp("dem") / "dem.tif"
    write_geotiff(path, fractal_terrain(1025, seed=5)[:600, :600], GEOTRANSFORM)
    return path


@pytest.fixture(scope="module")
def alone(dem):
    """The TIN this process makes alone, tile after tile."""
    sink = MemorySink()
    result = simplify_raster(dem, TOLERANCE, tile_size=TILE_SIZE, workers=1, sinks=[sink])
    assert result.tile_count == 9
    return sink.tin(result)


def tiled_on(cluster, dem, **options):
    sink = MemorySink()
    result = simplify_raster(dem, TOLERANCE, tile_size=TILE_SIZE, client=cluster.address, sinks=[sink], **options)
    return result, sink.tin(result)


def assert_same_tin(dem, tin, alone):
    """The cluster's TIN is this process's: the same triangles (tiles are seamed the same whatever
    order they arrive in), and within ε and conforming by the independent checks."""
    assert triangle_set(tin.vertices[tin.triangles]) == triangle_set(alone.vertices[alone.triangles])
    np.testing.assert_array_equal(np.unique(tin.vertices, axis=0), np.unique(alone.vertices, axis=0))
    grid = read_dem(dem)
    assert_within(grid, tin, TOLERANCE)
    assert_conforming(grid, tin)


def test_the_scheduler_and_workers_import_the_installed_wheel(cluster):
    def imported():
        return __import__("dem_simplifier").__file__

    venv = cluster.installed.python.parent.parent
    files = [*cluster.client.run(imported).values(), cluster.client.run_on_scheduler(imported)]
    assert len(files) == 3
    for file in map(Path, files):
        assert file.is_relative_to(venv) and not file.resolve().is_relative_to(REPO), file


def test_a_cluster_without_the_library_is_refused_before_any_output(tmp_path, dem):
    # This venv has dask but not dem_simplifier (the tests reach the checkout through a link).
    without = InstalledWheel(python=Path(sys.executable), bin=Path(sys.executable).parent)
    output = tmp_path / "out" / "tin.gpkg"
    output.parent.mkdir()
    with DaskCluster(without, tmp_path / "cluster") as cluster:
        with pytest.raises(InputError) as raised:
            tiled_on(cluster, dem, output=output)
        workers = sorted(cluster.workers())
    assert str(raised.value).startswith(
        "the Dask cluster cannot import dem_simplifier on the scheduler (No module named 'dem_simplifier'), "
        f"worker {workers[0]} ("
    )
    assert 'pip install "dem-simplifier[dask]"' in str(raised.value)
    assert not any(output.parent.iterdir())


def test_a_tiled_run_on_the_cluster_makes_the_tin_made_alone(cluster, dem, alone):
    result, tin = tiled_on(cluster, dem)
    assert result.workers == 2 and result.tile_count == 9
    assert result.within_tolerance and result.max_error <= TOLERANCE
    assert_same_tin(dem, tin, alone)


def test_a_constrained_run_on_the_cluster_makes_the_tin_made_alone(cluster, dem):
    # A hard line across two seams and a lake over a seam crossing (grid coordinates).
    theta = np.linspace(0, 2 * np.pi, 13)[:-1]
    lake = FlatArea(2, ((TILE_SIZE + 9 * np.cos(theta), TILE_SIZE + 0.5 + 7 * np.sin(theta)),), None)
    line = Breakline(1, np.array([20.0, 300.5, 580.0]), np.array([30.0, 250.25, 560.0]), None, True)
    constraints = Constraints(breaklines=(line,), flat_areas=(lake,))
    tins = []
    for options in (dict(workers=1), dict(scheduler=cluster.address)):
        sink = MemorySink()
        run = simplify_dem(
            RasterDem(RasterSource.open(dem)),
            SimplifyOptions(TOLERANCE, tile_size=TILE_SIZE, **options),
            sinks=[sink],
            constraints=constraints,
        )
        assert run.tin.tile_count == 9 and run.tin.max_error <= TOLERANCE
        tins.append(sink.tin(run.tin))
    assert run.tin.workers == 2
    alone, on_dask = tins
    assert triangle_set(on_dask.vertices[on_dask.triangles]) == triangle_set(alone.vertices[alone.triangles])


def test_the_installed_command_line_on_the_cluster_writes_the_tin_made_alone(cluster, dem, alone, tmp_path):
    output = tmp_path / "tin.gpkg"
    completed = subprocess.run(
        [cluster.installed.bin / "dem-simplifier", "simplify", dem, "-e", str(TOLERANCE), "-o", output]
        + ["--tile-size", str(TILE_SIZE), "--dask-scheduler", cluster.address, "--json"],
        env=cluster.environment,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert completed.returncode == 0, completed.stderr[-2000:]
    assert json.loads(completed.stdout)["TILE_COUNT"] == 9 and "on 2 Dask worker(s)" in completed.stderr
    corners, _ = read_tin(output)
    assert triangle_set(corners) == triangle_set(alone.vertices[alone.triangles])


def test_a_worker_killed_mid_run_leaves_the_tin_made_alone_or_a_clean_failure(cluster, dem, alone, tmp_path):
    killed = []

    def kill_after_the_first_tile(percent):
        # On Dask the progress moves past the seams' share only as tiles come back.
        if percent > SEAM_PROGRESS and not killed:
            killed.append(cluster.kill_a_busy_worker())

    output = tmp_path / "tin.gpkg"
    output.write_bytes(b"the previous run's file")
    try:
        try:
            _, tin = tiled_on(cluster, dem, progress=kill_after_the_first_tile, output=output)
        except DemSimplifierError as error:
            assert_clean_failure(error, output)
        else:
            assert_same_tin(dem, tin, alone)
            assert output.read_bytes()[:16] == b"SQLite format 3\0"
        assert len(killed) == 1
    finally:
        cluster.replace_killed_workers()


def test_a_cancel_mid_run_stops_the_tasks_and_writes_nothing(cluster, dem, tmp_path):
    tiles_back = []
    with pytest.raises(Cancelled):
        tiled_on(
            cluster,
            dem,
            output=tmp_path / "tin.gpkg",
            progress=lambda percent: percent > SEAM_PROGRESS and tiles_back.append(percent),
            is_cancelled=lambda: bool(tiles_back),
        )
    assert tiles_back and list(tmp_path.iterdir()) == []
    cluster.wait_until_idle()


def test_a_worker_killed_mid_run_without_retries_fails_cleanly(wheel, tmp_path_factory, dem, tmp_path):
    killed = []

    def kill_after_the_first_tile(percent):
        if percent > SEAM_PROGRESS and not killed:
            killed.append(cluster.kill_a_busy_worker())

    output = tmp_path / "tin.gpkg"
    output.write_bytes(b"the previous run's file")
    with wheel_cluster(wheel, tmp_path_factory.mktemp("dask_without_retries"), allowed_failures=0) as cluster:
        with pytest.raises(DemSimplifierError) as raised:
            tiled_on(cluster, dem, progress=kill_after_the_first_tile, output=output)
    assert_clean_failure(raised.value, output)


def test_the_scheduler_killed_mid_run_fails_the_run_cleanly(wheel, tmp_path_factory, dem, tmp_path):
    killed = []

    def kill_after_the_first_tile(percent):
        if percent > SEAM_PROGRESS and not killed:
            killed.append(cluster.kill_scheduler())

    output = tmp_path / "tin.gpkg"
    output.write_bytes(b"the previous run's file")
    with wheel_cluster(wheel, tmp_path_factory.mktemp("dask_losing_its_scheduler")) as cluster:
        with pytest.raises(
            InputError, match=f"^the Dask scheduler at {cluster.address} dropped the run's tasks"
        ) as raised:
            tiled_on(cluster, dem, progress=kill_after_the_first_tile, output=output)
    assert_clean_failure(raised.value, output, "")


def assert_clean_failure(error, output, starts="tile "):
    """One message (naming the tile) that says what happened, and the destination as it was."""
    message = str(error)
    assert "\n" not in message
    assert message.startswith(starts) and "Dask " in message, message
    assert output.read_bytes() == b"the previous run's file"
    assert [path.name for path in output.parent.iterdir()] == [output.name]
