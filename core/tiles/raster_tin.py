"""A raster of any size to an ε-TIN, tile by tile: :func:`simplify_raster`.

The run, in the order of its steps:

1. the input is checked and the tile layout chosen (:mod:`.layout`, from the memory limit unless
   a tile size is given), the first and last blocks read, the Dask scheduler reached, the run's
   time estimated (:mod:`.estimate`: a run longer than the limit is refused), all before any
   output exists;
2. the *nodes* (where tile cuts cross) get their elevations: the cell's own, else the nearest
   valid cell's (read in this process: a few small windows);
3. every seam segment is simplified once, as a 1.5D profile within ε (:mod:`.seams`), on the
   workers;
4. every tile is refined with its seams' vertices fixed (:mod:`.tile`), on the workers, each
   reading its own window, and checked independently; results stream to the sinks
   (:mod:`.sinks`) as they arrive, with global vertex ids, a seam's vertices once;
5. the seams' cells are counted covered when either tile beside them covers them, and the
   guarantee is checked for the whole raster.

The TIN is conforming: inside a tile the refinement's triangulation is one triangulation; on a
seam both tiles have exactly the seam's vertices and no other (taken cells are never inserted,
hull edges never flipped), so each seam edge is an edge of both tiles' triangulations, and no
vertex lies inside another tile's edge.  The ε bound holds at every valid cell: inner cells by
each tile's refinement, seam cells by the seam's profile, whichever tile's triangle holds them;
both are measured again by the independent evaluator of each tile.
"""

import os
from collections.abc import Callable, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from typing import Any, Optional, Union

import numpy as np

from .. import sampling
from ..dem_options import (
    DEFAULT_METHOD,
    TECHNIQUES,
    SimplifyOptions,
    check_memory_limit,
    check_tile_size,
    check_tiled,
    check_workers,
)
from ..errors import InputError, InternalError, OutputError, check_cancelled
from ..hints import IsCancelled, PathArg, Progress
from ..outputs import OutputSet
from ..sampling import BYTES_PER_CELL, cell_centres
from ..tin.domain import covers_valid_cells_only
from .estimate import DEFAULT_MAX_HOURS, cells_per_second, duration, estimate_work
from .layout import TileLayout, tile_size_for_memory
from .seams import SeamTask, simplify_seam
from .sinks import GeoPackageSink, Mesh2dmSink, TinBlock
from .source import RasterSource
from .tile import TileTask, simplify_tile
from .workers import DaskWorkers, ProcessWorkers, SerialWorkers, terminate_as_cancel

# Memory of one worker process besides its tile (an interpreter with numpy, scipy and GDAL
# loaded: 97 MiB measured), and the share of the available memory a run takes by default.
PROCESS_BYTES = 128 << 20
DEFAULT_MEMORY_SHARE = 0.75
# Nodes on nodata look for the nearest valid cell this many cells around first, then in
# windows four times wider each time, sampled to at most NODE_SAMPLES cells a side.
NODE_RADIUS = 16
NODE_SAMPLES = 257
# Share of the progress bar the seams take.
SEAM_PROGRESS = 5.0


@dataclass(frozen=True)
class RasterTin:
    """What a tiled run made (the TIN itself went to the sinks).

    Attributes
    ----------
    n_vertices, n_triangles : int
    max_error : float
        Largest vertical distance to a valid sample, from the tiles' independent checks.
    tolerance : float
    within_tolerance : bool
    n_samples : int
        Valid cells of the raster.
    n_uncovered : int
        Valid cells left outside the TIN (as :attr:`..tin.grid_tin.Tin.n_uncovered`): 0.
    layout : TileLayout
    workers : int
        Processes (or Dask workers) the tiles ran on.
    n_seam_vertices : int
        Vertices on seams (the raster's border included).
    n_supports : int
        Support triangles pinned so that seam edges next to voids are covered.
    method, nodata_mode : str
    """

    n_vertices: int
    n_triangles: int
    max_error: float
    tolerance: float
    within_tolerance: bool
    n_samples: int
    n_uncovered: int
    layout: TileLayout
    workers: int
    n_seam_vertices: int
    n_supports: int
    method: str
    nodata_mode: str

    @property
    def tile_count(self):
        return self.layout.n_tiles


