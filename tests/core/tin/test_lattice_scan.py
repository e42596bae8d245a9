import numpy as np
import pytest

from dem_simplifier.core.tin.lattice_scan import Lattice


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
