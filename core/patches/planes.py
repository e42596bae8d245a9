"""The plane-fit constraint of Agarwal & Suri's Theorem 6.3 for blocks of DEM cells, vectorized.

A set of samples satisfies the constraint when some plane ``z = a col + b row + c`` is within ε
of every one of them.  The paper decides it by a linear program (the lifted sets A⁺ and A⁻ are
separable by a plane); deciding it for every block of a hierarchy over millions of cells needs
cheaper answers first, so :func:`fit_sets` decides in stages, each exact in what it concludes:

1. least squares from the blocks' moments (:class:`Moments`): a root-mean-square residual above ε
   proves *no* (the Chebyshev optimum is at least the RMS of any plane, the least-squares one
   included);
2. the least-squares plane's largest residual, measured at the cells, within ε proves *yes*;
3. Lawson's iteratively reweighted least squares, which converges towards the Chebyshev
   (minimax) plane: a plane it finds within ε proves *yes*, and the duality bound of its weights
   above ε proves *no*;
4. the exact LP of Theorem 6.3 (:func:`exact_plane`, as
   :class:`..partition.constraints.PlaneFit` poses it) decides what is left, up to a budget of LP
   cells; sets beyond the budget are answered *no*, which keeps every piece within ε and only
   costs optimality.

Coordinates are grid indices (the centre of cell ``(row, col)`` is at ``(col, row)``), local to
each set (a block's first cell, for blocks).
"""

from dataclasses import dataclass

import numpy as np

from ..partition.constraints import interval_plane

# Moment components, last axis of a moments array.
N, X, Y, Z, XX, XY, YY, XZ, YZ, ZZ = range(10)
# Iterations of Lawson's algorithm tried before the LP.
LAWSON_ITERATIONS = 12
# Cells of blocks decided together.
MAX_CELLS_PER_BATCH = 1 << 20


def cell_moments(z, valid, x, y):
    """Moments of single cells: ``(..., 10)`` with zeros at invalid cells.

    ``z``, ``valid``, ``x``, ``y`` broadcast together.
    """
    w = np.asarray(valid, dtype=np.float64)
    z = np.where(valid, z, 0.0)
    x, y, z, w = np.broadcast_arrays(x, y, z, w)
    return np.stack([w, w * x, w * y, z, w * x * x, w * x * y, w * y * y, z * x, z * y, z * z], axis=-1)


def shifted(moments, dx, dy):
    """The moments of the same cells in coordinates moved by ``x' = x + dx, y' = y + dy``;
    components first: ``moments`` has shape (10, ...), as the hierarchy stores them."""
    m = moments
    n = m[N]
    out = m.copy()
    out[X] += n * dx
    out[Y] += n * dy
    out[XX] += 2 * dx * m[X] + n * dx * dx
    out[XY] += dx * m[Y] + dy * m[X] + n * dx * dy
    out[YY] += 2 * dy * m[Y] + n * dy * dy
    out[XZ] += dx * m[Z]
    out[YZ] += dy * m[Z]
    return out


def least_squares(moments):
    """Least-squares planes of cell sets given by their moments.

    Returns
    -------
    planes : ndarray, shape (..., 3)
        ``(a, b, c)``; for cells on one line the slope across it is 0, for a single cell both are.
    rms : ndarray, shape (...)
        Root mean square of the residuals (0 for empty sets).
    """
    m = moments
    n = np.where(m[..., N] > 0, m[..., N], 1.0)
    mx, my, mz = m[..., X] / n, m[..., Y] / n, m[..., Z] / n
    cxx = m[..., XX] - m[..., X] * mx
    cxy = m[..., XY] - m[..., X] * my
    cyy = m[..., YY] - m[..., Y] * my
    cxz = m[..., XZ] - m[..., X] * mz
    cyz = m[..., YZ] - m[..., Y] * mz
    czz = m[..., ZZ] - m[..., Z] * mz
    det = cxx * cyy - cxy * cxy
    # Cells on one line (or one cell): the 2 x 2 system is singular; fit along the line only.
    scale = np.maximum(cxx * cyy, 1e-300)
    regular = det > 1e-9 * scale
    safe = np.where(regular, det, 1.0)
    a = np.where(regular, (cxz * cyy - cyz * cxy) / safe, 0.0)
    b = np.where(regular, (cyz * cxx - cxz * cxy) / safe, 0.0)
    trace = cxx + cyy
    line = ~regular & (trace > 0)
    # Along the line's direction (ux, uy), the slope is the 1-D least-squares one.
    ux = np.where(cxx >= cyy, cxx, cxy)
    uy = np.where(cxx >= cyy, cxy, cyy)
    norm = np.hypot(ux, uy)
    norm = np.where(norm > 0, norm, 1.0)
    ux, uy = ux / norm, uy / norm
    var = ux * ux * cxx + 2 * ux * uy * cxy + uy * uy * cyy
    slope = np.where(line & (var > 0), (ux * cxz + uy * cyz) / np.where(var > 0, var, 1.0), 0.0)
    a = np.where(line, slope * ux, a)
    b = np.where(line, slope * uy, b)
    c = mz - a * mx - b * my
    sse = np.maximum(czz - a * cxz - b * cyz, 0.0)
    rms = np.sqrt(sse / n)
    return np.stack([a, b, c], axis=-1), rms


