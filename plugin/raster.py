"""Raster layers as core DEM grids, read the way QGIS itself reads them.

QGIS layers carry settings a plain GDAL read would miss: a band scale and offset, and the nodata
the user chose in the layer properties (whether to use the source's nodata value, and extra
"user nodata" value ranges).  :func:`dem_grid` honours them, so the samples the simplifier sees
are the values QGIS shows.  Files opened by the GDAL provider are read with GDAL itself, which
keeps their true geotransform (QGIS would warp a rotated raster on the fly; core refuses it with
advice instead).  Layers of other providers are read through their data provider's block.
"""

import os

import numpy as np
from qgis.core import Qgis, QgsRasterRange

from ..core.sampling import check_memory, grid_from_array, open_raster, read_band

_NUMPY_TYPES = {
    Qgis.DataType.Byte: np.uint8,
    Qgis.DataType.UInt16: np.uint16,
    Qgis.DataType.Int16: np.int16,
    Qgis.DataType.UInt32: np.uint32,
    Qgis.DataType.Int32: np.int32,
    Qgis.DataType.Float32: np.float32,
    Qgis.DataType.Float64: np.float64,
}


def check_band(layer, band):
    """Refuse (ValueError) band ``band`` (1-based) when the raster layer ``layer`` has no such band."""
    if not 1 <= band <= layer.bandCount():
        raise ValueError(
            f"band {band} does not exist: {layer.name()} has {layer.bandCount()} band(s); "
            f"choose a band between 1 and {layer.bandCount()}"
        )


def dem_grid(layer, band):
    """Read band ``band`` (1-based) of the raster layer ``layer`` into a core ``DemGrid``.

    Raises
    ------
    ValueError
        If the band does not exist, the raster will not fit in memory, cannot be read, is
        rotated or sheared, or has no valid cell.
    """
    check_band(layer, band)
    check_memory(layer.height(), layer.width())
    provider = layer.dataProvider()
    if layer.providerType() == "gdal":
        values, geotransform = _read_with_gdal(layer.source(), band)
        scale, offset = provider.bandScale(band), provider.bandOffset(band)
    else:
        values, geotransform = _read_with_provider(layer, band)
        scale, offset = 1.0, 0.0  # the provider's block is already scaled
    use_source_nodata = provider.sourceHasNoDataValue(band) and provider.useSourceNoDataValue(band)
    nodata = provider.sourceNoDataValue(band) if use_source_nodata else None
    grid = grid_from_array(values, geotransform, nodata, copy=False)  # values: just read, and dropped

    user_nodata = provider.userNoDataValues(band)
    if (scale, offset) == (1.0, 0.0) and not user_nodata:
        return grid
    z = grid.z * scale + offset
    valid = grid.valid & ~_in_ranges(z, user_nodata)
    return grid_from_array(np.where(valid, z, np.nan), geotransform, copy=False)


def unreadable_raster_file(value):
    """The message for a raster parameter's ``value`` that names a file which exists but which
    GDAL cannot read (QGIS itself says "not found"), or None for any other value.

    A message starts with a capital and ends with a full stop, as Processing shows it.
    """
    if not isinstance(value, str) or not os.path.isfile(value):
        return None
    try:
        open_raster(value)
    except ValueError as error:
        message = str(error).rstrip(".")
        return f"{message[:1].upper()}{message[1:]}; choose a raster file (GeoTIFF, VRT, …)."
    return None


def _read_with_gdal(source, band):
    """Band values and geotransform of the GDAL dataset ``source``."""
    dataset = open_raster(source)
    values = read_band(dataset.GetRasterBand(band), what=f"cannot read band {band} of {source}")
    return values, dataset.GetGeoTransform()


def _read_with_provider(layer, band):
    """Band values and geotransform of ``layer`` read at full resolution through its provider."""
    block = layer.dataProvider().block(band, layer.extent(), layer.width(), layer.height())
    if not block.isValid() or block.dataType() not in _NUMPY_TYPES:
        raise ValueError(f"cannot read band {band} of {layer.name()} as real numbers")
    values = np.frombuffer(block.data().data(), dtype=_NUMPY_TYPES[block.dataType()])
    return values.reshape(layer.height(), layer.width()), _extent_geotransform(layer)


def layer_geotransform(layer):
    """The geotransform :func:`dem_grid` reads the raster layer ``layer`` with, without reading
    its band: the file's own for the GDAL provider, the layer's extent and size for the others."""
    if layer.providerType() == "gdal":
        return open_raster(layer.source()).GetGeoTransform()
    return _extent_geotransform(layer)


def _extent_geotransform(layer):
    """The north-up geotransform of the layer's extent and size, as its provider reads it."""
    extent = layer.extent()
    return (
        extent.xMinimum(),
        extent.width() / layer.width(),
        0.0,
        extent.yMaximum(),
        0.0,
        -extent.height() / layer.height(),
    )


def _in_ranges(z, ranges):
    """Mask of the values of ``z`` inside any of the ``QgsRasterRange`` objects ``ranges``.

    A NaN bound is open-ended, as in ``QgsRasterRange.contains``.
    """
    excludes_min = (QgsRasterRange.BoundsType.IncludeMax, QgsRasterRange.BoundsType.Exclusive)
    excludes_max = (QgsRasterRange.BoundsType.IncludeMin, QgsRasterRange.BoundsType.Exclusive)
    inside = np.zeros(z.shape, dtype=bool)
    for value_range in ranges:
        low, high, bounds = value_range.min(), value_range.max(), value_range.bounds()
        above = True if np.isnan(low) else (z > low if bounds in excludes_min else z >= low)
        below = True if np.isnan(high) else (z < high if bounds in excludes_max else z <= high)
        inside |= above & below
    return inside
