"""Fewest local minima (or maxima) inside elevation intervals: Gray et al.'s optimum on any graph.

Gray, Kammer, Löffler & Silveira, *Removing Local Extrema from Imprecise Terrains* (Computational
Geometry 45, 2012), show that the minima alone (or the maxima alone) of an imprecise terrain can be
minimised exactly in O(n log n) time, although both together are NP-hard.  This module computes
that optimum on a TIN's vertex graph or a raster's grid graph, vectorized with scipy, and chooses
elevations that change the given reference surface little.

The optimum (minima; maxima are the mirror image).  For a node v with interval [l_v, u_v], let
C_v be the connected component containing v of the nodes whose lower bound is at most u_v.  In
any terrain chosen from the intervals, v has a non-increasing path to a minimum plateau; along it
every elevation lies in [l, u_v], so the path and that plateau stay inside C_v.  The C_v form a
laminar family (components of the sublevel sets of l), so disjoint minimal members of the family
each hold a distinct minimum, and the number of minimal members is a lower bound.  It is reached:
put one *outlet* in each minimal member; every C_v contains a minimal member, hence an outlet,
and the *drain level* d_v = min over paths from v to an outlet of the largest l on the path
(the bottleneck, or minimax, distance) is at most u_v; filling the lower bounds to their drain
levels leaves minima only at the outlets.  The minimal members are found by a sweep of the
sublevel sets in increasing level (union-find over edges sorted by max(l_a, l_b), a query for v
at level u_v): a query whose component holds no outlet yet opens one.  This is Gray et al.'s
sweep; with ``boundary_drains`` the boundary nodes are outlets from the start.

Vectorized.  Each node is joined to its lowest neighbour (steepest descent in the order of l,
ties broken once and for all); the trees of that forest are *basins*, and each basin keeps only
its lowest edge (pass) to every adjacent basin.  A path's largest l is unchanged by this
reduction (inside a basin a node descends to the bottom without climbing), so bottleneck
distances, and the sweep, run on the far smaller basin graph: scipy's minimum spanning tree
(Kruskal in C) and a breadth-first order give the drain levels, pointer jumping propagates them.
Only the sweep is a Python loop, over the passes between basins still cut off from the boundary.
A surface lowered along drain paths keeps the basins (its forest still descends), and only the
passes next to lowered nodes are updated.

Compiled.  On a raster, when numba is installed (:mod:`..compiled`), :mod:`.compiled_flooding`
computes the same surface and outlets, bit for bit, in loops that compare cells by their keys
instead of sorting them, in less than half the time and working memory of this numpy path.

The chosen surface.  Any surface z in the intervals with no minimum outside the outlets is
optimal; among them the result stays close to the reference ``start`` s (clipped into its
interval): z = fill(g), the lowest surface above g that drains to the outlets, where g = s except
on the drain paths of the nodes whose fill of s would rise above their upper bound; along those
paths g is lowered (never below l) to that bound, which breaches the rim of a depression that is
too deep to fill.  Proof that z lies in the intervals: z ≥ g ≥ l; for a node whose fill of s is
at most u_v, z_v ≤ fill(s)_v ≤ u_v because g ≤ s; for the others, g ≤ u_v along a path to an
outlet, so z_v ≤ u_v.
"""

import sys
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree

from ..batching import threads
from ..compiled import twin
from ..errors import InputError, check_cancelled
from ..hints import IsCancelled
from .checks import node_bounds, node_values
from .graph import GridGraph, TerrainGraph, check_graph

# The sort of node keys runs on threads in parts of at least this many keys (see _sort): smaller
# parts cost the threads more than they save.
MIN_SORT_PART = 1 << 19

_compiled = twin(__package__, "compiled_flooding")


