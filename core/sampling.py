"""DEM rasters as grids of samples: validity masks, geotransforms and cell centres.

A DEM band is read into a :class:`DemGrid`: its elevations, a mask of valid cells (nodata and NaN
excluded) and the GDAL geotransform.  A sample is a valid cell centre ``(x, y, z)``; the samples are
the point set ``S`` of Agarwal & Suri, Section 1, that an ε-approximation must stay close to.
"""

import os
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from .errors import InputError
from .hints import PathArg

# How GDAL names a block it could not read (the block's x and y among the band's blocks).
_FAILED_BLOCK = re.compile(r"IReadBlock failed at X offset (\d+), Y offset (\d+)")

# Peak bytes per DEM cell while simplifying, measured with ``make bench``: 27 on a 4097 x 4097
# terrain at ε = 1 % of its relief, 93 at ε = 0.2 % (a vertex for every 17 cells).  A tolerance
# so small that most cells become vertices needs up to about 550.
BYTES_PER_CELL = 100
# The same with constraints (the conforming stage and the cells they rule): 339 and 435 measured
# on a 1025 x 1025 terrain with 40 lines and two lakes at ε = 0.5 and 0.2 % of its relief, against
# 107 and 156 without.
CONSTRAINED_BYTES_PER_CELL = 3 * BYTES_PER_CELL


@dataclass(frozen=True)
class DemGrid:
    """Elevations of a north-up raster band with the mask of its valid cells.

    Attributes
    ----------
    z : ndarray of float64, shape (rows, cols)
        Elevations; meaningless where ``valid`` is False.
    valid : ndarray of bool, shape (rows, cols)
        True at cells that hold data (not nodata, not NaN).
    geotransform : tuple of 6 floats
        GDAL order ``(x0, dx, 0, y0, 0, dy)``: cell ``(row, col)`` has its centre at
        ``x0 + (col + 0.5) dx``, ``y0 + (row + 0.5) dy``.
    """

    z: np.ndarray
    valid: np.ndarray
    geotransform: tuple

    @property
    def shape(self) -> tuple[int, int]:
        rows, cols = self.z.shape  # a band: always 2-D
        return rows, cols

    # Read by windows as a ``.tiles.source.RasterSource`` is, so that a tiled run takes a DEM
    # held in memory too (its workers are given the whole grid).

    def read(self, rows, cols):
        """The window ``rows = (first, last)``, ``cols = (first, last)`` (ends included, clipped
        to the grid): ``(z, valid)``, float64 copies with nodata cells at 0, and bool."""
        window = np.s_[max(rows[0], 0) : rows[1] + 1, max(cols[0], 0) : cols[1] + 1]
        valid = self.valid[window].copy()
        return np.where(valid, self.z[window], 0.0).astype(np.float64), valid

    def read_decimated(self, rows, cols, size):
        """The window, nearest-sampled to at most ``size`` x ``size`` cells: ``(z, valid, step)``
        with the sampling step in cells along rows and columns."""
        r0, c0, height, width, out_h, out_w = decimated_window(rows, cols, self.shape, size)
        picked_rows = r0 + ((np.arange(out_h) + 0.5) * height / out_h).astype(np.int64)
        picked_cols = c0 + ((np.arange(out_w) + 0.5) * width / out_w).astype(np.int64)
        picked = np.ix_(picked_rows, picked_cols)
        valid = self.valid[picked]
        return np.where(valid, self.z[picked], 0.0).astype(np.float64), valid, (height / out_h, width / out_w)

    def check_readable(self):
        """Nothing to check: the grid is in memory (as :meth:`.tiles.source.RasterSource.check_readable`)."""


def decimated_window(rows, cols, shape, size):
    """The window ``rows = (first, last)``, ``cols = (first, last)`` of a ``shape`` raster,
    clipped to it, read as at most ``size`` x ``size`` cells: ``(first_row, first_col, height,
    width, out_height, out_width)``."""
    r0, r1 = max(rows[0], 0), min(rows[1], shape[0] - 1)
    c0, c1 = max(cols[0], 0), min(cols[1], shape[1] - 1)
    height, width = r1 - r0 + 1, c1 - c0 + 1
    return r0, c0, height, width, min(height, size), min(width, size)


