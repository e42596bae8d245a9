"""A plain recursion over all compliant splits (Agarwal & Suri, Section 6), for tiny inputs.

It shares nothing with the dynamic program's tables or with ``core``: every region is a
(bottom, top, left, right) of exact rationals and lines, its points are found by direct rational
arithmetic, and every horizontal or sloped canonical split is tried recursively (memoized by the
region only).  The general-position shear is computed here too (:func:`general_position_shear`).
"""

from fractions import Fraction
from functools import cache
from itertools import combinations, product

# The largest shear the engine's rule allows (the levels stay near horizontal).
LARGEST_SHEAR = Fraction(1, 16)


def _cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def general_position_shear(points, separate=()):
    """The shear ``δ`` of the engine's general-position rule, in exact rationals: the largest power
    of two at most a quarter of every ratio ``|Δy| / |Δx|`` (both non-zero) between two points of
    ``points`` or between a point and one of ``separate``, and at most 1/16.  Any δ below all those
    ratios orders the levels ``y + δ x`` as ``(y, x)``; the same rule is used because the family of
    compliant partitions can still change with δ where two canonical lines cross nearly level with
    a point."""
    exact = [(Fraction(x), Fraction(y)) for x, y in points]
    others = exact + [(Fraction(x), Fraction(y)) for x, y in separate]
    ratios = [abs((a[1] - b[1]) / (a[0] - b[0])) for a, b in product(exact, others) if a[0] != b[0] and a[1] != b[1]]
    bound = min([ratio / 4 for ratio in ratios] + [LARGEST_SHEAR])
    delta = Fraction(1)
    while delta > bound:
        delta /= 2
    return delta


def sheared(points, delta):
    """The points moved into general position by plain rational arithmetic: (x, y + δ x)."""
    return [(Fraction(x), Fraction(y) + delta * Fraction(x)) for x, y in points]


def brute_force_size(points, allowed, needed=None):
    """Size of an optimal compliant partition of ``points`` (tuples of floats or Fractions).

    ``allowed(frozenset_of_covered_point_ids, region)`` decides C; witnesses other than the points
    are the caller's, through ``allowed``.  Regions are slabs between two levels bounded on the
    left and right by lines through two points, or by nothing (at infinity).  Without ``needed``
    a horizontal split gives its level to the lower part and starts the upper one at the next
    level, and a region needs a piece when it covers a point; with ``needed(region)`` (for
    constraints whose pieces must cover an area) the two parts share the level and ``needed``
    says which regions need a piece.
    """
    exact = [(Fraction(x), Fraction(y)) for x, y in points]
    levels = sorted({p[1] for p in exact})
    lines = set()
    for a, b in combinations(exact, 2):
        if a[1] != b[1]:
            low, high = sorted([a, b], key=lambda p: p[1])
            on = sorted((p for p in exact if _cross(low, high, p) == 0), key=lambda p: p[1])
            lines.add((on[0], on[-1]))
    lines = sorted(lines)

    def x_at(line, y):
        (x0, y0), (x1, y1) = line
        return x0 + (y - y0) * (x1 - x0) / (y1 - y0)

    def inside(region, p):
        bottom, top, left, right = region
        if not bottom <= p[1] <= top:
            return False
        if left is not None and p[0] < x_at(left, p[1]):
            return False
        return right is None or p[0] <= x_at(right, p[1])

    def edge_x(line, y, default):
        return default if line is None else x_at(line, y)

    @cache
    def sigma(region):
        covered = frozenset(i for i, p in enumerate(exact) if inside(region, p))
        if not (covered if needed is None else needed(region)):
            return 0
        if allowed(covered, region):
            return 1
        bottom, top, left, right = region
        best = float("inf")
        inner = [y for y in levels if bottom <= y <= top]
        cuts = zip(inner, inner[1:]) if needed is None else ((y, y) for y in inner[1:-1])
        for below, above in cuts:
            best = min(best, sigma((bottom, below, left, right)) + sigma((above, top, left, right)))
        for line in lines:
            ends = []
            for y in (bottom, top):
                lo = edge_x(left, y, None)
                hi = edge_x(right, y, None)
                x = x_at(line, y)
                ends.append((lo is None or lo <= x) and (hi is None or x <= hi))
            if not all(ends):
                continue
            if any(
                side is not None and all(x_at(side, y) == x_at(line, y) for y in (bottom, top))
                for side in (left, right)
            ):
                continue  # the line is one of the region's sides
            best = min(best, sigma((bottom, top, left, line)) + sigma((bottom, top, line, right)))
        return best

    return sigma((levels[0], levels[-1], None, None)), inside