@dataclass(frozen=True)
class CellSets:
    """Sets of cells stored one after the other: set ``i`` is ``z[starts[i]:starts[i + 1]]`` (at
    grid positions ``x, y``, each set in its own local coordinates).  No set is empty."""

    z: np.ndarray
    x: np.ndarray
    y: np.ndarray
    starts: np.ndarray

    @classmethod
    def of_blocks(cls, z, valid, x, y):
        """The valid cells of blocks ``z, valid`` (k, h, w) at local positions ``x, y``
        (broadcasting); every block must hold a valid cell."""
        x, y = np.broadcast_to(x, z.shape), np.broadcast_to(y, z.shape)
        counts = valid.reshape(len(z), -1).sum(axis=1)
        return cls(z[valid], x[valid].astype(np.float64), y[valid].astype(np.float64), np.cumsum(counts) - counts)

    def __len__(self):
        return len(self.starts)

    @property
    def owner(self):
        """The set of each cell."""
        return np.repeat(np.arange(len(self.starts)), np.diff(np.append(self.starts, len(self.z))))

    def take(self, sets):
        """The sets ``sets`` (indices), in that order."""
        lengths = np.diff(np.append(self.starts, len(self.z)))[sets]
        starts = np.cumsum(lengths) - lengths
        cells = np.repeat(self.starts[sets] - starts, lengths) + np.arange(lengths.sum())
        return CellSets(self.z[cells], self.x[cells], self.y[cells], starts)

    def moments(self):
        return np.add.reduceat(cell_moments(self.z, True, self.x, self.y), self.starts, axis=0)

    def errors(self, planes):
        """``|z - plane|`` of every cell, for the plane of its set."""
        owner = self.owner
        return np.abs(self.z - (planes[owner, 0] * self.x + planes[owner, 1] * self.y + planes[owner, 2]))


def _weighted_fit(sets, weight):
    """Weighted least-squares planes of cell sets, the cells' residuals, and the lower bound
    ``Σ w r² / Σ w |r|`` on each set's Chebyshev residual.

    The weighted normal equations say ``Σ w r (x, y, 1) = 0``, so for every plane ``p``,
    ``Σ w r (z - p) = Σ w r z = Σ w r²``; with ``p`` the Chebyshev plane the left side is at most
    ``t* Σ w |r|``: the bound is LP duality with the dual weights ``w r``.
    """
    planes, _ = least_squares(
        np.add.reduceat(cell_moments(sets.z, True, sets.x, sets.y) * weight[:, None], sets.starts, axis=0)
    )
    r = sets.errors(planes)
    spread = np.add.reduceat(weight * r, sets.starts)
    bound = np.where(spread > 0, np.add.reduceat(weight * r * r, sets.starts) / np.where(spread > 0, spread, 1.0), 0.0)
    return planes, r, bound


def lawson(sets, tolerance, iterations=LAWSON_ITERATIONS):
    """Lawson's iteratively reweighted least squares towards each set's Chebyshev plane, stopped
    as soon as a plane within ``tolerance`` is found or the duality bound of
    :func:`_weighted_fit` exceeds it.

    Returns
    -------
    verdict : ndarray of int8, shape (k,)
        1 proven to fit, -1 proven not to, 0 undecided.
    planes : ndarray, shape (k, 3)
        A plane within the tolerance where the verdict is 1.
    """
    k = len(sets)
    verdict = np.zeros(k, dtype=np.int8)
    planes = np.zeros((k, 3))
    live = np.arange(k)
    weight = np.ones(len(sets.z))
    for _ in range(iterations + 1):
        found, r, bound = _weighted_fit(sets, weight)
        error = np.maximum.reduceat(r, sets.starts)
        yes, no = error <= tolerance, bound > tolerance * (1 + 1e-9)
        verdict[live[yes]], planes[live[yes]] = 1, found[yes]
        verdict[live[no & ~yes]] = -1
        going = np.flatnonzero(~yes & ~no)
        if going.size == 0:
            break
        owner = sets.owner
        weight = weight * r
        total = np.add.reduceat(weight, sets.starts)
        weight = weight / np.where(total > 0, total, 1.0)[owner]
        keep = np.isin(owner, going)
        live, weight = live[going], weight[keep]
        sets = sets.take(going)
    return verdict, planes


