"""ExportMesh: triangle corners merged into shared vertices, one orientation, exaggeration and the local metre frame."""

import numpy as np
import pytest
from export_meshes import foreign_corners, front_range_tin, ours, plan_areas, utm_wkt
from osgeo import osr

from dem_simplifier.core.errors import InputError
from dem_simplifier.core.exports.mesh import ExportMesh, georeference, vertex_colours, vertex_normals


def corner_sets(corners):
    """Each triangle as the sorted tuple of its corners, the triangles sorted: the surface, whatever the order."""
    return sorted(tuple(sorted(map(tuple, triangle))) for triangle in np.asarray(corners).tolist())


def test_foreign_corners_become_one_vertex_each_and_every_triangle_turns_counter_clockwise():
    corners = foreign_corners(size=6)
    mesh = ExportMesh.from_corners(corners, utm_wkt())
    assert len(mesh.vertices) == 36 and len(mesh.triangles) == 50
    assert len(np.unique(mesh.vertices, axis=0)) == 36
    assert (plan_areas(mesh.vertices, mesh.triangles) > 0).all()
    assert corner_sets(mesh.vertices[mesh.triangles]) == corner_sets(corners)
    assert mesh.triangles.dtype == np.int64 and mesh.vertices.dtype == np.float64
    with pytest.raises(ValueError):
        mesh.vertices[0, 0] = 1.0  # frozen: the writers share it


def test_our_tin_keeps_its_vertices_and_triangles():
    corners, crs_wkt = front_range_tin()
    mesh = ours()
    assert len(mesh.triangles) == len(corners)
    assert len(mesh.vertices) == len(np.unique(corners.reshape(-1, 3), axis=0))
    assert corner_sets(mesh.vertices[mesh.triangles]) == corner_sets(corners)
    assert mesh.crs_wkt == crs_wkt and mesh.geographic and mesh.epsg() == 4326


def test_triangles_with_two_equal_corners_are_left_out_and_corner_values_average_per_vertex():
    corners = [
        [[0, 0, 1], [1, 0, 2], [0, 1, 3]],
        [[1, 0, 2], [1, 1, 4], [0, 1, 3]],
        [[1, 1, 4], [1, 1, 4], [5, 5, 5]],  # two equal corners: no triangle; its vertex (5, 5, 5) goes too
    ]
    mesh = ExportMesh.from_corners(corners, corner_values=[10.0, 20.0, 99.0])
    assert len(mesh.vertices) == 4 and len(mesh.triangles) == 2
    by_vertex = {tuple(vertex): value for vertex, value in zip(mesh.vertices.tolist(), mesh.values)}
    assert by_vertex == {(0, 0, 1): 10.0, (1, 0, 2): 15.0, (0, 1, 3): 15.0, (1, 1, 4): 20.0}


