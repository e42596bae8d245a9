"""Checks of a tiled TIN's mesh that share nothing with the tiling: conformity from the triangles
alone and the TIN as a set of triangles, shared by the tiling tests; and a GeoTIFF block made
unreadable, for their failure cases."""

import numpy as np
from osgeo import gdal


def grid_vertices(grid, tin):
    """Vertex ``(cols, rows)`` in grid index space, from the world coordinates."""
    x0, dx, _, y0, _, dy = grid.geotransform
    cols = np.rint((tin.vertices[:, 0] - x0) / dx - 0.5).astype(np.int64)
    rows = np.rint((tin.vertices[:, 1] - y0) / dy - 0.5).astype(np.int64)
    return cols, rows


def conformity_defects(cols, rows, triangles):
    """Counts of what makes a triangle mesh on lattice points non-conforming: edges used by more
    than two triangles or twice in one direction (overlaps, folds), triangles of zero area or not
    consistently oriented, vertices repeated, and T-junctions (a vertex strictly inside an edge).
    """
    x, y = cols[triangles], rows[triangles]
    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    a = triangles.ravel()
    b = np.roll(triangles, -1, axis=1).ravel()
    n = max(len(cols), 1)
    directed = a * n + b
    undirected = np.minimum(a, b) * n + np.maximum(a, b)
    _, directed_count = np.unique(directed, return_counts=True)
    _, undirected_count = np.unique(undirected, return_counts=True)
    keys = rows * (cols.max(initial=0) + 1) + cols
    # Lattice points strictly inside each edge: (gcd - 1) of them, evenly spaced.
    dx, dy = cols[b] - cols[a], rows[b] - rows[a]
    g = np.gcd(np.abs(dx), np.abs(dy))
    inside = np.flatnonzero(g > 1)
    reps = g[inside] - 1
    step = np.repeat(np.arange(len(inside)), reps)
    k = np.arange(reps.sum()) - np.repeat(np.cumsum(reps) - reps, reps) + 1
    px = cols[a[inside]][step] + dx[inside][step] // g[inside][step] * k
    py = rows[a[inside]][step] + dy[inside][step] // g[inside][step] * k
    width = cols.max(initial=0) + 1
    t_junctions = int(np.count_nonzero(np.isin(py * width + px, keys)))
    return {
        "zero_area": int(np.count_nonzero(area == 0)),
        "mixed_orientation": int(min(np.count_nonzero(area > 0), np.count_nonzero(area < 0))),
        "edges_over_two": int(np.count_nonzero(undirected_count > 2)),
        "edges_twice_one_way": int(np.count_nonzero(directed_count > 1)),
        "repeated_vertices": len(keys) - len(np.unique(keys)),
        "t_junctions": t_junctions,
    }


def assert_conforming(grid, tin):
    cols, rows = grid_vertices(grid, tin)
    defects = conformity_defects(cols, rows, tin.triangles)
    assert not any(defects.values()), defects


def triangle_set(corners):
    """Triangles given by their corner coordinates (m, 3, xyz) as a sorted list, each triangle its
    sorted corners rounded to 1e-6: the same for two TINs of the same triangles, whatever their ids,
    order and orientation."""
    rounded = np.round(np.asarray(corners, dtype=np.float64), 6).tolist()
    return sorted(tuple(sorted(map(tuple, triangle))) for triangle in rounded)


def edges_on_line(cols, rows, triangles, axis, line):
    """How many triangles hold each edge lying on grid row (axis 0) or column (axis 1) ``line``."""
    along = rows if axis == 0 else cols
    a, b = triangles.ravel(), np.roll(triangles, -1, axis=1).ravel()
    on = (along[a] == line) & (along[b] == line)
    n = len(cols)
    _, count = np.unique(np.minimum(a[on], b[on]) * n + np.maximum(a[on], b[on]), return_counts=True)
    return count


def corrupt_block(path, block=(1, 1)):
    """Overwrite the compressed bytes of one block of a tiled GeoTIFF with garbage."""
    dataset = gdal.Open(str(path))
    band = dataset.GetRasterBand(1)
    offset = int(band.GetMetadataItem(f"BLOCK_OFFSET_{block[0]}_{block[1]}", "TIFF"))
    size = int(band.GetMetadataItem(f"BLOCK_SIZE_{block[0]}_{block[1]}", "TIFF"))
    dataset = None
    with open(path, "r+b") as stream:
        stream.seek(offset)
        stream.write(bytes(range(256)) * (size // 256) + b"\x00" * (size % 256))
