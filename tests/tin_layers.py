"""Layers of triangles written with plain OGR, as other tools write them, for the export tests."""

from osgeo import ogr, osr
from terrain import GEOTRANSFORM, fractal_terrain

from dem_simplifier.core.sampling import grid_from_array
from dem_simplifier.core.tin.grid_tin import simplify_grid

UTM = 32613


def utm_wkt():
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(UTM)
    return srs.ExportToWkt()


def write_tin_layer(path, corners, values=None, geometry="PolygonZ", epsg=UTM):
    """A GeoPackage of triangles (one feature each, or one TIN feature) with a numeric field, by plain OGR."""
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(epsg)
    dataset = ogr.GetDriverByName("GPKG").CreateDataSource(str(path))
    kind = {"PolygonZ": ogr.wkbPolygon25D, "TIN": ogr.wkbTINZ, "squares": ogr.wkbPolygon25D}[geometry]
    layer = dataset.CreateLayer("tin", srs, kind)
    layer.CreateField(ogr.FieldDefn("value", ogr.OFTReal))
    rings = [", ".join(" ".join(f"{c:.17g}" for c in point) for point in (*t, t[0])) for t in corners]
    if geometry == "TIN":
        wkts = [f"TIN Z ({', '.join(f'(({ring}))' for ring in rings)})"]
    elif geometry == "squares":  # polygons with Z that are no triangles
        wkts = ["POLYGON Z ((0 0 1, 1 0 1, 1 1 1, 0 1 1, 0 0 1))", "POLYGON Z ((2 0 1, 3 0 1, 3 1 1, 2 1 1, 2 0 1))"]
    else:
        wkts = [f"POLYGON Z (({ring}))" for ring in rings]
    layer.StartTransaction()
    for index, wkt in enumerate(wkts):
        feature = ogr.Feature(layer.GetLayerDefn())
        feature.SetGeometry(ogr.CreateGeometryFromWkt(wkt))
        if values is not None:
            feature["value"] = float(values[index])
        layer.CreateFeature(feature)
    layer.CommitTransaction()
    dataset = None
    return path


def foreign_tin_layer(path):
    """A UTM ε-TIN of a fractal terrain written to ``path``: (path, its corners, each triangle's mean elevation)."""
    tin = simplify_grid(grid_from_array(fractal_terrain(65, seed=7, relief=400.0), GEOTRANSFORM), 5.0)
    corners = tin.vertices[tin.triangles]
    values = corners[:, :, 2].mean(axis=1)
    return write_tin_layer(path, corners, values), corners, values
