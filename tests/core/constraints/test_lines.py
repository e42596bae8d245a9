"""The constraint graph: planar exactly, within the snap distance of the input, z as the rules say,
polygons rasterized at cell centres, and every refusal naming the feature.

The checks share nothing with core/constraints/lines.py: planarity is tested in Python integers on
every pair, covering with GEOS (OGR's geometry), cells inside polygons with GEOS at cell centres.
"""

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from osgeo import ogr

from dem_simplifier.core.constraints.lines import (
    BOUNDARY,
    FLAT,
    HARD,
    LATTICE,
    SNAP_DISTANCE,
    SOFT,
    Boundary,
    Breakline,
    Constraints,
    FlatArea,
    constraint_graph,
    dem_z_at,
)
from dem_simplifier.core.errors import InputError

ROWS, COLS = 12, 17
QUADRANT_SEGMENTS = 8


def terrain(rows=ROWS, cols=COLS, seed=0):
    rng = np.random.default_rng(seed)
    z = np.add.outer(np.arange(rows) * 0.7, np.arange(cols) * 0.3) + rng.normal(0, 0.5, (rows, cols))
    return z, np.ones((rows, cols), dtype=bool)


def line(feature_id, points, z=None, hard=True):
    points = np.asarray(points, dtype=np.float64)
    return Breakline(
        feature_id, points[:, 0], points[:, 1], None if z is None else np.asarray(z, dtype=np.float64), hard
    )


# ------------------------------------------------------------------------------------------------
# Independent checks


def orient(a, b, c):
    value = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return (value > 0) - (value < 0)


def strictly_inside_segment(p, q, point):
    if orient(p, q, point) != 0:
        return False
    return (point[0] - p[0]) * (q[0] - p[0]) + (point[1] - p[1]) * (q[1] - p[1]) > 0 and (point[0] - q[0]) * (
        p[0] - q[0]
    ) + (point[1] - q[1]) * (p[1] - q[1]) > 0


def assert_planar(graph):
    """Distinct points, no repeated segment, no point strictly inside a segment, no proper crossing:
    in Python integers, over every pair."""
    points = [(int(u), int(v)) for u, v in zip(graph.u, graph.v)]
    assert len(set(points)) == len(points), "repeated points"
    segments = [tuple(sorted((int(a), int(b)))) for a, b in graph.segments]
    assert all(a != b for a, b in segments), "a segment from a point to itself"
    assert len(set(segments)) == len(segments), "a segment twice"
    ends = [(points[a], points[b]) for a, b in segments]
    for p, q in ends:
        lo_u, hi_u = min(p[0], q[0]), max(p[0], q[0])
        lo_v, hi_v = min(p[1], q[1]), max(p[1], q[1])
        for point in points:
            if lo_u <= point[0] <= hi_u and lo_v <= point[1] <= hi_v:
                assert not strictly_inside_segment(p, q, point), f"point {point} inside segment {p}-{q}"
    for (p, q), (r, s) in itertools.combinations(ends, 2):
        crossing = orient(p, q, r) * orient(p, q, s) < 0 and orient(r, s, p) * orient(r, s, q) < 0
        assert not crossing, f"segments {p}-{q} and {r}-{s} cross"


