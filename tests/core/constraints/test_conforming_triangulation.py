"""The mutable constrained lattice triangulation (core.constraints.triangulation)."""

import numpy as np
import pytest
from scipy.spatial import Delaunay

from dem_simplifier.core.constraints.triangulation import (
    ConformingTriangulation,
    cut_at_outline,
    edge_neighbours,
    lattice_points_on,
    locate_points,
)
from dem_simplifier.core.errors import InternalError


def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def _grid_triangles(rows, cols, drop=()):
    """The two triangles of each unit square of a rows x cols grid of points, except the squares
    in ``drop`` (row, col): a triangulation with holes and a ragged outline."""
    triangles = []
    for r in range(rows - 1):
        for c in range(cols - 1):
            if (r, c) in drop:
                continue
            a, b, d, e = r * cols + c, r * cols + c + 1, (r + 1) * cols + c, (r + 1) * cols + c + 1
            triangles += [(a, b, e), (a, e, d)]
    ids = np.arange(rows * cols)
    return ids % cols, ids // cols, np.array(triangles, dtype=np.int64)


def _mesh(rows=9, cols=9, drop=(), scale=16, seed=0):
    c, r, triangles = _grid_triangles(rows, cols, drop)
    z = np.random.default_rng(seed).normal(size=len(c))
    return ConformingTriangulation.of_triangles(c * scale, r * scale, z, triangles)


def assert_valid(mesh, area=None):
    """Counter-clockwise triangles, mutual neighbours across shared edges, and (when given) the
    total area unchanged."""
    v, nb = mesh.vertices, mesh.neighbours
    x, y = mesh.cols[v], mesh.rows[v]
    doubled = _orient(x[:, 0], y[:, 0], x[:, 1], y[:, 1], x[:, 2], y[:, 2])
    assert (doubled > 0).all()
    t, i = np.nonzero(nb >= 0)
    u = nb[t, i]
    a, b = v[t, i], v[t, (i + 1) % 3]
    back = (v[u] == b[:, None]) & (np.roll(v[u], -1, axis=1) == a[:, None])
    assert back.any(axis=1).all()
    np.testing.assert_array_equal(edge_neighbours(v), nb)
    if area is not None:
        assert doubled.sum() == area


def _area(mesh):
    v = mesh.vertices
    x, y = mesh.cols[v], mesh.rows[v]
    return _orient(x[:, 0], y[:, 0], x[:, 1], y[:, 1], x[:, 2], y[:, 2]).sum()


def _edges(mesh):
    v = mesh.vertices
    a, b = v.ravel(), v[:, [1, 2, 0]].ravel()
    return set(zip(np.minimum(a, b).tolist(), np.maximum(a, b).tolist()))


def _vertices_on(mesh, p, q):
    """Vertices on the closed segment p q, in order from p (brute force, exact)."""
    x, y = mesh.cols, mesh.rows
    on = _orient(p[0], p[1], q[0], q[1], x, y) == 0
    on &= (np.minimum(p[0], q[0]) <= x) & (x <= np.maximum(p[0], q[0]))
    on &= (np.minimum(p[1], q[1]) <= y) & (y <= np.maximum(p[1], q[1]))
    ids = np.flatnonzero(on)
    return ids[np.argsort((x[ids] - p[0]) * (q[0] - p[0]) + (y[ids] - p[1]) * (q[1] - p[1]))]


def _crossed(mesh, p, q):
    """Edges properly crossing the segment p q (exact, sign-based)."""
    crossing = []
    for a, b in _edges(mesh):
        ax, ay, bx, by = mesh.cols[a], mesh.rows[a], mesh.cols[b], mesh.rows[b]
        s1 = np.sign(_orient(p[0], p[1], q[0], q[1], ax, ay)) * np.sign(_orient(p[0], p[1], q[0], q[1], bx, by))
        s2 = np.sign(_orient(ax, ay, bx, by, p[0], p[1])) * np.sign(_orient(ax, ay, bx, by, q[0], q[1]))
        if s1 < 0 and s2 < 0:
            crossing.append((a, b))
    return crossing


def test_edge_neighbours_are_those_of_qhull():
    rng = np.random.default_rng(1)
    points = rng.integers(0, 1000, size=(200, 2))
    points = np.unique(points, axis=0)
    qhull = Delaunay(points.astype(float))
    triangles = qhull.simplices.astype(np.int64)
    x, y = points[triangles, 0], points[triangles, 1]
    clockwise = _orient(x[:, 0], y[:, 0], x[:, 1], y[:, 1], x[:, 2], y[:, 2]) < 0
    triangles[clockwise] = triangles[clockwise][:, ::-1]
    neighbours = edge_neighbours(triangles)
    # Across edge i -> i+1: scipy's neighbour opposite the third corner.
    for t in range(len(triangles)):
        for i in range(3):
            a, b = triangles[t, i], triangles[t, (i + 1) % 3]
            u = neighbours[t, i]
            sharing = [s for s in range(len(triangles)) if s != t and {a, b} <= set(triangles[s].tolist())]
            assert (u == -1 and not sharing) or [u] == sharing


