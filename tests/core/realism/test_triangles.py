"""The linear geometry of TIN triangles: gradients, areas, neighbours, zero-area triangles and the
refusal of overlapping triangles."""

import numpy as np
import pytest
from scipy.spatial import Delaunay

from dem_simplifier.core.realism.triangles import check_triangulation, tin_geometry, triangle_gradients
from dem_simplifier.core.slope import slope_aspect


def random_tin(seed, n=40):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 100
    return xy, Delaunay(xy).simplices, rng


def test_gradients_of_a_plane_and_areas_by_the_cross_product():
    xy, triangles, rng = random_tin(0)
    gradients = triangle_gradients(xy, triangles)
    assert gradients.n_dropped == 0 and len(gradients.kept) == len(triangles)
    z = 0.3 * xy[:, 0] - 1.5 * xy[:, 1] + 7
    assert np.allclose(gradients.of(z), [0.3, -1.5])
    z = rng.normal(size=len(xy)) * 10
    p = np.column_stack([xy, z])[triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)  # Section 5
    assert np.allclose(gradients.surface(z), area)
    slope, _ = slope_aspect(np.column_stack([xy, z]), triangles)
    assert np.allclose(np.degrees(np.arctan(gradients.steepness(z))), slope)


def test_geographic_gradients_agree_with_the_slopes_in_metres():
    xy, triangles, rng = random_tin(1)
    lonlat = np.column_stack([7 + xy[:, 0] / 1000, 50 + xy[:, 1] / 1000])
    z = rng.normal(size=len(xy)) * 20
    gradients = triangle_gradients(lonlat, triangles, geographic=True)
    slope, _ = slope_aspect(np.column_stack([lonlat, z]), triangles, geographic=True)
    assert np.allclose(np.degrees(np.arctan(gradients.steepness(z))), slope)


def test_zero_area_triangles_are_dropped_and_counted():
    xy = np.array([[0, 0], [1, 0], [2, 0], [1, 1], [1, 1e-12]], dtype=float)
    triangles = np.array([[0, 1, 3], [1, 2, 3], [0, 1, 4]])
    gradients = triangle_gradients(xy, triangles)
    assert gradients.n_dropped == 1 and gradients.kept.tolist() == [0, 1]


def test_neighbour_forms_vanish_exactly_on_coplanar_pairs():
    xy, triangles, _ = random_tin(2)
    geometry = tin_geometry(xy, triangles)
    adjacency = geometry.adjacency
    plane = 2 * xy[:, 0] + 3 * xy[:, 1] - 1
    for form in (adjacency.across_first, adjacency.across_second):
        assert np.allclose(np.sum(form * plane[adjacency.quads], axis=1), 0, atol=1e-9)
    bumped = plane.copy()
    bumped[adjacency.opposite_second[0]] += 1.0  # lifts the second triangle's far corner
    assert np.sum(adjacency.across_first[0] * bumped[adjacency.quads[0]]) == pytest.approx(1.0)


def test_overlapping_triangles_are_refused():
    xy, triangles, _ = random_tin(3)
    with pytest.raises(ValueError, match="more than two triangles"):
        check_triangulation(xy, np.vstack([triangles, triangles[:1], triangles[:1]]))
    folded = np.array([[0, 0], [1, 0], [0.5, 1], [0.5, 2]], dtype=float)  # both triangles above edge 0-1
    with pytest.raises(ValueError, match="same side"):
        check_triangulation(folded, np.array([[0, 1, 2], [1, 0, 3]]))
    shifted = np.vstack([xy, xy + [30.0, 20.0]])  # two TINs stacked over each other
    stacked = np.vstack([triangles, triangles + len(xy)])
    with pytest.raises(ValueError, match="inside triangles"):
        check_triangulation(shifted, stacked)
    check_triangulation(xy, triangles)  # a Delaunay triangulation passes
