"""The .obj, .ply and .stl writers read back by trimesh, and what every writer shares: the choice by
extension, the options, and staged writes that leave an existing file alone on failure."""

import numpy as np
import pytest
import trimesh
from export_meshes import foreign, ours

from dem_simplifier.core.errors import InputError, OutputError
from dem_simplifier.core.exports import WRITERS, write_mesh
from dem_simplifier.core.outputs import OutputSet


def y_up(local):
    return np.stack([local[:, 0], local[:, 2], -local[:, 1]], axis=1)


@pytest.mark.parametrize("make", [ours, foreign], ids=["ours", "foreign"])
def test_an_obj_and_its_mtl_read_back_y_up_with_the_same_vertices_and_faces(tmp_path, make):
    mesh = make()
    path = tmp_path / "tin.obj"
    assert write_mesh(path, mesh, z_factor=2.0) == []
    assert (tmp_path / "tin.mtl").read_text().count("newmtl terrain") == 1
    read = trimesh.load(path, process=False, maintain_order=True)
    exaggerated = mesh.exaggerated(2.0)
    np.testing.assert_array_equal(read.faces, mesh.triangles)
    np.testing.assert_allclose(read.vertices, y_up(exaggerated.local_frame()), atol=6e-5)  # written to 0.1 mm
    assert (read.face_normals[:, 1] > 0).all() and (np.asarray(read.vertex_normals)[:, 1] > 0).all()
    assert read.visual.material.name == "terrain"
    header = path.read_text().split("mtllib")[0]
    assert "origin (CRS x, y, z): " + " ".join(map(repr, mesh.origin.tolist())) in header
    assert f"EPSG:{mesh.epsg()}" in header and "vertical exaggeration: 2.0" in header


@pytest.mark.parametrize("make", [ours, foreign], ids=["ours", "foreign"])
def test_a_ply_reads_back_z_up_in_float64_with_colours(tmp_path, make):
    mesh = make()
    mesh = type(mesh)(mesh.vertices, mesh.triangles, mesh.crs_wkt, values=mesh.vertices[:, 2])
    path = tmp_path / "tin.ply"
    assert write_mesh(path, mesh, ramp=((0.0, 0, 0, 0), (1.0, 250, 250, 250))) == []
    read = trimesh.load(path, process=False)
    np.testing.assert_array_equal(read.faces, mesh.triangles)
    np.testing.assert_array_equal(read.vertices, mesh.local_frame())  # float64: exactly
    assert (read.face_normals[:, 2] > 0).all()
    grey = read.visual.vertex_colors[:, 0].astype(float)
    assert grey[np.argmin(mesh.values)] == 0 and grey[np.argmax(mesh.values)] == 250
    assert np.corrcoef(grey, mesh.values)[0, 1] > 0.99
    assert b"format binary_little_endian 1.0" in path.read_bytes()[:40]


@pytest.mark.parametrize("make", [ours, foreign], ids=["ours", "foreign"])
def test_an_stl_reads_back_z_up_with_normals_up(tmp_path, make):
    mesh = make()
    path = tmp_path / "tin.stl"
    assert write_mesh(path, mesh, z_factor=1.5) == []
    read = trimesh.load(path, process=False)
    corners = mesh.exaggerated(1.5).local_frame()[mesh.triangles]
    assert read.faces.shape == mesh.triangles.shape
    np.testing.assert_allclose(read.vertices[read.faces], corners, rtol=1e-7, atol=2e-3)  # float32
    stored = np.frombuffer(path.read_bytes()[84:], dtype=[("normal", "<f4", 3), ("rest", "V38")])["normal"]
    np.testing.assert_allclose(stored, read.face_normals, atol=1e-5)
    assert (stored[:, 2] > 0).all()


def test_write_mesh_refuses_unknown_extensions_and_options_the_format_lacks(tmp_path):
    mesh = foreign()
    with pytest.raises(OutputError, match=r"\.dxf .*give one of the extensions \.glb, \.obj, \.ply, \.stl"):
        write_mesh(tmp_path / "tin.dxf", mesh)
    with pytest.raises(
        InputError, match=r"the \.stl format has no option 'colours' \(it is one of \.glb, \.ply only\)"
    ):
        write_mesh(tmp_path / "tin.stl", mesh, colours=np.zeros((len(mesh.vertices), 3)))
    with pytest.raises(InputError, match=r"the \.obj format has no option 'base_depth' \(it is one of \.stl only\)"):
        write_mesh(tmp_path / "tin.obj", mesh, base_depth=5.0)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("extension", sorted(WRITERS))
def test_a_failed_run_leaves_the_existing_file_untouched(tmp_path, extension):
    path = tmp_path / f"tin{extension}"
    sidecar = path.with_suffix(".mtl")
    path.write_bytes(b"old")
    sidecar.write_bytes(b"old mtl")
    with pytest.raises(RuntimeError, match="a later output failed"):
        with OutputSet() as outputs:
            write_mesh(path, foreign(), outputs=outputs)
            assert path.read_bytes() == b"old"  # staged, not yet in place
            raise RuntimeError("a later output failed")
    assert path.read_bytes() == b"old" and sidecar.read_bytes() == b"old mtl"
    assert sorted(entry.name for entry in tmp_path.iterdir()) == sorted([path.name, sidecar.name])
    with OutputSet() as outputs:
        write_mesh(path, foreign(), outputs=outputs)
    assert path.read_bytes() != b"old" and (sidecar.read_bytes() != b"old mtl") == (extension == ".obj")
