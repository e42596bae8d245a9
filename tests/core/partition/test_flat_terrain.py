"""Theorem 7.4 (Agarwal & Suri, Section 7): the terrain is within ε of every point of every
horizontal triangle and of every sample, checked apart from the construction in exact arithmetic
(the TIN overlaid with each triangle: a plane's error against a constant is extreme at the corners
of each convex part, so every corner of every part is tested, with the test's own clipping); its
size against brute-force optima on tiny inputs; random inputs with hypothesis."""

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from partition_checks import area, clip, inside
from test_horizontal_triangles import (
    EPSILON,
    STRIP_TRIANGLES,
    counter_clockwise,
    horizontal_triangles_brute_force,
    separated_triangles,
)

from dem_simplifier.core.partition import flat_error, flat_terrain, polygon_triangles
from dem_simplifier.core.partition.flat_terrain import FLAT_TERRAIN_LIMIT

# ε less a rounding allowance for the construction, so that the exact check holds ε itself.
PLANNED = EPSILON * (1 - 1e-9)


def plane_of(corners):
    """The exact plane (a, b, c) through three (x, y, z) points."""
    (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = [tuple(Fraction(v) for v in corner) for corner in corners]
    det = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    a = ((z1 - z0) * (y2 - y0) - (z2 - z0) * (y1 - y0)) / det
    b = ((x1 - x0) * (z2 - z0) - (x2 - x0) * (z1 - z0)) / det
    return a, b, z0 - a * x0 - b * y0


def assert_terrain_within(terrain, triangles, heights, samples=(), epsilon=EPSILON):
    """The TIN's triangles have positive area and disjoint interiors; they cover every flat
    triangle (clipped areas add up exactly) and every sample; at every corner of every part of a
    flat triangle in a TIN triangle, and at every sample, the TIN is within ε; all exact."""
    faces = [counter_clockwise(terrain.vertices[face, :2]) for face in terrain.triangles]
    planes = [plane_of(terrain.vertices[face]) for face in terrain.triangles]
    assert all(area(face) > 0 for face in faces), "a TIN triangle without area"
    for i, first in enumerate(faces):
        for second in faces[i + 1 :]:
            part = clip(first, second)
            assert len(part) < 3 or area(part) == 0, "two TIN triangles overlap"
    for k, (triangle, height) in enumerate(zip(triangles, heights)):
        outline = counter_clockwise(triangle)
        covered = Fraction(0)
        for face, (a, b, c) in zip(faces, planes):
            part = clip(outline, face)
            for x, y in part:
                error = abs(a * x + b * y + c - Fraction(height))
                assert error <= epsilon, f"triangle {k}: the TIN is {float(error):g} off at ({float(x)}, {float(y)})"
            covered += area(part) if len(part) >= 3 else 0
        assert covered == area(outline), f"triangle {k}: {float(1 - covered / area(outline)):.2%} is not covered"
    for x, y, z in samples:
        holding = [(a, b, c) for face, (a, b, c) in zip(faces, planes) if inside(face, (x, y))]
        assert holding, f"sample ({x}, {y}) is outside the TIN"
        for a, b, c in holding:
            assert abs(a * Fraction(x) + b * Fraction(y) + c - Fraction(z)) <= epsilon


def test_a_triangle_split_between_two_shapes_is_filled_within_epsilon():
    triangles = np.array(STRIP_TRIANGLES, dtype=float)
    heights = np.array([0.0, 1.0, 0.5])

    terrain = flat_terrain(triangles, heights, PLANNED)

    # Shrunk to their points' shapes, the two pieces leave part of a triangle between them: R is
    # not empty, and its corners on the shapes' edges are vertices (Lemma 7.1's construction).
    assert terrain.n_pieces == 2
    assert terrain.n_seam_vertices >= 1
    assert_terrain_within(terrain, triangles, heights)


@pytest.mark.parametrize("seed", range(4))
def test_two_triangles_against_the_brute_force_optima(seed):
    triangles, heights = separated_triangles(40 + seed, 2, cells=2)

    terrain = flat_terrain(triangles, heights, PLANNED)

    assert_terrain_within(terrain, triangles, heights)
    optimum = horizontal_triangles_brute_force(triangles, heights)
    assert terrain.n_pieces == optimum
    # The paper's Δ, the optimal compliant partition of the vertices alone, before Lemma 7.3's
    # supplement: the cover needs no more pieces than it on these instances (on the strip instance
    # 2 against its 3, a brute force too slow to repeat here).
    assert terrain.n_pieces <= horizontal_triangles_brute_force(triangles, heights, cover=False)
    # The size of the terrain: at most six corners a shape (four as a rule, Section 1's
    # stitching) and R's corners, each where one of the 3 t triangle edges enters or leaves a shape.
    assert len(terrain.vertices) <= 6 * optimum + terrain.n_seam_vertices
    assert terrain.n_seam_vertices <= 2 * 3 * len(triangles) * optimum


@pytest.mark.parametrize("seed", range(2))
def test_three_triangles_with_samples(seed):
    triangles, heights = separated_triangles(seed, 3)
    rng = np.random.default_rng(seed)
    samples = np.column_stack([rng.random((3, 2)) * [9, 3], rng.choice([0.0, 1.0, 3.0], 3)])
    samples = samples[[not any(_touches(t, p) for t in triangles) for p in samples[:, :2]]]

    terrain = flat_terrain(triangles, heights, PLANNED, samples)

    assert_terrain_within(terrain, triangles, heights, samples)


def _touches(triangle, point):
    return inside(counter_clockwise(triangle), point)


def test_a_corner_on_a_shape_edge_does_not_leave_a_sliver_uncovered():
    # Found by hypothesis: the input point (1, 1) lies on an edge of a shape between two corners
    # that are no input point, so pushing them outwards before rounding leaves the float ring
    # reflex at (1, 1); the old convex test refused every push, and plain rounding moved a hull
    # corner inwards, leaving 2.7e-17 of the second triangle outside the TIN.
    triangles = np.array([[[0.0, 1], [0, 2], [1, 1]], [[3, 0], [3, 2], [4, 0]]])
    heights, samples = np.array([2.5, 2.5]), np.array([[0.5, 2.0, 2.0]])

    terrain = flat_terrain(triangles, heights, PLANNED, samples)

    assert_terrain_within(terrain, triangles, heights, samples)


def test_a_square_lake_around_an_island_far_above_it():
    rings = [[[0, 0], [4, 0], [4, 4], [0, 4]], [[1, 1], [1, 2], [2, 2], [2, 1]]]
    triangles = polygon_triangles(rings)
    heights = np.full(len(triangles), 5.0)

    terrain = flat_terrain(triangles, heights, PLANNED, [[1.5, 1.5, 9.0]])

    assert_terrain_within(terrain, triangles, heights, [[1.5, 1.5, 9.0]])
    assert terrain.n_pieces > 1  # the island's sample is far above the lake


def test_polygon_triangles_cover_the_polygon_and_not_its_hole():
    rings = [[[0, 0], [6, 0], [6, 3], [3, 5], [0, 3], [0, 0]], [[2, 1], [4, 1], [3, 2]]]

    triangles = polygon_triangles(rings)

    hole = counter_clockwise(rings[1])
    total = sum(area(counter_clockwise(t)) for t in triangles)
    assert total == area(counter_clockwise(rings[0][:-1])) - area(hole)
    for triangle in triangles:
        part = clip(counter_clockwise(triangle), hole)
        assert len(part) < 3 or area(part) == 0
    assert len(np.unique(triangles.reshape(-1, 2), axis=0)) == 8  # no vertex added


def test_flat_error_measures_a_tilted_tin():
    vertices = np.array([[0, 0, 0.0], [4, 0, 0.0], [0, 4, 0.0], [4, 4, 1.0]])
    tin = np.array([[0, 1, 3], [0, 3, 2]])
    triangles = np.array([[[1, 1], [3, 1], [3, 3]]], dtype=float)

    result = flat_error(vertices, tin, triangles, [0.0])

    assert result.max_error == 0.75  # at (3, 3), on the diagonal: z = 3/4
    assert result.uncovered.tolist() == [0.0]


def test_more_points_than_the_limit_are_refused_naming_it():
    triangles = np.array([[[4.0 * k, 0], [4.0 * k + 2, 0], [4.0 * k + 1, 1]] for k in range(5)])

    with pytest.raises(ValueError, match=f"at most {FLAT_TERRAIN_LIMIT} distinct points"):
        flat_terrain(triangles, np.zeros(5), EPSILON)


@pytest.mark.parametrize(
    ("triangles", "heights", "samples", "message"),
    [
        ([[[0, 0], [2, 0], [1, 2]], [[1, 0], [3, 0], [2, 2]]], [0.0, 0.0], None, "triangles 0 and 1 overlap"),
        ([[[0, 0], [2, 0], [1, 2]], [[2, 0], [4, 0], [3, 2]]], [0.0, 1.0], None, "touch, and their heights"),
        ([[[0, 0], [2, 0], [1, 2]]], [0.0], [[1.0, 1.0, 1.0]], "sample 0 lies on flat triangle 0"),
        ([[[0, 0], [2, 0], [4, 0]]], [0.0], None, "has no area"),
        ([[[0, 0], [2, 0], [1, np.nan]]], [0.0], None, "is not finite"),
    ],
)
def test_inputs_no_terrain_can_meet_are_refused(triangles, heights, samples, message):
    with pytest.raises(ValueError, match=message):
        flat_terrain(np.array(triangles, dtype=float), heights, EPSILON, samples)


@st.composite
def instances(draw):
    """One or two triangles with corners on a small grid, each in its own 3 x 3 cell, heights far
    apart or close compared with ε, and up to two samples off the triangles or near their height."""
    count = draw(st.integers(1, 2))
    triangles = []
    for cell in range(count):
        corners = draw(
            st.lists(st.tuples(st.integers(0, 2), st.integers(0, 2)), min_size=3, max_size=3, unique=True).filter(
                lambda c: area(counter_clockwise(c)) != 0
            )
        )
        triangles.append([[x + 3.0 * cell, float(y)] for x, y in corners])
    heights = draw(st.lists(st.sampled_from([0.0, 0.3, 1.0, 2.5]), min_size=count, max_size=count))
    positions = draw(st.lists(st.tuples(st.integers(0, 11), st.integers(0, 6)), max_size=2, unique=True))
    samples = []
    for x, y in positions:
        point = (x / 2, y / 2)
        holders = [h for t, h in zip(triangles, heights) if _touches(t, point)]
        z = holders[0] + draw(st.sampled_from([-0.1, 0.0, 0.15])) if holders else draw(st.sampled_from([0.0, 2.0]))
        if all(abs(z - h) <= 2 * EPSILON for h in holders):
            samples.append((*point, z))
    return np.array(triangles), np.array(heights), np.array(samples, dtype=float).reshape(-1, 3)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(instances())
def test_random_instances_are_within_epsilon(instance):
    triangles, heights, samples = instance

    terrain = flat_terrain(triangles, heights, PLANNED, samples)

    assert_terrain_within(terrain, triangles, heights, samples)
