"""The seams of a tiled run with constraints (:mod:`.constrained`, steps 1 and 2): the graph
split at every inner seam (:func:`seam_split_lines`), and each seam segment's profile through the
points the constraints force on it (:func:`seam_vertices`)."""

from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..constraints.lines import BOUNDARY, FLAT, HARD, LATTICE, SOFT, Breakline, constraint_lines
from ..errors import InputError
from ..tin.domain import coverable_cells, filled_elevations
from .raster_tin import _cell
from .seams import profile_tolerance, run_profiles, seam_edges

# Feature ids of the helper lines along the seams: below any layer's.
SEAM_FEATURE = -(1 << 40)
HELPER_IDS = 1 << 30


def seam_split_lines(constraints, dem, tolerance, layout):
    """The whole raster's :class:`..constraints.lines.ConstraintLines` over ``dem`` (read in
    windows) with every segment split where it crosses an inner seam of ``layout`` (see the module
    docstring, step 1)."""
    rows, cols = dem.shape
    inner_cols, inner_rows = layout.col_cuts[1:-1], layout.row_cuts[1:-1]
    helpers = tuple(
        Breakline(SEAM_FEATURE + k, np.array([c, c], float), np.array([0.0, rows - 1.0]), None, False)
        for k, c in enumerate(inner_cols)
    ) + tuple(
        Breakline(SEAM_FEATURE + len(inner_cols) + k, np.array([0.0, cols - 1.0]), np.array([r, r], float), None, False)
        for k, r in enumerate(inner_rows)
    )
    lines = constraint_lines(replace(constraints, breaklines=tuple(constraints.breaklines) + helpers), dem, tolerance)
    # Helpers come after the user's lines, before the lakes and the boundary: a piece of a lake
    # shore or the boundary lying on a seam merges into the helper's piece there and carries its
    # feature id, with its own kind or-ed into the helper's SOFT.
    helper = is_helper(lines.feature) & (lines.kind == SOFT)
    merged = is_helper(lines.feature) & ~helper
    kind = lines.kind.copy()
    kind[merged] &= ~np.uint8(SOFT)
    feature = _ring_features(lines, merged, kind, constraints)
    keep = ~helper
    return replace(
        lines,
        segments=lines.segments[keep],
        kind=kind[keep].astype(np.uint8),
        feature=feature[keep],
        z_from_dem=lines.z_from_dem[keep],
    )


def _ring_features(lines, merged, kind, constraints):
    """``lines.feature`` with the ``merged`` pieces (a lake shore's or the boundary's, merged into
    a seam helper's) given the feature id of their ring: that of a piece of the same kind joined
    to them through the ring's points, else the first flat area's or boundary part's."""
    feature = lines.feature.copy()
    for flag, polygons in ((BOUNDARY, constraints.boundary), (FLAT, constraints.flat_areas)):
        chosen = merged & ((kind & flag) != 0)
        if not chosen.any():
            continue
        ring = np.flatnonzero((kind & flag) != 0)
        a, b = lines.segments[ring, 0], lines.segments[ring, 1]
        n = len(lines.u)
        _, component = connected_components(coo_matrix((np.ones(len(ring)), (a, b)), shape=(n, n)), directed=False)
        named = {}
        for k in ring[~merged[ring]]:
            named.setdefault(component[lines.segments[k, 0]], int(lines.feature[k]))
        for k in np.flatnonzero(chosen):
            feature[k] = named.get(component[lines.segments[k, 0]], polygons[0].feature_id)
    return feature


def is_helper(feature):
    """Which feature ids are seam helpers' (:func:`seam_split_lines`)."""
    return (feature >= SEAM_FEATURE) & (feature < SEAM_FEATURE + HELPER_IDS)


@dataclass(frozen=True)
class ConstrainedSeam:
    """The profile of one seam segment (:func:`seam_vertices`).

    Attributes
    ----------
    cells : dict
        Its cell vertices, ``{(row, col): z}``.
    points : dict
        The z of the graph points on it, ``{(u, v): z}`` (lattice).
    edges : list
        The edges between its cell vertices that a tile must hold a triangle on,
        ``[(cell, cell, side, support)]`` (as :func:`.seams.seam_edges`: side -1 the tile before,
        +1 the tile after).
    positions : ndarray of int64
        The cell vertices' positions along the segment.
    valid, counted : ndarray of bool
        Along the segment: its valid cells, and those whose error counts
        (:attr:`..constraints.lines.ConstraintGraph.counted`).
    sample_z : ndarray of float64
        Along the segment: the DEM, NaN at nodata.
    """

    cells: dict
    points: dict
    edges: list
    positions: np.ndarray
    valid: np.ndarray
    counted: np.ndarray
    sample_z: np.ndarray


