"""Constrained triangulation of lattice points: patch outlines as edges, gaps filled around them.

The Delaunay triangulation of the points comes from Qhull (scipy); every constraint edge missing
from it is then recovered by Sloan's edge flipping (S. W. Sloan, "A fast algorithm for
generating constrained Delaunay triangulations", Computers & Structures 47, 1993): the edges
crossing the constraint are flipped, one convex quadrilateral at a time, until none crosses it.
All predicates are exact on the integer lattice.  Triangles are stored as in
:class:`..tin.triangulation.LatticeTriangulation`: counter-clockwise in ``(col, row)`` axes, with
``neighbours[t, i]`` across edge ``vertices[t, i] -> vertices[t, (i + 1) % 3]`` (-1 on the hull).
"""

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Delaunay

from ..errors import InputError, InternalError
from ..tin.scan import doubled_areas
from ..tin.triangulation import LatticeTriangulation

# Vertex ids stay below this, so that an edge's key min * KEY + max fits in int64.
KEY = 1 << 31


def delaunay(cols, rows):
    """Delaunay triangulation of distinct lattice points: ``(triangles, neighbours)``.

    Raises
    ------
    InputError
        When the points are fewer than three or all collinear.
    """
    points = np.column_stack([cols, rows]).astype(np.float64)
    if len(points) < 3 or np.linalg.matrix_rank(points[1:] - points[0]) < 2:
        raise InputError("a triangulation needs at least three points that are not in one line")
    qhull = Delaunay(points)
    triangles = qhull.simplices.astype(np.int64)
    # scipy's neighbours[j] is opposite vertex j: the edge v[j+1] -> v[j+2] in our numbering.
    neighbours = qhull.neighbors.astype(np.int64)[:, [2, 0, 1]]
    area = doubled_areas(cols, rows, triangles)
    if np.any(area == 0):
        raise InternalError("internal error: Qhull returned a triangle of zero area")
    flip = area < 0
    triangles[flip] = triangles[flip][:, [0, 2, 1]]
    # Reversed vertices (a, c, b): edges a->c, c->b, b->a are old slots 2, 1, 0.
    neighbours[flip] = neighbours[flip][:, [2, 1, 0]]
    return triangles, neighbours


def _orient(x, y, a, b, c):
    return (x[b] - x[a]) * (y[c] - y[a]) - (y[b] - y[a]) * (x[c] - x[a])


