"""Smallest surface area within the intervals (Lubiw & Stroud #3, Section 5), as a second-order
cone program.

With x, y fixed, the area of triangle T is ``½ ||(p2 - p1) × (p3 - p1)||``, a norm of a vector
linear in z; equivalently ``a_T sqrt(1 + ||g_T||²)`` with ``a_T`` its area in x, y and ``g_T``
its gradient.  One variable ``s_T`` per triangle bounds it through the cone
``||(a_T g_T, a_T)|| <= s_T``, and minimising ``Σ s_T`` over ``lo <= z <= hi`` minimises the
surface area: a convex program that Clarabel solves to its tolerance (an exact optimum up to
that tolerance).  The same program over the segments of a profile is the shortest 1.5D path of
Theorem 1.
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ..hints import IsCancelled
from .socp import solve_cone_program
from .tiled_programs import MAX_TILE_ELEMENTS, box_rows, check_program_inputs, gradient_cone_rows, solve_in_tiles
from .triangles import Gradients

PURPOSE = "the smallest surface area"


@dataclass(frozen=True)
class AreaResult:
    """Elevations of smallest surface area.

    Attributes
    ----------
    z : ndarray of float64, shape (n,)
        Inside the intervals.
    area : float
        The surface area of the kept elements for ``z``, in squared length units.
    n_tiles : int
        1: the optimum of the whole program; more: tiles with fixed seams (see :mod:`.tiled_programs`).
    """

    z: np.ndarray
    area: float
    n_tiles: int


def smallest_area(
    gradients: Gradients,
    lo: ArrayLike,
    hi: ArrayLike,
    start: ArrayLike,
    is_cancelled: Optional[IsCancelled] = None,
    max_tile_elements: int = MAX_TILE_ELEMENTS,
) -> AreaResult:
    """Minimise the surface area over ``lo <= z <= hi`` (Section 5).

    Parameters
    ----------
    gradients : Gradients
        Of the TIN's triangles with an area (:func:`~.triangles.triangle_gradients`), or of a
        profile's segments.
    lo, hi : ndarray, shape (n,)
    start : ndarray, shape (n,)
        Elevations of the vertices that do not move (zero-width intervals, vertices of no kept
        element, a tile's seams).
    is_cancelled : callable() -> bool, optional
        Polled between the solver's iterations.
    max_tile_elements : int
        Larger programs are solved in overlapping tiles.

    Returns
    -------
    AreaResult

    Raises
    ------
    InputError
        If ``lo``, ``hi`` or ``start`` is not one finite value per vertex of ``gradients``, some
        lo > hi, or ``max_tile_elements`` is not a whole number >= 1 (see
        :func:`~.tiled_programs.check_program_inputs`); :class:`~.socp.ConeSolverError` if the solver fails.
    """
    lo, hi, start = check_program_inputs(gradients, lo, hi, start, max_tile_elements)
    z, n_tiles = solve_in_tiles(
        gradients,
        lo,
        hi,
        start,
        lambda problem: _solve_tile(gradients, problem, is_cancelled),
        max_tile_elements,
        is_cancelled,
    )
    return AreaResult(z=z, area=float(gradients.surface(z).sum()), n_tiles=n_tiles)


def _solve_tile(gradients, problem, is_cancelled):
    """One tile's program over ``x = (δ, s)``: ``min Σ s`` with the area cones and the box."""
    n, m = problem.n_variables, len(problem.elements)
    weight = gradients.measure[problem.elements]
    weight = weight / weight.sum()  # the objective near 1 keeps the solver's tolerances relative
    box_A, box_b = box_rows(problem)
    cone_A, cone_b, dimension = gradient_cone_rows(
        problem,
        head_column=n + np.arange(m),
        head_constant=np.zeros(m),
        n_columns=n + m,
        weight=weight,
        tail=weight,
    )
    A = sp.vstack([sp.hstack([box_A, sp.csr_matrix((2 * n, m))]), cone_A]).tocsc()
    q = np.concatenate([np.zeros(n), np.ones(m)])
    solution = solve_cone_program(
        q, A, np.concatenate([box_b, cone_b]), [("nonnegative", 2 * n, 1), ("soc", dimension, m)], is_cancelled, PURPOSE
    )
    return solution.x[:n]
