"""A DEM to a Cesium quantized-mesh-1.0 terrain pyramid within a stated error per level:
:func:`write_pyramid`.

Levels are made from ``max_zoom`` down to ``min_zoom`` (the deepest first), each in four steps:

1. the DEM is reprojected by GDAL to EPSG:4326 (heights in metres, nodata kept) on the level's
   grid (:mod:`.scheme`): ``TILE_CELLS`` cells a tile, cell centres on every tile boundary, over
   the tiles that meet the DEM (both root tiles at level 0), into a temporary GeoTIFF; bilinear
   where the level's samples are denser than the DEM's, averaged where sparser;
2. that raster is simplified by the tiled engine (:func:`..tiles.raster_tin.raster_to_tin`) with
   one engine tile per terrain tile, or, on the coarse levels, 31 × 31 or 7 × 7 of them (217 =
   7 · 31), so that the tile boundaries are engine seams: two neighbouring tiles have exactly the
   same border vertices, at the same heights, and the engine's memory limit, workers and
   independent checks apply as for ``simplifydem``;
3. the tolerance given to the engine is the level's error less its *sag allowance* and half the
   height quantum.  Cesium draws each triangle flat between its vertices in 3-D (ECEF), so a
   triangle spanning θ of arc sits up to about R·θ²/8 under the heights the engine interpolated
   in longitude and latitude: kilometres on a coarse level's tile.  Bounding each triangle by the
   engine tile that holds it bounds that sag (:func:`sag_allowance`); each level takes the
   coarsest engine tile whose allowance is at most a quarter of its error (more engine tiles
   put more vertices on their seams).  Why so: the sag depends on a triangle's size, which the
   engine does not know while refining, so it cannot be folded into the heights it is given,
   but its extent can be bounded before.  The allowance bounds the surface's sag, not the
   further shift of a steep facet (see :func:`sag_allowance`).  Heights
   are quantized on one range for the whole level (the DEM's lowest and highest values widened by
   twice the level's error, stored as float32 as the header stores them), so a shared border
   vertex quantizes to the same integer in both tiles and decodes bit for bit alike; a range per
   tile would decode it differently on each side.  Rounding moves a vertex at most half a quantum,
   and a point inside a triangle at most as much, so the decoded tile keeps within the level's
   error (measured: engine error plus the largest vertex rounding, checked against it);
4. every tile with a triangle and a valid cell is encoded (:mod:`.quantized_mesh`), gzipped and
   written to ``{level}/{x}/{y}.terrain`` as it arrives; ``u, v`` are exact multiples of
   ``UV_STEP``, border vertices at 0 or 32767 on their edge; then the level's missing parents
   of the deeper level's tiles (below).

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
the TIN as Cesium draws it, flat triangles in 3-D, along the ellipsoid's normal (``layer.json``
states each level's ``sagAllowance`` and ``engineTileCells``); nodata as ``nodata_mode`` says
(*fill* by default: Cesium draws no globe where a tile has no triangle, so a tile only partly on
the DEM is filled with the nearest valid heights rather than left with a hole; the cells beyond
the DEM's extent are filled so too, its edge heights stretched in fans across the rest of an edge
tile, as the engine's fill does not tell them from voids inside the DEM).
"""

