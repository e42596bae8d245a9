"""demsimplifier:tinerror through processing.run and qgis_process, on this plugin's TINs and on
TINs written with plain OGR as other tools write them."""

import hashlib
import json
import re

import numpy as np
import pytest
from osgeo import gdal, ogr, osr
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE, TIDAL_MARSH, TIDAL_MARSH_TOLERANCE
from tin_checks import REPORT_NUMBERS

from dem_simplifier.core.sampling import read_dem

ALGORITHM = "demsimplifier:tinerror"


@pytest.fixture(scope="module")
def front_range_tin(tmp_path_factory, provider):
    """simplifydem's TIN of the Front Range DEM, with its results."""
    import processing

    path = tmp_path_factory.mktemp("tin") / "tin.gpkg"
    results = processing.run(
        "demsimplifier:simplifydem",
        {
            "INPUT": str(FRONT_RANGE),
            "BAND": 1,
            "TOLERANCE": FRONT_RANGE_TOLERANCE,
            "OUTPUT": str(path),
        },
    )
    return path, results


def triangles_of(path):
    """Corners (m, 3, 3) of the triangles of a PolygonZ layer, read with OGR."""
    dataset = ogr.Open(str(path))  # the layer is only valid while its dataset lives
    return np.array([feature.GetGeometryRef().GetGeometryRef(0).GetPoints()[:3] for feature in dataset.GetLayer(0)])


def write_triangles(path, corners, geometry="PolygonZ", epsg=4326, extra_wkt=()):
    """A GeoPackage of triangles written with plain OGR, the way another tool would."""
    srs = None
    if epsg:
        srs = osr.SpatialReference()
        srs.ImportFromEPSG(epsg)
        srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    types = {
        "PolygonZ": ogr.wkbPolygon25D,
        "MultiPolygonZ": ogr.wkbMultiPolygon25D,
        "TIN": ogr.wkbTINZ,
        "Polygon": ogr.wkbPolygon,
    }
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    layer = dataset.CreateLayer("tin", srs, types[geometry])
    rings = [_ring(triangle) for triangle in corners]
    if geometry == "PolygonZ":
        wkts = [f"POLYGON Z (({ring}))" for ring in rings]
    elif geometry == "MultiPolygonZ":  # two triangles per feature
        wkts = [
            f"MULTIPOLYGON Z ({', '.join(f'(({ring}))' for ring in rings[i : i + 2])})" for i in range(0, len(rings), 2)
        ]
    elif geometry == "TIN":  # the whole TIN in one feature
        wkts = [f"TIN Z ({', '.join(f'(({ring}))' for ring in rings)})"]
    else:
        wkts = [f"POLYGON (({_ring(np.asarray(triangle)[:, :2])}))" for triangle in corners]
    for wkt in (*wkts, *extra_wkt):
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        layer.CreateFeature(feature)
    dataset = None
    return path


def _ring(corners):
    """A closed WKT ring through ``corners``."""
    return ", ".join(" ".join(f"{c:.17g}" for c in point) for point in (*corners, corners[0]))


def report(run, tin, tmp_path, dem=FRONT_RANGE, feedback=None, **parameters):
    parameters = {
        "DEM": str(dem),
        "BAND": 1,
        "TIN": str(tin),
        "OUTPUT_ERROR": str(tmp_path / "error.tif"),
        **parameters,
    }
    return run(ALGORITHM, parameters, feedback=feedback)


def read_band(path):
    dataset = gdal.Open(str(path))
    band = dataset.GetRasterBand(1)
    return band.ReadAsArray(), dataset.GetGeoTransform(), band.GetNoDataValue(), dataset.GetProjection()


def test_parameters_and_outputs(provider):
    from qgis.core import QgsApplication

    from dem_simplifier.plugin.compat import PARAMETER_OPTIONAL

    algorithm = QgsApplication.processingRegistry().createAlgorithmById(ALGORITHM)
    assert {p.name(): p.type() for p in algorithm.parameterDefinitions()} == {
        "DEM": "raster",
        "BAND": "band",
        "TIN": "source",
        "TOLERANCE": "number",
        "OUTPUT_ERROR": "rasterDestination",
        "OUTPUT_HTML": "fileDestination",
    }
    optional = {p.name() for p in algorithm.parameterDefinitions() if p.flags() & PARAMETER_OPTIONAL}
    assert optional == {"TOLERANCE", "OUTPUT_HTML"}
    outputs = {o.name(): o.type() for o in algorithm.outputDefinitions()}
    assert {name for name, kind in outputs.items() if kind == "outputNumber"} == set(REPORT_NUMBERS)
    assert outputs["OUTPUT_HTML"] == "outputHtml"
    assert algorithm.displayName() == "TIN error report"
    for topic in ("DEM:", "TIN:", "Tolerance ε", "Error raster", "HTML report", "NON_TRIANGLES"):
        assert topic in algorithm.shortHelpString()


