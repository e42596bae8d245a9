"""Rasters beyond memory: tiled, seamless, parallel ε-TINs, locally or on Dask.

Modules: :mod:`.layout` (tiles and seams from a memory limit), :mod:`.source` (windowed GDAL
reads), :mod:`.seams` (every seam once, a 1.5D profile within ε), :mod:`.tile` (a tile refined
with its seams fixed, checked independently), :mod:`.workers` (in-process, a local process pool,
or Dask), :mod:`.sinks` (GeoPackage, 2DM and memory outputs, tile by tile), :mod:`.estimate` (how
long a run takes, a far too long one refused) and :mod:`.raster_tin` (the run, :func:`simplify_raster`).
"""

from .raster_tin import RasterTin, plan_tiles, simplify_raster
from .sinks import GeoPackageSink, MemorySink, Mesh2dmSink
from .source import RasterSource

__all__ = ["GeoPackageSink", "MemorySink", "Mesh2dmSink", "RasterSource", "RasterTin", "plan_tiles", "simplify_raster"]
