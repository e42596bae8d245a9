"""The compiled loops (numba) give the numpy code's results bit for bit.

Most tests run the same computation twice, with :data:`core.compiled.enabled` off and on, and
compare the results exactly: the refinement's scans, star fit, flips and bookkeeping through
whole TINs (every method and nodata mode), the independent check on TINs with vertices anywhere.
The open list and the tile order are checked against their numpy definitions, ties included.
"""

import dataclasses
import os
import subprocess
import sys
from functools import partial

import numpy as np
import pytest
from scipy.spatial import Delaunay
from terrain import GEOTRANSFORM, TERRAINS, fractal_terrain, smooth_surface
from tin_checks import relief
from twins import both

from dem_simplifier.core.dem_options import TECHNIQUES
from dem_simplifier.core.sampling import grid_from_array
from dem_simplifier.core.tin.domain import NODATA_MODES
from dem_simplifier.core.tin.evaluate import evaluate_tin
from dem_simplifier.core.tin.grid_tin import simplify_grid

pytest.importorskip("numba")


def assert_same_fields(numpy_result, compiled_result):
    for field in dataclasses.fields(numpy_result):
        expected, actual = getattr(numpy_result, field.name), getattr(compiled_result, field.name)
        assert np.array_equal(expected, actual, equal_nan=np.asarray(expected).dtype.kind == "f"), field.name


@pytest.mark.parametrize("method", sorted(TECHNIQUES))
@pytest.mark.parametrize("name", sorted(TERRAINS))
def test_every_method_makes_the_same_tin(monkeypatch, name, method):
    grid = grid_from_array(TERRAINS[name](), GEOTRANSFORM, nodata=-9999)
    tolerance = max(0.01 * relief(grid), 1e-3)
    assert_same_fields(*both(monkeypatch, lambda: simplify_grid(grid, tolerance, method=method)))


@pytest.mark.parametrize("nodata_mode", NODATA_MODES)
@pytest.mark.parametrize("fraction", [0.002, 0.03])
def test_every_nodata_mode_makes_the_same_tin(monkeypatch, nodata_mode, fraction):
    band = fractal_terrain(129, seed=3)
    rng = np.random.default_rng(3)
    band[30:50, 10:90] = -9999
    band[rng.random(band.shape) < 0.02] = -9999
    grid = grid_from_array(band, GEOTRANSFORM, nodata=-9999)
    tolerance = fraction * relief(grid)
    for method in ("optimized", "smallest"):
        assert_same_fields(
            *both(monkeypatch, partial(simplify_grid, grid, tolerance, method=method, nodata_mode=nodata_mode))
        )


@pytest.mark.parametrize("method", ["optimized", "smallest"])
def test_large_stars_make_the_same_tin(monkeypatch, method):
    # Triangles of over 10 000 cells, whose stars the fit first tries on a sparse lattice.
    grid = grid_from_array(smooth_surface(1025, 1025, seed=1), GEOTRANSFORM)
    assert_same_fields(*both(monkeypatch, lambda: simplify_grid(grid, 1.0, method=method)))


