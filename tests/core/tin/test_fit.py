"""The Chebyshev star fit of free vertex elevations, against brute force and scipy's LP."""

import numpy as np
import pytest
from scipy.optimize import linprog
from terrain import fractal_terrain

from dem_simplifier.core.tin.evaluate import tin_at_cells
from dem_simplifier.core.tin.fit import StarFit, stars
from dem_simplifier.core.tin.lattice_scan import Lattice, TriangleScan
from dem_simplifier.core.tin.triangulation import LatticeTriangulation


def _triangulation(seed, size=33, points=40):
    rng = np.random.default_rng(seed)
    last = size - 1
    tri = LatticeTriangulation(np.array([0, last, last, 0]), np.array([0, 0, last, last]))
    chosen = rng.choice([(c, r) for r in range(1, last) for c in range(1, last)], size=points, replace=False)
    for col, row in chosen:
        inside = _containing(tri, col, row)
        tri.insert(np.array([inside]), np.array([col]), np.array([row]))
    return tri


def _containing(tri, col, row):
    x, y = tri.cols[tri.vertices], tri.rows[tri.vertices]
    w = [
        (x[:, (i + 1) % 3] - x[:, i]) * (row - y[:, i]) - (y[:, (i + 1) % 3] - y[:, i]) * (col - x[:, i])
        for i in range(3)
    ]
    return int(np.flatnonzero((w[0] >= 0) & (w[1] >= 0) & (w[2] >= 0))[0])


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("few", [False, True], ids=["all vertices", "one at a time"])
def test_stars_are_the_triangles_around_each_vertex(backend, seed, few):
    # One vertex at a time among many triangles, the compiled stars are walked; else found in a pass.
    tri = _triangulation(seed, points=150 if few else 40)
    groups = [np.array([v]) for v in (0, 1, 5, 60, 149)] if few else [np.arange(len(tri.cols))]
    for vertices in groups:
        starts = np.array([np.flatnonzero((tri.vertices == v).any(axis=1))[-1] for v in vertices])
        owner, triangle = stars(tri, vertices, starts)
        expected = [(k, t) for k, v in enumerate(vertices) for t in np.flatnonzero((tri.vertices == v).any(axis=1))]
        assert list(zip(owner.tolist(), triangle.tolist())) == expected


def test_a_star_of_many_triangles_is_found_in_a_pass(backend):
    # The centre of 20 lattice points on a circle of radius 25 is a corner of 20 triangles: more
    # than a pass files per star before it counts them.
    size, centre = 61, 30
    tri = LatticeTriangulation(np.array([0, size - 1, size - 1, 0]), np.array([0, 0, size - 1, size - 1]))
    ring = {
        (a * dx, b * dy)
        for dx, dy in [(7, 24), (15, 20), (20, 15), (24, 7), (25, 0), (0, 25)]
        for a in (-1, 1)
        for b in (-1, 1)
    }
    for col, row in [(centre, centre)] + sorted((centre + dx, centre + dy) for dx, dy in ring):
        tri.insert(np.array([_containing(tri, col, row)]), np.array([col]), np.array([row]))
    vertices = np.arange(len(tri.cols))
    starts = np.array([np.flatnonzero((tri.vertices == v).any(axis=1))[-1] for v in vertices])
    owner, triangle = stars(tri, vertices, starts)
    expected = [(k, t) for k, v in enumerate(vertices) for t in np.flatnonzero((tri.vertices == v).any(axis=1))]
    assert list(zip(owner.tolist(), triangle.tolist())) == expected
    assert np.count_nonzero(owner == 4) == 20


def _star_constraints(tri, vertex_z, z, vertex):
    """Rows (w, e) of every cell in the star of ``vertex``: TIN = e + w * Δ - z there."""
    star = np.flatnonzero((tri.vertices == vertex).any(axis=1))
    hat = (np.arange(len(tri.cols)) == vertex).astype(float)
    rows = []
    for t in star:
        corners = tri.vertices[t][None]
        for (_, cell, surface), (_, _, weight) in zip(
            tin_at_cells(tri.cols, tri.rows, vertex_z, corners, z.shape),
            tin_at_cells(tri.cols, tri.rows, hat, corners, z.shape),
        ):
            rows += list(zip(weight, surface - z.ravel()[cell]))
    return np.array(rows)