def plan_tiles(
    shape: tuple[int, int], memory_limit: float = 0, tile_size: int = 0, workers: int = 0, on_dask: bool = False
) -> tuple[TileLayout, int]:
    """The tile layout and the worker count of a tiled run (see :func:`simplify_raster`).

    Raises
    ------
    InputError
        For a negative memory limit or worker count, a tile size below the minimum, or a memory
        limit below what one tile of the smallest size needs.
    """
    return _layout(shape, check_memory_limit(memory_limit), check_tile_size(tile_size), check_workers(workers), on_dask)


def _layout(shape, memory_limit, tile_size, workers, on_dask, bytes_per_cell=BYTES_PER_CELL):
    """:func:`plan_tiles` of settings already checked, for tiles of ``bytes_per_cell``."""
    if min(shape) < 3:
        raise InputError(
            f"a raster of {shape[0]} x {shape[1]} cells is too thin to tile: it needs at least 3 rows and columns"
        )
    workers = workers or os.cpu_count() or 1
    if not tile_size:
        memory = (
            int(memory_limit * 2**20) if memory_limit else int(DEFAULT_MEMORY_SHARE * sampling.available_memory_bytes())
        )
        # A Dask worker has its own memory: the limit is per worker there.
        tile_size = tile_size_for_memory(memory, 1 if on_dask else workers, bytes_per_cell, PROCESS_BYTES)
    layout = TileLayout.regular(shape, tile_size)
    return layout, min(workers, layout.n_tiles)


def simplify_raster(
    source: Union[PathArg, RasterSource],
    tolerance: float,
    *,
    band: int = 1,
    output: Optional[PathArg] = None,
    vertices_output: Optional[PathArg] = None,
    mesh_output: Optional[PathArg] = None,
    memory_limit: float = 0,
    tile_size: int = 0,
    workers: int = 0,
    client: Any = None,
    method: str = DEFAULT_METHOD,
    nodata_mode: str = "outline",
    outline_tolerance: int = 1,
    geographic: bool = False,
    progress: Optional[Progress] = None,
    is_cancelled: Optional[IsCancelled] = None,
    sinks: Sequence[Any] = (),
    log: Optional[Callable[[str], None]] = None,
    max_hours: float = DEFAULT_MAX_HOURS,
) -> RasterTin:
    """Approximate a raster of any size by a TIN within ε of every valid cell, tile by tile,
    never holding the whole band, and stream the TIN to its outputs.

    Parameters
    ----------
    source : str, os.PathLike or RasterSource
        What GDAL opens (a file, ``/vsicurl/…``, a VRT), or a :class:`.source.RasterSource` with
        its own band and nodata settings (QGIS's user nodata); with Dask, every worker must
        reach it.
    tolerance : float
        ε, in z units, > 0.
    band : int
        1-based band of a path.
    output : str, optional
        GeoPackage of the triangles (layer ``tin``), made anew.
    vertices_output : str, optional
        GeoPackage of the vertices (layer ``tin_vertices``), made anew; another file than ``output``.
    mesh_output : str, optional
        MESH2D file.
    memory_limit : float
        MiB the run may use besides the calling process (each Dask worker, on Dask); 0 takes
        three quarters of the memory available now.  Tiles are sized from it.
    tile_size : int
        Cells a tile side (seams included), at least 3; 0 sizes tiles from ``memory_limit``.
    workers : int
        Local worker processes, 0 for every core; 1 runs the tiles in this process.
    client : distributed.Client or str, optional
        A Dask client, or a scheduler address, to run the seams and tiles on instead.
    method : {"optimized", "greedy", "smallest", "fit", "flip", "decimate"}
    nodata_mode : {"outline", "holes", "fill"}
    outline_tolerance : int
        As for :func:`..tin.grid_tin.simplify_grid`.
    geographic : bool
        The CRS is geographic: slopes in metres.
    progress : callable(float), optional
        Percentages.
    is_cancelled : callable() -> bool, optional
        Polled while the tasks run; True stops the workers and raises :class:`~..errors.Cancelled`.
    sinks : sequence of sinks
        Further destinations (:mod:`.sinks`), entered once the input is checked.
    log : callable(str), optional
        Receives a line on how the raster was tiled and how long the run should take.
    max_hours : float
        The longest expected run accepted, in hours (:func:`.estimate.estimate_work`); 0 for none.

    Returns
    -------
    RasterTin

    Raises
    ------
    InputError
        For bad input (as :func:`..tin.grid_tin.simplify_grid`, and :func:`plan_tiles`), an
        unreachable scheduler, a run expected to take longer than ``max_hours``, an unreadable
        raster or block (the tile is named), or a raster without a valid cell; no output is left.
    OutputError
        For vertices asked into the triangles' GeoPackage, or an output that cannot be written
        (:class:`..outputs.OutputSet`); what the destinations held before is left as it was.
    InternalError
        If an independent check fails (a bug; the tile is named); no output is left.

    Notes
    -----
    The local pool starts its workers with *spawn*: a script that calls this function with more
    than one worker must do so under ``if __name__ == "__main__":``.  The workers end with the
    calling process, however it ends, and a SIGTERM to it while the run lasts (called from the
    main thread) is a cancel: :class:`~..errors.Cancelled` is raised once the workers stopped and
    the outputs are removed (:func:`.workers.terminate_as_cancel`).
    """
    options = SimplifyOptions(
        tolerance,
        method=method,
        nodata_mode=nodata_mode,
        outline_tolerance=outline_tolerance,
        memory_limit=memory_limit,
        tile_size=tile_size,
        workers=workers,
        max_hours=max_hours,
        scheduler=client if isinstance(client, str) else "",
    )
    check_tiled(options, "simplify_raster tiles every raster")
    if (
        output is not None
        and vertices_output is not None
        and os.path.abspath(output) == os.path.abspath(vertices_output)
    ):
        raise OutputError("write the vertices to another GeoPackage than the triangles")
    source = source if isinstance(source, RasterSource) else RasterSource.open(source, band)
    # The files asked for here are published together, once the whole run succeeded.
    staged = OutputSet()
    outputs = list(sinks)
    if output is not None:
        outputs.append(GeoPackageSink(output, "tin", source.crs_wkt, "triangles", outputs=staged))
    if vertices_output is not None:
        outputs.append(GeoPackageSink(vertices_output, "tin_vertices", source.crs_wkt, "vertices", outputs=staged))
    if mesh_output is not None:
        outputs.append(Mesh2dmSink(mesh_output, outputs=staged))
    with staged:
        return raster_to_tin(
            source,
            options,
            sinks=outputs,
            client=None if isinstance(client, str) else client,
            geographic=geographic,
            progress=progress,
            is_cancelled=is_cancelled,
            log=log,
        )


