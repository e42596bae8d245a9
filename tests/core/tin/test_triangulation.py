import copy
from fractions import Fraction

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from dem_simplifier.core import compiled
from dem_simplifier.core.tin.triangulation import LatticeTriangulation, first_claims, in_circle, orientation


def assert_valid_delaunay(tri, hull_area2, delaunay=True):
    """Positive areas, symmetric adjacency, the hull tiled exactly, and (with ``delaunay``) no
    point in any neighbour's circumcircle (the local Delaunay condition, checked exactly)."""
    v, nb, x, y = tri.vertices, tri.neighbours, tri.cols, tri.rows
    area2 = orientation(x[v[:, 0]], y[v[:, 0]], x[v[:, 1]], y[v[:, 1]], x[v[:, 2]], y[v[:, 2]])
    assert (area2 > 0).all()
    assert area2.sum() == hull_area2
    for i in range(3):
        inner = np.flatnonzero(nb[:, i] >= 0)
        u = nb[inner, i]
        a, b, c = v[inner, i], v[inner, (i + 1) % 3], v[inner, (i + 2) % 3]
        slot = np.argmax(nb[u] == inner[:, None], axis=1)
        assert (nb[u, slot] == inner).all()
        assert (v[u, slot] == b).all() and (v[u, (slot + 1) % 3] == a).all()
        d = v[u, (slot + 2) % 3]
        if delaunay:
            assert (in_circle(x[a], y[a], x[b], y[b], x[c], y[c], x[d], y[d]) <= 0).all()


@pytest.mark.parametrize("seed", range(4))
def test_first_claims_marks_the_lowest_claimant_of_each_claim(seed):
    rng = np.random.default_rng(seed)
    claims = rng.integers(0, [3, 50, 1000, 10**6][seed], 300)
    claimants = rng.permutation(np.repeat(np.arange(150), 2))
    lowest = {}
    for claim, claimant in zip(claims, claimants):
        lowest[claim] = min(claimant, lowest.get(claim, claimant))
    expected = [claimant == lowest[claim] for claim, claimant in zip(claims, claimants)]
    assert first_claims(claims, claimants).tolist() == expected
    assert first_claims(claims[:0], claimants[:0]).size == 0


def locate(tri, px, py):
    """Brute force: a triangle containing each point (closed)."""
    v, x, y = tri.vertices, tri.cols, tri.rows
    found = []
    for qx, qy in zip(px, py):
        inside = np.ones(len(v), bool)
        for i in range(3):
            j = (i + 1) % 3
            inside &= orientation(x[v[:, i]], y[v[:, i]], x[v[:, j]], y[v[:, j]], qx, qy) >= 0
        found.append(np.flatnonzero(inside)[0])
    return np.array(found)


def _disjoint_convex_flips(tri, triangles, rng):
    """Random convex edges of ``triangles``, no two sharing a triangle: ``(t, i, taken)``."""
    slots = rng.integers(0, 3, len(triangles))
    convex = tri.convex_flips(triangles, slots)
    taken = np.zeros(len(tri.vertices), bool)
    chosen = []
    for t, i in zip(triangles[convex], slots[convex]):
        u = tri.neighbours[t, i]
        if not taken[t] and not taken[u]:
            taken[[t, u]] = True
            chosen.append((t, i))
    t, i = np.array(chosen, dtype=np.int64).reshape(-1, 2).T
    return t, i, taken


