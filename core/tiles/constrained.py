"""Tiled runs with constraints (breaklines, flat areas, a boundary): :func:`constrained_raster_to_tin`.

For a raster held whole in memory, tiled because a tile size (or workers) asked for it, in every
nodata mode.  The steps, and why the TIN conforms:

1. One constraint graph for the whole raster (:func:`seam_split_graph`): built per tile window,
   snap rounding would put the points where a line crosses a seam at different places on the
   two sides.  A soft helper line along every inner seam makes the graph's splitting and snap
   rounding cut every segment where it crosses a seam, at a lattice point on the seam line, so no
   segment crosses a seam.  The helpers' pieces are dropped after (a user's segment lying on a
   seam keeps its own kind).
2. Every seam segment gets a profile within ε (:func:`seam_vertices`), as an unconstrained run's
   seams (:mod:`.seams`): in each run of cells triangles may cover, within ε of its valid cells
   outside lakes, through its nodes and the graph points on it with forced z, fixed; the graph's
   free points on it take the profile's z there.  Each edge between its cell vertices that holds
   valid cells next to a void is given to a tile, with a support cell.  Both tiles beside a seam
   get the same cells and points.
3. Every tile (:func:`conform_tile`) is refined from its seams' cell vertices as a tile of an
   unconstrained run is (:mod:`.tile`), its support triangles pinned, against the DEM with lakes
   at their z and the sides at the seams' cell profiles, then made to honour its part of the graph
   (:func:`tile_graph`) by :func:`..constraints.conform.conform_tin`, which inserts the seam
   points on the tile's hull edges and cuts segments where they leave its TIN over voids.  The
   side cells are not counted there (they are the seams'), so it inserts nothing else on a side.
4. The tiles' vertices are joined by lattice point; a tile edge on a seam holding another tile's
   vertex, a vertex given two elevations, or an edge of more than two triangles is an
   InternalError, and the whole TIN is measured by the independent evaluator at every counted
   cell (but those a tile's conforming stage set aside, as a whole run's does).  The TIN goes to
   the sinks in one block, its triangles with the edges on the constraints marked as a whole
   run's (:data:`.sinks.CONSTRAINED_FIELD`).
"""

from contextlib import ExitStack
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..constraints.conform import conform_tin
from ..constraints.lines import (
    BOUNDARY,
    FLAT,
    HARD,
    LATTICE,
    SOFT,
    Breakline,
    ConstraintGraph,
    constraint_graph,
    dem_z_at,
)
from ..errors import InputError, InternalError, check_cancelled
from ..patches.cdt import delaunay
from ..sampling import DemGrid, cell_centres
from ..slope import slope_aspect
from ..tin.domain import coverable_cells, covers_valid_cells_only, filled_elevations
from ..tin.evaluate import evaluate_tin, tin_at_cells
from ..tin.grid_tin import Tin
from .raster_tin import RasterTin, _layout, open_workers
from .seams import profile_tolerance, run_profiles, seam_edges
from .sinks import TinBlock
from .tile import TileTask, _refine

# Feature ids of the helper lines along the seams: below any layer's.
SEAM_FEATURE = -(1 << 40)
HELPER_IDS = 1 << 30