def test_agrees_with_the_simplifier_and_writes_the_report(run, tmp_path, front_range_tin, recording_feedback):
    tin, simplified = front_range_tin
    checksums = {path: hashlib.sha256(path.read_bytes()).hexdigest() for path in (FRONT_RANGE, tin)}

    results = report(
        run,
        tin,
        tmp_path,
        TOLERANCE=FRONT_RANGE_TOLERANCE,
        OUTPUT_HTML=str(tmp_path / "report.html"),
        feedback=recording_feedback,
    )

    assert {path: hashlib.sha256(path.read_bytes()).hexdigest() for path in checksums} == checksums
    assert results["MAX_ERROR"] == pytest.approx(simplified["MAX_ERROR"], rel=1e-9)
    assert results["VERTEX_COUNT"] == simplified["VERTEX_COUNT"]
    assert results["TRIANGLE_COUNT"] == simplified["TRIANGLE_COUNT"]
    assert results["UNCOVERED_CELLS"] == results["OVERLAP_CELLS"] == results["NON_TRIANGLES"] == 0
    assert results["COMPRESSION"] == pytest.approx(144 * 240 / simplified["VERTEX_COUNT"])
    assert results["P95_ERROR"] <= results["MAX_ERROR"] and results["RMSE"] <= results["MAX_ERROR"]

    error, geotransform, nodata, projection = read_band(results["OUTPUT_ERROR"])
    grid = read_dem(FRONT_RANGE)
    assert error.shape == grid.shape and geotransform == grid.geotransform
    assert np.isnan(nodata) and "4326" in projection
    assert np.nanmax(np.abs(error)) == pytest.approx(results["MAX_ERROR"], rel=1e-6)
    html = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert html.count("data:image/png;base64,") == 4
    assert f"{results['MAX_ERROR']:.6g}" in html and f">{results['TRIANGLE_COUNT']}<" in html
    assert any("Every valid cell is within ε" in info for info in recording_feedback.infos)


def test_locates_a_vertex_moved_up_by_twice_the_tolerance(run, tmp_path, front_range_tin):
    tin, _ = front_range_tin
    corners = triangles_of(tin)
    grid = read_dem(FRONT_RANGE)
    x0, dx, _, y0, _, dy = grid.geotransform
    # The vertex nearest the DEM's centre, moved up in every triangle that has it.
    flat = corners.reshape(-1, 3)
    target = flat[np.argmin(np.hypot(flat[:, 0] - (x0 + 120 * dx), flat[:, 1] - (y0 + 72 * dy)))]
    moved = np.all(corners == target, axis=2)
    corners[moved, 2] += 2 * FRONT_RANGE_TOLERANCE
    wrong = write_triangles(tmp_path / "wrong.gpkg", corners)

    results = report(run, wrong, tmp_path, TOLERANCE=FRONT_RANGE_TOLERANCE)
    error, *_ = read_band(results["OUTPUT_ERROR"])
    before, *_ = read_band(report(run, tin, tmp_path, OUTPUT_ERROR=str(tmp_path / "before.tif"))["OUTPUT_ERROR"])

    row, col = round((target[1] - y0) / dy - 0.5), round((target[0] - x0) / dx - 0.5)
    change = error - before
    assert change[row, col] == pytest.approx(2 * FRONT_RANGE_TOLERANCE, rel=1e-5)
    assert np.unravel_index(np.nanargmax(change), change.shape) == (row, col), "the error grows most at the vertex"
    assert results["MAX_ERROR"] > FRONT_RANGE_TOLERANCE


@pytest.mark.parametrize("geometry", ["MultiPolygonZ", "TIN"])
def test_accepts_tins_written_by_other_tools(run, tmp_path, front_range_tin, geometry):
    tin, simplified = front_range_tin
    foreign = write_triangles(tmp_path / f"{geometry}.gpkg", triangles_of(tin), geometry=geometry)

    results = report(run, foreign, tmp_path)

    assert results["MAX_ERROR"] == pytest.approx(simplified["MAX_ERROR"], rel=1e-9)
    assert results["TRIANGLE_COUNT"] == simplified["TRIANGLE_COUNT"]
    assert results["VERTEX_COUNT"] == simplified["VERTEX_COUNT"]
    assert results["NON_TRIANGLES"] == results["UNCOVERED_CELLS"] == results["OVERLAP_CELLS"] == 0


