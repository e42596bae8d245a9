"""The pyramid demsimplifier:terraintiles writes, loaded by a real client: CesiumJS's
CesiumTerrainProvider in headless Chromium, from a server on 127.0.0.1 (tests/cesium_client.py).

The test takes a screenshot into a temporary folder; with DEM_SIMPLIFIER_CESIUM_SCREENSHOT set
to a path (``make screenshots`` sets resources/doc/terrain_tiles.png) it writes it there too.
"""

import math
import os

import numpy as np
import pytest
from cesium_client import chromium_problem, load_in_cesium
from pyramid_layout import available_tiles, dem_bounds, layer_json, tiles_on_disk
from sample_dems import FRONT_RANGE

from dem_simplifier.core.sampling import read_dem

TOLERANCE = 5.0
# The picture's sun: noon over the Front Range at midsummer, so the normals shade its relief.
SUN_TIME = "2024-06-21T19:00:00Z"
VERTICAL_EXAGGERATION = 2.0
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def chromium():
    problem = chromium_problem()
    if problem is not None:
        pytest.skip(problem)


@pytest.fixture(scope="module")
def front_range_pyramid(provider, tmp_path_factory):
    import processing

    folder = tmp_path_factory.mktemp("cesium") / "tiles"
    results = processing.run(
        "demsimplifier:terraintiles",
        {
            "INPUT": str(FRONT_RANGE),
            "BAND": 1,
            "TOLERANCE": TOLERANCE,
            "VERTEX_NORMALS": True,
            "METADATA": True,
            "OUTPUT": str(folder),
        },
    )
    assert results["TILE_COUNT"] > 0
    return folder


def level_samples(level, count=40):
    """``count`` points of ``level``'s sample grid (tiles of 217 cells, sample centres on every tile
    boundary: the ``i``-th at −180° + i·spacing) inside the Front Range DEM, off its outer cells,
    and the DEM interpolated bilinearly between its cell centres there: the level's grid values
    where, as here, the level's samples are denser than the DEM's cells."""
    grid = read_dem(FRONT_RANGE)
    x0, dx, _, y0, _, dy = grid.geotransform
    rows, cols = grid.z.shape
    spacing = 180.0 / 2**level / 217
    assert spacing < dx, "the level's samples are denser than the DEM's cells"
    lon = np.arange(math.ceil((x0 + 2 * dx + 180) / spacing), math.floor((x0 + (cols - 2) * dx + 180) / spacing))
    lat = np.arange(math.ceil((y0 + (rows - 2) * dy + 90) / spacing), math.floor((y0 + 2 * dy + 90) / spacing))
    chosen = np.random.default_rng(20).choice(len(lon) * len(lat), count, replace=False)
    lon, lat = lon[chosen % len(lon)] * spacing - 180, lat[chosen // len(lon)] * spacing - 90
    col, row = (lon - x0) / dx - 0.5, (lat - y0) / dy - 0.5
    c0, r0 = np.floor(col).astype(int), np.floor(row).astype(int)
    fc, fr = col - c0, row - r0
    z = grid.z
    south_row = z[r0 + 1, c0] * (1 - fc) + z[r0 + 1, c0 + 1] * fc
    values = (z[r0, c0] * (1 - fc) + z[r0, c0 + 1] * fc) * (1 - fr) + south_row * fr
    return np.column_stack([lon, lat]), values


def test_cesium_loads_every_tile_without_an_error_and_draws_the_dem(chromium, front_range_pyramid, tmp_path):
    max_zoom = len(layer_json(front_range_pyramid)["available"]) - 1
    points, elevations = level_samples(max_zoom)
    grid = read_dem(FRONT_RANGE)
    report = load_in_cesium(
        front_range_pyramid,
        {
            "bounds": dem_bounds(FRONT_RANGE),
            "heightRange": [float(np.nanmin(grid.z)), float(np.nanmax(grid.z))],
            "points": points.tolist(),
            "normals": True,
            "metadata": True,
            "sunTime": SUN_TIME,
            "verticalExaggeration": VERTICAL_EXAGGERATION,
        },
    )
    if not report.webgl:
        pytest.skip("headless Chromium has no WebGL 2 here (SwiftShader missing), so CesiumJS cannot draw")

    assert report.failed_requests == [], "every request succeeded"
    assert report.console_errors == [] and report.tile_errors == []
    origin = report.resources[0].split("/")[:3]
    assert all(url.split("/")[:3] == origin for url in report.resources), "nothing but the local server was asked"
    requested = report.tile_requests
    written = tiles_on_disk(front_range_pyramid)
    assert requested and requested <= written <= available_tiles(layer_json(front_range_pyramid))
    assert max_zoom in {level for level, _, _ in requested}, "Cesium refined to the most detailed level"
    assert report.has_vertex_normals and report.has_metadata
    # Cesium's own heights from its most detailed tiles, at samples of their grid: within ε of the DEM.
    assert np.abs(np.array(report.heights) - elevations).max() <= TOLERANCE

    screenshot = tmp_path / "terrain_tiles.png"
    screenshot.write_bytes(report.screenshot)
    assert report.screenshot.startswith(PNG_SIGNATURE)
    colours = _distinct_colours(screenshot)
    assert colours > 50, f"the globe shows the DEM's relief, not a flat colour ({colours} colours)"
    refreshed = os.environ.get("DEM_SIMPLIFIER_CESIUM_SCREENSHOT")
    if refreshed:
        save_in_256_colours(screenshot, refreshed)


def save_in_256_colours(source, destination):
    """The PNG ``source`` saved at ``destination`` with a palette of 256 colours, dithered, as
    docs/tools/make_screenshots.py saves the README's other pictures."""
    from qgis.PyQt.QtCore import Qt
    from qgis.PyQt.QtGui import QImage

    dither = Qt.ImageConversionFlag.DiffuseDither | Qt.ImageConversionFlag.PreferDither
    image = QImage(str(source)).convertToFormat(QImage.Format.Format_Indexed8, dither)
    assert image.save(str(destination)), f"cannot write {destination}"


def _distinct_colours(path):
    from qgis.PyQt.QtGui import QImage

    image = QImage(str(path))
    assert not image.isNull(), f"{path} is no image"
    return len({image.pixel(x, y) for x in range(0, image.width(), 5) for y in range(0, image.height(), 5)})
