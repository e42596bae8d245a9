"""Which z the conforming stage forces at vertices on counted cells, and what a refusal names.

A soft line's points are free: where forced points inserted before them (a lake's shore) moved
the surface, they take the DEM's z instead of being refused.  A refused z names the constraint
that forced it: the hard line with Z, not a line without Z through the same vertex.  (No z a
flat area forces is ever refused: the cells in or on its triangles are not counted.)
"""

import numpy as np
import pytest
from constraint_cases import ArrayDem, ConstraintCase, Lake, Line, to_world
from constraint_checks import assert_breaklines_honoured, assert_flat, counted_error, grid_points
from terrain import GEOTRANSFORM

from dem_simplifier.core.constraints.lines import Breakline, Constraints
from dem_simplifier.core.dem_options import SimplifyOptions
from dem_simplifier.core.dem_tin import simplify_dem
from dem_simplifier.core.errors import InputError

SIDE = 17
TOLERANCE = 1.0
# The lake: a square of cells 4..9 x 4..12.
LAKE_COLS, LAKE_ROWS = np.array([4.0, 9.0, 9.0, 4.0]), np.array([4.0, 4.0, 12.0, 12.0])


def plane():
    """A tilted plane: the run's TIN of it is two triangles, whose surface the lake's shore
    points at the lake's z pull far from the DEM."""
    rows, cols = np.mgrid[0:SIDE, 0:SIDE]
    return 100.0 + 4.0 * cols + 1.0 * rows


@pytest.mark.parametrize("lake_z", [None, 0.0])
@pytest.mark.parametrize("end_col", [10, 12, 15])
def test_a_soft_line_from_a_lake_to_a_counted_cell_centre_is_honoured_not_refused(lake_z, end_col):
    """The soft line runs from inside the lake to the centre of a counted cell; its end is
    inserted on a surface that the shore's points (at the lake's z: by default the lowest DEM
    value inside, 120, or 0) pulled 3 to 124 below the DEM there.  It was refused as "the
    breakline of feature 1 has z …"; free, it takes the DEM's z."""
    z = plane()
    case = ConstraintCase(
        "plane",
        z,
        np.ones(z.shape, dtype=bool),
        GEOTRANSFORM,
        TOLERANCE,
        lines=(Line(to_world(GEOTRANSFORM, [6.5, end_col], [8.0, 8.0]), hard=False),),
        lakes=(Lake((to_world(GEOTRANSFORM, LAKE_COLS, LAKE_ROWS),), lake_z),),
    )
    tin = simplify_dem(ArrayDem(case), SimplifyOptions(TOLERANCE), constraints=case.core_constraints()).tin
    vertices, triangles = np.asarray(tin.vertices), np.asarray(tin.triangles)
    gt, lake = case.geotransform, case.lakes[0].rings
    assert_breaklines_honoured(gt, z.shape, vertices, triangles, [line.coordinates for line in case.lines])
    assert_flat(gt, z, case.valid, vertices, triangles, lake, z=lake_z)
    error = counted_error(gt, z, case.valid, vertices, triangles, [lake])
    assert error.n_uncovered == 0 and error.max_error <= TOLERANCE
    points = grid_points(gt, vertices)
    (end,) = np.flatnonzero(np.all(np.abs(points - [end_col, 8.0]) < 1e-9, axis=1))
    assert abs(vertices[end, 2] - z[8, end_col]) <= TOLERANCE


def _whole_run(z, constraints):
    return simplify_dem(
        ArrayDem(ConstraintCase("plane", z, np.ones(z.shape, dtype=bool), GEOTRANSFORM, TOLERANCE)),
        SimplifyOptions(TOLERANCE),
        constraints=constraints,
    )


@pytest.mark.parametrize("with_z_first", [False, True])
def test_a_hard_line_with_z_is_named_where_it_crosses_one_without(with_z_first):
    """Line 9 has Z 30 above the plane; line 7, without Z, crosses it at the centre of cell
    (8, 8), where the crossing takes line 9's Z.  The refusal names line 9 (it named line 7)."""
    z = plane()
    without = Breakline(7, np.array([0.0, 16.0]), np.array([8.0, 8.0]), None, True)
    ends = np.array([0.5, 15.5])
    with_z = Breakline(9, np.array([8.0, 8.0]), ends, 100.0 + 4.0 * 8 + ends + 30.0, True)
    lines = (with_z, without) if with_z_first else (without, with_z)
    with pytest.raises(InputError, match=r"^hard breakline 9 has z 170 at the centre of cell \(row 8, col 8\), 30 "):
        _whole_run(z, Constraints(breaklines=lines))
