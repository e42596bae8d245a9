"""Which layer outputs are written straight to a GeoPackage, and where.

A feature sink writes feature by feature; :func:`..core.gpkg.write_layer` writes a whole layer in
one transaction, several times faster.  :func:`geopackage_destination` recognises the
destinations that it can write exactly as the sink would — a ``.gpkg`` file (the default, and
the temporary output), or an ``ogr:dbname='….gpkg' table="…" (geom)`` layer of a GeoPackage —
and returns None for every other one (memory layers, PostGIS, Shapefile, …), which go through
the sink.  :func:`store_style` gives what a sink wrote its default style.
"""

import os
import re
from dataclasses import dataclass

from qgis.core import (
    QgsProcessing, QgsProcessingOutputLayerDefinition, QgsProperty, QgsProviderRegistry, QgsVectorLayer,
)

from ..core.gpkg import layer_name, write_style
from .postprocessing import sidecar_style_path, stored_style, style_qml, write_style_file

_OGR_TABLE = re.compile(r"""ogr:dbname='((?:[^']|'')*\.gpkg)' table="([^"]+)" \(geom\)""", re.IGNORECASE)


@dataclass(frozen=True)
class GeoPackageDestination:
    """A layer output that goes straight to a GeoPackage.

    Attributes
    ----------
    path : str
        The file.
    layer : str
        The layer's name: the file's, as the sink would choose it, made one that GDAL accepts
        (:func:`..core.gpkg.layer_name`: no leading special characters or ``gpkg`` prefix).
    replace_file : bool
        The destination names the whole file (the sink overwrites it), not one of its layers.
    destination_id : str
        The output's value, as the sink would return it: the path, or ``path|layername=layer``.
    project : QgsProject or None
        Where the layer is loaded on completion, as the sink would have it.
    """

    path: str
    layer: str
    replace_file: bool
    destination_id: str
    project: object


def geopackage_destination(parameter, value, context):
    """The :class:`GeoPackageDestination` of the sink ``parameter`` given ``value``, or None when
    the feature sink must write it.

    The value is resolved here, once, as ``parameterAsSink`` resolves it: a temporary output
    gets the parameter's temporary file.
    """
    project = None
    if isinstance(value, QgsProcessingOutputLayerDefinition):
        project = value.destinationProject
        value = value.sink
    if isinstance(value, QgsProperty):
        value = value.valueAsString(context.expressionContext(), "")[0]
    if value is None:
        return None
    value = str(value)
    if not value or value == QgsProcessing.TEMPORARY_OUTPUT:
        value = parameter.generateTemporaryDestination()
    table = _OGR_TABLE.fullmatch(value)
    if table:
        path = table.group(1).replace("''", "'")
        return GeoPackageDestination(path, table.group(2), False, f"{path}|layername={table.group(2)}", project)
    if value.lower().endswith(".gpkg") and "|" not in value:
        # QGIS names the layer of a new GeoPackage after its file, as far as GDAL accepts the name.
        layer = layer_name(re.sub(r"\.gpkg$", "", value.replace("\\", "/").rsplit("/", 1)[-1], flags=re.IGNORECASE))
        return GeoPackageDestination(value, layer, True, value, project)
    return None


def store_style(destination, style, wkb_type=None):
    """Store the style ``style`` (a file in resources/styles) as the default style of the layer
    that a feature sink wrote at ``destination`` (its destination id): in the ``layer_styles``
    table of a GeoPackage, as a ``.qml`` beside any other file; a layer that is no file (a memory
    or PostGIS layer) gets none.  ``wkb_type`` is the layer's geometry, read from it when not given.

    Raises
    ------
    OutputError
        When the file cannot be written.
    """
    parts = QgsProviderRegistry.instance().decodeUri("ogr", destination)
    path = parts.get("path") or ""
    if not os.path.isfile(path):
        return
    if not path.lower().endswith(".gpkg"):
        write_style_file(sidecar_style_path(path), style_qml(style))
        return
    # A bare path names the file's first layer, as QGIS opens it.
    layer = parts.get("layerName") or QgsProviderRegistry.instance().querySublayers(path)[0].name()
    if wkb_type is None:
        wkb_type = QgsVectorLayer(f"{path}|layername={layer}", "layer", "ogr").wkbType()
    write_style(path, layer, stored_style(style, wkb_type))
