"""Coplanar features within the intervals: fewest patches and bends (Lubiw & Stroud #2, Section 4).

A *patch* is a maximal set of coplanar triangles connected edge to edge; a *bend* is an interior
edge whose two triangles are not coplanar.  Minimising either is strongly NP-complete on a
general triangulation (Theorem 6, by reduction from monotone rectilinear planar 3-SAT), so:

- :func:`fewest_bends_strip` is the 5-approximation of Theorem 5 for triangulations whose
  triangles form a path inside a strip (all vertices on two horizontal lines, where
  patches = bends + 1): greedy longest coplanar runs by linear programming, the fans between
  them reduced to the 1.5D minimum-link path of Theorem 2;
- :func:`grow_patches` is a heuristic for any TIN: region growing with a linear-programming
  feasibility check per patch (documented there), measured against brute force in the tests.

:func:`count_patches` counts both objectives, with a vertical tolerance for "coplanar".
"""

import functools
import itertools
from collections import deque
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import check_cancelled
from ..hints import IsCancelled
from .profile import min_link_profile
from .triangles import DEGENERATE_RELATIVE_AREA, Adjacency, across_form, interior_edges

# Two triangles are coplanar when neither's far corner is more than this fraction of the
# elevations' span (max hi - min lo) off the other's plane: far above the linear programs'
# rounding, far below any real relief.
FLAT_TOLERANCE = 1e-7
# Patches of up to this many corners are widened by the exact Helly test, larger ones by an LP.
HELLY_MAX_CORNERS = 9


def flat_tolerance(lo, hi):
    """The vertical tolerance, in z units, below which :func:`count_patches` calls two triangles
    coplanar: ``FLAT_TOLERANCE`` times the span of the bounds (at least of 1)."""
    span = float(np.max(hi) - np.min(lo)) if len(lo) else 0.0
    return FLAT_TOLERANCE * max(span, 1.0)


def flat_edges(adjacency, z, tolerance):
    """Mask of the interior edges whose two triangles are coplanar within ``tolerance``."""
    z = np.asarray(z, dtype=np.float64)[adjacency.quads]
    first = np.abs(np.sum(adjacency.across_first * z, axis=1))
    second = np.abs(np.sum(adjacency.across_second * z, axis=1))
    return np.maximum(first, second) <= tolerance


def count_patches(n_triangles: int, adjacency: Adjacency, z: ArrayLike, tolerance: float) -> tuple[int, int]:
    """``(patches, bends)`` of the terrain ``z``.

    Parameters
    ----------
    n_triangles : int
        The triangles that ``adjacency`` indexes (those with an area).
    adjacency : Adjacency
    z : ndarray, shape (n,)
    tolerance : float
        Vertical tolerance of coplanarity, in z units (:func:`flat_tolerance`).

    Returns
    -------
    patches : int
        Connected components of the triangles joined across their flat edges.
    bends : int
        Interior edges that are not flat.
    """
    flat = flat_edges(adjacency, z, tolerance)
    graph = coo_matrix(
        (np.ones(int(flat.sum())), (adjacency.first[flat], adjacency.second[flat])), shape=(n_triangles, n_triangles)
    )
    patches = connected_components(graph, directed=False)[0] if n_triangles else 0
    return int(patches), int(np.count_nonzero(~flat))


def central_plane(xy, lo, hi):
    """A plane ``z = a x + b y + c`` inside every interval ``[lo_v, hi_v]`` at ``xy_v``, or None.

    The linear program maximises the margin t in [0, 1] with ``lo + t·h <= plane <= hi - t·h``
    (h the half-widths): feasible exactly when t >= 0, and the optimum keeps the plane away
    from the bounds, which leaves neighbours the most room.  Coordinates are centred and scaled
    first, so HiGHS's tolerances are relative.

    Returns
    -------
    (a, b, c) or None
        In the coordinates of ``xy`` (see :func:`plane_at`).
    """
    xy, lo, hi = np.asarray(xy, dtype=np.float64), np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    origin, size = xy.mean(axis=0), max(float(np.ptp(xy, axis=0).max()), 1e-300)
    base, span = float(lo.min()), max(float(hi.max() - lo.min()), 1e-300)
    p = (xy - origin) / size
    low, high = (lo - base) / span, (hi - base) / span
    half = (high - low) / 2
    rows = np.column_stack([p, np.ones(len(p))])
    A_ub = np.vstack([np.column_stack([-rows, half]), np.column_stack([rows, half])])
    b_ub = np.concatenate([-low, high])
    result = linprog([0, 0, 0, -1], A_ub=A_ub, b_ub=b_ub, bounds=[(None, None)] * 3 + [(0, 1)], method="highs")
    if result.status != 0:
        return None
    a, b, c, _ = result.x
    a, b = span * a / size, span * b / size
    return a, b, base + span * c - a * origin[0] - b * origin[1]


