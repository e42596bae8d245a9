"""The parameter values that QGIS's own check lets through, or refuses with only "Incorrect
parameter value for NAME", refused before the run with what is wrong and what to give instead."""

import math
import os
import re
import tempfile

from osgeo import gdal
from qgis.core import (
    QgsProcessing,
    QgsProcessingException,
    QgsProcessingUtils,
    QgsVectorFileWriter,
    QgsVectorLayer,
    QgsWkbTypes,
)

from ..core.outputs import check_geotiff_path, output_error
from ..core.sampling import gdal_call
from .algorithm import DemAlgorithm
from .compat import (
    FIELD_PARAMETER_NUMERIC,
    GEOMETRY_LINE,
    GEOMETRY_POINT,
    GEOMETRY_POLYGON,
    NUMBER_INTEGER,
    SOURCE_LINE,
    SOURCE_POINT,
    SOURCE_POLYGON,
)
from .layer_output import PROVIDER_URI, destination_value, output_file

# Integer parameters reach the algorithm as C ints: a larger value would arrive as another one.
_LARGEST_INTEGER = 2**31 - 1
# What a feature source parameter asks for, as QgsWkbTypes.geometryType() names it.
_GEOMETRIES = {
    int(getattr(kind, "value", kind)): geometry  # the scoped enums of QGIS >= 3.36 are ints by their value
    for kind, geometry in (
        (SOURCE_POINT, (GEOMETRY_POINT, "points")),
        (SOURCE_LINE, (GEOMETRY_LINE, "lines")),
        (SOURCE_POLYGON, (GEOMETRY_POLYGON, "polygons")),
    )
}
_GEOMETRY_NAMES = dict(_GEOMETRIES.values())


class CheckedAlgorithm(DemAlgorithm):
    """A :class:`.algorithm.DemAlgorithm` whose ``checkParameterValues`` also refuses, naming the
    parameter and the fix: a number that is not one, not finite or out of its range; a choice
    or band that is not one; a field its layer does not have, or a text field where a number is
    asked for; a layer's file that does not exist (QGIS: "not found"), a file that is no vector
    layer; a layer of other geometries than the parameter's; a layer output whose extension no
    vector format has, or given as ``file|layername=…``; a file output under another format's
    extension, a raster output under another than GeoTIFF's; an output file or folder whose folder does not
    exist, is a file, or takes no new file (read-only, protected).

    Subclasses that check their own parameters call ``super().checkParameterValues`` last.
    """

    def checkParameterValues(self, parameters, context):
        problem = self.parameter_problem(parameters, context, _INPUT_CHECKS)
        if problem is not None:
            return False, problem
        checked, message = super().checkParameterValues(parameters, context)
        if not checked:  # an output over an input is said as such, whatever its extension
            return checked, message
        problem = self.parameter_problem(parameters, context, _OUTPUT_CHECKS)
        return (False, problem) if problem is not None else (True, message)

    def prepareAlgorithm(self, parameters, context, feedback):
        """The same refusals where the parameters are not checked first: a step of a model."""
        for checks in (_INPUT_CHECKS, _OUTPUT_CHECKS):
            problem = self.parameter_problem(parameters, context, checks)
            if problem is not None:
                raise QgsProcessingException(problem)
        return super().prepareAlgorithm(parameters, context, feedback)

    def parameter_problem(self, parameters, context, checks):
        """The message for the first parameter value that ``checks`` (parameter type -> check)
        refuses, or None."""
        return parameter_problem(self, parameters, context, checks)


def parameter_problem(algorithm, parameters, context, checks=None):
    """The message for the first parameter value of ``algorithm`` that ``checks`` (parameter
    type -> check; by default the output checks, which also suit a model's outputs) refuses, or
    None."""
    checks = _OUTPUT_CHECKS if checks is None else checks
    for definition in algorithm.parameterDefinitions():
        value = parameters.get(definition.name())
        check = checks.get(definition.type())
        if value is None or value == "" or check is None:
            continue
        problem = check(definition, value, parameters, context)
        if problem is not None:
            return f"{definition.description()} ({definition.name()}): {problem}."
    return None


