"""demsimplifier:simplifydem with breaklines, flat areas and a boundary: the layers read into the
core's constraints (memory and GeoPackage layers, another CRS, with and without Z, multi-part,
features without geometry, refusals naming the feature), the runs through processing.run and
qgis_process, the TIN layer's constraint field, and the LandXML export of its breaklines."""

import json
import re

import numpy as np
import pytest
from gpkg_checks import TIN_FIELDS, default_styles, flagged_edges, read_tin, shipped_style
from osgeo import gdal, ogr, osr
from terrain import fractal_terrain

from dem_simplifier.core.sampling import grid_positions
from dem_simplifier.core.styles import CONSTRAINED_TIN_STYLE, TIN_STYLE

ALGORITHM = "demsimplifier:simplifydem"
UTM = 32613
# A 65 × 65 DEM of 30 m cells in UTM zone 13N, its north-west corner at (500 000, 4 400 000).
GEOTRANSFORM = (500_000.0, 30.0, 0.0, 4_400_000.0, 0.0, -30.0)
SIZE = 65
TOLERANCE = 5.0


def world(col, row):
    """World x, y of grid coordinates (the centre of cell (row, col) at (col, row))."""
    return GEOTRANSFORM[0] + (col + 0.5) * GEOTRANSFORM[1], GEOTRANSFORM[3] + (row + 0.5) * GEOTRANSFORM[5]


def wkt_points(points):
    return ", ".join(" ".join(f"{value:.17g}" for value in point) for point in points)


def ring(points):
    return f"({wkt_points([*points, points[0]])})"


def square(col0, row0, col1, row1):
    """The ring of world points of a rectangle between grid coordinates."""
    return [world(col0, row0), world(col1, row0), world(col1, row1), world(col0, row1)]


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    """A fractal DEM in UTM, as a GeoTIFF."""
    path = tmp_path_factory.mktemp("dem") / "dem.tif"
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(UTM)
    dataset = gdal.GetDriverByName("GTiff").Create(str(path), SIZE, SIZE, 1, gdal.GDT_Float32)
    dataset.SetGeoTransform(GEOTRANSFORM)
    dataset.SetProjection(srs.ExportToWkt())
    dataset.GetRasterBand(1).WriteArray(fractal_terrain(SIZE, seed=3, relief=300.0) + 1500.0)
    dataset = None
    return path


@pytest.fixture
def dem_layer(qgis_app, dem):
    from qgis.core import QgsRasterLayer

    layer = QgsRasterLayer(str(dem), "dem", "gdal")
    assert layer.isValid()
    return layer


def memory_layer(geometry, wkts, epsg=UTM, fields=(), values=None):
    """A memory layer of ``geometry`` ("LineStringZ", "MultiPolygon"…) with one feature per WKT
    (None: a feature without geometry; a list: a line through its (col, row, z) points) and the
    numeric ``fields``, ``values`` a row per feature."""
    from qgis.core import QgsFeature, QgsGeometry, QgsLineString, QgsPoint, QgsVectorLayer

    fields_uri = "".join(f"&field={name}:double" for name in fields)
    layer = QgsVectorLayer(f"{geometry}?crs=EPSG:{epsg}{fields_uri}", "constraints", "memory")
    assert layer.isValid()
    features = []
    for index, wkt in enumerate(wkts):
        feature = QgsFeature(layer.fields())
        if isinstance(wkt, list):  # a line's (col, row, z) points
            feature.setGeometry(QgsGeometry(QgsLineString([QgsPoint(*world(c, r), z) for c, r, z in wkt])))
        elif wkt is not None:
            feature.setGeometry(QgsGeometry.fromWkt(wkt))
        if values is not None:
            feature.setAttributes(list(values[index]))
        features.append(feature)
    assert layer.dataProvider().addFeatures(features)[0]
    return layer


def geopackage_layer(path, geometry, wkts, epsg=UTM, fields=(), values=None):
    """The same layer written with plain OGR to the GeoPackage ``path``, as another tool writes one;
    returns its path (feature ids from 1)."""
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(epsg)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    kinds = {
        "LineStringZ": ogr.wkbLineString25D,
        "LineString": ogr.wkbLineString,
        "MultiLineStringZ": ogr.wkbMultiLineString25D,
        "Polygon": ogr.wkbPolygon,
        "MultiPolygon": ogr.wkbMultiPolygon,
    }
    layer = dataset.CreateLayer("constraints", srs, kinds[geometry])
    for name in fields:
        layer.CreateField(ogr.FieldDefn(name, ogr.OFTReal))
    for index, wkt in enumerate(wkts):
        feature = ogr.Feature(layer.GetLayerDefn())
        if wkt is not None:
            feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        for name, value in zip(fields, values[index] if values is not None else ()):
            if value is not None:
                feature[name] = value
        layer.CreateFeature(feature)
    dataset = None
    return path


def reader(dem_layer, recording_feedback):
    from qgis.core import QgsProject

    from dem_simplifier.plugin.constraint_layers import ConstraintReader

    return ConstraintReader(dem_layer.crs(), GEOTRANSFORM, QgsProject.instance().transformContext(), recording_feedback)


# Grid coordinates of a breakline across the DEM, between cell centres, and its Z.
LINE = np.array([[3.25, 4.5], [20.0, 30.75], [61.5, 40.0]])
LINE_Z = np.array([1610.0, 1655.5, 1702.25])


def line_wkt(points=LINE, z=None):
    xy = [world(col, row) for col, row in points]
    if z is None:
        return f"LINESTRING ({wkt_points(xy)})"
    return f"LINESTRING Z ({wkt_points([(*p, h) for p, h in zip(xy, z)])})"


