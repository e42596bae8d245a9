"""A DEM to a Cesium quantized-mesh-1.0 terrain pyramid within a stated error per level:
:func:`write_pyramid`.

Levels are made from ``max_zoom`` down to ``min_zoom`` (the deepest first), each in five steps:

1. the DEM is reprojected by GDAL to EPSG:4326 (heights in metres, nodata kept) on the level's
   grid (:mod:`.scheme`): ``TILE_CELLS`` cells a tile, cell centres on every tile boundary, over
   the tiles that meet the DEM (both root tiles at level 0), into a temporary GeoTIFF; bilinear
   where the level's samples are denser than the DEM's, averaged where sparser;
2. that raster is simplified by the tiled engine (:func:`..tiles.raster_tin.raster_to_tin`) with
   one engine tile per terrain tile, or, on the coarser levels, 7 × 7 or 31 × 31 of them (217 =
   7 · 31), so that the tile boundaries are engine seams: two neighbouring tiles have exactly the
   same border vertices, at the same heights, and the engine's memory limit, workers and
   independent checks apply as for ``simplifydem``; the levels share one pool of workers;
3. the tolerance given to the engine is the level's error less half the height quantum; the
   Earth's curvature is left to step 4.  Cesium draws each triangle flat between its vertices in
   3-D (ECEF), so a triangle spanning θ of arc sits up to about R·θ²/8 under the heights the
   engine interpolated in longitude and latitude (kilometres on a coarse level's tile), and a
   steep triangle's crossing of the ellipsoid's normal further still (about 1 + 2·slope² times as
   far).  The engine tile that holds a triangle bounds its extent: each level takes the coarsest
   engine tile whose triangles sag at most a quarter of a cell (:func:`engine_tile_sag`,
   ``SAG_CELLS``): once split at a cell in step 4, a coarser tile's triangles could stand near
   vertical in 3-D, where the distance along the normal is ill-conditioned (one engine tile per
   terrain tile of level 1 measured 797 km at a vertex).  Few triangles sag beyond the error
   (the engine's are far smaller than its tiles except where the terrain is smooth), and
   splitting them costs less than the tasks and vertices of finer engine tiles or of a tolerance
   cut for the sag of the largest triangle.  Heights are quantized on one range for the
   whole level (the DEM's lowest and highest values widened by twice the level's error, stored as
   float32 as the header stores them), so a shared border vertex quantizes to the same integer in
   both tiles and decodes bit for bit alike; a range per tile would decode it differently on each
   side;
4. each terrain tile is then measured as Cesium uses it, with its heights as decoded, at every
   valid cell inside or on each triangle: the heights interpolated in ``u, v`` (its height
   queries) and the triangle drawn flat in ECEF, along the ellipsoid's normal at the cell (what
   it draws).  A triangle beyond the level's error is split at its worst cell, a new vertex at the
   cell's height, until none is (:meth:`_TileMesh.refine`); a worst cell on the tile's border
   splits that border edge at the same cell in both tiles that share it, once the engine has
   made the level, so the borders stay shared.  It ends: each split makes a valid cell a vertex,
   and a triangle of half a cell holds no other cell, so no level is refused for the sag, whatever
   its engine tiles.  Measured rather than bounded: how far a steep facet's crossing of the
   normal moves depends on its slope and on where the normal meets it, which a bound would take
   at its worst for every triangle; the measurement is exact (to ~1e-9 m in doubles) and splits
   only the triangles it finds beyond;
5. every tile with a triangle and a valid cell is encoded (:mod:`.quantized_mesh`), gzipped and
   written to ``{level}/{x}/{y}.terrain`` once its level is measured (the meshes wait in the
   level's folder meanwhile); ``u, v`` are exact multiples of ``UV_STEP``, border vertices at 0
   or 32767 on their edge; then the level's missing parents of the deeper level's tiles (below).

Tiles without a valid cell are not written and are not ``available`` (nor, in *holes* mode, tiles
whose valid cells are lone cells or lines one cell wide, which no triangle holds), except the
ancestors of written tiles: Cesium takes every ancestor of an available tile to be available
(``TileAvailability.isTileAvailable`` is "a tile at least that deep is under the tile's centre")
and requests the two root tiles whatever ``available`` says.  So every parent of a written tile
is written and ``available``, down to both roots; one the DEM gives no triangle at its level
(the DEM is smaller than the level's sample spacing there, or, in *holes* mode, holds only lone
cells there) is the ellipsoid's surface (height 0, no error stated) on a regular grid, a stand-in
Cesium draws until its children load.  Levels below ``min_zoom`` are made of such ancestors
only: the DEM's terrain appears from ``min_zoom`` on, and the pyramid still loads on its own.
Tiles are stored gzipped under their ``.terrain`` names, to be served with
``Content-Encoding: gzip`` as Cesium's terrain servers do.  ``layer.json`` (tilejson 2.1.0) lists
the levels' ``available`` tiles and, under ``metadata``, each level's error with the two values it
is chosen from (:func:`.scheme.level_error`) and the ellipsoid tiles of each level.  The folder is
written beside its destination, with the levels' rasters, and moved into place only when the
whole pyramid is done; a failure or a cancel leaves what was there.

With the metadata extension, each tile's JSON holds its level and, for a tile of the DEM, the
level's error and the tile's error bound (``"ellipsoid": true`` for a stand-in).  Cesium reads
that extension only from a layer whose ``layer.json`` has ``metadataAvailability`` (without it,
CesiumJS fails on every tile), and then takes its availability from the tiles rather than from
``layer.json``: ``metadataAvailability`` is :data:`METADATA_AVAILABILITY_LEVELS`, and each tile on
a level ``L`` that is a multiple of it lists under ``available`` the ranges of its descendants on
levels ``L + 1`` … ``L + N`` (one list a level, TMS rows as in ``layer.json``; levels are made from
the deepest up, so they are known when the tile is written).  ``layer.json`` keeps its full
``available`` for clients without the extension.

The error is stated on the level's EPSG:4326 grid, between the reprojected DEM's cell values and
the TIN as Cesium draws it, flat triangles in 3-D, along the ellipsoid's normal, and as it
interpolates heights in ``u, v`` (``layer.json`` states each level's ``engineTileCells`` and
``addedVertices``, those split in for the error in 3-D); nodata as ``nodata_mode`` says (*fill*
by default: Cesium draws no globe where a tile has no triangle, so a tile only partly on
the DEM is filled with the nearest valid heights rather than left with a hole; the cells beyond
the DEM's extent are filled so too, its edge heights stretched in fans across the rest of an edge
tile, as the engine's fill does not tell them from voids inside the DEM).
"""

import gzip
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from typing import Optional, Union

import numpy as np

