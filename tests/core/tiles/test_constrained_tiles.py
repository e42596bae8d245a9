"""Tiled runs with constraints (core/tiles/constrained.py): random breaklines (hard and soft, one
with Z), a lake over a seam crossing and a boundary on fractal terrains in 3 x 3 tiles, and the
Front Range's river and lake in 3 x 5 and 4 x 7 tiles, without and with voids (over a tile corner,
on a seam, along one as a one-cell strip, across seams, in the lake) in every nodata mode; a line,
a lake shore and the boundary lying along inner seams.  Every TIN judged by the independent checks
of tests/tile_checks.py (conformity on its lattice points, T-junctions included) and
tests/constraint_checks.py, from its world coordinates and the constraints as drawn, and its
nodata coverage against the mode by the evaluator's rasterizer.  Then what the tiled run refuses:
a forced z far from the DEM at a seam cell."""

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from constraint_cases import ArrayDem, ConstraintCase, Lake, Line, front_range_case, st, to_world
from constraint_checks import (
    assert_boundary_followed,
    assert_breaklines_honoured,
    assert_flat,
    check_boundary,
    check_breaklines,
    check_flat_area,
    counted_error,
)
from scipy import ndimage
from scipy.spatial import cKDTree
from terrain import GEOTRANSFORM, fractal_terrain, fractal_window, smooth_surface, stepped_surface
from tile_checks import conformity_defects, triangle_set

from dem_simplifier.core.constraints.lines import dem_z_at
from dem_simplifier.core.dem_options import MIN_TILE_SIZE, SimplifyOptions
from dem_simplifier.core.dem_tin import simplify_dem
from dem_simplifier.core.errors import InputError, InternalError
from dem_simplifier.core.sampling import grid_positions
from dem_simplifier.core.tiles import MemorySink, constrained_tile
from dem_simplifier.core.tiles.layout import TileLayout
from dem_simplifier.core.tin.evaluate import tin_at_cells

SIZE, TILE_SIZE, TOLERANCE = 65, 23, 3.0
REL_SLACK = 1e-9  # float rounding of the barycentric surface
# Cells from a nodata centre within which a breakline may leave the TIN (where triangles may not
# cover the void: cut where it leaves, outline edges cross it there).
NEAR_VOID = 2.0


def fractal_case(seed, hard):
    """Eight random three-vertex lines (those in ``hard`` hard, line 1 with the DEM's Z at its
    vertices), a lake over the first seam crossing and a boundary, on a fractal terrain."""
    z = fractal_terrain(SIZE, seed=seed, relief=300.0)
    valid = np.ones(z.shape, dtype=bool)
    rng = np.random.default_rng(seed)
    lines = []
    for k in range(8):
        cols, rows = rng.uniform(1, SIZE - 2, 3), rng.uniform(1, SIZE - 2, 3)
        world = to_world(GEOTRANSFORM, cols, rows)
        if k == 1:
            world = np.column_stack([world, dem_z_at(z, valid, cols, rows)])
        lines.append(Line(world, hard=k in hard))
    cut = TileLayout.regular(z.shape, TILE_SIZE).col_cuts[1]
    theta = np.linspace(0, 2 * np.pi, 17)[:-1]
    lake = Lake((to_world(GEOTRANSFORM, cut + 0.37 + 7 * np.cos(theta), cut - 0.21 + 6 * np.sin(theta)),))
    outline = to_world(GEOTRANSFORM, [0.6, SIZE - 1.8, SIZE - 3.7, 2.9], [1.4, 0.9, SIZE - 2.4, SIZE - 1.9])
    return ConstraintCase(f"fractal {seed}", z, valid, GEOTRANSFORM, TOLERANCE, tuple(lines), (lake,), ((outline,),))


def tiled(case, tile_size, constraints=True, workers=1, **modes):
    options = SimplifyOptions(case.tolerance, tile_size=tile_size, workers=workers, **modes)
    extra = {"constraints": case.core_constraints()} if constraints else {}
    sink = MemorySink()
    run = simplify_dem(ArrayDem(case), options, geographic=case.geographic, sinks=[sink], **extra)
    return run, sink.tin(run.tin)


def lattice(case, tin):
    """The vertices' lattice coordinates (1/16 of a cell), exactly as the TIN holds them."""
    cols, rows = grid_positions(case.geotransform, tin.vertices[:, 0], tin.vertices[:, 1])
    u, v = np.rint(16 * cols).astype(np.int64), np.rint(16 * rows).astype(np.int64)
    np.testing.assert_allclose(u / 16, cols, atol=1e-6)
    np.testing.assert_allclose(v / 16, rows, atol=1e-6)
    return u, v


