"""The compiled seam profile (numba) gives the Python greedy's vertices and elevations bit for bit.

Each test runs the same profile with :data:`core.compiled.enabled` off and on and compares the
results as bytes, so that even the sign of a zero counts: random corridors with and without
fixed ends and vertices at their samples (NaN where free), positions a fixed point stands on
(no width), tiny and all-fixed corridors, elevations on a lattice (exact zeros when clipping and
going back), long smooth corridors whose links outrun the lookahead, samples on their intervals'
ends (every sparse candidate misses), the runs and fixed points of :func:`run_profiles`, and a
whole tiled run in every nodata mode.
"""

import os
import subprocess
import sys

import numpy as np
import pytest
from terrain import fractal_terrain
from twins import both

from dem_simplifier.core.outputs import write_geotiff
from dem_simplifier.core.tiles import MemorySink, seams, simplify_raster
from dem_simplifier.core.tiles.seams import profile_vertices, run_profiles

pytest.importorskip("numba")


def assert_same_profile(python, compiled_profile):
    for expected, actual in zip(python, compiled_profile):
        assert expected.dtype == actual.dtype and expected.tobytes() == actual.tobytes()


def random_corridor(rng):
    """Positions, bounds and keyword arguments of :func:`profile_vertices`, of every kind."""
    n = int(rng.integers(2, 300))
    x = np.cumsum(rng.integers(1, 3, n) if rng.random() < 0.5 else rng.uniform(0.05, 2.0, n)).astype(np.float64)
    z = np.cumsum(rng.normal(0.0, rng.uniform(0.1, 3.0), n))
    width = rng.uniform(0.0, 2.0) * rng.uniform(0.2, 1.0, n)
    width[rng.random(n) < 0.05] = 0.0  # fixed points
    options = {}
    if rng.random() < 0.4:
        options["fixed_start"] = z[0] + rng.uniform(-1, 1) * width[0]
    if rng.random() < 0.4:
        options["fixed_end"] = z[-1] + rng.uniform(-1, 1) * width[-1]
    if rng.random() < 0.4:
        options["sampled"] = np.where(rng.random(n) < rng.uniform(0.1, 1.0), z, np.nan)
    return x, z - width, z + width, options


@pytest.mark.parametrize("seed", range(60))
def test_random_corridors_give_the_same_profile(monkeypatch, seed):
    x, lo, hi, options = random_corridor(np.random.default_rng(seed))
    assert_same_profile(*both(monkeypatch, lambda: profile_vertices(x, lo, hi, **options)))


@pytest.mark.parametrize("seed", range(20))
def test_lattice_elevations_give_the_same_profile(monkeypatch, seed):
    # Integer positions and elevations, half-integer widths: lines through corners of the
    # corridor, values of exactly zero and equal polygon vertices everywhere.
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 120))
    x = np.arange(n, dtype=np.float64)
    z = np.cumsum(rng.integers(-2, 3, n)).astype(np.float64)
    width = rng.integers(1, 4, n) / 2
    sampled = np.where(rng.random(n) < 0.5, z, np.nan) if seed % 2 else None
    assert_same_profile(*both(monkeypatch, lambda: profile_vertices(x, z - width, z + width, sampled=sampled)))


