"""The compiled raster sweep, extrema count and float32 narrowing (numba) give the numpy code's
results bit for bit.

Each test runs the same computation with :data:`core.compiled.enabled` off and on and compares
the results exactly: the narrowed bounds, the chosen surfaces (as bytes, so that even the sign of
a zero counts), the outlets in their order, the counts.  Small grids with few distinct values
make ties everywhere (the order of equal cells decides basins, passes and outlets); a terrain of
more than one band of rows exercises the band-wise gathering of passes.
"""

import numpy as np
import pytest
from terrain import GEOTRANSFORM, fractal_terrain

from dem_simplifier.core import compiled
from dem_simplifier.core.errors import InputError
from dem_simplifier.core.realism import constant_intervals, remove_extrema
from dem_simplifier.core.realism.extrema import count_extrema
from dem_simplifier.core.realism.flooding import maxima_sweep, minima_sweep
from dem_simplifier.core.realism.graph import GridGraph
from dem_simplifier.core.realism.raster import _representable
from dem_simplifier.core.sampling import grid_from_array

pytest.importorskip("numba")


def both(monkeypatch, function, *args):
    """``function(*args)`` with numpy only, then with the compiled loops (an error counts as a
    result)."""
    results = []
    for flag in (False, True):
        monkeypatch.setattr(compiled, "enabled", flag)
        try:
            results.append(function(*args))
        except InputError as error:
            results.append(str(error))
    return results


def as_bytes(result):
    if isinstance(result, str):
        return result
    z, outlets = result
    return z.dtype, z.tobytes(), outlets.tolist()


def random_grid_case(rng):
    rows, cols = (int(side) for side in rng.integers(1, 13, 2))
    z = rng.integers(0, int(rng.integers(2, 10)), (rows, cols)).astype(float)
    valid = rng.random((rows, cols)) >= rng.choice([0.0, 0.1, 0.3])
    valid.flat[int(rng.integers(valid.size))] = True
    graph = GridGraph(valid, int(rng.choice([4, 8])))
    dtype = rng.choice([np.float32, np.float64])
    half = float(rng.choice([0.0, 0.5, 1.0, 2.0]))
    # Bounds off the reference by varying amounts: their order then differs from the reference's.
    lo = (z - half * rng.integers(0, 2, z.shape)).ravel().astype(dtype)
    hi = (z + half * rng.integers(0, 3, z.shape)).ravel().astype(dtype)
    start = z.ravel() + float(rng.choice([0.0, 0.5])) * rng.integers(-1, 2, z.size)
    return graph, lo, hi, start, bool(rng.random() < 0.7)


@pytest.mark.parametrize("sweep", [minima_sweep, maxima_sweep])
def test_grid_sweeps_match_numpy_with_ties_and_nodata(monkeypatch, sweep):
    rng = np.random.default_rng(0 if sweep is minima_sweep else 1)
    for _ in range(250):
        graph, lo, hi, start, drains = random_grid_case(rng)
        numpy_result, compiled_result = both(monkeypatch, sweep, graph, lo, hi, start, drains)
        assert as_bytes(numpy_result) == as_bytes(compiled_result)


def test_grid_sweep_matches_numpy_over_several_bands(monkeypatch):
    z = fractal_terrain(513, seed=3)
    graph = GridGraph(np.ones(z.shape, dtype=bool), 8)
    delta = 0.005 * np.ptp(z)
    lo, hi = (z.ravel() - delta).astype(np.float32), (z.ravel() + delta).astype(np.float32)
    numpy_result, compiled_result = both(monkeypatch, minima_sweep, graph, lo, hi, z.ravel(), True)
    assert as_bytes(numpy_result) == as_bytes(compiled_result)
    assert len(numpy_result[1]) > 0


def test_flat_grid_without_draining_boundary_matches_numpy(monkeypatch):
    graph = GridGraph(np.ones((3, 3), dtype=bool), 8)
    z = np.zeros(9)
    numpy_result, compiled_result = both(monkeypatch, minima_sweep, graph, z, z, z, False)
    # Its one plateau is a minimum that no choice avoids: one outlet.
    assert as_bytes(numpy_result) == as_bytes(compiled_result)
    assert len(numpy_result[1]) == 1


def test_raster_extrema_count_matches_numpy(monkeypatch):
    rng = np.random.default_rng(2)
    for _ in range(300):
        rows, cols = (int(side) for side in rng.integers(1, 11, 2))
        z = rng.integers(0, int(rng.integers(1, 5)), (rows, cols)).astype(float)
        valid = rng.random((rows, cols)) >= rng.choice([0.0, 0.2])
        valid.flat[int(rng.integers(valid.size))] = True
        graph = GridGraph(valid, int(rng.choice([4, 8])))
        drains = bool(rng.random() < 0.5)
        numpy_count, compiled_count = both(monkeypatch, count_extrema, graph, z, drains)
        assert numpy_count == compiled_count


@pytest.mark.parametrize("mode", ["pits", "peaks", "both"])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_remove_extrema_matches_numpy_with_nodata(monkeypatch, mode, dtype):
    z = fractal_terrain(129, seed=5)
    z[40:60, 10:30] = np.nan
    grid = grid_from_array(z, GEOTRANSFORM)
    intervals = constant_intervals(grid.z, 0.01 * np.ptp(grid.z[grid.valid]))
    numpy_result, compiled_result = both(monkeypatch, remove_extrema, grid, intervals, mode, 8, True, dtype)
    assert numpy_result.z.tobytes() == compiled_result.z.tobytes()
    for field in (
        "pits_before",
        "pits_after",
        "peaks_before",
        "peaks_after",
        "cells_changed",
        "max_change",
        "mean_change",
    ):
        assert getattr(numpy_result, field) == getattr(compiled_result, field), field


def test_narrowing_to_float32_matches_numpy(monkeypatch):
    rng = np.random.default_rng(4)
    lo = rng.normal(size=20_000) * 10.0 ** rng.integers(-40, 40, 20_000)
    hi = lo + np.abs(rng.normal(size=lo.size)) * 10.0 ** rng.integers(-45, 5, lo.size)
    # Beyond float32's range, signed zeros, subnormals, and intervals that hold no float32.
    edge_lo = np.array([1e39, -1e39, 3.4e38, -0.0, 0.0, 1e-46, -1e-46, 1.0 + 2.0**-30])
    edge_hi = np.array([1e39, 1e39, 3.5e38, 0.0, -0.0, 1e-46, 1e-46, 1.0 + 2.0**-29])
    lo, hi = np.concatenate([lo, edge_lo]), np.concatenate([hi, edge_hi])
    numpy_bounds, compiled_bounds = both(monkeypatch, _representable, lo, hi, np.float32)
    for numpy_bound, compiled_bound in zip(numpy_bounds, compiled_bounds):
        assert numpy_bound.dtype == compiled_bound.dtype == np.float32
        assert numpy_bound.tobytes() == compiled_bound.tobytes()


def test_basin_with_many_neighbours_matches_numpy(monkeypatch):
    # A slope down to row 0, where ties make one basin of it (bottom: cell 0), pitted with
    # thousands of one-cell basins: basin 0 has thousands of neighbouring basins.
    z = np.repeat(np.arange(150.0)[:, None], 150, axis=1)
    z[2::3, 2::3] -= 3.0
    graph = GridGraph(np.ones(z.shape, dtype=bool), 8)
    lo, hi = z.ravel() - 0.5, z.ravel() + 0.5
    numpy_result, compiled_result = both(monkeypatch, minima_sweep, graph, lo, hi, z.ravel(), True)
    assert as_bytes(numpy_result) == as_bytes(compiled_result)
