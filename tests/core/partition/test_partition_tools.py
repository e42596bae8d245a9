"""Lemma 5.1, Theorem 4.1's greedy cover and Theorem 6.5's decision tree (Section 7's constraint:
test_horizontal_triangles.py)."""

import json
from fractions import Fraction

import numpy as np
import pytest
from partition_checks import (
    assert_recursively_separable,
    assert_valid_partition,
    assert_valid_red_blue,
    inside,
    lemma_5_1_bound,
    on_horizontal_edge_lines,
    on_line,
    polygon,
    separating_lines,
)
from sample_dems import FRONT_RANGE
from test_canonical import GRID, GRID_SIZE, grid_partition, pinwheel_partition, random_partition
from test_compliant import EPSILON, grid_instance, lp_fits

from dem_simplifier.core.partition import (
    Bichromatic,
    DecisionTree,
    PlaneFit,
    bichromatic_partition,
    canonicalize,
    compliant_partition,
    greedy_cover,
    separable_from_partition,
)
from dem_simplifier.core.partition import masks as bitmasks
from dem_simplifier.core.partition.bichromatic import EXACT_LIMIT
from dem_simplifier.core.partition.greedy_cover import GREEDY_COVER_LIMIT
from dem_simplifier.core.partition.separable import is_recursively_separable
from dem_simplifier.core.points.evaluate import EDGE_SLACK, MAX_PAIRS_PER_BATCH
from dem_simplifier.core.sampling import read_dem, sample_points

# Found by a seeded search: the greedy cover needs 8 pieces where the optimal compliant one has 4.
GREEDY_WORSE_BLUE = [[0.0, 6.0], [1.0, 7.0], [2.0, 2.0], [2.0, 5.0], [3.0, 1.0], [6.0, 1.0]]
GREEDY_WORSE_RED = [[1.0, 3.0], [4.0, 2.0], [5.0, 4.0], [5.0, 7.0]]


def check_partition(triangles, red, blue):
    """Independent check of a red/blue partition by triangles (m, 3, 2), in floating point.

    Returns an empty string when every blue point is in a triangle, no red point is in one (on
    the boundary counts as in), and no two triangles overlap (separating-axis test on their edge
    normals, with a relative slack); else what is wrong.
    """
    triangles = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 2)
    corners = np.concatenate([triangles, np.zeros(triangles.shape[:2] + (1,))], axis=2)
    area = np.abs(_triangle_areas(corners))
    for points, want in ((blue, True), (red, False)):
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if not len(points):
            continue
        inside = np.zeros(len(points), dtype=bool)
        per_batch = max(1, MAX_PAIRS_PER_BATCH // max(1, len(triangles)))
        for start in range(0, len(points), per_batch):
            px, py = points[start : start + per_batch, 0], points[start : start + per_batch, 1]
            tri = np.repeat(np.arange(len(triangles)), len(px))
            x, y = np.tile(px, len(triangles)), np.tile(py, len(triangles))
            with np.errstate(divide="ignore", invalid="ignore"):
                hit, _ = _barycentric(corners[tri], x, y)
            hit = (hit & (area[tri] > 0)) | (_on_flat_triangle(corners[tri], x, y) & (area[tri] == 0))
            inside[start : start + per_batch] = hit.reshape(len(triangles), len(px)).any(axis=0)
        if want and not inside.all():
            return f"{np.count_nonzero(~inside)} blue points are in no triangle"
        if not want and inside.any():
            return f"{np.count_nonzero(inside)} red points are in a triangle"
    proper = area > 0
    for i in np.flatnonzero(proper):
        for j in np.flatnonzero(proper)[np.flatnonzero(proper) > i]:
            if _overlap(triangles[i], triangles[j]):
                return f"triangles {i} and {j} overlap"
    return ""


def _triangle_areas(corners):
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    return ((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])) / 2