import gzip
import json
import math
import os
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
from ..tiles.raster_tin import PROCESS_BYTES, plan_tiles, raster_to_tin
from ..tiles.source import RasterSource, bounded_gdal_cache
from .quantized_mesh import QuantizedTile, encode_tile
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
# The share of a level's error the coarsest engine tile's sag allowance may take.
SAG_SHARE = 0.25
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
        What the TINs were refined to: ``error`` less ``sag_allowance`` and half ``height_step``.
    engine_cells : int
        Cells a side of the engine tiles the level's terrain tiles are cut into.
    sag_allowance : float
        The most a triangle of such an engine tile drawn flat in 3-D can lie from its heights
        interpolated in longitude and latitude, metres (:func:`sag_allowance`).
    height_step : float
        The height quantum of the level, metres.
    max_error : float
        Bound on the decoded tiles' error: the engine's largest error plus the largest rounding
        of a vertex height plus ``sag_allowance``.
    n_tiles, n_bytes, n_vertices, n_triangles : int
        Tiles written (gzipped bytes) and their vertices and triangles.
    n_ellipsoid_tiles : int
        Of ``n_tiles``, the ancestors the DEM gives no triangle at this level: the ellipsoid.
    """

    level: int
    error: float
    doubled_error: float
    cesium_error: float
    refine_tolerance: float
    engine_cells: int
    sag_allowance: float
    height_step: float
    max_error: float
    n_tiles: int
    n_bytes: int
    n_vertices: int
    n_triangles: int
    n_ellipsoid_tiles: int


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


def sag_allowance(level, engine_cells, highest, latitude):
    """Metres: how far below its heights interpolated in longitude and latitude a triangle drawn
    flat in 3-D, as Cesium draws it, can lie, for a triangle within an engine tile of
    ``engine_cells`` cells a side of ``level``, heights at most ``highest`` in magnitude and no
    point nearer the equator than ``latitude`` (degrees, ≥ 0).

    The triangle's corners lie within a disc of angular radius ``r``, half the engine tile's
    diagonal (its longitude span shrunk by ``cos(latitude)``); three points of a sphere of radius
    ``ρ`` within such a disc span a plane no deeper than ``ρ·(1 − cos r)`` under the sphere, and
    ``ρ`` is the ellipsoid's largest radius of curvature (``a²/b``) plus ``highest``, where its
    normal sections curve least.  A bound on the sag of the surface itself; a steep facet's
    crossing of the normal line moves further (by ``√(1 + slope²)`` and, for heights ``Δh``
    apart, up to ``Δh²/(4R)``), which this does not cover."""
    side = engine_cells * math.radians(sample_spacing(level))
    half_diagonal = 0.5 * math.hypot(side, side * math.cos(math.radians(latitude)))
    return (LARGEST_CURVATURE_RADIUS + highest) * (1.0 - math.cos(half_diagonal))


def _engine_cells(level, error, highest, tiles, dem_bounds):
    """The engine tile (cells a side, a divisor of ``TILE_CELLS``) for ``level`` and its sag
    allowance: the coarsest whose allowance is at most ``SAG_SHARE`` of ``error``, else the
    finest.  The latitude is the nearest the equator of the engine tile rows that hold the DEM's
    cells (one cell beyond its bounds, which the level's averaging reaches): only their
    triangles hold valid cells."""
    spacing = sample_spacing(level)
    north = tiles.degrees[3]
    _, south_dem, _, north_dem = dem_bounds
    for cells in ENGINE_TILE_CELLS:
        side = cells * spacing
        top = north - math.floor((north - north_dem - spacing) / side) * side
        bottom = north - (math.floor((north - south_dem + spacing) / side) + 1) * side
        latitude = 0.0 if bottom < 0 < top else min(abs(top), abs(bottom), 90.0)
        allowance = sag_allowance(level, cells, highest, latitude)
        if allowance <= SAG_SHARE * error:
            break
    return cells, allowance


@dataclass(frozen=True)
class _HeightQuantizer:
    """A level's heights as 0..32767 between ``low`` and ``high`` (float32 values); the engine
    tiles the level is cut into (``engine_cells`` a side), their ``sag_allowance``, and whether
    the level's error holds it above the height rounding (``sag_fits``)."""

    low: float
    high: float
    refine_tolerance: float
    engine_cells: int
    sag_allowance: float
    sag_fits: bool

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
        cells, sag = _engine_cells(error.level, error.error, max(abs(low), abs(high)), tiles, dem.bounds)
        # A level the sag leaves nothing is refused by check_sag, if it has a valid cell at all.
        return cls(low, high, refine - sag if sag < refine else refine, cells, sag, sag < refine)

    def check_sag(self, error: LevelError):
        """InputError if the level's error leaves the engine nothing above its sag allowance
        (called for a level with a valid cell: one without is the ellipsoid, and states no error)."""
        if not self.sag_fits:
            raise InputError(
                f"level {error.level}'s error of {error.error:.3g} m is not above the {self.sag_allowance:.3g} m a "
                f"triangle of {self.engine_cells} of its cells can sink under the ellipsoid's curve: raise the "
                f"tolerance (so that level {error.level}'s error is above "
                f"{error.error - self.refine_tolerance + self.sag_allowance:.3g} m) or the minimum zoom above "
                f"{error.level}"
            )

    @property
    def step(self):
        return (self.high - self.low) / QUANTIZED_MAX

    def quantize(self, z):
        """``(heights, largest rounding)`` of elevations ``z``."""
        k = np.rint((z - self.low) / (self.high - self.low) * QUANTIZED_MAX)
        if k.min(initial=0) < 0 or k.max(initial=0) > QUANTIZED_MAX:
            raise InternalError(
                "internal error: a vertex height left the level's height range; please report this with the DEM"
            )
        t = k / QUANTIZED_MAX
        decoded = (1.0 - t) * self.low + t * self.high
        return k.astype(np.uint16), float(np.abs(decoded - z).max(initial=0.0))


def _write_level(source_vrt, dem, tiles, error, heights, options, files, work, progress, is_cancelled):
    """Reproject, simplify and write one level, then, on the ellipsoid, its tiles that are parents
    of the deeper level's but that the DEM gave no triangle; its :class:`LevelResult`."""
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
    writer = _TileWriter(files, tiles, level_source, error, heights)
    max_error = 0.0
    try:
        # A DEM smaller than a cell of a coarse level has no sample there: no tile of the DEM.
        if _has_valid_cell(level_source):
            heights.check_sag(error)
            run = raster_to_tin(
                level_source,
                level_options,
                sinks=[writer],
                geographic=True,
                progress=progress,
                is_cancelled=is_cancelled,
            )
            max_error = run.max_error + writer.rounding + heights.sag_allowance
    finally:
        os.unlink(raster)
    files.write_ancestors(tiles.level)
    if max_error > error.error:
        raise InternalError(
            f"internal error: level {tiles.level}'s tiles are within {max_error:g} m, above its error of "
            f"{error.error:g} m; please report this with the DEM"
        )
    return LevelResult(
        level=tiles.level,
        error=error.error,
        doubled_error=error.doubled,
        cesium_error=error.cesium,
        refine_tolerance=heights.refine_tolerance,
        engine_cells=heights.engine_cells,
        sag_allowance=heights.sag_allowance,
        height_step=heights.step,
        max_error=max_error,
        n_tiles=len(files.available[tiles.level]),
        n_bytes=files.n_bytes[tiles.level],
        n_vertices=writer.n_vertices,
        n_triangles=writer.n_triangles,
        n_ellipsoid_tiles=len(files.ellipsoid[tiles.level]),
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
    (one, or ``(TILE_CELLS / engine_cells)²`` on a level cut finer), gathered and written as the
    terrain tile when the last arrives; a tile some of whose engine tiles have no triangle, when
    the level is done."""

    def __init__(self, files, tiles, source, error, heights):
        self.files, self.tiles, self.source, self.error, self.heights = files, tiles, source, error, heights
        self.rounding = 0.0
        self.n_vertices = self.n_triangles = 0
        self.per_tile = (TILE_CELLS // heights.engine_cells) ** 2
        self.pending = {}

    def __enter__(self):
        return self

    def __exit__(self, kind, value, traceback):
        if kind is None:
            for key in sorted(self.pending):
                self._write(key)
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
        parts.append((rows, cols, block.corners[..., 2], float(block.max_error.max(initial=0.0))))
        if len(parts) == self.per_tile:
            self._write(key)

    def _write(self, key):
        # The engine tiles in the order of their first triangles' centres, whatever the order the
        # workers finished them in: the same pyramid, byte for byte.
        parts = sorted(self.pending.pop(key), key=lambda part: (part[0][0].mean(), part[1][0].mean()))
        rows, cols, z = (np.concatenate([part[k] for part in parts]) for k in range(3))
        i, j = key
        top, left = i * TILE_CELLS, j * TILE_CELLS
        _, valid = self.source.read((top, top + TILE_CELLS), (left, left + TILE_CELLS))
        if not valid.any():
            return
        keys = (rows * self.source.shape[1] + cols).ravel()
        _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
        vertex_rows, vertex_cols = rows.ravel()[first], cols.ravel()[first]
        height, rounding = self.heights.quantize(z.ravel()[first])
        self.rounding = max(self.rounding, rounding)
        tile = QuantizedTile(
            level=self.tiles.level,
            x=self.tiles.x0 + j,
            y=self.tiles.y1 - i,
            u=((vertex_cols - left) * UV_STEP).astype(np.uint16),
            v=((top + TILE_CELLS - vertex_rows) * UV_STEP).astype(np.uint16),
            height=height,
            triangles=inverse.reshape(-1, 3).astype(np.int64),
            min_height=self.heights.low,
            max_height=self.heights.high,
        )
        bound = max(part[3] for part in parts) + rounding + self.heights.sag_allowance
        self.files.write(tile, {"levelError": self.error.error, "maxError": bound})
        self.n_vertices += len(tile.u)
        self.n_triangles += len(tile.triangles)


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
                    "sagAllowance": level.sag_allowance,
                    "engineTileCells": level.engine_cells,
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
