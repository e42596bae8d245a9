"""Boolean constraints with the subset property (3.1) of Agarwal & Suri, Section 3.

A constraint decides whether a closed region is an acceptable piece of a partition.  Each one here
depends only on which of its *witness points* the region covers, so every constraint has the same
small interface: :meth:`Constraint.holds` takes packed bitmasks of covered witnesses
(:mod:`.masks`) and answers per mask, memoized by the mask.  Covering fewer witnesses never turns
a yes into a no, which is condition (3.1).

- :class:`PlaneFit` (Theorem 6.3): some plane is within ε of every covered sample;
- :class:`Bichromatic` (Theorem 6.4): the region covers no red point;
- :class:`HorizontalTriangles` (Section 7): some plane is within ε of the parts of given horizontal
  triangles inside the region; its pieces must cover the triangles' area, not only their vertices
  (:attr:`Constraint.covers_area`).
"""

import itertools
from fractions import Fraction

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linprog

from ..errors import InputError
from . import masks as bitmasks
from .canonical import CanonicalLines, canonical_lines
from .geometry import Line, orientation
from .position import general_position

# Subsets of at most this many points get the four-point certificates of infeasibility.
MAX_POINTS_FOR_CERTIFICATES = 24
# Witness masks compared with the canonical lines per vectorized batch.
_MASKS_PER_BATCH = 1024


class Constraint:
    """C(region) as a function of the witness points the closed region covers.

    Attributes
    ----------
    witnesses : ndarray, shape (w, 2)
        Plane coordinates of the witness points in the original frame (floats, or Fractions in an
        object array).
    forbids_witnesses : bool
        True when C holds exactly on the regions that cover no witness (:class:`Bichromatic`):
        the engine's tables then keep one bit per trapezoid instead of a mask of witnesses.
    separate : ndarray or None
        Witnesses that no level of the point set may pass through (see :mod:`.position`).
    covers_area : bool
        True when the pieces must cover a region of the plane (Section 7's triangles), not only
        the point set: the dynamic program then tiles its trapezoids (both parts of a horizontal
        split keep the separating level) and :meth:`needs_piece` says which trapezoids hold some
        of that region.
    """

    forbids_witnesses = False
    separate = None
    covers_area = False

    def __init__(self, witnesses):
        self.witnesses = witnesses
        self._memo = {}
        self.decided = {"memo": 0}

    def canonical_lines(self, points: ArrayLike) -> CanonicalLines:
        """The canonical lines, in their general-position frame, that the engine uses to partition
        ``points`` under this constraint."""
        return canonical_lines(points, general_position(points, self.separate))

    def holds(self, masks):
        """Whether C = 1 for each packed mask of covered witnesses (shape (k, w_bytes))."""
        return self._memoized(masks, self._memo, self._decide, count=True)

    def needs_piece(self, masks):
        """For :attr:`covers_area` constraints: whether a trapezoid covering each packed mask of
        witnesses holds part of the region to cover (none for point constraints)."""
        return np.zeros(len(np.asarray(masks).reshape(-1, bitmasks.n_bytes(len(self.witnesses)))), dtype=bool)

    def _memoized(self, masks, memo, decide, count=False):
        """``decide`` per distinct packed mask, each mask decided once over the constraint's life."""
        masks = np.asarray(masks, dtype=np.uint8).reshape(-1, bitmasks.n_bytes(len(self.witnesses)))
        keys = [row.tobytes() for row in masks]
        unknown = {}
        for i, key in enumerate(keys):
            if key not in memo:
                unknown.setdefault(key, i)
        if count:
            self.decided["memo"] += len(keys) - len(unknown)
        if unknown:
            rows = list(unknown.values())
            for i, value in zip(rows, decide(masks[rows])):
                memo[keys[i]] = bool(value)
        return np.array([memo[key] for key in keys], dtype=bool)

    def _decide(self, masks):
        raise NotImplementedError


class Bichromatic(Constraint):
    """Theorem 6.4's constraint: the region contains no red point (its witnesses are the reds).

    The red points are kept off the levels of the blue ones (:mod:`.position`), so that every blue
    point has a zero-height trapezoid free of red points.
    """

    forbids_witnesses = True

    def __init__(self, red_xy):
        super().__init__(np.asarray(red_xy, dtype=np.float64).reshape(-1, 2))
        self.separate = self.witnesses

    def _decide(self, masks):
        return bitmasks.is_empty(masks)


