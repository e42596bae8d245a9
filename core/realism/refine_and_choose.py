"""Realistic elevations inside an ε-TIN: refine with part of the tolerance, choose with the rest.

A TIN refined to ``(1 - r)·ε`` has at every vertex at least ``r·ε`` of slack for ε
(:func:`~.intervals.tin_slack`): any elevations inside ``[z_v - s_v, z_v + s_v]`` keep the TIN
within ε of every valid sample.  :func:`realistic_tin` chooses them for an objective
(:func:`~.elevation_choice.choose_elevations`), then measures the result with the independent evaluator
(:func:`~..tin.evaluate.evaluate_tin`) and returns the TIN with its new elevations, errors and
slopes.  The reserve r trades vertices (a tighter refinement) for room to choose.
"""

import dataclasses
from typing import TYPE_CHECKING, Any, Optional, Union

import numpy as np

from ..dem_options import check_tolerance
from ..errors import InputError, InternalError
from ..hints import IsCancelled
from ..slope import slope_aspect
from ..tin.evaluate import evaluate_tin
from .checks import check_points
from .elevation_choice import Choice, Objective, choose_elevations
from .graph import tin_graph
from .intervals import Intervals, tin_slack

if TYPE_CHECKING:  # for the annotations only: the pipelines import realism, not the other way round
    from ..sampling import DemGrid
    from ..tin.grid_tin import Tin

# The slack is used up to this fraction of ε less, so that rounding never crosses ε.
ROUNDING_MARGIN = 1e-9


def refinement_tolerance(tolerance, reserve):
    """``(1 - r)·ε``: the tolerance the TIN is refined to when r of ε is kept for the choice.

    Raises
    ------
    InputError
        If r is not in [0, 1) or ε is not a positive number.
    """
    reserve = float(reserve)
    if not 0 <= reserve < 1:
        raise InputError(f"the reserve is a fraction of ε from 0 (none) up to but not including 1, got {reserve!r}")
    return (1 - reserve) * check_tolerance(tolerance)


def realistic_tin(
    grid: "DemGrid",
    tin: "Tin",
    tolerance: float,
    objective: Union[Objective, str],
    geographic: bool = False,
    boundary_drains: bool = False,
    is_cancelled: Optional[IsCancelled] = None,
    fixed: Optional[np.ndarray] = None,
) -> "tuple[Tin, Choice]":
    """Choose the vertex elevations of ``tin`` inside its slack for ``tolerance``.

    Parameters
    ----------
    grid : DemGrid
        The DEM the TIN approximates.
    tin : Tin
        From :func:`~..tin.grid_tin.simplify_grid` (or the partition method), refined to at most
        ``tolerance``.
    tolerance : float
        ε, in z units: the bound the result keeps.
    objective : Objective or str
    geographic : bool
        x, y in degrees: areas and slopes in metres.
    boundary_drains : bool
        For the extrema objectives.
    is_cancelled : callable() -> bool, optional
    fixed : ndarray of bool, shape (n,), optional
        Vertices that keep their elevation (a constrained TIN's hard lines and lakes).

    Returns
    -------
    tin : Tin
        The same triangles and vertex positions with the chosen elevations, their per-triangle
        errors and slopes, and ``max_error`` measured by the independent evaluator.  A
        :class:`~..patches.patch_tin.PatchTin` keeps the patch of the triangles whose corners kept
        their elevations (-1 for the others), so a patch's triangles stay coplanar.
    choice : Choice

    Raises
    ------
    InputError
        If the objective is unknown, the TIN's vertices are not finite x, y, z rows, the TIN is
        farther than ε from the DEM (it has no slack) or ε is not a positive number (see
        :func:`~.intervals.tin_slack`), or the objective's solver refuses (see
        :func:`~.elevation_choice.choose_elevations`).
    InternalError
        If the evaluator measures the result farther than ε (a bug: nothing is returned).
    """
    objective = Objective(objective)
    z = check_points(tin.vertices, "tin.vertices", columns=3)[:, 2]
    slack = tin_slack(len(z), tin.triangles, tin.triangle_max_error, tolerance)
    slack = np.maximum(slack - ROUNDING_MARGIN * tolerance, 0.0)
    # A vertex of no triangle is a sample of its own: it keeps its elevation.
    slack[np.bincount(tin.triangles.ravel(), minlength=len(z)) == 0] = 0.0
    if fixed is not None:
        slack[fixed] = 0.0
    choice = choose_elevations(
        tin_graph(len(z), tin.triangles),
        Intervals(z - slack, z + slack, copy=False),
        objective,
        reference=z,
        triangles=tin.triangles,
        boundary_drains=boundary_drains,
        is_cancelled=is_cancelled,
        xy=tin.vertices[:, :2],
        geographic=geographic,
    )
    # A constrained TIN's vertices may lie between cell centres: measured where they are.
    cols = getattr(tin, "vertex_cols_exact", tin.vertex_col)
    rows = getattr(tin, "vertex_rows_exact", tin.vertex_row)
    evaluation = evaluate_tin(grid.z, grid.valid, cols, rows, choice.z, tin.triangles, is_cancelled)
    if evaluation.max_error > tolerance:
        raise InternalError(
            f"internal error: the realistic elevations put the TIN {evaluation.max_error:g} from the DEM, above "
            f"ε = {tolerance:g}; please report this with the DEM"
        )
    vertices = np.column_stack([tin.vertices[:, :2], choice.z])
    slope, aspect = slope_aspect(vertices, tin.triangles, geographic=geographic)
    changes: dict[str, Any] = {}
    triangle_patch = getattr(tin, "triangle_patch", None)
    if triangle_patch is not None:
        # The partition method's patch ids: a triangle is still on its patch's plane when none of
        # its corners moved.
        moved = (choice.z != z)[tin.triangles].any(axis=1)
        changes["triangle_patch"] = np.where(moved, -1, triangle_patch)
    result = dataclasses.replace(
        tin,
        vertices=vertices,
        triangle_max_error=evaluation.triangle_max_error,
        slope_deg=slope,
        aspect_deg=aspect,
        max_error=evaluation.max_error,
        tolerance=float(tolerance),
        within_tolerance=not tin.n_uncovered,
        **changes,
    )
    return result, choice
