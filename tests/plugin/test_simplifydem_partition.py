"""The partition method (METHOD partition and auto) in simplifydem and simplifypoints, through
processing.run: the bound on what is written, the patch_id field, and what the log says."""

import numpy as np
import pytest
from osgeo import ogr, osr
from sample_dems import TIDAL_MARSH, TIDAL_MARSH_TOLERANCE
from terrain import synthetic_city

from dem_simplifier.core.points.evaluate import evaluate_point_tin
from dem_simplifier.core.report.tin_error import measure_tin, tin_from_corners
from dem_simplifier.core.sampling import read_dem

PARTITION, AUTO = 2, 3


def _triangles(path):
    """Corners (m, 3, 3) and patch ids (None for NULL) of a written TIN layer."""
    dataset = ogr.Open(str(path).partition("|")[0])
    layer = dataset.GetLayer(0)
    corners, patch = [], []
    for feature in layer:
        ring = feature.GetGeometryRef().GetGeometryRef(0)
        corners.append([ring.GetPoint(i) for i in range(3)])
        patch.append(feature.GetField("patch_id"))
    return np.array(corners), patch


def _city_geotiff(make_geotiff):
    return make_geotiff(
        "city.tif", synthetic_city(96, seed=3), geotransform=(300_000.0, 1.0, 0.0, 6_400_000.0, 0.0, -1.0)
    )


@pytest.mark.parametrize("method", [PARTITION, AUTO])
def test_city_within_tolerance_with_planar_patches(run, tmp_path, make_geotiff, recording_feedback, method):
    dem = _city_geotiff(make_geotiff)
    results = run(
        "demsimplifier:simplifydem",
        {
            "INPUT": str(dem),
            "BAND": 1,
            "TOLERANCE": 0.2,
            "METHOD": method,
            "OUTPUT": str(tmp_path / "tin.gpkg"),
        },
        feedback=recording_feedback,
    )
    corners, patch = _triangles(results["OUTPUT"])
    vertices, triangles, flat = tin_from_corners(corners)
    measured = measure_tin(read_dem(dem), vertices, triangles)
    assert flat == 0 and measured.max_error <= 0.2 and measured.n_uncovered == 0
    assert results["MAX_ERROR"] <= 0.2 and results["TRIANGLE_COUNT"] == len(corners)
    # Triangles of one patch lie on one plane; gaps and refined triangles have no patch.
    assert None in patch and any(p is not None for p in patch)
    for patch_id in {p for p in patch if p is not None}:
        xyz = corners[[p == patch_id for p in patch]].reshape(-1, 3)
        design = np.column_stack([xyz[:, 0] - xyz[0, 0], xyz[:, 1] - xyz[0, 1], np.ones(len(xyz))])
        coefficients, *_ = np.linalg.lstsq(design, xyz[:, 2], rcond=None)
        assert np.abs(design @ coefficients - xyz[:, 2]).max() < 1e-6
    assert any(info.startswith("Partition:") for info in recording_feedback.infos)
    assert any(info.startswith("Automatic:") for info in recording_feedback.infos) == (method == AUTO)
    progress = recording_feedback.progress
    assert len(set(progress)) > 5 and progress == sorted(progress) and progress[-1] == 100


@pytest.mark.parametrize("stage", [5, 50])  # while finding patches and while refining the rest
def test_cancel_leaves_no_output(run, tmp_path, make_geotiff, stage):
    from qgis.core import QgsProcessingException, QgsProcessingFeedback

    dem = _city_geotiff(make_geotiff)
    feedback = QgsProcessingFeedback()
    feedback.progressChanged.connect(lambda progress: progress >= stage and feedback.cancel())
    with pytest.raises(QgsProcessingException, match="Cancelled"):
        run(
            "demsimplifier:simplifydem",
            {
                "INPUT": str(dem),
                "BAND": 1,
                "TOLERANCE": 0.2,
                "METHOD": AUTO,
                "OUTPUT": str(tmp_path / "tin.gpkg"),
                "OUTPUT_VERTICES": str(tmp_path / "vertices.gpkg"),
                "OUTPUT_MESH": str(tmp_path / "tin.2dm"),
            },
            feedback=feedback,
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["city.tif"]


def test_nodata_is_kept_out_as_simplifydem_does(run, tmp_path):
    results = run(
        "demsimplifier:simplifydem",
        {
            "INPUT": str(TIDAL_MARSH),
            "BAND": 1,
            "TOLERANCE": TIDAL_MARSH_TOLERANCE,
            "METHOD": PARTITION,
            "NODATA_MODE": 1,
            "OUTPUT": str(tmp_path / "tin.gpkg"),
        },
    )
    corners, _ = _triangles(results["OUTPUT"])
    vertices, triangles, _ = tin_from_corners(corners)
    measured = measure_tin(read_dem(TIDAL_MARSH), vertices, triangles)
    assert measured.max_error <= TIDAL_MARSH_TOLERANCE


def _write_points(path, x, y, z):
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(32633)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    layer = dataset.CreateLayer("points", srs, ogr.wkbPoint25D)
    for xi, yi, zi in zip(x, y, z):
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(f"POINT Z ({xi:.17g} {yi:.17g} {zi:.17g})"))
        layer.CreateFeature(feature)
    dataset = None
    return path


@pytest.mark.parametrize("method", [4, 0])  # partition, and automatic above the exact partition's limit
def test_points_on_a_grid_take_the_partition_method(run, tmp_path, recording_feedback, method):
    z = synthetic_city(48, seed=5)
    rows, cols = np.indices(z.shape)
    keep = (rows + 2 * cols) % 17 != 0  # a few grid nodes without a point
    x, y, values = 500_000 + 2.0 * cols[keep], 7_000_000 - 2.0 * rows[keep], z[keep]
    source = _write_points(tmp_path / "points.gpkg", x, y, values)
    results = run(
        "demsimplifier:simplifypoints",
        {
            "INPUT": str(source),
            "TOLERANCE": 0.2,
            "METHOD": method,
            "OUTPUT": str(tmp_path / "tin.gpkg"),
        },
        feedback=recording_feedback,
    )
    assert results["METHOD_USED"] == "partition"
    assert any(info.startswith("Partition:") for info in recording_feedback.infos)
    assert any(info.startswith("Automatic:") for info in recording_feedback.infos) == (method == 0)
    corners, patch = _triangles(results["OUTPUT"])
    vertices = corners.reshape(-1, 3)
    check = evaluate_point_tin(x, y, values, vertices, np.arange(len(vertices)).reshape(-1, 3))
    assert check.n_uncovered == 0 and check.max_error <= 0.2
    assert any(p is not None for p in patch) or method == 0  # automatic may leave them all to refinement


def test_scattered_points_are_refused_with_the_alternative(run, tmp_path):
    from qgis.core import QgsProcessingException

    rng = np.random.default_rng(1)
    x, y = rng.random(60) * 100, rng.random(60) * 100
    source = _write_points(tmp_path / "points.gpkg", x, y, np.sin(x / 9))
    with pytest.raises(QgsProcessingException, match="regular grid.*refinement"):
        run(
            "demsimplifier:simplifypoints",
            {
                "INPUT": str(source),
                "TOLERANCE": 0.1,
                "METHOD": 4,
                "OUTPUT": str(tmp_path / "tin.gpkg"),
            },
        )
