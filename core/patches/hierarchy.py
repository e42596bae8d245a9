"""Agarwal & Suri's compliant-partition dynamic program (Theorem 6.2), restricted to a k-d hierarchy
of DEM cells so that it runs bottom-up over millions of samples.

The paper's σ(Δ) is the fewest trapezoids of a recursively separable partition of the points in a
canonical trapezoid Δ: 1 if Δ satisfies the constraint, else the best split of Δ by a horizontal
line or by a canonical line crossing its top and bottom.  With all O(n²) canonical lines the table
has O(n⁶) entries.  Here the family of lines is the rows and columns between cells at the
positions of a k-d hierarchy of dyadic rectangles (a ``w x h`` block, both powers of two, with
``w / h`` in {½, 1, 2}), plus one cut line per block from :mod:`.lines`: along the block's
breakline, in one of the directions of the axes, the diagonals or the DEM's dominant
breaklines.  A block ``B`` then has

``σ(B) = 0`` if it holds no valid cell, ``1`` if its valid cells fit one plane within ε
(:func:`.planes.fit_sets`), else the least of ``σ(B₁) + σ(B₂)`` over its splits into halves
(across its longer side; a square has both) and ``2`` when its cut line
(:func:`.lines.cut_blocks`) leaves two parts that each fit a plane; the cut is tried only where
the splits cost 3 or more.

The lines sit between cell centres (half-integer positions), so every cell is strictly inside one
piece and the pieces' hulls are pairwise disjoint, as stitching needs.  By the subset property
(3.1) a block can only fit when every half of it fits, so the plane fit is tried only on those
blocks; every level is evaluated for all its blocks at once with numpy.  The grid is cut into
bands of ``tile`` rows and square tiles of ``tile`` columns, the roots of the hierarchy, so memory
stays bounded; pieces never cross tiles (:mod:`.merge` joins what continues across them), and
tiles without a valid cell are skipped.

Unlike the exact DP, this one carries no ``O(K_o log K_o)`` size bound: the optimum it finds is
the optimum over its restricted family only.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, check_cancelled
from . import planes as fit
from .lines import MAX_CUT_CELLS, break_cells, cut_blocks

EMPTY, LEAF, SPLIT_COLS, SPLIT_ROWS, CUT = range(5)
DEFAULT_TILE = 256
# Cells the exact LP may be given over a whole run (about 10 ms per thousand cells).
LP_CELL_BUDGET = 400_000
# Blocks narrower than this are not cut by lines: their halves are already tiny.
MIN_CUT_SIDE = 4


@dataclass(frozen=True)
class Pieces:
    """A partition of the valid cells into pieces that each fit a plane.

    Attributes
    ----------
    label : ndarray of int64, shape (rows, cols)
        The piece of each valid cell, -1 at invalid cells.
    planes : ndarray of float64, shape (k, 3)
        ``(a, b, c)`` of ``z = a col + b row + c`` per piece (grid index coordinates), within the
        tolerance at each of its cells.
    n_cells : ndarray of int64, shape (k,)
    counts : FitCounts
        How the plane-fit decisions were made.
    """

    label: np.ndarray
    planes: np.ndarray
    n_cells: np.ndarray
    counts: fit.FitCounts


@dataclass
class _Level:
    """The blocks of one shape in a band: cost σ, the choice that gives it, and the plane of
    leaves (local coordinates), each an array over the block grid."""

    height: int
    width: int
    moments: np.ndarray
    breaks: np.ndarray
    cost: np.ndarray
    choice: np.ndarray
    plane: np.ndarray
    cut: dict


def _shapes(tile):
    """Block shapes ``(height, width)`` in the order the DP evaluates them."""
    shapes = [(1, 1)]
    size = 1
    while size < tile:
        shapes += [(size, 2 * size), (2 * size, size), (2 * size, 2 * size)]
        size *= 2
    return shapes


def partition_grid(z, valid, tolerance, tile=DEFAULT_TILE, directions=None, breaks=None, is_cancelled=None):
    """The restricted compliant partition of a DEM's valid cells under the plane-fit constraint.

    Parameters
    ----------
    z, valid : ndarray, shape (rows, cols)
        Elevations and validity.
    tolerance : float
        ε, in z units: each piece's cells are within it of the piece's plane.
    tile : int
        Side of the hierarchy's roots, a power of two.
    directions : ndarray of int64, shape (d, 2), optional
        Directions ``(p, q)`` of cut lines ``p col + q row = const + ½`` (:mod:`.lines`); none
        when not given.
    breaks : ndarray of bool, shape (rows, cols), optional
        The break cells (:func:`.lines.break_cells`), when already known.
    is_cancelled : callable() -> bool, optional

    Returns
    -------
    Pieces
    """
    rows, cols = z.shape
    tile = int(tile)
    if tile < 1 or tile & (tile - 1):
        raise InputError(f"the tile size is a power of two, got {tile}")
    tile = min(tile, 1 << int(np.ceil(np.log2(max(rows, cols, 1)))))
    cuts = directions is not None and len(directions) > 0
    if cuts and breaks is None:
        breaks = break_cells(z, valid, tolerance)
    n_tiles = -(-cols // tile)
    reference = float(np.mean(z[valid])) if valid.any() else 0.0
    counts = fit.FitCounts(budget=LP_CELL_BUDGET)
    label = np.full((rows, cols), -1, dtype=np.int64)
    all_planes, all_sizes = [], []
    n_pieces = 0
    for top in range(0, rows, tile):
        check_cancelled(is_cancelled)
        height = min(tile, rows - top)
        # The band's tiles that hold valid cells, side by side.
        band = np.zeros((height, n_tiles * tile), dtype=bool)
        band[:, :cols] = valid[top : top + height]
        tiles = np.flatnonzero(band.reshape(height, n_tiles, tile).any(axis=(0, 2)))
        if tiles.size == 0:
            continue
        columns = (tiles[:, None] * tile + np.arange(tile)[None, :]).ravel()
        inside = columns < cols
        band_z = np.zeros((tile, len(columns)))
        band_valid = np.zeros((tile, len(columns)), dtype=bool)
        band_breaks = np.zeros((tile, len(columns)), dtype=bool) if cuts else None
        band_z[:height, inside] = z[top : top + height, columns[inside]] - reference
        band_valid[:height, inside] = valid[top : top + height, columns[inside]]
        if cuts:
            band_breaks[:height, inside] = breaks[top : top + height, columns[inside]]
        levels = _evaluate(band_z, band_valid, band_breaks, tolerance, tile, directions, counts)
        band_label, band_planes = _pieces(levels, band_z, band_valid, tile)
        keep = band_label[:height]
        has = keep >= 0
        where = np.nonzero(has)
        label[top + where[0], columns[where[1]]] = keep[has] + n_pieces
        # Planes to grid coordinates: rows are offset by the band's top, columns by the tile's
        # place in the grid, z by the reference.
        _, first = np.unique(keep[has], return_index=True)
        shift = columns[where[1][first]] - where[1][first]
        band_planes[:, 2] += reference - band_planes[:, 1] * top - band_planes[:, 0] * shift
        all_planes.append(band_planes)
        all_sizes.append(np.bincount(keep[has], minlength=len(band_planes)))
        n_pieces += len(band_planes)
    planes = np.concatenate(all_planes) if all_planes else np.zeros((0, 3))
    sizes = np.concatenate(all_sizes) if all_sizes else np.zeros(0, np.int64)
    return Pieces(label=label, planes=planes, n_cells=sizes.astype(np.int64), counts=counts)


def _block_cells(array, height, width, bi, bj):
    """The cells of blocks ``(bi, bj)`` of shape ``height x width``: (k, height, width)."""
    rows, cols = array.shape
    return array.reshape(rows // height, height, cols // width, width)[bi, :, bj, :]


def _evaluate(z, valid, breaks, tolerance, tile, directions, counts):
    """Fill σ for every block of every shape of a band, bottom-up; returns the levels by shape.

    ``breaks`` marks the band's break cells (:func:`.lines.break_cells`), None for no cuts."""
    levels = {}
    # Moments are stored components first, (10, block rows, block columns), so that each
    # component of a level is one contiguous array.
    cells = np.ascontiguousarray(np.moveaxis(fit.cell_moments(z, valid, 0.0, 0.0), -1, 0))
    levels[(1, 1)] = _Level(
        1,
        1,
        cells,
        None if breaks is None else breaks.astype(np.int32),
        valid.astype(np.int64),
        np.where(valid, LEAF, EMPTY).astype(np.int8),
        None,
        {},
    )
    for height, width in _shapes(tile)[1:]:
        if width > height:  # wide: left and right squares
            child = levels[(height, height)]
            options = [(SPLIT_COLS, child.cost[:, 0::2], child.cost[:, 1::2])]
            moments = child.moments[:, :, 0::2] + fit.shifted(child.moments[:, :, 1::2], height, 0)
            block_breaks = None if breaks is None else child.breaks[:, 0::2] + child.breaks[:, 1::2]
        elif height > width:  # tall: top and bottom squares
            child = levels[(width, width)]
            options = [(SPLIT_ROWS, child.cost[0::2], child.cost[1::2])]
            moments = child.moments[:, 0::2] + fit.shifted(child.moments[:, 1::2], 0, width)
            block_breaks = None if breaks is None else child.breaks[0::2] + child.breaks[1::2]
        else:  # square: two wide halves stacked, or two tall halves side by side
            wide, tall = levels[(height // 2, width)], levels[(height, width // 2)]
            options = [
                (SPLIT_ROWS, wide.cost[0::2], wide.cost[1::2]),
                (SPLIT_COLS, tall.cost[:, 0::2], tall.cost[:, 1::2]),
            ]
            moments = wide.moments[:, 0::2] + fit.shifted(wide.moments[:, 1::2], 0, height // 2)
            block_breaks = None if breaks is None else wide.breaks[0::2] + wide.breaks[1::2]
        cost = np.full(moments.shape[1:], np.iinfo(np.int64).max, dtype=np.int64)
        choice = np.zeros(moments.shape[1:], dtype=np.int8)
        for kind, first, second in options:
            total = first + second
            better = total < cost
            cost[better], choice[better] = total[better], kind
        empty = moments[fit.N] == 0
        cost[empty], choice[empty] = 0, EMPTY
        # A block can fit a plane only if every half of it does (property 3.1).
        halves_fit = np.ones(cost.shape, dtype=bool)
        for _, first, second in options:
            halves_fit &= (first <= 1) & (second <= 1)
        plane = np.zeros(cost.shape + (3,))
        candidates = np.flatnonzero(halves_fit & (cost > 1))
        if candidates.size:
            bi, bj = np.unravel_index(candidates, cost.shape)
            fits, found = _fit(moments[:, bi, bj].T, z, valid, height, width, bi, bj, tolerance, counts)
            cost[bi[fits], bj[fits]] = 1
            choice[bi[fits], bj[fits]] = LEAF
            plane[bi[fits], bj[fits]] = found[fits]
        cut = {}
        if block_breaks is not None and min(height, width) >= MIN_CUT_SIDE:
            cut = _cut(z, valid, breaks, height, width, cost, choice, block_breaks, directions, tolerance, counts)
        levels[(height, width)] = _Level(height, width, moments, block_breaks, cost, choice, plane, cut)
    return levels


def _fit(moments, z, valid, height, width, bi, bj, tolerance, counts):
    """:func:`.planes.fit_sets` on blocks ``(bi, bj)`` of one shape, in batches."""
    fits = np.zeros(len(bi), dtype=bool)
    planes = np.zeros((len(bi), 3))
    x = np.arange(width, dtype=np.float64)[None, None, :]
    y = np.arange(height, dtype=np.float64)[None, :, None]
    step = max(1, fit.MAX_CELLS_PER_BATCH // (height * width))
    for start in range(0, len(bi), step):
        part = slice(start, start + step)
        sets = fit.CellSets.of_blocks(
            _block_cells(z, height, width, bi[part], bj[part]),
            _block_cells(valid, height, width, bi[part], bj[part]),
            x,
            y,
        )
        fits[part], planes[part] = fit.fit_sets(sets, tolerance, counts, moments[part])
    return fits, planes


def _cut(z, valid, breaks, height, width, cost, choice, block_breaks, directions, tolerance, counts):
    """Try :func:`.lines.cut_blocks` on the blocks of one shape whose best split costs 3 or more
    and that hold a break cell; set σ = 2 where a cut works.  Returns the level's cut table."""
    candidates = np.flatnonzero((cost >= 3) & (block_breaks > 0))
    if candidates.size == 0:
        return {}
    bi, bj = np.unravel_index(candidates, cost.shape)
    found = []
    step = max(1, MAX_CUT_CELLS // (height * width))
    for start in range(0, len(bi), step):
        part = slice(start, start + step)
        cells_z = _block_cells(z, height, width, bi[part], bj[part])
        cells_valid = _block_cells(valid, height, width, bi[part], bj[part])
        cells_break = _block_cells(breaks, height, width, bi[part], bj[part])
        found.append(cut_blocks(cells_z, cells_valid, cells_break, directions, tolerance, counts))
    ok, direction, offset, low_plane, high_plane = (np.concatenate(column) for column in zip(*found))
    if not ok.any():
        return {}
    bi, bj = bi[ok], bj[ok]
    cost[bi, bj], choice[bi, bj] = 2, CUT
    index = np.full(cost.shape, -1, dtype=np.int64)
    index[bi, bj] = np.arange(len(bi))
    return {
        "index": index,
        "direction": direction[ok],
        "offset": offset[ok],
        "low_plane": low_plane[ok],
        "high_plane": high_plane[ok],
    }


def _pieces(levels, z, valid, tile):
    """Reconstruct the optimal partition of a band top-down, one shape at a time (parents come
    before their children in reverse evaluation order): the piece of each cell (-1 where none)
    and the planes of the pieces in band coordinates."""
    label = np.full(z.shape, -1, dtype=np.int64)
    planes = []
    n = 0
    root = levels[(tile, tile)]
    pending = {shape: [] for shape in levels}
    pending[(tile, tile)].append(np.nonzero(np.ones(root.cost.shape, dtype=bool)))
    for shape in reversed(_shapes(tile)):
        if not pending[shape]:
            continue
        bi = np.concatenate([block[0] for block in pending[shape]])
        bj = np.concatenate([block[1] for block in pending[shape]])
        level = levels[shape]
        height, width = shape
        choice = level.choice[bi, bj]
        top, left = bi * height, bj * width
        leaf = choice == LEAF
        if leaf.any():
            k = int(leaf.sum())
            if shape == (1, 1):
                local = np.column_stack([np.zeros(k), np.zeros(k), z[bi[leaf], bj[leaf]]])
            else:
                local = level.plane[bi[leaf], bj[leaf]]
            planes.append(_to_band(local, top[leaf], left[leaf]))
            _paint(label, valid, top[leaf], left[leaf], height, width, np.arange(n, n + k))
            n += k
        cut = choice == CUT
        if cut.any():
            n = _paint_cut(label, valid, level, bi[cut], bj[cut], top[cut], left[cut], planes, n)
        split = choice == SPLIT_COLS
        if split.any():
            pending[(height, width // 2)] += [(bi[split], 2 * bj[split]), (bi[split], 2 * bj[split] + 1)]
        split = choice == SPLIT_ROWS
        if split.any():
            pending[(height // 2, width)] += [(2 * bi[split], bj[split]), (2 * bi[split] + 1, bj[split])]
    planes = np.concatenate(planes) if planes else np.zeros((0, 3))
    return label, planes


def _to_band(local, top, left):
    """Planes in block-local coordinates to band coordinates."""
    a, b, c = local[:, 0], local[:, 1], local[:, 2]
    return np.column_stack([a, b, c - a * left - b * top])


def _paint(label, valid, top, left, height, width, ids):
    """Give the valid cells of rectangles ``(top, left, height, width)`` the ids ``ids``."""
    rows = top[:, None, None] + np.arange(height)[None, :, None]
    cols = left[:, None, None] + np.arange(width)[None, None, :]
    rows, cols = np.broadcast_arrays(rows, cols)
    ids = np.broadcast_to(ids[:, None, None], rows.shape)
    inside = valid[rows, cols]
    label[rows[inside], cols[inside]] = ids[inside]


def _paint_cut(label, valid, level, bi, bj, top, left, planes, n):
    """Paint the two parts of cut blocks; returns the next piece id."""
    cut = level.cut
    index = cut["index"][bi, bj]
    height, width = level.height, level.width
    rows = top[:, None, None] + np.arange(height)[None, :, None]
    cols = left[:, None, None] + np.arange(width)[None, None, :]
    rows, cols = np.broadcast_arrays(rows, cols)
    p, q = cut["direction"][index, 0], cut["direction"][index, 1]
    offset = cut["offset"][index]
    local_side = (
        p[:, None, None] * (cols - left[:, None, None]) + q[:, None, None] * (rows - top[:, None, None])
    ) > offset[:, None, None]
    k = len(bi)
    ids = np.where(local_side, n + k + np.arange(k)[:, None, None], n + np.arange(k)[:, None, None])
    inside = valid[rows, cols]
    label[rows[inside], cols[inside]] = ids[inside]
    planes.append(_to_band(cut["low_plane"][index], top, left))
    planes.append(_to_band(cut["high_plane"][index], top, left))
    return n + 2 * k