def plane_at(plane, xy):
    """Elevations of the plane ``(a, b, c)`` at ``xy`` (shape (..., 2))."""
    a, b, c = plane
    xy = np.asarray(xy, dtype=np.float64)
    return a * xy[..., 0] + b * xy[..., 1] + c


def plane_through(p, q, r):
    """The plane ``(a, b, c)`` through three points ``(x, y, z)`` not collinear in x, y."""
    ux, uy, uz = q[0] - p[0], q[1] - p[1], q[2] - p[2]
    vx, vy, vz = r[0] - p[0], r[1] - p[1], r[2] - p[2]
    det = ux * vy - uy * vx
    a, b = (uz * vy - uy * vz) / det, (ux * vz - uz * vx) / det
    return a, b, p[2] - a * p[0] - b * p[1]


def form_reaches_zero(form, low, high, tolerance=0.0):
    """Whether the linear forms ``form · z`` (rows) reach 0 within ``tolerance`` over the boxes
    ``low <= z <= high`` (same shape as ``form``)."""
    smallest = np.sum(np.where(form > 0, form * low, form * high), axis=-1)
    largest = np.sum(np.where(form > 0, form * high, form * low), axis=-1)
    return (smallest <= tolerance) & (largest >= -tolerance)


def pair_feasible(adjacency, lo, hi, tolerance=0.0):
    """Mask of the interior edges whose two triangles can be coplanar at all: the linear form
    ``z_v - P(v)`` of :class:`~.triangles.Adjacency` reaches 0 over the four corners' boxes.
    For two triangles this is exact; for a patch across the edge it is a necessary condition."""
    quads = adjacency.quads
    return form_reaches_zero(adjacency.across_first, lo[quads], hi[quads], tolerance)


def central_four(form, low, high):
    """Elevations of four points in their boxes on which ``form · z = 0`` (they are coplanar),
    moving the least from the boxes' middles relative to their half-widths (the four-point case
    of :func:`central_plane`, in closed form): every point moves the same fraction of its
    half-width, in the direction that brings the form to 0.  Assumes the form reaches 0."""
    middle, half = (low + high) / 2, (high - low) / 2
    value = float(form @ middle)
    spread = float(np.abs(form) @ half)
    fraction = min(abs(value) / spread, 1.0) if spread > 0 else 0.0
    return np.clip(middle - np.sign(value) * np.sign(form) * fraction * half, low, high)