def assert_nodata_covered_as_the_mode_allows(case, tin, nodata_mode, outline_tolerance=1):
    """No nodata cell centre inside a triangle in ``holes`` mode, none farther than
    ``outline_tolerance`` cells (Chebyshev) from a valid cell in ``outline`` mode, any in ``fill``."""
    cols, rows = grid_positions(case.geotransform, tin.vertices[:, 0], tin.vertices[:, 1])
    covered = np.zeros(case.shape, dtype=bool)
    for _, cell, _ in tin_at_cells(cols, rows, tin.vertices[:, 2], tin.triangles, case.shape):
        covered.ravel()[cell] = True
    allowed = {
        "holes": case.valid,
        "outline": ndimage.binary_dilation(case.valid, structure=np.ones((3, 3), bool), iterations=outline_tolerance),
        "fill": np.ones(case.shape, dtype=bool),
    }[nodata_mode]
    assert not (covered & ~allowed).any(), np.argwhere(covered & ~allowed)[:5]


def assert_problems_near_voids(case, tin, report, lines, closed=False):
    """The breakline ``report`` (:func:`constraint_checks.check_breaklines` of the world
    ``lines``) finds nothing farther than ``NEAR_VOID`` cells from nodata: there a segment need
    not be a chain of TIN edges, and TIN edges may cross it, where it leaves the TIN."""
    voids = cKDTree(np.argwhere(~case.valid)[:, ::-1].astype(float))
    points = np.column_stack(grid_positions(case.geotransform, tin.vertices[:, 0], tin.vertices[:, 1]))

    def ends(k, s):
        line = np.column_stack(grid_positions(case.geotransform, lines[k][:, 0], lines[k][:, 1]))
        if closed:
            line = np.concatenate([line[:-1] if np.array_equal(line[0], line[-1]) else line, line[:1]])
        return line[s], line[s + 1]

    for k, s, _, _ in report.uncovered:
        a, b = ends(k, s)
        t = np.linspace(0.0, 1.0, int(16 * np.hypot(*(b - a))) + 2)[:, None]
        assert (voids.query(a + t * (b - a))[0] <= NEAR_VOID).any(), f"line {k} segment {s} uncovered away from voids"
    for k, s, i, j in report.crossings:
        a, b = ends(k, s)
        p, q = points[i], points[j]
        t, _ = np.linalg.solve(np.column_stack([b - a, p - q]), p - a)  # a + t (b - a) = p + r (q - p)
        assert voids.query(a + t * (b - a))[0] <= NEAR_VOID, f"line {k} segment {s} crossed by {i}-{j} away from voids"


def assert_honoured_beside_voids(case, tin):
    """The breaklines and lakes honoured where triangles may not cover the DEM's voids: as
    :func:`constraint_checks.assert_breaklines_honoured` and :func:`constraint_checks.assert_flat`
    check them, but for what :func:`assert_problems_near_voids` allows, and a lake's triangles
    cover at most its area (less where it lies over a void)."""
    gt, vertices, triangles = case.geotransform, tin.vertices, tin.triangles
    lines = [line.coordinates for line in case.lines]
    report = check_breaklines(gt, case.shape, vertices, triangles, lines, within=case.boundary)
    assert_problems_near_voids(case, tin, report, lines)
    for lake in case.lakes:
        flat = check_flat_area(gt, case.z, case.valid, vertices, triangles, lake.rings, z=lake.z)
        assert not len(flat.not_flat), flat.problems()
        assert flat.area_covered <= flat.area_expected + flat.area_tolerance, flat.problems()
        assert_problems_near_voids(case, tin, flat.shore, lake.rings, closed=True)


