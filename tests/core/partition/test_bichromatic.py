"""The red/blue partition (Theorem 6.4): at most two triangles a piece, any grid, real coordinates,
the greedy cover's pieces, and the rectangles and the Delaunay merge for large sets.

The triangles are checked here with GDAL's geometry engine (OGR), which shares nothing with the
code under test: every blue point within the tolerance of a triangle, every red point farther,
and no two triangles overlapping by more than slivers of that width.
"""

import json

import numpy as np
import pytest
from osgeo import ogr

from dem_simplifier.core.partition import (
    Bichromatic,
    bichromatic_partition,
    check_red_blue,
    compliant_partition,
    greedy_cover,
)
from dem_simplifier.core.partition.bichromatic import EXACT_LIMIT

NO_RED = np.zeros((0, 2))


def polygon(triangle):
    # float() first: numpy 2 writes np.float64(…) for a scalar's repr.
    ring = ", ".join(f"{float(x)!r} {float(y)!r}" for x, y in list(triangle) + [triangle[0]])
    return ogr.CreateGeometryFromWkt(f"POLYGON (({ring}))")


def point(p):
    return ogr.CreateGeometryFromWkt(f"POINT ({float(p[0])!r} {float(p[1])!r})")


def assert_valid(result, red, blue):
    """At most two triangles a piece; OGR finds every blue point covered, every red point out and
    no two triangles overlapping beyond a sliver of the tolerance's width."""
    assert len(result.triangles) <= 2 * result.n_pieces
    assert len(np.unique(result.triangle_piece)) <= result.n_pieces
    tau = result.tolerance
    shapes = [polygon(t) for t in result.triangles]
    assert all(shape.Area() > 0 for shape in shapes)
    for p in blue:
        assert min(shape.Distance(point(p)) for shape in shapes) <= tau, f"blue point {p} is not covered"
    for p in red:
        assert min(shape.Distance(point(p)) for shape in shapes) > tau, f"red point {p} is in a triangle"
    low, high = result.triangles.min(axis=1), result.triangles.max(axis=1)
    for i in range(len(shapes)):
        meets = (
            np.flatnonzero(np.all(low[i + 1 :] <= high[i], axis=1) & np.all(high[i + 1 :] >= low[i], axis=1)) + i + 1
        )
        for j in meets:
            overlap = shapes[i].Intersection(shapes[j])
            width = tau * (shapes[i].Boundary().Length() + shapes[j].Boundary().Length())
            assert overlap is None or overlap.Area() <= width, f"triangles {i} and {j} overlap"


def two_clusters():
    """Two tight blue clusters with a wall of red points between them: the optimum is 2 pieces."""
    rng = np.random.default_rng(0)
    blue = np.concatenate([rng.random((5, 2)) * 0.1, rng.random((5, 2)) * 0.1 + [1, 0]])
    red = np.column_stack([np.full(41, 0.55), np.linspace(-1, 1, 41)])
    return blue, red


@pytest.mark.parametrize("method", ["exact", "greedy_cover", "rectangles", "delaunay_merge"])
def test_two_clusters_across_a_red_wall_are_two_pieces_of_two_triangles(method):
    """Blue points on a piece's edges used to become corners: 2 pieces came back as 8 triangles."""
    blue, red = two_clusters()

    result = bichromatic_partition(red, blue, method=method)

    assert_valid(result, red, blue)
    if method != "delaunay_merge":
        assert result.n_pieces == 2 and len(result.triangles) <= 4


@pytest.mark.parametrize("method", ["exact", "greedy_cover", "rectangles", "delaunay_merge"])
@pytest.mark.parametrize("far_red", [False, True])
@pytest.mark.parametrize("rows", range(1, 5))
@pytest.mark.parametrize("columns", range(1, 5))
def test_blue_grids_are_partitioned(columns, rows, far_red, method):
    """2 x 4, 3 x 4 and 4 x 4 grids failed with "a piece's polygon has no convex corner", columns
    of blue points without red ones with "blue points in no triangle"."""
    blue = np.array([[x, y] for y in range(rows) for x in range(columns)], dtype=float)
    red = np.array([[100.0, 100.0]]) if far_red else NO_RED

    result = bichromatic_partition(red, blue, method=method)

    assert_valid(result, red, blue)
    if method in ("exact", "rectangles"):  # no red point in the blue points' hull: one piece
        assert result.n_pieces == 1


def test_coordinates_near_ten_million_with_unit_extent():
    """Rounded corners at 1e7 made triangles overlap by more than the old check's slack."""
    rng = np.random.default_rng(0)
    blue, red = rng.random((6, 2)) + 1e7, rng.random((6, 2)) + 1e7

    result = bichromatic_partition(red, blue, method="exact")

    assert_valid(result, red, blue)
    assert result.n_pieces == compliant_partition(blue - 1e7, Bichromatic(red - 1e7)).size


def test_red_points_a_trillionth_from_blue_ones_are_kept_out():
    """Red points 1e-12 from blue ones were found inside the triangles."""
    rng = np.random.default_rng(1)
    blue = rng.random((4, 2))
    red = blue[:2] + 1e-12

    result = bichromatic_partition(red, blue, method="exact")

    assert_valid(result, red, blue)


