"""Patch outlines (core.patches.outline): traced loops and their simplification keep every cell of
the patch inside and every other cell out, and never cross."""

import numpy as np
import pytest

from dem_simplifier.core.patches.outline import simplify_loops, solid_squares, trace_loops


def _blobs(shape, seed, n=6):
    """A label raster of random discs and rotated rectangles, -1 outside."""
    rng = np.random.default_rng(seed)
    rows, cols = np.indices(shape)
    label = np.full(shape, -1, dtype=np.int64)
    for k in range(n):
        r, c = rng.uniform(0, shape[0]), rng.uniform(0, shape[1])
        if k % 2:
            label[(rows - r) ** 2 + (cols - c) ** 2 < rng.uniform(9, 100)] = k
        else:
            angle = rng.uniform(0, np.pi)
            u = (cols - c) * np.cos(angle) + (rows - r) * np.sin(angle)
            v = -(cols - c) * np.sin(angle) + (rows - r) * np.cos(angle)
            label[(np.abs(u) < rng.uniform(4, 15)) & (np.abs(v) < rng.uniform(3, 8))] = k
    return label


def _solid(label):
    squares = solid_squares(label)
    solid = np.zeros(label.shape, dtype=bool)
    for dr in (0, 1):
        for dc in (0, 1):
            solid[dr : label.shape[0] - 1 + dr, dc : label.shape[1] - 1 + dc] |= squares >= 0
    return squares, np.where(solid, label, -1)


def _winding(outlines, loop, px, py):
    """Exact winding numbers of lattice points about one loop, and whether they lie on it."""
    start, length = outlines.loop_starts[loop], outlines.loop_lengths[loop]
    x = np.append(outlines.cols[start : start + length], outlines.cols[start])
    y = np.append(outlines.rows[start : start + length], outlines.rows[start])
    winding = np.zeros(px.shape, dtype=np.int64)
    on = np.zeros(px.shape, dtype=bool)
    for x0, y0, x1, y1 in zip(x[:-1], y[:-1], x[1:], y[1:]):
        cross = (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)
        between = (
            (np.minimum(x0, x1) <= px)
            & (px <= np.maximum(x0, x1))
            & (np.minimum(y0, y1) <= py)
            & (py <= np.maximum(y0, y1))
        )
        on |= (cross == 0) & between
        up = (y0 <= py) & (y1 > py) & (cross > 0)
        down = (y1 <= py) & (y0 > py) & (cross < 0)
        winding += up.astype(np.int64) - down
    return winding, on


def _cells_inside(outlines, label_shape):
    """The patch each lattice point lies inside or on, by its loops (-1 for none, -2 for two)."""
    rows, cols = np.indices(label_shape)
    inside = {}
    for loop in range(len(outlines.loop_starts)):
        patch = outlines.loop_patch[loop]
        winding, on = _winding(outlines, loop, cols, rows)
        total, border = inside.get(patch, (0, np.zeros(label_shape, bool)))
        inside[patch] = (total + winding, border | on)
    out = np.full(label_shape, -1, dtype=np.int64)
    for patch, (winding, on) in inside.items():
        mine = (winding != 0) | on
        out[mine & (out != -1)] = -2
        out[mine & (out == -1)] = patch
    return out


def _segments_cross(outlines):
    """Pairs of loop edges that meet anywhere but at a shared end."""
    edges = outlines.edges()
    a = np.column_stack([outlines.cols[edges[:, 0]], outlines.rows[edges[:, 0]]])
    b = np.column_stack([outlines.cols[edges[:, 1]], outlines.rows[edges[:, 1]]])

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    i, j = np.triu_indices(len(edges), 1)
    shared = (a[i] == a[j]).all(1) | (a[i] == b[j]).all(1) | (b[i] == a[j]).all(1) | (b[i] == b[j]).all(1)
    proper = (orient(a[i], b[i], a[j]) * orient(a[i], b[i], b[j]) < 0) & (
        orient(a[j], b[j], a[i]) * orient(a[j], b[j], b[i]) < 0
    )
    return int(np.count_nonzero(proper & ~shared))


@pytest.mark.parametrize("seed", range(3))
def test_outlines_hold_exactly_their_cells(seed):
    label = _blobs((40, 48), seed)
    squares, solid = _solid(label)
    traced = trace_loops(squares)
    assert np.array_equal(_cells_inside(traced, label.shape), solid)
    simple = simplify_loops(traced, solid)
    assert len(simple.cols) < 0.5 * len(traced.cols)
    assert np.array_equal(_cells_inside(simple, label.shape), solid)
    assert _segments_cross(simple) == 0


def test_a_rotated_rectangle_needs_few_corners():
    rows, cols = np.indices((60, 60))
    angle = np.radians(23)
    u = (cols - 30) * np.cos(angle) + (rows - 30) * np.sin(angle)
    v = -(cols - 30) * np.sin(angle) + (rows - 30) * np.cos(angle)
    label = np.where((np.abs(u) < 20) & (np.abs(v) < 9), 0, -1)
    squares, solid = _solid(label)
    simple = simplify_loops(trace_loops(squares), solid)
    assert len(simple.loop_starts) == 1
    assert len(simple.cols) <= 20  # each digital straight side: a few leaning-line segments


def test_pinned_cells_stay_corners():
    label = np.zeros((10, 10), dtype=np.int64)
    squares, solid = _solid(label)
    pinned = np.zeros(label.shape, dtype=bool)
    pinned[0, 5] = True
    simple = simplify_loops(trace_loops(squares), solid, pinned)
    corners = set(zip(simple.cols.tolist(), simple.rows.tolist()))
    assert corners == {(0, 0), (9, 0), (9, 9), (0, 9), (5, 0)}