def test_parameters_and_their_defaults(provider):
    from qgis.core import QgsApplication

    from dem_simplifier.core.dem_options import BREAKLINE_TYPE
    from dem_simplifier.plugin.compat import PARAMETER_ADVANCED, PARAMETER_OPTIONAL

    algorithm = QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)
    kinds = {name: algorithm.parameterDefinition(name).type() for name in ("BREAKLINES", "FLAT_AREAS", "BOUNDARY")}
    assert kinds == {"BREAKLINES": "source", "FLAT_AREAS": "source", "BOUNDARY": "source"}
    for name in ("BREAKLINES", "BREAKLINE_TYPE", "FLAT_AREAS", "FLAT_Z_FIELD", "BOUNDARY"):
        definition = algorithm.parameterDefinition(name)
        assert definition.help(), f"{name} has no help"
    # All optional, so that models saved before them stay valid.
    for name in ("BREAKLINES", "BREAKLINE_TYPE", "FLAT_AREAS", "FLAT_Z_FIELD", "BOUNDARY"):
        assert algorithm.parameterDefinition(name).flags() & PARAMETER_OPTIONAL
    kind = algorithm.parameterDefinition("BREAKLINE_TYPE")
    assert kind.flags() & PARAMETER_ADVANCED
    assert kind.options() == [label for _, label in BREAKLINE_TYPE] and kind.options()[kind.defaultValue()].startswith(
        "Hard"
    )
    assert algorithm.parameterDefinition("FLAT_Z_FIELD").parentLayerParameterName() == "FLAT_AREAS"


@pytest.mark.parametrize("kind", ["memory", "geopackage"])
def test_a_breakline_with_z_keeps_its_vertices_and_z_in_grid_coordinates(dem_layer, recording_feedback, tmp_path, kind):
    from qgis.core import QgsVectorLayer

    wkts = [line_wkt(z=LINE_Z), line_wkt(LINE[::-1] + 0.5, LINE_Z[::-1])]
    if kind == "memory":
        layer = memory_layer("LineStringZ", wkts)
    else:
        layer = QgsVectorLayer(str(geopackage_layer(tmp_path / "lines.gpkg", "LineStringZ", wkts)), "lines", "ogr")
    ids = [feature.id() for feature in layer.getFeatures()]

    lines = reader(dem_layer, recording_feedback).breaklines("BREAKLINES", layer, hard=True)

    assert [line.feature_id for line in lines] == ids
    np.testing.assert_allclose(np.column_stack([lines[0].cols, lines[0].rows]), LINE, atol=1e-9)
    np.testing.assert_allclose(np.column_stack([lines[1].cols, lines[1].rows]), LINE[::-1] + 0.5, atol=1e-9)
    np.testing.assert_array_equal(lines[0].z, LINE_Z)
    assert all(line.hard for line in lines)
    assert not any("Reprojected" in line for line in recording_feedback.infos)


def test_a_line_without_z_takes_the_dems_and_soft_lines_are_soft(dem_layer, recording_feedback):
    layer = memory_layer("LineString", [line_wkt()])

    (line,) = reader(dem_layer, recording_feedback).breaklines("BREAKLINES", layer, hard=False)

    assert line.z is None and not line.hard


def test_a_line_in_another_crs_is_reprojected_to_the_dems_and_says_so(dem_layer, recording_feedback):
    # The same line in geographic WGS 84 (its x, y by GDAL's own transform, not QGIS's).
    to_wgs84 = osr.CoordinateTransformation(utm_srs(), wgs84_srs())
    xy = [world(col, row) for col, row in LINE]
    lonlat = [to_wgs84.TransformPoint(x, y)[:2] for x, y in xy]
    layer = memory_layer(
        "LineStringZ", [f"LINESTRING Z ({wkt_points([(*p, h) for p, h in zip(lonlat, LINE_Z)])})"], 4326
    )

    (line,) = reader(dem_layer, recording_feedback).breaklines("BREAKLINES", layer, hard=True)

    # Within a millionth of a cell of where the UTM line stands; the Z is left as it is.
    np.testing.assert_allclose(np.column_stack([line.cols, line.rows]), LINE, atol=1e-6)
    np.testing.assert_array_equal(line.z, LINE_Z)
    assert "Reprojected BREAKLINES from EPSG:4326 to EPSG:32613." in recording_feedback.infos


def utm_srs():
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(UTM)
    srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    return srs


def wgs84_srs():
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(4326)
    srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    return srs


