"""The graphs of the imprecise terrain model: raster grids and TIN vertex graphs.

Lubiw & Stroud (Section 1) and Gray et al. define plateaus and extrema on the vertices of a
triangulation "connected by edges"; a raster is the same model on its grid graph.  Both graphs
answer the same questions over all their edges at once (lowest neighbours, edges across labels,
neighbour comparisons), so that algorithms over them stay vectorized, and mark their *boundary*
nodes: a TIN vertex on an edge of only one triangle, or a raster cell on the raster's edge or
next to nodata.
"""

from concurrent.futures import ThreadPoolExecutor
from typing import Union

import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..batching import ranks_in_runs, threads
from ..errors import InputError
from .checks import check_count, check_triangles, real_array

# Neighbour offsets (row, col) listed once per undirected edge.
_OFFSETS = {4: ((0, 1), (1, 0)), 8: ((0, 1), (1, 0), (1, 1), (1, -1))}


class GridGraph:
    """The valid cells of a raster, each joined to its 4 or 8 neighbours.

    Parameters
    ----------
    valid : ndarray of bool, shape (rows, cols)
        Cells that hold data; the others are not nodes of any edge.
    connectivity : {4, 8}
        4: edges to the cells sharing a side; 8: also to the diagonal ones.

    Attributes
    ----------
    n : int
        Node ids are flat (row-major) cell indices ``0 .. rows * cols - 1``.
    valid : ndarray of bool, shape (n,)
    boundary : ndarray of bool, shape (n,)
        Valid cells on the raster's edge or with a nodata neighbour (in the same connectivity).
    all_valid : bool
        No nodata: masks by ``valid`` may be skipped.

    Raises
    ------
    InputError
        If ``valid`` is not a 2-D mask of True/False (or 0/1) with at least one valid cell, or
        the connectivity is not 4 or 8.
    """

    def __init__(self, valid, connectivity=8):
        if connectivity not in _OFFSETS:
            raise InputError(f"a raster is 4- or 8-connected, got connectivity {connectivity!r}")
        valid = _mask(valid, "valid")
        if valid.ndim != 2:
            raise InputError(f"valid has shape {valid.shape}: a raster's mask is a 2-D array (rows, cols)")
        if not valid.any():
            raise InputError(
                "valid has no True cell: a grid without valid cells has no node to choose; give a mask with at "
                "least one valid cell (False marks nodata)"
            )
        self.shape = valid.shape
        self.connectivity = connectivity
        self.n = valid.size
        self._valid2d = valid
        self.valid = valid.ravel()
        self.all_valid = bool(valid.all())
        padded = np.pad(valid, 1, constant_values=False)
        rows, cols = valid.shape
        all_neighbours_valid = np.ones_like(valid)
        for dr, dc in _OFFSETS[connectivity]:
            for sign in (1, -1):
                r, c = 1 + sign * dr, 1 + sign * dc
                all_neighbours_valid &= padded[r : r + rows, c : c + cols]
        self.boundary = (valid & ~all_neighbours_valid).ravel()

    def _pairs(self):
        """Per undirected offset, the slices of the first and second cell of each edge and the mask of
        edges between two valid cells."""
        rows, cols = self.shape
        for dr, dc in _OFFSETS[self.connectivity]:
            c0, c1 = max(0, -dc), cols - max(0, dc)
            first = (slice(0, rows - dr), slice(c0, c1))
            second = (slice(dr, rows), slice(c0 + dc, c1 + dc))
            yield first, second, self._valid2d[first] & self._valid2d[second]

    def lowest_neighbours(self, rank):
        """The smallest ``rank`` among each node and its neighbours (invalid nodes keep theirs)."""
        if self.all_valid:
            rank2d = rank.reshape(self.shape)
        else:
            rank2d = np.where(self._valid2d, rank.reshape(self.shape), np.iinfo(rank.dtype).max)
        best = rank2d.copy()
        for first, second, _ in self._pairs():
            np.minimum(best[first], rank2d[second], out=best[first])
            np.minimum(best[second], rank2d[first], out=best[second])
        if not self.all_valid:
            best = np.where(self._valid2d, best, rank.reshape(self.shape))
        return best.ravel()

    def cross_edges(self, label, key):
        """One function per offset computing ``(label_a, label_b, max(key_a, key_b))`` over its
        edges whose ends have different labels (both valid); independent, so they may run on
        threads at once (numpy releases the GIL in their loops)."""
        label2d, key2d = label.reshape(self.shape), key.reshape(self.shape)

        def part(first, second, both):
            la, lb = label2d[first], label2d[second]
            cross = both & (la != lb)
            return la[cross], lb[cross], np.maximum(key2d[first][cross], key2d[second][cross])

        return [lambda pair=pair: part(*pair) for pair in self._pairs()]

    def neighbour_comparison(self, z):
        """Per node, whether some neighbour is lower, higher or equal, and the equal edges."""
        z2d = z.reshape(self.shape)
        ids = np.arange(self.n, dtype=np.int64).reshape(self.shape)

        def compare(pair):
            first, second, both = pair
            za, zb = z2d[first], z2d[second]
            same = both & (za == zb)
            return both & (za < zb), both & (za > zb), same, ids[first][same], ids[second][same]

        # The offsets are compared on threads (numpy releases the GIL in its loops), the results
        # gathered on this one.
        lower, higher, equal = (np.zeros(self.shape, dtype=bool) for _ in range(3))
        equal_a, equal_b = [], []
        with ThreadPoolExecutor(max_workers=threads()) as pool:
            for (first, second, _), (below, above, same, a, b) in zip(self._pairs(), pool.map(compare, self._pairs())):
                higher[first] |= below
                lower[second] |= below
                lower[first] |= above
                higher[second] |= above
                equal[first] |= same
                equal[second] |= same
                equal_a.append(a)
                equal_b.append(b)
        return lower.ravel(), higher.ravel(), equal.ravel(), np.concatenate(equal_a), np.concatenate(equal_b)

    def neighbours(self, cells):
        """All ``(i, neighbour)`` pairs: ``neighbour`` is a valid neighbour of ``cells[i]``."""
        rows, cols = self.shape
        r, c = np.divmod(np.asarray(cells, dtype=np.int64), cols)
        which, found = [], []
        for dr, dc in _OFFSETS[self.connectivity]:
            for sign in (1, -1):
                nr, nc = r + sign * dr, c + sign * dc
                inside = (nr >= 0) & (nr < rows) & (nc >= 0) & (nc < cols)
                index = np.flatnonzero(inside)
                neighbour = nr[index] * cols + nc[index]
                keep = self.valid[neighbour]
                which.append(index[keep])
                found.append(neighbour[keep])
        return np.concatenate(which), np.concatenate(found)


