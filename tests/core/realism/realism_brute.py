"""Brute force over the values of Claim 4 (Lubiw & Stroud): every node at an interval end point.

Claim 4 says an optimum for fewest extrema exists with every elevation in E = {lo_i, hi_i}; the
drain levels of Gray et al.'s minima optimum are lower bounds too, so the same set serves minima
and maxima alone.  Used on tiny inputs only (|E|^n terrains).
"""

import itertools

import numpy as np

from dem_simplifier.core.realism.extrema import count_extrema


def claim4_optimum(graph, lo, hi, key="n_extrema", boundary_drains=False):
    """The least ``key`` count over all terrains with values in E."""
    values = np.unique(np.concatenate([lo, hi]))
    choices = [values[(values >= a) & (values <= b)] for a, b in zip(lo, hi)]
    return min(getattr(count_extrema(graph, np.array(z), boundary_drains), key) for z in itertools.product(*choices))


def random_polygon_triangulation(rng, n):
    """A random triangulation of a convex n-gon (ears cut at random), vertices relabelled."""
    corners = list(range(n))
    triangles = []
    while len(corners) > 3:
        i = int(rng.integers(len(corners)))
        triangles.append((corners[i - 1], corners[i], corners[(i + 1) % len(corners)]))
        del corners[i]
    triangles.append(tuple(corners))
    return rng.permutation(n)[np.array(triangles)]


def random_tin(rng, n):
    """A Delaunay triangulation of n random points (interior vertices likely)."""
    from scipy.spatial import Delaunay

    return Delaunay(rng.random((n, 2))).simplices


def random_strip(rng, n_top, n_bottom):
    """A strip triangulation (Lubiw & Stroud, Figure 6): vertices at integer x on y = 1 (top) and
    y = 0 (bottom), triangles in path order, each step to the next top or bottom vertex at random."""
    top = np.sort(rng.choice(20, n_top, replace=False)).astype(float)
    bottom = np.sort(rng.choice(20, n_bottom, replace=False)).astype(float)
    xy = np.array([(x, 1.0) for x in top] + [(x, 0.0) for x in bottom])
    i, j, triangles = 0, 0, []
    while i < n_top - 1 or j < n_bottom - 1:
        if j == n_bottom - 1 or (i < n_top - 1 and rng.random() < 0.5):
            triangles.append((i, n_top + j, i + 1))
            i += 1
        else:
            triangles.append((i, n_top + j, n_top + j + 1))
            j += 1
    return xy, np.array(triangles)


def coplanar_optimum(xy, triangles, lo, hi, key="bends"):
    """The fewest bends (or patches) over all elevations in the intervals, by brute force over
    the sets of interior edges made flat: a set is possible when the linear program with one
    equality per edge (the four corners coplanar) is feasible; bends are the other edges,
    patches the components of the flat ones.  Sets are tried from the largest, and a set that
    cannot beat the best found is not tested."""
    from scipy.optimize import linprog
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from dem_simplifier.core.realism.triangles import triangle_adjacency

    adjacency = triangle_adjacency(xy, triangles)
    n, m, edges = len(xy), len(triangles), len(adjacency.first)
    best = edges if key == "bends" else m
    for size in range(edges, -1, -1):
        if key == "bends" and edges - size >= best:
            break
        for flat in itertools.combinations(range(edges), size):
            flat = list(flat)
            if key == "bends":
                value = edges - size
            else:
                joined = coo_matrix((np.ones(size), (adjacency.first[flat], adjacency.second[flat])), shape=(m, m))
                value = connected_components(joined, directed=False)[0]
            if value >= best:
                continue
            rows = np.zeros((size, n))
            for r, e in enumerate(flat):
                np.add.at(rows[r], adjacency.quads[e], adjacency.across_first[e])
            result = linprog(
                np.zeros(n),
                A_eq=rows if size else None,
                b_eq=np.zeros(size) if size else None,
                bounds=list(zip(lo, hi)),
                method="highs",
            )
            if result.status == 0:
                best = value
                if key == "bends":
                    return best
    return best


def roof_strip_case(rng):
    """A random strip (:func:`random_strip`, 6-10 vertices) with intervals around a roof of two
    planes meeting at x = 10, plus noise: room for few bends.  Returns ``xy, triangles, lo, hi``."""
    xy, triangles = random_strip(rng, int(rng.integers(3, 6)), int(rng.integers(3, 6)))
    z = np.where(xy[:, 0] < 10, 0.3 * xy[:, 0] + xy[:, 1], 3 - 0.2 * (xy[:, 0] - 10) + 2 * xy[:, 1])
    z = z + rng.normal(size=len(xy)) * 0.3
    half = rng.random(len(xy)) * 0.6
    return xy, triangles, z - half, z + half


def two_plane_tin_case(rng, n_max=7):
    """A Delaunay TIN of 6 to ``n_max`` points near a 12 x 12 grid, with intervals around two
    planes meeting at x = 6, plus noise.  Returns ``xy, triangles, z, lo, hi``."""
    from scipy.spatial import Delaunay

    n = int(rng.integers(6, n_max + 1))
    xy = rng.integers(0, 12, (n, 2)) + rng.random((n, 2)) * 0.1
    z = np.where(xy[:, 0] < 6, 0.5 * xy[:, 0], 3 + 0.1 * xy[:, 1]) + rng.normal(size=n) * 0.2
    half = rng.random(n) * 0.5
    return xy, Delaunay(xy).simplices, z, z - half, z + half
