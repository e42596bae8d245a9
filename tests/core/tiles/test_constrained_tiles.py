"""Tiled runs with constraints (core/tiles/constrained.py): random breaklines (hard and soft, one
with Z), a lake over a seam crossing and a boundary on fractal terrains in 3 x 3 tiles, and the
Front Range's river and lake in 3 x 5 and 4 x 7 tiles; every TIN judged by the independent checks
of tests/tile_checks.py (conformity on its lattice points, T-junctions included) and
tests/constraint_checks.py, from its world coordinates and the constraints as drawn.  Then what
the tiled run refuses: a forced z far from the DEM at a seam cell, and nodata."""

import numpy as np
import pytest
from constraint_cases import ArrayDem, ConstraintCase, Lake, Line, front_range_case, to_world
from constraint_checks import (
    assert_boundary_followed,
    assert_breaklines_honoured,
    assert_flat,
    counted_error,
)
from terrain import GEOTRANSFORM, fractal_terrain
from tile_checks import conformity_defects

from dem_simplifier.core.constraints.lines import dem_z_at
from dem_simplifier.core.dem_options import SimplifyOptions
from dem_simplifier.core.dem_tin import simplify_dem
from dem_simplifier.core.errors import InputError
from dem_simplifier.core.sampling import grid_positions
from dem_simplifier.core.tiles import MemorySink
from dem_simplifier.core.tiles.layout import TileLayout

SIZE, TILE_SIZE, TOLERANCE = 65, 23, 3.0
REL_SLACK = 1e-9  # float rounding of the barycentric surface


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


def tiled(case, tile_size, constraints=True, workers=1):
    options = SimplifyOptions(case.tolerance, tile_size=tile_size, workers=workers)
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


def assert_tiled_honoured(case, tile_size):
    run, tin = tiled(case, tile_size)
    assert run.tiling_reason == f"a tile size of {tile_size} cells was given" and run.tin.tile_count > 1
    assert run.tin.within_tolerance and run.tin.n_vertices == len(tin.vertices)
    defects = conformity_defects(*lattice(case, tin), tin.triangles)
    assert not any(defects.values()), defects
    gt, vertices, triangles = case.geotransform, tin.vertices, tin.triangles
    assert_breaklines_honoured(
        gt, case.shape, vertices, triangles, [line.coordinates for line in case.lines], within=case.boundary
    )
    for lake in case.lakes:
        assert_flat(gt, case.z, case.valid, vertices, triangles, lake.rings, z=lake.z)
    if case.boundary:
        reference = simplify_dem(ArrayDem(case), SimplifyOptions(case.tolerance)).tin
        assert_boundary_followed(
            gt, case.shape, vertices, triangles, case.boundary, reference.vertices, reference.triangles
        )
    error = counted_error(
        gt, case.z, case.valid, vertices, triangles, [lake.rings for lake in case.lakes], case.boundary
    )
    assert error.max_error <= case.tolerance * (1 + REL_SLACK), error
    assert error.n_uncovered == 0, error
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
    np.testing.assert_array_equal(pooled.vertices, alone.vertices)
    np.testing.assert_array_equal(pooled.triangles, alone.triangles)


def test_a_hard_line_far_from_the_dem_at_a_seam_cell_is_refused_by_feature_id():
    case = fractal_case(1, ())
    seam = TileLayout.regular(case.shape, TILE_SIZE).col_cuts[1]
    cols, rows = np.array([10.3, seam, 33.4]), np.array([30.0, 30.0, 30.0])
    z = dem_z_at(case.z, case.valid, cols, rows) - [0.0, 50.0, 0.0]
    line = Line(np.column_stack([to_world(case.geotransform, cols, rows), z]), hard=True)
    bad = ConstraintCase("far line", case.z, case.valid, case.geotransform, case.tolerance, (line,))
    with pytest.raises(InputError, match=f"feature 1: .*row 30, column {seam}, on a tile seam"):
        tiled(bad, TILE_SIZE)


def test_a_dem_with_nodata_is_refused_in_tiles():
    case = fractal_case(1, ())
    valid = case.valid.copy()
    valid[40, 40] = False
    holed = ConstraintCase("holed", case.z, valid, case.geotransform, case.tolerance, case.lines[:1])
    with pytest.raises(InputError, match="without nodata.*1 nodata cells.*leave TILE_SIZE empty"):
        tiled(holed, TILE_SIZE)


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


def test_the_tiled_tin_marks_the_edges_a_whole_run_marks_and_not_the_seam_helpers():
    # The lake lies over a seam crossing and the boundary takes in every seam: the helper lines
    # kept there to close the tiles' rings must not be marked.
    case = fractal_case(2, (1, 3, 5, 7))
    options = SimplifyOptions(case.tolerance, tile_size=TILE_SIZE)
    sink = MemorySink()
    run = simplify_dem(ArrayDem(case), options, sinks=[sink], constraints=case.core_constraints())
    (block,) = sink.blocks
    whole = simplify_dem(ArrayDem(case), SimplifyOptions(case.tolerance), constraints=case.core_constraints()).tin

    tiled_ends, tiled_consistent = marked_edges(block.xyz, block.triangles, block.constraint)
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
    assert block.triangle_columns()[-1] is block.constraint and len(block.constraint) == run.tin.n_triangles
