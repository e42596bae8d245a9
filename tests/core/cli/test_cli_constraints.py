"""dem-simplifier simplify with --breaklines, --breakline-type, --flat-areas, --flat-z-field and
--boundary (vector files read with OGR, core/constraints/vector_files.py) on the Front Range and a
UTM DEM, checked by tests/constraint_checks.py; refusals naming the feature; and dem-simplifier
export of a constrained TIN to LandXML with its breaklines."""

import contextlib
import io

import numpy as np
import pytest
from constraint_checks import (
    assert_boundary_followed,
    assert_breaklines_honoured,
    assert_flat,
    counted_error,
    lake_z,
    off_dem_line_vertices,
)
from gpkg_checks import default_styles, flagged_edges, read_tin, shipped_style
from landxml_checks import breakline_edges, check_structure, read_surface
from osgeo import gdal, ogr, osr
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE
from terrain import fractal_terrain

from dem_simplifier.core.cli import FAILED, OK, main
from dem_simplifier.core.sampling import read_dem
from dem_simplifier.core.styles import CONSTRAINED_TIN_STYLE

UTM = 32613

# Grid coordinates (col, row) on the Front Range (240 × 144 cells): a river across it, a second
# line part crossing it, a lake, a pond and a boundary with a hole.
RIVER = [(10.3, 20.6), (80.25, 60.5), (150.0, 70.1), (230.7, 120.4)]
TRIBUTARY = [(60.0, 120.3), (120.6, 30.2)]
LAKE = [(160.2, 20.4), (200.7, 22.1), (195.3, 50.6), (165.5, 45.2)]
POND = [(20.3, 70.2), (45.1, 72.4), (40.6, 95.2)]
BOUNDARY = [(5.5, 5.2), (235.4, 8.1), (232.2, 138.6), (8.7, 136.3)]
BOUNDARY_HOLE = [(100.2, 100.3), (120.5, 100.1), (118.4, 118.7)]


