"""The constraint graph read through windows of the DEM (core/constraints/lines.py): the vector
part built from a source that refuses any read larger than its window equals the one built over
arrays held whole, the cells it rules in any window equal that window of the whole masks, and a
DEM of 400 million cells takes constraints reading a few small windows of it.

The whole masks themselves are checked against GEOS in test_lines.py; here the windows are
compared with them on hypothesis's random lines, lakes (some with an island), boundaries (some
with a hole) and nodata, and with a GeoTIFF written by GDAL and read by ``RasterSource``.
"""

import pickle
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from constraint_cases import (  # noqa: E402
    ConstraintCase,
    Lake,
    Line,
    breakline_grid_coordinates,
    lake_and_boundary_grid_coordinates,
    terrains,
    to_world,
)
from hypothesis import assume, event, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.configuration import set_hypothesis_home_dir  # noqa: E402
from terrain import fractal_terrain  # noqa: E402

from dem_simplifier.core.constraints.lines import (  # noqa: E402
    BOUNDARY,
    FLAT,
    HARD,
    Boundary,
    Breakline,
    ConstraintLines,
    Constraints,
    FlatArea,
    constraint_graph,
    constraint_lines,
)
from dem_simplifier.core.errors import InputError  # noqa: E402
from dem_simplifier.core.sampling import DemGrid  # noqa: E402
from dem_simplifier.core.tiles.source import RasterSource  # noqa: E402

set_hypothesis_home_dir(Path(__file__).resolve().parents[3] / "build" / "hypothesis")
EXAMPLES = settings(max_examples=100, deadline=None, derandomize=True, database=None, print_blob=True)
VECTOR_FIELDS = ("u", "v", "z", "segments", "kind", "feature", "z_from_dem", "flat_z")


def in_memory(z, valid):
    """The DEM of arrays ``z`` and ``valid`` in unit cells."""
    return DemGrid(z, valid, (0.0, 1.0, 0.0, 0.0, 0.0, 1.0))


class BoundedReads:
    """A DEM read through ``dem`` that fails any read of more than ``limit`` cells, and keeps
    the shape of every read."""

    def __init__(self, dem, limit):
        self.dem, self.limit, self.reads = dem, limit, []

    @property
    def shape(self):
        return self.dem.shape

    def read(self, rows, cols):
        cells = (rows[1] - rows[0] + 1) * (cols[1] - cols[0] + 1)
        assert cells <= self.limit, f"read rows {rows}, columns {cols}: {cells} cells > {self.limit}"
        z, valid = self.dem.read(rows, cols)
        self.reads.append(z.shape)
        return z, valid


def assert_same_vector_part(lines, graph):
    for name in VECTOR_FIELDS:
        got, want = getattr(lines, name), getattr(graph, name)
        assert got.dtype == want.dtype and got.shape == want.shape, name
        assert np.array_equal(got, want, equal_nan=want.dtype.kind == "f"), name


def assert_windows_ruled_alike(lines, graph, valid, windows):
    """Each window ``(r0, r1, c0, c1)`` (ends excluded) of ``lines``' ruled cells is that window
    of ``graph``'s whole masks."""
    for r0, r1, c0, c1 in windows:
        counted, flat_cells = lines.ruled_cells(valid[r0:r1, c0:c1], r0, c0)
        assert counted.dtype == bool and flat_cells.dtype == np.int64
        assert np.array_equal(counted, graph.counted[r0:r1, c0:c1]), (r0, r1, c0, c1)
        assert np.array_equal(flat_cells, graph.flat_cells[r0:r1, c0:c1]), (r0, r1, c0, c1)


# ------------------------------------------------------------------------------------------------
# Random constraints


