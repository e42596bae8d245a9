"""Every public function of core.realism refuses bad input with a ValueError naming the argument,
the problem and the fix (issue 18, part 5), and keeps its results in [lo, hi] and finite on
valid random input."""

import dataclasses

import numpy as np
import pytest
from realism_brute import random_polygon_triangulation, random_tin
from scipy.spatial import Delaunay

from dem_simplifier.core.realism.area import smallest_area
from dem_simplifier.core.realism.elevation_choice import Objective, choose_elevations
from dem_simplifier.core.realism.extrema import count_extrema
from dem_simplifier.core.realism.flooding import fewest_maxima, fewest_minima
from dem_simplifier.core.realism.graph import EdgeGraph, GridGraph, tin_graph
from dem_simplifier.core.realism.intervals import (
    Intervals,
    constant_intervals,
    grid_uncertainty_intervals,
    slack_intervals,
    tin_slack,
    uncertainty_intervals,
)
from dem_simplifier.core.realism.polygon import fewest_extrema_polygon
from dem_simplifier.core.realism.raster import remove_extrema
from dem_simplifier.core.realism.refine_and_choose import realistic_tin, refinement_tolerance
from dem_simplifier.core.realism.steepness import least_steep
from dem_simplifier.core.realism.terrain_measures import measure_terrain
from dem_simplifier.core.realism.triangles import tin_geometry, triangle_gradients
from dem_simplifier.core.sampling import DemGrid, grid_from_array
from dem_simplifier.core.tin.grid_tin import simplify_grid

NAN, INF = float("nan"), float("inf")
GEOTRANSFORM = (0.0, 1.0, 0.0, 0.0, 0.0, -1.0)

# A unit square in two triangles (every vertex on the boundary: a triangulated polygon).
XY = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
TRIANGLES = np.array([[0, 1, 2], [1, 3, 2]])
SQUARE = tin_graph(4, TRIANGLES)
LO, HI = np.zeros(4), np.ones(4)
BOX = Intervals(LO, HI)
GRADIENTS = triangle_gradients(XY, TRIANGLES)
# A 3 x 3 raster whose centre is nodata.
MASK = np.ones((3, 3), dtype=bool)
MASK[1, 1] = False
GRID = GridGraph(MASK)
DEM = grid_from_array(np.arange(9.0).reshape(3, 3), GEOTRANSFORM)


def with_value(array, index, value):
    """A copy of ``array`` (as float) with ``array.flat[index] = value``."""
    changed = np.array(array, dtype=np.float64)
    changed.flat[index] = value
    return changed


def _small_tin():
    """A simplified 9 x 9 DEM and its TIN, for realistic_tin."""
    x, y = np.meshgrid(np.arange(9.0), np.arange(9.0))
    grid = grid_from_array(np.sin(x / 2) + np.cos(y / 3), GEOTRANSFORM)
    return grid, simplify_grid(grid, 0.05)


TIN_DEM, TIN = _small_tin()

