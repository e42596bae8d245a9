"""Constrained lattice triangulations (core.patches.cdt)."""

import numpy as np
import pytest

from dem_simplifier.core.patches.cdt import ConstrainedTriangulation, constrained_triangulation, has_edges, regions
from dem_simplifier.core.tin.scan import doubled_areas


def _fan_of_chords(seed, n_points=300, n_chords=25):
    """Random lattice points with random pairwise non-crossing chords between them (a chord is
    kept if it crosses no kept chord and passes through no other point)."""
    rng = np.random.default_rng(seed)
    keys = rng.choice(60 * 60, n_points, replace=False)
    cols, rows = keys % 60, keys // 60

    def orient(a, b, c):
        return (cols[b] - cols[a]) * (rows[c] - rows[a]) - (rows[b] - rows[a]) * (cols[c] - cols[a])

    chords = []
    while len(chords) < n_chords:
        a, b = rng.choice(n_points, 2, replace=False)
        others = np.setdiff1d(np.arange(n_points), [a, b])
        on = (
            (orient(a, b, others) == 0)
            & (np.minimum(cols[a], cols[b]) <= cols[others])
            & (cols[others] <= np.maximum(cols[a], cols[b]))
            & (np.minimum(rows[a], rows[b]) <= rows[others])
            & (rows[others] <= np.maximum(rows[a], rows[b]))
        )
        if on.any():
            continue
        crossing = any(
            orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0 for c, d in chords
        )
        if not crossing and (a, b) not in chords and (b, a) not in chords:
            chords.append((a, b))
    return cols, rows, np.array(chords, dtype=np.int64)


def _hull_area(cols, rows):
    from scipy.spatial import ConvexHull

    return ConvexHull(np.column_stack([cols, rows]).astype(float)).volume


@pytest.mark.parametrize("seed", range(4))
def test_every_constraint_is_an_edge_of_a_triangulation_of_the_hull(seed):
    cols, rows, chords = _fan_of_chords(seed)
    triangles, neighbours = constrained_triangulation(cols, rows, chords)
    assert has_edges(triangles, chords, len(cols)).all()
    area = doubled_areas(cols, rows, triangles)
    assert (area > 0).all()
    assert area.sum() / 2 == pytest.approx(_hull_area(cols, rows))
    # Neighbours are mutual and share the edge.
    t, i = np.nonzero(neighbours >= 0)
    u = neighbours[t, i]
    a, b = triangles[t, i], triangles[t, (i + 1) % 3]
    back = (triangles[u] == b[:, None]) & (np.roll(triangles[u], -1, axis=1) == a[:, None])
    assert back.any(axis=1).all()


def test_insertions_never_flip_a_constraint():
    cols, rows, chords = _fan_of_chords(7, n_points=80, n_chords=20)
    triangulation = ConstrainedTriangulation.of(cols, rows, chords)
    rng = np.random.default_rng(0)
    for _ in range(30):
        t = int(rng.integers(len(triangulation.vertices)))
        corners = triangulation.vertices[t]
        x, y = triangulation.cols[corners], triangulation.rows[corners]
        # A lattice point strictly inside the triangle, if it has one.
        gx, gy = np.meshgrid(np.arange(x.min(), x.max() + 1), np.arange(y.min(), y.max() + 1))
        inside = np.ones(gx.shape, dtype=bool)
        for k in range(3):
            j = (k + 1) % 3
            inside &= (x[j] - x[k]) * (gy - y[k]) - (y[j] - y[k]) * (gx - x[k]) > 0
        if inside.any():
            triangulation.insert(np.array([t]), gx[inside][:1], gy[inside][:1])
    assert has_edges(triangulation.vertices, chords, len(triangulation.cols)).all()
    assert (doubled_areas(triangulation.cols, triangulation.rows, triangulation.vertices) > 0).all()


def test_regions_are_the_faces_left_of_closed_constraint_loops():
    # A square loop (counter-clockwise) inside a larger square of points.
    cols = np.array([0, 10, 10, 0, 3, 7, 7, 3])
    rows = np.array([0, 0, 10, 10, 3, 3, 7, 7])
    loop = np.array([[4, 5], [5, 6], [6, 7], [7, 4]])
    triangles, neighbours = constrained_triangulation(cols, rows, loop)
    region = regions(triangles, neighbours, loop, np.zeros(4, dtype=np.int64), len(cols))
    inner = (triangles >= 4).all(axis=1)
    assert (region[inner] == 0).all() and (region[~inner] == -1).all()