def _scan(tri, vertex_z, z):
    """Brute force: each triangle's largest distance to the DEM and its cell, every cell coverable."""
    key, worst, n_cells = [], [], []
    for t in range(len(tri.vertices)):
        _, cell, surface = next(tin_at_cells(tri.cols, tri.rows, vertex_z, tri.vertices[t][None], z.shape))
        error = np.abs(surface - z.ravel()[cell])
        key.append(error.max())
        worst.append(cell[np.argmax(error)])
        n_cells.append(len(cell))
    return TriangleScan(np.array(key), np.array(worst), np.array(n_cells), np.array(n_cells))


@pytest.mark.parametrize("seed", range(4))
def test_moves_solve_the_one_vertex_chebyshev_lp(seed):
    tri = _triangulation(seed)
    z = fractal_terrain(33, seed=seed, relief=100.0)
    vertex_z = z[tri.rows, tri.cols] + np.random.default_rng(seed).normal(scale=3.0, size=len(tri.cols))
    lattice = Lattice.of(z, None, None)
    # A bound that some stars can meet by one move and others cannot.
    worst = np.array([np.abs(_star_constraints(tri, vertex_z, z, v)[:, 1]).max() for v in range(len(tri.cols))])
    bound = float(np.median(worst))
    fitter = StarFit(lattice, bound, 0.0)
    vertices = np.arange(len(tri.cols))
    starts = np.array([np.flatnonzero((tri.vertices == v).any(axis=1))[0] for v in vertices])
    exact = np.ones(len(tri.vertices), bool)
    moves = fitter.fit(tri, vertex_z, vertices, starts, _scan(tri, vertex_z, z), exact, np.inf)
    assert moves.moved.size and moves.tried.size
    # Moved vertices have disjoint stars, each scored again by the fit itself.
    touching = (tri.vertices[:, :, None] == moves.moved[None, None, :]).any(axis=1).sum(axis=1)
    assert touching.max() == 1
    np.testing.assert_array_equal(np.sort(moves.rescored), np.flatnonzero(touching))
    assert moves.stale.size == 0
    after_z = vertex_z.copy()
    after_z[moves.moved] = moves.new_z
    for t, key, cell in zip(moves.rescored, moves.key, moves.cell):
        _, cells, surface = next(tin_at_cells(tri.cols, tri.rows, after_z, tri.vertices[t][None], z.shape))
        error = np.abs(surface - z.ravel()[cells])
        assert key == pytest.approx(error.max(), abs=1e-9) and cell in cells[error >= error.max() - 1e-9]
    for v, h in zip(moves.moved, moves.new_z):
        rows = _star_constraints(tri, vertex_z, z, v)
        rows = rows[rows[:, 0] > 1e-9]
        after = rows[:, 1] + rows[:, 0] * (h - vertex_z[v])
        assert np.abs(after).max() <= bound + 1e-9
    for v in moves.tried:
        # scipy's LP agrees that no elevation of v alone keeps its star within the bound.
        rows = _star_constraints(tri, vertex_z, z, v)
        rows = rows[rows[:, 0] > 1e-9]
        a = np.concatenate([rows[:, :1], -rows[:, :1]])
        b = np.concatenate([bound - rows[:, 1], bound + rows[:, 1]])
        assert linprog([0.0], A_ub=a, b_ub=b, bounds=[(None, None)], method="highs").status == 2


def test_triangles_that_need_not_hold_are_left_to_a_rescan():
    tri = _triangulation(7)
    z = fractal_terrain(33, seed=7, relief=100.0)
    vertex_z = z[tri.rows, tri.cols] + 1.0
    fitter = StarFit(Lattice.of(z, None, None), 50.0, 0.0)
    vertices = np.arange(len(tri.cols))
    starts = np.array([np.flatnonzero((tri.vertices == v).any(axis=1))[0] for v in vertices])
    free = np.zeros(len(tri.vertices), bool)
    free[::3] = True
    # Triangles scanned only sparsely do not constrain the moves.
    moves = fitter.fit(tri, vertex_z, vertices, starts, _scan(tri, vertex_z, z), ~free, np.inf)
    assert moves.moved.size
    assert not free[moves.rescored].any() and free[moves.stale].all()
    touching = (tri.vertices[:, :, None] == moves.moved[None, None, :]).any(axis=(1, 2))
    np.testing.assert_array_equal(np.sort(np.concatenate([moves.rescored, moves.stale])), np.flatnonzero(touching))