@dataclass
class FitCounts:
    """How the plane-fit decisions were made, for reports and the benchmark; ``budget`` is the
    number of cells the LP may still be given."""

    rms_no: int = 0
    least_squares_yes: int = 0
    lawson_yes: int = 0
    lawson_no: int = 0
    lp_yes: int = 0
    lp_no: int = 0
    over_budget: int = 0
    lp_cells: int = 0
    budget: int = 0

    def as_dict(self):
        return {
            name: getattr(self, name)
            for name in (
                "rms_no",
                "least_squares_yes",
                "lawson_yes",
                "lawson_no",
                "lp_yes",
                "lp_no",
                "over_budget",
                "lp_cells",
            )
        }


def fit_sets(sets, tolerance, counts, moments=None, cheap=False):
    """Decide the plane-fit constraint for sets of cells and return a plane for those that pass.

    Parameters
    ----------
    sets : CellSets
    tolerance : float
        ε, in z units.
    counts : FitCounts
        Updated with how each set was decided.
    moments : ndarray, shape (k, 10), optional
        The sets' moments, when already known.
    cheap : bool
        Stop after the least-squares stages: sets they leave undecided are answered *no* (for
        tries that have a fallback).

    Returns
    -------
    fits : ndarray of bool, shape (k,)
    planes : ndarray, shape (k, 3)
        The plane of each set that fits (meaningless elsewhere), in the sets' coordinates.
    """
    planes, rms = least_squares(sets.moments() if moments is None else moments)
    fits = np.zeros(len(sets), dtype=bool)
    maybe = np.flatnonzero(rms <= tolerance)
    counts.rms_no += len(sets) - len(maybe)
    if maybe.size == 0:
        return fits, planes
    sets = sets.take(maybe)
    error = np.maximum.reduceat(sets.errors(planes[maybe]), sets.starts)
    yes = error <= tolerance
    fits[maybe[yes]] = True
    counts.least_squares_yes += int(yes.sum())
    if yes.all() or cheap:
        return fits, planes
    undecided, sets = maybe[~yes], sets.take(np.flatnonzero(~yes))
    verdict, better = lawson(sets, tolerance)
    fits[undecided[verdict > 0]] = True
    planes[undecided[verdict > 0]] = better[verdict > 0]
    counts.lawson_yes += int(np.count_nonzero(verdict > 0))
    counts.lawson_no += int(np.count_nonzero(verdict < 0))
    ends = np.append(sets.starts, len(sets.z))
    for k in np.flatnonzero(verdict == 0):
        cells = slice(ends[k], ends[k + 1])
        n = ends[k + 1] - ends[k]
        if n > counts.budget:
            counts.over_budget += 1
            continue
        counts.budget -= n
        counts.lp_cells += n
        plane = exact_plane(np.column_stack([sets.x[cells], sets.y[cells]]), sets.z[cells], tolerance)
        if plane is None:
            counts.lp_no += 1
        else:
            counts.lp_yes += 1
            fits[undecided[k]] = True
            planes[undecided[k]] = plane
    return fits, planes


def exact_plane(xy, z, tolerance):
    """The Chebyshev plane ``(a, b, c)`` of samples ``z`` at ``xy`` if it is within
    ``tolerance`` of every one, else None.

    This is the LP of Theorem 6.3 (:func:`..partition.constraints.interval_plane`, as
    :class:`..partition.constraints.PlaneFit` solves it, with the bounds ``z ± tolerance``),
    without the four-point certificates that class precomputes for small sets, which at this
    scale cost more than the LP.  The plane found is checked at every sample, so an answer of yes
    is never due to the solver's tolerances.
    """
    xy = np.asarray(xy, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    plane = interval_plane(xy, z - tolerance, z + tolerance)
    if plane is None or np.abs(plane[0] * xy[:, 0] + plane[1] * xy[:, 1] + plane[2] - z).max() > tolerance:
        return None
    return plane
