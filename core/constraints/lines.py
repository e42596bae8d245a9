"""The user's vector constraints as one planar straight-line graph on the constraint lattice.

Breaklines, flat areas (lakes) and a boundary arrive in *grid coordinates*: floats ``(col, row)``
with the centre of cell ``(row, col)`` at ``(col, row)``.  :func:`constraint_graph` clips them to
the grid's extent of cell centres ``[0, cols - 1] x [0, rows - 1]``, snaps them to the lattice of
:data:`LATTICE` points per cell (*lattice units*: ``u = 16 col``, ``v = 16 row``, int64, cell
centres at ``(16 c, 16 r)``), splits every crossing and overlap so that no two segments meet except
at shared end points, gives every point its elevation (z units: the DEM's), and rasterizes the
polygons onto the cell centres (which cells count for the error, which are in a lake).

Snapping is snap rounding (Hobby; Guibas & Marimont, *Rounding arrangements dynamically*, 1998):
every end point and every crossing makes its lattice point's pixel (the half-open unit square
around it) *hot*, and every segment is rerouted through the centres of the hot pixels it passes
through, in order.  The rounded chain of a segment stays within half a lattice unit of it along
each axis, so within ``sqrt(2) / 2`` lattice units = ``sqrt(2) / 32`` cell (< 1/16 cell) in
distance: the documented snap distance, :data:`SNAP_DISTANCE`.  The rounded segments are then
cleaned with exact int64 predicates: a point lying on another segment splits it there (no move),
and a crossing left over (rounding ties) is rounded again; the loop ends when no two segments meet
but at shared end points.

Polygons: each flat area or boundary part is its rings' segments inside the extent plus the pieces
of the extent's border inside it, so that its segments in the graph enclose exactly the polygon's
part of the extent, as closed cycles.  Cells are inside a polygon by the even-odd rule at their
centres, exactly in integers on the snapped outline, which counts as inside.

The DEM is read through windows only (:class:`DemWindows`: a :class:`..tiles.source.RasterSource`,
or a :class:`..sampling.DemGrid` in memory), so that a raster larger than memory takes constraints:
:func:`constraint_lines` builds the graph's vector part (:class:`ConstraintLines`) reading the
polygons' bounding windows in blocks of at most ``window_cells`` cells and the few cells around the
points that take the DEM's z; :meth:`ConstraintLines.ruled_cells` gives the cells the graph rules
in any window from that window's valid mask alone.  :func:`constraint_graph`, the whole raster's
graph with its masks, is both over the whole window.
"""

import math
from dataclasses import dataclass
from typing import Optional, Protocol

import numpy as np

from ..batching import ranks_in_runs
from ..errors import InputError, InternalError
from ..sampling import DemGrid

#: Constraint lattice points per cell along each axis.
LATTICE = 16
#: The farthest a graph segment lies from the input segment it comes from, in cells.
SNAP_DISTANCE = np.sqrt(2.0) / (2 * LATTICE)

# Segment kinds, bit flags: a segment can be a hard line and a lake shore at once.
SOFT, HARD, FLAT, BOUNDARY = 1, 2, 4, 8

# A line less than this outside the extent (cells) still rounds onto its border.
NEAR_BORDER = 0.4995 / LATTICE
# Rounds of exact cleaning after snap rounding; two are the most seen, the rest is a safety margin.
MAX_CLEANING_ROUNDS = 32
#: The most DEM cells :func:`constraint_lines` reads at once by default: about 40 MiB at the peak
#: (the window's z and mask, its lakes' indices and the rasterization's counts).
WINDOW_CELLS = 1 << 20
# Points taking the DEM's z are read in buckets of this many cells a side (GDAL's usual blocks):
# one read per bucket holding points, of the few cells around them.
DEM_Z_BUCKET = 256

# How an input segment gives z to the graph points on it.
_FREE, _DEM, _LINEAR, _LAKE = 0, 1, 2, 3


@dataclass(frozen=True)
class Breakline:
    """A line the TIN's edges must follow.

    ``cols``, ``rows``: float64 (k,), k >= 2, the grid coordinates of its vertices; ``z``: float64
    (k,) its Z values (z units), or None to take z from the DEM along it; ``hard``: z forced (the
    line's Z or the DEM's), else (*soft*) only the edges are forced.  ``feature_id`` is the layer's
    feature id, named in every error about the line.
    """

    feature_id: int
    cols: np.ndarray
    rows: np.ndarray
    z: Optional[np.ndarray]
    hard: bool


@dataclass(frozen=True)
class FlatArea:
    """A lake: the TIN is exactly flat at ``z`` inside it, its outline a hard line at ``z``.

    ``rings``: ``((cols, rows), ...)`` float64 grid coordinates, the exterior first, then holes,
    each open (no repeated end point); ``z`` in z units, or None for the lowest valid DEM value
    among the cells whose centres are inside (hydro-flattening).
    """

    feature_id: int
    rings: tuple
    z: Optional[float]


@dataclass(frozen=True)
class Boundary:
    """A part of the boundary the TIN is clipped to; ``rings`` as :class:`FlatArea`'s (a
    multipolygon is several parts)."""

    feature_id: int
    rings: tuple


@dataclass(frozen=True)
class Constraints:
    """Everything the TIN must honour: breaklines, flat areas and the boundary's parts (empty: no
    boundary).  False when there is no constraint at all."""

    breaklines: tuple = ()
    flat_areas: tuple = ()
    boundary: tuple = ()

    def __bool__(self):
        return bool(self.breaklines or self.flat_areas or self.boundary)


class DemWindows(Protocol):
    """What the graph reads the DEM through: its ``shape`` ``(rows, cols)`` and ``read(rows,
    cols)``, the window's ``(z, valid)`` (float64 and bool) for ``rows = (first, last)``, ``cols =
    (first, last)``, ends included, as :meth:`..tiles.source.RasterSource.read` gives them."""

    @property
    def shape(self) -> tuple: ...

    def read(self, rows: tuple, cols: tuple) -> tuple: ...


@dataclass(frozen=True)
class PolygonOutline:
    """A flat area's or boundary part's outline in the graph, closed cycles by the even-odd rule:
    ``segments`` int64 (k, 4), ``(u0, v0, u1, v1)`` in lattice units; ``kind`` :data:`FLAT` or
    :data:`BOUNDARY`, ``index`` into :attr:`ConstraintLines.flat_z` (-1 for a boundary part),
    ``feature_id`` the layer's; ``frame`` the window ``(r0, r1, c0, c1)`` (ends excluded) of the
    cells it can hold, None when it has no segment."""

    kind: int
    index: int
    feature_id: int
    segments: np.ndarray
    frame: Optional[tuple]


@dataclass(frozen=True)
class ConstraintLines:
    """The vector part of a :class:`ConstraintGraph`, without any per-cell mask: O(graph) memory
    whatever the raster's size, and picklable, for workers that rule their own windows.

    Attributes ``u``, ``v``, ``z``, ``segments``, ``kind``, ``feature``, ``z_from_dem`` and
    ``flat_z`` are :class:`ConstraintGraph`'s; ``outlines`` the flat areas' outlines in order, then
    the boundary parts' (:class:`PolygonOutline`); ``shape`` the raster's ``(rows, cols)``.
    """

    u: np.ndarray
    v: np.ndarray
    z: np.ndarray
    segments: np.ndarray
    kind: np.ndarray
    feature: np.ndarray
    z_from_dem: np.ndarray
    flat_z: np.ndarray
    outlines: tuple
    shape: tuple

    def ruled_cells(self, valid, first_row=0, first_col=0):
        """``(counted, flat_cells)`` of the window of ``valid`` (bool (h, w): the window's valid
        cells) whose first cell is ``(first_row, first_col)``: exactly that window of
        :attr:`ConstraintGraph.counted` and :attr:`ConstraintGraph.flat_cells` (bool and int64
        (h, w)), from the outlines crossing it.

        Raises
        ------
        ValueError
            If the window is not inside the raster.
        """
        valid = np.asarray(valid, dtype=bool)
        if valid.ndim != 2:
            raise ValueError(f"a window's valid mask is two-dimensional, not of shape {valid.shape}")
        rows, cols = (first_row, first_row + valid.shape[0]), (first_col, first_col + valid.shape[1])
        if min(rows[0], cols[0]) < 0 or rows[1] > self.shape[0] or cols[1] > self.shape[1]:
            raise ValueError(
                f"the window of {valid.shape} cells from row {first_row}, column {first_col} is not inside the "
                f"{self.shape} raster"
            )
        flat_cells = _flat_cells(self.outlines, rows, cols, shores=True)
        counted = valid & (flat_cells < 0)
        parts = [outline for outline in self.outlines if outline.kind == BOUNDARY]
        if parts:
            in_boundary = np.zeros(valid.shape, dtype=bool)
            for part in parts:
                inside = _outline_cells(part, rows, cols)
                if inside is not None:
                    in_boundary[inside[0]] |= inside[1]
            counted &= in_boundary
        return counted, flat_cells

    def graph(self, valid):
        """The whole raster's :class:`ConstraintGraph`, ``valid`` its valid mask (bool ``shape``)."""
        if np.shape(valid) != tuple(self.shape):
            raise ValueError(f"the valid mask is {np.shape(valid)} cells, not the raster's {self.shape}")
        return self.window_graph(*self.ruled_cells(valid))

    def window_graph(self, counted, flat_cells, first_row=0, first_col=0):
        """The :class:`ConstraintGraph` of a window whose first cell is ``(first_row, first_col)``,
        in the window's coordinates, with its masks ``counted`` and ``flat_cells``
        (:meth:`ruled_cells`, or cells set aside from them)."""
        return ConstraintGraph(
            u=self.u - LATTICE * first_col,
            v=self.v - LATTICE * first_row,
            z=self.z,
            segments=self.segments,
            kind=self.kind,
            feature=self.feature,
            z_from_dem=self.z_from_dem,
            counted=counted,
            flat_cells=flat_cells,
            flat_z=self.flat_z,
        )


