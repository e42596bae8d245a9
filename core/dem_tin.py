"""A DEM to an ε-TIN in one call, :func:`simplify_dem`: whole, by planar patches, or in tiles.

The run is chosen from the raster's shape, the options and the memory available: tiled when a
Dask scheduler or a tile size is given or when the raster does not fit whole
(:func:`tiling_reason`), else whole, by the partition pipeline for the methods "partition" and
"auto" (:mod:`.patches`) and by the refinement of :mod:`.tin` for the others; a whole run with
constraints (breaklines, flat areas, a boundary) then goes through the conforming stage of
:mod:`.constraints.conform`.  :func:`finish_run` then chooses a whole run's realistic elevations
and names the run's results, for the Processing algorithm and the command line alike.
"""

from dataclasses import dataclass, replace

import numpy as np

from . import sampling
from .constraints.conform import conform_tin
from .constraints.lines import FLAT, HARD, constraint_graph
from .dem_options import check_tiled
from .patches.patch_tin import patches_to_tin
from .realism.elevation_choice import Objective
from .realism.refine_and_choose import realistic_tin, refinement_tolerance
from .tiles.constrained import constrained_raster_to_tin
from .tiles.raster_tin import RasterTin, raster_to_tin
from .tiles.source import RasterSource
from .tin.domain import coverable_cells
from .tin.grid_tin import grid_to_tin


@dataclass(frozen=True)
class DemRun:
    """What :func:`simplify_dem` made.

    Attributes
    ----------
    tin : Tin, PatchTin or RasterTin
        The TIN of a whole run, refined to :attr:`refined_tolerance`; the counts of a tiled run
        (its TIN went to the sinks).
    grid : DemGrid or None
        The DEM of a whole run, for the realism step; None for a tiled run.
    tiling_reason : str or None
        Why the run was tiled, None when it was whole.
    refined_tolerance : float
        The tolerance the TIN was refined to: ε less the reserve kept for realism.
    graph : ConstraintGraph, ConstraintLines or None
        The constraints the TIN honours (:mod:`.constraints.lines`): a whole run's graph, a tiled
        run's vector part of it (:func:`.tiles.constrained.constrained_raster_to_tin`); None
        without constraints.
    """

    tin: object
    grid: object
    tiling_reason: str
    refined_tolerance: float
    graph: object = None


@dataclass(frozen=True)
class RasterDem:
    """A DEM for :func:`simplify_dem` read from a :class:`.tiles.source.RasterSource`: whole as
    GDAL reads it, or by tiles."""

    source: RasterSource

    @property
    def shape(self):
        return self.source.shape

    def grid(self):
        """The whole band as a ``DemGrid``."""
        z, valid = self.source.read((0, self.shape[0] - 1), (0, self.shape[1] - 1))
        return sampling.DemGrid(z, valid, self.source.geotransform)

    def raster_source(self):
        return self.source


def tiling_reason(shape, options, available_bytes=None, bytes_per_cell=sampling.BYTES_PER_CELL):
    """Why a ``shape = (rows, cols)`` raster is tiled under ``options``, or None when it is
    simplified whole; ``available_bytes`` is the memory available (now, by default), and a whole
    run needs ``bytes_per_cell``."""
    if options.scheduler:
        return "a Dask scheduler was given"
    if options.tile_size:
        return f"a tile size of {options.tile_size} cells was given"
    needed = sampling.estimate_memory_bytes(*shape, bytes_per_cell)
    if options.memory_limit:
        limit = options.memory_limit * 2**20
    else:
        limit = sampling.available_memory_bytes() if available_bytes is None else available_bytes
    if needed > limit:
        return (
            f"the raster needs about {needed / 2**30:.1f} GiB whole, above the "
            f"{'memory limit' if options.memory_limit else 'available memory'} of {limit / 2**30:.1f} GiB"
        )
    return None