@dataclass(frozen=True)
class ConstrainedSeamTask:
    """What a worker needs for one seam segment of a constrained tiled run (:func:`constrained_seam`):
    the arguments of :func:`seam_vertices`, ``lines`` cut down to the segment (:func:`seam_lines`)
    and ``node_z`` to its two nodes."""

    segment: object
    source: object
    lines: object
    node_z: dict
    inner: tuple
    options: object


def constrained_seam(task, is_cancelled=None, progress=None):
    """The :class:`ConstrainedSeam` of ``task`` (:func:`seam_vertices`), on a worker."""
    return seam_vertices(task.segment, task.source, task.lines, task.node_z, task.inner, task.options)


def seam_lines(lines, segment):
    """``lines`` cut down to what the profile of ``segment`` reads (:func:`seam_vertices`): the
    points on its line between its ends, the segments at them and their other ends, and every
    outline and flat area's z (the cells they rule)."""
    across, along = (lines.v, lines.u) if segment.axis == 0 else (lines.u, lines.v)
    on = across == LATTICE * segment.line
    on &= (along >= LATTICE * segment.start) & (along <= LATTICE * segment.stop)
    at = on[lines.segments].any(axis=1)
    points = np.union1d(np.flatnonzero(on), lines.segments[at].ravel())
    index = np.full(len(lines.u), -1, dtype=np.int64)
    index[points] = np.arange(len(points))
    return replace(
        lines,
        u=lines.u[points],
        v=lines.v[points],
        z=lines.z[points],
        segments=index[lines.segments[at]].reshape(-1, 2),
        kind=lines.kind[at],
        feature=lines.feature[at],
        z_from_dem=lines.z_from_dem[at],
    )


