"""The default styles of the result layers, and what a layer gets when QGIS loads it on completion.

Styles are the ``.qml`` files of resources/styles.  Every output carries its default style, so that
it opens styled wherever it is opened (a model, drag and drop, a later session): a GeoPackage layer
in the file's ``layer_styles`` table (:func:`stored_style`), another file as a ``.qml`` of the same
base name beside it (:func:`sidecar_style_path`), which QGIS reads when it opens the file, written
in the output's staging folder so that it moves into place with it (:func:`write_style_beside`).

Processing loads the layers of a run without their stored styles, so an algorithm also calls
:func:`set_up_on_completion` for each output that the context will load: the post-processor runs
once QGIS has added the layer to the project, after Processing's own default styles, and gives the
layer its style, a CRS its file lacks, and its place among the run's layers (points above lines
above polygons above meshes above rasters); a mesh is hidden when the run's TIN is loaded too.
"""

import os
from pathlib import Path

from osgeo import gdal
from qgis.core import (
    QgsLayerTree,
    QgsMapLayer,
    QgsMeshLayer,
    QgsProcessingLayerPostProcessorInterface,
    QgsRasterLayer,
    QgsRectangle,
    QgsVectorLayer,
    QgsWkbTypes,
)
from qgis.PyQt.QtXml import QDomDocument

from ..core.gpkg import LayerStyle
from .compat import GEOMETRY_LINE, GEOMETRY_POINT, STATISTICS_MIN_MAX

STYLES = Path(__file__).resolve().parent.parent / "resources" / "styles"

# The styles of the outputs.  The TIN is graduated by slope, half transparent over the DEM
# (resources/styles also has tin_max_error.qml, graduated by each triangle's share of the
# largest error).
TIN_STYLE = "tin_slope.qml"
VERTEX_STYLE = "tin_vertices.qml"
MESH_STYLE = "tin_mesh.qml"
SAMPLE_STYLE = "sample_points.qml"
PARTITION_STYLE = "partition.qml"
PROFILE_STYLE = "profile_lines.qml"
ERROR_STYLE = "error_diverging.qml"
# Elevations in colour, multiplied with what lies below (a hillshade shows through).
ELEVATION_STYLE = "dem_elevation.qml"
# The styles whose colour ramp is written for the values -1…1 (the error) or 0…1 (elevations) and
# stretched over each output's own values, and the layer type they style.
RAMPED_STYLES = {ERROR_STYLE: QgsRasterLayer, MESH_STYLE: QgsMeshLayer, ELEVATION_STYLE: QgsRasterLayer}
# The outputs of the shipped models (resources/models), by model name and output, and their styles.
MODEL_OUTPUT_STYLES = {
    "Steep triangles": {"extractsteep:STEEP_TRIANGLES": TIN_STYLE},
    "DEM to partition TIN": {"simplify:TIN": TIN_STYLE},
}
# Layers of a run from top to bottom, by kind.
_STACKING = ["point", "line", "polygon", "mesh", "raster"]
# Points in a band's statistics: the elevation ramp of a mesh needs no more.
_STATISTICS_SAMPLE = 250_000
# Long spellings of z units, as GDAL rasters give them, and their symbols.
_UNIT_SYMBOLS = {"metre": "m", "meter": "m", "metres": "m", "meters": "m", "foot": "ft", "feet": "ft",
                 "us survey foot": "ft"}


def style_qml(style, value_range=None):
    """The ``.qml`` text of the style ``style`` (a file in resources/styles), its colour ramp
    stretched over ``value_range`` as :func:`apply_style` stretches it."""
    if value_range is None:
        return (STYLES / style).read_text(encoding="utf-8")
    layer = RAMPED_STYLES[style]()  # an empty layer of the style's type carries it
    apply_style(layer, style, value_range)
    document = QDomDocument()
    layer.exportNamedStyle(document, categories=QgsMapLayer.StyleCategory.Symbology)
    return document.toString()


def stored_style(style, wkb_type):
    """The :class:`..core.gpkg.LayerStyle` that stores the style ``style`` of a layer of geometry
    ``wkb_type`` in a GeoPackage, with its SLD as QGIS stores it beside the ``.qml``."""
    layer = QgsVectorLayer(f"{QgsWkbTypes.displayString(wkb_type)}?", "style", "memory")
    apply_style(layer, style)
    document = QDomDocument()
    layer.exportSldStyle(document, "")
    return LayerStyle(Path(style).stem, style_qml(style), document.toString(),
                      "The default style of DEM Simplifier's output")


