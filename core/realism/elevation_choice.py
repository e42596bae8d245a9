"""Choosing elevations inside their intervals for an objective: the general interface.

:func:`choose_elevations` takes a terrain graph, its :class:`~.intervals.Intervals`, an
:class:`Objective` and a reference surface, and returns a :class:`Choice`: the chosen elevations
with the objective before and after, every other objective measured too, and whether the result
is a proven optimum.  Each objective is one solver in ``SOLVERS``.

Fewest extrema (Lubiw & Stroud's objective #1):

- minima only, or maxima only: Gray et al.'s O(n log n) optimum (:mod:`.flooding`), exact;
- both on a triangulated polygon (every vertex on the boundary): the O(n^4) dynamic program of
  Theorem 3 over the values of Claim 4 (:mod:`.polygon`), exact, up to ``POLYGON_DP_MAX_VERTICES``;
- both on a general TIN or raster, an NP-hard problem (Gray et al.): a heuristic that alternates
  the two exact half-problems, each starting from the previous result so that it undoes little
  of it, and keeps the best terrain seen.  Its gap to the optimum is measured in the tests and
  the README.

Fewest coplanar patches and bends (#2, :mod:`.coplanar`), strongly NP-complete (Theorem 6):
Theorem 5's 5-approximation on a strip triangulation, the region-growing heuristic on any TIN;
the terrain with the fewest patches among theirs and the input is kept.

Smallest surface area (#3, :mod:`.area`) and least maximum steepness (#4, :mod:`.steepness`):
second-order cone programs solved by Clarabel, exact up to the solver's tolerance when they fit
one program, block-coordinate steps over overlapping tiles above (:mod:`.tiled_programs`); steepness is
minimised lexicographically to its second level.  Triangles without area are left out of these
objectives and counted.
"""

from dataclasses import dataclass
from enum import Enum
from typing import Optional, Union

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..hints import IsCancelled
from .area import smallest_area
from .checks import check_node_shape, check_points, check_triangles, node_values
from .coplanar import count_patches, fewest_bends_strip, flat_tolerance, grow_patches, strip_order
from .extrema import count_extrema
from .flooding import maxima_sweep, minima_sweep
from .graph import TerrainGraph, check_graph
from .intervals import Intervals
from .polygon import fewest_extrema_polygon, polygon_order
from .socp import cone_solver
from .steepness import least_steep
from .terrain_measures import TerrainMeasures, measure_terrain, slope_degrees
from .triangles import tin_geometry

# Theorem 3's O(n^4) table stays small enough up to here.
POLYGON_DP_MAX_VERTICES = 24
# Rounds of the alternating heuristic (each an exact minima or maxima pass).
ALTERNATING_ROUNDS = 6


class Objective(str, Enum):
    """What "realistic" means: the objective the chosen elevations minimise.

    Add new objectives at the end: the Processing algorithm's ``OBJECTIVE`` enum lists them in
    this order, and models store its index.
    """

    EXTREMA = "extrema"  # local minima and maxima together (Lubiw & Stroud #1)
    MINIMA = "minima"  # local minima (pits) only (Gray et al.)
    MAXIMA = "maxima"  # local maxima (peaks) only
    PATCHES = "patches"  # coplanar patches (and bends) (#2)
    AREA = "area"  # surface area (#3)
    STEEPNESS = "steepness"  # maximum steepness (#4)

    @property
    def label(self):
        return _LABELS[self]

    @property
    def geometric(self):
        """The objective needs the vertices' x, y and the triangles."""
        return self in (Objective.PATCHES, Objective.AREA, Objective.STEEPNESS)

    @property
    def needs_cone_solver(self):
        """The objective is a second-order cone program (Clarabel)."""
        return self in (Objective.AREA, Objective.STEEPNESS)

    def of(self, measures):
        """This objective's value in a :class:`~.terrain_measures.TerrainMeasures`."""
        return getattr(measures, _MEASURE[self])

    @classmethod
    def _missing_(cls, value):
        raise InputError(
            f"the objective {value!r} is unknown: choose one of {', '.join(repr(o.value) for o in cls)} "
            "(or an Objective)"
        )


