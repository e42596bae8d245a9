"""One terrain tile in Cesium's quantized-mesh-1.0 format, from its quantized vertices.

The layout, little-endian (CesiumGS/quantized-mesh): an 88-byte header (the tile's centre, its
lowest and highest heights as float32, its bounding sphere, its horizon occlusion point: ECEF
doubles on WGS 84, the point in ellipsoid-scaled coordinates); ``u``, ``v`` and ``height`` as
uint16 in 0..32767, each delta then zig-zag encoded; the triangles, counter-clockwise and in
Z-order, with high-water-mark encoded indices (16-bit, or 32-bit past 65536 vertices, aligned by padding); the
vertices on the west, south, east and north edges; then the extensions: oct-encoded vertex
normals (id 1) and a JSON metadata object (id 4).

The header is computed from the tile's vertices as a client decodes them (longitude and latitude
interpolated across the tile, heights between the header's two): the bounding sphere holds every
one, and the horizon occlusion point is Cesium's (``EllipsoidalOccluder
.computeHorizonCullingPointFromVertices``, the "Horizon culling" post of the Cesium blog): on the
ray through the sphere's centre in scaled space (coordinates divided by the ellipsoid's radii, so
the ellipsoid is the unit sphere), the nearest point whose horizon cone holds each vertex's:
``acos(1 / |P|) ≥ angle(v, P) + acos(1 / |v|)`` for every vertex ``v`` (those below the ellipsoid
counted on it), so that when ``P`` is below the horizon, so is the whole tile.
"""

import json
import struct
from dataclasses import dataclass, replace

import numpy as np

from .scheme import QUANTIZED_MAX, WGS84_A, WGS84_B, tile_bounds

HEADER = struct.Struct("<3d2f4d3d")
OCT_VERTEX_NORMALS = 1
METADATA = 4
# More vertices than this need 32-bit indices.
MAX_16BIT_VERTICES = 65536
# Bits of a triangle's u or v summed over its corners (3 · 32767 < 2¹⁷).
CENTROID_BITS = 17


@dataclass(frozen=True)
class QuantizedTile:
    """A tile's mesh as quantized-mesh stores it.

    Attributes
    ----------
    level, x, y : int
        The tile, TMS (``y`` from the south).
    u, v, height : ndarray of uint16, shape (n,)
        Quantized coordinates, 0..32767 across the tile and between the two heights.
    triangles : ndarray of int64, shape (m, 3)
        Vertex indices, counter-clockwise in ``u, v``.
    min_height, max_height : float
        The heights that ``height`` 0 and 32767 stand for (float32 values: the header stores them so).
    """

    level: int
    x: int
    y: int
    u: np.ndarray
    v: np.ndarray
    height: np.ndarray
    triangles: np.ndarray
    min_height: float
    max_height: float

    def decoded(self):
        """``(longitude, latitude, height)`` of every vertex as a client decodes them (degrees,
        metres), each a linear interpolation between the tile's edges or heights."""
        west, south, east, north = tile_bounds(self.level, self.x, self.y)
        return (
            _lerp(west, east, self.u / QUANTIZED_MAX),
            _lerp(south, north, self.v / QUANTIZED_MAX),
            _lerp(self.min_height, self.max_height, self.height / QUANTIZED_MAX),
        )


def _lerp(start, end, t):
    """Cesium's ``CesiumMath.lerp``: ``(1 − t)·start + t·end``."""
    return (1.0 - t) * start + t * end


def geodetic_to_ecef(longitude, latitude, height):
    """ECEF ``(n, 3)`` of WGS 84 longitudes and latitudes in degrees, heights in metres."""
    lon, lat = np.radians(longitude), np.radians(latitude)
    e2 = 1.0 - (WGS84_B / WGS84_A) ** 2
    normal = WGS84_A / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
    return np.column_stack(
        [
            (normal + height) * np.cos(lat) * np.cos(lon),
            (normal + height) * np.cos(lat) * np.sin(lon),
            (normal * (1.0 - e2) + height) * np.sin(lat),
        ]
    )