def sidecar_style_path(path):
    """The ``.qml`` file beside the file ``path`` that QGIS reads as its default style."""
    return os.path.splitext(os.fspath(path))[0] + ".qml"


def write_style_file(path, qml):
    with open(path, "w", encoding="utf-8") as stream:
        stream.write(qml)


def write_style_beside(outputs, path, style, value_range=None):
    """Write the style ``style`` (see :func:`style_qml`) beside the output ``path`` staged in the
    run's ``outputs`` (:class:`..core.outputs.OutputSet`), to move into place with it."""
    write_style_file(sidecar_style_path(outputs.staged(path)), style_qml(style, value_range))


def apply_style(layer, style, value_range=None):
    """Load the style ``style`` (a file in resources/styles) into ``layer``.

    With ``value_range`` ``(low, high)``, the colour ramp of a raster or mesh style (one of
    :data:`RAMPED_STYLES`) is stretched from the range it is written for to ``low…high``, and the
    renderer set again, so that the legend shows the stretched ramp.

    Raises
    ------
    ValueError
        If QGIS cannot read the style.
    """
    message, ok = layer.loadNamedStyle(str(STYLES / style))
    if not ok:
        raise ValueError(f"cannot apply the style {style}: {message}")
    if value_range is not None:
        low, high = map(float, value_range)
        if isinstance(layer, QgsMeshLayer):
            settings = layer.rendererSettings()
            group = settings.activeScalarDatasetGroup()
            scalar = settings.scalarSettings(group)
            scalar.setColorRampShader(_stretched(scalar.colorRampShader(), low, high))
            scalar.setClassificationMinimumMaximum(low, high)
            settings.setScalarSettings(group, scalar)
            layer.setRendererSettings(settings)
        else:
            renderer = layer.renderer().clone()
            renderer.shader().setRasterShaderFunction(_stretched(renderer.shader().rasterShaderFunction(), low, high))
            renderer.setClassificationMin(low)
            renderer.setClassificationMax(high)
            layer.setRenderer(renderer)  # a new renderer: the layer tree rebuilds the legend
    layer.triggerRepaint()


def _stretched(shader, low, high):
    """A copy of the colour ramp shader ``shader`` with its items moved linearly from its range
    to ``low…high`` and labelled with their new values."""
    shader = type(shader)(shader)
    start, end = shader.minimumValue(), shader.maximumValue()
    items = shader.colorRampItemList()
    for item in items:
        item.value = low + (item.value - start) * (high - low) / (end - start)
        item.label = f"{item.value:.4g}"
    shader.setColorRampItemList(items)
    shader.setMinimumValue(low)
    shader.setMaximumValue(high)
    return shader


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


def elevation_range(dem, band):
    """The lowest and highest value of band ``band`` of the raster layer ``dem``, from a sample
    of its cells: the range of a mesh's elevation ramp."""
    statistics = dem.dataProvider().bandStatistics(band, STATISTICS_MIN_MAX, QgsRectangle(), _STATISTICS_SAMPLE)
    return statistics.minimumValue, statistics.maximumValue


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
    from .gpkg_writer import store_style

    for output, style in MODEL_OUTPUT_STYLES.get(model.name(), {}).items():
        destination = results.get(output)
        if not destination:
            continue
        store_style(destination, style)
        definition = model.parameterDefinition(output)
        set_up_on_completion(context, destination, style=style,
                             name=definition.description() if definition is not None else None)


class _LayerSetup(QgsProcessingLayerPostProcessorInterface):
    """The post-processor of :func:`set_up_on_completion`.

    The context keeps a plain pointer to its post-processors, and the algorithm instance that
    ran is deleted before the layers are loaded, so the post-processors live in ``_by_source``:
    one per output, replaced when the same output is written again.  A run's layers are those
    its context loads; each is placed among those loaded before it.
    """

    _by_source = {}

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
        loaded = [project.mapLayer(setup.layer_id) for source, setup in self._by_source.items()
                  if source in run and setup.layer_id not in (None, layer.id())]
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
    position = next(index for index, child in enumerate(children)
                    if QgsLayerTree.isLayer(child) and child.layerId() == node.layerId())
    if target is None or target in (position, position + 1):
        return
    parent.insertChildNode(target, node.clone())  # before the original goes, so the layer stays in the project
    parent.removeChildNode(node)