def assert_tiled_honoured(case, tile_size, nodata_mode="outline", method="optimized", outline_tolerance=1):
    modes = {"nodata_mode": nodata_mode, "method": method, "outline_tolerance": outline_tolerance}
    run, tin = tiled(case, tile_size, **modes)
    assert run.tiling_reason == f"a tile size of {tile_size} cells was given" and run.tin.tile_count > 1
    assert run.tin.within_tolerance and run.tin.n_vertices == len(tin.vertices)
    defects = conformity_defects(*lattice(case, tin), tin.triangles)
    assert not any(defects.values()), defects
    gt, vertices, triangles = case.geotransform, tin.vertices, tin.triangles
    if nodata_mode == "fill" or case.valid.all():
        assert_breaklines_honoured(
            gt, case.shape, vertices, triangles, [line.coordinates for line in case.lines], within=case.boundary
        )
        for lake in case.lakes:
            assert_flat(gt, case.z, case.valid, vertices, triangles, lake.rings, z=lake.z)
    else:
        assert_honoured_beside_voids(case, tin)
    if case.boundary and (nodata_mode == "fill" or case.valid.all()):
        reference = simplify_dem(ArrayDem(case), SimplifyOptions(case.tolerance, **modes)).tin
        assert_boundary_followed(
            gt, case.shape, vertices, triangles, case.boundary, reference.vertices, reference.triangles
        )
    elif case.boundary:
        # Beside voids the tiles' outline differs from a whole run's: no triangle outside the
        # boundary, at most its area within the DEM's extent (a filled run's TIN covers it all),
        # and no edge crossing it away from voids; the counted cells' coverage is checked below.
        reference = simplify_dem(ArrayDem(case), SimplifyOptions(case.tolerance, nodata_mode="fill")).tin
        report = check_boundary(
            gt, case.shape, vertices, triangles, case.boundary, reference.vertices, reference.triangles
        )
        assert not len(report.outside) and report.area_covered <= report.area_expected + report.area_tolerance, (
            report.problems()
        )
        rings = [ring for polygon in case.boundary for ring in polygon]
        assert_problems_near_voids(case, tin, report.outline, rings, closed=True)
    error = counted_error(
        gt, case.z, case.valid, vertices, triangles, [lake.rings for lake in case.lakes], case.boundary
    )
    assert error.max_error <= case.tolerance * (1 + REL_SLACK), error
    # Where triangles may cover valid cells only, a valid cell no triangle can reach (one-cell
    # strips) is a vertex of no triangle; elsewhere every counted cell is inside a triangle.
    lone = np.setdiff1d(np.arange(len(vertices)), triangles.ravel())
    assert nodata_mode == "holes" or len(lone) == 0
    assert error.n_uncovered == len(lone), error
    assert_nodata_covered_as_the_mode_allows(case, tin, nodata_mode, outline_tolerance)
    return run, tin


# The hard lines of each seed: random hard lines may cross each other or a lake at z more than ε
# apart, or line 1 (with Z) pass through a seam cell's centre farther than ε from it, which is
# refused (as in a whole run); these sets are accepted.
FRACTAL_CASES = [
    (1, (1, 3, 5, 7)),
    (2, (1, 3, 5, 7)),
    (3, (0, 3, 5, 7)),
    (4, (1, 3, 5, 7)),
    (5, (0, 3, 5, 7)),
    (6, (0, 3, 5, 7)),
]


@pytest.mark.parametrize("seed, hard", FRACTAL_CASES)
def test_random_lines_a_lake_over_a_seam_crossing_and_a_boundary_in_tiles(seed, hard):
    assert_tiled_honoured(fractal_case(seed, hard), TILE_SIZE)


@pytest.mark.parametrize("tile_size", [50, 37])
def test_the_front_range_river_and_lake_in_tiles(tile_size):
    run, _ = assert_tiled_honoured(front_range_case(), tile_size)
    assert run.tin.layout.grid == {50: (3, 5), 37: (4, 7)}[tile_size]


def test_worker_processes_make_the_same_tin_as_one():
    case = fractal_case(2, (1, 3, 5, 7))
    _, alone = tiled(case, TILE_SIZE)
    run, pooled = tiled(case, TILE_SIZE, workers=2)
    assert run.tin.workers == 2
    # The tiles stream in the order they finish: the same vertices and triangles, other ids.
    np.testing.assert_array_equal(np.unique(pooled.vertices, axis=0), np.unique(alone.vertices, axis=0))
    assert triangle_set(pooled.vertices[pooled.triangles]) == triangle_set(alone.vertices[alone.triangles])


def test_a_hard_line_far_from_the_dem_at_a_seam_cell_is_refused_by_feature_id():
    case = fractal_case(1, ())
    seam = TileLayout.regular(case.shape, TILE_SIZE).col_cuts[1]
    cols, rows = np.array([10.3, seam, 33.4]), np.array([30.0, 30.0, 30.0])
    z = dem_z_at(case.z, case.valid, cols, rows) - [0.0, 50.0, 0.0]
    line = Line(np.column_stack([to_world(case.geotransform, cols, rows), z]), hard=True)
    bad = ConstraintCase("far line", case.z, case.valid, case.geotransform, case.tolerance, (line,))
    with pytest.raises(InputError, match=f"feature 1: .*row 30, column {seam}, on a tile seam"):
        tiled(bad, TILE_SIZE)