def bounding_sphere(points):
    """``(centre, radius)`` of a sphere holding every point: the centre of their bounding box and
    the farthest point's distance from it, a little more for the rounding of a client's check."""
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    radius = float(np.sqrt(((points - centre) ** 2).sum(axis=1).max()))
    return centre, radius * (1.0 + 1e-12) + 1e-6


def horizon_occlusion_point(points, direction):
    """The horizon occlusion point of ``points`` (ECEF ``(n, 3)``) on the ray through
    ``direction`` (ECEF), in ellipsoid-scaled coordinates (see the module docstring); NaN when no
    point on that ray hides them all (a tile spanning too much of the globe, with a vertex a
    quarter turn or more from the ray: a NaN point is never below the horizon in Cesium's test)."""
    radii = np.array([WGS84_A, WGS84_A, WGS84_B])
    ray = direction / radii
    ray = ray / np.linalg.norm(ray)
    scaled = points / radii
    magnitude = np.linalg.norm(scaled, axis=1)
    unit = scaled / magnitude[:, None]
    magnitude = np.maximum(magnitude, 1.0)
    cos_alpha = unit @ ray
    sin_alpha = np.linalg.norm(np.cross(unit, ray), axis=1)
    cos_beta = 1.0 / magnitude
    sin_beta = np.sqrt(magnitude**2 - 1.0) * cos_beta
    denominator = cos_alpha * cos_beta - sin_alpha * sin_beta
    if (denominator <= 0).any():
        return np.full(3, np.nan)
    return ray * float((1.0 / denominator).max())


def geodetic_up(longitude, latitude):
    """The ellipsoid's outward unit normals ``(n, 3)`` (ECEF) at longitudes and latitudes in degrees."""
    lon, lat = np.radians(longitude), np.radians(latitude)
    return np.column_stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])


# A face whose doubled area is below this fraction of its longest edge squared is degenerate: at
# a pole a tile's corner vertices share one ECEF point, and their sliver faces point anywhere.
DEGENERATE_FACE = 1e-12


def vertex_normals(points, triangles, up):
    """Unit normals ``(n, 3)`` of the vertices (ECEF ``points``): the area-weighted sum of their
    non-degenerate triangles' normals; ``up`` (the geodetic up of each vertex) for a vertex with
    no such triangle or on a pole, where one point stands for a whole tile edge."""
    a, b, c = (points[triangles[:, k]] for k in range(3))
    faces = np.cross(b - a, c - a)
    longest = np.max([((b - a) ** 2).sum(1), ((c - b) ** 2).sum(1), ((a - c) ** 2).sum(1)], axis=0)
    faces[np.linalg.norm(faces, axis=1) <= DEGENERATE_FACE * longest] = 0.0
    sums = np.zeros_like(points)
    for k in range(3):
        np.add.at(sums, triangles[:, k], faces)
    lengths = np.linalg.norm(sums, axis=1)
    use_up = (lengths == 0) | (np.abs(up[:, 2]) == 1.0)
    sums[use_up], lengths[use_up] = up[use_up], 1.0
    return sums / lengths[:, None]


def oct_encode(normals):
    """Cesium's oct encoding (``AttributeCompression.octEncode``) of unit vectors ``(n, 3)``:
    ``(n, 2)`` uint8, the octahedron's lower half folded over the upper."""
    p = normals / np.abs(normals).sum(axis=1)[:, None]
    x, y = p[:, 0].copy(), p[:, 1].copy()
    below = p[:, 2] < 0
    sign_x, sign_y = np.where(x >= 0, 1.0, -1.0), np.where(y >= 0, 1.0, -1.0)
    x[below], y[below] = (1.0 - np.abs(p[below, 1])) * sign_x[below], (1.0 - np.abs(p[below, 0])) * sign_y[below]
    return np.rint((np.clip(np.column_stack([x, y]), -1.0, 1.0) * 0.5 + 0.5) * 255.0).astype(np.uint8)


def zigzag_deltas(values):
    """``values`` (0..32767) as the zig-zag encoded deltas from each previous value (from 0)."""
    delta = np.diff(values.astype(np.int32), prepend=0)
    return ((delta << 1) ^ (delta >> 31)).astype(np.uint16)