@dataclass(frozen=True)
class Samples:
    """Valid cell centres as parallel 1-D arrays: world ``x``, ``y``, ``z`` and grid ``row``, ``col``."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    row: np.ndarray
    col: np.ndarray


def check_geotransform(geotransform):
    """Return ``geotransform`` as a tuple of 6 floats, or raise InputError if it is not north-up.

    Rotated or sheared rasters (non-zero terms 2 and 4) are refused: warp them first, for example
    with ``gdalwarp`` or QGIS's "Warp (reproject)".
    """
    gt = tuple(float(v) for v in geotransform)
    if len(gt) != 6 or not np.all(np.isfinite(gt)):
        raise InputError(f"a geotransform has 6 finite numbers, got {geotransform!r}")
    if gt[2] != 0.0 or gt[4] != 0.0:
        raise InputError(
            "the raster is rotated or sheared (geotransform terms 2 and 4 are "
            f"{gt[2]:g} and {gt[4]:g}); warp it to a north-up grid first, e.g. with gdalwarp"
        )
    if gt[1] == 0.0 or gt[5] == 0.0:
        raise InputError(f"the raster's pixel size is zero ({gt[1]:g} x {gt[5]:g})")
    return gt


def grid_from_array(
    array: ArrayLike, geotransform: Sequence[float], nodata: Optional[float] = None, *, copy: bool = True
) -> DemGrid:
    """Build a :class:`DemGrid` from a 2-D band array.

    Parameters
    ----------
    array : array_like, shape (rows, cols)
        Band values of any real dtype; it is copied, never modified, unless ``copy`` is False.
    geotransform : sequence of 6 floats
        GDAL geotransform; must be north-up (no rotation or shear).
    nodata : float, optional
        Value marking cells without data.  NaN cells are always invalid.
    copy : bool
        False for a band just read that the caller drops: a writable float64 array then becomes
        the grid's ``z`` itself (its nodata cells zeroed, made read-only) instead of being copied.

    Raises
    ------
    InputError
        If the array is not 2-D or is empty, the geotransform is rotated, sheared or has a zero
        pixel size, or no cell holds valid data.
    """
    # np.asarray, not copy=False: numpy 2 refuses copy=False where a copy is needed.
    z = np.array(array, dtype=np.float64) if copy else np.asarray(array, dtype=np.float64)
    if not z.flags.writeable:  # a read-only buffer is the caller's: copied after all
        z = z.copy()
    if z.ndim != 2 or z.size == 0:
        raise InputError(f"a DEM band is a non-empty 2-D array, got shape {z.shape}")
    gt = check_geotransform(geotransform)
    valid = np.isfinite(z)
    if nodata is not None and np.isfinite(nodata):
        valid &= z != np.float64(np.asarray(nodata, dtype=np.asarray(array).dtype))
    if not valid.any():
        raise InputError(
            "the raster has no valid cell: every cell is nodata or NaN; check the band and its nodata value"
        )
    z[~valid] = 0.0
    z.setflags(write=False)
    valid.setflags(write=False)
    return DemGrid(z=z, valid=valid, geotransform=gt)


def read_dem(path: PathArg, band: int = 1) -> DemGrid:
    """Read band ``band`` (1-based) of the raster at ``path`` into a :class:`DemGrid` with GDAL.

    Raises
    ------
    InputError
        If the file is not a raster GDAL can read, the band does not exist, a block of it is
        damaged (:func:`read_band`), or :func:`grid_from_array` refuses it.
    """
    dataset = open_raster(path)
    if not 1 <= band <= dataset.RasterCount:
        raise InputError(f"band {band} does not exist: {path} has {dataset.RasterCount} band(s)")
    check_memory(dataset.RasterYSize, dataset.RasterXSize)
    raster_band = dataset.GetRasterBand(band)
    values = read_band(raster_band, what=f"cannot read band {band} of {path}")
    return grid_from_array(values, dataset.GetGeoTransform(), raster_band.GetNoDataValue(), copy=False)


def open_raster(path):
    """The GDAL dataset of the raster at ``path`` (a file, a ``/vsi…`` path, a URL), read-only.

    Raises
    ------
    InputError
        "not a raster GDAL can read", with GDAL's reason (no such file, a format it does not
        recognise, a damaged header).
    """
    from osgeo import gdal

    flags = gdal.OF_RASTER | gdal.OF_READONLY | gdal.OF_VERBOSE_ERROR
    return gdal_call(gdal.OpenEx, os.fspath(path), flags, what=f"not a raster GDAL can read: {path}")


def read_band(band, *window, what, **options):
    """``band.ReadAsArray(*window, **options)``, a GDAL failure raised as ``InputError(what:
    reason)``; when GDAL names the block it could not read, the reason says that the file is
    damaged there, with the block's rows and columns and libtiff's or the driver's own words."""
    values, errors = _collecting_gdal_errors(band.ReadAsArray, *window, **options)
    if values is None:
        raise InputError(f"{what}: {_read_failure(band, errors)}")
    return values