def test_multi_part_features_give_one_constraint_a_part_with_the_features_id(dem_layer, recording_feedback):
    lines = memory_layer(
        "MultiLineStringZ",
        [
            f"MULTILINESTRING Z (({wkt_points([(*world(1, 1), 1.0), (*world(9, 9), 2.0)])}), "
            f"({wkt_points([(*world(20, 1), 3.0), (*world(30, 2), 4.0), (*world(40, 9), 5.0)])}))"
        ],
    )
    lake = [ring(square(5, 5, 20, 15)), ring(square(8, 8, 10, 10))]  # with an island
    pond = [ring(square(40, 40, 50, 50))]
    areas = memory_layer("MultiPolygon", [f"MULTIPOLYGON (({', '.join(lake)}), ({', '.join(pond)}))"])
    read = reader(dem_layer, recording_feedback)

    parts = read.breaklines("BREAKLINES", lines, hard=True)
    flats = read.flat_areas("FLAT_AREAS", areas)
    boundary = read.boundary("BOUNDARY", areas)

    (fid,) = [feature.id() for feature in lines.getFeatures()]
    assert [(part.feature_id, len(part.cols)) for part in parts] == [(fid, 2), (fid, 3)]
    np.testing.assert_array_equal(parts[1].z, [3.0, 4.0, 5.0])
    (area_fid,) = [feature.id() for feature in areas.getFeatures()]
    assert [flat.feature_id for flat in flats] == [area_fid, area_fid] and all(flat.z is None for flat in flats)
    assert [len(flat.rings) for flat in flats] == [2, 1]
    # Open rings in grid coordinates, the exterior first, then the hole.
    exterior, hole = flats[0].rings
    np.testing.assert_allclose(np.column_stack(exterior), [(5, 5), (20, 5), (20, 15), (5, 15)], atol=1e-9)
    np.testing.assert_allclose(np.column_stack(hole), [(8, 8), (10, 8), (10, 10), (8, 10)], atol=1e-9)
    assert [part.feature_id for part in boundary] == [area_fid, area_fid]
    assert [len(part.rings) for part in boundary] == [2, 1]


def test_flat_area_elevations_come_from_the_field_null_for_the_lowest_dem_value(
    dem_layer, recording_feedback, tmp_path
):
    from qgis.core import QgsVectorLayer

    wkts = [f"POLYGON ({ring(square(5, 5, 15, 15))})", f"POLYGON ({ring(square(30, 30, 40, 40))})"]
    path = geopackage_layer(tmp_path / "lakes.gpkg", "Polygon", wkts, fields=("level",), values=[(1520.5,), (None,)])
    layer = QgsVectorLayer(str(path), "lakes", "ogr")

    flats = reader(dem_layer, recording_feedback).flat_areas("FLAT_AREAS", layer, "level")

    assert [(flat.feature_id, flat.z) for flat in flats] == [(1, 1520.5), (2, None)]


def test_features_without_geometry_are_left_out_with_a_warning(dem_layer, recording_feedback):
    layer = memory_layer("LineString", [line_wkt(), None, "LINESTRING EMPTY"])
    ids = [feature.id() for feature in layer.getFeatures()]

    lines = reader(dem_layer, recording_feedback).breaklines("BREAKLINES", layer, hard=True)

    assert [line.feature_id for line in lines] == ids[:1]
    (warning,) = recording_feedback.warnings
    assert f"BREAKLINES: 2 feature(s) without geometry left out (feature ids {ids[1]}, {ids[2]})" in warning


def test_the_grid_coordinates_are_the_cores(dem_layer, recording_feedback):
    # The world -> grid conversion is the core's own: cell centres at whole (col, row).
    x, y = world(7.0, 11.0)
    assert grid_positions(GEOTRANSFORM, x, y) == (7.0, 11.0)
    layer = memory_layer("LineString", [f"LINESTRING ({x} {y}, {x + 30.0} {y - 60.0})"])

    (line,) = reader(dem_layer, recording_feedback).breaklines("BREAKLINES", layer, hard=True)

    assert line.cols.tolist() == [7.0, 8.0] and line.rows.tolist() == [11.0, 13.0]


def simplify(run, dem, output, feedback=None, **parameters):
    return run(
        ALGORITHM,
        {"INPUT": str(dem), "BAND": 1, "TOLERANCE": TOLERANCE, "OUTPUT": str(output), **parameters},
        feedback=feedback,
    )


@pytest.mark.parametrize(
    ("parameter", "geometry", "wkt", "problem"),
    [
        # A bow tie: its outline crosses itself.
        (
            "FLAT_AREAS",
            "Polygon",
            f"POLYGON (({wkt_points([world(5, 5), world(15, 15), world(15, 5), world(5, 15), world(5, 5)])}))",
            "is not a valid polygon (Self-intersection",
        ),
        (
            "BOUNDARY",
            "Polygon",
            f"POLYGON (({wkt_points([world(5, 5), world(15, 15), world(15, 5), world(5, 15), world(5, 5)])}))",
            "is not a valid polygon (Self-intersection",
        ),
        # WKT has no NaN: the line is made of its points.
        (
            "BREAKLINES",
            "LineStringZ",
            [(1, 1, 10.0), (5, 5, float("nan")), (9, 1, 12.0)],
            "has no Z at its vertex 2 of 3",
        ),
    ],
)
def test_a_bad_feature_is_refused_naming_its_id(run, dem, tmp_path, parameter, geometry, wkt, problem):
    from qgis.core import QgsProcessingException

    layer = memory_layer(geometry, [line_wkt() if parameter == "BREAKLINES" else None, wkt])
    bad_id = [feature.id() for feature in layer.getFeatures()][1]
    output = tmp_path / "tin.gpkg"

    with pytest.raises(QgsProcessingException, match=rf"[Ff]eature {bad_id} of {parameter} {re.escape(problem)}"):
        simplify(run, dem, output, **{parameter: layer})
    assert not output.exists()


