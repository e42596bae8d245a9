"""``dem-simplifier simplify``: a DEM to a TIN within ε of every valid cell, as the Processing
algorithm "Simplify DEM to TIN" (``demsimplifier:simplifydem``) makes it.

The options are :class:`..dem_options.SimplifyOptions`, with its defaults and its checks; the run
is :func:`..dem_tin.simplify_dem`, whole or in tiles.  A tiled run streams its blocks to the
GeoPackage layers and the mesh (:mod:`..tiles.sinks`) as tiles finish; a whole run chooses its
realistic elevations (``--realism``) and writes its layers at the end.  Every output is staged and
moved into place only when the whole run succeeded (:class:`..outputs.OutputSet`).
"""

from ..choices import choice_keys
from ..constraints.vector_files import VectorLayer, read_constraints
from ..dem_options import BREAKLINE_TYPE, METHOD, NODATA_MODE, REALISM, SimplifyOptions
from ..dem_tin import RasterDem, finish_run, simplify_dem
from ..layers import triangle_rows, vertex_rows, write_rows
from ..outputs import OutputSet, refuse_overlapping_outputs
from ..realism.elevation_choice import Objective
from ..realism.socp import cone_solver
from ..styles import CONSTRAINED_TIN_STYLE, TIN_STYLE, VERTEX_STYLE, layer_style
from ..tiles.sinks import GeoPackageSink, Mesh2dmSink
from ..tin.mesh2dm import write_2dm
from .arguments import (
    add_dem_arguments,
    add_layer_output,
    add_option,
    is_geographic,
    layer_destination,
    open_dem,
    option_default,
)

# How --realism names REALISM's None (keep the fitted elevations).
NO_REALISM = "none"


def add_parser(subparsers, parents):
    parser = subparsers.add_parser(
        "simplify",
        parents=parents,
        help="a DEM to a TIN within ε of every valid cell",
        description="Approximate a DEM band by a TIN whose surface is within the tolerance ε of every valid cell "
        "centre, checked by an independent evaluator at the end of the run (the run fails rather than write a "
        "TIN beyond ε); a raster too large for memory is simplified in tiles with shared seams, with the same "
        "guarantee. As the QGIS algorithm demsimplifier:simplifydem.",
    )
    add_dem_arguments(parser)
    parser.add_argument(
        "-e",
        "--tolerance",
        type=float,
        required=True,
        metavar="EPS",
        help="ε: the largest vertical error you accept, in the DEM's z units; greater than 0",
    )
    add_layer_output(
        parser,
        "-o",
        "--output",
        help="the TIN: one PolygonZ feature per triangle with tri_id, v1, v2, v3, max_error, n_samples, slope_deg, "
        "aspect_deg, over_void (and patch_id for the partition methods)",
    )
    add_layer_output(
        parser,
        "--vertices",
        required=False,
        help="the TIN's vertices: PointZ features with vertex_id, z, sample_z, row, col",
    )
    parser.add_argument("--mesh", metavar="MESH.2dm", help="the TIN as a 2DM mesh file")
    choices = parser.add_argument_group("method")
    add_option(
        choices,
        "method",
        "optimized: fitted elevations and flips, fewer vertices; greedy: every vertex at its cell's value; "
        "partition: planar patches outlined by their corners; auto: patches where they pay; smallest: "
        "optimized, then decimation",
        choices=choice_keys(METHOD),
    )
    add_option(
        choices,
        "nodata_mode",
        "what triangles may do over nodata cells: outline (cover those within the outline tolerance of a "
        "valid cell), holes (exact holes) or fill (bridge the voids)",
        choices=choice_keys(NODATA_MODE),
    )
    add_option(
        choices,
        "outline_tolerance",
        "for outline, how many cells a covered nodata cell may be from a valid one",
        type=int,
        metavar="CELLS",
    )
    add_option(
        choices,
        "max_vertices",
        "a cap on the TIN's size, 0 for none; reached before ε, the run succeeds with a warning and ε is not "
        "guaranteed",
        type=int,
        metavar="N",
    )
    choices.add_argument(
        "--realism",
        choices=[NO_REALISM if key is None else key for key in choice_keys(REALISM)],
        default=option_default("realism") or NO_REALISM,
        help="choose every vertex's elevation inside its slack for ε for fewest extrema, fewest coplanar patches, "
        "smallest area or least steepness (the last two need clarabel) (default: %(default)s)",
    )
    add_option(
        choices,
        "reserve",
        "the fraction r of ε kept for --realism: the TIN is refined to (1 − r)·ε",
        type=float,
        metavar="FRACTION",
    )
    add_constraint_arguments(parser.add_argument_group("constraints (a whole run, or tiled by size or workers)"))
    tiles = parser.add_argument_group("tiled runs")
    add_option(
        tiles,
        "memory_limit",
        "MiB the run may use, 0 for three quarters of the memory available; a raster that does not fit is tiled",
        type=float,
        metavar="MIB",
    )
    add_option(
        tiles,
        "tile_size",
        "cells a tile side, at least 3, 0 to size tiles from the memory limit; another value tiles the raster",
        type=int,
        metavar="CELLS",
    )
    add_option(
        tiles,
        "workers",
        "processes that simplify tiles at once, 0 for every core, 1 for this process",
        type=int,
        metavar="N",
    )
    tiles.add_argument(
        "--dask-scheduler",
        metavar="ADDRESS",
        default=option_default("scheduler"),
        help="a Dask scheduler (tcp://host:8786) to run the tiles on; it needs dask.distributed here, and the "
        "scheduler and every worker need dem_simplifier installed, of this version (pip install "
        "dem-simplifier[dask]), and must reach the DEM's path (a shared folder or /vsicurl/)",
    )
    add_option(
        tiles,
        "max_hours",
        "refuse a tiled run expected to take longer, 0 for no limit",
        type=float,
        metavar="HOURS",
    )
    parser.set_defaults(run=run)


