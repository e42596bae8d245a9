"""What a layer opens with: its renderer as QGIS saves it, and the one its default style gives.

Shared by the plugin's style tests and the command line's, which store the same styles; QGIS is
imported inside the functions, so that the tests without QGIS can import the module.
"""

import re


def renderer_xml(layer):
    """The layer's renderer as QGIS writes it to a style, without the ids QGIS 3.30 and later give
    each symbol layer afresh whenever it is made."""
    from qgis.core import QgsReadWriteContext
    from qgis.PyQt.QtXml import QDomDocument

    document = QDomDocument()
    document.appendChild(layer.renderer().save(document, QgsReadWriteContext()))
    return re.sub(r' id="\{[0-9a-f-]+\}"', "", document.toString())


def styled_like(style, layer):
    """The renderer of ``style`` (a file in resources/styles) given to a layer of ``layer``'s geometry."""
    from qgis.core import QgsVectorLayer, QgsWkbTypes

    from dem_simplifier.plugin.styles import apply_style

    model = QgsVectorLayer(f"{QgsWkbTypes.displayString(layer.wkbType())}?", "model", "memory")
    apply_style(model, style)
    return renderer_xml(model)