@pytest.mark.parametrize("offset", [0.0, 1e7])
def test_red_and_blue_closer_than_floats_separate_are_refused_by_name(offset):
    blue = np.array([[0.0, 0.0], [1.0, 0.5], [0.3, 0.9]]) + offset
    red = blue[:1] + np.spacing(max(offset, 1.0)) * 8

    with pytest.raises(ValueError, match=r"blue point \(.*\) and the red point \(.*\) are .* apart"):
        bichromatic_partition(red, blue)


@pytest.mark.parametrize("seed", range(6))
def test_greedy_cover_pieces_each_own_a_point(seed):
    """Seed 2 gave 8 pieces of which 4 held a point: the empty cells of the arrangement."""
    rng = np.random.default_rng(seed)
    blue, red = rng.random((8, 2)), rng.random((8, 2))

    cover = greedy_cover(blue, Bichromatic(red))

    assert sorted(set(cover.owner)) == list(range(len(cover.pieces)))
    assert cover.n_cells >= len([p for p in cover.pieces if p.top > p.bottom])
    for k, piece in enumerate(cover.pieces):
        assert piece.contains(blue[cover.owner == k, 0], blue[cover.owner == k, 1]).all()
        assert not piece.contains(red[:, 0], red[:, 1]).any()


def test_greedy_cover_of_seed_2_has_four_pieces_not_eight():
    rng = np.random.default_rng(2)
    blue, red = rng.random((8, 2)), rng.random((8, 2))

    cover = greedy_cover(blue, Bichromatic(red))

    assert len(cover.pieces) == 4 and cover.n_cells == 8


@pytest.mark.parametrize("method", ["exact", "greedy_cover"])
@pytest.mark.parametrize("seed", range(8))
def test_random_and_grid_sets_in_every_frame(method, seed):
    """Random points, grid colourings (collinear rows, red on blue lines) and UTM-sized offsets."""
    rng = np.random.default_rng(seed)
    if seed % 2:
        grid = np.array([[x, y] for y in range(4) for x in range(4)], dtype=float)
        black = rng.random(len(grid)) < 0.5
        black[0] = True
        blue, red = grid[black], grid[~black]
    else:
        blue, red = rng.random((7, 2)), rng.random((7, 2))
    offset = np.array([5e5, 4.4e6]) if seed % 4 >= 2 else 0.0

    result = bichromatic_partition(red + offset, blue + offset, method=method)

    assert_valid(result, red + offset, blue + offset)
    assert (result.tree.classify(*(blue + offset).T) == 1).all()
    assert (result.tree.classify(*(red + offset).T) == -1).all()


@pytest.mark.parametrize("seed", range(4))
def test_delaunay_merge_is_valid_on_random_sets(seed):
    rng = np.random.default_rng(seed)
    xy = rng.random((150, 2)) * 100
    blue = np.sin(xy[:, 0] / 15) + np.cos(xy[:, 1] / 12) > 0.2

    result = bichromatic_partition(xy[~blue], xy[blue], method="delaunay_merge")

    assert result.tree is None and result.method == "delaunay_merge"
    assert_valid(result, xy[~blue], xy[blue])
    assert all(3 <= len(corners) <= 4 for corners in result.pieces)


@pytest.mark.parametrize("seed", range(3))
def test_delaunay_merge_on_grid_colourings_at_utm_offsets(seed):
    grid = np.array([[x, y] for y in range(12) for x in range(12)], dtype=float) * 30 + [5e5, 4.4e6]
    blue = np.random.default_rng(seed).random(len(grid)) < 0.6

    result = bichromatic_partition(grid[~blue], grid[blue], method="delaunay_merge")

    assert_valid(result, grid[~blue], grid[blue])


def test_an_all_blue_grid_merges_into_few_pieces():
    """Any triangulation of a 10 x 10 grid has 2 * 9² = 162 triangles; merged pieces are at most a
    quarter as many (the greedy merge has no optimality bound: the optimum here is 1)."""
    grid = np.array([[x, y] for y in range(10) for x in range(10)], dtype=float)

    result = bichromatic_partition(NO_RED, grid, method="delaunay_merge")

    assert_valid(result, NO_RED, grid)
    assert result.n_pieces <= 162 / 4


@pytest.mark.parametrize("with_red", [False, True])
def test_delaunay_merge_of_collinear_points(with_red):
    line = np.column_stack([np.arange(30.0), 2 * np.arange(30.0) + 1])
    blue = (np.arange(30) % 7 != 3) if with_red else np.ones(30, dtype=bool)

    result = bichromatic_partition(line[~blue], line[blue], method="delaunay_merge")

    assert_valid(result, line[~blue], line[blue])
    assert result.n_pieces == (5 if with_red else 1)


def test_auto_uses_the_rectangles_above_the_exact_limit():
    rng = np.random.default_rng(3)
    blue, red = rng.random((EXACT_LIMIT + 1, 2)), rng.random((10, 2))

    assert bichromatic_partition(red, blue).method == "rectangles"
    assert bichromatic_partition(red, blue[:EXACT_LIMIT]).method == "exact"


