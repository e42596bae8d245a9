"""Least maximum steepness within the intervals (Lubiw & Stroud #4, Section 6), as a second-order
cone program, and its lexicographic second level.

The steepness of triangle T is the norm of its gradient ``||(A_T, B_T)||``, linear in z inside
the norm.  Minimising one variable F with ``||g_T|| <= F`` for every T over ``lo <= z <= hi``
minimises the maximum steepness (Section 6; the gradient is substituted into the cones instead
of being three more variables per triangle with equality constraints, the same program).  Only
the steep triangles bind at the optimum, so the program is solved by active sets: the steep
triangles first, then those a relaxation's optimum makes steep, until none is steeper than the
relaxation's level, which is then the optimum (see :func:`_least_max`).

Lexicographic steepness.  In 1.5D the shortest path of Theorem 1 is lexicographically least
steep (Proposition 1: the maximum, then the second maximum, and so on, are minimal).  In 2.5D
the paper gives the maximum only; here a second program minimises the second level: the
*bottleneck* triangles, those whose cone multiplier is positive at the first optimum, have
``||g_T|| = F*`` in every optimum (complementary slackness holds between any primal and any
dual optimum), so they are held at ``<= F*`` and the maximum over the others, G, is minimised.
When the bottleneck set is exactly the set of triangles steep in every optimum, G is the second
entry of the lexicographic optimum; an interior-point solver's multipliers are maximally
complementary, which in practice finds it (on profiles the result matches Proposition 1's path,
tested).  Further levels would repeat the step; only the second is computed.
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ..hints import IsCancelled
from .socp import ConeSolverError, solve_cone_program
from .tiled_programs import MAX_TILE_ELEMENTS, box_rows, check_program_inputs, gradient_cone_rows, solve_in_tiles
from .triangles import Gradients

PURPOSE = "the least maximum steepness"
# A bottleneck's multiplier (they sum to 1) must exceed this, and its steepness be within this
# fraction of the maximum.
BOTTLENECK_MULTIPLIER = 1e-6
BOTTLENECK_TIGHTNESS = 1e-5
# Bottlenecks are held at the maximum times (1 + room): the second program then has an interior
# (a bottleneck at its least steepness may have a single feasible position), which interior-point
# solvers need; the maximum may grow by this share, far below any slope that matters.  A program
# the solver still finds infeasible is tried with the next room.
LEVEL_ROOMS = (1e-7, 1e-6, 1e-5)
# Gradient norms up to this are flat (a solver's zero): no second level below them.
FLAT_STEEPNESS = 1e-8
# Active sets: the elements at least this share of the start's steepest are in the first program,
# and those at least this share of a relaxation's level join the next one.
ACTIVE_START = 0.5
ACTIVE_SHARE = 0.8


@dataclass(frozen=True)
class SteepnessResult:
    """Elevations of least maximum steepness.

    Attributes
    ----------
    z : ndarray of float64, shape (n,)
        Inside the intervals.
    max_steepness : float
        The largest gradient norm over the kept elements for ``z`` (a tangent: dimensionless).
    second_level : float or None
        The largest gradient norm outside the bottleneck elements, minimised by the second
        program; None without a second program (``lexicographic=False``, or no element left
        outside the bottleneck).
    n_bottleneck : int
        Elements held at the maximum.
    n_tiles : int
        1: the optimum of the whole program; more: tiles with fixed seams (see :mod:`.tiled_programs`).
    second_minimised : bool
        ``second_level`` is the second program's optimum; False when it is only measured (tiles,
        or a second program the solver could not solve with any room of ``LEVEL_ROOMS``).
    """

    z: np.ndarray
    max_steepness: float
    second_level: object
    n_bottleneck: int
    n_tiles: int
    second_minimised: bool = False


def least_steep(
    gradients: Gradients,
    lo: ArrayLike,
    hi: ArrayLike,
    start: ArrayLike,
    lexicographic: bool = True,
    is_cancelled: Optional[IsCancelled] = None,
    max_tile_elements: int = MAX_TILE_ELEMENTS,
) -> SteepnessResult:
    """Minimise the maximum steepness over ``lo <= z <= hi`` (Section 6), then the second level.

    Parameters
    ----------
    gradients : Gradients
        Of the TIN's triangles with an area, or of a profile's segments.
    lo, hi, start : ndarray, shape (n,)
        Bounds, and the elevations of the vertices that do not move.
    lexicographic : bool
        Also minimise the second level (see the module docstring).
    is_cancelled : callable() -> bool, optional
    max_tile_elements : int
        Larger programs are solved in overlapping tiles (each tile lexicographically).

    Returns
    -------
    SteepnessResult

    Raises
    ------
    InputError
        As :func:`~.area.smallest_area`.
    """
    lo, hi, start = check_program_inputs(gradients, lo, hi, start, max_tile_elements)
    levels = {}

    def solve_tile(problem):
        delta, second, n_bottleneck = _solve_tile(problem, lexicographic, is_cancelled)
        levels["second"], levels["bottleneck"] = second, abs(n_bottleneck)
        levels["minimised"] = n_bottleneck >= 0 and levels.get("minimised", True)
        return delta

    z, n_tiles = solve_in_tiles(gradients, lo, hi, start, solve_tile, max_tile_elements, is_cancelled)
    steepness = gradients.steepness(z)
    maximum = float(steepness.max(initial=0.0))
    second = levels.get("second") if n_tiles == 1 else _level_below(steepness, maximum)
    return SteepnessResult(
        z=z,
        max_steepness=maximum,
        second_level=second,
        n_bottleneck=int(levels.get("bottleneck", 0)),
        n_tiles=n_tiles,
        second_minimised=n_tiles == 1 and levels.get("minimised", False) and second is not None,
    )


def _level_below(steepness, maximum):
    """The largest steepness below the maximum (by more than the bottleneck tightness), or None."""
    below = steepness[steepness < maximum * (1 - BOTTLENECK_TIGHTNESS)]
    return float(below.max()) if len(below) and maximum > FLAT_STEEPNESS else None


def _solve_tile(problem, lexicographic, is_cancelled):
    """``(δ, second level, bottleneck count)`` of one tile: ``min F``, then ``min G`` with the
    bottlenecks held at ``F*`` (see the module docstring).  A negative count: the second program
    failed, and the level is the first optimum's, measured."""
    m = len(problem.elements)
    steepness = _steepness(problem, np.zeros(problem.n_variables))
    active = steepness >= ACTIVE_START * steepness.max(initial=0.0)
    nothing_held = np.zeros(m, dtype=bool)
    delta, maximum, multiplier, active = _least_max(problem, nothing_held, 0.0, active, is_cancelled, PURPOSE)
    if not lexicographic or maximum <= FLAT_STEEPNESS:
        return delta, None, 0
    steepness = _steepness(problem, delta)
    tight = steepness >= maximum * (1 - BOTTLENECK_TIGHTNESS)
    bottleneck = tight & (multiplier > BOTTLENECK_MULTIPLIER)
    if not bottleneck.any():
        bottleneck = tight
    if bottleneck.all():
        return delta, None, int(bottleneck.sum())
    for room in LEVEL_ROOMS:
        try:
            second, level, _, _ = _least_max(
                problem,
                bottleneck,
                maximum * (1 + room) + FLAT_STEEPNESS,
                active,
                is_cancelled,
                PURPOSE + " (second level)",
            )
        except ConeSolverError:
            continue  # too thin an interior for the solver: more room
        return second, float(level), int(bottleneck.sum())
    return delta, _level_below(steepness, maximum), -int(bottleneck.sum())


