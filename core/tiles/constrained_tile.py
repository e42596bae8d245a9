"""One tile of a tiled run with constraints (:mod:`.constrained`, step 3): its part of the graph
(:func:`tile_lines`), and on a worker its window read, refined, conformed and checked
(:func:`conform_tile`)."""

from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np

from ..constraints.conform import conform_tin
from ..constraints.lines import BOUNDARY, FLAT, LATTICE, SOFT
from ..errors import InternalError
from ..patches.cdt import delaunay
from ..sampling import DemGrid, cell_centres
from ..slope import slope_aspect
from ..tin.domain import covers_valid_cells_only
from ..tin.evaluate import evaluate_tin
from ..tin.grid_tin import Tin
from .constrained_seams import SEAM_FEATURE, is_helper
from .tile import TileTask, _refine, inner_uncovered, read_window, side_coverage


def tile_lines(lines, tile, seam_points, side_cells):
    """``lines`` restricted to ``tile`` (step 3 of the module docstring), in global lattice
    coordinates: its segments with both ends in the tile's closed rectangle (no segment crosses a
    seam, so that is exact) and the ring segments across its rows, and its free points on the
    sides at the seams' z ``seam_points``.

    A graph point on a side that no segment of the tile ends at (a line ending on the seam from
    the other side) gets a soft helper segment along the side to the point or cell vertex
    ``side_cells`` before it, so that the tile has it as a vertex wherever it holds the seam
    there, as the other tile has."""
    (r0, r1), (c0, c1) = tile.rows, tile.cols
    inside = (lines.u >= LATTICE * c0) & (lines.u <= LATTICE * c1) & (lines.v >= LATTICE * r0)
    inside &= lines.v <= LATTICE * r1
    # The lake shore and boundary segments across the tile's rows, those outside it too (the
    # conforming stage cuts them away, outside the tile's TIN): the even-odd parity that tells the
    # inside of a ring from its outside counts the crossings of rays along rows (from the tile's
    # triangles, which may reach a lattice unit past its sides).
    a, b = lines.v[lines.segments[:, 0]], lines.v[lines.segments[:, 1]]
    across = (np.minimum(a, b) <= LATTICE * r1 + 1) & (np.maximum(a, b) >= LATTICE * r0 - 1)
    mine = inside[lines.segments].all(axis=1) | (((lines.kind & (FLAT | BOUNDARY)) != 0) & across)
    segments = lines.segments[mine]
    points = np.unique(segments.ravel())
    index = np.full(len(lines.u), -1, dtype=np.int64)
    index[points] = np.arange(len(points))
    u, v, z = lines.u[points], lines.v[points], lines.z[points].copy()
    for k in np.flatnonzero(np.isnan(z)):
        key = (int(u[k]), int(v[k]))
        if key in seam_points:
            z[k] = seam_points[key]
    segments, kind, feature = index[segments], lines.kind[mine], lines.feature[mine]
    z_from_dem = lines.z_from_dem[mine]
    own = lines.segments[inside[lines.segments].all(axis=1)].ravel()
    own_points = set(zip(lines.u[own].tolist(), lines.v[own].tolist()))
    u, v, z, helpers = _side_helpers(tile, u, v, z, seam_points, side_cells, own_points)
    if len(helpers):
        segments = np.concatenate([segments, helpers])
        kind = np.concatenate([kind, np.full(len(helpers), SOFT, dtype=np.uint8)])
        feature = np.concatenate([feature, np.full(len(helpers), SEAM_FEATURE, dtype=np.int64)])
        z_from_dem = np.concatenate([z_from_dem, np.zeros(len(helpers), dtype=bool)])
    return replace(lines, u=u, v=v, z=z, segments=segments, kind=kind, feature=feature, z_from_dem=z_from_dem)


