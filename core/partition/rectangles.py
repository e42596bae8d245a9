"""A red/blue partition for large point sets by disjoint rectangles, with its decision tree.

The remark after Agarwal & Suri's Theorem 6.4 notes that disjoint orthogonal rectangles covering B
and avoiding R are a restricted, much cheaper family; Theorem 6.5's linear decision tree is then
axis-parallel.  This module builds such a tree greedily, as classification trees are grown
(CART): a cell holding both colours is cut by the vertical or horizontal line, between two
consecutive coordinates of its points, that leaves the smallest Gini impurity (the number of
points weighted by ``1 - p_blue² - p_red²`` on each side); beyond depth ``FREE_DEPTH`` cuts whose
smaller side holds at least ``1 / BALANCE`` of the points come first, so that the tree stays
shallow; a cell of one colour is a leaf.  Each blue leaf's piece is the bounding box of its points,
grown by a margin that keeps it inside the leaf's cell: the cells are disjoint and a blue cell
holds no red point, so the boxes are disjoint and red-free by construction, and comparisons of
input coordinates decide everything (no arithmetic on them but the midpoints of the cuts and the
margins).

There is no bound against the optimum K_o: the greedy cuts are not the program of Theorem 6.2, and
a blue region whose boundary is not axis-parallel takes a staircase of boxes.  The bench measures
the ratio to the exact partition on small sets.  Time O(n log² n) for balanced cuts.
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ..errors import InternalError, check_cancelled
from ..hints import IsCancelled
from .decision_tree import DecisionTree, Test
from .geometry import Line, horizontal
from .outlines import MARGIN, LocalFrame

# Below this depth the cut of least impurity is taken; deeper, a cut whose smaller side holds at
# least 1 / BALANCE of the cell's points is preferred, so that peeling a point at a time (alternating
# colours) cannot make the tree deeper than about FREE_DEPTH + log(n) / log(BALANCE / (BALANCE - 1)).
FREE_DEPTH = 48
BALANCE = 8
# Cuts between coordinates closer than this many check tolerances are avoided: the boxes on
# either side need room for their margins.
MIN_GAP = 4


@dataclass(frozen=True)
class RectangleTree:
    """Disjoint boxes covering the blue points, and the axis-parallel tree whose blue leaves hold them.

    Attributes
    ----------
    boxes : ndarray of float64, shape (k, 2, 2)
        ``[[x_min, y_min], [x_max, y_max]]`` of each piece, world coordinates, positive area.
    tree : DecisionTree
        +1 on every blue point, -1 on every red one (a leaf's whole cell has its label).
    n_leaves : int
        Leaves of the tree, red ones included.
    """

    boxes: np.ndarray
    tree: DecisionTree
    n_leaves: int


def rectangle_tree(
    red: NDArray[np.float64],
    blue: NDArray[np.float64],
    frame: LocalFrame,
    tolerance: float,
    is_cancelled: Optional[IsCancelled] = None,
) -> RectangleTree:
    """Grow the tree and its boxes for distinct points ``red`` (r, 2) and ``blue`` (b, 2).

    Parameters
    ----------
    frame : LocalFrame
        Gives the unit of ``MARGIN``.
    tolerance : float
        The independent check's τ (world units).
    is_cancelled : callable() -> bool, optional
        Polled once per cell.

    Returns
    -------
    RectangleTree
    """
    xy = np.concatenate([blue, red])
    is_blue = np.arange(len(xy)) < len(blue)
    # Cells: point rows and the cut values bounding them (x_low, x_high, y_low, y_high).
    cells: list[tuple[NDArray[np.intp], tuple[float, ...], int]] = [
        (np.arange(len(xy)), (-np.inf, np.inf, -np.inf, np.inf), 0)
    ]
    children: dict[int, tuple] = {}  # cell -> (line, positive child, non-positive child)
    labels: dict[int, int] = {}
    boxes = []
    while len(labels) + len(children) < len(cells):
        k = len(labels) + len(children)
        check_cancelled(is_cancelled)
        rows, bounds, depth = cells[k]
        colours = is_blue[rows]
        mixed = colours.any() and not colours.all()
        cut = _best_cut(xy[rows], colours, MIN_GAP * tolerance, depth >= FREE_DEPTH) if mixed else None
        if cut is None:
            if mixed:
                raise InternalError("internal error: a cell of both colours has no cut between distinct coordinates")
            labels[k] = 1 if colours.all() else -1
            if colours.all():
                boxes.append(_grown_box(xy[rows], bounds, MARGIN * frame.unit))
            continue
        axis, value = cut
        low = xy[rows, axis] < value
        low_bounds, high_bounds = list(bounds), list(bounds)
        low_bounds[2 * axis + 1] = high_bounds[2 * axis] = value
        cells += [(rows[low], tuple(low_bounds), depth + 1), (rows[~low], tuple(high_bounds), depth + 1)]
        # A vertical line directed upwards has x < value on its positive side; a horizontal one
        # directed eastwards has y > value there.
        line = Line((value, 0.0), (value, 1.0)) if axis == 0 else horizontal(value)
        first, second = len(cells) - 2, len(cells) - 1
        children[k] = (line, first, second) if axis == 0 else (line, second, first)
    return RectangleTree(np.array(boxes).reshape(-1, 2, 2), DecisionTree(_tree(children, labels)), len(labels))


def _best_cut(points, colours, min_gap, balanced_first):
    """``(axis, value)`` of the cut to make, or None: among the cuts with a gap of at least
    ``min_gap`` between their coordinates (else any with a float strictly inside the gap), the one
    of least Gini impurity; with ``balanced_first``, a balanced one if there is one, else one with
    a side of one colour, else any."""
    m = len(points)
    for gap_needed in (min_gap, 0.0):
        candidates = []
        for axis in (0, 1):
            order = np.argsort(points[:, axis], kind="stable")
            values = points[order, axis]
            middle = values[:-1] / 2 + values[1:] / 2
            after = np.flatnonzero(
                (values[1:] - values[:-1] > gap_needed) & (values[:-1] < middle) & (middle < values[1:])
            )
            if not len(after):
                continue
            left = after + 1.0
            right = m - left
            blue_left = np.cumsum(colours[order])[after]
            blue_right = colours.sum() - blue_left
            impurity = 2 * (blue_left * (left - blue_left) / left + blue_right * (right - blue_right) / right)
            kind = np.zeros(len(after), dtype=np.int64)
            if balanced_first:
                pure_side = (blue_left == 0) | (blue_left == left) | (blue_right == 0) | (blue_right == right)
                kind = np.where(np.minimum(left, right) * BALANCE >= m, 0, np.where(pure_side, 1, 2))
            i = int(np.lexsort((impurity, kind))[0])
            candidates.append((int(kind[i]), float(impurity[i]), axis, float(middle[after[i]])))
        if candidates:
            _, _, axis, value = min(candidates)
            return axis, value
    return None


def _grown_box(points, bounds, margin):
    """The bounding box of ``points`` grown by ``margin``, at most a quarter of the way to the cell's
    cuts on each side; shape (2, 2)."""
    low, high = points.min(axis=0), points.max(axis=0)
    x_low, x_high, y_low, y_high = bounds
    room = np.array([low[0] - x_low, x_high - high[0], low[1] - y_low, y_high - high[1]]) / 4
    grow = np.minimum(margin, room)
    return np.array([[low[0] - grow[0], low[1] - grow[2]], [high[0] + grow[1], high[1] + grow[3]]])


def _tree(children, labels):
    """The DecisionTree root from the cells' children and leaf labels (built bottom-up, without
    recursion)."""
    nodes = dict(labels)
    for k in sorted(children, reverse=True):
        line, positive, non_positive = children[k]
        nodes[k] = Test(line, nodes.pop(positive), nodes.pop(non_positive))
    return nodes[0]