class PlaneFit(Constraint):
    """Theorem 6.3's constraint: a plane ``z = a x + b y + c`` with ``lower_i <= z(p_i) <= upper_i``
    at every covered witness ``p_i``.

    With ``lower = z - ε`` and ``upper = z + ε`` this says the lifted sets A⁺ and A⁻ of the
    covered samples are separated by a plane, which is decided as the paper says, by a linear
    program (scipy's HiGHS) in the plane's three coefficients.  Two vectorized pre-filters run
    first so that the LP sees only undecided subsets: a least-squares plane (or an earlier
    certificate plane) within the bounds proves yes; two to four witnesses that no plane fits prove
    no.  By Helly's theorem in R³ an infeasible subset always contains such a group of at most four,
    so for up to ``MAX_POINTS_FOR_CERTIFICATES`` witnesses the LP only confirms yes answers.

    Parameters
    ----------
    xy : array_like, shape (w, 2)
        Witness positions (floats or Fractions; the fit uses their float values).
    lower, upper : array_like, shape (w,)
        Bounds on the plane's elevation at each witness, in z units.
    """

    def __init__(self, xy, lower, upper):
        xy = np.asarray(xy)
        super().__init__(xy)
        self.xy = np.asarray(xy, dtype=np.float64)
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        if np.any(self.lower > self.upper):
            raise InputError("a plane-fit witness has an empty elevation interval")
        self._centre = self.xy.mean(axis=0) if len(self.xy) else np.zeros(2)
        self._scale = max(float(np.abs(self.xy - self._centre).max(initial=0.0)), 1e-300)
        self._mid = (self.lower + self.upper) / 2
        self._z0 = float(self._mid.mean()) if len(self._mid) else 0.0
        self._design = np.column_stack([(self.xy - self._centre) / self._scale, np.ones(len(self.xy))])
        self._certificates = np.zeros((0, bitmasks.n_bytes(len(self.xy))), dtype=np.uint8)
        self._infeasible = self._small_infeasible_subsets() if len(self.xy) <= MAX_POINTS_FOR_CERTIFICATES else None
        self.decided.update(least_squares=0, certificate=0, infeasible_group=0, linear_program=0)

    @classmethod
    def within(cls, xy, z, tolerance):
        """The constraint for samples ``z`` at ``xy`` and the vertical tolerance ε."""
        z = np.asarray(z, dtype=np.float64)
        return cls(xy, z - tolerance, z + tolerance)

    def _decide(self, masks):
        n = len(self.xy)
        members = bitmasks.unpack(masks, n)
        answer = np.zeros(len(masks), dtype=bool)
        undecided = np.ones(len(masks), dtype=bool)

        fits = self._least_squares_fits(members)
        answer |= fits
        undecided &= ~fits
        self.decided["least_squares"] += int(fits.sum())
        if fits.any():
            self._certificates = np.concatenate([self._certificates, masks[fits]])

        for stage in ("certificate", "infeasible_group"):
            if not undecided.any():
                break
            rows = np.flatnonzero(undecided)
            if stage == "certificate":
                proven = self._covered_by_certificate(masks[rows])
                answer[rows[proven]] = True
            else:
                if self._infeasible is None or not len(self._infeasible):
                    continue
                proven = self._contains_infeasible(masks[rows])
            undecided[rows[proven]] = False
            self.decided[stage] += int(proven.sum())

        for row in np.flatnonzero(undecided):
            plane = self.fit(members[row])
            self.decided["linear_program"] += 1
            if plane is not None:
                answer[row] = True
                self._add_certificate(plane)
        return answer

    def _least_squares_fits(self, members):
        """True where the least-squares plane through the midpoints is within every bound."""
        weights = members.astype(np.float64)
        design = self._design
        normal = np.einsum("kn,ni,nj->kij", weights, design, design)
        rhs = np.einsum("kn,ni,n->ki", weights, design, self._mid - self._z0)
        coefficients = np.einsum("kij,kj->ki", np.linalg.pinv(normal), rhs)
        surface = coefficients @ design.T + self._z0
        ok = (surface >= self.lower) & (surface <= self.upper)
        return np.all(ok | ~members, axis=1)

    def _covered_by_certificate(self, masks):
        if not len(self._certificates):
            return np.zeros(len(masks), dtype=bool)
        covered = np.zeros(len(masks), dtype=bool)
        for start in range(0, len(self._certificates), 256):
            chunk = self._certificates[start : start + 256]
            covered |= (~(masks[:, None, :] & ~chunk[None, :, :]).any(axis=2)).any(axis=1)
        return covered

    def _contains_infeasible(self, masks):
        found = np.zeros(len(masks), dtype=bool)
        groups = self._infeasible
        for start in range(0, len(groups), 512):
            chunk = groups[start : start + 512]
            found |= (((masks[:, None, :] & chunk[None, :, :]) == chunk[None, :, :]).all(axis=2)).any(axis=1)
        return found

    def _add_certificate(self, plane):
        a, b, c = plane
        surface = a * self.xy[:, 0] + b * self.xy[:, 1] + c
        within = (surface >= self.lower) & (surface <= self.upper)
        self._certificates = np.concatenate([self._certificates, bitmasks.pack(within)[None, :]])

    def _small_infeasible_subsets(self):
        """Packed masks of the collinear triples and the quadruples that no plane fits.

        Four points whose xy affinely span the plane satisfy one affine dependency
        ``sum λ_i p_i = 0, sum λ_i = 0``; every plane then has ``sum λ_i z(p_i) = 0``, so the four
        bounds admit a plane iff 0 lies in ``[sum min(λ_i lower_i, λ_i upper_i), sum max(...)]``.
        Collinear triples have the dependency of their positions along their line.
        """
        n = len(self.xy)
        groups = []
        x, y = (self.xy - self._centre).T / self._scale
        for size in (3, 4):
            if n < size:
                continue
            combos = np.array(list(itertools.combinations(range(n), size)))
            if size == 3:
                lam, keep = self._triple_dependency(combos, x, y)
            else:
                lam, keep = self._quadruple_dependency(combos, x, y)
            low = np.minimum(lam * self.lower[combos], lam * self.upper[combos]).sum(axis=1)
            high = np.maximum(lam * self.lower[combos], lam * self.upper[combos]).sum(axis=1)
            bad = keep & ((low > 0) | (high < 0))
            for combo in combos[bad]:
                member = np.zeros(n, dtype=bool)
                member[combo] = True
                groups.append(bitmasks.pack(member))
        if not groups:
            return np.zeros((0, bitmasks.n_bytes(n)), dtype=np.uint8)
        return np.array(groups, dtype=np.uint8)

    def _triple_dependency(self, combos, x, y):
        xs, ys = x[combos], y[combos]
        collinear = np.array([_exactly_collinear(self.witnesses, combo) for combo in combos], dtype=bool)
        along = np.where(np.ptp(xs, axis=1, keepdims=True) >= np.ptp(ys, axis=1, keepdims=True), xs, ys)
        lam = np.column_stack([along[:, 2] - along[:, 1], along[:, 0] - along[:, 2], along[:, 1] - along[:, 0]])
        return lam, collinear & (np.abs(lam).sum(axis=1) > 0)

    def _quadruple_dependency(self, combos, x, y):
        xs, ys = x[combos], y[combos]
        lam = np.empty(xs.shape)
        for i in range(4):
            others = [j for j in range(4) if j != i]
            ax, ay = xs[:, others[0]], ys[:, others[0]]
            bx, by = xs[:, others[1]], ys[:, others[1]]
            cx, cy = xs[:, others[2]], ys[:, others[2]]
            lam[:, i] = (-1) ** i * ((bx - ax) * (cy - ay) - (cx - ax) * (by - ay))
        scale = np.abs(lam).max(axis=1)
        # Four points whose xy are (nearly) collinear carry no unique dependency: their triples do.
        return lam, scale > 1e-9

    def fit(self, members):
        """The plane ``(a, b, c)`` farthest inside the bounds at the witnesses ``members`` (a
        boolean mask), or None if no plane is within them (:func:`interval_plane`)."""
        members = np.asarray(members, dtype=bool)
        if not members.any():
            return (0.0, 0.0, self._z0)
        return interval_plane(self.xy[members], self.lower[members], self.upper[members])


