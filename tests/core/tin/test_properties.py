"""Property-based tests of the ε bound and the coverage of every TIN method on generated DEMs.

Hypothesis draws small DEMs (1 to 40 rows and columns) of every kind: smooth, fractal, stepped
(terraces and a cliff), constant, integer-valued; with voids, islets in a sea of nodata, lone
cells, cutting rows and columns and one-cell-wide strips between voids; nodata as NaN, as a
number, or both; in float64, float32 or integers; on square, oblong, geographic and south-up
cells; and ε from near the floating-point resolution of the elevations to three times their
relief.  Each TIN is checked by :func:`tin_checks.assert_within`, which re-measures the error and the
coverage from the returned world coordinates.  The only refusals allowed are the documented
ones, each where its condition holds and with its message.

The number of examples is the hypothesis profile's (tests/core/tin/conftest.py): a few dozen per
test in ``make test``, a thousand with ``DEM_SIMPLIFIER_HYPOTHESIS=nightly``.
"""

from dataclasses import dataclass

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import event, given, note  # noqa: E402  (hypothesis may be missing)
from hypothesis import strategies as st  # noqa: E402  (hypothesis may be missing)
from terrain import GEOTRANSFORM, fractal_window, smooth_surface, stepped_surface  # noqa: E402
from tin_checks import assert_within, coverable_by_brute_force  # noqa: E402

from dem_simplifier.core.dem_options import TECHNIQUES  # noqa: E402
from dem_simplifier.core.patches import simplify_patches  # noqa: E402
from dem_simplifier.core.sampling import grid_from_array  # noqa: E402
from dem_simplifier.core.tin.domain import NODATA_MODES  # noqa: E402
from dem_simplifier.core.tin.grid_tin import simplify_grid  # noqa: E402

MAX_SIDE = 40

# Surfaces by kind, as functions of (rows, cols, seed), before scaling and rounding.
SURFACES = {
    "smooth": smooth_surface,
    "fractal": fractal_window,
    "rough fractal": lambda rows, cols, seed: fractal_window(rows, cols, seed, roughness=0.8),
    "stepped": stepped_surface,
    "constant": lambda rows, cols, seed: np.zeros((rows, cols)),
}
# Terraces give the patch methods planes to outline; the other surfaces rarely do.
SURFACE_NAMES = tuple(sorted(SURFACES))
PATCH_SURFACES = ("stepped",) * 4 + SURFACE_NAMES
RELIEFS = (1e-3, 1.0, 100.0, 5000.0)
OFFSETS = (0.0, -420.5, 8848.0, 1e5)
# How nodata is written in the band.
ENCODINGS = ("float64 NaN", "float32 NaN", "float64 -9999", "float64 NaN and -9999", "integer")
GEOTRANSFORMS = {
    "oblong cells": GEOTRANSFORM,
    "unit cells": (0.0, 1.0, 0.0, 0.0, 0.0, -1.0),
    "geographic": (-105.5, 1 / 3600, 0.0, 40.25, 0.0, -1 / 3600),
    "south-up": (1e6, 0.5, 0.0, -2e6, 0.0, 0.25),
}
# ε exactly at the steps of integer data, where an error equal to ε must pass.
WHOLE_TOLERANCES = (0.5, 1.0, 2.0, 5.0)
# The smallest ε, relative to the largest elevation, that every method must accept: 450 units of
# float64 rounding.  Below about 64 units it is refused.
RESOLUTION = 1e-13


@dataclass(frozen=True)
class Dem:
    """A generated DEM band with what the test needs to know about it."""

    band: np.ndarray
    nodata: object
    valid: np.ndarray
    geotransform: tuple
    tolerance: float

    def grid(self):
        return grid_from_array(self.band, self.geotransform, nodata=self.nodata)