@pytest.mark.parametrize(
    "x, lo, hi, options",
    [
        ([0.0], [1.0], [2.0], {}),
        ([0.0, 3.0], [1.0, -1.0], [2.0, 0.5], {}),
        ([0.0, 3.0], [1.0, -1.0], [2.0, 0.5], {"fixed_start": 1.5}),
        ([0.0, 3.0], [1.0, -1.0], [2.0, 0.5], {"fixed_start": 1.5, "fixed_end": 0.0}),
        ([0.0, 1.0, 2.0], [0.0, 5.0, 0.0], [1.0, 6.0, 1.0], {}),
        ([0.0, 1.0, 2.0], [0.0, 5.0, 0.0], [1.0, 6.0, 1.0], {"sampled": [np.nan, 5.0, np.nan]}),
        ([0.0, 0.5, 2.0, 7.0], [1.0, 2.0, 0.0, 4.0], [1.0, 2.0, 0.0, 4.0], {}),  # every position fixed
        ([0.0, 0.5, 2.0, 7.0], [1.0, 2.0, 0.0, 4.0], [1.0, 2.5, 0.0, 4.0], {"fixed_end": 4.0}),
        ([0.0, 1.0, 2.0, 3.0], [-0.0, 0.0, -0.0, 0.0], [0.0, 1.0, 0.0, 1.0], {}),  # signed zeros
    ],
)
def test_tiny_and_fixed_corridors_give_the_same_profile(monkeypatch, x, lo, hi, options):
    x, lo, hi = (np.array(values) for values in (x, lo, hi))
    sampled = options.get("sampled")
    options = dict(options, sampled=None if sampled is None else np.array(sampled))
    assert_same_profile(*both(monkeypatch, lambda: profile_vertices(x, lo, hi, **options)))


@pytest.mark.parametrize("seed", range(4))
def test_long_links_give_the_same_profile(monkeypatch, seed):
    # Links of hundreds of positions: the sparse candidates, then those around the best.
    rng = np.random.default_rng(seed)
    x = np.arange(3000, dtype=np.float64)
    z = 40 * np.sin(x / rng.uniform(150, 400)) + rng.normal(0, 0.3, x.size)
    python, compiled_profile = both(monkeypatch, lambda: profile_vertices(x, z - 2, z + 2, fixed_end=z[-1]))
    assert_same_profile(python, compiled_profile)
    assert np.diff(python[0]).max() > 2 * seams.LOOKAHEAD


@pytest.mark.parametrize("seed", range(1, 7))  # seeds whose greedy falls back
def test_samples_on_their_intervals_ends_give_the_same_profile(monkeypatch, seed):
    """Vertices at samples on the ends of their intervals: the sparse candidates all miss their
    samples now and then, and every position back from the farthest is tried."""
    rng = np.random.default_rng(seed)
    n, width = 600, 3.0
    z = np.cumsum(rng.normal(0, 1, n))
    x = np.arange(n, dtype=np.float64)
    sampled = z + width * rng.choice([-1.0, 1.0], n)
    tried = {"sparse": 0, "around": 0}
    candidates = seams._candidates

    def counted(start, last, around=None):
        tried["sparse" if around is None else "around"] += 1
        return candidates(start, last, around)

    monkeypatch.setattr(seams, "_candidates", counted)
    python, compiled_profile = both(monkeypatch, lambda: profile_vertices(x, z - width, z + width, sampled=sampled))
    assert_same_profile(python, compiled_profile)
    # The Python greedy looked around the best fewer times than it chose a vertex: it fell back.
    assert tried["around"] < tried["sparse"]


@pytest.mark.parametrize("seed", range(20))
def test_the_compiled_steps_are_the_python_ones(seed):
    """Clipping, the range of a polygon's lines and the way back, on convex polygons with
    repeated and signed-zero vertices, half-planes through their vertices, and targets beyond
    their lines (where rounding would leave :func:`seams._through` no hit)."""
    from dem_simplifier.core.realism.profile import clip_lines
    from dem_simplifier.core.tiles import compiled_seams

    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, int(rng.integers(1, 9))))
    points = np.column_stack([np.cos(angles), 3 * np.sin(angles)]) * rng.uniform(0.5, 4)
    if seed % 2:
        points = np.round(points)  # repeats and zeros of either sign
        points[rng.random(len(points)) < 0.3] *= -0.0
    polygon = [tuple(point) for point in points.tolist()]
    a, s = np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])
    count = len(polygon)
    out_a, out_s, values = np.empty(2 * count), np.empty(2 * count), np.empty(count)
    reach = seams._Reach([0.0, 1.0], [-np.inf, -1.0], [np.inf, 1.0], 10.0)
    for d in [0.0, -0.0, 1.0, *rng.uniform(-3, 3, 5)]:
        through = rng.choice(points[:, 0] + points[:, 1] * d)
        for alpha, gamma in [(1.0, through), (-1.0, -through), *zip(rng.choice([-1.0, 1.0], 4), rng.normal(0, 3, 4))]:
            clipped = clip_lines(polygon, alpha, d, gamma)
            kept = compiled_seams._cut(a, s, 0, count, alpha, d, gamma, out_a, out_s, 0, values)
            expected = polygon if kept < 0 else list(zip(out_a[:kept].tolist(), out_s[:kept].tolist()))
            assert np.array(clipped).tobytes() == np.array(expected).tobytes()
        bounds = [(-0.0, 0.0), (0.0, -0.0), tuple(np.sort(rng.normal(0, 2, 2)))][int(rng.integers(3))]
        reach.xs[1], reach.los[1], reach.his[1] = d, *bounds
        interval = compiled_seams._interval(a, s, 0, count, d, reach.los[1], reach.his[1])
        assert np.array(reach.interval(polygon, 0, 1)).tobytes() == np.array(interval).tobytes()
        for target in [through, *rng.uniform(-20, 20, 3)]:
            expected, actual = seams._through(polygon, d, target), compiled_seams._through(a, s, 0, count, d, target)
            assert np.float64(expected).tobytes() == np.float64(actual).tobytes()