def seam_vertices(segment, source, lines, node_z, inner, options):
    """The :class:`ConstrainedSeam` of ``segment`` (step 2 of the module docstring), read from
    ``source`` in a window around it; ``lines`` is the graph's vector part, ``node_z`` the nodes'
    elevations (:func:`.raster_tin.node_elevations`), ``inner`` whether the tile before and the
    tile after have an inner line next to the seam.

    In each run of coverable cells the profile keeps within :func:`.seams.profile_tolerance` of its
    valid cells outside lakes and goes through its ends (lake cells at their lake's z, nodata
    cells near their nearest valid cell's in the window), its nodes and the graph points on it with
    forced z (hard lines, lake shores), fixed.  Its coverable cells at graph points, and (but in
    ``fill`` mode) next to a cell of an inner line that triangles may not cover, are vertices too.

    Raises
    ------
    InputError
        If a forced z (a hard line's or a lake's) at a counted cell centre of the seam is farther
        than ε from the DEM there, as the conforming stage refuses it in a whole run, or the
        window cannot be read.
    """
    tolerance, nodata_mode = options.tolerance, options.nodata_mode
    k = max(int(options.outline_tolerance), 0) if nodata_mode == "outline" else 0
    halo = k + 1
    if segment.axis == 0:
        window = ((segment.line - halo, segment.line + halo), (segment.start - k, segment.stop + k))
    else:
        window = ((segment.start - k, segment.stop + k), (segment.line - halo, segment.line + halo))
    z, valid = source.read(*window)
    top, left = max(window[0][0], 0), max(window[1][0], 0)
    coverable = coverable_cells(valid, nodata_mode, options.outline_tolerance)
    largest = float(np.abs(z[valid]).max(initial=0.0))
    filled = filled_elevations(z, valid) if valid.any() else np.zeros(z.shape)
    along_u = segment.axis == 0
    if not along_u:  # work along rows
        z, valid, coverable, filled = z.T, valid.T, coverable.T, filled.T
        top, left = left, top
    line = segment.line - top
    span = slice(segment.start - left, segment.stop - left + 1)
    line_z, line_valid, line_filled = z[line, span], valid[line, span], filled[line, span]
    cells_r, cells_c = segment.cells(np.arange(segment.length))
    first = (segment.line, segment.start) if along_u else (segment.start, segment.line)
    counted, lake = lines.ruled_cells(line_valid[None, :] if along_u else line_valid[:, None], *first)
    counted, lake = counted.ravel(), lake.ravel()
    in_lake = lake >= 0
    on = (lines.v == LATTICE * segment.line) if along_u else (lines.u == LATTICE * segment.line)
    along = (lines.u if along_u else lines.v)[on] / LATTICE - segment.start
    ok = (along >= 0) & (along <= segment.length - 1)
    points = np.flatnonzero(on)[ok]
    along = along[ok]
    point_z = lines.z[points]
    forced = ~np.isnan(point_z)
    at_cell = forced & (along == np.rint(along))
    cell = np.rint(along[at_cell]).astype(np.int64)
    off = counted[cell] & (np.abs(point_z[at_cell] - line_z[cell]) > tolerance)
    if off.any():
        point = points[np.flatnonzero(at_cell)[np.flatnonzero(off)[0]]]
        # Only a hard line forces z at a counted cell (a lake's cells are not counted): the soft
        # lines through the point are not named.
        at = (lines.segments == point).any(axis=1) & ((lines.kind & HARD) != 0)
        users = lines.feature[at][~is_helper(lines.feature[at])]
        who = f"feature {int(users.min())}" if len(users) else "a flat area"
        row, col = int(lines.v[point]) // LATTICE, int(lines.u[point]) // LATTICE
        raise InputError(
            f"{who}: its z {lines.z[point]:g} is farther than ε = {tolerance:g} from the DEM "
            f"({line_z[cell[np.flatnonzero(off)[0]]]:g}) at row {row}, column {col}, on a tile seam: correct the "
            "line's Z, or leave it without Z to take the DEM's"
        )
    lake_z = lines.flat_z[np.maximum(lake, 0)] if len(lines.flat_z) else np.zeros(segment.length)
    centre = np.where(in_lake, lake_z, np.where(line_valid, line_z, line_filled))
    margin = np.where(in_lake, 0.0, profile_tolerance(tolerance, largest) - 1e-9 * tolerance)
    ends = [_cell(segment, 0), _cell(segment, segment.length - 1)]
    ends_z = [
        float(lake_z[0]) if in_lake[0] else node_z[ends[0]],
        float(lake_z[-1]) if in_lake[-1] else node_z[ends[1]],
    ]
    for end, position in ((0, 0.0), (1, segment.length - 1.0)):
        at_node = forced & (along == position)
        if at_node.any():
            ends_z[end] = float(point_z[at_node][0])
    line_coverable = coverable[line, span]
    lo, hi = centre - margin, centre + margin
    sampled = _forced_along(segment, lines, line_z, line_valid)
    held = ~np.isnan(sampled)
    far = held & counted & (np.abs(sampled - line_z) > tolerance)
    if far.any():
        at = int(np.flatnonzero(far)[0])
        row, col = int(cells_r[at]), int(cells_c[at])
        raise InputError(
            f"a hard line along a tile seam has z {sampled[at]:g} at row {row}, column {col}, farther than "
            f"ε = {tolerance:g} from the DEM ({line_z[at]:g}): correct the line's Z, or leave it without Z to take "
            "the DEM's"
        )
    # Where a line forces z at a cell the profile's interval takes it in: nothing is measured
    # there but at counted cells, where it is within ε (rounding kept inside the interval).
    sampled[held & counted] = np.clip(sampled[held & counted], lo[held & counted], hi[held & counted])
    lo[held], hi[held] = np.minimum(lo[held], sampled[held]), np.maximum(hi[held], sampled[held])
    px, vertex_z = run_profiles(
        lo, hi, line_valid & ~in_lake, line_coverable, ends_z, along[forced], point_z[forced], sampled=sampled
    )
    is_cell = px == np.rint(px)
    sides = [coverable[line + offset, span] if inner[index] else None for index, offset in ((0, -1), (1, 1))]
    positions, cell_z = px[is_cell].astype(np.int64), vertex_z[is_cell]
    # Graph points at cell centres are cell vertices, so that both tiles have them (a line may
    # end on the seam from one side only).
    wanted = np.zeros(segment.length, dtype=bool)
    wanted[np.rint(along[along == np.rint(along)]).astype(np.int64)] = True
    if nodata_mode != "fill":
        # The coverable cells next to a cell of an inner line that triangles may not cover are
        # vertices too: the tiles' triangles between the seam and a void then stay small, and
        # where they leave a gap beside the seam it is a cell wide at most.
        blocked = np.zeros(segment.length, dtype=bool)
        for side in sides:
            if side is not None:
                blocked |= ~side
        wanted |= ndimage.binary_dilation(blocked, structure=np.ones(3, bool))
    extra = np.setdiff1d(np.flatnonzero(wanted & line_coverable), positions)
    if len(extra):
        positions = np.concatenate([positions, extra])
        cell_z = np.concatenate([cell_z, np.interp(extra, px, vertex_z)])
        order = np.argsort(positions)
        positions, cell_z = positions[order], cell_z[order]
    positions, cell_z, edge_side, support, _ = seam_edges(
        positions, cell_z, line_coverable, line_valid, sides, nodata_mode, profile=(px, vertex_z)
    )
    # A forced point at a cell centre is that cell's vertex at exactly its own z, as the tiles
    # take it (the profile's greedy widens fixed intervals by a slack).
    fixed = np.rint(along[at_cell]).astype(np.int64)
    where = np.minimum(np.searchsorted(positions, fixed), len(positions) - 1)
    hit = positions[where] == fixed
    cell_z = cell_z.copy()
    cell_z[where[hit]] = point_z[at_cell][hit]
    # Likewise a lake's cells are at exactly its z, as its triangles are.
    cell_z = np.where(in_lake[positions], lake_z[positions], cell_z)
    rows, cols = segment.cells(positions)
    edges = []
    for e in np.flatnonzero(edge_side):
        s_rows, s_cols = segment.cells(support[e : e + 1])
        s_row, s_col = int(s_rows[0]), int(s_cols[0])
        if along_u:
            s_row += int(edge_side[e])
        else:
            s_col += int(edge_side[e])
        edges.append(
            ((int(rows[e]), int(cols[e])), (int(rows[e + 1]), int(cols[e + 1])), int(edge_side[e]), (s_row, s_col))
        )
    lattice = np.rint(LATTICE * (segment.start + along)).astype(np.int64)
    keys = (
        zip(lattice.tolist(), [LATTICE * segment.line] * len(lattice))
        if along_u
        else zip([LATTICE * segment.line] * len(lattice), lattice.tolist())
    )
    on_profile = np.where(forced, point_z, np.interp(along, px, vertex_z))
    return ConstrainedSeam(
        cells=dict(zip(zip(rows.tolist(), cols.tolist()), cell_z.tolist())),
        points=dict(zip(keys, on_profile.tolist())),
        edges=edges,
        positions=positions,
        valid=line_valid.copy(),
        counted=counted,
        sample_z=np.where(line_valid, line_z, np.nan),
    )