def _plain(value):
    """``value`` as a plain string or number, or None for anything else (a layer, a property)."""
    return value if isinstance(value, (str, int, float)) and not isinstance(value, bool) else None


def _number_problem(definition, value, parameters, context):
    value = _plain(value)
    if value is None:
        return None
    low, high = definition.minimum(), definition.maximum()
    kind = "a whole number" if definition.dataType() == NUMBER_INTEGER else "a number"
    limits = f" ≥ {low:g}" + (f" and ≤ {high:g}" if high < 1e300 else "")
    try:
        number = float(value)
    except ValueError:
        return f"{value!r} is not a number: give {kind}{limits}"
    if not math.isfinite(number) or not low <= number <= high:
        return f"{value!r} is not a finite number{limits}: give {kind}{limits}"
    if definition.dataType() == NUMBER_INTEGER and abs(number) > _LARGEST_INTEGER:
        return f"{value!r} is beyond the largest whole number QGIS passes on, {_LARGEST_INTEGER:,}: give a smaller one"
    return None


def _choice_problem(definition, value, parameters, context):
    value = _plain(value)
    if value is None or (isinstance(value, str) and not value.strip().lstrip("-").isdigit()):
        return None  # an option given by its name, which QGIS checks
    options = definition.options()
    if 0 <= int(value) < len(options):
        return None
    listed = ", ".join(f"{i} {option}" for i, option in enumerate(options))
    return f"there is no choice {value}: give one of {listed}"


def _band_problem(definition, value, parameters, context):
    value = _plain(value)
    if value is None or str(value).strip().isdigit():
        return None
    return f"{value!r} is not a band number: give the band's number, 1 for the first band"


def _field_problem(definition, value, parameters, context):
    value = _plain(value)
    layer = _vector_layer(parameters.get(definition.parentLayerParameterName()), context)
    if value is None or layer is None:
        return None
    fields = layer.fields()
    index = fields.lookupField(str(value))
    if index < 0:
        names = ", ".join(fields.names()) or "none"
        return f"{layer.name()} has no field {value!r} (its fields: {names}): choose one of its fields"
    if definition.dataType() == FIELD_PARAMETER_NUMERIC and not fields.at(index).isNumeric():
        return f"the field {value!r} holds {fields.at(index).typeName()}, not numbers: choose a numeric field"
    return None


def _source_problem(definition, value, parameters, context):
    value = _plain(value)
    if not isinstance(value, str):
        return None
    path = value.split("|", 1)[0]
    if _is_missing_file(path, value, context):
        return f"{path} does not exist: check the path, or choose another file"
    if os.path.isfile(path) and not _is_vector_file(path):
        return f"{path} is not a vector layer GDAL can read: choose a vector file (GeoPackage, Shapefile, …)"
    layer = _vector_layer(value, context)
    kinds = [int(getattr(kind, "value", kind)) for kind in definition.dataTypes()]
    asked = [_GEOMETRIES[kind] for kind in kinds if kind in _GEOMETRIES]
    if layer is None or not asked:
        return None
    geometry = QgsWkbTypes.geometryType(layer.wkbType())
    if geometry in [asked_geometry for asked_geometry, _ in asked] or geometry not in _GEOMETRY_NAMES:
        return None
    wanted = " or ".join(name for _, name in asked)
    return f"{layer.name()} holds {_GEOMETRY_NAMES[geometry]}, not {wanted}: choose a layer of {wanted}"


def _raster_problem(definition, value, parameters, context):
    value = _plain(value)
    if isinstance(value, str) and _is_missing_file(value, value, context):
        return f"{value} does not exist: check the path, or choose another file"
    return None