_LABELS = {
    Objective.EXTREMA: "fewest local extrema (pits and peaks)",
    Objective.MINIMA: "fewest local minima (pits)",
    Objective.MAXIMA: "fewest local maxima (peaks)",
    Objective.PATCHES: "fewest coplanar patches (and bends)",
    Objective.AREA: "smallest surface area",
    Objective.STEEPNESS: "least maximum steepness",
}
# The objectives as (key, label) pairs, in the order of the Processing algorithm's OBJECTIVE enum:
# the label capitalised, like the other algorithms' options.
OBJECTIVES = tuple((objective, objective.label[:1].upper() + objective.label[1:]) for objective in Objective)
_MEASURE = {
    Objective.EXTREMA: "n_extrema",
    Objective.MINIMA: "n_minima",
    Objective.MAXIMA: "n_maxima",
    Objective.PATCHES: "patches",
    Objective.AREA: "area",
    Objective.STEEPNESS: "max_slope_deg",
}


@dataclass(frozen=True)
class Choice:
    """Elevations chosen inside their intervals.

    Attributes
    ----------
    z : ndarray of float64
        The chosen elevations, one per node, each inside its interval.
    objective : Objective
    before, after : float
        The objective for the reference surface (clipped into the intervals) and for ``z``:
        a count of extrema or patches, an area in squared length units, or the largest slope in
        degrees.
    exact : bool
        Whether ``after`` is a proven optimum (up to the cone solver's tolerance).
    method : str
        The algorithm that chose ``z``.
    terrain_before, terrain_after : TerrainMeasures
        Every objective, for the reference and for ``z``.
    n_dropped : int
        Triangles without area, left out of the geometric objectives.
    n_tiles : int
        Cone programs solved in overlapping tiles (1: one program, or not a cone program).
    second_slope_deg : float or None
        Least steepness: the second level of the lexicographic optimum, in degrees (see
        :mod:`.steepness`).
    nothing_to_choose : bool
        Every interval has zero width: ``z`` is the input.
    """

    z: np.ndarray
    objective: Objective
    before: float
    after: float
    exact: bool
    method: str
    terrain_before: TerrainMeasures
    terrain_after: TerrainMeasures
    n_dropped: int = 0
    n_tiles: int = 1
    second_slope_deg: object = None
    nothing_to_choose: bool = False


@dataclass(frozen=True)
class Problem:
    """What a solver in ``SOLVERS`` gets: bounds and start as flat arrays (the start inside them),
    the graph, the triangles and, for the geometric objectives, their :class:`~.triangles.TinGeometry`."""

    graph: object
    lo: np.ndarray
    hi: np.ndarray
    start: np.ndarray
    triangles: object
    geometry: object
    boundary_drains: bool
    is_cancelled: object


@dataclass(frozen=True)
class Solved:
    """What a solver returns."""

    z: np.ndarray
    exact: bool
    method: str
    n_tiles: int = 1
    second_level: object = None