def simplify_dem(
    dem,
    options,
    *,
    geographic=False,
    sinks=(),
    progress=None,
    is_cancelled=None,
    log=None,
    available_bytes=None,
    constraints=None,
):
    """Approximate a DEM by a TIN within ε of every valid cell centre, whole or in tiles.

    Parameters
    ----------
    dem : RasterDem or like it
        The DEM: its ``shape``, ``grid()`` (the whole band as a ``DemGrid``, read only for a
        whole run) and ``raster_source()`` (a ``RasterSource``, or a ``DemGrid`` in memory, asked only
        for a tiled run).
    options : SimplifyOptions
        Every option of the run (:mod:`.dem_options`).
    geographic : bool
        The CRS is geographic: slopes in metres.
    sinks : sequence of sinks
        Where a tiled run streams its TIN (:mod:`.tiles.sinks`); a whole run leaves them unused.
    progress, is_cancelled
        As for :func:`.tin.grid_tin.simplify_grid`.
    log : callable(str), optional
        Receives why the run is tiled, then the tiled run's lines (:func:`.tiles.simplify_raster`).
    available_bytes : int, optional
        The memory available, for :func:`tiling_reason`.
    constraints : Constraints, optional
        Breaklines, flat areas and a boundary (:mod:`.constraints.lines`, in the grid's
        coordinates): the whole run's TIN is made to honour them (:func:`.constraints.conform.conform_tin`)
        within the refined tolerance, a tiled run's tile by tile (:mod:`.tiles.constrained`).

    Returns
    -------
    DemRun

    Raises
    ------
    InputError
        For a reserve out of range, what a tiled run cannot make (:func:`.dem_options.check_tiled`),
        bad constraints (:func:`.constraints.lines.constraint_graph`), and as the pipelines do.
    InternalError
        If an independent check fails (a bug).
    """
    cell_bytes = sampling.CONSTRAINED_BYTES_PER_CELL if constraints else sampling.BYTES_PER_CELL
    reason = tiling_reason(dem.shape, options, available_bytes, cell_bytes)
    if reason is not None:
        check_tiled(options, reason)
        source = dem.raster_source()
        if log is not None:
            log(reason)
        run = dict(sinks=sinks, geographic=geographic, progress=progress, is_cancelled=is_cancelled, log=log)
        if constraints:
            tin, lines = constrained_raster_to_tin(source, options, constraints, **run)
            return DemRun(tin, None, reason, options.tolerance, lines)
        return DemRun(raster_to_tin(source, options, **run), None, reason, options.tolerance)
    refined = options
    if options.realism is not None:
        # Refined to (1 - r)·ε, so that the realism step has r·ε of slack at every vertex.
        refined = replace(options, tolerance=refinement_tolerance(options.tolerance, options.reserve))
    grid = dem.grid()
    run = dict(geographic=geographic, progress=progress, is_cancelled=is_cancelled)
    if options.method in ("partition", "auto"):
        tin = patches_to_tin(grid, refined, measured=options.method == "auto", **run)
    else:
        tin = grid_to_tin(grid, refined, **run)
    if not constraints:
        return DemRun(tin, grid, None, refined.tolerance)
    graph = constraint_graph(constraints, grid.z, grid.valid, refined.tolerance)
    coverable = coverable_cells(grid.valid, options.nodata_mode, options.outline_tolerance)
    tin = conform_tin(grid, tin, graph, refined.tolerance, coverable, geographic=geographic, is_cancelled=is_cancelled)
    return DemRun(tin, grid, None, refined.tolerance, graph)


@dataclass(frozen=True)
class FinishedRun:
    """A run's TIN once :func:`finish_run` chose its realistic elevations.

    Attributes
    ----------
    tin : Tin, PatchTin or RasterTin
        A whole run's TIN, with its chosen elevations when :attr:`choice` is set; the counts of a
        tiled run.
    choice : Choice or None
        The realism step's choice; None without an objective, for a tiled run, or when skipped.
    realism_skipped : bool
        An objective was asked for, but the vertex budget left the TIN beyond ε: no slack to
        choose in.
    """

    tin: object
    choice: object = None
    realism_skipped: bool = False

    @property
    def budget_reached(self):
        """The vertex budget stopped the refinement before ε: the guarantee does not hold."""
        return not self.tin.within_tolerance

    def named_results(self):
        """The results of ``demsimplifier:simplifydem`` but its outputs, by name; REALISM_BEFORE
        and REALISM_AFTER only when a choice was made (left out rather than NaN)."""
        tin = self.tin
        if isinstance(tin, RasterTin):
            n_vertices, n_triangles, tile_count = tin.n_vertices, tin.n_triangles, tin.tile_count
        else:
            n_vertices, n_triangles, tile_count = len(tin.vertices), len(tin.triangles), 1
        results = {
            "VERTEX_COUNT": n_vertices,
            "TRIANGLE_COUNT": n_triangles,
            "MAX_ERROR": tin.max_error,
            "TILE_COUNT": tile_count,
        }
        if self.choice is not None:
            results.update(REALISM_BEFORE=self.choice.before, REALISM_AFTER=self.choice.after)
        return results


def finish_run(run, options, *, geographic=False, choosing=None, is_cancelled=None):
    """The :class:`FinishedRun` of the :func:`simplify_dem` run ``run``: a whole run's elevations
    chosen for ``options.realism`` inside the slack for ε, unless the vertex budget left none.

    Parameters
    ----------
    run : DemRun
    options : SimplifyOptions
        The options ``run`` was made with.
    geographic : bool
        The CRS is geographic: areas and slopes in metres.
    choosing : callable(Objective), optional
        Called when the choice starts (it may take long).
    is_cancelled : callable() -> bool, optional

    Raises
    ------
    InputError, InternalError
        As :func:`.realism.refine_and_choose.realistic_tin`.
    """
    if run.tiling_reason is not None or options.realism is None:
        return FinishedRun(run.tin)
    if run.tin.max_error > options.tolerance:
        return FinishedRun(run.tin, realism_skipped=True)
    objective = Objective(options.realism)
    if choosing is not None:
        choosing(objective)
    grid, fixed = run.grid, None
    if run.graph is not None:
        # Only the counted cells bound the choice; hard lines' and lakes' vertices keep their z.
        grid = sampling.DemGrid(run.grid.z, run.graph.counted & run.grid.valid, run.grid.geotransform)
        fixed = constraint_vertices(run.tin)
    tin, choice = realistic_tin(
        grid, run.tin, options.tolerance, objective, geographic=geographic, is_cancelled=is_cancelled, fixed=fixed
    )
    return FinishedRun(tin, choice)


def constraint_vertices(tin):
    """The vertices of a :class:`.constraints.conform.ConstrainedTin` whose z the constraints
    force: those on hard lines and lake shores, and those of triangles inside flat areas."""
    fixed = np.zeros(len(tin.vertices), dtype=bool)
    forced = (tin.breakline_kind & (HARD | FLAT)) != 0
    fixed[tin.breakline_segments[forced].ravel()] = True
    fixed[tin.triangles[tin.triangle_flat >= 0].ravel()] = True
    return fixed
