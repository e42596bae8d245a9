import numpy as np
import pytest
from scipy.spatial import Delaunay

from dem_simplifier.core import compiled
from dem_simplifier.core.tin import lattice_scan
from dem_simplifier.core.tin.lattice_scan import Lattice, scan_triangles
from dem_simplifier.core.tin.scan import doubled_areas


@pytest.mark.parametrize("stride", [1, 2, 3, 8])
def test_a_lattice_is_a_view_of_every_stride_th_row_and_column(stride):
    rng = np.random.default_rng(stride)
    z = rng.normal(size=(23, 17))
    valid, coverable, coast = (rng.random(z.shape) < share for share in (0.8, 0.9, 0.1))
    lattice = Lattice.of(z, valid, coverable, coast, stride)
    rows, cols = np.meshgrid(np.arange(0, 23, stride), np.arange(0, 17, stride), indexing="ij")
    ids = (rows // stride * lattice.ncols + cols // stride).ravel()
    np.testing.assert_array_equal(lattice.grid_cells(ids), (rows * 17 + cols).ravel())
    for grid, flat in ((z, lattice.z), (valid, lattice.valid), (coverable, lattice.coverable), (coast, lattice.coast)):
        np.testing.assert_array_equal(flat[ids], grid[rows, cols].ravel())
        # No copy of the DEM, whatever the stride: the lattices of a large DEM cost nothing.
        assert np.shares_memory(flat, grid)
    assert np.shares_memory(lattice.subsample(valid.ravel()), valid)
    np.testing.assert_array_equal(lattice.subsample(valid.ravel())[ids], valid[rows, cols].ravel())


def test_a_lattice_of_a_grid_in_another_layout_holds_the_same_cells():
    z = np.asfortranarray(np.arange(35.0).reshape(5, 7))
    lattice = Lattice.of(z, None, None, stride=2)
    assert lattice.valid is None and lattice.coverable is None and lattice.coast is None
    np.testing.assert_array_equal(lattice.z[[0, 1, 2, 3, 7, 14, 17]], z[[0, 0, 0, 0, 2, 4, 4], [0, 2, 4, 6, 0, 0, 6]])


@pytest.mark.parametrize("stride", [1, 2])
@pytest.mark.parametrize("toward_voids", [False, True])
def test_runs_scored_position_by_position_score_as_cell_by_cell(monkeypatch, stride, toward_voids):
    monkeypatch.setattr(compiled, "enabled", False)
    rng = np.random.default_rng(stride + 2 * toward_voids)
    z = rng.normal(size=(71, 83))
    valid = rng.random(z.shape) < 0.9
    coverable = valid | (rng.random(z.shape) < 0.5)
    lattice = Lattice.of(z, valid, coverable, valid & (rng.random(z.shape) < 0.3), stride)
    cols, rows = rng.integers(0, 83, 300), rng.integers(0, 71, 300)
    triangles = Delaunay(np.column_stack([cols, rows]).astype(float), qhull_options="QJ").simplices
    triangles = triangles[doubled_areas(cols, rows, triangles) != 0]
    vertex_z, taken = rng.normal(size=300), rng.random(z.size) < 0.2
    preference = (lattice.valid, taken, lattice.coast) if toward_voids else None

    def scan(min_runs, max_runs, max_cells):
        monkeypatch.setattr(lattice_scan, "MIN_RUNS_PER_POSITION", min_runs)
        monkeypatch.setattr(lattice_scan, "MAX_RUNS_PER_SCAN", max_runs)
        monkeypatch.setattr(lattice_scan, "MAX_CELLS_PER_CHUNK", max_cells)
        return scan_triangles(lattice, cols, rows, vertex_z, triangles, preference)

    expected = scan(10**9, 1 << 15, 1 << 17)  # every cell by cell
    # Position by position with ends cell by cell, in scans, chunks and batches of every size.
    for min_runs, max_runs, max_cells in ((1, 1 << 15, 1 << 17), (2, 7, 5), (16, 40, 1)):
        actual = scan(min_runs, max_runs, max_cells)
        for name in ("key", "cell", "n_coverable", "n_cells"):
            np.testing.assert_array_equal(getattr(actual, name), getattr(expected, name), err_msg=name)
