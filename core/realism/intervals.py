"""Elevation intervals: the imprecise terrain model of Lubiw & Stroud (Section 1).

Each vertex (or raster cell) has a precise position and an elevation known only to lie in an
interval [lo, hi].  :class:`Intervals` holds them, checked once; three sources build them: a
constant ±δ, a per-node uncertainty (a raster band of ±, or separate lo/hi bands), and the
*slack* of an ε-TIN, the room each vertex has before the TIN leaves its tolerance.
"""

import math
from dataclasses import InitVar, dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..dem_options import check_tolerance
from ..errors import InputError
from .checks import check_count, check_finite, check_order, check_triangles, real_array


@dataclass(frozen=True)
class Intervals:
    """Elevation intervals ``lo <= z <= hi``, one per node, in z units (read-only arrays).

    ``copy=False`` adopts float64 arrays that nobody else holds (made for the intervals) instead
    of copying them; the builders below use it.

    Raises
    ------
    InputError
        If the arrays differ in shape, hold NaN or infinite bounds, or some lo exceeds its hi.
    """

    lo: np.ndarray
    hi: np.ndarray
    copy: InitVar[bool] = True

    def __post_init__(self, copy):
        adopt = np.array if copy else np.asarray
        lo, hi = (
            adopt(real_array(bound, name), dtype=np.float64) for bound, name in ((self.lo, "lo"), (self.hi, "hi"))
        )
        if lo.shape != hi.shape:
            raise InputError(f"lower and upper bounds differ in shape: {lo.shape} and {hi.shape}")
        for bound, name in ((lo, "lo"), (hi, "hi")):
            check_finite(bound, name, fix="give every node finite bounds")
        check_order(lo, hi)
        lo.setflags(write=False)
        hi.setflags(write=False)
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @property
    def width(self):
        return self.hi - self.lo

    def contains(self, z):
        """Whether every ``z`` lies in its interval."""
        z = np.asarray(z, dtype=np.float64)
        return bool(np.all((z >= self.lo) & (z <= self.hi)))

    def clip(self, z):
        return np.clip(np.asarray(z, dtype=np.float64), self.lo, self.hi)


def constant_intervals(z: NDArray[np.floating[Any]], delta: float) -> Intervals:
    """``[z - δ, z + δ]`` for every node; δ >= 0 in z units."""
    delta = float(delta)
    if not math.isfinite(delta) or delta < 0:
        raise InputError(f"the uncertainty ±δ must be a finite number >= 0 of z units, got {delta!r}")
    z = _elevations(z)
    return Intervals(z - delta, z + delta, copy=False)


def uncertainty_intervals(z: ArrayLike, uncertainty: ArrayLike, valid: Optional[ArrayLike] = None) -> Intervals:
    """``[z - u, z + u]`` with a per-node uncertainty ``u`` (e.g. a raster band of ±).

    Parameters
    ----------
    z, uncertainty : ndarray of the same shape
    valid : ndarray of bool, optional
        Nodes whose bounds matter; elsewhere (nodata) the interval is ``[z, z]``.

    Raises
    ------
    InputError
        If the shapes differ (an uncertainty raster on another grid: resample it onto the DEM's
        grid), or a valid node's elevation or uncertainty is NaN or infinite, or its uncertainty
        is negative.
    """
    u = real_array(uncertainty, "the uncertainty").astype(np.float64, copy=False)
    z = real_array(z, "z").astype(np.float64, copy=False)
    if u.shape != z.shape:
        raise InputError(
            f"the uncertainty has shape {u.shape} but the elevations {z.shape}: an uncertainty raster "
            "must be on the DEM's grid; resample it to the DEM first (e.g. with gdalwarp or QGIS's "
            '"Align rasters")'
        )
    if valid is None:
        valid = np.ones(z.shape, dtype=bool)
    else:
        valid = real_array(valid, "valid").astype(bool)
        if valid.shape != z.shape:
            raise InputError(f"valid has shape {valid.shape} but the elevations {z.shape}: give one flag per node")
    check_finite(z, "z", valid)
    check_finite(u, "the uncertainty", valid, fix="fill them or mark them nodata")
    negative = valid & (u < 0)
    if negative.any():
        raise InputError(
            f"{int(negative.sum())} cell(s) have a negative uncertainty (smallest {u[negative].min():g}); "
            "an uncertainty is a ± half-width >= 0"
        )
    u = np.where(valid, u, 0.0)
    return Intervals(z - u, z + u, copy=False)