class EdgeGraph:
    """A graph given by its edge list, such as the vertex graph of a TIN.

    Parameters
    ----------
    n : int
        Number of nodes; every node is valid.
    a, b : ndarray of int, shape (e,)
        The two ends of each undirected edge, each edge once.
    boundary : ndarray of bool, shape (n,)

    Attributes
    ----------
    shape : tuple
        ``(n,)``: arrays of node values have this shape.

    Raises
    ------
    InputError
        If there is no node, the edge ends differ in length, are not whole numbers or name a
        node outside ``0 .. n - 1``, or ``boundary`` is not one flag per node.
    """

    all_valid = True

    def __init__(self, n, a, b, boundary):
        self.n = check_count(n, "the number of nodes n", minimum=1)
        self.shape = (self.n,)
        self.a, self.b = _edge_ends(a, b, self.n)
        self.valid = np.ones(self.n, dtype=bool)
        self.boundary = _mask(boundary, "boundary")
        if self.boundary.shape != self.shape:
            raise InputError(f"boundary has shape {self.boundary.shape}: give one flag per node, shape {self.shape}")

    def n_components(self):
        """The number of connected parts (a TIN's separate pieces)."""
        adjacency = coo_matrix((np.ones(len(self.a)), (self.a, self.b)), shape=(self.n, self.n))
        return int(connected_components(adjacency, directed=False)[0])

    def lowest_neighbours(self, rank):
        """The smallest ``rank`` among each node and its neighbours."""
        best = rank.copy()
        np.minimum.at(best, self.a, rank[self.b])
        np.minimum.at(best, self.b, rank[self.a])
        return best

    def cross_edges(self, label, key):
        """As :meth:`GridGraph.cross_edges`, in one part."""

        def part():
            la, lb = label[self.a], label[self.b]
            cross = la != lb
            return la[cross], lb[cross], np.maximum(key[self.a[cross]], key[self.b[cross]])

        return [part]

    def neighbour_comparison(self, z):
        """Per node, whether some neighbour is lower, higher or equal, and the equal edges."""
        za, zb = z[self.a], z[self.b]
        lower, higher, equal = (np.zeros(self.n, dtype=bool) for _ in range(3))
        for near, zn, zf in ((self.a, za, zb), (self.b, zb, za)):
            lower[near[zf < zn]] = True
            higher[near[zf > zn]] = True
            equal[near[zf == zn]] = True
        same = za == zb
        return lower, higher, equal, self.a[same], self.b[same]

    def neighbours(self, cells):
        """All ``(i, neighbour)`` pairs: ``neighbour`` is a neighbour of ``cells[i]``."""
        distinct, first_of = np.unique(np.asarray(cells, dtype=np.int64), return_inverse=True)
        position = np.full(self.n, -1, dtype=np.int64)
        position[distinct] = np.arange(len(distinct))
        which, found = [], []
        for near, far in ((self.a, self.b), (self.b, self.a)):
            hit = np.flatnonzero(position[near] >= 0)
            which.append(position[near[hit]])
            found.append(far[hit])
        which, found = np.concatenate(which), np.concatenate(found)
        # Expand to every input position of each distinct cell.
        by_cell = np.argsort(first_of, kind="stable")
        starts = np.searchsorted(first_of[by_cell], np.arange(len(distinct)))
        counts = np.bincount(first_of, minlength=len(distinct))
        repeat = counts[which]
        offsets = ranks_in_runs(repeat)
        return by_cell[np.repeat(starts[which], repeat) + offsets], np.repeat(found, repeat)