def test_a_hard_line_far_from_the_dem_inside_a_tile_is_refused_naming_the_raster_cell():
    case = fractal_case(1, ())
    cut = TileLayout.regular(case.shape, TILE_SIZE).col_cuts[1]
    # Along a diagonal of cell centres inside the second tile of the second row, 50 below the DEM.
    cols = rows = np.array([cut + 3.0, cut + 9.0])
    z = dem_z_at(case.z, case.valid, cols, rows) - 50.0
    line = Line(np.column_stack([to_world(case.geotransform, cols, rows), z]), hard=True)
    bad = ConstraintCase("far line", case.z, case.valid, case.geotransform, case.tolerance, (line,))
    with pytest.raises(InputError, match=r"hard breakline 1 has z .* cell \(row (\d+), col (\d+)\)") as refused:
        tiled(bad, TILE_SIZE)
    row, col = map(int, re.search(r"row (\d+), col (\d+)", str(refused.value)).groups())
    assert row == col and cut + 3 <= row <= cut + 9


def holed(case, tile_size):
    """``case`` with voids where tiles meet: over an inner tile corner, in its lake near a seam,
    on a stretch of a seam, around a one-cell strip of valid cells along a seam, and across a
    seam; and two more lines, a hard one across the void on the seam and a soft one over the
    corner's."""
    layout = TileLayout.regular(case.shape, tile_size)
    (c1, c2), (r1, r2) = layout.col_cuts[1:3], layout.row_cuts[1:3]
    rows, cols = np.mgrid[0 : case.shape[0], 0 : case.shape[1]]
    valid = case.valid & ((rows - r2) ** 2 + (cols - c2) ** 2 > 4.5**2)
    valid &= (rows - r1 + 4) ** 2 + (cols - c1 - 4) ** 2 > 3**2
    valid[r1, 5:15] = False
    valid[5:12, [c2 - 1, c2 + 1]] = False
    valid[r2 + 6 : r2 + 9, 8 : c1 + 8] = False
    gt = case.geotransform
    lines = case.lines + (
        Line(to_world(gt, [10.3, 11.7], [r1 - 6.2, r1 + 7.9]), hard=True),
        Line(to_world(gt, [c2 - 7.4, c2 + 6.1, c2 + 3.3], [r2 - 5.6, r2 + 4.2, r2 + 9.7]), hard=False),
    )
    return replace(case, name=f"{case.name} with voids", valid=valid, lines=lines)


# Each nodata mode, with the tiled methods of the dialog, on terrains of their own.
VOID_CASES = [
    ("outline", "optimized", 1),
    ("holes", "optimized", 2),
    ("fill", "optimized", 3),
    ("holes", "greedy", 4),
    ("outline", "smallest", 2),
    ("holes", "smallest", 3),
]


@pytest.mark.parametrize("nodata_mode, method, seed", VOID_CASES)
def test_voids_on_and_across_seams_under_every_nodata_mode(nodata_mode, method, seed):
    case = holed(fractal_case(seed, dict(FRACTAL_CASES)[seed]), TILE_SIZE)
    assert_tiled_honoured(case, TILE_SIZE, nodata_mode, method)


def front_range_with_voids():
    """The Front Range's river and lake with voids on the river's seam crossings (over a tile
    corner of 50-cell tiles, on a stretch of a seam), in the lake (where the seams of 37-cell
    tiles cross it) and across the boundary, which takes in nearly the whole DEM."""
    case = front_range_case()
    rows, cols = np.mgrid[0 : case.shape[0], 0 : case.shape[1]]
    valid = case.valid & ((rows - 95) ** 2 + (cols - 48) ** 2 > 4**2)
    valid[48, 125:141] = False
    valid &= (rows - 112) ** 2 + (cols - 32) ** 2 > 2.5**2
    valid[133:, 200:216] = False
    outline = to_world(case.geotransform, [3.3, 236.2, 230.7, 5.1], [2.6, 5.4, 139.8, 138.1])
    return replace(case, name="front range with voids", valid=valid, boundary=((outline,),))


@pytest.mark.parametrize("nodata_mode, tile_size", [("outline", 50), ("holes", 37), ("fill", 37)])
def test_the_front_range_with_voids_under_every_nodata_mode(nodata_mode, tile_size):
    run, _ = assert_tiled_honoured(front_range_with_voids(), tile_size, nodata_mode)
    assert run.tin.layout.grid == {50: (3, 5), 37: (4, 7)}[tile_size]


