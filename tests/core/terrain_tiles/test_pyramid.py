"""The terrain pyramid read back by the tests' own quantized-mesh reader (tests/quantized_mesh_checks.py):
every tile decodes, is within its level's error at every valid cell of the level's reprojected DEM
(core's independent evaluator), shares its borders bit for bit with its neighbours, lists its
edges completely, and has a header that holds and hides its vertices; every tile's parent is
written (the ellipsoid where the DEM gives its level no triangle there); layer.json and, as
Cesium reads them, the tiles' metadata say what is on disk."""

import json
import math

import numpy as np
import pytest
from osgeo import gdal, osr
from quantized_mesh_checks import (
    MAX_SHORT,
    available_tiles,
    cesium_metadata_availability,
    horizon_margins,
    occluded,
    read_pyramid,
    to_ecef,
)
from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE, TIDAL_MARSH, TIDAL_MARSH_TOLERANCE
from tin_checks import coverable_by_brute_force

from dem_simplifier.core.errors import Cancelled, InputError, OutputError
from dem_simplifier.core.terrain_tiles import default_max_zoom, write_pyramid
from dem_simplifier.core.tin.evaluate import evaluate_tin, tin_at_cells

# The samples of a tile a side, less one, and the u, v step between them (217 × 151 = 32767).
TILE_CELLS, UV_STEP = 217, 151


def marsh_in_utm(folder):
    """The tidal marsh DEM (no CRS in the bundle) placed in UTM zone 18N, near 40.6° N."""
    path = str(folder / "marsh_utm.tif")
    gdal.Translate(path, str(TIDAL_MARSH), outputSRS="EPSG:32618", outputBounds=[500000, 4500904, 500600, 4500000])
    return path


PYRAMIDS = {
    "front_range_fill": lambda folder: (str(FRONT_RANGE), FRONT_RANGE_TOLERANCE, "fill"),
    # ε above Cesium's estimate at level 10 (75 m): every coarser level takes the estimate.
    "front_range_above_cesium": lambda folder: (str(FRONT_RANGE), 100.0, "fill"),
    "marsh_outline": lambda folder: (marsh_in_utm(folder), TIDAL_MARSH_TOLERANCE, "outline"),
    "marsh_fill": lambda folder: (marsh_in_utm(folder), TIDAL_MARSH_TOLERANCE, "fill"),
    "marsh_holes": lambda folder: (marsh_in_utm(folder), TIDAL_MARSH_TOLERANCE, "holes"),
}