def _on_flat_triangle(corners, px, py):
    """For zero-area triangles (segments or points): is the point on them, within a slack?"""
    lo = corners[:, :, :2].min(axis=1)
    hi = corners[:, :, :2].max(axis=1)
    scale = EDGE_SLACK * np.maximum(np.abs(hi - lo).max(axis=1), 1.0)
    a, b = (
        corners[:, 0, :2],
        np.where(
            (np.abs(corners[:, 1, :2] - corners[:, 0, :2]).sum(axis=1) > 0)[:, None],
            corners[:, 1, :2],
            corners[:, 2, :2],
        ),
    )
    cross = (b[:, 0] - a[:, 0]) * (py - a[:, 1]) - (b[:, 1] - a[:, 1]) * (px - a[:, 0])
    within = (px >= lo[:, 0] - scale) & (px <= hi[:, 0] + scale) & (py >= lo[:, 1] - scale) & (py <= hi[:, 1] + scale)
    return within & (np.abs(cross) <= scale * np.maximum(np.abs(b - a).max(axis=1), 1.0))


def _overlap(first, second):
    """Do two triangles share interior points (beyond a relative slack)?"""
    scale = EDGE_SLACK * max(np.ptp(np.concatenate([first, second]), axis=0).max(), 1.0)
    for triangle in (first, second):
        for k in range(3):
            edge = triangle[(k + 1) % 3] - triangle[k]
            normal = np.array([-edge[1], edge[0]])
            normal /= np.hypot(*normal)
            p, q = first @ normal, second @ normal
            if min(p.max(), q.max()) - max(p.min(), q.min()) <= scale:
                return False
    return True


def _barycentric(corners, px, py):
    """Which points lie in their triangle (with a relative slack), and the interpolated z."""
    (x0, y0, h0), (x1, y1, h1), (x2, y2, h2) = (corners[:, i].T for i in range(3))
    det = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    w1 = ((px - x0) * (y2 - y0) - (x2 - x0) * (py - y0)) / det
    w2 = ((x1 - x0) * (py - y0) - (px - x0) * (y1 - y0)) / det
    w0 = 1.0 - w1 - w2
    inside = (w0 >= -EDGE_SLACK) & (w1 >= -EDGE_SLACK) & (w2 >= -EDGE_SLACK)
    return inside, w0 * h0 + w1 * h1 + w2 * h2


def check_lemma_5_1(points, partition):
    """Lemma 5.1's statement, checked exactly on the tree built from ``partition`` (k trapezoids
    holding points): it is recursively separable, it refines the partition (every piece inside
    one trapezoid, pieces interior-disjoint, every point covered), it has at most
    ``k (2 floor(log2 k) + 4)`` pieces plus one per point on a horizontal edge line
    (:func:`lemma_5_1_bound`), and every separating line is horizontal through a vertex of the
    partition or supports an edge of one of its trapezoids."""
    tree = separable_from_partition(partition, points)

    pieces = assert_recursively_separable(tree)
    assert is_recursively_separable(tree, points[:, 0], points[:, 1])  # ... and routes every point to its piece
    assert_valid_partition(pieces, points)
    outlines = [polygon(original) for original in partition]
    for piece in pieces:
        assert any(all(inside(outline, corner) for corner in polygon(piece)) for outline in outlines)
    holding = [original for original in partition if any(inside(polygon(original), p) for p in points)]
    assert len(pieces) <= lemma_5_1_bound(len(holding), on_horizontal_edge_lines(points, partition))
    heights = {Fraction(h) for original in partition for h in (original.bottom, original.top)}
    sides = [side for original in partition for side in (original.left, original.right)]
    for line in separating_lines(tree):
        horizontal = line.direction[1] == 0 and Fraction(line.anchor[1]) in heights
        assert horizontal or any(on_line(side, line.anchor) and on_line(side, line.head) for side in sides)


@pytest.mark.parametrize("seed", range(6))
def test_lemma_5_1_gives_a_recursively_separable_refinement(seed):
    rng = np.random.default_rng(seed)

    check_lemma_5_1(rng.random((40, 2)), random_partition(rng, 8))


