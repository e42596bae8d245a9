import numpy as np
import pytest

from dem_simplifier.core.report.hillshade import hillshade

NORTH_UP = (0.0, 10.0, 0.0, 0.0, 0.0, -10.0)


def test_flat_ground_is_lit_by_the_sine_of_the_sun_altitude():
    shade = hillshade(np.full((5, 6), 100.0), NORTH_UP, altitude=30.0)
    np.testing.assert_allclose(shade, 0.5)


@pytest.mark.parametrize("dy_sign", [-1, 1], ids=["rows run south", "rows run north"])
def test_slopes_facing_the_sun_are_brighter(dy_sign):
    rows, _ = np.mgrid[0:8, 0:8].astype(float)
    geotransform = (0.0, 10.0, 0.0, 0.0, 0.0, 10.0 * dy_sign)
    north = rows * dy_sign  # rises to the north whichever way the rows run
    facing_south = hillshade(north * 5.0, geotransform, azimuth=180.0)
    facing_north = hillshade(-north * 5.0, geotransform, azimuth=180.0)
    assert (facing_south > facing_north).all(), "the sun in the south lights slopes that face south"
    # A 45° slope facing the sun at 45° altitude is lit head-on.
    np.testing.assert_allclose(hillshade(north * 10.0, geotransform, azimuth=180.0, altitude=45.0), 1.0)


def test_geographic_cells_are_shaded_in_metres():
    rows, cols = np.mgrid[0:8, 0:8].astype(float)
    degrees = (10.0, 0.001, 0.0, 60.0, 0.0, -0.001)
    # At 60° N a degree of longitude is about half a degree of latitude: the same rise per cell
    # is twice as steep towards the east as towards the north.
    east = hillshade(cols * 50.0, degrees, geographic=True, azimuth=270.0)
    north = hillshade(-rows * 50.0, degrees, geographic=True, azimuth=180.0)
    assert (east > north).all()


def test_nan_stays_nan():
    z = np.arange(30.0).reshape(5, 6)
    z[2, 3] = np.nan
    assert np.isnan(hillshade(z, NORTH_UP)[2, 3])