def grid_uncertainty_intervals(grid, uncertainty):
    """:func:`uncertainty_intervals` of the DEM ``grid`` with the ± of each cell in the grid
    ``uncertainty`` (both :class:`~..sampling.DemGrid`), a raster on the same grid whose nodata
    cells hold no ±.

    Raises
    ------
    InputError
        If ``uncertainty`` has another size or geotransform than ``grid`` (resample it onto the
        DEM's grid), or for what :func:`uncertainty_intervals` refuses.
    """
    if uncertainty.shape != grid.shape or not np.allclose(uncertainty.geotransform, grid.geotransform):
        raise InputError(
            f"the uncertainty raster is on another grid ({uncertainty.shape[1]} x {uncertainty.shape[0]} cells, "
            f"geotransform {uncertainty.geotransform}) than the DEM ({grid.shape[1]} x {grid.shape[0]}, "
            f"{grid.geotransform}): resample it onto the DEM's grid first, e.g. with Warp (reproject) using the "
            "DEM's extent and cell size"
        )
    return uncertainty_intervals(grid.z, np.where(uncertainty.valid, uncertainty.z, np.nan), grid.valid)


def tin_slack(
    n_vertices: int, triangles: ArrayLike, triangle_max_error: ArrayLike, tolerance: float
) -> NDArray[np.float64]:
    """The slack s_v of each vertex of an ε-TIN: how far its elevation may move, either way,
    while the TIN stays within ε of every sample.

    Parameters
    ----------
    n_vertices : int
    triangles : ndarray of int, shape (m, 3)
    triangle_max_error : ndarray, shape (m,)
        Largest ``|TIN - DEM|`` over the valid samples inside or on each triangle, from the
        independent evaluator (:func:`~..tin.evaluate.evaluate_tin`).
    tolerance : float
        ε, in z units.

    Returns
    -------
    ndarray of float64, shape (n,)
        ``s_v = min over the samples p in the star of v of (ε - |e_p|)``, that is ε minus the
        largest error of the triangles around v (ε for a vertex in no triangle).

    Notes
    -----
    Why any choice inside every box keeps the bound.  A sample p lies in a triangle with
    vertices i, j, k and barycentric weights λ_i, λ_j, λ_k >= 0 summing to 1, so the TIN there
    changes by Σ λ_v Δz_v when the vertices move by Δz_v.  p is in the star of each of the three,
    so |Δz_v| <= s_v <= ε - |e_p|, and |TIN'(p) - z_p| <= |e_p| + Σ λ_v |Δz_v|
    <= |e_p| + (ε - |e_p|) Σ λ_v = ε.  The weight w of a general bound s_v = min (ε - |e_p|) / w is
    therefore 1: no smaller slack is needed, and a larger one fails at a sample next to v with
    λ_v near 1.

    Raises
    ------
    InputError
        If a triangle is already farther than ε from a sample (the TIN was not built within ε),
        the triangles name vertices that do not exist, or the errors are not one finite value
        >= 0 per triangle.
    """
    tolerance = check_tolerance(tolerance)
    n_vertices = check_count(n_vertices, "n_vertices")
    triangles = check_triangles(triangles, n_vertices)
    error = real_array(triangle_max_error, "triangle_max_error").astype(np.float64, copy=False)
    if error.shape != (len(triangles),):
        raise InputError(
            f"triangle_max_error has shape {error.shape} but there are {len(triangles)} triangles: give one "
            "error per triangle (the evaluator's triangle_max_error)"
        )
    check_finite(error, "triangle_max_error", fix="measure every triangle with the evaluator")
    if np.any(error < 0):
        raise InputError(
            "triangle_max_error holds a negative error: it is a largest |TIN - DEM|, >= 0; measure it "
            "with the evaluator"
        )
    if error.size and error.max() > tolerance:
        raise InputError(
            f"the TIN is {error.max():g} from the DEM somewhere, more than ε = {tolerance:g}: it has no "
            "slack; give the tolerance it was built with, or a larger one"
        )
    worst = np.zeros(n_vertices)
    for corner in range(3):
        np.maximum.at(worst, triangles[:, corner], error)
    return tolerance - worst


def slack_intervals(
    z: NDArray[np.floating[Any]], triangles: ArrayLike, triangle_max_error: ArrayLike, tolerance: float
) -> Intervals:
    """``[z_v - s_v, z_v + s_v]`` with the slack of :func:`tin_slack`."""
    z = _elevations(z)
    if z.ndim != 1:
        raise InputError(f"z has shape {z.shape}: give the TIN's vertex elevations, one per vertex, as a 1-D array")
    slack = tin_slack(len(z), triangles, triangle_max_error, tolerance)
    return Intervals(z - slack, z + slack, copy=False)


def _elevations(z):
    """The reference elevations of an interval source as float64, finite."""
    z = real_array(z, "z").astype(np.float64, copy=False)
    check_finite(z, "z", fix="give every node a finite elevation")
    return z