@pytest.mark.parametrize("layout", ["random", "grid at UTM offsets", "columns", "one blue"])
def test_rectangles_are_disjoint_boxes_with_a_consistent_tree(layout):
    rng = np.random.default_rng(7)
    if layout == "random":
        xy = rng.random((300, 2)) * 100
        blue = np.sin(xy[:, 0] / 15) + np.cos(xy[:, 1] / 12) > 0.2
    elif layout == "grid at UTM offsets":
        xy = np.array([[x, y] for y in range(15) for x in range(15)], dtype=float) * 30 + [5e5, 4.4e6]
        blue = rng.random(len(xy)) < 0.5
    elif layout == "columns":  # every cut is horizontal, every box a thin vertical segment grown
        xy = np.array([[x, y] for y in range(20) for x in (0.0, 1.0)])
        blue = (np.arange(len(xy)) // 2) % 3 != 0
    else:
        xy = rng.random((50, 2))
        blue = np.arange(50) == 17
    red = xy[~blue]

    result = bichromatic_partition(red, xy[blue], method="rectangles")

    assert_valid(result, red, xy[blue])
    for corners in result.pieces:  # axis-parallel boxes
        assert len(corners) == 4 and len(np.unique(corners[:, 0])) == 2 and len(np.unique(corners[:, 1])) == 2
    assert (result.tree.classify(*xy[blue].T) == 1).all()
    assert (result.tree.classify(*red.T) == -1).all()


@pytest.mark.parametrize("layout", ["alternating diagonal", "checkerboard"])
def test_rectangles_stay_shallow_where_every_cut_peels_one_point(layout):
    """Alternating colours: the purest cut peels one point at a time; deep down, balanced cuts
    take over, so the tree stays shallow enough to classify and write."""
    if layout == "alternating diagonal":
        xy = np.column_stack([np.arange(600.0), 1.5 * np.arange(600.0)])
        blue = np.arange(600) % 2 == 0
    else:
        xy = np.array([[x, y] for y in range(30) for x in range(30)], dtype=float)
        blue = xy.sum(axis=1) % 2 == 0

    result = bichromatic_partition(xy[~blue], xy[blue], method="rectangles")

    assert result.n_pieces == blue.sum()  # no two blue points share a red-free box
    assert check_red_blue(result.triangles, xy[~blue], xy[blue], result.tolerance) == ""
    assert (result.tree.classify(*xy.T) == np.where(blue, 1, -1)).all()
    json.dumps(result.tree.to_json())


def test_rectangles_take_one_box_per_cluster():
    """The two clusters behind a wall of red points: one box each."""
    blue, red = two_clusters()

    result = bichromatic_partition(red, blue, method="rectangles")

    assert result.n_pieces == 2 and len(result.triangles) == 4


def test_the_check_finds_each_kind_of_problem():
    triangle = np.array([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]])
    assert check_red_blue(triangle, NO_RED, [[0.2, 0.2]]) == ""
    assert "blue points are in no triangle" in check_red_blue(triangle, NO_RED, [[0.8, 0.8]])
    assert "red points" in check_red_blue(triangle, [[0.5, 0.5]], [[0.2, 0.2]])  # on the edge counts as in
    assert "overlap" in check_red_blue(np.concatenate([triangle, triangle + 0.1]), NO_RED, [[0.2, 0.2]])
    assert check_red_blue(np.concatenate([triangle, 1 - triangle]), NO_RED, [[0.2, 0.2]]) == ""  # touching
    assert "flat or clockwise" in check_red_blue(triangle[:, ::-1], NO_RED, [[0.2, 0.2]])


def test_zero_area_pieces_that_touch_are_written_point_by_point():
    """A segment piece and a point piece on it (zero-area pieces may overlap): no margin fits
    between their tight trapezoids, so each blue point gets a small triangle of its own."""
    from types import SimpleNamespace

    from dem_simplifier.core.partition.checks import coordinate_tolerance
    from dem_simplifier.core.partition.geometry import Line, Trapezoid
    from dem_simplifier.core.partition.outlines import LocalFrame, piece_outlines
    from dem_simplifier.core.partition.separable import point_trapezoid

    blue = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.0]])
    red = np.array([[1.0, 1.0], [1.0, -1.0]])
    segment = Trapezoid(0.0, 0.0, Line((0.0, 0.0), (0.0, 1.0)), Line((2.0, 0.0), (2.0, 1.0)))
    pieces = [segment, point_trapezoid(1.0, 0.0)]
    tolerance = coordinate_tolerance(blue, red)

    outlines = piece_outlines(
        pieces, np.array([0, 0, 1]), blue, red, lambda p: p, LocalFrame.around(blue, red), tolerance
    )

    assert outlines.n_outlines == 3 and len(outlines.triangles) == 3
    result = SimpleNamespace(
        triangles=outlines.triangles,
        triangle_piece=outlines.triangle_piece,
        n_pieces=outlines.n_outlines,
        tolerance=tolerance,
    )
    assert_valid(result, red, blue)
