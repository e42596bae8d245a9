"""Where a layer output goes, and the one writer that puts its rows there.

A feature sink writes feature by feature; :class:`..core.gpkg.LayerWriter` writes a whole layer in
one transaction, several times faster.  :func:`geopackage_destination` recognises the
destinations that it can write exactly as the sink would — a ``.gpkg`` file (the default, and
the temporary output), or an ``ogr:dbname='….gpkg' table="…" (geom)`` layer of a GeoPackage —
and returns None for every other one (memory layers, PostGIS, Shapefile, …), which go through
the sink.  :class:`LayerOutput` resolves an output's destination once, either way, and writes
it: a whole run's rows at once, or a tiled run's block by block.
"""

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from qgis.core import (
    QgsProcessing,
    QgsProcessingContext,
    QgsProcessingException,
    QgsProcessingOutputLayerDefinition,
    QgsProcessingUtils,
    QgsProperty,
)

from ..core.errors import OutputError, check_cancelled
from ..core.gpkg import ROWS_PER_BATCH, LayerWriter, layer_name
from ..core.outputs import companions
from .compat import FAST_INSERT, FIELD_DOUBLE, PARAMETER_OPTIONAL, WKB_POINT_Z, WKB_POLYGON_Z, WKT_PREFERRED
from .styles import store_style, stored_style

# A destination that names a provider's data source (ogr:…, postgres:…, memory:), not a file;
# a drive letter (C:/…, C:\\…) is a file's.
PROVIDER_URI = re.compile(r"[A-Za-z][A-Za-z0-9_]+:(?![\\/])")
# The geometries that :class:`..core.gpkg.LayerWriter` writes, by name, as QGIS types them.
WKB_TYPES = {"PolygonZ": WKB_POLYGON_Z, "PointZ": WKB_POINT_Z}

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


class LayerOutput:
    """The layer output ``name`` of ``algorithm`` (a :class:`.algorithm.DemAlgorithm`), written in
    blocks: a whole run's rows at once, or a tiled run's as its tiles finish.

    Entered inside the algorithm's :meth:`~.algorithm.DemAlgorithm.outputs_removed_on_failure`,
    it resolves the destination once, as ``parameterAsSink`` would.  A GeoPackage layer is written
    by :class:`..core.gpkg.LayerWriter` in one transaction, published with the run's other outputs
    and registered to load on completion as the sink would register it; any other destination goes
    through the feature sink, a file staged with the run's outputs (and read back), an output that
    is no file (a PostGIS table) registered to be removed if the run fails.  Either way the layer
    gets the default style ``style`` (a file in resources/styles) once it is complete.

    Parameters
    ----------
    fields : QgsFields
    wkb_type : QgsWkbTypes.Type
    crs : QgsCoordinateReferenceSystem
    style : str, optional
    features_only : bool
        The rows come as ``QgsFeature`` s (:meth:`add_features`), which only the sink writes.

    Attributes
    ----------
    destination_id : str or None
        The output's value, as the sink returns it; None for an optional output the user did not
        ask for, which takes nothing.
    """

    def __init__(self, algorithm, parameters, name, context, fields, wkb_type, crs, style=None, features_only=False):
        self.algorithm, self.parameters, self.name, self.context = algorithm, parameters, name, context
        self.fields, self.wkb_type, self.crs, self.style = fields, wkb_type, crs, style
        self.features_only = features_only
        self.destination_id = None
        self._writer = self._sink = None
        self._sink_id = None  # what the sink wrote: the staged file, until the run's outputs are moved into place
        self._count = 0  # features the sink took, read back by the check at commit

    def __enter__(self):
        definition = self.algorithm.parameterDefinition(self.name)
        value = self.parameters.get(self.name)
        geometry = next((name for name, wkb_type in WKB_TYPES.items() if wkb_type == self.wkb_type), None)
        target = None
        if geometry is not None and not self.features_only:
            target = geopackage_destination(definition, value, self.context)
        if target is None:
            self._open_sink(definition, value)
        else:
            self._open_geopackage(definition, target, geometry)
        return self

    def _open_geopackage(self, definition, target, geometry):
        if target.project is not None:  # registered on creation, as the sink registers it
            self.context.addLayerToLoadOnCompletion(
                target.destination_id,
                QgsProcessingContext.LayerDetails(
                    definition.description(), target.project, self.name, QgsProcessingUtils.LayerHint.Vector
                ),
            )
        fields = [(field.name(), np.float64 if field.type() == FIELD_DOUBLE else np.int64) for field in self.fields]
        style = None if self.style is None else stored_style(self.style, self.wkb_type)
        self._writer = LayerWriter(
            target.path,
            target.layer,
            self.crs.toWkt(WKT_PREFERRED),
            geometry,
            fields,
            target.replace_file,
            self.algorithm.outputs,
            style,
        )
        self.destination_id = target.destination_id

    def _open_sink(self, definition, value):
        algorithm, name, context = self.algorithm, self.name, self.context
        destination = destination_value(value, context)
        if destination == QgsProcessing.TEMPORARY_OUTPUT:
            destination = definition.generateTemporaryDestination()  # as parameterAsSink would
        parameters, staged = self.parameters, None
        if destination is None or PROVIDER_URI.match(destination):
            existed = _existing_destination(value, context)
        else:
            staged = algorithm.staged_path(destination, self._check_vector, companions(destination))
            parameters = {**parameters, name: _with_sink(value, staged)}
        sink, sink_id = algorithm.parameterAsSink(parameters, name, context, self.fields, self.wkb_type, self.crs)
        if sink is None:
            if definition.flags() & PARAMETER_OPTIONAL:
                return
            raise QgsProcessingException(algorithm.invalidSinkError(self.parameters, name))
        self._sink, self._sink_id = sink, sink_id
        if staged is None:
            algorithm.remove_on_failure(sink_id, existed)
            self.destination_id = sink_id
        else:
            self.destination_id = _moved_to_destination(sink_id, staged, destination, context)

    def add(self, rows, feedback=None):
        """Write the :class:`.features.LayerRows` ``rows``; with ``feedback``, as the whole layer:
        its progress reported and its cancel polled as they are written."""
        if self._writer is None:
            self.add_features(rows.features(), len(rows), feedback)
            return
        self._say_writing(feedback)
        count = len(rows)
        for start in range(0, count, ROWS_PER_BATCH):
            self._poll(feedback)
            part = slice(start, start + ROWS_PER_BATCH)
            self._writer.append(rows.blobs(self._writer.srs_id, part), [column[part] for column in rows.columns])
            if feedback is not None:
                feedback.setProgress(100.0 * min(start + ROWS_PER_BATCH, count) / count)
        self._poll(feedback)  # a cancel during the last batch still leaves nothing behind

    def add_features(self, features, count=0, feedback=None):
        """Write ``features`` through the sink; with ``feedback``, as the whole layer (``count``
        features): its progress reported and its cancel polled as they are written."""
        if self._sink is None:
            return
        self._say_writing(feedback)
        step = 100.0 / count if count else 0.0
        for current, feature in enumerate(features, start=1):
            self._poll(feedback)
            if not self._sink.addFeature(feature, FAST_INSERT):
                raise QgsProcessingException(
                    f"Cannot write the feature {feature.id()}: {self._sink.lastError() or 'the writer refused it'}; "
                    "check there is space left. Whatever the output held before is left as it was."
                )
            self._count += 1
            if feedback is not None:
                feedback.setProgress(current * step)

    def __exit__(self, kind, value, traceback):
        if self._writer is not None:
            self._writer.__exit__(kind, value, traceback)
        elif self._sink is not None:
            self._sink = None  # closes the file, so that it can be checked and moved, or removed
            if kind is None and self.style is not None:
                with self.algorithm.core_errors():
                    store_style(self._sink_id, self.style, self.wkb_type)
        return False

    def _say_writing(self, feedback):
        if feedback is not None:
            description = self.algorithm.parameterDefinition(self.name).description()
            feedback.setProgressText(self.algorithm.tr("Writing {}…").format(description))

    @staticmethod
    def _poll(feedback):
        if feedback is not None:
            check_cancelled(feedback.isCanceled)

    def _check_vector(self, path):
        """Read the vector file just written back: as many features as were written."""
        from qgis.core import QgsVectorLayer

        layer = QgsVectorLayer(path, "check", "ogr")
        if not layer.isValid() or layer.featureCount() != self._count:
            raise OutputError(f"the layer {path} just written reads back damaged: check the disk")


