import dataclasses

import numpy as np
import pytest

from dem_simplifier.core.tin.evaluate import evaluate_tin, tin_at_cells


def test_a_tin_through_a_plane_fits_it_exactly():
    rows, cols = np.mgrid[0:9, 0:13]
    z = 2.0 * cols - 0.5 * rows + 3
    valid = np.ones(z.shape, bool)
    vc, vr = np.array([0, 12, 12, 0]), np.array([0, 0, 8, 8])
    result = evaluate_tin(z, valid, vc, vr, z[vr, vc], np.array([[0, 1, 2], [0, 2, 3]]))
    assert result.max_error == pytest.approx(0.0, abs=1e-12)
    assert result.n_uncovered == 0 and result.n_nodata_inside == 0
    # The diagonal's 5 centres lie on both triangles.
    assert result.triangle_n_samples.sum() == z.size + 5


def _brute_force_barycentric(corners_xy, corner_z, r, c, tolerance=1e-12):
    """The barycentric interpolation at (c, r) of a triangle, or None outside it."""
    p = np.asarray(corners_xy, dtype=float)
    m = np.array([[p[1, 0] - p[0, 0], p[2, 0] - p[0, 0]], [p[1, 1] - p[0, 1], p[2, 1] - p[0, 1]]])
    w1, w2 = np.linalg.solve(m, [c - p[0, 0], r - p[0, 1]])
    if min(w1, w2, 1 - w1 - w2) < -tolerance:
        return None
    return float(np.asarray(corner_z) @ [1 - w1 - w2, w1, w2])


def test_tin_at_cells_matches_brute_force_for_vertices_anywhere():
    rng = np.random.default_rng(11)
    shape = (12, 15)
    vc, vr = rng.uniform(-2, 16, 30), rng.uniform(-2, 13, 30)
    vz = rng.normal(size=30)
    triangles = rng.choice(30, size=(40, 3), replace=True)
    ux, uy = vc[triangles[:, 1]] - vc[triangles[:, 0]], vr[triangles[:, 1]] - vr[triangles[:, 0]]
    vx, vy = vc[triangles[:, 2]] - vc[triangles[:, 0]], vr[triangles[:, 2]] - vr[triangles[:, 0]]
    triangles = triangles[np.abs(ux * vy - uy * vx) > 0.5]
    found = {}
    for triangle, cell, surface in tin_at_cells(vc, vr, vz, triangles, shape):
        for t, k, h in zip(triangle.tolist(), cell.tolist(), surface.tolist()):
            assert (t, k) not in found, "each (triangle, cell) pair is reported once"
            found[t, k] = h
    expected = {}
    for t, tri in enumerate(triangles):
        for r in range(shape[0]):
            for c in range(shape[1]):
                h = _brute_force_barycentric(np.column_stack([vc[tri], vr[tri]]), vz[tri], r, c, tolerance=-1e-7)
                if h is not None:
                    expected[t, r * shape[1] + c] = h
    # Centres within 1e-7 of an edge may go either way; every other one must agree.
    assert set(expected) <= set(found)
    for key, h in expected.items():
        assert found[key] == pytest.approx(h, abs=1e-9)
    for key in set(found) - set(expected):
        t, k = key
        tri = triangles[t]
        assert (
            _brute_force_barycentric(np.column_stack([vc[tri], vr[tri]]), vz[tri], *divmod(k, shape[1]), tolerance=1e-7)
            is not None
        )


def test_errors_match_a_brute_force_evaluation():
    rng = np.random.default_rng(5)
    z = rng.normal(size=(7, 9))
    valid = np.ones(z.shape, bool)
    vc, vr = np.array([0, 8, 8, 0, 4]), np.array([0, 0, 6, 6, 3])
    triangles = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    result = evaluate_tin(z, valid, vc, vr, z[vr, vc], triangles)
    expected = np.zeros(len(triangles))
    for t, tri in enumerate(triangles):
        for r in range(7):
            for c in range(9):
                surface = _brute_force_barycentric(np.column_stack([vc[tri], vr[tri]]), z[vr[tri], vc[tri]], r, c)
                if surface is not None:
                    expected[t] = max(expected[t], abs(surface - z[r, c]))
    np.testing.assert_allclose(result.triangle_max_error, expected, atol=1e-12)
    assert result.max_error == pytest.approx(expected.max())