@st.composite
def valid_masks(draw, rows, cols):
    """Which cells hold data: all or none to start with (data with voids, or a sea of nodata
    with islets), speckled at random, then edited by blocks, whole rows and columns, diagonals,
    lone cells and one-cell-wide strips of data between two strips of nodata."""
    start = draw(st.sampled_from(["data", "sea"]))
    event(f"mask: {start}")
    mask = np.full((rows, cols), start == "data")
    speckle = draw(st.sampled_from([0.0, 0.05, 0.2, 0.5]))
    if speckle:
        rng = np.random.default_rng(draw(st.integers(0, 2**16)))
        mask ^= rng.random(mask.shape) < speckle
    row, col = st.integers(0, rows - 1), st.integers(0, cols - 1)
    edits = st.one_of(
        st.tuples(st.just("block"), row, col, st.integers(1, 8), st.integers(1, 8), st.booleans()),
        st.tuples(st.just("row"), row, st.booleans()),
        st.tuples(st.just("column"), col, st.booleans()),
        st.tuples(st.just("diagonal"), row, col, st.integers(2, MAX_SIDE), st.booleans()),
        st.tuples(st.just("cell"), row, col, st.booleans()),
        st.tuples(st.just("strip"), row, col, st.integers(2, MAX_SIDE), st.booleans()),
    )
    for edit in draw(st.lists(edits, max_size=6)):
        kind = edit[0]
        if kind == "block":
            _, r, c, height, width, value = edit
            mask[r : r + height, c : c + width] = value
        elif kind == "row":
            mask[edit[1], :] = edit[2]
        elif kind == "column":
            mask[:, edit[1]] = edit[2]
        elif kind == "diagonal":
            _, r, c, length, value = edit
            steps = np.arange(min(length, rows - r, cols - c))
            mask[r + steps, c + steps] = value
        elif kind == "cell":
            mask[edit[1], edit[2]] = edit[3]
        else:
            _, r, c, length, horizontal = edit
            if horizontal:
                mask[max(r - 1, 0) : r + 2, c : c + length] = False
                mask[r, c : c + length] = True
            else:
                mask[r : r + length, max(c - 1, 0) : c + 2] = False
                mask[r : r + length, c] = True
        event(f"mask edit: {kind}")
    return mask


def encoded(z, valid, encoding, draw):
    """The band and nodata value of elevations ``z`` with cells ``~valid`` written as nodata."""
    if encoding == "integer":
        z = np.rint(z)
        dtype = np.int16 if np.abs(z).max() < 2**15 - 1 else np.int32
        nodata = int(np.iinfo(dtype).min)
        return np.where(valid, z, nodata).astype(dtype), nodata
    dtype = np.float32 if encoding == "float32 NaN" else np.float64
    z = z.astype(dtype)
    if encoding.endswith("NaN"):
        return np.where(valid, z, np.nan).astype(dtype), draw(st.sampled_from([None, -9999.0]))
    as_nan = draw(st.booleans()) if encoding == "float64 NaN and -9999" else False
    void = np.where(valid, z, -9999.0)
    if as_nan:
        void[~valid & (np.indices(z.shape).sum(axis=0) % 2 == 0)] = np.nan
    return void, -9999.0


@st.composite
def tolerances(draw, z, valid):
    """ε relative to the relief (1e-7 to 3 times it), at a whole step, or near the resolution of
    the elevations; never below ``RESOLUTION`` of the largest, which may be refused (see
    test_a_tolerance_below_the_resolution_of_the_elevations_is_refused)."""
    values = z[valid] if valid.any() else np.zeros(1)
    relief = float(np.ptp(values)) or 1.0
    largest = max(float(np.abs(values).max()), 1.0)
    kind = draw(st.sampled_from(["relative", "whole", "near resolution"]))
    event(f"tolerance: {kind}")
    if kind == "relative":
        tolerance = relief * 10 ** draw(st.floats(-7.0, 0.5))
    elif kind == "whole":
        tolerance = draw(st.sampled_from(WHOLE_TOLERANCES))
    else:
        tolerance = largest * 10 ** draw(st.floats(np.log10(RESOLUTION), -10.0))
    return max(tolerance, RESOLUTION * largest)