@st.composite
def windowed_cases(draw):
    """A :class:`ConstraintCase` of tests/constraint_cases.py's random lines, lake and boundary on
    a generated terrain, the boundary (with its hole, or the lake as an island) sometimes a lake
    instead, and nodata at random (everywhere: lakes without z and boundaries are refused)."""
    z, geotransform, tolerance = draw(terrains(min_side=8, max_side=30))
    shape = z.shape
    lake, boundary = draw(lake_and_boundary_grid_coordinates(shape))
    lines = tuple(
        Line(to_world(geotransform, *line.T), draw(st.booleans())) for line in draw(breakline_grid_coordinates(shape))
    )
    lake_z = draw(st.sampled_from([None, 50.0]))
    lakes, polygons = [], []
    if boundary is not None and draw(st.booleans()):
        rings = list(boundary) + ([] if lake is None else [lake])
        event(f"a lake with {len(rings) - 1} island(s)")
        lakes.append(Lake(tuple(to_world(geotransform, *ring.T) for ring in rings), lake_z))
    else:
        if lake is not None:
            lakes.append(Lake((to_world(geotransform, *lake.T),), lake_z))
        if boundary is not None:
            polygons.append(tuple(to_world(geotransform, *ring.T) for ring in boundary))
    nodata = draw(st.sampled_from([0.0, 0.3, 0.8, 1.0]))
    event(f"nodata: {nodata:.0%}")
    valid = np.random.default_rng(draw(st.integers(0, 2**16))).random(shape) >= nodata
    return ConstraintCase("windowed", z, valid, geotransform, tolerance, lines, tuple(lakes), tuple(polygons))


@st.composite
def windows(draw, shape, count=6):
    """``count`` windows ``(r0, r1, c0, c1)`` (ends excluded) of a raster of ``shape``: anywhere,
    single rows and columns, and the whole raster."""
    rows, cols = shape
    found = [(0, rows, 0, cols)]
    for _ in range(count - 1):
        r0, c0 = draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1))
        found.append((r0, draw(st.integers(r0 + 1, rows)), c0, draw(st.integers(c0 + 1, cols))))
    return found


@EXAMPLES
@given(windowed_cases(), st.data())
def test_the_ruled_cells_of_any_window_are_that_window_of_the_whole_masks(case, data):
    constraints = case.core_constraints()
    try:
        graph = constraint_graph(constraints, case.z, case.valid, case.tolerance)
    except InputError:
        assume(False)  # the refusals are compared in the next test
    lines = constraint_lines(constraints, in_memory(case.z, case.valid), case.tolerance)
    assert_windows_ruled_alike(lines, graph, case.valid, data.draw(windows(case.shape)))


@EXAMPLES
@given(windowed_cases(), st.sampled_from([4, 7, 30, 200]))
def test_a_source_refusing_larger_reads_gives_the_vector_part_and_refusals_of_the_whole_arrays(case, limit):
    constraints = case.core_constraints()
    source = BoundedReads(in_memory(case.z, case.valid), limit)
    try:
        graph = constraint_graph(constraints, case.z, case.valid, case.tolerance)
    except InputError as whole_error:
        event("refused")
        with pytest.raises(InputError) as windowed_error:
            constraint_lines(constraints, source, case.tolerance, window_cells=limit)
        assert str(windowed_error.value) == str(whole_error)
        return
    assert_same_vector_part(constraint_lines(constraints, source, case.tolerance, window_cells=limit), graph)


# ------------------------------------------------------------------------------------------------
# A GeoTIFF read window by window


def square(c0, r0, c1, r1):
    return np.array([c0, c1, c1, c0], dtype=float), np.array([r0, r0, r1, r1], dtype=float)


