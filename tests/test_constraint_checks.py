"""The independent constraint checks (tests/constraint_checks.py) on hand-made TINs: each property
holds on a TIN made to honour it and fails on one made to violate it, at the snap distance's
edge included."""

import numpy as np
import pytest
from constraint_checks import (
    SNAP,
    area_within,
    check_boundary,
    check_breaklines,
    check_flat_area,
    counted_cells,
    counted_error,
    lake_z,
    lake_z_choices,
    length_inside,
    off_dem_line_vertices,
)

# Oblong 2 x 4 cells: the checks work in cells, whatever the world's units.
GT = (1000.0, 2.0, 0.0, 500.0, 0.0, -4.0)
SHAPE = (7, 7)


def world(points):
    """World ``(x, y[, z])`` of grid ``(col, row[, z])`` points."""
    points = np.asarray(points, dtype=np.float64)
    out = points.copy()
    out[:, 0] = GT[0] + (points[:, 0] + 0.5) * GT[1]
    out[:, 1] = GT[3] + (points[:, 1] + 0.5) * GT[5]
    return out


def lattice_tin(z=lambda c, r: c + r, diagonal="main", keep=None, shape=SHAPE):
    """A TIN with a vertex at every cell centre, each square cut by its ``main`` (down-right) or
    ``anti`` diagonal; ``keep(c, r)`` picks the squares (by their top-left corner) to triangulate."""
    rows, cols = shape
    r, c = np.mgrid[0:rows, 0:cols]
    vertices = world(np.column_stack((c.ravel(), r.ravel(), z(c.ravel(), r.ravel()))))
    triangles = []
    for row in range(rows - 1):
        for col in range(cols - 1):
            if keep is not None and not keep(col, row):
                continue
            a, b, c_, d = row * cols + col, row * cols + col + 1, (row + 1) * cols + col + 1, (row + 1) * cols + col
            triangles += [[a, b, c_], [a, c_, d]] if diagonal == "main" else [[a, b, d], [b, c_, d]]
    return vertices, np.array(triangles)


def dem(shape=SHAPE):
    r, c = np.mgrid[0 : shape[0], 0 : shape[1]]
    return (c + r).astype(np.float64), np.ones(shape, dtype=bool)


def square(c0, r0, c1, r1):
    return world([[c0, r0], [c1, r0], [c1, r1], [c0, r1]])


# --------------------------------------------------------------------------------------------------
# Breaklines


def test_lines_along_tin_edges_are_honoured():
    vertices, triangles = lattice_tin()
    lines = [world([[0, 3], [6, 3]]), world([[0, 0], [6, 6]]), world([[3, 0], [3, 2], [3, 6]])]
    report = check_breaklines(GT, SHAPE, vertices, triangles, lines)
    assert report.uncovered == [] and report.crossings == []
    assert report.checked_segments == 4


def test_a_line_across_the_diagonals_is_uncovered_and_crossed_by_each():
    vertices, triangles = lattice_tin(diagonal="main")
    report = check_breaklines(GT, SHAPE, vertices, triangles, [world([[0, 6], [6, 0]])])
    assert [(k, s) for k, s, _, _ in report.uncovered] == [(0, 0)]
    # The line passes through lattice vertices; the six main diagonals whose middles it meets
    # cross it, nothing else does.
    assert len(report.crossing_edges) == 6
    for i, j in report.crossing_edges:
        (ci, ri), (cj, rj) = divmod(i, 7)[::-1], divmod(j, 7)[::-1]
        assert (cj - ci, rj - ri) == (1, 1) and ci + ri == 5


@pytest.mark.parametrize(
    "offset, honoured",
    [(0.06, True), (SNAP, True), (-SNAP, True), (0.0626, False), (0.07, False), (-0.07, False)],
)
def test_the_snap_distance_is_the_limit_exactly(offset, honoured):
    vertices, triangles = lattice_tin()
    report = check_breaklines(GT, SHAPE, vertices, triangles, [world([[0, 3 + offset], [6, 3 + offset]])])
    assert (report.uncovered == []) == honoured
    # Beyond the snap distance the vertical edges from row 3 cross it: their ends are on both sides.
    assert (report.crossings == []) == honoured