from ..dem_options import SimplifyOptions, check_tiled, check_tolerance
from ..errors import InputError, InternalError, OutputError, check_cancelled
from ..hints import IsCancelled, PathArg, Progress
from ..outputs import atomic_folder
from ..sampling import BYTES_PER_CELL, gdal_call, grid_positions, open_raster
from ..tiles.raster_tin import PROCESS_BYTES, open_workers, plan_tiles, raster_to_tin
from ..tiles.source import RasterSource, bounded_gdal_cache
from ..tiles.workers import SerialWorkers
from ..tin.evaluate import tin_at_cells
from .quantized_mesh import QuantizedTile, encode_tile, geodetic_to_ecef, geodetic_up
from .scheme import (
    QUANTIZED_MAX,
    TILE_CELLS,
    UV_STEP,
    WGS84_A,
    WGS84_B,
    LevelError,
    TileRange,
    available_ranges,
    level_error,
    sample_spacing,
    tile_bounds,
    tiles_covering,
    zoom_for_spacing,
)

DEFAULT_NODATA_MODE = "fill"
# Deeper levels have samples a few centimetres apart: a DEM that fine is not a terrain pyramid's.
MAX_ZOOM_LIMIT = 24
# A tile of the ellipsoid (an ancestor the DEM gives no triangle): a grid of this many cells a side.
ELLIPSOID_CELLS = 32
# layer.json's metadataAvailability: tiles on levels that are multiples of it list their
# descendants' availability on the next this many levels (as Cesium World Terrain does).
METADATA_AVAILABILITY_LEVELS = 10
# The band units that are metres; any other unit the DEM states is refused.
METRE_UNITS = ("", "m", "metre", "metres", "meter", "meters")
# A DEM wider than twice this many cells gets overviews down to this size for the coarse levels.
OVERVIEW_SMALLEST = 1024
# Cells read at a time for the DEM's value range.
VALUE_RANGE_CELLS = 1 << 22
# Slack below the level's error for the rounding of a client's interpolation of heights.
HEIGHT_ROUNDING = 1e-9
# Engine tiles a terrain tile may be cut into, cells a side, coarsest first: the divisors of
# TILE_CELLS = 7 · 31, so that the terrain tiles' borders stay seams of the engine.
ENGINE_TILE_CELLS = (TILE_CELLS, 31, 7)
# Engine tiles of fewer cells a side run in this process, not on local workers: sending such a
# task to a worker and its mesh back costs more than the task (the Colorado Rockies' levels 0-3,
# 4 805 tasks of 7 cells: 13.5 s in one process, 32.5 s with the pool's start and three times the
# CPU on 2 workers).
POOLED_ENGINE_CELLS = 31
# The most an engine tile's triangles may sag, in cells of its level: those of a coarser one, split
# at a cell, could stand near vertical in 3-D, where heights along the normal are ill-conditioned.
SAG_CELLS = 0.25
# A double holds ECEF coordinates (~6.4e6 m) to ~1e-9 m: tiles are refined to this much below
# the level's error, which covers the writer's and a client's arithmetic.
DRAWN_SLACK = 1e-6
# The ellipsoid's largest radius of curvature (meridian at the poles, a² / b).
LARGEST_CURVATURE_RADIUS = WGS84_A * WGS84_A / WGS84_B


@dataclass(frozen=True)
class LevelResult:
    """One level of a pyramid.

    Attributes
    ----------
    level : int
    error : float
        The level's ε, metres: every written tile is within it at every valid cell of the level's grid.
    doubled_error, cesium_error : float
        The two values ``error`` is chosen from (:func:`.scheme.level_error`).
    refine_tolerance : float
        What the engine refined the TINs to: ``error`` less half ``height_step``.
    engine_cells : int
        Cells a side of the engine tiles the level's terrain tiles are cut into: the coarsest
        whose triangles sag at most ``SAG_CELLS`` of a cell in 3-D.
    height_step : float
        The height quantum of the level, metres.
    max_error : float
        The decoded tiles' largest error at a valid cell, measured as Cesium uses them (heights
        interpolated in ``u, v`` and flat triangles in 3-D, along the ellipsoid's normal).
    n_tiles, n_bytes, n_vertices, n_triangles : int
        Tiles written (gzipped bytes) and their vertices and triangles.
    n_added_vertices : int
        Of ``n_vertices``, those added after the engine where a cell was beyond ``error`` in 3-D
        (mostly for the sag of flat triangles).
    n_ellipsoid_tiles : int
        Of ``n_tiles``, the ancestors the DEM gives no triangle at this level: the ellipsoid.
    """

    level: int
    error: float
    doubled_error: float
    cesium_error: float
    refine_tolerance: float
    engine_cells: int
    height_step: float
    max_error: float
    n_tiles: int
    n_bytes: int
    n_vertices: int
    n_triangles: int
    n_ellipsoid_tiles: int
    n_added_vertices: int


@dataclass(frozen=True)
class PyramidResult:
    """A written pyramid: its folder, ε, the DEM's bounds in degrees ``(west, south, east,
    north)``, its levels from ``min_zoom`` to ``max_zoom``, and the tiles and bytes of the levels
    below ``min_zoom`` (ancestors on the ellipsoid, a count a level from 0)."""

    folder: str
    tolerance: float
    bounds: tuple
    min_zoom: int
    max_zoom: int
    levels: tuple
    ancestor_tiles: tuple = ()
    ancestor_bytes: int = 0

    @property
    def n_tiles(self):
        return sum(level.n_tiles for level in self.levels) + sum(self.ancestor_tiles)

    @property
    def n_bytes(self):
        return sum(level.n_bytes for level in self.levels) + self.ancestor_bytes


def default_max_zoom(source: Union[PathArg, RasterSource], band: int = 1) -> int:
    """The level whose sample spacing is nearest the DEM's cell size once in EPSG:4326 (GDAL's
    suggested warp resolution, the finer axis).

    Raises
    ------
    InputError
        As :func:`write_pyramid` for a DEM it refuses.
    """
    return _Dem.open(source, band).default_max_zoom