def raster_to_tin(
    source,
    options,
    *,
    sinks=(),
    client=None,
    pool=None,
    geographic=False,
    progress=None,
    is_cancelled=None,
    log=None,
):
    """:func:`simplify_raster` of a ``RasterSource``, with its options as one validated
    :class:`..dem_options.SimplifyOptions` that a tiled run can make (see
    :func:`..dem_options.check_tiled`), streamed to ``sinks``; ``client``, a Dask client, runs the
    tiles instead of ``options.scheduler``.  ``pool``, workers of :mod:`.workers` the caller
    opened (see :func:`open_workers`), runs them instead, and is left open: a caller with several runs
    starts its worker processes once."""
    client = client if client is not None else options.scheduler or None
    on_dask = isinstance(pool, DaskWorkers) if pool is not None else client is not None
    layout, n_workers = _layout(source.shape, options.memory_limit, options.tile_size, options.workers, on_dask)
    source.check_readable()
    with tile_workers(source.shape, layout, n_workers, options, client, pool, is_cancelled, log) as (pool, cancelled):
        run = _Run(source, layout, options, geographic, progress, cancelled)
        with ExitStack() as stack:
            entered = [stack.enter_context(sink) for sink in sinks]
            return run.run(pool, entered)


@contextmanager
def tile_workers(shape, layout, n_workers, options, client=None, pool=None, is_cancelled=None, log=None, what=""):
    """The workers of a tiled run of a ``shape`` raster in ``layout`` and its cancel (the
    caller's ``is_cancelled`` or a SIGTERM), as ``(pool, is_cancelled)``: ``pool`` when given (left
    open), else :func:`open_workers` of ``client`` for ``n_workers`` (closed at the end).  The run
    is refused before anything runs if expected to take longer than ``options.max_hours``;
    ``log`` receives the layout, ``what`` the run is and how long it should take."""
    with terminate_as_cancel() as terminated:
        owned = pool is None
        if owned:
            pool = open_workers(client, n_workers)
        try:
            work = estimate_work(layout, pool.count, options.max_hours, cells_per_second(options.method))
            if log is not None:
                where = f"{pool.count} Dask worker(s)" if isinstance(pool, DaskWorkers) else f"{pool.count} process(es)"
                log(
                    f"{shape[0]} x {shape[1]} cells in {layout.describe()}{what}, on {where}; "
                    f"expected to take about {duration(work.seconds)}"
                )
            yield pool, _either(is_cancelled, terminated)
        finally:
            if owned:
                pool.close()


