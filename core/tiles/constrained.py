"""Tiled runs with constraints (breaklines, flat areas, a boundary): :func:`constrained_raster_to_tin`.

For a raster held whole in memory, tiled because a tile size (or workers) asked for it.  The
steps, and why the TIN conforms:

1. One constraint graph for the whole raster (:func:`seam_split_graph`): built per tile window,
   snap rounding would put the points where a line crosses a seam at different places on the
   two sides.  A soft helper line along every inner seam makes the graph's splitting and snap
   rounding cut every segment where it crosses a seam, at a lattice point on the seam line, so no
   segment crosses a seam.  The helpers' pieces are dropped after, but those inside a lake or the
   boundary: they close each tile's rings along its sides, as the conforming stage needs.
2. Every seam segment gets a profile within ε (:func:`seam_vertices`): its cells outside lakes
   within ε, its nodes and the graph points on it with forced z fixed; the graph's free points on
   it take the profile's z there.  Both tiles beside a seam get the same cells and points.
3. Every tile (:func:`conform_tile`) is refined from its seams' cell vertices as a tile of an
   unconstrained run is (:mod:`.tile`), against the DEM with lakes at their z and the sides at
   the seams' profiles, then made to honour its part of the graph (:func:`tile_graph`) by
   :func:`..constraints.conform.conform_tin`, which inserts the seam points on the tile's hull
   edges.  The side cells are not counted there (they are the seams'), so it inserts nothing
   else on a side.
4. The tiles' vertices are joined by lattice point; a tile edge on a seam holding another tile's
   vertex, a vertex given two elevations, or an edge of more than two triangles is an
   InternalError, and the whole TIN is measured by the independent evaluator at every counted
   cell.  The TIN goes to the sinks in one block, its triangles with the edges on the constraints
   marked as a whole run's (:data:`.sinks.CONSTRAINED_FIELD`), the seam helpers' not.
"""

from contextlib import ExitStack
from dataclasses import dataclass, replace

import numpy as np

from ..constraints.conform import conform_tin
from ..constraints.lines import BOUNDARY, FLAT, LATTICE, Breakline, ConstraintGraph, constraint_graph
from ..errors import InputError, InternalError, check_cancelled
from ..sampling import DemGrid, cell_centres
from ..slope import slope_aspect
from ..tin.evaluate import evaluate_tin
from ..tin.grid_tin import Tin
from .raster_tin import RasterTin, _layout, _pool
from .seams import profile_tolerance, profile_vertices
from .sinks import TinBlock
from .tile import TileTask, _refine

# Feature ids of the helper lines along the seams: below any layer's.
SEAM_FEATURE = -(1 << 40)
HELPER_IDS = 1 << 30