def marked_edges(vertices, triangles, bits):
    """The grid-unit x, y ends (k, 2, 2) of the edges the constraint bits mark, each once, and
    whether both triangles of every inner edge mark it alike."""
    marks = {}
    for triangle, mask in zip(triangles.tolist(), bits.tolist()):
        for k in range(3):
            edge = tuple(sorted((triangle[k], triangle[(k + 1) % 3])))
            marks.setdefault(edge, set()).add(bool(mask & (1 << k)))
    edges = np.array([edge for edge, flags in marks.items() if True in flags], dtype=np.int64).reshape(-1, 2)
    return vertices[edges][..., :2], all(len(flags) == 1 for flags in marks.values())


def streamed(sink, run):
    """The vertices, triangles and constrained-edge bits of a tiled run's TIN, streamed to ``sink``
    in blocks."""
    tin = sink.tin(run.tin)
    bits = np.concatenate([block.constraint for block in sink.blocks])
    order = np.argsort(np.concatenate([block.triangle_id for block in sink.blocks]))
    return tin.vertices, tin.triangles, bits[order]


def test_the_tiled_tin_marks_the_edges_a_whole_run_marks_and_not_the_seam_helpers():
    # The lake lies over a seam crossing and the boundary takes in every seam: the helper lines
    # kept there to close the tiles' rings must not be marked.
    case = fractal_case(2, (1, 3, 5, 7))
    options = SimplifyOptions(case.tolerance, tile_size=TILE_SIZE)
    sink = MemorySink()
    run = simplify_dem(ArrayDem(case), options, sinks=[sink], constraints=case.core_constraints())
    vertices, triangles, bits = streamed(sink, run)
    whole = simplify_dem(ArrayDem(case), SimplifyOptions(case.tolerance), constraints=case.core_constraints()).tin

    tiled_ends, tiled_consistent = marked_edges(vertices, triangles, bits)
    whole_ends, whole_consistent = marked_edges(whole.vertices, whole.triangles, whole.triangle_constrained)
    assert tiled_consistent and whole_consistent and len(tiled_ends)
    scale = abs(case.geotransform[1])
    tiled_ends, whole_ends = tiled_ends / scale, whole_ends / scale
    # Every marked edge runs along the whole run's marked ones (its ends and middle within the two
    # runs' snap distances of one), and together they are as long.
    a, b = whole_ends[:, 0][None], whole_ends[:, 1][None]
    for points in (tiled_ends[:, 0], tiled_ends[:, 1], tiled_ends.mean(axis=1)):
        p = points[:, None]
        t = np.clip(((p - a) * (b - a)).sum(-1) / ((b - a) ** 2).sum(-1), 0.0, 1.0)
        assert (np.linalg.norm(p - (a + t[..., None] * (b - a)), axis=-1).min(axis=1) <= 2 / 16 + 1e-9).all()
    length = lambda ends: np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1).sum()  # noqa: E731
    assert abs(length(tiled_ends) - length(whole_ends)) <= 2 / 16 * len(tiled_ends)
    assert all(block.triangle_columns()[-1] is block.constraint for block in sink.blocks)
    assert len(bits) == run.tin.n_triangles


def along_seams_case(voids):
    """A hard line and a soft one lying along inner column seams, a lake whose north shore and a
    boundary whose south side lie along inner row seams; with ``voids``, those of :func:`holed`.
    Returns the case and the stretches along seams, ``(name, axis, line, start, stop)`` (axis 1:
    a column)."""
    case = fractal_case(3, ())
    layout = TileLayout.regular(case.shape, TILE_SIZE)
    (c1, c2), (r1, r2) = layout.col_cuts[1:3], layout.row_cuts[1:3]
    gt = case.geotransform
    lines = (
        Line(to_world(gt, [c1, c1], [5.0, 40.0]), hard=True),
        Line(to_world(gt, [c2, c2], [3.0, 30.0]), hard=False),
    )
    lake = Lake((to_world(gt, [28.0, 38.0, 38.0, 28.0], [r1, r1, r1 + 8.0, r1 + 8.0]),))
    outline = to_world(gt, [1.5, 62.5, 62.5, 1.5], [1.5, 1.5, r2, r2])
    case = replace(case, name="along seams", lines=lines, lakes=(lake,), boundary=((outline,),))
    stretches = [
        ("hard line", 1, c1, 5.0, 40.0),
        ("soft line", 1, c2, 3.0, 30.0),
        ("lake shore", 0, r1, 28.0, 38.0),
        ("boundary", 0, r2, 1.5, 62.5),
    ]
    return (holed(case, TILE_SIZE) if voids else case), stretches