def lattice_tin_layer(path, size=6):
    """A GeoPackage TIN of a size × size lattice (two triangles a square, UTM) whose constraint
    field marks its hull's edges, as a run with a boundary marks them; returns the hull's corners
    in order around it."""
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(UTM)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    layer = dataset.CreateLayer("tin", srs, ogr.wkbPolygon25D)
    layer.CreateField(ogr.FieldDefn("constraint", ogr.OFTInteger))

    def corner(i, j):
        return (*world(j, i), 1500.0 + i + 2 * j)

    def on_hull(a, b):
        return (a[0] == b[0] and a[0] in (0, size - 1)) or (a[1] == b[1] and a[1] in (0, size - 1))

    for i in range(size - 1):
        for j in range(size - 1):
            # Counter-clockwise on the map (rows go south), as a TIN layer's triangles are.
            for triangle in (((i, j), (i + 1, j + 1), (i, j + 1)), ((i, j), (i + 1, j), (i + 1, j + 1))):
                feature = ogr.Feature(layer.GetLayerDefn())
                points = [corner(*cell) for cell in triangle]
                feature.SetGeometry(ogr.CreateGeometryFromWkt(f"POLYGON Z ({ring(points)})"))
                feature["constraint"] = sum(1 << k for k in range(3) if on_hull(triangle[k], triangle[(k + 1) % 3]))
                layer.CreateFeature(feature)
    dataset = None
    around = [(0, j) for j in range(size)] + [(i, size - 1) for i in range(1, size)]
    around += [(size - 1, j) for j in range(size - 2, -1, -1)] + [(i, 0) for i in range(size - 2, 0, -1)]
    return np.array([corner(*cell) for cell in around])


def test_exporttin_writes_the_constrained_edges_as_landxml_breaklines(run, tmp_path, recording_feedback):
    from landxml_checks import check_structure, read_surface

    hull = lattice_tin_layer(tmp_path / "tin.gpkg")
    path = tmp_path / "tin.xml"

    run("demsimplifier:exporttin", {"INPUT": str(tmp_path / "tin.gpkg"), "OUTPUT": str(path)}, recording_feedback)

    check_structure(path)
    ((attributes, points),) = read_surface(path)["breaklines"]
    assert attributes == {"brkType": "standard"}
    # One closed polyline once around the hull, in its order (either way round, from any corner).
    assert (points[0] == points[-1]).all() and len(points) == len(hull) + 1
    start = int(np.flatnonzero((hull == points[0]).all(axis=1))[0])
    forward = np.roll(hull, -start, axis=0)
    backward = np.roll(hull[::-1], -(len(hull) - 1 - start), axis=0)
    assert any(np.array_equal(points[:-1], way) for way in (forward, backward))
    assert "1 breaklines written, joined from the edges the constraint field marks." in recording_feedback.infos


# The constraints of the runs, in grid coordinates: a river across the DEM, a lake with an island
# away from it, and a boundary with a hole.
RIVER = LINE
LAKE = (square(38, 6, 56, 18), square(44, 10, 47, 13))
LAKE_LEVEL = 1500.0
BOUNDARY_RINGS = (square(1.5, 1.5, 62.5, 60.25), square(10, 44, 22, 56))


def constraint_layers(folder):
    """The river (in WGS 84, without Z), the lake (with its level in a field) and the boundary as
    GeoPackages written by plain OGR: their paths."""
    to_wgs84 = osr.CoordinateTransformation(utm_srs(), wgs84_srs())
    river = [to_wgs84.TransformPoint(*world(col, row))[:2] for col, row in RIVER]
    return {
        "BREAKLINES": geopackage_layer(
            folder / "river.gpkg", "LineString", [f"LINESTRING ({wkt_points(river)})"], epsg=4326
        ),
        "FLAT_AREAS": geopackage_layer(
            folder / "lake.gpkg",
            "Polygon",
            [f"POLYGON ({', '.join(ring(r) for r in LAKE)})"],
            fields=("level",),
            values=[(LAKE_LEVEL,)],
        ),
        "BOUNDARY": geopackage_layer(
            folder / "boundary.gpkg", "Polygon", [f"POLYGON ({', '.join(ring(r) for r in BOUNDARY_RINGS)})"]
        ),
    }


@pytest.fixture(scope="module")
def constrained_run(provider, dem, tmp_path_factory):
    """A run with the river, the lake and the boundary, and the same run without them: the
    results, the TIN read back (corners and rows) and the log, of each."""
    import processing
    from qgis.core import QgsProcessingContext, QgsProcessingFeedback, QgsProject

    class Recording(QgsProcessingFeedback):
        def __init__(self):
            super().__init__()
            self.infos = []

        def pushInfo(self, info):
            self.infos.append(info)

    folder = tmp_path_factory.mktemp("constrained")
    runs = {}
    for name, layers in (("constrained", constraint_layers(folder)), ("plain", {})):
        context = QgsProcessingContext()
        context.setProject(QgsProject.instance())
        feedback = Recording()
        parameters = {"INPUT": str(dem), "BAND": 1, "TOLERANCE": TOLERANCE, "OUTPUT": str(folder / f"{name}.gpkg")}
        parameters.update({key: str(path) for key, path in layers.items()})
        if layers:
            parameters["FLAT_Z_FIELD"] = "level"
        results = processing.run(ALGORITHM, parameters, feedback=feedback, context=context)
        corners, rows = read_tin(folder / f"{name}.gpkg")
        runs[name] = results, corners, rows, feedback.infos
        context.temporaryLayerStore().removeAllMapLayers()
    return runs


def mesh_of(corners):
    """Shared vertices and triangles of triangle corners (equal corners are one vertex)."""
    vertices, inverse = np.unique(corners.reshape(-1, 3), axis=0, return_inverse=True)
    return vertices, inverse.reshape(-1, 3)


