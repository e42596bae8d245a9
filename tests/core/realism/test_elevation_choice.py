"""The "choose elevations" interface and the heuristic for minima and maxima together."""

import numpy as np
import pytest
from realism_brute import claim4_optimum, random_polygon_triangulation, random_tin
from scipy.spatial import Delaunay

from dem_simplifier.core.realism.coplanar import flat_tolerance
from dem_simplifier.core.realism.elevation_choice import Objective, alternate_extrema, choose_elevations
from dem_simplifier.core.realism.extrema import count_extrema
from dem_simplifier.core.realism.flooding import fewest_maxima, fewest_minima
from dem_simplifier.core.realism.graph import tin_graph
from dem_simplifier.core.realism.intervals import Intervals
from dem_simplifier.core.realism.terrain_measures import measure_terrain
from dem_simplifier.core.realism.triangles import tin_geometry


def test_every_objective_chooses_inside_the_intervals_and_reports_before_and_after():
    rng = np.random.default_rng(5)
    xy = rng.random((30, 2))
    triangles = Delaunay(xy).simplices
    graph = tin_graph(30, triangles)
    reference = rng.normal(size=30)
    box = Intervals(reference - 0.5, reference + 0.5)
    for objective in Objective:
        choice = choose_elevations(graph, box, objective, reference, triangles, xy=xy)
        assert box.contains(choice.z)
        assert choice.after <= choice.before * (1 + 1e-9)
        assert choice.objective is objective and choice.method
        assert choice.after == pytest.approx(objective.of(choice.terrain_after))
        measured = measure_terrain(
            graph, choice.z, geometry=tin_geometry(xy, triangles), flat_tolerance=flat_tolerance(box.lo, box.hi)
        )
        assert measured == choice.terrain_after  # every objective, measured independently of the solver
    assert choose_elevations(graph, box, "minima", reference).exact
    assert choose_elevations(graph, box, "area", reference, triangles, xy=xy).exact


def test_geometric_objectives_need_the_triangles_and_refuse_overlaps():
    rng = np.random.default_rng(7)
    xy = rng.random((12, 2))
    triangles = Delaunay(xy).simplices
    graph, box = tin_graph(12, triangles), Intervals(np.zeros(12), np.ones(12))
    with pytest.raises(ValueError, match="needs the TIN's triangles"):
        choose_elevations(graph, box, Objective.PATCHES, triangles=triangles)
    stacked = np.vstack([xy, xy + 0.3])
    both = np.vstack([triangles, triangles + 12])
    with pytest.raises(ValueError, match="overlap"):
        choose_elevations(
            tin_graph(24, both), Intervals(np.zeros(24), np.ones(24)), Objective.AREA, triangles=both, xy=stacked
        )


def test_nothing_to_choose_and_zero_area_triangles():
    xy = np.array([[0, 0], [1, 0], [2, 0], [1, 1], [1, -1e-12]], dtype=float)
    triangles = np.array([[0, 1, 3], [1, 2, 3], [0, 4, 1]])  # the last has no area
    z = np.array([0.0, 1.0, 0.0, 2.0, 0.5])
    graph = tin_graph(5, triangles)
    fixed = choose_elevations(graph, Intervals(z, z), Objective.STEEPNESS, z, triangles, xy=xy)
    assert fixed.nothing_to_choose and np.array_equal(fixed.z, z) and "nothing to choose" in fixed.method
    assert fixed.n_dropped == 1 and fixed.before == fixed.after
    free = choose_elevations(graph, Intervals(z - 1, z + 1), Objective.STEEPNESS, z, triangles, xy=xy)
    assert free.n_dropped == 1 and free.after < free.before
    assert free.second_slope_deg is None or free.second_slope_deg <= free.after


def test_polygons_use_the_exact_program():
    rng = np.random.default_rng(6)
    triangles = random_polygon_triangulation(rng, 8)
    graph = tin_graph(8, triangles)
    lo = rng.integers(0, 4, 8).astype(float)
    choice = choose_elevations(graph, Intervals(lo, lo + 1), Objective.EXTREMA, triangles=triangles)
    assert choice.exact and "Theorem 3" in choice.method
    assert choice.after == claim4_optimum(graph, lo, lo + 1)


def test_heuristic_gap_to_the_optimum_on_small_random_tins():
    """Both kinds together are NP-hard (Gray et al.): the alternating heuristic is measured
    against brute force over Claim 4 (n <= 8).  It never does worse than either exact half on
    its own, and on these 40 TINs it misses the optimum by at most one extremum, and rarely."""
    rng = np.random.default_rng(0)
    gaps = []
    for _ in range(40):
        n = int(rng.integers(5, 9))
        graph = tin_graph(n, random_tin(rng, n))
        centre = rng.integers(0, 5, n).astype(float)
        half = rng.integers(0, 2, n).astype(float)
        lo, hi = centre - half, centre + half
        z = alternate_extrema(graph, lo, hi, centre)
        count = count_extrema(graph, z).n_extrema
        for half_solver in (fewest_minima, fewest_maxima):
            assert count <= count_extrema(graph, half_solver(graph, lo, hi, centre)[0]).n_extrema
        gaps.append(count - claim4_optimum(graph, lo, hi))
    gaps = np.array(gaps)
    assert gaps.min() >= 0 and gaps.max() <= 1 and np.mean(gaps == 0) >= 0.85
