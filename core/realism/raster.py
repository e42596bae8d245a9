"""Removing pits and peaks from a DEM raster within its uncertainty.

The raster is the imprecise terrain model on its grid graph (4- or 8-connected; 8 by default,
as in the fill tools of SAGA and GRASS), with the valid cells as nodes; nodata cells are not
nodes and stay nodata, and cells on the raster's edge or next to nodata are the boundary, which
drains by default.  Pits alone or peaks alone are removed optimally (Gray et al.'s sweep, see
:mod:`.flooding`); both together alternate the two, a heuristic.
"""

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import DTypeLike

from ..choices import check_choice
from ..compiled import twin
from ..errors import InputError, check_cancelled
from ..hints import IsCancelled, Progress
from ..sampling import DemGrid, check_memory
from .checks import node_values
from .elevation_choice import alternate_extrema
from .extrema import count_extrema
from .flooding import maxima_sweep, minima_sweep
from .graph import GridGraph
from .intervals import Intervals

# The modes and connectivities as (key, label) pairs, in the order of the Processing algorithm's
# MODE and CONNECTIVITY enums.
MODES = (("pits", "Pits"), ("peaks", "Peaks"), ("both", "Pits and peaks"))
CONNECTIVITIES = ((8, "8 neighbours"), (4, "4 neighbours"))
# Rounds of the pit and peak passes (two each) for mode "both" on a raster.
RASTER_ROUNDS = 1
# Peak resident memory a cell, the DEM included: measured on a 4097² terrain, 106 bytes for pits
# in float32, 118 in float64, 155 for pits and peaks together (bench_realism), with numpy only;
# the compiled loops need about 53 for pits in float32.
BYTES_PER_CELL = 160

_compiled = twin(__package__, "compiled_raster")


@dataclass(frozen=True)
class RasterRealism:
    """Result of :func:`remove_extrema`.

    Attributes
    ----------
    z : ndarray of float64, shape (rows, cols)
        Chosen elevations; equal to the input on nodata cells.
    pits_before, pits_after, peaks_before, peaks_after : int
        Local minimum and maximum plateaus of the input and of ``z``.
    max_change, mean_change : float
        Largest and mean ``|z - input|`` over the valid cells, in z units.
    cells_changed : int
        Valid cells whose elevation changed.
    """

    z: np.ndarray
    pits_before: int
    pits_after: int
    peaks_before: int
    peaks_after: int
    max_change: float
    mean_change: float
    cells_changed: int

    def value_range(self, valid):
        """The lowest and highest chosen elevation of the ``valid`` cells (the span of the output's
        elevation ramp), None when there is none."""
        chosen = self.z[valid]
        return (float(chosen.min()), float(chosen.max())) if chosen.size else None

    def named_results(self):
        """The numbers by their result names, as the Processing algorithm and the command line
        return them."""
        return {
            "PITS_BEFORE": self.pits_before,
            "PITS_AFTER": self.pits_after,
            "PEAKS_BEFORE": self.peaks_before,
            "PEAKS_AFTER": self.peaks_after,
            "MAX_CHANGE": self.max_change,
            "MEAN_CHANGE": self.mean_change,
            "CELLS_CHANGED": self.cells_changed,
        }