def _side_helpers(tile, u, v, z, seam_points, side_cells, own_points):
    """The points ``u, v, z`` (global lattice) with the side points of ``tile`` they lack and the
    cell vertices those need, and the helper segments of :func:`tile_lines` (point ids) of the
    side points that no segment inside the tile ends at (``own_points``: those that do; the
    rings' segments of other tiles reach no side point inside the tile's TIN)."""
    (r0, r1), (c0, c1) = tile.rows, tile.cols
    known = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(u.tolist(), v.tolist()))}
    cells = {(LATTICE * c, LATTICE * r): seam_z for (r, c), seam_z in side_cells.items()}
    u, v, z, helpers = list(u), list(v), list(z), []

    def point(key, value):
        if key not in known:
            known[key] = len(u)
            u.append(key[0])
            v.append(key[1])
            z.append(value)
        return known[key]

    lacking = [
        key
        for key in seam_points
        if key not in own_points
        and key not in cells
        and LATTICE * c0 <= key[0] <= LATTICE * c1
        and LATTICE * r0 <= key[1] <= LATTICE * r1
        and (key[0] in (LATTICE * c0, LATTICE * c1) or key[1] in (LATTICE * r0, LATTICE * r1))
    ]
    for key in lacking:
        axis = 0 if key[1] in (LATTICE * r0, LATTICE * r1) else 1  # 0: along a row
        on_line = [p for p in list(known) + list(cells) if p[1 - axis] == key[1 - axis] and p[axis] < key[axis]]
        before = max(on_line, key=lambda p: p[axis])
        helpers.append((point(key, seam_points[key]), point(before, cells.get(before, np.nan))))
    helpers = np.array(helpers, dtype=np.int64).reshape(-1, 2)
    return np.array(u, dtype=np.int64), np.array(v, dtype=np.int64), np.array(z, dtype=np.float64), helpers


@dataclass(frozen=True)
class ConformTileTask:
    """What a worker needs for one tile of a constrained tiled run (:func:`conform_tile`):
    ``tile_task`` as an unconstrained tile has it, with the source it reads its window from, and
    its part of the graph (``lines``, :func:`tile_lines`)."""

    tile_task: TileTask
    lines: object


def conform_task(tile, source, lines, seams, parts, options, geographic):
    """The :class:`ConformTileTask` of ``tile``; ``parts`` lists its seam segments, ``(index,
    side)``, in ``seams``."""
    cells, points, held = {}, {}, []
    for k, side in parts:
        seam = seams[k]
        cells.update(seam.cells)
        points.update(seam.points)
        held.extend((a, b, support) for a, b, edge_side, support in seam.edges if edge_side == side)
    on_side = sorted(cells)
    index_of = {cell: k for k, cell in enumerate(on_side)}
    edges = np.array([(index_of[a], index_of[b]) for a, b, _ in held], dtype=np.int64).reshape(-1, 2)
    supports = np.array([support for _, _, support in held], dtype=np.int64).reshape(-1, 2)
    tile_task = TileTask(
        source=source,
        tile=tile,
        tolerance=options.tolerance,
        method=options.method,
        nodata_mode=options.nodata_mode,
        outline_tolerance=options.outline_tolerance,
        geographic=geographic,
        boundary_rows=np.array([r for r, _ in on_side], dtype=np.int64),
        boundary_cols=np.array([c for _, c in on_side], dtype=np.int64),
        boundary_z=np.array([cells[cell] for cell in on_side]),
        edges=edges,
        edge_support=supports,
    )
    return ConformTileTask(tile_task, tile_lines(lines, tile, points, cells))


@dataclass(frozen=True)
class ConformedTile:
    """One tile's part of the TIN, checked (:func:`conform_tile`).

    Attributes
    ----------
    u, v : int64 (n,)
        Global lattice coordinates of its vertices.
    z, sample_z : float64 (n,)
        Their elevations, and the DEM at those on a valid cell centre (NaN elsewhere).
    row, col : int64 (n,)
        The cell nearest each vertex.
    triangles : int64 (m, 3)
        Local vertex ids, counter-clockwise in world ``x, y``.
    constrained : int64 (m,)
        Their edges on the constraints, bits as
        :attr:`..constraints.conform.ConstrainedTin.triangle_constrained` (edge ``k`` from corner
        ``k`` to corner ``k + 1``).
    triangle_max_error, slope_deg, aspect_deg : float64 (m,)
    triangle_n_samples : int64 (m,)
    over_void : bool (m,)
    max_error : float
        Largest error at its counted cells, by the independent evaluator.
    n_inner_counted, n_inner_valid : int
        Its counted and valid cells off its sides.
    side_covered : tuple of 4 bool arrays
        Which cells of its top and bottom rows and left and right columns its triangles cover.
    side_set_aside : tuple of 4 bool arrays
        Which counted cells there its conforming stage set aside (a boundary cut at the outline
        there: as in a whole run, they need no cover and are no lone vertices).
    side_edges : int64 (k, 2)
        Its triangles' edges on its sides (local vertex ids).
    """

    u: np.ndarray
    v: np.ndarray
    z: np.ndarray
    sample_z: np.ndarray
    row: np.ndarray
    col: np.ndarray
    triangles: np.ndarray
    constrained: np.ndarray
    triangle_max_error: np.ndarray
    triangle_n_samples: np.ndarray
    over_void: np.ndarray
    slope_deg: np.ndarray
    aspect_deg: np.ndarray
    max_error: float
    n_inner_counted: int
    n_inner_valid: int
    side_covered: tuple
    side_set_aside: tuple
    side_edges: np.ndarray


