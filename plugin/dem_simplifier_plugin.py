"""The QGIS plugin: registers the Processing provider, with or without a GUI, and with a GUI the
menu entry of the optional packages' dialog."""

from qgis.core import QgsApplication
from qgis.PyQt.QtGui import QIcon

try:
    from qgis.PyQt.QtGui import QAction  # Qt 6
except ImportError:
    from qgis.PyQt.QtWidgets import QAction  # Qt 5

from ..core.install import DIALOG_ACTION, PLUGIN_MENU
from .algorithm import ICONS
from .package_dialog import PackageDialog
from .provider import DemSimplifierProvider

# The plugin's submenu of Plugins, as iface names it ("&" marks its keyboard shortcut).
MENU = f"&{PLUGIN_MENU}"


class DemSimplifierPlugin:
    """Plugin entry object created by ``classFactory``.

    QGIS calls ``initGui`` in the desktop application and only ``initProcessing`` under
    qgis_process, where ``iface`` is None; the plugin's own GUI is its entry in the Plugins menu,
    Optional packages…, which opens :class:`.package_dialog.PackageDialog`.
    """

    def __init__(self, iface):
        self.iface = iface
        self.provider = None
        self.package_action = None
        self.package_dialog = None

    def initProcessing(self):
        if self.provider is None:
            self.provider = DemSimplifierProvider()
            QgsApplication.processingRegistry().addProvider(self.provider)

    def initGui(self):
        self.initProcessing()
        if self.iface is None or self.package_action is not None:
            return
        self.package_action = QAction(QIcon(str(ICONS / "dem_simplifier.svg")), DIALOG_ACTION, self.iface.mainWindow())
        self.package_action.triggered.connect(self.show_package_dialog)
        self.iface.addPluginToMenu(MENU, self.package_action)

    def show_package_dialog(self):
        """Open the optional packages' dialog, or bring it to the front with its states refreshed."""
        if self.package_dialog is None:
            self.package_dialog = PackageDialog(self.iface.mainWindow())
        self.package_dialog.refresh()
        self.package_dialog.show()
        self.package_dialog.raise_()
        self.package_dialog.activateWindow()

    def unload(self):
        if self.package_dialog is not None:
            self.package_dialog.stop()
            self.package_dialog.deleteLater()
            self.package_dialog = None
        if self.package_action is not None:
            self.iface.removePluginMenu(MENU, self.package_action)
            self.package_action.deleteLater()
            self.package_action = None
        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)
            self.provider = None
