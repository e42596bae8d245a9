"""Surface area (Section 5) and maximum steepness (Section 6) as second-order cone programs with
Clarabel: against generic solvers on small TINs, against the 1.5D shortest path (Theorem 1,
Proposition 1) on profiles, in tiles, and when the solver stalls, is cancelled or missing."""

import sys

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial import Delaunay

from dem_simplifier.core.errors import Cancelled
from dem_simplifier.core.realism import socp
from dem_simplifier.core.realism.area import smallest_area
from dem_simplifier.core.realism.elevation_choice import Objective, choose_elevations
from dem_simplifier.core.realism.graph import tin_graph
from dem_simplifier.core.realism.intervals import Intervals
from dem_simplifier.core.realism.profile import shortest_path_profile
from dem_simplifier.core.realism.socp import ConeSolverError, ConeSolverMissing
from dem_simplifier.core.realism.steepness import least_steep
from dem_simplifier.core.realism.triangles import profile_gradients, triangle_gradients


def small_tins(seed, count, n=10):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        xy = rng.random((n, 2)) * 10
        z = rng.normal(size=n) * 3
        half = rng.random(n) * 2
        yield triangle_gradients(xy, Delaunay(xy).simplices), z, z - half, z + half, rng


def test_smallest_area_matches_a_bounded_quasi_newton_optimum():
    """The area is smooth and convex: L-BFGS-B with bounds, from three starts, finds the same
    optimum as the cone program, which is never larger."""
    for gradients, z, lo, hi, rng in small_tins(0, 6):
        result = smallest_area(gradients, lo, hi, z)
        assert np.all((result.z >= lo) & (result.z <= hi)) and result.n_tiles == 1

        def area(v):
            return gradients.surface(v).sum()  # noqa: B023 (used within this iteration)

        generic = min(
            minimize(
                area,
                np.clip(z + rng.normal(size=len(z)), lo, hi),
                method="L-BFGS-B",
                bounds=list(zip(lo, hi)),
                options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 5000},
            ).fun
            for _ in range(3)
        )
        assert result.area == pytest.approx(generic, rel=1e-7)
        assert result.area <= area(z)


def test_least_steepness_matches_a_generic_constrained_optimum():
    """min F subject to F >= ||g_T|| and the bounds, by SLSQP, against the cone program: never
    worse than the point SLSQP reaches, and equal to it within its accuracy."""
    for gradients, z, lo, hi, _ in small_tins(1, 6):
        result = least_steep(gradients, lo, hi, z)
        assert np.all((result.z >= lo) & (result.z <= hi))
        n = len(z)
        constraint = {
            "type": "ineq",
            "fun": lambda v: v[-1] - np.sqrt(np.sum(gradients.of(v[:-1]) ** 2, axis=1) + 1e-18),  # noqa: B023 (used within this iteration)
        }
        generic = minimize(
            lambda v: v[-1],
            np.r_[z, gradients.steepness(z).max() * 1.01],
            method="SLSQP",
            bounds=list(zip(lo, hi)) + [(0, None)],
            constraints=[constraint],
            options={"ftol": 1e-13, "maxiter": 2000},
        )
        reached = gradients.steepness(np.clip(generic.x[:n], lo, hi)).max()  # SLSQP may stop near the optimum
        assert result.max_steepness <= reached * (1 + 1e-6)  # the second program's room (LEVEL_ROOMS)
        assert result.max_steepness == pytest.approx(reached, rel=1e-5)
        assert result.second_level is None or result.second_level < result.max_steepness


def test_active_sets_find_the_optimum_of_the_whole_program(monkeypatch):
    """Least steepness by active sets equals the program over every triangle at once, here from
    a first set of the steepest triangle alone, which needs several rounds."""
    from dem_simplifier.core.realism import steepness

    gradients, z, lo, hi, _ = next(small_tins(7, 1, n=300))
    programs = []
    solve = steepness.solve_cone_program
    monkeypatch.setattr(
        steepness, "solve_cone_program", lambda *args, **kw: programs.append(args[3][1][2]) or solve(*args, **kw)
    )
    monkeypatch.setattr(steepness, "ACTIVE_START", 1.0)
    by_active_sets = least_steep(gradients, lo, hi, z)
    assert programs[0] == 1 < programs[1] and max(programs) < len(gradients.corners) / 4  # rounds, small programs
    monkeypatch.setattr(steepness, "ACTIVE_START", 0.0)  # every triangle in the first program
    whole = least_steep(gradients, lo, hi, z)
    assert by_active_sets.max_steepness == pytest.approx(whole.max_steepness, rel=1e-6)
    assert by_active_sets.second_level == pytest.approx(whole.second_level, rel=1e-5)