def _either(is_cancelled, terminated):
    """The run's cancel: the caller's, or a SIGTERM."""
    if is_cancelled is None:
        return terminated
    return lambda: terminated() or is_cancelled()


def open_workers(client, count):
    """Workers for ``count`` tasks at a time: this process for 1, else local processes; on the
    Dask cluster of ``client`` (a ``distributed.Client`` or a scheduler's address) when given.
    The caller closes them."""
    if client is None:
        return SerialWorkers() if count == 1 else ProcessWorkers(count)
    if isinstance(client, str):
        return DaskWorkers.connect(client)
    return DaskWorkers(client)


class TiledRun:
    """What the tiled runs with and without constraints share: the layout's seams and tiles run on
    the workers with the progress bar and the cancel (see the module docstring)."""

    def __init__(self, layout, progress, is_cancelled):
        self.layout, self.progress, self.is_cancelled = layout, progress, is_cancelled
        self.tile_shape = {tile.index: tile.shape for tile in layout.tiles()}

    def report(self, percent):
        if self.progress is not None:
            self.progress(min(percent, 100.0))

    def inner(self, segment):
        """Whether the tile before and the tile after ``segment`` have an inner line next to it
        (none beyond the raster, or when only two cells thick)."""
        return tuple(
            index is not None and self.tile_shape[index][segment.axis] >= 3 for index in (segment.before, segment.after)
        )

    def seams(self, pool, function, tasks, segments):
        """``function`` of every seam task on ``pool``, in the segments' order; the seams take the
        first SEAM_PROGRESS percent."""
        seams = [None] * len(segments)
        names = [_segment_name(segment) for segment in segments]
        for done, (index, result) in enumerate(pool.map(function, tasks, names, self.is_cancelled), start=1):
            seams[index] = result
            self.report(SEAM_PROGRESS * done / len(segments))
        return seams

    def tiles(self, pool, function, tasks, tiles):
        """Yield ``(index, function(task))`` for every tile task as it ends on ``pool``, the
        progress bar moving by the tiles' cells; then check for a cancel."""
        cells = np.array([tile.shape[0] * tile.shape[1] for tile in tiles], dtype=np.float64)
        share = (100.0 - SEAM_PROGRESS) * cells / cells.sum()
        partial = np.zeros(len(tiles))

        def tile_progress(index, percent):
            partial[index] = share[index] * percent / 100.0
            self.report(SEAM_PROGRESS + partial.sum())

        for index, result in pool.map(function, tasks, [tile.name for tile in tiles], self.is_cancelled, tile_progress):
            yield index, result
            partial[index] = share[index]
            self.report(SEAM_PROGRESS + partial.sum())
        check_cancelled(self.is_cancelled)


def seam_sides(segments):
    """The seam segments beside each tile, ``{tile index: [(segment index, side)]}``: side -1 for
    the tile before the segment, +1 for the tile after."""
    by_tile = {}
    for k, segment in enumerate(segments):
        for side, index in ((-1, segment.before), (1, segment.after)):
            if index is not None:
                by_tile.setdefault(index, []).append((k, side))
    return by_tile


