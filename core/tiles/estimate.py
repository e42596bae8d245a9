"""How long a tiled run will take, said before it starts, and a run far too long refused:
:func:`estimate_work`.

A raster of any size can be tiled, so a mosaic of a whole country, or a VRT whose extent is far
larger than its data, would start hundreds of tiles that take days, without a word.  The estimate
is the cells the workers simplify at a rate measured on this code, tile after tile; a run that
would take longer than a limit is refused until the caller clips the raster or raises the limit.
"""

import math
from dataclasses import dataclass

from ..dem_options import DEFAULT_MAX_HOURS, TECHNIQUES
from ..errors import InputError

# Cells one worker simplifies per second: see :func:`estimate_work`'s notes for how it was measured.
CELLS_PER_SECOND = 350_000
# How many times as long a method that decimates (smallest) takes, measured as CELLS_PER_SECOND was.
DECIMATION_SLOWDOWN = 1.7


@dataclass(frozen=True)
class WorkEstimate:
    """What a tiled run has to do, and how long it should take.

    Attributes
    ----------
    cells : int
        Cells of the raster.
    tiles : int
    workers : int
        Processes (or Dask workers) that simplify tiles at once.
    seconds : float
        Expected time: as many rounds of the largest tile as the tiles need on the workers.
    """

    cells: int
    tiles: int
    workers: int
    seconds: float

    def describe(self):
        return (
            f"{self.cells:,} cells in {self.tiles} tile(s) on {self.workers} worker(s), about {duration(self.seconds)}"
        )


def estimate_work(layout, workers, max_hours=DEFAULT_MAX_HOURS, rate=CELLS_PER_SECOND):
    """The work of simplifying the tiles of ``layout`` (a :class:`.layout.TileLayout`) on
    ``workers`` processes at once, refused when it would take longer than ``max_hours``.

    Parameters
    ----------
    layout : TileLayout
    workers : int
        Workers that run tiles at once (at least 1).
    max_hours : float
        The longest expected run accepted, in hours; 0 accepts any.
    rate : float
        One worker's cells a second (:func:`cells_per_second` of the method; see
        :data:`CELLS_PER_SECOND`, and how it was measured).

    Returns
    -------
    WorkEstimate

    Raises
    ------
    InputError
        For a negative or non-finite limit; or, with the estimate and what to do (clip or
        resample the raster, use more workers, or raise the limit), when the run would take
        longer than ``max_hours``.

    Notes
    -----
    :data:`CELLS_PER_SECOND` was measured on a 2049 x 2049 fractal terrain (relief 1000) cut in
    3 x 3 tiles of up to 684 x 684 cells, simplified by :func:`.raster_tin.simplify_raster` in one
    process (one worker, no outputs), its cells divided by the CPU seconds of the run, on this
    project's 2-core test machine: at ε = 0.2 % of the relief (a vertex every 11 cells) 355 000
    cells a second with numpy alone and 690 000 with numba; at ε = 1 % (a vertex every 361 cells)
    1.6 million with numpy and 2.5 million with numba.  The estimate takes the slowest, rounded
    down: a small ε without numba.  A smaller ε is slower still, a larger one up to 7 times faster.
    *Smallest*, which decimates each tile, took 1.68 times as long on the same tiles at 0.2 %
    without numba (119 000 against 201 000 cells a CPU second, one after the other at be0f3fb on
    the same machine under load) and 1.38 times with numba (247 000 against 339 000), hence
    :data:`DECIMATION_SLOWDOWN`.
    """
    max_hours = float(max_hours)
    if not math.isfinite(max_hours) or max_hours < 0:
        raise InputError(f"the time limit is 0 (none) or a number of hours, got {max_hours:g}")
    rows, cols = layout.tile_shape
    rounds = math.ceil(layout.n_tiles / workers)
    estimate = WorkEstimate(
        cells=layout.shape[0] * layout.shape[1],
        tiles=layout.n_tiles,
        workers=workers,
        seconds=rounds * rows * cols / rate,
    )
    if max_hours and estimate.seconds > max_hours * 3600:
        raise InputError(
            f"the tiled run would take {estimate.describe()} (at {rate:,.0f} cells a second a worker), "
            f"longer than the time limit of {max_hours:g} h: clip the raster to the extent you need or resample it "
            f"to a coarser cell size, use more workers, or raise the time limit to at least "
            f"{math.ceil(estimate.seconds / 3600)} h (0 for none)"
        )
    return estimate


def cells_per_second(method):
    """One worker's rate for ``method`` (a key of :data:`..dem_options.TECHNIQUES`): the rate of
    :data:`CELLS_PER_SECOND`, slowed by :data:`DECIMATION_SLOWDOWN` for a method that decimates."""
    return CELLS_PER_SECOND / (DECIMATION_SLOWDOWN if TECHNIQUES[method].decimate else 1.0)


def duration(seconds):
    """``seconds`` said for people: "40 s", "25 min", "16 h"."""
    if seconds < 90:
        return f"{max(seconds, 1):.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.0f} h"
