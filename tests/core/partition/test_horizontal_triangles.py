"""Section 7's constraint (horizontal triangles): the optimal compliant partition covers every
triangle, its pieces are disjoint, and on each piece one plane is within ε of every part of every
triangle in it; all checked in exact arithmetic apart from the engine (clipping in Fractions, a
plain LP), and the size against a brute force on tiny instances."""

from fractions import Fraction

import numpy as np
import pytest
from partition_brute_force import brute_force_size, general_position_shear, sheared
from partition_checks import (
    area,
    assert_compliant,
    assert_recursively_separable,
    assert_valid_partition,
    clip,
    polygon,
)
from test_compliant import lp_fits

from dem_simplifier.core.partition import HorizontalTriangles, compliant_partition

EPSILON = 0.2
# Beyond every coordinate of the instances: where the brute force's regions without a side end.
FAR = Fraction(10**6)

# The instance whose pieces left 11 % of the first triangle in no piece: the horizontal split gave
# the lower part level 1 (the point (2, 0)) and started the upper part at level 2, and the strip
# between the two levels held part of that triangle.
STRIP_TRIANGLES = [[[0, 0], [2, 0], [1, 1]], [[3, 0], [5, 0], [4, 2]], [[0, 3], [2, 3], [1, 5]]]
STRIP_HEIGHTS = [0.0, 1.0, 0.1]


def counter_clockwise(corners):
    corners = [(Fraction(x), Fraction(y)) for x, y in corners]
    return corners if area(corners) > 0 else corners[::-1]


def separated_triangles(seed, count, cells=3):
    """``count`` triangles with small integer corners, each in its own cell of a row of ``cells``
    3 x 3 boxes (so they are disjoint), and heights far apart compared with ε."""
    rng = np.random.default_rng(seed)
    triangles = []
    for cell in rng.permutation(cells)[:count]:
        while True:
            corners = rng.integers(0, 3, (3, 2)).astype(float)
            if area(counter_clockwise(corners)) != 0:
                break
        triangles.append(corners + [3.0 * cell, 0.0])
    return np.array(triangles), rng.choice([0.0, 1.0, 3.0], count)


def assert_covers_and_fits(triangles, heights, pieces):
    """The pieces have positive area and disjoint interiors, cover every vertex and the whole of
    every triangle (their clipped areas add up to the triangle's, exactly), and on each piece a
    plane is within ε of every part of every triangle in it (an LP over the exact corners of the
    clipped parts, touching parts included)."""
    shapes = [polygon(piece) for piece in pieces]
    assert all(len(shape) >= 3 and area(shape) > 0 for shape in shapes), "a piece without area"
    assert_valid_partition(pieces, triangles.reshape(-1, 2))
    outlines = [counter_clockwise(triangle) for triangle in triangles]
    for k, outline in enumerate(outlines):
        covered = sum(area(part) for shape in shapes for part in [clip(outline, shape)] if len(part) >= 3)
        assert covered == area(outline), f"triangle {k}: {float(1 - covered / area(outline)):.1%} of it is in no piece"
    for shape in shapes:
        corners = [
            (part, height) for outline, height in zip(outlines, heights) for part in [clip(outline, shape)] if part
        ]
        xy = np.array([[float(x), float(y)] for part, _ in corners for x, y in part])
        z = np.concatenate([np.full(len(part), height) for part, height in corners])
        assert lp_fits(xy, z, EPSILON), "no plane is within ε of the triangles in a piece"