def test_lines_are_clipped_to_the_extent_of_cell_centres():
    vertices, triangles = lattice_tin()
    across = check_breaklines(GT, SHAPE, vertices, triangles, [world([[-3, 3], [9, 3]])])
    assert across.uncovered == [] and across.crossings == [] and across.checked_segments == 1
    outside = check_breaklines(GT, SHAPE, vertices, triangles, [world([[-3, -1], [9, -1]])])
    assert outside.checked_segments == 0


def test_where_a_line_leaves_the_extent_its_chain_may_run_on_past_the_cut():
    """A line 0.01 cells either side of column 0 leaves the extent at row 2.5, between vertices:
    the chain up column 0 to row 3 (past the cut, within the snap distance of the line) covers
    it; one that stops at row 2 does not."""
    line = [world([[0.01, 0], [-0.01, 5]])]
    assert check_breaklines(GT, SHAPE, *lattice_tin(), line).uncovered == []
    short = check_breaklines(GT, SHAPE, *lattice_tin(keep=lambda c, r: r < 2), line)
    assert len(short.uncovered) == 1


def test_coverage_is_asked_only_within_the_given_polygons():
    vertices, triangles = lattice_tin(keep=lambda c, r: c < 3)
    line = [world([[0, 3], [6, 3]])]
    assert check_breaklines(GT, SHAPE, vertices, triangles, line).uncovered != []
    report = check_breaklines(GT, SHAPE, vertices, triangles, line, within=[[square(-1, -1, 3, 7)]])
    assert report.uncovered == [] and report.checked_segments == 1


def test_a_chain_must_join_the_ends():
    """Edges near the segment that do not join its two ends are no cover: a gap in the middle."""
    vertices, triangles = lattice_tin(keep=lambda c, r: c != 3)
    report = check_breaklines(GT, SHAPE, vertices, triangles, [world([[0, 3], [6, 3]])])
    assert len(report.uncovered) == 1 and report.crossings == []


def test_a_vertex_off_the_line_bends_the_chain_away():
    vertices, triangles = lattice_tin()
    moved = vertices.copy()
    moved[3 * 7 + 3, 1] += 0.1 * GT[5]  # (3, 3) to (3, 3.1): 0.1 cell off the line
    report = check_breaklines(GT, SHAPE, moved, triangles, [world([[0, 3], [6, 3]])])
    assert len(report.uncovered) == 1


def test_a_ring_closes_on_its_first_vertex():
    vertices, triangles = lattice_tin()
    ring = world([[5, 1], [5, 5], [1, 5]])  # its closing side runs across the main diagonals
    assert check_breaklines(GT, SHAPE, vertices, triangles, [ring]).crossings == []
    closed = check_breaklines(GT, SHAPE, vertices, triangles, [ring], closed=True)
    assert {s for _, s, _, _ in closed.uncovered} == {2}
    assert closed.crossings and {s for _, s, _, _ in closed.crossings} == {2}


def test_a_hard_line_without_z_takes_the_dem_along_its_chain():
    z = 0.1 * np.mgrid[0:3, 0:4][1] ** 2.0  # bilinear between centres: not the plane through them
    valid = np.ones(z.shape, dtype=bool)
    # The line along row 1 is the chain 5-4-6; vertex 7 is free, 1/32 cell beside it, in a sliver
    # between the chain and the bottom half.
    grid = np.array([[0, 0], [3, 0], [3, 2], [0, 2], [1.5, 1], [0, 1], [3, 1], [0.75, 1 + 1 / 32]])
    triangles = np.array([[0, 1, 4], [0, 4, 5], [1, 6, 4], [5, 4, 7], [5, 7, 3], [7, 4, 3], [4, 2, 3], [4, 6, 2]])
    bilinear = np.interp(grid[:, 0], np.arange(4), z[0])  # z varies along columns only
    vertices = world(np.column_stack((grid, bilinear)))
    line = world([[0, 1], [3, 1]])
    assert check_breaklines(GT, z.shape, vertices, triangles, [line]).chains[0][2].tolist() == [5, 4, 6]
    assert off_dem_line_vertices(GT, z, valid, vertices, triangles, line)[0].size == 0
    raised = vertices.copy()
    raised[4, 2] += 0.5  # within ε, maybe, but not the DEM's z along the line
    ids, held, expected = off_dem_line_vertices(GT, z, valid, raised, triangles, line)
    assert ids.tolist() == [4] and held[0] == pytest.approx(0.75) and expected[0] == pytest.approx(0.25)
    # A free vertex within the snap distance of the line is not on its chain: any z.
    free = vertices.copy()
    free[7, 2] += 0.5
    assert off_dem_line_vertices(GT, z, valid, free, triangles, line)[0].size == 0
    # Vertices off the line are not its: no chain covers that line (check_breaklines says so).
    assert off_dem_line_vertices(GT, z, valid, raised, triangles, world([[0, 1.2], [3, 1.2]]))[0].size == 0
    # Moved by the snap, a vertex may hold the DEM's z up to the snap distance away: the relief
    # around it (0.8) times 1/16.
    for off, found in ((0.04, False), (0.06, True)):
        nearly = vertices.copy()
        nearly[4, 2] += off
        assert (off_dem_line_vertices(GT, z, valid, nearly, triangles, line)[0].size > 0) == found
    valid[1, 1] = False
    assert off_dem_line_vertices(GT, z, valid, raised, triangles, line)[0].size == 0


