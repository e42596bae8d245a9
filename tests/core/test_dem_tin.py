"""simplify_dem: the one entry that runs a DEM whole, by patches or in tiles, as the options say."""

from typing import ClassVar

import numpy as np
import pytest
from terrain import fractal_terrain
from tile_checks import triangle_set

from dem_simplifier.core.constraints.conform import ConstrainedTin
from dem_simplifier.core.constraints.lines import FLAT, HARD, Breakline, Constraints, FlatArea
from dem_simplifier.core.dem_options import SimplifyOptions
from dem_simplifier.core.dem_tin import RasterDem, finish_run, simplify_dem, tiling_reason
from dem_simplifier.core.errors import InputError
from dem_simplifier.core.outputs import write_geotiff
from dem_simplifier.core.patches import PatchTin
from dem_simplifier.core.sampling import estimate_memory_bytes, read_dem
from dem_simplifier.core.tiles import MemorySink, RasterSource, RasterTin, raster_tin
from dem_simplifier.core.tin import simplify_grid
from dem_simplifier.core.tin.evaluate import evaluate_tin

GEOTRANSFORM = (500000.0, 10.0, 0.0, 4200000.0, 0.0, -10.0)
SIZE = 65


@pytest.fixture
def dem(tmp_path):
    path = tmp_path / "dem.tif"
    write_geotiff(path, fractal_terrain(SIZE, seed=3), GEOTRANSFORM)
    return path


class Untileable(RasterDem):
    """A DEM whose layer cannot be tiled (a non-GDAL layer): a tiled run must not ask for it."""

    def raster_source(self):
        raise AssertionError("the run was checked after the source was asked for")


def test_tiling_reason_follows_the_options_and_the_memory():
    shape, needed = (1000, 2000), estimate_memory_bytes(1000, 2000)
    assert tiling_reason(shape, SimplifyOptions(1.0), available_bytes=needed) is None
    assert "above the available memory" in tiling_reason(shape, SimplifyOptions(1.0), available_bytes=needed - 1)
    assert "above the memory limit of" in tiling_reason(shape, SimplifyOptions(1.0, memory_limit=1))
    assert tiling_reason(shape, SimplifyOptions(1.0, tile_size=64)) == "a tile size of 64 cells was given"
    assert tiling_reason(shape, SimplifyOptions(1.0, scheduler="tcp://x:1")) == "a Dask scheduler was given"


def test_a_raster_that_fits_is_simplified_whole_as_simplify_grid_does(dem):
    run = simplify_dem(RasterDem(RasterSource.open(dem)), SimplifyOptions(20.0, method="greedy"))
    expected = simplify_grid(read_dem(dem), 20.0, method="greedy")
    assert run.tiling_reason is None and run.grid.shape == (SIZE, SIZE) and run.refined_tolerance == 20.0
    assert type(run.tin) is type(expected)
    np.testing.assert_array_equal(run.tin.vertices, expected.vertices)
    np.testing.assert_array_equal(run.tin.triangles, expected.triangles)


@pytest.mark.parametrize("method", ["partition", "auto"])
def test_the_patch_methods_take_the_partition_pipeline(dem, method):
    run = simplify_dem(RasterDem(RasterSource.open(dem)), SimplifyOptions(20.0, method=method))
    assert isinstance(run.tin, PatchTin) and run.tin.method == method and run.tin.max_error <= 20.0


def test_realism_refines_within_what_the_reserve_leaves(dem):
    run = simplify_dem(RasterDem(RasterSource.open(dem)), SimplifyOptions(20.0, realism="extrema", reserve=0.5))
    assert run.refined_tolerance == 10.0 and run.tin.tolerance == 10.0 and run.tin.max_error <= 10.0


def test_a_tile_size_tiles_the_run_and_streams_it(dem):
    sink, lines = MemorySink(), []
    run = simplify_dem(
        RasterDem(RasterSource.open(dem)),
        SimplifyOptions(20.0, tile_size=33, workers=1),
        sinks=[sink],
        log=lines.append,
    )
    assert isinstance(run.tin, RasterTin) and run.grid is None and run.tin.tile_count > 1
    assert lines[0] == run.tiling_reason == "a tile size of 33 cells was given"
    assert run.tin.max_error <= 20.0 and sum(len(block.triangles) for block in sink.blocks) == run.tin.n_triangles