def write_pyramid(
    source: Union[PathArg, RasterSource],
    folder: PathArg,
    tolerance: float,
    *,
    min_zoom: int = 0,
    max_zoom: Optional[int] = None,
    nodata_mode: str = DEFAULT_NODATA_MODE,
    normals: bool = False,
    metadata: bool = True,
    memory_limit: float = 0,
    workers: int = 0,
    scheduler: str = "",
    band: int = 1,
    method: str = "optimized",
    outline_tolerance: int = 1,
    progress: Optional[Progress] = None,
    is_cancelled: Optional[IsCancelled] = None,
    log: Optional[Callable[[str], None]] = None,
) -> PyramidResult:
    """Write the quantized-mesh-1.0 pyramid of a DEM into ``folder`` (see the module docstring).

    Parameters
    ----------
    source : str, os.PathLike or RasterSource
        A DEM GDAL opens, with a CRS; heights in metres.
    folder : str or os.PathLike
        The pyramid's folder: new, empty, or a pyramid written before (replaced whole).
    tolerance : float
        ε at ``max_zoom``, metres, > 0.
    min_zoom, max_zoom : int
        The levels made from the DEM; ``max_zoom`` None for :func:`default_max_zoom`.  Below
        ``min_zoom`` only the ancestors of its tiles are written, on the ellipsoid, down to the
        two root tiles Cesium starts from.
    nodata_mode : {"fill", "outline", "holes"}
        How tiles partly on nodata are meshed (as ``simplifydem``'s NODATA_MODE).
    normals, metadata : bool
        Add the oct-encoded vertex normals extension; the metadata extension (each tile's level,
        level error and error bound as JSON, and the availability of its descendants on levels
        that are multiples of ``METADATA_AVAILABILITY_LEVELS``).
    memory_limit : float
        MiB the engine may use, 0 for three quarters of the memory available (as ``simplifydem``).
    workers : int
        Processes, 0 for every core, 1 for this process.
    scheduler : str
        A Dask scheduler's address to make every level's tiles on, "" for local processes (as
        ``simplifydem``'s).  Its workers read the levels' rasters, which are written beside
        ``folder``: put ``folder`` on a path they all reach (a shared folder).
    band : int
        1-based band of a path.
    method : {"optimized", "greedy"}
    outline_tolerance : int
    progress, is_cancelled, log : callable, optional
        Percentages; polled, True cancels (:class:`~..errors.Cancelled`); a line per level.

    Returns
    -------
    PyramidResult

    Raises
    ------
    InputError
        For bad settings, a DEM without CRS, heights in another unit than metres, a DEM without
        valid cell, a tolerance below the level's height quantum, a memory limit too small for
        one tile, or a Dask scheduler that cannot be reached; nothing is written.
    OutputError
        For a folder that cannot be written or is not a pyramid's; it is left as it was.
    InternalError
        If a decoded tile's error bound exceeds its level's error (a bug).
    """
    tolerance = check_tolerance(tolerance)
    dem = _Dem.open(source, band)
    max_zoom = dem.default_max_zoom if max_zoom is None else int(max_zoom)
    min_zoom = int(min_zoom)
    if not 0 <= min_zoom <= max_zoom <= MAX_ZOOM_LIMIT:
        raise InputError(
            f"the zoom levels run from 0 to {MAX_ZOOM_LIMIT} with the minimum at most the maximum, got "
            f"{min_zoom} to {max_zoom}"
        )
    options = SimplifyOptions(
        tolerance,
        method=method,
        nodata_mode=nodata_mode,
        outline_tolerance=outline_tolerance,
        memory_limit=memory_limit,
        tile_size=TILE_CELLS + 1,
        workers=workers,
        scheduler=scheduler,
    )
    check_tiled(options, "a terrain pyramid is tiled")
    _check_memory(options)
    # The deepest level first: a tile's descendants are known when it is written (its ancestors
    # are written for them, and its metadata lists their availability).
    errors = [level_error(level, max_zoom, tolerance) for level in range(max_zoom, min_zoom - 1, -1)]
    ranges = {error.level: _level_tiles(error.level, dem.bounds) for error in errors}
    heights = {error.level: _HeightQuantizer.for_level(dem, error, tolerance, ranges[error.level]) for error in errors}
    weights = np.array([ranges[e.level].count for e in errors], dtype=np.float64)
    shares = np.concatenate([[0.0], np.cumsum(100.0 * weights / weights.sum())])
    levels = []
    # The levels' rasters go beside the pyramid, on the disk chosen for it, not to a small /tmp.
    with (
        atomic_folder(folder, _replaces_a_pyramid) as staging,
        tempfile.TemporaryDirectory(prefix=".levels.", dir=staging.folder) as work,
        _SharedWorkers(options) as level_workers,
    ):
        files = _TileFiles(staging.path, normals, metadata, max_zoom)
        source_vrt = dem.band_vrt(os.path.join(work, "source.vrt"))
        for k, error in enumerate(errors):
            level_progress = None
            if progress is not None:
                level_progress = _scaled(progress, shares[k], shares[k + 1])
            result = _write_level(
                source_vrt,
                dem,
                ranges[error.level],
                error,
                heights[error.level],
                options,
                files,
                work,
                level_workers,
                level_progress,
                is_cancelled,
            )
            levels.append(result)
            if log is not None:
                stand_ins = f" ({result.n_ellipsoid_tiles} on the ellipsoid)" if result.n_ellipsoid_tiles else ""
                log(
                    f"level {error.level}: {result.n_tiles} tile(s){stand_ins}, {result.n_bytes} bytes, error at "
                    f"most {result.max_error:.3g} m of {error.error:.3g} m"
                )
        for level in range(min_zoom - 1, -1, -1):
            count = files.write_ancestors(level)
            if log is not None:
                log(f"level {level}: {count} tile(s) on the ellipsoid, ancestors of level {min_zoom}'s")
        levels.reverse()
        _write_layer_json(staging.path, dem, tolerance, min_zoom, max_zoom, levels, files)
    if progress is not None:
        progress(100.0)
    return PyramidResult(
        folder=os.path.realpath(os.fspath(folder)),
        tolerance=tolerance,
        bounds=dem.bounds,
        min_zoom=min_zoom,
        max_zoom=max_zoom,
        levels=tuple(levels),
        ancestor_tiles=tuple(len(files.ellipsoid[level]) for level in range(min_zoom)),
        ancestor_bytes=sum(files.n_bytes[level] for level in range(min_zoom)),
    )


def _scaled(progress, start, stop):
    """``progress`` of a level's share of the run, never going back (the engine's reports from
    several workers may arrive out of order)."""
    reached = [start]

    def report(percent):
        reached[0] = max(reached[0], start + (stop - start) * min(percent, 100.0) / 100.0)
        progress(reached[0])

    return report


def _check_memory(options):
    """InputError unless the memory limit holds a terrain tile per worker, as the engine sizes
    tiles from it (:func:`..tiles.raster_tin.plan_tiles`)."""
    side = TILE_CELLS + 1
    try:
        fits = plan_tiles((side, side), options.memory_limit, 0, options.workers)[0].n_tiles == 1
    except InputError:  # not even the engine's smallest tiles fit
        fits = False
    if not fits:
        workers = options.workers or os.cpu_count() or 1
        needed = workers * (PROCESS_BYTES + side * side * BYTES_PER_CELL)
        raise InputError(
            f"a memory limit of {options.memory_limit:g} MiB is below what {workers} worker(s) need for terrain "
            f"tiles of {side} x {side} samples: raise it to at least {math.ceil(needed / 2**20)} MiB, or use "
            "fewer workers"
        )


def _level_tiles(level, bounds):
    """The tiles a level's grid covers: those meeting the DEM, both roots at level 0."""
    return TileRange(0, 0, 0, 1, 0) if level == 0 else tiles_covering(level, bounds)