def test_the_chain_is_the_one_along_the_line_not_a_detour_beside_it():
    """Of the chains within the snap distance, the check takes the shortest: a vertex off the
    line by less than the snap, joined to its neighbours on the line, is a detour."""
    vertices, triangles = lattice_tin()
    moved = vertices.copy()
    moved[3 * 7 + 3, 1] += (1 / 32) * GT[5]  # (3, 3) to (3, 3 + 1/32): still near the line
    (chain,) = check_breaklines(GT, SHAPE, moved, triangles, [world([[0, 3], [6, 3]])]).chains
    assert chain[2].tolist() == [3 * 7 + c for c in range(7)]
    # Without (3, 3), its hexagon cut along row 3 by the edge (2, 3)-(4, 3): the chain skips it.
    skipping = triangles[~np.isin(triangles, [3 * 7 + 3]).any(axis=1)]
    left, up, up_left, right, down, down_right = 3 * 7 + 2, 2 * 7 + 3, 2 * 7 + 2, 3 * 7 + 4, 4 * 7 + 3, 4 * 7 + 4
    hole = [[left, up_left, up], [left, up, right], [left, right, down], [right, down_right, down]]
    skipping = np.concatenate([skipping, hole])
    (chain,) = check_breaklines(GT, SHAPE, moved, skipping, [world([[0, 3], [6, 3]])]).chains
    assert 3 * 7 + 3 not in chain[2].tolist() and chain[2][[0, -1]].tolist() == [3 * 7, 3 * 7 + 6]


def test_the_length_inside_is_clipped_to_the_extent_of_cell_centres():
    assert length_inside(GT, SHAPE, world([[-3, 3], [9, 3]])) == 6.0
    assert length_inside(GT, SHAPE, world([[3, 3], [3, -1], [9, -1]])) == 3.0
    assert length_inside(GT, SHAPE, world([[0, 0], [-2, -2]])) == 0.0  # touches a corner only


# --------------------------------------------------------------------------------------------------
# Flat areas


def flat_lake_tin(lake=(1, 1, 4, 4), z_lake=0.5, **options):
    c0, r0, c1, r1 = lake
    return lattice_tin(z=lambda c, r: np.where((c >= c0) & (c <= c1) & (r >= r0) & (r <= r1), z_lake, c + r), **options)


def test_a_flat_lake_on_tin_edges_passes():
    vertices, triangles = flat_lake_tin()
    z, valid = dem()
    report = check_flat_area(GT, z, valid, vertices, triangles, [square(1, 1, 4, 4)], z=0.5)
    assert report.problems() == []
    assert report.area_covered == pytest.approx(9.0) and report.area_expected == pytest.approx(9.0)


def test_a_raised_vertex_inside_the_lake_is_not_flat():
    vertices, triangles = flat_lake_tin()
    vertices[2 * 7 + 2, 2] = 0.5 + 1e-9
    z, valid = dem()
    report = check_flat_area(GT, z, valid, vertices, triangles, [square(1, 1, 4, 4)], z=0.5)
    assert len(report.not_flat) == 6  # the six triangles around (2, 2)
    assert report.shore.uncovered == [] and abs(report.area_covered - report.area_expected) < 1e-9