def _sink_problem(definition, value, parameters, context):
    value = destination_value(value, context)
    if not isinstance(value, str) or PROVIDER_URI.match(value) or value == QgsProcessing.TEMPORARY_OUTPUT:
        return None  # a provider's URI (ogr:, postgres:, memory:…)
    path, _, options = value.partition("|")
    if options:
        layer = options.partition("layername=")[2] or "name"
        return (
            f"{value} names a layer as inputs do: give an output layer as ogr:dbname='{path}' table=\"{layer}\" (geom)"
        )
    extension = os.path.splitext(value)[1].lstrip(".").lower()
    if not extension or extension in QgsVectorFileWriter.supportedFormatExtensions():
        return None
    return (
        f"no vector format has the extension .{extension} ({value}): give the file the extension .gpkg, or "
        ".shp, .geojson…"
    )


def _file_problem(definition, value, parameters, context):
    """A file output whose extension is not its format's: a 2DM mesh in mesh.gpkg, say."""
    value = destination_value(value, context)
    extensions = re.findall(r"\*\.(\w+)", definition.fileFilter())
    if not isinstance(value, str) or value == QgsProcessing.TEMPORARY_OUTPUT or not extensions:
        return None
    extension = os.path.splitext(value)[1].lstrip(".").lower()
    if not extension or extension in extensions:
        return None
    return (
        f"the file is written as {definition.fileFilter()}, not as .{extension} ({value}): give it the "
        f"extension .{extensions[0]}"
    )


def _raster_destination_problem(definition, value, parameters, context):
    """A raster output under another extension than GeoTIFF's, the one format the algorithms write,
    be it of another format GDAL writes (.asc, .img) or of none; without one, QGIS adds .tif."""
    value = destination_value(value, context)
    if value in (None, QgsProcessing.TEMPORARY_OUTPUT) or PROVIDER_URI.match(value) or not os.path.splitext(value)[1]:
        return None
    try:
        check_geotiff_path(value)
    except ValueError as error:
        return str(error)
    return None


def _folder_problem(definition, value, parameters, context):
    """An output file whose folder does not exist, is a file, or takes no new file (a read-only
    file system, an immutable folder, another user's): the outputs are staged and renamed there.
    Probed by creating and removing a file of a new name in it, which leaves an existing
    destination alone and tells root too, whom permissions do not stop."""
    value = destination_value(value, context)
    if value in (None, QgsProcessing.TEMPORARY_OUTPUT) or (PROVIDER_URI.match(value) and not value.startswith("ogr:")):
        return None  # a temporary file, or a provider's data source (postgres:, memory:…)
    path = output_file(value)
    try:
        descriptor, probe = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=".probe", dir=os.path.dirname(os.path.realpath(path))
        )
    except OSError as error:
        return str(output_error(path, error))
    os.close(descriptor)
    os.remove(probe)
    return None


def _first_problem(*checks):
    """A check that gives the first problem ``checks`` find."""

    def check(definition, value, parameters, context):
        problems = (problem(definition, value, parameters, context) for problem in checks)
        return next(filter(None, problems), None)

    return check


def _is_missing_file(path, value, context):
    """Whether the layer ``value`` names the file ``path``, which does not exist (and is no layer
    of the project or URI that QGIS opens)."""
    return (
        ("/" in path or os.sep in path)
        and not os.path.exists(path)
        and QgsProcessingUtils.mapLayerFromString(value, context) is None
    )


def _is_vector_file(path):
    try:
        gdal_call(gdal.OpenEx, path, gdal.OF_VECTOR, what=path)
    except ValueError:
        return False
    return True


def _vector_layer(value, context):
    """The vector layer the source value names, or None."""
    if not isinstance(value, str) or not value:
        return value if isinstance(value, QgsVectorLayer) else None
    layer = QgsProcessingUtils.mapLayerFromString(value, context)
    return layer if isinstance(layer, QgsVectorLayer) and layer.isValid() else None


_INPUT_CHECKS = {
    "number": _number_problem,
    "enum": _choice_problem,
    "band": _band_problem,
    "field": _field_problem,
    "source": _source_problem,
    "vector": _source_problem,
    "raster": _raster_problem,
}
_OUTPUT_CHECKS = {
    "sink": _first_problem(_sink_problem, _folder_problem),
    "fileDestination": _first_problem(_file_problem, _folder_problem),
    "rasterDestination": _first_problem(_raster_destination_problem, _folder_problem),
    "folderDestination": _folder_problem,
}
