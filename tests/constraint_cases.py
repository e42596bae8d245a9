"""Constraint cases of issue 22, shared by the tests and the benchmark: a real DEM with a river
and a lake made from its terrain, and hypothesis strategies for random breaklines, lakes and
boundaries on generated terrains.

Constraints are kept in world coordinates, as a user's layers hold them, so that the independent
checks (tests/constraint_checks.py) judge the TIN against what the user drew;
:meth:`ConstraintCase.core_constraints` hands them to core in its grid coordinates.
"""

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

# The river and lake finders' limits, in cells.
LAKE_CELLS = (30, 250)  # a lake's size
LAKE_RIVER_GAP = 4  # cells between the lake and the river
LAKE_WINDOW = 40  # cells each side of a pit where its basin is sought


@dataclass(frozen=True)
class Line:
    """A breakline: world vertices ``(k, 2)``, or ``(k, 3)`` with their Z; hard or soft."""

    coordinates: np.ndarray
    hard: bool = True


@dataclass(frozen=True)
class Lake:
    """A flat area: world rings (exterior first, then islands), and its z (None: the lowest
    valid DEM value inside)."""

    rings: tuple
    z: object = None


@dataclass(frozen=True)
class ConstraintCase:
    """A DEM with constraints in world coordinates, and the ε to simplify it at.

    ``boundary`` is a sequence of polygons (each a tuple of world rings), empty for none.
    """

    name: str
    z: np.ndarray
    valid: np.ndarray
    geotransform: tuple
    tolerance: float
    lines: tuple = ()
    lakes: tuple = ()
    boundary: tuple = ()
    geographic: bool = False

    @property
    def shape(self):
        return self.z.shape

    def grid(self):
        from dem_simplifier.core.sampling import DemGrid

        return DemGrid(self.z, self.valid, self.geotransform)

    def core_constraints(self):
        """The constraints as core takes them (``core.constraints.lines.Constraints``), in grid
        coordinates, feature ids 1, 2, … in the order lines, lakes, boundary parts."""
        from dem_simplifier.core.constraints.lines import Boundary, Breakline, Constraints, FlatArea
        from dem_simplifier.core.sampling import grid_positions

        def grid(coordinates):
            return grid_positions(self.geotransform, coordinates[:, 0], coordinates[:, 1])

        ids = iter(range(1, 1 + len(self.lines) + len(self.lakes) + len(self.boundary)))
        breaklines = tuple(
            Breakline(
                next(ids),
                *grid(line.coordinates),
                line.coordinates[:, 2] if line.coordinates.shape[1] > 2 else None,
                line.hard,
            )
            for line in self.lines
        )
        flat_areas = tuple(FlatArea(next(ids), tuple(grid(ring) for ring in lake.rings), lake.z) for lake in self.lakes)
        boundary = tuple(Boundary(next(ids), tuple(grid(ring) for ring in polygon)) for polygon in self.boundary)
        return Constraints(breaklines, flat_areas, boundary)


@dataclass(frozen=True)
class ArrayDem:
    """A DEM held in memory, for ``core.dem_tin.simplify_dem``: whole, or read by tiles."""

    case: ConstraintCase

    @property
    def shape(self):
        return self.case.shape

    def grid(self):
        return self.case.grid()

    def raster_source(self):
        return self.case.grid()


def to_world(geotransform, cols, rows):
    """World ``(k, 2)`` of grid positions (the centre of cell ``(row, col)`` at ``(col, row)``)."""
    x0, dx, _, y0, _, dy = geotransform
    return np.column_stack((x0 + (np.asarray(cols, dtype=np.float64) + 0.5) * dx, y0 + (np.asarray(rows) + 0.5) * dy))


# --------------------------------------------------------------------------------------------------
# A river and a lake that follow the terrain

NEIGHBOURS = np.array([(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)])