def _lattice_points(rng, side, shape, roughness):
    """The lattice points of a ``side`` x ``side`` square, or of a blob with a ragged edge."""
    points = np.array([(c, r) for r in range(side) for c in range(side)])
    if shape == "blob":
        points = points[((points - side / 2) ** 2).sum(1) < (side / 2.3) ** 2 + rng.integers(0, roughness, len(points))]
    return points


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("shape", ["square", "blob"])
def test_batches_of_insertions_keep_a_delaunay_triangulation(monkeypatch, seed, shape):
    """With numba, a twin triangulation takes the same batches through the compiled loop and must
    match the numpy one slot for slot after every batch."""
    rng = np.random.default_rng(seed)
    points = _lattice_points(rng, 40, shape, 40)
    hull = ConvexHull(points.astype(float))
    corners = points[hull.vertices]
    backends = (False, True) if compiled.NUMBA_AVAILABLE else (False,)
    twins = {flag: LatticeTriangulation(corners[:, 0], corners[:, 1]) for flag in backends}
    tri = twins[False]
    hull_area2 = round(2 * hull.volume)
    assert_valid_delaunay(tri, hull_area2)
    free = {tuple(p) for p in points} - {tuple(p) for p in corners}
    while free:
        pool = np.array(sorted(free))
        batch = pool[rng.choice(len(pool), size=min(len(pool), int(rng.integers(1, 120))), replace=False)]
        owner = locate(tri, batch[:, 0], batch[:, 1])
        _, first = np.unique(owner, return_index=True)
        first.sort()
        results = {}
        for flag, twin in twins.items():
            monkeypatch.setattr(compiled, "enabled", flag)
            results[flag] = twin.insert(owner[first], batch[first, 0], batch[first, 1])
        inserted, changed = results[False]
        assert inserted[0], "the first point of a batch is never deferred"
        assert len(changed) >= 2 * inserted.sum()
        for twin_inserted, twin_changed in results.values():
            assert np.array_equal(twin_inserted, inserted) and np.array_equal(twin_changed, changed)
        for twin in twins.values():
            for name in ("cols", "rows", "vertices", "neighbours"):
                assert np.array_equal(getattr(twin, name), getattr(tri, name)), name
        free -= {tuple(p) for p in batch[first][inserted]}
        assert_valid_delaunay(tri, hull_area2)
    assert len(tri.cols) == len(points)


def test_points_on_hull_edges_split_one_triangle_in_two():
    tri = LatticeTriangulation(np.array([0, 4, 4, 0]), np.array([0, 0, 4, 4]))
    owner = locate(tri, [2], [0])
    tri.insert(owner, np.array([2]), np.array([0]))
    assert len(tri.vertices) == 3
    assert_valid_delaunay(tri, 32)


def test_in_circle_is_exact_for_wide_coordinates():
    # A circle of radius 10**6 through three lattice points; d just inside, on, and outside.
    r = 10**6
    a, b, c = (r, 0), (0, r), (-r, 0)
    for d, expected in (((0, -r + 1), 1), ((0, -r), 0), ((0, -r - 1), -1)):
        got = in_circle(*(np.array([v]) for v in (*a, *b, *c, *d)))
        assert got[0] == expected
    # Cross-check a random sample against rational arithmetic.
    rng = np.random.default_rng(0)
    pts = rng.integers(-40_000, 40_000, size=(200, 8))
    got = in_circle(*pts.T)
    for row, sign in zip(pts.tolist(), got):
        ax, ay, bx, by, cx, cy, dx, dy = map(Fraction, row)
        m = [
            [ax - dx, ay - dy, (ax - dx) ** 2 + (ay - dy) ** 2],
            [bx - dx, by - dy, (bx - dx) ** 2 + (by - dy) ** 2],
            [cx - dx, cy - dy, (cx - dx) ** 2 + (cy - dy) ** 2],
        ]
        det = (
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        )
        assert sign == (det > 0) - (det < 0)


def test_initial_polygon_must_be_convex_and_counter_clockwise():
    with pytest.raises(ValueError, match="strictly convex"):
        LatticeTriangulation(np.array([0, 0, 4]), np.array([0, 4, 0]))


