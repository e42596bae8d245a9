"""ε-approximation of a DEM by greedy refinement of a Delaunay triangulation.

The method is the classical greedy insertion (Garland & Heckbert's "Greedy Insertion", the
method behind hmm/pydelatin), run in vectorized rounds: every round, each triangle whose
worst-fit sample is farther than ε from its plane, and farther than those of its neighbours,
receives that sample as a new vertex; the Delaunay triangulation is updated by local flips
(:mod:`.triangulation`) and only the triangles that changed are scanned again.  The result is a
continuous piecewise-linear ε-approximation in the sense of Agarwal & Suri, Section 1, whose
vertices are samples.  It is a heuristic with no size guarantee: the problem is NP-hard
(their Theorem 2.2), and the ``O(K_o log K_o)`` bound of their Theorem 6.3 belongs to the
partition algorithm, not to greedy insertion (their Section 4 explains why greedy covers can
be far from optimal).

Triangles may cover only the cells of a ``coverable`` mask (:mod:`.domain`: the valid cells,
those near them, or every cell, by nodata mode); errors are measured at valid cells only.  A
triangle whose closure contains a centre outside the mask is not part of the TIN: while such a
triangle still contains a coverable cell that is not a vertex, a coverable cell next to the
outside is inserted, so triangles come to hug voids and irregular footprints and cover every
coverable cell.

With ``fit_elevations`` (:mod:`.fit`) vertex elevations are free: before inserting, the
refinement tries to bring a triangle within ε by moving the elevations of its vertices, and it
refines against the fitted surface, not the interpolating one.

Here are the refiner's rounds and bookkeeping; the scan of triangles over cells is
:mod:`.lattice_scan`, the data-dependent flips :mod:`.flips` and the removal of vertices after
the refinement :mod:`.decimation`.
"""

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import binary_dilation
from scipy.spatial import ConvexHull

from ..compiled import twin
from ..errors import InputError, check_cancelled
from . import decimation, flips
from .fit import StarFit, fit_margin
from .lattice_scan import Lattice, TriangleScan, coarse_strides, scan_triangles
from .triangulation import LatticeTriangulation, distinct_slots, with_room

# The elevation fit tries triangles up to this many times ε off (or ε plus one step of a
# quantized DEM's elevations, if more), in this many sweeps a round.
FIT_REACH = 1.5
# With ``fit_large_triangles``, a large triangle whose sparse samples are within this many times
# ε (or ε plus one step) is scanned in full and offered to the fit; less than FIT_REACH, because
# the fit rarely saves the farther ones and their full scans cost the most (docs/benchmarks.md).
LARGE_FIT_REACH = 1.25
QUANTUM_SAMPLE = 65_536  # cells sampled to find the step of a quantized DEM
FIT_SWEEPS = 2


_compiled = twin(__package__, "compiled_refine")


@dataclass(frozen=True)
class Refinement:
    """Result of :func:`greedy_refinement`, in grid index space.

    Attributes
    ----------
    cols, rows : ndarray of int64, shape (n,)
        Vertex cells.
    triangles : ndarray of int64, shape (m, 3)
        Vertex ids of the triangles that cover coverable cell centres only, counter-clockwise in
        ``(col, row)`` axes.
    vertex_z : ndarray of float64, shape (n,)
        Vertex elevations: the (filled) elevation of the vertex's cell, or the fitted one.
    converged : bool
        True when every triangle is within the tolerance; False when ``max_vertices`` stopped
        the refinement first, or when a triangle is farther than ε only at cells that may not be
        inserted (taken cells of an :class:`InitialTin`, or vertices whose fitted elevations
        moved).
    """

    cols: np.ndarray
    rows: np.ndarray
    triangles: np.ndarray
    vertex_z: np.ndarray
    converged: bool


def _first_corners(triangulation, triangles):
    """The corners of ``triangles`` (slots) in the order they first appear, each with the
    triangle it first appears in."""
    compiled = _compiled()
    if compiled is not None:
        return compiled.first_corners(triangulation.vertices, triangles, len(triangulation.cols))
    vertex, first = np.unique(triangulation.vertices[triangles].ravel(), return_index=True)
    order = np.argsort(first, kind="stable")
    return vertex[order], np.repeat(triangles, 3)[first[order]]


