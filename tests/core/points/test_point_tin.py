"""Scattered points to an ε-TIN: every method checked by the independent evaluators."""

import numpy as np
import pytest
from partition.partition_brute_force import brute_force_size, general_position_shear, sheared
from sample_dems import FRONT_RANGE
from scipy.optimize import linprog

from dem_simplifier.core.points import simplify_points
from dem_simplifier.core.points.evaluate import evaluate_point_tin
from dem_simplifier.core.points.point_tin import EXACT_LIMIT
from dem_simplifier.core.sampling import cell_centres, read_dem, sample_points
from dem_simplifier.core.tin.evaluate import evaluate_tin


def hills(n, seed):
    rng = np.random.default_rng(seed)
    xy = rng.random((n, 2)) * 100
    return xy[:, 0], xy[:, 1], 10 * np.sin(xy[:, 0] / 20) + 0.05 * xy[:, 1]


@pytest.mark.parametrize("method", ["exact", "greedy_cover", "refinement"])
@pytest.mark.parametrize("seed", range(3))
def test_every_method_is_within_tolerance(method, seed):
    x, y, z = hills(12, seed)

    tin = simplify_points(x, y, z, 0.5, method=method)

    check = evaluate_point_tin(x, y, z, tin.vertices, tin.triangles)
    assert check.problem == "" and check.n_uncovered == 0
    assert check.max_error <= 0.5
    assert tin.method == method
    assert len(tin.triangles) == len(tin.triangle_max_error) == len(tin.slope_deg)


def test_auto_is_exact_up_to_the_limit_then_refinement():
    assert simplify_points(*hills(EXACT_LIMIT - 10, 1), 0.5).method == "exact"
    assert simplify_points(*hills(EXACT_LIMIT + 1, 1), 0.5).method == "refinement"


def test_points_sampled_from_a_dem_pass_the_raster_evaluator():
    grid = read_dem(FRONT_RANGE)
    samples = sample_points(grid, stride=3)
    tolerance = 25.0

    tin = simplify_points(samples.x, samples.y, samples.z, tolerance)

    x0, dx, _, y0, _, dy = grid.geotransform
    cols = (tin.vertices[:, 0] - x0) / dx - 0.5
    rows = (tin.vertices[:, 1] - y0) / dy - 0.5
    stride_grid = grid.z[::3, ::3]
    evaluation = evaluate_tin(stride_grid, grid.valid[::3, ::3], cols / 3, rows / 3, tin.vertices[:, 2], tin.triangles)
    assert evaluation.max_error <= tolerance
    assert evaluation.n_uncovered == 0
    assert len(tin.vertices) < len(samples.z) / 2


@pytest.mark.parametrize("stride", [2, 4])
def test_a_strided_sample_with_its_edges_is_no_sparse_lattice(stride):
    """sampledem's strided sample keeps the DEM's last row and column, one cell off the stride: on
    the full lattice they left all but 1 in stride² cells empty, and Automatic then gave five times
    as many vertices as points (11 743 for 2 257 at stride 4)."""
    samples = sample_points(read_dem(FRONT_RANGE), stride=stride, edges=True)

    tin = simplify_points(samples.x, samples.y, samples.z, 25.0)

    check = evaluate_point_tin(samples.x, samples.y, samples.z, tin.vertices, tin.triangles)
    assert check.problem == "" and check.n_uncovered == 0 and check.max_error <= 25.0
    assert len(tin.vertices) < 0.7 * len(samples.z)  # the refinement's 0.31 and 0.60 of the points
    with pytest.raises(ValueError, match="a larger stride keeps the DEM's last row and column"):
        simplify_points(samples.x, samples.y, samples.z, 25.0, method="partition")


def dem_window(first_row, size, stride=3, first_col=10):
    """Cell centres of a size x size window of the bundled DEM (degrees: a lattice whose float
    coordinates are rounded), every ``stride``-th cell."""
    grid = read_dem(FRONT_RANGE)
    rows, cols = np.meshgrid(np.arange(size) * stride + first_row, np.arange(size) * stride + first_col, indexing="ij")
    x, y = cell_centres(grid.geotransform, rows.ravel(), cols.ravel())
    return x, y, grid.z[rows.ravel(), cols.ravel()].astype(np.float64)


