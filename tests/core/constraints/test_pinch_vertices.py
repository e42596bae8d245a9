"""Breaklines through a pinch vertex: one where two fans of triangles meet only at the vertex, as
where voids touch it from two sides (nodata mode "holes").  The walks around such a vertex
followed one fan and missed the other, and the conforming stage failed with "constraint segments
keep leaving the TIN" (issue 22).
"""

import numpy as np
import pytest
from constraint_cases import ArrayDem, ConstraintCase, Line, to_world
from constraint_checks import assert_breaklines_honoured, counted_error, grid_points
from terrain import GEOTRANSFORM, smooth_surface

from dem_simplifier.core.dem_options import SimplifyOptions
from dem_simplifier.core.dem_tin import simplify_dem
from dem_simplifier.core.patches.cdt import FlipMesh

SIDE = 9
TOLERANCE = 0.5
# The pinch: the centre of cell (row 4, col 4), between the voids at cols 3 and 5 of row 4.
PINCH = (4.0, 4.0)


def _voids_beside_a_cell():
    z = smooth_surface(SIDE, SIDE, seed=1, relief=10.0)
    valid = np.ones(z.shape, dtype=bool)
    valid[4, 3] = valid[4, 5] = False
    return z, valid


def _fans(triangles, vertex):
    """How many fans the triangles at ``vertex`` form (joined across edges at the vertex)."""
    at = [t for t in range(len(triangles)) if vertex in triangles[t]]
    fan = {t: k for k, t in enumerate(at)}
    for s in at:
        for t in at:
            if len(set(triangles[s]) & set(triangles[t])) == 2 and fan[s] != fan[t]:
                old = fan[t]
                fan = {u: fan[s] if k == old else k for u, k in fan.items()}
    return len(set(fan.values()))


def _run(method, lines):
    z, valid = _voids_beside_a_cell()
    case = ConstraintCase("voids beside a cell", z, valid, GEOTRANSFORM, TOLERANCE, lines=lines)
    options = SimplifyOptions(tolerance=TOLERANCE, method=method, nodata_mode="holes")
    tin = simplify_dem(ArrayDem(case), options, constraints=case.core_constraints()).tin
    return case, np.asarray(tin.vertices), np.asarray(tin.triangles)


def _pinch_vertex(vertices):
    (vertex,) = np.flatnonzero(np.all(np.abs(grid_points(GEOTRANSFORM, vertices) - PINCH) < 1e-9, axis=1))
    return vertex


@pytest.mark.parametrize("method", ["greedy", "optimized", "partition"])
def test_the_tin_without_lines_has_a_pinch_vertex(method):
    _, vertices, triangles = _run(method, ())
    assert _fans(triangles.tolist(), _pinch_vertex(vertices)) == 2


@pytest.mark.parametrize("method", ["greedy", "optimized", "partition"])
def test_lines_through_a_pinch_vertex_are_honoured(method):
    # A hard line down column 4 and a soft diagonal one, each from one fan to the other.
    lines = (
        Line(to_world(GEOTRANSFORM, [4.0, 4.0], [0.3, 7.7])),
        Line(to_world(GEOTRANSFORM, [2.0, 6.0], [1.0, 7.0]), hard=False),
    )
    case, vertices, triangles = _run(method, lines)
    pinch = _pinch_vertex(vertices)
    assert _fans(triangles.tolist(), pinch) == 2
    report = assert_breaklines_honoured(
        GEOTRANSFORM, case.shape, vertices, triangles, [line.coordinates for line in lines]
    )
    assert all(pinch in chain for _, _, chain in report.chains)
    error = counted_error(GEOTRANSFORM, case.z, case.valid, vertices, triangles)
    assert error.max_error <= TOLERANCE


def _bow_tie():
    """Two fans meeting only at vertex 0: (1, 2, 3) above it, (4, 5, 6) below, and a triangle
    (5, 6, 7) beyond the lower one."""
    cols = np.array([0, -2, 0, 2, 2, 0, -2, -1])
    rows = np.array([0, 2, 3, 2, -2, -3, -2, -5])
    triangles = np.array([[0, 3, 2], [0, 2, 1], [0, 6, 5], [0, 5, 4], [6, 7, 5]])
    # neighbours[t, i] is across triangles[t, i] -> triangles[t, (i + 1) % 3].
    neighbours = np.array([[-1, -1, 1], [0, -1, -1], [-1, 4, 3], [2, -1, -1], [-1, -1, 2]])
    return FlipMesh(cols, rows, triangles, neighbours)


def test_around_a_pinch_holds_both_fans_each_counter_clockwise():
    mesh = _bow_tie()
    assert mesh.pinched[0]
    for start in range(4):
        mesh.at[0] = start
        fans = mesh.around(0)
        assert sorted(fans) == [0, 1, 2, 3]
        assert fans in ([0, 1, 2, 3], [2, 3, 0, 1])
        assert all(mesh.has_edge(0, b) for b in range(1, 7)) and not mesh.has_edge(0, 7)
        # From the pinch across the lower fan, whichever fan the vertex's triangle is in.
        assert mesh.walk(0, 7) == ([(6, 5)], "end", 7)


def test_around_a_vertex_of_one_fan_is_that_fan_counter_clockwise():
    mesh = _bow_tie()
    assert not any(mesh.pinched[1:])
    assert mesh.around(2) == [1, 0] and mesh.around(5) == [3, 2, 4]