@pytest.mark.parametrize("seed", range(6))
def test_lemma_5_1_cuts_pinwheels_that_no_line_separates(seed):
    rng = np.random.default_rng(seed)
    count = 1 + seed % 3
    partition = pinwheel_partition(rng, count, slant=rng.uniform(-0.5, 0.5) if seed % 2 else 0.0)
    points = np.column_stack(
        [rng.uniform(-1.5, 3 * count + 1.5, 30 * count**2), rng.uniform(0, 3 * count, 30 * count**2)]
    )
    points = points[[any(inside(polygon(original), p) for original in partition) for p in points]]

    check_lemma_5_1(points, partition)


@pytest.mark.parametrize("seed", range(6))
def test_lemma_5_1_on_lemma_3_1_pieces(seed):
    """Lemma 3.1's pieces (triangles, points at a corner of a neighbour) as the partition: a point
    piece on the side of a crossing trapezoid made the recursion cut along that side forever."""
    rng = np.random.default_rng(seed)
    points = 0.9 * rng.random((12, 2))
    canonical = [piece for pieces in canonicalize(points, random_partition(rng, 4)) for piece in pieces]

    check_lemma_5_1(points, canonical)


@pytest.mark.parametrize("seed", range(8))
def test_lemma_5_1_on_a_grid_with_points_on_the_cuts(seed):
    check_lemma_5_1(GRID, grid_partition(np.random.default_rng(seed), GRID_SIZE, sloped=seed % 2 == 0))


@pytest.mark.parametrize("seed", range(4))
def test_greedy_cover_on_a_grid_is_valid_for_both_constraints(seed):
    blue, red = grid_instance(seed, 6, 6)
    cover = greedy_cover(blue, Bichromatic(red))
    assert_valid_partition(cover.pieces, blue, forbidden=red)

    xy, _ = grid_instance(20 + seed, 9, 0, columns=3, rows=3)
    z = np.random.default_rng(seed).choice([0.0, 0.5, 1.0, 2.0], len(xy))
    cover = greedy_cover(xy, PlaneFit.within(xy, z, EPSILON))
    assert_valid_partition(cover.pieces, xy, fits=lambda inner: lp_fits(xy[inner], z[inner], EPSILON))


@pytest.mark.parametrize("method", ["exact", "greedy_cover"])
@pytest.mark.parametrize("rows", [2, 4])
def test_checkerboard_gets_disjoint_triangles_of_positive_area(method, rows):
    grid = np.array([[x, y] for y in range(rows) for x in range(5)], dtype=float)
    black = grid.sum(axis=1) % 2 == 0
    blue, red = grid[black], grid[~black]

    result = bichromatic_partition(red, blue, method=method)

    assert result.n_zero_area > 0  # rows of alternating colours: some pieces are segments or points
    assert_valid_red_blue(result, blue, red)
    assert check_partition(result.triangles, red, blue) == ""
    assert (result.tree.classify(blue[:, 0], blue[:, 1]) == 1).all()
    assert (result.tree.classify(red[:, 0], red[:, 1]) == -1).all()


@pytest.mark.parametrize("method", ["exact", "greedy_cover"])
def test_red_blue_dem_samples_in_degrees(method):
    """Cell centres in degrees are a lattice only up to rounding: a red point between two blue ones
    on a row is on their line only on the lattice.  Partitioned on the rounded floats, this
    colouring (seed 3) left a red point 1e-16 outside a blue triangle, inside it for any float
    check; on the lattice it is exactly on the line and kept out."""
    samples = sample_points(read_dem(FRONT_RANGE), stride=12)
    window = (samples.row < 60) & (samples.col < 60)
    xy = np.column_stack([samples.x, samples.y])[window]
    is_blue = np.random.default_rng(3).random(len(xy)) < 0.35
    blue, red = xy[is_blue], xy[~is_blue]

    result = bichromatic_partition(red, blue, method=method)

    assert result.lattice is not None and np.all(result.area > 0)
    assert check_partition(result.triangles, red, blue) == ""
    reloaded = DecisionTree.from_json(json.loads(json.dumps(result.tree.to_json())))
    for tree in (result.tree, reloaded):
        assert (tree.classify(blue[:, 0], blue[:, 1]) == 1).all()
        assert (tree.classify(red[:, 0], red[:, 1]) == -1).all()