def valley_walk(z, valid, start, max_steps=100_000):
    """Cells ``(k, 2)`` (row, col) of a walk from ``start`` to the DEM's border: each step to the
    unvisited valid neighbour of steepest descent (least ascent out of a pit), so the walk keeps
    to the lowest cells of the valley it runs down."""
    rows, cols = z.shape
    visited = np.zeros(z.shape, dtype=bool)
    path = [tuple(start)]
    visited[start] = True
    row, col = start
    while 0 < row < rows - 1 and 0 < col < cols - 1 and len(path) < max_steps:
        r, c = row + NEIGHBOURS[:, 0], col + NEIGHBOURS[:, 1]
        slope = (z[r, c] - z[row, col]) / np.hypot(NEIGHBOURS[:, 0], NEIGHBOURS[:, 1])
        slope[visited[r, c] | ~valid[r, c]] = np.inf
        k = int(np.argmin(slope))
        if not np.isfinite(slope[k]):
            break  # walled in by its own path
        row, col = int(r[k]), int(c[k])
        visited[row, col] = True
        path.append((row, col))
    return np.array(path)


def river(z, valid, starts=64):
    """The longest of the valley walks from the ``starts`` highest valid cells, smoothed by a
    1-2-1 filter (so its vertices lie between cell centres, as a digitized river's do), as grid
    ``(cols, rows)``."""
    order = np.argsort(np.where(valid, z, -np.inf), axis=None)[::-1][:starts]
    walks = [valley_walk(z, valid, tuple(int(v) for v in np.unravel_index(k, z.shape))) for k in order]
    path = max(walks, key=len).astype(np.float64)
    smooth = path.copy()
    smooth[1:-1] = 0.25 * path[:-2] + 0.5 * path[1:-1] + 0.25 * path[2:]
    return smooth[:, 1], smooth[:, 0]


def _without_pinches(mask):
    """``mask`` with every diagonal-only contact of two cells filled, and holes filled: its
    outline is then one simple ring."""
    mask = ndimage.binary_fill_holes(mask)
    while True:
        a, b, c, d = mask[:-1, :-1], mask[:-1, 1:], mask[1:, :-1], mask[1:, 1:]
        pinch_down = a & d & ~b & ~c  # cells touching at a corner only
        pinch_up = b & c & ~a & ~d
        if not (pinch_down.any() or pinch_up.any()):
            return mask
        mask[:-1, 1:] |= pinch_down | pinch_up
        mask[1:, :-1] |= pinch_down | pinch_up
        mask = ndimage.binary_fill_holes(mask)


def outline(mask):
    """The outline of a simply connected cell mask as a ring of grid ``(cols, rows)``: along the
    cells' edges, corners cut at the edges' midpoints (a contour between the cells inside and
    out; it passes through no cell centre)."""
    edges = {}
    rows, cols = np.nonzero(mask)
    padded = np.pad(mask, 1)
    for r, c in zip(rows.tolist(), cols.tolist()):
        # Corners in (col, row), the cell's edges walked with the cell on the same side.
        tl, tr, br, bl = (c - 0.5, r - 0.5), (c + 0.5, r - 0.5), (c + 0.5, r + 0.5), (c - 0.5, r + 0.5)
        if not padded[r, c + 1]:
            edges[tl] = tr
        if not padded[r + 1, c + 2]:
            edges[tr] = br
        if not padded[r + 2, c + 1]:
            edges[br] = bl
        if not padded[r + 1, c]:
            edges[bl] = tl
    start = next(iter(edges))
    ring = [start]
    while True:
        ring.append(edges[ring[-1]])
        if ring[-1] == start:
            break
    ring = np.array(ring[:-1])
    # Corners only: drop vertices in the middle of a straight run.
    before, after = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
    turn = (ring[:, 0] - before[:, 0]) * (after[:, 1] - ring[:, 1]) != (ring[:, 1] - before[:, 1]) * (
        after[:, 0] - ring[:, 0]
    )
    corners = ring[turn]
    following = np.roll(corners, -1, axis=0)
    # Each corner cut off: the ring runs from the middle of one cell edge to the middle of the next.
    toward, away = (
        corners + 0.5 * np.sign(np.roll(corners, 1, axis=0) - corners),
        corners + 0.5 * np.sign(following - corners),
    )
    cut = np.empty((2 * len(corners), 2))
    cut[0::2], cut[1::2] = toward, away
    # A one-cell edge between two corners leaves its middle twice.
    cut = cut[np.any(cut != np.roll(cut, 1, axis=0), axis=1)]
    return cut[:, 0], cut[:, 1]


