"""Breaklines, flat areas and a boundary read from vector files with OGR, as the core's
:class:`.lines.Constraints`: what ``dem-simplifier simplify`` takes without QGIS.

The same translation as simplifydem's (plugin/constraint_layers.py): each layer is reprojected to
the DEM's CRS (with :mod:`osgeo.osr`, x east and y north whatever the CRS's axis order; said in
the log), its world coordinates turned into grid coordinates (:func:`..sampling.grid_positions`:
the centre of cell (row, col) at (col, row)), and every part of a multi-part feature becomes one
constraint with the feature's id (its FID), which every refusal names with the file and layer.
A line keeps its Z (None where the layer has none: the core then takes the DEM's along it).
Features without geometry are left out with a warning; polygons that are not valid are refused;
curved geometries are linearized first.  What the core checks (lines outside the DEM,
overlapping flat areas, crossings) it refuses itself.
"""

import math
import os
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import InputError
from ..sampling import gdal_call, grid_positions
from .lines import Boundary, Breakline, Constraints, FlatArea

_LAYER_SEPARATOR = ":"


@dataclass(frozen=True)
class VectorLayer:
    """A layer of a vector file: ``path``, and the ``layer``'s name (None: the file's first)."""

    path: str
    layer: Optional[str] = None

    @classmethod
    def parse(cls, value):
        """The layer given as ``FILE`` or ``FILE:LAYER`` (an existing file's name is taken whole,
        colons and all)."""
        if os.path.exists(value):
            return cls(value)
        path, separator, layer = value.rpartition(_LAYER_SEPARATOR)
        return cls(path, layer) if separator and path and layer else cls(value)


def read_constraints(
    crs_wkt, geotransform, breaklines=None, hard=True, flat_areas=None, flat_z_field=None, boundary=None, log=print
):
    """The :class:`Constraints` of the :class:`VectorLayer` s given (None: no such layer), in the
    grid of a DEM of CRS ``crs_wkt`` (empty: none, the coordinates taken as they are) and GDAL
    ``geotransform``; ``hard`` for the breaklines' type, ``flat_z_field`` the flat areas' numeric
    z field (None or "": the core's default, the lowest valid DEM value inside); ``log`` takes a
    line of what was done (reprojections, features left out).

    Raises
    ------
    InputError
        Naming the file, the layer and the feature id at fault.
    """
    if flat_z_field and flat_areas is None:
        raise InputError(
            f"the flat areas' elevation field {flat_z_field!r} is given without flat areas: give the flat areas, or "
            "leave the field out"
        )
    reader = _Reader(crs_wkt, geotransform, log)
    return Constraints(
        breaklines=reader.breaklines(breaklines, hard) if breaklines is not None else (),
        flat_areas=reader.flat_areas(flat_areas, flat_z_field) if flat_areas is not None else (),
        boundary=reader.boundary(boundary) if boundary is not None else (),
    )


