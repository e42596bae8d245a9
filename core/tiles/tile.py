"""One tile: read its window, refine it with its seams' vertices fixed, check it independently.

The tile's first triangulation joins the vertices of its four seam segments (:mod:`.seams`),
which are all on its border: the tile's rectangle is their convex hull, and the seam edges are
hull edges, which no flip replaces.  The refinement of :mod:`..tin.refine` then refines it with
those vertices fixed (their elevations never move) and every border cell *taken* (never
inserted), so the tile's triangles meet the border only in the seam's own edges: the triangles
of the two tiles beside a seam share its vertices and edges, and the TIN has no T-junction.  A
method that decimates (*smallest*) removes inner vertices only, never a fixed one or one on the
hull, so the seams stay as the refinement left them.

Each seam edge that holds valid cells was given to one of its two tiles (:attr:`.seams.SeamVertices.edge_side`),
which must end with a triangle on it.  A triangle on it may be left over a void the refinement
cannot reach (its only coverable cells are taken), so the tile checks its edges, and refines
again with a *support* triangle (the edge's ends and a coverable inner cell next to the edge,
which holds no other cell centre) pinned where one was missing: first the missing ones, then all.

The independent check (:func:`..tin.evaluate.evaluate_tin`) runs on the tile's own cells, its
border included; which border cells its triangles cover is measured too (:func:`..tin.evaluate.tin_at_cells`),
so that the cells of a seam are counted covered when either tile covers them.
"""

from dataclasses import dataclass

import numpy as np

from ..dem_options import TECHNIQUES
from ..errors import InternalError
from ..patches.cdt import ConstrainedTriangulation, delaunay, has_edges
from ..sampling import cell_centres
from ..slope import slope_aspect
from ..tin.domain import coverable_cells, covers_valid_cells_only, filled_elevations
from ..tin.evaluate import evaluate_tin, tin_at_cells
from ..tin.refine import InitialTin, greedy_refinement

# Refinements of a tile before its edges all have their triangle: none pinned, the missing ones
# pinned (twice), every one pinned.
ATTEMPTS = 4


@dataclass(frozen=True)
class TileTask:
    """What a worker needs to simplify one tile (see :func:`simplify_tile`).

    ``boundary_rows, boundary_cols, boundary_z`` are the vertices of the tile's seam segments
    (grid cells and fixed elevations), ``edges`` the pairs of them (indices) whose edge the tile
    must hold a triangle on, ``edge_support`` the ``(row, col)`` of each one's support.
    """

    source: object
    tile: object
    tolerance: float
    method: str
    nodata_mode: str
    outline_tolerance: int
    geographic: bool
    boundary_rows: np.ndarray
    boundary_cols: np.ndarray
    boundary_z: np.ndarray
    edges: np.ndarray
    edge_support: np.ndarray


@dataclass(frozen=True)
class TileMesh:
    """The TIN of one tile, in grid cells, with its independent check.

    Vertices ``0 .. n_boundary - 1`` are the task's boundary vertices, in its order; the others are
    the tile's own (``rows, cols, z, sample_z``, grid cells).  ``triangles`` index both,
    counter-clockwise in world ``x, y``.  ``side_covered`` holds, for the top and bottom rows and
    the left and right columns of the tile, which cells a triangle of this tile covers.
    """

    tile: object
    n_boundary: int
    boundary_used: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    z: np.ndarray
    sample_z: np.ndarray
    triangles: np.ndarray
    triangle_max_error: np.ndarray
    triangle_n_samples: np.ndarray
    triangle_over_void: np.ndarray
    slope_deg: np.ndarray
    aspect_deg: np.ndarray
    max_error: float
    converged: bool
    n_inner_valid: int
    n_inner_uncovered: int
    side_covered: tuple
    n_supports: int
    attempts: int


