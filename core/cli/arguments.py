"""What the subcommands share: the DEM and its band, GeoPackage layer destinations, and the
core's defaults, read from the core (never declared again here).

A layer destination is written as the Processing algorithms return it: ``FILE.gpkg`` writes a
new file (an existing one is replaced) whose layer is named after the file, as QGIS names it, and
``FILE.gpkg|layername=LAYER`` adds the layer ``LAYER`` to the file (replacing a layer of that
name, making the file if it does not exist).
"""

import inspect
import os
from dataclasses import dataclass, fields

import numpy as np

from ..dem_options import SimplifyOptions
from ..errors import OutputError
from ..gpkg import check_layer_name, layer_name
from ..sampling import check_memory, grid_from_array
from ..tiles.source import RasterSource

_LAYER_SEPARATOR = "|layername="


def option_default(name):
    """The default of the :class:`..dem_options.SimplifyOptions` field ``name``."""
    return next(field.default for field in fields(SimplifyOptions) if field.name == name)


def add_option(group, name, help, **declared):
    """Declare the :class:`..dem_options.SimplifyOptions` field ``name`` as ``--name`` (dashes for
    its underscores) with the field's default, which ends ``help``; ``declared`` are
    ``add_argument``'s ``type``, ``metavar`` or ``choices``."""
    group.add_argument(
        f"--{name.replace('_', '-')}", default=option_default(name), help=f"{help} (default: %(default)s)", **declared
    )


def parameter_default(function, name):
    """The default of the parameter ``name`` of the core function ``function``."""
    return inspect.signature(function).parameters[name].default


def add_dem_arguments(parser, help="the elevation raster (any file or /vsi… path GDAL opens), north-up"):
    """Declare the DEM (positional) and its ``--band``."""
    parser.add_argument("dem", metavar="DEM", help=help)
    parser.add_argument("--band", type=int, default=1, help="the band holding the elevations (default: %(default)s)")


def add_layer_output(parser, *flags, help, required=True):
    """Declare a GeoPackage layer destination (see the module)."""
    parser.add_argument(
        *flags,
        metavar="GPKG",
        required=required,
        help=f"{help}; FILE.gpkg (a new file, its layer named after it) or FILE.gpkg|layername=LAYER (a layer "
        "added to the file)",
    )


def open_dem(args):
    """The DEM's band as a core ``RasterSource`` (InputError when GDAL cannot read it)."""
    return RasterSource.open(args.dem, args.band)


def read_grid(source):
    """The whole band of ``source`` as a ``DemGrid``, its scale, offset and nodata applied.

    Raises
    ------
    InputError
        When it does not fit in memory or has no valid cell.
    """
    check_memory(*source.shape)
    rows, cols = source.shape
    z, valid = source.read((0, rows - 1), (0, cols - 1))
    return grid_from_array(np.where(valid, z, np.nan), source.geotransform, copy=False)


def is_geographic(crs_wkt):
    """Whether the CRS ``crs_wkt`` (WKT, empty for none) is geographic: slopes are then in metres."""
    from osgeo import osr

    if not crs_wkt:
        return False
    srs = osr.SpatialReference()
    srs.ImportFromWkt(crs_wkt)
    return bool(srs.IsGeographic())


@dataclass(frozen=True)
class LayerDestination:
    """Where a layer goes: the GeoPackage ``path``, the ``layer``'s name, and whether the whole
    file is written anew (``replace_file``) or the layer added to it."""

    path: str
    layer: str
    replace_file: bool

    @property
    def destination_id(self):
        """The output as the Processing algorithm returns it: the file, or ``file|layername=layer``."""
        return self.path if self.replace_file else f"{self.path}{_LAYER_SEPARATOR}{self.layer}"

    def claim(self, description):
        """``(file, layer or None, description)`` for :func:`..outputs.refuse_overlapping_outputs`."""
        return self.path, None if self.replace_file else self.layer, description


def layer_destination(value, option):
    """The :class:`LayerDestination` given as ``value`` to the option ``option`` (see the module).

    Raises
    ------
    OutputError
        For a file that is no GeoPackage (``.gpkg``), or a layer name the GeoPackage driver refuses.
    """
    path, separator, layer = value.partition(_LAYER_SEPARATOR)
    if not path.lower().endswith(".gpkg"):
        raise OutputError(
            f"{option} {value} is not a GeoPackage: give a .gpkg file, or FILE.gpkg|layername=LAYER to add a layer "
            "to one"
        )
    if separator:
        check_layer_name(layer)
        return LayerDestination(path, layer, False)
    stem = os.path.splitext(os.path.basename(path))[0]
    return LayerDestination(path, layer_name(stem), True)