class _Reader:
    def __init__(self, crs_wkt, geotransform, log):
        from osgeo import osr

        self.geotransform, self.log = geotransform, log
        self.srs = None
        if crs_wkt:
            self.srs = osr.SpatialReference()
            self.srs.ImportFromWkt(crs_wkt)
            self.srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)

    def breaklines(self, source, hard):
        """One :class:`Breakline` per line part, with its vertices' Z when the layer has Z."""
        lines = []
        for name, fid, geometry, _ in self._geometries(source):
            for part in _parts(name, fid, geometry, "a line"):
                x, y, z = _vertices(part)
                cols, rows = grid_positions(self.geotransform, x, y)
                lines.append(Breakline(fid, cols, rows, line_z(name, fid, z), hard))
        return tuple(lines)

    def flat_areas(self, source, z_field):
        """One :class:`FlatArea` per polygon part, its z from ``z_field`` (NULL: the core's default)."""
        areas = []
        for name, fid, geometry, value in self._geometries(source, z_field or None):
            z = field_z(name, fid, z_field, value, "the lowest valid DEM value inside") if z_field else None
            areas += [FlatArea(fid, rings, z) for rings in self._polygons(name, fid, geometry)]
        return tuple(areas)

    def boundary(self, source):
        """One :class:`Boundary` per polygon part."""
        return tuple(
            Boundary(fid, rings)
            for name, fid, geometry, _ in self._geometries(source)
            for rings in self._polygons(name, fid, geometry)
        )

    def _geometries(self, source, field=None):
        """``(name, feature id, geometry in the DEM's CRS, value of ``field`` or None)`` of every
        feature of the :class:`VectorLayer` ``source`` with a geometry; the others are logged."""
        from osgeo import gdal

        flags = gdal.OF_VECTOR | gdal.OF_READONLY | gdal.OF_VERBOSE_ERROR
        dataset = gdal_call(gdal.OpenEx, source.path, flags, what=f"not a vector file GDAL can read: {source.path}")
        layer = dataset.GetLayerByName(source.layer) if source.layer else dataset.GetLayer(0)
        if layer is None:
            names = ", ".join(dataset.GetLayer(i).GetName() for i in range(dataset.GetLayerCount()))
            raise InputError(
                f"{source.path} has no layer {source.layer!r}: choose one of {names or 'none (it has no layer)'}"
            )
        name = f"{source.path} (layer {layer.GetName()})"
        if field:
            _check_numeric_field(name, layer, field)
        transform = self._transform(name, layer)
        skipped = []
        for feature in layer:
            geometry = feature.GetGeometryRef()
            if geometry is None or geometry.IsEmpty():
                skipped.append(feature.GetFID())
                continue
            geometry = geometry.Clone()
            if transform is not None and _transformed(geometry, transform) != 0:
                raise InputError(
                    f"feature {feature.GetFID()} of {name} cannot be reprojected from "
                    f"{_crs_name(layer.GetSpatialRef())} to the DEM's {_crs_name(self.srs)}: check the layer's CRS"
                )
            value = None if not field or feature.IsFieldNull(field) else feature.GetField(field)
            yield name, feature.GetFID(), geometry, value
        if skipped:
            listed = ", ".join(map(str, skipped[:10])) + (", …" if len(skipped) > 10 else "")
            self.log(f"warning: {name}: {len(skipped)} feature(s) without geometry left out (feature ids {listed}).")

    def _transform(self, name, layer):
        """The transformation of ``layer`` to the DEM's CRS, logged; None when it is in it already,
        or either has no CRS (the coordinates taken as they are, with a warning)."""
        from osgeo import osr

        layer_srs = layer.GetSpatialRef()
        if layer_srs is None or self.srs is None:
            missing = f"{name} has no CRS" if layer_srs is None else "the DEM has no CRS"
            if layer_srs is not None or self.srs is not None:
                self.log(f"warning: {missing}: the coordinates of {name} are taken in the DEM's.")
            return None
        layer_srs = layer_srs.Clone()
        layer_srs.SetAxisMappingStrategy(osr.OAMS_TRADITIONAL_GIS_ORDER)
        if layer_srs.IsSame(self.srs):
            return None
        self.log(f"Reprojected {name} from {_crs_name(layer_srs)} to {_crs_name(self.srs)}.")
        return gdal_call(
            osr.CoordinateTransformation,
            layer_srs,
            self.srs,
            what=f"{name} cannot be reprojected from {_crs_name(layer_srs)} to the DEM's {_crs_name(self.srs)}",
        )

    def _polygons(self, name, fid, geometry):
        """The rings, in grid coordinates, of each polygon part of the valid polygon ``geometry``."""
        _parts(name, fid, geometry, "a polygon")  # a polygon, before GEOS says what else it is
        if not geometry.IsValid():
            raise InputError(
                f"feature {fid} of {name} is not a valid polygon: repair it (ogr2ogr -makevalid, or Processing: Fix "
                "geometries) or remove it"
            )
        return [
            tuple(self._open_ring(part.GetGeometryRef(i)) for i in range(part.GetGeometryCount()))
            for part in _parts(name, fid, geometry, "a polygon")
        ]

    def _open_ring(self, ring):
        """``(cols, rows)`` of a closed ring's vertices, its repeated last one left out."""
        x, y, _ = _vertices(ring)
        return grid_positions(self.geotransform, x[:-1], y[:-1])