def test_a_gap_in_the_lake_is_missing_area():
    vertices, triangles = flat_lake_tin(keep=lambda c, r: (c, r) != (2, 2))
    z, valid = dem()
    report = check_flat_area(GT, z, valid, vertices, triangles, [square(1, 1, 4, 4)], z=0.5)
    assert len(report.not_flat) == 0
    assert report.area_covered == pytest.approx(8.0) and len(report.problems()) == 1


def test_a_shore_between_tin_edges_is_no_breakline():
    vertices, triangles = flat_lake_tin()
    z, valid = dem()
    report = check_flat_area(GT, z, valid, vertices, triangles, [square(1.5, 1.5, 3.5, 3.5)], z=0.5)
    assert len(report.shore.uncovered) == 4 and report.shore.crossings
    assert report.problems()


def test_a_lake_with_an_island():
    vertices, triangles = flat_lake_tin(lake=(1, 1, 5, 5))
    z, valid = dem()
    island = square(2, 2, 3, 3)[::-1]
    vertices[[2 * 7 + 2, 2 * 7 + 3, 3 * 7 + 3, 3 * 7 + 2], 2] = 0.5  # the island's shore is the lake's z too
    lake = [square(1, 1, 5, 5), island]
    report = check_flat_area(GT, z, valid, vertices, triangles, lake, z=0.5)
    assert report.area_expected == pytest.approx(15.0) and report.area_covered == pytest.approx(15.0)
    assert report.problems() == []


def test_the_lake_z_is_the_lowest_valid_value_inside():
    z, valid = dem()
    assert lake_z(GT, z, valid, [square(1.5, 1.5, 4.5, 4.5)]) == 4.0
    valid[2, 2] = False
    assert lake_z(GT, z, valid, [square(1.5, 1.5, 4.5, 4.5)]) == 5.0
    with pytest.raises(ValueError, match="no valid cell"):
        lake_z(GT, z, valid, [square(2.2, 2.2, 2.8, 2.8)])


def test_a_shore_within_the_snap_of_a_centre_lets_it_count_either_way():
    z, valid = dem()
    # Centres (2, 3) and (3, 3) inside; those of columns 1 and 4 and rows 2 and 4 within the snap
    # distance of the shore (0.02 cells from the west side, on the others).
    lake = [square(1.02, 2, 4, 4)]
    np.testing.assert_array_equal(lake_z_choices(GT, z, valid, lake), [3.0, 4.0, 5.0])
    for held, flat in ((3.0, True), (5.0, True), (3.5, False)):
        vertices, triangles = flat_lake_tin(lake=(1, 2, 4, 4), z_lake=held)
        report = check_flat_area(GT, z, valid, vertices, triangles, lake)
        assert (len(report.not_flat) == 0) == flat and (report.z == held) == flat


# --------------------------------------------------------------------------------------------------
# Boundary


def test_a_tin_clipped_to_the_boundary_passes():
    reference = lattice_tin()
    vertices, triangles = lattice_tin(keep=lambda c, r: c < 4)
    report = check_boundary(GT, SHAPE, vertices, triangles, [[square(0, 0, 4, 6)]], *reference)
    assert report.problems() == [] and report.area_expected == pytest.approx(24.0)


def test_triangles_beyond_the_boundary_are_found():
    reference = lattice_tin()
    report = check_boundary(GT, SHAPE, *reference, [[square(0, 0, 4, 6)]], *reference)
    assert len(report.outside) == 24 and report.area_covered == pytest.approx(36.0)
    assert len(report.problems()) == 2


def test_a_tin_short_of_the_boundary_is_missing_area():
    reference = lattice_tin()
    vertices, triangles = lattice_tin(keep=lambda c, r: c < 3)
    report = check_boundary(GT, SHAPE, vertices, triangles, [[square(0, 0, 4, 6)]], *reference)
    assert len(report.outside) == 0 and report.problems()


def test_edges_crossing_the_outline_are_found():
    reference = lattice_tin()
    vertices, triangles = lattice_tin(keep=lambda c, r: c < 3)
    report = check_boundary(GT, SHAPE, vertices, triangles, [[square(0, 0, 2.5, 6)]], *reference)
    assert len(report.outline.crossings) > 0 and len(report.outside) == 6