def conform_tile(task, is_cancelled=None, progress=None):
    """The :class:`ConformedTile` of ``task`` (step 3 of the module docstring), on a worker.

    The tile's seam edges given to it are pinned to their support triangles from the start (as an
    unconstrained tile's last attempt pins them), so that they hold a triangle next to voids.

    Raises
    ------
    InputError
        If the window cannot be read, and as :func:`..constraints.conform.conform_tin`.
    InternalError
        If the independent check finds a counted cell farther than ε, an inner counted cell
        uncovered or a nodata centre covered against the nodata mode (a bug: the tile is named).
    """
    tile_task, tile = task.tile_task, task.tile_task.tile
    (r0, r1), (c0, c1) = tile.rows, tile.cols
    lines = task.lines
    if any(outline.kind == BOUNDARY for outline in lines.outlines) and not np.any((lines.kind & BOUNDARY) != 0):
        # No boundary segment across the tile's rows (:func:`tile_lines`): no ray from it crosses
        # the boundary, so the whole tile lies outside it.
        return _empty_part(tile.shape)
    z, valid, coverable, filled = read_window(
        tile_task.source, tile, tile_task.nodata_mode, tile_task.outline_tolerance
    )
    if filled is None:
        filled = np.full(tile.shape, float(np.mean(tile_task.boundary_z)) if len(tile_task.boundary_z) else 0.0)
    counted, flat_cells = lines.ruled_cells(valid, r0, c0)
    refined_z = (
        np.where(flat_cells >= 0, lines.flat_z[np.maximum(flat_cells, 0)], filled) if len(lines.flat_z) else filled
    )
    rows, cols = tile_task.boundary_rows - r0, tile_task.boundary_cols - c0
    # The refinement sees the sides at the seams' cell profiles.
    refined_z = refined_z.copy()
    for line, axis in ((0, 0), (r1 - r0, 0), (0, 1), (c1 - c0, 1)):
        on = (rows if axis == 0 else cols) == line
        positions, values = (cols if axis == 0 else rows)[on], tile_task.boundary_z[on]
        if axis == 0:
            refined_z[line, :] = np.interp(np.arange(c1 - c0 + 1), positions, values)
        else:
            refined_z[:, line] = np.interp(np.arange(r1 - r0 + 1), positions, values)
    side_free = counted.copy()
    side_free[[0, -1], :] = False
    side_free[:, [0, -1]] = False
    graph = lines.window_graph(side_free, flat_cells, r0, c0)
    grid = DemGrid(z, valid, _window_geotransform(tile_task.source.geotransform, r0, c0))
    samples = grid
    if valid.any():
        supported = np.ones(len(tile_task.edges), dtype=bool)
        refinement, _ = _refine(tile_task, refined_z, valid, coverable, rows, cols, supported, is_cancelled, progress)
    elif tile_task.nodata_mode == "fill":
        # Nothing to measure: the seams' triangulation as it is (as an unconstrained tile's), and
        # the conforming stage takes the elevations the tile was refined against as its samples
        # (it needs some for its rounding margin); none counts.
        refinement = SimpleNamespace(
            rows=rows, cols=cols, vertex_z=tile_task.boundary_z, triangles=delaunay(cols, rows)[0], converged=True
        )
        samples = DemGrid(refined_z, np.ones(grid.shape, dtype=bool), grid.geotransform)
    else:
        # Nothing to cover, no seam edge to hold: no triangle.
        return _empty_part(tile.shape)
    unrefined = _unrefined_tin(grid, refinement, tile_task)
    height, width = grid.shape
    on_side = (unrefined.vertex_row == 0) | (unrefined.vertex_row == height - 1)
    on_side |= (unrefined.vertex_col == 0) | (unrefined.vertex_col == width - 1)
    out = conform_tin(
        samples,
        unrefined,
        graph,
        tile_task.tolerance,
        coverable,
        is_cancelled=is_cancelled,
        first_cell=(r0, c0),
        kept_z=on_side,
    )
    return _checked_part(task, grid, coverable, counted, out, is_cancelled)


