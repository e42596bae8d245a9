"""Canonical lines and Lemma 3.1's canonicalization."""

from fractions import Fraction

import numpy as np
import pytest
from partition_checks import inside, interiors_disjoint, polygon

from dem_simplifier.core.partition import canonical_lines, canonicalize
from dem_simplifier.core.partition.geometry import Line, Shear, Trapezoid


def random_partition(rng, k):
    """A partition of the unit square into k trapezoids: horizontal strips cut by random lines."""
    edges = np.concatenate([[-0.01], np.sort(rng.random(k // 2 - 1)), [1.01]])
    pieces = []
    for low, high in zip(edges[:-1], edges[1:]):
        cut_low, cut_high = rng.random(2)
        middle = Line((cut_low, low), (cut_high, high))
        pieces.append(Trapezoid(low, high, Line((-0.01, 0.0), (-0.01, 1.0)), middle))
        pieces.append(Trapezoid(low, high, middle, Line((1.01, 0.0), (1.01, 1.0))))
    return pieces


def grid_partition(rng, size, sloped):
    """A partition of the square of a ``size`` x ``size`` grid whose edges pass through grid points:
    horizontal strips cut by lines through grid points on their edges (``sloped``), or columns
    stacked with bricks of different heights (no trapezoid crosses the whole square)."""
    left, right = Line((-1.0, 0.0), (-1.0, 1.0)), Line((float(size), 0.0), (float(size), 1.0))
    pieces = []
    if sloped:
        rows = np.concatenate([[0], np.sort(rng.choice(np.arange(1, size - 1), 2, replace=False)), [size - 1]])
        for low, high in zip(rows[:-1].astype(float), rows[1:].astype(float)):
            a, b = rng.integers(0, size, 2).astype(float)
            middle = Line((a, low), (b, high))
            pieces += [Trapezoid(low, high, left, middle), Trapezoid(low, high, middle, right)]
        return pieces
    columns = (
        [left] + [Line((float(c), 0.0), (float(c), 1.0)) for c in np.sort(rng.choice(size, 2, replace=False))] + [right]
    )
    for west, east in zip(columns[:-1], columns[1:]):
        rows = np.concatenate(
            [[0], np.sort(rng.choice(np.arange(1, size - 1), int(rng.integers(1, 3)), replace=False)), [size - 1]]
        )
        for low, high in zip(rows[:-1].astype(float), rows[1:].astype(float)):
            pieces.append(Trapezoid(low, high, west, east))
    return pieces


def pinwheel_partition(rng, count, slant):
    """``count`` x ``count`` pinwheels side by side, each five trapezoids (four arms around a
    centre) that no line separates: every cut of Lemma 5.1 must go through a trapezoid.  Inner
    corners are jittered; ``slant`` maps (x, y) to (x + slant y, y), which keeps the top and
    bottom edges horizontal and makes the sides sloped."""

    def side(x):
        return Line((x, 0.0), (x + slant, 1.0))  # one exact line for each x

    pieces = []
    for i in range(count):
        for j in range(count):
            x0, y0 = 3.0 * i, 3.0 * j
            a, b = x0 + 1 + rng.uniform(-0.3, 0.3), x0 + 2 + rng.uniform(-0.3, 0.3)
            c, d = y0 + 1 + rng.uniform(-0.3, 0.3), y0 + 2 + rng.uniform(-0.3, 0.3)
            boxes = [(x0, b, y0, c), (b, x0 + 3, y0, d), (a, x0 + 3, d, y0 + 3), (x0, a, c, y0 + 3), (a, b, c, d)]
            pieces += [Trapezoid(low, high, side(west), side(east)) for west, east, low, high in boxes]
    return pieces


GRID_SIZE = 6
GRID = np.array([[x, y] for y in range(GRID_SIZE) for x in range(GRID_SIZE)], dtype=float)


def is_canonical(piece, points):
    """Edges on L(P) of the paper's frame: top and bottom at a point's y, sides through two points
    (counted by exact cross products)."""
    exact = [(Fraction(x), Fraction(y)) for x, y in points]

    def on_level(y):
        return any(p[1] == y for p in exact)

    def through_two(line):
        (ax, ay), (dx, dy) = map(Fraction, line.anchor), line.direction
        return sum(dx * (p[1] - ay) == dy * (p[0] - ax) for p in exact) >= 2

    return on_level(piece.bottom) and on_level(piece.top) and through_two(piece.left) and through_two(piece.right)


def test_collinear_points_give_one_line():
    points = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.0, 1.0]])

    paper = canonical_lines(points, Shear())
    assert len(paper.levels) == 3
    assert len(paper.sloped) == 1 + 2  # the diagonal, and (0,1) with (0,0) and with (2,2)

    general = canonical_lines(points)
    assert len(general.levels) == 4  # every point on a level of its own
    assert len(general.sloped) == 1 + 3  # ... and the row through (0,1) and (1,1) is a sloped line


def test_grid_rows_and_diagonals_are_one_line_each():
    grid = np.array([[x, y] for y in range(3) for x in range(3)], dtype=float)

    lines = canonical_lines(grid)

    # 3 rows, 3 columns, 2 long diagonals and 12 lines through exactly two points
    assert len(lines.sloped) == 3 + 3 + 2 + 12
    assert sorted(lines.point_level) == list(range(9))


def check_lemma_3_1(points, partition):
    """Lemma 3.1's promise, checked exactly: at most four canonical pieces per input trapezoid,
    inside it, covering exactly its points, all pieces pairwise interior-disjoint."""
    canonical = canonicalize(points, partition)

    everything = []
    for original, pieces in zip(partition, canonical):
        assert len(pieces) <= 4
        outline = polygon(original)
        wanted = np.array([inside(outline, p) for p in points])
        union = np.zeros(len(points), dtype=bool)
        for piece in pieces:
            assert is_canonical(piece, points)
            shape = polygon(piece)
            assert all(inside(outline, corner) for corner in shape)
            members = np.array([inside(shape, p) for p in points])
            assert not (members & ~wanted).any()
            union |= members
        assert (union == wanted).all()
        everything += [polygon(piece) for piece in pieces]
    assert all(interiors_disjoint(a, b) for i, a in enumerate(everything) for b in everything[i + 1 :])


@pytest.mark.parametrize("seed", range(8))
def test_lemma_3_1_at_most_four_canonical_pieces_inside_each(seed):
    rng = np.random.default_rng(seed)
    check_lemma_3_1(rng.random((25, 2)), random_partition(rng, 6))


@pytest.mark.parametrize("seed", range(12))
def test_lemma_3_1_on_a_grid_with_points_on_the_edges(seed):
    rng = np.random.default_rng(seed)
    partition = grid_partition(rng, GRID_SIZE, sloped=seed % 2 == 0)
    check_lemma_3_1(GRID, partition)


@pytest.mark.parametrize("seed", range(4))
def test_lemma_3_1_on_pinwheels_with_sloped_sides(seed):
    rng = np.random.default_rng(seed)
    count = 1 + seed % 2
    partition = pinwheel_partition(rng, count, slant=rng.uniform(-0.5, 0.5))
    points = np.column_stack([rng.uniform(0, 3 * count, 20 * count**2), rng.uniform(0, 3 * count, 20 * count**2)])

    check_lemma_3_1(points, partition)