def test_a_boundary_with_a_hole():
    reference = lattice_tin()
    vertices, triangles = lattice_tin(keep=lambda c, r: not (1 <= c < 3 and 1 <= r < 3))
    boundary = [[square(0, 0, 6, 6), square(1, 1, 3, 3)]]
    assert check_boundary(GT, SHAPE, vertices, triangles, boundary, *reference).problems() == []
    assert check_boundary(GT, SHAPE, *reference, boundary, *reference).problems()


def test_the_expected_area_is_the_boundary_within_the_reference_tin():
    vertices, triangles = lattice_tin(keep=lambda c, r: c >= 2)  # a void where c < 2
    assert area_within(GT, vertices, triangles, [[square(0.5, 0.5, 3.5, 3.5)]]) == pytest.approx(4.5)
    # A triangle straddled by the outline is clipped, not counted whole or left out.
    assert area_within(GT, vertices, triangles, [[world([[2, 0], [6, 0], [2, 4]])]]) == pytest.approx(8.0)


# --------------------------------------------------------------------------------------------------
# The ε bound at counted cells


def test_a_tin_on_the_dem_has_no_error():
    z, valid = dem()
    result = counted_error(GT, z, valid, *lattice_tin())
    assert result.max_error == 0.0 and result.n_counted == 49 and result.n_uncovered == 0


def test_an_error_counts_unless_the_cell_is_in_a_flat_area_or_outside_the_boundary():
    z, valid = dem()
    vertices, triangles = lattice_tin()
    vertices[2 * 7 + 2, 2] += 5.0
    assert counted_error(GT, z, valid, vertices, triangles).where == (2, 2)
    assert counted_error(GT, z, valid, vertices, triangles).max_error == pytest.approx(5.0)
    in_lake = counted_error(GT, z, valid, vertices, triangles, flat_areas=[[square(1.5, 1.5, 2.5, 2.5)]])
    assert in_lake.max_error == 0.0 and in_lake.n_counted == 48
    outside = counted_error(GT, z, valid, vertices, triangles, boundary=[[square(2.5, -1, 7, 7)]])
    assert outside.max_error == 0.0 and outside.n_counted == 28


def test_cells_near_an_outline_are_not_measured():
    _, valid = dem()
    counted, ambiguous = counted_cells(GT, valid, flat_areas=[[square(1.02, 1.5, 4.5, 4.5)]])
    assert ambiguous.sum() == 3 and not (counted & ambiguous).any()  # (1, 2), (1, 3), (1, 4)
    assert counted.sum() == 49 - 9 - 3
    # A flat area holds the centres within a cut's rounding of its snapped shore: up to √2/16
    # from the drawn one; a boundary only those within the snap distance.
    _, ambiguous = counted_cells(GT, valid, flat_areas=[[square(1.08, 1.5, 4.5, 4.5)]])
    assert ambiguous.sum() == 3
    _, ambiguous = counted_cells(GT, valid, boundary=[[square(1.08, 1.5, 4.5, 4.5)]])
    assert ambiguous.sum() == 0


def test_uncovered_counted_cells_are_counted():
    z, valid = dem()
    result = counted_error(GT, z, valid, *lattice_tin(keep=lambda c, r: c < 3))
    assert result.n_uncovered == 7 * 3


def test_vertices_between_cells_are_measured_by_the_surface():
    """A vertex half a cell from a centre on the plane z = col + row: the TIN is the plane."""
    z, valid = np.mgrid[0:3, 0:4].sum(axis=0).astype(np.float64), np.ones((3, 4), dtype=bool)
    grid = np.array([[0, 0], [3, 0], [3, 2], [0, 2], [1.5, 1]])
    vertices = world(np.column_stack((grid, grid.sum(axis=1))))
    triangles = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    assert counted_error(GT, z, valid, vertices, triangles).max_error == pytest.approx(0.0, abs=1e-12)
    vertices[4, 2] += 1.0  # the centre vertex raised: the cells around it, between vertices, see it
    assert counted_error(GT, z, valid, vertices, triangles).max_error == pytest.approx(2 / 3)
