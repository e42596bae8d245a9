"""Synthetic terrains made in code, shared by the tests and the benchmark."""

import numpy as np


def fractal_terrain(size, seed=0, roughness=0.55, relief=1000.0):
    """Diamond-square fractal terrain on a ``size`` x ``size`` grid.

    Parameters
    ----------
    size : int
        Grid side; must be ``2**k + 1`` (e.g. 65, 513, 4097).
    seed : int
        Seed of the random generator, so every run gives the same terrain.
    roughness : float
        Amplitude ratio between successive octaves, in (0, 1); larger is rougher.
    relief : float
        Elevation range of the result, ``max - min``.

    Returns
    -------
    ndarray of float64, shape (size, size)
    """
    steps = round(np.log2(size - 1))
    if size < 2 or 2**steps + 1 != size:
        raise ValueError(f"size must be 2**k + 1, got {size}")
    rng = np.random.default_rng(seed)
    z = np.zeros((size, size))
    z[:: size - 1, :: size - 1] = rng.normal(size=(2, 2))
    amplitude = 1.0
    step = size - 1
    while step > 1:
        half = step // 2
        amplitude *= roughness
        # Diamond step: centres of squares from their four corners.
        corners = z[0::step, 0::step]
        centres = 0.25 * (corners[:-1, :-1] + corners[1:, :-1] + corners[:-1, 1:] + corners[1:, 1:])
        z[half::step, half::step] = centres + amplitude * rng.normal(size=centres.shape)
        # Square step: edge midpoints from their (up to four) neighbours.
        for row_start, col_start in ((0, half), (half, 0)):
            rows = np.arange(row_start, size, step)[:, None]
            cols = np.arange(col_start, size, step)[None, :]
            total = np.zeros((rows.size, cols.size))
            count = np.zeros_like(total)
            for dr, dc in ((-half, 0), (half, 0), (0, -half), (0, half)):
                r, c = rows + dr, cols + dc
                inside = (r >= 0) & (r < size) & (c >= 0) & (c < size)
                total += np.where(inside, z[np.clip(r, 0, size - 1), np.clip(c, 0, size - 1)], 0.0)
                count += inside
            z[rows, cols] = total / count + amplitude * rng.normal(size=total.shape)
        step = half
    return _scaled(z, relief)