def test_point_location_is_exact_inside_on_edges_and_outside():
    c, r, triangles = _grid_triangles(6, 7, drop={(2, 3)})
    tx, ty = (c * 16)[triangles], (r * 16)[triangles]
    rng = np.random.default_rng(2)
    px, py = rng.integers(-20, 7 * 16 + 20, 3000), rng.integers(-20, 6 * 16 + 20, 3000)
    px[:50], py[:50] = 16 * rng.integers(0, 6, 50), 16 * rng.integers(0, 5, 50) + 8  # on vertical edges
    found = locate_points(tx, ty, px, py)
    inside = np.ones((len(px), len(triangles)), dtype=bool)
    for i in range(3):
        j = (i + 1) % 3
        inside &= _orient(tx[:, i], ty[:, i], tx[:, j], ty[:, j], px[:, None], py[:, None]) >= 0
    assert np.array_equal(found >= 0, inside.any(axis=1))
    hit = found >= 0
    assert inside[np.flatnonzero(hit), found[hit]].all()
    # The dropped square's interior is outside.
    assert (found[(px > 48) & (px < 64) & (py > 32) & (py < 48)] == -1).all()


def test_lattice_points_on_an_edge_lie_on_it_and_nearest_the_crossing():
    p = np.array([[0, 0], [0, 0], [5, 3]])
    q = np.array([[48, 16], [160, 0], [5, 3 + 32]])
    s = np.array([0.4, 0.53, 0.99])
    points = lattice_points_on(p, q, s)
    for a, b, t, x in zip(p, q, s, points):
        assert _orient(*a, *b, *x) == 0
        candidates = [a + (b - a) * k // np.gcd(*(b - a)) for k in range(np.gcd(*(b - a)) + 1)]
        target = a + t * (b - a)
        assert np.linalg.norm(x - target) == pytest.approx(min(np.linalg.norm(c - target) for c in candidates))


def test_inserted_points_split_triangles_edges_and_constraints():
    mesh = _mesh()
    area = _area(mesh)
    # A constraint along the diagonal of the grid, through vertices (0,0) ... (8,8) at 16 each.
    start, end = mesh.vertex_at([0], [0]), mesh.vertex_at([128], [128])
    chains, leaving = mesh.recover_segments(start, end, np.array([7]))
    assert len(leaving) == 0
    np.testing.assert_array_equal(np.sort(chains[0]), np.sort(_vertices_on(mesh, (0, 0), (128, 128))))
    # Points: inside triangles, on unconstrained edges, on the constraint, on the outline.
    px = np.array([5, 16, 40, 24, 0, 100])
    py = np.array([3, 8, 40, 24, 77, 100])
    vertex = mesh.insert_points(px, py, np.array([np.nan, 1.0, 2.0, np.nan, 3.0, 4.0]))
    assert (vertex >= len(_grid_triangles(9, 9)[0])).all()
    assert_valid(mesh, area)
    np.testing.assert_array_equal(mesh.cols[vertex], px)
    assert mesh.z[vertex[2]] == 2.0
    # The constraint is the chain of edges through every vertex on it, new ones included.
    chain = _vertices_on(mesh, (0, 0), (128, 128))
    assert {40, 24, 100} <= set(mesh.cols[chain].tolist())
    edges, segment = mesh.constrained_edges()
    assert set(map(tuple, np.sort(edges, axis=1).tolist())) == {
        tuple(sorted(pair)) for pair in zip(chain[:-1].tolist(), chain[1:].tolist())
    }
    assert (segment == 7).all()
    assert not _crossed(mesh, (0, 0), (128, 128))


def test_a_free_point_takes_the_surface_so_nothing_moves():
    mesh = _mesh()
    t = mesh.locate(np.array([37]), np.array([21]))
    before = mesh.surface_at(t, np.array([37.0]), np.array([21.0]))
    vertex = mesh.insert_points(np.array([37]), np.array([21]), np.array([np.nan]))
    assert mesh.z[vertex[0]] == pytest.approx(before[0], abs=1e-12)


def test_constrained_edges_survive_later_insertions():
    mesh = _mesh(seed=3)
    rng = np.random.default_rng(3)
    segments = [((0, 16), (128, 48)), ((16, 128), (112, 0)), ((100, 70), (7, 120))]
    ends = np.array([p for s in segments for p in s])
    vertex = mesh.insert_points(ends[:, 0], ends[:, 1], np.full(len(ends), np.nan))
    # The first two cross: split them at their crossing point first, as the graph does.
    with pytest.raises(InternalError, match="crosses"):
        mesh.recover_segments(vertex[[0, 2]], vertex[[1, 3]], np.array([0, 1]))
    mesh = _mesh(seed=3)
    vertex = mesh.insert_points(ends[:, 0], ends[:, 1], np.full(len(ends), np.nan))
    mesh.recover_segments(vertex[[0, 4]], vertex[[1, 5]], np.array([0, 2]))
    area = _area(mesh)
    for _ in range(5):
        px, py = rng.integers(0, 129, 60), rng.integers(0, 129, 60)
        fresh = mesh.vertex_at(px, py) < 0
        mesh.insert_points(px[fresh], py[fresh], np.full(fresh.sum(), np.nan))
        assert_valid(mesh, area)
        for k in (0, 2):
            p, q = segments[k]
            chain = _vertices_on(mesh, p, q)
            assert mesh.cols[chain[0]] == p[0] and mesh.cols[chain[-1]] == q[0]
            assert all(tuple(sorted(pair)) in _edges(mesh) for pair in zip(chain[:-1].tolist(), chain[1:].tolist()))
            assert not _crossed(mesh, p, q)


def test_segments_are_cut_where_they_leave_a_triangulation_with_holes():
    drop = {(r, c) for r in range(2, 5) for c in range(3, 6)} | {(7, 0), (7, 1)}
    mesh = _mesh(drop=drop)
    area = _area(mesh)
    start = np.array([[3, 20], [0, 120], [10, 56]])
    end = np.array([[125, 80], [127, 127], [120, 60]])
    outline = [np.column_stack([mesh.cols[v], mesh.rows[v]]) for v in mesh.outline_edges()]
    p0, p1, segment = cut_at_outline(start, end, *outline, mesh.contains)
    # Segment 0 crosses the hole: two pieces; segment 1 starts over the dropped corner squares.
    assert np.bincount(segment, minlength=3).tolist() == [2, 1, 2]
    for a, b in zip(p0, p1):
        assert mesh.contains(np.array([a[0] + b[0]]), np.array([a[1] + b[1]]), 2)[0]
    vertex = mesh.insert_points(
        np.concatenate([p0, p1])[:, 0], np.concatenate([p0, p1])[:, 1], np.full(2 * len(p0), np.nan)
    )
    assert (vertex >= 0).all()
    _, leaving = mesh.recover_segments(vertex[: len(p0)], vertex[len(p0) :], segment)
    assert len(leaving) == 0
    assert_valid(mesh, area)
    for a, b in zip(p0, p1):
        assert not _crossed(mesh, a, b)


def test_removing_triangles_and_vertices_keeps_a_valid_triangulation():
    mesh = _mesh()
    centre_x = mesh.cols[mesh.vertices].mean(axis=1)
    mesh.remove_triangles(centre_x > 100)
    assert_valid(mesh)
    assert (mesh.cols[mesh.vertices].mean(axis=1) <= 100).all()
    interior = np.flatnonzero((mesh.cols > 0) & (mesh.cols < 96) & (mesh.rows > 0) & (mesh.rows < 128))
    area = _area(mesh)
    removed = mesh.remove_vertices(interior)
    assert len(removed) > 0 and set(removed.tolist()) <= set(interior.tolist())
    assert_valid(mesh, area)
    assert not np.isin(mesh.vertices, removed).any()


@pytest.mark.parametrize("edge", [0, 1])
def test_cutting_off_a_corner_removes_the_sliver_on_the_edge_asked_for(edge):
    # A triangle at a corner of the outline has two outline edges: the sliver cut off lies on the
    # one given (the first one was taken once, which removed a triangle holding valid cells).
    mesh = _mesh(rows=3, cols=3)
    t, i = mesh.outline_slots()
    corner = np.flatnonzero(np.bincount(t, minlength=len(mesh.vertices)) == 2)[0]
    slot = np.sort(i[t == corner])[edge]
    p, q = mesh.vertices[corner, slot], mesh.vertices[corner, (slot + 1) % 3]
    r = mesh.vertices[corner, (slot + 2) % 3]
    # A lattice point a unit inside the edge, near its middle.
    middle = np.array([mesh.cols[p] + mesh.cols[q], mesh.rows[p] + mesh.rows[q]]) // 2
    inward = np.sign(np.array([mesh.cols[r], mesh.rows[r]]) - middle)
    c = middle + inward * (np.array([mesh.cols[q] - mesh.cols[p], mesh.rows[q] - mesh.rows[p]]) == 0)
    area = _area(mesh)
    new = mesh.cut_off_corner(corner, slot, int(c[0]), int(c[1]), 0.0)
    assert_valid(mesh)
    sliver = abs(_orient(mesh.cols[p], mesh.rows[p], mesh.cols[q], mesh.rows[q], c[0], c[1]))
    assert _area(mesh) == area - sliver
    start, end = mesh.outline_edges()
    outline = set(zip(start.tolist(), end.tolist()))
    assert {(p, new), (new, q)} <= outline and (p, q) not in outline
