"""QGIS side of DEM Simplifier: the plugin, its Processing provider and algorithms."""