@pytest.mark.parametrize("nodata", [False, True])
def test_every_decimation_round_chooses_the_same(monkeypatch, nodata):
    """Round by round, the compiled choice (stars, link ranges, ranks, independent stars and hole
    options in one loop, the ranking merged into the previous round's) is the numpy one, ranks
    the candidates left in the same order, and leaves the same flags and loads; without the
    previous round's ranking it ranks them all anew, to the same choice."""
    from dem_simplifier.core.tin import decimation

    band = fractal_terrain(129, seed=5)
    if nodata:
        band[40:60, 20:70] = -9999
    grid = grid_from_array(band, GEOTRANSFORM, nodata=-9999)
    choose = decimation._round_choice

    def recorded(rounds, refiner, tried, in_link_range, load, attempt, ranked):
        # Without the previous ranking every candidate is ranked anew, to the same choice.
        unranked = choose(refiner, tried.copy(), in_link_range.copy(), load.copy(), attempt, ranked[:0])
        choice, ranked = choose(refiner, tried, in_link_range, load, attempt, ranked)
        for expected, actual in zip(unranked[0] or (), choice or ()):
            np.testing.assert_array_equal(expected, actual)
        np.testing.assert_array_equal(unranked[1], ranked)
        flags = tried.copy(), in_link_range.copy(), np.where(in_link_range & ~tried, load, 0.0), ranked.copy()
        rounds.append((choice, *flags))
        return choice, ranked

    def rounds():
        made = []
        monkeypatch.setattr(decimation, "_round_choice", partial(recorded, made))
        simplify_grid(grid, 0.005 * relief(grid), method="smallest")
        return made

    numpy_rounds, compiled_rounds = both(monkeypatch, rounds)
    assert len(numpy_rounds) == len(compiled_rounds) > 3
    for (numpy_choice, *numpy_flags), (compiled_choice, *compiled_flags) in zip(numpy_rounds, compiled_rounds):
        for expected, actual in zip(numpy_flags, compiled_flags):
            np.testing.assert_array_equal(expected, actual)
        assert (numpy_choice is None) == (compiled_choice is None)
        for expected, actual in zip(numpy_choice or (), compiled_choice or ()):
            np.testing.assert_array_equal(expected, actual)
    assert compiled_rounds[0][0][4].any() and not compiled_rounds[0][0][4].all()


@pytest.mark.parametrize("seed", range(4))
def test_a_merged_ranking_is_the_stable_sort_by_load(seed):
    """The decimation's ranking, kept from round to round, merges two lists ordered by load (ties
    by id) into the order a stable sort of all of them by load gives, repeated loads, -0.0 and
    NaN included."""
    from dem_simplifier.core.tin.compiled_decimation import _merged

    rng = np.random.default_rng(seed)
    load = rng.choice([0.0, -0.0, 0.5, 1.0, 2.5, np.nan], size=60)
    vertices = rng.permutation(60)
    first, second = np.sort(vertices[:25]), np.sort(vertices[25:])
    ordered = [part[np.argsort(load[part], kind="stable")] for part in (first, second)]
    everything = np.arange(60)
    np.testing.assert_array_equal(_merged(*ordered, load), everything[np.argsort(load, kind="stable")])


