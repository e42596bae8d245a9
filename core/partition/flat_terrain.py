"""A terrain within ε of horizontal triangles (flat polygons) and of sample points: Agarwal &
Suri, Section 7 (Lemmas 7.1-7.3, Theorem 7.4), on the engine of Theorem 6.2.

The steps, and where they depart from the text:

1. *The partition* (Theorem 6.3's framework with Section 7's constraint C): the optimal compliant
   partition of P, the triangles' vertices and the samples, under
   :class:`.constraints.HorizontalTriangles` (C(Δ) = 1 iff one plane is within ε of every part of
   every triangle in Δ and of every sample in Δ).  The paper partitions P only, so that its pieces
   leave a region R of the triangles uncovered, which Lemmas 7.1 and 7.2 split into R₁ (polygons
   touching three or more trapezoid edges) and R₂ and Lemma 7.3 fills with O(k log k) extra
   triangles.  Here the dynamic program covers the triangles' area itself
   (:attr:`.constraints.Constraint.covers_area`: both parts of a horizontal split keep the
   separating level, and a trapezoid needs a piece where it meets a triangle in positive area or
   covers a sample), so its pieces leave R empty: Lemma 7.3's supplement has nothing to add to the
   partition.  Its size σ is that of the optimal compliant *cover* of the triangles.  The
   O(K_o log K_o) of Theorem 7.4 is proven for the paper's partition of the vertices plus its
   supplement, not for this cover, and the two are not ordered in general: a region that holds a
   vertex only on its boundary needs no piece in the cover but one in the paper's partition, while
   the strips the paper leaves between levels need pieces in the cover.  Measured against
   brute-force optima (tests/core/partition/test_flat_terrain.py): σ equals the optimal cover and
   is at most the paper's σ of the vertices on the seven tiny instances measured, smaller on one
   (2 pieces against 3): the cover is no larger than the paper's Δ before Lemma 7.3's supplement.
2. *Stitching* (Section 1, :func:`.stitch.disjoint_shapes`): every piece shrinks to a shape that
   holds the points of P it owns, the shapes pairwise disjoint, so that the lifted shapes can be
   joined continuously.  Shrinking opens R again, now between the shapes: R is the part of the
   triangles outside every shape.
3. *R filled as Lemma 7.1 fills R₁*: every polygon of R is triangulated with its own corners,
   each on the boundary of exactly one shape (the triangles' corners are points of P, held by
   shapes) and lifted onto that shape's plane.  A corner ``v`` of R in triangle ``T_i`` lies in
   the closed piece of its shape, whose plane is within ε of ``h_i`` there, and R's polygon lies
   in ``T_i``, so its triangles, flat interpolations of such corners, are within ε of ``h_i``
   (the paper's argument for R₁).  The same is done for R₂'s polygons: Lemma 7.2's merging of an
   equivalence class into its convex hull, three triangles whose corners are lifted onto the two
   trapezoids' planes, is not done, because that hull spans the triangles of the class and the
   gaps between them, and its interpolation across triangles of different heights has no bound
   we can prove (nor does the text give one).  Concretely, R's corners are the crossings of the
   triangles' edges with the shapes' boundaries (:func:`_seams`), added as vertices of their
   shapes, and the triangles' edges between shapes are constraint edges of the triangulation
   (:func:`.stitch.terrain_of_shapes`), so every triangle of the terrain lies in one shape, or
   in one triangle ``T_i`` between shapes, or in neither (where nothing constrains it: "the area
   not covered ... can be approximated without any regards to the triangles").

The terrain is within ε of every point of every triangle and of every sample, exactly in the
arithmetic of the construction (rationals); its float vertices move by rounding only, which
callers plan for by passing ε less a rounding allowance (:mod:`..points.point_tin` does) and
measure with :func:`flat_error`.
"""

from collections import defaultdict
from dataclasses import dataclass
from fractions import Fraction
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from ..dem_options import check_tolerance
from ..errors import InputError, InternalError
from ..hints import IsCancelled, Progress
from .canonical import canonical_lines
from .compliant import compliant_partition
from .constraints import HorizontalTriangles
from .geometry import Line, clip_convex, in_simple_polygon, on_segment, orientation, polygon_area, segments_meet
from .separable import leaves
from .stitch import constrained_triangulation, disjoint_shapes, terrain_of_shapes

# The most distinct points (triangle corners and samples together) the exact construction
# accepts: the dynamic program's table grows as n^6 and its witnesses with the triangles' edges
# times n^2, and 12 points (four separate triangles) take about 10 s on one core, 15 points
# (five) over a minute.
FLAT_TERRAIN_LIMIT = 12


