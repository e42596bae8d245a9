"""``dem-simplifier sample``: the valid cells of a DEM band as a PointZ layer of their centres, as
the Processing algorithm "Sample DEM to points" (``demsimplifier:sampledem``) writes them."""

from ..layers import sample_rows, write_rows
from ..outputs import OutputSet, refuse_overlapping_outputs
from ..sampling import sample_points
from ..styles import SAMPLE_STYLE, layer_style
from .arguments import add_dem_arguments, add_layer_output, layer_destination, open_dem, parameter_default, read_grid


def add_parser(subparsers, parents):
    parser = subparsers.add_parser(
        "sample",
        parents=parents,
        help="the valid cells of a DEM as points",
        description="Turn the valid cells of a DEM band into a PointZ layer of their cell centres, read as "
        "simplify reads them; nodata cells give no point. As the QGIS algorithm demsimplifier:sampledem.",
    )
    add_dem_arguments(parser)
    parser.add_argument(
        "--stride",
        type=int,
        metavar="CELLS",
        default=parameter_default(sample_points, "stride"),
        help="keep the cells whose row and column are multiples of the stride, and the outermost valid cells of "
        "every kept row and column, so that the samples span the valid cells' extent (default: %(default)s)",
    )
    add_layer_output(
        parser, "-o", "--output", help="one PointZ feature per kept cell with its elevation z and its DEM row and col"
    )
    parser.set_defaults(run=run)


def run(args, console, is_cancelled):
    """Sample the DEM as ``args`` say; returns the results of ``demsimplifier:sampledem``."""
    source = open_dem(args)
    destination = layer_destination(args.output, "--output")
    refuse_overlapping_outputs([(args.dem, None, "the DEM")], [destination.claim("--output")])
    samples = sample_points(read_grid(source), args.stride, edges=True)
    console.step("writing")
    with OutputSet() as staged:
        write_rows(
            destination.path,
            destination.layer,
            source.crs_wkt,
            sample_rows(samples),
            destination.replace_file,
            staged,
            console.progress,
            is_cancelled,
            layer_style(SAMPLE_STYLE),
        )
    console.note(f"{len(samples.z)} sample points.")
    return {"OUTPUT": destination.destination_id}