def remove_extrema(
    grid: DemGrid,
    intervals: Intervals,
    mode: str = "pits",
    connectivity: int = 8,
    boundary_drains: bool = True,
    dtype: DTypeLike = np.float64,
    progress: Optional[Progress] = None,
    is_cancelled: Optional[IsCancelled] = None,
) -> RasterRealism:
    """Choose elevations inside their intervals with the fewest pits, peaks or both.

    Parameters
    ----------
    grid : DemGrid
        The DEM (reference elevations and validity); not modified.
    intervals : Intervals
        Bounds of shape ``grid.shape``; only valid cells are read.
    mode : {"pits", "peaks", "both"}
        "pits" and "peaks" are optimal (Gray et al.); "both" is a heuristic.
    connectivity : {4, 8}
    boundary_drains : bool
        Plateaus touching the raster's edge or nodata are neither pits nor peaks.
    dtype : numpy float dtype
        The type the result will be stored in.  The intervals are first narrowed to the values
        ``dtype`` holds (by less than one unit in the last place), so that every chosen value is
        stored exactly and the counts after describe the stored raster.
    progress : callable(float), optional
        Receives percentages in [0, 100].
    is_cancelled : callable() -> bool, optional
        Polled between passes; True raises :class:`~..errors.Cancelled`.

    Returns
    -------
    RasterRealism

    Raises
    ------
    InputError
        For an unknown mode or dtype, a grid whose mask is not of its shape or has no valid cell,
        elevations NaN or infinite at a valid cell, intervals of another shape, or a raster that
        will not fit in the memory available (about ``BYTES_PER_CELL`` bytes a cell).
    """
    check_choice(mode, MODES, "mode")
    if np.dtype(dtype) not in (np.float32, np.float64):
        raise InputError(f"the result is stored as float32 or float64, got dtype {np.dtype(dtype)}")
    if np.shape(grid.valid) != np.shape(grid.z):
        raise InputError(
            f"the grid's valid mask has shape {np.shape(grid.valid)} but its elevations {np.shape(grid.z)}: give one "
            "flag per cell (grid_from_array builds both)"
        )
    graph = GridGraph(grid.valid, connectivity)
    reference = node_values(grid.z, "grid.z", grid.shape, graph.valid).astype(np.float64, copy=False)
    if not isinstance(intervals, Intervals):
        raise InputError(f"intervals must be an Intervals (see constant_intervals), got {type(intervals).__name__}")
    if intervals.lo.shape != grid.shape:
        raise InputError(
            f"the intervals have shape {intervals.lo.shape} but the DEM {grid.shape}: resample the "
            "uncertainty onto the DEM's grid"
        )
    check_memory(*grid.shape, bytes_per_cell=BYTES_PER_CELL)
    report = progress or (lambda percent: None)
    lo, hi = _representable(intervals.lo.ravel(), intervals.hi.ravel(), dtype)
    # Narrowed to float32, the bounds are copies: a caller that keeps no reference to the float64
    # intervals has them freed during the work.
    del intervals
    valid = grid.valid.ravel()
    # The extrema of the input, and later of the result, are counted on the second core while
    # the first works on (numpy releases the GIL in its array loops).
    with ThreadPoolExecutor(max_workers=1) as pool:
        counting_before = pool.submit(count_extrema, graph, reference, boundary_drains)
        report(10)
        check_cancelled(is_cancelled)
        if mode == "pits":
            z, _ = minima_sweep(graph, lo, hi, reference, boundary_drains, is_cancelled)
        elif mode == "peaks":
            z, _ = maxima_sweep(graph, lo, hi, reference, boundary_drains, is_cancelled)
        else:
            z = alternate_extrema(graph, lo, hi, reference, boundary_drains, RASTER_ROUNDS, is_cancelled)
        del lo, hi
        report(80)
        check_cancelled(is_cancelled)
        z = _stored(z, dtype)
        if not graph.all_valid:
            z = np.where(valid, z, reference)
        counting_after = pool.submit(count_extrema, graph, z, boundary_drains)
        change = z - reference
        np.abs(change, out=change)
        if not graph.all_valid:
            change = change[valid]
        before, after = counting_before.result(), counting_after.result()
    report(100)
    return RasterRealism(
        z=z.reshape(grid.shape),
        pits_before=before.n_minima,
        pits_after=after.n_minima,
        peaks_before=before.n_maxima,
        peaks_after=after.n_maxima,
        max_change=float(change.max(initial=0.0)),
        mean_change=float(change.mean()) if change.size else 0.0,
        cells_changed=int(np.count_nonzero(change)),
    )


def _representable(lo, hi, dtype):
    """``[lo, hi]`` narrowed to its smallest and largest values of ``dtype``, as ``dtype``
    arrays; an interval that holds none keeps its bounds (rounded outwards to ``dtype``, the
    nearest it can store)."""
    if np.dtype(dtype) == np.float64:
        return lo, hi
    compiled = _compiled()
    if compiled is not None:
        return compiled.narrowed_to_float32(lo, hi)
    with np.errstate(over="ignore"):  # a bound beyond dtype's range casts to ±inf, stepped back in below
        low, high = lo.astype(dtype), hi.astype(dtype)
    np.nextafter(low, np.asarray(np.inf, dtype=dtype), out=low, where=low < lo)
    np.nextafter(high, np.asarray(-np.inf, dtype=dtype), out=high, where=high > hi)
    empty = low > high
    if empty.any():
        low[empty], high[empty] = high[empty], low[empty]
    return low, high


def _stored(z, dtype):
    """``z`` as stored in ``dtype``, in float64 (exact: every chosen value is one of ``dtype``'s)."""
    if np.dtype(dtype) == np.float64:
        return z
    return z.astype(dtype, copy=False).astype(np.float64)
