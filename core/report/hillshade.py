"""Hillshades of gridded surfaces, the picture users judge a terrain by."""

import numpy as np

from ..slope import METRES_PER_DEGREE_LATITUDE, METRES_PER_DEGREE_LONGITUDE


def hillshade(surface, geotransform, geographic=False, azimuth=315.0, altitude=45.0, z_factor=1.0):
    """Lambertian hillshade of a gridded surface, lit from ``azimuth`` at ``altitude`` degrees.

    Parameters
    ----------
    surface : ndarray, shape (rows, cols)
        Elevations; NaN where there is none.
    geotransform : sequence of 6 floats
        GDAL geotransform of the grid (north-up).
    geographic : bool
        x and y are degrees: cell sizes are converted to metres at each row's latitude, so a
        surface in metres is shaded with its true slopes.
    azimuth, altitude : float
        Direction the light comes from, degrees clockwise from north, and its height above the
        horizon in degrees (315 and 45 are the cartographic convention).
    z_factor : float
        Vertical exaggeration.

    Returns
    -------
    ndarray of float64, shape (rows, cols)
        Brightness in [0, 1]; NaN where the surface, or a neighbour its gradient needs, is NaN.
    """
    z = np.asarray(surface, dtype=np.float64) * z_factor
    if min(z.shape) < 2:
        return np.full(z.shape, np.nan)
    _, dx, _, y0, _, dy = geotransform
    dx_metres = np.full(z.shape[0], abs(dx))
    dy_metres = abs(dy)
    if geographic:
        latitude = y0 + (np.arange(z.shape[0]) + 0.5) * dy
        dx_metres = dx_metres * METRES_PER_DEGREE_LONGITUDE * np.cos(np.radians(latitude))
        dy_metres = dy_metres * METRES_PER_DEGREE_LATITUDE
    # Gradients towards east and north: columns run east when dx > 0, rows run north when dy > 0.
    d_row, d_col = np.gradient(z)
    east = d_col / dx_metres[:, None] * np.sign(dx)
    north = d_row / dy_metres * np.sign(dy)
    sun_azimuth = np.radians(azimuth)
    sun_altitude = np.radians(altitude)
    # The light's direction (east, north, up) and the surface normal (-east, -north, 1).
    light = np.array(
        [np.sin(sun_azimuth) * np.cos(sun_altitude), np.cos(sun_azimuth) * np.cos(sun_altitude), np.sin(sun_altitude)]
    )
    shade = (-east * light[0] - north * light[1] + light[2]) / np.sqrt(1.0 + east**2 + north**2)
    shade[np.isnan(z)] = np.nan  # central differences skip the cell itself
    return np.clip(shade, 0.0, 1.0)