@dataclass(frozen=True)
class _Dem:
    """What the pyramid needs of the DEM: its source, bounds in degrees, spacing, value range."""

    source: RasterSource
    bounds: tuple
    spacing: float
    low: float
    high: float

    @classmethod
    def open(cls, source, band=1):
        from osgeo import gdal, osr

        source = source if isinstance(source, RasterSource) else RasterSource.open(source, band)
        if source.excluded:
            raise InputError(
                "the layer's user nodata ranges cannot be reprojected: set them as the band's nodata value instead"
            )
        if not source.crs_wkt:
            raise InputError(
                f"{source.path} has no CRS, so it cannot be placed on the globe: assign its CRS "
                "(e.g. gdal_edit.py -a_srs EPSG:32613) and run again"
            )
        with bounded_gdal_cache():
            dataset = open_raster(source.path)
            unit = (dataset.GetRasterBand(source.band).GetUnitType() or "").strip().lower()
            if unit not in METRE_UNITS:
                raise InputError(
                    f"the heights of {source.path} are in {unit!r}, and terrain tiles hold metres: convert the DEM "
                    "to metres first (e.g. gdal_calc.py with a factor)"
                )
            geographic = osr.SpatialReference()
            geographic.ImportFromEPSG(4326)
            warped = gdal_call(
                gdal.AutoCreateWarpedVRT,
                dataset,
                source.crs_wkt,
                geographic.ExportToWkt(),
                what=f"cannot reproject {source.path} to EPSG:4326",
            )
            x0, dx, _, y0, _, dy = warped.GetGeoTransform()
            west, north = x0, y0
            east, south = x0 + dx * warped.RasterXSize, y0 + dy * warped.RasterYSize
            bounds = (max(west, -180.0), max(south, -90.0), min(east, 180.0), min(north, 90.0))
            low, high = _value_range(source)
        return cls(source, bounds, min(abs(dx), abs(dy)), low, high)

    @property
    def default_max_zoom(self):
        return min(zoom_for_spacing(self.spacing), MAX_ZOOM_LIMIT)

    def band_vrt(self, path):
        """A VRT of the DEM's band alone, its scale and offset applied and its nodata set as the
        source says, for GDAL's warp to read; with averaged overviews when the DEM is large, which
        the warp of a coarse level reads instead (without them, one cell of a coarse level would
        read the whole DEM at once, past any memory limit)."""
        from osgeo import gdal

        source = self.source
        scaled = (source.scale, source.offset) != (1.0, 0.0)
        nodata = source.nodata
        if nodata is not None and scaled:
            nodata = nodata * source.scale + source.offset
        options = gdal.TranslateOptions(
            format="VRT",
            bandList=[source.band],
            outputType=gdal.GDT_Float64,
            unscale=scaled,
            noData="none" if nodata is None else nodata,
        )
        dataset = gdal_call(
            lambda: gdal.Translate(path, source.path, options=options), what=f"cannot read {source.path}"
        )
        dataset.FlushCache()
        factors = [2**k for k in range(1, 32) if max(source.shape) / 2**k >= OVERVIEW_SMALLEST]
        if factors:
            dataset = None
            with bounded_gdal_cache():
                dataset = open_raster(path)
                gdal_call(
                    lambda: dataset.BuildOverviews("AVERAGE", factors) == 0 or None,
                    what=f"cannot write the overviews of {source.path} beside the pyramid",
                )
        dataset = None
        return path


