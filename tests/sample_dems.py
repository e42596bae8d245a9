"""The DEMs bundled in resources/sample_dem, with tolerances that keep test runs short."""

from pathlib import Path

SAMPLE_DEMS = Path(__file__).resolve().parents[1] / "resources" / "sample_dem"

# Mountains, 144 x 240 cells, EPSG:4326, 1943..3286 m, no nodata.
FRONT_RANGE = SAMPLE_DEMS / "landlab_srtm_frontrange_CO.tif"
FRONT_RANGE_TOLERANCE = 20.0

# Tidal marsh, 452 x 300 cells, no CRS, -2.6..8.5 m, 35152 nodata cells.
TIDAL_MARSH = SAMPLE_DEMS / "landlab_tidal_marsh_zSW3_2m.tif"
TIDAL_MARSH_TOLERANCE = 0.5