def test_profiles_give_the_shortest_path_and_its_lexicographic_steepness():
    """On a 1.5D terrain the same programs must find Theorem 1's shortest path: its length, its
    maximum steepness and (Proposition 1) its second level."""
    rng = np.random.default_rng(2)
    for _ in range(40):
        n = int(rng.integers(3, 12))
        x = np.cumsum(rng.random(n) + 0.2)
        centre = np.cumsum(rng.normal(size=n))
        half = rng.random(n)
        lo, hi = centre - half, centre + half
        gradients = profile_gradients(x)
        path = shortest_path_profile(x, lo, hi)
        assert smallest_area(gradients, lo, hi, centre).area == pytest.approx(gradients.surface(path).sum(), rel=1e-8)
        steepness = gradients.steepness(path)
        top = steepness.max()
        result = least_steep(gradients, lo, hi, centre)
        assert result.max_steepness == pytest.approx(top, rel=1e-6, abs=1e-8)
        below = steepness[steepness < top * (1 - 1e-5)]
        if top > 1e-8 and len(below):
            assert result.second_level == pytest.approx(below.max(), rel=1e-5, abs=1e-8)


def test_tiles_with_fixed_seams_never_do_worse_and_come_close():
    rng = np.random.default_rng(3)
    xy = rng.random((400, 2)) * 100
    gradients = triangle_gradients(xy, Delaunay(xy).simplices)
    z = np.sin(xy[:, 0] / 9) * 5 + rng.normal(size=400)
    lo, hi = z - 1.0, z + 1.0
    whole = smallest_area(gradients, lo, hi, z)
    tiled = smallest_area(gradients, lo, hi, z, max_tile_elements=200)
    assert tiled.n_tiles > 3 and np.all((tiled.z >= lo) & (tiled.z <= hi))
    assert whole.area <= tiled.area < gradients.surface(z).sum()
    assert tiled.area - whole.area < 0.25 * (gradients.surface(z).sum() - whole.area)
    steep_whole = least_steep(gradients, lo, hi, z)
    steep_tiled = least_steep(gradients, lo, hi, z, max_tile_elements=200)
    assert steep_whole.max_steepness <= steep_tiled.max_steepness * (1 + 1e-7)
    assert steep_tiled.max_steepness < gradients.steepness(z).max()


def test_cancel_between_solver_iterations():
    gradients, z, lo, hi, _ = next(small_tins(4, 1, n=200))
    polls = []

    def cancel_on_third_poll():
        polls.append(1)
        return len(polls) >= 3

    with pytest.raises(Cancelled):
        smallest_area(gradients, lo, hi, z, is_cancelled=cancel_on_third_poll)
    assert len(polls) >= 3


def test_a_stalled_solver_is_a_clear_error(monkeypatch):
    gradients, z, lo, hi, _ = next(small_tins(5, 1, n=60))
    monkeypatch.setattr(socp, "MAX_ITERATIONS", 2)
    with pytest.raises(ConeSolverError, match="stopped without an optimum.*MaxIterations"):
        least_steep(gradients, lo, hi, z)


def test_without_clarabel_the_cone_objectives_say_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "clarabel", None)  # import clarabel now raises ImportError
    rng = np.random.default_rng(6)
    xy = rng.random((20, 2))
    triangles = Delaunay(xy).simplices
    z = rng.normal(size=20)
    graph, box = tin_graph(20, triangles), Intervals(z - 0.5, z + 0.5)
    for objective in (Objective.AREA, Objective.STEEPNESS):
        with pytest.raises(ConeSolverMissing, match="pip install clarabel") as raised:
            choose_elevations(graph, box, objective, z, triangles, xy=xy)
        message = str(raised.value)
        assert "OSGeo4W" in message and "macOS" in message and "Debian" in message
    for objective in (Objective.EXTREMA, Objective.MINIMA, Objective.PATCHES):
        assert box.contains(choose_elevations(graph, box, objective, z, triangles, xy=xy).z)
