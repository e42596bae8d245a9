"""The conforming stage (core.constraints.conform): a whole run's TIN made to honour breaklines,
flat areas and a boundary, within ε of every counted cell.

Each result is checked independently of core.constraints: by exact lattice predicates written
here (every graph segment a chain of constrained TIN edges, no TIN edge crossing one), by the
checks of tests/constraint_checks.py on the user's lines in world coordinates, and by the ε
measurement at counted cells.
"""

import numpy as np
import pytest
from constraint_checks import (
    assert_boundary_followed,
    assert_breaklines_honoured,
    assert_flat,
    check_flat_area,
    counted_error,
)
from terrain import GEOTRANSFORM, TERRAINS, fractal_terrain, fractal_window, smooth_surface

from dem_simplifier.core.constraints.conform import ConstrainedTin, conform_tin
from dem_simplifier.core.constraints.lines import (
    HARD,
    LATTICE,
    SNAP_DISTANCE,
    Boundary,
    Breakline,
    ConstraintGraph,
    Constraints,
    FlatArea,
    constraint_graph,
)
from dem_simplifier.core.dem_options import SimplifyOptions
from dem_simplifier.core.errors import InputError
from dem_simplifier.core.patches.patch_tin import patches_to_tin
from dem_simplifier.core.sampling import grid_from_array
from dem_simplifier.core.tin.domain import coverable_cells
from dem_simplifier.core.tin.grid_tin import grid_to_tin


def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def _run(z, tolerance, method="optimized", nodata_mode="outline", constraints=None, nodata=-9999.0):
    grid = grid_from_array(z, GEOTRANSFORM, nodata=nodata)
    options = SimplifyOptions(tolerance, 0, method, nodata_mode, 1)
    make = patches_to_tin if method in ("partition", "auto") else grid_to_tin
    tin = make(grid, options)
    graph = constraint_graph(constraints or Constraints(), grid.z, grid.valid, tolerance)
    coverable = coverable_cells(grid.valid, nodata_mode, 1)
    return grid, tin, graph, conform_tin(grid, tin, graph, tolerance, coverable)


def _world(points):
    """World x, y of grid (col, row) points."""
    x0, dx, _, y0, _, dy = GEOTRANSFORM
    points = np.asarray(points, dtype=np.float64)
    return np.column_stack([x0 + (points[:, 0] + 0.5) * dx, y0 + (points[:, 1] + 0.5) * dy])


def _lattice(out):
    """The output's vertices on the lattice, from their world coordinates."""
    x0, dx, _, y0, _, dy = GEOTRANSFORM
    cols = (out.vertices[:, 0] - x0) / dx - 0.5
    rows = (out.vertices[:, 1] - y0) / dy - 0.5
    u, v = np.rint(cols * LATTICE).astype(np.int64), np.rint(rows * LATTICE).astype(np.int64)
    np.testing.assert_allclose(cols * LATTICE, u, atol=1e-6)
    np.testing.assert_allclose(rows * LATTICE, v, atol=1e-6)
    np.testing.assert_array_equal(u, np.rint(out.vertex_cols_exact * LATTICE))
    return u, v


def _inside_tin(u, v, triangles, px, py, scale):
    """Whether points ``(px, py) / scale`` lie inside or on a triangle (brute force, exact)."""
    x, y = u[triangles] * scale, v[triangles] * scale
    area = _orient(x[:, 0], y[:, 0], x[:, 1], y[:, 1], x[:, 2], y[:, 2])
    sign = np.sign(area)[None, :]
    inside = np.ones((len(px), len(triangles)), dtype=bool)
    for i in range(3):
        j = (i + 1) % 3
        inside &= sign * _orient(x[:, i], y[:, i], x[:, j], y[:, j], px[:, None], py[:, None]) >= 0
    return inside.any(axis=1)


