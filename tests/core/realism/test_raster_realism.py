"""Pits and peaks of DEM rasters within uncertainty."""

import numpy as np
import pytest
from terrain import fractal_terrain

from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.realism.flooding import fewest_minima
from dem_simplifier.core.realism.graph import GridGraph
from dem_simplifier.core.realism.intervals import constant_intervals, uncertainty_intervals
from dem_simplifier.core.realism.raster import remove_extrema
from dem_simplifier.core.sampling import grid_from_array

GEOTRANSFORM = (0.0, 10.0, 0.0, 0.0, 0.0, -10.0)


@pytest.fixture
def dem():
    z = fractal_terrain(65, seed=4)
    z[20:26, 30:40] = -9999.0  # a void
    return grid_from_array(z, GEOTRANSFORM, nodata=-9999.0)


@pytest.mark.parametrize("mode", ["pits", "peaks", "both"])
def test_results_stay_in_their_intervals_and_nodata_stays_nodata(dem, mode):
    box = constant_intervals(dem.z, 0.01 * np.ptp(dem.z[dem.valid]))
    before = dem.z.copy()
    result = remove_extrema(dem, box, mode)
    assert np.array_equal(dem.z, before)  # the input is not modified
    valid = dem.valid
    assert np.all((result.z[valid] >= box.lo[valid]) & (result.z[valid] <= box.hi[valid]))
    assert np.array_equal(result.z[~valid], dem.z[~valid])
    if mode in ("pits", "both"):
        assert result.pits_after < result.pits_before
    if mode in ("peaks", "both"):
        assert result.peaks_after < result.peaks_before
    change = np.abs(result.z - dem.z)[valid]
    assert result.max_change == change.max() and result.cells_changed == np.count_nonzero(change)


def test_pits_left_are_the_optimum(dem):
    box = constant_intervals(dem.z, 0.005 * np.ptp(dem.z[dem.valid]))
    result = remove_extrema(dem, box, "pits", connectivity=4)
    graph = GridGraph(dem.valid, 4)
    _, outlets = fewest_minima(graph, box.lo.ravel(), box.hi.ravel(), dem.z.ravel(), boundary_drains=True)
    assert result.pits_after == len(outlets)


def test_an_uncertainty_raster_on_another_grid_is_refused(dem):
    with pytest.raises(ValueError, match="resample"):
        remove_extrema(dem, uncertainty_intervals(np.zeros((3, 3)), np.ones((3, 3))))


def test_cancel_stops_the_work(dem):
    with pytest.raises(Cancelled):
        remove_extrema(dem, constant_intervals(dem.z, 1.0), is_cancelled=lambda: True)


def test_a_raster_too_large_for_memory_is_refused_with_advice(dem, monkeypatch):
    from dem_simplifier.core import sampling

    box = constant_intervals(dem.z, 1.0)
    # Enough for the simplifier's 100 bytes a cell, not for the realism's 160.
    monkeypatch.setattr(sampling, "available_memory_bytes", lambda: 120 * dem.z.size)
    with pytest.raises(ValueError, match="memory.*clip it to a smaller extent"):
        remove_extrema(dem, box, "pits")