def run_cli(capsys, *argv):
    status = main([str(word) for word in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def world(geotransform, points):
    """World (x, y) of grid points (col, row): the centre of cell (row, col) at (col, row)."""
    x0, dx, _, y0, _, dy = geotransform
    return np.array([(x0 + (col + 0.5) * dx, y0 + (row + 0.5) * dy) for col, row in points])


def srs_of(epsg):
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(epsg)
    srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    return srs


def reprojected(points, source, target):
    """``points`` (k, 2) from EPSG ``source`` to ``target``, x east, y north."""
    transform = osr.CoordinateTransformation(srs_of(source), srs_of(target))
    return np.array([transform.TransformPoint(float(x), float(y))[:2] for x, y in points])


def wkt_ring(points):
    points = [*points, points[0]]
    return "(" + ", ".join(f"{x:.17g} {y:.17g}" for x, y in points) + ")"


def write_layer(path, name, kind, wkts, epsg, fields=None):
    """A GeoPackage layer ``name`` of OGR type ``kind`` (in EPSG ``epsg``) with one feature a WKT
    or OGR geometry (None: no geometry), FIDs from 1, and real ``fields`` {name: values}."""
    dataset = ogr.Open(str(path), 1) if path.exists() else ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    layer = dataset.CreateLayer(name, srs_of(epsg), kind)
    for field in fields or {}:
        layer.CreateField(ogr.FieldDefn(field, ogr.OFTReal))
    for index, wkt in enumerate(wkts):
        feature = ogr.Feature(layer.GetLayerDefn())
        if wkt is not None:
            feature.SetGeometry(wkt if isinstance(wkt, ogr.Geometry) else ogr.CreateGeometryFromWkt(wkt))
        for field, values in (fields or {}).items():
            if values[index] is not None:
                feature[field] = values[index]
        layer.CreateFeature(feature)
    dataset = None
    return f"{path}:{name}"


def mesh_of(corners):
    vertices, inverse = np.unique(corners.reshape(-1, 3), axis=0, return_inverse=True)
    return vertices, inverse.reshape(-1, 3)


@pytest.fixture(scope="module")
def front_range():
    grid = read_dem(FRONT_RANGE)
    gt = grid.geotransform
    river, tributary = world(gt, RIVER), world(gt, TRIBUTARY)
    lake = world(gt, LAKE)
    lake_level = float(np.floor(lake_z(gt, grid.z, grid.valid, (lake,)))) - 1
    return {
        "grid": grid,
        "river": river,
        "tributary": tributary,
        "lake": (lake,),
        "lake_level": lake_level,
        "pond": (world(gt, POND),),
        "boundary": ((world(gt, BOUNDARY), world(gt, BOUNDARY_HOLE)),),
    }


@pytest.fixture(scope="module")
def constrained_runs(tmp_path_factory, front_range):
    """The Front Range simplified plain, and with hard breaklines (a two-part feature), a lake
    with its z field, a pond without (NULL) and a boundary, all in EPSG:4326 as the DEM; and with soft breaklines and a
    lake without z, in UTM (reprojected)."""
    folder = tmp_path_factory.mktemp("cli_constraints")
    files = folder / "constraints.gpkg"
    river, tributary = front_range["river"], front_range["tributary"]
    parts = ", ".join("(" + ", ".join(f"{x:.17g} {y:.17g}" for x, y in part) + ")" for part in (river, tributary))
    lines = write_layer(files, "lines", ogr.wkbMultiLineString, [None, f"MULTILINESTRING ({parts})"], 4326)
    (lake,) = front_range["lake"]
    lakes = write_layer(
        files,
        "lakes",
        ogr.wkbPolygon,
        [f"POLYGON ({wkt_ring(lake)})", f"POLYGON ({wkt_ring(front_range['pond'][0])})"],
        4326,
        {"level": [front_range["lake_level"], None]},
    )
    boundary = write_layer(
        files,
        "boundary",
        ogr.wkbPolygon,
        ["POLYGON (" + ", ".join(map(wkt_ring, front_range["boundary"][0])) + ")"],
        4326,
    )
    utm_files = folder / "utm.gpkg"
    utm_river = reprojected(river, 4326, UTM)
    utm_lines = write_layer(
        utm_files,
        "river",
        ogr.wkbLineString,
        ["LINESTRING (" + ", ".join(f"{x:.17g} {y:.17g}" for x, y in utm_river) + ")"],
        UTM,
    )
    utm_lakes = write_layer(
        utm_files, "lake", ogr.wkbPolygon, [f"POLYGON ({wkt_ring(reprojected(lake, 4326, UTM))})"], UTM
    )

    def simplify(name, *options):
        output = folder / f"{name}.gpkg"
        argv = ["simplify", FRONT_RANGE, "-e", FRONT_RANGE_TOLERANCE, "-o", output, *options, "--json"]
        status = main([str(word) for word in argv])
        return status, output

    runs = {}
    for name, options in {
        "plain": (),
        "constrained": (
            "--breaklines",
            lines,
            "--flat-areas",
            lakes,
            "--flat-z-field",
            "level",
            "--boundary",
            boundary,
        ),
        "soft": ("--breaklines", utm_lines, "--breakline-type", "soft", "--flat-areas", utm_lakes),
    }.items():
        runs[name] = simplify(name, *options)
    return runs


def test_hard_breaklines_a_lake_at_its_field_and_a_boundary_are_honoured(constrained_runs, front_range, capsys):
    status, output = constrained_runs["constrained"]
    assert status == OK
    grid, gt = front_range["grid"], front_range["grid"].geotransform
    corners, rows = read_tin(output)
    vertices, triangles = mesh_of(corners)
    boundary, lake = front_range["boundary"], front_range["lake"]

    assert_breaklines_honoured(
        gt, grid.shape, vertices, triangles, [front_range["river"], front_range["tributary"]], within=boundary
    )
    for line in (front_range["river"], front_range["tributary"]):  # hard, without Z: the DEM's z along them
        assert len(off_dem_line_vertices(gt, grid.z, grid.valid, vertices, triangles, line)[0]) == 0
    assert_flat(gt, grid.z, grid.valid, vertices, triangles, lake, z=front_range["lake_level"])
    pond = front_range["pond"]
    assert_flat(gt, grid.z, grid.valid, vertices, triangles, pond)  # NULL level: the lowest DEM value inside
    plain_status, plain = constrained_runs["plain"]
    assert plain_status == OK
    assert_boundary_followed(gt, grid.shape, vertices, triangles, boundary, *mesh_of(read_tin(plain)[0]))
    error = counted_error(gt, grid.z, grid.valid, vertices, triangles, (lake, pond), boundary)
    assert error.n_uncovered == 0 and error.max_error <= FRONT_RANGE_TOLERANCE
    assert all("constraint" in row for row in rows) and any(row["constraint"] for row in rows)
    assert default_styles(output) == {output.stem: shipped_style(CONSTRAINED_TIN_STYLE)}


def test_soft_breaklines_and_a_lake_from_utm_files_are_reprojected(constrained_runs, front_range):
    status, output = constrained_runs["soft"]
    assert status == OK
    grid, gt = front_range["grid"], front_range["grid"].geotransform
    vertices, triangles = mesh_of(read_tin(output)[0])
    # The UTM vertices come back onto the 4326 ones within far less than the snap distance.
    river = reprojected(reprojected(front_range["river"], 4326, UTM), UTM, 4326)
    assert np.abs(river - front_range["river"]).max() < 1e-7
    assert_breaklines_honoured(gt, grid.shape, vertices, triangles, [river])
    # Soft: the line's points take the surface's z, which departs from the DEM's along it here.
    assert len(off_dem_line_vertices(gt, grid.z, grid.valid, vertices, triangles, river)[0]) > 0
    (lake,) = front_range["lake"]
    lake = (reprojected(reprojected(lake, 4326, UTM), UTM, 4326),)
    report = assert_flat(gt, grid.z, grid.valid, vertices, triangles, lake)  # the lowest DEM value inside
    assert report.z <= front_range["lake_level"] + 1
    error = counted_error(gt, grid.z, grid.valid, vertices, triangles, (lake,))
    assert error.n_uncovered == 0 and error.max_error <= FRONT_RANGE_TOLERANCE


UTM_GEOTRANSFORM = (500_000.0, 30.0, 0.0, 4_400_000.0, 0.0, -30.0)


@pytest.fixture(scope="module")
def utm_run(tmp_path_factory):
    """A 65 × 65 fractal DEM in UTM simplified with hard breaklines (and a feature without
    geometry) and a lake, both in EPSG:4326: the exit status, stdout, stderr, DEM, TIN and the
    breakline in UTM."""
    folder = tmp_path_factory.mktemp("cli_utm")
    dem = folder / "dem.tif"
    dataset = gdal.GetDriverByName("GTiff").Create(str(dem), 65, 65, 1, gdal.GDT_Float32)
    dataset.SetGeoTransform(UTM_GEOTRANSFORM)
    dataset.SetProjection(srs_of(UTM).ExportToWkt())
    dataset.GetRasterBand(1).WriteArray(fractal_terrain(65, seed=3, relief=300.0) + 1500.0)
    dataset = None
    lonlat = reprojected(world(UTM_GEOTRANSFORM, [(3.25, 4.5), (20.0, 30.75), (61.5, 40.0)]), UTM, 4326)
    wkt = "LINESTRING (" + ", ".join(f"{x:.17g} {y:.17g}" for x, y in lonlat) + ")"
    lines = write_layer(folder / "lines.gpkg", "lines", ogr.wkbLineString, [wkt, None], 4326)
    lake = reprojected(world(UTM_GEOTRANSFORM, [(40.2, 45.3), (55.6, 47.1), (50.4, 60.2)]), UTM, 4326)
    lakes = write_layer(folder / "lines.gpkg", "lake", ogr.wkbPolygon, [f"POLYGON ({wkt_ring(lake)})"], 4326)
    output = folder / "tin.gpkg"
    argv = ["simplify", dem, "-e", 5, "-o", output, "--breaklines", lines, "--flat-areas", lakes]
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        status = main([str(word) for word in argv])
    return status, stderr.getvalue(), dem, output, reprojected(lonlat, 4326, UTM), (reprojected(lake, 4326, UTM),)


def test_a_utm_dem_takes_4326_files_and_the_log_says_so(utm_run):
    """The files are reprojected (said on stderr), a feature without geometry left out with a
    warning naming its id."""
    status, err, dem, output, line, lake = utm_run

    assert status == OK, err
    assert f"Reprojected {dem.parent / 'lines.gpkg'} (layer lines) from EPSG:4326 to EPSG:32613." in err
    assert f"Reprojected {dem.parent / 'lines.gpkg'} (layer lake) from EPSG:4326 to EPSG:32613." in err
    assert "1 feature(s) without geometry left out (feature ids 2)" in err
    assert "TIN edges lie on the breaklines" in err
    grid = read_dem(dem)
    vertices, triangles = mesh_of(read_tin(output)[0])
    assert_breaklines_honoured(UTM_GEOTRANSFORM, grid.shape, vertices, triangles, [line])
    assert_flat(UTM_GEOTRANSFORM, grid.z, grid.valid, vertices, triangles, lake)
    error = counted_error(UTM_GEOTRANSFORM, grid.z, grid.valid, vertices, triangles, (lake,))
    assert error.n_uncovered == 0 and error.max_error <= 5


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory, front_range):
    """Layers each with a bad feature at FID 2 (feature 1 good)."""
    path = tmp_path_factory.mktemp("bad") / "bad.gpkg"
    gt = front_range["grid"].geotransform
    good = "LINESTRING (" + ", ".join(f"{x:.17g} {y:.17g}" for x, y in front_range["river"]) + ")"
    outside = "LINESTRING (" + ", ".join(f"{x:.17g} {y:.17g}" for x, y in world(gt, [(-50, -50), (-10, -40)])) + ")"
    bowtie = f"POLYGON ({wkt_ring(world(gt, [(10, 10), (40, 40), (40, 10), (10, 40)]))})"
    square = f"POLYGON ({wkt_ring(world(gt, [(160, 20), (200, 20), (200, 50), (160, 50)]))})"
    (x0, y0), (x1, y1), (x2, y2) = world(gt, [(10.3, 20.6), (80.25, 60.5), (150.0, 70.1)])
    good_z = f"LINESTRING Z ({x0:.17g} {y0:.17g} 2000, {x1:.17g} {y1:.17g} 2100)"
    partial = ogr.Geometry(ogr.wkbLineString25D)  # WKT has no NaN
    for x, y, z in ((x0, y0, 2000.0), (x1, y1, np.nan), (x2, y2, 2100.0)):
        partial.AddPoint(x, y, z)
    partial_z = partial
    return {
        "outside": write_layer(path, "outside", ogr.wkbLineString, [good, outside], 4326),
        "bowtie": write_layer(path, "bowtie", ogr.wkbPolygon, [square, bowtie], 4326),
        "points": write_layer(path, "points", ogr.wkbPoint, ["POINT (-105.5 40.2)", "POINT (-105.4 40.1)"], 4326),
        "lakes": write_layer(path, "lakes", ogr.wkbPolygon, [square], 4326, {"level": [2000.0]}),
        "partial_z": write_layer(path, "partial_z", ogr.wkbLineString25D, [good_z, partial_z], 4326),
        "named": _text_field_layer(path, square),
        "path": path,
    }


def _text_field_layer(path, polygon):
    """A layer "named" of one polygon whose field "level" holds text."""
    dataset = ogr.Open(str(path), 1)
    layer = dataset.CreateLayer("named", srs_of(4326), ogr.wkbPolygon)
    layer.CreateField(ogr.FieldDefn("level", ogr.OFTString))
    feature = ogr.Feature(layer.GetLayerDefn())
    feature.SetGeometry(ogr.CreateGeometryFromWkt(polygon))
    feature["level"] = "high"
    layer.CreateFeature(feature)
    dataset = None
    return f"{path}:named"


@pytest.mark.parametrize(
    "options, says",
    [
        (("--breaklines", "outside"), r"breakline 2 lies entirely outside the DEM"),
        (("--flat-areas", "bowtie"), r"feature 2 of .*bad\.gpkg \(layer bowtie\) is not a valid polygon"),
        (("--boundary", "bowtie"), r"feature 2 of .*bad\.gpkg \(layer bowtie\) is not a valid polygon"),
        (("--breaklines", "points"), r"feature 1 of .*bad\.gpkg \(layer points\) is a point, not a line"),
        (("--flat-areas", "lakes", "--flat-z-field", "depth"), r"has no field 'depth': choose one of .*\(level\)"),
        (("--flat-z-field", "level"), r"given without flat areas"),
        (("--breaklines", "partial_z"), r"feature 2 of .*bad\.gpkg \(layer partial_z\) has no Z at its vertex 2 of 3"),
        (("--flat-areas", "named", "--flat-z-field", "level"), r"\(layer named\) has no numeric field 'level'"),
        (("--breaklines", "nolayer"), r"has no layer 'nolayer': choose one of"),
    ],
)
def test_bad_constraints_fail_in_one_line_naming_the_feature(capsys, tmp_path, bad_files, options, says):
    import re

    options = [bad_files[value] if value in bad_files else value for value in options]
    if "nolayer" in options:
        options = [f"{bad_files['path']}:nolayer" if value == "nolayer" else value for value in options]
    output = tmp_path / "tin.gpkg"

    status, out, err = run_cli(capsys, "simplify", FRONT_RANGE, "-e", FRONT_RANGE_TOLERANCE, "-o", output, *options)

    assert status == FAILED and out == ""
    (line,) = err.strip().splitlines()
    assert line.startswith("dem-simplifier: error: ") and re.search(says, line), err
    assert not output.exists()


def test_a_tiled_run_marks_styles_and_exports_the_constrained_edges(utm_run, tmp_path, capsys):
    from dem_simplifier.core.styles import TIN_STYLE

    dem = utm_run[2]
    files = dem.parent / "lines.gpkg"
    tiled, plain = tmp_path / "tiled.gpkg", tmp_path / "plain.gpkg"
    argv = ["simplify", dem, "-e", 5, "--tile-size", 24, "--workers", 1, "-q"]
    constraints = ["--breaklines", f"{files}:lines", "--flat-areas", f"{files}:lake"]
    assert main([str(word) for word in [*argv, "-o", tiled, *constraints]]) == OK
    assert main([str(word) for word in [*argv, "-o", plain]]) == OK

    # As a whole run's: the field marks the constrained edges, the layer has the style drawing
    # them, and the export writes them as breaklines.
    corners, rows = read_tin(tiled)
    flagged = flagged_edges(corners, rows, "constraint")
    assert flagged and default_styles(tiled) == {tiled.stem: shipped_style(CONSTRAINED_TIN_STYLE)}
    status, _, err = run_cli(capsys, "export", tiled, "-o", tmp_path / "tin.xml", "--json")
    assert status == OK, err
    assert breakline_edges(read_surface(tmp_path / "tin.xml")) == flagged
    # Without constraints a tiled run's layer has no such field and the plain style.
    assert "constraint" not in read_tin(plain)[1][0]
    assert default_styles(plain) == {plain.stem: shipped_style(TIN_STYLE)}


def test_the_landxml_export_writes_the_constrained_edges_as_breaklines(utm_run, tmp_path, capsys):
    status, _, dem, tin, _, _ = utm_run
    assert status == OK
    path = tmp_path / "tin.xml"

    status, _, err = run_cli(capsys, "export", tin, "-o", path, "--json")

    assert status == OK, err
    check_structure(path)
    surface = read_surface(path)
    flagged = flagged_edges(*read_tin(tin), "constraint")
    assert flagged and breakline_edges(surface) == flagged
    assert f"{len(surface['breaklines'])} breaklines written" in err

    # A TIN without the field has none.
    plain = tmp_path / "plain.gpkg"
    assert main(["simplify", str(dem), "-e", "5", "-o", str(plain), "-q"]) == OK
    status, _, err = run_cli(capsys, "export", plain, "-o", tmp_path / "plain.xml")
    assert status == OK and "breaklines written" not in err
    assert read_surface(tmp_path / "plain.xml")["breaklines"] == []
