"""General position for the partition engine: an exact shear that gives every point its own level.

Agarwal & Suri assume points in general position.  The dynamic program of Section 6 indexes levels
by points, and on inputs such as DEM samples (a regular grid: whole rows share a y, many triples
are collinear) a point with forbidden witnesses on its own row cannot be isolated: a split by a
canonical line ℓ never yields the zero-width piece (ℓ, ℓ).  The engine therefore works in a
sheared frame ``(x, y + δ x)`` (:class:`~.geometry.Shear`) with a rational δ = 2^-k below a
quarter of every slope ratio ``|Δy| / |Δx|`` between two points of P and between a point of P and
a witness that must stay off the levels (a red point):

- no two of those points share a level, because ``Δy + δ Δx = 0`` would need ``δ = |Δy / Δx|``
  (or ``Δx = 0`` with ``Δy = 0``: the same point, refused), and the levels are ordered as the
  points' ``(y, x)``;
- so the horizontal line through a point of P holds no other point of P and no red point, and the
  zero-height trapezoid there is that point alone: every point can be isolated, a compliant
  partition always exists, and the DP reaches it;
- the shear is an affine map of determinant 1, so it keeps containment, collinearity (collinear
  triples stay collinear: one canonical line holds them all, and closed side tests still count
  points on it as inside), orientation and areas, and maps triangles to triangles and terrains to
  terrains with the same vertical distances.  A constraint depends on the covered subset only, so
  it is evaluated on the original coordinates; K_o, counted in triangles (Theorem 6.4) or terrain
  vertices (Theorem 6.3), is the same in both frames, and every bound of the paper carries over;
- results are mapped back by the inverse shear: sloped canonical lines through two points are the
  same lines; a level becomes the line of slope -δ through its point, so the pieces' top and bottom
  edges have that slope in the original frame.

The canonical family in the original frame is thus the lines through two points of P (rows of a
grid included) and the lines of slope -δ through each point, which is L(P') of the sheared set P'.

Lattices whose float coordinates are rounded (:func:`snap_to_lattice`): cell centres of a DEM in
degrees (steps of 1/1200°, not binary fractions) are only *nearly* collinear in floating point, so
exact predicates see three points of a grid row as a very thin triangle, and a piece whose edge
passes 1e-16 beside a point yields sliver triangles and red points "on" blue triangles in any
floating-point check.  The pipelines (:func:`~..points.point_tin.simplify_points`,
:func:`.bichromatic.bichromatic_partition`) therefore run the engine on the integer lattice
coordinates of such points, where collinearity is exact, and map the results back: TIN vertices
at the input positions, triangle corners by the lattice's affine map, decision-tree lines moved by
a margin above the rounding so that every input point is routed as its lattice node.
"""

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from .geometry import Line, Shear

# Largest δ used: the levels stay close to horizontal even where the points' slope ratios are large.
MAX_SHEAR = Fraction(1, 16)
# Below this the float ratios might have underflowed.
_SMALLEST_SHEAR = 2.0**-1000
# Pairs of points compared per vectorized batch.
_PAIRS_PER_BATCH = 1 << 20