def choose_elevations(
    graph: TerrainGraph,
    intervals: Intervals,
    objective: Union[Objective, str],
    reference: Optional[ArrayLike] = None,
    triangles: Optional[ArrayLike] = None,
    boundary_drains: bool = False,
    is_cancelled: Optional[IsCancelled] = None,
    xy: Optional[ArrayLike] = None,
    geographic: bool = False,
) -> Choice:
    """Choose elevations inside ``intervals`` that minimise ``objective``.

    Parameters
    ----------
    graph : GridGraph or EdgeGraph
        The terrain's adjacency (see :mod:`.graph`).
    intervals : Intervals
        One interval per node (shape ``(n,)`` or the raster's shape).
    objective : Objective or str
    reference : ndarray, optional
        The surface to stay close to, clipped into the intervals (default: their midpoints).
    triangles : ndarray of int, shape (m, 3), optional
        The TIN's triangles, which let a triangulated polygon use the exact dynamic program; the
        geometric objectives need them.
    boundary_drains : bool
        Plateaus touching the boundary are neither pits nor peaks (hydrologists' convention);
        False is the papers' definition.
    is_cancelled : callable() -> bool, optional
    xy : ndarray, shape (n, 2), optional
        The vertices' positions: needed by the geometric objectives (patches, area, steepness),
        which are then also measured for every objective.
    geographic : bool
        ``xy`` are degrees (z in metres): areas and slopes are measured in metres.

    Returns
    -------
    Choice

    Raises
    ------
    InputError
        If the objective is unknown, the intervals, ``reference``, ``xy`` or ``triangles`` do
        not have one entry per node (or vertex), ``reference`` or ``xy`` is NaN or infinite at a
        valid node, a triangle names a vertex outside the graph, a geometric objective lacks
        ``xy`` or ``triangles``, the triangles overlap (:func:`~.triangles.check_triangulation`),
        Clarabel is missing for a cone program (:class:`~.socp.ConeSolverMissing`, with what to
        install) or the cone solver fails (:class:`~.socp.ConeSolverError`).
    Cancelled
    """
    objective = Objective(objective)
    valid = None if check_graph(graph).all_valid else graph.valid
    if not isinstance(intervals, Intervals):
        raise InputError(
            f"intervals must be an Intervals (see constant_intervals and uncertainty_intervals), got "
            f"{type(intervals).__name__}"
        )
    check_node_shape(intervals.lo, "intervals.lo", graph.shape)
    if reference is not None:
        reference = node_values(reference, "reference", graph.shape, valid)
    if triangles is not None:
        triangles = check_triangles(triangles, graph.n)
    if xy is not None:
        xy = check_points(xy, "xy", graph.n)
    if objective.needs_cone_solver:
        cone_solver(objective.label)
    if objective.geometric and (xy is None or triangles is None):
        raise InputError(f"{objective.label} needs the TIN's triangles and the x, y of its vertices")
    lo, hi = intervals.lo.ravel(), intervals.hi.ravel()
    start = np.clip((lo + hi) / 2 if reference is None else reference.astype(np.float64, copy=False), lo, hi)
    geometry = tin_geometry(xy, triangles, geographic) if xy is not None and triangles is not None else None
    tolerance = flat_tolerance(lo, hi)
    before = measure_terrain(graph, start, boundary_drains, geometry, tolerance)
    n_dropped = geometry.n_dropped if geometry is not None and objective.geometric else 0
    if not np.any(hi > lo):
        return Choice(
            z=start.reshape(intervals.lo.shape),
            objective=objective,
            before=_number(objective.of(before)),
            after=_number(objective.of(before)),
            exact=True,
            method="nothing to choose: every interval has zero width",
            terrain_before=before,
            terrain_after=before,
            n_dropped=n_dropped,
            nothing_to_choose=True,
        )
    problem = Problem(graph, lo, hi, start, triangles, geometry, boundary_drains, is_cancelled)
    solved = SOLVERS[objective](problem)
    z = np.clip(solved.z, lo, hi)
    after = measure_terrain(graph, z, boundary_drains, geometry, tolerance)
    second = solved.second_level
    return Choice(
        z=z.reshape(intervals.lo.shape),
        objective=objective,
        before=_number(objective.of(before)),
        after=_number(objective.of(after)),
        exact=solved.exact,
        method=solved.method,
        terrain_before=before,
        terrain_after=after,
        n_dropped=n_dropped,
        n_tiles=solved.n_tiles,
        second_slope_deg=None if second is None else slope_degrees(second),
    )


def _number(value):
    return float("nan") if value is None else float(value)


def _minima(problem):
    z, _ = minima_sweep(
        problem.graph, problem.lo, problem.hi, problem.start, problem.boundary_drains, problem.is_cancelled
    )
    return Solved(z, True, "Gray et al.'s minima sweep (optimal)")


def _maxima(problem):
    z, _ = maxima_sweep(
        problem.graph, problem.lo, problem.hi, problem.start, problem.boundary_drains, problem.is_cancelled
    )
    return Solved(z, True, "Gray et al.'s maxima sweep (optimal)")