def grow_patches(
    xy: NDArray[np.float64],
    triangles: NDArray[np.int64],
    adjacency: Adjacency,
    lo: ArrayLike,
    hi: ArrayLike,
    start: ArrayLike,
    tolerance: float,
    is_cancelled: Optional[IsCancelled] = None,
) -> NDArray[np.float64]:
    """A heuristic for fewest patches on any TIN: region growing with a feasibility LP per patch.

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
    triangles : ndarray of int, shape (m, 3)
        The triangles with an area (those ``adjacency`` indexes).
    adjacency : Adjacency
    lo, hi, start : ndarray, shape (n,)
    tolerance : float
        Vertical tolerance of coplanarity (:func:`flat_tolerance`).
    is_cancelled : callable() -> bool, optional
        Polled between patches.

    Returns
    -------
    ndarray of float64, shape (n,)
        Inside ``[lo, hi]``.

    Notes
    -----
    Seeds are taken in decreasing number of edges across which they could be coplanar with a
    neighbour (:func:`pair_feasible`), so patches start where the terrain is flat.  A patch
    starts as the plane through its seed's elevations (``start``, or those fixed by earlier
    patches) and grows breadth first across pair-feasible edges.  A triangle joins when its new
    corner's interval contains the current plane; else, when one plane can pass through the
    intervals of all the patch's corners and the new one, and the patch takes that plane.  That
    test is exact and in closed form while the patch is one triangle (:func:`central_four`);
    for larger patches the new corner must first pass the four-point test against every
    triangle of the patch (necessary), then the linear program of :func:`central_plane`
    decides.  A finished patch fixes its corners on its plane, so later patches pass through
    them; each triangle is in one grown patch, so the terrain has at most as many patches as
    were grown.
    """
    xy = np.asarray(xy, dtype=np.float64)
    local = (xy - xy.mean(axis=0)) if len(xy) else xy  # planes in local coordinates: no cancellation
    low, high = np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)
    value = np.clip(np.asarray(start, dtype=np.float64), low, high)
    m = len(triangles)
    feasible = pair_feasible(adjacency, low, high, tolerance)
    ends = np.concatenate([adjacency.first[feasible], adjacency.second[feasible]])
    others = np.concatenate([adjacency.second[feasible], adjacency.first[feasible]])
    order = np.argsort(ends, kind="stable")
    others = others[order].tolist()
    starts = np.searchsorted(ends[order], np.arange(m + 1))
    seeds = np.argsort(-np.diff(starts), kind="stable").tolist()
    starts = starts.tolist()
    corners = np.asarray(triangles, dtype=np.int64)
    corner_lists = corners.tolist()
    points = local.tolist()
    patch = np.full(m, -1, dtype=np.int64)
    for count, seed in enumerate(seeds):
        if patch[seed] >= 0:
            continue
        if count % 256 == 0:
            check_cancelled(is_cancelled)
        patch[seed] = seed
        grown = [seed]
        members = set(corner_lists[seed])
        plane = plane_through(*[(*points[v], value[v]) for v in corner_lists[seed]])
        queue = deque(t for t in others[starts[seed] : starts[seed + 1]] if patch[t] < 0)
        while queue:
            t = queue.popleft()
            if patch[t] >= 0:
                continue
            new = [v for v in corner_lists[t] if v not in members]
            if new:
                v = new[0]
                a, b, c = plane
                height = a * points[v][0] + b * points[v][1] + c
                if not low[v] - tolerance <= height <= high[v] + tolerance:
                    wider = _wider_plane(local, points, corners, grown, members, v, low, high, tolerance)
                    if wider is None:
                        continue
                    plane = wider
            patch[t] = seed
            grown.append(t)
            members.update(new)
            queue.extend(u for u in others[starts[t] : starts[t + 1]] if patch[u] < 0)
        a, b, c = plane
        for v in members:
            value[v] = low[v] = high[v] = min(max(a * points[v][0] + b * points[v][1] + c, low[v]), high[v])
    return value


def _wider_plane(xy, points, corners, grown, members, v, low, high, tolerance):
    """A plane through the boxes of the patch's corners and of v, or None (see :func:`grow_patches`)."""
    if len(grown) == 1:
        return _four_point_plane(points, corners[grown[0]].tolist(), v, low, high, tolerance)
    ids = np.array(sorted(members))
    if len(ids) <= HELLY_MAX_CORNERS:
        return _helly_plane(xy, ids, v, low, high, tolerance)
    tri = corners[grown]
    form = across_form(xy, np.full(len(tri), v), tri[:, 0], tri[:, 1], tri[:, 2])
    quads = np.column_stack([np.full(len(tri), v), tri])
    if not np.all(form_reaches_zero(form, low[quads], high[quads], tolerance)):
        return None
    ids = np.append(ids, v)
    return central_plane(xy[ids], low[ids], high[ids])


def _four_point_plane(points, triangle, v, low, high, tolerance):
    """:func:`_wider_plane` for a one-triangle patch, exact, in scalar arithmetic (it runs once
    per candidate edge): the four-point form, its test and :func:`central_four`."""
    (ax, ay), (bx, by), (cx, cy), (vx, vy) = (points[u] for u in (*triangle, v))
    det = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    lb = ((vx - ax) * (cy - ay) - (vy - ay) * (cx - ax)) / det
    lc = ((bx - ax) * (vy - ay) - (by - ay) * (vx - ax)) / det
    ids = (v, *triangle)
    form = (1.0, -(1.0 - lb - lc), -lb, -lc)
    bounds = [(float(low[u]), float(high[u])) for u in ids]
    smallest = sum(f * (lo_ if f > 0 else hi_) for f, (lo_, hi_) in zip(form, bounds))
    largest = sum(f * (hi_ if f > 0 else lo_) for f, (lo_, hi_) in zip(form, bounds))
    if smallest > tolerance or largest < -tolerance:
        return None
    middle = [(lo_ + hi_) / 2 for lo_, hi_ in bounds]
    half = [(hi_ - lo_) / 2 for lo_, hi_ in bounds]
    value = sum(f * m for f, m in zip(form, middle))
    spread = sum(abs(f) * h for f, h in zip(form, half))
    fraction = min(abs(value) / spread, 1.0) if spread > 0 else 0.0
    sign = 1.0 if value > 0 else -1.0 if value < 0 else 0.0
    z = [
        min(max(m - sign * (1.0 if f > 0 else -1.0 if f < 0 else 0.0) * fraction * h, lo_), hi_)
        for f, m, h, (lo_, hi_) in zip(form, middle, half, bounds)
    ]
    return plane_through(*[(*points[u], z[k + 1]) for k, u in enumerate(triangle)])


