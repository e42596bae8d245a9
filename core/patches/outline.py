"""Patch outlines: each planar patch shrunk to a polygon through its own cells, with few corners.

Agarwal & Suri shrink every piece to the convex hull of its points (Section 1), so that the gaps
between pieces hold no point and any triangulation of them keeps the bound.  A patch of
:mod:`.merge` is a union of pieces and need not be convex (an L-shaped building, a courtyard), so
it is shrunk to a polygon instead, with the same two properties: it contains every cell of the
patch and no other cell centre, and its corners are cells of the patch.

The polygon starts as the union of the unit squares whose four corners are cells of the patch
(:func:`solid_squares`; cells in no such square are left to the other method, as slivers one cell
wide cannot be outlined), traced as loops with the patch on the left (:func:`trace_loops`).  Then
corners are removed in vectorized rounds (:func:`simplify_loops`): a reflex or straight corner
``v`` between ``u`` and ``w`` goes when the closed triangle ``u v w`` holds no cell centre but
cells of the patch and no other corner, so the polygon only ever grows into cell-free space
(adding that triangle) and no two outlines can come to cross.  Digital straight edges, such as a
wall rasterised at any angle, end up as one or a few polygon edges along the line through the
patch's outermost cells.
"""

from dataclasses import dataclass

import numpy as np

from ..batching import ranks_in_runs
from ..tin.scan import row_spans

# Directions of boundary edges: east, north, west, south in (col, row) axes.
_STEP = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], dtype=np.int64)


@dataclass(frozen=True)
class Outlines:
    """The outlines of the patches as closed loops, the patch on the left of every edge.

    Attributes
    ----------
    cols, rows : ndarray of int64, shape (v,)
        Lattice positions of the loops' corners, loop after loop, in order.
    loop_starts : ndarray of int64, shape (l,)
        Where each loop begins in ``cols, rows``.
    loop_patch : ndarray of int64, shape (l,)
        The patch each loop outlines (outer boundaries and holes alike).
    """

    cols: np.ndarray
    rows: np.ndarray
    loop_starts: np.ndarray
    loop_patch: np.ndarray

    @property
    def loop_lengths(self):
        return np.diff(np.append(self.loop_starts, len(self.cols)))

    def edges(self):
        """Corner indices ``(i, j)`` of every edge, from each corner to the next of its loop."""
        lengths = self.loop_lengths
        following = np.arange(1, len(self.cols) + 1)
        last = self.loop_starts + lengths - 1
        following[last] = self.loop_starts
        return np.column_stack([np.arange(len(self.cols)), following])


def solid_squares(label):
    """The patch of each unit square between four cell centres, -1 unless all four corners are
    cells of one patch (label >= 0): shape (rows - 1, cols - 1), square ``(r, c)`` spanning
    cells ``(r..r+1, c..c+1)``."""
    corner = label[:-1, :-1]
    same = (corner >= 0) & (label[:-1, 1:] == corner) & (label[1:, :-1] == corner) & (label[1:, 1:] == corner)
    return np.where(same, corner, -1)


def trace_loops(squares):
    """The boundary of each patch's squares as loops of lattice corners, patch on the left.

    Two squares of a patch that touch only at a corner belong to different loops there (the
    corner appears in both).  Returns :class:`Outlines` with every corner of the boundary (no
    simplification yet).
    """
    height, width = squares.shape
    padded = np.full((height + 2, width + 2), -1, dtype=np.int64)
    padded[1:-1, 1:-1] = squares

    def square(r, c):  # the square with lower-left lattice corner (c, r), -1 outside
        return padded[r + 1, c + 1]

    starts, directions, patches = [], [], []
    r, c = np.nonzero(squares >= 0)
    own = squares[r, c]
    # Bottom, right, top and left sides of each square that face another label; each runs in
    # the direction that keeps the square on its left.
    for direction, (dr, dc), (sr, sc) in (
        (0, (-1, 0), (0, 0)),  # bottom: (c, r) -> (c + 1, r)
        (1, (0, 1), (0, 1)),  # right: (c + 1, r) -> (c + 1, r + 1)
        (2, (1, 0), (1, 1)),  # top: (c + 1, r + 1) -> (c, r + 1)
        (3, (0, -1), (1, 0)),  # left: (c, r + 1) -> (c, r)
    ):
        faces = square(r + dr, c + dc) != own
        starts.append(np.column_stack([c[faces] + sc, r[faces] + sr]))
        directions.append(np.full(int(faces.sum()), direction, dtype=np.int64))
        patches.append(own[faces])
    start = np.concatenate(starts) if starts else np.zeros((0, 2), np.int64)
    direction = np.concatenate(directions)
    patch = np.concatenate(patches)
    n = len(start)
    if n == 0:
        return Outlines(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64))
    end = start + _STEP[direction]
    # At the end corner, with the patch behind on the left: go straight if the square ahead on
    # the left is the patch and the one ahead on the right is not, turn right if both are, else
    # turn left (which also keeps squares touching at a corner apart).
    ahead_left, ahead_right = _ahead(end, direction)
    fl = square(ahead_left[:, 1], ahead_left[:, 0]) == patch
    fr = square(ahead_right[:, 1], ahead_right[:, 0]) == patch
    turn = np.where(fl & ~fr, 0, np.where(fl & fr, -1, 1))
    following = (direction + turn) % 4
    key_of = lambda corner, d: (corner[:, 1] * (width + 2) + corner[:, 0]) * 4 + d  # noqa: E731
    keys = key_of(start, direction)
    order = np.argsort(keys)
    successor = order[np.searchsorted(keys[order], key_of(end, following))]
    loop, rank = _cycles(successor)
    sequence = np.lexsort((rank, loop))
    loop_sorted = loop[sequence]
    loop_starts = np.flatnonzero(np.diff(loop_sorted, prepend=-1))
    return Outlines(
        cols=start[sequence, 0],
        rows=start[sequence, 1],
        loop_starts=loop_starts,
        loop_patch=patch[sequence][loop_starts],
    )