def constrained_raster_to_tin(
    grid, options, constraints, *, sinks=(), geographic=False, progress=None, is_cancelled=None, log=None
):
    """A tiled run of the whole ``grid`` (a ``DemGrid`` without nodata) honouring ``constraints``
    (see the module docstring), its TIN written to ``sinks`` (entered here) in one block.

    Returns
    -------
    (RasterTin, ConstraintGraph)
        The run's counts, and the graph the TIN honours (seam helpers inside lakes and the
        boundary included).

    Raises
    ------
    InputError
        For bad constraints (:func:`..constraints.lines.constraint_graph`, and as
        :func:`..constraints.conform.conform_tin`), and a hard line or lake whose z is farther than
        ε from the DEM at a seam cell.
    InternalError
        If a check of the joined TIN fails (a bug).
    """
    z, valid = grid.z, grid.valid
    tolerance = options.tolerance
    layout, n_workers = _layout(grid.shape, options.memory_limit, options.tile_size, options.workers, False)
    graph = seam_split_graph(constraints, z, valid, tolerance, layout)
    seam_cells, seam_points = {}, {}
    for segment in layout.segments():
        check_cancelled(is_cancelled)
        cells, points = seam_vertices(segment, z, graph, tolerance)
        for cell, value in cells.items():
            seam_cells.setdefault(cell, value)
        seam_points.update(points)
    tiles = layout.tiles()
    tasks = [_task(tile, grid, graph, seam_cells, seam_points, options, geographic) for tile in tiles]
    pool = _pool(None, n_workers)
    if log is not None:
        log(
            f"{grid.shape[0]} x {grid.shape[1]} cells in {layout.describe()} with constraints, "
            f"on {pool.count} process(es)"
        )
    done = np.zeros(len(tiles))

    def tile_progress(index, percent):
        done[index] = percent
        if progress is not None:
            progress(min(0.9 * done.mean(), 90.0))

    parts = [None] * len(tiles)
    try:
        for index, part in pool.map(conform_tile, tasks, [tile.name for tile in tiles], is_cancelled, tile_progress):
            parts[index] = part
            tile_progress(index, 100.0)
    finally:
        pool.close()
    u, v, vertex_z, triangles, constrained = join_tiles(parts)
    check_seams(u, v, triangles, layout)
    cols, rows = u / LATTICE, v / LATTICE
    evaluation = evaluate_tin(z, graph.counted, cols, rows, vertex_z, triangles, is_cancelled, valid)
    if evaluation.max_error > tolerance or evaluation.n_uncovered or evaluation.n_not_coverable:
        raise InternalError(
            f"internal error: the independent check of the tiled constrained TIN measured {evaluation.max_error:g} > "
            f"ε = {tolerance:g} ({evaluation.n_uncovered} counted samples uncovered); please report this with the "
            "DEM and constraints"
        )
    block = _block(grid, cols, rows, vertex_z, triangles, constrained, evaluation, geographic)
    with ExitStack() as stack:
        for sink in [stack.enter_context(sink) for sink in sinks]:
            sink.add(block)
    if progress is not None:
        progress(100.0)
    on_seam = np.zeros(len(u), dtype=bool)
    for line in layout.col_cuts:
        on_seam |= u == LATTICE * line
    for line in layout.row_cuts:
        on_seam |= v == LATTICE * line
    tin = RasterTin(
        n_vertices=len(u),
        n_triangles=len(triangles),
        max_error=float(evaluation.max_error),
        tolerance=tolerance,
        within_tolerance=True,
        n_samples=int(np.count_nonzero(graph.counted & valid)),
        n_uncovered=0,
        layout=layout,
        workers=pool.count,
        n_seam_vertices=int(np.count_nonzero(on_seam)),
        n_supports=int(sum(len(task.tile_task.edges) for task in tasks)),
        method=options.method,
        nodata_mode=options.nodata_mode,
    )
    return tin, graph


def seam_split_graph(constraints, z, valid, tolerance, layout):
    """The whole raster's :class:`..constraints.lines.ConstraintGraph` with every segment split
    where it crosses an inner seam of ``layout`` (see the module docstring, step 1)."""
    rows, cols = z.shape
    inner_cols, inner_rows = layout.col_cuts[1:-1], layout.row_cuts[1:-1]
    helpers = tuple(
        Breakline(SEAM_FEATURE + k, np.array([c, c], float), np.array([0.0, rows - 1.0]), None, False)
        for k, c in enumerate(inner_cols)
    ) + tuple(
        Breakline(SEAM_FEATURE + len(inner_cols) + k, np.array([0.0, cols - 1.0]), np.array([r, r], float), None, False)
        for k, r in enumerate(inner_rows)
    )
    graph = constraint_graph(
        replace(constraints, breaklines=tuple(constraints.breaklines) + helpers), z, valid, tolerance
    )
    helper = _is_helper(graph.feature)
    a, b = graph.segments[:, 0], graph.segments[:, 1]
    kind = graph.kind.copy()
    kind[helper] = 0
    pieces = np.flatnonzero(helper)
    for flag in (FLAT, BOUNDARY):
        rings = graph.segments[~helper & ((graph.kind & flag) != 0)]
        if len(rings) and len(pieces):
            # Midpoints in doubled lattice coordinates: exact integers.
            inside = _inside_rings(
                graph.u[a[pieces]] + graph.u[b[pieces]],
                graph.v[a[pieces]] + graph.v[b[pieces]],
                2 * graph.u,
                2 * graph.v,
                rings,
            )
            kind[pieces[inside]] |= flag
    keep = kind != 0
    return replace(
        graph,
        segments=graph.segments[keep],
        kind=kind[keep].astype(np.uint8),
        feature=graph.feature[keep],
        z_from_dem=graph.z_from_dem[keep],
    )


def _is_helper(feature):
    """Which feature ids are seam helpers' (:func:`seam_split_graph`)."""
    return (feature >= SEAM_FEATURE) & (feature < SEAM_FEATURE + HELPER_IDS)


