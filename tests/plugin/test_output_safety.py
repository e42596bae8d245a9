"""Nothing lost, ever: the algorithms' outputs replace the old files only whole and together,
never overwrite an input, are locked against a second run, and fail with a message that names
the problem and the fix — through processing.run, and killed or on a full disk through qgis_process."""

import json
import os
import resource
import shutil
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from gpkg_checks import data_layers
from immutable_files import immutable
from osgeo import gdal, ogr
from process_checks import launched
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE
from terrain import fractal_terrain

from dem_simplifier.core.gpkg import LayerWriter, polygon_z_blobs
from dem_simplifier.core.outputs import OutputSet, write_geotiff

SIMPLIFY = "demsimplifier:simplifydem"


@pytest.fixture
def dem(tmp_path):
    """A copy of the Front Range DEM, so that a test that lost it would lose nothing real."""
    path = tmp_path / "dem.tif"
    shutil.copyfile(FRONT_RANGE, path)
    return path


def simplify(run, dem, output, **parameters):
    return run(
        SIMPLIFY,
        {"INPUT": str(dem), "BAND": 1, "TOLERANCE": FRONT_RANGE_TOLERANCE, "OUTPUT": str(output), **parameters},
    )


def leftovers(folder):
    """What a run may leave in ``folder`` besides its outputs: private folders, lock files."""
    return sorted(p.name for p in Path(folder).iterdir() if p.name.startswith("."))


def checksum(path):
    dataset = gdal.Open(str(path))  # the band lives as long as its dataset
    return dataset.GetRasterBand(1).Checksum()


def feature_count(path):
    dataset = ogr.Open(str(path))
    return dataset.GetLayer(0).GetFeatureCount()


@pytest.fixture
def old_tin(run, dem, tmp_path):
    """A good TIN at tmp_path/tin.gpkg, and its bytes."""
    path = tmp_path / "tin.gpkg"
    simplify(run, dem, path)
    return path, path.read_bytes()


@pytest.mark.parametrize("tiled", [False, True], ids=["whole", "tiled"])
@pytest.mark.parametrize("later", ["OUTPUT_VERTICES", "OUTPUT_MESH"])
def test_a_failing_later_output_leaves_the_old_tin_byte_identical(run, dem, tmp_path, old_tin, later, tiled):
    from qgis.core import QgsProcessingException

    path, old = old_tin
    missing = tmp_path / "missing" / ("vertices.gpkg" if later == "OUTPUT_VERTICES" else "tin.2dm")
    options = {"TILE_SIZE": 64, "WORKERS": 1} if tiled else {}
    with pytest.raises(QgsProcessingException, match=r"missing does not exist: create it or choose another output"):
        simplify(run, dem, path, TOLERANCE=5.0, **{later: str(missing)}, **options)
    assert path.read_bytes() == old
    assert leftovers(tmp_path) == []


def test_a_new_tin_replaces_the_old_one_whole_with_its_vertices_and_mesh(run, dem, tmp_path, old_tin):
    path, old = old_tin
    results = simplify(
        run, dem, path, TOLERANCE=5.0, OUTPUT_VERTICES=str(tmp_path / "v.gpkg"), OUTPUT_MESH=str(tmp_path / "tin.2dm")
    )
    assert path.read_bytes() != old and feature_count(path) == results["TRIANGLE_COUNT"]
    assert feature_count(tmp_path / "v.gpkg") == results["VERTEX_COUNT"]
    assert (tmp_path / "tin.2dm").read_text().count("\nE3T ") == results["TRIANGLE_COUNT"]
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize(
    "algorithm, parameter",
    [
        (SIMPLIFY, "OUTPUT"),
        (SIMPLIFY, "OUTPUT_MESH"),
        ("demsimplifier:removeextrema", "OUTPUT"),
        ("demsimplifier:tinerror", "OUTPUT_ERROR"),
        ("demsimplifier:tinerror", "OUTPUT_HTML"),
    ],
)
@pytest.mark.parametrize("through_link", [False, True], ids=["path", "symlink"])
def test_an_output_over_the_input_dem_is_refused_before_any_work(
    run, dem, tmp_path, old_tin, algorithm, parameter, through_link, recording_feedback
):
    from qgis.core import QgsProcessingException

    original = dem.read_bytes()
    target = dem
    if through_link:
        target = tmp_path / "link.tif"
        target.symlink_to(dem)
    inputs = {"DEM" if algorithm.endswith("tinerror") else "INPUT": str(dem), "BAND": 1}
    if algorithm == SIMPLIFY:
        inputs["TOLERANCE"] = FRONT_RANGE_TOLERANCE
        inputs["OUTPUT"] = str(tmp_path / "new.gpkg")
    elif algorithm.endswith("tinerror"):
        inputs.update(TIN=str(old_tin[0]), OUTPUT_ERROR=str(tmp_path / "error.tif"))
    with pytest.raises(QgsProcessingException, match="would overwrite the input DEM.*: choose another file"):
        run(algorithm, {**inputs, parameter: str(target)}, feedback=recording_feedback)
    assert dem.read_bytes() == original
    assert not recording_feedback.infos  # refused before the work
    assert not (tmp_path / "new.gpkg").exists() and not (tmp_path / "error.tif").exists()


