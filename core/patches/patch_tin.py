"""DEM to TIN by the partition method at scale: planar patches stitched, the rest refined.

The pipeline of :func:`simplify_patches`, after Agarwal & Suri's partition framework (Sections 1,
3, 5 and 6), restricted so that it runs on millions of cells:

1. the restricted compliant-partition DP (:mod:`.hierarchy`) partitions the valid cells into
   pieces that each fit a plane within ε, over a k-d hierarchy with breakline cuts (:mod:`.lines`);
2. adjacent pieces whose union still fits join into patches, and the cells of small patches go
   to an adjacent larger one that fits them (:mod:`.merge`);
3. patches of at least ``MIN_PATCH_CELLS`` cells are shrunk to polygons through their own cells
   (:mod:`.outline`), lifted to their planes: the gaps between them hold no cell centre.  A patch
   is kept where it pays, measured: where its polygon has fewer corners than the vertices the
   refinement alone puts on its cells (the partition runs only near bends of the DEM at the
   scale of ε, see :func:`_promising`; elsewhere the refinement's triangles are large);
4. the outlines become the constraint edges of a lattice triangulation (:mod:`.cdt`), which the
   refinement of :mod:`..tin.refine` then refines where cells are left (the hybrid): it never
   flips an outline edge, never moves a patch corner and never inserts a patch cell, so gaps and
   the regions without large patches are triangulated together, in one triangulation, without
   T-junctions;
5. corners merge where the planes agree within ε (:mod:`.decimate`);
6. the independent evaluator of :mod:`..tin.evaluate` checks every valid cell; a violation raises
   InternalError and nothing is returned.

The guarantee is ε at every valid cell centre.  The ``O(K_o log K_o)`` size bound of Theorem 6.3
belongs to the exact DP over all canonical lines (:mod:`..partition.compliant`), not to this
restricted family.
"""

from dataclasses import dataclass
from typing import Optional, Union

import numpy as np
from scipy import ndimage

from ..choices import check_choice
from ..dem_options import TECHNIQUES, SimplifyOptions
from ..errors import check_cancelled
from ..hints import IsCancelled, Progress
from ..sampling import DemGrid, check_memory
from ..tin.domain import coverable_cells, filled_elevations
from ..tin.grid_tin import Tin, checked_tin
from ..tin.refine import InitialTin, Refinement, greedy_refinement, hull_cells
from .cdt import ConstrainedTriangulation, regions
from .decimate import collapse_edges
from .hierarchy import partition_grid
from .lines import break_cells, cut_directions
from .merge import grow, merge_pieces
from .outline import Outlines, simplify_loops, solid_squares, trace_loops

# Patches smaller than this are left to the refinement.
MIN_PATCH_CELLS = 16
# The partition runs within TILE_MARGIN cells of a bend (see _promising).
TILE_MARGIN = 64
# The auto method measures the refinement on tiles of MEASURE_TILE cells with a margin.
MEASURE_TILE = 256
MEASURE_MARGIN = 32


@dataclass(frozen=True)
class PatchTin(Tin):
    """A :class:`..tin.grid_tin.Tin` made by the partition method, with its planar patches.

    Attributes
    ----------
    triangle_patch : ndarray of int64, shape (m,)
        The patch of each triangle, -1 for triangles of the gaps and of the refined regions.
        The triangles of one patch are coplanar: their vertices lie on the patch's plane.
    n_patches : int
        Patches kept as polygons.
    stats : dict
        Counts of each stage: pieces of the DP, patches after merging, patches kept, outline
        corners before and after simplification, vertices before and after merging corners, and
        how the plane fits were decided.
    """

    triangle_patch: np.ndarray
    n_patches: int
    stats: dict