def test_a_constrained_run_honours_the_river_the_lake_and_the_boundary(constrained_run, dem):
    from constraint_checks import assert_boundary_followed, assert_breaklines_honoured, assert_flat, counted_error

    from dem_simplifier.core.sampling import read_dem

    grid = read_dem(dem)
    results, corners, _, infos = constrained_run["constrained"]
    _, plain_corners, _, _ = constrained_run["plain"]
    vertices, triangles = mesh_of(corners)
    river = np.array([world(col, row) for col, row in RIVER])
    lake = tuple(np.array(r) for r in LAKE)
    boundary = (tuple(np.array(r) for r in BOUNDARY_RINGS),)

    assert "Reprojected BREAKLINES from EPSG:4326 to EPSG:32613." in infos
    assert any(info.startswith("Constraints: ") and "TIN edges lie on" in info for info in infos)
    assert_breaklines_honoured(GEOTRANSFORM, grid.shape, vertices, triangles, [river], within=boundary)
    assert_flat(GEOTRANSFORM, grid.z, grid.valid, vertices, triangles, lake, z=LAKE_LEVEL)
    assert_boundary_followed(GEOTRANSFORM, grid.shape, vertices, triangles, boundary, *mesh_of(plain_corners))
    error = counted_error(GEOTRANSFORM, grid.z, grid.valid, vertices, triangles, (lake,), boundary)
    assert error.n_uncovered == 0 and error.max_error <= TOLERANCE
    assert results["TRIANGLE_COUNT"] == len(corners) and results["MAX_ERROR"] <= TOLERANCE


def near_constraint(points, segments):
    """Whether each grid point (k, 2) is within 1/16 cell of one of the grid segments (s, 2, 2)."""
    a, b = segments[:, 0][None], segments[:, 1][None]
    p = points[:, None]
    t = np.clip(((p - a) * (b - a)).sum(-1) / ((b - a) ** 2).sum(-1), 0.0, 1.0)
    distance = np.linalg.norm(p - (a + t[..., None] * (b - a)), axis=-1)
    return (distance <= 1 / 16 + 1e-9).any(axis=1)


def test_the_tin_layer_marks_exactly_the_edges_on_the_constraints(constrained_run):
    _, corners, rows, _ = constrained_run["constrained"]
    _, _, plain_rows, _ = constrained_run["plain"]
    fields = ogr_fields(constrained_run, "constrained")

    # The field comes after the TIN's own, only in a run with constraints (as patch_id with Partition);
    # the layer opens with the style that draws them.
    assert fields == [*TIN_FIELDS, "constraint"]
    path = constrained_run["constrained"][0]["OUTPUT"].split("|")[0]
    assert default_styles(path) == {"constrained": shipped_style(CONSTRAINED_TIN_STYLE)}
    assert default_styles(constrained_run["plain"][0]["OUTPUT"].split("|")[0]) == {"plain": shipped_style(TIN_STYLE)}
    assert ogr_fields(constrained_run, "plain") == TIN_FIELDS and len(plain_rows[0]) == len(TIN_FIELDS)
    assert_marks_exactly_the_constraints(corners, rows)


def assert_marks_exactly_the_constraints(corners, rows):
    """The constraint field of the TIN read back (``corners``, ``rows``) marks the river, the
    lake's shore and the boundary, and nothing else."""
    edges = flagged_edges(corners, rows, "constraint")
    assert edges
    # Every marked edge lies along the river, the lake's shore or the boundary, both its ends and
    # its middle within the snap distance of one of their segments…
    rings = [np.array([*r, r[0]]) for r in (*LAKE, *BOUNDARY_RINGS)]
    grid_outlines = [RIVER] + [np.column_stack(grid_positions(GEOTRANSFORM, *r.T)) for r in rings]
    segments = np.concatenate([np.stack([o[:-1], o[1:]], axis=1) for o in grid_outlines])
    ends = np.array([[end[:2] for end in edge] for edge in edges])
    grid_ends = np.stack([np.column_stack(grid_positions(GEOTRANSFORM, *ends[:, k].T)) for k in (0, 1)], axis=1)
    for points in (grid_ends[:, 0], grid_ends[:, 1], grid_ends.mean(axis=1)):
        assert near_constraint(points, segments).all()
    # … and together they are as long as the constraints (all inside the boundary), each marked
    # edge's ends moved by the snap at most.
    marked_length = np.linalg.norm(grid_ends[:, 1] - grid_ends[:, 0], axis=1).sum()
    constraint_length = sum(np.linalg.norm(np.diff(o, axis=0), axis=1).sum() for o in grid_outlines)
    assert abs(marked_length - constraint_length) <= 2 / 16 * len(edges)
    # Both triangles of an inner edge mark it.
    marks = {}
    for triangle, row in zip(corners.tolist(), rows):
        for k in range(3):
            edge = tuple(sorted((tuple(triangle[k]), tuple(triangle[(k + 1) % 3]))))
            marks.setdefault(edge, []).append(bool(row["constraint"] & (1 << k)))
    assert all(len(set(flags)) == 1 for flags in marks.values())


def ogr_fields(constrained_run, name):
    return layer_fields(constrained_run[name][0]["OUTPUT"].split("|")[0])


def layer_fields(path):
    """The field names of the GeoPackage's first layer, as OGR reads them."""
    dataset = ogr.Open(str(path))  # held while its layer is read
    definition = dataset.GetLayer(0).GetLayerDefn()
    return [definition.GetFieldDefn(i).GetName() for i in range(definition.GetFieldCount())]


def test_the_landxml_export_of_a_constrained_tin_has_its_breaklines(run, constrained_run, tmp_path):
    from landxml_checks import breakline_edges, check_structure, read_surface

    results, corners, rows, _ = constrained_run["constrained"]
    path = tmp_path / "tin.xml"

    run("demsimplifier:exporttin", {"INPUT": results["OUTPUT"], "OUTPUT": str(path)})

    check_structure(path)
    assert breakline_edges(read_surface(path)) == flagged_edges(corners, rows, "constraint")