def basin_lake(z, valid, avoid, cells=LAKE_CELLS):
    """A lake in a basin: the cells below a level around a pit (3 x 3 minimum) of the DEM, for
    the highest level whose basin has at most ``cells[1]`` cells, touches no border and keeps
    ``LAKE_RIVER_GAP`` cells from the cells of ``avoid`` (bool); the lowest pit whose lake has at
    least ``cells[0]`` cells, as its outline's grid ``(cols, rows)``.  None if there is none."""
    keep_out = ndimage.binary_dilation(avoid, iterations=LAKE_RIVER_GAP)
    minima = valid & (z == ndimage.minimum_filter(np.where(valid, z, np.inf), size=3))
    labels, count = ndimage.label(minima, structure=np.ones((3, 3)))
    pits = ndimage.minimum_position(np.where(minima, z, np.inf), labels, range(1, count + 1))  # one a flat pit
    explored = np.zeros(z.shape, dtype=bool)  # a pit in another's basin has that basin, or a part
    for row, col in sorted(pits, key=lambda pit: z[pit]):
        if keep_out[row, col] or explored[row, col]:
            continue
        # Basins are sought in a window around the pit: one that reaches the window's edge (or the
        # DEM's) is too large.
        window = np.s_[
            max(row - LAKE_WINDOW, 0) : row + LAKE_WINDOW + 1, max(col - LAKE_WINDOW, 0) : col + LAKE_WINDOW + 1
        ]
        at = (row - window[0].start, col - window[1].start)
        found = None
        for depth in 2.0 ** np.arange(0, 12):
            level = z[row, col] + depth + 0.5  # between whole metres: never a cell's value
            labels, _ = ndimage.label(valid[window] & (z[window] < level))
            basin = labels == labels[at]
            if basin.sum() > cells[1]:
                break
            basin = _without_pinches(basin)
            if (
                basin.sum() > cells[1]
                or basin[[0, -1]].any()
                or basin[:, [0, -1]].any()
                or (basin & keep_out[window]).any()
            ):
                break
            found = np.zeros(z.shape, dtype=bool)
            found[window] = basin
            explored |= found
        if found is not None and found.sum() >= cells[0]:
            return outline(found)
    return None


def terrain_case(name, grid, tolerance, geographic=False):
    """A :class:`ConstraintCase` on a DEM grid: a hard river line (no Z: the DEM's along it) down
    its longest valley walk and a hydro-flattened lake in a basin away from it."""
    cols, rows = river(grid.z, grid.valid)
    river_cells = np.zeros(grid.z.shape, dtype=bool)
    river_cells[np.rint(rows).astype(int), np.rint(cols).astype(int)] = True
    lake = basin_lake(grid.z, grid.valid, river_cells)
    lakes = () if lake is None else (Lake((to_world(grid.geotransform, *lake),)),)
    return ConstraintCase(
        name,
        grid.z,
        grid.valid,
        grid.geotransform,
        tolerance,
        lines=(Line(to_world(grid.geotransform, cols, rows)),),
        lakes=lakes,
        geographic=geographic,
    )


def front_range_case():
    """The bundled Front Range DEM at its tests' ε, with a river and a lake."""
    from sample_dems import FRONT_RANGE, FRONT_RANGE_TOLERANCE

    from dem_simplifier.core.sampling import read_dem

    return terrain_case("front range", read_dem(FRONT_RANGE), FRONT_RANGE_TOLERANCE, geographic=True)


# --------------------------------------------------------------------------------------------------
# Hypothesis strategies: random constraints on generated terrains

try:
    from hypothesis import assume, event
    from hypothesis import strategies as st