def high_water_mark(indices):
    """``indices`` (each new vertex numbered one past the highest before it) high-water-mark
    encoded: each as the highest index so far, plus one, less itself."""
    flat = indices.ravel().astype(np.int64)
    highest = np.concatenate([[0], np.maximum.accumulate(flat)[:-1] + 1])
    return highest - flat


def z_order(tile):
    """``tile`` with its triangles sorted along the Z-order (Morton) curve of their centroids in
    ``u, v``: neighbours come one after the other, and so do the vertices they first use (see
    :func:`first_use_order`), which keeps the deltas small and repeated for gzip.  The engine's
    triangles come in the order it refined them: so the Front Range's largest tiles are a third
    smaller, its pyramid a fifth."""
    sums = tile.u[tile.triangles].astype(np.int64).sum(axis=1), tile.v[tile.triangles].astype(np.int64).sum(axis=1)
    code = np.zeros(len(tile.triangles), np.int64)
    for bit in range(CENTROID_BITS):
        for axis, values in enumerate(sums):
            code |= ((values >> bit) & 1) << (2 * bit + axis)
    return replace(tile, triangles=tile.triangles[np.argsort(code, kind="stable")])


def first_use_order(tile):
    """``tile`` with its vertices renumbered in the order the triangles first use them, as
    high-water-mark encoding needs; vertices no triangle uses are dropped."""
    flat = tile.triangles.ravel()
    _, first = np.unique(flat, return_index=True)
    order = flat[np.sort(first)]
    renumber = np.empty(len(tile.u), np.int64)
    renumber[order] = np.arange(len(order))
    return QuantizedTile(
        tile.level,
        tile.x,
        tile.y,
        tile.u[order],
        tile.v[order],
        tile.height[order],
        renumber[tile.triangles],
        tile.min_height,
        tile.max_height,
    )


def encode_tile(tile, normals=False, metadata=None):
    """The quantized-mesh-1.0 bytes (not yet gzipped) of ``tile``, its triangles in
    :func:`z_order` and its vertices renumbered by :func:`first_use_order`; with the oct-encoded
    normals extension when ``normals``, and the metadata extension holding the JSON object
    ``metadata`` when one is given."""
    tile = first_use_order(z_order(tile))
    longitude, latitude, height = tile.decoded()
    points = geodetic_to_ecef(longitude, latitude, height)
    centre, radius = bounding_sphere(points)
    occlusion = horizon_occlusion_point(points, centre)
    parts = [
        HEADER.pack(*centre, tile.min_height, tile.max_height, *centre, radius, *occlusion),
        struct.pack("<I", len(tile.u)),
    ]
    parts += [zigzag_deltas(values).tobytes() for values in (tile.u, tile.v, tile.height)]
    wide = len(tile.u) > MAX_16BIT_VERTICES
    index_type, alignment = (np.uint32, 4) if wide else (np.uint16, 2)
    written = sum(len(part) for part in parts)
    parts.append(b"\0" * (-written % alignment))
    parts.append(struct.pack("<I", len(tile.triangles)))
    parts.append(high_water_mark(tile.triangles).astype(index_type).tobytes())
    for edge in edge_indices(tile):
        parts.append(struct.pack("<I", len(edge)))
        parts.append(edge.astype(index_type).tobytes())
    if normals:
        encoded = oct_encode(vertex_normals(points, tile.triangles, geodetic_up(longitude, latitude))).tobytes()
        parts.append(struct.pack("<BI", OCT_VERTEX_NORMALS, len(encoded)) + encoded)
    if metadata is not None:
        text = json.dumps(metadata, separators=(",", ":")).encode("utf-8")
        parts.append(struct.pack("<BII", METADATA, len(text) + 4, len(text)) + text)
    return b"".join(parts)


def edge_indices(tile):
    """The vertices on the west, south, east and north edges: west and east from south to north,
    south and north from west to east."""
    u, v = tile.u, tile.v
    out = []
    for on_edge, along in ((u == 0, v), (v == 0, u), (u == QUANTIZED_MAX, v), (v == QUANTIZED_MAX, u)):
        index = np.flatnonzero(on_edge)
        out.append(index[np.argsort(along[index], kind="stable")])
    return out