def test_constraints_on_a_dask_run_whose_scheduler_is_unreachable_fail_before_any_output(run, dem, tmp_path):
    from qgis.core import QgsProcessingException

    layer = memory_layer("LineString", [line_wkt()])
    output = tmp_path / "tin.gpkg"

    with pytest.raises(QgsProcessingException, match="leave the Dask scheduler empty"):
        simplify(run, dem, output, BREAKLINES=layer, TILE_SIZE=32, DASK_SCHEDULER="tcp://127.0.0.1:1")
    assert not output.exists()


@pytest.fixture(scope="module")
def tiled_constrained_run(provider, dem, tmp_path_factory):
    """The river, the lake and the boundary in a run tiled by TILE_SIZE=24, the same run without
    them and without tiles: their results and the folder holding tin.gpkg and plain.gpkg."""
    import processing

    folder = tmp_path_factory.mktemp("tiled_constrained")
    layers = constraint_layers(folder)
    plain = {"INPUT": str(dem), "BAND": 1, "TOLERANCE": TOLERANCE}
    constrained = {**plain, "FLAT_Z_FIELD": "level", "TILE_SIZE": 24, "WORKERS": 1}
    constrained.update({key: str(path) for key, path in layers.items()})
    results = processing.run(ALGORITHM, {**constrained, "OUTPUT": str(folder / "tin.gpkg")})
    return results, processing.run(ALGORITHM, {**plain, "OUTPUT": str(folder / "plain.gpkg")}), folder
    return results, plain, folder


def test_a_constrained_run_in_tiles_honours_the_river_the_lake_and_the_boundary(tiled_constrained_run, dem):
    from constraint_checks import assert_boundary_followed, assert_breaklines_honoured, assert_flat, counted_error
    from tile_checks import conformity_defects

    from dem_simplifier.core.sampling import read_dem

    grid = read_dem(dem)
    results, plain, tmp_path = tiled_constrained_run
    output = tmp_path / "tin.gpkg"

    vertices, triangles = mesh_of(read_tin(output)[0])
    cols, rows = grid_positions(GEOTRANSFORM, vertices[:, 0], vertices[:, 1])
    defects = conformity_defects(np.rint(16 * cols).astype(np.int64), np.rint(16 * rows).astype(np.int64), triangles)
    assert not any(defects.values()), defects
    river = np.array([world(col, row) for col, row in RIVER])
    lake = tuple(np.array(r) for r in LAKE)
    boundary = (tuple(np.array(r) for r in BOUNDARY_RINGS),)
    assert_breaklines_honoured(GEOTRANSFORM, grid.shape, vertices, triangles, [river], within=boundary)
    assert_flat(GEOTRANSFORM, grid.z, grid.valid, vertices, triangles, lake, z=LAKE_LEVEL)
    assert_boundary_followed(
        GEOTRANSFORM, grid.shape, vertices, triangles, boundary, *mesh_of(read_tin(tmp_path / "plain.gpkg")[0])
    )
    error = counted_error(GEOTRANSFORM, grid.z, grid.valid, vertices, triangles, (lake,), boundary)
    assert error.n_uncovered == 0 and error.max_error <= TOLERANCE
    assert results["TILE_COUNT"] == 9 and plain["TILE_COUNT"] == 1
    assert results["TRIANGLE_COUNT"] == len(triangles) and results["MAX_ERROR"] <= TOLERANCE


def test_a_constrained_run_in_tiles_marks_the_constraints_styles_them_and_exports_them(
    run, dem, tiled_constrained_run, tmp_path
):
    from landxml_checks import breakline_edges, check_structure, read_surface

    results, _, folder = tiled_constrained_run
    corners, rows = read_tin(folder / "tin.gpkg")

    # As a whole run's: the field after the TIN's own, marking the constraints, the layer opening
    # with the style that draws them, and the LandXML export's breaklines those edges.
    assert layer_fields(folder / "tin.gpkg") == [*TIN_FIELDS, "constraint"]
    assert default_styles(folder / "tin.gpkg") == {"tin": shipped_style(CONSTRAINED_TIN_STYLE)}
    assert_marks_exactly_the_constraints(corners, rows)
    path = tmp_path / "tin.xml"
    run("demsimplifier:exporttin", {"INPUT": results["OUTPUT"], "OUTPUT": str(path)})
    check_structure(path)
    assert breakline_edges(read_surface(path)) == flagged_edges(corners, rows, "constraint")
    # A tiled run without constraints keeps its fields and style.
    simplify(run, dem, tmp_path / "plain.gpkg", TILE_SIZE=24, WORKERS=1)
    assert layer_fields(tmp_path / "plain.gpkg") == TIN_FIELDS
    assert default_styles(tmp_path / "plain.gpkg") == {"plain": shipped_style(TIN_STYLE)}


def test_a_flat_area_field_without_flat_areas_is_refused(run, dem, tmp_path):
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException, match=r"FLAT_Z_FIELD\) is 'level', but no Flat areas"):
        simplify(run, dem, tmp_path / "tin.gpkg", FLAT_Z_FIELD="level")
    assert not (tmp_path / "tin.gpkg").exists()


