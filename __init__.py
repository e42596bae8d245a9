"""DEM Simplifier QGIS plugin: DEM rasters to TINs within a vertical tolerance."""


def classFactory(iface):
    from .plugin.dem_simplifier_plugin import DemSimplifierPlugin

    return DemSimplifierPlugin(iface)