def _read_failure(band, errors):
    """Why a read of ``band`` failed, from GDAL's messages ``errors`` (first to last)."""
    for message in errors:
        block = _FAILED_BLOCK.search(message)
        if block:
            x, y = int(block[1]), int(block[2])
            width, height = band.GetBlockSize()
            rows = f"{y * height}-{min((y + 1) * height, band.YSize) - 1}"
            cols = f"{x * width}-{min((x + 1) * width, band.XSize) - 1}"
            return (
                f"the file is damaged at block {x}, {y} (rows {rows}, columns {cols}; GDAL: {_causes(errors)}); "
                "replace it by a good copy (gdalinfo -checksum reads every block)"
            )
    return errors[-1] if errors else "GDAL gave no reason"


def _causes(errors):
    """The driver's own words in GDAL's messages ``errors``, on one line: GDAL 3.6 reports each cause
    as a message of its own, GDAL >= 3.9 one message with "May be caused by:" lines; the generic
    IReadBlock line, already said as the block, is left out."""
    lines = (line.removeprefix("May be caused by: ").strip() for message in errors for line in message.splitlines())
    causes = [line for line in dict.fromkeys(lines) if line and not _FAILED_BLOCK.search(line)]
    return "; ".join(causes) or errors[0]


def gdal_call(function, *arguments, what):
    """``function(*arguments)``, with a GDAL failure raised as ``InputError(what: reason)``.

    GDAL's global exception mode is left as the caller set it (QGIS relies on its default), so
    both a ``None`` result with GDAL's last error and a raised ``RuntimeError`` are handled, and
    GDAL >= 3.9's FutureWarning that nobody chose a mode is not ours to answer.
    """
    result, errors = _collecting_gdal_errors(function, *arguments)
    if result is None:
        raise InputError(f"{what}: {errors[-1] if errors else 'GDAL gave no reason'}")
    return result


def _collecting_gdal_errors(function, *arguments, **options):
    """``(function(*arguments, **options), messages)``: the result, None when GDAL failed, and
    the messages GDAL gave meanwhile, first to last, none of them printed."""
    from osgeo import gdal

    errors = []

    def note(kind, number, message):
        if kind >= gdal.CE_Warning:  # not debug output
            errors.append(message)

    gdal.ErrorReset()
    gdal.PushErrorHandler(note)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", "Neither gdal.UseExceptions", FutureWarning)
            result = function(*arguments, **options)
    except RuntimeError as error:
        result = None
        if str(error) not in errors:
            errors.append(str(error))
    finally:
        gdal.PopErrorHandler()
    return result, errors


def estimate_memory_bytes(rows, cols, bytes_per_cell=BYTES_PER_CELL):
    """Working memory, in bytes, that simplifying a ``rows`` x ``cols`` DEM needs at its peak,
    unless the tolerance is so small that a large share of the cells become vertices (other
    work passes its own ``bytes_per_cell``)."""
    return int(rows) * int(cols) * bytes_per_cell


