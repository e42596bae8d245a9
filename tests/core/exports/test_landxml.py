import xml.etree.ElementTree as ET

import numpy as np
import pytest
from landxml_checks import check_structure, read_surface
from osgeo import osr
from terrain import GEOTRANSFORM, fractal_terrain

from dem_simplifier.core.errors import InputError
from dem_simplifier.core.exports import WRITERS, write_mesh
from dem_simplifier.core.exports.landxml import breakline_chains, constrained_edges, write_landxml
from dem_simplifier.core.exports.mesh import ExportMesh
from dem_simplifier.core.outputs import OutputSet
from dem_simplifier.core.sampling import grid_from_array
from dem_simplifier.core.tin.grid_tin import simplify_grid

US_FOOT = 1200 / 3937


def wkt(epsg):
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(epsg)
    return srs.ExportToWkt()


@pytest.fixture(scope="module")
def mesh():
    """A real ε-TIN of a fractal terrain, in UTM metres."""
    tin = simplify_grid(grid_from_array(fractal_terrain(65, seed=5, relief=300.0), GEOTRANSFORM), 4.0)
    return ExportMesh(tin.vertices, tin.triangles, wkt(32613))


def test_the_file_follows_the_schema_and_reads_back_to_the_same_surface(tmp_path, mesh):
    path = tmp_path / "tin.xml"

    assert write_landxml(path, mesh, surface_name="Front Range") == []

    check_structure(path)
    surface = read_surface(path)
    # repr of each float64 reads back to the very same number, in the mesh's vertex order.
    np.testing.assert_array_equal(surface["vertices"], mesh.vertices)
    np.testing.assert_array_equal(surface["triangles"], mesh.triangles)
    assert surface["surface"]["name"] == "Front Range"
    assert surface["definition"]["surfType"] == "TIN"
    assert surface["units"] == (
        "Metric",
        {
            "linearUnit": "meter",
            "areaUnit": "squareMeter",
            "volumeUnit": "cubicMeter",
            "temperatureUnit": "celsius",
            "pressureUnit": "milliBars",
            "angularUnit": "decimal degrees",
            "directionUnit": "decimal degrees",
        },
    )
    assert surface["crs"]["epsgCode"] == "32613"
    written = osr.SpatialReference()
    written.ImportFromWkt(surface["crs"]["ogcWktCode"])
    assert written.IsSame(osr.SpatialReference(mesh.crs_wkt))


def test_points_are_northing_easting_elevation_and_faces_counter_clockwise_from_above(tmp_path):
    # Civil 3D writes its faces counter-clockwise seen from above (x east, y north).
    mesh = ExportMesh(
        [[500_000.0, 4_400_000.0, 10.0], [500_010.0, 4_400_000.0, 11.0], [500_000.0, 4_400_020.0, 12.0]],
        [[0, 2, 1]],
        wkt(32613),
    )
    path = tmp_path / "one.xml"
    write_landxml(path, mesh)

    namespace = {"l": "http://www.landxml.org/schema/LandXML-1.2"}
    definition = ET.parse(path).getroot().find("l:Surfaces/l:Surface/l:Definition", namespace)
    assert [point.text for point in definition.iterfind("l:Pnts/l:P", namespace)] == [
        "4400000.0 500000.0 10.0",
        "4400000.0 500010.0 11.0",
        "4400020.0 500000.0 12.0",
    ]
    assert [point.get("id") for point in definition.iterfind("l:Pnts/l:P", namespace)] == ["1", "2", "3"]
    (face,) = [
        [int(point_id) for point_id in face.text.split()] for face in definition.iterfind("l:Faces/l:F", namespace)
    ]
    # Given clockwise, the triangle is written counter-clockwise in easting, northing: a turn of 1 2 3.
    assert face in ([1, 2, 3], [2, 3, 1], [3, 1, 2])
    assert float(definition.get("area2DSurf")) == 100.0
    assert float(definition.get("elevMin")) == 10.0 and float(definition.get("elevMax")) == 12.0


def test_the_surface_areas_are_those_of_its_triangles(tmp_path, mesh):
    path = tmp_path / "tin.xml"
    write_landxml(path, mesh)

    corners = mesh.vertices[mesh.triangles]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    definition = read_surface(path)["definition"]
    # The grid TIN covers the DEM's extent: 64 × 64 cells of 30 m × 20 m between the cell centres.
    assert float(definition["area2DSurf"]) == pytest.approx(64 * 30 * 64 * 20, rel=1e-12)
    assert float(definition["area3DSurf"]) == pytest.approx(np.linalg.norm(cross, axis=1).sum() / 2, rel=1e-12)
    assert float(definition["area3DSurf"]) > float(definition["area2DSurf"])