def _window_geotransform(geotransform, first_row, first_col):
    x0, dx, _, y0, _, dy = geotransform
    return (x0 + first_col * dx, dx, 0.0, y0 + first_row * dy, 0.0, dy)


def _unrefined_tin(grid, refinement, tile_task):
    """The tile's refinement as a :class:`..tin.grid_tin.Tin` for the conforming stage (only its
    vertices, triangles and samples matter there).

    Side vertices of no triangle (a one-cell strip of valid cells along a seam, where triangles
    cover valid cells only) are left out: the seams keep them (:meth:`.constrained._JoinedTin.lone_vertices`),
    and the seam helpers along them then lie over a void, where the conforming stage cuts them."""
    m = len(refinement.triangles)
    height, width = grid.shape
    used = np.zeros(len(refinement.rows), dtype=bool)
    used[refinement.triangles.ravel()] = True
    on_side = (refinement.rows == 0) | (refinement.rows == height - 1)
    on_side |= (refinement.cols == 0) | (refinement.cols == width - 1)
    keep = used | ~on_side
    triangles = (np.cumsum(keep) - 1)[refinement.triangles]
    vertex_rows, vertex_cols = refinement.rows[keep].astype(np.int64), refinement.cols[keep].astype(np.int64)
    return Tin(
        vertices=np.column_stack([vertex_cols, vertex_rows, refinement.vertex_z[keep]]).astype(float),
        vertex_row=vertex_rows,
        vertex_col=vertex_cols,
        sample_z=np.where(grid.valid[vertex_rows, vertex_cols], grid.z[vertex_rows, vertex_cols], np.nan),
        triangles=triangles,
        triangle_max_error=np.zeros(m),
        triangle_n_samples=np.zeros(m, dtype=np.int64),
        triangle_over_void=np.zeros(m, dtype=bool),
        slope_deg=np.zeros(m),
        aspect_deg=np.zeros(m),
        max_error=0.0,
        tolerance=tile_task.tolerance,
        within_tolerance=bool(refinement.converged),
        n_samples=int(np.count_nonzero(grid.valid)),
        n_uncovered=0,
        method=tile_task.method,
        nodata_mode=tile_task.nodata_mode,
    )