@pytest.mark.parametrize("method", ["exact", "greedy_cover"])
@pytest.mark.parametrize("first_row, size, tolerance", [(0, 3, 5.0), (40, 3, 5.0), (80, 4, 5.0), (40, 4, 20.0)])
def test_partition_methods_on_dem_samples_are_within_tolerance(method, first_row, size, tolerance):
    """Grid rows share a y and whole rows, columns and diagonals are collinear; in degrees they
    are so only up to rounding, which once gave sliver triangles that broke the bound (row 80)."""
    x, y, z = dem_window(first_row, size)

    tin = simplify_points(x, y, z, tolerance, method=method)

    check = evaluate_point_tin(x, y, z, tin.vertices, tin.triangles)
    assert check.problem == "" and check.n_uncovered == 0 and check.max_error <= tolerance
    p = tin.vertices[tin.triangles][:, :, :2]
    area = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
    cell = abs(x[1] - x[0]) * abs(y[size] - y[0])
    assert area.min() > 0.4 * cell  # no slivers: every triangle spans at least half a cell of the window


def test_exact_partition_of_dem_samples_passes_the_raster_evaluator():
    grid = read_dem(FRONT_RANGE)
    stride, first_row, size, tolerance = 3, 40, 4, 10.0
    x, y, z = dem_window(first_row, size, stride)

    tin = simplify_points(x, y, z, tolerance, method="exact")

    window = (slice(first_row, first_row + size * stride, stride), slice(10, 10 + size * stride, stride))
    x0, dx, _, y0, _, dy = grid.geotransform
    cols = ((tin.vertices[:, 0] - x0) / dx - 0.5 - 10) / stride
    rows = ((tin.vertices[:, 1] - y0) / dy - 0.5 - first_row) / stride
    evaluation = evaluate_tin(grid.z[window], grid.valid[window], cols, rows, tin.vertices[:, 2], tin.triangles)
    assert evaluation.n_uncovered == 0 and evaluation.max_error <= tolerance
    assert len(tin.vertices) <= 4 * tin.n_pieces


def fits_a_plane(xy, z, tolerance):
    """The test's own plane-fit decision: the least largest vertical distance to a plane (one LP
    over a, b, c and the distance t) is at most the tolerance."""
    design = np.column_stack([xy, np.ones(len(xy)), -np.ones(len(xy))])
    flipped = design * [-1, -1, -1, 1]
    result = linprog(
        [0, 0, 0, 1],
        A_ub=np.vstack([design, flipped]),
        b_ub=np.concatenate([z, -z]),
        bounds=[(None, None)] * 3 + [(0, None)],
        method="highs",
    )
    return result.status == 0 and result.fun <= tolerance


@pytest.mark.parametrize("first_row, tolerance", [(40, 5.0), (80, 5.0)])
def test_exact_partition_of_dem_samples_has_the_optimal_number_of_pieces(first_row, tolerance):
    """Theorem 6.2: the exact method's pieces are an optimal compliant partition, here against
    the plain recursion over all compliant splits on the window's integer grid (the affine image
    the method partitions, with the brute force's own shear and LP), and at most 4 vertices each."""
    x, y, z = dem_window(first_row, 3)
    col = np.round((x - x.min()) / (x.max() - x.min()) * 2)
    row = np.round((y - y.min()) / (y.max() - y.min()) * 2)
    nodes = np.column_stack([col, row])
    decided = {}

    def fits(covered, region):
        key = frozenset(covered)
        if key not in decided:
            decided[key] = fits_a_plane(nodes[sorted(key)], z[sorted(key)], tolerance)
        return decided[key]

    optimum = brute_force_size(sheared(nodes, general_position_shear(nodes)), fits)[0]

    tin = simplify_points(x, y, z, tolerance, method="exact")

    assert tin.n_pieces == optimum
    assert len(tin.vertices) <= 4 * tin.n_pieces


def test_exact_partition_of_projected_grid_samples_is_within_tolerance():
    _, _, z = dem_window(60, 3)
    row, col = np.divmod(np.arange(9), 3)
    x, y = 500000.0 + 90.0 * col, 4400000.0 - 90.0 * row  # exactly collinear rows in floats

    tin = simplify_points(x, y, z, 5.0, method="exact")

    assert evaluate_point_tin(x, y, z, tin.vertices, tin.triangles).max_error <= 5.0


def circle(n=18):
    angle = 2 * np.pi * np.arange(n) / n
    x, y = 50 + 40 * np.cos(angle), 50 + 40 * np.sin(angle)
    return x, y, 0.3 * x + 0.2 * y + 5


def integer_grid(rows, cols, seed):
    rng = np.random.default_rng(seed)
    row, col = np.divmod(np.arange(rows * cols), cols)
    return 10.0 * col, 10.0 * row, rng.integers(0, 3, rows * cols).astype(np.float64)