def test_awkward_numbers_and_names_survive_exactly(tmp_path):
    vertices = [[0.1 + 0.2, 1e-7, -0.0], [1 / 3, 2.0**-30, 1e15 + 0.5], [5e-324, 7.0, 123456789.123456789]]
    mesh = ExportMesh(vertices, [[0, 1, 2]])
    path = tmp_path / "odd.xml"
    name = 'Pit & "peak" <v2>\n\tfinal'

    write_landxml(path, mesh, surface_name=name)

    check_structure(path)
    surface = read_surface(path)
    np.testing.assert_array_equal(surface["vertices"], mesh.vertices)
    assert surface["surface"]["name"] == name


def test_points_and_faces_written_block_by_block_number_on(tmp_path, mesh, monkeypatch):
    from dem_simplifier.core.exports import text_rows

    monkeypatch.setattr(text_rows, "BLOCK_ROWS", 7)  # many blocks, the last one short
    path = tmp_path / "blocks.xml"
    write_landxml(path, mesh)

    surface = read_surface(path)
    np.testing.assert_array_equal(surface["vertices"], mesh.vertices)
    np.testing.assert_array_equal(surface["triangles"], mesh.triangles)


@pytest.mark.parametrize(
    ("epsg", "linear_unit", "unit_metres"),
    [(2231, "USSurveyFoot", US_FOOT), (2277, "USSurveyFoot", US_FOOT), (3361, "foot", 0.3048)],
)
def test_a_crs_in_feet_is_imperial_with_elevations_in_its_unit(tmp_path, epsg, linear_unit, unit_metres):
    srs = osr.SpatialReference(wkt(epsg))
    assert srs.GetLinearUnits() == pytest.approx(unit_metres, rel=1e-9)
    xy = np.array([[3_000_000.0, 1_500_000.0], [3_000_100.0, 1_500_000.0], [3_000_000.0, 1_500_100.0]])
    z_metres = np.array([1600.0, 1610.0, 1625.5])
    mesh = ExportMesh(np.column_stack([xy, z_metres]), [[0, 1, 2]], srs.ExportToWkt(), z_metres=1.0)
    path = tmp_path / "feet.xml"

    write_landxml(path, mesh)

    check_structure(path)
    surface = read_surface(path)
    system, units = surface["units"]
    assert (system, units["linearUnit"], units["areaUnit"], units["volumeUnit"]) == (
        "Imperial",
        linear_unit,
        "squareFoot",
        "cubicFeet",
    )
    np.testing.assert_array_equal(surface["vertices"][:, :2], xy)
    # One linear unit for x, y and z: the metres of z become the CRS's feet.
    np.testing.assert_allclose(surface["vertices"][:, 2], z_metres / srs.GetLinearUnits(), rtol=1e-15)
    plan_square_feet = 100 * 100 / 2 * (srs.GetLinearUnits() / 0.3048) ** 2
    assert float(surface["definition"]["area2DSurf"]) == pytest.approx(plan_square_feet, rel=1e-12)
    assert surface["crs"]["epsgCode"] == str(epsg)


def test_without_a_crs_metres_are_assumed_and_no_coordinate_system_is_written(tmp_path):
    path = tmp_path / "local.xml"
    write_landxml(path, ExportMesh([[0.0, 0.0, 1.0], [1.0, 0.0, 2.0], [0.0, 1.0, 3.0]], [[0, 1, 2]]))

    check_structure(path)
    surface = read_surface(path)
    assert surface["crs"] is None
    assert surface["units"][1]["linearUnit"] == "meter"


def test_a_geographic_crs_is_refused_before_anything_is_written(tmp_path):
    path = tmp_path / "degrees.xml"
    mesh = ExportMesh(
        [[-105.0, 40.0, 1600.0], [-104.99, 40.0, 1610.0], [-105.0, 40.01, 1620.0]], [[0, 1, 2]], wkt(4326)
    )

    with pytest.raises(InputError, match="geographic CRS .*WGS 84.*reproject the TIN to a projected CRS"):
        write_landxml(path, mesh)
    assert list(tmp_path.iterdir()) == []


def test_a_linear_unit_landxml_does_not_name_is_refused(tmp_path):
    srs = osr.SpatialReference(wkt(2314))  # Trinidad 1903 / Trinidad Grid, in Clarke's feet
    mesh = ExportMesh([[0.0, 0.0, 1.0], [1.0, 0.0, 2.0], [0.0, 1.0, 3.0]], [[0, 1, 2]], srs.ExportToWkt())

    with pytest.raises(InputError, match=r"linear unit .*LandXML does not name: reproject .* metres or feet"):
        write_landxml(tmp_path / "clarke.xml", mesh)