def add_constraint_arguments(group):
    """Declare the vector constraints, as simplifydem's BREAKLINES, BREAKLINE_TYPE, FLAT_AREAS,
    FLAT_Z_FIELD and BOUNDARY."""
    layer = "a vector file OGR reads, FILE or FILE:LAYER (default: its first layer), reprojected to the DEM's CRS"
    group.add_argument(
        "--breaklines",
        type=VectorLayer.parse,
        metavar="FILE[:LAYER]",
        help="lines the TIN must follow (road edges, ridges, river banks): each segment becomes TIN edges that no "
        "other edge crosses, its vertices and the lines' crossings become TIN vertices (snapped to at most 1/16 of "
        f"a cell); {layer}",
    )
    types = choice_keys(BREAKLINE_TYPE)
    group.add_argument(
        "--breakline-type",
        choices=types,
        default=types[0],
        help="hard lines give the TIN their elevations, the lines' Z where the layer has Z, else the DEM's along "
        "them, and the TIN stays within ε of every valid cell; soft lines only force the TIN's edges "
        "(default: %(default)s)",
    )
    group.add_argument(
        "--flat-areas",
        type=VectorLayer.parse,
        metavar="FILE[:LAYER]",
        help="polygons the TIN makes exactly flat (lakes, reservoirs: hydro-flattening), at the elevation "
        f"--flat-z-field gives; their outlines are breaklines and the DEM cells inside are not measured for ε; {layer}",
    )
    group.add_argument(
        "--flat-z-field",
        metavar="NAME",
        help="the numeric field of --flat-areas holding each area's elevation, in the DEM's z units; without it, "
        "or where it is NULL, the lowest valid DEM value inside the polygon",
    )
    group.add_argument(
        "--boundary",
        type=VectorLayer.parse,
        metavar="FILE[:LAYER]",
        help="polygons the TIN is clipped to, as an outer boundary (their holes kept): the TIN covers exactly their "
        f"area within the DEM's valid data; {layer}",
    )