@pytest.mark.parametrize(
    "options, message",
    [
        ({"method": "partition"}, "the partition method needs it whole"),
        ({"max_vertices": 10}, "set Maximum vertices to 0"),
        ({"realism": "extrema"}, "set Realism to None"),
    ],
)
def test_what_a_tiled_run_cannot_make_is_refused_before_the_source_is_read(dem, options, message):
    with pytest.raises(InputError, match=message):
        simplify_dem(Untileable(RasterSource.open(dem)), SimplifyOptions(20.0, tile_size=33, **options))


RUN_RESULTS = {"VERTEX_COUNT", "TRIANGLE_COUNT", "MAX_ERROR", "TILE_COUNT"}


def test_finishing_a_whole_run_chooses_within_tolerance_and_names_the_results(dem):
    options = SimplifyOptions(20.0, realism="extrema")
    run, started = simplify_dem(RasterDem(RasterSource.open(dem)), options), []
    finished = finish_run(run, options, choosing=started.append)

    assert [objective.label for objective in started] == [finished.choice.objective.label]
    assert not finished.realism_skipped and not finished.budget_reached
    np.testing.assert_array_equal(finished.tin.triangles, run.tin.triangles)
    results = finished.named_results()
    assert set(results) == RUN_RESULTS | {"REALISM_BEFORE", "REALISM_AFTER"}
    assert results["REALISM_AFTER"] <= results["REALISM_BEFORE"] and results["TILE_COUNT"] == 1
    assert results["VERTEX_COUNT"] == len(run.tin.vertices) and results["MAX_ERROR"] <= 20.0


def test_realism_is_skipped_when_the_vertex_budget_leaves_no_slack(dem):
    options = SimplifyOptions(1.0, max_vertices=20, realism="extrema")
    run = simplify_dem(RasterDem(RasterSource.open(dem)), options)
    finished = finish_run(run, options, choosing=lambda objective: pytest.fail("no choice without slack"))

    assert finished.realism_skipped and finished.budget_reached and finished.choice is None
    assert finished.tin is run.tin
    assert finished.named_results() == {
        "VERTEX_COUNT": len(run.tin.vertices),
        "TRIANGLE_COUNT": len(run.tin.triangles),
        "MAX_ERROR": run.tin.max_error,
        "TILE_COUNT": 1,
    }, "REALISM_* left out, never NaN"


def test_a_tiled_run_is_finished_as_it_is_with_its_tile_count(dem):
    options = SimplifyOptions(20.0, tile_size=33, workers=1)
    run = simplify_dem(RasterDem(RasterSource.open(dem)), options, sinks=[MemorySink()])
    results = finish_run(run, options).named_results()

    assert results == {
        "VERTEX_COUNT": run.tin.n_vertices,
        "TRIANGLE_COUNT": run.tin.n_triangles,
        "MAX_ERROR": run.tin.max_error,
        "TILE_COUNT": run.tin.tile_count,
    }
    assert results["TILE_COUNT"] > 1


def _constraints():
    line = Breakline(5, np.array([2.0, 60.0]), np.array([3.5, 58.25]), None, True)
    lake = FlatArea(6, ((np.array([30.0, 44.0, 40.0]), np.array([10.0, 12.0, 25.0])),), None)
    return Constraints(breaklines=(line,), flat_areas=(lake,))


class ReadByWindows(RasterSource):
    """A source that records the cells of every window read, for a run in this process."""

    reads: ClassVar[list] = []

    def read(self, rows, cols):
        z, valid = super().read(rows, cols)
        self.reads.append(z.size)
        return z, valid


class WholeRefused(RasterDem):
    """A DEM that a tiled run must read by windows, never whole."""

    def grid(self):
        raise AssertionError("the tiled run read the whole raster")