@dataclass(frozen=True)
class FlatTerrain:
    """A terrain within ε of horizontal triangles and samples.

    Attributes
    ----------
    vertices : ndarray of float64, shape (v, 3)
    triangles : ndarray of int64, shape (m, 3)
        Counter-clockwise vertex ids.
    vertex_sample : ndarray of int64, shape (v,)
        The sample at each vertex, -1 for the others (triangle corners, pieces' corners, R's
        corners).
    n_pieces : int
        σ: trapezoids of the compliant partition (Theorem 6.2 under Section 7's constraint).
    n_seam_vertices : int
        Vertices added where the triangles' edges cross the shapes' boundaries (R's corners that
        are no shape corner, step 3 of the module docstring).
    """

    vertices: np.ndarray
    triangles: np.ndarray
    vertex_sample: np.ndarray
    n_pieces: int
    n_seam_vertices: int


def flat_terrain(
    triangles: ArrayLike,
    heights: ArrayLike,
    tolerance: float,
    samples: Optional[ArrayLike] = None,
    progress: Optional[Progress] = None,
    is_cancelled: Optional[IsCancelled] = None,
) -> FlatTerrain:
    """Theorem 7.4: a terrain within ``tolerance`` of every point of every horizontal triangle
    and of every sample.

    Parameters
    ----------
    triangles : array_like, shape (t, 3, 2)
        The triangles' corners in the plane, t >= 1: each of positive area, their interiors
        pairwise disjoint (touching is allowed where their heights are within 2ε).
    heights : array_like, shape (t,)
        Each triangle's z.
    tolerance : float
        ε, > 0.
    samples : array_like, shape (n, 3), optional
        Points ``(x, y, z)`` at distinct positions the terrain must also be within ε of.
    progress : callable(float), optional
    is_cancelled : callable() -> bool, optional

    Returns
    -------
    FlatTerrain
        Its triangles cover every input triangle and sample.

    Raises
    ------
    InputError
        For coordinates or heights that are not finite, a triangle without area, two triangles
        whose interiors overlap, two touching ones or a sample in a triangle whose heights differ
        by more than 2ε (no terrain is within ε of both), repeated sample positions, or more than
        ``FLAT_TERRAIN_LIMIT`` distinct points (corners and samples).

    Notes
    -----
    Time O(n^8) with O(n^6) constraint checks for n points (Theorem 6.2), each over the
    O(t n^3) witnesses of :class:`.constraints.HorizontalTriangles`; the stitching and R's
    triangulation are polynomial in the pieces and triangles.  Module docstring: the steps.
    """
    tolerance = check_tolerance(tolerance)
    triangles, heights, samples = _checked(triangles, heights, samples, tolerance)
    points = np.unique(np.concatenate([triangles.reshape(-1, 2), samples[:, :2]]), axis=0)
    if len(points) > FLAT_TERRAIN_LIMIT:
        raise InputError(
            f"the exact flat-area terrain supports at most {FLAT_TERRAIN_LIMIT} distinct points (triangle corners "
            f"and samples together), these are {len(points)}: use fewer or simpler flat polygons, or fewer points"
        )
    constraint = HorizontalTriangles(triangles, heights, tolerance, lines=canonical_lines(points), samples=samples)
    partition = compliant_partition(points, constraint, progress, is_cancelled)
    pieces = leaves(partition.tree)
    wx, wy = constraint.witnesses[:, 0], constraint.witnesses[:, 1]
    planes = []
    for piece in pieces:
        plane = constraint.fit(piece.contains(wx, wy))
        if plane is None:
            raise InternalError("internal error: a piece of the flat-area partition has no plane within ε")
        planes.append(plane)
    holds = np.array([piece.contains(points[:, 0], points[:, 1]) for piece in pieces], dtype=bool)
    if not holds.any(axis=0).all():
        raise InternalError("internal error: the flat-area partition leaves a point in no piece")
    work, frame, shapes, owner = disjoint_shapes(points, pieces, holds.argmax(axis=0))
    outlines = [[tuple(p) for p in frame.apply(triangle)] for triangle in triangles]
    on_edges, gap_edges = _seams(outlines, shapes)
    terrain = terrain_of_shapes(work, frame, shapes, planes, owner, on_edges, gap_edges)
    sample_at = {tuple(p): i for i, p in enumerate(samples[:, :2])}
    vertex_sample = np.array(
        [sample_at.get(tuple(points[i]), -1) if i >= 0 else -1 for i in terrain.vertex_ids], dtype=np.int64
    )
    shape_corners = {tuple(corner) for ring in shapes.values() for corner in ring}
    added = {tuple(p) for points_on in on_edges.values() for p in points_on} - shape_corners
    return FlatTerrain(
        vertices=terrain.vertices,
        triangles=terrain.triangles,
        vertex_sample=vertex_sample.reshape(-1),
        n_pieces=partition.size,
        n_seam_vertices=len(added),
    )


