"""Exact brute forces for 1.5D terrains (Lubiw & Stroud, Section 2), written apart from
``core.realism.profile``: rational arithmetic and Fourier–Motzkin elimination, no clipping.

A terrain's vertices z_i lie in [lo_i, hi_i]; between two *breakpoints* a and b it is straight,
so each z_i there is the interpolation of z_a and z_b.  The heights z_b that a straight piece
from a to b leaves possible, given an interval of z_a, form an interval (the projection of a
convex polygon), found by eliminating z_a.
"""

from fractions import Fraction


def piece_reach(x, lo, hi, a, b, start):
    """The interval of z_b over the straight pieces from a to b with z_a in ``start`` (a pair),
    inside every interval between; None if there is none.  Arguments are lists of Fractions."""
    # Bounds on u = z_a as c0 + c1 * v, v = z_b: u >= lower, u <= upper.
    lower, upper = [(start[0], Fraction(0))], [(start[1], Fraction(0))]
    for i in range(a + 1, b):
        t = (x[i] - x[a]) / (x[b] - x[a])
        # lo_i <= (1 - t) u + t v <= hi_i
        lower.append((lo[i] / (1 - t), -t / (1 - t)))
        upper.append((hi[i] / (1 - t), -t / (1 - t)))
    v_low, v_high = lo[b], hi[b]
    for l0, l1 in lower:
        for u0, u1 in upper:
            coefficient, bound = l1 - u1, u0 - l0  # coefficient * v <= bound
            if coefficient > 0:
                v_high = min(v_high, bound / coefficient)
            elif coefficient < 0:
                v_low = max(v_low, bound / coefficient)
            elif bound < 0:
                return None
    return (v_low, v_high) if v_low <= v_high else None


def _exact(x, lo, hi):
    return [[Fraction(float(v)) for v in values] for values in (x, lo, hi)]


def _union(intervals):
    merged = []
    for low, high in sorted(intervals):
        if merged and low <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], high))
        else:
            merged.append((low, high))
    return merged


def fewest_bends(x, lo, hi):
    """The fewest bends of any terrain in the intervals (a bend: an interior vertex where the
    polyline is not straight), exactly: over every set of breakpoints, by pieces, keeping the
    union of the heights each breakpoint can have with a given number of pieces before it."""
    x, lo, hi = _exact(x, lo, hi)
    n = len(x)
    if n <= 2:
        return 0
    reach = {0: [(lo[0], hi[0])]}
    for pieces in range(1, n):
        following = {}
        for a, intervals in reach.items():
            for b in range(a + 1, n):
                for start in intervals:
                    interval = piece_reach(x, lo, hi, a, b, start)
                    if interval is not None:
                        following.setdefault(b, []).append(interval)
        if n - 1 in following:
            return pieces - 1
        reach = {b: _union(intervals) for b, intervals in following.items()}
    raise AssertionError("two vertices are always joined by a straight piece")


def fewest_runs(x, lo, hi):
    """The fewest runs of consecutive segments, each stabbed by one line, that partition the
    segments (greedy longest runs; optimal, as a part of a stabbed run is stabbed).  Any path
    with k links gives such a partition into k runs, so this bounds the links from below."""
    x, lo, hi = _exact(x, lo, hi)
    n = len(x)
    runs, s = 0, 0
    while s < n:
        t = s
        while t + 1 < n and piece_reach(x, lo, hi, s, t + 1, (lo[s], hi[s])) is not None:
            t += 1
        runs, s = runs + 1, t + 1
    return runs


def bends_of(x, z, tolerance=1e-9):
    """Bends of the terrain ``z`` at ``x``: interior vertices where the slope changes by more than
    ``tolerance`` (the heights are floats rounded from exact ones)."""
    slopes = [(z[i + 1] - z[i]) / (x[i + 1] - x[i]) for i in range(len(x) - 1)]
    return sum(abs(slopes[i + 1] - slopes[i]) > tolerance * (1 + abs(slopes[i])) for i in range(len(slopes) - 1))