def test_an_exaggerated_surface_says_so(tmp_path, mesh):
    path = tmp_path / "tall.xml"

    notes = write_landxml(path, mesh, z_factor=3.0)

    assert len(notes) == 1 and "exaggerated 3 times" in notes[0]
    lowest = mesh.vertices[:, 2].min()
    np.testing.assert_allclose(read_surface(path)["vertices"][:, 2], lowest + 3 * (mesh.vertices[:, 2] - lowest))


def test_write_mesh_writes_landxml_by_its_extension_staged_with_the_run(tmp_path, mesh):
    assert WRITERS[".xml"] is write_landxml
    path = tmp_path / "staged.xml"

    with pytest.raises(RuntimeError, match="the run failed"), OutputSet() as outputs:
        write_mesh(path, mesh, outputs=outputs)
        assert not path.exists()  # staged beside its destination, not yet in place
        raise RuntimeError("the run failed")
    assert list(tmp_path.iterdir()) == []

    with OutputSet() as outputs:
        write_mesh(path, mesh, outputs=outputs)
    np.testing.assert_array_equal(read_surface(path)["vertices"], mesh.vertices)


def test_the_structure_check_fails_on_what_the_schema_forbids(tmp_path, mesh):
    # The check is real: a file with its Faces before its Pnts, or without Units, fails it.
    path = tmp_path / "tin.xml"
    write_landxml(path, mesh)
    text = path.read_text(encoding="utf-8")
    head, rest = text.split("    <Pnts>\n")
    points, tail = rest.split("    </Pnts>\n")
    faces, end = tail.split("   </Definition>\n")
    swapped = tmp_path / "swapped.xml"
    swapped.write_text(
        head + faces + "    <Pnts>\n" + points + "    </Pnts>\n   </Definition>\n" + end, encoding="utf-8"
    )
    with pytest.raises(AssertionError, match="Definition"):
        check_structure(swapped)

    unitless = tmp_path / "unitless.xml"
    unitless.write_text(text.replace(text[text.index(" <Units>") : text.index("</Units>\n") + 9], ""), encoding="utf-8")
    with pytest.raises(AssertionError, match="Units"):
        check_structure(unitless)


def lattice_mesh(size=6):
    """A size × size lattice of unit squares' corners (vertex i * size + j at x = j, y = i),
    each square cut into two triangles, in UTM metres."""
    j, i = np.meshgrid(np.arange(size), np.arange(size))
    vertices = np.column_stack([500_000.0 + j.ravel(), 4_400_000.0 + i.ravel(), 0.5 * (i + j).ravel()])
    corner = (np.arange(size - 1)[:, None] * size + np.arange(size - 1)[None, :]).ravel()
    triangles = np.concatenate(
        [
            np.column_stack([corner, corner + 1, corner + size + 1]),
            np.column_stack([corner, corner + size + 1, corner + size]),
        ]
    )
    return ExportMesh(vertices, triangles, wkt(32613))


def at(i, j, size=6):
    return i * size + j


# A path through a junction, a branch from it, and a closed loop around one square: the constrained
# edges of a TIN with two crossing breaklines and a lake.
PATH = [at(1, 0), at(1, 1), at(1, 2), at(1, 3)]
BRANCH = [at(1, 2), at(2, 2), at(3, 2)]
LOOP = [at(3, 4), at(3, 5), at(4, 5), at(4, 4), at(3, 4)]


def test_breakline_chains_join_edges_into_polylines_between_ends_and_junctions():
    mesh = lattice_mesh()
    pairs = [pair for line in (PATH, BRANCH, LOOP) for pair in zip(line[:-1], line[1:])]
    ends = mesh.vertices[np.array(pairs)]
    # Each edge given twice, in both directions, as both of its triangles record it.
    edges = np.concatenate([ends, ends[:, ::-1]])

    chains = [chain.tolist() for chain in breakline_chains(mesh, edges)]

    # From the junction at (1, 2): two chains along the path and one up the branch; then the loop.
    assert len(chains) == 4
    opened = sorted(chain if chain[0] == at(1, 2) else chain[::-1] for chain in chains[:3])
    assert opened == sorted([[at(1, 2), at(1, 1), at(1, 0)], [at(1, 2), at(1, 3)], BRANCH])
    loop = chains[3]
    assert loop[0] == loop[-1] and len(loop) == 5
    assert {tuple(sorted(pair)) for pair in zip(loop[:-1], loop[1:])} == {
        tuple(sorted(pair)) for pair in zip(LOOP[:-1], LOOP[1:])
    }


