"""The default styles of the result layers, as stored with each output and applied to loaded layers.

The styles, their names and their text are the core's (:mod:`..core.styles`, the ``.qml`` files of
resources/styles), as is writing one beside a file output.  What needs QGIS is here: a GeoPackage
layer's stored style with its SLD (:func:`stored_style`), stored once a feature sink has written the
layer (:func:`store_style`); :func:`apply_style` gives a loaded layer its style, a raster's or
mesh's colour ramp stretched over its values.
"""

import os

from qgis.core import (
    QgsProviderRegistry,
    QgsRectangle,
    QgsVectorLayer,
    QgsWkbTypes,
)
from qgis.PyQt.QtXml import QDomDocument

from ..core.gpkg import write_style
from ..core.styles import (
    CONSTRAINED_TIN_STYLE,
    ELEVATION_STYLE,
    ERROR_STYLE,
    MESH_STYLE,
    PARTITION_STYLE,
    PROFILE_STYLE,
    SAMPLE_STYLE,
    TIN_STYLE,
    VERTEX_STYLE,
    layer_style,
    sidecar_style_path,
    style_qml,
    write_style_beside,
    write_style_file,
)
from .compat import STATISTICS_MIN_MAX

# What the algorithms take from here: the core's styles and what needs QGIS.
__all__ = [
    "CONSTRAINED_TIN_STYLE",
    "ELEVATION_STYLE",
    "ERROR_STYLE",
    "MESH_STYLE",
    "PARTITION_STYLE",
    "PROFILE_STYLE",
    "SAMPLE_STYLE",
    "TIN_STYLE",
    "VERTEX_STYLE",
    "apply_style",
    "elevation_range",
    "store_style",
    "stored_style",
    "style_qml",
    "write_style_beside",
]

# Points in a band's statistics: the elevation ramp of a mesh needs no more.
_STATISTICS_SAMPLE = 250_000


def stored_style(style, wkb_type):
    """The :class:`..core.gpkg.LayerStyle` that stores the style ``style`` of a layer of geometry
    ``wkb_type`` in a GeoPackage, with its SLD as QGIS stores it beside the ``.qml``."""
    layer = QgsVectorLayer(f"{QgsWkbTypes.displayString(wkb_type)}?", "style", "memory")
    apply_style(layer, style)
    document = QDomDocument()
    layer.exportSldStyle(document, "")
    return layer_style(style, document.toString())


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