# (id, call, what the message must say).  Each call gets one kind of bad input and nothing else.
CASES = [
    # choose_elevations
    (
        "choose NaN reference at a valid node",
        lambda: choose_elevations(SQUARE, BOX, "minima", [NAN, 0, 0, 0]),
        r"reference is NaN or infinite at 1 node\(s\) \(the first: node 0\); give every node a finite value",
    ),
    (
        "choose NaN reference at a valid cell",
        lambda: choose_elevations(
            GRID, Intervals(np.zeros((3, 3)), np.ones((3, 3))), "extrema", with_value(np.zeros((3, 3)), 3, NAN)
        ),
        r"reference is NaN or infinite at 1 valid node\(s\) \(the first: cell \(row 1, column 0\)\)",
    ),
    (
        "choose infinite reference",
        lambda: choose_elevations(SQUARE, BOX, "maxima", [0, INF, 0, 0]),
        "reference is NaN or infinite",
    ),
    (
        "choose reference too short",
        lambda: choose_elevations(SQUARE, BOX, "minima", [0, 0, 0]),
        r"reference has shape \(3,\), not one value per node of the graph \(4 nodes\): give an array of shape \(4,\)",
    ),
    (
        "choose intervals shorter than the graph (minima)",
        lambda: choose_elevations(SQUARE, Intervals(LO[:3], HI[:3]), "minima"),
        r"intervals.lo has shape \(3,\), not one value per node of the graph \(4 nodes\)",
    ),
    (
        "choose intervals shorter than the graph (extrema)",
        lambda: choose_elevations(SQUARE, Intervals(LO[:3], HI[:3]), "extrema"),
        r"intervals.lo has shape \(3,\)",
    ),
    (
        "choose intervals shorter than the graph (area)",
        lambda: choose_elevations(SQUARE, Intervals(LO[:3], HI[:3]), "area", triangles=TRIANGLES, xy=XY),
        r"intervals.lo has shape \(3,\)",
    ),
    (
        "choose intervals of a transposed raster",
        lambda: choose_elevations(
            GridGraph(np.ones((2, 3), bool)), Intervals(np.zeros((3, 2)), np.ones((3, 2))), "minima"
        ),
        r"intervals.lo has shape \(3, 2\).*give an array of shape \(2, 3\) or \(6,\)",
    ),
    (
        "choose bounds that are not Intervals",
        lambda: choose_elevations(SQUARE, (LO, HI), "minima"),
        "intervals must be an Intervals",
    ),
    (
        "choose unknown objective",
        lambda: choose_elevations(SQUARE, BOX, "pits"),
        r"the objective 'pits' is unknown: choose one of 'extrema', 'minima'",
    ),
    (
        "choose graph of another type",
        lambda: choose_elevations(TRIANGLES, BOX, "minima"),
        "graph must be a GridGraph .* or an EdgeGraph",
    ),
    (
        "choose triangle naming a missing vertex",
        lambda: choose_elevations(SQUARE, BOX, "extrema", triangles=[[0, 1, 4]]),
        r"triangle 0 of triangles names a vertex outside 0 \.\. 3",
    ),
    (
        "choose xy with three columns",
        lambda: choose_elevations(SQUARE, BOX, "area", triangles=TRIANGLES, xy=np.zeros((4, 3))),
        r"xy has shape \(4, 3\): give an array of shape \(4, 2\)",
    ),
    (
        "choose xy with NaN",
        lambda: choose_elevations(SQUARE, BOX, "patches", triangles=TRIANGLES, xy=with_value(XY, 5, NAN)),
        r"xy is NaN or infinite at 1 vertex\(es\) \(the first: vertex 2\)",
    ),
    # fewest_minima, fewest_maxima
    (
        "minima lo above hi",
        lambda: fewest_minima(SQUARE, [1, 0, 0, 0], [0, 1, 1, 1]),
        r"1 interval\(s\) have lo above hi \(the first, node 0: lo = 1 > hi = 0\); swap or fix the bounds",
    ),
    ("maxima lo above hi", lambda: fewest_maxima(SQUARE, LO, [1, 1, -1, 1]), r"have lo above hi \(the first, node 2"),
    ("minima NaN lo", lambda: fewest_minima(SQUARE, [NAN, 0, 0, 0], HI), r"lo is NaN or infinite at 1 node\(s\)"),
    ("maxima NaN hi", lambda: fewest_maxima(SQUARE, LO, [1, 1, 1, NAN]), r"hi is NaN or infinite .*node 3"),
    ("minima infinite hi", lambda: fewest_minima(SQUARE, LO, [1, INF, 1, 1]), "hi is NaN or infinite"),
    ("minima NaN start", lambda: fewest_minima(SQUARE, LO, HI, [0, 0, NAN, 0]), "start is NaN or infinite"),
    (
        "minima NaN bound at a valid cell",
        lambda: fewest_minima(GRID, with_value(np.zeros(9), 8, NAN), np.ones(9)),
        r"lo is NaN or infinite at 1 valid node\(s\) \(the first: cell \(row 2, column 2\)\)",
    ),
    (
        "minima lo above hi at a valid cell",
        lambda: fewest_minima(GRID, with_value(np.zeros(9), 0, 2.0), np.ones(9)),
        r"have lo above hi \(the first, cell \(row 0, column 0\)",
    ),
    ("minima bounds shorter than the graph", lambda: fewest_minima(SQUARE, LO[:3], HI[:3]), r"lo has shape \(3,\)"),
    ("maxima hi longer than the graph", lambda: fewest_maxima(SQUARE, LO, np.ones(5)), r"hi has shape \(5,\)"),
    (
        "minima start shorter than the graph",
        lambda: fewest_minima(SQUARE, LO, HI, np.zeros(2)),
        r"start has shape \(2,\)",
    ),
    ("minima bounds of text", lambda: fewest_minima(SQUARE, ["a"] * 4, HI), "lo must hold real numbers"),
    ("maxima complex bounds", lambda: fewest_maxima(SQUARE, LO, HI + 1j), "hi must hold real numbers"),
    ("minima ragged bounds", lambda: fewest_minima(SQUARE, [[0], [0, 1]], HI), "lo is not an array of numbers"),
    ("minima graph of another type", lambda: fewest_minima(None, LO, HI), "graph must be a GridGraph"),
    # count_extrema, measure_terrain
    ("count NaN elevation", lambda: count_extrema(SQUARE, [0, NAN, 0, 0]), "z is NaN or infinite"),
    ("count elevations too short", lambda: count_extrema(SQUARE, [0, 0, 0]), r"z has shape \(3,\)"),
    ("measure elevations too short", lambda: measure_terrain(SQUARE, [0, 0, 0]), r"z has shape \(3,\)"),
    (
        "measure NaN elevation",
        lambda: measure_terrain(GRID, with_value(np.zeros(9), 2, NAN)),
        "z is NaN or infinite at 1 valid",
    ),
    (
        "measure geometry without a flat tolerance",
        lambda: measure_terrain(SQUARE, LO, geometry=tin_geometry(XY, TRIANGLES)),
        "flat_tolerance must be a finite number >= 0",
    ),
    (
        "measure geometry of another TIN",
        lambda: measure_terrain(
            tin_graph(5, TRIANGLES), np.zeros(5), geometry=tin_geometry(XY, TRIANGLES), flat_tolerance=1e-7
        ),
        "the geometry has 4 vertices but the graph 5 nodes",
    ),
    # fewest_extrema_polygon
    ("polygon lo above hi", lambda: fewest_extrema_polygon(TRIANGLES, [0, 2, 0, 0], HI), "have lo above hi"),
    ("polygon NaN hi", lambda: fewest_extrema_polygon(TRIANGLES, LO, [1, NAN, 1, 1]), "hi is NaN or infinite"),
    (
        "polygon hi shorter than lo",
        lambda: fewest_extrema_polygon(TRIANGLES, LO, HI[:3]),
        r"hi has shape \(3,\), not one value per node of lo",
    ),
    # smallest_area, least_steep
    (
        "area lo above hi",
        lambda: smallest_area(GRADIENTS, [0, 0, 3, 0], HI, LO),
        r"have lo above hi \(the first, node 2",
    ),
    ("area NaN start", lambda: smallest_area(GRADIENTS, LO, HI, [0, NAN, 0, 0]), "start is NaN or infinite"),
    (
        "area bounds shorter than the vertices",
        lambda: smallest_area(GRADIENTS, LO[:3], HI[:3], LO[:3]),
        r"lo has shape \(3,\), not one value per node of the gradients \(4 nodes\)",
    ),
    ("steepness NaN lo", lambda: least_steep(GRADIENTS, [0, 0, 0, NAN], HI, LO), "lo is NaN or infinite"),
    ("steepness start too long", lambda: least_steep(GRADIENTS, LO, HI, np.zeros(6)), r"start has shape \(6,\)"),
    ("steepness no gradients", lambda: least_steep(TRIANGLES, LO, HI, LO), "gradients must be a Gradients"),
    (
        "area tiles of no element",
        lambda: smallest_area(GRADIENTS, LO, HI, LO, max_tile_elements=0),
        "max_tile_elements must be a whole number >= 1",
    ),
    # GridGraph, EdgeGraph, tin_graph
    (
        "grid without valid cells",
        lambda: GridGraph(np.zeros((3, 3), dtype=bool)),
        "valid has no True cell.*at least one valid cell",
    ),
    (
        "grid mask of one dimension",
        lambda: GridGraph(np.ones(5, dtype=bool)),
        r"valid has shape \(5,\): a raster's mask is a 2-D array",
    ),
    ("grid mask of elevations", lambda: GridGraph(DEM.z), "valid must be a mask of True/False"),
    ("grid connectivity 6", lambda: GridGraph(MASK, 6), "4- or 8-connected"),
    ("edge graph without nodes", lambda: EdgeGraph(0, [], [], []), "the number of nodes n must be a whole number >= 1"),
    (
        "edge graph end outside the nodes",
        lambda: EdgeGraph(3, [0, 1], [1, 3], np.zeros(3, bool)),
        r"the edge ends b name a node outside 0 \.\. 2",
    ),
    ("edge graph ends of two lengths", lambda: EdgeGraph(3, [0, 1], [1], np.zeros(3, bool)), "differ in length"),
    (
        "edge graph fractional ends",
        lambda: EdgeGraph(3, [0.5], [1], np.zeros(3, bool)),
        "must be a 1-D array of node ids",
    ),
    ("edge graph boundary too short", lambda: EdgeGraph(3, [0], [1], np.zeros(2, bool)), r"boundary has shape \(2,\)"),
    (
        "tin graph triangles of two columns",
        lambda: tin_graph(4, [[0, 1], [2, 3]]),
        r"triangles has shape \(2, 2\): give an \(m, 3\) array",
    ),
    ("tin graph fractional ids", lambda: tin_graph(4, [[0, 1.5, 2]]), "must hold whole vertex ids"),
    ("tin graph negative id", lambda: tin_graph(4, [[0, -1, 2]]), r"names a vertex outside 0 \.\. 3 \(\[0, -1, 2\]\)"),
    (
        "tin graph without vertices",
        lambda: tin_graph(0, np.empty((0, 3), int)),
        "n_vertices must be a whole number >= 1",
    ),
    # Intervals and their sources
    ("intervals lo above hi", lambda: Intervals([0.0, 2.0], [1.0, 1.0]), r"have lo above hi \(the first, node 1"),
    (
        "intervals NaN lo",
        lambda: Intervals([NAN, 0.0], [1.0, 1.0]),
        "lo is NaN or infinite.*give every node finite bounds",
    ),
    ("intervals of None", lambda: Intervals([0.0, None], [1.0, 1.0]), "lo must hold real numbers"),
    (
        "constant intervals NaN elevation",
        lambda: constant_intervals([0.0, NAN], 1.0),
        r"z is NaN or infinite .*node 1.*finite elevation",
    ),
    (
        "uncertainty NaN elevation at a valid cell",
        lambda: uncertainty_intervals([0.0, NAN], [1.0, 1.0]),
        "z is NaN or infinite",
    ),
    (
        "uncertainty NaN at a valid cell",
        lambda: uncertainty_intervals([0.0, 0.0], [1.0, NAN]),
        "the uncertainty is NaN or infinite at 1 valid node.*fill them or mark them nodata",
    ),
    (
        "uncertainty mask of another shape",
        lambda: uncertainty_intervals(np.zeros(3), np.ones(3), np.ones(2, bool)),
        r"valid has shape \(2,\) but the elevations \(3,\)",
    ),
    ("slack NaN error", lambda: tin_slack(3, [[0, 1, 2]], [NAN], 1.0), "triangle_max_error is NaN or infinite"),
    (
        "slack errors shorter than the triangles",
        lambda: tin_slack(3, [[0, 1, 2], [0, 2, 1]], [0.1], 1.0),
        r"triangle_max_error has shape \(1,\) but there are 2 triangles",
    ),
    ("slack negative error", lambda: tin_slack(3, [[0, 1, 2]], [-0.1], 1.0), "negative error"),
    ("slack triangle outside the vertices", lambda: tin_slack(3, [[0, 1, 5]], [0.1], 1.0), r"outside 0 \.\. 2"),
    ("slack negative vertex count", lambda: tin_slack(-1, [], [], 1.0), "n_vertices must be a whole number >= 0"),
    (
        "slack intervals NaN elevation",
        lambda: slack_intervals([0.0, NAN, 0.0], [[0, 1, 2]], [0.1], 1.0),
        "z is NaN or infinite",
    ),
    (
        "slack intervals of a raster",
        lambda: slack_intervals(np.zeros((3, 3)), [[0, 1, 2]], [0.1], 1.0),
        r"z has shape \(3, 3\)",
    ),
    # remove_extrema
    (
        "raster without valid cells",
        lambda: remove_extrema(
            DemGrid(np.zeros((3, 3)), np.zeros((3, 3), bool), GEOTRANSFORM), constant_intervals(np.zeros((3, 3)), 1.0)
        ),
        "valid has no True cell",
    ),
    (
        "raster NaN at a valid cell",
        lambda: remove_extrema(
            DemGrid(with_value(DEM.z, 4, NAN), DEM.valid, GEOTRANSFORM), constant_intervals(DEM.z, 1.0)
        ),
        r"grid.z is NaN or infinite at 1 valid node\(s\) \(the first: cell \(row 1, column 1\)\)",
    ),
    (
        "raster mask of another shape",
        lambda: remove_extrema(DemGrid(DEM.z, np.ones((3, 2), bool), GEOTRANSFORM), constant_intervals(DEM.z, 1.0)),
        r"valid mask has shape \(3, 2\)",
    ),
    (
        "raster intervals shorter than the grid",
        lambda: remove_extrema(DEM, constant_intervals(np.zeros(8), 1.0)),
        r"the intervals have shape \(8,\) but the DEM \(3, 3\)",
    ),
    (
        "raster bounds that are not Intervals",
        lambda: remove_extrema(DEM, (DEM.z, DEM.z)),
        "intervals must be an Intervals",
    ),
    (
        "raster integer result",
        lambda: remove_extrema(DEM, constant_intervals(DEM.z, 1.0), dtype=np.int16),
        "stored as float32 or float64",
    ),
    ("raster unknown mode", lambda: remove_extrema(DEM, constant_intervals(DEM.z, 1.0), "sinks"), "the mode is one of"),
    (
        "raster uncertainty on another grid",
        lambda: grid_uncertainty_intervals(DEM, DemGrid(DEM.z, DEM.valid, (0.5, 1.0, 0.0, 0.0, 0.0, -1.0))),
        r"on another grid \(3 x 3 cells, geotransform \(0\.5, .*: resample it onto the DEM's grid",
    ),
    # realistic_tin
    (
        "tin unknown objective",
        lambda: realistic_tin(TIN_DEM, TIN, 0.1, "flatness"),
        "the objective 'flatness' is unknown",
    ),
    (
        "tin NaN vertex",
        lambda: realistic_tin(
            TIN_DEM, dataclasses.replace(TIN, vertices=with_value(TIN.vertices, 2, NAN)), 0.1, "minima"
        ),
        r"tin.vertices is NaN or infinite at 1 vertex\(es\) \(the first: vertex 0\)",
    ),
    ("tin NaN tolerance", lambda: realistic_tin(TIN_DEM, TIN, NAN, "minima"), "tolerance ε must be a positive number"),
    ("refinement NaN tolerance", lambda: refinement_tolerance(NAN, 0.25), "tolerance ε must be a positive number"),
    # tin_geometry, triangle_gradients
    ("geometry xy of three columns", lambda: tin_geometry(np.zeros((4, 3)), TRIANGLES), r"xy has shape \(4, 3\)"),
    (
        "geometry triangle outside the vertices",
        lambda: tin_geometry(XY, [[0, 1, 7]]),
        r"names a vertex outside 0 \.\. 3",
    ),
    ("gradients NaN xy", lambda: triangle_gradients(with_value(XY, 1, NAN), TRIANGLES), "xy is NaN or infinite"),
    ("gradients flat triangles", lambda: triangle_gradients(XY, [0, 1, 2]), r"triangles has shape \(3,\)"),
]


