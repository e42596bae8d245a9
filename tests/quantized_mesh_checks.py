"""A quantized-mesh-1.0 reader and checks of terrain pyramids, written from Cesium's specification
(CesiumGS/quantized-mesh) and CesiumJS's horizon culling, sharing no code with the writer in
core/terrain_tiles: the tests decode what a client decodes and judge it themselves."""

import gzip
import json
import math
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MAX_SHORT = 32767
A, B = 6378137.0, 6356752.3142451793


@dataclass
class DecodedTile:
    """One tile as a client reads it."""

    level: int
    x: int
    y: int
    center: np.ndarray
    min_height: float
    max_height: float
    sphere_center: np.ndarray
    sphere_radius: float
    occlusion_point: np.ndarray
    u: np.ndarray
    v: np.ndarray
    height: np.ndarray
    triangles: np.ndarray
    west: np.ndarray
    south: np.ndarray
    east: np.ndarray
    north: np.ndarray
    extensions: dict
    gzipped: bool

    @property
    def bounds(self):
        size = 180.0 / 2**self.level
        return -180.0 + self.x * size, -90.0 + self.y * size, -180.0 + (self.x + 1) * size, -90.0 + (self.y + 1) * size

    def positions(self):
        """Longitude, latitude (degrees) and height (metres) of each vertex, as CesiumJS
        interpolates them: ``(1 − t)·a + t·b``."""
        west, south, east, north = self.bounds

        def lerp(a, b, t):
            return (1.0 - t) * a + t * b

        return (
            lerp(west, east, self.u / MAX_SHORT),
            lerp(south, north, self.v / MAX_SHORT),
            lerp(self.min_height, self.max_height, self.height / MAX_SHORT),
        )

    def ecef(self):
        lon, lat, h = self.positions()
        return to_ecef(lon, lat, h)

    def normals(self):
        """The oct-decoded vertex normals, or None without the extension."""
        data = self.extensions.get(1)
        if data is None:
            return None
        return oct_decode(np.frombuffer(data, np.uint8).reshape(-1, 2))

    def metadata(self):
        data = self.extensions.get(4)
        if data is None:
            return None
        (length,) = struct.unpack_from("<I", data)
        return json.loads(data[4 : 4 + length].decode("utf-8"))


def oct_decode(encoded):
    """Unit vectors of oct-encoded ``(n, 2)`` bytes: the octahedron's point, its lower half
    unfolded (Cigolle et al. 2014, as CesiumJS's AttributeCompression.octDecode)."""
    xy = encoded.astype(np.float64) / 255.0 * 2.0 - 1.0
    x, y = xy[:, 0].copy(), xy[:, 1].copy()
    z = 1.0 - np.abs(xy[:, 0]) - np.abs(xy[:, 1])
    folded = z < 0
    x[folded] = (1.0 - np.abs(xy[folded, 1])) * np.where(xy[folded, 0] >= 0, 1.0, -1.0)
    y[folded] = (1.0 - np.abs(xy[folded, 0])) * np.where(xy[folded, 1] >= 0, 1.0, -1.0)
    out = np.column_stack([x, y, z])
    return out / np.linalg.norm(out, axis=1)[:, None]


def to_ecef(lon, lat, h):
    lon, lat = np.radians(lon), np.radians(lat)
    e2 = (A * A - B * B) / (A * A)
    n = A / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
    return np.column_stack(
        [
            (n + h) * np.cos(lat) * np.cos(lon),
            (n + h) * np.cos(lat) * np.sin(lon),
            (n * (B * B) / (A * A) + h) * np.sin(lat),
        ]
    )


def geodetic_normal(lon, lat):
    """Unit normals of the WGS84 ellipsoid at geodetic longitudes and latitudes (degrees)."""
    lon, lat = np.radians(lon), np.radians(lat)
    return np.column_stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])


def heights_above_triangles(corners, lon, lat, h):
    """Signed distance, metres, along the geodetic normal from the point ``lon, lat, h`` (degrees,
    metres) to the plane of the ECEF triangle ``corners`` (shape ``(k, 3, 3)``), as Cesium draws
    it: positive where the plane is above the point.  The normal line ``P + t·n`` meets the plane
    ``m·X = m·C`` at ``t = m·(C − P) / m·n``."""
    point, normal = to_ecef(lon, lat, h), geodetic_normal(lon, lat)
    plane = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    return ((corners[:, 0] - point) * plane).sum(axis=1) / (normal * plane).sum(axis=1)


