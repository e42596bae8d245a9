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
from xml.etree import ElementTree

from qgis.core import (
    QgsProviderRegistry,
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
# Points in a band's statistics: the elevation ramp of a mesh needs no more.
_STATISTICS_SAMPLE = 250_000


def style_qml(style, value_range=None):
    """The ``.qml`` text of the style ``style`` (a file in resources/styles); with
    ``value_range`` ``(low, high)``, the colour ramp of a raster or mesh style, written for -1…1
    or 0…1, is stretched linearly to ``low…high`` and its items labelled with their new values.

    The text is rewritten, not a layer: a layer without data has no renderer to carry the ramp
    from QGIS 3.40 on.
    """
    text = (STYLES / style).read_text(encoding="utf-8")
    if value_range is None:
        return text
    low, high = map(float, value_range)
    doctype, body = _split_doctype(text)
    root = ElementTree.fromstring(body)
    for shader in root.iter("colorrampshader"):
        start, end = float(shader.get("minimumValue")), float(shader.get("maximumValue"))
        for item in shader.iter("item"):
            value = low + (float(item.get("value")) - start) * (high - low) / (end - start)
            item.set("value", repr(value))
            item.set("label", f"{value:.4g}")
        shader.set("minimumValue", repr(low))
        shader.set("maximumValue", repr(high))
    # The renderer's classification range (a raster) or the scalar settings' (a mesh).
    for element in root.iter():
        for low_name, high_name in (("classificationMin", "classificationMax"), ("min-val", "max-val")):
            if low_name in element.attrib:
                element.set(low_name, repr(low))
                element.set(high_name, repr(high))
    return doctype + ElementTree.tostring(root, encoding="unicode")


def _split_doctype(text):
    """``(doctype line, the rest)`` of a ``.qml`` text; QGIS reads a style by its ``qgis`` doctype."""
    if text.startswith("<!DOCTYPE"):
        line, _, rest = text.partition("\n")
        return line + "\n", rest
    return "", text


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
    """Load the style ``style`` (a file in resources/styles) into ``layer``, its colour ramp
    stretched over ``value_range`` as :func:`style_qml` stretches it; the renderer is set anew, so
    that the legend shows the stretched ramp.

    Raises
    ------
    ValueError
        If QGIS cannot read the style.
    """
    document = QDomDocument()
    document.setContent(style_qml(style, value_range))
    ok, message = layer.importNamedStyle(document)
    if not ok:
        raise ValueError(f"cannot apply the style {style}: {message}")
    layer.triggerRepaint()


def elevation_range(dem, band):
    """The lowest and highest value of band ``band`` of the raster layer ``dem``, from a sample
    of its cells: the range of a mesh's elevation ramp."""
    statistics = dem.dataProvider().bandStatistics(band, STATISTICS_MIN_MAX, QgsRectangle(), _STATISTICS_SAMPLE)
    return statistics.minimumValue, statistics.maximumValue
