"""Property tests of constrained runs (issue 22): random breaklines, lakes and boundaries on
generated terrains (tests/constraint_cases.py) through ``simplify_dem(..., constraints=...)``, and
the real case, the Front Range's river and lake; every TIN judged by the independent checks of
tests/constraint_checks.py, from its world coordinates and the constraints as the user drew them.

The only refusals allowed are the documented ones that random constraints can call for, each
where the checks' own geometry agrees: a line with no part on the DEM, or too short a part to
keep two points after snapping, and a lake with no z and no valid cell centre inside.  A few
dozen derandomized examples keep the module to seconds.
"""

import re
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from constraint_cases import ArrayDem, constraint_cases, front_range_case  # noqa: E402
from constraint_checks import (  # noqa: E402
    assert_boundary_followed,
    assert_breaklines_honoured,
    assert_flat,
    cells_inside,
    counted_error,
    length_inside,
    off_dem_line_vertices,
)
from hypothesis import given, note, settings  # noqa: E402
from hypothesis.configuration import set_hypothesis_home_dir  # noqa: E402

from dem_simplifier.core.dem_options import SimplifyOptions  # noqa: E402
from dem_simplifier.core.dem_tin import simplify_dem  # noqa: E402
from dem_simplifier.core.errors import InputError  # noqa: E402

# Hypothesis keeps caches even without an example database: in build/, which git ignores.
set_hypothesis_home_dir(Path(__file__).resolve().parents[3] / "build" / "hypothesis")
EXAMPLES = settings(max_examples=30, deadline=None, derandomize=True, database=None, print_blob=True)
REL_SLACK = 1e-9  # float rounding of the barycentric surface


def simplified(case, constraints=True):
    options = SimplifyOptions(case.tolerance)
    extra = {"constraints": case.core_constraints()} if constraints else {}
    return simplify_dem(ArrayDem(case), options, geographic=case.geographic, **extra).tin


def assert_honoured(case, tin):
    """Every constraint of ``case`` honoured by ``tin`` and the ε bound at its counted cells."""
    gt, shape = case.geotransform, case.shape
    vertices, triangles = np.asarray(tin.vertices), np.asarray(tin.triangles)
    lines = [line.coordinates for line in case.lines]
    assert_breaklines_honoured(gt, shape, vertices, triangles, lines, within=case.boundary)
    for line in case.lines:
        if line.hard and line.coordinates.shape[1] == 2:
            ids, held, expected = off_dem_line_vertices(gt, case.z, case.valid, vertices, triangles, line.coordinates)
            assert ids.size == 0, f"hard line vertices {ids} at z {held}, the DEM's {expected}"
    for lake in case.lakes:
        assert_flat(gt, case.z, case.valid, vertices, triangles, lake.rings, z=lake.z)
    if case.boundary:
        reference = simplified(case, constraints=False)
        assert_boundary_followed(gt, shape, vertices, triangles, case.boundary, reference.vertices, reference.triangles)
    lakes = [lake.rings for lake in case.lakes]
    error = counted_error(gt, case.z, case.valid, vertices, triangles, lakes, case.boundary)
    assert error.max_error <= case.tolerance * (1 + REL_SLACK), error
    assert error.n_uncovered == 0, error
    assert tin.max_error <= case.tolerance


def documented_refusal(case, error):
    """Whether ``error`` is a refusal the feature it names calls for, by the checks' geometry
    (feature ids: the lines from 1, then the lakes)."""
    message = str(error)
    named = re.match(r"(breakline|flat area) (\d+) ", message)
    if named is None:
        return False
    k = int(named.group(2)) - 1
    if named.group(1) == "breakline":
        inside = length_inside(case.geotransform, case.shape, case.lines[k].coordinates)
        if "lies entirely outside the DEM" in message:
            return inside == 0
        # Snapping moves each end by up to √2/32 of a cell: a shorter part than twice that may collapse.
        return "fewer than two distinct points" in message and inside < np.sqrt(2) / 16
    lake = case.lakes[k - len(case.lines)]
    inside, near = cells_inside(case.geotransform, case.shape, lake.rings)
    surely = inside & ~near & case.valid.ravel()
    return "holds no valid DEM cell centre" in message and lake.z is None and not surely.any()


@EXAMPLES
@given(constraint_cases())
def test_random_constraints_are_honoured_within_the_tolerance(case):
    note(f"{case.shape} ε {case.tolerance}, lines {[line.coordinates.tolist() for line in case.lines]}")
    note(f"lakes {[[ring.tolist() for ring in lake.rings] for lake in case.lakes]}, boundary {case.boundary}")
    try:
        tin = simplified(case)
    except InputError as error:
        assert documented_refusal(case, error), error
        return
    assert_honoured(case, tin)


def test_the_front_range_river_and_lake_are_honoured():
    case = front_range_case()
    assert case.lakes, "the Front Range has a basin for a lake"
    assert_honoured(case, simplified(case))