def test_constraints_on_a_run_tiled_for_memory_read_only_windows_and_make_the_tile_size_run(tmp_path, monkeypatch):
    path = tmp_path / "dem.tif"
    write_geotiff(path, fractal_terrain(129, seed=3), GEOTRANSFORM)
    # Workers that need no memory of their own, so that 3 MiB tiles this DEM: 102-cell tiles
    # (3 MiB at the 300 bytes a cell of a constrained run), 2 x 2 of them.
    monkeypatch.setattr(raster_tin, "PROCESS_BYTES", 0)
    source = ReadByWindows(**vars(RasterSource.open(path)))
    ReadByWindows.reads.clear()
    sink = MemorySink()
    options = SimplifyOptions(20.0, memory_limit=3.0, workers=1)
    run = simplify_dem(WholeRefused(source), options, sinks=[sink], constraints=_constraints())
    assert "above the memory limit" in run.tiling_reason and run.tin.tile_count == 4
    assert run.tin.within_tolerance and run.tin.max_error <= 20.0
    # After check_readable's first and last block (here one block holds the whole raster).
    assert max(ReadByWindows.reads[2:]) < 129 * 129
    by_size = MemorySink()
    simplify_dem(
        RasterDem(RasterSource.open(path)),
        SimplifyOptions(20.0, tile_size=102, workers=1),
        sinks=[by_size],
        constraints=_constraints(),
    )
    tin, alone = sink.tin(run.tin), by_size.tin(run.tin)
    assert triangle_set(tin.vertices[tin.triangles]) == triangle_set(alone.vertices[alone.triangles])


def test_constraints_on_a_dask_cluster_make_the_local_run(dem):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed")
    local, on_dask = MemorySink(), MemorySink()
    simplify_dem(
        RasterDem(RasterSource.open(dem)),
        SimplifyOptions(20.0, tile_size=33, workers=1),
        sinks=[local],
        constraints=_constraints(),
    )
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        options = SimplifyOptions(20.0, tile_size=33, scheduler=cluster.scheduler_address)
        run = simplify_dem(WholeRefused(RasterSource.open(dem)), options, sinks=[on_dask], constraints=_constraints())
    assert run.tiling_reason == "a Dask scheduler was given" and run.tin.workers == 2
    tin, alone = on_dask.tin(run.tin), local.tin(run.tin)
    assert triangle_set(tin.vertices[tin.triangles]) == triangle_set(alone.vertices[alone.triangles])


def test_constraints_on_a_run_tiled_for_its_tile_size_are_honoured(dem):
    run = simplify_dem(
        RasterDem(RasterSource.open(dem)), SimplifyOptions(20.0, tile_size=33), constraints=_constraints()
    )
    assert isinstance(run.tin, RasterTin) and run.tin.tile_count == 4 and run.graph is not None
    assert run.tin.within_tolerance and run.tin.max_error <= 20.0


@pytest.mark.parametrize("tile_size", [0, 33])
def test_a_line_doubling_back_with_other_z_is_refused_naming_it_once_whole_or_tiled(dem, tile_size):
    # Tiled, it read "features 7 and 7 force z ... apart" (found by helper 81's fuzzing).
    line = Breakline(7, np.array([5.0, 50.0, 10.0]), np.full(3, 30.0), np.array([0.0, 200.0, 0.0]), True)
    with pytest.raises(InputError, match=r"^breakline 7 passes column 10, row 30 twice, with z 0 and 22\.2"):
        simplify_dem(
            RasterDem(RasterSource.open(dem)),
            SimplifyOptions(20.0, tile_size=tile_size),
            constraints=Constraints(breaklines=(line,)),
        )


def test_a_whole_run_honours_constraints_and_realism_keeps_their_elevations(dem):
    options = SimplifyOptions(10.0, realism="extrema")
    run = simplify_dem(RasterDem(RasterSource.open(dem)), options, constraints=_constraints())
    assert isinstance(run.tin, ConstrainedTin) and run.graph is not None
    assert len(run.tin.breakline_segments) and (run.tin.triangle_flat >= 0).any()
    finished = finish_run(run, options)
    assert finished.choice is not None
    np.testing.assert_array_equal(finished.tin.triangles, run.tin.triangles)
    # Hard line and lake vertices keep their z; the others may move within the slack.
    hard = run.tin.breakline_segments[(run.tin.breakline_kind & (HARD | FLAT)) != 0].ravel()
    lake = run.tin.triangles[run.tin.triangle_flat >= 0].ravel()
    fixed = np.union1d(hard, lake)
    np.testing.assert_array_equal(finished.tin.vertices[fixed, 2], run.tin.vertices[fixed, 2])
    assert np.any(finished.tin.vertices[:, 2] != run.tin.vertices[:, 2])
    grid = read_dem(dem)
    counted = run.graph.counted & grid.valid
    fit = evaluate_tin(
        grid.z,
        counted,
        run.tin.vertex_cols_exact,
        run.tin.vertex_rows_exact,
        finished.tin.vertices[:, 2],
        run.tin.triangles,
    )
    assert fit.max_error <= 10.0 and finished.tin.max_error == pytest.approx(fit.max_error)
