"""Rasters read window by window through GDAL, never the whole band.

A :class:`RasterSource` is plain data (a path or URL GDAL can open — a file, ``/vsicurl/…``, a VRT
mosaic — a band and how to read its values), so it travels to worker processes and Dask workers,
which open the dataset themselves and read only the windows they work on.  Every read opens the
dataset anew: a dataset kept open until the interpreter exits may outlive GDAL's drivers (QGIS
tears them down first) and crash it.
GDAL's block cache is bounded while they read (:func:`bounded_gdal_cache`), so that the cache does
not grow to its default share of the machine's memory.
"""

import math
import os
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import InputError
from ..sampling import check_geotransform, decimated_window, open_raster, read_band

# GDAL's block cache while tiles are read, in bytes.
GDAL_CACHE_BYTES = 64 << 20


@dataclass(frozen=True)
class RasterSource:
    """Band ``band`` of the raster at ``path``, read as GDAL reads it, with QGIS's layer settings.

    Attributes
    ----------
    path : str
        What GDAL opens; every worker must be able to open it.
    band : int
        1-based band number.
    shape : tuple of int
        ``(rows, cols)``.
    geotransform : tuple of 6 floats
        North-up GDAL geotransform.
    crs_wkt : str
        The raster's CRS, WKT; empty for none.
    nodata : float or None
        Values equal to it are nodata (NaN always is); None for none.
    scale, offset : float
        Values are ``raw * scale + offset`` (the band's own by default).
    excluded : tuple of (low, high, include_low, include_high)
        Value ranges that are nodata too (QGIS's user nodata), on the scaled values; a NaN bound
        is open-ended.
    """

    path: str
    band: int
    shape: tuple
    geotransform: tuple
    crs_wkt: str = ""
    nodata: Optional[float] = None
    scale: float = 1.0
    offset: float = 0.0
    excluded: tuple = ()

    @classmethod
    def open(cls, path, band=1):
        """The source of band ``band`` of ``path``, with the band's nodata, scale and offset.

        Raises
        ------
        InputError
            If it is not a raster GDAL can read, the band does not exist, or the raster is rotated.
        """
        path = os.fspath(path)
        with bounded_gdal_cache():
            dataset = open_raster(path)
            if not 1 <= band <= dataset.RasterCount:
                raise InputError(f"band {band} does not exist: {path} has {dataset.RasterCount} band(s)")
            raster_band = dataset.GetRasterBand(band)
            nodata = raster_band.GetNoDataValue()
            return cls(
                path=path,
                band=int(band),
                shape=(dataset.RasterYSize, dataset.RasterXSize),
                geotransform=check_geotransform(dataset.GetGeoTransform()),
                crs_wkt=dataset.GetProjection() or "",
                nodata=None if nodata is None else float(nodata),
                scale=raster_band.GetScale() or 1.0,
                offset=raster_band.GetOffset() or 0.0,
            )

    def read(self, rows, cols):
        """Elevations and validity of the window ``rows = (first, last)``, ``cols = (first,
        last)`` (ends included, clipped to the raster): ``(z, valid)``, float64 with nodata cells
        at 0, and bool.

        Raises
        ------
        InputError
            Naming the window, when GDAL cannot read it (a corrupt or unreachable block).
        """
        r0, r1 = max(rows[0], 0), min(rows[1], self.shape[0] - 1)
        c0, c1 = max(cols[0], 0), min(cols[1], self.shape[1] - 1)
        with bounded_gdal_cache():
            dataset = open_raster(self.path)
            raw = read_band(
                dataset.GetRasterBand(self.band),
                c0,
                r0,
                c1 - c0 + 1,
                r1 - r0 + 1,
                what=f"cannot read rows {r0}-{r1}, columns {c0}-{c1} of band {self.band} of {self.path}",
            )
        return self._values(raw)

    def read_decimated(self, rows, cols, size):
        """The window, nearest-sampled to at most ``size`` x ``size`` cells: ``(z, valid, step)``
        with the sampling step in cells along rows and columns."""
        r0, c0, height, width, out_h, out_w = decimated_window(rows, cols, self.shape, size)
        r1, c1 = r0 + height - 1, c0 + width - 1
        with bounded_gdal_cache():
            dataset = open_raster(self.path)
            raw = read_band(
                dataset.GetRasterBand(self.band),
                c0,
                r0,
                width,
                height,
                buf_xsize=out_w,
                buf_ysize=out_h,
                what=f"cannot read rows {r0}-{r1}, columns {c0}-{c1} of band {self.band} of {self.path}",
            )
        z, valid = self._values(raw)
        return z, valid, (height / out_h, width / out_w)

    def check_readable(self):
        """Read the first and the last block, so that an unreadable raster is refused before any
        output exists (a corrupt block elsewhere fails the tile that reads it)."""
        with bounded_gdal_cache():
            dataset = open_raster(self.path)
            block_cols, block_rows = dataset.GetRasterBand(self.band).GetBlockSize()
        rows, cols = self.shape
        self.read((0, min(block_rows, rows) - 1), (0, min(block_cols, cols) - 1))
        last_row, last_col = (rows - 1) // block_rows * block_rows, (cols - 1) // block_cols * block_cols
        self.read((last_row, rows - 1), (last_col, cols - 1))

    def _values(self, raw):
        valid = np.isfinite(raw) if raw.dtype.kind == "f" else np.ones(raw.shape, dtype=bool)
        if self.nodata is not None and math.isfinite(self.nodata):
            valid &= raw != np.asarray(self.nodata).astype(raw.dtype)
        z = raw.astype(np.float64)
        if (self.scale, self.offset) != (1.0, 0.0):
            z = z * self.scale + self.offset
        for low, high, include_low, include_high in self.excluded:
            above = True if math.isnan(low) else (z >= low if include_low else z > low)
            below = True if math.isnan(high) else (z <= high if include_high else z < high)
            valid &= ~(above & below)
        z[~valid] = 0.0
        return z, valid


_cache_lock = threading.Lock()
_cache_depth = [0, None]


@contextmanager
def bounded_gdal_cache(limit=GDAL_CACHE_BYTES):
    """GDAL's block cache bounded to ``limit`` bytes inside the block (the setting is global: it
    is restored when the outermost block ends)."""
    from osgeo import gdal

    with _cache_lock:
        if _cache_depth[0] == 0:
            _cache_depth[1] = gdal.GetCacheMax()
            if _cache_depth[1] > limit:
                gdal.SetCacheMax(limit)
        _cache_depth[0] += 1
    try:
        yield
    finally:
        with _cache_lock:
            _cache_depth[0] -= 1
            if _cache_depth[0] == 0:
                gdal.SetCacheMax(_cache_depth[1])
