"""Convex objectives over a TIN's elements, solved in one piece or in overlapping tiles.

A cone program over a TIN has one variable per vertex whose elevation may move.  Up to
``MAX_TILE_ELEMENTS`` elements it is solved at once; above, the elements are sorted along the
TIN's longer side and cut into consecutive tiles of at most that many, each overlapping the
previous one by ``TILE_OVERLAP`` of its size.  Inside a tile only the vertices all of whose
elements lie in the tile move; the others, its seams, keep the elevations the previous tiles
gave them.  Each tile's optimum with fixed seams is a block-coordinate step: the objective over
the whole TIN (a sum or a maximum over elements) never grows, but the result is in general not
the global optimum, and is reported as such.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import InputError, check_cancelled
from .checks import check_count, node_bounds, node_values
from .triangles import Gradients

# Elements (triangles) of one cone program: measured to solve in a few seconds on one core
# (``make bench``), and to keep the solver's factorisation within a few hundred MB.
MAX_TILE_ELEMENTS = 50_000
# Share of a tile that overlaps the previous one.
TILE_OVERLAP = 0.25


@dataclass(frozen=True)
class TileProblem:
    """One tile's elements and variables, with its gradients as affine functions of them.

    The moving vertices ``free`` get elevations ``z[free] + unit · δ``, ``δ_lo <= δ <= δ_hi``;
    the gradient of element ``elements[i]`` is ``constant[i] + (linear @ δ)[i·d : (i+1)·d]``.
    """

    elements: np.ndarray
    free: np.ndarray
    unit: float
    linear: sp.csr_matrix
    constant: np.ndarray
    delta_lo: np.ndarray
    delta_hi: np.ndarray

    @property
    def n_variables(self):
        return len(self.free)

    def restricted(self, elements):
        """The same tile over some of its elements (a mask): their gradients, with as variables
        only the vertices they use.  Returns the :class:`TileProblem` and those variables' indices
        among this one's."""
        d = self.constant.shape[1]
        linear = self.linear[np.flatnonzero(np.repeat(elements, d))]
        used = np.unique(linear.indices)
        return TileProblem(
            elements=self.elements[elements],
            free=self.free[used],
            unit=self.unit,
            linear=linear[:, used].tocsr(),
            constant=self.constant[elements],
            delta_lo=self.delta_lo[used],
            delta_hi=self.delta_hi[used],
        ), used


def tile_problem(gradients, elements, free, z, lo, hi):
    """The :class:`TileProblem` of ``elements`` with the vertices ``free`` moving from ``z``."""
    free = np.asarray(free, dtype=np.int64)
    room = np.maximum(hi[free] - z[free], z[free] - lo[free])
    unit = float(room.max()) if len(free) and room.max() > 0 else 1.0
    column = np.full(gradients.n_vertices, -1, dtype=np.int64)
    column[free] = np.arange(len(free))
    corners, operator = gradients.corners[elements], gradients.operator[elements]
    m, d, _ = operator.shape
    constant = np.einsum("edk,ek->ed", operator, z[corners])
    moving = column[corners] >= 0  # (m, k)
    element, corner = np.nonzero(moving)
    rows = (element[:, None] * d + np.arange(d)).ravel()
    cols = np.repeat(column[corners[element, corner]], d)
    values = (operator[element, :, corner] * unit).ravel()
    linear = sp.csr_matrix((values, (rows, cols)), shape=(m * d, len(free)))
    return TileProblem(
        elements=np.asarray(elements),
        free=free,
        unit=unit,
        linear=linear,
        constant=constant,
        delta_lo=(lo[free] - z[free]) / unit,
        delta_hi=(hi[free] - z[free]) / unit,
    )


def tiles(gradients, max_elements=MAX_TILE_ELEMENTS, overlap=TILE_OVERLAP):
    """The element ids of each tile, in solving order (one tile when all fit)."""
    m = len(gradients.corners)
    if m <= max_elements:
        return [np.arange(m)]
    extent = np.ptp(gradients.centre, axis=0)
    order = np.argsort(gradients.centre[:, int(np.argmax(extent))], kind="stable")
    shared = int(overlap * max_elements)
    step = max_elements - shared
    return [order[max(0, start - shared) : start + step] for start in range(0, m, step)]