def test_flags_gaps_overlaps_and_non_triangles(run, tmp_path, front_range_tin):
    tin, _ = front_range_tin
    corners = triangles_of(tin)
    u, v = corners[:, 1, :2] - corners[:, 0, :2], corners[:, 2, :2] - corners[:, 0, :2]
    largest = int(np.argmax(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])))
    lifted = corners[largest : largest + 1].copy()
    lifted[..., 2] += 100.0
    crafted = np.concatenate([np.delete(corners, largest, axis=0), lifted, lifted], axis=0)
    x, y = corners[0, 0, :2]
    square = f"POLYGON Z (({x} {y} 0, {x + 0.001} {y} 0, {x + 0.001} {y + 0.001} 0, {x} {y + 0.001} 0, {x} {y} 0))"
    path = write_triangles(tmp_path / "crafted.gpkg", np.concatenate([crafted, corners[1:2]]), extra_wkt=[square])

    results = report(run, path, tmp_path)

    assert results["NON_TRIANGLES"] == 1
    assert results["OVERLAP_CELLS"] > 0, "the copy of a triangle disagrees with the triangle it overlaps"
    assert results["MAX_ERROR"] >= 100.0 - FRONT_RANGE_TOLERANCE
    # The two lifted copies agree with each other and cover the removed triangle: no gap there.
    assert results["UNCOVERED_CELLS"] == 0
    gap = report(run, write_triangles(tmp_path / "gap.gpkg", np.delete(corners, largest, axis=0)), tmp_path)
    assert gap["UNCOVERED_CELLS"] > 0 and gap["OVERLAP_CELLS"] == 0


def test_reprojects_a_tin_in_another_crs(run, tmp_path, front_range_tin, recording_feedback):
    tin, simplified = front_range_tin
    corners = triangles_of(tin)
    wgs84, mercator = osr.SpatialReference(), osr.SpatialReference()
    wgs84.ImportFromEPSG(4326)
    mercator.ImportFromEPSG(3857)
    for srs in (wgs84, mercator):
        srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    projected = np.array(osr.CoordinateTransformation(wgs84, mercator).TransformPoints(corners.reshape(-1, 3)))
    path = write_triangles(tmp_path / "mercator.gpkg", projected.reshape(-1, 3, 3), epsg=3857)

    results = report(run, path, tmp_path, feedback=recording_feedback)

    assert any("reprojected" in info and "EPSG:3857" in info for info in recording_feedback.infos)
    assert results["TRIANGLE_COUNT"] == simplified["TRIANGLE_COUNT"]
    assert results["MAX_ERROR"] == pytest.approx(simplified["MAX_ERROR"], rel=1e-3)


def test_a_tin_with_voids_leaves_nodata_uncovered_and_unmeasured(run, tmp_path):
    tin = tmp_path / "marsh.gpkg"
    simplified = run(
        "demsimplifier:simplifydem",
        {
            "INPUT": str(TIDAL_MARSH),
            "BAND": 1,
            "TOLERANCE": TIDAL_MARSH_TOLERANCE,
            "OUTPUT": str(tin),
        },
    )

    results = report(run, tin, tmp_path, dem=TIDAL_MARSH)

    assert results["MAX_ERROR"] == pytest.approx(simplified["MAX_ERROR"], rel=1e-9)
    error, *_ = read_band(results["OUTPUT_ERROR"])
    assert np.isnan(error[~read_dem(TIDAL_MARSH).valid]).all(), "nodata cells stay nodata"


