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
"""

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import binary_dilation
from scipy.spatial import ConvexHull

from ..batching import batch_bounds
from ..compiled import flags, use_compiled
from ..errors import Cancelled
from .fit import StarFit, fit_margin, independent_stars, stars
from .scan import doubled_areas, planes, row_spans, segment_max, tiny_cells
from .triangulation import LatticeTriangulation, orientation

# Cells scanned per vectorized batch (scan buffers of about 60 bytes per cell), and triangles
# per scan (run buffers of about 500 bytes per triangle).
MAX_CELLS_PER_CHUNK = 1 << 17
MAX_TRIANGLES_PER_SCAN = 1 << 16
# Large triangles are scanned first on a sparse lattice of about this many cells.
COARSE_SAMPLES = 64
MAX_COARSE_STRIDE = 64
# The elevation fit tries triangles up to this many times ε off (or ε plus one step of a
# quantized DEM's elevations, if more), in this many sweeps a round.
FIT_REACH = 1.5
QUANTUM_SAMPLE = 65_536  # cells sampled to find the step of a quantized DEM
FIT_SWEEPS = 2
# Decimation stops after this many rounds, or once a round removes under this share of the vertices.
MAX_DECIMATION_ROUNDS = 20
MIN_DECIMATION_SHARE = 0.002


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
        the refinement first.
    """

    cols: np.ndarray
    rows: np.ndarray
    triangles: np.ndarray
    vertex_z: np.ndarray
    converged: bool


@dataclass
class _Fit:
    """Per-triangle scan results: the largest key, the cell holding it, and counts of the
    coverable cells and of all cells inside."""

    key: np.ndarray
    cell: np.ndarray
    n_coverable: np.ndarray
    n_cells: np.ndarray

    def take(self, index):
        return _Fit(self.key[index], self.cell[index], self.n_coverable[index], self.n_cells[index])

    def grown(self, size):
        """This fit with room for at least ``size`` triangles (doubling); new entries are empty."""
        if size <= len(self.key):
            return self
        grown = _Fit.empty(max(size, 2 * len(self.key)))
        grown.put(slice(0, len(self.key)), self)
        return grown

    def put(self, index, other):
        for name in ("key", "cell", "n_coverable", "n_cells"):
            getattr(self, name)[index] = getattr(other, name)

    @classmethod
    def empty(cls, size):
        """A fit of ``size`` triangles with no cell: key -1, cell 0, no counts."""
        return cls(np.full(size, -1.0), np.zeros(size, np.int64), np.zeros(size, np.int64), np.zeros(size, np.int64))