def assert_planar_fast(graph):
    """The same checks as :func:`assert_planar`, vectorized over every pair in int64 (exact at
    these magnitudes), for graphs of thousands of segments."""
    points = np.column_stack([graph.u, graph.v]).astype(np.int64)
    assert len(np.unique(points, axis=0)) == len(points)
    a, b = points[graph.segments[:, 0]], points[graph.segments[:, 1]]
    assert len(np.unique(np.sort(graph.segments, axis=1), axis=0)) == len(graph.segments)

    def turn(p, q, r):
        return np.sign(
            (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])
        )

    for block in np.array_split(np.arange(len(a)), max(1, len(a) // 500)):
        p, q = a[block, None], b[block, None]
        crossing = (turn(p, q, a[None]) * turn(p, q, b[None]) < 0) & (
            turn(a[None], b[None], p) * turn(a[None], b[None], q) < 0
        )
        assert not crossing.any()
        r = points[None]
        on = (turn(p, q, r) == 0) & (((r - p) * (q - p)).sum(-1) > 0) & (((r - q) * (p - q)).sum(-1) > 0)
        assert not on.any()


def geometry_of_segments(graph, mask=None):
    lines = ogr.Geometry(ogr.wkbMultiLineString)
    for a, b in graph.segments if mask is None else graph.segments[mask]:
        piece = ogr.Geometry(ogr.wkbLineString)
        piece.AddPoint_2D(graph.u[a] / LATTICE, graph.v[a] / LATTICE)
        piece.AddPoint_2D(graph.u[b] / LATTICE, graph.v[b] / LATTICE)
        lines.AddGeometry(piece)
    return lines


def extent(rows=ROWS, cols=COLS):
    return ogr.CreateGeometryFromWkt(f"POLYGON ((0 0, {cols - 1} 0, {cols - 1} {rows - 1}, 0 {rows - 1}, 0 0))")


def linear_parts(geometry):
    """The lines of a GEOS result (a clip along the border also gives points), but those of
    denormal length GEOS makes of a line grazing the border."""
    lines = ogr.Geometry(ogr.wkbMultiLineString)
    parts = (
        [geometry]
        if geometry.GetGeometryCount() == 0
        else [geometry.GetGeometryRef(i) for i in range(geometry.GetGeometryCount())]
    )
    for part in parts:
        if ogr.GT_Flatten(part.GetGeometryType()) == ogr.wkbLineString and part.Length() > 1e-12:
            lines.AddGeometry(part)
        elif ogr.GT_Flatten(part.GetGeometryType()) in (ogr.wkbMultiLineString, ogr.wkbGeometryCollection):
            for i in range(part.GetGeometryCount()):
                piece = part.GetGeometryRef(i)
                if ogr.GT_Flatten(piece.GetGeometryType()) == ogr.wkbLineString and piece.Length() > 1e-12:
                    lines.AddGeometry(piece)
    return lines


def polygonal_parts(geometry):
    """The polygons of a GEOS result (a clip also gives lines along the border)."""
    polygons = ogr.Geometry(ogr.wkbMultiPolygon)
    parts = (
        [geometry]
        if geometry.GetGeometryCount() == 0 or ogr.GT_Flatten(geometry.GetGeometryType()) == ogr.wkbPolygon
        else [geometry.GetGeometryRef(i) for i in range(geometry.GetGeometryCount())]
    )
    for part in parts:
        if ogr.GT_Flatten(part.GetGeometryType()) == ogr.wkbPolygon and part.Area() > 0:
            polygons.AddGeometry(part)
    return polygons


def line_geometry(breakline):
    geometry = ogr.Geometry(ogr.wkbLineString)
    for c, r in zip(breakline.cols, breakline.rows):
        geometry.AddPoint_2D(float(c), float(r))
    return geometry


def in_one_lattice_pixel(piece):
    """Whether all of a line's vertices (so all of it) round to one lattice point."""
    return len({tuple(np.floor(np.asarray(point) * LATTICE + 0.5)) for point in piece.GetPoints()}) == 1


def assert_covers(graph, breaklines, rows=ROWS, cols=COLS):
    """Each line inside the extent lies within the snap distance of the graph's segments of its
    kind, and each graph segment within the snap distance of an input line.  A part inside the
    extent within one lattice pixel (a line leaving the extent just after entering it) snaps to a
    point, no segment: it is exempt, as a line that short in all is refused."""
    # GEOS buffers are polygons inside the true disc: grow them to hold it.
    slack = SNAP_DISTANCE / np.cos(np.pi / (4 * QUADRANT_SEGMENTS)) + 1e-9
    everything = ogr.Geometry(ogr.wkbMultiLineString)
    for breakline in breaklines:
        parts = linear_parts(line_geometry(breakline).Intersection(extent(rows, cols)))
        inside = ogr.Geometry(ogr.wkbMultiLineString)
        for piece in parts:
            if not in_one_lattice_pixel(piece):
                inside.AddGeometry(piece)
        kind = HARD if breakline.hard else SOFT
        near = geometry_of_segments(graph, (graph.kind & kind) > 0).Buffer(slack, QUADRANT_SEGMENTS)
        assert inside.Difference(near).IsEmpty(), f"breakline {breakline.feature_id} is not covered"
        everything.AddGeometry(line_geometry(breakline))
    assert geometry_of_segments(graph).Difference(everything.Buffer(slack, QUADRANT_SEGMENTS)).IsEmpty()


def bilinear(z, valid, col, row):
    c0, r0 = min(int(np.floor(col)), z.shape[1] - 2), min(int(np.floor(row)), z.shape[0] - 2)
    total = weight = 0.0
    for r, c in itertools.product((r0, r0 + 1), (c0, c0 + 1)):
        w = (1 - abs(col - c)) * (1 - abs(row - r))
        if valid[r, c] and w > 0:
            total, weight = total + w * z[r, c], weight + w
    return total / weight if weight > 0 else np.nan


# ------------------------------------------------------------------------------------------------
# Random breaklines


def coordinate(top):
    """Cell centres, cell edges, anywhere, and a little outside the extent."""
    return st.one_of(
        st.integers(0, top).map(float),
        st.integers(-1, top).map(lambda k: k + 0.5),
        st.floats(-1.5, top + 1.5, allow_nan=False),
        st.sampled_from([0.0, float(top)]),
    )


@st.composite
def breakline_sets(draw, rows=ROWS, cols=COLS):
    lines = []
    for feature_id in range(draw(st.integers(1, 7))):
        k = draw(st.integers(2, 4))
        points = [(draw(coordinate(cols - 1)), draw(coordinate(rows - 1))) for _ in range(k)]
        if lines and draw(st.booleans()):
            # Nearly parallel to, or overlapping, an earlier line.
            base = np.column_stack([lines[-1].cols, lines[-1].rows])
            shift = draw(st.sampled_from([0.0, 1e-3, 1 / 64, 0.03]))
            turn = draw(st.sampled_from([0.0, 1e-4, 1e-2]))
            points = base + shift + turn * (base - base.mean(axis=0))[:, ::-1]
        with_z = draw(st.booleans())
        z = [draw(st.floats(0, 10)) for _ in range(len(points))] if with_z else None
        lines.append(line(feature_id, points, z, hard=draw(st.booleans())))
    return lines


def inside_length(breakline, rows=ROWS, cols=COLS):
    return linear_parts(line_geometry(breakline).Intersection(extent(rows, cols))).Length()


def inside_somewhere(lines, rows=ROWS, cols=COLS):
    """Every line has a part inside the extent long enough to give two lattice points."""
    return all(inside_length(b, rows, cols) > np.sqrt(2) / LATTICE for b in lines)


@settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
    database=None,
    print_blob=True,
)
@given(breakline_sets())
# In the extent for a thousandth of a cell, out and back: the first part snaps to the point (0, 0).
@example([line(3, [(0.001, 0.001), (-0.499, 0.001), (0.001, 1.001)])])
def test_random_breaklines_make_a_planar_graph_within_the_snap_distance(lines):
    z, valid = terrain()
    try:
        graph = constraint_graph(Constraints(breaklines=tuple(lines)), z, valid, tolerance=1e9)
    except InputError as error:
        # Only a line too short inside the extent to give two lattice points is refused.
        assert "outside the DEM" in str(error) or "fewer than two distinct points" in str(error)
        feature_id = int(str(error).split()[1])
        assert inside_length(lines[feature_id]) <= np.sqrt(2) / LATTICE + 1e-9
        return
    assert_planar(graph)
    assert_covers(graph, lines)
    assert ((graph.kind & (HARD | SOFT)) > 0).all()
    assert graph.counted.all() and (graph.flat_cells == -1).all()


@settings(max_examples=40, deadline=None, derandomize=True, database=None, print_blob=True)
@given(breakline_sets())
def test_z_comes_from_the_lines_at_the_point(lines):
    """Every forced z is a value a line near the point gives there: a hard line with Z its
    interpolated Z (its vertex's Z where the vertex snaps to the point), one without Z the DEM's
    bilinear value; a point near no hard line is free; a snapped vertex of a hard line with Z,
    near no other line with Z nor another part of its own line, has that vertex's Z."""
    z, valid = terrain()
    lines = [b for b in lines if inside_somewhere([b])]
    if not lines:
        return
    graph = constraint_graph(Constraints(breaklines=tuple(lines)), z, valid, tolerance=1e9)
    slack = SNAP_DISTANCE + 1e-9
    geometries = [line_geometry(b) for b in lines]

    def near(col, row, distance):
        here = ogr.Geometry(ogr.wkbPoint)
        here.AddPoint_2D(col, row)
        return [b for b, g in zip(lines, geometries) if b.hard and g.Distance(here) <= distance]

    for point, (col, row) in enumerate(zip(graph.u / LATTICE, graph.v / LATTICE)):
        hard = near(col, row, slack)
        if not hard:
            assert np.isnan(graph.z[point])
        elif not np.isnan(graph.z[point]):  # NaN: the point lies on soft lines only
            candidates = [bilinear(z, valid, col, row)] if any(b.z is None for b in hard) else []
            candidates += [value for b in hard if b.z is not None for value in interpolated_zs(b, col, row, slack)]
            candidates += [
                value for b in hard if b.z is not None for value in vertex_zs(b, graph.u[point], graph.v[point])
            ]
            assert min(abs(graph.z[point] - c) for c in candidates) < 1e-9
    for b in lines:
        if not b.hard or b.z is None:
            continue
        for i, (c, r, value) in enumerate(zip(b.cols, b.rows, b.z)):
            if not (0 < c < COLS - 1 and 0 < r < ROWS - 1):
                continue  # a vertex on or off the border may be another line's point only
            at = np.flatnonzero((graph.u == np.floor(LATTICE * c + 0.5)) & (graph.v == np.floor(LATTICE * r + 0.5)))
            col, row = graph.u[at] / LATTICE, graph.v[at] / LATTICE
            if not len(at) or [o for o in near(col[0], row[0], 2 * slack) if o is not b and o.z is not None]:
                continue
            rest = [
                line(0, p)
                for p in (
                    np.column_stack([b.cols, b.rows])[: max(i - 1, 0) + 1],
                    np.column_stack([b.cols, b.rows])[i + 1 :],
                )
            ]
            here = ogr.Geometry(ogr.wkbPoint)
            here.AddPoint_2D(col[0], row[0])
            if all(len(p.cols) < 2 or line_geometry(p).Distance(here) > 2 * slack for p in rest):
                assert graph.z[at[0]] == pytest.approx(value, abs=1e-9)


def vertex_zs(breakline, u, v):
    """The Z of the line's vertices that snap to the lattice point ``(u, v)``."""
    snapped_u, snapped_v = np.floor(LATTICE * breakline.cols + 0.5), np.floor(LATTICE * breakline.rows + 0.5)
    return list(breakline.z[(snapped_u == u) & (snapped_v == v)])


def interpolated_zs(breakline, col, row, distance):
    """The Z of the line, linear along each of its segments, at the point's projection on every
    segment within ``distance`` of the point."""
    values = []
    for i in range(len(breakline.cols) - 1):
        a = np.array([breakline.cols[i], breakline.rows[i]])
        b = np.array([breakline.cols[i + 1], breakline.rows[i + 1]])
        d = b - a
        if not d.any():
            continue
        t = float(np.clip(np.dot([col, row] - a, d) / np.dot(d, d), 0, 1))
        if np.hypot(*(a + t * d - [col, row])) <= distance:
            values.append(breakline.z[i] + t * (breakline.z[i + 1] - breakline.z[i]))
    return values


def test_crossing_lines_share_a_vertex_with_interpolated_z():
    z, valid = terrain()
    first = line(1, [(0, 0), (16, 11)], z=[0.0, 16.0])
    second = line(2, [(0, 11), (16, 0)], z=[4.0, 12.0])
    graph = constraint_graph(Constraints(breaklines=(first, second)), z, valid, tolerance=1.0)
    assert_planar(graph)
    assert len(graph.u) == 5 and len(graph.segments) == 4
    centre = np.flatnonzero((graph.u == 128) & (graph.v == 88))
    assert len(centre) == 1 and graph.z[centre[0]] == pytest.approx(8.0)
    assert set(graph.feature) == {1, 2}
    assert not graph.z_from_dem.any()


def test_a_line_through_cell_centres_and_one_along_cell_edges_keep_their_places():
    z, valid = terrain()
    centres = line(7, [(1, 2), (9, 2)], hard=False)
    edges = line(8, [(3.5, 0), (3.5, 11)])
    graph = constraint_graph(Constraints(breaklines=(centres, edges)), z, valid, tolerance=1.0)
    assert_planar(graph)
    # The crossing (3.5, 2) is a lattice point: nothing moves.
    assert {(int(u), int(v)) for u, v in zip(graph.u, graph.v)} == {(16, 32), (144, 32), (56, 0), (56, 176), (56, 32)}
    on_edge = graph.u == 56
    assert np.allclose(graph.z[on_edge], [bilinear(z, valid, 3.5, v / 16) for v in graph.v[on_edge]])
    assert np.isnan(graph.z[~on_edge]).all()
    assert graph.z_from_dem[graph.feature == 8].all() and not graph.z_from_dem[graph.feature == 7].any()


def test_overlapping_lines_merge_their_kinds_and_keep_the_first_feature():
    z, valid = terrain()
    soft = line(3, [(0, 5), (10, 5)], hard=False)
    hard = line(4, [(5, 5), (15, 5)], z=[1.0, 2.0])
    graph = constraint_graph(Constraints(breaklines=(soft, hard)), z, valid, tolerance=1.0)
    assert_planar(graph)
    order = np.argsort(graph.u)
    assert list(graph.u[order]) == [0, 80, 160, 240]
    shared = np.flatnonzero(graph.kind == (SOFT | HARD))
    assert len(shared) == 1 and graph.feature[shared[0]] == 3
    assert graph.z[order].tolist()[1:] == pytest.approx([1.0, 1.5, 2.0])


def test_lines_are_clipped_to_the_extent_of_cell_centres():
    z, valid = terrain()
    graph = constraint_graph(Constraints(breaklines=(line(1, [(-4, 3), (30, 3)]),)), z, valid, tolerance=1.0)
    assert sorted(graph.u.tolist()) == [0, LATTICE * (COLS - 1)]
    assert (graph.v == 48).all()


def test_hundreds_of_crossing_segments_make_a_planar_graph():
    """A stress case for the bucket search and the cleaning: 250 random segments cut into some
    8 000 pieces, some through cell centres, along cell edges, and nearly parallel; checked on
    every pair."""
    rng = np.random.default_rng(5)
    rows = cols = 60
    z, valid = terrain(rows, cols)
    ends = rng.uniform(-1, cols, (250, 4))
    ends[:40] = np.round(ends[:40])
    ends[40:80] = np.floor(ends[40:80]) + 0.5
    ends[80:120] = ends[120:160] + rng.normal(0, 1e-3, (40, 4))
    lines = tuple(line(i, e.reshape(2, 2), hard=bool(i % 2)) for i, e in enumerate(ends))
    lines = tuple(b for b in lines if inside_somewhere([b], rows, cols))
    graph = constraint_graph(Constraints(breaklines=lines), z, valid, tolerance=1.0)
    assert len(graph.segments) > 6_000
    assert_planar_fast(graph)


# ------------------------------------------------------------------------------------------------
# dem_z_at


def test_dem_z_at_is_bilinear_over_valid_neighbours():
    z, valid = terrain()
    valid[3, 4] = False
    cols, rows = np.array([4.25, 4.0, 2.5, 16.0, 0.0]), np.array([3.5, 3.0, 7.75, 11.0, 0.0])
    got = dem_z_at(z, valid, cols, rows)
    want = [bilinear(z, valid, c, r) for c, r in zip(cols, rows)]
    assert np.allclose(got[[0, 2, 3, 4]], np.array(want)[[0, 2, 3, 4]])
    assert np.isnan(got[1])  # on an invalid cell centre: no valid neighbour with weight


# ------------------------------------------------------------------------------------------------
# Refusals


def refused(match, constraints, tolerance=1.0, z=None, valid=None):
    base_z, base_valid = terrain()
    with pytest.raises(InputError, match=match):
        constraint_graph(constraints, base_z if z is None else z, base_valid if valid is None else valid, tolerance)


def test_a_line_shorter_than_a_lattice_step_is_refused():
    refused(
        "breakline 12 has fewer than two distinct points", Constraints(breaklines=(line(12, [(3, 3), (3.01, 3.01)]),))
    )


def test_a_line_entirely_outside_the_dem_is_refused():
    refused("breakline 5 lies entirely outside the DEM", Constraints(breaklines=(line(5, [(-3, -1), (-1, 30)]),)))


def test_hard_lines_whose_z_disagree_where_they_cross_are_refused():
    first = line(21, [(0, 0), (16, 11)], z=[0.0, 0.0])
    second = line(22, [(0, 11), (16, 0)], z=[5.0, 5.0])
    refused(
        r"breakline 21 and breakline 22 force z 0 and 5 at column 8, row 5.5", Constraints(breaklines=(first, second))
    )
    # Within ε they agree.
    z, valid = terrain()
    graph = constraint_graph(Constraints(breaklines=(first, second)), z, valid, tolerance=5.0)
    assert graph.z[(graph.u == 128) & (graph.v == 88)] == pytest.approx(0.0)


def test_a_feature_forcing_two_z_at_one_point_is_refused_as_itself_not_as_two_features():
    # A line doubling back along itself and one crossing itself; a lake's parts touching at a
    # corner; a breakline and a flat area of the same id (ids are per layer) are two features.
    back = line(1, [(0, 2), (8, 2), (4, 2)], z=[0.0, 10.0, 0.0])
    refused(r"^breakline 1 passes column 4, row 2 twice, with z 0 and 5 there", Constraints(breaklines=(back,)))
    bow_tie = line(2, [(0, 0), (8, 8), (8, 0), (0, 8)], z=[0.0, 0.0, 10.0, 10.0])
    refused(r"^breakline 2 passes column 4, row 4 twice, with z 0 and 10", Constraints(breaklines=(bow_tie,)))
    west = FlatArea(3, (ring([(1, 1), (5, 1), (5, 6), (1, 6)]),), 2.0)
    corner = FlatArea(3, (ring([(5, 6), (9, 6), (9, 9), (5, 9)]),), 2.5)
    parts = Constraints(flat_areas=(west, corner))
    refused(r"^flat area 3 has parts meeting at column 5, row 6 with z 2 and 2.5", parts, tolerance=0.1)
    road = line(3, [(0, 2), (8, 2)], z=[10.0, 10.0])
    refused(r"^flat area 3 and breakline 3 force z 2 and 10", Constraints(breaklines=(road,), flat_areas=(west,)))


def test_a_line_without_finite_z_is_refused():
    refused(
        "breakline 2 needs a finite Z at every vertex",
        Constraints(breaklines=(line(2, [(0, 0), (5, 5)], z=[1.0, np.nan]),)),
    )


# ------------------------------------------------------------------------------------------------
# Flat areas and the boundary


def ring(points):
    points = np.asarray(points, dtype=np.float64)
    return (points[:, 0], points[:, 1])


def polygon_geometry(rings):
    polygon = ogr.Geometry(ogr.wkbPolygon)
    for cols, rows in rings:
        loop = ogr.Geometry(ogr.wkbLinearRing)
        for c, r in [*zip(cols, rows), (cols[0], rows[0])]:
            loop.AddPoint_2D(float(c), float(r))
        polygon.AddGeometry(loop)
    return polygon


def cells_near_outline(rings, rows=ROWS, cols=COLS, distance=SNAP_DISTANCE):
    """Cells whose centres are within ``distance`` (the snap distance) of the polygon's outline:
    snapping may put them on either side."""
    outline = polygon_geometry(rings).Boundary()
    cells = np.zeros((rows, cols), dtype=bool)
    for r, c in itertools.product(range(rows), range(cols)):
        centre = ogr.Geometry(ogr.wkbPoint)
        centre.AddPoint_2D(c, r)
        cells[r, c] = outline.Distance(centre) <= distance + 1e-9
    return cells


def shore_cells(graph):
    """``(held, near)``: the cells whose centres are inside or on the graph's shores (even-odd,
    exact), and those whose centres lie within sqrt(1/2) lattice units of a shore segment (exact,
    squared distances in integers)."""
    shore = graph.segments[(graph.kind & FLAT) != 0]
    a = np.column_stack([graph.u[shore[:, 0]], graph.v[shore[:, 0]]]).tolist()
    b = np.column_stack([graph.u[shore[:, 1]], graph.v[shore[:, 1]]]).tolist()
    rows, cols = graph.flat_cells.shape
    held, near = np.zeros((rows, cols), dtype=bool), np.zeros((rows, cols), dtype=bool)
    for r, c in itertools.product(range(rows), range(cols)):
        px, py = LATTICE * c, LATTICE * r
        crossings = 0
        for (ax, ay), (bx, by) in zip(a, b):
            dx, dy = bx - ax, by - ay
            cross, along, length2 = dx * (py - ay) - dy * (px - ax), dx * (px - ax) + dy * (py - ay), dx * dx + dy * dy
            if 0 <= along <= length2:
                near[r, c] |= 2 * cross * cross <= length2
                held[r, c] |= cross == 0
            if (ay <= py) != (by <= py) and (cross > 0) == (by > ay):
                crossings += 1
        held[r, c] |= crossings % 2 == 1
    return held, near


def cells_touching(rings, rows=ROWS, cols=COLS):
    """Cells whose centres are inside the polygon or on its outline, by GEOS."""
    polygon = polygon_geometry(rings)
    cells = np.zeros((rows, cols), dtype=bool)
    for r, c in itertools.product(range(rows), range(cols)):
        centre = ogr.Geometry(ogr.wkbPoint)
        centre.AddPoint_2D(c, r)
        cells[r, c] = polygon.Intersects(centre)
    return cells


def test_a_lake_between_cell_edges_is_flat_at_its_lowest_cell():
    z, valid = terrain()
    valid[3, 3] = False
    z[3, 3] = -100.0  # nodata: not the lake's z
    lake = FlatArea(9, (ring([(2.5, 1.5), (6.5, 1.5), (6.5, 5.5), (2.5, 5.5)]),), None)
    graph = constraint_graph(Constraints(flat_areas=(lake,)), z, valid, tolerance=1.0)
    assert_planar(graph)
    inside = np.zeros_like(valid)
    inside[2:6, 3:7] = True
    assert np.array_equal(graph.flat_cells >= 0, inside)
    assert graph.flat_z[0] == z[inside & valid].min()
    assert np.array_equal(graph.counted, valid & ~inside)
    assert (graph.kind == FLAT).all() and (graph.feature == 9).all() and len(graph.segments) == 4
    assert (graph.z == graph.flat_z[0]).all()
    assert not graph.z_from_dem.any()


def test_a_line_through_a_lake_takes_its_z_inside_and_at_the_shore():
    z, valid = terrain()
    lake = FlatArea(1, (ring([(2.5, 1.5), (6.5, 1.5), (6.5, 5.5), (2.5, 5.5)]),), 3.0)
    road = line(2, [(0, 3), (10, 3.25)])  # hard, z from the DEM
    graph = constraint_graph(Constraints(breaklines=(road,), flat_areas=(lake,)), z, valid, tolerance=1.0)
    assert_planar(graph)
    cols = graph.u / LATTICE
    in_lake = (cols >= 2.5) & (cols <= 6.5) & (graph.v >= 24) & (graph.v <= 88)
    assert in_lake.sum() >= 2 and (graph.z[in_lake] == 3.0).all()
    outside = ~in_lake
    assert np.allclose(
        graph.z[outside], [bilinear(z, valid, c, v / LATTICE) for c, v in zip(cols[outside], graph.v[outside])]
    )
    # No point later put on the road inside the lake takes the DEM's z.
    middle_col = (graph.u[graph.segments].sum(axis=1) / 2) / LATTICE
    road_in_lake = (graph.kind & HARD > 0) & (middle_col > 2.5) & (middle_col < 6.5)
    assert road_in_lake.any() and not graph.z_from_dem[road_in_lake].any()
    assert graph.z_from_dem[(graph.kind & HARD > 0) & (middle_col < 2.5)].all()


def test_a_lake_over_the_border_is_closed_along_it():
    z, valid = terrain()
    lake = FlatArea(4, (ring([(-3, -2), (5, -2), (5, 4), (-3, 4)]),), 0.0)
    graph = constraint_graph(Constraints(flat_areas=(lake,)), z, valid, tolerance=1.0)
    assert_planar(graph)
    points = {(int(u), int(v)) for u, v in zip(graph.u, graph.v)}
    assert points == {(0, 0), (80, 0), (80, 64), (0, 64)}
    inside = np.zeros_like(valid)
    inside[:5, :6] = True
    assert np.array_equal(graph.flat_cells == 0, inside)


def test_a_boundary_with_a_hole_counts_the_cells_inside_and_on_it():
    z, valid = terrain()
    outer = [(1, 1), (15, 1), (15, 10), (1, 10)]
    hole = [(4, 3), (8, 3), (8, 7), (4, 7)]
    part = Boundary(3, (ring(outer), ring(hole)))
    graph = constraint_graph(Constraints(boundary=(part,)), z, valid, tolerance=1.0)
    assert_planar(graph)
    want = cells_touching([ring(outer)]) & ~(cells_touching([ring(hole)]) & ~on_outline(hole))
    assert on_outline(hole).sum() == 16
    assert np.array_equal(graph.counted, valid & want)
    assert (graph.kind == BOUNDARY).all() and np.isnan(graph.z).all()


def on_outline(points):
    polygon = polygon_geometry([ring(points)])
    outline = polygon.Boundary()
    cells = np.zeros((ROWS, COLS), dtype=bool)
    for r, c in itertools.product(range(ROWS), range(COLS)):
        centre = ogr.Geometry(ogr.wkbPoint)
        centre.AddPoint_2D(c, r)
        cells[r, c] = outline.Intersects(centre)
    return cells


@st.composite
def star_polygons(draw):
    """Simple polygons on the lattice: vertices at sorted angles around a centre, maybe a hole
    (a smaller star around the same centre), sometimes over the border."""
    centre = (draw(st.integers(0, COLS - 1)), draw(st.integers(0, ROWS - 1)))
    k = draw(st.integers(3, 9))
    angles = np.sort(draw(st.lists(st.floats(0, 2 * np.pi, exclude_max=True), min_size=k, max_size=k, unique=True)))
    if np.diff(np.r_[angles, angles[0] + 2 * np.pi]).max() >= np.pi:
        angles = np.linspace(0, 2 * np.pi, k, endpoint=False) + angles[0]
    radii = np.array(draw(st.lists(st.floats(2.0, 9.0), min_size=k, max_size=k)))
    outer = np.column_stack([centre[0] + radii * np.cos(angles), centre[1] + radii * np.sin(angles)])
    rings = [np.round(outer * LATTICE) / LATTICE]
    if draw(st.booleans()):
        inner = np.column_stack([centre[0] + 0.6 * np.cos(angles), centre[1] + 0.6 * np.sin(angles)])
        rings.append(np.round(inner * LATTICE) / LATTICE)
    return tuple(ring(r) for r in rings)


def polygon_is_usable(rings):
    polygon = polygon_geometry(rings)
    return polygon.IsValid() and polygon.Intersection(extent()).Area() > 0


@settings(max_examples=80, deadline=None, derandomize=True, database=None, print_blob=True)
@given(star_polygons(), st.integers(0, 3))
# A sliver at the corner (16, 11), under half a lattice step wide at row 11: it snaps to a segment.
@example((ring([(18, 11), (15.9375, 13), (16, 9)]),), 0)
def test_random_lakes_are_rasterized_at_cell_centres_and_flat(rings, seed):
    if not polygon_is_usable(rings):
        return
    z, valid = terrain(seed=seed)
    lake = FlatArea(1, rings, None)
    crossing = line(2, [(0, 0), (COLS - 1, ROWS - 1)], hard=False)
    try:
        graph = constraint_graph(Constraints(breaklines=(crossing,), flat_areas=(lake,)), z, valid, tolerance=1.0)
    except InputError as error:
        # Snapping may take the outline off the last centres, within the snap distance.
        assert "holds no valid DEM cell centre" in str(error)
        assert not (cells_touching(rings) & ~cells_near_outline(rings)).any()
        return
    assert_planar(graph)
    # The graph's lake holds the cells inside or on its shore, and those within a cut's rounding
    # of it; snapped, its shore lies within the snap distance of the polygon's outline.
    held, near = shore_cells(graph)
    assert np.array_equal(graph.flat_cells == 0, held | near)
    assert graph.flat_z[0] == z[held].min()
    cells, unsure = cells_touching(rings), cells_near_outline(rings, distance=2 * SNAP_DISTANCE)
    assert np.array_equal((graph.flat_cells == 0)[~unsure], cells[~unsure])
    assert np.array_equal(graph.counted, graph.flat_cells < 0)
    shore = (graph.kind & FLAT) > 0
    on_shore = np.unique(graph.segments[shore])
    assert (graph.z[on_shore] == graph.flat_z[0]).all()
    # The shore is the polygon's outline inside the extent and the border inside the polygon.
    outline = polygonal_parts(polygon_geometry(rings).Intersection(extent())).Boundary()
    slack = SNAP_DISTANCE / np.cos(np.pi / (4 * QUADRANT_SEGMENTS)) + 1e-9
    assert (
        linear_parts(outline).Difference(geometry_of_segments(graph, shore).Buffer(slack, QUADRANT_SEGMENTS)).IsEmpty()
    )
    # (A ring may also run along the border with the lake outside the extent: a shore there too.)
    shores = linear_parts(outline)
    for cols, rows in rings:
        shores.AddGeometry(line_geometry(line(0, np.column_stack([np.r_[cols, cols[:1]], np.r_[rows, rows[:1]]]))))
    assert geometry_of_segments(graph, shore).Difference(shores.Buffer(slack, QUADRANT_SEGMENTS)).IsEmpty()
    # Points strictly inside the lake (on the soft line) are at the lake's z too.
    polygon = polygon_geometry(rings)
    for point in range(len(graph.u)):
        here = ogr.Geometry(ogr.wkbPoint)
        here.AddPoint_2D(graph.u[point] / LATTICE, graph.v[point] / LATTICE)
        if polygon.Contains(here):
            assert graph.z[point] == graph.flat_z[0]


@settings(max_examples=60, deadline=None, derandomize=True, database=None, print_blob=True)
@given(star_polygons())
# Around the corner (16, 11): down the right side from row 9 to 8, the polygon outside the extent.
@example((ring([(18, 11), (17.0625, 12.6875), (15.1875, 12.8125), (16, 9), (16, 8)]),))
# Across the left side at row 3 + 1/32, half a lattice step: the cut there rounds one way only.
@example((ring([(-1, 3), (1, 3.0625), (1, 8), (-1, 8)]),))
def test_random_boundaries_count_the_cells_inside_them(rings):
    if not polygon_is_usable(rings):
        return
    z, valid = terrain()
    valid[:, :3] = False
    cells = cells_touching(rings)
    constraints = Constraints(boundary=(Boundary(6, rings),))
    if not (cells & valid).any():
        refused("boundary feature 6 covers no valid DEM cell", constraints, valid=valid)
        return
    try:
        graph = constraint_graph(constraints, z, valid, tolerance=1.0)
    except InputError as error:
        # Snapping took the outline off the last valid centres, within the snap distance.
        assert "covers no valid DEM cell" in str(error) and not (cells & valid & ~cells_near_outline(rings)).any()
        return
    assert_planar(graph)
    unsure = cells_near_outline(rings)
    assert np.array_equal(graph.counted[~unsure], (cells & valid)[~unsure])
    assert not (graph.counted & ~valid).any()
    assert (graph.kind == BOUNDARY).all()


def test_lakes_sharing_a_shore_are_refused_and_lakes_touching_at_a_corner_kept():
    z, valid = terrain()
    west = FlatArea(1, (ring([(1, 1), (5, 1), (5, 6), (1, 6)]),), 2.0)
    east = FlatArea(2, (ring([(5, 1), (9, 1), (9, 6), (5, 6)]),), 2.0)
    refused("flat areas (1 and 2|2 and 1) share a stretch of outline", Constraints(flat_areas=(west, east)))
    corner = FlatArea(3, (ring([(5, 6), (9, 6), (9, 9), (5, 9)]),), 2.5)
    graph = constraint_graph(Constraints(flat_areas=(west, corner)), z, valid, tolerance=1.0)
    assert_planar(graph)
    refused("flat area 1 and flat area 3 force z 2 and 2.5", Constraints(flat_areas=(west, corner)), tolerance=0.1)


def test_overlapping_flat_areas_are_refused():
    first = FlatArea(10, (ring([(1, 1), (5, 1), (5, 6), (1, 6)]),), 2.0)
    second = FlatArea(11, (ring([(4.2, 2), (9, 2), (9, 3), (4.2, 3)]),), 2.0)
    inner = FlatArea(12, (ring([(2, 2), (3, 2), (3, 3)]),), 2.0)
    twice = FlatArea(13, first.rings, 2.0)
    tiny = FlatArea(14, (ring([(1.1, 1.1), (1.2, 1.1), (1.2, 1.3)]),), 2.0)
    for other in (second, inner, twice, tiny):
        refused(
            f"flat areas (10 and {other.feature_id}|{other.feature_id} and 10) overlap",
            Constraints(flat_areas=(first, other)),
        )


def test_self_crossing_rings_are_refused():
    bow_tie = ring([(1, 1), (6, 6), (6, 1), (1, 6)])
    refused(
        "flat area 3 crosses itself near column 3.5, row 3.5", Constraints(flat_areas=(FlatArea(3, (bow_tie,), 1.0),))
    )
    refused("boundary feature 4 crosses itself", Constraints(boundary=(Boundary(4, (bow_tie,)),)))
    outer = ring([(1, 1), (8, 1), (8, 8), (1, 8)])
    hole_across = ring([(5, 3), (10, 3), (10, 5), (5, 5)])
    refused("boundary feature 5 crosses itself", Constraints(boundary=(Boundary(5, (outer, hole_across)),)))
    # Rings touching at a point (a hole touching its exterior) are a valid polygon.
    touching_hole = ring([(1, 1), (3, 3), (3, 5)])
    z, valid = terrain()
    constraint_graph(Constraints(boundary=(Boundary(5, (outer, touching_hole)),)), z, valid, 1.0)


def test_polygon_refusals_name_the_feature():
    _, valid = terrain()
    outside = FlatArea(7, (ring([(-9, -9), (-5, -9), (-5, -5)]),), 1.0)
    refused("flat area 7 lies entirely outside the DEM", Constraints(flat_areas=(outside,)))
    flat_line = FlatArea(8, (ring([(1, 1), (4, 1), (4.01, 1.0)]),), 1.0)
    refused("flat area 8 has a ring with fewer than three distinct points", Constraints(flat_areas=(flat_line,)))
    no_data = valid.copy()
    no_data[:6, :6] = False
    dry = FlatArea(9, (ring([(1, 1), (4, 1), (4, 4), (1, 4)]),), None)
    refused("flat area 9 has no z and holds no valid DEM cell centre", Constraints(flat_areas=(dry,)), valid=no_data)
    refused(
        "boundary feature 2 covers no valid DEM cell", Constraints(boundary=(Boundary(2, dry.rings),)), valid=no_data
    )
    road = line(3, [(0, 2), (8, 2)], z=[10.0, 10.0])
    lake = FlatArea(4, (ring([(2, 1), (5, 1), (5, 5), (2, 5)]),), 1.0)
    refused("flat area 4 and breakline 3 force z", Constraints(breaklines=(road,), flat_areas=(lake,)))
    inside_road = line(5, [(3, 2), (4, 3)], z=[10.0, 10.0])
    refused("flat area 4 and breakline 5 force z", Constraints(breaklines=(inside_road,), flat_areas=(lake,)))


def test_no_constraints_make_an_empty_graph_that_counts_every_valid_cell():
    z, valid = terrain()
    valid[2, 3] = False
    graph = constraint_graph(Constraints(), z, valid, tolerance=1.0)
    assert not Constraints() and len(graph.u) == 0 and graph.segments.shape == (0, 2)
    assert np.array_equal(graph.counted, valid) and (graph.flat_cells == -1).all()
