"""The linear geometry of a TIN's triangles for the objectives of Lubiw & Stroud #2 to #4.

With x and y precise, everything these objectives need is linear in the elevations z: the
gradient ``(A_T, B_T)`` of the plane through a triangle T (Section 6), the normal vector of the
area ``½ ||(p2 - p1) × (p3 - p1)||`` (Section 5), and whether two neighbouring triangles are
coplanar (Section 4).  :func:`triangle_gradients` (and :func:`profile_gradients`, the 1.5D
segments of Section 2) give the gradient of every element as a small matrix acting on its
corners' elevations; :func:`tin_geometry` adds the pairs of triangles across every interior
edge; :func:`check_triangulation` refuses triangles that overlap.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from ..errors import InputError
from ..slope import degree_lengths
from .checks import check_points, check_triangles

# A triangle whose doubled area is below this fraction of its longest edge squared is treated as
# having no area: its gradient is undefined (or would swamp the cone programs' conditioning).
DEGENERATE_RELATIVE_AREA = 1e-9
# Barycentric margin that keeps a vertex on an edge (up to rounding) from counting as inside.
INSIDE_MARGIN = 1e-9


@dataclass(frozen=True)
class Gradients:
    """The gradient of a piecewise-linear terrain over each element as a linear map of its corners.

    Element ``e`` (a triangle in 2.5D, a segment in 1.5D) has corners ``corners[e]`` (k of them)
    and gradient ``operator[e] @ z[corners[e]]`` (a vector of d slopes, dimensionless when x, y
    and z share a length unit).

    Attributes
    ----------
    n_vertices : int
    corners : ndarray of int64, shape (m, k)
    operator : ndarray of float64, shape (m, d, k)
    measure : ndarray of float64, shape (m,)
        Area in x, y of each triangle (length in x of each segment), > 0.
    centre : ndarray of float64, shape (m, 2)
        Where each element lies (its centroid in x, y), to cut tiles.
    kept : ndarray of int64, shape (m,)
        The index of each element among those given: elements without area are dropped.
    n_dropped : int
        Elements dropped because they have no area (zero-area triangles, see
        ``DEGENERATE_RELATIVE_AREA``).
    """

    n_vertices: int
    corners: np.ndarray
    operator: np.ndarray
    measure: np.ndarray
    centre: np.ndarray
    kept: np.ndarray
    n_dropped: int

    def of(self, z):
        """The gradient of every element, shape (m, d)."""
        z = np.asarray(z, dtype=np.float64)
        return np.einsum("edk,ek->ed", self.operator, z[self.corners])

    def steepness(self, z):
        """The steepness ``||gradient||`` of every element (Section 6), shape (m,)."""
        return np.sqrt(np.sum(self.of(z) ** 2, axis=1))

    def surface(self, z):
        """The 3D area of every triangle (length of every segment): ``measure · sqrt(1 + ||g||²)``."""
        return self.measure * np.sqrt(1.0 + np.sum(self.of(z) ** 2, axis=1))


def metric_edges(xy, triangles, geographic=False):
    """The two edge vectors ``p1 - p0`` and ``p2 - p0`` of every triangle, in metres when the
    coordinates are ``geographic`` (degrees, scaled at each triangle's mean latitude as
    :func:`~..slope.slope_aspect` does), else in the coordinates' own unit."""
    p = xy[triangles]
    first, second = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    if geographic:
        scale = degree_lengths(p[:, :, 1].mean(axis=1))
        first, second = first * scale, second * scale
    return first, second


def triangle_gradients(xy: ArrayLike, triangles: ArrayLike, geographic: bool = False) -> Gradients:
    """The gradient operator of every triangle with an area (Section 6's ``(A_T, B_T)``).

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Vertex positions; in degrees with ``geographic=True`` (z in metres).
    triangles : ndarray of int, shape (m, 3)
    geographic : bool

    Returns
    -------
    Gradients
        With d = 2, k = 3; triangles whose area is zero up to ``DEGENERATE_RELATIVE_AREA`` are
        dropped and counted.

    Raises
    ------
    InputError
        If ``xy`` is not an (n, 2) array of finite coordinates or ``triangles`` not an (m, 3)
        array of ids of those vertices.

    Notes
    -----
    With edge vectors e1 = p1 - p0 and e2 = p2 - p0 (rows of M), the plane's gradient g solves
    M g = (z1 - z0, z2 - z0), so g = M⁻¹ (z1 - z0, z2 - z0): the coefficients of z1 and z2 are the
    columns of M⁻¹ and that of z0 minus their sum.
    """
    xy = check_points(xy, "xy")
    triangles = check_triangles(triangles, len(xy))
    first, second = metric_edges(xy, triangles, geographic)
    det = first[:, 0] * second[:, 1] - first[:, 1] * second[:, 0]
    third = second - first
    longest = np.max([np.sum(e**2, axis=1) for e in (first, second, third)], axis=0)
    kept = np.flatnonzero(np.abs(det) > DEGENERATE_RELATIVE_AREA * longest)
    first, second, det = first[kept], second[kept], det[kept]
    inverse_columns = (
        np.stack(
            [
                np.column_stack([second[:, 1], -second[:, 0]]),  # M⁻¹[:, 0] · det
                np.column_stack([-first[:, 1], first[:, 0]]),  # M⁻¹[:, 1] · det
            ],
            axis=2,
        )
        / det[:, None, None]
    )
    operator = np.concatenate([-inverse_columns.sum(axis=2, keepdims=True), inverse_columns], axis=2)
    return Gradients(
        n_vertices=len(xy),
        corners=triangles[kept],
        operator=operator,
        measure=np.abs(det) / 2,
        centre=xy[triangles[kept]].mean(axis=1),
        kept=kept,
        n_dropped=len(triangles) - len(kept),
    )


