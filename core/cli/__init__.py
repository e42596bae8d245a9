"""The command line, ``dem-simplifier``: the Processing algorithms that need no QGIS, as subcommands.

``simplify`` (:mod:`.simplify`, "Simplify DEM to TIN"), ``report`` (:mod:`.report`, "TIN error
report"), ``remove-extrema`` (:mod:`.remove_extrema`, "Remove pits and peaks within uncertainty"),
``sample`` (:mod:`.sample`, "Sample DEM to points"), ``export`` (:mod:`.export`, "Export TIN
to 3D or LandXML") and ``tiles`` (:mod:`.tiles`, "DEM to Cesium terrain tiles") take the
algorithms' parameters as options,
with the core's choice keys, defaults and checks, and print the algorithms' results: one JSON
object on stdout with ``--json``.  Progress goes to stderr (:mod:`.console`).  The outputs open in
QGIS as the algorithms' do, with their default styles (:mod:`..styles`): stored in the GeoPackage
with a layer a whole run writes, in a ``.qml`` beside a GeoTIFF.

The exit status is 0 when the run succeeded, 1 when it failed (bad input, an output that cannot be
written, a missing optional package, a cancel by Ctrl-C or SIGTERM), with one line
``dem-simplifier: error: <message>`` naming the problem and the fix and nothing written (what a
destination held before is left as it was), and 2 for bad usage (argparse's message).
"""

import argparse

from ..errors import Cancelled, InternalError
from ..outputs import output_error
from ..tiles.workers import terminate_as_cancel
from . import export, remove_extrema, report, sample, simplify, tiles
from .console import Console

PROG = "dem-simplifier"
# The exit statuses.
OK, FAILED, BAD_USAGE = 0, 1, 2
SUBCOMMANDS = (simplify, report, remove_extrema, sample, export, tiles)


def build_parser():
    """The ``dem-simplifier`` parser, with a subparser per subcommand."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="DEM rasters to small TINs within a vertical tolerance ε of every valid cell, and the tools "
        "around them, without QGIS.",
        epilog=f"'{PROG} COMMAND --help' describes a command. Exit status: {OK} ok, {FAILED} failed (nothing "
        f"written), {BAD_USAGE} bad usage.",
    )
    shared = argparse.ArgumentParser(add_help=False)
    shared.add_argument("--json", action="store_true", help="print the results as one JSON object on stdout")
    shared.add_argument("-q", "--quiet", action="store_true", help="no progress and no notes on stderr")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for subcommand in SUBCOMMANDS:
        subcommand.add_parser(subparsers, [shared])
    return parser


def main(argv=None):
    """Run ``dem-simplifier`` with the arguments ``argv`` (``sys.argv[1:]`` by default); returns
    the exit status."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exit:  # --help (0), or bad usage (2): argparse said why
        return exit.code if isinstance(exit.code, int) else BAD_USAGE
    console = Console(args.quiet)
    try:
        # SIGTERM is a cancel, as Ctrl-C is: the run stops its workers and removes its staged outputs.
        with terminate_as_cancel() as terminated:
            results = args.run(args, console, terminated)
    except KeyboardInterrupt:
        return _failed(console, "cancelled (Ctrl-C): no output was written")
    except Cancelled:
        return _failed(console, "cancelled: no output was written")
    except InternalError as error:
        return _failed(
            console,
            f"{error}; this is a bug in DEM Simplifier, not a problem with the input: report it with the data "
            "that shows it",
        )
    except ValueError as error:  # the core's InputError and OutputError among them
        return _failed(console, str(error))
    except OSError as error:
        return _failed(console, str(output_error(error.filename or "an output", error)))
    console.results(results, args.json)
    return OK


def _failed(console, message):
    """Say on stderr, in one line, why the run failed; returns the status of a failed run."""
    console.end_bar()
    line = " ".join(message.split())
    print(f"{PROG}: error: {line}", file=console.stderr, flush=True)
    return FAILED
