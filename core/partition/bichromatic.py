"""The planar bichromatic partition (Agarwal & Suri, Theorem 6.4) and its decision tree
(Theorem 6.5): disjoint triangles that cover every blue point and contain no red point.

Methods:

- ``"exact"`` (up to ``EXACT_LIMIT`` blue points): the optimal compliant partition (Theorem 6.2),
  with O(K_o log K_o) pieces;
- ``"greedy_cover"`` (up to ``GREEDY_COVER_LIMIT``): the greedy cover of Theorem 4.1, made
  recursively separable by Lemma 5.1 for the tree;
- ``"rectangles"`` (any number of points): disjoint boxes from a greedy axis-parallel decision
  tree (:mod:`.rectangles`), with the tree; no size guarantee;
- ``"delaunay_merge"`` (any number of points): the all-blue triangles of the Delaunay
  triangulation merged into convex quadrilaterals (:mod:`.delaunay_merge`); no size guarantee
  and no decision tree;
- ``"auto"``: exact up to ``EXACT_LIMIT`` blue points, else the rectangles.

The two partition methods run in the general-position frame of :mod:`.position`, so any point set
is handled, DEM samples on a grid included; points that round to a lattice (DEM cell centres in
degrees) are partitioned in their integer lattice coordinates (:func:`.position.snap_to_lattice`),
where a red point on a grid row between two blue ones is exactly on their line.  Each piece, a
closed trapezoid, is written as at most two triangles around the blue points routed to it
(:mod:`.outlines`): its tight trapezoid grown by a small margin, which also gives a piece of zero
area (a segment or point, where every wider canonical trapezoid would take in a red point) a thin
quadrilateral of positive area.  The decision tree keeps the pieces themselves as its +1 regions.

Float arithmetic runs in centred, scaled coordinates (:class:`.outlines.LocalFrame`).  A red point
closer to a blue one than ``SEPARATION`` times the independent check's tolerance (a few hundred
units in the last place of the coordinates, :mod:`.checks`) is refused with both points named: no
float triangles can keep them apart reliably.  Every result passes :func:`.checks.check_red_blue`.
"""

from dataclasses import dataclass
from fractions import Fraction
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from ..choices import choice_keys
from ..errors import InputError, InternalError
from ..hints import IsCancelled, Progress
from .checks import check_red_blue, coordinate_tolerance
from .compliant import compliant_partition
from .constraints import Bichromatic
from .decision_tree import DecisionTree
from .delaunay_merge import delaunay_merge
from .geometry import clip_convex, distinct_ring, polygon_area
from .greedy_cover import GREEDY_COVER_LIMIT, greedy_cover
from .outlines import LocalFrame, piece_outlines
from .position import snap_to_lattice
from .rectangles import rectangle_tree
from .separable import leaves, route, separable_from_partition

EXACT_LIMIT = 16
# The methods as (key, label) pairs, in the order of the Processing algorithm's METHOD enum.
METHODS = (
    ("auto", "Automatic"),
    ("exact", "Exact partition (Theorem 6.4)"),
    ("greedy_cover", "Greedy cover (Theorem 4.1)"),
    ("rectangles", "Rectangles (any size)"),
    ("delaunay_merge", "Delaunay merge (any size)"),
)
# Closest red and blue points accepted, in tolerances of the independent check.
SEPARATION = 16


@dataclass(frozen=True)
class BichromaticPartition:
    """Disjoint triangles covering the blue points and no red one, and (for the partition methods)
    a consistent decision tree.

    Attributes
    ----------
    pieces : list
        The partition's pieces: closed trapezoids (some may have zero area) in world coordinates,
        or in the lattice coordinates of ``lattice`` when the points were snapped to one; for
        ``"rectangles"`` and ``"delaunay_merge"`` convex polygons, arrays (k, 2) of world corners.
    triangles : ndarray of float64, shape (m, 3, 2)
        Counter-clockwise triangles of positive area, in world coordinates.
    triangle_piece : ndarray of int64, shape (m,)
        The piece of each triangle.
    area : ndarray of float64, shape (m,)
    tree : DecisionTree or None
        Consistent with R and B (+1 on every blue point, -1 on every red one); None for
        ``"delaunay_merge"``.
    method : str
        "exact", "greedy_cover", "rectangles" or "delaunay_merge".
    n_zero_area : int
        Pieces of zero area (written as thin quadrilaterals).
    shear : Fraction or None
        δ of the general-position frame (:mod:`.position`).
    lattice : Lattice or None
        The lattice the points were snapped to.
    n_pieces : int
        Quadrilaterals or triangles written, each as one or two triangles: the pieces that hold
        blue points (a zero-area piece written point by point counts once per point).
    tolerance : float
        τ of the independent check (world units).
    """

    pieces: list
    triangles: np.ndarray
    triangle_piece: np.ndarray
    area: np.ndarray
    tree: object
    method: str
    n_zero_area: int
    shear: object
    lattice: object
    n_pieces: int
    tolerance: float


