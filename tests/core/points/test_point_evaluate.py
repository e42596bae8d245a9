"""The independent evaluator of point TINs (``core/points/evaluate.py``) against the exact one of
``tests/point_checks.py`` and against brute force: exact orientation, slivers, overlaps that the
old area identity could not see, and coordinates far from the origin (issue 18, part 4)."""

from fractions import Fraction

import numpy as np
import pytest
from point_checks import check_point_tin, exact_errors
from scipy.spatial import Delaunay

from dem_simplifier.core.partition.predicates import orientation_signs
from dem_simplifier.core.points.evaluate import evaluate_point_tin

OFFSETS = [(0.0, 0.0), (1e5, 1e5), (5e5, 4.4e6), (1e7, 1e7)]


def _exact_turn(a, b, c):
    a, b, c = ([Fraction(float(v)) for v in p] for p in (a, b, c))
    det = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return (det > 0) - (det < 0)


def _delaunay_tin(xy):
    """Delaunay triangles about the points' middle, turned counter-clockwise exactly."""
    simplices = Delaunay(xy - (xy.min(axis=0) + xy.max(axis=0)) / 2).simplices
    clockwise = np.array([_exact_turn(*xy[t]) < 0 for t in simplices])
    simplices[clockwise] = simplices[clockwise][:, ::-1]
    return simplices


def test_orientation_signs_agree_with_rational_arithmetic_on_near_collinear_triples():
    rng = np.random.default_rng(0)
    cases = []
    for offset in OFFSETS + [(10.5, 45.25)]:
        a = rng.uniform(0, 10, (200, 2)) + offset
        b = rng.uniform(0, 10, (200, 2)) + offset
        t = rng.uniform(-0.5, 1.5, (200, 1))
        on_line = a + t * (b - a)  # rounded to the nearest floats: on, or a few ulps off, the line
        nudged = np.nextafter(on_line, rng.choice([-np.inf, np.inf], on_line.shape))
        grid = np.floor(on_line)  # exactly collinear triples on integer grids too
        cases += [(a, b, on_line), (a, b, nudged), (np.floor(a), np.floor(a) + 2, np.floor(a) + 1), (a, b, grid)]
    for a, b, c in cases:
        expected = [_exact_turn(*triple) for triple in zip(a, b, c)]
        assert orientation_signs(a, b, c).tolist() == expected


@pytest.mark.parametrize("seed", range(40))
def test_a_valid_tin_of_near_collinear_points_passes(seed):
    # Issue 18 part 4: 1e-7 off a line of extent 10; the old area check (rtol=1e-9) called 13 of
    # these 40 valid TINs overlapping.
    rng = np.random.default_rng(seed)
    x = np.linspace(0, 10, 30)
    y = 0.5 * x + rng.uniform(-1e-7, 1e-7, 30)
    z = rng.normal(0, 1, 30)
    xy = np.column_stack([x, y])
    triangles = _delaunay_tin(xy)
    assert check_point_tin(x, y, z, np.column_stack([xy, z]), triangles, 1e-12) == []

    check = evaluate_point_tin(x, y, z, np.column_stack([xy, z]), triangles)

    assert check.problem == "" and check.n_uncovered == 0 and check.max_error <= 1e-12


def _surface(xy, rng):
    return np.sin(xy[:, 0] - xy[0, 0]) + 0.5 * (xy[:, 1] - xy[0, 1]) + rng.normal(0, 0.1, len(xy))


