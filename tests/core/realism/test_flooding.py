"""Gray et al.'s optimum for minima alone and maxima alone, on graphs and grids."""

import heapq

import numpy as np
import pytest
from realism_brute import claim4_optimum, random_tin

from dem_simplifier.core.realism.extrema import count_extrema
from dem_simplifier.core.realism.flooding import _Basins, _order, fewest_maxima, fewest_minima, fill
from dem_simplifier.core.realism.graph import EdgeGraph, GridGraph, tin_graph


def _random_case(rng, trial):
    if trial % 3 == 0:
        rows, cols = int(rng.integers(1, 3)), int(rng.integers(2, 4))
        graph = GridGraph(np.ones((rows, cols), dtype=bool), int(rng.choice([4, 8])))
    elif trial % 3 == 1:
        n = int(rng.integers(4, 7))
        graph = tin_graph(n, random_tin(rng, n))
    else:
        n = int(rng.integers(2, 7))
        pairs = np.array([(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < 0.5] or [(0, 1)])
        graph = EdgeGraph(n, pairs[:, 0], pairs[:, 1], rng.random(n) < 0.3)
    centre = rng.integers(0, 5, graph.n).astype(float)
    half = rng.integers(0, 3, graph.n).astype(float)
    return graph, centre - half, centre + half, centre


@pytest.mark.parametrize("solver, key", [(fewest_minima, "n_minima"), (fewest_maxima, "n_maxima")])
@pytest.mark.parametrize("drains", [False, True])
def test_one_kind_of_extremum_is_removed_optimally(solver, key, drains):
    """Gray et al.: minima alone (or maxima alone) reach the optimum; brute force over Claim 4."""
    rng = np.random.default_rng(7 + drains)
    for trial in range(30):
        graph, lo, hi, reference = _random_case(rng, trial)
        z, outlets = solver(graph, lo, hi, reference, boundary_drains=drains)
        assert np.all((z >= lo) & (z <= hi))
        optimum = claim4_optimum(graph, lo, hi, key, drains)
        assert getattr(count_extrema(graph, z, drains), key) == optimum == len(outlets)


def _priority_flood(z, valid, outlets):
    """The textbook fill: a heap from the outlets, each cell raised to its spill level."""
    rows, cols = z.shape
    level = np.full(z.shape, np.inf)
    heap = [(z[r, c], r, c) for r, c in zip(*np.nonzero(outlets))]
    for h, r, c in heap:
        level[r, c] = h
    heapq.heapify(heap)
    while heap:
        h, r, c = heapq.heappop(heap)
        if h > level[r, c]:
            continue
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                nr, nc = r + dr, c + dc
                if (dr or dc) and 0 <= nr < rows and 0 <= nc < cols and valid[nr, nc]:
                    candidate = max(h, z[nr, nc])
                    if candidate < level[nr, nc]:
                        level[nr, nc] = candidate
                        heapq.heappush(heap, (candidate, nr, nc))
    return level


def test_the_vectorized_fill_is_the_priority_flood():
    rng = np.random.default_rng(3)
    for _ in range(10):
        z = rng.integers(0, 20, (12, 15)).astype(float)
        valid = rng.random(z.shape) > 0.1
        graph = GridGraph(valid, 8)
        filled = fill(graph, z.ravel(), graph.boundary).reshape(z.shape)
        assert np.array_equal(filled[valid], _priority_flood(z, valid, graph.boundary.reshape(z.shape))[valid])


def test_deep_pits_are_breached_not_filled_beyond_their_bounds():
    """A pit deeper than its uncertainty drains through a rim lowered inside its interval."""
    z = np.full((5, 5), 10.0)
    z[2, 2] = 0.0
    z[0, :] = 4.0  # a low edge row
    graph = GridGraph(np.ones(z.shape, dtype=bool), 8)
    lo, hi = (z - 3).ravel(), (z + 3).ravel()
    result, outlets = fewest_minima(graph, lo, hi, z.ravel(), boundary_drains=True)
    # Lowering the two rim cells to 7 and raising the pit to 3 is not enough: the pit stays.
    assert len(outlets) == 1 and count_extrema(graph, result, True).n_minima == 1
    lo[[7, 12]] = 2.0  # the pit's interval and one rim cell's now reach: it can drain
    result, outlets = fewest_minima(graph, lo, hi, z.ravel(), boundary_drains=True)
    assert len(outlets) == 0 and count_extrema(graph, result, True).n_minima == 0
    assert np.all((result >= lo) & (result <= hi))


def test_every_part_of_a_disconnected_terrain_keeps_its_lowest_pit():
    graph = EdgeGraph(4, [0, 2], [1, 3], np.zeros(4, dtype=bool))
    _, outlets = fewest_minima(graph, np.array([0.0, 1, 5, 6]), np.array([0.0, 1, 5, 6]))
    assert sorted(outlets.tolist()) == [0, 2]


def _rough_grid(rng, shape):
    """A random terrain with ties and signs of both kinds, float32-exact, on a grid with nodata."""
    z = np.round(np.cumsum(rng.normal(size=shape), axis=1) * 2) / 2
    z[rng.random(shape) < 0.05] = -0.0
    return z, GridGraph(rng.random(shape) > 0.1, 8)


def test_the_order_of_heights_is_a_stable_argsort():
    """The packed-key sort (float32-exact heights) and the argsort (others) both order by
    height with ties in node order; -0.0 ties with 0.0."""
    rng = np.random.default_rng(11)
    for scale in (1.0, 1 / 3):  # a third is not float32-exact: the argsort path
        h = np.round(rng.normal(size=5000) * 4) * scale
        h[rng.random(h.size) < 0.05] = -0.0
        assert np.array_equal(_order(h), np.argsort(h + 0.0, kind="stable"))
        nodes = np.flatnonzero(rng.random(h.size) < 0.5)
        assert np.array_equal(_order(h, nodes), nodes[np.argsort(h[nodes] + 0.0, kind="stable")])


def test_later_spanning_forests_are_found_among_the_first_ones_edges():
    """With more outlets, or after lowering along drain paths, the drain levels computed from
    the kept forest equal those of basins built afresh."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        z, graph = _rough_grid(rng, (16, 19))
        basins = _Basins(graph, z.ravel())
        basins._spanning_edges(graph.boundary)
        more = graph.boundary | (graph.valid & (rng.random(graph.n) < 0.02))
        _, kept, _, _ = basins._drain_tree(more)
        _, fresh, _, _ = _Basins(graph, z.ravel())._drain_tree(more)
        assert np.array_equal(kept, fresh)
        # Lowered no further than the parent's height: the forest still descends.
        h = z.ravel()
        cells = np.flatnonzero(graph.valid & (rng.random(graph.n) < 0.1))
        g = h.copy()
        g[cells] = np.maximum(h[basins.parent[cells]], h[cells] - rng.random(len(cells)))
        lowered = basins.lowered(g, cells)
        assert lowered.rank is None  # updated, not built afresh
        assert np.array_equal(lowered.fill(more), fill(graph, g, more))


def test_float32_bounds_are_worked_in_float32_with_the_same_optimum():
    rng = np.random.default_rng(8)
    for _ in range(10):
        z, graph = _rough_grid(rng, (20, 17))
        lo, hi = (z - 1).ravel(), (z + 1).ravel()
        _, wide_outlets = fewest_minima(graph, lo, hi, z.ravel(), boundary_drains=True)
        narrow, outlets = fewest_minima(graph, lo.astype(np.float32), hi.astype(np.float32), z.ravel(), True)
        assert narrow.dtype == np.float32 and len(outlets) == len(wide_outlets)
        valid = graph.valid
        assert np.all((narrow[valid] >= lo[valid]) & (narrow[valid] <= hi[valid]))
        assert count_extrema(graph, narrow, True).n_minima == len(outlets)