@dataclass(frozen=True)
class ConstraintGraph:
    """The constraints as a planar straight-line graph on the lattice, with the cells they rule
    (:meth:`ConstraintLines.graph`; :class:`ConstraintLines` rules any window instead).

    Attributes
    ----------
    u, v : int64 (p,)
        Lattice coordinates of the points (``16 col``, ``16 row``), all distinct.
    z : float64 (p,)
        Elevation forced at the point (z units); NaN where it is free: only on soft lines and the
        boundary, or on a hard line without Z where the DEM has no valid cell around the point.
    segments : int64 (s, 2)
        Point ids.  No two segments cross or overlap, and no point lies strictly inside a segment.
    kind : uint8 (s,)
        Bit flags :data:`SOFT`, :data:`HARD`, :data:`FLAT`, :data:`BOUNDARY`.
    feature : int64 (s,)
        The feature id the segment came from (the first given, when several lie on it).
    z_from_dem : bool (s,)
        Hard segments whose z comes from the DEM along them (a line without Z, outside lakes): a
        point later inserted on one takes the DEM's bilinear value there.  On other hard segments
        the linear interpolation of the end z; on a lake shore, the lake's z.
    counted : bool (rows, cols)
        Valid cells whose error counts: not in a flat area (inside it or on its outline, where the
        TIN is the lake's z) and, when there is a boundary, inside it or on its outline.
    flat_cells : int64 (rows, cols)
        Index into :attr:`flat_z` of the flat area holding the cell centre (inside or on its
        outline, or within ``sqrt(2) / 32`` cell of it, where the conforming stage may end a
        shore it cuts: :func:`_cells_near_outline`), -1 elsewhere.
    flat_z : float64 (f,)
        Each flat area's z, in the order given.
    """

    u: np.ndarray
    v: np.ndarray
    z: np.ndarray
    segments: np.ndarray
    kind: np.ndarray
    feature: np.ndarray
    z_from_dem: np.ndarray
    counted: np.ndarray
    flat_cells: np.ndarray
    flat_z: np.ndarray


def constraint_graph(constraints: Constraints, z: np.ndarray, valid: np.ndarray, tolerance: float) -> ConstraintGraph:
    """The planar graph of ``constraints`` over the DEM ``z`` (float, (rows, cols)) with ``valid``
    (bool, same shape), and the cells it rules; ``tolerance`` is ε in z units: the
    :func:`constraint_lines` of the arrays with the masks of the whole raster
    (:meth:`ConstraintLines.graph`).

    Raises
    ------
    InputError
        As :func:`constraint_lines`, and if ``z`` and ``valid`` are not two arrays of one shape.
    """
    z = np.asarray(z, dtype=np.float64)
    valid = np.asarray(valid, dtype=bool)
    if z.ndim != 2 or valid.shape != z.shape:
        raise InputError(f"the DEM and its valid mask must be two arrays of one shape, not {z.shape} and {valid.shape}")
    # Unit cells: the graph is in grid coordinates.
    grid = DemGrid(z, valid, (0.0, 1.0, 0.0, 0.0, 0.0, 1.0))
    return constraint_lines(constraints, grid, tolerance).graph(valid)


def constraint_lines(
    constraints: Constraints, dem: DemWindows, tolerance: float, window_cells: int = WINDOW_CELLS
) -> ConstraintLines:
    """The vector part of the planar graph of ``constraints`` over ``dem`` (:class:`DemWindows`),
    reading it in windows of at most ``window_cells`` cells (at least 4); ``tolerance`` is ε in z
    units.  Memory: the graph's, and one window.

    Lines are clipped to the extent of cell centres and snapped (module docstring).  Each graph
    point's z: a lake's z on its shore and strictly inside it; else a hard line's Z: its vertex's
    where the vertex snaps to, elsewhere (crossings) the linear interpolation along the input
    segment at the point's projection; else the DEM's bilinear
    value (:func:`dem_z_at`) on a hard line without Z; else NaN.  Where several forced z meet at a
    point (hard lines with Z, lake shores) they must agree within ``tolerance``; the first lake's,
    else the first line's, is taken.  The DEM is read over the bounding windows of the flat areas
    without z (for their lowest valid value) and of the boundary parts (until a valid cell inside
    is found), and around the points that take the DEM's z.

    Raises
    ------
    InputError
        Naming the feature id and the fix: a line with fewer than two distinct points after
        snapping, a line or flat area entirely outside the DEM, a ring with fewer than three
        distinct points or crossing itself (or another ring of its polygon), overlapping flat
        areas, a flat area with no z and no valid cell inside, a boundary part covering no valid
        cell, or two forced z at one point differing by more than ``tolerance`` (both ids and the
        point).
    ValueError
        If ``window_cells`` is below 4 (the cells around one point).
    """
    if window_cells < 4:
        raise ValueError(f"constraint_lines reads windows of at least 4 cells, not {window_cells}")
    shape = tuple(int(n) for n in dem.shape)
    origins = _Origins(shape)
    for line in constraints.breaklines:
        origins.add_breakline(line)
    polygons = []
    for index, area in enumerate(constraints.flat_areas):
        polygons.append(origins.add_polygon(area, FLAT, index, "flat area"))
    for part in constraints.boundary:
        polygons.append(origins.add_polygon(part, BOUNDARY, -1, "boundary feature"))
    table = origins.table()
    u, v, ends, origin = _planarize(table["x0"], table["y0"], table["x1"], table["y1"])

    flat_count = len(constraints.flat_areas)
    polygon_segments, outlines = [], []
    for polygon in polygons:
        # Even-odd: pieces snapped onto each other (a ring and the border a sliver apart) cancel.
        pairs, count = np.unique(np.sort(ends[np.isin(origin, polygon.origins)], axis=1), axis=0, return_counts=True)
        pairs = pairs[count % 2 == 1]
        polygon_segments.append(pairs)
        segments = np.column_stack([u[pairs[:, 0]], v[pairs[:, 0]], u[pairs[:, 1]], v[pairs[:, 1]]])
        outline = PolygonOutline(
            polygon.kind, polygon.index, polygon.feature_id, segments, _outline_frame(segments, shape)
        )
        outlines.append(outline)
        if polygon.kind == BOUNDARY and not _covers_valid(outline, dem, window_cells):
            raise InputError(
                f"boundary feature {polygon.feature_id} covers no valid DEM cell: draw it over the DEM's data "
                "or remove that part"
            )
    flat_z = _lake_elevations(constraints.flat_areas, outlines, dem, window_cells)
    inside_flat = _check_flats_apart(polygons, polygon_segments, u, v)

    flat_features = [area.feature_id for area in constraints.flat_areas]
    point_z = _point_elevations(
        table, u, v, ends, origin, inside_flat, flat_z, flat_features, dem, window_cells, tolerance
    )
    segments, kind, feature, z_from_dem = _merged_segments(table, ends, origin)
    if flat_count:
        midpoint_u = u[segments[:, 0]] + u[segments[:, 1]]
        midpoint_v = v[segments[:, 0]] + v[segments[:, 1]]
        by_column = _by_column(midpoint_u)
        for pairs in (pairs for pairs in polygon_segments[:flat_count] if len(pairs)):
            near = _points_in_box(midpoint_v, by_column, _box(2 * u[pairs], 2 * v[pairs]))
            z_from_dem[near] &= ~_strictly_inside(2 * u[pairs], 2 * v[pairs], midpoint_u[near], midpoint_v[near])
    return ConstraintLines(
        u=u,
        v=v,
        z=point_z,
        segments=segments,
        kind=kind,
        feature=feature,
        z_from_dem=z_from_dem,
        flat_z=flat_z,
        outlines=tuple(outlines),
        shape=shape,
    )