@pytest.mark.parametrize("seed", range(4))
def test_the_ranking_sorts_loads_as_numbas_stable_sort_does(seed):
    """The decimation ranks the stars it tested anew by a radix sort of their loads' bits, in the
    order numba's stable sort gives: repeated loads, -0.0 with 0.0, negative ones, infinities and
    NaN (last) included, and loads spread over every bit."""
    import numba

    from dem_simplifier.core.tin.compiled_decimation import _by_load

    stable = numba.njit(lambda keys: np.argsort(keys, kind="mergesort"))
    rng = np.random.default_rng(seed)
    special = rng.choice([0.0, -0.0, 0.5, -1.0, 2.5, np.inf, -np.inf, np.nan, -np.nan], size=300)
    spread = rng.standard_normal(3000) * 10.0 ** rng.integers(-300, 300, 3000)
    for load in (special, spread, np.concatenate([special, spread, spread[:500]])):
        vertices = np.sort(rng.choice(len(load), size=len(load) * 2 // 3, replace=False))
        np.testing.assert_array_equal(_by_load(vertices, load), vertices[stable(load[vertices])])


@pytest.mark.parametrize("seed", range(4))
def test_the_decimation_decides_planes_from_weights_as_every_corner_order_does(seed):
    """Where the decimation's hole tests decide from a cell's barycentric weights instead of a
    plane (``_beyond_tolerance``), every corner order's plane decides the same: cells on
    skinny and wide triangles, within a few ulps of the tolerance either side."""
    from fractions import Fraction

    from dem_simplifier.core.tin.compiled_decimation import _beyond_tolerance
    from dem_simplifier.core.tin.compiled_scan import plane

    rng = np.random.default_rng(seed)
    decided = 0
    for _ in range(300):
        cols = rng.integers(0, 5000, 3)
        rows = rng.integers(0, 5000, 3)
        if rng.random() < 0.5:  # skinny
            rows[2] = rows[0] + (rows[1] - rows[0]) * 3 // 4 + rng.integers(-2, 3)
            cols[2] = cols[0] + (cols[1] - cols[0]) * 3 // 4
        turn = (cols[1] - cols[0]) * (rows[2] - rows[0]) - (rows[1] - rows[0]) * (cols[2] - cols[0])
        if turn == 0:
            continue
        order = [0, 1, 2] if turn > 0 else [0, 2, 1]
        cols, rows = cols[order], rows[order]
        heights = rng.normal(3000.0, 1000.0, 3)
        w = rng.dirichlet([1, 1, 1])
        x, y = int(np.rint(w @ cols)), int(np.rint(w @ rows))
        weights = [
            int((cols[(i + 2) % 3] - cols[(i + 1) % 3]) * (y - rows[(i + 1) % 3]))
            - int((rows[(i + 2) % 3] - rows[(i + 1) % 3]) * (x - cols[(i + 1) % 3]))
            for i in range(3)
        ]
        if min(weights) < 0:
            continue
        exact = sum(Fraction(int(c)) * Fraction(float(h)) for c, h in zip(weights, heights)) / sum(weights)
        threshold = float(rng.uniform(0.1, 20.0))
        largest = float(np.abs(heights).max()) + abs(float(exact)) + 2 * threshold
        spans = float(np.ptp(rows)) * max(x, cols.max()) + float(np.ptp(cols)) * max(y, rows.max())
        spread = 2.0 * float(np.ptp(heights)) * spans
        # Either side of the band rounding could decide, and inside it.
        margin = 2.0 * 2.0**-44 * (largest + spread / sum(weights))
        offsets = [step * margin / 4 for step in range(-12, 13)] + [k * 2.0**-50 * largest for k in range(-40, 41)]
        for offset in offsets:
            h = float(exact) + (threshold + offset) * rng.choice([-1, 1])
            side = _beyond_tolerance(*weights, *heights, h, threshold, largest, spread)
            if side == 0:
                continue
            decided += 1
            for r in range(3):
                a, b, c = r, (r + 1) % 3, (r + 2) % 3
                pa, pb, pc = plane(cols, rows, a, b, c, heights[a], heights[b], heights[c])
                assert (abs(pa * x + pb * y + pc - h) > threshold) == (side > 0)
    assert decided > 3000


@pytest.mark.parametrize("seed", range(6))
def test_the_check_measures_the_same_with_vertices_anywhere(monkeypatch, seed):
    rng = np.random.default_rng(seed)
    shape = (37, 53)
    z = rng.normal(size=shape).cumsum(axis=0)
    valid = rng.random(shape) > 0.1 * (seed % 3)
    # Vertices off the cell centres, and some on them.
    points = rng.uniform(0, [shape[1] - 1, shape[0] - 1], size=(80, 2))
    points[:20] = np.rint(points[:20])
    triangles = Delaunay(points).simplices
    vertex_z = rng.normal(size=len(points)) * 3
    numpy_result, compiled_result = both(
        monkeypatch, lambda: evaluate_tin(z, valid, points[:, 0], points[:, 1], vertex_z, triangles)
    )
    assert_same_fields(numpy_result, compiled_result)
    assert compiled_result.triangle_n_samples.sum() > 0


def test_the_numpy_code_runs_without_numba(tmp_path):
    """With the compiled loops switched off, a whole simplification never imports numba."""
    script = (
        "import sys, numpy as np\n"
        "from dem_simplifier.core.sampling import grid_from_array\n"
        "from dem_simplifier.core.tin.grid_tin import simplify_grid\n"
        "z = np.add.outer(np.arange(40.0), np.arange(30.0) ** 1.5)\n"
        "tin = simplify_grid(grid_from_array(z, (0, 1, 0, 0, 0, -1)), 0.5)\n"
        "assert tin.within_tolerance and 'numba' not in sys.modules\n"
    )
    environment = dict(os.environ, DEM_SIMPLIFIER_COMPILED="0", PYTHONPATH=os.pathsep.join(sys.path))
    subprocess.run([sys.executable, "-c", script], check=True, env=environment, cwd=tmp_path)


@pytest.mark.parametrize("seed", range(4))
def test_the_open_list_is_the_numpy_union(seed):
    """The compiled open list keeps what the numpy union and masks keep, ties at ε included, when
    only the changed slots' scans changed since the open list was made."""
    from dem_simplifier.core.tin.compiled_refine import still_open

    rng = np.random.default_rng(seed)
    slots = 500

    def scans(size):
        key = rng.choice([-1.0, 0.5, 1.0, 2.0], size=size)  # 1.0 is ε: not farther
        n_cells = rng.integers(1, 4, size=size)
        n_coverable = np.minimum(n_cells, rng.integers(0, 4, size=size))
        void_key = rng.choice([-1.0, 0.0, 0.3], size=size)
        return key, n_coverable, n_cells, void_key

    def is_open(slots, key, n_coverable, n_cells, void_key):
        far = (n_coverable == n_cells)[slots] & (key[slots] > 1.0)
        return far | ((n_coverable < n_cells)[slots] & (void_key[slots] >= 0))

    before = scans(slots)
    open_slots = np.unique(rng.integers(0, slots, size=120))
    open_slots = open_slots[is_open(open_slots, *before)]
    changed = rng.integers(0, slots, size=80)  # with repeats, unsorted
    after = scans(len(changed))
    for now, new in zip(before, after):
        now[changed] = new
    candidates = np.union1d(open_slots, changed)
    expected = candidates[is_open(candidates, *before)]
    actual = still_open(open_slots, changed, *before, 1.0)
    assert np.array_equal(actual, expected)


def test_tiles_are_visited_row_by_row_in_order():
    from dem_simplifier.core.tin.compiled_scan import TILE_CELLS, tile_order

    rng = np.random.default_rng(0)
    cols, rows = rng.integers(0, 5 * TILE_CELLS, size=300), rng.integers(0, 3 * TILE_CELLS, size=300)
    vertices = rng.integers(0, 300, size=1000)
    order = tile_order(cols, rows, vertices)
    assert np.array_equal(np.sort(order), np.arange(1000))
    tile = (rows[vertices] // TILE_CELLS * 5 + cols[vertices] // TILE_CELLS)[order]
    assert np.all(np.diff(tile) >= 0)
    same_tile = np.diff(tile) == 0
    assert np.all(np.diff(order)[same_tile] > 0)


def test_sparse_strides_are_the_numpy_ones_at_every_threshold(monkeypatch):
    """The compiled strides, found in integers, are numpy's from logarithms, at every area up to
    the largest stride's and around powers of two beyond."""
    from dem_simplifier.core.tin.lattice_scan import COARSE_SAMPLES, MAX_COARSE_STRIDE, coarse_strides

    largest = 2 * COARSE_SAMPLES * MAX_COARSE_STRIDE**2
    areas = np.concatenate([np.arange(4 * largest), [2**k + d for k in range(12, 40) for d in (-1, 0, 1)]])
    # Triangle k is (0, 0), (area, 0), (0, 1): its doubled area is ``area``.
    cols = np.column_stack([np.zeros_like(areas), areas, np.zeros_like(areas)]).ravel()
    rows = np.tile([0, 0, 1], len(areas))
    corners = np.arange(cols.size).reshape(-1, 3)
    numpy_strides, compiled_strides = both(monkeypatch, lambda: coarse_strides(cols, rows, corners))
    assert np.array_equal(numpy_strides, compiled_strides)
    assert set(np.unique(compiled_strides)) == {2**k for k in range(7)}
