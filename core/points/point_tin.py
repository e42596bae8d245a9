"""Scattered points to an ε-TIN: the partition engine's methods and greedy insertion, checked by
the independent evaluator of :mod:`.evaluate`.

Methods (``method``):

- ``"exact"``: the optimal compliant partition of Agarwal & Suri (Theorem 6.2) under the plane-fit
  constraint, stitched into a terrain (Section 1) whose vertices are the pieces' corners (4 a
  piece as a rule, :func:`..partition.stitch.stitch`): O(K_o log K_o) pieces (Theorem 6.3), for up to
  ``EXACT_LIMIT`` distinct points;
- ``"greedy_cover"``: Theorem 4.1's greedy cover by canonical trapezoids, made disjoint through their
  arrangement and stitched: ε only, for up to ``GREEDY_COVER_LIMIT`` points;
- ``"refinement"``: greedy insertion on a Delaunay triangulation (:mod:`.refine`): ε only, any size;
- ``"partition"``: the partition method at DEM scale (:mod:`..patches`) for points on a regular grid
  (DEM samples): planar patches stitched, the rest refined: ε only, any size;
- ``"auto"``: the exact partition when it fits, else the partition method keeping patches where
  they pay (measured) for points on a grid, else refinement.

Flat areas (horizontal triangles, e.g. lakes: ``flat_triangles``, ``flat_heights``) are honoured by
the exact method only, as Theorem 7.4 (Section 7) builds them: the TIN is then within ε of every
point of every flat triangle as well (:func:`..partition.flat_terrain.flat_terrain`, for up to
``FLAT_TERRAIN_LIMIT`` corners and points together), measured by :func:`..partition.flat_terrain.
flat_error`.
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from ..choices import check_choice
from ..dem_options import check_tolerance
from ..errors import InputError, InternalError
from ..hints import IsCancelled, Progress
from ..partition.compliant import compliant_partition
from ..partition.constraints import PlaneFit
from ..partition.flat_terrain import flat_error, flat_terrain
from ..partition.geometry import orientation
from ..partition.greedy_cover import GREEDY_COVER_LIMIT, greedy_cover
from ..partition.position import snap_to_lattice
from ..partition.separable import leaves, route
from ..partition.stitch import stitch
from ..patches.patch_tin import simplify_patches
from ..patches.points import lattice_grid
from ..slope import slope_aspect
from .evaluate import evaluate_point_tin
from .refine import greedy_insertion

# The largest point count the exact DP accepts (distinct xy positions): under 10 s and 200 MiB at
# the limit on a 2-core machine (bench/bench_partition.py).
EXACT_LIMIT = 18
# The methods as (key, label) pairs, in the order of the Processing algorithm's METHOD enum.
METHODS = (
    ("auto", "Automatic"),
    ("exact", "Exact partition (Theorem 6.3)"),
    ("greedy_cover", "Greedy cover (Theorem 4.1)"),
    ("refinement", "Refinement (greedy insertion)"),
    ("partition", "Partition at DEM scale (points on a grid)"),
)


@dataclass(frozen=True)
class PointTin:
    """A TIN fitted to scattered points.

    Attributes
    ----------
    vertices : ndarray of float64, shape (v, 3)
        Vertex x, y (input positions) and z (on the TIN).
    vertex_point : ndarray of int64, shape (v,)
        The input point at each vertex (the first of duplicates); -1 for a vertex that is no input
        point: a corner of a piece of the exact or greedy-cover partition, or a vertex of the
        partition method at a node of the points' grid that holds no point.
    triangles : ndarray of int64, shape (m, 3)
        Counter-clockwise vertex ids.
    triangle_max_error, triangle_n_samples : ndarray, shape (m,)
        Largest vertical distance to, and number of, the input points inside or on each triangle.
    slope_deg, aspect_deg : ndarray of float64, shape (m,)
    triangle_over_void : ndarray of bool, shape (m,)
        All False (point sets have no nodata); kept so the TIN layer has the fields of a DEM's.
    max_error : float
        Largest vertical distance to any input point and, with flat areas, to any point of them,
        from the independent evaluators.
    tolerance : float
    method : str
        The method that ran.
    n_points : int
        Input points (duplicates included).
    n_pieces : int
        Pieces of the partition that hold a point (0 for refinement), planar patches for the
        partition method; with flat areas, all pieces of the cover (some hold only flat area).
        The exact and greedy-cover TINs' vertices are their pieces' corners: at most 4 a piece (6
        for a piece whose sides are nearly level), with flat areas also R's corners.
    triangle_patch : ndarray of int64, shape (m,) or None
        The partition method's patch of each triangle (-1 outside patches); None for the others.
    stats : dict or None
        The partition method's counts (:attr:`..patches.patch_tin.PatchTin.stats`); None for the
        others.
    """

    vertices: np.ndarray
    vertex_point: np.ndarray
    triangles: np.ndarray
    triangle_max_error: np.ndarray
    triangle_n_samples: np.ndarray
    slope_deg: np.ndarray
    aspect_deg: np.ndarray
    triangle_over_void: np.ndarray
    max_error: float
    tolerance: float
    method: str
    n_points: int
    n_pieces: int
    triangle_patch: Optional[np.ndarray] = None
    stats: Optional[dict] = None
    flat_max_error: Optional[float] = None


@dataclass(frozen=True)
class MergedPoints:
    """Distinct xy positions with the elevation interval a TIN must meet at each.

    Attributes
    ----------
    xy : ndarray, shape (k, 2)
    lower, upper : ndarray, shape (k,)
        ``max z - ε'`` and ``min z + ε'`` over the points at each position, with ε' the planning
        tolerance (ε less a rounding allowance).
    first : ndarray of int64, shape (k,)
        An input point at each position.
    """

    xy: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    first: np.ndarray


def planning_tolerance(z, tolerance):
    """ε less an allowance for rounding in fitted planes and interpolation, so that what the
    methods plan within it measures within ε."""
    scale = float(np.abs(z).max(initial=0.0)) + tolerance
    return tolerance - min(1e-9 * scale, 1e-3 * tolerance)


def merge_points(x, y, z, tolerance):
    """Validate points and merge those at the same xy.

    Raises
    ------
    InputError
        Fewer than 3 points, a coordinate or elevation that is not finite, a tolerance that is
        not a positive number, points at one xy whose elevations differ by more than 2ε, fewer than
        3 distinct positions, or all positions on one line (decided exactly, on the integer
        lattice coordinates for points that round to a lattice: a diagonal of DEM cell centres in
        degrees is a line there, though its float coordinates are not exactly collinear).
    """
    tolerance = check_tolerance(tolerance)
    x, y, z = (np.asarray(a, dtype=np.float64).ravel() for a in (x, y, z))
    if not len(x) == len(y) == len(z):
        raise InputError("x, y and z must have one value per point")
    if len(x) < 3:
        raise InputError(
            f"a TIN needs at least 3 points, got {len(x)}: give a layer of 3 or more points, not all on one line"
        )
    bad = np.flatnonzero(~(np.isfinite(x) & np.isfinite(y) & np.isfinite(z)))
    if len(bad):
        raise InputError(
            f"{len(bad)} points have a missing or non-finite coordinate or elevation (the first is point "
            f"{bad[0]}); remove them or fill in their elevation"
        )
    keys, first, inverse = np.unique(np.column_stack([x, y]), axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    planning = planning_tolerance(z, tolerance)
    highest = np.full(len(keys), -np.inf)
    lowest = np.full(len(keys), np.inf)
    np.maximum.at(highest, inverse, z)
    np.minimum.at(lowest, inverse, z)
    clash = np.flatnonzero(highest - lowest > 2 * planning)
    if len(clash):
        k = clash[0]
        raise InputError(
            f"{len(clash)} positions hold points whose elevations differ by more than 2ε, so no terrain "
            f"passes within ε of both: e.g. at ({keys[k, 0]:g}, {keys[k, 1]:g}) elevations {lowest[k]:g} and "
            f"{highest[k]:g} (ε = {tolerance:g}); raise the tolerance above {(highest[k] - lowest[k]) / 2:g} "
            "or remove one of them"
        )
    if len(keys) < 3:
        raise InputError(f"a TIN needs at least 3 distinct positions, the points have {len(keys)}")
    if _on_one_line(keys):
        raise InputError("all points lie on one line: no triangle can be formed; add points off that line")
    return MergedPoints(xy=keys, lower=highest - planning, upper=lowest + planning, first=first.astype(np.int64))


def _on_one_line(xy):
    """Are the positions on one line, exactly, or in the integer coordinates of the lattice they
    round to (where the partition methods work, :func:`..partition.position.snap_to_lattice`)?
    Only nearly collinear positions can be collinear there: snapping moves each by at most 1e-6
    of a step, so the lattice is not looked for when they are far from a line."""
    if _collinear(xy):
        return True
    a = xy[0]
    b = xy[np.argmax(np.abs(xy - a).sum(axis=1))]
    offset = (b[0] - a[0]) * (xy[:, 1] - a[1]) - (b[1] - a[1]) * (xy[:, 0] - a[0])
    if np.abs(offset).max() > 1e-4 * np.sum((b - a) ** 2):
        return False
    snapped = snap_to_lattice(xy)
    return snapped is not None and _collinear(snapped[1])


def _collinear(xy):
    a = tuple(xy[0])
    far = np.argmax(np.abs(xy - xy[0]).sum(axis=1))
    b = tuple(xy[far])
    return all(orientation(a, b, tuple(p)) == 0 for p in xy)


def simplify_points(
    x: ArrayLike,
    y: ArrayLike,
    z: ArrayLike,
    tolerance: float,
    method: str = "auto",
    geographic: bool = False,
    progress: Optional[Progress] = None,
    is_cancelled: Optional[IsCancelled] = None,
    flat_triangles: Optional[ArrayLike] = None,
    flat_heights: Optional[ArrayLike] = None,
) -> PointTin:
    """Approximate scattered points by a TIN within a vertical tolerance of every point.

    Parameters
    ----------
    x, y, z : array_like, shape (n,)
        Point coordinates and elevations; not modified.
    tolerance : float
        ε, in z units, > 0.
    method : {"auto", "exact", "greedy_cover", "refinement", "partition"}
        See the module docstring.
    geographic : bool
        x, y are degrees: slope is computed in metres.
    progress : callable(float), optional
    is_cancelled : callable() -> bool, optional
    flat_triangles : array_like, shape (t, 3, 2), optional
        Horizontal triangles (flat areas, e.g. :func:`..partition.flat_terrain.polygon_triangles`
        of each lake) the TIN must also be within ε of everywhere; only with the exact method
        (``"auto"`` then takes it).
    flat_heights : array_like, shape (t,), optional
        Their z; required with ``flat_triangles``.

    Returns
    -------
    PointTin

    Raises
    ------
    InputError
        For the inputs :func:`merge_points` or :func:`..partition.flat_terrain.flat_terrain`
        refuse, an unknown method, flat areas with another method than the exact one, or more
        points than the chosen method's limit.
    InternalError
        If the independent evaluator finds a point farther than ε from the TIN, a point outside it,
        or triangles that overlap, or a part of a flat triangle farther than ε or not covered (a
        bug: nothing is returned).
    """
    check_choice(method, METHODS, "method")
    merged = merge_points(x, y, z, tolerance)
    flat = flat_triangles is not None
    if flat:
        if method not in ("auto", "exact"):
            raise InputError(
                "flat areas are honoured by the exact partition only (Agarwal & Suri, Theorem 7.4): choose the "
                "automatic or the exact method, or leave the flat areas out"
            )
        if flat_heights is None:
            raise InputError("give the flat triangles' heights (flat_heights) with the flat triangles")
        method = "exact"
    n = len(merged.xy)
    measured = method == "auto"
    gridded = lattice_grid(merged.xy, (merged.lower + merged.upper) / 2) if method in ("auto", "partition") else None
    if method == "auto":
        method = "exact" if n <= EXACT_LIMIT else ("partition" if gridded is not None else "refinement")
    if method == "partition" and gridded is None:
        raise InputError(
            "the partition method needs points on a regular grid (DEM samples from sampledem with STRIDE 1; "
            "a larger stride keeps the DEM's last row and column, off the stride's lattice), and these are "
            "not: use the refinement method (greedy insertion, ε only) for scattered or strided points"
        )
    limit = {"exact": EXACT_LIMIT, "greedy_cover": GREEDY_COVER_LIMIT}.get(method)
    if limit is not None and n > limit and not flat:
        raise InputError(
            f"the {method.replace('_', ' ')} method supports at most {limit} distinct points, these are {n}; "
            "use the refinement method (greedy insertion, ε only) for larger point sets"
        )
    triangle_patch = stats = None
    if flat:
        vertex_ids, vertices, triangles, n_pieces = _flat_terrain(
            merged, flat_triangles, flat_heights, tolerance, progress, is_cancelled
        )
    elif method == "refinement":
        vertex_ids, triangles = greedy_insertion(merged.xy, merged.lower, merged.upper, progress, is_cancelled)
        vertices = np.column_stack([merged.xy[vertex_ids], (merged.lower + merged.upper)[vertex_ids] / 2])
        n_pieces = 0
    elif method == "partition":
        vertex_ids, vertices, triangles, n_pieces, triangle_patch, stats = _patch_terrain(
            merged, gridded, measured, progress, is_cancelled
        )
    else:
        vertex_ids, vertices, triangles, n_pieces = _partition_terrain(merged, method, progress, is_cancelled)
    x, y, z = (np.asarray(a, dtype=np.float64).ravel() for a in (x, y, z))
    evaluation = evaluate_point_tin(x, y, z, vertices, triangles, is_cancelled)
    if evaluation.problem or evaluation.n_uncovered or evaluation.max_error > tolerance:
        raise InternalError(
            f"internal error: the independent check of the {method} TIN measured {evaluation.max_error:g} "
            f"against ε = {tolerance:g}, {evaluation.n_uncovered} points outside it"
            f"{'; ' + evaluation.problem if evaluation.problem else ''}; please report this with the points"
        )
    max_error = evaluation.max_error
    flat_max_error = None
    if flat_triangles is not None and flat_heights is not None:
        flat_check = flat_error(vertices, triangles, flat_triangles, flat_heights)
        if flat_check.max_error > tolerance or flat_check.uncovered.any():
            raise InternalError(
                f"internal error: the independent check of the flat areas measured {flat_check.max_error:g} against "
                f"ε = {tolerance:g}, {int(np.count_nonzero(flat_check.uncovered))} flat triangles not wholly covered; "
                "please report this with the points and flat areas"
            )
        flat_max_error = flat_check.max_error
        max_error = max(max_error, flat_max_error)
    slope, aspect = slope_aspect(vertices, triangles, geographic=geographic)
    return PointTin(
        vertices=vertices,
        vertex_point=np.where(vertex_ids >= 0, merged.first[np.maximum(vertex_ids, 0)], -1),
        triangles=triangles,
        triangle_max_error=evaluation.triangle_max_error,
        triangle_n_samples=evaluation.triangle_n_samples,
        slope_deg=slope,
        aspect_deg=aspect,
        triangle_over_void=np.zeros(len(triangles), dtype=bool),
        max_error=max_error,
        tolerance=float(tolerance),
        method=method,
        n_points=len(x),
        n_pieces=n_pieces,
        triangle_patch=triangle_patch,
        stats=stats,
        flat_max_error=flat_max_error,
    )


def _flat_terrain(merged, flat_triangles, flat_heights, tolerance, progress, is_cancelled):
    """Theorem 7.4's terrain of the flat triangles with the merged points as samples, planned within
    the points' narrowest interval (ε less the rounding allowance of :func:`planning_tolerance`, less
    where merged points' elevations differ)."""
    heights = np.asarray(flat_heights, dtype=np.float64).ravel()
    planning = planning_tolerance(np.concatenate([merged.lower, merged.upper, heights]), tolerance)
    half_width = float(((merged.upper - merged.lower) / 2).min())
    samples = np.column_stack([merged.xy, (merged.lower + merged.upper) / 2])
    terrain = flat_terrain(flat_triangles, heights, min(planning, half_width), samples, progress, is_cancelled)
    return terrain.vertex_sample, terrain.vertices, terrain.triangles, terrain.n_pieces