@dataclass(frozen=True)
class _Lattice:
    """The DEM cells whose row and column are multiples of ``stride``, stored contiguously.

    ``z``, ``valid`` (None when every cell is valid), ``coverable`` (None when every cell is) and
    ``coast`` (valid cells with a nodata neighbour in the DEM; None when every cell is valid)
    are flat, ``ncols`` wide; the DEM is ``grid_ncols`` wide.
    """

    z: np.ndarray
    valid: np.ndarray
    coverable: np.ndarray
    coast: np.ndarray
    ncols: int
    stride: int
    grid_ncols: int

    @classmethod
    def of(cls, z, valid, coverable, coast=None, stride=1):
        sub = (slice(None, None, stride),) * 2
        return cls(
            z=np.ascontiguousarray(z[sub]).ravel(),
            valid=None if valid is None else np.ascontiguousarray(valid[sub]).ravel(),
            coverable=None if coverable is None else np.ascontiguousarray(coverable[sub]).ravel(),
            coast=None if coast is None else np.ascontiguousarray(coast[sub]).ravel(),
            ncols=len(range(0, z.shape[1], stride)),
            stride=stride,
            grid_ncols=z.shape[1],
        )

    def grid_cells(self, cells):
        """Flat DEM ids of flat lattice ids ``cells``."""
        if self.stride == 1:
            return cells
        return (cells // self.ncols) * self.stride * self.grid_ncols + (cells % self.ncols) * self.stride

    def subsample(self, flags):
        """The lattice's share of flat per-cell DEM ``flags``."""
        if self.stride == 1:
            return flags
        return np.ascontiguousarray(flags.reshape(-1, self.grid_ncols)[:: self.stride, :: self.stride]).ravel()


class _Runs:
    """Row runs of lattice cells with the plane of their triangle, ready to score cell by cell.

    Run ``r`` covers the flat lattice cells ``first[r] + k`` for ``k < length[r]``, where the
    plane is ``base[r] + slope[r] * k``; with ``base`` and ``slope`` of shape (runs, 3), the three
    barycentric weights of the triangle instead, whose smallest is the key.
    """

    def __init__(self, first, length, base, slope):
        self.first, self.length, self.base, self.slope = first, length, base, slope

    def keys(self, select, lattice, preference):
        """Keys of the cells of runs ``select`` (a slice or index array), their flat lattice ids,
        the run starts, and which cells are coverable (None when the whole grid is)."""
        length = self.length[select]
        starts = np.cumsum(length) - length
        # Each cell's run, then gathers by it: cheaper than repeating every per-run array.
        run = np.repeat(np.arange(len(length)), length)
        k = np.arange(len(run)) - starts[run]
        first, base, slope = self.first[select], self.base[select], self.slope[select]
        cell = first[run] + k
        if base.ndim == 2:
            key = np.min([base[run, j] + slope[run, j] * k for j in range(3)], axis=0)
        else:
            key = np.abs(base[run] + slope[run] * k - lattice.z[cell])
        key, inside = _usable_keys(key, cell, lattice, preference)
        return key, cell, starts, inside


def _usable_keys(key, cell, lattice, preference):
    """Raw keys of ``cell`` (flat lattice ids) made the keys of :func:`_scan`: the bonus added
    with a preference, -1 where the cell may not be chosen; and which cells are coverable
    (None when the whole grid is)."""
    inside = None if lattice.coverable is None else lattice.coverable[cell]
    if preference is None:
        usable = None if lattice.valid is None else lattice.valid[cell]
    else:
        eligible, taken, bonus = preference
        if bonus is not None:
            key += bonus[cell]
        usable = ~taken[lattice.grid_cells(cell)]
        if eligible is not None:
            usable &= eligible[cell]
    if usable is not None:
        key[~usable] = -1.0
    return key, inside


def _scan(lattice, cols, rows, vertex_z, triangles, preference=None, is_cancelled=None):
    """Scan ``triangles`` over the cells of ``lattice`` and return a :class:`_Fit`.

    The key of a cell is its vertical distance to the triangle's plane, -1 for nodata cells.  With
    ``preference = (eligible, taken, bonus)`` the key is ``depth + bonus`` on eligible cells that
    are not taken and -1 elsewhere, where the depth is the cell's smallest barycentric weight:
    the deepest cell splits the triangle most evenly (measured: 5 % fewer vertices along voids
    than choosing by vertical distance).  ``eligible`` and ``bonus`` (True adds 1) are flat over the lattice
    (None: every cell, no bonus), ``taken`` flat over the DEM.  On a lattice of stride > 1 the key is a lower
    bound of the full scan's, and the counts are of lattice cells.  Cells are returned as flat
    ids of the DEM.
    """
    if len(triangles) == 0:
        return _Fit.empty(0)
    if preference is None and use_compiled():
        from .compiled_scan import scan_distances

        if is_cancelled is not None and is_cancelled():
            raise Cancelled()
        return _Fit(*scan_distances(
            lattice.z, flags(lattice.valid), flags(lattice.coverable), lattice.ncols, lattice.stride,
            lattice.grid_ncols, cols, rows, vertex_z, np.ascontiguousarray(triangles, dtype=np.int64),
        ))
    if lattice.stride == 1:
        tiny = np.abs(doubled_areas(cols, rows, triangles)) <= 2
        if tiny.any():
            fit = _Fit.empty(len(triangles))
            fit.put(tiny, _scan_tiny(lattice, cols, rows, vertex_z, triangles[tiny], preference))
            fit.put(~tiny, _scan(lattice, cols, rows, vertex_z, triangles[~tiny], preference, is_cancelled))
            return fit
    a, b, c = planes(cols, rows, vertex_z[triangles], triangles)
    stride = lattice.stride
    triangle, row, lo, hi = row_spans(cols, rows, triangles, row_step=stride)
    if stride != 1:
        lo, hi = -((-lo) // stride) * stride, hi // stride * stride
        keep = hi >= lo
        triangle, row, lo, hi = triangle[keep], row[keep], lo[keep], hi[keep]
        if len(row) == 0:
            return _Fit.empty(len(triangles))
    if preference is not None:
        # Depth in the triangle: three barycentric weights, each linear along a run.
        hats = [planes(cols, rows, np.tile(np.eye(3)[j], (len(triangles), 1)), triangles) for j in range(3)]
        base = np.column_stack([hb[triangle] * row + hc[triangle] + ha[triangle] * lo for ha, hb, hc in hats])
        slope = np.column_stack([ha[triangle] * stride for ha, _, _ in hats])
    else:
        base, slope = b[triangle] * row + c[triangle] + a[triangle] * lo, a[triangle] * stride
    runs = _Runs(first=(row // stride) * lattice.ncols + lo // stride, length=(hi - lo) // stride + 1, base=base, slope=slope)
    run_key = np.empty(len(row))
    run_coverable = runs.length.copy()
    bounds = batch_bounds(runs.length, MAX_CELLS_PER_CHUNK)
    for start, stop in zip(bounds[:-1], bounds[1:]):
        if is_cancelled is not None and is_cancelled():
            raise Cancelled()
        key, _, starts, inside = runs.keys(slice(start, stop), lattice, preference)
        run_key[start:stop] = np.maximum.reduceat(key, starts)
        if inside is not None:
            run_coverable[start:stop] = np.add.reduceat(inside, starts, dtype=np.int64)
    triangle_starts = np.flatnonzero(np.diff(triangle, prepend=-1))
    key, best_run = segment_max(run_key, triangle_starts)
    # The worst cell of each triangle lies in its best run: score those runs again for the argmax.
    best_key, best_cell, starts, _ = runs.keys(best_run, lattice, preference)
    segment = np.repeat(np.arange(len(best_run)), runs.length[best_run])
    _, where = segment_max(best_key, starts, segment)
    best_cell = lattice.grid_cells(best_cell[where])
    # Subsampling may miss thin triangles altogether: they keep the empty fit.
    fit = _Fit.empty(len(triangles))
    fit.put(
        triangle[triangle_starts],
        _Fit(
            key=key,
            cell=best_cell,
            n_coverable=np.add.reduceat(run_coverable, triangle_starts),
            n_cells=np.add.reduceat(runs.length, triangle_starts),
        ),
    )
    return fit


def _scan_tiny(lattice, cols, rows, vertex_z, triangles, preference):
    """:func:`_scan` of triangles of doubled area 1 or 2 (full resolution), whose cells are their
    corners and perhaps an edge midpoint (:func:`.scan.tiny_cells`)."""
    col, row, count = tiny_cells(cols, rows, triangles)
    cell = row * lattice.ncols + col
    if preference is None:
        a, b, c = planes(cols, rows, vertex_z[triangles], triangles)
        key = np.abs(a[:, None] * col + b[:, None] * row + c[:, None] - lattice.z[cell])
    else:
        hats = [planes(cols, rows, np.tile(np.eye(3)[j], (len(triangles), 1)), triangles) for j in range(3)]
        key = np.min([ha[:, None] * col + hb[:, None] * row + hc[:, None] for ha, hb, hc in hats], axis=0)
    key, inside = _usable_keys(key.ravel(), cell.ravel(), lattice, preference)
    key = key.reshape(cell.shape)
    # The fourth point repeats the first corner where there is no midpoint: maxima are unchanged.
    best = np.argmax(key, axis=1)
    at = np.arange(len(triangles))
    n_coverable = count if inside is None else (inside.reshape(cell.shape) & (np.arange(4) < count[:, None])).sum(axis=1)
    return _Fit(key=key[at, best], cell=cell[at, best], n_coverable=n_coverable, n_cells=count)


def _first_corners(triangulation, triangles):
    """The corners of ``triangles`` (slots) in the order they first appear, each with the
    triangle it first appears in."""
    if use_compiled():
        from .compiled_refine import first_corners

        return first_corners(triangulation.vertices, triangles, len(triangulation.cols))
    vertex, first = np.unique(triangulation.vertices[triangles].ravel(), return_index=True)
    order = np.argsort(first, kind="stable")
    return vertex[order], np.repeat(triangles, 3)[first[order]]


def _coarse_strides(doubled_area):
    """Sampling stride for a first, sparse scan of triangles: a power of two that leaves about
    COARSE_SAMPLES cells, or 1 (no sparse scan) for triangles too small to gain from one."""
    ratio = np.maximum(doubled_area / (2.0 * COARSE_SAMPLES), 1.0)
    return np.minimum(2 ** np.floor(0.5 * np.log2(ratio)), MAX_COARSE_STRIDE).astype(np.int64)


def _elevation_step(z):
    """The smallest difference between distinct elevations among evenly spaced cells of ``z``:
    the DEM's quantization step (1 for integer DEMs), or about 0 for a continuous one."""
    sample = np.unique(z.ravel()[:: max(1, z.size // QUANTUM_SAMPLE)])
    steps = np.diff(sample[np.isfinite(sample)])
    return float(steps.min()) if steps.size else 0.0


def _grown(values, size):
    """``values`` with room for at least ``size`` entries (doubling), the new ones zero (False)."""
    if size <= len(values):
        return values
    return np.concatenate([values, np.zeros(max(size, 2 * len(values)) - len(values), values.dtype)])


def hull_cells(valid):
    """Cells ``(cols, rows)`` of the mask ``valid`` at the corners of the convex hull of its cell
    centres, counter-clockwise.

    Raises ValueError when the cells are collinear, so no triangle can be formed.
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
        raise ValueError(
            "the valid cells are collinear (a single row, column or cell): a TIN needs at least "
            "three valid cells that are not in one line"
        )
    hull = ConvexHull(np.column_stack([col, row]).astype(np.float64))
    # Qhull lists the vertices of a 2-D hull counter-clockwise.
    return col[hull.vertices], row[hull.vertices]


def greedy_refinement(
    z, valid, tolerance, max_vertices=0, coverable=None, fit_elevations=False, flip_edges=False, decimate=False,
    fit_large_triangles=False, progress=None, is_cancelled=None, initial=None,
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
        edge, before it is split (:meth:`_Refiner.flip_edges`).  False keeps the triangulation
        Delaunay.
    decimate : bool
        After the refinement, remove the vertices whose removal keeps ε
        (:meth:`_Refiner.decimate`).
    fit_large_triangles : bool
        With ``fit_elevations``: a large triangle whose sparse samples are beyond ε but within
        the fit's reach is scanned in full and offered to the fit instead of being split on the
        sparse evidence.  On large triangles (big DEMs, large ε) this saves a quarter to a third
        of the vertices in 1.5-3 times the time (measured in bench_tin).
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
    ``COARSE_SAMPLES`` cells): a sparse sample beyond ε proves the split is needed, and only
    triangles that pass the sparse test are scanned in full, so every accepted triangle has been
    checked at every cell.  Measured on a 4097 x 4097 fractal terrain at ε = 1 % of its relief:
    2.9 full cell scans and 1.1 sparse samples per DEM cell; at ε = 0.2 % of a 1025 x 1025 one,
    where 40 % of the cells become vertices, 21 cell scans per DEM cell.  Memory is the grid,
    one byte per cell of flags, the sparse lattices (a third of the grid at most), and
    ``MAX_CELLS_PER_CHUNK`` cells of scan buffers.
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
        raise ValueError(
            f"the tolerance {tolerance:g} is below the floating-point resolution of elevations "
            f"near {largest:g}; use a larger tolerance"
        )

    if initial is None:
        hull_cols, hull_rows = hull_cells(coverable)
        if 0 < max_vertices < len(hull_cols):
            raise ValueError(
                f"the vertex budget {max_vertices} is below the {len(hull_cols)} corners of the valid "
                "area's convex hull, which every TIN of it needs; raise the budget or set it to 0"
            )
        triangulation = LatticeTriangulation(hull_cols, hull_rows)
    else:
        triangulation = initial.triangulation
    state = _Refiner(z, valid, coverable, threshold, triangulation, is_cancelled)
    if fit_elevations and fit_large_triangles:
        state.split_proof = state.reach
    if initial is not None:
        state.seed(initial)
    fitter = StarFit(state.lattice(1), threshold, fit_margin(tolerance, largest)) if fit_elevations else None
    n_valid_total = max(int(np.count_nonzero(valid)), 1)
    changed = np.arange(len(state.triangulation.vertices))
    while True:
        if is_cancelled is not None and is_cancelled():
            raise Cancelled()
        state.refit(changed)
        if fitter is not None:
            state.fit_elevations(fitter)
        if flip_edges:
            state.flip_edges()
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
        state.decimate()
    tri = state.triangulation
    triangles = state.accepted()
    # Removed vertices go; the others keep their order (isolated valid vertices included).
    keep = ~state.removed[: len(tri.cols)]
    index = np.cumsum(keep) - 1
    return Refinement(
        cols=tri.cols[keep], rows=tri.rows[keep], triangles=index[triangles], vertex_z=state.vertex_z[keep].copy(),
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
        Cells never inserted as vertices, as if they were vertices already.
    """

    triangulation: LatticeTriangulation
    vertex_z: np.ndarray
    fixed: np.ndarray
    taken: np.ndarray


class _Refiner:
    """The state of a greedy refinement: the triangulation, the vertex elevations, the cached
    scan of each triangle, and the triangles still open (farther than ε, or over a void with a
    cell left to insert).  Every step works on the open triangles and on what it changes, never
    on the whole triangulation; per-slot arrays grow by doubling."""

    def __init__(self, z, valid, coverable, threshold, triangulation, is_cancelled):
        self.z, self.ncols, self.threshold = z, z.shape[1], threshold
        # On integer DEMs at ε below a unit every open triangle is a unit off: within reach.
        self.reach = max(FIT_REACH * threshold, threshold + _elevation_step(z))
        # A sparse sample farther than this proves that a triangle must be split.
        self.split_proof = threshold
        self.triangulation = triangulation
        self.is_cancelled = is_cancelled
        self.is_vertex = np.zeros(z.size, dtype=bool)
        self._vertex_z = np.zeros(0)  # elevations of the vertices, extended by refit
        self._n_vertices = 0
        self._valid = None if valid.all() else valid
        self._coverable = None if coverable.all() else coverable
        # Valid cells with a nodata neighbour, once for every lattice.
        self._coast = None if self._valid is None else valid & binary_dilation(~valid, structure=np.ones((3, 3), bool))
        # Outline mode: triangles may cover some nodata cells and must hold every valid one.
        self._covers_valid = self._valid is not None and self._coverable is not None and bool((coverable & ~valid).any())
        self.near_orphans = None  # coverable cells next to valid vertices in no accepted triangle
        self._lattices = {}
        self.fit = _Fit.empty(0)  # distance to the plane, for every triangle
        self.void_fit = _Fit.empty(0)  # preferred insertion, for triangles over voids
        self.exact = np.zeros(0, dtype=bool)  # False where ``fit`` comes from a sparse scan
        self.unfit = np.zeros(0, dtype=bool)  # vertices whose star the fit could not improve
        self.fixed = np.zeros(0, dtype=bool)  # vertices the fit never moves
        self.unflippable = np.zeros(0, dtype=bool)  # triangles none of whose edges flipped within ε
        self.open = np.zeros(0, dtype=np.int64)  # sorted slots of the open triangles
        self.removed = np.zeros(0, dtype=bool)  # vertices removed by decimation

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
        """The :class:`_Lattice` of ``stride``, made on first use."""
        if stride not in self._lattices:
            self._lattices[stride] = _Lattice.of(self.z, self._valid, self._coverable, self._coast, stride)
        return self._lattices[stride]

    def too_far(self, triangles):
        """Which ``triangles`` are free of uncoverable cells and farther than ε."""
        fit = self.fit
        return (fit.n_coverable[triangles] == fit.n_cells[triangles]) & (fit.key[triangles] > self.threshold)

    def over_void(self, triangles):
        """Which ``triangles`` hold an uncoverable cell and a coverable one that is not a vertex."""
        fit = self.fit
        return (fit.n_coverable[triangles] < fit.n_cells[triangles]) & (self.void_fit.key[triangles] >= 0)

    def _scan(self, triangles, stride=1, toward_voids=False):
        """Scan ``triangles`` on the lattice of ``stride``; with ``toward_voids``, for the
        preferred insertion over a void: the deepest valid non-vertex cell next to nodata, else
        the deepest valid non-vertex cell (with ``toward_voids="orphans"``, the deepest cell of
        :attr:`near_orphans` that is not a vertex)."""
        return self._scan_corners(self.triangulation.vertices[triangles], stride, toward_voids)

    def _scan_corners(self, corners, stride=1, toward_voids=False):
        """:meth:`_scan` of triangles given by their corners (vertex ids, m x 3)."""
        lattice = self.lattice(stride)
        preference = None
        if toward_voids == "orphans":
            preference = (lattice.subsample(self.near_orphans), self.is_vertex, None)
        elif toward_voids:
            # Depths are at most 1/3: the bonus puts every cell next to nodata first.
            preference = (lattice.valid, self.is_vertex, lattice.coast)
        tri = self.triangulation
        fit = _Fit.empty(len(corners))
        # Batches of triangles bound the run arrays of a scan.
        for start in range(0, len(corners), MAX_TRIANGLES_PER_SCAN):
            part = slice(start, start + MAX_TRIANGLES_PER_SCAN)
            fit.put(part, _scan(lattice, tri.cols, tri.rows, self.vertex_z, corners[part], preference, self.is_cancelled))
        return fit

    def _scan_sparse_first(self, triangles, proves, toward_voids=False):
        """Scan ``triangles`` (slots, or corners m x 3), large ones first on sparse lattices,
        keeping the sparse result where ``proves(fit)`` says it settles the triangle.  Returns
        the fit and which entries come from full scans."""
        tri = self.triangulation
        corners = triangles if triangles.ndim == 2 else tri.vertices[triangles]
        fit = _Fit.empty(len(corners))
        exact = np.ones(len(corners), dtype=bool)
        stride = _coarse_strides(doubled_areas(tri.cols, tri.rows, corners))
        for step in np.unique(stride[stride > 1]):
            large = np.flatnonzero(stride == step)
            coarse = self._scan_corners(corners[large], int(step), toward_voids)
            proven = proves(coarse)
            fit.put(large[proven], coarse.take(proven))
            exact[large[proven]] = False
        fine = np.flatnonzero(exact)
        fit.put(fine, self._scan_corners(corners[fine], 1, toward_voids))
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
        self.fit = self.fit.grown(m)
        self.void_fit = self.void_fit.grown(m)
        self.exact = _grown(self.exact, m)

    def touched(self, changed):
        """Bookkeeping after the triangles in slots ``changed`` changed (their scans already
        stored): their vertices may fit again, they and their neighbours may flip again, and
        the open list is brought up to date."""
        tri = self.triangulation
        if use_compiled():
            from .compiled_refine import mark_touched, still_open

            mark_touched(changed, tri.vertices, tri.neighbours, self.unfit, self.unflippable)
            self.unfit[: len(self.fixed)] |= self.fixed
            self.open = still_open(
                self.open, changed, self.fit.key, self.fit.n_coverable, self.fit.n_cells, self.void_fit.key,
                self.threshold,
            )
            return
        self.unfit[tri.vertices[changed].ravel()] = False
        self.unfit[: len(self.fixed)] |= self.fixed
        # A flip depends on the triangle and the one across: a change to either may allow it.
        self.unflippable[changed] = False
        across = tri.neighbours[changed].ravel()
        self.unflippable[across[across >= 0]] = False
        candidates = np.union1d(self.open, changed)
        self.open = candidates[self.too_far(candidates) | self.over_void(candidates)]

    def refit(self, changed):
        """Scan the triangles in slots ``changed`` again, and refresh their void preferences."""
        self._grow()
        # A sparse sample farther than ``split_proof``, or outside the coverable cells, already
        # proves that a triangle must be split, at a fraction of the cost of a full scan.
        fit, exact = self._scan_sparse_first(
            changed, lambda f: (f.n_coverable < f.n_cells) | (f.key > self.split_proof)
        )
        self.fit.put(changed, fit)
        self.exact[changed] = exact
        # Over a void the preferred insertion is a coverable non-vertex cell next to the outside.
        # (A cached choice becomes a vertex only by an insertion that splits its triangle.)
        self.void_fit.key[changed] = -1.0
        over = changed[fit.n_coverable < fit.n_cells]
        if over.size:
            void_fit, _ = self._scan_sparse_first(over, lambda f: f.key >= 0, toward_voids=True)
            self.void_fit.put(over, void_fit)
        self.touched(changed)

    def _near(self):
        """Open triangles within reach of the repairs: farther than ε but at most ``reach``,
        and scanned in full (triangles far off, or only scanned sparsely, are split
        whatever their vertices or edges do), most urgent first."""
        near = self.open[self.too_far(self.open)]
        near = near[self.exact[near] & (self.fit.key[near] <= self.reach)]
        return near[np.argsort(-self.fit.key[near], kind="stable")]

    def _settled(self, triangles):
        """Which triangles a fit must keep within ε: scanned in full, free of uncoverable cells
        and within reach."""
        fit = self.fit
        if use_compiled():
            from .compiled_refine import settled

            return settled(triangles, self.exact, fit.key, fit.n_coverable, fit.n_cells, self.reach)
        return (
            self.exact[triangles] & (fit.n_coverable[triangles] == fit.n_cells[triangles])
            & (fit.key[triangles] <= self.reach)
        )

    def _worst_cells(self, triangles):
        """The cell of each triangle's largest distance to a valid sample, -1 where it has none."""
        if use_compiled():
            from .compiled_refine import worst_cells

            return worst_cells(triangles, self.fit.key, self.fit.cell)
        return np.where(self.fit.key[triangles] >= 0, self.fit.cell[triangles], -1)

    def fit_elevations(self, fitter):
        """Move vertex elevations to bring triangles within ε, in sweeps of independent stars
        (see :class:`.fit.StarFit`); the fit scores the constrained star triangles itself, the
        other triangles whose planes moved are scanned again."""
        tri = self.triangulation
        for _ in range(FIT_SWEEPS):
            vertex, start = _first_corners(tri, self._near())
            fresh = ~self.unfit[vertex]
            if not fresh.any():
                return
            moves = fitter.fit(tri, self.vertex_z, vertex[fresh], start[fresh], self._settled, self._worst_cells)
            self.unfit[moves.tried] = True
            if moves.moved.size == 0:
                return
            self._vertex_z[moves.moved] = moves.new_z
            self.fit.key[moves.rescored] = moves.key
            self.fit.cell[moves.rescored] = moves.cell
            if moves.stale.size:
                self.refit(moves.stale)
            self.touched(moves.rescored)

    def flip_edges(self):
        """Data-dependent edge flips: an edge of a triangle farther than ε is flipped when both
        triangles it then separates are within ε, which spares the insertion.

        This is the data-dependent triangulation of Dyn, Levin & Rippa ("Data dependent
        triangulations for piecewise linear interpolation", IMA J. Numer. Anal. 10, 1990), with
        the cost of Garland & Heckbert's data-dependent greedy insertion (CMU-CS-95-181,
        Section 4.3): the largest vertical error of the two triangles, here only accepted
        within ε.  Later insertions restore the Delaunay property only around themselves.
        """
        tri = self.triangulation
        near = self._near()
        near = near[~self.unflippable[near]]
        if near.size == 0:
            return
        # Tried now; refit clears the mark of the triangles it touches, the flipped ones included.
        self.unflippable[near] = True
        triangles, slots, across, a, b, c, d = self._flip_candidates(near)
        if triangles.size == 0:
            return
        fit = self._scan_corners(np.concatenate([np.column_stack([a, d, c]), np.column_stack([d, b, c])]))
        k = len(triangles)
        within = (fit.key <= self.threshold) & (fit.n_coverable == fit.n_cells)
        good = np.flatnonzero(within[:k] & within[k:])
        if good.size == 0:
            return
        # No two flips may share a triangle: the most urgent claim on each triangle wins.
        claimed = np.concatenate([triangles[good], across[good]])
        owner = np.concatenate([good, good])
        order = np.lexsort((owner, claimed))
        lost = np.zeros(k, dtype=bool)
        repeated = np.flatnonzero(claimed[order][1:] == claimed[order][:-1]) + 1
        lost[owner[order][repeated]] = True
        chosen = good[~lost[good]]
        across = tri.flip(triangles[chosen], slots[chosen])
        # The flipped triangles were just scanned: store those scans.
        flipped = np.concatenate([triangles[chosen], across])
        self.fit.put(flipped, fit.take(np.concatenate([chosen, chosen + k])))
        self.exact[flipped] = True
        self.touched(flipped)

    def _flip_candidates(self, near):
        """The edges of the triangles ``near`` worth a full test of a flip, in order: inner, the
        triangle across scanned in full and free of uncoverable cells, the diagonal of a strictly
        convex quadrilateral, and within ε after the flip at the worst cells of both triangles
        (a test at two cells that rejects most candidates, measured: 94 %, before their
        quadrilaterals are scanned).  Returns ``triangles, slots, across`` and the corners
        ``a, b, c, d`` of each: the edge ``a -> b`` of ``(a, b, c)`` becomes ``c - d``."""
        tri = self.triangulation
        fit = self.fit
        if use_compiled() and not tri.pins_edges:
            from .compiled_refine import flip_candidates

            return flip_candidates(
                tri.vertices, tri.neighbours, tri.cols, tri.rows, self.vertex_z, self.z.ravel(), self.ncols, self.exact,
                fit.key, fit.cell, fit.n_coverable, fit.n_cells, near, self.threshold,
            )
        triangles, slots = np.repeat(near, 3), np.tile(np.arange(3), near.size)
        across = tri.neighbours[triangles, slots]
        usable = across >= 0
        usable[usable] = self.exact[across[usable]] & (fit.n_coverable == fit.n_cells)[across[usable]]
        triangles, slots = triangles[usable], slots[usable]
        convex = tri.convex_flips(triangles, slots)
        triangles, slots = triangles[convex], slots[convex]
        across = tri.neighbours[triangles, slots]
        a = tri.vertices[triangles, slots]
        b = tri.vertices[triangles, (slots + 1) % 3]
        c = tri.vertices[triangles, (slots + 2) % 3]
        d = tri.vertices[across, (np.argmax(tri.neighbours[across] == triangles[:, None], axis=1) + 2) % 3]
        promising = self._within_after_flip(a, b, c, d, fit.cell[triangles])
        promising &= (fit.key[across] < 0) | self._within_after_flip(a, b, c, d, fit.cell[across])
        return tuple(values[promising] for values in (triangles, slots, across, a, b, c, d))

    def _within_after_flip(self, a, b, c, d, cells):
        """Whether the surface after flipping edge ``a -> b`` of ``(a, b, c)`` to ``c - d`` is
        within ε at ``cells``, flat ids of valid cells inside the quadrilateral ``a, d, b, c``."""
        tri = self.triangulation
        x, y = cells % self.ncols, cells // self.ncols
        cols, rows = tri.cols, tri.rows
        # Left of d -> c lies (a, d, c), right of it (d, b, c); on it, both planes agree.
        in_adc = orientation(cols[d], rows[d], cols[c], rows[c], x, y) >= 0
        corners = np.where(in_adc[:, None], np.column_stack([a, d, c]), np.column_stack([d, b, c]))
        pa, pb, pc = planes(cols, rows, self.vertex_z[corners], corners)
        return np.abs(pa * x + pb * y + pc - self.z.ravel()[cells]) <= self.threshold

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
        around = tri.neighbours[far]
        inner = around >= 0
        score = np.full(around.shape, -1.0)
        score[inner] = np.where(self.too_far(around[inner]), self.fit.key[around[inner]], -1.0)
        worst = far[self.fit.key[far] >= score.max(axis=1, initial=-1.0)]
        void = open_[~too_far]
        # Voids first (they decide the domain), then the worst fits.
        slots = np.concatenate([void, worst])
        cells = np.concatenate([self.void_fit.cell[void], self.fit.cell[worst]])
        first_void = self.fit.key[open_].max(initial=0.0) + 2.0
        priority = np.concatenate([self.void_fit.key[void] + first_void, self.fit.key[worst]])
        order = np.argsort(-priority, kind="stable")
        slots, cells = slots[order], cells[order]
        # A cell on an edge can be the worst of both triangles: insert it once.
        _, first = np.unique(cells, return_index=True)
        first.sort()
        return slots[first], cells[first]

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
        orphan = self._valid.ravel()[tri.rows * self.ncols + tri.cols] & ~cornered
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
        self.near_orphans = (near & self._coverable).ravel()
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

    def decimate(self):
        """Remove vertices whose removal keeps every valid cell within ε and covered, in rounds
        of vertices no two of which are neighbours (their holes are disjoint).

        The hole a vertex leaves is re-triangulated as
        :meth:`.triangulation.LatticeTriangulation.hole_triangulations` does, on the current
        vertex elevations.  The removal is kept when every new triangle is free of uncoverable
        cells and within ε at its valid cells, or, outside the TIN, holds no valid cell at all;
        the removed vertex's cell and the worst cells of its old triangles are tested first,
        which rejects most candidates before their holes are scanned.  Vertices on the hull,
        fixed ones and those whose last removal failed (until their star changes) are not
        tried; the least loaded stars (smallest error relative to ε) go first.  Decimation in
        the sense of Garland & Heckbert's survey (CMU-CS-95-181, Section 2.4), run after greedy
        insertion with the same guarantee.
        """
        tri = self.triangulation
        tried = np.zeros(len(tri.cols), dtype=bool)  # failed since their star last changed
        for _ in range(MAX_DECIMATION_ROUNDS):
            if self.is_cancelled is not None and self.is_cancelled():
                raise Cancelled()
            m, n = len(tri.vertices), len(tri.cols)
            start = np.full(n, -1, dtype=np.int64)
            start[tri.vertices.ravel()] = np.repeat(np.arange(m), 3)
            on_hull = np.zeros(n, dtype=bool)
            hull_t, hull_s = np.nonzero(tri.neighbours < 0)
            on_hull[tri.vertices[hull_t, hull_s]] = True
            on_hull[tri.vertices[hull_t, (hull_s + 1) % 3]] = True
            fixed = np.zeros(n, dtype=bool)
            fixed[: len(self.fixed)] = self.fixed
            candidates = np.flatnonzero((start >= 0) & ~on_hull & ~fixed & ~tried & ~self.removed[:n])
            if candidates.size == 0:
                return
            owner, triangle = stars(tri, candidates, start[candidates])
            # Whatever fills a hole interpolates its link vertices: a test cell of the star
            # farther than ε outside their range of elevations rules the removal out.
            hopeless = self._outside_link_range(candidates, owner, triangle)
            tried[candidates[hopeless]] = True
            keep = ~hopeless[owner]
            candidates, owner, triangle = candidates[~hopeless], np.cumsum(~hopeless)[owner[keep]] - 1, triangle[keep]
            if candidates.size == 0:
                return
            load = np.maximum.reduceat(np.maximum(self.fit.key[triangle], 0.0), np.flatnonzero(np.diff(owner, prepend=-1)))
            rank = np.empty(len(candidates), dtype=np.int64)
            rank[np.argsort(load, kind="stable")] = np.arange(len(candidates))
            chosen = candidates[independent_stars(rank[owner], triangle, len(candidates))[rank]]
            new_owner, corners = tri.hole_triangulations(chosen, start[chosen])
            tried[chosen] = True
            # Cheap tests first, then the new triangles of the holes that pass, sparse first.
            hopeful = self._within_after_removal(chosen, new_owner, corners, owner, triangle, candidates)
            scanned = hopeful[new_owner]
            fit, _ = self._scan_sparse_first(corners[scanned], self._removal_spoils)
            spoiled = np.zeros(len(chosen), dtype=bool)
            spoiled[new_owner[scanned][self._removal_spoils(fit)]] = True
            removed = np.flatnonzero(hopeful & ~spoiled)
            if removed.size == 0:
                continue
            done = np.flatnonzero(np.isin(new_owner[scanned], removed))
            changed, moved_from, moved_to = tri.remove(chosen[removed], start[chosen[removed]])
            for cache in (self.fit, self.void_fit):
                cache.put(moved_to, cache.take(moved_from))
            for flags in (self.exact, self.unflippable):
                flags[moved_to] = flags[moved_from]
            self.fit.put(changed, fit.take(done))
            self.exact[changed] = True
            self.void_fit.key[changed] = -1.0
            self.removed[chosen[removed]] = True
            # Vertices whose star changed may go now.
            tried[tri.vertices[changed].ravel()] = False
            if removed.size < MIN_DECIMATION_SHARE * n:
                return

    def _outside_link_range(self, vertices, owner, triangle):
        """Which of ``vertices`` (with their stars as ``owner, triangle`` pairs, by owner) have a
        valid test cell (their own, or the worst of a star triangle) farther than ε above the
        highest or below the lowest elevation of their link vertices."""
        tri = self.triangulation
        corners = tri.vertices[triangle]
        link_z = np.where(corners == vertices[owner][:, None], np.nan, self.vertex_z[corners])
        starts = np.flatnonzero(np.diff(owner, prepend=-1))
        high = np.fmax.reduceat(np.nanmax(link_z, axis=1), starts)
        low = np.fmin.reduceat(np.nanmin(link_z, axis=1), starts)
        cells = np.concatenate([self.fit.cell[triangle], tri.rows[vertices] * self.ncols + tri.cols[vertices]])
        who = np.concatenate([owner, np.arange(len(vertices))])
        usable = np.concatenate([self.fit.key[triangle] >= 0, np.ones(len(vertices), dtype=bool)])
        if self._valid is not None:
            usable &= self._valid.ravel()[cells]
        z = self.z.ravel()[cells[usable]]
        who = who[usable]
        out = (z > high[who] + self.threshold) | (z < low[who] - self.threshold)
        hopeless = np.zeros(len(vertices), dtype=bool)
        hopeless[who[out]] = True
        return hopeless

    def _removal_spoils(self, fit):
        """Which scanned new triangles forbid a removal: a valid cell farther than ε, or a valid
        cell in a triangle with uncoverable cells (on a sparse lattice too, both are proofs)."""
        return (fit.key > self.threshold) | ((fit.n_coverable < fit.n_cells) & (fit.key >= 0))

    def _within_after_removal(self, vertices, new_owner, corners, owner, triangle, candidates):
        """Whether the new triangles of each removal (``new_owner, corners``) are within ε at the
        removed vertex's cell and at the worst cells of its old triangles (``owner, triangle``
        pairs over ``candidates``), where those are valid."""
        tri = self.triangulation
        ok = np.ones(len(vertices), dtype=bool)
        # Test points per hole: the worst cells of the old star, the vertex's own cell.
        index = np.searchsorted(candidates, vertices)
        pair = np.flatnonzero(np.isin(owner, index))
        hole = np.searchsorted(index, owner[pair])
        cells = np.concatenate([self.fit.cell[triangle[pair]], tri.rows[vertices] * self.ncols + tri.cols[vertices]])
        point_hole = np.concatenate([hole, np.arange(len(vertices))])
        usable = np.concatenate([self.fit.key[triangle[pair]] >= 0, np.ones(len(vertices), dtype=bool)])
        if self._valid is not None:
            usable &= self._valid.ravel()[cells]
        cells, point_hole = cells[usable], point_hole[usable]
        # Pair each point with the new triangles of its hole; keep the first that holds it.
        first = np.searchsorted(new_owner, np.arange(len(vertices)))
        count = np.diff(np.append(first, len(new_owner)))[point_hole]
        point = np.repeat(np.arange(len(cells)), count)
        candidate = np.repeat(first[point_hole], count) + np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        x, y = cells[point] % self.ncols, cells[point] // self.ncols
        c = corners[candidate]
        cols, rows = tri.cols, tri.rows
        inside = np.ones(len(point), dtype=bool)
        for i in range(3):
            j = (i + 1) % 3
            inside &= orientation(cols[c[:, i]], rows[c[:, i]], cols[c[:, j]], rows[c[:, j]], x, y) >= 0
        point, candidate, x, y = point[inside], candidate[inside], x[inside], y[inside]
        pa, pb, pc = planes(cols, rows, self.vertex_z[corners[candidate]], corners[candidate])
        far = np.abs(pa * x + pb * y + pc - self.z.ravel()[cells[point]]) > self.threshold
        ok[point_hole[point[far]]] = False
        return ok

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
