"""The pyramid's error as Cesium uses it: each vertex decoded to ECEF on the WGS84 ellipsoid and
each triangle a flat facet in 3-D, not heights interpolated in longitude and latitude (which its
height queries use, also checked).  A facet spanning θ of arc sits up to about R·θ²/8 below the
surface, far above the stated error on the large tiles of the coarse levels unless the writer
allows for it, and a steep facet's crossing of the normal line moves further still (about
1 + 2·slope² times the sag).  Judged by the tests' own reader, rasterizer and ECEF conversion
(tests/quantized_mesh_checks.py)."""

import numpy as np
import pytest
from osgeo import gdal, osr
from quantized_mesh_checks import errors_as_drawn, heights_above_triangles, read_pyramid, to_ecef
from terrain import fractal_window
from test_pyramid import TILE_CELLS, assert_borders_shared, data_tiles, level_raster

from dem_simplifier.core.terrain_tiles import write_pyramid

# A 4° × 4° DEM in the Rockies' latitudes: levels 0–7 have tiles of 180° to 1.4°.
WEST, SOUTH, SIZE_DEGREES, CELLS = -108.0, 36.0, 4.0, 257
MAX_ZOOM, TOLERANCE = 7, 160.0
# Level 12's tiles are 0.044° (4.9 km) a side: a 217-cell triangle sags 0.75 m there.
STEEP_LEVEL, STEEP_X, STEEP_Y, STEEP_TOLERANCE = 12, 1706, 2958, 3.2
# Float slack: ECEF coordinates are ~6.4e6 m, a double holds them to ~1e-9 m.
SLACK = 1e-6


def geographic_dem(path, z, west, north, step):
    """``z`` as a GeoTIFF in EPSG:4326 at ``path``, cells of ``step`` degrees from ``west, north``."""
    dataset = gdal.GetDriverByName("GTiff").Create(path, z.shape[1], z.shape[0], 1, gdal.GDT_Float64)
    dataset.SetGeoTransform((west, step, 0.0, north, 0.0, -step))
    wgs84 = osr.SpatialReference()
    wgs84.ImportFromEPSG(4326)
    dataset.SetProjection(wgs84.ExportToWkt())
    dataset.GetRasterBand(1).WriteArray(z)
    dataset = None
    return path


def wide_dem(folder):
    """The 4° × 4° fractal DEM, 500 to 3 500 m, as a GeoTIFF in ``folder``."""
    z = 500.0 + fractal_window(CELLS, CELLS, seed=20, relief=3000.0)
    return geographic_dem(str(folder / "wide.tif"), z, WEST, SOUTH + SIZE_DEGREES, SIZE_DEGREES / CELLS)


def steep_dem(folder):
    """A plane rising 2 m a metre northwards and 1 m a metre eastwards (63° at most, 10 km of
    relief in 5 km) over the 2 × 2 tiles of level 12 from ``STEEP_X, STEEP_Y``: the heights
    interpolated in longitude and latitude hold it exactly, so the engine makes triangles as large
    as its tiles, and their sag in 3-D is all the error, near nine times the flat surface's."""
    size = 180.0 / 2**STEEP_LEVEL
    west, south = -180.0 + STEEP_X * size, -90.0 + STEEP_Y * size
    cells = 2 * TILE_CELLS
    step = 2 * size / cells
    lat = south + 2 * size - (np.arange(cells) + 0.5) * step
    lon = west + (np.arange(cells) + 0.5) * step
    metres = 111_320.0  # a degree of the meridian, near enough for a slope
    north_rise = 2.0 * (lat[:, None] - south) * metres
    east_rise = 1.0 * (lon[None, :] - west) * metres * np.cos(np.radians(lat[:, None]))
    return geographic_dem(str(folder / "steep.tif"), 1000.0 + north_rise + east_rise, west, south + 2 * size, step)


@pytest.fixture(scope="module")
def wide_pyramid(tmp_path_factory):
    folder = tmp_path_factory.mktemp("curvature")
    dem = wide_dem(folder)
    result = write_pyramid(dem, folder / "tiles", TOLERANCE, max_zoom=MAX_ZOOM, workers=1)
    layer, tiles = read_pyramid(folder / "tiles")
    return dem, result, layer, tiles


def level_errors(dem, layer, tiles, level):
    """For every valid cell of ``level``'s grid in a written tile's triangle (once for each such
    triangle): the signed distances from the cell's DEM height to that triangle drawn flat in ECEF
    along the geodetic normal, and to its heights interpolated in ``u, v``."""
    z, valid, x0, y1 = level_raster(dem, layer["bounds"], level)
    drawn, interpolated = [np.zeros(0)], [np.zeros(0)]
    for (tile_level, x, y), tile in data_tiles(tiles).items():
        if tile_level != level:
            continue
        top, left = (y1 - y) * TILE_CELLS, (x - x0) * TILE_CELLS
        window = np.s_[top : top + TILE_CELLS + 1, left : left + TILE_CELLS + 1]
        d, i = errors_as_drawn(tile, z[window], valid[window])
        drawn.append(d)
        interpolated.append(i)
    return np.concatenate(drawn), np.concatenate(interpolated)