@pytest.mark.parametrize("seed", range(4))
def test_greedy_cover_is_a_valid_partition(seed):
    rng = np.random.default_rng(seed)
    blue, red = rng.random((10, 2)), rng.random((8, 2))

    cover = greedy_cover(blue, Bichromatic(red))

    assert_valid_partition(cover.pieces, blue, forbidden=red)
    assert (cover.owner >= 0).all()
    for k, piece in enumerate(cover.pieces):
        assert not piece.contains(red[:, 0], red[:, 1]).any()
        assert piece.contains(blue[cover.owner == k, 0], blue[cover.owner == k, 1]).all()
        assert any(
            not (piece.contains(blue[:, 0], blue[:, 1]) & ~c.contains(blue[:, 0], blue[:, 1])).any()
            for c in cover.chosen
        )


def test_greedy_cover_is_worse_than_the_dp_on_a_constructed_instance():
    blue, red = np.array(GREEDY_WORSE_BLUE), np.array(GREEDY_WORSE_RED)

    assert len(greedy_cover(blue, Bichromatic(red)).pieces) > compliant_partition(blue, Bichromatic(red)).size


@pytest.mark.parametrize("method", ["exact", "greedy_cover"])
def test_decision_tree_classifies_every_point_and_reloads(method):
    rng = np.random.default_rng(5)
    blue, red = rng.random((12, 2)), rng.random((12, 2))

    result = bichromatic_partition(red, blue, method=method)

    assert (result.tree.classify(blue[:, 0], blue[:, 1]) == 1).all()
    assert (result.tree.classify(red[:, 0], red[:, 1]) == -1).all()
    reloaded = DecisionTree.from_json(json.loads(json.dumps(result.tree.to_json())))
    probe = np.concatenate([rng.random((2000, 2)), blue, red])
    assert (reloaded.classify(probe[:, 0], probe[:, 1]) == result.tree.classify(probe[:, 0], probe[:, 1])).all()


def test_theorem_6_5_tree_of_one_trapezoid_has_four_tests():
    blue = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])

    tree = bichromatic_partition(np.zeros((0, 2)), blue).tree

    assert tree.n_nodes <= 4 + 5


def test_red_and_blue_at_one_place_are_named():
    with pytest.raises(ValueError, match=r"\(1, 2\)"):
        bichromatic_partition([[1.0, 2.0]], [[1.0, 2.0], [0.0, 0.0]])


@pytest.mark.parametrize(
    "blue_count, blue_nan, method, message",
    [
        (0, False, "auto", "no blue point"),
        (5, True, "auto", "not a finite number"),
        (5, False, "fastest", "auto, exact or greedy_cover"),
        (EXACT_LIMIT + 1, False, "exact", "greedy cover"),
        (GREEDY_COVER_LIMIT + 1, False, "greedy_cover", "partition smaller areas"),
    ],
)
def test_bad_red_blue_input_is_refused_with_advice(blue_count, blue_nan, method, message):
    rng = np.random.default_rng(0)
    blue, red = rng.random((blue_count, 2)), rng.random((5, 2))
    if blue_nan:
        blue[0, 0] = np.nan

    with pytest.raises(ValueError, match=message):
        bichromatic_partition(red, blue, method=method)


@pytest.mark.parametrize("seed", range(20))
def test_plane_fit_filters_agree_with_the_lp(seed):
    rng = np.random.default_rng(seed)
    xy, z = rng.random((9, 2)), rng.random(9)
    members = rng.random((64, 9)) < 0.6
    constraint = PlaneFit.within(xy, z, 0.2)

    answers = constraint.holds(bitmasks.pack(members))

    assert answers.tolist() == [constraint.fit(row) is not None for row in members]
    assert answers.tolist() == [lp_fits(xy[row], z[row], 0.2) for row in members]  # the test's own LP