def fewest_minima(
    graph: TerrainGraph,
    lo: ArrayLike,
    hi: ArrayLike,
    start: Optional[ArrayLike] = None,
    boundary_drains: bool = False,
    is_cancelled: Optional[IsCancelled] = None,
) -> tuple[NDArray[np.floating[Any]], NDArray[np.int64]]:
    """Elevations inside ``[lo, hi]`` with the fewest local minimum plateaus (Gray et al.).

    Parameters
    ----------
    graph : GridGraph or EdgeGraph
    lo, hi : ndarray, shape (n,)
        Interval bounds of the valid nodes, lo <= hi, in z units.  When both are float32 the
        work is done in float32 (half the memory traffic) and ``start`` is rounded to it.
    start : ndarray, shape (n,), optional
        Reference elevations the result should stay close to (default: interval midpoints).
    boundary_drains : bool
        Boundary nodes drain out of the domain and are never counted as minima.
    is_cancelled : callable() -> bool, optional
        Polled between stages; True raises :class:`~..errors.Cancelled`.

    Returns
    -------
    z : ndarray of float64 (float32 for float32 bounds), shape (n,)
        Chosen elevations, inside their intervals on valid nodes (invalid nodes keep ``start``,
        clipped and in the bounds' type).
    outlets : ndarray of int64
        The nodes chosen as the minima that no choice can avoid, one per minimal component; their
        count (plus nothing on the boundary when it drains) is the optimum number of minima.

    Raises
    ------
    InputError
        If ``lo``, ``hi`` or ``start`` is not one value per node, is NaN or infinite at a valid
        node, or some valid node has lo > hi.
    """
    return minima_sweep(graph, *_checked(graph, lo, hi, start), boundary_drains, is_cancelled)


def fewest_maxima(
    graph: TerrainGraph,
    lo: ArrayLike,
    hi: ArrayLike,
    start: Optional[ArrayLike] = None,
    boundary_drains: bool = False,
    is_cancelled: Optional[IsCancelled] = None,
) -> tuple[NDArray[np.floating[Any]], NDArray[np.int64]]:
    """The mirror image of :func:`fewest_minima`: the fewest local maximum plateaus (Gray et al.)."""
    return maxima_sweep(graph, *_checked(graph, lo, hi, start), boundary_drains, is_cancelled)


def _checked(
    graph: TerrainGraph, lo: ArrayLike, hi: ArrayLike, start: Optional[ArrayLike]
) -> tuple[NDArray[np.floating[Any]], NDArray[np.floating[Any]], Optional[NDArray[np.floating[Any]]]]:
    """The inputs of :func:`fewest_minima` checked: flat bounds of one float type, and ``start``."""
    valid = None if check_graph(graph).all_valid else graph.valid
    lo, hi = node_bounds(lo, hi, graph.shape, valid)
    return lo, hi, None if start is None else node_values(start, "start", graph.shape, valid)


def minima_sweep(graph, lo, hi, start=None, boundary_drains=False, is_cancelled=None):
    """:func:`fewest_minima` on checked inputs (flat bounds of one float type, lo <= hi): the
    work, for callers that checked them once."""
    s = (lo + hi) / 2 if start is None else np.array(start, dtype=lo.dtype).ravel()
    np.maximum(s, lo, out=s)  # np.clip, twice as fast on numpy 1.24
    np.minimum(s, hi, out=s)
    compiled = _compiled()
    if compiled is not None and isinstance(graph, GridGraph):
        return compiled.grid_minima_sweep(graph, lo, hi, s, boundary_drains, is_cancelled)
    drains = graph.boundary if boundary_drains else np.zeros(graph.n, dtype=bool)

    # The surface's order usually orders lo too (it does for a constant ±: rounding keeps the
    # order), and then both share one set of basins.
    surface = _Basins(graph, s)
    lower = _Basins(graph, lo, like=surface)
    check_cancelled(is_cancelled)
    outlets = _necessary_outlets(lower, hi, drains)
    outlet_mask = drains.copy()
    outlet_mask[outlets] = True
    check_cancelled(is_cancelled)

    filled = surface.fill(outlet_mask)
    too_high = filled > hi
    if not graph.all_valid:
        too_high &= graph.valid
    if too_high.any():
        check_cancelled(is_cancelled)
        cells, cap = lower.drain_path_caps(outlet_mask, too_high, hi)
        g = s.copy()
        g[cells] = np.maximum(lo[cells], np.minimum(s[cells], cap))
        filled = surface.lowered(g, cells).fill(outlet_mask)
    z = filled if graph.all_valid else np.where(graph.valid, filled, s)
    return z, outlets


def maxima_sweep(graph, lo, hi, start=None, boundary_drains=False, is_cancelled=None):
    """:func:`fewest_maxima` on checked inputs, as :func:`minima_sweep`."""
    mirrored = None if start is None else -np.asarray(start).ravel().astype(lo.dtype, copy=False)
    z, outlets = minima_sweep(graph, -hi, -lo, mirrored, boundary_drains, is_cancelled)
    return -z, outlets