@pytest.mark.parametrize("call, match", [case[1:] for case in CASES], ids=[case[0] for case in CASES])
def test_bad_input_is_refused_naming_the_problem(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# The four instances of the issue, each wrong (NaN out, values out of bounds, IndexError) before.
def test_a_nan_reference_at_a_valid_node_is_refused_not_passed_through():
    with pytest.raises(ValueError, match="reference is NaN"):
        choose_elevations(SQUARE, BOX, "minima", [NAN, 0.0, 0.0, 0.0])


def test_fewest_minima_refuses_lo_above_hi_and_nan_bounds():
    with pytest.raises(ValueError, match="lo above hi"):
        fewest_minima(SQUARE, [1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="lo is NaN"):
        fewest_minima(SQUARE, [NAN, 0.0, 0.0, 0.0], [0.0, 1.0, 1.0, 1.0])


def test_a_grid_without_valid_cells_is_refused():
    with pytest.raises(ValueError, match="no True cell"):
        fewest_minima(GridGraph(np.zeros((3, 3), dtype=bool)), np.zeros(9), np.ones(9))


def test_intervals_shorter_than_the_graph_are_refused():
    for objective in ("minima", "extrema"):
        with pytest.raises(ValueError, match="not one value per node"):
            choose_elevations(SQUARE, Intervals(LO[:3], HI[:3]), objective)


def test_values_are_ignored_where_nothing_reads_them():
    """NaN at a nodata cell (start, bounds) and lo > hi there are no error: only valid nodes are read."""
    start = with_value(np.arange(9.0), 4, NAN)
    lo = with_value(np.arange(9.0) - 0.5, 4, NAN)
    hi = with_value(np.arange(9.0) + 0.5, 4, -INF)
    z, _ = fewest_minima(GRID, lo, hi, start)
    valid = MASK.ravel()
    assert np.all((z[valid] >= lo[valid]) & (z[valid] <= hi[valid])) and np.all(np.isfinite(z[valid]))
    choice = choose_elevations(GRID, Intervals(np.arange(9.0) - 1, np.arange(9.0) + 1), "extrema", start)
    assert np.all(np.isfinite(choice.z.ravel()[valid]))


def _inside(z, lo, hi):
    z = np.asarray(z, dtype=np.float64)
    return bool(np.all(np.isfinite(z)) and np.all(z >= lo) and np.all(z <= hi))


def _random_bounds(rng, n, integer):
    """Bounds of random widths, a third of them zero (the degenerate intervals), and a reference
    partly outside them."""
    centre = rng.integers(-3, 4, n).astype(float) if integer else rng.normal(size=n) * 10
    width = np.where(rng.random(n) < 1 / 3, 0.0, rng.integers(0, 3, n) if integer else rng.random(n) * 3)
    lo = centre - np.floor(width / 2) if integer else centre - width / 2
    return lo, lo + width, centre + rng.normal(size=n) * 2


@pytest.mark.parametrize("seed", range(8))
def test_the_extrema_solvers_stay_inside_the_bounds_and_finite(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 40))
    graph = tin_graph(n, random_tin(rng, n))
    lo, hi, reference = _random_bounds(rng, n, integer=seed % 2 == 0)
    for drains in (False, True):
        for solver in (fewest_minima, fewest_maxima):
            assert _inside(solver(graph, lo, hi, reference, drains)[0], lo, hi)
            narrow = solver(graph, lo.astype(np.float32), hi.astype(np.float32), reference, drains)[0]
            assert narrow.dtype == np.float32 and _inside(narrow, lo.astype(np.float32), hi.astype(np.float32))
        for objective in (Objective.EXTREMA, Objective.MINIMA, Objective.MAXIMA):
            assert _inside(
                choose_elevations(graph, Intervals(lo, hi), objective, reference, boundary_drains=drains).z, lo, hi
            )
    k = int(rng.integers(3, 8))
    polygon = random_polygon_triangulation(rng, k)
    z, count = fewest_extrema_polygon(polygon, lo[:k], hi[:k])
    assert _inside(z, lo[:k], hi[:k]) and 1 <= count <= k


@pytest.mark.parametrize("seed", range(4))
def test_the_geometric_objectives_stay_inside_the_bounds_and_finite(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(6, 16))
    xy = rng.random((n, 2)) * 10
    triangles = Delaunay(xy).simplices
    graph = tin_graph(n, triangles)
    lo, hi, reference = _random_bounds(rng, n, integer=seed % 2 == 1)
    for objective in (Objective.PATCHES, Objective.AREA, Objective.STEEPNESS):
        choice = choose_elevations(graph, Intervals(lo, hi), objective, reference, triangles, xy=xy)
        assert _inside(choice.z, lo, hi)
    gradients = triangle_gradients(xy, triangles)
    start = np.clip(reference, lo, hi)
    assert _inside(smallest_area(gradients, lo, hi, start).z, lo, hi)
    assert _inside(least_steep(gradients, lo, hi, start).z, lo, hi)


@pytest.mark.parametrize("seed", range(4))
def test_rasters_stay_inside_the_bounds_and_keep_their_nodata(seed):
    rng = np.random.default_rng(200 + seed)
    rows, cols = (int(v) for v in rng.integers(2, 12, 2))
    z = np.round(rng.normal(size=(rows, cols)) * 5, 1)
    z[rng.random((rows, cols)) < 0.2] = NAN
    z.flat[0] = 1.0  # at least one valid cell
    grid = grid_from_array(z, GEOTRANSFORM)
    box = uncertainty_intervals(grid.z, rng.random((rows, cols)), grid.valid)
    valid = grid.valid
    for mode in ("pits", "peaks", "both"):
        for dtype in (np.float32, np.float64):
            result = remove_extrema(grid, box, mode, connectivity=4 + 4 * (seed % 2), dtype=dtype)
            # float32 may round an interval that holds no float32 value outwards, by one unit.
            room = (
                0
                if dtype == np.float64
                else np.spacing(np.abs(np.stack([box.lo, box.hi])).astype(np.float32)).max(axis=0)
            )
            assert _inside(result.z[valid], (box.lo - room)[valid], (box.hi + room)[valid])
            assert np.array_equal(result.z[~valid], grid.z[~valid])
