"""A terrain pyramid's folder as a client finds it: the tiles on disk, those layer.json says are
available, and the tiles of Cesium's geographic scheme that cover a DEM's bounds, worked out here
from the scheme's definition (level L: 2^(L+1) x 2^L tiles of 180 / 2^L degrees, TMS rows from
the south), sharing nothing with the writer."""

import json
import math
from pathlib import Path


def layer_json(folder):
    return json.loads((Path(folder) / "layer.json").read_text())


def tiles_on_disk(folder):
    """``{(level, x, y)}`` of every ``level/x/y.terrain`` file in ``folder``."""
    return {
        (int(path.parent.parent.name), int(path.parent.name), int(path.stem))
        for path in Path(folder).glob("*/*/*.terrain")
    }


def available_tiles(layer):
    """``{(level, x, y)}`` of the ``available`` ranges of the layer.json ``layer``."""
    return {
        (level, x, y)
        for level, ranges in enumerate(layer["available"])
        for listed in ranges
        for x in range(listed["startX"], listed["endX"] + 1)
        for y in range(listed["startY"], listed["endY"] + 1)
    }


def covering_tiles(level, bounds):
    """``{(x, y)}`` of the tiles of ``level`` whose inside meets ``bounds`` (west, south, east, north)."""
    west, south, east, north = bounds
    size = 180.0 / 2**level
    columns = range(math.floor((west + 180.0) / size), math.ceil((east + 180.0) / size))
    rows = range(math.floor((south + 90.0) / size), math.ceil((north + 90.0) / size))
    return {(x, y) for x in columns for y in rows}


def dem_bounds(path):
    """``(west, south, east, north)`` of the raster ``path`` in EPSG:4326 (its CRS in these tests)."""
    from osgeo import gdal

    dataset = gdal.Open(str(path))
    x0, dx, _, y0, _, dy = dataset.GetGeoTransform()
    return x0, y0 + dy * dataset.RasterYSize, x0 + dx * dataset.RasterXSize, y0


def assert_pyramid_layout(folder, bounds, min_zoom, max_zoom):
    """The folder is a quantized-mesh pyramid of levels ``min_zoom``…``max_zoom`` as Cesium reads
    one; returns ``(layer.json, the tiles)``.

    Its tiles are exactly those layer.json lists, each meeting ``bounds``; at level 0 both root
    tiles (Cesium requests them whatever layer.json says); the most detailed level covers
    ``bounds`` whole (a DEM without nodata); every tile has its parent, as Cesium takes a tile
    to be available when a tile under its centre is; and below ``min_zoom`` there are only those
    parents.
    """
    layer = layer_json(folder)
    assert layer["tilejson"] == "2.1.0" and layer["format"] == "quantized-mesh-1.0", layer
    assert layer["scheme"] == "tms" and layer["projection"] == "EPSG:4326", layer
    assert layer["tiles"] and all(template.startswith("{z}/{x}/{y}.terrain") for template in layer["tiles"])
    tiles = tiles_on_disk(folder)
    assert tiles == available_tiles(layer), "the tiles written are those layer.json says are available"
    assert {level for level, _, _ in tiles} <= set(range(max_zoom + 1))
    for level in range(max_zoom + 1):
        written = {(x, y) for z, x, y in tiles if z == level}
        if level == 0:
            assert written == {(0, 0), (1, 0)}, "both root tiles"
        else:
            assert written <= covering_tiles(level, bounds), f"level {level} has a tile off the DEM"
    assert {(x, y) for z, x, y in tiles if z == max_zoom} == covering_tiles(max_zoom, bounds)
    orphans = sorted((z, x, y) for z, x, y in tiles if z > 0 and (z - 1, x // 2, y // 2) not in tiles)
    assert not orphans, f"tiles without their parent: {orphans[:5]}"
    parents = {(z - 1, x // 2, y // 2) for z, x, y in tiles if z > 0}
    extra = sorted((z, x, y) for z, x, y in tiles if 0 < z < min_zoom and (z, x, y) not in parents)
    assert not extra, f"tiles below the minimum zoom that are no tile's parent: {extra[:5]}"
    return layer, tiles
