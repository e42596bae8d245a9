"""Plateau extrema (Lubiw & Stroud, Section 1) on graphs and rasters; raster and TIN agree."""

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

from dem_simplifier.core.realism.extrema import count_extrema
from dem_simplifier.core.realism.graph import EdgeGraph, GridGraph, tin_graph
from dem_simplifier.core.sampling import grid_from_array
from dem_simplifier.core.tin.grid_tin import simplify_grid


def path(n):
    return EdgeGraph(n, np.arange(n - 1), np.arange(1, n), np.isin(np.arange(n), [0, n - 1]))


def test_plateaus_count_once_and_ends_of_a_profile_are_extreme():
    # 0 1 1 0 2 2 2 3: plateaus {0}, {1,1}, {0}, {2,2,2}, {3}: minima {0} {0}, maxima {1 1} {3}.
    counts = count_extrema(path(8), [0, 1, 1, 0, 2, 2, 2, 3])
    assert (counts.n_minima, counts.n_maxima, counts.n_extrema) == (2, 2, 4)
    # A flat component is both a minimum and a maximum, and one extremum.
    flat = count_extrema(path(3), [5, 5, 5])
    assert (flat.n_minima, flat.n_maxima, flat.n_extrema) == (1, 1, 1)
    # The ends touch the boundary: with draining they are neither.
    drained = count_extrema(path(8), [0, 1, 1, 0, 2, 2, 2, 3], boundary_drains=True)
    assert (drained.n_minima, drained.n_maxima) == (1, 1)


def test_raster_counts_use_the_stated_connectivity_and_nodata_drains():
    z = np.array([[5, 5, 5, 5], [5, 1, 5, 5], [5, 5, 0, 5], [5, 5, 5, 5]], dtype=float)
    valid = np.ones(z.shape, dtype=bool)
    four, eight = GridGraph(valid, 4), GridGraph(valid, 8)
    assert count_extrema(four, z, boundary_drains=True).n_minima == 2  # 1 and 0 are not 4-neighbours
    assert count_extrema(eight, z, boundary_drains=True).n_minima == 1  # 1 drains diagonally to 0
    valid[2, 3] = False  # nodata beside the 0: its plateau now drains
    assert count_extrema(GridGraph(valid, 8), z, boundary_drains=True).n_minima == 0
    assert count_extrema(GridGraph(valid, 8), z, boundary_drains=False).n_minima == 1


def _full_tin_graph(shape, seed):
    """The vertex graph of the simplifier's own TIN of a raster, with every cell a vertex."""
    rng = np.random.default_rng(seed)
    grid = grid_from_array(rng.random(shape), (0.0, 1.0, 0.0, 0.0, 0.0, -1.0))
    tin = simplify_grid(grid, 1e-9)
    assert len(tin.vertices) == grid.z.size
    flat = tin.vertex_row * shape[1] + tin.vertex_col
    return tin_graph(grid.z.size, flat[tin.triangles])


@pytest.mark.parametrize("seed", range(4))
def test_raster_and_tin_counts_agree(seed):
    """The simplifier's TIN of a full raster has the 4-neighbour edges and one diagonal per
    cell square, so its graph lies between the 4- and 8-connected grids.  Adding edges never
    creates an extremum (a plateau with a lower neighbour keeps it when plateaus merge), so the
    TIN's counts lie between the 8- and 4-connected ones, and equal them when those two agree."""
    shape = (9, 11)
    graph = _full_tin_graph(shape, seed)
    valid = np.ones(shape, dtype=bool)
    rng = np.random.default_rng(100 + seed)
    agreeing = 0
    for levels in range(2, 32):
        # Smooth terrains cut into plateaus, from coarse (often 4 = 8) to rough.
        z = np.floor(gaussian_filter(rng.random(shape), 1.5) * levels * 3)
        for drains in (False, True):
            tin = count_extrema(graph, z.ravel(), drains)
            four = count_extrema(GridGraph(valid, 4), z, drains)
            eight = count_extrema(GridGraph(valid, 8), z, drains)
            for key in ("n_minima", "n_maxima"):
                assert getattr(eight, key) <= getattr(tin, key) <= getattr(four, key)
                if getattr(four, key) == getattr(eight, key):
                    agreeing += 1
                    assert getattr(tin, key) == getattr(four, key)
    assert agreeing > 0


def test_bad_tins_are_refused():
    with pytest.raises(ValueError, match="no area"):
        tin_graph(3, [[0, 1, 1]])
    with pytest.raises(ValueError, match="more than two triangles"):
        tin_graph(5, [[0, 1, 2], [0, 1, 3], [0, 1, 4]])
    with pytest.raises(ValueError, match="outside"):
        tin_graph(3, [[0, 1, 3]])


def test_a_tin_graph_counts_its_separate_parts():
    triangles = np.array([[0, 1, 2], [1, 3, 2], [4, 5, 6]])
    assert tin_graph(7, triangles).n_components() == 2
    assert tin_graph(4, triangles[:2]).n_components() == 1


def _flood_fill_counts(z, valid, connectivity, drains):
    """Plateaus by a breadth-first flood over equal neighbours, each judged by its rim."""
    rows, cols = z.shape
    steps = [
        (dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr or dc) and (connectivity == 8 or not (dr and dc))
    ]
    neighbours = {
        (r, c): [
            (r + dr, c + dc) for dr, dc in steps if 0 <= r + dr < rows and 0 <= c + dc < cols and valid[r + dr, c + dc]
        ]
        for r in range(rows)
        for c in range(cols)
        if valid[r, c]
    }
    seen, minima, maxima, extrema = set(), 0, 0, 0
    for start in neighbours:
        if start in seen:
            continue
        plateau, queue = {start}, [start]
        while queue:
            cell = queue.pop()
            for other in neighbours[cell]:
                if other not in plateau and z[other] == z[start]:
                    plateau.add(other)
                    queue.append(other)
        seen |= plateau
        rim = [z[other] for cell in plateau for other in neighbours[cell] if other not in plateau]
        touches = any(len(neighbours[cell]) < len(steps) for cell in plateau)
        if drains and touches:
            continue
        low, high = all(value > z[start] for value in rim), all(value < z[start] for value in rim)
        minima, maxima, extrema = minima + low, maxima + high, extrema + (low or high)
    return minima, maxima, extrema


def test_counts_equal_a_flood_fill_of_the_plateaus():
    rng = np.random.default_rng(21)
    for trial in range(60):
        shape = tuple(int(size) for size in rng.integers(1, 9, 2))
        z = rng.integers(0, 3, shape).astype(float)
        valid = rng.random(shape) > 0.15
        for connectivity in (4, 8):
            for drains in (False, True):
                counts = count_extrema(GridGraph(valid, connectivity), z, drains)
                expected = _flood_fill_counts(z, valid, connectivity, drains)
                assert (counts.n_minima, counts.n_maxima, counts.n_extrema) == expected, (trial, connectivity, drains)