def coastal_terrain(size, seed=0, sea_fraction=0.45):
    """A fractal island coast: the lowest ``sea_fraction`` of the cells of
    :func:`fractal_terrain` is sea (NaN), leaving a jagged coastline with islets; a few lone
    valid cells and a one-cell-wide pier are added in the sea."""
    z = fractal_terrain(size, seed=seed)
    sea = z < np.quantile(z, sea_fraction)
    z[sea] = np.nan
    rows, cols = np.nonzero(sea)
    rng = np.random.default_rng(seed)
    for k in rng.choice(rows.size, size=min(5, rows.size), replace=False):
        z[rows[k], cols[k]] = 1.0  # lone rocks
    row = rows[rows.size // 2]
    pier = sea[row]
    z[row, pier] = np.where(np.arange(size)[pier] % 2, 0.5, 0.7)
    return z


def synthetic_city(size=256, seed=0, n_buildings=None, noise=0.01):
    """A DSM of a town: boxes with gabled (or flat) roofs on a gently sloping ground.

    Buildings are rectangles in two street-grid orientations (one axis-aligned block, one rotated
    by about 23 degrees), 8 to 30 m high, with ridges along their long side and roof pitches of 20
    to 40 degrees; one in five has a flat roof.  Cells are 1 m; uniform noise of ``noise`` metres
    is added everywhere, as a DSM's measurement noise.

    Returns
    -------
    ndarray of float64, shape (size, size)
    """
    rng = np.random.default_rng(seed)
    rows, cols = np.mgrid[0:size, 0:size].astype(np.float64)
    z = 40.0 + 0.03 * cols + 0.015 * rows  # the ground slopes gently to the south-east
    occupied = np.zeros((size, size), dtype=bool)
    count = n_buildings if n_buildings is not None else max(1, size * size // 1400)
    for _ in range(count * 4):
        if count == 0:
            break
        angle = rng.choice([0.0, np.radians(23.0)]) + rng.normal(0, 0.0)
        length, width = rng.uniform(14, 40), rng.uniform(8, 16)
        centre = rng.uniform(20, size - 20, size=2)
        u = (cols - centre[0]) * np.cos(angle) + (rows - centre[1]) * np.sin(angle)
        v = -(cols - centre[0]) * np.sin(angle) + (rows - centre[1]) * np.cos(angle)
        inside = (np.abs(u) <= length / 2) & (np.abs(v) <= width / 2)
        # Keep a street of at least 4 cells between buildings.
        grown = (np.abs(u) <= length / 2 + 4) & (np.abs(v) <= width / 2 + 4)
        if not inside.any() or (grown & occupied).any():
            continue
        base = 40.0 + 0.03 * centre[0] + 0.015 * centre[1]
        eaves = base + rng.uniform(8, 30)
        if rng.random() < 0.2:
            roof = np.full(z.shape, eaves)
        else:
            pitch = np.tan(np.radians(rng.uniform(20, 40)))
            roof = eaves + pitch * (width / 2 - np.abs(v))
        z[inside] = roof[inside]
        occupied |= inside
        count -= 1
    return z + rng.uniform(-noise, noise, size=z.shape)


def terraced_terrain(size=129, seed=0, step=3.0):
    """Agricultural terraces on a hillside: flat treads cut into a smooth slope, with steep
    risers between them; cells are 1 unit, elevations in the same unit.

    Returns
    -------
    ndarray of float64, shape (size, size)
    """
    rng = np.random.default_rng(seed)
    rows, cols = np.mgrid[0:size, 0:size].astype(np.float64)
    hill = 0.35 * rows + 6.0 * np.sin(cols / size * np.pi * rng.uniform(1.0, 1.5))
    treads = np.floor(hill / step) * step
    return treads + 0.02 * cols  # treads drain gently sideways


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


# Band arrays made in code, by name; nodata is -9999 where present.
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

# A north-up geotransform with non-square 30 m x 20 m cells.
GEOTRANSFORM = (500_000.0, 30.0, 0.0, 4_200_000.0, 0.0, -20.0)


def smooth_surface(rows, cols, seed=0, relief=100.0):
    """A smooth surface on a ``rows`` x ``cols`` grid: a random quadratic plus two long sine
    waves, scaled to ``relief`` (``max - min``, up to rounding; 0 on a single cell)."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:rows, 0:cols] / max(rows, cols, 2)
    a = rng.normal(size=6)
    z = a[0] * x + a[1] * y + a[2] * x * x + a[3] * x * y + a[4] * y * y
    for _ in range(2):
        frequency = rng.uniform(0.5, 3.0, size=2) * np.pi
        z = z + a[5] * np.sin(frequency[0] * x + frequency[1] * y + rng.uniform(0, 2 * np.pi))
    return _scaled(z, relief)


def stepped_surface(rows, cols, seed=0, relief=100.0):
    """Terraces and a cliff on a ``rows`` x ``cols`` grid: :func:`smooth_surface` floored to
    2 to 6 flat steps, with a cliff of half the relief along a random straight line."""
    rng = np.random.default_rng(seed)
    z = smooth_surface(rows, cols, seed, relief=1.0)
    z = np.floor(z * rng.integers(2, 7))
    y, x = np.mgrid[0:rows, 0:cols]
    angle = rng.uniform(0, np.pi)
    across = np.cos(angle) * (x - rng.uniform(0, cols)) + np.sin(angle) * (y - rng.uniform(0, rows))
    z = z + 0.5 * (z.max() - z.min() + 1.0) * (across > 0)
    return _scaled(z, relief)


def fractal_window(rows, cols, seed=0, roughness=0.55, relief=1000.0):
    """A ``rows`` x ``cols`` window of :func:`fractal_terrain` (made at the next ``2**k + 1``
    size), scaled to ``relief``."""
    size = 2 ** int(np.ceil(np.log2(max(rows, cols, 2) - 1))) + 1
    return _scaled(fractal_terrain(size, seed=seed, roughness=roughness)[:rows, :cols], relief)


def _scaled(z, relief):
    """``z`` shifted to a minimum of 0 and scaled to a range of ``relief`` (unless flat)."""
    z = z - z.min()
    return z * (relief / z.max()) if z.max() > 0 else z
