"""DEM to TIN: the end-to-end simplification with its independent check.

:func:`simplify_grid` chooses the cells the TIN may cover by nodata mode (:mod:`.domain`), runs
the refinement of :mod:`.refine` (plain greedy insertion, or with the free vertex elevations of
:mod:`.fit`), checks the result with the independent evaluator of :mod:`.evaluate`, and returns a
:class:`Tin` in world coordinates with per-triangle attributes.
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..choices import check_choice
from ..dem_options import DEFAULT_METHOD, TECHNIQUES, SimplifyOptions
from ..errors import InternalError
from ..hints import IsCancelled, Progress
from ..sampling import DemGrid, cell_centres, check_memory
from ..slope import slope_aspect
from .domain import coverable_cells, filled_elevations
from .evaluate import evaluate_tin
from .refine import greedy_refinement


@dataclass(frozen=True)
class Tin:
    """A triangulated irregular network fitted to a DEM.

    Attributes
    ----------
    vertices : ndarray of float64, shape (n, 3)
        World ``x, y, z`` of the vertices: each is at a cell centre, with the elevation the method
        chose (the cell's own with ``method="greedy"``).
    vertex_row, vertex_col : ndarray of int64, shape (n,)
        The DEM cell of each vertex.
    sample_z : ndarray of float64, shape (n,)
        The DEM value at each vertex's cell, NaN on a nodata cell (``outline`` and ``fill``
        modes put vertices there).
    triangles : ndarray of int64, shape (m, 3)
        Vertex ids, counter-clockwise in world ``x, y``.
    triangle_max_error : ndarray of float64, shape (m,)
        Largest vertical distance to a valid sample inside or on the triangle, in z units.
    triangle_n_samples : ndarray of int64, shape (m,)
        Valid cell centres inside or on the triangle.
    triangle_over_void : ndarray of bool, shape (m,)
        Triangles with a nodata cell centre inside or on them (never in ``holes`` mode).
    slope_deg, aspect_deg : ndarray of float64, shape (m,)
        Slope from horizontal, and downslope direction clockwise from north (NaN when flat).
    max_error : float
        Largest vertical distance to any valid sample, from the independent evaluator.
    tolerance : float
        The requested ε.
    within_tolerance : bool
        True when ``max_error <= tolerance`` holds for every valid sample; False only when the
        vertex budget stopped the refinement first.
    n_samples : int
        Valid samples of the DEM.
    n_uncovered : int
        Valid samples left outside the TIN: neither a vertex nor inside a triangle in ``holes``
        mode (and ``outline`` mode with an outline tolerance of 0, the same), inside no triangle
        in the other modes.  Zero unless the vertex budget stopped
        refinement before the triangles reached around every void.
    method, nodata_mode : str
        How the TIN was made (see :func:`simplify_grid`).
    """

    vertices: np.ndarray
    vertex_row: np.ndarray
    vertex_col: np.ndarray
    sample_z: np.ndarray
    triangles: np.ndarray
    triangle_max_error: np.ndarray
    triangle_n_samples: np.ndarray
    triangle_over_void: np.ndarray
    slope_deg: np.ndarray
    aspect_deg: np.ndarray
    max_error: float
    tolerance: float
    within_tolerance: bool
    n_samples: int
    n_uncovered: int
    method: str
    nodata_mode: str


def simplify_grid(
    grid: DemGrid,
    tolerance: float,
    max_vertices: int = 0,
    geographic: bool = False,
    progress: Optional[Progress] = None,
    is_cancelled: Optional[IsCancelled] = None,
    method: str = DEFAULT_METHOD,
    nodata_mode: str = "outline",
    outline_tolerance: int = 1,
) -> Tin:
    """Approximate a DEM by a TIN within a vertical tolerance of every valid cell centre.

    Parameters
    ----------
    grid : DemGrid
        The DEM; it is not modified.
    tolerance : float
        ε, in the DEM's z units, > 0.
    max_vertices : int
        Vertex budget, 0 for none.  When it is reached before ε, the TIN is returned with
        ``within_tolerance=False`` and its achieved ``max_error``.
    geographic : bool
        The geotransform is in degrees: slope is computed in metres.
    progress : callable(float), optional
        Receives percentages in [0, 100].
    is_cancelled : callable() -> bool, optional
        Polled between batches; True raises :class:`~.errors.Cancelled`.
    method : {"optimized", "greedy", "smallest", "fit", "flip", "decimate"}
        ``greedy``: every vertex at its cell's elevation and the triangulation Delaunay, as
        greedy insertion and its peers do; ``optimized``: vertex elevations fitted to their
        stars (:mod:`.fit`) and data-dependent edge flips, fewer vertices; ``smallest``:
        ``optimized``, then decimation (vertices removed where the re-triangulated hole keeps
        ε), fewer still, slower; ``fit``, ``flip`` and ``decimate``: one technique alone, to
        measure each.
    nodata_mode : {"outline", "holes", "fill"}
        What triangles may cover (:mod:`.domain`): ``holes`` no nodata centre, ``outline``
        nodata centres within ``outline_tolerance`` cells of a valid cell, ``fill`` the whole
        raster extent.  Errors are measured at valid cells only.
    outline_tolerance : int
        Cells, for ``nodata_mode="outline"``.

    Returns
    -------
    Tin

    Raises
    ------
    InputError
        For a tolerance that is not a positive finite number, a negative budget or one below the
        corners of the valid area's convex hull, an unknown method or nodata mode, or valid cells
        that are collinear.
    InternalError
        If the independent evaluator finds a sample farther than ε from a TIN that the
        refinement reported as converged, a valid sample uncovered or a nodata centre covered
        against the mode (a bug: nothing is returned).
    """
    options = SimplifyOptions(tolerance, max_vertices, method, nodata_mode, outline_tolerance)
    return grid_to_tin(grid, options, geographic, progress, is_cancelled)


def grid_to_tin(grid, options, geographic=False, progress=None, is_cancelled=None):
    """:func:`simplify_grid` with its options as one validated :class:`..dem_options.SimplifyOptions`,
    whose method must refine the whole grid (a key of ``TECHNIQUES``)."""
    check_choice(options.method, TECHNIQUES.items(), "method")
    check_memory(*grid.shape)

    coverable = coverable_cells(grid.valid, options.nodata_mode, options.outline_tolerance)
    exact_outline = coverable is grid.valid
    refinement = greedy_refinement(
        grid.z if exact_outline else filled_elevations(grid.z, grid.valid),
        grid.valid,
        options.tolerance,
        max_vertices=options.max_vertices,
        coverable=None if exact_outline else coverable,
        **options.techniques._asdict(),
        progress=progress,
        is_cancelled=is_cancelled,
    )
    return checked_tin(
        grid, refinement, options.tolerance, coverable, options.method, options.nodata_mode, geographic, is_cancelled
    )


def checked_tin(grid, refinement, tolerance, coverable, method, nodata_mode, geographic=False, is_cancelled=None):
    """The :class:`Tin` of a refinement in grid index space, after the independent evaluator has
    checked it against every valid cell of ``grid``.

    ``refinement`` is a :class:`.refine.Refinement` (or any mesh with its fields); ``coverable``
    the cells its triangles may cover.

    Raises
    ------
    InternalError
        If the TIN, reported converged, is farther than ε from a sample, leaves a valid sample
        uncovered or covers a nodata centre against the nodata mode.
    """
    vertex_z = refinement.vertex_z
    evaluation = evaluate_tin(
        grid.z,
        grid.valid,
        refinement.cols,
        refinement.rows,
        vertex_z,
        refinement.triangles,
        is_cancelled,
        coverable=coverable,
    )
    # Where triangles may cover no nodata centre (holes mode, and outline mode with an outline
    # tolerance of 0) a lone valid cell can only be a vertex; elsewhere every valid cell must be
    # inside a triangle.
    exact_outline = np.array_equal(coverable, grid.valid)
    n_uncovered = evaluation.n_uncovered if exact_outline else evaluation.n_outside_triangles
    if refinement.converged and (evaluation.max_error > tolerance or n_uncovered or evaluation.n_not_coverable):
        raise InternalError(
            f"internal error: the independent check measured {evaluation.max_error:g} > ε = {tolerance:g} "
            f"({n_uncovered} samples uncovered, {evaluation.n_not_coverable} nodata cells inside "
            f"against nodata mode {nodata_mode}); please report this with the DEM"
        )
    x, y = cell_centres(grid.geotransform, refinement.rows, refinement.cols)
    vertices = np.column_stack([x, y, vertex_z])
    sample_z = np.where(grid.valid[refinement.rows, refinement.cols], grid.z[refinement.rows, refinement.cols], np.nan)
    triangles = refinement.triangles.copy()
    # Counter-clockwise in (col, row) is clockwise in world x, y when rows run southwards.
    if grid.geotransform[1] * grid.geotransform[5] < 0:
        triangles = triangles[:, ::-1]
    slope, aspect = slope_aspect(vertices, triangles, geographic=geographic)
    return Tin(
        vertices=vertices,
        vertex_row=refinement.rows,
        vertex_col=refinement.cols,
        sample_z=sample_z,
        triangles=triangles,
        triangle_max_error=evaluation.triangle_max_error,
        triangle_n_samples=evaluation.triangle_n_samples,
        triangle_over_void=evaluation.triangle_n_nodata > 0,
        slope_deg=slope,
        aspect_deg=aspect,
        max_error=evaluation.max_error,
        tolerance=tolerance,
        within_tolerance=refinement.converged and evaluation.max_error <= tolerance and not n_uncovered,
        n_samples=int(np.count_nonzero(grid.valid)),
        n_uncovered=n_uncovered,
        method=method,
        nodata_mode=nodata_mode,
    )
