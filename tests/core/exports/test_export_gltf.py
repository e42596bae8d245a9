"""The .glb writer: valid for the Khronos glTF Validator, read back by trimesh, Y-up, georeferenced in extras."""

import shutil

import numpy as np
import pytest
import trimesh
from export_meshes import foreign, glb_document, grid_mesh, khronos_reports, ours

from dem_simplifier.core.exports import write_mesh
from dem_simplifier.core.exports.gltf import SIXTEEN_BIT_VERTICES

requires_node = pytest.mark.skipif(
    shutil.which("node") is None, reason="Node.js is not installed: the glTF Validator runs on it"
)


def read_glb(path):
    scene = trimesh.load(path, process=False)
    (geometry,) = scene.geometry.values()
    return geometry


def assert_valid(report):
    """No error; the warnings, if any, shown in the message of whatever fails next."""
    issues = report["issues"]
    assert issues["numErrors"] == 0, issues["messages"]
    return [message for message in issues["messages"] if message["severity"] == 1]


@requires_node
@pytest.mark.parametrize("make", [ours, foreign], ids=["ours", "foreign"])
def test_a_glb_is_valid_and_reads_back_with_the_same_vertices_and_triangles(tmp_path, make):
    mesh = make()
    path = tmp_path / "tin.glb"
    assert write_mesh(path, mesh) == []
    (report,) = khronos_reports(path)
    warnings = assert_valid(report)
    assert warnings == [], warnings
    geometry = read_glb(path)
    local = mesh.local_frame()
    expected = np.stack([local[:, 0], local[:, 2], -local[:, 1]], axis=1)  # x east, y up, z south
    assert geometry.vertices.shape == mesh.vertices.shape and geometry.faces.shape == mesh.triangles.shape
    np.testing.assert_array_equal(geometry.faces, mesh.triangles)
    np.testing.assert_allclose(geometry.vertices, expected, rtol=1e-7, atol=1e-3)  # float32
    # Front faces up (counter-clockwise seen from +y), and so do the vertex normals written.
    assert (geometry.face_normals[:, 1] > 0).all()
    assert (np.asarray(geometry.vertex_normals)[:, 1] > 0).all()
    document = glb_document(path)
    accessor = document["accessors"][document["meshes"][0]["primitives"][0]["indices"]]
    assert accessor["componentType"] == 5123  # UNSIGNED_SHORT below 65 536 vertices
    extras = document["asset"]["extras"]
    np.testing.assert_array_equal(extras["origin"], mesh.origin)
    assert extras["crs_wkt"] == mesh.crs_wkt and extras["epsg"] == mesh.epsg()


@requires_node
def test_exaggerated_colours_from_values_and_given_rgb(tmp_path):
    mesh = foreign()
    mesh = type(mesh)(mesh.vertices, mesh.triangles, mesh.crs_wkt, values=mesh.vertices[:, 2])
    ramped, given = tmp_path / "ramped.glb", tmp_path / "given.glb"
    write_mesh(ramped, mesh, z_factor=3.0, ramp=((0.0, 0, 0, 255), (1.0, 255, 0, 0)))
    rgb = np.tile(np.array([[10, 200, 30]], np.uint8), (len(mesh.vertices), 1))
    write_mesh(given, mesh, colours=rgb)
    for report in khronos_reports(ramped, given):
        assert_valid(report)
    colours = read_glb(ramped).visual.vertex_attributes["color"]
    assert colours[np.argmin(mesh.values)].tolist() == [0, 0, 255, 255]
    assert colours[np.argmax(mesh.values)].tolist() == [255, 0, 0, 255]
    assert (read_glb(given).visual.vertex_attributes["color"][:, :3] == rgb).all()
    heights = read_glb(ramped).vertices[:, 1]
    assert heights.min() == pytest.approx(0.0) and np.ptp(heights) == pytest.approx(3 * np.ptp(mesh.vertices[:, 2]))
    assert glb_document(ramped)["asset"]["extras"]["vertical_exaggeration"] == 3.0


@requires_node
def test_more_vertices_than_16_bit_indices_address_take_32_bit_ones_and_a_note(tmp_path):
    small, large = grid_mesh(255), grid_mesh(257)  # 65 025 and 66 049 vertices
    assert len(small.vertices) <= SIXTEEN_BIT_VERTICES < len(large.vertices)
    assert write_mesh(tmp_path / "small.glb", small) == []
    (note,) = write_mesh(tmp_path / "large.glb", large)
    assert "66,049 vertices" in note and "32-bit indices" in note
    for report in khronos_reports(tmp_path / "small.glb", tmp_path / "large.glb"):
        assert_valid(report)
    for name, component_type, mesh in (("small", 5123, small), ("large", 5125, large)):
        document = glb_document(tmp_path / f"{name}.glb")
        assert (
            document["accessors"][document["meshes"][0]["primitives"][0]["indices"]]["componentType"] == component_type
        )
        assert len(read_glb(tmp_path / f"{name}.glb").faces) == len(mesh.triangles)
