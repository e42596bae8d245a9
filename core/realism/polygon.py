"""Fewest local extrema on a triangulated polygon: the dynamic program of Lubiw & Stroud, Theorem 3.

When every vertex lies on the boundary, the triangulation's dual is a tree and each edge p_i p_j
(i < j in boundary order) cuts off the sub-polygon p_i .. p_j.  By Claim 4 an optimum uses only
the values E = {lo_1, hi_1, ..., lo_n, hi_n}.  The subproblem S_ij(z_i, α_i, β_i, z_j, α_j, β_j)
is the least number of extreme plateaus of the sub-polygon that contain neither p_i nor p_j,
given the elevations of p_i and p_j and whether the plateau of each has a higher (α) and a lower
(β) neighbour inside the sub-polygon.  The triangle p_i p_k p_j (i < k < j) joins S_ik and S_kj:
z_k runs over E, and plateaus merge where elevations are equal (p_i with p_k through S_ik, p_k
with p_j through S_kj, p_i with p_j through the new edge); each merged plateau's α and β are the
"or" of its members' flags and of the new edge's comparison.  p_k's plateau counts (δ = 1) when it
contains neither p_i nor p_j and lacks a higher or a lower neighbour.  The paper states the rules
for the flags of p_i and p_j with the merging left implicit; here the merge is spelled out, which
the brute force over E confirms.  O(n) edges, O(|E|^2) states each, O(|E|) choices of z_k: O(n^4).
"""

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .checks import node_bounds, real_array
from .graph import tin_graph

_INFINITE = np.iinfo(np.int64).max // 4


def polygon_order(n_vertices, triangles):
    """The boundary order of a triangulated polygon, or InputError when it is not one.

    Returns
    -------
    ndarray of int64, shape (n,)
        Vertex ids around the boundary cycle.
    """
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if n_vertices < 3 or len(triangles) == 0:
        raise InputError("a triangulated polygon needs at least one triangle")
    graph = tin_graph(n_vertices, triangles)
    t = np.sort(triangles, axis=1)
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [0, 2]]])
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    boundary = unique[counts == 1]
    degree = np.bincount(boundary.ravel(), minlength=n_vertices)
    if not graph.boundary.all() or len(triangles) != n_vertices - 2 or np.any(degree != 2):
        raise InputError(
            "the polygon dynamic program needs a triangulation of a simple polygon (every vertex on "
            f"the one boundary, n - 2 triangles): this one has {int((~graph.boundary).sum())} interior "
            f"vertices and {len(triangles)} triangles for {n_vertices} vertices; use the general "
            "heuristic instead"
        )
    neighbours = [[] for _ in range(n_vertices)]
    for a, b in boundary.tolist():
        neighbours[a].append(b)
        neighbours[b].append(a)
    order = [0, neighbours[0][0]]
    while len(order) < n_vertices:
        a, b = neighbours[order[-1]]
        following = a if a != order[-2] else b
        if following == order[0]:
            break
        order.append(following)
    if len(order) != n_vertices:
        raise InputError("the triangulation's boundary is not one cycle: the polygon has holes or parts")
    return np.array(order, dtype=np.int64)