def assert_segments_honoured(out, graph, whole=True):
    """Every graph segment is, inside the TIN, a chain of TIN edges flagged constrained through
    the vertices on it, and no TIN edge crosses it.  ``whole`` False: segments may leave the TIN
    (over voids) across its outline edges, and where they are cut an inner edge may cross one,
    but with an end within the snap distance of the segment (the cut point)."""
    u, v = _lattice(out)
    t = out.triangles
    a, b = t.ravel(), t[:, [1, 2, 0]].ravel()
    edge_keys, edge_count = np.unique(np.minimum(a, b) * len(u) + np.maximum(a, b), return_counts=True)
    bits = (out.triangle_constrained[:, None] >> np.arange(3)) & 1
    flagged = np.unique((np.minimum(a, b) * len(u) + np.maximum(a, b))[bits.ravel() == 1])
    listed = np.unique(np.sort(out.breakline_segments, axis=1) @ np.array([len(u), 1]))
    np.testing.assert_array_equal(flagged, listed)
    ends = np.column_stack([edge_keys // len(u), edge_keys % len(u)])
    for p, q in zip(graph.segments[:, 0], graph.segments[:, 1]):
        px, py, qx, qy = graph.u[p], graph.v[p], graph.u[q], graph.v[q]
        on = _orient(px, py, qx, qy, u, v) == 0
        on &= (
            (np.minimum(px, qx) <= u)
            & (u <= np.maximum(px, qx))
            & (np.minimum(py, qy) <= v)
            & (v <= np.maximum(py, qy))
        )
        chain = np.flatnonzero(on)
        chain = chain[np.argsort((u[chain] - px) * (qx - px) + (v[chain] - py) * (qy - py))]
        if whole:
            assert (u[chain[0]], v[chain[0]]) == (px, py) and (u[chain[-1]], v[chain[-1]]) == (qx, qy)
        links = np.column_stack([chain[:-1], chain[1:]])
        middle_x, middle_y = u[links].sum(axis=1), v[links].sum(axis=1)
        inside = _inside_tin(u, v, t, middle_x, middle_y, 2)
        if whole:
            assert inside.all()
        else:
            # Inside all along: the midpoint inside and no outline edge crossed.
            outline = ends[edge_count == 1]
            for k in np.flatnonzero(inside):
                inside[k] = not _crosses_any(u[links[k]], v[links[k]], u[outline], v[outline])
        keys = np.minimum(links[:, 0], links[:, 1]) * len(u) + np.maximum(links[:, 0], links[:, 1])
        assert np.isin(keys[inside], flagged).all(), "a piece of a segment inside the TIN is no constrained edge"
        ax, ay, bx, by = u[ends[:, 0]], v[ends[:, 0]], u[ends[:, 1]], v[ends[:, 1]]
        s1 = np.sign(_orient(px, py, qx, qy, ax, ay)) * np.sign(_orient(px, py, qx, qy, bx, by))
        s2 = np.sign(_orient(ax, ay, bx, by, px, py)) * np.sign(_orient(ax, ay, bx, by, qx, qy))
        crossing = np.flatnonzero((s1 < 0) & (s2 < 0))
        if whole:
            assert len(crossing) == 0, "a TIN edge crosses a constraint segment"
            continue
        # The segment leaves the TIN across outline edges; between a cut point and the outline,
        # inner edges may cross it near the outline, and near the chain to a cut point, with an
        # end near the segment: within twice the snap distance.
        inner = crossing[edge_count[crossing] == 2]
        if len(inner):
            ea, eb = np.column_stack([ax[inner], ay[inner]]), np.column_stack([bx[inner], by[inner]])
            o_a, o_b = _orient(px, py, qx, qy, ea[:, 0], ea[:, 1]), _orient(px, py, qx, qy, eb[:, 0], eb[:, 1])
            at = ea + (o_a / (o_a - o_b))[:, None] * (eb - ea)
            outline = ends[edge_count == 1]
            distance = _distances_to_segments(
                at, np.column_stack([u, v])[outline[:, 0]], np.column_stack([u, v])[outline[:, 1]]
            )
            length = np.hypot(qx - px, qy - py)
            # A cut point inside the TIN is one of the four lattice points around the crossing.
            end_near = np.minimum(np.abs(o_a), np.abs(o_b)) / length / LATTICE <= 2 * SNAP_DISTANCE
            assert np.all(end_near | (distance / LATTICE <= 2 * SNAP_DISTANCE)), "a TIN edge crosses a segment"


def _crosses_any(x, y, ex, ey):
    """Whether segment ``(x, y)`` (two points) properly crosses any of the edges ``(ex, ey)``."""
    s1 = np.sign(_orient(x[0], y[0], x[1], y[1], ex[:, 0], ey[:, 0])) * np.sign(
        _orient(x[0], y[0], x[1], y[1], ex[:, 1], ey[:, 1])
    )
    s2 = np.sign(_orient(ex[:, 0], ey[:, 0], ex[:, 1], ey[:, 1], x[0], y[0])) * np.sign(
        _orient(ex[:, 0], ey[:, 0], ex[:, 1], ey[:, 1], x[1], y[1])
    )
    return bool(np.any((s1 < 0) & (s2 < 0)))


def _distances_to_segments(points, starts, ends):
    """The distance of each point to the nearest of the segments ``starts -> ends``."""
    d = (ends - starts).astype(np.float64)
    rel = points[:, None, :] - starts[None, :, :]
    t = np.clip((rel * d[None]).sum(axis=2) / (d * d).sum(axis=1)[None], 0, 1)
    return np.hypot(*(rel - t[..., None] * d[None]).transpose(2, 0, 1)).min(axis=1)


def assert_within_counted(grid, out, tolerance, lakes=(), boundary=()):
    measured = counted_error(grid.geotransform, grid.z, grid.valid, out.vertices, out.triangles, lakes, boundary)
    assert measured.max_error <= tolerance, measured
    assert out.max_error == pytest.approx(measured.max_error, abs=1e-9)
    return measured


# ---------------------------------------------------------------------------------------------- hand cases


def test_a_breakline_across_a_plane_is_a_chain_of_edges_and_changes_nothing_else():
    rows, cols = np.mgrid[0:9, 0:9]
    z = 2.0 * cols + 0.5 * rows
    line = Breakline(7, np.array([0.3, 7.7]), np.array([1.2, 6.1]), None, True)
    grid, _, graph, out = _run(z, 0.1, "greedy", constraints=Constraints(breaklines=(line,)))
    assert isinstance(out, ConstrainedTin)
    assert_segments_honoured(out, graph)
    assert_within_counted(grid, out, 0.1)
    # A plane: the DEM's z along the line is the plane's, so the surface is unchanged.
    u, v = _lattice(out)
    np.testing.assert_allclose(out.vertices[:, 2], 2.0 * u / 16 + 0.5 * v / 16, atol=1e-9)
    assert (out.breakline_kind == HARD).all() and len(out.breakline_segments) >= 1
    assert out.stats["refinement_vertices"] == 0


def test_a_line_through_cell_centres_passes_through_the_tin_vertices_on_it():
    z = smooth_surface(17, 17, seed=3)
    line = Breakline(1, np.array([0.0, 16.0]), np.array([8.0, 8.0]), None, False)  # along row 8
    grid, _, graph, out = _run(z, 0.5, "greedy", constraints=Constraints(breaklines=(line,)))
    assert_segments_honoured(out, graph)
    assert_within_counted(grid, out, 0.5)
    on_row = out.vertex_rows_exact == 8
    assert on_row.sum() >= 2
    assert set(np.flatnonzero(on_row)) <= set(out.breakline_segments.ravel())


def test_hard_line_z_is_forced_and_soft_points_keep_the_surface():
    rows, cols = np.mgrid[0:17, 0:17]
    z = 0.1 * cols + 0.2 * rows
    hard = Breakline(
        3, np.array([2.25, 14.5]), np.array([3.0, 12.75]), np.array([0.1 * 2.25 + 0.6, 0.1 * 14.5 + 0.2 * 12.75]), True
    )
    soft = Breakline(4, np.array([1.4, 15.1]), np.array([14.3, 2.2]), None, False)
    grid, tin, graph, out = _run(z + 0.0, 0.5, "optimized", constraints=Constraints(breaklines=(hard, soft)))
    assert_segments_honoured(out, graph)
    assert_within_counted(grid, out, 0.5)
    u, v = _lattice(out)
    for point, value in zip(zip(graph.u, graph.v), graph.z):
        at = np.flatnonzero((u == point[0]) & (v == point[1]))
        assert len(at) == 1
        if np.isfinite(value):
            assert out.vertices[at[0], 2] == value
    # The soft line's own ends keep the surface of the run's TIN there.
    start = np.flatnonzero((u == round(1.4 * 16)) & (v == round(14.3 * 16)))[0]
    surface = _surface(tin, 1.4 * 16 / 16, 14.3 * 16 / 16)
    assert out.vertices[start, 2] == pytest.approx(surface, abs=1e-9)


def _surface(tin, col, row):
    """The run's TIN at a grid point (its own barycentric interpolation)."""
    x, y = tin.vertex_col[tin.triangles].astype(float), tin.vertex_row[tin.triangles].astype(float)
    h = tin.vertices[tin.triangles, 2]
    det = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    w1 = ((col - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (row - y[:, 0])) / det
    w2 = ((x[:, 1] - x[:, 0]) * (row - y[:, 0]) - (col - x[:, 0]) * (y[:, 1] - y[:, 0])) / det
    inside = (w1 >= -1e-12) & (w2 >= -1e-12) & (w1 + w2 <= 1 + 1e-12)
    t = np.flatnonzero(inside)[0]
    return h[t, 0] + w1[t] * (h[t, 1] - h[t, 0]) + w2[t] * (h[t, 2] - h[t, 0])


def test_no_constraint_changes_nothing():
    grid = grid_from_array(fractal_terrain(33, seed=2), GEOTRANSFORM)
    tin = grid_to_tin(grid, SimplifyOptions(3.0))
    empty = np.zeros(0, dtype=np.int64)
    graph = ConstraintGraph(
        u=empty,
        v=empty,
        z=np.zeros(0),
        segments=np.zeros((0, 2), dtype=np.int64),
        kind=np.zeros(0, dtype=np.uint8),
        feature=empty,
        z_from_dem=np.zeros(0, dtype=bool),
        counted=grid.valid,
        flat_cells=np.full(grid.shape, -1, dtype=np.int64),
        flat_z=np.zeros(0),
    )
    out = conform_tin(grid, tin, graph, 3.0, grid.valid)
    assert out.stats["input_triangles_unchanged"] == len(tin.triangles) == len(out.triangles)
    np.testing.assert_array_equal(out.vertices, tin.vertices)
    assert out.max_error == tin.max_error and not out.triangle_constrained.any()


def test_a_hard_line_whose_z_is_far_from_the_dem_is_refused_by_feature_id():
    z = np.zeros((9, 9))
    line = Breakline(42, np.array([0.0, 8.0]), np.array([4.0, 4.0]), np.array([5.0, 5.0]), True)
    with pytest.raises(InputError, match="hard breakline 42 .*more than ε"):
        _run(z, 1.0, "greedy", constraints=Constraints(breaklines=(line,)))


def test_a_tin_beyond_the_vertex_budget_is_refused():
    grid = grid_from_array(fractal_terrain(33, seed=1), GEOTRANSFORM)
    tin = grid_to_tin(grid, SimplifyOptions(1.0, 10, "greedy", "outline", 1))
    graph = constraint_graph(
        Constraints(breaklines=(Breakline(1, np.array([0.0, 9]), np.array([0.0, 9]), None, True),)),
        grid.z,
        grid.valid,
        1.0,
    )
    with pytest.raises(InputError, match="MAX_VERTICES"):
        conform_tin(grid, tin, graph, 1.0, grid.valid)


# ---------------------------------------------------------------------------------------------- generated terrains


def random_breaklines(rng, rows, cols, n):
    """Random breaklines of every awkward kind: through cell centres, along cell rows and columns,
    nearly parallel pairs, crossing, touching or leaving the DEM's border; hard and soft."""
    lines = []
    for k in range(n):
        style = k % 5
        count = int(rng.integers(2, 6))
        if style == 0:  # through cell centres
            c, r = rng.integers(0, cols, count).astype(float), rng.integers(0, rows, count).astype(float)
        elif style == 1:  # along a row
            r = np.full(2, float(rng.integers(0, rows)))
            c = np.sort(rng.uniform(0, cols - 1, 2))
        elif style == 2:  # leaving the DEM
            c, r = rng.uniform(-5, cols + 4, count), rng.uniform(-5, rows + 4, count)
        elif style == 3 and lines:  # nearly parallel to the previous one
            prev = lines[-1]
            c, r = prev.cols + 0.04, prev.rows + 0.03
        else:
            c, r = rng.uniform(0, cols - 1, count), rng.uniform(0, rows - 1, count)
        lines.append(Breakline(100 + k, c, r, None, bool(rng.integers(2))))
    return tuple(lines)


METHODS = ("greedy", "optimized", "partition")
MODES = ("outline", "holes", "fill")


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("method", METHODS)
def test_random_breaklines_on_a_terrain_with_voids(method, mode):
    z = TERRAINS["holes and islands"]()
    rng = np.random.default_rng(METHODS.index(method) * 3 + MODES.index(mode))
    lines = random_breaklines(rng, *z.shape, 12)
    grid, tin, graph, out = _run(z, 6.0, method, mode, Constraints(breaklines=lines))
    assert_segments_honoured(out, graph, whole=mode == "fill")
    measured = assert_within_counted(grid, out, 6.0)
    if mode == "holes":
        # Lone valid cells are vertices of no triangle.
        lone = np.setdiff1d(np.arange(len(out.vertices)), out.triangles.ravel())
        assert measured.n_uncovered == len(lone)
    else:
        assert measured.n_uncovered == 0
    # Only triangles near the lines changed.
    assert out.stats["input_triangles_unchanged"] > 0.3 * len(tin.triangles)
    world = [_world(np.column_stack([graph.u[pair], graph.v[pair]]) / LATTICE) for pair in graph.segments]
    if mode == "fill":  # elsewhere lines leave the TIN across its outline edges, which cross them
        assert_breaklines_honoured(grid.geotransform, grid.shape, out.vertices, out.triangles, world)


@pytest.mark.parametrize("seed", range(3))
def test_random_breaklines_on_a_fractal_terrain(seed):
    z = fractal_terrain(65, seed=seed, relief=200.0)
    rng = np.random.default_rng(seed)
    lines = random_breaklines(rng, *z.shape, 15)
    grid, _, graph, out = _run(z, 2.0, "optimized", "outline", Constraints(breaklines=lines))
    assert_segments_honoured(out, graph)
    assert_within_counted(grid, out, 2.0)
    # The graph's segments, in world coordinates (the user's lines are the end-to-end tests').
    world = [_world(np.column_stack([graph.u[pair], graph.v[pair]]) / LATTICE) for pair in graph.segments]
    assert_breaklines_honoured(grid.geotransform, grid.shape, out.vertices, out.triangles, world)
    # Hard lines without Z: every vertex on one, at a cell centre, has the DEM's z there.
    u, v = _lattice(out)
    hard = out.breakline_segments[(out.breakline_kind & HARD) != 0].ravel()
    at_cell = hard[(u[hard] % 16 == 0) & (v[hard] % 16 == 0)]
    np.testing.assert_allclose(out.vertices[at_cell, 2], grid.z[v[at_cell] // 16, u[at_cell] // 16], atol=1e-9)


def random_polygon(rng, centre, radius, n=9):
    """A star-shaped ring around ``centre`` (grid coordinates), open."""
    angle = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = radius * rng.uniform(0.5, 1.0, n)
    return np.column_stack([centre[0] + r * np.cos(angle), centre[1] + r * np.sin(angle)])


def _inside_ring(points, ring):
    """Even-odd test of points against an open ring (float, the test's own)."""
    x, y = points[:, 0][:, None], points[:, 1][:, None]
    ax, ay = ring[:, 0][None, :], ring[:, 1][None, :]
    bx, by = np.roll(ring[:, 0], -1)[None, :], np.roll(ring[:, 1], -1)[None, :]
    crosses = ((ay > y) != (by > y)) & (x < ax + (y - ay) * (bx - ax) / np.where(by == ay, 1, by - ay))
    return crosses.sum(axis=1) % 2 == 1


@pytest.mark.parametrize("method", METHODS)
def test_lakes_are_exactly_flat_their_cells_do_not_count_and_their_vertices_go(method):
    z = fractal_terrain(65, seed=5, relief=100.0)
    rng = np.random.default_rng(5)
    rings = [random_polygon(rng, (20, 20), 12), random_polygon(rng, (46, 44), 10)]
    lakes = (FlatArea(11, (tuple(rings[0].T),), None), FlatArea(12, (tuple(rings[1].T),), 30.0))
    line = Breakline(13, np.array([2.0, 60.0]), np.array([30.0, 34.5]), None, True)  # through both lakes' sides
    grid, _, graph, out = _run(z, 1.0, method, constraints=Constraints(breaklines=(line,), flat_areas=lakes))
    assert_segments_honoured(out, graph)
    world = [[_world(ring)] for ring in rings]
    assert_within_counted(grid, out, 1.0, lakes=world)
    for k, ring in enumerate(world):
        assert_flat(grid.geotransform, grid.z, grid.valid, out.vertices, out.triangles, ring, z=graph.flat_z[k])
        inside = out.triangle_flat == k
        assert inside.any()
        assert (out.vertices[out.triangles[inside], 2] == graph.flat_z[k]).all()
    assert graph.flat_z[1] == 30.0
    # No void: the TIN's rings are the graph's exactly, no cell is set aside.
    assert out.stats["cells_set_aside_at_cuts"] == 0
    # No free vertex is left strictly inside a lake: only those on constrained edges.
    points = np.column_stack([out.vertex_cols_exact, out.vertex_rows_exact])
    in_lake = np.zeros(len(points), dtype=bool)
    for ring in rings:
        off_shore = _distances_to_segments(points, ring, np.roll(ring, -1, axis=0)) > SNAP_DISTANCE
        in_lake |= _inside_ring(points, ring) & off_shore
    assert set(np.flatnonzero(in_lake)) <= set(out.breakline_segments.ravel().tolist())
    assert out.stats["lake_vertices_removed"] > 0


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("method", METHODS)
def test_random_lines_lakes_and_a_boundary_under_every_nodata_mode(method, mode):
    z = TERRAINS["holes and islands"]()
    seed = METHODS.index(method) * 3 + MODES.index(mode)
    rng = np.random.default_rng(100 + seed)
    lines = random_breaklines(rng, *z.shape, 8)
    lake_ring = random_polygon(rng, (95, 30), 14)
    outer = random_polygon(rng, (64, 64), 60, n=12)
    hole = random_polygon(rng, (64, 64), 6)
    constraints = Constraints(
        breaklines=lines,
        flat_areas=(FlatArea(1, (tuple(lake_ring.T),), None),),
        boundary=(Boundary(2, (tuple(outer.T), tuple(hole[::-1].T))),),
    )
    grid, tin, graph, out = _run(z, 6.0, method, mode, constraints)
    assert_segments_honoured(out, graph, whole=False)
    lake, boundary = [_world(lake_ring)], [[_world(outer), _world(hole)]]
    measured = assert_within_counted(grid, out, 6.0, lakes=[lake], boundary=boundary)
    lone = np.setdiff1d(np.arange(len(out.vertices)), out.triangles.ravel())
    assert measured.n_uncovered == (len(lone) if mode == "holes" else 0)
    # Inside the boundary only: every triangle's centroid in the outer ring and out of its hole.
    centroids = np.column_stack(
        [out.vertex_cols_exact[out.triangles].mean(axis=1), out.vertex_rows_exact[out.triangles].mean(axis=1)]
    )
    near = np.zeros(len(centroids), dtype=bool)
    for ring in (outer, hole):
        near |= _distances_to_segments(centroids, ring, np.roll(ring, -1, axis=0)) <= SNAP_DISTANCE
    assert (near | (_inside_ring(centroids, outer) & ~_inside_ring(centroids, hole))).all()
    assert_boundary_followed(
        grid.geotransform, grid.shape, out.vertices, out.triangles, boundary, tin.vertices, tin.triangles
    )
    flat = out.triangle_flat == 0
    assert (out.vertices[out.triangles[flat], 2] == graph.flat_z[0]).all()


@pytest.mark.parametrize(
    "surface, shape, seed, voids, mode, ring, lake_z",
    [
        # The lake crosses the long outline edge of a triangle that also has the DEM's last row
        # as an outline edge.
        (
            smooth_surface,
            (8, 8),
            59324,
            [(2, 5), (6, 7)] + [(r, c) for r in range(3, 6) for c in range(5, 8)],
            "outline",
            [(8.359375, 6.53125), (7.859375, 8.3125), (3.59375, 7.984375), (1.765625, 5.234375)]
            + [(2.09375, 2.859375), (5.796875, 1.46875), (7.046875, 3.171875)],
            10.849955588174998,
        ),
        # The lake's shore crosses the outline twice near a hole's corner between two voids.
        (
            fractal_window,
            (29, 9),
            56064,
            [(9, 2), (11, 2)],
            "holes",
            [(5.234375, 10.4375), (3.0625, 10.609375), (2.609375, 8.75), (5.71875, 7.8125)],
            61.200020385264345,
        ),
    ],
)
def test_a_lake_cut_at_a_triangle_with_two_outline_edges_is_flat_and_the_tin_covers_every_counted_cell(
    surface, shape, seed, voids, mode, ring, lake_z
):
    # The sliver that puts an outline vertex near a shore's crossing was cut off at the
    # triangle's other outline edge: a whole triangle of valid cells went (InternalError: 4
    # counted samples uncovered), or the outline moved off the cut and the shore kept leaving
    # the TIN ("constraint segments keep leaving the TIN after cutting").  Found by helper 81.
    z = surface(*shape, seed=seed, relief=100.0)
    z[tuple(np.array(voids).T)] = -9999.0
    ring = np.array(ring)
    lake = FlatArea(1, (tuple(ring.T),), lake_z)
    grid, _, graph, out = _run(z, 20.0, "optimized", mode, Constraints(flat_areas=(lake,)))
    assert out.stats["outline_slivers"] > 0
    assert_segments_honoured(out, graph, whole=False)
    world = [_world(ring)]
    measured = assert_within_counted(grid, out, 20.0, lakes=[world])
    lone = np.setdiff1d(np.arange(len(out.vertices)), out.triangles.ravel())
    assert measured.n_uncovered == (len(lone) if mode == "holes" else 0)
    # Flat; over the voids the shore leaves the TIN, so its triangles cover less than the lake.
    flat = check_flat_area(grid.geotransform, grid.z, grid.valid, out.vertices, out.triangles, world, z=lake_z)
    assert not len(flat.not_flat) and 0 < flat.area_covered <= flat.area_expected + flat.area_tolerance


@pytest.mark.parametrize("corners", [True, False])
def test_the_cells_in_triangles_are_those_every_edge_leaves_by_brute_force(corners, monkeypatch):
    # Slivers, triangles on cell centres and triangles reaching past the raster, in small batches.
    from types import SimpleNamespace

    from dem_simplifier.core.constraints import conform

    monkeypatch.setattr(conform, "MAX_CELLS_PER_BATCH", 64)
    rng = np.random.default_rng(7)
    shape = (23, 31)
    points = rng.integers(-40, 16 * 31 + 40, size=(400, 3, 2))
    points[::3] = points[::3] // 16 * 16
    points[1::5, 2] = points[1::5, 0] + 3 * (points[1::5, 1] - points[1::5, 0]) // 4 + 1  # near-collinear
    a, b, c = points[:, 0], points[:, 1], points[:, 2]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    points = np.where((area < 0)[:, None, None], points[:, ::-1], points)[area != 0]
    mesh = SimpleNamespace(
        vertices=np.arange(points.size // 2).reshape(-1, 3), cols=points[..., 0].ravel(), rows=points[..., 1].ravel()
    )
    pairs = set()
    for owner, cell in conform._cells_in_triangles(mesh, np.arange(len(points)), shape, corners):
        pairs.update(zip(owner.tolist(), cell.tolist()))
    rows, cols = np.divmod(np.arange(shape[0] * shape[1]), shape[1])
    x, y = 16 * cols, 16 * rows
    expected = set()
    for t, corner in enumerate(points):
        inside = np.ones(len(x), dtype=bool)
        for i in range(3):
            (ax, ay), (bx, by) = corner[i], corner[(i + 1) % 3]
            inside &= (bx - ax) * (y - ay) - (by - ay) * (x - ax) >= 0
            if not corners:
                inside &= (x != ax) | (y != ay)
        expected.update((t, int(k)) for k in np.flatnonzero(inside))
    assert pairs == expected and len(expected) > 1000