def test_constrained_edges_read_each_triangles_bits_from_corner_to_corner():
    corners = np.array(
        [
            [[0.0, 0.0, 1.0], [1.0, 0.0, 2.0], [0.0, 1.0, 3.0]],
            [[1.0, 0.0, 2.0], [1.0, 1.0, 4.0], [0.0, 1.0, 3.0]],
            [[5.0, 5.0, 5.0], [6.0, 5.0, 5.0], [5.0, 6.0, 5.0]],
        ]
    )
    edges = constrained_edges(corners, np.array([1 | 4, 2, np.nan]))

    ends = {tuple(map(tuple, edge)) for edge in edges.tolist()}
    assert ends == {
        ((0.0, 0.0, 1.0), (1.0, 0.0, 2.0)),  # bit 0: corner 1 -> 2
        ((0.0, 1.0, 3.0), (0.0, 0.0, 1.0)),  # bit 2: corner 3 -> 1
        ((1.0, 1.0, 4.0), (0.0, 1.0, 3.0)),  # bit 1: corner 2 -> 3; a NULL field has none
    }


def test_breaklines_follow_the_schema_and_read_back_along_the_surfaces_points(tmp_path):
    mesh = lattice_mesh()
    pairs = [pair for line in (PATH, BRANCH, LOOP) for pair in zip(line[:-1], line[1:])]
    chains = breakline_chains(mesh, mesh.vertices[np.array(pairs)])
    path = tmp_path / "breaklines.xml"

    write_landxml(path, mesh, breaklines=chains)

    check_structure(path)
    surface = read_surface(path)
    np.testing.assert_array_equal(surface["vertices"], mesh.vertices)
    assert [attributes for attributes, _ in surface["breaklines"]] == [{"brkType": "standard"}] * len(chains)
    for chain, (_, points) in zip(chains, surface["breaklines"]):
        np.testing.assert_array_equal(points, mesh.vertices[chain])
    root = ET.parse(path).getroot()
    namespace = {"l": "http://www.landxml.org/schema/LandXML-1.2"}
    assert [child.tag.rpartition("}")[2] for child in root.find("l:Surfaces/l:Surface", namespace)] == [
        "SourceData",
        "Definition",
    ]


def test_breaklines_take_the_surfaces_units_and_exaggeration(tmp_path):
    srs = osr.SpatialReference(wkt(2231))  # US survey feet; the elevations given in metres
    vertices = [
        [3_000_000.0, 1_500_000.0, 1600.0],
        [3_000_100.0, 1_500_000.0, 1610.0],
        [3_000_000.0, 1_500_100.0, 1625.5],
    ]
    mesh = ExportMesh(vertices, [[0, 1, 2]], srs.ExportToWkt(), z_metres=1.0)
    path = tmp_path / "feet.xml"

    write_landxml(path, mesh, z_factor=2.0, breaklines=[np.array([0, 1, 2, 0])])

    check_structure(path)
    surface = read_surface(path)
    ((_, points),) = surface["breaklines"]
    np.testing.assert_array_equal(points, surface["vertices"][[0, 1, 2, 0]])
    assert points[1, 2] != 1610.0  # in feet, and exaggerated, as the points are


def test_a_breakline_point_that_is_no_vertex_is_refused(mesh):
    stray = np.array([[mesh.vertices[0], mesh.vertices[0] + [0.5, 0.0, 0.0]]])

    with pytest.raises(InputError, match=r"breakline point .* is no vertex of the TIN"):
        breakline_chains(mesh, stray)


def test_the_structure_check_fails_on_a_breakline_the_schema_forbids(tmp_path, mesh):
    path = tmp_path / "tin.xml"
    write_landxml(path, mesh, breaklines=[np.array([0, 1])])
    text = path.read_text(encoding="utf-8")
    for broken, problem in (
        (text.replace('brkType="standard"', 'brkType="hard"'), "brkType"),
        (text.replace("<PntList3D>", "<PntList3D>1.0 "), "not whole points"),
        (text.replace("   <SourceData>", "   <Definition/><SourceData>", 1), "Surface"),
    ):
        broken_path = tmp_path / "broken.xml"
        broken_path.write_text(broken, encoding="utf-8")
        with pytest.raises(AssertionError, match=problem):
            check_structure(broken_path)


def test_constrained_edges_turn_a_clockwise_triangle_back_from_its_first_corner():
    # As a Shapefile writes the counter-clockwise v1 v2 v3: v1 v3 v2, the same first corner.
    v1, v2, v3 = [0.0, 0.0, 1.0], [1.0, 0.0, 2.0], [0.0, 1.0, 3.0]
    ccw, cw = np.array([[v1, v2, v3]]), np.array([[v1, v3, v2]])

    for mask in (1, 2, 4, 7):
        np.testing.assert_array_equal(constrained_edges(cw, [mask]), constrained_edges(ccw, [mask]))
    ((start, end),) = constrained_edges(cw, [2])  # v2 -> v3
    assert (start.tolist(), end.tolist()) == (v2, v3)
