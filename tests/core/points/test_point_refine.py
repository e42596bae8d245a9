"""Greedy insertion and every point method on scattered points in real coordinates (issue 18,
part 4): projected and geographic offsets, near-collinear layouts, points duplicated to rounding
and grids, each result checked by the exact evaluator of ``tests/point_checks.py``."""

from fractions import Fraction

import numpy as np
import pytest
from point_checks import check_point_tin

from dem_simplifier.core.partition.greedy_cover import GREEDY_COVER_LIMIT
from dem_simplifier.core.points import simplify_points
from dem_simplifier.core.points.point_tin import EXACT_LIMIT
from dem_simplifier.core.points.refine import greedy_insertion, local_coordinates

UTM = (5e5, 4.4e6)
# name: (offset, extent); geographic degrees with an extent of about 100 m.
FRAMES = {
    "origin": ((0.0, 0.0), 5.0),
    "1e5": ((1e5, 1e5), 5.0),
    "utm": (UTM, 5.0),
    "1e7": ((1e7, 1e7), 5.0),
    "degrees": ((10.5, 45.25), 1e-3),
}
TOLERANCE = 0.1


def _layout(kind, n, rng, extent):
    if kind == "random":
        return rng.uniform(0, extent, (n, 2))
    if kind == "near_collinear":
        along = np.sort(rng.uniform(0, extent, n))
        across = rng.uniform(-1e-8, 1e-8, n) * extent
        return np.column_stack([0.8 * along - 0.6 * across, 0.6 * along + 0.8 * across])
    if kind == "duplicated":
        return rng.uniform(0, extent, (n - n // 3, 2))
    side = int(np.sqrt(n))
    return np.stack(np.meshgrid(np.arange(side), np.arange(side)), axis=-1).reshape(-1, 2) * (extent / side)


def points(kind, frame, n, seed):
    """``n`` points of a layout in a frame, on a smooth surface with noise below ε.

    ``duplicated`` copies a third of the points one unit in the last place away (the next float),
    with elevations within ε/2 of the original's."""
    offset, extent = FRAMES[frame]
    rng = np.random.default_rng(seed)
    xy = _layout(kind, n, rng, extent)
    z = np.sin(3 * xy[:, 0] / extent) + 0.3 * xy[:, 1] / extent + rng.normal(0, 0.03, len(xy))
    xy = xy + offset
    if kind == "duplicated":
        copied = rng.choice(len(xy), n // 3, replace=False)
        xy = np.vstack([xy, np.nextafter(xy[copied], np.inf if seed % 2 else -np.inf)])
        z = np.concatenate([z, z[copied] + rng.uniform(-TOLERANCE / 2, TOLERANCE / 2, len(copied))])
    return xy[:, 0], xy[:, 1], z


def methods_for(kind, n):
    accepted = ["auto", "refinement"]
    accepted += ["exact"] if n <= EXACT_LIMIT else []
    accepted += ["greedy_cover"] if n <= GREEDY_COVER_LIMIT else []
    accepted += ["partition"] if kind == "grid" else []
    return accepted


CASES = [
    (kind, frame, n, method)
    for kind, sizes in (("random", (9, 60)), ("near_collinear", (9, 40)), ("duplicated", (9, 45)), ("grid", (9, 64)))
    for frame in FRAMES
    for n in sizes
    for method in methods_for(kind, n)
]


@pytest.mark.parametrize("kind, frame, n, method", CASES, ids=["-".join(map(str, case)) for case in CASES])
def test_every_method_fits_points_in_real_coordinates(kind, frame, n, method):
    for seed in range(2):
        x, y, z = points(kind, frame, n, seed)

        tin = simplify_points(x, y, z, TOLERANCE, method=method)

        assert check_point_tin(x, y, z, tin.vertices, tin.triangles, TOLERANCE) == []


def _greedy_tin(x, y, z, tolerance):
    xy = np.column_stack([x, y])
    vertex_ids, triangles = greedy_insertion(xy, z - tolerance, z + tolerance)
    return vertex_ids, np.column_stack([xy[vertex_ids], z[vertex_ids]]), triangles


@pytest.mark.parametrize("seed", range(6))
def test_forty_points_five_metres_across_at_utm_offsets(seed):
    # Issue 18 part 4: these failed 6/6 with "internal error ... measured 0.45 against ε = 0.1":
    # Qhull, on the uncentred coordinates, dropped points the refinement took for vertices.
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 5, (40, 2)) + UTM
    z = rng.normal(0, 1, 40)

    vertex_ids, vertices, triangles = _greedy_tin(xy[:, 0], xy[:, 1], z, TOLERANCE)

    assert check_point_tin(xy[:, 0], xy[:, 1], z, vertices, triangles, TOLERANCE) == []
    assert np.array_equal(np.unique(triangles), np.arange(len(vertex_ids)))  # every vertex is used
    tin = simplify_points(xy[:, 0], xy[:, 1], z, TOLERANCE, method="refinement")
    assert tin.max_error <= TOLERANCE


@pytest.mark.parametrize("frame", [f for f in FRAMES if f != "origin"])
def test_local_coordinates_keep_the_layout_exactly_far_from_the_origin(frame):
    offset, extent = FRAMES[frame]
    xy = np.random.default_rng(3).uniform(0, extent, (30, 2)) + offset

    local = local_coordinates(xy)

    assert 0.5 <= np.ptp(local, axis=0).max() < 1.0 and np.abs(local).max() <= 0.5
    # Every difference between points is the input's times one power of two, to the last bit.
    ratios = {
        (Fraction(float(local[i, k])) - Fraction(float(local[0, k])))
        / (Fraction(float(xy[i, k])) - Fraction(float(xy[0, k])))
        for i in range(1, len(xy))
        for k in (0, 1)
    }
    assert len(ratios) == 1
    (ratio,) = ratios
    power = ratio.numerator * ratio.denominator
    assert 1 in (ratio.numerator, ratio.denominator) and power & (power - 1) == 0


def _duplicated_pair(seed, shift):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 5, (30, 2))
    z = rng.normal(0, 1, 30)
    copied = int(rng.integers(30))
    return np.vstack([xy, np.nextafter(xy[copied], np.inf)]), np.append(z, z[copied] + shift), copied


@pytest.mark.parametrize("seed", range(4))
def test_points_qhull_merges_are_checked_like_any_other_point(seed):
    # A copy one unit in the last place away is merged by Qhull even in local coordinates
    # (Delaunay.coplanar): it is no vertex, and is measured in the triangle it is in.
    xy, z, _ = _duplicated_pair(seed, TOLERANCE / 4)

    vertex_ids, vertices, triangles = _greedy_tin(xy[:, 0], xy[:, 1], z, TOLERANCE)

    assert check_point_tin(xy[:, 0], xy[:, 1], z, vertices, triangles, TOLERANCE) == []
    assert np.array_equal(np.unique(triangles), np.arange(len(vertex_ids)))


@pytest.mark.parametrize("seed", range(4))
def test_merged_points_that_need_their_own_vertex_are_refused_by_name(seed):
    # The copy's elevation is 1.5 ε from the original's: no single vertex serves both, and Qhull
    # cannot separate them; the old code returned a TIN 0.05 outside ε at the copy.
    xy, z, copied = _duplicated_pair(seed, 1.5 * TOLERANCE)

    with pytest.raises(
        ValueError, match=r"closer to another point than the triangulation separates.*merge such points"
    ):
        simplify_points(xy[:, 0], xy[:, 1], z, TOLERANCE, method="refinement")
    with pytest.raises(ValueError, match=repr(float(xy[copied, 0])).replace(".", r"\.")):
        greedy_insertion(xy, z - TOLERANCE, z + TOLERANCE)


@pytest.mark.parametrize("across, seeds", [(1e-15, range(4)), (1e-13, [1])])
def test_points_on_a_line_to_within_rounding_are_refused(across, seeds):
    # Not exactly collinear (merge_points accepts them), but closer to a line than Qhull decides:
    # at 1e-15 it raised a raw QhullError, at 1e-13 it returned overlapping triangles.
    for seed in seeds:
        rng = np.random.default_rng(seed)
        along = np.sort(rng.uniform(0, 5, 40))
        offset = rng.uniform(-across, across, 40) * 5
        x, y = 0.8 * along - 0.6 * offset, 0.6 * along + 0.8 * offset
        z = np.sin(0.6 * x) + rng.normal(0, 0.05, 40)

        with pytest.raises(ValueError, match="collinear or cocircular to within rounding"):
            simplify_points(x, y, z, TOLERANCE, method="refinement")


@pytest.mark.parametrize("seed", range(4))
def test_a_grid_with_noise_in_its_last_digits_is_refused_with_advice_that_works(seed):
    # Four units in the last place of jitter make Qhull's fans of nearly cocircular points overlap
    # in exact arithmetic (the old code: "internal error"); rounding the coordinates, as the
    # message advises, gives an exact grid that triangulates.
    rng = np.random.default_rng(seed)
    grid = np.stack(np.meshgrid(np.arange(20), np.arange(20)), axis=-1).reshape(-1, 2) * 2.5
    xy = grid + rng.choice([-1, 0, 1], grid.shape) * 4 * np.spacing(50.0)
    z = np.sin(xy[:, 0] / 5) + rng.normal(0, 0.02, len(xy))

    with pytest.raises(ValueError, match="cocircular to within rounding.*round the coordinates"):
        simplify_points(xy[:, 0], xy[:, 1], z, TOLERANCE, method="refinement")
    rounded = np.round(xy, 3)
    tin = simplify_points(rounded[:, 0], rounded[:, 1], z, TOLERANCE, method="refinement")
    assert check_point_tin(rounded[:, 0], rounded[:, 1], z, tin.vertices, tin.triangles, TOLERANCE) == []


def test_refinement_keeps_near_collinear_points_one_tenth_micrometre_off_a_line():
    # Issue 18 part 4: 1e-7 off a line of extent 10 is a valid TIN of slivers.
    rng = np.random.default_rng(1)
    x = np.linspace(0, 10, 30)
    y = 0.5 * x + rng.uniform(-1e-7, 1e-7, 30)
    z = rng.normal(0, 1, 30)

    tin = simplify_points(x, y, z, TOLERANCE, method="refinement")

    assert check_point_tin(x, y, z, tin.vertices, tin.triangles, TOLERANCE) == []


def _hard_layout(kind, rng):
    if kind == "clusters":  # five clusters a billionth of the extent across
        centres = rng.uniform(0, 50, (5, 2))
        return centres[rng.integers(0, 5, 200)] + rng.normal(0, 5e-8, (200, 2))
    if kind == "jittered_grid":
        grid = np.stack(np.meshgrid(np.arange(14), np.arange(14)), axis=-1).reshape(-1, 2) * 3.5
        return grid + rng.choice([-1, 0, 1], grid.shape) * rng.integers(1, 5) * np.spacing(50.0)
    along = np.sort(rng.uniform(0, 50, 200))
    across = rng.uniform(-1, 1, 200) * 50 * 10.0 ** rng.uniform(-15, -7)
    return np.column_stack([0.8 * along - 0.6 * across, 0.6 * along + 0.8 * across])


@pytest.mark.parametrize("frame", ["origin", "utm", "degrees"])
@pytest.mark.parametrize("kind", ["clusters", "jittered_grid", "nearly_on_a_line"])
def test_refinement_is_never_silently_wrong_on_degenerate_layouts(kind, frame):
    # Either a TIN the exact check accepts, or a refusal that names the degeneracy: never an
    # internal error, a raw QhullError, or a wrong TIN.
    offset, extent = FRAMES[frame]
    for seed in range(3):
        rng = np.random.default_rng(seed)
        xy = _hard_layout(kind, rng) * (extent / 5.0) / 10 + offset
        z = np.sin(xy[:, 0] - offset[0]) + rng.normal(0, 0.02, len(xy))
        try:
            tin = simplify_points(xy[:, 0], xy[:, 1], z, TOLERANCE, method="refinement")
        except ValueError as refusal:
            assert "closer to another point" in str(refusal) or "to within rounding" in str(refusal)
            continue
        assert check_point_tin(xy[:, 0], xy[:, 1], z, tin.vertices, tin.triangles, TOLERANCE) == []