def bichromatic_partition(
    red_xy: ArrayLike,
    blue_xy: ArrayLike,
    method: str = "auto",
    progress: Optional[Progress] = None,
    is_cancelled: Optional[IsCancelled] = None,
) -> BichromaticPartition:
    """Theorem 6.4: disjoint triangles covering ``blue_xy`` and containing no point of ``red_xy``.

    Parameters
    ----------
    red_xy, blue_xy : array_like, shape (r, 2) and (b, 2)
        Red and blue points (duplicates allowed); at least one blue point.
    method : {"auto", "exact", "greedy_cover", "rectangles", "delaunay_merge"}
        "auto" is exact up to ``EXACT_LIMIT`` distinct blue points, else the rectangles.

    Returns
    -------
    BichromaticPartition
        At most two triangles per piece (``len(triangles) <= 2 * n_pieces``).

    Raises
    ------
    InputError
        No blue point, non-finite coordinates, a red and a blue point at the same place or closer
        than float coordinates of their size separate (both named), or more blue points than the
        exact limit with ``method="exact"`` or than the greedy cover's.
    InternalError
        If the independent check finds a red point in a triangle, an uncovered blue point,
        overlapping triangles or a misclassified point (a bug).
    """
    red = np.asarray(red_xy, dtype=np.float64).reshape(-1, 2)
    blue = np.asarray(blue_xy, dtype=np.float64).reshape(-1, 2)
    if not len(blue):
        raise InputError("there is no blue point to cover: mark at least one point blue")
    for name, points in (("red", red), ("blue", blue)):
        if not np.isfinite(points).all():
            raise InputError(f"a {name} point has a coordinate that is not a finite number; remove it")
    blue_unique = np.unique(blue, axis=0)
    red_unique = np.unique(red, axis=0) if len(red) else red
    if len(red_unique):
        both = {tuple(p) for p in blue_unique} & {tuple(p) for p in red_unique}
        if both:
            shown = ", ".join(f"({x:g}, {y:g})" for x, y in sorted(both)[:5])
            raise InputError(
                f"{len(both)} places hold both a red and a blue point, e.g. {shown}: no partition can cover the "
                "blue one without containing the red one; fix or remove those points"
            )
    if method not in choice_keys(METHODS):
        raise InputError(
            f"the method is auto, exact or greedy_cover, or rectangles or delaunay_merge for large sets, got {method!r}"
        )
    if method == "auto":
        method = "exact" if len(blue_unique) <= EXACT_LIMIT else "rectangles"
    if method == "exact" and len(blue_unique) > EXACT_LIMIT:
        raise InputError(
            f"the exact partition supports at most {EXACT_LIMIT} distinct blue points, these are "
            f"{len(blue_unique)}; use the rectangles or the Delaunay merge (or the greedy cover up to "
            f"{GREEDY_COVER_LIMIT}) for larger sets"
        )
    if method == "greedy_cover" and len(blue_unique) > GREEDY_COVER_LIMIT:
        raise InputError(
            f"the greedy cover handles at most {GREEDY_COVER_LIMIT} distinct blue points (its tables grow "
            f"as n^6), these are {len(blue_unique)}; use the rectangles or the Delaunay merge, "
            "or partition smaller areas separately"
        )
    tolerance = coordinate_tolerance(blue_unique, red_unique)
    frame = LocalFrame.around(blue_unique, red_unique)
    _refuse_inseparable(red_unique, blue_unique, frame, tolerance)
    if method == "delaunay_merge":
        merged = delaunay_merge(red_unique, blue_unique, frame, tolerance, is_cancelled)
        result = BichromaticPartition(
            pieces=merged.pieces,
            triangles=merged.triangles,
            triangle_piece=merged.triangle_piece,
            area=_areas(merged.triangles),
            tree=None,
            method=method,
            n_zero_area=merged.n_fillers,
            shear=None,
            lattice=None,
            n_pieces=len(merged.pieces),
            tolerance=tolerance,
        )
    elif method == "rectangles":
        boxes = rectangle_tree(red_unique, blue_unique, frame, tolerance, is_cancelled)
        pieces = [np.column_stack([box[[0, 1, 1, 0], 0], box[[0, 0, 1, 1], 1]]) for box in boxes.boxes]
        triangles = np.array([corners[[0, 1, 2, 0, 2, 3]] for corners in pieces]).reshape(-1, 3, 2)
        result = BichromaticPartition(
            pieces=pieces,
            triangles=triangles,
            triangle_piece=np.repeat(np.arange(len(pieces)), 2),
            area=_areas(triangles),
            tree=boxes.tree,
            method=method,
            n_zero_area=0,
            shear=None,
            lattice=None,
            n_pieces=len(pieces),
            tolerance=tolerance,
        )
    else:
        result = _partition(red_unique, blue_unique, method, frame, tolerance, progress, is_cancelled)
    _check(result, red, blue)
    return result