@pytest.mark.parametrize("voids", [False, True])
def test_a_line_a_lake_shore_and_the_boundary_along_inner_seams_keep_their_kind(voids):
    # They lie on the seams' helper lines, whose pieces the tiled run drops: each must stay a
    # constraint of its own kind, honoured and marked.
    case, stretches = along_seams_case(voids)
    assert_tiled_honoured(case, TILE_SIZE)
    sink = MemorySink()
    options = SimplifyOptions(case.tolerance, tile_size=TILE_SIZE)
    run = simplify_dem(ArrayDem(case), options, sinks=[sink], constraints=case.core_constraints())
    ends, consistent = marked_edges(*streamed(sink, run))
    assert consistent
    cols, rows = grid_positions(case.geotransform, ends[..., 0].ravel(), ends[..., 1].ravel())
    cols, rows = cols.reshape(-1, 2), rows.reshape(-1, 2)
    for name, axis, line, start, stop in stretches:
        across, along = (cols, rows) if axis == 1 else (rows, cols)
        on = np.isclose(across, line).all(axis=1)
        on &= (along.min(axis=1) >= start - 1e-9) & (along.max(axis=1) <= stop + 1e-9)
        marked = np.abs(along[on, 1] - along[on, 0]).sum()
        # Every step between two valid cells along it is marked (voids cut it where it leaves the TIN).
        cells = np.arange(int(np.ceil(start)), int(np.floor(stop)) + 1)
        data = case.valid[cells, line] if axis == 1 else case.valid[line, cells]
        assert marked >= np.count_nonzero(data[:-1] & data[1:]) - 1e-9, (name, marked)


if st is not None:  # the property test needs hypothesis
    from constraint_cases import constraint_cases
    from hypothesis import Phase, assume, event, given, settings
    from hypothesis.configuration import set_hypothesis_home_dir

    # Hypothesis keeps caches even without an example database: in build/, which git ignores.
    set_hypothesis_home_dir(Path(__file__).resolve().parents[3] / "build" / "hypothesis")

    @st.composite
    def holed_cases(draw):
        """A generated constraint case (:func:`constraint_cases.constraint_cases`) with one to three
        voids, each a rectangle or a disc, most centred on a seam of ``tile_size`` tiles; the tile
        size and the nodata mode."""
        case = draw(constraint_cases())
        rows, cols = case.shape
        tile_size = draw(st.integers(MIN_TILE_SIZE, max(MIN_TILE_SIZE, min(rows, cols) - 2)))
        layout = TileLayout.regular(case.shape, tile_size)
        valid = case.valid.copy()
        r, c = np.mgrid[0:rows, 0:cols]
        for _ in range(draw(st.integers(1, 3))):
            centre = [draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1))]
            on = draw(st.sampled_from(["row seam", "column seam", "corner", "anywhere"]))
            if on in ("row seam", "corner"):
                centre[0] = draw(st.sampled_from(layout.row_cuts))
            if on in ("column seam", "corner"):
                centre[1] = draw(st.sampled_from(layout.col_cuts))
            size = draw(st.integers(0, 3))
            if draw(st.booleans()):
                valid &= (r - centre[0]) ** 2 + (c - centre[1]) ** 2 > size**2 + 0.5
            else:
                valid[max(centre[0] - size, 0) : centre[0] + size + 1, centre[1] : centre[1] + 2 * size + 1] = False
        assume(valid.sum() >= 0.5 * valid.size)
        mode = draw(st.sampled_from(["outline", "holes", "fill"]))
        event(f"nodata mode: {mode}")
        return replace(case, name="generated with voids", valid=valid), tile_size, mode

    @given(holed_cases())
    # No shrinking: a failure is reported as generated, in seconds rather than minutes.
    @settings(
        max_examples=12,
        deadline=None,
        derandomize=True,
        database=None,
        print_blob=True,
        phases=(Phase.explicit, Phase.generate),
    )
    def test_generated_constraints_on_voids_in_tiles(holed_case):
        # What a whole run refuses (a lake holding no valid cell, a boundary covering none, a line
        # off the DEM), and a forced z far from a seam cell, the tiled run refuses too; nothing else.
        case, tile_size, mode = holed_case
        try:
            simplify_dem(
                ArrayDem(case), SimplifyOptions(case.tolerance, nodata_mode=mode), constraints=case.core_constraints()
            )
        except InputError:
            assume(False)
        try:
            assert_tiled_honoured(case, tile_size, mode)
        except InputError as error:
            assert "on a tile seam" in str(error)
            assume(False)