def _ahead(corner, direction):
    """Lower-left corners of the squares ahead on the left and on the right of ``corner`` when
    facing ``direction``."""
    offsets_left = np.array([[0, 0], [-1, 0], [-1, -1], [0, -1]])
    offsets_right = np.array([[0, -1], [0, 0], [-1, 0], [-1, -1]])
    return corner + offsets_left[direction], corner + offsets_right[direction]


def _cycles(successor):
    """For a permutation made of cycles: each element's cycle (named by its smallest element) and
    its rank from that element along the cycle, by pointer jumping."""
    n = len(successor)
    head = np.arange(n)
    jump = successor.copy()
    span = 1
    while span < n:  # after k rounds, head[i] is the least of the 2**k elements from i on
        head = np.minimum(head, head[jump])
        jump = jump[jump]
        span *= 2
    # Cut each cycle just before its head; the rank is the head's distance to the end less the
    # element's own.
    nxt = successor.copy()
    nxt[successor == head[successor]] = -1
    to_end = _distance_to_end(nxt)
    return head, to_end[head] - to_end


def _distance_to_end(nxt):
    """Steps from each element to the end of its list (``nxt == -1`` ends a list)."""
    n = len(nxt)
    distance = (nxt >= 0).astype(np.int64)
    jump = np.where(nxt >= 0, nxt, np.arange(n))
    while True:
        following = jump[jump]
        if np.array_equal(following, jump):
            return distance
        distance = distance + distance[jump]
        jump = following


