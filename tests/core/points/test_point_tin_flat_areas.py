"""simplify_points with flat areas (Theorem 7.4): the TIN is within ε of the points and of every
point of every flat triangle; the vertices at points name them; the other methods are refused."""

import numpy as np
import pytest

from dem_simplifier.core.partition import flat_error, polygon_triangles
from dem_simplifier.core.points.evaluate import evaluate_point_tin
from dem_simplifier.core.points.point_tin import simplify_points

X, Y, Z = np.array([0, 6, 6, 0, 3.0]), np.array([0, 0, 6, 6, 5.5]), np.array([10, 12, 14, 11, 13.0])
LAKE = polygon_triangles([[[2, 1], [4, 1], [4, 3], [2, 3]]])
TOLERANCE = 0.5


def test_the_tin_is_within_tolerance_of_the_points_and_the_lake():
    heights = np.full(len(LAKE), 11.5)

    tin = simplify_points(X, Y, Z, TOLERANCE, flat_triangles=LAKE, flat_heights=heights)

    measured = flat_error(tin.vertices, tin.triangles, LAKE, heights)
    assert measured.max_error <= TOLERANCE and not measured.uncovered.any()
    assert evaluate_point_tin(X, Y, Z, tin.vertices, tin.triangles).max_error <= TOLERANCE
    assert tin.method == "exact" and tin.flat_max_error == measured.max_error
    assert tin.max_error == max(measured.max_error, evaluate_point_tin(X, Y, Z, tin.vertices, tin.triangles).max_error)
    at_points = tin.vertex_point >= 0
    np.testing.assert_array_equal(tin.vertices[at_points, :2], np.column_stack([X, Y])[tin.vertex_point[at_points]])
    # Without the lake the exact TIN misses it by more than ε: the flat areas are what holds it.
    plain = simplify_points(X, Y, Z, TOLERANCE, method="exact")
    assert flat_error(plain.vertices, plain.triangles, LAKE, heights).max_error > TOLERANCE


def test_flat_areas_need_the_exact_method_and_heights():
    with pytest.raises(ValueError, match="exact partition only"):
        simplify_points(X, Y, Z, TOLERANCE, "refinement", flat_triangles=LAKE, flat_heights=[11.5, 11.5])
    with pytest.raises(ValueError, match="heights"):
        simplify_points(X, Y, Z, TOLERANCE, flat_triangles=LAKE)


def test_a_point_on_the_lake_far_from_its_height_is_refused():
    with pytest.raises(ValueError, match="lies on flat triangle"):
        simplify_points(
            np.append(X, 3.0),
            np.append(Y, 2.0),
            np.append(Z, 20.0),
            TOLERANCE,
            flat_triangles=LAKE,
            flat_heights=[11.5, 11.5],
        )
