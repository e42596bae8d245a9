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
    steps = int(round(np.log2(size - 1)))
    if size < 2 or 2 ** steps + 1 != size:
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
    z -= z.min()
    return z * (relief / z.max()) if z.max() > 0 else z