@pytest.mark.parametrize("nodata_mode", ["outline", "holes", "fill"])
def test_a_hard_line_ending_on_a_seam_cell_gives_both_tiles_its_exact_z(nodata_mode):
    # The seam's profile widens a fixed point's interval by a slack: its cell vertex once came
    # out an ulp off the point's z, which the tile beyond takes as it is.
    z = fractal_terrain(33, seed=24)[:26, :12] * 3
    unit = (0.0, 1.0, 0.0, 0.0, 0.0, -1.0)
    line = Line(to_world(unit, [9.0, 7.0, 10.0], [23.0, 11.0, 12.0]), hard=True)
    case = ConstraintCase("line ending on a seam cell", z, np.ones(z.shape, bool), unit, 20.0, (line,), (), ())
    assert_tiled_honoured(case, 9, nodata_mode)


@pytest.mark.parametrize(
    "surface, shape, seed, void, tolerance, tile_size, method, line, unit",
    [
        (fractal_window, (23, 18), 29961, (4, 8), 20.0, 3, "greedy", [(11.6875, 2.0), (1.578125, 9.34375)], False),
        (stepped_surface, (29, 20), 4334, (8, 6), 20.0, 8, "greedy", [(10.40625, 3.125), (2.5, 8.828125)], True),
        (
            fractal_window,
            (13, 29),
            1421,
            (9, 17),
            5.0,
            3,
            "optimized",
            [(18.765625, 7.484375), (2.109375, 12.5)],
            False,
        ),
        (smooth_surface, (29, 27), 43075, (15, 26), 2.0, 13, "greedy", [(25.90625, 4.3125), (26.125, 31.0)], False),
    ],
)
def test_a_hard_line_cut_at_a_void_beside_a_seam_keeps_the_seam_vertices_z(
    surface, shape, seed, void, tolerance, tile_size, method, line, unit
):
    # Cut where it leaves the TIN over the void, the line's piece ended at a seam's cell vertex
    # and gave it the line's z, which the tile beyond did not know (found by helper 81's fuzzing).
    z = surface(*shape, seed=seed, relief=100.0)
    valid = np.ones(shape, dtype=bool)
    valid[void] = False
    geotransform = (0.0, 1.0, 0.0, 0.0, 0.0, -1.0) if unit else (500000.0, 30.0, 0.0, 4200000.0, 0.0, -20.0)
    cols, rows = np.array(line).T
    hard = Line(to_world(geotransform, cols, rows), hard=True)
    case = ConstraintCase("line cut at a void by a seam", z, valid, geotransform, tolerance, (hard,), (), ())
    assert_tiled_honoured(case, tile_size, "holes", method)


def test_a_lake_shore_beside_a_void_on_a_seam_leaves_the_lake_flat():
    # The conforming stage bulged the outline towards the shore at a tile corner whose triangle
    # has two outline edges, and cut off the corner on the wrong one: the shore lost a piece, and
    # two triangles inside the lake stayed at the seam's z (found by helper 81's fuzzing).
    z = stepped_surface(17, 22, seed=16823, relief=100.0)
    valid = np.ones(z.shape, dtype=bool)
    valid[8, 5] = False
    ring = [(7.21875, 6.25), (5.59375, 8.375), (2.890625, 9.109375), (1.765625, 5.828125), (3.03125, 4.03125)]
    ring += [(4.78125, 4.0625), (5.828125, 4.4375)]
    cols, rows = np.array(ring).T
    lake = Lake((to_world(GEOTRANSFORM, cols, rows),), None)
    case = ConstraintCase("lake shore beside a void on a seam", z, valid, GEOTRANSFORM, 2.0, (), (lake,), ())
    assert_tiled_honoured(case, 3, "holes", "greedy")


