"""Taken cells (:attr:`.refine.InitialTin.taken`) are never inserted, even farther than ε.

A tile takes its border cells (:mod:`.tiles.tile`); a triangle whose worst cell is taken inserts
its worst other cell beyond ε instead, and one farther than ε at taken cells only leaves the
refinement unconverged.  Inserting the taken cell made duplicate seam vertices and zero-area
triangles, which ended in a ZeroDivisionError of the compiled plane.  Both twins of the scans
run, and give the same TIN.
"""

import dataclasses

import numpy as np
import pytest

from dem_simplifier.core import compiled
from dem_simplifier.core.dem_options import TECHNIQUES
from dem_simplifier.core.patches.cdt import ConstrainedTriangulation
from dem_simplifier.core.tin.evaluate import evaluate_tin
from dem_simplifier.core.tin.refine import InitialTin, greedy_refinement
from dem_simplifier.core.tin.scan import doubled_areas

TOLERANCE = 1.0
SIZE = 17
SEAM_STEP = 4  # seam vertices every this many border cells, as a seam profile leaves them
TWINS = [False, pytest.param(True, marks=pytest.mark.skipif(not compiled.NUMBA_AVAILABLE, reason="needs numba"))]


def _border_ring():
    """The border cells ``(row, col)`` of a SIZE x SIZE tile, counter-clockwise in (col, row)."""
    last = SIZE - 1
    return (
        [(0, c) for c in range(last)]
        + [(r, last) for r in range(last)]
        + [(last, c) for c in range(last, 0, -1)]
        + [(r, 0) for r in range(last, 0, -1)]
    )


def _refine(z, method, taken=None, seam_z=None):
    """Refine ``z`` as a tile: seam vertices every SEAM_STEP border cells, fixed at ``seam_z``
    (their cells' elevations when None), every border cell taken, plus the cells ``taken``
    (row, col)."""
    seam = _border_ring()[::SEAM_STEP]
    rows, cols = np.array(seam).T
    taken_cells = np.zeros(z.shape, dtype=bool)
    taken_cells[[0, -1], :] = taken_cells[:, [0, -1]] = True
    for row, col in taken or []:
        taken_cells[row, col] = True
    initial = InitialTin(
        ConstrainedTriangulation.of(cols, rows, np.zeros((0, 2), np.int64)),
        z[rows, cols] if seam_z is None else seam_z,
        fixed=np.ones(len(rows), dtype=bool),
        taken=taken_cells.ravel(),
    )
    options = TECHNIQUES[method]._replace(decimate=False)._asdict()
    refinement = greedy_refinement(z, np.ones(z.shape, bool), TOLERANCE, initial=initial, **options)
    return refinement, taken_cells, len(rows)


def _max_error(z, refinement, measured):
    return evaluate_tin(
        z, measured, refinement.cols, refinement.rows, refinement.vertex_z, refinement.triangles
    ).max_error


def _check(z, refinement, taken_cells, n_seam):
    """The properties every refinement with taken cells keeps: no taken cell and no vertex twice
    among the new vertices, no flat triangle, the bound at every cell that may be inserted, and
    convergence exactly when the bound holds at the taken cells too."""
    new = refinement.rows[n_seam:] * SIZE + refinement.cols[n_seam:]
    assert not taken_cells.ravel()[new].any()
    cells = refinement.rows * SIZE + refinement.cols
    assert len(np.unique(cells)) == len(cells)
    assert (doubled_areas(refinement.cols, refinement.rows, refinement.triangles) > 0).all()
    assert _max_error(z, refinement, ~taken_cells) <= TOLERANCE
    assert refinement.converged == (_max_error(z, refinement, np.ones(z.shape, bool)) <= TOLERANCE)


@pytest.fixture
def twin(request, monkeypatch):
    monkeypatch.setattr(compiled, "enabled", request.param)


@pytest.mark.parametrize("twin", TWINS, indirect=True)
@pytest.mark.parametrize("method", ["greedy", "fit", "flip", "optimized"])
def test_a_seam_cell_beyond_the_tolerance_is_never_inserted(twin, method):
    z = np.zeros((SIZE, SIZE))
    z[0, 6] = 5.0  # between the seam vertices of columns 4 and 8, which are at 0
    z[9, 11] = 3.0
    refinement, taken_cells, n_seam = _refine(z, method)
    _check(z, refinement, taken_cells, n_seam)
    assert not refinement.converged
    assert (9, 11) in zip(refinement.rows.tolist(), refinement.cols.tolist())


@pytest.mark.parametrize("twin", TWINS, indirect=True)
@pytest.mark.parametrize("method", ["greedy", "fit", "flip", "optimized"])
def test_a_seam_vertex_beyond_the_tolerance_of_its_cell_is_not_inserted_again(twin, method):
    # A node takes the elevation of the nearest valid cell, which may be far from its own.
    z = np.zeros((SIZE, SIZE))
    seam_z = np.zeros(len(_border_ring()[::SEAM_STEP]))
    seam_z[2] = 5.0
    refinement, taken_cells, n_seam = _refine(z, method, seam_z=seam_z)
    _check(z, refinement, taken_cells, n_seam)
    assert not refinement.converged


@pytest.mark.parametrize("twin", TWINS, indirect=True)
@pytest.mark.parametrize("method", ["greedy", "fit", "flip", "optimized"])
def test_an_inner_taken_spike_is_left_and_reported(twin, method):
    z = np.zeros((SIZE, SIZE))
    z[8, 8] = 5.0
    refinement, taken_cells, n_seam = _refine(z, method, taken=[(8, 8)])
    _check(z, refinement, taken_cells, n_seam)
    assert not refinement.converged


@pytest.mark.parametrize("twin", TWINS, indirect=True)
@pytest.mark.parametrize("method", ["greedy", "fit", "flip", "optimized"])
def test_a_taken_worst_cell_gives_way_to_the_worst_insertable_one(twin, method):
    # A ridge whose highest cell is taken: its neighbours on the ridge are inserted instead and
    # bring it within the tolerance.
    z = np.zeros((SIZE, SIZE))
    z[8, 2:-2] = np.minimum(np.arange(2, SIZE - 2), np.arange(SIZE - 3, 1, -1)) * 0.5
    refinement, taken_cells, n_seam = _refine(z, method, taken=[(8, 8)])
    _check(z, refinement, taken_cells, n_seam)
    assert refinement.converged


@pytest.mark.skipif(not compiled.NUMBA_AVAILABLE, reason="needs numba")
@pytest.mark.parametrize("method", ["greedy", "optimized"])
@pytest.mark.parametrize("seed", range(3))
def test_the_twins_make_the_same_tin_around_taken_cells(monkeypatch, method, seed):
    rng = np.random.default_rng(seed)
    z = rng.normal(0.0, 2.0, (SIZE, SIZE))
    taken = [tuple(cell) for cell in rng.integers(1, SIZE - 1, (6, 2))]
    results = []
    for flag in (False, True):
        monkeypatch.setattr(compiled, "enabled", flag)
        refinement, taken_cells, n_seam = _refine(z, method, taken=taken)
        _check(z, refinement, taken_cells, n_seam)
        results.append(refinement)
    for field in dataclasses.fields(results[0]):
        assert np.array_equal(getattr(results[0], field.name), getattr(results[1], field.name)), field.name
