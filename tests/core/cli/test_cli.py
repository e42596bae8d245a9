"""The command line, dem-simplifier: its subcommands run in this process (``main``) and once as
``python -m dem_simplifier.core.cli``, their outputs measured afresh against the bundled DEMs and
compared with the core's own results for the same options."""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from gpkg_checks import TIN_FIELDS, data_layers, default_styles, read_tin, shipped_style
from osgeo import gdal, ogr
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE, TIDAL_MARSH, TIDAL_MARSH_TOLERANCE
from tile_checks import conformity_defects
from tin_checks import REPORT_NUMBERS, measure_tin

import dem_simplifier
from dem_simplifier.core.cli import BAD_USAGE, FAILED, OK, main
from dem_simplifier.core.dem_options import SimplifyOptions
from dem_simplifier.core.dem_tin import RasterDem, simplify_dem
from dem_simplifier.core.realism.intervals import constant_intervals
from dem_simplifier.core.realism.raster import remove_extrema
from dem_simplifier.core.report import measure_tin as core_measure_tin
from dem_simplifier.core.report import tin_from_corners
from dem_simplifier.core.sampling import read_dem, sample_points
from dem_simplifier.core.tiles.source import RasterSource

PACKAGE_PARENT = str(Path(dem_simplifier.__path__[0]).parent)
SIMPLIFY_RESULTS = {"VERTEX_COUNT", "TRIANGLE_COUNT", "MAX_ERROR", "TILE_COUNT", "OUTPUT"}


