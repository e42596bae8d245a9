"""What a result layer gets when QGIS loads it on completion.

Processing loads the layers of a run without their stored styles (:mod:`.styles`), so an algorithm
calls :func:`set_up_on_completion` for each output that the context will load: the post-processor
runs once QGIS has added the layer to the project, after Processing's own default styles, and gives
the layer its style, a CRS its file lacks, its name, and its place among the run's layers (points
above lines above polygons above meshes above rasters); a mesh is hidden when the run's TIN is
loaded too.
"""

from typing import ClassVar

from osgeo import gdal
from qgis.core import QgsLayerTree, QgsMeshLayer, QgsProcessingLayerPostProcessorInterface, QgsVectorLayer

from .compat import GEOMETRY_LINE, GEOMETRY_POINT
from .styles import TIN_STYLE, apply_style, store_style

# The outputs of the shipped models (resources/models), by model name and output, and their styles.
MODEL_OUTPUT_STYLES = {
    "Steep triangles": {"extractsteep:STEEP_TRIANGLES": TIN_STYLE},
    "DEM to partition TIN": {"simplify:TIN": TIN_STYLE},
}
# Layers of a run from top to bottom, by kind.
_STACKING = ["point", "line", "polygon", "mesh", "raster"]
# Long spellings of z units, as GDAL rasters give them, and their symbols.
_UNIT_SYMBOLS = {
    "metre": "m",
    "meter": "m",
    "metres": "m",
    "meters": "m",
    "foot": "ft",
    "feet": "ft",
    "us survey foot": "ft",
}


def tolerance_label(tolerance, dem=None, band=1):
    """``ε = 10 m``: the tolerance in the z units of band ``band`` of the raster layer ``dem``,
    as GDAL reads them, or the number alone when they are not known."""
    unit = ""
    if dem is not None and dem.providerType() == "gdal":
        try:
            dataset = gdal.OpenEx(dem.source(), gdal.OF_RASTER)
        except RuntimeError:  # GDAL's exceptions are on
            dataset = None
        if dataset is not None and 1 <= band <= dataset.RasterCount:
            unit = dataset.GetRasterBand(band).GetUnitType().strip()
        dataset = None
    unit = _UNIT_SYMBOLS.get(unit.lower(), unit)
    return f"ε = {tolerance:g} {unit}".rstrip()


def set_up_on_completion(context, source, crs=None, style=None, value_range=None, name=None, hidden=False):
    """Give the layer ``source`` its name, CRS, style and place when the context loads it on
    completion.

    Parameters
    ----------
    context : QgsProcessingContext
    source : str
        The layer's source as registered with the context (a path, or a sink's destination id).
        Nothing happens when the context will not load it, or for None (an output not asked for).
    crs : QgsCoordinateReferenceSystem, optional
        Set on the layer (for files, such as 2DM meshes, that store none).
    style : str, optional
        Name of a file in resources/styles, applied with :func:`apply_style`.
    value_range : (float, float), optional
        Passed to :func:`apply_style`.
    name : str, optional
        The layer's name in the project (QGIS keeps the file's name instead when the user asked
        Processing to prefer file names, except for temporary outputs).
    hidden : bool
        Load the layer unchecked in the layer tree.
    """
    if source is None or not context.willLoadLayerOnCompletion(source):
        return
    details = context.layerToLoadOnCompletionDetails(source)
    if name:
        details.name = name
    details.setPostProcessor(_LayerSetup.for_layer(source, crs, style, value_range, hidden))


def set_up_model_outputs(model, results, context):
    """Style the outputs of the shipped model ``model`` (:data:`MODEL_OUTPUT_STYLES`) that its
    run gave ``results``: stored with the file (a GeoPackage's ``layer_styles``, or a ``.qml``
    beside it) and applied when the context loads them, named as the model names them."""
    for output, style in MODEL_OUTPUT_STYLES.get(model.name(), {}).items():
        destination = results.get(output)
        if not destination:
            continue
        store_style(destination, style)
        definition = model.parameterDefinition(output)
        set_up_on_completion(
            context, destination, style=style, name=definition.description() if definition is not None else None
        )


class _LayerSetup(QgsProcessingLayerPostProcessorInterface):
    """The post-processor of :func:`set_up_on_completion`.

    The context keeps a plain pointer to its post-processors, and the algorithm instance that
    ran is deleted before the layers are loaded, so the post-processors live in ``_by_source``:
    one per output, replaced when the same output is written again.  A run's layers are those
    its context loads; each is placed among those loaded before it.
    """

    _by_source: ClassVar[dict[str, "_LayerSetup"]] = {}

    def __init__(self, crs, style, value_range, hidden):
        super().__init__()
        self.crs, self.style, self.value_range, self.hidden = crs, style, value_range, hidden
        self.layer_id = None

    @classmethod
    def for_layer(cls, source, crs, style, value_range, hidden):
        cls._by_source[source] = cls(crs, style, value_range, hidden)
        return cls._by_source[source]

    def postProcessLayer(self, layer, context, feedback):
        if self.crs is not None:
            layer.setCrs(self.crs)
        if self.style is not None:
            try:
                apply_style(layer, self.style, self.value_range)
            except ValueError as error:
                feedback.pushWarning(str(error))
        project = layer.project() or context.project()
        node = project.layerTreeRoot().findLayer(layer.id()) if project is not None else None
        if node is None:
            return
        if self.hidden:
            node.setItemVisibilityChecked(False)
        self.layer_id = layer.id()
        run = set(context.layersToLoadOnCompletion())
        loaded = [
            project.mapLayer(setup.layer_id)
            for source, setup in self._by_source.items()
            if source in run and setup.layer_id not in (None, layer.id())
        ]
        _place(node, _stacking(layer), {other.id(): _stacking(other) for other in loaded if other is not None})


def _stacking(layer):
    """Where ``layer`` goes among a run's layers: lower is higher in the layer tree."""
    if isinstance(layer, QgsVectorLayer):
        kind = {GEOMETRY_POINT: "point", GEOMETRY_LINE: "line"}.get(layer.geometryType(), "polygon")
    else:
        kind = "mesh" if isinstance(layer, QgsMeshLayer) else "raster"
    return _STACKING.index(kind)


def _place(node, stacking, others):
    """Move the layer tree node ``node`` of stacking ``stacking`` just above the first of its
    siblings among ``others`` (``{layer id: stacking}``) that goes below it, else just below the
    last of them; where none is a sibling, it stays where QGIS put it."""
    parent = node.parent()
    children = parent.children()
    target = None
    for index, child in enumerate(children):
        if not QgsLayerTree.isLayer(child) or child.layerId() not in others or child.layerId() == node.layerId():
            continue
        if others[child.layerId()] > stacking:
            target = index
            break
        target = index + 1
    position = next(
        index
        for index, child in enumerate(children)
        if QgsLayerTree.isLayer(child) and child.layerId() == node.layerId()
    )
    if target is None or target in (position, position + 1):
        return
    parent.insertChildNode(target, node.clone())  # before the original goes, so the layer stays in the project
    parent.removeChildNode(node)