def _checked(triangles, heights, samples, tolerance) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The inputs as float arrays, validated as :func:`flat_terrain` says."""
    triangles = np.asarray(triangles, dtype=np.float64)
    heights = np.asarray(heights, dtype=np.float64).ravel()
    if triangles.ndim != 3 or triangles.shape[1:] != (3, 2) or len(triangles) == 0:
        raise InputError(f"give the flat triangles as an array of shape (t, 3, 2) with t >= 1, not {triangles.shape}")
    if len(heights) != len(triangles):
        raise InputError(f"give one height per flat triangle: {len(triangles)} triangles, {len(heights)} heights")
    samples = np.zeros((0, 3)) if samples is None else np.asarray(samples, dtype=np.float64)
    if samples.ndim != 2 or samples.shape[1] != 3:
        raise InputError(f"give the samples as an array of shape (n, 3), not {samples.shape}")
    for name, values in (("flat triangle corner", triangles), ("height", heights), ("sample", samples)):
        bad = np.flatnonzero([not np.isfinite(value).all() for value in values])
        if len(bad):
            raise InputError(f"{name} {bad[0]} is not finite: remove it or give its value")
    if len(np.unique(samples[:, :2], axis=0)) != len(samples):
        raise InputError("two samples share a position: merge them into one (a terrain has one z at each x, y)")
    outlines = [_counter_clockwise(triangle) for triangle in triangles]
    for i, outline in enumerate(outlines):
        if polygon_area(outline) == 0:
            raise InputError(
                f"flat triangle {i} has no area (its corners are on one line): leave it out or give the triangles "
                "of a polygon's triangulation"
            )
    for i in range(len(outlines)):
        for j in range(i + 1, len(outlines)):
            if polygon_area(_clipped(outlines[i], outlines[j])) > 0:
                raise InputError(
                    f"flat triangles {i} and {j} overlap: flat areas must not overlap (merge them, or cut one)"
                )
            gap = abs(heights[i] - heights[j])
            if gap > 2 * tolerance and _closed_meet(outlines[i], outlines[j]):
                raise InputError(
                    f"flat triangles {i} and {j} touch, and their heights {heights[i]:g} and {heights[j]:g} differ by "
                    f"more than 2ε = {2 * tolerance:g}, so no terrain is within ε of both where they meet"
                )
    for k, (x, y, z) in enumerate(samples):
        for i, outline in enumerate(outlines):
            if abs(z - heights[i]) > 2 * tolerance and _closed_meet(outline, [(Fraction(x), Fraction(y))]):
                raise InputError(
                    f"sample {k} lies on flat triangle {i} and its z {z:g} differs from the triangle's height "
                    f"{heights[i]:g} by more than 2ε = {2 * tolerance:g}: no terrain is within ε of both"
                )
    return triangles, heights, samples


def _counter_clockwise(triangle):
    corners = [(Fraction(x), Fraction(y)) for x, y in triangle]
    return corners if polygon_area(corners) >= 0 else corners[::-1]


def _clipped(subject, convex):
    """The part of the convex polygon ``subject`` in the closed convex counter-clockwise ``convex``."""
    for a, b in zip(convex, convex[1:] + convex[:1]):
        if len(subject) == 0:
            break
        subject = clip_convex(subject, Line(a, b), keep=1)
    return subject


def _closed_meet(first, second):
    """Do the closed convex polygons (counter-clockwise; ``second`` may be one point) share a point?"""
    if len(second) == 1:
        p = second[0]
        return all(orientation(a, b, p) >= 0 for a, b in zip(first, first[1:] + first[:1]))
    return bool(_clipped(first, second)) or any(
        segments_meet(a, b, c, d)
        for a, b in zip(first, first[1:] + first[:1])
        for c, d in zip(second, second[1:] + second[:1])
    )


def _seams(outlines, shapes):
    """R's corners and edges between the shapes (step 3 of the module docstring).

    Parameters
    ----------
    outlines : list of list of 3 points
        The triangles' corners in the shapes' working frame.
    shapes : dict of int to list
        Disjoint convex shapes (working frame), which hold every triangle corner.

    Returns
    -------
    on_edges : dict of int to list
        For each shape, the points where a triangle edge leaves or enters it.
    gap_edges : list of (p, q)
        The parts of the triangles' edges outside every shape, each from one shape to another.
    """
    on_edges, gap_edges = defaultdict(list), {}
    for outline in outlines:
        for a, b in zip(outline, outline[1:] + outline[:1]):
            spans = sorted(
                (span[0], span[1], k) for k, corners in shapes.items() for span in [_span(a, b, corners)] if span
            )
            if not spans or spans[0][0] != 0 or spans[-1][1] != 1:
                raise InternalError("internal error: a flat triangle's corner is in no stitched shape")
            for (_, end, here), (start, _, there) in zip(spans, spans[1:]):
                if not end < start:
                    raise InternalError("internal error: two stitched shapes overlap along a flat triangle's edge")
                p, q = _at(a, b, end), _at(a, b, start)
                on_edges[here].append(p)
                on_edges[there].append(q)
                gap_edges[frozenset((p, q))] = (p, q)
    return dict(on_edges), list(gap_edges.values())


def _at(a, b, t):
    if t == 0:
        return a
    if t == 1:
        return b
    return (
        Fraction(a[0]) + t * (Fraction(b[0]) - Fraction(a[0])),
        Fraction(a[1]) + t * (Fraction(b[1]) - Fraction(a[1])),
    )


def _parameter(a, b, p):
    """The t with ``p = a + t (b - a)`` for a point on the line of ``ab``."""
    k = 0 if abs(Fraction(b[0]) - Fraction(a[0])) >= abs(Fraction(b[1]) - Fraction(a[1])) else 1
    return (Fraction(p[k]) - Fraction(a[k])) / (Fraction(b[k]) - Fraction(a[k]))


def _span(a, b, corners):
    """The interval ``[t0, t1]`` of t in [0, 1] where ``a + t (b - a)`` is in the closed convex
    polygon ``corners`` (counter-clockwise; or one point, or a segment), or None; exact."""
    if len(corners) == 1:
        return (_parameter(a, b, corners[0]),) * 2 if on_segment(a, b, corners[0]) else None
    if len(corners) == 2:
        u, v = corners
        if orientation(a, b, u) == 0 and orientation(a, b, v) == 0:
            low, high = sorted((_parameter(a, b, u), _parameter(a, b, v)))
            low, high = max(low, Fraction(0)), min(high, Fraction(1))
            return (low, high) if low <= high else None
        at_a, at_b = _side(u, v, a), _side(u, v, b)
        if at_a == at_b or (at_a > 0 and at_b > 0) or (at_a < 0 and at_b < 0):
            return None
        t = at_a / (at_a - at_b)
        return (t, t) if on_segment(u, v, _at(a, b, t)) else None
    low, high = Fraction(0), Fraction(1)
    for u, v in zip(corners, corners[1:] + corners[:1]):
        at_a, at_b = _side(u, v, a), _side(u, v, b)
        if at_a == at_b:
            if at_a < 0:
                return None
        elif at_b > at_a:
            low = max(low, -at_a / (at_b - at_a))
        else:
            high = min(high, at_a / (at_a - at_b))
        if low > high:
            return None
    return low, high


def _side(u, v, p):
    """``(v - u) × (p - u)``: positive where ``p`` is left of ``u -> v``; exact."""
    ux, uy, vx, vy, px, py = (Fraction(c) for c in (*u, *v, *p))
    return (vx - ux) * (py - uy) - (vy - uy) * (px - ux)


def polygon_triangles(rings: list) -> np.ndarray:
    """The triangles of a flat polygon with holes, for :func:`flat_terrain`.

    Its vertices are triangulated exactly with its rings' edges as constraints
    (:func:`.stitch.constrained_triangulation`) and the triangles inside it are kept (even-odd rule
    at each triangle's centroid); no vertex is added.

    Parameters
    ----------
    rings : sequence of array_like, each shape (k, 2), k >= 3
        The exterior ring, then the holes; open (the first vertex not repeated at the end) or
        closed.

    Returns
    -------
    ndarray of float64, shape (t, 3, 2)
        Counter-clockwise triangles whose union is the polygon.

    Raises
    ------
    InputError
        For a ring with fewer than 3 distinct vertices or no area, or rings that cross or touch
        (as a valid polygon's never do, apart from touching at a vertex, which is refused too).
    """
    open_rings = []
    for number, ring in enumerate(rings):
        ring = np.asarray(ring, dtype=np.float64).reshape(-1, 2)
        if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
            ring = ring[:-1]
        keep = np.ones(len(ring), dtype=bool)
        keep[1:] = np.any(ring[1:] != ring[:-1], axis=1)
        ring = ring[keep]
        if len(ring) < 3 or polygon_area([tuple(map(Fraction, p)) for p in ring]) == 0:
            raise InputError(f"ring {number} of a flat polygon has fewer than 3 distinct vertices or no area")
        open_rings.append(ring)
    vertices, index = np.unique(np.concatenate(open_rings), axis=0, return_inverse=True)
    index = index.ravel()
    if len(vertices) != sum(len(ring) for ring in open_rings):
        raise InputError("a flat polygon's rings share a vertex: give a valid polygon (Processing: Fix geometries)")
    edges, start = [], 0
    for ring in open_rings:
        ids = index[start : start + len(ring)]
        edges += [(ids[i], ids[(i + 1) % len(ids)]) for i in range(len(ids))]
        start += len(ring)
    try:
        faces = constrained_triangulation(vertices, np.array(edges, dtype=np.int64))
    except InternalError:
        raise InputError(
            "a flat polygon's rings cross or touch themselves or each other: give a valid polygon "
            "(Processing: Fix geometries)"
        ) from None
    exact_rings = [[tuple(map(Fraction, p)) for p in ring] for ring in open_rings]
    # A centroid is on no ring's edge, so it is in the polygon when it is in an odd number of rings.
    centroids = [tuple(sum(Fraction(vertices[v][k]) for v in face) / 3 for k in (0, 1)) for face in faces]
    inside = [sum(in_simple_polygon(ring, centroid) for ring in exact_rings) % 2 == 1 for centroid in centroids]
    return vertices[faces[np.array(inside, dtype=bool)]].reshape(-1, 3, 2)


@dataclass(frozen=True)
class FlatError:
    """How far a TIN is from horizontal triangles (:func:`flat_error`).

    Attributes
    ----------
    max_error : float
        Largest vertical distance between the TIN and any point of any triangle it covers.
    uncovered : ndarray of float64, shape (t,)
        The area of each triangle that no TIN triangle covers.
    """

    max_error: float
    uncovered: np.ndarray


def flat_error(vertices: ArrayLike, tin: ArrayLike, triangles: ArrayLike, heights: ArrayLike) -> FlatError:
    """The exact error of a TIN over horizontal triangles: each TIN triangle is clipped to each
    triangle in rational arithmetic, and the TIN's plane is evaluated at every corner of every
    part (the error of a plane against a constant is extreme at a convex part's corners).

    Parameters
    ----------
    vertices : array_like, shape (v, 3)
    tin : array_like of int, shape (m, 3)
    triangles : array_like, shape (t, 3, 2)
    heights : array_like, shape (t,)

    Returns
    -------
    FlatError
        ``max_error`` rounded to the nearest float; the ``uncovered`` areas are exact before rounding.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    tin = np.asarray(tin, dtype=np.int64).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 2)
    heights = np.asarray(heights, dtype=np.float64).ravel()
    low, high = vertices[tin][:, :, :2].min(axis=1), vertices[tin][:, :, :2].max(axis=1)
    worst = Fraction(0)
    uncovered = np.zeros(len(triangles))
    for i, (triangle, height) in enumerate(zip(triangles, heights)):
        outline = _counter_clockwise(triangle)
        near = np.flatnonzero(
            np.all(low <= triangle.max(axis=0), axis=1) & np.all(high >= triangle.min(axis=0), axis=1)
        )
        covered = Fraction(0)
        for face in tin[near]:
            part = _clipped(outline, _counter_clockwise(vertices[face, :2]))
            if not part:
                continue
            a, b, c = _plane_through([tuple(Fraction(v) for v in vertices[k]) for k in face])
            for x, y in part:
                worst = max(worst, abs(a * x + b * y + c - Fraction(height)))
            covered += polygon_area(part) if len(part) > 2 else 0
        uncovered[i] = float(polygon_area(outline) - covered)
    return FlatError(max_error=float(worst), uncovered=uncovered)


def _plane_through(corners):
    """``(a, b, c)`` of the plane ``z = a x + b y + c`` through three points; exact."""
    (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = corners
    det = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    if det == 0:
        raise InputError("a TIN triangle has no area")
    a = ((z1 - z0) * (y2 - y0) - (z2 - z0) * (y1 - y0)) / det
    b = ((x1 - x0) * (z2 - z0) - (x2 - x0) * (z1 - z0)) / det
    return a, b, z0 - a * x0 - b * y0