def profile_gradients(x):
    """The slope operator of the segments of a 1.5D terrain (Section 2) at strictly increasing
    distances ``x``: segment i joins points i and i + 1, slope ``(z[i+1] - z[i]) / (x[i+1] - x[i])``."""
    x = np.asarray(x, dtype=np.float64)
    dx = np.diff(x)
    if np.any(dx <= 0):
        raise InputError("profile distances must increase strictly; remove repeated points and order them")
    operator = np.stack([-1.0 / dx, 1.0 / dx], axis=1)[:, None, :]
    corners = np.column_stack([np.arange(len(dx)), np.arange(1, len(dx) + 1)])
    centre = np.column_stack([(x[:-1] + x[1:]) / 2, np.zeros(len(dx))])
    return Gradients(len(x), corners, operator, dx, centre, np.arange(len(dx)), 0)


@dataclass(frozen=True)
class Adjacency:
    """The pairs of triangles across the interior edges of a triangulation.

    Interior edge i is shared by triangles ``first[i]`` and ``second[i]`` (indices into the
    triangles given); ``opposite_first[i]`` is the corner of the first triangle off the edge,
    ``opposite_second[i]`` that of the second.  ``across_first[i]`` holds, for the four corners
    ``(opposite_second, edge[0], edge[1], opposite_first)``, the coefficients of the linear form
    ``z_v - P_first(v)``: how far the second triangle's opposite corner v is above the plane of the
    first triangle (``across_second`` the mirror).  Both vanish exactly when the two triangles are
    coplanar; being affine invariants of x, y, they need no metric.
    """

    first: np.ndarray
    second: np.ndarray
    edge: np.ndarray
    opposite_first: np.ndarray
    opposite_second: np.ndarray
    across_first: np.ndarray
    across_second: np.ndarray

    @property
    def quads(self):
        """The four vertex ids of each interior edge's two triangles, in the forms' order."""
        return np.column_stack([self.opposite_second, self.edge, self.opposite_first])


def triangle_adjacency(xy, triangles):
    """The :class:`Adjacency` of ``triangles`` (each with an area, each edge in at most two)."""
    xy = np.asarray(xy, dtype=np.float64)
    first, second, edge, o1, o2 = interior_edges(triangles)
    return Adjacency(
        first=first,
        second=second,
        edge=edge,
        opposite_first=o1,
        opposite_second=o2,
        across_first=across_form(xy, o2, edge[:, 0], edge[:, 1], o1),
        across_second=across_form(xy, o1, edge[:, 0], edge[:, 1], o2)[:, [3, 1, 2, 0]],
    )


def interior_edges(triangles):
    """``(first, second, edge, opposite_first, opposite_second)`` of every edge shared by two
    triangles (see :class:`Adjacency`); an edge of more than two triangles pairs its first two."""
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    ends = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    opposite = np.concatenate([triangles[:, 2], triangles[:, 0], triangles[:, 1]])
    owner = np.tile(np.arange(len(triangles)), 3)
    order = np.lexsort((ends[:, 1], ends[:, 0]))
    ends, opposite, owner = ends[order], opposite[order], owner[order]
    same = np.flatnonzero(np.all(ends[1:] == ends[:-1], axis=1))
    return owner[same], owner[same + 1], ends[same], opposite[same], opposite[same + 1]


def across_form(xy, v, a, b, c):
    """Coefficients of ``z_v - (λ_a z_a + λ_b z_b + λ_c z_c)`` on (v, a, b, c), λ the barycentric
    coordinates of v in triangle abc (arrays of vertex ids): how far v is above the plane of abc.
    It vanishes exactly when the four points are coplanar."""
    pa, pb, pc, pv = xy[a], xy[b], xy[c], xy[v]
    det = (pb[:, 0] - pa[:, 0]) * (pc[:, 1] - pa[:, 1]) - (pb[:, 1] - pa[:, 1]) * (pc[:, 0] - pa[:, 0])
    lb = ((pv[:, 0] - pa[:, 0]) * (pc[:, 1] - pa[:, 1]) - (pv[:, 1] - pa[:, 1]) * (pc[:, 0] - pa[:, 0])) / det
    lc = ((pb[:, 0] - pa[:, 0]) * (pv[:, 1] - pa[:, 1]) - (pb[:, 1] - pa[:, 1]) * (pv[:, 0] - pa[:, 0])) / det
    return np.column_stack([np.ones(len(v)), -(1 - lb - lc), -lb, -lc])


