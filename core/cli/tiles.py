"""``dem-simplifier tiles``: a DEM to a pyramid of Cesium quantized-mesh terrain tiles, as the
Processing algorithm "DEM to Cesium terrain tiles" (``demsimplifier:terraintiles``) writes it
(:func:`..terrain_tiles.write_pyramid`), into a folder written whole when the run succeeds."""

import argparse

from ..choices import choice_keys
from ..dem_options import NODATA_MODE
from ..outputs import refuse_overlapping_outputs
from ..terrain_tiles import write_pyramid
from .arguments import add_dem_arguments, open_dem, parameter_default


def add_parser(subparsers, parents):
    parser = subparsers.add_parser(
        "tiles",
        parents=parents,
        help="a DEM to Cesium terrain tiles within ε, without cracks",
        description="Write a DEM band as a pyramid of Cesium quantized-mesh-1.0 terrain tiles (geographic tiling, "
        "EPSG:4326, TMS) with its layer.json: each tile's TIN is within its level's error of every valid cell it "
        "covers (ε at the maximum zoom, doubled at each level up), and neighbouring tiles share their border "
        "vertices exactly. Tiles entirely in nodata are not written. As the QGIS algorithm "
        "demsimplifier:terraintiles.",
    )
    add_dem_arguments(parser)
    parser.add_argument(
        "-e",
        "--tolerance",
        type=float,
        required=True,
        metavar="EPS",
        help="ε: the largest vertical error of the most detailed tiles, in metres (the DEM's z units); greater than 0",
    )
    parser.add_argument(
        "-o",
        "--output",
        metavar="FOLDER",
        required=True,
        help="the pyramid's folder: layer.json and ZOOM/X/Y.terrain, gzipped (serve them with Content-Encoding: "
        "gzip); what it held is replaced when the run succeeds",
    )
    levels = parser.add_argument_group("levels and tiles")
    levels.add_argument(
        "--min-zoom",
        type=int,
        metavar="LEVEL",
        default=parameter_default(write_pyramid, "min_zoom"),
        help="the coarsest level made from the DEM; below it only its tiles' ancestors, on the ellipsoid "
        "(default: %(default)s)",
    )
    levels.add_argument(
        "--max-zoom",
        type=int,
        metavar="LEVEL",
        help="the most detailed level written, where the error is ε (default: the level whose tile spacing matches "
        "the DEM's cell size)",
    )
    levels.add_argument(
        "--nodata-mode",
        choices=choice_keys(NODATA_MODE),
        default=parameter_default(write_pyramid, "nodata_mode"),
        help="what the triangles of a tile partly on nodata do: fill (give nodata cells the nearest valid heights, "
        "as Cesium draws no globe where a tile has no triangle), outline (cover nodata cells next to valid ones) or "
        "holes (exact holes) (default: %(default)s)",
    )
    levels.add_argument(
        "--normals",
        action=argparse.BooleanOptionalAction,
        default=parameter_default(write_pyramid, "normals"),
        help="write oct-encoded vertex normals (the octvertexnormals extension), for lighting (default: %(default)s)",
    )
    levels.add_argument(
        "--metadata",
        action=argparse.BooleanOptionalAction,
        default=parameter_default(write_pyramid, "metadata"),
        help="write the metadata extension (each tile's level and error, as JSON) (default: %(default)s)",
    )
    run = parser.add_argument_group("memory and processes")
    run.add_argument(
        "--memory-limit",
        type=float,
        metavar="MIB",
        default=parameter_default(write_pyramid, "memory_limit"),
        help="MiB the run may use, 0 for three quarters of the memory available (default: %(default)s)",
    )
    run.add_argument(
        "--workers",
        type=int,
        metavar="N",
        default=parameter_default(write_pyramid, "workers"),
        help="processes that make tiles at once, 0 for every core, 1 for this process (default: %(default)s)",
    )
    run.add_argument(
        "--dask-scheduler",
        metavar="ADDRESS",
        default=parameter_default(write_pyramid, "scheduler"),
        help="a Dask scheduler (tcp://host:8786) to make every level's tiles on; it needs dask.distributed here, and "
        "the scheduler and every worker need dem_simplifier installed, of this version (pip install "
        "dem-simplifier[dask]), and must reach the levels' rasters, written beside --output (a shared folder)",
    )
    parser.set_defaults(run=run_tiles)


def run_tiles(args, console, is_cancelled):
    """Write the pyramid as ``args`` say; returns the results of ``demsimplifier:terraintiles``."""
    source = open_dem(args)
    refuse_overlapping_outputs([(args.dem, None, "the DEM")], [(args.output, None, "--output")])
    console.step("writing terrain tiles")
    pyramid = write_pyramid(
        source,
        args.output,
        args.tolerance,
        min_zoom=args.min_zoom,
        max_zoom=args.max_zoom,
        nodata_mode=args.nodata_mode,
        normals=args.normals,
        metadata=args.metadata,
        memory_limit=args.memory_limit,
        workers=args.workers,
        scheduler=args.dask_scheduler,
        progress=console.progress,
        is_cancelled=is_cancelled,
        log=lambda line: console.note(f"terrain tiles: {line}"),
    )
    console.note(f"{pyramid.n_tiles} tiles of levels {pyramid.min_zoom} to {pyramid.max_zoom} in {pyramid.folder}")
    return {
        "OUTPUT": args.output,
        "TILE_COUNT": pyramid.n_tiles,
        "LEVELS": len(pyramid.levels),
        "BYTES": pyramid.n_bytes,
    }