def samples_in_triangle(cols, rows):
    """``(rows, cols)`` of the grid samples inside or on the triangle with vertices at samples
    ``cols, rows`` (three whole numbers each): each edge's cross product, exact in integers, is
    zero or of the triangle's turn."""
    cols, rows = np.asarray(cols, np.int64), np.asarray(rows, np.int64)
    grid_rows, grid_cols = np.mgrid[rows.min() : rows.max() + 1, cols.min() : cols.max() + 1]
    turn = (cols[1] - cols[0]) * (rows[2] - rows[0]) - (rows[1] - rows[0]) * (cols[2] - cols[0])
    inside = np.ones(grid_rows.shape, bool)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        cross = (cols[b] - cols[a]) * (grid_rows - rows[a]) - (rows[b] - rows[a]) * (grid_cols - cols[a])
        inside &= cross * np.sign(turn) >= 0
    return grid_rows[inside], grid_cols[inside]


def errors_as_drawn(tile, z, valid):
    """Per (triangle, valid sample inside or on it) of ``tile``, whose 218 x 218 samples of the
    level's grid (from its north-west one) are ``z`` and ``valid``: the signed distance from
    the sample's elevation to the triangle as Cesium draws it, flat in ECEF, along the ellipsoid's
    normal (:func:`heights_above_triangles`), and to its heights interpolated in ``u, v`` as
    Cesium's ``interpolateHeight`` does (barycentric).  Returns ``(drawn, interpolated)``."""
    cells = z.shape[1] - 1
    step = MAX_SHORT // cells
    cols, rows = tile.u // step, cells - tile.v // step
    west, south, east, north = tile.bounds
    corners_all = tile.ecef()
    heights = tile.positions()[2]
    drawn, interpolated = [], []
    for triangle in tile.triangles:
        r, c = samples_in_triangle(cols[triangle], rows[triangle])
        keep = valid[r, c]
        r, c = r[keep], c[keep]
        if not len(r):
            continue
        u, v = c * step / MAX_SHORT, (cells - r) * step / MAX_SHORT
        lon, lat = (1.0 - u) * west + u * east, (1.0 - v) * south + v * north
        corners = np.repeat(corners_all[triangle][None], len(r), axis=0)
        drawn.append(heights_above_triangles(corners, lon, lat, z[r, c]))
        # Barycentric weights of each sample in the triangle, in u, v.
        (c0, c1, c2), (r0, r1, r2) = cols[triangle].astype(float), rows[triangle].astype(float)
        area = (c1 - c0) * (r2 - r0) - (c2 - c0) * (r1 - r0)
        w1 = ((c - c0) * (r2 - r0) - (c2 - c0) * (r - r0)) / area
        w2 = ((c1 - c0) * (r - r0) - (c - c0) * (r1 - r0)) / area
        h = heights[triangle]
        interpolated.append((1.0 - w1 - w2) * h[0] + w1 * h[1] + w2 * h[2] - z[r, c])
    if not drawn:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(drawn), np.concatenate(interpolated)


def read_tile(path, level, x, y):
    """Decode the tile file at ``path`` (gzipped or not) of tile ``level/x/y``."""
    raw = Path(path).read_bytes()
    gzipped = raw[:2] == b"\x1f\x8b"
    data = gzip.decompress(raw) if gzipped else raw
    header = struct.unpack_from("<ddd ff dddd ddd", data, 0)
    offset = 88
    (n,) = struct.unpack_from("<I", data, offset)
    offset += 4
    arrays = []
    for _ in range(3):
        zigzag = np.frombuffer(data, "<u2", n, offset).astype(np.int64)
        offset += 2 * n
        arrays.append(np.cumsum((zigzag >> 1) ^ -(zigzag & 1)))
    wide = n > 65536
    size = 4 if wide else 2
    offset += -offset % size
    (count,) = struct.unpack_from("<I", data, offset)
    offset += 4
    codes = np.frombuffer(data, "<u4" if wide else "<u2", 3 * count, offset).astype(np.int64)
    offset += size * 3 * count
    indices, highest = np.empty_like(codes), 0
    for k, code in enumerate(codes.tolist()):
        indices[k] = highest - code
        if code == 0:
            highest += 1
    edges = []
    for _ in range(4):
        (m,) = struct.unpack_from("<I", data, offset)
        offset += 4
        edges.append(np.frombuffer(data, "<u4" if wide else "<u2", m, offset).astype(np.int64))
        offset += size * m
    extensions = {}
    while offset < len(data):
        ident, length = struct.unpack_from("<BI", data, offset)
        offset += 5
        extensions[ident] = data[offset : offset + length]
        offset += length
    assert offset == len(data), "the tile has trailing bytes"
    return DecodedTile(
        level,
        x,
        y,
        np.array(header[0:3]),
        header[3],
        header[4],
        np.array(header[5:8]),
        header[8],
        np.array(header[9:12]),
        *arrays,
        indices.reshape(-1, 3),
        *edges,
        extensions,
        gzipped,
    )