def check_graph(graph):
    """Refuse anything but a :class:`GridGraph` or an :class:`EdgeGraph` (whose constructors check
    them: at least one valid node, edges between existing nodes)."""
    if not isinstance(graph, (GridGraph, EdgeGraph)):
        raise InputError(
            f"graph must be a GridGraph (a raster) or an EdgeGraph (see tin_graph for a TIN), got "
            f"{type(graph).__name__}"
        )
    return graph


def _mask(flags, name):
    """``flags`` as a bool array, or InputError unless they are True/False (or 0/1)."""
    flags = real_array(flags, name)
    if flags.dtype.kind != "b" and not np.all((flags == 0) | (flags == 1)):
        raise InputError(f"{name} must be a mask of True/False (or 0/1), got other values; give a boolean array")
    return flags.astype(bool, copy=False)


def _edge_ends(a, b, n):
    """The edge ends ``a``, ``b`` as int64 arrays of one length, each a node of ``0 .. n - 1``."""
    ends = []
    for end, name in ((a, "a"), (b, "b")):
        end = real_array(end, f"the edge ends {name}")
        if end.ndim != 1 or (end.size and end.dtype.kind not in "iu"):
            raise InputError(
                f"the edge ends {name} must be a 1-D array of node ids (integers), got shape "
                f"{end.shape} and dtype {end.dtype}"
            )
        if len(end) and (end.min() < 0 or end.max() >= n):
            raise InputError(f"the edge ends {name} name a node outside 0 .. {n - 1}; give ids of the {n} nodes")
        ends.append(end.astype(np.int64, copy=False))
    if len(ends[0]) != len(ends[1]):
        raise InputError(
            f"the edge ends a and b differ in length ({len(ends[0])} and {len(ends[1])}): give both ends of every edge"
        )
    return ends


#: The two kinds of terrain graph every realism function takes.
TerrainGraph = Union[GridGraph, EdgeGraph]


def tin_graph(n_vertices: int, triangles: ArrayLike) -> EdgeGraph:
    """The vertex graph of a triangulation: its edges, and its boundary vertices.

    Parameters
    ----------
    n_vertices : int
    triangles : ndarray of int, shape (m, 3)

    Returns
    -------
    EdgeGraph
        Boundary vertices are the ends of edges that belong to one triangle only.

    Raises
    ------
    InputError
        If there is no vertex, ``triangles`` is not an (m, 3) array of whole vertex ids, a
        triangle names a vertex that does not exist or repeats a vertex, or an edge belongs to
        more than two triangles (the triangles overlap or are duplicated).
    """
    n_vertices = check_count(n_vertices, "n_vertices", minimum=1)
    triangles = check_triangles(triangles, n_vertices)
    t = np.sort(triangles, axis=1)
    if np.any((t[:, 0] == t[:, 1]) | (t[:, 1] == t[:, 2])):
        raise InputError("a triangle repeats a vertex: it has no area; remove degenerate triangles")
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [0, 2]]])
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    if np.any(counts > 2):
        raise InputError(
            "an edge is shared by more than two triangles: the triangles overlap or are duplicated; "
            "give each triangle once, as a planar triangulation"
        )
    boundary = np.zeros(n_vertices, dtype=bool)
    boundary[unique[counts == 1].ravel()] = True
    return EdgeGraph(n_vertices, unique[:, 0], unique[:, 1], boundary)
