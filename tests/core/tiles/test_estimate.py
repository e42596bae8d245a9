"""The work of a tiled run estimated before it starts, and a run far too long refused before any
output exists."""

import math

import pytest
from huge_rasters import huge_vrt
from terrain import fractal_terrain

from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.outputs import write_geotiff
from dem_simplifier.core.tiles import MemorySink, simplify_raster
from dem_simplifier.core.tiles.estimate import (
    CELLS_PER_SECOND,
    DECIMATION_SLOWDOWN,
    DEFAULT_MAX_HOURS,
    cells_per_second,
    duration,
    estimate_work,
)
from dem_simplifier.core.tiles.layout import TileLayout

GEOTRANSFORM = (500000.0, 10.0, 0.0, 4200000.0, 0.0, -10.0)


def test_the_estimate_counts_rounds_of_the_largest_tile():
    layout = TileLayout.regular((1000, 1500), 501)  # 2 x 3 tiles of up to 501 x 501 cells
    estimate = estimate_work(layout, 4, rate=1000.0)
    assert (estimate.cells, estimate.tiles, estimate.workers) == (1_500_000, 6, 4)
    assert estimate.seconds == pytest.approx(2 * 501 * 501 / 1000.0)  # 6 tiles: 2 rounds on 4 workers
    assert estimate.describe() == "1,500,000 cells in 6 tile(s) on 4 worker(s), about 8 min"


def test_a_method_that_decimates_is_expected_to_take_longer():
    assert cells_per_second("optimized") == cells_per_second("greedy") == CELLS_PER_SECOND
    assert cells_per_second("smallest") == CELLS_PER_SECOND / DECIMATION_SLOWDOWN < CELLS_PER_SECOND


@pytest.mark.parametrize("seconds, said", [(0.2, "1 s"), (40, "40 s"), (1500, "25 min"), (57_600, "16 h")])
def test_durations_are_said_in_a_unit_people_read(seconds, said):
    assert duration(seconds) == said


def test_a_run_longer_than_the_limit_is_refused_with_the_estimate_and_the_way_out():
    layout = TileLayout.regular((200_000, 200_000), 9525)  # 441 tiles
    rounds = math.ceil(441 / 2)
    hours = rounds * 9525**2 / CELLS_PER_SECOND / 3600
    assert hours > DEFAULT_MAX_HOURS
    with pytest.raises(
        ValueError,
        match=(
            rf"would take 40,000,000,000 cells in 441 tile\(s\) on 2 worker\(s\), about {hours:.0f} h .*"
            rf"longer than the time limit of {DEFAULT_MAX_HOURS:g} h: clip the raster .* resample it .* "
            rf"raise the time limit to at least {math.ceil(hours)} h"
        ),
    ):
        estimate_work(layout, 2)
    assert estimate_work(layout, 2, max_hours=math.ceil(hours)).seconds == pytest.approx(hours * 3600)
    assert estimate_work(layout, 2, max_hours=0).tiles == 441


@pytest.mark.parametrize("max_hours", [-1, float("nan"), float("inf")])
def test_a_bad_time_limit_is_refused(max_hours):
    with pytest.raises(ValueError, match="the time limit is 0 .* or a number of hours"):
        estimate_work(TileLayout.regular((100, 100), 50), 1, max_hours=max_hours)


def test_a_huge_vrt_is_refused_before_any_output(tmp_path):
    path = huge_vrt(tmp_path)
    outputs = tmp_path / "out"
    outputs.mkdir()

    def stop():  # were the run to start, it would stop at once instead of taking days
        raise Cancelled()

    with pytest.raises(ValueError, match=r"tiled run would take 40,000,000,000 cells .* raise the time limit"):
        simplify_raster(path, 1.0, workers=1, output=outputs / "tin.gpkg", is_cancelled=stop)
    assert list(outputs.iterdir()) == []


def test_the_log_says_how_long_the_run_should_take(tmp_path):
    path = tmp_path / "dem.tif"
    write_geotiff(path, fractal_terrain(129, seed=1), GEOTRANSFORM)
    lines = []
    simplify_raster(path, 5.0, tile_size=65, workers=1, sinks=[MemorySink()], log=lines.append)
    assert lines == [
        "129 x 129 cells in 2 x 2 tiles of up to 65 x 65 cells, on 1 process(es); expected to take about 1 s"
    ]


def test_the_log_says_why_tiles_are_smaller_than_the_size_asked_for():
    # 241 cells at most 150 a side: two tiles sharing their seam, 121 cells each.
    described = TileLayout.regular((241, 241), 150).describe()
    assert described.startswith("2 x 2 tiles of up to 121 x 121 cells (not 150: ")
    assert "fewest tiles of at most 150 cells a side, made equal" in described
    assert "\n" not in described
    assert TileLayout.regular((40, 50), 150).describe().endswith("(the raster is smaller than the tile size of 150)")
    assert TileLayout.regular((129, 129), 65).describe() == "2 x 2 tiles of up to 65 x 65 cells"
    assert TileLayout.regular((241, 241), 150) == TileLayout((241, 241), (0, 120, 240), (0, 120, 240))