def read_pyramid(folder):
    """``(layer, {(level, x, y): DecodedTile})`` of every tile file under ``folder``."""
    folder = Path(folder)
    layer = json.loads((folder / "layer.json").read_text(encoding="utf-8"))
    tiles = {}
    for path in folder.glob("*/*/*.terrain"):
        level, x, y = int(path.parent.parent.name), int(path.parent.name), int(path.stem)
        tiles[(level, x, y)] = read_tile(path, level, x, y)
    return layer, tiles


def available_tiles(layer):
    """Every ``(level, x, y)`` layer.json's ``available`` ranges list."""
    out = set()
    for level, ranges in enumerate(layer["available"]):
        for r in ranges:
            for x in range(r["startX"], r["endX"] + 1):
                for y in range(r["startY"], r["endY"] + 1):
                    out.add((level, x, y))
    return out


def horizon_margins(tile):
    """Per vertex, ``acos(1/|P|) − (angle(v, P) + acos(1/|v|))`` in the ellipsoid-scaled frame:
    the horizon occlusion point ``P`` hides vertex ``v`` from every viewpoint it is hidden from
    when this is ≥ 0 (vertices under the ellipsoid counted on it)."""
    radii = np.array([A, A, B])
    p = tile.occlusion_point
    v = tile.ecef() / radii
    v_norm = np.maximum(np.linalg.norm(v, axis=1), 1.0)
    # Angles as arctangents, which keep their precision near 0 (arccos loses half the digits).
    angle = np.arctan2(np.linalg.norm(np.cross(v, p), axis=1), v @ p)
    return math.atan(math.sqrt(p @ p - 1.0)) - (angle + np.arctan(np.sqrt(v_norm**2 - 1.0)))


def occluded(camera, point):
    """CesiumJS's ``EllipsoidalOccluder.isScaledSpacePointVisible``, negated: is the scaled-space
    ``point`` below the horizon seen from the scaled-space ``camera``?"""
    vh_squared = camera @ camera - 1.0
    vt = point - camera
    vt_dot_vc = -(vt @ camera)
    return bool(vt_dot_vc > vh_squared and vt_dot_vc * vt_dot_vc / (vt @ vt) > vh_squared)


def cesium_metadata_availability(layer, tiles):
    """The tiles CesiumJS's CesiumTerrainProvider (1.148) finds available in a pyramid whose
    layer.json lists the metadata extension, read as it reads them: both root tiles, then the
    ranges under ``available`` in the metadata of each tile it finds (``available[k]`` is level
    ``level + k + 1``, TMS rows), tiles taken from the root down.  Asserts what Cesium relies on:
    ``metadataAvailability`` in layer.json (without it CesiumJS fails on every tile with
    metadata), and ranges listed only by a tile on a level that is a multiple of it, each range
    its descendants at most that many levels below (getAvailabilityTile's availability tile)."""
    step = layer.get("metadataAvailability")
    assert isinstance(step, int) and step > 0, "metadata extension without metadataAvailability: Cesium fails"
    found = {(0, 0, 0), (0, 1, 0)}
    for key in sorted(tiles):
        level, x, y = key
        if key not in found:
            continue  # never requested: no tile Cesium read says it is there
        listed = (tiles[key].metadata() or {}).get("available", [])
        assert not listed or level % step == 0, f"tile {key} lists availability off a multiple of {step}"
        assert len(listed) <= step, f"tile {key} lists more levels than metadataAvailability"
        for offset, ranges in enumerate(listed):
            below = offset + 1
            for r in ranges:
                span = {
                    (level + below, i, j)
                    for i in range(r["startX"], r["endX"] + 1)
                    for j in range(r["startY"], r["endY"] + 1)
                }
                assert all((i >> below, j >> below) == (x, y) for _, i, j in span), f"tile {key} lists others' tiles"
                found |= span
    return found