@pytest.mark.parametrize("offset", OFFSETS + [(10.5, 45.25)], ids=str)
@pytest.mark.parametrize("layout", ["random", "near_collinear", "duplicated", "grid"])
def test_errors_agree_with_exact_arithmetic(offset, layout):
    rng = np.random.default_rng(7)
    extent = 1e-3 if offset == (10.5, 45.25) else 5.0
    if layout == "grid":
        xy = np.stack(np.meshgrid(np.arange(7), np.arange(7)), axis=-1).reshape(-1, 2) * (extent / 7)
    elif layout == "near_collinear":
        along = np.sort(rng.uniform(0, extent, 40))
        xy = np.column_stack([along, 0.5 * along + rng.uniform(-1e-8, 1e-8, 40) * extent])
    else:
        xy = rng.uniform(0, extent, (40, 2))
    xy = xy + offset
    if layout == "duplicated":
        xy = np.vstack([xy, np.nextafter(xy[:10], np.inf)])
    # Vertices: a subset (hull included); the other points are measured inside the triangles.
    vertex = np.zeros(len(xy), dtype=bool)
    vertex[rng.choice(len(xy), len(xy) // 2, replace=False)] = True
    vertex[Delaunay(xy - xy.mean(axis=0)).convex_hull.ravel()] = True
    z = _surface(xy, rng)
    triangles = _delaunay_tin(xy[vertex])
    vertices = np.column_stack([xy[vertex], _surface(xy[vertex], np.random.default_rng(1))])

    check = evaluate_point_tin(xy[:, 0], xy[:, 1], z, vertices, triangles)

    assert check.problem == "" and check.n_uncovered == 0
    # The largest distance over the triangles containing each point, as rational arithmetic has it.
    exact = np.array([float(e) for e in exact_errors(xy[:, 0], xy[:, 1], z, vertices, triangles)])
    np.testing.assert_allclose(check.errors, exact, rtol=0, atol=1e-12)


def test_overlaps_the_old_area_identity_missed_are_found():
    # Two triangles crossing, no edge shared: the triangles' areas always equal the area their
    # boundary encloses (an identity), so the old check passed this.
    vertices = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [0.5, 0.5, 0], [3, 0.5, 0], [0.5, 3, 0]], dtype=float) + [
        5e5,
        4.4e6,
        0,
    ]
    crossing = np.array([[0, 1, 2], [3, 4, 5]])
    assert "cross" in evaluate_point_tin([5e5 + 0.1], [4.4e6 + 0.1], [0.0], vertices, crossing).problem

    # A fan winding twice around a vertex: six triangles of 120 degrees, no edge used twice.
    angles = np.deg2rad(np.arange(0, 720, 120) + [0, 0, 0, 60, 60, 60])
    ring = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(6)])
    fan = np.vstack([[0, 0, 0], ring])
    triangles = np.array(
        [[0, 1 + k, 1 + (k + 1) % 3] for k in range(3)] + [[0, 4 + k, 4 + (k + 1) % 3] for k in range(3)]
    )
    assert "wind" in evaluate_point_tin([0.1], [0.1], [0.0], fan, triangles).problem


def test_clockwise_and_exactly_flat_triangles_are_found_far_from_the_origin():
    base = np.array([5e5, 4.4e6, 0.0])
    clockwise = np.array([[0, 0, 0], [0, 1, 0], [1, 0, 0]]) + base
    assert "clockwise or flat" in evaluate_point_tin([], [], [], clockwise, [[0, 1, 2]]).problem
    # Collinear to the last bit (the middle point is the midpoint of two floats' exact sum).
    flat = np.array([[0, 0, 0], [2, 2, 0], [1, 1, 0]]) * np.spacing(4.4e6) + base
    assert "clockwise or flat" in evaluate_point_tin([], [], [], flat, [[0, 1, 2]]).problem
    # One unit in the last place off the line: a valid sliver.
    sliver = flat.copy()
    sliver[2, 1] = np.nextafter(sliver[2, 1], np.inf)
    assert _exact_turn(*sliver[[0, 1, 2], :2]) > 0
    assert evaluate_point_tin([], [], [], sliver, [[0, 1, 2]]).problem == ""


def test_values_in_slivers_are_exact():
    # A sliver four units in the last place wide at UTM offsets, with a point inside it: float
    # barycentric weights there are noise, the evaluator's value must be the exact interpolation.
    a = np.array([5e5 + 0.1, 4.4e6 + 0.3])
    b = a + [3.7, 1.9]
    middle, inside = a + 0.5 * (b - a), a + 0.25 * (b - a)
    c = np.array([middle[0], middle[1] + 4 * np.spacing(middle[1])])
    inside[1] += np.spacing(inside[1])
    assert _exact_turn(a, b, c) > 0
    assert min(_exact_turn(a, b, inside), _exact_turn(b, c, inside), _exact_turn(c, a, inside)) >= 0
    vertices = np.array([[*a, 0.0], [*b, 0.0], [*c, 100.0]])

    check = evaluate_point_tin([inside[0]], [inside[1]], [0.0], vertices, [[0, 1, 2]])

    (exact,) = exact_errors([inside[0]], [inside[1]], [0.0], vertices, [[0, 1, 2]])
    assert check.problem == "" and check.n_uncovered == 0
    assert exact > 1 and check.max_error == pytest.approx(float(exact), rel=1e-12)