def assert_within_each_levels_error(dem, result, layer, tiles, levels):
    stated = {entry["level"]: entry for entry in layer["metadata"]["levels"]}
    for level in levels:
        drawn, interpolated = level_errors(dem, layer, tiles, level)
        assert drawn.size, f"level {level} has no valid cell in a triangle"
        worst = float(np.abs(drawn).max())
        entry = stated[level]
        assert worst <= entry["error"] + SLACK, (
            f"level {level}: {worst:.4g} m from the facets, error {entry['error']:g} m"
        )
        assert worst <= entry["maxError"] + SLACK
        assert float(np.abs(interpolated).max()) <= entry["error"] + SLACK, f"level {level}: interpolated heights"
        assert entry["addedVertices"] == result.levels[level - result.min_zoom].n_added_vertices
        assert TILE_CELLS % entry["engineTileCells"] == 0


@pytest.mark.parametrize("level", range(MAX_ZOOM + 1))
def test_every_valid_cell_is_within_the_levels_error_in_3d(wide_pyramid, level):
    assert_within_each_levels_error(*wide_pyramid, [level])


def test_each_level_takes_the_coarsest_engine_tiles_that_sag_at_most_a_quarter_cell(wide_pyramid):
    """At 36-40° N a triangle of 31 cells sags 1.0 km at level 4 (a quarter cell: 1.4 km) and 4.1
    km at level 3 (2.9 km), one of 217 cells 0.78 km at level 7 (0.18 km): 31-cell engine tiles
    from level 4, 49 engine tasks a terrain tile where a quarter of the error took 961."""
    layer = wide_pyramid[2]
    assert [entry["engineTileCells"] for entry in layer["metadata"]["levels"]] == [7] * 4 + [31] * 4


def test_levels_whose_error_is_below_a_7_cell_triangles_sag_are_made(tmp_path):
    """ε = 500 m at level 3 leaves levels 0 and 1 (cells of 0.83° and 0.41°, valid over the 4° DEM
    whatever GDAL's version) 4 and 2 km, where a triangle of 7 cells can sag 12 and 3.4 km: the
    engine is refined to the error, and the triangles beyond it in 3-D are split (refused
    before)."""
    dem = wide_dem(tmp_path)
    result = write_pyramid(dem, tmp_path / "tiles", 500.0, max_zoom=3, workers=1)
    layer, tiles = read_pyramid(tmp_path / "tiles")
    assert_within_each_levels_error(dem, result, layer, tiles, range(4))
    assert all(entry["engineTileCells"] == 7 for entry in layer["metadata"]["levels"])
    assert layer["metadata"]["levels"][0]["addedVertices"] > 0


def test_a_steep_plane_is_within_the_error_in_3d_and_shares_its_borders(tmp_path):
    """On the steep plane (:func:`steep_dem`) the flat triangles' crossings of the normal lines
    lie up to twice the level's error from the DEM unless the tiles are refined in 3-D (6.7 m of
    3.2 m before); the border edges split for it are split in both tiles that share them."""
    dem = steep_dem(tmp_path)
    result = write_pyramid(
        dem, tmp_path / "tiles", STEEP_TOLERANCE, min_zoom=STEEP_LEVEL, max_zoom=STEEP_LEVEL, workers=1
    )
    layer, tiles = read_pyramid(tmp_path / "tiles")
    assert_within_each_levels_error(dem, result, layer, tiles, [STEEP_LEVEL])
    made = {key for key in data_tiles(tiles) if key[0] == STEEP_LEVEL}
    assert made == {(STEEP_LEVEL, STEEP_X + dx, STEEP_Y + dy) for dx in (0, 1) for dy in (0, 1)}
    assert result.levels[0].engine_cells == TILE_CELLS
    shared = assert_borders_shared(tiles)
    assert len(shared) == 4 and max(shared) > 2, "no border edge was split"


def test_the_check_sees_the_ellipsoids_curvature():
    """A facet of three points on the ellipsoid at height 0 lies below it by about R·θ²/8 at its
    middle: the check measures 3-D, not longitude-latitude interpolation."""
    theta = np.radians(2.0)
    corners = to_ecef(np.array([0.0, 2.0, 0.0]), np.array([-1.0, -1.0, 1.0]), np.zeros(3))[None]
    below = heights_above_triangles(corners, np.array([0.5]), np.array([-0.5]), np.array([0.0]))
    assert below[0] < 0 and abs(below[0]) == pytest.approx(6.371e6 * theta**2 / 8, rel=0.5)
    lon, lat = np.array([0.0, 2.0, 0.0]), np.array([-1.0, -1.0, 1.0])
    on_corner = heights_above_triangles(corners, lon[:1], lat[:1], np.array([0.0]))
    assert abs(on_corner[0]) < 1e-6