def _with_sink(value, path):
    """The sink parameter ``value`` sent to ``path`` instead, its other settings kept; a
    GeoPackage's layer is named as QGIS names it after the file, made a name GDAL accepts."""
    stem, extension = os.path.splitext(os.path.basename(path))
    layer = layer_name(stem) if extension.lower() == ".gpkg" else stem
    if not isinstance(value, QgsProcessingOutputLayerDefinition) and layer == stem:
        return path
    staged = QgsProcessingOutputLayerDefinition(
        value if isinstance(value, QgsProcessingOutputLayerDefinition) else path
    )
    staged.sink = QgsProperty.fromValue(path)
    if layer != stem:
        staged.createOptions = {**staged.createOptions, "layerName": layer}
    return staged


def _moved_to_destination(dest_id, staged, destination, context):
    """The destination id that the sink written at ``staged`` will have at ``destination``; a
    layer registered to load on completion from the staged file is registered from there instead."""
    moved = destination + dest_id[len(staged) :] if dest_id.startswith(staged) else dest_id
    layers = context.layersToLoadOnCompletion()
    if dest_id in layers:
        layers[moved] = layers.pop(dest_id)
        context.setLayersToLoadOnCompletion(layers)
    return moved


def destination_value(value, context):
    """The destination given for an output, as a string (``TEMPORARY_OUTPUT`` for a temporary
    output), or None when the output is not asked for (no value, or an empty one).

    The value is read as given, without resolving it through ``parameterAsOutputLayer``: for a
    temporary output that call makes up a path of its own and, when the value carries a
    destination project, registers that path to be loaded on completion, beside the one that
    ``parameterAsSink`` writes.  A sink's destination must be resolved once, by the call that
    creates it.
    """
    if isinstance(value, QgsProcessingOutputLayerDefinition):
        value = value.sink
    if isinstance(value, QgsProperty):
        value = value.valueAsString(context.expressionContext(), "")[0]
    return str(value) if value not in (None, "") else None


def _existing_destination(value, context):
    """Whether the destination ``value`` of a sink parameter names a file that exists already."""
    value = destination_value(value, context)
    return value not in (None, QgsProcessing.TEMPORARY_OUTPUT) and output_file(value).exists()


def output_file(destination):
    """The file of an output layer given as ``path``, ``path|layername=…`` or an
    ``ogr:dbname='path' table=…`` URI."""
    if destination.startswith("ogr:"):
        match = re.search(r"dbname='((?:[^']|'')*)'", destination)
        return Path(match.group(1).replace("''", "'") if match else "")
    return Path(destination.partition("|")[0])