@pytest.mark.parametrize("seed", range(3))
def test_data_dependent_flips_keep_a_valid_triangulation_that_later_insertions_extend(seed):
    rng = np.random.default_rng(seed)
    tri = LatticeTriangulation(np.array([0, 40, 40, 0]), np.array([0, 0, 30, 30]))
    for _ in range(6):
        inside = rng.choice(len(tri.vertices), size=min(8, len(tri.vertices)), replace=False)
        v = tri.vertices[inside]
        # A lattice point strictly inside each chosen triangle, when it has one.
        w = rng.dirichlet(np.ones(3), size=len(inside))
        px = np.rint((w * tri.cols[v]).sum(axis=1)).astype(np.int64)
        py = np.rint((w * tri.rows[v]).sum(axis=1)).astype(np.int64)
        fresh = ~((tri.cols[:, None] == px) & (tri.rows[:, None] == py)).any(axis=0)
        hit = locate(tri, px[fresh], py[fresh])
        _, first = np.unique(hit, return_index=True)
        tri.insert(hit[first], px[fresh][first], py[fresh][first])
        t, i, taken = _disjoint_convex_flips(tri, np.arange(len(tri.vertices)), rng)
        if len(t):
            across = tri.flip(t, i)
            np.testing.assert_array_equal(np.sort(np.concatenate([t, across])), np.flatnonzero(taken))
        assert_valid_delaunay(tri, 2 * 40 * 30, delaunay=False)


def _grown_triangulation(rng, side=24, shape="square", points=None):
    """A Delaunay triangulation of lattice points (all of a square, or of a blob) by insertions."""
    pts = _lattice_points(rng, side, shape, 30)
    hull = ConvexHull(pts.astype(float))
    corners = pts[hull.vertices]
    tri = LatticeTriangulation(corners[:, 0], corners[:, 1])
    free = np.array(sorted({tuple(p) for p in pts} - {tuple(p) for p in corners}))
    free = free[rng.permutation(len(free))][:points]
    for start in range(0, len(free), 40):
        batch = free[start : start + 40]
        while len(batch):
            owner = locate(tri, batch[:, 0], batch[:, 1])
            _, first = np.unique(owner, return_index=True)
            inserted, _ = tri.insert(owner[first], batch[first, 0], batch[first, 1])
            done = np.zeros(len(batch), bool)
            done[first[inserted]] = True
            batch = batch[~done]
    return tri, round(2 * hull.volume)


def _independent_interior(tri, rng, share=1.0):
    """A random set of interior vertices no two of which are neighbours, with a star triangle each."""
    v, nb = tri.vertices, tri.neighbours
    on_hull = np.zeros(len(tri.cols), bool)
    for i in range(3):
        edge = nb[:, i] < 0
        on_hull[v[edge, i]] = on_hull[v[edge, (i + 1) % 3]] = True
    used = np.unique(v)
    blocked = on_hull.copy()
    chosen = []
    for c in rng.permutation(used[~on_hull[used]]):
        if not blocked[c] and rng.random() < share:
            chosen.append(c)
            blocked[v[(v == c).any(axis=1)].ravel()] = True
    chosen = np.array(chosen, dtype=np.int64)
    starts = np.array([np.flatnonzero((v == c).any(axis=1))[0] for c in chosen], dtype=np.int64)
    return chosen, starts


def _empty_circles_by_brute_force(tri):
    """No vertex of the triangulation strictly inside the circumcircle of any triangle."""
    used = np.unique(tri.vertices)
    x, y = tri.cols, tri.rows
    a, b, c = tri.vertices.T
    for d in used:
        assert (in_circle(x[a], y[a], x[b], y[b], x[c], y[c], np.full(len(a), x[d]), np.full(len(a), y[d])) <= 0).all()


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("shape", ["square", "blob"])
def test_removing_vertices_keeps_the_delaunay_triangulation_of_the_rest(seed, shape):
    rng = np.random.default_rng(seed)
    tri, hull_area2 = _grown_triangulation(rng, shape=shape)
    alive = set(np.unique(tri.vertices).tolist())
    for _ in range(4):
        chosen, starts = _independent_interior(tri, rng, share=0.7)
        before = tri.vertices.copy()
        in_star = np.isin(before, chosen).any(axis=1)
        degree = [int((before == c).any(axis=1).sum()) for c in chosen]
        owner, expected = tri.hole_triangulations(chosen, starts)
        np.testing.assert_array_equal(tri.vertices, before)
        assert np.bincount(owner, minlength=len(chosen)).tolist() == [d - 2 for d in degree]
        changed, moved_from, moved_to = tri.remove(chosen, starts)
        assert_valid_delaunay(tri, hull_area2)
        _empty_circles_by_brute_force(tri)
        alive -= set(chosen.tolist())
        assert set(np.unique(tri.vertices).tolist()) == alive
        np.testing.assert_array_equal(tri.vertices[changed], expected)
        # Every triangle away from the holes is where the moves say, as it was.
        slot = np.arange(len(before))
        slot[moved_from] = moved_to
        kept = np.flatnonzero(~in_star)
        np.testing.assert_array_equal(tri.vertices[slot[kept]], before[kept])
        assert len(tri.vertices) == len(before) - 2 * len(chosen)