def dem_z_at(z, valid, cols, rows) -> np.ndarray:
    """The DEM's bilinear value at grid points ``(cols, rows)`` (float arrays, one shape), over
    the valid ones of the four cell centres around each point, their weights renormalized; NaN
    where none of them with a positive weight is valid.  Points outside the extent of cell centres
    take the value at the nearest point of it."""
    z = np.asarray(z, dtype=np.float64)
    r0, c0, fr, fc = _bilinear_corners(z.shape, cols, rows)
    return _bilinear(z, valid, (0, 0), r0, c0, fr, fc, z.shape)


def _bilinear_corners(shape, cols, rows):
    """For :func:`dem_z_at`: the first row and column of the four cell centres around each point,
    and the point's offsets from them."""
    n_rows, n_cols = shape
    cols = np.clip(np.asarray(cols, dtype=np.float64), 0, n_cols - 1)
    rows = np.clip(np.asarray(rows, dtype=np.float64), 0, n_rows - 1)
    c0 = np.minimum(np.floor(cols).astype(np.int64), max(n_cols - 2, 0))
    r0 = np.minimum(np.floor(rows).astype(np.int64), max(n_rows - 2, 0))
    return r0, c0, rows - r0, cols - c0


def _bilinear(z, valid, origin, r0, c0, fr, fc, shape):
    """:func:`dem_z_at` from :func:`_bilinear_corners`, the DEM given by its window ``z``,
    ``valid`` whose first cell is ``origin`` (row, column) of a raster of ``shape``."""
    n_rows, n_cols = shape
    total = np.zeros(fc.shape)
    weight = np.zeros(fc.shape)
    for dr, wr in ((0, 1 - fr), (1, fr)):
        for dc, wc in ((0, 1 - fc), (1, fc)):
            r = np.minimum(r0 + dr, n_rows - 1) - origin[0]
            c = np.minimum(c0 + dc, n_cols - 1) - origin[1]
            w = np.where(valid[r, c], wr * wc, 0.0)
            total += w * np.where(valid[r, c], z[r, c], 0.0)
            weight += w
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(weight > 0, total / weight, np.nan)