def horizontal_triangles_brute_force(triangles, heights, cover=True):
    """The brute-force optimum: regions of the sheared frame (the test's own δ) as exact polygons,
    a region needs a piece when it meets a triangle in positive area, and a piece is allowed when
    a plane is within ε of the clipped parts (flat when their heights are within 2ε, else an LP).
    With ``cover=False``, the optimum of Section 7's partition of the triangles' vertices only
    (the paper's Δ: a region needs a piece when it covers a vertex, split levels not shared)."""
    delta = general_position_shear(triangles.reshape(-1, 2))
    outlines = [counter_clockwise(sheared(triangle, delta)) for triangle in triangles]

    def x_at(line, y, default):
        if line is None:
            return default
        (x0, y0), (x1, y1) = line
        return x0 + (y - y0) * (x1 - x0) / (y1 - y0)

    def parts(region):
        bottom, top, left, right = region
        ring = [
            (x_at(left, bottom, -FAR), bottom),
            (x_at(right, bottom, FAR), bottom),
            (x_at(right, top, FAR), top),
            (x_at(left, top, -FAR), top),
        ]
        return [(clip(outline, ring), height) for outline, height in zip(outlines, heights)]

    def needed(region):
        return any(len(part) >= 3 and area(part) > 0 for part, _ in parts(region))

    def allowed(covered, region):
        touched = [(part, height) for part, height in parts(region) if part]
        if max(h for _, h in touched) - min(h for _, h in touched) <= 2 * EPSILON:
            return True
        xy = np.array([[float(x), float(y)] for part, _ in touched for x, y in part])
        z = np.concatenate([np.full(len(part), height) for part, height in touched])
        return lp_fits(xy, z, EPSILON)

    return brute_force_size(sheared(triangles.reshape(-1, 2), delta), allowed, needed if cover else None)[0]


def partition_of(triangles, heights):
    """The optimal compliant partition, checked compliant (which includes recursively separable)."""
    vertices = np.asarray(triangles, dtype=float).reshape(-1, 2)
    result = compliant_partition(vertices, HorizontalTriangles(triangles, heights, EPSILON))
    assert_compliant(result.tree, vertices, general_position_shear(vertices))
    return result, assert_recursively_separable(result.tree)


def test_the_strip_between_two_levels_is_covered():
    triangles, heights = np.array(STRIP_TRIANGLES, dtype=float), np.array(STRIP_HEIGHTS)

    result, pieces = partition_of(triangles, heights)

    assert_covers_and_fits(triangles, heights, pieces)
    # Optimal: a plane within ε = 0.2 of height 0 on the first triangle (x from 0 to 2) rises by at
    # most 0.2 per unit of x, so it is below 0.4 at x = 3 and cannot be within ε of height 1 there.
    assert result.size == len(pieces) == 2


@pytest.mark.parametrize("seed", range(8))
def test_three_triangles_are_covered_by_disjoint_pieces_that_fit(seed):
    triangles, heights = separated_triangles(seed, 3)

    result, pieces = partition_of(triangles, heights)

    assert result.size == len(pieces)
    assert_covers_and_fits(triangles, heights, pieces)


@pytest.mark.parametrize("seed", range(6))
def test_two_triangles_optimum_equals_brute_force(seed):
    triangles, heights = separated_triangles(40 + seed, 2, cells=2)

    result, pieces = partition_of(triangles, heights)

    assert_covers_and_fits(triangles, heights, pieces)
    assert result.size == horizontal_triangles_brute_force(triangles, heights)


def test_one_height_needs_one_piece():
    triangles, _ = separated_triangles(7, 3)

    result, pieces = partition_of(triangles, np.full(3, 2.0))

    assert result.size == 1
    assert_covers_and_fits(triangles, np.full(3, 2.0), pieces)


def test_horizontal_triangles_are_tied_to_their_points():
    triangles = np.array([[[0, 0], [2, 0], [1, 1]]], dtype=float)
    constraint = HorizontalTriangles(triangles, [0.0], EPSILON)

    with pytest.raises(ValueError, match="other points"):
        compliant_partition(triangles.reshape(-1, 2)[::-1], constraint)


def test_a_triangle_without_area_is_refused():
    with pytest.raises(ValueError, match="triangle 1 has no area"):
        HorizontalTriangles([[[0, 0], [2, 0], [1, 1]], [[3, 0], [4, 1], [5, 2]]], [0.0, 1.0], EPSILON)
