"""Writing result files so that a failure never leaves a partial one: any file, and raster bands.

Every writer puts its bytes into a temporary file beside the destination and moves it into place
only once it is complete, so the destination holds either the whole new result or what it held
before.
"""

import os
import tempfile
from contextlib import contextmanager

import numpy as np

from .sampling import gdal_call


@contextmanager
def atomic_path(path):
    """A temporary path in the folder of ``path``, moved to ``path`` when the block succeeds.

    The block writes the temporary file (it exists, empty, on entry); if the block raises, the
    temporary file is removed and ``path`` is left untouched.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    handle, temporary = tempfile.mkstemp(suffix=os.path.splitext(path)[1], dir=folder)
    os.close(handle)
    try:
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes it private; results are not
        yield temporary
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_geotiff(path, band, geotransform, crs_wkt="", nodata=None, dtype=np.float32):
    """Write one raster band as a tiled, DEFLATE-compressed GeoTIFF, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination ``.tif``.
    band : ndarray, shape (rows, cols)
        Values; NaN cells are written as ``nodata`` when it is given.
    geotransform : sequence of 6 floats
        GDAL geotransform of the grid.
    crs_wkt : str
        The grid's CRS as WKT; empty for none.
    nodata : float, optional
        The band's nodata value.
    dtype : numpy dtype
        float32 or float64.
    """
    from osgeo import gdal

    gdal_type = {np.dtype(np.float32): gdal.GDT_Float32, np.dtype(np.float64): gdal.GDT_Float64}[np.dtype(dtype)]
    values = np.asarray(band, dtype=dtype)
    if nodata is not None:
        values = np.where(np.isnan(values), np.asarray(nodata, dtype=dtype), values)
    rows, cols = values.shape
    with atomic_path(path) as temporary:
        # DEFLATE at its fastest level on every core: twice as fast as level 6 for 3 % more bytes.
        options = ["TILED=YES", "COMPRESS=DEFLATE", "PREDICTOR=3", "ZLEVEL=1", "NUM_THREADS=ALL_CPUS", "BIGTIFF=IF_SAFER"]
        dataset = gdal_call(
            lambda: gdal.GetDriverByName("GTiff").Create(temporary, cols, rows, 1, gdal_type, options),
            what=f"cannot create the GeoTIFF {path}",
        )
        dataset.SetGeoTransform(tuple(geotransform))
        if crs_wkt:
            dataset.SetProjection(crs_wkt)
        raster_band = dataset.GetRasterBand(1)
        if nodata is not None:
            raster_band.SetNoDataValue(float(nodata))
        raster_band.WriteArray(values)
        dataset.FlushCache()
        dataset = None  # closes the file before it is moved into place
