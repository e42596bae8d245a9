"""demsimplifier:exporttin through processing.run and qgis_process: every format read back by an
independent reader (trimesh for the 3D ones, the schema checks for LandXML), on a TIN written with
plain OGR as another tool would and on this plugin's own."""

import json
import struct

import numpy as np
import pytest
import trimesh
from landxml_checks import check_structure, read_surface
from osgeo import osr
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE
from tin_layers import UTM, foreign_tin_layer, utm_wkt, write_tin_layer

from dem_simplifier.core.exports.mesh import TERRAIN_RAMP, ExportMesh

ALGORITHM = "demsimplifier:exporttin"
SIXTEEN_BIT_VERTICES = 65535


@pytest.fixture(scope="module")
def foreign_tin(tmp_path_factory):
    """A UTM ε-TIN as another tool writes one: (GeoPackage, corners, each triangle's value)."""
    return foreign_tin_layer(tmp_path_factory.mktemp("foreign") / "tin.gpkg")


def expected_mesh(corners):
    return ExportMesh.from_corners(corners, utm_wkt())


def y_up(local):
    return np.stack([local[:, 0], local[:, 2], -local[:, 1]], axis=1)


def glb_document(path):
    data = path.read_bytes()
    (length,) = struct.unpack_from("<I", data, 12)
    return json.loads(data[20 : 20 + length])


def export(run, tin, path, feedback=None, **parameters):
    return run(ALGORITHM, {"INPUT": str(tin), "OUTPUT": str(path), **parameters}, feedback=feedback)


def test_parameters_and_outputs(provider):
    from qgis.core import QgsApplication

    from dem_simplifier.plugin.compat import PARAMETER_ADVANCED, PARAMETER_OPTIONAL

    algorithm = QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)
    assert {p.name(): p.type() for p in algorithm.parameterDefinitions()} == {
        "INPUT": "source",
        "Z_FACTOR": "number",
        "COLORS": "enum",
        "COLOR_FIELD": "field",
        "BASE": "boolean",
        "BASE_DEPTH": "number",
        "OUTPUT": "fileDestination",
    }
    assert {p.name() for p in algorithm.parameterDefinitions() if p.flags() & PARAMETER_OPTIONAL} == {"COLOR_FIELD"}
    assert {p.name() for p in algorithm.parameterDefinitions() if p.flags() & PARAMETER_ADVANCED} == {"BASE_DEPTH"}
    outputs = {o.name(): o.type() for o in algorithm.outputDefinitions()}
    assert outputs == {"OUTPUT": "outputFile", "VERTEX_COUNT": "outputNumber", "TRIANGLE_COUNT": "outputNumber"}
    for extension in (".glb", ".obj", ".ply", ".stl", ".xml"):
        assert f"*{extension}" in algorithm.parameterDefinition("OUTPUT").fileFilter()
    assert all(p.help() for p in algorithm.parameterDefinitions())
    for topic in ("Vertical exaggeration:", "Colour field:", "Closed base:", "VERTEX_COUNT", "LandXML"):
        assert topic in algorithm.shortHelpString()


def test_a_glb_of_a_foreign_tin_reads_back_with_its_crs_and_elevation_colours(run, tmp_path, foreign_tin):
    tin, corners, _ = foreign_tin
    path = tmp_path / "tin.glb"

    results = export(run, tin, path, COLORS=1, Z_FACTOR=2.0)

    mesh = expected_mesh(corners)
    assert results == {"OUTPUT": str(path), "VERTEX_COUNT": len(mesh.vertices), "TRIANGLE_COUNT": len(mesh.triangles)}
    (geometry,) = trimesh.load(path, process=False).geometry.values()
    np.testing.assert_array_equal(geometry.faces, mesh.triangles)
    np.testing.assert_allclose(geometry.vertices, y_up(mesh.exaggerated(2.0).local_frame()), atol=1e-3)  # float32
    colours = np.asarray(geometry.visual.vertex_attributes["color"])[:, :3]
    z = mesh.vertices[:, 2]
    assert tuple(colours[np.argmin(z)]) == TERRAIN_RAMP[0][1:] and tuple(colours[np.argmax(z)]) == TERRAIN_RAMP[-1][1:]
    extras = glb_document(path)["asset"]["extras"]
    assert extras["epsg"] == UTM and osr.SpatialReference(extras["crs_wkt"]).IsSame(osr.SpatialReference(utm_wkt()))