def river_lake_boundary(rows, cols):
    """Every kind of constraint on a ``rows`` x ``cols`` DEM: hard lines without and with Z, a soft
    line, a lake without z with an island, a lake with z and a boundary with a hole."""
    hard = Breakline(1, np.array([1.3, 30.7, cols - 2.2]), np.array([2.1, 25.0, rows - 3.4]), None, True)
    with_z = Breakline(2, np.array([2.0, cols - 3.0]), np.array([rows - 5.0, 4.0]), np.array([40.0, 60.0]), True)
    soft = Breakline(3, np.array([0.0, cols - 1.0]), np.array([rows / 3, rows / 3 + 0.4]), None, False)
    lake = FlatArea(4, (square(40.5, 8.5, 60.25, 20.75), square(45.0, 12.0, 50.0, 15.0)), None)
    pond = FlatArea(5, (square(10.2, 40.1, 18.9, 47.3),), 35.0)
    boundary = Boundary(6, (square(-3.0, -3.0, cols + 2.0, rows - 6.5), square(70.0, 30.0, 80.0, 40.0)))
    return Constraints((hard, with_z, soft), (lake, pond), (boundary,))


def test_a_geotiff_read_window_by_window_gives_the_graph_of_the_whole_band(make_geotiff):
    rows, cols = 65, 97
    z = fractal_terrain(129, seed=5, relief=100.0)[:rows, :cols]
    z[20:31, 25:36] = -9999.0  # nodata around the hard line's vertex at column 30.7, row 25
    z[44, 14] = -9999.0  # and in the pond, whose z is its own
    source = RasterSource.open(make_geotiff("dem.tif", z, nodata=-9999.0))
    whole_z, whole_valid = source.read((0, rows - 1), (0, cols - 1))
    constraints = river_lake_boundary(rows, cols)
    graph = constraint_graph(constraints, whole_z, whole_valid, 10.0)
    assert np.isnan(graph.z[(graph.u == round(30.7 * 16)) & (graph.v == 25 * 16)]).all()
    bounded = BoundedReads(source, 300)
    lines = constraint_lines(constraints, bounded, 10.0, window_cells=300)
    assert_same_vector_part(lines, graph)
    assert max(r * c for r, c in bounded.reads) <= 300 and len(bounded.reads) > 1
    # The masks of tiles read from the file, after a trip through pickle (to a worker).
    lines = pickle.loads(pickle.dumps(lines))
    for r0, r1 in ((0, 20), (20, 41), (41, rows)):
        for c0, c1 in ((0, 33), (33, 62), (62, cols)):
            counted, flat_cells = lines.ruled_cells(source.read((r0, r1 - 1), (c0, c1 - 1))[1], r0, c0)
            assert np.array_equal(counted, graph.counted[r0:r1, c0:c1])
            assert np.array_equal(flat_cells, graph.flat_cells[r0:r1, c0:c1])
    # The case rules something in every way: lake cells of both lakes, nodata, cells outside.
    assert set(np.unique(graph.flat_cells)) == {-1, 0, 1}
    assert not graph.counted[~whole_valid].any() and not graph.counted[-4:].any()
    assert graph.counted.any() and not graph.counted[35, 75]


def test_a_cell_two_lakes_touch_at_is_the_later_ones_for_the_lowest_value_too():
    rows, cols = np.mgrid[0:13, 0:13]
    z = np.abs(rows - 6.0) + np.abs(cols - 6.0)  # lowest at the corner the lakes share
    valid = np.ones(z.shape, dtype=bool)
    first, later = FlatArea(1, (square(2, 2, 6, 6),), None), FlatArea(2, (square(6, 6, 10, 10),), None)
    constraints = Constraints(flat_areas=(first, later))
    graph = constraint_graph(constraints, z, valid, 1.0)
    assert graph.flat_cells[6, 6] == 1 and list(graph.flat_z) == [1.0, 0.0]
    lines = constraint_lines(constraints, BoundedReads(in_memory(z, valid), 5), 1.0, window_cells=5)
    assert_same_vector_part(lines, graph)
    assert_windows_ruled_alike(lines, graph, valid, [(4, 9, 5, 7), (6, 7, 0, 13), (0, 13, 6, 7)])


# ------------------------------------------------------------------------------------------------
# A DEM far larger than memory


