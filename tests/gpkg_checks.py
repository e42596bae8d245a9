"""GeoPackages as QGIS users see them, for the tests that list what a file holds."""

from osgeo import ogr

# The table in which QGIS keeps a GeoPackage's layer styles (and the plugin its default styles):
# GDAL lists it as a layer, QGIS hides it.
STYLES_TABLE = "layer_styles"


def data_layers(path):
    """The names of the layers of the GeoPackage ``path``, in GDAL's order, its styles table left out."""
    dataset = ogr.Open(str(path))
    return [layer.GetName() for layer in dataset if layer.GetName() != STYLES_TABLE]