except ImportError:  # the property tests skip themselves without hypothesis
    st = None

if st is not None:
    from terrain import GEOTRANSFORM, fractal_window, smooth_surface, stepped_surface

    SURFACES = {"smooth": smooth_surface, "fractal": fractal_window, "stepped": stepped_surface}
    GEOTRANSFORMS = {"oblong cells": GEOTRANSFORM, "unit cells": (0.0, 1.0, 0.0, 0.0, 0.0, -1.0)}
    # A constraint's coordinates, in cells, are multiples of STEP: some fall on core's lattice of
    # 1/16, some between its points.  Every segment of a line is MIN_LENGTH cells or longer.
    STEP = 1 / 64
    MIN_LENGTH = 1.0

    def _coordinate(low, high):
        return st.integers(round(low / STEP), round(high / STEP)).map(lambda k: k * STEP)

    @st.composite
    def terrains(draw, min_side=8, max_side=24):
        """``(z, geotransform, tolerance)``: a generated surface of every valid cell, of relief 100,
        and ε from 2 % to 20 % of it."""
        rows, cols = draw(st.integers(min_side, max_side)), draw(st.integers(min_side, max_side))
        kind = draw(st.sampled_from(sorted(SURFACES)))
        cells = draw(st.sampled_from(sorted(GEOTRANSFORMS)))
        event(f"terrain: {kind}, {cells}")
        z = SURFACES[kind](rows, cols, seed=draw(st.integers(0, 2**16)), relief=100.0)
        return z, GEOTRANSFORMS[cells], draw(st.sampled_from([2.0, 5.0, 20.0]))

    @st.composite
    def breakline_grid_coordinates(draw, shape):
        """One or two breaklines as grid ``(k, 2)`` arrays, of one kind: through cell centres, along
        cell edges, anywhere, nearly parallel, crossing, or out over the DEM's border."""
        rows, cols = shape
        kind = draw(
            st.sampled_from(["cell centres", "cell edges", "anywhere", "nearly parallel", "crossing", "border"])
        )
        event(f"breaklines: {kind}")
        point = st.tuples(_coordinate(0, cols - 1), _coordinate(0, rows - 1))
        if kind == "cell centres":
            centre = st.tuples(st.integers(0, cols - 1), st.integers(0, rows - 1))
            lines = [draw(st.lists(centre, min_size=2, max_size=3, unique=True))]
        elif kind == "cell edges":
            # An L along the edges between cells: half-integer columns, then half-integer rows.
            col, row = draw(st.integers(0, cols - 2)) + 0.5, draw(st.integers(0, rows - 2)) + 0.5
            lines = [[(col, draw(_coordinate(0, rows - 1))), (col, row), (draw(_coordinate(0, cols - 1)), row)]]
        elif kind == "anywhere":
            lines = [draw(st.lists(point, min_size=2, max_size=3, unique=True))]
        elif kind == "nearly parallel":
            a, b = np.array(draw(point)), np.array(draw(point))
            normal = np.array([a[1] - b[1], b[0] - a[0]]) / max(np.hypot(*(b - a)), 1e-9)
            gap, tilt = draw(st.sampled_from([0.01, 0.05, 0.2, 0.7])), draw(st.sampled_from([0.0, 0.02]))
            lines = [[a, b], [a + gap * normal, b + (gap + tilt) * normal]]
        elif kind == "crossing":
            lines = [[draw(point), draw(point)], [draw(point), draw(point)]]
        else:
            # From inside to up to 3 cells beyond an edge, or along the first row of centres.
            outside = st.tuples(_coordinate(-3, cols + 2), st.sampled_from([-3.0, -0.5, rows - 0.5, rows + 2.0]))
            lines = [[draw(point), draw(outside)]] if draw(st.booleans()) else [[(0.0, 0.0), (cols - 1.0, 0.0)]]
        lines = [np.array(line, dtype=np.float64) for line in lines]
        if kind != "border":  # the others lie on the DEM, offset copies too
            every = np.concatenate(lines)
            assume(every.min() >= 0 and (every[:, 0] <= cols - 1).all() and (every[:, 1] <= rows - 1).all())
        # Lines of a cell or more, with no segment turning back along the previous one.
        for line in lines:
            steps = np.diff(line, axis=0)
            assume(np.hypot(*steps.T).min() >= MIN_LENGTH)
            if len(steps) == 2:
                cross = steps[0, 0] * steps[1, 1] - steps[0, 1] * steps[1, 0]
                assume(cross != 0 or steps[0] @ steps[1] > 0)
        return lines

    def _star(draw, centre, radius):
        """A star-shaped ring of 4 to 9 vertices around ``centre``, within ``radius``, as grid (k, 2)."""
        n = draw(st.integers(4, 9))
        jitter = np.array(draw(st.lists(st.floats(0.0, 0.6), min_size=n, max_size=n)))
        reach = np.array(draw(st.lists(st.floats(0.5, 1.0), min_size=n, max_size=n))) * radius
        angle = 2 * np.pi * (np.arange(n) + jitter) / n
        ring = np.column_stack((centre[0] + reach * np.cos(angle), centre[1] + reach * np.sin(angle)))
        return np.round(ring / STEP) * STEP

    def _inradius(ring, centre):
        """The distance from ``centre`` to the nearest edge of ``ring``."""
        a, b = ring, np.roll(ring, -1, axis=0)
        u, w = b - a, np.asarray(centre) - a
        t = np.clip((w * u).sum(axis=1) / (u * u).sum(axis=1), 0.0, 1.0)
        return float(np.hypot(*(w - t[:, None] * u).T).min())

    @st.composite
    def lake_and_boundary_grid_coordinates(draw, shape):
        """``(lake, boundary)``: a star-shaped lake ring and a boundary (an exterior with perhaps a
        square hole), either or both None, as grid (k, 2) arrays; a lake lies inside the boundary."""
        rows, cols = shape
        kind = draw(st.sampled_from(["none", "lake", "boundary", "lake in a boundary"]))
        event(f"areas: {kind}")
        centre = (draw(_coordinate(cols / 3, 2 * cols / 3)), draw(_coordinate(rows / 3, 2 * rows / 3)))
        room = min(centre[0], centre[1], cols - 1 - centre[0], rows - 1 - centre[1])
        assume(kind == "none" or room >= 3.0)
        lake = boundary = None
        reach = 0.8 * room  # of a lake
        if "boundary" in kind:
            boundary = [_star(draw, centre, draw(st.floats(0.7, 1.6)) * room)]
            # A lake or a hole keeps inside the exterior's nearest edge to the centre.
            reach = 0.8 * _inradius(boundary[0], centre)
            if kind == "boundary" and draw(st.booleans()):
                half = reach / 2
                boundary.append(np.array(centre) + half * np.array([[-1, -1], [-1, 1], [1, 1], [1, -1]]))
        if "lake" in kind:
            assume(reach >= 1.0)
            lake = _star(draw, centre, reach)
        return lake, boundary

    @st.composite
    def constraint_cases(draw):
        """A :class:`ConstraintCase` on a generated terrain: random breaklines, a lake, a boundary.

        With a lake the breaklines are soft (a hard line's z would fight the lake's where it
        crosses); otherwise hard (z from the DEM) or soft at random.
        """
        z, geotransform, tolerance = draw(terrains())
        shape = z.shape
        lake, boundary = draw(lake_and_boundary_grid_coordinates(shape))
        hard = lake is None and draw(st.booleans())
        lines = tuple(Line(to_world(geotransform, *line.T), hard) for line in draw(breakline_grid_coordinates(shape)))
        lakes = () if lake is None else (Lake((to_world(geotransform, *lake.T),), draw(st.sampled_from([None, 50.0]))),)
        polygons = () if boundary is None else (tuple(to_world(geotransform, *ring.T) for ring in boundary),)
        return ConstraintCase(
            "generated", z, np.ones(shape, dtype=bool), geotransform, tolerance, lines, lakes, polygons
        )