def fill(graph, h, outlets):
    """The lowest surface above ``h`` in which every node drains to an ``outlets`` node.

    ``fill(h)_v`` is the bottleneck distance from v to the outlets: the smallest, over paths,
    of the largest ``h`` on the path (a priority-flood fill computed without a priority queue).
    """
    return _Basins(graph, np.asarray(h, dtype=np.float64).ravel()).fill(np.asarray(outlets, dtype=bool))


class _Basins:
    """Steepest-descent basins of a surface ``h`` on a graph, and their reduced graph.

    Nodes are ordered by ``h`` (ties in any fixed way); each valid
    node points to its lowest neighbour when that one comes earlier, and the trees of this
    descent forest are the basins.  ``edges`` keeps, for every pair of adjacent basins, the edge
    whose higher end comes earliest in the order: the *pass* between them.
    """

    def __init__(self, graph, h, like=None):
        self.graph = graph
        self.h = h
        sorted_h = None if like is None else h[like.node_of_rank]
        if like is not None and _non_decreasing(sorted_h):
            # Same order, same forest and same reduced graph: only the values differ.
            self._share_basins(like)
            self.node_of_rank, self.rank, self.pass_cell = like.node_of_rank, like.rank, like.pass_cell
            self.forest = None
            u, v, _ = like.edges
            self.edges = (u, v, h[self.pass_cell])  # the same passes, at this surface's heights
            return
        valid = graph.valid
        # Node ids and ranks in int32 when they fit: half the memory traffic of int64.
        index_type = np.int32 if graph.n < 2**31 else np.int64
        # Any order consistent with h will do: ties need not follow node ids.  Starting from the
        # order of a similar surface, the stable sort (a merge sort) has little left to do.
        if like is None:
            order = _order(h, None if graph.all_valid else np.flatnonzero(valid), index_type)
        else:
            order = like.node_of_rank[np.argsort(sorted_h, kind="stable")]
        del sorted_h
        self.node_of_rank = order
        rank = np.full(graph.n, -1, dtype=index_type)
        rank[order] = np.arange(len(order), dtype=index_type)
        self.rank = rank
        lowest = graph.lowest_neighbours(rank)
        if graph.all_valid:
            self.parent = order[lowest]
        else:
            self.parent = np.where(valid, order[np.maximum(lowest, 0)], np.arange(graph.n, dtype=index_type))
        del lowest
        root = _roots(self.parent)
        self.bottom = np.flatnonzero(valid & (root == np.arange(graph.n)))
        self.k = len(self.bottom)
        basin_of_bottom = np.full(graph.n, -1, dtype=index_type)
        basin_of_bottom[self.bottom] = np.arange(self.k, dtype=index_type)
        # Invalid nodes are roots of their own, never bottoms: their label is -1.
        self.label = basin_of_bottom[root]
        del root, basin_of_bottom
        self.edges = self._reduce()
        self.forest = None  # see _spanning_edges

    def _share_basins(self, other):
        """Take the descent forest and the basins of ``other``, a surface with the same ones."""
        self.parent, self.bottom, self.k, self.label = other.parent, other.bottom, other.k, other.label

    def lowered(self, g, cells):
        """These basins for a surface ``g`` that equals ``h`` except at the valid nodes
        ``cells``.  When g <= h there and g still descends along the forest (each parent no
        higher than its child), only the passes next to lowered nodes change, and a pass can
        only get lower, so each pair's new height is the least of its old one and of its edges
        at a lowered node.  Otherwise the basins of ``g`` are built afresh."""
        if np.any(g[cells] > self.h[cells]) or np.any(g[self.parent[cells]] > g[cells]):
            return _Basins(self.graph, g, like=self)
        # A copy built here, not by __init__: nothing is computed again.
        lowered = _Basins.__new__(_Basins)
        lowered.graph = self.graph
        lowered._share_basins(self)
        lowered.h, lowered.rank, lowered.node_of_rank = g, None, None
        changed = cells[g[cells] < self.h[cells]]
        which, neighbour = self.graph.neighbours(changed)
        a = changed[which]
        la, lb = self.label[a].astype(np.int64), self.label[neighbour].astype(np.int64)
        cross = la != lb
        a, b, la, lb = a[cross], neighbour[cross], la[cross], lb[cross]
        height = np.maximum(g[a], g[b])
        u, v, w = self.edges
        position = np.searchsorted(u * (self.k + 1) + v, np.minimum(la, lb) * (self.k + 1) + np.maximum(la, lb))
        w = w.copy()
        np.minimum.at(w, position, height)
        improved = height == w[position]
        cell = self.pass_cell.copy()
        cell[position[improved]] = np.where(g[a] >= g[b], a, b)[improved]
        lowered.edges, lowered.pass_cell = (u, v, w), cell
        lowered.forest = self.forest
        if self.forest is not None:
            pairs, to_root = self.forest
            lowered.forest = np.union1d(pairs, position[height < self.edges[2][position]]), to_root
        return lowered

    def same_order(self, h):
        """Whether ``h`` is non-decreasing along this order, so that the basins serve it too."""
        return _non_decreasing(h[self.node_of_rank])

    def _reduce(self):
        """The pass between each pair of adjacent basins, sorted by pair: arrays ``u < v``
        (basins) and ``w`` (the pass's height, max of its two ends); ``pass_cell`` is set to the
        pass's higher end."""
        label, rank, k = self.label, self.rank, self.k
        # One sortable uint64 per edge, the pair above the rank of the higher end, when it fits.
        shift = max(len(self.node_of_rank) - 1, 1).bit_length()
        packed = (k + 1) * (k + 1) < 2 ** (64 - shift)

        def pass_keys(cross_edges):
            la, lb, w = cross_edges()
            key = np.minimum(la, lb).astype(np.int64)
            key *= k + 1
            key += np.maximum(la, lb)
            del la, lb
            # Neighbouring edges along a basin border repeat a pair: keep each run's lowest pass.
            run = _run_starts(key)
            key, w = key[run], np.minimum.reduceat(w, run).astype(np.int64)
            if not packed:
                return key, w
            key = key.view(np.uint64)
            key <<= np.uint64(shift)
            key |= w.view(np.uint64)
            return key

        parts = self.graph.cross_edges(label, rank)
        with ThreadPoolExecutor(max_workers=threads()) as pool:
            parts = list(pool.map(pass_keys, parts))
        if not parts:
            self.pass_cell = np.empty(0, np.int64)
            return np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0)
        if packed:
            combined = np.concatenate(parts)
            del parts
            _sort(combined)
            key = (combined >> np.uint64(shift)).view(np.int64)
            combined &= np.uint64((1 << shift) - 1)
            w = combined.view(np.int64)
        else:
            key = np.concatenate([p[0] for p in parts])
            w = np.concatenate([p[1] for p in parts])
            order = np.lexsort((w, key))
            key, w = key[order], w[order]
        first = _run_starts(key)
        key, w = key[first], w[first]
        u, v = np.divmod(key, k + 1)
        self.pass_cell = self.node_of_rank[w].astype(np.int64)
        return u, v, self.h[self.pass_cell]

    def _with_outlets(self, outlet_mask):
        """The reduced graph plus a root node ``k`` joined to each basin holding an outlet, by its
        lowest outlet: ``(u, v, w, cell)``, ``cell`` being each edge's pass cell (the outlet for
        the root's edges)."""
        k = self.k
        outlets = np.flatnonzero(outlet_mask & self.graph.valid)
        outlets = outlets[np.lexsort((self.h[outlets], self.label[outlets]))]
        first = outlets[_run_starts(self.label[outlets])]
        basins = self.label[first].astype(np.int64)
        u, v, w = self.edges
        return (
            np.concatenate([u, basins]),
            np.concatenate([v, np.full(len(basins), k)]),
            np.concatenate([w, self.h[first]]),
            np.concatenate([self.pass_cell, first]),
        )

    def _spanning_edges(self, outlet_mask):
        """The edges (with the root's) and the indices of those in a minimum spanning forest.

        Once a forest is known (``forest``: its basin pairs, the pairs lowered since, and the
        height of each basin's edge to the root), only those pairs and the root's edges are
        candidates while no root edge is gone or higher: a minimum spanning forest of a graph
        with edges added or lowered lies in the old forest plus those edges (an edge left out
        is the highest on its cycle in the forest, and stays so).
        """
        k = self.k
        edges = self._with_outlets(outlet_mask)
        n_pairs = len(self.edges[0])
        to_root = np.full(k, np.inf)
        to_root[edges[0][n_pairs:]] = edges[2][n_pairs:]
        candidates = None
        if self.forest is not None and np.all(to_root <= self.forest[1]):
            candidates = np.concatenate([self.forest[0], np.arange(n_pairs, len(edges[0]))])
        u, v, w = (array if candidates is None else array[candidates] for array in edges[:3])
        # scipy wants positive weights: the ranks of the heights (one edge per pair of nodes).
        rank = np.empty(len(w))
        rank[_stable_argsort(w)] = np.arange(1, len(w) + 1)
        graph = coo_matrix((rank, (u, v)), shape=(k + 1, k + 1)).tocsr()
        tree = minimum_spanning_tree(graph).tocoo()
        key = u * (k + 1) + v
        # Unique keys in sorted runs (the basin pairs, the root's edges): a merge sort is linear.
        by_key = np.argsort(key, kind="stable")
        a, b = np.minimum(tree.row, tree.col).astype(np.int64), np.maximum(tree.row, tree.col).astype(np.int64)
        spanning = by_key[np.searchsorted(key[by_key], a * (k + 1) + b)]
        if candidates is not None:
            spanning = candidates[spanning]
        self.forest = np.sort(spanning[spanning < n_pairs]), to_root
        return edges, spanning

    def _drain_tree(self, outlet_mask, spanning=None):
        """The minimum spanning tree of the reduced graph with its root, hung from the root
        (``spanning``: the result of :meth:`_spanning_edges` for these outlets, if at hand).

        Returns ``parent`` (basin -> parent basin; the root is ``k``), ``level`` (height of the
        highest pass on the way to the root), ``edge`` (index of the edge to the parent) and the
        edge arrays.

        A basin that cannot reach any outlet has the root as parent, an infinite level and
        edge -1.
        """
        k = self.k
        edges, spanning = spanning or self._spanning_edges(outlet_mask)
        u, v = edges[0][spanning], edges[1][spanning]
        tree = coo_matrix(
            (np.ones(2 * len(u)), (np.concatenate([u, v]), np.concatenate([v, u]))), shape=(k + 1, k + 1)
        ).tocsr()
        _, predecessor = breadth_first_order(tree, k, directed=False, return_predecessors=True)
        parent = predecessor[:k].astype(np.int64)
        reached = parent >= 0
        # Each basin's edge to its parent, found among the spanning edges by its key.
        key = u * (k + 1) + v
        by_key = np.argsort(key, kind="stable")  # unique keys, in runs
        child = np.flatnonzero(reached)
        lookup = np.minimum(child, parent[child]) * (k + 1) + np.maximum(child, parent[child])
        edge = np.full(k, -1, dtype=np.int64)
        edge[child] = spanning[by_key[np.searchsorted(key[by_key], lookup)]]
        level = np.full(k + 1, -np.inf)
        level[child] = edges[2][edge[child]]
        # A basin that no outlet can drain never drains: its level is infinite.
        level[:k][~reached] = np.inf
        parent[~reached] = k
        # Pointer jumping: the highest pass on the path to the root.
        pointer = np.append(parent, k)
        while True:
            level = np.maximum(level, level[pointer])
            jumped = pointer[pointer]
            if np.array_equal(jumped, pointer):
                break
            pointer = jumped
        return parent, level[:k], edge, edges

    def fill(self, outlet_mask):
        """The fill of ``h`` draining to ``outlet_mask``: max(h, the drain level of the basin)."""
        _, level, _, _ = self._drain_tree(outlet_mask)
        if np.isinf(level).any():
            raise InputError(
                "a connected part of the terrain has no outlet to drain to; give it a boundary or an outlet"
            )
        # Invalid nodes have label -1, which picks the appended -inf: they keep their h.
        filled = np.append(level, -np.inf).astype(self.h.dtype)[self.label.astype(np.intp)]
        return np.maximum(filled, self.h, out=filled)

    def drain_path_caps(self, outlet_mask, sources, hi):
        """Caps along the drain paths of the ``sources`` nodes (see the module docstring).

        A node's drain path descends its basin to the bottom, climbs to the pass towards the
        parent basin (the reverse of the pass cell's descent), crosses, and so on to an outlet.
        Every node on the path of a source v gets a cap of at most ``hi[v]``.

        Returns the capped nodes (sorted) and their caps.
        """
        k = self.k
        parent, _, edge, (_, v, w, cell) = self._drain_tree(outlet_mask)
        source = np.flatnonzero(sources)
        need = np.full(k + 1, np.inf)
        np.minimum.at(need, self.label[source], hi[source])
        # Push each basin's need up the tree, stopping where the parent already needs less.
        basins = np.flatnonzero(need[:k] < np.inf)
        parent = np.append(parent, k)
        while len(basins):
            up = parent[basins]
            value = need[basins]
            smaller = (up < k) & (value < need[up])
            np.minimum.at(need, up[smaller], value[smaller])
            basins = np.unique(up[smaller])
        needy = np.flatnonzero(need[:k] < np.inf)
        # The pass cell of each needy basin's edge to its parent is the edge's higher end; the
        # other end is a neighbour of it, in the other basin, that comes earlier in the order.
        e = edge[needy]
        high = cell[e]
        to_root = v[e] == k
        other_basin = np.where(self.label[high] == needy, parent[needy], needy)
        across = np.flatnonzero(~to_root)
        low = np.full(len(needy), -1, dtype=np.int64)
        which, neighbour = self.graph.neighbours(high[across])
        fits = (self.label[neighbour] == other_basin[across][which]) & (self.h[neighbour] <= w[e][across][which])
        low[across[which[fits]]] = neighbour[fits]
        walkers = np.concatenate([source, high, low[low >= 0]])
        values = np.concatenate([hi[source], need[needy], need[needy][low >= 0]])
        cap = np.full(self.graph.n, np.inf, dtype=hi.dtype)
        # Walk the descent forest from every start at once, each cell keeping the smallest cap.
        while len(walkers):
            np.minimum.at(cap, walkers, values)
            winner = values == cap[walkers]
            walkers, values = walkers[winner], values[winner]
            walkers, first = np.unique(walkers, return_index=True)
            values = values[first]
            down = self.parent[walkers]
            moving = (down != walkers) & (values < cap[down])
            walkers, values = down[moving], values[moving]
        cells = np.flatnonzero(cap < np.inf)
        return cells, cap[cells]


