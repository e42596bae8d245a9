"""Fixtures of the core tests: terrains made in code and the real DEMs in ../shared."""

from pathlib import Path

import numpy as np
import pytest
from terrain import fractal_terrain

REPO = Path(__file__).resolve().parents[2]
SHARED_DEMS = REPO.parent / "shared" / "data" / "dems"
BUNDLED_DEMS = REPO / "resources" / "sample_dem"

# A north-up geotransform with non-square 30 m x 20 m cells.
GEOTRANSFORM = (500_000.0, 30.0, 0.0, 4_200_000.0, 0.0, -20.0)


def real_dems():
    """Paths of the bundled DEMs and, where that folder exists, of ../shared/data/dems."""
    paths = sorted(BUNDLED_DEMS.glob("*.tif"))
    if SHARED_DEMS.is_dir():
        paths += sorted(SHARED_DEMS.glob("*.tif"))
    return paths


def _smooth(n=65):
    y, x = np.mgrid[0:n, 0:n] / (n - 1)
    return 100 * np.sin(3 * x) * np.cos(2 * y) + 40 * x * y


def _with_holes_and_islands(n=129):
    z = fractal_terrain(n, seed=7, relief=300.0)
    y, x = np.mgrid[0:n, 0:n]
    z[(y - 40) ** 2 + (x - 60) ** 2 < 18**2] = -9999.0  # a round void
    z[:, 90:93] = -9999.0  # a strip cutting off an island on the east
    z[100:, :30] = -9999.0  # a ragged corner
    z[110, 10] = 5.0  # a one-cell island inside it
    return z


TERRAINS = {
    "smooth": lambda: _smooth(),
    "fractal": lambda: fractal_terrain(129, seed=1),
    "rough fractal": lambda: fractal_terrain(65, seed=2, roughness=0.8),
    "holes and islands": _with_holes_and_islands,
    "constant": lambda: np.full((20, 30), 42.0),
    "2x2": lambda: np.array([[1.0, 2.0], [3.0, 7.0]]),
    "NaN-laden": lambda: np.where(np.random.default_rng(3).random((60, 50)) < 0.2, np.nan, _smooth(60)[:, :50]),
    "int16": lambda: np.round(fractal_terrain(65, seed=4, relief=500.0)).astype(np.int16),
}


@pytest.fixture(params=sorted(TERRAINS), ids=str)
def terrain(request):
    """(name, band array) of each synthetic terrain; nodata is -9999 where present."""
    return request.param, TERRAINS[request.param]()
