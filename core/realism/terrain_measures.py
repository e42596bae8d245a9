"""The four objectives of Lubiw & Stroud, measured on one terrain.

:func:`measure_terrain` reports every objective for a choice of elevations, whatever objective
chose them: local extrema (#1), coplanar patches and bends (#2), surface area (#3) and maximum
steepness (#4), so that results can say what the choice cost in the other measures.
"""

import math
import numbers
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from .checks import node_values
from .coplanar import count_patches
from .extrema import count_extrema
from .graph import TerrainGraph, check_graph
from .triangles import TinGeometry


@dataclass(frozen=True)
class TerrainMeasures:
    """Every objective of one terrain.

    Attributes
    ----------
    n_minima, n_maxima, n_extrema : int
        Local minimum and maximum plateaus (:func:`~.extrema.count_extrema`).
    patches, bends : int or None
        Coplanar patches and bends (:func:`~.coplanar.count_patches`); None without geometry.
    area : float or None
        Surface area of the triangles with an area, in squared length units (m² on a
        geographic CRS).
    max_slope_deg : float or None
        The steepest triangle's slope, in degrees.
    """

    n_minima: int
    n_maxima: int
    n_extrema: int
    patches: object = None
    bends: object = None
    area: object = None
    max_slope_deg: object = None


def measure_terrain(
    graph: TerrainGraph,
    z: ArrayLike,
    boundary_drains: bool = False,
    geometry: Optional[TinGeometry] = None,
    flat_tolerance: Optional[float] = None,
) -> TerrainMeasures:
    """The :class:`TerrainMeasures` of elevations ``z``.

    Parameters
    ----------
    graph : GridGraph or EdgeGraph
    z : ndarray
    boundary_drains : bool
        For the extrema (see :mod:`.extrema`).
    geometry : TinGeometry, optional
        The TIN's triangles, for patches, bends, area and slope.
    flat_tolerance : float, optional
        Vertical tolerance of coplanarity (:func:`~.coplanar.flat_tolerance`); needed with
        ``geometry``.

    Raises
    ------
    InputError
        If ``z`` is not one value per node or is NaN or infinite at a valid node, ``geometry``
        has another number of vertices than the graph has nodes, or ``flat_tolerance`` is
        missing, negative or not finite with ``geometry``.
    """
    valid = None if check_graph(graph).all_valid else graph.valid
    z = node_values(z, "z", graph.shape, valid).astype(np.float64, copy=False)
    if geometry is not None:
        if len(geometry.xy) != graph.n:
            raise InputError(
                f"the geometry has {len(geometry.xy)} vertices but the graph {graph.n} nodes: "
                "build both from the same TIN"
            )
        if not isinstance(flat_tolerance, numbers.Real) or not math.isfinite(flat_tolerance) or flat_tolerance < 0:
            raise InputError(
                f"with a geometry, flat_tolerance must be a finite number >= 0 of z units, got {flat_tolerance!r}; "
                "see coplanar.flat_tolerance"
            )
    extrema = count_extrema(graph, z, boundary_drains)
    if geometry is None:
        return TerrainMeasures(extrema.n_minima, extrema.n_maxima, extrema.n_extrema)
    gradients = geometry.gradients
    patches, bends = count_patches(len(gradients.corners), geometry.adjacency, z, flat_tolerance)
    steepest = float(gradients.steepness(z).max(initial=0.0))
    return TerrainMeasures(
        extrema.n_minima,
        extrema.n_maxima,
        extrema.n_extrema,
        patches=patches,
        bends=bends,
        area=float(gradients.surface(z).sum()),
        max_slope_deg=slope_degrees(steepest),
    )


def slope_degrees(steepness):
    """A gradient norm (rise over run) as a slope angle in degrees."""
    return float(np.degrees(np.arctan(steepness)))