def available_memory_bytes():
    """Memory the system can give this process now (MemAvailable on Linux, else physical memory)."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_memory(rows, cols, bytes_per_cell=BYTES_PER_CELL):
    """Raise InputError with advice when a ``rows`` x ``cols`` DEM will not fit in memory, at
    ``bytes_per_cell`` of working memory a cell."""
    needed = estimate_memory_bytes(rows, cols, bytes_per_cell)
    available = available_memory_bytes()
    if needed > available:
        raise InputError(
            f"a {rows} x {cols} raster needs about {needed / 2**30:.1f} GiB of memory but only "
            f"{available / 2**30:.1f} GiB is available; clip it to a smaller extent or resample it "
            "to a coarser cell size first"
        )


def cell_centres(geotransform, rows, cols):
    """World coordinates ``(x, y)`` of the centres of cells ``(rows, cols)`` (arrays broadcast)."""
    x0, dx, _, y0, _, dy = geotransform
    return x0 + (np.asarray(cols) + 0.5) * dx, y0 + (np.asarray(rows) + 0.5) * dy


def grid_positions(geotransform, x, y):
    """Fractional grid ``(cols, rows)`` of world points ``(x, y)``: the inverse of
    :func:`cell_centres`, so the centre of cell ``(row, col)`` is at ``(col, row)``."""
    x0, dx, _, y0, _, dy = geotransform
    return (np.asarray(x, dtype=np.float64) - x0) / dx - 0.5, (np.asarray(y, dtype=np.float64) - y0) / dy - 0.5


def centre_cells(grid, x, y, tolerance=1e-6):
    """The cells ``(cols, rows)``, as integers, whose centres are the world points ``(x, y)``.

    Raises InputError, with their count, when points are farther than ``tolerance`` cells from a
    cell centre of ``grid`` or outside it.
    """
    cols, rows = grid_positions(grid.geotransform, x, y)
    col, row = np.rint(cols), np.rint(rows)
    off = np.maximum(np.abs(cols - col), np.abs(rows - row)) > tolerance
    off |= (col < 0) | (col >= grid.shape[1]) | (row < 0) | (row >= grid.shape[0])
    if off.any():
        raise InputError(f"{int(np.count_nonzero(off))} points are not cell centres of the DEM")
    return col.astype(np.int64), row.astype(np.int64)


def sample_points(grid: DemGrid, stride: int = 1, edges: bool = False) -> Samples:
    """The valid cell centres of ``grid`` as :class:`Samples`, in row-major order.

    With ``stride`` > 1 only cells whose row and column are multiples of ``stride`` are kept: a
    lattice, which stops up to ``stride - 1`` cells short of the valid cells' last row and column.
    With ``edges`` the samples span the valid cells' extent instead (what a TIN of them needs): a
    cell is kept on the *lines* of the stride, the rows and columns that are multiples of
    ``stride`` and the first and last rows and columns holding valid cells (the DEM's last row and
    column when it has no nodata border); kept are the valid cells where a line row crosses a line
    column, and the outermost valid cells at both ends of every line row and line column.  The
    samples' bounding box is then the valid cells' bounding box.
    """
    stride = int(stride)
    if stride < 1:
        raise InputError(f"the stride is a whole number of cells >= 1, got {stride}")
    valid = np.asarray(grid.valid)
    if stride == 1:
        keep = valid
    elif not edges:
        keep = np.zeros(valid.shape, dtype=bool)
        keep[::stride, ::stride] = valid[::stride, ::stride]
    else:
        row_lines, col_lines = _stride_lines(valid.any(axis=1), stride), _stride_lines(valid.any(axis=0), stride)
        keep = valid & row_lines[:, None] & col_lines
        for axis, lines in ((0, row_lines), (1, col_lines)):
            on_lines = np.moveaxis(valid, axis, 0)[lines]  # one line a row
            index = np.flatnonzero(lines)
            has = on_lines.any(axis=1)
            first = on_lines.argmax(axis=1)
            last = on_lines.shape[1] - 1 - on_lines[:, ::-1].argmax(axis=1)
            for along in (first[has], last[has]):
                cells = (index[has], along) if axis == 0 else (along, index[has])
                keep[cells] = True
    row, col = np.nonzero(keep)
    x, y = cell_centres(grid.geotransform, row, col)
    return Samples(x=x, y=y, z=grid.z[row, col], row=row.astype(np.int64), col=col.astype(np.int64))


def _stride_lines(holds_valid, stride):
    """Which rows (or columns) are lines of ``stride``: the multiples of ``stride``, and the first
    and last of those ``holds_valid`` marks as holding valid cells (at least one does)."""
    lines = np.zeros(len(holds_valid), dtype=bool)
    lines[::stride] = True
    with_data = np.flatnonzero(holds_valid)
    lines[[with_data[0], with_data[-1]]] = True
    return lines