@pytest.fixture(scope="module", params=sorted(PYRAMIDS))
def pyramid(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp(request.param)
    dem, tolerance, mode = PYRAMIDS[request.param](folder)
    result = write_pyramid(dem, folder / "tiles", tolerance, nodata_mode=mode, normals=True, metadata=True, workers=1)
    layer, tiles = read_pyramid(folder / "tiles")
    return dem, tolerance, mode, result, layer, tiles


def data_tiles(tiles):
    """The tiles made from the DEM (not a root tile the DEM does not reach: min = max = 0)."""
    return {key: tile for key, tile in tiles.items() if tile.max_height > tile.min_height}


def test_layer_json_describes_the_pyramid(pyramid):
    _, tolerance, _, result, layer, tiles = pyramid
    assert layer["tilejson"] == "2.1.0" and layer["format"] == "quantized-mesh-1.0"
    assert layer["scheme"] == "tms" and layer["projection"] == "EPSG:4326"
    assert layer["tiles"] == ["{z}/{x}/{y}.terrain?v={version}"]
    assert set(layer["extensions"]) == {"octvertexnormals", "metadata"}
    assert len(layer["available"]) == result.max_zoom + 1 == layer["maxzoom"] + 1
    assert available_tiles(layer) == set(tiles)
    assert {(0, 0, 0), (0, 1, 0)} <= set(tiles), "Cesium requests both root tiles"
    west, south, east, north = layer["bounds"]
    assert -180 <= west < east <= 180 and -90 <= south < north <= 90
    assert all(tile.gzipped for tile in tiles.values())
    # Each level's error: ε at the finest, doubling coarser, never above Cesium's estimate.
    levels = layer["metadata"]["levels"]
    assert [entry["level"] for entry in levels] == list(range(result.max_zoom + 1))
    for entry in levels:
        level = entry["level"]
        cesium = 6378137.0 * 2 * math.pi * 0.25 / (65 * 2) / 2**level
        doubled = 2.0 ** (result.max_zoom - level) * tolerance
        assert entry["cesiumGeometricError"] == pytest.approx(cesium)
        assert entry["doubledError"] == pytest.approx(doubled)
        expected = tolerance if level == result.max_zoom else min(doubled, cesium)
        assert entry["error"] == pytest.approx(expected)
        assert entry["maxError"] <= entry["error"]
        assert entry["tiles"] == sum(1 for key in tiles if key[0] == level)
    if tolerance > levels[-1]["cesiumGeometricError"]:
        assert all(entry["error"] == entry["cesiumGeometricError"] for entry in levels[:-1])
    assert result.n_tiles == len(tiles)


def test_tiles_are_well_formed(pyramid):
    *_, tiles = pyramid
    for (level, x, y), tile in tiles.items():
        n = len(tile.u)
        assert n and len(tile.triangles)
        for values in (tile.u, tile.v, tile.height):
            assert values.min() >= 0 and values.max() <= MAX_SHORT
        assert tile.triangles.min() >= 0 and tile.triangles.max() < n
        u, v = tile.u.astype(float), tile.v.astype(float)
        a, b, c = tile.triangles.T
        area = (u[b] - u[a]) * (v[c] - v[a]) - (u[c] - u[a]) * (v[b] - v[a])
        assert (area > 0).all(), f"tile {level}/{x}/{y} has a triangle that is not counter-clockwise"
        for edge, expected in (
            (tile.west, tile.u == 0),
            (tile.south, tile.v == 0),
            (tile.east, tile.u == MAX_SHORT),
            (tile.north, tile.v == MAX_SHORT),
        ):
            assert sorted(edge.tolist()) == np.flatnonzero(expected).tolist()


def test_headers_hold_and_hide_the_vertices(pyramid):
    *_, tiles = pyramid
    rng = np.random.default_rng(20)
    radii = np.array([6378137.0, 6378137.0, 6356752.3142451793])
    for key, tile in tiles.items():
        points = tile.ecef()
        distance = np.linalg.norm(points - tile.sphere_center, axis=1)
        assert distance.max() <= tile.sphere_radius, f"tile {key}: a vertex is outside the bounding sphere"
        h = tile.positions()[2]
        assert h.min() >= tile.min_height and h.max() <= tile.max_height
        np.testing.assert_allclose(tile.center, tile.sphere_center)
        if key[0] == 0 and not np.isfinite(tile.occlusion_point).all():
            continue  # a root tile spanning a hemisphere: no point can hide it
        assert horizon_margins(tile).min() >= -1e-10, f"tile {key}: the occlusion point does not hide every vertex"
        # From random viewpoints: whenever the point is below the horizon, so is every vertex.
        scaled = points / radii
        for camera in rng.normal(size=(200, 3)):
            camera = camera / np.linalg.norm(camera) * rng.uniform(1.0001, 3.0)
            if occluded(camera, tile.occlusion_point):
                assert all(occluded(camera, p) for p in scaled[:: max(1, len(scaled) // 50)])


def test_normals_and_metadata_extensions(pyramid):
    *_, layer, tiles = pyramid
    errors = {entry["level"]: entry["error"] for entry in layer["metadata"]["levels"]}
    for (level, _, _), tile in data_tiles(tiles).items():
        normals = tile.normals()
        assert normals.shape == (len(tile.u), 3)
        lon, lat, _ = tile.positions()
        up = to_ecef(lon, lat, np.zeros_like(lon))
        up /= np.linalg.norm(up, axis=1)[:, None]
        assert ((normals * up).sum(axis=1) > 0.5).all(), "a vertex normal points away from the sky"
        meta = tile.metadata()
        assert meta["level"] == level and meta["levelError"] == errors[level]
        assert meta["maxError"] <= errors[level]


def assert_borders_shared(tiles):
    """Every two neighbouring tiles of the DEM share their border vertices bit for bit (positions
    and heights as decoded); the number of vertices on each shared border."""
    made = data_tiles(tiles)
    shared = []
    for (level, x, y), tile in made.items():
        for (dx, dy), mine, theirs in (((1, 0), "east", "west"), ((0, 1), "north", "south")):
            other = made.get((level, x + dx, y + dy))
            if other is None:
                continue
            a, b = getattr(tile, mine), getattr(other, theirs)
            along = "v" if dx else "u"
            lon_a, lat_a, h_a = tile.positions()
            lon_b, lat_b, h_b = other.positions()
            np.testing.assert_array_equal(getattr(tile, along)[a], getattr(other, along)[b])
            np.testing.assert_array_equal(lon_a[a], lon_b[b])
            np.testing.assert_array_equal(lat_a[a], lat_b[b])
            np.testing.assert_array_equal(h_a[a], h_b[b])
            assert len(a) >= 2
            shared.append(len(a))
    return shared


def test_neighbours_share_their_borders_bit_for_bit(pyramid):
    *_, tiles = pyramid
    assert assert_borders_shared(tiles), "the pyramid has no two neighbouring tiles to compare"


def level_raster(dem, bounds, level):
    """The DEM on level ``level``'s grid over the tiles meeting ``bounds``: cell centres on the
    tile boundaries, TILE_CELLS cells a tile; bilinear where the grid is denser than the DEM in
    EPSG:4326, averaged where sparser.  Returns ``(z, valid, x0, y1)``, the first tile's x and
    the last tile's y (the northern row)."""
    size = 180.0 / 2**level
    spacing = size / TILE_CELLS
    if level == 0:
        x0, y0, x1, y1 = 0, 0, 1, 0
    else:
        west, south, east, north = bounds
        x0 = max(math.floor((west + 180) / size), 0)
        x1 = max(min(math.ceil((east + 180) / size) - 1, 2 ** (level + 1) - 1), x0)
        y0 = max(math.floor((south + 90) / size), 0)
        y1 = max(min(math.ceil((north + 90) / size) - 1, 2**level - 1), y0)
    gdal.PushErrorHandler("CPLQuietErrorHandler")  # cells off a UTM zone's domain are nodata, not news
    source = gdal.Open(dem)
    wgs84 = osr.SpatialReference()
    wgs84.ImportFromEPSG(4326)
    suggested = gdal.AutoCreateWarpedVRT(source, source.GetProjection(), wgs84.ExportToWkt()).GetGeoTransform()
    dem_spacing = min(abs(suggested[1]), abs(suggested[5]))
    half = spacing / 2
    warped = gdal.Warp(
        "",
        source,
        format="MEM",
        dstSRS="EPSG:4326",
        outputBounds=(
            -180 + x0 * size - half,
            -90 + y0 * size - half,
            -180 + (x1 + 1) * size + half,
            -90 + (y1 + 1) * size + half,
        ),
        width=(x1 - x0 + 1) * TILE_CELLS + 1,
        height=(y1 - y0 + 1) * TILE_CELLS + 1,
        resampleAlg="bilinear" if spacing <= dem_spacing else "average",
        dstNodata=float("nan"),
        outputType=gdal.GDT_Float32,
    )
    gdal.PopErrorHandler()
    z = warped.GetRasterBand(1).ReadAsArray().astype(np.float64)
    valid = np.isfinite(z)
    return np.where(valid, z, 0.0), valid, x0, y1


def triangulable(valid, mode):
    """The valid cells a tile must hold in a triangle: all of them, but in holes mode (no nodata
    centre in a triangle) only those of a 2 x 2 block of valid cells: a lone cell or a line one
    cell wide has no triangle, and a terrain tile is made of triangles."""
    if mode != "holes":
        return valid
    block = valid[:-1, :-1] & valid[:-1, 1:] & valid[1:, :-1] & valid[1:, 1:]
    out = np.zeros_like(valid)
    for dr in (0, 1):
        for dc in (0, 1):
            out[dr : dr + block.shape[0], dc : dc + block.shape[1]] |= block
    return out


def test_every_valid_cell_is_within_its_levels_error(pyramid):
    dem, _, mode, result, layer, tiles = pyramid
    errors = {entry["level"]: entry["error"] for entry in layer["metadata"]["levels"]}
    made = data_tiles(tiles)
    for level in range(result.max_zoom + 1):
        mine = {key: tile for key, tile in made.items() if key[0] == level}
        z, valid, x0, y1 = level_raster(dem, layer["bounds"], level)
        if not mine:
            assert not triangulable(valid, mode).any(), f"level {level} has valid cells but no tile"
            continue
        cols, rows, heights, triangles, first = [], [], [], [], 0
        for (_, x, y), tile in mine.items():
            assert (tile.u % UV_STEP == 0).all() and (tile.v % UV_STEP == 0).all()
            cols.append((x - x0) * TILE_CELLS + tile.u // UV_STEP)
            rows.append((y1 - y) * TILE_CELLS + TILE_CELLS - tile.v // UV_STEP)
            heights.append(tile.positions()[2])
            triangles.append(tile.triangles + first)
            first += len(tile.u)
        mesh = (
            np.concatenate(cols).astype(float),
            np.concatenate(rows).astype(float),
            np.concatenate(heights),
            np.concatenate(triangles),
        )
        measured = evaluate_tin(z, valid, *mesh, coverable=coverable_by_brute_force(valid, mode))
        assert measured.max_error <= errors[level], f"level {level}"
        inside = np.zeros(z.size, bool)
        for _, cell, _ in tin_at_cells(*mesh, z.shape):
            inside[cell] = True
        left_out = valid & ~inside.reshape(z.shape) & triangulable(valid, mode)
        assert not left_out.any(), f"level {level}: a valid cell is in no tile's triangle"
        assert measured.n_not_coverable == 0
        assert measured.max_error <= result.levels[level].max_error + 1e-9


def assert_ancestors_written(layer, tiles, min_zoom):
    """Every tile's parent is written, down to both roots; the tiles not made from the DEM (all
    of those below ``min_zoom``) are the ellipsoid, parents of written tiles, said so in their
    metadata and counted in layer.json; Cesium finds every tile from the tiles' metadata.
    Returns the ellipsoid tiles."""
    orphans = sorted(key for key in tiles if key[0] > 0 and (key[0] - 1, key[1] // 2, key[2] // 2) not in tiles)
    assert not orphans, f"Cesium takes these tiles' parents to be available: {orphans[:5]}"
    assert {(0, 0, 0), (0, 1, 0)} <= set(tiles)
    stand_ins = set(tiles) - set(data_tiles(tiles))
    assert {key for key in tiles if key[0] < min_zoom} <= stand_ins
    for level, x, y in stand_ins:
        tile = tiles[(level, x, y)]
        assert (tile.positions()[2] == 0).all(), "a stand-in is the ellipsoid's surface"
        children = {(level + 1, 2 * x + dx, 2 * y + dy) for dx in (0, 1) for dy in (0, 1)}
        assert level == 0 or children & set(tiles), f"tile {level}/{x}/{y} is neither of the DEM nor a parent"
        meta = tile.metadata()
        assert meta is None or (meta["ellipsoid"] is True and meta["level"] == level)
    counts = layer["metadata"]["ellipsoidTiles"]
    assert counts == [sum(1 for key in stand_ins if key[0] == level) for level in range(len(layer["available"]))]
    if "metadata" in layer["extensions"]:
        assert cesium_metadata_availability(layer, tiles) == set(tiles)
    else:
        assert "metadataAvailability" not in layer and not any(tile.metadata() for tile in tiles.values())
    return stand_ins


def test_every_tiles_parent_is_written_and_cesium_finds_every_tile(pyramid):
    dem, _, mode, _, layer, tiles = pyramid
    assert layer["metadataAvailability"] == 10
    stand_ins = assert_ancestors_written(layer, tiles, 0)
    # The ellipsoid where the level's grid has no valid cell a triangle must hold in the tile, a
    # tile of the DEM only over valid cells: exactly where needed but in holes mode, where three
    # valid cells of a 2 x 2 block also make a triangle.  Which levels those are depends on how
    # GDAL's warp samples a small DEM coarsely.
    for level in sorted({key[0] for key in tiles}):
        _, valid, x0, y1 = level_raster(dem, layer["bounds"], level)
        held = triangulable(valid, mode)
        for _, x, y in (key for key in tiles if key[0] == level):
            top, left = (y1 - y) * TILE_CELLS, (x - x0) * TILE_CELLS
            inside = 0 <= top < valid.shape[0] and 0 <= left < valid.shape[1]
            window = np.s_[top : top + TILE_CELLS + 1, left : left + TILE_CELLS + 1]
            if (level, x, y) in stand_ins:
                assert not (inside and held[window].any()), f"tile {level}/{x}/{y} is the ellipsoid over valid cells"
            else:
                assert inside and valid[window].any(), f"tile {level}/{x}/{y} is made of no valid cell"


def test_levels_below_the_minimum_hold_the_ancestors_on_the_ellipsoid(tmp_path):
    write_pyramid(FRONT_RANGE, tmp_path / "tiles", 20, min_zoom=6, max_zoom=7, metadata=False, workers=1)
    layer, tiles = read_pyramid(tmp_path / "tiles")
    stand_ins = assert_ancestors_written(layer, tiles, 6)
    assert {key for key in tiles if key[0] < 6} == stand_ins
    assert [len([key for key in tiles if key[0] == level]) for level in range(6)] == [2, 1, 1, 1, 1, 1]
    assert available_tiles(layer) == set(tiles)


def test_default_max_zoom_matches_the_dem_cell_size():
    # 3 arc-seconds: level 10 has 180° / 2^10 / 217 = 2.9 arc-seconds between samples.
    assert default_max_zoom(FRONT_RANGE) == 10


def test_bad_input_is_refused_before_writing(tmp_path):
    with pytest.raises(InputError, match="no CRS"):
        write_pyramid(TIDAL_MARSH, tmp_path / "a", 0.5, workers=1)
    feet = str(tmp_path / "feet.tif")
    gdal.Translate(feet, str(FRONT_RANGE))
    dataset = gdal.Open(feet, gdal.GA_Update)
    dataset.GetRasterBand(1).SetUnitType("ft")
    dataset = None
    with pytest.raises(InputError, match="metres"):
        write_pyramid(feet, tmp_path / "b", 20, workers=1)
    with pytest.raises(InputError, match="16-bit heights"):
        write_pyramid(FRONT_RANGE, tmp_path / "c", 0.01, workers=1)
    with pytest.raises(InputError, match="zoom levels"):
        write_pyramid(FRONT_RANGE, tmp_path / "d", 20, min_zoom=5, max_zoom=3, workers=1)
    for memory_limit in (100, 130):  # below the engine's smallest tiles; below a terrain tile
        with pytest.raises(InputError, match="terrain tiles of 218 x 218 samples: raise it to at least 133 MiB"):
            write_pyramid(FRONT_RANGE, tmp_path / "e", 20, memory_limit=memory_limit, workers=1)
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="other files"):
        write_pyramid(FRONT_RANGE, other, 20, workers=1)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["feet.tif", "other"]


def test_a_cancelled_run_leaves_the_old_pyramid(tmp_path):
    folder = tmp_path / "tiles"
    # From level 3: where GDAL >= 3.13 samples the small DEM at levels 0-2, its 7-cell engine
    # tiles over both root tiles take the engine long.
    write_pyramid(FRONT_RANGE, folder, 40, min_zoom=3, max_zoom=6, workers=1)
    before = {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    calls = []
    with pytest.raises(Cancelled):
        write_pyramid(FRONT_RANGE, folder, 20, workers=1, is_cancelled=lambda: len(calls) > 3 or calls.append(1))
    after = {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    assert after == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tiles"]
    # A second run replaces the pyramid whole.
    write_pyramid(FRONT_RANGE, folder, 20, min_zoom=3, max_zoom=7, workers=1)
    assert json.loads((folder / "layer.json").read_text())["maxzoom"] == 7
    assert not (folder / "8").exists()


@pytest.fixture
def process_pools(monkeypatch):
    """The local worker pools the engine opens, each with whether it was closed."""
    from dem_simplifier.core.tiles import raster_tin

    pools = []

    class Recorded(raster_tin.ProcessWorkers):
        def __init__(self, count):
            super().__init__(count)
            self.closed = False
            pools.append(self)

        def close(self):
            super().close()
            self.closed = True

    monkeypatch.setattr(raster_tin, "ProcessWorkers", Recorded)
    return pools


def test_worker_processes_write_the_same_pyramid_with_progress(tmp_path, process_pools):
    alone, pooled, percents = tmp_path / "alone", tmp_path / "pooled", []
    write_pyramid(FRONT_RANGE, alone, 20, min_zoom=8, max_zoom=10, workers=1)
    assert process_pools == []
    write_pyramid(FRONT_RANGE, pooled, 20, min_zoom=8, max_zoom=10, workers=2, progress=percents.append)
    # Levels 8-10 each run several engine tasks, all on one pool, closed at the end.
    assert [(pool.count, pool.closed) for pool in process_pools] == [(2, True)]
    files = sorted(p.relative_to(alone) for p in alone.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(pooled) for p in pooled.rglob("*") if p.is_file())
    for name in files:
        assert (alone / name).read_bytes() == (pooled / name).read_bytes(), name
    assert percents == sorted(percents) and percents[-1] == 100.0
    # Below the minimum, only the ancestors, on the ellipsoid: Cesium finds every tile.
    layer, tiles = read_pyramid(alone)
    assert {key[0] for key in assert_ancestors_written(layer, tiles, 8)} == set(range(8))
    assert all(layer["available"])


def test_a_cancelled_run_closes_its_worker_processes(tmp_path, process_pools):
    # Cancelled once the pool is open: while its first tasks run.
    with pytest.raises(Cancelled):
        write_pyramid(
            FRONT_RANGE,
            tmp_path / "tiles",
            20,
            min_zoom=8,
            max_zoom=10,
            workers=2,
            is_cancelled=lambda: bool(process_pools),
        )
    assert [pool.closed for pool in process_pools] == [True]
    assert list(tmp_path.iterdir()) == []


def test_a_scaled_band_with_nodata_makes_the_pyramid_of_its_values(tmp_path):
    """Raw integers with a scale, an offset and a nodata value are the heights they stand for."""
    source = gdal.Open(str(FRONT_RANGE))
    z = source.GetRasterBand(1).ReadAsArray().astype(np.float64)
    raw = np.rint((z - 1000.0) / 0.5).astype(np.int16)
    raw[10:20, 10:30] = -32768
    heights = np.where(raw == -32768, -9999.0, raw * 0.5 + 1000.0).astype(np.float32)
    for name, values, kind, scale, nodata in (
        ("scaled.tif", raw, gdal.GDT_Int16, (0.5, 1000.0), -32768),
        ("heights.tif", heights, gdal.GDT_Float32, None, -9999.0),
    ):
        dataset = gdal.GetDriverByName("GTiff").Create(str(tmp_path / name), 240, 144, 1, kind)
        dataset.SetGeoTransform(source.GetGeoTransform())
        dataset.SetProjection(source.GetProjection())
        band = dataset.GetRasterBand(1)
        band.WriteArray(values)
        if scale:
            band.SetScale(scale[0])
            band.SetOffset(scale[1])
        if nodata is not None:
            band.SetNoDataValue(nodata)
        dataset = band = None
    write_pyramid(tmp_path / "scaled.tif", tmp_path / "a", 20, min_zoom=9, max_zoom=10, workers=1)
    write_pyramid(tmp_path / "heights.tif", tmp_path / "b", 20, min_zoom=9, max_zoom=10, workers=1)
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*.terrain"))
    assert files == sorted(p.relative_to(tmp_path / "b") for p in (tmp_path / "b").rglob("*.terrain"))
    for name in files:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
