"""The .stl writer's closed base: a watertight solid for 3D printing, whatever the TIN's outline."""

import numpy as np
import pytest
import trimesh
from export_meshes import foreign, ours

from dem_simplifier.core.errors import InputError
from dem_simplifier.core.exports import write_mesh
from dem_simplifier.core.exports.mesh import ExportMesh
from dem_simplifier.core.exports.stl import closed_solid


def ring_mesh():
    """A square TIN with a square hole: two boundary loops, the inner one turned the other way."""
    x, y = np.meshgrid(np.arange(4.0), np.arange(4.0))
    vertices = np.stack([x.ravel(), y.ravel(), (x * y).ravel()], axis=1)
    cells = [(row, col) for row in range(3) for col in range(3) if (row, col) != (1, 1)]
    triangles = []
    for row, col in cells:
        a = row * 4 + col
        triangles += [[a, a + 1, a + 5], [a, a + 5, a + 4]]
    return ExportMesh(vertices, triangles)


@pytest.mark.parametrize("make", [ours, foreign, ring_mesh], ids=["ours", "foreign", "ring"])
def test_a_closed_base_makes_a_watertight_consistently_wound_solid(tmp_path, make):
    mesh = make()
    path = tmp_path / "solid.stl"
    write_mesh(path, mesh, z_factor=2.0, base_depth=10.0)
    solid = trimesh.load(path)  # merges the corners STL repeats into vertices
    assert solid.is_watertight and solid.is_winding_consistent and solid.is_volume
    surface = mesh.exaggerated(2.0).local_frame()
    assert solid.bounds[0, 2] == pytest.approx(surface[:, 2].min() - 10.0, abs=1e-3)
    top = solid.face_normals[:, 2] > 0
    assert top.sum() == len(mesh.triangles)  # the surface faces up, the bottom down, the walls sideways
    assert (solid.face_normals[:, 2] < -0.999).sum() == len(mesh.triangles)
    # The volume is that of the prism under the surface down to the base.
    corners = surface[mesh.triangles]
    plan = np.abs(np.cross(corners[:, 1, :2] - corners[:, 0, :2], corners[:, 2, :2] - corners[:, 0, :2])) / 2
    heights = corners[:, :, 2].mean(axis=1) - (surface[:, 2].min() - 10.0)
    assert solid.volume == pytest.approx((plan * heights).sum(), rel=1e-5)


def test_every_edge_of_the_solid_is_in_two_triangles_run_both_ways():
    mesh = ring_mesh()
    positions, triangles = closed_solid(mesh.local_frame(), mesh.triangles, 1.0)
    surface = mesh.local_frame()
    np.testing.assert_array_equal(positions[: len(surface)], surface)
    np.testing.assert_array_equal(positions[len(surface) :, :2], surface[:, :2])
    assert (positions[len(surface) :, 2] == surface[:, 2].min() - 1.0).all()
    edges = triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    directed = {tuple(edge) for edge in edges.tolist()}
    assert len(directed) == len(edges)  # no edge runs the same way twice
    assert all((b, a) in directed for a, b in directed)  # and each runs the other way in its neighbour


def test_a_base_of_overlapping_triangles_or_no_depth_is_refused(tmp_path):
    mesh = foreign()
    doubled = ExportMesh(mesh.vertices, np.concatenate([mesh.triangles, mesh.triangles[:1]]))
    with pytest.raises(InputError, match="without overlaps"):
        write_mesh(tmp_path / "solid.stl", doubled, base_depth=1.0)
    with pytest.raises(InputError, match="positive number of metres"):
        write_mesh(tmp_path / "solid.stl", mesh, base_depth=0.0)
    assert list(tmp_path.iterdir()) == []
