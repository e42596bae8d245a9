"""The meshes of the export tests, and the independent readers that check what was written."""

import json
import struct
import subprocess
from functools import cache
from pathlib import Path

import numpy as np
from osgeo import gdal, osr
from sample_dems import FRONT_RANGE

from dem_simplifier.core.exports.mesh import ExportMesh
from dem_simplifier.core.sampling import read_dem
from dem_simplifier.core.tin import simplify_grid

REPO = Path(__file__).resolve().parents[3]
# Where `make deps` installs the Khronos glTF Validator (TEST_NPM_PACKAGES in the Makefile).
GLTF_VALIDATOR = REPO / "build" / "gltf-validator"
VALIDATE_GLTF = Path(__file__).with_name("validate_gltf.js")


def utm_wkt(zone=13):
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(32600 + zone)
    return srs.ExportToWkt()


@cache
def front_range_tin():
    """A TIN of ours: the bundled Front Range DEM (EPSG:4326) simplified to 50 m, as corners."""
    tin = simplify_grid(read_dem(FRONT_RANGE), 50.0)
    return tin.vertices[tin.triangles], gdal.Open(str(FRONT_RANGE)).GetProjection()


def ours():
    corners, crs_wkt = front_range_tin()
    return ExportMesh.from_corners(corners, crs_wkt)


def foreign_corners(size=6, seed=0):
    """The corners of a foreign tool's TIN of a z = f(x, y) surface in UTM: the triangles of a
    grid, shuffled, each starting at any of its corners and half of them clockwise."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(size) * 30.0 + 480000.0, np.arange(size) * 30.0 + 4400000.0)
    z = 1500.0 + 0.02 * (x - 480000.0) + 5.0 * np.sin((y - 4400000.0) / 40.0)
    points = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    cell = (np.arange(size - 1)[:, None] * size + np.arange(size - 1)[None, :]).ravel()
    triangles = np.concatenate(
        [np.stack([cell, cell + 1, cell + size + 1], 1), np.stack([cell, cell + size + 1, cell + size], 1)]
    )
    triangles = triangles[rng.permutation(len(triangles))]
    triangles = np.take_along_axis(triangles, (np.arange(3) + rng.integers(0, 3, (len(triangles), 1))) % 3, 1)
    clockwise = rng.random(len(triangles)) < 0.5
    triangles[clockwise] = triangles[clockwise][:, ::-1]
    return points[triangles]


def foreign():
    return ExportMesh.from_corners(foreign_corners(), utm_wkt())


def grid_mesh(size, crs_wkt=""):
    """A grid of size² vertices in metres, two triangles a cell."""
    x, y = np.meshgrid(np.arange(size, dtype=float), np.arange(size, dtype=float))
    vertices = np.stack([x.ravel(), y.ravel(), np.hypot(x - size / 2, y - size / 2).ravel()], axis=1)
    cell = (np.arange(size - 1)[:, None] * size + np.arange(size - 1)[None, :]).ravel()
    triangles = np.concatenate(
        [np.stack([cell, cell + 1, cell + size + 1], 1), np.stack([cell, cell + size + 1, cell + size], 1)]
    )
    return ExportMesh(vertices, triangles, crs_wkt)


def plan_areas(positions, triangles, up_axis=2):
    """Twice the signed area of each triangle seen from above (+up), in the (east, north) plane."""
    east = positions[:, 0]
    north = positions[:, 1] if up_axis == 2 else -positions[:, 2]
    a, b, c = triangles.T
    return (east[b] - east[a]) * (north[c] - north[a]) - (north[b] - north[a]) * (east[c] - east[a])


def glb_document(path):
    """The JSON chunk of a .glb, read by its header: magic, version, chunk length and type."""
    data = Path(path).read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data)
    chunk_length, chunk_type = struct.unpack_from("<II", data, 12)
    assert (magic, version, length, chunk_type) == (b"glTF", 2, len(data), 0x4E4F534A)
    return json.loads(data[20 : 20 + chunk_length])


def khronos_reports(*paths):
    """The Khronos glTF Validator's report of each file (run by node on the npm package)."""
    package = GLTF_VALIDATOR / "node_modules" / "gltf-validator"
    assert package.is_dir(), f"no glTF Validator in {GLTF_VALIDATOR}: run `make deps`"
    done = subprocess.run(
        ["node", str(VALIDATE_GLTF), str(GLTF_VALIDATOR), *map(str, paths)],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    return [json.loads(line) for line in done.stdout.splitlines()]
