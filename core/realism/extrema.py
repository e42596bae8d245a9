"""Counting local extrema with the plateau definition of Lubiw & Stroud (Section 1).

A *plateau* is a maximal set of nodes of equal elevation connected by edges.  A plateau is a
*local minimum* [*maximum*] when every neighbour of it is higher [lower]; a plateau with no
neighbour at all (a flat connected component) is both, and counts as one extremum.  With
``boundary_drains=True`` (the hydrologists' convention) a plateau that touches the boundary of
the domain (a TIN's outer edges, a raster's edge or nodata) is open: water leaves through it, so
it is not a pit, and the terrain may rise beyond it, so it is not a peak either.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..compiled import twin
from .checks import node_values
from .graph import GridGraph, TerrainGraph, check_graph

_compiled = twin(__package__, "compiled_extrema")


@dataclass(frozen=True)
class Extrema:
    """The number of extreme plateaus of a terrain.

    Attributes
    ----------
    n_minima, n_maxima : int
        Minimum and maximum plateaus.
    n_extrema : int
        Plateaus that are a minimum or a maximum (a flat component counts once).
    """

    n_minima: int
    n_maxima: int
    n_extrema: int


def count_extrema(graph: TerrainGraph, z: ArrayLike, boundary_drains: bool = False) -> Extrema:
    """Count the local minimum and maximum plateaus of elevations ``z`` on ``graph``.

    A node with no equal neighbour is a plateau of its own, judged by its neighbours alone; the
    other plateaus are the connected components of the edges between equal nodes.

    Parameters
    ----------
    graph : GridGraph or EdgeGraph
    z : ndarray, shape (n,) or the raster's shape
        Elevations; only valid nodes are read.
    boundary_drains : bool
        Plateaus touching the boundary are neither minima nor maxima (see the module docstring).

    Returns
    -------
    Extrema

    Raises
    ------
    InputError
        If ``z`` is not one value per node or is NaN or infinite at a valid node.
    """
    z = node_values(z, "z", check_graph(graph).shape, None if graph.all_valid else graph.valid).astype(
        np.float64, copy=False
    )
    compiled = _compiled()
    if compiled is not None and isinstance(graph, GridGraph):
        n_minima, n_maxima, n_both = compiled.grid_extrema(graph, z, boundary_drains)
        return Extrema(n_minima=int(n_minima), n_maxima=int(n_maxima), n_extrema=int(n_minima + n_maxima - n_both))
    lower, higher, equal, a, b = graph.neighbour_comparison(z)
    single = graph.valid & ~equal
    if boundary_drains:
        single &= ~graph.boundary
    single_minimum, single_maximum = single & ~lower, single & ~higher
    n_minima, n_maxima = np.count_nonzero(single_minimum), np.count_nonzero(single_maximum)
    n_both = np.count_nonzero(single_minimum & single_maximum)
    flat = np.flatnonzero(equal)
    if len(flat):
        # Only flat nodes are looked up, so the other positions may hold anything.
        position = np.empty(graph.n, dtype=np.int32 if graph.n < 2**31 else np.int64)
        position[flat] = np.arange(len(flat))
        joined = coo_matrix((np.ones(len(a), dtype=np.int8), (position[a], position[b])), shape=(len(flat),) * 2)
        del position
        n_flat, label = connected_components(joined.tocsr(), directed=False)
        has_lower, has_higher = np.zeros(n_flat, dtype=bool), np.zeros(n_flat, dtype=bool)
        has_lower[label[lower[flat]]] = True
        has_higher[label[higher[flat]]] = True
        if boundary_drains:
            has_lower[label[graph.boundary[flat]]] = True
            has_higher[label[graph.boundary[flat]]] = True
        n_minima += np.count_nonzero(~has_lower)
        n_maxima += np.count_nonzero(~has_higher)
        n_both += np.count_nonzero(~has_lower & ~has_higher)
    return Extrema(n_minima=int(n_minima), n_maxima=int(n_maxima), n_extrema=int(n_minima + n_maxima - n_both))