def simplify_tile(task, is_cancelled=None, progress=None):
    """The :class:`TileMesh` of ``task.tile`` (see the module docstring).

    Raises
    ------
    InputError
        If the tile's window cannot be read.
    InternalError
        If the refinement put a vertex on a seam, or the independent check finds a sample farther
        than ε, a valid inner cell uncovered or a nodata centre covered against the nodata mode
        (a bug: the message names the tile).
    """
    tile = task.tile
    z, valid, coverable, z_filled = read_window(task.source, tile, task.nodata_mode, task.outline_tolerance)
    if z_filled is None:
        z_filled = np.full(tile.shape, float(np.mean(task.boundary_z)))
    rows, cols = task.boundary_rows - tile.rows[0], task.boundary_cols - tile.cols[0]
    if not valid.any():
        # Nothing to measure: no triangle, or in fill mode the seams' triangulation as it is.
        triangles = delaunay(cols, rows)[0] if task.nodata_mode == "fill" else np.zeros((0, 3), np.int64)
        return _mesh(task, z, valid, coverable, rows, cols, task.boundary_z.copy(), triangles, True, 0, 1, is_cancelled)
    supported = np.zeros(len(task.edges), dtype=bool)
    for attempt in range(1, ATTEMPTS + 1):
        refinement, n_initial = _refine(task, z_filled, valid, coverable, rows, cols, supported, is_cancelled, progress)
        _check_border(task, refinement, n_initial)
        missing = _missing_edges(refinement.triangles, task.edges, len(refinement.cols))
        if not missing.any():
            break
        supported |= missing if attempt < ATTEMPTS - 1 else True
    return _mesh(
        task,
        z,
        valid,
        coverable,
        refinement.rows,
        refinement.cols,
        refinement.vertex_z,
        refinement.triangles,
        refinement.converged,
        int(np.count_nonzero(supported)),
        attempt,
        is_cancelled,
    )


def read_window(source, tile, nodata_mode, outline_tolerance):
    """``tile``'s window of ``source``: ``(z, valid, coverable, filled)``, the cells triangles may
    cover and the elevations with nodata cells at their nearest valid cell's
    (:mod:`..tin.domain`; None without a valid cell), both from a window wide enough for the
    nodata mode (``outline_tolerance`` cells around in ``outline`` mode), so that two tiles agree on
    the cells they share.

    Raises
    ------
    InputError
        If the window cannot be read.
    """
    (r0, r1), (c0, c1) = tile.rows, tile.cols
    k = int(outline_tolerance) if nodata_mode == "outline" else 0
    z, valid = source.read((r0 - k, r1 + k), (c0 - k, c1 + k))
    top, left = max(r0 - k, 0), max(c0 - k, 0)
    crop = (slice(r0 - top, r1 - top + 1), slice(c0 - left, c1 - left + 1))
    coverable = coverable_cells(valid, nodata_mode, outline_tolerance)[crop]
    filled = filled_elevations(z, valid)[crop] if valid.any() else None
    return z[crop], valid[crop], coverable, filled


def _refine(task, z, valid, coverable, rows, cols, supported, is_cancelled, progress):
    """Refine the tile from its seam vertices, with the support triangles of the edges
    ``supported`` pinned; returns the refinement and its number of initial vertices."""
    (r0, _), (c0, _) = task.tile.rows, task.tile.cols
    n_boundary = len(rows)
    support = task.edge_support[supported] - [r0, c0]
    keys, where = np.unique(support[:, 0] * z.shape[1] + support[:, 1], return_inverse=True)
    support_rows, support_cols = keys // z.shape[1], keys % z.shape[1]
    edges = task.edges[supported]
    s = n_boundary + where
    constraints = np.concatenate([np.column_stack([edges[:, 0], s]), np.column_stack([s, edges[:, 1]])]).reshape(-1, 2)
    all_cols, all_rows = np.concatenate([cols, support_cols]), np.concatenate([rows, support_rows])
    triangulation = ConstrainedTriangulation.of(all_cols, all_rows, constraints)
    taken = np.zeros(z.shape, dtype=bool)
    taken[[0, -1], :] = True
    taken[:, [0, -1]] = True
    initial = InitialTin(
        triangulation,
        np.concatenate([task.boundary_z, z[support_rows, support_cols]]),
        fixed=np.arange(len(all_cols)) < n_boundary,
        taken=taken.ravel(),
    )
    # A decimated tile keeps its seams: the decimation never removes a fixed vertex or one on the hull.
    refinement = greedy_refinement(
        z,
        valid,
        task.tolerance,
        coverable=coverable,
        **TECHNIQUES[task.method]._asdict(),
        progress=progress,
        is_cancelled=is_cancelled,
        initial=initial,
    )
    return refinement, len(all_cols)


def _check_border(task, refinement, n_initial):
    rows, cols = refinement.rows[n_initial:], refinement.cols[n_initial:]
    height, width = task.tile.shape
    if np.any((rows <= 0) | (rows >= height - 1) | (cols <= 0) | (cols >= width - 1)):
        raise InternalError("internal error: the refinement put a vertex on a seam; please report this")


def _missing_edges(triangles, edges, n):
    """Which of ``edges`` no triangle has."""
    if len(edges) == 0 or len(triangles) == 0:
        return np.ones(len(edges), dtype=bool)
    return ~has_edges(triangles, edges, n)