@st.composite
def dems(draw, surfaces=SURFACE_NAMES):
    """A :class:`Dem`: a surface of one of ``surfaces`` (names of ``SURFACES``, repeated to draw
    it more often) scaled to a relief and offset, a mask of valid cells, nodata written in one of
    the ``ENCODINGS``, cells and ε.  One in ten is a single row or column."""
    rows, cols = draw(st.integers(2, MAX_SIDE)), draw(st.integers(2, MAX_SIDE))
    line = draw(st.sampled_from(["grid"] * 18 + ["row", "column"]))
    rows, cols = (1 if line == "row" else rows), (1 if line == "column" else cols)
    surface = draw(st.sampled_from(surfaces))
    z = SURFACES[surface](rows, cols, draw(st.integers(0, 2**16)))
    z = z * draw(st.sampled_from(RELIEFS)) / max(float(np.ptp(z)), 1e-300) + draw(st.sampled_from(OFFSETS))
    valid = draw(valid_masks(rows, cols))
    encoding = draw(st.sampled_from(ENCODINGS))
    band, nodata = encoded(z, valid, encoding, draw)
    z = np.asarray(band, dtype=np.float64)  # the elevations the DEM holds, rounded as stored
    cells = draw(st.sampled_from(sorted(GEOTRANSFORMS)))
    event(f"surface: {surface}")
    event(f"nodata: {encoding}")
    event(f"cells: {cells}")
    event(f"size: {'a row or column' if min(rows, cols) == 1 else 'up to 10' if max(rows, cols) <= 10 else 'larger'}")
    return Dem(band, nodata, valid, GEOTRANSFORMS[cells], draw(tolerances(z, valid)))


def collinear(cells):
    """True when the centres of the cells of the mask ``cells`` lie on one line."""
    centres = np.argwhere(cells)
    return np.linalg.matrix_rank(centres - centres[0]) < 2


def check_simplification(dem, simplify, nodata_mode, outline_tolerance):
    """``simplify(grid, ε, nodata_mode=..., outline_tolerance=...)`` of ``dem`` keeps ε at every
    valid cell and covers what the nodata mode demands, or refuses with the documented message
    exactly where the documented condition holds."""
    note(f"band = np.array({dem.band.tolist()!r}, dtype=np.{dem.band.dtype})")
    note(f"nodata = {dem.nodata!r}, geotransform = {dem.geotransform!r}, tolerance = {dem.tolerance!r}")
    if not dem.valid.any():
        event("refused: no valid cell")
        with pytest.raises(ValueError, match="the raster has no valid cell"):
            dem.grid()
        return
    grid = dem.grid()
    np.testing.assert_array_equal(grid.valid, dem.valid)
    options = {"nodata_mode": nodata_mode, "outline_tolerance": outline_tolerance}
    if collinear(coverable_by_brute_force(grid.valid, nodata_mode, outline_tolerance)):
        event("refused: collinear cells")
        with pytest.raises(ValueError, match="the valid cells are collinear"):
            simplify(grid, dem.tolerance, **options)
        return
    tin = simplify(grid, dem.tolerance, **options)
    assert_within(grid, tin, dem.tolerance, outline_tolerance)


@pytest.mark.parametrize("nodata_mode", NODATA_MODES)
@pytest.mark.parametrize("method", sorted(TECHNIQUES))
@given(dem=dems(), outline_tolerance=st.integers(0, 2))
def test_every_method_keeps_the_bound_and_the_coverage(method, nodata_mode, dem, outline_tolerance):
    geographic = dem.geotransform == GEOTRANSFORMS["geographic"]

    def simplify(grid, tolerance, **options):
        return simplify_grid(grid, tolerance, method=method, geographic=geographic, **options)

    check_simplification(dem, simplify, nodata_mode, outline_tolerance)


@pytest.mark.parametrize("nodata_mode", NODATA_MODES)
@pytest.mark.parametrize("measured", [False, True], ids=["partition", "auto"])
@given(dem=dems(PATCH_SURFACES), outline_tolerance=st.integers(0, 2), method=st.sampled_from(sorted(TECHNIQUES)))
def test_the_patch_methods_keep_the_bound_and_the_coverage(measured, nodata_mode, dem, outline_tolerance, method):
    def simplify(grid, tolerance, **options):
        tin = simplify_patches(grid, tolerance, method=method, measured=measured, **options)
        event(f"patches kept: {min(tin.n_patches, 3)}{'+' if tin.n_patches >= 3 else ''}")
        return tin

    check_simplification(dem, simplify, nodata_mode, outline_tolerance)