def _inside_rings(px, py, u, v, rings):
    """Even-odd parity of the points ``(px, py)`` against the ring segments ``rings`` (point ids
    into ``u, v``), exact in int64; no point may lie on a ring."""
    ax, ay, bx, by = u[rings[:, 0]], v[rings[:, 0]], u[rings[:, 1]], v[rings[:, 1]]
    inside = np.zeros(len(px), dtype=bool)
    for k in range(len(px)):
        straddle = (ay > py[k]) != (by > py[k])
        cross = (px[k] - ax) * (by - ay) - (py[k] - ay) * (bx - ax)
        left = np.where(by > ay, cross < 0, cross > 0)
        inside[k] = np.count_nonzero(straddle & left) % 2 == 1
    return inside


def seam_vertices(segment, z, graph, tolerance):
    """The profile of the seam ``segment`` (step 2 of the module docstring): its cell vertices,
    ``{(row, col): z}``, and the z of the graph points on it, ``{(u, v): z}``.

    Raises
    ------
    InputError
        If a forced z (a hard line's or a lake's) at a counted cell centre of the seam is farther
        than ε from the DEM there, as the conforming stage refuses it in a whole run.
    """
    cells_r, cells_c = segment.cells(np.arange(segment.length))
    line_z = z[cells_r, cells_c]
    in_lake = graph.flat_cells[cells_r, cells_c] >= 0
    # The corridor: every cell outside the lakes (those outside the boundary too: leaving them
    # out gives long side edges, whose triangles the boundary then clips).
    corridor = ~in_lake
    along_u = segment.axis == 0
    on = (graph.v == LATTICE * segment.line) if along_u else (graph.u == LATTICE * segment.line)
    along = (graph.u if along_u else graph.v)[on] / LATTICE - segment.start
    ok = (along >= 0) & (along <= segment.length - 1)
    points = np.flatnonzero(on)[ok]
    along = along[ok]
    point_z = graph.z[points]
    forced = ~np.isnan(point_z)
    at_cell = forced & (along == np.rint(along))
    cell = np.rint(along[at_cell]).astype(np.int64)
    counted = graph.counted[cells_r, cells_c]
    off = counted[cell] & (np.abs(point_z[at_cell] - line_z[cell]) > tolerance)
    if off.any():
        k = points[np.flatnonzero(at_cell)[np.flatnonzero(off)[0]]]
        features = graph.feature[(graph.segments == k).any(axis=1)]
        users = features[~_is_helper(features)]
        who = f"feature {int(users.min())}" if len(users) else "a flat area"
        row, col = int(graph.v[k]) // LATTICE, int(graph.u[k]) // LATTICE
        raise InputError(
            f"{who}: its z {graph.z[k]:g} is farther than ε = {tolerance:g} from the DEM "
            f"({z[row, col]:g}) at row {row}, column {col}, on a tile seam: correct the line's Z, or leave it "
            "without Z to take the DEM's"
        )
    ends = (0, segment.length - 1)
    node_z = [
        float(graph.flat_z[graph.flat_cells[cells_r[e], cells_c[e]]]) if in_lake[e] else float(line_z[e]) for e in ends
    ]
    margin = profile_tolerance(tolerance, float(np.abs(z).max())) - 1e-9 * tolerance
    # Cells first, then the nodes and forced points, which win where they share a position.
    x = np.concatenate([np.flatnonzero(corridor).astype(float), [0.0, segment.length - 1.0], along[forced]])
    lo = np.concatenate([line_z[corridor] - margin, node_z, point_z[forced]])
    hi = np.concatenate([line_z[corridor] + margin, node_z, point_z[forced]])
    order = np.argsort(x, kind="stable")
    x, lo, hi = x[order], lo[order], hi[order]
    x, first = np.unique(x, return_index=True)
    last = np.concatenate([first[1:] - 1, [len(order) - 1]])
    lo, hi = lo[last], hi[last]
    index, vertex_z = profile_vertices(x, lo, hi, fixed_start=lo[0], fixed_end=lo[-1])
    px = x[index]
    is_cell = px == np.rint(px)
    rows, cols = segment.cells(px[is_cell].astype(np.int64))
    cells = dict(zip(zip(rows.tolist(), cols.tolist()), vertex_z[is_cell].tolist()))
    lattice = np.rint(LATTICE * (segment.start + along)).astype(np.int64)
    keys = (
        zip(lattice.tolist(), [LATTICE * segment.line] * len(lattice))
        if along_u
        else zip([LATTICE * segment.line] * len(lattice), lattice.tolist())
    )
    return cells, dict(zip(keys, np.interp(along, px, vertex_z).tolist()))


