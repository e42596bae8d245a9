"""Counting a raster's extreme plateaus compiled (:mod:`..compiled`): the same counts as
:func:`.extrema.count_extrema`.

Each plateau is flooded once from its first cell over its equal neighbours, noting whether some
neighbour is lower or higher and whether it touches the boundary: one pass over the cells and one
flag a cell, instead of the numpy path's comparison masks and graph of equal edges.  Import this
module only when :func:`..compiled.use_compiled` is true: importing it imports numba.
"""

import numpy as np

from ..compiled import jit
from .graph import _OFFSETS


def grid_extrema(graph, z, boundary_drains):
    """``(minima, maxima, both)``: the minimum plateaus, the maximum ones and those that are both
    (flat components) of ``z`` (flat, float64) on a :class:`.graph.GridGraph`."""
    offsets = np.array([(sign * dr, sign * dc) for dr, dc in _OFFSETS[graph.connectivity] for sign in (1, -1)])
    rows, cols = graph.shape
    return _plateau_counts(
        z, graph.valid, graph.boundary, boundary_drains, rows, cols, offsets[:, 0].copy(), offsets[:, 1].copy()
    )


@jit
def _plateau_counts(z, valid, boundary, boundary_drains, rows, cols, dr, dc):
    seen = np.zeros(rows * cols, np.bool_)
    stack = np.empty(64, np.int64)
    minima = maxima = both = 0
    for r in range(rows):
        for c in range(cols):
            first = r * cols + c
            if not valid[first] or seen[first]:
                continue
            lower, higher, flat = _neighbours_compared(z, valid, rows, cols, dr, dc, r, c)
            touches_boundary = boundary_drains and boundary[first]
            if flat:
                # A plateau of several cells: flood it over its equal neighbours.
                seen[first] = True
                stack[0] = first
                size = 1
                while size:
                    size -= 1
                    cell = stack[size]
                    cell_r = np.int64(np.uint64(cell) // np.uint64(cols))
                    cell_c = cell - cell_r * cols
                    if cell != first:
                        cell_lower, cell_higher, _ = _neighbours_compared(z, valid, rows, cols, dr, dc, cell_r, cell_c)
                        lower |= cell_lower
                        higher |= cell_higher
                        touches_boundary |= boundary_drains and boundary[cell]
                    for i in range(len(dr)):
                        nr, nc = cell_r + dr[i], cell_c + dc[i]
                        if 0 <= nr < rows and 0 <= nc < cols:
                            other = nr * cols + nc
                            if valid[other] and not seen[other] and z[other] == z[cell]:
                                seen[other] = True
                                if size == len(stack):
                                    stack = np.concatenate((stack, np.empty(len(stack), np.int64)))
                                stack[size] = other
                                size += 1
            if touches_boundary:
                continue
            minima += not lower
            maxima += not higher
            both += not lower and not higher
    return minima, maxima, both


@jit
def _neighbours_compared(z, valid, rows, cols, dr, dc, r, c):
    """Whether the cell at row ``r``, column ``c`` has a lower, a higher and an equal neighbour."""
    cell = r * cols + c
    height = z[cell]
    lower = higher = equal = False
    for i in range(len(dr)):
        nr, nc = r + dr[i], c + dc[i]
        if 0 <= nr < rows and 0 <= nc < cols:
            other = nr * cols + nc
            if valid[other]:
                # Without branches on the heights, which no predictor guesses.
                lower |= z[other] < height
                higher |= z[other] > height
                equal |= z[other] == height
    return lower, higher, equal
