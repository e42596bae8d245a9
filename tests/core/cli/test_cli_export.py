"""dem-simplifier export: any TIN layer to the 3D formats and LandXML, read back by independent
readers, with the core's checks failing in one line and writing nothing."""

import json
import re

import numpy as np
import pytest
import trimesh
from landxml_checks import check_structure, read_surface
from sample_dems import FRONT_RANGE
from tin_layers import UTM, foreign_tin_layer, utm_wkt

from dem_simplifier.core.cli import FAILED, OK, main
from dem_simplifier.core.exports.mesh import ExportMesh


def run_cli(capsys, *argv):
    status = main([str(word) for word in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.fixture(scope="module")
def foreign_tin(tmp_path_factory):
    return foreign_tin_layer(tmp_path_factory.mktemp("foreign") / "tin.gpkg")


def test_landxml_reads_back_exactly_with_the_results(capsys, tmp_path, foreign_tin):
    tin, corners, _ = foreign_tin
    path = tmp_path / "surface.xml"

    status, out, err = run_cli(capsys, "export", tin, "-o", path, "--layer", "tin", "--json")

    assert status == OK, err
    mesh = ExportMesh.from_corners(corners, utm_wkt())
    assert json.loads(out) == {
        "OUTPUT": str(path),
        "VERTEX_COUNT": len(mesh.vertices),
        "TRIANGLE_COUNT": len(mesh.triangles),
    }
    check_structure(path)
    surface = read_surface(path)
    np.testing.assert_array_equal(surface["vertices"], mesh.vertices)
    np.testing.assert_array_equal(surface["triangles"], mesh.triangles)
    assert surface["crs"]["epsgCode"] == str(UTM) and surface["surface"]["name"] == "tin"


def test_glb_ply_and_a_closed_stl(capsys, tmp_path, foreign_tin):
    tin, corners, _ = foreign_tin
    mesh = ExportMesh.from_corners(corners, utm_wkt())

    status, _, err = run_cli(
        capsys, "export", tin, "-o", tmp_path / "tin.glb", "--z-factor", "3", "--colors", "elevation"
    )
    assert status == OK, err
    (geometry,) = trimesh.load(tmp_path / "tin.glb", process=False).geometry.values()
    np.testing.assert_array_equal(geometry.faces, mesh.triangles)
    assert np.ptp(geometry.vertices[:, 1]) == pytest.approx(3 * np.ptp(mesh.vertices[:, 2]), rel=1e-6)  # y up
    assert len(np.unique(geometry.visual.vertex_attributes["color"], axis=0)) > 10

    status, _, err = run_cli(capsys, "export", tin, "-o", tmp_path / "tin.ply", "-q")
    assert status == OK and err == ""
    np.testing.assert_array_equal(trimesh.load(tmp_path / "tin.ply", process=False).vertices, mesh.local_frame())

    status, _, err = run_cli(capsys, "export", tin, "-o", tmp_path / "print.stl", "--base", "20")
    assert status == OK, err
    solid = trimesh.load(tmp_path / "print.stl")
    assert solid.is_watertight and solid.is_volume
    assert solid.bounds[0][2] == pytest.approx(mesh.local_frame()[:, 2].min() - 20, abs=1e-3)


@pytest.mark.parametrize(
    "output, options, says",
    [
        ("tin.dxf", [], r"cannot write a TIN as \.dxf .*give one of the extensions \.glb, \.obj, \.ply, \.stl, \.xml"),
        ("tin.glb", ["--base", "5"], r"a closed base is for 3D printing, in \.stl; \.glb has none"),
        ("tin.obj", ["--colors", "elevation"], r"\.obj has no vertex colours"),
        ("tin.glb", ["--z-factor", "0"], "vertical exaggeration is 0.0: give a positive factor"),
        ("tin.stl", ["--base", "-1"], "the base depth is -1.0: give a positive number of metres"),
    ],
)
def test_bad_options_fail_in_one_line_and_write_nothing(capsys, tmp_path, foreign_tin, output, options, says):
    tin, _, _ = foreign_tin

    status, out, err = run_cli(capsys, "export", tin, "-o", tmp_path / output, *options)

    assert status == FAILED and out == ""
    (line,) = err.strip().splitlines()[-1:]
    assert line.startswith("dem-simplifier: error: ")
    assert re.search(says, line), line
    assert list(tmp_path.iterdir()) == []


def test_a_geographic_tin_to_landxml_and_an_output_over_its_input_are_refused(capsys, tmp_path, foreign_tin):
    tin, _, _ = foreign_tin
    ours = tmp_path / "ours.gpkg"
    assert run_cli(capsys, "simplify", FRONT_RANGE, "-e", 100, "-o", ours)[0] == OK

    status, _, err = run_cli(capsys, "export", ours, "-o", tmp_path / "ours.xml")
    assert status == FAILED and "geographic CRS" in err and "reproject the TIN to a projected CRS" in err
    assert not (tmp_path / "ours.xml").exists()

    before = tin.read_bytes()
    status, _, err = run_cli(capsys, "export", tin, "-o", tin.with_suffix(".xml"))
    assert status == OK, err
    status, _, err = run_cli(capsys, "export", tin, "-o", tin)
    assert status == FAILED and "would overwrite the input the TIN" in err and tin.read_bytes() == before


def test_a_failed_run_leaves_the_existing_file_as_it_was(capsys, tmp_path, foreign_tin):
    tin, _, _ = foreign_tin
    path = tmp_path / "tin.glb"
    path.write_bytes(b"the old file")

    status, _, _ = run_cli(capsys, "export", tin, "-o", path, "--base", "5")

    assert status == FAILED and path.read_bytes() == b"the old file"


def test_help_names_every_format(capsys):
    status, out, _ = run_cli(capsys, "export", "--help")
    assert status == OK
    for words in (".glb", ".obj", ".ply", ".stl", ".xml", "--z-factor", "--base", "--layer", "{none,elevation}"):
        assert words in out
