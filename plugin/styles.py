"""The default styles of the result layers, as files and as stored with each output.

Styles are the ``.qml`` files of resources/styles.  Every output carries its default style, so that
it opens styled wherever it is opened (a model, drag and drop, a later session): a GeoPackage layer
in the file's ``layer_styles`` table (:func:`stored_style`), another file as a ``.qml`` of the same
base name beside it (:func:`sidecar_style_path`), which QGIS reads when it opens the file, written
in the output's staging folder so that it moves into place with it (:func:`write_style_beside`), or
once a feature sink has written the layer (:func:`store_style`).  :func:`apply_style` gives a
loaded layer its style, a raster's or mesh's colour ramp stretched over its values.
"""

import os
from pathlib import Path

from qgis.core import (
    QgsMapLayer,
    QgsMeshLayer,
    QgsProviderRegistry,
    QgsRasterLayer,
    QgsRectangle,
    QgsVectorLayer,
    QgsWkbTypes,
)
from qgis.PyQt.QtXml import QDomDocument

from ..core.gpkg import LayerStyle, write_style
from .compat import STATISTICS_MIN_MAX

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
# Points in a band's statistics: the elevation ramp of a mesh needs no more.
_STATISTICS_SAMPLE = 250_000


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
    return LayerStyle(
        Path(style).stem, style_qml(style), document.toString(), "The default style of DEM Simplifier's output"
    )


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


def elevation_range(dem, band):
    """The lowest and highest value of band ``band`` of the raster layer ``dem``, from a sample
    of its cells: the range of a mesh's elevation ramp."""
    statistics = dem.dataProvider().bandStatistics(band, STATISTICS_MIN_MAX, QgsRectangle(), _STATISTICS_SAMPLE)
    return statistics.minimumValue, statistics.maximumValue