@pytest.mark.parametrize(
    ("vertices", "triangles", "message"),
    [
        ([[0, 0, 0], [1, 0, 0], [0, 1, np.nan]], [[0, 1, 2]], "NaN"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]], "outside 0…2"),
        ([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]], "(n, 3)"),
        ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.zeros((0, 3)), "m > 0"),
    ],
)
def test_bad_meshes_are_refused_with_the_fix(vertices, triangles, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        ExportMesh(vertices, triangles)


def test_exaggeration_scales_heights_about_the_lowest_z_which_stays():
    mesh = ExportMesh.from_corners(foreign_corners(), utm_wkt())
    doubled = mesh.exaggerated(2.0)
    lowest = mesh.vertices[:, 2].min()
    np.testing.assert_allclose(doubled.vertices[:, 2] - lowest, 2 * (mesh.vertices[:, 2] - lowest))
    np.testing.assert_array_equal(doubled.vertices[:, :2], mesh.vertices[:, :2])
    np.testing.assert_array_equal(doubled.origin, mesh.origin)
    with pytest.raises(InputError, match="positive factor"):
        mesh.exaggerated(0.0)


def test_the_local_frame_of_a_projected_crs_is_metres_about_the_centre_and_lowest_z():
    feet = osr.SpatialReference()
    feet.ImportFromEPSG(2229)  # NAD83 / California zone 5, US survey feet
    vertices = np.array([[6.4e6, 1.8e6, 100.0], [6.4e6 + 1000, 1.8e6, 200.0], [6.4e6, 1.8e6 + 500, 300.0]])
    mesh = ExportMesh(vertices, [[0, 1, 2]], feet.ExportToWkt(), z_metres=0.3048)
    np.testing.assert_array_equal(mesh.origin, [6.4e6 + 500, 1.8e6 + 250, 100.0])
    foot = 1200 / 3937  # the US survey foot
    np.testing.assert_allclose(
        mesh.local_frame(),
        [[-500 * foot, -250 * foot, 0], [500 * foot, -250 * foot, 30.48], [-500 * foot, 250 * foot, 60.96]],
    )
    record = georeference(mesh, 1.0)
    assert record["epsg"] == 2229 and record["origin"] == [6.4e6 + 500, 1.8e6 + 250, 100.0]
    assert ExportMesh(vertices, [[0, 1, 2]]).local_frame()[1, 0] == 500.0  # no CRS: metres


def test_the_local_frame_of_a_geographic_crs_is_east_north_up_in_metres():
    mesh = ours()
    local = mesh.local_frame()
    # Distances agree with UTM's (whose scale factor is within 0.04 % of 1 here), up is up at the origin.
    wgs84, utm = osr.SpatialReference(), osr.SpatialReference()
    wgs84.ImportFromEPSG(4326)
    utm.ImportFromWkt(utm_wkt(13))
    for srs in (wgs84, utm):
        srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    projected = np.array(osr.CoordinateTransformation(wgs84, utm).TransformPoints(mesh.vertices[:, :2]))[:, :2]
    pairs = np.random.default_rng(0).integers(0, len(local), (200, 2))
    in_frame = np.linalg.norm(local[pairs[:, 0], :2] - local[pairs[:, 1], :2], axis=1)
    in_utm = np.linalg.norm(projected[pairs[:, 0]] - projected[pairs[:, 1]], axis=1)
    np.testing.assert_allclose(in_frame, in_utm, rtol=1e-3, atol=1e-6)
    # East is east and north is north: the easternmost vertex has the largest x, the northernmost the largest y.
    assert np.argmax(local[:, 0]) == np.argmax(mesh.vertices[:, 0])
    assert np.argmax(local[:, 1]) == np.argmax(mesh.vertices[:, 1])
    # The origin (the centre in plan, the lowest z) is the frame's zero; z is the height above it.
    d = 0.001
    around = mesh.origin + np.array([[-d, -d, 0.0], [d, -d, 0.0], [0.0, d, 100.0]])
    frame = ExportMesh(around, [[0, 1, 2]], mesh.crs_wkt).local_frame()
    assert frame[0, 0] == pytest.approx(-frame[1, 0]) and frame[0, 1] == pytest.approx(frame[1, 1])
    assert frame[2, 0] == pytest.approx(0.0, abs=1e-9) and frame[2, 2] == pytest.approx(100.0, abs=0.01)
    assert frame[2, 1] == pytest.approx(111.0, abs=0.2)  # 0.001° of latitude


def test_vertex_normals_point_up_and_colours_follow_the_ramp():
    mesh = ExportMesh.from_corners(foreign_corners(), utm_wkt(), corner_values=np.arange(50.0))
    normals = vertex_normals(mesh.local_frame(), mesh.triangles)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    assert (normals[:, 2] > 0.5).all()
    colours = vertex_colours(mesh, ramp=((0.0, 0, 0, 0), (1.0, 200, 100, 50)))
    assert colours.dtype == np.uint8 and colours.shape == (36, 3)
    assert colours[np.argmin(mesh.values)].tolist() == [0, 0, 0]
    assert colours[np.argmax(mesh.values)].tolist() == [200, 100, 50]
    with pytest.raises(InputError, match=r"\(36, 3\) array of 0…255"):
        vertex_colours(mesh, colours=np.zeros((35, 3)))
