"""The direct GeoPackage writer: blobs, rows, extent, spatial index, replace/add, cancel."""

import sqlite3
import tracemalloc
from contextlib import closing

import numpy as np
import pytest
from osgeo import ogr, osr

from dem_simplifier.core.errors import Cancelled, OutputError
from dem_simplifier.core.gpkg import (
    ROWS_PER_BATCH,
    LayerStyle,
    LayerWriter,
    layer_name,
    point_z_blobs,
    polygon_z_blobs,
    write_layer,
    write_style,
)
from dem_simplifier.core.outputs import OutputSet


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
        path,
        name,
        utm13(),
        "PolygonZ",
        columns(len(corners)),
        lambda srs_id, part: polygon_z_blobs(srs_id, corners[part]),
        replace_file,
        **options,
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
        assert (
            feature["aspect_deg"] is None
            if (fid - 1) % 7 == 0
            else feature["aspect_deg"] == columns(70_000)[2][1][fid - 1]
        )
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


def str_packing(boxes, capacity):
    """Reference Sort-Tile-Recursive packing (Leutenegger et al. 1997) of ``boxes`` into nodes:
    slices of ``ceil(sqrt(nodes)) * capacity`` boxes by centre x, each cut into nodes of
    ``capacity`` boxes by centre y (ties by index); each node's boxes (indices) in ascending order."""
    n = len(boxes)
    per_slice = int(np.ceil(np.sqrt(-(-n // capacity)))) * capacity
    slice_of = np.empty(n, dtype=np.int64)
    slice_of[np.argsort(boxes[:, 0] + boxes[:, 1], kind="stable")] = np.arange(n) // per_slice
    order = np.lexsort((boxes[:, 2] + boxes[:, 3], slice_of))
    groups = []
    for number in range(slice_of.max() + 1):
        in_slice = order[slice_of[order] == number]
        groups += [np.sort(in_slice[k : k + capacity]) for k in range(0, len(in_slice), capacity)]
    return groups


def read_rtree(connection, rtree):
    """The nodes of an R-tree decoded from SQLite's node format, ``{nodeno: (depth, ids, boxes)}``
    (the depth is the root's only), and the cells a node holds."""
    cell = np.dtype([("id", ">i8"), ("box", ">f4", (4,))])
    nodes = {}
    for number, data in connection.execute(f"SELECT nodeno, data FROM {rtree}_node"):
        cells = np.frombuffer(data[4 : 4 + cell.itemsize * int.from_bytes(data[2:4], "big")], cell)
        nodes[number] = (
            int.from_bytes(data[0:2], "big"),
            cells["id"].astype(np.int64),
            cells["box"].astype(np.float32),
        )
    return nodes, (len(data) - 4) // cell.itemsize


@pytest.mark.parametrize("grid", [0.0, 50.0])  # 50: corners on a grid, so the sorts meet many ties
def test_spatial_index_is_str_packed_and_finds_every_triangle_by_its_envelope(tmp_path, grid):
    corners = triangles(6_000, seed=2)  # 118 leaves under 3 nodes under the root
    if grid:
        corners[:, :, :2] = np.round(corners[:, :, :2] / grid) * grid
    write(tmp_path / "t.gpkg", "tin", corners)
    xs, ys = corners[:, :, 0], corners[:, :, 1]
    with closing(sqlite3.connect(tmp_path / "t.gpkg")) as connection:
        assert connection.execute("SELECT rtreecheck('rtree_tin_geom')").fetchone() == ("ok",)
        # SQLite's own search finds each triangle by its envelope, in the tightest float32 box that holds it.
        for fid, envelope in enumerate(zip(xs.min(1), xs.max(1), ys.min(1), ys.max(1)), start=1):
            min_x, max_x, min_y, max_y = map(float, envelope)
            (box,) = connection.execute(
                "SELECT minx, miny, maxx, maxy FROM rtree_tin_geom "
                "WHERE minx <= ? AND maxx >= ? AND miny <= ? AND maxy >= ? AND id = ?",
                (max_x, min_x, max_y, min_y, fid),
            ).fetchall()
            lower, upper = np.float32(box[:2]), np.float32(box[2:])
            assert np.all(lower <= (min_x, min_y)) and np.all(np.nextafter(lower, np.float32(np.inf)) > (min_x, min_y))
            assert np.all(upper >= (max_x, max_y)) and np.all(np.nextafter(upper, np.float32(-np.inf)) < (max_x, max_y))
        nodes, capacity = read_rtree(connection, "rtree_tin_geom")
    # Node 1 is the root, then the levels top down, each level's nodes numbered in STR order.
    levels = [[1]]
    for _ in range(nodes[1][0]):
        levels.append(sorted(int(child) for number in levels[-1] for child in nodes[number][1]))
    assert [len(level) for level in levels] == [1, 3, 118]
    assert [number for level in levels for number in level] == list(range(1, len(nodes) + 1))
    # Bottom up, each level is the packing of the boxes below it: rowids in the leaves, then the
    # node numbers of the level below with the union of each node's boxes.
    ids = np.concatenate([nodes[number][1] for number in levels[-1]])
    assert sorted(ids) == list(range(1, len(corners) + 1))
    boxes = np.concatenate([nodes[number][2] for number in levels[-1]])[np.argsort(ids)]
    first_id = 1
    for level in reversed(levels):
        groups = str_packing(boxes, capacity)
        assert len(groups) == len(level)
        for number, group in zip(level, groups):
            np.testing.assert_array_equal(nodes[number][1], group + first_id)
            np.testing.assert_array_equal(nodes[number][2], boxes[group])
        boxes = np.array(
            [
                [box[:, 0].min(), box[:, 1].max(), box[:, 2].min(), box[:, 3].max()]
                for box in (boxes[g] for g in groups)
            ],
            dtype=np.float32,
        )
        first_id = level[0]


def commit_peak(path, n):
    """The Python-allocated peak (tracemalloc: numpy's arrays too) of a writer's commit after n rows."""
    corners, attributes = triangles(n), columns(n)
    with LayerWriter(path, "tin", utm13(), "PolygonZ", [(name, v.dtype) for name, v in attributes], True) as writer:
        for start in range(0, n, ROWS_PER_BATCH):
            part = slice(start, start + ROWS_PER_BATCH)
            writer.append(polygon_z_blobs(writer.srs_id, corners[part]), [v[part] for _, v in attributes])
        tracemalloc.start()
    try:
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_the_commit_holds_python_values_of_a_block_of_rows_not_of_the_layer(tmp_path):
    small, large = 20_000, 200_000
    growth = (commit_peak(tmp_path / "large.gpkg", large) - commit_peak(tmp_path / "small.gpkg", small)) / (
        large - small
    )
    # The bulk load's numpy arrays cost 16 bytes a row (the boxes) and its sort orders a few more;
    # a Python int costs 28 bytes and its list slot 8, so Python values for every row's R-tree
    # entry (its rowid and leaf) would cost more than 70.
    assert growth < 64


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
    assert (
        dataset.GetLayerByName("tin").GetFeatureCount() == 3
        and dataset.GetLayerByName("vertices").GetFeatureCount() == 2
    )


def test_cancel_rolls_back_every_row(tmp_path):
    polls = []
    with pytest.raises(Cancelled):
        write(tmp_path / "t.gpkg", "tin", triangles(40_000), is_cancelled=lambda: polls.append(1) or len(polls) > 1)
    assert list(tmp_path.iterdir()) == []  # no file: a new file appears only complete


def test_an_unwritable_place_is_refused(tmp_path):
    with pytest.raises(ValueError, match="cannot write"):
        write(tmp_path / "missing" / "t.gpkg", "tin", triangles(3))


@pytest.mark.parametrize("name", ['a"b', "a b", "été", "1tin", "copy) tin", "x'; DROP TABLE gpkg_contents; --"])
def test_layer_names_with_any_character_round_trip(tmp_path, name):
    path = tmp_path / "t.gpkg"
    write(path, name, triangles(5))
    write(path, name, triangles(4), replace_file=False)  # replaced in place, through the quoted SQL
    dataset = ogr.Open(str(path))
    assert [layer.GetName() for layer in dataset] == [name]
    assert dataset.GetLayerByName(name).GetFeatureCount() == 4
    with sqlite3.connect(path) as connection:
        assert connection.execute(
            f"SELECT rtreecheck('rtree_{name.replace(chr(39), 2 * chr(39))}_geom')"
        ).fetchone() == ("ok",)


@pytest.mark.parametrize(
    "stem, expected",
    [
        ("gpkg_tin", "layer_gpkg_tin"),
        ("-tin", "tin"),
        ("(copy) tin", "copy) tin"),
        ("$(rm -rf x)", "rm -rf x)"),
        (";tin", "tin"),
        ("`tin`", "tin`"),
        ('a"b', 'a"b'),
        ("été", "été"),
        ("1tin", "1tin"),
        ("---", "layer"),
    ],
)
def test_a_layer_name_from_any_file_name_is_one_gdal_accepts(tmp_path, stem, expected):
    assert layer_name(stem) == expected
    write(tmp_path / "t.gpkg", expected, triangles(2))
    assert ogr.Open(str(tmp_path / "t.gpkg")).GetLayer(0).GetName() == expected


@pytest.mark.parametrize("name", ["gpkg_tin", "-tin", "$(x)", ";x", "`x", ""])
def test_a_layer_name_gdal_refuses_is_a_clear_error(tmp_path, name):
    with pytest.raises(OutputError, match="cannot name a GeoPackage layer"):
        write(tmp_path / "t.gpkg", name, triangles(2))
    assert list(tmp_path.iterdir()) == []


def test_replacing_a_file_leaves_the_old_one_until_the_new_one_is_complete(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(10))
    old = path.read_bytes()
    with pytest.raises(RuntimeError):
        with LayerWriter(path, "tin", "", "PolygonZ", [], True) as writer:
            writer.append(polygon_z_blobs(writer.srs_id, triangles(3)), [])
            assert path.read_bytes() == old
            raise RuntimeError("a later output failed")
    assert path.read_bytes() == old and [p.name for p in tmp_path.iterdir()] == ["t.gpkg"]


def test_a_layer_added_to_an_existing_file_replaces_the_old_one_only_at_commit(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(10))
    write(path, "other", triangles(2), replace_file=False)
    with OutputSet() as outputs:
        write(path, "tin", triangles(3), replace_file=False, outputs=outputs)
        dataset = ogr.Open(str(path))
        assert dataset.GetLayerByName("tin").GetFeatureCount() == 10  # the old layer, until commit
        dataset = None
    dataset = ogr.Open(str(path))
    assert sorted((layer.GetName(), layer.GetFeatureCount()) for layer in dataset) == [("other", 2), ("tin", 3)]


def test_a_failed_layer_in_an_existing_file_leaves_every_layer_as_it_was(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(10))
    with pytest.raises(RuntimeError):
        with OutputSet() as outputs:
            write(path, "tin", triangles(3), replace_file=False, outputs=outputs)
            raise RuntimeError("a later output failed")
    dataset = ogr.Open(str(path))
    assert [(layer.GetName(), layer.GetFeatureCount()) for layer in dataset] == [("tin", 10)]
    assert [p.name for p in tmp_path.iterdir()] == ["t.gpkg"]  # no journal, no lock


def test_a_second_writer_of_the_same_geopackage_is_refused(tmp_path):
    path = tmp_path / "t.gpkg"
    with LayerWriter(path, "tin", "", "PolygonZ", [], True) as writer:
        writer.append(polygon_z_blobs(writer.srs_id, triangles(3)), [])
        with pytest.raises(OutputError, match="another run is writing"):
            write(path, "tin", triangles(5))
    assert ogr.Open(str(path)).GetLayer(0).GetFeatureCount() == 3


def test_a_geopackage_on_a_full_disk_is_a_clear_error_and_the_old_file_stays(tmp_path):
    import os
    import resource
    import signal
    import subprocess
    import sys
    from pathlib import Path

    import dem_simplifier

    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(10))
    old = path.read_bytes()

    def full_disk():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (1 << 20, 1 << 20))

    script = (
        "import sys, numpy as np\n"
        "from dem_simplifier.core.gpkg import polygon_z_blobs, write_layer\n"
        "corners = np.random.default_rng(0).uniform(0, 100, (200_000, 3, 3))\n"
        "try:\n"
        "    write_layer(sys.argv[1], 'tin', '', 'PolygonZ', [('v', np.arange(200_000))],\n"
        "                lambda s, part: polygon_z_blobs(s, corners[part]), True)\n"
        "except ValueError as error:\n"
        "    print(error); sys.exit(3)\n"
    )
    completed = subprocess.run(
        [sys.executable, "-c", script, str(path)],
        preexec_fn=full_disk,
        capture_output=True,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(Path(dem_simplifier.__path__[0]).parent)),
    )
    assert completed.returncode == 3, completed.stderr
    assert "is full" in completed.stdout and "left as it was" in completed.stdout
    assert path.read_bytes() == old and [p.name for p in tmp_path.iterdir()] == ["t.gpkg"]


def test_two_layers_of_one_run_added_to_one_file_and_a_killed_run_s_layer_removed(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(10))
    write(path, "tin__staged_0123abcd", triangles(1), replace_file=False)  # as a killed run leaves it
    with OutputSet() as outputs:
        write(path, "a", triangles(2), replace_file=False, outputs=outputs)
        write(path, "b", triangles(3), replace_file=False, outputs=outputs)
    dataset = ogr.Open(str(path))
    assert sorted((layer.GetName(), layer.GetFeatureCount()) for layer in dataset) == [("a", 2), ("b", 3), ("tin", 10)]


def test_a_new_file_does_not_inherit_the_old_one_s_journals(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(10))
    (tmp_path / "t.gpkg-wal").write_bytes(b"the old file's log")
    (tmp_path / "t.gpkg-shm").write_bytes(b"its index")
    write(path, "tin", triangles(4))
    assert [p.name for p in tmp_path.iterdir()] == ["t.gpkg"]
    assert ogr.Open(str(path)).GetLayer(0).GetFeatureCount() == 4


def layers_read_by_gdal(path):
    """Every layer of the GeoPackage ``path`` as GDAL reads it: per name, its features (fid,
    geometry as ISO WKB, fields) in fid order."""
    dataset = ogr.Open(str(path))
    content = {}
    for layer in dataset:
        content[layer.GetName()] = [
            (
                feature.GetFID(),
                bytes(feature.GetGeometryRef().ExportToIsoWkb()),
                tuple(feature.GetField(index) for index in range(feature.GetFieldCount())),
            )
            for feature in layer
        ]
    return content


def test_a_run_killed_while_adding_layers_leaves_the_old_layers_or_the_complete_new_ones(tmp_path):
    """kill -9 at random moments (seeded) of a run that replaces one layer of a GeoPackage and adds
    another: GDAL then reads exactly the old layers, or the old one kept and the two new ones."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    import dem_simplifier

    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(10))
    write(path, "other", triangles(5, seed=2), replace_file=False)
    old = layers_read_by_gdal(path)
    pristine = path.read_bytes()
    script = (
        "import sys, numpy as np\n"
        "from dem_simplifier.core.gpkg import point_z_blobs, polygon_z_blobs, write_layer\n"
        "from dem_simplifier.core.outputs import OutputSet\n"
        "rng = np.random.default_rng(3)\n"
        "corners, xyz = rng.uniform(0, 100, (150_000, 3, 3)), rng.uniform(0, 100, (50_000, 3))\n"
        "print('writing', flush=True)\n"
        "with OutputSet() as outputs:\n"
        "    write_layer(sys.argv[1], 'tin', '', 'PolygonZ', [('v', np.arange(150_000))],\n"
        "                lambda s, part: polygon_z_blobs(s, corners[part]), False, outputs=outputs)\n"
        "    write_layer(sys.argv[1], 'vertices', '', 'PointZ', [('z', xyz[:, 2])],\n"
        "                lambda s, part: point_z_blobs(s, xyz[part]), False, outputs=outputs)\n"
    )
    env = dict(os.environ, PYTHONPATH=str(Path(dem_simplifier.__path__[0]).parent))

    def run(kill_after=None):
        process = subprocess.Popen([sys.executable, "-c", script, str(path)], stdout=subprocess.PIPE, env=env)
        assert process.stdout.readline() == b"writing\n"
        start = time.monotonic()
        if kill_after is not None:
            time.sleep(kill_after)
            process.send_signal(signal.SIGKILL)
        process.wait()
        process.stdout.close()
        return process.returncode, time.monotonic() - start

    returncode, duration = run()
    assert returncode == 0
    new = layers_read_by_gdal(path)
    assert sorted(new) == ["other", "tin", "vertices"] and new["other"] == old["other"]
    assert len(new["tin"]) == 150_000 and len(new["vertices"]) == 50_000
    rng = np.random.default_rng(21)
    outcomes = []
    for kill_after in rng.uniform(0, 1.2 * duration, 12):
        path.write_bytes(pristine)
        returncode, _ = run(kill_after)
        # A lock file and SQLite's journal of the killed transaction, which the next reader rolls back.
        assert {p.name for p in tmp_path.iterdir()} <= {"t.gpkg", "t.gpkg-journal", ".t.gpkg.lock"}
        with closing(sqlite3.connect(path)) as connection:
            assert connection.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
        content = layers_read_by_gdal(path)
        assert content in (old, new), f"killed after {kill_after:.3f} s: layers {sorted(content)}"
        outcomes.append((returncode, "old" if content == old else "new"))
    assert (-signal.SIGKILL, "old") in outcomes, outcomes  # some kills struck before the commit


def schema_and_metadata(path, layer):
    """What describes ``layer`` in the GeoPackage ``path``: its tables, R-tree and triggers, and its
    rows in the metadata tables (with its SRS), the time it was made apart."""
    with closing(sqlite3.connect(path)) as db:
        schema = sorted(db.execute("SELECT type, name, tbl_name, sql FROM sqlite_master WHERE sql IS NOT NULL"))
        metadata = {
            table: db.execute(f"SELECT * FROM {table} WHERE table_name = ?", (layer,)).fetchall()
            for table in ("gpkg_geometry_columns", "gpkg_extensions", "gpkg_ogr_contents")
        }
        metadata["gpkg_contents"] = db.execute(
            "SELECT table_name, data_type, identifier, description, srs_id FROM gpkg_contents WHERE table_name = ?",
            (layer,),
        ).fetchall()
        metadata["srs"] = db.execute(
            "SELECT s.* FROM gpkg_spatial_ref_sys s JOIN gpkg_geometry_columns g USING (srs_id) WHERE g.table_name = ?",
            (layer,),
        ).fetchall()
    return schema, metadata


def test_a_layer_added_to_an_existing_file_is_made_as_gdal_makes_it(tmp_path):
    ours, gdal_s = tmp_path / "ours.gpkg", tmp_path / "gdal.gpkg"
    for path in (ours, gdal_s):
        write(path, "base", triangles(3))
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(2056)  # a CRS the file does not hold yet
    xyz = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.5]])
    write_layer(
        ours,
        "points",
        srs.ExportToWkt(),
        "PointZ",
        [("z", xyz[:, 2]), ("n", np.arange(2))],
        lambda s, part: point_z_blobs(s, xyz[part]),
        False,
    )
    dataset = ogr.Open(str(gdal_s), 1)
    layer = dataset.CreateLayer("points", srs, ogr.wkbPoint25D, ["GEOMETRY_NAME=geom", "FID=fid"])
    layer.CreateField(ogr.FieldDefn("z", ogr.OFTReal))
    layer.CreateField(ogr.FieldDefn("n", ogr.OFTInteger))
    for index, (x, y, z) in enumerate(xyz):
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(f"POINT Z ({x} {y} {z})"))
        feature["z"], feature["n"] = z, index
        layer.CreateFeature(feature)
    layer = dataset = None
    assert schema_and_metadata(ours, "points") == schema_and_metadata(gdal_s, "points")
    assert layers_read_by_gdal(ours) == layers_read_by_gdal(gdal_s)


def test_a_layer_is_added_to_a_geopackage_without_gdal_s_optional_tables(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "base", triangles(3))
    with closing(sqlite3.connect(path)) as connection:  # as a program other than GDAL may make it
        for (trigger,) in connection.execute(
            "SELECT name FROM sqlite_master WHERE sql LIKE '%gpkg_ogr_contents%' AND type = 'trigger'"
        ).fetchall():
            connection.execute(f'DROP TRIGGER "{trigger}"')
        connection.execute("DROP TABLE gpkg_ogr_contents")
        connection.execute("DROP TABLE gpkg_extensions")
        connection.commit()
    write(path, "tin", triangles(20), replace_file=False)
    dataset = ogr.Open(str(path))
    layer = dataset.GetLayerByName("tin")
    assert layer.GetFeatureCount() == 20 and layer.TestCapability(ogr.OLCFastSpatialFilter)
    with closing(sqlite3.connect(path)) as connection:
        assert connection.execute("SELECT rtreecheck('rtree_tin_geom')").fetchone() == ("ok",)
        assert connection.execute("PRAGMA integrity_check").fetchall() == [("ok",)]


# The table QGIS makes to store styles (its OGR provider's saveStyle, QGIS 3.22 with GDAL), as SQLite
# declares it.
QGIS_STYLE_COLUMNS = [
    ("id", "INTEGER"),
    ("f_table_catalog", "TEXT(256)"),
    ("f_table_schema", "TEXT(256)"),
    ("f_table_name", "TEXT(256)"),
    ("f_geometry_column", "TEXT(256)"),
    ("styleName", "TEXT(30)"),
    ("styleQML", "TEXT"),
    ("styleSLD", "TEXT"),
    ("useAsDefault", "BOOLEAN"),
    ("description", "TEXT"),
    ("owner", "TEXT(30)"),
    ("ui", "TEXT(30)"),
    ("update_time", "DATETIME"),
]
SLOPE = LayerStyle("slope", "<qgis>slope</qgis>", "<sld>slope</sld>", "graduated by slope")
POINTS = LayerStyle("points", "<qgis>points</qgis>")


def style_rows(path):
    """``(layer, geometry column, name, qml, sld, default, description, owner)`` of every stored style."""
    with closing(sqlite3.connect(path)) as db:
        return sorted(
            db.execute(
                "SELECT f_table_name, f_geometry_column, styleName, styleQML, styleSLD, useAsDefault, description, "
                "owner FROM layer_styles WHERE f_table_catalog = '' AND f_table_schema = ''"
            )
        )


def test_a_layer_s_default_style_is_stored_as_qgis_stores_it(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(5), style=SLOPE)
    assert style_rows(path) == [("tin", "geom", "slope", SLOPE.qml, SLOPE.sld, 1, SLOPE.description, "")]
    with closing(sqlite3.connect(path)) as db:
        assert [
            (name, kind) for _, name, kind, *_ in db.execute("PRAGMA table_info(layer_styles)")
        ] == QGIS_STYLE_COLUMNS
        assert db.execute(
            "SELECT data_type, identifier FROM gpkg_contents WHERE table_name = 'layer_styles'"
        ).fetchall() == [("attributes", "layer_styles")]
        assert db.execute(
            "SELECT feature_count FROM gpkg_ogr_contents WHERE table_name = 'layer_styles'"
        ).fetchall() == [(1,)]
        (updated,) = db.execute("SELECT update_time FROM layer_styles").fetchone()
        assert db.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
    assert len(updated) == 24 and updated.endswith("Z")  # as GDAL writes a time: 2024-01-31T12:00:00.000Z
    dataset = ogr.Open(str(path))
    assert dataset.GetLayer(0).GetName() == "tin"  # the file's first layer, which QGIS opens by default
    styles = dataset.GetLayerByName("layer_styles")
    assert [(f["f_table_name"], f["styleName"], f["useAsDefault"]) for f in styles] == [("tin", "slope", 1)]


def test_a_style_added_to_an_existing_file_leaves_the_other_layers_styles_alone(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(5), style=SLOPE)
    xyz = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.5]])
    write_layer(
        path,
        "vertices",
        "",
        "PointZ",
        [("z", xyz[:, 2])],
        lambda s, part: point_z_blobs(s, xyz[part]),
        False,
        style=POINTS,
    )
    replaced = LayerStyle("slope", "<qgis>slope, again</qgis>")
    write(path, "tin", triangles(3), replace_file=False, style=replaced)
    assert style_rows(path) == [
        ("tin", "geom", "slope", replaced.qml, "", 1, "", ""),
        ("vertices", "geom", "points", POINTS.qml, "", 1, "", ""),
    ]
    with closing(sqlite3.connect(path)) as db:
        assert db.execute(
            "SELECT feature_count FROM gpkg_ogr_contents WHERE table_name = 'layer_styles'"
        ).fetchall() == [(2,)]


def test_a_layer_s_other_styles_stay_but_are_no_longer_its_default(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(5), style=LayerStyle("mine", "<qgis>mine</qgis>"))
    write(path, "tin", triangles(5), replace_file=False, style=SLOPE)
    assert [(name, default) for _, _, name, _, _, default, *_ in style_rows(path)] == [("mine", 0), ("slope", 1)]


def test_a_failed_layer_stores_no_style(tmp_path):
    path = tmp_path / "t.gpkg"
    write(path, "tin", triangles(10))
    old = path.read_bytes()
    with pytest.raises(Cancelled):
        write(
            path, "other", triangles(40_000), replace_file=False, style=SLOPE, is_cancelled=iter([False, True]).__next__
        )
    assert path.read_bytes() == old
    with closing(sqlite3.connect(path)) as db:
        assert db.execute("SELECT 1 FROM sqlite_master WHERE name = 'layer_styles'").fetchall() == []


def test_a_style_stored_for_a_layer_another_writer_made(tmp_path):
    path = tmp_path / "t.gpkg"
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    dataset.CreateLayer("Lines", None, ogr.wkbLineString25D, ["GEOMETRY_NAME=geometry"])
    dataset = None
    write_style(path, "lines", SLOPE)  # names compare as GDAL compares them, in any case
    assert style_rows(path) == [("Lines", "geometry", "slope", SLOPE.qml, SLOPE.sld, 1, SLOPE.description, "")]
    old = path.read_bytes()
    with pytest.raises(OutputError, match="no such layer"):
        write_style(path, "missing", SLOPE)
    assert path.read_bytes() == old