@pytest.mark.parametrize("method", ["exact", "greedy_cover"])
@pytest.mark.parametrize(
    "points, tolerance",
    [(hills(12, seed), 0.5) for seed in range(3)]
    + [(hills(16, 1), 2.0)]
    + [(integer_grid(3, 4, seed), 0.6) for seed in range(2)]
    + [(integer_grid(4, 4, 0), 0.6), (circle(), 0.5)],
    ids=["hills12-0", "hills12-1", "hills12-2", "hills16", "grid3x4-0", "grid3x4-1", "grid4x4", "circle"],
)
def test_stitched_partitions_have_at_most_four_vertices_per_piece(method, points, tolerance):
    """Section 1's stitching adds at most a constant factor: each piece that holds a point gives
    at most the four corners of its trapezoid (the old stitching took every hull vertex)."""
    x, y, z = points

    tin = simplify_points(x, y, z, tolerance, method=method)

    assert len(tin.vertices) <= 4 * tin.n_pieces + 4
    check = evaluate_point_tin(x, y, z, tin.vertices, tin.triangles)
    assert check.problem == "" and check.n_uncovered == 0 and check.max_error <= tolerance


@pytest.mark.parametrize("method, corners", [("exact", 4), ("greedy_cover", 6)])
def test_coplanar_points_on_a_circle_are_one_trapezoid(method, corners):
    """18 coplanar points on a circle are one piece (K_o = 3): its trapezoid's 4 corners, not the
    18-vertex hull the old stitching returned.  The greedy cover's piece has sides through two
    points of almost the same height (nearly level), so the points' box cuts it to a hexagon."""
    tin = simplify_points(*circle(), 0.5, method=method)

    assert tin.n_pieces == 1
    assert len(tin.vertices) == corners and len(tin.triangles) == corners - 2


@pytest.mark.parametrize("method", ["auto", "exact", "greedy_cover", "refinement"])
def test_a_diagonal_of_cell_centres_in_degrees_is_collinear(method):
    """Cell centres along a diagonal, in degrees with float noise: not exactly collinear as floats,
    collinear on the lattice they round to, where the partition methods work; refused as any
    collinear input is (it once gave "TIN has no triangle")."""
    k = np.arange(8)
    noise = np.random.default_rng(0).normal(0, 1e-15, (2, 8))
    x, y = 7.0 + k * 0.000833333 + noise[0], 46.0 + k * 0.000833333 + noise[1]

    with pytest.raises(ValueError, match="all points lie on one line"):
        simplify_points(x, y, np.sin(k), 0.5, method=method)


def test_duplicates_within_two_tolerances_are_merged():
    x, y, z = hills(8, 2)
    x, y, z = np.append(x, x[0]), np.append(y, y[0]), np.append(z, z[0] + 0.9)

    tin = simplify_points(x, y, z, 0.5)

    assert evaluate_point_tin(x, y, z, tin.vertices, tin.triangles).max_error <= 0.5


@pytest.mark.parametrize(
    "points, tolerance, method, message",
    [
        (([0, 1], [0, 1], [0, 0]), 1.0, "auto", "at least 3 points"),
        (([0, 1, 2, 3], [0, 1, 2, 3], [0, 1, 0, 1]), 1.0, "auto", "one line"),
        (([0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 5]), 1.0, "auto", "differ by more than 2ε"),
        (([0, 1, 0], [0, 0, 1], [0, np.nan, 0]), 1.0, "auto", "missing or non-finite"),
        (([0, 1, 0], [0, 0, 1], [0, 0, 0]), 0.0, "auto", "positive number"),
        (([0, 1, 0], [0, 0, 1], [0, 0, 0]), np.inf, "auto", "positive number"),
        (hills(EXACT_LIMIT + 1, 0), 1.0, "exact", "refinement method"),
        (([0, 1, 0], [0, 0, 1], [0, 0, 0]), 1.0, "fastest", "method is one of"),
    ],
)
def test_bad_input_is_refused_with_advice(points, tolerance, method, message):
    with pytest.raises(ValueError, match=message):
        simplify_points(*points, tolerance, method=method)


def test_evaluator_sees_errors_gaps_and_overlaps():
    x, y, z = hills(12, 4)
    tin = simplify_points(x, y, z, 0.5, method="refinement")
    raised = tin.vertices.copy()
    raised[:, 2] += 1.0

    assert evaluate_point_tin(x, y, z, raised, tin.triangles).max_error > 0.5
    assert evaluate_point_tin(x, y, z, tin.vertices, tin.triangles[:1]).n_uncovered > 0
    doubled = np.concatenate([tin.triangles, tin.triangles[:1]])
    assert "overlap" in evaluate_point_tin(x, y, z, tin.vertices, doubled).problem