def _elevation_step(z):
    """The smallest difference between distinct elevations among evenly spaced cells of ``z``:
    the DEM's quantization step (1 for integer DEMs), or about 0 for a continuous one."""
    sample = np.unique(z.ravel()[:: max(1, z.size // QUANTUM_SAMPLE)])
    steps = np.diff(sample[np.isfinite(sample)])
    return float(steps.min()) if steps.size else 0.0


def _grown(values, size, fill=0):
    """``values`` with room for at least ``size`` entries, the new ones ``fill``.  Arrays grow by a
    quarter, not by doubling, which at the peak could leave half of every per-slot array unused."""
    if size <= len(values):
        return values
    return with_room(values, max(size, len(values) + len(values) // 4), fill)


def hull_cells(valid):
    """Cells ``(cols, rows)`` of the mask ``valid`` at the corners of the convex hull of its cell
    centres, counter-clockwise.

    Raises InputError when the cells are collinear, so no triangle can be formed.
    """
    rows = np.flatnonzero(valid.any(axis=1))
    left = np.argmax(valid[rows], axis=1)
    right = valid.shape[1] - 1 - np.argmax(valid[rows, ::-1], axis=1)
    row = np.concatenate([rows, rows])
    col = np.concatenate([left, right])
    # The leftmost and rightmost valid cell of each row span the same hull as all valid cells.
    # They are collinear exactly when all lie on the line through the first and the one
    # farthest from it; checked in integers.
    d_row, d_col = row - row[0], col - col[0]
    far = np.argmax(np.abs(d_row) + np.abs(d_col))
    cross = d_col[far] * d_row - d_row[far] * d_col
    if not np.any(cross):
        raise InputError(
            "the valid cells are collinear (a single row, column or cell): a TIN needs at least "
            "three valid cells that are not in one line"
        )
    hull = ConvexHull(np.column_stack([col, row]).astype(np.float64))
    # Qhull lists the vertices of a 2-D hull counter-clockwise.
    return col[hull.vertices], row[hull.vertices]


def greedy_refinement(
    z,
    valid,
    tolerance,
    max_vertices=0,
    coverable=None,
    fit_elevations=False,
    flip_edges=False,
    decimate=False,
    fit_large_triangles=False,
    progress=None,
    is_cancelled=None,
    initial=None,
):
    """Greedy ε-approximation of a grid of samples by a TIN whose vertices are cell centres.

    Parameters
    ----------
    z : ndarray of float64, shape (rows, cols)
        Elevations; at coverable nodata cells, the elevation a vertex there starts with (see
        :func:`.domain.filled_elevations`); ignored elsewhere.
    valid : ndarray of bool, shape (rows, cols)
        Cells that hold data: the samples whose error is measured.
    tolerance : float
        ε, in the units of ``z``: refinement stops once every valid cell centre is within
        ``tolerance`` of the TIN (a small margin absorbs floating-point rounding).
    max_vertices : int
        Vertex budget; 0 means none.  When the budget is reached first the result has
        ``converged=False``.
    coverable : ndarray of bool, shape (rows, cols), optional
        Cells whose centres triangles may cover (:func:`.domain.coverable_cells`); ``valid``
        when not given.
    fit_elevations : bool
        Free vertex elevations: a triangle farther than ε is first offered to the Chebyshev star
        fit of :mod:`.fit`, and only split when the fit cannot bring it within ε.  False keeps
        every vertex at its cell's elevation (plain greedy insertion).
    flip_edges : bool
        Data-dependent flips: a triangle farther than ε may be brought within it by flipping an
        edge, before it is split (:func:`.flips.flip_edges`).  False keeps the triangulation
        Delaunay.
    decimate : bool
        After the refinement, remove the vertices whose removal keeps ε
        (:func:`.decimation.decimate`).
    fit_large_triangles : bool
        With ``fit_elevations``: a large triangle whose sparse samples are beyond ε but within
        the fit's reach is scanned in full and offered to the fit instead of being split on the
        sparse evidence.  On large triangles (big DEMs, large ε) this saves vertices for time
        (the benchmarks give both).
    progress : callable(float), optional
        Receives the percentage of valid cells already in accepted triangles.
    is_cancelled : callable() -> bool, optional
        Polled between batches; True raises :class:`~.errors.Cancelled`.
    initial : InitialTin, optional
        A triangulation to refine instead of the convex hull of the coverable cells.

    Returns
    -------
    Refinement

    Notes
    -----
    The first triangulation is the convex hull of the coverable cells.  Each round inserts its
    batch with local Delaunay flips and rescans only the triangles that changed, so late rounds
    scan few cells.  Large triangles are first scanned on a sparse lattice (about
    :data:`.lattice_scan.COARSE_SAMPLES` cells): a sparse sample beyond ε proves the split is
    needed, and only triangles that pass the sparse test are scanned in full, so every accepted
    triangle has been checked at every cell; a DEM cell is scanned a few times over at moderate ε,
    more where most cells become vertices (the benchmarks count the scans).  Memory is the grid
    (the sparse lattices are views of it), one byte per cell of flags, the per-slot arrays of the
    triangulation and the scans, and :data:`.lattice_scan.MAX_CELLS_PER_CHUNK` cells of scan
    buffers.
    """
    z = np.asarray(z, dtype=np.float64)
    valid = np.asarray(valid, dtype=bool)
    coverable = valid if coverable is None else np.asarray(coverable, dtype=bool)
    lowest = float(np.min(z, where=valid, initial=np.inf))
    highest = float(np.max(z, where=valid, initial=-np.inf))
    largest = max(abs(lowest), abs(highest))
    # Rounding of the plane through three samples is a few ulps of the largest elevation.
    margin = 1e-9 * tolerance + 64 * np.finfo(np.float64).eps * largest
    threshold = tolerance - margin
    if threshold <= 0:
        raise InputError(
            f"the tolerance {tolerance:g} is below the floating-point resolution of elevations "
            f"near {largest:g}; use a larger tolerance"
        )

    if initial is None:
        hull_cols, hull_rows = hull_cells(coverable)
        if 0 < max_vertices < len(hull_cols):
            raise InputError(
                f"the vertex budget {max_vertices} is below the {len(hull_cols)} corners of the valid "
                "area's convex hull, which every TIN of it needs; raise the budget or set it to 0"
            )
        triangulation = LatticeTriangulation(hull_cols, hull_rows)
    else:
        triangulation = initial.triangulation
    state = Refiner(z, valid, coverable, threshold, triangulation, is_cancelled)
    if fit_elevations and fit_large_triangles:
        state.split_proof = state.within(LARGE_FIT_REACH)
    if initial is not None:
        state.seed(initial)
    fitter = StarFit(state.lattice(1), threshold, fit_margin(tolerance, largest)) if fit_elevations else None
    n_valid_total = max(int(np.count_nonzero(valid)), 1)
    changed = np.arange(len(state.triangulation.vertices))
    while True:
        check_cancelled(is_cancelled)
        state.refit(changed)
        if fitter is not None:
            state.fit_elevations(fitter)
        if flip_edges:
            flips.flip_edges(state)
        if progress is not None:
            progress(state.progress(n_valid_total))
        slots, cells = state.insertions()
        if cells.size == 0 and state.cover_orphans():
            changed = np.zeros(0, dtype=np.int64)
            continue
        if cells.size == 0:
            slots, cells = state.orphan_insertions()
        if cells.size == 0:
            converged = not state.too_far(state.open).any()
            break
        if max_vertices:
            room = max_vertices - len(state.triangulation.cols)
            if room <= 0:
                converged = False
                break
            slots, cells = slots[:room], cells[:room]
        _, changed = state.triangulation.insert(slots, cells % state.ncols, cells // state.ncols)
    if decimate and converged:
        decimation.decimate(state)
    tri = state.triangulation
    triangles = state.accepted()
    # Removed vertices go; the others keep their order (isolated valid vertices included).
    keep = ~state.removed[: len(tri.cols)]
    if not keep.all():
        triangles = (np.cumsum(keep) - 1)[triangles]
    return Refinement(
        cols=tri.cols[keep],
        rows=tri.rows[keep],
        triangles=triangles,
        vertex_z=state.vertex_z[keep].copy(),
        converged=converged,
    )


@dataclass(frozen=True)
class InitialTin:
    """A triangulation for :func:`greedy_refinement` to start from, with its vertices' elevations.

    Attributes
    ----------
    triangulation : LatticeTriangulation
        Covering the convex hull of the coverable cells (it is refined in place).
    vertex_z : ndarray of float64, shape (n,)
        Elevations of its vertices.
    fixed : ndarray of bool, shape (n,)
        Vertices whose elevation the fit never moves.
    taken : ndarray of bool, shape (rows * cols,)
        Cells never inserted as vertices, as if they were vertices already.  Their errors are
        measured: a triangle whose worst cell is taken inserts its worst other cell beyond ε, and
        one farther than ε at taken cells only stays so (the refinement ends unconverged).
    """

    triangulation: LatticeTriangulation
    vertex_z: np.ndarray
    fixed: np.ndarray
    taken: np.ndarray


class Refiner:
    """The state of a greedy refinement: the triangulation, the vertex elevations, the cached
    scan of each triangle, and the triangles still open (farther than ε, or over a void with a
    cell left to insert).  Every step works on the open triangles and on what it changes, never
    on the whole triangulation; per-slot arrays grow by a quarter."""

    def __init__(self, z, valid, coverable, threshold, triangulation, is_cancelled):
        # C order, so that the lattices are views of these arrays (a copy only of other layouts).
        z, valid, coverable = (np.ascontiguousarray(grid) for grid in (z, valid, coverable))
        self.z, self.ncols, self.threshold = z, z.shape[1], threshold
        self._step = _elevation_step(z)
        self.reach = self.within(FIT_REACH)
        # A sparse sample farther than this proves that a triangle must be split.
        self.split_proof = threshold
        self.triangulation = triangulation
        self.is_cancelled = is_cancelled
        self.is_vertex = np.zeros(z.size, dtype=bool)
        self._vertex_z = np.zeros(0)  # elevations of the vertices, extended by refit
        self._n_vertices = 0
        # The masks, None where they hold every cell (so the scans skip their lookups).
        self.valid = None if valid.all() else valid
        self.coverable = None if coverable.all() else coverable
        # Valid cells with a nodata neighbour, once for every lattice.
        self._coast = None if self.valid is None else valid & binary_dilation(~valid, structure=np.ones((3, 3), bool))
        # Outline mode: triangles may cover some nodata cells and must hold every valid one.
        self._covers_valid = self.valid is not None and self.coverable is not None and bool((coverable & ~valid).any())
        self.near_orphans = None  # coverable cells next to valid vertices in no accepted triangle
        self._lattices = {}
        self.fit = TriangleScan.empty(0)  # distance to the plane, for every triangle
        self.void_fit = TriangleScan.empty(0)  # preferred insertion, for triangles over voids
        self.exact = np.zeros(0, dtype=bool)  # False where ``fit`` comes from a sparse scan
        self.unfit = np.zeros(0, dtype=bool)  # vertices whose star the fit could not improve
        self.fixed = np.zeros(0, dtype=bool)  # vertices the fit never moves
        self.unflippable = np.zeros(0, dtype=bool)  # triangles none of whose edges flipped within ε
        self.open = np.zeros(0, dtype=np.int64)  # sorted slots of the open triangles
        self.removed = np.zeros(0, dtype=bool)  # vertices removed by decimation

    def within(self, factor):
        """The distance ``factor`` times the threshold, or the threshold plus one step of a
        quantized DEM's elevations if more: on integer DEMs at ε below a unit every open
        triangle is a unit off."""
        return max(factor * self.threshold, self.threshold + self._step)

    @property
    def vertex_z(self):
        return self._vertex_z[: self._n_vertices]

    def seed(self, initial):
        """Start from :class:`InitialTin` ``initial``: its vertices and elevations, its fixed
        vertices and its taken cells."""
        tri = self.triangulation
        self._vertex_z = np.array(initial.vertex_z, dtype=np.float64)
        self._n_vertices = len(self._vertex_z)
        self.is_vertex[tri.rows * self.ncols + tri.cols] = True
        self.is_vertex |= initial.taken
        self.fixed = np.asarray(initial.fixed, dtype=bool)
        self.unfit = _grown(self.unfit, len(self.fixed))
        self.removed = _grown(self.removed, len(self.fixed))

    def lattice(self, stride):
        """The :class:`Lattice` of ``stride``, made on first use."""
        if stride not in self._lattices:
            self._lattices[stride] = Lattice.of(self.z, self.valid, self.coverable, self._coast, stride)
        return self._lattices[stride]

    def too_far(self, triangles):
        """Which ``triangles`` are free of uncoverable cells and farther than ε."""
        fit = self.fit
        too_far = fit.n_coverable.take(triangles) == fit.n_cells.take(triangles)
        too_far &= fit.key.take(triangles) > self.threshold
        return too_far

    def over_void(self, triangles):
        """Which ``triangles`` hold an uncoverable cell and a coverable one that is not a vertex."""
        fit = self.fit
        return (fit.n_coverable.take(triangles) < fit.n_cells.take(triangles)) & (
            self.void_fit.key.take(triangles) >= 0
        )

    def _scan(self, triangles, stride=1, toward_voids=False):
        """Scan ``triangles`` on the lattice of ``stride``; with ``toward_voids``, for the
        preferred insertion over a void: the deepest valid non-vertex cell next to nodata, else
        the deepest valid non-vertex cell (with ``toward_voids="orphans"``, the deepest cell of
        :attr:`near_orphans` that is not a vertex)."""
        return self.scan_corners(self.triangulation.vertices[triangles], stride, toward_voids)

    def scan_corners(self, corners, stride=1, toward_voids=False):
        """:meth:`_scan` of triangles given by their corners (vertex ids, m x 3)."""
        lattice = self.lattice(stride)
        preference = None
        if toward_voids == "orphans":
            preference = (lattice.subsample(self.near_orphans), self.is_vertex, None)
        elif toward_voids:
            # Depths are at most 1/3: the bonus puts every cell next to nodata first.
            preference = (lattice.valid, self.is_vertex, lattice.coast)
        tri = self.triangulation
        return scan_triangles(lattice, tri.cols, tri.rows, self.vertex_z, corners, preference, self.is_cancelled)

    def scan_sparse_first(self, triangles, proves, toward_voids=False):
        """Scan ``triangles`` (slots, or corners m x 3), large ones first on sparse lattices,
        keeping the sparse result where ``proves(fit)`` says it settles the triangle.  Returns
        the fit and which entries come from full scans."""
        tri = self.triangulation
        corners = triangles if triangles.ndim == 2 else tri.vertices.take(triangles, axis=0)
        exact = np.ones(len(corners), dtype=bool)
        stride = coarse_strides(tri.cols, tri.rows, corners)
        sparse = stride > 1
        if not sparse.any():  # small triangles only, as in most late rounds
            return self.scan_corners(corners, 1, toward_voids), exact
        fit = TriangleScan.empty(len(corners))
        for step in np.unique(stride[sparse]):
            large = np.flatnonzero(stride == step)
            coarse = self.scan_corners(corners[large], int(step), toward_voids)
            proven = proves(coarse)
            fit.put(large[proven], coarse.take(proven))
            exact[large[proven]] = False
        fine = np.flatnonzero(exact)
        fit.put(fine, self.scan_corners(corners[fine], 1, toward_voids))
        return fit, exact

    def _grow(self):
        """Room in the per-vertex and per-slot arrays for the triangulation as it is now; new
        vertices start at their cells' elevations."""
        tri = self.triangulation
        n = len(tri.cols)
        if n > self._n_vertices:
            new_cells = tri.rows[self._n_vertices :] * self.ncols + tri.cols[self._n_vertices :]
            self.is_vertex[new_cells] = True
            self._vertex_z = _grown(self._vertex_z, n)
            self._vertex_z[self._n_vertices : n] = self.z.ravel()[new_cells]
            self._n_vertices = n
            self.unfit = _grown(self.unfit, n)
            self.removed = _grown(self.removed, n)
        m = len(tri.vertices)
        self.unflippable = _grown(self.unflippable, m)
        if m > len(self.fit.key):
            self.fit, self.void_fit = (
                TriangleScan(
                    _grown(fit.key, m, -1.0), _grown(fit.cell, m), _grown(fit.n_coverable, m), _grown(fit.n_cells, m)
                )
                for fit in (self.fit, self.void_fit)
            )
        self.exact = _grown(self.exact, m)

    def touched(self, changed):
        """Bookkeeping after the triangles in slots ``changed`` changed (their scans already
        stored): their vertices may fit again, they and their neighbours may flip again, and
        the open list is brought up to date.  Every change to a slot's scan comes through here,
        so the open slots not in ``changed`` stay open."""
        tri = self.triangulation
        compiled = _compiled()
        if compiled is not None:
            compiled.mark_touched(changed, tri.vertices, tri.neighbours, self.unfit, self.unflippable)
            self.unfit[: len(self.fixed)] |= self.fixed
            self.open = compiled.still_open(
                self.open,
                changed,
                self.fit.key,
                self.fit.n_coverable,
                self.fit.n_cells,
                self.void_fit.key,
                self.threshold,
            )
            return
        self.unfit[tri.vertices.take(changed, axis=0).ravel()] = False
        self.unfit[: len(self.fixed)] |= self.fixed
        # A flip depends on the triangle and the one across: a change to either may allow it.
        self.unflippable[changed] = False
        across = tri.neighbours.take(changed, axis=0).ravel()
        self.unflippable[across[across >= 0]] = False
        # Only the changed slots are tested again: a slot's scan changes only with it.  The open
        # and the changed slots, two sorted runs, merge in a stable sort in linear time; a slot in
        # both is kept by the verdict on its changed entry, which comes last.
        changed = distinct_slots(changed, len(self.fit.key))
        merged = np.concatenate([self.open, changed])
        order = merged.argsort(kind="stable")
        slots = merged.take(order)
        last = np.ones(len(slots), dtype=bool)
        np.not_equal(slots[1:], slots[:-1], out=last[:-1])
        verdict = np.ones(len(merged), dtype=bool)
        verdict[len(self.open) :] = self.too_far(changed) | self.over_void(changed)
        self.open = slots[last & verdict.take(order)]

    def refit(self, changed, rescored=None):
        """Scan the triangles in slots ``changed`` again, and refresh their void preferences; then
        :meth:`touched` of them and of the slots ``rescored`` (scans stored by the caller), at
        once."""
        self._grow()
        # A sparse sample farther than ``split_proof``, or outside the coverable cells, already
        # proves that a triangle must be split, at a fraction of the cost of a full scan.
        fit, exact = self.scan_sparse_first(changed, lambda f: (f.n_coverable < f.n_cells) | (f.key > self.split_proof))
        self.fit.put(changed, fit)
        self.exact[changed] = exact
        # Over a void the preferred insertion is a coverable non-vertex cell next to the outside.
        # (A cached choice becomes a vertex only by an insertion that splits its triangle.)
        self.void_fit.key[changed] = -1.0
        over = changed[fit.n_coverable < fit.n_cells]
        if over.size:
            void_fit, _ = self.scan_sparse_first(over, lambda f: f.key >= 0, toward_voids=True)
            self.void_fit.put(over, void_fit)
        self.touched(changed if rescored is None else np.concatenate([changed, rescored]))

    def near(self):
        """Open triangles within reach of the repairs: farther than ε but at most ``reach``,
        and scanned in full (triangles far off, or only scanned sparsely, are split
        whatever their vertices or edges do), most urgent first."""
        fit = self.fit
        compiled = _compiled()
        if compiled is not None:
            near = compiled.near(
                self.open, fit.key, fit.n_coverable, fit.n_cells, self.exact, self.threshold, self.reach
            )
        else:
            near = self.open[self.too_far(self.open)]
            near = near[self.exact[near] & (fit.key[near] <= self.reach)]
        return near[np.argsort(-fit.key[near], kind="stable")]

    def fit_elevations(self, fitter):
        """Move vertex elevations to bring triangles within ε, in sweeps of independent stars
        (see :class:`.fit.StarFit`); the fit scores the constrained star triangles itself, the
        other triangles whose planes moved are scanned again."""
        tri = self.triangulation
        for _ in range(FIT_SWEEPS):
            vertex, start = _first_corners(tri, self.near())
            fresh = ~self.unfit[vertex]
            if not fresh.any():
                return
            moves = fitter.fit(tri, self.vertex_z, vertex[fresh], start[fresh], self.fit, self.exact, self.reach)
            self.unfit[moves.tried] = True
            if moves.moved.size == 0:
                return
            self._vertex_z[moves.moved] = moves.new_z
            self.fit.key[moves.rescored] = moves.key
            self.fit.cell[moves.rescored] = moves.cell
            if moves.stale.size:
                self.refit(moves.stale, moves.rescored)
            else:
                self.touched(moves.rescored)

    def insertions(self):
        """The cells to insert this round and their triangles, most urgent first."""
        # Insert only where a triangle is worse than its neighbours: the same feature often spoils
        # adjacent triangles, and one vertex resolves it, as in one-at-a-time greedy insertion
        # (splitting every triangle far above ε at once costs vertices on sharp DSM edges, and
        # measured no time on a 4097 x 4097 terrain).
        tri = self.triangulation
        open_ = self.open
        too_far = self.too_far(open_)
        far = open_[too_far]
        key, cell, blocked = self._insertable_worst(far)
        compiled = _compiled()
        if compiled is not None:
            fit, void_fit = self.fit, self.void_fit
            return compiled.insertions(
                open_,
                too_far,
                key,
                cell,
                blocked,
                tri.neighbours,
                fit.key,
                fit.n_coverable,
                fit.n_cells,
                void_fit.key,
                void_fit.cell,
                self.threshold,
            )
        around = tri.neighbours.take(far, axis=0)
        inner = around >= 0
        across_edge = np.maximum(around, 0)  # gathers at the whole (far, 3) shape: no masked copies
        score = np.where(inner & self.too_far(across_edge), self.fit.key.take(across_edge), -1.0)
        if blocked.size:
            # A neighbour whose worst cell is taken competes with its worst insertable one.
            at = np.minimum(np.searchsorted(blocked, around), blocked.size - 1)
            across = inner & (blocked[at] == around)
            score[across] = key[np.searchsorted(far, around[across])]
        # (Triangles farther than ε at taken cells only have key -1: nothing to insert.)
        chosen = (key >= score.max(axis=1, initial=-1.0)) & (key > self.threshold)
        worst = far[chosen]
        void = open_[~too_far]
        # Voids first (they decide the domain), then the worst fits.
        slots = np.concatenate([void, worst])
        cells = np.concatenate([self.void_fit.cell[void], cell[chosen]])
        first_void = self.fit.key[open_].max(initial=0.0) + 2.0
        priority = np.concatenate([self.void_fit.key[void] + first_void, key[chosen]])
        order = np.argsort(-priority, kind="stable")
        slots, cells = slots[order], cells[order]
        # A cell on an edge can be the worst of both triangles: insert it once.
        _, first = np.unique(cells, return_index=True)
        first.sort()
        return slots[first], cells[first]

    def _insertable_worst(self, triangles):
        """The largest distance of each of ``triangles`` (too far, sorted slots) at a cell that
        may be inserted, that cell, and the slots among them whose worst cell may not be.

        The scans measure every valid cell, so a triangle's worst cell may be a vertex or a taken
        cell (:attr:`InitialTin.taken`), which is never inserted: such a triangle is scanned
        again over the valid cells that are neither, and its distance is -1 when none of them is
        farther than ε (the refinement cannot bring it within ε and ends unconverged).
        """
        key, cell = self.fit.key[triangles], self.fit.cell[triangles]
        blocked = self.is_vertex[cell]
        if not blocked.any():
            return key, cell, triangles[:0]
        insertable = ~self.is_vertex.reshape(self.z.shape)
        if self.valid is not None:
            insertable &= self.valid
        lattice = Lattice.of(self.z, insertable, self.coverable)
        tri = self.triangulation
        corners = tri.vertices[triangles[blocked]]
        fit = scan_triangles(lattice, tri.cols, tri.rows, self.vertex_z, corners, None, self.is_cancelled)
        key[blocked] = np.where(fit.key > self.threshold, fit.key, -1.0)
        cell[blocked] = fit.cell
        return key, cell, triangles[blocked]

    def cover_orphans(self):
        """Where every valid cell must lie inside a triangle (coverable cells beyond the valid
        ones): reopen the triangles around valid vertices that no triangle free of uncoverable
        cells has as a corner (lone cells, one-cell strips, corners of the carving), each to
        insert its deepest coverable non-vertex cell next to such a vertex (the eight neighbours
        of a valid cell are coverable), so that small triangles come to hold it.  Returns
        whether a triangle was reopened."""
        if not self._covers_valid:
            return False
        tri = self.triangulation
        m = len(tri.vertices)
        accepted = self.fit.n_coverable[:m] == self.fit.n_cells[:m]
        cornered = np.zeros(len(tri.cols), dtype=bool)
        cornered[tri.vertices[accepted].ravel()] = True
        orphan = self.valid.ravel()[tri.rows * self.ncols + tri.cols] & ~cornered
        if not orphan.any():
            self.near_orphans = None
            return False
        rows, cols = self.z.shape
        near = np.zeros(self.z.shape, dtype=bool)
        for d_row in (-1, 0, 1):
            for d_col in (-1, 0, 1):
                r, c = tri.rows[orphan] + d_row, tri.cols[orphan] + d_col
                inside = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
                near[r[inside], c[inside]] = True
        self.near_orphans = (near & self.coverable).ravel()
        around = np.flatnonzero(orphan[tri.vertices].any(axis=1) & ~accepted)
        void_fit = self._scan(around, 1, toward_voids="orphans")
        self.void_fit.put(around, void_fit)
        self.touched(around)
        return bool((void_fit.key >= 0).any())

    def orphan_insertions(self):
        """Where :meth:`cover_orphans` found no cell to insert, the cells next to orphans that lie
        in accepted triangles instead (a sliver through a gap of the outline may hold every
        neighbour of an orphan without having it as a corner): the deepest such non-vertex cell
        of each accepted triangle, and the triangle, to insert as :meth:`insertions` gives them.
        Each round makes a neighbour of an orphan a vertex, until small triangles hold it."""
        if self.near_orphans is None:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        m = len(self.triangulation.vertices)
        accepted = np.flatnonzero(self.fit.n_coverable[:m] == self.fit.n_cells[:m])
        fit = self._scan(accepted, 1, toward_voids="orphans")
        found = fit.key >= 0
        slots, cells = accepted[found], fit.cell[found]
        # A cell on an edge is found in both triangles: insert it once.
        _, first = np.unique(cells, return_index=True)
        first.sort()
        return slots[first], cells[first]

    def progress(self, n_valid):
        """Percentage of the valid cells in triangles that are not open (centres on shared
        edges count twice: an estimate)."""
        return max(0.0, 100.0 * (1.0 - self.fit.n_coverable[self.open].sum() / n_valid))

    def accepted(self):
        """The triangles free of uncoverable cell centres, after scanning any left sparse in full."""
        m = len(self.triangulation.vertices)
        rough = np.flatnonzero(~self.exact[:m])
        self.fit.put(rough, self._scan(rough))
        self.exact[rough] = True
        return self.triangulation.vertices[self.fit.n_coverable[:m] == self.fit.n_cells[:m]]
