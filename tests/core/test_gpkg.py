"""The direct GeoPackage writer: blobs, rows, extent, spatial index, replace/add, cancel."""

import sqlite3

import numpy as np
import pytest
from osgeo import ogr, osr

from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.gpkg import point_z_blobs, polygon_z_blobs, write_layer


def utm13():
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(32613)
    return srs.ExportToWkt()


def triangles(n, seed=0):
    rng = np.random.default_rng(seed)
    base = rng.uniform(0, 5000, (n, 1, 3))
    return base + rng.uniform(0, 20, (n, 3, 3))


def columns(n):
    aspect = np.linspace(0, 359, n)
    aspect[::7] = np.nan
    patch = np.ma.masked_less(np.arange(n) % 5 - 1, 0)  # NULL outside a patch
    return [("tri_id", np.arange(n)), ("max_error", np.linspace(0, 1, n)), ("aspect_deg", aspect), ("patch_id", patch)]


def write(path, name, corners, replace_file=True, **options):
    return write_layer(
        path, name, utm13(), "PolygonZ", columns(len(corners)), lambda srs_id, part: polygon_z_blobs(srs_id, corners[part]),
        replace_file, **options,
    )


def test_rows_read_back_as_written(tmp_path):
    corners = triangles(70_000)  # three batches of rows, a three-level R-tree
    layer_id = write(tmp_path / "t.gpkg", "tin", corners)
    assert layer_id == f"{tmp_path / 't.gpkg'}|layername=tin"
    dataset = ogr.Open(str(tmp_path / "t.gpkg"))  # the layer lives as long as its dataset
    layer = dataset.GetLayerByName("tin")
    assert layer.GetFeatureCount() == len(corners) and layer.GetGeomType() == ogr.wkbPolygon25D
    assert layer.GetSpatialRef().GetAuthorityCode(None) == "32613"
    xs, ys = corners[:, :, 0], corners[:, :, 1]
    np.testing.assert_allclose(layer.GetExtent(), (xs.min(), xs.max(), ys.min(), ys.max()))
    for fid in (1, 2, 7, 8, 69_999, 70_000):
        feature = layer.GetFeature(fid)
        ring = feature.GetGeometryRef().GetGeometryRef(0)
        np.testing.assert_array_equal(ring.GetPoints(), np.concatenate([corners[fid - 1], corners[fid - 1, :1]]))
        assert feature["tri_id"] == fid - 1
        assert feature["aspect_deg"] is None if (fid - 1) % 7 == 0 else feature["aspect_deg"] == columns(70_000)[2][1][fid - 1]
        assert feature["patch_id"] is None if (fid - 1) % 5 == 0 else feature["patch_id"] == (fid - 1) % 5 - 1


def test_spatial_index_is_valid_and_finds_what_a_scan_finds(tmp_path):
    corners = triangles(20_000, seed=1)
    write(tmp_path / "t.gpkg", "tin", corners)
    with sqlite3.connect(tmp_path / "t.gpkg") as connection:
        assert connection.execute("SELECT rtreecheck('rtree_tin_geom')").fetchone() == ("ok",)
    dataset = ogr.Open(str(tmp_path / "t.gpkg"))
    layer = dataset.GetLayerByName("tin")
    layer.SetSpatialFilterRect(1000, 1000, 1400, 1300)
    found = sorted(feature.GetFID() for feature in layer)
    xs, ys = corners[:, :, 0], corners[:, :, 1]
    hit = (xs.min(axis=1) <= 1400) & (xs.max(axis=1) >= 1000) & (ys.min(axis=1) <= 1300) & (ys.max(axis=1) >= 1000)
    assert found == (np.flatnonzero(hit) + 1).tolist() and found


def test_points_and_a_layer_added_beside_another(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(10))
    xyz = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.5]])
    write_layer(path, "vertices", "", "PointZ", [("z", xyz[:, 2])], lambda s, part: point_z_blobs(s, xyz[part]), False)
    dataset = ogr.Open(str(path))
    assert sorted(layer.GetName() for layer in dataset) == ["tin", "vertices"]
    points = [feature.GetGeometryRef().GetPoint() for feature in dataset.GetLayerByName("vertices")]
    assert points == [tuple(p) for p in xyz]
    # Writing a layer again replaces it, and only it.
    write(path, "tin", triangles(3), replace_file=False)
    dataset = ogr.Open(str(path))
    assert dataset.GetLayerByName("tin").GetFeatureCount() == 3 and dataset.GetLayerByName("vertices").GetFeatureCount() == 2


def test_cancel_rolls_back_every_row(tmp_path):
    polls = []
    with pytest.raises(Cancelled):
        write(tmp_path / "t.gpkg", "tin", triangles(40_000), is_cancelled=lambda: polls.append(1) or len(polls) > 1)
    assert list(tmp_path.iterdir()) == []  # no file: a new file appears only complete


def test_an_unwritable_place_is_refused(tmp_path):
    with pytest.raises(ValueError, match="cannot write"):
        write(tmp_path / "missing" / "t.gpkg", "tin", triangles(3))
