"""``dem-simplifier remove-extrema``: fewest pits and/or peaks within the DEM's uncertainty, as the
Processing algorithm "Remove pits and peaks within uncertainty" (``demsimplifier:removeextrema``)
chooses them (:func:`..realism.raster.remove_extrema`), written as a GeoTIFF on the DEM's grid."""

import math

import numpy as np

from ..choices import choice_keys
from ..outputs import OutputSet, check_geotiff_path, refuse_overlapping_outputs, write_geotiff
from ..realism.intervals import constant_intervals, grid_uncertainty_intervals
from ..realism.raster import CONNECTIVITIES, MODES, remove_extrema
from ..sampling import open_raster
from ..styles import ELEVATION_STYLE, write_style_beside
from ..tiles.source import RasterSource
from .arguments import add_dem_arguments, open_dem, parameter_default, read_grid


def add_parser(subparsers, parents):
    parser = subparsers.add_parser(
        "remove-extrema",
        parents=parents,
        help="fewest pits and peaks, no cell moved beyond its uncertainty",
        description="Remove spurious pits and/or peaks from a DEM without moving any cell outside its uncertainty: "
        "every elevation is known only to lie within ± the uncertainty, and the output is a surface inside those "
        "intervals with as few local minima and/or maxima as possible (the fewest possible for pits alone or "
        "peaks alone). As the QGIS algorithm demsimplifier:removeextrema.",
    )
    add_dem_arguments(parser)
    uncertainty = parser.add_mutually_exclusive_group(required=True)
    uncertainty.add_argument(
        "-u",
        "--uncertainty",
        type=float,
        metavar="PLUS_MINUS",
        help="every elevation lies within ± this value (z units, >= 0) of the DEM's, and the result stays inside",
    )
    uncertainty.add_argument(
        "--uncertainty-raster",
        metavar="RASTER",
        help="a raster on the DEM's grid whose band 1 holds each cell's ± (>= 0), in place of -u",
    )
    parser.add_argument(
        "--mode",
        choices=choice_keys(MODES),
        default=parameter_default(remove_extrema, "mode"),
        help="remove the local minima (pits), the local maxima (peaks), or both (default: %(default)s)",
    )
    parser.add_argument(
        "--connectivity",
        type=int,
        choices=choice_keys(CONNECTIVITIES),
        default=parameter_default(remove_extrema, "connectivity"),
        help="8: cells sharing a side or a corner are neighbours; 4: sides only (default: %(default)s)",
    )
    parser.add_argument(
        "--boundary-drains",
        action="store_true",
        default=parameter_default(remove_extrema, "boundary_drains"),
        help="plateaus touching the raster's edge or nodata drain and count neither as pits nor as peaks "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--no-boundary-drains", dest="boundary_drains", action="store_false", help="the edge and nodata do not drain"
    )
    parser.add_argument(
        "-o",
        "--output",
        metavar="REALISTIC.tif",
        required=True,
        help="the chosen DEM, a GeoTIFF on the same grid, CRS and nodata, Float32 (Float64 if the input is)",
    )
    parser.set_defaults(run=run)


def run(args, console, is_cancelled):
    """Choose the elevations as ``args`` say; returns the results of ``demsimplifier:removeextrema``."""
    from osgeo import gdal

    source = open_dem(args)
    check_geotiff_path(args.output)  # before the work
    inputs = [(args.dem, None, "the DEM")]
    if args.uncertainty_raster:
        inputs.append((args.uncertainty_raster, None, "--uncertainty-raster"))
    refuse_overlapping_outputs(inputs, [(args.output, None, "--output")])
    grid = read_grid(source)
    if args.uncertainty_raster:
        intervals = grid_uncertainty_intervals(grid, read_grid(RasterSource.open(args.uncertainty_raster, 1)))
    else:
        intervals = constant_intervals(grid.z, args.uncertainty)
    dataset = open_raster(args.dem)  # kept while its band is read: GDAL 3.10 refuses a band of a freed dataset
    wide = dataset.GetRasterBand(args.band).DataType == gdal.GDT_Float64
    dataset = None
    dtype = np.float64 if wide else np.float32

    console.step("choosing elevations")
    result = remove_extrema(
        grid,
        intervals,
        args.mode,
        args.connectivity,
        args.boundary_drains,
        dtype,
        progress=console.progress,
        is_cancelled=is_cancelled,
    )
    # The input's nodata value when it has a finite one, else NaN: the output's voids stay voids.
    nodata = source.nodata if source.nodata is not None and math.isfinite(source.nodata) else math.nan
    with OutputSet() as staged:
        values = np.where(grid.valid, result.z, np.nan)
        write_geotiff(
            args.output, values, grid.geotransform, source.crs_wkt, nodata=nodata, dtype=dtype, outputs=staged
        )
        write_style_beside(staged, args.output, ELEVATION_STYLE, result.value_range(grid.valid))
    console.note(
        f"Pits {result.pits_before} → {result.pits_after}, peaks {result.peaks_before} → {result.peaks_after} "
        f"({args.connectivity}-connected); {result.cells_changed} cells changed, by at most {result.max_change:g}."
    )
    return {"OUTPUT": args.output, **result.named_results()}