@dataclass(frozen=True)
class TinGeometry:
    """Everything the geometric objectives need about one TIN, built once.

    Attributes
    ----------
    xy : ndarray, shape (n, 2)
    triangles : ndarray of int64, shape (m, 3)
        As given.
    gradients : Gradients
        Of the triangles with an area (metric when the coordinates are geographic).
    adjacency : Adjacency
        Between the triangles with an area; its triangle indices are into ``gradients``.
    """

    xy: np.ndarray
    triangles: np.ndarray
    gradients: Gradients
    adjacency: Adjacency

    @property
    def n_dropped(self):
        return self.gradients.n_dropped


def tin_geometry(xy: ArrayLike, triangles: ArrayLike, geographic: bool = False) -> TinGeometry:
    """The :class:`TinGeometry` of a triangulation, after :func:`check_triangulation`.

    Raises
    ------
    InputError
        If ``xy`` is not an (n, 2) array of finite coordinates, ``triangles`` not an (m, 3) array
        of ids of those vertices, or the triangles overlap (see :func:`check_triangulation`).
    """
    xy = check_points(xy, "xy")
    triangles = check_triangles(triangles, len(xy))
    check_triangulation(xy, triangles)
    gradients = triangle_gradients(xy, triangles, geographic)
    return TinGeometry(xy, triangles, gradients, triangle_adjacency(xy, gradients.corners))


def check_triangulation(xy, triangles):
    """Refuse triangles that do not form a planar triangulation.

    Raises
    ------
    InputError
        If an edge belongs to more than two triangles, two triangles sharing an edge lie on the
        same side of it (a fold: they overlap), or a vertex lies strictly inside a triangle it
        is not a corner of (an overlap: stacked or crossing pieces).

    Notes
    -----
    The three tests are local and cheap (a k-d tree finds the vertices near each triangle);
    two triangles that cross with no vertex inside the other and no shared edge, a case no
    simplifier output shows, would pass them.
    """
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if len(triangles) == 0:
        return
    sorted_edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [0, 2]]]), axis=1)
    _, counts = np.unique(sorted_edges, axis=0, return_counts=True)
    if np.any(counts > 2):
        raise InputError(
            f"{int(np.sum(counts > 2))} edges are shared by more than two triangles: the triangles overlap or are "
            "duplicated; give each triangle once, as a planar triangulation"
        )
    _, _, edge, opposite_first, opposite_second = interior_edges(triangles)
    a, b = xy[edge[:, 0]], xy[edge[:, 1]]
    # Strictly the same side: a triangle without area (its corner on the edge) is no fold.
    folded = _cross(a, b, xy[opposite_first]) * _cross(a, b, xy[opposite_second]) > 0
    if folded.any():
        x, y = xy[edge[np.argmax(folded), 0]]
        raise InputError(
            f"{int(folded.sum())} pairs of neighbouring triangles lie on the same side of their shared edge "
            f"(the first at x = {x:g}, y = {y:g}): the TIN folds over itself; give a planar triangulation"
        )
    inside = _vertices_inside(xy, triangles)
    if len(inside):
        x, y = xy[inside[0]]
        raise InputError(
            f"{len(inside)} vertices lie inside triangles they do not belong to (the first at x = {x:g}, y = {y:g}): "
            "the triangles overlap; give one planar triangulation (no stacked or overlapping TINs)"
        )


def _cross(a, b, p):
    return (b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, 0] - a[:, 0])


def _vertices_inside(xy, triangles):
    """Ids of the vertices strictly inside a triangle they are not a corner of."""
    p = xy[triangles]
    centre = p.mean(axis=1)
    radius = np.sqrt(np.max(np.sum((p - centre[:, None, :]) ** 2, axis=2), axis=1))
    near = cKDTree(xy).query_ball_point(centre, radius * (1 + 1e-9))
    counts = np.fromiter((len(found) for found in near), dtype=np.int64, count=len(near))
    triangle = np.repeat(np.arange(len(triangles)), counts)
    vertex = np.fromiter((v for found in near for v in found), dtype=np.int64, count=int(counts.sum()))
    foreign = np.all(triangles[triangle] != vertex[:, None], axis=1)
    triangle, vertex = triangle[foreign], vertex[foreign]
    a, b, c = (p[triangle, k] for k in range(3))
    q = xy[vertex]
    area = _cross(a, b, c)
    with np.errstate(divide="ignore", invalid="ignore"):  # triangles without area contain nothing
        l0, l1, l2 = _cross(b, c, q) / area, _cross(c, a, q) / area, _cross(a, b, q) / area
    strictly = (l0 > INSIDE_MARGIN) & (l1 > INSIDE_MARGIN) & (l2 > INSIDE_MARGIN)
    return np.unique(vertex[strictly])