@pytest.mark.parametrize(
    "surface, shape, seed, voids, tile_size, mode, method, ring, lake_z",
    [
        (
            fractal_window,
            (15, 17),
            19088,
            np.s_[6, 6],
            3,
            ("holes", 1),
            "greedy",
            [(8.125, 3.953125), (7.78125, 5.53125), (6.0625, 5.8125), (6.0, 4.53125), (4.84375, 3.59375)]
            + [(6.25, 2.765625), (7.71875, 2.0625), (8.875, 3.1875)],
            27.366906882182708,
        ),
        (
            smooth_surface,
            (35, 33),
            31395,
            np.s_[21:26, 26:31],
            4,
            ("outline", 2),
            "optimized",
            [(29.265625, 23.9375), (26.625, 24.625), (25.1875, 25.40625), (23.28125, 23.46875)]
            + [(23.421875, 21.15625), (26.15625, 19.34375), (28.78125, 20.65625)],
            None,
        ),
    ],
)
def test_a_seam_cell_by_a_lake_shore_cut_at_a_void_takes_the_lake_z_in_both_tiles(
    surface, shape, seed, voids, tile_size, mode, method, ring, lake_z
):
    # The shore passes a cell centre on the seam within a cut's rounding, outside the lake: cut
    # where it leaves the TIN over the void, it ended there, and the tile gave that seam vertex
    # the lake's z, which the seam had not (found by helper 81's fuzzing).  The cell is the
    # lake's now (ConstraintLines.ruled_cells), in both tiles.
    z = surface(*shape, seed=seed, relief=100.0)
    valid = np.ones(shape, dtype=bool)
    valid[voids] = False
    cols, rows = np.array(ring).T
    lake = Lake((to_world(GEOTRANSFORM, cols, rows),), lake_z)
    case = ConstraintCase("seam cell by a shore cut at a void", z, valid, GEOTRANSFORM, 5.0, (), (lake,), ())
    assert_tiled_honoured(case, tile_size, *mode[:1], method, outline_tolerance=mode[1])


def test_a_tile_whose_conformed_tin_has_a_hole_inside_fails_its_check(monkeypatch):
    # The tile's check measures the cells its conforming stage counted: a triangle lost after the
    # stage leaves them uncovered (the check once set aside every uncovered inner cell).
    conform_tin = constrained_tile.conform_tin

    def holed(grid, *args, **kwargs):
        out = conform_tin(grid, *args, **kwargs)
        rows, cols = out.vertex_rows_exact[out.triangles], out.vertex_cols_exact[out.triangles]
        height, width = grid.shape
        inner = (rows.min(axis=1) > 1) & (cols.min(axis=1) > 1)
        inner &= (rows.max(axis=1) < height - 2) & (cols.max(axis=1) < width - 2)
        du, dv = cols[:, 1:] - cols[:, :1], rows[:, 1:] - rows[:, :1]
        area = np.abs(du[:, 0] * dv[:, 1] - du[:, 1] * dv[:, 0])
        keep = np.arange(len(out.triangles)) != np.argmax(np.where(inner, area, -1.0))
        return replace(
            out,
            triangles=out.triangles[keep],
            triangle_flat=out.triangle_flat[keep],
            triangle_constrained=out.triangle_constrained[keep],
        )

    monkeypatch.setattr(constrained_tile, "conform_tin", holed)
    z = fractal_terrain(SIZE, seed=1, relief=300.0)
    line = Line(to_world(GEOTRANSFORM, [5.3, 60.2], [7.1, 55.8]), hard=False)
    case = ConstraintCase("a hole in a tile", z, np.ones(z.shape, bool), GEOTRANSFORM, TOLERANCE, (line,))
    with pytest.raises(InternalError, match=r"tile .*: .* \([1-9]\d* inner counted samples uncovered"):
        tiled(case, TILE_SIZE)


def test_a_seam_cell_on_the_boundary_that_a_cut_set_aside_is_no_lone_vertex():
    # The boundary's side lies on a column seam, a void west of it: the seam cell (7, 9) on the
    # outline is covered only by triangles the boundary removes, so the tile east sets it aside
    # (as a whole run does) and the west one cannot reach it.  It was streamed as a vertex of no
    # triangle (found by helper 81's fuzzing).
    unit = (0.0, 1.0, 0.0, 0.0, 0.0, -1.0)
    z = smooth_surface(9, 14, seed=0, relief=100.0)
    valid = np.ones(z.shape, bool)
    valid[6:9, 6:9] = False
    boundary = ((to_world(unit, [0.5, 9.0, 9.0, 0.5], [4.0, 4.0, 7.5, 7.5]),),)
    case = ConstraintCase("a boundary along a seam beside a void", z, valid, unit, 2.0, boundary=boundary)
    assert_tiled_honoured(case, 7, "holes", "flip")