def fewest_extrema_polygon(triangles: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> tuple[NDArray[np.float64], int]:
    """Exact fewest local extrema on a triangulated polygon (Theorem 3, values of Claim 4).

    Parameters
    ----------
    triangles : ndarray of int, shape (n - 2, 3)
        A triangulation of a simple polygon whose vertices are all on its boundary.
    lo, hi : ndarray, shape (n,)
        Elevation intervals.

    Returns
    -------
    z : ndarray of float64, shape (n,)
        Optimal elevations, each an interval end point.
    count : int
        Their number of extreme plateaus (paper's definition, no boundary draining).

    Raises
    ------
    InputError
        If ``lo`` and ``hi`` are not two finite 1-D arrays of one length with lo <= hi, or the
        triangles are not a triangulation of a polygon on those vertices (see
        :func:`polygon_order`).
    """
    n = real_array(lo, "lo").size
    lo, hi = node_bounds(lo, hi, (n,), owner="lo")
    lo, hi = lo.astype(np.float64, copy=False), hi.astype(np.float64, copy=False)
    order = polygon_order(n, triangles)
    position = np.empty(n, dtype=np.int64)
    position[order] = np.arange(n)
    values = np.unique(np.concatenate([lo, hi]))
    allowed = (values[None, :] >= lo[order][:, None]) & (values[None, :] <= hi[order][:, None])
    by_edge = {}
    for triangle in np.sort(position[np.asarray(triangles, dtype=np.int64)], axis=1).tolist():
        i, k, j = triangle
        by_edge[(i, j)] = k
    tables: dict[tuple[int, int], tuple] = {}
    choices: dict[tuple[int, int], tuple] = {}

    def solve(i, j):
        if (i, j) in tables:
            return tables[(i, j)]
        if j == i + 1:
            tables[(i, j)] = _edge_table(values, allowed[i], allowed[j])
        else:
            k = by_edge[(i, j)]
            tables[(i, j)], choices[(i, j)] = _join(solve(i, k), solve(k, j), values)
        return tables[(i, j)]

    root = solve(0, n - 1)  # (0, n - 1) is a boundary edge: the whole polygon; depth < n
    zi, ai, bi, zj, aj, bj = np.indices(root.shape)
    total = root + ((ai == 0) | (bi == 0)) + ((zi != zj) & ((aj == 0) | (bj == 0)))
    total = np.where(root >= _INFINITE, _INFINITE, total)
    state = np.unravel_index(int(np.argmin(total)), root.shape)
    z_index = np.full(n, -1, dtype=np.int64)

    def assign(i, j, state):
        z_index[i], z_index[j] = state[0], state[3]
        if j == i + 1:
            return
        k = by_edge[(i, j)]
        zk, flags = choices[(i, j)][state]
        ai1, bi1, ak1, bk1, ak2, bk2, aj2, bj2 = _bits(flags)
        assign(i, k, (state[0], ai1, bi1, zk, ak1, bk1))
        assign(k, j, (zk, ak2, bk2, state[3], aj2, bj2))

    assign(0, n - 1, state)
    z = np.empty(n)
    z[order] = values[z_index]
    return z, int(total[state])


def _edge_table(values, allowed_i, allowed_j):
    """S_{i,i+1}: a single edge has no internal plateau; the flags follow from the two values."""
    m = len(values)
    table = np.full((m, 2, 2, m, 2, 2), _INFINITE, dtype=np.int64)
    zi, zj = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
    ok = allowed_i[zi] & allowed_j[zj]
    up, down = (zj > zi).astype(int), (zj < zi).astype(int)
    table[zi[ok], up[ok], down[ok], zj[ok], down[ok], up[ok]] = 0
    return table


def _bits(flags):
    return [(flags >> b) & 1 for b in range(8)]


def _join(first, second, values):
    """S_ij from S_ik (``first``) and S_kj (``second``): returns the table and, per state, the
    choice (z_k index, packed input flags) that reaches it."""
    m = len(values)
    zi, zk, zj = np.indices((m, m, m))
    ik, kj, ij = zi == zk, zk == zj, zi == zj
    best = np.full(m * 16 * m, _INFINITE, dtype=np.int64)
    best_choice = np.zeros(m * 16 * m, dtype=np.int64)
    for flags in range(256):
        ai1, bi1, ak1, bk1, ak2, bk2, aj2, bj2 = _bits(flags)
        cost = first[zi, ai1, bi1, zk, ak1, bk1] + second[zk, ak2, bk2, zj, aj2, bj2]
        feasible = cost < _INFINITE
        if not feasible.any():
            continue
        # Flags of each vertex's own contributions, then of its merged plateau.
        a_i, b_i = ai1 | (zj > zi), bi1 | (zj < zi)
        a_k, b_k = np.full(zi.shape, ak1 | ak2, dtype=bool), np.full(zi.shape, bk1 | bk2, dtype=bool)
        a_j, b_j = aj2 | (zi > zj), bj2 | (zi < zj)
        group_a_i = a_i | (ik & a_k) | (ij & a_j)
        group_b_i = b_i | (ik & b_k) | (ij & b_j)
        group_a_j = a_j | (kj & a_k) | (ij & a_i)
        group_b_j = b_j | (kj & b_k) | (ij & b_i)
        extreme_k = ~ik & ~kj & ~(a_k & b_k)
        cost = cost + extreme_k
        index = ((((zi * 2 + group_a_i) * 2 + group_b_i) * m + zj) * 2 + group_a_j) * 2 + group_b_j
        index, cost, zk_choice = index[feasible], cost[feasible], zk[feasible]
        # Keep, per output state, the cheapest (z_k, flags): sort by cost, first per state.
        order = np.lexsort((cost, index))
        index, cost, zk_choice = index[order], cost[order], zk_choice[order]
        first_of = np.flatnonzero(np.diff(index, prepend=-1))
        index, cost, zk_choice = index[first_of], cost[first_of], zk_choice[first_of]
        better = cost < best[index]
        best[index[better]] = cost[better]
        best_choice[index[better]] = zk_choice[better] * 256 + flags
    table = best.reshape(m, 2, 2, m, 2, 2)
    choice = best_choice.reshape(m, 2, 2, m, 2, 2)
    return table, _Choices(choice)


class _Choices:
    """Per state of S_ij, the z_k index and input flags that reach its optimum."""

    def __init__(self, packed):
        self.packed = packed

    def __getitem__(self, state):
        value = int(self.packed[tuple(int(s) for s in state)])
        return value // 256, value % 256
