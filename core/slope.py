"""Slope and aspect of triangles, and the length of a degree that puts geographic coordinates
in metres for them, for every package that measures a surface (TINs, realism, reports)."""

import numpy as np

from .batching import in_parts, thread_parts

# Triangles per vectorized batch: about 200 bytes of temporaries each.
TRIANGLES_PER_BATCH = 1 << 16
# Metres per degree of latitude, and of longitude at the equator (WGS 84 mean values).
METRES_PER_DEGREE_LATITUDE = 110_574.0
METRES_PER_DEGREE_LONGITUDE = 111_320.0


def degree_lengths(latitude):
    """Metres per degree of longitude and of latitude at each ``latitude`` (degrees, shape (n,)),
    as columns of shape (n, 2)."""
    return np.column_stack(
        [
            METRES_PER_DEGREE_LONGITUDE * np.cos(np.radians(latitude)),
            np.full(len(latitude), METRES_PER_DEGREE_LATITUDE),
        ]
    )


def slope_aspect(vertices, triangles, geographic=False):
    """Slope and aspect, in degrees, of each planar triangle.

    Parameters
    ----------
    vertices : ndarray, shape (n, 3)
        World coordinates; with ``geographic=True`` x and y are longitude and latitude in
        degrees and z is in metres.
    triangles : ndarray of int, shape (m, 3)
    geographic : bool
        Convert degrees to metres at each triangle's mean latitude.

    Returns
    -------
    slope_deg, aspect_deg : ndarray, shape (m,)
        Slope from horizontal; aspect is the downslope azimuth clockwise from north in
        ``[0, 360)``, NaN on flat triangles.
    """
    dtype = np.result_type(np.asarray(vertices).dtype, np.float16)
    slope, aspect = np.empty(len(triangles), dtype), np.empty(len(triangles), dtype)

    def batches(first, last):
        for start in range(first, last, TRIANGLES_PER_BATCH):
            part = slice(start, min(start + TRIANGLES_PER_BATCH, last))
            slope[part], aspect[part] = _slope_aspect(vertices, triangles[part], geographic)

    # Batches on threads at once: numpy's loops release the GIL.
    in_parts(batches, thread_parts(len(triangles), TRIANGLES_PER_BATCH))
    return slope, aspect


def _slope_aspect(vertices, triangles, geographic):
    """:func:`slope_aspect` of one batch of triangles."""
    p = vertices[triangles]
    u = p[:, 1] - p[:, 0]
    v = p[:, 2] - p[:, 0]
    if geographic:
        scale = np.column_stack([degree_lengths(p[:, :, 1].mean(axis=1)), np.ones(len(p))])
        u, v = u * scale, v * scale
    normal = np.cross(u, v)
    # Gradient of the plane n . (x, y, z) = d: dz/dx = -nx/nz, dz/dy = -ny/nz.  A triangle with no
    # area in plan (nz = 0, a sliver of the exact partition) is vertical, facing along (nx, ny).
    vertical = normal[:, 2] == 0
    nz = np.where(vertical, 1.0, normal[:, 2])
    gx = -normal[:, 0] / nz
    gy = -normal[:, 1] / nz
    slope = np.degrees(np.arctan(np.hypot(gx, gy)))
    slope[vertical] = 90.0
    aspect = np.degrees(np.arctan2(-gx, -gy)) % 360.0
    aspect[(gx == 0) & (gy == 0)] = np.nan
    return slope, aspect
