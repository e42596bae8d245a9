"""``dem-simplifier report``: how far any TIN is from a DEM at every valid cell centre, as the
Processing algorithm "TIN error report" (``demsimplifier:tinerror``) measures it.

The triangles are read through OGR (:mod:`..report.triangles`), reprojected to the DEM's CRS,
and measured by the independent evaluator (:func:`..report.measure_tin`); the error raster and the
HTML report are staged and moved into place together.
"""

import math
import os

from ..dem_options import check_tolerance
from ..outputs import OutputSet, check_geotiff_path, refuse_overlapping_outputs, write_geotiff
from ..report import measurable_tin, measure_tin, write_report
from ..report.html import MISSING_MATPLOTLIB
from ..report.triangles import read_triangle_corners
from ..styles import ERROR_STYLE, write_style_beside
from .arguments import add_dem_arguments, is_geographic, open_dem, read_grid


def add_parser(subparsers, parents):
    parser = subparsers.add_parser(
        "report",
        parents=parents,
        help="the error of any TIN against a DEM at every valid cell",
        description="Measure how far a TIN is from a DEM at every valid cell centre, whichever tool made the TIN: "
        "its triangles are rasterized afresh onto the DEM's cell centres by the independent evaluator; a TIN in "
        "another CRS than the DEM is reprojected to the DEM's. As the QGIS algorithm demsimplifier:tinerror.",
    )
    add_dem_arguments(parser, help="the reference elevation raster; its nodata cells are not measured")
    parser.add_argument(
        "tin",
        metavar="TIN",
        help="the triangles: a vector file of PolygonZ, MultiPolygonZ or TIN features, FILE or "
        "FILE|layername=LAYER; parts that are not triangles are counted in NON_TRIANGLES",
    )
    parser.add_argument(
        "-e",
        "--tolerance",
        type=float,
        metavar="EPS",
        help="ε to judge the TIN by: the notes and the HTML report say whether every valid cell is within it",
    )
    parser.add_argument(
        "-o",
        "--output",
        metavar="ERROR.tif",
        required=True,
        help="the error raster: TIN − DEM at every valid cell centre, on the DEM's grid, Float32 GeoTIFF, nodata "
        "where the cell is nodata or outside every triangle",
    )
    parser.add_argument(
        "--html",
        metavar="REPORT.html",
        help="a single HTML file: hillshades, the error map and histogram, the wireframe and the numbers (the "
        "pictures need matplotlib)",
    )
    parser.set_defaults(run=run)


def run(args, console, is_cancelled):
    """Measure the TIN as ``args`` say; returns the results of ``demsimplifier:tinerror``."""
    tolerance = None if args.tolerance is None else check_tolerance(args.tolerance)
    source = open_dem(args)
    check_geotiff_path(args.output)  # before the work
    tin_path, _, tin_layer = args.tin.partition("|layername=")
    outputs = [(args.output, None, "--output")] + ([(args.html, None, "--html")] if args.html else [])
    refuse_overlapping_outputs([(args.dem, None, "the DEM"), (tin_path, tin_layer or None, "the TIN")], outputs)
    grid = read_grid(source)

    console.step("reading the triangles")
    corners, n_non_triangles = read_triangle_corners(tin_path, tin_layer or None, source.crs_wkt)
    vertices, triangles, n_non_triangles = measurable_tin(corners, n_non_triangles, args.tin)
    console.step("measuring the TIN at every valid cell")
    measured = measure_tin(grid, vertices, triangles, is_cancelled=is_cancelled)

    console.step("writing")
    with OutputSet() as staged:
        write_geotiff(args.output, measured.error, grid.geotransform, source.crs_wkt, nodata=math.nan, outputs=staged)
        write_style_beside(staged, args.output, ERROR_STYLE, measured.ramp_range(tolerance))
        if args.html and not write_report(
            args.html,
            grid,
            measured,
            vertices,
            triangles,
            tolerance,
            n_non_triangles,
            geographic=is_geographic(source.crs_wkt),
            title=f"TIN error report: {os.path.basename(tin_path)}",
            outputs=staged,
        ):
            console.note(f"warning: {MISSING_MATPLOTLIB}")
    results = {"OUTPUT_ERROR": args.output, **measured.named_results(n_non_triangles)}
    if args.html:
        results["OUTPUT_HTML"] = args.html
    console.note(
        f"{measured.triangle_count} triangles, {measured.vertex_count} vertices over {measured.n_valid} valid cells: "
        f"maximum |error| {measured.max_error:g}, RMSE {measured.rmse:g}; {measured.n_uncovered} valid cells "
        f"uncovered, {measured.n_overlap} cells where triangles disagree, {n_non_triangles} non-triangles."
    )
    if tolerance is not None:
        within = measured.max_error <= tolerance and measured.n_uncovered == 0
        console.note(f"The TIN is {'' if within else 'NOT '}within ε = {tolerance:g} at every valid cell.")
    return results