@pytest.mark.parametrize("extension", [".obj", ".ply", ".stl"])
def test_obj_ply_and_stl_read_back_with_the_same_vertices_and_triangles(run, tmp_path, foreign_tin, extension):
    tin, corners, _ = foreign_tin
    path = tmp_path / f"tin{extension}"

    results = export(run, tin, path)

    mesh = expected_mesh(corners)
    assert (results["VERTEX_COUNT"], results["TRIANGLE_COUNT"]) == (len(mesh.vertices), len(mesh.triangles))
    read = trimesh.load(path, process=False, maintain_order=True)
    local = mesh.local_frame()
    if extension == ".stl":  # a triangle soup of float32 corners
        np.testing.assert_allclose(read.vertices[read.faces], local[mesh.triangles], atol=2e-3)
    else:
        np.testing.assert_array_equal(read.faces, mesh.triangles)
        expected = y_up(local) if extension == ".obj" else local
        np.testing.assert_allclose(read.vertices, expected, atol=1e-4)  # OBJ: to 0.1 mm; PLY: float64


def test_a_landxml_surface_reads_back_exactly_in_the_layers_crs(run, tmp_path, foreign_tin):
    tin, corners, _ = foreign_tin
    path = tmp_path / "tin.xml"

    results = export(run, tin, path)

    check_structure(path)
    surface = read_surface(path)
    mesh = expected_mesh(corners)
    np.testing.assert_array_equal(surface["vertices"], mesh.vertices)
    np.testing.assert_array_equal(surface["triangles"], mesh.triangles)
    assert (results["VERTEX_COUNT"], results["TRIANGLE_COUNT"]) == (len(mesh.vertices), len(mesh.triangles))
    assert surface["crs"]["epsgCode"] == str(UTM) and surface["surface"]["name"] == "tin"


def test_a_closed_stl_base_makes_a_watertight_solid(run, tmp_path, foreign_tin):
    tin, corners, _ = foreign_tin
    path = tmp_path / "print.stl"

    export(run, tin, path, BASE=True, BASE_DEPTH=25.0)

    solid = trimesh.load(path)  # merged vertices: the solid's topology
    assert solid.is_watertight and solid.is_volume
    local = expected_mesh(corners).local_frame()
    assert solid.bounds[0][2] == pytest.approx(local[:, 2].min() - 25.0, abs=1e-3)


def test_ply_colours_follow_the_colour_field(run, tmp_path, foreign_tin):
    tin, corners, values = foreign_tin
    path = tmp_path / "field.ply"

    export(run, tin, path, COLORS=2, COLOR_FIELD="value")

    mesh = expected_mesh(corners)
    # A vertex takes the mean of its triangles' values: the vertex of the lowest mean gets the ramp's first colour.
    sums = np.bincount(mesh.triangles.ravel(), np.repeat(values, 3), len(mesh.vertices))
    means = sums / np.bincount(mesh.triangles.ravel(), minlength=len(mesh.vertices))
    colours = np.asarray(trimesh.load(path, process=False).visual.vertex_colors)[:, :3]
    assert tuple(colours[np.argmin(means)]) == TERRAIN_RAMP[0][1:]
    assert tuple(colours[np.argmax(means)]) == TERRAIN_RAMP[-1][1:]


