"""How far any TIN is from a DEM: the error at every valid cell centre, gaps and overlaps.

The TIN may come from this library or from any other tool, so nothing here trusts its
bookkeeping: the triangles are rasterized afresh onto the DEM's cell centres by the independent
evaluator (:func:`~..tin.evaluate.tin_at_cells`), which interpolates each triangle's vertex
elevations barycentrically, and every cell keeps what the triangles claiming it say.  The measured
quantity is the vertical distance ``Σ(x_p, y_p) − z_p`` of Agarwal & Suri's ε-approximation
condition (Section 1), signed: positive where the TIN lies above the DEM.
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..hints import IsCancelled
from ..sampling import DemGrid, grid_positions
from ..tin.evaluate import tin_at_cells

# Two triangles claiming one cell centre disagree when their elevations there differ by more than
# this fraction of the largest absolute elevation (at least 1 z unit): triangles sharing an edge
# agree on it up to rounding.
DISAGREEMENT = 1e-9


@dataclass(frozen=True)
class TinError:
    """The fit of a TIN to a DEM, measured at the DEM's cell centres.

    Attributes
    ----------
    error : ndarray of float64, shape (rows, cols)
        TIN − DEM at every valid cell centre that a triangle covers, in z units; NaN at nodata
        and uncovered cells.  Where triangles that disagree overlap, the larger deviation.
    surface : ndarray of float64, shape (rows, cols)
        The TIN's elevation at every cell centre it covers, valid or not (the mean of the lowest
        and highest claim where overlapping triangles disagree); NaN elsewhere.
    max_error : float
        Largest ``|error|``; 0 when no valid cell is covered.
    rmse, mean_error, p95_error : float
        Root mean square, mean (signed) and 95th percentile of ``|error|`` over covered valid
        cells; NaN when there is none.
    n_valid, n_covered, n_uncovered : int
        Valid cells; those inside or on a triangle; those outside every triangle.
    n_overlap : int
        Cells claimed by two or more triangles whose elevations there disagree.
    vertex_count, triangle_count : int
        Distinct vertices and triangles of the TIN.
    compression : float
        Valid cells per vertex.
    """

    error: np.ndarray
    surface: np.ndarray
    max_error: float
    rmse: float
    mean_error: float
    p95_error: float
    n_valid: int
    n_covered: int
    n_uncovered: int
    n_overlap: int
    vertex_count: int
    triangle_count: int
    compression: float

    def ramp_range(self, tolerance=None):
        """The span of the error raster's diverging colour ramp: ±ε (``tolerance``), or ± the
        largest error without one; None when that is 0 (the ramp is then left as written)."""
        limit = tolerance or self.max_error
        return (-limit, limit) if limit else None

    def named_results(self, n_non_triangles):
        """The numbers of the TIN error report by their result names, as the Processing algorithm
        and the command line return them; ``n_non_triangles`` is the features or parts of the
        TIN left out (the reader counts them, not the measure)."""
        return {
            "MAX_ERROR": self.max_error,
            "RMSE": self.rmse,
            "MEAN_ERROR": self.mean_error,
            "P95_ERROR": self.p95_error,
            "UNCOVERED_CELLS": self.n_uncovered,
            "OVERLAP_CELLS": self.n_overlap,
            "NON_TRIANGLES": n_non_triangles,
            "VERTEX_COUNT": self.vertex_count,
            "TRIANGLE_COUNT": self.triangle_count,
            "COMPRESSION": self.compression,
        }


def tin_from_corners(corners: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.int64], int]:
    """Vertices and triangles of a TIN given as the corners of each triangle.

    Parameters
    ----------
    corners : array_like, shape (m, 3, 3)
        ``x, y, z`` of the three corners of each triangle, e.g. read from a layer of triangle
        polygons; corners shared by neighbours are repeated.

    Returns
    -------
    vertices : ndarray of float64, shape (n, 3)
        The distinct corners.
    triangles : ndarray of int64, shape (k, 3)
        Vertex ids of the triangles with a non-zero area in ``x, y``.
    n_degenerate : int
        Triangles left out because their corners are collinear in ``x, y`` (they cover no area).

    Raises
    ------
    InputError
        If a coordinate is not finite.
    """
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 3, 3)
    if not np.isfinite(corners).all():
        raise InputError("a triangle has a coordinate that is not a finite number (NaN or infinite); fix or drop it")
    vertices, inverse = np.unique(corners.reshape(-1, 3), axis=0, return_inverse=True)
    triangles = inverse.reshape(-1, 3).astype(np.int64)
    u = corners[:, 1, :2] - corners[:, 0, :2]
    v = corners[:, 2, :2] - corners[:, 0, :2]
    flat = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0] == 0
    return vertices, triangles[~flat], int(np.count_nonzero(flat))


def measurable_tin(corners, n_non_triangles, layer_name):
    """The TIN of the triangles read from a layer as their ``corners`` (see :func:`tin_from_corners`),
    refused when none of them is one.

    Parameters
    ----------
    corners : array_like, shape (m, 3, 3)
    n_non_triangles : int
        The features or parts the reader left out (polygons that are not triangles, holes).
    layer_name : str
        The layer as the refusal names it ("the TIN layer", a path).

    Returns
    -------
    vertices, triangles
        As :func:`tin_from_corners`.
    n_non_triangles : int
        Every feature or part left out: ``n_non_triangles`` and the collinear triangles.

    Raises
    ------
    InputError
        If no triangle is left.
    """
    vertices, triangles, n_degenerate = tin_from_corners(corners)
    n_non_triangles += n_degenerate
    if len(triangles) == 0:
        raise InputError(
            f"{layer_name} holds no triangle: none of its {n_non_triangles} features or parts is a triangle with "
            "three distinct, non-collinear corners; give a layer of triangles"
        )
    return vertices, triangles, n_non_triangles


def check_single_valued(vertices):
    """Refuse vertices (n x 3) that share ``x, y`` with different ``z``, as
    :func:`tin_from_corners` gives them for triangles that disagree at a shared corner."""
    _, counts = np.unique(vertices[:, :2], axis=0, return_counts=True)
    if np.any(counts > 1):
        raise InputError(
            f"{int(np.sum(counts > 1))} points of the TIN carry two or more elevations (duplicate x, y with "
            "different z): its triangles disagree there; give a TIN whose neighbouring triangles share corners"
        )


def measure_tin(
    grid: DemGrid, vertices: ArrayLike, triangles: ArrayLike, is_cancelled: Optional[IsCancelled] = None
) -> TinError:
    """Measure a TIN against every valid cell centre of a DEM.

    Parameters
    ----------
    grid : DemGrid
        The DEM; it is not modified.
    vertices : array_like, shape (n, 3)
        World ``x, y, z`` of the vertices, in the DEM's CRS; anywhere, not only at cell centres.
    triangles : array_like of int, shape (m, 3)
        Vertex ids, either orientation, non-zero area (see :func:`tin_from_corners`).
    is_cancelled : callable() -> bool, optional
        Polled between batches; True raises :class:`~..errors.Cancelled`.

    Returns
    -------
    TinError

    Raises
    ------
    InputError
        If the TIN has no triangle, a triangle names a missing vertex, or the TIN and the DEM do
        not overlap.
    """
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if len(triangles) == 0:
        raise InputError("the TIN has no triangle: give a layer of triangle polygons")
    if triangles.min() < 0 or triangles.max() >= len(vertices):
        raise InputError(f"a triangle names a vertex that does not exist (ids must be in 0..{len(vertices) - 1})")
    cols, rows = grid_positions(grid.geotransform, vertices[:, 0], vertices[:, 1])
    shape = grid.shape
    used = np.unique(triangles)
    if (
        cols[used].max() < -0.5
        or cols[used].min() > shape[1] - 0.5
        or rows[used].max() < -0.5
        or rows[used].min() > shape[0] - 0.5
    ):
        raise InputError(
            "the TIN and the DEM do not overlap: check that both are in the same CRS (or that the TIN's "
            "CRS is set right) and that the TIN was made for this DEM"
        )

    lowest = np.full(grid.z.size, np.inf)
    highest = np.full(grid.z.size, -np.inf)
    claims = np.zeros(grid.z.size, dtype=np.int64)
    for _, cell, surface in tin_at_cells(cols, rows, vertices[:, 2], triangles, shape, is_cancelled):
        order = np.argsort(cell, kind="stable")
        cell, surface = cell[order], surface[order]
        starts = np.flatnonzero(np.diff(cell, prepend=-1))
        unique = cell[starts]
        lowest[unique] = np.minimum(lowest[unique], np.minimum.reduceat(surface, starts))
        highest[unique] = np.maximum(highest[unique], np.maximum.reduceat(surface, starts))
        claims[unique] += np.diff(np.append(starts, len(cell)))

    covered = claims > 0
    z = grid.z.ravel()
    valid = grid.valid.ravel()
    scale = DISAGREEMENT * max(1.0, float(np.abs(vertices[used, 2]).max()), float(np.abs(z[valid]).max(initial=0.0)))
    n_overlap = int(np.count_nonzero((claims > 1) & (highest - lowest > scale)))
    surface = np.full(grid.z.size, np.nan)
    surface[covered] = 0.5 * (lowest[covered] + highest[covered])
    # Where overlapping triangles disagree, report the larger of the two deviations.
    measured = covered & valid
    below, above = lowest[measured] - z[measured], highest[measured] - z[measured]
    values = np.where(np.abs(above) >= np.abs(below), above, below)
    error = np.full(grid.z.size, np.nan)
    error[measured] = values
    magnitude = np.abs(values)
    n_valid = int(np.count_nonzero(valid))
    vertex_count = len(used)
    return TinError(
        error=error.reshape(shape),
        surface=surface.reshape(shape),
        max_error=float(magnitude.max(initial=0.0)),
        rmse=float(np.sqrt(np.mean(values**2))) if values.size else float("nan"),
        mean_error=float(values.mean()) if values.size else float("nan"),
        p95_error=float(np.percentile(magnitude, 95)) if values.size else float("nan"),
        n_valid=n_valid,
        n_covered=int(values.size),
        n_uncovered=n_valid - int(values.size),
        n_overlap=n_overlap,
        vertex_count=vertex_count,
        triangle_count=len(triangles),
        compression=n_valid / vertex_count,
    )
