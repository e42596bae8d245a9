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
    vertices = np.asarray(vertices)
    dtype = np.result_type(vertices.dtype, np.float16)
    slope, aspect = np.empty(len(triangles), dtype), np.empty(len(triangles), dtype)
    # Coordinates and corners as contiguous columns: gathers by ``take`` from them cost a third
    # of ``vertices[triangles]``'s, and each component of the normal is then one pass.
    x, y, z = (np.ascontiguousarray(vertices[:, k]) for k in range(3))

    def batches(first, last):
        for start in range(first, last, TRIANGLES_PER_BATCH):
            part = slice(start, min(start + TRIANGLES_PER_BATCH, last))
            corners = [np.ascontiguousarray(triangles[part, k]) for k in range(3)]
            slope[part], aspect[part] = _slope_aspect(x, y, z, corners, geographic)

    # Batches on threads at once: numpy's loops release the GIL.
    in_parts(batches, thread_parts(len(triangles), TRIANGLES_PER_BATCH))
    return slope, aspect


def _slope_aspect(x, y, z, corners, geographic):
    """:func:`slope_aspect` of one batch of triangles, with corners ``a, b, c`` (arrays of
    vertex ids) of the vertices at ``x, y, z``."""
    a, b, c = corners

    def edges(values):
        first = values.take(a)
        return values.take(b) - first, values.take(c) - first

    (ux, vx), (uy, vy), (uz, vz) = edges(x), edges(y), edges(z)
    if geographic:
        metres_x, metres_y = degree_lengths((y.take(a) + y.take(b) + y.take(c)) / 3.0).T
        ux, vx, uy, vy = ux * metres_x, vx * metres_x, uy * metres_y, vy * metres_y
    # The normal u x v.  Gradient of the plane n . (x, y, z) = d: dz/dx = -nx/nz, dz/dy = -ny/nz.
    # A triangle with no area in plan (nz = 0, a sliver of the exact partition) is vertical,
    # facing along (nx, ny).
    gx = uz * vy - uy * vz
    gy = ux * vz - uz * vx
    nz = ux * vy - uy * vx
    vertical = nz == 0
    nz[vertical] = 1.0
    gx /= nz
    gy /= nz
    slope = np.degrees(np.arctan(np.hypot(gx, gy)))
    slope[vertical] = 90.0
    aspect = np.degrees(np.arctan2(-gx, -gy)) % 360.0
    aspect[(gx == 0) & (gy == 0)] = np.nan
    return slope, aspect