def test_two_outputs_into_one_file_are_refused(run, dem, tmp_path, old_tin):
    from qgis.core import QgsProcessingException

    path, old = old_tin
    with pytest.raises(QgsProcessingException, match="TIN and TIN vertices both write .*tin.gpkg"):
        simplify(run, dem, path, OUTPUT_VERTICES=str(path))
    assert path.read_bytes() == old


def test_a_geopackage_raster_input_may_take_a_tin_layer_but_is_never_replaced(run, tmp_path):
    from qgis.core import QgsProcessingException

    package = tmp_path / "terrain.gpkg"
    gdal.Translate(str(package), str(FRONT_RANGE), format="GPKG", creationOptions=["RASTER_TABLE=dem"])
    old = checksum(package)
    with pytest.raises(QgsProcessingException, match="would overwrite the input DEM"):
        simplify(run, package, package)
    results = simplify(run, package, f"ogr:dbname='{package}' table=\"tin\" (geom)")
    assert checksum(package) == old
    assert ogr.Open(str(package)).GetLayerByName("tin").GetFeatureCount() == results["TRIANGLE_COUNT"]
    assert leftovers(tmp_path) == []


def test_a_layer_added_to_an_existing_geopackage_replaces_only_its_own_layer(run, dem, tmp_path, old_tin):
    from qgis.core import QgsProcessingException

    path, _ = old_tin
    layer = f"ogr:dbname='{path}' table=\"second\" (geom)"
    first = simplify(run, dem, layer)
    with pytest.raises(QgsProcessingException, match="does not exist"):
        simplify(run, dem, layer, TOLERANCE=5.0, OUTPUT_MESH=str(tmp_path / "missing" / "t.2dm"))
    dataset = ogr.Open(str(path))
    assert sorted(data_layers(path)) == ["second", "tin"]
    assert dataset.GetLayerByName("second").GetFeatureCount() == first["TRIANGLE_COUNT"]
    dataset = None
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize(
    "stem", ["gpkg_tin", "-tin", "(copy) tin", "$(touch x)", ";tin", "`tin`", 'a"b', "a b", "été", "1tin"]
)
@pytest.mark.parametrize("algorithm", [SIMPLIFY, "demsimplifier:sampledem"])
def test_any_file_name_gives_a_readable_layer(run, dem, tmp_path, stem, algorithm):
    path = tmp_path / f"{stem}.gpkg"
    parameters = {"INPUT": str(dem), "BAND": 1, "OUTPUT": str(path)}
    if algorithm == SIMPLIFY:
        parameters["TOLERANCE"] = FRONT_RANGE_TOLERANCE
    else:
        parameters["STRIDE"] = 8
    results = run(algorithm, parameters)
    assert len(data_layers(path)) == 1
    dataset = ogr.Open(str(path))
    count = results["TRIANGLE_COUNT"] if algorithm == SIMPLIFY else 19 * 31
    assert dataset.GetLayer(0).GetFeatureCount() == count
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["dem.tif", path.name])


