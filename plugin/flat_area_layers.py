"""simplifypoints' flat areas (FLAT_AREAS) as the horizontal triangles of Agarwal & Suri's
Theorem 7.4: each polygon reprojected to the points' CRS (said in the log), checked, given its z and
triangulated (:func:`..core.partition.flat_terrain.polygon_triangles`).  Every refusal is a
QgsProcessingException naming the feature id."""

import math

import numpy as np
from qgis.core import (
    NULL,
    QgsCoordinateTransform,
    QgsCsException,
    QgsGeometry,
    QgsGeometryCollection,
    QgsProcessingException,
    QgsWkbTypes,
)

from ..core.errors import InputError
from ..core.partition.flat_terrain import polygon_triangles


def read_flat_areas(algorithm, name, z_name, source, z_field, crs, extent, context, feedback):
    """The horizontal triangles ``(t, 3, 2)`` and their heights ``(t,)`` of the polygon layer
    ``source`` (parameter ``name``; its z field parameter ``z_name``), in ``crs``; None, None
    for a layer without features.

    Each polygon's z is its field ``z_field``, or without one its vertices' common Z.  Refused,
    naming the feature: a feature without geometry, one that cannot be reprojected, an invalid
    polygon, no z (or vertices of different Z), a polygon wholly outside the rectangle ``extent``
    (the points'), and two polygons that overlap in more than their boundaries.
    """
    tr = algorithm.tr
    if not z_field and not QgsWkbTypes.hasZ(source.wkbType()):
        raise QgsProcessingException(
            tr("{} has no Z coordinates: choose the field that holds each flat area's elevation ({}).").format(
                name, z_name
            )
        )
    transform = None
    if source.sourceCrs().isValid() and source.sourceCrs() != crs:
        feedback.pushInfo(
            tr("Reprojected {} from {} to the points' {}.").format(name, source.sourceCrs().authid(), crs.authid())
        )
        transform = QgsCoordinateTransform(source.sourceCrs(), crs, context.transformContext())
    triangles, heights, kept = [], [], []
    for feature in source.getFeatures():
        if feedback.isCanceled():
            raise QgsProcessingException(tr("Cancelled: no output was written."))
        fid = feature.id()
        geometry = QgsGeometry(feature.geometry())
        if geometry.isNull() or geometry.isEmpty():
            raise QgsProcessingException(tr("Feature {} of {} has no geometry: remove it.").format(fid, name))
        if transform is not None:
            try:
                geometry.transform(transform)
            except QgsCsException as error:
                raise QgsProcessingException(
                    tr("Feature {} of {} cannot be reprojected to the points' CRS ({}): check the layer's CRS.").format(
                        fid, name, error
                    )
                ) from None
        errors = geometry.validateGeometry()
        if errors:
            raise QgsProcessingException(
                tr("Feature {} of {} is not a valid polygon ({}): repair it (Processing: Fix geometries).").format(
                    fid, name, errors[0].what()
                )
            )
        if not geometry.boundingBox().intersects(extent):
            raise QgsProcessingException(
                tr("Feature {} of {} lies outside the points' extent: move it over the points or remove it.").format(
                    fid, name
                )
            )
        for other_fid, other in kept:
            if geometry.intersects(other) and geometry.intersection(other).area() > 0:
                raise QgsProcessingException(
                    tr("Features {} and {} of {} overlap: flat areas must not overlap (merge or cut them).").format(
                        other_fid, fid, name
                    )
                )
        z = _flat_z(algorithm, name, z_name, fid, geometry, feature[z_field] if z_field else None, z_field)
        for rings in _polygon_rings(geometry):
            try:
                parts = polygon_triangles(rings)
            except InputError as error:
                raise QgsProcessingException(
                    tr("Feature {} of {}: {}.").format(fid, name, str(error).rstrip("."))
                ) from None
            triangles.append(parts)
            heights.append(np.full(len(parts), z))
        kept.append((fid, geometry))
    if not triangles:
        return None, None
    return np.concatenate(triangles), np.concatenate(heights)


def _flat_z(algorithm, name, z_name, fid, geometry, value, z_field):
    """The elevation of flat area ``fid``: the field's value, else its vertices' common Z."""
    tr = algorithm.tr
    if z_field:
        try:
            z = float(value) if value is not None and value != NULL else math.nan
        except (TypeError, ValueError):
            z = math.nan
        if not math.isfinite(z):
            raise QgsProcessingException(
                tr("Feature {} of {} has no numeric elevation in field {} (got {!r}): fill it in.").format(
                    fid, name, z_field, value
                )
            )
        return z
    zs = {vertex.z() for vertex in geometry.vertices()}
    if len(zs) != 1 or not math.isfinite(next(iter(zs))):
        raise QgsProcessingException(
            tr(
                "Feature {} of {} is not flat: its vertices' Z range from {:g} to {:g}; choose a field with each flat "
                "area's elevation ({})."
            ).format(fid, name, min(zs), max(zs), z_name)
        )
    return zs.pop()


def _polygon_rings(geometry):
    """For each polygon part: its exterior ring then its holes, each as an (k, 2) array."""
    abstract = geometry.constGet()
    if QgsWkbTypes.isCurvedType(abstract.wkbType()):
        abstract = abstract.segmentize()
    parts = (
        [abstract.geometryN(i) for i in range(abstract.numGeometries())]
        if isinstance(abstract, QgsGeometryCollection)
        else [abstract]
    )
    return [
        [_ring_xy(part.exteriorRing())] + [_ring_xy(part.interiorRing(i)) for i in range(part.numInteriorRings())]
        for part in parts
    ]


def _ring_xy(ring):
    return np.array([[ring.xAt(i), ring.yAt(i)] for i in range(ring.numPoints())], dtype=np.float64)