def test_default_styles(provider, tmp_path, qgis_new_project, layer_tree_view, front_range_tin):
    import processing
    from qgis.core import QgsGraduatedSymbolRenderer, QgsSingleBandPseudoColorRenderer

    tin, _ = front_range_tin
    processing.runAndLoadResults(
        "demsimplifier:simplifydem",
        {
            "INPUT": str(FRONT_RANGE),
            "BAND": 1,
            "TOLERANCE": FRONT_RANGE_TOLERANCE,
            "OUTPUT": "TEMPORARY_OUTPUT",
        },
    )
    processing.runAndLoadResults(
        ALGORITHM,
        {
            "DEM": str(FRONT_RANGE),
            "BAND": 1,
            "TIN": str(tin),
            "TOLERANCE": 5.0,
            "OUTPUT_ERROR": "TEMPORARY_OUTPUT",
        },
    )

    layers = {layer.type(): layer for layer in qgis_new_project.mapLayers().values()}
    renderers = [layer.renderer() for layer in layers.values()]
    graduated = [r for r in renderers if isinstance(r, QgsGraduatedSymbolRenderer)]
    assert len(graduated) == 1 and graduated[0].classAttribute() == "slope_deg"
    assert all(0 < range_.symbol().opacity() < 1 for range_ in graduated[0].ranges()), "the DEM shows through"
    pseudocolor = [r for r in renderers if isinstance(r, QgsSingleBandPseudoColorRenderer)]
    assert len(pseudocolor) == 1
    ramp = pseudocolor[0].shader().rasterShaderFunction()
    assert (ramp.minimumValue(), ramp.maximumValue()) == (-5.0, 5.0), "the ramp is centred on 0, scaled to ±ε"
    values = [item.value for item in ramp.colorRampItemList()]
    assert values[0] == -5.0 and values[-1] == 5.0 and 0.0 in values


@pytest.mark.parametrize(
    "problem, message",
    [
        ("no z", "has no Z.*PolygonZ"),
        ("non-triangles", "holds no triangle.*give a layer of triangles"),
        ("empty", "has no feature"),
        ("elsewhere", "do not overlap.*same CRS"),
        ("unknown crs", "has no CRS.*Assigned coordinate reference system"),
    ],
)
def test_bad_input(run, tmp_path, front_range_tin, problem, message):
    from qgis.core import QgsProcessingException

    tin, _ = front_range_tin
    corners = triangles_of(tin)[:20]
    x, y = corners[0, 0, :2]
    path = tmp_path / "bad.gpkg"
    if problem == "no z":
        write_triangles(path, corners, geometry="Polygon")
    elif problem == "non-triangles":
        write_triangles(
            path, [], extra_wkt=[f"POLYGON Z (({x} {y} 1, {x + 1} {y} 1, {x + 1} {y + 1} 1, {x} {y + 1} 1, {x} {y} 1))"]
        )
    elif problem == "empty":
        write_triangles(path, [])
    elif problem == "elsewhere":
        write_triangles(path, corners + [50.0, 0.0, 0.0])
    else:
        write_triangles(path, corners, epsg=None)
    checksum = hashlib.sha256(path.read_bytes()).hexdigest()

    with pytest.raises(QgsProcessingException, match=message):
        report(run, path, tmp_path)
    assert not (tmp_path / "error.tif").exists(), "nothing is written"
    assert hashlib.sha256(path.read_bytes()).hexdigest() == checksum, "the input is never modified"


@pytest.mark.parametrize("step", ["Measuring", "Writing"])
def test_cancel_leaves_no_output(run, tmp_path, front_range_tin, step):
    from qgis.core import QgsProcessingException, QgsProcessingFeedback

    class CancelAtStep(QgsProcessingFeedback):
        def setProgressText(self, text):
            super().setProgressText(text)
            if text.startswith(step):
                self.cancel()

    tin, _ = front_range_tin
    feedback = CancelAtStep()
    with pytest.raises(QgsProcessingException, match="Cancelled"):
        report(run, tin, tmp_path, feedback=feedback, OUTPUT_HTML=str(tmp_path / "report.html"))
    assert sorted(path.name for path in tmp_path.iterdir()) == []


def test_through_qgis_process(qgis_process, tmp_path, front_range_tin):
    tin, simplified = front_range_tin
    completed = qgis_process(
        ALGORITHM,
        f"DEM={FRONT_RANGE}",
        "BAND=1",
        f"TIN={tin}",
        f"TOLERANCE={FRONT_RANGE_TOLERANCE}",
        f"OUTPUT_ERROR={tmp_path / 'error.tif'}",
        f"OUTPUT_HTML={tmp_path / 'report.html'}",
    )

    assert completed.returncode == 0, completed.stderr
    results = json.loads(completed.stdout)["results"]
    assert results["MAX_ERROR"] == pytest.approx(simplified["MAX_ERROR"], rel=1e-9)
    assert results["OUTPUT_ERROR"] == str(tmp_path / "error.tif")
    assert re.search(r"<td>\d+</td>", (tmp_path / "report.html").read_text(encoding="utf-8"))