def simplify_patches(
    grid: DemGrid,
    tolerance: float,
    max_vertices: int = 0,
    geographic: bool = False,
    progress: Optional[Progress] = None,
    is_cancelled: Optional[IsCancelled] = None,
    method: str = "optimized",
    nodata_mode: str = "outline",
    outline_tolerance: int = 1,
    cuts: bool = True,
    merge_corners: bool = True,
    measured: bool = False,
) -> Union[PatchTin, Tin]:
    """Approximate a DEM by a TIN within a vertical tolerance of every valid cell centre, by
    planar patches where the DEM has them and refinement elsewhere.

    Parameters
    ----------
    grid : DemGrid
        The DEM; it is not modified.
    tolerance : float
        ε, in the DEM's z units, > 0.
    max_vertices : int
        Vertex budget (0 for none), counting the patches' corners; when the refinement reaches it
        first the TIN is returned with ``within_tolerance=False``.
    geographic : bool
        The geotransform is in degrees: slope is computed in metres.
    progress : callable(float), optional
        Receives percentages in [0, 100].
    is_cancelled : callable() -> bool, optional
        Polled between stages and batches; True raises :class:`~..errors.Cancelled`.
    method : str
        The refinement's method outside the patches (see :func:`..tin.grid_tin.simplify_grid`).
    nodata_mode, outline_tolerance
        As for :func:`..tin.grid_tin.simplify_grid`.
    cuts : bool
        Let the DP cut blocks along breaklines (:mod:`.lines`); False keeps to the k-d splits.
    merge_corners : bool
        Merge corners where the planes agree (:mod:`.decimate`).
    measured : bool
        Keep a patch only where it pays, by measured size: where its outline has fewer corners
        than the vertices the refinement alone puts on its cells (the ``auto`` method); False
        keeps every patch of at least ``MIN_PATCH_CELLS`` cells (the ``partition`` method).

    Returns
    -------
    PatchTin

    Raises
    ------
    InputError
        For the inputs :func:`..tin.grid_tin.simplify_grid` refuses.
    InternalError
        If the independent evaluator finds a sample farther than ε, a valid sample uncovered or a
        nodata centre covered against the mode (a bug: nothing is returned).
    """
    check_choice(method, TECHNIQUES.items(), "method")
    options = SimplifyOptions(tolerance, max_vertices, method, nodata_mode, outline_tolerance)
    return patches_to_tin(grid, options, geographic, progress, is_cancelled, cuts, merge_corners, measured)