def _helly_plane(xy, ids, v, low, high, tolerance):
    """The exact test of :func:`_wider_plane` for a small patch, by Helly's theorem.

    The planes through one box are a convex slab of (a, b, c) space, so the boxes of the patch's
    corners and of v share a plane exactly when every four of them do (Helly, in 3 dimensions);
    those without v do, as the patch has a plane.  Four boxes with three corners not collinear
    share one when the four-point form reaches 0 (:func:`pair_feasible`); three collinear ones
    leave v free unless v is on their line, where the three-point line tests with v decide
    (Helly again, in the 2 dimensions of lines).  The plane returned is that of the four-point
    set needing the largest move (:func:`central_four`) when it fits every box, else the LP's.
    """
    a, b, c = ids[_combinations(len(ids), 3)].T
    pa, pb, pc, pv = xy[a], xy[b], xy[c], xy[v]
    area = (pb[:, 0] - pa[:, 0]) * (pc[:, 1] - pa[:, 1]) - (pb[:, 1] - pa[:, 1]) * (pc[:, 0] - pa[:, 0])
    scale = np.max(np.abs(np.concatenate([pb - pa, pc - pa, pv[None] - pa])), axis=(0, 1)) ** 2
    proper = np.abs(area) > DEGENERATE_RELATIVE_AREA * max(scale, 1e-300)
    a, b, c = a[proper], b[proper], c[proper]
    form = across_form(xy, np.full(len(a), v), a, b, c)
    quads = np.column_stack([np.full(len(a), v), a, b, c])
    if not np.all(form_reaches_zero(form, low[quads], high[quads], tolerance)):
        return None
    if not _collinear_triples_feasible(xy, ids, v, low, high, tolerance):
        return None
    if len(form):
        middle, half = (low[quads] + high[quads]) / 2, (high[quads] - low[quads]) / 2
        spread = np.sum(np.abs(form) * half, axis=1)
        needed = np.abs(np.sum(form * middle, axis=1)) / np.where(spread > 0, spread, np.inf)
        worst = int(np.argmax(needed))
        z = central_four(form[worst], low[quads[worst]], high[quads[worst]])
        plane = plane_through(*[(*xy[u], z[k + 1]) for k, u in enumerate(quads[worst, 1:])])
        every = np.append(ids, v)
        height = plane_at(plane, xy[every])
        if np.all((height >= low[every] - tolerance) & (height <= high[every] + tolerance)):
            return plane
    every = np.append(ids, v)
    return central_plane(xy[every], low[every], high[every])


@functools.cache
def _combinations(n, k):
    """The k-subsets of range(n), as rows of an array (read-only, shared)."""
    rows = np.array(list(itertools.combinations(range(n), k)), dtype=np.int64).reshape(-1, k)
    rows.setflags(write=False)
    return rows


def _collinear_triples_feasible(xy, ids, v, low, high, tolerance):
    """Whether every two patch corners on one line with v leave a line through the three boxes."""
    a, b = ids[_combinations(len(ids), 2)].T
    pa, pb, pv = xy[a], xy[b], xy[v]
    direction = pb - pa
    length2 = np.sum(direction**2, axis=1)
    offset = pv - pa
    cross = direction[:, 0] * offset[:, 1] - direction[:, 1] * offset[:, 0]
    on_line = np.abs(cross) <= DEGENERATE_RELATIVE_AREA * np.maximum(length2, np.sum(offset**2, axis=1))
    if not on_line.any():
        return True
    a, b = a[on_line], b[on_line]
    t = np.sum(offset[on_line] * direction[on_line], axis=1) / length2[on_line]
    form = np.column_stack([np.ones(len(a)), -(1 - t), -t])  # z_v - ((1 - t) z_a + t z_b)
    triples = np.column_stack([np.full(len(a), v), a, b])
    return bool(np.all(form_reaches_zero(form, low[triples], high[triples], tolerance)))