def test_a_second_run_writing_the_same_file_fails_and_the_first_completes(run, dem, tmp_path):
    from qgis.core import QgsProcessingException

    path = tmp_path / "tin.gpkg"
    with OutputSet() as first:  # another run, in the middle of writing tin.gpkg
        staged = first.stage(path)
        shutil.copyfile(FRONT_RANGE, staged)
        with pytest.raises(QgsProcessingException, match="Another run is writing .*tin.gpkg: wait for it to finish"):
            simplify(run, dem, path)
    assert path.read_bytes() == FRONT_RANGE.read_bytes()
    assert leftovers(tmp_path) == []


def test_a_cancelled_shapefile_leaves_every_old_sidecar_and_a_new_one_replaces_them(run, dem, tmp_path):
    from qgis.core import QgsProcessingException, QgsProcessingFeedback

    path = tmp_path / "samples.shp"
    first = run("demsimplifier:sampledem", {"INPUT": str(dem), "BAND": 1, "STRIDE": 4, "OUTPUT": str(path)})
    assert first["OUTPUT"] == str(path)
    old = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.stem == "samples"}
    assert {".shp", ".shx", ".dbf", ".prj"} <= {Path(name).suffix for name in old}

    class CancelMidway(QgsProcessingFeedback):
        def setProgress(self, progress):
            super().setProgress(progress)
            if progress > 50:
                self.cancel()

    with pytest.raises(QgsProcessingException, match="Cancelled"):
        run(
            "demsimplifier:sampledem",
            {"INPUT": str(dem), "BAND": 1, "STRIDE": 1, "OUTPUT": str(path)},
            feedback=CancelMidway(),
        )
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.stem == "samples"} == old
    (tmp_path / "samples.qix").write_bytes(b"the old shapefile's spatial index")
    run("demsimplifier:sampledem", {"INPUT": str(dem), "BAND": 1, "STRIDE": 2, "OUTPUT": str(path)})
    assert feature_count(path) == 73 * 121
    assert not (tmp_path / "samples.qix").exists()
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize(
    "output, message",
    [
        ("missing/o.tif", "missing does not exist: create it"),
        ("o.asc", r"give it the extension \.tif"),
    ],
)
def test_a_raster_output_that_cannot_be_written_is_a_message(run, dem, tmp_path, output, message):
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException, match=message):
        run(
            "demsimplifier:removeextrema",
            {"INPUT": str(dem), "BAND": 1, "UNCERTAINTY": 1.0, "OUTPUT": str(tmp_path / output)},
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dem.tif"]


def test_outputs_follow_the_umask(run, dem, tmp_path):
    previous = os.umask(0o027)
    try:
        simplify(run, dem, tmp_path / "tin.gpkg", OUTPUT_MESH=str(tmp_path / "tin.2dm"))
    finally:
        os.umask(previous)
    for name in ("tin.gpkg", "tin.2dm"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o640, name


def wait_for(condition, process, seconds=120):
    deadline = time.monotonic() + seconds
    while not condition():
        assert process.poll() is None, "the run ended before the moment the test waits for"
        assert time.monotonic() < deadline, "the moment the test waits for did not come"
        time.sleep(0.02)


@pytest.fixture(scope="module")
def large_dem(tmp_path_factory):
    """A 1025² fractal DEM: at ε = 0.5 the tiled run writes for a good while."""
    path = tmp_path_factory.mktemp("large") / "fractal.tif"
    write_geotiff(path, fractal_terrain(1025, seed=4), (0.0, 10.0, 0.0, 10250.0, 0.0, -10.0))
    return path


def test_a_killed_qgis_process_leaves_the_old_tin_and_the_next_run_cleans_up(
    qgis_process, dem, large_dem, tmp_path, old_tin
):
    path, old = old_tin
    with launched():
        process = qgis_process(
            SIMPLIFY, f"INPUT={large_dem}", "BAND=1", "TOLERANCE=0.5", f"OUTPUT={path}", "TILE_SIZE=128", "WORKERS=1"
        )
    try:
        wait_for(lambda: any(name.endswith(".tmp") for name in leftovers(tmp_path)), process)
        time.sleep(1.0)  # well into the writing of tiles
        assert process.poll() is None
    finally:
        process.send_signal(signal.SIGKILL)
        process.communicate()
    assert path.read_bytes() == old
    assert feature_count(path) > 0
    completed = qgis_process(SIMPLIFY, f"INPUT={dem}", "BAND=1", "TOLERANCE=5", f"OUTPUT={path}")
    assert completed.returncode == 0, completed.stderr
    assert feature_count(path) == json.loads(completed.stdout)["results"]["TRIANGLE_COUNT"]
    assert leftovers(tmp_path) == []


def test_a_qgis_process_run_writing_a_file_another_process_writes_fails_and_the_first_completes(
    qgis_process, dem, tmp_path
):
    path = tmp_path / "tin.gpkg"
    corners = np.random.default_rng(2).uniform(0, 100, (5000, 3, 3))
    with LayerWriter(path, "tin", "", "PolygonZ", [], True) as first:  # another process, writing tin.gpkg
        first.append(polygon_z_blobs(first.srs_id, corners), [])
        second = qgis_process(SIMPLIFY, f"INPUT={dem}", "BAND=1", "TOLERANCE=5", f"OUTPUT={path}")
        assert second.returncode != 0
        assert "Another run is writing" in second.stderr and "wait for it to finish" in second.stderr
        assert not path.exists()
    assert feature_count(path) == len(corners)
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("kind", ["raster", "geopackage"])
def test_a_full_disk_is_a_message_and_the_old_file_stays(qgis_process, dem, tmp_path, kind):
    noise = np.random.default_rng(1).normal(size=(700, 700))
    write_geotiff(tmp_path / "noise.tif", noise, (0.0, 1.0, 0.0, 700.0, 0.0, -1.0))
    if kind == "raster":
        output = tmp_path / "realistic.tif"
        write_geotiff(output, noise[:10, :10], (0.0, 1.0, 0.0, 10.0, 0.0, -1.0))
        arguments = (
            "demsimplifier:removeextrema",
            f"INPUT={tmp_path / 'noise.tif'}",
            "BAND=1",
            "UNCERTAINTY=0.01",
            f"OUTPUT={output}",
        )
    else:
        output = tmp_path / "tin.gpkg"  # (a 2DM mesh on a full disk: tests/core/test_outputs.py)
        output.write_bytes(b"the good old result")
        arguments = (SIMPLIFY, f"INPUT={tmp_path / 'noise.tif'}", "BAND=1", "TOLERANCE=2", f"OUTPUT={output}")
    old = output.read_bytes()
    limit = 1 << 20  # each output is a few MB

    def full_disk():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    with launched(full_disk):
        process = qgis_process(*arguments)
    out, err = process.communicate(timeout=600)
    assert process.returncode != 0
    assert "Cannot write" in err and ("space" in err or "is full" in err), err
    assert "Traceback" not in out + err
    assert output.read_bytes() == old
    assert leftovers(tmp_path) == []


def test_an_immutable_old_output_is_a_message_not_a_traceback(run, dem, tmp_path, old_tin):
    from qgis.core import QgsProcessingException

    path, old = old_tin
    with immutable(path), pytest.raises(QgsProcessingException, match="the file is protected .*lift the protection"):
        simplify(run, dem, path, TOLERANCE=5.0)
    assert path.read_bytes() == old
    assert leftovers(tmp_path) == []


def test_two_layers_into_a_geopackage_that_does_not_exist_are_refused_before_the_work(run, dem, tmp_path):
    from qgis.core import QgsProcessingException

    package = tmp_path / "new.gpkg"
    with pytest.raises(
        QgsProcessingException,
        match=r"TIN and TIN vertices both write into .*new\.gpkg, which does "
        r"not exist yet: give each its own file",
    ):
        simplify(
            run,
            dem,
            f"ogr:dbname='{package}' table=\"tin\" (geom)",
            OUTPUT_VERTICES=f"ogr:dbname='{package}' table=\"vertices\" (geom)",
        )
    assert not package.exists() and leftovers(tmp_path) == []
