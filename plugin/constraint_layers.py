"""Vector layers read for the algorithms' constraints: simplifydem's breaklines, flat areas and
boundary (:class:`ConstraintReader`, the core's :class:`..core.constraints.lines.Constraints`)
and simplifypoints' flat areas (:class:`LayerReader` and :func:`common_z`; the elevation field is
read by the core's :func:`..core.constraints.vector_files.field_z`).

Only translation lives here, the same for both: each layer's features are reprojected to the
target CRS (with the project's transform context, said in the log), features without geometry
are left out with a warning, polygons that are not valid (GEOS) are refused, curved geometries
are segmentized, and every part of a multi-part feature is read on its own under the feature's
id, which every refusal names.  For the DEM, world coordinates become the grid coordinates the
core works in (:func:`..core.sampling.grid_positions`: the centre of cell (row, col) at (col,
row)) and a line keeps its Z (None where the layer has none: the core then takes the DEM's along
it).  What the core checks (lines outside the DEM, overlapping flat areas, crossings) it refuses
itself.
"""

import math

import numpy as np
from qgis.core import (
    NULL,
    Qgis,
    QgsCoordinateTransform,
    QgsCsException,
    QgsFeatureRequest,
    QgsGeometryCollection,
    QgsWkbTypes,
)

from ..core.constraints.lines import Boundary, Breakline, Constraints, FlatArea
from ..core.constraints.vector_files import field_z, line_z
from ..core.errors import Cancelled
from ..core.sampling import grid_positions


class LayerReader:
    """Reads the features of vector layers in the CRS ``crs`` (of ``whose``: "the DEM's", "the
    points'", as messages say it), reprojecting with ``transform_context``, logging to
    ``feedback``.

    Methods take the layer's parameter ``name`` (FLAT_AREAS…), which their messages name, and a
    ``QgsFeatureSource``; they raise ValueError naming the feature at fault, or Cancelled (the
    algorithm's ``core_errors`` makes either a ``QgsProcessingException``).
    """

    def __init__(self, crs, transform_context, feedback, whose="the DEM's"):
        self.crs, self.whose = crs, whose
        self.transform_context, self.feedback = transform_context, feedback

    def geometries(self, name, source, field=None):
        """``(feature id, geometry in the target CRS, value of ``field`` or None)`` of every
        feature with a geometry (NULL values as None); the others are said in a warning."""
        request = QgsFeatureRequest()
        if field:
            request.setSubsetOfAttributes([field], source.fields())
        else:
            request.setNoAttributes()
        transform = self._transform(name, source)
        skipped = []
        for feature in source.getFeatures(request):
            if self.feedback.isCanceled():
                raise Cancelled()
            geometry = feature.geometry()
            if geometry.isNull() or geometry.isEmpty():
                skipped.append(feature.id())
                continue
            if transform is not None:
                try:
                    geometry.transform(transform)
                except QgsCsException as error:
                    raise ValueError(
                        f"feature {feature.id()} of {name} cannot be reprojected from {_crs_name(source.sourceCrs())} "
                        f"to {self.whose} {_crs_name(self.crs)} ({error}): check the layer's CRS"
                    ) from None
            value = feature[field] if field else None
            yield feature.id(), geometry, None if value is None or value == NULL else value
        if skipped:
            listed = ", ".join(map(str, skipped[:10])) + (", …" if len(skipped) > 10 else "")
            self.feedback.pushWarning(
                f"{name}: {len(skipped)} feature(s) without geometry left out (feature ids {listed})."
            )

    def _transform(self, name, source):
        """The transform of ``source`` to the target CRS, said in the log; None when it is in it
        already, or has no CRS (taken as the target's, with a warning)."""
        crs = source.sourceCrs()
        if not crs.isValid():
            self.feedback.pushWarning(
                f"{name} has no CRS: its coordinates are taken in {self.whose}, {_crs_name(self.crs)}."
            )
            return None
        if crs == self.crs:
            return None
        self.feedback.pushInfo(f"Reprojected {name} from {_crs_name(crs)} to {_crs_name(self.crs)}.")
        return QgsCoordinateTransform(crs, self.crs, self.transform_context)

    def polygons(self, name, fid, geometry):
        """The rings of each polygon part of the valid polygon ``geometry``: the exterior, then
        the holes, each ``(x, y)`` of its vertices without the repeated last one."""
        errors = geometry.validateGeometry(Qgis.GeometryValidationEngine.Geos)
        if errors:
            error = errors[0]
            where = f" at {error.where().x():.10g}, {error.where().y():.10g}" if error.hasWhere() else ""
            raise ValueError(
                f"feature {fid} of {name} is not a valid polygon ({error.what()}{where}): repair it (Processing: Fix "
                "geometries) or remove it"
            )
        polygons = []
        for part in _parts(geometry):
            rings = [part.exteriorRing()] + [part.interiorRing(i) for i in range(part.numInteriorRings())]
            polygons.append(tuple(_open_ring(ring) for ring in rings))
        return polygons


