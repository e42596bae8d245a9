"""Tiled runs with constraints (breaklines, flat areas, a boundary): :func:`constrained_raster_to_tin`.

For a raster of any size, read window by window as an unconstrained tiled run reads it
(:mod:`.raster_tin`: tiles sized from the memory limit unless a tile size is given, on local
worker processes or a Dask cluster), in every nodata mode.  The steps, and why the TIN conforms:

1. One constraint graph for the whole raster, its vector part only (:func:`.constrained_seams.seam_split_lines`, a
   :class:`..constraints.lines.ConstraintLines` built reading the DEM in windows): built per tile
   window, snap rounding would put the points where a line crosses a seam at different places on
   the two sides.  A soft helper line along every inner seam makes the graph's splitting and snap
   rounding cut every segment where it crosses a seam, at a lattice point on the seam line, so no
   segment crosses a seam.  The helpers' pieces are dropped after (a user's segment lying on a
   seam keeps its own kind).
2. Every seam segment gets a profile within ε (:func:`.constrained_seams.seam_vertices`), read from a window around
   it, as an unconstrained run's seams (:mod:`.seams`): in each run of cells triangles may cover,
   within ε of its valid cells outside lakes, through its nodes (at the elevations every segment
   meeting there shares, :func:`.raster_tin.node_elevations`, or their lake's) and the graph points
   on it with forced z (hard lines, lake shores), fixed; the graph's free points on it take the
   profile's z there.  Each edge between its cell vertices that holds valid cells next to a void is
   given to a tile, with a support cell.  Both tiles beside a seam get the same cells and points.
3. Every tile (:func:`.constrained_tile.conform_tile`, on a worker) reads its window, rules its cells from its part
   of the graph (:meth:`..constraints.lines.ConstraintLines.ruled_cells`), is refined from its
   seams' cell vertices as a tile of an unconstrained run is (:mod:`.tile`), its support triangles
   pinned, against the DEM with lakes at their z and the sides at the seams' cell profiles, then
   made to honour its part of the graph (:func:`.constrained_tile.tile_lines`) by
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

import numpy as np

from ..constraints.lines import LATTICE
from ..errors import InputError, InternalError
from ..sampling import CONSTRAINED_BYTES_PER_CELL, cell_centres
from ..tin.domain import covers_valid_cells_only
from .constrained_seams import ConstrainedSeamTask, constrained_seam, seam_lines, seam_split_lines
from .constrained_tile import conform_task, conform_tile
from .raster_tin import (
    RasterTin,
    TiledRun,
    _cell,
    _layout,
    node_elevations,
    note_side_coverage,
    seam_cell_coverage,
    seam_sides,
    tile_workers,
)
from .sinks import TinBlock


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


class _ConstrainedRun(TiledRun):
    """The state of one tiled run with constraints (see the module docstring)."""

    def __init__(self, source, layout, lines, options, geographic, progress, is_cancelled):
        super().__init__(layout, progress, is_cancelled)
        self.source, self.lines, self.options, self.geographic = source, lines, options, geographic

    def run(self, pool, sinks):
        layout, options = self.layout, self.options
        node_z = node_elevations(self.source, layout.nodes(), self.is_cancelled)
        segments = layout.segments()
        seam_tasks = [
            ConstrainedSeamTask(
                segment,
                self.source,
                seam_lines(self.lines, segment),
                {cell: node_z[cell] for cell in (_cell(segment, 0), _cell(segment, segment.length - 1))},
                self.inner(segment),
                options,
            )
            for segment in segments
        ]
        seams = self.seams(pool, constrained_seam, seam_tasks, segments)
        by_tile = seam_sides(segments)
        tiles = layout.tiles()
        tasks = [
            conform_task(tile, self.source, self.lines, seams, by_tile[tile.index], options, self.geographic)
            for tile in tiles
        ]
        joined = _JoinedTin(layout, self.source.geotransform)
        covered = [np.zeros(segment.length, dtype=bool) for segment in segments]
        n_inner_counted = n_inner_valid = 0
        max_error = 0.0
        for index, part in self.tiles(pool, conform_tile, tasks, tiles):
            block = joined.block(part)
            for sink in sinks:
                sink.add(block)
            tile = tiles[index]
            note_side_coverage(covered, segments, by_tile[tile.index], tile, part.side_covered)
            note_side_coverage(covered, segments, by_tile[tile.index], tile, part.side_set_aside)
            n_inner_counted += part.n_inner_counted
            n_inner_valid += part.n_inner_valid
            max_error = max(max_error, part.max_error)
        joined.check_seams()
        if covers_valid_cells_only(options.nodata_mode, options.outline_tolerance):
            lone = joined.lone_vertices(segments, seams, covered)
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

    def lone_vertices(self, segments, seams, covered):
        """A block of the seams' cell vertices at counted cells that no tile gave nor ``covered``
        (per segment, bool along it: covered or set aside by a tile), as vertices of no triangle
        (valid cells no triangle may reach where triangles cover valid cells only: a one-cell strip
        along a seam); None when there are none."""
        cells = {}
        for segment, seam, cover in zip(segments, seams, covered):
            for (row, col), z in seam.cells.items():
                position = (col if segment.axis == 0 else row) - segment.start
                if seam.counted[position] and not cover[position] and (LATTICE * col, LATTICE * row) not in self.shared:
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
        return TinBlock.of_vertices(ids, np.column_stack([x, y, z]), sample_z, rows, cols, constrained=True)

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