def test_uncovered_samples_and_nodata_inside_are_counted():
    z = np.zeros((5, 5))
    valid = np.ones(z.shape, bool)
    valid[1, 1] = False
    # One triangle over the lower-left half: the upper-right cells stay uncovered.
    result = evaluate_tin(z, valid, np.array([0, 4, 0]), np.array([0, 4, 4]), np.zeros(3), np.array([[0, 1, 2]]))
    assert result.n_nodata_inside == 1
    assert result.n_uncovered == 10


@pytest.mark.parametrize("offset, is_sample", [(0.0, True), (1e-9, True), (1 / 16, False)])
def test_a_lone_vertex_is_its_cells_sample_only_at_its_centre(offset, is_sample):
    # A centre read back from world coordinates is off by rounding; a constraint vertex by 1/16 cell or more.
    z = np.zeros((4, 4))
    valid = np.ones(z.shape, bool)
    cols = np.array([0.0, 2.0, 0.0, 3.0 + offset])
    rows = np.array([0.0, 0.0, 2.0, 3.0 - offset])
    result = evaluate_tin(z, valid, cols, rows, np.array([0.0, 0.0, 0.0, 5.0]), np.array([[0, 1, 2]]))
    assert result.max_error == (5.0 if is_sample else 0.0)
    assert result.n_uncovered == 16 - 6 - is_sample


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize("with_coverable", [False, True])
def test_coverage_counts_are_those_of_masks_of_the_grid(monkeypatch, compiled, with_coverable):
    from dem_simplifier.core import compiled as loops

    if compiled and not loops.NUMBA_AVAILABLE:
        pytest.skip("numba is not installed")
    monkeypatch.setattr(loops, "enabled", compiled)
    rng = np.random.default_rng(3)
    z = rng.normal(size=(8, 11))
    valid = rng.random(z.shape) < 0.8
    coverable = valid | (rng.random(z.shape) < 0.5) if with_coverable else None
    # Two triangles over part of the grid; a vertex repeated, and two vertices of no triangle.
    vc, vr = np.array([0, 7, 1, 7, 7, 10, 9]), np.array([0, 1, 6, 7, 7, 0, 6])
    triangles = np.array([[0, 1, 2], [1, 3, 2]])
    result = evaluate_tin(z, valid, vc, vr, rng.normal(size=7), triangles, coverable=coverable)
    inside = np.zeros(z.shape, bool)
    for tri in triangles:
        for r in range(z.shape[0]):
            for c in range(z.shape[1]):
                if _brute_force_barycentric(np.column_stack([vc[tri], vr[tri]]), np.zeros(3), r, c) is not None:
                    inside[r, c] = True
    vertex = np.zeros(z.shape, bool)
    vertex[vr, vc] = True
    assert result.n_outside_triangles == np.count_nonzero(valid & ~inside)
    assert result.n_uncovered == np.count_nonzero(valid & ~inside & ~vertex) < result.n_outside_triangles
    not_coverable = np.count_nonzero(inside & ~valid & ~(valid if coverable is None else coverable))
    assert result.n_not_coverable == not_coverable > 0
    assert 0 < result.n_nodata_inside


def test_the_evaluation_does_not_depend_on_its_batches(monkeypatch):
    from scipy.spatial import Delaunay

    from dem_simplifier.core import compiled as loops
    from dem_simplifier.core.tin import evaluate
    from dem_simplifier.core.tin.scan import doubled_areas

    monkeypatch.setattr(loops, "enabled", False)
    rng = np.random.default_rng(7)
    z = rng.normal(size=(41, 53))
    valid = rng.random(z.shape) < 0.9
    cols, rows = rng.integers(0, 53, 120), rng.integers(0, 41, 120)
    triangles = Delaunay(np.column_stack([cols, rows]).astype(float), qhull_options="QJ").simplices
    triangles = triangles[doubled_areas(cols, rows, triangles) != 0]

    def evaluated(max_rows):
        monkeypatch.setattr(evaluate, "MAX_ROWS_PER_BATCH", max_rows)
        return evaluate_tin(z, valid, cols, rows, z[rows, cols] + 0.1, triangles)

    expected = evaluated(1 << 15)
    for max_rows in (1, 7, 60):  # a batch per triangle, and batches of a few
        actual = evaluated(max_rows)
        for name in (field.name for field in dataclasses.fields(expected)):
            np.testing.assert_array_equal(getattr(actual, name), getattr(expected, name), err_msg=name)
