"""An exact check of a TIN against scattered points, shared by the point tests.

Written apart from ``core/points/evaluate.py`` and sharing nothing with it: every decision is made
in rational arithmetic on the float inputs (``fractions.Fraction`` is exact for binary floats), so
near-collinear points, slivers and coordinates far from the origin cost it nothing.  The only
tolerance is for coverage: a point counts as covered when it lies in a triangle, or within
``COVERAGE_ULPS`` units in the last place of the largest coordinate of one (the resolution at which
the input's own positions are known: a hull point that rounding put a fraction of an ulp outside
the hull's edge is on it).  Meant for the small sets of the tests (a few hundred triangles).
"""

from fractions import Fraction

import numpy as np

COVERAGE_ULPS = 8


def _turn(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _fractions(points):
    return [tuple(Fraction(float(v)) for v in p) for p in np.asarray(points, dtype=np.float64)]


def overlapping_pair(corners):
    """Two triangles (counter-clockwise, exact corners) whose interiors meet, or None: two convex
    polygons are disjoint exactly when one's edge has the other wholly on its closed right."""
    low = np.array([[float(min(p[k] for p in t)) for k in (0, 1)] for t in corners])
    high = np.array([[float(max(p[k] for p in t)) for k in (0, 1)] for t in corners])
    for i in range(len(corners)):
        near = np.flatnonzero(np.all(low[i + 1 :] < high[i], axis=1) & np.all(high[i + 1 :] > low[i], axis=1)) + i + 1
        for j in near:
            separated = any(
                all(_turn(first[k], first[(k + 1) % 3], p) <= 0 for p in second)
                for first, second in ((corners[i], corners[j]), (corners[j], corners[i]))
                for k in range(3)
            )
            if not separated:
                return i, j
    return None


def exact_errors(x, y, z, vertices, triangles):
    """The TIN's largest vertical distance at each point over the triangles containing it, exactly
    (a list of Fractions); None for a point in no triangle.  A point just outside every
    triangle (within the resolution, see the module docstring) is measured at the nearest one,
    where the TIN is its value at the nearest point of the triangle's edge (the weights clamped)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    x, y, z = (np.asarray(a, dtype=np.float64) for a in (x, y, z))
    exact_vertices = _fractions(vertices[:, :2])
    heights = [Fraction(float(h)) for h in vertices[:, 2]]
    corners = [[exact_vertices[v] for v in t] for t in triangles]
    points = _fractions(np.column_stack([x, y]))
    resolution = COVERAGE_ULPS * float(np.spacing(np.abs(np.concatenate([vertices[:, :2].ravel(), x, y])).max()))
    low = vertices[triangles][:, :, :2].min(axis=1) - resolution
    high = vertices[triangles][:, :, :2].max(axis=1) + resolution
    errors = [None] * len(x)
    for p, (px, py, pz) in enumerate(zip(x, y, z)):
        candidates = np.flatnonzero((low[:, 0] <= px) & (px <= high[:, 0]) & (low[:, 1] <= py) & (py <= high[:, 1]))
        inside, near = [], []
        for t in candidates:
            a, b, c = corners[t]
            weights = [_turn(points[p], b, c), _turn(a, points[p], c), _turn(a, b, points[p])]
            if min(weights) >= 0:
                inside.append((t, weights))
                continue
            # A weight (a doubled area) over the opposite edge's length is the signed distance from
            # that edge: outside by at most the resolution counts as on the triangle.
            edges = [
                float(np.hypot(float(e[1][0] - e[0][0]), float(e[1][1] - e[0][1]))) for e in ((b, c), (c, a), (a, b))
            ]
            distance = max(-float(w) / edge for w, edge in zip(weights, edges))
            if distance <= resolution:
                near.append((distance, t, [max(w, 0) for w in weights]))
        chosen = inside or ([min(near, key=lambda item: item[0])[1:]] if near else [])
        for t, weights in chosen:
            value = sum(w * heights[v] for w, v in zip(weights, triangles[t])) / sum(weights)
            error = abs(value - Fraction(float(pz)))
            errors[p] = error if errors[p] is None else max(errors[p], error)
    return errors


def check_point_tin(x, y, z, vertices, triangles, tolerance):
    """What is wrong with a TIN as an ε-approximation of the points ``(x, y, z)``, exactly.

    Returns a list of problems (empty when the TIN is valid): a triangle clockwise or flat, two
    triangles whose interiors overlap, a point in no triangle, a point where the TIN is farther
    than ``tolerance`` from its elevation (in any triangle containing it; compared exactly).
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    exact_vertices = _fractions(vertices[:, :2])
    corners = [[exact_vertices[v] for v in t] for t in triangles]
    flat = [t for t, c in enumerate(corners) if _turn(*c) <= 0]
    if flat:
        return [f"{len(flat)} triangles are clockwise or flat (e.g. {triangles[flat[0]].tolist()})"]
    problems = []
    pair = overlapping_pair(corners)
    if pair is not None:
        problems.append(f"triangles {pair[0]} and {pair[1]} overlap")
    errors = exact_errors(x, y, z, vertices, triangles)
    uncovered = sum(error is None for error in errors)
    if uncovered:
        problems.append(f"{uncovered} points are in no triangle")
    tolerance = Fraction(float(tolerance))
    problems += [
        f"point {p} is {float(e):.6g} from the TIN" for p, e in enumerate(errors) if e is not None and e > tolerance
    ]
    return problems