def _partition(red, blue, method, frame, tolerance, progress, is_cancelled):
    """The exact or greedy-cover partition, its tree and its outlines."""
    snapped = snap_to_lattice(np.concatenate([blue, red]))
    lattice = None if snapped is None else snapped[0]
    blue_at, red_at = (blue, red) if snapped is None else np.split(snapped[1], [len(blue)])
    constraint = Bichromatic(red_at)
    if method == "exact":
        partition = compliant_partition(blue_at, constraint, progress, is_cancelled)
        tree, shear = partition.tree, partition.shear
    else:
        cover = greedy_cover(blue_at, constraint, progress=progress, is_cancelled=is_cancelled)
        tree, shear = separable_from_partition(cover.pieces, blue_at), cover.shear
    pieces = leaves(tree)
    owner = route(tree, blue_at[:, 0], blue_at[:, 1])
    every = np.concatenate([blue_at, red_at])
    box = (every[:, 0].min(), every[:, 0].max())
    polygons = [_bounded_polygon(piece, box) for piece in pieces]
    positive = [(k, polygon) for k, polygon in enumerate(polygons) if len(polygon) >= 3 and polygon_area(polygon) != 0]
    to_world = (lambda p: p) if lattice is None else lattice.to_world
    if lattice is not None:
        # The input points are within the lattice's residual of their nodes.
        tolerance = max(tolerance, 4 * lattice.residual)
    outlines = piece_outlines(pieces, owner, blue_at, red_at, to_world, frame, tolerance, positive)
    tree = DecisionTree.from_partition(tree)
    return BichromaticPartition(
        pieces=pieces,
        triangles=outlines.triangles,
        triangle_piece=outlines.triangle_piece,
        area=_areas(outlines.triangles),
        tree=tree if lattice is None else tree.map_lines(lattice.line_to_world),
        method=method,
        n_zero_area=len(polygons) - len(positive),
        shear=shear,
        lattice=lattice,
        n_pieces=outlines.n_outlines,
        tolerance=tolerance,
    )


def _refuse_inseparable(red, blue, frame, tolerance):
    """InputError naming the closest red and blue points when they are closer than ``SEPARATION``
    tolerances: float triangles of this size cannot reliably keep one in and the other out."""
    if not len(red):
        return
    distance, nearest = cKDTree(frame.local(red)).query(frame.local(blue))
    i = int(np.argmin(distance))
    if distance[i] * frame.unit < SEPARATION * tolerance:
        (bx, by), (rx, ry) = blue[i], red[nearest[i]]
        raise InputError(
            f"the blue point ({bx:.17g}, {by:.17g}) and the red point ({rx:.17g}, {ry:.17g}) are "
            f"{distance[i] * frame.unit:.3g} apart, closer than {SEPARATION * tolerance:.3g}, what float triangles at "
            "coordinates of this size can separate: merge, move or remove one of them"
        )


def _bounded_polygon(piece, box):
    """The closed piece cut to the vertical strip of ``box``: exact corners, counter-clockwise, in
    the original frame (a shear keeps vertical strips)."""
    frame, piece = piece.frame, piece.unsheared()
    x0, x1 = Fraction(box[0]), Fraction(box[1])
    bottom, top = Fraction(piece.bottom), Fraction(piece.top)
    polygon = [(x0, bottom), (x1, bottom), (x1, top), (x0, top)]
    if piece.left is not None:
        polygon = clip_convex(polygon, piece.left, keep=-1)
    if piece.right is not None:
        polygon = clip_convex(polygon, piece.right, keep=1)
    return [tuple(Fraction(v) for v in frame.point_back(p)) for p in distinct_ring(polygon)]


def _areas(triangles):
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    return np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / 2


def _check(result, red, blue):
    """The independent check of :mod:`.checks`, and the tree's labels, on every result."""
    problem = check_red_blue(result.triangles, red, blue, result.tolerance)
    if not problem and len(result.triangles) > 2 * result.n_pieces:
        problem = f"{len(result.triangles)} triangles for {result.n_pieces} pieces, more than two a piece"
    if not problem and result.tree is not None:
        labels_blue = result.tree.classify(blue[:, 0], blue[:, 1])
        labels_red = result.tree.classify(red[:, 0], red[:, 1]) if len(red) else np.zeros(0)
        if np.any(labels_blue != 1) or np.any(labels_red != -1):
            problem = "the decision tree misclassifies an input point"
    if problem:
        raise InternalError(f"internal error: the independent check of the red/blue partition failed: {problem}")