def run(args, console, is_cancelled):
    """Simplify the DEM as ``args`` say; returns the results of ``demsimplifier:simplifydem``."""
    options = SimplifyOptions(
        tolerance=args.tolerance,
        max_vertices=args.max_vertices,
        method=args.method,
        nodata_mode=args.nodata_mode,
        outline_tolerance=args.outline_tolerance,
        realism=None if args.realism == NO_REALISM else args.realism,
        reserve=args.reserve,
        memory_limit=args.memory_limit,
        tile_size=args.tile_size,
        workers=args.workers,
        max_hours=args.max_hours,
        scheduler=args.dask_scheduler,
    )
    objective = None if options.realism is None else Objective(options.realism)
    if objective is not None and objective.needs_cone_solver:
        cone_solver(objective.label)  # before any work
    source = open_dem(args)
    triangles = layer_destination(args.output, "--output")
    vertices = None if args.vertices is None else layer_destination(args.vertices, "--vertices")
    claims = [triangles.claim("--output")]
    if vertices is not None:
        claims.append(vertices.claim("--vertices"))
    if args.mesh:
        claims.append((args.mesh, None, "--mesh"))
    layers = {"--breaklines": args.breaklines, "--flat-areas": args.flat_areas, "--boundary": args.boundary}
    inputs = [(layer.path, layer.layer, option) for option, layer in layers.items() if layer is not None]
    refuse_overlapping_outputs([(args.dem, None, "the DEM"), *inputs], claims)
    geographic = is_geographic(source.crs_wkt)
    constraints = read_constraints(
        source.crs_wkt,
        source.geotransform,
        breaklines=args.breaklines,
        hard=args.breakline_type == "hard",
        flat_areas=args.flat_areas,
        flat_z_field=args.flat_z_field,
        boundary=args.boundary,
        log=console.note,
    )

    console.step("simplifying")
    with OutputSet() as outputs:
        # A tiled run streams its TIN into these, tile by tile; a whole run writes it below.
        tin_style = CONSTRAINED_TIN_STYLE if constraints else TIN_STYLE
        sinks = [_layer_sink(triangles, "triangles", source.crs_wkt, outputs, tin_style, constrained=bool(constraints))]
        if vertices is not None:
            sinks.append(_layer_sink(vertices, "vertices", source.crs_wkt, outputs, VERTEX_STYLE))
        if args.mesh:
            sinks.append(Mesh2dmSink(args.mesh, outputs))
        dem_run = simplify_dem(
            RasterDem(source),
            options,
            constraints=constraints,
            geographic=geographic,
            sinks=sinks,
            progress=console.progress,
            is_cancelled=is_cancelled,
            log=lambda line: console.note(f"tiled run: {line}"),
        )
        finished = finish_run(
            dem_run,
            options,
            geographic=geographic,
            choosing=lambda objective: console.step(f"choosing realistic elevations: {objective.label}"),
            is_cancelled=is_cancelled,
        )
        if dem_run.tiling_reason is None:
            if dem_run.graph is not None:
                console.note(
                    f"constraints: {len(dem_run.tin.breakline_segments)} TIN edges lie on the breaklines, flat area "
                    "outlines and boundary."
                )
            _note_whole_run(finished, options, console)
            tin = finished.tin
            console.step("writing")
            rows = [(triangles, triangle_rows(tin), TIN_STYLE if dem_run.graph is None else CONSTRAINED_TIN_STYLE)]
            if vertices is not None:
                rows.append((vertices, vertex_rows(tin), VERTEX_STYLE))
            for destination, layer_rows, style in rows:
                write_rows(
                    destination.path,
                    destination.layer,
                    source.crs_wkt,
                    layer_rows,
                    destination.replace_file,
                    outputs,
                    console.progress,
                    is_cancelled,
                    layer_style(style),
                )
            if args.mesh:
                write_2dm(args.mesh, tin.vertices, tin.triangles, outputs=outputs)
    results = finished.named_results()
    results["OUTPUT"] = triangles.destination_id
    if vertices is not None:
        results["OUTPUT_VERTICES"] = vertices.destination_id
    if args.mesh:
        results["OUTPUT_MESH"] = args.mesh
    console.note(
        f"TIN of {results['VERTEX_COUNT']} vertices and {results['TRIANGLE_COUNT']} triangles in "
        f"{results['TILE_COUNT']} tile(s); maximum error {results['MAX_ERROR']:g} (ε = {options.tolerance:g})."
    )
    return results


def _layer_sink(destination, part, crs_wkt, outputs, style, constrained=False):
    """The sink of a tiled run's ``part`` ("triangles" or "vertices") to the layer ``destination``,
    with the default style ``style`` (and the constraint field in a ``constrained`` run)."""
    return GeoPackageSink(
        destination.path,
        destination.layer,
        crs_wkt,
        part,
        destination.replace_file,
        outputs,
        layer_style(style),
        constrained,
    )


def _note_whole_run(finished, options, console):
    """Say what the realism step chose, or why it was skipped, and when the vertex budget left ε unmet."""
    tin = finished.tin
    if finished.realism_skipped:
        console.note(
            f"warning: realism skipped: the vertex budget left the TIN {tin.max_error:g} from the DEM, beyond "
            f"ε = {options.tolerance:g}, so it has no slack to choose in"
        )
    if finished.choice is not None:
        choice = finished.choice
        console.note(f"{choice.objective.label}: {choice.before:g} → {choice.after:g} ({choice.method}).")
    if finished.budget_reached:
        console.note(
            f"warning: the vertex budget of {options.max_vertices} was reached before the tolerance: ε = "
            f"{options.tolerance:g} was NOT reached, the achieved maximum error is {tin.max_error:g}; raise "
            "--max-vertices, or set it to 0, to guarantee ε"
        )
