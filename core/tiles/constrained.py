"""Tiled runs with constraints (breaklines, flat areas, a boundary): :func:`constrained_raster_to_tin`.

For a raster of any size, read window by window as an unconstrained tiled run reads it
(:mod:`.raster_tin`: tiles sized from the memory limit unless a tile size is given, on local
worker processes or a Dask cluster), in every nodata mode.  The steps, and why the TIN conforms:

1. One constraint graph for the whole raster, its vector part only (:func:`seam_split_lines`, a
   :class:`..constraints.lines.ConstraintLines` built reading the DEM in windows): built per tile
   window, snap rounding would put the points where a line crosses a seam at different places on
   the two sides.  A soft helper line along every inner seam makes the graph's splitting and snap
   rounding cut every segment where it crosses a seam, at a lattice point on the seam line, so no
   segment crosses a seam.  The helpers' pieces are dropped after (a user's segment lying on a
   seam keeps its own kind).
2. Every seam segment gets a profile within ε (:func:`seam_vertices`), read from a window around
   it, as an unconstrained run's seams (:mod:`.seams`): in each run of cells triangles may cover,
   within ε of its valid cells outside lakes, through its nodes (at the elevations every segment
   meeting there shares, :func:`.raster_tin.node_elevations`, or their lake's) and the graph points
   on it with forced z (hard lines, lake shores), fixed; the graph's free points on it take the
   profile's z there.  Each edge between its cell vertices that holds valid cells next to a void is
   given to a tile, with a support cell.  Both tiles beside a seam get the same cells and points.
3. Every tile (:func:`conform_tile`, on a worker) reads its window, rules its cells from its part
   of the graph (:meth:`..constraints.lines.ConstraintLines.ruled_cells`), is refined from its
   seams' cell vertices as a tile of an unconstrained run is (:mod:`.tile`), its support triangles
   pinned, against the DEM with lakes at their z and the sides at the seams' cell profiles, then
   made to honour its part of the graph (:func:`tile_lines`) by
   :func:`..constraints.conform.conform_tin`, which inserts the seam points on the tile's hull edges
   and cuts segments where they leave its TIN over voids.  The side cells are not counted there
   (they are the seams'), so it inserts nothing else on a side.  The independent evaluator then
   measures the tile's TIN at its counted cells, its sides included (but the cells its conforming
   stage set aside, as a whole run's does).
4. The tiles' parts stream to the sinks as they come (:class:`_JoinedTin`), with global vertex ids,
   a vertex on a seam once, by lattice point; a vertex given two elevations is an InternalError.
   At the end a tile edge on a seam holding another tile's vertex, a seam edge of more than two
   triangles, or a counted seam cell that neither tile covers is an InternalError too.  Triangles
   carry the edges on the constraints as a whole run's do (:data:`.sinks.CONSTRAINED_FIELD`).

Memory: the main process holds the graph's vector part and the seams' vertices; a worker one
tile's window and its part of the graph.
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
    constraint_lines,
)
from ..errors import InputError, InternalError, check_cancelled
from ..patches.cdt import delaunay
from ..sampling import CONSTRAINED_BYTES_PER_CELL, DemGrid, cell_centres
from ..slope import slope_aspect
from ..tin.domain import coverable_cells, covers_valid_cells_only, filled_elevations
from ..tin.evaluate import evaluate_tin, tin_at_cells
from ..tin.grid_tin import Tin
from .raster_tin import (
    SEAM_PROGRESS,
    RasterTin,
    _layout,
    node_elevations,
    note_side_coverage,
    seam_cell_coverage,
    tile_workers,
)
from .seams import profile_tolerance, run_profiles, seam_edges
from .sinks import TinBlock
from .tile import TileTask, _refine, read_window, side_coverage

# Feature ids of the helper lines along the seams: below any layer's.
SEAM_FEATURE = -(1 << 40)
HELPER_IDS = 1 << 30


def constrained_raster_to_tin(
    source, options, constraints, *, sinks=(), geographic=False, progress=None, is_cancelled=None, log=None
):
    """A tiled run of ``source`` honouring ``constraints`` (see the module docstring), on local
    worker processes or on the Dask scheduler ``options.scheduler``, its TIN streamed to ``sinks``
    (entered here) tile by tile.

    Parameters
    ----------
    source : RasterSource or DemGrid
        The DEM, read by windows (:class:`.source.RasterSource`; a :class:`..sampling.DemGrid` in
        memory is given whole to every worker).
    options : SimplifyOptions
        Options a tiled run can make (:func:`..dem_options.check_tiled`).
    constraints : Constraints
        In the grid's coordinates (:mod:`..constraints.lines`).
    sinks, geographic, progress, is_cancelled, log
        As for :func:`.raster_tin.raster_to_tin`.

    Returns
    -------
    (RasterTin, ConstraintLines)
        The run's counts, and the vector part of the graph the TIN honours, split at the seams.

    Raises
    ------
    InputError
        For bad constraints (:func:`..constraints.lines.constraint_lines`, and as
        :func:`..constraints.conform.conform_tin`), a hard line or lake whose z is farther than ε
        from the DEM at a seam cell, and as :func:`.raster_tin.raster_to_tin`.
    InternalError
        If a tile's independent check or a check of the seams fails (a bug).
    """
    layout, n_workers = _layout(
        source.shape,
        options.memory_limit,
        options.tile_size,
        options.workers,
        bool(options.scheduler),
        CONSTRAINED_BYTES_PER_CELL,
    )
    source.check_readable()
    lines = seam_split_lines(constraints, source, options.tolerance, layout)
    with tile_workers(
        source.shape,
        layout,
        n_workers,
        options,
        options.scheduler or None,
        None,
        is_cancelled,
        log,
        " with constraints",
    ) as (pool, cancelled):
        run = _ConstrainedRun(source, layout, lines, options, geographic, progress, cancelled)
        with ExitStack() as stack:
            return run.run(pool, [stack.enter_context(sink) for sink in sinks]), lines


class _ConstrainedRun:
    """The state of one tiled run with constraints (see the module docstring)."""

    def __init__(self, source, layout, lines, options, geographic, progress, is_cancelled):
        self.source, self.layout, self.lines, self.options = source, layout, lines, options
        self.geographic, self.progress, self.is_cancelled = geographic, progress, is_cancelled

    def _report(self, percent):
        if self.progress is not None:
            self.progress(min(percent, 100.0))

    def run(self, pool, sinks):
        layout, options = self.layout, self.options
        node_z = node_elevations(self.source, layout.nodes(), self.is_cancelled)
        tiles = layout.tiles()
        tile_shape = {tile.index: tile.shape for tile in tiles}
        segments = layout.segments()
        seams = []
        for done, segment in enumerate(segments, start=1):
            check_cancelled(self.is_cancelled)
            inner = tuple(
                index is not None and tile_shape[index][segment.axis] >= 3 for index in (segment.before, segment.after)
            )
            seams.append(seam_vertices(segment, self.source, self.lines, node_z, inner, options))
            self._report(SEAM_PROGRESS * done / len(segments))
        by_tile = {}
        for k, segment in enumerate(segments):
            for side, index in ((-1, segment.before), (1, segment.after)):
                if index is not None:
                    by_tile.setdefault(index, []).append((k, side))
        tasks = [
            _task(tile, self.source, self.lines, seams, by_tile[tile.index], options, self.geographic) for tile in tiles
        ]
        cells = np.array([tile.shape[0] * tile.shape[1] for tile in tiles], dtype=np.float64)
        share = (100.0 - SEAM_PROGRESS) * cells / cells.sum()
        partial = np.zeros(len(tiles))

        def tile_progress(index, percent):
            partial[index] = share[index] * percent / 100.0
            self._report(SEAM_PROGRESS + partial.sum())

        joined = _JoinedTin(layout, self.source.geotransform)
        covered = [np.zeros(segment.length, dtype=bool) for segment in segments]
        n_inner_counted = n_inner_valid = 0
        max_error = 0.0
        for index, part in pool.map(
            conform_tile, tasks, [tile.name for tile in tiles], self.is_cancelled, tile_progress
        ):
            block = joined.block(part)
            for sink in sinks:
                sink.add(block)
            tile = tiles[index]
            note_side_coverage(covered, segments, by_tile[tile.index], tile, part.side_covered)
            n_inner_counted += part.n_inner_counted
            n_inner_valid += part.n_inner_valid
            max_error = max(max_error, part.max_error)
            partial[index] = share[index]
            self._report(SEAM_PROGRESS + partial.sum())
        check_cancelled(self.is_cancelled)
        joined.check_seams()
        if covers_valid_cells_only(options.nodata_mode, options.outline_tolerance):
            lone = joined.lone_vertices(segments, seams)
            if lone is not None:
                for sink in sinks:
                    sink.add(lone)
            for k, seam in enumerate(seams):
                covered[k][seam.positions] = True
        n_uncovered, n_seam_counted, worst = seam_cell_coverage(segments, [seam.counted for seam in seams], covered)
        if n_uncovered:
            raise InternalError(
                f"internal error: {n_uncovered} counted cells on the seams are outside the TIN ({worst}); please "
                "report this with the DEM and constraints"
            )
        # The seams' valid cells, each once: those of the counting that covers every one.
        valid = [seam.valid for seam in seams]
        if n_inner_valid + seam_cell_coverage(segments, valid, valid)[1] == 0:
            raise InputError(
                "the raster has no valid cell: every cell is nodata or NaN; check the band and its nodata value"
            )
        return RasterTin(
            n_vertices=joined.n_vertices,
            n_triangles=joined.n_triangles,
            max_error=float(max_error),
            tolerance=options.tolerance,
            within_tolerance=True,
            n_samples=int(n_inner_counted + n_seam_counted),
            n_uncovered=0,
            layout=layout,
            workers=pool.count,
            n_seam_vertices=joined.n_seam_vertices,
            n_supports=int(sum(len(task.tile_task.edges) for task in tasks)),
            method=options.method,
            nodata_mode=options.nodata_mode,
        )


def seam_split_lines(constraints, dem, tolerance, layout):
    """The whole raster's :class:`..constraints.lines.ConstraintLines` over ``dem`` (read in
    windows) with every segment split where it crosses an inner seam of ``layout`` (see the module
    docstring, step 1)."""
    rows, cols = dem.shape
    inner_cols, inner_rows = layout.col_cuts[1:-1], layout.row_cuts[1:-1]
    helpers = tuple(
        Breakline(SEAM_FEATURE + k, np.array([c, c], float), np.array([0.0, rows - 1.0]), None, False)
        for k, c in enumerate(inner_cols)
    ) + tuple(
        Breakline(SEAM_FEATURE + len(inner_cols) + k, np.array([0.0, cols - 1.0]), np.array([r, r], float), None, False)
        for k, r in enumerate(inner_rows)
    )
    lines = constraint_lines(replace(constraints, breaklines=tuple(constraints.breaklines) + helpers), dem, tolerance)
    # Helpers come after the user's lines, before the lakes and the boundary: a piece of a lake
    # shore or the boundary lying on a seam merges into the helper's piece there and carries its
    # feature id, with its own kind or-ed into the helper's SOFT.
    helper = _is_helper(lines.feature) & (lines.kind == SOFT)
    merged = _is_helper(lines.feature) & ~helper
    kind = lines.kind.copy()
    kind[merged] &= ~np.uint8(SOFT)
    feature = _ring_features(lines, merged, kind, constraints)
    keep = ~helper
    return replace(
        lines,
        segments=lines.segments[keep],
        kind=kind[keep].astype(np.uint8),
        feature=feature[keep],
        z_from_dem=lines.z_from_dem[keep],
    )


def _ring_features(lines, merged, kind, constraints):
    """``lines.feature`` with the ``merged`` pieces (a lake shore's or the boundary's, merged into
    a seam helper's) given the feature id of their ring: that of a piece of the same kind joined
    to them through the ring's points, else the first flat area's or boundary part's."""
    feature = lines.feature.copy()
    for flag, polygons in ((BOUNDARY, constraints.boundary), (FLAT, constraints.flat_areas)):
        chosen = merged & ((kind & flag) != 0)
        if not chosen.any():
            continue
        ring = np.flatnonzero((kind & flag) != 0)
        a, b = lines.segments[ring, 0], lines.segments[ring, 1]
        n = len(lines.u)
        _, component = connected_components(coo_matrix((np.ones(len(ring)), (a, b)), shape=(n, n)), directed=False)
        named = {}
        for k in ring[~merged[ring]]:
            named.setdefault(component[lines.segments[k, 0]], int(lines.feature[k]))
        for k in np.flatnonzero(chosen):
            feature[k] = named.get(component[lines.segments[k, 0]], polygons[0].feature_id)
    return feature


def _is_helper(feature):
    """Which feature ids are seam helpers' (:func:`seam_split_lines`)."""
    return (feature >= SEAM_FEATURE) & (feature < SEAM_FEATURE + HELPER_IDS)


@dataclass(frozen=True)
class ConstrainedSeam:
    """The profile of one seam segment (:func:`seam_vertices`).

    Attributes
    ----------
    cells : dict
        Its cell vertices, ``{(row, col): z}``.
    points : dict
        The z of the graph points on it, ``{(u, v): z}`` (lattice).
    edges : list
        The edges between its cell vertices that a tile must hold a triangle on,
        ``[(cell, cell, side, support)]`` (as :func:`.seams.seam_edges`: side -1 the tile before,
        +1 the tile after).
    positions : ndarray of int64
        The cell vertices' positions along the segment.
    valid, counted : ndarray of bool
        Along the segment: its valid cells, and those whose error counts
        (:attr:`..constraints.lines.ConstraintGraph.counted`).
    sample_z : ndarray of float64
        Along the segment: the DEM, NaN at nodata.
    """

    cells: dict
    points: dict
    edges: list
    positions: np.ndarray
    valid: np.ndarray
    counted: np.ndarray
    sample_z: np.ndarray


def seam_vertices(segment, source, lines, node_z, inner, options):
    """The :class:`ConstrainedSeam` of ``segment`` (step 2 of the module docstring), read from
    ``source`` in a window around it; ``lines`` is the graph's vector part, ``node_z`` the nodes'
    elevations (:func:`.raster_tin.node_elevations`), ``inner`` whether the tile before and the
    tile after have an inner line next to the seam.

    In each run of coverable cells the profile keeps within :func:`.seams.profile_tolerance` of its
    valid cells outside lakes and goes through its ends (lake cells at their lake's z, nodata
    cells near their nearest valid cell's in the window), its nodes and the graph points on it with
    forced z (hard lines, lake shores), fixed.  Its coverable cells at graph points, and (but in
    ``fill`` mode) next to a cell of an inner line that triangles may not cover, are vertices too.

    Raises
    ------
    InputError
        If a forced z (a hard line's or a lake's) at a counted cell centre of the seam is farther
        than ε from the DEM there, as the conforming stage refuses it in a whole run, or the
        window cannot be read.
    """
    tolerance, nodata_mode = options.tolerance, options.nodata_mode
    k = max(int(options.outline_tolerance), 0) if nodata_mode == "outline" else 0
    halo = k + 1
    if segment.axis == 0:
        window = ((segment.line - halo, segment.line + halo), (segment.start - k, segment.stop + k))
    else:
        window = ((segment.start - k, segment.stop + k), (segment.line - halo, segment.line + halo))
    z, valid = source.read(*window)
    top, left = max(window[0][0], 0), max(window[1][0], 0)
    coverable = coverable_cells(valid, nodata_mode, options.outline_tolerance)
    largest = float(np.abs(z[valid]).max(initial=0.0))
    filled = filled_elevations(z, valid) if valid.any() else np.zeros(z.shape)
    along_u = segment.axis == 0
    if not along_u:  # work along rows
        z, valid, coverable, filled = z.T, valid.T, coverable.T, filled.T
        top, left = left, top
    line = segment.line - top
    span = slice(segment.start - left, segment.stop - left + 1)
    line_z, line_valid, line_filled = z[line, span], valid[line, span], filled[line, span]
    cells_r, cells_c = segment.cells(np.arange(segment.length))
    first = (segment.line, segment.start) if along_u else (segment.start, segment.line)
    counted, lake = lines.ruled_cells(line_valid[None, :] if along_u else line_valid[:, None], *first)
    counted, lake = counted.ravel(), lake.ravel()
    in_lake = lake >= 0
    on = (lines.v == LATTICE * segment.line) if along_u else (lines.u == LATTICE * segment.line)
    along = (lines.u if along_u else lines.v)[on] / LATTICE - segment.start
    ok = (along >= 0) & (along <= segment.length - 1)
    points = np.flatnonzero(on)[ok]
    along = along[ok]
    point_z = lines.z[points]
    forced = ~np.isnan(point_z)
    at_cell = forced & (along == np.rint(along))
    cell = np.rint(along[at_cell]).astype(np.int64)
    off = counted[cell] & (np.abs(point_z[at_cell] - line_z[cell]) > tolerance)
    if off.any():
        point = points[np.flatnonzero(at_cell)[np.flatnonzero(off)[0]]]
        # Only a hard line forces z at a counted cell (a lake's cells are not counted): the soft
        # lines through the point are not named.
        at = (lines.segments == point).any(axis=1) & ((lines.kind & HARD) != 0)
        users = lines.feature[at][~_is_helper(lines.feature[at])]
        who = f"feature {int(users.min())}" if len(users) else "a flat area"
        row, col = int(lines.v[point]) // LATTICE, int(lines.u[point]) // LATTICE
        raise InputError(
            f"{who}: its z {lines.z[point]:g} is farther than ε = {tolerance:g} from the DEM "
            f"({line_z[cell[np.flatnonzero(off)[0]]]:g}) at row {row}, column {col}, on a tile seam: correct the "
            "line's Z, or leave it without Z to take the DEM's"
        )
    lake_z = lines.flat_z[np.maximum(lake, 0)] if len(lines.flat_z) else np.zeros(segment.length)
    centre = np.where(in_lake, lake_z, np.where(line_valid, line_z, line_filled))
    margin = np.where(in_lake, 0.0, profile_tolerance(tolerance, largest) - 1e-9 * tolerance)
    ends = [_cell_of(segment, 0), _cell_of(segment, segment.length - 1)]
    ends_z = [
        float(lake_z[0]) if in_lake[0] else node_z[ends[0]],
        float(lake_z[-1]) if in_lake[-1] else node_z[ends[1]],
    ]
    for end, position in ((0, 0.0), (1, segment.length - 1.0)):
        at_node = forced & (along == position)
        if at_node.any():
            ends_z[end] = float(point_z[at_node][0])
    line_coverable = coverable[line, span]
    lo, hi = centre - margin, centre + margin
    sampled = _forced_along(segment, lines, line_z, line_valid)
    held = ~np.isnan(sampled)
    far = held & counted & (np.abs(sampled - line_z) > tolerance)
    if far.any():
        at = int(np.flatnonzero(far)[0])
        row, col = int(cells_r[at]), int(cells_c[at])
        raise InputError(
            f"a hard line along a tile seam has z {sampled[at]:g} at row {row}, column {col}, farther than "
            f"ε = {tolerance:g} from the DEM ({line_z[at]:g}): correct the line's Z, or leave it without Z to take "
            "the DEM's"
        )
    # Where a line forces z at a cell the profile's interval takes it in: nothing is measured
    # there but at counted cells, where it is within ε (rounding kept inside the interval).
    sampled[held & counted] = np.clip(sampled[held & counted], lo[held & counted], hi[held & counted])
    lo[held], hi[held] = np.minimum(lo[held], sampled[held]), np.maximum(hi[held], sampled[held])
    px, vertex_z = run_profiles(
        lo, hi, line_valid & ~in_lake, line_coverable, ends_z, along[forced], point_z[forced], sampled=sampled
    )
    is_cell = px == np.rint(px)
    sides = [coverable[line + offset, span] if inner[index] else None for index, offset in ((0, -1), (1, 1))]
    positions, cell_z = px[is_cell].astype(np.int64), vertex_z[is_cell]
    # Graph points at cell centres are cell vertices, so that both tiles have them (a line may
    # end on the seam from one side only).
    wanted = np.zeros(segment.length, dtype=bool)
    wanted[np.rint(along[along == np.rint(along)]).astype(np.int64)] = True
    if nodata_mode != "fill":
        # The coverable cells next to a cell of an inner line that triangles may not cover are
        # vertices too: the tiles' triangles between the seam and a void then stay small, and
        # where they leave a gap beside the seam it is a cell wide at most.
        blocked = np.zeros(segment.length, dtype=bool)
        for side in sides:
            if side is not None:
                blocked |= ~side
        wanted |= ndimage.binary_dilation(blocked, structure=np.ones(3, bool))
    extra = np.setdiff1d(np.flatnonzero(wanted & line_coverable), positions)
    if len(extra):
        positions = np.concatenate([positions, extra])
        cell_z = np.concatenate([cell_z, np.interp(extra, px, vertex_z)])
        order = np.argsort(positions)
        positions, cell_z = positions[order], cell_z[order]
    positions, cell_z, edge_side, support, _ = seam_edges(
        positions, cell_z, line_coverable, line_valid, sides, nodata_mode, profile=(px, vertex_z)
    )
    rows, cols = segment.cells(positions)
    edges = []
    for e in np.flatnonzero(edge_side):
        s_rows, s_cols = segment.cells(support[e : e + 1])
        s_row, s_col = int(s_rows[0]), int(s_cols[0])
        if along_u:
            s_row += int(edge_side[e])
        else:
            s_col += int(edge_side[e])
        edges.append(
            ((int(rows[e]), int(cols[e])), (int(rows[e + 1]), int(cols[e + 1])), int(edge_side[e]), (s_row, s_col))
        )
    lattice = np.rint(LATTICE * (segment.start + along)).astype(np.int64)
    keys = (
        zip(lattice.tolist(), [LATTICE * segment.line] * len(lattice))
        if along_u
        else zip([LATTICE * segment.line] * len(lattice), lattice.tolist())
    )
    on_profile = np.where(forced, point_z, np.interp(along, px, vertex_z))
    return ConstrainedSeam(
        cells=dict(zip(zip(rows.tolist(), cols.tolist()), cell_z.tolist())),
        points=dict(zip(keys, on_profile.tolist())),
        edges=edges,
        positions=positions,
        valid=line_valid.copy(),
        counted=counted,
        sample_z=np.where(line_valid, line_z, np.nan),
    )


def _cell_of(segment, position):
    rows, cols = segment.cells(np.array([position]))
    return int(rows[0]), int(cols[0])


def _forced_along(segment, lines, line_z, line_valid):
    """The z that the hard lines and lake shores lying along ``segment`` force at its cells (as
    the conforming stage sets it at the vertices on them: the DEM's value on a hard line without Z,
    NaN at nodata, else the linear one between the segment's ends), NaN elsewhere; ``line_z`` and
    ``line_valid`` are the DEM along it."""
    forced = np.full(segment.length, np.nan)
    line = LATTICE * segment.line
    across, along = (lines.v, lines.u) if segment.axis == 0 else (lines.u, lines.v)
    a, b = lines.segments[:, 0], lines.segments[:, 1]
    lying = (across[a] == line) & (across[b] == line) & ((lines.kind & (HARD | FLAT)) != 0)
    for k in np.flatnonzero(lying):
        lo, hi = sorted((int(along[a[k]]), int(along[b[k]])))
        cells = np.arange(-(-lo // LATTICE), hi // LATTICE + 1)
        cells = cells[(cells >= segment.start) & (cells <= segment.stop)]
        t = (LATTICE * cells - along[a[k]]) / (along[b[k]] - along[a[k]])
        z = lines.z[a[k]] + t * (lines.z[b[k]] - lines.z[a[k]])
        if lines.z_from_dem[k] and not lines.kind[k] & FLAT:
            # The DEM's bilinear value at a cell centre is the cell's (NaN at nodata).
            position = cells - segment.start
            z = np.where(line_valid[position], line_z[position], np.nan)
        forced[cells - segment.start] = z
    return forced


def tile_lines(lines, tile, seam_points, side_cells):
    """``lines`` restricted to ``tile`` (step 3 of the module docstring), in global lattice
    coordinates: its segments with both ends in the tile's closed rectangle (no segment crosses a
    seam, so that is exact) and every ring segment, and its free points on the sides at the seams'
    z ``seam_points``.

    A graph point on a side that no segment of the tile ends at (a line ending on the seam from
    the other side) gets a soft helper segment along the side to the point or cell vertex
    ``side_cells`` before it, so that the tile has it as a vertex wherever it holds the seam
    there, as the other tile has."""
    (r0, r1), (c0, c1) = tile.rows, tile.cols
    inside = (lines.u >= LATTICE * c0) & (lines.u <= LATTICE * c1) & (lines.v >= LATTICE * r0)
    inside &= lines.v <= LATTICE * r1
    # Every lake shore and boundary segment, those of other tiles too (the conforming stage cuts
    # them away, outside the tile's TIN): the parity that tells the inside of a ring from its
    # outside needs the closed rings.
    mine = inside[lines.segments].all(axis=1) | ((lines.kind & (FLAT | BOUNDARY)) != 0)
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


def _task(tile, source, lines, seams, parts, options, geographic):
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
    z, valid, coverable, filled = read_window(
        tile_task.source, tile, tile_task.nodata_mode, tile_task.outline_tolerance
    )
    if filled is None:
        filled = np.full(tile.shape, float(np.mean(tile_task.boundary_z)) if len(tile_task.boundary_z) else 0.0)
    counted, flat_cells = task.lines.ruled_cells(valid, r0, c0)
    lines = task.lines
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
    graph = ConstraintGraph(
        u=lines.u - LATTICE * c0,
        v=lines.v - LATTICE * r0,
        z=lines.z,
        segments=lines.segments,
        kind=lines.kind,
        feature=lines.feature,
        z_from_dem=lines.z_from_dem,
        counted=side_free,
        flat_cells=flat_cells,
        flat_z=lines.flat_z,
    )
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
    out = conform_tin(
        samples,
        _unrefined_tin(grid, refinement, tile_task),
        graph,
        tile_task.tolerance,
        coverable,
        is_cancelled=is_cancelled,
    )
    return _checked_part(task, grid, coverable, counted, out, is_cancelled)


def _window_geotransform(geotransform, first_row, first_col):
    x0, dx, _, y0, _, dy = geotransform
    return (x0 + first_col * dx, dx, 0.0, y0 + first_row * dy, 0.0, dy)


def _unrefined_tin(grid, refinement, tile_task):
    """The tile's refinement as a :class:`..tin.grid_tin.Tin` for the conforming stage (only its
    vertices, triangles and samples matter there).

    Side vertices of no triangle (a one-cell strip of valid cells along a seam, where triangles
    cover valid cells only) are left out: the seams keep them (:meth:`_JoinedTin.lone_vertices`),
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
    check at its ``counted`` cells (its sides included) but those its conforming stage set aside,
    as a whole run's does: the cells its triangles leave uncovered (no vertex either), and those
    in or on a lake's triangles."""
    tile_task, tile = task.tile_task, task.tile_task.tile
    (r0, _), (c0, _) = tile.rows, tile.cols
    cols, rows, vertex_z = out.vertex_cols_exact, out.vertex_rows_exact, out.vertices[:, 2]
    u, v = np.rint(cols * LATTICE).astype(np.int64), np.rint(rows * LATTICE).astype(np.int64)
    covered = np.zeros(grid.shape, dtype=bool)
    in_lake = np.zeros(grid.shape, dtype=bool)
    at_cell = (u % LATTICE == 0) & (v % LATTICE == 0)
    is_vertex = np.zeros(grid.shape, dtype=bool)
    is_vertex[v[at_cell] // LATTICE, u[at_cell] // LATTICE] = True
    covered |= is_vertex
    for triangle, cell, _ in tin_at_cells(cols, rows, vertex_z, out.triangles, grid.shape):
        covered.ravel()[cell] = True
        in_lake.ravel()[cell[out.triangle_flat[triangle] >= 0]] = True
    border = np.zeros(grid.shape, dtype=bool)
    border[[0, -1], :] = border[:, [0, -1]] = True
    aside = counted & ~border & (in_lake | ~covered)
    measured = counted & ~aside
    evaluation = evaluate_tin(grid.z, measured, cols, rows, vertex_z, out.triangles, is_cancelled, coverable)
    holes = covers_valid_cells_only(tile_task.nodata_mode, tile_task.outline_tolerance)
    sides = side_coverage(grid.shape, rows, cols, vertex_z, out.triangles)
    on_sides = np.zeros(grid.shape, dtype=bool)
    on_sides[0, :] |= sides[0]
    on_sides[-1, :] |= sides[1]
    on_sides[:, 0] |= sides[2]
    on_sides[:, -1] |= sides[3]
    lone = border & measured & ~on_sides
    uncovered = evaluation.n_uncovered if holes else evaluation.n_outside_triangles
    n_inner_uncovered = int(uncovered - np.count_nonzero(lone & ~is_vertex if holes else lone))
    if evaluation.max_error > tile_task.tolerance or n_inner_uncovered or evaluation.n_not_coverable:
        raise InternalError(
            f"internal error: {tile.name}: the independent check of the constrained tile measured "
            f"{evaluation.max_error:g} > ε = {tile_task.tolerance:g} ({n_inner_uncovered} inner counted samples "
            f"uncovered, {evaluation.n_not_coverable} nodata cells inside against nodata mode "
            f"{tile_task.nodata_mode}); please report this with the DEM and constraints"
        )
    gt = tile_task.source.geotransform
    x, y = cell_centres(gt, rows + r0, cols + c0)
    xyz = np.column_stack([x, y, vertex_z])
    triangles, constrained = _counter_clockwise(
        xyz,
        out.triangles,
        _unmark_helpers(out.triangles, out.triangle_constrained, u + LATTICE * c0, v + LATTICE * r0, task.lines),
    )
    slope, aspect = slope_aspect(xyz, triangles, geographic=tile_task.geographic)
    vertex_row = np.clip(np.rint(rows), 0, grid.shape[0] - 1).astype(np.int64)
    vertex_col = np.clip(np.rint(cols), 0, grid.shape[1] - 1).astype(np.int64)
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
        np.zeros((0, 2), np.int64),
    )


def _counter_clockwise(xyz, triangles, constrained):
    """``triangles`` counter-clockwise in world x, y, and their ``constrained`` edge bits with them."""
    x, y = xyz[:, 0][triangles], xyz[:, 1][triangles]
    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    flipped = area < 0
    # Reversed corners (c, b, a): edges c->b, b->a, a->c are old edges 1, 0 and 2.
    swapped = ((constrained >> 1) & 1) | ((constrained & 1) << 1) | (constrained & 4)
    return np.where(flipped[:, None], triangles[:, ::-1], triangles), np.where(flipped, swapped, constrained)


class _JoinedTin:
    """The tiles' parts joined as they come (step 4 of the module docstring): global vertex ids,
    a vertex on a seam line (the raster's border included) once, with the elevation the first
    tile gave it; and the seams' vertices and edges for :meth:`check_seams`."""

    def __init__(self, layout, geotransform):
        self.layout, self.geotransform = layout, geotransform
        self.col_lines = LATTICE * np.asarray(layout.col_cuts, dtype=np.int64)
        self.row_lines = LATTICE * np.asarray(layout.row_cuts, dtype=np.int64)
        self.shared = {}  # (u, v) -> (global id, z)
        self.n_vertices = self.n_triangles = self.n_seam_vertices = 0
        self.seam_edges = []

    def block(self, part):
        """The :class:`.sinks.TinBlock` of a tile's part: ids for the seam vertices it is the first
        to give and for its own vertices; InternalError if it gives a seam vertex another
        elevation than a tile before it."""
        on_seam = np.isin(part.u, self.col_lines) | np.isin(part.v, self.row_lines)
        ids = np.full(len(part.u), -1, dtype=np.int64)
        keys = list(zip(part.u[on_seam].tolist(), part.v[on_seam].tolist()))
        for k, key in zip(np.flatnonzero(on_seam), keys):
            known = self.shared.get(key)
            if known is None:
                continue
            if known[1] != part.z[k]:
                raise InternalError(
                    f"internal error: two tiles gave the seam vertex at row {key[1] / LATTICE:g}, column "
                    f"{key[0] / LATTICE:g} different elevations; please report this with the DEM and constraints"
                )
            ids[k] = known[0]
        new = ids < 0
        first = self.n_vertices
        ids[new] = first + np.arange(np.count_nonzero(new))
        self.n_vertices = first + int(np.count_nonzero(new))
        for k, key in zip(np.flatnonzero(on_seam), keys):
            self.shared.setdefault(key, (int(ids[k]), float(part.z[k])))
        self.n_seam_vertices += int(np.count_nonzero(on_seam & new))
        edges = part.side_edges
        self.seam_edges.append(
            np.column_stack([part.u[edges[:, 0]], part.v[edges[:, 0]], part.u[edges[:, 1]], part.v[edges[:, 1]]])
        )
        x, y = cell_centres(self.geotransform, part.v / LATTICE, part.u / LATTICE)
        xyz = np.column_stack([x, y, part.z])
        triangle_id = self.n_triangles + np.arange(len(part.triangles), dtype=np.int64)
        self.n_triangles += len(part.triangles)
        return TinBlock(
            vertex_id=ids[new],
            xyz=xyz[new],
            sample_z=part.sample_z[new],
            row=part.row[new],
            col=part.col[new],
            triangle_id=triangle_id,
            triangles=ids[part.triangles],
            corners=xyz[part.triangles],
            max_error=part.triangle_max_error,
            n_samples=part.triangle_n_samples,
            slope_deg=part.slope_deg,
            aspect_deg=part.aspect_deg,
            over_void=part.over_void,
            constraint=part.constrained,
        )

    def lone_vertices(self, segments, seams):
        """A block of the seams' cell vertices at counted cells that no tile gave (valid cells no
        triangle may reach where triangles cover valid cells only: a one-cell strip along a seam),
        as vertices of no triangle; None when there are none."""
        cells = {}
        for segment, seam in zip(segments, seams):
            for (row, col), z in seam.cells.items():
                position = (col if segment.axis == 0 else row) - segment.start
                if seam.counted[position] and (LATTICE * col, LATTICE * row) not in self.shared:
                    cells.setdefault((row, col), (z, seam.sample_z[position]))
        if not cells:
            return None
        rows, cols = (np.array(values, dtype=np.int64) for values in zip(*cells))
        z, sample_z = (np.array(values, dtype=np.float64) for values in zip(*cells.values()))
        ids = self.n_vertices + np.arange(len(rows), dtype=np.int64)
        self.n_vertices += len(rows)
        self.n_seam_vertices += len(rows)
        for row, col, k in zip(rows.tolist(), cols.tolist(), ids.tolist()):
            self.shared[(LATTICE * col, LATTICE * row)] = (k, None)
        x, y = cell_centres(self.geotransform, rows, cols)
        empty = np.zeros(0)
        return TinBlock(
            vertex_id=ids,
            xyz=np.column_stack([x, y, z]),
            sample_z=sample_z,
            row=rows,
            col=cols,
            triangle_id=np.zeros(0, np.int64),
            triangles=np.zeros((0, 3), np.int64),
            corners=np.zeros((0, 3, 3)),
            max_error=empty,
            n_samples=np.zeros(0, np.int64),
            slope_deg=empty,
            aspect_deg=empty,
            over_void=np.zeros(0, bool),
            constraint=np.zeros(0, np.int64),
        )

    def check_seams(self):
        """InternalError unless the tiles meet edge to edge on the seams (:func:`check_seams`)."""
        points = np.array(list(self.shared), dtype=np.int64).reshape(-1, 2)
        edges = np.concatenate(self.seam_edges) if self.seam_edges else np.zeros((0, 4), np.int64)
        check_seams(points, edges, self.layout)


def check_seams(points, edges, layout):
    """InternalError unless the tiles' triangles meet edge to edge on the seams of ``layout``: no
    edge lying on a seam line (``edges``, ``(u0, v0, u1, v1)`` in lattice units, one row per
    triangle side) holds a vertex strictly inside it (``points``, ``(u, v)``: every vertex on a
    seam line), and no such edge is had by more than two triangles."""
    ends = np.sort(edges.reshape(-1, 2, 2) @ np.array([1, 1 << 32]), axis=1) if len(edges) else np.zeros((0, 2))
    _, count = np.unique(ends, axis=0, return_counts=True)
    if np.any(count > 2):
        raise InternalError("internal error: the tiles' triangles overlap on a seam; please report this with the DEM")
    for cuts, axis, name in ((layout.col_cuts, 0, "column"), (layout.row_cuts, 1, "row")):
        for line in cuts:
            at = LATTICE * line
            positions = np.sort(points[points[:, axis] == at, 1 - axis])
            on = (edges[:, axis] == at) & (edges[:, 2 + axis] == at)
            start = np.minimum(edges[on, 1 - axis], edges[on, 3 - axis])
            stop = np.maximum(edges[on, 1 - axis], edges[on, 3 - axis])
            between = np.searchsorted(positions, stop, "left") - np.searchsorted(positions, start, "right")
            if np.any(between > 0):
                raise InternalError(
                    f"internal error: a T-junction on the seam at {name} {line}; please report this with the DEM and "
                    "constraints"
                )


def _unmark_helpers(triangles, constrained, u, v, lines):
    """The constrained-edge bits ``constrained`` of ``triangles`` (vertices at lattice ``u, v``)
    with those cleared whose edge lies on a side helper segment of ``lines`` (:func:`tile_lines`):
    no constraint of the user's."""
    bits = constrained.astype(np.int64)
    helpers = lines.segments[_is_helper(lines.feature)]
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