def _has_valid_cell(source):
    """Whether the raster has a valid cell, read a band of rows at a time up to the first."""
    rows, cols = source.shape
    step_rows = max(1, VALUE_RANGE_CELLS // cols)
    return any(
        source.read((top, min(top + step_rows, rows) - 1), (0, cols - 1))[1].any() for top in range(0, rows, step_rows)
    )


def _value_range(source):
    """The DEM's lowest and highest valid values, read a band of rows at a time."""
    rows, cols = source.shape
    step_rows = max(1, VALUE_RANGE_CELLS // cols)
    low, high = math.inf, -math.inf
    for top in range(0, rows, step_rows):
        z, valid = source.read((top, min(top + step_rows, rows) - 1), (0, cols - 1))
        if valid.any():
            low, high = min(low, float(z[valid].min())), max(high, float(z[valid].max()))
    if not math.isfinite(low):
        raise InputError(
            f"{source.path} has no valid cell: every cell is nodata or NaN; check the band and its nodata value"
        )
    return low, high


def engine_tile_sag(level, engine_cells, highest, latitude):
    """Metres: how far below its heights interpolated in longitude and latitude a triangle drawn
    flat in 3-D, as Cesium draws it, can sag, for a triangle within an engine tile of
    ``engine_cells`` cells a side of ``level``, heights at most ``highest`` in magnitude and no
    point nearer the equator than ``latitude`` (degrees, ≥ 0).

    The triangle's corners lie within a disc of angular radius ``r``, half the engine tile's
    diagonal (its longitude span shrunk by ``cos(latitude)``); three points of a sphere of radius
    ``ρ`` within such a disc span a plane no deeper than ``ρ·(1 − cos r)`` under the sphere, and
    ``ρ`` is the ellipsoid's largest radius of curvature (``a²/b``) plus ``highest``, where its
    normal sections curve least.  The sag of the surface itself: a steep facet's crossing of the
    normal line moves further (about ``1 + 2·slope²`` times as far), which this leaves out.  So it
    only sizes the engine tiles; the error itself is measured in 3-D afterwards
    (:meth:`_TileMesh.refine`)."""
    side = engine_cells * math.radians(sample_spacing(level))
    half_diagonal = 0.5 * math.hypot(side, side * math.cos(math.radians(latitude)))
    return (LARGEST_CURVATURE_RADIUS + highest) * (1.0 - math.cos(half_diagonal))


def _engine_cells(level, highest, tiles, dem_bounds):
    """The engine tile (cells a side, a divisor of ``TILE_CELLS``) for ``level``: the coarsest
    whose triangles sag (:func:`engine_tile_sag`) at most ``SAG_CELLS`` of a cell, else the
    finest.  The latitude is the nearest the equator of the engine tile rows that hold the DEM's
    cells (one cell beyond its bounds, which the level's averaging reaches): only their
    triangles hold valid cells."""
    spacing = sample_spacing(level)
    most_sag = SAG_CELLS * math.radians(spacing) * WGS84_B
    north = tiles.degrees[3]
    _, south_dem, _, north_dem = dem_bounds
    for cells in ENGINE_TILE_CELLS:
        side = cells * spacing
        top = north - math.floor((north - north_dem - spacing) / side) * side
        bottom = north - (math.floor((north - south_dem + spacing) / side) + 1) * side
        latitude = 0.0 if bottom < 0 < top else min(abs(top), abs(bottom), 90.0)
        if engine_tile_sag(level, cells, highest, latitude) <= most_sag:
            break
    return cells


@dataclass(frozen=True)
class _HeightQuantizer:
    """A level's heights as 0..32767 between ``low`` and ``high`` (float32 values); the tolerance
    the engine refines the level to (its error less half a height step), and the engine tiles the
    level is cut into (``engine_cells`` a side, :func:`_engine_cells`)."""

    low: float
    high: float
    refine_tolerance: float
    engine_cells: int

    @classmethod
    def for_level(cls, dem, error: LevelError, tolerance, tiles):
        low = float(np.nextafter(np.float32(dem.low - 2 * error.error), np.float32(-np.inf)))
        high = float(np.nextafter(np.float32(dem.high + 2 * error.error), np.float32(np.inf)))
        step = (high - low) / QUANTIZED_MAX
        refine = error.error - 0.5 * step - HEIGHT_ROUNDING * max(abs(low), abs(high), 1.0)
        if refine <= 0:
            least = (dem.high - dem.low) / (QUANTIZED_MAX - 4)
            raise InputError(
                f"a tolerance of {tolerance:g} m is below what 16-bit heights can hold over the DEM's "
                f"{dem.high - dem.low:g} m of relief (heights {step:.3g} m apart at level {error.level}): "
                f"use a tolerance above {least:.3g} m"
            )
        return cls(low, high, refine, _engine_cells(error.level, max(abs(low), abs(high)), tiles, dem.bounds))

    @property
    def step(self):
        return (self.high - self.low) / QUANTIZED_MAX

    def quantize(self, z):
        """The 0..32767 heights of elevations ``z``."""
        k = np.rint((z - self.low) / (self.high - self.low) * QUANTIZED_MAX)
        if k.min(initial=0) < 0 or k.max(initial=0) > QUANTIZED_MAX:
            raise InternalError(
                "internal error: a vertex height left the level's height range; please report this with the DEM"
            )
        return k.astype(np.int64)

    def decode(self, k):
        """The elevations of heights ``k`` as a client decodes them."""
        t = k / QUANTIZED_MAX
        return (1.0 - t) * self.low + t * self.high


class _SharedWorkers:
    """The worker pool every level's engine run uses, opened by the first level with tasks for
    more than one worker and closed when the pyramid is written, fails or is cancelled: a local
    worker takes seconds to start (a fresh interpreter importing NumPy, GDAL and numba), a pool a
    level cost more than most levels' tasks."""

    def __init__(self, options):
        self.options, self.pool = options, None

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        if self.pool is not None:
            self.pool.close()
            self.pool = None

    def for_level(self, shape, tile_size):
        """The pool for a level of ``shape`` samples in engine tiles of ``tile_size``: this process
        where one worker does or the tasks are too small for local workers."""
        options = self.options
        count = plan_tiles(shape, options.memory_limit, tile_size, options.workers, bool(options.scheduler))[1]
        if not options.scheduler and (count == 1 or tile_size - 1 < POOLED_ENGINE_CELLS):
            return SerialWorkers()
        if self.pool is None:
            self.pool = open_workers(options.scheduler or None, options.workers or os.cpu_count() or 1)
        return self.pool


def _write_level(source_vrt, dem, tiles, error, heights, options, files, work, workers, progress, is_cancelled):
    """Reproject, simplify (on ``workers``, :class:`_SharedWorkers`) and write one level, then, on
    the ellipsoid, its tiles that are parents of the deeper level's but that the DEM gave no
    triangle; its :class:`LevelResult`."""
    raster = _reproject(source_vrt, dem, tiles, os.path.join(work, f"level_{tiles.level}.tif"), is_cancelled)
    level_source = RasterSource.open(raster)
    level_options = SimplifyOptions(
        heights.refine_tolerance,
        method=options.method,
        nodata_mode=options.nodata_mode,
        outline_tolerance=options.outline_tolerance,
        memory_limit=options.memory_limit,
        tile_size=heights.engine_cells + 1,
        workers=options.workers,
        max_hours=0,
        scheduler=options.scheduler,
    )
    writer = _TileWriter(files, tiles, level_source, error, heights, os.path.join(work, "meshes"), is_cancelled)
    try:
        # A DEM smaller than a cell of a coarse level has no sample there: no tile of the DEM.
        if _has_valid_cell(level_source):
            raster_to_tin(
                level_source,
                level_options,
                sinks=[writer],
                pool=workers.for_level(level_source.shape, level_options.tile_size),
                geographic=True,
                progress=progress,
                is_cancelled=is_cancelled,
            )
    finally:
        os.unlink(raster)
    files.write_ancestors(tiles.level)
    if writer.max_error > error.error:
        raise InternalError(
            f"internal error: level {tiles.level}'s tiles are within {writer.max_error:g} m, above its error of "
            f"{error.error:g} m; please report this with the DEM"
        )
    return LevelResult(
        level=tiles.level,
        error=error.error,
        doubled_error=error.doubled,
        cesium_error=error.cesium,
        refine_tolerance=heights.refine_tolerance,
        engine_cells=heights.engine_cells,
        height_step=heights.step,
        max_error=writer.max_error,
        n_tiles=len(files.available[tiles.level]),
        n_bytes=files.n_bytes[tiles.level],
        n_vertices=writer.n_vertices,
        n_triangles=writer.n_triangles,
        n_ellipsoid_tiles=len(files.ellipsoid[tiles.level]),
        n_added_vertices=writer.n_added,
    )


def _reproject(source_vrt, dem, tiles, path, is_cancelled=None):
    """The level's grid (see the module docstring) as a GeoTIFF at ``path``; ``is_cancelled``
    polled while GDAL warps."""
    from osgeo import gdal

    spacing = sample_spacing(tiles.level)
    west, south, east, north = tiles.degrees
    rows, cols = tiles.shape[0] * TILE_CELLS + 1, tiles.shape[1] * TILE_CELLS + 1
    half = 0.5 * spacing
    options = gdal.WarpOptions(
        format="GTiff",
        dstSRS="EPSG:4326",
        outputBounds=(west - half, south - half, east + half, north + half),
        width=cols,
        height=rows,
        resampleAlg="bilinear" if spacing <= dem.spacing else "average",
        dstNodata=float("nan"),
        outputType=gdal.GDT_Float32,
        creationOptions=["TILED=YES", "BIGTIFF=IF_SAFER"],
        multithread=False,
        callback=lambda *_: 0 if is_cancelled is not None and is_cancelled() else 1,
    )
    with bounded_gdal_cache():
        try:
            dataset = gdal_call(
                lambda: gdal.Warp(path, source_vrt, options=options),
                what=f"cannot reproject the DEM to level {tiles.level}",
            )
        except InputError:
            check_cancelled(is_cancelled)
            raise
        dataset.FlushCache()
        dataset = None
    return path


def _ellipsoid_tile(level, x, y):
    """Tile ``x, y`` of ``level`` on the ellipsoid (height 0): a regular grid, two triangles a cell."""
    count = ELLIPSOID_CELLS + 1
    steps = np.rint(np.arange(count) * QUANTIZED_MAX / ELLIPSOID_CELLS).astype(np.uint16)
    v, u = np.meshgrid(steps, steps, indexing="ij")
    index = np.arange(count * count).reshape(count, count)
    a, b, c, d = index[:-1, :-1], index[:-1, 1:], index[1:, :-1], index[1:, 1:]
    triangles = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    return QuantizedTile(level, x, y, u.ravel(), v.ravel(), np.zeros(count * count, np.uint16), triangles, 0.0, 0.0)


class _TileFiles:
    """The pyramid's tiles, each encoded, gzipped and written to ``{level}/{x}/{y}.terrain`` in the
    staging folder; per level, the tiles written (``available``), those on the ellipsoid and
    their bytes."""

    def __init__(self, folder, normals, metadata, max_zoom):
        self.folder, self.normals, self.metadata, self.max_zoom = folder, normals, metadata, max_zoom
        self.available = {level: set() for level in range(max_zoom + 1)}
        self.ellipsoid = {level: set() for level in range(max_zoom + 1)}
        self.n_bytes = dict.fromkeys(range(max_zoom + 1), 0)

    def write(self, tile, meta):
        """Write ``tile``; ``meta`` is its metadata JSON object (written when the extension is on)."""
        if self.metadata:
            meta = {"level": tile.level, **meta}
            if tile.level % METADATA_AVAILABILITY_LEVELS == 0:
                meta["available"] = self.descendant_ranges(tile.level, tile.x, tile.y)
        data = gzip.compress(encode_tile(tile, self.normals, meta if self.metadata else None), mtime=0)
        path = os.path.join(self.folder, str(tile.level), str(tile.x), f"{tile.y}.terrain")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb") as out:
            out.write(data)
        self.available[tile.level].add((tile.x, tile.y))
        self.n_bytes[tile.level] += len(data)

    def descendant_ranges(self, level, x, y):
        """The ``available`` ranges of tile ``level/x/y``'s descendants, one list for each of the
        next ``METADATA_AVAILABILITY_LEVELS`` levels of the pyramid."""
        out = []
        for below in range(1, min(METADATA_AVAILABILITY_LEVELS, self.max_zoom - level) + 1):
            under = {(i, j) for i, j in self.available[level + below] if (i >> below, j >> below) == (x, y)}
            out.append(available_ranges(under))
        return out

    def write_ancestors(self, level):
        """Write, on the ellipsoid, the tiles of ``level`` that are parents of written tiles (both
        roots at level 0) but are not written; how many."""
        needed = {(x // 2, y // 2) for x, y in self.available.get(level + 1, ())}
        if level == 0:
            needed |= {(0, 0), (1, 0)}
        missing = sorted(needed - self.available[level])
        for x, y in missing:
            self.write(_ellipsoid_tile(level, x, y), {"ellipsoid": True})
        self.ellipsoid[level].update(missing)
        return len(missing)


class _TileWriter:
    """A sink of the engine (:mod:`..tiles.sinks`): the blocks of a terrain tile's engine tiles
    (one, or ``(TILE_CELLS / engine_cells)²`` on a level cut finer), gathered into the terrain
    tile's mesh when the last arrives (a tile some of whose engine tiles have no triangle, when
    the engine is done), refined as Cesium uses it (:meth:`_TileMesh.refine`) and kept in
    ``spill``, a folder; when the engine is done, the border edges a tile's refinement asked to
    split are split in both tiles that share them, at the same cell, and those tiles refined
    again, until none asks; then every tile is written, in the order of its position."""

    def __init__(self, files, tiles, source, error, heights, spill, is_cancelled=None):
        self.files, self.tiles, self.source, self.error, self.heights = files, tiles, source, error, heights
        self.spill, self.is_cancelled = spill, is_cancelled
        self.target = error.error - DRAWN_SLACK
        self.max_error = 0.0
        self.n_vertices = self.n_triangles = self.n_added = 0
        self.per_tile = (TILE_CELLS // heights.engine_cells) ** 2
        self.pending = {}
        self.meshes = set()
        # Border edges to split, in the level's cells ``((row, col), (row, col))``: the cells on
        # them that some tile found beyond the error.
        self.requests = {}

    def __enter__(self):
        os.makedirs(self.spill, exist_ok=True)
        return self

    def __exit__(self, kind, value, traceback):
        try:
            if kind is None:
                for key in sorted(self.pending):
                    self._gather(key)
                self._split_borders()
                for key in sorted(self.meshes):
                    check_cancelled(self.is_cancelled)
                    self._write(key, _TileMesh.load(self._path(key)))
        finally:
            shutil.rmtree(self.spill, ignore_errors=True)
        return False

    def add(self, block):
        if len(block.triangles) == 0:
            return
        cols, rows = grid_positions(self.source.geotransform, block.corners[..., 0], block.corners[..., 1])
        cols, rows = np.rint(cols).astype(np.int64), np.rint(rows).astype(np.int64)
        # All the block's triangles are in one engine tile, so in one terrain tile: the first
        # one's centre says which.
        key = int(rows[0].mean() // TILE_CELLS), int(cols[0].mean() // TILE_CELLS)
        parts = self.pending.setdefault(key, [])
        parts.append((rows, cols, block.corners[..., 2]))
        if len(parts) == self.per_tile:
            self._gather(key)

    def _path(self, key):
        return os.path.join(self.spill, f"{key[0]}_{key[1]}.npz")

    def _grid(self, key):
        """The tile's :class:`_TileGrid`; None when it has no valid cell."""
        top, left = key[0] * TILE_CELLS, key[1] * TILE_CELLS
        z, valid = self.source.read((top, top + TILE_CELLS), (left, left + TILE_CELLS))
        if not valid.any():
            return None
        return _TileGrid.of(z, valid, tile_bounds(self.tiles.level, self.tiles.x0 + key[1], self.tiles.y1 - key[0]))

    def _gather(self, key):
        # The engine tiles in the order of their first triangles' centres, whatever the order the
        # workers finished them in: the same pyramid, byte for byte.
        parts = sorted(self.pending.pop(key), key=lambda part: (part[0][0].mean(), part[1][0].mean()))
        grid = self._grid(key)
        if grid is None:
            return
        rows, cols, z = (np.concatenate([part[k] for part in parts]) for k in range(3))
        keys = (rows * self.source.shape[1] + cols).ravel()
        _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
        top, left = key[0] * TILE_CELLS, key[1] * TILE_CELLS
        mesh = _TileMesh(
            rows.ravel()[first] - top,
            cols.ravel()[first] - left,
            self.heights.quantize(z.ravel()[first]),
            inverse.reshape(-1, 3),
        )
        self._refine(key, mesh, grid)

    def _refine(self, key, mesh, grid):
        top, left = key[0] * TILE_CELLS, key[1] * TILE_CELLS
        for (a, b), cell in mesh.refine(grid, self.heights, self.target).items():
            edge = tuple(sorted(((a[0] + top, a[1] + left), (b[0] + top, b[1] + left))))
            self.requests.setdefault(edge, set()).add((cell[0] + top, cell[1] + left))
        mesh.save(self._path(key))
        self.meshes.add(key)

    def _split_borders(self):
        """Split every border edge asked for, in each tile that has it, at the cell asked for
        nearest the edge's middle, and refine those tiles again; until no tile asks."""
        while self.requests:
            chosen, by_tile = {}, {}
            for (a, b), cells in self.requests.items():
                chosen[(a, b)] = min(
                    cells, key=lambda cell: (abs(2 * cell[0] - a[0] - b[0]) + abs(2 * cell[1] - a[1] - b[1]), cell)
                )
                for key in _tiles_beside(a, b):
                    by_tile.setdefault(key, []).append((a, b))
            self.requests = {}
            for key in sorted(by_tile):
                if key not in self.meshes:
                    continue
                check_cancelled(self.is_cancelled)
                mesh, grid = _TileMesh.load(self._path(key)), self._grid(key)
                top, left = key[0] * TILE_CELLS, key[1] * TILE_CELLS
                for a, b in sorted(by_tile[key]):
                    cell = chosen[(a, b)]
                    mesh.split_border(
                        (a[0] - top, a[1] - left),
                        (b[0] - top, b[1] - left),
                        (cell[0] - top, cell[1] - left),
                        grid,
                        self.heights,
                    )
                self._refine(key, mesh, grid)

    def _write(self, key, mesh):
        i, j = key
        tile = QuantizedTile(
            level=self.tiles.level,
            x=self.tiles.x0 + j,
            y=self.tiles.y1 - i,
            u=(mesh.cols * UV_STEP).astype(np.uint16),
            v=((TILE_CELLS - mesh.rows) * UV_STEP).astype(np.uint16),
            height=mesh.k.astype(np.uint16),
            triangles=mesh.triangles,
            min_height=self.heights.low,
            max_height=self.heights.high,
        )
        bound = float(mesh.error.max(initial=0.0))
        self.max_error = max(self.max_error, bound)
        self.files.write(tile, {"levelError": self.error.error, "maxError": bound})
        self.n_vertices += len(tile.u)
        self.n_triangles += len(tile.triangles)
        self.n_added += mesh.n_added


def _tiles_beside(a, b):
    """The tiles ``(row, column)`` of the level whose border holds the edge from cell ``a`` to
    cell ``b`` (both on one tile boundary): the two on either side of it (outside the level's
    tiles, one is not there)."""
    if a[0] == b[0]:
        column = min(a[1], b[1]) // TILE_CELLS
        return [(a[0] // TILE_CELLS - 1, column), (a[0] // TILE_CELLS, column)]
    row = min(a[0], b[0]) // TILE_CELLS
    return [(row, a[1] // TILE_CELLS - 1), (row, a[1] // TILE_CELLS)]


@dataclass(frozen=True)
class _TileGrid:
    """A terrain tile's window of the level's grid, ``TILE_CELLS + 1`` samples a side from its
    north-west one: elevations and validity (flat), and each sample's ECEF point at its elevation
    and the ellipsoid's normal there; ``bounds`` in degrees."""

    z: np.ndarray
    valid: np.ndarray
    points: np.ndarray
    up: np.ndarray
    bounds: tuple

    @classmethod
    def of(cls, z, valid, bounds):
        lon, lat = _grid_degrees(bounds, *np.divmod(np.arange(z.size), z.shape[1]))
        z, valid = z.ravel(), valid.ravel()
        return cls(z, valid, geodetic_to_ecef(lon, lat, np.where(valid, z, 0.0)), geodetic_up(lon, lat), bounds)


def _grid_degrees(bounds, rows, cols):
    """Longitudes and latitudes of a tile's samples ``rows, cols`` (from its north-west one), as
    a client decodes a vertex there: ``u, v`` over 32767 interpolated between the tile's edges."""
    west, south, east, north = bounds
    u, v = cols * UV_STEP / QUANTIZED_MAX, (TILE_CELLS - rows) * UV_STEP / QUANTIZED_MAX
    return (1.0 - u) * west + u * east, (1.0 - v) * south + v * north


class _TileMesh:
    """A terrain tile's TIN on its :class:`_TileGrid`: vertex ``rows, cols`` (samples from the
    north-west one), quantized heights ``k``, triangles (counter-clockwise in ``u, v``); per
    triangle, its largest ``error`` at a valid sample inside or on it (NaN until measured), that
    sample (``worst``, a flat index of the grid) and whether it waits for a split of the tile's
    border (``waiting``); ``n_added`` vertices added since the engine."""

    FIELDS = ("rows", "cols", "k", "triangles", "error", "worst", "waiting", "n_added")

    def __init__(self, rows, cols, k, triangles, error=None, worst=None, waiting=None, n_added=0):
        self.rows, self.cols, self.k = (np.asarray(values, np.int64) for values in (rows, cols, k))
        self.triangles = np.asarray(triangles, np.int64).reshape(-1, 3)
        m = len(self.triangles)
        self.error = np.full(m, np.nan) if error is None else error
        self.worst = np.zeros(m, np.int64) if worst is None else worst
        self.waiting = np.zeros(m, bool) if waiting is None else waiting
        self.n_added = int(n_added)
        self.added = []

    def save(self, path):
        np.savez(path, **{name: getattr(self, name) for name in self.FIELDS})

    @classmethod
    def load(cls, path):
        with np.load(path) as data:
            return cls(*(data[name] for name in cls.FIELDS))

    def measure(self, ids, grid, heights):
        """Measure triangles ``ids``: at every valid sample inside or on one, the larger of the
        distance from its elevation to the heights interpolated in ``u, v`` (Cesium's
        ``interpolateHeight``, which its height queries use) and to the triangle drawn flat in ECEF
        along the ellipsoid's normal there (where the normal line ``P + t·n`` meets the plane
        ``m·X = m·C₀``, ``t = m·(C₀ − P) / m·n``): what Cesium draws."""
        self.error[ids], self.worst[ids] = 0.0, -1
        if not len(ids):
            return
        height = heights.decode(self.k)
        lon, lat = _grid_degrees(grid.bounds, self.rows, self.cols)
        points = geodetic_to_ecef(lon, lat, height)
        corners = self.triangles[ids]
        origin = points[corners[:, 0]]
        plane = np.cross(points[corners[:, 1]] - origin, points[corners[:, 2]] - origin)
        side = TILE_CELLS + 1
        for triangle, cell, surface in tin_at_cells(self.cols, self.rows, height, corners, (side, side)):
            keep = grid.valid[cell]
            triangle, cell, surface = triangle[keep], cell[keep], surface[keep]
            m = plane[triangle]
            with np.errstate(divide="ignore", invalid="ignore"):
                drawn = ((origin[triangle] - grid.points[cell]) * m).sum(axis=1) / (grid.up[cell] * m).sum(axis=1)
            error = np.fmax(np.abs(surface - grid.z[cell]), np.where(np.isfinite(drawn), np.abs(drawn), np.inf))
            order = np.lexsort((-error, triangle))
            first = order[np.flatnonzero(np.diff(triangle[order], prepend=-1))]
            where = ids[triangle[first]]
            better = error[first] > self.error[where]
            self.error[where[better]], self.worst[where[better]] = error[first][better], cell[first][better]

    def refine(self, grid, heights, target):
        """Split the triangles beyond ``target`` at their worst sample (a new vertex at its
        elevation: the triangle in three, or, on an edge, it and the triangle beyond in two each)
        until none is, but those whose worst sample is on an edge on the tile's border: those
        wait, and are returned as ``{(a, b): sample}`` (the edge's ends, ``(row, col)``), to be
        split with the neighbour that shares the edge (:meth:`split_border`).

        It ends: each split makes a valid sample a vertex, where the error is the height's
        rounding; a triangle holding no sample but its corners (half a cell) holds no error."""
        requests = {}
        while True:
            self.measure(np.flatnonzero(np.isnan(self.error)), grid, heights)
            failing = np.flatnonzero((self.error > target) & ~self.waiting)
            if not len(failing):
                return requests
            edges = _EdgeIndex(self.triangles)
            split, new = np.zeros(len(self.triangles), bool), []
            for t in failing[np.argsort(-self.error[failing], kind="stable")].tolist():
                if split[t]:
                    continue
                cell = divmod(int(self.worst[t]), TILE_CELLS + 1)
                edge = self._edge_at(t, cell)
                if edge is None:
                    p = self._add_vertex(cell, grid, heights)
                    a, b, c = self.triangles[t].tolist()
                    new += [(a, b, p), (b, c, p), (c, a, p)]
                    split[t] = True
                    continue
                a, b = edge
                if self._on_border(a, b):
                    requests[self._cells(a, b)] = cell
                    self.waiting[t] = True
                    continue
                other = edges.other(t, a, b)
                if other >= 0 and split[other]:
                    continue
                p = self._add_vertex(cell, grid, heights)
                for u in (t, other) if other >= 0 else (t,):
                    new += self._halves(u, p, a, b)
                    split[u] = True
            self._replace(split, new)

    def split_border(self, a, b, cell, grid, heights):
        """Split the tile's edge from sample ``a`` to ``b`` (``(row, col)``) at ``cell`` between
        them, if a triangle of the tile has it."""
        ids = [np.flatnonzero((self.rows == r) & (self.cols == c)) for r, c in (a, b)]
        if not (len(ids[0]) and len(ids[1])):
            return
        a, b = int(ids[0][0]), int(ids[1][0])
        t = _EdgeIndex(self.triangles).other(-1, a, b)
        if t < 0:
            return
        split = np.zeros(len(self.triangles), bool)
        split[t] = True
        self._replace(split, self._halves(t, self._add_vertex(cell, grid, heights), a, b))

    def _edge_at(self, t, cell):
        """The edge ``(a, b)`` of triangle ``t`` the sample ``cell`` is on, None if it is inside
        (exact, in whole samples)."""
        corners = self.triangles[t].tolist()
        if any((self.rows[v], self.cols[v]) == cell for v in corners):
            raise InternalError(
                "internal error: a terrain tile's vertex is beyond the level's error; please report this with the DEM"
            )
        for a, b in zip(corners, corners[1:] + corners[:1]):
            if (self.cols[b] - self.cols[a]) * (cell[0] - self.rows[a]) == (self.rows[b] - self.rows[a]) * (
                cell[1] - self.cols[a]
            ):
                return a, b
        return None

    def _on_border(self, a, b):
        rows, cols = self.rows, self.cols
        return (rows[a] == rows[b] and rows[a] in (0, TILE_CELLS)) or (
            cols[a] == cols[b] and cols[a] in (0, TILE_CELLS)
        )

    def _cells(self, a, b):
        return (int(self.rows[a]), int(self.cols[a])), (int(self.rows[b]), int(self.cols[b]))

    def _add_vertex(self, cell, grid, heights):
        """A vertex at sample ``cell``, at its elevation; kept aside until :meth:`_replace`."""
        row, col = cell
        k = heights.quantize(grid.z[row * (TILE_CELLS + 1) + col : row * (TILE_CELLS + 1) + col + 1])[0]
        self.added.append((row, col, k))
        self.n_added += 1
        return len(self.rows) + len(self.added) - 1

    def _halves(self, t, p, a, b):
        """Triangle ``t`` split at ``p`` on its edge between ``a`` and ``b``, turning as ``t``."""
        corners = self.triangles[t].tolist()
        i = next(i for i in range(3) if {corners[i], corners[(i + 1) % 3]} == {a, b})
        first, second, third = corners[i], corners[(i + 1) % 3], corners[(i + 2) % 3]
        return [(first, p, third), (p, second, third)]

    def _replace(self, split, new):
        """The triangles ``split`` replaced by ``new``, with the vertices added meanwhile."""
        if self.added:
            rows, cols, k = np.array(self.added, np.int64).T
            self.rows, self.cols, self.k = (
                np.concatenate(pair) for pair in ((self.rows, rows), (self.cols, cols), (self.k, k))
            )
            self.added = []
        keep = ~split
        self.triangles = np.concatenate([self.triangles[keep], np.array(new, np.int64).reshape(-1, 3)])
        self.error = np.concatenate([self.error[keep], np.full(len(new), np.nan)])
        self.worst = np.concatenate([self.worst[keep], np.zeros(len(new), np.int64)])
        self.waiting = np.concatenate([self.waiting[keep], np.zeros(len(new), bool)])


class _EdgeIndex:
    """The triangles on each edge of a mesh, looked up by the edge's two vertices."""

    def __init__(self, triangles):
        a, b = triangles, np.roll(triangles, -1, axis=1)
        self.n = int(triangles.max(initial=0)) + 1
        keys = (np.minimum(a, b) * self.n + np.maximum(a, b)).ravel()
        self.order = np.argsort(keys, kind="stable")
        self.keys = keys[self.order]

    def other(self, t, a, b):
        """A triangle other than ``t`` with the edge between vertices ``a`` and ``b``, -1 if none."""
        key = min(a, b) * self.n + max(a, b)
        start, stop = np.searchsorted(self.keys, [key, key + 1])
        for triangle in (self.order[start:stop] // 3).tolist():
            if triangle != t:
                return triangle
        return -1


def _write_layer_json(folder, dem, tolerance, min_zoom, max_zoom, levels, files):
    extensions = (["octvertexnormals"] if files.normals else []) + (["metadata"] if files.metadata else [])
    layer = {
        "tilejson": "2.1.0",
        "name": os.path.splitext(os.path.basename(dem.source.path))[0],
        "description": f"DEM Simplifier terrain within {tolerance:g} m at level {max_zoom}",
        "version": "1.0.0",
        "format": "quantized-mesh-1.0",
        "attribution": "",
        "scheme": "tms",
        "projection": "EPSG:4326",
        "tiles": ["{z}/{x}/{y}.terrain?v={version}"],
        "bounds": list(dem.bounds),
        "minzoom": min_zoom,
        "maxzoom": max_zoom,
        "available": [available_ranges(files.available[level]) for level in range(max_zoom + 1)],
        "extensions": extensions,
        "metadata": {
            "tolerance": tolerance,
            "levels": [
                {
                    "level": level.level,
                    "error": level.error,
                    "doubledError": level.doubled_error,
                    "cesiumGeometricError": level.cesium_error,
                    "maxError": level.max_error,
                    "engineTileCells": level.engine_cells,
                    "addedVertices": level.n_added_vertices,
                    "heightStep": level.height_step,
                    "tiles": level.n_tiles,
                }
                for level in levels
            ],
            "ellipsoidTiles": [len(files.ellipsoid[level]) for level in range(max_zoom + 1)],
        },
    }
    if files.metadata:
        # Cesium reads the tiles' metadata only with this, and then their availability (see above).
        layer["metadataAvailability"] = METADATA_AVAILABILITY_LEVELS
    with open(os.path.join(folder, "layer.json"), "w", encoding="utf-8") as out:
        json.dump(layer, out, indent=1)


def _replaces_a_pyramid(folder):
    """Refuse to replace a folder that holds other files than a pyramid (``layer.json``)."""
    if not os.path.isfile(os.path.join(folder, "layer.json")):
        raise OutputError(f"{folder} holds other files than a terrain pyramid: give a new or empty folder")
