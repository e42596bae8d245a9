"""Layers of triangles from any tool as arrays of corners, read through OGR, for the error report.

A TIN layer may hold PolygonZ triangles (this library, QGIS's writer), MultiPolygonZ features of
one or more triangles, or TIN / Triangle / PolyhedralSurface geometries (GDAL, tin-terrain,
LandXML imports).  Each geometry is read from its WKB (:func:`wkb_triangles`), which names every
one of those types the same way; :func:`read_triangle_corners` reads a whole vector file so.
"""

import os

import numpy as np

from ..errors import InputError
from ..sampling import gdal_call

# OGR geometry types whose parts are the triangles (or polygons) of a feature, and the surfaces.
_COLLECTION_NAMES = ("wkbMultiPolygon", "wkbGeometryCollection", "wkbTIN", "wkbPolyhedralSurface")
_SURFACE_NAMES = ("wkbPolygon", "wkbTriangle")


def wkb_triangles(wkb):
    """The triangles of the geometry ``wkb`` (bytes) as lists of three ``(x, y, z)``, and whether
    it has no other part (a polygon of more or fewer than three corners, or with holes)."""
    from osgeo import ogr

    collections = {getattr(ogr, name) for name in _COLLECTION_NAMES}
    surfaces = {getattr(ogr, name) for name in _SURFACE_NAMES}
    # The root owns its parts: it must outlive every reference to them.
    root = ogr.CreateGeometryFromWkb(wkb)
    stack = [root]
    triangles, complete = [], True
    while stack:
        part = stack.pop()
        kind = ogr.GT_Flatten(part.GetGeometryType())
        if kind in collections:
            stack.extend(part.GetGeometryRef(i) for i in range(part.GetGeometryCount()))
        elif kind in surfaces and part.GetGeometryCount() == 1:
            ring = part.GetGeometryRef(0).GetPoints()
            if ring and ring[0] == ring[-1]:
                ring = ring[:-1]
            if len(ring) == 3:
                triangles.append(ring)
            else:
                complete = False
        else:
            complete = False
    return triangles, complete


def read_triangle_corners(path, layer=None, crs_wkt=""):
    """The corners of every triangle of a vector layer, in the CRS ``crs_wkt``.

    Parameters
    ----------
    path : str or os.PathLike
        A vector file OGR reads (a GeoPackage, a shapefile, …).
    layer : str, optional
        The layer's name; by default the file's first layer.
    crs_wkt : str
        The CRS to read the triangles in (the DEM's): they are reprojected from the layer's when
        it differs; empty when the DEM has none, and the coordinates are taken as they are.

    Returns
    -------
    corners : ndarray of float64, shape (m, 3, 3)
        ``x, y, z`` of the corners of each triangle.
    n_non_triangles : int
        Features with a part that is not a triangle; their triangle parts are kept.

    Raises
    ------
    InputError
        If the file is not a vector file OGR reads, has no such layer, has no Z or no feature, or
        has no CRS while ``crs_wkt`` names one.
    """
    from osgeo import gdal, ogr

    path = os.fspath(path)
    flags = gdal.OF_VECTOR | gdal.OF_READONLY | gdal.OF_VERBOSE_ERROR
    dataset = gdal_call(gdal.OpenEx, path, flags, what=f"not a vector file GDAL can read: {path}")
    source = dataset.GetLayerByName(layer) if layer else dataset.GetLayer(0)
    if source is None:
        names = ", ".join(dataset.GetLayer(i).GetName() for i in range(dataset.GetLayerCount()))
        raise InputError(f"{path} has no layer {layer!r}: choose one of {names or 'none (it has no layer)'}")
    if not ogr.GT_HasZ(source.GetGeomType()) and source.GetGeomType() != ogr.wkbUnknown:
        raise InputError(
            "the TIN layer has no Z: its triangles carry no elevation; give a PolygonZ, MultiPolygonZ or "
            "TIN layer (for example the output of dem-simplifier simplify)"
        )
    transform = _transform(source.GetSpatialRef(), crs_wkt)
    corners, n_non_triangles = [], 0
    for feature in source:
        geometry = feature.GetGeometryRef()
        if geometry is None:
            n_non_triangles += 1
            continue
        if transform is not None:
            geometry.Transform(transform)
        triangles, complete = wkb_triangles(bytes(geometry.ExportToIsoWkb()))
        corners.extend(triangles)
        n_non_triangles += not complete
    if not corners and not n_non_triangles:
        raise InputError("the TIN layer has no feature: give a layer of triangles")
    return np.array(corners, dtype=np.float64).reshape(-1, 3, 3), n_non_triangles


def _transform(layer_srs, crs_wkt):
    """The transformation from the layer's SRS to ``crs_wkt``, or None when none is needed."""
    from osgeo import osr

    if not crs_wkt:
        return None
    if layer_srs is None:
        raise InputError(
            "the TIN layer has no CRS while the DEM has one: give the TIN its CRS (e.g. ogr2ogr -a_srs) and run again"
        )
    layer_srs, target = layer_srs.Clone(), osr.SpatialReference()
    target.ImportFromWkt(crs_wkt)
    for srs in (layer_srs, target):
        srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
    if layer_srs.IsSame(target):
        return None
    return osr.CoordinateTransformation(layer_srs, target)