def interval_plane(xy, lower, upper):
    """The plane ``z = a x + b y + c`` farthest inside the bounds ``lower_i <= z(xy_i) <=
    upper_i``, or None if no plane is within them: the LP of Theorem 6.3, ``min t`` subject to
    ``lower_i - t <= a x_i + b y_i + c <= upper_i + t`` (feasible when ``t <= 0``), by scipy's
    HiGHS in coordinates centred and scaled.

    Parameters
    ----------
    xy : ndarray, shape (n, 2), n >= 1
    lower, upper : ndarray, shape (n,)

    Returns
    -------
    (a, b, c) of floats, or None
    """
    xy = np.asarray(xy, dtype=np.float64)
    centre = xy.mean(axis=0)
    scale = max(float(np.abs(xy - centre).max(initial=0.0)), 1e-300)
    z0 = float((np.mean(lower) + np.mean(upper)) / 2)
    lower = np.asarray(lower, dtype=np.float64) - z0
    upper = np.asarray(upper, dtype=np.float64) - z0
    scale_z = max(float(np.abs(np.concatenate([lower, upper])).max()), 1e-300)
    design = np.column_stack([(xy - centre) / scale, np.ones(len(xy))])
    ones = np.ones((len(design), 1))
    a_ub = np.vstack([np.hstack([design, -ones]), np.hstack([-design, -ones])])
    b_ub = np.concatenate([upper, -lower]) / scale_z
    result = linprog(c=[0.0, 0.0, 0.0, 1.0], A_ub=a_ub, b_ub=b_ub, bounds=[(None, None)] * 4, method="highs")
    if result.status != 0 or result.x[3] > 1e-12:
        return None
    u, v, w = result.x[:3] * scale_z
    a, b = u / scale, v / scale
    return (float(a), float(b), float(w + z0 - a * centre[0] - b * centre[1]))