class PlaneDem:
    """A ``rows`` x ``cols`` DEM never held whole: z = 100 + row / 2 + col / 4, made per window,
    nodata in the cells of ``holes`` (``(r0, r1, c0, c1)``, ends excluded)."""

    def __init__(self, rows, cols, holes=()):
        self.shape, self.holes = (rows, cols), holes

    def read(self, rows, cols):
        r = np.arange(max(rows[0], 0), min(rows[1], self.shape[0] - 1) + 1)
        c = np.arange(max(cols[0], 0), min(cols[1], self.shape[1] - 1) + 1)
        valid = np.ones((len(r), len(c)), dtype=bool)
        for r0, r1, c0, c1 in self.holes:
            valid[np.ix_((r >= r0) & (r < r1), (c >= c0) & (c < c1))] = False
        return 100.0 + np.add.outer(r / 2, c / 4), valid


LARGE = 20_000
LIMIT = 1 << 16


def test_a_dem_of_400_million_cells_takes_constraints_reading_small_windows():
    line = Breakline(1, np.array([100.25, 19_000.5]), np.array([100.0, 15_000.75]), None, True)
    lake = FlatArea(2, (square(5000.5, 7000.5, 5300.5, 7200.5),), None)
    boundary = Boundary(3, (square(-10.0, -10.0, LARGE + 10.0, LARGE + 10.0),))
    source = BoundedReads(PlaneDem(LARGE, LARGE), LIMIT)
    lines = constraint_lines(Constraints((line,), (lake,), (boundary,)), source, 1.0, window_cells=LIMIT)
    assert sum(r * c for r, c in source.reads) < 1_000_000
    # The plane's bilinear value at the line's points, its lowest cell in the lake.
    on_line = np.unique(lines.segments[(lines.kind & HARD) != 0])
    rows, cols = lines.v[on_line] / 16, lines.u[on_line] / 16
    np.testing.assert_allclose(lines.z[on_line], 100 + rows / 2 + cols / 4, rtol=1e-12)
    assert lines.flat_z[0] == 100 + 7001 / 2 + 5001 / 4
    assert [outline.kind for outline in lines.outlines] == [FLAT, BOUNDARY]
    # A window over the lake's corner: lake cells from row 7001, column 5001 on.
    valid = np.ones((10, 10), dtype=bool)
    counted, flat_cells = lines.ruled_cells(valid, 6996, 4996)
    lake_cells = np.zeros((10, 10), dtype=bool)
    lake_cells[5:, 5:] = True
    assert np.array_equal(flat_cells, np.where(lake_cells, 0, -1)) and np.array_equal(counted, ~lake_cells)


def test_a_boundary_over_nodata_of_a_large_dem_is_refused_after_reading_its_window_only():
    hole = (3000, 4000, 3000, 4000)
    part = Boundary(7, (square(3000.5, 3000.5, 3990.5, 3990.5),))
    source = BoundedReads(PlaneDem(LARGE, LARGE, holes=(hole,)), LIMIT)
    with pytest.raises(InputError, match="boundary feature 7 covers no valid DEM cell"):
        constraint_lines(Constraints(boundary=(part,)), source, 1.0, window_cells=LIMIT)
    assert 990 * 990 <= sum(r * c for r, c in source.reads) <= 2 * 992 * 992


def test_windows_too_small_or_outside_the_raster_are_refused():
    z, valid = np.zeros((5, 6)), np.ones((5, 6), dtype=bool)
    line = Breakline(1, np.array([0.0, 5.0]), np.array([0.0, 4.0]), None, True)
    with pytest.raises(ValueError, match="at least 4 cells"):
        constraint_lines(Constraints((line,)), in_memory(z, valid), 1.0, window_cells=3)
    lines = constraint_lines(Constraints((line,)), in_memory(z, valid), 1.0)
    assert isinstance(lines, ConstraintLines)
    with pytest.raises(ValueError, match="not inside"):
        lines.ruled_cells(valid[:3, :3], 3, 4)
    with pytest.raises(ValueError, match="not the raster's"):
        lines.graph(valid[:3])