def general_position(points: ArrayLike, separate: Optional[ArrayLike] = None) -> Shear:
    """The shear that puts ``points`` in general position for the partition engine.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        The point set P (floats); distinct.
    separate : array_like, shape (r, 2), optional
        Witness points that must not lie on a level of P (the red points of Theorem 6.4).

    Returns
    -------
    Shear
        ``δ = 2^-k`` at most a quarter of every ratio ``|Δy| / |Δx|`` (both non-zero) between two
        points of P or between a point of P and one of ``separate``, and at most ``MAX_SHEAR``.
        The ratios are computed in floating point, whose relative error (a few units in the last
        place) the factor 4 absorbs, so the bound holds for the exact ratios.

    Raises
    ------
    InputError
        If a point of ``separate`` is at the place of a point of P (no shear separates them).
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    others = (
        points if separate is None else np.concatenate([points, np.asarray(separate, dtype=np.float64).reshape(-1, 2)])
    )
    smallest = math.inf
    step = max(1, _PAIRS_PER_BATCH // max(1, len(points)))
    for start in range(0, len(others), step):
        chunk = others[start : start + step]
        dx = np.abs(points[:, None, 0] - chunk[None, :, 0])
        dy = np.abs(points[:, None, 1] - chunk[None, :, 1])
        if separate is not None and start + len(chunk) > len(points):
            witness = np.arange(start, start + len(chunk)) >= len(points)
            same = (dx == 0) & (dy == 0) & witness[None, :]
            if same.any():
                i, _ = np.argwhere(same)[0]
                raise InputError(
                    f"a witness point and a point of the set are both at ({points[i, 0]:g}, {points[i, 1]:g}): "
                    "no partition can separate them"
                )
        sloped = (dx > 0) & (dy > 0)
        if sloped.any():
            smallest = min(smallest, float((dy[sloped] / dx[sloped]).min()))
    quarter = min(smallest / 4, float(MAX_SHEAR))
    if quarter < _SMALLEST_SHEAR:
        raise InputError(
            "the points' coordinates differ by more than 300 orders of magnitude between x and y; rescale them"
        )
    _, exponent = math.frexp(quarter)
    return Shear(Fraction(2) ** (exponent - 1))


# Largest distance, in steps, of a point from its lattice node for the points to count as a lattice.
LATTICE_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Lattice:
    """The axis-aligned lattice ``origin + (i * step_x, j * step_y)`` that points round to.

    Attributes
    ----------
    origin, step : tuple of float
        Steps are positive, so the map from lattice to world keeps orientations.
    residual : float
        The largest distance, in world units, of a point from its node.
    """

    origin: tuple
    step: tuple
    residual: float

    def to_world(self, point):
        """The exact world position (Fractions) of a lattice point (any rational coordinates)."""
        return tuple(Fraction(o) + Fraction(s) * Fraction(v) for o, s, v in zip(self.origin, self.step, point))

    def points_to_world(self, points):
        """World positions (floats) of lattice points (n x 2, floats or Fractions)."""
        return np.array([[float(v) for v in self.to_world(p)] for p in np.asarray(points).reshape(-1, 2)]).reshape(
            -1, 2
        )

    def line_to_world(self, line):
        """The world line of a lattice line, through float points, moved towards its positive side
        by a margin of 4 residuals and a few units in the last place: input points on the lattice
        line stay on its non-positive side, points off it keep their side (a lattice point off a
        line through lattice points is at least a step / |direction| away)."""
        start = self.to_world(line.anchor)
        direction = line.direction
        end = self.to_world((Fraction(line.anchor[0]) + direction[0], Fraction(line.anchor[1]) + direction[1]))
        (x0, y0), (x1, y1) = (tuple(map(float, start)), tuple(map(float, end)))
        normal = np.array([y0 - y1, x1 - x0])
        normal /= np.hypot(*normal)
        scale = max(map(abs, (x0, y0, x1, y1)))
        margin = 4 * self.residual + 64 * np.finfo(np.float64).eps * scale
        return Line(
            (x0 + margin * normal[0], y0 + margin * normal[1]), (x1 + margin * normal[0], y1 + margin * normal[1])
        )


def snap_to_lattice(
    points: ArrayLike, tolerance: float = LATTICE_TOLERANCE
) -> Optional[tuple[Lattice, NDArray[np.float64]]]:
    """The lattice that ``points`` round to, and their integer lattice coordinates.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Distinct points.
    tolerance : float
        Largest distance from a node, in steps.

    Returns
    -------
    (Lattice, ndarray of float64, shape (n, 2)) or None
        None when the points are on no axis-aligned lattice within the tolerance, when two of them
        round to one node, or when they are on one exactly (then their float coordinates are
        already exactly collinear where the lattice is, and nothing is gained).
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    axes = [axis_lattice(points[:, k], tolerance) for k in range(2)]
    if any(axis is None for axis in axes):
        return None
    (x0, dx, i), (y0, dy, j) = axes
    nodes = np.column_stack([i, j])
    if len(np.unique(nodes, axis=0)) < len(points):
        return None
    world = np.column_stack([x0 + i * dx, y0 + j * dy])
    if np.array_equal(world, points) and _exact_lattice(points, x0, dx, y0, dy, nodes):
        return None
    residual = float(np.hypot(*(world - points).T).max())
    return Lattice((x0, y0), (dx, dy), residual), nodes


def axis_lattice(values, tolerance):
    """``(origin, step, indices)`` of one coordinate on an arithmetic progression, or None.

    ``values`` (n,) lie within ``tolerance`` steps of ``origin + indices * step``, with the
    origin their smallest and the indices float64 integers; None when no step that divides
    their smallest gap into 1 to 4 parts fits them.
    """
    distinct = np.unique(values)
    if len(distinct) == 1:
        return float(distinct[0]), 1.0, np.zeros(len(values))
    gaps = np.diff(distinct)
    for divisor in (1, 2, 3, 4):
        step = gaps.min() / divisor
        counts = np.round(gaps / step)
        if np.all(np.abs(gaps - counts * step) <= tolerance * step):
            step = (distinct[-1] - distinct[0]) / counts.sum()
            indices = np.round((values - distinct[0]) / step)
            if np.all(np.abs(values - (distinct[0] + indices * step)) <= tolerance * step):
                return float(distinct[0]), float(step), indices
    return None


def _exact_lattice(points, x0, dx, y0, dy, nodes):
    """Are the float points exactly ``origin + node * step`` in rational arithmetic?"""
    return all(
        Fraction(x) == Fraction(x0) + Fraction(dx) * int(i) and Fraction(y) == Fraction(y0) + Fraction(dy) * int(j)
        for (x, y), (i, j) in zip(points, nodes)
    )
