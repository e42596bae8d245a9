"""The pyramid's error as Cesium draws it: each vertex decoded to ECEF on the WGS84 ellipsoid and
each triangle a flat facet in 3-D, not heights interpolated in longitude and latitude.  A facet
spanning θ of arc sits up to about R·θ²/8 below the surface, far above the stated error on the
large tiles of the coarse levels unless the writer allows for it.  Judged by the tests' own reader
and ECEF conversion (tests/quantized_mesh_checks.py)."""

import numpy as np
import pytest
from osgeo import gdal, osr
from quantized_mesh_checks import heights_above_triangles, read_pyramid, to_ecef
from terrain import fractal_window
from test_pyramid import TILE_CELLS, UV_STEP, data_tiles, level_raster

from dem_simplifier.core.errors import InputError
from dem_simplifier.core.terrain_tiles import write_pyramid
from dem_simplifier.core.tin.evaluate import tin_at_cells

# A 4° × 4° DEM in the Rockies' latitudes: levels 0–7 have tiles of 180° to 1.4°.
WEST, SOUTH, SIZE_DEGREES, CELLS = -108.0, 36.0, 4.0, 257
MAX_ZOOM, TOLERANCE = 7, 160.0


def wide_dem(folder):
    """The 4° × 4° fractal DEM, 500 to 3 500 m, as a GeoTIFF in ``folder``."""
    dem = str(folder / "wide.tif")
    z = 500.0 + fractal_window(CELLS, CELLS, seed=20, relief=3000.0)
    dataset = gdal.GetDriverByName("GTiff").Create(dem, CELLS, CELLS, 1, gdal.GDT_Float32)
    step = SIZE_DEGREES / CELLS
    dataset.SetGeoTransform((WEST, step, 0.0, SOUTH + SIZE_DEGREES, 0.0, -step))
    wgs84 = osr.SpatialReference()
    wgs84.ImportFromEPSG(4326)
    dataset.SetProjection(wgs84.ExportToWkt())
    dataset.GetRasterBand(1).WriteArray(z)
    dataset = None
    return dem


@pytest.fixture(scope="module")
def wide_pyramid(tmp_path_factory):
    folder = tmp_path_factory.mktemp("curvature")
    dem = wide_dem(folder)
    result = write_pyramid(dem, folder / "tiles", TOLERANCE, max_zoom=MAX_ZOOM, workers=1)
    layer, tiles = read_pyramid(folder / "tiles")
    return dem, result, layer, tiles


def facet_errors(dem, layer, tiles, level):
    """Per valid cell of ``level``'s grid in a written tile's triangle: the signed distance along
    the geodetic normal from the cell's DEM height to the ECEF plane of that triangle."""
    z, valid, x0, y1 = level_raster(dem, layer["bounds"], level)
    spacing = 180.0 / 2**level / TILE_CELLS
    west, north = -180.0 + x0 * TILE_CELLS * spacing, -90.0 + (y1 + 1) * TILE_CELLS * spacing
    out = []
    for (tile_level, x, y), tile in data_tiles(tiles).items():
        if tile_level != level:
            continue
        cols = (x - x0) * TILE_CELLS + tile.u // UV_STEP
        rows = (y1 - y) * TILE_CELLS + TILE_CELLS - tile.v // UV_STEP
        corners = tile.ecef()[tile.triangles]
        for triangle, cell, _ in tin_at_cells(
            cols.astype(float), rows.astype(float), tile.positions()[2], tile.triangles, z.shape
        ):
            row, col = np.divmod(cell, z.shape[1])
            keep = valid.ravel()[cell]
            lon, lat = west + col[keep] * spacing, north - row[keep] * spacing
            out.append(heights_above_triangles(corners[triangle[keep]], lon, lat, z.ravel()[cell[keep]]))
    return np.concatenate(out) if out else np.zeros(0)


@pytest.mark.parametrize("level", range(MAX_ZOOM + 1))
def test_every_valid_cell_is_within_the_levels_error_in_3d(wide_pyramid, level):
    dem, result, layer, tiles = wide_pyramid
    stated = {entry["level"]: entry for entry in layer["metadata"]["levels"]}[level]
    errors = facet_errors(dem, layer, tiles, level)
    assert errors.size, f"level {level} has no valid cell in a triangle"
    worst = float(np.abs(errors).max())
    # Float slack: ECEF coordinates are ~6.4e6 m, a double holds them to ~1e-9 m.
    assert worst <= stated["error"] + 1e-6, f"level {level}: {worst:.4g} m from the facets, error {stated['error']:g} m"
    assert worst <= stated["maxError"] + 1e-6
    assert 0 <= stated["sagAllowance"] < stated["error"]
    assert stated["sagAllowance"] == result.levels[level].sag_allowance
    assert TILE_CELLS % stated["engineTileCells"] == 0


def test_a_level_too_coarse_for_its_error_in_3d_is_refused(tmp_path):
    """ε = 10 m at level 6 leaves level 4 (cells of 0.05°) 40 m: a triangle of its finest engine
    tile, 7 cells a side, can sag 53 m there, so no TIN cut so holds the error (deeper levels
    fit; it is the deepest that does not, and nothing is written)."""
    with pytest.raises(InputError, match="level 4's error of 40 m .* the ellipsoid's curve: raise the tolerance"):
        write_pyramid(wide_dem(tmp_path), tmp_path / "tiles", 10.0, max_zoom=6, workers=1)
    assert not (tmp_path / "tiles").exists()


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