def _exactly_collinear(points, combo):
    a, b, c = (tuple(points[i]) for i in combo)
    return orientation(a, b, c) == 0


class HorizontalTriangles(PlaneFit):
    """Section 7's constraint: a plane within ε of every part of the horizontal triangles
    ``T_i`` (at heights ``h_i``) that lies in the region.

    The part of ``T_i`` in a canonical trapezoid Δ is the convex polygon ``T_i ∩ Δ``, and a plane is
    within ε of a polygon iff it is within ε at its corners.  Those corners are triangle
    vertices, crossings of triangle edges with canonical lines, and trapezoid corners (crossings
    of canonical sloped lines with levels) inside a triangle: these, each with its triangle's
    height, are the witnesses, so that the constraint is a :class:`PlaneFit` of the witnesses Δ
    covers, exact for every canonical trapezoid of ``lines``.  They are found in the working frame
    of ``lines`` and stored in the original one.

    The pieces must cover the triangles themselves, not only their vertices (the paper reaches
    that by Lemma 7.3's supplement of the partition of the vertices; here the dynamic program does
    it directly, :attr:`covers_area`): a canonical trapezoid Δ needs a piece when ``T_i ∩ Δ`` has
    positive area for some i, which holds exactly when the witnesses of ``T_i`` that Δ covers
    (among them the corners of ``T_i ∩ Δ``) are not all on one line (:meth:`needs_piece`).  A
    flat ``T_i ∩ Δ`` lies on an edge of Δ or of ``T_i``, all of them on canonical lines, so the
    test only asks whether the covered witnesses of ``T_i`` are at least three and all on one
    canonical line.

    Parameters
    ----------
    triangles : array_like, shape (t, 3, 2)
        Plane coordinates of the triangles: each of positive area, pairwise disjoint.
    heights : array_like, shape (t,)
    tolerance : float
        ε.
    lines : CanonicalLines, optional
        The canonical lines of the triangle vertices and the samples (default
        :func:`.canonical.canonical_lines` of ``triangles.reshape(-1, 2)`` followed by the samples'
        ``x, y``); the partition must be of those same points.
    samples : array_like, shape (n, 3), optional
        Sample points ``(x, y, z)`` the plane must also be within ε of (Theorem 7.4 with samples,
        as in Theorem 6.3): each is a witness of its own, and a trapezoid that covers one needs a
        piece.
    """

    covers_area = True

    def __init__(self, triangles, heights, tolerance, lines=None, samples=None):
        triangles = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 2)
        heights = np.asarray(heights, dtype=np.float64)
        for index, triangle in enumerate(triangles):
            if orientation(*(tuple(corner) for corner in triangle)) == 0:
                raise InputError(
                    f"horizontal triangle {index} has no area (its corners are on one line): "
                    "leave it out or give the triangles of a polygon's triangulation"
                )
        samples = np.zeros((0, 3)) if samples is None else np.asarray(samples, dtype=np.float64).reshape(-1, 3)
        if lines is None:
            lines = canonical_lines(np.concatenate([triangles.reshape(-1, 2), samples[:, :2]]))
        self.lines = lines
        shear = self.lines.shear
        found = {}

        for owner, (triangle, height) in enumerate(zip(triangles, heights)):

            def add(point, owner=owner, height=height):
                found.setdefault((Fraction(point[0]), Fraction(point[1]), float(height)), owner)

            corners = [shear.point(corner) for corner in triangle]
            for corner in corners:
                add(corner)
            edges = [(corners[i], corners[(i + 1) % 3]) for i in range(3)]
            for level in self.lines.levels:
                for a, b in edges:
                    if min(a[1], b[1]) <= level <= max(a[1], b[1]) and a[1] != b[1]:
                        add((Line(a, b).x_at(level), level))
            for line in self.lines.sloped:
                for a, b in edges:
                    crossing = _crossing(line, a, b)
                    if crossing is not None:
                        add(crossing)
            inside = _triangle_test(corners)
            for line in self.lines.sloped:
                for level in self.lines.levels:
                    corner = (line.x_at(level), level)
                    if inside(corner):
                        add(corner)
        count = len(found) + len(samples)
        xy = np.empty((count, 2), dtype=object)
        for i, (x, y, _) in enumerate(found):
            xy[i] = shear.point_back((x, y))
        for i, (x, y, _) in enumerate(samples, start=len(found)):
            xy[i] = (Fraction(x), Fraction(y))
        z = np.concatenate([[height for _, _, height in found], samples[:, 2]])
        super().__init__(xy, z - tolerance, z + tolerance)
        self.triangles = triangles
        self.heights = heights
        # The triangle of each witness, -1 for a sample.
        self.witness_triangle = np.concatenate(
            [np.fromiter(found.values(), dtype=np.int64, count=len(found)), np.full(len(samples), -1, dtype=np.int64)]
        )
        work = [(x, y) for x, y, _ in found] + [shear.point((x, y)) for x, y, _ in samples]
        self._on_lines = self._witnesses_on_lines(work)
        self._area_memo = {}

    def _witnesses_on_lines(self, work):
        """Packed masks of the witnesses (working frame ``work``) on each level and each sloped
        canonical line; exact."""
        x = np.array([p[0] for p in work], dtype=object)
        y = np.array([p[1] for p in work], dtype=object)
        rows = [y == level for level in self.lines.levels] + [line.side(x, y) == 0 for line in self.lines.sloped]
        return bitmasks.pack(np.array(rows, dtype=bool).reshape(-1, len(work)))

    def needs_piece(self, masks):
        """Whether a trapezoid covering each packed mask of witnesses meets some triangle in
        positive area (the witnesses of one triangle it covers span more than a line) or covers
        a sample; exact."""
        return self._memoized(masks, self._area_memo, self._meets_area)

    def _meets_area(self, masks):
        members = bitmasks.unpack(masks, len(self.witnesses))
        answer = members[:, self.witness_triangle < 0].any(axis=1)
        for owner in range(len(self.triangles)):
            part = members & (self.witness_triangle == owner)
            rows = np.flatnonzero(~answer & (part.sum(axis=1) >= 3))
            for start in range(0, len(rows), _MASKS_PER_BATCH):
                chunk = rows[start : start + _MASKS_PER_BATCH]
                packed = bitmasks.pack(part[chunk])
                on_one_line = (~(packed[:, None, :] & ~self._on_lines[None, :, :]).any(axis=2)).any(axis=1)
                answer[chunk] = ~on_one_line
        return answer

    def canonical_lines(self, points):
        if not np.array_equal(np.asarray(points, dtype=np.float64).reshape(-1, 2), self.lines.original):
            raise InputError("this HorizontalTriangles constraint was built for the canonical lines of other points")
        return self.lines


def _crossing(line, a, b):
    """The exact crossing of ``line`` with the closed segment ``ab``, or None."""
    sa = line.side(np.array([a[0]]), np.array([a[1]]))[0]
    sb = line.side(np.array([b[0]]), np.array([b[1]]))[0]
    if sa * sb > 0 or (sa == 0 and sb == 0):
        return None
    (dx, dy), (ox, oy) = line.direction, line.anchor
    ex, ey = Fraction(b[0]) - Fraction(a[0]), Fraction(b[1]) - Fraction(a[1])
    denominator = dx * ey - dy * ex
    t = (dx * (Fraction(oy) - Fraction(a[1])) - dy * (Fraction(ox) - Fraction(a[0]))) / denominator
    return (Fraction(a[0]) + t * ex, Fraction(a[1]) + t * ey)


def _triangle_test(corners):
    a, b, c = corners
    turn = orientation(a, b, c)

    def inside(p):
        signs = (orientation(a, b, p), orientation(b, c, p), orientation(c, a, p))
        return all(s * turn >= 0 for s in signs)

    return inside
