"""Core results as QGIS fields and features, ready for a feature sink.

Each output layer has a ``*_fields`` function declaring its attribute table and a ``*_features``
function yielding one ``QgsFeature`` per row; the algorithms pass both to a sink.
"""

import numpy as np
from qgis.core import QgsFeature, QgsField, QgsFields, QgsGeometry

from .compat import FIELD_DOUBLE, FIELD_INT

_CHUNK_ROWS = 1 << 16


def _fields(*definitions):
    fields = QgsFields()
    for name, field_type in definitions:
        fields.append(QgsField(name, field_type))
    return fields


def triangle_fields():
    """Attributes of the TIN layer: one row per triangle."""
    return _fields(
        ("tri_id", FIELD_INT), ("v1", FIELD_INT), ("v2", FIELD_INT), ("v3", FIELD_INT),
        ("max_error", FIELD_DOUBLE), ("n_samples", FIELD_INT),
        ("slope_deg", FIELD_DOUBLE), ("aspect_deg", FIELD_DOUBLE),
    )


def vertex_fields():
    """Attributes of the TIN's vertex layer."""
    return _fields(("vertex_id", FIELD_INT), ("z", FIELD_DOUBLE), ("row", FIELD_INT), ("col", FIELD_INT))


def sample_fields():
    """Attributes of the DEM sample layer."""
    return _fields(("z", FIELD_DOUBLE), ("row", FIELD_INT), ("col", FIELD_INT))


def triangle_features(tin, fields):
    """PolygonZ features of the triangles of the core ``Tin`` ``tin``, one per triangle."""
    triangles = tin.triangles
    columns = (
        np.arange(len(triangles)), triangles[:, 0], triangles[:, 1], triangles[:, 2],
        tin.triangle_max_error, tin.triangle_n_samples, tin.slope_deg, tin.aspect_deg,
    )
    return _features(fields, lambda part: _triangles(tin.vertices[triangles[part]]), columns)


def vertex_features(tin, fields):
    """PointZ features of the vertices of the core ``Tin`` ``tin``."""
    x, y, z = tin.vertices.T
    columns = (np.arange(len(z)), z, tin.vertex_row, tin.vertex_col)
    return _features(fields, lambda part: _points(x[part], y[part], z[part]), columns)


def sample_features(samples, fields):
    """PointZ features of the core ``Samples`` ``samples``."""
    x, y, z = samples.x, samples.y, samples.z
    columns = (z, samples.row, samples.col)
    return _features(fields, lambda part: _points(x[part], y[part], z[part]), columns)


def _triangles(corners):
    """PolygonZ geometries of triangles given by their ``corners``, shape (m, 3, xyz)."""
    rings = np.concatenate([corners, corners[:, :1]], axis=1).reshape(len(corners), 12)
    return _from_wkb(_POLYGON_Z_HEADER, rings)


def _points(x, y, z):
    return _from_wkb(_POINT_Z_HEADER, np.column_stack([x, y, z]))


# ISO WKB headers: little-endian byte order, geometry type (1001 PointZ, 1003 PolygonZ) and, for
# the polygon, one ring of four points.
_POINT_Z_HEADER = b"\x01" + (1001).to_bytes(4, "little")
_POLYGON_Z_HEADER = b"\x01" + (1003).to_bytes(4, "little") + (1).to_bytes(4, "little") + (4).to_bytes(4, "little")


def _from_wkb(header, coordinates):
    """Geometries whose WKB is ``header`` followed by one row of float64 ``coordinates`` each.

    Encoding all records at once in numpy is twice as fast as building QGIS geometries point by
    point.
    """
    records = np.empty((len(coordinates), len(header) + 8 * coordinates.shape[1]), dtype=np.uint8)
    records[:, : len(header)] = np.frombuffer(header, dtype=np.uint8)
    records[:, len(header) :] = np.ascontiguousarray(coordinates, dtype="<f8").view(np.uint8)
    for record in records:
        geometry = QgsGeometry()
        geometry.fromWkb(record.tobytes())
        yield geometry


def _features(fields, geometries, columns):
    """Features with attributes from ``columns`` (one array per field, in field order).

    ``geometries(part)`` gives the geometries of the rows in the slice ``part``.  Rows are
    converted a chunk at a time, so a large result is never held as Python objects all at once.
    NaN values become NULL attributes.
    """
    for start in range(0, len(columns[0]), _CHUNK_ROWS):
        part = slice(start, start + _CHUNK_ROWS)
        rows = zip(*(_attribute_values(column[part]) for column in columns))
        for geometry, attributes in zip(geometries(part), rows):
            feature = QgsFeature(fields)
            feature.setGeometry(geometry)
            feature.setAttributes(list(attributes))
            yield feature


def _attribute_values(column):
    values = column.tolist()
    if column.dtype.kind == "f" and np.isnan(column).any():
        return [None if np.isnan(value) else value for value in values]
    return values
