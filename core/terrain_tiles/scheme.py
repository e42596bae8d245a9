"""Cesium's geographic tiling scheme, each level's sample grid and each level's error.

The scheme is TMS over EPSG:4326: level ``L`` has ``2^(L+1) x 2^L`` square tiles of ``180 / 2^L``
degrees, ``x`` counted east from −180°, ``y`` north from −90° (two root tiles at level 0).

Each tile is sampled on a grid of ``TILE_CELLS + 1`` cell centres a side, its first and last row
and column on the tile's edges: neighbouring tiles share those samples, so a level is one raster
whose cell centres fall on every tile boundary, and the tiled engine's seams (:mod:`..tiles`) are
the tile boundaries.  ``TILE_CELLS = 217`` divides 32767 (``32767 = 217 × 151``): every sample's
quantized-mesh ``u``, ``v`` is a whole multiple of 151, so a vertex decodes exactly at its cell
centre, and border vertices at exactly 0 or 32767.
"""

import math
from dataclasses import dataclass

# Quantized-mesh coordinates run from 0 to this on each axis.
QUANTIZED_MAX = 32767
TILE_CELLS = 217
UV_STEP = QUANTIZED_MAX // TILE_CELLS
# WGS 84, the ellipsoid Cesium's globe and terrain use.
WGS84_A = 6378137.0
WGS84_B = 6356752.3142451793
# Cesium's heightmap terrain quality and width behind its estimated geometric error of level 0
# (TerrainProvider.getEstimatedLevelZeroGeometricErrorForAHeightmap).
CESIUM_HEIGHTMAP_QUALITY = 0.25
CESIUM_HEIGHTMAP_WIDTH = 65
LEVEL_ZERO_TILES_X = 2


def tile_degrees(level):
    """The width and height of a tile of ``level``, in degrees."""
    return 180.0 / 2**level


def sample_spacing(level):
    """The degrees between samples of ``level``'s grid."""
    return tile_degrees(level) / TILE_CELLS


def tile_bounds(level, x, y):
    """``(west, south, east, north)`` of tile ``x, y`` of ``level``, in degrees."""
    size = tile_degrees(level)
    return -180.0 + x * size, -90.0 + y * size, -180.0 + (x + 1) * size, -90.0 + (y + 1) * size


def cesium_geometric_error(level):
    """Cesium's estimated geometric error of ``level``, in metres: the ellipsoid's largest radius
    × 2π × 0.25 / (65 × 2) at level 0 (a 65-sample heightmap over each of the two root tiles),
    halved at each level, as CesiumJS estimates it for a terrain provider of this scheme."""
    level_zero = WGS84_A * 2 * math.pi * CESIUM_HEIGHTMAP_QUALITY / (CESIUM_HEIGHTMAP_WIDTH * LEVEL_ZERO_TILES_X)
    return level_zero / 2**level


@dataclass(frozen=True)
class LevelError:
    """The error bound of one level.

    Attributes
    ----------
    level : int
    error : float
        ε of the level, in metres: every tile is within it at every valid cell of the level's grid.
    doubled : float
        ``2^(max_zoom − level) · tolerance``: the tolerance doubled at each coarser level.
    cesium : float
        :func:`cesium_geometric_error` of the level.
    """

    level: int
    error: float
    doubled: float
    cesium: float


def level_error(level, max_zoom, tolerance):
    """The :class:`LevelError` of ``level`` in a pyramid to ``max_zoom`` with ε = ``tolerance``.

    At ``max_zoom`` the error is the tolerance.  A coarser level's error doubles with each level
    (its samples are twice as far apart) but is never above Cesium's estimated geometric error of
    the level: Cesium decides whether to refine a tile from that estimate, so a tile worse than it
    would be kept where Cesium should refine.  (A tolerance above the estimate of a level just
    coarser than ``max_zoom`` makes that level finer than the finest: the estimate wins.)
    """
    doubled = 2.0 ** (max_zoom - level) * tolerance
    cesium = cesium_geometric_error(level)
    error = tolerance if level >= max_zoom else min(doubled, cesium)
    return LevelError(level, error, doubled, cesium)


def zoom_for_spacing(degrees):
    """The level whose sample spacing is nearest ``degrees`` (on a log scale), at least 0."""
    return max(0, round(math.log2(tile_degrees(0) / (TILE_CELLS * degrees))))


@dataclass(frozen=True)
class TileRange:
    """Tiles ``x0..x1``, ``y0..y1`` (ends included) of ``level``."""

    level: int
    x0: int
    y0: int
    x1: int
    y1: int

    @property
    def shape(self):
        """Tiles along ``y`` and along ``x``."""
        return self.y1 - self.y0 + 1, self.x1 - self.x0 + 1

    @property
    def count(self):
        return self.shape[0] * self.shape[1]

    @property
    def degrees(self):
        """``(west, south, east, north)`` of the range."""
        west, south, _, _ = tile_bounds(self.level, self.x0, self.y0)
        _, _, east, north = tile_bounds(self.level, self.x1, self.y1)
        return west, south, east, north


def tiles_covering(level, bounds):
    """The :class:`TileRange` of ``level`` whose tiles meet ``bounds = (west, south, east,
    north)`` in degrees (clipped to the globe)."""
    size = tile_degrees(level)
    last_x, last_y = 2 ** (level + 1) - 1, 2**level - 1
    west, south, east, north = bounds

    def first(value, origin, last):
        return min(max(math.floor((value - origin) / size), 0), last)

    def final(value, origin, last):
        return min(max(math.ceil((value - origin) / size) - 1, 0), last)

    x0, x1 = first(west, -180.0, last_x), final(east, -180.0, last_x)
    y0, y1 = first(south, -90.0, last_y), final(north, -90.0, last_y)
    return TileRange(level, x0, y0, max(x0, x1), max(y0, y1))


def available_ranges(tiles):
    """layer.json's ``available`` entry of one level: the tiles ``(x, y)`` as few rectangles
    ``{"startX", "startY", "endX", "endY"}``: runs along x, merged with the same run in the rows
    just south of them."""
    rows = {}
    for x, y in sorted(tiles, key=lambda tile: (tile[1], tile[0])):
        runs = rows.setdefault(y, [])
        if runs and runs[-1][1] == x - 1:
            runs[-1][1] = x
        else:
            runs.append([x, x])
    open_ranges, out = {}, []
    for y in sorted(rows):
        current = {}
        for start, end in rows[y]:
            previous = open_ranges.pop((start, end), None)
            if previous is not None and previous["endY"] == y - 1:
                previous["endY"] = y
                current[(start, end)] = previous
            else:
                entry = {"startX": start, "startY": y, "endX": end, "endY": y}
                out.append(entry)
                current[(start, end)] = entry
        open_ranges = current
    return out
