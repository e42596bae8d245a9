"""DEM Simplifier core: DEM rasters to triangulated irregular networks with a vertical error bound.

The package depends on numpy, scipy and GDAL only and never imports qgis, so it can be used from
plain Python as well as from the QGIS plugin.
"""
