"""demsimplifier:simplifydem through qgis_process with DASK_SCHEDULER on a real Dask cluster
(tests/dask_cluster.py: a scheduler and two workers importing the installed wheel, not the plugin
folder): the TIN is the one the library makes alone, and a worker killed mid-run leaves either
that TIN or one clear error with the destination as it was."""

import os
import selectors
import subprocess
import sysconfig
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from dask_cluster import wheel_cluster
from gpkg_checks import flagged_edges, read_tin
from osgeo import osr
from process_checks import QGIS_PROCESS, plugin_environment
from terrain import fractal_terrain
from test_simplifydem import ALGORITHM
from test_simplifydem_constraints import UTM, geopackage_layer
from tile_checks import conformity_defects, grid_vertices, triangle_set
from tin_checks import measure_tin

from dem_simplifier.core.outputs import write_geotiff
from dem_simplifier.core.sampling import read_dem
from dem_simplifier.core.tiles import MemorySink, simplify_raster

pytest.importorskip("distributed", reason="dask.distributed is not installed")
# A cluster takes 3-7 s to start, a qgis_process run 6-10 s.
pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
GEOTRANSFORM = (500000.0, 10.0, 0.0, 4200000.0, 0.0, -10.0)
TOLERANCE = 10.0
# 600² cells in 3 x 3 tiles.
TILE_SIZE = 210
# qgis_process prints its progress as 0...10...20...: past 10 %, a tile is back (the seams take 5 %).
FIRST_TILE_BACK = "0...10..."
RUN_SECONDS = 300


@pytest.fixture(scope="module")
def cluster(wheel, tmp_path_factory):
    with wheel_cluster(wheel, tmp_path_factory.mktemp("dask")) as cluster:
        yield cluster


@pytest.fixture(scope="module")
def dask_qgis_process(tmp_path_factory):
    """The environment of a headless qgis_process with the checkout as plugin dem_simplifier and
    this venv's dask.distributed on its PYTHONPATH (QGIS's Python is the system's)."""
    root = tmp_path_factory.mktemp("qgis_process_dask")
    (root / "plugins").mkdir()
    (root / "plugins" / "dem_simplifier").symlink_to(REPO, target_is_directory=True)
    return plugin_environment(root / "plugins", root / "profile", PYTHONPATH=sysconfig.get_path("purelib"))


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    path = tmp_path_factory.mktemp("dem") / "dem.tif"
    write_geotiff(path, fractal_terrain(1025, seed=5)[:600, :600], GEOTRANSFORM)
    return path


@pytest.fixture(scope="module")
def alone(dem):
    """The triangles the library makes alone, tile after tile, in this process."""
    sink = MemorySink()
    result = simplify_raster(dem, TOLERANCE, tile_size=TILE_SIZE, workers=1, sinks=[sink])
    tin = sink.tin(result)
    return triangle_set(tin.vertices[tin.triangles])