def _necessary_outlets(basins, hi, drains):
    """Gray et al.'s sweep: one outlet per minimal component of ``{l <= u_v}`` (module docstring).

    Events, in increasing level: the passes of a minimum spanning forest of the basin graph (at
    their height), the moment each basin's component reaches the boundary (its drain level: the
    component is hit from then on), and, per basin, the query at the smallest upper bound of its
    nodes; at equal levels passes and hits come first, as a sublevel set ``{l <= t}`` includes
    its level.  A basin whose drain level is at most its query always finds its component hit,
    so only the others are asked; and a pass with an end whose drain level is at most the pass's
    height joins a component that is hit by then anyway (that end's hit event has fired), so only
    the passes between basins still cut off from the boundary enter the union-find loop.
    """
    k = basins.k
    spanning = basins._spanning_edges(drains)
    (u, v, w, _), tree = spanning
    if basins.same_order(hi):
        # A basin's bottom comes first in the order of its cells, so it has their least hi.
        query = hi[basins.bottom]
    else:
        valid = basins.graph.valid
        query = np.full(k, np.inf)
        np.minimum.at(query, basins.label[valid], hi[valid])
    drain_level = np.full(k + 1, np.inf)
    drain_level[k] = -np.inf
    if drains.any():
        _, drain_level[:k], _, _ = basins._drain_tree(drains, spanning)
    asked = np.flatnonzero(drain_level[:k] > query)
    tree = tree[np.minimum(drain_level[u[tree]], drain_level[v[tree]]) > w[tree]]
    touched = np.unique(np.concatenate([u[tree], v[tree], asked]))
    touched = touched[np.isfinite(drain_level[touched])]
    levels = np.concatenate([w[tree], drain_level[touched], query[asked]])
    kinds = np.concatenate(
        [np.zeros(len(tree), np.int8), np.ones(len(touched), np.int8), np.full(len(asked), 2, np.int8)]
    )
    items = np.concatenate([tree, touched, asked])
    events = np.lexsort((kinds, levels))
    uf = list(range(k + 1))
    hit = [False] * (k + 1)
    outlets = []
    tree_u, tree_v = u.tolist(), v.tolist()
    kinds, items = kinds[events].tolist(), items[events].tolist()
    bottom = basins.bottom.tolist()

    def find(a):
        while uf[a] != a:
            uf[a] = uf[uf[a]]
            a = uf[a]
        return a

    for kind, item in zip(kinds, items):
        if kind == 0:
            a, b = find(tree_u[item]), find(tree_v[item])
            if a != b:
                uf[a] = b
                hit[b] = hit[b] or hit[a]
        elif kind == 1:
            hit[find(item)] = True
        else:
            a = find(item)
            if not hit[a]:
                hit[a] = True
                outlets.append(bottom[item])
    return np.array(outlets, dtype=np.int64)