def check_program_inputs(gradients, lo, hi, start, max_elements):
    """The inputs of a cone program over ``gradients`` (:func:`~.area.smallest_area`,
    :func:`~.steepness.least_steep`) checked: ``lo``, ``hi``, ``start`` as flat float64 arrays of
    one finite value per vertex with lo <= hi, or InputError naming the problem."""
    if not isinstance(gradients, Gradients):
        raise InputError(
            "gradients must be a Gradients (see triangle_gradients and profile_gradients), got "
            f"{type(gradients).__name__}"
        )
    check_count(max_elements, "max_tile_elements", minimum=1)
    shape = (gradients.n_vertices,)
    lo, hi = node_bounds(lo, hi, shape, owner="the gradients")
    start = node_values(start, "start", shape, owner="the gradients")
    return tuple(array.astype(np.float64, copy=False) for array in (lo, hi, start))


def solve_in_tiles(gradients, lo, hi, start, solve_tile, max_elements=MAX_TILE_ELEMENTS, is_cancelled=None):
    """Apply ``solve_tile`` to every tile in turn, each from the elevations the previous left.

    Parameters
    ----------
    gradients : Gradients
    lo, hi, start : ndarray, shape (n,)
        Bounds and the starting elevations (inside them).
    solve_tile : callable(TileProblem) -> ndarray
        The tile's optimal ``δ``.
    max_elements : int
    is_cancelled : callable() -> bool, optional
        Polled between tiles (``solve_tile`` polls inside).

    Returns
    -------
    z : ndarray, shape (n,)
        Inside ``[lo, hi]``.
    n_tiles : int
    """
    z = np.clip(np.asarray(start, dtype=np.float64), lo, hi)
    movable = hi > lo
    uses = np.bincount(gradients.corners.ravel(), minlength=gradients.n_vertices)
    parts = tiles(gradients, max_elements)
    for elements in parts:
        check_cancelled(is_cancelled)
        inside = np.bincount(gradients.corners[elements].ravel(), minlength=gradients.n_vertices)
        free = np.flatnonzero(movable & (inside == uses) & (inside > 0))
        if len(free) == 0:
            continue
        problem = tile_problem(gradients, elements, free, z, lo, hi)
        delta = solve_tile(problem)
        z[free] = np.clip(z[free] + problem.unit * delta, lo[free], hi[free])
    return z, len(parts)


def box_rows(problem):
    """The rows ``δ <= δ_hi`` and ``-δ <= -δ_lo`` of a tile's bounds, for a non-negative cone:
    ``(A, b)`` over the tile's variables only."""
    n = problem.n_variables
    identity = sp.identity(n, format="csr")
    return sp.vstack([identity, -identity]), np.concatenate([problem.delta_hi, -problem.delta_lo])


def gradient_cone_rows(problem, head_column, head_constant, n_columns, weight=None, tail=None):
    """The rows of one second-order cone per element, ``(head_i, w_i g_i[, tail_i])``, in
    Clarabel's form ``A x + s = b`` (the slack ``s`` is the cone's point).

    Parameters
    ----------
    problem : TileProblem
        Its variables ``δ`` are the first columns of ``x``.
    head_column : ndarray of int, shape (m,)
        The column of the cone's first entry (``head_i = x[head_column[i]] + head_constant[i]``),
        or -1 for a constant head.
    head_constant : ndarray, shape (m,)
    n_columns : int
        Columns of ``x``.
    weight : ndarray, shape (m,), optional
        ``w_i`` (1 by default).
    tail : ndarray, shape (m,), optional
        A constant last entry of each cone.

    Returns
    -------
    A : scipy.sparse.csc_matrix, b : ndarray, dimension : int
        The cones' rows in element order, each ``dimension`` long.
    """
    m, d = problem.constant.shape
    weight = np.ones(m) if weight is None else np.asarray(weight, dtype=np.float64)
    dimension = 1 + d + (tail is not None)
    base = np.arange(m) * dimension
    linear = problem.linear.tocoo()
    element, component = np.divmod(linear.row, d)
    has_head = np.flatnonzero(np.asarray(head_column) >= 0)
    rows = np.concatenate([base[has_head], base[element] + 1 + component])
    cols = np.concatenate([np.asarray(head_column)[has_head], linear.col])
    values = np.concatenate([-np.ones(len(has_head)), -weight[element] * linear.data])
    A = sp.csc_matrix((values, (rows, cols)), shape=(m * dimension, n_columns))
    b = np.zeros(m * dimension)
    b[base] = head_constant
    b[(base[:, None] + 1 + np.arange(d)).ravel()] = (weight[:, None] * problem.constant).ravel()
    if tail is not None:
        b[base + d + 1] = tail
    return A, b, dimension