class _Run(TiledRun):
    """The state of one tiled run (see the module docstring)."""

    def __init__(self, source, layout, options, geographic, progress, is_cancelled):
        super().__init__(layout, progress, is_cancelled)
        self.source, self.tolerance = source, options.tolerance
        self.method, self.nodata_mode, self.outline_tolerance = (
            options.method,
            options.nodata_mode,
            options.outline_tolerance,
        )
        self.geographic = geographic

    def run(self, pool, sinks):
        layout, source = self.layout, self.source
        segments = layout.segments()
        node_z = node_elevations(source, layout.nodes(), self.is_cancelled)
        seam_tasks = [
            SeamTask(
                source,
                segment,
                (node_z[_cell(segment, 0)], node_z[_cell(segment, segment.length - 1)]),
                self.tolerance,
                self.nodata_mode,
                self.outline_tolerance,
                self.inner(segment),
                sampled=not TECHNIQUES[self.method].fit_elevations,
            )
            for segment in segments
        ]
        seams = self.seams(pool, simplify_seam, seam_tasks, segments)
        registry = _SeamRegistry(seams, segments, source)
        tiles = layout.tiles()
        tasks = [registry.task(tile, self) for tile in tiles]
        stats = _Totals()
        for index, mesh in self.tiles(pool, simplify_tile, tasks, tiles):
            block = registry.block(mesh, tasks[index], stats)
            for sink in sinks:
                sink.add(block)
            stats.add_tile(mesh, tiles[index])
        rest = registry.unused_valid_vertices(stats)
        if rest is not None:
            for sink in sinks:
                sink.add(rest)
        n_uncovered, n_seam_valid, worst = registry.seam_coverage(
            covers_valid_cells_only(self.nodata_mode, self.outline_tolerance)
        )
        n_samples = stats.n_inner_valid + n_seam_valid
        if n_samples == 0:
            raise InputError(
                "the raster has no valid cell: every cell is nodata or NaN; check the band and its nodata value"
            )
        n_uncovered += stats.n_inner_uncovered
        within = stats.converged and stats.max_error <= self.tolerance and n_uncovered == 0
        if stats.converged and not within:
            raise InternalError(
                f"internal error: {n_uncovered} valid cells are outside the TIN ({worst or 'inside tiles'}); "
                "please report this with the DEM"
            )
        return RasterTin(
            n_vertices=int(stats.n_vertices),
            n_triangles=int(stats.n_triangles),
            max_error=float(stats.max_error),
            tolerance=self.tolerance,
            within_tolerance=bool(within),
            n_samples=int(n_samples),
            n_uncovered=int(n_uncovered),
            layout=layout,
            workers=pool.count,
            n_seam_vertices=int(registry.n_vertices),
            n_supports=int(stats.n_supports),
            method=self.method,
            nodata_mode=self.nodata_mode,
        )


def _cell(segment, position):
    rows, cols = segment.cells(np.array([position]))
    return int(rows[0]), int(cols[0])


def _segment_name(segment):
    kind, across = ("row", "columns") if segment.axis == 0 else ("column", "rows")
    return f"seam on {kind} {segment.line} ({across} {segment.start}-{segment.stop})"


class _Totals:
    """Counts summed over the tiles as they come."""

    def __init__(self):
        self.n_vertices = self.n_triangles = self.n_inner_valid = self.n_inner_uncovered = self.n_supports = 0
        self.max_error, self.converged = 0.0, True

    def add_tile(self, mesh, tile):
        self.n_triangles += len(mesh.triangles)
        self.n_inner_valid += mesh.n_inner_valid
        self.n_inner_uncovered += mesh.n_inner_uncovered
        self.n_supports += mesh.n_supports
        self.max_error = max(self.max_error, mesh.max_error)
        self.converged &= mesh.converged