@pytest.mark.parametrize("seed", range(3))
def test_holes_of_a_data_dependent_triangulation_are_filled_exactly(seed):
    rng = np.random.default_rng(seed)
    tri, hull_area2 = _grown_triangulation(rng, side=20)
    # Arbitrary convex flips make the triangulation non-Delaunay.
    for _ in range(5):
        t, i, _ = _disjoint_convex_flips(tri, rng.permutation(len(tri.vertices)), rng)
        tri.flip(t, i)
    assert_valid_delaunay(tri, hull_area2, delaunay=False)
    chosen, starts = _independent_interior(tri, rng)
    x, y = tri.cols, tri.rows
    star_area = [
        orientation(*(a for v in tri.vertices[(tri.vertices == c).any(axis=1)].T for a in (x[v], y[v]))).sum()
        for c in chosen
    ]
    owner, corners = tri.hole_triangulations(chosen, starts)
    hole_area = np.bincount(owner, weights=orientation(*(a for v in corners.T for a in (x[v], y[v]))))
    np.testing.assert_array_equal(hole_area, star_area)
    tri.remove(chosen, starts)
    assert_valid_delaunay(tri, hull_area2, delaunay=False)
    assert not np.isin(chosen, tri.vertices).any()


@pytest.mark.parametrize("seed", range(3))
def test_decimation_tries_the_ear_clipping_then_each_distinct_fan(seed):
    """After the ear clipping, the decimation tries the fans of :func:`.decimation._fan_order`
    (half-edge collapses onto one link vertex), nearest apex first: every option triangulates
    its hole, no two alike."""
    from dem_simplifier.core.tin.decimation import _fan_order, _fans

    rng = np.random.default_rng(seed)
    tri, _ = _grown_triangulation(rng, side=20)
    for _ in range(seed):  # non-Delaunay stars too
        t, i, _ = _disjoint_convex_flips(tri, rng.permutation(len(tri.vertices)), rng)
        tri.flip(t, i)
    chosen, starts = _independent_interior(tri, rng)
    x, y = tri.cols, tri.rows
    area = lambda corners: orientation(*(a for v in corners.T for a in (x[v], y[v])))  # noqa: E731
    ear_owner, ears = tri.hole_triangulations(chosen, starts)
    owner, triangle, corner, _ = tri.star_cycles(chosen, starts)
    link = tri.vertices[triangle, (corner + 1) % 3]
    n_fans = 0
    for k, vertex in enumerate(chosen):
        star = tri.vertices[(tri.vertices == vertex).any(axis=1)]
        polygon, ear = link[owner == k][None], ears[ear_owner == k]
        order, count = _fan_order(tri, chosen[k : k + 1], polygon, ear[None])
        options = [ear] + [_fans(polygon, order[:, r])[0] for r in range(count[0])]
        seen, apex_distances = set(), []
        for number, option in enumerate(options):
            assert len(option) == len(star) - 2 and (area(option) > 0).all()
            assert area(option).sum() == area(star).sum() and set(option.ravel().tolist()) == set(polygon[0].tolist())
            canonical = frozenset(frozenset(t) for t in option.tolist())
            assert canonical not in seen
            seen.add(canonical)
            if number:
                # The corners in every triangle: the apex (both ends of a quadrilateral's diagonal).
                apices = set.intersection(*(set(t) for t in option.tolist()))
                apex_distances.append(min((x[a] - x[vertex]) ** 2 + (y[a] - y[vertex]) ** 2 for a in apices))
        assert apex_distances == sorted(apex_distances)
        n_fans += len(options) - 1
    assert n_fans > len(chosen)


