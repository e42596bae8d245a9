"""write_pyramid on a real Dask cluster (tests/dask_cluster.py): a scheduler and two worker
processes that import the installed wheel and read the levels' rasters beside the output folder
write, file for file and byte for byte, the pyramid this process writes alone; an unreachable
scheduler is refused in one message and nothing is written."""

import pytest
from dask_cluster import wheel_cluster
from sample_dems import FRONT_RANGE

from dem_simplifier.core.errors import InputError
from dem_simplifier.core.terrain_tiles import write_pyramid

pytest.importorskip("distributed", reason="dask.distributed is not installed")
# A cluster takes 3-7 s to start, as in tests/core/tiles/test_real_cluster.py.
pytestmark = pytest.mark.slow

TOLERANCE = 20.0
# Levels 8 to 10 of the Front Range: several tiles at level 10, for both workers.
MIN_ZOOM, MAX_ZOOM = 8, 10


def tile_files(folder):
    """Every file of the pyramid (tiles and layer.json) by its path in the folder, as bytes."""
    return {path.relative_to(folder): path.read_bytes() for path in sorted(folder.rglob("*")) if path.is_file()}


def test_a_cluster_writes_the_pyramid_this_process_writes_alone(wheel, tmp_path):
    alone = write_pyramid(FRONT_RANGE, tmp_path / "alone", TOLERANCE, min_zoom=MIN_ZOOM, max_zoom=MAX_ZOOM, workers=1)
    with wheel_cluster(wheel, tmp_path / "dask") as cluster:
        on_dask = write_pyramid(
            FRONT_RANGE,
            tmp_path / "on_dask",
            TOLERANCE,
            min_zoom=MIN_ZOOM,
            max_zoom=MAX_ZOOM,
            scheduler=cluster.address,
        )
        # The engine's tasks are keyed dem-simplifier-{run}-{index}: Dask's prefix is dem-simplifier.
        prefixes = cluster.client.run_on_scheduler(lambda dask_scheduler: sorted(dask_scheduler.task_prefixes))
    assert "dem-simplifier" in prefixes, f"no task of the engine ran on the cluster: {prefixes}"
    expected, written = tile_files(tmp_path / "alone"), tile_files(tmp_path / "on_dask")
    assert sorted(written) == sorted(expected)
    different = [str(name) for name in expected if written[name] != expected[name]]
    assert not different, f"tiles that differ from this process's: {different}"
    assert on_dask.n_tiles == alone.n_tiles and alone.levels[-1].n_tiles > 1, "tiles for both workers"
    assert [level.max_error for level in on_dask.levels] == [level.max_error for level in alone.levels]


def test_an_unreachable_scheduler_is_refused_and_nothing_is_written(tmp_path, monkeypatch):
    from dem_simplifier.core.tiles import workers

    monkeypatch.setattr(workers, "CONNECT_SECONDS", 1)
    # Port 9 (discard) on the loopback: nothing listens, the connection is refused.
    with pytest.raises(InputError, match=r"cannot reach the Dask scheduler at 'tcp://127\.0\.0\.1:9'") as refused:
        write_pyramid(FRONT_RANGE, tmp_path / "tiles", TOLERANCE, min_zoom=MAX_ZOOM, scheduler="tcp://127.0.0.1:9")
    assert "leave the Dask scheduler empty to use local processes" in str(refused.value)
    assert list(tmp_path.iterdir()) == [], "no pyramid, staged folder or level raster left"