class _SeamRegistry:
    """The seams' vertices, each once, with the global id each gets when first written, and
    which seam cells the tiles cover."""

    def __init__(self, seams, segments, source):
        self.source, self.segments, self.seams = source, segments, seams
        ncols = source.shape[1]
        self.ncols = ncols
        keys = np.concatenate([s.rows * ncols + s.cols for s in seams])
        self.keys, first = np.unique(keys, return_index=True)
        self.z = np.concatenate([s.z for s in seams])[first]
        self.sample_z = np.concatenate([s.sample_z for s in seams])[first]
        self.ids = np.full(len(self.keys), -1, dtype=np.int64)
        self.n_vertices = len(self.keys)
        self.by_tile = seam_sides(segments)
        self.covered = [np.zeros(segment.length, dtype=bool) for segment in segments]

    def task(self, tile, run):
        """The :class:`.tile.TileTask` of ``tile``: its seams' vertices and the edges it must cover."""
        parts = self.by_tile[tile.index]
        keys = np.unique(np.concatenate([self.seams[k].rows * self.ncols + self.seams[k].cols for k, _ in parts]))
        where = np.searchsorted(self.keys, keys)
        edges, supports = [], []
        for k, side in parts:
            seam = self.seams[k]
            mine = np.flatnonzero(seam.edge_side == side)
            ends = seam.rows * self.ncols + seam.cols
            edges.append(np.column_stack([np.searchsorted(keys, ends[mine]), np.searchsorted(keys, ends[mine + 1])]))
            supports.append(np.column_stack([seam.support_rows[mine], seam.support_cols[mine]]))
        return TileTask(
            source=self.source,
            tile=tile,
            tolerance=run.tolerance,
            method=run.method,
            nodata_mode=run.nodata_mode,
            outline_tolerance=run.outline_tolerance,
            geographic=run.geographic,
            boundary_rows=keys // self.ncols,
            boundary_cols=keys % self.ncols,
            boundary_z=self.z[where],
            edges=np.concatenate(edges).astype(np.int64),
            edge_support=np.concatenate(supports).astype(np.int64),
        )

    def block(self, mesh, task, totals):
        """The :class:`.sinks.TinBlock` of a finished tile: ids for the seam vertices it is the
        first to use and for its own vertices; and its seam cells' coverage noted."""
        keys = task.boundary_rows * self.ncols + task.boundary_cols
        where = np.searchsorted(self.keys, keys)
        new_seam = where[mesh.boundary_used & (self.ids[where] < 0)]
        first = totals.n_vertices
        self.ids[new_seam] = first + np.arange(len(new_seam))
        own = first + len(new_seam) + np.arange(len(mesh.rows))
        totals.n_vertices = own[-1] + 1 if len(own) else first + len(new_seam)
        global_id = np.concatenate([self.ids[where], own])
        rows = np.concatenate([self.keys[new_seam] // self.ncols, mesh.rows])
        cols = np.concatenate([self.keys[new_seam] % self.ncols, mesh.cols])
        x, y = cell_centres(self.source.geotransform, rows, cols)
        xyz = np.column_stack([x, y, np.concatenate([self.z[new_seam], mesh.z])])
        triangles = global_id[mesh.triangles]
        # Corners from the tile's own numbering: boundary vertices' coordinates by registry.
        tx, ty = cell_centres(
            self.source.geotransform,
            np.concatenate([task.boundary_rows, mesh.rows]),
            np.concatenate([task.boundary_cols, mesh.cols]),
        )
        local = np.column_stack([tx, ty, np.concatenate([task.boundary_z, mesh.z])])
        self._note_coverage(mesh)
        return TinBlock(
            vertex_id=np.arange(first, totals.n_vertices, dtype=np.int64),
            xyz=xyz,
            sample_z=np.concatenate([self.sample_z[new_seam], mesh.sample_z]),
            row=rows,
            col=cols,
            triangle_id=totals.n_triangles + np.arange(len(triangles), dtype=np.int64),
            triangles=triangles,
            corners=local[mesh.triangles],
            max_error=mesh.triangle_max_error,
            n_samples=mesh.triangle_n_samples,
            slope_deg=mesh.slope_deg,
            aspect_deg=mesh.aspect_deg,
            over_void=mesh.triangle_over_void,
        )

    def _note_coverage(self, mesh):
        note_side_coverage(self.covered, self.segments, self.by_tile[mesh.tile.index], mesh.tile, mesh.side_covered)

    def unused_valid_vertices(self, totals):
        """A block of the seam vertices on valid cells that no triangle uses (lone cells in
        ``holes`` mode), or None."""
        rest = np.flatnonzero((self.ids < 0) & np.isfinite(self.sample_z))
        if rest.size == 0:
            return None
        first = totals.n_vertices
        self.ids[rest] = first + np.arange(len(rest))
        totals.n_vertices = first + len(rest)
        rows, cols = self.keys[rest] // self.ncols, self.keys[rest] % self.ncols
        x, y = cell_centres(self.source.geotransform, rows, cols)
        return TinBlock.of_vertices(
            self.ids[rest].copy(), np.column_stack([x, y, self.z[rest]]), self.sample_z[rest], rows, cols
        )

    def seam_coverage(self, vertices_covered):
        """Valid seam cells outside every triangle (vertices excepted when ``vertices_covered``:
        where triangles cover valid cells only), the seams' valid cells, each once, and the first
        seam with an uncovered cell."""
        covered = [c.copy() for c in self.covered]
        if vertices_covered:
            for k, segment in enumerate(self.segments):
                covered[k][_positions(self.seams[k], segment)] = True
        return seam_cell_coverage(self.segments, [seam.valid for seam in self.seams], covered)


def note_side_coverage(covered, segments, parts, tile, side_covered):
    """Or into ``covered`` (per segment, bool along it) the cells of ``tile``'s sides that its
    triangles cover, ``side_covered`` (top, bottom, left, right, as :attr:`.tile.TileMesh.side_covered`);
    ``parts`` lists the tile's segments, ``(index, side)``."""
    for k, _ in parts:
        segment = segments[k]
        if segment.axis == 0:
            side = side_covered[0 if segment.line == tile.rows[0] else 1]
        else:
            side = side_covered[2 if segment.line == tile.cols[0] else 3]
        covered[k] |= side


def seam_cell_coverage(segments, counted, covered):
    """The cells of the seam ``segments`` that count (``counted``, bool along each) and that no
    triangle covers (``covered``), the counted cells, each once (the nodes shared by segments),
    and the first segment with an uncovered cell, by name (None when all are covered)."""
    node_covered, node_counted = {}, {}
    uncovered = n_counted = 0
    worst = None
    for segment, counts, cover in zip(segments, counted, covered):
        for end in (0, segment.length - 1):
            cell = _cell(segment, end)
            node_covered[cell] = node_covered.get(cell, False) | bool(cover[end])
            node_counted[cell] = bool(counts[end])
        inner = slice(1, segment.length - 1)
        missing = int(np.count_nonzero(counts[inner] & ~cover[inner]))
        n_counted += int(np.count_nonzero(counts[inner]))
        if missing and worst is None:
            worst = _segment_name(segment)
        uncovered += missing
    uncovered += sum(node_counted[c] and not node_covered[c] for c in node_counted)
    n_counted += sum(node_counted.values())
    return uncovered, n_counted, worst


def _positions(seam, segment):
    along = seam.cols if segment.axis == 0 else seam.rows
    return along - segment.start


def node_elevations(source, nodes, is_cancelled=None):
    """The elevation of every node ``(row, col)``: the cell's value when valid, else the nearest
    valid cell's within ``NODE_RADIUS`` cells, else in ever wider sampled windows (0 when the
    whole raster, sampled, has none).  Computed once, here, so every segment meeting at a node
    agrees on it."""
    out = {}
    for row, col in nodes:
        check_cancelled(is_cancelled)
        radius = NODE_RADIUS
        while True:
            window = ((row - radius, row + radius), (col - radius, col + radius))
            try:
                if radius == NODE_RADIUS:
                    z, valid = source.read(*window)
                    step = (1.0, 1.0)
                else:
                    z, valid, step = source.read_decimated(*window, NODE_SAMPLES)
            except ValueError as error:
                raise InputError(f"the tiles' corner at row {row}, column {col}: {error}") from None
            if valid.any():
                r, c = np.nonzero(valid)
                top, left = max(row - radius, 0), max(col - radius, 0)
                distance = ((top + (r + 0.5) * step[0] - 0.5) - row) ** 2 + (
                    (left + (c + 0.5) * step[1] - 0.5) - col
                ) ** 2
                nearest = int(np.argmin(distance))
                out[(row, col)] = float(z[r[nearest], c[nearest]])
                break
            if radius >= max(source.shape):
                out[(row, col)] = 0.0
                break
            radius *= 4
    return out