@pytest.mark.parametrize(
    ("parameter", "geometry", "wkts", "problem"),
    [
        # Entirely west of the DEM.
        ("BREAKLINES", "LineString", [line_wkt(), line_wkt(LINE - [200.0, 0.0])], "outside"),
        (
            "FLAT_AREAS",
            "Polygon",
            [f"POLYGON ({ring(square(5, 5, 20, 20))})", f"POLYGON ({ring(square(15, 15, 30, 30))})"],
            "overlap",
        ),
        (
            "BOUNDARY",
            "Polygon",
            [f"POLYGON ({ring(square(5, 5, 20, 20))})", f"POLYGON ({ring(square(100, 5, 120, 20))})"],
            "lies entirely outside the DEM",
        ),
    ],
)
def test_what_the_core_refuses_names_the_feature(run, dem, tmp_path, parameter, geometry, wkts, problem):
    from qgis.core import QgsProcessingException

    layer = memory_layer(geometry, wkts)
    ids = [feature.id() for feature in layer.getFeatures()]
    output = tmp_path / "tin.gpkg"

    with pytest.raises(QgsProcessingException, match=problem) as refused:
        simplify(run, dem, output, **{parameter: layer})
    assert str(ids[1]) in str(refused.value)
    assert not output.exists()


def test_qgis_process_runs_with_constraint_files_and_says_the_reprojection(qgis_process, dem, tmp_path):
    layers = constraint_layers(tmp_path)
    output = tmp_path / "tin.gpkg"

    completed = qgis_process(
        ALGORITHM,
        f"INPUT={dem}",
        "BAND=1",
        f"TOLERANCE={TOLERANCE}",
        *(f"{name}={path}" for name, path in layers.items()),
        "FLAT_Z_FIELD=level",
        "BREAKLINE_TYPE=1",
        f"OUTPUT={output}",
    )

    assert completed.returncode == 0, completed.stdout + completed.stderr
    report = json.loads(completed.stdout)
    assert str(report["inputs"]["BREAKLINE_TYPE"]) == "1"  # soft
    assert report["results"]["MAX_ERROR"] <= TOLERANCE
    assert "Reprojected BREAKLINES from EPSG:4326 to EPSG:32613." in report["log"]["info"]
    corners, rows = read_tin(output)
    assert len(corners) == report["results"]["TRIANGLE_COUNT"]
    assert layer_fields(output) == [*TIN_FIELDS, "constraint"] and any(row["constraint"] for row in rows)


@pytest.mark.parametrize(
    "options",
    [{"METHOD": 2}, {"METHOD": 4}, {"REALISM": 1}, {"NODATA_MODE": 1}],
    ids=["partition", "smallest", "realism", "holes"],
)
def test_the_methods_realism_and_nodata_modes_keep_the_constraints(run, dem, tmp_path, options):
    from constraint_checks import assert_breaklines_honoured, assert_flat, counted_error

    from dem_simplifier.core.sampling import read_dem

    grid = read_dem(dem)
    layers = constraint_layers(tmp_path)
    output = tmp_path / "tin.gpkg"

    results = simplify(
        run, dem, output, BREAKLINES=str(layers["BREAKLINES"]), FLAT_AREAS=str(layers["FLAT_AREAS"]), **options
    )

    vertices, triangles = mesh_of(read_tin(output)[0])
    lake = tuple(np.array(r) for r in LAKE)
    river = np.array([world(col, row) for col, row in RIVER])
    assert_breaklines_honoured(GEOTRANSFORM, grid.shape, vertices, triangles, [river])
    assert_flat(GEOTRANSFORM, grid.z, grid.valid, vertices, triangles, lake)  # the lowest DEM value inside
    error = counted_error(GEOTRANSFORM, grid.z, grid.valid, vertices, triangles, (lake,))
    assert error.max_error <= TOLERANCE and results["MAX_ERROR"] <= TOLERANCE


def test_the_constrained_style_is_the_slope_style_drawing_the_marked_edges(constrained_run):
    from qgis.core import QgsVectorLayer

    from dem_simplifier.plugin.styles import apply_style

    results, corners, rows, _ = constrained_run["constrained"]
    tin = QgsVectorLayer(results["OUTPUT"], "tin", "ogr")
    slope = QgsVectorLayer("Polygon?field=slope_deg:double", "slope", "memory")
    apply_style(slope, TIN_STYLE)
    # Loaded from the GeoPackage: the same classes and fills as the slope style's, a line layer on each.
    constrained_ranges, slope_ranges = tin.renderer().ranges(), slope.renderer().ranges()
    assert tin.renderer().classAttribute() == slope.renderer().classAttribute() == "slope_deg"
    assert [(r.lowerValue(), r.upperValue(), r.label()) for r in constrained_ranges] == [
        (r.lowerValue(), r.upperValue(), r.label()) for r in slope_ranges
    ]
    expressions = set()
    for drawn, plain in zip(constrained_ranges, slope_ranges):
        symbol, reference = drawn.symbol(), plain.symbol()
        assert symbol.symbolLayerCount() == 2 and reference.symbolLayerCount() == 1
        assert symbol.symbolLayer(0).properties() == reference.symbolLayer(0).properties()
        assert symbol.symbolLayer(1).layerType() == "GeometryGenerator"
        expressions.add(symbol.symbolLayer(1).geometryExpression())
    (expression,) = expressions
    # The generator draws exactly the edges the field marks, triangle by triangle.
    assert drawn_edges(tin, expression) == flagged_edges(corners, rows, "constraint")


