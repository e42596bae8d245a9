"""Input checks shared by the public functions of :mod:`.realism`.

Every public function checks its inputs once, at its entry, with these helpers: arrays of real
numbers of the right shape (one value per node of a graph, one row per vertex or triangle),
finite where they are read (at the valid nodes), bounds with lo <= hi (the interval model of
Lubiw & Stroud, Section 1), triangles naming existing vertices.  Each raises InputError naming
the argument, what is wrong with it (the first offending node) and how to fix it.
"""

import numbers
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError


def real_array(value: ArrayLike, name: str) -> NDArray[Any]:
    """``value`` as an ndarray of real numbers (bool, integer or float, its dtype kept)."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name} is not an array of numbers ({error}); give a rectangular array of numbers") from None
    if array.dtype.kind not in "biuf":
        raise InputError(
            f"{name} must hold real numbers, got an array of dtype {array.dtype}; give numbers (no None, text or "
            "complex values)"
        )
    return array


def check_count(value: Any, name: str, minimum: int = 0) -> int:
    """``value`` as an int, or InputError unless it is a whole number >= ``minimum``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral) or value < minimum:
        raise InputError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    return int(value)


def node_name(index, shape):
    """How messages name the node at flat ``index`` of an array of ``shape``: a raster's cell by
    its row and column, any other node by its index."""
    if len(shape) == 2:
        row, col = divmod(int(index), shape[1])
        return f"cell (row {row}, column {col})"
    return f"node {int(index)}"


def check_node_shape(array, name, shape, owner="the graph"):
    """Refuse ``array`` unless it has one value per node: ``shape``, or flat when ``shape`` is a
    raster's (rows, cols)."""
    size = int(np.prod(shape))
    if array.shape != tuple(shape) and array.shape != (size,):
        expected = f"{tuple(shape)}" if len(shape) == 1 else f"{tuple(shape)} or ({size},)"
        raise InputError(
            f"{name} has shape {array.shape}, not one value per node of {owner} ({size} nodes): give an array "
            f"of shape {expected}"
        )


def check_finite(array, name, valid=None, fix=None):
    """Refuse NaN or infinite values of ``array`` (at the ``valid`` nodes, a mask of its shape,
    when given)."""
    finite = np.isfinite(array)
    if valid is not None:
        finite |= ~valid
    if finite.all():
        return
    bad = np.flatnonzero(~finite.ravel())
    nodes = "valid node(s)" if valid is not None else "node(s)"
    fix = fix or (
        "give every valid node a finite value, or mark it invalid"
        if valid is not None
        else "give every node a finite value"
    )
    raise InputError(
        f"{name} is NaN or infinite at {len(bad)} {nodes} (the first: {node_name(bad[0], array.shape)}); {fix}"
    )


def _check_finite_rows(array, name, fix):
    """Refuse rows of ``array`` (one per vertex) with a NaN or infinite entry."""
    finite = np.isfinite(array).all(axis=1)
    if not finite.all():
        bad = np.flatnonzero(~finite)
        raise InputError(f"{name} is NaN or infinite at {len(bad)} vertex(es) (the first: vertex {bad[0]}); {fix}")


def check_order(lo, hi, names=("lo", "hi"), valid=None):
    """Refuse bounds with ``lo > hi`` (at the ``valid`` nodes when given), arrays of one shape."""
    above = lo > hi
    if valid is not None:
        above &= valid
    if not above.any():
        return
    where = np.flatnonzero(above.ravel())
    i = where[0]
    raise InputError(
        f"{len(where)} interval(s) have {names[0]} above {names[1]} (the first, {node_name(i, lo.shape)}: "
        f"{names[0]} = {lo.ravel()[i]:g} > {names[1]} = {hi.ravel()[i]:g}); swap or fix the bounds"
    )


def node_values(
    value: ArrayLike,
    name: str,
    shape: tuple[int, ...],
    valid: Optional[NDArray[np.bool_]] = None,
    owner: str = "the graph",
) -> NDArray[np.floating[Any]]:
    """``value`` as a flat array with one real value per node, finite at the ``valid`` nodes (a
    flat mask; all nodes when None), its float type kept (other types become float64)."""
    array = real_array(value, name)
    check_node_shape(array, name, shape, owner)
    if array.dtype.kind != "f":
        array = array.astype(np.float64)
    check_finite(array.reshape(shape), name, None if valid is None else valid.reshape(shape))
    return array.ravel()


def node_bounds(
    lo: ArrayLike,
    hi: ArrayLike,
    shape: tuple[int, ...],
    valid: Optional[NDArray[np.bool_]] = None,
    names: tuple[str, str] = ("lo", "hi"),
    owner: str = "the graph",
) -> tuple[NDArray[np.floating[Any]], NDArray[np.floating[Any]]]:
    """Interval bounds as flat arrays of one float type (float32 when both are, else float64),
    each with one value per node, finite with ``lo <= hi`` at the ``valid`` nodes."""
    lo, hi = (node_values(bound, name, shape, valid, owner) for bound, name in zip((lo, hi), names))
    dtype = np.float32 if lo.dtype == hi.dtype == np.float32 else np.float64
    lo, hi = lo.astype(dtype, copy=False), hi.astype(dtype, copy=False)
    check_order(lo.reshape(shape), hi.reshape(shape), names, None if valid is None else valid.reshape(shape))
    return lo, hi


def check_points(points: ArrayLike, name: str, n: Optional[int] = None, columns: int = 2) -> NDArray[np.float64]:
    """``points`` as a float64 array of shape (n, columns), finite (n: any number when None)."""
    array = real_array(points, name)
    if array.ndim != 2 or array.shape[1] != columns or (n is not None and len(array) != n):
        rows = "n" if n is None else str(n)
        raise InputError(
            f"{name} has shape {array.shape}: give an array of shape ({rows}, {columns}), one row of "
            f"{'x, y' if columns == 2 else 'x, y, z'} per vertex"
        )
    array = array.astype(np.float64, copy=False)
    _check_finite_rows(array, name, fix="give every vertex finite coordinates")
    return array


def check_triangles(triangles: ArrayLike, n_vertices: int, name: str = "triangles") -> NDArray[np.int64]:
    """``triangles`` as an int64 array of shape (m, 3) of vertex ids in ``0 .. n_vertices - 1``
    (an empty array of any shape is no triangle)."""
    array = real_array(triangles, name)
    if array.size == 0:
        return np.empty((0, 3), dtype=np.int64)
    if array.ndim != 2 or array.shape[1] != 3:
        raise InputError(
            f"{name} has shape {array.shape}: give an (m, 3) array, one row of three vertex ids per triangle"
        )
    if array.dtype.kind == "b" or (
        array.dtype.kind == "f" and not np.all(np.isfinite(array) & (array == np.round(array)))
    ):
        raise InputError(
            f"{name} must hold whole vertex ids, got dtype {array.dtype}; give integer indices of the vertices"
        )
    ids = array.astype(np.int64)
    if ids.min() < 0 or ids.max() >= n_vertices:
        bad = int(np.flatnonzero(np.any((ids < 0) | (ids >= n_vertices), axis=1))[0])
        raise InputError(
            f"triangle {bad} of {name} names a vertex outside 0 .. {n_vertices - 1} ({ids[bad].tolist()}): give "
            f"ids of the {n_vertices} vertices"
        )
    return ids