class ConstraintReader(LayerReader):
    """Reads simplifydem's constraint layers into grid coordinates of the DEM of CRS ``crs`` and
    geotransform ``geotransform`` (see :class:`LayerReader`; ``name`` BREAKLINES…)."""

    def __init__(self, crs, geotransform, transform_context, feedback):
        super().__init__(crs, transform_context, feedback)
        self.geotransform = geotransform

    def constraints(self, breaklines=None, hard=True, flat_areas=None, flat_z_field=None, boundary=None):
        """The :class:`Constraints` of the ``(name, source)`` pairs given (None: no such layer);
        ``hard`` for the breaklines' type, ``flat_z_field`` the flat areas' z field (None or "":
        the core's default, the lowest valid DEM value inside)."""
        return Constraints(
            breaklines=self.breaklines(*breaklines, hard) if breaklines else (),
            flat_areas=self.flat_areas(*flat_areas, flat_z_field) if flat_areas else (),
            boundary=self.boundary(*boundary) if boundary else (),
        )

    def breaklines(self, name, source, hard):
        """One :class:`Breakline` per line part, with its vertices' Z when the layer has Z."""
        lines = []
        for fid, geometry, _ in self.geometries(name, source):
            for part in _parts(geometry):
                x, y, z = _vertices(part)
                cols, rows = grid_positions(self.geotransform, x, y)
                lines.append(Breakline(fid, cols, rows, line_z(name, fid, z), hard))
        return tuple(lines)

    def flat_areas(self, name, source, z_field=None):
        """One :class:`FlatArea` per polygon part, its z from ``z_field`` (NULL: the core's default)."""
        areas = []
        for fid, geometry, value in self.geometries(name, source, z_field):
            z = field_z(name, fid, z_field, value, "the lowest valid DEM value inside") if z_field else None
            areas += [FlatArea(fid, rings, z) for rings in self._grid_polygons(name, fid, geometry)]
        return tuple(areas)

    def boundary(self, name, source):
        """One :class:`Boundary` per polygon part."""
        return tuple(
            Boundary(fid, rings)
            for fid, geometry, _ in self.geometries(name, source)
            for rings in self._grid_polygons(name, fid, geometry)
        )

    def _grid_polygons(self, name, fid, geometry):
        """:meth:`polygons`, each ring's ``(cols, rows)`` in the DEM's grid."""
        return [
            tuple(grid_positions(self.geotransform, x, y) for x, y in rings)
            for rings in self.polygons(name, fid, geometry)
        ]


def common_z(name, fid, geometry, field_parameter):
    """The one Z of all the vertices of flat area ``fid``; refused, pointing to the elevation
    field parameter ``field_parameter``, where they differ or are not finite."""
    zs = {vertex.z() for vertex in geometry.vertices()}
    if len(zs) != 1 or not math.isfinite(next(iter(zs))):
        raise ValueError(
            f"feature {fid} of {name} is not flat: its vertices' Z range from {min(zs):g} to {max(zs):g}; choose a "
            f"field with each flat area's elevation ({field_parameter})"
        )
    return zs.pop()


def _parts(geometry):
    """The single parts (QgsLineString, QgsPolygon) of ``geometry``, segmentized when curved."""
    abstract = geometry.constGet()
    if QgsWkbTypes.isCurvedType(abstract.wkbType()):
        abstract = abstract.segmentize()
    if isinstance(abstract, QgsGeometryCollection):
        return [abstract.geometryN(i) for i in range(abstract.numGeometries())]
    return [abstract]


def _open_ring(ring):
    """``(x, y)`` of a closed ring's vertices, its repeated last one left out."""
    x, y, _ = _vertices(ring)
    return x[:-1], y[:-1]


def _vertices(line):
    """``x, y`` and ``z`` (None without Z) of a QgsLineString's vertices, as float64 arrays."""
    points = [(point.x(), point.y(), point.z()) for point in line.vertices()]
    xyz = np.array(points, dtype=np.float64).reshape(-1, 3)
    return xyz[:, 0], xyz[:, 1], xyz[:, 2] if line.is3D() else None


def _crs_name(crs):
    return crs.authid() or crs.description() or "an unnamed CRS"