@pytest.mark.parametrize("seed", range(3))
def test_the_decimation_walks_stars_and_chooses_independent_ones_least_ranked_first(seed):
    """The numpy decimation's stars (:func:`.decimation._walked_stars`) are those of
    :meth:`.LatticeTriangulation.star_cycles`, and its choice among them
    (:func:`.decimation._least_ranked_independent`) is the one by one greedy choice: the least
    ranked first, each unless a neighbour was chosen."""
    from dem_simplifier.core.tin.decimation import _least_ranked_independent, _walked_stars

    rng = np.random.default_rng(seed)
    tri, _ = _grown_triangulation(rng, side=20)
    v, n = tri.vertices, len(tri.cols)
    on_hull = np.zeros(n, bool)
    for i in range(3):
        on_hull[v[tri.neighbours[:, i] < 0, i]] = on_hull[v[tri.neighbours[:, i] < 0, (i + 1) % 3]] = True
    interior = np.flatnonzero(~on_hull)
    candidates = np.sort(rng.choice(interior, size=len(interior) * 2 // 3, replace=False))
    starts = np.array([rng.choice(np.flatnonzero((v == c).any(axis=1))) for c in candidates])
    degree = np.bincount(v.ravel(), minlength=n)[candidates]
    triangle, link = _walked_stars(tri, candidates, starts, degree)
    _, expected_triangle, corner, _ = tri.star_cycles(candidates, starts)
    np.testing.assert_array_equal(triangle, expected_triangle)
    np.testing.assert_array_equal(link, v[expected_triangle, (corner + 1) % 3])
    rank = rng.permutation(len(candidates))
    blocked, expected = np.zeros(n, bool), np.zeros(len(candidates), bool)
    first = np.cumsum(degree) - degree
    for k in np.argsort(rank):
        if not blocked[candidates[k]]:
            expected[k] = True
            blocked[link[first[k] : first[k] + degree[k]]] = True
    np.testing.assert_array_equal(_least_ranked_independent(candidates, rank, degree, link, n), expected)


@pytest.mark.parametrize("seed", range(3))
def test_a_cell_is_beyond_every_triangle_of_its_link_as_each_corner_order_puts_it(seed):
    """:func:`.decimation._beyond_every_triangle`, which decides most planes from the cell's
    barycentric weights, finds a vertex's cell beyond every triangle of its link vertices that
    holds it exactly where each such triangle's plane (:func:`.scan.planes`), from each of its
    counter-clockwise corner orders, is farther than ε; ε is set at such distances, where the
    rounding decides."""
    from itertools import combinations
    from types import SimpleNamespace

    from dem_simplifier.core.tin.decimation import _beyond_every_triangle
    from dem_simplifier.core.tin.scan import planes

    rng = np.random.default_rng(seed)
    tri, _ = _grown_triangulation(rng, side=20)
    chosen, starts = _independent_interior(tri, rng)
    x, y = tri.cols, tri.rows
    vertex_z = rng.normal(size=len(x)) * 10.0 ** rng.integers(-2, 4)
    h = vertex_z[chosen] + rng.normal(size=len(chosen))
    owner, triangle, corner, _ = tri.star_cycles(chosen, starts)
    link = tri.vertices[triangle, (corner + 1) % 3]
    distances = []
    for k, vertex in enumerate(chosen):
        mine = []
        for a, b, c in combinations(link[owner == k].tolist(), 3):
            turn = orientation(x[a], y[a], x[b], y[b], x[c], y[c])
            b, c = (b, c) if turn > 0 else (c, b)
            held = all(
                orientation(x[p], y[p], x[q], y[q], x[vertex], y[vertex]) >= 0 for p, q in ((a, b), (b, c), (c, a))
            )
            for corners in ((a, b, c), (b, c, a), (c, a, b)) if turn and held else ():
                pa, pb, pc = planes(x, y, vertex_z[list(corners)][None], np.array([corners]))
                mine.append(abs(pa[0] * x[vertex] + pb[0] * y[vertex] + pc[0] - h[k]))
        distances.append(mine)
    degree = np.bincount(owner)
    for threshold in rng.choice(np.concatenate(distances), size=8):
        refiner = SimpleNamespace(triangulation=tri, vertex_z=vertex_z, threshold=threshold)
        tested = rng.random(len(chosen)) < 0.9
        expected = tested & np.array([all(d > threshold for d in mine) for mine in distances])
        for d in np.unique(degree):
            group = np.flatnonzero(degree == d)
            polygon = link[np.isin(owner, group)].reshape(-1, d)
            points = [x[chosen[group]][:, None], y[chosen[group]][:, None], h[group][:, None], tested[group][:, None]]
            beyond = _beyond_every_triangle(refiner, chosen[group], polygon, points)
            np.testing.assert_array_equal(beyond, expected[group])
        assert expected.any() and not expected[tested].all()


def test_only_interior_vertices_that_are_not_neighbours_can_be_removed():
    tri = LatticeTriangulation(np.array([0, 4, 4, 0]), np.array([0, 0, 4, 4]))
    for col, row in ((2, 2), (1, 1)):
        inside = locate(tri, [col], [row])
        tri.insert(inside, np.array([col]), np.array([row]))
    start = lambda v: np.array([np.flatnonzero((tri.vertices == v).any(axis=1))[0]])  # noqa: E731
    with pytest.raises(ValueError, match="interior"):
        tri.remove(np.array([0]), start(0))
    with pytest.raises(ValueError, match="neighbours"):
        tri.remove(np.array([4, 5]), np.concatenate([start(4), start(5)]))


@pytest.mark.skipif(not compiled.NUMBA_AVAILABLE, reason="needs numba")
@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_holes_are_the_numpy_holes(monkeypatch, seed):
    rng = np.random.default_rng(seed)
    tri, _ = _grown_triangulation(rng, side=20)
    # Non-Delaunay stars too, where an ear's circle may hold a link vertex.
    for _ in range(seed):
        t, i, _ = _disjoint_convex_flips(tri, rng.permutation(len(tri.vertices)), rng)
        tri.flip(t, i)
    chosen, starts = _independent_interior(tri, rng)
    holes = []
    for flag in (False, True):
        monkeypatch.setattr(compiled, "enabled", flag)
        holes.append(tri.hole_triangulations(chosen, starts))
    for numpy_result, compiled_result in zip(*holes):
        np.testing.assert_array_equal(numpy_result, compiled_result)


@pytest.mark.skipif(not compiled.NUMBA_AVAILABLE, reason="needs numba")
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("shape", ["square", "blob"])
def test_the_compiled_removal_is_the_numpy_removal(monkeypatch, seed, shape):
    """Slot for slot: the same triangles and neighbours, the same changed slots and moves, round
    after round, holes next to each other (sharing a link edge) and non-Delaunay stars included."""
    rng = np.random.default_rng(seed)
    tri, _ = _grown_triangulation(rng, shape=shape)
    for _ in range(seed):
        t, i, _ = _disjoint_convex_flips(tri, rng.permutation(len(tri.vertices)), rng)
        tri.flip(t, i)
    twins = {False: tri, True: copy.deepcopy(tri)}
    for _ in range(4):
        chosen, starts = _independent_interior(tri, rng, share=0.7)
        results = []
        for flag, twin in twins.items():
            monkeypatch.setattr(compiled, "enabled", flag)
            results.append(twin.remove(chosen, starts) + (twin.vertices.copy(), twin.neighbours.copy()))
        for numpy_result, compiled_result in zip(*results):
            np.testing.assert_array_equal(numpy_result, compiled_result)
