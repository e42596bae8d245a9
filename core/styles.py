"""The default styles of the result layers: the QGIS ``.qml`` files of resources/styles, as text.

Every output carries its default style, so that QGIS opens it styled wherever it is opened (a
model, drag and drop, a later session, a file the command line wrote): a GeoPackage layer in the
file's ``layer_styles`` table (:func:`layer_style`, stored by :func:`.gpkg.write_layer`), another
file as a ``.qml`` of the same base name beside it (:func:`sidecar_style_path`), which QGIS reads
when it opens the file, written in the output's staging folder so that it moves into place with it
(:func:`write_style_beside`).  The files ship in the plugin and, as package data, in the library's
wheel, at ``dem_simplifier/resources/styles`` either way.  What needs QGIS (the SLD stored beside
the QML, a style applied to a loaded layer) is the plugin's (plugin/styles.py).
"""

import os
from pathlib import Path
from xml.etree import ElementTree

from .gpkg import LayerStyle

STYLES = Path(__file__).resolve().parent.parent / "resources" / "styles"

# The styles of the outputs.  The TIN is graduated by slope, half transparent over the DEM
# (resources/styles also has tin_max_error.qml, graduated by each triangle's share of the
# largest error).
TIN_STYLE = "tin_slope.qml"
# The same, with the edges a run's constraints mark (the constraint field) drawn over it as blue
# lines by a geometry generator: for the TINs of runs with breaklines, flat areas or a boundary.
CONSTRAINED_TIN_STYLE = "tin_constrained.qml"
VERTEX_STYLE = "tin_vertices.qml"
MESH_STYLE = "tin_mesh.qml"
SAMPLE_STYLE = "sample_points.qml"
PARTITION_STYLE = "partition.qml"
PROFILE_STYLE = "profile_lines.qml"
ERROR_STYLE = "error_diverging.qml"
# Elevations in colour, multiplied with what lies below (a hillshade shows through).
ELEVATION_STYLE = "dem_elevation.qml"
# How a stored default style describes itself in QGIS's style manager.
DESCRIPTION = "The default style of DEM Simplifier's output"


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


def layer_style(style, sld=""):
    """The :class:`.gpkg.LayerStyle` that stores the style ``style`` (a file in resources/styles)
    of a vector layer in a GeoPackage, named after the file; ``sld`` is the same style as OGC SLD,
    which only QGIS writes (QGIS opens the layer with the QML either way)."""
    return LayerStyle(Path(style).stem, style_qml(style), sld, DESCRIPTION)


def sidecar_style_path(path):
    """The ``.qml`` file beside the file ``path`` that QGIS reads as its default style."""
    return os.path.splitext(os.fspath(path))[0] + ".qml"


def write_style_file(path, qml):
    with open(path, "w", encoding="utf-8") as stream:
        stream.write(qml)


def write_style_beside(outputs, path, style, value_range=None):
    """Write the style ``style`` (see :func:`style_qml`) beside the output ``path`` staged in the
    run's ``outputs`` (:class:`.outputs.OutputSet`), to move into place with it."""
    write_style_file(sidecar_style_path(outputs.staged(path)), style_qml(style, value_range))
