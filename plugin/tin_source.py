"""Layers of triangles from any tool as arrays of corners, for the core to judge.

A TIN layer may hold PolygonZ triangles (this plugin, QGIS's writer), MultiPolygonZ features of
one or more triangles, or TIN / Triangle / PolyhedralSurface geometries (GDAL, tin-terrain,
LandXML imports).  Each geometry is read through OGR from its WKB, which names every one of those
types the same way in every QGIS version (:mod:`..core.report.triangles`).
"""

import math

import numpy as np
from qgis.core import NULL, QgsFeatureRequest, QgsWkbTypes

from ..core.report.triangles import wkb_triangles


def triangle_corners(source, destination_crs, transform_context, feedback):
    """The corners of every triangle of a feature source, in ``destination_crs``.

    Parameters
    ----------
    source : QgsFeatureSource
        Polygon-type features with Z.
    destination_crs : QgsCoordinateReferenceSystem
        The CRS to read the geometries in (QGIS reprojects them as it reads).
    transform_context : QgsCoordinateTransformContext
    feedback : QgsProcessingFeedback
        Progress and cancel.

    Returns
    -------
    corners : ndarray of float64, shape (m, 3, 3)
        ``x, y, z`` of the corners of each triangle.
    n_non_triangles : int
        Features with a part that is not a triangle (a polygon of more or fewer than three
        corners, or with holes); their triangle parts are kept, the other parts left out.

    Raises
    ------
    ValueError
        If the layer has no Z, or is empty.
    """
    corners, n_non_triangles, _ = triangles_and_values(source, destination_crs, transform_context, feedback)
    return corners, n_non_triangles


def triangles_and_values(source, destination_crs, transform_context, feedback, field=None):
    """:func:`triangle_corners`, and the value of the numeric ``field`` of each triangle's
    feature (an ndarray of shape (m,), NaN where it is null; None without a field)."""
    if not QgsWkbTypes.hasZ(source.wkbType()):
        raise ValueError(
            "the TIN layer has no Z: its triangles carry no elevation; give a PolygonZ, MultiPolygonZ or "
            "TIN layer (for example the output of Simplify DEM to TIN)"
        )
    request = QgsFeatureRequest().setDestinationCrs(destination_crs, transform_context)
    if field is None:
        request.setNoAttributes()
    else:
        request.setSubsetOfAttributes([field], source.fields())
    total = source.featureCount()
    step = 100.0 / total if total > 0 else 0.0
    corners, values, n_non_triangles = [], [], 0
    for current, feature in enumerate(source.getFeatures(request)):
        if feedback.isCanceled():
            break
        triangles, complete = _triangles(feature.geometry())
        corners.extend(triangles)
        if field is not None:
            value = feature[field]
            values.extend([math.nan if value is None or value == NULL else float(value)] * len(triangles))
        n_non_triangles += not complete
        feedback.setProgress(current * step)
    if not corners and not n_non_triangles:
        raise ValueError("the TIN layer has no feature: give a layer of triangles")
    corners = np.array(corners, dtype=np.float64).reshape(-1, 3, 3)
    return corners, n_non_triangles, None if field is None else np.array(values, dtype=np.float64)


def _triangles(geometry):
    """The triangles of a QGIS geometry as lists of three (x, y, z), and whether it has no other
    part (:func:`..core.report.triangles.wkb_triangles`)."""
    if geometry.isNull():
        return [], False
    return wkb_triangles(bytes(geometry.asWkb()))
