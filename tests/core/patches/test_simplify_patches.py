"""The partition method at DEM scale end to end (core.patches.patch_tin): the bound and coverage,
the patches it finds, and how they join the refined regions."""

import numpy as np
import pytest
from terrain import GEOTRANSFORM, TERRAINS, fractal_terrain, synthetic_city, terraced_terrain
from tin_checks import assert_within, relief

from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.patches.patch_tin import simplify_patches
from dem_simplifier.core.sampling import grid_from_array

UNIT_CELLS = (0.0, 1.0, 0.0, 0.0, 0.0, -1.0)


def _with_voids(z):
    """``z`` with a round void and a strip of nodata (-9999)."""
    z = z.copy()
    rows, cols = np.indices(z.shape)
    z[(rows - z.shape[0] // 3) ** 2 + (cols - z.shape[1] // 2) ** 2 < (z.shape[0] // 8) ** 2] = -9999
    z[:, z.shape[1] - 6 : z.shape[1] - 4] = -9999
    return z


TERRAIN_BANDS = {
    "city": lambda: synthetic_city(96, seed=1),
    "terraces": lambda: terraced_terrain(65, seed=2),
    "smooth": TERRAINS["smooth"],
    "fractal": lambda: fractal_terrain(65, seed=5),
}


@pytest.mark.parametrize("nodata_mode", ["holes", "outline", "fill"])
@pytest.mark.parametrize("name", sorted(TERRAIN_BANDS))
def test_bound_and_coverage_with_voids(name, nodata_mode):
    grid = grid_from_array(_with_voids(TERRAIN_BANDS[name]()), GEOTRANSFORM, nodata=-9999)
    tolerance = 0.01 * relief(grid)
    tin = simplify_patches(grid, tolerance, nodata_mode=nodata_mode)
    assert tin.within_tolerance and tin.method == "partition"
    assert_within(grid, tin, tolerance)


def _conforming(tin):
    """Every edge shared by at most two triangles, in opposite directions, and no vertex inside
    an edge (no T-junction); returns the number of edges between a patch triangle and another."""
    cols, rows = tin.vertex_col, tin.vertex_row
    directed = np.concatenate([tin.triangles[:, [i, (i + 1) % 3]] for i in range(3)])
    assert len(np.unique(directed, axis=0)) == len(directed)
    undirected, count = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    assert count.max() <= 2
    a, b = undirected[:, 0], undirected[:, 1]
    for v in range(len(cols)):
        cross = (cols[b] - cols[a]) * (rows[v] - rows[a]) - (rows[b] - rows[a]) * (cols[v] - cols[a])
        within = (
            (np.minimum(cols[a], cols[b]) <= cols[v])
            & (cols[v] <= np.maximum(cols[a], cols[b]))
            & (np.minimum(rows[a], rows[b]) <= rows[v])
            & (rows[v] <= np.maximum(rows[a], rows[b]))
        )
        assert not np.any((cross == 0) & within & (a != v) & (b != v)), f"T-junction at vertex {v}"
    patch = np.tile(tin.triangle_patch, 3)
    key = np.sort(directed, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    same = (key[order][1:] == key[order][:-1]).all(axis=1)
    left, right = patch[order][:-1][same], patch[order][1:][same]
    return int(np.count_nonzero((left >= 0) != (right >= 0)))


def test_no_t_junctions_between_patches_and_refined_regions():
    band = synthetic_city(64, seed=4, n_buildings=3)
    rows, cols = np.indices(band.shape)
    band[:, 40:] += 3 * np.sin(cols[:, 40:] / 3.0) * np.cos(rows[:, 40:] / 4.0)  # rough, unplanar ground
    grid = grid_from_array(band, UNIT_CELLS)
    tin = simplify_patches(grid, 0.05)
    assert_within(grid, tin, 0.05)
    assert tin.n_patches > 0 and (tin.triangle_patch < 0).any()
    assert _conforming(tin) > 0  # patch triangles do meet refined ones, along shared edges


def test_patch_triangles_are_coplanar():
    grid = grid_from_array(synthetic_city(96, seed=2), UNIT_CELLS)
    tin = simplify_patches(grid, 0.2)
    assert tin.n_patches >= 3
    for patch in np.unique(tin.triangle_patch[tin.triangle_patch >= 0]):
        corners = np.unique(tin.triangles[tin.triangle_patch == patch])
        xyz = tin.vertices[corners]
        design = np.column_stack([xyz[:, 0], xyz[:, 1], np.ones(len(xyz))])
        coefficients, *_ = np.linalg.lstsq(design, xyz[:, 2], rcond=None)
        assert np.abs(design @ coefficients - xyz[:, 2]).max() < 1e-6


def test_a_tilted_plane_with_noise_below_tolerance_is_two_triangles():
    rows, cols = np.indices((80, 120))
    band = 0.25 * cols - 0.4 * rows + 100 + np.random.default_rng(0).uniform(-0.2, 0.2, size=rows.shape)
    tin = simplify_patches(grid_from_array(band, UNIT_CELLS), 0.25)
    assert len(tin.triangles) == 2 and len(tin.vertices) == 4
    assert tin.n_patches == 1 and (tin.triangle_patch == 0).all()


@pytest.mark.parametrize("k", [2, 5, 9])
def test_k_flat_roofs_on_flat_ground_need_order_k_patches_and_vertices(k):
    band = np.zeros((90, 90))
    for i in range(k):
        r, c = 6 + 27 * (i // 3), 6 + 27 * (i % 3)
        band[r : r + 14 + i % 4, c : c + 12 + i % 3] = 10.0 + i
    tin = simplify_patches(grid_from_array(band, UNIT_CELLS), 0.1)
    assert tin.n_patches <= k + 1
    assert len(tin.vertices) <= 8 * (k + 1)


def test_cancelled_runs_return_nothing():
    grid = grid_from_array(synthetic_city(64), UNIT_CELLS)
    calls = []

    def cancel():
        calls.append(1)
        return len(calls) > 3

    with pytest.raises(Cancelled):
        simplify_patches(grid, 0.1, is_cancelled=cancel)


def test_a_failed_independent_check_raises(monkeypatch):
    import dem_simplifier.core.tin.grid_tin as tin_simplify

    grid = grid_from_array(synthetic_city(48), UNIT_CELLS)
    real = tin_simplify.evaluate_tin

    def lying(*args, **kwargs):
        result = real(*args, **kwargs)
        return type(result)(**{**result.__dict__, "max_error": 1.0})

    monkeypatch.setattr(tin_simplify, "evaluate_tin", lying)
    with pytest.raises(RuntimeError, match="independent check"):
        simplify_patches(grid, 0.1)


@pytest.mark.parametrize("tolerance", [0.0, -1.0, float("nan")])
def test_bad_tolerances_are_refused(tolerance):
    with pytest.raises(ValueError, match="tolerance"):
        simplify_patches(grid_from_array(np.zeros((8, 8)), UNIT_CELLS), tolerance)