def _dem_z_in_windows(dem, cols, rows, window_cells):
    """:func:`dem_z_at` of ``dem`` (:class:`DemWindows`) at the points ``(cols, rows)`` (1-D), one
    read per bucket of :data:`DEM_Z_BUCKET` cells a side (smaller if ``window_cells`` asks) that
    holds points, of the cells around them."""
    shape = tuple(dem.shape)
    r0, c0, fr, fc = _bilinear_corners(shape, cols, rows)
    side = max(1, min(DEM_Z_BUCKET, math.isqrt(window_cells) - 1))
    bucket = (r0 // side) * (shape[1] // side + 1) + c0 // side
    order = np.argsort(bucket, kind="stable")
    result = np.full(len(r0), np.nan)
    if not len(r0):
        return result
    for group in np.split(order, np.flatnonzero(_group_starts(bucket[order]))[1:]):
        rows = (int(r0[group].min()), min(int(r0[group].max()) + 1, shape[0] - 1))
        cols = (int(c0[group].min()), min(int(c0[group].max()) + 1, shape[1] - 1))
        z, valid = dem.read(rows, cols)
        result[group] = _bilinear(z, valid, (rows[0], cols[0]), r0[group], c0[group], fr[group], fc[group], shape)
    return result


def _polygon_cells(u0, v0, u1, v1, rows, cols):
    """Cells (bool) of the window of rows ``rows[0] <= r < rows[1]`` and columns ``cols[0] <= c <
    cols[1]`` whose centres ``(16 c, 16 r)`` are inside the closed polygon whose outline is the
    lattice segments ``(u0, v0) -> (u1, v1)`` (int64, lattice units; closed cycles, in any order
    and direction), by the even-odd rule, exactly: the same in any window holding a cell.

    Row by row: the crossings of the non-horizontal segments with the row's line (half-open in v,
    so a vertex on the line is counted once per passing), paired in order along the row (all of
    them, wherever the window's columns are); the cells strictly between a pair are inside.
    Cells on the outline are added: vertices, crossings on a cell centre, and horizontal segments
    along a row of centres.
    """
    (r0, r1), (c0, c1) = rows, cols
    height, width = r1 - r0, c1 - c0
    u0, v0, u1, v1 = (np.asarray(a, dtype=np.int64) for a in (u0, v0, u1, v1))
    swap = v0 > v1
    u0, v0, u1, v1 = np.where(swap, u1, u0), np.where(swap, v1, v0), np.where(swap, u0, u1), np.where(swap, v0, v1)
    # Counts of crossings along a row: int32 is ample, and halves a large window's memory.
    inside = np.zeros((height, width + 1), dtype=np.int32)
    # Segments crossing a row of the window: v0 <= 16 r < v1 for some r0 <= r < r1.
    slanted = (v0 < v1) & (v0 <= LATTICE * (r1 - 1)) & (v1 > LATTICE * r0)
    su0, sv0, su1, sv1 = u0[slanted], v0[slanted], u1[slanted], v1[slanted]
    first = np.maximum(_ceil_div(sv0, LATTICE), r0)
    last = np.minimum(_ceil_div(sv1, LATTICE) - 1, r1 - 1)
    count = np.maximum(last - first + 1, 0)
    segment = np.repeat(np.arange(len(su0)), count)
    row = np.repeat(first, count) + ranks_in_runs(count)
    dv = (sv1 - sv0)[segment]
    # The crossing's u is numerator / dv, dv > 0.
    numerator = su0[segment] * dv + (LATTICE * row - sv0[segment]) * (su1 - su0)[segment]
    order = np.lexsort((numerator / dv, row))
    row, numerator, dv = row[order] - r0, numerator[order], dv[order]
    rank = ranks_in_runs(np.bincount(row, minlength=height))
    starts, ends = rank % 2 == 0, rank % 2 == 1
    if starts.sum() != ends.sum():
        raise InternalError("a polygon's outline is not made of closed cycles")
    # Cells strictly after an opening crossing and strictly before a closing one.
    opening = np.clip(numerator[starts] // (LATTICE * dv[starts]) + 1, c0, c1)
    closing = np.maximum(np.clip(_ceil_div(numerator[ends], LATTICE * dv[ends]), c0, c1), opening)
    np.add.at(inside, (row[starts], opening - c0), 1)
    np.add.at(inside, (row[ends], closing - c0), -1)
    cells = np.cumsum(inside, axis=1, dtype=np.int32)[:, :width] > 0
    on_centre = numerator % (LATTICE * dv) == 0
    centre_col = numerator[on_centre] // (LATTICE * dv[on_centre])
    keep = (centre_col >= c0) & (centre_col < c1)
    cells[row[on_centre][keep], centre_col[keep] - c0] = True
    _mark_centres(cells, np.concatenate([u0, u1]) - LATTICE * c0, np.concatenate([v0, v1]) - LATTICE * r0)
    level = (v0 == v1) & (v0 % LATTICE == 0) & (v0 >= LATTICE * r0) & (v0 < LATTICE * r1)
    lo = np.clip(_ceil_div(np.minimum(u0, u1)[level], LATTICE), c0, c1)
    hi = np.clip(np.maximum(u0, u1)[level] // LATTICE + 1, c0, c1)
    along = np.zeros((height, width + 1), dtype=np.int32)
    np.add.at(along, (v0[level] // LATTICE - r0, lo - c0), 1)
    np.add.at(along, (v0[level] // LATTICE - r0, hi - c0), -1)
    return cells | (np.cumsum(along, axis=1, dtype=np.int32)[:, :width] > 0)


def _outline_frame(segments, shape):
    """The window ``(r0, r1, c0, c1)`` (ends excluded) of the cells an outline ((k, 4) lattice
    segments) can hold in a raster of ``shape``; None for no segment."""
    if not len(segments):
        return None
    us, vs = segments[:, [0, 2]], segments[:, [1, 3]]
    r0, c0 = max(int(vs.min()) // LATTICE, 0), max(int(us.min()) // LATTICE, 0)
    r1, c1 = min(-(-int(vs.max()) // LATTICE) + 1, shape[0]), min(-(-int(us.max()) // LATTICE) + 1, shape[1])
    return r0, r1, c0, c1


def _outline_cells(outline, rows, cols):
    """The cells inside the polygon of ``outline`` (:class:`PolygonOutline`) in the window
    ``rows``, ``cols`` (ends excluded), where its frame meets the window: ``(part, cells)``, the
    slices of that part of the window and its cells (bool), or None where they do not meet.
    Rasterized in the outline's frame, so that every window gets the same crossings, exactly."""
    if not _frames_meet(outline.frame, rows, cols):
        return None
    r0, _, c0, _ = outline.frame
    (lo_r, hi_r), (lo_c, hi_c), part = _frame_part(outline.frame, rows, cols)
    u0, v0, u1, v1 = outline.segments.T
    cells = _polygon_cells(
        u0 - LATTICE * c0,
        v0 - LATTICE * r0,
        u1 - LATTICE * c0,
        v1 - LATTICE * r0,
        (lo_r - r0, hi_r - r0),
        (lo_c - c0, hi_c - c0),
    )
    return part, cells


def _frame_part(frame, rows, cols):
    """``(rows, cols, part)``: the raster rows and columns (ends excluded) where ``frame`` and the
    window ``rows``, ``cols`` meet, and the slices of that part of the window."""
    r0, r1, c0, c1 = frame
    lo_r, hi_r, lo_c, hi_c = max(rows[0], r0), min(rows[1], r1), max(cols[0], c0), min(cols[1], c1)
    return (lo_r, hi_r), (lo_c, hi_c), np.s_[lo_r - rows[0] : hi_r - rows[0], lo_c - cols[0] : hi_c - cols[0]]


def _frames_meet(frame, rows, cols):
    """Whether the window ``rows``, ``cols`` (ends excluded) meets ``frame`` (None: never)."""
    return frame is not None and frame[0] < rows[1] and rows[0] < frame[1] and frame[2] < cols[1] and cols[0] < frame[3]


def _flat_cells(outlines, rows, cols, shores=False):
    """:attr:`ConstraintGraph.flat_cells` in the window ``rows``, ``cols`` (ends excluded): each
    flat area's cells take its index, in order (a later one's where two hold a cell); with
    ``shores``, then the cells no flat area holds within a cut's rounding of a shore
    (:func:`_cells_near_outline`) take its index too."""
    flat_cells = np.full((rows[1] - rows[0], cols[1] - cols[0]), -1, dtype=np.int64)
    flats = [outline for outline in outlines if outline.kind == FLAT]
    for outline in flats:
        inside = _outline_cells(outline, rows, cols)
        if inside is not None:
            flat_cells[inside[0]][inside[1]] = outline.index
    for outline in flats if shores else ():
        if _frames_meet(outline.frame, rows, cols):
            part_rows, part_cols, part = _frame_part(outline.frame, rows, cols)
            window = flat_cells[part]
            window[_cells_near_outline(outline.segments, part_rows, part_cols) & (window < 0)] = outline.index
    return flat_cells


def _cells_near_outline(segments, rows, cols):
    """The cells (bool) of the window ``rows``, ``cols`` (ends excluded) whose centres lie within
    ``sqrt(1/2)`` lattice units (``sqrt(2) / 32`` cell) of a lattice segment ``(u0, v0, u1, v1)``
    (int64 (k, 4)), exactly.  Where the conforming stage cuts a shore at the TIN's outline it ends the shore at the
    outline's lattice point nearest the crossing, that close to it (:func:`.triangulation.cut_at_outline`):
    a cell vertex there becomes a corner of the lake's triangles."""
    cells = np.zeros((rows[1] - rows[0], cols[1] - cols[0]), dtype=bool)
    u0, v0, u1, v1 = np.asarray(segments, dtype=np.int64).reshape(-1, 4).T
    # Segments mostly along columns step along them, the others along rows (roles swapped).
    for a0, b0, a1, b1, major, minor, swapped in (
        (u0, v0, u1, v1, cols, rows, False),
        (v0, u0, v1, u1, rows, cols, True),
    ):
        da, db = a1 - a0, b1 - b0
        chosen = np.abs(da) > np.abs(db) if swapped else (np.abs(da) >= np.abs(db)) & (da != 0)
        a0, b0, da, db = a0[chosen], b0[chosen], da[chosen], db[chosen]
        first = np.maximum(_ceil_div(np.minimum(a0, a0 + da), LATTICE), major[0])
        last = np.minimum(np.maximum(a0, a0 + da) // LATTICE, major[1] - 1)
        count = np.maximum(last - first + 1, 0)
        segment = np.repeat(np.arange(len(a0)), count)
        k = np.repeat(first, count) + ranks_in_runs(count)
        a0, b0, da, db = a0[segment], b0[segment], da[segment], db[segment]
        # Only the nearest centre across can be that close: the line moves less than a lattice
        # unit across for its distance to change by sqrt(1/2) (|db| <= |da|).
        m = np.rint((b0 + (LATTICE * k - a0) * db / da) / LATTICE).astype(np.int64)
        cross = da * (LATTICE * m - b0) - db * (LATTICE * k - a0)
        length2 = da * da + db * db
        along = da * (LATTICE * k - a0) + db * (LATTICE * m - b0)
        near = (np.abs(cross) <= _isqrt(length2 // 2)) & (along >= 0) & (along <= length2)
        near &= (m >= minor[0]) & (m < minor[1])
        k, m = k[near], m[near]
        if swapped:
            cells[k - rows[0], m - cols[0]] = True
        else:
            cells[m - rows[0], k - cols[0]] = True
    return cells


def _isqrt(x):
    """The integer square root of non-negative int64 ``x`` (below 2**52), exactly."""
    root = np.floor(np.sqrt(x.astype(np.float64))).astype(np.int64)
    root -= root * root > x
    root += (root + 1) * (root + 1) <= x
    return root


def _windows(frame, window_cells):
    """The windows ``(rows, cols)`` (ends excluded) of at most ``window_cells`` cells that tile
    ``frame`` ``(r0, r1, c0, c1)``: blocks of whole rows when a row fits in one."""
    if frame is None:
        return
    r0, r1, c0, c1 = frame
    width = max(1, min(c1 - c0, window_cells))
    height = max(1, window_cells // width)
    for top in range(r0, r1, height):
        for left in range(c0, c1, width):
            yield (top, min(top + height, r1)), (left, min(left + width, c1))


def _read(dem, rows, cols):
    """The window ``rows``, ``cols`` (ends excluded) of ``dem``: ``(z, valid)``."""
    return dem.read((rows[0], rows[1] - 1), (cols[0], cols[1] - 1))


def _covers_valid(outline, dem, window_cells):
    """Whether a valid cell of ``dem`` is inside ``outline`` (read window by window until one is)."""
    for rows, cols in _windows(outline.frame, window_cells):
        _, valid = _read(dem, rows, cols)
        part, cells = _outline_cells(outline, rows, cols)
        if (valid[part] & cells).any():
            return True
    return False


# ----------------------------------------------------------------------------------------------
# Input segments


class _Polygon:
    """A flat area or boundary part's bookkeeping: its kind, index, feature id and origin ids."""

    def __init__(self, kind, index, feature_id, origins):
        self.kind, self.index, self.feature_id, self.origins = kind, index, feature_id, origins


class _Origins:
    """The input segments (*origins*) clipped to the extent, with how each gives z."""

    COLUMNS = ("x0", "y0", "x1", "y1", "ax", "ay", "bx", "by", "za", "zb")

    def __init__(self, shape):
        self.width, self.height = shape[1] - 1, shape[0] - 1
        self.columns = {name: [] for name in self.COLUMNS}
        self.kind, self.feature, self.rule, self.flat = [], [], [], []

    def count(self):
        return sum(len(block) for block in self.columns["x0"])

    def add(self, kind, feature_id, rule, flat, a, b, za, zb, clipped):
        """Origins of the segments ``a[i] -> b[i]`` (grid coordinates, (k, 2)) whose parts inside
        the extent are ``clipped`` ((k, 4) grid coordinates); returns their ids."""
        start = self.count()
        for name, values in zip(
            self.COLUMNS,
            (*(LATTICE * clipped.T), a[:, 0], a[:, 1], b[:, 0], b[:, 1], za, zb),
        ):
            self.columns[name].append(np.asarray(values, dtype=np.float64))
        k = len(a)
        self.kind.append(np.full(k, kind, dtype=np.uint8))
        self.feature.append(np.full(k, feature_id, dtype=np.int64))
        self.rule.append(np.full(k, rule, dtype=np.int8))
        self.flat.append(np.full(k, flat, dtype=np.int64))
        return np.arange(start, start + k)

    def add_breakline(self, line):
        cols, rows = (np.asarray(a, dtype=np.float64).ravel() for a in (line.cols, line.rows))
        name = f"breakline {line.feature_id}"
        if len(cols) != len(rows) or len(cols) < 2:
            raise InputError(f"{name} needs at least two vertices with a column and a row each: remove it or fix it")
        if not (np.isfinite(cols).all() and np.isfinite(rows).all()):
            raise InputError(f"{name} has a vertex without finite coordinates: fix its geometry")
        points = np.column_stack([cols, rows])
        a, b = points[:-1], points[1:]
        if line.z is None:
            za = zb = np.full(len(a), np.nan)
            rule = _DEM if line.hard else _FREE
        else:
            z = np.asarray(line.z, dtype=np.float64).ravel()
            if len(z) != len(cols) or not np.isfinite(z).all():
                raise InputError(f"{name} needs a finite Z at every vertex: fix its Z values or drop them")
            za, zb = z[:-1], z[1:]
            rule = _LINEAR if line.hard else _FREE
        # Less than half a lattice step outside the extent still rounds onto its border.
        clipped, inside = _clip(a, b, self.width, self.height, margin=NEAR_BORDER)
        if not inside.any():
            raise InputError(
                f"{name} lies entirely outside the DEM (the extent of its cell centres): remove it or use a DEM "
                "that covers it"
            )
        snapped = np.unique(_snap(clipped[inside].reshape(-1, 2)), axis=0)
        if len(snapped) < 2:
            raise InputError(
                f"{name} has fewer than two distinct points inside the DEM after snapping to 1/{LATTICE} of a "
                "cell: lengthen it or remove it"
            )
        kind = HARD if line.hard else SOFT
        self.add(kind, line.feature_id, rule, -1, a[inside], b[inside], za[inside], zb[inside], clipped[inside])

    def add_polygon(self, polygon, kind, flat, what):
        name = f"{what} {polygon.feature_id}"
        rings = []
        for cols, rows in polygon.rings:
            ring = np.column_stack(
                [np.asarray(cols, dtype=np.float64).ravel(), np.asarray(rows, dtype=np.float64).ravel()]
            )
            if not np.isfinite(ring).all():
                raise InputError(f"{name} has a vertex without finite coordinates: fix its geometry")
            if len(ring) > 1 and (ring[0] == ring[-1]).all():
                ring = ring[:-1]
            if len(np.unique(_snap(ring), axis=0)) < 3:
                raise InputError(
                    f"{name} has a ring with fewer than three distinct points after snapping to 1/{LATTICE} of a "
                    "cell: remove the ring or draw it larger"
                )
            rings.append(ring)
        if not rings:
            raise InputError(f"{name} has no ring: fix its geometry or remove it")
        _check_rings_simple(rings, name)
        a = np.concatenate(rings)
        b = np.concatenate([np.roll(ring, -1, axis=0) for ring in rings])
        clipped, inside = _clip(a, b, self.width, self.height)
        border = _border_inside(a, b, clipped[inside], _interior_on_left(rings)[inside], self.width, self.height)
        if not inside.any() and not len(border):
            raise InputError(
                f"{name} lies entirely outside the DEM (the extent of its cell centres): remove it or use a DEM "
                "that covers it"
            )
        rule = _LAKE if kind == FLAT else _FREE
        nan = np.full(len(a), np.nan)
        ids = [
            self.add(
                kind, polygon.feature_id, rule, flat, a[inside], b[inside], nan[inside], nan[inside], clipped[inside]
            )
        ]
        if len(border):
            ids.append(
                self.add(
                    kind,
                    polygon.feature_id,
                    rule,
                    flat,
                    border[:, :2],
                    border[:, 2:],
                    nan[: len(border)],
                    nan[: len(border)],
                    border,
                )
            )
        return _Polygon(kind, flat, polygon.feature_id, np.concatenate(ids))

    def table(self):
        def joined(blocks, dtype):
            return np.concatenate(blocks) if blocks else np.zeros(0, dtype=dtype)

        table = {name: joined(blocks, np.float64) for name, blocks in self.columns.items()}
        table["kind"] = joined(self.kind, np.uint8)
        table["feature"] = joined(self.feature, np.int64)
        table["rule"] = joined(self.rule, np.int8)
        table["flat"] = joined(self.flat, np.int64)
        return table


def _clip(a, b, width, height, margin=0.0):
    """The parts of segments ``a -> b`` ((k, 2) grid coordinates) inside ``[-margin, width +
    margin] x [-margin, height + margin]`` (Liang-Barsky): (k, 4) clipped end points, those cut by
    a side exactly on it, and where a part of positive length is left."""
    d = b - a
    t0, t1 = np.zeros(len(a)), np.ones(len(a))
    ok = np.ones(len(a), dtype=bool)
    cuts = []
    for axis, top in ((0, width), (1, height)):
        p, delta = a[:, axis], d[:, axis]
        level = delta == 0
        ok &= ~level | ((p >= -margin) & (p <= top + margin))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            lo, hi = (-margin - p) / delta, (top + margin - p) / delta
        rising = delta > 0
        entering = np.where(level, -np.inf, np.where(rising, lo, hi))
        leaving = np.where(level, np.inf, np.where(rising, hi, lo))
        cuts.append(
            (axis, entering, leaving, np.where(rising, -margin, top + margin), np.where(rising, top + margin, -margin))
        )
        t0, t1 = np.maximum(t0, entering), np.minimum(t1, leaving)
    ok &= t0 < t1
    start = np.where((t0 > 0)[:, None], a + t0[:, None] * d, a)
    end = np.where((t1 < 1)[:, None], a + t1[:, None] * d, b)
    for axis, entering, leaving, entry_side, exit_side in cuts:
        # Where a side cut the segment, the cut is on that side exactly.
        start[:, axis] = np.where((t0 > 0) & (t0 == entering), entry_side, start[:, axis])
        end[:, axis] = np.where((t1 < 1) & (t1 == leaving), exit_side, end[:, axis])
    return np.column_stack([start, end]), ok


def _interior_on_left(rings):
    """Per segment of ``rings`` ((n, 2) vertices each, closed back to the first): whether the
    polygon (even-odd over the rings) lies on its left: its ring turns counter-clockwise, unless
    an odd number of the other rings hold it (a hole)."""
    flags = []
    for i, ring in enumerate(rings):
        after = np.roll(ring, -1, axis=0)
        counter_clockwise = np.sum(ring[:, 0] * after[:, 1] - after[:, 0] * ring[:, 1]) > 0
        held = np.zeros(len(ring), dtype=bool)
        others = [other for j, other in enumerate(rings) if j != i]
        if others:
            a, b = np.concatenate(others), np.concatenate([np.roll(other, -1, axis=0) for other in others])
            middle = (ring + after) / 2
            held = _strictly_inside(
                np.column_stack([a[:, 0], b[:, 0]]), np.column_stack([a[:, 1], b[:, 1]]), middle[:, 0], middle[:, 1]
            )
        flags.append(held != counter_clockwise)
    return np.concatenate(flags)


def _border_inside(a, b, clipped, interior_on_left, width, height):
    """The pieces of the extent's border ``[0, width] x [0, height]`` inside the polygon whose
    ring segments are ``a -> b`` (grid coordinates), as (k, 4) segments: each side cut where the
    rings' clipped parts (``clipped``, (k, 4), ``interior_on_left`` of each as
    :func:`_interior_on_left`) end on it, a piece kept when its midpoint is inside (even-odd) and
    no ring runs along it, or when a ring runs along it with the polygon outside the extent (the
    piece cancels that sliver, which closes nothing)."""
    corners = np.array([[0, 0], [width, 0], [width, height], [0, height]], dtype=np.float64)
    ends = clipped.reshape(-1, 2)
    pieces = []
    for start, end in zip(corners, np.roll(corners, -1, axis=0)):
        if not (end - start).any():
            continue
        axis = 1 if end[0] != start[0] else 0  # the coordinate constant along the side
        along = 1 - axis
        first, last = sorted((start[along], end[along]))
        # Cut at the rings' end coordinates themselves (no parameter along the side and back,
        # which rounds): a piece and the ring part it meets snap to one lattice point.
        on_side = ends[ends[:, axis] == start[axis], along]
        cuts = np.unique(np.concatenate([[first, last], on_side[(on_side > first) & (on_side < last)]]))
        middle = (cuts[:-1] + cuts[1:]) / 2
        # A stretch a ring runs along is the ring's where the polygon is inside the extent beside
        # it; elsewhere the midpoints are off the rings.
        along_side = (clipped[:, axis] == start[axis]) & (clipped[:, 2 + axis] == start[axis])
        lo, hi = clipped[along_side][:, [along, 2 + along]].T
        spans = (np.minimum(lo, hi)[None] < middle[:, None]) & (middle[:, None] < np.maximum(lo, hi)[None])
        # The left of a ring piece along the side is toward the extent's inside when its left
        # normal, (-dy, dx), points inward (the constant coordinate grows inward from 0).
        left_normal = (lo - hi) if axis == 0 else (hi - lo)
        inward = left_normal * (1 if start[axis] == 0 else -1) > 0
        own = inward == interior_on_left[along_side]
        middle_points = np.empty((len(middle), 2))
        middle_points[:, axis], middle_points[:, along] = start[axis], middle
        in_polygon = _strictly_inside(
            np.column_stack([a[:, 0], b[:, 0]]),
            np.column_stack([a[:, 1], b[:, 1]]),
            middle_points[:, 0],
            middle_points[:, 1],
        )
        inside = spans[:, ~own].any(axis=1) | (~spans[:, own].any(axis=1) & in_polygon)
        for lo, hi in zip(cuts[:-1][inside], cuts[1:][inside]):
            piece = np.empty(4)
            piece[[axis, 2 + axis]], piece[[along, 2 + along]] = start[axis], (lo, hi)
            pieces.append(piece)
    return np.array(pieces, dtype=np.float64).reshape(-1, 4)


def _check_rings_simple(rings, name):
    """InputError when the snapped rings of one polygon cross themselves or each other, or
    overlap along a stretch; touching at a point is allowed."""
    snapped = [_snap(ring) for ring in rings]
    a = np.concatenate(snapped)
    b = np.concatenate([np.roll(ring, -1, axis=0) for ring in snapped])
    keep = (a != b).any(axis=1)
    a, b = a[keep], b[keep]
    first, second = _candidate_pairs(a[:, 0], a[:, 1], b[:, 0], b[:, 1])
    crossing, _, _ = _meetings(a, b, first, second)
    # A stretch shared by two segments: collinear with an end point of one strictly inside the other.
    overlap = np.zeros(len(first), dtype=bool)
    for p, q, r in (
        (a[first], b[first], a[second]),
        (a[first], b[first], b[second]),
        (a[second], b[second], a[first]),
        (a[second], b[second], b[first]),
    ):
        overlap |= _strictly_on(p, q, r) & _collinear(a[first], b[first], a[second], b[second])
    bad = crossing | overlap
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        where = (
            a[first[i]]
            if overlap[i]
            else _crossing_points(a[first[i : i + 1]], b[first[i : i + 1]], a[second[i : i + 1]], b[second[i : i + 1]])[
                0
            ]
        ) / LATTICE
        raise InputError(
            f"{name} crosses itself near column {where[0]:.4g}, row {where[1]:.4g} (after snapping to 1/{LATTICE} of a "
            "cell): fix its geometry (QGIS: Fix geometries) or widen the narrow part"
        )


# ----------------------------------------------------------------------------------------------
# Snap rounding and exact cleaning


def _planarize(x0, y0, x1, y1):
    """Snap-rounded planar graph of the segments ``(x0, y0) -> (x1, y1)`` (float64, lattice
    units): points ``u, v`` (int64, distinct), ``ends`` (int64 (m, 2) point ids, one row per piece
    of an input segment; pieces of different inputs may coincide) and ``origin`` (m,), the input
    segment of each piece."""
    x0, y0, x1, y1 = (np.asarray(a, dtype=np.float64) for a in (x0, y0, x1, y1))
    first, second = _candidate_pairs(x0, y0, x1, y1)
    a, b = np.column_stack([x0, y0]), np.column_stack([x1, y1])
    o1 = np.sign(_cross(b[first] - a[first], a[second] - a[first]))
    o2 = np.sign(_cross(b[first] - a[first], b[second] - a[first]))
    o3 = np.sign(_cross(b[second] - a[second], a[first] - a[second]))
    o4 = np.sign(_cross(b[second] - a[second], b[first] - a[second]))
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    crossings = _crossing_points(a[first[proper]], b[first[proper]], a[second[proper]], b[second[proper]])
    hot = np.unique(_nearest(np.concatenate([a, b, crossings])), axis=0)
    pieces, origin = _route(np.column_stack([a, b]), hot, np.arange(len(x0)))
    for _ in range(MAX_CLEANING_ROUNDS):
        long = (pieces[:, :2] != pieces[:, 2:]).any(axis=1)
        pieces, origin = pieces[long], origin[long]
        a, b = pieces[:, :2], pieces[:, 2:]
        first, second = _candidate_pairs(a[:, 0], a[:, 1], b[:, 0], b[:, 1])
        proper, split_segment, split_point = _meetings(a, b, first, second)
        if not proper.any() and not len(split_segment):
            points, inverse = np.unique(np.concatenate([a, b]), axis=0, return_inverse=True)
            ends = inverse.reshape(2, -1).T.astype(np.int64)
            return points[:, 0], points[:, 1], ends, origin
        crossing = np.zeros(len(pieces), dtype=bool)
        crossing[first[proper]] = crossing[second[proper]] = True
        rounded = _nearest(_crossing_points(a[first[proper]], b[first[proper]], a[second[proper]], b[second[proper]]))
        hot = np.unique(np.concatenate([a, b, rounded]), axis=0)
        rerouted, rerouted_origin = _route(pieces[crossing].astype(np.float64), hot, origin[crossing])
        keep = ~crossing[split_segment]
        split, split_origin = _split(
            pieces[~crossing], origin[~crossing], np.cumsum(~crossing)[split_segment[keep]] - 1, split_point[keep]
        )
        pieces, origin = np.concatenate([split, rerouted]), np.concatenate([split_origin, rerouted_origin])
    raise InternalError(
        f"snapping the constraints to the lattice did not make them planar in {MAX_CLEANING_ROUNDS} rounds"
    )


def _route(segments, hot, origin):
    """Snap rounding: each segment ((n, 4) float64 lattice units) as the chain through the
    centres of the hot pixels ((h, 2) int64) whose half-open squares ``[i - 1/2, i + 1/2) x
    [j - 1/2, j + 1/2)`` it passes through, in order.  Returns the chains' pieces ((m, 4) int64)
    and their origins."""
    px, py, qx, qy = segments.T
    # Buckets holding a few hot pixels each, where the pixels spread over the segments' extent;
    # no larger than the median segment, where they crowd along dense lines (a ring drawn with
    # many vertices a cell).
    extent = max(np.ptp(segments[:, [0, 2]]), np.ptp(segments[:, [1, 3]]), 1.0) if len(segments) else 1.0
    length = np.maximum(np.abs(qx - px), np.abs(qy - py))
    side = min(2 * extent / np.sqrt(max(len(hot), 1)), float(np.median(length)) if len(length) else 1.0)
    segment, pixel = _candidate_pairs(px, py, qx, qy, hot[:, 0], hot[:, 1], side=side)
    p = segments[segment, :2]
    d = segments[segment, 2:] - p
    centre = hot[pixel].astype(np.float64)
    t0, t1 = np.zeros(len(segment)), np.ones(len(segment))
    meets = np.ones(len(segment), dtype=bool)
    shut = []  # the t where each segment reaches the square's open sides (right, top)
    for axis in (0, 1):
        lo_side, hi_side = centre[:, axis] - 0.5, centre[:, axis] + 0.5
        level = d[:, axis] == 0
        meets &= ~level | ((p[:, axis] >= lo_side) & (p[:, axis] < hi_side))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t_lo, t_hi = (lo_side - p[:, axis]) / d[:, axis], (hi_side - p[:, axis]) / d[:, axis]
        t0 = np.where(level, t0, np.maximum(t0, np.minimum(t_lo, t_hi)))
        t1 = np.where(level, t1, np.minimum(t1, np.maximum(t_lo, t_hi)))
        shut.append(np.where(level, np.nan, t_hi))
    # A single point on the open sides belongs to the neighbouring pixel.
    meets &= (t0 < t1) | ((t0 == t1) & (t0 != shut[0]) & (t0 != shut[1]))
    # The pieces of a segment in its pixels are disjoint intervals of t: their middles order them,
    # even where one is a single point (a corner) that its neighbour's interval starts at.
    segment, pixel, middle = segment[meets], pixel[meets], (t0 + t1)[meets]
    order = np.lexsort((middle, segment))
    segment, pixel = segment[order], pixel[order]
    same = segment[1:] == segment[:-1]
    start, end = hot[pixel[:-1][same]], hot[pixel[1:][same]]
    return np.column_stack([start, end]).astype(np.int64), origin[segment[:-1][same]]


def _meetings(a, b, first, second):
    """Exact int64 meetings of lattice segment pairs ``(first[i], second[i])`` of ``a -> b``:
    where they cross properly (bool per pair), and the splits that end points lying strictly
    inside the other segment call for (segment ids and (k, 2) points)."""
    pa, pb, qa, qb = a[first], b[first], a[second], b[second]
    o1, o2 = _orient(pa, pb, qa), _orient(pa, pb, qb)
    o3, o4 = _orient(qa, qb, pa), _orient(qa, qb, pb)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    segments, points = [], []
    for owner, p, q, point in ((first, pa, pb, qa), (first, pa, pb, qb), (second, qa, qb, pa), (second, qa, qb, pb)):
        on = _strictly_on(p, q, point)
        segments.append(owner[on])
        points.append(point[on])
    return proper, np.concatenate(segments), np.concatenate(points)


def _split(pieces, origin, segment, point):
    """``pieces`` ((n, 4) int64) with each ``segment[i]`` cut at ``point[i]`` (on it, strictly
    inside); the cut pieces keep their origins."""
    if not len(segment):
        return pieces, origin
    p, q = pieces[:, :2], pieces[:, 2:]
    ids = np.concatenate([np.arange(len(pieces)), np.arange(len(pieces)), segment])
    stops = np.concatenate([p, q, point])
    along = ((stops - p[ids]) * (q - p)[ids]).sum(axis=1)
    table = np.unique(np.column_stack([ids, along, stops]), axis=0)  # sorted by segment, then along
    same = table[1:, 0] == table[:-1, 0]
    return np.column_stack([table[:-1, 2:][same], table[1:, 2:][same]]), origin[table[:-1, 0][same]]


def _snap(points):
    """The lattice points (int64) nearest to grid points."""
    return _nearest(LATTICE * np.asarray(points, dtype=np.float64))


def _nearest(points):
    """The lattice point whose half-open pixel ``[i - 1/2, i + 1/2)`` holds each point (lattice
    units), as the routing counts pixels."""
    return np.floor(np.asarray(points, dtype=np.float64) + 0.5).astype(np.int64)


def _crossing_points(pa, pb, qa, qb):
    """The crossing points of the lines ``pa -> pb`` and ``qa -> qb`` (float64 (k, 2))."""
    pa, pb, qa, qb = (np.asarray(x, dtype=np.float64).reshape(-1, 2) for x in (pa, pb, qa, qb))
    d, e = pb - pa, qb - qa
    t = _cross(qa - pa, e) / _cross(d, e)
    return pa + t[:, None] * d


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _orient(a, b, c):
    """Signs of the turns ``a -> b -> c``, exact on int64 lattice points."""
    return np.sign(_cross(b - a, c - a))


def _collinear(pa, pb, qa, qb):
    return (_orient(pa, pb, qa) == 0) & (_orient(pa, pb, qb) == 0)


def _strictly_on(p, q, point):
    """``point`` on the segment ``p -> q`` and not at an end (exact on int64)."""
    return (
        (_orient(p, q, point) == 0)
        & (((point - p) * (q - p)).sum(axis=1) > 0)
        & (((point - q) * (p - q)).sum(axis=1) > 0)
    )


def _candidate_pairs(x0, y0, x1, y1, px=None, py=None, side=None):
    """Pairs of segments that may meet: ``(first, second)`` index arrays, first < second, among the
    segments ``(x0, y0) -> (x1, y1)``; or, given points ``(px, py)``, (segment, point) pairs with
    the point within half a unit (per axis) of the segment.  A superset, from buckets of ``side``
    units (default: the median segment's extent).

    Each segment is sampled at steps of at most one bucket side and put in the buckets of its
    samples; a query also looks into the eight buckets around each of its samples, so two objects
    within one bucket side of each other always share a bucket (sides of at least one unit).
    """
    x0, y0, x1, y1 = (np.asarray(a, dtype=np.float64) for a in (x0, y0, x1, y1))
    if side is None:
        length = np.maximum(np.abs(x1 - x0), np.abs(y1 - y0))
        side = float(np.median(length)) if len(length) else 1.0
    side = max(1.0, side)
    item, bx, by = _bucket_samples(x0, y0, x1, y1, side)
    if px is None:
        stored_item, sbx, sby = item, bx, by
    else:
        px, py = np.asarray(px, dtype=np.float64), np.asarray(py, dtype=np.float64)
        stored_item, sbx, sby = _bucket_samples(px, py, px, py, side)
    offsets = np.array([-1, 0, 1])
    qx = (bx[:, None, None] + offsets[None, :, None]).repeat(3, axis=2).ravel()
    qy = (by[:, None, None] + offsets[None, None, :]).repeat(3, axis=1).ravel()
    query_item = np.repeat(item, 9)
    lo_x, lo_y = min(qx.min(initial=0), sbx.min(initial=0)), min(qy.min(initial=0), sby.min(initial=0))
    span = max(qy.max(initial=0), sby.max(initial=0)) - lo_y + 1
    stored_key = (sbx - lo_x) * span + (sby - lo_y)
    order = np.argsort(stored_key, kind="stable")
    stored_key, stored_item = stored_key[order], stored_item[order]
    query_key = (qx - lo_x) * span + (qy - lo_y)
    start = np.searchsorted(stored_key, query_key, "left")
    count = np.searchsorted(stored_key, query_key, "right") - start
    query = np.repeat(query_item, count)
    stored = stored_item[np.repeat(start, count) + ranks_in_runs(count)]
    if px is None:
        keep = query < stored
        query, stored = query[keep], stored[keep]
    width = max(len(x0), 0 if px is None else len(px))
    pairs = np.unique(query * width + stored)
    return pairs // width, pairs % width


def _bucket_samples(x0, y0, x1, y1, side):
    """(item, bucket x, bucket y) of samples at most ``side`` apart along each segment."""
    steps = np.ceil(np.maximum(np.abs(x1 - x0), np.abs(y1 - y0)) / side).astype(np.int64) + 1
    item = np.repeat(np.arange(len(x0)), steps)
    t = ranks_in_runs(steps) / np.maximum(steps - 1, 1)[item]
    x = x0[item] + t * (x1 - x0)[item]
    y = y0[item] + t * (y1 - y0)[item]
    bx, by = np.floor(x / side).astype(np.int64), np.floor(y / side).astype(np.int64)
    # One entry per item and bucket: consecutive samples of an item mostly share buckets.
    fresh = _group_starts(item) | _group_starts(bx) | _group_starts(by)
    return item[fresh], bx[fresh], by[fresh]


def _group_starts(sorted_values):
    """Where each run of equal values in ``sorted_values`` starts (bool, also for none)."""
    starts = np.ones(len(sorted_values), dtype=bool)
    starts[1:] = sorted_values[1:] != sorted_values[:-1]
    return starts


def _ceil_div(a, b):
    return -((-a) // b)


def _mark_centres(cells, u, v):
    """Set the cells whose centres are the lattice points ``(u, v)``, where there are any."""
    rows, cols = cells.shape
    at = (u % LATTICE == 0) & (v % LATTICE == 0) & (u >= 0) & (v >= 0) & (u < LATTICE * cols) & (v < LATTICE * rows)
    cells[v[at] // LATTICE, u[at] // LATTICE] = True


# ----------------------------------------------------------------------------------------------
# Points inside polygons, lakes, z


def _strictly_inside(us, vs, qu, qv):
    """Even-odd: whether each query point ``(qu, qv)`` is inside the polygon with segments
    ``(us[:, 0], vs[:, 0]) -> (us[:, 1], vs[:, 1])``; exact on integers when no query point lies on
    the outline (the callers' points are off it or told apart before), float otherwise."""
    us, vs = np.asarray(us), np.asarray(vs)
    qu, qv = np.asarray(qu), np.asarray(qv)
    swap = vs[:, 0] > vs[:, 1]
    u0, u1 = np.where(swap, us[:, 1], us[:, 0]), np.where(swap, us[:, 0], us[:, 1])
    v0, v1 = np.where(swap, vs[:, 1], vs[:, 0]), np.where(swap, vs[:, 0], vs[:, 1])
    order = np.argsort(qv, kind="stable")
    sorted_v = qv[order]
    start = np.searchsorted(sorted_v, v0, "left")
    count = np.maximum(np.searchsorted(sorted_v, v1, "left") - start, 0)
    segment = np.repeat(np.arange(len(u0)), count)
    query = order[np.repeat(start, count) + ranks_in_runs(count)]
    du, dv = (u1 - u0)[segment], (v1 - v0)[segment]
    left = (u0[segment] - qu[query]) * dv + (qv[query] - v0[segment]) * du < 0
    return np.bincount(query[left], minlength=len(qu)) % 2 == 1


def _check_flats_apart(polygons, polygon_segments, u, v):
    """InputError when two flat areas overlap: a graph segment of one strictly inside the other
    (its midpoint, exactly: segments of the planar graph do not cross), the same outline twice,
    or a stretch of outline they share (touching at points is allowed).  Returns the graph
    points strictly inside each flat area: (flat index, point id) arrays.  Only flat areas whose
    boxes meet are compared."""
    flats = [
        (polygon, pairs, _box(u[pairs], v[pairs]))
        for polygon, pairs in zip(polygons, polygon_segments)
        if polygon.kind == FLAT and len(pairs)
    ]
    flat_index, inner = [], []
    # Points by column and the boxes as arrays: each flat area meets the points and boxes in its
    # own box only, found without a pass over all of them in Python.
    by_column = _by_column(u)
    boxes = np.array([box for _, _, box in flats], dtype=np.int64).reshape(-1, 4)
    for i, (polygon, pairs, box) in enumerate(flats):
        near = _points_in_box(v, by_column, box)
        inside = near[_strictly_inside(u[pairs], v[pairs], u[near], v[near]) & ~np.isin(near, pairs)]
        flat_index.append(np.full(len(inside), polygon.index))
        inner.append(inside)
        meeting = (boxes[:, 0] <= box[2]) & (box[0] <= boxes[:, 2]) & (boxes[:, 1] <= box[3]) & (box[1] <= boxes[:, 3])
        meeting[i] = False
        for j in np.flatnonzero(meeting):
            other, other_pairs, _ = flats[j]
            shared = _rows_in(other_pairs, pairs)
            if shared.all() and _rows_in(pairs, other_pairs).all():
                raise _overlapping_flats(polygon.feature_id, other.feature_id)
            if shared.any():
                # Each lake's triangles are flat at its own z: an edge on both shores cannot be.
                raise InputError(
                    f"flat areas {polygon.feature_id} and {other.feature_id} share a stretch of outline: merge them "
                    "(Processing: Dissolve) if they are one water surface, or move them apart"
                )
            mid_u = u[other_pairs[~shared]].sum(axis=1)
            mid_v = v[other_pairs[~shared]].sum(axis=1)
            if _strictly_inside(2 * u[pairs], 2 * v[pairs], mid_u, mid_v).any():
                raise _overlapping_flats(polygon.feature_id, other.feature_id)
    if not flats:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(flat_index).astype(np.int64), np.concatenate(inner).astype(np.int64)


def _box(us, vs):
    return us.min(), vs.min(), us.max(), vs.max()


def _by_column(us):
    """``(order, sorted_us)`` of the points' ``us``, for :func:`_points_in_box`."""
    order = np.argsort(us, kind="stable")
    return order, us[order]


def _points_in_box(vs, by_column, box):
    """The ids, ascending, of the points in the closed ``box`` ``(u0, v0, u1, v1)``, their
    ``vs`` and :func:`_by_column` given: a search in the box's columns, not a pass over all."""
    order, sorted_us = by_column
    near = np.sort(order[np.searchsorted(sorted_us, box[0]) : np.searchsorted(sorted_us, box[2], side="right")])
    return near[(vs[near] >= box[1]) & (vs[near] <= box[3])]


def _rows_in(rows, table):
    """Which of the sorted point-id pairs ``rows`` are also in ``table``."""
    width = max(int(rows.max(initial=0)), int(table.max(initial=0))) + 1
    return np.isin(rows[:, 0] * width + rows[:, 1], table[:, 0] * width + table[:, 1])


def _overlapping_flats(first, second):
    return InputError(
        f"flat areas {first} and {second} overlap: a lake surface needs one z, so merge them or cut one out of "
        "the other"
    )


def _lake_elevations(flat_areas, outlines, dem, window_cells):
    """Each flat area's z: its own, or the lowest valid DEM value at the cell centres it holds in
    :attr:`ConstraintGraph.flat_cells`, read over its frame window by window."""
    elevations = np.full(len(flat_areas), np.nan)
    flats = outlines[: len(flat_areas)]
    frames = np.array([outline.frame or (0, 0, 0, 0) for outline in flats], dtype=np.int64).reshape(-1, 4)
    for i, area in enumerate(flat_areas):
        if area.z is not None and np.isfinite(area.z):
            elevations[i] = float(area.z)
            continue
        # Only the flat areas whose frames meet its own can take cells from it.
        r0, r1, c0, c1 = flats[i].frame or (0, 0, 0, 0)
        near = (frames[:, 0] < r1) & (r0 < frames[:, 1]) & (frames[:, 2] < c1) & (c0 < frames[:, 3])
        neighbours = [flats[j] for j in np.flatnonzero(near)]
        lowest = np.inf
        for rows, cols in _windows(flats[i].frame, window_cells):
            z, valid = _read(dem, rows, cols)
            held = valid & (_flat_cells(neighbours, rows, cols) == i)
            if held.any():
                lowest = min(lowest, float(z[held].min()))
        if not np.isfinite(lowest):
            raise InputError(
                f"flat area {area.feature_id} has no z and holds no valid DEM cell centre to take its lowest value "
                "from: give it a z in the Z field or remove it"
            )
        elevations[i] = lowest
    return elevations


def _point_elevations(table, u, v, ends, origin, inside_flat, flat_z, flat_features, dem, window_cells, tolerance):
    """Each graph point's z (see :func:`constraint_graph`); InputError where forced z disagree."""
    incidences = np.unique(np.column_stack([ends.ravel(), np.repeat(origin, 2)]), axis=0)
    point, source = incidences[:, 0], incidences[:, 1]
    rule = table["rule"][source].astype(np.int64)
    value = np.full(len(point), np.nan)
    lake = rule == _LAKE
    value[lake] = flat_z[table["flat"][source[lake]]]
    linear = rule == _LINEAR
    ax, ay, bx, by, za, zb = (table[name][source[linear]] for name in ("ax", "ay", "bx", "by", "za", "zb"))
    dx, dy = bx - ax, by - ay
    col, row = u[point[linear]] / LATTICE, v[point[linear]] / LATTICE
    t = np.clip(((col - ax) * dx + (row - ay) * dy) / (dx * dx + dy * dy), 0, 1)
    # A line's own vertex keeps its Z where it snaps to; points between take the interpolation.
    at = np.column_stack([u[point[linear]], v[point[linear]]])
    t[(at == _snap(np.column_stack([ax, ay]))).all(axis=1)] = 0
    t[(at == _snap(np.column_stack([bx, by]))).all(axis=1)] = 1
    value[linear] = za + t * (zb - za)
    # Points strictly inside a lake take its z, as its shore does.
    flat_index, inner = inside_flat
    point = np.concatenate([point, inner])
    rule = np.concatenate([rule, np.full(len(inner), _LAKE)])
    value = np.concatenate([value, flat_z[flat_index]])
    feature = np.concatenate([table["feature"][source], np.asarray(flat_features, dtype=np.int64)[flat_index]])
    input_order = np.concatenate([source, np.full(len(inner), -1)])
    forced = (rule == _LAKE) | (rule == _LINEAR)
    _check_agreement(point[forced], value[forced], feature[forced], rule[forced] == _LAKE, u, v, tolerance)
    # Per point, the first lake's z, else the first line's, else the DEM's.
    preference = np.select([rule == _LAKE, rule == _LINEAR, rule == _DEM], [0, 1, 2], 3)
    order = np.lexsort((input_order, preference, point))
    point, value, preference = point[order], value[order], preference[order]
    first = _group_starts(point)
    point, value, preference = point[first], value[first], preference[first]
    point_z = np.full(len(u), np.nan)
    point_z[point[preference < 2]] = value[preference < 2]
    from_dem = point[preference == 2]
    point_z[from_dem] = _dem_z_in_windows(dem, u[from_dem] / LATTICE, v[from_dem] / LATTICE, window_cells)
    return point_z


def _check_agreement(point, value, feature, lake, u, v, tolerance):
    """InputError at the first point where two forced z differ by more than ``tolerance``;
    ``lake``: the z is a flat area's, not a breakline's (feature ids are per layer)."""
    if not len(point):
        return
    order = np.lexsort((value, point))
    point, value, feature, lake = point[order], value[order], feature[order], lake[order]
    starts = np.flatnonzero(_group_starts(point))
    ends = np.r_[starts[1:], len(point)] - 1
    spread = value[ends] - value[starts]
    bad = np.flatnonzero(spread > tolerance)
    if not len(bad):
        return
    lo, hi = starts[bad[0]], ends[bad[0]]
    p = point[lo]
    where = f"column {u[p] / LATTICE:.4g}, row {v[p] / LATTICE:.4g}"
    values = f"z {value[lo]:.6g} and {value[hi]:.6g}"
    apart = f"more than ε = {tolerance:g} apart"
    if feature[lo] == feature[hi] and lake[lo] == lake[hi]:
        if lake[lo]:
            raise InputError(
                f"flat area {feature[lo]} has parts meeting at {where} with {values} there, {apart}: give the "
                "feature a z in the Z field, or make its parts separate features"
            )
        raise InputError(
            f"breakline {feature[lo]} passes {where} twice, with {values} there, {apart}: fix its Z values, make it "
            "a soft line, or keep it from turning back along or across itself"
        )
    names = [f"{'flat area' if lake[k] else 'breakline'} {feature[k]}" for k in (lo, hi)]
    if lake[lo] and lake[hi]:
        fix = "give them the same z, or move them apart"
    elif lake[lo] or lake[hi]:
        fix = "fix the breakline's Z values, make it a soft line, or move it off the flat area"
    else:
        fix = "fix their Z values, make one of them a soft line, or move them apart"
    raise InputError(f"{names[0]} and {names[1]} force {values} at {where}, {apart}: {fix}")


def _merged_segments(table, ends, origin):
    """The graph's segments: pieces on the same two points merged, their kinds or-ed, the first
    origin's feature kept; z from the DEM where a piece is a hard line without Z and none forces z."""
    key = np.sort(ends, axis=1)
    segments, inverse = np.unique(key, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    kind = np.zeros(len(segments), dtype=np.uint8)
    np.bitwise_or.at(kind, inverse, table["kind"][origin])
    first = np.full(len(segments), np.iinfo(np.int64).max)
    np.minimum.at(first, inverse, origin)
    rule = table["rule"][origin]
    dem = np.zeros(len(segments), dtype=bool)
    dem[inverse[rule == _DEM]] = True
    forced = np.zeros(len(segments), dtype=bool)
    forced[inverse[(rule == _LINEAR) | (rule == _LAKE)]] = True
    return segments.astype(np.int64), kind, table["feature"][first], dem & ~forced
