"""Tile layouts: a raster cut into rectangular tiles that share their border rows and columns.

Tile ``(i, j)`` holds rows ``row_cuts[i] .. row_cuts[i + 1]`` and columns ``col_cuts[j] ..
col_cuts[j + 1]``, both ends included, so neighbouring tiles share one row or column of cells: a
*seam*.  The raster's own border is made of seams too, each with one tile beside it.  A seam is
cut at every column (or row) cut into *segments*, each between two *nodes* (the cells where cuts
cross), and every segment is simplified once (:mod:`.seams`).
"""

import math
from dataclasses import dataclass, field

from ..errors import InputError

# Tiles sized from a memory limit are at least this many cells a side: smaller tiles would put
# most of the vertices on seams.
MIN_MEMORY_TILE_SIZE = 64


@dataclass(frozen=True)
class Tile:
    """Tile ``index = (i, j)`` of a layout: rows ``rows[0]..rows[1]`` and columns
    ``cols[0]..cols[1]``, ends included."""

    index: tuple
    rows: tuple
    cols: tuple

    @property
    def shape(self):
        return self.rows[1] - self.rows[0] + 1, self.cols[1] - self.cols[0] + 1

    @property
    def name(self):
        """How messages name the tile: its index and its cells."""
        return (
            f"tile {self.index[0]},{self.index[1]} (rows {self.rows[0]}-{self.rows[1]}, "
            f"columns {self.cols[0]}-{self.cols[1]})"
        )


@dataclass(frozen=True)
class Segment:
    """A seam segment: row ``line`` from column ``start`` to ``stop`` (``axis = 0``) or column
    ``line`` from row ``start`` to ``stop`` (``axis = 1``), ends included; ``before`` and ``after``
    are the indices of the tiles above and below it (left and right of it), None beyond the
    raster."""

    axis: int
    line: int
    start: int
    stop: int
    before: tuple
    after: tuple

    @property
    def length(self):
        return self.stop - self.start + 1

    def cells(self, positions):
        """Grid ``(rows, cols)`` of ``positions`` along the segment (0 = its start)."""
        along = self.start + positions
        across = self.line + 0 * positions
        return (across, along) if self.axis == 0 else (along, across)


@dataclass(frozen=True)
class TileLayout:
    """Where a ``shape = (rows, cols)`` raster is cut: ``row_cuts`` and ``col_cuts`` start at 0
    and end at the last row and column; ``tile_size`` is the size asked for (0 when unknown),
    which :meth:`describe` explains when the tiles came out smaller."""

    shape: tuple
    row_cuts: tuple
    col_cuts: tuple
    tile_size: int = field(default=0, compare=False)

    @classmethod
    def regular(cls, shape, tile_size):
        """Tiles of at most ``tile_size`` cells a side (seams included), as even as possible."""
        return cls(tuple(shape), _cuts(shape[0], tile_size), _cuts(shape[1], tile_size), int(tile_size))

    @property
    def grid(self):
        """Tiles along the rows and along the columns."""
        return len(self.row_cuts) - 1, len(self.col_cuts) - 1

    @property
    def n_tiles(self):
        return self.grid[0] * self.grid[1]

    @property
    def tile_shape(self):
        """The largest tile's rows and columns."""
        return max(_spans(self.row_cuts)), max(_spans(self.col_cuts))

    def tiles(self):
        """Every tile, row by row."""
        return [
            Tile((i, j), (self.row_cuts[i], self.row_cuts[i + 1]), (self.col_cuts[j], self.col_cuts[j + 1]))
            for i in range(self.grid[0])
            for j in range(self.grid[1])
        ]

    def segments(self):
        """Every seam segment, each once: rows first, then columns."""
        n_rows, n_cols = self.grid
        out = []
        for i, row in enumerate(self.row_cuts):
            for j in range(n_cols):
                before = (i - 1, j) if i > 0 else None
                after = (i, j) if i < n_rows else None
                out.append(Segment(0, row, self.col_cuts[j], self.col_cuts[j + 1], before, after))
        for j, col in enumerate(self.col_cuts):
            for i in range(n_rows):
                before = (i, j - 1) if j > 0 else None
                after = (i, j) if j < n_cols else None
                out.append(Segment(1, col, self.row_cuts[i], self.row_cuts[i + 1], before, after))
        return out

    def nodes(self):
        """Grid ``(row, col)`` of every node, where cuts cross."""
        return [(row, col) for row in self.row_cuts for col in self.col_cuts]

    def describe(self):
        """The layout in one line; when the tiles are smaller than the tile size asked for, why."""
        rows, cols = self.tile_shape
        text = f"{self.grid[0]} x {self.grid[1]} tiles of up to {rows} x {cols} cells"
        if self.tile_size and max(rows, cols) < self.tile_size:
            if self.n_tiles == 1:
                text += f" (the raster is smaller than the tile size of {self.tile_size})"
            else:
                text += (
                    f" (not {self.tile_size}: the raster is cut into the fewest tiles of at most "
                    f"{self.tile_size} cells a side, made equal, neighbours sharing their seam row or column)"
                )
        return text


def _cuts(size, tile_size):
    if size <= tile_size:
        return (0, size - 1)
    # At least two cells between cuts, so that every tile has inner rows and columns.
    count = min(math.ceil((size - 1) / (tile_size - 1)), (size - 1) // 2)
    return tuple(round(k * (size - 1) / count) for k in range(count + 1))


def _spans(cuts):
    return [b - a + 1 for a, b in zip(cuts[:-1], cuts[1:])]


def tile_size_for_memory(memory_bytes, workers, bytes_per_cell, process_bytes):
    """The side, in cells, of the largest square tiles that ``workers`` processes can simplify at
    once within ``memory_bytes``, when each process needs ``process_bytes`` besides
    ``bytes_per_cell`` per tile cell.

    Raises
    ------
    InputError
        When that side is below ``MIN_MEMORY_TILE_SIZE``; the message gives the least memory
        limit that works.
    """
    room = memory_bytes - workers * process_bytes
    side = math.isqrt(max(room, 0) // (workers * bytes_per_cell))
    if side < MIN_MEMORY_TILE_SIZE:
        needed = workers * (process_bytes + MIN_MEMORY_TILE_SIZE**2 * bytes_per_cell)
        raise InputError(
            f"a memory limit of {memory_bytes / 2**20:.0f} MiB is below what {workers} worker(s) need for tiles of "
            f"{MIN_MEMORY_TILE_SIZE} x {MIN_MEMORY_TILE_SIZE} cells, the smallest: raise it to at least "
            f"{math.ceil(needed / 2**20)} MiB, or use fewer workers"
        )
    return side