class Run:
    """qgis_process run simplifydem on the cluster (in one process without one), with further
    ``parameters`` (``NAME=value``), started; as a context manager, killed at the
    block's end if it is still running.  ``stdout`` is what it printed there so far (its progress,
    then its results), ``stderr`` what it printed there once it ended."""

    def __init__(self, environment, cluster, dem, output, *parameters):
        self.process = subprocess.Popen(
            [
                QGIS_PROCESS,
                "run",
                ALGORITHM,
                "--",
                f"INPUT={dem}",
                "BAND=1",
                f"TOLERANCE={TOLERANCE}",
                f"TILE_SIZE={TILE_SIZE}",
                f"DASK_SCHEDULER={cluster.address}" if cluster is not None else "WORKERS=1",
                f"OUTPUT={output}",
                *parameters,
            ],
            env=environment,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        self.stdout = self.stderr = ""

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        if self.process.poll() is None:
            self.process.kill()
        self.process.communicate(timeout=RUN_SECONDS)

    def read_until(self, text):
        """Read stdout until it holds ``text``, the run ends or RUN_SECONDS pass; whether it does."""
        read, deadline = b"", time.monotonic() + RUN_SECONDS
        with selectors.DefaultSelector() as selector:
            selector.register(self.process.stdout, selectors.EVENT_READ)
            while text not in self.stdout and time.monotonic() < deadline:
                if selector.select(timeout=1):
                    chunk = os.read(self.process.stdout.fileno(), 4096)
                    if not chunk:
                        break
                    read += chunk
                    self.stdout = read.decode(errors="replace")
        return text in self.stdout

    def finish(self):
        """Wait for the run to end (RUN_SECONDS at most); returns its exit code."""
        stdout, stderr = self.process.communicate(timeout=RUN_SECONDS)
        self.stdout += stdout.decode(errors="replace")
        self.stderr = stderr.decode(errors="replace")
        return self.process.returncode

    def kill_a_worker_once_a_tile_is_back(self, cluster):
        assert self.read_until(FIRST_TILE_BACK), self.stdout[-2000:]
        cluster.kill_a_busy_worker()


def assert_the_tin_made_alone(dem, output, alone):
    """The written TIN has the library's triangles, and is within ε and conforming by the
    independent checks."""
    corners, rows = read_tin(output)
    assert triangle_set(corners) == alone
    assert measure_tin(dem, corners, rows).max_error <= TOLERANCE
    triangles = np.array([[row["v1"], row["v2"], row["v3"]] for row in rows])
    vertices = np.zeros((triangles.max() + 1, 3))
    vertices[triangles.ravel()] = corners.reshape(-1, 3)
    cols, grid_rows = grid_vertices(read_dem(dem), SimpleNamespace(vertices=vertices))
    assert not any(conformity_defects(cols, grid_rows, triangles).values())


def test_simplifydem_on_the_cluster_writes_the_tin_made_alone(dask_qgis_process, cluster, dem, alone, tmp_path):
    output = tmp_path / "tin.gpkg"
    with Run(dask_qgis_process, cluster, dem, output) as run:
        assert run.finish() == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert "on 2 Dask worker(s)" in run.stdout and "TILE_COUNT:\t9" in run.stdout
    assert_the_tin_made_alone(dem, output, alone)


def test_simplifydem_with_constraints_on_the_cluster_writes_the_tin_made_in_one_process(
    dask_qgis_process, cluster, tmp_path
):
    # A river across two seams and a lake over a seam crossing, in the DEM's CRS.
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(UTM)
    dem = tmp_path / "utm.tif"
    write_geotiff(dem, fractal_terrain(1025, seed=5)[:600, :600], GEOTRANSFORM, crs_wkt=srs.ExportToWkt())
    x0, dx, _, y0, _, dy = GEOTRANSFORM
    theta = np.linspace(0, 2 * np.pi, 13)[:-1]
    river = [(20, 30), (300.5, 250.25), (580, 560)]
    shore = [(TILE_SIZE + 9 * np.cos(t), TILE_SIZE + 0.5 + 7 * np.sin(t)) for t in theta]
    river_wkt, lake_wkt = (
        ", ".join(f"{x0 + (c + 0.5) * dx} {y0 + (r + 0.5) * dy}" for c, r in cells)
        for cells in (river, shore + shore[:1])
    )
    constraints = [
        f"BREAKLINES={geopackage_layer(tmp_path / 'river.gpkg', 'LineString', [f'LINESTRING ({river_wkt})'])}",
        f"FLAT_AREAS={geopackage_layer(tmp_path / 'lake.gpkg', 'Polygon', [f'POLYGON (({lake_wkt}))'])}",
    ]
    tins = []
    for on in (cluster, None):
        output = tmp_path / f"tin_{'dask' if on else 'alone'}.gpkg"
        with Run(dask_qgis_process, on, dem, output, *constraints) as run:
            assert run.finish() == 0, run.stdout[-2000:] + run.stderr[-2000:]
        assert ("on 2 Dask worker(s)" if on else "on 1 process(es)") in run.stdout
        tins.append(read_tin(output))
    (dask_corners, dask_rows), (alone_corners, alone_rows) = tins
    assert triangle_set(dask_corners) == triangle_set(alone_corners)
    marked = flagged_edges(dask_corners, dask_rows, "constraint")
    assert marked and marked == flagged_edges(alone_corners, alone_rows, "constraint")


def test_a_worker_killed_mid_run_leaves_the_tin_made_alone_or_a_clean_failure(
    dask_qgis_process, cluster, dem, alone, tmp_path
):
    output = tmp_path / "tin.gpkg"
    previous_run(dem, output)
    before = output.read_bytes()
    try:
        with Run(dask_qgis_process, cluster, dem, output) as run:
            run.kill_a_worker_once_a_tile_is_back(cluster)
            code = run.finish()
    finally:
        cluster.replace_killed_workers()
    if code == 0:
        assert_the_tin_made_alone(dem, output, alone)
    else:
        assert_clean_failure(run, output, before)


def test_a_worker_killed_mid_run_without_retries_fails_cleanly(
    dask_qgis_process, wheel, tmp_path_factory, dem, tmp_path
):
    output = tmp_path / "tin.gpkg"
    previous_run(dem, output)
    before = output.read_bytes()
    with wheel_cluster(wheel, tmp_path_factory.mktemp("dask_without_retries"), allowed_failures=0) as cluster:
        with Run(dask_qgis_process, cluster, dem, output) as run:
            run.kill_a_worker_once_a_tile_is_back(cluster)
            assert run.finish() != 0
    assert_clean_failure(run, output, before)


def previous_run(dem, output):
    """A TIN at ``output``, as an earlier run left it (a coarser one)."""
    simplify_raster(dem, 5 * TOLERANCE, tile_size=TILE_SIZE, workers=1, output=output)


def assert_clean_failure(run, output, before):
    """One error naming the tile and the lost worker, no traceback, the destination as it was."""
    printed = run.stdout + run.stderr
    assert "Traceback" not in printed, printed[-3000:]
    # qgis_process prints an algorithm's error as it is raised, reported and returned: one message, thrice.
    errors = {line.removeprefix("ERROR:\t") for line in printed.splitlines() if "Dask worker running it died" in line}
    assert len(errors) == 1 and next(iter(errors)).startswith("Tile "), printed[-3000:]
    assert output.read_bytes() == before
    assert [path.name for path in output.parent.iterdir()] == [output.name]