def _forced_along(segment, lines, line_z, line_valid):
    """The z that the hard lines and lake shores lying along ``segment`` force at its cells (as
    the conforming stage sets it at the vertices on them: the DEM's value on a hard line without Z,
    NaN at nodata, else the linear one between the segment's ends), NaN elsewhere; ``line_z`` and
    ``line_valid`` are the DEM along it."""
    forced = np.full(segment.length, np.nan)
    line = LATTICE * segment.line
    across, along = (lines.v, lines.u) if segment.axis == 0 else (lines.u, lines.v)
    a, b = lines.segments[:, 0], lines.segments[:, 1]
    lying = (across[a] == line) & (across[b] == line) & ((lines.kind & (HARD | FLAT)) != 0)
    for k in np.flatnonzero(lying):
        lo, hi = sorted((int(along[a[k]]), int(along[b[k]])))
        cells = np.arange(-(-lo // LATTICE), hi // LATTICE + 1)
        cells = cells[(cells >= segment.start) & (cells <= segment.stop)]
        t = (LATTICE * cells - along[a[k]]) / (along[b[k]] - along[a[k]])
        z = lines.z[a[k]] + t * (lines.z[b[k]] - lines.z[a[k]])
        if lines.z_from_dem[k] and not lines.kind[k] & FLAT:
            # The DEM's bilinear value at a cell centre is the cell's (NaN at nodata).
            position = cells - segment.start
            z = np.where(line_valid[position], line_z[position], np.nan)
        forced[cells - segment.start] = z
    return forced