def _sort(keys):
    """Sort ``keys`` in place: one part per thread (numpy's sort releases the GIL), then one merge
    sort of the whole, which only merges the sorted runs."""
    parts = min(threads(), len(keys) // MIN_SORT_PART)
    if parts < 2:
        keys.sort()
        return
    bounds = np.linspace(0, len(keys), parts + 1).astype(np.int64)
    with ThreadPoolExecutor(max_workers=parts) as pool:
        list(pool.map(np.ndarray.sort, (keys[start:stop] for start, stop in zip(bounds[:-1], bounds[1:]))))
    keys.sort(kind="stable")


def _order(h, nodes=None, dtype=np.intp):
    """``nodes`` (default: all) sorted by ``h`` (ties in node order), as ``dtype``.

    When float32 holds the values exactly (a float32 DEM, bounds narrowed to float32) each node
    becomes one uint64, its value's sortable bits above its id, and a plain sort of those keys
    (on threads, see :func:`_sort`) replaces an argsort and its gathers; otherwise a stable
    argsort of the values."""
    values = h if nodes is None else h[nodes]
    bits = _sortable_bits(values) if len(values) < 2**32 else None
    if bits is None:
        order = np.argsort(values, kind="stable")
        return (order if nodes is None else nodes[order]).astype(dtype)
    del values
    key = np.empty(len(bits), dtype=np.uint64)
    high, low = (1, 0) if sys.byteorder == "little" else (0, 1)
    words = key.view(np.uint32).reshape(-1, 2)
    words[:, high] = bits
    words[:, low] = np.arange(len(key)) if nodes is None else nodes
    del bits
    _sort(key)
    return words[:, low].astype(dtype)


def _stable_argsort(values):
    """``np.argsort(values, kind="stable")``; by two passes of numpy's radix sort over 16-bit
    digits when float32 holds the values exactly (a float32 DEM, bounds narrowed to float32)."""
    bits = _sortable_bits(values) if len(values) >= 1 << 16 else None
    if bits is None:
        return np.argsort(values, kind="stable")
    position = np.argsort((bits & 0xFFFF).astype(np.uint16), kind="stable")
    return position[np.argsort((bits >> 16).astype(np.uint16)[position], kind="stable")]


def _sortable_bits(values):
    """uint32 codes ordered as ``values`` (equal values, -0.0 and 0.0 included, get equal
    codes), or None when float32 does not hold every value exactly."""
    narrow = values.astype(np.float32)
    if values.dtype != np.float32 and not np.array_equal(narrow, values):
        return None
    narrow += np.float32(0)  # -0.0 becomes 0.0
    bits = narrow.view(np.int32)
    bits ^= (bits >> 31) & 0x7FFFFFFF  # negative floats: reverse their order
    bits = bits.view(np.uint32)
    bits ^= np.uint32(0x80000000)  # negatives before positives, as unsigned
    return bits


def _run_starts(values):
    """Indices where a run of equal ``values`` starts."""
    change = np.empty(len(values), dtype=bool)
    change[:1] = True
    np.not_equal(values[1:], values[:-1], out=change[1:])
    return np.flatnonzero(change)


def _non_decreasing(values):
    return bool(np.all(values[1:] >= values[:-1]))


def _roots(parent):
    """The root of every node of a forest given by ``parent`` (roots point at themselves), by
    pointer jumping on the nodes not yet at their root."""
    root = parent.copy()
    active = np.flatnonzero(root[root] != root)
    while len(active):
        jumped = root[root[active]]
        root[active] = jumped
        active = active[root[jumped] != jumped]
    return root