class FlipMesh:
    """A triangulation as Python lists, for the few local edits of constraint recovery (here and
    in :mod:`..constraints.triangulation`)."""

    def __init__(self, cols, rows, triangles, neighbours):
        self.x, self.y = cols.tolist(), rows.tolist()
        self.tri = triangles.tolist()
        self.nb = neighbours.tolist()
        # A triangle of each vertex (the last one holding it).
        at = np.zeros(len(self.x), dtype=np.int64)
        at[np.asarray(triangles).ravel()] = np.repeat(np.arange(len(self.tri)), 3)
        self.at = at.tolist()
        # Hull edges at each vertex: two where its triangles form one fan, more at a pinch (fans
        # meeting only at the vertex, as over voids).  Flips keep the hull, so this holds.
        corners = np.asarray(triangles).reshape(-1, 3)
        on_hull = np.asarray(neighbours).reshape(-1, 3) < 0
        ends = np.concatenate([corners[on_hull], corners[:, [1, 2, 0]][on_hull]])
        self.pinched = (np.bincount(ends, minlength=len(self.x)) > 2).tolist()

    def orient(self, a, b, c):
        return _orient(self.x, self.y, a, b, c)

    def around(self, a):
        """The triangles at vertex ``a``: each fan counter-clockwise, starting anywhere."""
        seen = self._fan(a, self.at[a])
        if self.pinched[a]:
            # The fan walk stops at the hull; the other fans only a scan finds.
            found = set(seen)
            for t, corners in enumerate(self.tri):
                if a in corners and t not in found:
                    fan = self._fan(a, t)
                    found.update(fan)
                    seen += fan
        return seen

    def _fan(self, a, start):
        """The fan of triangles at vertex ``a`` that holds triangle ``start``, counter-clockwise."""
        t = start
        seen = []
        # Rotate counter-clockwise: across the edge entering a; on the hull, go back the other way.
        while True:
            seen.append(t)
            i = self.tri[t].index(a)
            t = self.nb[t][(i + 2) % 3]
            if t < 0 or t == start:
                break
        if t < 0:
            t = start
            while True:
                i = self.tri[t].index(a)
                t = self.nb[t][i]
                if t < 0:
                    break
                seen.insert(0, t)
        return seen

    def has_edge(self, a, b):
        return any(b in self.tri[t] for t in self.around(a))

    def crossing_edges(self, a, b):
        """The edges crossed by the open segment ``a b``, as vertex pairs (right, left of a->b)."""
        crossing, stop, at = self.walk(a, b)
        if stop == "vertex":
            raise InternalError(f"internal error: vertex {at} lies on constraint {a}-{b}")
        if stop == "hull":
            raise InternalError(f"internal error: constraint {a}-{b} leaves the triangulation")
        return crossing

    def walk(self, a, b):
        """Walk from vertex ``a`` towards vertex ``b`` (not an edge ``a b``) across triangles.

        Returns ``(crossing, stop, at)``: the edges crossed, as vertex pairs (right, left of
        a->b), up to where the walk stops, and why: ``"end"`` at ``b``; ``"vertex"`` at a vertex
        ``at`` on the open segment; ``"hull"`` where the segment leaves the triangulation, across
        the hull edge ``at`` (a pair, not in ``crossing``) or at ``a`` itself (``at`` None).
        """
        for t in self.around(a):
            i = self.tri[t].index(a)
            p, q = self.tri[t][(i + 1) % 3], self.tri[t][(i + 2) % 3]
            if self.orient(a, p, b) > 0 and self.orient(a, b, q) > 0:
                break
            for v in (p, q):
                if self.orient(a, v, b) == 0 and self._between(a, v, b):
                    return [], "vertex", v
        else:
            return [], "hull", None
        crossing = []
        while True:
            i = self.tri[t].index(p)
            u = self.nb[t][i]  # across p -> q
            if u < 0:
                return crossing, "hull", (p, q)
            crossing.append((p, q))
            j = self.tri[u].index(q)
            r = self.tri[u][(j + 2) % 3]
            if r == b:
                return crossing, "end", b
            side = self.orient(a, b, r)
            if side == 0:
                return crossing, "vertex", r
            t = u
            if side > 0:
                q = r
            else:
                p = r

    def _between(self, a, v, b):
        return min(self.x[a], self.x[b]) <= self.x[v] <= max(self.x[a], self.x[b]) and min(
            self.y[a], self.y[b]
        ) <= self.y[v] <= max(self.y[a], self.y[b])

    def triangle_with(self, p, q):
        """The triangle holding the directed edge ``p -> q`` and the slot of that edge."""
        for t in self.around(p):
            i = self.tri[t].index(p)
            if self.tri[t][(i + 1) % 3] == q:
                return t, i
        raise InternalError(f"internal error: no edge {p}-{q}")

    def flip(self, p, q):
        """Flip edge ``p q`` if its quadrilateral is strictly convex; returns the new edge or None."""
        t, i = self.triangle_with(p, q)
        u = self.nb[t][i]
        s1 = self.tri[t][(i + 2) % 3]
        j = self.tri[u].index(q)
        s2 = self.tri[u][(j + 2) % 3]
        if not (self.orient(s1, s2, p) * self.orient(s1, s2, q) < 0):
            return None
        out_t_q = self.nb[t][(i + 1) % 3]  # across q -> s1
        out_t_s1 = self.nb[t][(i + 2) % 3]  # across s1 -> p
        out_u_p = self.nb[u][(j + 1) % 3]  # across p -> s2
        out_u_s2 = self.nb[u][(j + 2) % 3]  # across s2 -> q
        self.tri[t] = [p, s2, s1]
        self.nb[t] = [out_u_p, u, out_t_s1]
        self.tri[u] = [s2, q, s1]
        self.nb[u] = [out_u_s2, out_t_q, t]
        for outer, old, new in ((out_u_p, u, t), (out_t_q, t, u)):
            if outer >= 0:
                self.nb[outer][self.nb[outer].index(old)] = new
        self.at[p] = self.at[s1] = self.at[s2] = t
        self.at[q] = u
        return s1, s2

    def segments_cross(self, a, b, p, q):
        """Do the open segments ``a b`` and ``p q`` cross?"""
        return self.orient(a, b, p) * self.orient(a, b, q) < 0 and self.orient(p, q, a) * self.orient(p, q, b) < 0

    def recover(self, a, b, crossing=None):
        """Make ``a b`` an edge by flipping the edges that cross it (Sloan), given as
        :meth:`crossing_edges` finds them (``crossing``, when the caller walked already)."""
        queue = self.crossing_edges(a, b) if crossing is None else list(crossing)
        stalled = 0
        while queue:
            p, q = queue.pop(0)
            new = self.flip(p, q)
            if new is None:
                queue.append((p, q))
                stalled += 1
                if stalled > 4 * len(queue) + 16:
                    raise InternalError(f"internal error: constraint {a}-{b} cannot be recovered")
                continue
            stalled = 0
            if set(new) != {a, b} and self.segments_cross(a, b, *new):
                queue.append(new)