def patches_to_tin(
    grid,
    options,
    geographic=False,
    progress=None,
    is_cancelled=None,
    cuts=True,
    merge_corners=True,
    measured=False,
):
    """:func:`simplify_patches` with its options as one validated
    :class:`..dem_options.SimplifyOptions`; the methods "partition" and "auto" refine outside the
    patches as "optimized" does."""
    tolerance, max_vertices = options.tolerance, options.max_vertices
    nodata_mode, outline_tolerance = options.nodata_mode, options.outline_tolerance
    check_memory(*grid.shape)
    report = _Progress(progress)
    z, valid = grid.z, grid.valid
    coverable = coverable_cells(valid, nodata_mode, outline_tolerance)
    z_filled = z if valid.all() else filled_elevations(z, valid)
    planning = planning_tolerance(z, valid, tolerance)
    # Corner merging (:mod:`.decimate`) removes the vertices a decimation would.
    techniques = options.techniques._replace(decimate=False)._asdict()

    def refine(window=(slice(None), slice(None)), initial=None, progress=None, budget=0):
        cover = coverable[window]
        return greedy_refinement(
            z_filled[window],
            valid[window],
            tolerance,
            max_vertices=budget,
            coverable=None if coverable is valid else cover,
            **techniques,
            progress=progress,
            is_cancelled=is_cancelled,
            initial=initial,
        )

    label, planes, stats = find_patches(z, valid, planning, cuts=cuts, is_cancelled=is_cancelled)
    report(10)
    hull_cols, hull_rows = hull_cells(coverable)
    outlines = patch_outlines(label, hull_cols, hull_rows)
    if measured and len(planes):
        # Per region, by measured size: a patch is kept where its corners are fewer than the
        # vertices the refinement alone puts on its cells.
        inside = _refined_vertices_on(label, len(planes), refine, is_cancelled)
        corners = np.bincount(np.repeat(outlines.loop_patch, outlines.loop_lengths), minlength=len(planes))
        stats["patches_refined_instead"] = int(np.count_nonzero(corners > inside))
        label, planes, outlines = _kept(label, planes, outlines, corners <= inside)
    stats["kept_patches"] = len(planes)
    stats["patch_cells"] = int(np.count_nonzero(label >= 0))
    report(35)
    initial, initial_patch = initial_tin(label, planes, outlines, hull_cols, hull_rows, z_filled)
    stats["patch_corners"] = int(np.count_nonzero(initial.fixed))
    refinement = refine(initial=initial, progress=report.stage(35, 80), budget=max_vertices)
    triangles = refinement.triangles
    origin_patch = _patch_of_triangles(triangles, initial.triangulation, initial_patch)
    stats["refined_vertices"] = len(np.unique(triangles))
    cols, rows, vertex_z = refinement.cols, refinement.rows, refinement.vertex_z
    removed = np.zeros(len(cols), dtype=bool)
    if merge_corners:
        removed, triangles, origin = collapse_edges(
            cols, rows, vertex_z, triangles, z, valid, coverable, planning, is_cancelled=is_cancelled
        )
        origin_patch = origin_patch[origin]
    report(90)
    # Collapsed vertices go; so do vertices of no triangle on nodata cells.  Valid cells that no
    # triangle can reach (holes mode) stay as vertices, as the refinement leaves them.
    used = np.zeros(len(cols), dtype=bool)
    used[triangles.ravel()] = True
    keep = ~removed & (used | valid[rows, cols])
    index = np.cumsum(keep) - 1
    triangles = index[triangles]
    cols, rows, vertex_z = cols[keep], rows[keep], vertex_z[keep]
    triangle_patch = _coplanar(origin_patch, triangles, cols, rows, vertex_z, planes, planning)
    stats["vertices"] = len(cols)
    mesh = Refinement(cols, rows, triangles, vertex_z, refinement.converged)
    chosen = "auto" if measured else "partition"
    tin = checked_tin(grid, mesh, tolerance, coverable, chosen, nodata_mode, geographic, is_cancelled)
    report(100)
    fields = {name: getattr(tin, name) for name in Tin.__dataclass_fields__}
    return PatchTin(**fields, triangle_patch=triangle_patch, n_patches=len(planes), stats=stats)


def planning_tolerance(z, valid, tolerance):
    """ε less the rounding of planes through samples and of the evaluator's interpolation, so that
    what is planned within it measures within ε (the margin of :func:`..tin.refine.greedy_refinement`
    and a millionth of ε more)."""
    largest = float(np.abs(z[valid]).max(initial=0.0))
    return tolerance - (1e-6 * tolerance + 256 * np.finfo(np.float64).eps * max(largest, 1.0))