def test_our_tin_to_glb_and_more_vertices_than_16_bit_indices_warn(run, tmp_path, recording_feedback):
    import processing

    tin = tmp_path / "ours.gpkg"
    processing.run(
        "demsimplifier:simplifydem",
        {"INPUT": str(FRONT_RANGE), "BAND": 1, "TOLERANCE": FRONT_RANGE_TOLERANCE, "OUTPUT": str(tin)},
    )
    results = export(run, tin, tmp_path / "ours.glb")
    assert results["TRIANGLE_COUNT"] > 0 and results["VERTEX_COUNT"] < SIXTEEN_BIT_VERTICES

    size = 257  # 66 049 vertices: one TIN feature of a grid's triangles
    x, y = np.meshgrid(np.arange(size) * 10.0 + 480000.0, np.arange(size) * 10.0 + 4400000.0)
    points = np.stack([x.ravel(), y.ravel(), np.hypot(x - x.mean(), y - y.mean()).ravel() / 10], axis=1)
    cell = (np.arange(size - 1)[:, None] * size + np.arange(size - 1)[None, :]).ravel()
    triangles = np.concatenate(
        [np.stack([cell, cell + 1, cell + size + 1], 1), np.stack([cell, cell + size + 1, cell + size], 1)]
    )
    big = write_tin_layer(tmp_path / "big.gpkg", points[triangles], geometry="TIN")

    results = export(run, big, tmp_path / "big.glb", feedback=recording_feedback)

    assert results["VERTEX_COUNT"] == size * size > SIXTEEN_BIT_VERTICES
    assert any("65" in warning and "16-bit" in warning for warning in recording_feedback.warnings), (
        recording_feedback.warnings
    )


def test_bad_inputs_are_refused_naming_the_fix(run, tmp_path, foreign_tin, provider):
    from qgis.core import QgsProcessingException

    tin, _, _ = foreign_tin
    squares = write_tin_layer(tmp_path / "squares.gpkg", [], geometry="squares")
    refusals = [
        (squares, "out.glb", {}, "holds no triangle: none of its 2 features or parts is a polygon of three corners"),
        (tin, "out.dxf", {}, r"\.dxf.*give it the extension \.glb"),
        (tin, "out.glb", {"BASE": True}, r"closed base \(BASE\) is for 3D printing, in \.stl; \.glb has none"),
        (tin, "out.obj", {"COLORS": 1}, r"\.obj has no vertex colours: set the vertex colours \(COLORS\) to none"),
        (tin, "out.ply", {"COLORS": 2}, r"no colour field \(COLOR_FIELD\) is chosen"),
        (tin, "out.glb", {"Z_FACTOR": 0}, r"Vertical exaggeration \(Z_FACTOR\): 0 is not greater than 0: set Z_FACTOR"),
    ]
    for layer, name, parameters, message in refusals:
        with pytest.raises(QgsProcessingException, match=message):
            export(run, layer, tmp_path / name, **parameters)
        assert not (tmp_path / name).exists()

    import processing

    geographic = tmp_path / "ours.gpkg"
    processing.run(
        "demsimplifier:simplifydem",
        {"INPUT": str(FRONT_RANGE), "BAND": 1, "TOLERANCE": 100.0, "OUTPUT": str(geographic)},
    )
    with pytest.raises(QgsProcessingException, match=r"geographic CRS .*reproject the TIN to a projected CRS"):
        export(run, geographic, tmp_path / "ours.xml")
    assert not (tmp_path / "ours.xml").exists()


def test_through_qgis_process(qgis_process, tmp_path, foreign_tin):
    tin, corners, _ = foreign_tin
    path = tmp_path / "tin.xml"

    completed = qgis_process(ALGORITHM, f"INPUT={tin}", f"OUTPUT={path}", "Z_FACTOR=1")

    assert completed.returncode == 0, completed.stderr
    results = json.loads(completed.stdout)["results"]
    mesh = expected_mesh(corners)
    assert (results["VERTEX_COUNT"], results["TRIANGLE_COUNT"]) == (len(mesh.vertices), len(mesh.triangles))
    check_structure(path)
    np.testing.assert_array_equal(read_surface(path)["vertices"], mesh.vertices)
