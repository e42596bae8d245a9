"""Stitching (Agarwal & Suri, Section 1): at most four vertices per piece, and every point on a
triangle of its own piece's plane, checked in the test's own rational arithmetic."""

from fractions import Fraction

import numpy as np
import pytest

from dem_simplifier.core.partition import PlaneFit, compliant_partition
from dem_simplifier.core.partition import stitch as stitching
from dem_simplifier.core.partition.geometry import Line, Trapezoid, vertical
from dem_simplifier.core.partition.separable import leaves, route
from dem_simplifier.core.partition.stitch import constrained_triangulation, stitch
from dem_simplifier.core.points.evaluate import evaluate_point_tin


def box(x0, x1, y0, y1):
    return Trapezoid(y0, y1, vertical(x0), vertical(x1))


def terrain_at(terrain, point):
    """Exact heights of the terrain at ``point`` on every closed triangle that holds it (the
    test's own point location: barycentric coordinates in Fractions of the float vertices)."""
    px, py = (Fraction(v) for v in point)
    heights = []
    for triangle in terrain.triangles:
        (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = ([Fraction(v) for v in terrain.vertices[k]] for k in triangle)
        det = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        w1 = ((px - x0) * (y2 - y0) - (x2 - x0) * (py - y0)) / det
        w2 = ((x1 - x0) * (py - y0) - (px - x0) * (y1 - y0)) / det
        if w1 >= 0 and w2 >= 0 and w1 + w2 <= 1:
            heights.append(float((1 - w1 - w2) * z0 + w1 * z1 + w2 * z2))
    return heights


def assert_on_own_planes(terrain, points, pieces, planes):
    """Every point is on the terrain, which there is the plane of a piece that contains it."""
    for i, p in enumerate(points):
        heights = terrain_at(terrain, p)
        assert heights, f"point {i} is on no triangle"
        containing = [k for k, piece in enumerate(pieces) if piece.contains(np.array([p[0]]), np.array([p[1]]))[0]]
        assert terrain.owner[i] in containing
        a, b, c = planes[terrain.owner[i]]
        for h in heights:
            assert h == pytest.approx(a * p[0] + b * p[1] + c, abs=1e-9)


def assert_triangulation(terrain, points):
    z = np.zeros(len(points))
    check = evaluate_point_tin(points[:, 0], points[:, 1], z, terrain.vertices * [1, 1, 0], terrain.triangles)
    assert check.problem == "" and check.n_uncovered == 0


def test_circle_in_one_piece_is_four_vertices():
    """18 coplanar points on a circle, one piece with sides at infinity: the tight trapezoid's four
    corners, not the 18 hull vertices of the old stitching."""
    angle = 2 * np.pi * np.arange(18) / 18
    points = np.column_stack([50 + 40 * np.cos(angle), 50 + 40 * np.sin(angle)])
    pieces = [Trapezoid(points[:, 1].min(), points[:, 1].max())]
    planes = [(0.3, 0.2, 5.0)]

    terrain = stitch(points, pieces, planes, np.zeros(18, dtype=int))

    assert len(terrain.vertices) == 4 and len(terrain.triangles) == 2
    assert_on_own_planes(terrain, points, pieces, planes)


def test_points_on_a_shared_edge_go_to_the_piece_beyond_them():
    """Two boxes sharing x = 2, points on it given to the west box: they move east, the west box's
    right edge is pulled off the line, and the gap between the boxes is triangulated."""
    pieces = [box(0, 2, 0, 2), box(2, 4, 0, 2)]
    points = np.array([[0.5, 0.5], [1.5, 1.5], [2, 0.5], [2, 1.5], [3, 1], [3.5, 0.2]])
    planes = [(1.0, 0.0, 0.0), (1.0, 0.0, 0.0)]

    terrain = stitch(points, pieces, planes, [0, 0, 0, 0, 1, 1])

    assert list(terrain.owner) == [0, 0, 1, 1, 1, 1]
    assert len(terrain.vertices) <= 8
    assert_on_own_planes(terrain, points, pieces, planes)
    assert_triangulation(terrain, points)


def test_a_hand_over_separates_shapes_that_meet():
    """A lower box owns (1, 1) on its top edge (nothing lies above it), so its tight trapezoid
    keeps that edge; the upper box's tight trapezoid holds (3, 1) on the same line and meets it.
    Handing (3, 1) to the lower box (both contain it) lifts the upper one off the line."""
    pieces = [box(0, 4, 0, 1), box(2, 6, 1, 2)]
    points = np.array([[1, 1], [0.2, 0.1], [3.8, 0.7], [2, 0.05], [0.5, 0.6], [3, 1], [4.5, 1.5], [5.5, 1.8]])
    planes = [(0.0, 1.0, -1.0), (0.0, 0.5, -0.5)]  # both 0 on y = 1

    terrain = stitch(points, pieces, planes, [0, 0, 0, 0, 0, 1, 1, 1])

    assert terrain.owner[5] == 0
    assert len(terrain.vertices) <= 8
    assert_on_own_planes(terrain, points, pieces, planes)
    assert_triangulation(terrain, points)


def test_shapes_shrink_to_hulls_when_no_hand_over_separates():
    """As above, but the upper box also owns (5, 1), which only it contains, and five points in
    hull position: its tight trapezoid keeps the shared line whatever is handed over, so both
    shrink to their points' hulls (whose vertices are input points), which do not meet."""
    pieces = [box(0, 4, 0, 1), box(2, 6, 1, 2)]
    points = np.array(
        [
            [1, 1],
            [0.2, 0.1],
            [3.8, 0.7],
            [2, 0.05],
            [0.5, 0.6],
            [3, 1],
            [5, 1],
            [5.9, 1.3],
            [5.5, 1.9],
            [2.5, 1.8],
            [2.7, 1.2],
        ]
    )
    planes = [(0.0, 1.0, -1.0), (0.0, 0.5, -0.5)]

    terrain = stitch(points, pieces, planes, [0] * 5 + [1] * 6)

    assert list(terrain.owner) == [0] * 5 + [1] * 6
    assert sorted(terrain.vertex_ids) == list(range(11))
    assert_on_own_planes(terrain, points, pieces, planes)
    assert_triangulation(terrain, points)


def brick_tiling(rng, rows=3, cuts=2):
    """Rows of unit height cut by random sloped lines into trapezoids that tile [0, 4] x [0, rows],
    and points on a quarter lattice (many on the shared edges) plus the cut lines' midpoints."""
    pieces = []
    for row in range(rows):
        bottom_x = np.sort(rng.choice(np.arange(1, 16) / 4, cuts, replace=False))
        top_x = np.sort(rng.choice(np.arange(1, 16) / 4, cuts, replace=False))
        sides = [vertical(0.0)] + [
            Line((float(b), float(row)), (float(t), float(row + 1))) for b, t in zip(bottom_x, top_x)
        ]
        sides.append(vertical(4.0))
        pieces += [Trapezoid(float(row), float(row + 1), left, right) for left, right in zip(sides, sides[1:])]
    lattice = np.array([[x, y] for x in np.arange(17) / 4 for y in np.arange(4 * rows + 1) / 4])
    chosen = lattice[rng.choice(len(lattice), 30, replace=False)]
    midpoints = [
        [float(side.x_at(Fraction(2 * row + 1, 2))), row + 0.5]
        for row in range(rows)
        for side in (pieces[row * (cuts + 1) + k].right for k in range(cuts))
    ]
    return pieces, np.unique(np.concatenate([chosen, midpoints]), axis=0)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("keep", [1.0, 0.6])
def test_random_brick_partitions(seed, keep):
    """Tilings (and, with pieces dropped, partitions with holes) with random planes and each point
    given to a random piece containing it: every point on its own piece's plane, a valid
    triangulation, and for tilings at most 4 vertices per piece that holds a point."""
    rng = np.random.default_rng(seed)
    pieces, points = brick_tiling(rng)
    pieces = [piece for piece in pieces if rng.random() < keep] or pieces[:1]
    holds = np.array([piece.contains(points[:, 0], points[:, 1]) for piece in pieces])
    points = points[holds.any(axis=0)]
    holds = holds[:, holds.any(axis=0)]
    owner = [int(rng.choice(np.flatnonzero(column))) for column in holds.T]
    planes = [tuple(rng.normal(size=3)) for _ in pieces]

    terrain = stitch(points, pieces, planes, owner)

    assert_on_own_planes(terrain, points, pieces, planes)
    assert_triangulation(terrain, points)
    if keep == 1.0:
        assert len(terrain.vertices) <= 4 * holds.any(axis=1).sum()


@pytest.mark.parametrize("seed", range(6))
def test_exact_partitions_need_no_hand_over(seed, monkeypatch):
    """Theorem 6.2's pieces meet only on split lines, whose points the tree routes east (or
    below): the tight trapezoids are disjoint from the start, so every piece keeps at most four
    corners.  Random points and points of a grid (rows and diagonals collinear)."""
    rng = np.random.default_rng(seed)
    if seed % 2:
        xy = rng.random((8, 2)) * 10
    else:
        xy = np.array([[x, y] for x in range(3) for y in range(3)], dtype=float)
    z = rng.integers(0, 4, len(xy)).astype(float)
    constraint = PlaneFit.within(xy, z, 0.6)
    tree = compliant_partition(xy, constraint).tree
    pieces = leaves(tree)
    planes = [constraint.fit(piece.contains(xy[:, 0], xy[:, 1])) for piece in pieces]

    def no_hand_over(*args):
        raise AssertionError("two shapes of an exact partition met")

    monkeypatch.setattr(stitching, "_hand_over", no_hand_over)
    terrain = stitch(xy, pieces, planes, route(tree, xy[:, 0], xy[:, 1]))

    assert len(terrain.vertices) <= 4 * len(pieces)
    assert_on_own_planes(terrain, xy, pieces, planes)
    assert_triangulation(terrain, xy)


def test_owner_must_contain_its_point():
    with pytest.raises(ValueError, match="not in the piece given as their owner"):
        stitch(np.array([[5.0, 5.0]]), [box(0, 1, 0, 1)], [(0, 0, 0)], [0])


def test_constrained_triangulation_keeps_constraints_and_makes_no_flat_triangle():
    """Vertices 6 and 2 on the segment from 0 to 1 (corners on another piece's edge line, one of
    them no float): no flat triangle, and the constraint 3-5, longer than the diagonal's pieces it
    crosses, is kept."""
    xy = np.array([[0.0, 0.0], [2.0, 2.0], [1.0, 1.0], [0.0, 2.0], [2.0, 0.0], [5.0, 1.0]])
    third = Fraction(1, 3)
    exact = np.empty((7, 2), dtype=object)
    exact[:6] = [[Fraction(v) for v in p] for p in xy]
    exact[6] = [third, third]  # exactly on the diagonal, not a float

    triangles = constrained_triangulation(exact, np.array([[3, 5]]))

    edges = {tuple(sorted(e)) for t in triangles for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    assert (3, 5) in edges and (2, 1) not in edges and (1, 2) not in edges
    pts = exact.astype(float)
    p = pts[triangles]
    area = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
    assert np.all(area > 0)
    hull_area = 2 * 2 + 0.5 * 2 * 3  # the square and the triangle to (5, 1)
    assert area.sum() / 2 == pytest.approx(hull_area)