def constrained_triangulation(cols, rows, constraints):
    """A triangulation of lattice points that contains every constraint edge.

    Parameters
    ----------
    cols, rows : ndarray of int64, shape (n,)
        Distinct lattice points, not all collinear.
    constraints : ndarray of int64, shape (k, 2)
        Point pairs; no two cross and none passes through a point other than its ends.

    Returns
    -------
    triangles, neighbours : ndarray of int64, shape (m, 3)
        Counter-clockwise in ``(col, row)`` axes; ``neighbours[t, i]`` is across edge
        ``triangles[t, i] -> triangles[t, (i + 1) % 3]``, -1 on the convex hull.
    """
    triangles, neighbours = delaunay(cols, rows)
    if len(constraints) == 0:
        return triangles, neighbours
    missing = constraints[~has_edges(triangles, constraints, len(cols))]
    if len(missing):
        mesh = FlipMesh(cols, rows, triangles, neighbours)
        for a, b in missing.tolist():
            if not mesh.has_edge(a, b):
                mesh.recover(a, b)
        triangles = np.array(mesh.tri, dtype=np.int64)
        neighbours = np.array(mesh.nb, dtype=np.int64)
    return triangles, neighbours


class ConstrainedTriangulation(LatticeTriangulation):
    """A :class:`..tin.triangulation.LatticeTriangulation` whose constraint edges are never
    flipped, neither by the Delaunay legalization of insertions nor by data-dependent flips.

    Built by :meth:`of`, from the points and the constraint edges.
    """

    @classmethod
    def of(cls, cols, rows, constraints):
        triangles, neighbours = constrained_triangulation(cols, rows, constraints)
        self = cls.from_triangles(cols, rows, triangles, neighbours)
        self.constraints = np.asarray(constraints, dtype=np.int64).reshape(-1, 2)
        self._pinned = np.unique(edge_keys(self.constraints[:, 0], self.constraints[:, 1], KEY))
        return self

    def _flippable(self, a, b):
        if len(self._pinned) == 0:
            return np.ones(len(a), dtype=bool)
        keys = edge_keys(a, b, KEY)
        where = np.minimum(np.searchsorted(self._pinned, keys), len(self._pinned) - 1)
        return self._pinned[where] != keys


def edge_keys(a, b, n):
    """Keys of undirected edges."""
    return np.minimum(a, b) * n + np.maximum(a, b)


def has_edges(triangles, pairs, n):
    """Which vertex pairs are edges of the triangulation."""
    keys = np.unique(np.concatenate([edge_keys(triangles[:, i], triangles[:, (i + 1) % 3], n) for i in range(3)]))
    wanted = edge_keys(pairs[:, 0], pairs[:, 1], n)
    where = np.searchsorted(keys, wanted)
    return (where < len(keys)) & (keys[np.minimum(where, len(keys) - 1)] == wanted)


def constrained_slots(triangles, constraints, n):
    """Boolean (m, 3): edge ``i`` of triangle ``t`` is a constraint."""
    keys = np.unique(edge_keys(constraints[:, 0], constraints[:, 1], n))
    out = np.zeros(triangles.shape, dtype=bool)
    if len(keys) == 0:
        return out
    for i in range(3):
        edge = edge_keys(triangles[:, i], triangles[:, (i + 1) % 3], n)
        where = np.searchsorted(keys, edge)
        out[:, i] = (where < len(keys)) & (keys[np.minimum(where, len(keys) - 1)] == edge)
    return out


def regions(triangles, neighbours, constraints, constraint_region, n):
    """The region of each triangle: the region of the directed constraint edges that enclose it
    on their left, -1 where none does.

    Triangles joined across unconstrained edges form one region; a region is named by the
    constraint edges ``a -> b`` that run counter-clockwise along it (``constraint_region``).

    Raises
    ------
    InternalError
        If constraint edges of two regions enclose the same triangles (the outlines leak).
    """
    m = len(triangles)
    if len(constraints) == 0:
        return np.full(m, -1, dtype=np.int64)
    fixed = constrained_slots(triangles, constraints, n)
    t, i = np.nonzero((neighbours >= 0) & ~fixed)
    graph = coo_matrix((np.ones(len(t)), (t, neighbours[t, i])), shape=(m, m))
    _, component = connected_components(graph, directed=False)
    # The triangle left of each directed constraint edge.
    directed = np.concatenate([triangles[:, k] * n + triangles[:, (k + 1) % 3] for k in range(3)])
    owner = np.tile(np.arange(m), 3)
    order = np.argsort(directed)
    wanted = constraints[:, 0] * n + constraints[:, 1]
    where = order[np.searchsorted(directed[order], wanted)]
    if not np.array_equal(directed[where], wanted):
        raise InternalError("internal error: a constraint edge is missing from the triangulation")
    seed_component = component[owner[where]]
    region_of = np.full(component.max() + 1, -1, dtype=np.int64)
    region_of[seed_component] = constraint_region
    if np.any(region_of[seed_component] != constraint_region):
        raise InternalError("internal error: two patch outlines enclose the same triangles")
    return region_of[component]