def simplify_loops(outlines, label, pinned=None):
    """Remove outline corners in rounds while the polygons keep all their cells and no other one.

    Parameters
    ----------
    outlines : Outlines
        Loops from :func:`trace_loops`.
    label : ndarray of int64, shape (rows, cols)
        The patch of every cell (-1 for cells of no patch); a patch's cells must be exactly the
        lattice points inside or on its loops.
    pinned : ndarray of bool, shape (rows, cols), optional
        Cells whose corners stay.

    Returns
    -------
    Outlines
        The same loops with fewer corners.

    Notes
    -----
    A corner ``v`` between ``u`` and ``w`` is removed when it turns right (the patch is on the
    left, so ``v`` is reflex and the triangle ``u v w`` lies outside the polygon) or goes straight,
    the loop keeps three corners, and every lattice point of the closed triangle (of the segment
    ``u w`` when straight) is a cell of the patch that is no other corner.  The triangle then
    holds no cell centre but those on the edges ``u v`` and ``v w``, so adding it to the polygon
    adds no cell; no outline edge can enter it, as its vertices would lie in it.  Corners removed
    in one round are never neighbours, and each one's test sees the others as corners, so the
    removals of a round are compatible.
    """
    n = len(outlines.cols)
    if n == 0:
        return outlines
    cols, rows = outlines.cols, outlines.rows
    lengths = outlines.loop_lengths
    loop = np.repeat(np.arange(len(lengths)), lengths)
    nxt, prv = _links(outlines)
    patch = outlines.loop_patch[loop]
    size = lengths.copy()
    alive = np.ones(n, dtype=bool)
    ncols = label.shape[1]
    flat = label.ravel()
    count = np.zeros(label.size, dtype=np.int32)
    np.add.at(count, rows * ncols + cols, 1)
    rng = np.random.default_rng(0)
    removable = alive.copy()
    if pinned is not None:
        removable &= ~pinned.ravel()[rows * ncols + cols]
    while True:
        v = np.flatnonzero(alive & removable & (size[loop] > 3))
        u, w = prv[v], nxt[v]
        d1x, d1y = cols[v] - cols[u], rows[v] - rows[u]
        d2x, d2y = cols[w] - cols[v], rows[w] - rows[v]
        cross = d1x * d2y - d1y * d2x
        straight = (cross == 0) & (d1x * d2x + d1y * d2y > 0)
        candidate = (cross < 0) | straight
        v, u, w, straight = v[candidate], u[candidate], w[candidate], straight[candidate]
        if v.size == 0:
            break
        # An independent set: a candidate beats its candidate neighbours by a random priority.
        priority = np.zeros(n)
        priority[v] = rng.random(v.size)
        chosen = (priority[v] > priority[u]) & (priority[v] > priority[w])
        v, u, w, straight = v[chosen], u[chosen], w[chosen], straight[chosen]
        ok = np.zeros(v.size, dtype=bool)
        ok[~straight] = _empty_triangles(
            cols, rows, u[~straight], v[~straight], w[~straight], patch[v[~straight]], flat, count, ncols
        )
        ok[straight] = _empty_segments(
            cols, rows, u[straight], v[straight], w[straight], patch[v[straight]], flat, count, ncols
        )
        v, u, w = v[ok], u[ok], w[ok]
        if v.size == 0:
            break
        alive[v] = False
        nxt[u], prv[w] = w, u
        np.add.at(size, loop[v], -1)
        np.add.at(count, rows[v] * ncols + cols[v], -1)
    keep = np.flatnonzero(alive)
    kept_loop = loop[keep]
    # Each loop restarts at its first surviving corner, in loop order.
    order = _loop_order(keep, nxt, alive, kept_loop)
    starts = np.flatnonzero(np.diff(kept_loop[order], prepend=-1))
    return Outlines(cols[keep][order], rows[keep][order], starts, outlines.loop_patch[kept_loop[order][starts]])


def _links(outlines):
    """Next and previous corner of every corner in its loop."""
    edges = outlines.edges()
    nxt = edges[:, 1].copy()
    prv = np.empty_like(nxt)
    prv[nxt] = np.arange(len(nxt))
    return nxt, prv


def _loop_order(keep, nxt, alive, kept_loop):
    """Positions in ``keep`` (surviving corners, sorted) that list each loop from its first
    survivor along the links."""
    position = np.full(len(alive), -1, dtype=np.int64)
    position[keep] = np.arange(len(keep))
    successor = position[nxt[keep]]
    _, rank = _cycles(successor)
    return np.lexsort((rank, kept_loop))


def _cells_of_runs(triangle, row, lo, hi, ncols):
    """Flat cells of row runs, with the triangle of each."""
    length = hi - lo + 1
    offsets = ranks_in_runs(length)
    return np.repeat(triangle, length), np.repeat(row * ncols + lo, length) + offsets


def _empty_triangles(cols, rows, u, v, w, patch, flat, count, ncols):
    """For each triangle ``u v w``: every lattice point in it is a cell of ``patch`` and none but
    ``u, v, w`` is a corner."""
    k = len(v)
    if k == 0:
        return np.zeros(0, dtype=bool)
    corners = np.column_stack([u, v, w])
    triangle, cell = _cells_of_runs(*row_spans(cols, rows, corners), ncols)
    ends = (rows[corners] * ncols + cols[corners])[triangle]
    bad = (flat[cell] != patch[triangle]) | ((count[cell] > 0) & (cell[:, None] != ends).all(axis=1))
    return np.bincount(triangle, weights=bad, minlength=k) == 0


def _empty_segments(cols, rows, u, v, w, patch, flat, count, ncols):
    """For each straight corner ``v`` on segment ``u w``: the lattice points strictly inside the
    segment are cells of ``patch`` that are no corner, except ``v``, which is a corner once."""
    k = len(v)
    if k == 0:
        return np.zeros(0, dtype=bool)
    dx, dy = cols[w] - cols[u], rows[w] - rows[u]
    g = np.gcd(dx, dy)
    steps = g - 1
    owner = np.repeat(np.arange(k), steps)
    t = ranks_in_runs(steps) + 1
    cell = (rows[u][owner] + t * (dy // g)[owner]) * ncols + cols[u][owner] + t * (dx // g)[owner]
    at_v = cell == (rows[v] * ncols + cols[v])[owner]
    bad = (flat[cell] != patch[owner]) | np.where(at_v, count[cell] != 1, count[cell] > 0)
    return np.bincount(owner, weights=bad, minlength=k) == 0
