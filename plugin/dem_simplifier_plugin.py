"""The QGIS plugin: registers the Processing provider, with or without a GUI."""

from qgis.core import QgsApplication

from .provider import DemSimplifierProvider


class DemSimplifierPlugin:
    """Plugin entry object created by ``classFactory``.

    QGIS calls ``initGui`` in the desktop application and only ``initProcessing`` under
    qgis_process, where ``iface`` is None; the plugin has no GUI of its own beyond its provider.
    """

    def __init__(self, iface):
        self.iface = iface
        self.provider = None

    def initProcessing(self):
        if self.provider is None:
            self.provider = DemSimplifierProvider()
            QgsApplication.processingRegistry().addProvider(self.provider)

    def initGui(self):
        self.initProcessing()

    def unload(self):
        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)
            self.provider = None