def line_z(name, fid, z):
    """The Z of a breakline's vertices: None without Z, or where every one is NaN (the DEM's then);
    a line with some vertices without Z is refused."""
    if z is None or np.isnan(z).all():
        return None
    missing = np.flatnonzero(np.isnan(z))
    if len(missing):
        raise InputError(
            f"feature {fid} of {name} has no Z at its vertex {missing[0] + 1} of {len(z)}: give every vertex a Z, or "
            "drop the line's Z (ogr2ogr -dim XY, or Processing: Drop M/Z values) to take the DEM's elevations along it"
        )
    return z


def field_z(name, fid, field, value, null_stands_for=None):
    """The elevation in feature ``fid``'s ``field``, ``value`` (None for NULL), of the layer
    ``name``: a finite number, or None for NULL where ``null_stands_for`` says what the caller
    takes instead (else NULL is refused).  The command line's and the plugin's (which maps its
    NULL to None first) for flat areas.

    Raises
    ------
    InputError
        Naming the feature and the field, where the value is not a finite number.
    """
    if value is None and null_stands_for:
        return None
    try:
        z = float(value)
    except (TypeError, ValueError):
        z = math.nan
    if not math.isfinite(z):
        got = "NULL" if value is None else repr(value)
        fix = f"fill it in, or leave it NULL for {null_stands_for}" if null_stands_for else "fill it in"
        raise InputError(f"feature {fid} of {name} has no finite elevation in the field {field} (got {got}): {fix}")
    return z


def _check_numeric_field(name, layer, field):
    from osgeo import ogr

    definition = layer.GetLayerDefn()
    index = definition.GetFieldIndex(field)
    numeric = (ogr.OFTInteger, ogr.OFTInteger64, ogr.OFTReal)
    if index < 0 or definition.GetFieldDefn(index).GetType() not in numeric:
        names = [
            definition.GetFieldDefn(i).GetName()
            for i in range(definition.GetFieldCount())
            if definition.GetFieldDefn(i).GetType() in numeric
        ]
        problem = "has no field" if index < 0 else "has no numeric field"
        raise InputError(
            f"{name} {problem} {field!r}: choose one of its numeric fields ({', '.join(names) or 'it has none'}), or "
            "leave the elevation field out for the lowest valid DEM value inside"
        )


def _transformed(geometry, transform):
    """OGR's error code of reprojecting ``geometry`` in place, whichever exception mode GDAL is in."""
    try:
        return geometry.Transform(transform)
    except RuntimeError:
        return 1


def _parts(name, fid, geometry, kind):
    """The single parts of an OGR ``geometry``, linearized when curved, each ``kind`` ("a line":
    line strings, "a polygon": polygons), else InputError."""
    from osgeo import ogr

    if geometry.HasCurveGeometry():
        geometry = geometry.GetLinearGeometry()
    collections = (ogr.wkbMultiLineString, ogr.wkbMultiPolygon, ogr.wkbGeometryCollection)
    if ogr.GT_Flatten(geometry.GetGeometryType()) in collections:
        parts = [geometry.GetGeometryRef(i).Clone() for i in range(geometry.GetGeometryCount())]
    else:
        parts = [geometry]
    wanted = ogr.wkbLineString if kind == "a line" else ogr.wkbPolygon
    for part in parts:
        if ogr.GT_Flatten(part.GetGeometryType()) != wanted:
            raise InputError(
                f"feature {fid} of {name} is a {part.GetGeometryName().lower()}, not {kind}: give a layer of "
                f"{'lines' if kind == 'a line' else 'polygons'}"
            )
    return parts


def _vertices(line):
    """``x, y`` and ``z`` (None without Z) of an OGR line string's (or ring's) vertices."""
    from osgeo import ogr

    xyz = np.array(line.GetPoints(3) or [], dtype=np.float64).reshape(-1, 3)
    return xyz[:, 0], xyz[:, 1], xyz[:, 2] if ogr.GT_HasZ(line.GetGeometryType()) else None


def _crs_name(srs):
    if srs is None:
        return "no CRS"
    code = srs.GetAuthorityCode(None)
    return f"{srs.GetAuthorityName(None)}:{code}" if code else (srs.GetName() or "an unnamed CRS")
