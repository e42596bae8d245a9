"""The ε-TIN does not depend on the number of threads its scans, fits, flips, decimation and check run on."""

import dataclasses
from functools import partial

import numpy as np
import pytest
from terrain import GEOTRANSFORM, fractal_terrain
from tin_checks import relief
from twins import both

from dem_simplifier.core import batching, compiled, slope
from dem_simplifier.core.sampling import grid_from_array
from dem_simplifier.core.tin import decimation, evaluate, fit, flips, lattice_scan
from dem_simplifier.core.tin.grid_tin import simplify_grid


def assert_same_fields(expected, actual):
    for field in dataclasses.fields(expected):
        a, b = getattr(expected, field.name), getattr(actual, field.name)
        assert np.array_equal(a, b, equal_nan=np.asarray(a).dtype.kind == "f"), field.name


def on_threads(monkeypatch, count, compute):
    """``compute()`` with parts on ``count`` threads, every piece of work split however light;
    also returns how many parts ran on the pool."""
    monkeypatch.setattr(batching, "THREADS", count)
    monkeypatch.setattr(batching, "_pool", None)
    monkeypatch.setattr(batching, "MIN_WEIGHED_ITEMS", 2)
    monkeypatch.setattr(compiled, "NUMPY_PART_FACTOR", 1)
    for module, name in (
        (lattice_scan, "MIN_TRIANGLES_PER_THREAD"),
        (fit, "MIN_PAIRS_PER_THREAD"),
        (flips, "MIN_TRIANGLES_PER_THREAD"),
        (evaluate, "MIN_TRIANGLES_PER_THREAD"),
    ):
        monkeypatch.setattr(module, name, 1)
    monkeypatch.setattr(decimation, "MIN_STAR_TRIANGLES_PER_THREAD", 1)
    monkeypatch.setattr(slope, "TRIANGLES_PER_BATCH", 7)
    submitted = []
    shared_pool = batching._shared_pool

    def counting_pool():
        pool = shared_pool()
        submitted.append(1)
        return pool

    monkeypatch.setattr(batching, "_shared_pool", counting_pool)
    try:
        return compute(), len(submitted)
    finally:
        if batching._pool is not None:
            batching._pool.shutdown(wait=True)


def band(nodata):
    z = fractal_terrain(129, seed=5)
    if nodata:
        rng = np.random.default_rng(5)
        z[20:45, 60:110] = -9999
        z[rng.random(z.shape) < 0.02] = -9999
    return grid_from_array(z, GEOTRANSFORM, nodata=-9999)


@pytest.mark.parametrize("nodata", [False, True])
@pytest.mark.parametrize("method", ["optimized", "smallest", "greedy"])
def test_threads_make_the_same_tin(monkeypatch, method, nodata):
    grid = band(nodata)
    simplify = partial(simplify_grid, grid, 0.004 * relief(grid), method=method)
    for threads in (3, 2):
        expected, _ = on_threads(monkeypatch, 1, lambda: both(monkeypatch, simplify))
        actual, parts = on_threads(monkeypatch, threads, lambda: both(monkeypatch, simplify))
        assert parts > 0
        for one, many in zip(expected, actual):
            assert_same_fields(one, many)