@pytest.mark.parametrize("seed", range(8))
def test_runs_and_fixed_points_give_the_same_profile(monkeypatch, seed):
    """:func:`run_profiles` as the constrained seams call it: runs of coverable cells, cells
    without a bound, fixed points between cells and on them, vertices at their samples."""
    rng = np.random.default_rng(seed)
    n = 400
    z = np.cumsum(rng.normal(0, 1, n))
    coverable = rng.random(n) > 0.03
    bounded = coverable & (rng.random(n) > 0.1)
    fixed_x = np.unique(np.concatenate([rng.uniform(1, n - 2, 6), rng.integers(1, n - 1, 3)]))
    fixed_z = np.interp(fixed_x, np.arange(n), z) + rng.uniform(-0.5, 0.5, fixed_x.size)
    sampled = z if seed % 2 else None
    python, compiled_profile = both(
        monkeypatch,
        lambda: run_profiles(z - 1.5, z + 1.5, bounded, coverable, (z[0], z[-1]), fixed_x, fixed_z, sampled=sampled),
    )
    assert_same_profile(python, compiled_profile)


@pytest.mark.parametrize("nodata_mode", ["outline", "holes", "fill"])
def test_a_tiled_run_makes_the_same_tin(monkeypatch, tmp_path, nodata_mode):
    band = fractal_terrain(129, seed=11)
    band[40:70, 20:60] = -9999  # a void across seams
    path = tmp_path / "dem.tif"
    write_geotiff(path, band, (0.0, 10.0, 0.0, 1290.0, 0.0, -10.0), nodata=-9999)

    def run():
        sink = MemorySink()
        result = simplify_raster(path, 5.0, tile_size=48, workers=1, nodata_mode=nodata_mode, sinks=[sink])
        return result, sink.tin(result)

    (python_result, python_tin), (compiled_result, compiled_tin) = both(monkeypatch, run)
    assert python_result == compiled_result and python_result.n_seam_vertices > 50
    for name in ("vertices", "triangles", "sample_z"):
        expected, actual = getattr(python_tin, name), getattr(compiled_tin, name)
        assert expected.tobytes() == actual.tobytes(), name


def test_profiles_without_numba_never_import_it(tmp_path):
    """With the compiled loops switched off, a seam profile runs the Python greedy alone."""
    script = (
        "import sys, numpy as np\n"
        "from dem_simplifier.core.tiles.seams import profile_vertices\n"
        "x = np.arange(50.0)\n"
        "index, z = profile_vertices(x, np.sin(x) - 0.5, np.sin(x) + 0.5)\n"
        "assert len(index) > 2 and 'numba' not in sys.modules\n"
    )
    environment = dict(os.environ, DEM_SIMPLIFIER_COMPILED="0", PYTHONPATH=os.pathsep.join(sys.path))
    subprocess.run([sys.executable, "-c", script], check=True, env=environment, cwd=tmp_path)
