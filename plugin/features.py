"""Core results as QGIS fields and features, ready for a feature sink.

Each output layer of a TIN is a :class:`LayerRows`: the core's layer (:mod:`..core.layers`: its
fields, columns and geometry blobs) with its ``QgsFields``, from which both the feature sink's
``QgsFeature`` rows and the direct GeoPackage writer's blobs are made.  The sample layer has a
``sample_fields`` function declaring its attribute table and a ``sample_features`` function
yielding one ``QgsFeature`` per row.
"""

import numpy as np
from qgis.core import QgsFeature, QgsField, QgsFields, QgsGeometry

from ..core import layers
from .compat import FIELD_DOUBLE, FIELD_INT

_CHUNK_ROWS = 1 << 16


def _fields(*definitions):
    """QgsFields of core ``(name, dtype)`` field definitions: REAL for floating-point dtypes, else INTEGER."""
    fields = QgsFields()
    for name, dtype in definitions:
        fields.append(QgsField(name, FIELD_DOUBLE if np.dtype(dtype).kind == "f" else FIELD_INT))
    return fields


class LayerRows:
    """A core layer (:class:`..core.layers.LayerRows`) as QGIS writes it, the same way by a
    feature sink and by the direct GeoPackage writer: its ``fields`` as ``QgsFields``, and its
    ``geometry``, ``coordinates`` and ``columns`` (one array per field, in field order) as the
    core has them."""

    def __init__(self, rows):
        self.rows = rows
        self.fields = _fields(*rows.fields)
        self.geometry, self.coordinates, self.columns = rows.geometry, rows.coordinates, rows.columns

    def __len__(self):
        return len(self.rows)

    def features(self):
        """One ``QgsFeature`` per row."""
        if self.geometry == "PolygonZ":
            geometries = lambda part: _triangles(self.coordinates[part])  # noqa: E731
        else:
            geometries = lambda part: _points(*self.coordinates[part].T)  # noqa: E731
        return _features(self.fields, geometries, self.columns)

    def named_columns(self):
        """``(name, array)`` of every field, for :func:`..core.gpkg.write_layer`."""
        return self.rows.named_columns()

    def blobs(self, srs_id, part):
        """GeoPackage geometry blobs of the rows in the slice ``part``."""
        return self.rows.blobs(srs_id, part)


def triangle_rows(tin):
    """The TIN layer of the core ``Tin`` ``tin`` (:func:`..core.layers.triangle_rows`)."""
    return LayerRows(layers.triangle_rows(tin))


def triangle_fields_with_void():
    """The TIN layer's fields with ``over_void``, as :func:`triangle_rows` writes them."""
    return _fields(*layers.TRIANGLE_FIELDS)


def constrained_triangle_fields():
    """The TIN layer's fields in a run with constraints: :func:`triangle_fields_with_void`'s and ``constraint``."""
    return _fields(*layers.TRIANGLE_FIELDS, layers.CONSTRAINED_FIELD)


def block_triangle_rows(block):
    """The TIN layer's rows of one tile of a tiled run (:func:`..core.layers.block_triangle_rows`)."""
    return LayerRows(layers.block_triangle_rows(block))


def block_vertex_rows(block):
    """The vertex layer's rows a tile of a tiled run adds (:func:`..core.layers.block_vertex_rows`)."""
    return LayerRows(layers.block_vertex_rows(block))


def vertex_fields():
    """The vertex layer's fields."""
    return _fields(*layers.VERTEX_FIELDS)


def vertex_rows(tin):
    """The vertex layer of the core ``Tin`` ``tin`` (:func:`..core.layers.vertex_rows`)."""
    return LayerRows(layers.vertex_rows(tin))


def sample_fields():
    """Attributes of the DEM sample layer."""
    return _fields(*layers.SAMPLE_FIELDS)


def sample_features(samples, fields):
    """PointZ features of the core ``Samples`` ``samples`` (:func:`..core.layers.sample_rows`)."""
    rows = layers.sample_rows(samples)
    return _features(fields, lambda part: _points(*rows.coordinates[part].T), rows.columns)


def point_vertex_rows(tin, point_fids):
    """The vertex layer of the core ``PointTin`` ``tin`` (:func:`..core.layers.point_vertex_rows`)."""
    return LayerRows(layers.point_vertex_rows(tin, point_fids))


def realistic_triangle_rows(vertices, triangles, reference_z, geographic=False):
    """The triangles of a TIN whose vertex elevations were chosen
    (:func:`..core.layers.realistic_triangle_rows`)."""
    return LayerRows(layers.realistic_triangle_rows(vertices, triangles, reference_z, geographic))


def line_z_geometry(x, y, z):
    """A LineStringZ geometry through the points ``(x, y, z)`` (arrays of one length >= 2)."""
    header = b"\x01" + (1002).to_bytes(4, "little") + len(x).to_bytes(4, "little")
    points = np.ascontiguousarray(np.column_stack([x, y, z]), dtype="<f8")
    geometry = QgsGeometry()
    geometry.fromWkb(header + points.tobytes())
    return geometry


def partition_fields():
    """Attributes of the red/blue partition layer: one row per triangle."""
    return _fields(("tri_id", np.int64), ("piece_id", np.int64), ("area", np.float64))


def partition_features(partition, fields):
    """Polygon features of the triangles of the core ``BichromaticPartition`` ``partition``."""
    triangles = partition.triangles
    columns = (np.arange(len(triangles)), partition.triangle_piece, partition.area)
    return _features(fields, lambda part: _flat_triangles(triangles[part]), columns)


def _flat_triangles(corners):
    """Polygon geometries of triangles given by their ``corners``, shape (m, 3, xy)."""
    rings = np.concatenate([corners, corners[:, :1]], axis=1).reshape(len(corners), 8)
    return _from_wkb(_POLYGON_HEADER, rings)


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
_POLYGON_HEADER = b"\x01" + (3).to_bytes(4, "little") + (1).to_bytes(4, "little") + (4).to_bytes(4, "little")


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
    NaN values and masked entries become NULL attributes.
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
    if np.ma.isMaskedArray(column):  # masked entries are NULL
        return [
            None if masked else value
            for value, masked in zip(column.data.tolist(), np.ma.getmaskarray(column).tolist())
        ]
    values = column.tolist()
    if column.dtype.kind == "f" and np.isnan(column).any():
        return [None if np.isnan(value) else value for value in values]
    return values