def _extrema(problem):
    graph, triangles = problem.graph, problem.triangles
    if triangles is not None and not problem.boundary_drains and graph.n <= POLYGON_DP_MAX_VERTICES:
        try:
            polygon_order(graph.n, triangles)
        except ValueError:
            pass
        else:
            z, _ = fewest_extrema_polygon(triangles, problem.lo, problem.hi)
            return Solved(z, True, "polygon dynamic program (Lubiw & Stroud, Theorem 3; optimal)")
    z = alternate_extrema(
        graph, problem.lo, problem.hi, problem.start, problem.boundary_drains, is_cancelled=problem.is_cancelled
    )
    return Solved(z, False, "alternating minima and maxima sweeps (heuristic: both together are NP-hard)")


def alternate_extrema(graph, lo, hi, start, boundary_drains=False, rounds=ALTERNATING_ROUNDS, is_cancelled=None):
    """The heuristic for minima and maxima together: alternate Gray et al.'s exact minima and
    maxima passes, each from the previous result, and return the terrain with the fewest
    extrema seen (the start included).  The inputs are the callers' checked flat arrays (see
    :func:`~.flooding.minima_sweep`)."""
    best = np.clip(start, lo, hi)
    best_count = count_extrema(graph, best, boundary_drains).n_extrema
    z = best
    for step in range(rounds):
        passes = (minima_sweep, maxima_sweep) if step % 2 == 0 else (maxima_sweep, minima_sweep)
        for solver in passes:
            z, _ = solver(graph, lo, hi, z, boundary_drains, is_cancelled)
            count = count_extrema(graph, z, boundary_drains).n_extrema
            if count < best_count:
                best, best_count = z, count
        if best_count <= 1:
            break
    return best


def _patches(problem):
    """Fewest patches: the strip 5-approximation where it applies and region growing; the
    candidate with the fewest patches wins (the input elevations included)."""
    geometry, lo, hi = problem.geometry, problem.lo, problem.hi
    kept = geometry.gradients.corners
    tolerance = flat_tolerance(lo, hi)
    candidates = []
    order = strip_order(geometry.xy, kept)
    if order is not None:
        z = problem.start.copy()
        used = np.unique(kept)
        z[used] = fewest_bends_strip(geometry.xy, kept[order], lo, hi, problem.is_cancelled)[used]
        candidates.append((z, "strip triangulation: Lubiw & Stroud's Theorem 5 (at most 5 × the fewest bends)"))
    z = grow_patches(geometry.xy, kept, geometry.adjacency, lo, hi, problem.start, tolerance, problem.is_cancelled)
    candidates.append((z, "region growing with LP plane checks (heuristic: fewest patches is NP-hard, Theorem 6)"))
    candidates.append((problem.start, "the input elevations (no heuristic found fewer patches)"))
    patches = [count_patches(len(kept), geometry.adjacency, z, tolerance)[0] for z, _ in candidates]
    z, method = candidates[int(np.argmin(patches))]
    return Solved(z, False, method)


def _area(problem):
    result = smallest_area(problem.geometry.gradients, problem.lo, problem.hi, problem.start, problem.is_cancelled)
    return Solved(result.z, result.n_tiles == 1, _cone_method("Section 5", result.n_tiles), result.n_tiles)


def _steepness(problem):
    result = least_steep(
        problem.geometry.gradients, problem.lo, problem.hi, problem.start, is_cancelled=problem.is_cancelled
    )
    method = _cone_method("Section 6, then the second level", result.n_tiles)
    return Solved(result.z, result.n_tiles == 1, method, result.n_tiles, result.second_level)


def _cone_method(section, n_tiles):
    if n_tiles == 1:
        return f"second-order cone program (Lubiw & Stroud, {section}; Clarabel; optimal)"
    return (
        f"second-order cone programs (Lubiw & Stroud, {section}; Clarabel) over {n_tiles} overlapping tiles "
        "with fixed seams: never worse than the input, not a proven optimum"
    )


SOLVERS = {
    Objective.EXTREMA: _extrema,
    Objective.MINIMA: _minima,
    Objective.MAXIMA: _maxima,
    Objective.PATCHES: _patches,
    Objective.AREA: _area,
    Objective.STEEPNESS: _steepness,
}