def _least_max(problem, held, held_level, active, is_cancelled, purpose):
    """Minimise the largest steepness of the elements not ``held`` while the held ones stay at
    most ``held_level``, by active sets.

    Only the ``active`` elements (with every held one) are cones of the program, and only their
    vertices variables: a relaxation, whose optimum is the tile's as soon as no other element is
    steeper than it; otherwise the elements within ``ACTIVE_SHARE`` of its level join and it is
    solved again (each round adds a violated element, so the loop ends).  Returns the tile's
    ``δ``, the level, every element's cone multiplier (0 for the inactive) and the final set.
    """
    active = active | held
    if not (active & ~held).any():  # the level needs a cone: the steepest of the others
        steepness = _steepness(problem, np.zeros(problem.n_variables))
        active = active | (~held & (steepness >= ACTIVE_SHARE * steepness[~held].max()))
    while True:
        sub, columns = problem.restricted(active)
        n, m = sub.n_variables, int(active.sum())
        box_A, box_b = box_rows(sub)
        box_A = sp.hstack([box_A, sp.csr_matrix((2 * n, 1))])
        kept = held[active]
        cone_A, cone_b, dimension = gradient_cone_rows(
            sub, np.where(kept, -1, n), np.where(kept, held_level, 0.0), n + 1
        )
        solution = solve_cone_program(
            np.concatenate([np.zeros(n), [1.0]]),
            sp.vstack([box_A, cone_A]).tocsc(),
            np.concatenate([box_b, cone_b]),
            [("nonnegative", 2 * n, 1), ("soc", dimension, m)],
            is_cancelled,
            purpose,
        )
        delta = np.zeros(problem.n_variables)
        delta[columns] = solution.x[:n]
        steepness = _steepness(problem, delta)
        level = steepness[active & ~held].max(initial=0.0)
        steeper = ~active & (steepness > level * (1 + BOTTLENECK_TIGHTNESS) + FLAT_STEEPNESS)
        if not steeper.any():
            multiplier = np.zeros(len(active))
            multiplier[active] = solution.dual[2 * n + dimension * np.arange(m)]
            return delta, level, multiplier, active
        active = active | (~held & (steepness >= ACTIVE_SHARE * level))


def _steepness(problem, delta):
    m, d = problem.constant.shape
    gradient = problem.constant + (problem.linear @ delta).reshape(m, d)
    return np.sqrt(np.sum(gradient**2, axis=1))