@pytest.mark.parametrize("simplify", [simplify_grid, simplify_patches], ids=["tin", "patches"])
@given(dem=dems(), nodata_mode=st.sampled_from(NODATA_MODES), exponent=st.floats(-18.0, -15.0))
def test_a_tolerance_below_the_resolution_of_the_elevations_is_refused(simplify, dem, nodata_mode, exponent):
    # Elevations near z are float64 multiples of about 2e-16 z: no TIN can promise less.
    hypothesis.assume(dem.valid.any())
    grid = dem.grid()
    largest = float(np.abs(grid.z[grid.valid]).max())
    hypothesis.assume(largest > 0)
    refusal = "below the floating-point resolution of elevations"
    if collinear(coverable_by_brute_force(grid.valid, nodata_mode)):
        refusal += "|the valid cells are collinear"  # whichever is checked first
    with pytest.raises(ValueError, match=refusal):
        simplify(grid, largest * 10**exponent, nodata_mode=nodata_mode)


@given(dem=dems(), nodata_mode=st.sampled_from(NODATA_MODES), method=st.sampled_from(sorted(TECHNIQUES)))
def test_the_compiled_loops_make_the_same_tin_as_numpy(dem, nodata_mode, method):
    pytest.importorskip("numba")
    from test_compiled_loops import assert_same_fields, both

    hypothesis.assume(dem.valid.any())
    grid = dem.grid()
    hypothesis.assume(not collinear(coverable_by_brute_force(grid.valid, nodata_mode)))
    with pytest.MonkeyPatch.context() as monkeypatch:
        assert_same_fields(
            *both(monkeypatch, lambda: simplify_grid(grid, dem.tolerance, method=method, nodata_mode=nodata_mode))
        )


# Minimal counterexamples the property tests found, kept as explicit regression tests.


@pytest.mark.parametrize("simplify", [simplify_grid, simplify_patches], ids=["tin", "patches"])
def test_an_outline_tolerance_of_0_leaves_cells_between_voids_as_vertices_like_holes(simplify):
    # Two one-cell rows of data across a row of nodata: with no nodata centre coverable no
    # triangle fits, so the cells are vertices of none, as in holes mode (this raised
    # RuntimeError "4 samples uncovered" in outline mode).
    grid = grid_from_array([[0.0, 0.0], [np.nan, np.nan], [0.0, 0.0]], GEOTRANSFORMS["unit cells"])
    for nodata_mode in ("holes", "outline"):
        tin = simplify(grid, 1.0, nodata_mode=nodata_mode, outline_tolerance=0)
        assert len(tin.triangles) == 0 and len(tin.vertices) == 4 and tin.n_uncovered == 0
        assert_within(grid, tin, 1.0, outline_tolerance=0)


@pytest.mark.parametrize("simplify", [simplify_grid, simplify_patches], ids=["tin", "patches"])
def test_a_cell_whose_neighbours_lie_in_a_sliver_through_a_gap_is_still_covered(simplify):
    # A lone cell above a one-cell column of data, two rows of uncoverable cells between them:
    # a sliver triangle through the gap held every neighbour of the column's top cell (8, 0)
    # without having it as a corner, so no triangle came to hold it (RuntimeError "1 samples
    # uncovered" in outline mode, found by the nightly profile).
    band = np.full((13, 6), np.nan)
    band[3, 1] = 0.00054788908544532
    band[8:12, 0] = [0.0008951892377405683, 0.0007706031205254959, 0.000843927537220984, 0.0006559771034055173]
    grid = grid_from_array(band, GEOTRANSFORMS["geographic"])
    tolerance = 3.473001522952484e-05
    tin = simplify(grid, tolerance, method="fit", nodata_mode="outline", outline_tolerance=1)
    assert_within(grid, tin, tolerance, outline_tolerance=1)