def _checked_part(task, grid, coverable, counted, out, is_cancelled):
    """The :class:`ConformedTile` of the conformed TIN ``out`` of a tile, after its independent
    check at its ``counted`` cells: on its sides, and inside but those its conforming stage set
    aside (:attr:`..constraints.conform.ConstrainedTin.cells_set_aside`: where a ring was cut at
    the outline, in or on a lake's triangles), as a whole run's check does."""
    tile_task, tile = task.tile_task, task.tile_task.tile
    (r0, _), (c0, _) = tile.rows, tile.cols
    cols, rows, vertex_z = out.vertex_cols_exact, out.vertex_rows_exact, out.vertices[:, 2]
    u, v = np.rint(cols * LATTICE).astype(np.int64), np.rint(rows * LATTICE).astype(np.int64)
    at_cell = (u % LATTICE == 0) & (v % LATTICE == 0)
    is_vertex = np.zeros(grid.shape, dtype=bool)
    is_vertex[v[at_cell] // LATTICE, u[at_cell] // LATTICE] = True
    border = np.zeros(grid.shape, dtype=bool)
    border[[0, -1], :] = border[:, [0, -1]] = True
    measured = counted & (border | ~out.cells_set_aside)
    evaluation = evaluate_tin(grid.z, measured, cols, rows, vertex_z, out.triangles, is_cancelled, coverable)
    holes = covers_valid_cells_only(tile_task.nodata_mode, tile_task.outline_tolerance)
    sides = side_coverage(grid.shape, rows, cols, vertex_z, out.triangles)
    aside = counted & out.cells_set_aside
    n_inner_uncovered = inner_uncovered(evaluation, measured, sides, is_vertex, holes)
    if evaluation.max_error > tile_task.tolerance or n_inner_uncovered or evaluation.n_not_coverable:
        raise InternalError(
            "internal error: the independent check of the constrained tile measured "
            f"{evaluation.max_error:g} > ε = {tile_task.tolerance:g} ({n_inner_uncovered} inner counted samples "
            f"uncovered, {evaluation.n_not_coverable} nodata cells inside against nodata mode "
            f"{tile_task.nodata_mode}); please report this with the DEM and constraints"
        )
    gt = tile_task.source.geotransform
    x, y = cell_centres(gt, rows + r0, cols + c0)
    xyz = np.column_stack([x, y, vertex_z])
    # The conforming stage's triangles are counter-clockwise in world x, y already, with their bits.
    triangles = out.triangles
    constrained = _unmark_helpers(triangles, out.triangle_constrained, u + LATTICE * c0, v + LATTICE * r0, task.lines)
    slope, aspect = slope_aspect(xyz, triangles, geographic=tile_task.geographic)
    vertex_row, vertex_col = out.vertex_row, out.vertex_col
    at_centre = (vertex_row == rows) & (vertex_col == cols) & grid.valid[vertex_row, vertex_col]
    a, b = triangles.ravel(), np.roll(triangles, -1, axis=1).ravel()
    height, width = grid.shape
    same_side = (v[a] == v[b]) & np.isin(v[a], (0, LATTICE * (height - 1)))
    same_side |= (u[a] == u[b]) & np.isin(u[a], (0, LATTICE * (width - 1)))
    return ConformedTile(
        u=u + LATTICE * c0,
        v=v + LATTICE * r0,
        z=vertex_z.copy(),
        sample_z=np.where(at_centre, grid.z[vertex_row, vertex_col], np.nan),
        row=vertex_row + r0,
        col=vertex_col + c0,
        triangles=triangles,
        constrained=constrained,
        triangle_max_error=evaluation.triangle_max_error,
        triangle_n_samples=evaluation.triangle_n_samples,
        over_void=evaluation.triangle_n_nodata > 0,
        slope_deg=slope,
        aspect_deg=aspect,
        max_error=float(evaluation.max_error),
        n_inner_counted=int(np.count_nonzero(measured & ~border)),
        n_inner_valid=int(np.count_nonzero(grid.valid & ~border)),
        side_covered=sides,
        side_set_aside=(aside[0, :], aside[-1, :], aside[:, 0], aside[:, -1]),
        side_edges=np.column_stack([a[same_side], b[same_side]]),
    )


def _empty_part(shape):
    """The part of a tile with no triangle and no vertex."""
    empty, none = np.zeros(0, dtype=np.int64), np.zeros(0)
    height, width = shape
    sides = (np.zeros(width, bool), np.zeros(width, bool), np.zeros(height, bool), np.zeros(height, bool))
    return ConformedTile(
        empty,
        empty,
        none,
        none,
        empty,
        empty,
        np.zeros((0, 3), np.int64),
        empty,
        none,
        empty,
        np.zeros(0, bool),
        none,
        none,
        0.0,
        0,
        0,
        sides,
        sides,
        np.zeros((0, 2), np.int64),
    )


def _unmark_helpers(triangles, constrained, u, v, lines):
    """The constrained-edge bits ``constrained`` of ``triangles`` (vertices at lattice ``u, v``)
    with those cleared whose edge lies on a side helper segment of ``lines`` (:func:`tile_lines`):
    no constraint of the user's."""
    bits = constrained.astype(np.int64)
    helpers = lines.segments[is_helper(lines.feature)]
    if not len(helpers):
        return bits
    ax, ay = lines.u[helpers[:, 0]][None], lines.v[helpers[:, 0]][None]
    bx, by = lines.u[helpers[:, 1]][None], lines.v[helpers[:, 1]][None]
    for k in range(3):
        p, q = triangles[:, k], triangles[:, (k + 1) % 3]
        on_helper = np.ones((len(triangles), len(helpers)), dtype=bool)
        for end in (p, q):
            px, py = u[end][:, None], v[end][:, None]
            collinear = (bx - ax) * (py - ay) - (by - ay) * (px - ax) == 0
            on_helper &= collinear & ((px - ax) * (px - bx) + (py - ay) * (py - by) <= 0)
        bits[on_helper.any(axis=1)] &= ~(1 << k)
    return bits
