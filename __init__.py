"""DEM Simplifier QGIS plugin: DEM rasters to TINs within a vertical tolerance."""


def classFactory(iface):  # noqa: N802 -- the name QGIS looks for
    from .plugin.dem_simplifier_plugin import DemSimplifierPlugin

    return DemSimplifierPlugin(iface)