def _mesh(task, z, valid, coverable, rows, cols, vertex_z, triangles, converged, n_supports, attempts, is_cancelled):
    """The :class:`TileMesh` of a refined tile, after its independent check."""
    tile, n_boundary = task.tile, len(task.boundary_rows)
    used = np.zeros(len(rows), dtype=bool)
    used[triangles.ravel()] = True
    # The tile's own vertices stay when a triangle uses them or they stand on a valid cell (a
    # lone cell in holes mode); the boundary vertices are the seams' and always listed.
    keep = used | valid[rows, cols]
    keep[:n_boundary] = True
    index = np.cumsum(keep) - 1
    triangles = index[triangles]
    rows, cols, vertex_z = rows[keep], cols[keep], vertex_z[keep]
    evaluation = evaluate_tin(z, valid, cols, rows, vertex_z, triangles, is_cancelled, coverable=coverable)
    sides = side_coverage(z.shape, rows, cols, vertex_z, triangles)
    holes = covers_valid_cells_only(task.nodata_mode, task.outline_tolerance)
    is_vertex = np.zeros(z.shape, dtype=bool)
    is_vertex[rows, cols] = True
    n_inner_uncovered = inner_uncovered(evaluation, valid, sides, is_vertex, holes)
    border = np.zeros(z.shape, dtype=bool)
    border[[0, -1], :] = border[:, [0, -1]] = True
    if converged and (evaluation.max_error > task.tolerance or n_inner_uncovered or evaluation.n_not_coverable):
        raise InternalError(
            f"internal error: the independent check measured {evaluation.max_error:g} > "
            f"ε = {task.tolerance:g} ({n_inner_uncovered} inner samples uncovered, {evaluation.n_not_coverable} "
            f"nodata cells inside against nodata mode {task.nodata_mode}); please report this with the DEM"
        )
    (r0, _), (c0, _) = tile.rows, tile.cols
    gt = task.source.geotransform
    x, y = cell_centres(gt, rows + r0, cols + c0)
    if gt[1] * gt[5] < 0:  # counter-clockwise in (col, row) is clockwise in world x, y
        triangles = triangles[:, ::-1]
    slope, aspect = slope_aspect(np.column_stack([x, y, vertex_z]), triangles, geographic=task.geographic)
    own = slice(n_boundary, None)
    return TileMesh(
        tile=tile,
        n_boundary=n_boundary,
        boundary_used=used[:n_boundary].copy(),
        rows=rows[own] + r0,
        cols=cols[own] + c0,
        z=vertex_z[own],
        sample_z=np.where(valid[rows[own], cols[own]], z[rows[own], cols[own]], np.nan),
        triangles=triangles,
        triangle_max_error=evaluation.triangle_max_error,
        triangle_n_samples=evaluation.triangle_n_samples,
        triangle_over_void=evaluation.triangle_n_nodata > 0,
        slope_deg=slope,
        aspect_deg=aspect,
        max_error=evaluation.max_error,
        converged=bool(converged),
        n_inner_valid=int(np.count_nonzero(valid & ~border)),
        n_inner_uncovered=n_inner_uncovered,
        side_covered=sides,
        n_supports=n_supports,
        attempts=attempts,
    )


def inner_uncovered(evaluation, counted, sides, is_vertex, holes):
    """How many ``counted`` cells off a tile's sides its triangles leave uncovered: those its
    independent ``evaluation`` (of the ``counted`` cells) finds, less those on its sides (``sides``
    as :func:`side_coverage` gives them, which the seams account for).  With ``holes`` (triangles
    cover valid cells only) a vertex covers its cell (``is_vertex``, bool like ``counted``)."""
    border = np.zeros(counted.shape, dtype=bool)
    border[[0, -1], :] = border[:, [0, -1]] = True
    covered = np.zeros(counted.shape, dtype=bool)
    covered[0, :] |= sides[0]
    covered[-1, :] |= sides[1]
    covered[:, 0] |= sides[2]
    covered[:, -1] |= sides[3]
    lone = border & counted & ~covered
    uncovered = evaluation.n_uncovered if holes else evaluation.n_outside_triangles
    return int(uncovered - np.count_nonzero(lone & ~is_vertex if holes else lone))


def side_coverage(shape, rows, cols, vertex_z, triangles):
    """Which cells of the tile's top and bottom rows and left and right columns a triangle
    covers, by the evaluator's own rasterization of the triangles that touch each."""
    height, width = shape
    out = []
    for along, across, line, length in (
        (cols, rows, 0, width),
        (cols, rows, height - 1, width),
        (rows, cols, 0, height),
        (rows, cols, width - 1, height),
    ):
        covered = np.zeros(length, dtype=bool)
        touching = triangles[(across[triangles] == line).any(axis=1)]
        for _, cell, _ in tin_at_cells(along, across - line, vertex_z, touching, (1, length)):
            covered[cell] = True
        out.append(covered)
    return tuple(out)