def find_patches(z, valid, tolerance, cuts=True, min_cells=MIN_PATCH_CELLS, is_cancelled=None):
    """The planar patches of a DEM worth outlining.

    Returns
    -------
    label : ndarray of int64, shape (rows, cols)
        The patch of each cell it keeps, -1 elsewhere (cells of small patches, and cells of kept
        patches that no unit square of the patch touches).
    planes : ndarray, shape (k, 3)
        ``z = a col + b row + c`` of each kept patch.
    stats : dict
    """
    breaks = break_cells(z, valid, tolerance)
    directions = cut_directions(z, valid, tolerance, breaks) if cuts else None
    where = valid & _promising(z, valid, tolerance)
    pieces = partition_grid(z, where, tolerance, directions=directions, breaks=breaks, is_cancelled=is_cancelled)
    patches = merge_pieces(pieces, z, tolerance, is_cancelled)
    patches = grow(patches, z, tolerance)
    large = patches.n_cells >= min_cells
    renumber = np.where(large, np.cumsum(large) - 1, -1)
    label = np.full(z.shape, -1, dtype=np.int64)
    inside = patches.label >= 0
    label[inside] = renumber[patches.label[inside]]
    # Only cells at the corners of a patch's unit squares can be outlined.
    squares = solid_squares(label)
    solid = np.zeros(label.shape, dtype=bool)
    for dr in (0, 1):
        for dc in (0, 1):
            solid[dr : label.shape[0] - 1 + dr, dc : label.shape[1] - 1 + dc] |= squares >= 0
    label[~solid] = -1
    stats = {
        "pieces": len(pieces.planes),
        "patches": len(patches.planes),
        "large_patches": int(large.sum()),
        "cut_directions": 0 if directions is None else len(directions),
        "plane_fits": pieces.counts.as_dict(),
    }
    return label, patches.planes[large], stats


def _promising(z, valid, tolerance):
    """The cells the partition is run on: those within ``TILE_MARGIN`` cells of a bend, a cell
    where no line fits three consecutive cells of a row or column within ``tolerance / 4`` (the
    break cells of :func:`.lines.break_cells` at a quarter of the tolerance).  Away from bends
    the DEM is smooth at the scale of ε, the refinement's triangles are large there, and patches
    would not need fewer vertices."""
    bends = break_cells(z, valid, tolerance / 4)
    if not bends.any():
        return bends
    return ndimage.maximum_filter(bends, size=2 * TILE_MARGIN + 1)


def _refined_vertices_on(label, n, refine, is_cancelled):
    """How many vertices the refinement alone puts on the cells of each of ``n`` patches.

    The refinement runs on windows: each tile of ``MEASURE_TILE`` cells that holds patch cells,
    with a margin of ``MEASURE_MARGIN`` cells; vertices count in the tile proper."""
    inside = np.zeros(n, dtype=np.int64)
    rows, cols = label.shape
    for top in range(0, rows, MEASURE_TILE):
        for left in range(0, cols, MEASURE_TILE):
            tile = label[top : top + MEASURE_TILE, left : left + MEASURE_TILE]
            if not (tile >= 0).any():
                continue
            check_cancelled(is_cancelled)
            r0, c0 = max(top - MEASURE_MARGIN, 0), max(left - MEASURE_MARGIN, 0)
            window = (slice(r0, top + MEASURE_TILE + MEASURE_MARGIN), slice(c0, left + MEASURE_TILE + MEASURE_MARGIN))
            try:
                measure = refine(window)
            except ValueError:  # a window whose valid cells lie in one line: nothing to measure
                continue
            r, c = measure.rows + r0, measure.cols + c0
            own = (r >= top) & (r < top + MEASURE_TILE) & (c >= left) & (c < left + MEASURE_TILE)
            patch = label[r[own], c[own]]
            inside += np.bincount(patch[patch >= 0], minlength=n)
    return inside


def patch_outlines(label, hull_cols, hull_rows):
    """The simplified outlines of every patch of ``label``, with the corners of the coverable
    cells' convex hull (``hull_cols, hull_rows``) kept as corners."""
    pinned = np.zeros(label.shape, dtype=bool)
    pinned[hull_rows, hull_cols] = True
    return simplify_loops(trace_loops(solid_squares(label)), label, pinned)


def _kept(label, planes, outlines, keep):
    """``label``, ``planes`` and ``outlines`` of the patches ``keep`` only, renumbered."""
    renumber = np.where(keep, np.cumsum(keep) - 1, -1)
    label = np.where(label >= 0, renumber[np.maximum(label, 0)], -1)
    loops = np.flatnonzero(keep[outlines.loop_patch])
    lengths = outlines.loop_lengths[loops]
    corners = np.repeat(outlines.loop_starts[loops] - (np.cumsum(lengths) - lengths), lengths) + np.arange(
        lengths.sum()
    )
    kept = Outlines(
        outlines.cols[corners],
        outlines.rows[corners],
        np.cumsum(lengths) - lengths,
        renumber[outlines.loop_patch[loops]],
    )
    return label, planes[keep], kept