def strip_order(xy, triangles):
    """The triangles of a strip triangulation in path order, or None if they are not one.

    A strip: every vertex on one of two horizontal lines (two distinct y), and the triangles'
    dual graph (adjacent across an edge) a path.
    """
    xy = np.asarray(xy, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    used = np.unique(triangles)
    if len(triangles) == 0 or len(np.unique(xy[used, 1])) != 2:
        return None
    first, second, _, _, _ = interior_edges(triangles)
    m = len(triangles)
    degree = np.bincount(np.concatenate([first, second]), minlength=m)
    if len(first) != m - 1 or np.any(degree > 2):
        return None
    if m == 1:
        return np.array([0])
    neighbour = [[] for _ in range(m)]
    for a, b in zip(first.tolist(), second.tolist()):
        neighbour[a].append(b)
        neighbour[b].append(a)
    path = [int(np.flatnonzero(degree == 1)[0])]
    while len(path) < m:
        step = [t for t in neighbour[path[-1]] if len(path) < 2 or t != path[-2]]
        if not step:
            return None
        path.append(step[0])
    return np.array(path) if len(set(path)) == m else None


def fewest_bends_strip(
    xy: ArrayLike, triangles: ArrayLike, lo: ArrayLike, hi: ArrayLike, is_cancelled: Optional[IsCancelled] = None
) -> NDArray[np.float64]:
    """Theorem 5's 5-approximation of fewest bends (and patches) on a strip triangulation.

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        Every vertex on one of two horizontal lines.
    triangles : ndarray of int, shape (N, 3)
        In path order T_1 .. T_N (:func:`strip_order`).
    lo, hi : ndarray, shape (n,)
    is_cancelled : callable() -> bool, optional
        Polled before each run and, through :func:`~.profile.min_link_profile`, once per window
        of each fan's minimum-link path.

    Returns
    -------
    ndarray of float64, shape (n,)
        Inside ``[lo, hi]``, with at most 5 times the fewest possible bends.

    Notes
    -----
    From T_i (first T_1), the longest run T_i .. T_j that can be coplanar is found by binary
    search over j, each test the linear program of :func:`central_plane` over the run's
    corners; they are fixed on its plane.  Let T_k be the first triangle after T_j sharing no
    vertex with it.  The triangles between all contain one corner a of T_j (the *pivot*, fixed);
    those of them whose other corners are all *free* (neither in T_j nor in T_k) form the fan F
    of Theorem 5: two of its triangles are coplanar exactly when their base edges, on the other
    line, are collinear, so the free vertices there take the heights of the 1.5D minimum-link
    path (Theorem 2) through their intervals along x.  A free vertex on the pivot's line (only
    at the strip's end, where no T_k exists) takes the plane of its fixed neighbour, clipped into
    its interval.  The next run starts at T_k.  Per step the paper's count gives at most
    5 + 2 s* bends against at least 1 + s* in any terrain (s* the fan's fewest bends).
    """
    xy = np.asarray(xy, dtype=np.float64)
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    z = np.clip((lo + hi) / 2, lo, hi)
    done = np.zeros(len(xy), dtype=bool)
    count = len(triangles)
    i = 0
    while i < count:
        check_cancelled(is_cancelled)
        j, plane = _longest_run(xy, triangles, lo, hi, i)
        run = np.unique(triangles[i : j + 1])
        z[run] = np.clip(plane_at(plane, xy[run]), lo[run], hi[run])
        done[run] = True
        last = set(triangles[j].tolist())
        k = next((t for t in range(j + 1, count) if not last & set(triangles[t].tolist())), count)
        between = triangles[j + 1 : k]
        if len(between):
            pivot = sorted(last.intersection(*[set(t) for t in between.tolist()]))[0]
            later = set(triangles[k].tolist()) if k < count else set()
            free = np.array(sorted(set(between.ravel().tolist()) - last - later), dtype=np.int64)
            base = free[xy[free, 1] != xy[pivot, 1]]
            if len(base) >= 2:
                order = base[np.argsort(xy[base, 0])]
                z[order], _ = min_link_profile(xy[order, 0], lo[order], hi[order], is_cancelled)
                done[order] = True
            # The rest (a lone base vertex, or one on the pivot's line at the strip's end):
            # on the plane of the triangle before the first one it is a corner of.
            for t in range(j + 1, k):
                for v in triangles[t].tolist():
                    if not done[v] and v not in later:
                        previous = triangles[t - 1]
                        height = plane_at(plane_through(*np.column_stack([xy[previous], z[previous]])), xy[v])
                        z[v] = np.clip(height, lo[v], hi[v])
                        done[v] = True
        i = k
    return z


def _longest_run(xy, triangles, lo, hi, i):
    """``(j, plane)``: the largest j such that T_i .. T_j can be coplanar, with a plane for them."""
    best = (i, central_plane(xy[triangles[i]], lo[triangles[i]], hi[triangles[i]]))
    low, high = i + 1, len(triangles) - 1
    while low <= high:
        middle = (low + high) // 2
        corners = np.unique(triangles[i : middle + 1])
        plane = central_plane(xy[corners], lo[corners], hi[corners])
        if plane is None:
            high = middle - 1
        else:
            best, low = (middle, plane), middle + 1
    return best