def drawn_edges(layer, expression):
    """The edges the geometry generator ``expression`` draws over the layer's triangles, as
    sorted pairs of corner tuples, each once."""
    from qgis.core import QgsExpression, QgsExpressionContext, QgsExpressionContextUtils

    edges = set()
    context = QgsExpressionContext(QgsExpressionContextUtils.globalProjectLayerScopes(layer))
    generator = QgsExpression(expression)
    generator.prepare(context)
    for feature in layer.getFeatures():
        context.setFeature(feature)
        geometry = generator.evaluate(context)
        assert not generator.hasEvalError(), generator.evalErrorString()
        for line in [] if geometry is None or geometry.isNull() else geometry.constGet():
            points = [(point.x(), point.y(), point.z()) for point in line.vertices()]
            assert len(points) == 2
            edges.add(tuple(sorted(points)))
    return edges


def test_the_bundled_front_range_with_its_river_and_lake(run, tmp_path, recording_feedback):
    """A real case: the bundled DEM (geographic WGS 84) with a river down its longest valley and a
    lake in a basin (tests/constraint_cases.py), drawn as GeoPackage layers."""
    from constraint_cases import front_range_case
    from constraint_checks import assert_breaklines_honoured, assert_flat, counted_error
    from sample_dems import FRONT_RANGE

    case = front_range_case()
    (river,) = case.lines
    (lake,) = case.lakes
    lines = geopackage_layer(
        tmp_path / "river.gpkg", "LineString", [f"LINESTRING ({wkt_points(river.coordinates)})"], epsg=4326
    )
    lakes = geopackage_layer(
        tmp_path / "lake.gpkg", "Polygon", [f"POLYGON ({', '.join(ring(r.tolist()) for r in lake.rings)})"], epsg=4326
    )
    output = tmp_path / "tin.gpkg"

    results = run(
        ALGORITHM,
        {
            "INPUT": str(FRONT_RANGE),
            "BAND": 1,
            "TOLERANCE": case.tolerance,
            "BREAKLINES": str(lines),
            "FLAT_AREAS": str(lakes),
            "OUTPUT": str(output),
        },
        feedback=recording_feedback,
    )

    vertices, triangles = mesh_of(read_tin(output)[0])
    assert_breaklines_honoured(case.geotransform, case.shape, vertices, triangles, [river.coordinates])
    assert_flat(case.geotransform, case.z, case.valid, vertices, triangles, lake.rings)
    error = counted_error(case.geotransform, case.z, case.valid, vertices, triangles, (lake.rings,))
    assert error.n_uncovered == 0 and error.max_error <= case.tolerance
    assert results["MAX_ERROR"] <= case.tolerance
    assert not any("Reprojected" in info for info in recording_feedback.infos)  # already in the DEM's CRS


def test_a_shapefile_keeps_the_field_and_exports_its_breaklines(run, dem, tmp_path):
    from landxml_checks import read_surface
    from qgis.core import QgsVectorLayer

    layers = constraint_layers(tmp_path)
    output = tmp_path / "tin.shp"

    simplify(run, dem, output, BREAKLINES=str(layers["BREAKLINES"]))
    # Every field name fits the Shapefile's ten characters: none is cut.
    assert layer_fields(output) == [*TIN_FIELDS, "constraint"]
    run("demsimplifier:exporttin", {"INPUT": str(output), "OUTPUT": str(tmp_path / "tin.xml")})
    (_, points), *others = read_surface(tmp_path / "tin.xml")["breaklines"]
    # One river, from end to end (within the snap distance of where it was drawn).
    assert not others
    ends = np.column_stack(grid_positions(GEOTRANSFORM, points[[0, -1], 0], points[[0, -1], 1]))
    drawn = RIVER[[0, -1]]
    assert any(np.linalg.norm(ends - way, axis=1).max() <= 1 / 16 for way in (drawn, drawn[::-1]))
    # The Shapefile turned the triangles clockwise; its style (the .qml beside it) draws the same edges.
    layer = QgsVectorLayer(str(output), "tin", "ogr")
    ranges = layer.renderer().ranges()
    river = {tuple(sorted((tuple(a), tuple(b)))) for a, b in zip(points[:-1].tolist(), points[1:].tolist())}
    assert drawn_edges(layer, ranges[0].symbol().symbolLayer(1).geometryExpression()) == river


def test_a_hard_line_with_z_gives_the_tin_its_z_at_its_vertices(run, dem, tmp_path):
    from dem_simplifier.core.sampling import read_dem

    grid = read_dem(dem)
    # The line's Z: the DEM's bilinear value at each vertex, a little raised (within ε of the DEM).
    cols, rows = LINE[:, 0], LINE[:, 1]
    c0, r0 = np.floor(cols).astype(int), np.floor(rows).astype(int)
    fc, fr = cols - c0, rows - r0
    z = grid.z
    bilinear = (z[r0, c0] * (1 - fc) * (1 - fr) + z[r0, c0 + 1] * fc * (1 - fr) + z[r0 + 1, c0] * (1 - fc) * fr) + z[
        r0 + 1, c0 + 1
    ] * fc * fr
    line_z = bilinear + 0.5
    output = tmp_path / "tin.gpkg"

    simplify(run, dem, output, BREAKLINES=memory_layer("LineStringZ", [line_wkt(z=line_z)]))

    vertices, _ = mesh_of(read_tin(output)[0])
    at = np.column_stack(grid_positions(GEOTRANSFORM, vertices[:, 0], vertices[:, 1]))
    for point, height in zip(LINE, line_z):
        nearest = np.argmin(np.linalg.norm(at - point, axis=1))
        assert np.linalg.norm(at[nearest] - point) <= 1 / 16
        assert vertices[nearest, 2] == height