def constrained_raster_to_tin(
    grid, options, constraints, *, sinks=(), geographic=False, progress=None, is_cancelled=None, log=None
):
    """A tiled run of the whole ``grid`` (a ``DemGrid``) honouring ``constraints``
    (see the module docstring), its TIN written to ``sinks`` (entered here) in one block.

    Returns
    -------
    (RasterTin, ConstraintGraph)
        The run's counts, and the graph the TIN honours, split at the seams.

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
    domain = _Domain(
        coverable_cells(valid, options.nodata_mode, options.outline_tolerance),
        filled_elevations(z, valid),
        profile_tolerance(tolerance, float(np.abs(z[valid]).max(initial=0.0))) - 1e-9 * tolerance,
        options.nodata_mode,
        covers_valid_cells_only(options.nodata_mode, options.outline_tolerance),
    )
    tiles = layout.tiles()
    tile_shape = {tile.index: tile.shape for tile in tiles}
    seam_cells, seam_points, held = {}, {}, {}
    for segment in layout.segments():
        check_cancelled(is_cancelled)
        inner = tuple(
            index is not None and tile_shape[index][segment.axis] >= 3 for index in (segment.before, segment.after)
        )
        cells, points, edges = seam_vertices(segment, grid, graph, domain, inner, tolerance)
        for cell, value in cells.items():
            seam_cells.setdefault(cell, value)
        seam_points.update(points)
        for a, b, side, support in edges:
            held.setdefault(segment.before if side < 0 else segment.after, []).append((a, b, support))
    tasks = [
        _task(tile, grid, graph, domain, seam_cells, seam_points, held.get(tile.index, []), options, geographic)
        for tile in tiles
    ]
    pool = open_workers(None, n_workers)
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
    if domain.lone_vertices:
        u, v, vertex_z = _with_lone_seam_vertices(u, v, vertex_z, seam_cells, graph.counted)
    cols, rows = u / LATTICE, v / LATTICE
    # The cells the tiles' conforming stages set aside, where a ring was cut at a void's outline.
    counted = graph.counted.copy()
    for part in parts:
        counted[part.aside_rows, part.aside_cols] = False
    evaluation = evaluate_tin(z, counted, cols, rows, vertex_z, triangles, is_cancelled, domain.coverable)
    n_uncovered = evaluation.n_uncovered if np.array_equal(domain.coverable, valid) else evaluation.n_outside_triangles
    if evaluation.max_error > tolerance or n_uncovered or evaluation.n_not_coverable:
        raise InternalError(
            f"internal error: the independent check of the tiled constrained TIN measured {evaluation.max_error:g} > "
            f"ε = {tolerance:g} ({n_uncovered} counted samples uncovered, {evaluation.n_not_coverable} nodata cells "
            f"inside against nodata mode {options.nodata_mode}); please report this with the DEM and constraints"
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
        n_samples=int(np.count_nonzero(counted & valid)),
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
    # Helpers come after the user's lines, before the lakes and the boundary: a piece of a lake
    # shore or the boundary lying on a seam merges into the helper's piece there and carries its
    # feature id, with its own kind or-ed into the helper's SOFT.
    helper = _is_helper(graph.feature) & (graph.kind == SOFT)
    merged = _is_helper(graph.feature) & ~helper
    kind = graph.kind.copy()
    kind[merged] &= ~np.uint8(SOFT)
    feature = _ring_features(graph, merged, kind, constraints)
    keep = ~helper
    return replace(
        graph,
        segments=graph.segments[keep],
        kind=kind[keep].astype(np.uint8),
        feature=feature[keep],
        z_from_dem=graph.z_from_dem[keep],
    )


def _ring_features(graph, merged, kind, constraints):
    """``graph.feature`` with the ``merged`` pieces (a lake shore's or the boundary's, merged into
    a seam helper's) given the feature id of their ring: that of a piece of the same kind joined
    to them through the ring's points, else the first flat area's or boundary part's."""
    feature = graph.feature.copy()
    for flag, polygons in ((BOUNDARY, constraints.boundary), (FLAT, constraints.flat_areas)):
        chosen = merged & ((kind & flag) != 0)
        if not chosen.any():
            continue
        ring = np.flatnonzero((kind & flag) != 0)
        a, b = graph.segments[ring, 0], graph.segments[ring, 1]
        n = len(graph.u)
        _, component = connected_components(coo_matrix((np.ones(len(ring)), (a, b)), shape=(n, n)), directed=False)
        named = {}
        for k in ring[~merged[ring]]:
            named.setdefault(component[graph.segments[k, 0]], int(graph.feature[k]))
        for k in np.flatnonzero(chosen):
            feature[k] = named.get(component[graph.segments[k, 0]], polygons[0].feature_id)
    return feature


def _is_helper(feature):
    """Which feature ids are seam helpers' (:func:`seam_split_graph`)."""
    return (feature >= SEAM_FEATURE) & (feature < SEAM_FEATURE + HELPER_IDS)


@dataclass(frozen=True)
class _Domain:
    """What the seams and tiles of a run share about its voids: the cells triangles may cover,
    the DEM with every nodata cell at its nearest valid cell's z (:mod:`..tin.domain`), the bound
    of the seams' profiles around each counted cell, the nodata mode, and whether a valid cell
    may be a vertex of no triangle (:func:`..tin.domain.covers_valid_cells_only`)."""

    coverable: np.ndarray
    filled: np.ndarray
    margin: float
    nodata_mode: str
    lone_vertices: bool


def seam_vertices(segment, grid, graph, domain, inner, tolerance):
    """The profile of the seam ``segment`` (step 2 of the module docstring): its cell vertices,
    ``{(row, col): z}``, the z of the graph points on it, ``{(u, v): z}``, and the edges between
    its cell vertices that a tile must hold a triangle on, ``[(cell, cell, side, support)]``
    (as :func:`.seams.seam_edges`: -1 the tile before, +1 the tile after; ``inner`` says whether
    each has an inner line next to the seam).

    In each run of coverable cells the profile keeps within ``domain.margin`` of its valid cells
    outside lakes and goes through its ends (lake cells at their lake's z, nodata cells near
    their nearest valid cell's), its nodes and the graph points on it with forced z (hard lines,
    lake shores), fixed.  Its coverable cells at graph points, and (but in ``fill`` mode) next to
    a cell of an inner line that triangles may not cover, are vertices too.

    Raises
    ------
    InputError
        If a forced z (a hard line's or a lake's) at a counted cell centre of the seam is farther
        than ε from the DEM there, as the conforming stage refuses it in a whole run.
    """
    z = grid.z
    cells_r, cells_c = segment.cells(np.arange(segment.length))
    line_z = z[cells_r, cells_c]
    line_valid = grid.valid[cells_r, cells_c]
    lake = graph.flat_cells[cells_r, cells_c]
    in_lake = lake >= 0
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
        # Only a hard line forces z at a counted cell (a lake's cells are not counted): the soft
        # lines through the point are not named.
        at = (graph.segments == k).any(axis=1) & ((graph.kind & HARD) != 0)
        users = graph.feature[at][~_is_helper(graph.feature[at])]
        who = f"feature {int(users.min())}" if len(users) else "a flat area"
        row, col = int(graph.v[k]) // LATTICE, int(graph.u[k]) // LATTICE
        raise InputError(
            f"{who}: its z {graph.z[k]:g} is farther than ε = {tolerance:g} from the DEM "
            f"({z[row, col]:g}) at row {row}, column {col}, on a tile seam: correct the line's Z, or leave it "
            "without Z to take the DEM's"
        )
    lake_z = graph.flat_z[np.maximum(lake, 0)] if len(graph.flat_z) else np.zeros(segment.length)
    centre = np.where(in_lake, lake_z, np.where(line_valid, line_z, domain.filled[cells_r, cells_c]))
    margin = np.where(in_lake, 0.0, domain.margin)
    node_z = [float(centre[0]), float(centre[-1])]
    for end, position in ((0, 0.0), (1, segment.length - 1.0)):
        at_node = forced & (along == position)
        if at_node.any():
            node_z[end] = float(point_z[at_node][0])
    coverable = domain.coverable[cells_r, cells_c]
    lo, hi = centre - margin, centre + margin
    sampled = _forced_along(segment, grid, graph)
    held = ~np.isnan(sampled)
    far = held & counted & (np.abs(sampled - line_z) > tolerance)
    if far.any():
        k = int(np.flatnonzero(far)[0])
        row, col = int(cells_r[k]), int(cells_c[k])
        raise InputError(
            f"a hard line along a tile seam has z {sampled[k]:g} at row {row}, column {col}, farther than "
            f"ε = {tolerance:g} from the DEM ({z[row, col]:g}): correct the line's Z, or leave it without Z to take "
            "the DEM's"
        )
    # Where a line forces z at a cell the profile's interval takes it in: nothing is measured
    # there but at counted cells, where it is within ε (rounding kept inside the interval).
    sampled[held & counted] = np.clip(sampled[held & counted], lo[held & counted], hi[held & counted])
    lo[held], hi[held] = np.minimum(lo[held], sampled[held]), np.maximum(hi[held], sampled[held])
    px, vertex_z = run_profiles(
        lo, hi, line_valid & ~in_lake, coverable, node_z, along[forced], point_z[forced], sampled=sampled
    )
    is_cell = px == np.rint(px)
    sides = []
    for index, offset in ((0, -1), (1, 1)):
        if inner[index]:
            side_r, side_c = (cells_r + offset, cells_c) if along_u else (cells_r, cells_c + offset)
            sides.append(domain.coverable[side_r, side_c])
        else:
            sides.append(None)
    positions, cell_z = px[is_cell].astype(np.int64), vertex_z[is_cell]
    # Graph points at cell centres are cell vertices, so that both tiles have them (a line may
    # end on the seam from one side only).
    wanted = np.zeros(segment.length, dtype=bool)
    wanted[np.rint(along[along == np.rint(along)]).astype(np.int64)] = True
    if domain.nodata_mode != "fill":
        # The coverable cells next to a cell of an inner line that triangles may not cover are
        # vertices too: the tiles' triangles between the seam and a void then stay small, and
        # where they leave a gap beside the seam it is a cell wide at most.
        blocked = np.zeros(segment.length, dtype=bool)
        for side in sides:
            if side is not None:
                blocked |= ~side
        wanted |= ndimage.binary_dilation(blocked, structure=np.ones(3, bool))
    extra = np.setdiff1d(np.flatnonzero(wanted & coverable), positions)
    if len(extra):
        positions = np.concatenate([positions, extra])
        cell_z = np.concatenate([cell_z, np.interp(extra, px, vertex_z)])
        order = np.argsort(positions)
        positions, cell_z = positions[order], cell_z[order]
    positions, cell_z, edge_side, support, _ = seam_edges(
        positions,
        cell_z,
        coverable,
        line_valid,
        sides,
        domain.nodata_mode,
        profile=(px, vertex_z),
    )
    rows, cols = segment.cells(positions)
    cells = dict(zip(zip(rows.tolist(), cols.tolist()), cell_z.tolist()))
    edges = []
    for k in np.flatnonzero(edge_side):
        s_rows, s_cols = segment.cells(support[k : k + 1])
        s_row, s_col = int(s_rows[0]), int(s_cols[0])
        if along_u:
            s_row += int(edge_side[k])
        else:
            s_col += int(edge_side[k])
        edges.append(
            ((int(rows[k]), int(cols[k])), (int(rows[k + 1]), int(cols[k + 1])), int(edge_side[k]), (s_row, s_col))
        )
    lattice = np.rint(LATTICE * (segment.start + along)).astype(np.int64)
    keys = (
        zip(lattice.tolist(), [LATTICE * segment.line] * len(lattice))
        if along_u
        else zip([LATTICE * segment.line] * len(lattice), lattice.tolist())
    )
    on_profile = np.where(forced, point_z, np.interp(along, px, vertex_z))
    return cells, dict(zip(keys, on_profile.tolist())), edges


def _forced_along(segment, grid, graph):
    """The z that the hard lines and lake shores lying along ``segment`` force at its cells (as
    the conforming stage sets it at the vertices on them: the DEM's bilinear value on a hard line
    without Z, else the linear one between the segment's ends), NaN elsewhere."""
    forced = np.full(segment.length, np.nan)
    line = LATTICE * segment.line
    across, along = (graph.v, graph.u) if segment.axis == 0 else (graph.u, graph.v)
    a, b = graph.segments[:, 0], graph.segments[:, 1]
    lying = (across[a] == line) & (across[b] == line) & ((graph.kind & (HARD | FLAT)) != 0)
    for k in np.flatnonzero(lying):
        lo, hi = sorted((int(along[a[k]]), int(along[b[k]])))
        cells = np.arange(-(-lo // LATTICE), hi // LATTICE + 1)
        cells = cells[(cells >= segment.start) & (cells <= segment.stop)]
        t = (LATTICE * cells - along[a[k]]) / (along[b[k]] - along[a[k]])
        z = graph.z[a[k]] + t * (graph.z[b[k]] - graph.z[a[k]])
        if graph.z_from_dem[k] and not graph.kind[k] & FLAT:
            rows, cols = (
                (np.full(len(cells), segment.line), cells)
                if segment.axis == 0
                else (cells, np.full(len(cells), segment.line))
            )
            z = dem_z_at(grid.z, grid.valid, cols.astype(float), rows.astype(float))
        forced[cells - segment.start] = z
    return forced


def tile_graph(graph, tile, seam_points, side_cells):
    """``graph`` restricted to ``tile``, in the tile's coordinates (step 3 of the module
    docstring): its segments with both ends in the tile's closed rectangle (no segment crosses a
    seam, so that is exact) and every ring segment, its side cells not counted, and its free
    points on the sides at the seams' z ``seam_points``.

    A graph point on a side that no segment of the tile ends at (a line ending on the seam from
    the other side) gets a soft helper segment along the side to the point or cell vertex
    ``side_cells`` before it, so that the tile has it as a vertex wherever it holds the seam
    there, as the other tile has."""
    (r0, r1), (c0, c1) = tile.rows, tile.cols
    u0, v0 = LATTICE * c0, LATTICE * r0
    inside = (graph.u >= u0) & (graph.u <= LATTICE * c1) & (graph.v >= v0) & (graph.v <= LATTICE * r1)
    # Every lake shore and boundary segment, those of other tiles too (the conforming stage cuts
    # them away, outside the tile's TIN): the parity that tells the inside of a ring from its
    # outside needs the closed rings.
    mine = inside[graph.segments].all(axis=1) | ((graph.kind & (FLAT | BOUNDARY)) != 0)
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
    segments, kind, feature = index[segments], graph.kind[mine], graph.feature[mine]
    z_from_dem = graph.z_from_dem[mine]
    own = graph.segments[inside[graph.segments].all(axis=1)].ravel()
    own_points = set(zip(graph.u[own].tolist(), graph.v[own].tolist()))
    u, v, z, helpers = _side_helpers(tile, u, v, z, seam_points, side_cells, own_points)
    if len(helpers):
        segments = np.concatenate([segments, helpers])
        kind = np.concatenate([kind, np.full(len(helpers), SOFT, dtype=np.uint8)])
        feature = np.concatenate([feature, np.full(len(helpers), SEAM_FEATURE, dtype=np.int64)])
        z_from_dem = np.concatenate([z_from_dem, np.zeros(len(helpers), dtype=bool)])
    return ConstraintGraph(
        u=u - u0,
        v=v - v0,
        z=z,
        segments=segments,
        kind=kind,
        feature=feature,
        z_from_dem=z_from_dem,
        counted=counted,
        flat_cells=graph.flat_cells[r0 : r1 + 1, c0 : c1 + 1].copy(),
        flat_z=graph.flat_z,
    )


def _side_helpers(tile, u, v, z, seam_points, side_cells, own_points):
    """The points ``u, v, z`` (global lattice) with the side points of ``tile`` they lack and the
    cell vertices those need, and the helper segments of :func:`tile_graph` (point ids) of the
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
    ``tile_task`` as an unconstrained tile has it (its ``source`` unused), the tile's window of
    the DEM (``grid``, in the tile's own cells) and of the cells its triangles may cover
    (``coverable``), the elevations its refinement is measured against (``refined_z``) and its
    part of the graph (``graph``)."""

    tile_task: TileTask
    grid: DemGrid
    coverable: np.ndarray
    refined_z: np.ndarray
    graph: ConstraintGraph


def _task(tile, grid, graph, domain, seam_cells, seam_points, held, options, geographic):
    """The :class:`ConformTileTask` of ``tile``; ``held`` lists the seam edges it must hold a
    triangle on, ``(cell, cell, support)``."""
    (r0, r1), (c0, c1) = tile.rows, tile.cols
    on_side = sorted(
        (r, c) for (r, c) in seam_cells if r0 <= r <= r1 and c0 <= c <= c1 and (r in (r0, r1) or c in (c0, c1))
    )
    index_of = {cell: k for k, cell in enumerate(on_side)}
    window = (slice(r0, r1 + 1), slice(c0, c1 + 1))
    flat = graph.flat_cells[window]
    filled = domain.filled[window]
    refined_z = np.where(flat >= 0, graph.flat_z[np.maximum(flat, 0)], filled) if len(graph.flat_z) else filled.copy()
    # The refinement sees the sides at the seams' cell profiles.
    for line, axis in ((r0, 0), (r1, 0), (c0, 1), (c1, 1)):
        side = [cell for cell in on_side if cell[axis] == line]
        positions = np.array([cell[1 - axis] for cell in side])
        values = np.array([seam_cells[cell] for cell in side])
        if axis == 0:
            refined_z[line - r0, :] = np.interp(np.arange(c0, c1 + 1), positions, values)
        else:
            refined_z[:, line - c0] = np.interp(np.arange(r0, r1 + 1), positions, values)
    edges = np.array([(index_of[a], index_of[b]) for a, b, _ in held], dtype=np.int64).reshape(-1, 2)
    supports = np.array([support for _, _, support in held], dtype=np.int64).reshape(-1, 2)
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
        edges=edges,
        edge_support=supports,
    )
    x0, dx, _, y0, _, dy = grid.geotransform
    tile_grid = DemGrid(
        grid.z[window].copy(), grid.valid[window].copy(), (x0 + c0 * dx, dx, 0.0, y0 + r0 * dy, 0.0, dy)
    )
    return ConformTileTask(
        tile_task,
        tile_grid,
        domain.coverable[window].copy(),
        refined_z,
        tile_graph(graph, tile, seam_points, {cell: seam_cells[cell] for cell in on_side}),
    )


@dataclass(frozen=True)
class ConformedTile:
    """One tile's part of the TIN: global lattice coordinates ``u, v`` of its vertices, their
    ``z``, its triangles (local vertex ids), their edges on the constraints (``constrained``,
    bits as :attr:`..constraints.conform.ConstrainedTin.triangle_constrained`), and the global
    cells ``aside_rows, aside_cols`` its conforming stage set aside (not counted, where a ring
    was cut at a void's outline)."""

    u: np.ndarray
    v: np.ndarray
    z: np.ndarray
    triangles: np.ndarray
    constrained: np.ndarray
    aside_rows: np.ndarray
    aside_cols: np.ndarray


def conform_tile(task, is_cancelled=None, progress=None):
    """The :class:`ConformedTile` of ``task`` (step 3 of the module docstring), on a worker.

    The tile's seam edges given to it are pinned to their support triangles from the start (as an
    unconstrained tile's last attempt pins them), so that they hold a triangle next to voids."""
    tile_task, grid = task.tile_task, task.grid
    (r0, _), (c0, _) = tile_task.tile.rows, tile_task.tile.cols
    rows, cols = tile_task.boundary_rows - r0, tile_task.boundary_cols - c0
    samples = grid
    if grid.valid.any():
        supported = np.ones(len(tile_task.edges), dtype=bool)
        refinement, _ = _refine(
            tile_task, task.refined_z, grid.valid, task.coverable, rows, cols, supported, is_cancelled, progress
        )
    elif tile_task.nodata_mode == "fill":
        # Nothing to measure: the seams' triangulation as it is (as an unconstrained tile's), and
        # the conforming stage takes the elevations the tile was refined against as its samples
        # (it needs some for its rounding margin); none counts.
        refinement = SimpleNamespace(
            rows=rows, cols=cols, vertex_z=tile_task.boundary_z, triangles=delaunay(cols, rows)[0], converged=True
        )
        samples = DemGrid(task.refined_z, np.ones(grid.shape, dtype=bool), grid.geotransform)
    else:
        # Nothing to cover, no seam edge to hold: no triangle.
        empty = np.zeros(0, dtype=np.int64)
        return ConformedTile(empty, empty, np.zeros(0), np.zeros((0, 3), np.int64), empty, empty, empty)
    m = len(refinement.triangles)
    # Side vertices of no triangle (a one-cell strip of valid cells along a seam, where triangles
    # cover valid cells only) are left out: the seams keep them (_with_lone_seam_vertices), and
    # the seam helpers along them then lie over a void, where the conforming stage cuts them.
    height, width = grid.shape
    used = np.zeros(len(refinement.rows), dtype=bool)
    used[refinement.triangles.ravel()] = True
    on_side = (refinement.rows == 0) | (refinement.rows == height - 1)
    on_side |= (refinement.cols == 0) | (refinement.cols == width - 1)
    keep = used | ~on_side
    triangles = (np.cumsum(keep) - 1)[refinement.triangles]
    vertex_rows, vertex_cols = refinement.rows[keep].astype(np.int64), refinement.cols[keep].astype(np.int64)
    tin = Tin(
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
    out = conform_tin(samples, tin, task.graph, tile_task.tolerance, task.coverable, is_cancelled=is_cancelled)
    u = np.rint(out.vertex_cols_exact * LATTICE).astype(np.int64)
    v = np.rint(out.vertex_rows_exact * LATTICE).astype(np.int64)
    # The counted cells its conforming stage set aside, as a whole run's does: those its
    # triangles leave uncovered (no vertex either), and those in or on a lake's triangles.
    covered = np.zeros(grid.shape, dtype=bool)
    in_lake = np.zeros(grid.shape, dtype=bool)
    at_cell = (u % LATTICE == 0) & (v % LATTICE == 0)
    covered[v[at_cell] // LATTICE, u[at_cell] // LATTICE] = True
    surfaces = tin_at_cells(out.vertex_cols_exact, out.vertex_rows_exact, out.vertices[:, 2], out.triangles, grid.shape)
    for triangle, cell, _ in surfaces:
        covered.ravel()[cell] = True
        in_lake.ravel()[cell[out.triangle_flat[triangle] >= 0]] = True
    aside_rows, aside_cols = np.nonzero(task.graph.counted & grid.valid & (in_lake | ~covered))
    return ConformedTile(
        u=u + LATTICE * c0,
        v=v + LATTICE * r0,
        z=out.vertices[:, 2].copy(),
        triangles=out.triangles.copy(),
        constrained=_unmark_helpers(out.triangles, out.triangle_constrained, u, v, task.graph),
        aside_rows=aside_rows + r0,
        aside_cols=aside_cols + c0,
    )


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


def _unmark_helpers(triangles, constrained, u, v, graph):
    """The constrained-edge bits ``constrained`` of ``triangles`` (vertices at lattice ``u, v``)
    with those cleared whose edge lies on a side helper segment of ``graph`` (:func:`tile_graph`):
    no constraint of the user's."""
    bits = constrained.astype(np.int64)
    helpers = graph.segments[_is_helper(graph.feature)]
    if not len(helpers):
        return bits
    ax, ay = graph.u[helpers[:, 0]][None], graph.v[helpers[:, 0]][None]
    bx, by = graph.u[helpers[:, 1]][None], graph.v[helpers[:, 1]][None]
    for k in range(3):
        p, q = triangles[:, k], triangles[:, (k + 1) % 3]
        on_helper = np.ones((len(triangles), len(helpers)), dtype=bool)
        for end in (p, q):
            px, py = u[end][:, None], v[end][:, None]
            collinear = (bx - ax) * (py - ay) - (by - ay) * (px - ax) == 0
            on_helper &= collinear & ((px - ax) * (px - bx) + (py - ay) * (py - by) <= 0)
        bits[on_helper.any(axis=1)] &= ~(1 << k)
    return bits


def _with_lone_seam_vertices(u, v, z, seam_cells, counted):
    """The joined vertices ``u, v, z`` with the seams' cell vertices at counted cells that no tile
    kept (valid cells no triangle may reach where triangles cover valid cells only: a one-cell strip
    along a seam), as vertices of no triangle."""
    cells = np.array(list(seam_cells), dtype=np.int64).reshape(-1, 2)
    values = np.array(list(seam_cells.values()), dtype=np.float64)
    su, sv = LATTICE * cells[:, 1], LATTICE * cells[:, 0]
    width = max(int(u.max(initial=0)), int(su.max(initial=0))) + 1
    lone = counted[cells[:, 0], cells[:, 1]] & ~np.isin(sv * width + su, v * width + u)
    return np.concatenate([u, su[lone]]), np.concatenate([v, sv[lone]]), np.concatenate([z, values[lone]])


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
