"""Second-order cone programs with Clarabel, called directly with ``scipy.sparse`` matrices.

Lubiw & Stroud solve #3 (Section 5) and #4 (Section 6) as second-order cone programs (SOCP):
minimise ``qᵀx`` subject to ``A x + s = b`` with ``s`` in a product of cones (non-negative
orthants and second-order cones ``{(t, u) : ||u|| <= t}``), Clarabel's standard form.  Clarabel
(PyPI ``clarabel``, an interior-point solver) is an optional dependency: it is imported only
when a program is solved, and :class:`ConeSolverMissing` says how to install it into QGIS's
Python (the plugin's dialog, or pip by hand).  :func:`solve_cone_program` polls
``is_cancelled`` between the solver's iterations and turns every failure into a
:class:`ConeSolverError` that says what happened.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import Cancelled, InputError
from ..install import install_advice

# Interior-point iterations before a solve counts as stalled (Clarabel's default).
MAX_ITERATIONS = 200
# Duality gap and feasibility tolerances, relative: far below what elevations need.
TOLERANCE = 1e-8

INSTALL_HINT = install_advice("clarabel") + ". The other objectives work without it"


class ConeSolverMissing(InputError):
    """The objective needs the cone solver Clarabel, which cannot be imported.

    An :class:`~..errors.InputError` so that callers which report bad input report this the
    same way: its message says what to install, and where.
    """


class ConeSolverError(InputError):
    """The cone solver ended without an optimum (infeasible, stalled or numerically stuck)."""


@dataclass(frozen=True)
class ConeSolution:
    """The optimum of a cone program.

    Attributes
    ----------
    x : ndarray
        The primal solution.
    dual : ndarray
        The cone multipliers, one per row of ``A`` (Clarabel's ``z``).
    iterations : int
    seconds : float
        The solver's own time.
    reduced_accuracy : bool
        The solver stopped at its reduced tolerances ("almost solved").
    """

    x: np.ndarray
    dual: np.ndarray
    iterations: int
    seconds: float
    reduced_accuracy: bool


def cone_solver(purpose="this objective"):
    """The ``clarabel`` module, or :class:`ConeSolverMissing` naming ``purpose`` and the fix."""
    try:
        import clarabel
    except ImportError:
        raise ConeSolverMissing(
            f"{purpose} needs the cone solver Clarabel, which is not installed: {INSTALL_HINT}"
        ) from None
    return clarabel


def solve_cone_program(q, A, b, cones, is_cancelled=None, purpose="this objective", time_limit=None):
    """Minimise ``qᵀx`` subject to ``A x + s = b``, ``s`` in ``cones``.

    Parameters
    ----------
    q : ndarray, shape (nx,)
    A : scipy.sparse matrix, shape (ns, nx)
    b : ndarray, shape (ns,)
    cones : list of (kind, dimension, count)
        The rows of ``A``, in order: ``("zero", d, 1)`` equalities, ``("nonnegative", d, 1)``
        inequalities, ``("soc", d, c)`` c second-order cones of dimension d each.
    is_cancelled : callable() -> bool, optional
        Polled between the solver's iterations; True raises :class:`~..errors.Cancelled`.
    purpose : str
        What the program is for, in messages.
    time_limit : float, optional
        Seconds before the solve counts as stalled (none by default: ``MAX_ITERATIONS`` bounds it).

    Returns
    -------
    ConeSolution

    Raises
    ------
    ConeSolverMissing
        Without clarabel.
    ConeSolverError
        If the solver reports the program infeasible, or stops without an optimum.
    Cancelled
    """
    clarabel = cone_solver(purpose)
    kinds = {"zero": clarabel.ZeroConeT, "nonnegative": clarabel.NonnegativeConeT, "soc": clarabel.SecondOrderConeT}
    cone_list = []
    for kind, dimension, count in cones:
        if kind == "soc":
            cone_list.extend([kinds[kind](dimension)] * count)
        elif dimension:
            cone_list.append(kinds[kind](dimension))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.max_iter = MAX_ITERATIONS
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = TOLERANCE
    if time_limit is not None:
        settings.time_limit = float(time_limit)
    n = len(q)
    solver = clarabel.DefaultSolver(
        sp.csc_matrix((n, n)),
        np.asarray(q, dtype=np.float64),
        sp.csc_matrix(A),
        np.asarray(b, dtype=np.float64),
        cone_list,
        settings,
    )
    if is_cancelled is not None and hasattr(solver, "set_termination_callback"):
        solver.set_termination_callback(lambda info: bool(is_cancelled()))
    result = solver.solve()
    status = str(result.status)
    if status == "CallbackTerminated" or (is_cancelled is not None and is_cancelled()):
        raise Cancelled()
    if status not in ("Solved", "AlmostSolved"):
        if "Infeasible" in status:
            raise ConeSolverError(
                f"the cone solver reports {purpose} infeasible ({status}) although every interval is a valid "
                "choice: the TIN is numerically too extreme (nearly flat slivers or huge coordinates); drop "
                "its slivers or rescale it"
            )
        raise ConeSolverError(
            f"the cone solver stopped without an optimum for {purpose} ({status} after {result.iterations} "
            "iterations): the TIN is numerically too extreme or too large for one solve; drop slivers, "
            "or solve smaller parts"
        )
    return ConeSolution(
        np.array(result.x),
        np.array(result.z),
        int(result.iterations),
        float(result.solve_time),
        status == "AlmostSolved",
    )