def tile_graph(graph, tile, seam_points):
    """``graph`` restricted to ``tile``, in the tile's coordinates (step 3 of the module
    docstring): its segments with both ends in the tile's closed rectangle (no segment crosses a
    seam, so that is exact), its side cells not counted, and its free points on the sides at the
    seams' z ``seam_points``."""
    (r0, r1), (c0, c1) = tile.rows, tile.cols
    u0, v0 = LATTICE * c0, LATTICE * r0
    inside = (graph.u >= u0) & (graph.u <= LATTICE * c1) & (graph.v >= v0) & (graph.v <= LATTICE * r1)
    mine = inside[graph.segments].all(axis=1)
    segments = graph.segments[mine]
    points = np.unique(segments.ravel())
    index = np.full(len(graph.u), -1, dtype=np.int64)
    index[points] = np.arange(len(points))
    u, v, z = graph.u[points], graph.v[points], graph.z[points].copy()
    for k in np.flatnonzero(np.isnan(z)):
        key = (int(u[k]), int(v[k]))
        if key in seam_points:
            z[k] = seam_points[key]
    counted = graph.counted[r0 : r1 + 1, c0 : c1 + 1].copy()
    counted[[0, -1], :] = False
    counted[:, [0, -1]] = False
    return ConstraintGraph(
        u=u - u0,
        v=v - v0,
        z=z,
        segments=index[segments],
        kind=graph.kind[mine],
        feature=graph.feature[mine],
        z_from_dem=graph.z_from_dem[mine],
        counted=counted,
        flat_cells=graph.flat_cells[r0 : r1 + 1, c0 : c1 + 1].copy(),
        flat_z=graph.flat_z,
    )


@dataclass(frozen=True)
class ConformTileTask:
    """What a worker needs for one tile of a constrained tiled run (:func:`conform_tile`):
    ``tile_task`` as an unconstrained tile has it (its ``source`` unused), the tile's window of
    the DEM (``grid``, in the tile's own cells), the elevations its refinement is measured against
    (``refined_z``) and its part of the graph (``graph``)."""

    tile_task: TileTask
    grid: DemGrid
    refined_z: np.ndarray
    graph: ConstraintGraph


def _task(tile, grid, graph, seam_cells, seam_points, options, geographic):
    (r0, r1), (c0, c1) = tile.rows, tile.cols
    on_side = sorted(
        (r, c) for (r, c) in seam_cells if r0 <= r <= r1 and c0 <= c <= c1 and (r in (r0, r1) or c in (c0, c1))
    )
    index_of = {cell: k for k, cell in enumerate(on_side)}
    z = grid.z[r0 : r1 + 1, c0 : c1 + 1]
    flat = graph.flat_cells[r0 : r1 + 1, c0 : c1 + 1]
    refined_z = np.where(flat >= 0, graph.flat_z[np.maximum(flat, 0)], z) if len(graph.flat_z) else z.copy()
    # Every side edge with a cell between its ends has a support triangle (the middle cell one
    # step inside), and the refinement sees the sides at the seams' cell profiles.
    edges, supports = [], []
    for line, axis, inward in ((r0, 0, 1), (r1, 0, -1), (c0, 1, 1), (c1, 1, -1)):
        side = [cell for cell in on_side if cell[axis] == line]
        positions = np.array([cell[1 - axis] for cell in side])
        values = np.array([seam_cells[cell] for cell in side])
        if axis == 0:
            refined_z[line - r0, :] = np.interp(np.arange(c0, c1 + 1), positions, values)
        else:
            refined_z[:, line - c0] = np.interp(np.arange(r0, r1 + 1), positions, values)
        for a, b in zip(side, side[1:]):
            if b[1 - axis] - a[1 - axis] >= 2:
                middle = (a[1 - axis] + b[1 - axis]) // 2
                edges.append((index_of[a], index_of[b]))
                supports.append((line + inward, middle) if axis == 0 else (middle, line + inward))
    tile_task = TileTask(
        source=None,
        tile=tile,
        tolerance=options.tolerance,
        method=options.method,
        nodata_mode=options.nodata_mode,
        outline_tolerance=options.outline_tolerance,
        geographic=geographic,
        boundary_rows=np.array([r for r, _ in on_side], dtype=np.int64),
        boundary_cols=np.array([c for _, c in on_side], dtype=np.int64),
        boundary_z=np.array([seam_cells[cell] for cell in on_side]),
        edges=np.array(edges, dtype=np.int64).reshape(-1, 2),
        edge_support=np.array(supports, dtype=np.int64).reshape(-1, 2),
    )
    x0, dx, _, y0, _, dy = grid.geotransform
    window = DemGrid(
        z.copy(), grid.valid[r0 : r1 + 1, c0 : c1 + 1].copy(), (x0 + c0 * dx, dx, 0.0, y0 + r0 * dy, 0.0, dy)
    )
    return ConformTileTask(tile_task, window, refined_z, tile_graph(graph, tile, seam_points))