def initial_tin(label, planes, outlines, hull_cols, hull_rows, z):
    """The constrained triangulation of the patches' outlines and the hull of the coverable cells,
    ready for the refinement: an :class:`..tin.refine.InitialTin` and the patch of each of its
    triangles (-1 outside patches)."""
    ncols = label.shape[1]
    corner_keys = outlines.rows * ncols + outlines.cols
    keys = np.unique(np.concatenate([corner_keys, hull_rows * ncols + hull_cols]))
    cols, rows = keys % ncols, keys // ncols
    corner = np.searchsorted(keys, corner_keys)
    edges = outlines.edges()
    constraints = np.column_stack([corner[edges[:, 0]], corner[edges[:, 1]]])
    triangulation = ConstrainedTriangulation.of(cols, rows, constraints)
    edge_patch = np.repeat(outlines.loop_patch, outlines.loop_lengths)
    patch = regions(triangulation.vertices, triangulation.neighbours, constraints, edge_patch, len(keys))
    vertex_patch = label[rows, cols]
    vertex_z = z[rows, cols].astype(np.float64)
    on_patch = vertex_patch >= 0
    plane = planes[vertex_patch[on_patch]]
    vertex_z[on_patch] = plane[:, 0] * cols[on_patch] + plane[:, 1] * rows[on_patch] + plane[:, 2]
    initial = InitialTin(triangulation, vertex_z, fixed=on_patch, taken=(label >= 0).ravel())
    return initial, patch


def _patch_of_triangles(triangles, triangulation, initial_patch):
    """The initial patch of each refined triangle (-1 for none): patch triangles are never split,
    so a triangle is a patch's when the same three vertices made one of its triangles initially."""
    inside = np.flatnonzero(initial_patch >= 0)
    out = np.full(len(triangles), -1, dtype=np.int64)
    if inside.size == 0:
        return out
    start = triangulation.vertices[inside]
    n = int(start.max()) + 1  # patch triangles use initial vertices only

    def key(t):
        t = np.sort(t, axis=1)
        return (t[:, 0] * n + t[:, 1]) * n + t[:, 2]

    known = key(start)
    order = np.argsort(known)
    known, patch = known[order], initial_patch[inside][order]
    candidates = np.flatnonzero(triangles.max(axis=1) < n)
    query = key(triangles[candidates])
    where = np.minimum(np.searchsorted(known, query), len(known) - 1)
    found = known[where] == query
    out[candidates[found]] = patch[where[found]]
    return out


def _coplanar(patch, triangles, cols, rows, vertex_z, planes, tolerance):
    """``patch`` where all three vertices of the triangle lie on the patch's plane, else -1."""
    out = patch.copy()
    inside = np.flatnonzero(patch >= 0)
    p = planes[patch[inside]]
    corners = triangles[inside]
    on_plane = p[:, :1] * cols[corners] + p[:, 1:2] * rows[corners] + p[:, 2:]
    scale = 1e-9 * max(1.0, float(np.abs(vertex_z).max(initial=0.0)))
    off = np.abs(on_plane - vertex_z[corners]).max(axis=1) > scale
    out[inside[off]] = -1
    return out


class _Progress:
    """Progress in percent, through stages that each own a share of the range."""

    def __init__(self, callback):
        self.callback = callback

    def __call__(self, percent):
        if self.callback is not None:
            self.callback(percent)

    def stage(self, low, high):
        if self.callback is None:
            return None
        return lambda percent: self.callback(low + (high - low) * percent / 100.0)