def _patch_terrain(merged, gridded, measured, progress, is_cancelled):
    """The partition method on points that are a grid's cells: the TIN's vertices at points are
    put back at the input positions; vertices at empty nodes of the grid (next to the points, in
    the outline nodata mode that keeps every point inside a triangle) have no point (-1)."""
    grid, row, col = gridded
    tolerance = float(((merged.upper - merged.lower) / 2).min())
    tin = simplify_patches(
        grid, tolerance, nodata_mode="outline", measured=measured, progress=progress, is_cancelled=is_cancelled
    )
    point_at = np.full(grid.shape, -1, dtype=np.int64)
    point_at[row, col] = np.arange(len(row))
    vertex_ids = point_at[tin.vertex_row, tin.vertex_col]
    vertices = tin.vertices.copy()
    at_point = vertex_ids >= 0
    vertices[at_point, :2] = merged.xy[vertex_ids[at_point]]
    return vertex_ids, vertices, tin.triangles, tin.n_patches, tin.triangle_patch, tin.stats


def _partition_terrain(merged, method, progress, is_cancelled):
    """Partition the merged points under the plane-fit constraint and stitch the pieces
    (:func:`..partition.stitch.stitch`: at most four vertices per piece that holds a point).

    Points that round to a lattice (DEM cell centres in degrees) are partitioned and stitched in
    their integer lattice coordinates, where grid rows are exactly collinear (:mod:`..partition.
    position`); the plane fits are affine-invariant, and the TIN's vertices are put back at the
    input positions (vertices at points) or mapped by the lattice (pieces' corners).

    Returns
    -------
    vertex_ids, vertices, triangles, n_pieces
        ``n_pieces`` counts the pieces that hold a point (a partition may have empty ones).
    """
    snapped = snap_to_lattice(merged.xy)
    xy = merged.xy if snapped is None else snapped[1]
    constraint = PlaneFit(xy, merged.lower, merged.upper)
    if method == "exact":
        partition = compliant_partition(xy, constraint, progress, is_cancelled)
        pieces = leaves(partition.tree)
        owner = route(partition.tree, xy[:, 0], xy[:, 1])
    else:
        cover = greedy_cover(xy, constraint, progress=progress, is_cancelled=is_cancelled)
        pieces, owner = cover.pieces, cover.owner
    planes, n_pieces = [], 0
    for piece in pieces:
        members = piece.contains(xy[:, 0], xy[:, 1])
        plane = constraint.fit(members)
        if plane is None:
            raise InternalError("internal error: a piece of the partition has no plane within ε")
        planes.append(plane)
        n_pieces += bool(members.any())
    terrain = stitch(xy, pieces, planes, owner)
    at_point = terrain.vertex_ids >= 0
    xy_world = terrain.vertices[:, :2] if snapped is None else snapped[0].points_to_world(terrain.vertices[:, :2])
    xy_world[at_point] = merged.xy[terrain.vertex_ids[at_point]]
    vertices = np.column_stack([xy_world, terrain.vertices[:, 2]])
    return terrain.vertex_ids, vertices, terrain.triangles, n_pieces