@dataclass(frozen=True)
class ConformedTile:
    """One tile's part of the TIN: global lattice coordinates ``u, v`` of its vertices, their
    ``z``, its triangles (local vertex ids) and their edges on the constraints (``constrained``,
    bits as :attr:`..constraints.conform.ConstrainedTin.triangle_constrained`)."""

    u: np.ndarray
    v: np.ndarray
    z: np.ndarray
    triangles: np.ndarray
    constrained: np.ndarray


def conform_tile(task, is_cancelled=None, progress=None):
    """The :class:`ConformedTile` of ``task`` (step 3 of the module docstring), on a worker."""
    tile_task, grid = task.tile_task, task.grid
    (r0, _), (c0, _) = tile_task.tile.rows, tile_task.tile.cols
    rows, cols = tile_task.boundary_rows - r0, tile_task.boundary_cols - c0
    supported = np.ones(len(tile_task.edges), dtype=bool)
    refinement, _ = _refine(
        tile_task, task.refined_z, grid.valid, grid.valid, rows, cols, supported, is_cancelled, progress
    )
    m = len(refinement.triangles)
    tin = Tin(
        vertices=np.column_stack([refinement.cols, refinement.rows, refinement.vertex_z]).astype(float),
        vertex_row=refinement.rows.astype(np.int64),
        vertex_col=refinement.cols.astype(np.int64),
        sample_z=grid.z[refinement.rows, refinement.cols],
        triangles=refinement.triangles,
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
    out = conform_tin(grid, tin, task.graph, tile_task.tolerance, grid.valid, is_cancelled=is_cancelled)
    u = np.rint(out.vertex_cols_exact * LATTICE).astype(np.int64)
    v = np.rint(out.vertex_rows_exact * LATTICE).astype(np.int64)
    return ConformedTile(
        u=u + LATTICE * c0,
        v=v + LATTICE * r0,
        z=out.vertices[:, 2].copy(),
        triangles=out.triangles.copy(),
        constrained=_unmark_helpers(out.triangles, out.triangle_constrained, u, v, task.graph),
    )


def _unmark_helpers(triangles, constrained, u, v, graph):
    """The constrained-edge bits ``constrained`` of ``triangles`` (vertices at lattice ``u, v``)
    with those cleared whose edge lies on no segment of ``graph`` but a seam helper's: the helpers
    kept inside lakes and the boundary are no constraint of the user's."""
    user = graph.segments[~_is_helper(graph.feature)]
    ax, ay = graph.u[user[:, 0]][None], graph.v[user[:, 0]][None]
    bx, by = graph.u[user[:, 1]][None], graph.v[user[:, 1]][None]
    bits = constrained.astype(np.int64)
    for k in range(3):
        marked = np.flatnonzero(bits & (1 << k))
        if not len(marked):
            continue
        p, q = triangles[marked, k], triangles[marked, (k + 1) % 3]
        # Both ends on a user segment (exact integers): collinear with it and within its extent.
        on_user = np.ones((len(marked), len(user)), dtype=bool)
        for end in (p, q):
            px, py = u[end][:, None], v[end][:, None]
            collinear = (bx - ax) * (py - ay) - (by - ay) * (px - ax) == 0
            within = (px - ax) * (px - bx) + (py - ay) * (py - by) <= 0
            on_user &= collinear & within
        bits[marked[~on_user.any(axis=1)]] &= ~(1 << k)
    return bits


def join_tiles(parts):
    """The tiles' parts as one TIN: lattice ``u, v``, ``z``, triangles and their constrained-edge
    bits, a vertex shared by tiles once; InternalError if two tiles give a shared vertex different
    elevations."""
    u = np.concatenate([part.u for part in parts])
    v = np.concatenate([part.v for part in parts])
    z = np.concatenate([part.z for part in parts])
    keys = v * (u.max(initial=0) + 1) + u
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    if np.any(z != z[first][inverse]):
        k = int(np.flatnonzero(z != z[first][inverse])[0])
        raise InternalError(
            f"internal error: two tiles gave the seam vertex at row {v[k] / LATTICE:g}, column {u[k] / LATTICE:g} "
            "different elevations; please report this with the DEM and constraints"
        )
    offsets = np.cumsum([0] + [len(part.u) for part in parts])
    triangles = np.concatenate([inverse[part.triangles + offset] for part, offset in zip(parts, offsets)])
    order = np.argsort(first)  # vertices in the order the tiles first give them
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    constrained = np.concatenate([part.constrained for part in parts])
    return u[first][order], v[first][order], z[first][order], rank[triangles].reshape(-1, 3), constrained


def check_seams(u, v, triangles, layout):
    """InternalError unless the joined TIN conforms on the seams: no triangle edge lying on a
    seam line holds a vertex strictly inside it, and no edge has more than two triangles."""
    a, b = triangles.ravel(), np.roll(triangles, -1, axis=1).ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    _, count = np.unique(lo * len(u) + hi, return_counts=True)
    if np.any(count > 2):
        raise InternalError("internal error: the tiles' triangles overlap on a seam; please report this with the DEM")
    for lines, across, along in ((layout.col_cuts, u, v), (layout.row_cuts, v, u)):
        for line in lines:
            on = across == LATTICE * line
            positions = np.sort(along[on])
            edge = on[a] & on[b]
            start, stop = np.minimum(along[a[edge]], along[b[edge]]), np.maximum(along[a[edge]], along[b[edge]])
            between = np.searchsorted(positions, stop, "left") - np.searchsorted(positions, start, "right")
            if np.any(between > 0):
                raise InternalError(
                    f"internal error: a T-junction on the seam at {'column' if lines is layout.col_cuts else 'row'} "
                    f"{line}; please report this with the DEM and constraints"
                )


def _block(grid, cols, rows, vertex_z, triangles, constrained, evaluation, geographic):
    """The joined TIN as one :class:`.sinks.TinBlock`, triangles counter-clockwise in world x, y,
    with their ``constrained`` edge bits."""
    x, y = cell_centres(grid.geotransform, rows, cols)
    xyz = np.column_stack([x, y, vertex_z])
    corner_x, corner_y = x[triangles], y[triangles]
    area = (corner_x[:, 1] - corner_x[:, 0]) * (corner_y[:, 2] - corner_y[:, 0]) - (corner_x[:, 2] - corner_x[:, 0]) * (
        corner_y[:, 1] - corner_y[:, 0]
    )
    flipped = area < 0
    triangles = np.where(flipped[:, None], triangles[:, ::-1], triangles)
    # Reversed corners (c, b, a): edges c->b, b->a, a->c are old edges 1, 0 and 2.
    swapped = ((constrained >> 1) & 1) | ((constrained & 1) << 1) | (constrained & 4)
    constrained = np.where(flipped, swapped, constrained)
    slope, aspect = slope_aspect(xyz, triangles, geographic=geographic)
    vertex_row = np.clip(np.rint(rows), 0, grid.shape[0] - 1).astype(np.int64)
    vertex_col = np.clip(np.rint(cols), 0, grid.shape[1] - 1).astype(np.int64)
    at_centre = (vertex_row == rows) & (vertex_col == cols) & grid.valid[vertex_row, vertex_col]
    return TinBlock(
        vertex_id=np.arange(len(xyz), dtype=np.int64),
        xyz=xyz,
        sample_z=np.where(at_centre, grid.z[vertex_row, vertex_col], np.nan),
        row=vertex_row,
        col=vertex_col,
        triangle_id=np.arange(len(triangles), dtype=np.int64),
        triangles=triangles,
        corners=xyz[triangles],
        max_error=evaluation.triangle_max_error,
        n_samples=evaluation.triangle_n_samples,
        slope_deg=slope,
        aspect_deg=aspect,
        over_void=evaluation.triangle_n_nodata > 0,
        constraint=constrained.astype(np.int64),
    )