def run_cli(capsys, *argv):
    """``main(argv)``'s exit status, stdout and stderr."""
    status = main([str(word) for word in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def simplify_front_range(output, vertices, *options):
    """The arguments of ``simplify`` of the Front Range DEM at its test tolerance to the TIN layer
    ``output`` and the vertex layer ``vertices``, with ``options``."""
    return ["simplify", FRONT_RANGE, "-e", FRONT_RANGE_TOLERANCE, "-o", output, "--vertices", vertices, *options]


def json_results(capsys, *argv):
    status, out, err = run_cli(capsys, *argv, "--json")
    assert status == OK, err
    return json.loads(out)


def core_run(dem, **options):
    """The core's simplify_dem of ``dem`` with ``options``, as the command line reads the DEM."""
    return simplify_dem(RasterDem(RasterSource.open(dem)), SimplifyOptions(**options), geographic=dem == FRONT_RANGE)


def assert_within(dem, path, tolerance, coverable=None):
    """The TIN layer ``path`` measured afresh at every valid cell of ``dem``: within ε, every valid
    cell inside a triangle (unless ``coverable`` says otherwise); returns the corners and rows."""
    corners, rows = read_tin(path)
    measured = measure_tin(dem, corners, rows, coverable)
    assert measured.max_error <= tolerance
    assert measured.n_outside_triangles == 0
    return corners, rows


def feature_count(path):
    dataset = ogr.Open(str(path))  # kept: its layer dies with it
    return dataset.GetLayer(0).GetFeatureCount()


def read_band(path):
    """Band 1 of the raster ``path`` and its nodata value."""
    dataset = gdal.Open(str(path))  # kept: its band dies with it
    band = dataset.GetRasterBand(1)
    return band.ReadAsArray(), band.GetNoDataValue()


def ramp_span(path):
    """``(minimumValue, maximumValue)`` of the colour ramp of the style file ``path``."""
    body = Path(path).read_text(encoding="utf-8").partition("\n")[2]  # after the doctype
    shader = next(ElementTree.fromstring(body).iter("colorrampshader"))
    return float(shader.get("minimumValue")), float(shader.get("maximumValue"))


def digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def front_range_tin(tmp_path_factory):
    """The folder of the Front Range TIN at its test tolerance as ``simplify`` writes it: tin.gpkg,
    vertices.gpkg and tin.2dm."""
    folder = tmp_path_factory.mktemp("front_range_tin")
    output = folder / "tin.gpkg"
    argv = simplify_front_range(output, folder / "vertices.gpkg", "--mesh", folder / "tin.2dm", "--json", "--quiet")
    assert main([str(word) for word in argv]) == OK
    return folder


def test_simplify_writes_a_tin_within_tolerance_with_the_cores_vertices(capsys, tmp_path):
    output, vertices, mesh = tmp_path / "tin.gpkg", tmp_path / "vertices.gpkg", tmp_path / "tin.2dm"
    results = json_results(capsys, *simplify_front_range(output, vertices, "--mesh", mesh))

    assert set(results) == SIMPLIFY_RESULTS | {"OUTPUT_VERTICES", "OUTPUT_MESH"}
    assert (results["OUTPUT"], results["OUTPUT_VERTICES"], results["OUTPUT_MESH"]) == tuple(
        map(str, (output, vertices, mesh))
    )
    core = core_run(FRONT_RANGE, tolerance=FRONT_RANGE_TOLERANCE).tin
    assert results["VERTEX_COUNT"] == len(core.vertices) and results["TRIANGLE_COUNT"] == len(core.triangles)
    assert results["TILE_COUNT"] == 1 and results["MAX_ERROR"] == pytest.approx(core.max_error)
    # The layers are named after their files, as the algorithm names them.
    assert data_layers(output) == ["tin"] and data_layers(vertices) == ["vertices"]
    # Each with the algorithm's default style, stored as QGIS stores it.
    assert default_styles(output) == {"tin": shipped_style("tin_slope.qml")}
    assert default_styles(vertices) == {"vertices": shipped_style("tin_vertices.qml")}
    corners, rows = assert_within(FRONT_RANGE, output, FRONT_RANGE_TOLERANCE)
    assert len(corners) == results["TRIANGLE_COUNT"]
    assert list(rows[0]) == TIN_FIELDS
    assert feature_count(vertices) == results["VERTEX_COUNT"]
    lines = mesh.read_text().splitlines()
    assert sum(line.startswith("ND ") for line in lines) == results["VERTEX_COUNT"]
    assert sum(line.startswith("E3T ") for line in lines) == results["TRIANGLE_COUNT"]


def test_simplify_takes_the_cores_choices_as_the_algorithm_does(capsys, tmp_path):
    output = tmp_path / "marsh.gpkg"
    options = dict(tolerance=TIDAL_MARSH_TOLERANCE, method="greedy", nodata_mode="holes")
    results = json_results(
        capsys,
        "simplify",
        TIDAL_MARSH,
        "-e",
        TIDAL_MARSH_TOLERANCE,
        "--method",
        "greedy",
        "--nodata-mode",
        "holes",
        "-o",
        output,
    )

    core = core_run(TIDAL_MARSH, **options).tin
    assert results["VERTEX_COUNT"] == len(core.vertices)
    corners, rows = read_tin(output)
    measured = measure_tin(TIDAL_MARSH, corners, rows, coverable=read_dem(TIDAL_MARSH).valid)
    assert measured.max_error <= TIDAL_MARSH_TOLERANCE and measured.n_not_coverable == 0
    assert not any(row["over_void"] for row in rows), "holes: no triangle over nodata"


def test_a_tiled_run_streams_a_conforming_tin_within_tolerance(capsys, tmp_path):
    output, vertices = tmp_path / "tiled.gpkg", tmp_path / "tiled_vertices.gpkg"
    status, out, err = run_cli(
        capsys, *simplify_front_range(output, vertices, "--tile-size", 64, "--workers", 1, "--json")
    )

    assert status == OK, err
    results = json.loads(out)
    assert set(results) == SIMPLIFY_RESULTS | {"OUTPUT_VERTICES"} and results["TILE_COUNT"] == 12
    assert "tiled run: a tile size of 64 cells was given" in err
    core = core_run(FRONT_RANGE, tolerance=FRONT_RANGE_TOLERANCE, tile_size=64, workers=1).tin
    assert (results["VERTEX_COUNT"], results["TRIANGLE_COUNT"]) == (core.n_vertices, core.n_triangles)
    corners, rows = assert_within(FRONT_RANGE, output, FRONT_RANGE_TOLERANCE)
    assert len(rows) == results["TRIANGLE_COUNT"]
    grid = read_dem(FRONT_RANGE)
    x0, dx, _, y0, _, dy = grid.geotransform
    triangles = np.array([[row["v1"], row["v2"], row["v3"]] for row in rows])
    xyz = np.zeros((results["VERTEX_COUNT"], 3))
    xyz[triangles.ravel()] = corners.reshape(-1, 3)
    cols, grid_rows = (np.rint((xyz[:, 0] - x0) / dx - 0.5), np.rint((xyz[:, 1] - y0) / dy - 0.5))
    defects = conformity_defects(cols.astype(np.int64), grid_rows.astype(np.int64), triangles)
    assert not any(defects.values()), defects
    assert feature_count(vertices) == results["VERTEX_COUNT"]
    # Streamed tile by tile, styled as a whole run's layers are.
    assert default_styles(output) == {"tiled": shipped_style("tin_slope.qml")}
    assert default_styles(vertices) == {"tiled_vertices": shipped_style("tin_vertices.qml")}


def test_bad_usage_exits_with_2_and_argparses_message(capsys, tmp_path):
    output = tmp_path / "tin.gpkg"
    for argv, says in (
        (["simplify", FRONT_RANGE, "-o", output], "-e/--tolerance"),
        (["simplify", FRONT_RANGE, "-e", "ten", "-o", output], "invalid float value"),
        (["simplify", FRONT_RANGE, "-e", 1, "-o", output, "--method", "fastest"], "invalid choice"),
        (["remove-extrema", FRONT_RANGE, "-o", tmp_path / "r.tif"], "one of the arguments -u/--uncertainty"),
        (["tile", FRONT_RANGE], "invalid choice"),
        ([], "COMMAND"),
    ):
        status, out, err = run_cli(capsys, *argv)
        assert status == BAD_USAGE and says in err and not out, argv
    assert not output.exists()


def test_help_for_the_tool_and_every_subcommand(capsys):
    status, out, _ = run_cli(capsys, "--help")
    assert status == OK
    for command in ("simplify", "report", "remove-extrema", "sample", "tiles"):
        assert command in out
        status, out_command, _ = run_cli(capsys, command, "--help")
        assert status == OK and "--json" in out_command and "DEM" in out_command, command
    _, out, _ = run_cli(capsys, "simplify", "--help")
    # The choices are the core's keys, with the core's defaults.
    assert "{optimized,greedy,partition,auto,smallest}" in out and "{outline,holes,fill}" in out
    assert "(default: smallest)" in out and "(default: 0.25)" in out


@pytest.mark.parametrize(
    "tolerance, says", [("0", "the tolerance ε must be a positive number"), ("nan", "the tolerance ε must be")]
)
def test_a_bad_tolerance_fails_with_one_line(capsys, tmp_path, tolerance, says):
    status, out, err = run_cli(capsys, "simplify", FRONT_RANGE, "-e", tolerance, "-o", tmp_path / "tin.gpkg")

    assert status == FAILED and not out
    assert err.startswith(f"dem-simplifier: error: {says}") and err.count("\n") == 1, err
    assert "Traceback" not in err and list(tmp_path.iterdir()) == []


def test_a_missing_dem_or_an_unwritable_destination_fails_with_one_line(capsys, tmp_path):
    status, _, err = run_cli(capsys, "simplify", tmp_path / "nowhere.tif", "-e", 1, "-o", tmp_path / "tin.gpkg")
    assert status == FAILED and err.count("\n") == 1
    assert err.startswith("dem-simplifier: error: not a raster GDAL can read") and "nowhere.tif" in err

    missing = tmp_path / "no_such_folder" / "tin.gpkg"
    status, _, err = run_cli(capsys, "simplify", FRONT_RANGE, "-e", FRONT_RANGE_TOLERANCE, "-o", missing, "-q")
    assert status == FAILED and err.count("\n") == 1
    assert "no_such_folder does not exist" in err and "create it or choose another output" in err

    status, _, err = run_cli(capsys, "sample", FRONT_RANGE, "-o", tmp_path / "points.shp")
    assert status == FAILED and "is not a GeoPackage: give a .gpkg file" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "module, options, says",
    [
        ("clarabel", ["--realism", "area"], "needs the cone solver Clarabel, which is not installed"),
        ("distributed", ["--dask-scheduler", "tcp://127.0.0.1:1"], "a Dask scheduler needs dask.distributed"),
    ],
)
def test_a_missing_optional_package_fails_before_any_work(capsys, tmp_path, monkeypatch, module, options, says):
    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    status, out, err = run_cli(capsys, "simplify", FRONT_RANGE, "-e", 20, "-o", tmp_path / "tin.gpkg", *options, "-q")

    assert status == FAILED and not out
    assert err.startswith("dem-simplifier: error: ") and says in err and err.count("\n") == 1, err
    assert "pip install" in err, "the message says how to install it"
    assert list(tmp_path.iterdir()) == []


def test_a_failed_run_leaves_the_existing_destination_as_it_was(capsys, tmp_path, front_range_tin):
    output = tmp_path / "tin.gpkg"
    output.write_bytes((front_range_tin / "tin.gpkg").read_bytes())
    before = digest(output)
    # The triangles are written, then the vertices cannot be: the run publishes neither.
    missing = tmp_path / "no_such_folder" / "vertices.gpkg"
    for tiled in ([], ["--tile-size", "64", "--workers", "1"]):
        status, _, err = run_cli(
            capsys, "simplify", FRONT_RANGE, "-e", 50, "-o", output, "--vertices", missing, "-q", *tiled
        )
        assert status == FAILED and "no_such_folder does not exist" in err
        assert digest(output) == before
        assert sorted(path.name for path in tmp_path.iterdir()) == ["tin.gpkg"], "no staged file left behind"


def test_ctrl_c_cancels_the_run_and_writes_nothing(capsys, tmp_path, monkeypatch, front_range_tin):
    from dem_simplifier.core.cli.console import Console

    output = tmp_path / "tin.gpkg"
    output.write_bytes((front_range_tin / "tin.gpkg").read_bytes())
    before = digest(output)

    def interrupted(self, percent):
        if percent >= 50:
            raise KeyboardInterrupt

    monkeypatch.setattr(Console, "progress", interrupted)
    status, out, err = run_cli(capsys, "simplify", FRONT_RANGE, "-e", FRONT_RANGE_TOLERANCE, "-o", output)

    assert status == FAILED and not out
    assert err.strip() == "dem-simplifier: error: cancelled (Ctrl-C): no output was written"
    assert digest(output) == before and sorted(path.name for path in tmp_path.iterdir()) == ["tin.gpkg"]


def test_layers_added_to_an_existing_geopackage(capsys, tmp_path, front_range_tin):
    output = tmp_path / "both.gpkg"
    output.write_bytes((front_range_tin / "tin.gpkg").read_bytes())
    results = json_results(capsys, "sample", FRONT_RANGE, "--stride", 8, "-o", f"{output}|layername=samples")

    assert results == {"OUTPUT": f"{output}|layername=samples"}
    assert data_layers(output) == ["tin", "samples"]


def test_report_measures_a_tin_as_the_core_does(capsys, tmp_path, front_range_tin):
    tin, error = front_range_tin / "tin.gpkg", tmp_path / "error.tif"
    results = json_results(
        capsys, "report", FRONT_RANGE, tin, "-e", FRONT_RANGE_TOLERANCE, "-o", error, "--html", tmp_path / "r.html"
    )

    assert set(results) == {"OUTPUT_ERROR", "OUTPUT_HTML", *REPORT_NUMBERS}
    corners, _ = read_tin(tin)
    vertices, triangles, _ = tin_from_corners(corners)
    core = core_measure_tin(read_dem(FRONT_RANGE), vertices, triangles)
    for name, value in (
        ("MAX_ERROR", core.max_error),
        ("RMSE", core.rmse),
        ("VERTEX_COUNT", core.vertex_count),
        ("TRIANGLE_COUNT", core.triangle_count),
        ("UNCOVERED_CELLS", core.n_uncovered),
    ):
        assert results[name] == pytest.approx(value), name
    assert results["MAX_ERROR"] <= FRONT_RANGE_TOLERANCE and results["NON_TRIANGLES"] == 0
    written, _ = read_band(error)
    np.testing.assert_array_equal(written, core.error.astype(np.float32))
    assert (tmp_path / "r.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    # The error raster's style beside it, its diverging ramp spanning ±ε as the algorithm's does.
    assert ramp_span(tmp_path / "error.qml") == (-FRONT_RANGE_TOLERANCE, FRONT_RANGE_TOLERANCE)


def test_remove_extrema_writes_the_cores_choice(capsys, tmp_path):
    output = tmp_path / "realistic.tif"
    results = json_results(capsys, "remove-extrema", FRONT_RANGE, "-u", 2, "-o", output)

    grid = read_dem(FRONT_RANGE)
    core = remove_extrema(grid, constant_intervals(grid.z, 2.0), dtype=np.float32)
    assert results == {
        "OUTPUT": str(output),
        "PITS_BEFORE": core.pits_before,
        "PITS_AFTER": core.pits_after,
        "PEAKS_BEFORE": core.peaks_before,
        "PEAKS_AFTER": core.peaks_after,
        "MAX_CHANGE": core.max_change,
        "MEAN_CHANGE": core.mean_change,
        "CELLS_CHANGED": core.cells_changed,
    }
    assert results["PITS_AFTER"] < results["PITS_BEFORE"]
    written, nodata = read_band(output)
    np.testing.assert_array_equal(written, core.z.astype(np.float32))
    assert nodata == -9999, "the input's nodata value"
    assert np.abs(written - grid.z).max() <= 2.0
    chosen = written[grid.valid]
    assert ramp_span(tmp_path / "realistic.qml") == (chosen.min(), chosen.max()), "the elevation ramp's span"


def test_sample_writes_the_cores_samples(capsys, tmp_path):
    output = tmp_path / "samples.gpkg"
    results = json_results(capsys, "sample", TIDAL_MARSH, "--stride", 5, "-o", output)

    assert results == {"OUTPUT": str(output)}
    core = sample_points(read_dem(TIDAL_MARSH), 5, edges=True)
    dataset = ogr.Open(str(output))  # kept: its layer dies with it
    layer = dataset.GetLayer("samples")
    points = np.array([feature.GetGeometryRef().GetPoint() for feature in layer])
    rows = [feature.items() for feature in layer]
    np.testing.assert_array_equal(points, np.column_stack([core.x, core.y, core.z]))
    assert [(row["row"], row["col"]) for row in rows] == list(zip(core.row.tolist(), core.col.tolist()))
    assert default_styles(output) == {"samples": shipped_style("sample_points.qml")}


def test_the_module_runs_as_a_command(tmp_path):
    output = tmp_path / "tin.gpkg"
    env = dict(os.environ, PYTHONPATH=PACKAGE_PARENT)
    command = [sys.executable, "-m", "dem_simplifier.core.cli", "simplify", str(FRONT_RANGE), "-e", "50"]
    completed = subprocess.run(
        [*command, "-o", str(output), "--json"], capture_output=True, text=True, env=env, timeout=300
    )

    assert completed.returncode == OK, completed.stderr
    results = json.loads(completed.stdout)
    assert set(results) == SIMPLIFY_RESULTS and results["MAX_ERROR"] <= 50
    assert "\r" not in completed.stderr, "no progress bar when stderr is no terminal"
    assert_within(FRONT_RANGE, output, 50)
    failed = subprocess.run([*command[:-2], "-e", "-1", "-o", str(output)], capture_output=True, text=True, env=env)
    assert failed.returncode == FAILED and failed.stderr.startswith("dem-simplifier: error: the tolerance ε")
